"""The anti-skid braking chain of Section 2.2 (Fig. 2) as compiled stage functions.

Once per controller period ``dt_ctrl`` (zero-order hold), in this order:

1. :func:`slip_target` (Eq. 20): the step ``sigma_m`` or, with ``b``, ``sigma_m (1 -
   exp(-b_scale b (t - t_brake)))`` (``target_shape: first_order``) or a ramp reaching
   ``sigma_m`` at ``4 / (b_scale b)`` (``ramp``). Before ``t_brake`` (seen only with
   ``controller_start: touchdown``) the target is ``sigma_m`` for the step and 0 with ``b``
   (Eq. 20's first line).
2. :func:`measured_slip`: Eq. 10 from the tyre speed, or from the hub speed
   (``slip_sensor: hub``).
3. :func:`pid` (digital, from ``t_brake`` or, with ``controller_start: touchdown``, from
   ``t = 0`` with its output gated off until ``t_brake``): ``e = sigma_ref - sigma``,
   ``I_k = clip(I_{k-1} + g K_I e_k dt, I_min, I_max)``, derivative ``g K_D N_d s/(s +
   N_d)`` of ``e`` (or of ``-sigma``, ``derivative: measurement``) by backward Euler,
   started at rest (no kick), ``u = g K_p e + I + D``, ``P_cmd = clip(u, 0, P_m)``; ``g`` is
   ``gain_scale``. Anti-windup: ``clamp`` holds ``I`` while the output is saturated in the
   direction of ``e``; ``back_calculation`` adds ``K_aw (P_cmd - u) dt`` to ``I``.
4. :func:`actuator`: the command (0 before ``t_brake``) delayed by ``delay`` (whole
   periods), rate-limited to ``rate_up``/``rate_down`` and filtered into ``P_b``: with
   ``lag: pressure`` or ``both`` by the servo valve (a first-order lag ``tau_valve`` or a
   second-order system ``omega_valve``, ``zeta_valve``), both discretised exactly for the
   held input; with ``lag: torque`` it passes unfiltered (Section 2.2: "the output of the
   PID controller is the braking pressure P_b acting on the brake mechanism").
5. :func:`brake` (Eqs. 12-14): the play hysteresis, the torque stays put between the rising
   line ``k1 (P_b - P_0)`` and the falling line ``k2 (P_b - P_0)`` and is capped at ``M_sm``
   (``brake_hysteresis: none``: the rising line alone); with ``lag: torque`` or ``both`` the
   torque reaching the wheel follows that of Eq. 12 through a first-order lag
   ``tau_torque`` (the brake's torque build-up), discretised exactly.

Each stage is a function of its input, its constants (a tuple made once per run by the
``*_setup`` function from the packed parameters) and, where it has memory, a slot range of
the controller-state array ``cs`` (``CS_*``); numba inlines them into the kernel
(:func:`gearwalk.simulation.run_packed`), and each is tested on its own
(``tests/test_control.py``). Units: slips [-], pressures [MPa], torques [N*m], times [s].
"""

from __future__ import annotations

import math
from collections import namedtuple

from ..core.cache import njit
from ..definitions.parameters import INDEX, brake_index, choice_code
from .model import V_EPS

# the options' packed codes, by name: a choice is packed as its place in its `choices` tuple,
# and the stages compare with these constants, never with literals, so that reordering a
# tuple in gearwalk.definitions.parameters changes no run (tests/test_control.py)
SHAPE_RAMP = choice_code("target_shape", "ramp")
AW_CLAMP = choice_code("anti_windup", "clamp")
AW_BACK_CALCULATION = choice_code("anti_windup", "back_calculation")
DERIVATIVE_ON_MEASUREMENT = choice_code("derivative", "measurement")
LAG_PRESSURE = choice_code("lag", "pressure")
LAG_TORQUE = choice_code("lag", "torque")
VALVE_SECOND_ORDER = choice_code("valve", "second_order")
HYSTERESIS_PLAY = choice_code("brake_hysteresis", "play")

# the stages' constants, computed once per run from the packed parameters
TargetSetup = namedtuple("TargetSetup", "sigma_m shaped ramp b_eff dt_ctrl k_brake")
PIDSetup = namedtuple("PIDSetup", "K_p K_I K_D N_d dt_ctrl I_min I_max P_m anti_windup K_aw "
                                  "on_measurement")
ActuatorSetup = namedtuple("ActuatorSetup", "n_delay du_max dd_max limited filtered second "
                                            "alpha a00 a01 a10 a11 b0 b1")
