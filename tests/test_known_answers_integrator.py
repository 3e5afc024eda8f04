"""The integrator's steps (gearwalk.kernel.integrator) against independent computations: one RK4
step from the model's right-hand side by the textbook formula, one exponential step against
Cox and Matthews' ETDRK4 with its matrix functions from scipy's expm (not the module's scalar
weights), the period's substeps and the stick rule, the step rule by hand. A few steps
each, so that their mutants run quickly as Python (bench/mutation.py)."""

import numpy as np
import pytest
from scipy.linalg import expm

from gearwalk.definitions.parameters import INDEX, MAX_SUBSTEPS, pack
from gearwalk.kernel import model
from gearwalk.kernel.integrator import (
    INTEGRATOR_SETUP_FIELDS,
    advance,
    etd4_step,
    integrator_setup,
    rk4_step,
    substeps,
)
from gearwalk.sets import resolve

P = pack(resolve())
TAB = model.prepare(P)


def _state(v, slip):
    y = np.zeros(12)
    y[1], y[4], y[6] = 0.166, 0.137, v
    y[8], y[10] = 0.05, -0.01
    R_g, v_w = model.tyre_state(y, P)[2:4]
    y[9] = y[11] = v_w * (1.0 - slip) / R_g
    return y


def _work():
    return [np.zeros(12) for _ in range(5)]


def F(y, M_b):
    out = np.zeros(12)
    model.rhs(y, P, M_b, out, TAB)
    return out


def rank_one(y, M_b):
    ab = np.zeros(model.N_AB)
    model.rhs_linearised(y, P, M_b, np.zeros(12), TAB, ab)
    a, b = np.zeros(12), np.zeros(12)
    a[[6, 7, 8, 10, 11]] = ab[[model.AB_A6, model.AB_A7, model.AB_A8, model.AB_A10,
                              model.AB_A11]]
    b[[6, 8, 10, 11]] = ab[[model.AB_B6, model.AB_B8, model.AB_B10, model.AB_B11]]
    return np.outer(a, b)


def phis(Z, k):
    """``[e^Z, phi_1(Z), ..., phi_k(Z)]`` from one exponential of a block matrix (Sidje)."""
    n = len(Z)
    M = np.zeros((n * (k + 1), n * (k + 1)))
    M[:n, :n] = Z
    for j in range(k):
        M[n * j:n * (j + 1), n * (j + 1):n * (j + 2)] = np.eye(n)
    E = expm(M)
    return [E[:n, n * j:n * (j + 1)] for j in range(k + 1)]


def etdrk4(y, M_b, h):
    """Cox-Matthews ETDRK4 for y' = A d + N(d), d = y - y_n, A the slip mode's linearisation."""
    A = rank_one(y, M_b)
    N = lambda d: F(y + d, M_b) - A @ d  # noqa: E731
    E2, P1h = phis(0.5 * h * A, 1)
    _, p1, p2, p3 = phis(h * A, 3)
    w1, w23, w4 = p1 - 3 * p2 + 4 * p3, 2 * p2 - 4 * p3, 4 * p3 - p2
    Nn = N(np.zeros(12))
    a = 0.5 * h * P1h @ Nn
    Na = N(a)
    b = 0.5 * h * P1h @ Na
    Nb = N(b)
    c = E2 @ a + 0.5 * h * P1h @ (2 * Nb - Nn)
    Nc = N(c)
    return y + h * (w1 @ Nn + w23 @ (Na + Nb) + w4 @ Nc)


def rk4(y, M_b, h):
    k1 = F(y, M_b)
    k2 = F(y + 0.5 * h * k1, M_b)
    k3 = F(y + 0.5 * h * k2, M_b)
    k4 = F(y + h * k3, M_b)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_one_rk4_step_is_the_textbook_formula():
    for v, slip, M_b, h in ((60.0, 0.02, 3000.0, 2.5e-4), (20.0, 0.1, 8000.0, 1e-4)):
        y = _state(v, slip)
        got = y.copy()
        k1, k2, k3, k4, tmp = _work()
        rk4_step(got, P, M_b, h, k1, k2, k3, k4, tmp, TAB)
        np.testing.assert_allclose(got, rk4(y, M_b, h), rtol=1e-13, atol=1e-15)
        # first: k1 already holds dy/dt at y
        again = y.copy()
        k1 = F(y, M_b)
        rk4_step(again, P, M_b, h, k1, k2, k3, k4, tmp, TAB, True)
        np.testing.assert_array_equal(again, got)


