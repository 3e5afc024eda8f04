"""Gather the identification: forms ranked by the groups of evidence they meet, the study
model's own score, the chosen form as a parameter set file, Fig. "Table 7 trend"."""

import pandas as pd

from gearwalk.definitions.paper import reference_from_input
from gearwalk.identification import evaluate_groups, gather, group_rows, parameter_set_of
from gearwalk.io import read_json, start_job, write_csv, write_json
from gearwalk.presentation.plotting import table7_trend

sm = snakemake  # noqa: F821
log = start_job(sm)
results = [read_json(p) for p in sm.input.results]
residuals = {r["form"]: pd.read_csv(p) for r, p in zip(results, sm.input.residuals)}
secondary = {r["form"]: pd.read_csv(p) for r, p in zip(results, sm.input.secondary)}
reference = reference_from_input(sm.input.reference)
evidence = sm.params.evidence
study = evaluate_groups(sm.params.model, sm.params.tolerances, evidence["table3"],
                        sm.params.criteria, threads=sm.threads, reference=reference,
                        limits=evidence["limits"])
study = {k: v for k, v in study.items() if k not in ("residuals", "secondary")}
g = gather(results, residuals, secondary, sm.params.model, pd.read_csv(sm.input.conclusions),
           sm.params.tolerances, threads=sm.threads, reference=reference, study_groups=study)
if sm.input.tradeoff:
    g.summary["tradeoff"] = pd.read_csv(sm.input.tradeoff).to_dict("records")
log.info("ranking:\n%s", g.ranking.to_string())
log.info("study model: groups met %s", study["met"])
write_csv(g.ranking, sm.output.ranking, index=False, float_format="%.6g")
write_csv(group_rows(results, study), sm.output.groups, index=False, float_format="%.6g")
write_csv(g.residuals, sm.output.residuals, index=False, float_format="%.6g")
write_csv(g.study_residuals, sm.output.study, index=False, float_format="%.6g")
write_json(g.summary, sm.output.summary)
best = next(r for r in results if r["form"] == g.summary["best_form"])
parameter_set_of(best, reference.name, study="this study").write(sm.output.parameter_set)
table7_trend(g.residuals, g.study_residuals, sm.output.trend, reference)
