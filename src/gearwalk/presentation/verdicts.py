"""The verdict rules: when a published result counts as reproduced, partly reproduced or not.

Written once here, stated in words in :data:`RULES` (the report opens with them and the
tally) and applied by :func:`verdicts` to a study's results:

- **Table 2** and the ends of **Table 7**'s ranges: the relative difference within
  ``TOL["table2"]`` (5 %) / ``TOL["range_pct"]`` (10 %) is reproduced, within twice that
  partly;
- **an improvement** (Tables 4-6, the paper's designs on our model): reproduced when the
  difference is within 5 percentage points *and* within 20 % of the published improvement
  (so that "0 %" does not reproduce "1.35 %"); partly when within 15 points and 50 %, or when
  the paper's qualitative conclusion holds (:data:`QUALITATIVE`: the feedback gains alone buy
  little, below 5 %; the feedforward buys much, at least 15 %); else not;
- **the Table 7 trend** ratio within 0.05 (partly 0.10);
- **Table 3**, per response column: the parameters the paper's Section 4.2 names for it hold
  their place (:data:`TABLE3_STATEMENTS`) and the rank correlation of the nine contributions
  with the paper's is at least 0.6: both reproduced, one partly, neither not; the average
  column by its five largest shared (all five) and its rank correlation alike;
- **the identification's groups** A-D by their own limits (all met: reproduced; B at 80 % of
  the statements, C three columns of five, D all but one statement: partly);
- **the robustness claims** of Section 5.1.5 as stated (holds or not).

Each row carries ``why``: the id of the paragraph of the report's "Where and why we differ"
that explains it (:func:`gearwalk.presentation.prose.differences` writes paragraphs of these ids).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..core.formatting import fmt
from ..definitions.paper import PAPER, TABLE3_RESPONSES, Reference
from ..identification.scoring import GROUP_LIMITS

__all__ = ["TOL", "RULES", "QUALITATIVE", "TABLE3_STATEMENTS", "band_verdict",
           "improvement_verdict", "verdicts", "group_verdicts", "table3_verdicts",
           "robustness_claims", "tally"]

# the tolerances: (reproduced, partly)
TOL = {"table2": (5.0, 10.0), "improvement_pp": (5.0, 15.0), "improvement_rel": (0.2, 0.5),
       "range_pct": (10.0, 20.0), "ratio": (0.05, 0.10), "spearman": 0.6}

# the paper's qualitative conclusion of each case: (test on our improvement [%], in words)
QUALITATIVE = {
    "feedback": (lambda ours: ours < 5.0,
                 "the feedback gains alone buy little (Section 5.1.2: 'changes little'; ours "
                 "below 5 %)"),
    "feedforward": (lambda ours: ours >= 15.0,
                    "the feedforward buys much (Section 5.1.3: 'decreases remarkably'; ours at "
                    "least 15 %)"),
}

# what Section 4.2 says of each column of Table 3: (the parameters it names, how many of them
# lead, or None for a sum; in words)
TABLE3_STATEMENTS = {
    "x_f": (("K_p",), 1, "K_p the largest ('plays the most important role')"),
    "lambda_max": (("k_lambda", "c_lambda"), 2, "k_lambda and c_lambda the two largest "
                                                "('affect lambda_max greatly')"),
    "A_lambda": (("K_I", "c_lambda"), 2, "K_I and c_lambda first and second"),
    "A_lambda_hf": (("K_D", "k_lambda"), 2, "K_D and k_lambda the two largest"),
    "A_Mb_hf": (("K_p", "K_I", "K_D"), None, "the three PID gains more than half"),
}

RULES = [
    f"Table 2: the difference within {TOL['table2'][0]:g} % is reproduced, within "
    f"{TOL['table2'][1]:g} % partly.",
    f"An improvement (Tables 4-6): within {TOL['improvement_pp'][0]:g} percentage points and "
    f"{100 * TOL['improvement_rel'][0]:.0f} % of the published improvement is reproduced; "
    f"within {TOL['improvement_pp'][1]:g} points and {100 * TOL['improvement_rel'][1]:.0f} %, "
    "or the paper's qualitative conclusion holding, partly.",
    f"Table 3, per column: the parameters Section 4.2 names in their place and a rank "
    f"correlation of at least {TOL['spearman']:g} with the paper's column: both reproduced, "
    "one partly.",
    f"Table 7: the ends of each range within {TOL['range_pct'][0]:g} % (partly "
    f"{TOL['range_pct'][1]:g} %); the trend ratio within {TOL['ratio'][0]:g} (partly "
    f"{TOL['ratio'][1]:g}).",
    "The identification's groups by their own limits (A: every target; B: the statements and "
    "designs asked; C: every column's rank correlation; D: every statement), partly at 80 % of "
    "B's statements, three of C's columns or all but one of D's.",
    "Section 5.1.5's robustness claims: as stated.",
]


def band_verdict(err, tol) -> str:
    """``reproduced`` when ``|err| <= tol[0]``, ``partly`` when ``<= tol[1]``, else (and for
    a missing or non-finite ``err``) ``not``."""
    if err is None or not np.isfinite(err):
        return "not"
    return "reproduced" if abs(err) <= tol[0] else ("partly" if abs(err) <= tol[1] else "not")


def improvement_verdict(ours: float, paper: float, case: str | None = None) -> tuple[str, str]:
    """The verdict on a published improvement [%] and the reason in words.

    Reproduced when the difference is within both the absolute and the relative tolerance of
    :data:`TOL`; partly when within both of the wider ones, or when the paper's qualitative
    conclusion of ``case`` (:data:`QUALITATIVE`) holds; else not.
    """
    if ours is None or paper is None or not (np.isfinite(ours) and np.isfinite(paper)):
        return "not", "no value"
    diff = ours - paper
    rel = abs(diff) / max(abs(paper), 1e-12)
    (pp0, pp1), (r0, r1) = TOL["improvement_pp"], TOL["improvement_rel"]
    if abs(diff) <= pp0 and rel <= r0:
        return "reproduced", f"within {pp0:g} pp and {100 * r0:.0f} % of the published value"
    if abs(diff) <= pp1 and rel <= r1:
        return "partly", (f"{abs(diff):.1f} pp, {100 * rel:.0f} % of the published value: "
                          f"beyond {pp0:g} pp or {100 * r0:.0f} %")
    q = QUALITATIVE.get(case)
    if q is not None and q[0](ours):
        return "partly", (f"{100 * rel:.0f} % off the published value, but its conclusion "
                          f"holds: {q[1]}")
    return "not", f"{abs(diff):.1f} pp, {100 * rel:.0f} % of the published value"


def _top(col: pd.Series, n: int) -> list:
    return list(col.sort_values(ascending=False, kind="stable").index[:n])


def table3_verdicts(long: pd.DataFrame, reference: Reference = PAPER) -> list[dict]:
    """One verdict row per response column of Table 3 and one for the average column.

    Parameters
    ----------
    long : DataFrame
        Our contributions, long: ``response``, ``parameter``, ``contribution`` [%].
    reference : Reference
        Its ``table3`` (none: no rows).
    """
    from ..analysis.sensitivity import rank_correlation

    if not reference.table3 or long is None or not len(long):
        return []
    theirs = reference.table3_frame()
    ours = long.pivot_table(index="parameter", columns="response", values="contribution",
                            aggfunc="first")
    params = [p for p in theirs.index if p in ours.index]
    if not params:
        return []
    ours = ours.loc[params]
    rows = []
    for col in TABLE3_RESPONSES:
        if col not in ours.columns:
            continue
        mine, paper = ours[col].astype(float), theirs.loc[params, col].astype(float)
        rho = rank_correlation(mine.to_numpy(), paper.to_numpy())
        named, lead, words = TABLE3_STATEMENTS[col]
        if lead is None:  # a sum
            share = float(mine[list(named)].sum())
            holds, said = share > 50.0, f"the PID gains {share:.0f} %"
        else:
            top = _top(mine, lead)
            n_in = sum(p in top for p in named)
            holds = n_in == len(named)
            said = f"{n_in} of {len(named)} named in our top {lead} ({', '.join(top)})"
        good = [holds, bool(np.isfinite(rho) and rho >= TOL["spearman"])]
        rows.append({"group": "Table 3 (sensitivity)", "item": f"{col} column: {words}",
                     "paper": ", ".join(_top(paper, 3)), "ours": ", ".join(_top(mine, 3)),
                     "difference": f"{said}; rank correlation {rho:+.2f}",
                     "verdict": "reproduced" if all(good) else ("partly" if any(good)
                                                               else "not"),
                     "note": "the three largest contributions, paper's and ours", "why":
                     "diff-table3"})
    if "average" in theirs.columns:
        mine = ours[[c for c in TABLE3_RESPONSES if c in ours.columns]].mean(axis=1)
        paper = theirs.loc[params, "average"].astype(float)
        rho = rank_correlation(mine.to_numpy(), paper.to_numpy())
        shared = sorted(set(_top(mine, 5)) & set(_top(paper, 5)))
        good = [len(shared) == 5, bool(np.isfinite(rho) and rho >= TOL["spearman"])]
        rows.append({"group": "Table 3 (sensitivity)",
                     "item": "five most influential parameters (average column)",
                     "paper": ", ".join(_top(paper, 5)), "ours": ", ".join(_top(mine, 5)),
                     "difference": f"{len(shared)} of 5 shared; rank correlation {rho:+.2f}",
                     "verdict": "reproduced" if all(good) else (
                         "partly" if len(shared) >= 3 or good[1] else "not"),
                     "note": "the paper's optimisation variables (Section 4.2)",
                     "why": "diff-table3"})
    return rows


def group_verdicts(d: dict) -> list[dict]:
    """The study model against each group of the reference's evidence (identification); a
    group the reference holds nothing of is not compared (no row)."""
    g = (d["identification"].get("study_model") or {}).get("groups") or {}
    if not g:
        return []
    A, B, C, D = (g.get(k, {}) for k in "ABCD")
    form = d["identification"].get("best_form", "")
    n = A.get("n_targets")
    trend = " and the Table 7 trend" if np.isfinite(A.get("ratio", np.nan)) else ""
    rows = [{"group": "Identification (the study model)", "item": f"A: the {n} targets{trend}",
             "paper": f"{n} of {n}", "ours": f"{A.get('n_met')} of {n}",
             "difference": f"worst {A.get('worst')}",
             "verdict": "reproduced" if A.get("meets") else "not",
             "note": f"form {form}; J {fmt(A.get('J_all'))}", "why": "diff-identification"}]
    if B and B.get("n"):
        rows.append({"group": "Identification (the study model)",
                     "item": "B: the statements of Sections 3.3 and 5.1.4, the designs "
                             "feasible", "paper": f"{B['n']} of {B['n']}; "
                     f"{B['n_designs']} of {B['n_designs']}",
                     "ours": f"{B['n_met']} of {B['n']}; {B['designs_feasible']} of "
                             f"{B['n_designs']}", "difference": f"worst {B['worst']}",
                     "verdict": "reproduced" if B.get("meets") else (
                         "partly" if B["n_met"] >= 0.8 * B["n"] else "not"),
                     "note": f"met: at least "
                             f"{B.get('need_statements', GROUP_LIMITS['b_statements'])} "
                             f"statements and {B.get('need_designs', GROUP_LIMITS['b_designs'])}"
                             " designs", "why": "diff-B"})
    if C.get("spearman"):
        rho = C["spearman"]
        c_lim = C.get("limit", GROUP_LIMITS["c_spearman"])
        rows.append({"group": "Identification (the study model)",
                     "item": "C: Table 3 from a reduced LHS, per-column rank correlation",
                     "paper": "1.0 each", "ours": ", ".join(f"{k} {v:+.2f}" for k, v in
                                                           rho.items()),
                     "difference": f"the gains' share of lambda_max {C['gains_lambda']:.1f} % "
                                   "(paper 32.4 %)",
                     "verdict": "reproduced" if C.get("meets") else (
                         "partly" if sum(v >= c_lim for v in rho.values()) >= 3 else "not"),
                     "note": f"{C.get('n')} samples; met: every column at least {c_lim:g}",
                     "why": "diff-C"})
    if D.get("checks"):
        n = sum(c["met"] for c in D["checks"])
        rows.append({"group": "Identification (the study model)",
                     "item": "D: Fig. 6's frequencies of the baseline",
                     "paper": "torque 4 Hz, then 6/11 Hz; gear walk 4 Hz, falling",
                     "ours": "; ".join(f"{w['window']}: torque {w['torque_hz']:g} Hz, gear "
                                       f"walk {w['gear_walk_hz']:g} Hz"
                                       for w in D.get("windows", []) if not w.get("ended")),
                     "difference": f"{n} of {len(D['checks'])} statements",
                     "verdict": "reproduced" if D.get("meets") else (
                         "partly" if n >= len(D["checks"]) - 1 else "not"),
                     "note": f"within {D.get('limit_hz', GROUP_LIMITS['d_hz']):g} Hz",
                     "why": "diff-D"})
    return rows


def verdicts(d: dict, reference: Reference = PAPER) -> list[dict]:
    """One row per published result: ``group item paper ours difference verdict note why``
    (the rules: :data:`RULES`)."""
    rows = []
    t2 = d["table2"]
    for _, r in t2.iterrows():
        e = float(r["error_vs_paper_model_pct"])
        rows.append({"group": "Table 2 (validation)", "item": r["quantity"],
                     "paper": r["paper_model"], "ours": r["this_model"],
                     "difference": f"{e:+.1f} %", "verdict": band_verdict(e, TOL["table2"]),
                     "note": "baseline model against the paper's model" if reference.is_paper
                     else f"baseline model against {reference.name}",
                     "why": "diff-identification"})
    rows.extend(group_verdicts(d))
    rows.extend(table3_verdicts(d.get("contributions_long"), reference))
    for case, o in d["optima"].items():
        p = reference.optima.get(case)
        if not p:
            continue
        diff = o.improvement - p["improvement"]
        verdict, why = improvement_verdict(o.improvement, p["improvement"], case)
        rows.append({"group": f"Table {p.get('table', '')} (optimisation)",
                     "item": f"{case}: lambda_max reduction [%]", "paper": p["improvement"],
                     "ours": o.improvement, "difference": f"{diff:+.1f} pp",
                     "verdict": verdict,
                     "note": f"our optimiser (multi-start pattern search, Nelder-Mead): K_I "
                             f"= {o.variables.get('K_I', float('nan')):.0f}"
                             f", x_f {o.criteria['x_f']:.1f} m (paper {p['x_f']} m); {why}",
                     "why": f"diff-case-{case}"})
        for variant, r in (d.get("paper_optima", {}).get(case, {}).get("variants") or {}).items():
            diff = r["lambda_improvement_pct"] - p["improvement"]
            verdict, why = improvement_verdict(r["lambda_improvement_pct"], p["improvement"],
                                               case)
            v = r["variables"]
            rows.append({"group": f"Table {p.get('table', '')} (optimisation)",
                         "item": f"{case} with the paper's optimiser ({variant.replace('_', ' ')})",
                         "paper": p["improvement"], "ours": r["lambda_improvement_pct"],
                         "difference": f"{diff:+.1f} pp", "verdict": verdict,
                         "note": "MATLAB's patternsearch then fminsearch, emulated, from the "
                                 "baseline: " + ", ".join(f"{k} {fmt(x)}" for k, x in v.items())
                                 + f"; x_f {r['criteria']['x_f']:.1f} m; {why}",
                         "why": f"diff-case-{case}"})
    eff = {c["conclusion"]: c for c in d["ensemble"]}
    cases = {c.get("table"): k for k, c in reference.optima.items()}
    for key, c in eff.items():
        if "design: lambda_max reduction" in key:
            best = float(str(c["values"]).split("; ")[0])
            diff = best - c["paper"]
            case = cases.get(_design_table(key))
            verdict, why = improvement_verdict(best, c["paper"], case)
            rows.append({"group": "Tables 4-6 (the paper's designs on our model)", "item": key,
                         "paper": c["paper"], "ours": f"{c['min']:.1f}-{c['max']:.1f}",
                         "difference": f"{diff:+.1f} pp (best calibration)",
                         "verdict": verdict,
                         "note": f"range over {c['n_members']} admissible calibrations; {why}",
                         "why": "diff-designs"})
    front = d["front"]
    if reference.table7 and len(front):
        t7 = np.array(reference.table7, dtype=float)
        for q, col, unit in (("lambda_max", 4, "rad"), ("x_f", 5, "m")):
            lo, hi = float(front[q].min()), float(front[q].max())
            plo, phi = float(t7[:, col].min()), float(t7[:, col].max())
            err = 100 * max(abs(lo / plo - 1), abs(hi / phi - 1))
            rows.append({"group": "Table 7 (Pareto set)", "item": f"range of {q} [{unit}]",
                         "paper": f"{fmt(plo)}-{fmt(phi)}", "ours": f"{fmt(lo)}-{fmt(hi)}",
                         "difference": f"ends within {err:.0f} %",
                         "verdict": band_verdict(err, TOL["range_pct"]),
                         "note": f"{len(front)} members (paper {len(t7)})" if reference.is_paper
                         else f"{len(front)} members ({reference.name}: {len(t7)})",
                         "why": "diff-front"})
        sm = d["identification"]["study_model"]
        if np.isfinite(sm.get("ratio", np.nan)):
            pr = t7[np.argmin(t7[:, 3]), 4] / t7[np.argmax(t7[:, 3]), 4]
            diff = sm["ratio"] - pr
            rows.append({"group": "Table 7 (Pareto set)",
                         "item": "trend: lambda_max(b = 17) / lambda_max(b = 675)",
                         "paper": pr, "ours": sm["ratio"], "difference": f"{diff:+.3f}",
                         "verdict": band_verdict(diff, TOL["ratio"]),
                         "note": ("the paper's nine designs" if reference.is_paper else
                                  f"the {len(t7)} designs of {reference.name}")
                         + f" on our model; rank correlation {sm['spearman']:.2f}",
                         "why": "diff-identification"})
    for claim in d["robustness_claims"]:  # the paper's claims, whatever the reference
        rows.append({"group": "Section 5.1.5 (robustness)" if reference.is_paper else
                     "the paper's Section 5.1.5 (robustness)", "item": claim["claim"],
                     "paper": "yes" if reference.is_paper else "claimed by the paper",
                     "ours": "yes" if claim["holds"] else "no",
                     "difference": claim["evidence"],
                     "verdict": "reproduced" if claim["holds"] else "not", "note": "",
                     "why": "diff-robustness"})
    return rows


def _design_table(key: str):
    """The table number of a published design's conclusion (``table5 design: ...`` -> 5)."""
    head = key.split(" ", 1)[0]
    return int(head[5:]) if head.startswith("table") and head[5:].isdigit() else None


