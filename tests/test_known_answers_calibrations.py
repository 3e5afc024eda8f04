"""Design under model uncertainty (gearwalk.analysis.uncertain): the worst cases over calibrations x
conditions, each member's constraints against its own baseline and the price table, on a
stand-in simulator whose criteria follow from the member, the design and the condition by a
rule simple enough to work every number out by hand (no simulation).

(The file's name avoids "uncertain": the mutation run's -k leaves out tests of that name.)"""

import numpy as np
import pandas as pd
import pytest

from gearwalk.analysis import uncertain
from gearwalk.analysis.optimisation import FAILED
from gearwalk.analysis.uncertain import (
    CRIT,
    UncertainProblem,
    designs_on_members,
    member_baselines,
    optimise_uncertain,
    price_table,
)
from gearwalk.core.errors import InputError

RUNWAY = {"dry": (0.0, 0.0), "wet": (50.0, 0.02)}  # x_f added [m], lambda_max added [rad]


def criteria_of(run):
    k, K = run["k"], run.get("K_p", 0.0)
    dx, dl = RUNWAY[run["runway"]]
    return {"x_f": 400.0 + 10.0 * k - K + dx,
            "lambda_max": 0.05 + 0.01 * k + 0.001 * (K - 3.0) ** 2 + dl
            + 0.01 * run["sink_speed"],
            "A_lambda": 0.004 + 0.001 * K, "A_lambda_hf": 0.0005 + 0.0001 * K * k,
            "A_Mb_hf": 50.0 + 5.0 * K, "A_lambda_max": 0.01 * k + 0.001 * K, "A_Mb_max": 1000.0,
            "status": "t_max" if K >= 8 and k == 2 and run["runway"] == "wet" else "ok"}


@pytest.fixture
def calls(monkeypatch):
    seen = []

    def fake(runs, **kw):
        seen.append({"runs": runs, **kw})
        return pd.DataFrame([criteria_of(r) for r in runs])

    monkeypatch.setattr(uncertain, "simulate_batch", fake)
    return seen


MEMBERS = [{"member": "m1", "model": {"k": 1.0}}, {"member": "m2", "model": {"k": 2.0}}]
CONDITIONS = [("dry", 0.5), ("wet", 0.5)]


def _problem(**kw):
    base = member_baselines(MEMBERS, CONDITIONS)
    return UncertainProblem({"K_p": [0.0, 10.0]}, MEMBERS, CONDITIONS, ("dry", 0.5), base, **kw)


