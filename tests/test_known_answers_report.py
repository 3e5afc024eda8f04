"""The report's tables and summaries (gearwalk.presentation.prose, .provenance and .report) on
hand-made results: every number in the sentences and cells worked out by hand, with its sign."""

import pandas as pd
import pytest

from gearwalk.analysis.optimisation import OptimisationResult
from gearwalk.definitions.paper import PAPER, Reference
from gearwalk.presentation.prose import (
    case_summaries,
    contributions_table,
    pareto_data,
    robust_summary,
    spread_pick,
    uncertain_summary,
)
from gearwalk.presentation.provenance import elapsed
from gearwalk.presentation.report import study_summary

BASE = {"x_f": 500.0, "lambda_max": 0.08, "A_lambda": 0.02, "sigma_max": 0.5, "M_b_max": 2e4,
        "A_lambda_max": 0.03, "A_Mb_max": 5000.0}


def _opt(objective, criteria, feasible=True, variables=None, bounds=None):
    return OptimisationResult(variables or {"K_p": 600.0, "K_I": 0.0},
                              {"x_f": 490.0, "lambda_max": 0.07, "A_lambda": 0.015, **criteria},
                              feasible, {f"{k}0": v for k, v in BASE.items()},
                              objective=objective, bounds=bounds or {})


def test_case_summaries_by_hand():
    out = case_summaries({"feedback": _opt("lambda_max", {}, bounds={"K_I": [0, 3000]}),
                          "soft": _opt("A_lambda", {"x_f": 520.0, "lambda_max": 0.09}, False,
                                       {"K_p": 1234.5})}, BASE)
    fb, soft = out
    assert fb["case"] == "feedback" and fb["objective"] == "lambda_max"
    assert fb["reduction_pct"] == pytest.approx(12.5) and fb["flags"] == [
        "K_I on its lower bound (0)"]
    assert fb["text"] == ("feedback (minimises lambda_max): lambda_max 0.07000 against the "
                          "baseline's 0.08000, 12.5 % lower; x_f 490.0 m (-2.0 %); meets its "
                          "constraints; at K_p = 600.0, K_I = 0.")
    assert soft["reduction_pct"] == pytest.approx(25.0) and soft["flags"] == []
    assert soft["text"] == ("soft (minimises A_lambda): A_lambda 0.01500 against the "
                            "baseline's 0.02000, 25.0 % lower; lambda_max +12.5 %; x_f 520.0 m "
                            "(+4.0 %); breaks its constraints; at K_p = 1\u202f234.")


def _picks():
    rows = []
    vals = {"nominal pick": ([0.06, 0.065, 0.05], [470.0, 472.0, 900.0]),
            "robust pick": ([0.062, 0.063, 0.049], [480.0, 481.0, 950.0]),
            "baseline": ([0.07, 0.072, 0.06], [488.0, 489.0, 1000.0])}
    for d, (lam, xf) in vals.items():
        for (c, rw), l, x in zip((("dry/0.5", "dry"), ("dry/1", "dry"), ("icy/0.5", "icy")),
                                 lam, xf):
            rows.append({"design": d, "condition": c, "runway": rw, "lambda_max": l, "x_f": x})
    return pd.DataFrame(rows)


def test_robust_summary_by_hand():
    wide, text = robust_summary(_picks())
    assert text == [
        "Worst case over every condition: lambda_max 0.0630 rad for the robust pick against "
        "0.0650 rad for the nominal pick (-3.1 %).",
        "Price of robustness on the nominal condition (dry/0.5): x_f 480.0 m against 470.0 m "
        "(+2.1 %), lambda_max 0.0620 against 0.0600 rad (+3.3 %).",
        "dry: longest x_f over the sink speeds, robust pick 481 m, nominal pick 472 m, "
        "baseline 489 m.",
        "icy: longest x_f over the sink speeds, robust pick 950 m, nominal pick 900 m, "
        "baseline 1000 m."]
    assert list(wide["condition"]) == ["dry/0.5", "dry/1", "icy/0.5"]
    w = wide.set_index("condition")
    assert w.loc["dry/1", "lambda_max robust pick"] == 0.063
    assert w.loc["icy/0.5", "x_f baseline"] == 1000.0
    assert w.loc["dry/0.5", "x_f nominal pick"] == 470.0
    # no robust pick: said so; a robust pick without a nominal one: nothing to compare
    p = _picks()
    _, text = robust_summary(p[p["design"] != "robust pick"])
    assert text == ["No robust front member stops within the baseline's x_f on the nominal "
                    "condition: there is no robust pick."]
    _, text = robust_summary(p[p["design"] != "nominal pick"])
    assert text == []


