"""Robust design: NSGA-II across every runway and sink speed, against the nominal front."""

from pathlib import Path

from gearwalk.analysis.optimisation import references_from
from gearwalk.analysis.pareto import check_x_f_limit, require_front, run_nsga2
from gearwalk.analysis.robust import RobustProblem, condition_name, on_conditions, picks_table
from gearwalk.analysis.robustness import pareto_pick
from gearwalk.analysis.validation import read_baseline
from gearwalk.core.errors import InputError
from gearwalk.definitions.paper import reference_from_input
from gearwalk.definitions.parameters import resolve
from gearwalk.io import read_parquet, start_job, write_csv, write_parquet
from gearwalk.presentation.plotting import robust_figure

sm = snakemake  # noqa: F821
log = start_job(sm)
# resumable: a killed run goes on from here (removed when the run ends)
checkpoint = Path(sm.output.front).with_name("checkpoint.parquet")
r = sm.params.robust
model = resolve(sm.params.model)
conditions = [(rw, float(v)) for rw in sm.params.runways for v in sm.params.sink_speeds]
nominal = (model["runway"], float(model["sink_speed"]))
if nominal not in conditions:
    conditions.insert(0, nominal)
base_crit = read_baseline(sm.input.baseline).criteria
refs = references_from(sm.params.references, base_crit, reference_from_input(sm.input.reference))
baseline = on_conditions([{}], conditions, sm.params.model, sm.params.criteria, sm.threads,
                         r["t_max"])
unfinished = [f"{rw}/{v:g}" for rw, v in conditions
              if baseline[f"status@{condition_name(rw, v)}"].iloc[0] != "ok"]
if unfinished:  # every design would be infeasible there: an empty front, not a result
    raise InputError(f"robust.t_max: value {r['t_max']:g} s; the baseline does not stop on "
                     f"{', '.join(unfinished)}; allowed: a t_max it stops within on every "
                     "condition (icy runways take about 25 s)")
for rw, v in conditions:  # x_f <= x_f_factor * the baseline's x_f on every condition
    check_x_f_limit(f"robust.x_f_factor (on {rw}/{v:g})", r["x_f_factor"],
                    float(baseline[f"x_f@{condition_name(rw, v)}"].iloc[0]),
                    {**model, "runway": rw, "sink_speed": v})
problem = RobustProblem(sm.params.variables, sm.params.model, conditions, nominal, baseline,
                        refs, r["x_f_factor"], settings=sm.params.criteria, threads=sm.threads,
                        t_max=r["t_max"], penalty=sm.params.penalty)
names = list(sm.params.variables)
nom_front = read_parquet(sm.input.nominal)
nom_pick = pareto_pick(nom_front, names, refs["x_f0"])
center = nom_pick or {k: (lo + hi) / 2 for k, (lo, hi) in sm.params.variables.items()}
log.info("robust NSGA-II: pop %d, %d generations over %d conditions, around %s", r["pop_size"],
         r["generations"], len(conditions), center)
res = run_nsga2(problem, center, pop_size=r["pop_size"], generations=r["generations"],
                seed=r["seed"], init_spread=r["init_spread"], checkpoint=checkpoint)
require_front(res, "robust")
nom = on_conditions(nom_front[names].to_dict("records"), conditions, sm.params.model,
                    sm.params.criteria, sm.threads, r["t_max"])
nom = nom.join(nom_front[names + ["x_f", "lambda_max"]].reset_index(drop=True))
rob_pick = pareto_pick(res.front, names, refs["x_f0"], x_f_col="x_f_nominal",
                       lam_col="worst_lambda_max")
table = picks_table({"baseline": {}, "nominal pick": nom_pick, "robust pick": rob_pick},
                    conditions, sm.params.model, sm.params.criteria, sm.threads, r["t_max"])
log.info("picks on every condition:\n%s", table.to_string())
meta = {"stage": "robust", "conditions": [list(c) for c in conditions], "nominal": list(nominal),
        "references": refs, "settings": r, "variables": sm.params.variables,
        "picks": {"nominal": nom_pick, "robust": rob_pick}}
write_parquet(res.front, sm.output.front, metadata=meta)
write_parquet(res.evaluations, sm.output.evaluations, metadata=meta)
write_parquet(nom, sm.output.nominal, metadata=meta)
write_csv(res.hypervolume, sm.output.hypervolume, index=False, float_format="%.6g")
write_csv(table, sm.output.picks, index=False, float_format="%.6g")
robust_figure(res.front, nom, table, conditions, nominal, sm.output.figure)
