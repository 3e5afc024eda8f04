"""Fig. 12 (Pareto front with the baseline and the single-objective optima) and the HV history."""

import pandas as pd

from gearwalk.analysis.optimisation import read_optimum
from gearwalk.analysis.validation import read_baseline
from gearwalk.definitions.paper import reference_from_input
from gearwalk.io import read_parquet, start_job
from gearwalk.presentation.plotting import fig12, hypervolume_plot

sm = snakemake  # noqa: F821
log = start_job(sm)
front = read_parquet(sm.input.front)
optima = {c: read_optimum(p) for c, p in zip(sm.params.cases, sm.input.optima)}
fig12(front, optima, read_baseline(sm.input.baseline).criteria, sm.output.figure,
      reference_from_input(sm.input.reference))
hypervolume_plot(pd.read_csv(sm.input.hypervolume), sm.output.hypervolume)
