"""The robustness grid, the robust problem and the picks (gearwalk.analysis.robust,
gearwalk.analysis.robustness)
on a stand-in simulator whose criteria follow from the design and the condition by a rule
simple enough to work out every worst case and constraint by hand (no simulation)."""

import numpy as np
import pandas as pd
import pytest

from gearwalk.analysis import robust, robustness
from gearwalk.analysis.optimisation import FAILED
from gearwalk.analysis.robust import (
    CRITERIA_WIDE,
    RobustProblem,
    condition_name,
    on_conditions,
    picks_table,
)
from gearwalk.analysis.robustness import grid, pareto_pick, sweeps
from gearwalk.sets import resolve

# runway -> (x_f added [m], lambda_max added [rad])
RUNWAY = {"dry": (0.0, 0.0), "wet": (50.0, 0.02), "icy": (200.0, -0.002)}


def criteria_of(run):
    K = run.get("K_p", 0.0)
    dx, dl = RUNWAY[run.get("runway", "dry")]
    v = run.get("sink_speed", 0.5)
    return {"x_f": 400.0 + K + dx, "lambda_max": 0.05 + 0.001 * K + dl + 0.01 * v,
            "A_lambda": 0.01 * K, "A_lambda_hf": 0.001 * K, "A_Mb_hf": 10.0 * K + v,
            "t_stop": 30.0 + K / 10.0 - v,
            "status": "t_max" if run.get("runway") == "icy" and K >= 5 else "ok"}


@pytest.fixture
def calls(monkeypatch):
    """The stand-in for simulate_batch in both modules; the list of its calls."""
    seen = []

    def fake(runs, base=None, **kw):
        seen.append({"runs": runs, "base": base, **kw})
        return pd.DataFrame([criteria_of({**(base or {}), **r}) for r in runs])

    monkeypatch.setattr(robust, "simulate_batch", fake)
    monkeypatch.setattr(robustness, "simulate_batch", fake)
    return seen


CONDITIONS = [("dry", 0.5), ("wet", 0.5), ("icy", 1.0)]


def test_condition_names():
    assert condition_name("dry", 0.5) == "dry/0.5"
    assert condition_name("wet", 1) == "wet/1"
    assert condition_name("icy", "1.25") == "icy/1.25"
    assert condition_name("dry", 2.0) == "dry/2"


def test_every_design_on_every_condition_and_its_worst_case(calls):
    wide = on_conditions([{"K_p": 1.0}, {"K_p": 5.0}], CONDITIONS, {"m": 1}, settings={"w": 1},
                         threads=3, t_max=30.0)
    (call,) = calls
    assert call["base"] == {"m": 1, "t_max": 30.0}
    assert call["settings"] == {"w": 1} and call["threads"] == 3
    assert call["model"] is None and call["with_inputs"] is False
    assert call["runs"] == [{"K_p": 1.0, "runway": "dry", "sink_speed": 0.5},
                            {"K_p": 1.0, "runway": "wet", "sink_speed": 0.5},
                            {"K_p": 1.0, "runway": "icy", "sink_speed": 1.0},
                            {"K_p": 5.0, "runway": "dry", "sink_speed": 0.5},
                            {"K_p": 5.0, "runway": "wet", "sink_speed": 0.5},
                            {"K_p": 5.0, "runway": "icy", "sink_speed": 1.0}]
    assert isinstance(call["runs"][0]["sink_speed"], float)
    a, b = wide.iloc[0], wide.iloc[1]
    # design 1: lambda_max 0.056 (dry), 0.076 (wet), 0.059 (icy): the worst is the wet's
    assert a["lambda_max@dry/0.5"] == pytest.approx(0.056)
    assert a["lambda_max@wet/0.5"] == pytest.approx(0.076)
    assert a["lambda_max@icy/1"] == pytest.approx(0.059)
    assert a["worst_lambda_max"] == pytest.approx(0.076)
    assert (a["x_f@dry/0.5"], a["x_f@wet/0.5"], a["x_f@icy/1"]) == (401.0, 451.0, 601.0)
    assert a["A_Mb_hf@icy/1"] == 11.0 and a["t_stop@dry/0.5"] == pytest.approx(29.6)
    assert a["A_lambda@wet/0.5"] == pytest.approx(0.01)
    assert a["A_lambda_hf@wet/0.5"] == pytest.approx(0.001)
    assert a["n_ok"] == 2 + 1 and a["status@icy/1"] == "ok"
    # design 5: the icy run does not stop; the worst case still counts every condition
    assert b["status@icy/1"] == "t_max" and b["n_ok"] == 2
    assert b["worst_lambda_max"] == pytest.approx(0.08)
    assert isinstance(b["n_ok"], (int, np.integer))
    assert list(wide.columns) == [f"{c}@{n}" for n in ("dry/0.5", "wet/0.5", "icy/1")
                                  for c in (*CRITERIA_WIDE, "status")] + ["n_ok",
                                                                          "worst_lambda_max"]
    on_conditions([{}], CONDITIONS[:1], {"m": 1})
    assert calls[-1]["base"] == {"m": 1}  # no t_max given: the model's own


