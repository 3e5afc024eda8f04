"""The ensemble of admissible calibrations and the paper's conclusions on each member."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..definitions.paper import PAPER, Reference
from ..definitions.parameters import resolve
from ..simulation import simulate_batch
from .forms import fixed_form
from .scoring import evaluate_values
from .targets import published_designs

log = logging.getLogger(__name__)

def select_ensemble(candidates: list, n: int = 6, spread: float = 0.1) -> list:
    """Spread-out admissible parameter sets, best first.

    Parameters
    ----------
    candidates : list of (Form, DataFrame)
        Each form with its identification history; rows with ``meets`` true
        are admissible.
    n : int
        Members wanted (fewer if fewer are admissible).
    spread : float
        Smallest distance between two members of the same form, in its unit
        cube (members of different forms always count as distinct).

    Returns
    -------
    list of dict
        ``form``, ``values`` (free values), ``model`` (the form's options and
        values), ``J_all``; the best admissible set first, then greedily the
        one farthest from those chosen.
    """
    pool = []
    for form, hist in candidates:
        ok = hist[hist["meets"].astype(bool)]
        for _, r in ok.iterrows():
            v = {k: float(r[k]) for k in form.free.names}
            pool.append({"form": form, "values": v, "u": form.free.unit_of(v),
                         "J_all": float(r["J_all"])})
    pool.sort(key=lambda c: c["J_all"])
    chosen = []

    def dist(a, b):
        return np.linalg.norm(a["u"] - b["u"]) if a["form"].name == b["form"].name else np.inf

    while pool and len(chosen) < n:
        if not chosen:
            best = pool[0]
        else:
            d = [min(dist(c, m) for m in chosen) for c in pool]
            j = int(np.argmax(d))
            if d[j] < spread:
                break
            best = pool[j]
        chosen.append(best)
        pool = [c for c in pool if c is not best]
    return [{"form": c["form"].name, "values": c["values"],
             "model": {**c["form"].fixed, **c["values"]}, "J_all": c["J_all"]} for c in chosen]


@dataclass
class EnsembleStudy:
    """The paper's conclusions evaluated on each admissible calibration.

    Attributes
    ----------
    members : DataFrame
        One row per member: ``member``, ``form``, ``J_all`` and its values.
    designs : DataFrame
        The published designs' residuals on every member (``member`` column).
    cases : DataFrame
        The single-objective cases re-optimised on every member.
    conclusions : DataFrame
        ``conclusion``, ``paper``, ``min``, ``max``, ``n_members``, ``values``.
    """

    members: pd.DataFrame
    designs: pd.DataFrame
    cases: pd.DataFrame
    conclusions: pd.DataFrame



def _published_effects(table: pd.DataFrame) -> dict:
    """lambda_max reductions of the published optima and the Table 7 trend, from residuals."""
    lam = table[table["quantity"] == "lambda_max"].set_index("design")["ours"]
    xf = table[table["quantity"] == "x_f"].set_index("design")["ours"]
    out = {f"{d} design: lambda_max reduction [%]": 100.0 * (1.0 - lam[d] / lam["baseline"])
           for d in lam.index if d != "baseline" and not d.startswith("table7_")}
    t7 = [d for d in lam.index if d.startswith("table7_")]
    if len(t7) >= 2:  # by decreasing b: the last has the smallest
        out["Table 7: lambda_max(smallest b) / lambda_max(largest b)"] = lam[t7[-1]] / lam[t7[0]]
        out["Table 7: x_f(smallest b) - x_f(largest b) [m]"] = xf[t7[-1]] - xf[t7[0]]
    return out


def _reference_effects(designs: list) -> dict:
    """The same effects as :func:`_published_effects`, from the reference's own numbers."""
    t = pd.DataFrame([{"design": d["name"], "quantity": q, "ours": v}
                      for d in designs for q, v in d["targets"].items()])
    return _published_effects(t)


