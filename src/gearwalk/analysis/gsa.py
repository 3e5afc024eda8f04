"""Global sensitivity indices (SALib) as a cross-check of the regression contributions.

- On the existing DOE samples (no extra simulations): the moment-independent
  ``delta`` of Borgonovo and the first-order RBD-FAST index (both work with any
  space-filling sample).
- From a Saltelli design of its own (:func:`saltelli_design`, ``N (d + 2)``
  runs): Sobol' first-order ``S1`` and total ``ST`` indices. A base block
  (``A``, the ``d`` mixed rows, ``B``) with any run not ``ok`` is left out
  whole, so the estimator's structure holds; how many is reported.

:func:`agreement` compares the rankings with the regression's contributions
(Spearman's rho and the shared top five per response) and marks responses
whose regression R^2 is too low for its shares to be trusted.
"""

from __future__ import annotations

import contextlib
import io
import logging

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from ..core.bounds import Bounds
from ..core.errors import InputError

__all__ = ["saltelli_design", "sample_indices", "sobol_indices", "agreement", "GSA_OUTPUTS"]

log = logging.getLogger(__name__)

GSA_OUTPUTS = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf")


def _problem(bounds: Bounds) -> dict:
    return {"num_vars": len(bounds), "names": list(bounds.names),
            "bounds": [[lo, hi] for lo, hi in zip(bounds.low, bounds.high)]}


def saltelli_design(bounds: Bounds, n: int, seed: int) -> pd.DataFrame:
    """Sobol'-sequence Saltelli design without second-order terms: ``n (d + 2)`` rows.

    Returns
    -------
    DataFrame
        ``sample_id`` and the physical values (SALib's row order, blocks of ``d + 2``).
    """
    from SALib.sample import sobol

    if n < 2 or n & (n - 1):
        raise InputError(f"gsa setting 'n_base': value {n} must be a power of two >= 2 "
                         "(the balance of the Sobol' sequence)")
    X = sobol.sample(_problem(bounds), n, calc_second_order=False, scramble=True, seed=seed)
    df = pd.DataFrame(X, columns=list(bounds.names))
    df.insert(0, "sample_id", np.arange(len(df)))
    return df


def _long(rows, method, out, names, values, conf):
    for p, v, c in zip(names, values, conf):
        rows.append({"method": method, "response": out, "parameter": p, "index": float(v),
                     "conf": float(c)})


def sample_indices(responses: pd.DataFrame, bounds: Bounds, outputs=GSA_OUTPUTS,
                   resamples: int = 100, seed: int = 0) -> pd.DataFrame:
    """``delta`` and RBD-FAST ``S1`` on a given sample (the DOE's), runs ``ok`` only.

    Returns
    -------
    DataFrame
        Long form: ``method response parameter index conf``.
    """
    from SALib.analyze import delta, rbd_fast

    names = list(bounds.names)
    ok = responses["status"] == "ok"
    for c in outputs:
        ok &= np.isfinite(responses[c])
    X = responses.loc[ok, names].to_numpy(dtype=float)
    prob = _problem(bounds)
    rows = []
    for out in outputs:
        Y = responses.loc[ok, out].to_numpy(dtype=float)
        with contextlib.redirect_stdout(io.StringIO()):  # SALib prints binning notices
            d = delta.analyze(prob, X, Y, num_resamples=resamples, seed=seed, method="delta")
        # Borgonovo's delta, kernel-density estimate (SALib 1.6 also gives binned variants)
        key = "delta_raw" if "delta_raw" in d else "delta"
        _long(rows, "delta", out, names, d[key], d[f"{key}_conf"])
        # interference factor M: SALib's default 10 for the full DOE, fewer harmonics for a
        # small sample (its bias correction needs 2 M well below the sample size)
        M = max(1, min(10, len(Y) // 40))
        try:
            r = rbd_fast.analyze(prob, X, Y, M=M, num_resamples=resamples, seed=seed)
            s1, c1 = r["S1"], r["S1_conf"]
        except (ZeroDivisionError, ValueError) as exc:
            log.warning("RBD-FAST of %s failed on %d samples (%s): left empty", out, len(Y), exc)
            s1 = c1 = np.full(len(names), np.nan)
        _long(rows, "rbd_fast_S1", out, names, s1, c1)
        log.info("delta and RBD-FAST of %s done (%d samples)", out, len(Y))
    return pd.DataFrame(rows)


def sobol_indices(responses: pd.DataFrame, bounds: Bounds, outputs=GSA_OUTPUTS,
                  resamples: int = 100, seed: int = 0) -> tuple[pd.DataFrame, dict]:
    """Sobol' ``S1`` and ``ST`` from the responses of :func:`saltelli_design`.

    Returns
    -------
    indices : DataFrame
        Long form: ``method response parameter index conf``.
    info : dict
        ``n_base`` used, ``n_blocks_left_out`` (blocks with a run not ``ok``).
    """
    from SALib.analyze import sobol

    names = list(bounds.names)
    k = len(names) + 2
    df = responses.sort_values("sample_id").reset_index(drop=True)
    if len(df) % k:
        raise ValueError(f"Sobol' responses: {len(df)} rows are not whole blocks of {k}")
    good = (df["status"] == "ok").to_numpy().copy()
    for c in outputs:
        good = good & np.isfinite(df[c].to_numpy(dtype=float))
    blocks = good.reshape(-1, k).all(axis=1)
    keep = np.repeat(blocks, k)
    prob = _problem(bounds)
    rows = []
    for out in outputs:
        Y = df.loc[keep, out].to_numpy(dtype=float)
        s = sobol.analyze(prob, Y, calc_second_order=False, num_resamples=resamples, seed=seed)
        _long(rows, "sobol_S1", out, names, s["S1"], s["S1_conf"])
        _long(rows, "sobol_ST", out, names, s["ST"], s["ST_conf"])
    return pd.DataFrame(rows), {"n_base": int(blocks.sum()),
                                "n_blocks_left_out": int((~blocks).sum())}


def agreement(indices: pd.DataFrame, contributions: pd.DataFrame, fits: pd.DataFrame,
              r2_trust: float = 0.7) -> pd.DataFrame:
    """Rank agreement of every index with the regression contributions, per response.

    Parameters
    ----------
    indices : DataFrame
        Long form of :func:`sample_indices` / :func:`sobol_indices`.
    contributions : DataFrame
        The regression's contributions (rows parameters, columns responses).
    fits : DataFrame
        The regression's fits (``response``, ``r2``).
    r2_trust : float
        Below this R^2 the regression's shares are marked untrusted.

    Returns
    -------
    DataFrame
        ``response method spearman top5_shared regression_r2 regression_trusted
        top5_gsa top5_regression``.
    """
    r2 = fits.set_index("response")["r2"]
    rows = []
    for (out, method), g in indices.groupby(["response", "method"], sort=False):
        if out not in contributions.columns:
            continue
        g = g.set_index("parameter")["index"]
        reg = contributions[out].reindex(g.index)
        rho = spearmanr(g.to_numpy(), reg.to_numpy()).statistic
        top_g = list(g.sort_values(ascending=False).index[:5])
        top_r = list(reg.sort_values(ascending=False).index[:5])
        rows.append({"response": out, "method": method, "spearman": float(rho),
                     "top5_shared": len(set(top_g) & set(top_r)),
                     "regression_r2": float(r2.get(out, np.nan)),
                     "regression_trusted": bool(r2.get(out, 0.0) >= r2_trust),
                     "top5_gsa": ", ".join(top_g), "top5_regression": ", ".join(top_r)})
    return pd.DataFrame(rows)
