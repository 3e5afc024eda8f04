"""Group A against group C: the trade-off form refitted with Table 3 in the objective."""

from gearwalk.definitions.paper import reference_from_input
from gearwalk.identification import Form, tradeoff
from gearwalk.io import read_json, start_job, write_csv
from gearwalk.presentation.plotting import tradeoff_figure

sm = snakemake  # noqa: F821
log = start_job(sm)
t = sm.params.tradeoff
r = read_json(sm.input.result)
form = Form.from_config(r["form"], r)
reference = reference_from_input(sm.input.reference)
table = tradeoff(form, r["values"], t["parameter"], t["values"], t["max_iterations"],
                 sm.params.search["fd_step"], sm.params.tolerances, threads=sm.threads,
                 reference=reference, table3=sm.params.evidence["table3"])
log.info("trade-off:\n%s", table.to_string())
write_csv(table, sm.output.table, index=False, float_format="%.6g")
tradeoff_figure(table, sm.output.figure, form.name,
                sm.params.evidence["limits"]["c_spearman"])
