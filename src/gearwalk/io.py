"""Parquet and JSON I/O with provenance metadata, written atomically and verified on read.

Every Parquet file carries a ``gearwalk`` entry in its schema metadata: a JSON
object with the package version, column units, and whatever the stage adds
(the baseline parameter set, the constraint references, ...). Files are written
to a temporary name and renamed, so a failed stage leaves nothing half-written.

Integrity: pages are written with CRC checksums, which pyarrow verifies on
read, and the metadata holds a SHA-256 ``digest`` of the columns (names, types,
values) and of the rest of the metadata. :func:`read_parquet` recomputes it, so
a truncated file or a single flipped byte anywhere in the data or the metadata
raises :class:`ResultFileError` naming the file instead of flowing on.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

META_KEY = b"gearwalk"


class ResultFileError(ValueError):
    """A result file that is missing, unreadable, corrupt or inconsistent."""


def _digest(df: pd.DataFrame, meta: dict) -> str:
    """SHA-256 of the columns (names, dtypes, values) and of ``meta`` (without ``digest``)."""
    h = hashlib.sha256()
    h.update(json.dumps({k: v for k, v in meta.items() if k != "digest"}, sort_keys=True,
                        default=str).encode())
    for c in df.columns:
        col = df[c]
        h.update(f"\0{c}\0{col.dtype}\0".encode())
        if col.dtype.kind in "biufcmM":
            h.update(np.ascontiguousarray(col.to_numpy()).tobytes())
        else:
            h.update("\0".join("\x01" if v is None else repr(v) for v in col.tolist()).encode())
    return h.hexdigest()


def _version() -> str:
    from . import __version__

    return __version__


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary name beside ``path``; rename it to ``path`` on success.

    The folder is created; on an exception the temporary file is removed and
    ``path`` is left as it was, so a failed write never leaves a half-written
    or stray file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def result_name(path) -> str:
    """The last two parts of a result's path (``chunks/chunk_1.parquet``), as written into
    its provenance: the name it is to be found under, a temporary name of
    :func:`atomic_path` read as its final one. A file found under another name is a copy of
    another result (:func:`verify_results`)."""
    path = Path(path)
    m = re.fullmatch(r"\.(.*)\.tmp\d+(\.[^.]*)?", path.name)
    name = m.group(1) + (m.group(2) or "") if m else path.name
    return f"{path.parent.name}/{name}"


def write_parquet(df: pd.DataFrame, path, units: dict | None = None,
                  metadata: dict | None = None) -> None:
    """Write ``df`` to ``path`` with units and provenance in the schema metadata.

    ``units`` add to (or override) the registry's (:data:`gearwalk.units.UNITS`).
    """
    from .units import units_of

    df = df.reset_index(drop=True)
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = {"package": "gearwalk", "version": _version(),
            "units": {**units_of(df.columns),
                      **{k: v for k, v in (units or {}).items() if k in df.columns}}}
    meta.update(metadata or {})
    meta["file"] = result_name(path)
    meta = json.loads(json.dumps(meta, default=str))  # as it will read back
    meta["digest"] = _digest(table.to_pandas(), meta)
    old = table.schema.metadata or {}
    table = table.replace_schema_metadata({**old, META_KEY: json.dumps(meta)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, write_page_checksum=True)


def read_parquet(path, verify: bool = True) -> pd.DataFrame:
    """Read a Parquet file, verified; its gearwalk metadata is put in ``df.attrs``.

    Raises
    ------
    ResultFileError
        When the file is missing, unreadable, fails a page checksum, or its
        content does not match the digest written with it.
    """
    path = Path(path)
    if path.is_dir():
        raise ResultFileError(f"{path}: is a directory; allowed: a Parquet file")
    if path.exists() and not path.is_file():
        raise ResultFileError(f"{path}: not a regular file (a pipe or device); allowed: a "
                              "Parquet file")
    if not path.is_file():
        raise ResultFileError(f"{path}: no such file")
    try:
        table = pq.read_table(path, page_checksum_verification=True)
        raw = (table.schema.metadata or {}).get(META_KEY)
        meta = json.loads(raw) if raw is not None else {}
        df = table.to_pandas()
        # the footer holds the metadata twice (its own and inside the Arrow schema); a bit
        # flipped in either's name or text makes them differ
        footer = (pq.read_metadata(path).metadata or {}).get(META_KEY)
    except Exception as exc:  # pyarrow raises several types for broken files
        raise ResultFileError(f"{path}: unreadable or corrupt Parquet file ({exc})") from None
    if verify and footer != raw:
        raise ResultFileError(f"{path}: its two copies of the gearwalk metadata differ (the "
                              "file is corrupt)")
    if verify and "digest" in meta and _digest(df, meta) != meta["digest"]:
        raise ResultFileError(f"{path}: content does not match its digest (the file is "
                              "corrupt or was changed after it was written)")
    df.attrs.update(meta)
    return df


def read_metadata(path) -> dict:
    """The ``gearwalk`` metadata of a Parquet file (empty dict if none), not verified.

    Raises
    ------
    ResultFileError
        When the file is missing or not a readable Parquet file.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(f"{path}: no such file")
    try:
        meta = pq.read_schema(path).metadata or {}
        return json.loads(meta[META_KEY]) if META_KEY in meta else {}
    except Exception as exc:
        raise ResultFileError(f"{path}: unreadable Parquet metadata ({exc})") from None


