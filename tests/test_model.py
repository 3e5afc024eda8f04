"""The equations of motion against an independent Euler-Lagrange derivation."""

import numpy as np
import pytest
import sympy as sp

from gearwalk.definitions.parameters import INDEX, RUNWAYS, pack
from gearwalk.kernel import model
from gearwalk.sets import resolve

RUNWAY_DCB = RUNWAYS
RUNWAY_SLOPE0 = {k: D * C * B for k, (D, C, B) in RUNWAYS.items()}


def _lagrange_residual(kappa):
    """Symbolic EL equations of Appendix A; returns a numeric residual function.

    Built from T (A.2), V (A.3), R (A.4), the virtual work (A.6) and the
    kinematics (A.7)-(A.12), written out here with sympy and independently of
    gearwalk.kernel.model (which is derived by hand in closed form).
    """
    t = sp.Symbol("t")
    names = ["x_f", "z_f", "lam", "th_w", "s", "th_t"]
    q = [sp.Function(n)(t) for n in names]
    xf, zf, lam, thw, s, tht = q
    (l0, l1, l2, M, m1, m2, mw, J1, J2, Jwl, Jw, Jt, ks, cs, kt, Rw, Rh, kl, cl, ktx, ctx,
     g, f, Mb) = sp.symbols("l0 l1 l2 M m1 m2 mw J1 J2 Jwl Jw Jt ks cs kt Rw Rh kl cl ktx "
                            "ctx g f Mb")
    a2 = l0 + l1 - s + l2 / 2
    aw = l0 + l1 - s + l2
    x1, z1 = xf - l0 * sp.sin(lam), zf + l0 * sp.cos(lam)
    x2, z2 = xf - a2 * sp.sin(lam), zf + a2 * sp.cos(lam)
    xw, zw = xf - aw * sp.sin(lam), zf + aw * sp.cos(lam)
    d = sp.diff
    extra = 1 if kappa == 2 else 0  # A.2 as printed adds m l^2 beside each J
    T = (M * (d(xf, t) ** 2 + d(zf, t) ** 2) / 2
         + m1 * (d(x1, t) ** 2 + d(z1, t) ** 2) / 2 + (J1 + extra * m1 * l0 ** 2) * d(lam, t) ** 2 / 2
         + m2 * (d(x2, t) ** 2 + d(z2, t) ** 2) / 2 + (J2 + extra * m2 * a2 ** 2) * d(lam, t) ** 2 / 2
         + mw * (d(xw, t) ** 2 + d(zw, t) ** 2) / 2 + (Jwl + extra * mw * aw ** 2) * d(lam, t) ** 2 / 2
         + Jw * d(thw, t) ** 2 / 2 + Jt * d(tht, t) ** 2 / 2)
    delta = zf - s * sp.cos(lam) + (l0 + l1 + l2) * (sp.cos(lam) - 1)
    V = (-M * g * zf - m1 * g * z1 - m2 * g * z2 - mw * g * zw + kl * lam ** 2 / 2 + ks * s ** 2 / 2
         + kt * delta ** 2 / 2 + ktx * Rh ** 2 * (thw - tht) ** 2 / 2)
    R = cl * d(lam, t) ** 2 / 2 + cs * d(s, t) ** 2 / 2 + ctx * Rh ** 2 * (d(thw, t) - d(tht, t)) ** 2 / 2
    Rg = Rw - delta
    L = T - V
    eqs = []
    for qi in q:
        # virtual work A.6: dA = f (-dx_w + R_g dth_t) - M_b dth_t
        Q = -f * sp.diff(xw, qi) + (f * Rg - Mb if qi is tht else 0)
        eqs.append(sp.diff(sp.diff(L, d(qi, t)), t) - sp.diff(L, qi) + sp.diff(R, d(qi, t)) - Q)
    # replace functions by plain symbols
    qs = sp.symbols("q0:6")
    vs = sp.symbols("v0:6")
    accs = sp.symbols("a0:6")
    rep = {}
    for i, qi in enumerate(q):
        rep[d(qi, t, 2)] = accs[i]
    for i, qi in enumerate(q):
        rep[d(qi, t)] = vs[i]
    for i, qi in enumerate(q):
        rep[qi] = qs[i]
    eqs = [e.subs(rep) for e in eqs]
    syms = [l0, l1, l2, M, m1, m2, mw, J1, J2, Jwl, Jw, Jt, ks, cs, kt, Rw, Rh, kl, cl, ktx, ctx,
            g, f, Mb]
    return sp.lambdify([qs, vs, accs, syms], eqs, "numpy")


