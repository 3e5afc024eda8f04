"""Time integration of one landing with anti-skid braking, and batches of them.

Integrators (``integrator``), both with a fixed step inside each controller period: the
step is the largest of ``dt_ctrl / n`` (``n`` integer, chosen afresh each period) that is
at most ``dt`` and at most ``factor / r``, where ``r`` is a bound on the decay rate of the
tyre-spin mode (:func:`gearwalk.model.slip_rate_bound`), which grows like ``1/x_w'`` as the
aircraft slows.

- ``rk4`` (the first study's): classical RK4, ``factor = slip_step_factor`` (2.5), the
  explicit method's stability limit.
- ``etd4`` (default): the tyre speed is advanced by an exponential RK4 (:func:`_etd4`), so
  the step is no longer bound by that mode: ``factor = etd_step_factor`` (20), one step per
  period for most of the run. Exception, the *fine band*: a period that starts with the
  wheel speed between ``etd_fine_low`` (2 m/s) and ``etd_fine_speed`` (8 m/s) and the slip
  near or past the friction peak (``dmu/dsigma`` below ``etd_fine_slope`` = 0.15 of its
  value at zero slip, which includes a locked wheel) takes ``slip_step_factor``: there the
  anti-skid cycle's skids and locks are fast and strongly nonlinear, and the coarse step
  moved lambda_max of published designs by up to 17 % (the benchmark's section 3c measures
  this rule against the reference's own chaotic spread).

After every step a tyre speed that crossed zero under braking is set to zero (stick): the
wheel locks instead of turning backwards.

Controller -> actuator -> brake, once per controller period ``dt_ctrl``
(zero-order hold); each stage has model-form options (defaults: the model of
the first study):

1. *Target* (Eq. 20): the step ``sigma_m`` or, with ``b``, ``sigma_m (1 -
   exp(-b_scale b (t - t_brake)))`` (``target_shape: first_order``) or a ramp
   reaching ``sigma_m`` at ``4 / (b_scale b)`` (``ramp``). Before ``t_brake``
   (only seen with ``controller_start: touchdown``) the target is ``sigma_m``
   for the step and 0 with ``b`` (Eq. 20's first line).
2. *Slip measurement*: Eq. 10 from the tyre speed, or from the hub speed
   (``slip_sensor: hub``).
3. *PID* (digital, from ``t_brake`` or, with ``controller_start: touchdown``,
   from ``t = 0`` with its output gated off until ``t_brake``):
   ``e = sigma_ref - sigma``, ``I_k = clip(I_{k-1} + g K_I e_k dt, I_min,
   I_max)``, derivative ``g K_D N_d s/(s + N_d)`` of ``e`` (or of ``-sigma``,
   ``derivative: measurement``) by backward Euler, started at rest (no kick),
   ``u = g K_p e + I + D``, ``P_cmd = clip(u, 0, P_m)``; ``g`` is
   ``gain_scale``. Anti-windup: ``clamp`` holds ``I`` while the output is
   saturated in the direction of ``e``; ``back_calculation`` adds
   ``K_aw (P_cmd - u) dt`` to ``I``.
4. *Actuator*: the command (0 before ``t_brake``) is delayed by ``delay``
   (whole periods), rate-limited to ``rate_up``/``rate_down`` and filtered by
   the valve into ``P_b``: a first-order lag ``tau_valve`` or a second-order
   system (``omega_valve``, ``zeta_valve``), both discretised exactly for the
   held input.
5. *Brake* (Eqs. 12-14): the play hysteresis, ``M_b`` stays put between the
   rising line ``k1 (P_b - P_0)`` and the falling line ``k2 (P_b - P_0)`` and
   is capped at ``M_sm`` (``brake_hysteresis: none``: the rising line alone).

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
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic

from .performance import CRITERIA, N_CRIT, criteria_from_series, criteria_kernel, settings_vector
from .model import (AB_A6, AB_A7, AB_A8, AB_A10, AB_A11, AB_B6, AB_B8, AB_B10, AB_B11, I_RW,
                    N_AB, N_STATE, V_EPS, mu_slope_interp, prepare, rhs, rhs_linearised,
                    slip_rate_bound, spin_acceleration)
from .parameters import INDEX, MAX_SUBSTEPS, brake_index, pack, resolve

__all__ = ["SimulationResult", "simulate", "simulate_batch", "STATUS", "COLUMNS",
           "COLUMN_UNITS"]

STATUS = ("ok", "t_max", "diverged", "no_braking")
ST_OK, ST_TMAX, ST_DIV, ST_NOBRAKE = 0, 1, 2, 3
ST_FULL = -1  # internal: the record filled up before the run ended (it is run again, larger)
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

I_KP, I_KI, I_KD, I_P0, I_PX, I_PM, I_MSM = (INDEX[k] for k in
                                             ("K_p", "K_I", "K_D", "P_0", "P_x", "P_m", "M_sm"))
I_SIGM, I_B, I_TAU, I_ND, I_AW = (INDEX[k] for k in ("sigma_m", "b", "tau_valve", "N_d",
                                                     "anti_windup"))
I_V0, I_SINK, I_TB, I_VSTOP, I_TMAX = (INDEX[k] for k in ("v_0", "sink_speed", "t_brake",
                                                          "v_stop", "t_max"))
I_DT, I_DTC, I_SSF, I_ESF, I_EFS, I_EFL, I_EFSL = (INDEX[k] for k in (
    "dt", "dt_ctrl", "slip_step_factor", "etd_step_factor", "etd_fine_speed", "etd_fine_low",
    "etd_fine_slope"))
I_LSLIP, I_LSTEP, I_EFF = INDEX["lock_slip"], INDEX["lock_step"], INDEX["etd_fine_factor"]
I_CSTART, I_SHAPE, I_BSC, I_GAIN, I_DMEAS = (INDEX[k] for k in (
    "controller_start", "target_shape", "b_scale", "gain_scale", "derivative"))
I_KAW, I_IMIN, I_IMAX, I_DELAY, I_RUP, I_RDN = (INDEX[k] for k in (
    "K_aw", "I_min", "I_max", "delay", "rate_up", "rate_down"))
I_MUD, I_MUC, I_MUB = INDEX["mu_D"], INDEX["mu_C"], INDEX["mu_B"]
I_VALVE, I_HYST, I_SENSOR, I_V2, I_INTEG = (INDEX[k] for k in (
    "valve", "brake_hysteresis", "slip_sensor", "v2_a00", "integrator"))


@intrinsic
def _voidptr(typingctx, address):
    """The integer ``address`` as a ``void *`` (for :func:`_unowned`)."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)
    return types.voidptr(address), codegen


