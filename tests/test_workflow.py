"""The Snakemake workflow end to end on the small config, and its rerun behaviour."""

import contextlib
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

import gearwalk as gw
from gearwalk.definitions.paper import TABLE7
from gearwalk.io import read_parquet

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
# with pytest-xdist (the README's test command: -n auto --dist loadgroup) the tests of the one
# small study run on one worker, which runs the study once; the other tests spread over the rest,
# and so do this module's tests that need no finished study (each marked with a group of its
# own: the study's worker was the suite's longest, 430 of its 440 s)
pytestmark = pytest.mark.xdist_group("small_study")


def smk(workdir, *args, check=True):
    cmd = [*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(workdir),
           "--configfile", str(workdir / "config" / "test.yaml"), "--cores", "2", *args]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{r.stdout}\n{r.stderr}")
    return r


def planned(workdir, *targets):
    """Rules the dry run would execute: {rule: count}."""
    r = smk(workdir, *targets, "-n", "--quiet", "rules")
    jobs = {}
    for line in (r.stdout + r.stderr).splitlines():
        m = re.match(r"^\s*(\w+)\s+(\d+)\s*$", line)
        if m and m.group(1) not in ("total", "count"):
            jobs[m.group(1)] = int(m.group(2))
    return jobs


def merge(a, b):
    out = dict(a)
    for k, v in b.items():
        out[k] = merge(a[k], v) if isinstance(v, dict) and isinstance(a.get(k), dict) else v
    return out


@contextlib.contextmanager
def patched(workdir, patch):
    """Temporarily deep-merge ``patch`` into the study's test.yaml."""
    cfg = workdir / "config" / "test.yaml"
    text = cfg.read_text()
    cfg.write_text(yaml.safe_dump(merge(yaml.safe_load(text), patch)))
    try:
        yield
    finally:
        cfg.write_text(text)


def jobs_after(workdir, patch):
    with patched(workdir, patch):
        jobs = planned(workdir)
    jobs.pop("all", None)
    return jobs


# the small study, run once: the `study` fixture of tests/conftest.py (shared with the SLURM
# tests of tests/test_slurm.py, which compare their cluster run with it)


def test_all_outputs_exist(study):
    res = study / "results_test"
    for f in ["validation/baseline.parquet", "validation/table2.csv", "validation/fig4.png",
              "validation/fig6.png", "validation/criteria.json", "identification/ranking.csv",
              "identification/residuals.csv", "identification/summary.json",
              "identification/table7_trend.png", "identification/ensemble/conclusions.csv",
              "identification/forms/identified/history.parquet"]:
        assert (res / f).stat().st_size > 0, f
    t2 = pd.read_csv(res / "validation" / "table2.csv")
    assert list(t2["quantity"]) == ["x_f", "sigma_max", "lambda_max", "M_b_max"]
    assert (t2["error_vs_paper_model_pct"].abs() < 5).all()
    ranking = pd.read_csv(res / "identification" / "ranking.csv")
    forms = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["identification"][
        "forms"]
    assert set(ranking["form"]) == set(forms)
    assert list(ranking["rank"]) == list(range(1, len(ranking) + 1))
    # forms meeting group A first, then by the groups met
    meets = ranking["meets"].astype(bool).to_numpy()
    assert not (meets[1:] & ~meets[:-1]).any()
    summary = json.loads((res / "identification" / "summary.json").read_text())
    # the study model (the package's adopted set) meets the 28 targets whatever the small
    # search found, and its groups are scored; the chosen form is written as a parameter set
    assert summary["study_model"]["meets"] and summary["study_model"]["n_met"] == 28
    assert "A" in summary["study_model"]["groups"]["met"]
    ps = yaml.safe_load((res / "identification" / "parameter_set.yaml").read_text())
    assert ps["name"] == "identified" and summary["best_form"] in ps["description"]
    assert all(v["source"] for v in ps["values"].values())
    groups = pd.read_csv(res / "identification" / "groups.csv")
    assert set(groups["group"]) == {"A", "B", "C", "D"}
    assert (res / "benchmarks" / "validation.tsv").exists()
    assert (res / "logs" / "validation.log").exists()


def test_second_run_does_nothing(study):
    assert planned(study) == {}


def test_model_change_reruns_dependent_stages(study):
    jobs = jobs_after(study, {"model": {"c_tx": 2000.0}})
    assert jobs.get("validation") == 1 and jobs.get("identify") == 1
    # the forms are fitted on the study's own values (an own aircraft's): they follow them
    assert jobs.get("identify_form") == len(yaml.safe_load(
        (ROOT / "config" / "config.yaml").read_text())["identification"]["forms"])
    assert jobs.get("doe_chunk") == 2 and jobs.get("sensitivity") == 1
    assert "doe_sample" not in jobs  # the design does not depend on the baseline


