"""The GSA (gearwalk.analysis.gsa) against closed-form indices: Sobol', delta and RBD-FAST of the
Ishigami function and of a linear one, the left-out blocks, and the agreement table by hand."""

import numpy as np
import pandas as pd
import pytest
from SALib.analyze import sobol as salib_sobol

from gearwalk.analysis.gsa import agreement, sample_indices, saltelli_design, sobol_indices
from gearwalk.core.bounds import Bounds
from gearwalk.core.errors import InputError

A, B = 7.0, 0.1
PI = np.pi
# the Ishigami function's variances (Saltelli et al. 2008, Sobol' and Levitan 1999)
V1 = 0.5 * (1 + B * PI ** 4 / 5) ** 2
V2 = A ** 2 / 8
V13 = B ** 2 * PI ** 8 * (1 / 18 - 1 / 50)
V = V1 + V2 + V13
S1 = np.array([V1 / V, V2 / V, 0.0])
ST = np.array([(V1 + V13) / V, V2 / V, V13 / V])
NAMES = ["x1", "x2", "x3"]


def ishigami(df):
    x1, x2, x3 = (df[k].to_numpy() for k in NAMES)
    return np.sin(x1) + A * np.sin(x2) ** 2 + B * x3 ** 4 * np.sin(x1)


@pytest.fixture(scope="module")
def bounds():
    return Bounds.from_dict({k: [-PI, PI] for k in NAMES})


def test_the_closed_form_indices_are_the_published_ones():
    np.testing.assert_allclose(S1, [0.3139, 0.4424, 0.0], atol=1e-4)
    np.testing.assert_allclose(ST, [0.5576, 0.4424, 0.2437], atol=1e-4)


def test_saltelli_design_layout(bounds):
    X = saltelli_design(bounds, 64, seed=2)
    assert len(X) == 64 * (3 + 2) and list(X.columns) == ["sample_id", *NAMES]
    assert X["sample_id"].tolist() == list(range(320))
    assert X[NAMES].min().min() >= -PI and X[NAMES].max().max() <= PI
    # a block: A, then A with column i from B (i = 1..d), then B
    blk = X.iloc[5:10][NAMES].to_numpy()
    a, b = blk[0], blk[-1]
    for i in range(3):
        np.testing.assert_array_equal(blk[1 + i], np.where(np.arange(3) == i, b, a))
    assert X.equals(saltelli_design(bounds, 64, seed=2))
    assert not X.equals(saltelli_design(bounds, 64, seed=3))  # scrambled by the seed
    b2 = Bounds.from_dict({"p": [10.0, 20.0], "q": [0.0, 1.0]})
    Y = saltelli_design(b2, 2, seed=0)
    assert len(Y) == 8 and Y["p"].between(10, 20).all() and Y["p"].min() > 1.0
    for n in (0, 1, 3, 12, 48):
        with pytest.raises(InputError, match=f"'n_base': value {n} must be a power of two"):
            saltelli_design(bounds, n, seed=0)


def test_sobol_indices_of_ishigami_against_the_closed_form(bounds):
    X = saltelli_design(bounds, 8192, seed=5)
    X["y"] = ishigami(X)
    X["z"] = X["x2"].to_numpy()  # a second output: all of its variance from x2
    X["status"] = "ok"
    idx, info = sobol_indices(X, bounds, outputs=("y", "z"), resamples=10, seed=1)
    assert info == {"n_base": 8192, "n_blocks_left_out": 0}
    assert list(idx.columns) == ["method", "response", "parameter", "index", "conf"]
    assert list(idx["method"].unique()) == ["sobol_S1", "sobol_ST"]
    assert list(idx["response"].unique()) == ["y", "z"] and len(idx) == 12

    def get(m, out):
        g = idx[(idx["method"] == m) & (idx["response"] == out)].set_index("parameter")
        return g["index"][NAMES].to_numpy(), g["conf"][NAMES].to_numpy()

    s1, c1 = get("sobol_S1", "y")
    st, _ = get("sobol_ST", "y")
    np.testing.assert_allclose(s1, S1, atol=0.02)
    np.testing.assert_allclose(st, ST, atol=0.02)
    assert np.all(c1 > 0) and np.all(c1 < 0.1)
    np.testing.assert_allclose(get("sobol_S1", "z")[0], [0, 1, 0], atol=0.01)
    np.testing.assert_allclose(get("sobol_ST", "z")[0], [0, 1, 0], atol=0.01)


