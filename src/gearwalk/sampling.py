"""Optimal Latin-hypercube designs (Section 4).

A Latin hypercube of ``n`` points in ``d`` dimensions puts one point in each of
the ``n`` equal slices of every axis (cell centres ``(i + 1/2)/n`` here). The
*optimal* design of :func:`optimal_lhs` improves a random one by simulated
annealing on the Morris-Mitchell criterion

    phi_p = (sum_{i<j} d_ij^-p)^(1/p)      (Euclidean d_ij, unit cube)

whose minimisation for large ``p`` maximises the smallest pairwise distance.
Each move swaps two entries of one column, which keeps the Latin property, and
updates phi_p in O(n). :func:`design_metrics` reports the smallest distance,
phi_p and the centred discrepancy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit
from scipy.stats import qmc

__all__ = ["random_lhs", "optimal_lhs", "design_metrics", "scale", "Design"]


def random_lhs(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """A random Latin hypercube in the unit cube at cell centres, shape (n, d)."""
    levels = (np.arange(n) + 0.5) / n
    return np.column_stack([rng.permutation(levels) for _ in range(d)])


@njit(cache=True)
def _ipow(r, q):
    out = 1.0
    for _ in range(q):
        out *= r
    return out


@njit(cache=True)
def _anneal(X, q, iterations, t0, cooling, seed):
    """Simulated annealing of phi_p (p = 2q) by in-column swaps, in place.

    Keeps the squared-distance matrix ``D2`` and the terms ``T = D2^-q``; a
    swap of rows i, j in column k changes only rows i and j. Returns phi_p.
    """
    np.random.seed(seed)
    n, d = X.shape
    p = 2.0 * q
    D2 = np.zeros((n, n))
    T = np.zeros((n, n))
    S = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            d2 = 0.0
            for k in range(d):
                diff = X[i, k] - X[j, k]
                d2 += diff * diff
            D2[i, j] = d2
            D2[j, i] = d2
            t = _ipow(1.0 / d2, q)
            T[i, j] = t
            T[j, i] = t
            S += t
    phi = S ** (1.0 / p)
    temp = t0 * phi
    d2i = np.empty(n)
    d2j = np.empty(n)
    ti = np.empty(n)
    tj = np.empty(n)
    best = X.copy()
    best_phi = phi
    for it in range(iterations):
        k = np.random.randint(d)
        i = np.random.randint(n)
        j = np.random.randint(n - 1)
        if j >= i:
            j += 1
        xi = X[i, k]
        xj = X[j, k]
        dS = 0.0
        for m in range(n):
            if m == i or m == j:
                continue
            a = xi - X[m, k]
            b = xj - X[m, k]
            delta = b * b - a * a
            d2i[m] = D2[i, m] + delta
            d2j[m] = D2[j, m] - delta
            ti[m] = _ipow(1.0 / d2i[m], q)
            tj[m] = _ipow(1.0 / d2j[m], q)
            dS += ti[m] + tj[m] - T[i, m] - T[j, m]
        S_new = S + dS
        phi_new = S_new ** (1.0 / p)
        if phi_new < phi or np.random.random() < math.exp(-(phi_new - phi) / temp):
            X[i, k] = xj
            X[j, k] = xi
            for m in range(n):
                if m == i or m == j:
                    continue
                D2[i, m] = d2i[m]
                D2[m, i] = d2i[m]
                D2[j, m] = d2j[m]
                D2[m, j] = d2j[m]
                T[i, m] = ti[m]
                T[m, i] = ti[m]
                T[j, m] = tj[m]
                T[m, j] = tj[m]
            S = S_new
            phi = phi_new
            if phi < best_phi:
                best_phi = phi
                best[:, :] = X
        temp *= cooling
    X[:, :] = best
    return best_phi


def design_metrics(X: np.ndarray, p: float = 50.0) -> dict:
    """Smallest pairwise distance, phi_p and centred discrepancy of a unit-cube design."""
    diff = X[:, None, :] - X[None, :, :]
    d = np.sqrt((diff**2).sum(-1))
    iu = np.triu_indices(len(X), 1)
    dist = d[iu]
    # phi_p evaluated stably: min * (sum (min/d)^p)^(1/p)
    dmin = float(dist.min())
    phi = dmin ** -1 * float(np.sum((dmin / dist) ** p)) ** (1.0 / p)
    return {"min_distance": dmin, "phi_p": phi, "p": p,
            "centred_discrepancy": float(qmc.discrepancy(X, method="CD"))}


@dataclass
class Design:
    """A design in unit-cube and physical coordinates, with its quality metrics."""

    unit: np.ndarray
    samples: pd.DataFrame
    metrics: dict
    reference: dict


def scale(unit: np.ndarray, ranges: dict) -> pd.DataFrame:
    """Map unit-cube columns to ``ranges`` (``{name: [low, high]}``, in order)."""
    names = list(ranges)
    lo = np.array([ranges[n][0] for n in names], dtype=float)
    hi = np.array([ranges[n][1] for n in names], dtype=float)
    return pd.DataFrame(lo + unit * (hi - lo), columns=names)


def optimal_lhs(ranges: dict, n: int, seed: int, iterations: int = 1000000, p: int = 20,
                t0: float = 1.0e-3, cooling: float | None = None) -> Design:
    """Optimal Latin hypercube over ``ranges`` by phi_p annealing.

    Parameters
    ----------
    ranges : dict
        ``{parameter: [low, high]}``; the column order is sorted by name so the
        design does not depend on the mapping's order.
    n : int
        Number of samples.
    seed : int
        Seed of the random start and of the annealing.
    iterations : int
        Annealing moves.
    p : int
        Even exponent of phi_p during the search (20).
    t0 : float
        Start temperature relative to the start phi_p.
    cooling : float, optional
        Geometric cooling factor per move (default: down to 1e-4 of ``t0``).

    Returns
    -------
    Design
        ``samples`` has a ``sample_id`` column and the physical values;
        ``metrics`` describe the design and ``reference`` a plain random LHS
        of the same size and seed.
    """
    ranges = {k: ranges[k] for k in sorted(ranges)}
    d = len(ranges)
    rng = np.random.default_rng(seed)
    X0 = random_lhs(n, d, rng)
    reference = design_metrics(X0)
    X = X0.copy()
    if cooling is None:
        cooling = (1.0e-4) ** (1.0 / max(iterations, 1))
    if p < 2 or p % 2:
        raise ValueError(f"doe setting 'p': value {p} must be an even integer >= 2")
    _anneal(X, int(p) // 2, int(iterations), t0, cooling, int(seed) % (2**31))
    metrics = design_metrics(X)
    metrics["iterations"] = int(iterations)
    metrics["min_distance_ratio"] = metrics["min_distance"] / reference["min_distance"]
    samples = scale(X, ranges)
    samples.insert(0, "sample_id", np.arange(n))
    return Design(X, samples, metrics, reference)
