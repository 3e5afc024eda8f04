"""The same numbers on every machine (issue 33): the identification's refinements on a grid,
ties sorted by a rule, and a check across floating-point environments that stand in for
other machines (the cheap version of ``bench/bench_machines.py``)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from gearwalk.core.determinism import stable_ties
from gearwalk.identification.fitting import GRID, basins, on_grid

# another machine, as far as one machine can stand in for it: OpenBLAS's Sandybridge kernels
# (AVX, no FMA) and NumPy's SSE4.2 baseline loops (its SIMD sorts order ties otherwise); the
# simulator is bit-identical under NUMBA_CPU_NAME=generic (bench/bench_machines.py checks it:
# compiling it again would cost the suite a minute)
OTHER = {"OPENBLAS_CORETYPE": "Sandybridge", "NPY_ENABLE_CPU_FEATURES": "X86_V2"}

CHILD = r"""
import json, sys
import numpy as np
import gearwalk as gw
from gearwalk.identification import Form, identify
from gearwalk.analysis.optimisation import Problem, references_from
from gearwalk.analysis.pareto import nsga2_constraints, run_nsga2

out = {}
form = Form.from_config("f", {"options": {"controller_start": "touchdown", "sigma_m": 0.15,
                                          "lag": "both"},
                              "free": {"I_max": [10.0, 300.0], "P_m": [10.5, 30.0],
                                       "b_scale": [0.01, 1.0], "tau_torque": [0.0, 0.1],
                                       "tau_valve": [0.0, 0.1]},
                              "secondary_weight": 0.1})
res = identify(form, screen=8, starts=2, max_iterations=3, polish=2, seed=1, threads=1)
out["fit"] = [res.score["J"], res.values, len(res.history),
              [(b["J"], b["phase"]) for b in res.basins]]
model = gw.resolve({}, "identified")
refs = references_from("self", gw.criteria(gw.simulate(model, model=None)))
# a t_max the slower designs do not stop within: many infeasible designs at one and the same
# violation, which pymoo's survival sorts (ties)
pr = Problem({"K_p": [10.0, 2000.0], "K_I": [0.0, 3000.0], "K_D": [0.0, 30.0],
              "b": [2.0, 1000.0]}, {**model, "t_max": 11.3}, refs,
             constraints=nsga2_constraints(1.25))
res = run_nsga2(pr, {"K_p": 160.0, "K_I": 50.0, "K_D": 14.0, "b": 30.0}, pop_size=12,
                generations=5, seed=4, init_spread=0.9)
out["front"] = res.front[["K_p", "K_I", "K_D", "b", "x_f", "lambda_max"]].to_numpy().tolist()
out["evaluations"] = res.evaluations[["K_p", "K_I", "K_D", "b"]].to_numpy().tolist()
out["failed"] = int((res.evaluations["status"] != "ok").sum())
print(json.dumps(out))
"""


def _child(env_extra):
    env = {**os.environ, **env_extra}
    r = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_a_fit_and_a_front_are_the_same_under_another_machines_blas_and_sorts():
    # before the grid, both_lags' fit landed in another basin under other BLAS kernels
    # (J_all 0.14 against 0.79, the committed README's); every number here must agree to
    # the last bit, not to a tolerance
    host, other = _child({}), _child(OTHER)
    assert host["fit"] == other["fit"]
    assert host["front"] == other["front"] and host["evaluations"] == other["evaluations"]
    assert len(host["front"]) >= 1 and np.isfinite(host["fit"][0])
    assert host["failed"] >= 10  # the ties that pymoo sorts


SORTS = r"""
import json
import numpy as np
from pymoo.util.randomized_argsort import randomized_argsort
from gearwalk.core.determinism import stable_ties

rng = np.random.default_rng(0)
cv = rng.integers(0, 3, 160).astype(float)  # constraint violations with ties (failed runs)
cd = np.where(rng.random(160) < 0.2, np.inf, rng.integers(0, 4, 160).astype(float))
fsim = np.repeat([1.0, 1.0e9], 3)  # Nelder-Mead's simplex: three penalised vertices alike
out = {}
for name, ctx in (("numpy", None), ("stable", stable_ties)):
    def run():
        return {"cv": np.argsort(cv).tolist(),  # pymoo's split_by_feasibility
                "cd": randomized_argsort(cd, order="descending",
                                         random_state=np.random.default_rng(1)).tolist(),
                "nm": np.argsort(fsim).tolist()}  # scipy's Nelder-Mead
    if ctx is None:
        out[name] = run()
    else:
        with ctx():
            out[name] = run()
