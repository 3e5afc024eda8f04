"""The study on a real SLURM cluster: one node (this machine) started by the tests from
Debian's packages (tests/slurm_cluster.py), the small study through the cluster profile
(workflow/profiles/slurm) and the SLURM executor plugin, every job a SLURM job.

Checked: each job's request (CPUs, memory, time, as squeue shows them) is its rule's
threads and resources; a job cancelled with scancel is retried and the study finishes;
the node's slurmd killed and restarted under a running job, the same; the results equal
the local run's (``study``, tests/conftest.py) apart from timings and provenance, and the
DOE's and the GSA's responses do not depend on their number of chunks (the cluster run
uses more, as the profile's cluster.yaml does); a job over its memory request is killed
by SLURM and named with its rule and SLURM log, not left hanging. See docs/cluster.md.

Marked ``slurm`` (a fast tier skips it: ``-m "not slurm"``). Skipped, with the reason, when
SLURM is not installed (``.ci/run`` installs it) or cannot start here; ``.ci/run`` sets
GEARWALK_REQUIRE_SLURM=1, and then it fails instead.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from slurm_cluster import ACCOUNT, PARTITION, Cluster, Unavailable, versions

from gearwalk.io import read_parquet

ROOT = Path(__file__).resolve().parents[1]
PROFILE = ROOT / "workflow" / "profiles" / "slurm"
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
# the study's worker (pytest-xdist --dist loadgroup) runs the local study once: the cluster
# run is compared with it
pytestmark = pytest.mark.xdist_group("small_study")
# the cluster run's chunks: more than the local run's 2 and 2 (config/test.yaml), as the
# profile's cluster.yaml gives the paper study more
CLUSTER_CHUNKS = {"doe": {"chunks": 3}, "gsa": {"chunks": 3}}
# what differs between two runs of the same study: timings and provenance
TIMINGS = ("_gearwalk", "elapsed_s", "job_time_s")


@pytest.fixture(scope="session")
def cluster():
    c = Cluster()
    try:
        c.start()
    except Unavailable as exc:
        if os.environ.get("GEARWALK_REQUIRE_SLURM"):
            pytest.fail(f"a SLURM cluster is required (GEARWALK_REQUIRE_SLURM is set) but "
                        f"could not start: {exc}")
        pytest.skip(f"no SLURM cluster here: {exc}")
    print(f"\nSLURM test cluster: {c.describe()} {versions()}")
    try:
        yield c
    finally:
        left = c.stop()
        assert not left, f"still running after the cluster's stop: {left}\n{c.logs()}"
        shutil.rmtree(c.root, ignore_errors=True)


def node_threads():
    """The profile's threads scaled to the test node's 2 CPUs: 1 each, so that two jobs run
    side by side as in the local run, but 2 for the jobs that run alone (a 2-CPU request)."""
    profile = yaml.safe_load((PROFILE / "config.yaml").read_text())
    return [f"{rule}={2 if rule in ('nsga2', 'robust', 'uncertain') else 1}"
            for rule in profile["set-threads"]]


def cluster_cmd(wd, *args):
    """The study through the cluster profile, with this cluster's account and partition,
    threads for its one small node and what a cluster without an accounting database needs."""
    return [*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(wd), "--profile", str(PROFILE),
            "--configfile", str(wd / "config" / "test.yaml"), *args,
            "--default-resources", f"slurm_account={ACCOUNT}", f"slurm_partition={PARTITION}",
            "--set-threads", *node_threads(), "--max-threads", str(os.cpu_count()),
            # no slurmdbd: job states from squeue (the node keeps them for MinJobAge = 600 s)
            "--slurm-status-command", "squeue",
            # the first status check 1 s after a submission, not 40 (the jobs are short, and
            # squeue knows a job as soon as sbatch returns)
            "--slurm-init-seconds-before-status-checks", "1",
            # and every 2 s after, not 10: a chain of short jobs waited ~5 s per link
            "--seconds-between-status-checks", "2",
            "--slurm-keep-successful-logs"]


def planned_jobs(cmd):
    """The dry run's jobs: [{rule, wildcards, threads, mem_mb, runtime}]."""
    r = subprocess.run([*cmd, "-n", "--quiet", "host"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    jobs, job = [], None
    for line in (r.stdout + r.stderr).splitlines():
        m = re.match(r"^(?:local)?rule (\w+):$", line)
        if m:
            job = {"rule": m.group(1), "wildcards": "", "threads": 1}
            jobs.append(job)
            if job["rule"] == "all":  # no job runs (its resources are not evaluated)
                job = None
        elif job is not None and (m := re.match(r"^\s+(wildcards|threads|resources): (.*)$",
                                                 line)):
            if m.group(1) == "resources":
                res = dict(kv.split("=", 1) for kv in m.group(2).split(", "))
                job["mem_mb"], job["runtime"] = int(res["mem_mb"]), int(res["runtime"])
            elif m.group(1) == "threads":
                job["threads"] = int(m.group(2))
            else:
                job["wildcards"] = "_".join(kv.split("=", 1)[1] for kv in m.group(2).split(", "))
    return [j for j in jobs if j["rule"] != "all"]


def slurm_jobs(name):
    """Every SLURM job of a Snakemake run (its jobs' name is the run's id), as squeue shows
    them (finished ones too, for MinJobAge): {jobid: {...}}."""
    r = subprocess.run(["squeue", "-h", "--states=all", "--name", name,
                        "-o", "%i|%T|%k|%C|%m|%l|%M"], capture_output=True, text=True)
    out = {}
    for line in r.stdout.splitlines():
        jobid, state, comment, cpus, mem, limit, elapsed = line.split("|")
        out[jobid] = {"state": state, "comment": comment, "cpus": int(cpus), "mem": mem,
                      "time_limit": limit, "elapsed": elapsed}
    return out


def minutes(limit):
    """squeue's [days-]hours:minutes:seconds (or minutes:seconds) in minutes."""
    days, _, hms = limit.rpartition("-")
    parts = [int(p) for p in hms.split(":")]
    while len(parts) < 3:
        parts.insert(0, 0)
    return int(days or 0) * 1440 + parts[0] * 60 + parts[1] + parts[2] / 60


def comment(job):
    return f"rule_{job['rule']}" + (f"_wildcards_{job['wildcards']}" if job["wildcards"] else "")


class Faults(threading.Thread):
    """While the study runs: cancels the first identify_form job once it has run a second,
    then kills the node's slurmd under the first running optimise job and restarts it 3 s
    later."""

    def __init__(self, cluster, run_id):
        super().__init__(daemon=True)
        self.cluster, self.run_id = cluster, run_id
        self.cancelled = self.slurmd_victim = self.slurmd_pids = None
        self.error = None
        self.done = threading.Event()

    def running(self, prefix):
        for jobid, j in slurm_jobs(self.run_id()).items() if self.run_id() else []:
            if j["state"] == "RUNNING" and j["comment"].startswith(prefix) \
                    and minutes(j["elapsed"]) * 60 >= 1:
                return jobid, j
        return None

    def run(self):
        try:
            while not self.done.is_set() and self.cancelled is None:
                if hit := self.running("rule_identify_form"):
                    subprocess.run(["scancel", hit[0]], check=True)
                    self.cancelled = {"jobid": hit[0], **hit[1]}
                time.sleep(0.3)
            while not self.done.is_set() and self.slurmd_victim is None:
                if hit := self.running("rule_optimise_"):
                    before = self.cluster.slurmd_pid()
                    self.cluster.kill_slurmd()
                    time.sleep(3)
                    self.cluster.start_slurmd()
                    self.slurmd_pids = (before, self.cluster.slurmd_pid())
                    self.slurmd_victim = {"jobid": hit[0], **hit[1]}
                time.sleep(0.3)
        except Exception as exc:  # noqa: BLE001 - reported by the test
            self.error = exc


def summary_without_timings(folder):
    d = json.loads((folder / "results_test" / "report" / "summary.json").read_text())
    return {k: v for k, v in d.items() if k not in TIMINGS}


def responses(folder, stage):
    return read_parquet(folder / "results_test" / stage / "responses.parquet").drop(
        columns="run_time")


@pytest.mark.slurm
def test_job_over_its_memory_request_is_killed_and_named(cluster, tmp_path):
    wd = tmp_path / "over_memory"
    shutil.copytree(ROOT / "config", wd / "config")
    # less than the job step's own Snakemake process needs (about 230 MB); no retry (the
    # retry of a failed job is the next test's; here it would only fail the same way again)
    cmd = cluster_cmd(wd, "--set-resources", "doe_sample:mem_mb=150", "--retries", "0")
    t0 = time.monotonic()
    r = subprocess.run([*cmd, str(Path("results_test") / "doe" / "samples.parquet")],
                       capture_output=True, text=True, timeout=600)
    elapsed = time.monotonic() - t0
    out = r.stdout + r.stderr
    print(f"\nover-memory run: exit {r.returncode} after {elapsed:.0f} s; its last lines:\n"
          + "\n".join(out.splitlines()[-14:]))
    assert r.returncode != 0
    # named: the rule, its log, its SLURM log
    assert "gearwalk: job failed: rule doe_sample, log: results_test/logs/doe_sample.log" in out
    logs = re.findall(r"SLURM log: (\S+)", out)
    assert len(logs) == 1, out
    for log in logs:
        text = (wd / log).read_text()  # relative to the workflow's folder, as Snakemake's
        assert re.search(r"exceeded memory limit \(\d+ > 157286400\), being killed", text), text
    assert "exceeded memory limit" in out  # the last log's end, printed
    assert not (wd / "results_test" / "doe" / "samples.parquet").exists()


@pytest.mark.slurm
def test_small_study_on_slurm_survives_faults_and_matches_the_local_run(cluster, study,
                                                                         tmp_path):
    # (every job runs under the memory enforcement: the rules' requests fit)
    wd = tmp_path / "cluster_study"
    shutil.copytree(ROOT / "config", wd / "config")
    (wd / "config" / "cluster_chunks.yaml").write_text(yaml.safe_dump(CLUSTER_CHUNKS))
    cmd = cluster_cmd(wd, str(wd / "config" / "cluster_chunks.yaml"))
    plan = planned_jobs(cmd)
    assert {j["rule"] for j in plan} >= {"doe_chunk", "identify_form", "optimise", "report"}
    assert sum(j["rule"] == "doe_chunk" for j in plan) == CLUSTER_CHUNKS["doe"]["chunks"]

    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines, run_id = [], []
    faults = Faults(cluster, lambda: run_id[0] if run_id else None)
    faults.start()
    for line in proc.stdout:
        lines.append(line)
        if m := re.match(r"SLURM run ID: (\S+)", line):
            run_id.append(m.group(1))
    rc = proc.wait(timeout=1200)
    elapsed = time.monotonic() - t0
    faults.done.set()
    faults.join(10)
    out = "".join(lines)
    assert faults.error is None, f"the fault injection failed: {faults.error!r}"
    assert rc == 0, f"the cluster run failed after {elapsed:.0f} s:\n{out}"
    jobs = slurm_jobs(run_id[0])
    table = "\n".join(f"  {i:>4} {j['state']:<10} {j['comment']:<50} cpus {j['cpus']} "
                      f"mem {j['mem']} time {j['time_limit']} ran {j['elapsed']}"
                      for i, j in sorted(jobs.items(), key=lambda kv: int(kv[0])))
    print(f"\ncluster run: {elapsed:.0f} s, {len(jobs)} SLURM jobs (squeue):\n{table}")
    print(f"cancelled: {faults.cancelled}\nslurmd killed under: {faults.slurmd_victim}")
    print("Snakemake's lines on the faults:\n" + "".join(
        line for line in lines if re.search(r"restart|CANCELLED|NODE_FAIL|failed", line)))

    # every job a SLURM job, with its rule's threads, memory and time
    for job in plan:
        mine = [j for j in jobs.values() if j["comment"] == comment(job)]
        done = [j for j in mine if j["state"] == "COMPLETED"]
        assert len(done) == 1, f"{comment(job)}: {mine}"
        assert done[0]["cpus"] == job["threads"], (comment(job), done[0], job)
        assert done[0]["mem"] == f"{job['mem_mb']}M", (comment(job), done[0], job)
        assert minutes(done[0]["time_limit"]) == job["runtime"], (comment(job), done[0], job)
    assert len([j for j in jobs.values() if j["state"] == "COMPLETED"]) == len(plan)

    # the cancelled job: CANCELLED, retried as a new SLURM job that completed
    assert faults.cancelled is not None, "no identify_form job was seen running"
    assert jobs[faults.cancelled["jobid"]]["state"] == "CANCELLED"
    assert re.search(r"Trying to restart job", out)
    # the job under the killed slurmd: its step ran on (slurmstepd is not slurmd's child)
    # and completed, without a retry; the restarted slurmd took the node back
    assert faults.slurmd_victim is not None, "no optimise job was seen running"
    assert jobs[faults.slurmd_victim["jobid"]]["state"] == "COMPLETED"
    assert faults.slurmd_pids[0] != faults.slurmd_pids[1]
    assert cluster._node_idle(), "the node did not come back after slurmd's restart"

    # the same results as the local run, whatever the number of chunks
    for stage in ("doe", "gsa"):
        pd.testing.assert_frame_equal(responses(wd, stage), responses(study, stage))
    assert summary_without_timings(wd) == summary_without_timings(study)


@pytest.mark.xdist_group("slurm_plan")  # needs no study: beside the small study's worker
def test_cluster_profile_threads_do_not_follow_the_login_node():
    """Every multi-threaded rule's threads on the cluster come from the profile's set-threads:
    none follows --cores (the machine Snakemake was started on)."""
    profile = yaml.safe_load((PROFILE / "config.yaml").read_text())
    largest = max(profile["set-threads"].values())
    r = subprocess.run([*SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-d", str(ROOT),
                        "--profile", str(PROFILE), "-n", "--quiet", "host", "--cores", "512"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    threads = {}
    for m in re.finditer(r"^rule (\w+):\n(?:    .*\n)*?    threads: (\d+)$", r.stdout + r.stderr,
                         re.M):
        threads[m.group(1)] = int(m.group(2))
    assert threads, r.stdout
    assert set(threads) <= set(profile["set-threads"]), threads
    assert max(threads.values()) <= largest
