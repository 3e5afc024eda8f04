"""The braking chain's stages (gearwalk.kernel.control), each on its own against a known answer."""

import math

import numpy as np
import pytest

from gearwalk.definitions.parameters import pack
from gearwalk.kernel import control as c
from gearwalk.sets import resolve


def _p(**kw):
    return pack(resolve(kw))


def test_slip_target_is_eq_20_and_its_readings():
    dt = 1e-3
    step = c.target_setup(_p(sigma_m=0.15))
    assert c.slip_target(0, step) == 0.15 and c.slip_target(5000, step) == 0.15
    shaped = c.target_setup(_p(sigma_m=0.15, b=64.0, b_scale=0.5))
    assert c.slip_target(999, shaped) == 0.0  # Eq. 20's first line: 0 before t_brake
    for k in (1000, 1010, 1100, 2500):
        t = k * dt - 1.0
        assert c.slip_target(k, shaped) == pytest.approx(0.15 * (1 - math.exp(-32.0 * t)),
                                                         rel=1e-12, abs=1e-15)
    ramp = c.target_setup(_p(sigma_m=0.1, b=40.0, target_shape="ramp"))
    # reaches sigma_m at 4 / (b_scale b) = 0.1 s after onset, linearly, then stays
    assert c.slip_target(1050, ramp) == pytest.approx(0.05, rel=1e-9)
    assert c.slip_target(1100, ramp) == pytest.approx(0.1) and c.slip_target(1500, ramp) == 0.1


def test_measured_slip_from_the_tyre_or_the_hub():
    assert c.measured_slip(0.12, 30.0, 70.0, 0.35, False) == 0.12
    assert c.measured_slip(0.12, 30.0, 70.0, 0.35, True) == pytest.approx(1 - 70 * 0.35 / 30)
    assert c.measured_slip(0.0, 0.1, 0.0, 0.35, True) == pytest.approx(0.1 / 0.5)  # guard


def _pid_run(errors, **kw):
    cs = np.zeros(c.N_CS)
    const = c.pid_setup(_p(**kw))
    out = [c.pid(e, 0.0, k == 0, cs, const) for k, e in enumerate(errors)]
    return np.array(out), cs


def test_pid_proportional_integral_and_clip():
    # pure P: K_p e, clipped to [0, P_m]
    out, _ = _pid_run([0.01, 0.05, -0.02, 0.2], K_p=100.0, K_I=0.0, K_D=0.0, P_m=12.0)
    np.testing.assert_allclose(out, [1.0, 5.0, 0.0, 12.0])
    # pure I: the running sum K_I e dt, held within [I_min, I_max]
    e = np.full(50, 0.1)
    out, cs = _pid_run(e, K_p=0.0, K_I=2000.0, K_D=0.0, P_m=12.0, I_max=6.0)
    np.testing.assert_allclose(out[:29], 0.2 * np.arange(1, 30))
    assert out[-1] == 6.0 and cs[c.CS_I] == 6.0
    out, cs = _pid_run(-e, K_p=0.0, K_I=2000.0, K_D=0.0, I_min=-3.0)
    assert cs[c.CS_I] == -3.0 and out.max() == 0.0


def test_pid_derivative_filter_step_response():
    # D = K_D N_d s/(s + N_d) of e by backward Euler, started at rest: for e stepping from
    # 0 to 1 at period 1, D_1 = K_D N_d / (1 + N_d dt), then D_k = D_{k-1} / (1 + N_d dt)
    K_D, N_d, dt = 2.0, 500.0, 1e-3
    e = np.r_[0.0, np.ones(9)]
    out, _ = _pid_run(e, K_p=0.0, K_I=0.0, K_D=K_D, N_d=N_d, P_m=1e6)
    ref = K_D * N_d / (1 + N_d * dt) * (1 + N_d * dt) ** -np.arange(9.0)
    np.testing.assert_allclose(out[1:], ref, rtol=1e-12)
    assert out[0] == 0.0  # no kick at the first period, whatever the error
    out, _ = _pid_run(np.ones(3), K_p=0.0, K_I=0.0, K_D=K_D, N_d=N_d)
    assert out[0] == 0.0


