"""Mutation testing of the code that decides the study's results, with mutmut.

Two runs, each scored per module: killed (or timed out) over tested mutants.

- The project's: ``mutmut run`` on the deciding functions of :data:`DECIDING` (the
  identification's targets, scoring, ensemble and ranking; the DOE's sampling; sensitivity;
  the paper's optimiser emulated; the optimisation's constraints and penalty; the config
  checks) with the tests of pyproject.toml's ``[tool.mutmut]``.
- The staged one (:func:`run_staged`): the modules of the reported tables, :data:`STAGED`
  (Table 2, the robustness grid and the robust problem, the design under uncertainty and its
  price table, the GSA, the criteria and the STFT, the braking chain's stages, the
  integrator's steps, Tables 4-7, the report's tables and the verdict rules), in a copy of the
  project, ``mutants_nojit/``, run with ``NUMBA_DISABLE_JIT=1``: mutmut does not mutate a
  decorated function, so the copy drops the ``@njit`` decorators of
  :data:`COMPILED_MODULES` and their compiled functions' mutants run as Python; its tests
  simulate no landing (the fast unit tests and ``tests/test_known_answers_*.py``).

    .venv/bin/python bench/mutation.py                 # both runs, then the score
    .venv/bin/python bench/mutation.py --max-children 1 --run staged   # one mutant at a time
    .venv/bin/python bench/mutation.py --score         # score the last runs only
    .venv/bin/python bench/mutation.py --not-killed    # after adding tests: the rest only
    .venv/bin/python bench/mutation.py --only prose,report,verdicts --survivors

mutmut works in ``./mutants`` and ``./mutants_nojit/mutants`` (git-ignored); with mutant
names given (as here) it re-tests every selected mutant. Survivors: ``mutmut show NAME`` in
the run's folder. The score is killed / (killed + survived); mutants that change only a
default argument are counted apart as equivalent (mutmut 3 calls the mutant with the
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
# files, formats text or runs simulations and is covered by the workflow tests), run in the
# project itself with the tests of pyproject.toml's [tool.mutmut]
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
    "gearwalk.analysis.paper_search": ["mesh_scale", "patternsearch", "fminsearch",
                                       "_Merit.inside", "_Merit.value", "_Merit.__call__"],
    "gearwalk.analysis.optimisation": ["references_from", "constraint_limit",
                                       "constraint_values", "record", "_evaluations_so_far"],
    "gearwalk.app.config": ["check_ranges", "check_corners", "check_constraints", "check_start",
                            "check_case", "regression_terms", "check_identification",
                            "study_model", "check_uncertain", "check_config",
                            "schema_errors", "check_unique", "check_results_dir",
                            "plausibility_warnings", "check_searches", "model_warnings",
                            "_plausible", "_all_ranges", "_evidence_warnings"],
}

# The tables' modules (issue 39), run in a copy of the project, mutants_nojit/, with
# NUMBA_DISABLE_JIT=1 and tests that simulate nothing (a stand-in simulator where a function
# runs landings): mutmut does not mutate decorated functions, so the copy drops the @njit
# decorators of COMPILED_MODULES (numba's decorator is the identity without the JIT) and the
# compiled functions run as the Python they are written in. A @property is not mutated
# either; it is pinned by the tests of the functions that read it.
STAGED = {
    # Table 2 and the baseline record every stage takes its references from
    "gearwalk.analysis.validation": ["table2", "Baseline.to_dict", "Baseline.from_dict",
                                     "read_baseline"],
    # the worst cases over the robustness grid, the robust problem's constraints, the picks
    "gearwalk.analysis.robust": ["condition_name", "on_conditions", "RobustProblem.evaluate",
                                 "picks_table"],
    "gearwalk.analysis.robustness": ["pareto_pick", "grid", "sweeps"],
    # the worst cases over calibrations x conditions, the price table
    "gearwalk.analysis.uncertain": ["_runs", "designs_on_members", "member_baselines",
                                    "UncertainProblem.__post_init__",
                                    "UncertainProblem.member_constraints",
                                    "UncertainProblem.evaluate", "optimise_uncertain",
                                    "price_table"],
    # Sobol', delta, RBD-FAST and their agreement with the regression
    "gearwalk.analysis.gsa": ["_problem", "saltelli_design", "_long", "sample_indices",
                              "sobol_indices", "agreement"],
    # the criteria's settings, the criteria and the STFT (the last three compiled)
    "gearwalk.definitions.criteria": ["settings_vector"],
    "gearwalk.kernel.criteria": ["stft_amplitude", "criteria_from_series", "_fft_inplace",
                                 "_stft_pair", "criteria_kernel"],
    # the braking chain's stages and the integrator's steps (all compiled)
    "gearwalk.kernel.control": ["_lag_alpha", "target_setup", "slip_target", "measured_slip",
                                "pid_setup", "pid", "actuator_setup", "actuator",
                                "brake_setup", "brake"],
    "gearwalk.kernel.integrator": ["rk4_step", "_phi_up", "_phi_down", "phi", "etd_weights",
                                   "etd4_step", "integrator_setup", "substeps", "advance"],
    # Tables 4-7 as laid out (workflow/scripts/optima.py builds Tables 4-6 on optimum_table
    # and optimum_flags; tests/test_known_answers_tables.py runs it on a stand-in simulator)
    "gearwalk.definitions.paper": ["optimum_table", "table7"],
    "gearwalk.analysis.optimisation": ["optimum_flags"],
    # the report's tables and summaries (its prose, the jobs' elapsed time, summary.json),
    # and the verdict rules
    "gearwalk.presentation.prose": ["spread_pick", "case_summaries", "robust_summary",
                                    "uncertain_summary", "contributions_table", "pareto_data"],
    "gearwalk.presentation.provenance": ["elapsed"],
    "gearwalk.presentation.report": ["study_summary"],
    "gearwalk.presentation.verdicts": ["band_verdict", "improvement_verdict", "_top",
                                       "table3_verdicts", "group_verdicts", "verdicts",
                                       "_design_table", "tally", "robustness_claims"],
    "gearwalk.presentation.regime": ["regime_faults", "regime_banner"],
}
# the modules of STAGED whose functions are compiled (the rest of gearwalk.kernel, the model
# and the time loop, and the few compiled helpers elsewhere keep their decorators: under
# NUMBA_DISABLE_JIT the decorator returns the function, STAGED_CONFTEST)
COMPILED_MODULES = ("gearwalk.kernel.criteria", "gearwalk.kernel.control",
                    "gearwalk.kernel.integrator")
STAGED_ROOT = ROOT / "mutants_nojit"
# the fast tests of these modules; -k leaves out the ones that simulate whole landings (pure
# Python takes minutes per landing)
STAGED_TESTS = ["tests/test_criteria.py", "tests/test_control.py", "tests/test_integrator.py",
                "tests/test_verdicts.py", "tests/test_uncertain.py",
                "tests/test_identification.py", *sorted(
                    str(p.relative_to(ROOT)) for p in (ROOT / "tests").glob(
                        "test_known_answers_*.py"))]
STAGED_DESELECT = (
    "not baseline_criteria_against and not energy_never_grows and not issue_19 and not "
    "random_parameter_sets and not bad_criteria_settings and not objectives_are and not "
    "mean_std_aggregate and not no_worse_than_its_start and not twin and not "
    "published_designs_match and not convergence_order and not is_accurate_where and not "
    "gather_ranks and not reordering_an_options")
# before any gearwalk import: numba.njit under NUMBA_DISABLE_JIT returns the function itself,
# which has no .py_func (gearwalk.kernel.integrator inlines model.rhs's; gearwalk.core.cache's
# njit looks numba.njit up at each decoration, so this one is used)
STAGED_CONFTEST = '''"""Generated by bench/mutation.py (stage): the compiled functions as Python (NUMBA_DISABLE_JIT)."""
import numba

_njit = numba.njit


def _plain(f):
    f.py_func = f
    return f


def njit(*args, **kwargs):
    if not numba.config.DISABLE_JIT:
        return _njit(*args, **kwargs)
    if args and callable(args[0]):
        return _plain(args[0])
    return _plain


numba.njit = njit
'''


def _status(code) -> str:
    from mutmut.stats import status_by_exit_code  # mutmut's own reading of exit codes

    return status_by_exit_code[code]


def _selected(mod: str, only) -> bool:
    """Whether ``--only`` selects the module: comma-separated parts, each the module's last
    name (``robust``, not ``robustness``), a ``module.function`` or else a part of a name."""
    if not only:
        return True
    names = {m.rsplit(".", 1)[-1] for m in (*DECIDING, *STAGED)}
    for part in only.split(","):
        if part == mod.rsplit(".", 1)[-1] or part.startswith(mod + ".") or part == mod:
            return True
        if part not in names and part in mod:
            return True
    return False


def _function_selected(mod: str, func: str, only) -> bool:
    parts = [p for p in (only or "").split(",") if p.startswith(mod + ".")]
    return not parts or any(p == f"{mod}.{func}" for p in parts) or any(
        _selected(mod, p) for p in (only or "").split(",") if not p.startswith(mod + "."))


def patterns(only=None, table=None) -> list[str]:
    """mutmut's mutant-name patterns of the deciding functions (of ``table``: DECIDING)."""
    out = []
    for mod, funcs in (DECIDING if table is None else table).items():
        if not _selected(mod, only):
            continue
        # mutmut's names: module.x_function__mutmut_N, module.xǁClassǁmethod__mutmut_N
        out += [f"{mod}.x{'ǁ' + f.replace('.', 'ǁ') if '.' in f else '_' + f}__mutmut_*"
                for f in funcs if _function_selected(mod, f, only)]
    return out


