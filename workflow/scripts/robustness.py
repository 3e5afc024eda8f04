"""Robustness grid (Section 5.1.5): designs x runways x sink speeds, Figs. 9 and 10."""

import itertools

import pandas as pd

from gearwalk import simulate, simulate_batch
from gearwalk.criteria import CRITERIA_UNITS
from gearwalk.io import read_json, read_parquet, setup_logging, write_csv, write_parquet
from gearwalk.optimisation import references_from
from gearwalk.parameters import resolve
from gearwalk.plotting import fig9, fig10, heatmap
from gearwalk.simulation import COLUMN_UNITS

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
r = sm.params.robustness
model = resolve(sm.params.model)  # the baseline's runway and sink speed for the sweeps
baseline = read_json(sm.input.baseline)["criteria"]
refs = references_from(sm.params.references, baseline)
designs = {"baseline": {}}
for case, path in zip(sm.params.cases, sm.input.optima):
    designs[case] = read_json(path)["variables"]
front = read_parquet(sm.input.front)
# Pareto pick: the lowest lambda_max among front solutions with x_f <= x_f0
ok = front[front["x_f"] <= refs["x_f0"]]
if len(ok):
    pick = ok.loc[ok["lambda_max"].idxmin()]
    designs["pareto"] = {k: float(pick[k]) for k in ("K_p", "K_I", "K_D", "b")}
    log.info("Pareto pick (lowest lambda_max with x_f <= x_f0 = %.1f m): %s", refs["x_f0"],
             designs["pareto"])
else:
    log.info("no Pareto solution has x_f <= x_f0 = %.1f m: no Pareto design in the grid", refs["x_f0"])
cells = list(itertools.product(designs, r["runways"], r["sink_speeds"]))
over = [{**designs[d], "runway": rw, "sink_speed": float(v)} for d, rw, v in cells]
res = simulate_batch(over, base=sm.params.model, settings=sm.params.criteria, threads=sm.threads)
grid = pd.concat([pd.DataFrame(cells, columns=["design", "runway", "sink_speed"]), res], axis=1)
log.info("grid: %d runs, status %s", len(grid), grid["status"].value_counts().to_dict())
write_parquet(grid, sm.output.grid, units={**CRITERIA_UNITS, "sink_speed": "m/s"},
              metadata={"stage": "robustness", "designs": designs, "references": refs})
fd = r["figure_design"] if r["figure_design"] in designs else "baseline"
frames = []
for rw in r["runways"]:
    frames.append(simulate({**sm.params.model, **designs[fd], "runway": rw}).to_frame()
                  .assign(design=fd, sweep="runway", runway=rw,
                          sink_speed=model["sink_speed"]))
for v in r["sink_speeds"]:
    frames.append(simulate({**sm.params.model, **designs[fd], "sink_speed": float(v)}).to_frame()
                  .assign(design=fd, sweep="sink_speed", runway=model["runway"],
                          sink_speed=float(v)))
series = pd.concat(frames, ignore_index=True)
write_parquet(series, sm.output.series, units=COLUMN_UNITS, metadata={"stage": "robustness", "design": fd})
table = heatmap(grid, sm.output.heatmap)
write_csv(table, sm.output.heatmap_csv, float_format="%.6g")
fig9(series[series["sweep"] == "runway"], sm.output.fig9, design=fd)
fig10(series[series["sweep"] == "sink_speed"], sm.output.fig10, design=fd)
