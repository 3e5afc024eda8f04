"""The reproduction report: one self-contained HTML file from the study's results.

Everything shown is read from the results (Parquet, CSV, JSON, PNG): tables of
the paper's numbers beside ours with the differences (Tables 2-7), every
figure (4, 6, 8, 9, 10, 12, the sensitivity bars, the robustness heat map),
the unpublished parameters and their calibration, where and why we differ, and
provenance (config hash, package versions, git revision, stage run times).
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import platform
import subprocess
from importlib import metadata
from pathlib import Path

import pandas as pd

from .paper import OPTIMA, REFERENCES

PACKAGES = ("gearwalk", "numpy", "scipy", "pandas", "pyarrow", "numba", "pymoo", "matplotlib",
            "snakemake")

SECTIONS = ("Table 2", "Table 3", "Table 4", "Table 5", "Table 6", "Table 7", "Fig. 4", "Fig. 6",
            "Fig. 8", "Fig. 9", "Fig. 10", "Fig. 12", "sensitivity bars")

CSS = """body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.2em;font-size:13px}
td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}
img{max-width:100%;border:1px solid #ddd;margin:0.3em 0}
.note{background:#fff8e0;border-left:4px solid #e0b000;padding:0.5em 1em}
code{background:#f3f3f3;padding:0 3px}"""


def _img(path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode()
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(Path(path).name)}">'


def _table(df: pd.DataFrame, digits=4, index=False) -> str:
    return df.to_html(index=index, float_format=lambda v: f"{v:.{digits}g}", border=0,
                      na_rep="")


def _git_revision(root) -> str:
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        rev = out.stdout.strip() or "unknown"
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return rev + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(config: dict, benchmarks, root=".") -> dict:
    """Config hash, package versions, git revision and stage run times."""
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            versions[p] = "not installed"
    times = []
    for f in sorted(benchmarks):
        b = pd.read_csv(f, sep="\t")
        times.append({"stage": Path(f).stem, "wall_s": float(b["s"].iloc[-1]),
                      "cpu_s": float(b["cpu_time"].iloc[-1]), "max_rss_MB": float(b["max_rss"].iloc[-1])})
    text = json.dumps(config, sort_keys=True)
    return {"config_sha256": hashlib.sha256(text.encode()).hexdigest(), "versions": versions,
            "git": _git_revision(root), "python": platform.python_version(),
            "machine": f"{platform.machine()}, {platform.system()}",
            "stage_times": pd.DataFrame(times), "config": config}


def differences(inp: dict) -> list[str]:
    """Plain statements of where our results differ from the paper, with numbers."""
    out = []
    t2 = pd.read_csv(inp["table2"])
    worst = t2.loc[t2["error_vs_paper_model_pct"].abs().idxmax()]
    out.append(f"Table 2: every quantity is within {abs(worst['error_vs_paper_model_pct']):.1f} % of "
               f"the paper's model (largest: {worst['quantity']}). The calibration cannot match "
               "x_f and the 0.83 slip overshoot together: the overshoot needs a slow pressure "
               "path (valve lag), which also makes steady braking oscillate and lengthens x_f.")
    summ = json.loads(Path(inp["ident_summary"]).read_text())
    sm = summ["study_model"]
    out.append(f"Identification: the study's model meets {sm['n_met']} of {sm['n_targets']} "
               f"published targets (worst {sm['worst']}); Table 7 trend ratio {sm['ratio']:.3f} "
               f"(paper 0.736), Spearman {sm['spearman']:.2f}. Of the paper's statements on "
               f"amplitudes and feasibility it meets {sm['n_secondary_met']} of "
               f"{sm['n_secondary']} (worst {sm['secondary_worst']}).")
    best = summ["ranking"][0]
    if best["at_bound"]:
        out.append(f"Identification: {best['at_bound']} of the best form ({best['form']}) "
                   "sits on its bound.")
    base = json.loads(Path(inp["baseline"]).read_text())["criteria"]
    out.append(f"STFT references of our baseline: A_lambda_max0 = {base['A_lambda_max']:.4f} rad "
               f"(paper {REFERENCES['A_lambda_max0']}), A_Mb_max0 = {base['A_Mb_max']:.0f} N m "
               f"(paper {REFERENCES['A_Mb_max0']:.0f}). Our largest amplitudes come from the "
               "low-speed skid cycles at the end of the run, where the sampled anti-skid loop "
               "is unstable, not from the brake onset as in the paper.")
    s = json.loads(Path(inp["sensitivity_summary"]).read_text())
    out.append(f"Table 3: our five most influential parameters are {', '.join(s['our_top5'])}; "
               f"{'the same as' if s['same_top5'] else 'not the same as'} the paper's five "
               f"({len(s['top5_overlap'])} in common); Spearman rank correlation of the average "
               f"column {s['spearman_average']:.2f}. In our model lambda_max is dominated by "
               "k_lambda (the static strut deflection under the braking force).")
    for case in OPTIMA:
        o = json.loads(Path(inp["optima"][case]).read_text())
        out.append(f"{case}: lambda_max reduced by {o['lambda_improvement_pct']:.1f} % (paper "
                   f"{OPTIMA[case]['improvement']} %), x_f {o['criteria']['x_f']:.1f} m "
                   f"(paper {OPTIMA[case]['x_f']} m), feasible {o['feasible']}.")
    front = pd.read_parquet(inp["front"])
    if len(front):
        out.append(f"Pareto front: {len(front)} solutions (paper 9), x_f {front['x_f'].min():.1f}-"
                   f"{front['x_f'].max():.1f} m, lambda_max {front['lambda_max'].min():.4f}-"
                   f"{front['lambda_max'].max():.4f} rad (paper 456.1-506.3 m, 0.0539-0.0732 rad); "
                   "our run adds the constraint x_f <= 1.25 x_f0 (see config nsga2.x_f_limit).")
    return out


def build_report(inp: dict, out_path, config: dict, root=".") -> None:
    """Write the self-contained HTML report.

    Parameters
    ----------
    inp : dict
        Paths of the results: ``table2 baseline ident_ranking ident_summary ident_study
        ident_trend ensemble
        fig4 fig6 sensitivity_table sensitivity_fits sensitivity_summary sensitivity_figure
        design optima (dict) tables4_6 fig8 front table7 hypervolume fig12 hv_figure grid
        heatmap heatmap_csv fig9 fig10 benchmarks (list)``.
    out_path : path-like
        HTML file to write.
    config : dict
        The study configuration (shown and hashed).
    root : path-like
        Project root, for the git revision.
    """
    prov = provenance(config, inp["benchmarks"], root)
    h = [f"<!doctype html><html><head><meta charset='utf-8'><title>gearwalk reproduction report"
         f"</title><style>{CSS}</style></head><body>",
         "<h1>gearwalk: reproduction of the gear-walk suppression study</h1>",
         "<p>Every number and figure below is read from the Parquet/CSV/JSON results of the "
         "Snakemake workflow. Paper numbers are beside ours with the difference.</p>"]
    h.append("<h2>Where and why we differ</h2><div class='note'><ul>")
    h += [f"<li>{html.escape(d)}</li>" for d in differences(inp)]
    h.append("</ul></div>")

    h.append("<h2>Table 2: validation of the baseline</h2>")
    h.append(_table(pd.read_csv(inp["table2"])))
    h.append("<h3>Fig. 4: baseline response</h3>" + _img(inp["fig4"]))
    h.append("<h3>Fig. 6: STFT of gear walk and brake torque</h3>" + _img(inp["fig6"]))

    h.append("<h2>Identification of the unpublished parts (calibration)</h2>")
    h.append("<p>Each model form (options and free unpublished values) is fitted to the 28 "
             "published targets (Table 2 and the twelve designs of Tables 4-7); ranking:</p>")
    h.append(_table(pd.read_csv(inp["ident_ranking"]).drop(columns=["description"])))
    h.append("<h3>The study model's residuals</h3>" + _table(pd.read_csv(inp["ident_study"])))
    h.append("<h3>Fig. Table 7 trend</h3>" + _img(inp["ident_trend"]))
    h.append("<h3>Ensemble of admissible calibrations</h3>" + _table(pd.read_csv(inp["ensemble"])))

    design = json.loads(Path(inp["design"]).read_text())
    h.append("<h2>Table 3: sensitivity contributions [%]</h2>")
    h.append("<p>Optimal Latin hypercube of " + str(design["n_samples"]) + " samples: "
             + html.escape(json.dumps({"design": design["design"], "plain random LHS":
                                       design["random_lhs"]}, default=float)) + "</p>")
    t3 = pd.read_csv(inp["sensitivity_table"])
    h.append(_table(t3, 4))
    h.append("<h3>Response-surface fits</h3>" + _table(pd.read_csv(inp["sensitivity_fits"])))
    h.append("<h3>Sensitivity bars (Pareto of effects)</h3>" + _img(inp["sensitivity_figure"]))

    t46 = pd.read_csv(inp["tables4_6"])
    for case, meta in OPTIMA.items():
        o = json.loads(Path(inp["optima"][case]).read_text())
        h.append(f"<h2>Table {meta['table']}: {case} optimisation</h2>")
        h.append(f"<p>References ({html.escape(o['references']['source'])}): "
                 f"{html.escape(json.dumps({k: v for k, v in o['references'].items() if k != 'source'}))}"
                 f"; feasible: {o['feasible']}; {o['evaluations']} evaluations.</p>")
        h.append(_table(t46[t46["case"] == case].drop(columns="case")))
    h.append("<h3>Fig. 8: the three optima against the baseline</h3>" + _img(inp["fig8"]))

    h.append("<h2>Table 7: Pareto set (NSGA-II)</h2>")
    h.append(_table(pd.read_csv(inp["table7"])))
    h.append("<h3>Fig. 12: Pareto front</h3>" + _img(inp["fig12"]))
    h.append("<h3>Hypervolume per generation</h3>" + _img(inp["hv_figure"]))

    h.append("<h2>Robustness (Section 5.1.5)</h2>")
    h.append(_img(inp["heatmap"]))
    h.append(pd.read_csv(inp["heatmap_csv"], header=[0, 1], index_col=0).to_html(
        float_format=lambda v: f"{v:.4g}", border=0))
    h.append("<h3>Fig. 9: runway surfaces</h3>" + _img(inp["fig9"]))
    h.append("<h3>Fig. 10: sink speeds</h3>" + _img(inp["fig10"]))

    h.append("<h2>Provenance</h2>")
    h.append(f"<p>git revision <code>{html.escape(prov['git'])}</code>; config sha256 "
             f"<code>{prov['config_sha256']}</code>; Python {prov['python']} on "
             f"{html.escape(prov['machine'])}.</p>")
    h.append(_table(pd.DataFrame([prov["versions"]])))
    st = prov["stage_times"]
    if len(st):
        h.append(f"<h3>Stage run times (Snakemake benchmarks; sum {st['wall_s'].sum():.1f} s of "
                 f"job wall time)</h3>" + _table(st, 4))
    h.append("<h3>Configuration</h3><pre>" + html.escape(json.dumps(config, indent=1)) + "</pre>")
    h.append("<p>Sections: " + ", ".join(SECTIONS) + ".</p></body></html>")
    from .io import write_text

    write_text("\n".join(h), out_path)
