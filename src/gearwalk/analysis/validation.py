"""Validation against the paper's Table 2 (Section 2.3): the baseline run and its record.

:func:`run_baseline` simulates the study's baseline model; :class:`Baseline`
is its record (parameters and criteria), written to and read from
``criteria.json`` by :meth:`Baseline.write` and :func:`read_baseline`, which
every later stage uses for its constraint references. :func:`table2` lays out
Table 2 with our values beside the paper's two models.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from ..core.errors import InputError
from ..definitions.criteria import settings_vector
from ..definitions.paper import PAPER, Reference
from ..definitions.parameters import RUNWAYS
from ..io import read_json, write_json
from ..simulation import SimulationResult, simulate

__all__ = ["Baseline", "baseline_fault", "run_baseline", "read_baseline", "table2"]


@dataclass
class Baseline:
    """The baseline run's record.

    Attributes
    ----------
    params : dict
        The resolved parameter set.
    criteria : dict
        Its criteria (with ``status``).
    """

    params: dict
    criteria: dict

    def to_dict(self) -> dict:
        return {"criteria": self.criteria, "parameters": self.params}

    @classmethod
    def from_dict(cls, d: dict) -> "Baseline":
        return cls(d["parameters"], d["criteria"])

    def write(self, path) -> None:
        """Write ``criteria.json``."""
        write_json(self.to_dict(), path)


def read_baseline(path) -> Baseline:
    """Read a :class:`Baseline` written by :meth:`Baseline.write`."""
    return Baseline.from_dict(read_json(path))


def run_baseline(model: dict, settings: dict | None = None) -> tuple[SimulationResult, Baseline]:
    """Simulate the baseline model and compute its criteria.

    Parameters
    ----------
    model : dict
        Parameter overrides of the study's baseline.
    settings : dict, optional
        Criteria settings.

    Returns
    -------
    result : SimulationResult
    baseline : Baseline

    Raises
    ------
    InputError
        When the baseline does not stop normally: its x_f would become the study's x_f0 (the
        constraint reference of every stage) while it is not a stopping distance (the
        workflow's config check refuses such a model before any job runs:
        :func:`gearwalk.app.config.check_baselines`).
    """
    result = simulate(model, model=None)
    fault, crit = baseline_fault(result, settings)
    if fault:
        raise InputError(fault)
    return result, Baseline(result.params, crit)


def baseline_fault(result: SimulationResult, settings: dict | None = None,
                   key: str = "model", where: str = "") -> tuple[str | None, dict | None]:
    """What makes a run unfit to be a study's baseline (its x_f the constraint reference
    x_f0, its amplitudes those of Eqs. 16-18), in words, or None; and its criteria (None
    when it did not stop).

    Parameters
    ----------
    result : SimulationResult
        The baseline's run.
    settings : dict, optional
        Criteria settings.
    key : str
        The config key the run's ``t_max`` comes from, for the message (``model``,
        ``robust``, ...).
    where : str
        The run's condition, for the message (`` on wet at 2 m/s``; empty: the nominal).
    """
    if result.status != "ok":
        frame = result.to_frame()
        t_end = float(frame["t"].iloc[-1])
        v_end = float(frame["v_f"].iloc[-1])
        rolling = (f"it is still rolling at {v_end:.1f} m/s at {key}.t_max = "
                   f"{result.params['t_max']:g} s")
        D = RUNWAYS[result.params["runway"]][0]  # Eq. 11's peak friction
        braked = max(t_end - result.params["t_brake"], 1.0e-9)
        if D <= 0.0:
            rolling += (": on a frictionless runway no brake can stop it; allowed: a runway "
                        "with friction (dry, wet, icy)")
        elif result.params["v_0"] - v_end < 0.2 * D * result.params["g"] * braked:
            # decelerating at less than a fifth of what the runway's friction allows
            rolling += (" and has hardly slowed since brake onset (from v_0 = "
                        f"{result.params['v_0']:g} m/s): a brake or friction setting that does "
                        "not brake (P_m, the brake lines, the runway) more likely than a short "
                        "t_max; allowed: a model that brakes, and a t_max it stops within")
        else:
            rolling += "; allowed: a t_max it stops within"
        hint = {"t_max": rolling,
                "diverged": "the gear diverged (lambda > 1 rad); allowed: a model whose "
                            "baseline stops",
                "no_braking": "it stopped before brake onset (model.t_brake, v_stop)",
                "bottomed": "the shock absorber's stroke went beyond its travel (stroke_max, "
                            "by default the piston rod's length l2): the strut bottomed; "
                            "allowed: a model whose stroke stays within its travel (k_s, c_s, "
                            "the masses, sink_speed)",
                "overextended": "the shock absorber extended beyond full extension (a stroke "
                                "below 0): allowed: a model whose stroke stays within its "
                                "travel (k_s, c_s, the masses, sink_speed)"}
        return (f"{key}: the baseline{where} ends with status {result.status!r} at t = "
                f"{t_end:.2f} s, "
                "so its x_f is no stopping distance: "
                + hint.get(result.status, "allowed: a model whose baseline stops")), None
    crit = result.criteria(settings)
    if crit["A_lambda_max"] <= 0.0 or crit["A_Mb_max"] <= 0.0:
        # Eqs. 16-18 are relative to these amplitudes: a limit of 0 that no design meets
        window = int(settings_vector(settings)[0])
        braked = crit["t_stop"] - result.params["t_brake"]
        span = window * result.params["dt_ctrl"]
        why = (f"shorter than one STFT window of {window} samples ({span:.3f} s)"
               if braked < span else "without any oscillation")
        return (
            f"{key}: the baseline's braked run lasts {braked:.2f} s, {why}, so its reference "
            "amplitudes A_lambda_max0 and A_Mb_max0 (the limits of Eqs. 16-18) are 0; "
            "allowed: a model whose braked run spans at least one window (model.v_stop = "
            f"{result.params['v_stop']:g} m/s against v_0 = {result.params['v_0']:g} m/s, "
            "criteria.window)"), crit
    return None, crit


def table2(ours: dict, reference: Reference = PAPER) -> pd.DataFrame:
    """Table 2 with our baseline beside the paper's two models (or the reference's values).

    Parameters
    ----------
    ours : dict
        Our criteria (keys ``x_f sigma_max lambda_max M_b_max``).
    reference : Reference

    Returns
    -------
    DataFrame
        Rows per quantity; columns ``unit``, ``paper_model``,
        ``paper_prototype``, ``this_model``, ``error_vs_paper_model_pct``.
    """
    rows = []
    for q, ref in reference.table2.items():
        v = float(ours[q])
        rows.append({"quantity": q, "unit": ref.get("unit", ""), "paper_model": ref["model"],
                     "paper_prototype": ref.get("prototype"), "this_model": v,
                     "error_vs_paper_model_pct": 100.0 * (v / ref["model"] - 1.0)})
    return pd.DataFrame(rows)
