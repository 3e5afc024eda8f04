"""The identification's scoring and fitting against answers known independently of the code:
hand-made residual tables, a twin experiment (a known parameter set fitted back from its own
"published" results), the ranking's rule and the GSA's estimators on the Ishigami function."""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

import gearwalk as gw
from gearwalk.analysis.gsa import saltelli_design, sobol_indices
from gearwalk.core.bounds import Bounds
from gearwalk.definitions.paper import PAPER
from gearwalk.identification import (
    Form,
    fixed_form,
    gather,
    identify,
    published_designs,
    residual_table,
    score,
    statements_summary,
)


def _table(z_design, lam_ours, lam_paper):
    """A residual table: the 4 Table 2 targets, then nine Table 7 lambda_max targets."""
    rows = [{"design": "baseline", "table": 2, "quantity": q, "paper": 1.0, "ours": 1.0 + 0.05 * z,
             "error_pct": 5.0 * z, "tolerance_pct": 5.0, "z": z, "status": "ok"}
            for q, z in zip(("x_f", "sigma_max", "lambda_max", "M_b_max"), z_design)]
    for i, (o, p) in enumerate(zip(lam_ours, lam_paper), start=1):
        e = o / p - 1.0
        rows.append({"design": f"table7_{i}", "table": 7, "quantity": "lambda_max", "paper": p,
                     "ours": o, "error_pct": 100 * e, "tolerance_pct": 10.0, "z": e / 0.1,
                     "status": "ok"})
        rows.append({"design": f"table7_{i}", "table": 7, "quantity": "x_f", "paper": 400.0 + i,
                     "ours": 400.0 + i, "error_pct": 0.0, "tolerance_pct": 5.0, "z": 0.0,
                     "status": "ok"})
    return pd.DataFrame(rows)


PAPER_LAM = [0.0732, 0.0653, 0.0618, 0.0566, 0.0559, 0.0550, 0.0546, 0.0542, 0.0539]


def test_score_is_the_mean_square_of_the_normalised_residuals():
    t = _table([0.5, -1.0, 0.2, 0.0], PAPER_LAM, PAPER_LAM)
    s = score(t)
    z = t["z"].to_numpy()
    assert s["J_all"] == pytest.approx(np.mean(np.append(z, 0.0) ** 2), rel=1e-12)  # trend 0
    assert s["n_met"] == len(z) and s["max_abs_z"] == 1.0 and s["ratio"] == pytest.approx(
        PAPER_LAM[-1] / PAPER_LAM[0])
    assert s["meets"] and s["spearman"] == pytest.approx(1.0)
    # one target 2 tolerances off: J grows by its square over the count, not meets
    t2 = _table([0.5, -1.0, 2.0, 0.0], PAPER_LAM, PAPER_LAM)
    s2 = score(t2)
    assert s2["J_all"] - s["J_all"] == pytest.approx((4.0 - 0.04) / (len(z) + 1), rel=1e-9)
    assert not s2["meets"] and s2["n_met"] == len(z) - 1 and "baseline lambda_max" in s2["worst"]


def test_meets_needs_the_table7_ordering_and_the_trend_ratio():
    # every |z| <= 1 but the nine lambda_max in a shuffled order (each within 10 %)
    shuffled = [PAPER_LAM[i] * f for i, f in zip(range(9), (0.92, 1.09, 0.93, 1.08, 0.95,
                                                             1.06, 0.94, 1.05, 1.0))]
    s = score(_table([0, 0, 0, 0], shuffled, PAPER_LAM))
    assert s["max_abs_z"] <= 1.0 and s["spearman"] < 0.9
    assert not s["meets"]
    # the ratio lambda_max(b = 17)/lambda_max(b = 675) off by more than 0.05 (0.792 against
    # 0.736), every target within tolerance and the order kept: not met either
    low_first = [PAPER_LAM[0] * 0.93] + PAPER_LAM[1:]
    s = score(_table([0, 0, 0, 0], low_first, PAPER_LAM))
    assert s["max_abs_z"] <= 1.0 and s["spearman"] == pytest.approx(1.0)
    assert s["z_ratio"] == pytest.approx((0.0539 / (0.0732 * 0.93) - 0.0539 / 0.0732) / 0.05)
    assert abs(s["z_ratio"]) > 1.0 and not s["meets"]


