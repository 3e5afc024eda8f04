"""Command line: ``python -m gearwalk simulate|compare|params|sets|adopt-set|inspect|readme``.

Every failure (a bad parameter, an output path that cannot be written, a file
that is not a readable gearwalk Parquet file) ends in one line ``error: ...`` on
stderr and exit code 2, and nothing is written: output paths are checked before
anything is simulated, and files are written through temporary names.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path

from ..core.errors import InputError
from ..definitions.parameters import PARAMETERS, ParameterError
from ..sets import resolve


class CliError(InputError):
    """A command-line input that cannot be used."""


def parse_set(items) -> dict:
    """Parse ``["K_p=500", "runway=wet", "b=none"]`` into overrides.

    A value is a number when it parses as one, ``None`` for ``none``/``null``,
    and a string otherwise (the parameter checks then say what is allowed). A
    name given twice is an error.
    """
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError(f"--set {item!r}: expected NAME=VALUE")
        name, text = item.split("=", 1)
        name = name.strip()
        text = text.strip()
        if name not in PARAMETERS:
            raise ParameterError(f"unknown parameter {name!r}; allowed: " + ", ".join(PARAMETERS))
        if name in out:
            raise ParameterError(f"--set {name}: given more than once")
        if text.lower() in ("none", "null"):
            value = None
        else:
            try:
                value = float(text)
            except ValueError:
                value = text
        out[name] = value
    return out


def read_params_file(path, config: bool = False) -> dict:
    """Parameter values from a YAML (or JSON) file: ``{name: value}`` or a ``model:`` section.

    With ``config`` (the file is a study config, ``--config``), a file without a ``model:``
    section (an overlay of other settings) gives no values."""
    import yaml

    path = Path(path)
    if path.is_dir():
        raise CliError(f"{path}: is a directory; allowed: a YAML file of parameter values")
    if path.exists() and not path.is_file():
        raise CliError(f"{path}: not a regular file (a pipe or device); allowed: a YAML file")
    if not path.is_file():
        raise CliError(f"{path}: no such file")
    try:
        text = path.read_text()
        data = yaml.safe_load(text)
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise CliError(f"{path}: not a YAML file ({exc})") from None
    from ..io import duplicate_keys

    dups = duplicate_keys(text)
    if dups:
        raise CliError(f"{path}: gives {', '.join(dups)} twice in one mapping (YAML keeps "
                       "only the last, silently); allowed: each key once")
    if isinstance(data, dict) and "model" in data:
        if not isinstance(data["model"], dict):
            raise CliError(f"{path}: model: value {data['model']!r} is not a mapping of "
                           "parameter names to values")
        data = data["model"]
    elif config:
        # a study config without a model: section (an overlay such as config/test.yaml)
        # leaves the study's model as it is
        return {}
    if not isinstance(data, dict):
        raise CliError(f"{path}: expected a mapping of parameter names to values")
    preset = data.get("preset")
    if preset is not None and not isinstance(preset, str):
        raise CliError(f"{path}: preset: value {preset!r} is not a parameter set's name; "
                       "allowed: one name (python -m gearwalk sets lists them) or null")
    return data


def check_output(path, what: str, suffixes) -> Path:
    """Check before any work that ``path`` can be written as a new file with a known suffix."""
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise CliError(f"{what} {path}: unknown file type {path.suffix or '(none)'!r}; allowed: "
                       + ", ".join(sorted(suffixes)))
    from ..io import MAX_NAME

    if len(os.fsencode(path.name)) > MAX_NAME:
        raise CliError(f"{what} {path.name[:40]}...: the file name is "
                       f"{len(os.fsencode(path.name))} bytes long; allowed: at most "
                       f"{MAX_NAME} (the file system's limit)")
    if path.is_dir():
        raise CliError(f"{what} {path}: is a directory; give a file name")
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise CliError(f"{what} {path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CliError(f"{what} {path}: cannot write in {parent} (permission denied)")
    import tempfile

    try:  # os.access says yes to root on read-only file systems (/proc, a ro mount): probe
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".gearwalk-probe-"):
            pass
    except OSError as exc:
        raise CliError(f"{what} {path}: cannot write in {parent} ({exc.strerror or exc})") \
            from None
    return path


def _plot_suffixes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    try:
        return {f".{k}" for k in fig.canvas.get_supported_filetypes()}
    finally:
        plt.close(fig)


def _cmd_simulate(args) -> int:
    model = args.model
    overrides = {}
    for path, is_config in ((args.config, True), (args.params, False)):
        if path:  # a file's `preset:` names its parameter set
            data = dict(read_params_file(path, config=is_config))
            if "preset" in data:
                model = data.pop("preset")
            overrides.update(data)
    overrides.update(parse_set(args.set))
    params = resolve(overrides, model)  # validate before anything is computed or written
    from .config import model_warnings

    for msg in model_warnings(params, prefix=""):
        print(f"warning: {msg}", file=sys.stderr)
    out = check_output(args.out, "--out", {".parquet"}) if args.out else None
    plot = check_output(args.plot, "--plot", _plot_suffixes()) if args.plot else None
    from ..definitions.criteria import CRITERIA_UNITS
    from ..io import atomic_path, write_parquet
    from ..simulation import criteria, simulate

    result = simulate(overrides, model=model)
    crit = criteria(result)
    from ..presentation.regime import regime_faults

    faults = regime_faults(crit, result.params["sigma_m"], "this run")
    if faults:  # the criteria then describe a brake at its limit, not anti-skid braking
        print("warning: the anti-skid does not regulate: " + "; ".join(faults), file=sys.stderr)
    if result.status != "ok":
        from .config import model_warnings

        named = model_warnings(result.params, prefix="")
        print(f"warning: the run ended with status {result.status!r}"
              + (f"; the implausible values that may cause it: {'; '.join(named)}" if named
                 else ""), file=sys.stderr)
    if args.json:
        print(json.dumps(crit, indent=2))
    else:
        width = max(len(k) for k in crit)
        for k, v in crit.items():
            unit = CRITERIA_UNITS.get(k, "")
            val = f"{v:.6g}" if isinstance(v, float) else str(v)
            print(f"{k:<{width}}  {val:>12}  {unit}")

    def draw():
        if plot:
            from ..runplots import fig4

            fig4({"this run": result.to_frame()}, plot, title=_title(overrides, model))

    if out:  # the series file is renamed into place only when the plot succeeded too
        with atomic_path(out) as tmp:
            write_parquet(result.to_frame(), tmp,
                          metadata={"parameters": result.params, "criteria": crit,
                                    "status": result.status, "parameter_set": model})
            draw()
    else:
        draw()
    return 0


def _title(overrides: dict, model: str) -> str:
    """A plot title that says what the run is: its parameters that differ from the set's."""
    base = resolve({}, model)
    diff = {k: v for k, v in resolve(overrides, model).items() if base.get(k) != v}
    if not diff:
        return f"{model} (the parameter set as it is)"
    shown = ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                      for k, v in list(diff.items())[:6])
    return f"{model} with {shown}" + (f" (+{len(diff) - 6} more)" if len(diff) > 6 else "")


