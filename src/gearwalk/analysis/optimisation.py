"""Single-objective optimisation of Section 5.1 (pattern search, then Nelder-Mead).

Problem (Section 3.3): minimise ``lambda_max`` subject to Eqs. 15-18, written
as normalised constraints ``g <= 0``::

    g_x_f         = x_f / x_f0 - 1                         (15)
    g_A_lambda    = A_lambda / (A_lambda_max0 / 2) - 1     (16)
    g_A_lambda_hf = A_lambda_hf / (A_lambda_max0 / 10) - 1 (17)
    g_A_Mb_hf     = A_Mb_hf / (A_Mb_max0 / 10) - 1         (18)

A case may minimise any criterion instead (``objective``) and replace the
constraints: each is ``{criterion, max, of}`` (``criterion <= max * of0``,
``of0`` the baseline's value of the criterion ``of``) or ``{criterion, max}``
(an absolute limit); :data:`PAPER_CONSTRAINTS` are Eqs. 15-18.

A run that does not end ``ok`` (diverged, or never stopped) is infeasible with
``g = +inf``. Search: variables scaled to [0, 1] over their bounds; an exact
penalty ``F = objective / objective0 + rho * sum(max(0, g_i))`` (``rho`` =
``penalty``, default 10) and ``F = 1e3`` for a failed run. The penalty is exact:
for ``rho`` above the Lagrange multipliers a constrained minimum is a minimum
of ``F``. Stage 1 is a generalised pattern search in MATLAB's style: poll the
2n points ``u +- step e_i`` (evaluated together, in one batch on all cores),
move to the best improving one and double the step, otherwise halve it; stop
below ``min_step`` or at the budget. Stage 2 is scipy's Nelder-Mead (bounded)
from the pattern-search result. The reported optimum is the feasible
evaluation with the lowest objective over both stages.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..core.bounds import Bounds
from ..core.determinism import stable_ties
from ..core.errors import InputError
from ..core.progress import Progress
from ..definitions.criteria import CRITERIA
from ..definitions.paper import OPTIMA, PAPER, Reference
from ..io import read_json, write_json
from ..simulation import batch_columns
from .sampling import latin_hypercube

log = logging.getLogger(__name__)

__all__ = ["Problem", "references_from", "evaluate", "pattern_search", "pattern_searches",
           "optimise", "OptimisationResult", "read_optimum", "CONSTRAINTS", "PAPER_CONSTRAINTS",
           "start_values", "problem_from_case", "constraint_limit", "record", "optimum_flags",
           "start_points", "nelder_mead_search", "best_result"]

# Eqs. 15-18: criterion <= max * (the baseline's value of `of`)
PAPER_CONSTRAINTS = (
    {"criterion": "x_f", "max": 1.0, "of": "x_f"},
    {"criterion": "A_lambda", "max": 0.5, "of": "A_lambda_max"},
    {"criterion": "A_lambda_hf", "max": 0.1, "of": "A_lambda_max"},
    {"criterion": "A_Mb_hf", "max": 0.1, "of": "A_Mb_max"},
)
CONSTRAINTS = tuple(f"g_{c['criterion']}" for c in PAPER_CONSTRAINTS)
FAILED = 1.0e3


def references_from(source: str, baseline: dict, reference: Reference = PAPER) -> dict:
    """Constraint references: ``self`` (our baseline's criteria) or ``paper``.

    Parameters
    ----------
    source : {'self', 'paper'}
        Where the references come from.
    baseline : dict
        Our baseline's criteria (``x_f``, ``A_lambda_max``, ``A_Mb_max``,
        ``lambda_max``).

    Returns
    -------
    dict
        ``<criterion>0`` for every numeric criterion of the baseline (``x_f0``,
        ``lambda_max0``, ``A_lambda_max0``, ...), with ``x_f0``,
        ``A_lambda_max0`` and ``A_Mb_max0`` the paper's for ``paper``; and ``source``.
    """
    if source not in ("self", "paper"):
        raise InputError(f"optimisation setting 'references': value {source!r} is not allowed; "
                         "allowed: 'self', 'paper'")
    ref = {f"{k}0": float(v) for k, v in baseline.items() if k in CRITERIA}
    if source == "paper":
        ref.update(reference.references)
    ref["source"] = source
    return ref


class Variables:
    """Decision variables ``variables = {name: [low, high]}`` and their unit-cube mapping
    (shared by :class:`Problem` and :class:`gearwalk.analysis.robust.RobustProblem`)."""

    variables: dict

    @property
    def bounds(self) -> Bounds:
        return Bounds.from_dict(self.variables)

    @property
    def names(self):
        return list(self.variables)

    def to_physical(self, U):
        return self.bounds.from_unit(U)

    def to_unit(self, x: dict):
        return self.bounds.unit_of(x)


@dataclass
class Problem(Variables):
    """Variables with bounds, the baseline model, references and criteria settings."""

    variables: dict
    base: dict
    references: dict
    settings: dict | None = None
    threads: int | None = None
    penalty: float = 10.0
    records: list = field(default_factory=list)
    objective: str = "lambda_max"
    constraints: tuple = PAPER_CONSTRAINTS

    @property
    def constraint_names(self) -> list:
        return [f"g_{c['criterion']}" for c in self.constraints]

    # NSGA-II's view (gearwalk.analysis.pareto): Eq. 19's objectives, scaled by the baseline's
    objectives = ("x_f", "lambda_max")

    @property
    def objective_scale(self) -> tuple:
        return tuple(self.references[f"{o}0"] for o in self.objectives)

    def evaluate(self, U, stage: str) -> pd.DataFrame:
        """Simulate unit-cube points and record them (:func:`evaluate`)."""
        return evaluate(self, U, stage)


def problem_from_case(case: dict, model: dict, references: dict, settings=None,
                      threads=None, penalty: float = 10.0) -> Problem:
    """A :class:`Problem` from a config case (``variables``, ``objective``, ``constraints``)."""
    return Problem(case["variables"], model, references, settings, threads=threads,
                   penalty=penalty, objective=case.get("objective", "lambda_max"),
                   constraints=tuple(case.get("constraints") or PAPER_CONSTRAINTS))


def start_values(case: dict, model: dict) -> dict:
    """Start point of a case: its ``start`` values, else the baseline model's.

    Parameters
    ----------
    case : dict
        ``{"variables": {name: [low, high]}, "start": {name: value}}``.
    model : dict
        The resolved baseline parameter set.

    Raises
    ------
    ValueError
        When a variable has neither a start value nor a baseline value (``b``
        of a step-target baseline).
    """
    start = {}
    for k in case["variables"]:
        v = (case.get("start") or {}).get(k, model[k])
        if v is None:
            raise InputError(f"start.{k}: the baseline has no value; give a start value")
        start[k] = float(v)
    return start


def constraint_limit(c: dict, ref: dict) -> float:
    """The limit of one constraint: ``max * ref[of + "0"]``, or ``max`` when absolute."""
    return c["max"] * ref[f"{c['of']}0"] if c.get("of") else float(c["max"])


def constraint_values(df, ref: dict, constraints=PAPER_CONSTRAINTS) -> np.ndarray:
    """Normalised constraints ``g = value / limit - 1`` (n x m); ``+inf`` for failed runs
    and where it is not defined. ``df``: a DataFrame or a ``{column: array}`` mapping."""
    status = np.asarray(df["status"])
    G = np.empty((len(status), len(constraints)))
    with np.errstate(divide="ignore", invalid="ignore"):  # a limit of 0: handled below
        for i, c in enumerate(constraints):
            G[:, i] = (np.asarray(df[c["criterion"]], dtype=float) / constraint_limit(c, ref)
                       - 1.0)
    G[status != "ok"] = np.inf
    G[np.isnan(G)] = np.inf  # 0 / 0 (a limit of 0): not met
    return G


def evaluate(problem: Problem, U, stage: str) -> pd.DataFrame:
    """Simulate unit-cube points ``U`` and record them (variables, criteria, g, F)."""
    return evaluate_arrays(problem, U, stage)[0]


def evaluate_arrays(problem: Problem, U, stage: str) -> tuple:
    """:func:`evaluate`, with the arrays it computed: ``(record, objective, G)``, the
    objective over its baseline value and the normalised constraints (what a one-run step
    of a search needs, without reading them back from the record)."""
    X = problem.to_physical(U)
    over = [dict(zip(problem.names, map(float, x))) for x in X]
    cols = batch_columns(over, base=problem.base, settings=problem.settings, model=None,
                         threads=problem.threads)
    G = constraint_values(cols, problem.references, problem.constraints)
    objective = cols[problem.objective] / problem.references[f"{problem.objective}0"]
    return record(problem, X, cols, G, objective, stage), objective, G


def _evaluations_so_far(problem) -> int:
    """``sum(len(r) for r in problem.records)``, counted on from the last call (the sum over
    hundreds of one-run records cost more than a run)."""
    k, total = getattr(problem, "_counted", (0, 0))
    if k > len(problem.records):  # the records were cleared (a restarted NSGA-II)
        k, total = 0, 0
    total += sum(len(r) for r in problem.records[k:])
    problem._counted = (len(problem.records), total)
    return total


def record(problem, X, table, G: np.ndarray, objective: np.ndarray, stage: str,
           status=None) -> pd.DataFrame:
    """Record evaluations in ``problem.records`` and return them.

    The record holds the variables ``X``, the columns of ``table``, the normalised
    constraints ``G`` (one column per ``problem.constraint_names``), ``feasible``
    (every ``g <= 0``), ``status`` when given, ``penalised`` (the exact penalty
    ``F = objective + penalty * sum(max(0, g))``; :data:`FAILED` when not finite),
    ``stage`` and ``evaluation`` (numbered on from the records so far).
    """
    viol = np.maximum(G, 0.0).sum(axis=1)
    F = objective + problem.penalty * viol
    F[~np.isfinite(F)] = FAILED
    n = len(X)
    # one constructor call (column by column insertion was a third of a small batch's time)
    cols = {name: X[:, i] for i, name in enumerate(problem.names)}
    if isinstance(table, pd.DataFrame):
        cols.update({c: table[c].to_numpy() for c in table.columns})
    else:  # a {column: array} mapping (batch_columns)
        cols.update(table)
    for i, c in enumerate(problem.constraint_names):
        cols[c] = G[:, i]
    cols["feasible"] = np.all(G <= 0.0, axis=1)
    if status is not None:
        cols["status"] = np.asarray(status)
    cols["penalised"] = F
    cols["stage"] = np.full(n, stage, dtype=object)
    cols["evaluation"] = np.arange(n) + _evaluations_so_far(problem)
    rec = pd.DataFrame(cols)
    problem.records.append(rec)
    return rec


def pattern_search(problem: Problem, u0, initial_step=0.125, min_step=1.0e-3,
                   max_evaluations=400, label="pattern search"):
    """Generalised pattern search with a complete, batched 2n-point poll.

    Returns
    -------
    u, F, step : ndarray, float, float
        Best point (unit cube), its penalised objective, and the final step.
    """
    return pattern_searches(problem, [u0], initial_step, min_step, max_evaluations, label)[0]


def pattern_searches(problem: Problem, starts, initial_step=0.125, min_step=1.0e-3,
                     max_evaluations=400, label="pattern search"):
    """Independent pattern searches (:func:`pattern_search`) from several starts, in lockstep.

    Each search takes the path it would take alone (its own step, budget and moves); their
    polls of one iteration are simulated together in one batch, so a multi-start search keeps
    both threads busy (one search's 2n-point poll is a batch of 6-10 runs, too few for two
    threads with runs of unequal length) and pays the per-batch overhead once per iteration.

    Returns
    -------
    list of (u, F, step)
        Per start, as :func:`pattern_search`.
    """
    U = np.clip(np.atleast_2d(np.asarray(starts, dtype=float)), 0.0, 1.0)
    n_s, n = U.shape
    F0 = problem.evaluate(U, "pattern_search")["penalised"].to_numpy()
    state = [{"u": U[k].copy(), "F": float(F0[k]), "evals": 1, "step": float(initial_step),
              "it": 0} for k in range(n_s)]
    bar = Progress(n_s * max_evaluations, label)
    while True:
        polls = []  # (search, its poll points)
        for k, st in enumerate(state):
            # polls without a point inside the box halve the step without simulating
            while st["step"] >= min_step and st["evals"] < max_evaluations:
                st["it"] += 1
                poll = []
                for i in range(n):
                    for sgn in (1.0, -1.0):
                        v = st["u"].copy()
                        v[i] = np.clip(v[i] + sgn * st["step"], 0.0, 1.0)
                        if v[i] != st["u"][i]:
                            poll.append(v)
                if poll:
                    polls.append((k, np.array(poll[: max(1, max_evaluations - st["evals"])])))
                    break
                st["step"] *= 0.5
        if not polls:
            break
        Fall = problem.evaluate(np.vstack([p for _, p in polls]),
                                "pattern_search")["penalised"].to_numpy()
        at = 0
        for k, poll in polls:
            st = state[k]
            Fp = Fall[at:at + len(poll)]
            at += len(poll)
            st["evals"] += len(poll)
            j = int(np.argmin(Fp))
            if Fp[j] < st["F"] - 1.0e-12:
                st["u"], st["F"] = poll[j], float(Fp[j])
                st["step"] = min(2.0 * st["step"], 0.5)
            else:
                st["step"] *= 0.5
            if st["it"] % 5 == 0:
                log.info("pattern search %d: iteration %d, %d evaluations, step %.4g, F %.5f",
                         k + 1, st["it"], st["evals"], st["step"], st["F"])
        bar.update(sum(st["evals"] for st in state))
    bar.close()
    return [(st["u"], st["F"], st["step"]) for st in state]


@dataclass
class OptimisationResult:
    """Outcome of :func:`optimise`.

    Attributes
    ----------
    variables : dict
        Optimal variable values (physical units).
    criteria : dict
        Criteria at the optimum, with ``status``.
    feasible : bool
        Whether the optimum satisfies Eqs. 15-18.
    references : dict
        Constraint references used (with ``lambda_max0``).
    history : DataFrame
        Every evaluation, with its ``stage`` (empty when read back from JSON).
    starts : list of dict
        The pattern-search start points (physical values).
    case : str
        The case's name.
    baseline : dict
        The baseline's ``x_f`` and ``lambda_max``.
    objective : str
        The criterion minimised.
    bounds : dict
        The variables' ranges ``{name: [low, high]}`` searched.
    """

    variables: dict
    criteria: dict
    feasible: bool
    references: dict
    history: pd.DataFrame = field(repr=False, default_factory=pd.DataFrame)
    starts: list = field(default_factory=list)
    case: str = ""
    baseline: dict = field(default_factory=dict)
    objective: str = "lambda_max"
    evaluations: int = 0
    bounds: dict = field(default_factory=dict)

    @property
    def flags(self) -> list[str]:
        """What an engineer should look at before using the optimum (:func:`optimum_flags`)."""
        return optimum_flags(self.variables, self.bounds, self.criteria)

    @property
    def improvement(self) -> float:
        """Reduction of the objective against the baseline's [%]."""
        o = self.objective
        return 100.0 * (1.0 - self.criteria[o] / self.references[f"{o}0"])

    def to_dict(self) -> dict:
        """The ``optimum.json`` record (everything but the history)."""
        return {"case": self.case, "objective": self.objective, "variables": self.variables,
                "criteria": self.criteria, "feasible": self.feasible,
                "references": self.references,
                "start": self.starts[0] if self.starts else {}, "starts": self.starts,
                "improvement_pct": self.improvement,
                "lambda_improvement_pct": (100.0 * (1.0 - self.criteria["lambda_max"]
                                                    / self.references["lambda_max0"])),
                "evaluations": len(self.history) or self.evaluations,
                "baseline": self.baseline, "bounds": self.bounds, "flags": self.flags,
                "paper": OPTIMA.get(self.case)}  # the paper's numbers

    @classmethod
    def from_dict(cls, d: dict) -> "OptimisationResult":
        return cls(d["variables"], d["criteria"], d["feasible"], d["references"],
                   pd.DataFrame(), d.get("starts", []), d.get("case", ""), d.get("baseline", {}),
                   d.get("objective", "lambda_max"), d.get("evaluations", 0),
                   d.get("bounds", {}))

    def write(self, path) -> None:
        """Write ``optimum.json``."""
        write_json(self.to_dict(), path)


