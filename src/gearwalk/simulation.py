"""The simulation API: one landing with anti-skid braking, a batch of them, and the result.

:func:`simulate` runs one landing of a parameter set (a named set of
:mod:`gearwalk.sets` with overrides) and returns a :class:`SimulationResult` (the series,
one row per controller period, :data:`COLUMNS`, its status and its criteria);
:func:`simulate_batch` runs many in parallel in numba's threads and returns their criteria,
remembering the parameter sets simulated in this process. The compiled loop itself is
:mod:`gearwalk.kernel.loop` (the stages of Fig. 2 and the integrator), the statuses and
columns :mod:`gearwalk.definitions.registry`.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from dataclasses import dataclass

import numba
import numpy as np
import pandas as pd

from .definitions.criteria import CRITERIA, N_CRIT, settings_vector
from .definitions.parameters import brake_index, pack
from .definitions.registry import (
    C_LAM,
    C_MB,
    C_SIG,
    C_T,
    C_XF,
    COL,
    COLUMN_UNITS,
    COLUMNS,
    N_COL,
    N_LEAN,
    ST_FULL,
    STATUS,
)
from .kernel.criteria import criteria_from_series
from .kernel.loop import INITIAL_ROWS, run_batch, run_packed
from .sets import DEFAULT as DEFAULT_SET
from .sets import resolve

__all__ = ["SimulationResult", "simulate", "simulate_batch", "criteria", "STATUS", "COLUMNS",
           "COLUMN_UNITS", "CRITERIA"]

# criteria of the parameter sets simulated in this process, by a digest of the packed
# parameters and the criteria settings (simulate_batch); cleared when it holds MEMO_SIZE
_MEMO: dict = {}
MEMO_SIZE = 200_000


@dataclass
class SimulationResult:
    """One simulated landing.

    Attributes
    ----------
    series : ndarray, shape (rows, len(COLUMNS))
        One row per controller period; columns :data:`COLUMNS`.
    status : str
        ``ok`` (stopped below ``v_stop``), ``t_max``, ``diverged``, ``no_braking``, ``bottomed``
        or ``overextended`` (:data:`STATUS`).
    params : dict
        The resolved parameter set.
    steps : int
        RK4 steps taken.
    """

    series: np.ndarray
    status: str
    params: dict
    steps: int

    def to_frame(self) -> pd.DataFrame:
        """The series as a DataFrame (columns :data:`COLUMNS`, units in ``attrs``)."""
        df = pd.DataFrame(self.series, columns=list(COLUMNS))
        df.attrs["units"] = dict(COLUMN_UNITS)
        df.attrs["status"] = self.status
        df.attrs["gearwalk"] = {"units": dict(COLUMN_UNITS), "status": self.status}
        return df

    def __getitem__(self, name):
        return self.series[:, COL[name]]

    def __repr__(self) -> str:
        c = self.criteria()
        return (f"SimulationResult({self.status}: {self.series.shape[0]} periods to "
                f"t = {self.series[-1, C_T]:.2f} s, x_f {c['x_f']:.1f} m, lambda_max "
                f"{c['lambda_max']:.4f} rad, sigma_max {c['sigma_max']:.3f}, {self.steps} steps)")

    def plot(self, path=None, label: str = "this run", title: str | None = None):
        """Fig. 4's panels of this run (taxiing distance, slip, gear walk, brake torque);
        written to ``path`` when given, and the figure returned."""
        from .runplots import plot_runs

        return plot_runs([self], [label], path, title)

    @property
    def brake_index(self) -> int:
        """Row of the brake onset."""
        return brake_index(self.params["t_brake"], self.params["dt_ctrl"])

    def criteria(self, settings: dict | None = None) -> dict:
        """The criteria of Section 3 (:mod:`gearwalk.definitions.criteria`)."""
        c = criteria_from_series(self.series[:, C_T], self.series[:, C_XF],
                                 self.series[:, C_LAM], self.series[:, C_SIG],
                                 self.series[:, C_MB], self.brake_index,
                                 self.params["dt_ctrl"], settings, self.params["M_sm"])
        c["status"] = self.status
        return c


_NOTICE = {"shown": False}


def _compile_notice() -> None:
    """Say once, on a cold cache, that the first run compiles the simulator."""
    from .core import cache as _cache

    if _cache.COLD and not _NOTICE["shown"]:
        import sys

        _NOTICE["shown"] = True
        print("gearwalk: compiling the simulator for this version of the code and this "
              "checkout (about 15 s of one core, longer on a busy machine; once: cached in "
              f"{_cache.CACHE_DIR})", file=sys.stderr, flush=True)


def n_rows(params: dict) -> int:
    """Rows a record needs for ``t_max`` at the controller period (resolved parameters)."""
    return int(math.ceil(params["t_max"] / params["dt_ctrl"])) + 1


def simulate(overrides: dict | None = None, model: str | None = DEFAULT_SET
             ) -> SimulationResult:
    """Simulate one landing with braking.

    Parameters
    ----------
    overrides : dict, optional
        Parameter values that differ from the parameter set's
        (:data:`gearwalk.definitions.parameters.PARAMETERS` lists them all).
    model : str, optional
        The named parameter set (:mod:`gearwalk.sets`): the study's identified model by
        default; ``None``: the package's base values.

    Returns
    -------
    SimulationResult
    """
    params = resolve(overrides, model)
    p = pack(params)
    total = n_rows(params)
    _compile_notice()
    cap = min(total, INITIAL_ROWS)
    while True:  # memory follows the simulated time, not the allowed time
        rec = np.empty((cap, N_COL))
        rows, st, steps = run_packed(p, rec)
        if st != ST_FULL:
            break
        cap = min(4 * cap, total)
    return SimulationResult(rec[:rows].copy(), STATUS[st], params, int(steps))


def set_threads(n: int | None):
    """Limit numba's worker threads (``None``: leave as is)."""
    import numba

    if n:
        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))


