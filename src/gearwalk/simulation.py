"""One landing with anti-skid braking, and batches of them: the compiled kernel.

:func:`run_packed` is the loop of Fig. 2, once per controller period ``dt_ctrl``:

1. the slip target (Eq. 20), 2. the measured slip (Eq. 10), 3. the PID, 4. the actuator,
5. the brake (Eqs. 12-14) -- the stage functions of :mod:`gearwalk.control` -- then
6. the equations of motion over the period with the brake torque held
   (:mod:`gearwalk.integrator`: the step rule and the exponential or classical RK4 steps).

The PID runs from ``t_brake`` or, with ``controller_start: touchdown``, from ``t = 0`` with
its output gated off until ``t_brake``. A row of the record is written per period.

Stop: ``x_f' < v_stop`` (status ``ok``), ``t >= t_max`` (``t_max``), or a non-finite state,
``|lambda| > 1 rad`` or a tyre deflection beyond ``R_w`` (``diverged``); a stroke beyond the
shock absorber's travel ``stroke_max`` (``bottomed``) or more than 1 mm beyond full extension,
``s < 0`` (``overextended``): states a real strut cannot reach, which the equations of
motion, with no end stops, would run through; a run that stops before ``t_brake`` is
``no_braking``.

Every compiled function of the package is ``njit(cache=True, error_model="numpy")``
(:func:`gearwalk._cache.njit`): a float division by zero gives ``inf`` or ``nan`` as in NumPy
(the divergence checks above then record the run as ``diverged``) instead of numba's default
Python error model, which tests every divisor and would raise ``ZeroDivisionError`` out of the
kernel. The results are bit-identical otherwise, and numba's default takes 7-9 % longer per
landing (``bench/bench_simulation.py``, section 5). No ``fastmath`` flag is set: it saved a
further ~8-10 % but rounds differently on CPUs with and without FMA/AVX-512, which the study's
"same seed, same results" would then hold on one machine only.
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
from numba import prange, types
from numba.core import cgutils
from numba.extending import intrinsic

from ._cache import njit
from .control import (N_CS, actuator, actuator_setup, brake, brake_setup,
                      measured_slip, pid, pid_setup, slip_target, target_setup)
from .integrator import advance, integrator_setup, substeps
from .model import I_RW, N_AB, N_STATE, apply_brake, evaluate_unbraked, prepare
from .parameters import INDEX, brake_index, pack, resolve
from .sets import DEFAULT as DEFAULT_SET
from .performance import CRITERIA, N_CRIT, criteria_from_series, criteria_kernel, settings_vector

__all__ = ["SimulationResult", "simulate", "simulate_batch", "STATUS", "COLUMNS",
           "COLUMN_UNITS"]

STATUS = ("ok", "t_max", "diverged", "no_braking", "bottomed", "overextended")
ST_OK, ST_TMAX, ST_DIV, ST_NOBRAKE, ST_BOTTOM, ST_OVEREXT = 0, 1, 2, 3, 4, 5
# a stroke this far below 0 (full extension) is beyond the strut's top-out stop [m]
OVEREXTENSION = 1.0e-3
ST_FULL = -1  # internal: the record filled up before the run ended (it is run again, larger)
# criteria of the parameter sets simulated in this process, by a digest of the packed
# parameters and the criteria settings (simulate_batch); cleared when it holds MEMO_SIZE
_MEMO: dict = {}
MEMO_SIZE = 200_000
# rows a record starts with (then grown fourfold as needed, up to t_max): 100 s at 1 ms
INITIAL_ROWS = 100001

COLUMNS = ("t", "x_f", "v_f", "z_f", "v_z", "lambda", "dlambda", "s", "ds", "sigma",
           "sigma_ref", "P_cmd", "P_b", "M_b", "v_w", "omega_t", "omega_w", "F_z", "f_x",
           "delta_t")
COLUMN_UNITS = {"t": "s", "x_f": "m", "v_f": "m/s", "z_f": "m", "v_z": "m/s",
                "lambda": "rad", "dlambda": "rad/s", "s": "m", "ds": "m/s", "sigma": "-",
                "sigma_ref": "-", "P_cmd": "MPa", "P_b": "MPa", "M_b": "N*m", "v_w": "m/s",
                "omega_t": "rad/s", "omega_w": "rad/s", "F_z": "N", "f_x": "N",
                "delta_t": "m"}
COL = {c: i for i, c in enumerate(COLUMNS)}
N_COL = len(COLUMNS)
(C_T, C_XF, C_VF, C_ZF, C_VZ, C_LAM, C_DLAM, C_S, C_DS, C_SIG, C_SREF, C_PCMD, C_PB, C_MB,
 C_VW, C_OMT, C_OMW, C_FZ, C_FX, C_DELTA) = range(N_COL)
# what batches record: the series the criteria are computed from
LEAN_COLUMNS = ("t", "x_f", "lambda", "sigma", "M_b")
N_LEAN = len(LEAN_COLUMNS)
L_T, L_XF, L_LAM, L_SIG, L_MB = range(N_LEAN)

I_V0, I_SINK, I_TB, I_VSTOP, I_TMAX, I_DTC = (INDEX[k] for k in (
    "v_0", "sink_speed", "t_brake", "v_stop", "t_max", "dt_ctrl"))
I_CSTART, I_SENSOR = INDEX["controller_start"], INDEX["slip_sensor"]
I_SMAX, I_L2, I_MSM = INDEX["stroke_max"], INDEX["l2"], INDEX["M_sm"]


@intrinsic
def _voidptr(typingctx, address):
    """The integer ``address`` as a ``void *`` (for :func:`_unowned`)."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)
    return types.voidptr(address), codegen