def tally(rows: list[dict]) -> dict:
    """``{"reproduced", "partly", "not"}`` counts of verdict rows."""
    return {v: sum(r["verdict"] == v for r in rows) for v in ("reproduced", "partly", "not")}


def robustness_claims(grid: pd.DataFrame, design: str) -> list[dict]:
    """The claims of Section 5.1.5, checked on the robustness grid for ``design``."""
    g = grid[grid["design"] == design]
    out = []
    base_sink = g["sink_speed"].min()
    by_rw = g[g["sink_speed"] == base_sink].set_index("runway")
    order = [r for r in ("dry", "wet", "icy") if r in by_rw.index]
    if len(order) >= 2:
        xf = [float(by_rw.loc[r, "x_f"]) for r in order]
        lam = [float(by_rw.loc[r, "lambda_max"]) for r in order]
        out.append({"claim": "lower friction, longer taxiing distance (Fig. 9a)",
                    "holds": all(a < b for a, b in zip(xf, xf[1:])),
                    "evidence": ", ".join(f"{r} {v:.0f} m" for r, v in zip(order, xf))})
        out.append({"claim": "lower friction, gentler gear walk (Fig. 9c)",
                    "holds": all(a > b for a, b in zip(lam, lam[1:])),
                    "evidence": ", ".join(f"{r} {v:.4f} rad" for r, v in zip(order, lam))})
    dry = g[g["runway"] == (order[0] if order else "dry")].sort_values("sink_speed")
    if len(dry) >= 2:
        lam = dry["lambda_max"].to_numpy()
        ts = dry["t_stop"].to_numpy()
        speeds = ", ".join(f"{v:g}" for v in dry["sink_speed"])
        out.append({"claim": "larger sink speed, peak gear walk a little larger (Fig. 10a)",
                    "holds": bool(np.all(np.diff(lam) > 0) and lam[-1] / lam[0] < 1.2),
                    "evidence": f"at {speeds} m/s: "
                                + ", ".join(f"{v:.4f}" for v in lam) + " rad"})
        out.append({"claim": "larger sink speed, braking time slightly shorter (Fig. 10)",
                    "holds": bool(np.all(np.diff(ts) <= 0)),
                    "evidence": f"at {speeds} m/s: " + ", ".join(f"{v:.2f}" for v in ts) + " s"})
    out.append({"claim": "stable on every runway and sink speed (all runs stop normally)",
                "holds": bool((grid["status"] == "ok").all()),
                "evidence": f"{int((grid['status'] == 'ok').sum())} of {len(grid)} runs ok"})
    return out