def _cmd_compare(args) -> int:
    """Two saved runs side by side: their criteria and their differing parameters."""
    from ..definitions.criteria import CRITERIA_UNITS
    from ..io import read_parquet

    plot = check_output(args.plot, "--plot", _plot_suffixes()) if args.plot else None
    runs = []
    for path in (args.a, args.b):
        df = read_parquet(path)
        if "criteria" not in df.attrs:
            raise CliError(f"{path}: has no criteria in its metadata (save runs with "
                           "python -m gearwalk simulate --out)")
        runs.append((Path(path).stem, df))
    (na, a), (nb, b) = runs
    ca, cb = a.attrs["criteria"], b.attrs["criteria"]
    print(f"{'criterion':<14} {'unit':<6} {na:>14} {nb:>14} {'change':>10}")
    for k in ca:
        x, y = ca[k], cb.get(k)
        if isinstance(x, (int, float)) and isinstance(y, (int, float)):
            ch = f"{100.0 * (y / x - 1.0):+.1f} %" if x else ""
            print(f"{k:<14} {CRITERIA_UNITS.get(k, ''):<6} {x:>14.6g} {y:>14.6g} {ch:>10}")
        else:
            print(f"{k:<14} {'':<6} {str(x):>14} {str(y):>14}")
    pa, pb = a.attrs.get("parameters", {}), b.attrs.get("parameters", {})
    diff = {k: (pa.get(k), pb.get(k)) for k in sorted(set(pa) | set(pb)) if pa.get(k) != pb.get(k)}
    print("\nparameters that differ:" + ("" if diff else " none"))
    for k, (x, y) in diff.items():
        print(f"  {k:<14} {x!s:>14} {y!s:>14}")
    if plot:
        from ..runplots import fig4

        title = ("; ".join(f"{k}: {x} vs {y}" for k, (x, y) in list(diff.items())[:4])
                 or "the same parameters")
        fig4({na: a, nb: b}, plot, title=title)
    return 0