def _price():
    return pd.DataFrame({
        "design": ["baseline", "nominal optimum", "uncertainty-robust optimum"],
        "worst_lambda_max": [0.080, 0.060, 0.070], "worst_x_f_nominal": [500.0, 550.0, 480.0],
        "lambda_max_study_nominal": [0.072, 0.050, 0.060],
        "x_f_study_nominal": [466.0, 464.0, 455.0], "all_ok": [True] * 3,
        "members_meeting_eqs_15_18": [4, 1, 4], "max_violation": [0.0, 0.25, 0.0],
        "max_violation_at": ["", "x_f@m2", ""]})


def test_uncertain_summary_with_a_pick_by_hand():
    out = uncertain_summary(_price(), {"members": ["a", "b", "c", "d"], "conditions": [1, 2]})
    assert out == [
        "Over the 4 admissible calibrations x 2 conditions the worst peak gear walk is 0.0800 "
        "rad for the baseline, 0.0600 rad for the nominal optimum, 0.0700 rad for the "
        "uncertainty-robust optimum.",
        "Calibrations on which each design meets Eqs. 15-18 against the calibration's own "
        "baseline: baseline 4 of 4, nominal optimum 1 of 4 (worst: x_f@m2 exceeded by 25.0 %), "
        "uncertainty-robust optimum 4 of 4.",
        "The nominal optimum has a lower worst case (0.0600 rad) but breaks Eqs. 15-18 on some "
        "calibration.",
        "A practitioner who cannot know which calibration is the truth should take the "
        "uncertainty-robust optimum: the lowest worst case (0.0700 rad, +16.7 % against the "
        "nominal optimum) of the designs that keep Eqs. 15-18 on every calibration and stop on "
        "every condition. On the study's own model at the nominal condition it gives lambda_max "
        "0.0600 rad and x_f 455.0 m (the nominal optimum: 0.0500 rad, 464.0 m)."]
    # a design that does not stop on every condition is no pick, however low its worst case
    p = _price()
    p.loc[2, "all_ok"] = False
    p.loc[1, "members_meeting_eqs_15_18"] = 4
    out = uncertain_summary(p, {"members": ["a", "b", "c", "d"], "conditions": [1, 2]})
    assert "should take the nominal optimum: the lowest worst case (0.0600 rad, +0.0 % " \
           "against the nominal optimum)" in out[-1]


