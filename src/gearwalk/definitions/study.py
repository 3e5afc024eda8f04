"""The shape of a study configuration that every layer reads alike: an overlay removes a
case or an identification form by setting it to null."""

from __future__ import annotations

import copy

__all__ = ["without_removed", "REMOVABLE"]

# the sections whose entries an overlay may set to null
REMOVABLE = (("optimisation", "cases"), ("identification", "forms"))


def without_removed(config: dict) -> dict:
    """The config with cases and forms set to null (removed by an overlay) left out
    (a copy; the workflow applies it to its ``config`` before any rule reads it)."""
    config = copy.deepcopy(config)
    for sec, key in REMOVABLE:
        if isinstance(config.get(sec), dict) and isinstance(config[sec].get(key), dict):
            config[sec][key] = {k: v for k, v in config[sec][key].items() if v is not None}
    return config