def _cmd_params(args) -> int:
    from .. import sets
    from ..definitions.parameters import BASE_SOURCES, allowed

    chain, name = [], args.model
    while name:  # the set and the sets it is layered on, nearest first
        chain.append(sets.load(name))
        name = chain[-1].base

    def value_source(k, spec):
        for ps in chain:
            if k in ps.own:
                return ps.own[k], f"{ps.name}: {ps.sources[k]}"
        return spec.default, BASE_SOURCES[k]

    rows = []
    for k, spec in PARAMETERS.items():
        v, src = value_source(k, spec)
        rows.append((k, spec.unit, "none" if v is None else str(v), allowed(spec),
                     spec.description, src))
    keys = ("name", "unit", "value", "allowed", "description", "source")
    if args.json:
        print(json.dumps({"parameter_set": args.model,
                          "parameters": [dict(zip(keys, r)) for r in rows]}, indent=1))
        return 0
    print(f"parameter set: {args.model or 'none (the package base values)'}"
          + (f" -- {chain[0].description}" if chain else ""))
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    for r in rows:
        print(f"{r[0]:<{w[0]}}  {r[1]:<{w[1]}}  {r[2]:>{w[2]}}  {r[3]:<{w[3]}}  {r[4]}"
              + (f"  [{r[5]}]" if args.sources else ""))
    return 0


def _cmd_sets(args) -> int:
    from .. import sets

    for name in sets.available():
        ps = sets.load(name)
        default = " (default)" if name == sets.DEFAULT else ""
        print(f"{name}{default}: {ps.description}; {len(ps.own)} values over "
              f"{ps.base or 'the package base values'}")
    return 0


def _cmd_adopt(args) -> int:
    from .. import sets

    ps = sets.read(args.path)  # checked: known parameters, allowed values, every source
    name = args.name or ps.name
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise CliError(f"--name: value {name!r} is not a set name; allowed: letters, digits "
                       "and _ (not starting with a digit): the set's file name in the package")
    chain, b = [], ps.base  # the bases under it: itself among them would never resolve
    while b is not None and b not in chain:
        chain.append(b)
        b = sets.load(b).base if b != name else None
    if name in chain:
        raise CliError(f"--name: value {name!r}: the set's base chain {' -> '.join(chain)} "
                       "comes back to it (it would never resolve); allowed: another name, or "
                       "another base")
    dest = sets.folder() / f"{name}.yaml"
    if name in sets.available() and not args.force:
        raise CliError(f"--name: value {name!r} is a set the package has already ({dest}); "
                       "allowed: another name, or --force to replace it")
    if not os.access(dest.parent, os.W_OK):
        raise CliError(f"cannot write {dest} (permission denied): adopt in a source checkout")
    # under the name it is adopted as (the file's own name: field says so too)
    sets.ParameterSet(name, ps.description, ps.base, ps.own, ps.sources).write(dest)
    sets.load.cache_clear()
    print(f"adopted {args.path} as parameter set {name!r} ({dest}); review and commit it")
    return 0


def _summary_of(df, full: bool) -> None:
    import pandas as pd

    num = df.select_dtypes("number")
    if not num.empty:
        with pd.option_context("display.width", 160, "display.max_columns", 12,
                               "display.max_rows", None if full else 60):
            print("\nsummary:")
            print(num.describe().T[["mean", "std", "min", "max"]].to_string())


def _columns_of(df, units: dict) -> None:
    print("\ncolumns:")
    for c in df.columns:
        print(f"  {str(c):<24} {str(df[c].dtype):<10} {units.get(c, '')}")