@pytest.mark.parametrize("v, slip, M_b, h", [(60.0, 0.02, 3000.0, 1e-3),
                                             (3.114, 0.014, 5428.0, 1e-3),  # h mu ~ -15
                                             (8.0, 0.3, 9000.0, 5e-4)])
def test_one_exponential_step_is_cox_matthews_etdrk4(v, slip, M_b, h):
    y = _state(v, slip)
    got = y.copy()
    k1, k2, k3, k4, tmp = _work()
    ab = np.zeros(model.N_AB)
    etd4_step(got, P, M_b, h, k1, k2, k3, k4, tmp, TAB, ab)
    ref = etdrk4(y, M_b, h)
    np.testing.assert_allclose(got - y, ref - y, rtol=1e-8, atol=1e-13 * np.abs(ref).max())
    # first: k1 and the linearisation at y handed over
    again = y.copy()
    k1 = np.zeros(12)
    ab = np.zeros(model.N_AB)
    model.rhs_linearised(y, P, M_b, k1, TAB, ab)
    etd4_step(again, P, M_b, h, k1, k2, k3, k4, tmp, TAB, ab, True)
    np.testing.assert_array_equal(again, got)


def test_a_period_is_its_substeps_and_a_braked_wheel_sticks():
    y = _state(40.0, 0.05)
    h = 1e-3 / 4
    for etd in (True, False):
        ref = y.copy()
        for _ in range(4):
            ref = etdrk4(ref, 4000.0, h) if etd else rk4(ref, 4000.0, h)
        got = y.copy()
        k1, k2, k3, k4, tmp = _work()
        ab = np.zeros(model.N_AB)
        model.rhs_linearised(got, P, 4000.0, k1, TAB, ab)
        advance(got, P, 4000.0, 4, 1e-3, etd, k1, k2, k3, k4, tmp, TAB, ab)
        np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-12)
    # a tyre turning slowly, the hub behind it (the hub-tyre spring and the brake pull it
    # backwards within the period): held at zero
    y = _state(5.0, 0.999)
    y[9] = -100.0
    assert 0.0 < y[11] < 0.1
    for etd in (True, False):
        got = y.copy()
        k1, k2, k3, k4, tmp = _work()
        ab = np.zeros(model.N_AB)
        model.rhs_linearised(got, P, 2.0e5, k1, TAB, ab)
        advance(got, P, 2.0e5, 1, 1e-3, etd, k1, k2, k3, k4, tmp, TAB, ab)
        assert got[11] == 0.0
        free = y.copy()  # the same step without the rule turns it backwards
        k1 = F(free, 2.0e5)
        (etd4_step if etd else rk4_step)(free, P, 2.0e5, 1e-3, k1, k2, k3, k4, tmp, TAB,
                                         *((np.zeros(model.N_AB),) if etd else ()))
        assert free[11] < 0.0
    # a tyre already turning backwards is not reset; nor without the brake
    y[11] = -0.05
    got = y.copy()
    k1, k2, k3, k4, tmp = _work()
    ab = np.zeros(model.N_AB)
    model.rhs_linearised(got, P, 2.0e5, k1, TAB, ab)
    advance(got, P, 2.0e5, 1, 1e-3, True, k1, k2, k3, k4, tmp, TAB, ab)
    assert got[11] < 0.0


def test_the_setup_constants():
    c = integrator_setup(P)
    # a plain tuple (a namedtuple cost 2.6 % in the compiled loop) in the order of its fields
    assert type(c) is tuple and len(c) == len(INTEGRATOR_SETUP_FIELDS)
    assert INTEGRATOR_SETUP_FIELDS == ("etd", "factor", "fine_speed", "fine_low", "fine_slope",
                                       "fine_factor", "lock_slip", "lock_step", "dt", "dt_ctrl")
    slope0 = abs(P[INDEX["mu_D"]] * P[INDEX["mu_C"]] * P[INDEX["mu_B"]])
    assert c == (1.0, 20.0, 8.0, 0.0, pytest.approx(0.15 * slope0), 5.0, 0.5, 2.5e-4,
                 P[INDEX["dt"]], 1e-3)
    r = integrator_setup(pack(resolve({"integrator": "rk4", "slip_step_factor": 2.0})))
    assert r[:2] == (0.0, 2.0)


