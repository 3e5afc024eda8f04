"""Named parameter sets: the models the package ships, each value with its source.

A set is a YAML file in ``gearwalk/parameter_sets/``: ``name``, ``description``, ``base``
(the set it is layered on, ``null`` for the package's base values, which are the first
study's ``table2_calibration``) and ``values``: ``{parameter: {value, source}}``, where a
source says where the value comes from (the paper's table or sentence, "identified: form X",
"assumed: ..."). :data:`DEFAULT` (``identified``, the study's model) is what
:func:`gearwalk.simulate` and :func:`gearwalk.simulate_batch` use unless told otherwise::

    gearwalk.simulate()                                   # the study's baseline
    gearwalk.simulate({"K_p": 500.0}, model="table2_calibration")
    gearwalk.sets.available()                             # names of the shipped sets

The identification stage writes its chosen form as a set file
(``results/identification/parameter_set.yaml``); ``python -m gearwalk adopt-set FILE``
copies it here, where it is reviewed and committed like any result that becomes a default.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml

from .definitions import parameters as _parameters
from .definitions.parameters import PARAMETERS, ParameterError, check_value

__all__ = ["DEFAULT", "ParameterSet", "available", "folder", "load", "values", "read", "write",
           "resolve", "study_model"]

DEFAULT = "identified"
_DIR = "parameter_sets"


@dataclass(frozen=True)
class ParameterSet:
    """One named parameter set: its own values (over ``base``) and their sources."""

    name: str
    description: str
    base: str | None
    own: dict
    sources: dict

    def write(self, path) -> Path:
        """Write the set as a parameter set file (:func:`write`)."""
        return write(path, self.name, self.description, self.own, self.sources, self.base)

    def values(self) -> dict:
        """Every value the set gives, its base's included (overrides over the package's
        base values)."""
        out = dict(load(self.base).values()) if self.base else {}
        out.update(self.own)
        return out


def folder() -> Path:
    """The folder of the package's parameter sets (``gearwalk/parameter_sets/``), where
    ``adopt-set`` writes."""
    return Path(str(resources.files("gearwalk") / _DIR))


def available() -> list[str]:
    """Names of the shipped parameter sets."""
    return sorted(p.stem for p in folder().glob("*.yaml"))


def read(path) -> ParameterSet:
    """A parameter set from a YAML file (checked: known parameters, allowed values)."""
    path = Path(path)
    try:
        text = path.read_text()
        data = yaml.safe_load(text)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ParameterError(f"parameter set {str(path)!r}: cannot be read: {exc}") from None
    from .io import duplicate_keys

    dups = duplicate_keys(text)
    if dups:
        raise ParameterError(f"parameter set {str(path)!r}: gives {', '.join(dups)} twice in "
                             "one mapping (YAML keeps only the last, silently); allowed: each "
                             "key once")
    if not isinstance(data, dict) or not isinstance(data.get("values"), dict):
        raise ParameterError(f"parameter set {str(path)!r}: needs a mapping with 'values'")
    own, sources = {}, {}
    for name, entry in data["values"].items():
        if name not in PARAMETERS:
            raise ParameterError(f"parameter set {str(path)!r}: unknown parameter {name!r}")
        if not isinstance(entry, dict) or "value" not in entry or not entry.get("source"):
            raise ParameterError(f"parameter set {str(path)!r}: {name!r} needs a value and "
                                 "a source")
        own[name] = check_value(name, entry["value"], PARAMETERS[name])
        sources[name] = str(entry["source"])
    base = data.get("base")
    if base is not None and base not in available():
        raise ParameterError(f"parameter set {str(path)!r}: base {base!r} is not a shipped "
                             f"set; allowed: {', '.join(available())} or null")
    return ParameterSet(str(data.get("name") or path.stem), str(data.get("description", "")),
                        base, own, sources)


@functools.lru_cache(maxsize=None)
def load(name: str) -> ParameterSet:
    """The shipped parameter set ``name`` (read once per process)."""
    if name not in available():
        raise ParameterError(f"parameter set {name!r} is not known; allowed: "
                             + ", ".join(available()))
    return read(folder() / f"{name}.yaml")


def values(name: str | None) -> dict:
    """The override values of the set ``name`` (``None``: none, the package's base); a
    fresh dict."""
    return {} if name is None else dict(load(name).values())


def write(path, name: str, description: str, own: dict, sources: dict,
          base: str | None = "table2_calibration") -> Path:
    """Write a parameter set file (the identification stage's output, ``adopt-set``'s input)."""
    missing = [k for k in own if not sources.get(k)]
    if missing:
        raise ParameterError(f"parameter set {name!r}: no source for {missing}")
    data = {"name": name, "description": description, "base": base,
            "values": {k: {"value": v, "source": sources[k]} for k, v in own.items()}}
    from .io import write_text

    path = Path(path)
    write_text(yaml.safe_dump(data, sort_keys=False, width=100), path)
    return path


def resolve(overrides: dict | None = None, model: str | None = None) -> dict:
    """Every parameter's value: the package's base values, the named set ``model`` (none:
    the base values alone), then ``overrides``; validated
    (:func:`gearwalk.definitions.parameters.resolve`).

    Raises
    ------
    ParameterError
        For an unknown set or parameter, a value out of its range, or an inconsistent set.
    """
    return _parameters.resolve(overrides, values(model) if model is not None else None)


def study_model(model_cfg: dict | None) -> dict:
    """A study config's ``model:`` section as one complete, resolved parameter dict.

    ``preset`` names the parameter set (``null`` or absent: the package's base values, the
    first study's); every other key overrides it. The result lists every parameter, so what
    the stages receive through ``params:`` does not depend on a default anywhere else.

    Raises
    ------
    ParameterError
        Naming the faulty value (the config check prefixes ``model:``).
    """
    model_cfg = dict(model_cfg or {})
    preset = model_cfg.pop("preset", None)
    return resolve(model_cfg, preset)
