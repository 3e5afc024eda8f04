"""One DOE chunk: simulate its block of samples with the baseline for all else."""

import time

import pandas as pd

from gearwalk.analysis.sampling import chunk_rows
from gearwalk.definitions.parameters import resolve
from gearwalk.io import read_parquet, start_job, write_parquet
from gearwalk.simulation import simulate_batch

sm = snakemake  # noqa: F821
log = start_job(sm)
chunk = int(sm.wildcards.chunk)
samples = read_parquet(sm.input.samples)
rows = samples.iloc[chunk_rows(len(samples), sm.params.chunks, chunk)].reset_index(drop=True)
names = [c for c in rows.columns if c != "sample_id"]
t0 = time.perf_counter()
res = simulate_batch(rows[names].to_dict("records"), base=sm.params.model, model=None,
                     settings=sm.params.criteria, threads=sm.threads, with_inputs=False)
elapsed = time.perf_counter() - t0
out = pd.concat([rows, res], axis=1)
log.info("chunk %d/%d: %d samples in %.2f s, status %s", chunk + 1, sm.params.chunks, len(out),
         elapsed, out["status"].value_counts().to_dict())
write_parquet(out, sm.output.chunk,
              metadata={"stage": "doe_chunk", "chunk": chunk, "n_rows": len(out),
                        "sample_ids": out["sample_id"].tolist(),
                        "baseline": resolve(sm.params.model),
                        "criteria_settings": sm.params.criteria, "wall_time_s": elapsed})
