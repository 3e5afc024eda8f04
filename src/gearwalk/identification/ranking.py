"""The forms ranked by the groups of evidence they meet, and the study model's own score."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..definitions.paper import PAPER, Reference
from ..sets import ParameterSet
from .forms import fixed_form
from .scoring import GROUP_LIMITS, evaluate_values


@dataclass
class Gathered:
    """The identification gathered over forms (see :func:`gather`)."""

    ranking: pd.DataFrame
    residuals: pd.DataFrame
    study_residuals: pd.DataFrame
    summary: dict


def _matches(model: dict, candidate: dict, rtol: float = 0.05) -> bool:
    """Whether ``model`` sets every value of ``candidate`` (numbers within ``rtol``: the
    config's rounded values against a fit that a short search may move a little)."""
    for k, v in candidate.items():
        m = model.get(k)
        if isinstance(v, (int, float)) and isinstance(m, (int, float)):
            if abs(m - v) > rtol * max(abs(v), 1e-12):
                return False
        elif m != v:
            return False
    return True


def _group_columns(groups: dict | None) -> dict:
    """The ranking's columns of the four groups of evidence of one form."""
    if not groups:
        return {"groups_met": "", "n_groups": 0}
    A, B, C, D = (groups.get(g, {}) for g in "ABCD")
    rho = C.get("spearman") or {}
    d_missed = [c["statement"] for c in D.get("checks", []) if not c["met"]]
    return {"groups_met": " ".join(groups.get("met", [])), "n_groups": len(groups.get("met", [])),
            "A_met": bool(A.get("meets")), "B_met": bool(B.get("meets")),
            "C_met": bool(C.get("meets")), "D_met": bool(D.get("meets")),
            # "not compared" where the reference holds no statements (it read 0/0)
            "B_statements": (f"{B.get('n_met', 0)}/{B.get('n', 0)}" if B.get("n")
                             else "not compared"),
            "B_designs_feasible": (f"{B.get('designs_feasible', 0)}/{B.get('n_designs', 0)}"
                                   if B.get("n_designs") else "not compared"),
            "B_worst": B.get("worst", ""),
            "C_min_spearman": C.get("min_spearman", np.nan),
            "C_spearman": ", ".join(f"{k} {v:+.2f}" for k, v in rho.items()),
            "C_gains_lambda_pct": C.get("gains_lambda", np.nan),
            "D_frequencies": "; ".join(
                f"{w['window']}: torque {w['torque_hz']:g} Hz, gear walk {w['gear_walk_hz']:g} Hz"
                for w in D.get("windows", []) if not w.get("ended")),
            "D_missed": "; ".join(d_missed)}


def gather(results: list, residuals: dict, secondary: dict, model: dict,
           conclusions: pd.DataFrame | None = None, tolerances=None, threads=None,
           reference: Reference = PAPER, study_groups: dict | None = None) -> Gathered:
    """Rank the forms by the groups of evidence they meet and score the study's own model.

    Parameters
    ----------
    results : list of dict
        :meth:`FormResult.to_dict` of each form, with its ``groups``
        (:func:`gearwalk.identification.evaluate_groups`).
    residuals, secondary : dict
        ``{form: DataFrame}`` of :func:`residual_table` and :func:`secondary_table`.
    model : dict
        The study's baseline (config ``model:``, complete).
    conclusions : DataFrame, optional
        :attr:`EnsembleStudy.conclusions`.
    study_groups : dict, optional
        The study model's own groups (without A and B, which are computed here).

    Returns
    -------
    Gathered
        ``ranking``: forms meeting group A first, then by the number of groups met, then
        by how much of group B they meet (``B_count``: statements met plus designs
        feasible: the nearest group to being met by the forms that meet A), then by
        ``J_all``; ``residuals`` (long, with ``form``), ``study_residuals`` and
        ``summary`` (``best_form``: the first of the ranking).
    """
    rows = []
    for r in results:
        s = r["score"]
        rows.append({"form": r["form"], "description": r["description"], "meets": s["meets"],
                     **_group_columns(r.get("groups")),
                     "J_all": s["J_all"], "J_fit": s["J"], "max_abs_z": s["max_abs_z"],
                     "n_met": s["n_met"], "n_targets": s["n_targets"], "ratio": s["ratio"],
                     "spearman": s["spearman"], "spearman_x_f": s["spearman_x_f"],
                     "worst": s["worst"], "n_secondary_met": s.get("n_secondary_met"),
                     "n_secondary": s.get("n_secondary"),
                     "secondary_worst": s.get("secondary_worst"),
                     "fitted_to": r["targets"], "evaluations": r["evaluations"],
                     "wall_time_s": r.get("wall_time_s"), "at_bound": ", ".join(r["at_bound"]),
                     # other basins the fit cannot tell from its best (within 5 % of its J)
                     "ties": "; ".join(f"J {b['J']:.4g} ({b['phase']})"
                                       for b in r.get("ties") or []),
                     "values": ", ".join(f"{k}={v:.4g}" for k, v in r["values"].items())})
    ranking = pd.DataFrame(rows)
    ranking["B_count"] = [int((r.get("groups") or {}).get("B", {}).get("n_met", 0))
                          + int((r.get("groups") or {}).get("B", {}).get("designs_feasible", 0))
                          for r in results]
    ranking = ranking.sort_values(["meets", "n_groups", "B_count", "J_all"],
                                  ascending=[False, False, False, True],
                                  kind="stable").reset_index(drop=True)
    ranking.insert(0, "rank", np.arange(1, len(ranking) + 1))
    long = pd.concat([df.assign(form=f) for f, df in residuals.items()], ignore_index=True)
    study = fixed_form("study model", model)
    scores, tables, secs = evaluate_values(study, [{}], tolerances, threads=threads,
                                           reference=reference)
    matches = [r["form"] for r in results if _matches(model, r["model"])]
    summary = {"ranking": ranking.to_dict("records"), "best_form": ranking["form"].iloc[0],
               "study_model": {**scores[0], "matches_form": matches,
                               "secondary": secs[0].to_dict("records"),
                               "groups": study_groups or {}},
               "ensemble": [] if conclusions is None else conclusions.to_dict("records")}
    return Gathered(ranking, long, tables[0].assign(form="study model"), summary)


def group_rows(results: list, study: dict | None = None) -> pd.DataFrame:
    """Every group's checks of every form (and the study model) in one long table.

    Columns ``form group check ours limit met``: A (targets met, the trend ratio, the Table 7
    Spearman), B (statements within tolerance, designs feasible), C (each column's
    Spearman), D (each Fig. 6 statement).
    """
    rows = []
    entries = [(r["form"], r["score"], r.get("groups") or {}) for r in results]
    if study:
        entries.append(("study model", study.get("A", {}), study))
    for name, s, g in entries:
        A, B, C, D = (g.get(k, {}) for k in "ABCD")
        add = lambda grp, check, ours, limit, met: rows.append(  # noqa: E731
            {"form": name, "group": grp, "check": check, "ours": ours, "limit": limit,
             "met": bool(met)})
        if s:
            add("A", "targets within tolerance", s.get("n_met"), s.get("n_targets"),
                s.get("n_met") == s.get("n_targets"))
            r_tol = s.get("ratio_tolerance", 0.05)
            ratio = s.get("ratio")
            if ratio is not None and np.isfinite(ratio):  # a reference with a Table 7
                add("A", "Table 7 ratio lambda_max(b=17)/lambda_max(b=675)", ratio,
                    f"{s.get('ratio_paper', 0.736):.3f} +- {r_tol:g}",
                    abs(s.get("z_ratio", np.inf)) <= 1.0)
                rho_min = s.get("spearman_limit", 0.9)
                add("A", "Table 7 lambda_max Spearman", s.get("spearman"), f">= {rho_min:g}",
                    (s.get("spearman") or -1) >= rho_min)
        if B and B.get("n"):  # a reference with statements (the paper's)
            need_s = B.get("need_statements", min(GROUP_LIMITS["b_statements"], B["n"]))
            need_d = B.get("need_designs", min(GROUP_LIMITS["b_designs"], B["n_designs"]))
            add("B", "statements within tolerance", B["n_met"], f">= {need_s} of {B['n']}",
                B["n_met"] >= need_s)
            add("B", "published designs feasible", B["designs_feasible"],
                f">= {need_d} of {B['n_designs']}", B["designs_feasible"] >= need_d)
        c_lim = C.get("limit", GROUP_LIMITS["c_spearman"])
        for col, rho in (C.get("spearman") or {}).items():
            add("C", f"Table 3 {col}: Spearman against the paper", rho, f">= {c_lim:g}",
                rho >= c_lim)
        if C and C.get("spearman"):
            add("C", "the gains' share of lambda_max [%] (paper 32.4)", C.get("gains_lambda"),
                "", True)
        for c in D.get("checks", []):
            add("D", c["statement"], c["ours"], "", c["met"])
    return pd.DataFrame(rows, columns=["form", "group", "check", "ours", "limit", "met"])


def parameter_set_of(result: dict, reference_name: str = "the paper",
                     name: str = "identified", study: str = "the paper's study"
                     ) -> ParameterSet:
    """The form of ``result`` (:meth:`FormResult.to_dict` with its groups) as a parameter
    set named ``name``, a source per value (what :func:`gearwalk.sets.write` writes): every
    value the identification ran on, the study's own (``base``: an own aircraft's) included,
    so that the adopted set is the identified model."""
    g = (result.get("groups") or {}).get("met", [])
    s = result["score"]
    own, sources = {}, {}
    for k, v in (result.get("base") or {}).items():
        own[k] = v
        sources[k] = f"the study's own value ({study}'s model: section)"
    for k, v in result["options"].items():
        own[k] = v
        sources[k] = f"fixed in form {result['form']}: {result['description']}"
    for k, v in result["values"].items():
        own[k] = float(v)  # every digit: the adopted set is the identified model exactly
        bound = " (on a bound)" if k in result.get("at_bound", []) else ""
        sources[k] = (f"identified: form {result['form']}, stage identify, against "
                      f"{reference_name}: {s['n_met']}/{s['n_targets']} targets, J "
                      f"{s['J_all']:.3f}, groups met {' '.join(g) or 'none'}{bound}")
    desc = (f"identified by {study} against {reference_name}: form {result['form']} "
            f"({result['description']}); {s['n_met']} of {s['n_targets']} targets, groups "
            f"met: {' '.join(g) or 'none'}")
    return ParameterSet(name, desc, "table2_calibration", own, sources)
