"""The same study on every machine: run it under floating-point environments that stand in for
other machines, and print every reported number that differs.

A study's numbers could depend on the machine in three places: the compiled simulator (numba
compiles for the host CPU), the linear algebra (OpenBLAS picks its kernels for the CPU:
SkylakeX, Haswell, Zen, Sandybridge, ...) and NumPy's CPU-dispatched loops (its SIMD sorts
order ties differently on AVX-512, AVX2 and older CPUs). On one machine these environments
stand in for others (each ``key=value`` is an environment variable of the run):

- ``host``: as installed (numba for this CPU, OpenBLAS's and NumPy's choice for it);
- ``generic``: ``NUMBA_CPU_NAME=generic`` (its own numba cache), ``OPENBLAS_CORETYPE=
  Sandybridge`` (AVX without FMA) and ``NPY_ENABLE_CPU_FEATURES=X86_V2`` (NumPy's SSE4.2
  baseline: other sorts);
- ``haswell``: ``OPENBLAS_CORETYPE=Haswell`` (on an AMD CPU: the Intel AVX2 kernels).

Each runs the whole study cold (``snakemake all``; the paper's config unless
``--configfile``) into a folder of its own, then the report's ``summary.json`` of every
environment is compared with the first's: the README's blocks as written from each
(``python -m gearwalk readme``: what the README quotes, at its printed digits) line by line,
and every number of the summary at 4 significant digits. With ``--readme`` the blocks are
compared with the committed README's as well (the README's numbers must hold everywhere).
``--perturb`` fits each identification form again from perturbed starts (a seeded offset
of 1e-3 of each range added to each refinement's start, two seeds) and prints its J beside
the study's.

    .venv/bin/python bench/bench_machines.py                          # paper config, ~40 min
    .venv/bin/python bench/bench_machines.py --configfile config/test.yaml   # ~6 min
    .venv/bin/python bench/bench_machines.py --perturb --envs host    # the forms' stability

The output is also written to ``bench/last_machines.txt``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENVS = {
    "host": {},
    "generic": {"NUMBA_CPU_NAME": "generic", "OPENBLAS_CORETYPE": "Sandybridge",
                "NPY_ENABLE_CPU_FEATURES": "X86_V2"},
    "haswell": {"OPENBLAS_CORETYPE": "Haswell"},
}
# what a run's summary holds that is not a result
NOT_RESULTS = ("_gearwalk", "job_time_s", "elapsed_s", "stage_times", "provenance")


def run_study(name: str, env: dict, out: Path, configfile: Path | None) -> Path:
    """The whole study under ``env`` in ``out/name``; returns its summary.json."""
    wd = out / name
    if wd.exists():
        shutil.rmtree(wd)
    wd.mkdir(parents=True)
    shutil.copytree(ROOT / "config", wd / "config")
    full = {**os.environ, **env}
    if "NUMBA_CPU_NAME" in env:  # code compiled for another CPU: a cache of its own
        full["GEARWALK_CACHE_DIR"] = str(out / f"cache_{name}")
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(wd),
           "--cores", "2"]
    if configfile:
        cmd += ["--configfile", str(wd / "config" / Path(configfile).name)]
    t = time.perf_counter()
    r = subprocess.run(cmd, env=full, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{name}: the study failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    results = next(p for p in wd.iterdir() if p.is_dir() and p.name.startswith("results"))
    print(f"{name}: {' '.join(f'{k}={v}' for k, v in env.items()) or 'as installed'}: "
          f"{time.perf_counter() - t:.0f} s", flush=True)
    return results / "report" / "summary.json"


def numbers(obj, path=""):
    """``{path: value}`` of every number and string of a summary (results only)."""
    out = {}
    if isinstance(obj, dict):
        for k, v in obj.items():
            if path == "" and k in NOT_RESULTS:
                continue
            out.update(numbers(v, f"{path}.{k}" if path else str(k)))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.update(numbers(v, f"{path}[{i}]"))
    else:
        out[path] = obj
    return out


def at_digits(v, digits=4):
    if isinstance(v, float) and math.isfinite(v) and v != 0.0:
        return float(f"{v:.{digits - 1}e}")
    return v


def compare(a: dict, b: dict) -> tuple[list[str], list[str]]:
    """Lines of the README's blocks that differ, and summary numbers that differ at 4
    significant digits."""
    from gearwalk.presentation import readme

    ra, rb = readme.render(a), readme.render(b)
    lines = []
    for block in ra:
        la, lb = ra[block].splitlines(), rb[block].splitlines()
        for i in range(max(len(la), len(lb))):
            x = la[i] if i < len(la) else "(none)"
            y = lb[i] if i < len(lb) else "(none)"
            if x != y:
                lines.append(f"[{block}] {x}\n    -> {y}")
    na, nb = numbers(a), numbers(b)
    nums = [f"{k}: {na.get(k)!r} -> {nb.get(k)!r}" for k in sorted(set(na) | set(nb))
            if at_digits(na.get(k)) != at_digits(nb.get(k))]
    return lines, nums


def perturb(configfile: Path | None) -> list[str]:
    """Each form refitted from perturbed starts (two seeds): its J against the unperturbed."""
    import yaml

    from gearwalk.identification import Form, identify

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    if configfile:
        over = yaml.safe_load(Path(configfile).read_text())
        cfg["identification"]["search"].update((over.get("identification") or {}).get(
            "search") or {})
    ident = json.loads(json.dumps(cfg["identification"], sort_keys=True))  # as the workflow
    out = ["form: J unperturbed; J from perturbed starts (jitter 1e-3, seeds 1 and 2); "
           "spread"]
    for name, spec in ident["forms"].items():
        form = Form.from_config(name, spec)
        search = {**ident["search"], **(spec.get("search") or {})}
        Js = []
        for jitter, seed in ((0.0, 0), (1.0e-3, 1), (1.0e-3, 2)):
            res = identify(form, tolerances=ident["tolerances"], threads=2,
                           table3=ident["evidence"]["table3"], jitter=jitter,
                           jitter_seed=seed, **search)
            Js.append(res.score["J"])
        spread = (max(Js) - min(Js)) / min(Js)
        out.append(f"{name}: {Js[0]:.4f}; {Js[1]:.4f}, {Js[2]:.4f}; {100 * spread:.1f} %")
        print(out[-1], flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configfile", type=Path, help="merged over config/config.yaml")
    ap.add_argument("--envs", default="host,generic,haswell",
                    help=f"comma-separated, of {', '.join(ENVS)}")
    ap.add_argument("--out", type=Path, default=Path("/tmp/gearwalk_machines"))
    ap.add_argument("--readme", action="store_true",
                    help="compare every environment's README blocks with README.md too")
    ap.add_argument("--perturb", action="store_true",
                    help="also refit each identification form from perturbed starts")
    args = ap.parse_args(argv)
    names = [n for n in args.envs.split(",") if n]
    report = [f"bench_machines: {time.strftime('%Y-%m-%d %H:%M')}, "
              f"config {args.configfile or 'config/config.yaml'}"]
    summaries = {}
    for name in names:
        path = run_study(name, ENVS[name], args.out, args.configfile)
        summaries[name] = json.loads(path.read_text())
    first = names[0]
    total = 0
    for name in names[1:]:
        lines, nums = compare(summaries[first], summaries[name])
        total += len(lines) + len(nums)
        report.append(f"\n{first} -> {name}: {len(lines)} README lines and {len(nums)} "
                      "summary numbers (4 significant digits) differ")
        report += lines + nums
    if args.readme:
        from gearwalk.presentation import readme

        have = readme.blocks((ROOT / "README.md").read_text())
        for name in names:
            want = readme.render(summaries[name])
            stale = [k for k in have if have[k] != want.get(k, have[k])]
            total += len(stale)
            report.append(f"README.md against {name}: "
                          + (f"blocks {', '.join(stale)} differ" if stale else "agrees"))
    if args.perturb:
        report.append("")
        report += perturb(args.configfile)
    report.append(f"\n{total} differences")
    text = "\n".join(report)
    print(text)
    (ROOT / "bench" / "last_machines.txt").write_text(text + "\n")
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