@njit
def _unowned(a):
    """A view of the float64 array ``a`` that numba does not reference-count.

    Every call of a compiled function that takes an array increments and decrements
    the array's reference count with an atomic instruction; in the integrator's inner
    loop (about 25 such calls per step) these took a third of the run time. A view
    made by ``numba.carray`` from the data pointer has no owner, so the count is not
    touched. The caller keeps ``a`` alive for as long as the view is used.
    """
    if not a.flags.c_contiguous:
        raise ValueError("_unowned: the array must be C-contiguous")
    return numba.carray(_voidptr(a.ctypes.data), a.shape, np.float64)


@njit
def _record(rec, k, t, y, tyre, sig_ref, P_cmd, P_b, M_b):
    """Write row ``k``: every column of COLUMNS, or the LEAN_COLUMNS the criteria need;
    ``tyre`` is ``(delta_t, F_z, R_g, v_w, sigma, f)``."""
    delta, F_z, R_g, v_w, sigma, f = tyre
    if rec.shape[1] == N_LEAN:
        rec[k, L_T] = t
        rec[k, L_XF] = y[0]
        rec[k, L_LAM] = y[2]
        rec[k, L_SIG] = sigma
        rec[k, L_MB] = M_b
        return
    rec[k, C_T] = t
    rec[k, C_XF] = y[0]
    rec[k, C_VF] = y[6]
    rec[k, C_ZF] = y[1]
    rec[k, C_VZ] = y[7]
    rec[k, C_LAM] = y[2]
    rec[k, C_DLAM] = y[8]
    rec[k, C_S] = y[4]
    rec[k, C_DS] = y[10]
    rec[k, C_SIG] = sigma
    rec[k, C_SREF] = sig_ref
    rec[k, C_PCMD] = P_cmd
    rec[k, C_PB] = P_b
    rec[k, C_MB] = M_b
    rec[k, C_VW] = v_w
    rec[k, C_OMT] = y[11]
    rec[k, C_OMW] = y[9]
    rec[k, C_FZ] = F_z
    rec[k, C_FX] = f
    rec[k, C_DELTA] = delta


