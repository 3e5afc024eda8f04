"""What decides the headline results, against answers worked out by hand: the report's
verdict rules, the identification's group table with configured limits, the robustness
claims, the Pareto picks, the constraints and the penalty, and the paper's tables as typed
into ``paper.py`` (checked by the relations the paper's own numbers obey)."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from gearwalk.analysis.optimisation import FAILED, constraint_limit, constraint_values, record
from gearwalk.analysis.robustness import pareto_pick
from gearwalk.definitions.paper import (
    OPTIMA,
    PAPER,
    REFERENCES,
    TABLE2,
    TABLE3,
    TABLE3_TOP5,
    TABLE7,
)
from gearwalk.identification.ranking import group_rows
from gearwalk.presentation.prose import spread_pick
from gearwalk.presentation.verdicts import TOL, group_verdicts, robustness_claims, verdicts
from gearwalk.presentation.verdicts import band_verdict as _verdict

# --- the paper's numbers as typed -----------------------------------------------------------

def test_table3_top5_is_the_five_largest_averages():
    # (the column sums and the average column: test_sensitivity.test_paper_table3_as_typed)
    top = sorted(TABLE3, key=lambda k: -TABLE3[k][5])[:5]
    assert set(top) == set(TABLE3_TOP5) == set(PAPER.table3_top5)


def test_optima_improvements_follow_from_their_lambda_max_and_table2():
    lam0 = TABLE2["lambda_max"]["model"]
    for case, o in OPTIMA.items():
        assert o["improvement"] == pytest.approx(100 * (1 - o["lambda_max"] / lam0), abs=0.006), case
    assert REFERENCES["x_f0"] == TABLE2["x_f"]["model"]


def test_table7_is_a_front_ordered_by_decreasing_b():
    t7 = np.array(TABLE7)
    assert len(t7) == 9 and np.all(np.diff(t7[:, 3]) < 0)
    assert np.all(np.diff(t7[:, 4]) < 0) and np.all(np.diff(t7[:, 5]) > 0)  # no row dominated


# --- the verdict rules -------------------------------------------------------------------------

@pytest.mark.parametrize("err,expect", [
    (0.0, "reproduced"), (5.0, "reproduced"), (-5.0, "reproduced"), (5.01, "partly"),
    (-10.0, "partly"), (10.01, "not"), (-40.0, "not"), (float("nan"), "not"), (None, "not"),
    (float("inf"), "not")])
def test_verdict_bands(err, expect):
    assert _verdict(err, TOL["table2"]) == expect


def _groups(B_met=48, designs=10, rho=(0.7, 0.65, 0.61, 0.2, -0.1), d_met=(True, True, False)):
    cols = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf")
    return {"A": {"meets": True, "n_met": 28, "n_targets": 28, "worst": "baseline x_f -4.6 %",
                  "J_all": 0.133, "ratio": 0.75, "z_ratio": 0.28, "spearman": 0.95,
                  "ratio_paper": 0.736, "ratio_tolerance": 0.05, "spearman_limit": 0.9},
            "B": {"n_met": B_met, "n": 50, "designs_feasible": designs, "n_designs": 12,
                  "worst": "table7_2 x_f +3 %", "meets": B_met >= 47 and designs >= 11,
                  "need_statements": 47, "need_designs": 11},
            "C": {"spearman": dict(zip(cols, rho)), "min_spearman": min(rho), "meets": False,
                  "gains_lambda": 0.48, "n": 120, "limit": 0.6},
            "D": {"checks": [{"statement": f"s{i}", "ours": 1.0, "met": m}
                             for i, m in enumerate(d_met)], "meets": all(d_met),
                  "windows": [], "limit_hz": 2.0}}


def _study(groups):
    return {"identification": {"study_model": {"groups": groups}, "best_form": "torque_lag"}}


def test_group_verdicts_rows_in_full():
    g = _groups()
    rows = group_verdicts(_study(g))
    grp = "Identification (the study model)"
    assert rows[0] == {"group": grp, "item": "A: the 28 targets and the Table 7 trend",
                       "paper": "28 of 28", "ours": "28 of 28",
                       "difference": "worst baseline x_f -4.6 %", "verdict": "reproduced",
                       "note": "form torque_lag; J 0.1330", "why": "diff-identification"}
    assert rows[1] == {"group": grp, "item": "B: the statements of Sections 3.3 and 5.1.4, the "
                       "designs feasible", "paper": "50 of 50; 12 of 12",
                       "ours": "48 of 50; 10 of 12", "difference": "worst table7_2 x_f +3 %",
                       "verdict": "partly", "note": "met: at least 47 statements and 11 designs",
                       "why": "diff-B"}
    assert rows[2] == {"group": grp, "item": "C: Table 3 from a reduced LHS, per-column rank "
                       "correlation", "paper": "1.0 each",
                       "ours": "x_f +0.70, lambda_max +0.65, A_lambda +0.61, A_lambda_hf +0.20, "
                               "A_Mb_hf -0.10",
                       "difference": "the gains' share of lambda_max 0.5 % (paper 32.4 %)",
                       "verdict": "partly", "note": "120 samples; met: every column at least 0.6",
                       "why": "diff-C"}
    g["D"]["windows"] = [{"window": "1.5-2.5 s", "torque_hz": 8.0, "gear_walk_hz": 2.0},
                         {"window": "8.0-9.0 s", "ended": True}]
    assert group_verdicts(_study(g))[3] == {
        "group": grp, "item": "D: Fig. 6's frequencies of the baseline",
        "paper": "torque 4 Hz, then 6/11 Hz; gear walk 4 Hz, falling",
        "ours": "1.5-2.5 s: torque 8 Hz, gear walk 2 Hz", "difference": "2 of 3 statements",
        "verdict": "partly", "note": "within 2 Hz", "why": "diff-D"}
    # an own reference of four targets and no Table 7: A counts what there is
    own = {"A": {**g["A"], "n_targets": 4, "n_met": 3, "ratio": float("nan"), "meets": False}}
    a = group_verdicts(_study(own))
    assert len(a) == 1 and a[0]["item"] == "A: the 4 targets" and a[0]["paper"] == "4 of 4"
    assert a[0]["ours"] == "3 of 4" and a[0]["verdict"] == "not"
    assert group_verdicts({"identification": {"study_model": {}}}) == []
    # a reference without statements: B is not compared (it read "0 of 0; 0 of 0 -> partly")
    none = {**g, "B": {"n_met": 0, "n": 0, "designs_feasible": 0, "n_designs": 0,
                       "worst": "", "meets": False}}
    assert [r["item"][0] for r in group_verdicts(_study(none))] == ["A", "C", "D"]


def test_group_verdicts_follow_the_rules_stated_in_their_notes():
    rows = {r["item"][0]: r for r in group_verdicts(_study(_groups()))}
    assert rows["A"]["verdict"] == "reproduced"
    assert rows["B"]["verdict"] == "partly"  # 48 >= 47 statements but 10 < 11 designs
    assert rows["B"]["ours"] == "48 of 50; 10 of 12"
    assert rows["C"]["verdict"] == "partly"  # three columns of five at >= 0.6
    assert rows["D"]["verdict"] == "partly"  # one statement of three missed
    assert rows["B"]["note"] == "met: at least 47 statements and 11 designs"
    worse = {r["item"][0]: r for r in group_verdicts(_study(_groups(
        B_met=39, rho=(0.7, 0.65, 0.59, 0.2, -0.1), d_met=(True, False, False))))}
    assert [worse[g]["verdict"] for g in "BCD"] == ["not", "not", "not"]  # 39 < 0.8 * 50


def test_group_verdicts_and_rows_read_the_configured_limits():
    g = _groups()
    g["B"].update(need_statements=40, need_designs=10, meets=True)
    g["C"]["limit"] = 0.5
    g["D"]["limit_hz"] = 3.0
    rows = {r["item"][0]: r for r in group_verdicts(_study(g))}
    assert rows["B"]["verdict"] == "reproduced"
    assert rows["B"]["note"] == "met: at least 40 statements and 10 designs"
    assert rows["C"]["note"] == "120 samples; met: every column at least 0.5"
    assert rows["D"]["note"] == "within 3 Hz"
    t = group_rows([], study=g)
    b = t[t["group"] == "B"].set_index("check")
    assert b.loc["statements within tolerance", "limit"] == ">= 40 of 50"
    assert bool(b.loc["published designs feasible", "met"])  # 10 >= 10
    c = t[(t["group"] == "C") & t["check"].str.startswith("Table 3")]
    assert list(c["met"]) == [True, True, True, False, False]
    assert set(c["limit"]) == {">= 0.5"}
    a = t[t["group"] == "A"].set_index("check")
    assert a["limit"].iloc[1] == "0.736 +- 0.05" and a["limit"].iloc[2] == ">= 0.9"
    assert list(a["met"]) == [True, True, True]


def _result(**kw):
    return SimpleNamespace(**kw)


def test_verdicts_of_a_hand_made_study():
    t2 = pd.DataFrame({"quantity": ["x_f", "sigma_max"], "paper_model": [488.4, 0.83],
                       "this_model": [466.0, 0.83], "error_vs_paper_model_pct": [-4.6, 12.0]})
    # a front whose lambda_max spans 0.0539-0.0732 exactly and x_f 9 % above the paper's ends
    front = pd.DataFrame({"lambda_max": [0.0539, 0.0732], "x_f": [1.09 * 456.1, 1.09 * 506.3]})
    d = {"table2": t2,
         "optima": {"feedback": _result(improvement=1.35 + 6.0, variables={"K_I": 2000.0},
                                        criteria={"x_f": 470.0}),
                    "feedforward": _result(improvement=25.68 - 4.0, variables={"K_I": 50.0},
                                           criteria={"x_f": 463.0}),
                    "structure_feedback": _result(improvement=10.81 + 21.8, variables={},
                                                  criteria={"x_f": 465.7})},
         "paper_optima": {"feedback": {"variants": {"augmented_lagrangian": {
             "lambda_improvement_pct": 0.0, "variables": {"K_p": 544.0, "K_I": 2236.0},
             "criteria": {"x_f": 460.0}}}}},
         "ensemble": [{"conclusion": "table5 design: lambda_max reduction [%]", "paper": 1.35,
                       "values": "3.35; 4.0", "min": 3.35, "max": 4.0, "n_members": 2},
                      {"conclusion": "Table 7: lambda_max ratio", "paper": 0.74, "values": "1"}],
         "front": front,
         "identification": {"study_model": {"ratio": 0.736 + 0.06, "spearman": 0.9}},
         "robustness_claims": [{"claim": "c", "holds": False, "evidence": "e"}]}
    rows = {r["item"]: r for r in verdicts(d)}
    t2, t7 = "Table 2 (validation)", "Table 7 (Pareto set)"
    # (no contributions in d: no Table 3 rows; test_table3_verdicts_per_column has them)
    assert [r["item"] for r in verdicts(d)] == [
        "x_f", "sigma_max", "feedback: lambda_max reduction [%]",
        "feedback with the paper's optimiser (augmented lagrangian)",
        "feedforward: lambda_max reduction [%]", "structure_feedback: lambda_max reduction [%]",
        "table5 design: lambda_max reduction [%]", "range of lambda_max [rad]",
        "range of x_f [m]", "trend: lambda_max(b = 17) / lambda_max(b = 675)", "c"]
    assert rows["x_f"] == {"group": t2, "item": "x_f", "paper": 488.4, "ours": 466.0,
                           "difference": "-4.6 %", "verdict": "reproduced",
                           "note": "baseline model against the paper's model",
                           "why": "diff-identification"}
    assert rows["sigma_max"]["verdict"] == "not"  # 12 % is beyond 10 %
    # +6.0 pp: beyond 5 pp, within 15 pp but 444 % of 1.35: not by the numbers, and ours
    # (7.35 %) is no longer "little" (< 5 %): not
    fb = rows["feedback: lambda_max reduction [%]"]
    assert (fb["verdict"], fb["difference"], fb["why"]) == ("not", "+6.0 pp", "diff-case-feedback")
    assert fb["note"].startswith("our optimiser (multi-start pattern search, Nelder-Mead): K_I "
                                 "= 2000, x_f 470.0 m (paper 456.9 m); ")
    # 0 against 1.35: within 5 pp but 100 % of it: not reproduced; the paper's conclusion
    # (the feedback gains alone buy little) holds: partly
    po = rows["feedback with the paper's optimiser (augmented lagrangian)"]
    assert po["verdict"] == "partly" and po["ours"] == 0.0 and po["difference"] == "-1.4 pp"
    assert "its conclusion holds: the feedback gains alone buy little" in po["note"]
    assert po["note"].startswith("MATLAB's patternsearch then fminsearch, emulated, from the "
                                 "baseline: K_p 544.0, K_I 2\u202f236; x_f 460.0 m; ")
    # -4.0 pp: within 5 pp and 15.6 % of 25.68: reproduced
    assert rows["feedforward: lambda_max reduction [%]"]["verdict"] == "reproduced"
    # +21.8 pp: not (the structure + feedback case has no qualitative conclusion to save it)
    assert rows["structure_feedback: lambda_max reduction [%]"]["verdict"] == "not"
    # the paper's table 5 design: the best calibration 3.35 against 1.35: +2.0 pp, 148 %:
    # not by the numbers; 3.35 < 5: the feedback conclusion holds: partly
    t5 = rows["table5 design: lambda_max reduction [%]"]
    assert (t5["verdict"], t5["ours"], t5["difference"], t5["why"]) == (
        "partly", "3.4-4.0", "+2.0 pp (best calibration)", "diff-designs")
    assert rows["range of lambda_max [rad]"] == {
        "group": t7, "item": "range of lambda_max [rad]", "paper": "0.05390-0.07320",
        "ours": "0.05390-0.07320", "difference": "ends within 0 %", "verdict": "reproduced",
        "note": "2 members (paper 9)", "why": "diff-front"}
    assert rows["range of x_f [m]"]["verdict"] == "reproduced"  # 9 % is within 10 %
    assert rows["range of x_f [m]"]["difference"] == "ends within 9 %"
    trend = rows["trend: lambda_max(b = 17) / lambda_max(b = 675)"]
    assert trend["paper"] == pytest.approx(0.0539 / 0.0732) and trend["ours"] == pytest.approx(0.796)
    assert trend["verdict"] == "partly" and trend["difference"] == "+0.060"  # beyond 0.05
    assert rows["c"] == {"group": "Section 5.1.5 (robustness)", "item": "c", "paper": "yes",
                         "ours": "no", "difference": "e", "verdict": "not", "note": "",
                         "why": "diff-robustness"}
    # a case the reference has no row for is not in the verdict table (it is reported by its
    # own objective instead); no Table 7 in the reference: no Table 7 rows
    extra = {**d, "optima": {**d["optima"], "mine": d["optima"]["feedback"]}}
    assert not any(r["item"].startswith("mine") for r in verdicts(extra))
    no7 = [r for r in verdicts(d, replace(PAPER, name="x", table7=[])) if "Table 7" in r["group"]]
    assert no7 == []
    # against another reference the same rows say whose numbers they are
    own = replace(PAPER, name="drop test")
    rows_own = {r["item"]: r for r in verdicts(d, own)}
    assert rows_own["x_f"]["note"] == "baseline model against drop test"
    assert rows_own["range of x_f [m]"]["note"] == "2 members (drop test: 9)"
    assert rows_own["c"]["paper"] == "claimed by the paper"
    assert rows_own["c"]["group"] == "the paper's Section 5.1.5 (robustness)"


@pytest.mark.parametrize("ours,paper,case,expect", [
    (10.81, 10.81, None, "reproduced"), (15.81, 10.81, None, "reproduced"),  # 5 pp, 46 %?
    (0.0, 1.35, None, "not"), (0.0, 1.35, "feedback", "partly"), (6.0, 1.35, "feedback", "not"),
    (25.68 + 5.0, 25.68, "feedforward", "reproduced"), (25.68 + 5.1, 25.68, None, "partly"),
    (25.68 - 12.0, 25.68, None, "partly"), (25.68 - 14.0, 25.68, None, "not"),  # 47, 55 %
    (25.68 - 15.1, 25.68, None, "not"),
    (25.68 - 15.1, 25.68, "feedforward", "not"), (16.0, 25.68, "feedforward", "partly"),
    (float("nan"), 1.0, None, "not")])
def test_improvement_verdict_needs_the_absolute_and_the_relative_tolerance(ours, paper, case,
                                                                          expect):
    from gearwalk.presentation.verdicts import improvement_verdict

    # reproduced: within 5 pp and 20 % of the published value; partly: within 15 pp and
    # 50 %, or the paper's conclusion holding (feedback: ours < 5 %; feedforward: >= 15 %)
    if (ours, paper) == (15.81, 10.81):  # 5 pp but 46 % of 10.81: only partly
        expect = "partly"
    assert improvement_verdict(ours, paper, case)[0] == expect


def _long(table: dict) -> pd.DataFrame:
    """Contributions [%] in long form from ``{parameter: (x_f, lambda_max, A_lambda,
    A_lambda_hf, A_Mb_hf)}``."""
    cols = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf")
    return pd.DataFrame([{"parameter": p, "response": c, "contribution": v}
                         for p, vals in table.items() for c, v in zip(cols, vals)])


def test_table3_verdicts_per_column():
    from gearwalk.presentation.verdicts import table3_verdicts

    # the paper's own Table 3: every statement holds, every rank correlation is 1
    paper = {k: v[:5] for k, v in TABLE3.items()}
    rows = {r["item"].split(" column")[0]: r for r in table3_verdicts(_long(paper))}
    assert [r["verdict"] for r in rows.values()] == ["reproduced"] * 6
    assert rows["x_f"]["difference"] == "1 of 1 named in our top 1 (K_p); rank correlation +1.00"
    assert rows["A_Mb_hf"]["difference"] == "the PID gains 60 %; rank correlation +1.00"
    avg = rows["five most influential parameters (average"]
    assert avg["difference"] == "5 of 5 shared; rank correlation +1.00"
    assert all(r["why"] == "diff-table3" for r in rows.values())
    # ours: lambda_max all k_lambda (86.6 %, the gains 0.5 %): its named pair 1 of 2, the
    # column's rank correlation low; x_f reversed: K_p last
    ours = {k: list(v) for k, v in paper.items()}
    for k in ours:
        ours[k][1] = 1.0
    ours["k_lambda"][1], ours["K_p"][1], ours["K_I"][1], ours["K_D"][1] = 86.6, 0.2, 0.2, 0.1
    ours["c_lambda"][1] = 0.5
    order = sorted(paper, key=lambda k: paper[k][0])  # x_f: the paper's smallest first
    for rank, k in enumerate(order):
        ours[k][0] = float(30 - 3 * rank)  # reversed
    rows = {r["item"].split(" column")[0]: r for r in table3_verdicts(_long(ours))}
    lam = rows["lambda_max"]
    assert lam["verdict"] == "not", lam  # c_lambda not second, rank correlation below 0.6
    assert lam["difference"].startswith("1 of 2 named in our top 2 (k_lambda, ")
    assert rows["x_f"]["verdict"] == "not"  # K_p last, rho -1
    assert rows["x_f"]["difference"] == f"0 of 1 named in our top 1 ({order[0]}); rank " \
        "correlation -1.00"
    assert rows["A_lambda"]["verdict"] == "reproduced"  # untouched
    # no Table 3 in the reference: no rows
    assert table3_verdicts(_long(paper), replace(PAPER, name="x", table3={})) == []


def test_the_tally_counts_the_rows():
    from gearwalk.presentation.verdicts import tally

    rows = [{"verdict": v} for v in ("reproduced", "not", "partly", "reproduced")]
    assert tally(rows) == {"reproduced": 2, "partly": 1, "not": 1}


def test_regime_faults_and_banner():
    from gearwalk.presentation.regime import regime_banner, regime_faults

    good = {"torque_limited": 0.006, "releasing": 0.38, "sigma_mean": 0.150}
    assert regime_faults(good, 0.15) == []
    held = {"torque_limited": 0.942, "releasing": 0.0074, "sigma_mean": 0.0719}
    f = regime_faults(held, 0.15)
    assert f == ["the baseline brakes with the torque at its limit M_sm for 94 % of the braked "
                 "roll (more than 50 %)", "its anti-skid releases the brake in 0.7 % of the "
                 "braked roll (less than 2 %)", "it holds a mean slip of 0.072 against its "
                 "target 0.15"]
    assert regime_faults({"torque_limited": 0.5, "releasing": 0.02}, 0.15) == []  # the limits
    assert regime_faults({"x_f": 1.0}) == []  # results before the regime's criteria
    d = {"baseline": held, "baseline_params": {"sigma_m": 0.15},
         "optima": {"quiet_gear": _result(criteria=held)},
         "identification": {"study_model": {"n_targets": 4, "n_met": 3}}, "ensemble": []}
    b = regime_banner(d)
    assert b["headline"].startswith("The anti-skid does not regulate on this aircraft")
    assert b["details"][:3] == f and b["details"][3].startswith("the quiet_gear optimum brakes")
    assert b["details"][-1].startswith("the identification admitted no calibration")
    ok = {**d, "baseline": good, "optima": {}, "ensemble": [{"conclusion": "x"}]}
    assert regime_banner(ok) is None
    weak = {**ok, "identification": {"study_model": {"n_targets": 4, "n_met": 1}}}
    assert regime_banner(weak) == {"headline": "The identification behind these results is "
                                   "weak.", "details": ["the identification met 1 of the 4 "
                                                        "targets of the paper (fewer than half)"]}


# --- the robustness claims, the picks ------------------------------------------------------------

def _grid(xf=(450, 480, 600), lam=(0.07, 0.06, 0.04), lam_sink2=0.075, ts=(9.0, 8.9),
          status="ok"):
    rows = [{"design": "d", "runway": rw, "sink_speed": 0.5, "x_f": x, "lambda_max": la,
             "t_stop": 9.0, "status": "ok"} for rw, x, la in zip(("dry", "wet", "icy"), xf, lam)]
    rows[0]["t_stop"] = ts[0]
    rows.append({"design": "d", "runway": "dry", "sink_speed": 2.0, "x_f": 452,
                 "lambda_max": lam_sink2, "t_stop": ts[1], "status": status})
    rows.append({"design": "other", "runway": "dry", "sink_speed": 0.5, "x_f": 1.0,
                 "lambda_max": 9.0, "t_stop": 0.0, "status": "ok"})
    return pd.DataFrame(rows)


def test_robustness_claims_on_a_hand_made_grid():
    assert robustness_claims(_grid(), "d") == [
        {"claim": "lower friction, longer taxiing distance (Fig. 9a)", "holds": True,
         "evidence": "dry 450 m, wet 480 m, icy 600 m"},
        {"claim": "lower friction, gentler gear walk (Fig. 9c)", "holds": True,
         "evidence": "dry 0.0700 rad, wet 0.0600 rad, icy 0.0400 rad"},
        {"claim": "larger sink speed, peak gear walk a little larger (Fig. 10a)", "holds": True,
         "evidence": "at 0.5, 2 m/s: 0.0700, 0.0750 rad"},
        {"claim": "larger sink speed, braking time slightly shorter (Fig. 10)", "holds": True,
         "evidence": "at 0.5, 2 m/s: 9.00, 8.90 s"},
        {"claim": "stable on every runway and sink speed (all runs stop normally)",
         "holds": True, "evidence": "5 of 5 runs ok"}]
    # equal values do not count as "longer" or "gentler"; an equal braking time is "shorter"
    flat = robustness_claims(_grid(xf=(450, 450, 600), lam=(0.07, 0.07, 0.04), ts=(9.0, 9.0)), "d")
    assert [c["holds"] for c in flat] == [False, False, True, True, True]
    # a design on one runway and one sink speed has only the stability claim
    one = pd.DataFrame([{"design": "d", "runway": "dry", "sink_speed": 0.5, "x_f": 1.0,
                         "lambda_max": 0.1, "t_stop": 9.0, "status": "ok"}])
    assert [c["claim"][:6] for c in robustness_claims(one, "d")] == ["stable"]
    # lambda_max 20 % larger at the larger sink speed is not "a little larger"
    c = robustness_claims(_grid(lam_sink2=0.084, ts=(9.0, 9.1), status="diverged"), "d")
    assert [x["holds"] for x in c] == [True, True, False, False, False]
    assert c[-1]["evidence"] == "4 of 5 runs ok"
    c = robustness_claims(_grid(xf=(450, 440, 600), lam=(0.07, 0.08, 0.04)), "d")
    assert [x["holds"] for x in c[:2]] == [False, False]
    assert c[0]["evidence"] == "dry 450 m, wet 440 m, icy 600 m"


def test_pareto_pick_is_the_lowest_lambda_within_the_baseline_distance():
    front = pd.DataFrame({"K_p": [1.0, 2.0, 3.0, 4.0], "x_f": [450.0, 488.4, 488.5, 520.0],
                          "lambda_max": [0.07, 0.06, 0.05, 0.04]})
    assert pareto_pick(front, ["K_p"], 488.4) == {"K_p": 2.0}  # x_f <= x_f0 counts
    assert pareto_pick(front, ["K_p"], 400.0) is None
    assert pareto_pick(front.rename(columns={"x_f": "x"}), ["K_p"], 1e9, x_f_col="x") == {"K_p": 4.0}


def test_spread_pick_takes_the_members_nearest_even_x_f():
    front = pd.DataFrame({"x_f": [0.0, 1.0, 2.0, 2.9, 3.1, 4.0, 10.0], "lambda_max": range(7)})
    picked = spread_pick(front, n=3)["x_f"].tolist()
    assert picked == [0.0, 4.0, 10.0]  # targets 0, 5, 10: 4 is the nearest to 5
    assert spread_pick(front.iloc[:2], n=3)["x_f"].tolist() == [0.0, 1.0]


# --- constraints and the penalty -----------------------------------------------------------------

REF = {"x_f0": 500.0, "A_lambda_max0": 0.4, "A_Mb_max0": 1000.0, "lambda_max0": 0.08}


def test_constraint_values_by_hand():
    df = pd.DataFrame({"x_f": [550.0, 400.0], "A_lambda": [0.3, 0.1], "A_lambda_hf": [0.02, 0.04],
                       "A_Mb_hf": [100.0, 50.0], "status": ["ok", "diverged"]})
    G = constraint_values(df, REF)
    # 550/500 - 1; 0.3/(0.5*0.4) - 1; 0.02/(0.1*0.4) - 1; 100/(0.1*1000) - 1
    assert G[0] == pytest.approx([0.1, 0.5, -0.5, 0.0])
    assert np.all(np.isinf(G[1]))
    assert constraint_limit({"criterion": "x_f", "max": 470.0}, REF) == 470.0  # absolute limit


def test_record_penalises_only_the_violations_and_fails_the_infinite():
    prob = SimpleNamespace(names=["K_p"], penalty=10.0, records=[],
                           constraint_names=["g_x_f", "g_A_lambda"])
    G = np.array([[-0.1, 0.2], [0.05, 0.0], [-1.0, -1.0], [np.inf, np.inf]])
    rec = record(prob, np.array([[1.0], [2.0], [3.0], [4.0]]), pd.DataFrame({"lambda_max": [0] * 4}),
                 G, np.array([0.9, 1.0, 0.8, 0.7]), "test")
    assert rec["penalised"].tolist() == pytest.approx([0.9 + 2.0, 1.0 + 0.5, 0.8, FAILED])
    assert rec["feasible"].tolist() == [False, False, True, False]
    assert rec["evaluation"].tolist() == [0, 1, 2, 3]
    assert rec["K_p"].tolist() == [1.0, 2.0, 3.0, 4.0] and set(rec["stage"]) == {"test"}
    assert rec["g_x_f"].tolist() == [-0.1, 0.05, -1.0, np.inf]
    assert rec["g_A_lambda"].tolist() == [0.2, 0.0, -1.0, np.inf]
    assert list(rec.columns) == ["K_p", "lambda_max", "g_x_f", "g_A_lambda", "feasible",
                                 "penalised", "stage", "evaluation"]  # no status unless given
    st = record(prob, np.array([[1.0]]), pd.DataFrame({"lambda_max": [0]}), np.array([[0.0, 0.0]]),
                np.array([1.0]), "s2", status=np.array(["failed"]))
    assert st["status"].tolist() == ["failed"] and st["stage"].tolist() == ["s2"]
    prob.records.pop()
    again = record(prob, np.array([[5.0]]), pd.DataFrame({"lambda_max": [0]}), np.array([[0.0, 0.0]]),
                   np.array([1.0]), "test")  # g = 0 is on the limit: feasible
    assert again["feasible"].tolist() == [True] and again["evaluation"].tolist() == [4]


def test_group_rows_in_full():
    g = _groups()
    form = {"form": "f1", "score": g["A"], "groups": {k: v for k, v in g.items() if k != "A"}}
    t = group_rows([form])
    expect = [
        ("A", "targets within tolerance", 28, 28, True),
        ("A", "Table 7 ratio lambda_max(b=17)/lambda_max(b=675)", 0.75, "0.736 +- 0.05", True),
        ("A", "Table 7 lambda_max Spearman", 0.95, ">= 0.9", True),
        ("B", "statements within tolerance", 48, ">= 47 of 50", True),
        ("B", "published designs feasible", 10, ">= 11 of 12", False),
        ("C", "Table 3 x_f: Spearman against the paper", 0.7, ">= 0.6", True),
        ("C", "Table 3 lambda_max: Spearman against the paper", 0.65, ">= 0.6", True),
        ("C", "Table 3 A_lambda: Spearman against the paper", 0.61, ">= 0.6", True),
        ("C", "Table 3 A_lambda_hf: Spearman against the paper", 0.2, ">= 0.6", False),
        ("C", "Table 3 A_Mb_hf: Spearman against the paper", -0.1, ">= 0.6", False),
        ("C", "the gains' share of lambda_max [%] (paper 32.4)", 0.48, "", True),
        ("D", "s0", 1.0, "", True), ("D", "s1", 1.0, "", True), ("D", "s2", 1.0, "", False)]
    assert list(t.columns) == ["form", "group", "check", "ours", "limit", "met"]
    assert set(t["form"]) == {"f1"}
    assert [tuple(r) for r in t[["group", "check", "ours", "limit", "met"]].itertuples(
        index=False)] == expect
    # on the limits exactly: |z_ratio| = 1 and a Spearman of 0.9 are met
    on = {**g["A"], "z_ratio": -1.0, "spearman": 0.9}
    a = group_rows([{"form": "f", "score": on, "groups": {}}])
    assert list(a["met"]) == [True, True, True]
    off = {**g["A"], "z_ratio": 1.01, "spearman": None, "n_met": 27}
    assert list(group_rows([{"form": "f", "score": off}])["met"]) == [False, False, False]
    # the study model comes last, under its own name
    both = group_rows([form], study=g)
    assert list(both["form"].unique()) == ["f1", "study model"] and len(both) == 28


def test_references_from_self_and_paper_by_hand():
    from gearwalk.analysis.optimisation import references_from

    base = {"x_f": 465.8, "lambda_max": 0.0716, "A_lambda_max": 0.0202, "A_Mb_max": 5908.0,
            "status": "ok", "steps": 13207}
    own = references_from("self", base)
    assert own == {"x_f0": 465.8, "lambda_max0": 0.0716, "A_lambda_max0": 0.0202,
                   "A_Mb_max0": 5908.0, "source": "self"}
    paper = references_from("paper", base)
    assert paper == {"x_f0": 488.4, "lambda_max0": 0.0716, "A_lambda_max0": 0.023,
                     "A_Mb_max0": 6600.0, "source": "paper"}
    mine = replace(PAPER, references={"x_f0": 430.0})
    assert references_from("paper", base, mine)["x_f0"] == 430.0
    with pytest.raises(ValueError) as exc:
        references_from("mine", base)
    assert str(exc.value) == ("optimisation setting 'references': value 'mine' is not allowed; "
                              "allowed: 'self', 'paper'")


def test_tables_4_to_7_share_one_sign_convention_for_x_f():
    from gearwalk.definitions.paper import optimum_table, table7

    base = {"x_f": 500.0, "lambda_max": 0.08}
    front = pd.DataFrame({"K_p": [1.0], "K_I": [1.0], "K_D": [1.0], "b": [10.0],
                          "lambda_max": [0.06], "x_f": [550.0]})
    t7 = table7(front, base)
    ours = t7[t7["source"] == "this model"].iloc[0]
    assert ours["x_f_change_pct"] == pytest.approx(10.0)  # longer stop: positive
    assert ours["lambda_improvement_pct"] == pytest.approx(25.0)  # gentler: positive
    paper = t7[t7["source"] == "paper"].iloc[0]  # b = 675: 456.1 m against 488.4 m
    assert paper["x_f_change_pct"] == pytest.approx(100 * (456.1 / 488.4 - 1))
    t4 = optimum_table("feedback", {"K_p": 1.0}, {"x_f": 550.0, "lambda_max": 0.06}, base)
    assert t4["x_f_change_pct"].iloc[-1] == pytest.approx(10.0)


def test_elapsed_is_the_span_of_one_run_of_the_jobs():
    from gearwalk.presentation.provenance import elapsed

    # two jobs side by side, then a third: from the first start to the last end
    assert elapsed([(0.0, 10.0), (2.0, 12.0), (12.5, 20.0)]) == 20.0
    # a job made by an earlier run (a gap far beyond the jobs' own times): no single run
    assert elapsed([(0.0, 10.0), (500.0, 510.0)]) is None
    # gaps of up to 2 s per job are the scheduler's
    assert elapsed([(0.0, 10.0), (13.0, 20.0)]) == 20.0
    assert elapsed([]) is None