# a slip this close to 1 is a wheel locked for part of the stop, which anti-skid exists to avoid
LOCKED_SIGMA = 0.99


def optimum_flags(variables: dict, bounds: dict, criteria: dict, rel: float = 1.0e-3) -> list[str]:
    """Warnings about an optimum: variables on a bound of their range (within ``rel`` of its
    width: the optimum may lie outside) and a locked wheel (``sigma_max >= LOCKED_SIGMA``).

    >>> optimum_flags({"K_p": 2000.0, "K_D": 3.0}, {"K_p": [10, 2000], "K_D": [0, 30]},
    ...               {"sigma_max": 0.999})
    ['K_p on its upper bound (2000)', 'wheel locked: sigma_max 0.999']
    """
    def num(v):
        return f"{v:.0f}" if abs(v) >= 1.0e4 else f"{v:g}"

    out = []
    for k, v in variables.items():
        if k not in bounds:
            continue
        lo, hi = bounds[k]
        tol = rel * (hi - lo)
        if v <= lo + tol:
            out.append(f"{k} on its lower bound ({num(lo)})")
        elif v >= hi - tol:
            out.append(f"{k} on its upper bound ({num(hi)})")
    sig = criteria.get("sigma_max")
    if sig is not None and sig >= LOCKED_SIGMA:
        out.append(f"wheel locked: sigma_max {sig:.3f}")
    return out