@njit(cache=True)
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


@njit(cache=True)
def _rk4(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, first=False):
    """One classical RK4 step; ``first``: ``k1`` holds dy/dt at ``y`` already."""
    if not first:
        rhs(y, p, M_b, k1, tab)
    for i in range(N_STATE):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    rhs(tmp, p, M_b, k2, tab)
    for i in range(N_STATE):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    rhs(tmp, p, M_b, k3, tab)
    for i in range(N_STATE):
        tmp[i] = y[i] + h * k3[i]
    rhs(tmp, p, M_b, k4, tab)
    for i in range(N_STATE):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


# Taylor coefficients 1/(j + 4)! of phi_4 (j = 0..10)
_PHI4_DEG = 10
_PHI4 = np.array([1.0 / math.factorial(j + 4) for j in range(_PHI4_DEG + 1)])
_PHI_SMALL = 0.5  # |z| below this: Taylor polynomial (truncation < 0.5^11 / 15! = 4e-16 of phi_4)


@njit(cache=True, inline="always")
def _phi_up(z, f4):
    """``(phi_1, ..., phi_4)(z)`` from ``phi_4(z)`` by the backward recurrence
    ``phi_k = 1/k! + z phi_{k+1}`` (stable for small ``|z|``)."""
    f3 = 1.0 / 6.0 + z * f4
    f2 = 0.5 + z * f3
    return 1.0 + z * f2, f2, f3, f4