def test_statements_summary_counts_the_designs_feasible_strictly():
    sec = pd.DataFrame([
        {"kind": "section 3.3", "design": "baseline", "quantity": "A_lambda_max", "z": 0.5,
         "excess_pct": 10.0},
        {"kind": "feasible", "design": "table4", "quantity": "A_Mb_hf", "z": 0.0, "excess_pct": 0},
        {"kind": "feasible", "design": "table4", "quantity": "x_f", "z": 0.3, "excess_pct": 3.0},
        {"kind": "feasible", "design": "table5", "quantity": "x_f", "z": 0.0, "excess_pct": -1.0},
        {"kind": "feasible", "design": "table6", "quantity": "x_f", "z": np.inf,
         "excess_pct": np.inf},
    ])
    b = statements_summary(sec, {"b_statements": 3, "b_designs": 2})
    # within tolerance: 4 (|z| <= 1); strictly feasible: table5 only (table4 is 3 % over)
    assert (b["n_met"], b["n"], b["designs_feasible"], b["n_designs"]) == (4, 5, 1, 3)
    assert not b["meets"] and "table6" in b["worst"]


def test_twin_experiment_recovers_a_known_parameter_set():
    # a known torque-lag model's own results on the thirteen published designs become the
    # "published" targets; the fit, started from a screened design that does not contain
    # the truth, must find it again (the free values to 3 %, the targets to 0.5 %)
    truth = {"P_m": 14.0, "tau_torque": 0.06}
    options = {"controller_start": "touchdown", "sigma_m": 0.15, "lag": "torque",
               "I_min": -17.5, "I_max": 115.0, "N_d": 2700.0, "b_scale": 0.031}
    designs = published_designs(PAPER)
    crit = gw.simulate_batch([{**options, **truth, **d["overrides"]} for d in designs],
                             model=None)
    t2 = {q: {**PAPER.table2[q], "model": float(crit[q].iloc[0])}
          for q in ("x_f", "sigma_max", "lambda_max", "M_b_max")}
    optima = {}
    for d, (_, c) in zip(designs, crit.iterrows()):
        if d["table"] in (4, 5, 6):
            optima[d["case"]] = {**PAPER.optima[d["case"]], "x_f": float(c["x_f"]),
                                 "lambda_max": float(c["lambda_max"])}
    t7_rows = [d for d in designs if d["table"] == 7]
    t7_crit = crit.iloc[[i for i, d in enumerate(designs) if d["table"] == 7]]
    table7 = [(d["overrides"]["K_p"], d["overrides"]["K_I"], d["overrides"]["K_D"],
               d["overrides"]["b"], float(c["lambda_max"]), float(c["x_f"]))
              for d, (_, c) in zip(t7_rows, t7_crit.iterrows())]
    twin = replace(PAPER, name="twin", table2=t2, optima=optima, table7=table7)
    form = Form("twin", options, Bounds.from_dict({"P_m": [10.5, 30.0],
                                                   "tau_torque": [0.0, 0.1]}))
    res = identify(form, screen=12, starts=1, max_iterations=10, seed=5, reference=twin)
    for k, v in truth.items():
        assert res.values[k] == pytest.approx(v, rel=0.03), (k, res.values)
    assert res.score["meets"] and res.score["max_abs_z"] < 0.1  # targets to 0.5 % / 1 %
    # the screening alone was not there yet (the refinement did the work)
    scr = res.history[res.history["phase"] == "screening"]
    assert scr["J"].min() > 10 * res.score["J"]


