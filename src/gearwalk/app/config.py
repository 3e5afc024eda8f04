"""Checks of the study configuration, with messages that name the key and value.

The JSON schema (``workflow/schemas/config.schema.yaml``) checks types; these
checks add what a schema cannot say briefly: parameter names, physical limits,
inverted ranges. :func:`check_config` raises :class:`ConfigError` at workflow
start, before any job runs.
"""

from __future__ import annotations

import itertools

from ..core.errors import InputError
from ..definitions.criteria import settings_vector
from ..definitions.parameters import PARAMETERS, ParameterError, check_value, resolve
from ..definitions.study import without_removed

# corners checked exhaustively up to this many ranges (2^12 = 4096 models), else the ends
MAX_CORNER_RANGES = 12


class ConfigError(InputError):
    """A configuration value that the study cannot run with."""


def schema_errors(config: dict, schema_path) -> list[str]:
    """The JSON schema's complaints about ``config``, each naming the key: ``"nsga2.variables:
    {} should be non-empty"`` (Snakemake's ``validate`` names only the value). Empty when the
    config passes. Needs ``jsonschema`` (installed with Snakemake)."""
    from pathlib import Path

    import jsonschema
    import yaml

    schema = yaml.safe_load(Path(schema_path).read_text())
    # JSON Schema counts 2.0 as an integer; Python's range(), numpy's seeds and the sample
    # counts do not (a float count crashed a job after the start check): a whole number
    # written with a decimal point is refused here
    strict = jsonschema.validators.extend(
        jsonschema.Draft202012Validator,
        type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine(
            "integer", lambda _, v: isinstance(v, int) and not isinstance(v, bool)))
    out = []
    for e in sorted(strict(schema).iter_errors(config),
                    key=lambda e: list(map(str, e.absolute_path))):
        where = ".".join(map(str, e.absolute_path)) or "config"
        if e.context:  # oneOf/anyOf: "is not valid under any of the given schemas" says
            best = max(e.context, key=lambda c: (len(c.absolute_path),  # nothing; name the
                                                 c.validator != "type"))  # deepest fault
            sub = ".".join(map(str, best.absolute_path)) or where
            out.append(f"{sub}: {_schema_message(best)}")
            continue
        out.append(f"{where}: {_schema_message(e)}")
    return out


def _schema_message(e) -> str:
    """jsonschema's message, said plainer where it is terse."""
    if e.validator == "type" and "integer" in (e.validator_value if isinstance(
            e.validator_value, list) else [e.validator_value]) and isinstance(e.instance, float):
        return (f"value {e.instance!r} is not an integer; allowed: a whole number written "
                f"without a decimal point ({int(e.instance) if e.instance.is_integer() else 'e.g. 2'})")
    if e.validator == "uniqueItems":
        return f"value {e.instance!r} repeats an entry; allowed: each entry once"
    if e.validator == "pattern" and e.validator_value == "^[A-Za-z][A-Za-z0-9_]*$":
        return (f"name {e.instance!r} is not allowed; allowed: letters, digits and _, starting "
                "with a letter (it names a folder of the results)")
    return e.message


def check_ranges(where: str, ranges: dict, model: dict | None = None) -> None:
    """Check ``{parameter: [low, high]}``: known names, low < high, physical ends.

    Parameters
    ----------
    where : str
        Config path of the mapping, for the message (e.g. ``doe.ranges``).
    ranges : dict
        The ranges to check.
    model : dict, optional
        Baseline overrides; every corner value must also give a valid model.
    """
    for name, rng in ranges.items():
        key = f"{where}.{name}"
        if name not in PARAMETERS or PARAMETERS[name].kind == "choice":
            numeric = [k for k, s in PARAMETERS.items() if s.kind != "choice"]
            raise ConfigError(f"{key}: unknown parameter {name!r}; allowed: {', '.join(numeric)}")
        if not isinstance(rng, (list, tuple)) or len(rng) != 2:
            raise ConfigError(f"{key}: value {rng!r} must be a [low, high] pair")
        lo, hi = rng
        for v in (lo, hi):
            try:
                check_value(name, v, PARAMETERS[name])
            except ParameterError as exc:
                raise ConfigError(f"{key}: {exc}") from None
        if not lo < hi:
            raise ConfigError(f"{key}: range {list(rng)!r} is inverted or empty; "
                              f"need low < high")
        for v in (lo, hi):
            try:
                resolve({**(model or {}), name: v})
            except ParameterError as exc:
                raise ConfigError(f"{key}: end {v!r} gives an invalid model: {exc}") from None
    check_corners(where, ranges, model)


