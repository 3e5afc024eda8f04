"""Benchmark of the simulator: per-run time, steps, batch throughput, accuracy, JIT, LHS.

Run: ``.venv/bin/python bench/bench_simulation.py`` (``--quick`` for fewer repeats); a full
run that completes also writes its output to ``bench/last_run.txt``. Everything is measured in
this one run on the study's model (``config/config.yaml``), and the integrators are compared
interleaved, so the ratios hold whatever the host's load:

1. a baseline run pinned to each core: the exponential integrator (``etd4``, default), the
   same with its fine band's smaller step in every period below 8 m/s, not only near the
   friction peak (``etd4_band``), and the first study's classical RK4 (``rk4``), RK4 steps per
   controller period;
2. batch throughput of DOE-like runs on 1 and 2 threads, the median of interleaved repeats
   (target: >= 500 runs/s on 2 cores);
3. accuracy: step halving on every runway and sink speed (target: < 0.5 % on dry), and the
   criteria of the 13 published designs against a reference (classical RK4 at a quarter of
   the step) for both integrators (target: etd4 moves the comparison by < 0.2 %);
4. JIT compile time of a cold start (a fresh cache folder, in a subprocess) and the optimal
   LHS annealing (10^6 moves, 500 x 9);
5. numba's compile options: the package (``error_model="numpy"``) against copies of it
   imported under other names in this process, one with numba's default (Python) error
   model and one with ``fastmath`` (every flag but ``nnan``/``ninf``, which would drop the
   divergence checks), the baseline run interleaved, and whether each gives the package's
   series bit for bit.
"""

import argparse
import importlib
import io
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
import yaml

import gearwalk as gw
from gearwalk.app.config import study_model
from gearwalk.definitions.parameters import pack
from gearwalk.definitions.registry import N_COL
from gearwalk.identification import published_designs
from gearwalk.kernel.loop import run_packed
from gearwalk.sets import resolve
from gearwalk.simulation import n_rows

ROOT = Path(__file__).resolve().parents[1]
MODEL = study_model(yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["model"])
# the integrators compared: the default, its fine band in every period below 8 m/s, the
# first study's RK4
KERNELS = {"etd4": {}, "etd4_band": {"etd_fine_slope": 10.0}, "rk4": {"integrator": "rk4"}}


@numba.njit(cache=True)
def reference_work(n):
    """A fixed scalar workload (sin, sqrt, divide, multiply-add chains) to gauge the core's speed."""
    acc = 0.0
    x = 0.1
    for i in range(n):
        x = math.sin(x) * 0.5 + math.sqrt(1.0 + x * x) / (2.0 + x)
        acc += x
    return acc


def per_run(reps):
    kernels = {}
    for integ, extra in KERNELS.items():
        params = resolve({**MODEL, **extra})
        kernels[integ] = (pack(params), np.empty((n_rows(params), N_COL)))
        run_packed(*kernels[integ])
    reference_work(10)
    cpus = sorted(os.sched_getaffinity(0))
    out = {}
    for cpu in cpus:
        os.sched_setaffinity(0, {cpu})
        ts = {k: [] for k in kernels}
        ref = []
        for _ in range(reps):  # interleaved, so both see the same host load
            for k, (p, rec) in kernels.items():
                t = time.perf_counter()
                rows, st, steps = run_packed(p, rec)
                ts[k].append(time.perf_counter() - t)
                out.setdefault(("steps", k), (rows, steps))
            t = time.perf_counter()
            reference_work(200000)
            ref.append(time.perf_counter() - t)
        out[cpu] = ({k: statistics.median(v) for k, v in ts.items()},
                    {k: min(v) for k, v in ts.items()}, statistics.median(ref))
    os.sched_setaffinity(0, set(cpus))
    print("\n1. baseline run of the study model (identified), kernel only, pinned to each core")
    for k in kernels:
        rows, steps = out[("steps", k)]
        print(f"  {k}: {rows * MODEL_DT():.2f} s simulated, {rows} controller periods, {steps} "
              f"RK4 steps ({steps / rows:.3f} per period)")
    for cpu in cpus:
        med, mn, ref = out[cpu]
        print(f"  cpu {cpu}: " + ", ".join(f"{k} median {1e3 * med[k]:.2f} ms (min "
                                           f"{1e3 * mn[k]:.2f})" for k in kernels)
              + f"; etd4/rk4 {med['etd4'] / med['rk4']:.3f}, etd4/etd4_band "
              f"{med['etd4'] / med['etd4_band']:.3f}; etd4 / 4 ms target "
              f"{med['etd4'] / 0.004:.2f}; reference workload {1e3 * ref:.2f} ms")
    full = []
    for _ in range(reps):
        t = time.perf_counter()
        gw.simulate(MODEL)
        full.append(time.perf_counter() - t)
    print(f"  gw.simulate() (validation, buffer, copy): median {1e3 * statistics.median(full):.2f} ms")