def test_no_designs_give_the_columns_and_no_run(calls):
    wide = on_conditions([], CONDITIONS[:2], {})
    assert not calls and len(wide) == 0
    assert list(wide.columns) == [f"{c}@{n}" for n in ("dry/0.5", "wet/0.5")
                                  for c in (*CRITERIA_WIDE, "status")] + ["n_ok",
                                                                          "worst_lambda_max"]


def _problem(**kw):
    base = on_conditions([{}], CONDITIONS, {})
    refs = {"A_lambda_max0": 0.02, "A_Mb_max0": 100.0, "x_f0": 400.0}
    return RobustProblem({"K_p": [0.0, 10.0]}, {}, CONDITIONS, ("dry", 0.5), base, refs,
                         **{"x_f_factor": 1.1, **kw})


def test_robust_problem_constraints_objective_and_failures_by_hand(calls):
    p = _problem(t_max=25.0, settings={"s": 1})
    # the baseline (K_p 0): x_f 400, 450, 600 m; the worst lambda_max 0.075 on the wet
    assert p.objective_scale == (pytest.approx(0.075), 400.0)
    assert p.constraint_names == ["g_x_f@dry/0.5", "g_x_f@wet/0.5", "g_x_f@icy/1",
                                  "g_A_lambda", "g_A_lambda_hf", "g_A_Mb_hf"]
    rec = p.evaluate(np.array([[0.1], [0.5]]), "test")
    assert calls[-1]["base"] == {"t_max": 25.0} and calls[-1]["settings"] == {"s": 1}
    a, b = rec.iloc[0], rec.iloc[1]
    assert a["K_p"] == pytest.approx(1.0) and b["K_p"] == pytest.approx(5.0)
    # x_f against 1.1 x the baseline's on each condition
    assert a["g_x_f@dry/0.5"] == pytest.approx(401 / 440 - 1)
    assert a["g_x_f@wet/0.5"] == pytest.approx(451 / 495 - 1)
    assert a["g_x_f@icy/1"] == pytest.approx(601 / 660 - 1)
    # Eqs. 16-18 on the nominal condition: A_lambda 0.01 <= 0.5 x 0.02, A_lambda_hf 0.001
    # <= 0.1 x 0.02, A_Mb_hf 10.5 <= 0.1 x 100 (broken by 5 %)
    assert a["g_A_lambda"] == pytest.approx(0.0, abs=1e-12)
    assert a["g_A_lambda_hf"] == pytest.approx(-0.5)
    assert a["g_A_Mb_hf"] == pytest.approx(0.05)
    assert not a["feasible"] and a["status"] == "ok"
    assert a["x_f_nominal"] == 401.0 and a["worst_lambda_max"] == pytest.approx(0.076)
    assert a["penalised"] == pytest.approx(0.076 / 0.075 + 10 * 0.05)
    # K_p 5 does not stop on the icy runway: every constraint infinite, failed
    assert all(np.isinf(b[c]) for c in p.constraint_names)
    assert b["status"] == "failed" and b["penalised"] == FAILED and not b["feasible"]
    assert list(rec["stage"]) == ["test", "test"] and list(rec["evaluation"]) == [0, 1]
    # a feasible design: K_p 0.5 (A_Mb_hf 5.5, x_f within 1.1 x)
    ok = p.evaluate(np.array([[0.05]]), "more").iloc[0]
    assert ok["feasible"] and ok["evaluation"] == 2
    assert ok["penalised"] == pytest.approx((0.05 + 0.0005 + 0.02 + 0.005) / 0.075)
    assert ok["g_A_Mb_hf"] == pytest.approx(0.55 - 1)