def check_corners(where: str, ranges: dict, model: dict | None = None) -> None:
    """Every combination of range ends must give a valid model (ends valid alone may cross,
    e.g. ``P_0: [0, 8.29]`` with ``P_x: [8.0, 8.31]`` puts some samples at ``P_0 >= P_x``).
    Up to :data:`MAX_CORNER_RANGES` ranges every corner; beyond, 2^12 seeded random corners
    and every corner of each pair of ranges (where two ends cross)."""
    names = list(ranges)
    if len(names) < 2:
        return
    if len(names) <= MAX_CORNER_RANGES:
        corners = itertools.product(*(ranges[n] for n in names))
    else:
        import random

        rng = random.Random(0)
        mid = [ranges[n][0] for n in names]
        pairs = []
        for i, j in itertools.combinations(range(len(names)), 2):
            for a, b in itertools.product(ranges[names[i]], ranges[names[j]]):
                c = list(mid)
                c[i], c[j] = a, b
                pairs.append(c)
        sampled = [[rng.choice(ranges[n]) for n in names] for _ in range(2 ** MAX_CORNER_RANGES)]
        corners = itertools.chain(pairs, sampled)
    for ends in corners:
        corner = dict(zip(names, ends))
        try:
            resolve({**(model or {}), **corner})
        except ParameterError as exc:
            raise ConfigError(f"{where}: corner {corner} of the ranges gives an invalid model: "
                              f"{exc}") from None


def check_constraints(key: str, constraints) -> None:
    """Constraints name known criteria; relative ones a criterion of the baseline."""
    from ..definitions.criteria import CRITERIA

    for i, c in enumerate(constraints or []):
        for field_ in ("criterion", "of"):
            if field_ in c and c[field_] not in CRITERIA:
                raise ConfigError(f"{key}.constraints[{i}].{field_}: value {c[field_]!r} is not a "
                                  f"criterion; allowed: {', '.join(CRITERIA)}")
    names = [c["criterion"] for c in constraints or []]
    if len(set(names)) != len(names):
        raise ConfigError(f"{key}.constraints: a criterion appears twice ({names}); allowed: "
                          "one limit per criterion")


def check_unique(key: str, values) -> None:
    """A list whose entries must differ (runways, sink speeds)."""
    seen = [v for i, v in enumerate(values) if v in values[:i]]
    if seen:
        raise ConfigError(f"{key}: value {list(values)!r} repeats {seen[0]!r}; allowed: each "
                          "entry once")


def check_results_dir(value, project=None) -> None:
    """``results_dir``: a folder (or a path that can become one), not a file, where this
    user can write (a file is made and removed in it, or in the nearest existing folder
    above it); a folder of its own: not the project folder (``project``, default the
    working folder) or one of its parents, the home folder, ``/``, nor inside the
    package's, the workflow's or the Python environment's files."""
    from pathlib import Path

    p = Path(str(value))
    if str(value).startswith("~"):
        raise ConfigError(f"results_dir: value {str(value)!r} starts with '~', which Snakemake "
                          "does not expand (a folder named '~' would be made here); allowed: "
                          "the path written out")
    if p.exists() and not p.is_dir():
        raise ConfigError(f"results_dir: value {str(value)!r} is an existing file; allowed: a "
                          "folder, or a path where one can be made")
    parent = next((q for q in [p, *p.parents] if q.exists()), None)
    if parent is not None and not parent.is_dir():
        raise ConfigError(f"results_dir: value {str(value)!r} lies under the file "
                          f"{str(parent)!r}; allowed: a folder path")
    here = p.resolve()
    src = Path(__file__).resolve().parents[1]  # the package's source (src/ of a checkout)
    import sys

    project = Path(project or Path.cwd()).resolve()
    # a folder that holds more than the results: the start check would look through the
    # user's own files there (and the outputs would land among them)
    for what, folder in (("the project folder", project), ("the working folder", Path.cwd()),
                         ("the home folder", Path.home()), ("the file system's root",
                                                            Path("/"))):
        if here == folder.resolve():
            raise ConfigError(f"results_dir: value {str(value)!r} is {what} ({str(here)!r}); "
                              "allowed: a folder of its own (e.g. results_mine)")
    for what, folder in (("the project folder", project), ("the working folder", Path.cwd())):
        if here in folder.resolve().parents:
            raise ConfigError(f"results_dir: value {str(value)!r} is a parent of {what} "
                              f"{str(folder.resolve())!r}; allowed: a folder of its own (e.g. "
                              "results_mine)")
    for inside in (src, Path(sys.prefix),
                   *(project / d for d in ("workflow", "config", ".snakemake", ".git",
                                            "src", "tests", "docs", "bench"))):
        inside = inside.resolve()
        if here == inside or inside in here.parents:
            raise ConfigError(f"results_dir: value {str(value)!r} lies in {str(inside)!r}, "
                              "the workflow's own files (or its Python environment); allowed: "
                              "a folder of its own (e.g. results_mine)")
    if parent is not None:  # os.access says yes under /proc as root: try it
        import os
        import tempfile

        try:
            fd, name = tempfile.mkstemp(prefix=".gearwalk-probe-", dir=parent)
            os.close(fd)
            os.unlink(name)
        except OSError as exc:
            raise ConfigError(f"results_dir: value {str(value)!r} cannot be written (a file "
                              f"in {str(parent)!r} cannot be made: {exc.strerror}); allowed: "
                              "a folder this user can write") from None


