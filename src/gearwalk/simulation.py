"""Time integration of one landing with anti-skid braking, and batches of them.

Integrator: classical RK4 with a fixed step inside each controller period.
The step is the largest of ``dt_ctrl / n`` (``n`` integer) that is at most
``dt`` and at most ``slip_step_factor / r``, where ``r`` is the decay rate of
the tyre-spin mode (:func:`gearwalk.model.slip_rate_bound`), which grows like
``1/x_w'`` as the aircraft slows; ``n`` is chosen afresh each period. After
every step a tyre speed that crossed zero under braking is set to zero
(stick): the wheel locks instead of turning backwards.

Controller (Eq. 10, digital, period ``dt_ctrl``, zero-order hold): off
(``P_b = 0``) before ``t_brake``; then ``e = sigma_ref - sigma``,
``I_k = I_{k-1} + K_I e_k dt``, derivative ``D`` = ``K_D N_d s/(s + N_d)``
discretised by backward Euler and started at rest at brake onset (no kick),
``P_cmd = clip(K_p e + I + D, 0, P_m)``; with ``anti_windup = 'clamp'`` the
integrator holds while the output is saturated in the direction of ``e``.
The target is the step ``sigma_m`` or, with ``b``, the feedforward response of
Eq. 20, ``sigma_m (1 - exp(-b (t - t_brake)))``. An optional valve lag
``tau_valve`` filters ``P_cmd`` into ``P_b`` (exact for the held input). The
brake torque follows the play hysteresis of Eqs. 12-14: ``M_b`` stays put
between the rising line ``k1 (P_b - P_0)`` and the falling line
``k2 (P_b - P_0)`` and is capped at ``M_sm``.

Stop: ``x_f' < v_stop`` (status ``ok``), ``t >= t_max`` (``t_max``), or a
non-finite state, ``|lambda| > 1 rad`` or a tyre deflection beyond ``R_w``
(``diverged``).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

import numba
import numpy as np
import pandas as pd
from numba import njit, prange

from .criteria import CRITERIA, N_CRIT, criteria_kernel, settings_vector
from .model import I_RW, N_STATE, derivatives, mu_interp, prepare, slip_rate_bound, tyre_state
from .parameters import INDEX, pack, resolve

__all__ = ["SimulationResult", "simulate", "simulate_batch", "STATUS", "COLUMNS",
           "COLUMN_UNITS"]

STATUS = ("ok", "t_max", "diverged")
ST_OK, ST_TMAX, ST_DIV = 0, 1, 2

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
MAX_SUBSTEPS = 1000

_P = {k: INDEX[k] for k in ("K_p", "K_I", "K_D", "P_0", "P_x", "P_m", "M_sm", "sigma_m",
                            "b", "tau_valve", "N_d", "anti_windup", "v_0", "sink_speed",
                            "t_brake", "v_stop", "t_max", "dt", "dt_ctrl",
                            "slip_step_factor")}
I_KP, I_KI, I_KD, I_P0, I_PX, I_PM, I_MSM = (_P[k] for k in
                                             ("K_p", "K_I", "K_D", "P_0", "P_x", "P_m", "M_sm"))
I_SIGM, I_B, I_TAU, I_ND, I_AW = (_P[k] for k in ("sigma_m", "b", "tau_valve", "N_d",
                                                  "anti_windup"))
I_V0, I_SINK, I_TB, I_VSTOP, I_TMAX = (_P[k] for k in ("v_0", "sink_speed", "t_brake",
                                                       "v_stop", "t_max"))
I_DT, I_DTC, I_SSF = _P["dt"], _P["dt_ctrl"], _P["slip_step_factor"]


@njit(cache=True)
def _rk4(y, p, M_b, h, k1, k2, k3, k4, tmp, tab):
    derivatives(y, p, M_b, k1, tab)
    for i in range(N_STATE):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    derivatives(tmp, p, M_b, k2, tab)
    for i in range(N_STATE):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    derivatives(tmp, p, M_b, k3, tab)
    for i in range(N_STATE):
        tmp[i] = y[i] + h * k3[i]
    derivatives(tmp, p, M_b, k4, tab)
    for i in range(N_STATE):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def _record(rec, k, t, y, p, w, tyre, sig_ref, P_cmd, P_b, M_b):
    delta, F_z, R_g, v_w, sigma = tyre
    rec[k, 0] = t
    rec[k, 1] = y[0]
    rec[k, 2] = y[6]
    rec[k, 3] = y[1]
    rec[k, 4] = y[7]
    rec[k, 5] = y[2]
    rec[k, 6] = y[8]
    rec[k, 7] = y[4]
    rec[k, 8] = y[10]
    rec[k, 9] = sigma
    rec[k, 10] = sig_ref
    rec[k, 11] = P_cmd
    rec[k, 12] = P_b
    rec[k, 13] = M_b
    rec[k, 14] = v_w
    rec[k, 15] = y[11]
    rec[k, 16] = y[9]
    rec[k, 17] = F_z
    rec[k, 18] = mu_interp(sigma, w, p) * F_z
    rec[k, 19] = delta



@njit(cache=True)
def _run(p, rec):
    """Simulate one landing, recording one row per controller period.

    Returns ``(rows, status, substeps)``.
    """
    dtc = p[I_DTC]
    y = np.zeros(N_STATE)
    y[6] = p[I_V0]
    y[7] = p[I_SINK]
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    tmp = np.empty(N_STATE)
    tab = prepare(p)
    K_p, K_I, K_D, N_d = p[I_KP], p[I_KI], p[I_KD], p[I_ND]
    P_0, P_m, M_sm = p[I_P0], p[I_PM], p[I_MSM]
    k_1 = M_sm / (P_m - P_0)  # Eq. 13, rising line
    k_2 = M_sm / (p[I_PX] - P_0)  # Eq. 14, falling line
    sig_m, b = p[I_SIGM], p[I_B]
    tau = p[I_TAU]
    alpha = 1.0 if tau <= 0.0 else 1.0 - math.exp(-dtc / tau)
    clamp = p[I_AW] > 0.5
    k_brake = int(round(p[I_TB] / dtc))
    n_max = rec.shape[0]
    I = 0.0
    D = 0.0
    e_prev = 0.0
    P_cmd = 0.0
    P_b = 0.0
    M_b = 0.0
    sig_ref = 0.0
    status = ST_TMAX
    steps = 0
    rows = 0
    tyre = tyre_state(y, p)  # then carried over from the divergence check of each period
    for k in range(n_max):
        t = k * dtc
        delta, F_z, R_g, v_w, sigma = tyre
        if k >= k_brake:
            if b > 0.0:
                sig_ref = sig_m * (1.0 - math.exp(-b * (t - k_brake * dtc)))
            else:
                sig_ref = sig_m
            e = sig_ref - sigma
            if k == k_brake:
                e_prev = e  # derivative starts at rest
            D = (D + K_D * N_d * (e - e_prev)) / (1.0 + N_d * dtc)
            e_prev = e
            I_new = I + K_I * e * dtc
            u = K_p * e + I_new + D
            if clamp and ((u > P_m and e > 0.0) or (u < 0.0 and e < 0.0)):
                u = K_p * e + I + D  # conditional integration: hold I
            else:
                I = I_new
            P_cmd = min(max(u, 0.0), P_m)
            P_b += alpha * (P_cmd - P_b)
            dp = max(P_b - P_0, 0.0)
            M_b = min(max(M_b, k_1 * dp), k_2 * dp, M_sm)
        _record(rec, k, t, y, p, tab, tyre, sig_ref, P_cmd, P_b, M_b)
        rows = k + 1
        if k > 0 and y[6] < p[I_VSTOP]:
            status = ST_OK
            break
        if k == n_max - 1:
            break
        # integrate over [t, t + dtc] with M_b held
        rate = slip_rate_bound(F_z, R_g, v_w, p)
        h_lim = min(p[I_DT], p[I_SSF] / rate) if rate > 0.0 else p[I_DT]
        n_sub = int(math.ceil(dtc / h_lim - 1e-9))
        n_sub = min(max(n_sub, 1), MAX_SUBSTEPS)
        h = dtc / n_sub
        for _ in range(n_sub):
            om_before = y[11]
            _rk4(y, p, M_b, h, k1, k2, k3, k4, tmp, tab)
            if M_b > 0.0 and om_before >= 0.0 and y[11] < 0.0:
                y[11] = 0.0
        steps += n_sub
        ok = True
        for i in range(N_STATE):
            if not math.isfinite(y[i]):
                ok = False
        if not ok:
            status = ST_DIV
            break
        tyre = tyre_state(y, p)
        if abs(y[2]) > 1.0 or tyre[0] > p[I_RW]:
            status = ST_DIV
            _record(rec, k + 1, t + dtc, y, p, tab, tyre, sig_ref, P_cmd, P_b, M_b)
            rows = k + 2
            break
    return rows, status, steps


@njit(cache=True)
def _clock():
    with numba.objmode(t="float64"):
        t = time.perf_counter()
    return t


@njit(cache=True, parallel=True)
def _batch(P, settings, n_max, crit, status, steps, run_time):
    n = P.shape[0]
    for i in prange(n):
        t0 = _clock()
        rec = np.empty((n_max, N_COL))
        rows, st, ns = _run(P[i], rec)
        status[i] = st
        steps[i] = ns
        k_brake = int(round(P[i, I_TB] / P[i, I_DTC]))
        criteria_kernel(rec[:, 0], rec[:, 1], rec[:, 5], rec[:, 9], rec[:, 13], rows,
                        k_brake, P[i, I_DTC], settings, crit[i])
        run_time[i] = _clock() - t0


@dataclass
class SimulationResult:
    """One simulated landing.

    Attributes
    ----------
    series : ndarray, shape (rows, len(COLUMNS))
        One row per controller period; columns :data:`COLUMNS`.
    status : str
        ``ok`` (stopped below ``v_stop``), ``t_max`` or ``diverged``.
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


