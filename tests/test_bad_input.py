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
from gearwalk.app.config import ConfigError, check_config
from gearwalk.definitions.parameters import ParameterError
from gearwalk.io import ResultFileError, read_parquet, write_csv, write_json, write_parquet
from gearwalk.sets import resolve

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
    """The JSON schema's verdict, as the workflow prints it at start (each names its key)."""
    from gearwalk.app.config import schema_errors as errors

    return errors(cfg, ROOT / "workflow" / "schemas" / "config.schema.yaml")


# --- 1. config gaps, checked at start ------------------------------------------------------

CONFIG_CASES = [
    ("nsga2.t_max", 0.5, "nsga2.t_max: value 0.5: parameter 't_max': value 0.5 must exceed "
                         "t_brake"),
    # too large: said as what it is (it said "must exceed t_brake" before)
    ("nsga2.t_max", 1.0e5, "nsga2.t_max: value 100000: parameters 't_max', 'dt_ctrl'"),
    # beyond the series' Nyquist frequency: every high-frequency amplitude would be 0
    ("criteria.f_high", 5000.0, "criteria.f_high: value 5000 Hz is not below the Nyquist "
                                "frequency 500 Hz"),
    # a pattern search that would stop before its first poll
    ("optimisation.pattern_search", {"initial_step": 0.25, "min_step": 0.5,
                                     "max_evaluations": 10},
     "optimisation.pattern_search.min_step: value 0.5 is not below initial_step 0.25"),
    ("uncertain.pattern_search", {"initial_step": 0.1, "min_step": 0.1, "max_evaluations": 10},
     "uncertain.pattern_search.min_step: value 0.1 is not below initial_step 0.1"),
    # a NaN passes every minimum and maximum of the schema (its comparisons are false): it
    # crashed the sensitivity stage, and an x_f limit of NaN made every design infeasible
    ("sensitivity.confidence", float("nan"), "sensitivity.confidence: value nan is not a "
                                             "finite number"),
    ("nsga2.x_f_limit", float("nan"), "nsga2.x_f_limit: value nan is not a finite number"),
    ("uncertain.k", float("inf"), "uncertain.k: value inf is not a finite number"),
    ("nsga2.variables", {"K_p": [10.0, float("nan")]}, "nsga2.variables.K_p[1]: value nan"),
    # a oneOf's fault named where it is ("is not valid under any of the given schemas" said
    # nothing)
    ("optimisation.cases.feedback.constraints", [{"criterion": "x_f", "max": 0.0, "of": "x_f"}],
     "optimisation.cases.feedback.constraints.0.max: 0.0 is less than or equal to the "
     "minimum of 0"),
    # '~' is not expanded (a folder named '~' appeared); the package's own folders
    ("results_dir", "~/gw", "results_dir: value '~/gw' starts with '~'"),
    ("results_dir", str(ROOT / "src" / "r"), "the workflow's own files"),
    # a folder os.access calls writable (as root) where no file can be made
    ("results_dir", "/proc/gearwalk_results", "results_dir: value '/proc/gearwalk_results' "
                                              "cannot be written"),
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
    # the NSGA-II's own constraints: a criterion that is none crashed the stage after
    # Snakemake had deleted the previous front
    ("nsga2.constraints", [{"criterion": "A_nope", "max": 0.5, "of": "A_lambda_max"}],
     "nsga2.constraints[0].criterion: value 'A_nope' is not a criterion"),
    ("robustness.runways", ["dry", "wet", "dry"], "robustness.runways"),
    ("robustness.sink_speeds", [0.5, 2.0, 0.5], "robustness.sink_speeds"),
    ("uncertain.sink_speeds", [0.5, 0.5], "uncertain.sink_speeds"),
    ("results_dir", __file__, "results_dir: value"),
    ("results_dir", str(Path(__file__) / "results"), "lies under the file"),
    ("identification.forms", {k: None for k in CONFIG["identification"]["forms"]},
     "identification.forms: every form was removed"),
    # 13 ranges (beyond the exhaustive corner check's 12): the crossing of P_0 and P_x is
    # still found, by the pairwise corners
    ("doe.ranges", {"P_0": [0.0, 8.29], "P_x": [8.0, 8.31],
                    **{k: [0.99 * v, 1.01 * v] for k, v in resolve().items()
                       if k in ("l0", "l1", "l2", "M", "m1", "m2", "m_w", "J1", "J2", "k_s",
                                "c_s")}}, "doe.ranges: corner"),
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
    assert msgs == [f"{path}: {{}} should be non-empty"]


def test_suspicious_values_are_warned_about_not_refused():
    from gearwalk.app.config import plausibility_warnings

    assert plausibility_warnings(CONFIG) == []
    cfg = config_with("model.sink_speed", 30.0)
    cfg["model"]["v_stop"] = 60.0
    cfg["robustness"]["sink_speeds"] = [0.5, 12.0]
    check_config(cfg)  # runs: these are numbers the physics accepts
    w = plausibility_warnings(cfg)
    assert [m.split(":")[0] for m in w] == ["model.sink_speed", "model.v_stop",
                                           "robustness.sink_speeds"]
    assert "value 30 is outside 0-3.7" in w[0] and "value 12 is outside" in w[2]


def test_more_suspicious_values_are_warned_about(tmp_path):
    # g and R_w, the ends of searched ranges, evidence limits beyond the reference's
    # statements, and a reference's optimum that is no case of the config
    from gearwalk.app.config import plausibility_warnings

    cfg = config_with("model.g", 1000.0)
    cfg["model"]["R_w"] = 100.0
    cfg["doe"]["ranges"]["sink_speed"] = [0.0, 50.0]
    cfg["optimisation"]["cases"]["feedback"]["variables"]["sink_speed"] = [0.1, 60.0]
    cfg["identification"]["evidence"]["limits"]["b_statements"] = 500
    cfg["optimisation"]["cases"]["feedforward"] = None  # removed: the paper's Table 6 remains
    w = plausibility_warnings(cfg)
    keys = [m.split(":")[0] for m in w]
    assert keys == ["model.g", "model.R_w", "doe.ranges.sink_speed",
                    "optimisation.cases.feedback.variables.sink_speed",
                    "identification.evidence.limits.b_statements", "reference_data"], w
    assert "value 1000 is outside 9.7-9.9" in w[0] and "value 50 is outside 0-3.7" in w[2]
    assert "value 500 exceeds the 50 statements of the reference (the paper); capped at 50" in w[4]
    assert "optima feedforward of the paper are no optimisation case" in w[5]


def test_the_command_line_warns_about_suspicious_values(capsys):
    from gearwalk.app.cli import main

    assert main(["simulate", "--set", "g=20", "--set", "t_max=3"]) == 0  # in process: quick
    err = capsys.readouterr().err
    assert "warning: g: value 20 is outside 9.7-9.9" in err, err


def test_the_stopping_distance_bound_refuses_limits_no_design_meets():
    # the audit's nsga2.x_f_limit 0.01 and robust.x_f_factor 0.01 ran the whole stage to an
    # empty front, exit 0; no brake stops within v_0 t_brake + v_0^2 / (2 D g)
    from gearwalk.analysis.pareto import check_x_f_limit, stopping_bound

    p = resolve()
    bound = stopping_bound(p)
    assert bound == pytest.approx(p["v_0"] * p["t_brake"] + (p["v_0"] ** 2 - p["v_stop"] ** 2)
                                  / (2 * 0.8 * p["g"]))
    assert stopping_bound({**p, "runway": "icy"}) > 3 * bound
    check_x_f_limit("nsga2.x_f_limit", 1.25, 466.0, p)  # the study's
    check_x_f_limit("nsga2.x_f_limit", None, 466.0, p)  # no limit
    with pytest.raises(ValueError, match=r"nsga2.x_f_limit: value 0.01: x_f <= 0.01 x_f0 = 4.7 m"
                                         r", but no braking stops within 45\d.\d m on a dry"):
        check_x_f_limit("nsga2.x_f_limit", 0.01, 466.0, p)


def test_an_empty_front_is_refused_with_the_constraints_counts():
    from gearwalk.analysis.pareto import ParetoResult, require_front

    ev = pd.DataFrame({"x_f": [460.0, 470.0], "g_A_lambda": [-0.1, 0.2], "g_x_f": [0.5, 0.3],
                       "status": ["ok", "ok"]})
    empty = ParetoResult(ev.iloc[:0], ev, pd.DataFrame(), 0)
    with pytest.raises(ValueError, match=r"nsga2: none of 2 evaluated designs meets every "
                                         r"constraint \(A_lambda met by 1; x_f met by 0; "
                                         r"stopped \('ok'\) in 2\)"):
        require_front(empty, "nsga2")
    require_front(ParetoResult(ev.iloc[:1], ev, pd.DataFrame(), 0), "nsga2")  # not empty


def test_the_spectrogram_figure_draws_a_run_shorter_than_one_window(tmp_path):
    # v_stop near v_0: warned, then the validation's Fig. 6 crashed in pcolormesh
    from gearwalk.runplots import fig6

    t = np.arange(0.0, 1.3, 1.0e-3)
    df = pd.DataFrame({"t": t, "lambda": np.sin(t), "M_b": np.cos(t), "x_f": t})
    fig6(df, tmp_path / "fig6.png", t_brake=1.0)
    assert (tmp_path / "fig6.png").stat().st_size > 0


def test_a_baseline_braked_for_less_than_one_stft_window_is_refused():
    # v_stop near v_0 (warned): its reference amplitudes were 0, every limit of Eqs. 16-18
    # 0 / 0, and pymoo's tournament crashed comparing NaN
    from gearwalk.analysis.validation import run_baseline

    with pytest.raises(ValueError, match=r"braked run lasts 0.1\d s, shorter than one STFT "
                                         r"window of 512 samples \(0.512 s\)"):
        run_baseline({"v_stop": 76.0})


@pytest.mark.parametrize("over,needle", [
    ({"runway": "frictionless"}, "on a frictionless runway no brake can stop it"),
    ({"P_m": 1.0e6}, "hardly slowed since brake onset"),  # the audit's: it blamed t_max
])
def test_a_baseline_that_cannot_brake_names_the_brake_not_t_max(over, needle):
    from gearwalk.analysis.validation import run_baseline

    with pytest.raises(ValueError, match=needle):
        run_baseline(over)


def test_a_baseline_that_does_not_stop_is_refused_by_the_validation():
    # its unfinished x_f would become every stage's x_f0
    from gearwalk.analysis.validation import run_baseline

    with pytest.raises(ValueError, match=r"status 't_max' at t = 5.00 s.*model.t_max = 5 s"):
        run_baseline({"t_max": 5.0})


def test_unknown_top_level_key_is_rejected():
    cfg = copy.deepcopy(CONFIG)
    cfg["doee"] = {"n_samples": 3}
    assert any("doee" in m for m in schema_errors(cfg))


def test_too_few_samples_for_the_quadratic_fall_back_to_linear_with_a_warning():
    from gearwalk.analysis.sensitivity import contributions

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
                                  "bad_metadata", "devnull", "missing", "csv_binary",
                                  "json_truncated", "json_edited", "csv_units_corrupt"])
