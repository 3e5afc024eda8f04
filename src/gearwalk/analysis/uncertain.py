"""Design under model uncertainty: the controller that holds whatever the unpublished values are.

The identification leaves an ensemble of admissible calibrations (model forms and values that
all reproduce the paper's 28 targets, :mod:`gearwalk.identification.ensemble`). An engineer
choosing gains for a real gear cannot know which member is the truth, so
:class:`UncertainProblem` evaluates every candidate design on every member x every operating
condition (runway x sink speed) in one batch:

- objectives: the worst case of ``lambda_max`` over members and conditions (``aggregate:
  worst``; or ``mean_std``: the mean plus ``k`` standard deviations), and the worst
  ``x_f`` over the members on the nominal condition;
- constraints: Eqs. 15-18 on every member at the nominal condition, each member against its
  own baseline (``g_<criterion>@<member>``); a candidate with any run not ``ok`` is
  infeasible.

:func:`optimise_uncertain` is the single-objective search (the feedforward + feedback case:
minimise the first objective subject to the constraints: a pattern search from the nominal
optimum, then Nelder-Mead, :func:`gearwalk.analysis.optimisation.optimise`); the two-objective front is
:func:`gearwalk.analysis.pareto.run_nsga2` on the same problem (checkpointed and resumable like the
nominal NSGA-II). :func:`designs_on_members` evaluates given designs (the nominal, the
runway-robust and the uncertainty-robust picks) on every member and condition.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..core.errors import InputError
from ..simulation import simulate_batch
from .optimisation import (
    PAPER_CONSTRAINTS,
    Variables,
    constraint_limit,
    pattern_searches,
    record,
)
from .robust import condition_name

__all__ = ["UncertainProblem", "designs_on_members", "optimise_uncertain", "member_baselines",
           "price_table"]

log = logging.getLogger(__name__)

CRIT = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf", "A_lambda_max", "A_Mb_max")


def _runs(designs, members, conditions, t_max):
    return [{**m["model"], **d, "runway": rw, "sink_speed": float(v),
             **({"t_max": t_max} if t_max else {})}
            for d in designs for m in members for rw, v in conditions]


def designs_on_members(designs: list, members: list, conditions, settings=None, threads=None,
                       t_max: float | None = None) -> pd.DataFrame:
    """Every design on every member and condition, one batch; long form.

    Parameters
    ----------
    designs : list of dict
        Variable values per design (``{}``: the member's own baseline).
    members : list of dict
        ``member`` (a label) and ``model`` (overrides over the package base).
    conditions : sequence of (runway, sink_speed)

    Returns
    -------
    DataFrame
        ``design member runway sink_speed condition`` (index of the design in ``designs``),
        the criteria and ``status``.
    """
    df = simulate_batch(_runs(designs, members, conditions, t_max), settings=settings,
                        threads=threads, model=None, with_inputs=False)
    keys = [(i, m["member"], rw, float(v)) for i in range(len(designs)) for m in members
            for rw, v in conditions]
    lab = pd.DataFrame(keys, columns=["design", "member", "runway", "sink_speed"])
    lab["condition"] = [condition_name(rw, v) for _, _, rw, v in keys]
    return pd.concat([lab, df], axis=1)


def member_baselines(members, conditions, settings=None, threads=None, t_max=None):
    """Each member's own baseline on every condition (long form, :func:`designs_on_members`)."""
    return designs_on_members([{}], members, conditions, settings, threads, t_max)


@dataclass
class UncertainProblem(Variables):
    """The problem over members x conditions (see the module docstring).

    Attributes
    ----------
    variables : dict
        ``{name: [low, high]}``.
    members : list of dict
        ``member``, ``model``.
    conditions : list of (runway, sink_speed)
    nominal : (runway, sink_speed)
    baselines : DataFrame
        :func:`member_baselines`.
    constraints : tuple
        On every member at the nominal condition (Eqs. 15-18), ``{criterion, max, of}``
        against the member's own baseline there.
    aggregate : {'worst', 'mean_std'}
    k : float
        The multiple of the standard deviation for ``mean_std``.
    """

    variables: dict
    members: list
    conditions: list
    nominal: tuple
    baselines: pd.DataFrame
    constraints: tuple = PAPER_CONSTRAINTS
    aggregate: str = "worst"
    k: float = 2.0
    settings: dict | None = None
    threads: int | None = None
    t_max: float | None = None
    penalty: float = 10.0
    records: list = field(default_factory=list)

    objectives = ("lambda_objective", "worst_x_f_nominal")
    objective = "lambda_objective"

    def __post_init__(self):
        if self.aggregate not in ("worst", "mean_std"):
            raise InputError(f"uncertain setting 'aggregate': value {self.aggregate!r} is not "
                             "allowed; allowed: 'worst', 'mean_std'")
        nom = self.baselines[self.baselines["condition"] == condition_name(*self.nominal)]
        self.member_refs = {r["member"]: {f"{c}0": float(r[c]) for c in CRIT}
                            for _, r in nom.iterrows()}
        self.references = {"lambda_max0": float(self.baselines["lambda_max"].max()),
                           "x_f0": float(nom["x_f"].max())}

    @property
    def objective_scale(self) -> tuple:
        return (self.references["lambda_max0"], self.references["x_f0"])

    @property
    def base(self) -> dict:
        """The members' models (what a checkpoint is stamped with)."""
        return {m["member"]: m["model"] for m in self.members}

    @property
    def constraint_names(self) -> list:
        return [f"g_{c['criterion']}@{m['member']}" for m in self.members
                for c in self.constraints]

    def member_constraints(self, d: pd.DataFrame) -> list:
        """The normalised constraints (:attr:`constraint_names`' order) of one design's runs
        (its rows of :func:`designs_on_members`); all ``inf`` if any run is not ``ok``."""
        if not (d["status"] == "ok").all():
            return [np.inf] * len(self.constraint_names)
        n = d[d["condition"] == condition_name(*self.nominal)].set_index("member")
        return [float(n.loc[m["member"], c["criterion"]])
                / constraint_limit(c, self.member_refs[m["member"]]) - 1.0
                for m in self.members for c in self.constraints]

    def evaluate(self, U, stage: str) -> pd.DataFrame:
        """Simulate unit-cube points on every member and condition and record them."""
        X = self.to_physical(np.atleast_2d(U))
        designs = [dict(zip(self.names, map(float, x))) for x in X]
        long = designs_on_members(designs, self.members, self.conditions, self.settings,
                                  self.threads, self.t_max)
        nom = condition_name(*self.nominal)
        rows, G = [], []
        for i in range(len(designs)):
            d = long[long["design"] == i]
            lam = d["lambda_max"].to_numpy(dtype=float)
            n = d[d["condition"] == nom]
            row = {"worst_lambda_max": float(np.max(lam)), "mean_lambda_max": float(np.mean(lam)),
                   "std_lambda_max": float(np.std(lam)),
                   "worst_x_f_nominal": float(n["x_f"].max()),
                   "n_ok": int((d["status"] == "ok").sum())}
            row["lambda_objective"] = (row["worst_lambda_max"] if self.aggregate == "worst" else
                                       row["mean_lambda_max"] + self.k * row["std_lambda_max"])
            for _, r in d.iterrows():
                row[f"lambda_max@{r['member']}@{r['condition']}"] = float(r["lambda_max"])
                row[f"x_f@{r['member']}@{r['condition']}"] = float(r["x_f"])
            G.append(self.member_constraints(d))
            rows.append(row)
        wide = pd.DataFrame(rows)
        objective = wide["lambda_objective"].to_numpy() / self.references["lambda_max0"]
        status = np.where(wide["n_ok"] == len(self.members) * len(self.conditions), "ok",
                          "failed")
        return record(self, X, wide, np.array(G, dtype=float), objective, stage, status=status)


def optimise_uncertain(problem: UncertainProblem, start: dict, pattern: dict,
                       nelder_mead: dict | None = None, starts: int = 1, screen: int = 0,
                       seed: int = 0) -> dict:
    """The single-objective uncertainty-robust design: pattern searches from ``start`` and
    ``starts - 1`` screened, spread-out points (:func:`gearwalk.analysis.optimisation.optimise`'s
    rule), then Nelder-Mead from the best; the feasible evaluation with the lowest objective
    (else the lowest penalised). Returns ``variables``, ``feasible``, ``worst_lambda_max``,
    ``worst_x_f_nominal`` and the ``evaluations``."""
    from .optimisation import nelder_mead_search, start_points

    best_ps = None
    points = start_points(problem, start, starts, seed, screen)
    for u, F, step in pattern_searches(problem, points, **pattern,
                                       label=f"uncertain pattern searches ({len(points)})"):
        if best_ps is None or F < best_ps[1]:
            best_ps = (u, F, step)
    u, F, step = best_ps
    if nelder_mead and nelder_mead.get("max_evaluations", 0) > 0:
        nelder_mead_search(problem, u, step, nelder_mead)
    hist = pd.concat(problem.records, ignore_index=True)
    feas = hist[hist["feasible"]]
    best = (feas.loc[feas["lambda_objective"].idxmin()] if len(feas)
            else hist.loc[hist["penalised"].idxmin()])
    return {"variables": {k: float(best[k]) for k in problem.names}, "feasible": bool(len(feas)),
            "worst_lambda_max": float(best["worst_lambda_max"]),
            "lambda_objective": float(best["lambda_objective"]),
            "worst_x_f_nominal": float(best["worst_x_f_nominal"]),
            "evaluations": int(len(hist))}


def price_table(long: pd.DataFrame, names: dict, study_member: str, nominal: str) -> pd.DataFrame:
    """Per design: the worst case over members x conditions, the spread over members, and the
    values on the study's own model at the nominal condition (the price of robustness)."""
    rows = []
    for i, name in names.items():
        d = long[long["design"] == i]
        own = d[(d["member"] == study_member) & (d["condition"] == nominal)]
        rows.append({"design": name,
                     "worst_lambda_max": float(d["lambda_max"].max()),
                     "mean_lambda_max": float(d["lambda_max"].mean()),
                     "spread_lambda_max": float(d["lambda_max"].max() - d["lambda_max"].min()),
                     "worst_x_f_nominal": float(d[d["condition"] == nominal]["x_f"].max()),
                     "lambda_max_study_nominal": float(own["lambda_max"].iloc[0]),
                     "x_f_study_nominal": float(own["x_f"].iloc[0]),
                     "all_ok": bool((d["status"] == "ok").all())})
    return pd.DataFrame(rows)