def _n_rows(params: dict) -> int:
    return int(math.ceil(params["t_max"] / params["dt_ctrl"])) + 1


def simulate(overrides: dict | None = None) -> SimulationResult:
    """Simulate one landing with braking.

    Parameters
    ----------
    overrides : dict, optional
        Parameter values that differ from the defaults
        (:data:`gearwalk.parameters.PARAMETERS`).

    Returns
    -------
    SimulationResult
    """
    params = resolve(overrides)
    rec = np.empty((_n_rows(params), N_COL))
    rows, st, steps = _run(pack(params), rec)
    return SimulationResult(rec[:rows].copy(), STATUS[st], params, int(steps))


def set_threads(n: int | None):
    """Limit numba's worker threads (``None``: leave as is)."""
    import numba

    if n:
        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))


def simulate_batch(overrides_list, base: dict | None = None, settings: dict | None = None,
                   threads: int | None = None) -> pd.DataFrame:
    """Simulate many parameter sets in parallel and return their criteria.

    Parameters
    ----------
    overrides_list : sequence of dict
        One dict of overrides per run, applied on top of ``base``.
    base : dict, optional
        Overrides shared by every run.
    settings : dict, optional
        Criteria settings (see :func:`gearwalk.criteria.criteria`).
    threads : int, optional
        Worker threads (default: all cores numba sees).

    Returns
    -------
    DataFrame
        One row per run: the criteria of :data:`gearwalk.criteria.CRITERIA`,
        ``status``, ``steps`` (RK4 steps) and ``run_time`` (wall time of the
        run and its criteria on its worker thread [s]). A diverged or unfinished run keeps its row.
    """
    rows = [resolve({**(base or {}), **o}) for o in overrides_list]
    if not rows:
        return pd.DataFrame(columns=[*CRITERIA, "status", "steps", "run_time"])
    P = np.stack([pack(r) for r in rows])
    n_max = max(_n_rows(r) for r in rows)
    crit = np.empty((len(rows), N_CRIT))
    status = np.empty(len(rows), dtype=np.int64)
    steps = np.empty(len(rows), dtype=np.int64)
    run_time = np.empty(len(rows))
    set_threads(threads if threads else os.environ.get("GEARWALK_THREADS"))
    numba.set_parallel_chunksize(1)  # dynamic: run times vary (icy runs are 4x longer)
    _batch(P, settings_vector(settings), n_max, crit, status, steps, run_time)
    df = pd.DataFrame(crit, columns=list(CRITERIA))
    df["status"] = [STATUS[s] for s in status]
    df["steps"] = steps
    df["run_time"] = run_time
    return df