def test_a_failed_or_non_finite_run_leaves_its_whole_block_out(bounds):
    X = saltelli_design(bounds, 1024, seed=7)
    X["y"] = ishigami(X)
    X["w"] = X["x1"].to_numpy()
    X["status"] = "ok"
    X.loc[3, "status"] = "diverged"  # block 0
    X.loc[12, "y"] = np.nan  # block 2 (rows 10-14)
    X.loc[13, "w"] = np.inf  # block 2 again
    X.loc[[3, 12], "w"] = 1e9  # values a kept row would not survive
    idx, info = sobol_indices(X.sample(frac=1.0, random_state=0), bounds, outputs=("y", "w"),
                              resamples=10, seed=3)
    assert info == {"n_base": 1022, "n_blocks_left_out": 2}
    keep = ~X.index.isin(list(range(0, 5)) + list(range(10, 15)))
    prob = {"num_vars": 3, "names": NAMES, "bounds": [[-PI, PI]] * 3}
    ref = salib_sobol.analyze(prob, X.loc[keep, "y"].to_numpy(), calc_second_order=False,
                              num_resamples=10, seed=3)
    got = idx[(idx["response"] == "y") & (idx["method"] == "sobol_S1")]
    np.testing.assert_allclose(got["index"], ref["S1"], rtol=1e-12)
    np.testing.assert_allclose(got["conf"], ref["S1_conf"], rtol=1e-12)
    got = idx[(idx["response"] == "y") & (idx["method"] == "sobol_ST")]
    np.testing.assert_allclose(got["index"], ref["ST"], rtol=1e-12)
    w = idx[(idx["response"] == "w") & (idx["method"] == "sobol_S1")]["index"].to_numpy()
    np.testing.assert_allclose(w, [1, 0, 0], atol=0.02)
    with pytest.raises(ValueError, match="6 rows are not whole blocks of 5"):
        sobol_indices(X.iloc[:6], bounds, outputs=("y",))


def _linear_sample(n=1200, seed=0):
    rng = np.random.default_rng(seed)
    df = pd.DataFrame(rng.uniform(0.0, 1.0, size=(n, 3)), columns=NAMES)
    df["y"] = 2.0 * df["x1"] + df["x2"]  # S1 = (0.8, 0.2, 0): Var 4/12 and 1/12
    df["q"] = np.sin(2 * PI * df["x3"])
    df["status"] = "ok"
    return df


def test_rbd_fast_and_delta_of_a_linear_function():
    b = Bounds.from_dict({k: [0.0, 1.0] for k in NAMES})
    df = _linear_sample()
    # failed and non-finite runs are left out: were they read, their values would dominate
    df.loc[:99, "status"] = "t_max"
    df.loc[:99, ["y", "q"]] = 1e6 * df.loc[:99, ["x3", "x2"]].to_numpy()
    df.loc[100, "y"] = np.nan
    df.loc[101, "q"] = np.inf
    t = sample_indices(df, b, outputs=("y", "q"), resamples=2, seed=1)
    assert list(t.columns) == ["method", "response", "parameter", "index", "conf"]
    assert list(t["method"].unique()) == ["delta", "rbd_fast_S1"]
    rbd = t[(t["method"] == "rbd_fast_S1") & (t["response"] == "y")].set_index("parameter")
    np.testing.assert_allclose(rbd["index"][NAMES], [0.8, 0.2, 0.0], atol=0.04)
    rbd = t[(t["method"] == "rbd_fast_S1") & (t["response"] == "q")].set_index("parameter")
    np.testing.assert_allclose(rbd["index"][NAMES], [0.0, 0.0, 1.0], atol=0.04)
    d = t[(t["method"] == "delta") & (t["response"] == "y")].set_index("parameter")["index"]
    assert d["x1"] > d["x2"] > d["x3"] and d["x3"] < 0.1 and d["x1"] > 0.3
    dq = t[(t["method"] == "delta") & (t["response"] == "q")].set_index("parameter")["index"]
    assert dq["x3"] > 0.3 and dq["x1"] < 0.1 and dq["x2"] < 0.1
    assert (t["conf"] >= 0).all() and len(t) == 12


