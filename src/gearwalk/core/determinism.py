"""The same results on every machine: ties sorted by a rule, not by the CPU's sort.

NumPy's default sort (``kind="quicksort"``) dispatches to SIMD sorting networks for the
CPU it runs on (AVX-512, AVX2 or the baseline), and these order equal keys differently.
pymoo's NSGA-II sorts with it (the infeasible by their constraint violation, the
crowding distances through ``randomized_argsort``), and so does scipy's Nelder-Mead (its
simplex by value): wherever two keys tie (two runs that both fail, two vertices clipped to
the same bound, two members of a front at an infinite crowding distance), another CPU
takes another path. :func:`stable_ties` makes ``numpy.argsort``'s default stable for the
duration of such a search: a stable sort's order is unique, ties keep their index order,
on every CPU. Checked by ``bench/bench_machines.py`` (``NPY_ENABLE_CPU_FEATURES=X86_V2``
stands in for a CPU with other SIMD sorts).
"""

from __future__ import annotations

import contextlib
import threading

import numpy as np

__all__ = ["stable_ties"]

_LOCK = threading.RLock()
_DEPTH = [0]
_ORIGINAL = np.argsort


def _stable_argsort(a, axis=-1, kind=None, order=None, **kw):
    if kind in (None, "quicksort"):
        kind = "stable"
    return _ORIGINAL(a, axis=axis, kind=kind, order=order, **kw)


@contextlib.contextmanager
def stable_ties():
    """Within the block, ``numpy.argsort`` without a ``kind`` (or with ``quicksort``) sorts
    stably. Nested blocks are fine; the original is restored when the outermost ends."""
    with _LOCK:
        if _DEPTH[0] == 0:
            np.argsort = _stable_argsort
        _DEPTH[0] += 1
    try:
        yield
    finally:
        with _LOCK:
            _DEPTH[0] -= 1
            if _DEPTH[0] == 0:
                np.argsort = _ORIGINAL