def _log_batch(n: int, t_call: float, t_kernel: float, t_done: float, asked: int) -> None:
    """With ``GEARWALK_RUN_LOG`` set to a folder: one line per batch into ``<pid>.tsv`` there
    (runs simulated, seconds preparing, seconds in the kernel, the script, runs asked for:
    the rest came from the memo): what ``bench/bench_stages.py`` reads to tell a stage's time
    in the batch kernel from its time around it."""
    folder = os.environ.get("GEARWALK_RUN_LOG")
    if not folder:
        return
    import sys

    with open(os.path.join(folder, f"{os.getpid()}.tsv"), "a") as f:
        f.write(f"{n}\t{t_kernel - t_call:.6f}\t{t_done - t_kernel:.6f}\t"
                f"{os.path.basename(sys.argv[0]) if sys.argv else ''}\t{asked}\n")


def simulate_batch(overrides_list, base: dict | None = None, settings: dict | None = None,
                   threads: int | None = None, model: str | None = DEFAULT_SET,
                   with_inputs: bool = True, memo: bool = True) -> pd.DataFrame:
    """Simulate many parameter sets in parallel and return their criteria.

    Parameters
    ----------
    overrides_list : sequence of dict
        One dict of overrides per run, applied on top of ``base``.
    base : dict, optional
        Overrides shared by every run.
    settings : dict, optional
        Criteria settings (see :data:`gearwalk.definitions.criteria.DEFAULT_SETTINGS`).
    threads : int, optional
        Worker threads (default: all cores numba sees).
    model : str, optional
        The named parameter set under ``base`` (:func:`simulate`).
    with_inputs : bool
        Begin each row with its run's overrides (one column per parameter named in
        ``overrides_list``), so rows are matched to runs by content, not position.
    memo : bool
        Take a parameter set simulated before in this process (or earlier in this batch) from
        the memo instead of simulating it again (the kernel is deterministic); ``False``:
        simulate every run (and do not add to the memo).

    Returns
    -------
    DataFrame
        One row per run, in the order given: its overrides (``with_inputs``), the criteria
        of :data:`gearwalk.definitions.criteria.CRITERIA`, ``status``, ``steps`` (RK4 steps) and
        ``run_time`` (wall time of the run and its criteria on its worker thread [s]; 0 for a
        parameter set already simulated in this process, whose criteria are taken from the
        memo: the kernel is deterministic). A diverged or unfinished run keeps its row.
    """
    overrides_list = list(overrides_list)  # (a generator is read once)
    if not overrides_list:
        return pd.DataFrame(columns=[*CRITERIA, "status", "steps", "run_time"])
    df = pd.DataFrame(batch_columns(overrides_list, base, settings, threads, model, memo))
    if with_inputs:
        keys = list(dict.fromkeys(k for o in overrides_list for k in o))
        keys = [k for k in keys if k not in df.columns]
        inputs = pd.DataFrame([{k: o.get(k) for k in keys} for o in overrides_list],
                              columns=keys)
        df = pd.concat([inputs, df], axis=1)
    return df


