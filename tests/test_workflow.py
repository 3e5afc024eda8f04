"""The Snakemake workflow end to end on the small config, and its rerun behaviour."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def smk(workdir, *args, check=True):
    cmd = [*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(workdir),
           "--configfile", str(workdir / "config" / "test.yaml"), "--cores", "2", *args]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{r.stdout}\n{r.stderr}")
    return r


def planned(workdir, *targets):
    """Rules the dry run would execute: {rule: count}."""
    r = smk(workdir, "-n", "--quiet", "rules", *targets)
    jobs = {}
    for line in (r.stdout + r.stderr).splitlines():
        m = re.match(r"^\s*(\w+)\s+(\d+)\s*$", line)
        if m and m.group(1) not in ("total", "count"):
            jobs[m.group(1)] = int(m.group(2))
    return jobs


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    wd = tmp_path_factory.mktemp("study")
    shutil.copytree(ROOT / "config", wd / "config")
    smk(wd)
    return wd


def test_all_outputs_exist(study):
    res = study / "results"
    for f in ["validation/baseline.parquet", "validation/table2.csv", "validation/fig4.png",
              "validation/fig6.png", "validation/criteria.json", "calibration/calibration.json",
              "calibration/residuals.csv", "calibration/history.parquet"]:
        assert (res / f).stat().st_size > 0, f
    t2 = pd.read_csv(res / "validation" / "table2.csv")
    assert list(t2["quantity"]) == ["x_f", "sigma_max", "lambda_max", "M_b_max"]
    assert (t2["error_vs_paper_model_pct"].abs() < 10).all()
    assert (res / "benchmarks" / "validation.tsv").exists()
    assert (res / "logs" / "validation.log").exists()


def test_second_run_does_nothing(study):
    assert planned(study) == {}


def test_model_change_reruns_dependent_stages(study):
    cfg = study / "config" / "test.yaml"
    text = cfg.read_text()
    try:
        cfg.write_text(text + "\nmodel:\n  c_tx: 2000.0\n")
        jobs = planned(study)
        assert jobs.get("validation") == 1 and jobs.get("calibrate") == 1
    finally:
        cfg.write_text(text)


def test_bad_config_fails_at_start(study, tmp_path):
    wd = tmp_path / "bad"
    shutil.copytree(study / "config", wd / "config")
    (wd / "config" / "test.yaml").write_text(
        (wd / "config" / "test.yaml").read_text().replace("P_m: [10.5, 30.0]", "P_m: [30.0, 10.5]"))
    r = smk(wd, "-n", check=False)
    assert r.returncode != 0
    assert "calibration.bounds.P_m: range [30.0, 10.5] is inverted" in r.stdout + r.stderr
    assert not (wd / "results").exists()
