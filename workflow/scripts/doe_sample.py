"""DOE sampling: an optimal Latin hypercube over the configured ranges."""

from gearwalk.analysis.sampling import optimal_lhs
from gearwalk.io import start_job, write_json, write_parquet

sm = snakemake  # noqa: F821
log = start_job(sm)
p = sm.params
design = optimal_lhs(p.ranges, p.n_samples, p.seed, iterations=p.iterations)
log.info("design %s; plain random LHS %s", design.metrics, design.reference)
info = {"design": design.metrics, "random_lhs": design.reference,
        "ranges": design.bounds.to_dict(), "n_samples": p.n_samples, "seed": p.seed}
write_parquet(design.samples, sm.output.samples, metadata={"stage": "doe_sample", **info})
write_json(info, sm.output.design)
