"""Fitting a form's free values to the evidence.

1. a seeded Latin-hypercube screening of the free box (every point's thirteen runs in one
   batch);
2. from the best ``starts`` screened points, at least ``spread`` apart in the unit cube, a
   bounded least-squares refinement of the normalised residuals
   (:func:`scipy.optimize.least_squares`, trust-region reflective, with the forward-difference
   Jacobian's perturbed points simulated in one batch).
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from ..analysis.sampling import latin_hypercube
from ..core.errors import InputError
from ..core.progress import Progress
from ..definitions.paper import PAPER, Reference
from .forms import Form, FormResult
from .scoring import evaluate_values
from .targets import FAILED_J, TABLE2_QUANTITIES, published_designs

log = logging.getLogger(__name__)

class _Evaluator:
    """Batched evaluation of unit-cube points of a form, with a history."""

    def __init__(self, form, tolerances, threads, reference=PAPER, table3=None):
        self.form = form
        self.table3 = dict(table3 or {})  # table3_evidence's design (with a C weight)
        self.tol = tolerances
        self.threads = threads
        self.reference = reference
        self.records = []
        self.units = []  # the unit-cube point of each record
        self.best = (np.inf, None, None, None, None)
        self.designs = published_designs(reference)
        self.n_designs = len(self.designs)
        self.trend = sum(d["table"] == 7 for d in self.designs) >= 2

    def __call__(self, U, phase):
        U = np.atleast_2d(np.clip(U, 0.0, 1.0))
        values = [self.form.free.values_of(u) for u in U]
        scores, tables, secs = evaluate_values(self.form, values, self.tol, self.designs,
                                               self.threads, self.reference)
        c_terms = [self._table3_terms(v, s) for v, s in zip(values, scores)]
        J = np.array([s["J"] for s in scores])
        for u, v, s, t, sec in zip(U, values, scores, tables, secs):
            rec = {**v, **{k: s[k] for k in ("J", "J_all", "max_abs_z", "n_met", "ratio",
                                             "spearman", "meets", "J_secondary",
                                             "n_secondary_met")}, "phase": phase}
            for k in ("J_table3", "gains_lambda", "min_spearman_table3"):
                if k in s:
                    rec[k] = s[k]
            self.records.append(rec)
            self.units.append(u.copy())
            if s["J"] < self.best[0]:
                self.best = (s["J"], u.copy(), s, t, sec)
        zs = [self._vector(t, s, sec, c) for t, s, sec, c in zip(tables, scores, secs, c_terms)]
        return J, zs, scores

    def _table3_terms(self, values, s):
        """Group C's residuals of one parameter set (empty without a C weight); adds
        ``J_table3`` and the C weight's share to ``s["J"]``."""
        w = self.form.table3_weight
        if w <= 0.0 or s["J"] >= FAILED_J or not self.reference.table3:
            return np.zeros(0)
        from .scoring import table3_evidence

        c = table3_evidence({**self.form.fixed, **values}, threads=self.threads,
                            reference=self.reference, **self.table3)
        theirs = self.reference.table3_frame()
        ours = pd.DataFrame(c["table"])
        d = [(ours.loc[k, col] - theirs.loc[k, col]) / 5.0 for col in ours.columns
             if col != "average" for k in ours.index if k in theirs.index]
        d = np.nan_to_num(np.array(d, dtype=float), nan=20.0)
        n_primary = s["n_targets"] + 1
        s["J_table3"] = float(np.mean(d ** 2))
        s["gains_lambda"] = c["gains_lambda"]
        s["min_spearman_table3"] = c["min_spearman"]
        s["J"] = s["J"] + w * s["J_table3"]
        return np.sqrt(w * n_primary / len(d)) * d

    def _vector(self, table, score, sec, c_terms=()):
        """The residual vector whose squared mean is J (what the least squares works on)."""
        z = table["z"].to_numpy(dtype=float)
        if self.form.targets == "table2":
            r = z[:len(TABLE2_QUANTITIES)]
        else:
            zr = score["z_ratio"]
            r = np.append(z, zr if np.isfinite(zr) else 0.0) if self.trend else z
        if self.form.secondary_weight > 0.0 and len(sec):
            zs = sec["z"].to_numpy(dtype=float)
            zs = np.where(np.isfinite(zs), zs, 1.0e3)
            r = np.append(r, np.sqrt(self.form.secondary_weight) * zs)
        if len(c_terms):
            r = np.append(r, c_terms)
        return r

    @property
    def history(self):
        return pd.DataFrame(self.records)