def test_gather_ranks_by_the_groups_met_then_by_group_b():
    def result(name, meets, met, b_met, feas, J):
        return {"form": name, "description": "", "targets": "all", "evaluations": 1,
                "at_bound": [], "values": {}, "model": {},
                "score": {"meets": meets, "J_all": J, "J": J, "max_abs_z": 1, "n_met": 28,
                          "n_targets": 28, "ratio": 0.74, "spearman": 1, "spearman_x_f": 1,
                          "worst": ""},
                "groups": {"met": met, "A": {"meets": meets},
                           "B": {"n_met": b_met, "n": 50, "designs_feasible": feas,
                                 "n_designs": 12, "meets": "B" in met},
                           "C": {}, "D": {}}}
    results = [result("low_J", True, ["A"], 26, 0, 0.03),
               result("near_B", True, ["A"], 48, 10, 0.13),
               result("two", True, ["A", "D"], 30, 1, 0.9),
               result("no_A", False, ["B", "C", "D"], 50, 12, 3.0)]
    res = {r["form"]: pd.DataFrame() for r in results}
    g = gather(results, res, res, {"controller_start": "brake"})
    assert list(g.ranking["form"]) == ["two", "near_B", "low_J", "no_A"]
    assert g.summary["best_form"] == "two"


def test_residual_table_of_the_paper_model_is_its_own_error():
    # the paper's own numbers scored against themselves: every z is 0
    designs = published_designs(PAPER)
    crit = pd.DataFrame([{**{q: v for q, v in d["targets"].items()}, "status": "ok"}
                         for d in designs])
    t = residual_table(crit, designs)
    assert len(t) == 28 and np.allclose(t["z"], 0.0)
    assert fixed_form("x", {"K_p": 1.0}).free.names == ()


ISHIGAMI = {"x1": (-np.pi, np.pi), "x2": (-np.pi, np.pi), "x3": (-np.pi, np.pi)}


def test_sobol_indices_of_the_ishigami_function():
    # f = sin x1 + 7 sin^2 x2 + 0.1 x3^4 sin x1 (a = 7, b = 0.1): analytic S1 = (0.3139,
    # 0.4424, 0), ST = (0.5576, 0.4424, 0.2437) (Saltelli et al. 2008)
    b = Bounds.from_dict({k: list(v) for k, v in ISHIGAMI.items()})
    X = saltelli_design(b, 4096, seed=3)
    x1, x2, x3 = (X[k].to_numpy() for k in ISHIGAMI)
    X["y"] = np.sin(x1) + 7 * np.sin(x2) ** 2 + 0.1 * x3 ** 4 * np.sin(x1)
    X["status"] = "ok"
    idx, info = sobol_indices(X, b, outputs=("y",), resamples=20, seed=1)
    get = lambda m: idx[idx["method"] == m].set_index("parameter")["index"]  # noqa: E731
    np.testing.assert_allclose(get("sobol_S1")[list(ISHIGAMI)], [0.3139, 0.4424, 0.0], atol=0.03)
    np.testing.assert_allclose(get("sobol_ST")[list(ISHIGAMI)], [0.5576, 0.4424, 0.2437],
                               atol=0.03)
    assert info["n_blocks_left_out"] == 0
    # a failed run leaves its whole block out, not one row
    X.loc[5, "status"] = "diverged"
    _, info = sobol_indices(X, b, outputs=("y",), resamples=5, seed=1)
    assert info["n_blocks_left_out"] == 1 and info["n_base"] == 4095


# --- the ensemble's choice and effects, group D, the groups met (hand-made inputs) ----------

def test_select_ensemble_takes_the_best_then_the_farthest_admissible():
    from gearwalk.identification.ensemble import select_ensemble

    a = Form("a", {"lag": "torque"}, Bounds.from_dict({"P_m": [10.0, 20.0]}))
    b = Form("b", {}, Bounds.from_dict({"P_m": [10.0, 20.0]}))
    hist_a = pd.DataFrame({"P_m": [10.0, 10.5, 19.0, 15.0, 11.0],
                           "J_all": [0.1, 0.05, 0.2, 0.3, 0.01],
                           "meets": [True, True, True, True, False]})  # 11.0: best, inadmissible
    hist_b = pd.DataFrame({"P_m": [10.5], "J_all": [0.5], "meets": [True]})
    chosen = select_ensemble([(a, hist_a), (b, hist_b)], n=4, spread=0.1)
    # best admissible (a 10.5), then another form (infinitely far), then the farthest in a
    # (19.0: 0.85 of the cube from 10.5), then 15.0 (0.45 from 10.5)
    assert [(c["form"], c["values"]["P_m"]) for c in chosen] == [
        ("a", 10.5), ("b", 10.5), ("a", 19.0), ("a", 15.0)]
    assert chosen[0]["model"] == {"lag": "torque", "P_m": 10.5} and chosen[0]["J_all"] == 0.05
    # closer than the spread to every member chosen: no fourth member of a alone
    few = select_ensemble([(a, hist_a)], n=4, spread=0.46)
    assert [c["values"]["P_m"] for c in few] == [10.5, 19.0]


