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


def test_paper_comparison_layout():
    df, z = frame()
    for c in ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf"):
        df[c] = z["a"]
    df["status"] = "ok"
    r = contributions(df, RANGES, model="linear", bootstrap=0)
    wide, summary = compare_with_paper(r)
    assert {"x_f", "x_f_paper", "x_f_diff", "average"} <= set(wide.columns)
    assert len(summary["our_top5"]) == 3  # only three parameters here
