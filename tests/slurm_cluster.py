"""A one-node SLURM cluster on this machine, for the cluster tests (tests/test_slurm.py).

Debian's packages (``slurm-wlm``, ``munge``; ``.ci/run`` installs them when missing) run
without systemd: ``munged``, ``slurmctld`` and ``slurmd`` are started here with their own
pid files, state, spool and log folders under one temporary folder, and stopped by
:meth:`Cluster.stop`, which also cancels every job left and checks that no daemon and no
job step (``slurmstepd``) is left running. No accounting database: the executor plugin
is told to query job states with ``squeue`` (``MinJobAge`` keeps finished jobs visible
to it for ten minutes).

The configuration is written to ``/etc/slurm/slurm.conf`` (an existing file is kept
aside and put back by :meth:`Cluster.stop`): with ``SLURM_CONF`` pointing elsewhere,
``sbatch`` works but ``srun`` inside a batch job, which the plugin's job step uses, fails
with "Could not establish a configuration source". Memory is a consumable resource
(``CR_CPU_Memory``) and enforced without cgroups: ``jobacct_gather/linux`` samples every
job step's processes each second and ``JobAcctGatherParams=OverMemoryKill`` kills a step
whose resident memory exceeds the job's ``--mem`` (the job ends ``OUT_OF_MEMORY``).

By hand (as root)::

    .venv/bin/python tests/slurm_cluster.py start    # prints the folder, leaves it running
    .venv/bin/python tests/slurm_cluster.py stop     # stops it, restores /etc/slurm
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SLURM_CONF = Path("/etc/slurm/slurm.conf")
BACKUP = SLURM_CONF.with_name("slurm.conf.gearwalk-backup")
# where `start` by hand records the running cluster, for `stop`
STATE_FILE = Path(tempfile.gettempdir()) / "gearwalk-slurm-cluster.json"
PARTITION = "gearwalk"
# the executor plugin wants an account; without an accounting database SLURM accepts any
ACCOUNT = "gearwalk"
BINARIES = ("munged", "munge", "unmunge", "slurmctld", "slurmd", "sbatch", "srun", "squeue",
            "sinfo", "scontrol", "scancel")


class Unavailable(RuntimeError):
    """SLURM cannot run here (not installed, not root, or a daemon would not start)."""


def _run(*cmd, check=True, timeout=30, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)
    if check and r.returncode != 0:
        raise Unavailable(f"{' '.join(cmd)} failed ({r.returncode}): "
                          f"{(r.stderr or r.stdout).strip()}")
    return r


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # a zombie (a daemon's exited child not yet reaped) counts as gone
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[-1][0] != "Z"
    except OSError:
        return False


def _read_pid(path: Path) -> int | None:
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def _pids_named(name: str) -> list[int]:
    """Processes whose command name is ``name`` (read from /proc; nothing is signalled)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if (d / "comm").read_text().strip() == name and _alive(int(d.name)):
                    out.append(int(d.name))
            except OSError:
                pass
    return out