def test_doe_outputs(study):
    res = study / "results_test"
    s = pd.read_parquet(res / "doe" / "samples.parquet")
    r = pd.read_parquet(res / "doe" / "responses.parquet")
    assert len(s) == 40 and list(r["sample_id"]) == list(range(40))
    for c in ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf", "sigma_max", "M_b_max",
              "status", "run_time", "K_p", "k_lambda"):
        assert c in r.columns
    from gearwalk.io import read_metadata

    meta = read_metadata(res / "doe" / "responses.parquet")
    assert meta["units"]["x_f"] == "m" and meta["baseline"]["K_p"] == 105.0 and meta["version"]
    design = json.loads((res / "doe" / "design.json").read_text())
    assert design["design"]["min_distance"] > 1.5 * design["random_lhs"]["min_distance"]
    t3 = pd.read_csv(res / "sensitivity" / "contributions.csv", index_col=0)
    for c in ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf"):
        assert abs(t3[c].sum() - 100.0) < 0.05
        assert (t3[f"{c}_diff"] == (t3[c] - t3[f"{c}_paper"]).round(3)).all() or \
            ((t3[f"{c}_diff"] - (t3[c] - t3[f"{c}_paper"])).abs() < 2e-3).all()
    summary = json.loads((res / "sensitivity" / "summary.json").read_text())
    assert {"our_top5", "same_top5", "spearman_average", "n_left_out"} <= set(summary)
    assert (res / "sensitivity" / "pareto_of_effects.png").stat().st_size > 10000


def test_sampling_range_change_reruns_doe_and_sensitivity_only(study):
    jobs = jobs_after(study, {"doe": {"ranges": {"K_p": [10.0, 1500.0]}}})
    # the GSA's Saltelli design spans the same ranges, and it compares with the regression
    assert jobs == {"doe_sample": 1, "doe_chunk": 2, "doe": 1, "sensitivity": 1, "report": 1,
                    "gsa_sample": 1, "gsa_chunk": 2, "gsa_gather": 1, "gsa": 1}


def test_sensitivity_setting_change_reruns_only_sensitivity(study):
    jobs = jobs_after(study, {"sensitivity": {"bootstrap": 60}})
    assert jobs == {"sensitivity": 1, "gsa": 1, "report": 1}


def test_targets_run_nothing_unrelated(study):
    for target, allowed in (("doe", {"doe_sample", "doe_chunk", "doe"}),
                            ("sensitivity", {"doe_sample", "doe_chunk", "doe", "sensitivity"})):
        with patched(study, {"doe": {"seed": 99}}):
            jobs = planned(study, target)
        assert set(jobs) <= allowed and "doe_chunk" in jobs


def test_optimisation_outputs(study):
    res = study / "results_test"
    for case in ("structure_feedback", "feedback", "feedforward"):
        opt = json.loads((res / "optimisation" / case / "optimum.json").read_text())
        assert {"variables", "criteria", "feasible", "references"} <= set(opt)
        assert opt["references"]["source"] == "self"
        h = pd.read_parquet(res / "optimisation" / case / "history.parquet")
        assert {"stage", "feasible", "lambda_max", "g_x_f"} <= set(h.columns)
        t = pd.read_csv(res / "optimisation" / case / "table.csv")
        assert list(t["source"].str[:9]) == ["the paper", "this mode"]
        # the optimum's criteria are the model's at its variables (an independent run), and
        # it is the history's best feasible point
        base = json.loads((res / "validation" / "criteria.json").read_text())["parameters"]
        again = gw.criteria(gw.simulate({**base, **opt["variables"]}))
        assert again["lambda_max"] == pytest.approx(opt["criteria"]["lambda_max"], rel=1e-9)
        assert again["x_f"] == pytest.approx(opt["criteria"]["x_f"], rel=1e-9)
        if opt["feasible"]:
            assert opt["criteria"]["lambda_max"] == pytest.approx(
                h.loc[h["feasible"], "lambda_max"].min(), rel=1e-12)
    front = pd.read_parquet(res / "pareto" / "front.parquet")
    assert {"K_p", "K_I", "K_D", "b", "x_f", "lambda_max", "A_Mb_hf"} <= set(front.columns)
    f = front[["lambda_max", "x_f"]].to_numpy()
    dominated = [(np.all(f <= f[i], axis=1) & np.any(f < f[i], axis=1)).any() for i in range(len(f))]
    assert len(f) >= 2 and not any(dominated)  # a front: no member dominated by another
    t7 = pd.read_csv(res / "pareto" / "table7.csv")
    paper = t7[t7["source"] == "paper"]
    assert np.allclose(paper[["K_p", "K_I", "K_D", "b", "lambda_max", "x_f"]].to_numpy(),
                       np.array(TABLE7))
    grid = pd.read_parquet(res / "robustness" / "grid.parquet")
    assert set(grid["runway"]) == {"dry", "wet"} and set(grid["sink_speed"]) == {0.5, 2.0}
    assert {"baseline", "structure_feedback", "feedback", "feedforward"} <= set(grid["design"])
    for f in ("optimisation/fig8.png", "pareto/fig12.png", "robustness/fig9.png",
              "robustness/fig10.png", "robustness/heatmap.png"):
        assert (res / f).stat().st_size > 10000, f


def test_case_bounds_change_reruns_that_case_and_its_users(study):
    jobs = jobs_after(study, {"optimisation": {"cases": {"feedback": {"variables": {"K_D": [0.0, 20.0]}}}}})
    # the identification's ensemble re-optimises the feedback case on each calibration
    assert jobs == {"optimise": 1, "optimise_paper": 1, "optima": 1, "fig12": 1, "robustness": 1,
                    "report": 1, "identify_ensemble": 1, "identify": 1}


