"""Model forms: which options define them, what is free, and what a fit returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from ..core.bounds import Bounds


def fixed_inertias(params: dict) -> dict:
    """Geometric estimates of the unpublished inertias ``J1``, ``J2``, ``J_wl`` [kg*m^2].

    ``J1`` and ``J2`` are the slender-rod inertias ``m L^2 / 12`` of the outer
    cylinder (length ``2 l0``) and the piston rod (``l2``); ``J_wl`` is the
    wheel's own inertia about its centre, ``J_w + J_t``. They are fixed, not
    fitted: an earlier search found ``J1`` of 5 or 58 fitting about equally
    (identification-leads), so the data do not pin it.
    """
    return {
        "J1": params["m1"] * (2.0 * params["l0"]) ** 2 / 12.0,
        "J2": params["m2"] * params["l2"] ** 2 / 12.0,
        "J_wl": params["J_w"] + params["J_t"],
    }



@dataclass
class Form:
    """A model form: options and fixed values, free values with bounds.

    Attributes
    ----------
    name : str
    options : dict
        Parameter overrides that define the form (model-form options and fixed
        unpublished values), applied over the package defaults.
    free : Bounds
        The unpublished values fitted, with their bounds.
    targets : {'all', 'table2'}
        What the fit minimises (the checks are always over all targets).
    secondary_weight : float
        Weight of the secondary targets (:func:`secondary_table`) in the fit
        (0: checked and reported only).
    start : dict
        Free values refined from before the screened starts (a warm start, e.g.
        the values in use; empty: none).
    description : str
    table3_weight : float
        Weight of Table 3 (group C) in the fit: ``J`` adds it times the mean squared
        difference of the 45 contributions from the paper's, in units of 5 percentage
        points (0: checked and reported only).
    base : dict
        The study's own values the form is fitted on, applied before ``options`` (the
        config's ``model:`` overrides: an own aircraft's masses, stiffnesses and landing;
        for the paper's study the published values, which are the package's).
    """

    name: str
    options: dict
    free: Bounds
    targets: str = "all"
    secondary_weight: float = 0.0
    start: dict = field(default_factory=dict)
    description: str = ""
    table3_weight: float = 0.0
    base: dict = field(default_factory=dict)

    @classmethod
    def from_config(cls, name: str, spec: dict, base: dict | None = None) -> "Form":
        """Build a form from its config entry (``options``, ``free``, ``targets``,
        ``secondary_weight``, ``start``, ``description``, ``table3_weight``, and a
        result's ``base``), fitted on ``base`` (the study's own values; those of the
        form's free values are left out: the fit sets them)."""
        base = dict(spec.get("base") or {}) if base is None else dict(base)
        base = {k: v for k, v in base.items() if k not in spec["free"]}
        return cls(name, dict(spec.get("options") or {}), Bounds.from_dict(spec["free"]),
                   spec.get("targets", "all"), float(spec.get("secondary_weight", 0.0)),
                   dict(spec.get("start") or {}), spec.get("description", ""),
                   float(spec.get("table3_weight", 0.0)), base)

    @property
    def fixed(self) -> dict:
        """Every value the form holds fixed: its base, then its options."""
        return {**self.base, **self.options}



@dataclass
class FormResult:
    """Outcome of :func:`identify` for one form.

    Attributes
    ----------
    form : Form
    values : dict
        Best free values.
    score : dict
        :func:`score` at ``values``.
    residuals : DataFrame
        :func:`residual_table` at ``values``.
    secondary : DataFrame
        :func:`secondary_table` at ``values``.
    history : DataFrame
        Every evaluated parameter set: free values, ``J``, ``J_all``,
        ``max_abs_z``, ``meets``, ``phase`` (``screening``, ``refine <k>``).
    evaluations : int
        Parameter sets evaluated (each is thirteen simulations).
    basins : list of dict
        The refinements' distinct ends, best first (``J``, ``J_all``, ``n_met``, the free
        values, ``ends``, ``tie``: within :data:`gearwalk.identification.fitting.
        BASIN_TOLERANCE` of the best, which the fit cannot tell apart from it).
    """

    form: Form
    values: dict
    score: dict
    residuals: pd.DataFrame
    secondary: pd.DataFrame
    history: pd.DataFrame = field(repr=False)
    evaluations: int = 0
    basins: list = field(default_factory=list)

    @property
    def model(self) -> dict:
        """The identified parameter overrides: the form's options and its fitted values."""
        return {**self.form.fixed, **self.values}

    def to_dict(self) -> dict:
        """Plain summary (JSON-safe): form, values, model, score, evaluations."""
        f = self.form
        return {"form": f.name, "description": f.description, "options": f.options,
                "base": f.base,
                "free": f.free.to_dict(), "targets": f.targets,
                "secondary_weight": f.secondary_weight, "table3_weight": f.table3_weight,
                "start": f.start,
                "values": self.values, "model": self.model, "score": self.score,
                "evaluations": self.evaluations, "basins": self.basins,
                "ties": [b for b in self.basins if b.get("tie")],
                "at_bound": [n for n, lo, hi in zip(f.free.names, f.free.low, f.free.high)
                             if min(abs(self.values[n] - lo), abs(self.values[n] - hi))
                             <= 1e-6 * (hi - lo)]}



def fixed_form(name: str, model: dict) -> Form:
    """A form with nothing free: ``model`` as it stands (to score a given parameter set)."""
    return Form(name, dict(model), Bounds((), (), ()))