def MODEL_DT():
    return resolve(MODEL)["dt_ctrl"]


def throughput(n, reps):
    rng = np.random.default_rng(0)
    sets = [{"K_p": float(rng.uniform(10, 2000)), "K_I": float(rng.uniform(0, 3000)),
             "K_D": float(rng.uniform(0, 30))} for _ in range(n)]
    print(f"\n2. batch of {n} DOE-like runs (K_p, K_I, K_D over Table 3's ranges) with criteria, "
          f"median (range) of {reps} interleaved repeats")
    for extra in KERNELS.values():
        gw.simulate_batch(sets[:4], base={**MODEL, **extra})
    threads = sorted({1, numba.config.NUMBA_NUM_THREADS})
    rates = {(integ, th): [] for integ in KERNELS for th in threads}
    steps = {}
    for _ in range(reps):  # interleaved: the host's load drifts by tens of % within minutes
        for th in threads:
            for integ, extra in KERNELS.items():
                t = time.perf_counter()
                # memo=False: the repeats are the same sets, which the memo would return
                df = gw.simulate_batch(sets, base={**MODEL, **extra}, threads=th, memo=False)
                rates[(integ, th)].append(n / (time.perf_counter() - t))
                steps[integ] = df["steps"].mean()
    med = {k: statistics.median(v) for k, v in rates.items()}
    for integ in KERNELS:
        for th in threads:
            v = rates[(integ, th)]
            print(f"  {integ}, {th} thread(s): {med[(integ, th)]:.0f} runs/s ({min(v):.0f}-"
                  f"{max(v):.0f}), {steps[integ]:.0f} RK4 steps per run")
    th = threads[-1]
    print(f"  etd4/rk4 throughput on {th} threads: {med[('etd4', th)] / med[('rk4', th)]:.2f}; "
          f"etd4/etd4_band {med[('etd4', th)] / med[('etd4_band', th)]:.2f}; "
          f"etd4 / 500 runs/s target: {med[('etd4', th)] / 500:.2f}")


