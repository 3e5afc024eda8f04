"""Test session set-up: the simulator compiled once, before any test (or test worker) starts.

The numba cache is keyed by the package's source (``gearwalk._cache``); after an edit the
first simulation in every process compiles (about 10 s of one core). Without this, the
test workers and the small study's Snakemake jobs, started together, would each compile the
same code at once; here one process fills the cache and they all load it.
"""

import subprocess
import sys


def pytest_configure(config):
    if hasattr(config, "workerinput"):  # a pytest-xdist worker: the controller did it
        return
    subprocess.run([sys.executable, "-c", "import gearwalk as gw; "
                    "gw.simulate_batch([{}], memo=False); gw.simulate()"],
                   capture_output=True, check=False)
