"""The paper's published numbers (Tables 2-7, Section 3.3) and side-by-side tables.

The numbers the study is compared with form a :class:`Reference`: :data:`PAPER`
by default, or a user's own (drop tests, flight data, another study) from a YAML
file of the same layout (:func:`load_reference`; ``config/reference_template.yaml``
is the paper's, written out). Any section may be left out; what is absent is not
compared (and, in the identification, not fitted).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..core.errors import InputError
from .parameters import PARAMETERS

# Table 2: mathematical model and virtual prototype, baseline parameters
TABLE2 = {
    "x_f": {"unit": "m", "model": 488.4, "prototype": 483.1},
    "sigma_max": {"unit": "-", "model": 0.83, "prototype": 0.91},
    "lambda_max": {"unit": "rad", "model": 0.074, "prototype": 0.077},
    "M_b_max": {"unit": "N*m", "model": 25100.0, "prototype": 25100.0},
}

# Section 3.3: constraint references of Eqs. 15-18
REFERENCES = {"x_f0": 488.4, "A_lambda_max0": 0.023, "A_Mb_max0": 6600.0}

# Table 3: percent contributions (rows: parameters, columns: responses)
TABLE3_RESPONSES = ("x_f", "lambda_max", "A_lambda", "A_lambda_hf", "A_Mb_hf")
TABLE3 = {
    "k_lambda": (16.67, 31.70, 12.28, 18.29, 2.53, 16.29),
    "c_lambda": (11.10, 19.08, 19.41, 13.35, 18.62, 16.31),
    "k_tx": (8.19, 5.41, 5.15, 4.44, 4.39, 5.52),
    "c_tx": (5.91, 5.05, 4.40, 5.57, 3.43, 4.87),
    "P_0": (7.94, 3.57, 6.19, 3.11, 6.44, 5.45),
    "P_x": (5.03, 2.78, 3.02, 4.05, 4.63, 3.90),
    "K_p": (24.04, 13.63, 12.22, 12.73, 20.32, 16.59),
    "K_I": (12.75, 12.67, 25.45, 17.44, 15.05, 16.67),
    "K_D": (8.37, 6.11, 11.88, 21.02, 24.59, 14.39),
}
TABLE3_TOP5 = ("k_lambda", "c_lambda", "K_p", "K_I", "K_D")

# Table 3's ranges (its caption; the structure's +-10 % of Table 1, Section 4.1)
TABLE3_RANGES = {"P_0": (0.0, 2.0), "P_x": (8.0, 10.0), "K_p": (10.0, 2000.0),
                 "K_I": (0.0, 3000.0), "K_D": (0.0, 30.0),
                 "k_lambda": (1571400.0, 1920600.0), "c_lambda": (12420.0, 15180.0),
                 "k_tx": (1342800.0, 1641200.0), "c_tx": (1782.0, 2178.0)}

# Section 3.2, Fig. 6: the baseline's frequency content [Hz] (FFT from 2 Hz). 1.5-2.5 s: "the
# main frequency of the excitation braking torque is 4Hz, and the frequency of the response
# gear walk is mainly composed of 4Hz, 8Hz and 12Hz"; 8-9 s: "the braking frequency components
# consist of 6Hz and 11Hz, which are the same as the gear walk frequency components"; Fig.
# 6(a): "as times goes by, the frequency decreases".
FIG6 = {"windows": ((1.5, 2.5), (8.0, 9.0)),
        "torque": ((4.0,), (6.0, 11.0)), "gear_walk": ((4.0, 8.0, 12.0), (6.0, 11.0)),
        "falling": True}

# Tables 4-6: single-objective optima
OPTIMA = {
    "structure_feedback": {"table": 4, "x_f": 457.5, "lambda_max": 0.066, "improvement": 10.81,
                           "variables": {"K_p": 544, "K_I": 2880, "K_D": 5,
                                         "k_lambda": 1920600, "c_lambda": 15180}},
    "feedback": {"table": 5, "x_f": 456.9, "lambda_max": 0.073, "improvement": 1.35,
                 "variables": {"K_p": 544, "K_I": 2236, "K_D": 6}},
    "feedforward": {"table": 6, "x_f": 488.3, "lambda_max": 0.055, "improvement": 25.68,
                    "variables": {"K_p": 1056, "K_I": 2117, "K_D": 6, "b": 64}},
}

# Table 7: Pareto set (K_p, K_I, K_D, b, lambda_max, x_f)
TABLE7 = [
    (529, 2078, 6, 675, 0.0732, 456.1),
    (886, 1914, 6, 202, 0.0653, 460.7),
    (478, 2750, 5.5, 145, 0.0618, 465.1),
    (531, 872, 8.7, 114, 0.0566, 469.8),
    (799, 1513, 7, 81, 0.0559, 480.4),
    (1085, 2117, 6, 49, 0.0550, 488.0),
    (853, 1177, 8, 39, 0.0546, 494.0),
    (948, 2456, 5, 28, 0.0542, 500.5),
    (912, 2530, 7, 17, 0.0539, 506.3),
]


@dataclass(frozen=True)
class Reference:
    """Published (or measured) results to compare with, in the layout of the paper's tables.

    Attributes
    ----------
    name : str
        How the report names the source ("the paper", "drop test 2025", ...).
    table2 : dict
        ``{quantity: {"unit", "model", "prototype"}}``: the baseline's results
        (``model`` is what is compared and fitted).
    references : dict
        ``x_f0``, ``A_lambda_max0``, ``A_Mb_max0`` of Eqs. 15-18.
    table3 : dict
        ``{parameter: six percentages}`` (Table 3's five responses and the average).
    optima : dict
        ``{case: {"table", "x_f", "lambda_max", "improvement", "variables"}}``.
    table7 : list
        ``(K_p, K_I, K_D, b, lambda_max, x_f)`` rows.
    """

    name: str = "the paper"
    table2: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)
    table3: dict = field(default_factory=dict)
    optima: dict = field(default_factory=dict)
    table7: list = field(default_factory=list)

    @property
    def is_paper(self) -> bool:
        return self == PAPER

    def table3_frame(self) -> pd.DataFrame:
        """Table 3 as a DataFrame (percent; ``average`` column last)."""
        return pd.DataFrame(self.table3, index=[*TABLE3_RESPONSES, "average"]).T

    @property
    def table3_top5(self) -> tuple:
        t = self.table3_frame()
        return tuple(t["average"].sort_values(ascending=False).index[:5]) if len(t) else ()

    def to_dict(self) -> dict:
        """Plain layout of the YAML file (what :func:`load_reference` reads)."""
        return {"name": self.name, "table2": self.table2, "references": self.references,
                "table3": {k: list(v) for k, v in self.table3.items()},
                "optima": self.optima, "table7": [list(r) for r in self.table7]}


PAPER = Reference("the paper", TABLE2, REFERENCES, TABLE3, OPTIMA, TABLE7)


def load_reference(path=None) -> Reference:
    """The reference data in ``path`` (YAML, the layout of :meth:`Reference.to_dict`), or
    :data:`PAPER` when ``path`` is None.

    Raises
    ------
    ValueError
        For a missing file, unknown sections, or rows of the wrong length (the message
        names the file and the section).
    """
    if path is None:
        return PAPER
    import yaml

    path = Path(path)
    if not path.is_file():
        raise InputError(f"reference_data: {path}: no such file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise InputError(f"reference_data: {path}: not valid YAML{where} "
                         f"({getattr(exc, 'problem', None) or exc}); allowed: a YAML file in "
                         "the layout of config/reference_template.yaml") from None
    except UnicodeDecodeError:
        raise InputError(f"reference_data: {path}: not a text file; allowed: a YAML file") \
            from None
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise InputError(f"reference_data: {path}: holds a {type(data).__name__}; allowed: a "
                         "mapping of sections (name, table2, references, table3, optima, "
                         "table7)")
    known = {"name", "table2", "references", "table3", "optima", "table7"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(f"reference_data: {path}: unknown sections {unknown}; allowed: "
                         + ", ".join(sorted(known)))
    def number(where, v, positive=True):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v in (
                float("inf"), float("-inf")) or (positive and v <= 0):
            raise InputError(f"reference_data: {path}: {where}: value {v!r}; allowed: a finite "
                             + ("positive " if positive else "") + "number")

    if "name" in data and not isinstance(data["name"], str):
        raise InputError(f"reference_data: {path}: name: value {data['name']!r}; allowed: a "
                         "text (whose numbers they are: 'drop test 2024')")
    for sec in ("table2", "references", "table3", "optima"):
        if not isinstance(data.get(sec) or {}, dict):
            raise InputError(f"reference_data: {path}: {sec} must be a mapping")
    for q, row in (data.get("table2") or {}).items():
        if q not in TABLE2:
            raise InputError(f"reference_data: {path}: table2.{q}: unknown quantity; allowed: "
                             + ", ".join(TABLE2))
        if not isinstance(row, dict) or "model" not in row:
            raise InputError(f"reference_data: {path}: table2.{q} needs a 'model' value")
        for col in ("model", "prototype"):
            if col in row:
                number(f"table2.{q}.{col}", row[col])
    for k, v in (data.get("references") or {}).items():
        if k not in REFERENCES:
            raise InputError(f"reference_data: {path}: references.{k}: unknown; allowed: "
                             + ", ".join(REFERENCES))
        number(f"references.{k}", v)
    for case, o in (data.get("optima") or {}).items():
        if not isinstance(o, dict):
            raise InputError(f"reference_data: {path}: optima.{case} must be a mapping (x_f, "
                             "lambda_max, improvement, variables, table)")
        for q in ("x_f", "lambda_max", "improvement", "variables"):
            if q not in o:
                raise InputError(f"reference_data: {path}: optima.{case} needs {q}")
        for q in ("x_f", "lambda_max"):
            number(f"optima.{case}.{q}", o[q])
        number(f"optima.{case}.improvement", o["improvement"], positive=False)
        if not isinstance(o["variables"], dict) or not o["variables"]:
            raise InputError(f"reference_data: {path}: optima.{case}.variables: value "
                             f"{o['variables']!r}; allowed: a mapping of the optimum's "
                             "parameters to their values")
        for k, v in o["variables"].items():
            if k not in PARAMETERS:
                raise InputError(f"reference_data: {path}: optima.{case}.variables.{k}: "
                                 "unknown parameter; allowed: " + ", ".join(PARAMETERS))
            number(f"optima.{case}.variables.{k}", v, positive=False)
        if "table" in o and (isinstance(o["table"], bool) or not isinstance(o["table"], int)):
            raise InputError(f"reference_data: {path}: optima.{case}.table: value "
                             f"{o['table']!r}; allowed: the number of the paper's table")
        unknown = sorted(set(o) - {"x_f", "lambda_max", "improvement", "variables", "table"})
        if unknown:
            raise InputError(f"reference_data: {path}: optima.{case}: unknown keys {unknown}; "
                             "allowed: x_f, lambda_max, improvement, variables, table")
    for k, v in (data.get("table3") or {}).items():
        if k not in PARAMETERS:
            raise InputError(f"reference_data: {path}: table3.{k}: unknown parameter; "
                             "allowed: " + ", ".join(PARAMETERS))
        if not isinstance(v, (list, tuple)):
            raise InputError(f"reference_data: {path}: table3.{k}: value {v!r}; allowed: 6 "
                             "numbers")
        for j, x in enumerate(v):
            number(f"table3.{k}[{j}]", x, positive=False)
            if x < 0:
                raise InputError(f"reference_data: {path}: table3.{k}[{j}]: value {x!r}; "
                                 "allowed: a contribution >= 0 [%]")
        if len(v) != 6:
            raise InputError(f"reference_data: {path}: table3.{k} needs 6 values "
                             "(x_f, lambda_max, A_lambda, A_lambda_hf, A_Mb_hf, average)")
    if not isinstance(data.get("table7") or [], list):
        raise InputError(f"reference_data: {path}: table7 must be a list of rows")
    for i, r in enumerate(data.get("table7") or []):
        if not isinstance(r, (list, tuple)) or len(r) != 6:
            raise InputError(f"reference_data: {path}: table7[{i}] needs 6 values "
                             "(K_p, K_I, K_D, b, lambda_max, x_f)")
        for j, x in enumerate(r):
            number(f"table7[{i}][{j}]", x, positive=j >= 3)
    return Reference(str(data.get("name", path.stem)), data.get("table2") or {},
                     data.get("references") or {},
                     {k: tuple(v) for k, v in (data.get("table3") or {}).items()},
                     data.get("optima") or {}, [tuple(r) for r in data.get("table7") or []])


def reference_from_input(paths) -> Reference:
    """The reference of a rule's ``reference`` input: a one-file list, or empty for the paper."""
    paths = list(paths or [])
    return load_reference(paths[0] if paths else None)


def table3() -> pd.DataFrame:
    """The paper's Table 3 as a DataFrame (percent; ``average`` column last)."""
    return PAPER.table3_frame()


def optimum_table(case: str, variables: dict, criteria: dict, baseline: dict,
                  reference: Reference = PAPER) -> pd.DataFrame:
    """Tables 4-6 layout for one case: the paper's row and ours.

    Columns: ``source``, ``x_f`` [m], ``x_f_change_pct`` (against the
    source's own baseline x_f), ``lambda_max`` [rad], ``lambda_improvement_pct``
    (reduction against the source's baseline lambda_max), then the variables.
    """
    rows = []
    p = reference.optima.get(case)
    if p is not None:  # a case of the reference's: its published row first
        rows.append({"source": f"{reference.name} (Table {p.get('table', '-')})", "x_f": p["x_f"],
                     "x_f_change_pct": 100.0 * (p["x_f"] / reference.table2["x_f"]["model"] - 1.0),
                     "lambda_max": p["lambda_max"], "lambda_improvement_pct": p["improvement"],
                     **{k: float(v) for k, v in p["variables"].items()}})
    ours = {"source": "this model", "x_f": criteria["x_f"],
            "x_f_change_pct": 100.0 * (criteria["x_f"] / baseline["x_f"] - 1.0),
            "lambda_max": criteria["lambda_max"],
            "lambda_improvement_pct": 100.0 * (1.0 - criteria["lambda_max"] / baseline["lambda_max"]),
            **variables}
    return pd.DataFrame(rows + [ours])


def table7(front: pd.DataFrame, baseline: dict, reference: Reference = PAPER) -> pd.DataFrame:
    """Table 7 layout: the paper's Pareto set and ours, % changes against each baseline.

    ``lambda_improvement_pct`` is a reduction (positive: a gentler gear walk than the
    baseline's); ``x_f_change_pct`` a change (positive: a longer stop), the sign convention of
    Tables 4-6 (:func:`optimum_table`).
    """
    rows = []
    t2 = reference.table2
    for K_p, K_I, K_D, b, lam, xf in reference.table7:
        rows.append({"source": "paper" if reference.is_paper else reference.name,
                     "K_p": K_p, "K_I": K_I, "K_D": K_D, "b": b, "lambda_max": lam,
                     "lambda_improvement_pct": 100.0 * (1 - lam / t2["lambda_max"]["model"]),
                     "x_f": xf, "x_f_change_pct": 100.0 * (xf / t2["x_f"]["model"] - 1)})
    for r in front.sort_values("lambda_max", ascending=False).itertuples():
        rows.append({"source": "this model", "K_p": r.K_p, "K_I": r.K_I, "K_D": r.K_D, "b": r.b,
                     "lambda_max": r.lambda_max,
                     "lambda_improvement_pct": 100.0 * (1 - r.lambda_max / baseline["lambda_max"]),
                     "x_f": r.x_f, "x_f_change_pct": 100.0 * (r.x_f / baseline["x_f"] - 1)})
    return pd.DataFrame(rows)