# magnitudes outside which a value is legitimate but suspicious for a transport aircraft's
# main gear: warned about (log and the report's banner), not refused
PLAUSIBLE = {
    "sink_speed": (0.0, 3.7, "the certification limit sink speed is 3.05 m/s (10 ft/s)"),
    "v_0": (25.0, 110.0, "touchdown speeds of transport aircraft are 55-90 m/s"),
    "M": (500.0, 4.0e5, "the sprung mass one main gear carries"),
    "t_max": (0.0, 300.0, "a landing stops within a minute or two"),
    "g": (9.7, 9.9, "the gravitational acceleration at the Earth's surface is 9.78-9.83 m/s^2"),
    "R_w": (0.2, 1.0, "main-gear tyres of transport aircraft are 0.3-0.7 m in radius"),
    "P_m": (5.0, 40.0, "aircraft brake systems work at up to about 21 MPa (3000 psi)"),
}


# springs and dampers more than this factor away from the study's published values (Table 1,
# Table B.1) are warned about: a unit slip (k_lambda per degree is 57 times too small) or a
# lost zero (k_s 5.1e4) gives a landing no gear has, which the model still integrates
STIFFNESS_FACTOR = 5.0
STIFFNESS = ("k_s", "c_s", "k_t", "k_lambda", "c_lambda", "k_tx", "c_tx")


def _plausible(key: str, name: str, v) -> list[str]:
    """The warning for one value of parameter ``name`` at config key ``key`` (empty when
    plausible, or not a number)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return []
    if name in STIFFNESS:
        ref = PARAMETERS[name].default
        if not ref / STIFFNESS_FACTOR <= v <= ref * STIFFNESS_FACTOR:
            return [f"{key}: value {v:g} {PARAMETERS[name].unit} is more than "
                    f"{STIFFNESS_FACTOR:g} times away from the study's {ref:g} (Tables 1 and "
                    "B.1): a unit slip or a lost digit?"]
        return []
    lo, hi, why = PLAUSIBLE[name]
    if not lo <= v <= hi:
        return [f"{key}: value {v:g} is outside {lo:g}-{hi:g} ({why})"]
    return []


def model_warnings(params: dict, prefix: str = "model.") -> list[str]:
    """The legitimate but suspicious values of one parameter dict (:data:`PLAUSIBLE`, a
    spring or damper more than :data:`STIFFNESS_FACTOR` times from the study's value, and
    ``v_stop`` above half of ``v_0``), each key written ``prefix + name``; empty when
    nothing is suspicious. The command line says them for its runs too."""
    out = []
    for name in PLAUSIBLE:
        if name in params:
            out += _plausible(f"{prefix}{name}", name, params[name])
    for name in STIFFNESS:
        if name in params:
            out += _plausible(f"{prefix}{name}", name, params[name])
    v0, vs = params.get("v_0"), params.get("v_stop")
    if isinstance(v0, (int, float)) and isinstance(vs, (int, float)) and vs > 0.5 * v0:
        out.append(f"{prefix}v_stop: value {vs:g} m/s is more than half of v_0 = {v0:g} m/s: "
                   "the stop ends while the aircraft is still fast (x_f is not a stopping "
                   "distance)")
    return out


def plausibility_warnings(config: dict) -> list[str]:
    """Values a schema and the physics accept but no aircraft has, each with what is
    expected: the model's, the robustness and uncertain sink speeds, each end of a
    searched range, ``v_stop`` near ``v_0``, evidence limits beyond the reference's
    statements. Empty when nothing is suspicious."""
    config = without_removed(config)
    out = model_warnings(study_model(config.get("model")))
    for sec in ("robustness", "uncertain"):
        for v in (config.get(sec) or {}).get("sink_speeds", []):
            out += _plausible(f"{sec}.sink_speeds", "sink_speed", v)
    for key, ranges in _all_ranges(config):  # each end of a searched range
        for name, ends in (ranges or {}).items():
            if (name in PLAUSIBLE or name in STIFFNESS) and isinstance(ends, (list, tuple)):
                for v in ends:
                    out += _plausible(f"{key}.{name}", name, v)
    return out + _evidence_warnings(config)


def _all_ranges(config: dict):
    """``(key, ranges)`` of every searched range of the config: the DOE's, each optimisation
    case's, NSGA-II's and each identification form's free values."""
    yield "doe.ranges", (config.get("doe") or {}).get("ranges")
    for case, spec in ((config.get("optimisation") or {}).get("cases") or {}).items():
        yield f"optimisation.cases.{case}.variables", (spec or {}).get("variables")
    yield "nsga2.variables", (config.get("nsga2") or {}).get("variables")
    for form, spec in ((config.get("identification") or {}).get("forms") or {}).items():
        yield f"identification.forms.{form}.free", (spec or {}).get("free")