def test_the_step_rule_by_hand():
    F_z, R_g = 1.5e5, 0.35
    rate = model.slip_rate_bound(F_z, R_g, 20.0, P)
    # the constants: (etd, factor, fine_speed, fine_low, fine_slope, fine_factor, lock_slip,
    # lock_step, dt, dt_ctrl), factors chosen for steps of 0.3 ms (4 a period) and 0.45 ms
    # (fine band: 3)
    c = (1.0, 0.3e-3 * rate, 25.0, 5.0, 1e9, 0.45e-3 * rate, 0.5, 0.2e-3, 1e-3, 1e-3)

    def n(v_w=20.0, sigma=0.1, om=50.0, M_b=1000.0, const=c):
        return substeps(const, P, TAB, F_z, R_g, v_w, sigma, om, M_b)

    assert n() == 3  # v_w 20 in [5, 25], slope below 1e9: fine
    assert n(const=c[:2] + (20.0,) + c[3:]) == 3  # both ends of the band are in it
    assert n(const=c[:3] + (20.0,) + c[4:]) == 3
    assert n(const=c[:2] + (19.99,) + c[3:]) == 4  # v_w 20 above the band
    assert n(const=c[:3] + (20.01,) + c[4:]) == 4  # below the band's low end
    c_slope = c[:4] + (-1.0,) + c[5:]  # the friction slope above the band's: not fine
    assert n(const=c_slope) == 4
    c_rk4 = (0.0,) + c[1:]  # no fine band for RK4
    assert n(const=c_rk4) == 4
    # a skid towards lock: slip at or past lock_slip, or the tyre stuck, under braking
    assert n(sigma=0.5) == 5 and n(sigma=0.7) == 5 and n(om=0.0) == 5
    assert n(sigma=0.5, M_b=0.0) == 3 and n(om=0.0, M_b=0.0) == 3
    assert n(sigma=0.49) == 3
    # dt bounds the step: 0.25 ms gives exactly 4 (no fifth for a rounding)
    c_dt = c_rk4[:8] + (2.5e-4, 1e-3)
    c_dt = (0.0, 1e9) + c_dt[2:]
    assert n(const=c_dt) == 4
    # never fewer than one, never more than MAX_SUBSTEPS
    c_one = (0.0, 1e9, 0.0, 0.0, 0.0, 0.0, 2.0, 1.0, 1.0, 1e-3)
    assert n(const=c_one) == 1
    c_many = (0.0, 1e-12 * rate, 0.0, 0.0, 0.0, 0.0, 2.0, 1.0, 1.0, 1e-3)
    assert n(const=c_many) == MAX_SUBSTEPS
    # no positive rate bound: the step is dt
    assert substeps((0.0, 1e-12, 0.0, 0.0, 0.0, 0.0, 2.0, 1.0, 1e-4, 1e-3), P, TAB, -1e12,
                    R_g, 20.0, 0.1, 50.0, 1000.0) == 10


@pytest.mark.parametrize("v, slip, M_b, h", [(60.0, 0.02, 3000.0, 1e-3),
                                             (3.114, 0.014, 5428.0, 1e-3),
                                             (8.0, 0.3, 9000.0, 5e-4)])
def test_the_exponential_step_with_the_strut_walked_out(v, slip, M_b, h):
    # lambda = 0.03 rad: the friction now also drives the vertical and the stroke's speeds
    # (a[7] = sin(lambda) du, a[10] = -sin(lambda) / m_s) and reads the stroke's (b[10]);
    # at lambda = 0 these entries vanish and no step above could see them
    y = _state(v, slip)
    y[2] = 0.03
    A = rank_one(y, M_b)
    assert A[7, 6] != 0.0 and A[10, 6] != 0.0 and A[6, 10] != 0.0
    got = y.copy()
    k1, k2, k3, k4, tmp = _work()
    etd4_step(got, P, M_b, h, k1, k2, k3, k4, tmp, TAB, np.zeros(model.N_AB))
    ref = etdrk4(y, M_b, h)
    np.testing.assert_allclose(got - y, ref - y, rtol=1e-8, atol=1e-13 * np.abs(ref).max())