print(json.dumps(out))
"""


def test_ties_are_sorted_alike_on_every_cpu_inside_stable_ties():
    # the sorts pymoo's NSGA-II and scipy's Nelder-Mead make, on keys that tie: NumPy's
    # default sort orders them by its CPU's SIMD sort; inside stable_ties, by their index
    def child(env):
        r = subprocess.run([sys.executable, "-c", SORTS], capture_output=True, text=True,
                           env={**os.environ, **env}, timeout=120)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)

    host, other = child({}), child(OTHER)
    assert host["stable"] == other["stable"]
    assert host["numpy"]["cv"] != other["numpy"]["cv"], (
        "NumPy sorted the ties alike under NPY_ENABLE_CPU_FEATURES=X86_V2: the stand-in for "
        "another CPU no longer differs, and this test checks nothing")
    cv = np.random.default_rng(0).integers(0, 3, 160).astype(float)
    assert host["stable"]["cv"] == np.argsort(cv, kind="stable").tolist()


def test_the_grid_is_exact_and_idempotent():
    u = np.array([0.0, 1.0, 0.123456789, 0.5 + GRID / 3, 1.0 - 1e-17])
    g = on_grid(u)
    assert np.array_equal(on_grid(g), g)
    assert np.all(np.abs(g - u) <= GRID / 2)
    assert np.array_equal(g * 2 ** 20, np.rint(g * 2 ** 20))  # multiples of 2^-20
    assert g[0] == 0.0 and g[1] == 1.0 and g[4] == 1.0
    # a last-bit difference of the least squares' iterate does not reach the simulated point
    x = 0.3141592653589793
    assert on_grid(x) == on_grid(np.nextafter(x, 1.0)) == on_grid(np.nextafter(x, 0.0))


def test_stable_ties_sorts_equal_keys_by_index_and_restores_numpy():
    a = np.array([2.0, 1.0, 2.0, 1.0, np.inf, 1.0, np.inf, 0.0])
    before = np.argsort
    with stable_ties():
        assert np.argsort(a).tolist() == [7, 1, 3, 5, 0, 2, 4, 6]
        assert np.argsort(a, kind="quicksort").tolist() == [7, 1, 3, 5, 0, 2, 4, 6]
        with stable_ties():  # nested
            assert np.argsort(-a).tolist() == [4, 6, 0, 2, 1, 3, 5, 7]
        assert np.argsort is not before
    assert np.argsort is before

    @stable_ties()
    def decorated():
        return np.argsort(a).tolist()

    assert decorated() == [7, 1, 3, 5, 0, 2, 4, 6] and np.argsort is before
    with pytest.raises(RuntimeError):
        with stable_ties():
            raise RuntimeError("inside")
    assert np.argsort is before  # restored on an exception


def test_basins_merge_near_ends_and_mark_ties_within_the_tolerance():
    def end(phase, u, J):
        return {"phase": phase, "u": np.array(u), "J": J, "J_all": J / 2, "n_met": 28,
                "x": u[0]}

    ends = [end("refine 1", [0.5, 0.5], 0.40), end("refine 2", [0.9, 0.1], 0.30),
            end("polish", [0.5, 0.52], 0.29), end("refine 3", [0.1, 0.9], 0.301),
            end("refine 4", [0.1, 0.91], 0.35)]
    b = basins(ends, ["x"], distance=0.05, tolerance=0.05)
    # best first; the polish and refine 1 are one basin (0.02 apart), so are refine 3 and
    # refine 4; refine 2 (0.30) lies within 5 % of the best (0.29): a tie
    assert [(x["phase"], x["ends"], x["tie"]) for x in b] == [
        ("polish", 2, False), ("refine 2", 1, True), ("refine 3", 2, True)]
    assert b[0]["J"] == 0.29 and b[0]["x"] == 0.5 and b[1]["J_all"] == 0.15
    assert basins(ends, ["x"], tolerance=0.01)[1]["tie"] is False  # 0.30 > 1.01 * 0.29
    assert basins([], ["x"]) == []