@pytest.mark.parametrize("kinetic", ["paper", "consistent"])
def test_accelerations_satisfy_euler_lagrange(kinetic):
    params = resolve({"kinetic_energy": kinetic})
    p = pack(params)
    resid = _lagrange_residual(2 if kinetic == "paper" else 1)
    rng = np.random.default_rng(0)
    names = ["l0", "l1", "l2", "M", "m1", "m2", "m_w", "J1", "J2", "J_wl", "J_w", "J_t",
             "k_s", "c_s", "k_t", "R_w", "R_h", "k_lambda", "c_lambda", "k_tx", "c_tx", "g"]
    for _ in range(20):
        y = np.zeros(12)
        y[0] = rng.uniform(0, 300)
        y[2] = rng.uniform(-0.1, 0.1)
        y[3], y[5] = rng.uniform(0, 50, 2)
        y[4] = rng.uniform(0.0, 0.2)
        y[1] = y[4] + rng.uniform(0.01, 0.05)  # tyre in contact
        y[6] = rng.uniform(5, 77)
        y[7] = rng.uniform(-0.5, 0.5)
        y[8] = rng.uniform(-1, 1)
        y[9] = rng.uniform(10, 200)
        y[10] = rng.uniform(-0.5, 0.5)
        y[11] = rng.uniform(10, 200)  # turning: brake torque acts kinetically
        M_b = rng.uniform(0, 25000)
        out = np.empty(12)
        tab = model.prepare(p)
        model.derivatives(y, p, M_b, out, tab)
        delta, F_z, _, _, sigma = model.tyre_state(y, p)
        f = model.mu_interp(sigma, tab, p) * F_z
        assert delta > 0
        vals = [params[n] for n in names[:-1]] + [params["g"], f, M_b]
        r = np.array(resid(y[:6], y[6:], out[6:], vals), dtype=float)
        # scale: the largest force term in each equation is ~1e5 N
        assert np.all(np.abs(r) < 1e-6 * 1e5), r


def test_mu_curves_and_slope():
    for D, C, B in [(0.8, 1.5344, 14.0326), (0.4, 2.0192, 8.2098), (0.2, 2.0875, 7.201788)]:
        s = np.linspace(-1, 1, 2001)
        mu = np.array([model.mu(x, D, C, B) for x in s])
        assert abs(mu.max() - D) < 1e-3  # the peak of Eq. 11 is D
        h = 1e-6
        for x in (0.05, 0.15, 0.5):
            num = (model.mu(x + h, D, C, B) - model.mu(x - h, D, C, B)) / (2 * h)
            assert abs(num - model.dmu_dsigma(x, D, C, B)) < 1e-6
        assert model.dmu_dsigma(0.0, D, C, B) == pytest.approx(D * C * B)
        p = pack(resolve())
        p[INDEX["mu_D"]], p[INDEX["mu_C"]], p[INDEX["mu_B"]] = D, C, B
        tab = model.prepare(p)
        for x in np.linspace(-3, 3, 7919):  # the table is exact to 3e-8, and exact outside it
            assert abs(model.mu_interp(x, tab, p) - model.mu(x, D, C, B)) < 3e-8


