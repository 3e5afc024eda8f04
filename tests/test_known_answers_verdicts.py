"""The verdict table (gearwalk.presentation.verdicts) row by row on hand-made studies: every
cell of the optimisation, design, Table 7, trend and claim rows written out, the rules'
boundaries (a difference exactly at a tolerance), the reasons in words as the report prints
them, the defaults of the identification's groups and the regime banner's lines."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from gearwalk.definitions.paper import PAPER, TABLE3
from gearwalk.identification.scoring import GROUP_LIMITS
from gearwalk.presentation.verdicts import (
    _design_table,
    _top,
    group_verdicts,
    improvement_verdict,
    robustness_claims,
    verdicts,
)
from gearwalk.presentation.regime import regime_banner, regime_faults

FEEDBACK_HOLDS = ("the feedback gains alone buy little (Section 5.1.2: 'changes little'; ours "
                  "below 5 %)")
WITHIN = "within 5 pp and 20 % of the published value"


def _long():
    cols = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf")
    return pd.DataFrame([{"parameter": p, "response": c, "contribution": v}
                         for p, vals in TABLE3.items() for c, v in zip(cols, vals[:5])])


def _study():
    t2 = pd.DataFrame({"quantity": ["x_f"], "paper_model": [488.4], "this_model": [490.0],
                       "error_vs_paper_model_pct": [0.33]})
    # the front's x_f ends 9.95 % beyond the paper's (456.1-506.3 m): within 10 %
    front = pd.DataFrame({"lambda_max": [0.0539, 0.0732], "x_f": [1.0995 * 456.1,
                                                                  1.0995 * 506.3]})
    mine = SimpleNamespace(improvement=50.0, variables={}, criteria={"x_f": 1.0})
    fb = SimpleNamespace(improvement=0.0, variables={"K_I": 2000.0}, criteria={"x_f": 470.0})
    return {"table2": t2, "optima": {"mine": mine, "feedback": fb},  # no paper_optima
            "ensemble": [{"conclusion": "table4 design: lambda_max reduction [%]",
                          "paper": 10.81, "values": "11.0; 12.0", "min": 11.0, "max": 12.0,
                          "n_members": 3}],
            "front": front, "contributions_long": _long(),
            "identification": {"study_model": {"ratio": 0.7, "spearman": 0.9}},
            "robustness_claims": [{"claim": "c", "holds": True, "evidence": "e"}]}


def test_every_cell_of_the_verdict_rows():
    d = _study()
    rows = verdicts(d)
    assert [r["group"] for r in rows] == (["Table 2 (validation)"]
                                          + ["Table 3 (sensitivity)"] * 6
                                          + ["Table 5 (optimisation)",
                                             "Tables 4-6 (the paper's designs on our model)"]
                                          + ["Table 7 (Pareto set)"] * 3
                                          + ["Section 5.1.5 (robustness)"])
    by = {r["item"]: r for r in rows}
    # 0 % against 1.35 %: 100 % off, but the feedback gains buy little: partly (a case that
    # the reference does not hold, "mine", is skipped, not the end of the list)
    assert by["feedback: lambda_max reduction [%]"] == {
        "group": "Table 5 (optimisation)", "item": "feedback: lambda_max reduction [%]",
        "paper": 1.35, "ours": 0.0, "difference": "-1.4 pp", "verdict": "partly",
        "note": "our optimiser (multi-start pattern search, Nelder-Mead): K_I = 2000, x_f "
                "470.0 m (paper 456.9 m); 100 % off the published value, but its conclusion "
                "holds: " + FEEDBACK_HOLDS, "why": "diff-case-feedback"}
    # the Table 4 design, best calibration 11.0 against 10.81: +0.2 pp, 1.8 %
    assert by["table4 design: lambda_max reduction [%]"] == {
        "group": "Tables 4-6 (the paper's designs on our model)",
        "item": "table4 design: lambda_max reduction [%]", "paper": 10.81, "ours": "11.0-12.0",
        "difference": "+0.2 pp (best calibration)", "verdict": "reproduced",
        "note": "range over 3 admissible calibrations; " + WITHIN, "why": "diff-designs"}
    assert by["range of x_f [m]"] == {
        "group": "Table 7 (Pareto set)", "item": "range of x_f [m]", "paper": "456.1-506.3",
        "ours": "501.5-556.7", "difference": "ends within 10 %", "verdict": "reproduced",
        "note": "2 members (paper 9)", "why": "diff-front"}
    # the paper's trend: lambda_max at b = 17 over that at b = 675, 0.0539 / 0.0732 = 0.736
    trend = by["trend: lambda_max(b = 17) / lambda_max(b = 675)"]
    assert trend == {"group": "Table 7 (Pareto set)",
                     "item": "trend: lambda_max(b = 17) / lambda_max(b = 675)",
                     "paper": pytest.approx(0.0539 / 0.0732), "ours": 0.7,
                     "difference": "-0.036", "verdict": "reproduced",
                     "note": "the paper's nine designs on our model; rank correlation 0.90",
                     "why": "diff-identification"}
    assert by["c"] == {"group": "Section 5.1.5 (robustness)", "item": "c", "paper": "yes",
                       "ours": "yes", "difference": "e", "verdict": "reproduced", "note": "",
                       "why": "diff-robustness"}
    # another reference: its name in the trend's note; without a Table 3, no Table 3 rows
    own = {r["item"]: r for r in verdicts(d, replace(PAPER, name="rig", table3={}))}
    assert own["trend: lambda_max(b = 17) / lambda_max(b = 675)"]["note"] == (
        "the 9 designs of rig on our model; rank correlation 0.90")
    assert not any(r["group"].startswith("Table 3") for r in own.values())
    # no study-model ratio: no trend row
    d2 = {**d, "identification": {"study_model": {"spearman": 0.9}}}
    assert not any(r["item"].startswith("trend") for r in verdicts(d2))


def test_the_trend_reads_the_designs_by_their_b():
    # b = 17 is neither the lowest nor the highest lambda_max here: 0.06 / 0.05 = 1.2
    t7 = [[1.0, 1.0, 1.0, 17.0, 0.06, 400.0], [1.0, 1.0, 1.0, 675.0, 0.05, 450.0],
          [1.0, 1.0, 1.0, 100.0, 0.07, 420.0]]
    d = {**_study(), "identification": {"study_model": {"ratio": 1.23, "spearman": 0.5}}}
    rows = {r["item"]: r for r in verdicts(d, replace(PAPER, name="rig", table7=t7))}
    trend = rows["trend: lambda_max(b = 17) / lambda_max(b = 675)"]
    assert trend["paper"] == pytest.approx(1.2) and trend["difference"] == "+0.030"


def test_the_range_verdict_at_its_tolerance():
    d = _study()
    d["front"] = pd.DataFrame({"lambda_max": [0.0539, 0.0732],
                               "x_f": [1.1005 * 456.1, 1.1005 * 506.3]})
    row = {r["item"]: r for r in verdicts(d)}["range of x_f [m]"]
    assert (row["difference"], row["verdict"]) == ("ends within 10 %", "partly")  # 10.05 %


def test_the_paper_optimiser_rows_in_full():
    d = {**_study(), "paper_optima": {"feedback": {"variants": {"augmented_lagrangian": {
        "lambda_improvement_pct": 1.2, "variables": {"K_p": 544.0},
        "criteria": {"x_f": 460.0}}}}}}
    rows = {r["item"]: r for r in verdicts(d)}
    assert rows["feedback with the paper's optimiser (augmented lagrangian)"] == {
        "group": "Table 5 (optimisation)",
        "item": "feedback with the paper's optimiser (augmented lagrangian)", "paper": 1.35,
        "ours": 1.2, "difference": "-0.2 pp", "verdict": "reproduced",
        "note": "MATLAB's patternsearch then fminsearch, emulated, from the baseline: K_p "
                "544.0; x_f 460.0 m; " + WITHIN, "why": "diff-case-feedback"}
    # a reference case without a table number: "Table " and nothing
    ref = replace(PAPER, optima={"feedback": {"improvement": 1.35, "x_f": 456.9}})
    groups = [r["group"] for r in verdicts(d, ref) if r["item"].startswith("feedback")]
    assert groups == ["Table  (optimisation)"] * 2


def test_improvement_verdict_reasons_and_boundaries():
    assert improvement_verdict(None, 1.0) == ("not", "no value")
    assert improvement_verdict(1.0, None) == ("not", "no value")
    assert improvement_verdict(float("nan"), 1.0) == ("not", "no value")
    assert improvement_verdict(1.0, float("inf")) == ("not", "no value")
    assert improvement_verdict(12.0, 10.0) == ("reproduced", WITHIN)  # 2 pp, exactly 20 %
    assert improvement_verdict(55.0, 40.0) == (  # exactly 15 pp, 38 %
        "partly", "15.0 pp, 38 % of the published value: beyond 5 pp or 20 %")
    assert improvement_verdict(30.0, 20.0) == (  # 10 pp, exactly 50 %
        "partly", "10.0 pp, 50 % of the published value: beyond 5 pp or 20 %")
    assert improvement_verdict(31.0, 20.0) == ("not", "11.0 pp, 55 % of the published value")
    # a small published value is divided by itself, not by 1
    assert improvement_verdict(0.65, 0.5)[0] == "partly"  # 30 % of 0.5
    assert improvement_verdict(0.0, 0.0) == ("reproduced", WITHIN)
    assert improvement_verdict(0.0, 1.35, "feedback") == (
        "partly", "100 % off the published value, but its conclusion holds: " + FEEDBACK_HOLDS)
    # the reasons' percentages: 2.65 / 1.35 = 196 %; 4.43 / 10 = 44 % (not 45)
    assert improvement_verdict(4.0, 1.35, "feedback") == (
        "partly", "196 % off the published value, but its conclusion holds: " + FEEDBACK_HOLDS)
    assert improvement_verdict(14.43, 10.0) == (
        "partly", "4.4 pp, 44 % of the published value: beyond 5 pp or 20 %")


def test_group_verdicts_defaults_and_boundaries():
    A = {"meets": True, "n_met": 28, "n_targets": 28, "worst": "w", "J_all": 0.133}
    B = {"n_met": 40, "n": 50, "designs_feasible": 11, "n_designs": 12, "worst": "b",
         "meets": False}  # 40 of 50 is 80 %: partly; the limits from GROUP_LIMITS
    rho = {"x_f": 0.6, "lambda_max": 0.6, "A_lambda": 0.6, "A_lambda_hf": 0.1, "A_Mb_hf": 0.0}
    C = {"spearman": rho, "meets": True, "gains_lambda": 1.0, "n": 10}
    D = {"checks": [{"met": True}, {"met": True}], "meets": True}
    rows = group_verdicts({"identification": {"study_model": {"groups": {
        "A": A, "B": B, "C": C, "D": D}}}})  # no best form, no ratio, no windows, no limits
    a, b, c, dd = rows
    assert a["item"] == "A: the 28 targets" and a["note"] == "form ; J 0.1330"
    assert b["verdict"] == "partly"
    assert b["note"] == (f"met: at least {GROUP_LIMITS['b_statements']} statements and "
                         f"{GROUP_LIMITS['b_designs']} designs")
    assert (c["verdict"], c["note"]) == ("reproduced", f"10 samples; met: every column at "
                                                       f"least {GROUP_LIMITS['c_spearman']:g}")
    assert (dd["verdict"], dd["ours"], dd["note"]) == (
        "reproduced", "", f"within {GROUP_LIMITS['d_hz']:g} Hz")
    # C not met: three columns exactly at the limit are three of five, partly
    C["meets"] = False
    assert group_verdicts({"identification": {"study_model": {"groups": {
        "A": A, "C": C}}}})[1]["verdict"] == "partly"
    # D's windows joined by "; "
    D["windows"] = [{"window": "w1", "torque_hz": 4.0, "gear_walk_hz": 4.0},
                    {"window": "w2", "torque_hz": 6.0, "gear_walk_hz": 3.5}]
    assert group_verdicts({"identification": {"study_model": {"groups": {
        "A": A, "D": D}}}})[1]["ours"] == ("w1: torque 4 Hz, gear walk 4 Hz; w2: torque 6 Hz, "
                                           "gear walk 3.5 Hz")


def test_regime_faults_words_and_missing_values():
    assert regime_faults({"torque_limited": 0.9, "releasing": None}) == []
    assert regime_faults({"torque_limited": None, "releasing": 0.0}) == []
    assert regime_faults({"torque_limited": float("nan"), "releasing": 0.001}) == []
    assert regime_faults({"torque_limited": 0.1, "releasing": 0.01449}) == [
        "its anti-skid releases the brake in 1.4 % of the braked roll (less than 2 %)"]


def test_regime_banner_lines_in_full():
    held = {"torque_limited": 0.9, "releasing": 0.3, "sigma_mean": 0.05}
    d = {"baseline": {"torque_limited": 0.0, "releasing": 0.3}, "baseline_params":
         {"sigma_m": 0.15}, "optima": {"a": SimpleNamespace(criteria=held),
                                       "b": SimpleNamespace(variables={})},
         "identification": {"study_model": {"n_targets": 4, "n_met": 2}}, "ensemble": []}
    # the optimum's two lines (its torque held, its mean slip against the target); 2 of 4
    # targets met is half, not fewer
    assert regime_banner(d) == {
        "headline": "The anti-skid does not regulate on this aircraft: results about gear walk "
                    "under anti-skid braking do not apply.",
        "details": ["the a optimum brakes with the torque at its limit M_sm for 90 % of the "
                    "braked roll (more than 50 %)",
                    "it holds a mean slip of 0.050 against its target 0.15",
                    "the identification admitted no calibration besides the study model (no "
                    "parameter set met every target): the design under uncertainty rests on "
                    "the study model alone"]}
    # all three faults of an optimum: its first two lines only
    held3 = {"torque_limited": 0.9, "releasing": 0.0, "sigma_mean": 0.05}
    b = regime_banner({**d, "optima": {"a": SimpleNamespace(criteria=held3)}, "ensemble": [1]})
    assert len(b["details"]) == 2 and b["details"][1].startswith("its anti-skid releases")


def test_robustness_claims_edges():
    def rows(spec):
        return pd.DataFrame([{"design": "d", "runway": rw, "sink_speed": v, "x_f": x,
                              "lambda_max": la, "t_stop": t, "status": "ok"}
                             for rw, v, x, la, t in spec])

    # two runways are enough for the friction claims
    two = robustness_claims(rows([("dry", 0.5, 450, 0.07, 9.0), ("wet", 0.5, 480, 0.06, 9.0)]),
                            "d")
    assert [c["claim"][:14] for c in two] == ["lower friction", "lower friction", "stable on ever"]
    # the sink-speed claims on the first runway of the list present, here the wet one
    wet = robustness_claims(rows([("wet", 0.5, 480, 0.06, 9.0), ("icy", 0.5, 600, 0.04, 9.0),
                                  ("wet", 1.0, 481, 0.065, 8.9)]), "d")
    assert wet[2]["evidence"] == "at 0.5, 1 m/s: 0.0600, 0.0650 rad" and wet[2]["holds"]
    # no named runway at the lowest sink speed: the dry runway's rows, if any
    snow = robustness_claims(rows([("snow", 0.5, 500, 0.05, 9.0), ("dry", 1.0, 450, 0.07, 9.0),
                                   ("dry", 2.0, 451, 0.072, 8.8)]), "d")
    assert snow[0]["evidence"] == "at 1, 2 m/s: 0.0700, 0.0720 rad" and snow[0]["holds"]
    assert len(robustness_claims(rows([("snow", 0.5, 500, 0.05, 9.0)]), "d")) == 1
    # an equal peak at a larger sink speed is not "larger"; the growth is over the whole range
    flat = robustness_claims(rows([("dry", 0.5, 450, 0.07, 9.0), ("dry", 1.0, 450, 0.07, 8.9)]),
                             "d")
    assert not flat[0]["holds"]
    far = robustness_claims(rows([("dry", 0.5, 450, 0.07, 9.0), ("dry", 1.0, 450, 0.071, 8.9),
                                  ("dry", 2.0, 450, 0.09, 8.8)]), "d")
    assert not far[0]["holds"]  # 0.09 / 0.07 = 1.29, though 0.071 / 0.07 < 1.2


def test_design_table_and_the_top_with_ties():
    assert _design_table("table5 design: lambda_max reduction [%]") == 5
    assert _design_table("Table 7: lambda_max ratio") is None
    assert _design_table("tablex design: lambda_max reduction [%]") is None
    assert _design_table("table design") is None
    # equal contributions keep their order (the first named first)
    col = pd.Series(np.r_[np.full(5, 1.0), np.full(30, 2.0), np.full(3, 0.5)],
                    index=[f"p{i}" for i in range(38)])
    assert _top(col, 6) == ["p5", "p6", "p7", "p8", "p9", "p10"]


def _table3(vals=None, changes=None):
    """Long contributions: ``vals`` {parameter: value in every column}, or the paper's
    Table 3 with ``changes`` {(parameter, column): value}."""
    cols = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf")
    if vals is not None:
        return pd.DataFrame([{"parameter": p, "response": c, "contribution": v}
                             for p, v in vals.items() for c in cols])
    t = {p: dict(zip(cols, v[:5])) for p, v in TABLE3.items()}
    for (p, c), v in (changes or {}).items():
        t[p][c] = v
    return pd.DataFrame([{"parameter": p, "response": c, "contribution": v}
                         for p, row in t.items() for c, v in row.items()])


def test_table3_rows_in_full():
    from gearwalk.presentation.verdicts import table3_verdicts

    rows = table3_verdicts(_table3())
    assert rows[0] == {"group": "Table 3 (sensitivity)",
                       "item": "x_f column: K_p the largest ('plays the most important role')",
                       "paper": "K_p, k_lambda, K_I", "ours": "K_p, k_lambda, K_I",
                       "difference": "1 of 1 named in our top 1 (K_p); rank correlation +1.00",
                       "verdict": "reproduced",
                       "note": "the three largest contributions, paper's and ours",
                       "why": "diff-table3"}
    # the average of the five columns orders as the paper's average column
    assert rows[-1] == {"group": "Table 3 (sensitivity)",
                        "item": "five most influential parameters (average column)",
                        "paper": "K_I, K_p, c_lambda, k_lambda, K_D",
                        "ours": "K_I, K_p, c_lambda, k_lambda, K_D",
                        "difference": "5 of 5 shared; rank correlation +1.00",
                        "verdict": "reproduced",
                        "note": "the paper's optimisation variables (Section 4.2)",
                        "why": "diff-table3"}
    # K_p and k_lambda swapped in the x_f column: K_p not first, the ranks nearly the
    # paper's (sum d^2 = 2: rho = 1 - 12/720 = 0.98): partly
    x = table3_verdicts(_table3(changes={("K_p", "x_f"): 16.67, ("k_lambda", "x_f"): 24.04}))[0]
    assert (x["ours"], x["difference"], x["verdict"]) == (
        "k_lambda, K_p, K_I", "0 of 1 named in our top 1 (k_lambda); rank correlation +0.98",
        "partly")
    # the first of two values of a cell counts
    dup = pd.concat([_table3(), pd.DataFrame([{"parameter": "K_p", "response": "x_f",
                                               "contribution": 0.0}])], ignore_index=True)
    assert table3_verdicts(dup)[0]["verdict"] == "reproduced"
    # a column missing from ours is skipped, the others kept
    long = _table3()
    items = [r["item"][:8] for r in table3_verdicts(long[long["response"] != "x_f"])]
    assert items == ["lambda_m", "A_lambda", "A_lambda", "A_Mb_hf ", "five mos"]


def test_table3_pid_share_at_half():
    from gearwalk.presentation.verdicts import table3_verdicts

    # the A_Mb_hf column's PID gains at 20.5 + 14.5 + 15.0 = 50 %: not more than half; the
    # ranks move K_D from first to third (sum d^2 = 6: rho 0.95): partly; at 50.5 %: both
    half = _table3(changes={("K_p", "A_Mb_hf"): 20.5, ("K_I", "A_Mb_hf"): 14.5,
                      ("K_D", "A_Mb_hf"): 15.0})
    row = table3_verdicts(half)[4]
    assert (row["difference"], row["verdict"]) == (
        "the PID gains 50 %; rank correlation +0.95", "partly")
    more = _table3(changes={("K_p", "A_Mb_hf"): 20.5, ("K_I", "A_Mb_hf"): 14.5,
                      ("K_D", "A_Mb_hf"): 15.5})
    assert table3_verdicts(more)[4]["verdict"] == "reproduced"


@pytest.mark.parametrize("order, difference, verdict", [
    # three of the paper's five shared, sum d^2 = 50: rho = 1 - 300/720 = 0.58: partly
    (["K_I", "K_p", "c_lambda", "k_tx", "c_tx", "P_0", "P_x", "k_lambda", "K_D"],
     "3 of 5 shared; rank correlation +0.58", "partly"),
    # three shared (the sixth of each is in the other's five), sum d^2 = 34: rho 0.72
    (["K_I", "K_p", "c_lambda", "k_tx", "c_tx", "k_lambda", "P_0", "P_x", "K_D"],
     "3 of 5 shared; rank correlation +0.72", "partly"),
    # the paper's order reversed: one shared, rho -1: not
    (["P_x", "c_tx", "P_0", "k_tx", "K_D", "k_lambda", "c_lambda", "K_p", "K_I"],
     "1 of 5 shared; rank correlation -1.00", "not")])
def test_table3_average_row_by_hand(order, difference, verdict):
    from gearwalk.presentation.verdicts import table3_verdicts

    row = table3_verdicts(_table3({p: float(9 - i) for i, p in enumerate(order)}))[-1]
    assert (row["ours"], row["difference"], row["verdict"]) == (", ".join(order[:5]),
                                                                difference, verdict)