@njit(cache=True, inline="always")
def _phi_down(z):
    """``(phi_1, ..., phi_4)(z)`` by the forward recurrence ``phi_{k+1} = (phi_k - 1/k!)/z``
    from ``phi_1 = expm1(z)/z``; its rounding error shrinks by ``1/|z|`` at each level, so it
    is used for ``|z| >= _PHI_SMALL`` only."""
    inv = 1.0 / z
    f1 = math.expm1(z) * inv
    f2 = (f1 - 1.0) * inv
    f3 = (f2 - 0.5) * inv
    return f1, f2, f3, (f3 - 1.0 / 6.0) * inv


@njit(cache=True)
def _phi(z):
    """``(phi_1, phi_2, phi_3, phi_4)(z)``, ``phi_k(z) = sum_j z^j / (j + k)!``.

    ``phi_1(z) = (e^z - 1)/z`` and ``phi_{k+1}(z) = (phi_k(z) - 1/k!)/z``. For ``|z| < 0.5``,
    where that recurrence cancels, ``phi_4`` is its Taylor polynomial of degree 10 in Horner
    form and the others follow by the backward recurrence (:func:`_phi_up`); beyond it the
    forward recurrence (:func:`_phi_down`). Relative error below 1e-14 everywhere
    (``tests/test_simulation.py`` holds it against mpmath).
    """
    if abs(z) < _PHI_SMALL:
        f4 = _PHI4[_PHI4_DEG]
        for j in range(_PHI4_DEG - 1, -1, -1):
            f4 = f4 * z + _PHI4[j]
        return _phi_up(z, f4)
    return _phi_down(z)


@njit(cache=True)
def _etd_weights(z):
    """The scalar weights of the rank-one ETDRK4 step for ``z = h mu``.

    Returns ``(q1, q2, c1, c23, c4)``: ``q1 = phi_1(z/2)``, ``q2 = phi_2(z/2)`` (the half
    steps) and, for the final combination, ``c1 = phi_2 - 3 phi_3 + 4 phi_4``, ``c23 = 2 phi_3
    - 4 phi_4``, ``c4 = 4 phi_4 - phi_3`` at ``z``: for a rank-one ``A = a b^T`` with
    ``b . a = mu``, any ``g(hA) v = g(0) v + h ((g(z) - g(0))/z) a (b . v)``, and ETDRK4's
    ``w_1 = phi_1 - 3 phi_2 + 4 phi_3`` (``w_1(0) = 1/6``), ``w_23 = 2 phi_2 - 4 phi_3``
    (``1/3``), ``w_4 = 4 phi_3 - phi_2`` (``1/6``) give these since ``(phi_k(z) - 1/k!)/z =
    phi_{k+1}(z)``. At ``z`` beyond 700 (no physical state comes near: the slip mode's
    growth past the friction peak is below 10^5 /s) ``z`` is capped so ``e^z`` stays finite.
    """
    z = min(z, 700.0)
    zh = 0.5 * z
    if abs(z) < _PHI_SMALL:  # both by Taylor, the two Horner chains side by side
        f4 = _PHI4[_PHI4_DEG]
        g4 = f4
        for j in range(_PHI4_DEG - 1, -1, -1):
            f4 = f4 * z + _PHI4[j]
            g4 = g4 * zh + _PHI4[j]
        _, f2, f3, f4 = _phi_up(z, f4)
        q1, q2, _, _ = _phi_up(zh, g4)
    else:
        _, f2, f3, f4 = _phi_down(z)
        q1, q2, _, _ = _phi(zh)
    return q1, q2, f2 - 3.0 * f3 + 4.0 * f4, 2.0 * f3 - 4.0 * f4, 4.0 * f4 - f3


# the right-hand side compiled into the exponential step itself (numba's inlining): a call
# passes its four arrays as 28 scalars, 4 % of the run time
_rhs_inline = njit(cache=True, inline="always")(rhs.py_func)
_rhs_lin_inline = njit(cache=True, inline="always")(rhs_linearised.py_func)