# The refinements evaluate their iterates on this grid of the unit cube (2^-20, about 1e-6 of
# each free value's range). The least squares' steps come out of LAPACK, whose last bits
# depend on the CPU and the BLAS kernels it picks (SkylakeX, Haswell, Zen, ...); on a rugged
# objective such a last-bit difference, evaluated as it is, sends a refinement into another
# basin (both_lags: J_all 0.14 on one machine, 0.79 on another). Rounded to the grid, the
# iterates, and so every simulated point, are the same on every machine (a last-bit
# difference crosses a grid boundary with a probability of about 1e-10 per coordinate); the
# grid is far finer than the least squares' tolerances (xtol 1e-4).
GRID = 2.0 ** -20


def on_grid(u) -> np.ndarray:
    """``u`` rounded to the refinements' grid :data:`GRID` (exact in binary floating point:
    a multiplication by a power of two, a rounding to an integer and a division)."""
    return np.rint(np.asarray(u, dtype=float) / GRID) * GRID


def _refine(ev: _Evaluator, u0, max_iterations=20, fd_step=0.01, phase="refine", bar=None,
            ftol=1.0e-4):
    """Bounded least squares on the normalised residuals in the unit cube.

    :func:`scipy.optimize.least_squares` (trust-region reflective) with a forward-difference
    Jacobian whose ``n`` perturbed points (away from the nearer bound) are simulated in one
    batch. A failed run's residuals count as 1e3 (its ``J`` as FAILED_J), so a step into
    a failing region is rejected. ``max_iterations`` bounds the Jacobian evaluations.
    Returns the best unit point seen and its ``J``.
    """
    from scipy.optimize import least_squares  # as scoring's scipy.stats: not with the package

    last = {}

    def fun(u):
        u = on_grid(np.clip(u, 0.0, 1.0))  # the same point on every machine
        key = u.tobytes()
        if key not in last:
            J, zs, _ = ev(u[None, :], phase)
            last.clear()
            last[key] = np.where(np.isfinite(zs[0]), zs[0], 1.0e3)
        return last[key]

    def jac(u):
        if bar is not None:
            bar.update(step=1)
        u = on_grid(np.clip(u, 0.0, 1.0))
        r = fun(u)
        H = np.where(u + fd_step <= 1.0, fd_step, -fd_step)
        _, zp, _ = ev(u[None, :] + np.diag(H), f"{phase} jacobian")
        R = np.where(np.isfinite(np.array(zp)), np.array(zp), 1.0e3)
        return ((R - r[None, :]) / H[:, None]).T

    u0 = on_grid(np.clip(np.asarray(u0, float), 0.0, 1.0))
    first = len(ev.records)
    if max_iterations > 0:
        try:
            least_squares(fun, u0, jac=jac, bounds=(0.0, 1.0), method="trf",
                          max_nfev=2 * max_iterations + 1, xtol=1e-4, ftol=ftol, gtol=1e-8)
        except (ValueError, np.linalg.LinAlgError) as exc:  # e.g. a start whose runs all fail
            log.warning("%s: least squares stopped: %s", phase, exc)
    else:
        fun(u0)
    # this refinement's own best (the evaluator's best is over every refinement)
    mine = ev.records[first:]
    k = min(range(len(mine)), key=lambda i: (mine[i]["J"], i)) if mine else None
    u_end = ev.units[first + k] if mine else u0
    J_end = float(mine[k]["J"]) if mine else np.inf
    log.info("%s: ends at J %.4f (best of every refinement so far %.4f)", phase, J_end,
             ev.best[0])
    return u_end, J_end


