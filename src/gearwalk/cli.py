"""Command line: ``python -m gearwalk simulate|inspect ...``."""

from __future__ import annotations

import argparse
import json
import sys

from .parameters import PARAMETERS, ParameterError, resolve


def parse_set(items) -> dict:
    """Parse ``["K_p=500", "runway=wet", "b=none"]`` into overrides.

    A value is a number when it parses as one, ``None`` for ``none``/``null``,
    and a string otherwise (the parameter checks then say what is allowed).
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
        if text.lower() in ("none", "null"):
            value = None
        else:
            try:
                value = float(text)
            except ValueError:
                value = text
        out[name] = value
    return out


def _cmd_simulate(args) -> int:
    overrides = parse_set(args.set)
    resolve(overrides)  # validate before anything is computed or written
    from .performance import CRITERIA_UNITS, criteria
    from .simulation import COLUMN_UNITS, simulate

    result = simulate(overrides)
    crit = criteria(result)
    if args.json:
        print(json.dumps(crit, indent=2))
    else:
        width = max(len(k) for k in crit)
        for k, v in crit.items():
            unit = CRITERIA_UNITS.get(k, "")
            val = f"{v:.6g}" if isinstance(v, float) else str(v)
            print(f"{k:<{width}}  {val:>12}  {unit}")
    if args.out:
        from .io import write_parquet

        write_parquet(result.to_frame(), args.out, units=COLUMN_UNITS,
                      metadata={"parameters": result.params, "criteria": crit,
                                "status": result.status})
    if args.plot:
        from .plotting import fig4

        fig4({"this run": result.to_frame()}, args.plot, title="gearwalk simulate")
    return 0


def _cmd_inspect(args) -> int:
    import pandas as pd

    from .io import read_metadata

    df = pd.read_parquet(args.path)
    meta = read_metadata(args.path)
    units = meta.get("units", {})
    print(f"{args.path}: {len(df)} rows x {len(df.columns)} columns")
    print("\ncolumns:")
    for c in df.columns:
        print(f"  {c:<24} {str(df[c].dtype):<10} {units.get(c, '')}")
    print("\nmetadata:")
    for k, v in meta.items():
        if k == "units":
            continue
        text = json.dumps(v, default=str)
        print(f"  {k}: {text[:300]}{' ...' if len(text) > 300 else ''}")
    if "status" in df.columns:
        print("\nstatus counts:")
        print(df["status"].value_counts().to_string())
    num = df.select_dtypes("number")
    if not num.empty:
        with pd.option_context("display.width", 160, "display.max_columns", 12):
            print("\nsummary:")
            print(num.describe().T[["mean", "std", "min", "max"]].to_string())
    return 0


def main(argv=None) -> int:
    """Entry point of the ``gearwalk`` command."""
    ap = argparse.ArgumentParser(prog="gearwalk", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    sp = sub.add_parser("simulate", help="simulate one landing and print its criteria")
    sp.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="override a parameter (repeatable)")
    sp.add_argument("--out", help="save the time series to this Parquet file")
    sp.add_argument("--plot", help="save a Fig. 4-style plot to this PNG")
    sp.add_argument("--json", action="store_true", help="print the criteria as JSON")
    ip = sub.add_parser("inspect", help="print a Parquet file's schema, metadata and summary")
    ip.add_argument("path")
    args = ap.parse_args(argv)
    try:
        return _cmd_simulate(args) if args.command == "simulate" else _cmd_inspect(args)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