def test_pid_anti_windup():
    e = np.full(200, 0.1)
    # clamp: the integrator holds while the output is saturated in the error's direction
    _, cs = _pid_run(e, K_p=50.0, K_I=2000.0, K_D=0.0, P_m=10.5, anti_windup="clamp")
    assert cs[c.CS_I] == pytest.approx(10.5 - 5.0, abs=0.2 + 1e-9)
    # back-calculation: I settles where K_I e = K_aw (u - P_cmd), i.e. u - P_m = K_I e / K_aw,
    # with u = K_p e + (I + K_I e dt) formed before the back-calculated correction
    _, cs = _pid_run(np.full(5000, 0.1), K_p=50.0, K_I=2000.0, K_D=0.0, P_m=10.5,
                     anti_windup="back_calculation", K_aw=100.0)
    u = 5.0 + cs[c.CS_I] + 2000.0 * 0.1 * 1e-3
    assert u - 10.5 == pytest.approx(2000.0 * 0.1 / 100.0, rel=1e-6)


def _actuate(inputs, **kw):
    p = _p(**kw)
    const = c.actuator_setup(p)
    cs = np.zeros(c.N_CS)
    buf = np.zeros(max(int(const[0]), 1))
    return np.array([c.actuator(u, k, cs, buf, const) for k, u in enumerate(inputs)])


def test_actuator_first_and_second_order_valve_step_responses():
    dt, tau = 1e-3, 0.04
    k = np.arange(1, 301)
    out = _actuate(np.ones(300), tau_valve=tau)
    np.testing.assert_allclose(out, 1 - np.exp(-k * dt / tau), rtol=1e-12)
    assert np.array_equal(_actuate(np.ones(5), tau_valve=0.0), np.ones(5))
    # second order, exact for the held input: the analytic step response at the samples
    w, z = 100.0, 0.7
    out = _actuate(np.ones(300), valve="second_order", omega_valve=w, zeta_valve=z)
    wd = w * math.sqrt(1 - z * z)
    t = k * dt
    ref = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    np.testing.assert_allclose(out, ref, atol=1e-12)


def test_actuator_delay_and_rate_limit():
    u = np.r_[np.zeros(3), np.full(10, 5.0)]
    out = _actuate(u, tau_valve=0.0, delay=4e-3)
    np.testing.assert_array_equal(out, np.r_[np.zeros(7), np.full(6, 5.0)])
    out = _actuate(np.r_[np.full(10, 5.0), np.zeros(10)], tau_valve=0.0, rate_up=1000.0,
                   rate_down=2000.0)
    np.testing.assert_allclose(out[:6], [1, 2, 3, 4, 5, 5])  # 1 MPa per ms up
    np.testing.assert_allclose(out[10:14], [3, 1, 0, 0])  # 2 MPa per ms down


def test_torque_lag_passes_the_pressure_unfiltered_to_eq_12():
    out = _actuate(np.full(5, 7.0), tau_valve=0.05, lag="torque")
    assert np.array_equal(out, np.full(5, 7.0))
    out = _actuate(np.full(5, 7.0), tau_valve=0.05, lag="both")
    assert out[0] < 7.0


def _brake(pressures, **kw):
    const = c.brake_setup(_p(**kw))
    cs = np.zeros(c.N_CS)
    return np.array([c.brake(P, cs, const) for P in pressures])


def test_brake_play_hysteresis_of_eqs_12_to_14():
    P_0, P_x, P_m, M_sm = 1.0, 8.3, 10.5, 25100.0
    k1, k2 = M_sm / (P_m - P_0), M_sm / (P_x - P_0)
    P = [0.5, 3.0, 6.0, 5.0, 4.0, 2.0, 1.0, 3.0, 11.0]
    out = _brake(P, P_0=P_0, P_x=P_x, P_m=P_m, M_sm=M_sm)
    ref = [0.0, k1 * 2, k1 * 5, k1 * 5,  # rising line, then held in the play
           k2 * 3, k2 * 1, 0.0,  # falling line down to the dead band
           k1 * 2, M_sm]  # rising again, capped
    ref[3] = min(k1 * 5, k2 * 4)
    np.testing.assert_allclose(out, ref, rtol=1e-12)
    out = _brake(P, P_0=P_0, P_x=P_x, P_m=P_m, M_sm=M_sm, brake_hysteresis="none")
    np.testing.assert_allclose(out, np.minimum(k1 * np.maximum(np.array(P) - P_0, 0), M_sm))


