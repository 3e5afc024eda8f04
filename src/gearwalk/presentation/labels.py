"""Column headers in words, with units, as the report shows its tables.

The result files keep their column names (``lambda_improvement_pct``, ``x_f_wet``): they
are what a script reads. The report shows the same columns as an engineer reads them:
the paper's symbols, words for the rest, the unit in brackets (``K_p [MPa]``,
``λ_max wet [rad]``, ``λ_max improvement [%]``).
"""

from __future__ import annotations

from ..io import csv_units

__all__ = ["header"]

# the paper's symbols as the report writes them
SYMBOLS = {
    "lambda_max": "λ_max", "A_lambda_hf": "A_λ(≥10 Hz)", "A_lambda": "A_λ",
    "A_Mb_hf": "A_Mb(≥10 Hz)", "x_f": "x_f", "K_p": "K_p", "K_I": "K_I", "K_D": "K_D",
    "k_lambda": "k_λ", "c_lambda": "c_λ", "sigma_max": "σ_max", "sigma_m": "σ_m", "b": "b",
    "M_b": "M_b", "I_min": "I_min", "I_max": "I_max", "N_d": "N_d", "P_m": "P_m",
    "b_scale": "b_scale", "tau_torque": "τ_torque", "J_all": "J (all targets)",
    "J_fit": "J (fitted targets)", "J_A": "J (group A)", "J": "J",
}

_LONGEST_FIRST = sorted(SYMBOLS, key=len, reverse=True)  # "A_lambda_hf" before "A_lambda"

# whole names that read better in other words
WORDS = {
    "wall_s": "wall time [s]", "cpu_s": "CPU time [s]", "max_rss_MB": "peak memory [MB]",
    "r2": "R²", "r2_linear": "R² (linear)", "r2_quadratic": "R² (quadratic)",
    "n_used": "samples used", "n_members": "calibrations", "z": "z",
    "max_abs_z": "largest |z|", "error_pct": "error [%]", "tolerance_pct": "tolerance [%]",
    "excess_pct": "excess [%]", "run_status": "run status", "all_ok": "all runs ok",
    "top5_shared": "top five shared", "top5_regression": "top five (regression)",
    "regression_r2": "regression R²", "error_vs_paper_model_pct": "error against the paper's model [%]",
    "paper_model": "the paper's model", "paper_prototype": "the paper's prototype",
    "this_model": "this model", "members_meeting_eqs_15_18": "calibrations meeting Eqs. 15-18",
    "max_violation_at": "largest violation at", "search_feasible": "feasible in the search",
    "wall_time_s": "wall time [s]", "lambda_improvement_pct": "λ_max improvement [%]",
}

# endings of a column name after a symbol, in words
ENDINGS = {
    "change_pct": "change [%]", "improvement_pct": "improvement [%]",
    "reduction_pct": "reduction [%]", "red_pct": "reduction [%]", "pct": "[%]",
    "study_nominal": "(study's nominal)", "nominal": "(nominal)", "paper": "(paper)",
}


def _unit_suffix(unit: str | None) -> str:
    return f" [{unit.replace('*', '·')}]" if unit and unit not in ("-", "") else ""


def header(column) -> str:
    """The report's header of a result column.

    Parameters
    ----------
    column : str or tuple
        A column name of a result table (a tuple for a two-level header: its parts
        joined).

    Returns
    -------
    str
        The paper's symbol or words, then the unit in brackets where the column has one:
        ``header("K_p") == "K_p [MPa]"``, ``header("x_f_change_pct") == "x_f change [%]"``,
        ``header("lambda_max_wet") == "λ_max wet [rad]"``. A name already in words
        (with a space) is kept.
    """
    if isinstance(column, tuple):  # ("lambda_max", "dry 0.5 m/s"): λ_max dry 0.5 m/s [rad]
        first, rest = header(column[0]), " ".join(str(c) for c in column[1:] if str(c))
        if not rest:
            return first
        if first.endswith("]"):
            i = first.rindex(" [")
            return f"{first[:i]} {rest}{first[i:]}"
        return f"{first} {rest}"
    name = str(column)
    if " " in name or not name:
        return name
    if name in WORDS:
        return WORDS[name]
    unit = csv_units([name]).get(name)
    for sym in _LONGEST_FIRST:
        if name == sym:
            return SYMBOLS[sym] + _unit_suffix(unit)
        if name.startswith(sym + "_"):
            rest = name[len(sym) + 1:]
            if rest in ENDINGS:
                words = ENDINGS[rest]
                return f"{SYMBOLS[sym]} {words}" if "[" in words else \
                    f"{SYMBOLS[sym]} {words}{_unit_suffix(unit)}"
            if rest in ("wet", "icy", "dry"):
                return f"{SYMBOLS[sym]} {rest}{_unit_suffix(unit)}"
    for prefix, words in (("worst_", "worst "), ("mean_", "mean "), ("spread_", "spread of ")):
        if name.startswith(prefix):
            return words + header(name[len(prefix):])
    for prefix, words in (("spearman_", "rank correlation, "),):
        if name.startswith(prefix):
            return words + SYMBOLS.get(name[len(prefix):], name[len(prefix):])
    for end, words in ENDINGS.items():
        if name.endswith("_" + end) and "[" in words:
            return f"{name[: -len(end) - 1].replace('_', ' ')} {words}"
    text = name.replace("_", " ")
    return text + _unit_suffix(unit)
