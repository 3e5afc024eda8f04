"""Tables 4-6 and Fig. 8: the three single-objective optima against the baseline."""

import pandas as pd

from gearwalk import simulate
from gearwalk.io import setup_logging, write_csv, write_parquet
from gearwalk.optimisation import read_optimum
from gearwalk.paper import optimum_table, reference_from_input
from gearwalk.plotting import fig8
from gearwalk.validation import read_baseline

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
baseline = read_baseline(sm.input.baseline).criteria
frames = {"baseline": simulate(sm.params.model, model=None).to_frame()}
tables = []
reference = reference_from_input(sm.input.reference)
for case, path in zip(sm.params.cases, sm.input.optima):
    opt = read_optimum(path)
    frames[case] = simulate({**sm.params.model, **opt.variables}, model=None).to_frame()
    t = optimum_table(case, opt.variables, opt.criteria, baseline, reference)
    t.insert(0, "case", case)
    t["feasible"] = [True] * (len(t) - 1) + [opt.feasible]
    tables.append(t)
series = pd.concat([f.assign(design=k) for k, f in frames.items()], ignore_index=True)
write_parquet(series, sm.output.series, metadata={"stage": "optima"})
write_csv(pd.concat(tables, ignore_index=True), sm.output.tables, index=False, float_format="%.6g")
fig8(series, sm.output.figure)
