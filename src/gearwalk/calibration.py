"""Calibration of the unpublished parameters against the paper's Table 2.

The paper does not publish ``J1 J2 J_wl P_m M_sm sigma_m tau_valve N_d``. The
procedure, run by the ``calibrate`` workflow rule:

1. ``M_sm`` is set to Table 2's maximum brake torque (25100 N*m, the same in
   the paper's model and its virtual prototype: the saturation value).
2. ``J1`` and ``J2`` are the slender-rod inertias ``m L^2 / 12`` of the outer
   cylinder (length ``2 l0``) and the piston rod (``l2``); ``J_wl`` is the
   wheel's own inertia about its centre, ``J_w + J_t``. They are fixed, not
   fitted: they move lambda_max little next to the doubled ``m l^2`` terms.
3. The free parameters (by default ``P_m tau_valve sigma_m N_d``, bounds in the
   config) are fitted to Table 2's ``x_f``, ``sigma_max`` and ``lambda_max``:
   a seeded Latin-hypercube scan of the bounds, then Nelder-Mead from the best
   ``starts`` points, minimising the largest relative error (ties broken by the
   sum of squares). Runs that do not end ``ok`` are rejected.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import minimize
from scipy.stats import qmc

from .paper import TABLE2
from .simulation import simulate_batch

# Table 2, "Mathematical model" row
TABLE2_MODEL = {k: v["model"] for k, v in TABLE2.items()}


def fixed_inertias(params: dict) -> dict:
    """Geometric estimates of ``J1``, ``J2``, ``J_wl`` [kg*m^2] (see module doc)."""
    return {
        "J1": params["m1"] * (2.0 * params["l0"]) ** 2 / 12.0,
        "J2": params["m2"] * params["l2"] ** 2 / 12.0,
        "J_wl": params["J_w"] + params["J_t"],
    }


@dataclass
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    values : dict
        Chosen values of every calibrated parameter (fitted and fixed).
    criteria : dict
        The Table 2 quantities at ``values``.
    errors : dict
        Relative error of each against the paper's model [%].
    history : DataFrame
        Every evaluation: variables, criteria, objective, phase.
    """

    values: dict
    criteria: dict
    errors: dict
    history: pd.DataFrame = field(repr=False)


def _objective(df: pd.DataFrame, targets: dict) -> np.ndarray:
    rel = np.column_stack([(df[k].to_numpy() / v - 1.0) for k, v in targets.items()])
    obj = np.max(np.abs(rel), axis=1) + 1.0e-3 * np.sum(rel**2, axis=1)
    obj[(df["status"] != "ok").to_numpy()] = np.inf
    return obj


def calibrate(base: dict, bounds: dict, targets: dict | None = None, n_scan: int = 200,
              starts: int = 2, maxiter: int = 150, seed: int = 1,
              threads: int | None = None) -> CalibrationResult:
    """Fit the free unpublished parameters to Table 2.

    Parameters
    ----------
    base : dict
        Baseline overrides (published values); ``M_sm`` and the fixed inertias
        are set here from the paper as described in the module docstring.
    bounds : dict
        ``{name: [low, high]}`` of the fitted parameters.
    targets : dict, optional
        Quantities to match (default: ``x_f``, ``sigma_max``, ``lambda_max`` of
        Table 2's mathematical model).
    n_scan, starts, maxiter, seed : int
        Scan size, Nelder-Mead starts, iterations per start, random seed.
    threads : int, optional
        Worker threads for the batch simulations.

    Returns
    -------
    CalibrationResult
    """
    targets = targets or {k: TABLE2_MODEL[k] for k in ("x_f", "sigma_max", "lambda_max")}
    names = sorted(bounds)  # order-independent: same design whatever the mapping order
    lo = np.array([bounds[n][0] for n in names], dtype=float)
    hi = np.array([bounds[n][1] for n in names], dtype=float)
    from .parameters import resolve

    fixed = {"M_sm": TABLE2_MODEL["M_b_max"], **fixed_inertias(resolve(base))}
    base = {**base, **fixed}
    records = []

    def run(X, phase):
        ov = [dict(zip(names, map(float, x))) for x in X]
        df = simulate_batch(ov, base=base, threads=threads)
        obj = _objective(df, targets)
        rec = pd.concat([pd.DataFrame(X, columns=names), df], axis=1)
        rec["objective"] = obj
        rec["phase"] = phase
        records.append(rec)
        return obj

    X = qmc.scale(qmc.LatinHypercube(d=len(names), seed=seed).random(n_scan), lo, hi)
    obj = run(X, "scan")
    best = []
    for i in np.argsort(obj)[:starts]:
        def f(u):
            x = lo + np.clip(u, 0.0, 1.0) * (hi - lo)
            return float(run(x[None, :], "nelder-mead")[0])

        u0 = (X[i] - lo) / (hi - lo)
        res = minimize(f, u0, method="Nelder-Mead",
                       options={"maxiter": maxiter, "xatol": 1.0e-4, "fatol": 1.0e-5,
                                "initial_simplex": np.vstack([u0, u0 + 0.05 * np.eye(len(u0))])})
        best.append((res.fun, lo + np.clip(res.x, 0, 1) * (hi - lo)))
    fun, x = min(best, key=lambda b: b[0])
    values = {**fixed, **{n: float(v) for n, v in zip(names, x)}}
    final = simulate_batch([values], base=base, threads=threads).iloc[0]
    crit = {k: float(final[k]) for k in TABLE2_MODEL}
    errors = {k: 100.0 * (crit[k] / v - 1.0) for k, v in TABLE2_MODEL.items()}
    return CalibrationResult(values, crit, errors, pd.concat(records, ignore_index=True))
