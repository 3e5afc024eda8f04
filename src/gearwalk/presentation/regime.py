"""The braking regime: whether a study's results describe gear walk under anti-skid braking.

An anti-skid study's results mean something only when the loop regulates: the brake torque
is not held at its limit and the anti-skid releases it. :func:`regime_faults` says, in words,
why a run does not; :func:`regime_banner` is the report's warning (and the command line's,
``simulate``) when the baseline, an optimum or the identification behind them fails it.
"""

from __future__ import annotations

import numpy as np

from ..definitions.paper import PAPER, Reference

__all__ = ["REGIME_LIMITS", "regime_faults", "regime_banner"]

# the limits of anti-skid braking: the share of the braked roll with the torque at M_sm,
# the share in which the anti-skid releases, the share of the reference's targets met
REGIME_LIMITS = {"torque_limited": 0.5, "releasing": 0.02, "targets_met": 0.5}


def regime_faults(criteria: dict, target: float | None = None, what: str = "the baseline"
                  ) -> list[str]:
    """Why a run does not show anti-skid braking (:data:`REGIME_LIMITS`), in words; empty
    when it does (or the criteria predate the regime's: no ``torque_limited``)."""
    out = []
    tl, rel, sm = (criteria.get(k) for k in ("torque_limited", "releasing", "sigma_mean"))
    if tl is None or rel is None or not (np.isfinite(tl) and np.isfinite(rel)):
        return out
    if tl > REGIME_LIMITS["torque_limited"]:
        out.append(f"{what} brakes with the torque at its limit M_sm for {100 * tl:.0f} % of "
                   f"the braked roll (more than {100 * REGIME_LIMITS['torque_limited']:.0f} %)")
    if rel < REGIME_LIMITS["releasing"]:
        out.append(f"its anti-skid releases the brake in {100 * rel:.1f} % of the braked roll "
                   f"(less than {100 * REGIME_LIMITS['releasing']:.0f} %)")
    if out and sm is not None and np.isfinite(sm) and target:
        out.append(f"it holds a mean slip of {sm:.3f} against its target {target:g}")
    return out


def regime_banner(d: dict, reference: Reference = PAPER) -> dict | None:
    """The report's warning that its results do not describe gear walk under anti-skid
    braking (the baseline's or an optimum's brake held at its limit, an anti-skid that never
    releases), or that the identification behind them is weak (an empty ensemble, few of the
    reference's targets met): ``{"headline", "details"}``, or None."""
    target = (d.get("baseline_params") or {}).get("sigma_m")
    details = regime_faults(d.get("baseline") or {}, target)
    for case, o in (d.get("optima") or {}).items():
        faults = regime_faults(getattr(o, "criteria", {}) or {}, target,
                               f"the {case} optimum")
        details += faults[:2]
    regulates = not details
    sm = (d.get("identification") or {}).get("study_model") or {}
    n, n_met = sm.get("n_targets"), sm.get("n_met")
    if n and n_met is not None and n_met < REGIME_LIMITS["targets_met"] * n:
        details.append(f"the identification met {n_met} of the {n} targets of "
                       f"{reference.name} (fewer than half)")
    ens = d.get("ensemble")
    if ens is not None and not len(ens):
        details.append("the identification admitted no calibration besides the study model "
                       "(no parameter set met every target): the design under uncertainty "
                       "rests on the study model alone")
    if not details:
        return None
    headline = ("The anti-skid does not regulate on this aircraft: results about gear walk "
                "under anti-skid braking do not apply." if not regulates else
                "The identification behind these results is weak.")
    return {"headline": headline, "details": details}
