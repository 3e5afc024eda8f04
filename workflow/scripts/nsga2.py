"""NSGA-II on [x_f, lambda_max] (Section 5.2), checkpointed every generation."""

from gearwalk.io import setup_logging, write_csv, write_parquet
from gearwalk.optimisation import Problem, read_optimum, references_from
from gearwalk.paper import table7
from gearwalk.pareto import run_nsga2
from gearwalk.validation import read_baseline

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
s = sm.params.nsga2
baseline = read_baseline(sm.input.baseline).criteria
refs = references_from(sm.params.references, baseline)
ff = read_optimum(sm.input.feedforward).variables
center = {k: ff.get(k, (lo + hi) / 2) for k, (lo, hi) in s["variables"].items()}
problem = Problem(s["variables"], {**sm.params.model, "t_max": s["t_max"]}, refs,
                  sm.params.criteria, threads=sm.threads, penalty=sm.params.penalty)
log.info("NSGA-II: pop %d, %d generations, seed %d, around %s", s["pop_size"], s["generations"],
         s["seed"], center)
res = run_nsga2(problem, center, pop_size=s["pop_size"], generations=s["generations"],
                seed=s["seed"], init_spread=s["init_spread"], x_f_limit=s["x_f_limit"],
                checkpoint=sm.params.checkpoint)
log.info("front: %d solutions, x_f %.1f-%.1f m, lambda_max %.4f-%.4f rad; resumed from %d",
         len(res.front), res.front["x_f"].min(), res.front["x_f"].max(),
         res.front["lambda_max"].min(), res.front["lambda_max"].max(), res.resumed_from)
meta = {"stage": "nsga2", "references": refs, "settings": s, "center": center}
write_parquet(res.front, sm.output.front, metadata=meta)
write_parquet(res.evaluations, sm.output.evaluations, metadata=meta)
write_csv(table7(res.front, baseline), sm.output.table7, index=False, float_format="%.6g")
write_csv(res.hypervolume, sm.output.hypervolume, index=False, float_format="%.6g")