def _evidence_warnings(config: dict) -> list[str]:
    """(Of a config without its removed cases and forms.) Evidence limits set beyond what the
    reference holds (capped: every statement must hold; the paper's own limits are capped
    silently on a reference of fewer statements),
    and the reference's optima that are no optimisation case of the config (identification
    targets only, not compared)."""
    from ..definitions.paper import load_reference
    from ..identification.scoring import GROUP_LIMITS
    from ..identification.targets import statement_counts

    out = []
    try:
        ref = load_reference(config.get("reference_data"))
    except (ValueError, OSError):
        return out  # check_config names the fault
    if config.get("reference_data") and not any(
            (ref.table2, ref.references, ref.table3, ref.optima, ref.table7)):
        out.append(f"reference_data: {config['reference_data']!r} holds no table2, "
                   "references, table3, optima or table7: nothing is compared with it")
    n_statements, n_designs = statement_counts(ref)
    limits = (((config.get("identification") or {}).get("evidence") or {}).get("limits")
              or {})
    for key, n, what in (("b_statements", n_statements, "statements"),
                         ("b_designs", n_designs, "published designs")):
        v = limits.get(key)
        # the paper's limit on a reference with fewer statements is capped as intended
        if isinstance(v, int) and v > n and v != GROUP_LIMITS[key]:
            out.append(f"identification.evidence.limits.{key}: value {v} exceeds the {n} "
                       f"{what} of the reference ({ref.name}); capped at {n} (every one "
                       "must hold)")
    cases = (config.get("optimisation") or {}).get("cases") or {}
    if config.get("optimisation") is not None:
        extra = sorted(c for c in ref.optima if c not in cases)
        if extra:
            out.append(f"reference_data: optima {', '.join(extra)} of {ref.name} are no "
                       "optimisation case of this config: identification targets only, not "
                       "compared with an optimum")
    return out


def check_searches(config: dict) -> None:
    """Every ``pattern_search`` block: ``min_step`` below ``initial_step`` (else the search
    stops before its first poll)."""
    found = [("optimisation.pattern_search",
              (config.get("optimisation") or {}).get("pattern_search")),
             ("uncertain.pattern_search", (config.get("uncertain") or {}).get("pattern_search")),
             ("identification.ensemble.optimisation.pattern_search",
              (((config.get("identification") or {}).get("ensemble") or {}).get("optimisation")
               or {}).get("pattern_search"))]
    for case, spec in ((config.get("optimisation") or {}).get("cases") or {}).items():
        found.append((f"optimisation.cases.{case}.pattern_search",
                      (spec or {}).get("pattern_search")))
    for key, ps in found:
        if not ps or "min_step" not in ps:
            continue
        init = ps.get("initial_step", 0.125)  # pattern_search()'s default
        if ps["min_step"] >= init:
            raise ConfigError(f"{key}.min_step: value {ps['min_step']:g} is not below "
                              f"initial_step {init:g}; the search would stop before its first "
                              "poll; allowed: 0 < min_step < initial_step")


def check_finite(value, key: str = "") -> None:
    """Every number of the config finite: a NaN passes the schema's minimum and maximum
    (every comparison with it is false) and an infinity most of them, then crashes a stage
    or runs on nonsense. Raises :class:`ConfigError` naming the first one's key."""
    import math

    if isinstance(value, dict):
        for k, v in value.items():
            check_finite(v, f"{key}.{k}" if key else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            check_finite(v, f"{key}[{i}]")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{key}: value {value} is not a finite number; allowed: a finite "
                          "number (null where the key allows none)")


