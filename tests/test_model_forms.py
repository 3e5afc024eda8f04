"""The model-form options of the controller -> actuator -> brake chain, each on a known answer.

Every check reconstructs what the option must do from the recorded series of one run
(the closed loop makes the series themselves depend on the option, but the stage's own
input-output relation is exact within the run).
"""

import math

import numpy as np
import pytest

import gearwalk as gw
from gearwalk.definitions.parameters import ParameterError, second_order_valve
from gearwalk.sets import resolve

T_BRAKE = 1.0


def run(**over):
    r = gw.simulate({"t_max": 4.0, **over}, model=None)  # over the package base
    return r, r.to_frame()


def k_brake(r):
    return r.brake_index


def gated(df, r):
    """The command that reaches the actuator: P_cmd, 0 before t_brake."""
    P = df["P_cmd"].to_numpy().copy()
    P[:k_brake(r)] = 0.0
    return P


def test_defaults_are_the_first_study():
    p = resolve()
    assert (p["controller_start"], p["target_shape"], p["b_scale"], p["gain_scale"],
            p["derivative"], p["anti_windup"], p["I_min"], p["I_max"], p["delay"],
            p["rate_up"], p["rate_down"], p["valve"], p["brake_hysteresis"],
            p["slip_sensor"]) == ("brake", "first_order", 1.0, 1.0, "error", "none", None, None,
                                  0.0, None, None, "first_order", "play", "tyre")


def test_time_scale_one_reproduces_eq20_and_scales_the_pole():
    for scale in (1.0, 0.05):
        r, df = run(b=64.0, b_scale=scale)
        t = df["t"].to_numpy()
        on = t >= T_BRAKE
        expect = r.params["sigma_m"] * (1.0 - np.exp(-64.0 * scale * (t[on] - T_BRAKE)))
        assert np.allclose(df["sigma_ref"].to_numpy()[on], expect, rtol=0, atol=1e-15)
        assert (df["sigma_ref"].to_numpy()[~on] == 0).all()


def test_ramp_target_reaches_sigma_m_at_the_settling_time():
    r, df = run(b=20.0, b_scale=0.5, target_shape="ramp")
    t = df["t"].to_numpy()
    settle = 4.0 / (20.0 * 0.5)  # 0.4 s
    on = t >= T_BRAKE
    expect = r.params["sigma_m"] * np.minimum(1.0, (t[on] - T_BRAKE) / settle)
    assert np.allclose(df["sigma_ref"].to_numpy()[on], expect, atol=1e-15)


def test_touchdown_start_winds_the_integrator_up_with_the_output_gated():
    r, df = run(controller_start="touchdown", tau_valve=0.0)
    before = df[df["t"] < T_BRAKE - 1e-9]
    assert (before["P_b"] == 0).all() and (before["M_b"] == 0).all()
    # the target is sigma_m from t = 0 for a step; with the wheel rolling freely the
    # integrator has wound up and the command is saturated at brake onset
    assert (before["sigma_ref"] == r.params["sigma_m"]).all()
    assert df["P_cmd"].iloc[k_brake(r) - 1] == r.params["P_m"]
    # with Eq. 20 the target before t_brake is 0 (its first line)
    r2, df2 = run(controller_start="touchdown", b=64.0)
    assert (df2.loc[df2["t"] < T_BRAKE - 1e-9, "sigma_ref"] == 0).all()
    # from brake onset only (the default), nothing happens before t_brake
    r3, df3 = run()
    assert (df3.loc[df3["t"] < T_BRAKE - 1e-9, ["P_cmd", "sigma_ref"]] == 0).all().all()


def test_integrator_limits_bound_a_pure_integral_controller():
    # K_p = K_D = 0: the command is the integrator state, clipped to [0, P_m]
    r, df = run(K_p=0.0, K_D=0.0, I_min=-2.0, I_max=5.0, controller_start="touchdown")
    assert df["P_cmd"].max() == pytest.approx(5.0)
    assert (df["P_cmd"] <= 5.0 + 1e-12).all()
    with pytest.raises(ParameterError, match="I_min < I_max"):
        resolve({"I_min": 3.0, "I_max": 1.0})


def test_gain_scale_multiplies_the_first_command():
    for g in (1.0, 0.1):
        r, df = run(gain_scale=g, tau_valve=0.0)
        k = k_brake(r)
        p = r.params
        e = df["sigma_ref"].iloc[k] - df["sigma"].iloc[k]
        expect = min(max(g * (p["K_p"] * e + p["K_I"] * e * p["dt_ctrl"]), 0.0), p["P_m"])
        assert df["P_cmd"].iloc[k] == pytest.approx(expect, rel=1e-12)


