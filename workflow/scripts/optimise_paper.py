"""One single-objective case with the paper's optimiser (MATLAB's patternsearch, then
fminsearch, emulated): each constraint handling of the config, from the one start."""

import pandas as pd

from gearwalk.analysis.optimisation import problem_from_case, references_from, start_values
from gearwalk.analysis.paper_search import optimise_as_paper
from gearwalk.analysis.validation import read_baseline
from gearwalk.definitions.paper import reference_from_input
from gearwalk.definitions.parameters import resolve
from gearwalk.io import start_job, write_json, write_parquet

sm = snakemake  # noqa: F821
log = start_job(sm)
name = sm.wildcards.case
case, s = sm.params.case, sm.params.paper
baseline = read_baseline(sm.input.baseline).criteria
reference = reference_from_input(sm.input.reference)
refs = references_from(sm.params.references, baseline, reference)
model = resolve(sm.params.model)
start = start_values(case, model)
out, hist = {"case": name, "start": start, "references": refs, "variants": {}}, []
for variant in s["constraints"]:
    problem = problem_from_case(case, sm.params.model, refs, sm.params.criteria,
                                threads=sm.threads)
    res = optimise_as_paper(problem, start, variant, s["max_evaluations"], s["mesh_tolerance"],
                            s.get("fminsearch_evaluations"))
    o = res.objective
    out["variants"][variant] = {
        "variables": res.variables, "criteria": res.criteria, "feasible": res.feasible,
        "improvement_pct": 100.0 * (1.0 - res.criteria[o] / refs[f"{o}0"]),
        "lambda_improvement_pct": 100.0 * (1.0 - res.criteria["lambda_max"]
                                           / refs["lambda_max0"]),
        "evaluations": int(len(res.history)), **res.starts[0]}
    hist.append(res.history.assign(variant=variant))
    log.info("%s, %s: %s %.2f %% better, x_f %.1f m, feasible %s, variables %s (%d "
             "evaluations)", name, variant, o, out["variants"][variant]["improvement_pct"],
             res.criteria["x_f"], res.feasible, res.variables, len(res.history))
write_parquet(pd.concat(hist, ignore_index=True), sm.output.history,
              metadata={"stage": f"optimise_paper {name}", "references": refs, "start": start})
write_json(out, sm.output.optimum)