def test_robust_problem_x_f_factor_scales_every_conditions_limit(calls):
    p = _problem(x_f_factor=1.0)
    rec = p.evaluate(np.array([[0.0]]), "s").iloc[0]
    assert rec["g_x_f@dry/0.5"] == 0.0 and rec["g_x_f@icy/1"] == 0.0
    assert rec["feasible"]  # every g = 0 is within its limit
    p = _problem(x_f_factor=2.0)
    assert p.evaluate(np.array([[0.0]]), "s").iloc[0]["g_x_f@wet/0.5"] == pytest.approx(-0.5)


def test_picks_side_by_side_on_every_condition(calls):
    t = picks_table({"baseline": {}, "nominal pick": {"K_p": 1.0}, "robust pick": None},
                    CONDITIONS[:2], {"m": 2}, t_max=40.0)
    assert calls[-1]["base"] == {"m": 2, "t_max": 40.0}
    assert list(t["design"]) == ["baseline", "baseline", "nominal pick", "nominal pick"]
    assert list(t["condition"]) == ["dry/0.5", "wet/0.5"] * 2
    assert list(t["runway"]) == ["dry", "wet"] * 2 and list(t["sink_speed"]) == [0.5] * 4
    assert t["x_f"].tolist() == [400.0, 450.0, 401.0, 451.0]
    assert t["lambda_max"].tolist() == pytest.approx([0.055, 0.075, 0.056, 0.076])
    assert t["A_Mb_hf"].tolist() == [0.5, 0.5, 10.5, 10.5]
    assert list(t["status"]) == ["ok"] * 4
    assert t["var_K_p"].iloc[2:].tolist() == [1.0, 1.0] and t["var_K_p"].iloc[:2].isna().all()
    assert set(CRITERIA_WIDE) <= set(t.columns)


def test_the_grid_labels_every_run(calls):
    g = grid({"baseline": {}, "d": {"K_p": 5.0}}, ["dry", "icy"], [0.5, 1], {"m": 3},
             settings={"x": 1}, threads=2)
    (call,) = calls
    assert call["base"] == {"m": 3} and call["settings"] == {"x": 1} and call["threads"] == 2
    assert call["model"] is None and call["with_inputs"] is False
    assert call["runs"][5] == {"K_p": 5.0, "runway": "dry", "sink_speed": 1.0}
    assert isinstance(call["runs"][1]["sink_speed"], float)
    assert list(g["design"]) == ["baseline"] * 4 + ["d"] * 4
    assert list(g["runway"]) == ["dry", "dry", "icy", "icy"] * 2
    assert list(g["sink_speed"]) == [0.5, 1, 0.5, 1] * 2
    assert g["x_f"].tolist() == [400.0, 400.0, 600.0, 600.0, 405.0, 405.0, 605.0, 605.0]
    assert list(g["status"]) == ["ok"] * 6 + ["t_max"] * 2
    assert g["lambda_max"].iloc[7] == pytest.approx(0.05 + 0.005 - 0.002 + 0.01)


