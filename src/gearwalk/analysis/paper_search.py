"""The paper's optimiser, emulated: MATLAB's ``patternsearch``, then ``fminsearch``.

Section 5.1: "A global optimization method, patternsearch, is first adopted ... Then another
local optimization method fminsearch in MATLAB is employed using the results from the
patternsearch optimization as the variables' initial values". The paper gives no options, so
MATLAB's defaults are taken:

- *patternsearch*: one start (the baseline's values, or the case's ``start`` where the
  baseline has none, e.g. ``b``); the generalised pattern search with the positive basis 2N
  (poll directions ``+e_1 ... +e_n, -e_1 ... -e_n`` in this order, opportunistic: the first
  improving poll point is taken); initial mesh size 1, scaled per variable as MATLAB's
  ``ScaleMesh`` does for a bounded problem, by ``2^round(mean(log2 |bound|))`` over the
  variable's nonzero bounds (``K_p`` in [10, 2000]: 128; ``K_I`` in [0, 3000]: 4096; ``b`` in
  [2, 1000]: 32; ``k_lambda``: 2^21); expansion 2 after a successful poll, contraction 0.5
  after a failed one; a poll point outside the bounds is not evaluated; stop when the mesh
  size falls below ``mesh_tolerance`` (1e-6) or when MATLAB's count of evaluations reaches
  the budget. The whole poll is simulated in one batch and the first improving point in
  MATLAB's order is taken, so the path is MATLAB's; the budget is MATLAB's count (reported as
  ``matlab_evaluations``), not the batches' larger one.
- constraints (Eqs. 15-18): ``augmented_lagrangian`` (MATLAB's default for nonlinear
  constraints is an augmented-Lagrangian pattern search; here the classical
  Powell-Hestenes-Rockafellar form for inequalities, MATLAB's initial penalty 10 and penalty
  factor 100, subproblems solved by the pattern search above to a tightening mesh
  tolerance), or ``barrier`` (an infeasible or failed run is worth +inf: the simplest
  reading of "four constraints exist to restrict the ranges").
- *fminsearch*: Nelder-Mead (Lagarias et al., MATLAB's coefficients 1, 2, 0.5, 0.5) from the
  pattern search's result in physical units, MATLAB's initial simplex (5 % of each nonzero
  component, 0.00025 for a zero one), ``TolX`` and ``TolFun`` 1e-4, at most ``200 n``
  evaluations; unconstrained, so bounds and Eqs. 15-18 enter as the barrier (+inf).

:func:`optimise_as_paper` runs both and returns an
:class:`gearwalk.analysis.optimisation.OptimisationResult` whose history records each evaluation's
``stage`` (``matlab_patternsearch``, ``matlab_fminsearch``).
"""

from __future__ import annotations

import logging
import math

import numpy as np
from scipy.optimize import minimize

from ..core.determinism import stable_ties
from ..core.errors import InputError
from .optimisation import OptimisationResult, Problem, best_result, evaluate_arrays

log = logging.getLogger(__name__)

__all__ = ["mesh_scale", "patternsearch", "fminsearch", "optimise_as_paper"]


def mesh_scale(bounds: dict) -> np.ndarray:
    """MATLAB's per-variable mesh scale ``2^round(mean(log2 |b|))`` over the nonzero bounds."""
    out = []
    for name, (lo, hi) in bounds.items():
        logs = [math.log2(abs(v)) for v in (lo, hi) if v != 0.0]
        out.append(2.0 ** round(float(np.mean(logs))) if logs else 1.0)
    return np.array(out)