def _port_in_use(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def node_memory_mb() -> int:
    """The memory the node offers: a little below what the machine has available now
    (``free -m``'s "available"), so that jobs are never promised memory that is not there."""
    info = {}
    for line in Path("/proc/meminfo").read_text().splitlines():
        key, value = line.split(":", 1)
        info[key] = int(value.split()[0]) // 1024
    return int(0.9 * info.get("MemAvailable", info["MemTotal"]))


def slurm_conf(root: Path, host: str, cpus: int, memory_mb: int) -> str:
    return f"""\
# written by gearwalk's tests/slurm_cluster.py: a one-node cluster on {host}
ClusterName=gearwalk-test
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
# no cgroups (none in a container): processes tracked through /proc
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# memory enforced without cgroups: each step's processes sampled every second, a step over
# its job's --mem killed (the job ends OUT_OF_MEMORY)
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=task=1
JobAcctGatherParams=OverMemoryKill
# no accounting database: the executor plugin reads job states with squeue, which shows a
# finished job for MinJobAge seconds (it needs at least 3 status-check intervals)
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=600
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SchedulerType=sched/backfill
# a node whose slurmd was restarted comes back by itself
ReturnToService=2
SlurmdTimeout=120
KillWait=5
InactiveLimit=0
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/log/slurmctld.log
SlurmdLogFile={root}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
NodeName={host} CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName={PARTITION} Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


class Cluster:
    """One node (this machine), one partition (:data:`PARTITION`), started by :meth:`start`."""

    def __init__(self, root: Path | None = None):
        self.root = Path(root) if root else Path(tempfile.mkdtemp(prefix="gearwalk-slurm-"))
        self.host = socket.gethostname().split(".")[0]
        self.cpus = os.cpu_count() or 1
        self.memory_mb = node_memory_mb()
        self.started_munged = False
        self.installed_conf = False
        self.had_conf = False

    # --- start ---------------------------------------------------------------------------

    def start(self, timeout: float = 60) -> "Cluster":
        missing = [b for b in BINARIES if shutil.which(b) is None]
        if missing:
            raise Unavailable(f"not installed: {', '.join(missing)} (Debian: apt-get install "
                              "slurm-wlm munge; .ci/run does it)")
        if os.geteuid() != 0:
            raise Unavailable("the test cluster runs its daemons as root (SlurmUser=root) "
                              "and writes /etc/slurm/slurm.conf: run as root")
        if _port_in_use(6817) or _port_in_use(6818) or _pids_named("slurmctld") \
                or _pids_named("slurmd"):
            raise Unavailable("a SLURM daemon already runs on this machine (port 6817/6818 "
                              "or a slurmctld/slurmd process): not starting a second one")
        if BACKUP.exists():
            raise Unavailable(f"{BACKUP} exists: a previous test cluster did not put "
                              f"{SLURM_CONF} back; restore it by hand first")
        try:
            self._start_munge()
            self._install_conf()
            for d in ("state", "spool", "log"):
                (self.root / d).mkdir(parents=True, exist_ok=True)
            _run("slurmctld")
            self._wait(lambda: _run("scontrol", "ping", check=False).stdout.count("UP") > 0,
                       timeout, "slurmctld to answer (scontrol ping)")
            _run("slurmd")
            self._wait(self._node_idle, timeout, f"node {self.host} to be idle (sinfo)")
        except BaseException as exc:
            logs = self.logs()
            self.stop()
            if isinstance(exc, Unavailable):
                raise Unavailable(f"{exc}\n{logs}") from None
            raise
        return self

    def _start_munge(self):
        probe = subprocess.run("munge -n | unmunge", shell=True, capture_output=True)
        if probe.returncode == 0:
            return  # a munged of the machine's own: used, left running
        key = Path("/etc/munge/munge.key")
        if not key.exists():
            _run("mungekey", "--create", "--keyfile", str(key))
            shutil.chown(key, "munge", "munge")
            key.chmod(0o400)
        Path("/run/munge").mkdir(parents=True, exist_ok=True)
        _run("munged", "--force", f"--pid-file={self.root}/munged.pid",
             f"--log-file={self.root}/munged.log", f"--seed-file={self.root}/munged.seed")
        self.started_munged = True
        self._wait(lambda: subprocess.run("munge -n | unmunge", shell=True,
                                          capture_output=True).returncode == 0,
                   20, "munged to answer (munge -n | unmunge)")

    def _install_conf(self):
        SLURM_CONF.parent.mkdir(parents=True, exist_ok=True)
        if SLURM_CONF.exists():
            shutil.copy2(SLURM_CONF, BACKUP)
            self.had_conf = True
        self.installed_conf = True
        SLURM_CONF.write_text(slurm_conf(self.root, self.host, self.cpus, self.memory_mb))

    def _node_idle(self) -> bool:
        r = _run("sinfo", "-h", "-N", "-o", "%N %t", check=False)
        return any(line.split()[1:] == ["idle"] for line in r.stdout.splitlines())

    @staticmethod
    def _wait(predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return
            time.sleep(0.5)
        raise Unavailable(f"timed out after {timeout:.0f} s waiting for {what}")

    # --- the node's slurmd (the fault tests) ---------------------------------------------

    def slurmd_pid(self) -> int | None:
        return _read_pid(self.root / "slurmd.pid")

    def kill_slurmd(self):
        pid = self.slurmd_pid()
        if pid:
            os.kill(pid, signal.SIGKILL)
            self._wait(lambda: not _alive(pid), 10, "slurmd to die")

    def start_slurmd(self, timeout: float = 60):
        _run("slurmd")
        self._wait(lambda: self.slurmd_pid() and _alive(self.slurmd_pid()), timeout,
                   "slurmd to start")

    # --- stop ----------------------------------------------------------------------------

    def jobs(self) -> list[str]:
        r = _run("squeue", "-h", "-o", "%i", "-t", "PD,R,CG,S", check=False)
        return r.stdout.split() if r.returncode == 0 else []

    def stop(self) -> list[str]:
        """Cancel every job, stop the daemons this cluster started, put /etc/slurm back;
        returns what was still running afterwards (empty when all went)."""
        daemons = [self.root / "slurmctld.pid", self.root / "slurmd.pid"]
        if _read_pid(self.root / "slurmctld.pid"):
            jobs = self.jobs()
            if jobs:
                _run("scancel", *jobs, check=False)
                deadline = time.monotonic() + 30
                while self.jobs() and time.monotonic() < deadline:
                    time.sleep(0.5)
        for pidfile in reversed(daemons):  # slurmd first, then slurmctld
            self._terminate(_read_pid(pidfile))
        # job steps whose slurmd went first (none normally: every job was cancelled)
        for pid in _pids_named("slurmstepd"):
            self._terminate(pid)
        if self.started_munged:
            self._terminate(_read_pid(self.root / "munged.pid"))
        if self.installed_conf:
            if self.had_conf:
                shutil.move(BACKUP, SLURM_CONF)
            else:
                SLURM_CONF.unlink(missing_ok=True)
            self.installed_conf = False
        left = [f"{name} (pid {pid})" for name in ("slurmctld", "slurmd", "slurmstepd")
                for pid in _pids_named(name)]
        if self.started_munged:
            left += [f"munged (pid {p})" for p in [_read_pid(self.root / "munged.pid")]
                     if p and _alive(p)]
        return left

    @staticmethod
    def _terminate(pid: int | None, grace: float = 15):
        if not pid or not _alive(pid):
            return
        os.kill(pid, signal.SIGTERM)
        deadline = time.monotonic() + grace
        while _alive(pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)

    def logs(self, lines: int = 15) -> str:
        out = []
        for f in sorted((self.root / "log").glob("*.log")) + [self.root / "munged.log"]:
            if f.exists():
                tail = f.read_text(errors="replace").splitlines()[-lines:]
                out.append(f"--- {f} (last {len(tail)} lines)\n" + "\n".join(tail))
        return "\n".join(out)

    def describe(self) -> dict:
        return {"root": str(self.root), "host": self.host, "cpus": self.cpus,
                "memory_mb": self.memory_mb, "partition": PARTITION, "account": ACCOUNT,
                "started_munged": self.started_munged, "had_conf": self.had_conf}


def versions() -> dict:
    """SLURM's and munge's versions (for the test's record)."""
    out = {}
    for name, cmd in (("slurm", ["sinfo", "--version"]), ("munge", ["munged", "--version"])):
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=10)
            out[name] = (r.stdout or r.stderr).strip().splitlines()[0]
        except (OSError, IndexError, subprocess.SubprocessError):
            out[name] = None
    return out


def _main(argv):
    if argv[:1] == ["start"]:
        c = Cluster().start()
        STATE_FILE.write_text(json.dumps(c.describe()))
        print(json.dumps(c.describe(), indent=1))
        print(f"running: account {ACCOUNT}, partition {PARTITION}; stop it with "
              f"`{sys.argv[0]} stop`")
        return 0
    if argv[:1] == ["stop"]:
        d = json.loads(STATE_FILE.read_text())
        c = Cluster(Path(d["root"]))
        c.started_munged, c.had_conf, c.installed_conf = d["started_munged"], d["had_conf"], True
        left = c.stop()
        STATE_FILE.unlink()
        print("still running: " + ", ".join(left) if left else "stopped; nothing left running")
        return 1 if left else 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
