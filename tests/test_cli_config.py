"""Command line, parameter files and config checks."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from gearwalk.identification import evaluate_values, fixed_inertias, fixed_form
from gearwalk.config import ConfigError, check_config
from gearwalk.io import read_metadata
from gearwalk.parameters import default_parameters, resolve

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


def _merged(*names):
    cfg = {}
    for n in names:
        for k, v in yaml.safe_load((ROOT / "config" / n).read_text()).items():
            cfg[k] = {**cfg.get(k, {}), **v} if isinstance(v, dict) else v
    return cfg


def test_table2_calibration_config_is_the_package_defaults():
    # the first study's model: the package defaults, reachable as a named config
    cfg = _merged("config.yaml", "table2_calibration.yaml")
    d = default_parameters()
    for k, v in resolve(cfg["model"]).items():
        assert d[k] == v, k
    assert fixed_inertias(d) == pytest.approx({k: d[k] for k in ("J1", "J2", "J_wl")}, rel=1e-3)
    check_config(cfg)


def test_study_model_is_the_identified_form_and_meets_the_targets():
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    check_config(cfg)
    model = resolve(cfg["model"])
    assert model["P_m"] > 10.0  # the DOE's largest P_x
    form = cfg["identification"]["forms"]["identified"]
    for k, v in form["options"].items():
        assert model[k] == v, k
    for k, (lo, hi) in form["free"].items():
        assert lo <= model[k] <= hi, k
    # the config's (rounded) values meet every published target
    scores, tables, _ = evaluate_values(fixed_form("config", cfg["model"]), [{}])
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


def test_resolve_returns_plain_values():
    p = resolve({"K_p": 3})
    assert type(p["K_p"]) is float and p["b"] is None