def _inspect_parquet(path: Path, full: bool) -> None:
    from ..io import read_parquet

    df = read_parquet(path)
    meta = df.attrs.get("gearwalk", {})
    units = meta.get("units", {})
    print(f"{path}: Parquet table, {len(df)} rows x {len(df.columns)} columns")
    if "digest" not in meta:
        print("UNVERIFIED: no gearwalk metadata (not written by gearwalk, or by a version "
              "without digests): its content cannot be checked, its units are unknown")
    _columns_of(df, units)
    print("\nmetadata:")
    limit = None if full else 300
    for k, v in meta.items():
        if k == "units":
            continue
        text = json.dumps(v, default=str, indent=1 if full else None)
        cut = limit is not None and len(text) > limit
        print(f"  {k}: {text[:limit] if cut else text}{' ...' if cut else ''}")
    if "status" in df.columns:
        print("\nstatus counts:")
        print(df["status"].value_counts().to_string())
    _summary_of(df, full)


def _inspect_csv(path: Path, full: bool) -> None:
    from ..io import (ResultFileError, csv_matches, csv_provenance, csv_provenance_path,
                      read_csv, units_path)

    df = read_csv(path)
    units = df.attrs["gearwalk"]["units"]
    print(f"{path}: CSV table, {len(df)} rows x {len(df.columns)} columns"
          + (f"; units from {units_path(path).name}" if units else ""))
    try:
        prov = csv_provenance(path)
    except ResultFileError:  # damaged: it vouches for nothing
        prov = {}
    side = csv_provenance_path(path).name
    if prov is None:
        print("UNVERIFIED: no provenance file beside it (not written by gearwalk)")
    elif csv_matches(path, prov):
        print(f"verified: its bytes match the SHA-256 that {side} records"
              + (f" (rule {prov['rule']})" if prov.get("rule") else ""))
    else:
        print(f"CHANGED: its bytes do not match the SHA-256 in {side} (edited after the study "
              "wrote it)")
    _columns_of(df, units)
    _summary_of(df, full)


def _inspect_json(path: Path, full: bool) -> None:
    from ..io import read_json_provenance

    obj, prov = read_json_provenance(path)  # an edited result is an error
    if path.name.endswith(".units.json"):
        kind = f"the units of {path.name[: -len('.units.json')]}.csv"
    elif isinstance(obj, dict):
        kind = f"JSON result, {len(obj)} keys"
    else:
        kind = f"JSON {type(obj).__name__}"
    print(f"{path}: {kind}")
    if isinstance(prov, dict) and "digest" in prov:
        print(f"verified: gearwalk {prov.get('version', '?')}, content matches its digest")
    elif not path.name.endswith(".units.json"):
        print("UNVERIFIED: no gearwalk provenance block (not written by gearwalk)")
    if isinstance(obj, dict):
        print("\nkeys:")
        limit = None if full else 120
        for k, v in obj.items():
            text = json.dumps(v, default=str, indent=1 if full else None)
            cut = limit is not None and len(text) > limit
            print(f"  {k}: {text[:limit] if cut else text}{' ...' if cut else ''}")
    else:
        text = json.dumps(obj, default=str, indent=1)
        print(text if full or len(text) < 2000 else text[:2000] + " ...")


def _cmd_inspect(args) -> int:
    from ..io import regular_file

    path = regular_file(args.path, "a Parquet, CSV or JSON result")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        _inspect_csv(path, args.full)
    elif suffix == ".json":
        _inspect_json(path, args.full)
    else:  # .parquet, or any other name: read as Parquet (the error says if it is not)
        _inspect_parquet(path, args.full)
    return 0


def _cmd_readme(args) -> int:
    from ..presentation import readme
    from ..io import read_json

    summary = Path(args.summary)
    if not summary.is_file():
        raise CliError(f"{summary}: no such file (run the study: snakemake --cores all)")
    try:
        want = readme.render(read_json(summary))
    except InputError as exc:
        raise CliError(f"{summary}: {exc}") from None
    files = args.readme or [f for f in readme.FILES if Path(f).is_file()]
    stale = []
    for f in files:
        if not Path(f).is_file():
            raise CliError(f"{f}: no such file")
        have = readme.blocks(Path(f).read_text())
        if args.check:
            bad = [k for k in have if have[k] != want.get(k, have[k])]
            if bad:
                stale.append(f"{f} (blocks {', '.join(bad)})")
            continue
        changed = readme.update(f, summary)
        print(f"{f}: {'updated' if changed else 'already up to date'} from {summary}")
    if args.check:
        if stale:
            raise CliError(f"{'; '.join(stale)} differ from {summary}; run python -m gearwalk "
                           "readme")
        print(f"{', '.join(files)}: every results block agrees with {summary}")
    return 0


