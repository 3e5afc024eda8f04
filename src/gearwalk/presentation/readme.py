"""The README's result numbers, written from the study's results (never typed by hand).

The README holds blocks between markers ``<!-- results:NAME -->`` and ``<!-- /results:NAME
-->``; :func:`render` makes each block's text from a study summary (the report stage's
``results/report/summary.json``), :func:`update` writes them into the README, and
``python -m gearwalk readme [--check]`` does either for every file of :data:`FILES` (the
README and the docs with blocks). ``docs/study_summary.json`` is the
committed copy of the paper study's summary the README was last written from, so a clone
without results can check that the README says what the results said
(``tests/test_readme.py``).
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["render", "update", "blocks", "FILES"]

# the files that hold results blocks (relative to the project root)
FILES = ("README.md", "docs/findings.md", "docs/identification.md")

MARK = re.compile(r"(<!-- results:(\w+) -->\n)(.*?)(<!-- /results:\2 -->)", re.S)


def _verdict_table(s: dict) -> str:
    lines = [f"| published result | item | {s['reference']} | this model | difference | "
             "verdict |", "|---|---|---|---|---|---|"]
    for r in s["verdicts"]:
        cells = [r["group"], r["item"], r["paper"], r["ours"], r["difference"], r["verdict"]]
        lines.append("| " + " | ".join(str(c).replace("|", "/").replace("\n", " ")
                                       for c in cells) + " |")
    c = s["counts"]
    lines.append("")
    lines.append(f"{c['reproduced']} reproduced, {c['partly']} partly, {c['not']} not "
                 f"(of {sum(c.values())}).")
    return "\n".join(lines)


def _ranking_table(s: dict) -> str:
    lines = ["| rank | form | groups met | targets | B: statements, designs feasible | "
             "C: min. rank correlation, gains' share of λ_max | D: frequencies | other basins "
             "within 5 % of J |",
             "|---|---|---|---|---|---|---|---|"]
    for r in s["ranking"]:
        c = r.get("C_min_spearman")
        g = r.get("C_gains_lambda_pct")
        lines.append(f"| {r['rank']} | `{r['form']}` | {r.get('groups_met') or '–'} | "
                     f"{r['n_met']}/{r['n_targets']} | {r.get('B_statements')}, "
                     f"{r.get('B_designs_feasible')} | "
                     f"{'–' if c is None else f'{c:+.2f}'}, "
                     f"{'–' if g is None else f'{g:.1f} %'} | {r.get('D_frequencies', '')} | "
                     f"{r.get('ties') or 'none'} |")
    return "\n".join(lines)


def _baseline(s: dict) -> str:
    b = s["baseline"]
    return (f"Baseline of the study model (`{s['best_form']}`): x_f {b['x_f']:.1f} m, "
            f"σ_max {b['sigma_max']:.3f}, λ_max {b['lambda_max']:.4f} rad, M_b,max "
            f"{b['M_b_max']:.0f} N m; STFT references A_λmax0 {b['A_lambda_max']:.4f} rad, "
            f"A_Mbmax0 {b['A_Mb_max']:.0f} N m.")


def _tradeoff(s: dict) -> str:
    rows = s.get("tradeoff") or []
    if not rows:
        return "(no trade-off in this study)"
    par = rows[0]["parameter"]
    lines = [f"| {par} | refitted | targets met | J_A | worst | B: statements, designs "
             "feasible | gains' share of λ_max | min. rank correlation (C) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['value']:.4g} | {'no (the fit)' if r.get('fitted') else 'yes'} | "
                     f"{r['n_met']}/28 | {r['J_A']:.3f} | {r['worst']} | {r['B_statements']}, "
                     f"{r['B_designs_feasible']} | {r['gains_lambda']:.1f} % | "
                     f"{r['min_spearman']:+.2f} |")
    return "\n".join(lines)


def _optima(s: dict) -> str:
    rows = s.get("optima") or []
    if not rows:
        return "(no optimisation cases)"
    var = [k for k in ("K_p", "K_I", "K_D", "b", "k_lambda", "c_lambda")
           if any(r.get(k) is not None for r in rows)]
    lines = ["| case | source | λ_max reduction [%] | x_f [m] | " + " | ".join(var)
             + " | x_f wet / icy [m] |", "|---|---|---|---|" + "---|" * len(var) + "---|"]
    for r in rows:
        cells = [r["case"], r["source"], f"{r['lambda_improvement_pct']:.1f}",
                 f"{r['x_f']:.1f}"]
        cells += ["–" if r.get(k) is None else f"{r[k]:.4g}" for k in var]
        wet, icy = r.get("x_f_wet"), r.get("x_f_icy")
        cells.append("–" if wet is None else f"{wet:.0f} / {icy:.0f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _uncertain(s: dict) -> str:
    u = s.get("uncertain")
    if not u:
        return "(the uncertain stage has not run)"
    lines = [f"On {len(u['members'])} calibrations × {len(u['conditions'])} conditions:", "",
             "| design | worst λ_max [rad] | worst x_f, nominal condition [m] | λ_max / x_f on "
             "the study model [rad / m] | calibrations meeting Eqs. 15–18 |",
             "|---|---|---|---|---|"]
    n = len(u["members"])
    for r in u["price"]:
        lines.append(f"| {r['design']} | {r['worst_lambda_max']:.4f} | "
                     f"{r['worst_x_f_nominal']:.1f} | {r['lambda_max_study_nominal']:.4f} / "
                     f"{r['x_f_study_nominal']:.1f} | {r.get('members_meeting_eqs_15_18', n)} of "
                     f"{n} |")
    return "\n".join(lines + ["", " ".join(u["text"])])


def _counts(s: dict) -> str:
    c = s["counts"]
    return (f"**{c['reproduced']} reproduced, {c['partly']} partly, {c['not']} not** (of "
            f"{sum(c.values())} published results, against {s['reference']})")


RENDERERS = {"counts": _counts, "verdicts": _verdict_table, "ranking": _ranking_table,
             "baseline": _baseline,
             "tradeoff": _tradeoff, "optima": _optima,
             "uncertain": _uncertain}


# what a study summary (the report stage's summary.json) holds at least
SUMMARY_KEYS = ("reference", "verdicts", "counts", "ranking", "baseline", "best_form")


def render(summary: dict) -> dict:
    """``{block name: text}`` for every block the README can hold.

    Raises
    ------
    InputError
        When ``summary`` is not a study summary (it lacks :data:`SUMMARY_KEYS`).
    """
    from ..core.errors import InputError

    missing = [k for k in SUMMARY_KEYS if not isinstance(summary, dict) or k not in summary]
    if missing:
        raise InputError(f"not a study summary (the report stage's summary.json): it has no "
                         f"{', '.join(missing)}")
    try:
        return {k: f(summary) + "\n" for k, f in RENDERERS.items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"not a study summary of this version: {type(exc).__name__} "
                         f"{exc}") from None


def blocks(text: str) -> dict:
    """The README's current blocks, ``{name: text}``."""
    return {m.group(2): m.group(3) for m in MARK.finditer(text)}


def update(readme, summary) -> bool:
    """Write the blocks of ``summary`` (a dict or a JSON file) into ``readme``; returns
    whether anything changed."""
    from ..io import read_json, write_text

    if not isinstance(summary, dict):
        summary = read_json(summary)
    readme = Path(readme)
    text = readme.read_text()
    new = render(summary)
    out = MARK.sub(lambda m: m.group(1) + new.get(m.group(2), m.group(3)) + m.group(4), text)
    if out != text:
        write_text(out, readme)
    return out != text
