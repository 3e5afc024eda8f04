"""One identification form: fit its free values, then score it on every group of evidence."""

import time

from gearwalk.definitions.paper import reference_from_input
from gearwalk.identification import Form, evaluate_groups, identify
from gearwalk.io import start_job, write_csv, write_json, write_parquet

sm = snakemake  # noqa: F821
log = start_job(sm)
spec = sm.params.form
search = {**sm.params.search, **(spec.get("search") or {})}
evidence = sm.params.evidence
form = Form.from_config(sm.wildcards.form, spec, base=sm.params.aircraft)  # on the study's own values
log.info("form %s: options %s, free %s, search %s, on %s", form.name, form.options,
         form.free.to_dict(), search, form.base)
t0 = time.perf_counter()
reference = reference_from_input(sm.input.reference)
res = identify(form, tolerances=sm.params.tolerances, threads=sm.threads, reference=reference,
               table3=evidence["table3"], **search)
t_fit = time.perf_counter() - t0
groups = evaluate_groups(res.model, sm.params.tolerances, evidence["table3"], sm.params.criteria,
                         threads=sm.threads, reference=reference, limits=evidence["limits"])
groups = {k: v for k, v in groups.items() if k not in ("residuals", "secondary")}
out = {**res.to_dict(), "search": search, "reference": reference.name, "groups": groups,
       "wall_time_s": time.perf_counter() - t0, "fit_time_s": t_fit}
log.info("form %s: J %.4f (all targets %.4f), %d/%d targets met, meets %s, %d evaluations; "
         "groups met: %s", form.name, res.score["J"], res.score["J_all"], res.score["n_met"],
         res.score["n_targets"], res.score["meets"], res.evaluations, groups["met"])
write_json(out, sm.output.result)
write_csv(res.residuals, sm.output.residuals, index=False, float_format="%.6g")
write_csv(res.secondary, sm.output.secondary, index=False, float_format="%.6g")
write_parquet(res.history, sm.output.history,
              metadata={"stage": "identify_form", "form": form.name, "free": form.free.to_dict(),
                        "options": form.options})
