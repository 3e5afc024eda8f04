"""Multi-objective optimisation of Section 5.2: NSGA-II on [x_f, lambda_max].

:func:`run_nsga2` runs any problem that evaluates unit-cube points into records
(``evaluate(U, stage)``) with ``objectives`` (two columns), ``constraint_names``,
``objective_scale`` (for the hypervolume) and ``records``: the nominal
:class:`gearwalk.analysis.optimisation.Problem`, or :class:`gearwalk.analysis.robust.RobustProblem`
over many operating conditions.

pymoo's NSGA-II minimises ``[x_f, lambda_max]`` subject to Eqs. 16-18 (the
normalised ``g_A_lambda``, ``g_A_lambda_hf``, ``g_A_Mb_hf`` of
:mod:`gearwalk.analysis.optimisation`); a failed run gets objectives and constraints of
``1e3`` (infeasible, dominated). Each generation is simulated as one batch on
all cores. The initial population is drawn uniformly within ``init_spread``
(a fraction of each range) around the feedforward optimum, as the paper started
near its Section 5.1.3 result.

Resumable: every few seconds (``checkpoint_every``) the evaluations so far (plain columns, no pickled
objects) are written to ``checkpoint`` as a verified Parquet file (page checksums and a
digest of its content, :mod:`gearwalk.io`), stamped with a hash of the settings and of the
package's source. A restarted run with the same settings and code *replays* the algorithm
from its seed, taking each checkpointed generation's evaluations instead of simulating them
(NSGA-II is deterministic given its seed and its evaluations), and ends with the same front as
an uninterrupted run. A checkpoint that fails its checks, was made with other settings or
other code, or does not match the replayed population is reported in the log, deleted, and
the run starts afresh: a run never resumes into a crash. Hypervolume per generation: of the feasible non-dominated set, in
objectives normalised by the baseline's ``x_f0`` and ``lambda_max0``, against
the reference point ``(1.2, 1.2)``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem as PymooProblem
from pymoo.indicators.hv import HV

from ..core.determinism import stable_ties
from ..core.errors import InputError
from ..core.progress import Progress
from ..io import ResultFileError, read_parquet, write_parquet
from .optimisation import FAILED, PAPER_CONSTRAINTS, Problem

__all__ = ["run_nsga2", "ParetoResult", "NSGA2_CONSTRAINTS", "nsga2_constraints"]

log = logging.getLogger(__name__)

HV_REF = (1.2, 1.2)


# Eq. 19's constraints: Eqs. 16-18
NSGA2_CONSTRAINTS = tuple(c for c in PAPER_CONSTRAINTS if c["criterion"] != "x_f")


class _Replay(Exception):
    """The replayed population does not match the checkpoint's."""


class _Moo(PymooProblem):
    def __init__(self, problem: Problem, n_gen=0, replay=None):
        super().__init__(n_var=len(problem.names), n_obj=2,
                         n_ieq_constr=len(problem.constraint_names), xl=0.0, xu=1.0)
        self.problem = problem
        self.n_gen = n_gen
        self.calls = 0
        self.replay = replay or {}  # {generation: its checkpointed evaluations}

    def _evaluate(self, x, out, *args, **kwargs):
        self.calls += 1
        stage = f"generation {self.calls}"
        if self.calls in self.replay:
            rec = self.replay.pop(self.calls)
            X = self.problem.to_physical(x)
            if (len(rec) != len(X) or not np.allclose(
                    rec[self.problem.names].to_numpy(dtype=float), X, rtol=1e-12, atol=0.0)):
                raise _Replay(stage)
            self.problem.records.append(rec)
        else:
            rec = self.problem.evaluate(x, stage)
        ok = (rec["status"] == "ok").to_numpy()
        F = rec[list(self.problem.objectives)].to_numpy(dtype=float, copy=True)
        G = rec[self.problem.constraint_names].to_numpy(dtype=float, copy=True)
        F[~ok] = FAILED
        G[~ok] = FAILED
        F[~np.isfinite(F)] = FAILED  # a limit of 0 (0 / 0) or a criterion not defined: never
        G[~np.isfinite(G)] = FAILED  # feasible, and pymoo's tournament cannot compare NaN
        out["F"] = F
        out["G"] = G
        out["evaluation"] = rec["evaluation"].to_numpy()  # kept per individual by pymoo
        if self.calls % 10 == 0 or self.calls == 1:
            log.info("NSGA-II: generation %d of %d evaluated (%d runs, %d feasible)",
                     self.calls, self.n_gen, len(rec), int(rec["feasible"].sum()))