def batch_columns(overrides_list, base: dict | None = None, settings: dict | None = None,
                  threads: int | None = None, model: str | None = DEFAULT_SET,
                  memo: bool = True) -> dict:
    """:func:`simulate_batch` without its DataFrame: ``{column: array}`` of the criteria,
    ``status`` (an object array), ``steps`` and ``run_time``, in that order (empty arrays
    for no runs). What an optimiser's small batches use (a one-run frame and reading its
    columns back cost more than the run)."""
    t_call = time.perf_counter()
    rows = [resolve({**(base or {}), **o}, model) for o in overrides_list]
    if not rows:
        return {**{c: np.empty(0) for c in CRITERIA}, "status": np.empty(0, dtype=object),
                "steps": np.empty(0, dtype=np.int64), "run_time": np.empty(0)}
    P = np.stack([pack(r) for r in rows])
    _compile_notice()
    sv = settings_vector(settings)
    n = len(rows)
    crit = np.empty((n, N_CRIT))
    status = np.empty(n, dtype=np.int64)
    steps = np.empty(n, dtype=np.int64)
    run_time = np.zeros(n)
    # the kernel is deterministic: a parameter set simulated before in this process (or twice
    # in this batch) is taken from the memo, not simulated again (an optimiser's poll or
    # simplex clipped to a bound asks for the same point many times)
    if memo:
        tail = sv.tobytes()
        keys = [hashlib.sha1(p.tobytes() + tail).digest() for p in P]
        first = {}  # key -> the row that simulates it
        todo = [i for i, k in enumerate(keys) if k not in _MEMO and first.setdefault(k, i) == i]
    else:
        todo = list(range(n))
    t_kernel = time.perf_counter()
    if todo:
        set_threads(threads if threads else os.environ.get("GEARWALK_THREADS"))
        numba.set_parallel_chunksize(1)  # dynamic: run times vary (icy runs are 4x longer)
        # one record buffer per worker thread, reused from run to run (a fresh multi-MB array
        # per run costs page faults that serialise the threads)
        n_max = max(n_rows(rows[i]) for i in todo)
        buffers = np.empty((numba.get_num_threads(), min(n_max, INITIAL_ROWS), N_LEAN))
        out = (np.empty((len(todo), N_CRIT)), np.empty(len(todo), dtype=np.int64),
               np.empty(len(todo), dtype=np.int64), np.empty(len(todo)))
        t_kernel = time.perf_counter()
        run_batch(P[todo], sv, buffers, *out)
        crit[todo], status[todo], steps[todo], run_time[todo] = out
    if memo:
        new = {keys[i]: (crit[i].copy(), int(status[i]), int(steps[i])) for i in todo}
        for i, k in enumerate(keys):  # the repeats, of this batch or an earlier one
            if k not in new or first[k] != i:
                crit[i], status[i], steps[i] = new[k] if k in new else _MEMO[k]
        if len(_MEMO) + len(new) > MEMO_SIZE:
            _MEMO.clear()
        _MEMO.update(new)
    _log_batch(len(todo), t_call, t_kernel, time.perf_counter(), n)
    cols = {c: crit[:, i] for i, c in enumerate(CRITERIA)}
    cols["status"] = np.array(STATUS, dtype=object)[status]
    cols["steps"] = steps
    cols["run_time"] = run_time
    return cols


def criteria(result: SimulationResult, settings: dict | None = None) -> dict:
    """Criteria of Section 3 for one simulation result.

    Parameters
    ----------
    result : SimulationResult
        From :func:`gearwalk.simulate`.
    settings : dict, optional
        Override ``window``, ``overlap``, ``f_low`` [Hz], ``f_high`` [Hz] or
        ``sigma_window`` [s] (defaults in :data:`DEFAULT_SETTINGS`).

    Returns
    -------
    dict
        ``{name: float}`` for every name of :data:`CRITERIA`, plus ``status``.
    """
    return result.criteria(settings)
