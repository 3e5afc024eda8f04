"""Speed of the study's stages against the batch throughput measured in the same run.

Runs the whole study cold (``snakemake all`` into a scratch results folder, the paper's
config unless ``--configfile``) with ``GEARWALK_RUN_LOG`` set, so every ``simulate_batch``
call of every job writes its size, its preparation time and its kernel time; measures the
batch throughput of DOE-like runs just before and just after; and prints per stage:

- jobs, runs, job wall time [s] (Snakemake's benchmark files), runs/s;
- the kernel's share of the job time (the rest: imports, JIT cache loading, pandas, pymoo,
  criteria, files) and the mean batch size (small batches leave a thread idle);
- runs/s against the batch throughput (the issue's target: >= 0.8 for the DOE, GSA and
  optimisation stages). Runs differ in cost (an icy or 60 s run is several DOE runs), so the
  kernel's own runs/s is printed beside it: a stage whose kernel rate is low runs costlier
  landings, one whose kernel share is low loses its time around the kernel. Jobs that run
  side by side on one thread each (the DOE and GSA chunks) show half the 2-thread rate at
  full use, and the study's jobs that come in sets (identification forms, optimisation cases)
  run two side by side on half the cores each. A run taken from the memo (a parameter set
  simulated before by the same job) is not counted as a run.

    .venv/bin/python bench/bench_stages.py                 # the paper study, ~8 min on 2 cores
    .venv/bin/python bench/bench_stages.py --configfile config/test.yaml   # the small one
    .venv/bin/python bench/bench_stages.py --out results   # and remake the study's results/
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]


def batch_rate(n=400, reps=3) -> float:
    """Median runs/s of ``n`` DOE-like runs (K_p, K_I, K_D over Table 3's ranges), all threads."""
    import gearwalk as gw
    from gearwalk.app.config import study_model

    model = study_model(yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["model"])
    rng = np.random.default_rng(0)
    sets = [{"K_p": float(rng.uniform(10, 2000)), "K_I": float(rng.uniform(0, 3000)),
             "K_D": float(rng.uniform(0, 30))} for _ in range(n)]
    gw.simulate_batch(sets[:4], base=model, memo=False)
    rates = []
    for _ in range(reps):
        t = time.perf_counter()
        gw.simulate_batch(sets, base=model, with_inputs=False, memo=False)
        rates.append(n / (time.perf_counter() - t))
    return statistics.median(rates)


# rules that run another rule's script (the batch log knows scripts, the benchmarks rules)
SCRIPT_OF = {"gsa_chunk": "doe_chunk"}


def stage_of(rule_file: str) -> str:
    """The stage (script) a benchmark file belongs to: ``doe_chunk_3`` -> ``doe_chunk``."""
    name = Path(rule_file).stem
    for prefix in ("doe_chunk", "gsa_chunk", "identify_form", "optimise_paper", "optimise"):
        if name.startswith(prefix + "_") or name == prefix:
            return SCRIPT_OF.get(prefix, prefix)
    return SCRIPT_OF.get(name, name)


def script_stage(script: str) -> str:
    """The stage of a batch log line's script (Snakemake runs ``.../tmpXXXX.<script>.py``)."""
    m = re.search(r"\.(\w+)\.py$", script) or re.search(r"(\w+)\.py$", script)
    return m.group(1) if m else script or "?"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configfile", help="a config merged over config/config.yaml")
    ap.add_argument("--keep", action="store_true", help="keep the scratch results folder")
    ap.add_argument("--out", default="results_bench",
                    help="the results folder, made afresh (results: the study's own, kept)")
    a = ap.parse_args(argv)
    before = batch_rate()
    logs = Path(tempfile.mkdtemp(prefix="gearwalk_runs_"))
    out = a.out.rstrip("/")
    shutil.rmtree(ROOT / out, ignore_errors=True)
    cmd = [str(Path(sys.executable).parent / "snakemake"), "--cores", "2", "--config",
           f"results_dir={out}"]
    if a.configfile:
        cmd += ["--configfile", a.configfile]
    env = {**os.environ, "GEARWALK_RUN_LOG": str(logs)}
    t = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        print(r.stdout[-3000:], r.stderr[-3000:])
        return 1
    after = batch_rate()
    rate = (before + after) / 2
    jobs = defaultdict(lambda: {"jobs": 0, "s": 0.0})
    for f in (ROOT / out / "benchmarks").glob("*.tsv"):
        with open(f) as fh:
            row = next(csv.DictReader(fh, delimiter="\t"))
        st = stage_of(f.name)
        jobs[st]["jobs"] += 1
        jobs[st]["s"] += float(row["s"])
    runs = defaultdict(lambda: {"runs": 0, "asked": 0, "prep": 0.0, "kernel": 0.0,
                                "batches": 0})
    for f in logs.glob("*.tsv"):
        for line in f.read_text().splitlines():
            n, prep, kern, script, asked = (line.split("\t") + ["", ""])[:5]
            st = script_stage(script)
            runs[st]["runs"] += int(n)
            runs[st]["asked"] += int(asked or n)
            runs[st]["prep"] += float(prep)
            runs[st]["kernel"] += float(kern)
            runs[st]["batches"] += 1
    print(f"cold snakemake all: {wall:.0f} s wall, {sum(j['s'] for j in jobs.values()):.0f} s "
          f"of job time; batch throughput {before:.0f} before, {after:.0f} after "
          f"(mean {rate:.0f} runs/s, 2 threads)\n")
    print(f"| stage | jobs | runs | from the memo | job time [s] | runs/s | of the batch's "
          f"{rate:.0f} | kernel share of the job | kernel runs/s | runs per batch |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    empty = {"runs": 0, "asked": 0, "prep": 0.0, "kernel": 0.0, "batches": 0}
    for st in sorted(jobs, key=lambda k: -jobs[k]["s"]):
        j, u = jobs[st], runs.get(st, empty)
        # runs simulated (a run served by the memo is not counted: no inflated rate)
        rps = u["runs"] / j["s"] if j["s"] else float("nan")
        krps = u["runs"] / u["kernel"] if u["kernel"] else float("nan")
        per = u["runs"] / u["batches"] if u["batches"] else float("nan")
        print(f"| {st} | {j['jobs']} | {u['runs']} | {u['asked'] - u['runs']} | {j['s']:.1f} | "
              f"{rps:.0f} | {rps / rate:.2f} | {u['kernel'] / j['s']:.2f} | {krps:.0f} | "
              f"{per:.0f} |")
    # jobs that run side by side (two identification forms, DOE chunks) on a thread each
    # show about half the rate at full use: the wall time is the measure that counts
    tot_runs = sum(u["runs"] for u in runs.values())
    print(f"\nruns simulated {tot_runs}, asked for {sum(u['asked'] for u in runs.values())}; "
          f"at the batch throughput alone they take {tot_runs / rate:.0f} s")
    if not a.keep and out != "results":
        shutil.rmtree(ROOT / out, ignore_errors=True)
    shutil.rmtree(logs, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
