"""The reproduction report: one self-contained HTML file from the study's results.

Everything shown is read from the results (Parquet, CSV, JSON, PNG). The page
opens with the verdict: each published result, the paper's value, ours, the
difference and whether it is reproduced (by the tolerances stated beside the
table), then a table of contents; then the identification of the unpublished
parts, Tables 2-7 with the paper's numbers beside ours, every figure (embedded),
an interactive Pareto front (inline SVG and script, works offline), the
robustness claims, where and why we differ, and provenance. The HTML comes from
a Jinja2 template (``templates/report.html.j2``).
"""

from __future__ import annotations

import base64
import json
from pathlib import Path

import pandas as pd

from ..core.formatting import fmt
from ..definitions.paper import PAPER, Reference
from .labels import header
from .prose import (
    RANKING_WORDS,
    case_summaries,
    contributions_table,
    differences,
    pareto_data,
    residuals_shown,
    robust_summary,
    spread_pick,
    uncertain_summary,
)
from .provenance import config_differences, provenance
from .regime import regime_banner
from .verdicts import RULES, TOL, robustness_claims, tally, verdicts

__all__ = ["build_report", "load_results", "study_summary", "image", "table_data"]


def image(path) -> dict:
    """A PNG as the template embeds it: ``{"src": data URI, "width": half its pixel width
    (the figures are 200 dpi), "alt"}``."""
    path = Path(path)
    raw = path.read_bytes()
    width = int.from_bytes(raw[16:20], "big") if raw[:8] == b"\x89PNG\r\n\x1a\n" else 0
    return {"src": "data:image/png;base64," + base64.b64encode(raw).decode(),
            "width": width // 2 or None, "alt": path.stem}


def table_data(df: pd.DataFrame, index: bool = False, digits: int = 4) -> dict:
    """A table as the template's ``table`` macro draws it: ``{"head", "rows"}`` of text
    (numbers through :func:`gearwalk.core.formatting.fmt`, escaped by the template; the
    headers in words with units, :func:`gearwalk.presentation.labels.header`)."""
    df = df.reset_index() if index else df
    return {"head": [header(c) for c in df.columns],
            "rows": [[fmt(v, digits, escape=False) for v in row]
                     for row in df.itertuples(index=False)]}


def load_results(inp: dict) -> dict:
    """Read every result the report shows (``inp``: :func:`build_report`'s)."""
    from ..analysis.optimisation import read_optimum
    from ..analysis.validation import read_baseline
    from ..io import read_json, read_parquet

    baseline = read_baseline(inp["baseline"])
    d = {"table2": pd.read_csv(inp["table2"]),
         "baseline": baseline.criteria, "baseline_params": baseline.params,
         "identification": read_json(inp["ident_summary"]),
         "ranking": pd.read_csv(inp["ident_ranking"]),
         "study_residuals": pd.read_csv(inp["ident_study"]),
         "ensemble": pd.read_csv(inp["ensemble"]).to_dict("records"),
         "sensitivity": read_json(inp["sensitivity_summary"]),
         "contributions_long": pd.read_csv(inp["sensitivity_long"]),
         "fits": pd.read_csv(inp["sensitivity_fits"]),
         "gsa_agreement": pd.read_csv(inp["gsa_agreement"]),
         "gsa_summary": read_json(inp["gsa_summary"]),
         "design": read_json(inp["design"]),
         "optima": {c: read_optimum(p) for c, p in inp["optima"].items()},
         "paper_optima": {c: read_json(p) for c, p in (inp.get("paper_optima") or {}).items()},
         "groups": (pd.read_csv(inp["ident_groups"]) if inp.get("ident_groups")
                    else pd.DataFrame()),
         "tradeoff": (pd.read_csv(inp["ident_tradeoff"]) if inp.get("ident_tradeoff")
                      else pd.DataFrame()),
         "tables4_6": pd.read_csv(inp["tables4_6"]),
         "front": read_parquet(inp["front"]),
         "table7": pd.read_csv(inp["table7"]),
         "grid": read_parquet(inp["grid"]),
         "heatmap": pd.read_csv(inp["heatmap_csv"], header=[0, 1], index_col=0)}
    d["robustness_design"] = read_parquet(inp["robustness_series"]).attrs.get("design",
                                                                            "feedforward")
    if inp.get("robust_picks"):
        d["robust_picks"] = pd.read_csv(inp["robust_picks"])
    if inp.get("uncertain_price"):
        d["uncertain_price"] = pd.read_csv(inp["uncertain_price"])
        d["uncertain"] = read_json(inp["uncertain_optimum"])
    d["robustness_claims"] = robustness_claims(d["grid"], d["robustness_design"])
    return d


def build_report(inp: dict, out_path, config: dict, root=".",
                 reference: Reference = PAPER, summary_path=None,
                 paper_config: dict | None = None, warnings=()) -> None:
    """Write the self-contained HTML report (every element from the Jinja2 template
    ``templates/report.html.j2``; this function hands it data only).

    Parameters
    ----------
    inp : dict
        Paths of the results (the ``report`` rule's named inputs; ``optima`` a
        ``{case: path}`` dict, ``benchmarks`` a list).
    out_path : path-like
        HTML file to write.
    config : dict
        The study configuration (shown, hashed, compared with the paper's settings).
    root : path-like
        Project root, for the git revision.
    reference : Reference
        What the results are compared with.
    summary_path : path-like, optional
        Where to write the summary of the headline results (:func:`study_summary`).
    paper_config : dict, optional
        The paper's study configuration (``config/config.yaml`` with the schema's defaults):
        every key the study's differs in is listed in the report's banner.
    warnings : sequence of str
        The config's plausibility warnings (:func:`gearwalk.app.config.plausibility_warnings`),
        shown in a banner.
    """
    import jinja2

    from ..io import write_json, write_text

    d = load_results(inp)
    env = jinja2.Environment(loader=jinja2.PackageLoader("gearwalk", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]))
    env.filters["fmt"] = lambda v, digits=4: fmt(v, digits, escape=False)
    env.globals["table_data"] = table_data
    figs = {k: image(v) for k, v in inp.items() if isinstance(v, str) and v.endswith(".png")}
    prov = provenance(config, inp["benchmarks"], root)
    ranking = d["ranking"].drop(columns=[c for c in (
        "description", "values", "C_spearman", "D_frequencies", "D_missed", "B_worst")
        if c in d["ranking"].columns])
    sec = pd.DataFrame(d["identification"]["study_model"]["secondary"])
    robust = None
    if "robust_picks" in d:
        wide, text = robust_summary(d["robust_picks"])
        robust = {"text": text, "table": wide}
    uncertain = None
    if "uncertain_price" in d:
        uncertain = {"text": " ".join(uncertain_summary(d["uncertain_price"], d["uncertain"])),
                     "conditions": ", ".join("/".join(map(str, c))
                                             for c in d["uncertain"].get("conditions", [])),
                     "table": d["uncertain_price"]}
    rows, paras = verdicts(d, reference), differences(d, reference)
    t2 = d["table2"]
    if not reference.is_paper:  # the columns say whose numbers they are
        t2 = t2.rename(columns={"paper_model": reference.name,
                                "paper_prototype": f"{reference.name}: prototype",
                                "error_vs_paper_model_pct": f"error vs {reference.name} [%]"})
        t2 = t2.dropna(axis=1, how="all")
    page = env.get_template("report.html.j2").render(
        robust=robust, uncertain=uncertain,
        table2=t2, own_cases=case_summaries(d["optima"], d["baseline"]),
        results_dir=str(config.get("results_dir", "results")).rstrip("/"),
        reference=reference, banner=config_differences(config, paper_config),
        warnings=list(warnings), verdicts=rows, counts=tally(rows),
        rules=RULES, regime=regime_banner(d, reference), why_ids={x["id"] for x in paras},
        tol=TOL, d=d, figs=figs, differences=paras, prov=prov,
        ranking=ranking, descriptions=d["ranking"][["form", "description", "values"]],
        ranking_groups=d["ranking"][[c for c in RANKING_WORDS if c in d["ranking"].columns]]
        .rename(columns=RANKING_WORDS),
        study_residuals=residuals_shown(d["study_residuals"]),
        secondary=sec.drop(columns=["two_sided"]) if len(sec) else sec,
        ensemble=pd.DataFrame(d["ensemble"]),
        contributions=contributions_table(d["contributions_long"], reference),
        fits=d["fits"][["response", "model", "r2", "r2_linear", "r2_quadratic", "n_used"]],
        gsa=d["gsa_agreement"].drop(columns=["top5_gsa"]),
        tables4_6=d["tables4_6"],
        table7_paper=d["table7"][d["table7"]["source"] != "this model"],
        table7_ours=spread_pick(d["front"])[["K_p", "K_I", "K_D", "b", "lambda_max", "x_f"]],
        pareto=json.dumps(pareto_data(d["front"], reference, d["baseline"])),
        heatmap=d["heatmap"], stage_times=prov["stage_times"],
        elapsed_s=prov.get("elapsed_s"))
    write_text(page, out_path)
    if summary_path is not None:
        write_json(study_summary(d, reference, prov["stage_times"], prov.get("elapsed_s")),
                   summary_path)