@njit
def run_packed(p, rec):
    """Simulate one landing (the compiled kernel), recording one row per controller period.

    Parameters
    ----------
    p : ndarray
        Packed parameters (:func:`gearwalk.parameters.pack`).
    rec : ndarray, shape (rows, len(COLUMNS)) or (rows, len(LEAN_COLUMNS))
        Filled with the series. When it is shorter than ``t_max`` needs and fills
        up first, the run returns ``ST_FULL`` and must be run again with a
        larger record (:func:`simulate` does).

    Returns
    -------
    rows, status, steps : int
        Rows written, the status code (index of :data:`STATUS`, or ``ST_FULL``)
        and RK4 steps.
    """
    # one owned block for the state, the stages and the controller state, used through
    # unowned views (see _unowned); `block`, `tab_owned` and `buf_owned` stay alive to the
    # end, `p` and `rec` are the caller's
    block = np.zeros(6 * N_STATE + N_AB + N_CS)
    tab_owned = prepare(p)
    dtc = p[I_DTC]
    c_target, c_pid = target_setup(p), pid_setup(p)
    c_act, c_brake = actuator_setup(p), brake_setup(p)
    c_int = integrator_setup(p)
    buf_owned = np.zeros(max(int(c_act[0]), 1))  # the transport delay's inputs
    y = _unowned(block[:N_STATE])
    k1 = _unowned(block[N_STATE:2 * N_STATE])
    k2 = _unowned(block[2 * N_STATE:3 * N_STATE])
    k3 = _unowned(block[3 * N_STATE:4 * N_STATE])
    k4 = _unowned(block[4 * N_STATE:5 * N_STATE])
    tmp = _unowned(block[5 * N_STATE:6 * N_STATE])
    ab = _unowned(block[6 * N_STATE:6 * N_STATE + N_AB])  # the slip mode's linearisation
    cs = _unowned(block[6 * N_STATE + N_AB:])  # the controller chain's state
    buf = _unowned(buf_owned)
    tab = _unowned(tab_owned)
    p = _unowned(p)
    rec = _unowned(rec)
    y[6] = p[I_V0]
    y[7] = p[I_SINK]
    etd = c_int[0] > 0.5
    hub = p[I_SENSOR] > 0.5
    k_brake = int(c_target[5])
    k_start = 0 if p[I_CSTART] > 0.5 else k_brake
    s_max = p[I_SMAX] if p[I_SMAX] > 0.0 else p[I_L2]  # the travel (None: the rod's length)
    n_max = rec.shape[0]
    n_total = int(math.ceil(p[I_TMAX] / dtc)) + 1  # rows up to t_max (as n_rows())
    P_cmd = 0.0
    P_b = 0.0
    M_b = 0.0
    sig_ref = 0.0
    status = ST_TMAX
    steps = 0
    rows = 0
    # dy/dt at the state, without the brake's part (set once the controller has run): the
    # tyre quantities for the controller and the record, and the first stage of the period
    delta, F_z, R_g, v_w, sigma, f, T_o = evaluate_unbraked(y, p, k1, tab, ab, etd)
    for k in range(n_max):
        t = k * dtc
        if k >= k_start:
            sig_ref = slip_target(k, c_target)                          # 1. Eq. 20
            sig_meas = measured_slip(sigma, v_w, y[9], R_g, hub)        # 2. Eq. 10
            P_cmd = pid(sig_ref, sig_meas, k == k_start, cs, c_pid)     # 3. PID
            P_b = actuator(P_cmd if k >= k_brake else 0.0, k, cs, buf, c_act)  # 4. gate, valve
            M_b = brake(P_b, cs, c_brake)                               # 5. Eqs. 12-14
        _record(rec, k, t, y, (delta, F_z, R_g, v_w, sigma, f), sig_ref, P_cmd, P_b, M_b)
        rows = k + 1
        if k > 0 and y[6] < p[I_VSTOP]:
            status = ST_OK if k > k_brake else ST_NOBRAKE
            break
        if k == n_total - 1:
            break
        if k == n_max - 1:
            status = ST_FULL
            break
        # 6. the equations of motion over [t, t + dtc] with M_b held
        apply_brake(k1, ab, T_o, y[11], M_b, tab, etd)  # the first stage, now M_b is set
        n_sub = substeps(c_int, p, tab, F_z, R_g, v_w, sigma, y[11], M_b)
        advance(y, p, M_b, n_sub, dtc, etd, k1, k2, k3, k4, tmp, tab, ab)
        steps += n_sub
        ok = True
        for i in range(N_STATE):
            if not math.isfinite(y[i]):
                ok = False
        if not ok:
            status = ST_DIV
            break
        delta, F_z, R_g, v_w, sigma, f, T_o = evaluate_unbraked(y, p, k1, tab, ab, etd)
        if abs(y[2]) > 1.0 or delta > p[I_RW] or y[4] > s_max or y[4] < -OVEREXTENSION:
            if abs(y[2]) > 1.0 or delta > p[I_RW]:
                status = ST_DIV
            elif y[4] > s_max:
                status = ST_BOTTOM
            else:
                status = ST_OVEREXT
            _record(rec, k + 1, t + dtc, y, (delta, F_z, R_g, v_w, sigma, f), sig_ref, P_cmd,
                    P_b, M_b)
            rows = k + 2
            break
    # the owners of the unowned views, used here so that they live to this point
    if block.size + tab_owned.size + buf_owned.size < 0:
        rows = -1
    return rows, status, steps


