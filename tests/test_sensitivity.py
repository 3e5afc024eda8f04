"""Regression contributions on responses with a known answer."""

import numpy as np
import pandas as pd
import pytest

from gearwalk.analysis.sensitivity import compare_with_paper, contributions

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
    from gearwalk.definitions.paper import PAPER, TABLE3, TABLE3_RANGES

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
    from gearwalk.definitions.paper import TABLE3

    t = np.array(list(TABLE3.values()))
    np.testing.assert_allclose(t[:, :5].sum(axis=0), 100.0, atol=0.1)
    np.testing.assert_allclose(t[:, :5].mean(axis=1), t[:, 5], atol=0.02)


def test_fit_r2_and_adjusted_r2_by_hand():
    from gearwalk.analysis.sensitivity import _design_matrix, _fit

    rng = np.random.default_rng(4)
    x = rng.uniform(-1, 1, 40)
    y = 1.0 + 2.0 * x + rng.normal(0, 0.5, 40)
    A, owners = _design_matrix(x[:, None], quadratic=False)
    coef, r2, adj = _fit(A, y)
    b, a = np.polyfit(x, y, 1)
    assert coef == pytest.approx([a, b])
    # a straight line's R^2 is the squared correlation; adjusted for its 2 coefficients
    assert r2 == pytest.approx(np.corrcoef(x, y)[0, 1] ** 2)
    assert adj == pytest.approx(1 - (1 - r2) * 39 / 38)
    assert 0.5 < r2 < 0.95 and adj < r2
    assert _fit(A, np.full(40, 3.0))[1] == 1.0  # a constant response is fitted exactly


def test_quadratic_design_matrix_and_shares():
    from gearwalk.analysis.sensitivity import _design_matrix, _shares

    Z = np.array([[0.5, -1.0], [2.0, 3.0]])
    A, owners = _design_matrix(Z, quadratic=True)
    assert owners == [(), (0,), (1,), (0, 0), (1, 1), (0, 1)]
    assert A.tolist() == [[1, 0.5, -1, 0.25, 1, -0.5], [1, 2, 3, 4, 9, 6]]
    A3, owners3 = _design_matrix(np.ones((1, 3)), quadratic=True)
    assert owners3[-3:] == [(0, 1), (0, 2), (1, 2)] and A3.shape == (1, 10)
    # |coefficients| of each parameter's terms, an interaction split half and half
    s = _shares(np.array([5.0, 1.0, -1.0, 2.0, 0.0, 2.0]), owners, 2)
    assert s == pytest.approx([100 * 4 / 6, 100 * 2 / 6])
    assert _shares(np.zeros(6), owners, 2).tolist() == [0.0, 0.0]


def test_auto_picks_the_quadratic_only_when_it_fits_better():
    df, z = frame(n=300)
    df["curved"] = z["a"] ** 2 + 0.5 * z["a"] * z["b"]
    df["straight"] = 2 * z["a"] - z["c"] + np.random.default_rng(1).normal(0, 0.05, 300)
    df["status"] = "ok"
    r = contributions(df, RANGES, outputs=("curved", "straight"), model="auto", bootstrap=0)
    f = r.fits.set_index("response")
    assert f.loc["curved", "model"] == "quadratic" and f.loc["straight", "model"] == "linear"
    assert f.loc["curved", "r2"] == pytest.approx(1.0) == f.loc["curved", "r2_quadratic"]
    assert f.loc["curved", "r2_linear"] < 0.2 and f.loc["curved", "adj_r2_linear"] < 0.2
    assert f.loc["straight", "r2"] == f.loc["straight", "r2_linear"] > 0.99
    assert f.loc["straight", "adj_r2_quadratic"] < f.loc["straight", "adj_r2_linear"] + 0.01
    assert list(f["n_used"]) == [300, 300]
    # a: 1 (square) + 0.25 (half the interaction); b: 0.25
    assert r.table.loc["a", "curved"] == pytest.approx(100 * 1.25 / 1.5)
    assert r.table.loc["b", "curved"] == pytest.approx(100 * 0.25 / 1.5)
    # the 10 coefficients of the quadratic in 3 parameters need more than 15 samples
    few = df.iloc[:15]
    assert contributions(few, RANGES, outputs=("curved",), model="auto",
                         bootstrap=0).fits.loc[0, "model"] == "linear"
    assert contributions(df.iloc[:16], RANGES, outputs=("curved",), model="auto",
                         bootstrap=0).fits.loc[0, "model"] == "quadratic"
    with pytest.raises(ValueError, match="needs more than 15 samples with status ok; have 15"):
        contributions(few, RANGES, outputs=("curved",), model="quadratic", bootstrap=0)


