"""Single-objective search, constraint handling, NSGA-II resumption."""

from pathlib import Path

import numpy as np
import pytest
import yaml

import gearwalk as gw
from gearwalk.analysis.optimisation import FAILED, Problem, evaluate, optimise, references_from
from gearwalk.analysis.pareto import nsga2_constraints, run_nsga2
from gearwalk.app.config import study_model

# the study's (identified) model
MODEL = study_model(yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / "config.yaml")
                       .read_text())["model"])


@pytest.fixture(scope="module")
def refs():
    return references_from("self", gw.criteria(gw.simulate(MODEL)))


def test_references_self_and_paper(refs):
    assert refs["source"] == "self" and refs["x_f0"] > 400
    p = references_from("paper", {"lambda_max": 0.07})
    assert (p["x_f0"], p["A_lambda_max0"], p["A_Mb_max0"]) == (488.4, 0.023, 6600.0)
    with pytest.raises(ValueError, match="'references': value 'mine'"):
        references_from("mine", {})


def test_failed_run_is_infeasible_not_a_crash(refs):
    pr = Problem({"k_lambda": [1.0, 1746000.0]}, {**MODEL, "c_lambda": 0.0}, refs)
    rec = evaluate(pr, np.array([[0.0], [1.0]]), "test")
    # the free-swinging strut pulls its shock absorber beyond full extension before the gear
    # passes 1 rad: the first impossible state ends the run (issue 38)
    assert list(rec["status"]) == ["overextended", "ok"]
    assert rec["penalised"].iloc[0] == FAILED
    assert not rec["feasible"].iloc[0]
    assert np.isinf(rec["g_x_f"].iloc[0])


def test_optimise_finds_a_feasible_improvement(refs):
    pr = Problem({"K_p": [10.0, 2000.0], "K_I": [0.0, 3000.0], "K_D": [0.0, 30.0]}, MODEL, refs)
    # the project's procedure: the baseline plus screened, spread-out starts
    kw = dict(pattern={"max_evaluations": 60, "initial_step": 0.25},
              nelder_mead={"max_evaluations": 20}, starts=3, screen=30, seed=11)
    res = optimise(pr, {"K_p": 105.0, "K_I": 2000.0, "K_D": 1.0}, **kw)
    assert res.feasible
    assert res.criteria["lambda_max"] < refs["lambda_max0"]
    assert set(res.history["stage"]) == {"screening", "pattern_search", "nelder_mead"}
    best = res.history[res.history["feasible"]]["lambda_max"].min()
    assert res.criteria["lambda_max"] == best
    # the same settings give the same result
    pr2 = Problem(pr.variables, MODEL, refs)
    res2 = optimise(pr2, {"K_p": 105.0, "K_I": 2000.0, "K_D": 1.0}, **kw)
    assert res2.variables == res.variables


def test_screened_starts_are_spread_out(refs):
    pr = Problem({"K_p": [10.0, 2000.0], "K_D": [0.0, 30.0]}, {**MODEL, "K_I": 0.0}, refs)
    res = optimise(pr, {"K_p": 105.0, "K_D": 1.0}, pattern={"max_evaluations": 12},
                   nelder_mead={"max_evaluations": 0}, starts=4, screen=40, seed=2)
    assert (res.history["stage"] == "screening").sum() == 40
    assert len(res.starts) == 4 and res.starts[0] == {"K_p": 105.0, "K_D": 1.0}
    U = np.array([pr.to_unit(s) for s in res.starts])
    for i in range(4):
        for j in range(i + 1, 4):
            assert np.linalg.norm(U[i] - U[j]) >= 0.25 - 1e-12
    # the extra starts are the best screened points that keep that distance
    scr = res.history[res.history["stage"] == "screening"]
    best = scr.loc[scr["penalised"].idxmin(), ["K_p", "K_D"]].to_dict()
    if np.linalg.norm(pr.to_unit(best) - U[0]) >= 0.25:
        assert res.starts[1] == pytest.approx(best)


