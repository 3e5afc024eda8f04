"""Ensemble of admissible calibrations: spread-out parameter sets that meet the targets."""

import pandas as pd

from gearwalk.definitions.paper import reference_from_input
from gearwalk.identification import Form, refine_more, select_ensemble
from gearwalk.io import read_json, read_parquet, start_job, write_json

sm = snakemake  # noqa: F821
log = start_job(sm)
e = sm.params.selection
reference = reference_from_input(sm.input.reference)
candidates = []
for rpath, hpath in zip(sm.input.results, sm.input.histories):
    r = read_json(rpath)
    form, hist = Form.from_config(r["form"], r), read_parquet(hpath)
    if r["score"]["meets"] and e["refine"] > 0:  # independent fits: more admissible sets
        s = r["search"]
        more = refine_more(form, hist, e["refine"], s["spread"], s["max_iterations"],
                           s["fd_step"], sm.params.tolerances, threads=sm.threads,
                           reference=reference)
        log.info("form %s: %d more refinements, %d of %d evaluations admissible", form.name,
                 e["refine"], int(more["meets"].sum()), len(more))
        hist = pd.concat([hist, more], ignore_index=True)
    candidates.append((form, hist))
members = select_ensemble(candidates, n=e["members"], spread=e["spread"])
log.info("%d admissible calibrations chosen (of %d forms)", len(members), len(candidates))
write_json({"members": [{"member": f"{i}: {m['form']}", **m}
                        for i, m in enumerate(members, start=1)]}, sm.output.models)
