"""The project's bad-input catalogue: every case ends in a clear error naming the key or file.

Each case: the config value, parameter, result file or command line that once crashed late
or passed silently, and the message it must now give. Config cases are checked at workflow
start (``check_config``), before any job runs; the workflow-level cases (a corrupt DOE
chunk regenerated, missing primary outputs rebuilt) are in ``test_workflow.py``.
"""

import copy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

import gearwalk as gw
from gearwalk.config import ConfigError, check_config
from gearwalk.io import ResultFileError, read_parquet, write_parquet
from gearwalk.parameters import ParameterError, resolve

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def config_with(path: str, value):
    """The study config with ``a.b.c`` set to ``value`` (``...`` deletes the key)."""
    cfg = copy.deepcopy(CONFIG)
    *keys, last = path.split(".")
    node = cfg
    for k in keys:
        node = node[k]
    if value is ...:
        del node[last]
    else:
        node[last] = value
    return cfg


def schema_errors(cfg):
    """The JSON schema's verdict (what Snakemake's validate() says at start)."""
    import jsonschema

    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    return [e.message for e in jsonschema.Draft202012Validator(schema).iter_errors(cfg)]


# --- 1. config gaps, checked at start ------------------------------------------------------

CONFIG_CASES = [
    ("nsga2.t_max", 0.5, "nsga2.t_max: value 0.5 must exceed t_brake"),
    ("model.t_max", 1.0e7, "'t_max', 'dt_ctrl'"),
    ("model.dt_ctrl", 1.0e-7, "'dt'"),
    ("model.v_0", 1.0e-6, "v_stop"),
    ("model.v_stop", 100.0, "v_stop"),
    ("model.dt", 1.0e-7, "parameter 'dt'"),
    ("criteria.f_low", 20.0, "f_low"),
    ("doe.ranges", {"P_0": [0.0, 8.29], "P_x": [8.0, 8.31]}, "doe.ranges: corner"),
    ("doe.n_samples", 5, "doe.n_samples"),
    ("optimisation.cases.feedback.start", {"K_p": 5000.0}, "optimisation.cases.feedback.start.K_p"),
    ("optimisation.cases.feedback.start", {"K_q": 1.0}, "optimisation.cases.feedback.start.K_q"),
    ("optimisation.cases.feedforward.start", {}, "optimisation.cases.feedforward.start.b"),
    ("robustness.figure_design", "nowhere", "robustness.figure_design"),
]


@pytest.mark.parametrize("path,value,needle", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_config_gap_is_caught_at_start(path, value, needle):
    cfg = config_with(path, value)
    msgs = schema_errors(cfg)
    if not msgs:
        with pytest.raises(ConfigError) as exc:
            check_config(cfg)
        msgs = [str(exc.value)]
    assert any(needle in m for m in msgs), msgs


@pytest.mark.parametrize("path", ["nsga2.variables", "doe.ranges"])
def test_empty_mappings_are_rejected_by_the_schema(path):
    msgs = schema_errors(config_with(path, {}))
    assert msgs, path


def test_unknown_top_level_key_is_rejected():
    cfg = copy.deepcopy(CONFIG)
    cfg["doee"] = {"n_samples": 3}
    assert any("doee" in m for m in schema_errors(cfg))


def test_too_few_samples_for_the_quadratic_fall_back_to_linear_with_a_warning():
    from gearwalk.sensitivity import contributions

    rng = np.random.default_rng(0)
    ranges = {f"p{i}": [0.0, 1.0] for i in range(4)}
    df = pd.DataFrame({k: rng.uniform(0, 1, 15) for k in ranges})
    df["y"] = df["p0"] + rng.normal(0, 0.01, 15)
    df["status"] = "ok"
    r = contributions(df, ranges, outputs=("y",), model="auto", bootstrap=0)
    assert r.fits.loc[0, "model"] == "linear"
    assert any("quadratic" in w for w in r.warnings)


# --- parameters and simulator --------------------------------------------------------------

@pytest.mark.parametrize("over,needle", [
    ({"v_stop": 100.0}, "v_stop"),
    ({"t_max": 1.0e7}, "'t_max'"),
    ({"dt_ctrl": 1.0e-7, "dt": 1.0e-7}, "'dt_ctrl'"),
    ({"dt": 1.0e-7}, "'dt'"),
])
def test_parameters_that_cannot_run_are_rejected(over, needle):
    with pytest.raises(ParameterError, match=needle):
        resolve(over)


def test_a_run_that_stops_before_braking_has_its_own_status():
    # the tyre's spin-up at touchdown takes the last 4 mm/s before the brakes come on
    r = gw.simulate({"v_0": 1.004, "v_stop": 1.0})
    assert r.status == "no_braking"
    c = gw.criteria(r)
    assert c["status"] == "no_braking" and np.isnan(c["lambda_max"])


def test_memory_follows_the_simulated_time_not_the_allowed_time():
    # 1000 s allowed; the landing stops after ~12 s: the record holds ~12 s, not 1000 s
    r = gw.simulate({"t_max": 1000.0})
    assert r.status == "ok" and r.series.shape[0] < 20000
    # a run that never stops grows its record to the allowed time
    long = gw.simulate({"runway": "frictionless", "t_max": 300.0})
    assert long.status == "t_max" and long.series.shape[0] == 300001


# --- 2. results on disk --------------------------------------------------------------------

def test_truncated_or_flipped_parquet_is_named(tmp_path):
    p = tmp_path / "chunk_0.parquet"
    write_parquet(pd.DataFrame({"sample_id": [0, 1], "x_f": [480.0, 490.0]}), p)
    data = p.read_bytes()
    p.write_bytes(data[:-40])
    with pytest.raises(ResultFileError, match="chunk_0.parquet"):
        read_parquet(p)
    b = bytearray(data)
    b[data.index(np.float64(490.0).tobytes())] ^= 0x10  # a bit of a stored value
    p.write_bytes(bytes(b))
    with pytest.raises(ResultFileError, match="chunk_0.parquet"):
        read_parquet(p)


# --- 4. the command line -------------------------------------------------------------------

def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "gearwalk", *args], capture_output=True,
                          text=True, cwd=cwd)


