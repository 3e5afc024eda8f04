"""The braking chain's stages (gearwalk.kernel.control) against known answers: the digital PID's
step response against its z-transform (scipy's lfilter of the transfer function, an independent
computation), the anti-windup on either side, the stage constants, the actuator and brake
corner cases. Small inputs, so that the stages' mutants run quickly as Python."""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from gearwalk.definitions.parameters import choice_code, pack
from gearwalk.kernel import control as c
from gearwalk.kernel.model import V_EPS
from gearwalk.sets import resolve


def _p(**kw):
    return pack(resolve(kw))


def _pid(errors, meas=None, **kw):
    cs = np.zeros(c.N_CS)
    const = c.pid_setup(_p(**kw))
    meas = np.zeros(len(errors)) if meas is None else meas
    return np.array([c.pid(e + s, s, k == 0, cs, const)
                     for k, (e, s) in enumerate(zip(errors, meas))]), cs


def pid_z(e, K_p, K_I, K_D, N_d, dt):
    """``C(z) = K_p + K_I dt / (1 - z^-1) + K_D N_d (1 - z^-1) / ((1 + N_d dt) - z^-1)``: the
    controller's transfer function, each term filtered on its own (lfilter: a difference
    equation from the coefficients, nothing of gearwalk.kernel.control)."""
    return (K_p * e + lfilter([K_I * dt], [1.0, -1.0], e)
            + lfilter([K_D * N_d, -K_D * N_d], [1.0 + N_d * dt, -1.0], e))


def test_pid_step_response_is_its_z_transform():
    K_p, K_I, K_D, N_d, dt = 30.0, 400.0, 0.8, 300.0, 1e-3
    e = np.r_[0.0, np.full(59, 0.02)]  # a step at period 1 (the derivative starts at rest)
    out, cs = _pid(e, K_p=K_p, K_I=K_I, K_D=K_D, N_d=N_d, P_m=1e9)
    ref = pid_z(e, K_p, K_I, K_D, N_d, dt)
    np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-15)
    # in closed form: K_p e + K_I dt e k + K_D N_d e / (1 + N_d dt)^k for k >= 1
    k = np.arange(1, 60)
    np.testing.assert_allclose(out[1:], 0.02 * (K_p + K_I * dt * k
                                                + K_D * N_d * (1 + N_d * dt) ** -k), rtol=1e-12)
    assert cs[c.CS_I] == pytest.approx(K_I * dt * 0.02 * 59)
    assert cs[c.CS_XD] == 0.02 and cs[c.CS_D] == pytest.approx(K_D * N_d * 0.02
                                                                * (1 + N_d * dt) ** -59)
    # a ramp and a sine through the same filter
    e = 0.01 * np.sin(np.arange(80) * 0.3) + 0.001 * np.arange(80)
    out, _ = _pid(e, K_p=K_p, K_I=K_I, K_D=K_D, N_d=N_d, P_m=1e9, I_min=-1e9)
    ref = pid_z(e, K_p, K_I, K_D, N_d, dt)
    ref[0] -= K_D * N_d / (1 + N_d * dt) * e[0]  # started at rest: no kick from e_0
    ref[1:] -= K_D * N_d * e[0] * (1 + N_d * dt) ** -np.arange(1.0, 80.0) / (1 + N_d * dt)
    np.testing.assert_allclose(np.maximum(ref, 0.0), out, rtol=1e-10, atol=1e-13)