def test_nsga2_resumes_to_the_same_front(refs, tmp_path):
    v = {"K_p": [10.0, 2000.0], "K_I": [0.0, 3000.0], "K_D": [0.0, 30.0], "b": [2.0, 1000.0]}
    center = {"K_p": 55.0, "K_I": 0.0, "K_D": 5.6, "b": 3.6}
    kw = dict(pop_size=10, generations=5, seed=4, init_spread=0.2)
    con = nsga2_constraints(1.25)

    def problem():
        return Problem(v, {**MODEL, "t_max": 30.0}, refs, constraints=con)

    full = run_nsga2(problem(), center, **kw)
    ck = tmp_path / "ck.parquet"
    with pytest.raises(KeyboardInterrupt):
        run_nsga2(problem(), center, checkpoint=ck, stop_after=2, **kw)
    assert ck.exists()
    resumed = run_nsga2(problem(), center, checkpoint=ck, **kw)
    assert resumed.resumed_from == 2
    cols = ["K_p", "K_I", "K_D", "b", "x_f", "lambda_max"]
    assert len(full.front) > 0
    assert full.front[cols].reset_index(drop=True).equals(resumed.front[cols].reset_index(drop=True))
    assert list(resumed.hypervolume["generation"]) == [1, 2, 3, 4, 5]
    assert len(resumed.evaluations) == len(full.evaluations)
    assert not ck.exists()
    # a checkpoint of other settings is not used
    with pytest.raises(KeyboardInterrupt):
        run_nsga2(problem(), center, checkpoint=ck, stop_after=1, **kw)
    other = run_nsga2(problem(), center, checkpoint=ck,
                      **{**kw, "seed": 5})
    assert other.resumed_from == 0
    # the front is non-dominated and feasible
    F = full.front[["x_f", "lambda_max"]].to_numpy()
    for i in range(len(F)):
        assert not np.any(np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1))
    assert (full.front[["g_A_lambda", "g_A_lambda_hf", "g_A_Mb_hf", "g_x_f"]] <= 0).all().all()
    assert full.front["feasible"].all()  # the front's feasible is NSGA-II's own constraints


def test_record_numbers_evaluations_on_and_takes_arrays_or_frames():
    # the numbering is counted on from the last call (no sum over every record), and starts
    # again when the records are cleared (a restarted NSGA-II); a {column: array} mapping
    # (batch_columns) records the same row as its DataFrame
    import pandas as pd

    from gearwalk.analysis.optimisation import constraint_values, record

    refs = {"x_f0": 400.0, "lambda_max0": 0.1}
    pr = Problem({"K_p": [10.0, 2000.0]}, {}, refs,
                 constraints=({"criterion": "x_f", "max": 1.0, "of": "x_f"},))
    cols = {"x_f": np.array([380.0, 420.0]), "lambda_max": np.array([0.05, 0.08]),
            "status": np.array(["ok", "ok"], dtype=object)}
    G = constraint_values(cols, refs, pr.constraints)
    assert G[:, 0] == pytest.approx([-0.05, 0.05])
    a = record(pr, np.array([[100.0], [200.0]]), cols, G, cols["lambda_max"] / 0.1, "s")
    b = record(pr, np.array([[100.0], [200.0]]), pd.DataFrame(cols), G,
               cols["lambda_max"] / 0.1, "s")
    assert list(a["evaluation"]) == [0, 1] and list(b["evaluation"]) == [2, 3]
    pd.testing.assert_frame_equal(a.drop(columns="evaluation"), b.drop(columns="evaluation"))
    assert list(a["feasible"]) == [True, False]
    pr.records.clear()
    c = record(pr, np.array([[300.0]]), {k: v[:1] for k, v in cols.items()}, G[:1],
               cols["lambda_max"][:1], "s")
    assert list(c["evaluation"]) == [0]
    # a limit of 0 (a reference amplitude of 0): 0 / 0 is not met, never NaN
    G0 = constraint_values({"x_f": np.array([0.0]), "status": np.array(["ok"], dtype=object)},
                           {"x_f0": 0.0}, pr.constraints)
    assert np.isposinf(G0[0, 0])
