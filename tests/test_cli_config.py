"""Command line, parameter files and config checks."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import gearwalk as gw
from gearwalk import sets
from gearwalk.app.config import ConfigError, check_config, study_model
from gearwalk.definitions.parameters import ParameterError, default_parameters
from gearwalk.identification import evaluate_values, fixed_form, fixed_inertias
from gearwalk.io import read_metadata
from gearwalk.sets import resolve

ROOT = Path(__file__).resolve().parents[1]


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "gearwalk", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_cli_simulate_prints_and_saves(tmp_path):
    out = tmp_path / "run.parquet"
    png = tmp_path / "run.png"
    r = run("simulate", "--set", "K_p=500", "--set", "runway=wet", "--out", str(out),
            "--plot", str(png), "--json")
    assert r.returncode == 0, r.stderr
    crit = json.loads(r.stdout)
    assert crit["status"] == "ok" and crit["x_f"] > 0
    meta = read_metadata(out)
    assert meta["parameters"]["K_p"] == 500.0 and meta["parameters"]["runway"] == "wet"
    assert meta["units"]["M_b"] == "N*m"
    assert png.stat().st_size > 10000
    r = run("inspect", str(out))
    assert r.returncode == 0 and "status" in r.stdout and "lambda" in r.stdout


@pytest.mark.parametrize("arg,needle", [
    ("K_q=1", "unknown parameter 'K_q'"),
    ("K_p=abc", "not a number"),
    ("m1=-5", "'m1': value -5.0 is out of range"),
    ("k_s=-1", "'k_s'"),
    ("runway=snow", "allowed: one of 'dry', 'wet', 'icy'"),
])
def test_cli_bad_input_fails_and_writes_nothing(tmp_path, arg, needle):
    out = tmp_path / "x.parquet"
    r = run("simulate", "--set", arg, "--out", str(out), "--plot", str(tmp_path / "x.png"))
    assert r.returncode != 0
    assert needle in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_cli_params_not_a_file_and_unverified_parquet(tmp_path):
    import os

    import pandas as pd

    r = run("simulate", "--params", str(tmp_path))
    assert r.returncode == 2 and f"{tmp_path}: is a directory; allowed: a YAML file" in r.stderr
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    r = run("simulate", "--params", str(fifo))
    assert r.returncode == 2 and "not a regular file (a pipe or device)" in r.stderr
    plain = tmp_path / "plain.parquet"
    pd.DataFrame({"a": [1.0, 2.0]}).to_parquet(plain)
    r = run("inspect", str(plain))
    assert r.returncode == 0 and "UNVERIFIED: no gearwalk metadata" in r.stdout
    assert set(tmp_path.iterdir()) == {fifo, plain}  # nothing else written


def test_cli_inspect_reads_every_kind_of_result(tmp_path):
    """``inspect`` names the kind of a CSV (with its units file and its provenance), a JSON
    result and a units file, and says when a CSV was edited after it was written."""
    import pandas as pd

    from gearwalk.io import write_csv, write_json

    csv, js = tmp_path / "table2.csv", tmp_path / "summary.json"
    write_csv(pd.DataFrame({"K_p": [105.0, 110.0], "x_f": [481.5, 492.0]}), csv, index=False)
    write_json({"lambda_max": 0.0615, "cases": ["a", "b"]}, js)
    r = run("inspect", str(csv))
    assert r.returncode == 0, r.stderr
    assert "CSV table, 2 rows x 2 columns; units from table2.units.json" in r.stdout
    assert "verified: its bytes match" in r.stdout
    assert [ln.split() for ln in r.stdout.splitlines() if ln.startswith("  K_p")][0][-1] == "MPa"
    assert [ln.split() for ln in r.stdout.splitlines() if ln.startswith("  x_f ")][0][-1] == "m"
    r = run("inspect", str(js))
    assert r.returncode == 0, r.stderr
    assert "JSON result, 2 keys" in r.stdout and "content matches its digest" in r.stdout
    assert "lambda_max: 0.0615" in r.stdout
    r = run("inspect", str(tmp_path / "table2.units.json"))
    assert r.returncode == 0 and "the units of table2.csv" in r.stdout and '"MPa"' in r.stdout
    csv.write_text(csv.read_text().replace("481.5", "481.6"))
    r = run("inspect", str(csv))
    assert r.returncode == 0 and "CHANGED: its bytes do not match" in r.stdout
    plain = tmp_path / "plain.csv"
    plain.write_text("a,b\n1,2\n")
    r = run("inspect", str(plain))
    assert r.returncode == 0 and "UNVERIFIED: no provenance file" in r.stdout
    r = subprocess.run(f"{sys.executable} -m gearwalk inspect {csv} | head -1", shell=True,
                       capture_output=True, text=True)
    assert r.stderr == "" and r.stdout.startswith(str(csv))  # a closed pipe is no error


def _merged(*names):
    cfg = {}
    for n in names:
        for k, v in yaml.safe_load((ROOT / "config" / n).read_text()).items():
            cfg[k] = {**cfg.get(k, {}), **v} if isinstance(v, dict) else v
    return cfg


def test_table2_calibration_config_is_the_package_base():
    # the first study's model: the package base values, reachable as a named config and as
    # the parameter set table2_calibration
    cfg = _merged("config.yaml", "table2_calibration.yaml")
    d = default_parameters()
    for k, v in study_model(cfg["model"]).items():
        assert d[k] == v, k
    assert resolve({}, "table2_calibration") == d
    assert fixed_inertias(d) == pytest.approx({k: d[k] for k in ("J1", "J2", "J_wl")}, rel=1e-3)
    check_config(cfg)


def test_study_model_is_the_identified_form_and_meets_the_targets():
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    check_config(cfg)
    model = study_model(cfg["model"])
    assert model["P_m"] > 10.0  # the DOE's largest P_x
    form = cfg["identification"]["forms"]["identified"]
    for k, v in form["options"].items():
        assert model[k] == v, k
    for k, (lo, hi) in form["free"].items():
        assert lo <= model[k] <= hi, k
    # the config's (rounded) values meet every published target
    scores, tables, _ = evaluate_values(fixed_form("config", model), [{}])
    assert scores[0]["meets"], scores[0]
    assert scores[0]["n_met"] == 28


@pytest.mark.parametrize("patch,needle", [
    ({"model": {"k_t": -1.0}}, "model: parameter 'k_t'"),
    ({"model": {"foo": 1.0}}, "unknown parameter 'foo'"),
    ({"identification": {"forms": {"x": {"free": {"P_m": [30.0, 11.0]}}}}},
     "identification.forms.x.free.P_m: range [30.0, 11.0] is inverted"),
    ({"identification": {"forms": {"x": {"free": {"k_x": [1.0, 2.0]}}}}},
     "identification.forms.x.free.k_x: unknown parameter"),
    ({"identification": {"forms": {"x": {"options": {"valve": "third"}, "free": {"P_m": [11.0, 12.0]}}}}},
     "identification.forms.x.options: parameter 'valve'"),
    ({"identification": {"forms": {"x": {"free": {"P_m": [11.0, 12.0]}, "start": {"P_m": 20.0}}}}},
     "identification.forms.x.start.P_m: value 20.0 is outside its range"),
])
def test_config_errors_name_the_key(patch, needle):
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    for sec, val in patch.items():
        cfg[sec] = {**cfg[sec], **val}
        if sec == "identification":
            cfg[sec]["forms"] = {**yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
                                 [sec]["forms"], **val["forms"]}
    with pytest.raises(ConfigError) as exc:
        check_config(cfg)
    assert needle in str(exc.value)


def test_config_model_package_default_and_simulate_agree():
    # one model: the config's model (its preset and overrides), the package's default
    # parameter set and gearwalk.simulate() without arguments are the same parameter set
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    assert cfg["model"]["preset"] == sets.DEFAULT
    model = study_model(cfg["model"])
    assert model == resolve({}, sets.DEFAULT)
    assert gw.simulate(model, model=None).params == gw.simulate().params == model
    # (with_inputs=False: the override columns differ by construction, {} against all)
    assert gw.simulate_batch([{}], with_inputs=False).drop(columns="run_time").equals(
        gw.simulate_batch([model], model=None, with_inputs=False).drop(columns="run_time"))


def test_parameter_sets_name_a_source_for_every_value():
    assert {"identified", "table2_calibration"} <= set(sets.available())
    for name in sets.available():
        ps = sets.load(name)
        assert ps.own and all(ps.sources[k].strip() for k in ps.own), name
        resolve({}, name)  # every set is a valid model
    with pytest.raises(ParameterError, match="parameter set 'nope' is not known"):
        resolve({}, "nope")


def test_parameter_set_file_round_trip_and_bad_files(tmp_path):
    own = {"P_m": 12.0, "controller_start": "touchdown", "I_max": None}
    src = {k: "test" for k in own}
    path = sets.write(tmp_path / "mine.yaml", "mine", "a test set", own, src)
    ps = sets.read(path)
    assert ps.own == own and ps.base == "table2_calibration"
    bad = tmp_path / "bad.yaml"
    bad.write_text("values: {P_m: {value: 12.0}}\n")
    with pytest.raises(ParameterError, match="'P_m' needs a value and a source"):
        sets.read(bad)
    bad.write_text("values: {P_q: {value: 1.0, source: x}}\n")
    with pytest.raises(ParameterError, match="unknown parameter 'P_q'"):
        sets.read(bad)
    bad.write_text("values: {P_m: {value: -1.0, source: x}}\n")
    with pytest.raises(ParameterError, match="'P_m': value -1.0 is out of range"):
        sets.read(bad)


def test_resolve_returns_plain_values():
    p = resolve({"K_p": 3})
    assert type(p["K_p"]) is float and p["b"] is None


def test_cli_compare_two_runs_and_plot_titles(tmp_path):
    from gearwalk.app.cli import _title
    from gearwalk.io import read_metadata

    assert _title({}, "identified") == "identified (the parameter set as it is)"
    assert _title({"K_p": 500.0, "runway": "wet"}, "identified") == (
        "identified with K_p = 500, runway = wet")
    a, b = tmp_path / "a.parquet", tmp_path / "b.parquet"
    assert run("simulate", "--out", str(a)).returncode == 0
    assert run("simulate", "--set", "K_p=500", "--out", str(b)).returncode == 0
    png = tmp_path / "cmp.png"
    r = run("compare", str(a), str(b), "--plot", str(png))
    assert r.returncode == 0, r.stderr
    ca, cb = read_metadata(a)["criteria"], read_metadata(b)["criteria"]
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("lambda_max "))
    assert line.split()[1] == "rad"
    assert line.split()[-2] == f"{100 * (cb['lambda_max'] / ca['lambda_max'] - 1):+.1f}"
    diff = r.stdout.split("parameters that differ:")[1].split()
    assert diff == ["K_p", "105.0", "500.0"]
    assert png.stat().st_size > 10000
    r = run("compare", str(a), str(tmp_path / "nope.parquet"))
    assert r.returncode == 2 and "nope.parquet: no such file" in r.stderr
    r = run("compare", str(a), str(tmp_path))  # a folder is named as one (the audit's case)
    assert r.returncode == 2 and "is a directory; allowed: a Parquet file" in r.stderr


def test_reading_the_snakefile_imports_no_scipy_stats_nor_matplotlib():
    # what workflow/rules/common.smk runs whenever Snakemake reads the Snakefile (every
    # snakemake call, dry runs too): the schema, the config checks and warnings, the result
    # check; scipy.stats alone was 1.5-2.5 s of every call, matplotlib is 1 s more
    code = (
        "import sys, yaml\n"
        "from gearwalk.app.config import (check_config, plausibility_warnings, schema_errors,\n"
        "                             study_model, without_removed)\n"
        "from gearwalk.io import verify_results\n"
        f"cfg = yaml.safe_load(open({str(ROOT / 'config' / 'config.yaml')!r}))\n"
        f"assert not schema_errors(cfg, {str(ROOT / 'workflow' / 'schemas' / 'config.schema.yaml')!r})\n"
        "cfg = without_removed(cfg)\n"
        "check_config(cfg)\n"
        "plausibility_warnings(cfg)\n"
        "study_model(cfg['model'])\n"
        "heavy = sorted(m for m in ('scipy.stats', 'scipy.optimize', 'matplotlib', 'pymoo')\n"
        "               if m in sys.modules)\n"
        "print(','.join(heavy))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "", f"imported while reading the Snakefile: {r.stdout.strip()}"


def test_cli_help_is_plain_text_and_lists_every_command():
    r = run("--help")
    assert r.returncode == 0
    names = ("simulate", "compare", "params", "sets", "adopt-set", "inspect", "readme")
    listed = [ln.split()[0] for ln in r.stdout.split("commands:")[1].splitlines()[2:]
              if ln.startswith("    ") and not ln.startswith("      ")]
    assert sorted(listed) == sorted(names), listed
    assert "``" not in r.stdout and ":func:" not in r.stdout
    for name in names:
        r = run(name, "--help")
        assert r.returncode == 0 and "``" not in r.stdout, name
