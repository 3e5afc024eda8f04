"""Validation stage: baseline run, Table 2 comparison, Figs. 4 and 6."""

from gearwalk.analysis.validation import run_baseline, table2
from gearwalk.definitions.paper import reference_from_input
from gearwalk.io import start_job, write_csv, write_parquet
from gearwalk.runplots import fig4, fig6

sm = snakemake  # noqa: F821
log = start_job(sm)
result, baseline = run_baseline(sm.params.model, sm.params.criteria)
log.info("baseline: status %s, %d rows, criteria %s", result.status, len(result.series),
         baseline.criteria)
frame = result.to_frame()
write_parquet(frame, sm.output.series, metadata={"stage": "validation", **baseline.to_dict()})
table = table2(baseline.criteria, reference_from_input(sm.input.reference))
log.info("Table 2:\n%s", table.to_string())
write_csv(table, sm.output.table2, index=False, float_format="%.6g")
baseline.write(sm.output.criteria)
fig4({"this model": frame}, sm.output.fig4)
fig6(frame, sm.output.fig6, t_brake=result.params["t_brake"], settings=sm.params.criteria)
