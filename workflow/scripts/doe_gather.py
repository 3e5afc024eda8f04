"""Gather the DOE chunks into one responses table."""

import pandas as pd

from gearwalk.io import read_metadata, read_parquet, setup_logging, write_parquet

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
parts = [read_parquet(f) for f in sm.input.chunks]
df = pd.concat(parts, ignore_index=True).sort_values("sample_id").reset_index(drop=True)
meta = read_metadata(sm.input.chunks[0])
counts = df["status"].value_counts().to_dict()
log.info("gathered %d samples from %d chunks; status %s", len(df), len(parts), counts)
write_parquet(df, sm.output.responses, units=meta.get("units"),
              metadata={"stage": "doe", "baseline": meta.get("baseline"),
                        "criteria_settings": meta.get("criteria_settings"), "status_counts": counts,
                        "wall_time_s": sum(read_metadata(f)["wall_time_s"] for f in sm.input.chunks)})
