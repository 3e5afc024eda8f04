"""Randomised accuracy benchmark of the integrators, off the published designs.

Run: ``.venv/bin/python bench/bench_accuracy.py [--n 300] [--seed 19]``; a full run writes
its output to ``bench/last_accuracy.txt``. Every point is a parameter set drawn over the
ranges the study's stages search (Table 3's DOE ranges, NSGA-II's and the robust stage's
``b``, the identification forms' free values and options) and beyond (the package's first
model as the base for a third of the points), on every runway and a sink speed in
[0.5, 2] m/s. Each is simulated

- by the *reference*: classical RK4 at a quarter of the step (``dt`` 0.25 ms and a quarter of
  the explicit step factor), the converged answer;
- by the reference again with ``v_0`` moved by +1e-6 and by -1e-6 m/s: a point whose ``x_f``
  or ``lambda_max`` moves by more than 1 % under either is *chaotic* (the sampled anti-skid loop's
  lock/release decisions in its last metres) and left out of the error percentiles, not of the
  status comparison (the issue's definition);
- by the reference with ``v_0`` moved by +-1e-5 m/s and at half its step (an eighth of the
  default): a point whose reference moves by more than 1 % under any of these or the 1e-6
  twins is *sensitive* (its result hangs on a lock/release decision as much as a chaotic
  one's; a 1e-6 twin that happens not to flip it does not make it converged). The errors are
  reported on the points that are not sensitive as well, and for every point how far the
  rule lands outside the range that the reference's family spans;
- by each integrator rule compared (the default ``etd4``, ``rk4``, ...).

It prints, per rule: status agreement with the reference, and the percentiles of
``|x_f - x_f,ref| / x_f,ref`` and the same for ``lambda_max`` on the non-chaotic points, the
share within 1 % (target: status 100 %, both within 1 % on >= 99 %), the RK4 steps per run,
and the points that fail. The draw is seeded: the same ``--n --seed`` gives the same points.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import yaml

import gearwalk as gw
from gearwalk.app.config import study_model

ROOT = Path(__file__).resolve().parents[1]
MODEL = study_model(yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["model"])

# the ranges the stages search (config/config.yaml): Table 3's DOE, Eq. 20's b, and the
# identification forms' free values
DOE = {"P_0": (0.0, 2.0), "P_x": (8.0, 10.0), "K_p": (10.0, 2000.0), "K_I": (0.0, 3000.0),
       "K_D": (0.0, 30.0), "k_lambda": (1571400.0, 1920600.0), "c_lambda": (12420.0, 15180.0),
       "k_tx": (1342800.0, 1641200.0), "c_tx": (1782.0, 2178.0)}
IDENT = {"P_m": (10.5, 30.0), "tau_valve": (0.0, 0.1), "sigma_m": (0.05, 0.2),
         "N_d": (10.0, 3000.0), "I_min": (-20.0, 0.0), "I_max": (10.0, 300.0),
         "b_scale": (0.01, 1.0)}
RUNWAYS = ("dry", "wet", "icy")
# the reference: classical RK4 at a quarter of the default step and step factor
REFERENCE = {"integrator": "rk4", "dt": 2.5e-4, "slip_step_factor": 0.625}
REFINED = {"integrator": "rk4", "dt": 1.25e-4, "slip_step_factor": 0.3125,
           "lock_step": 1.25e-4}
RULES = {"etd4": {}, "rk4": {"integrator": "rk4"}}
CHAOS_DV = 1.0e-6  # m/s
CHAOS_TOL = 0.01
T_MAX = 200.0


def draw_points(n: int, seed: int = 19) -> list[dict]:
    """``n`` seeded parameter sets (full override dicts, each with its runway and sink speed)."""
    rng = np.random.default_rng(seed)
    points = []
    for i in range(n):
        base = dict(MODEL) if rng.random() < 2.0 / 3.0 else {}
        o = dict(base)
        for k, (lo, hi) in DOE.items():
            o[k] = float(lo + (hi - lo) * rng.random())
        if rng.random() < 0.5:  # Eq. 20's b, log-uniform over the stages' [2, 1000]
            o["b"] = float(math.exp(math.log(2.0) + math.log(500.0) * rng.random()))
        if rng.random() < 0.5:  # the identification's free values
            for k, (lo, hi) in IDENT.items():
                o[k] = float(lo + (hi - lo) * rng.random())
            o["controller_start"] = "touchdown" if rng.random() < 0.5 else "brake"
        o["P_m"] = max(float(o.get("P_m", 10.5)), o["P_x"] + 0.5)
        o["runway"] = RUNWAYS[i % 3]
        o["sink_speed"] = float(0.5 + 1.5 * rng.random())
        o["t_max"] = T_MAX
        points.append(o)
    return points


def run(points, extra, threads=None):
    """Criteria of ``points`` under the integrator settings ``extra`` (a DataFrame)."""
    return gw.simulate_batch([{**p, **extra} for p in points], threads=threads, model=None)


def moved(ref, others):
    """Points whose ``x_f`` or ``lambda_max`` in any of ``others`` differs from ``ref``'s by
    more than CHAOS_TOL (relative), or whose status differs."""
    out = np.zeros(len(ref), dtype=bool)
    for o in others:
        out |= ((abs(o["x_f"] - ref["x_f"]) > CHAOS_TOL * ref["x_f"].abs())
                | (abs(o["lambda_max"] - ref["lambda_max"])
                   > CHAOS_TOL * ref["lambda_max"].abs())
                | (o["status"] != ref["status"])).to_numpy()
    return out


def references(points):
    """The reference's criteria, its family of perturbed runs, and the two classes of points
    left out of the error percentiles.

    Returns ``(ref, family, chaotic, sensitive)``: ``family`` the reference's runs at
    ``v_0 +- CHAOS_DV``, ``v_0 +- 10 CHAOS_DV`` and at its own refinement ``REFINED``;
    ``chaotic`` (the issue's definition) where the reference moves by more than CHAOS_TOL
    under ``v_0 +- CHAOS_DV``; ``sensitive`` where it moves so under any of the family (a
    lock/release decision that a 1e-6 m/s twin happens not to flip is still one).
    """
    ref = run(points, REFERENCE)
    twins = [run([{**p, "v_0": p.get("v_0", 77.0) + sign * CHAOS_DV} for p in points],
                 REFERENCE) for sign in (1.0, -1.0, 10.0, -10.0)]
    refined = run(points, REFINED)
    chaotic = moved(ref, twins[:2])
    sensitive = chaotic | moved(ref, twins[2:] + [refined])
    return ref, [ref, *twins, refined], chaotic, sensitive


def outside_family(family, runs, key):
    """How far ``runs[key]`` lies outside the range the reference's family spans, relative
    to the reference (0 inside)."""
    vals = np.stack([f[key].to_numpy() for f in family])
    lo, hi = vals.min(axis=0), vals.max(axis=0)
    x = runs[key].to_numpy()
    return np.maximum(np.maximum(lo - x, x - hi), 0.0) / np.abs(family[0][key].to_numpy())


def errors(ref, runs):
    """``(status_ok, e_x, e_l)``: status equal to the reference's, and the relative errors of
    ``x_f`` and ``lambda_max``."""
    status_ok = (runs["status"] == ref["status"]).to_numpy()
    e_x = (abs(runs["x_f"] - ref["x_f"]) / ref["x_f"].abs()).to_numpy()
    e_l = (abs(runs["lambda_max"] - ref["lambda_max"]) / ref["lambda_max"].abs()).to_numpy()
    return status_ok, e_x, e_l


def _pct(a, q):
    return 100.0 * float(np.percentile(a, q)) if a.size else float("nan")


def describe(label, keep, e_x, e_l):
    """One line: the share of ``keep`` points within 1 % and the error percentiles."""
    within = keep & (e_x <= CHAOS_TOL) & (e_l <= CHAOS_TOL)
    n = int(keep.sum())
    return (f"    {label} ({n}): both within 1 % {within.sum()}/{n} "
            f"({100.0 * within.sum() / max(n, 1):.1f} %); x_f error p50/p90/p99/max "
            f"{_pct(e_x[keep], 50):.3f}/{_pct(e_x[keep], 90):.3f}/{_pct(e_x[keep], 99):.3f}/"
            f"{_pct(e_x[keep], 100):.3f} %; lambda_max {_pct(e_l[keep], 50):.3f}/"
            f"{_pct(e_l[keep], 90):.3f}/{_pct(e_l[keep], 99):.3f}/{_pct(e_l[keep], 100):.3f} %")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--seed", type=int, default=19)
    ap.add_argument("--show", type=int, default=8, help="failing points listed per rule")
    ap.add_argument("--rules", type=json.loads, default=RULES,
                    help='the rules compared, as JSON: {"name": {parameter: value}, ...}')
    args = ap.parse_args(argv)
    out = []

    def say(s=""):
        print(s, flush=True)
        out.append(s)

    points = draw_points(args.n, args.seed)
    gw.simulate_batch([points[0]], model=None)  # compile or load before timing
    t0 = time.perf_counter()
    ref, family, chaotic, sensitive = references(points)
    say(f"{args.n} points (seed {args.seed}); reference {REFERENCE}, statuses "
        f"{ref['status'].value_counts().to_dict()}; its twins at v_0 +- {CHAOS_DV:g} m/s and "
        f"its refinement {REFINED}: {time.perf_counter() - t0:.1f} s")
    say(f"chaotic (reference moves > 1 % under v_0 +- {CHAOS_DV:g}): {int(chaotic.sum())}; "
        f"sensitive (moves > 1 % under v_0 +- {CHAOS_DV:g} or +- {10 * CHAOS_DV:g} or its "
        f"refinement): {int(sensitive.sum())}")
    for name, extra in args.rules.items():
        t0 = time.perf_counter()
        runs = run(points, extra)
        dt = time.perf_counter() - t0
        status_ok, e_x, e_l = errors(ref, runs)
        say(f"  {name}: status {status_ok.sum()}/{status_ok.size} "
            f"({100.0 * status_ok.mean():.1f} %); RK4 steps per run {runs['steps'].mean():.0f}; "
            f"{dt:.1f} s for the {args.n} runs")
        say(describe("non-chaotic", ~chaotic, e_x, e_l))
        say(describe("not sensitive", ~sensitive, e_x, e_l))
        o_x, o_l = outside_family(family, runs, "x_f"), outside_family(family, runs, "lambda_max")
        o_x, o_l = o_x[~chaotic], o_l[~chaotic]
        say(f"    non-chaotic ({o_x.size}): outside the reference family's range by more than "
            f"1 %: x_f {int((o_x > CHAOS_TOL).sum())}, lambda_max "
            f"{int((o_l > CHAOS_TOL).sum())}; largest {100 * o_x.max():.2f} / "
            f"{100 * o_l.max():.2f} %")
        bad = np.where(~status_ok | (~chaotic & ((e_x > CHAOS_TOL) | (e_l > CHAOS_TOL))))[0]
        for i in bad[:args.show]:
            p = points[i]
            desc = ", ".join(f"{k}={p[k]:.4g}" if isinstance(p[k], float) else f"{k}={p[k]}"
                             for k in ("runway", "sink_speed", "K_p", "K_I", "K_D", "b",
                                       "P_m", "tau_valve", "N_d", "controller_start")
                             if k in p)
            say(f"      point {i}: {runs['status'][i]} vs {ref['status'][i]}, x_f "
                f"{runs['x_f'][i]:.1f} vs {ref['x_f'][i]:.1f}, lambda_max "
                f"{runs['lambda_max'][i]:.5f} vs {ref['lambda_max'][i]:.5f}"
                f"{' (sensitive)' if sensitive[i] else ''}; {desc}")
    if args.n >= 300:
        (ROOT / "bench" / "last_accuracy.txt").write_text("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