def test_uncertain_summary_without_a_pick_by_hand():
    p = _price()
    p.loc[2, ["members_meeting_eqs_15_18", "max_violation", "max_violation_at"]] = [
        3, 0.02, "A_Mb_hf@m4"]
    out = uncertain_summary(p, {"members": ["a", "b", "c", "d"], "conditions": [1],
                                "evaluations": 50})
    assert out[2] == ("No optimised design keeps Eqs. 15-18 on every calibration: the "
                      "uncertainty-robust search found none in 50 evaluations (the closest "
                      "exceeds A_Mb_hf@m4 by 2.0 %).")
    # the baseline meets them everywhere: keep it, or take the lowest worst case (-25 %)
    assert out[3] == (
        "A practitioner who cannot know which calibration is the truth has a trade, not a "
        "pick: keep the baseline gains if the braking distance must not grow on any "
        "calibration (worst case 0.0800 rad), or take the nominal optimum, which cuts the "
        "worst case by 25.0 % against the baseline (0.0600 rad) at the price of breaking Eqs. "
        "15-18 on 3 of the 4 calibrations (worst: x_f@m2 exceeded by 25.0 %); on the study's "
        "own model at the nominal condition it gives lambda_max 0.0500 rad and x_f 464.0 m "
        "(baseline 0.0720 rad, 466.0 m).")
    assert len(out) == 4  # the lowest is the nominal optimum itself: no comparison with it
    # the baseline breaks them too: the design meeting them on the most calibrations
    p.loc[0, ["members_meeting_eqs_15_18", "max_violation", "max_violation_at"]] = [
        2, 0.5, "x_f@m1"]
    out = uncertain_summary(p, {"members": ["a", "b", "c", "d"], "conditions": [1]})
    assert out[2].endswith("found none (the closest exceeds A_Mb_hf@m4 by 2.0 %).")
    assert out[3] == ("Nor does the baseline: it meets them on 2 of 4 calibrations (worst: "
                      "x_f@m1 exceeded by 50.0 %).")
    assert out[4].startswith(
        "A practitioner who cannot know which calibration is the truth has a trade, not a "
        "pick: take the uncertainty-robust optimum if Eqs. 15-18 must hold on as many "
        "calibrations as can be (3 of 4; worst case 0.0700 rad), or take the nominal "
        "optimum, which cuts the worst case by 25.0 % against the baseline (0.0600 rad) at "
        "the price of breaking Eqs. 15-18 on 3 of the 4 calibrations")
    # the lowest worst case is not the nominal optimum: compared with it
    p.loc[2, "worst_lambda_max"] = 0.05
    out = uncertain_summary(p.iloc[1:], {"members": ["a", "b", "c", "d"], "conditions": [1]})
    assert "take the uncertainty-robust optimum, which has the lowest worst case (0.0500 " \
           "rad) at the price of breaking Eqs. 15-18 on 1 of the 4 calibrations" in out[3]
    assert out[-1] == ("Against the nominal optimum it is -16.7 % in the worst-case lambda_max "
                       "and -12.7 % in the worst braking distance over the calibrations at the "
                       "nominal condition (480.0 against 550.0 m).")
    assert uncertain_summary(p[p["design"] == "baseline"], {"members": [1]}) == []


def test_contributions_table_cells_by_hand():
    long = pd.DataFrame({"response": ["x_f", "x_f", "lambda_max"],
                         "parameter": ["K_p", "zeta", "K_p"],
                         "contribution": [24.04, 3.0, 50.0], "ci_low": [20.0, 1.04, 45.55],
                         "ci_high": [28.0, 5.0, 55.0]})
    t = contributions_table(long, PAPER)
    assert list(t.columns) == ["x_f", "lambda_max"]
    assert t.loc["K_p", "x_f"] == "24.0 [20.0-28.0] · 24.0"
    assert t.loc["zeta", "x_f"] == "3.0 [1.0-5.0]"  # no paper's value for it
    assert t.loc["K_p", "lambda_max"] == "50.0 [45.5-55.0] · 13.6"
    t = contributions_table(long, Reference("own"))
    assert t.loc["K_p", "x_f"] == "24.0 [20.0-28.0]"


def test_pareto_data_by_hand():
    front = pd.DataFrame({"K_p": [1.23456, 2.0], "K_I": [3.0, 4.0], "K_D": [5.0, 6.0],
                          "b": [7.0, 8.0], "x_f": [520.0, 480.0], "lambda_max": [0.05, 0.06],
                          "A_lambda": [0.01, 0.02]})
    d = pareto_data(front, PAPER, BASE)
    assert d["ours"] == [{"K_p": 2.0, "K_I": 4.0, "K_D": 6.0, "b": 8.0, "x_f": 480.0,
                          "lambda_max": 0.06, "A_lambda": 0.02},
                         {"K_p": 1.2346, "K_I": 3.0, "K_D": 5.0, "b": 7.0, "x_f": 520.0,
                          "lambda_max": 0.05, "A_lambda": 0.01}]
    assert d["paper"][0] == {"K_p": 529, "K_I": 2078, "K_D": 6, "b": 675, "lambda_max": 0.0732,
                             "x_f": 456.1}
    assert len(d["paper"]) == 9 and d["paper_name"] == "the paper"
    assert d["baseline"] == {"x_f": 500.0, "lambda_max": 0.08}
    assert pareto_data(front[["x_f", "lambda_max"]], Reference("own"), BASE)["ours"][0] == {
        "x_f": 480.0, "lambda_max": 0.06}


