"""The integrators: one controller period of the equations of motion with the brake torque held.

Both integrators take a fixed step inside each controller period: the step is the largest
``dt_ctrl / n`` (``n`` integer, chosen afresh each period by :func:`substeps`) that is at most
``dt`` and at most ``factor / r``, where ``r`` is a bound on the rate of the stiff slip mode
(:func:`gearwalk.kernel.model.slip_rate_bound`), which grows like ``1/x_w'`` as the aircraft slows.

- ``rk4`` (the first study's): classical RK4 (:func:`rk4_step`), ``factor =
  slip_step_factor`` (2.5), the explicit method's stability limit.
- ``etd4`` (default): an exponential RK4 (:func:`etd4_step`) that treats the stiff *slip
  mode* exactly: the friction's rank-one linearisation ``a b^T`` at the step's start, through
  the tyre speed and the wheel centre's forward speed (:func:`gearwalk.kernel.model.rhs_linearised`).
  The step is then no longer bound by that mode: ``factor = etd_step_factor`` (20), one step
  per period for most of the run. Exception, the *fine band*: a period that starts with the
  wheel speed between ``etd_fine_low`` (0) and ``etd_fine_speed`` (8 m/s) and the slip near
  or past the friction peak (``dmu/dsigma`` below ``etd_fine_slope`` = 0.15 of its value at
  zero slip, which includes a locked wheel) takes ``etd_fine_factor`` (5): there the slope of
  the friction curve changes sign within a small change of the slip, so the linearisation at
  the step's start holds over a short step only.

Both: a braked period that starts with the slip at or above ``lock_slip`` (0.5) or the tyre
stuck takes steps of at most ``lock_step`` (0.25 ms): a skid towards lock ends in stick-slip
cycles of the tyre on the hub-tyre spring (33 Hz), whose timing decides the slip the
controller sees next. After every step a tyre speed that crossed zero under braking is set to
zero (stick): the wheel locks instead of turning backwards.

Why the exponential takes the whole slip mode (issue 19): the friction force depends on the
slip, i.e. on the tyre speed and on the wheel centre's forward speed, which the strut's
rotation makes a light (~200-300 kg) fore-aft mass. The previous exponential step took the
tyre's share alone (``d omega_t' / d omega_t``) and left the wheel centre's 5-10 % of the
mode's rate to the explicit stages; at ``h mu`` of -10 to -20 (below about 4 m/s with one
step per period) that part drifted the slip by 10-15 % of its value in a step, the anti-skid
loop acted on the drifted slip, released the brake, and the run crept on with a spurious
numerical equilibrium (a run that should stop in 69 s reached ``t_max`` with the aircraft
speeding up). With the mode's rank-one linearisation the one-step error at such a state fell
from 2e-2 to 6e-6 rad/s in the tyre speed (``bench/bench_accuracy.py`` measures the rule on
random parameter sets against a converged reference).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.cache import njit
from ..definitions.parameters import INDEX, MAX_SUBSTEPS, choice_code
from .model import (
    AB_A6,
    AB_A7,
    AB_A8,
    AB_A10,
    AB_A11,
    AB_B6,
    AB_B8,
    AB_B10,
    AB_B11,
    N_STATE,
    mu_slope_interp,
    rhs,
    rhs_linearised,
    slip_rate_bound,
)

__all__ = ["rk4_step", "etd4_step", "phi", "etd_weights", "integrator_setup", "substeps",
           "advance"]


# the integrator option's packed code, by name (never a literal: see gearwalk.kernel.control)
INTEGRATOR_ETD4 = choice_code("integrator", "etd4")
# the fields of integrator_setup's tuple, in order. A plain tuple, not a namedtuple: inside
# the compiled loop a namedtuple of ten floats cost 2.6 % of the ETD4 run time (measured by
# bench/bench_revisions.py, 31 and 151 repetitions); the stage set-ups keep their names.
INTEGRATOR_SETUP_FIELDS = ("etd", "factor", "fine_speed", "fine_low", "fine_slope",
                           "fine_factor", "lock_slip", "lock_step", "dt", "dt_ctrl")
I_DT, I_DTC, I_SSF, I_ESF, I_EFS, I_EFL, I_EFSL, I_EFF = (INDEX[k] for k in (
    "dt", "dt_ctrl", "slip_step_factor", "etd_step_factor", "etd_fine_speed", "etd_fine_low",
    "etd_fine_slope", "etd_fine_factor"))
I_LSLIP, I_LSTEP, I_INTEG = INDEX["lock_slip"], INDEX["lock_step"], INDEX["integrator"]
I_MUD, I_MUC, I_MUB = INDEX["mu_D"], INDEX["mu_C"], INDEX["mu_B"]


@njit
def rk4_step(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, first=False):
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


@njit(inline="always")
def _phi_up(z, f4):
    """``(phi_1, ..., phi_4)(z)`` from ``phi_4(z)`` by the backward recurrence
    ``phi_k = 1/k! + z phi_{k+1}`` (stable for small ``|z|``)."""
    f3 = 1.0 / 6.0 + z * f4
    f2 = 0.5 + z * f3
    return 1.0 + z * f2, f2, f3, f4


@njit(inline="always")
def _phi_down(z):
    """``(phi_1, ..., phi_4)(z)`` by the forward recurrence ``phi_{k+1} = (phi_k - 1/k!)/z``
    from ``phi_1 = expm1(z)/z``; its rounding error shrinks by ``1/|z|`` at each level, so it
    is used for ``|z| >= _PHI_SMALL`` only."""
    inv = 1.0 / z
    f1 = math.expm1(z) * inv
    f2 = (f1 - 1.0) * inv
    f3 = (f2 - 0.5) * inv
    return f1, f2, f3, (f3 - 1.0 / 6.0) * inv


@njit
def phi(z):
    """``(phi_1, phi_2, phi_3, phi_4)(z)``, ``phi_k(z) = sum_j z^j / (j + k)!``.

    ``phi_1(z) = (e^z - 1)/z`` and ``phi_{k+1}(z) = (phi_k(z) - 1/k!)/z``. For ``|z| < 0.5``,
    where that recurrence cancels, ``phi_4`` is its Taylor polynomial of degree 10 in Horner
    form and the others follow by the backward recurrence (:func:`_phi_up`); beyond it the
    forward recurrence (:func:`_phi_down`). Relative error below 1e-14 everywhere
    (``tests/test_integrator.py`` holds it against mpmath).
    """
    if abs(z) < _PHI_SMALL:
        f4 = _PHI4[_PHI4_DEG]
        for j in range(_PHI4_DEG - 1, -1, -1):
            f4 = f4 * z + _PHI4[j]
        return _phi_up(z, f4)
    return _phi_down(z)


@njit
def etd_weights(z):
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
        q1, q2, _, _ = phi(zh)
    return q1, q2, f2 - 3.0 * f3 + 4.0 * f4, 2.0 * f3 - 4.0 * f4, 4.0 * f4 - f3


# the right-hand side compiled into the exponential step itself (numba's inlining): a call
# passes its four arrays as 28 scalars, 4 % of the run time
_rhs_inline = njit(inline="always")(getattr(rhs, "py_func", rhs))
_rhs_lin_inline = njit(inline="always")(getattr(rhs_linearised, "py_func", rhs_linearised))


@njit
def etd4_step(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, ab, first=False):
    """One exponential RK4 step (Cox-Matthews ETDRK4) with the stiff slip mode exact.

    The linear part is the slip mode's rank-one linearisation ``A = a b^T`` at the step's
    start (:func:`gearwalk.kernel.model.rhs`: the friction's dependence on the tyre speed *and*
    on the wheel centre's forward speed, rate ``mu = b . a``); the rest of the right-hand
    side (the remainder ``N(d) = F(y_n + d) - A d`` of the deviation ``d = y - y_n``) is
    taken by the RK4 stages. With ``A`` rank-one every matrix function is a scalar one
    (:func:`etd_weights`), so the step costs a classical RK4 step plus a few dot products,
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
    q1, q2, c1, c23, c4 = etd_weights(h * mu)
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


@njit
def integrator_setup(p):
    """Constants of :func:`substeps`, a plain tuple in the order of
    :data:`INTEGRATOR_SETUP_FIELDS`; ``fine_slope`` already
    times the curve's slope at zero slip."""
    etd = 1.0 if p[I_INTEG] == INTEGRATOR_ETD4 else 0.0
    slope0 = abs(p[I_MUD] * p[I_MUC] * p[I_MUB])  # dmu/dsigma at zero slip
    return (etd, p[I_ESF] if etd > 0.5 else p[I_SSF], p[I_EFS], p[I_EFL],
            p[I_EFSL] * slope0, p[I_EFF], p[I_LSLIP], p[I_LSTEP], p[I_DT], p[I_DTC])


@njit(inline="always")
def substeps(c, p, tab, F_z, R_g, v_w, sigma, omega_t, M_b):
    """Steps in the coming controller period (the step rule of the module docstring), from
    the tyre quantities at its start and the brake torque it holds."""
    etd, factor, fine_speed, fine_low, fine_slope, fine_factor, lock_slip, lock_step, dt, \
        dtc = c
    rate = slip_rate_bound(F_z, R_g, v_w, p)
    if (etd > 0.5 and v_w <= fine_speed and v_w >= fine_low
            and mu_slope_interp(sigma, tab, p) < fine_slope):
        factor = fine_factor  # the fine band: near or past the friction peak
    h_lim = min(dt, factor / rate) if rate > 0.0 else dt
    if M_b > 0.0 and (sigma >= lock_slip or omega_t == 0.0):
        h_lim = min(h_lim, lock_step)  # a skid towards lock: stick-slip events
    n_sub = int(math.ceil(dtc / h_lim - 1e-9))
    return min(max(n_sub, 1), MAX_SUBSTEPS)


@njit(inline="always")
def advance(y, p, M_b, n_sub, dtc, etd, k1, k2, k3, k4, tmp, tab, ab):
    """Integrate ``y`` over one controller period ``dtc`` in ``n_sub`` steps with ``M_b``
    held. ``k1`` (and, for ``etd``, ``ab``) hold the derivative and the slip mode's
    linearisation at ``y`` with the brake torque applied (the period's start evaluation)."""
    h = dtc / n_sub
    for j in range(n_sub):
        om_before = y[11]
        if etd:
            etd4_step(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, ab, j == 0)
        else:
            rk4_step(y, p, M_b, h, k1, k2, k3, k4, tmp, tab, j == 0)
        if M_b > 0.0 and om_before >= 0.0 and y[11] < 0.0:
            y[11] = 0.0  # stick: a braked wheel locks instead of turning backwards