@njit(cache=True)
def _etd4(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, ab, first=False):
    """One exponential RK4 step (Cox-Matthews ETDRK4) with the stiff slip mode exact.

    The linear part is the slip mode's rank-one linearisation ``A = a b^T`` at the step's
    start (:func:`gearwalk.model.rhs`: the friction's dependence on the tyre speed *and*
    on the wheel centre's forward speed, rate ``mu = b . a``); the rest of the right-hand
    side (the remainder ``N(d) = F(y_n + d) - A d`` of the deviation ``d = y - y_n``) is
    taken by the RK4 stages. With ``A`` rank-one every matrix function is a scalar one
    (:func:`_etd_weights`), so the step costs a classical RK4 step plus a few dot products,
    and it is exact for the linearised slip mode whatever ``h mu``: the step is not bound
    by the stiff ``1/x_w'`` rate of the friction slope. (Exponentiating the tyre speed
    alone, as the previous step did, leaves the wheel centre's 5-10 % share of the mode to
    the explicit stages; at ``h mu`` of -10 to -20, reached below about 4 m/s, that share
    drifted the slip by 10-15 % of its value per step, and the anti-skid loop, acting on
    the drifted slip, released the brake and crept on: issue 19.)

    ``first``: ``k1`` holds dy/dt at ``y`` and ``ab`` its linearisation already (the
    first step of a controller period reuses the evaluation at the period's start).
    """
    if not first:
        _rhs_lin_inline(y, p, M_b, k1, tab, ab)
    # the linearisation in scalars (the work arrays share one block, so the compiler cannot
    # keep array entries in registers across the stores to the stages)
    a6, a7, a8, a10, a11 = ab[AB_A6], ab[AB_A7], ab[AB_A8], ab[AB_A10], ab[AB_A11]
    b6, b8, b10, b11 = ab[AB_B6], ab[AB_B8], ab[AB_B10], ab[AB_B11]
    mu = a6 * b6 + a8 * b8 + a10 * b10 + a11 * b11
    q1, q2, c1, c23, c4 = _etd_weights(h * mu)
    hh = 0.5 * h
    g = hh * hh * q2
    # stage a: d_a = (h/2) phi_1(hA/2) n_1
    bn1 = b6 * k1[6] + b8 * k1[8] + b10 * k1[10] + b11 * k1[11]
    s_a = g * bn1
    for i in range(N_STATE):
        tmp[i] = y[i] + hh * k1[i]
    tmp[6] += s_a * a6
    tmp[7] += s_a * a7
    tmp[8] += s_a * a8
    tmp[10] += s_a * a10
    tmp[11] += s_a * a11
    bda = hh * bn1 + s_a * mu
    _rhs_inline(tmp, p, M_b, k2, tab)
    bk2 = b6 * k2[6] + b8 * k2[8] + b10 * k2[10] + b11 * k2[11]
    bNa = bk2 - mu * bda  # b . N_a, N_a = k2 - a (b . d_a)
    # stage b: d_b = (h/2) phi_1(hA/2) N_a
    s_b = -hh * bda + g * bNa
    for i in range(N_STATE):
        tmp[i] = y[i] + hh * k2[i]
    tmp[6] += s_b * a6
    tmp[7] += s_b * a7
    tmp[8] += s_b * a8
    tmp[10] += s_b * a10
    tmp[11] += s_b * a11
    bdb = hh * bk2 + s_b * mu
    _rhs_inline(tmp, p, M_b, k3, tab)
    bk3 = b6 * k3[6] + b8 * k3[8] + b10 * k3[10] + b11 * k3[11]
    bNb = bk3 - mu * bdb
    # stage c: d_c = e^{hA/2} d_a + (h/2) phi_1(hA/2) (2 N_b - n_1)
    s_c = s_a + hh * q1 * bda - h * bdb + g * (2.0 * bNb - bn1)
    for i in range(N_STATE):
        tmp[i] = y[i] + h * k3[i]
    tmp[6] += s_c * a6
    tmp[7] += s_c * a7
    tmp[8] += s_c * a8
    tmp[10] += s_c * a10
    tmp[11] += s_c * a11
    bdc = h * bk3 + s_c * mu
    _rhs_inline(tmp, p, M_b, k4, tab)
    bNc = b6 * k4[6] + b8 * k4[8] + b10 * k4[10] + b11 * k4[11] - mu * bdc
    # d = h (w_1 n_1 + w_23 (N_a + N_b) + w_4 N_c): RK4's sum of the N, plus the a-part
    s_d = (-h / 6.0 * (2.0 * bda + 2.0 * bdb + bdc)
           + h * h * (c1 * bn1 + c23 * (bNa + bNb) + c4 * bNc))
    for i in range(N_STATE):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    y[6] += s_d * a6
    y[7] += s_d * a7
    y[8] += s_d * a8
    y[10] += s_d * a10
    y[11] += s_d * a11