def test_spread_pick_and_elapsed_edges():
    front = pd.DataFrame({"x_f": [400.0, 401.0, 402.0, 450.0, 500.0], "id": range(5)})
    assert list(spread_pick(front, 3)["id"]) == [0, 3, 4]
    assert list(spread_pick(front.iloc[::-1], 5)["id"]) == [0, 1, 2, 3, 4]
    # targets 400, 433.3, 466.7, 500: 400; 450 (nearest 433.3); 500 (450 taken); then 402,
    # the nearest to 500 not taken
    assert list(spread_pick(front, 4)["id"]) == [0, 2, 3, 4]
    assert elapsed([]) is None
    assert elapsed([(5.0, 7.0)]) == 2.0
    # a span of 12 s for 10 s of jobs: within 2 s per job
    assert elapsed([(0.0, 5.0), (7.0, 12.0)]) == 12.0
    assert elapsed([(0.0, 5.0), (9.0, 14.0)]) == 14.0
    assert elapsed([(0.0, 5.0), (9.01, 14.0)]) is None


def test_study_summary_counts_and_sections():
    d = {"table2": pd.DataFrame({"quantity": ["x_f"], "paper_model": [488.4],
                                 "this_model": [500.0], "error_vs_paper_model_pct": [7.0]}),
         "optima": {}, "ensemble": [], "front": pd.DataFrame(),
         "identification": {"study_model": {}, "best_form": "f2"},
         "robustness_claims": [{"claim": "c", "holds": True, "evidence": "e"}],
         "ranking": pd.DataFrame({"rank": [1], "form": ["f2"], "n_met": [27], "junk": [0]}),
         "baseline": BASE,
         "tables4_6": pd.DataFrame({"case": ["feedback"], "x_f": [470.0]}),
         "tradeoff": pd.DataFrame({"parameter": ["K_I"], "value": [1.0], "J_A": [2.0],
                                   "spearman_x_f": [0.5], "other": [9]})}
    s = study_summary(d, stage_times=pd.DataFrame({"wall_s": [1.5, 2.5]}), elapsed_s=3)
    assert s["counts"] == {"reproduced": 1, "partly": 1, "not": 0}
    assert [v["verdict"] for v in s["verdicts"]] == ["partly", "reproduced"]
    assert s["ranking"] == [{"rank": 1, "form": "f2", "n_met": 27}]
    assert s["best_form"] == "f2" and s["reference"] == "the paper"
    assert s["baseline"] == {k: BASE[k] for k in ("x_f", "sigma_max", "lambda_max", "M_b_max",
                                                   "A_lambda_max", "A_Mb_max")}
    assert s["job_time_s"] == 4.0 and s["elapsed_s"] == 3.0
    assert s["tradeoff"] == [{"parameter": "K_I", "value": 1.0, "J_A": 2.0,
                              "spearman_x_f": 0.5}]
    assert s["optima"] == [{"case": "feedback", "x_f": 470.0}]
    assert "uncertain" not in s
    s = study_summary({**d, "uncertain_price": _price(), "uncertain": {
        "members": ["a", "b", "c", "d"], "conditions": ["dry/0.5"]}})
    assert "job_time_s" not in s and "elapsed_s" not in s
    assert s["uncertain"]["members"] == ["a", "b", "c", "d"]
    assert s["uncertain"]["conditions"] == ["dry/0.5"]
    assert s["uncertain"]["price"][1]["worst_lambda_max"] == 0.06
    assert s["uncertain"]["text"][0].startswith("Over the 4 admissible calibrations x 1 ")


