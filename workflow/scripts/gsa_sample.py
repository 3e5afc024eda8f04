"""Saltelli design for Sobol' indices over the DOE ranges."""

from gearwalk.analysis.gsa import saltelli_design
from gearwalk.core.bounds import Bounds
from gearwalk.io import start_job, write_parquet

sm = snakemake  # noqa: F821
log = start_job(sm)
bounds = Bounds.from_dict(sm.params.ranges, sort=True)
samples = saltelli_design(bounds, sm.params.n_base, sm.params.seed)
log.info("Saltelli design: %d base samples x %d = %d runs", sm.params.n_base, len(bounds) + 2,
         len(samples))
write_parquet(samples, sm.output.samples,
              metadata={"stage": "gsa_sample", "ranges": bounds.to_dict(),
                        "n_samples": len(samples), "n_base": sm.params.n_base,
                        "seed": sm.params.seed})
