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
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .core.errors import InputError

META_KEY = b"gearwalk"
MAX_NAME = 255  # bytes of a file name on the common file systems (ext4, xfs, btrfs, tmpfs)


class ResultFileError(InputError):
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
    from .core.version import __version__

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
    if len(os.fsencode(tmp.name)) > MAX_NAME:  # a long name: its temporary one must fit too
        short = hashlib.sha1(path.name.encode()).hexdigest()[:12]
        tmp = path.with_name(f".{short}.tmp{os.getpid()}{path.suffix}")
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


# --- the job a result is written by -------------------------------------------------------


@dataclass(frozen=True)
class Job:
    """The workflow job that writes results: its rule, its named outputs, its wildcards and
    a digest of each of its ``params:`` (:func:`params_digests`). Every result written to
    one of its outputs records them (``rule``, ``output``, ``wildcards``, ``params``), so
    that the workflow's start check (:func:`verify_results`) can tell a result from a copy
    of another, from a file of another kind, and from one made with other settings."""

    rule: str
    outputs: dict  # normalised path -> output name
    wildcards: dict
    params: dict

    def provenance(self, path) -> dict:
        """The provenance of a result written to ``path``: empty when ``path`` is not one
        of the job's outputs."""
        key = self.outputs.get(_normalised(path))
        if key is None:
            return {}
        return {"rule": self.rule, "output": key, "wildcards": dict(self.wildcards),
                "params": dict(self.params)}


_JOB: Job | None = None


def _normalised(path) -> str:
    """An absolute, normalised path, a temporary name of :func:`atomic_path` read as its
    final one."""
    path = Path(path)
    m = re.fullmatch(r"\.(.*)\.tmp\d+(\.[^.]*)?", path.name)
    if m:
        path = path.with_name(m.group(1) + (m.group(2) or ""))
    return os.path.normpath(os.path.abspath(path))


def params_digests(params: dict) -> dict:
    """``{name: digest}`` of a rule's ``params:`` (SHA-256 of each value's sorted JSON, 16
    hex digits): what a result records of the settings it was made with, and what the
    workflow's start check compares with the config's."""
    return {str(k): hashlib.sha256(json.dumps(v, sort_keys=True, default=str).encode())
            .hexdigest()[:16] for k, v in params.items()}


def set_job(rule: str | None, outputs: dict | None = None, wildcards: dict | None = None,
            params: dict | None = None) -> Job | None:
    """Declare the job whose results are written from now on (``rule`` None: none).

    Parameters
    ----------
    rule : str or None
        The rule's name.
    outputs : dict
        ``{output name: path}``, the job's named outputs.
    wildcards : dict
        The job's wildcards (``{name: value}`` as strings).
    params : dict
        The job's ``params:`` values (plain Python values), recorded as digests.
    """
    global _JOB
    if rule is None:
        _JOB = None
        return None
    _JOB = Job(rule, {_normalised(p): k for k, p in (outputs or {}).items()},
               {str(k): str(v) for k, v in (wildcards or {}).items()},
               params_digests(params or {}))
    return _JOB


def job_provenance(path) -> dict:
    """What a result written to ``path`` records of the job writing it (empty outside a
    job, or for a path that is not one of its outputs)."""
    return _JOB.provenance(path) if _JOB is not None else {}


def start_job(sm, name: str = "gearwalk") -> logging.Logger:
    """A workflow script's first call: declare its job (:func:`set_job`, from the
    ``snakemake`` object's rule, named outputs, wildcards and params) and set up its
    logging (:func:`setup_logging` to the rule's log). Returns the logger."""
    set_job(sm.rule, dict(sm.output.items()), dict(sm.wildcards.items()),
            dict(sm.params.items()))
    # a job draws into files: matplotlib's file backend (the library itself chooses none)
    if "matplotlib" in sys.modules:
        sys.modules["matplotlib"].use("Agg")
    else:
        os.environ["MPLBACKEND"] = "Agg"
    return setup_logging(sm.log[0] if len(sm.log) else None, name)