def read_optimum(path) -> OptimisationResult:
    """Read an :class:`OptimisationResult` written by :meth:`OptimisationResult.write`."""
    return OptimisationResult.from_dict(read_json(path))


def start_points(problem: Problem, start: dict, starts: int, seed: int, screen: int) -> list:
    """The unit-cube starts of a multi-start search: the given ``start`` and ``starts - 1``
    more, the best points of a seeded screening LHS of ``screen`` points (each at least 0.25
    from the others in the unit cube); with ``screen = 0``, LHS points themselves."""
    points = [problem.to_unit(start)]
    if starts <= 1:
        return points
    d = len(points[0])
    if screen <= 0:
        return points + list(latin_hypercube(starts - 1, d, seed))
    U = latin_hypercube(screen, d, seed)
    F = problem.evaluate(U, "screening")["penalised"].to_numpy()
    # best first, but at least 0.25 (unit cube) from every start already taken
    for i in np.argsort(F, kind="stable"):
        if len(points) >= starts:
            break
        if all(np.linalg.norm(U[i] - q) >= 0.25 for q in points):
            points.append(U[i])
    log.info("screening: %d points, best F %.5f", screen, float(F.min()))
    return points


@stable_ties()  # ties sorted by their index, on every CPU (gearwalk.core.determinism)
def nelder_mead_search(problem: Problem, u, step: float, nm: dict) -> None:
    """Bounded Nelder-Mead (scipy's) on ``problem`` from the unit point ``u``, with a simplex
    of twice ``step`` (the pattern search's final step, at least 0.02); ``nm`` holds
    ``max_evaluations``, ``xatol`` and ``fatol``. Its evaluations are recorded in the
    problem's history."""
    from scipy.optimize import minimize  # scipy where used: see gearwalk.identification.scoring

    size = max(2.0 * step, 0.02)
    simplex = np.vstack([u] + [np.clip(u + size * e, 0, 1) if u[i] + size <= 1 else
                               np.clip(u - size * e, 0, 1)
                               for i, e in enumerate(np.eye(len(u)))])

    def fun(v):
        return float(problem.evaluate(v[None, :], "nelder_mead")["penalised"].iloc[0])

    minimize(fun, u, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(u),
             options={"maxfev": int(nm["max_evaluations"]), "xatol": nm["xatol"],
                      "fatol": nm["fatol"], "initial_simplex": simplex})