def check_start(key: str, start: dict, ranges: dict, what: str) -> None:
    """Start values name parameters of ``ranges`` (``what`` they are) and lie in their range."""
    for k, v in start.items():
        if k not in ranges:
            raise ConfigError(f"{key}.start.{k}: not {what}; allowed: " + ", ".join(ranges))
        lo, hi = ranges[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise ConfigError(f"{key}.start.{k}: value {v!r} is outside its range [{lo}, {hi}]")


def check_case(key: str, spec: dict, model: dict) -> None:
    """An optimisation case: its variables' ranges, objective, constraints, and start values
    known, inside and given."""
    from ..definitions.criteria import CRITERIA

    check_ranges(f"{key}.variables", spec["variables"], model)
    obj = spec.get("objective", "lambda_max")
    if obj not in CRITERIA:
        raise ConfigError(f"{key}.objective: value {obj!r} is not a criterion; allowed: "
                          + ", ".join(CRITERIA))
    check_constraints(key, spec.get("constraints"))
    base = resolve(model)
    start = spec.get("start") or {}
    check_start(key, start, spec["variables"], "a variable of the case")
    for k in spec["variables"]:
        if k not in start:
            v = base[k]
            if v is None:
                raise ConfigError(f"{key}.start.{k}: the baseline has no value of {k!r} "
                                  "(none is set); give a start value")
            lo, hi = spec["variables"][k]
            if not lo <= v <= hi:
                raise ConfigError(f"{key}.start.{k}: the baseline's {v!r} is outside the range "
                                  f"[{lo}, {hi}]; give a start value inside it")


def regression_terms(d: int, model: str) -> int:
    """Coefficients of the sensitivity's response surface for ``d`` parameters."""
    return 1 + d + (d + d * (d - 1) // 2 if model == "quadratic" else 0)


def check_identification(ident: dict, config: dict) -> None:
    """Check the ``identification`` section: each form's options, free ranges and start."""
    for name, spec in ident["forms"].items():
        key = f"identification.forms.{name}"
        options = spec.get("options") or {}
        try:
            resolve(options)
        except ParameterError as exc:
            raise ConfigError(f"{key}.options: {exc}") from None
        overlap = sorted(set(options) & set(spec["free"]))
        if overlap:
            raise ConfigError(f"{key}: {', '.join(overlap)} both fixed in options and free; "
                              "allowed: each parameter in one of the two")
        check_ranges(f"{key}.free", spec["free"], options)
        start = spec.get("start") or {}
        check_start(key, start, spec["free"], "a free parameter of the form")
        missing = sorted(set(spec["free"]) - set(start)) if start else []
        if missing:
            raise ConfigError(f"{key}.start: needs a value for every free parameter; missing "
                              + ", ".join(missing))
    trade = ident.get("tradeoff")
    if trade and trade["form"] not in ident["forms"]:
        raise ConfigError(f"identification.tradeoff.form: {trade['form']!r} is not a form; "
                          f"allowed: {', '.join(ident['forms'])} (or tradeoff: null)")
    if trade:
        free = ident["forms"][trade["form"]]["free"]
        if trade["parameter"] not in free:
            raise ConfigError(f"identification.tradeoff.parameter: {trade['parameter']!r} is "
                              f"not a free value of form {trade['form']}; allowed: "
                              + ", ".join(free))
        lo, hi = free[trade["parameter"]]
        for v in trade["values"]:
            if not lo <= v <= hi:
                raise ConfigError(f"identification.tradeoff.values: {v!r} is outside "
                                  f"{trade['parameter']}'s range [{lo}, {hi}]")
    t3 = (ident.get("evidence") or {}).get("table3") or {}
    if t3.get("regression") == "quadratic":
        from ..definitions.paper import TABLE3_RANGES

        need = regression_terms(len(TABLE3_RANGES), "quadratic") + 5
        if t3.get("n", 0) <= need:
            raise ConfigError(f"identification.evidence.table3.n: value {t3.get('n')} is too "
                              f"few for the quadratic regression of Table 3's "
                              f"{len(TABLE3_RANGES)} parameters; allowed: more than {need} "
                              "(its terms + 5), or regression: linear")
    cases = (config.get("optimisation") or {}).get("cases", {})
    for c in ident["ensemble"]["cases"]:
        if c not in cases:
            raise ConfigError(f"identification.ensemble.cases: {c!r} is not an optimisation "
                              f"case; allowed: {', '.join(cases)}")


def study_model(model_cfg: dict | None) -> dict:
    """The config's ``model:`` as one complete, resolved parameter dict.

    ``preset`` names the parameter set (:mod:`gearwalk.sets`; ``null`` or absent: the
    package's base values, the first study's); every other key overrides it. The result
    lists every parameter, so what the stages receive through ``params:`` does not depend on
    a default anywhere else (and a change of the set's file reruns what depends on it).
    """
    from ..sets import study_model as resolved

    try:
        return resolved(model_cfg)
    except ParameterError as exc:
        raise ConfigError(f"model: {exc}") from None


def check_uncertain(u: dict, config: dict, model: dict) -> None:
    """The ``uncertain`` section: its case is an optimisation case with a start it can take
    from, and its t_max is beyond brake onset."""
    cases = (config.get("optimisation") or {}).get("cases", {})
    if u["case"] not in cases:
        raise ConfigError(f"uncertain.case: {u['case']!r} is not an optimisation case; allowed: "
                          + ", ".join(cases))
    try:
        resolve({**model, "t_max": u["t_max"]})
    except ParameterError as exc:
        raise ConfigError(f"uncertain.t_max: {exc}") from None


def check_yaml_file(path, what: str) -> None:
    """Refuse a YAML file (a config file, a reference-data or parameter file) that gives a
    key twice in one mapping: ``what`` names it in the message."""
    from pathlib import Path

    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError):
        return  # the reader names it
    from ..io import duplicate_keys

    dups = duplicate_keys(text)
    if dups:
        raise ConfigError(f"{what} {path}: gives {', '.join(dups)} twice in one mapping (YAML "
                          "keeps only the last, silently); allowed: each key once")


def check_config(config: dict, project=None) -> None:
    """Check a whole study configuration; raise :class:`ConfigError` on the first fault.

    Checked at workflow start, before any job runs (README, "Bad input"): the model
    resolves; criteria settings; every range (known names, low < high, each end and every
    corner of the ranges a valid model); the DOE's size against the regression's terms;
    optimisation starts known, inside their ranges and given where the baseline has no
    value; NSGA-II's ``t_max`` beyond brake onset; runways and sink speeds valid; the
    figure design one of the designs; the identification's forms and ensemble.
    """
    check_finite(config)
    raw_forms = (config.get("identification") or {}).get("forms")
    config = without_removed(config)
    if config.get("optimisation") is not None and not config["optimisation"].get("cases"):
        raise ConfigError("optimisation.cases: every case was removed; allowed: at least one")
    if raw_forms is not None and not config["identification"].get("forms"):
        raise ConfigError("identification.forms: every form was removed; allowed: at least "
                          "one (the study's model is identified as one of them)")
    if "results_dir" in config:
        check_results_dir(config["results_dir"], project)
    model = study_model(config.get("model"))
    if config.get("uncertain"):
        check_uncertain(config["uncertain"], config, model)
    if config.get("reference_data"):
        from ..definitions.paper import REFERENCES, load_reference

        check_yaml_file(config["reference_data"], "reference_data:")
        try:
            ref = load_reference(config["reference_data"])
        except (ValueError, OSError) as exc:
            raise ConfigError(str(exc)) from None
        missing = [k for k in REFERENCES if k not in ref.references]
        if (config.get("optimisation") or {}).get("references") == "paper" and missing:
            raise ConfigError(f"optimisation.references: value 'paper', but the reference data "
                              f"{config['reference_data']!r} has no {', '.join(missing)} "
                              "(its references section); allowed: 'self' (our baseline's), or "
                              "a reference file with them")
    try:
        settings = settings_vector(config.get("criteria"))
    except ValueError as exc:
        raise ConfigError(f"criteria: {exc}") from None
    nyquist = 0.5 / model["dt_ctrl"]  # the criteria's series are sampled at the controller rate
    if settings[3] >= nyquist:
        raise ConfigError(f"criteria.f_high: value {settings[3]:g} Hz is not below the Nyquist "
                          f"frequency {nyquist:g} Hz of the series (sampled every dt_ctrl = "
                          f"{model['dt_ctrl']:g} s): the high-frequency amplitudes would be 0; "
                          f"allowed: f_high < {nyquist:g}")
    check_searches(config)
    ident = config.get("identification")
    if ident:
        check_identification(ident, config)
    doe = config.get("doe")
    if doe:
        check_ranges("doe.ranges", doe["ranges"], model)
        if doe["chunks"] > doe["n_samples"]:
            raise ConfigError(f"doe.chunks: value {doe['chunks']} exceeds doe.n_samples="
                              f"{doe['n_samples']}")
        reg = (config.get("sensitivity") or {}).get("model", "auto")
        need = regression_terms(len(doe["ranges"]), "quadratic" if reg == "quadratic"
                                else "linear") + 5
        if doe["n_samples"] <= need:
            raise ConfigError(f"doe.n_samples: value {doe['n_samples']} is too few for the "
                              f"{'quadratic' if reg == 'quadratic' else 'linear'} regression of "
                              f"{len(doe['ranges'])} parameters; allowed: more than {need} "
                              "(its terms + 5)")
    gsa = config.get("gsa")
    if gsa:
        n = gsa["n_base"]
        if n & (n - 1):
            raise ConfigError(f"gsa.n_base: value {n} must be a power of two (the balance of the "
                              "Sobol' sequence)")
        if doe and gsa["chunks"] > n * (len(doe["ranges"]) + 2):
            raise ConfigError(f"gsa.chunks: value {gsa['chunks']} exceeds the design's "
                              f"{n * (len(doe['ranges']) + 2)} runs")
    opt = config.get("optimisation")
    cases = list((opt or {}).get("cases", {}))
    if opt:
        for case, spec in opt["cases"].items():
            check_case(f"optimisation.cases.{case}", spec, model)
    nsga = config.get("nsga2")
    if nsga:
        check_ranges("nsga2.variables", nsga["variables"], model)
        check_constraints("nsga2", nsga.get("constraints"))
        if nsga.get("center_case") and nsga["center_case"] not in cases:
            raise ConfigError(f"nsga2.center_case: value {nsga['center_case']!r} is not an "
                              f"optimisation case; allowed: {', '.join(cases)} or null")
        try:
            resolve({**model, "t_max": nsga["t_max"]})
        except ParameterError as exc:
            raise ConfigError(f"nsga2.t_max: value {nsga['t_max']:g}: {exc}") from None
    robust = config.get("robust")
    if robust:
        try:
            resolve({**model, "t_max": robust["t_max"]})
        except ParameterError as exc:
            raise ConfigError(f"robust.t_max: value {robust['t_max']} ({exc})") from None
    rob = config.get("robustness")
    for sec in ("robustness", "uncertain"):
        for key in ("runways", "sink_speeds"):
            if (config.get(sec) or {}).get(key) is not None:
                check_unique(f"{sec}.{key}", list(config[sec][key]))
    if rob:
        for rw in rob["runways"]:
            try:
                resolve({**model, "runway": rw})
            except ParameterError as exc:
                raise ConfigError(f"robustness.runways: {exc}") from None
        for v in rob["sink_speeds"]:
            try:
                resolve({**model, "sink_speed": v})
            except ParameterError as exc:
                raise ConfigError(f"robustness.sink_speeds: {exc}") from None
        designs = ["baseline", *cases, "pareto"]
        if rob["figure_design"] not in designs:
            raise ConfigError(f"robustness.figure_design: value {rob['figure_design']!r} is not "
                              f"a design; allowed: {', '.join(designs)}")


# --- the baseline at start ---------------------------------------------------------------

START_CHECKS = "start_checks.json"  # outcomes of check_baselines, by a digest of its runs
START_CHECKS_KEPT = 256


def baseline_runs(config: dict) -> list[dict]:
    """The baseline runs a config implies, one per stage that has its own ``t_max`` or
    conditions: ``{"key", "t_max", "runway", "sink_speed", "refuse"}`` (``refuse`` False:
    a run whose failure is only warned about, e.g. a robustness grid cell, which the grid
    records with its status)."""
    config = without_removed(config)
    model = study_model(config.get("model"))
    nominal = (model["runway"], float(model["sink_speed"]))
    runs = [{"key": "model", "t_max": float(model["t_max"]), "condition": nominal,
             "refuse": True}]
    if config.get("nsga2"):
        runs.append({"key": "nsga2", "t_max": float(config["nsga2"]["t_max"]),
                     "condition": nominal, "refuse": True})
    rob = config.get("robustness") or {}
    grid = [(rw, float(v)) for rw in rob.get("runways", []) for v in rob.get("sink_speeds", [])]
    if config.get("robust") and grid:
        runs += [{"key": "robust", "t_max": float(config["robust"]["t_max"]), "condition": c,
                  "refuse": True} for c in grid]
    u = config.get("uncertain") or {}
    if u:
        runs += [{"key": "uncertain", "t_max": float(u["t_max"]), "condition": (rw, float(v)),
                  "refuse": True} for rw in u.get("runways", []) for v in u.get("sink_speeds", [])]
    runs += [{"key": "model", "t_max": float(model["t_max"]), "condition": c,
              "refuse": False} for c in grid if c != nominal]
    return runs


def _where(condition, nominal) -> str:
    rw, v = condition
    return "" if condition == nominal else f" on the {rw} runway at a sink speed of {v:g} m/s"


def _simulate_baselines(config: dict) -> dict:
    """Simulate what :func:`baseline_runs` needs (each condition once, long enough to say
    when it stops) and judge it: ``{"faults": [...], "warnings": [...]}``."""
    from ..analysis.validation import baseline_fault
    from ..definitions.parameters import MAX_PERIODS
    from ..simulation import simulate

    config = without_removed(config)
    model = study_model(config.get("model"))
    settings = config.get("criteria")
    runs = baseline_runs(config)
    nominal = runs[0]["condition"]
    hints = model_warnings(model)
    faults, warnings = [], []
    for cond in dict.fromkeys(r["condition"] for r in runs):
        mine = [r for r in runs if r["condition"] == cond]
        need = max(r["t_max"] for r in mine)
        t_sim = min(max(2.0 * need, 120.0), MAX_PERIODS * model["dt_ctrl"])
        res = simulate({**model, "runway": cond[0], "sink_speed": cond[1], "t_max": t_sim},
                       model=None)
        where = _where(cond, nominal)
        t_stop = float(res.series[-1, 0]) if res.status == "ok" else None
        for r in mine:
            out = faults if r["refuse"] else warnings
            if res.status == "ok" and t_stop <= r["t_max"]:
                if r["key"] == "model" and cond == nominal:  # the references of Eqs. 15-18
                    fault, _ = baseline_fault(res, settings, "model")
                    if fault:
                        out.append(fault)
                continue
            if res.status == "ok":
                msg = (f"{r['key']}.t_max: value {r['t_max']:g} s: the baseline{where} stops "
                       f"only at {t_stop:.2f} s; allowed: {r['key']}.t_max above "
                       f"{t_stop:.2f} s")
                if not r["refuse"]:
                    msg += (" (the robustness grid's runs on this condition would end with "
                            "status t_max)")
            else:
                msg, _ = baseline_fault(res, settings, r["key"], where)
                if res.status == "t_max":
                    msg = msg.replace(f"{r['key']}.t_max = {t_sim:g} s",
                                      f"{t_sim:g} s (beyond {r['key']}.t_max = "
                                      f"{r['t_max']:g} s)")
                if hints:
                    msg += "; the implausible values that may cause it: " + "; ".join(hints)
            if msg not in out:
                out.append(msg)
    return {"faults": faults, "warnings": warnings}


def check_baselines(config: dict, cache_dir=None) -> list[str]:
    """Simulate the baseline once per condition the config implies (:func:`baseline_runs`:
    the model's, NSGA-II's ``t_max``, the robust and uncertain stages' conditions and
    ``t_max``, the robustness grid) and refuse, before any job runs, a baseline that
    diverges, bottoms, does not stop within its stage's ``t_max`` or cannot brake (the
    message names the key, its value and what is allowed, and the implausible values that
    may cause it). A few runs, well under a second once the simulator is compiled; the
    outcome is cached by a digest of the code and the runs, so that a repeated Snakemake
    call does not simulate again.

    Returns
    -------
    list of str
        Warnings (a robustness grid cell that will not stop within ``model.t_max``).

    Raises
    ------
    ConfigError
        The first fault.
    """
    import hashlib
    import json
    import os
    from pathlib import Path

    from ..core.cache import source_digest

    runs = baseline_runs(config)
    key = hashlib.sha256(json.dumps(
        {"code": source_digest(), "runs": runs, "criteria": config.get("criteria"),
         "model": study_model(without_removed(config).get("model"))},
        sort_keys=True, default=str).encode()).hexdigest()[:24]
    root = Path(cache_dir or os.environ.get("GEARWALK_CACHE_DIR",
                                            Path.home() / ".cache" / "gearwalk"))
    store = root / START_CHECKS
    try:
        cache = json.loads(store.read_text())
        cache = cache if isinstance(cache, dict) else {}
    except (OSError, ValueError):
        cache = {}
    outcome = cache.get(key)
    if not (isinstance(outcome, dict) and isinstance(outcome.get("faults"), list)):
        outcome = _simulate_baselines(config)
        cache.pop(key, None)
        cache[key] = outcome
        for old in list(cache)[:-START_CHECKS_KEPT]:
            del cache[old]
        try:
            from ..io import atomic_path

            with atomic_path(store) as tmp:
                tmp.write_text(json.dumps(cache) + "\n")
        except OSError:
            pass  # no cache: simulated again next time
    if outcome["faults"]:
        raise ConfigError(outcome["faults"][0])
    return list(outcome["warnings"])


# Snakemake's options that run no job (or only plan them): the start check then deletes
# nothing it finds damaged, it only says what it would delete
NO_JOB_OPTIONS = frozenset({
    "-n", "--dry-run", "--dryrun", "-l", "--list", "--list-rules", "--list-target-rules",
    "--lt", "--lint", "-S", "--summary", "-D", "--detailed-summary", "--dag", "--rulegraph",
    "--filegraph", "--d3dag", "--unlock", "--cleanup-metadata", "--cm", "--list-changes",
    "--lc", "--list-untracked", "--lu", "--list-input-changes", "--li",
    "--list-params-changes", "--lp", "--list-code-changes", "--lt", "--archive", "--report",
    "--containerize", "--export-cwl", "--print-compilation", "--delete-all-output",
    "--delete-temp-output", "--cleanup-shadow", "--list-conda-envs", "--conda-create-envs-only",
    "--touch", "-t", "--version", "-v", "-h", "--help", "--generate-unit-tests",
    "--conda-cleanup-envs", "--compile-wrappers"})


def runs_jobs(argv) -> bool:
    """Whether a Snakemake command line (``sys.argv``) runs jobs: not one of
    :data:`NO_JOB_OPTIONS` (short flags combined, ``-np``, included). A process that is not
    Snakemake's command line (the API, a test) counts as one that runs none."""
    argv = [str(a) for a in argv]
    if not argv or "snakemake" not in argv[0]:  # .venv/bin/snakemake, .../snakemake/__main__.py
        return False
    for a in argv[1:]:
        flag = a.split("=", 1)[0]
        if flag in NO_JOB_OPTIONS:
            return False
        if a.startswith("-") and not a.startswith("--") and a[1:].isalpha() and any(
                f"-{c}" in NO_JOB_OPTIONS for c in a[1:]):
            return False
    return True


def output_specs(rules, results: str) -> list:
    """The outputs of a Snakemake workflow's ``rules`` under the folder ``results``, as the
    start check of the results knows them (:class:`gearwalk.io.OutputSpec`): each rule's
    named outputs, their wildcard patterns and regular expressions (Snakemake's, with the
    rule's wildcard constraints), and the digests of the rule's ``params:`` under the
    config (a params function is called with the wildcards, as Snakemake calls it)."""
    import re

    from ..io import OutputSpec, params_digests

    class Wildcards(dict):
        __getattr__ = dict.__getitem__  # wc.form as well as wc["form"]

    def params_of(rl):
        def digests(wildcards):
            wc = Wildcards(wildcards)
            return params_digests({name: value(wc) if callable(value) else value
                                   for name, value in rl.params.items()})
        return digests

    prefix = results.rstrip("/") + "/"
    specs = []
    for rl in rules:
        for key, f in rl.output.items():
            pattern = re.sub(r"\{([^{},]+),[^{}]*\}", r"{\1}", str(f))  # constraints off
            regex = f.regex().pattern
            if not pattern.startswith(prefix) or not regex.startswith(re.escape(prefix)):
                continue  # not under the results folder
            specs.append(OutputSpec(rl.name, key, pattern[len(prefix):],
                                    regex[len(re.escape(prefix)):].rstrip("$"), params_of(rl)))
    return specs
