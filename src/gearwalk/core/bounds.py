"""Parameter bounds that travel with the data (as SALib's problem dict does).

A :class:`Bounds` holds the names, lower and upper ends of a set of
parameters, and maps between physical values, the unit cube ``[0, 1]^d`` and
the symmetric cube ``[-1, 1]^d``. Sampling, sensitivity, optimisation and
identification all use it, and it is written into the Parquet metadata of the
DOE so that the analysis reads the ranges from the data, not again from the
config.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Bounds"]


@dataclass(frozen=True)
class Bounds:
    """Names with ``[low, high]`` ranges, in a fixed order.

    Attributes
    ----------
    names : tuple of str
    low, high : tuple of float
    """

    names: tuple
    low: tuple
    high: tuple

    def __post_init__(self):
        if not (len(self.names) == len(self.low) == len(self.high)):
            raise ValueError("Bounds: names, low and high must have the same length")
        for n, lo, hi in zip(self.names, self.low, self.high):
            if not lo < hi:
                raise ValueError(f"Bounds: range of {n!r} [{lo}, {hi}] is inverted or empty")

    @classmethod
    def from_dict(cls, ranges: dict, sort: bool = False) -> "Bounds":
        """From ``{name: [low, high]}`` (in the mapping's order, or sorted by name)."""
        names = sorted(ranges) if sort else list(ranges)
        return cls(tuple(names), tuple(float(ranges[n][0]) for n in names),
                   tuple(float(ranges[n][1]) for n in names))

    def to_dict(self) -> dict:
        """``{name: [low, high]}`` as plain floats (JSON- and params-safe)."""
        return {n: [float(lo), float(hi)] for n, lo, hi in zip(self.names, self.low, self.high)}

    def __len__(self) -> int:
        return len(self.names)

    @property
    def lo(self) -> np.ndarray:
        return np.array(self.low, dtype=float)

    @property
    def hi(self) -> np.ndarray:
        return np.array(self.high, dtype=float)

    def from_unit(self, U) -> np.ndarray:
        """Physical values of unit-cube points (clipped to the cube), shape (n, d)."""
        U = np.clip(np.atleast_2d(np.asarray(U, dtype=float)), 0.0, 1.0)
        return self.lo + U * (self.hi - self.lo)

    def to_unit(self, X) -> np.ndarray:
        """Unit-cube coordinates of physical values, shape (n, d)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return (X - self.lo) / (self.hi - self.lo)

    def to_symmetric(self, X) -> np.ndarray:
        """``[-1, 1]`` coordinates of physical values (the regression scaling)."""
        return 2.0 * self.to_unit(X) - 1.0

    def values_of(self, u) -> dict:
        """``{name: value}`` of one unit-cube point, plain floats."""
        return dict(zip(self.names, map(float, self.from_unit(u)[0])))

    def unit_of(self, values: dict) -> np.ndarray:
        """Unit-cube coordinates of one ``{name: value}`` point, shape (d,)."""
        return self.to_unit([[values[n] for n in self.names]])[0]

    def contains(self, values: dict) -> bool:
        """Whether every named value lies within its range (ends included)."""
        return all(lo <= values[n] <= hi for n, lo, hi in zip(self.names, self.low, self.high))
