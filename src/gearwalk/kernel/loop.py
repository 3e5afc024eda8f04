"""The compiled time loop: one landing with anti-skid braking, and batches of them.

:func:`run_packed` is the loop of Fig. 2, once per controller period ``dt_ctrl``:

1. the slip target (Eq. 20), 2. the measured slip (Eq. 10), 3. the PID, 4. the actuator,
5. the brake (Eqs. 12-14) -- the stage functions of :mod:`gearwalk.kernel.control` -- then
6. the equations of motion over the period with the brake torque held
   (:mod:`gearwalk.kernel.integrator`: the step rule and the exponential or classical RK4 steps).

The PID runs from ``t_brake`` or, with ``controller_start: touchdown``, from ``t = 0`` with
its output gated off until ``t_brake``. A row of the record is written per period.

Stop: ``x_f' < v_stop`` (status ``ok``), ``t >= t_max`` (``t_max``), or a non-finite state,
``|lambda| > 1 rad`` or a tyre deflection beyond ``R_w`` (``diverged``); a stroke beyond the
shock absorber's travel ``stroke_max`` (``bottomed``) or more than 1 mm beyond full extension,
``s < 0`` (``overextended``): states a real strut cannot reach, which the equations of
motion, with no end stops, would run through; a run that stops before ``t_brake`` is
``no_braking``.

Every compiled function of the package is ``njit(cache=True, error_model="numpy")``
(:func:`gearwalk.core.cache.njit`): a float division by zero gives ``inf`` or ``nan`` as in NumPy
(the divergence checks above then record the run as ``diverged``) instead of numba's default
Python error model, which tests every divisor and would raise ``ZeroDivisionError`` out of the
kernel. The results are bit-identical otherwise, and numba's default takes 7-9 % longer per
landing (``bench/bench_simulation.py``, section 5). No ``fastmath`` flag is set: it saved a
further ~8-10 % but rounds differently on CPUs with and without FMA/AVX-512, which the study's
"same seed, same results" would then hold on one machine only.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np
from numba import prange, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..core.cache import njit
from ..definitions.parameters import INDEX, brake_index, choice_code
from ..definitions.registry import (
    C_DELTA,
    C_DLAM,
    C_DS,
    C_FX,
    C_FZ,
    C_LAM,
    C_MB,
    C_OMT,
    C_OMW,
    C_PB,
    C_PCMD,
    C_S,
    C_SIG,
    C_SREF,
    C_T,
    C_VF,
    C_VW,
    C_VZ,
    C_XF,
    C_ZF,
    L_LAM,
    L_MB,
    L_SIG,
    L_T,
    L_XF,
    N_LEAN,
    OVEREXTENSION,
    ST_BOTTOM,
    ST_DIV,
    ST_FULL,
    ST_NOBRAKE,
    ST_OK,
    ST_OVEREXT,
    ST_TMAX,
)
from .control import (
    N_CS,
    actuator,
    actuator_setup,
    brake,
    brake_setup,
    measured_slip,
    pid,
    pid_setup,
    slip_target,
    target_setup,
)
from .criteria import criteria_kernel
from .integrator import advance, integrator_setup, substeps
from .model import I_RW, N_AB, N_STATE, apply_brake, evaluate_unbraked, prepare

__all__ = ["run_packed", "run_batch", "INITIAL_ROWS"]

# the options the loop reads, by their packed codes' names (see gearwalk.kernel.control)
SENSOR_HUB = choice_code("slip_sensor", "hub")
START_TOUCHDOWN = choice_code("controller_start", "touchdown")
# rows a record starts with (then grown fourfold as needed, up to t_max): 100 s at 1 ms
INITIAL_ROWS = 100001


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


if numba.config.DISABLE_JIT:  # pure Python (NUMBA_DISABLE_JIT=1: tests, mutation runs)
    def _unowned(a):  # noqa: F811  (no reference counts to spare: the array itself)
        return a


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
        Packed parameters (:func:`gearwalk.definitions.parameters.pack`).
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
    buf_owned = np.zeros(max(int(c_act.n_delay), 1))  # the transport delay's inputs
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
    etd = c_int[0] > 0.5  # INTEGRATOR_SETUP_FIELDS[0]
    hub = p[I_SENSOR] == SENSOR_HUB
    k_brake = int(c_target.k_brake)
    k_start = 0 if p[I_CSTART] == START_TOUCHDOWN else k_brake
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
def run_batch(P, settings, buffers, crit, status, steps, run_time):
    """Simulate every row of ``P`` (packed parameter sets) in parallel, each into its
    thread's record buffer (grown when a run outgrows it), with its criteria into ``crit``
    and its status, RK4 steps and run time [s]."""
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