def best_result(problem: Problem, points) -> OptimisationResult:
    """The search's result from the problem's history: the feasible evaluation with the
    lowest objective (else the lowest penalised F), with its criteria and variables;
    ``points`` are the starts it searched from."""
    hist = pd.concat(problem.records, ignore_index=True)
    feas = hist[hist["feasible"]]
    best = (feas.loc[feas[problem.objective].idxmin()] if len(feas)
            else hist.loc[hist["penalised"].idxmin()])
    variables = {n: float(best[n]) for n in problem.names}
    crit = {k: float(best[k]) for k in CRITERIA}
    crit["status"] = best["status"]
    log.info("optimum: %s, lambda_max %.5f, x_f %.2f, feasible %s (%d evaluations)",
             variables, crit["lambda_max"], crit["x_f"], bool(len(feas)), len(hist))
    start_points = [dict(zip(problem.names, map(float, x)))
                    for x in problem.to_physical(np.array(points))]
    return OptimisationResult(variables, crit, bool(len(feas)), dict(problem.references), hist,
                              start_points, objective=problem.objective,
                              bounds={k: [float(lo), float(hi)]
                                      for k, (lo, hi) in problem.variables.items()})


def optimise(problem: Problem, start: dict, pattern: dict | None = None,
             nelder_mead: dict | None = None, starts: int = 1, seed: int = 0,
             screen: int = 0) -> OptimisationResult:
    """Pattern search then Nelder-Mead from ``start`` (physical values).

    With ``starts > 1`` the pattern search also runs from ``starts - 1`` more
    points (beyond the paper, which started once, from the baseline: the
    problem is multimodal and its constraints are noisy): the best (lowest
    penalised objective) of ``screen`` seeded Latin-hypercube points evaluated
    in one batch, each at least 0.25 (unit cube) from the starts already taken,
    or, with ``screen = 0``, LHS points themselves. Nelder-Mead
    refines the best pattern-search result.

    Parameters
    ----------
    problem : Problem
        Variables, baseline and references.
    start : dict
        Start values of every variable.
    pattern : dict, optional
        ``initial_step``, ``min_step``, ``max_evaluations`` of the pattern search.
    nelder_mead : dict, optional
        ``max_evaluations``, ``xatol``, ``fatol`` of Nelder-Mead.
    starts : int
        Pattern-search starts: the given one plus ``starts - 1`` others.
    seed : int
        Seed of the screening design (or of the extra starts).
    screen : int
        Size of the screening design the extra starts are chosen from (0: none).

    Returns
    -------
    OptimisationResult
    """
    pattern = {"initial_step": 0.125, "min_step": 1.0e-3, "max_evaluations": 400,
               **(pattern or {})}
    nm = {"max_evaluations": 200, "xatol": 1.0e-3, "fatol": 1.0e-5, **(nelder_mead or {})}
    points = start_points(problem, start, starts, seed, screen)
    best_ps = None
    found = pattern_searches(problem, points, **pattern,
                             label=f"pattern searches ({len(points)} starts)")
    for k, (u, F, step) in enumerate(found):
        log.info("pattern search %d/%d done: F %.5f, step %.4g", k + 1, len(points), F, step)
        if best_ps is None or F < best_ps[1]:
            best_ps = (u, F, step)
    log.info("pattern searches: %d evaluations", sum(len(r) for r in problem.records))
    u, F, step = best_ps
    if nm["max_evaluations"] > 0:
        nelder_mead_search(problem, u, step, nm)
    return best_result(problem, points)