def write_parquet(df: pd.DataFrame, path, units: dict | None = None,
                  metadata: dict | None = None) -> None:
    """Write ``df`` to ``path`` with units and provenance in the schema metadata.

    ``units`` add to (or override) the registry's (:data:`gearwalk.definitions.units.UNITS`).
    """
    from .definitions.units import units_of

    df = df.reset_index(drop=True)
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = {"package": "gearwalk", "version": _version(),
            "units": {**units_of(df.columns),
                      **{k: v for k, v in (units or {}).items() if k in df.columns}}}
    meta.update(metadata or {})
    meta["file"] = result_name(path)
    meta.update(job_provenance(path))
    meta = json.loads(json.dumps(meta, default=str))  # as it will read back
    meta["digest"] = _digest(table.to_pandas(), meta)
    old = table.schema.metadata or {}
    table = table.replace_schema_metadata({**old, META_KEY: json.dumps(meta)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, write_page_checksum=True)


def regular_file(path, allowed: str) -> Path:
    """``path`` as a Path when it is a regular file to read; else a
    :class:`ResultFileError` saying what it is (a directory, a pipe or device, nothing) and
    what is ``allowed`` ("a Parquet file")."""
    path = Path(path)
    if path.is_dir():
        raise ResultFileError(f"{path}: is a directory; allowed: {allowed}")
    if path.exists() and not path.is_file():
        raise ResultFileError(f"{path}: not a regular file (a pipe or device); allowed: "
                              f"{allowed}")
    if not path.is_file():
        raise ResultFileError(f"{path}: no such file")
    return path


def read_parquet(path, verify: bool = True) -> pd.DataFrame:
    """Read a Parquet file, verified; its gearwalk metadata is put in
    ``df.attrs["gearwalk"]`` (package, version, ``units`` of the columns, the job that wrote
    it, what the stage adds), its keys also directly in ``df.attrs``.

    Raises
    ------
    ResultFileError
        When the file is missing, unreadable, fails a page checksum, or its
        content does not match the digest written with it.
    """
    path = regular_file(path, "a Parquet file")
    try:
        table = pq.read_table(path, page_checksum_verification=True)
        raw = (table.schema.metadata or {}).get(META_KEY)
        meta = json.loads(raw) if raw is not None else {}
        if not isinstance(meta, dict):
            raise ResultFileError(f"{path}: its gearwalk metadata is a JSON "
                                  f"{type(meta).__name__}, not an object (the file was not "
                                  "written by gearwalk, or was edited)")
        df = table.to_pandas()
        # the footer holds the metadata twice (its own and inside the Arrow schema); a bit
        # flipped in either's name or text makes them differ
        footer = (pq.read_metadata(path).metadata or {}).get(META_KEY)
    except ResultFileError:
        raise
    except Exception as exc:  # pyarrow raises several types for broken files
        raise ResultFileError(f"{path}: unreadable or corrupt Parquet file ({exc})") from None
    if verify and footer != raw:
        raise ResultFileError(f"{path}: its two copies of the gearwalk metadata differ (the "
                              "file is corrupt)")
    if verify and "digest" in meta and _digest(df, meta) != meta["digest"]:
        raise ResultFileError(f"{path}: content does not match its digest (the file is "
                              "corrupt or was changed after it was written)")
    df.attrs.update(meta)  # (flat, as the stages read it)
    df.attrs["gearwalk"] = dict(meta)  # and under one key: the documented place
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
        meta = json.loads(meta[META_KEY]) if META_KEY in meta else {}
    except Exception as exc:
        raise ResultFileError(f"{path}: unreadable Parquet metadata ({exc})") from None
    if not isinstance(meta, dict):
        raise ResultFileError(f"{path}: its gearwalk metadata is a JSON {type(meta).__name__}, "
                              "not an object (the file was not written by gearwalk, or was "
                              "edited)")
    return meta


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
                                  "digest": _json_digest(body), "file": result_name(path),
                                  **job_provenance(path)}}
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
    return read_json_provenance(path, verify)[0]