@njit(cache=True)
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


@njit(cache=True)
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
    # one owned block for the state and the stages, used through unowned views (see
    # _unowned); `block` and `tab_owned` stay alive to the end, `p` and `rec` are the caller's
    block = np.zeros(6 * N_STATE + N_AB)
    tab_owned = prepare(p)
    y = _unowned(block[:N_STATE])
    k1 = _unowned(block[N_STATE:2 * N_STATE])
    k2 = _unowned(block[2 * N_STATE:3 * N_STATE])
    k3 = _unowned(block[3 * N_STATE:4 * N_STATE])
    k4 = _unowned(block[4 * N_STATE:5 * N_STATE])
    tmp = _unowned(block[5 * N_STATE:6 * N_STATE])
    ab = _unowned(block[6 * N_STATE:])  # the slip mode's linearisation (etd4)
    tab = _unowned(tab_owned)
    p = _unowned(p)
    rec = _unowned(rec)
    dtc = p[I_DTC]
    y[6] = p[I_V0]
    y[7] = p[I_SINK]
    g_out = p[I_GAIN]
    K_p, K_I, K_D, N_d = g_out * p[I_KP], g_out * p[I_KI], g_out * p[I_KD], p[I_ND]
    P_0, P_m, M_sm = p[I_P0], p[I_PM], p[I_MSM]
    k_1 = M_sm / (P_m - P_0)  # Eq. 13, rising line
    k_2 = M_sm / (p[I_PX] - P_0)  # Eq. 14, falling line
    play = p[I_HYST] < 0.5
    sig_m, b = p[I_SIGM], p[I_B]
    shaped = b > 0.0
    b_eff = b * p[I_BSC]
    ramp = p[I_SHAPE] > 0.5
    tau = p[I_TAU]
    second = p[I_VALVE] > 0.5
    alpha = 1.0 if tau <= 0.0 else 1.0 - math.exp(-dtc / tau)
    aw = int(p[I_AW] + 0.5)  # 0 none, 1 clamp, 2 back-calculation
    K_aw = p[I_KAW]
    I_lo, I_hi = p[I_IMIN], p[I_IMAX]
    d_meas = p[I_DMEAS] > 0.5
    hub = p[I_SENSOR] > 0.5
    du_max, dd_max = p[I_RUP] * dtc, p[I_RDN] * dtc
    limited = du_max < math.inf or dd_max < math.inf
    n_delay = int(round(p[I_DELAY] / dtc))
    buf = np.zeros(max(n_delay, 1))
    a00, a01, a10, a11 = p[I_V2], p[I_V2 + 1], p[I_V2 + 2], p[I_V2 + 3]
    b0, b1 = p[I_V2 + 4], p[I_V2 + 5]
    etd = p[I_INTEG] < 0.5
    step_factor = p[I_ESF] if etd else p[I_SSF]
    slope0 = abs(p[I_MUD] * p[I_MUC] * p[I_MUB])  # dmu/dsigma at zero slip
    k_brake = brake_index(p[I_TB], dtc)
    k_start = 0 if p[I_CSTART] > 0.5 else k_brake
    n_max = rec.shape[0]
    n_total = int(math.ceil(p[I_TMAX] / dtc)) + 1  # rows up to t_max (as n_rows())
    I = 0.0
    D = 0.0
    xd_prev = 0.0
    P_cmd = 0.0
    P_rl = 0.0
    P_b = 0.0
    dP_b = 0.0
    M_b = 0.0
    sig_ref = 0.0
    status = ST_TMAX
    steps = 0
    rows = 0
    # dy/dt at the state, without the brake's part (set once the controller has run): the
    # tyre quantities for the controller and the record, and the first stage of the period
    if etd:
        L, delta, F_z, R_g, v_w, sigma, f, T_o = rhs_linearised(y, p, 0.0, k1, tab, ab)
    else:
        L, delta, F_z, R_g, v_w, sigma, f, T_o = rhs(y, p, 0.0, k1, tab)
    for k in range(n_max):
        t = k * dtc
        if k >= k_start:
            # 1. target (Eq. 20)
            if k >= k_brake:
                if not shaped:
                    sig_ref = sig_m
                elif ramp:
                    sig_ref = sig_m * min(1.0, 0.25 * b_eff * (t - k_brake * dtc))
                else:
                    sig_ref = sig_m * (1.0 - math.exp(-b_eff * (t - k_brake * dtc)))
            else:
                sig_ref = 0.0 if shaped else sig_m
            # 2. measured slip
            sig_meas = sigma
            if hub:
                sig_meas = (v_w - y[9] * R_g) / max(v_w, V_EPS)
            # 3. PID
            e = sig_ref - sig_meas
            x_d = -sig_meas if d_meas else e
            if k == k_start:
                xd_prev = x_d  # derivative starts at rest
            D = (D + K_D * N_d * (x_d - xd_prev)) / (1.0 + N_d * dtc)
            xd_prev = x_d
            I_new = min(max(I + K_I * e * dtc, I_lo), I_hi)
            u = K_p * e + I_new + D
            if aw == 1 and ((u > P_m and e > 0.0) or (u < 0.0 and e < 0.0)):
                u = K_p * e + I + D  # conditional integration: hold I
            else:
                I = I_new
            P_cmd = min(max(u, 0.0), P_m)
            if aw == 2:
                I = min(max(I + K_aw * (P_cmd - u) * dtc, I_lo), I_hi)
            # 4. actuator: gate, transport delay, rate limit, valve
            P_in = P_cmd if k >= k_brake else 0.0
            if n_delay > 0:
                j = k % n_delay
                P_out = buf[j]
                buf[j] = P_in
                P_in = P_out
            if limited:
                P_rl += min(max(P_in - P_rl, -dd_max), du_max)
                P_in = P_rl
            if second:
                P_new = a00 * P_b + a01 * dP_b + b0 * P_in
                dP_b = a10 * P_b + a11 * dP_b + b1 * P_in
                P_b = P_new
            else:
                P_b += alpha * (P_in - P_b)
            # 5. brake (Eqs. 12-14)
            dp = max(P_b - P_0, 0.0)
            if play:
                M_b = min(max(M_b, k_1 * dp), k_2 * dp, M_sm)
            else:
                M_b = min(k_1 * dp, M_sm)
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
        # integrate over [t, t + dtc] with M_b held
        rate = slip_rate_bound(F_z, R_g, v_w, p)
        k1[11] = spin_acceleration(T_o, y[11], M_b, tab)  # the first stage, now M_b is set
        if etd and y[11] == 0.0 and abs(T_o) <= M_b:
            ab[AB_A11] = 0.0  # a tyre held by the brake: friction does not turn it
        # etd4: the exponential step and its limit, except in the fine band (wheel speed
        # between etd_fine_low and etd_fine_speed, slip near or past the friction peak)
        fine = (etd and v_w <= p[I_EFS] and v_w >= p[I_EFL]
                and mu_slope_interp(sigma, tab, p) < p[I_EFSL] * slope0)
        factor = p[I_EFF] if fine else step_factor
        h_lim = min(p[I_DT], factor / rate) if rate > 0.0 else p[I_DT]
        if M_b > 0.0 and (sigma >= p[I_LSLIP] or y[11] == 0.0):
            h_lim = min(h_lim, p[I_LSTEP])  # a skid towards lock: stick-slip events
        n_sub = int(math.ceil(dtc / h_lim - 1e-9))
        n_sub = min(max(n_sub, 1), MAX_SUBSTEPS)
        h = dtc / n_sub
        for j in range(n_sub):
            om_before = y[11]
            if etd:
                _etd4(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, ab, j == 0)
            else:
                _rk4(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, j == 0)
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
        if etd:
            L, delta, F_z, R_g, v_w, sigma, f, T_o = rhs_linearised(y, p, 0.0, k1, tab, ab)
        else:
            L, delta, F_z, R_g, v_w, sigma, f, T_o = rhs(y, p, 0.0, k1, tab)
        if abs(y[2]) > 1.0 or delta > p[I_RW]:
            status = ST_DIV
            _record(rec, k + 1, t + dtc, y, (delta, F_z, R_g, v_w, sigma, f), sig_ref, P_cmd,
                    P_b, M_b)
            rows = k + 2
            break
    # the owners of the unowned views, used here so that they live to this point
    if block.size + tab_owned.size < 0:
        rows = -1
    return rows, status, steps