class _Merit:
    """The merit function of the search on physical points: the objective over the
    baseline's, with the constraints by barrier or augmented Lagrangian; every evaluation is
    simulated in batches and recorded in the problem's history."""

    def __init__(self, problem: Problem, stage: str):
        self.problem = problem
        self.stage = stage
        self.lo = np.asarray(problem.bounds.low, dtype=float)
        self.hi = np.asarray(problem.bounds.high, dtype=float)
        self.lam = np.zeros(len(problem.constraints))
        self.rho = 10.0
        self.mode = "barrier"
        self.evaluations = 0

    def inside(self, x) -> bool:
        return bool(np.all(x >= self.lo - 1e-12) and np.all(x <= self.hi + 1e-12))

    def raw(self, X):
        """Objective and constraints of physical points (inside the bounds)."""
        X = np.atleast_2d(X)
        U = (X - self.lo) / (self.hi - self.lo)
        _, f, G = evaluate_arrays(self.problem, U, self.stage)
        self.evaluations += len(X)
        return f, G

    def value(self, f, G):
        ok = np.all(np.isfinite(G), axis=1) & np.isfinite(f)
        if self.mode == "barrier":
            return np.where(ok & np.all(G <= 0.0, axis=1), f, np.inf)
        Gs = np.where(np.isfinite(G), G, 1.0e3)
        phi = f + np.sum((self.rho / 2.0) * np.maximum(0.0, Gs + self.lam / self.rho) ** 2
                         - self.lam ** 2 / (2.0 * self.rho), axis=1)
        return np.where(ok, phi, np.inf)

    def __call__(self, X):
        X = np.atleast_2d(X)
        inside = np.array([self.inside(x) for x in X])
        out = np.full(len(X), np.inf)
        if inside.any():
            f, G = self.raw(X[inside])
            out[inside] = self.value(f, G)
        return out


def patternsearch(merit: _Merit, x0, scale, mesh=1.0, mesh_tolerance=1.0e-6,
                  max_evaluations=400, expansion=2.0, contraction=0.5):
    """MATLAB's GPS positive basis 2N on ``merit`` from the physical point ``x0``.

    Returns ``(x, F, mesh, matlab_evaluations)``: the best point, its merit, the final mesh
    size and the evaluations MATLAB's opportunistic poll made (the start included). The
    search stops once the mesh is below ``mesh_tolerance`` (a mesh equal to it still polls)
    or when MATLAB's count reaches ``max_evaluations``, as MATLAB's does: within a poll,
    after the point that reaches it. The batched polls simulate more points than MATLAB
    evaluates (the merit's ``evaluations``); the budget is MATLAB's count, not theirs.
    """
    n = len(x0)
    x = np.asarray(x0, dtype=float)
    F = float(merit(x[None, :])[0])
    matlab_evals = 1
    directions = np.vstack([np.eye(n), -np.eye(n)])
    while mesh >= mesh_tolerance and matlab_evals < max_evaluations:
        P = x[None, :] + mesh * scale[None, :] * directions
        inside = np.array([merit.inside(p) for p in P])
        if not inside.any():
            mesh *= contraction
            continue
        # the poll points MATLAB can still evaluate within its budget, in its order
        polled = np.flatnonzero(inside)[:max_evaluations - matlab_evals]
        Fp = np.full(len(P), np.inf)
        Fp[polled] = merit(P[polled])
        better = np.flatnonzero(Fp < F - 1.0e-12)
        if len(better):
            j = int(better[0])  # MATLAB's order: the first improving poll point
            matlab_evals += int(np.sum(inside[:j + 1]))
            x, F = P[j], float(Fp[j])
            mesh *= expansion
        else:
            matlab_evals += len(polled)
            if len(polled) == inside.sum():  # a whole failed poll; one cut by the budget
                # ends the search with the mesh as it is
                mesh *= contraction
    return x, F, mesh, matlab_evals


@stable_ties()  # ties sorted by their index, on every CPU (gearwalk.core.determinism)
def fminsearch(merit: _Merit, x0, max_evaluations=None, tol_x=1.0e-4, tol_fun=1.0e-4):
    """MATLAB's ``fminsearch`` (Nelder-Mead, its initial simplex and tolerances) on
    ``merit`` from ``x0``; scipy's Nelder-Mead is the same algorithm with the same defaults."""
    n = len(x0)
    x0 = np.asarray(x0, dtype=float)
    simplex = [x0]
    for i in range(n):
        v = x0.copy()
        v[i] = v[i] * 1.05 if v[i] != 0.0 else 0.00025
        simplex.append(v)
    res = minimize(lambda v: float(merit(v[None, :])[0]), x0, method="Nelder-Mead",
                   options={"initial_simplex": np.array(simplex), "xatol": tol_x,
                            "fatol": tol_fun, "maxfev": int(max_evaluations or 200 * n),
                            "maxiter": int(max_evaluations or 200 * n)})
    return res.x, float(res.fun)