def _meta_results(root=ROOT) -> dict:
    """``{mutant name: exit code}`` from mutmut's ``.meta`` files."""
    out = {}
    for meta in (root / "mutants").rglob("*.py.meta"):
        out.update(json.loads(meta.read_text()).get("exit_code_by_key", {}))
    return out


def _equivalent_defaults(root=ROOT) -> set:
    """Mutants that change only a default argument value: equivalent under mutmut 3, whose
    trampoline binds the original signature's defaults before calling the mutant."""
    import ast

    out = set()
    for path in (root / "mutants" / "src").rglob("*.py"):
        if not (path.parent / (path.name + ".meta")).exists():
            continue
        tree = ast.parse(path.read_text())
        funcs = {n.name: n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        mod = ".".join(path.relative_to(root / "mutants" / "src").with_suffix("").parts)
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
    """Per module: killed, survived, equivalent, other, score [%], the survivors' names; a
    module's functions from both runs (the project's and :func:`run_staged`'s) count together."""
    per = defaultdict(lambda: {"killed": 0, "survived": 0, "equivalent": 0, "other": 0,
                               "survivors": []})
    for root, table in ((ROOT, DECIDING), (STAGED_ROOT, STAGED)):
        _score_into(per, root, table, only)
    for v in per.values():
        tested = v["killed"] + v["survived"]
        v["score"] = 100.0 * v["killed"] / tested if tested else float("nan")
    return dict(per)


def _score_into(per, root, table, only) -> None:
    res = _meta_results(root)
    equivalent = _equivalent_defaults(root)
    for name, code in res.items():
        m = re.match(r"(.+)\.x(?:_|ǁ)(.+?)__mutmut_\d+$", name)
        if not m:
            continue
        mod, func = m.group(1), m.group(2).replace("ǁ", ".")  # a method as Class.method
        if (mod not in table or func not in table[mod] or not _selected(mod, only)
                or not _function_selected(mod, func, only)):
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


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def stage() -> Path:
    """Lay out the copy of the project that :func:`run_staged` mutates, ``mutants_nojit/``:
    ``src/`` as it is but for the decorators ``@njit`` / ``@njit(...)`` of
    :data:`COMPILED_MODULES` (under NUMBA_DISABLE_JIT numba's decorator is the identity, so
    the modules run there as they do without them, and mutmut now mutates those functions),
    the tests of :data:`STAGED_TESTS` with a conftest that lets ``.py_func`` work without the
    JIT (and compiles nothing first), and a pyproject.toml whose ``[tool.mutmut]`` mutates
    the modules of :data:`STAGED`. Files are rewritten only when their text changed."""
    import tomllib

    compiled = {f"src/{m.replace('.', '/')}.py" for m in COMPILED_MODULES}
    for f in sorted((ROOT / "src").rglob("*")):
        if f.is_dir() or "__pycache__" in f.parts or f.suffix == ".pyc":
            continue
        rel = f.relative_to(ROOT).as_posix()
        dst = STAGED_ROOT / rel
        if f.suffix != ".py":
            if not dst.exists() or dst.read_bytes() != f.read_bytes():
                dst.parent.mkdir(parents=True, exist_ok=True)
                dst.write_bytes(f.read_bytes())
            continue
        text = f.read_text()
        if rel in compiled:
            text = re.sub(r"^@njit(\(.*\))?\n", "", text, flags=re.M)
        _write_if_changed(dst, text)
    _write_if_changed(STAGED_ROOT / "tests" / "conftest.py", STAGED_CONFTEST)
    for t in STAGED_TESTS:
        _write_if_changed(STAGED_ROOT / t, (ROOT / t).read_text())
    for f in [*(ROOT / "workflow").rglob("*"), *(ROOT / "config").rglob("*")]:
        if f.is_file() and "__pycache__" not in f.parts:  # what the tests read
            dst = STAGED_ROOT / f.relative_to(ROOT)
            if not dst.exists() or dst.read_bytes() != f.read_bytes():
                dst.parent.mkdir(parents=True, exist_ok=True)
                dst.write_bytes(f.read_bytes())
    mm = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
    files = sorted(f"src/{m.replace('.', '/')}.py" for m in STAGED)
    lines = ["# generated by bench/mutation.py (stage): the tables' modules, without the JIT",
             "[tool.pytest.ini_options]", 'testpaths = ["tests"]', "", "[tool.mutmut]",
             'source_paths = ["src/"]', "only_mutate = " + json.dumps(files),
             'also_copy = ["workflow/", "config/"]', 'process_isolation = "forkserver"',
             "do_not_mutate_patterns = " + json.dumps(mm.get("do_not_mutate_patterns", [])),
             "use_git_change_detection = false",
             "pytest_add_cli_args = " + json.dumps(["-p", "no:cacheprovider", "-k",
                                                    STAGED_DESELECT]),
             "pytest_add_cli_args_test_selection = " + json.dumps(STAGED_TESTS)]
    _write_if_changed(STAGED_ROOT / "pyproject.toml", "\n".join(lines) + "\n")
    return STAGED_ROOT


def _not_killed(root, names) -> list:
    """The mutants of ``names`` (patterns) that the last run in ``root`` did not kill (a test
    added since cannot revive a killed one): what ``--not-killed`` re-tests."""
    import fnmatch

    return sorted(k for k, v in _meta_results(root).items()
                  if any(fnmatch.fnmatchcase(k, n) for n in names)
                  and (v is None or _status(v) not in ("killed", "timeout", "segfault")))


def _keep_results(root, before: dict) -> None:
    """Put back the results of ``before`` (``{mutant: exit code}``) that the last mutmut run
    cleared: mutmut 3.10, given mutant names, writes no result for the mutants it was not
    given, so after ``--not-killed`` the killed ones of the run before would count as
    "other"."""
    for meta in (root / "mutants").rglob("*.py.meta"):
        data = json.loads(meta.read_text())
        codes = data.get("exit_code_by_key", {})
        back = {k: before[k] for k, v in codes.items() if v is None and before.get(k) is not None}
        if back:
            codes.update(back)
            meta.write_text(json.dumps(data, indent=4))


def _run_keeping(cmd, root, env=None) -> int:
    """``cmd`` (a mutmut run) in ``root``; the results it does not renew are kept."""
    before = _meta_results(root) if (root / "mutants").is_dir() else {}
    rc = subprocess.run(cmd, cwd=root, env=env).returncode
    if before:
        _keep_results(root, before)
    return rc


def run_staged(only=None, max_children=1, not_killed=False) -> int:
    """mutmut on :data:`STAGED`'s functions, in ``mutants_nojit/`` with NUMBA_DISABLE_JIT=1."""
    import os

    root = stage()
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    names = patterns(only, STAGED)
    if not_killed and (root / "mutants").is_dir():
        names = _not_killed(root, names) or names
    cmd = [str(Path(sys.executable).parent / "mutmut"), "run", "--max-children",
           str(max_children), *names]
    return _run_keeping(cmd, root, env)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--score", action="store_true", help="score the last run, do not run")
    ap.add_argument("--only", help="modules, comma-separated: a module's name (report, robust), "
                    "a part of one (identification, kernel) or a module.function in full "
                    "(gearwalk.kernel.control.pid)")
    ap.add_argument("--survivors", action="store_true", help="list every survivor")
    ap.add_argument("--max-children", type=int, default=None,
                    help="mutmut's workers (default: one per core; 1: one mutant at a time)")
    ap.add_argument("--run", choices=("both", "project", "staged"), default="both",
                    help="the project's run (DECIDING), the staged one (STAGED) or both")
    ap.add_argument("--not-killed", action="store_true",
                    help="re-test only the mutants the last run did not kill (after adding tests)")
    a = ap.parse_args(argv)
    if not a.score:
        jobs = ["--max-children", str(a.max_children)] if a.max_children else []
        if a.run != "staged" and patterns(a.only):
            names = patterns(a.only)
            if a.not_killed and (ROOT / "mutants").is_dir():
                names = _not_killed(ROOT, names) or names
            cmd = [str(Path(sys.executable).parent / "mutmut"), "run", *jobs, *names]
            rc = _run_keeping(cmd, ROOT)
            if rc not in (0, 1):
                print(f"mutmut exited with {rc}", file=sys.stderr)
        if a.run != "project" and patterns(a.only, STAGED):
            rc = run_staged(a.only, a.max_children or 1, a.not_killed)
            if rc not in (0, 1):
                print(f"mutmut (staged run) exited with {rc}", file=sys.stderr)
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
    low = [m for m, v in per.items() if v["score"] < 85.0]
    if low:
        print("below 85 %: " + ", ".join(sorted(low)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
