"""Sensitivity: regression contributions, Table 3 comparison, Pareto-of-effects chart."""

import pandas as pd

from gearwalk.analysis.sensitivity import compare_with_paper, contributions
from gearwalk.definitions.paper import reference_from_input
from gearwalk.io import read_parquet, start_job, write_csv, write_json
from gearwalk.presentation.plotting import pareto_of_effects

sm = snakemake  # noqa: F821
log = start_job(sm)
s = sm.params.settings
df = read_parquet(sm.input.responses)
res = contributions(df, model=s["model"], bootstrap=s["bootstrap"],
                    confidence=s["confidence"], seed=s["seed"])  # ranges: df's metadata
log.info("samples used %d, left out (status not ok or non-finite) %d", res.n_used, res.n_left_out)
reference = reference_from_input(sm.input.reference)
wide, summary = compare_with_paper(res, reference)
summary.update({"n_used": res.n_used, "n_left_out": res.n_left_out, "warnings": res.warnings,
                "left_out_by_status": df.loc[df["status"] != "ok", "status"].value_counts().to_dict(),
                "fits": res.fits.to_dict("records"), "settings": s})
log.info("contributions [%%]:\n%s", res.table.round(2).to_string())
log.info("fits:\n%s", res.fits.to_string())
log.info("summary: %s", {k: summary[k] for k in ("our_top5", "same_top5", "spearman_average")})
write_csv(wide, sm.output.table, index_label="parameter", float_format="%.3f")
long = pd.concat({"contribution": res.table, "ci_low": res.ci_low, "ci_high": res.ci_high},
                 axis=1).stack(level=1, future_stack=True)
long.index.names = ["parameter", "response"]
write_csv(long.reset_index(), sm.output.long, index=False, float_format="%.3f")
write_csv(res.fits, sm.output.fits, index=False, float_format="%.5g")
write_json(summary, sm.output.summary)
pareto_of_effects(res, sm.output.figure, s["confidence"], reference)
