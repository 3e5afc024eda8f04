"""One registry of units for every column the study writes.

Parameters (:data:`gearwalk.definitions.parameters.PARAMETERS`), criteria
(:data:`gearwalk.definitions.criteria.CRITERIA_UNITS`), series columns
(:data:`gearwalk.definitions.registry.COLUMN_UNITS`) and the columns the stages add.
:func:`gearwalk.io.write_parquet` takes the units of its columns from here.
"""

from __future__ import annotations

from .criteria import CRITERIA_UNITS
from .parameters import PARAMETERS
from .registry import COLUMN_UNITS

__all__ = ["UNITS", "units_of"]

# columns added by the stages (dimensionless ones are "-")
EXTRA_UNITS = {
    "run_time": "s", "steps": "-", "status": "-", "sample_id": "-", "sink_speed": "m/s",
    "design": "-", "runway": "-", "sweep": "-", "stage": "-", "evaluation": "-",
    "feasible": "-", "penalised": "-", "g_x_f": "-", "g_A_lambda": "-",
    "g_A_lambda_hf": "-", "g_A_Mb_hf": "-", "g_x_f_limit": "-", "J": "-", "J_all": "-",
    "max_abs_z": "-", "n_met": "-", "ratio": "-", "spearman": "-", "meets": "-",
    "J_secondary": "-", "n_secondary_met": "-", "phase": "-", "condition": "-",
}

UNITS: dict = {**{k: s.unit for k, s in PARAMETERS.items()}, **CRITERIA_UNITS, **COLUMN_UNITS,
               **EXTRA_UNITS}


def units_of(columns) -> dict:
    """``{column: unit}`` for the columns the registry knows (per-condition columns
    ``<criterion>@<condition>`` take the criterion's unit)."""
    out = {}
    for c in columns:
        base = str(c).split("@", 1)[0]
        if base in UNITS:
            out[c] = UNITS[base]
    return out
