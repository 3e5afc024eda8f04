"""Gather the identification: ranking of forms, residuals, the study model's fit, Fig. "Table 7 trend"."""

import pandas as pd

from gearwalk.identification import gather
from gearwalk.io import read_json, setup_logging, write_csv, write_json
from gearwalk.paper import reference_from_input
from gearwalk.plotting import table7_trend

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
results = [read_json(p) for p in sm.input.results]
residuals = {r["form"]: pd.read_csv(p) for r, p in zip(results, sm.input.residuals)}
secondary = {r["form"]: pd.read_csv(p) for r, p in zip(results, sm.input.secondary)}
reference = reference_from_input(sm.input.reference)
g = gather(results, residuals, secondary, sm.params.model, pd.read_csv(sm.input.conclusions),
           sm.params.tolerances, threads=sm.threads, reference=reference)
log.info("ranking:\n%s", g.ranking.to_string())
log.info("study model: %s", {k: v for k, v in g.summary["study_model"].items() if k != "secondary"})
write_csv(g.ranking, sm.output.ranking, index=False, float_format="%.6g")
write_csv(g.residuals, sm.output.residuals, index=False, float_format="%.6g")
write_csv(g.study_residuals, sm.output.study, index=False, float_format="%.6g")
write_json(g.summary, sm.output.summary)
table7_trend(g.residuals, g.study_residuals, sm.output.trend, reference)
