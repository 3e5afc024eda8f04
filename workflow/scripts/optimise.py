"""One single-objective case: pattern search then Nelder-Mead (Section 5.1)."""

from dataclasses import replace

from gearwalk.analysis.optimisation import (
                            optimise,
                            problem_from_case,
                            references_from,
                            start_values,
)
from gearwalk.analysis.validation import read_baseline
from gearwalk.definitions.paper import optimum_table, reference_from_input
from gearwalk.definitions.parameters import resolve
from gearwalk.io import start_job, write_csv, write_parquet

sm = snakemake  # noqa: F821
log = start_job(sm)
name = sm.wildcards.case
case, s = sm.params.case, sm.params.settings
baseline = read_baseline(sm.input.baseline).criteria
reference = reference_from_input(sm.input.reference)
refs = references_from(s["references"], baseline, reference)
log.info("case %s: variables %s; references (%s) %s", name, case["variables"], s["references"], refs)
model = resolve(sm.params.model)
start = start_values(case, model)
problem = problem_from_case(case, sm.params.model, refs, sm.params.criteria,
                            threads=sm.threads, penalty=s["penalty"])
res = optimise(problem, start, s["pattern_search"], s["nelder_mead"], starts=s["starts"],
               seed=s["seed"], screen=s["screen"])
res = replace(res, case=name, baseline={"lambda_max": baseline["lambda_max"], "x_f": baseline["x_f"]})
write_parquet(res.history, sm.output.history,
              metadata={"stage": f"optimise {name}", "references": refs, "start": start,
                        "baseline": model})
res.write(sm.output.optimum)
write_csv(optimum_table(name, res.variables, res.criteria, baseline, reference), sm.output.table,
          index=False, float_format="%.6g")  # the paper's row only for the paper's cases
paper = reference.optima.get(name)
log.info("%s improvement %.2f %%%s, feasible %s", res.objective, res.improvement,
         f" ({reference.name} {paper['improvement']:.2f} %)" if paper else "", res.feasible)