def test_gain_scale_multiplies_every_gain():
    e = np.r_[0.0, np.full(9, 0.02)]
    one, _ = _pid(e, K_p=30.0, K_I=400.0, K_D=0.8, N_d=300.0, P_m=1e9)
    two, _ = _pid(e, K_p=30.0, K_I=400.0, K_D=0.8, N_d=300.0, P_m=1e9, gain_scale=2.5)
    np.testing.assert_allclose(two, 2.5 * one, rtol=1e-12)
    const = c.pid_setup(_p(K_p=30.0, K_I=400.0, K_D=0.8, N_d=300.0, gain_scale=2.0,
                           I_min=-1.0, I_max=3.0, P_m=9.0, anti_windup="back_calculation",
                           K_aw=7.0, derivative="measurement"))
    # the anti-windup as its packed code, by name (kernel options are never float literals)
    assert const == (60.0, 800.0, 1.6, 300.0, 1e-3, -1.0, 3.0, 9.0,
                     choice_code("anti_windup", "back_calculation"), 7.0, 1.0)
    const = c.pid_setup(_p(anti_windup="clamp"))
    assert const[8] == choice_code("anti_windup", "clamp") and const[10] == 0.0
    assert c.pid_setup(_p())[8] == choice_code("anti_windup", "none")


def test_derivative_on_the_measurement_ignores_a_reference_step():
    K_D, N_d, dt = 0.8, 300.0, 1e-3
    q = 1.0 / (1.0 + N_d * dt)
    # the reference steps at period 1, the measurement stays: no derivative action
    ref_step = np.r_[0.0, np.full(9, 0.1)]
    out, _ = _pid(ref_step, K_p=0.0, K_I=0.0, K_D=K_D, N_d=N_d, derivative="measurement",
                  P_m=1e9)
    np.testing.assert_array_equal(out, np.zeros(10))
    out, _ = _pid(ref_step, K_p=0.0, K_I=0.0, K_D=K_D, N_d=N_d, P_m=1e9)
    np.testing.assert_allclose(out[1:], K_D * N_d * 0.1 * q ** np.arange(1, 10), rtol=1e-12)
    # the measurement falls at period 1 (the error rises by the same): D of -sigma, as of e
    meas = np.r_[0.2, np.full(9, 0.1)]
    err = 0.25 - meas
    out, _ = _pid(err, meas=meas, K_p=0.0, K_I=0.0, K_D=K_D, N_d=N_d,
                  derivative="measurement", P_m=1e9)
    np.testing.assert_allclose(out[1:], K_D * N_d * 0.1 * q ** np.arange(1, 10), rtol=1e-12)
    assert out[0] == 0.0


def test_clamp_holds_the_integrator_only_when_saturated_the_errors_way():
    # below zero with a negative error: held at 0 (without the clamp it runs down)
    e = np.full(20, -0.1)
    _, cs = _pid(e, K_p=50.0, K_I=2000.0, K_D=0.0, anti_windup="clamp")
    assert cs[c.CS_I] == 0.0
    _, cs = _pid(e, K_p=50.0, K_I=2000.0, K_D=0.0)
    assert cs[c.CS_I] == pytest.approx(-0.1 * 2000.0 * 1e-3 * 20)
    # above P_m with a negative error: the integrator runs down (unwinds)
    cs = np.zeros(c.N_CS)
    cs[c.CS_I] = 30.0
    const = c.pid_setup(_p(K_p=50.0, K_I=2000.0, K_D=0.0, P_m=10.0, anti_windup="clamp"))
    assert c.pid(-0.1, 0.0, True, cs, const) == 10.0
    assert cs[c.CS_I] == pytest.approx(30.0 - 0.2)
    # above P_m with a positive error: held, and the output is the held I's
    cs[c.CS_I] = 30.0
    assert c.pid(0.1, 0.0, True, cs, const) == 10.0 and cs[c.CS_I] == 30.0
    # within [0, P_m]: integrates
    cs[c.CS_I] = 1.0
    assert c.pid(0.1, 0.0, True, cs, const) == pytest.approx(5.0 + 1.2)
    assert cs[c.CS_I] == pytest.approx(1.2)
    # exactly at P_m: not beyond it, integrates
    cs[c.CS_I] = 5.0 - 0.2
    assert c.pid(0.1, 0.0, True, cs, const) == pytest.approx(10.0) and cs[c.CS_I] == \
        pytest.approx(5.0)
    # below zero with a positive error: integrates up
    cs[c.CS_I] = -20.0
    assert c.pid(0.1, 0.0, True, cs, const) == 0.0 and cs[c.CS_I] == pytest.approx(-19.8)