@njit(cache=True)
def _clock():
    with numba.objmode(t="float64"):
        t = time.perf_counter()
    return t


@njit(cache=True, parallel=True, nogil=True)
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
                        crit[i])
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

    @property
    def brake_index(self) -> int:
        """Row of the brake onset."""
        return brake_index(self.params["t_brake"], self.params["dt_ctrl"])

    def criteria(self, settings: dict | None = None) -> dict:
        """The criteria of Section 3 (see :func:`gearwalk.performance.criteria`)."""
        c = criteria_from_series(self.series[:, C_T], self.series[:, C_XF],
                                 self.series[:, C_LAM], self.series[:, C_SIG],
                                 self.series[:, C_MB], self.brake_index,
                                 self.params["dt_ctrl"], settings)
        c["status"] = self.status
        return c


def n_rows(params: dict) -> int:
    """Rows a record needs for ``t_max`` at the controller period (resolved parameters)."""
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
    p = pack(params)
    total = n_rows(params)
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
        Criteria settings (see :func:`gearwalk.performance.criteria`).
    threads : int, optional
        Worker threads (default: all cores numba sees).

    Returns
    -------
    DataFrame
        One row per run: the criteria of :data:`gearwalk.performance.CRITERIA`,
        ``status``, ``steps`` (RK4 steps) and ``run_time`` (wall time of the
        run and its criteria on its worker thread [s]). A diverged or unfinished run keeps its row.
    """
    rows = [resolve({**(base or {}), **o}) for o in overrides_list]
    if not rows:
        return pd.DataFrame(columns=[*CRITERIA, "status", "steps", "run_time"])
    P = np.stack([pack(r) for r in rows])
    n_max = max(n_rows(r) for r in rows)
    crit = np.empty((len(rows), N_CRIT))
    status = np.empty(len(rows), dtype=np.int64)
    steps = np.empty(len(rows), dtype=np.int64)
    run_time = np.empty(len(rows))
    set_threads(threads if threads else os.environ.get("GEARWALK_THREADS"))
    numba.set_parallel_chunksize(1)  # dynamic: run times vary (icy runs are 4x longer)
    # one record buffer per worker thread, reused from run to run (a fresh multi-MB array
    # per run costs page faults that serialise the threads)
    buffers = np.empty((numba.get_num_threads(), min(n_max, INITIAL_ROWS), N_LEAN))
    _batch(P, settings_vector(settings), buffers, crit, status, steps, run_time)
    df = pd.DataFrame(crit, columns=list(CRITERIA))
    df["status"] = [STATUS[s] for s in status]
    df["steps"] = steps
    df["run_time"] = run_time
    return df

