"""The paper's conclusions on each admissible calibration of the ensemble."""

from gearwalk.definitions.paper import reference_from_input
from gearwalk.identification import ensemble_study
from gearwalk.io import read_json, start_job, write_csv

sm = snakemake  # noqa: F821
log = start_job(sm)
reference = reference_from_input(sm.input.reference)
members = [{k: m[k] for k in ("form", "values", "model", "J_all")}
           for m in read_json(sm.input.models)["members"]]
study = ensemble_study(members, sm.params.cases, sm.params.ensemble["optimisation"],
                       sm.params.references, sm.params.penalty, sm.params.criteria,
                       sm.params.tolerances, threads=sm.threads, reference=reference)
write_csv(study.members, sm.output.members, index=False, float_format="%.6g")
write_csv(study.designs, sm.output.designs, index=False, float_format="%.6g")
write_csv(study.cases, sm.output.cases, index=False, float_format="%.6g")
write_csv(study.conclusions, sm.output.conclusions, index=False, float_format="%.6g")
log.info("conclusions:\n%s", study.conclusions.to_string())