# what makes two refinements' ends the same basin, and when two basins count as a tie
BASIN_DISTANCE = 0.05  # unit cube: ends closer than this are one basin
BASIN_TOLERANCE = 0.05  # relative J: a second basin within 5 % of the best is reported as one


def basins(ends: list, names, distance: float = BASIN_DISTANCE,
           tolerance: float = BASIN_TOLERANCE) -> list[dict]:
    """The distinct basins among refinements' ends, best first.

    Parameters
    ----------
    ends : list of dict
        Each refinement's end: ``phase``, ``u`` (its unit-cube point), ``J``, ``J_all``,
        ``n_met`` and the free values.
    names : sequence of str
        The free values' names.
    distance : float
        Ends closer than this (unit cube) belong to one basin (its best end stands for it).
    tolerance : float
        A basin whose ``J`` lies within this fraction of the best's is marked ``tie``: the
        fit cannot tell the two apart.

    Returns
    -------
    list of dict
        ``phase``, ``J``, ``J_all``, ``n_met``, the free values, ``ends`` (how many ends
        fell into it) and ``tie`` (False for the best).
    """
    out = []
    for e in sorted(ends, key=lambda e: (e["J"], e["phase"])):  # ties by name: a rule
        home = next((b for b in out if np.linalg.norm(b["_u"] - e["u"]) < distance), None)
        if home is not None:
            home["ends"] += 1
            continue
        out.append({"_u": np.asarray(e["u"], float), "phase": e["phase"], "J": e["J"],
                    "J_all": e["J_all"], "n_met": e["n_met"],
                    **{n: e[n] for n in names}, "ends": 1})
    for b in out:
        b.pop("_u")
        b["tie"] = bool(out and b is not out[0] and np.isfinite(out[0]["J"])
                        and b["J"] <= out[0]["J"] * (1.0 + tolerance))
    return out


