"""Where a study's results came from: the configuration (hashed, and its departures from
the paper's study), the package versions, the git revision and each stage's run time."""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from importlib import metadata
from pathlib import Path

import pandas as pd

from ..core.formatting import power_of_ten

__all__ = ["PACKAGES", "provenance", "elapsed", "config_differences", "git_revision"]

PACKAGES = ("gearwalk", "numpy", "scipy", "pandas", "pyarrow", "numba", "pymoo", "SALib",
            "matplotlib", "jinja2", "snakemake")


def git_revision(root) -> str:
    """The checkout's git revision (with a note when it has uncommitted changes), or
    ``unknown``."""
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        rev = out.stdout.strip() or "unknown"
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10).stdout.strip()
        return rev + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(config: dict, benchmarks, root=".") -> dict:
    """Config hash, package versions, git revision and stage run times."""
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            versions[p] = "not installed"
    times, spans = [], []
    for f in benchmarks:
        b = pd.read_csv(f, sep="\t")
        times.append({"stage": Path(f).stem, "wall_s": float(b["s"].iloc[-1]),
                      "cpu_s": float(b["cpu_time"].iloc[-1]),
                      "max_rss_MB": float(b["max_rss"].iloc[-1])})
        end = Path(f).stat().st_mtime  # written when the job ended
        spans.append((end - times[-1]["wall_s"], end))
    text = json.dumps(config, sort_keys=True)
    return {"config_sha256": hashlib.sha256(text.encode()).hexdigest(), "versions": versions,
            "git": git_revision(root), "python": platform.python_version(),
            "machine": f"{platform.machine()}, {platform.system()}",
            "stage_times": pd.DataFrame(times), "elapsed_s": elapsed(spans),
            "config_text": json.dumps(config, indent=1)}


def elapsed(spans) -> float | None:
    """The wall time of the run that made the jobs ``(start, end)``: from the first start to
    the last end, or None when the jobs did not run as one run (the span exceeds the jobs'
    summed times plus 2 s of scheduling per job: some were made by an earlier run).

    >>> elapsed([(0.0, 10.0), (2.0, 12.0), (12.5, 20.0)])
    20.0
    >>> elapsed([(0.0, 10.0), (500.0, 510.0)]) is None
    True
    """
    if not spans:
        return None
    span = max(e for _, e in spans) - min(s for s, _ in spans)
    busy = sum(e - s for s, e in spans)
    return float(span) if span <= busy + 2.0 * len(spans) else None


def _get(config: dict, dotted: str):
    node = config
    for k in dotted.split("."):
        if not isinstance(node, dict) or k not in node:
            return None
        node = node[k]
    return node


# keys whose difference is no departure from the paper's study (where the results go)
NOT_SETTINGS = ("results_dir",)


def _show(v) -> str:
    """A config value as the banner shows it: as Python writes it, but a number Python would
    write with an exponent readable (1×10⁻⁶, not 1e-06)."""
    if isinstance(v, float) and "e" in repr(v):
        return power_of_ten(f"{v:.6g}")
    return repr(v)


def _diff(ours, theirs, prefix: str, out: list) -> None:
    """Append ``key = ours (the paper's study: theirs)`` for every difference of two nested
    configs; a section one has and the other has not is one line."""
    if isinstance(ours, dict) and isinstance(theirs, dict):
        for k in sorted(set(ours) | set(theirs), key=str):
            key = f"{prefix}.{k}" if prefix else str(k)
            if key.split(".")[0] in NOT_SETTINGS:
                continue
            if k not in ours:
                out.append(f"{key} = (removed) (the paper's study: "
                           f"{'a section' if isinstance(theirs[k], dict) else _show(theirs[k])})")
            elif k not in theirs:
                out.append(f"{key} = {_show(ours[k])} (the paper's study: none)")
            else:
                _diff(ours[k], theirs[k], key, out)
    elif ours != theirs:
        out.append(f"{prefix} = {_show(ours)} (the paper's study: {_show(theirs)})")


def config_differences(config: dict, paper_config: dict | None) -> list[str]:
    """Every key of the resolved ``config`` that differs from the paper's study config
    (``config/config.yaml`` with the schema's defaults), as ``key = ours (the paper's
    study: theirs)``: the model compared parameter by parameter after its preset is
    resolved, a removed case or form as one line. Empty without ``paper_config``."""
    if not paper_config:
        return []
    from ..definitions.study import without_removed
    from ..sets import study_model

    ours, theirs = without_removed(config), without_removed(paper_config)
    out = []
    mo, mt = study_model(ours.get("model")), study_model(theirs.get("model"))
    for k in sorted(set(mo) | set(mt)):
        if mo.get(k) != mt.get(k):
            out.append(f"model.{k} = {_show(mo.get(k))} (the paper's study: {_show(mt.get(k))})")
    _diff({k: v for k, v in ours.items() if k != "model"},
          {k: v for k, v in theirs.items() if k != "model"}, "", out)
    return out
