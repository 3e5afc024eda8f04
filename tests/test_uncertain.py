"""Design under model uncertainty (gearwalk.analysis.uncertain) on two calibrations and two conditions."""

import numpy as np
import pytest

import gearwalk as gw
from gearwalk.analysis.uncertain import (
    UncertainProblem,
    designs_on_members,
    member_baselines,
    optimise_uncertain,
    price_table,
)

STUDY = gw.resolve({}, "identified")
MEMBERS = [{"member": "study", "model": {**STUDY, "t_max": 60.0}},
           {"member": "first study", "model": {**gw.resolve({}), "t_max": 60.0}}]
CONDITIONS = [("dry", 0.5), ("wet", 0.5)]
VARIABLES = {"K_p": [10.0, 2000.0], "K_I": [0.0, 3000.0], "K_D": [0.0, 30.0], "b": [2.0, 1000.0]}


@pytest.fixture(scope="module")
def problem():
    base = member_baselines(MEMBERS, CONDITIONS)
    return UncertainProblem(VARIABLES, MEMBERS, CONDITIONS, ("dry", 0.5), base)


def test_objectives_are_the_worst_case_over_members_and_conditions(problem):
    design = {"K_p": 800.0, "K_I": 1500.0, "K_D": 6.0, "b": 64.0}
    rec = problem.evaluate(problem.to_unit(design)[None, :], "test")
    runs = gw.simulate_batch([{**m["model"], **design, "runway": rw, "sink_speed": v}
                              for m in MEMBERS for rw, v in CONDITIONS], model=None)
    assert rec["worst_lambda_max"].iloc[0] == pytest.approx(runs["lambda_max"].max())
    assert rec["worst_x_f_nominal"].iloc[0] == pytest.approx(runs["x_f"].iloc[[0, 2]].max())
    # Eqs. 15-18 on each member at the nominal condition, against that member's baseline
    first = problem.baselines[(problem.baselines["member"] == "first study")
                              & (problem.baselines["condition"] == "dry/0.5")].iloc[0]
    assert rec["g_x_f@first study"].iloc[0] == pytest.approx(runs["x_f"].iloc[2] / first["x_f"]
                                                             - 1.0)
    assert len(problem.constraint_names) == 8
    assert bool(rec["feasible"].iloc[0]) == bool((rec[problem.constraint_names] <= 0).all(axis=1)
                                                 .iloc[0])


def test_mean_std_aggregate(problem):
    p = UncertainProblem(VARIABLES, MEMBERS, CONDITIONS, ("dry", 0.5), problem.baselines,
                         aggregate="mean_std", k=1.5)
    rec = p.evaluate(np.full((1, 4), 0.5), "test")
    lam = rec[[c for c in rec.columns if c.startswith("lambda_max@")]].to_numpy()[0]
    assert rec["lambda_objective"].iloc[0] == pytest.approx(lam.mean() + 1.5 * lam.std())
    with pytest.raises(ValueError, match="'aggregate': value 'median'"):
        UncertainProblem(VARIABLES, MEMBERS, CONDITIONS, ("dry", 0.5), problem.baselines,
                         aggregate="median")


def test_the_uncertainty_robust_optimum_is_no_worse_than_its_start(problem):
    start = {"K_p": 159.3, "K_I": 48.2, "K_D": 13.9, "b": 288.7}  # the nominal optimum
    res = optimise_uncertain(problem, start, {"initial_step": 0.1, "min_step": 0.05,
                                              "max_evaluations": 20})
    s = problem.evaluate(problem.to_unit(start)[None, :], "start")
    if bool(s["feasible"].iloc[0]):
        assert res["feasible"] and res["worst_lambda_max"] <= s["worst_lambda_max"].iloc[0]
    long = designs_on_members([{}, start, res["variables"]], MEMBERS, CONDITIONS)
    price = price_table(long, {0: "baseline", 1: "nominal", 2: "robust"}, "study", "dry/0.5")
    assert list(price["design"]) == ["baseline", "nominal", "robust"]
    assert price["worst_lambda_max"].iloc[2] == pytest.approx(res["worst_lambda_max"])


def _price(meets, violation):
    import pandas as pd
    return pd.DataFrame({
        "design": ["baseline", "nominal optimum", "uncertainty-robust optimum"],
        "worst_lambda_max": [0.074, 0.064, 0.070], "mean_lambda_max": [0.05, 0.04, 0.045],
        "spread_lambda_max": [0.05, 0.05, 0.04], "worst_x_f_nominal": [480.0, 540.0, 470.0],
        "lambda_max_study_nominal": [0.072, 0.053, 0.060],
        "x_f_study_nominal": [466.0, 464.0, 455.0], "all_ok": [True] * 3,
        "members_meeting_eqs_15_18": meets, "max_violation": violation,
        "max_violation_at": ["", "x_f@4: m", "x_f@4: m" if violation[2] > 0 else ""]})


def test_summary_picks_the_design_feasible_on_every_member():
    from gearwalk.presentation.prose import uncertain_summary
    text = " ".join(uncertain_summary(_price([3, 2, 3], [0.0, 0.17, 0.0]),
                                      {"members": ["a", "b", "c"], "conditions": [1, 2]}))
    assert "should take the uncertainty-robust optimum" in text
    assert "nominal optimum has a lower worst case (0.0640 rad)" in text
    assert "x_f@4: m exceeded by 17.0 %" in text


def test_summary_says_when_no_optimised_design_is_feasible_everywhere():
    from gearwalk.presentation.prose import uncertain_summary
    text = " ".join(uncertain_summary(_price([3, 2, 2], [0.0, 0.17, 0.003]),
                                      {"members": ["a", "b", "c"], "conditions": [1, 2],
                                       "evaluations": 194}))
    assert "found none in 194 evaluations (the closest exceeds x_f@4: m by 0.3 %)" in text
    assert "should take" not in text
    assert "keep the baseline gains" in text
    assert "take the nominal optimum, which cuts the worst case by 13.5 %" in text


def test_summary_does_not_offer_a_baseline_that_breaks_the_constraints():
    from gearwalk.presentation.prose import uncertain_summary
    price = _price([0, 2, 2], [0.0, 0.17, 0.003])
    price.loc[0, ["max_violation", "max_violation_at"]] = [5.19, "A_Mb_hf@2: m"]
    text = " ".join(uncertain_summary(price, {"members": ["a", "b", "c"], "conditions": [1, 2],
                                              "evaluations": 194}))
    assert "keep the baseline gains" not in text
    assert "Nor does the baseline: it meets them on 0 of 3 calibrations" in text
    assert "take the uncertainty-robust optimum if Eqs. 15-18 must hold" in text
    assert "take the nominal optimum, which cuts the worst case by 13.5 % against" in text