@pytest.mark.parametrize("mode", ["error", "measurement"])
def test_derivative_filter_recursion(mode):
    # K_p = K_I = 0: the command is the filtered derivative of the error or of -sigma
    r, df = run(K_p=0.0, K_I=0.0, K_D=2.0, N_d=300.0, derivative=mode, b=30.0)
    p = r.params
    k = k_brake(r)
    sig = df["sigma"].to_numpy()
    x = (df["sigma_ref"].to_numpy() - sig) if mode == "error" else -sig
    D = 0.0
    P = np.zeros(len(df))
    for i in range(k, len(df)):
        D = (D + p["K_D"] * p["N_d"] * (x[i] - x[i - 1 if i > k else i])) / (1.0 + p["N_d"] * p["dt_ctrl"])
        P[i] = min(max(D, 0.0), p["P_m"])
    assert np.allclose(df["P_cmd"].to_numpy()[k:], P[k:], atol=1e-9)


def test_back_calculation_shortens_the_saturation_after_onset():
    def saturated(**o):
        r, df = run(controller_start="touchdown", **o)
        P = df["P_cmd"].to_numpy()[k_brake(r):]
        return int(np.argmax(P < r.params["P_m"]))  # periods until it first leaves P_m

    assert saturated(anti_windup="back_calculation", K_aw=200.0) < saturated()


def test_transport_delay_shifts_the_pressure_by_exactly_its_length():
    r, df = run(delay=0.025, tau_valve=0.0)
    n = 25
    P = gated(df, r)
    Pb = df["P_b"].to_numpy()
    assert np.array_equal(Pb[n:], P[:-n])
    assert (Pb[:n] == 0).all()
    with pytest.raises(ParameterError, match="whole number"):
        resolve({"delay": 0.0015})


def test_rate_limits_bound_the_pressure_slope():
    r, df = run(rate_up=200.0, rate_down=50.0, tau_valve=0.0)
    d = np.diff(df["P_b"].to_numpy()) / r.params["dt_ctrl"]
    assert d.max() <= 200.0 + 1e-6 and d.min() >= -50.0 - 1e-6
    assert d.max() > 199.0  # the limit is reached


def test_first_order_valve_is_the_exact_hold_discretisation():
    r, df = run(tau_valve=0.02)
    a = 1.0 - math.exp(-r.params["dt_ctrl"] / 0.02)
    P, Pb = gated(df, r), df["P_b"].to_numpy()
    expect = Pb[:-1] + a * (P[1:] - Pb[:-1])
    assert np.allclose(Pb[1:], expect, atol=1e-12)


def test_second_order_valve_matches_the_continuous_step_response():
    w, z, dt = 60.0, 0.5, 1.0e-3
    a00, a01, a10, a11, b0, b1 = second_order_valve(w, z, dt)
    x, v = 0.0, 0.0
    t = np.arange(1, 301) * dt
    wd = w * math.sqrt(1 - z * z)
    exact = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    got = []
    for _ in t:
        x, v = a00 * x + a01 * v + b0, a10 * x + a11 * v + b1
        got.append(x)
    assert np.allclose(got, exact, atol=1e-12)
    # and the simulation applies that map to the held command
    r, df = run(valve="second_order", omega_valve=w, zeta_valve=z)
    P, Pb = gated(df, r), df["P_b"].to_numpy()
    x, v, rec = 0.0, 0.0, []
    for u in P:
        x, v = a00 * x + a01 * v + b0 * u, a10 * x + a11 * v + b1 * u
        rec.append(x)
    assert np.allclose(Pb, rec, atol=1e-9)


def test_brake_without_hysteresis_is_the_rising_line():
    r, df = run(brake_hysteresis="none")
    p = r.params
    k1 = p["M_sm"] / (p["P_m"] - p["P_0"])
    expect = np.minimum(k1 * np.maximum(df["P_b"] - p["P_0"], 0.0), p["M_sm"])
    assert np.allclose(df["M_b"], expect, atol=1e-9)
    # the play hysteresis (default) holds the torque between the two lines
    r2, df2 = run()
    assert (np.abs(df2["M_b"] - np.minimum(k1 * np.maximum(df2["P_b"] - p["P_0"], 0), p["M_sm"]))
            > 1.0).any()


def test_hub_slip_sensor_feeds_the_controller():
    r, df = run(slip_sensor="hub", K_I=0.0, K_D=0.0, tau_valve=0.0)
    p = r.params
    k = k_brake(r)
    R_g = p["R_w"] - df["delta_t"].to_numpy()
    v = df["v_w"].to_numpy()
    sig_hub = (v - df["omega_w"].to_numpy() * R_g) / np.maximum(v, 0.5)
    expect = np.clip(p["K_p"] * (p["sigma_m"] - sig_hub), 0.0, p["P_m"])
    assert np.allclose(df["P_cmd"].to_numpy()[k:], expect[k:], atol=1e-9)
    # the tyre sensor (default) uses the tyre speed, which differs
    assert not np.allclose(df["sigma"].to_numpy()[k:], sig_hub[k:], atol=1e-6)