def test_back_calculation_by_hand():
    const = c.pid_setup(_p(K_p=50.0, K_I=2000.0, K_D=0.0, P_m=10.0,
                           anti_windup="back_calculation", K_aw=100.0, I_max=40.0))
    cs = np.zeros(c.N_CS)
    cs[c.CS_I] = 20.0
    # I' = 20 + 0.2 = 20.2, u = 5 + 20.2 = 25.2 -> P_cmd 10; I = 20.2 + 100 (10 - 25.2) 1e-3
    assert c.pid(0.1, 0.0, True, cs, const) == 10.0
    assert cs[c.CS_I] == pytest.approx(20.2 - 1.52)
    cs[c.CS_I] = -20.0  # below zero: the correction raises I
    assert c.pid(0.1, 0.0, True, cs, const) == 0.0
    assert cs[c.CS_I] == pytest.approx(-19.8 + 100.0 * (0.0 - (5.0 - 19.8)) * 1e-3)
    cs[c.CS_I] = 39.9  # the correction's result kept within [I_min, I_max]
    c.pid(5.0, 0.0, True, cs, c.pid_setup(_p(K_p=0.0, K_I=2000.0, K_D=0.0, P_m=1e3,
                                             anti_windup="back_calculation", K_aw=0.0,
                                             I_max=40.0)))
    assert cs[c.CS_I] == 40.0


def test_slip_target_constants_and_shapes():
    const = c.target_setup(_p(sigma_m=0.2, b=10.0, b_scale=3.0, t_brake=0.5, dt_ctrl=1e-3,
                              target_shape="ramp"))
    assert const == (0.2, 1.0, 1.0, 30.0, 1e-3, 500.0)
    assert c.target_setup(_p(sigma_m=0.2))[1:3] == (0.0, 0.0)
    # the ramp: 0.25 b_eff tau of the way, 4 / b_eff = 0.1333 s to sigma_m
    assert c.slip_target(499, const) == 0.0
    assert c.slip_target(500, const) == 0.0
    assert c.slip_target(560, const) == pytest.approx(0.2 * 0.25 * 30.0 * 0.06)
    assert c.slip_target(633, const) == pytest.approx(0.2 * 0.9975)  # 0.25 x 30 x 0.133
    assert c.slip_target(634, const) == 0.2  # capped at sigma_m
    assert c.slip_target(700, const) == 0.2
    fo = c.target_setup(_p(sigma_m=0.2, b=10.0, b_scale=3.0, t_brake=0.5, dt_ctrl=1e-3))
    assert fo[2] == 0.0
    assert c.slip_target(520, fo) == pytest.approx(0.2 * (1 - math.exp(-30.0 * 0.02)),
                                                   rel=1e-12)
    step = c.target_setup(_p(sigma_m=0.2, t_brake=0.5, dt_ctrl=1e-3, target_shape="ramp"))
    assert c.slip_target(10, step) == 0.2 and c.slip_target(900, step) == 0.2


def test_measured_slip_and_the_lag_gain():
    assert c.measured_slip(0.3, 20.0, 50.0, 0.3, True) == pytest.approx((20 - 15) / 20)
    assert c.measured_slip(0.3, 0.2, 0.1, 0.3, True) == pytest.approx((0.2 - 0.03) / V_EPS)
    assert c.measured_slip(0.3, V_EPS, 0.0, 0.3, True) == pytest.approx(1.0)
    assert c._lag_alpha(1e-3, 0.0) == 1.0 and c._lag_alpha(1e-3, -1.0) == 1.0
    assert c._lag_alpha(1e-3, 0.01) == pytest.approx(1 - math.exp(-0.1), rel=1e-14)


def _actuate(inputs, **kw):
    const = c.actuator_setup(_p(**kw))
    cs = np.zeros(c.N_CS)
    buf = np.zeros(max(int(const[0]), 1))
    return np.array([c.actuator(u, k, cs, buf, const) for k, u in enumerate(inputs)]), const