def test_locked_wheel_does_not_spin_backwards():
    # a stuck tyre (omega_t = 0) rolling on at 30 m/s: friction drives it forward with T_o
    p = pack(resolve())
    w = model.prepare(p)
    y = np.zeros(12)
    y[1], y[4], y[6] = 0.17, 0.14, 30.0
    out = np.empty(12)
    T_o = model.rhs(y, p, 0.0, out, w)[7]
    assert 0.0 < T_o < 25000.0  # the precondition: the brake torque holds the tyre
    model.derivatives(y, p, 25000.0, out, w)
    assert out[11] == 0.0
    # a brake torque below T_o lets it spin up, by exactly (T_o - M_b) / J_t
    J_t = 1.0 / w[model.W_INV_JT]
    model.derivatives(y, p, 0.5 * T_o, out, w)
    assert out[11] == pytest.approx(0.5 * T_o / J_t, rel=1e-12)
    # a turning tyre feels the whole torque, held or not: omega_t' = (T_o - M_b) / J_t < 0
    y[11] = 1.0
    T_o1 = model.rhs(y, p, 0.0, out, w)[7]
    model.derivatives(y, p, 25000.0, out, w)
    assert out[11] == pytest.approx((T_o1 - 25000.0) / J_t, rel=1e-12) and out[11] < 0
    assert p[INDEX["M_sm"]] > 0


def _jacobian(y, p, M_b, tab, cols):
    out = {}
    for j in cols:
        h = 1e-6 * max(1.0, abs(y[j]))
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        op, om = np.empty(12), np.empty(12)
        model.derivatives(yp, p, M_b, op, tab)
        model.derivatives(ym, p, M_b, om, tab)
        out[j] = (op - om) / (2 * h)
    return out


def test_slip_mode_linearisation_is_the_friction_part_of_the_jacobian():
    # rhs_linearised() writes the stiff slip mode's rank-one linearisation a b^T that the
    # exponential integrator treats exactly: a = dy'/df, b = df/dy. F(y) = G(y) + a(y) f(y)
    # with a depending on positions only, so for the velocity columns (x_f', lambda', s',
    # omega_t) the Jacobian minus the frictionless one is exactly a * b_j; and below the
    # friction peak mu = b . a is the Jacobian's stiffest eigenvalue (the tyre's rate and the
    # wheel centre's share)
    rng = np.random.default_rng(5)
    idx_a = {6: model.AB_A6, 7: model.AB_A7, 8: model.AB_A8, 10: model.AB_A10,
             11: model.AB_A11}
    idx_b = {6: model.AB_B6, 8: model.AB_B8, 10: model.AB_B10, 11: model.AB_B11}
    n_eig = 0
    for runway in ("dry", "wet", "icy"):
        p = pack(resolve({"runway": runway}))
        p0 = pack(resolve({"runway": "frictionless"}))
        tab, tab0 = model.prepare(p), model.prepare(p0)
        for _ in range(20):
            y = np.zeros(12)
            y[2] = rng.uniform(-0.05, 0.1)
            y[4] = rng.uniform(0.0, 0.2)
            c, L = np.cos(y[2]), 0.68 + 0.33 + 0.67
            y[1] = y[4] * c - L * (c - 1.0) + rng.uniform(0.01, 0.04)  # tyre in contact
            y[6] = rng.uniform(1.0, 77.0) if rng.random() < 0.5 else rng.uniform(1.0, 8.0)
            y[8] = rng.uniform(-0.5, 0.5)
            y[10] = rng.uniform(-0.3, 0.3)
            y[9] = y[11] = rng.uniform(0.5, 1.0) * y[6] / 0.36
            if rng.random() < 0.5:  # a slip on the steep side of the curve
                R_g, v_w = model.tyre_state(y, p)[2:4]
                y[9] = y[11] = v_w * (1.0 - rng.uniform(-0.01, 0.03)) / R_g
            ab = np.empty(model.N_AB)
            mu = model.rhs_linearised(y, p, 10000.0, np.empty(12), tab, ab)[0]
            a = np.zeros(12)
            for i, k in idx_a.items():
                a[i] = ab[k]
            assert a[11] > 0.0  # a turning tyre: friction spins it up
            J = _jacobian(y, p, 10000.0, tab, idx_b)
            J0 = _jacobian(y, p0, 10000.0, tab0, idx_b)
            # b takes dmu/dsigma from the table's linear interpolation of the nodes' exact
            # slopes, which differs from the derivative of its cubic Hermite mu by up to
            # 1e-3 of the curve's largest slope (measured 6e-4): the tolerance is that
            sigma = model.tyre_state(y, p)[4]
            local = abs(model.mu_slope_interp(sigma, tab, p))
            slack = 2e-3 * RUNWAY_SLOPE0[runway] / max(local, 1e-6 * RUNWAY_SLOPE0[runway])
            for j, k in idx_b.items():
                np.testing.assert_allclose(J[j] - J0[j], a * ab[k], rtol=0,
                                           atol=slack * np.abs(a * ab[k]).max() + 1e-9)
            assert mu == pytest.approx(sum(a[i] * ab[k] for i, k in idx_b.items()), rel=1e-12)
            if (model.dmu_dsigma(sigma, *RUNWAY_DCB[runway]) > 0.5 * RUNWAY_SLOPE0[runway]
                    and mu < -3000.0):  # stiff: well apart from the strut and hub modes
                full = np.zeros((12, 12))
                Jall = _jacobian(y, p, 10000.0, tab, range(12))
                for j in range(12):
                    full[:, j] = Jall[j]
                lam = min(np.linalg.eigvals(full).real)
                assert mu == pytest.approx(lam, rel=0.02)  # the stiffest mode is the slip's
                assert mu < 1.03 * (J[11][11] - J0[11][11])  # and beyond the tyre's share
                n_eig += 1
    assert n_eig >= 10


