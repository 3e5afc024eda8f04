"""Tables 4-6 and Fig. 8: the single-objective optima against the baseline, our optimiser's
beside the paper's optimiser's (MATLAB's patternsearch and fminsearch, emulated) and the
paper's published designs run on this model, each also on the wet and icy runways."""

import pandas as pd

from gearwalk import simulate, simulate_batch
from gearwalk.analysis.optimisation import optimum_flags, read_optimum
from gearwalk.analysis.validation import read_baseline
from gearwalk.definitions.paper import optimum_table, reference_from_input
from gearwalk.io import read_json, start_job, write_csv, write_parquet
from gearwalk.presentation.plotting import fig8

sm = snakemake  # noqa: F821
log = start_job(sm)
model = sm.params.model
baseline = read_baseline(sm.input.baseline).criteria
frames = {"baseline": simulate(model, model=None).to_frame()}
tables = []
reference = reference_from_input(sm.input.reference)


def judged(objective, variables, criteria, bounds):
    """The case's own objective against the baseline's, the peak slip and the flags."""
    return {"objective": objective,
            "objective_reduction_pct": 100.0 * (1.0 - criteria[objective] / baseline[objective]),
            "sigma_max": criteria["sigma_max"],
            "flags": "; ".join(optimum_flags(variables, bounds, criteria))}


def row(source, variables, criteria, feasible):
    return {"source": source, "x_f": criteria["x_f"],
            "x_f_change_pct": 100.0 * (criteria["x_f"] / baseline["x_f"] - 1.0),
            "lambda_max": criteria["lambda_max"],
            "lambda_improvement_pct": 100.0 * (1.0 - criteria["lambda_max"]
                                               / baseline["lambda_max"]),
            "feasible": feasible, **variables}


for case, path, ppath in zip(sm.params.cases, sm.input.optima, sm.input.paper):
    opt = read_optimum(path)
    frames[case] = simulate({**model, **opt.variables}, model=None).to_frame()
    t = optimum_table(case, opt.variables, opt.criteria, baseline, reference)
    t["source"] = t["source"].replace({"this model": "this model: our optimiser"})
    t["feasible"] = [None] * (len(t) - 1) + [opt.feasible]
    extra, extra_criteria = [], []
    published = reference.optima.get(case)
    if published:  # the paper's design, run on this model
        v = {k: float(x) for k, x in published["variables"].items()}
        c = simulate_batch([{**model, **v}], model=None, with_inputs=False).iloc[0]
        extra.append(row("this model: the paper's design", v, c, None))
        extra_criteria.append(c)
    for variant, r in read_json(ppath)["variants"].items():
        extra.append(row(f"this model: the paper's optimiser ({variant})", r["variables"],
                         r["criteria"], r["feasible"]))
        extra_criteria.append(r["criteria"])
    t = pd.concat([t, pd.DataFrame(extra)], ignore_index=True)
    t.insert(0, "case", case)
    # each design of this model judged by the case's own objective (a case may minimise
    # another criterion than lambda_max) and flagged when on a bound or locking the wheel
    crits = [opt.criteria, *extra_criteria]
    for j, k in enumerate(t.index[len(t) - len(crits):]):
        for key, v in judged(opt.objective, {n: t.at[k, n] for n in opt.variables
                                             if n in t.columns and pd.notna(t.at[k, n])},
                             crits[j], opt.bounds).items():
            t.loc[k, key] = v
    # every design of this model (not the paper's rows) on the wet and icy runways, one
    # batch: what its braking costs there
    ours = ~t["source"].str.startswith(reference.name)
    names = [k for k in t.columns if k in opt.variables]
    designs = [{k: float(r[k]) for k in names if pd.notna(r[k])} for _, r in t[ours].iterrows()]
    runways = ("wet", "icy")
    res = simulate_batch([{**model, **d, "runway": rw} for rw in runways for d in designs],
                         model=None, with_inputs=False)
    n = len(designs)
    for j, rw in enumerate(runways):
        for c in ("x_f", "lambda_max"):
            t.loc[ours, f"{c}_{rw}"] = res[c].to_numpy()[j * n:(j + 1) * n]
    tables.append(t)
series = pd.concat([f.assign(design=k) for k, f in frames.items()], ignore_index=True)
write_parquet(series, sm.output.series, metadata={"stage": "optima"})
write_csv(pd.concat(tables, ignore_index=True), sm.output.tables, index=False, float_format="%.6g")
fig8(series, sm.output.figure)