def test_published_effects_from_the_papers_own_numbers():
    from gearwalk.identification.ensemble import _reference_effects

    eff = _reference_effects(published_designs(PAPER))
    # Tables 4-6: 1 - lambda_max / 0.074 (the paper's improvements, unrounded)
    assert eff["table5 design: lambda_max reduction [%]"] == pytest.approx(100 * (1 - 0.073 / 0.074))
    assert eff["table6 design: lambda_max reduction [%]"] == pytest.approx(100 * (1 - 0.055 / 0.074))
    assert eff["table4 design: lambda_max reduction [%]"] == pytest.approx(100 * (1 - 0.066 / 0.074))
    # Table 7 by decreasing b: b = 17 against b = 675
    assert eff["Table 7: lambda_max(smallest b) / lambda_max(largest b)"] == pytest.approx(0.0539 / 0.0732)
    assert eff["Table 7: x_f(smallest b) - x_f(largest b) [m]"] == pytest.approx(506.3 - 456.1)
    assert len(eff) == 3 + 2


def _series(t_end=10.0, w1=(4.0, 8.0), w2=(11.0, 6.0)):
    """Brake torque and gear walk with one frequency each in Fig. 6's windows."""
    t = np.arange(0.0, t_end + 1e-9, 1.0e-3)
    early = t < 5.0
    f_M = np.where(early, w1[0], w2[0])
    f_L = np.where(early, w1[1], w2[1])
    return pd.DataFrame({"t": t, "M_b": 2.0e4 + 500 * np.sin(2 * np.pi * f_M * t),
                         "lambda": 0.05 + 0.01 * np.sin(2 * np.pi * f_L * t)})


def test_fig6_evidence_reads_the_dominant_frequencies():
    from gearwalk.identification.scoring import fig6_evidence

    d = fig6_evidence(_series())
    w = {x["window"]: x for x in d["windows"]}
    assert (w["1.5-2.5 s"]["torque_hz"], w["1.5-2.5 s"]["gear_walk_hz"]) == (4.0, 8.0)
    assert (w["8.0-9.0 s"]["torque_hz"], w["8.0-9.0 s"]["gear_walk_hz"]) == (11.0, 6.0)
    assert w["1.5-2.5 s"]["gear_walk_mean_hz"] == pytest.approx(8.0, abs=0.3)
    # torque 4 Hz: met; gear walk 8 Hz against 4 Hz: missed by 4; torque 11 Hz: met (6 or
    # 11); gear walk 6 Hz: met; falling 8 -> 6 Hz: met
    assert [c["met"] for c in d["checks"]] == [True, False, True, True, True]
    assert d["checks"][:4] == [
        {"statement": "brake torque dominant frequency in 1.5-2.5 s within 2 Hz of 4 Hz",
         "ours": 4.0, "miss_hz": 0.0, "met": True},
        {"statement": "gear walk dominant frequency in 1.5-2.5 s within 2 Hz of 4 Hz",
         "ours": 8.0, "miss_hz": 4.0, "met": False},
        {"statement": "brake torque dominant frequency in 8.0-9.0 s within 2 Hz of 6 or 11 Hz",
         "ours": 11.0, "miss_hz": 0.0, "met": True},
        {"statement": "gear walk dominant frequency in 8.0-9.0 s within 2 Hz of 6 Hz",
         "ours": 6.0, "miss_hz": 0.0, "met": True}]
    fall = d["checks"][4]
    assert fall["statement"] == ("gear-walk frequency falls with time (mean below 15 Hz, "
                                 "1.5-2.5 s against 8-9 s)")
    assert fall["ours"] == pytest.approx(6.0 - 8.0, abs=0.3) and fall["miss_hz"] == 0.0
    assert not d["meets"] and d["limit_hz"] == 2.0
    assert fig6_evidence(_series(), limits={"d_hz": 4.0})["meets"]  # a looser limit: all met
    rising = fig6_evidence(_series(w1=(4.0, 4.0), w2=(11.0, 6.0)))
    assert [c["met"] for c in rising["checks"]] == [True, True, True, True, False]
    assert rising["checks"][4]["miss_hz"] == pytest.approx(2.0, abs=0.3)  # 4 -> 6 Hz
    short = fig6_evidence(_series(t_end=6.0))
    assert short["windows"][1] == {"window": "8.0-9.0 s", "ended": True}
    assert short["checks"][-1]["statement"] == "the baseline runs through 9 s"
    assert short["checks"][-1]["ours"] == 6.0 and not short["checks"][-1]["met"]
    assert np.isnan(short["checks"][-1]["miss_hz"])
    assert not short["meets"]
    other = replace(PAPER, name="drop test")
    assert fig6_evidence(_series(), other) == {"windows": [], "checks": [], "meets": False,
                                               "limit_hz": 2.0}


