# Shared setup: config validation and helpers that turn config values into plain,
# key-sorted Python values for `params:` (so a change reruns exactly what uses it).
import json
import sys
from pathlib import Path

from snakemake.utils import min_version, validate

from gearwalk.config import (
    ConfigError,
    check_config,
    plausibility_warnings,
    schema_errors,
    study_model,
    without_removed,
)
from gearwalk.io import ResultFileError, verify_results

min_version("9.0")

# the schema's faults first, each naming its key (validate() alone names only the value)
_schema_faults = schema_errors(
    config, Path(workflow.current_basedir) / ".." / "schemas" / "config.schema.yaml"
)
if _schema_faults:
    raise WorkflowError("config error: " + "; ".join(_schema_faults))
validate(config, "../schemas/config.schema.yaml")
# a config file merged over config.yaml removes a case or form by setting it to null
config.update(without_removed(config))

try:
    check_config(config)
except ConfigError as exc:
    raise WorkflowError(f"config error: {exc}")
# legitimate but suspicious values: said here and in the report's banner, not refused
for _msg in plausibility_warnings(config):
    print(f"gearwalk: warning: {_msg}", file=sys.stderr)

RESULTS = config.get("results_dir", "results").rstrip("/")
# a JSON result that was edited, truncated or corrupted is named and deleted here, so that
# the run makes it again (as a DOE chunk that fails its checks)
# a dry run says what it would delete, and deletes nothing (workflow.dryrun is not set yet
# while the Snakefile is read; the output settings are)
_DRYRUN = bool(getattr(workflow.output_settings, "dryrun", False) or workflow.dryrun)
if Path(RESULTS).is_dir():
    try:
        for _msg in verify_results(RESULTS, delete=not _DRYRUN):
            print(f"gearwalk: {_msg}", file=sys.stderr)
    except ResultFileError as exc:
        raise WorkflowError(f"results error: {exc}")
# the numbers compared with: the paper's (built in) or a file of the user's own
REFERENCE = [config["reference_data"]] if config.get("reference_data") else []
ENV = "../envs/gearwalk.yaml"
# threads of the jobs that come in sets (identification forms, optimisation cases) and of
# nsga2 and robust: half the cores, so two run side by side and one's serial work (start-up,
# scoring, a one-run Nelder-Mead step) overlaps the other's batches (bench/bench_stages.py)
SET_THREADS = max(1, workflow.cores // 2)


def plain(value):
    """Recursively sorted dicts, lists, and plain float/int/str/bool/None."""
    return json.loads(json.dumps(value, sort_keys=True))


# the model's preset (a named parameter set of the package) expanded with its overrides into
# every parameter's value: a change of either reruns what depends on the model
MODEL = plain(study_model(config["model"]))
CRITERIA = plain(config["criteria"])