def test_torque_lag_step_response_and_the_cascade():
    # lag: torque without play: M_b is the exact first-order response of Eq. 12's torque
    dt, tau_t, tau_v = 1e-3, 0.03, 0.05
    P_0, P_m, M_sm = 0.0, 10.5, 25100.0
    k1 = M_sm / (P_m - P_0)
    k = np.arange(1, 201)
    kw = dict(P_0=P_0, P_x=8.3, P_m=P_m, M_sm=M_sm, brake_hysteresis="none",
              tau_torque=tau_t)
    out = _brake(np.full(200, 5.0), lag="torque", **kw)
    np.testing.assert_allclose(out, k1 * 5.0 * (1 - np.exp(-k * dt / tau_t)), rtol=1e-12)
    # both lags in cascade (valve, then Eq. 12, then the torque lag): with a = e^{-dt/tau_v},
    # b = e^{-dt/tau_t}, the held-input recursions give m_k = 1 - b^k - (1 - b) a (a^k - b^k)
    # / (a - b) of the final torque
    a, b = math.exp(-dt / tau_v), math.exp(-dt / tau_t)
    pa = _p(tau_valve=tau_v, lag="both", **kw)
    ca, cb = c.actuator_setup(pa), c.brake_setup(pa)
    cs = np.zeros(c.N_CS)
    buf = np.zeros(1)
    got = np.array([c.brake(c.actuator(5.0, j, cs, buf, ca), cs, cb) for j in range(200)])
    ref = 1 - b ** k - (1 - b) * a * (a ** k - b ** k) / (a - b)
    np.testing.assert_allclose(got, k1 * 5.0 * ref, rtol=1e-10)


REORDER = r"""
import json, sys
import numpy as np
import gearwalk as gw
from gearwalk.definitions.parameters import PARAMETERS
runs = []
for over in ({"lag": "both", "anti_windup": "back_calculation", "K_aw": 5.0,
              "valve": "second_order", "target_shape": "ramp", "b": 40.0,
              "derivative": "measurement"},
             {"lag": "torque", "tau_torque": 0.04, "anti_windup": "clamp",
              "brake_hysteresis": "none", "controller_start": "touchdown",
              "slip_sensor": "hub", "integrator": "rk4"},
             {"lag": "pressure", "brake_hysteresis": "play"}):
    r = gw.simulate({**over, "t_max": 1.25}, model=None)
    runs.append([r.status, r.series.tobytes().hex()])
print(json.dumps({"choices": {k: list(s.choices) for k, s in PARAMETERS.items() if s.choices},
                  "runs": runs}))
"""


def test_reordering_an_options_choices_changes_no_run(tmp_path):
    # issue 35: the kernel read the options as positions in each `choices` tuple compared
    # with literals (aw == 2.0, lag read as 0/1/2), so reordering a tuple silently changed the
    # physics; now the packed codes and the constants the kernel compares with are both made
    # from the tuple. Two copies of the package, one with every choice tuple reversed, run in
    # pure Python (NUMBA_DISABLE_JIT: nothing to compile), must give the same series bit for
    # bit on settings that take every option's branches
    import os
    import re
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "src" / "gearwalk"
    out = {}
    for name, reverse in (("as_is", False), ("reversed", True)):
        dest = tmp_path / name / "gearwalk"
        shutil.copytree(src, dest, ignore=shutil.ignore_patterns("__pycache__"))
        if reverse:
            f = dest / "definitions" / "parameters.py"
            text = f.read_text()

            def flip(m):
                items = [s.strip() for s in m.group(1).split(",") if s.strip()]
                return f"choices=({', '.join(reversed(items))},)"
            new = re.sub(r"choices=\(((?:\s*\"[a-z_0-9]+\",?)+)\s*\)", flip, text)
            assert new != text
            f.write_text(new)
        env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": str(tmp_path / name),
               "GEARWALK_CACHE_DIR": str(tmp_path / "cache")}
        r = subprocess.run([sys.executable, "-c", REORDER], capture_output=True, text=True,
                           env=env, timeout=900, cwd=tmp_path)
        assert r.returncode == 0, r.stderr[-2000:]
        out[name] = __import__("json").loads(r.stdout.strip().splitlines()[-1])
    a, b = out["as_is"], out["reversed"]
    assert a["choices"]["lag"] == ["pressure", "torque", "both"]
    assert b["choices"]["lag"] == ["both", "torque", "pressure"]  # the copy was reordered
    assert all(st == "t_max" for st, _ in a["runs"]), [st for st, _ in a["runs"]]
    assert a["runs"] == b["runs"]
