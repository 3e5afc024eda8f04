"""Before/after of a code change: the simulator of another git revision against this tree.

Run: ``.venv/bin/python bench/bench_revisions.py [REVISION]`` (default ``HEAD``, i.e. the
working tree's uncommitted change; give e.g. ``HEAD~1`` after committing). The package of
``REVISION`` is exported to a temporary folder under another name and imported beside this
tree's, so both run in one process, interleaved: the ratios hold whatever the host's load
(on this VM the absolute times drift by up to 50 % from minute to minute). Measured:

1. the study's baseline run (full record, the kernel only, one core) for each integrator;
2. DOE-like batches with criteria, 400 runs in batches of 80 (NSGA-II's population) on all
   threads;
3. whether the criteria of the 13 published designs on dry, wet and icy are bit-identical
   (a change meant to be a pure speed-up must say ``identical``).
"""

import argparse
import importlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
def _model():
    """The study's model as overrides over the package base that both revisions know: its
    parameter set's values (this tree's) and the config's overrides."""
    from gearwalk import sets

    cfg = dict(yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["model"])
    return {**sets.values(cfg.pop("preset", None)), **cfg}


MODEL = _model()


def export(revision: str, where: Path) -> str:
    """Write ``src/gearwalk`` of ``revision`` to ``where/gearwalk_rev`` and return its name."""
    name = "gearwalk_rev"
    pkg = where / name
    pkg.mkdir(parents=True)
    got = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "src/gearwalk"],
                         capture_output=True)
    if got.returncode != 0:
        raise SystemExit(f"revision {revision!r}: git archive failed: "
                         f"{got.stderr.decode().strip()}")
    tar = got.stdout
    subprocess.run(["tar", "-x", "-C", str(pkg), "--strip-components=2"], input=tar,
                   check=True)
    return name


def _part(m, *paths):
    """The first of ``paths`` (module paths below the package) that this revision has: the
    layout changed in issue 35 (``parameters`` -> ``definitions.parameters``, ...)."""
    for path in paths:
        try:
            return importlib.import_module(f"{m.__name__}.{path}")
        except ModuleNotFoundError:
            continue
    raise SystemExit(f"{m.__name__}: none of {paths} found")


def per_run(mods, reps):
    cpu = sorted(os.sched_getaffinity(0))[-1]
    cpus = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {cpu})
    kernels = {}
    for label, m in mods.items():
        for integ in ("etd4", "rk4"):
            par = _part(m, "definitions.parameters", "parameters")
            sim = m.simulation
            run = getattr(sim, "run_packed", None) or _part(m, "kernel.loop").run_packed
            n_col = getattr(sim, "N_COL", None) or _part(m, "definitions.registry").N_COL
            prm = par.resolve({**MODEL, "integrator": integ})
            p = par.pack(prm)
            rec = np.empty((sim.n_rows(prm), n_col))
            run(p, rec)
            kernels[(label, integ)] = (run, p, rec)
    ts = {k: [] for k in kernels}
    for _ in range(reps):
        for k, (f, p, rec) in kernels.items():
            t = time.perf_counter()
            f(p, rec)
            ts[k].append(time.perf_counter() - t)
    os.sched_setaffinity(0, cpus)
    med = {k: statistics.median(v) for k, v in ts.items()}
    print(f"\n1. baseline run, kernel only, cpu {cpu}, median of {reps} interleaved")
    for integ in ("etd4", "rk4"):
        a, b = med[("before", integ)], med[("after", integ)]
        print(f"  {integ}: before {1e3 * a:.2f} ms, after {1e3 * b:.2f} ms, after/before "
              f"{b / a:.3f}")


def _no_memo(m):
    """``{"memo": False}`` where the revision's ``simulate_batch`` has a memo (repeated sets
    would otherwise come from it after the first repeat, and the rate would be the memo's)."""
    import inspect

    return {"memo": False} if "memo" in inspect.signature(m.simulate_batch).parameters else {}


def batches(mods, reps):
    rng = np.random.default_rng(0)
    sets = [{"K_p": float(rng.uniform(10, 2000)), "K_I": float(rng.uniform(0, 3000)),
             "K_D": float(rng.uniform(0, 30))} for _ in range(400)]
    for m in mods.values():
        m.simulate_batch(sets[:4], base=MODEL)
    rates = {k: [] for k in mods}
    for _ in range(reps):
        for label, m in mods.items():
            t = time.perf_counter()
            for i in range(0, len(sets), 80):
                m.simulate_batch(sets[i:i + 80], base=MODEL, **_no_memo(m))
            rates[label].append(len(sets) / (time.perf_counter() - t))
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"\n2. 400 DOE-like runs with criteria in batches of 80, all threads, median of {reps}")
    print(f"  before {med['before']:.0f} runs/s, after {med['after']:.0f} runs/s, after/before "
          f"{med['after'] / med['before']:.3f}")


def identical(mods):
    out = {}
    for label, m in mods.items():
        designs = importlib.import_module(m.__name__ + ".identification").published_designs()
        sets = [{**d["overrides"], "runway": rw} for rw in ("dry", "wet", "icy")
                for d in designs]
        df = m.simulate_batch(sets, base=MODEL)
        out[label] = df.drop(columns=["run_time"])
    b, a = out["before"], out["after"]
    common = [c for c in a.columns if c in b.columns]
    same = b[common].equals(a[common])
    new = [c for c in a.columns if c not in b.columns]
    gone = [c for c in b.columns if c not in a.columns]
    print(f"\n3. criteria of the {len(a)} published-design runs: "
          + ("identical" if same else "DIFFERENT") + f" in the {len(common)} columns both have"
          + (f"; new columns: {', '.join(new)}" if new else "")
          + (f"; columns gone: {', '.join(gone)}" if gone else ""))
    if not same:
        diff = [c for c in common if not b[c].equals(a[c])]
        print(f"   differing: {', '.join(diff)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("revision", nargs="?", default="HEAD")
    ap.add_argument("--reps", type=int, default=31)
    ap.add_argument("--model", metavar="YAML",
                    help="the model as overrides over the package base (default: the study's); "
                         "give one both revisions know when the study's model uses options "
                         "the older one lacks")
    args = ap.parse_args()
    global MODEL
    if args.model:
        MODEL = yaml.safe_load(Path(args.model).read_text())
    sys.path.insert(0, str(ROOT / "src"))
    with tempfile.TemporaryDirectory() as tmp:
        name = export(args.revision, Path(tmp))
        sys.path.insert(0, tmp)
        before = importlib.import_module(name)
        import gearwalk as after

        print(f"before: {args.revision} ({before.__file__}); after: this tree")
        mods = {"before": before, "after": after}
        per_run(mods, args.reps)
        batches(mods, max(3, args.reps // 4))
        identical(mods)


if __name__ == "__main__":
    main()