BrakeSetup = namedtuple("BrakeSetup", "P_0 k_1 k_2 M_sm play lagged alpha_M")

# controller-state slots (the array `cs` of N_CS floats, zero at touchdown)
CS_I, CS_D, CS_XD, CS_PRL, CS_PB, CS_DPB, CS_M12, CS_MB = range(8)
N_CS = 8

I_KP, I_KI, I_KD, I_P0, I_PX, I_PM, I_MSM = (INDEX[k] for k in
                                             ("K_p", "K_I", "K_D", "P_0", "P_x", "P_m", "M_sm"))
I_SIGM, I_B, I_TAU, I_ND, I_AW = (INDEX[k] for k in ("sigma_m", "b", "tau_valve", "N_d",
                                                     "anti_windup"))
I_TB, I_DTC = INDEX["t_brake"], INDEX["dt_ctrl"]
I_SHAPE, I_BSC, I_GAIN, I_DMEAS = (INDEX[k] for k in (
    "target_shape", "b_scale", "gain_scale", "derivative"))
I_KAW, I_IMIN, I_IMAX, I_DELAY, I_RUP, I_RDN = (INDEX[k] for k in (
    "K_aw", "I_min", "I_max", "delay", "rate_up", "rate_down"))
I_VALVE, I_HYST, I_V2 = INDEX["valve"], INDEX["brake_hysteresis"], INDEX["v2_a00"]
I_LAG, I_TAUT = INDEX["lag"], INDEX["tau_torque"]


@njit(inline="always")
def _lag_alpha(dtc, tau):
    """A first-order lag's per-period gain, ``1 - exp(-dt_ctrl / tau)`` (1: no lag)."""
    return 1.0 if tau <= 0.0 else 1.0 - math.exp(-dtc / tau)


@njit
def target_setup(p):
    """Constants of :func:`slip_target` (a :data:`TargetSetup`)."""
    return TargetSetup(p[I_SIGM], 1.0 if p[I_B] > 0.0 else 0.0,
                       1.0 if p[I_SHAPE] == SHAPE_RAMP else 0.0, p[I_B] * p[I_BSC], p[I_DTC],
                       float(brake_index(p[I_TB], p[I_DTC])))


@njit(inline="always")
def slip_target(k, c):
    """The slip target ``sigma_ref`` of period ``k`` (Eq. 20)."""
    sig_m, shaped, ramp, b_eff, dtc, k_brake = c
    if k < k_brake:
        return 0.0 if shaped > 0.5 else sig_m
    if shaped < 0.5:
        return sig_m
    tau = k * dtc - k_brake * dtc  # (as time since onset, rounded as t - t_brake)
    if ramp > 0.5:
        return sig_m * min(1.0, 0.25 * b_eff * tau)
    return sig_m * (1.0 - math.exp(-b_eff * tau))


@njit(inline="always")
def measured_slip(sigma, v_w, omega_w, R_g, hub):
    """The slip the controller sees: Eq. 10's ``sigma`` (tyre speed), or with ``hub`` the
    same from the hub speed ``omega_w``."""
    if hub:
        return (v_w - omega_w * R_g) / max(v_w, V_EPS)
    return sigma


@njit
def pid_setup(p):
    """Constants of :func:`pid` (a :data:`PIDSetup`), ``gain_scale`` applied to the gains;
    ``anti_windup`` the option's packed code."""
    g = p[I_GAIN]
    return PIDSetup(g * p[I_KP], g * p[I_KI], g * p[I_KD], p[I_ND], p[I_DTC], p[I_IMIN],
                    p[I_IMAX], p[I_PM], p[I_AW], p[I_KAW],
                    1.0 if p[I_DMEAS] == DERIVATIVE_ON_MEASUREMENT else 0.0)


@njit(inline="always")
def pid(sig_ref, sig_meas, first, cs, c):
    """One PID period: the command ``P_cmd`` [MPa] in ``[0, P_m]``.

    ``first``: the controller's first period (the derivative starts at rest). The state
    (``cs[CS_I]``, ``cs[CS_D]``, ``cs[CS_XD]``: integrator, filtered derivative, last
    derivative input) is updated in place.
    """
    K_p, K_I, K_D, N_d, dtc, I_lo, I_hi, P_m, aw, K_aw, d_meas = c
    e = sig_ref - sig_meas
    x_d = -sig_meas if d_meas > 0.5 else e
    if first:
        cs[CS_XD] = x_d
    D = (cs[CS_D] + K_D * N_d * (x_d - cs[CS_XD])) / (1.0 + N_d * dtc)
    cs[CS_D] = D
    cs[CS_XD] = x_d
    I = cs[CS_I]
    I_new = min(max(I + K_I * e * dtc, I_lo), I_hi)
    u = K_p * e + I_new + D
    if aw == AW_CLAMP and ((u > P_m and e > 0.0) or (u < 0.0 and e < 0.0)):
        u = K_p * e + I + D  # conditional integration: hold I
    else:
        I = I_new
    P_cmd = min(max(u, 0.0), P_m)
    if aw == AW_BACK_CALCULATION:
        I = min(max(I + K_aw * (P_cmd - u) * dtc, I_lo), I_hi)
    cs[CS_I] = I
    return P_cmd