def test_groups_met_lists_the_groups_in_order():
    from gearwalk.identification.scoring import groups_met

    g = {"D": {"meets": True}, "B": {"meets": False}, "A": {"meets": True}, "C": {}}
    assert groups_met(g) == ["A", "D"] and groups_met({}) == []


def _criteria_of_13(fail=None):
    """Criteria of the 13 published designs (baseline, Tables 4-6, nine of Table 7)."""
    rows = [{"A_lambda_max": 0.023 * 1.1, "A_Mb_max": 6600.0 * 0.7, "A_lambda": 0.0100,
             "A_lambda_hf": 0.0010, "A_Mb_hf": 300.0, "x_f": 500.0, "status": "ok"}]
    # Table 4: A_lambda 25 % over 0.004, A_Mb_hf 9 % over 400 (but under the baseline's
    # A_Mb_max / 10 = 462); x_f beyond the baseline's by 2 %
    rows.append({"A_lambda": 0.005, "A_lambda_hf": 4.0e-4, "A_Mb_hf": 436.0, "x_f": 510.0})
    rows += [{"A_lambda": 0.003, "A_lambda_hf": 4.0e-4, "A_Mb_hf": 300.0, "x_f": 480.0}] * 2
    rows += [{"A_lambda": 0.003, "A_lambda_hf": 4.0e-4, "A_Mb_hf": 300.0, "x_f": 600.0}] * 9
    df = pd.DataFrame(rows).fillna({"A_lambda_max": 0.02, "A_Mb_max": 5000.0})
    df["status"] = "ok"
    if fail is not None:
        df.loc[fail, "status"] = "diverged"
    return df


