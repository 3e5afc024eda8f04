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

from ..core.bounds import Bounds
from ..core.cache import njit
from ..core.errors import InputError

__all__ = ["latin_hypercube", "random_lhs", "optimal_lhs", "design_metrics", "Design"]


def latin_hypercube(n: int, d: int, seed: int, scramble: bool = True) -> np.ndarray:
    """A Latin hypercube of ``n`` points in the unit cube, shape (n, d): the same points as
    ``scipy.stats.qmc.LatinHypercube(d, scramble=scramble, seed=seed).random(n)``.

    From ``numpy.random.default_rng(seed)``: with ``scramble`` the offsets in the cells
    (``uniform(size=(n, d))``) first, then one shuffle of the levels ``1..n`` per column;
    the point is ``(level - offset) / n`` (0.5 without ``scramble``). Written out here so that
    the stages that only sample (the identification's screens, the optimisers' starts) do
    not import scipy.stats, 1-1.5 s of each job's start-up; ``tests/test_sampling.py``
    holds it to scipy's points.
    """
    rng = np.random.default_rng(seed)
    offset = rng.uniform(size=(n, d)) if scramble else 0.5
    perms = np.tile(np.arange(1, n + 1), (d, 1))
    for i in range(d):
        rng.shuffle(perms[i, :])
    return (perms.T - offset) / n


def random_lhs(n: int, d: int, seed: int) -> np.ndarray:
    """A random Latin hypercube in the unit cube at cell centres, shape (n, d).

    scipy's unscrambled ``LatinHypercube`` (one permutation of the levels
    ``(i + 1/2)/n`` per column, from ``numpy.random.default_rng(seed)``):
    :func:`latin_hypercube` without ``scramble``.
    """
    return latin_hypercube(n, d, seed, scramble=False)


@njit
def _ipow(r, q):
    out = 1.0
    for _ in range(q):
        out *= r
    return out


@njit
def _seed(seed):
    np.random.seed(seed)


@njit
def _anneal_setup(X, q):
    """Squared-distance matrix ``D2``, terms ``T = D2^-q`` and their sum ``S``."""
    n, d = X.shape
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
    return D2, T, S


@njit
def _anneal(X, D2, T, S, q, iterations, temp, cooling, best, best_phi):
    """``iterations`` moves of simulated annealing of phi_p (p = 2q) by in-column swaps.

    ``X``, ``D2``, ``T`` and ``best`` are updated in place; a swap of rows i, j in
    column k changes only rows i and j. Returns ``(S, temp, best_phi)`` to carry on.
    """
    n, d = X.shape
    p = 2.0 * q
    phi = S ** (1.0 / p)
    d2i = np.empty(n)
    d2j = np.empty(n)
    ti = np.empty(n)
    tj = np.empty(n)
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
    return S, temp, best_phi


def anneal(X: np.ndarray, q: int, iterations: int, t0: float, cooling: float, seed: int,
           slices: int = 20) -> float:
    """Simulated annealing of phi_p by in-column swaps, in place; returns the best phi_p.

    The moves run in ``slices`` compiled calls (one random stream, seeded once, so
    the design is the same as in one call) with progress reported between them.
    """
    from ..core.progress import Progress

    _seed(seed)
    D2, T, S = _anneal_setup(X, q)
    phi = S ** (1.0 / (2.0 * q))
    temp = t0 * phi
    best = X.copy()
    best_phi = phi
    bar = Progress(iterations, "LHS annealing")
    done = 0
    for k in range(slices):
        n = iterations * (k + 1) // slices - done
        S, temp, best_phi = _anneal(X, D2, T, S, q, n, temp, cooling, best, best_phi)
        done += n
        bar.update(done)
    bar.close()
    X[:, :] = best
    return best_phi