def study_summary(d: dict, reference: Reference = PAPER, stage_times=None,
                  elapsed_s: float | None = None) -> dict:
    """The study's headline results as plain values (``summary.json`` beside the report,
    from which the README's numbers are written: ``python -m gearwalk readme``)."""
    rows = verdicts(d, reference)
    rank = d["ranking"]
    cols = [c for c in ("rank", "form", "groups_met", "n_met", "n_targets", "B_statements",
                        "B_designs_feasible", "C_min_spearman", "C_gains_lambda_pct",
                        "D_frequencies", "J_all", "worst", "values", "ties") if c in rank.columns]
    out = {"reference": reference.name,
           "verdicts": [{k: (v if isinstance(v, str) else fmt(v)) for k, v in r.items()}
                        for r in rows],
           "ranking": json.loads(rank[cols].to_json(orient="records")),
           "best_form": d["identification"].get("best_form"),
           "baseline": {k: d["baseline"][k] for k in ("x_f", "sigma_max", "lambda_max",
                                                      "M_b_max", "A_lambda_max", "A_Mb_max")},
           "counts": {v: sum(r["verdict"] == v for r in rows)
                      for v in ("reproduced", "partly", "not")}}
    if stage_times is not None and len(stage_times):
        out["job_time_s"] = float(stage_times["wall_s"].sum())
    if elapsed_s is not None:
        out["elapsed_s"] = float(elapsed_s)
    trade = d.get("tradeoff")
    if trade is not None and len(trade):
        keep = [c for c in trade.columns if c in ("parameter", "value", "fitted", "J_A", "n_met",
                                                  "meets_A", "worst", "B_statements",
                                                  "B_designs_feasible", "gains_lambda",
                                                  "min_spearman") or c.startswith("spearman_")]
        out["tradeoff"] = json.loads(trade[keep].to_json(orient="records"))
    t = d.get("tables4_6")
    if t is not None and len(t):
        out["optima"] = json.loads(t.to_json(orient="records"))
    u = d.get("uncertain_price")
    if u is not None and len(u):
        info = d.get("uncertain", {})
        out["uncertain"] = {"members": info.get("members", []),
                            "conditions": info.get("conditions", []),
                            "price": json.loads(u.to_json(orient="records")),
                            "text": uncertain_summary(u, info)}
    return out
