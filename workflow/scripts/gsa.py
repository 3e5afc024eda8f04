"""GSA indices beside the regression contributions, with their rank agreement."""

import pandas as pd

from gearwalk.analysis.gsa import agreement, sample_indices, sobol_indices
from gearwalk.core.bounds import Bounds
from gearwalk.io import read_parquet, start_job, write_csv, write_json
from gearwalk.presentation.plotting import gsa_figure

sm = snakemake  # noqa: F821
log = start_job(sm)
doe = read_parquet(sm.input.doe)
bounds = Bounds.from_dict(doe.attrs["ranges"])
sob = read_parquet(sm.input.sobol)
idx_doe = sample_indices(doe, bounds, resamples=sm.params.resamples, seed=sm.params.seed)
idx_sob, info = sobol_indices(sob, Bounds.from_dict(sob.attrs["ranges"]),
                              resamples=sm.params.sobol_resamples, seed=sm.params.seed)
indices = pd.concat([idx_doe, idx_sob], ignore_index=True)
contrib = pd.read_csv(sm.input.contributions, index_col="parameter")
fits = pd.read_csv(sm.input.fits)
agree = agreement(indices, contrib, fits, sm.params.r2_trust)
log.info("agreement with the regression:\n%s", agree.to_string())
write_csv(indices, sm.output.indices, index=False, float_format="%.5g")
write_csv(agree, sm.output.agreement, index=False, float_format="%.4g")
write_json({"sobol": info, "doe_samples": int((doe["status"] == "ok").sum()),
            "untrusted_regressions": sorted(set(agree.loc[~agree["regression_trusted"],
                                                          "response"])),
            "r2_trust": sm.params.r2_trust}, sm.output.summary)
gsa_figure(indices, contrib, sm.output.figure)