def test_nsga2_generations_change_reruns_nsga2_and_its_readers(study):
    jobs = jobs_after(study, {"nsga2": {"generations": 4}})
    # the uncertain stage's front starts from the runway-robust pick
    assert jobs == {"nsga2": 1, "fig12": 1, "robustness": 1, "robust": 1, "uncertain": 1,
                    "report": 1}


def test_optimisation_settings_do_not_rerun_doe(study):
    jobs = jobs_after(study, {"optimisation": {"penalty": 20.0}})
    assert not {"doe_sample", "doe_chunk", "doe", "sensitivity", "validation"} & set(jobs)
    assert jobs.get("optimise") == 3


@pytest.mark.parametrize("patch,needle", [
    ({"identification": {"forms": {"touchdown": {"free": {"P_m": [30.0, 10.5]}}}}},
     "identification.forms.touchdown.free.P_m: range [30.0, 10.5] is inverted"),
    ({"doe": {"ranges": {"K_I": [3000.0, 0.0]}}}, "doe.ranges.K_I: range [3000.0, 0.0] is inverted"),
    ({"doe": {"ranges": {"k_tx": [-1.0, 2.0]}}}, "doe.ranges.k_tx: parameter 'k_tx': value -1.0 is out of range"),
    ({"doe": {"ranges": {"K_x": [0.0, 2.0]}}}, "doe.ranges.K_x: unknown parameter 'K_x'"),
    # issue 38: planned by the dry run before, then a traceback in a job naming no key
    ({"model": {"M": 1.0e250}}, "model: the baseline ends with status 'bottomed'"),
    ({"robust": {"t_max": 4.0}}, "robust.t_max: value 4 s: the baseline stops only at 10.9"),
    ({"doe": {"chunks": 2.0}}, "doe.chunks: value 2.0 is not an integer"),
])
@pytest.mark.xdist_group("bad_config")  # needs no study: beside the small study's worker
def test_bad_config_fails_at_start(tmp_path, patch, needle):
    wd = tmp_path / "bad"
    shutil.copytree(ROOT / "config", wd / "config")
    with patched(wd, patch):
        r = smk(wd, "-n", check=False)
    assert r.returncode != 0
    assert needle in r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    assert not (wd / "results_test").exists() and not (wd / "results").exists()


@pytest.mark.xdist_group("bad_config")
def test_no_cores_and_duplicate_keys_are_refused_at_start(tmp_path):
    wd = tmp_path / "bad"
    shutil.copytree(ROOT / "config", wd / "config")
    r = subprocess.run([*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(wd),
                        "--configfile", str(wd / "config" / "test.yaml"), "--cores", "0", "-n"],
                       capture_output=True, text=True, timeout=120)  # it hung before
    assert r.returncode != 0 and "--cores: value 0 gives the jobs no core" in r.stdout + r.stderr
    over = wd / "config" / "over.yaml"
    over.write_text("model:\n  K_p: 105.0\n  K_p: 5000.0\n")
    r = smk(wd, "-n", "--configfile", str(wd / "config" / "test.yaml"), str(over), check=False)
    assert r.returncode != 0 and "gives 'K_p' (lines 2 and 3) twice in one mapping" in \
        r.stdout + r.stderr


FIGURES = ("fig4", "fig6", "ident_trend", "ident_tradeoff_figure", "uncertain_figure",
           "sensitivity_figure", "gsa_figure", "fig8", "fig12",
           "hv_figure", "heatmap", "fig9", "fig10", "robust_figure")


def test_report_names_every_table_and_figure(study):
    text = (study / "results_test" / "report" / "report.html").read_text()
    for name in ("Verdict", "Table 2", "Table 3", "Table 4", "Table 5", "Table 6", "Table 7",
                 "Fig. 4", "Fig. 6", "Fig. 8", "Fig. 9", "Fig. 10", "Fig. 12", "Sensitivity bars",
                 "Where and why we differ", "Provenance", "Identification", "Global-sensitivity"):
        assert name in text, name
    assert text.count("data:image/png;base64,") == len(FIGURES)
    assert "config sha256" in text and "git revision" in text
    assert "validation" in text and "nsga2" in text  # stage run times from the benchmarks
    assert "Not the paper's study settings" in text  # the test config is smaller
    import re

    shown = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", text)
    shown = shown.split("<details><summary>Configuration")[0]
    assert not re.search(r"\de[+-]0\d", shown)  # readable numbers, no 2.51e+04
    # every figure has its SVG beside the PNG, and no legend hides the data: a legend covers
    # at most 5 % of the points of an axes (plotting.legend_cover, written into each PNG)
    from PIL import Image

    for f in (study / "results_test").rglob("*.png"):
        if "screenshot" not in f.name:
            assert f.with_suffix(".svg").exists(), f
            assert float(Image.open(f).text["legend_cover"]) <= 0.05, f