@njit
def actuator_setup(p):
    """Constants of :func:`actuator` (an :data:`ActuatorSetup`): the valve filters the
    pressure unless the lag acts on the torque alone."""
    dtc = p[I_DTC]
    du, dd = p[I_RUP] * dtc, p[I_RDN] * dtc
    alpha = _lag_alpha(dtc, p[I_TAU])
    return ActuatorSetup(float(int(round(p[I_DELAY] / dtc))), du, dd,
                         1.0 if (du < math.inf or dd < math.inf) else 0.0,
                         1.0 if p[I_LAG] != LAG_TORQUE else 0.0,
                         1.0 if p[I_VALVE] == VALVE_SECOND_ORDER else 0.0, alpha, p[I_V2],
                         p[I_V2 + 1], p[I_V2 + 2], p[I_V2 + 3], p[I_V2 + 4], p[I_V2 + 5])


@njit(inline="always")
def actuator(P_in, k, cs, buf, c):
    """One actuator period: the brake pressure ``P_b`` [MPa] from the gated command
    ``P_in``; ``buf`` holds the transport delay's ``n_delay`` past inputs (at least one
    slot), ``cs[CS_PRL]``, ``cs[CS_PB]``, ``cs[CS_DPB]`` the rate limiter's and the valve's
    states."""
    n_delay, du, dd, limited, filtered, second, alpha, a00, a01, a10, a11, b0, b1 = c
    if n_delay > 0.5:
        j = k % int(n_delay)
        P_out = buf[j]
        buf[j] = P_in
        P_in = P_out
    if limited > 0.5:
        cs[CS_PRL] += min(max(P_in - cs[CS_PRL], -dd), du)
        P_in = cs[CS_PRL]
    if filtered < 0.5:
        cs[CS_PB] = P_in
    elif second > 0.5:
        P_b, dP_b = cs[CS_PB], cs[CS_DPB]
        cs[CS_PB] = a00 * P_b + a01 * dP_b + b0 * P_in
        cs[CS_DPB] = a10 * P_b + a11 * dP_b + b1 * P_in
    else:
        cs[CS_PB] += alpha * (P_in - cs[CS_PB])
    return cs[CS_PB]


@njit
def brake_setup(p):
    """Constants of :func:`brake` (a :data:`BrakeSetup`) with Eq. 13's ``k_1 = M_sm / (P_m
    - P_0)`` and Eq. 14's ``k_2 = M_sm / (P_x - P_0)``; the torque lags unless the lag acts
    on the pressure alone."""
    P_0, M_sm = p[I_P0], p[I_MSM]
    alpha = _lag_alpha(p[I_DTC], p[I_TAUT])
    return BrakeSetup(P_0, M_sm / (p[I_PM] - P_0), M_sm / (p[I_PX] - P_0), M_sm,
                      1.0 if p[I_HYST] == HYSTERESIS_PLAY else 0.0,
                      1.0 if p[I_LAG] != LAG_PRESSURE else 0.0, alpha)


@njit(inline="always")
def brake(P_b, cs, c):
    """One brake period: the torque ``M_b`` [N*m] on the wheel from the pressure ``P_b``.

    Eq. 12's torque ``M_12`` (``cs[CS_M12]``: the play keeps it between the two lines) and,
    with a torque lag, the torque reaching the wheel ``cs[CS_MB]``, which follows it.
    """
    P_0, k_1, k_2, M_sm, play, lagged, alpha = c
    dp = max(P_b - P_0, 0.0)
    if play > 0.5:
        M_12 = min(max(cs[CS_M12], k_1 * dp), k_2 * dp, M_sm)
    else:
        M_12 = min(k_1 * dp, M_sm)
    cs[CS_M12] = M_12
    if lagged > 0.5:
        cs[CS_MB] += alpha * (M_12 - cs[CS_MB])
    else:
        cs[CS_MB] = M_12
    return cs[CS_MB]