def read_json_provenance(path, verify: bool = True) -> tuple:
    """A JSON result read once: ``(content, provenance block)``, the block None when the
    file has none (not written by gearwalk); raises as :func:`read_json`."""
    path = Path(path)
    try:
        obj = json.loads(path.read_text())
    except FileNotFoundError:
        raise ResultFileError(f"{path}: no such file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ResultFileError(f"{path}: not valid JSON (truncated or corrupt: {exc})") from None
    prov = None
    if isinstance(obj, dict) and JSON_KEY in obj:
        prov = obj.pop(JSON_KEY)
        if verify and (not isinstance(prov, dict) or prov.get("digest") != _json_digest(obj)):
            raise ResultFileError(f"{path}: content does not match its digest (the file was "
                                  "edited or corrupted)")
    return obj, prov


VERIFIED = ".verified.json"  # what was found good: size, times, inode, expected settings
FUTURE_SLACK = 60.0  # s: a result dated further ahead than this is refused (clock skew)


def csv_provenance_path(path) -> Path:
    """The hidden file beside a CSV result that holds the SHA-256 of its bytes and the
    job that wrote it."""
    path = Path(path)
    return path.with_name(f".{path.name}.provenance.json")


def csv_provenance(path) -> dict | None:
    """What the hidden file beside a CSV result records (``sha256`` of its bytes, the job
    that wrote it), None when there is none; :class:`ResultFileError` when it is damaged."""
    side = csv_provenance_path(path)
    try:
        prov = json.loads(side.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        raise ResultFileError(f"{path}: its provenance {side.name} is damaged") from None
    return prov if isinstance(prov, dict) else {}


def csv_matches(path, prov: dict) -> bool:
    """Whether a CSV's bytes are the ones its provenance (:func:`csv_provenance`) records."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest() == prov.get("sha256")


def units_path(path) -> Path:
    """The ``<name>.units.json`` beside a CSV result: its columns' units."""
    return Path(path).with_suffix(".units.json")


def read_csv(path) -> pd.DataFrame:
    """A CSV result with its columns' units (from :func:`units_path`, empty without one) in
    ``df.attrs["gearwalk"]["units"]``, as :func:`read_parquet` puts a Parquet file's.

    Raises
    ------
    ResultFileError
        When the table or its units file cannot be read (not text, truncated, corrupt).
    """
    path = Path(path)
    try:
        df = pd.read_csv(path)
    except (UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise ResultFileError(f"{path}: unreadable or corrupt CSV file "
                              f"({' '.join(str(exc).split())})") from None
    units, side = {}, units_path(path)
    if side.is_file():
        try:
            units = json.loads(side.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise ResultFileError(f"{side}: the CSV's units file is not valid JSON (truncated "
                                  "or corrupt)") from None
    df.attrs["gearwalk"] = {"units": units, "file": path.name}
    return df


@dataclass(frozen=True)
class OutputSpec:
    """One output of the workflow, as the start check (:func:`verify_results`) knows it.

    Attributes
    ----------
    rule, output : str
        The rule and the name of its output.
    pattern : str
        The output's path relative to the results folder, wildcards in braces
        (``doe/chunks/chunk_{chunk}.parquet``).
    regex : str
        A regular expression matching exactly the paths of this output (relative to the
        results folder, ``/``-separated), one named group per wildcard.
    params : callable or None
        ``params(wildcards) -> {name: digest}`` of the rule's ``params:`` under the config
        (:func:`params_digests`); None: not compared.
    """

    rule: str
    output: str
    pattern: str
    regex: str
    params: object = None

    @classmethod
    def from_pattern(cls, rule: str, output: str, pattern: str, params=None) -> "OutputSpec":
        """The spec of an output given by its pattern (``doe/chunks/chunk_{chunk}.parquet``,
        each wildcard one path part of anything but ``/``)."""
        parts = re.split(r"\{(\w+)\}", pattern)
        regex = "".join(re.escape(s) if i % 2 == 0 else f"(?P<{s}>[^/]+)"
                        for i, s in enumerate(parts))
        return cls(rule, output, pattern, regex, params)

    def folders(self) -> list[str]:
        """The literal folders of the pattern (``doe``, ``doe/chunks``), before any
        wildcard."""
        literal = self.pattern.split("{", 1)[0]
        parts = literal.split("/")[:-1]
        return ["/".join(parts[:i + 1]) for i in range(len(parts))]


def _content_provenance(f: Path) -> dict:
    """Verify one result's content and return what it records of the job that wrote it
    (``rule``, ``output``, ``wildcards``, ``params``; absent keys for a file written
    outside a job). Raises :class:`ResultFileError` naming the fault."""
    if f.suffix == ".json":
        _, prov = read_json_provenance(f)  # a block that does not match its digest raises
        if prov is None:
            raise ResultFileError(f"{f}: no provenance block (truncated, edited by hand, or not "
                                  "written by the workflow)")
        return prov if isinstance(prov, dict) else {}
    if f.suffix == ".csv":
        prov = csv_provenance(f)
        if prov is None:
            raise ResultFileError(f"{f}: no provenance beside it "
                                  f"({csv_provenance_path(f).name} is missing: the table was "
                                  "edited, or not written by the workflow)")
        if not csv_matches(f, prov):
            raise ResultFileError(f"{f}: content does not match its digest (edited or "
                                  "corrupted)")
        return prov
    attrs = read_parquet(f).attrs
    if "digest" not in attrs:
        raise ResultFileError(f"{f}: no gearwalk metadata (not written by the workflow, or its "
                              "metadata was stripped)")
    return attrs


def _provenance_fault(prov: dict, spec: OutputSpec, wildcards: dict, expected) -> str | None:
    """What is wrong with a verified result's provenance at ``spec``'s path, or None."""
    what = f"rule {spec.rule}'s {spec.output!r} output"
    rule, out = prov.get("rule"), prov.get("output")
    if rule is None:
        return (f"written outside the workflow (e.g. by python -m gearwalk simulate --out, or by "
                f"a version that did not record its rule) where {what} belongs")
    if (rule, out) != (spec.rule, spec.output):
        return (f"holds rule {rule}'s {out!r} output where {what} belongs (a copy of another "
                "result, or a file of another kind)")
    have = {str(k): str(v) for k, v in (prov.get("wildcards") or {}).items()}
    if have != wildcards:
        show = lambda w: ", ".join(f"{k}={v}" for k, v in sorted(w.items()))  # noqa: E731
        return (f"holds the result for {show(have) or 'no wildcards'} where the one for "
                f"{show(wildcards)} belongs (a copy of another result)")
    if expected is not None:
        made = prov.get("params") or {}
        differ = sorted(k for k in set(made) | set(expected) if made.get(k) != expected.get(k))
        if differ:
            return (f"was made with other settings than this config's (the config changed "
                    f"rule {spec.rule}'s params: {', '.join(differ)})")
    return None


def verify_results(folder, outputs, delete: bool = True) -> list[str]:
    """Check every result of the workflow under ``folder`` and delete each one that fails,
    so that the workflow makes it again (with what depends on it); returns the messages.

    Only files at the workflow's own output paths (``outputs``) are looked at: any other
    file under ``folder`` is left alone, whatever its name or kind. A result must pass its
    content checks (a JSON result's provenance block and digest, a Parquet file's page
    checksums, digest and metadata, a CSV table's digest beside it) and record the job
    that wrote it: the rule and output its path belongs to (not a copy of another result,
    nor a file of another kind), the same wildcards, and the same settings (each of the
    rule's ``params:``) as the config gives now. Files found good are recorded by size,
    modification and change time, inode and the settings expected in
    ``folder/.verified.json`` and not read again until one of these changes (a start of
    the workflow stays cheap; restoring a modification time after an edit changes the
    change time). With ``delete`` False (a dry run) nothing is deleted or written: the
    messages say what would be.

    Parameters
    ----------
    folder : path
        The results folder.
    outputs : list of OutputSpec
        The workflow's outputs.
    delete : bool
        Delete what fails (else only say it).

    Raises
    ------
    ResultFileError
        When a directory or pipe sits where a result file belongs, a file where one of the
        workflow's folders belongs, or a result is dated in the future (none is deleted:
        they may hold anything; the message says what to do).
    """
    import re as _re

    folder = Path(folder)
    specs = [(s, _re.compile(s.regex)) for s in outputs]
    try:
        seen = json.loads((folder / VERIFIED).read_text())
        seen = seen if isinstance(seen, dict) else {}
    except (OSError, ValueError):
        seen = {}
    out, good, blocked, future = [], {}, [], []
    for d in sorted({d for s, _ in specs for d in s.folders()}):
        q = folder / d
        if q.exists() and not q.is_dir():
            blocked.append(f"{q}: a file where the workflow's folder {d}/ belongs")
    now = time.time()
    files = sorted([*folder.rglob("*.json"), *folder.rglob("*.parquet"), *folder.rglob("*.csv")])
    for f in files:
        rel = f.relative_to(folder).as_posix()
        if any(part.startswith(".") for part in rel.split("/")):
            continue
        match = next(((s, m) for s, rx in specs for m in [rx.fullmatch(rel)] if m), None)
        if match is None:
            continue  # not at one of the workflow's output paths: never touched
        spec, m = match
        if not f.is_file():
            blocked.append(f"{f}: a directory (or pipe) where a result file belongs")
            continue
        wildcards = {k: v for k, v in m.groupdict().items() if v is not None}
        try:
            expected = spec.params(wildcards) if spec.params is not None else None
            st = f.stat()
            if st.st_mtime > now + FUTURE_SLACK:
                future.append(f"{f} ({time.strftime('%Y-%m-%d %H:%M', time.localtime(st.st_mtime))})")
                continue
            sig = [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino,
                   hashlib.sha1(json.dumps(expected, sort_keys=True).encode()).hexdigest()[:12]]
            if seen.get(rel) == sig:
                good[rel] = sig
                continue
            fault = _provenance_fault(_content_provenance(f), spec, wildcards, expected)
            if fault:
                raise ResultFileError(f"{f}: {fault}")
            good[rel] = sig
        except (ResultFileError, OSError) as exc:
            if not delete:
                out.append(f"{exc}: would be deleted and made again (a dry run)")
                continue
            out.append(f"{exc}: deleted, to be made again")
            f.unlink(missing_ok=True)
            if f.suffix == ".csv":
                csv_provenance_path(f).unlink(missing_ok=True)
    if blocked:
        raise ResultFileError("; ".join(blocked) + "; allowed: a file at each result's path "
                              "and a folder at each of the workflow's folders (remove or "
                              "rename what is there: the workflow makes the results again)")
    if future:
        raise ResultFileError(
            f"{', '.join(future)}: modified in the future (this machine's clock says "
            f"{time.strftime('%Y-%m-%d %H:%M')}): Snakemake cannot order such a file against "
            "what it makes now; allowed: files dated now or earlier (`touch` them to adopt "
            "them, or delete them to make them again)")
    if delete:
        try:
            with atomic_path(folder / VERIFIED) as tmp:
                tmp.write_text(json.dumps(good, sort_keys=True) + "\n")
        except OSError:
            pass  # a read-only results folder: verified again next time
    return out


def csv_units(columns) -> dict:
    """Units of a CSV's columns: the registry's (:func:`gearwalk.definitions.units.units_of`), ``%`` for
    ``*_pct``, and a known column's unit for its ``*_wet``, ``*_icy``, ``*_paper``,
    ``*_nominal`` variants."""
    from .definitions.units import UNITS, units_of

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
    SHA-256 of its bytes with the job that wrote it in the hidden
    ``.<name>.csv.provenance.json`` (:func:`verify_results`)."""
    with atomic_path(path) as tmp:
        df.to_csv(tmp, **kw)
        digest = hashlib.sha256(tmp.read_bytes()).hexdigest()
    with atomic_path(csv_provenance_path(path)) as tmp:  # checked at workflow start
        tmp.write_text(json.dumps({"sha256": digest, **job_provenance(path)},
                                  sort_keys=True) + "\n")
    cols = list(df.columns) + ([df.index.name] if kw.get("index", True) and df.index.name
                               else [])
    units = csv_units(cols)
    if units:
        with atomic_path(units_path(path)) as tmp:
            tmp.write_text(json.dumps(units, indent=1) + "\n")


def duplicate_keys(text: str) -> list[str]:
    """The keys a YAML document gives twice in one mapping (``"K_p" (lines 3 and 9) in
    model``), which a YAML reader silently resolves to the last. Empty when there are none
    (or the text is not YAML: the reader names that)."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    found = []

    def mapping(loader, node, deep=False):
        seen = {}
        for k_node, _ in node.value:
            try:
                k = loader.construct_object(k_node, deep=True)
            except yaml.YAMLError:
                continue
            try:
                hash(k)
            except TypeError:
                continue
            here = (k_node.start_mark.line, k_node.start_mark.column)
            if k in seen:
                (l0, c0), (l1, c1) = seen[k], here
                found.append(f"{k!r} (lines {l0 + 1} and {l1 + 1})" if l0 != l1 else
                             f"{k!r} (line {l0 + 1}, columns {c0 + 1} and {c1 + 1})")
            else:
                seen[k] = here
        return loader.construct_mapping(node, deep=deep)

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    try:
        yaml.load(text, Loader=Loader)
    except yaml.YAMLError:
        return []
    return found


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
        from .core.errors import interrupted, one_line

        if interrupted(value):  # Ctrl-C: the job's own rerun recovers, nothing to debug
            logger.error("interrupted")
        elif isinstance(value, InputError):  # a user's input: the message says it all
            logger.error("error: %s", one_line(value))
        else:  # a bug in the code: its traceback
            logger.error("uncaught exception", exc_info=(kind, value, tb))

    sys.excepthook = hook
    return logger