def identify(form: Form, screen: int = 200, starts: int = 3, spread: float = 0.2,
             max_iterations: int = 20, fd_step: float = 0.01, seed: int = 1,
             tolerances=None, threads=None, reference: Reference = PAPER,
             table3: dict | None = None, polish: int = 6, polish_ftol: float = 1.0e-3,
             jitter: float = 0.0, jitter_seed: int = 0) -> FormResult:
    """Fit a form's free values to the published results.

    Parameters
    ----------
    form : Form
    screen : int
        Latin-hypercube points screened (each is thirteen runs).
    starts : int
        Refinements from the best screened points at least ``spread`` apart (plus
        one from the form's ``start``, if it has one).
    spread : float
        Smallest distance between starts in the unit cube.
    max_iterations : int
        Jacobian evaluations (least-squares iterations) per start.
    fd_step : float
        Forward-difference step in the unit cube.
    seed : int
        Seed of the screening design.
    tolerances : dict, optional
        Overrides of :data:`DEFAULT_TOLERANCES`.
    threads : int, optional
    reference : Reference
        The targets (the paper's by default).
    table3 : dict, optional
        The design of group C inside the fit (keywords of :func:`table3_evidence`), used
        when the form has a ``table3_weight``.
    polish : int
        Least-squares iterations of the final polish from the best end (0: none), at half
        the finite-difference step, until the relative change of ``J`` is below
        ``polish_ftol``.
    polish_ftol : float
        The polish's tolerance on ``J`` (relative).
    jitter : float
        Standard deviation of a seeded offset added to each refinement's start (unit
        cube; 0 for the study): the perturbed starts of the stability check
        (``bench/bench_machines.py --perturb``).
    jitter_seed : int
        The offsets' seed.

    Returns
    -------
    FormResult
        Its ``basins`` list the refinements' distinct ends (:func:`basins`).
    """
    ev = _Evaluator(form, tolerances, threads, reference, table3)
    d = len(form.free)
    U = latin_hypercube(screen, d, seed)
    J, _, _ = ev(U, "screening")
    log.info("form %s: screened %d points, best J %.4f", form.name, screen, float(J.min()))
    points = [form.free.unit_of(form.start)] if form.start else []
    for i in np.argsort(J, kind="stable"):
        if len(points) >= starts + bool(form.start) or J[i] >= FAILED_J:
            break
        if all(np.linalg.norm(U[i] - q) >= spread for q in points):
            points.append(U[i])
    if jitter > 0.0:
        rng = np.random.default_rng([seed, 7919, jitter_seed])
        points = [np.clip(q + rng.normal(0.0, jitter, d), 0.0, 1.0) for q in points]
    bar = Progress(len(points) * max_iterations + polish, f"identify {form.name}")
    ends = []
    for k, u0 in enumerate(points):
        bar.update(k * max_iterations)
        first = len(ev.records)
        u, Jk = _refine(ev, u0, max_iterations, fd_step, phase=f"refine {k + 1}", bar=bar)
        ends.append(_end(ev, first, f"refine {k + 1}"))
        log.info("form %s: refinement %d/%d ends at J %.4f", form.name, k + 1, len(points), Jk)
    if polish > 0 and np.isfinite(ev.best[0]):
        # the best end, polished at half the step to a stated tolerance on J
        first = len(ev.records)
        _refine(ev, ev.best[1], polish, fd_step / 2.0, phase="polish", bar=bar,
                ftol=polish_ftol)
        ends.append(_end(ev, first, "polish"))
    bar.update(len(points) * max_iterations + polish)
    bar.close()
    _, u_best, s_best, t_best, sec_best = ev.best
    values = form.free.values_of(u_best)
    hist = ev.history
    found = basins([e for e in ends if e is not None], form.free.names)
    ties = [b for b in found if b["tie"]]
    if ties:
        log.warning("form %s: %d other basin(s) within %.0f %% of the best J %.4f: %s", form.name,
                    len(ties), 100 * BASIN_TOLERANCE, found[0]["J"],
                    "; ".join(f"J {b['J']:.4f} ({b['phase']})" for b in ties))
    return FormResult(form, values, s_best, t_best, sec_best, hist, len(hist), found)


def _end(ev: _Evaluator, first: int, phase: str) -> dict | None:
    """The best of the evaluator's records from ``first`` on, as a refinement's end."""
    mine = ev.records[first:]
    if not mine:
        return None
    k = min(range(len(mine)), key=lambda i: (mine[i]["J"], i))
    r = mine[k]
    return {"phase": phase, "u": ev.units[first + k], "J": float(r["J"]),
            "J_all": float(r["J_all"]), "n_met": int(r["n_met"]),
            **{n: float(r[n]) for n in ev.form.free.names}}