def test_secondary_table_is_the_fifty_statements_by_hand():
    from gearwalk.identification.targets import secondary_table

    t = secondary_table(_criteria_of_13())
    assert len(t) == 50 and list(t["kind"].value_counts().sort_index()) == [27 + 12, 2, 9]
    row = t.set_index(["kind", "design", "quantity"])
    # Section 3.3, two-sided within 20 %: +10 % is z 0.5, -30 % is z -1.5
    assert row.loc[("section 3.3", "baseline", "A_lambda_max"), "z"] == pytest.approx(0.5)
    assert row.loc[("section 3.3", "baseline", "A_Mb_max"), "z"] == pytest.approx(-1.5)
    t4 = "table4"
    assert row.loc[("section 5.1.4", t4, "A_lambda"), "z"] == pytest.approx(2.5)  # 25 % / 10 %
    assert row.loc[("section 5.1.4", t4, "A_lambda_hf"), "z"] == 0.0
    assert row.loc[("section 5.1.4", t4, "A_Mb_hf"), "z"] == pytest.approx(0.9)
    # feasibility against this model's baseline: A_lambda <= 0.5 * 0.0253, A_Mb_hf <= 462,
    # x_f <= 500 (Tables 4-6 only)
    assert row.loc[("feasible", t4, "A_lambda"), "limit"] == pytest.approx(0.5 * 0.0253)
    assert row.loc[("feasible", t4, "A_Mb_hf"), "z"] == 0.0
    assert row.loc[("feasible", t4, "x_f"), "z"] == pytest.approx(0.02 / 0.1)
    assert ("feasible", "table7_1", "x_f") not in row.index
    s = statements_summary(t)
    assert (s["n"], s["n_designs"], s["designs_feasible"]) == (50, 12, 11)  # table4 breaks x_f
    assert s["n_met"] == 50 - 2  # A_Mb_max (-1.5) and table4 A_lambda (2.5)
    # met: 48 >= 47 statements and 11 >= 11 designs; on the limits exactly it still holds
    assert s["meets"] and (s["need_statements"], s["need_designs"]) == (47, 11)
    assert s["worst"] == "table4 A_lambda +25 %"
    on = statements_summary(t, limits={"b_statements": 48, "b_designs": 11})
    assert on["meets"] and on["need_statements"] == 48
    assert not statements_summary(t, limits={"b_statements": 49})["meets"]
    assert not statements_summary(t, limits={"b_designs": 12})["meets"]
    # |z| = 1 exactly is within tolerance
    one = t.copy()
    one.loc[one["quantity"] == "A_Mb_max", "z"] = -1.0
    assert statements_summary(one)["n_met"] == 49
    none = statements_summary(t.iloc[:0])
    assert (none["n"], none["n_met"], none["worst"], none["meets"]) == (0, 0, "none", False)
    failed = secondary_table(_criteria_of_13(fail=1)).set_index(["kind", "design", "quantity"])
    assert np.isinf(failed.loc[("feasible", t4, "A_lambda"), "z"])
    other = secondary_table(_criteria_of_13(), reference=replace(PAPER, name="drop test",
                                                                 references={}))
    assert set(other["kind"]) == {"feasible"}  # the paper's statements are the paper's


def test_matches_and_group_columns():
    from gearwalk.identification.ranking import _group_columns, _matches

    m = {"P_m": 14.0, "lag": "torque", "N_d": 0.0}
    assert _matches(m, {"P_m": 14.6, "lag": "torque"})  # within 5 %
    assert not _matches(m, {"P_m": 14.8}) and not _matches(m, {"lag": "pressure"})
    assert not _matches(m, {"tau_torque": 0.05}) and _matches(m, {"N_d": 0.0})
    assert _group_columns(None) == {"groups_met": "", "n_groups": 0}
    g = {"met": ["A", "C"], "A": {"meets": True},
         "B": {"meets": False, "n_met": 48, "n": 50, "designs_feasible": 10, "n_designs": 12,
               "worst": "w"},
         "C": {"meets": True, "spearman": {"x_f": 0.7, "lambda_max": -0.25},
               "min_spearman": -0.25, "gains_lambda": 0.5},
         "D": {"meets": False, "checks": [{"statement": "s1", "met": True},
                                         {"statement": "s2", "met": False}],
               "windows": [{"window": "1.5-2.5 s", "torque_hz": 8.0, "gear_walk_hz": 2.0},
                           {"window": "8.0-9.0 s", "ended": True}]}}
    assert _group_columns(g) == {
        "groups_met": "A C", "n_groups": 2, "A_met": True, "B_met": False, "C_met": True,
        "D_met": False, "B_statements": "48/50", "B_designs_feasible": "10/12", "B_worst": "w",
        "C_min_spearman": -0.25, "C_spearman": "x_f +0.70, lambda_max -0.25",
        "C_gains_lambda_pct": 0.5, "D_frequencies": "1.5-2.5 s: torque 8 Hz, gear walk 2 Hz",
        "D_missed": "s2"}