def test_every_design_on_every_member_and_condition(calls):
    long = designs_on_members([{}, {"K_p": 2.0}], MEMBERS, CONDITIONS, settings={"s": 1},
                              threads=2, t_max=50.0)
    (call,) = calls
    assert call["settings"] == {"s": 1} and call["threads"] == 2
    assert call["model"] is None and call["with_inputs"] is False
    assert call["runs"][:2] == [{"k": 1.0, "runway": "dry", "sink_speed": 0.5, "t_max": 50.0},
                                {"k": 1.0, "runway": "wet", "sink_speed": 0.5, "t_max": 50.0}]
    assert call["runs"][6] == {"k": 2.0, "K_p": 2.0, "runway": "dry", "sink_speed": 0.5,
                               "t_max": 50.0}
    assert list(long["design"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert list(long["member"]) == ["m1", "m1", "m2", "m2"] * 2
    assert list(long["runway"]) == ["dry", "wet"] * 4
    assert list(long["condition"]) == ["dry/0.5", "wet/0.5"] * 4
    assert list(long["sink_speed"]) == [0.5] * 8
    assert long["x_f"].tolist() == [410.0, 460.0, 420.0, 470.0, 408.0, 458.0, 418.0, 468.0]
    designs_on_members([{}], MEMBERS[:1], CONDITIONS[:1])
    assert calls[-1]["runs"] == [{"k": 1.0, "runway": "dry", "sink_speed": 0.5}]  # no t_max
    m = member_baselines(MEMBERS, CONDITIONS, t_max=9.0)
    assert set(m["design"]) == {0} and calls[-1]["runs"][0]["t_max"] == 9.0 and len(m) == 4


def test_references_are_the_worst_baselines_and_each_members_own(calls):
    p = _problem()
    # baselines (K_p 0): lambda_max 0.074, 0.094 (m1 dry, wet), 0.084, 0.104 (m2)
    assert p.references == {"lambda_max0": pytest.approx(0.104), "x_f0": 420.0}
    assert p.objective_scale == (pytest.approx(0.104), 420.0)
    assert set(p.member_refs) == {"m1", "m2"}
    assert p.member_refs["m1"] == {f"{c}0": pytest.approx(criteria_of(
        {"k": 1.0, "runway": "dry", "sink_speed": 0.5})[c]) for c in CRIT}
    assert p.member_refs["m2"]["A_lambda_max0"] == pytest.approx(0.02)
    assert p.member_refs["m2"]["x_f0"] == 420.0  # the nominal condition's, not the wet's
    assert p.base == {"m1": {"k": 1.0}, "m2": {"k": 2.0}}
    assert p.constraint_names == [f"g_{c}@{m}" for m in ("m1", "m2")
                                  for c in ("x_f", "A_lambda", "A_lambda_hf", "A_Mb_hf")]
    with pytest.raises(InputError, match="'aggregate': value 'median' is not allowed"):
        _problem(aggregate="median")


def test_worst_case_objectives_and_member_constraints_by_hand(calls):
    p = _problem(t_max=30.0)
    rec = p.evaluate(np.array([0.2]), "s")  # one point, not a 2-d array: K_p 2
    assert calls[-1]["runs"][0]["t_max"] == 30.0 and len(rec) == 1
    r = rec.iloc[0]
    assert r["K_p"] == pytest.approx(2.0)
    # lambda_max 0.066, 0.086 (m1 dry, wet), 0.076, 0.096 (m2): worst 0.096, mean 0.081
    assert r["worst_lambda_max"] == pytest.approx(0.096)
    assert r["mean_lambda_max"] == pytest.approx(0.081)
    assert r["std_lambda_max"] == pytest.approx(np.sqrt(125e-6))  # population std
    assert r["lambda_objective"] == pytest.approx(0.096)
    assert r["worst_x_f_nominal"] == 418.0 and r["n_ok"] == 4
    assert r["lambda_max@m2@wet/0.5"] == pytest.approx(0.096)
    assert r["x_f@m1@wet/0.5"] == 458.0 and r["x_f@m2@dry/0.5"] == 418.0
    # each member against its own baseline at the nominal condition (limits: x_f0; 0.5, 0.1
    # x A_lambda_max0 = 0.01 for m1, 0.02 for m2; 0.1 x A_Mb_max0 = 100)
    expect = {"g_x_f@m1": 408 / 410 - 1, "g_A_lambda@m1": 0.2, "g_A_lambda_hf@m1": -0.3,
              "g_A_Mb_hf@m1": -0.4, "g_x_f@m2": 418 / 420 - 1, "g_A_lambda@m2": -0.4,
              "g_A_lambda_hf@m2": -0.55, "g_A_Mb_hf@m2": -0.4}
    for c, v in expect.items():
        assert r[c] == pytest.approx(v), c
    assert not r["feasible"] and r["status"] == "ok"
    assert r["penalised"] == pytest.approx(0.096 / 0.104 + 10.0 * 0.2)
    # K_p 0.5: A_lambda 0.0045 <= 0.005, feasible on both members
    ok = p.evaluate(np.array([[0.05]]), "s").iloc[0]
    assert ok["feasible"] and ok["penalised"] == pytest.approx(ok["worst_lambda_max"] / 0.104)
    assert ok["evaluation"] == 1


def test_mean_plus_k_standard_deviations(calls):
    p = _problem(aggregate="mean_std", k=1.5)
    r = p.evaluate(np.array([[0.2]]), "s").iloc[0]
    assert r["lambda_objective"] == pytest.approx(0.081 + 1.5 * np.sqrt(125e-6))
    assert r["penalised"] == pytest.approx(r["lambda_objective"] / 0.104 + 2.0)
    assert _problem(aggregate="mean_std").evaluate(np.array([[0.2]]), "s").iloc[0][
        "lambda_objective"] == pytest.approx(0.081 + 2.0 * np.sqrt(125e-6))


def test_a_run_that_does_not_stop_fails_the_design(calls):
    p = _problem()
    r = p.evaluate(np.array([[0.8]]), "s").iloc[0]  # K_p 8: m2 on the wet runway, t_max
    assert r["n_ok"] == 3 and r["status"] == "failed" and not r["feasible"]
    assert all(np.isinf(r[c]) for c in p.constraint_names) and r["penalised"] == FAILED
    d = designs_on_members([{"K_p": 8.0}], MEMBERS, CONDITIONS)
    assert p.member_constraints(d) == [np.inf] * 8
    g = p.member_constraints(designs_on_members([{"K_p": 2.0}], MEMBERS, CONDITIONS))
    assert g == pytest.approx([408 / 410 - 1, 0.2, -0.3, -0.4, 418 / 420 - 1, -0.4, -0.55, -0.4])


def test_the_uncertainty_robust_optimum_by_hand(calls):
    # the worst case is m2 on the wet runway, lowest at K_p 3; m1's A_lambda (0.004 + 0.001
    # K_p <= 0.005) allows K_p <= 1: the constrained optimum is K_p = 1
    p = _problem()
    res = optimise_uncertain(p, {"K_p": 5.0}, {"initial_step": 0.125, "min_step": 1e-4,
                                               "max_evaluations": 200},
                             {"max_evaluations": 40, "xatol": 1e-4, "fatol": 1e-9})
    assert res["feasible"] and res["variables"]["K_p"] == pytest.approx(1.0, abs=2e-3)
    lam = 0.05 + 0.02 + 0.001 * (res["variables"]["K_p"] - 3.0) ** 2 + 0.02 + 0.005
    assert res["worst_lambda_max"] == pytest.approx(lam)
    assert res["lambda_objective"] == res["worst_lambda_max"]
    assert res["worst_x_f_nominal"] == pytest.approx(420.0 - res["variables"]["K_p"])
    hist = pd.concat(p.records, ignore_index=True)
    assert res["evaluations"] == len(hist) and set(hist["stage"]) >= {"nelder_mead"}
    # the best feasible evaluation of the history, not the last
    feas = hist[hist["feasible"]]
    assert res["lambda_objective"] == pytest.approx(feas["lambda_objective"].min())
    # no feasible design in the box: the lowest penalised is returned, marked infeasible
    q = UncertainProblem({"K_p": [2.0, 10.0]}, MEMBERS, CONDITIONS, ("dry", 0.5),
                         member_baselines(MEMBERS, CONDITIONS))
    res = optimise_uncertain(q, {"K_p": 6.0}, {"initial_step": 0.25, "min_step": 1e-3,
                                               "max_evaluations": 100})
    hist = pd.concat(q.records, ignore_index=True)
    assert not res["feasible"] and res["evaluations"] == len(hist)
    best = hist.loc[hist["penalised"].idxmin()]
    assert res["variables"]["K_p"] == pytest.approx(best["K_p"])
    assert res["worst_lambda_max"] == pytest.approx(best["worst_lambda_max"])
    assert "nelder_mead" not in set(hist["stage"])  # no Nelder-Mead asked


def test_the_price_table_by_hand(calls):
    long = designs_on_members([{}, {"K_p": 2.0}, {"K_p": 8.0}], MEMBERS, CONDITIONS)
    t = price_table(long, {0: "baseline", 2: "risky", 1: "d"}, "m2", "dry/0.5")
    assert list(t["design"]) == ["baseline", "risky", "d"]
    b, r, d = (t.iloc[i] for i in range(3))
    # the baseline: lambda_max 0.074, 0.094, 0.084, 0.104
    assert b["worst_lambda_max"] == pytest.approx(0.104)
    assert b["mean_lambda_max"] == pytest.approx(0.089)
    assert b["spread_lambda_max"] == pytest.approx(0.03)
    assert b["worst_x_f_nominal"] == 420.0
    assert b["lambda_max_study_nominal"] == pytest.approx(0.084)  # m2 on dry/0.5
    assert b["x_f_study_nominal"] == 420.0 and bool(b["all_ok"])
    # K_p 2: 0.066, 0.086, 0.076, 0.096; x_f 408 and 418 at the nominal condition
    assert d["worst_lambda_max"] == pytest.approx(0.096)
    assert d["mean_lambda_max"] == pytest.approx(0.081)
    assert d["spread_lambda_max"] == pytest.approx(0.03)
    assert d["worst_x_f_nominal"] == 418.0 and d["x_f_study_nominal"] == 418.0
    assert d["lambda_max_study_nominal"] == pytest.approx(0.076)
    # K_p 8 does not stop on m2's wet run
    assert not r["all_ok"] and r["worst_x_f_nominal"] == 412.0
    assert r["lambda_max_study_nominal"] == pytest.approx(0.05 + 0.02 + 0.025 + 0.005)
    t = price_table(long, {1: "d"}, "m1", "wet/0.5")
    assert t.iloc[0]["lambda_max_study_nominal"] == pytest.approx(0.086)
    assert t.iloc[0]["x_f_study_nominal"] == 458.0 and t.iloc[0]["worst_x_f_nominal"] == 468.0


def test_the_baselines_and_the_problem_hand_on_the_settings_and_threads(calls):
    member_baselines(MEMBERS, CONDITIONS, settings={"window": 64}, threads=3)
    assert calls[-1]["settings"] == {"window": 64} and calls[-1]["threads"] == 3
    p = _problem(settings={"s": 2}, threads=4)
    p.evaluate(np.array([[0.5]]), "s")
    assert calls[-1]["settings"] == {"s": 2} and calls[-1]["threads"] == 4


def test_the_uncertain_search_follows_its_options(calls):
    def run(pattern, nm=None, **kw):
        p = _problem()
        res = optimise_uncertain(p, {"K_p": 5.0}, pattern, nm, **kw)
        return res, set(pd.concat(p.records, ignore_index=True)["stage"])

    pat = {"initial_step": 0.125, "min_step": 1e-4, "max_evaluations": 200}
    # the pattern search's own budget
    assert run({**pat, "max_evaluations": 6})[0]["evaluations"] == 6
    # Nelder-Mead only with a positive budget (none given: none)
    tol = {"xatol": 1e-4, "fatol": 1e-9}
    assert run(pat, tol)[1] == {"pattern_search"}
    assert run(pat, {**tol, "max_evaluations": 0})[1] == {"pattern_search"}
    res, stages = run(pat, {**tol, "max_evaluations": 1})
    assert stages == {"pattern_search", "nelder_mead"}
    assert res["evaluations"] == run(pat)[0]["evaluations"] + 1
    # spread-out starts from the seed: the same seed, the same search
    a, b = run(pat, starts=3, seed=0)[0], run(pat, starts=3, seed=0)[0]
    assert a == b
    assert run(pat, starts=3, seed=5)[0]["evaluations"] != a["evaluations"]
