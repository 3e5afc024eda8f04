"""Robustness of the optimised designs (Section 5.1.5): runways and sink speeds.

:func:`pareto_pick` chooses one Pareto solution (the lowest ``lambda_max``
with ``x_f <= x_f0``), :func:`grid` simulates every design on every runway and
sink speed in one batch, and :func:`sweeps` records the series of one design
across the runways (Fig. 9) and the sink speeds (Fig. 10).
"""

from __future__ import annotations

import itertools
import logging

import pandas as pd

from ..definitions.parameters import resolve
from ..simulation import simulate, simulate_batch

__all__ = ["pareto_pick", "grid", "sweeps", "heatmap_table"]

log = logging.getLogger(__name__)


def pareto_pick(front: pd.DataFrame, variables, x_f0: float, x_f_col: str = "x_f",
                lam_col: str = "lambda_max") -> dict | None:
    """The front member with the lowest ``lambda_max`` among those with ``x_f <= x_f0``.

    Parameters
    ----------
    front : DataFrame
        The Pareto front (variables and criteria).
    variables : sequence of str
        The decision variables (columns of ``front``).
    x_f0 : float
        The baseline's taxiing distance [m].
    x_f_col, lam_col : str
        The columns read as ``x_f`` and ``lambda_max`` (the robust front's are
        ``x_f_nominal`` and ``worst_lambda_max``).

    Returns
    -------
    dict or None
        ``{variable: value}``, or None when no member stops within ``x_f0``.
    """
    ok = front[front[x_f_col] <= x_f0]
    if not len(ok):
        log.info("no Pareto solution has %s <= x_f0 = %.1f m", x_f_col, x_f0)
        return None
    pick = ok.loc[ok[lam_col].idxmin()]
    values = {k: float(pick[k]) for k in variables}
    log.info("Pareto pick (lowest %s with %s <= x_f0 = %.1f m): %s", lam_col, x_f_col, x_f0,
             values)
    return values


def grid(designs: dict, runways, sink_speeds, model: dict, settings: dict | None = None,
         threads: int | None = None) -> pd.DataFrame:
    """Every design on every runway and sink speed, in one batch.

    Parameters
    ----------
    designs : dict
        ``{design: {variable: value}}`` (the baseline: ``{}``).
    runways : sequence of str
    sink_speeds : sequence of float
    model : dict
        The baseline model.
    settings : dict, optional
        Criteria settings.
    threads : int, optional

    Returns
    -------
    DataFrame
        ``design runway sink_speed`` and the criteria, ``status``, ``steps``, ``run_time``.
    """
    cells = list(itertools.product(designs, runways, sink_speeds))
    over = [{**designs[d], "runway": rw, "sink_speed": float(v)} for d, rw, v in cells]
    res = simulate_batch(over, base=model, settings=settings, threads=threads, model=None, with_inputs=False)
    out = pd.concat([pd.DataFrame(cells, columns=["design", "runway", "sink_speed"]), res], axis=1)
    log.info("grid: %d runs, status %s", len(out), out["status"].value_counts().to_dict())
    return out


def sweeps(name: str, values: dict, runways, sink_speeds, model: dict) -> pd.DataFrame:
    """Series of one design on each runway (at the baseline's sink speed) and at each sink
    speed (on the baseline's runway), with ``design sweep runway sink_speed`` columns."""
    base = resolve(model)
    frames = []
    for rw in runways:
        frames.append(simulate({**model, **values, "runway": rw}, model=None).to_frame()
                      .assign(design=name, sweep="runway", runway=rw,
                              sink_speed=base["sink_speed"]))
    for v in sink_speeds:
        frames.append(simulate({**model, **values, "sink_speed": float(v)}, model=None).to_frame()
                      .assign(design=name, sweep="sink_speed", runway=base["runway"],
                              sink_speed=float(v)))
    return pd.concat(frames, ignore_index=True)


def heatmap_table(grid: pd.DataFrame) -> pd.DataFrame:
    """The robustness grid as the heat map's table: designs x (runway, sink speed) of
    ``lambda_max``, ``x_f`` and ``status`` (top-level columns; a condition ``dry 0.5 m/s``
    below each), the designs in the grid's order."""
    g = grid.copy()
    g["condition"] = g["runway"] + " " + g["sink_speed"].map(lambda v: f"{v:g} m/s")
    lam = g.pivot_table(index="design", columns="condition", values="lambda_max", sort=False)
    xf = g.pivot_table(index="design", columns="condition", values="x_f", sort=False)
    st = g.pivot_table(index="design", columns="condition", values="status",
                       aggfunc=lambda s: ",".join(sorted(set(s))), sort=False)
    return pd.concat({"lambda_max": lam, "x_f": xf, "status": st}, axis=1)
