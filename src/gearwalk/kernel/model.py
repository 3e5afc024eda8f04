"""Equations of motion of the 6-DOF gear-walk model (Appendix A).

Generalised coordinates (Eq. 1), z pointing down::

    q = [x_f, z_f, lambda, theta_w, s, theta_t]

and the state vector ``y = [q, dq/dt]`` (12 entries). The equations are the
Euler-Lagrange equations (A.1) of the kinetic energy (A.2), potential (A.3),
dissipation (A.4) and virtual work (A.6) with the kinematics (A.7)-(A.12),
derived by hand and checked against an independent symbolic derivation in
``tests/test_model.py``. With ``a_1 = l0``, ``a_2 = l0 + l1 - s + l2/2`` and
``a_w = l0 + l1 - s + l2`` (distances from the strut top)::

    S(s)   = m1 a_1 + m2 a_2 + m_w a_w                      first moment
    J_l(s) = J1 + J2 + J_wl + kappa (m1 a_1^2 + m2 a_2^2 + m_w a_w^2)

``kappa = 2`` reproduces Eq. A.2 as printed (the strut members' l^2 terms
appear twice: once inside 1/2 m (x'^2 + z'^2), once beside J); ``kappa = 1`` is
the consistent kinetic energy. The mass matrix of ``[x_f, z_f, lambda, s]`` is::

    [ M_t      0       -S cos   m_s sin ]
    [ 0        M_t     -S sin  -m_s cos ]
    [ -S cos  -S sin    J_l      0      ]
    [ m_s sin -m_s cos  0        m_s    ]

with ``M_t = M + m1 + m2 + m_w`` and ``m_s = m2 + m_w``. Rotating the first
two rows by lambda splits it into two 2x2 blocks, solved in closed form.
The hub and tyre rotations have diagonal inertia ``J_w`` and ``J_t``.

Tyre: ``delta_t`` of Eq. 2, vertical force ``F_z = k_t delta_t`` only in
compression, rolling radius ``R_g = R_w - delta_t`` (Eq. 3), friction
``f = mu(sigma) F_z`` (Eq. 11) with the slip of Eq. 10 computed from the wheel
centre speed ``x_w'`` (its denominator guarded at ``V_EPS``).

Brake torque ``M_b >= 0`` acts on the tyre (Eq. A.6) and opposes its rotation;
at zero tyre speed it acts as static friction (stick), so a locked wheel never
turns backwards.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.cache import njit
from ..definitions.parameters import INDEX

# slip denominator guard: x_w' is never taken below this [m/s]. Below 0.5 m/s (only in the
# last ~0.1 s of a run, as the strut swings) the slip of Eq. 10 is ill-conditioned and the
# tyre-spin mode would need ever smaller steps; the guard bounds both.
V_EPS = 0.5

# parameter slots (compile-time constants for numba)
I_L0, I_L1, I_L2 = INDEX["l0"], INDEX["l1"], INDEX["l2"]
I_M, I_M1, I_M2, I_MW = INDEX["M"], INDEX["m1"], INDEX["m2"], INDEX["m_w"]
I_J1, I_J2, I_JWL, I_JW, I_JT = (INDEX["J1"], INDEX["J2"], INDEX["J_wl"],
                                 INDEX["J_w"], INDEX["J_t"])
I_KS, I_CS, I_KT = INDEX["k_s"], INDEX["c_s"], INDEX["k_t"]
I_RW, I_RH = INDEX["R_w"], INDEX["R_h"]
I_KL, I_CL, I_KTX, I_CTX = (INDEX["k_lambda"], INDEX["c_lambda"],
                            INDEX["k_tx"], INDEX["c_tx"])
I_G = INDEX["g"]
I_MUD, I_MUC, I_MUB = INDEX["mu_D"], INDEX["mu_C"], INDEX["mu_B"]
I_KAPPA = INDEX["kappa"]

N_STATE = 12

# the stiff slip mode's rank-one linearisation ``A = a b^T`` (see :func:`rhs`): slots of the
# array it is written to; ``a`` has entries 6, 7, 8, 10, 11 of the state, ``b`` 6, 8, 10, 11
AB_A6, AB_A7, AB_A8, AB_A10, AB_A11, AB_B6, AB_B8, AB_B10, AB_B11 = range(9)
N_AB = 9

# mu(sigma) table: cubic Hermite on a uniform grid with exact slopes (error < 3e-8, i.e. < 3 mN of friction)
MU_LO = -2.0
MU_HI = 2.0
MU_N = 2001
MU_H = (MU_HI - MU_LO) / (MU_N - 1)


@njit
def mu(sigma, D, C, B):
    """Friction coefficient of Eq. 11, ``D sin(C arctan(B sigma))``."""
    return D * math.sin(C * math.atan(B * sigma))


@njit
def dmu_dsigma(sigma, D, C, B):
    """Slope of :func:`mu` with respect to the slip."""
    x = B * sigma
    return D * math.cos(C * math.atan(x)) * C * B / (1.0 + x * x)


# slots of the work array made by prepare(): derived constants, then the mu table
W_MT, W_MS, W_INV_DET2W, W_INV_DET2S, W_L, W_JSUM, W_M1L0, W_M1L02 = range(8)
W_KTXR, W_CTXR, W_INV_JW, W_INV_JT = range(8, 12)
W_TAB = 16


@njit
def prepare(p):
    """Work array for :func:`derivatives`: constants derived from ``p`` and the
    friction table (``[mu, dmu/dsigma]`` at ``MU_N`` slips in ``[MU_LO, MU_HI]``).
    Computed once per run so the right-hand side does no divisions by constants.
    """
    D, C, B = p[I_MUD], p[I_MUC], p[I_MUB]
    w = np.zeros(W_TAB + 2 * MU_N)
    m_s = p[I_M2] + p[I_MW]
    M_t = p[I_M] + p[I_M1] + m_s
    Rh2 = p[I_RH] * p[I_RH]
    w[W_MT] = M_t
    w[W_MS] = m_s
    w[W_INV_DET2W] = 1.0 / (M_t - m_s)
    w[W_INV_DET2S] = 1.0 / (m_s * (M_t - m_s))
    w[W_L] = p[I_L0] + p[I_L1] + p[I_L2]
    w[W_JSUM] = p[I_J1] + p[I_J2] + p[I_JWL]
    w[W_M1L0] = p[I_M1] * p[I_L0]
    w[W_M1L02] = p[I_M1] * p[I_L0] * p[I_L0]
    w[W_KTXR] = p[I_KTX] * Rh2
    w[W_CTXR] = p[I_CTX] * Rh2
    w[W_INV_JW] = 1.0 / p[I_JW]
    w[W_INV_JT] = 1.0 / p[I_JT]
    for i in range(MU_N):
        x = MU_LO + i * MU_H
        w[W_TAB + 2 * i] = mu(x, D, C, B)
        w[W_TAB + 2 * i + 1] = dmu_dsigma(x, D, C, B)
    return w


@njit
def _table_node(sigma):
    """``(j, t)``: the slot in the work array of the table node below ``sigma`` and the
    fraction ``t`` of the interval; ``j = -1`` outside the table."""
    u = (sigma - MU_LO) * (1.0 / MU_H)
    if u < 0.0 or u >= MU_N - 1:
        return -1, 0.0
    i = int(u)
    return W_TAB + 2 * i, u - i


@njit
def mu_interp(sigma, w, p):
    """``mu(sigma)`` from the table in :func:`prepare` (exact formula outside it)."""
    j, t = _table_node(sigma)
    if j < 0:
        return mu(sigma, p[I_MUD], p[I_MUC], p[I_MUB])
    t2 = t * t
    t3 = t2 * t
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * w[j] + (t3 - 2.0 * t2 + t) * MU_H * w[j + 1]
            + (-2.0 * t3 + 3.0 * t2) * w[j + 2] + (t3 - t2) * MU_H * w[j + 3])


@njit
def _contact(z_f, s, sn, c, L, v_x, ds, dl, om_t, p):
    """Tyre deflection, vertical force, rolling radius, wheel-centre speed and slip."""
    delta = z_f - s * c + L * (c - 1.0)  # Eq. 2
    if delta > 0.0:
        F_z = p[I_KT] * delta
        R_g = p[I_RW] - delta  # Eq. 3
    else:
        F_z = 0.0
        R_g = p[I_RW]
    v_w = v_x + ds * sn - (L - s) * c * dl  # d/dt of Eq. A.11
    sigma = (v_w - om_t * R_g) / max(v_w, V_EPS)  # Eq. 10
    return delta, F_z, R_g, v_w, sigma


@njit
def tyre_state(y, p):
    """Tyre quantities of a state.

    Returns
    -------
    delta_t, F_z, R_g, v_w, sigma : float
        Tyre deflection [m] (Eq. 2), vertical force [N], rolling radius [m]
        (Eq. 3), wheel-centre forward speed [m/s] and slip [-] (Eq. 10).
    """
    sn = math.sin(y[2])
    c = math.sqrt(1.0 - sn * sn)
    L = p[I_L0] + p[I_L1] + p[I_L2]
    return _contact(y[1], y[4], sn, c, L, y[6], y[10], y[8], y[11], p)


@njit
def derivatives(y, p, M_b, out, w):
    """Fill ``out`` with dy/dt for state ``y`` under brake torque ``M_b``.

    Parameters
    ----------
    y : ndarray, shape (12,)
        State ``[x_f, z_f, lambda, theta_w, s, theta_t]`` and their rates.
    p : ndarray
        Packed parameter vector (:func:`gearwalk.definitions.parameters.pack`).
    M_b : float
        Brake torque magnitude [N*m], ``>= 0``.
    out : ndarray, shape (12,)
        Written in place.
    w : ndarray
        Work array of :func:`prepare` for ``p``.

    Returns
    -------
    float
        0 (:func:`rhs`'s first value; the slip mode's rate is
        :func:`rhs_linearised`'s).
    """
    return rhs(y, p, M_b, out, w)[0]


@njit
def spin_acceleration(T_o, om_t, M_b, w):
    """``omega_t'`` [rad/s^2] from the tyre's other torques ``T_o`` [N*m] (friction and
    the hub-tyre spring, as returned by :func:`rhs`), the tyre speed ``om_t`` [rad/s] and
    the brake torque ``M_b`` [N*m], which opposes the rotation and, at ``om_t = 0``,
    acts as static friction up to ``M_b``."""
    if om_t > 0.0:
        T_b = M_b
    elif om_t < 0.0:
        T_b = -M_b
    else:  # stuck: static brake friction up to M_b
        T_b = min(max(T_o, -M_b), M_b)
    return (T_o - T_b) * w[W_INV_JT]


@njit(inline="always")
def apply_brake(k1, ab, T_o, om_t, M_b, w, etd):
    """Complete the derivative ``k1`` evaluated without the brake (``M_b = 0``) with the
    brake torque ``M_b``: ``k1[11]`` (:func:`spin_acceleration`) and, with ``etd``, the slip
    mode's ``a[11]`` (0 for a tyre held by the brake, as :func:`rhs_linearised` gives)."""
    k1[11] = spin_acceleration(T_o, om_t, M_b, w)
    if etd and om_t == 0.0 and abs(T_o) <= M_b:
        ab[AB_A11] = 0.0  # a tyre held by the brake: friction does not turn it


@njit(inline="always")
def evaluate_unbraked(y, p, k1, w, ab, etd):
    """dy/dt at ``y`` without the brake's part into ``k1`` (with ``etd`` also the slip
    mode's linearisation into ``ab``); returns the tyre quantities ``(delta, F_z, R_g, v_w,
    sigma, f, T_o)`` of :func:`rhs`. Complete ``k1`` with :func:`apply_brake`."""
    if etd:
        _, delta, F_z, R_g, v_w, sigma, f, T_o = rhs_linearised(y, p, 0.0, k1, w, ab)
    else:
        _, delta, F_z, R_g, v_w, sigma, f, T_o = rhs(y, p, 0.0, k1, w)
    return delta, F_z, R_g, v_w, sigma, f, T_o


@njit(inline="always")
def _eom(y, p, M_b, out, w):
    """The equations of motion (written to ``out``) and the intermediate values that the
    rhs functions return or linearise with (inlined into each)."""
    l0 = p[I_L0]
    l1 = p[I_L1]
    l2 = p[I_L2]
    m2 = p[I_M2]
    mw = p[I_MW]
    g = p[I_G]
    kappa = p[I_KAPPA]
    lam = y[2]
    s = y[4]
    vx = y[6]
    dl = y[8]
    ds = y[10]
    omw = y[9]
    omt = y[11]
    sn = math.sin(lam)
    c = math.sqrt(1.0 - sn * sn)  # cos(lambda) for |lambda| < pi/2 (diverged beyond 1 rad)
    a2 = l0 + l1 - s + 0.5 * l2
    aw = l0 + l1 - s + l2
    m_s = w[W_MS]
    M_t = w[W_MT]
    S = w[W_M1L0] + m2 * a2 + mw * aw
    P2 = m2 * a2 + mw * aw  # = -dS/ds * ... : m2 a2 + m_w a_w
    J_l = w[W_JSUM] + kappa * (w[W_M1L02] + m2 * a2 * a2 + mw * aw * aw)

    # tyre
    delta, F_z, R_g, v_w, sigma = _contact(y[1], s, sn, c, w[W_L], vx, ds, dl, omt, p)
    f = mu_interp(sigma, w, p) * F_z

    # right-hand sides: generalised forces - velocity terms - dV/dq - dR/dq'
    dl2 = dl * dl
    r_x = -f - S * dl2 * sn - 2.0 * m_s * ds * dl * c
    r_z = g * M_t - F_z - 2.0 * m_s * ds * dl * sn + S * dl2 * c
    r_l = (f * aw * c - g * S * sn - p[I_KL] * lam + F_z * aw * sn
           - p[I_CL] * dl + 2.0 * kappa * P2 * ds * dl)
    r_s = (-f * sn - kappa * P2 * dl2 - p[I_CS] * ds - g * m_s * c
           - p[I_KS] * s + F_z * c)

    # closed-form solve of the 4x4 block (rotation by lambda)
    r_u = c * r_x + sn * r_z
    r_w = sn * r_x - c * r_z
    inv1 = 1.0 / (M_t * J_l - S * S)
    u = (J_l * r_u + S * r_l) * inv1
    a_l = (S * r_u + M_t * r_l) * inv1
    ww = (r_w - r_s) * w[W_INV_DET2W]
    a_s = (M_t * r_s - m_s * r_w) * w[W_INV_DET2S]

    # hub and tyre rotation
    T_spring = w[W_KTXR] * (y[3] - y[5]) + w[W_CTXR] * (omw - omt)
    T_o = f * R_g + T_spring

    out[0] = vx
    out[1] = y[7]
    out[2] = dl
    out[3] = omw
    out[4] = ds
    out[5] = omt
    out[6] = c * u + sn * ww
    out[7] = sn * u - c * ww
    out[8] = a_l
    out[9] = -T_spring * w[W_INV_JW]
    out[10] = a_s
    out[11] = spin_acceleration(T_o, omt, M_b, w)
    return delta, F_z, R_g, v_w, sigma, f, T_o, sn, c, S, J_l, inv1, aw, M_t, m_s


@njit
def rhs(y, p, M_b, out, w):
    """:func:`derivatives` for the integrator: ``out`` = dy/dt, and the tyre quantities.

    Returns
    -------
    rate, delta_t, F_z, R_g, v_w, sigma, f, T_o : float
        0 (no linearisation: :func:`rhs_linearised`), the tyre quantities of
        :func:`tyre_state`, the friction force ``f = mu F_z`` [N] and the tyre's torques
        other than the brake ``T_o = f R_g + T_spring`` [N*m].
    """
    delta, F_z, R_g, v_w, sigma, f, T_o, _, _, _, _, _, _, _, _ = _eom(y, p, M_b, out, w)
    return 0.0, delta, F_z, R_g, v_w, sigma, f, T_o


@njit
def rhs_linearised(y, p, M_b, out, w, ab):
    """:func:`rhs` and the stiff slip mode's linearisation.

    Parameters
    ----------
    y, p, M_b, out, w
        As for :func:`derivatives`.
    ab : ndarray, shape (N_AB,)
        The stiff slip mode's linearisation is written to it (slots ``AB_*``).

    Returns
    -------
    rate, delta_t, F_z, R_g, v_w, sigma, f, T_o : float
        The rate ``mu = b . a`` [1/s] of the stiff slip mode, then as :func:`rhs`: the
        tyre quantities of :func:`tyre_state`, the friction force ``f = mu F_z`` [N] and the
        tyre's torques other than the brake ``T_o = f R_g + T_spring`` [N*m]. With these
        the integrator takes the first stage of a controller period from the evaluation at
        the period's start, made before the controller has set the brake torque:
        :func:`spin_acceleration` gives ``out[11]`` for that torque.

    Notes
    -----
    *The stiff slip mode.* The friction force ``f(sigma)`` depends on the slip, i.e. on
    the tyre speed ``omega_t`` and on the wheel centre's forward speed ``x_w' = x_f' +
    s' sin(lambda) - (l0 + l1 + l2 - s) cos(lambda) lambda'``, and it acts on both: it
    spins the tyre up (``omega_t'`` by ``R_g / J_t`` per newton) and it decelerates the
    wheel centre (through the fuselage, the strut's rotation and its stroke). Its
    linearisation is the rank-one matrix ``A = a b^T`` with ``b = df/dy`` (through the
    slip: entries of ``x_f'``, ``lambda'``, ``s'``, ``omega_t``) and ``a = dy'/df`` (the
    accelerations per newton of friction, from the closed-form solve below), and its only
    nonzero eigenvalue ``mu = b . a`` is the slip mode's rate, ``-dmu/dsigma F_z (R_g^2 /
    J_t + (1 - sigma) / m_eff) / x_w'``: the tyre's share and about 5-10 % more from the
    wheel centre's effective fore-aft mass ``m_eff``. A stuck tyre held by the brake
    (``omega_t = 0``, ``|T_o| <= M_b``) has ``a[11] = 0``.
    """
    delta, F_z, R_g, v_w, sigma, f, T_o, sn, c, S, J_l, inv1, aw, M_t, m_s = _eom(
        y, p, M_b, out, w)
    omt = y[11]
    s = y[4]
    # a = dy'/df: the solve above with r_x = -1, r_l = a_w c, r_s = -sin, r_z = 0
    du = (S * aw - J_l) * c * inv1
    ab[AB_A6] = c * du
    ab[AB_A7] = sn * du
    ab[AB_A8] = (M_t * aw - S) * c * inv1
    ab[AB_A10] = -sn / m_s
    ab[AB_A11] = 0.0 if (omt == 0.0 and abs(T_o) <= M_b) else R_g * w[W_INV_JT]
    # b = df/dy through the slip of Eq. 10 (denominator max(x_w', V_EPS))
    slope = mu_slope_interp(sigma, w, p) * F_z
    if v_w > V_EPS:
        ds_dv = omt * R_g / (v_w * v_w)
        ds_dom = -R_g / v_w
    else:
        ds_dv = 1.0 / V_EPS
        ds_dom = -R_g / V_EPS
    ab[AB_B6] = slope * ds_dv
    ab[AB_B8] = -slope * ds_dv * (w[W_L] - s) * c
    ab[AB_B10] = slope * ds_dv * sn
    ab[AB_B11] = slope * ds_dom
    rate = slip_mode_rate(ab)
    return rate, delta, F_z, R_g, v_w, sigma, f, T_o


@njit
def slip_mode_rate(ab):
    """``mu = b . a`` [1/s]: the rate of the stiff slip mode written by :func:`rhs`."""
    return (ab[AB_A6] * ab[AB_B6] + ab[AB_A8] * ab[AB_B8] + ab[AB_A10] * ab[AB_B10]
            + ab[AB_A11] * ab[AB_B11])


@njit
def mu_slope_interp(sigma, w, p):
    """``dmu/dsigma`` from the table of :func:`prepare` (linear between the nodes' exact slopes)."""
    j, t = _table_node(sigma)
    if j < 0:
        return dmu_dsigma(sigma, p[I_MUD], p[I_MUC], p[I_MUB])
    return (1.0 - t) * w[j + 1] + t * w[j + 3]


@njit
def slip_rate_bound(F_z, R_g, v_w, p):
    """Upper bound [1/s] on the decay rate of the tyre-spin mode.

    The friction torque's slope with respect to the tyre speed is
    ``dmu/dsigma * F_z * R_g^2 / x_w'``; it grows like ``1/x_w'`` as the
    aircraft slows. The slip can swing across the whole curve within one
    controller period, so the curve's largest slope ``D C B`` (at zero slip) is
    used rather than the local one. Arguments as returned by :func:`tyre_state`.
    """
    slope = abs(p[I_MUD] * p[I_MUC] * p[I_MUB])
    Rh2 = p[I_RH] * p[I_RH]
    return (slope * F_z * R_g * R_g / max(v_w, V_EPS) + p[I_CTX] * Rh2) / p[I_JT]


@njit
def energy(y, p):
    """Mechanical energy T + V [J] of a state (for verification)."""
    l0, l1, l2 = p[I_L0], p[I_L1], p[I_L2]
    m1, m2, mw, M = p[I_M1], p[I_M2], p[I_MW], p[I_M]
    g, kappa = p[I_G], p[I_KAPPA]
    lam, s = y[2], y[4]
    vx, vz, dl, ds = y[6], y[7], y[8], y[10]
    c, sn = math.cos(lam), math.sin(lam)
    a2 = l0 + l1 - s + 0.5 * l2
    aw = l0 + l1 - s + l2
    m_s = m2 + mw
    M_t = M + m1 + m_s
    S = m1 * l0 + m2 * a2 + mw * aw
    J_l = p[I_J1] + p[I_J2] + p[I_JWL] + kappa * (m1 * l0 * l0 + m2 * a2 * a2 + mw * aw * aw)
    T = (0.5 * M_t * (vx * vx + vz * vz) + 0.5 * m_s * ds * ds + 0.5 * J_l * dl * dl
         + m_s * ds * (vx * sn - vz * c) - S * dl * (vx * c + vz * sn)
         + 0.5 * p[I_JW] * y[9] ** 2 + 0.5 * p[I_JT] * y[11] ** 2)
    L = l0 + l1 + l2
    delta = y[1] - s * c + L * (c - 1.0)
    V = (-g * (M_t * y[1] + S * c) + 0.5 * p[I_KL] * lam * lam + 0.5 * p[I_KS] * s * s
         + 0.5 * p[I_KT] * max(delta, 0.0) ** 2
         + 0.5 * p[I_KTX] * p[I_RH] ** 2 * (y[3] - y[5]) ** 2)
    return T + V