def test_slip_mode_of_a_stuck_tyre_held_by_the_brake_does_not_turn_it():
    p = pack(resolve())
    tab = model.prepare(p)
    y = np.zeros(12)
    y[1], y[4], y[6] = 0.17, 0.14, 30.0  # tyre at rest, friction torque below the brake's
    ab = np.empty(model.N_AB)
    out = np.empty(12)
    model.rhs_linearised(y, p, 25000.0, out, tab, ab)
    assert out[11] == 0.0 and ab[model.AB_A11] == 0.0
    model.rhs_linearised(y, p, 0.0, out, tab, ab)  # no brake: the friction turns it
    assert out[11] > 0.0 and ab[model.AB_A11] > 0.0


def test_period_start_evaluation_equals_the_braked_derivatives():
    # the integrator evaluates rhs() at a period's start before the controller has set M_b
    # (M_b = 0), then completes the last entry with spin_acceleration(); that must equal a
    # fresh evaluation under M_b exactly (the first stage of the period's first step),
    # turning, stuck (omega_t = 0) and reversed, and the returned tyre quantities must be
    # tyre_state()'s
    rng = np.random.default_rng(11)
    for runway in ("dry", "icy"):
        p = pack(resolve({"runway": runway}))
        tab = model.prepare(p)
        for om_t in (0.0, -3.0, 50.0, 150.0):
            for _ in range(10):
                y = np.zeros(12)
                y[1] = rng.uniform(0.0, 0.08)
                y[2] = rng.uniform(-0.1, 0.1)
                y[4] = rng.uniform(0.0, 0.3)
                y[6] = rng.uniform(0.3, 77.0)
                y[8] = rng.uniform(-1.0, 1.0)
                y[9] = rng.uniform(0.0, 200.0)
                y[11] = om_t
                M_b = rng.uniform(0.0, 30000.0)
                k1, ref = np.empty(12), np.empty(12)
                ab, ab_ref = np.empty(model.N_AB), np.empty(model.N_AB)
                L, delta, F_z, R_g, v_w, sigma, f, T_o = model.rhs_linearised(
                    y, p, 0.0, k1, tab, ab)
                model.apply_brake(k1, ab, T_o, y[11], M_b, tab, True)  # as the kernel does
                model.rhs_linearised(y, p, M_b, ref, tab, ab_ref)
                assert np.array_equal(k1, ref) and np.array_equal(ab, ab_ref)
                plain = np.empty(12)  # the stages' evaluation: the same without the mode
                assert model.rhs(y, p, M_b, plain, tab) == (0.0, delta, F_z, R_g, v_w, sigma,
                                                            f, T_o)
                assert np.array_equal(plain, ref)
                assert (delta, F_z, R_g, v_w, sigma) == model.tyre_state(y, p)
                assert f == model.mu_interp(sigma, tab, p) * F_z
