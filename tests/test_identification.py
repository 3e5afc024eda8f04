"""The identification's scoring and fitting against answers known independently of the code:
hand-made residual tables, a twin experiment (a known parameter set fitted back from its own
"published" results), the ranking's rule and the GSA's estimators on the Ishigami function."""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

import gearwalk as gw
from gearwalk.bounds import Bounds
from gearwalk.gsa import saltelli_design, sobol_indices
from gearwalk.identification import (Form, fixed_form, gather, identify, published_designs,
                                     residual_table, score, statements_summary)
from gearwalk.paper import PAPER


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
