"""Calibration stage: fit the unpublished parameters to Table 2."""

import pandas as pd

from gearwalk.calibration import TABLE2_MODEL, calibrate
from gearwalk.io import setup_logging, write_csv, write_json, write_parquet

sm = snakemake  # noqa: F821
log = setup_logging(sm.log[0])
s = sm.params.settings
# the fitted parameters must not come from the config's model (they are the unknowns)
base = {k: v for k, v in sm.params.model.items() if k not in s["bounds"]}
res = calibrate(base, s["bounds"], n_scan=s["n_scan"], starts=s["starts"],
                maxiter=s["maxiter"], seed=s["seed"], threads=sm.threads)
log.info("calibrated values: %s", res.values)
log.info("Table 2 errors [%%]: %s", res.errors)
write_json({"values": res.values, "criteria": res.criteria, "errors_pct": res.errors,
            "targets": TABLE2_MODEL, "bounds": s["bounds"]}, sm.output.values)
write_csv(pd.DataFrame([{"quantity": k, "paper_model": TABLE2_MODEL[k], "calibrated": res.criteria[k],
                         "error_pct": res.errors[k]} for k in TABLE2_MODEL]),
          sm.output.residuals, index=False, float_format="%.6g")
write_parquet(res.history, sm.output.history, metadata={"stage": "calibrate", "bounds": s["bounds"]})
