"""The paper's optimiser, emulated (MATLAB's patternsearch, then fminsearch), on analytic
merits: the search's path against a one-point-at-a-time reading of MATLAB's algorithm, its
mesh scaling, budget and bounds, the merit's barrier and augmented Lagrangian, and
fminsearch's initial simplex and budget. No simulation: the merit's ``raw`` is replaced."""

import numpy as np
import pytest

from gearwalk.analysis.paper_search import (
    _Merit,
    fminsearch,
    mesh_scale,
    optimise_as_paper,
    patternsearch,
)


class Analytic(_Merit):
    """:class:`_Merit` with analytic objective ``f`` and constraints ``g`` (``g <= 0``
    feasible) in place of the simulations; records every point it evaluates."""

    def __init__(self, f, g, lo, hi, mode="barrier"):  # no Problem: nothing is simulated
        self.f, self.g = f, g
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.lam = np.zeros(len(g(self.lo)))
        self.rho = 10.0
        self.mode = mode
        self.stage = "test"
        self.evaluations = 0
        self.points = []

    def raw(self, X):
        X = np.atleast_2d(X)
        self.evaluations += len(X)
        self.points += [x.copy() for x in X]
        return np.array([self.f(x) for x in X]), np.array([self.g(x) for x in X])


def f_bowl(x):
    return (x[0] - 2.3) ** 2 + 3.0 * (x[1] + 0.7) ** 2 + 0.5 * x[0] * x[1]


def g_line(x):
    return np.array([x[0] + x[1] - 1.0])


def matlab_gps(merit, x0, scale, mesh=1.0, tol=1.0e-6, budget=10**9):
    """MATLAB's GPS positive basis 2N read literally: poll +e_1..+e_n, -e_1..-e_n in order,
    one point at a time, skip points outside the bounds, take the first improving point
    (opportunistic), expand 2 on success, contract 0.5 on failure; stop below the mesh
    tolerance or when the count of evaluations (the start included) reaches the budget."""
    n = len(x0)
    x = np.asarray(x0, dtype=float)
    F = float(merit(x[None, :])[0])
    evals = 1
    dirs = [np.eye(n)[i] for i in range(n)] + [-np.eye(n)[i] for i in range(n)]
    while mesh >= tol and evals < budget:
        success = False
        poll = [p for p in (x + mesh * scale * d for d in dirs) if merit.inside(p)]
        for k, p in enumerate(poll):
            fp = float(merit(p[None, :])[0])
            evals += 1
            if fp < F - 1.0e-12:
                x, F, success = p, fp, True
                break
            if evals >= budget and k < len(poll) - 1:  # stopped within the poll
                return x, F, mesh, evals
        mesh *= 2.0 if success else 0.5
    return x, F, mesh, evals


def test_mesh_scale_is_matlabs_per_variable_power_of_two():
    scale = mesh_scale({"K_p": (10.0, 2000.0), "K_I": (0.0, 3000.0), "b": (2.0, 1000.0),
                        "x": (-8.0, -2.0), "z": (0.0, 0.0)})
    assert scale.tolist() == [128.0, 4096.0, 32.0, 4.0, 1.0]  # the docstring's, then |b|


@pytest.mark.parametrize("mode", ["barrier", "auglag"])
def test_the_batched_poll_walks_matlabs_one_point_path(mode):
    # the poll is simulated as one batch and the first improving point in MATLAB's order
    # taken: the same path, end mesh and MATLAB's own evaluation count as polling one point
    # at a time; the bounds cut some poll points (never evaluated), the constraint others
    lo, hi, x0, scale = [-1.0, -2.0], [3.0, 1.0], [0.0, 0.0], np.array([1.0, 0.5])
    ours = Analytic(f_bowl, g_line, lo, hi, mode)
    x, F, mesh, matlab = patternsearch(ours, x0, scale, max_evaluations=10_000)
    ref = Analytic(f_bowl, g_line, lo, hi, mode)
    xr, Fr, meshr, evals = matlab_gps(ref, x0, scale)
    assert np.array_equal(x, xr) and F == Fr and mesh == meshr and matlab == evals
    assert mesh < 1.0e-6 <= 2.0 * mesh  # stopped by the mesh tolerance
    assert ours.evaluations > matlab  # the batches simulate points MATLAB would skip
    assert all(ours.inside(p) for p in ours.points)  # nothing outside the bounds simulated
    if mode == "barrier":  # stalled on the line x0 + x1 = 1 at (2, -1), short of the
        # constrained optimum (2.043, -1.043): coordinate polls cannot follow a constraint
        assert x.tolist() == [2.0, -1.0] and g_line(x)[0] <= 0.0
    # the first polls by hand: +e_1 from (0, 0) improves (f 6.76 -> 3.16), mesh 1 -> 2
    assert ours.points[0].tolist() == [0.0, 0.0] and ours.points[1].tolist() == [1.0, 0.0]