def accuracy():
    print("\n3a. step halving (dt 1e-3 -> 5e-4, step factors halved) on the study model")
    print(f"  {'runway':6} {'sink':>4} {'x_f [m]':>9} {'dx_f %':>8} {'lambda_max':>10} "
          f"{'dlam %':>8} {'x_f spread %':>12} {'lam spread %':>12}")
    for rw in ("dry", "wet", "icy"):
        for sink in (0.5, 1.0, 2.0):
            base = {**MODEL, "runway": rw, "sink_speed": sink}
            a = gw.criteria(gw.simulate(base))
            b = gw.criteria(gw.simulate({**base, "dt": 5.0e-4, "slip_step_factor": 1.25,
                                         "etd_step_factor": 10.0}))
            cs = [gw.criteria(gw.simulate({**base, "v_0": base.get("v_0", 77.0) + d}))
                  for d in (0, 2e-6, 1e-5, 1e-4)]
            xs = [c["x_f"] for c in cs]
            ls = [c["lambda_max"] for c in cs]
            print(f"  {rw:6} {sink:4.1f} {a['x_f']:9.2f} {100 * (a['x_f'] / b['x_f'] - 1):+8.3f} "
                  f"{a['lambda_max']:10.5f} {100 * (a['lambda_max'] / b['lambda_max'] - 1):+8.3f}"
                  f" {100 * (max(xs) - min(xs)) / xs[0]:12.3f} "
                  f"{100 * (max(ls) - min(ls)) / ls[0]:12.3f}")
    print("  (spread: range when v_0 moves by 2e-6, 1e-5, 1e-4 m/s at a fixed step: the sampled "
          "loop's lock/release decisions)")
    print("\n3b. the 13 published designs against a reference (classical RK4, a quarter of the "
          "step), max |difference| [%]")
    designs = [d["overrides"] for d in published_designs()]
    ref = gw.simulate_batch(designs, base={**MODEL, "integrator": "rk4", "dt": 2.5e-4,
                                           "slip_step_factor": 0.625})
    res = {}
    runs = {}
    for integ, extra in KERNELS.items():
        df = runs[integ] = gw.simulate_batch(designs, base={**MODEL, **extra})
        res[integ] = {k: float(np.max(np.abs(df[k] / ref[k] - 1))) * 100
                      for k in ("x_f", "lambda_max", "sigma_max", "A_lambda_max")}
        print(f"  {integ}: " + ", ".join(f"{k} {v:.3f}" for k, v in res[integ].items()))
    print("  etd4 minus rk4 (how far the new integrator moves the comparison): "
          + ", ".join(f"{k} {res['etd4'][k] - res['rk4'][k]:+.3f} pp" for k in res["etd4"]))
    print("\n3c. the same designs on dry against the reference's own chaotic spread (the reference "
          "with v_0 + 0, ±1e-6 ... ±1e-4 m/s): how far each integrator lands outside that range, "
          "max over the designs [% of the reference]")
    fine = {**MODEL, "integrator": "rk4", "dt": 2.5e-4, "slip_step_factor": 0.625}
    v0 = resolve(MODEL)["v_0"]
    keys = ("x_f", "lambda_max", "sigma_max", "A_lambda_max")
    refs = [ref] + [gw.simulate_batch(designs, base={**fine, "v_0": v0 + d})
                    for d in (1e-6, -1e-6, 1e-5, -1e-5, 1e-4, -1e-4)]
    lo = {k: np.min([r[k] for r in refs], axis=0) for k in keys}
    hi = {k: np.max([r[k] for r in refs], axis=0) for k in keys}
    print("  reference spread: " + ", ".join(
        f"{k} {100 * np.max((hi[k] - lo[k]) / np.abs(refs[0][k])):.2f} %" for k in keys))
    for integ, df in runs.items():
        out = {k: 100 * np.max(np.maximum(np.maximum(lo[k] - df[k], df[k] - hi[k]), 0)
                               / np.abs(refs[0][k])) for k in keys}
        print(f"  {integ}: outside by " + ", ".join(f"{k} {v:.2f} %" for k, v in out.items()))


def jit_and_lhs():
    print("\n4. start-up and design")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "GEARWALK_CACHE_DIR": tmp}
        code = "import gearwalk as gw; gw.simulate(); gw.simulate_batch([{}, {}])"
        for label in ("cold (empty cache): compile", "warm (cache filled): load"):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], env=env, check=True)
            print(f"  python + import + first runs, JIT {label}: {time.perf_counter() - t:.1f} s")
    from gearwalk.analysis.sampling import optimal_lhs

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["doe"]
    for it in (cfg["iterations"],):
        t = time.perf_counter()
        d = optimal_lhs(cfg["ranges"], cfg["n_samples"], cfg["seed"], iterations=it)
        print(f"  optimal LHS {cfg['n_samples']} x {len(cfg['ranges'])}, {it} moves: "
              f"{time.perf_counter() - t:.1f} s, phi_50 {d.metrics['phi_p']:.3f}, min distance "
              f"{d.metrics['min_distance']:.3f} ({d.metrics['min_distance_ratio']:.2f}x random)")


# the copies of section 5: module name -> (label, the compile options replacing the
# package's, gearwalk.core.cache.JIT_OPTIONS)
OPTIONS = 'JIT_OPTIONS = {"cache": True, "error_model": "numpy"}'
OPTION_COPIES = {
    "gw_bench_python": ("numba's default error model (python)",
                        'JIT_OPTIONS = {"cache": True}'),
    "gw_bench_fastmath": ("error_model numpy + fastmath (no nnan/ninf)",
                          'JIT_OPTIONS = {"cache": True, "error_model": "numpy", '
                          '"fastmath": {"contract", "nsz", "arcp", "afn", "reassoc"}}'),
}