@dataclass
class ParetoResult:
    """Outcome of :func:`run_nsga2`.

    Attributes
    ----------
    front : DataFrame
        Feasible non-dominated solutions (variables and all criteria), by ``x_f``.
    evaluations : DataFrame
        Every evaluation with its generation.
    hypervolume : DataFrame
        ``generation``, ``hypervolume``, ``n_front`` per generation.
    resumed_from : int
        Generation the run resumed from (0: fresh start).
    """

    front: pd.DataFrame
    evaluations: pd.DataFrame
    hypervolume: pd.DataFrame
    resumed_from: int


def nsga2_constraints(x_f_limit: float | None = None, constraints=NSGA2_CONSTRAINTS) -> tuple:
    """NSGA-II's constraints: Eqs. 16-18 (or ``constraints``), plus ``x_f <= x_f_limit x_f0``
    when a limit is given (a runway length; not in the paper, whose Eq. 19 has only 16-18)."""
    extra = () if x_f_limit is None else ({"criterion": "x_f", "max": x_f_limit, "of": "x_f"},)
    return tuple(constraints) + extra


def stopping_bound(params: dict) -> float:
    """A lower bound of ``x_f`` [m] for ``params`` (a resolved parameter dict): the roll at
    ``v_0`` until ``t_brake``, then a stop to ``v_stop`` at the runway's peak friction,
    ``(v_0^2 - v_stop^2) / (2 D g)`` with Eq. 11's ``D`` (no brake decelerates a wheel on
    its own weight harder). Infinite on a frictionless runway."""
    from ..definitions.parameters import RUNWAYS

    D = RUNWAYS[params["runway"]][0]
    v0, vs = float(params["v_0"]), float(params["v_stop"])
    if D <= 0.0:
        return float("inf")
    return v0 * float(params["t_brake"]) + (v0 * v0 - vs * vs) / (2.0 * D * float(params["g"]))


def check_x_f_limit(key: str, factor: float | None, x_f0: float, params: dict,
                    margin: float = 0.9) -> None:
    """Refuse an ``x_f <= factor * x_f0`` limit that no design can meet: below ``margin``
    times :func:`stopping_bound` (the margin covers a tyre load above the weight while the
    gear bounces).

    Raises
    ------
    ValueError
        Naming ``key``, the value, the bound and the smallest factor allowed.
    """
    if factor is None:
        return
    bound = stopping_bound(params)
    if factor * x_f0 < margin * bound:
        raise InputError(
            f"{key}: value {factor:g}: x_f <= {factor:g} x_f0 = {factor * x_f0:.1f} m, but no "
            f"braking stops within {bound:.1f} m on a {params['runway']} runway (the roll at "
            f"v_0 = {params['v_0']:g} m/s until t_brake, then the runway's peak friction); "
            f"allowed: at least {margin * bound / x_f0:.3f}")


def require_front(res: ParetoResult, key: str) -> None:
    """Refuse an empty front (no evaluated design met every constraint): no result, though
    every run was simulated. The message says how many evaluations met each constraint.

    Raises
    ------
    ValueError
        Naming ``key`` and the constraints' counts.
    """
    if len(res.front):
        return
    ev = res.evaluations
    parts = [f"{c[2:]} met by {int((ev[c] <= 0.0).sum())}" for c in ev.columns
             if c.startswith("g_")]
    if "status" in ev.columns:
        parts.append(f"stopped ('ok') in {int((ev['status'] == 'ok').sum())}")
    raise InputError(f"{key}: none of {len(ev)} evaluated designs meets every constraint "
                     f"({'; '.join(parts)}), so the front is empty; allowed: constraints that "
                     "some design meets")


