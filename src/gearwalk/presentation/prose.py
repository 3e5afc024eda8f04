"""The report's words and shaped tables: where and why the results differ from the
reference (each paragraph under the id a verdict row links to), the cases by their own
objective, the robust and the uncertain stage in words, and the tables as the report shows
them."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..core.formatting import fmt
from ..definitions.paper import PAPER, Reference
from ..identification.scoring import GROUP_LIMITS

__all__ = ["differences", "case_summaries", "robust_summary", "uncertain_summary",
           "spread_pick", "contributions_table", "pareto_data", "residuals_shown",
           "no_hysteresis_note", "RANKING_WORDS"]

# the identification's ranking in the report: its columns in words (the table fits the page)
RANKING_WORDS = {"rank": "rank", "form": "form", "groups_met": "groups met",
                 "n_met": "A: targets met", "B_statements": "B: statements met",
                 "B_designs_feasible": "B: published designs feasible",
                 "C_spearman": "C: rank correlation per Table 3 column",
                 "C_gains_lambda_pct": "C: the gains' share of lambda_max [%]",
                 "D_frequencies": "D: dominant frequencies (Fig. 6)",
                 "D_missed": "D: checks missed",
                 "ties": "other basins within 5 % of the fit's J"}


def spread_pick(front: pd.DataFrame, n: int = 9) -> pd.DataFrame:
    """``n`` front members spanning the front: the nearest to evenly spaced ``x_f``."""
    if len(front) <= n:
        return front.sort_values("x_f")
    f = front.sort_values("x_f").reset_index(drop=True)
    targets = np.linspace(f["x_f"].iloc[0], f["x_f"].iloc[-1], n)
    idx = []
    for t in targets:
        order = (f["x_f"] - t).abs().sort_values().index
        idx.append(next(i for i in order if i not in idx))
    return f.loc[sorted(idx)]


def no_hysteresis_note(ranking: pd.DataFrame) -> str:
    """How many statements the diagnostic form without the play hysteresis meets (if run)."""
    r = ranking[ranking["form"] == "no_hysteresis"]
    if not len(r) or not np.isfinite(r["n_secondary"].iloc[0]):
        return ""
    r = r.iloc[0]
    return (f" Without the hysteresis (the diagnostic form no_hysteresis) {int(r['n_secondary_met'])}"
            f" of {int(r['n_secondary'])} hold, with {int(r['n_met'])} of {int(r['n_targets'])} "
            "targets met.")


def differences(d: dict, reference: Reference = PAPER) -> list[dict]:
    """Plain statements of where our results differ from the reference, with numbers:
    ``[{"id", "text"}]``, each id one a verdict row's ``why`` links to
    (:mod:`gearwalk.presentation.verdicts`)."""
    out = []

    def say(pid, text):
        out.append({"id": pid, "text": text})

    sm = d["identification"]["study_model"]
    best = d["ranking"].iloc[0]
    trend = (f"; the Table 7 trend ratio is {fmt(sm['ratio'])} and the rank correlation of "
             f"the {len(reference.table7)} lambda_max {sm['spearman']:.2f}"
             if len(reference.table7) >= 2 and np.isfinite(sm.get("ratio", np.nan)) else "")
    say("diff-identification", f"Identification: the study's model (form {best['form']}) meets {sm['n_met']} "
               f"of {sm['n_targets']} targets of {reference.name} (worst {sm['worst']})"
               f"{trend}. Its fitted values: {best['values']}"
               + (f" ({best['at_bound']} on a bound)." if isinstance(best["at_bound"], str)
                  and best["at_bound"] else "."))
    g = sm.get("groups") or {}
    B, C, D = g.get("B") or {}, g.get("C") or {}, g.get("D") or {}
    if B and B.get("n"):
        say("diff-B", f"The paper's statements on amplitudes and feasibility (Sections 3.3, "
                   f"5.1.4; group B): {B['n_met']} of {B['n']} hold, and {B['designs_feasible']}"
                   f" of the {B['n_designs']} published designs are feasible under the "
                   f"paper's constraints against our baseline (worst: {B['worst']}; the "
                   f"bar is {B.get('need_statements', GROUP_LIMITS['b_statements'])} and "
                   f"{B.get('need_designs', GROUP_LIMITS['b_designs'])})."
                   + no_hysteresis_note(d["ranking"]))
    if C.get("spearman"):
        worst = min(C["spearman"], key=C["spearman"].get)
        say("diff-C", f"Table 3 on the study model (group C, {C['n']} LHS samples): the gains "
                   f"take {C['gains_lambda']:.1f} % of lambda_max's contributions (the paper: "
                   f"32.4 %); the weakest column is {worst} (rank correlation "
                   f"{C['spearman'][worst]:+.2f}). The onset's lambda_max is set by the brake "
                   "torque's step, which the integrator wound up before t_brake saturates "
                   "whatever the gains.")
    trade = d.get("tradeoff")
    if trade is not None and len(trade):
        fitted = trade[trade["fitted"].astype(bool)] if "fitted" in trade else trade.iloc[:0]
        first = fitted.iloc[0] if len(fitted) else trade.iloc[0]
        last = trade.sort_values("value").iloc[0]
        par = first["parameter"]
        say("diff-tradeoff", f"The trade-off between the targets and Table 3 (the study form with {par} "
                   f"fixed and the rest refitted): from the fitted {par} = "
                   f"{fmt(first['value'])} down to {fmt(last['value'])}, the targets' J grows "
                   f"from {fmt(first['J_A'])} to "
                   f"{fmt(last['J_A'])} ({int(last['n_met'])} of {sm['n_targets']} met, worst "
                   f"{last['worst']}) while the gains' share of lambda_max rises only to "
                   f"{last['gains_lambda']:.1f} %: the paper's Table 2 overshoot needs the "
                   "wind-up that makes lambda_max insensitive to the gains, so groups A and C "
                   "cannot both hold in these forms -- a contradiction inside the paper's own "
                   "evidence unless its Table 3 regression was fitted to noisy responses (the "
                   "paper gives no R^2).")
    if D.get("checks"):
        missed = [c["statement"] for c in D["checks"] if not c["met"]]
        freqs = "; ".join(f"{w['window']}: torque {w['torque_hz']:g} Hz, gear walk "
                          f"{w['gear_walk_hz']:g} Hz" for w in D["windows"] if not w.get("ended"))
        say("diff-D", f"Fig. 6 (group D): {freqs} (the paper: torque 4 Hz, then 6 and 11 Hz; gear "
                   "walk 4, 8, 12 Hz, falling with time)"
                   + (f"; missed: {'; '.join(missed)}." if missed else "."))
    base = d["baseline"]
    if reference.references:
        r = reference.references
        say("diff-references", f"STFT references of our baseline: A_lambda_max0 = {base['A_lambda_max']:.4f} "
                   f"rad ({reference.name}: {r.get('A_lambda_max0')}), A_Mb_max0 = "
                   f"{base['A_Mb_max']:.0f} N m ({reference.name}: {r.get('A_Mb_max0')}).")
    s = d["sensitivity"]
    long = d["contributions_long"]
    lam = long[long["response"] == "lambda_max"].set_index("parameter")["contribution"]
    governed = ""
    if len(lam):
        top = lam.idxmax()
        governed = (f" lambda_max is governed by {top} here ({lam[top]:.0f} % of its "
                    "contributions" + ("; the strut's deflection under the braking force)."
                                       if top == "k_lambda" else ")."))
    shared = (f" ({len(s['top5_overlap'])} shared with {reference.name}'s; rank correlation of "
              f"the average column {s['spearman_average']:.2f})" if s.get("paper_top5") else "")
    say("diff-table3", f"Table 3: our five most influential parameters are {', '.join(s['our_top5'])}"
               f"{shared}." + governed)
    K_I0 = d["baseline_params"].get("K_I")
    for case, o in d["optima"].items():
        p = reference.optima.get(case)
        if p:
            K_I = o.variables.get("K_I")
            if K_I is None:
                action = "."
            elif K_I == 0.0:
                action = (": the optimum switches the integral action off, which removes the "
                          "onset overshoot that the wound-up integrator causes in the "
                          "identified model.")
            else:
                action = f": the optimum cuts K_I to {100 * K_I / K_I0:.0f} % of the baseline's."
            say(f"diff-case-{case}", f"{case}: lambda_max reduced by {o.improvement:.1f} % ({reference.name} "
                       f"{p['improvement']} %), x_f {o.criteria['x_f']:.1f} m ({p['x_f']} m), "
                       f"K_I {o.variables.get('K_I', float('nan')):.0f} "
                       f"({p['variables'].get('K_I')}; baseline {K_I0:g})" + action)
    front = d["front"]
    if len(front):
        theirs = f" ({reference.name}: {len(reference.table7)})" if reference.table7 else ""
        say("diff-front", f"Pareto front: {len(front)} solutions{theirs}, x_f "
                   f"{front['x_f'].min():.1f}-{front['x_f'].max():.1f} m, lambda_max "
                   f"{front['lambda_max'].min():.4f}-{front['lambda_max'].max():.4f} rad.")
    claims = d["robustness_claims"]
    if claims:
        held = [c for c in claims if c["holds"]]
        failed = [c for c in claims if not c["holds"]]
        say("diff-robustness", f"Robustness (Section 5.1.5, the {d.get('robustness_design')} "
            f"design on every runway and sink speed): {len(held)} of {len(claims)} claims hold"
            + ("" if not failed else "; not: " + "; ".join(
                f"'{c['claim']}' ({c['evidence']})" for c in failed)) + ".")
    designs = [c for c in d["ensemble"] if "design: lambda_max reduction" in c["conclusion"]]
    if designs:
        say("diff-designs", "The paper's own designs on our model (each admissible "
            "calibration of the identification; the best first): " + "; ".join(
                f"{c['conclusion'].split(' design')[0]}: {c['min']:.1f}-{c['max']:.1f} % "
                f"({reference.name} {c['paper']:.2f} %)" for c in designs)
            + ". A published design is judged by the calibration closest to it, so that an "
              "unpublished part of the model we had to identify does not count against it.")
    return out


def case_summaries(optima: dict, baseline: dict) -> list[dict]:
    """Each optimisation case in words by its own objective (a case may minimise another
    criterion than lambda_max), with what to check before using it (:func:`optimum_flags`):
    ``[{"case", "objective", "reduction_pct", "text", "flags"}]``."""
    out = []
    for case, o in optima.items():
        obj = o.objective
        lam = 100.0 * (o.criteria["lambda_max"] / baseline["lambda_max"] - 1.0)
        dx = 100.0 * (o.criteria["x_f"] / baseline["x_f"] - 1.0)
        text = (f"{case} (minimises {obj}): {obj} {fmt(o.criteria[obj])} against the "
                f"baseline's {fmt(baseline[obj])}, {o.improvement:.1f} % lower"
                + (f"; lambda_max {lam:+.1f} %" if obj != "lambda_max" else "")
                + f"; x_f {o.criteria['x_f']:.1f} m ({dx:+.1f} %); "
                + ("meets its constraints" if o.feasible else "breaks its constraints")
                + "; at " + ", ".join(f"{k} = {fmt(v)}" for k, v in o.variables.items()) + ".")
        out.append({"case": case, "objective": obj, "reduction_pct": o.improvement,
                    "text": text, "flags": o.flags})
    return out


def robust_summary(picks: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """The picks side by side on every condition, and the price of robustness in words."""
    wide = picks.pivot_table(index="condition", columns="design",
                             values=["lambda_max", "x_f"], sort=False)
    wide.columns = [f"{q} {d}" for q, d in wide.columns]
    text = []
    designs = set(picks["design"])
    nom = picks["condition"].iloc[0]
    if {"nominal pick", "robust pick"} <= designs:
        g = picks.set_index(["design", "condition"])
        n, r = g.loc[("nominal pick", nom)], g.loc[("robust pick", nom)]
        wn = picks.loc[picks["design"] == "nominal pick", "lambda_max"].max()
        wr = picks.loc[picks["design"] == "robust pick", "lambda_max"].max()
        text.append(f"Worst case over every condition: lambda_max {wr:.4f} rad for the robust "
                    f"pick against {wn:.4f} rad for the nominal pick ({100 * (wr / wn - 1):+.1f} "
                    "%).")
        text.append(f"Price of robustness on the nominal condition ({nom}): x_f {r['x_f']:.1f} m "
                    f"against {n['x_f']:.1f} m ({100 * (r['x_f'] / n['x_f'] - 1):+.1f} %), "
                    f"lambda_max {r['lambda_max']:.4f} against {n['lambda_max']:.4f} rad "
                    f"({100 * (r['lambda_max'] / n['lambda_max'] - 1):+.1f} %).")
        for rw in dict.fromkeys(picks["runway"]):
            sub = picks[picks["runway"] == rw].groupby("design")["x_f"].max()
            text.append(f"{rw}: longest x_f over the sink speeds, robust pick {sub.get('robust pick', np.nan):.0f} m, "
                        f"nominal pick {sub.get('nominal pick', np.nan):.0f} m, baseline "
                        f"{sub.get('baseline', np.nan):.0f} m.")
    elif "robust pick" not in designs:
        text.append("No robust front member stops within the baseline's x_f on the nominal "
                    "condition: there is no robust pick.")
    return wide.reset_index(), text


def uncertain_summary(price: pd.DataFrame, info: dict) -> list[str]:
    """Which design a practitioner should pick under model uncertainty, from the results.

    A design is admissible for the pick if it meets Eqs. 15-18 on every calibration (each
    against its own baseline) and stops on every condition; if none does, the paragraph says
    so and states the trade between the baseline and the lowest worst case.
    """
    p = price.set_index("design")
    out = []
    n_m, n_c = len(info.get("members", [])), len(info.get("conditions", []))
    cand = [d for d in ("nominal optimum", "runway-robust pick", "uncertainty-robust optimum",
                        "uncertainty-robust front pick") if d in p.index]
    if not cand:
        return out
    nom = "nominal optimum" if "nominal optimum" in p.index else cand[0]
    n = p.loc[nom]
    meets = (p["members_meeting_eqs_15_18"] if "members_meeting_eqs_15_18" in p.columns
             else pd.Series(n_m, index=p.index))
    lowest = min(cand, key=lambda d: (not p.loc[d, "all_ok"], p.loc[d, "worst_lambda_max"]))
    full = [d for d in cand if meets[d] == n_m and p.loc[d, "all_ok"]]
    rel = lambda a, b: 100.0 * (a / b - 1.0)  # noqa: E731

    def violation(d):
        if "max_violation" not in p.columns or not p.loc[d, "max_violation"] > 0:
            return ""
        return (f" (worst: {p.loc[d, 'max_violation_at']} exceeded by "
                f"{100 * p.loc[d, 'max_violation']:.1f} %)")

    out.append(f"Over the {n_m} admissible calibrations x {n_c} conditions the worst peak gear "
               "walk is " + ", ".join(f"{p.loc[d, 'worst_lambda_max']:.4f} rad for the {d}"
                                      for d in p.index) + ".")
    out.append("Calibrations on which each design meets Eqs. 15-18 against the calibration's "
               "own baseline: " + ", ".join(f"{d} {int(meets[d])} of {n_m}{violation(d)}"
                                            for d in p.index) + ".")
    if full:
        best = min(full, key=lambda d: p.loc[d, "worst_lambda_max"])
        b = p.loc[best]
        if lowest != best:
            out.append(f"The {lowest} has a lower worst case "
                       f"({p.loc[lowest, 'worst_lambda_max']:.4f} rad) but breaks Eqs. 15-18 on "
                       "some calibration.")
        pick = (f"A practitioner who cannot know which calibration is the truth should take the "
                f"{best}: the lowest worst case ({b['worst_lambda_max']:.4f} rad, "
                f"{rel(b['worst_lambda_max'], n['worst_lambda_max']):+.1f} % against the {nom}) "
                "of the designs that keep Eqs. 15-18 on every calibration and stop on every "
                f"condition. On the study's own model at the nominal condition it gives lambda_max "
                f"{b['lambda_max_study_nominal']:.4f} rad and x_f {b['x_f_study_nominal']:.1f} m "
                f"(the {nom}: {n['lambda_max_study_nominal']:.4f} rad, "
                f"{n['x_f_study_nominal']:.1f} m).")
        out.append(pick)
        return out
    evals = info.get("evaluations")
    found = (f" in {evals} evaluations" if evals else "")
    closest = ""
    if "uncertainty-robust optimum" in p.index and "max_violation" in p.columns:
        r = p.loc["uncertainty-robust optimum"]
        closest = (f" (the closest exceeds {r['max_violation_at']} by "
                   f"{100 * r['max_violation']:.1f} %)")
    out.append("No optimised design keeps Eqs. 15-18 on every calibration: the "
               f"uncertainty-robust search found none{found}{closest}.")
    low = p.loc[lowest]
    trade = ("A practitioner who cannot know which calibration is the truth has a trade, not a "
             "pick: ")
    base_ok = "baseline" in p.index and meets["baseline"] == n_m
    if "baseline" in p.index and not base_ok:
        out.append(f"Nor does the baseline: it meets them on {int(meets['baseline'])} of {n_m} "
                   f"calibrations{violation('baseline')}.")
    most = max(cand, key=lambda d: (meets[d], -p.loc[d, "max_violation"]
                                    if "max_violation" in p.columns else 0.0))
    if base_ok:
        trade += ("keep the baseline gains if the braking distance must not grow on any "
                  f"calibration (worst case {p.loc['baseline', 'worst_lambda_max']:.4f} rad), or ")
    elif most != lowest:
        trade += (f"take the {most} if Eqs. 15-18 must hold on as many calibrations as can be "
                  f"({int(meets[most])} of {n_m}; worst case "
                  f"{p.loc[most, 'worst_lambda_max']:.4f} rad), or ")
    trade += f"take the {lowest}, which "
    if "baseline" in p.index:
        base = p.loc["baseline"]
        trade += (f"cuts the worst case by "
                  f"{-rel(low['worst_lambda_max'], base['worst_lambda_max']):.1f} % against "
                  "the baseline ")
    else:
        trade += "has the lowest worst case "
    trade += (f"({low['worst_lambda_max']:.4f} rad) at the price of breaking Eqs. 15-18 on "
              f"{n_m - int(meets[lowest])} of the {n_m} calibrations{violation(lowest)}; on the "
              f"study's own model at the nominal condition it gives lambda_max "
              f"{low['lambda_max_study_nominal']:.4f} rad and x_f "
              f"{low['x_f_study_nominal']:.1f} m")
    if "baseline" in p.index:
        trade += (f" (baseline {base['lambda_max_study_nominal']:.4f} rad, "
                  f"{base['x_f_study_nominal']:.1f} m)")
    out.append(trade + ".")
    if lowest != nom:
        low = p.loc[lowest]
        out.append(f"Against the {nom} it is "
                   f"{rel(low['worst_lambda_max'], n['worst_lambda_max']):+.1f} % "
                   "in the worst-case lambda_max and "
                   f"{rel(low['worst_x_f_nominal'], n['worst_x_f_nominal']):+.1f} % in the worst "
                   "braking distance over the calibrations at the nominal condition "
                   f"({low['worst_x_f_nominal']:.1f} against {n['worst_x_f_nominal']:.1f} m).")
    return out


def contributions_table(long: pd.DataFrame, reference: Reference) -> pd.DataFrame:
    """Table 3 with the bootstrap intervals, one column per response: ``ours [low-high]``."""
    paper = reference.table3_frame()
    cols = list(dict.fromkeys(long["response"]))
    out = {}
    for c in cols:
        g = long[long["response"] == c].set_index("parameter")
        vals = []
        for p, r in g.iterrows():
            cell = f"{r['contribution']:.1f} [{r['ci_low']:.1f}-{r['ci_high']:.1f}]"
            if len(paper) and p in paper.index and c in paper.columns:
                cell += f" · {paper.loc[p, c]:.1f}"
            vals.append(cell)
        out[c] = pd.Series(vals, index=g.index)
    return pd.DataFrame(out)


def pareto_data(front: pd.DataFrame, reference: Reference, baseline: dict) -> dict:
    keys = [k for k in ("K_p", "K_I", "K_D", "b") if k in front.columns]
    crit = ["x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf"]
    ours = [{**{k: round(float(r[k]), 4) for k in keys},
             **{c: float(r[c]) for c in crit if c in front.columns}}
            for _, r in front.sort_values("x_f").iterrows()]
    theirs = [{"K_p": r[0], "K_I": r[1], "K_D": r[2], "b": r[3], "lambda_max": r[4],
               "x_f": r[5]} for r in reference.table7]
    return {"ours": ours, "paper": theirs, "paper_name": reference.name,
            "baseline": {"x_f": baseline["x_f"], "lambda_max": baseline["lambda_max"]}}


def residuals_shown(res: pd.DataFrame) -> pd.DataFrame:
    """The study model's residuals as the report shows them: whether each is within its
    tolerance beside the run's status (an ``ok`` run can miss its target)."""
    out = res.drop(columns=[c for c in ("form", "table") if c in res.columns])
    if "z" in out.columns:
        out.insert(len(out.columns) - (1 if "status" in out.columns else 0),
                   "within_tolerance", out["z"].abs() <= 1.0)
    return out.rename(columns={"status": "run_status"})
