"""Numba's on-disk cache, keyed by the package's own source.

Numba invalidates a cached function only when *its own* file changes, not when
a function it calls from another module does. The package therefore points
numba at a cache folder named after a hash of all of its ``.py`` files (set
before any kernel is compiled), so an edit anywhere recompiles everything once
and stale machine code is never loaded. ``GEARWALK_CACHE_DIR`` overrides the
parent folder (default ``~/.cache/gearwalk``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def configure() -> Path:
    """Point numba's cache at the folder for this source tree and return it."""
    import numba

    here = Path(__file__).resolve().parents[1]  # the package (gearwalk/), every sub-package
    h = hashlib.sha1()
    for f in sorted(here.rglob("*.py")):
        h.update(str(f.relative_to(here)).encode())
        h.update(f.read_bytes())
    h.update(numba.__version__.encode())
    root = Path(os.environ.get("GEARWALK_CACHE_DIR", Path.home() / ".cache" / "gearwalk"))
    path = root / f"numba-{h.hexdigest()[:16]}"
    numba.config.CACHE_DIR = str(path)
    return path


def source_digest() -> str:
    """SHA-1 of every ``.py`` file of the package (subpackages included): what a result made
    by this code is stamped with (e.g. a checkpoint, which an edit of the code invalidates)."""
    here = Path(__file__).resolve().parents[1]
    h = hashlib.sha1()
    for f in sorted(here.rglob("*.py")):
        h.update(str(f.relative_to(here)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


# numba's compile options for every compiled function of the package: cached on disk, and
# NumPy's error model (a division by zero gives inf or nan, which the kernel's divergence
# checks record, instead of a zero test before every division: see gearwalk.simulation)
JIT_OPTIONS = {"cache": True, "error_model": "numpy"}


def njit(*args, **kwargs):
    """``numba.njit`` with :data:`JIT_OPTIONS` (options given here are added to them):
    ``@njit`` or ``@njit(inline="always")``."""
    import numba

    return numba.njit(*args, **{**JIT_OPTIONS, **kwargs})


def is_cold(cache_dir: Path) -> bool:
    """True when ``cache_dir`` holds no compiled time loop for *this checkout*: numba files
    its cache per source folder (a subfolder named after the folder's path), so a second
    checkout of the same code shares the hash-named folder but not the machine code, and
    compiles again (issue 37: 52 s without a word)."""
    loop = Path(__file__).resolve().parents[1] / "kernel" / "loop.py"
    try:
        from numba.core.caching import _CacheLocator

        sub = cache_dir / _CacheLocator.get_suitable_cache_subpath(str(loop))
    except (ImportError, AttributeError):  # another numba's layout: any index of the folder
        sub = cache_dir
    return not (sub.is_dir() and any(sub.glob("**/loop.*.nbi")))


CACHE_DIR = configure()
# no compiled time loop cached for this source in this checkout: the first simulation
# compiles (about 15 s of one core)
COLD = is_cold(CACHE_DIR)