def design_metrics(X: np.ndarray, p: float = 50.0) -> dict:
    """Smallest pairwise distance, phi_p and centred discrepancy of a unit-cube design."""
    from scipy.stats import qmc  # scipy where used: see gearwalk.identification.scoring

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
    """A design in unit-cube and physical coordinates, with its quality metrics.

    Attributes
    ----------
    unit : ndarray, shape (n, d)
        The design in the unit cube.
    samples : DataFrame
        ``sample_id`` and the physical values.
    metrics, reference : dict
        :func:`design_metrics` of the design and of the plain random LHS it started from.
    bounds : Bounds
        The ranges, in the column order.
    """

    unit: np.ndarray
    samples: pd.DataFrame
    metrics: dict
    reference: dict
    bounds: Bounds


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
    bounds = Bounds.from_dict(ranges, sort=True)
    d = len(bounds)
    X0 = random_lhs(n, d, seed)
    reference = design_metrics(X0)
    X = X0.copy()
    if cooling is None:
        cooling = (1.0e-4) ** (1.0 / max(iterations, 1))
    if p < 2 or p % 2:
        raise InputError(f"doe setting 'p': value {p} must be an even integer >= 2")
    anneal(X, int(p) // 2, int(iterations), t0, cooling, int(seed) % (2**31))
    metrics = design_metrics(X)
    metrics["iterations"] = int(iterations)
    metrics["min_distance_ratio"] = metrics["min_distance"] / reference["min_distance"]
    samples = pd.DataFrame(bounds.from_unit(X), columns=list(bounds.names))
    samples.insert(0, "sample_id", np.arange(n))
    return Design(X, samples, metrics, reference, bounds)


def chunk_rows(n_samples: int, chunks: int, chunk: int) -> np.ndarray:
    """Row indices of one of ``chunks`` contiguous, near-equal blocks of the samples."""
    if not 0 <= chunk < chunks:
        raise ValueError(f"chunk {chunk} is not in 0..{chunks - 1}")
    return np.array_split(np.arange(n_samples), chunks)[chunk]


def gather_chunks(samples: pd.DataFrame, paths) -> pd.DataFrame:
    """Concatenate DOE chunks after checking them against the samples.

    Every chunk must read back verified (:func:`gearwalk.io.read_parquet`), hold
    the sample ids of its own block of ``samples`` (:func:`chunk_rows`: so the chunks
    together cover every sample exactly once), the row count and ids its metadata
    records and the samples' parameter values. A chunk that fails is deleted, so that
    the next workflow run simulates it again, and named in the error.

    Returns
    -------
    responses : DataFrame
        The responses, sorted by ``sample_id``.
    metadata : list of dict
        Each chunk's metadata.

    Raises
    ------
    ResultFileError
    """
    from pathlib import Path

    from ..io import ResultFileError, read_parquet

    names = [c for c in samples.columns if c != "sample_id"]
    ref = samples.set_index("sample_id")
    parts, bad = [], []
    all_ids = samples["sample_id"].to_numpy()
    for i, path in enumerate(paths):
        try:
            df = read_parquet(path)
            meta = df.attrs
            ids = df["sample_id"].to_numpy()
            want = all_ids[chunk_rows(len(samples), len(paths), i)]
            if list(ids) != list(want):  # e.g. a valid copy of another chunk
                raise ResultFileError(f"{path}: holds sample ids {ids[:3].tolist()}..., chunk "
                                      f"{i} of {len(paths)} is {want[:3].tolist()}...")
            if len(df) != meta.get("n_rows"):
                raise ResultFileError(f"{path}: holds {len(df)} rows, its metadata records "
                                      f"{meta.get('n_rows')}")
            if list(ids) != meta.get("sample_ids"):
                raise ResultFileError(f"{path}: its sample ids are not those its metadata "
                                      "records")
            if not np.array_equal(df[names].to_numpy(), ref.loc[ids, names].to_numpy()):
                raise ResultFileError(f"{path}: its parameter values differ from the samples "
                                      "(made from another design)")
            parts.append(df)
        except ResultFileError as exc:
            bad.append((path, str(exc)))
    if not bad:  # each chunk holds its own block of the samples: together, each once
        out = pd.concat(parts, ignore_index=True)
        return out.sort_values("sample_id").reset_index(drop=True), [d.attrs for d in parts]
    for path, _ in bad:
        Path(path).unlink(missing_ok=True)
    raise ResultFileError("DOE chunks failed their checks and were deleted (the next run "
                          "simulates them again):\n  " + "\n  ".join(m for _, m in bad))