def test_actuator_constants_delay_and_one_sided_rate_limits():
    _, const = _actuate([], delay=3e-3, rate_up=500.0, tau_valve=0.02)
    assert const[:6] == (3.0, 0.5, math.inf, 1.0, 1.0, 0.0)
    assert const[6] == pytest.approx(1 - math.exp(-0.05))
    _, const = _actuate([], lag="torque")
    assert const[3:5] == (0.0, 0.0)
    _, const = _actuate([], valve="second_order", omega_valve=100.0, zeta_valve=0.7)
    assert const[5] == 1.0 and const[7] != 0.0
    # a 2-period delay: the command of period k acts at k + 2
    out, _ = _actuate([1.0, 2.0, 3.0, 4.0, 5.0], tau_valve=0.0, delay=2e-3)
    np.testing.assert_array_equal(out, [0.0, 0.0, 1.0, 2.0, 3.0])
    # the rise limited alone (0.5 MPa per period), the fall not
    out, _ = _actuate([2.0, 2.0, 2.0, 2.0, 0.0, 0.0], tau_valve=0.0, rate_up=500.0)
    np.testing.assert_allclose(out, [0.5, 1.0, 1.5, 2.0, 0.0, 0.0])
    out, _ = _actuate([2.0, 2.0, 0.0, 0.0, 0.0], tau_valve=0.0, rate_down=700.0)
    np.testing.assert_allclose(out, [2.0, 2.0, 1.3, 0.6, 0.0])
    # a first-order valve after the rate limit
    out, _ = _actuate([1.0, 1.0, 1.0], tau_valve=0.01, rate_up=500.0)
    a = 1 - math.exp(-0.1)
    np.testing.assert_allclose(out, [a * 0.5, a * 0.5 + a * (1.0 - a * 0.5),
                                     out[1] + a * (1.0 - out[1])], rtol=1e-12)


def test_second_order_valve_holds_both_states():
    # the valve's state space step by step, from its own coefficients (exact for the held input)
    _, const = _actuate([], valve="second_order", omega_valve=80.0, zeta_valve=0.4)
    a00, a01, a10, a11, b0, b1 = const[7:]
    P, dP = 0.0, 0.0
    ref = []
    for _ in range(6):
        P, dP = a00 * P + a01 * dP + b0 * 2.0, a10 * P + a11 * dP + b1 * 2.0
        ref.append(P)
    out, _ = _actuate(np.full(6, 2.0), valve="second_order", omega_valve=80.0, zeta_valve=0.4)
    np.testing.assert_allclose(out, ref, rtol=1e-13)
    w, z, t = 80.0, 0.4, 6e-3
    wd = w * math.sqrt(1 - z * z)
    assert out[-1] == pytest.approx(2.0 * (1 - math.exp(-z * w * t) * (
        math.cos(wd * t) + z / math.sqrt(1 - z * z) * math.sin(wd * t))), rel=1e-10)


def test_brake_constants_and_the_lagged_play():
    P_0, P_x, P_m, M_sm = 0.5, 8.0, 10.5, 20000.0
    const = c.brake_setup(_p(P_0=P_0, P_x=P_x, P_m=P_m, M_sm=M_sm, tau_torque=0.01,
                             lag="both"))
    k1, k2 = M_sm / (P_m - P_0), M_sm / (P_x - P_0)
    assert const[:6] == (P_0, pytest.approx(k1), pytest.approx(k2), M_sm, 1.0, 1.0)
    assert const[6] == pytest.approx(1 - math.exp(-0.1))
    assert c.brake_setup(_p(brake_hysteresis="none"))[4] == 0.0
    assert c.brake_setup(_p(lag="pressure"))[5] == 0.0
    assert c.brake_setup(_p(lag="torque"))[5] == 1.0
    # the play and the torque lag together: M_12 by Eqs. 12-14, M_b its lagged follower
    cs = np.zeros(c.N_CS)
    a = const[6]
    mb = 0.0
    for P, m12 in ((5.5, k1 * 5.0), (4.0, min(k1 * 5.0, k2 * 3.5)), (0.2, 0.0), (12.0, M_sm)):
        mb += a * (m12 - mb)
        assert c.brake(P, cs, const) == pytest.approx(mb, rel=1e-12)
        assert cs[c.CS_M12] == pytest.approx(m12, rel=1e-12)


