"""The published evidence the identification is scored on: targets and statements.

Group A, the *targets*: the thirteen published operating points with their responses -- the
baseline of Table 2 (``x_f``, ``sigma_max``, ``lambda_max``, ``M_b_max``) and the twelve
designs of Tables 4-7 (``x_f`` and ``lambda_max`` each): 28 targets, and the Table 7 trend
``lambda_max(b = 17) / lambda_max(b = 675)`` (the paper's 0.0539/0.0732).

Group B, the *statements*: Section 3.3's amplitude references of the baseline, Section
5.1.4's amplitude limits of the three optima, and the feasibility of every published design
under the paper's own constraints (Eqs. 15-18 for Tables 4-6, 16-18 for Table 7) against the
model's own baseline.

Residuals are relative errors divided by their tolerance (Table 2: 5 %, the designs' ``x_f``:
5 %, ``lambda_max``: 10 %), so ``|z| <= 1`` means "within tolerance".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..definitions.paper import PAPER, TABLE7, Reference

FAILED_J = 1.0e3
TABLE2_QUANTITIES = ("x_f", "sigma_max", "lambda_max", "M_b_max")
DEFAULT_TOLERANCES = {"table2": 0.05, "x_f": 0.05, "lambda_max": 0.10, "spearman": 0.9,
                      "ratio": 0.05}
RATIO_PAPER = TABLE7[-1][4] / TABLE7[0][4]  # lambda_max(b = 17) / lambda_max(b = 675) = 0.736


def published_designs(reference: Reference = PAPER) -> list[dict]:
    """The published operating points and their responses (the paper's: thirteen).

    Parameters
    ----------
    reference : Reference
        Where the targets come from (:data:`gearwalk.definitions.paper.PAPER`, or a user's data).

    Returns
    -------
    list of dict
        ``name`` (``baseline``, ``table4`` ... ``table7_9``), ``table``,
        ``overrides`` (the design's parameters; the baseline has none) and
        ``targets`` (``{quantity: published value}``). The Table 7 rows come in
        the order of decreasing ``b``.
    """
    t2 = reference.table2
    out = [{"name": "baseline", "table": 2, "overrides": {},
            "targets": {q: t2[q]["model"] for q in TABLE2_QUANTITIES if q in t2}}]
    for case, o in reference.optima.items():
        out.append({"name": f"table{o.get('table', case)}", "table": o.get("table", 4),
                    "case": case,
                    "overrides": {k: float(v) for k, v in o["variables"].items()},
                    "targets": {"x_f": o["x_f"], "lambda_max": o["lambda_max"]}})
    rows = sorted(reference.table7, key=lambda r: -float(r[3]))
    for i, (K_p, K_I, K_D, b, lam, xf) in enumerate(rows, start=1):
        out.append({"name": f"table7_{i}", "table": 7,
                    "overrides": {"K_p": float(K_p), "K_I": float(K_I), "K_D": float(K_D),
                                  "b": float(b)},
                    "targets": {"x_f": xf, "lambda_max": lam}})
    return out


# Published statements on the STFT amplitudes (secondary targets):
# Section 3.3, the baseline's references of Eqs. 16-18 ...
SECTION33 = {"A_lambda_max": 0.023, "A_Mb_max": 6600.0}
# ... and Section 5.1.4, the three single-objective optima: "apart from the maximum
# gear walk angle amplitudes, all the other amplitudes are smaller than 0.004 rad. When
# the frequency is high, the gear walk angle amplitudes are all smaller than 5e-4 rad
# and the braking torque amplitudes are smaller than 400 N m."
SECTION514 = {"A_lambda": 0.004, "A_lambda_hf": 5.0e-4, "A_Mb_hf": 400.0}


def secondary_table(criteria: pd.DataFrame, designs=None, tolerance: float = 0.10,
                    reference: Reference = PAPER,
                    reference_tolerance: float = 0.20) -> pd.DataFrame:
    """The published statements on amplitudes and feasibility, checked for one parameter set.

    Rows (``kind``):

    - ``section 3.3``: the baseline's ``A_lambda_max`` and ``A_Mb_max`` against
      0.023 rad and 6600 N m (two-sided);
    - ``section 5.1.4``: Tables 4-6's ``A_lambda <= 0.004`` rad,
      ``A_lambda_hf <= 5e-4`` rad, ``A_Mb_hf <= 400`` N m (one-sided);
    - ``feasible``: Eqs. 16-18 of every published design against this model's
      own baseline references (``A_lambda <= A_lambda_max0 / 2``,
      ``A_lambda_hf <= A_lambda_max0 / 10``, ``A_Mb_hf <= A_Mb_max0 / 10``),
      and Eq. 15 (``x_f <= x_f0``) for Tables 4-6, as the paper's optima
      satisfied them (one-sided).

    The Section 3.3 rows take the reference's ``A_lambda_max0`` and ``A_Mb_max0``
    (when it has them); the Section 5.1.4 rows are the paper's statements and
    are checked for the paper only.

    ``z`` is the relative excess over the limit divided by ``tolerance`` (0 when
    satisfied), or for the two-sided Section 3.3 rows the relative error divided by
    ``reference_tolerance`` (20 %: a reference read off an STFT, "larger than 0.012 rad",
    "larger than 4000 N", is looser than a tabulated number).
    """
    designs = designs or published_designs(reference)
    base = criteria.iloc[0]
    ok = (criteria["status"] == "ok").to_numpy()
    rows = []

    def add(kind, design, q, ours, limit, two_sided=False):
        ratio = ours / limit - 1.0 if np.isfinite(ours) else np.inf
        z = ratio / reference_tolerance if two_sided else max(ratio, 0.0) / tolerance
        rows.append({"kind": kind, "design": design, "quantity": q, "limit": limit,
                     "ours": ours, "excess_pct": 100.0 * ratio, "z": z,
                     "two_sided": two_sided})

    sec33 = {q: reference.references[f"{q}0"] for q in SECTION33
             if f"{q}0" in reference.references}
    for q, v in sec33.items():
        add("section 3.3", "baseline", q, float(base[q]) if ok[0] else np.nan, v, True)
    refs = {"A_lambda": 0.5 * base["A_lambda_max"], "A_lambda_hf": 0.1 * base["A_lambda_max"],
            "A_Mb_hf": 0.1 * base["A_Mb_max"], "x_f": base["x_f"]}
    for i, (d, (_, c)) in enumerate(zip(designs, criteria.iterrows())):
        if d["table"] == 2:
            continue
        val = (lambda q: float(c[q]) if ok[i] else np.nan)
        if d["table"] in (4, 5, 6) and reference.is_paper:
            for q, v in SECTION514.items():
                add("section 5.1.4", d["name"], q, val(q), v)
        for q in ("A_lambda", "A_lambda_hf", "A_Mb_hf") + (("x_f",) if d["table"] != 7 else ()):
            add("feasible", d["name"], q, val(q), float(refs[q]))
    return pd.DataFrame(rows, columns=["kind", "design", "quantity", "limit", "ours",
                                       "excess_pct", "z", "two_sided"])


def statement_counts(reference: Reference = PAPER) -> tuple[int, int]:
    """How many statements :func:`secondary_table` checks for ``reference``, and how many
    published designs have feasibility rows (what group B's limits can ask at most)."""
    n = sum(f"{q}0" in reference.references for q in SECTION33)
    designs = [d for d in published_designs(reference) if d["table"] != 2]
    for d in designs:
        n += len(SECTION514) if d["table"] in (4, 5, 6) and reference.is_paper else 0
        n += 3 + (d["table"] != 7)
    return n, len(designs)


def _tolerance(design: dict, quantity: str, tol: dict) -> float:
    return tol["table2"] if design["table"] == 2 else tol[quantity]


def residual_table(criteria: pd.DataFrame, designs=None, tolerances=None) -> pd.DataFrame:
    """Every target's residual for one parameter set.

    Parameters
    ----------
    criteria : DataFrame
        The criteria of the designs' runs, one row per design in the order of
        ``designs`` (with ``status``).
    designs : list of dict, optional
        :func:`published_designs` (default).
    tolerances : dict, optional
        :data:`DEFAULT_TOLERANCES` keys.

    Returns
    -------
    DataFrame
        ``design table quantity paper ours error_pct tolerance_pct z status``.
    """
    designs = designs or published_designs()
    tol = {**DEFAULT_TOLERANCES, **(tolerances or {})}
    rows = []
    for d, (_, c) in zip(designs, criteria.iterrows()):
        for q, v in d["targets"].items():
            ours = float(c[q]) if c["status"] == "ok" else np.nan
            t = _tolerance(d, q, tol)
            err = ours / v - 1.0
            rows.append({"design": d["name"], "table": d["table"], "quantity": q, "paper": v,
                         "ours": ours, "error_pct": 100.0 * err, "tolerance_pct": 100.0 * t,
                         "z": err / t, "status": c["status"]})
    return pd.DataFrame(rows)


