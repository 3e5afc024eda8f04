"""Robustness grid (Section 5.1.5): designs x runways x sink speeds, Figs. 9 and 10."""

from gearwalk.analysis.optimisation import read_optimum, references_from
from gearwalk.analysis.robustness import grid, heatmap_table, pareto_pick, sweeps
from gearwalk.analysis.validation import read_baseline
from gearwalk.core.errors import InputError
from gearwalk.definitions.paper import reference_from_input
from gearwalk.io import read_metadata, read_parquet, start_job, write_csv, write_parquet
from gearwalk.presentation.plotting import fig9, fig10, heatmap

sm = snakemake  # noqa: F821
log = start_job(sm)
r = sm.params.robustness
refs = references_from(sm.params.references, read_baseline(sm.input.baseline).criteria,
                       reference_from_input(sm.input.reference))
designs = {"baseline": {}}
for case, path in zip(sm.params.cases, sm.input.optima):
    designs[case] = read_optimum(path).variables
variables = read_metadata(sm.input.front)["settings"]["variables"]
pick = pareto_pick(read_parquet(sm.input.front), list(variables), refs["x_f0"])
if pick is not None:
    designs["pareto"] = pick
fd = r["figure_design"]
if fd not in designs:
    raise InputError(f"robustness.figure_design: {fd!r} has no design here (no Pareto solution "
                     f"stops within x_f0 = {refs['x_f0']:.1f} m); allowed: {', '.join(designs)}")
table = grid(designs, r["runways"], r["sink_speeds"], sm.params.model, sm.params.criteria,
             threads=sm.threads)
write_parquet(table, sm.output.grid,
              metadata={"stage": "robustness", "designs": designs, "references": refs})
series = sweeps(fd, designs[fd], r["runways"], r["sink_speeds"], sm.params.model)
write_parquet(series, sm.output.series, metadata={"stage": "robustness", "design": fd})
cells = heatmap_table(table)
heatmap(cells, sm.output.heatmap)
write_csv(cells, sm.output.heatmap_csv, float_format="%.6g")
fig9(series[series["sweep"] == "runway"], sm.output.fig9, design=fd)
fig10(series[series["sweep"] == "sink_speed"], sm.output.fig10, design=fd)