def test_report_renders_in_a_real_browser(study):
    import os

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        if os.environ.get("GEARWALK_REQUIRE_BROWSER"):
            raise AssertionError("chromium is required (.ci/run installs Debian's package)")
        pytest.skip("chromium not installed (.ci/run installs it)")
    page = (study / "results_test" / "report" / "report.html").resolve().as_uri()
    flags = ["--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    dom = subprocess.run([chromium, *flags, "--virtual-time-budget=5000", "--dump-dom", page],
                         capture_output=True, text=True, timeout=120).stdout
    # the summary table comes first, with a verdict per row
    assert dom.index('id="verdict"') < dom.index('id="identification"')
    assert dom.count('class="v"') >= 15
    # every figure is an image with its data
    assert dom.count('class="fig"') == len(FIGURES)
    # the interactive plot was drawn by its script: one circle per point
    import re

    m = re.search(r'id="pareto-plot"[^>]*data-rendered="(\d+)"', dom)
    assert m and int(m.group(1)) == dom.count('class="pt ours"') + dom.count('class="pt paper"')
    assert dom.count('class="pt paper"') == 9
    # HTML built in Python (the robust and uncertain paragraphs) is shown as HTML, not as text
    for tag in ("&lt;p&gt;", "&lt;ul&gt;", "&lt;li&gt;", "&lt;table"):
        assert tag not in dom, tag
    # laid out in a 1400 px window, the page does not scroll sideways: nothing is wider than
    # the window but the wide numeric tables in their own scroll boxes, and the
    # identification's ranking (in words) fits (it was 2800 px wide once); measured by a
    # script in a copy of the page
    probe = study / "results_test" / "report" / "layout_probe.html"
    probe.write_text((study / "results_test" / "report" / "report.html").read_text().replace(
        "</body>", "<script>window.addEventListener('load', () => { const w = [];"
        " document.querySelectorAll('table, img, p, ul, svg, pre').forEach(e => {"
        " let boxed = false; for (let q = e.parentElement; q; q = q.parentElement)"
        " { if (getComputedStyle(q).overflowX == 'auto') boxed = true; }"
        " const r = e.getBoundingClientRect(); if (r.right > 1400.5 && !boxed) w.push("
        " (e.id || e.tagName) + ':' + Math.round(r.right)); });"
        " const t = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT); let n;"
        " while ((n = t.nextNode())) { if (n.parentElement.closest('svg, script, style')) continue;"
        " const g = document.createRange(); g.selectNodeContents(n);"
        " const b = g.getBoundingClientRect(); let boxed = false;"
        " for (let q = n.parentElement; q; q = q.parentElement)"
        " { if (getComputedStyle(q).overflowX == 'auto') boxed = true; }"
        " if (b.right > 1400.5 && !boxed) w.push('text in ' + n.parentElement.tagName + ':'"
        " + Math.round(b.right) + ':' + n.textContent.slice(0, 60)); }"
        " const k = document.getElementById('ranking');"
        " document.body.dataset.ranking = k ? Math.round(k.getBoundingClientRect().right) : -1;"
        " document.body.dataset.wide = JSON.stringify(w);"
        " document.body.dataset.scroll = document.documentElement.scrollWidth; });"
        "</script></body>"))
    # twice: with this machine's fonts, and with one sans-serif face only (a bare CI machine
    # has fewer and wider fonts: the ranking's header overflowed there, 1438 px, and not here)
    envs = [None]
    faces = sorted(Path("/usr/share/fonts").rglob("DejaVuSans.ttf"))
    if faces:
        bare = study / "results_test" / "report" / "fonts"
        bare.mkdir(exist_ok=True)
        shutil.copy(faces[0], bare / faces[0].name)
        (bare / "fonts.conf").write_text(
            '<?xml version="1.0"?><!DOCTYPE fontconfig SYSTEM "fonts.dtd"><fontconfig>'
            f"<dir>{bare}</dir><cachedir>{bare / 'cache'}</cachedir></fontconfig>")
        envs.append({**os.environ, "FONTCONFIG_FILE": str(bare / "fonts.conf")})
    for env in envs:
        laid = subprocess.run([chromium, *flags, "--window-size=1400,1600",
                               "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()],
                              capture_output=True, text=True, timeout=120, env=env).stdout
        m = re.search(r'data-wide="([^"]*)"', laid)
        assert m, "the layout probe did not run"
        fonts = "one font" if env else "this machine's fonts"
        assert json.loads(m.group(1).replace("&quot;", '"')) == [], fonts
        assert int(re.search(r'data-scroll="(\d+)"', laid).group(1)) <= 1400, (fonts, m.group(1))
        assert 0 < int(re.search(r'data-ranking="(-?\d+)"', laid).group(1)) <= 1400, fonts
    probe.unlink()
    assert "<th>A: targets met</th>" in dom  # the ranking's columns in words
    # of the test study, into its own folder (never the paper study's results/)
    shot = ROOT / "results_test" / "report" / "browser_test_screenshot.png"
    shot.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([chromium, *flags, "--window-size=1400,1600", f"--screenshot={shot}", page],
                   capture_output=True, timeout=120, check=True)
    assert shot.stat().st_size > 50000


def test_inspect_a_study_result(study):
    # (Snakemake's own report of the study: test_readme_commands_that_need_the_study)
    r = subprocess.run([sys.executable, "-m", "gearwalk", "inspect",
                        str(study / "results_test" / "doe" / "responses.parquet")],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "lambda_max" in r.stdout and "status counts" in r.stdout


@pytest.mark.xdist_group("slurm_plan")  # needs no study: beside the small study's worker
def test_slurm_profile_parses_and_plans():
    r = subprocess.run([*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(ROOT),
                        "--profile", str(ROOT / "workflow" / "profiles" / "slurm"), "-n",
                        "--quiet", "rules"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert re.search(r"doe_chunk\s+25", r.stdout + r.stderr)


def test_a_result_made_with_other_settings_is_found_without_snakemakes_metadata(study,
                                                                              tmp_path):
    # issue 38: after rm -rf .snakemake (a common cure for a stale lock) an overlay that
    # changes NSGA-II's generations and K_p gave "Nothing to be done"; the results' own
    # provenance records the settings they were made with, and the start check compares them
    wd = tmp_path / "copy"
    shutil.copytree(study / "config", wd / "config")
    shutil.copytree(study / "results_test", wd / "results_test")
    assert planned(wd) == {}  # copied: the same settings, nothing stale (mtimes kept)
    before = read_parquet(wd / "results_test" / "pareto" / "front.parquet").attrs[
        "params"]["nsga2"]
    over = wd / "config" / "over.yaml"
    over.write_text("nsga2: {generations: 4}\n")
    r = smk(wd, "-n", "--configfile", str(wd / "config" / "test.yaml"), str(over))
    text = r.stdout + r.stderr
    assert "pareto/front.parquet: was made with other settings than this config's (the config " \
        "changed rule nsga2's params: nsga2): would be deleted" in text, text
    assert "doe/" not in text  # what does not depend on it is not touched
    assert "report/summary.json: was made with other settings" in text  # it shows the config
    # a real run deletes and makes it again: NSGA-II alone here (its readers follow by mtime)
    smk(wd, "--configfile", str(wd / "config" / "test.yaml"), str(over), "--allowed-rules",
        "nsga2", "results_test/pareto/front.parquet")
    front = read_parquet(wd / "results_test" / "pareto" / "front.parquet")
    assert front.attrs["params"]["nsga2"] != before  # made with the overlay's settings
    r = smk(wd, "-n", "--configfile", str(wd / "config" / "test.yaml"), str(over))
    assert "pareto/front.parquet" not in r.stdout + r.stderr  # now made with them


def test_copied_results_are_adopted_with_touch(study, tmp_path):
    """Results copied to another checkout (new mtimes, in any order) are adopted by one
    ``snakemake --cores all --touch`` (docs/stages.md): afterwards a plain dry run plans
    nothing, and no result was changed or deleted (issue 37: ``--rerun-triggers mtime`` once
    did not stick)."""
    import os
    import time

    wd = tmp_path / "clone"
    shutil.copytree(study / "config", wd / "config")
    shutil.copytree(study / "results_test", wd / "results_test", copy_function=shutil.copy)
    files = sorted(p for p in (wd / "results_test").rglob("*") if p.is_file())
    hour_ago = time.time() - 3600
    for p in files:
        os.utime(p, (hour_ago, hour_ago))
    upstream = wd / "results_test" / "doe" / "responses.parquet"
    os.utime(upstream, None)  # newer than what was made from it, as a copy can leave it
    assert planned(wd), "the copy should look out of date before it is adopted"
    before = {p.relative_to(wd): p.read_bytes() for p in files
              if "logs" not in p.parts and "benchmarks" not in p.parts}
    r = smk(wd, "--touch")
    assert "deleted" not in r.stdout + r.stderr
    assert planned(wd) == {}
    after = {p.relative_to(wd): p.read_bytes() for p in sorted(
        (wd / "results_test").rglob("*")) if p.is_file() and p.relative_to(wd) in before}
    assert after == before


# --- reliability of results on disk (issue 9 section 2); these run last: they rebuild files ---

def test_missing_primary_output_is_rebuilt(study):
    front = study / "results_test" / "pareto" / "front.parquet"
    keep = study / "front.keep"
    shutil.copy2(front, keep)
    front.unlink()
    try:
        assert "nsga2" in planned(study)
    finally:
        shutil.copy2(keep, front)
        keep.unlink()
    assert planned(study) == {}


def test_corrupt_doe_chunk_is_named_deleted_and_regenerated(study):
    res = study / "results_test"
    chunk = res / "doe" / "chunks" / "chunk_1.parquet"
    before = pd.read_parquet(res / "doe" / "responses.parquet")
    data = bytearray(chunk.read_bytes())
    x = float(pd.read_parquet(chunk)["x_f"].iloc[3])
    import numpy as np

    data[data.index(np.float64(x).tobytes()) + 2] ^= 0x01  # one flipped bit of a result
    chunk.write_bytes(bytes(data))
    import os

    now = __import__("time").time()
    os.utime(chunk, (now, now))
    # the workflow's start finds it (page checksum), names and deletes it, and the same run
    # simulates the chunk again and gathers (before, the gather failed and a second run was
    # needed); the whole workflow as the target: the rule `doe` alone, whose responses were
    # gathered before the damage, would leave the chunk missing as a removed intermediate
    r = smk(study)
    text = r.stdout + r.stderr
    assert "chunk_1.parquet" in text and "deleted, to be made again" in text
    assert chunk.exists()
    after = pd.read_parquet(res / "doe" / "responses.parquet")
    cols = [c for c in before.columns if c != "run_time"]
    assert after[cols].equals(before[cols])
    assert planned(study) == {}


@pytest.mark.xdist_group("own_study")  # a study of its own: beside the small study's worker
def test_study_your_own_aircraft_end_to_end(tmp_path):
    # the README's "Study your own aircraft" walk-through: a made-up parameter file, the
    # user's own reference data, a custom case (minimise A_lambda over K_p, K_D with
    # x_f <= 1.05 x_f0), at the small test sizes, in a results folder of its own
    wd = tmp_path / "own"
    shutil.copytree(ROOT / "config", wd / "config")
    ex = wd / "config" / "examples"
    cmd = [*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(wd), "--cores", "2",
           "--configfile", str(wd / "config" / "test.yaml"), str(ex / "my_aircraft.yaml"),
           str(ex / "my_study.yaml")]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    res = wd / "results_my_aircraft"
    assert not (wd / "results").exists()
    opt = json.loads((res / "optimisation" / "quiet_gear" / "optimum.json").read_text())
    assert opt["objective"] == "A_lambda" and set(opt["variables"]) == {"K_p", "K_D"}
    # feasible exactly when the case's one constraint holds; the objective no worse than the
    # baseline's (the baseline is the search's first point)
    assert opt["feasible"] == (opt["criteria"]["x_f"] <= 1.05 * opt["references"]["x_f0"])
    h = pd.read_parquet(res / "optimisation" / "quiet_gear" / "history.parquet")
    assert opt["criteria"]["A_lambda"] <= h["A_lambda"].iloc[0]
    assert list(c for c in h.columns if c.startswith("g_")) == ["g_x_f"]
    assert not (res / "optimisation" / "feedback").exists()
    base = json.loads((res / "validation" / "criteria.json").read_text())
    assert base["parameters"]["M"] == 9500.0 and base["parameters"]["v_0"] == 72.0
    t2 = pd.read_csv(res / "validation" / "table2.csv")
    assert list(t2["paper_model"]) == [415.0, 0.80, 0.076, 33000.0]
    # the example's brake is sized for its aircraft: the anti-skid regulates (issue 34: with
    # the paper's brake the torque sat at its limit for 94 % of the roll, mean slip 0.072)
    crit = base["criteria"]
    assert crit["torque_limited"] < 0.5 and crit["releasing"] > 0.1, crit
    assert abs(crit["sigma_mean"] - base["parameters"]["sigma_m"]) < 0.03
    assert 0.0 <= opt["criteria"]["torque_limited"] < 0.5
    ranking = pd.read_csv(res / "identification" / "ranking.csv")
    assert list(ranking["form"]) == ["torque_lag"] and ranking["n_targets"].iloc[0] == 4
    text = (res / "report" / "report.html").read_text()
    # the report is the user's study against the user's reference, not the paper's reproduction
    h1 = re.search(r"<h1>(.*?)</h1>", text).group(1)
    assert h1 == "gearwalk: gear-walk study against drop test (made up)"
    assert "reproduction of" not in re.search(r"<title>(.*?)</title>", text).group(1)
    assert "the 28 targets" not in text and "fitted to the 4 results of drop test" in text
    assert "<th>drop test (made up)</th>" in text and "<th>paper_model</th>" not in text
    assert "claimed by the paper" in text  # Section 5.1.5 is the paper's, not the drop test's
    assert "adopt-set results_my_aircraft/identification/parameter_set.yaml" in text
    # the custom case by its own objective, with its reduction of that objective
    case = re.search(r'<ul id="own-cases">(.*?)</ul>', text, re.S).group(1)
    assert "quiet_gear (minimises A_lambda): A_lambda" in case
    red = 100.0 * (1.0 - opt["criteria"]["A_lambda"] / base["criteria"]["A_lambda"])
    assert f"{red:.1f} % lower" in case
    # nothing of the paper's where the drop test has nothing (issue 34): no Table 3 to
    # compare, no statements (no "0 of 0"), no regime banner (it regulates)
    assert "0 of 0" not in text and 'id="regime"' not in text
    assert "has no Table 3: not compared" in text and "· the paper" not in text
    # the report opens with its tally, and the verdict table follows it
    tally = re.search(r'<p id="tally"><b>(\d+) reproduced, (\d+) partly, (\d+) not</b>', text)
    rows = re.findall(r'<td class="v">', text)
    assert tally and sum(map(int, tally.groups())) == len(rows)
    assert text.index('id="tally"') < text.index('id="verdict"')
    # the banner lists the settings that differ from the paper's study, computed
    import html as _html

    banner = _html.unescape(re.search(r'<div class="banner" id="banner">(.*?)</div>', text,
                                      re.S).group(1))
    for key in ("model.M = 9500.0 (the paper's study: 7020.7)", "model.M_sm = 34000.0",
                "reference_data = 'config/examples/my_reference.yaml'",
                "identification.forms.both_lags = (removed) (the paper's study: a section)",
                "doe.n_samples = 40 (the paper's study: 500)"):
        assert key in banner, (key, banner[:2000])
    # the identification ran on this aircraft, and the set it writes is that model: adopted
    # under its own name, it simulates the identification's baseline
    result = json.loads((res / "identification" / "forms" / "torque_lag" / "result.json")
                        .read_text())
    assert result["base"]["M"] == 9500.0 and result["model"]["v_0"] == 72.0
    import yaml as _yaml

    pset = _yaml.safe_load((res / "identification" / "parameter_set.yaml").read_text())
    assert pset["values"]["M"]["value"] == 9500.0 and pset["values"]["M_sm"]["value"] == 34000.0
    assert "drop test (made up)" in pset["description"]
    resid = pd.read_csv(res / "identification" / "forms" / "torque_lag" / "residuals.csv")
    fitted_xf = float(resid[(resid["design"] == "baseline") & (resid["quantity"] == "x_f")]
                      ["ours"].iloc[0])
    from gearwalk import sets
    from gearwalk.app.cli import main

    dest = sets.folder() / "my_aircraft_test_adopted.yaml"
    try:
        assert main(["adopt-set", str(res / "identification" / "parameter_set.yaml"),
                     "--name", "my_aircraft_test_adopted"]) == 0
        adopted = _yaml.safe_load(dest.read_text())
        assert adopted["name"] == "my_aircraft_test_adopted"
        run = gw.simulate(model="my_aircraft_test_adopted")
        assert run.params["M"] == 9500.0 and run.params["v_0"] == 72.0
        assert gw.criteria(run)["x_f"] == pytest.approx(fitted_xf, rel=1e-5)  # 6 digits
        fitted = gw.simulate(result["model"], model=None)  # the identification's model
        assert gw.criteria(run) == gw.criteria(fitted)  # exactly
    finally:
        dest.unlink(missing_ok=True)
        sets.load.cache_clear()


@pytest.mark.xdist_group("own_study")
def test_an_own_study_with_a_saturated_brake_is_bannered(tmp_path):
    # the own aircraft with the paper's brake (M_sm 25.1 kN m for 9.8 t): the torque sits at
    # its limit for the whole roll, and the report must say that its results do not describe
    # anti-skid braking; only the validation and the report's inputs it needs are built
    wd = tmp_path / "sat"
    shutil.copytree(ROOT / "config", wd / "config")
    ex = wd / "config" / "examples"
    (ex / "saturated.yaml").write_text("model: {M_sm: 25100.0}\n")
    cmd = [*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(wd), "--cores", "2",
           "--configfile", str(wd / "config" / "test.yaml"), str(ex / "my_aircraft.yaml"),
           str(ex / "my_study.yaml"), str(ex / "saturated.yaml")]
    i = cmd.index("--configfile")  # the target before --configfile, which takes the rest
    r = subprocess.run(cmd[:i] + ["results_my_aircraft/validation/criteria.json"] + cmd[i:],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    base = json.loads((wd / "results_my_aircraft" / "validation" / "criteria.json")
                      .read_text())["criteria"]
    assert base["torque_limited"] > 0.9 and base["releasing"] < 0.02
    from gearwalk.presentation.regime import regime_banner

    banner = regime_banner({"baseline": base, "baseline_params": {"sigma_m": 0.15},
                            "optima": {}, "identification": {}})
    assert banner["headline"] == ("The anti-skid does not regulate on this aircraft: results "
                                  "about gear walk under anti-skid braking do not apply.")
    r = subprocess.run([sys.executable, "-m", "gearwalk", "simulate", "--params",
                        str(ex / "my_aircraft.yaml"), "--set", "M_sm=25100"],
                       capture_output=True, text=True)
    assert "warning: the anti-skid does not regulate: this run brakes with the torque at its " \
        "limit M_sm for 9" in r.stderr


def _readme_commands():
    """Every ``snakemake ...`` and ``python -m gearwalk ...`` command of the README, as written
    (inline code and code blocks), in order, without duplicates."""
    text = (ROOT / "README.md").read_text()
    found = []
    for lang, block in re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
        if lang == "bash":
            found += [ln.split("  #")[0].strip() for ln in block.splitlines()]
    found += [" ".join(c.split()) for c in
              re.findall(r"`((?:snakemake|python -m gearwalk)[^`]*)`", text)]
    out = []
    for c in found:
        placeholder = re.search(r"\b[A-Z]{3,}\b|\[|<", c)  # `inspect PATH [--full]`
        if c.startswith(("snakemake ", "python -m gearwalk ")) and c not in out and not placeholder:
            out.append(c)
    return out


# README commands a test cannot run as written here, each with its reason
NOT_RUN = {
    "python -m gearwalk readme --check": "needs the paper study's results/ (test_readme checks "
                                         "the README's numbers against the committed summary)",
    "python -m gearwalk readme": "writes the repository's README from the paper study's results",
    "python -m gearwalk simulate --model my_aircraft": "needs the set the walk-through adopts "
                                                       "(test_study_your_own_aircraft_end_to_end"
                                                       " simulates the adopted set)",
}


def _readme_jobs(wd, study_commands: bool):
    """The README's commands as (command, argv, cwd) in the folder ``wd`` (its config/ a copy
    of the repository's; results/ paths read as results_test/): the commands that need the
    finished study (``--report``, which reads its results) when ``study_commands``, the others
    otherwise."""
    jobs = []
    for c in _readme_commands():
        if c in NOT_RUN or c.startswith("python -m gearwalk adopt-set"):
            continue  # adopt-set writes into the package: the own-aircraft test covers its input
        args = c.split()
        if ("--report" in args) != study_commands:
            continue
        if args[0] == "snakemake":
            args = [a.replace("results/", "results_test/") for a in args[1:]]
            if "--configfile" in args:  # the test config first, the command's files over it
                i = args.index("--configfile")
                args.insert(i + 1, str(wd / "config" / "test.yaml"))
                cmd = [*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(wd), *args, "-n"]
            else:
                cmd = [*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(wd), *args,
                       "--configfile", str(wd / "config" / "test.yaml"), "-n"]
            if "--profile" in args:  # the SLURM profile: planned from the repository
                cmd = [*SNAKEMAKE, *args, "-n"]
            if "--report" in args:  # writes report.html from the study's results
                cmd = cmd[:-1]
        else:
            cmd = [sys.executable, *args[1:]]
        jobs.append((c, cmd, ROOT if "--profile" in args else wd))
    return jobs


def _run_side_by_side(jobs):
    """Run ``jobs`` three at a time (each is mostly a Python start-up: one at a time they
    took a minute), the commands that read another's output (``inspect run.parquet``,
    ``compare base run``) after the rest; assert each succeeds; the commands run."""
    from concurrent.futures import ThreadPoolExecutor

    def run_one(job):
        c, cmd, cwd = job
        return c, subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=cwd)

    ran = []
    reads = [j for j in jobs if " inspect " in j[0] or " compare " in j[0]]
    with ThreadPoolExecutor(max_workers=3) as pool:
        for phase in ([j for j in jobs if j not in reads], reads):
            for c, r in pool.map(run_one, phase):
                assert r.returncode == 0, f"{c}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
                ran.append(c)
    return ran


# needs no finished study, so it runs beside the small study's worker: every snakemake
# command of the README parses and plans (dry run) on the small config in a folder of its own,
# and every command-line call runs as written there
@pytest.mark.xdist_group("readme_commands")
def test_readme_commands_run_as_written(tmp_path):
    wd = tmp_path / "readme"
    shutil.copytree(ROOT / "config", wd / "config")
    cmds = _readme_commands()
    assert any(c.startswith("snakemake") for c in cmds) and any("gearwalk simulate" in c for c in cmds)
    jobs = _readme_jobs(wd, study_commands=False)
    ran = _run_side_by_side(jobs)
    assert len(ran) == len(jobs) >= 8, ran  # (the README's short quick start and API)
    for c in ran:  # what a command says it writes is there
        args = c.split()
        for flag in ("--out", "--plot"):
            if flag in args:
                assert (wd / args[args.index(flag) + 1]).exists(), c
    assert not (wd / "results_test").exists()  # dry runs: nothing made


def test_readme_commands_that_need_the_study(study):
    # the README's `snakemake --report` as written, on the finished small study; forcing a
    # stage by the README's command plans that stage (the alias alone would not)
    ran = _run_side_by_side(_readme_jobs(study, study_commands=True))
    assert ran == ["snakemake --report"]
    assert (study / "report.html").stat().st_size > 10000
    plan = planned(study, "-f", "results_test/optimisation/feedback/optimum.json")
    assert plan.get("optimise") == 1
    assert planned(study, "-f", "sensitivity") == {"sensitivity": 1}
    assert {"sensitivity", "report"} <= set(planned(study, "-R", "sensitivity"))


def test_load_study_opens_the_small_study_and_finds_what_is_missing_or_stale(study, tmp_path):
    import os
    import time

    import gearwalk as gw
    from gearwalk.io import ResultFileError

    s = gw.load_study(study / "results_test")
    assert s.missing == [] and s.stale == [] and set(s.stages["state"]) == {"done"}
    assert s.report == study / "results_test" / "report" / "report.html"
    assert s.summary["counts"]["reproduced"] >= 1 and "Study(" in repr(s)
    doe = s["doe/responses"]
    assert doe.attrs["gearwalk"]["units"]["K_p"] == "MPa" and len(doe) == 40
    assert doe.equals(read_parquet(study / "results_test" / "doe" / "responses.parquet"))
    t2 = s["validation/table2.csv"]
    assert t2.attrs["gearwalk"]["units"] and "quantity" in t2.columns
    assert isinstance(s["identification/summary"], dict)
    assert "doe/responses" in s.files("parquet") and "validation/table2" in s.files("csv")
    with pytest.raises(KeyError, match="no such result"):
        s["doe/nothing"]
    with pytest.raises(ResultFileError, match="no such results folder"):
        gw.load_study(tmp_path / "nowhere")
    # a copy: the DOE made again after the sensitivity (stale), the GSA's indices gone
    wd = tmp_path / "copy"
    shutil.copytree(study / "results_test", wd)
    later = time.time() + 5
    os.utime(wd / "doe" / "responses.parquet", (later, later))
    (wd / "gsa" / "indices.csv").unlink()
    s = gw.load_study(wd)
    assert s.missing == ["gsa"] and "sensitivity" in s.stale and "doe" not in s.stale


def test_tutorial_notebook_runs(study, tmp_path, monkeypatch):
    """docs/tutorial.ipynb, executed on the small study: every cell runs, its figures are
    drawn (the rendered notebook is the README's gallery)."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(ROOT / "docs" / "tutorial.ipynb", as_version=4)
    for cell in nb.cells:  # run from a clean slate: the committed outputs are the gallery's
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    monkeypatch.setenv("GEARWALK_TUTORIAL_RESULTS", str(study / "results_test"))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    NotebookClient(nb, timeout=240, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 3
    text = "".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") for o in outputs)
    assert "Study(" in text and "'K_p': ('MPa', 'MPa')" in text