def test_bootstrap_interval_matches_the_regressions_standard_error():
    # y = z_a + noise 0.1 on 300 samples: the slope of z_c is N(0, se), se = 0.1 / sqrt(300/3)
    # = 0.01, so c's share (100 |b_c| / (|b_a| + |b_b| + |b_c|)) has its 95th percentile at
    # 1.96 se = 1.96 % (Monte Carlo over noise draws: 1.96 %); for a draw whose estimate of
    # b_c is near 0 (this one: 0.07 %) the bootstrap's 95th percentile, the 90 % interval's
    # upper end, is that too (measured 2.06 %; a 96.7 % interval would give about 2.4 %)
    df, z = frame(n=300, seed=2)
    df["y"] = z["a"] + np.random.default_rng(6).normal(0, 0.1, 300)
    df["status"] = "ok"
    r = contributions(df, RANGES, outputs=("y",), model="linear", bootstrap=600,
                      confidence=0.9, seed=5)
    hi_c = r.ci_high.loc["c", "y"]
    assert r.table.loc["c", "y"] < 0.1
    assert 1.75 < hi_c < 2.3, hi_c
    assert r.ci_low.loc["c", "y"] < 0.2 < hi_c
    assert r.ci_low.loc["a", "y"] <= r.table.loc["a", "y"] <= r.ci_high.loc["a", "y"]
    assert r.ci_high.loc["a", "average"] == pytest.approx(r.ci_high.loc["a", "y"])
    same = contributions(df, RANGES, outputs=("y",), model="linear", bootstrap=600,
                         confidence=0.9, seed=5)
    assert same.ci_high.equals(r.ci_high)  # same seed, same interval


def _table3_frame(seed=3, fail=()):
    from gearwalk.definitions.paper import TABLE3_RANGES

    rng = np.random.default_rng(seed)
    df = pd.DataFrame({k: rng.uniform(lo, hi, 120) for k, (lo, hi) in TABLE3_RANGES.items()})
    z = {k: 2 * (df[k] - lo) / (hi - lo) - 1 for k, (lo, hi) in TABLE3_RANGES.items()}
    # the paper's top five by average, in the order k_lambda, K_p, c_lambda, K_I, K_D
    y = 6 * z["k_lambda"] + 5 * z["K_p"] + 4 * z["c_lambda"] + 3 * z["K_I"] + 2 * z["K_D"] + z["P_0"]
    for c in ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf"):
        df[c] = y
    df["status"] = "ok"
    df.loc[list(fail), "status"] = "diverged"
    df.loc[list(fail), "x_f"] = np.nan
    return df, TABLE3_RANGES