def test_score_returns_every_number_by_hand():
    # 4 Table 2 targets z (0.5, -1, 0.2, 0) and nine Table 7 lambda_max with the paper's
    # order but the last 5 % low: ratio 0.95 * 0.736, its z (0.95 - 1) * 0.736 / 0.05
    lam = PAPER_LAM[:-1] + [PAPER_LAM[-1] * 0.95]
    t = _table([0.5, -1.0, 0.2, 0.0], lam, PAPER_LAM)
    s = score(t)
    z = t["z"].to_numpy()
    r0 = PAPER_LAM[-1] / PAPER_LAM[0]
    zr = (0.95 * r0 - r0) / 0.05
    assert s["ratio"] == pytest.approx(0.95 * r0) and s["ratio_paper"] == pytest.approx(r0)
    assert s["z_ratio"] == pytest.approx(zr)
    assert s["J_all"] == pytest.approx(np.mean(np.append(z, zr) ** 2)) == s["J"]
    assert s["max_abs_z"] == 1.0 and s["n_met"] == 22 and s["n_targets"] == 22
    assert s["spearman"] == pytest.approx(1.0) and s["spearman_x_f"] == pytest.approx(1.0)
    assert s["worst"] == "baseline sigma_max -5.0 %"
    assert (s["ratio_tolerance"], s["spearman_limit"]) == (0.05, 0.9)
    assert s["meets"]  # |z_ratio| = 0.74 <= 1
    # J over Table 2 only; tolerances from the caller
    s2 = score(t, subset="table2")
    assert s2["J"] == pytest.approx(np.mean(np.array([0.5, -1.0, 0.2, 0.0]) ** 2))
    assert s2["J_all"] == s["J_all"]
    loose = score(t, tolerances={"ratio": 0.01, "spearman": 1.01})
    assert loose["z_ratio"] == pytest.approx(zr * 5) and not loose["meets"]
    assert loose["spearman_limit"] == 1.01
    # the secondary statements: J_secondary and their weight in J (over the 23 primary terms)
    sec = pd.DataFrame({"design": ["baseline", "table4"], "quantity": ["A_Mb_max", "x_f"],
                        "z": [2.0, np.inf], "excess_pct": [40.0, np.inf]})
    s3 = score(t, secondary=sec, weight=0.5)
    assert s3["J_secondary"] == pytest.approx((4.0 + 1.0e6) / 2)
    assert s3["n_secondary_met"] == 0 and s3["n_secondary"] == 2
    assert s3["secondary_worst"] == "table4 x_f +inf %"
    assert s3["J"] == pytest.approx(s["J"] + 0.5 * (4.0 + 1.0e6) / 23)
    assert score(t, secondary=sec)["J"] == s["J"]  # weight 0: J is the targets' alone
    empty = score(t, secondary=sec.iloc[:0])
    assert (empty["J_secondary"], empty["n_secondary"]) == (0.0, 0)


def test_score_of_a_failed_run_and_without_a_trend():
    t = _table([0.0, 0.0, 0.0, 0.0], PAPER_LAM, PAPER_LAM)
    t.loc[5, "z"] = np.nan  # one run not ok
    s = score(t)
    assert s["J"] == s["J_all"] == 1.0e3 and not s["meets"] and np.isnan(s["ratio"])
    assert s["max_abs_z"] == np.inf and s["n_met"] == len(t) - 1
    # only Table 2 (a reference without Table 7): no trend term, met on the targets alone
    t2 = _table([0.5, -0.5, 0.0, 1.0], [], [])
    s2 = score(t2)
    assert s2["J_all"] == pytest.approx((0.25 + 0.25 + 1.0) / 4) and s2["meets"]
    assert np.isnan(s2["z_ratio"]) and np.isnan(s2["spearman"])
    assert not score(_table([0.5, -0.5, 0.0, 1.01], [], []))["meets"]


