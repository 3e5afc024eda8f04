"""Validation stage: baseline run, Table 2 comparison, Figs. 4 and 6."""

from gearwalk import criteria, simulate
from gearwalk.io import setup_logging, write_csv, write_json, write_parquet
from gearwalk.paper import table2
from gearwalk.plotting import fig4, fig6
from gearwalk.simulation import COLUMN_UNITS

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
result = simulate(sm.params.model)
crit = criteria(result, sm.params.criteria)
log.info("baseline: status %s, %d rows, criteria %s", result.status, len(result.series), crit)
write_parquet(result.to_frame(), sm.output.series, units=COLUMN_UNITS,
              metadata={"parameters": result.params, "criteria": crit, "stage": "validation"})
table = table2(crit)
log.info("Table 2:\n%s", table.to_string())
write_csv(table, sm.output.table2, index=False, float_format="%.6g")
write_json({"criteria": crit, "parameters": result.params}, sm.output.criteria)
frame = result.to_frame()
fig4({"this model": frame}, sm.output.fig4)
fig6(frame, sm.output.fig6, t_brake=result.params["t_brake"], settings=sm.params.criteria)