def one_line_error(r):
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("kind", ["directory", "readonly", "under_a_file", "bad_plot_ext",
                                  "readonly_plot", "repeated_set"])
def test_simulate_refuses_bad_outputs_before_simulating(tmp_path, kind):
    ro = Path("/proc")  # read-only even for root (a chmod 500 folder is not, for root)
    f = tmp_path / "file.txt"
    f.write_text("x")
    args = {
        "directory": ["--out", str(tmp_path)],
        "readonly": ["--out", str(ro / "gearwalk-run.parquet")],
        "under_a_file": ["--out", str(f / "run.parquet")],
        "bad_plot_ext": ["--plot", str(tmp_path / "run.xyz")],
        "readonly_plot": ["--plot", str(ro / "gearwalk-run.png")],
        "repeated_set": ["--set", "K_p=1", "--set", "K_p=2"],
    }[kind]
    before = sorted(tmp_path.rglob("*"))
    r = cli("simulate", *args)
    one_line_error(r)
    assert sorted(tmp_path.rglob("*")) == before  # nothing written, no temp file left


@pytest.mark.parametrize("kind", ["csv", "json", "truncated", "flipped", "empty", "directory",
                                  "bad_metadata", "devnull", "missing"])
def test_inspect_gives_a_one_line_error(tmp_path, kind):
    good = tmp_path / "good.parquet"
    write_parquet(pd.DataFrame({"x_f": [481.5, 492.25]}), good)
    data = good.read_bytes()
    target = tmp_path / f"{kind}.parquet"
    if kind == "csv":
        target = tmp_path / "a.csv"
        target.write_text("a,b\n1,2\n")
    elif kind == "json":
        target = tmp_path / "a.json"
        target.write_text('{"a": 1}')
    elif kind == "truncated":
        target.write_bytes(data[: len(data) // 2])
    elif kind == "flipped":
        b = bytearray(data)
        b[data.index(np.float64(492.25).tobytes()) + 3] ^= 0x04  # a bit of a stored value
        target.write_bytes(bytes(b))
    elif kind == "empty":
        target.write_bytes(b"")
    elif kind == "directory":
        target = tmp_path
    elif kind == "bad_metadata":
        import pyarrow as pa
        import pyarrow.parquet as pq

        t = pa.table({"x": [1.0]}).replace_schema_metadata({b"gearwalk": b"{not json"})
        pq.write_table(t, target)
    elif kind == "devnull":
        target = Path("/dev/null")
    elif kind == "missing":
        target = tmp_path / "nope.parquet"
    one_line_error(cli("inspect", str(target)))