def test_inspect_gives_a_one_line_error(tmp_path, kind):
    good = tmp_path / "good.parquet"
    write_parquet(pd.DataFrame({"x_f": [481.5, 492.25]}), good)
    data = good.read_bytes()
    target = tmp_path / f"{kind}.parquet"
    if kind == "csv":  # a CSV named .parquet is read as Parquet: the error says so
        target.write_text("a,b\n1,2\n")
    elif kind == "json":
        target.write_text('{"a": 1}')
    elif kind == "csv_binary":
        target = tmp_path / "a.csv"
        target.write_bytes(b"\x00\xff\xfe" + data[:40])
    elif kind in ("json_truncated", "json_edited"):
        target = tmp_path / "a.json"
        write_json({"lambda_max": 0.0615, "x_f": 481.5}, target)
        text = target.read_text()
        target.write_text(text[: len(text) // 2] if kind == "json_truncated"
                          else text.replace("481.5", "481.6"))
    elif kind == "csv_units_corrupt":
        target = tmp_path / "a.csv"
        write_csv(pd.DataFrame({"x_f": [481.5]}), target, index=False)
        target.with_suffix(".units.json").write_text('{"x_f": "m"')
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


@pytest.mark.parametrize("text,needle", [
    ("table2: {x_f: {model: .nan}}", "table2.x_f.model: value nan"),
    ("table2: {x_f: {model: -430.0}}", "table2.x_f.model: value -430.0; allowed: a finite positive"),
    ("table2: {x_f: {model: '430'}}", "table2.x_f.model: value '430'"),
    ("table2: {x_f: {unit: m}}", "table2.x_f needs a 'model' value"),
    ("table2: {x_ff: {model: 430.0}}", "table2.x_ff: unknown quantity"),
    ("references: {x_f0: 0.0}", "references.x_f0: value 0.0"),
    ("references: {A_lambda0: 1.0}", "references.A_lambda0: unknown"),
    ("optima: {c: {x_f: 400.0}}", "optima.c needs lambda_max"),
    ("table7: [[1, 2, 3, 4, 0.0, 400]]", "table7[0][4]: value 0.0"),
    ("table3: [1, 2]", "table3 must be a mapping"),
    # the audit's: not YAML (a parser traceback before), a list, a name that is no text,
    # an optimum's unknown variable (crashed the identification), a negative contribution
    ("table2: [unclosed", "not valid YAML at line 3"),
    ("table3: {K_p: [-24.0, 13.6, 12.2, 12.7, 20.3, 16.6]}", "table3.K_p[0]: value -24.0; "
                                                             "allowed: a contribution >= 0"),
    ("table3: {K_q: [24.0, 13.6, 12.2, 12.7, 20.3, 16.6]}", "table3.K_q: unknown parameter"),
    ("optima: {c: {x_f: 400.0, lambda_max: 0.07, improvement: 1.0, variables: {zz: 1}}}",
     "optima.c.variables.zz: unknown parameter"),
    ("optima: {c: {x_f: 400.0, lambda_max: 0.07, improvement: 1.0, variables: {}}}",
     "optima.c.variables: value {}"),
    ("optima: {c: {x_f: 400.0, lambda_max: 0.07, variables: {K_p: 1.0}}}",
     "optima.c needs improvement"),
])
def test_reference_data_values_are_checked(tmp_path, text, needle):
    from gearwalk.definitions.paper import load_reference

    f = tmp_path / "ref.yaml"
    f.write_text("name: mine\n" + text + "\n")
    with pytest.raises(ValueError) as exc:
        load_reference(f)
    assert needle in str(exc.value) and str(f) in str(exc.value), str(exc.value)
    cfg = config_with("reference_data", str(f))  # the workflow refuses it at start
    with pytest.raises(ConfigError, match="reference_data"):
        check_config(cfg)


def test_paper_references_need_them_in_the_reference_file(tmp_path):
    # an empty reference file with references: paper recorded source 'paper' beside our own
    # baseline's x_f0, A_lambda_max0 and A_Mb_max0
    from gearwalk.app.config import plausibility_warnings

    f = tmp_path / "ref.yaml"
    f.write_text("{}\n")
    cfg = config_with("reference_data", str(f))
    check_config(cfg)  # references: self
    assert any("holds no table2, references, table3, optima or table7" in m
               for m in plausibility_warnings(cfg))
    cfg["optimisation"]["references"] = "paper"
    with pytest.raises(ConfigError, match=r"optimisation.references: value 'paper', but the "
                                          r"reference data .* has no x_f0, A_lambda_max0"):
        check_config(cfg)


def test_a_brake_pressure_no_brake_has_is_warned_about():
    from gearwalk.app.config import plausibility_warnings

    w = plausibility_warnings(config_with("model.P_m", 1.0e6))
    assert any(m.startswith("model.P_m: value 1e+06 is outside 5-40") for m in w), w


@pytest.mark.parametrize("name,needle", [
    ("../../evil", "is not a set name"),
    ("identified", "is a set the package has already"),
])
def test_adopt_set_refuses_paths_and_shipped_names(tmp_path, capsys, name, needle):
    from gearwalk import sets
    from gearwalk.app.cli import main

    before = sorted(p.name for p in sets.folder().iterdir())
    f = tmp_path / "mine.yaml"
    sets.load("identified").write(f)  # a valid set file (based on table2_calibration)
    assert main(["adopt-set", str(f), "--name", name]) == 2
    assert needle in capsys.readouterr().err
    assert sorted(p.name for p in sets.folder().iterdir()) == before  # nothing written


def test_adopt_set_refuses_a_base_chain_back_to_itself(tmp_path, capsys):
    # a set named table2_calibration on base table2_calibration made every later simulate
    # end in a RecursionError
    from gearwalk import sets
    from gearwalk.app.cli import main

    f = tmp_path / "mine.yaml"
    ps = sets.load("identified")
    sets.write(f, "identified", "loop", ps.own, ps.sources, base="identified")
    assert main(["adopt-set", str(f), "--force"]) == 2
    assert "base chain identified comes back to it" in capsys.readouterr().err


def test_a_reference_file_that_is_no_mapping_is_named(tmp_path):
    from gearwalk.definitions.paper import load_reference

    f = tmp_path / "ref.yaml"
    f.write_text("- a\n- b\n")
    with pytest.raises(ValueError, match=r"ref.yaml: holds a list; allowed: a mapping of "
                                         r"sections"):
        load_reference(f)
    f.write_text("name: [1, 2]\n")
    with pytest.raises(ValueError, match=r"ref.yaml: name: value \[1, 2\]; allowed: a text"):
        load_reference(f)


def test_regression_terms_counts_the_surfaces_coefficients():
    from gearwalk.app.config import regression_terms

    # linear: intercept + d; quadratic: + d squares + d (d - 1) / 2 interactions
    assert [regression_terms(d, "linear") for d in (1, 9)] == [2, 10]
    assert [regression_terms(d, "quadratic") for d in (1, 2, 9)] == [3, 6, 55]


CRIT = ("x_f, sigma_max, lambda_max, M_b_max, A_lambda, A_lambda_hf, A_Mb_hf, A_lambda_max, "
        "A_Mb_max, t_lambda_max, t_stop, torque_limited, releasing, sigma_mean")
CASES3 = "structure_feedback, feedback, feedforward"
EXACT_CASES = [
    ("doe.chunks", 1000, "doe.chunks: value 1000 exceeds doe.n_samples=500"),
    ("gsa.n_base", 12, "gsa.n_base: value 12 must be a power of two (the balance of the Sobol' "
                       "sequence)"),
    ("gsa.chunks", 100000, "gsa.chunks: value 100000 exceeds the design's 5632 runs"),
    ("robust.t_max", 0.5, "robust.t_max: value 0.5 (parameter 't_max': value 0.5 must exceed "
                          "t_brake=1.0)"),
    ("uncertain.case", "nowhere", f"uncertain.case: 'nowhere' is not an optimisation case; "
                                  f"allowed: {CASES3}"),
    ("uncertain.t_max", 0.5, "uncertain.t_max: parameter 't_max': value 0.5 must exceed "
                             "t_brake=1.0"),
    ("optimisation.cases", {"structure_feedback": None, "feedback": None, "feedforward": None},
     "optimisation.cases: every case was removed; allowed: at least one"),
    ("optimisation.cases.feedback.objective", "A_nope",
     f"optimisation.cases.feedback.objective: value 'A_nope' is not a criterion; allowed: {CRIT}"),
    ("optimisation.cases.feedback.constraints", [{"criterion": "x_f", "max": 1.0, "of": "x_nope"}],
     f"optimisation.cases.feedback.constraints[0].of: value 'x_nope' is not a criterion; "
     f"allowed: {CRIT}"),
    ("optimisation.cases.feedback.constraints",
     [{"criterion": "x_f", "max": 1.0}, {"criterion": "x_f", "max": 2.0}],
     "optimisation.cases.feedback.constraints: a criterion appears twice (['x_f', 'x_f']); "
     "allowed: one limit per criterion"),
    ("optimisation.cases.feedback.variables", {"K_p": [10.0, 20.0]},
     "optimisation.cases.feedback.start.K_p: the baseline's 105.0 is outside the range "
     "[10.0, 20.0]; give a start value inside it"),
    ("nsga2.center_case", "nowhere", f"nsga2.center_case: value 'nowhere' is not an optimisation "
                                     f"case; allowed: {CASES3} or null"),
    ("robustness.sink_speeds", [0.5, -1.0], "robustness.sink_speeds: parameter 'sink_speed': "
                                            "value -1.0 is out of range; allowed: a number >= 0 "
                                            "[m/s]"),
    ("robustness.runways", ["dry", "frictionless"], None),  # allowed by the model: runs
    ("identification.tradeoff.form", "nowhere",
     "identification.tradeoff.form: 'nowhere' is not a form; allowed: first_study, "
     "first_study_all, touchdown_scaled, identified, torque_lag, torque_lag_brake, both_lags, "
     "no_hysteresis (or tradeoff: null)"),
    ("identification.tradeoff.parameter", "K_q",
     "identification.tradeoff.parameter: 'K_q' is not a free value of form torque_lag; allowed: "
     "P_m, tau_torque, N_d, I_min, I_max, b_scale"),
    ("identification.tradeoff.values", [1.0e6],
     "identification.tradeoff.values: 1000000.0 is outside I_max's range [10.0, 300.0]"),
    ("identification.ensemble.cases", ["nowhere"],
     f"identification.ensemble.cases: 'nowhere' is not an optimisation case; allowed: {CASES3}"),
    ("identification.forms.first_study.options", {"runway": "snow"},
     "identification.forms.first_study.options: parameter 'runway': value 'snow' is not allowed; "
     "allowed: one of 'dry', 'wet', 'icy', 'frictionless'"),
    ("identification.forms.first_study.start", {"P_m": 12.0},
     "identification.forms.first_study.start: needs a value for every free parameter; missing "
     "N_d, sigma_m, tau_valve"),
    ("doe.ranges", {"K_p": [20.0, 10.0]},
     "doe.ranges.K_p: range [20.0, 10.0] is inverted or empty; need low < high"),
    ("doe.ranges", {"m1": [-5.0, 2.0]},
     "doe.ranges.m1: parameter 'm1': value -5.0 is out of range; allowed: a number > 0 [kg]"),
]


@pytest.mark.parametrize("path,value,message", EXACT_CASES,
                         ids=[f"{c[0]}-{i}" for i, c in enumerate(EXACT_CASES)])
def test_config_errors_in_full(path, value, message):
    cfg = config_with(path, value)
    assert schema_errors(cfg) == []
    if message is None:
        check_config(cfg)
        return
    with pytest.raises(ConfigError) as exc:
        check_config(cfg)
    assert str(exc.value) == message


def test_doe_size_and_unknown_range_messages():
    cfg = config_with("sensitivity.model", "quadratic")
    cfg["doe"]["n_samples"] = 60  # 55 terms + 5 = 60: one more sample needed
    with pytest.raises(ConfigError) as exc:
        check_config(cfg)
    assert str(exc.value) == ("doe.n_samples: value 60 is too few for the quadratic regression "
                              "of 9 parameters; allowed: more than 60 (its terms + 5)")
    cfg["doe"]["n_samples"] = 61
    check_config(cfg)
    lin = config_with("doe.n_samples", 15)  # linear: 10 terms + 5
    with pytest.raises(ConfigError, match="too few for the linear regression of 9 parameters; "
                                          r"allowed: more than 15 \(its terms \+ 5\)"):
        check_config(lin)
    check_config(config_with("doe.n_samples", 16) | {"doe": {**CONFIG["doe"], "n_samples": 16,
                                                             "chunks": 2}})
    with pytest.raises(ConfigError) as exc:
        check_config(config_with("doe.ranges", {"K_q": [1.0, 2.0]}))
    assert str(exc.value).startswith("doe.ranges.K_q: unknown parameter 'K_q'; allowed: l0, l1, ")
    assert ", runway" not in str(exc.value)  # choices are no ranges


def test_plausibility_bounds_are_inclusive_and_every_section_is_read():
    # pins the mutants that survived: each limit itself is plausible, an absent section is
    # none, the uncertain stage's sink speeds are read as the robustness stage's
    from gearwalk.app.config import model_warnings, plausibility_warnings

    assert plausibility_warnings({}) == []
    assert model_warnings({"sink_speed": 3.7, "v_0": 80.0, "v_stop": 40.0}) == []
    w = model_warnings({"sink_speed": 3.71, "v_0": 80.0, "v_stop": 40.5}, prefix="")
    assert [m.split(":")[0] for m in w] == ["sink_speed", "v_stop"]
    assert "the stop ends while the aircraft is still fast (x_f is not a stopping distance)" \
        in w[1]
    w = plausibility_warnings({"uncertain": {"sink_speeds": [0.5, 9.0]}})
    assert w == ["uncertain.sink_speeds: value 9 is outside 0-3.7 (the certification limit "
                 "sink speed is 3.05 m/s (10 ft/s))"]


# --- 5. the third pass (issue 38): decided at start, one line, never a traceback -----------

def _check_all(cfg, cache):
    """The workflow's start checks of a config, in order: schema, config, baselines."""
    from gearwalk.app.config import check_baselines

    msgs = schema_errors(cfg)
    if msgs:
        return msgs
    try:
        check_config(cfg)
        check_baselines(cfg, cache_dir=cache)
    except ConfigError as exc:
        return [str(exc)]
    return []


START_CASES = [
    # accepted at start before, then a traceback in the validation job naming no key
    ("model.M", 1.0e250, ["model: the baseline ends with status 'bottomed'",
                          "model.M: value 1e+250 is outside 500-400000"]),
    ("model.sink_speed", 80.0, ["model: the baseline ends with status 'diverged'",
                                "model.sink_speed: value 80 is outside 0-3.7"]),
    ("model.t_max", 4.0, ["model.t_max: value 4 s: the baseline stops only at 10.9",
                          "allowed: model.t_max above 10.9"]),
    # a stage's own t_max: refused before validation and the optimisations had run
    ("robust.t_max", 4.0, ["robust.t_max: value 4 s: the baseline stops only at 10.9"]),
    ("uncertain.t_max", 12.0, ["uncertain.t_max: value 12 s: the baseline on the wet runway "
                               "at a sink speed of 0.5 m/s stops only at 21."]),
    ("nsga2.t_max", 8.0, ["nsga2.t_max: value 8 s"]),
    # physically impossible: the stroke beyond the piston's travel, or beyond full extension
    ("model.k_s", 5.1e4, ["status 'bottomed'", "model.k_s: value 51000 N/m is more than 5 "
                                               "times away from the study's 510000"]),
    ("model.k_s", 1.0e-9, ["status 'bottomed'", "model.k_s: value 1e-09 N/m"]),
    ("model.c_s", 0.0, ["status 'overextended'", "model.c_s: value 0 N*s/m"]),
    ("model.R_h", 0.5, ["'R_h', 'R_w': the hub radius R_h=0.5 m must be below the unloaded "
                        "tyre radius R_w=0.38 m"]),
    # integer settings given as floats crashed a job (range(), SeedSequence, pymoo)
    ("doe.chunks", 2.0, ["doe.chunks: value 2.0 is not an integer; allowed: a whole number "
                         "written without a decimal point (2)"]),
    ("gsa.chunks", 2.0, ["gsa.chunks: value 2.0 is not an integer"]),
    ("nsga2.pop_size", 8.0, ["nsga2.pop_size: value 8.0 is not an integer"]),
    ("doe.seed", 2024.0, ["doe.seed: value 2024.0 is not an integer"]),
    # failed after the whole search: "needs more than 60 samples", no key
    ("identification.evidence.table3", {"n": 12, "seed": 3, "regression": "quadratic"},
     ["identification.evidence.table3.n: value 12 is too few for the quadratic regression "
      "of Table 3's 9 parameters; allowed: more than 60"]),
    # two rows for one I_max
    ("identification.tradeoff.values", [150.0, 80.0, 150.0],
     ["identification.tradeoff.values: value [150.0, 80.0, 150.0] repeats an entry"]),
    # the project folder, a parent of it, the home folder, the root, the environment
    ("results_dir", ".", ["results_dir: value '.' is the project folder"]),
    ("results_dir", "..", ["results_dir: value '..' is a parent of the project folder"]),
    ("results_dir", str(Path.home()), ["is the home folder"]),
    ("results_dir", "/", ["results_dir: value '/'"]),
    ("results_dir", str(Path(sys.prefix) / "r"), ["the workflow's own files (or its Python "
                                                  "environment)"]),
]


@pytest.mark.parametrize("path,value,needles", START_CASES,
                         ids=[f"{c[0]}={c[1]}" for c in START_CASES])
def test_issue_38_config_cases_are_refused_at_start(path, value, needles, tmp_path,
                                                    monkeypatch):
    monkeypatch.chdir(ROOT)  # the project folder the results_dir checks compare with
    msgs = _check_all(config_with(path, value), tmp_path)
    assert len(msgs) >= 1, f"{path}={value!r} passed every start check"
    for needle in needles:
        assert any(needle in m for m in msgs), (needle, msgs)


def test_a_form_name_cannot_leave_the_results_folder():
    cfg = copy.deepcopy(CONFIG)
    cfg["identification"]["forms"]["../../escape"] = cfg["identification"]["forms"]["torque_lag"]
    assert schema_errors(cfg) == ["identification.forms: name '../../escape' is not allowed; "
                                  "allowed: letters, digits and _, starting with a letter (it "
                                  "names a folder of the results)"]


def test_the_paper_config_passes_every_start_check_and_is_cached(tmp_path, monkeypatch):
    import gearwalk.app.config as cfgmod

    monkeypatch.chdir(ROOT)
    assert _check_all(copy.deepcopy(CONFIG), tmp_path) == []
    assert (tmp_path / "start_checks.json").is_file()

    def fail(config):
        raise AssertionError("simulated again")

    monkeypatch.setattr(cfgmod, "_simulate_baselines", fail)
    assert _check_all(copy.deepcopy(CONFIG), tmp_path) == []  # from the cache
    with pytest.raises(AssertionError, match="simulated again"):  # another model: not cached
        _check_all(config_with("model.K_p", 106.0), tmp_path)


def test_a_robustness_condition_that_does_not_stop_is_warned_about(tmp_path):
    from gearwalk.app.config import check_baselines

    cfg = config_with("model.t_max", 30.0)  # the dry baseline stops; the icy one at 41 s
    w = check_baselines(cfg, cache_dir=tmp_path)
    assert len(w) == 3 and all(m.startswith("model.t_max: value 30 s: the baseline on the icy "
                                            "runway") for m in w), w
    assert "the robustness grid's runs on this condition would end with status t_max" in w[0]


def test_duplicate_yaml_keys_are_refused(tmp_path):
    from gearwalk.app.config import check_yaml_file
    from gearwalk.io import duplicate_keys

    assert duplicate_keys("model:\n  K_p: 105.0\n  K_I: 1.0\n  K_p: 5000.0\n") == [
        "'K_p' (lines 2 and 4)"]
    assert duplicate_keys("model: {K_p: 105.0, K_p: 5000.0}\n") == [
        "'K_p' (line 1, columns 9 and 21)"]  # one line: where on it
    assert duplicate_keys((ROOT / "config" / "config.yaml").read_text()) == []
    f = tmp_path / "over.yaml"
    f.write_text("model:\n  K_p: 105.0\n  K_p: 5000.0\n")
    with pytest.raises(ConfigError, match=r"config file .*over.yaml: gives 'K_p' \(lines 2 and "
                                          r"3\) twice in one mapping"):
        check_yaml_file(f, "config file")
    r = subprocess.run([sys.executable, "-m", "gearwalk", "simulate", "--params", str(f)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "gives 'K_p' (lines 2 and 3) twice in one mapping" in r.stderr


def test_impossible_strut_states_are_a_status_not_ok():
    for over, status in (({"k_s": 5.1e4}, "bottomed"), ({"k_s": 1.0e-9}, "bottomed"),
                         ({"c_s": 0.0}, "overextended"), ({}, "ok"),
                         ({"sink_speed": 3.05}, "ok")):
        r = gw.simulate(over)
        s = r.to_frame()["s"]
        assert r.status == status, (over, r.status)
        if status == "bottomed":  # stopped at the first period beyond the travel (l2)
            assert s.iloc[-1] > 0.67 >= s.iloc[-2]
        elif status == "overextended":
            assert s.iloc[-1] < -1.0e-3 <= s.iloc[-2]
        else:
            assert 0.0 <= s.min() and s.max() < 0.67
    assert gw.simulate({"k_s": 2.0e5, "stroke_max": 0.3}).status == "bottomed"
    # a batch records it as it records a divergence: a failed run, infeasible for the
    # optimisers, left out of the sensitivity
    from gearwalk.simulation import simulate_batch

    df = simulate_batch([gw.resolve({"k_s": 5.1e4}, "identified"), gw.resolve({}, "identified")])
    assert list(df["status"]) == ["bottomed", "ok"]


@pytest.mark.parametrize("over", ["k_s=5.1e4", "c_s=0"])
def test_simulate_names_the_implausible_values_behind_an_impossible_run(over):
    r = subprocess.run([sys.executable, "-m", "gearwalk", "simulate", "--set", over],
                       capture_output=True, text=True)
    name = over.split("=")[0]
    assert f"warning: {name}: value" in r.stderr and "times away from the study's" in r.stderr


def test_cli_inputs_that_raised_tracebacks_give_one_line(tmp_path):
    def run(*args):
        r = subprocess.run([sys.executable, "-m", "gearwalk", *args], capture_output=True,
                           text=True, cwd=tmp_path)
        assert "Traceback" not in r.stderr, r.stderr
        return r

    other = tmp_path / "other.json"
    other.write_text('{"a": 1}')
    r = run("readme", "--summary", str(other), "--check", "--readme", str(ROOT / "README.md"))
    assert r.returncode == 2 and "not a study summary" in r.stderr and "reference" in r.stderr
    for raw, kind in ((b"null", "NoneType"), (b"[1, 2]", "list")):
        import pyarrow as pa
        import pyarrow.parquet as pq

        f = tmp_path / f"m_{kind}.parquet"
        pq.write_table(pa.table({"x": [1.0]}).replace_schema_metadata({b"gearwalk": raw}), f)
        for cmd in (("inspect", str(f)), ("compare", str(f), str(f))):
            r = run(*cmd)
            assert r.returncode == 2 and f"its gearwalk metadata is a JSON {kind}, not an " \
                "object" in r.stderr, r.stderr
    long = tmp_path / ("a" * 240 + ".parquet")  # its temporary name was longer than 255
    r = run("simulate", "--out", str(long))
    assert r.returncode == 0 and long.is_file()
    r = run("simulate", "--out", str(tmp_path / ("b" * 250 + ".parquet")))
    assert r.returncode == 2 and "the file name is 258 bytes long; allowed: at most 255" in \
        r.stderr
    p = tmp_path / "p.yaml"
    p.write_text("preset: [identified]\n")
    r = run("simulate", "--params", str(p))
    assert r.returncode == 2 and "preset: value ['identified'] is not a parameter set's name" \
        in r.stderr
    r = run("simulate", "--config", str(ROOT / "config" / "test.yaml"))  # an overlay: no model
    assert r.returncode == 0 and "lambda_max" in r.stdout, r.stderr


@pytest.mark.parametrize("exc,line", [
    ("ConfigError('robust.t_max: value 4 s; allowed: more')",
     "ERROR error: robust.t_max: value 4 s; allowed: more"),
    ("KeyboardInterrupt()", "ERROR interrupted"),
    ("SystemError('CPUDispatcher returned a result with an exception set')", None),
])
def test_a_stage_ends_a_users_mistake_in_one_line_and_a_bug_with_its_traceback(tmp_path, exc,
                                                                                line):
    code = ("from gearwalk.io import setup_logging\nfrom gearwalk.app.config import ConfigError\n"
            f"setup_logging({str(tmp_path / 'job.log')!r})\nraise {exc}\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    log = (tmp_path / "job.log").read_text()
    assert r.returncode != 0
    if line is None:  # a bug: the traceback, in the log and on the terminal
        assert "Traceback" in log and "Traceback" in r.stderr
        return
    assert "Traceback" not in log and "Traceback" not in r.stderr, r.stderr
    assert log.count("\n") == 1 and log.strip().endswith(line), log


def test_ctrl_c_inside_a_compiled_batch_is_said_as_interrupted():
    # numba turns the interrupt into "SystemError: CPUDispatcher(...) returned a result with
    # an exception set", whose context is the KeyboardInterrupt
    from gearwalk.core.errors import interrupted

    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("CPUDispatcher(<function _batch>) returned a result with an "
                              "exception set")
    except SystemError as e:
        assert interrupted(e)
    assert not interrupted(ValueError("x"))


@pytest.mark.parametrize("argv,runs", [
    (["/x/.venv/bin/snakemake", "--cores", "2"], True),
    (["snakemake", "-c2", "--configfile", "a.yaml", "-R", "doe"], True),
    (["snakemake", "-n"], False), (["snakemake", "-np"], False),
    (["snakemake", "--list-rules"], False), (["snakemake", "--lint"], False),
    (["snakemake", "--summary"], False), (["snakemake", "--touch", "--cores", "1"], False),
    (["snakemake", "--dry-run=true"], False),
    (["/x/site-packages/snakemake/__main__.py", "--cores", "1"], True),
    (["python", "-c", "..."], False),  # not Snakemake's command line: nothing deleted
])
def test_only_a_run_that_executes_jobs_deletes_damaged_results(argv, runs):
    # issue 38: even `snakemake --list-rules` deleted files at start
    from gearwalk.app.config import runs_jobs

    assert runs_jobs(argv) is runs
