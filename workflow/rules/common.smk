# Shared setup: config validation and helpers that turn config values into plain,
# key-sorted Python values for `params:` (so a change reruns exactly what uses it).
import json
import sys
import time
from pathlib import Path

import yaml
from snakemake.utils import min_version, validate

from gearwalk.app.config import (
    ConfigError,
    check_baselines,
    check_config,
    check_yaml_file,
    output_specs,
    plausibility_warnings,
    runs_jobs,
    schema_errors,
    study_model,
    without_removed,
)
from gearwalk.io import ResultFileError, verify_results

min_version("9.0")

# a job's own Snakemake process on a cluster node (or a run: job) reads this file again:
# the checks below are the submitting process's, once (there a check could delete a result
# that another running job is writing: a CSV is written before its provenance)
_CHECKS_RUN = workflow.is_main_process
# whether this call runs jobs (not -n, --list-rules, --lint, --summary, ...): only then
# does the start check delete what it finds damaged (workflow.dryrun is not set yet while
# the Snakefile is read; the output settings are)
_EXECUTES = runs_jobs(sys.argv) and not bool(
    getattr(workflow.output_settings, "dryrun", False) or workflow.dryrun
)

# a key given twice in one mapping of a config file: YAML keeps the last, silently
for _f in dict.fromkeys(
    [Path(workflow.basedir) / "config" / "config.yaml", *workflow.configfiles]
):
    try:
        check_yaml_file(_f, "config file")
    except ConfigError as exc:
        raise WorkflowError(f"config error: {exc}")
if (
    workflow.cores is not None
    and isinstance(workflow.cores, int)
    and workflow.cores < 1
):
    raise WorkflowError(
        f"--cores: value {workflow.cores} gives the jobs no core (the run would wait for "
        "ever); allowed: 1 or more, or all"
    )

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
    check_config(config, project=workflow.basedir)
    # the baseline on every condition a stage simulates it on: a model that diverges,
    # bottoms, does not stop or cannot brake is refused here, not by a job later
    _baseline_warnings = check_baselines(config) if _CHECKS_RUN else []
except ConfigError as exc:
    raise WorkflowError(f"config error: {exc}")
# legitimate but suspicious values: said here and in the report's banner, not refused
for _msg in plausibility_warnings(config) + _baseline_warnings:
    print(f"gearwalk: warning: {_msg}", file=sys.stderr)

RESULTS = config.get("results_dir", "results").rstrip("/")
# the numbers compared with: the paper's (built in) or a file of the user's own
REFERENCE = [config["reference_data"]] if config.get("reference_data") else []
ENV = "../envs/gearwalk.yaml"
# every rule's `resources:` (mem_mb, runtime; the one place they are written, what a cluster
# job asks for) come from measured benchmarks with a margin: bench/resources.py --check
# threads of the jobs that come in sets (identification forms, optimisation cases) and of
# nsga2 and robust: half the cores, so two run side by side and one's serial work (start-up,
# scoring, a one-run Nelder-Mead step) overlaps the other's batches (bench/bench_stages.py)
SET_THREADS = max(1, workflow.cores // 2)


def plain(value):
    """Recursively sorted dicts, lists, and plain float/int/str/bool/None."""
    return json.loads(json.dumps(value, sort_keys=True))


# the paper's study config (config/config.yaml, the schema's defaults filled in): the report's
# banner lists every key this study's config differs in
_paper = yaml.safe_load((Path(workflow.basedir) / "config" / "config.yaml").read_text())
validate(_paper, "../schemas/config.schema.yaml")
PAPER_CONFIG = plain(_paper)

# the model's preset (a named parameter set of the package) expanded with its overrides into
# every parameter's value: a change of either reruns what depends on the model
MODEL = plain(study_model(config["model"]))
# the config's own model values (its overrides of the preset: an own aircraft's masses,
# stiffnesses, landing): what the identification's forms are fitted on
AIRCRAFT = plain({k: v for k, v in (config["model"] or {}).items() if k != "preset"})
CRITERIA = plain(config["criteria"])


# A job that failed for good, named: the default profile's `quiet: [rules, host]`
# (profiles/default) also silences Snakemake's own "Error in rule ..." block, locally and
# on a cluster, leaving only "Exiting because a job execution failed".
_STARTED = time.time()


def failed_job_report(jobs, slurm_logdir):
    """For each failed job: its rule and wildcards, its log, and the SLURM executor's job
    logs of this run (the plugin keeps those of failed jobs) with the last one's end."""
    lines = []
    for job in sorted(jobs, key=lambda j: (j.rule.name, str(j.wildcards_dict))):
        wc = ", ".join(f"{k}={v}" for k, v in sorted(job.wildcards_dict.items()))
        logs = ", ".join(map(str, job.log)) or "none"
        lines.append(
            f"gearwalk: job failed: rule {job.rule.name}"
            + (f" ({wc})" if wc else "")
            + f", log: {logs}"
        )
        folder = Path(slurm_logdir) / f"rule_{job.rule.name}" / "_".join(job.wildcards)
        ours = [f for f in folder.glob("*.log") if f.stat().st_mtime >= _STARTED - 1]
        for f in sorted(ours, key=lambda f: f.stat().st_mtime):
            lines.append(f"    SLURM log: {f}")
        if ours:
            last = max(ours, key=lambda f: f.stat().st_mtime)
            tail = last.read_text(errors="replace").splitlines()[-6:]
            lines += [f"      | {line}" for line in tail]
    return lines


onerror:
    if workflow.is_main_process:
        try:
            _failed = workflow.scheduler.failed
            _logdir = getattr(workflow.executor_settings, "logdir", None)
        except AttributeError:
            _failed, _logdir = (), None
        for _line in failed_job_report(_failed, _logdir or ".snakemake/slurm_logs"):
            print(_line, file=sys.stderr)
