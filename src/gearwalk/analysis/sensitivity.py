"""Regression-based percent contributions (ISight-style Pareto of effects), Table 3.

For each response, inputs are scaled to [-1, 1] over their DOE ranges and a
least-squares response surface is fitted: linear (intercept + 9 terms) or
quadratic (+ 9 squares + 36 two-factor interactions). With ``model='auto'``
the quadratic is used when it raises the adjusted R^2 by more than 0.01.

Contribution of a parameter = its pooled share of the absolute coefficients,
normalised so each response's column sums to 100 %::

    share_i = |b_i| + |b_ii| + 1/2 sum_{j != i} |b_ij|

Squares belong to their parameter; an interaction is split equally between its
two parameters (ISight lists each term separately; pooling gives one row per
parameter as Table 3 has). On inputs scaled to [-1, 1], |b| is the change of
the response across half the range, so shares are comparable within a
response. Confidence intervals: percentile bootstrap over the samples.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..core.bounds import Bounds
from ..core.errors import InputError
from ..definitions.paper import PAPER, TABLE3_RESPONSES, Reference

__all__ = ["contributions", "SensitivityResult", "compare_with_paper", "rank_correlation"]

log = logging.getLogger(__name__)


def rank_correlation(x, y) -> float:
    """Spearman's rank correlation of two 1-D samples, as ``scipy.stats.spearmanr(x,
    y).statistic``: the Pearson correlation (``numpy.corrcoef``) of their average ranks
    (ties share the mean of their ranks); ``nan`` when fewer than two pairs, any value is
    NaN or a sample is constant. Written out so that the identification's scoring does not
    import scipy.stats (``tests/test_sensitivity.py`` holds it to scipy's value)."""
    a = np.column_stack((np.asarray(x, dtype=float), np.asarray(y, dtype=float)))
    if len(a) <= 1 or np.isnan(a).any() or (a[0] == a).all(axis=0).any():
        return float("nan")
    ranked = np.empty_like(a)
    for j in range(2):
        order = np.argsort(a[:, j], kind="mergesort")
        v = a[order, j]
        first = np.r_[True, v[1:] != v[:-1]]  # the first of each run of equal values
        dense = np.cumsum(first)
        count = np.r_[np.nonzero(first)[0], len(v)]
        ranked[order, j] = 0.5 * (count[dense] + count[dense - 1] + 1)
    return float(np.corrcoef(ranked, rowvar=False)[1, 0])


def _design_matrix(Z: np.ndarray, quadratic: bool):
    n, d = Z.shape
    cols = [np.ones(n)] + [Z[:, i] for i in range(d)]
    owners = [()] + [(i,) for i in range(d)]
    if quadratic:
        for i in range(d):
            cols.append(Z[:, i] ** 2)
            owners.append((i, i))
        for i in range(d):
            for j in range(i + 1, d):
                cols.append(Z[:, i] * Z[:, j])
                owners.append((i, j))
    return np.column_stack(cols), owners


def _fit(A, y):
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ coef
    ss_res = float(resid @ resid)
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    n, k = A.shape
    adj = 1.0 - (1.0 - r2) * (n - 1) / max(n - k, 1)
    return coef, r2, adj


def _shares(coef, owners, d):
    share = np.zeros(d)
    for c, own in zip(coef, owners):
        if len(own) == 1:
            share[own[0]] += abs(c)
        elif len(own) == 2 and own[0] == own[1]:
            share[own[0]] += abs(c)
        elif len(own) == 2:
            share[own[0]] += 0.5 * abs(c)
            share[own[1]] += 0.5 * abs(c)
    tot = share.sum()
    return 100.0 * share / tot if tot > 0 else share


@dataclass
class SensitivityResult:
    """Contributions, fits and bootstrap intervals.

    Attributes
    ----------
    table : DataFrame
        Percent contributions, rows parameters, columns responses + ``average``.
    ci_low, ci_high : DataFrame
        Bootstrap percentile bounds, same layout (``average`` included).
    fits : DataFrame
        Per response: model used, R^2 and adjusted R^2 of both models, samples used.
    n_used, n_left_out : int
        Samples with status ``ok``, and those left out.
    warnings : list of str
        What the analysis had to fall back on (e.g. the linear surface where too
        few samples allow no quadratic one).
    """

    table: pd.DataFrame
    ci_low: pd.DataFrame
    ci_high: pd.DataFrame
    fits: pd.DataFrame
    n_used: int
    n_left_out: int
    warnings: list = field(default_factory=list)


def _fit_response(designs: dict, y: np.ndarray, model: str, out: str):
    """Fit one response: the linear surface, the quadratic when allowed; pick per ``model``.

    Returns the chosen model's name, its coefficients and a row of the fits table.
    """
    A_lin, _ = designs["linear"]
    A_quad, _ = designs["quadratic"]
    c_lin, r2_lin, adj_lin = _fit(A_lin, y)
    can_quad = len(y) > A_quad.shape[1] + 5
    if can_quad:
        c_q, r2_q, adj_q = _fit(A_quad, y)
    else:
        c_q, r2_q, adj_q = None, np.nan, np.nan
    if model == "quadratic" and not can_quad:
        raise InputError(f"quadratic model for {out!r} needs more than "
                         f"{A_quad.shape[1] + 5} samples with status ok; have {len(y)}")
    use_quad = model == "quadratic" or (model == "auto" and can_quad and adj_q > adj_lin + 0.01)
    fit = {"response": out, "model": "quadratic" if use_quad else "linear",
           "r2": r2_q if use_quad else r2_lin, "r2_linear": r2_lin, "adj_r2_linear": adj_lin,
           "r2_quadratic": r2_q, "adj_r2_quadratic": adj_q, "n_used": len(y)}
    return ("quadratic" if use_quad else "linear"), (c_q if use_quad else c_lin), fit


def _bootstrap(df, outputs, designs, chosen, names, n, confidence, seed, table):
    """Percentile-bootstrap bounds of the contributions (resampling the samples)."""
    rng = np.random.default_rng(seed)
    boots = []
    for _ in range(n):
        idx = rng.integers(0, len(df), len(df))
        cols = {}
        for out in outputs:
            y = df[out].to_numpy(dtype=float)[idx]
            A, owners = designs[chosen[out]]
            coef, *_ = np.linalg.lstsq(A[idx], y, rcond=None)
            cols[out] = _shares(coef, owners, len(names))
        b = pd.DataFrame(cols, index=names)
        b["average"] = b[list(outputs)].mean(axis=1)
        boots.append(b.to_numpy())
    if not boots:
        return table * np.nan, table * np.nan
    alpha = (1.0 - confidence) / 2.0
    B = np.stack(boots)
    return (pd.DataFrame(np.quantile(B, alpha, axis=0), index=names, columns=table.columns),
            pd.DataFrame(np.quantile(B, 1 - alpha, axis=0), index=names, columns=table.columns))


def contributions(responses: pd.DataFrame, bounds: Bounds | dict | None = None,
                  outputs=TABLE3_RESPONSES, model: str = "auto", bootstrap: int = 500,
                  confidence: float = 0.95, seed: int = 0,
                  n_samples: int | None = None) -> SensitivityResult:
    """Percent contributions of the DOE parameters to each response.

    Parameters
    ----------
    responses : DataFrame
        One row per sample: the parameters of ``bounds``, the ``outputs`` and ``status``.
    bounds : Bounds or dict, optional
        The DOE's ranges (for the scaling to [-1, 1]); default: the ``ranges``
        recorded in the responses' metadata (``responses.attrs``).
    outputs : sequence of str
        Responses to analyse.
    model : {'auto', 'linear', 'quadratic'}
        Response-surface model.
    bootstrap : int
        Bootstrap resamples for the confidence intervals (0: none).
    confidence : float
        Level of the intervals.
    seed : int
        Seed of the bootstrap.
    n_samples : int, optional
        The design's size, against which samples left out are counted
        (default: the metadata's ``n_samples``, else the rows given).

    Returns
    -------
    SensitivityResult
    """
    if model not in ("auto", "linear", "quadratic"):
        raise InputError(f"sensitivity setting 'model': value {model!r} is not allowed; "
                         "allowed: 'auto', 'linear', 'quadratic'")
    if bounds is None:
        bounds = responses.attrs["ranges"]
    if isinstance(bounds, dict):
        bounds = Bounds.from_dict(bounds)
    if n_samples is None:
        n_samples = int(responses.attrs.get("n_samples", len(responses)))
    names = list(bounds.names)
    ok = responses["status"] == "ok"
    for c in outputs:
        ok &= np.isfinite(responses[c])
    df = responses[ok]
    Z = bounds.to_symmetric(df[names].to_numpy(dtype=float))
    d = len(names)
    designs = {"linear": _design_matrix(Z, False), "quadratic": _design_matrix(Z, True)}
    table, fits, chosen, warnings = {}, [], {}, []
    n_quad = designs["quadratic"][0].shape[1] + 5
    if model == "auto" and len(df) <= n_quad:
        warnings.append(f"only {len(df)} samples with status ok: a quadratic surface needs more "
                        f"than {n_quad}; the linear one is used for every response")
        log.warning(warnings[-1])
    for out in outputs:
        y = df[out].to_numpy(dtype=float)
        chosen[out], coef, fit = _fit_response(designs, y, model, out)
        table[out] = _shares(coef, designs[chosen[out]][1], d)
        fits.append(fit)
    table = pd.DataFrame(table, index=names)
    table["average"] = table[list(outputs)].mean(axis=1)
    ci_low, ci_high = _bootstrap(df, outputs, designs, chosen, names, bootstrap, confidence,
                                 seed, table)
    return SensitivityResult(table, ci_low, ci_high, pd.DataFrame(fits), int(ok.sum()),
                             int(n_samples - ok.sum()), warnings)


def compare_with_paper(res: SensitivityResult,
                       reference: Reference = PAPER) -> tuple[pd.DataFrame, dict]:
    """Table 3 side by side: ours, the paper's and the difference per response.

    Returns
    -------
    wide : DataFrame
        Rows parameters; for each of the five responses and ``average``:
        ``<col>`` (ours), ``<col>_paper``, ``<col>_diff`` (ours - paper), in % points.
    summary : dict
        Our five most influential parameters (by average), whether they are the
        paper's five (k_lambda, c_lambda, K_p, K_I, K_D), and the Spearman rank
        correlation of the average columns.
    """
    cols = [*TABLE3_RESPONSES, "average"]
    paper = reference.table3_frame()
    if not len(paper):  # the reference has no Table 3: ours alone
        wide = res.table.copy()
        top5 = list(res.table["average"].sort_values(ascending=False).index[:5])
        return wide, {"our_top5": top5, "paper_top5": [], "same_top5": None, "top5_overlap": [],
                      "spearman_average": float("nan"), "spearman_p": float("nan")}
    params = [p for p in paper.index if p in res.table.index]
    out = {}
    for c in cols:
        out[c] = res.table.loc[params, c]
        out[f"{c}_paper"] = paper.loc[params, c]
        out[f"{c}_diff"] = res.table.loc[params, c] - paper.loc[params, c]
    wide = pd.DataFrame(out)
    top5 = list(res.table["average"].sort_values(ascending=False).index[:5])
    from scipy.stats import spearmanr  # its p-value too; not with the module (rank_correlation)

    rho = spearmanr(res.table.loc[params, "average"], paper.loc[params, "average"])
    theirs = list(reference.table3_top5)
    summary = {"our_top5": top5, "paper_top5": theirs,
               "same_top5": set(top5) == set(theirs),
               "top5_overlap": sorted(set(top5) & set(theirs)),
               "spearman_average": float(rho.statistic), "spearman_p": float(rho.pvalue)}
    return wide, summary
