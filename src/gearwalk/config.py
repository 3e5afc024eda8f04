"""Checks of the study configuration, with messages that name the key and value.

The JSON schema (``workflow/schemas/config.schema.yaml``) checks types; these
checks add what a schema cannot say briefly: parameter names, physical limits,
inverted ranges. :func:`check_config` raises :class:`ConfigError` at workflow
start, before any job runs.
"""

from __future__ import annotations

from .performance import settings_vector
from .parameters import PARAMETERS, ParameterError, check_value, resolve


class ConfigError(ValueError):
    """A configuration value that the study cannot run with."""


def check_ranges(where: str, ranges: dict, model: dict | None = None) -> None:
    """Check ``{parameter: [low, high]}``: known names, low < high, physical ends.

    Parameters
    ----------
    where : str
        Config path of the mapping, for the message (e.g. ``doe.ranges``).
    ranges : dict
        The ranges to check.
    model : dict, optional
        Baseline overrides; every corner value must also give a valid model.
    """
    for name, rng in ranges.items():
        key = f"{where}.{name}"
        if name not in PARAMETERS or PARAMETERS[name].kind == "choice":
            numeric = [k for k, s in PARAMETERS.items() if s.kind != "choice"]
            raise ConfigError(f"{key}: unknown parameter {name!r}; allowed: {', '.join(numeric)}")
        if not isinstance(rng, (list, tuple)) or len(rng) != 2:
            raise ConfigError(f"{key}: value {rng!r} must be a [low, high] pair")
        lo, hi = rng
        for v in (lo, hi):
            try:
                check_value(name, v, PARAMETERS[name])
            except ParameterError as exc:
                raise ConfigError(f"{key}: {exc}") from None
        if not lo < hi:
            raise ConfigError(f"{key}: range {list(rng)!r} is inverted or empty; "
                              f"need low < high")
        for v in (lo, hi):
            try:
                resolve({**(model or {}), name: v})
            except ParameterError as exc:
                raise ConfigError(f"{key}: end {v!r} gives an invalid model: {exc}") from None


def check_identification(ident: dict, config: dict) -> None:
    """Check the ``identification`` section: each form's options, free ranges and start."""
    for name, spec in ident["forms"].items():
        key = f"identification.forms.{name}"
        options = spec.get("options") or {}
        try:
            resolve(options)
        except ParameterError as exc:
            raise ConfigError(f"{key}.options: {exc}") from None
        overlap = sorted(set(options) & set(spec["free"]))
        if overlap:
            raise ConfigError(f"{key}: {', '.join(overlap)} both fixed in options and free; "
                              "allowed: each parameter in one of the two")
        check_ranges(f"{key}.free", spec["free"], options)
        for k, v in (spec.get("start") or {}).items():
            if k not in spec["free"]:
                raise ConfigError(f"{key}.start.{k}: not a free parameter of the form; allowed: "
                                  + ", ".join(spec["free"]))
            lo, hi = spec["free"][k]
            if not (isinstance(v, (int, float)) and lo <= v <= hi):
                raise ConfigError(f"{key}.start.{k}: value {v!r} is outside its range "
                                  f"[{lo}, {hi}]")
        missing = sorted(set(spec.get("start") or {}) ^ set(spec["free"])) if spec.get("start") else []
        if missing:
            raise ConfigError(f"{key}.start: needs a value for every free parameter; missing "
                              + ", ".join(missing))
    cases = (config.get("optimisation") or {}).get("cases", {})
    for c in ident["ensemble"]["cases"]:
        if c not in cases:
            raise ConfigError(f"identification.ensemble.cases: {c!r} is not an optimisation "
                              f"case; allowed: {', '.join(cases)}")


def check_config(config: dict) -> None:
    """Check a whole study configuration; raise :class:`ConfigError` on the first fault."""
    model = config.get("model", {})
    try:
        resolve(model)
    except ParameterError as exc:
        raise ConfigError(f"model: {exc}") from None
    try:
        settings_vector(config.get("criteria"))
    except ValueError as exc:
        raise ConfigError(f"criteria: {exc}") from None
    ident = config.get("identification")
    if ident:
        check_identification(ident, config)
    doe = config.get("doe")
    if doe:
        check_ranges("doe.ranges", doe["ranges"], model)
        if doe["chunks"] > doe["n_samples"]:
            raise ConfigError(f"doe.chunks: value {doe['chunks']} exceeds doe.n_samples="
                              f"{doe['n_samples']}")
    opt = config.get("optimisation")
    if opt:
        for case, spec in opt["cases"].items():
            check_ranges(f"optimisation.cases.{case}.variables", spec["variables"], model)
    nsga = config.get("nsga2")
    if nsga:
        check_ranges("nsga2.variables", nsga["variables"], model)
    rob = config.get("robustness")
    if rob:
        for rw in rob["runways"]:
            try:
                resolve({**model, "runway": rw})
            except ParameterError as exc:
                raise ConfigError(f"robustness.runways: {exc}") from None
        for v in rob["sink_speeds"]:
            try:
                resolve({**model, "sink_speed": v})
            except ParameterError as exc:
                raise ConfigError(f"robustness.sink_speeds: {exc}") from None
