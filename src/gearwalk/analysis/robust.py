"""Robust design: the controller optimised across runways and sink speeds (issue 13).

The paper optimises on the dry runway at one sink speed and checks robustness
afterwards (Section 5.1.5). :class:`RobustProblem` evaluates every candidate on
every condition of the robustness grid (runways x sink speeds) in one batch:

- objectives: the worst-case ``lambda_max`` over the conditions, and ``x_f`` on
  the nominal condition (the baseline's runway and sink speed);
- constraints: on every condition ``x_f <= x_f_factor * x_f`` of the baseline on
  that condition (``g_x_f@<condition>``), and Eqs. 16-18 on the nominal
  condition against the baseline's references;
- a candidate with any condition not ``ok`` is infeasible.

:func:`gearwalk.analysis.pareto.run_nsga2` runs it (checkpointed and resumable like
the nominal NSGA-II). :func:`on_conditions` evaluates given designs (the
nominal front, the picks) on all conditions for comparison.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..simulation import simulate_batch
from .optimisation import Variables, constraint_limit, record
from .pareto import NSGA2_CONSTRAINTS

__all__ = ["RobustProblem", "condition_name", "on_conditions", "picks_table", "CRITERIA_WIDE"]

log = logging.getLogger(__name__)

CRITERIA_WIDE = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf", "t_stop")


def condition_name(runway: str, sink_speed: float) -> str:
    """``dry/0.5``: the column suffix of a condition (``lambda_max@dry/0.5``)."""
    return f"{runway}/{float(sink_speed):g}"


def on_conditions(designs: list, conditions, model: dict, settings=None, threads=None,
                  t_max: float | None = None) -> pd.DataFrame:
    """Every design on every condition, one batch; wide: ``<criterion>@<condition>``.

    Parameters
    ----------
    designs : list of dict
        Variable values per design.
    conditions : sequence of (runway, sink_speed)
    model : dict
        The baseline model.

    Returns
    -------
    DataFrame
        One row per design: the criteria of :data:`CRITERIA_WIDE` and ``status``
        per condition, ``n_ok`` and ``worst_lambda_max``.
    """
    base = {**model, **({"t_max": t_max} if t_max else {})}
    if not designs:
        cols = [f"{c}@{condition_name(rw, v)}" for rw, v in conditions
                for c in (*CRITERIA_WIDE, "status")]
        return pd.DataFrame(columns=[*cols, "n_ok", "worst_lambda_max"])
    runs = [{**d, "runway": rw, "sink_speed": float(v)} for d in designs for rw, v in conditions]
    df = simulate_batch(runs, base=base, settings=settings, threads=threads, model=None, with_inputs=False)
    k = len(conditions)
    rows = []
    for i in range(len(designs)):
        block = df.iloc[i * k:(i + 1) * k].reset_index(drop=True)
        row = {}
        for j, (rw, v) in enumerate(conditions):
            name = condition_name(rw, v)
            for c in CRITERIA_WIDE:
                row[f"{c}@{name}"] = float(block.at[j, c])
            row[f"status@{name}"] = block.at[j, "status"]
        row["n_ok"] = int((block["status"] == "ok").sum())
        row["worst_lambda_max"] = float(block["lambda_max"].max())
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass
class RobustProblem(Variables):
    """NSGA-II's problem over all conditions (see the module docstring).

    Attributes
    ----------
    variables : dict
        ``{name: [low, high]}``.
    base : dict
        The baseline model.
    conditions : list of (runway, sink_speed)
        The grid; ``nominal`` is one of them.
    nominal : (runway, sink_speed)
    baseline : DataFrame
        :func:`on_conditions` of the baseline (one row).
    references : dict
        The nominal baseline's ``<criterion>0`` (:func:`gearwalk.analysis.optimisation.references_from`).
    x_f_factor : float
        ``x_f <= x_f_factor * baseline x_f`` on every condition.
    nominal_constraints : tuple
        Constraints on the nominal condition (Eqs. 16-18).
    """

    variables: dict
    base: dict
    conditions: list
    nominal: tuple
    baseline: pd.DataFrame
    references: dict
    x_f_factor: float = 1.0
    nominal_constraints: tuple = NSGA2_CONSTRAINTS
    settings: dict | None = None
    threads: int | None = None
    t_max: float | None = None
    penalty: float = 10.0
    records: list = field(default_factory=list)

    objectives = ("worst_lambda_max", "x_f_nominal")

    @property
    def objective_scale(self) -> tuple:
        return (float(self.baseline["worst_lambda_max"].iloc[0]),
                float(self.baseline[f"x_f@{condition_name(*self.nominal)}"].iloc[0]))

    @property
    def constraint_names(self) -> list:
        return ([f"g_x_f@{condition_name(rw, v)}" for rw, v in self.conditions]
                + [f"g_{c['criterion']}" for c in self.nominal_constraints])

    def evaluate(self, U, stage: str) -> pd.DataFrame:
        """Simulate unit-cube points on every condition and record them."""
        X = self.to_physical(U)
        designs = [dict(zip(self.names, map(float, x))) for x in X]
        wide = on_conditions(designs, self.conditions, self.base, self.settings, self.threads,
                             self.t_max)
        nom = condition_name(*self.nominal)
        wide["x_f_nominal"] = wide[f"x_f@{nom}"]
        G = []
        for rw, v in self.conditions:
            name = condition_name(rw, v)
            lim = self.x_f_factor * float(self.baseline[f"x_f@{name}"].iloc[0])
            G.append(wide[f"x_f@{name}"].to_numpy() / lim - 1.0)
        for c in self.nominal_constraints:
            G.append(wide[f"{c['criterion']}@{nom}"].to_numpy()
                     / constraint_limit(c, self.references) - 1.0)
        G = np.column_stack(G)
        failed = (wide["n_ok"] < len(self.conditions)).to_numpy()
        G[failed] = np.inf
        objective = wide["worst_lambda_max"].to_numpy() / self.objective_scale[0]
        return record(self, X, wide, G, objective, stage,
                      status=np.where(failed, "failed", "ok"))


def picks_table(designs: dict, conditions, model: dict, settings=None, threads=None,
                t_max=None) -> pd.DataFrame:
    """Designs side by side on every condition: ``design condition runway sink_speed`` and
    the criteria (long form), a design of None left out."""
    names = [k for k, v in designs.items() if v is not None]
    wide = on_conditions([designs[k] for k in names], conditions, model, settings, threads, t_max)
    rows = []
    for k, (_, w) in zip(names, wide.iterrows()):
        for rw, v in conditions:
            c = condition_name(rw, v)
            rows.append({"design": k, "condition": c, "runway": rw, "sink_speed": v,
                         **{q: w[f"{q}@{c}"] for q in CRITERIA_WIDE},
                         "status": w[f"status@{c}"],
                         **{f"var_{p}": val for p, val in designs[k].items()}})
    return pd.DataFrame(rows)