def test_rbd_fast_harmonics_shrink_with_a_small_sample():
    # M = max(1, min(10, n // 40)): 10 harmonics from 400 samples, 2 from 80; a smooth
    # function's index is then the same at either: the test pins that a small sample runs
    b = Bounds.from_dict({k: [0.0, 1.0] for k in NAMES})
    small = sample_indices(_linear_sample(80, seed=4), b, outputs=("y",), resamples=5, seed=0)
    rbd = small[small["method"] == "rbd_fast_S1"].set_index("parameter")["index"]
    assert np.isfinite(rbd).all() and rbd["x1"] > 0.5 and rbd["x1"] > rbd["x2"] > rbd["x3"] - 0.1


def test_the_agreement_table_by_hand():
    params = ["a", "b", "c", "d", "e", "f"]
    ours = [0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
    rows = [{"method": "sobol_S1", "response": "x_f", "parameter": p, "index": v, "conf": 0.0}
            for p, v in zip(params, ours)]
    rows += [{"method": "delta", "response": "x_f", "parameter": p, "index": v, "conf": 0.0}
             for p, v in zip(params, ours[::-1])]
    rows += [{"method": "delta", "response": "lambda_max", "parameter": p, "index": v,
              "conf": 0.0} for p, v in zip(params, [1, 2, 3, 4, 6, 5])]
    rows += [{"method": "delta", "response": "other", "parameter": "a", "index": 1.0,
              "conf": 0.0}]
    contrib = pd.DataFrame({"x_f": [60.0, 50.0, 40.0, 30.0, 10.0, 20.0],
                            "lambda_max": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}, index=params)
    fits = pd.DataFrame({"response": ["x_f", "lambda_max"], "r2": [0.7, 0.69]})
    t = agreement(pd.DataFrame(rows), contrib, fits)
    assert list(t["response"]) == ["x_f", "x_f", "lambda_max"]  # "other": no regression
    assert list(t["method"]) == ["sobol_S1", "delta", "delta"]
    s, d, lam = t.iloc[0], t.iloc[1], t.iloc[2]
    # rank correlation: one swap of the last two of six: 1 - 6 * 2 / (6 * 35) = 0.942857
    assert s["spearman"] == pytest.approx(1 - 12 / 210)
    assert s["top5_shared"] == 4 and s["top5_gsa"] == "a, b, c, d, e"
    assert s["top5_regression"] == "a, b, c, d, f"
    assert s["regression_r2"] == 0.7 and bool(s["regression_trusted"])  # at 0.7 exactly
    assert d["spearman"] == pytest.approx(-(1 - 12 / 210))
    assert d["top5_shared"] == 4 and d["top5_gsa"] == "f, e, d, c, b"
    assert lam["spearman"] == pytest.approx(1 - 12 / 210) and lam["top5_shared"] == 5
    assert lam["top5_gsa"] == "e, f, d, c, b" and lam["top5_regression"] == "f, e, d, c, b"
    assert lam["regression_r2"] == 0.69 and not lam["regression_trusted"]
    t = agreement(pd.DataFrame(rows), contrib, fits, r2_trust=0.5)
    assert t["regression_trusted"].tolist() == [True, True, True]
    t = agreement(pd.DataFrame(rows), contrib, fits.iloc[:1])
    assert np.isnan(t.iloc[2]["regression_r2"]) and not t.iloc[2]["regression_trusted"]
    assert list(t.columns) == ["response", "method", "spearman", "top5_shared", "regression_r2",
                               "regression_trusted", "top5_gsa", "top5_regression"]


def test_agreement_aligns_the_parameters_by_name():
    # a response the regression does not have comes first and is skipped; the regression's
    # rows in the other order: aligned by name, the ranks agree exactly (rho = 1)
    idx = pd.DataFrame({"response": ["y"] * 4 + ["x_f"] * 4, "method": ["sobol"] * 8,
                        "parameter": list("abcd") * 2,
                        "index": [0.1, 0.2, 0.3, 0.4, 0.4, 0.3, 0.2, 0.1]})
    contrib = pd.DataFrame({"x_f": [10.0, 20.0, 30.0, 40.0]}, index=list("dcba"))
    fits = pd.DataFrame({"response": ["x_f"], "r2": [0.9]})
    rows = agreement(idx, contrib, fits).to_dict("records")
    assert rows == [{"response": "x_f", "method": "sobol", "spearman": 1.0, "top5_shared": 4,
                     "regression_r2": 0.9, "regression_trusted": True,
                     "top5_gsa": "a, b, c, d", "top5_regression": "a, b, c, d"}]
