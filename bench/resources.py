"""Each rule's memory and time request from measured benchmarks, beside what the rules ask.

Reads Snakemake's benchmark files (``<results>/benchmarks/*.tsv``: wall time ``s``, peak
resident memory ``max_rss`` [MB], ``cpu_time``) of one or more finished studies, takes per
rule the largest ``s`` and ``max_rss`` over its jobs and the studies, and prints the request
the rules' ``resources:`` should hold (workflow/rules/*.smk, the one place they are written):

- ``mem_mb`` = 1.25 x max_rss + 300 MB, rounded up to 100 MB: on a cluster a job's memory
  also holds the job step's own Snakemake process (which reads the workflow again: about
  230 MB measured) beside the rule's script, which is what the benchmark measures;
- ``runtime`` [min] = 2 x s + 3 min (start-up, a first compilation of the simulator, a
  slower node), at least 5.

With ``--check`` it exits 1 when a rule asks for less than that (a dry run of the workflow
gives what each rule asks). ``cpu/s`` (the CPU time over the wall time) says how many cores a
job kept busy: about 1 for a serial job whatever its threads.

    .venv/bin/python bench/resources.py results results_test          # print
    .venv/bin/python bench/resources.py results results_test --check  # and compare
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RSS_FACTOR, STEP_MB = 1.25, 300
TIME_FACTOR, TIME_EXTRA_MIN, TIME_MIN = 2.0, 3, 5


def rule_names() -> list[str]:
    names = set()
    for f in (ROOT / "workflow" / "rules").glob("*.smk"):
        text = f.read_text()
        names |= set(re.findall(r"^rule (\w+):", text, re.M))
        names |= set(re.findall(r"^use rule \w+ as (\w+)", text, re.M))
    return sorted(names, key=len, reverse=True)  # the longest match first


def rule_of(stem: str, names: list[str]) -> str | None:
    for n in names:
        if stem == n or stem.startswith(n + "_"):
            return n
    return None


def measured(folders) -> dict:
    names = rule_names()
    out = {}
    for folder in folders:
        for f in sorted((Path(folder) / "benchmarks").glob("*.tsv")):
            rule = rule_of(f.stem, names)
            rows = list(csv.DictReader(f.open(), delimiter="\t"))
            if rule is None or not rows:
                continue
            row = rows[-1]
            s, rss = float(row["s"]), float(row["max_rss"])
            cpu = float(row["cpu_time"]) / s if s > 0 else 0.0
            m = out.setdefault(rule, {"s": 0.0, "max_rss": 0.0, "cpu": 0.0, "jobs": 0})
            m["s"], m["max_rss"] = max(m["s"], s), max(m["max_rss"], rss)
            m["cpu"], m["jobs"] = max(m["cpu"], cpu), m["jobs"] + 1
    return out


def request(m) -> tuple[int, int]:
    mem = math.ceil((RSS_FACTOR * m["max_rss"] + STEP_MB) / 100) * 100
    runtime = max(TIME_MIN, math.ceil(TIME_FACTOR * m["s"] / 60 + TIME_EXTRA_MIN))
    return mem, runtime


def declared() -> dict:
    """What each rule asks for: {rule: (mem_mb, runtime)} from a dry run of the study into an
    empty folder (so that every rule is planned)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d",
               str(ROOT), "-n", "--quiet", "host", "--cores", "2",
               "--config", f"results_dir={tmp}/plan"]
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise SystemExit(f"the dry run failed:\n{r.stderr}")
    out, rule = {}, None
    for line in (r.stdout + r.stderr).splitlines():
        if m := re.match(r"^rule (\w+):$", line):
            rule = m.group(1)
        elif rule and line.lstrip().startswith("resources: "):
            res = dict(kv.split("=", 1) for kv in line.split(": ", 1)[1].split(", "))
            if res.get("mem_mb", "").isdigit() and res.get("runtime", "").isdigit():  # not `all`
                out[rule] = (int(res["mem_mb"]), int(res["runtime"]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="results folders with benchmarks/")
    ap.add_argument("--check", action="store_true", help="exit 1 if a rule asks for less")
    args = ap.parse_args(argv)
    got = measured(args.results)
    have = declared() if args.check else {}
    short = []
    print(f"{'rule':<18} {'jobs':>4} {'max s':>7} {'max_rss':>8} {'cpu/s':>5}  "
          f"{'request mem_mb':>14} {'runtime':>7}" + ("   declared" if have else ""))
    for rule in sorted(got):
        m = got[rule]
        mem, runtime = request(m)
        line = (f"{rule:<18} {m['jobs']:>4} {m['s']:>7.1f} {m['max_rss']:>8.1f} "
                f"{m['cpu']:>5.2f}  {mem:>14} {runtime:>7}")
        if have:
            d = have.get(rule)
            line += f"   {d[0]} MB, {d[1]} min" if d else "   (not planned)"
            if d and (d[0] < mem or d[1] < runtime):
                short.append(rule)
                line += "  <- less than measured"
        print(line)
    if short:
        print(f"asking for less than measured: {', '.join(short)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