def test_published_designs_are_the_papers_thirteen_in_order():
    d = published_designs(PAPER)
    assert [x["name"] for x in d] == ["baseline", "table4", "table5", "table6"] + [
        f"table7_{i}" for i in range(1, 10)]
    assert d[0] == {"name": "baseline", "table": 2, "overrides": {},
                    "targets": {"x_f": 488.4, "sigma_max": 0.83, "lambda_max": 0.074,
                                "M_b_max": 25100.0}}
    assert d[1] == {"name": "table4", "table": 4, "case": "structure_feedback",
                    "overrides": {"K_p": 544.0, "K_I": 2880.0, "K_D": 5.0,
                                  "k_lambda": 1920600.0, "c_lambda": 15180.0},
                    "targets": {"x_f": 457.5, "lambda_max": 0.066}}
    # Table 7 by decreasing b: 675 first, 17 last
    assert d[4] == {"name": "table7_1", "table": 7,
                    "overrides": {"K_p": 529.0, "K_I": 2078.0, "K_D": 6.0, "b": 675.0},
                    "targets": {"x_f": 456.1, "lambda_max": 0.0732}}
    assert d[-1]["overrides"]["b"] == 17.0 and d[-1]["targets"] == {"x_f": 506.3,
                                                                    "lambda_max": 0.0539}
    shuffled = replace(PAPER, table7=list(reversed(PAPER.table7)))
    assert [x["overrides"]["b"] for x in published_designs(shuffled)[4:]] == [
        675, 202, 145, 114, 81, 49, 39, 28, 17]
    own = replace(PAPER, table2={"x_f": {"model": 430.0}}, optima={}, table7=[])
    assert published_designs(own) == [{"name": "baseline", "table": 2, "overrides": {},
                                       "targets": {"x_f": 430.0}}]


def test_residual_table_errors_and_tolerances_by_hand():
    designs = published_designs(PAPER)[:5]  # baseline, Tables 4-6, table7_1
    crit = pd.DataFrame([
        {"x_f": 488.4 * 1.05, "sigma_max": 0.83, "lambda_max": 0.074 * 0.9, "M_b_max": 25100.0,
         "status": "ok"},
        {"x_f": 457.5 * 0.9, "lambda_max": 0.066 * 1.1, "status": "ok"},
        {"x_f": 1.0, "lambda_max": 1.0, "status": "diverged"},
        {"x_f": 488.3, "lambda_max": 0.055, "status": "ok"},
        {"x_f": 456.1, "lambda_max": 0.0732 * 1.2, "status": "ok"}]).fillna(0.0)
    t = residual_table(crit, designs).set_index(["design", "quantity"])
    # Table 2 within 5 %: +5 % is z 1, -10 % is z -2
    assert t.loc[("baseline", "x_f"), "z"] == pytest.approx(1.0)
    assert t.loc[("baseline", "lambda_max"), "z"] == pytest.approx(-2.0)
    assert t.loc[("baseline", "lambda_max"), "tolerance_pct"] == pytest.approx(5.0)
    # the designs: x_f within 5 %, lambda_max within 10 %
    assert t.loc[("table4", "x_f"), "z"] == pytest.approx(-2.0)
    assert t.loc[("table4", "lambda_max"), "z"] == pytest.approx(1.0)
    assert t.loc[("table4", "lambda_max"), "error_pct"] == pytest.approx(10.0)
    assert t.loc[("table7_1", "lambda_max"), "z"] == pytest.approx(2.0)
    # a run that is not ok has no value: z is NaN, its status kept
    assert np.isnan(t.loc[("table5", "x_f"), "z"]) and t.loc[("table5", "x_f"), "status"] == "diverged"
    assert t.loc[("table6", "x_f"), "paper"] == 488.3 and t.loc[("table6", "x_f"), "z"] == 0.0
    tight = residual_table(crit, designs, {"lambda_max": 0.05}).set_index(["design", "quantity"])
    assert tight.loc[("table4", "lambda_max"), "z"] == pytest.approx(2.0)
    assert list(residual_table(crit, designs).columns) == [
        "design", "table", "quantity", "paper", "ours", "error_pct", "tolerance_pct", "z", "status"]


def test_spectrum_of_a_sine_in_a_window():
    from gearwalk.identification.scoring import _spectrum

    # 1 s windows at 1 ms: 1 Hz bins from 2 to 40 Hz; a 500 N m sine at 4 Hz over an offset
    t = np.arange(0.0, 3.0, 1.0e-3)
    f, A = _spectrum(t, 2.0e4 + 500.0 * np.sin(2 * np.pi * 4.0 * t), 1.5, 2.5)
    assert f[0] == 2.0 and f[-1] == 40.0 and len(f) == 39
    assert A[f == 4.0][0] == pytest.approx(500.0, rel=1e-4)  # Hann-normalised amplitude
    assert A[f == 2.0][0] < 0.2 and A[f == 10.0][0] < 0.2  # the 2e4 offset is removed
