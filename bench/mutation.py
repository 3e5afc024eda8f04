"""Mutation testing of the code that decides the study's results, with mutmut.

Runs ``mutmut run`` on the deciding functions of the modules in ``[tool.mutmut]``
(pyproject.toml: the identification's targets, scoring, ensemble and ranking; the DOE's
sampling; sensitivity; the paper's optimiser emulated; the optimisation's constraints and
penalty; the Pareto picks; the report's verdicts; the config checks) and prints the score
per module: killed (or timed out) over tested mutants. Survivors are listed with ``mutmut
show NAME`` to read them.

    .venv/bin/python bench/mutation.py            # run, then score (about 10-20 min, 2 cores)
    .venv/bin/python bench/mutation.py --score    # score the last run only
    .venv/bin/python bench/mutation.py --only report   # one module

mutmut works in ``./mutants`` (git-ignored) and remembers results: a rerun tests only the
functions changed since. The score is killed / (killed + survived); mutants that change only
a default argument are counted apart as equivalent (mutmut 3 calls the mutant with the
original signature's arguments, so they cannot change behaviour), and "other" counts mutants
no selected test reaches ("no tests"). Log calls are not mutated (pyproject.toml).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# module -> the functions whose results the study reports (the rest of each module reads
# files, formats text or runs simulations and is covered by the workflow tests)
DECIDING = {
    "gearwalk.identification.targets": ["published_designs", "secondary_table", "_tolerance",
                                        "residual_table", "statement_counts"],
    "gearwalk.identification.scoring": ["score", "statements_summary", "groups_met",
                                        "fig6_evidence", "_spectrum"],
    "gearwalk.identification.ensemble": ["select_ensemble", "_published_effects",
                                         "_reference_effects"],
    "gearwalk.identification.ranking": ["_matches", "_group_columns", "group_rows"],
    "gearwalk.analysis.sampling": ["latin_hypercube", "random_lhs", "anneal", "design_metrics",
                          "optimal_lhs", "chunk_rows", "gather_chunks"],
    "gearwalk.analysis.sensitivity": ["rank_correlation", "_design_matrix", "_fit", "_shares",
                             "_fit_response", "_bootstrap", "contributions",
                             "compare_with_paper"],
    "gearwalk.analysis.paper_search": ["mesh_scale", "patternsearch", "fminsearch", "_Merit.inside",
                              "_Merit.value", "_Merit.__call__"],
    "gearwalk.analysis.optimisation": ["references_from", "constraint_limit", "constraint_values",
                              "record", "_evaluations_so_far"],
    "gearwalk.analysis.robustness": ["pareto_pick"],
    "gearwalk.presentation.verdicts": ["band_verdict", "improvement_verdict", "verdicts",
                                       "group_verdicts", "table3_verdicts", "robustness_claims",
                                       "tally", "regime_faults", "regime_banner"],
    "gearwalk.presentation.prose": ["spread_pick"],
    "gearwalk.app.config": ["check_ranges", "check_corners", "check_constraints", "check_start",
                        "check_case", "regression_terms", "check_identification",
                        "study_model", "check_uncertain", "check_config",
                        "schema_errors", "check_unique", "check_results_dir",
                        "plausibility_warnings", "check_searches", "model_warnings",
                        "_plausible", "_all_ranges", "_evidence_warnings"],
}


def _status(code) -> str:
    from mutmut.stats import status_by_exit_code  # mutmut's own reading of exit codes

    return status_by_exit_code[code]


def patterns(only=None) -> list[str]:
    """mutmut's mutant-name patterns of the deciding functions."""
    out = []
    for mod, funcs in DECIDING.items():
        if only and only not in mod:
            continue
        # mutmut's names: module.x_function__mutmut_N, module.xǁClassǁmethod__mutmut_N
        out += [f"{mod}.x{'ǁ' + f.replace('.', 'ǁ') if '.' in f else '_' + f}__mutmut_*"
                for f in funcs]
    return out


