"""Command line, parameter files and config checks."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from gearwalk.calibration import fixed_inertias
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


def test_config_baseline_matches_package_defaults():
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    d = default_parameters()
    for k, v in cfg["model"].items():
        assert d[k] == v, k
    assert fixed_inertias(d) == pytest.approx({k: d[k] for k in ("J1", "J2", "J_wl")}, rel=1e-3)
    assert d["P_m"] > 10.0  # the DOE's largest P_x
    check_config(cfg)


@pytest.mark.parametrize("patch,needle", [
    ({"model": {"k_t": -1.0}}, "model: parameter 'k_t'"),
    ({"model": {"foo": 1.0}}, "unknown parameter 'foo'"),
    ({"calibration": {"bounds": {"P_m": [30.0, 11.0]}}}, "calibration.bounds.P_m: range [30.0, 11.0] is inverted"),
    ({"calibration": {"bounds": {"k_x": [1.0, 2.0]}}}, "calibration.bounds.k_x: unknown parameter"),
])
def test_config_errors_name_the_key(patch, needle):
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    for sec, val in patch.items():
        cfg[sec] = {**cfg[sec], **val}
    with pytest.raises(ConfigError) as exc:
        check_config(cfg)
    assert needle in str(exc.value)


def test_resolve_returns_plain_values():
    p = resolve({"K_p": 3})
    assert type(p["K_p"]) is float and p["b"] is None
