"""One single-objective case: pattern search then Nelder-Mead (Section 5.1)."""

from gearwalk.criteria import CRITERIA_UNITS
from gearwalk.io import read_json, setup_logging, write_csv, write_json, write_parquet
from gearwalk.optimisation import Problem, optimise, references_from
from gearwalk.paper import OPTIMA, optimum_table
from gearwalk.parameters import ParameterError, resolve, units

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
name = sm.wildcards.case
case, s = sm.params.case, sm.params.settings
baseline = read_json(sm.input.baseline)["criteria"]
refs = references_from(s["references"], baseline)
log.info("case %s: variables %s; references (%s) %s", name, case["variables"], s["references"], refs)
model = resolve(sm.params.model)
start = {}
for k in case["variables"]:
    v = case.get("start", {}).get(k, model[k])
    if v is None:
        raise ParameterError(f"optimisation.cases.{name}.start.{k}: the baseline has no value; "
                             "give a start value")
    start[k] = v
problem = Problem(case["variables"], sm.params.model, refs, sm.params.criteria,
                  threads=sm.threads, penalty=s["penalty"])
res = optimise(problem, start, s["pattern_search"], s["nelder_mead"], starts=s["starts"],
               seed=s["seed"], screen=s["screen"], log=log)
improvement = 100.0 * (1.0 - res.criteria["lambda_max"] / baseline["lambda_max"])
write_parquet(res.history, sm.output.history, units={**units(), **CRITERIA_UNITS},
              metadata={"stage": f"optimise {name}", "references": refs, "start": start,
                        "baseline": model})
write_json({"case": name, "variables": res.variables, "criteria": res.criteria,
            "feasible": res.feasible, "references": refs, "start": start,
            "lambda_improvement_pct": improvement, "evaluations": len(res.history),
            "baseline": {"lambda_max": baseline["lambda_max"], "x_f": baseline["x_f"]},
            "paper": OPTIMA[name]}, sm.output.optimum)
write_csv(optimum_table(name, res.variables, res.criteria, baseline), sm.output.table,
          index=False, float_format="%.6g")
log.info("lambda_max improvement %.2f %% (paper %.2f %%), feasible %s", improvement,
         OPTIMA[name]["improvement"], res.feasible)