def _hash(obj) -> str:
    return hashlib.sha1(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def _hv(opt, scale):
    if opt is None or len(opt) == 0:
        return 0.0, 0
    F = opt.get("F")
    G = opt.get("G")
    feas = np.all(G <= 0.0, axis=1)
    F = F[feas]
    if len(F) == 0:
        return 0.0, 0
    Fn = F / np.asarray(scale, dtype=float)
    return float(HV(ref_point=np.array(HV_REF))(Fn)), int(len(F))


def _load_checkpoint(ckpt: Path | None, stamp: str):
    """``(evaluations by generation, hypervolume rows)`` of a valid checkpoint for these
    settings and this code, else None (an invalid one is deleted, with a log line)."""
    if not ckpt or not ckpt.exists():
        return None
    try:
        df = read_parquet(ckpt)
        meta = df.attrs
        if meta.get("stamp") != stamp:
            raise ResultFileError("made with other settings or other code")
        hv_rows = list(meta["hypervolume"])
        gens = df["stage"].str.extract(r"^generation (\d+)$")[0].astype(int)
        by_gen = {int(g): part.reset_index(drop=True) for g, part in df.groupby(gens)}
        if sorted(by_gen) != list(range(1, len(hv_rows) + 1)):
            raise ResultFileError("its generations do not run 1..n")
    except (ResultFileError, KeyError, ValueError, TypeError) as exc:
        log.warning("checkpoint %s discarded (%s): starting afresh", ckpt, exc)
        ckpt.unlink(missing_ok=True)
        return None
    return by_gen, hv_rows


def _fresh(problem, center, pop_size, generations, seed, init_spread, replay=None, seeds=()):
    """A new NSGA-II around ``center`` (``replay``: checkpointed evaluations to take;
    ``seeds``: designs placed in the initial population after ``center``)."""
    rng = np.random.default_rng(seed)
    c = problem.to_unit(center)
    X0 = np.clip(c + init_spread * (2.0 * rng.random((pop_size, len(c))) - 1.0), 0.0, 1.0)
    X0[0] = np.clip(c, 0.0, 1.0)
    for i, d in enumerate(list(seeds)[:pop_size - 1], start=1):
        X0[i] = np.clip(problem.to_unit({**center, **d}), 0.0, 1.0)
    algorithm = NSGA2(pop_size=pop_size, sampling=X0, eliminate_duplicates=True)
    algorithm.setup(_Moo(problem, generations, replay), termination=("n_gen", generations),
                    seed=seed, verbose=False)
    return algorithm


def _save_checkpoint(ckpt: Path, stamp, problem, hv_rows) -> None:
    """The evaluations so far and the hypervolume rows, as a verified Parquet file."""
    write_parquet(pd.concat(problem.records, ignore_index=True), ckpt,
                  metadata={"stage": "NSGA-II checkpoint", "stamp": stamp,
                            "hypervolume": hv_rows})


def _front(algorithm, evals: pd.DataFrame, sort_by: str = "x_f") -> pd.DataFrame:
    """The feasible members of the final non-dominated set, looked up by evaluation id."""
    opt = algorithm.opt
    if opt is None or not len(opt):
        return pd.DataFrame(columns=evals.columns)
    feas = np.all(opt.get("G") <= 0.0, axis=1)
    ids = opt.get("evaluation")[feas].astype(int)
    front = evals.set_index("evaluation", drop=False).loc[ids].reset_index(drop=True)
    front = front.drop_duplicates(subset=[c for c in evals.columns if c not in
                                          ("evaluation", "stage", "run_time")])
    return front.sort_values(sort_by).reset_index(drop=True)


@stable_ties()  # ties sorted by their index, on every CPU (gearwalk.core.determinism)
def run_nsga2(problem: Problem, center: dict, pop_size: int = 80, generations: int = 200,
              seed: int = 1, init_spread: float = 0.1, checkpoint=None,
              stop_after=None, seeds=(), checkpoint_every: float = 5.0) -> ParetoResult:
    """NSGA-II on ``[x_f, lambda_max]`` with the problem's constraints.

    Parameters
    ----------
    problem : Problem
        Variables (bounds), baseline, references and constraints (Eq. 19's
        Eqs. 16-18, and a runway limit: :func:`nsga2_constraints`); a front
        member's ``feasible`` is these constraints'.
    center : dict
        Point the initial population is drawn around (the feedforward optimum).
    pop_size, generations, seed : int
        NSGA-II settings.
    init_spread : float
        Half-width of the initial box around ``center``, as a fraction of each range.
    seeds : sequence of dict, optional
        Further designs put into the initial population (e.g. other stages' optima).
    checkpoint : path-like, optional
        File to checkpoint to (every ``checkpoint_every`` seconds) and resume from.
    stop_after : int, optional
        Stop (raise ``KeyboardInterrupt``) after this generation (checkpointed first): for
        testing resumption.
    checkpoint_every : float
        Seconds between checkpoints (each holds every generation evaluated so far; 0: after
        every generation). An interrupted run loses at most this much of its work.

    Returns
    -------
    ParetoResult
    """
    settings = {"problem": type(problem).__name__, "variables": problem.variables,
                "base": problem.base, "refs": problem.references, "criteria": problem.settings,
                "penalty": problem.penalty, "center": center, "pop_size": pop_size,
                "generations": generations, "seed": seed, "init_spread": init_spread,
                "seeds": [dict(d) for d in seeds],
                "constraints": getattr(problem, "constraints", None),
                "constraint_names": problem.constraint_names,
                "conditions": getattr(problem, "conditions", None)}
    from ..core.cache import source_digest

    stamp = _hash({**settings, "source": source_digest()})
    ckpt = Path(checkpoint) if checkpoint else None
    state = _load_checkpoint(ckpt, stamp)
    hv_rows = []
    if state is not None:
        by_gen, hv_rows = state
        log.info("resuming NSGA-II from generation %d of %d (replaying the checkpointed "
                 "evaluations)", len(hv_rows), generations)
    algorithm = _fresh(problem, center, pop_size, generations, seed, init_spread,
                       state[0] if state else None, seeds)
    if state is not None:
        try:
            for _ in range(len(hv_rows)):
                algorithm.next()
        except _Replay as exc:
            log.warning("checkpoint %s does not match the replayed %s: starting afresh",
                        ckpt, exc)
            ckpt.unlink(missing_ok=True)
            problem.records.clear()
            hv_rows = []
            algorithm = _fresh(problem, center, pop_size, generations, seed, init_spread,
                               seeds=seeds)
    resumed = len(hv_rows)
    bar = Progress(generations, "NSGA-II generations")
    bar.update(resumed)
    saved = time.monotonic()
    while algorithm.has_next():
        algorithm.next()
        gen = len(hv_rows) + 1
        bar.update(gen)
        hv, nf = _hv(algorithm.opt, problem.objective_scale)
        hv_rows.append({"generation": gen, "hypervolume": hv, "n_front": nf})
        stop = stop_after is not None and gen >= stop_after
        # every generation's evaluations so far, at most every `checkpoint_every` seconds
        # (a checkpoint holds the whole history: written every generation, its writing grew
        # with the square of the generations, a fifth of a 200-generation run)
        if ckpt and (stop or time.monotonic() - saved >= checkpoint_every):
            _save_checkpoint(ckpt, stamp, problem, hv_rows)
            saved = time.monotonic()
        if stop:
            raise KeyboardInterrupt(f"stopped after generation {gen} (stop_after)")
    bar.close()
    evals = pd.concat(problem.records, ignore_index=True)
    front = _front(algorithm, evals, problem.objectives[0])
    if ckpt and ckpt.exists():
        ckpt.unlink()
    return ParetoResult(front, evals, pd.DataFrame(hv_rows), resumed)