def refine_more(form: Form, history: pd.DataFrame, n: int = 3, spread: float = 0.2,
                max_iterations: int = 12, fd_step: float = 0.01, tolerances=None,
                threads=None, reference: Reference = PAPER) -> pd.DataFrame:
    """Independent fits of a form: refinements from more of its screened points.

    The ``n`` best screened points (``phase == "screening"``) that lie at least
    ``spread`` (unit cube) from every refinement start already used and from
    each other are refined as in :func:`identify`, so that an ensemble can hold
    distinct admissible calibrations rather than near-copies of one.

    Returns
    -------
    DataFrame
        The new evaluations (``phase`` = ``ensemble refine <k>``).
    """
    ev = _Evaluator(form, tolerances, threads, reference)
    names = list(form.free.names)
    U = form.free.to_unit(history[names].to_numpy(dtype=float))
    phase = history["phase"].astype(str)
    used, seen = [], set()  # the starts of the refinements already made: each one's first row
    for i, ph in enumerate(phase):
        if ph.startswith("refine") and not ph.endswith("jacobian") and ph not in seen:
            seen.add(ph)
            used.append(U[i])
    scr = np.flatnonzero((phase == "screening").to_numpy())
    order = scr[np.argsort(history["J"].to_numpy()[scr], kind="stable")]
    k = 0
    for i in order:
        if k >= n or history["J"].iloc[i] >= FAILED_J:
            break
        if all(np.linalg.norm(U[i] - q) >= spread for q in used):
            used.append(U[i])
            k += 1
            _refine(ev, U[i], max_iterations, fd_step, phase=f"ensemble refine {k}")
    return ev.history




def tradeoff(form: Form, start: dict, parameter: str, values, max_iterations: int = 8,
             fd_step: float = 0.01, tolerances=None, threads=None,
             reference: Reference = PAPER, table3: dict | None = None) -> pd.DataFrame:
    """The trade-off between the 28 targets (group A) and Table 3 (group C) along one of the
    form's free values.

    ``parameter`` (e.g. ``I_max``, the depth of the integrator's wind-up before brake onset)
    is fixed at each of ``values`` in turn and the form's other free values are refitted to
    its objective (A, with the form's B weight), each fit starting from the previous one's
    best (the first from ``start``); group C is then computed at that point. Returns one row
    per value: ``parameter``, ``value``, ``J_A`` (the targets' mean ``z^2``), ``n_met``,
    ``meets_A``, the statements met, the fitted values, and group C (``gains_lambda``, the
    gains' share of ``lambda_max`` [%], and each column's Spearman).
    """
    from ..core.bounds import Bounds
    from .scoring import statements_summary, table3_evidence

    if parameter not in form.free.names:
        raise InputError(f"tradeoff: {parameter!r} is not a free value of form {form.name}; "
                         f"allowed: {', '.join(form.free.names)}")
    rest = {k: [lo, hi] for k, lo, hi in zip(form.free.names, form.free.low, form.free.high)
            if k != parameter}
    current = {k: float(start[k]) for k in rest}
    rows = []
    # the form's own fit first (its fitted value, nothing refitted), then the sweep
    for v in [float(start[parameter])] + [float(x) for x in values]:
        fv = Form(f"{form.name} {parameter}={v:g}", {**form.options, parameter: float(v)},
                  Bounds.from_dict(rest), form.targets, form.secondary_weight,
                  base=form.base)
        ev = _Evaluator(fv, tolerances, threads, reference)
        _refine(ev, fv.free.unit_of(current), 0 if not rows else max_iterations, fd_step,
                phase=f"tradeoff {parameter}={v:g}")
        _, u_best, s, _, sec = ev.best
        current = fv.free.values_of(u_best)
        b = statements_summary(sec)
        c = table3_evidence({**fv.fixed, **current}, threads=threads, reference=reference,
                            **(table3 or {}))
        rows.append({"parameter": parameter, "value": float(v), "fitted": not rows,
                     "J_A": s["J_all"],
                     "n_met": s["n_met"], "meets_A": s["meets"], "worst": s["worst"],
                     "B_statements": b["n_met"], "B_designs_feasible": b["designs_feasible"],
                     "gains_lambda": c["gains_lambda"], "min_spearman": c["min_spearman"],
                     **{f"spearman_{k}": x for k, x in c["spearman"].items()}, **current})
        log.info("tradeoff %s, %s = %g: J_A %.3f (%d met), gains' share of lambda_max "
                 "%.1f %%, min Spearman %.2f", form.name, parameter, v, s["J_all"],
                 s["n_met"], c["gains_lambda"], c["min_spearman"])
    return pd.DataFrame(rows)
