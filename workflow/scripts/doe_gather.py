"""Gather the DOE chunks into one responses table, checked against the samples."""

from gearwalk.analysis.sampling import gather_chunks
from gearwalk.io import read_parquet, start_job, write_parquet

sm = snakemake  # noqa: F821
log = start_job(sm)
samples = read_parquet(sm.input.samples)
df, metas = gather_chunks(samples, sm.input.chunks)
meta = metas[0]
counts = df["status"].value_counts().to_dict()
log.info("gathered %d samples from %d chunks; status %s", len(df), len(sm.input.chunks), counts)
write_parquet(df, sm.output.responses,
              metadata={"stage": "doe", "baseline": meta.get("baseline"),
                        "ranges": samples.attrs["ranges"], "n_samples": len(samples),
                        "criteria_settings": meta.get("criteria_settings"),
                        "status_counts": counts,
                        "wall_time_s": sum(m["wall_time_s"] for m in metas)})