def optimise_as_paper(problem: Problem, start: dict, constraints: str = "augmented_lagrangian",
                      max_evaluations: int = 600, mesh_tolerance: float = 1.0e-6,
                      fminsearch_evaluations: int | None = None) -> OptimisationResult:
    """The paper's search on ``problem``: patternsearch from ``start``, then fminsearch.

    Parameters
    ----------
    problem : Problem
    start : dict
        The one start (physical values of every variable).
    constraints : {'augmented_lagrangian', 'barrier'}
        How the pattern search handles Eqs. 15-18 (fminsearch: always the barrier).
    max_evaluations : int
        Budget of the pattern search over all its subproblems, in MATLAB's count of
        evaluations (the start included; the batched polls simulate more).
    mesh_tolerance : float
        Mesh size at which a pattern search stops.
    fminsearch_evaluations : int, optional
        Budget of fminsearch (default MATLAB's ``200 n``).

    Returns
    -------
    OptimisationResult
        The best feasible evaluation over both stages; ``matlab_evaluations`` and the
        stage results in its ``starts`` list's first entry.
    """
    if constraints not in ("augmented_lagrangian", "barrier"):
        raise InputError(f"paper optimiser setting 'constraints': value {constraints!r} is "
                         "not allowed; allowed: 'augmented_lagrangian', 'barrier'")
    names = problem.names
    scale = mesh_scale({k: problem.variables[k] for k in names})
    x = np.array([float(start[k]) for k in names])
    merit = _Merit(problem, "matlab_patternsearch")
    matlab_evals = 0
    if constraints == "barrier":
        merit.mode = "barrier"
        x, F, mesh, m = patternsearch(merit, x, scale, 1.0, mesh_tolerance, max_evaluations)
        matlab_evals += m
    else:
        merit.mode = "auglag"
        mesh, tol_k, viol_prev = 1.0, 1.0e-2, np.inf
        for outer in range(10):
            left = max_evaluations - matlab_evals  # MATLAB's count over all subproblems
            if left <= 0:
                break
            x, F, mesh, m = patternsearch(merit, x, scale, max(mesh, tol_k * 10.0), tol_k, left)
            matlab_evals += m
            f, G = merit.raw(x[None, :])
            g = np.where(np.isfinite(G[0]), G[0], 1.0e3)
            viol = float(np.max(np.maximum(g, 0.0)))
            merit.lam = np.maximum(0.0, merit.lam + merit.rho * g)
            log.info("augmented Lagrangian %d: merit %.5f, violation %.3g, multipliers %s, "
                     "penalty %.3g, %d evaluations", outer + 1, F, viol,
                     np.round(merit.lam, 4).tolist(), merit.rho, merit.evaluations)
            if viol <= 1.0e-6 and tol_k <= mesh_tolerance * 10.0:
                break
            if viol > 0.25 * viol_prev:
                merit.rho *= 100.0
            viol_prev = viol
            tol_k = max(tol_k * 0.1, mesh_tolerance)
    ps_evals = merit.evaluations
    merit.mode = "barrier"
    merit.stage = "matlab_fminsearch"
    fminsearch(merit, x, fminsearch_evaluations)
    res = best_result(problem, [problem.to_unit(dict(zip(names, map(float, x))))])
    res.starts = [{"start": {k: float(start[k]) for k in names},
                   "patternsearch_end": dict(zip(names, map(float, x))),
                   "constraints": constraints, "patternsearch_evaluations": ps_evals,
                   "matlab_evaluations": matlab_evals,
                   "fminsearch_evaluations": merit.evaluations - ps_evals,
                   "mesh_scale": dict(zip(names, map(float, scale)))}]
    return res


