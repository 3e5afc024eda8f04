"""A finished study from Python, and two runs side by side.

:func:`load_study` opens a results folder (``results/``, ``results_test/``, an own study's):
its tables as DataFrames (read verified, their units in ``df.attrs["gearwalk"]["units"]``),
its summary, its report, and which stages are missing or stale. :func:`compare` puts two
runs' criteria side by side with the change in percent and plots them.

    >>> study = gearwalk.load_study("results")          # doctest: +SKIP
    >>> study.stages                                     # doctest: +SKIP
    >>> study["doe/responses"].head()                    # doctest: +SKIP
    >>> gearwalk.compare(gearwalk.simulate(), gearwalk.simulate({"K_p": 500.0}))  # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..definitions.criteria import CRITERIA, CRITERIA_UNITS
from ..io import ResultFileError, read_csv, read_json, read_parquet

__all__ = ["STAGES", "Study", "load_study", "Comparison", "compare"]

# each stage's primary outputs (relative to the results folder; a pattern must match at
# least one file) and the stages whose outputs it reads
STAGES = {
    "validation": (("validation/baseline.parquet", "validation/criteria.json"), ()),
    "members": (("identification/ensemble/members.json",), ()),
    "identify": (("identification/summary.json", "identification/ranking.csv"), ("members",)),
    "doe": (("doe/samples.parquet", "doe/responses.parquet"), ()),
    "sensitivity": (("sensitivity/contributions.csv", "sensitivity/summary.json"), ("doe",)),
    "gsa": (("gsa/indices.csv", "gsa/summary.json"), ("doe",)),
    "optimise": (("optimisation/*/optimum.json",), ("validation",)),
    "optima": (("optimisation/tables4_6.csv", "optimisation/series.parquet"), ("optimise",)),
    "nsga2": (("pareto/front.parquet", "pareto/evaluations.parquet"), ("optimise",)),
    "robustness": (("robustness/grid.parquet",), ("optimise", "nsga2")),
    "robust": (("robust/front.parquet", "robust/picks.csv"), ("nsga2",)),
    "uncertain": (("uncertain/optimum.json", "uncertain/price.csv"),
                  ("members", "optimise", "robust")),
    "report": (("report/report.html", "report/summary.json"),
               ("identify", "sensitivity", "gsa", "optima", "robustness", "uncertain")),
}


@dataclass
class Study:
    """A finished (or partly finished) study on disk.

    Attributes
    ----------
    folder : Path
        The results folder.
    summary : dict
        The report stage's headline results (``report/summary.json``; empty when missing).
    stages : DataFrame
        One row per stage: ``stage``, ``state`` (``done``, ``missing`` or ``stale``: a primary
        output older than one of a stage it reads), ``outputs``.
    """

    folder: Path
    summary: dict = field(default_factory=dict)
    stages: pd.DataFrame = field(default_factory=pd.DataFrame)

    @property
    def report(self) -> Path | None:
        """The HTML report, or None when it has not been made."""
        p = self.folder / "report" / "report.html"
        return p if p.is_file() else None

    @property
    def missing(self) -> list[str]:
        """The stages with a primary output missing."""
        return list(self.stages.loc[self.stages["state"] == "missing", "stage"])

    @property
    def stale(self) -> list[str]:
        """The stages whose outputs are older than those of a stage they read."""
        return list(self.stages.loc[self.stages["state"] == "stale", "stage"])

    def files(self, kind: str = "parquet") -> list[str]:
        """The results of one kind (``parquet``, ``csv``, ``json``), relative, without the
        suffix: the keys ``study[...]`` takes."""
        return sorted(str(p.relative_to(self.folder).with_suffix("")) for p in
                      self.folder.rglob(f"*.{kind}")
                      if not any(s.startswith(".") for s in p.relative_to(self.folder).parts)
                      and not p.name.endswith(".units.json") and "logs" not in p.parts)

    def __getitem__(self, name: str):
        """A result by its path relative to the folder, with or without its suffix
        (``"doe/responses"``, ``"validation/table2.csv"``): a DataFrame for Parquet and CSV
        (a CSV's units from its ``.units.json`` in ``attrs["gearwalk"]["units"]``), a dict for
        JSON. Verified as the workflow reads it (``ResultFileError`` when damaged)."""
        p = self.folder / name
        if not p.suffix:
            found = [p.with_suffix(s) for s in (".parquet", ".csv", ".json")
                     if p.with_suffix(s).is_file()]
            if not found:
                raise KeyError(f"{name}: no such result in {self.folder}")
            p = found[0]
        return read_result(p)

    def __repr__(self) -> str:
        c = self.summary.get("counts") or {}
        verdict = (f"; {c.get('reproduced', 0)} reproduced, {c.get('partly', 0)} partly, "
                   f"{c.get('not', 0)} not" if c else "")
        return (f"Study({str(self.folder)!r}: {len(self.stages) - len(self.missing)} of "
                f"{len(self.stages)} stages made, missing {self.missing or 'none'}, stale "
                f"{self.stale or 'none'}{verdict})")


def read_result(path) -> pd.DataFrame | dict:
    """One result file as the study holds it: a Parquet or CSV table (units in
    ``df.attrs["gearwalk"]["units"]``) or a JSON result (a dict)."""
    path = Path(path)
    if path.suffix == ".parquet":
        return read_parquet(path)
    if path.suffix == ".json":
        return read_json(path)
    if path.suffix == ".csv":
        return read_csv(path)
    raise ResultFileError(f"{path}: not a result file; allowed: .parquet, .csv, .json")


def load_study(results_dir="results") -> Study:
    """Open a study's results folder.

    Parameters
    ----------
    results_dir : path-like
        The folder (the config's ``results_dir``).

    Returns
    -------
    Study
        Its summary, the state of each stage (:data:`STAGES`), and its results by name.

    Raises
    ------
    ResultFileError
        When the folder does not exist.
    """
    folder = Path(results_dir)
    if not folder.is_dir():
        raise ResultFileError(f"{folder}: no such results folder (run the study: snakemake "
                              "--cores all)")
    rows, newest = [], {}
    for stage, (outputs, reads) in STAGES.items():
        found = [sorted(folder.glob(o)) if "*" in o else [folder / o] for o in outputs]
        have = [p for ps in found for p in ps if p.is_file()]
        if any(not any(p.is_file() for p in ps) for ps in found):
            state = "missing"
        else:
            oldest = min(p.stat().st_mtime for p in have)
            newest[stage] = max(p.stat().st_mtime for p in have)
            state = ("stale" if any(newest.get(r, 0.0) > oldest + 1.0 for r in reads)
                     else "done")
        rows.append({"stage": stage, "state": state, "outputs": ", ".join(outputs)})
    summary = {}
    if (folder / "report" / "summary.json").is_file():
        summary = read_json(folder / "report" / "summary.json")
    return Study(folder, summary, pd.DataFrame(rows))


def _criteria_of(run) -> dict:
    """The criteria of a run given as a SimulationResult, a criteria dict, or a Parquet file
    saved by ``python -m gearwalk simulate --out``."""
    if hasattr(run, "criteria") and callable(run.criteria):
        return run.criteria()
    if isinstance(run, dict):
        return run
    df = read_parquet(run)
    crit = (df.attrs.get("gearwalk") or {}).get("criteria") or df.attrs.get("criteria")
    if crit is None:
        raise ResultFileError(f"{run}: has no criteria in its metadata (save runs with python "
                              "-m gearwalk simulate --out)")
    return crit


@dataclass
class Comparison:
    """Two runs' criteria side by side (:func:`compare`).

    Attributes
    ----------
    table : DataFrame
        Index the criteria; columns the two labels, ``unit`` and ``change_pct`` (the second
        against the first).
    """

    table: pd.DataFrame

    def to_frame(self) -> pd.DataFrame:
        return self.table.copy()

    def __repr__(self) -> str:
        return self.table.to_string(float_format=lambda v: f"{v:.6g}")

    def _repr_html_(self) -> str:
        return self.table.to_html(float_format=lambda v: f"{v:.4g}")

    def plot(self, ax=None, path=None):
        """The change of each criterion [%], as bars (on ``ax`` when given); returns the
        figure."""
        import matplotlib.pyplot as plt

        from ..runplots import save_figure

        t = self.table.dropna(subset=["change_pct"])
        if ax is None:
            fig, ax = plt.subplots(figsize=(7, 0.35 * len(t) + 1.2))
        else:
            fig = ax.figure
        colors = ["tab:green" if v < 0 else "tab:red" for v in t["change_pct"]]
        ax.barh(t.index, t["change_pct"], color=colors)
        ax.axvline(0.0, color="k", lw=0.8)
        a, b = self.table.columns[:2]
        ax.set_xlabel(f"{b} against {a} [%]")
        ax.invert_yaxis()
        ax.grid(alpha=0.3, axis="x")
        return save_figure(fig, path) if path is not None else fig


def compare(a, b, labels=("a", "b")) -> Comparison:
    """Two runs' criteria side by side, with the change of the second against the first.

    Parameters
    ----------
    a, b : SimulationResult, dict or path-like
        A run, its criteria, or a Parquet file saved by ``simulate --out``.
    labels : (str, str)
        The columns' names.

    Returns
    -------
    Comparison
        ``.table`` (the criteria, their units and the change in percent) and ``.plot()``.
    """
    ca, cb = _criteria_of(a), _criteria_of(b)
    rows = {}
    for k in CRITERIA:
        x, y = ca.get(k), cb.get(k)
        num = isinstance(x, (int, float)) and isinstance(y, (int, float))
        rows[k] = {labels[0]: x, labels[1]: y, "unit": CRITERIA_UNITS.get(k, ""),
                   "change_pct": 100.0 * (y / x - 1.0) if num and x else float("nan")}
    if "status" in ca or "status" in cb:
        rows["status"] = {labels[0]: ca.get("status"), labels[1]: cb.get("status"),
                          "unit": "", "change_pct": float("nan")}
    return Comparison(pd.DataFrame.from_dict(rows, orient="index"))
