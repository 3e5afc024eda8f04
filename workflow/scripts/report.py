"""The self-contained HTML reproduction report, from the results only."""

from pathlib import Path

from gearwalk.app.config import plausibility_warnings
from gearwalk.definitions.paper import reference_from_input
from gearwalk.io import start_job
from gearwalk.presentation.report import build_report

sm = snakemake  # noqa: F821
log = start_job(sm)
inp = {k: v for k, v in sm.input.items()
       if k not in ("optima", "paper_optima", "benchmarks", "reference")}
inp["optima"] = dict(zip(sm.params.cases, sm.input.optima))
inp["paper_optima"] = dict(zip(sm.params.cases, sm.input.paper_optima))
inp = {k: (v if v else None) for k, v in inp.items()}  # an absent optional input: None
inp["benchmarks"] = list(sm.input.benchmarks)
build_report(inp, sm.output.html, sm.params.config, root=Path(sm.scriptdir).parents[1],
             reference=reference_from_input(sm.input.reference),
             summary_path=sm.output.summary, paper_config=sm.params.paper_config,
             warnings=plausibility_warnings(sm.params.config))
log.info("report written to %s", sm.output.html)