@njit
def _clock():
    with numba.objmode(t="float64"):
        t = time.perf_counter()
    return t


@njit(parallel=True, nogil=True)
def _batch(P, settings, buffers, crit, status, steps, run_time):
    n = P.shape[0]
    for i in prange(n):
        t0 = _clock()
        rec = buffers[numba.get_thread_id()]
        rows, st, ns = run_packed(P[i], rec)
        cap = rec.shape[0]
        while st == ST_FULL:  # a longer run than the buffer: grow fourfold (rare)
            cap = 4 * cap
            rec = np.empty((cap, N_LEAN))
            rows, st, ns = run_packed(P[i], rec)
        status[i] = st
        steps[i] = ns
        criteria_kernel(rec[:, L_T], rec[:, L_XF], rec[:, L_LAM], rec[:, L_SIG], rec[:, L_MB],
                        rows, brake_index(P[i, I_TB], P[i, I_DTC]), P[i, I_DTC], settings,
                        P[i, I_MSM], crit[i])
        run_time[i] = _clock() - t0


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
        from .plotting import plot_runs

        return plot_runs([self], [label], path, title)

    @property
    def brake_index(self) -> int:
        """Row of the brake onset."""
        return brake_index(self.params["t_brake"], self.params["dt_ctrl"])

    def criteria(self, settings: dict | None = None) -> dict:
        """The criteria of Section 3 (see :func:`gearwalk.performance.criteria`)."""
        c = criteria_from_series(self.series[:, C_T], self.series[:, C_XF],
                                 self.series[:, C_LAM], self.series[:, C_SIG],
                                 self.series[:, C_MB], self.brake_index,
                                 self.params["dt_ctrl"], settings, self.params["M_sm"])
        c["status"] = self.status
        return c


_NOTICE = {"shown": False}


def _compile_notice() -> None:
    """Say once, on a cold cache, that the first run compiles the simulator."""
    from . import _cache

    if _cache.COLD and not _NOTICE["shown"]:
        import sys

        _NOTICE["shown"] = True
        print("gearwalk: compiling the simulator for this version of the code (about 10 s, "
              f"once; cached in {_cache.CACHE_DIR})", file=sys.stderr, flush=True)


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
        (:data:`gearwalk.parameters.PARAMETERS` lists them all).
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
        Criteria settings (see :func:`gearwalk.performance.criteria`).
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
        of :data:`gearwalk.performance.CRITERIA`, ``status``, ``steps`` (RK4 steps) and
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
        _batch(P[todo], sv, buffers, *out)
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

