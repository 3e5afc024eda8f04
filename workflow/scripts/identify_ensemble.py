"""Ensemble of admissible calibrations: the paper's conclusions on each of them."""

import pandas as pd

from gearwalk.identification import Form, ensemble_study, refine_more, select_ensemble
from gearwalk.io import read_json, read_parquet, setup_logging, write_csv
from gearwalk.paper import reference_from_input

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
e = sm.params.ensemble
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
study = ensemble_study(members, sm.params.cases, e["optimisation"], sm.params.references,
                       sm.params.penalty, sm.params.criteria, sm.params.tolerances,
                       threads=sm.threads, reference=reference)
write_csv(study.members, sm.output.members, index=False, float_format="%.6g")
write_csv(study.designs, sm.output.designs, index=False, float_format="%.6g")
write_csv(study.cases, sm.output.cases, index=False, float_format="%.6g")
write_csv(study.conclusions, sm.output.conclusions, index=False, float_format="%.6g")
log.info("conclusions:\n%s", study.conclusions.to_string())
