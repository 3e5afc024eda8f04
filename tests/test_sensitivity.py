"""Regression contributions on responses with a known answer."""

import numpy as np
import pandas as pd
import pytest

from gearwalk.sensitivity import compare_with_paper, contributions

RANGES = {"a": [0.0, 2.0], "b": [10.0, 20.0], "c": [-1.0, 1.0]}


def frame(n=200, seed=0):
    rng = np.random.default_rng(seed)
    df = pd.DataFrame({k: rng.uniform(lo, hi, n) for k, (lo, hi) in RANGES.items()})
    z = {k: 2 * (df[k] - lo) / (hi - lo) - 1 for k, (lo, hi) in RANGES.items()}
    return df, z


def test_linear_response_75_25():
    df, z = frame()
    df["y"] = 3 * z["a"] + z["b"]
    df["status"] = "ok"
    r = contributions(df, RANGES, outputs=("y",), model="linear", bootstrap=50, seed=1)
    assert r.table.loc["a", "y"] == pytest.approx(75.0, abs=1e-6)
    assert r.table.loc["b", "y"] == pytest.approx(25.0, abs=1e-6)
    assert r.table.loc["c", "y"] == pytest.approx(0.0, abs=1e-6)
    assert r.fits.loc[0, "r2"] == pytest.approx(1.0)
    # the bootstrap interval brackets the estimate
    assert r.ci_low.loc["a", "y"] <= r.table.loc["a", "y"] <= r.ci_high.loc["a", "y"]


def test_interaction_splits_equally():
    df, z = frame()
    df["y"] = 2 * z["a"] * z["b"]
    df["status"] = "ok"
    r = contributions(df, RANGES, outputs=("y",), model="quadratic", bootstrap=0)
    assert r.table.loc["a", "y"] == pytest.approx(50.0, abs=1e-6)
    assert r.table.loc["b", "y"] == pytest.approx(50.0, abs=1e-6)


def test_failed_runs_are_left_out_and_counted_against_the_design():
    df, z = frame(60)
    df["y"] = z["a"]
    df["status"] = ["ok"] * 55 + ["diverged"] * 5
    r = contributions(df.iloc[:58], RANGES, outputs=("y",), model="linear", bootstrap=0,
                      n_samples=60)
    assert r.n_used == 55 and r.n_left_out == 5  # 3 diverged rows read, 2 rows missing


def test_ranges_travel_in_the_metadata():
    df, z = frame()
    df["y"] = z["c"]
    df["status"] = "ok"
    df.attrs.update({"ranges": RANGES, "n_samples": len(df)})
    r = contributions(df, outputs=("y",), model="linear", bootstrap=0)
    assert r.table.loc["c", "y"] == pytest.approx(100.0)


def test_paper_comparison_values():
    # Table 3's nine parameters with a known answer: y = 3 z_K_p + z_k_lambda (75 / 25 %)
    from gearwalk.paper import PAPER, TABLE3, TABLE3_RANGES

    rng = np.random.default_rng(3)
    df = pd.DataFrame({k: rng.uniform(lo, hi, 300) for k, (lo, hi) in TABLE3_RANGES.items()})
    z = {k: 2 * (df[k] - lo) / (hi - lo) - 1 for k, (lo, hi) in TABLE3_RANGES.items()}
    for c in ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf"):
        df[c] = 3 * z["K_p"] + z["k_lambda"]
    df["status"] = "ok"
    r = contributions(df, TABLE3_RANGES, model="linear", bootstrap=0)
    wide, summary = compare_with_paper(r)
    # ours, the paper's (as typed from Table 3) and ours - paper, per cell
    assert wide.loc["K_p", "x_f"] == pytest.approx(75.0, abs=1e-6)
    assert wide.loc["K_p", "x_f_paper"] == TABLE3["K_p"][0] == 24.04
    assert wide.loc["K_p", "x_f_diff"] == pytest.approx(75.0 - 24.04, abs=1e-6)
    assert wide.loc["c_tx", "lambda_max_diff"] == pytest.approx(0.0 - 5.05, abs=1e-6)
    assert wide.loc["k_lambda", "average_diff"] == pytest.approx(25.0 - 16.29, abs=1e-6)
    assert summary["our_top5"][:2] == ["K_p", "k_lambda"]
    assert set(summary["top5_overlap"]) >= {"K_p", "k_lambda"}
    assert summary["paper_top5"] == list(PAPER.table3_top5)


def test_paper_table3_as_typed():
    # every column of Table 3 sums to 100 % (its caption), within the rounding of the
    # published two decimals, and the average column is the mean of the five
    from gearwalk.paper import TABLE3

    t = np.array(list(TABLE3.values()))
    np.testing.assert_allclose(t[:, :5].sum(axis=0), 100.0, atol=0.1)
    np.testing.assert_allclose(t[:, :5].mean(axis=1), t[:, 5], atol=0.02)