def main(argv=None) -> int:
    """Entry point of the ``gearwalk`` command."""
    from ..core.version import __version__

    ap = argparse.ArgumentParser(
        prog="gearwalk", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="The gear-walk study's command line: simulate one landing, list and adopt "
                    "parameter sets, read and compare results, write the README's numbers.",
        epilog="examples:\n"
               "  python -m gearwalk simulate --set K_p=110 --plot run.png\n"
               "  python -m gearwalk inspect results/doe/responses.parquet\n"
               "  python -m gearwalk COMMAND --help   (the options of one command)\n\n"
               "A bad input ends in one line 'error: ...' and exit code 2; nothing is written.")
    ap.add_argument("--version", action="version", version=f"gearwalk {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, title="commands",
                            metavar="COMMAND")
    sp = sub.add_parser("simulate", help="simulate one landing and print its criteria")
    sp.add_argument("--model", default="identified", metavar="SET",
                    help="the named parameter set to start from (python -m gearwalk sets); "
                         "default: identified, the study's model")
    sp.add_argument("--config", metavar="FILE",
                    help="start from a study config's model: section (its preset and "
                         "overrides, e.g. config/config.yaml), over --model")
    sp.add_argument("--params", metavar="FILE",
                    help="parameter values from a YAML file ({name: value}, or a config's model:), "
                         "over --config")
    sp.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="override a parameter (repeatable; after --params)")
    sp.add_argument("--out", help="save the time series to this Parquet file")
    sp.add_argument("--plot", help="save a Fig. 4-style plot (PNG, SVG, PDF, ...)")
    sp.add_argument("--json", action="store_true", help="print the criteria as JSON")
    pp = sub.add_parser("params", help="list every parameter: unit, value, allowed range")
    pp.add_argument("--model", default="identified", metavar="SET",
                    help="the values of this parameter set (default: identified)")
    pp.add_argument("--sources", action="store_true", help="with the source of each value")
    pp.add_argument("--json", action="store_true", help="as JSON")
    sub.add_parser("sets", help="list the named parameter sets the package ships")
    rp = sub.add_parser("readme", help="write the README's result numbers from a study "
                        "summary (results/report/summary.json)")
    rp.add_argument("--summary", default="results/report/summary.json")
    rp.add_argument("--readme", action="append", metavar="FILE",
                    help="a file with results blocks (repeatable; default: README.md, "
                         "docs/findings.md, docs/identification.md)")
    rp.add_argument("--check", action="store_true", help="only check that they agree")
    ap_ = sub.add_parser("adopt-set", help="copy a parameter set file (e.g. the "
                         "identification's results/identification/parameter_set.yaml) into "
                         "the package")
    ap_.add_argument("path")
    ap_.add_argument("--name", help="the set's name (default: the file's name: field)")
    ap_.add_argument("--force", action="store_true",
                     help="replace a set of that name the package has already")
    cp = sub.add_parser("compare", help="two saved runs (simulate --out) side by side: "
                        "criteria, differing parameters, an overlay plot")
    cp.add_argument("a")
    cp.add_argument("b")
    cp.add_argument("--plot", help="save Fig. 4's panels of both runs overlaid")
    ip = sub.add_parser("inspect", help="describe a result (Parquet, CSV or JSON): its kind, "
                        "columns and units, metadata, whether it is verified, a summary")
    ip.add_argument("path")
    ip.add_argument("--full", action="store_true", help="all metadata and rows of the summary")
    args = ap.parse_args(argv)
    from ..io import ResultFileError

    commands = {"simulate": _cmd_simulate, "params": _cmd_params, "sets": _cmd_sets,
                "adopt-set": _cmd_adopt, "inspect": _cmd_inspect, "readme": _cmd_readme,
                "compare": _cmd_compare}
    try:
        return commands[args.command](args)
    except BrokenPipeError:  # the reader went away (``inspect ... | head``): not an error
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), sys.stdout.fileno())
        return 0
    except (ParameterError, CliError, ResultFileError, OSError, ValueError) as exc:
        print("error: " + " ".join(str(exc).split()), file=sys.stderr)
        return 2