JSON_KEY = "_gearwalk"  # the provenance block of a JSON result


def _plain_json(v):
    """numpy scalars and arrays as plain JSON values (a numpy bool as a bool, not 1.0)."""
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (Path, pd.Timestamp)):
        return str(v)
    raise TypeError(f"not JSON-serialisable: {type(v).__name__}")


def _json_digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=_plain_json)
                          .encode()).hexdigest()


def write_json(obj, path) -> None:
    """Write ``obj`` (a dict) as indented JSON, atomically, with a provenance block
    (``_gearwalk``: package, version and a SHA-256 digest of the content) that
    :func:`read_json` verifies."""
    if isinstance(obj, dict):
        body = json.loads(json.dumps({k: v for k, v in obj.items() if k != JSON_KEY},
                                     default=_plain_json))
        obj = {**body, JSON_KEY: {"package": "gearwalk", "version": _version(),
                                  "digest": _json_digest(body), "file": result_name(path)}}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=True, default=_plain_json) + "\n")


def read_json(path, verify: bool = True):
    """Read a JSON result: its content without the provenance block.

    Raises
    ------
    ResultFileError
        Naming the file, when it is missing, not valid JSON (e.g. truncated) or, with
        ``verify``, its content does not match its digest (edited or corrupted).
    """
    path = Path(path)
    try:
        obj = json.loads(path.read_text())
    except FileNotFoundError:
        raise ResultFileError(f"{path}: no such file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ResultFileError(f"{path}: not valid JSON (truncated or corrupt: {exc})") from None
    if isinstance(obj, dict) and JSON_KEY in obj:
        prov = obj.pop(JSON_KEY)
        if verify and (not isinstance(prov, dict) or prov.get("digest") != _json_digest(obj)):
            raise ResultFileError(f"{path}: content does not match its digest (the file was "
                                  "edited or corrupted)")
    return obj


# the JSON results the workflow writes (each with a provenance block): one of these names
# without a valid block was truncated or edited, and is made again; other JSON files are not
# ours and are left alone
RESULT_JSON = frozenset({"optimum.json", "paper_optimiser.json", "result.json", "members.json",
                         "summary.json", "criteria.json", "design.json"})
VERIFIED = ".verified.json"  # size and modification time of the files found good


def _csv_digest_path(path) -> Path:
    """The hidden file beside a CSV result that holds the SHA-256 of its bytes."""
    path = Path(path)
    return path.with_name(f".{path.name}.sha256")


def verify_results(folder, delete: bool = True) -> list[str]:
    """Check every result under ``folder`` and delete each one that fails, so that the
    workflow makes it again (with what depends on it); returns the messages.

    A JSON result (:data:`RESULT_JSON`, or any JSON with a provenance block) must be valid
    JSON whose content matches its digest (:func:`read_json`); a Parquet file must pass its
    page checksums and digest (:func:`read_parquet`) and carry gearwalk's metadata (every
    Parquet file of the results is the workflow's); a CSV table must match the digest
    written beside it; each must be found under the name it was written under. Files found
    good are recorded by size, modification and change time and inode in
    ``folder/.verified.json`` and not read again until one of these changes (a start of the
    workflow stays cheap; restoring a modification time after an edit changes the change
    time). With ``delete`` False (a dry run) nothing is deleted or written: the messages say
    what would be.

    Raises
    ------
    ResultFileError
        When a directory or pipe sits where a result file belongs (not deleted: it may hold
        anything).
    """
    folder = Path(folder)
    try:
        seen = json.loads((folder / VERIFIED).read_text())
        seen = seen if isinstance(seen, dict) else {}
    except (OSError, ValueError):
        seen = {}
    out, good, blocked = [], {}, []
    files = sorted([*folder.rglob("*.json"), *folder.rglob("*.parquet"), *folder.rglob("*.csv")])
    for f in files:
        rel = f.relative_to(folder)
        if any(part.startswith(".") for part in rel.parts) or f.name.endswith(".units.json"):
            continue
        if not f.is_file():
            blocked.append(str(f))
            continue
        try:
            st = f.stat()
            sig = [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino]
            if seen.get(str(rel)) == sig:
                good[str(rel)] = sig
                continue
            written = None
            if f.suffix == ".json":
                text = f.read_text()
                if JSON_KEY not in text:
                    if f.name not in RESULT_JSON:
                        continue  # not one of ours (e.g. a user's file)
                    raise ResultFileError(f"{f}: no provenance block (truncated, or edited "
                                          "by hand)")
                read_json(f)
                prov = json.loads(text).get(JSON_KEY)
                written = prov.get("file") if isinstance(prov, dict) else None
            elif f.suffix == ".csv":
                side = _csv_digest_path(f)
                if not side.is_file():
                    continue  # written before CSVs had digests, or not ours
                if hashlib.sha256(f.read_bytes()).hexdigest() != side.read_text().strip():
                    raise ResultFileError(f"{f}: content does not match its digest (edited "
                                          "or corrupted)")
            else:
                attrs = read_parquet(f).attrs
                if "digest" not in attrs:
                    raise ResultFileError(f"{f}: no gearwalk metadata (not written by the "
                                          "workflow, or its metadata was stripped)")
                written = attrs.get("file")
            if written is not None and written != result_name(f):
                raise ResultFileError(f"{f}: holds the result written as {written!r} (a copy "
                                      "of another result)")
            good[str(rel)] = sig
        except (ResultFileError, OSError) as exc:
            if not delete:
                out.append(f"{exc}: would be deleted and made again (a dry run)")
                continue
            out.append(f"{exc}: deleted, to be made again")
            f.unlink(missing_ok=True)
    if blocked:
        raise ResultFileError(f"{', '.join(blocked)}: a directory (or pipe) where a result "
                              "file belongs; allowed: a file (remove it, the workflow makes "
                              "the result again)")
    if delete:
        try:
            with atomic_path(folder / VERIFIED) as tmp:
                tmp.write_text(json.dumps(good, sort_keys=True) + "\n")
        except OSError:
            pass  # a read-only results folder: verified again next time
    return out


def csv_units(columns) -> dict:
    """Units of a CSV's columns: the registry's (:func:`gearwalk.units.units_of`), ``%`` for
    ``*_pct``, and a known column's unit for its ``*_wet``, ``*_icy``, ``*_paper``,
    ``*_nominal`` variants."""
    from .units import UNITS, units_of

    out = units_of(columns)
    for c in columns:
        c = str(c)
        if c in out:
            continue
        if c.endswith("_pct"):
            out[c] = "%"
            continue
        for suffix in ("_wet", "_icy", "_paper", "_nominal", "_study_nominal"):
            if c.endswith(suffix) and c[: -len(suffix)] in UNITS:
                out[c] = UNITS[c[: -len(suffix)]]
                break
    return out


def write_csv(df: pd.DataFrame, path, **kw) -> None:
    """Write a CSV atomically, with its columns' units beside it in ``<name>.units.json``
    (``{column: unit}``; what the table's readers need and a CSV header cannot hold) and the
    SHA-256 of its bytes in the hidden ``.<name>.csv.sha256`` (:func:`verify_results`)."""
    with atomic_path(path) as tmp:
        df.to_csv(tmp, **kw)
        digest = hashlib.sha256(tmp.read_bytes()).hexdigest()
    with atomic_path(_csv_digest_path(path)) as tmp:  # checked at workflow start
        tmp.write_text(digest + "\n")
    cols = list(df.columns) + ([df.index.name] if kw.get("index", True) and df.index.name
                               else [])
    units = csv_units(cols)
    if units:
        side = Path(path).with_suffix(".units.json")
        with atomic_path(side) as tmp:
            tmp.write_text(json.dumps(units, indent=1) + "\n")


def write_text(text: str, path) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def setup_logging(logfile=None, name="gearwalk") -> logging.Logger:
    """Log INFO of the package's loggers to ``logfile`` and to stderr; return the logger.

    The package's modules log to ``logging.getLogger(__name__)`` (children of
    ``gearwalk``), so configuring ``gearwalk`` once covers them all. An
    uncaught exception is logged too (``sys.excepthook``), so its traceback
    reaches the rule's log file and not only the terminal.
    ``GEARWALK_PROGRESS=0`` keeps the terminal to warnings.
    """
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
    logger.propagate = False

    def hook(kind, value, tb):
        logger.error("uncaught exception", exc_info=(kind, value, tb))

    sys.excepthook = hook
    return logger