def test_sweeps_across_runways_and_sink_speeds(monkeypatch):
    seen = []

    class Result:
        def __init__(self, over):
            self.over = over

        def to_frame(self):
            c = criteria_of(self.over)
            return pd.DataFrame({"t": [0.0, 1.0], "x_f": [0.0, c["x_f"]]})

    def fake(over, model="x"):
        seen.append((over, model))
        return Result(over)

    monkeypatch.setattr(robustness, "simulate", fake)
    base = resolve({})
    s = sweeps("nominal pick", {"K_p": 2.0}, ["wet", "icy"], [0.25, 1], {"c_s": 1.0})
    assert seen == [({"c_s": 1.0, "K_p": 2.0, "runway": "wet"}, None),
                    ({"c_s": 1.0, "K_p": 2.0, "runway": "icy"}, None),
                    ({"c_s": 1.0, "K_p": 2.0, "sink_speed": 0.25}, None),
                    ({"c_s": 1.0, "K_p": 2.0, "sink_speed": 1.0}, None)]
    assert isinstance(seen[3][0]["sink_speed"], float)
    assert len(s) == 8 and list(s.index) == list(range(8))
    assert set(s["design"]) == {"nominal pick"}
    assert list(s["sweep"]) == ["runway"] * 4 + ["sink_speed"] * 4
    assert list(s["runway"]) == ["wet", "wet", "icy", "icy"] + [base["runway"]] * 4
    assert list(s["sink_speed"]) == [base["sink_speed"]] * 4 + [0.25, 0.25, 1.0, 1.0]
    assert s["x_f"].tolist() == [0.0, 452.0, 0.0, 602.0, 0.0, 402.0, 0.0, 402.0]


def test_pareto_pick_edges_by_hand():
    front = pd.DataFrame({"K_p": [1, 2, 3, 4], "x_f": [480.0, 488.4, 488.5, 470.0],
                          "lambda_max": [0.07, 0.06, 0.05, 0.08],
                          "xn": [500.0, 480.0, 470.0, 460.0], "wl": [0.1, 0.3, 0.2, 0.4]})
    # x_f <= x_f0 includes the member at x_f0 exactly; the lowest lambda_max among them
    assert pareto_pick(front, ["K_p"], 488.4) == {"K_p": 2.0}
    assert isinstance(pareto_pick(front, ["K_p"], 488.4)["K_p"], float)
    assert pareto_pick(front, ["K_p"], 488.39) == {"K_p": 1.0}
    assert pareto_pick(front, ["K_p", "x_f"], 500.0) == {"K_p": 3.0, "x_f": 488.5}
    assert pareto_pick(front, ["K_p"], 469.9) is None
    # the robust front's columns
    assert pareto_pick(front, ["K_p"], 480.0, x_f_col="xn", lam_col="wl") == {"K_p": 3.0}
    assert pareto_pick(front, ["K_p"], 465.0, "xn", "wl") == {"K_p": 4.0}


def test_the_picks_and_the_robust_problem_hand_on_the_settings_and_threads(calls):
    picks_table({"baseline": {}}, CONDITIONS[:1], {"m": 2}, settings={"window": 64},
                threads=3)
    assert calls[-1]["settings"] == {"window": 64} and calls[-1]["threads"] == 3
    p = _problem(settings={"s": 2}, threads=4)
    p.evaluate(np.array([[0.5]]), "test")
    assert calls[-1]["settings"] == {"s": 2} and calls[-1]["threads"] == 4


def test_sweeps_label_the_models_own_runway_and_sink_speed(monkeypatch):
    class Result:
        def to_frame(self):
            return pd.DataFrame({"t": [0.0], "x_f": [1.0]})

    monkeypatch.setattr(robustness, "simulate", lambda over, model="x": Result())
    s = sweeps("d", {}, ["icy"], [2.0], {"runway": "wet", "sink_speed": 1.5})
    assert list(s["runway"]) == ["icy", "wet"] and list(s["sink_speed"]) == [1.5, 2.0]