def ensemble_study(members: list, cases: dict, settings: dict, references: str = "self",
                   penalty: float = 10.0, criteria_settings=None, tolerances=None,
                   threads=None, reference: Reference = PAPER) -> EnsembleStudy:
    """Evaluate the published designs and re-run single-objective cases on each member.

    Parameters
    ----------
    members : list of dict
        From :func:`select_ensemble`.
    cases : dict
        ``{case: {"variables": {...}, "start": {...}}}`` (the optimisation config).
    settings : dict
        Reduced search budget: ``starts``, ``screen``, ``seed``,
        ``pattern_search``, ``nelder_mead``.
    references : {'self', 'paper'}
        Constraint references (``self``: each member's own baseline).
    penalty : float
        Exact-penalty weight.
    criteria_settings : dict, optional
    tolerances : dict, optional
    threads : int, optional

    Returns
    -------
    EnsembleStudy
    """
    from ..analysis.optimisation import (
        optimise,
        problem_from_case,
        references_from,
        start_values,
    )

    designs = published_designs(reference)
    mrows, drows, crows = [], [], []
    effects = []
    for i, m in enumerate(members, start=1):
        label = f"{i}: {m['form']}"
        form = fixed_form(label, m["model"])
        _, tables, _ = evaluate_values(form, [{}], tolerances, designs, threads, reference)
        table = tables[0].assign(member=label)
        drows.append(table)
        eff = _published_effects(table)
        baseline = simulate_batch([m["model"]], settings=criteria_settings, threads=threads,
                                  model=None, with_inputs=False).iloc[0]
        refs = references_from(references, baseline, reference)
        mrows.append({"member": label, "form": m["form"], "J_all": m["J_all"], **m["values"]})
        model = resolve(m["model"])
        for case, spec in cases.items():
            problem = problem_from_case(spec, m["model"], refs, criteria_settings,
                                        threads=threads, penalty=penalty)
            res = optimise(problem, start_values(spec, model), settings["pattern_search"],
                           settings["nelder_mead"], starts=settings["starts"],
                           seed=settings["seed"], screen=settings["screen"])
            imp = 100.0 * (1.0 - res.criteria["lambda_max"] / refs["lambda_max0"])
            crows.append({"member": label, "case": case, "lambda_improvement_pct": imp,
                          "x_f": res.criteria["x_f"],
                          "x_f_change_pct": 100.0 * (res.criteria["x_f"] / refs["x_f0"] - 1.0),
                          "feasible": res.feasible, "evaluations": len(res.history),
                          **res.variables})
            eff[f"{case} optimisation: lambda_max improvement [%]"] = imp
            log.info("member %s, case %s: lambda_max -%.1f %%, x_f %.1f m, feasible %s",
                     label, case, imp, res.criteria["x_f"], res.feasible)
        effects.append(eff)
    paper = {**_reference_effects(designs),
             **{f"{c} optimisation: lambda_max improvement [%]": reference.optima[c]["improvement"]
                for c in cases if c in reference.optima}}
    conc = []
    if not members:
        log.warning("no admissible calibration (no parameter set met every target): the "
                    "ensemble is empty")
    for key in (effects[0] if effects else {}):
        vals = np.array([e[key] for e in effects], dtype=float)
        conc.append({"conclusion": key, "paper": paper.get(key, np.nan),
                     "min": float(np.nanmin(vals)), "max": float(np.nanmax(vals)),
                     "n_members": len(vals),
                     "values": "; ".join(f"{v:.4g}" for v in vals)})
    return EnsembleStudy(
        pd.DataFrame(mrows, columns=["member", "form", "J_all"] if not mrows else None),
        pd.concat(drows, ignore_index=True) if drows else pd.DataFrame(
            columns=["design", "table", "quantity", "paper", "ours", "error_pct", "member"]),
        pd.DataFrame(crows, columns=None if crows else [
            "member", "case", "lambda_improvement_pct", "x_f", "x_f_change_pct", "feasible"]),
        pd.DataFrame(conc, columns=["conclusion", "paper", "min", "max", "n_members", "values"]))


