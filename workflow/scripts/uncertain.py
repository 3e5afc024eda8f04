"""Design under model uncertainty: the feedforward + feedback design optimised over every
admissible calibration and operating condition, single- and two-objective, against the
nominal and the runway-robust picks."""

from pathlib import Path

import pandas as pd

from gearwalk.analysis.optimisation import PAPER_CONSTRAINTS, read_optimum
from gearwalk.analysis.pareto import NSGA2_CONSTRAINTS, run_nsga2
from gearwalk.analysis.robust import condition_name
from gearwalk.analysis.uncertain import (
    UncertainProblem,
    designs_on_members,
    member_baselines,
    optimise_uncertain,
    price_table,
)
from gearwalk.core.errors import InputError
from gearwalk.io import read_json, read_parquet, start_job, write_csv, write_json, write_parquet
from gearwalk.presentation.plotting import uncertain_figure

sm = snakemake  # noqa: F821
log = start_job(sm)
# resumable: a killed run goes on from here (removed when the run ends)
checkpoint = Path(sm.output.front).with_name("checkpoint.parquet")
u = sm.params.uncertain
model = sm.params.model
members = [{"member": "0: study model", "model": model}]
members += [{"member": m["member"], "model": {**m["model"]}}
            for m in read_json(sm.input.members)["members"]]
conditions = [(rw, float(v)) for rw in u["runways"] for v in u["sink_speeds"]]
nominal = (model["runway"], float(model["sink_speed"]))
if nominal not in conditions:
    conditions.insert(0, nominal)
log.info("%d members x %d conditions: %s", len(members), len(conditions),
         [m["member"] for m in members])
base = member_baselines(members, conditions, sm.params.criteria, sm.threads, u["t_max"])
unfinished = base[base["status"] != "ok"]
if len(unfinished):  # every design would fail there: no result, not an infeasible one
    raise InputError(f"uncertain.t_max: value {u['t_max']:g} s; the baseline does not stop on "
                     + ", ".join(sorted(set(unfinished["member"].astype(str) + " @ "
                                            + unfinished["condition"].astype(str))))
                     + "; allowed: a t_max every member's baseline stops within on every "
                     "condition (icy runways take about 40 s)")


def problem(constraints=PAPER_CONSTRAINTS):
    return UncertainProblem(sm.params.variables, members, conditions, nominal, base,
                            constraints=constraints, aggregate=u["aggregate"], k=u["k"],
                            settings=sm.params.criteria, threads=sm.threads, t_max=u["t_max"])


def on_members(designs, first):
    """The designs on every member and condition, numbered from ``first``."""
    d = designs_on_members(designs, members, conditions, sm.params.criteria, sm.threads,
                           u["t_max"])
    return d.assign(design=d["design"] + first)


names = list(sm.params.variables)
nominal_opt = read_optimum(sm.input.nominal_optimum).variables
start = {k: nominal_opt.get(k, (lo + hi) / 2) for k, (lo, hi) in sm.params.variables.items()}
single = optimise_uncertain(problem(), start, u["pattern_search"], u["nelder_mead"],
                            starts=u["starts"], screen=u["screen"], seed=u["nsga2"]["seed"])
log.info("uncertainty-robust design (single objective): %s", single)
robust_pick = read_parquet(sm.input.robust_front).attrs.get("picks", {}).get("robust")
picks = {"nominal optimum": {k: nominal_opt[k] for k in names if k in nominal_opt},
         "runway-robust pick": robust_pick,
         "uncertainty-robust optimum": single["variables"]}
picks = {k: v for k, v in picks.items() if v}
nsga = u["nsga2"]
# the two-objective problem has x_f as an objective: Eqs. 16-18 only, as Eq. 19; the initial
# population holds the other picks, so the front starts from what the other stages found
front = run_nsga2(problem(NSGA2_CONSTRAINTS), single["variables"], pop_size=nsga["pop_size"],
                  generations=nsga["generations"], seed=nsga["seed"],
                  init_spread=nsga["init_spread"], checkpoint=checkpoint,
                  seeds=[v for k, v in picks.items() if k != "uncertainty-robust optimum"])
order = {i: name for i, name in enumerate(["baseline", *picks])}
long = pd.concat([base, on_members(list(picks.values()), 1)], ignore_index=True)  # 0: baseline
# the front's pick: the lowest worst-case lambda_max among the members that brake no longer
# (worst x_f over the calibrations, nominal condition) than the nominal optimum
nom = long[(long["design"] == list(order.values()).index("nominal optimum"))
           & (long["condition"] == condition_name(*nominal))]
shorter = front.front[front.front["worst_x_f_nominal"] <= float(nom["x_f"].max())]
if len(shorter):
    r = shorter.loc[shorter["worst_lambda_max"].idxmin()]
    picks["uncertainty-robust front pick"] = {k: float(r[k]) for k in names}
    order[len(order)] = "uncertainty-robust front pick"
    long = pd.concat([long, on_members([picks["uncertainty-robust front pick"]], len(order) - 1)],
                     ignore_index=True)
price = price_table(long, order, "0: study model", condition_name(*nominal))
# on how many calibrations each design meets Eqs. 15-18 (against each one's own baseline),
# and its largest violation, from the runs above
p15 = problem()
feas, worst_g, worst_at = [], [], []
for i, name in order.items():
    g = pd.Series(p15.member_constraints(long[long["design"] == i]), index=p15.constraint_names)
    feas.append(sum(all(g[f"g_{c['criterion']}@{m['member']}"] <= 0.0 for c in PAPER_CONSTRAINTS)
                    for m in members))
    worst_g.append(float(g.max()))
    worst_at.append(str(g.idxmax())[2:] if g.max() > 0.0 else "")
long["design"] = long["design"].map(order)
price["members_meeting_eqs_15_18"] = feas
price["max_violation"] = worst_g
price["max_violation_at"] = worst_at
price["search_feasible"] = [None if n != "uncertainty-robust optimum" else single["feasible"]
                            for n in order.values()]
log.info("the picks on every member and condition:\n%s", price.to_string())
meta = {"stage": "uncertain", "members": [m["member"] for m in members],
        "conditions": [list(c) for c in conditions], "nominal": list(nominal), "settings": u,
        "picks": picks}
write_json({**single, "picks": picks, "members": [m["member"] for m in members],
            "conditions": [list(c) for c in conditions], "aggregate": u["aggregate"]},
           sm.output.optimum)
write_parquet(front.front, sm.output.front, metadata=meta)
write_parquet(front.evaluations, sm.output.evaluations, metadata=meta)
write_csv(long, sm.output.picks, index=False, float_format="%.6g")
write_csv(price, sm.output.price, index=False, float_format="%.6g")
uncertain_figure(long, price, front.front, sm.output.figure)