def compile_options(reps):
    print("\n5. numba's compile options: the baseline run (kernel only), copies of the package "
          "interleaved with it")
    src = Path(gw.__file__).parent
    tmp = Path(tempfile.mkdtemp(prefix="gw_bench_"))
    old, old_dir = os.environ.get("GEARWALK_CACHE_DIR"), numba.config.CACHE_DIR
    os.environ["GEARWALK_CACHE_DIR"] = str(tmp / "cache")  # the copies' own numba cache
    try:
        for name, (_, options) in OPTION_COPIES.items():
            dst = tmp / name
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
            cache = dst / "_cache.py"
            text = cache.read_text()
            if OPTIONS not in text:
                raise RuntimeError(f"{OPTIONS!r} not found in gearwalk/_cache.py")
            cache.write_text(text.replace(OPTIONS, options))
        sys.path.insert(0, str(tmp))
        params = resolve(MODEL)
        p = pack(params)
        kernels = {"the package (error_model numpy)": run_packed}
        for name, (label, _) in OPTION_COPIES.items():
            kernels[label] = importlib.import_module(name + ".simulation").run_packed
        series = {}
        for k, f in kernels.items():  # compile (copies) and the series to compare
            rec = np.zeros((n_rows(params), N_COL))
            rows, _, _ = f(p, rec)
            series[k] = rec[:rows].copy()
        recs = {k: np.empty((n_rows(params), N_COL)) for k in kernels}
        ts = {k: [] for k in kernels}
        for _ in range(reps):
            for k, f in kernels.items():
                t = time.perf_counter()
                f(p, recs[k])
                ts[k].append(time.perf_counter() - t)
        base = statistics.median(ts["the package (error_model numpy)"])
        ref = series["the package (error_model numpy)"]
        for k in kernels:
            same = series[k].shape == ref.shape and np.array_equal(series[k], ref)
            diff = ("the same series bit for bit" if same else
                    f"a different series (x_f {series[k][-1, 1]:.4f} against {ref[-1, 1]:.4f} m)")
            print(f"  {k}: median {1e3 * statistics.median(ts[k]):.2f} ms, "
                  f"{statistics.median(ts[k]) / base:.3f} of the package's; {diff}")
    finally:
        if str(tmp) in sys.path:
            sys.path.remove(str(tmp))
        numba.config.CACHE_DIR = old_dir  # each copy's import pointed it at its own folder
        if old is None:
            os.environ.pop("GEARWALK_CACHE_DIR", None)
        else:
            os.environ["GEARWALK_CACHE_DIR"] = old
        shutil.rmtree(tmp, ignore_errors=True)


class Tee:
    """Standard output, also kept in memory (written to ``last_run.txt`` when the run ends)."""

    def __init__(self, stream):
        self.stream = stream
        self.kept = io.StringIO()

    def write(self, text):
        self.stream.write(text)
        self.kept.write(text)

    def flush(self):
        self.stream.flush()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    tee = Tee(sys.stdout)
    sys.stdout = tee
    t0 = time.perf_counter()
    gw.simulate(MODEL)
    gw.simulate_batch([{}], base=MODEL)
    print(f"first call (JIT compile or cache load): {time.perf_counter() - t0:.2f} s")
    print(f"machine: {os.cpu_count()} cores, numba threads {numba.config.NUMBA_NUM_THREADS}, "
          f"python {sys.version.split()[0]}, numba {numba.__version__}")
    per_run(11 if args.quick else 31)
    throughput(100 if args.quick else 400, 2 if args.quick else 5)
    accuracy()
    jit_and_lhs()
    compile_options(11 if args.quick else 41)
    sys.stdout = tee.stream
    if not args.quick:  # only a complete, full run replaces the kept output
        Path(__file__).with_name("last_run.txt").write_text(tee.kept.getvalue())


if __name__ == "__main__":
    main()