def test_study_summary_keeps_every_reported_column_and_only_those():
    # every column summary.json reports, in its order, and one that it does not
    cols = ["rank", "form", "groups_met", "n_met", "n_targets", "B_statements",
            "B_designs_feasible", "C_min_spearman", "C_gains_lambda_pct", "D_frequencies",
            "J_all", "worst", "values", "ties"]
    ranking = pd.DataFrame([{"junk": -1, **{c: i for i, c in enumerate(cols)}}])
    keep = ["parameter", "value", "fitted", "J_A", "n_met", "meets_A", "worst",
            "B_statements", "B_designs_feasible", "gains_lambda", "min_spearman",
            "spearman_x_f", "spearman_A_lambda"]
    trade = pd.DataFrame([{"other": 9, **{c: 10 + i for i, c in enumerate(keep)},
                           "not_spearman_x_f": 1}])
    d = {"table2": pd.DataFrame({"quantity": ["x_f", "lambda_max"], "paper_model": [488.4, 0.1],
                                 "this_model": [500.0, 0.1234], "error_vs_paper_model_pct":
                                 [2.375, 23.4]}),
         "optima": {}, "ensemble": [], "front": pd.DataFrame(),
         "identification": {"study_model": {}}, "robustness_claims": [],
         "ranking": ranking, "baseline": BASE, "tradeoff": trade}
    s = study_summary(d)
    assert s["ranking"] == [{c: i for i, c in enumerate(cols)}]
    assert list(s["ranking"][0]) == cols
    assert s["tradeoff"] == [{c: 10 + i for i, c in enumerate(keep)}]
    assert s["best_form"] is None
    # the verdict rows' numbers as the report writes them, their words as they are (not
    # HTML-escaped: summary.json is no page)
    v = s["verdicts"]
    assert [r["verdict"] for r in v] == ["reproduced", "not"]
    assert v[0]["paper"] == "488.4" and v[0]["ours"] == "500.0" and v[1]["ours"] == "0.1234"
    assert v[0]["difference"] == "+2.4 %" and v[1]["difference"] == "+23.4 %"
    assert v[0]["note"] == "baseline model against the paper's model"
    assert s["counts"] == {"reproduced": 1, "partly": 0, "not": 1}
    # another reference: its name in the summary and in the rows' notes
    s = study_summary(d, Reference("Smith's rig"))
    assert s["reference"] == "Smith's rig"
    assert s["verdicts"][0]["note"] == "baseline model against Smith's rig"
    # no trade-off, no optima, no price table (absent or empty): no sections
    for empty in (None, pd.DataFrame()):
        s = study_summary({**d, "tradeoff": empty, "tables4_6": empty,
                           "uncertain_price": empty})
        assert "tradeoff" not in s and "optima" not in s and "uncertain" not in s
    # a price table without the run's members and conditions: empty lists, not None
    s = study_summary({**d, "uncertain_price": _price()})
    assert s["uncertain"]["members"] == [] and s["uncertain"]["conditions"] == []
    assert s["uncertain"]["text"][0].startswith("Over the 0 admissible calibrations x 0 ")


def test_case_summary_braking_distance_change_by_hand():
    # x_f 550 against the baseline's 500: +10.0 % (and -10.0 % for 450)
    longer, shorter = case_summaries({
        "a": _opt("lambda_max", {"x_f": 550.0}), "b": _opt("lambda_max", {"x_f": 450.0})}, BASE)
    assert "; x_f 550.0 m (+10.0 %);" in longer["text"]
    assert "; x_f 450.0 m (-10.0 %);" in shorter["text"]


def test_pareto_data_carries_every_criterion_of_the_front():
    front = pd.DataFrame({"K_p": [1.0], "x_f": [480.0], "lambda_max": [0.06],
                          "A_lambda": [0.02], "A_lambda_hf": [0.004], "A_Mb_hf": [120.0],
                          "other": [7.0]})
    assert pareto_data(front, PAPER, BASE)["ours"] == [
        {"K_p": 1.0, "x_f": 480.0, "lambda_max": 0.06, "A_lambda": 0.02, "A_lambda_hf": 0.004,
         "A_Mb_hf": 120.0}]


