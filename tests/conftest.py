"""Test session set-up: the simulator compiled once, before any test (or test worker) starts.

The numba cache is keyed by the package's source (``gearwalk.core.cache``); after an edit the
first simulation in every process compiles (about 10 s of one core). Without this, the
test workers and the small study's Snakemake jobs, started together, would each compile the
same code at once; here one process fills the cache and they all load it.

Also the small study, run once and shared by the tests that read it (``study``).
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config):
    if hasattr(config, "workerinput"):  # a pytest-xdist worker: the controller did it
        return
    subprocess.run([sys.executable, "-c", "import gearwalk as gw; "
                    "gw.simulate_batch([{}], memo=False); gw.simulate()"],
                   capture_output=True, check=False)


@pytest.fixture(scope="session")
def study(tmp_path_factory):
    """The small study (config/test.yaml) run locally on 2 cores, once per test session (per
    pytest-xdist worker: the tests that use it share the ``small_study`` group): its folder."""
    wd = tmp_path_factory.mktemp("study")
    shutil.copytree(ROOT / "config", wd / "config")
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(wd),
           "--configfile", str(wd / "config" / "test.yaml"), "--cores", "2"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"the small study failed:\n{r.stdout}\n{r.stderr}")
    return wd


# the kind of each test file (pyproject.toml registers the markers): unit files simulate no
# landing (the known-answer files, tests/test_known_answers_*.py, included: a stand-in
# simulator where a function runs landings); workflow files run Snakemake; the rest are
# integration tests (they simulate)
UNIT = {"test_architecture.py", "test_verdicts.py", "test_readme.py", "test_io.py",
        "test_sensitivity.py", "test_control.py", "test_model.py", "test_sampling.py"}
WORKFLOW = {"test_workflow.py", "test_slurm.py"}


def _is_unit(name: str) -> bool:
    return name in UNIT or name.startswith("test_known_answers_")


def pytest_collection_modifyitems(config, items):
    for item in items:
        name = item.path.name
        kind = "unit" if _is_unit(name) else "workflow" if name in WORKFLOW else "integration"
        item.add_marker(getattr(pytest.mark, kind))
