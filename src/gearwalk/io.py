"""Parquet and JSON I/O with provenance metadata, written atomically.

Every Parquet file carries a ``gearwalk`` entry in its schema metadata: a JSON
object with the package version, column units, and whatever the stage adds
(the baseline parameter set, the constraint references, ...). Files are written
to a temporary name and renamed, so a failed stage leaves nothing half-written.
"""

from __future__ import annotations

import json
import logging
import os
import sys
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

META_KEY = b"gearwalk"


def _version() -> str:
    from . import __version__

    return __version__


def _tmp(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp{os.getpid()}")


def write_parquet(df: pd.DataFrame, path, units: dict | None = None,
                  metadata: dict | None = None) -> None:
    """Write ``df`` to ``path`` with units and provenance in the schema metadata."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(df.reset_index(drop=True), preserve_index=False)
    meta = {"package": "gearwalk", "version": _version(),
            "units": {k: v for k, v in (units or {}).items() if k in df.columns}}
    meta.update(metadata or {})
    old = table.schema.metadata or {}
    table = table.replace_schema_metadata({**old, META_KEY: json.dumps(meta, default=str)})
    tmp = _tmp(path)
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def read_parquet(path) -> pd.DataFrame:
    """Read a Parquet file; its gearwalk metadata is put in ``df.attrs``."""
    df = pd.read_parquet(path)
    df.attrs.update(read_metadata(path))
    return df


def read_metadata(path) -> dict:
    """The ``gearwalk`` metadata of a Parquet file (empty dict if none)."""
    meta = pq.read_schema(path).metadata or {}
    return json.loads(meta[META_KEY]) if META_KEY in meta else {}


def write_json(obj, path) -> None:
    """Write ``obj`` as indented JSON, atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp(path)
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=True, default=float) + "\n")
    os.replace(tmp, path)


def read_json(path):
    """Read a JSON file."""
    return json.loads(Path(path).read_text())


def write_csv(df: pd.DataFrame, path, **kw) -> None:
    """Write a CSV atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp(path)
    df.to_csv(tmp, **kw)
    os.replace(tmp, path)


def setup_logging(logfile=None, name="gearwalk") -> logging.Logger:
    """Log INFO to ``logfile`` (and warnings to stderr); return the logger."""
    logger = logging.getLogger(name)
    logger.setLevel(logging.INFO)
    logger.handlers.clear()
    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s", "%H:%M:%S")
    if logfile:
        Path(logfile).parent.mkdir(parents=True, exist_ok=True)
        fh = logging.FileHandler(logfile, mode="w")
        fh.setFormatter(fmt)
        logger.addHandler(fh)
    sh = logging.StreamHandler(sys.stderr)
    sh.setFormatter(fmt)
    sh.setLevel(logging.INFO if os.environ.get("GEARWALK_PROGRESS", "1") != "0" else logging.WARNING)
    logger.addHandler(sh)
    return logger
