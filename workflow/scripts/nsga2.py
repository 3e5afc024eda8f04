"""NSGA-II on [x_f, lambda_max] (Section 5.2), checkpointed every few seconds (resumable)."""

from pathlib import Path

from gearwalk.analysis.optimisation import Problem, read_optimum, references_from
from gearwalk.analysis.pareto import (
    NSGA2_CONSTRAINTS,
    check_x_f_limit,
    nsga2_constraints,
    require_front,
    run_nsga2,
)
from gearwalk.analysis.validation import read_baseline
from gearwalk.core.errors import InputError
from gearwalk.definitions.paper import reference_from_input, table7
from gearwalk.definitions.parameters import resolve
from gearwalk.io import start_job, write_csv, write_parquet

sm = snakemake  # noqa: F821
log = start_job(sm)
# resumable: a killed run goes on from here (removed when the run ends)
checkpoint = Path(sm.output.front).with_name("checkpoint.parquet")
s = sm.params.nsga2
baseline = read_baseline(sm.input.baseline).criteria
if baseline["t_stop"] >= s["t_max"]:  # every run would end unfinished: an empty front
    raise InputError(f"nsga2.t_max: value {s['t_max']:g} s; the baseline stops only at t = "
                     f"{baseline['t_stop']:.1f} s, so every design would be infeasible; "
                     "allowed: a t_max beyond the baseline's stop (the paper study: 30 s)")
reference = reference_from_input(sm.input.reference)
refs = references_from(sm.params.references, baseline, reference)
check_x_f_limit("nsga2.x_f_limit", s["x_f_limit"], refs["x_f0"], resolve(sm.params.model))
seed_values = read_optimum(sm.input.center[0]).variables if sm.input.center else {}
center = {k: seed_values.get(k, (lo + hi) / 2) for k, (lo, hi) in s["variables"].items()}
constraints = nsga2_constraints(s["x_f_limit"], s.get("constraints") or NSGA2_CONSTRAINTS)
problem = Problem(s["variables"], {**sm.params.model, "t_max": s["t_max"]}, refs,
                  sm.params.criteria, threads=sm.threads, penalty=sm.params.penalty,
                  constraints=constraints)
log.info("NSGA-II: pop %d, %d generations, seed %d, around %s", s["pop_size"], s["generations"],
         s["seed"], center)
res = run_nsga2(problem, center, pop_size=s["pop_size"], generations=s["generations"],
                seed=s["seed"], init_spread=s["init_spread"], checkpoint=checkpoint)
require_front(res, "nsga2")
log.info("front: %d solutions, x_f %.1f-%.1f m, lambda_max %.4f-%.4f rad; resumed from %d",
         len(res.front), res.front["x_f"].min(), res.front["x_f"].max(),
         res.front["lambda_max"].min(), res.front["lambda_max"].max(), res.resumed_from)
meta = {"stage": "nsga2", "references": refs, "settings": s, "center": center}
write_parquet(res.front, sm.output.front, metadata=meta)
write_parquet(res.evaluations, sm.output.evaluations, metadata=meta)
write_csv(table7(res.front, baseline, reference), sm.output.table7, index=False,
          float_format="%.6g")
write_csv(res.hypervolume, sm.output.hypervolume, index=False, float_format="%.6g")
