"""The integrators (gearwalk.kernel.integrator): weights, order, the stiff slip mode, invariants, and
agreement with a converged reference off the published designs (issue 19)."""

import importlib.util
from pathlib import Path

import mpmath
import numpy as np
import pytest
import yaml

import gearwalk as gw
from gearwalk.app.config import study_model
from gearwalk.definitions.parameters import INDEX, pack
from gearwalk.kernel import model
from gearwalk.kernel.integrator import advance, etd_weights, integrator_setup, phi, substeps
from gearwalk.sets import resolve

ROOT = Path(__file__).resolve().parents[1]
MODEL = study_model(yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["model"])
REFERENCE = {"integrator": "rk4", "dt": 2.5e-4, "slip_step_factor": 0.625}


def _bench_accuracy():
    spec = importlib.util.spec_from_file_location("bench_accuracy",
                                                  ROOT / "bench" / "bench_accuracy.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _phi_exact(z, k):
    """phi_k(z) in mpmath's precision: (e^z - sum_{j<k} z^j/j!) / z^k, 1/k! at 0."""
    z = mpmath.mpf(z)
    if z == 0:
        return 1 / mpmath.factorial(k)
    return (mpmath.exp(z) - sum(z ** j / mpmath.factorial(j) for j in range(k))) / z ** k


def test_phi_functions_match_mpmath_to_1e_14():
    # phi_k(z) = sum_j z^j / (j + k)!, against 60-digit sums, on both branches (Taylor for
    # |z| < 0.5, the recurrence beyond) and at the switch
    mpmath.mp.dps = 90
    zs = np.concatenate([-np.logspace(-9, 3, 120), np.logspace(-9, 2.5, 80),
                         [0.0, 0.4999999, 0.5, -0.5, -0.5000001, 1.0, -1.0]])
    worst = 0.0
    for z in zs:
        got = phi(z)
        for k in range(1, 5):
            ref = float(_phi_exact(z, k))
            worst = max(worst, abs(got[k - 1] - ref) / abs(ref))
    assert worst < 5e-14  # measured 2e-14


def test_etd_weights_are_the_etdrk4_coefficients():
    # (q1, q2) = phi_1, phi_2 at z/2; c1, c23, c4 = (w(z) - w(0))/z of ETDRK4's w_1 = phi_1 -
    # 3 phi_2 + 4 phi_3, w_23 = 2 phi_2 - 4 phi_3, w_4 = 4 phi_3 - phi_2, computed here in
    # 60 digits from their definitions
    mpmath.mp.dps = 90
    ph = _phi_exact

    for z in (-300.0, -20.0, -2.7, -0.6, -0.3, -1e-4, 0.0, 1e-4, 0.3, 2.0, 30.0):
        zm = mpmath.mpf(z)
        w1 = ph(zm, 1) - 3 * ph(zm, 2) + 4 * ph(zm, 3)
        w23 = 2 * ph(zm, 2) - 4 * ph(zm, 3)
        w4 = 4 * ph(zm, 3) - ph(zm, 2)
        if z == 0.0:
            c_ref = (ph(zm, 2) - 3 * ph(zm, 3) + 4 * ph(zm, 4), 2 * ph(zm, 3) - 4 * ph(zm, 4),
                     4 * ph(zm, 4) - ph(zm, 3))
        else:
            c_ref = ((w1 - mpmath.mpf(1) / 6) / zm, (w23 - mpmath.mpf(1) / 3) / zm,
                     (w4 - mpmath.mpf(1) / 6) / zm)
        ref = (ph(zm / 2, 1), ph(zm / 2, 2)) + c_ref
        scale = float(ph(zm, 2))  # the c's are differences of terms of this size
        for got, want in zip(etd_weights(z), ref):
            assert got == pytest.approx(float(want), rel=1e-12, abs=1e-14 * scale)


def _period_error(y0, p, M_b, n, integrator):
    """Error of one controller period in n steps against a 4000-step RK4 reference."""
    def run(steps, etd):
        tab = model.prepare(p)
        y = y0.copy()
        k1, k2, k3, k4, tmp = (np.zeros(12) for _ in range(5))
        ab = np.zeros(model.N_AB)
        model.rhs_linearised(y, p, M_b, k1, tab, ab)
        advance(y, p, M_b, steps, 1e-3, etd, k1, k2, k3, k4, tmp, tab, ab)
        return y
    ref = run(4000, False)
    return np.abs(run(n, integrator == "etd4") - ref)


def _state(v, slip, p):
    y = np.zeros(12)
    y[1], y[4], y[6] = 0.166, 0.137, v
    y[8], y[10] = 0.05, -0.01
    R_g, v_w = model.tyre_state(y, p)[2:4]
    y[9] = y[11] = v_w * (1.0 - slip) / R_g
    return y


@pytest.mark.parametrize("integrator", ["etd4", "rk4"])
@pytest.mark.parametrize("v, slip", [(77.0, 0.02), (60.0, 0.01), (30.0, 0.02)])
def test_convergence_order_is_four_on_a_non_stiff_state(integrator, v, slip):
    # where the slip mode is not stiff (h mu between -0.2 and -1 at 1 ms) both integrators
    # converge at fourth order: halving the step divides the error of the velocities by ~16
    # (measured 13.8-16.0 for etd4 from 2 steps a period; rk4 from 4 steps: 17-23, its error
    # constant 20-100 times etd4's)
    p = pack(resolve())
    y0 = _state(v, slip, p)
    ns = (2, 4, 8) if integrator == "etd4" else (4, 8, 16)
    errs = [np.linalg.norm(_period_error(y0, p, 3000.0, n, integrator)[6:]) for n in ns]
    for e_coarse, e_fine in zip(errs, errs[1:]):
        assert 12.0 < e_coarse / e_fine < 25.0, errs


def test_exponential_step_is_accurate_where_the_slip_mode_is_stiff():
    # at 3.1 m/s, slip 0.014 (a steady braked state of issue 19's b = 0.001 run) h mu is
    # about -15 at 1 ms: one etd4 step's tyre-speed error is 1e-7 rad/s (measured; the
    # tyre-only exponential of the previous integrator: 2e-2 from a nearby state, which
    # drifted the slip by 15 %), while the classical RK4 at that step is beyond its stability
    # limit (0.25 rad/s in one step, 1.2 in two half steps)
    p = pack(resolve({"b": 0.001}))
    y0 = _state(3.114, 0.014, p)
    mu = model.rhs_linearised(y0, p, 5428.0, np.zeros(12), model.prepare(p),
                              np.zeros(model.N_AB))[0]
    assert -20000.0 < mu * 1e-3 * 1e3 < -10000.0  # h mu at 1 ms, in the stiff regime
    assert _period_error(y0, p, 5428.0, 1, "etd4")[11] < 1e-5
    assert _period_error(y0, p, 5428.0, 1, "rk4")[11] > 0.1


def _energy_trace(overrides, om_factor, M_b, periods):
    """Total mechanical energy after every controller period with the brake torque held."""
    p = pack(resolve(overrides))
    tab = model.prepare(p)
    c = integrator_setup(p)
    y = np.zeros(12)
    y[6], y[7] = overrides["v_0"], 0.5
    y[9] = y[11] = om_factor * y[6] / 0.36
    k1, k2, k3, k4, tmp = (np.zeros(12) for _ in range(5))
    ab = np.zeros(model.N_AB)
    E = [model.energy(y, p)]
    v = [y[6]]
    for _ in range(periods):
        _, delta, F_z, R_g, v_w, sigma, f, T_o = model.rhs_linearised(y, p, 0.0, k1, tab, ab)
        model.apply_brake(k1, ab, T_o, y[11], M_b, tab, True)
        n = substeps(c, p, tab, F_z, R_g, v_w, sigma, y[11], M_b)
        advance(y, p, M_b, n, p[INDEX["dt_ctrl"]], True, k1, k2, k3, k4, tmp, tab, ab)
        E.append(model.energy(y, p))
        v.append(y[6])
        if y[6] < 0.6:
            break
    return np.array(E), np.array(v)


@pytest.mark.parametrize("runway", ["dry", "wet", "icy"])
def test_energy_never_grows_at_low_speed(runway):
    # issue 19's invariant: friction, the dampers and the brake only dissipate, so the total
    # mechanical energy T + V (the fuselage's and wheel's kinetic energy with the strut's,
    # tyre's and hub-tyre spring's stored energy) cannot grow, period after period. Low-speed
    # touchdowns with the wheel at rest (slip 1, spun up across the friction peak), rolling,
    # or spinning too fast (slip -0.3: the tyre drives the aircraft, at the tyre's expense),
    # with the brake off and on. The previous integrator gained up to 0.35 J per period here
    # (and on dry at 1.5 m/s lost 12 % of the speed with the brake off).
    for v0 in (1.5, 3.0, 6.0):
        for om in (0.0, 1.0, 1.3):
            for M_b in (0.0, 8000.0):
                E, v = _energy_trace({"v_0": v0, "runway": runway, "v_stop": 0.5}, om, M_b,
                                     2000)
                assert np.max(np.diff(E)) <= 1e-6, (v0, om, M_b)
                if M_b == 0.0:  # brake off: the speed hardly changes (rolling, no drag)
                    assert abs(v[-1] / v0 - 1.0) < 0.01, (v0, om)


def test_issue_19_reproducers_stop_where_the_reference_stops():
    # the three runs of issue 19 that etd4 ran to t_max (the brake released and the aircraft
    # crept on, then sped up); each now stops within 0.4 % of the converged reference
    # the study model of issue 19's day (the previous identified form)
    study = {"controller_start": "touchdown", "sigma_m": 0.15, "P_m": 10.5, "I_min": -20.0,
             "I_max": 100.7, "b_scale": 0.03097}
    cases = [
        dict(J1=10.0, J2=2.0, J_wl=4.2, P_m=12.0, M_sm=25100.0, sigma_m=0.15, N_d=100.0,
             tau_valve=0.0, t_max=120.0),
        dict(b=0.001),
        {**study, **dict(K_p=344.4, K_I=2175.7, K_D=1.016, N_d=2193.0, tau_valve=0.0646,
                         b=277.7, runway="icy", sink_speed=0.526, t_max=120.0)},
    ]
    got = gw.simulate_batch(cases, model=None)  # over the package base, as in the issue
    ref = gw.simulate_batch([{**c, **REFERENCE} for c in cases], model=None)
    assert list(got["status"]) == ["ok"] * 3 == list(ref["status"])
    np.testing.assert_allclose(got["x_f"], ref["x_f"], rtol=4e-3)
    np.testing.assert_allclose(got["lambda_max"], ref["lambda_max"], rtol=1e-3)


def test_random_parameter_sets_agree_with_a_converged_reference():
    # 30 seeded points of the randomised accuracy benchmark (bench/bench_accuracy.py): over
    # the DOE, NSGA-II, robust and identification ranges, every runway and sink speed. Every
    # status equals the reference's; x_f and lambda_max within 1 % wherever the reference is
    # not sensitive (moves by > 1 % under v_0 +- 1e-6 or 1e-5 m/s or its own refinement), and
    # where it is sensitive but not chaotic within 1 % of the range its family spans (six runs
    # do not span a chaotic point's range: there the status is checked only)
    ba = _bench_accuracy()
    points = ba.draw_points(30, seed=23)
    ref, family, chaotic, sensitive = ba.references(points)
    runs = ba.run(points, {})
    status_ok, e_x, e_l = ba.errors(ref, runs)
    assert status_ok.all(), [i for i in range(30) if not status_ok[i]]
    keep = ~sensitive
    assert keep.sum() >= 20
    assert np.max(e_x[keep]) < 0.01 and np.max(e_l[keep]) < 0.01, (
        np.max(e_x[keep]), np.max(e_l[keep]))
    for key in ("x_f", "lambda_max"):
        assert ba.outside_family(family, runs, key)[~chaotic].max() < 0.01, key