@pytest.mark.parametrize("budget", [2, 6, 9, 10, 23, 40])
def test_the_budget_is_matlabs_count_and_stops_within_a_poll(budget):
    # MATLAB counts the points it evaluates (the start included) and stops at its budget,
    # within a poll if need be; the batched polls simulate more, which must not count: the
    # same stop, point and count as MATLAB read one point at a time
    lo, hi, x0, scale = [-1.0, -2.0], [3.0, 1.0], [0.0, 0.0], np.array([1.0, 0.5])
    ours = Analytic(f_bowl, g_line, lo, hi)
    x, F, mesh, matlab = patternsearch(ours, x0, scale, max_evaluations=budget)
    ref = Analytic(f_bowl, g_line, lo, hi)
    xr, Fr, meshr, evals = matlab_gps(ref, x0, scale, budget=budget)
    assert np.array_equal(x, xr) and F == Fr and mesh == meshr and matlab == evals == budget
    assert ours.evaluations >= matlab  # whole polls simulated
    # an augmented Lagrangian's subproblems share one merit: the count is the call's own
    ours.mode = "auglag"
    before = ours.evaluations
    *_, again = patternsearch(ours, x, scale, mesh=0.5, max_evaluations=budget)
    assert again <= budget and ours.evaluations > before
    # a start with no poll point inside the bounds contracts without evaluating, down to a
    # mesh below the tolerance (a mesh equal to it still polls)
    m = Analytic(f_bowl, g_line, [0.0, 0.0], [0.0, 0.0])
    x, F, mesh, matlab = patternsearch(m, [0, 0], np.array([1.0, 1.0]), mesh=1.0,
                                       mesh_tolerance=0.0625)
    assert m.evaluations == 1 and matlab == 1 and mesh == 0.03125 and F == f_bowl([0.0, 0.0])


def test_the_merit_by_barrier_and_augmented_lagrangian():
    m = Analytic(f_bowl, g_line, [-1.0, -2.0], [3.0, 1.0])
    f = np.array([0.8, 0.8, 0.8, np.nan])
    G = np.array([[0.1, -0.5], [-0.1, -0.5], [np.inf, -0.5], [-0.1, -0.5]])
    assert m.value(f, G).tolist() == [np.inf, 0.8, np.inf, np.inf]  # barrier: feasible only
    m.mode, m.rho, m.lam = "auglag", 10.0, np.array([0.5, 0.2])
    # f + sum (rho/2) max(0, g + lam/rho)^2 - lam^2 / (2 rho): 0.8 + (0.1125 - 0.0125)
    # + (0 - 0.002); a run that failed (non-finite) is +inf in either mode
    v = m.value(f, G)
    assert v[0] == pytest.approx(0.8 + 0.1 - 0.002, rel=1e-12)
    assert v[1] == pytest.approx(0.8 - 0.0125 - 0.002, rel=1e-12)  # both inactive
    assert np.isinf(v[2]) and np.isinf(v[3])
    # outside the bounds: +inf and not evaluated
    assert m(np.array([[4.0, 0.0], [0.0, 0.0]]))[0] == np.inf and m.evaluations == 1


def test_fminsearch_starts_from_matlabs_simplex_and_keeps_its_budget():
    m = Analytic(f_bowl, g_line, [-10.0, -10.0], [10.0, 10.0])
    x, F = fminsearch(m, [0.5, 0.0])
    # MATLAB's initial simplex: 5 % of each nonzero component, 0.00025 for a zero one
    assert [p.tolist() for p in m.points[:3]] == [[0.5, 0.0], [0.525, 0.0], [0.5, 0.00025]]
    assert g_line(x)[0] <= 0.0 and F == pytest.approx(f_bowl(x))
    assert F < f_bowl([0.5, 0.0])  # TolX, TolFun 1e-4: converged well inside 200 n
    assert m.evaluations < 400
    # with tolerances it cannot meet, it runs to MATLAB's default budget of 200 n evaluations
    # (scipy stops at the first iteration that reaches it: at most n + 1 beyond)
    endless = Analytic(f_bowl, g_line, [-10.0, -10.0], [10.0, 10.0])
    fminsearch(endless, [0.5, 0.0], tol_x=0.0, tol_fun=0.0)
    explicit = Analytic(f_bowl, g_line, [-10.0, -10.0], [10.0, 10.0])
    fminsearch(explicit, [0.5, 0.0], max_evaluations=400, tol_x=0.0, tol_fun=0.0)
    assert endless.evaluations == explicit.evaluations and 400 <= endless.evaluations <= 403
    assert [p.tolist() for p in endless.points] == [p.tolist() for p in explicit.points]
    short = Analytic(f_bowl, g_line, [-10.0, -10.0], [10.0, 10.0])
    fminsearch(short, [0.5, 0.0], max_evaluations=50, tol_x=0.0, tol_fun=0.0)
    assert 50 <= short.evaluations <= 53
    # it stops when both TolX and TolFun hold (here after 241 evaluations): either one
    # unreachable runs to the budget
    for tol in ({}, {"tol_x": 0.0}, {"tol_fun": 0.0}):
        one = Analytic(f_bowl, g_line, [-10.0, -10.0], [10.0, 10.0])
        fminsearch(one, [0.5, 0.0], max_evaluations=300, **tol)
        assert (300 <= one.evaluations <= 303) == bool(tol), (tol, one.evaluations)
    # an integer start is a point in physical units like any other (the simplex is not
    # rounded)
    ints = Analytic(f_bowl, g_line, [-10.0, -10.0], [10.0, 10.0])
    fminsearch(ints, [1, 0])
    assert [p.tolist() for p in ints.points[:3]] == [[1.0, 0.0], [1.05, 0.0], [1.0, 0.00025]]


def test_an_unknown_constraint_handling_is_refused():
    with pytest.raises(ValueError, match="paper optimiser setting 'constraints': value "
                                         "'penalty' is not allowed; allowed: "
                                         "'augmented_lagrangian', 'barrier'"):
        optimise_as_paper(None, {}, constraints="penalty")