def test_the_stick_rule_at_its_edges():
    def period(y, M_b, etd):
        got = y.copy()
        k1, k2, k3, k4, tmp = _work()
        ab = np.zeros(model.N_AB)
        model.rhs_linearised(got, P, M_b, k1, TAB, ab)
        advance(got, P, M_b, 1, 1e-3, etd, k1, k2, k3, k4, tmp, TAB, ab)
        return got

    # a tyre already stuck (omega_t = 0), the hub behind it: held at zero under any brake
    # torque, however small; without the brake it turns backwards
    y = _state(5.0, 0.999)
    y[9], y[11] = -1000.0, 0.0
    for etd in (True, False):
        assert period(y, 2.0e5, etd)[11] == 0.0
        assert period(y, 0.5, etd)[11] == 0.0
        assert period(y, 0.0, etd)[11] < 0.0
    # a slow tyre that keeps turning forwards (below 1 rad/s) is left as it is
    y = _state(0.3, 0.1)
    assert 0.0 < y[11] < 1.0
    for etd in (True, False):
        assert 0.0 < period(y, 10.0, etd)[11] < 1.0


def test_the_step_rule_for_a_slow_mode_and_a_light_brake():
    R_g = 0.35
    # F_z where the rate bound is 0.5 /s (it is linear in F_z): a rate below 1 still bounds
    # the step, factor / rate = 0.25 ms, four steps a period
    r0, r1 = (model.slip_rate_bound(F, R_g, 20.0, P) for F in (0.0, 1.0e5))
    F_z = 1.0e5 * (0.5 - r0) / (r1 - r0)
    rate = model.slip_rate_bound(F_z, R_g, 20.0, P)
    assert rate == pytest.approx(0.5)
    c = (0.0, 0.25e-3 * rate, 0.0, 0.0, 0.0, 0.0, 0.5, 0.2e-3, 1e-3, 1e-3)
    assert substeps(c, P, TAB, F_z, R_g, 20.0, 0.1, 50.0, 1000.0) == 4
    # a skid towards lock under a brake torque below 1 N m still takes the lock step
    assert substeps(c, P, TAB, F_z, R_g, 20.0, 0.6, 50.0, 0.5) == 5
    assert substeps(c, P, TAB, F_z, R_g, 20.0, 0.6, 50.0, 0.0) == 4


def test_the_exponential_weights_are_capped_at_z_700():
    # beyond z = 700 (e^z near the largest double) the weights are those of z = 700, finite
    from gearwalk.kernel.integrator import etd_weights

    capped = etd_weights(700.0)
    assert all(np.isfinite(capped))
    assert etd_weights(705.0) == capped and etd_weights(1.0e4) == capped
    assert etd_weights(699.0) != capped


def test_the_fine_band_reads_the_friction_slope_beyond_the_table():
    # a slip outside the friction table (|sigma| > 2) takes the slope from the formula with the
    # run's parameters: past the peak it is below the band's limit, so the band's step
    F_z, R_g = 1.5e5, 0.35
    rate = model.slip_rate_bound(F_z, R_g, 20.0, P)
    slope0 = abs(P[INDEX["mu_D"]] * P[INDEX["mu_C"]] * P[INDEX["mu_B"]])
    c = (1.0, 0.3e-3 * rate, 25.0, 5.0, 0.15 * slope0, 0.45e-3 * rate, 9.0, 0.2e-3, 1e-3, 1e-3)
    assert model.mu_slope_interp(2.5, TAB, P) < 0.15 * slope0
    assert substeps(c, P, TAB, F_z, R_g, 20.0, 2.5, 50.0, 1000.0) == 3
    assert substeps(c, P, TAB, F_z, R_g, 20.0, 0.0, 50.0, 1000.0) == 4  # at the curve's foot