def test_pid_error_is_reference_minus_measurement_through_every_term():
    # sigma_ref 0.25, sigma 0.1: e = 0.15 (a sum would read 0.35); P and I by hand
    const = c.pid_setup(_p(K_p=40.0, K_I=1000.0, K_D=0.0, P_m=1e9))
    cs = np.zeros(c.N_CS)
    assert c.pid(0.25, 0.1, True, cs, const) == pytest.approx(40.0 * 0.15 + 1000.0 * 0.15e-3)
    assert cs[c.CS_I] == pytest.approx(0.15)
    # a measurement above the reference: a negative error, nothing commanded, I runs down
    assert c.pid(0.1, 0.25, False, cs, const) == 0.0
    assert cs[c.CS_I] == pytest.approx(0.0, abs=1e-15)


def test_clamp_held_output_by_hand_with_the_derivative():
    # e = 0.1 and I = 4.9: I' = 5.1 and u' = 5 + 5.1 + D > P_m = 10 with e > 0, so I is held
    # and the output is K_p e + I + D = 9.9 + D, inside [0, P_m]
    K_D, N_d, dt = 1e-3, 100.0, 1e-3
    const = c.pid_setup(_p(K_p=50.0, K_I=2000.0, K_D=K_D, N_d=N_d, P_m=10.0,
                           anti_windup="clamp"))
    cs = np.zeros(c.N_CS)
    cs[c.CS_I] = 4.9
    D = K_D * N_d * 0.1 / (1.0 + N_d * dt)  # the derivative's first step from rest at 0
    assert c.pid(0.1, 0.0, False, cs, const) == pytest.approx(5.0 + 4.9 + D, rel=1e-12)
    assert cs[c.CS_I] == 4.9 and cs[c.CS_D] == pytest.approx(D, rel=1e-12)
    # a negative error with u' in (0, 1): not saturated, so the integrator runs down
    cs = np.zeros(c.N_CS)
    cs[c.CS_I] = 5.7  # I' = 5.7 - 0.2 = 5.5, u' = -5 + 5.5 = 0.5
    assert c.pid(-0.1, 0.0, True, cs, const) == pytest.approx(0.5)
    assert cs[c.CS_I] == pytest.approx(5.5)


def test_a_one_period_delay_and_a_slow_first_order_target():
    # a delay of one period: the command of period k acts at k + 1
    out, const = _actuate([1.0, 2.0, 3.0], tau_valve=0.0, delay=1e-3)
    assert const[0] == 1.0
    np.testing.assert_array_equal(out, [0.0, 1.0, 2.0])
    # b below 1 rad/s is still a shaped target (b = 0.5: 1 - exp(-0.5 t))
    const = c.target_setup(_p(sigma_m=0.2, b=0.5, t_brake=0.5, dt_ctrl=1e-3))
    assert const[1] == 1.0 and const[3] == 0.5
    assert c.slip_target(400, const) == 0.0
    assert c.slip_target(2500, const) == pytest.approx(0.2 * (1 - math.exp(-1.0)), rel=1e-12)


def test_clamp_at_exactly_zero_output_integrates():
    # K_I e dt = 2000 x (-0.125) x 1e-3 = -0.25 exactly: I' = 0.25 - 0.25 = 0 and u = 0, not
    # below zero, so the integrator takes its new value
    assert 0.25 + 2000.0 * -0.125 * 1e-3 == 0.0
    const = c.pid_setup(_p(K_p=0.0, K_I=2000.0, K_D=0.0, P_m=10.0, anti_windup="clamp"))
    cs = np.zeros(c.N_CS)
    cs[c.CS_I] = 0.25
    assert c.pid(0.0, 0.125, True, cs, const) == 0.0
    assert cs[c.CS_I] == 0.0