def test_spread_pick_keeps_the_fronts_columns():
    front = pd.DataFrame({"x_f": [400.0, 401.0, 402.0, 450.0, 500.0], "id": range(5)})
    assert list(spread_pick(front, 3).columns) == ["x_f", "id"]
    assert list(spread_pick(front, 5).columns) == ["x_f", "id"]


def test_robust_summary_without_a_baseline_in_the_grids_order():
    # the conditions as the picks list them (wet first, not sorted), no baseline: its longest
    # x_f is "nan"; the worst case 0.066 against 0.060 rad (+10.0 %), x_f 495 against 450 m
    # (+10.0 %)
    rows = [{"design": d, "condition": c, "runway": c.split("/")[0], "lambda_max": la,
             "x_f": x} for d, c, la, x in (("nominal pick", "wet/0.5", 0.060, 450.0),
                                            ("nominal pick", "dry/0.5", 0.050, 400.0),
                                            ("robust pick", "wet/0.5", 0.066, 495.0),
                                            ("robust pick", "dry/0.5", 0.055, 420.0))]
    wide, text = robust_summary(pd.DataFrame(rows))
    assert list(wide["condition"]) == ["wet/0.5", "dry/0.5"]
    assert text == [
        "Worst case over every condition: lambda_max 0.0660 rad for the robust pick against "
        "0.0600 rad for the nominal pick (+10.0 %).",
        "Price of robustness on the nominal condition (wet/0.5): x_f 495.0 m against 450.0 m "
        "(+10.0 %), lambda_max 0.0660 against 0.0600 rad (+10.0 %).",
        "wet: longest x_f over the sink speeds, robust pick 495 m, nominal pick 450 m, "
        "baseline nan m.",
        "dry: longest x_f over the sink speeds, robust pick 420 m, nominal pick 400 m, "
        "baseline nan m."]


def _price_of(rows):
    cols = ["design", "worst_lambda_max", "worst_x_f_nominal", "lambda_max_study_nominal",
            "x_f_study_nominal", "all_ok"]
    return pd.DataFrame([dict(zip(cols, r)) for r in rows])


def test_uncertain_summary_of_the_other_candidates_by_hand():
    # no nominal optimum: the runway-robust pick is the comparison; no per-calibration
    # column: every design meets Eqs. 15-18 on all 3; the runway-robust pick has the lower
    # worst case but does not stop everywhere, so the front pick is the pick (+5.0 %)
    p = _price_of([("baseline", 0.080, 500.0, 0.072, 466.0, True),
                   ("runway-robust pick", 0.060, 480.0, 0.052, 465.0, False),
                   ("uncertainty-robust front pick", 0.063, 490.0, 0.055, 470.0, True)])
    assert uncertain_summary(p, {"members": ["a", "b", "c"], "conditions": [1, 2]}) == [
        "Over the 3 admissible calibrations x 2 conditions the worst peak gear walk is 0.0800 "
        "rad for the baseline, 0.0600 rad for the runway-robust pick, 0.0630 rad for the "
        "uncertainty-robust front pick.",
        "Calibrations on which each design meets Eqs. 15-18 against the calibration's own "
        "baseline: baseline 3 of 3, runway-robust pick 3 of 3, uncertainty-robust front pick "
        "3 of 3.",
        "A practitioner who cannot know which calibration is the truth should take the "
        "uncertainty-robust front pick: the lowest worst case (0.0630 rad, +5.0 % against the "
        "runway-robust pick) of the designs that keep Eqs. 15-18 on every calibration and stop "
        "on every condition. On the study's own model at the nominal condition it gives "
        "lambda_max 0.0550 rad and x_f 470.0 m (the runway-robust pick: 0.0520 rad, 465.0 m)."]
    # three designs that keep them: the lowest worst case of the three is the pick
    p = _price_of([("nominal optimum", 0.064, 480.0, 0.050, 464.0, True),
                   ("uncertainty-robust optimum", 0.062, 480.0, 0.050, 464.0, True),
                   ("uncertainty-robust front pick", 0.061, 480.0, 0.050, 464.0, True)])
    out = uncertain_summary(p, {"members": ["a"], "conditions": [1]})
    assert out[-1].startswith("A practitioner who cannot know which calibration is the truth "
                              "should take the uncertainty-robust front pick: the lowest worst "
                              "case (0.0610 rad, -4.7 % against the nominal optimum)")