def test_compare_with_paper_summary_and_without_a_table3():
    from dataclasses import replace

    from gearwalk.definitions.paper import PAPER

    df, ranges = _table3_frame()
    r = contributions(df, ranges, model="linear", bootstrap=0)
    wide, s = compare_with_paper(r)
    assert s["our_top5"] == ["k_lambda", "K_p", "c_lambda", "K_I", "K_D"]
    assert s["same_top5"] is True and s["top5_overlap"] == sorted(s["our_top5"])
    # the average columns' Spearman over the nine parameters, independently
    from scipy.stats import spearmanr

    ours = r.table.loc[list(PAPER.table3_frame().index), "average"]
    rho = spearmanr(ours, PAPER.table3_frame()["average"])
    assert s["spearman_average"] == pytest.approx(rho.statistic)
    assert s["spearman_p"] == pytest.approx(rho.pvalue)
    assert list(wide.columns[:3]) == ["x_f", "x_f_paper", "x_f_diff"] and len(wide) == 9
    none = replace(PAPER, name="drop test", table3={})
    wide2, s2 = compare_with_paper(r, none)
    assert wide2.equals(r.table)
    assert s2 == {"our_top5": s["our_top5"], "paper_top5": [], "same_top5": None,
                  "top5_overlap": [], "spearman_average": s2["spearman_average"],
                  "spearman_p": s2["spearman_p"]}
    assert np.isnan(s2["spearman_average"]) and np.isnan(s2["spearman_p"])
    two = df.copy()
    for c in ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf"):
        two[c] = 5 * (2 * (df["P_x"] - 8.0) / 2.0 - 1) + (2 * (df["K_p"] - 10) / 1990 - 1)
    s3 = compare_with_paper(contributions(two, ranges, model="linear", bootstrap=0))[1]
    assert s3["same_top5"] is False and "K_p" in s3["top5_overlap"] and "P_x" in s3["our_top5"]


def test_runs_not_ok_are_left_out_and_counted():
    df, ranges = _table3_frame(fail=(0, 1, 2))
    r = contributions(df, ranges, model="linear", bootstrap=0)
    assert (r.n_used, r.n_left_out) == (117, 3)
    assert r.fits.loc[0, "n_used"] == 117
    # against the design's size from the metadata (a DOE of 130 of which 10 never ran)
    df.attrs["n_samples"] = 130
    assert contributions(df, ranges, model="linear", bootstrap=0).n_left_out == 13
    assert contributions(df, ranges, model="linear", bootstrap=0, n_samples=125).n_left_out == 8
    # auto with too few samples for the quadratic surface (55 terms + 5): a warning
    r = contributions(df.iloc[:60], ranges, model="auto", bootstrap=0)
    assert r.warnings and r.warnings[0].startswith("only 57 samples with status ok")
    assert contributions(df.iloc[:64], ranges, model="auto", bootstrap=0).warnings == []


def test_rank_correlation_is_scipys_spearman():
    # the identification's scoring uses it in place of scipy.stats.spearmanr: the same value
    # bit for bit, ties (average ranks) included; nan for a constant, NaN or one-pair sample
    import warnings

    from scipy.stats import spearmanr

    from gearwalk.analysis.sensitivity import rank_correlation

    rng = np.random.default_rng(1)
    for t in range(400):
        n = int(rng.integers(2, 25))
        x, y = rng.normal(size=n), rng.normal(size=n)
        if t % 2:
            x, y = np.round(x, 1), np.round(2 * y) / 2  # ties
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs = spearmanr(x, y).statistic
        ours = rank_correlation(x, y)
        assert ours == theirs or (np.isnan(ours) and np.isnan(theirs)), (x, y)
    assert rank_correlation([1, 2, 3], [3, 2, 1]) == -1.0
    # ranks 1, 2.5, 2.5, 4 and 1, 3.5, 3.5, 2: Pearson 1.5 / 4.5
    assert rank_correlation([1.0, 2.0, 2.0, 4.0], [1.0, 3.0, 3.0, 2.0]) == pytest.approx(1 / 3)
    for x, y in (([1, 1, 1], [1, 2, 3]), ([1, 2, 3], [4, 4, 4]), ([1, 2, np.nan], [1, 2, 3]),
                 ([1], [2])):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # said, not computed: no RuntimeWarning in a log
            assert np.isnan(rank_correlation(x, y))