def _meta_results() -> dict:
    """``{mutant name: exit code}`` from mutmut's ``.meta`` files."""
    out = {}
    for meta in (ROOT / "mutants").rglob("*.py.meta"):
        out.update(json.loads(meta.read_text()).get("exit_code_by_key", {}))
    return out


def _equivalent_defaults() -> set:
    """Mutants that change only a default argument value: equivalent under mutmut 3, whose
    trampoline binds the original signature's defaults before calling the mutant."""
    import ast

    out = set()
    for path in (ROOT / "mutants" / "src").rglob("*.py"):
        if not (path.parent / (path.name + ".meta")).exists():
            continue
        tree = ast.parse(path.read_text())
        funcs = {n.name: n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        mod = ".".join(path.relative_to(ROOT / "mutants" / "src").with_suffix("").parts)
        for name, node in funcs.items():
            m = re.match(r"(x_.+)__mutmut_(\d+)$", name)
            orig = funcs.get(f"{m.group(1)}__mutmut_orig") if m else None
            if orig is None:
                continue
            same_body = ast.dump(ast.Module(node.body, [])) == ast.dump(ast.Module(orig.body, []))
            if same_body and ast.dump(node.args) != ast.dump(orig.args):
                out.add(f"{mod}.{name}")
    return out


def score(only=None) -> dict:
    """Per module: killed, survived, equivalent, other, score [%], the survivors' names."""
    res = _meta_results()
    equivalent = _equivalent_defaults()
    per = defaultdict(lambda: {"killed": 0, "survived": 0, "equivalent": 0, "other": 0,
                               "survivors": []})
    for name, code in res.items():
        m = re.match(r"(.+)\.x(?:_|ǁ)(.+?)__mutmut_\d+$", name)
        if not m:
            continue
        mod, func = m.group(1), m.group(2).replace("ǁ", ".")  # a method as Class.method
        if mod not in DECIDING or func not in DECIDING[mod] or (only and only not in mod):
            continue
        status = _status(code)
        if name in equivalent:
            per[mod]["equivalent"] += 1
        elif status in ("killed", "timeout", "segfault", "caught by type check"):
            per[mod]["killed"] += 1
        elif status == "survived":
            per[mod]["survived"] += 1
            per[mod]["survivors"].append(name)
        else:
            per[mod]["other"] += 1
    for v in per.values():
        tested = v["killed"] + v["survived"]
        v["score"] = 100.0 * v["killed"] / tested if tested else float("nan")
    return dict(per)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--score", action="store_true", help="score the last run, do not run")
    ap.add_argument("--only", help="a module name part (e.g. report, scoring)")
    ap.add_argument("--survivors", action="store_true", help="list every survivor")
    a = ap.parse_args(argv)
    if not a.score:
        cmd = [str(Path(sys.executable).parent / "mutmut"), "run", *patterns(a.only)]
        r = subprocess.run(cmd, cwd=ROOT)
        if r.returncode not in (0, 1):
            print(f"mutmut exited with {r.returncode}", file=sys.stderr)
    per = score(a.only)
    if not per:
        print("no mutation results: run without --score first")
        return 1
    print(f"{'module':38s} {'killed':>7s} {'survived':>9s} {'equiv.':>7s} {'other':>6s} "
          f"{'score':>7s}")
    tk = ts = 0
    for mod in sorted(per):
        v = per[mod]
        tk, ts = tk + v["killed"], ts + v["survived"]
        print(f"{mod:38s} {v['killed']:7d} {v['survived']:9d} {v['equivalent']:7d} "
              f"{v['other']:6d} {v['score']:6.1f} %")
    print(f"{'all':38s} {tk:7d} {ts:9d} {'':6s} {100.0 * tk / max(tk + ts, 1):6.1f} %")
    if a.survivors:
        for mod in sorted(per):
            for name in sorted(per[mod]["survivors"]):
                print("  ", name)
    low = [m for m, v in per.items() if v["score"] < 80.0]
    if low:
        print("below 80 %: " + ", ".join(sorted(low)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