def test_uncertain_summary_without_a_robust_optimum_row():
    # the search's closest miss is named only when its row is there
    p = _price_of([("baseline", 0.080, 500.0, 0.072, 466.0, True),
                   ("nominal optimum", 0.060, 550.0, 0.050, 464.0, True)])
    p["members_meeting_eqs_15_18"] = [2, 1]
    p["max_violation"] = [0.0, 0.5]
    p["max_violation_at"] = ["", "x_f@m2"]
    out = uncertain_summary(p, {"members": ["a", "b"], "conditions": [1]})
    assert out[1] == ("Calibrations on which each design meets Eqs. 15-18 against the "
                      "calibration's own baseline: baseline 2 of 2, nominal optimum 1 of 2 "
                      "(worst: x_f@m2 exceeded by 50.0 %).")
    assert out[2] == ("No optimised design keeps Eqs. 15-18 on every calibration: the "
                      "uncertainty-robust search found none.")


def test_robust_summary_with_a_pick_missing_on_a_runway():
    # no robust pick on the icy runway, no nominal pick on the wet one: "nan m"
    p = _picks()
    p = p[~((p["design"] == "robust pick") & (p["runway"] == "icy"))]
    wet = pd.DataFrame([{"design": d, "condition": "wet/0.5", "runway": "wet",
                         "lambda_max": 0.06, "x_f": x}
                        for d, x in (("robust pick", 700.0), ("baseline", 710.0))])
    _, text = robust_summary(pd.concat([p, wet], ignore_index=True))
    assert text[3] == ("icy: longest x_f over the sink speeds, robust pick nan m, nominal pick "
                       "900 m, baseline 1000 m.")
    assert text[4] == ("wet: longest x_f over the sink speeds, robust pick 700 m, nominal pick "
                       "nan m, baseline 710 m.")


def test_uncertain_summary_names_the_design_meeting_the_most_calibrations():
    # nobody meets Eqs. 15-18 on all four; the runway-robust pick meets them on the most (3),
    # the nominal optimum has the lowest worst case; the closest miss of the robust search is
    # x_f@m3 by 50 %
    p = _price_of([("baseline", 0.080, 500.0, 0.072, 466.0, True),
                   ("nominal optimum", 0.060, 550.0, 0.050, 464.0, True),
                   ("runway-robust pick", 0.070, 520.0, 0.055, 465.0, True),
                   ("uncertainty-robust optimum", 0.065, 530.0, 0.052, 460.0, True)])
    p["members_meeting_eqs_15_18"] = [2, 1, 3, 2]
    p["max_violation"] = [0.1, 0.25, 0.05, 0.5]
    p["max_violation_at"] = ["x_f@m1", "x_f@m2", "A_lambda@m4", "x_f@m3"]
    info = {"members": ["a", "b", "c", "d"], "conditions": [1]}
    out = uncertain_summary(p, info)
    assert out[2] == ("No optimised design keeps Eqs. 15-18 on every calibration: the "
                      "uncertainty-robust search found none (the closest exceeds x_f@m3 by "
                      "50.0 %).")
    most = ("take the runway-robust pick if Eqs. 15-18 must hold on as many calibrations as "
            "can be (3 of 4; worst case 0.0700 rad), or take the nominal optimum")
    assert most in out[4]
    # without the violations: the most calibrations alone decide
    out = uncertain_summary(p.drop(columns=["max_violation", "max_violation_at"]), info)
    assert most in out[4]
