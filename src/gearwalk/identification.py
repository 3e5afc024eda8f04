"""Identification of the unpublished model parts from every published result.

The paper publishes thirteen operating points with their responses: the
baseline of Table 2 (``x_f``, ``sigma_max``, ``lambda_max``, ``M_b_max``) and
the twelve designs of Tables 4-7 (``x_f`` and ``lambda_max`` each): 28
targets. A *form* is a choice of the model-form options
(:mod:`gearwalk.parameters`, e.g. ``controller_start``, ``b_scale``,
integrator limits) with some unpublished values fixed and others free within
physically argued bounds. :func:`identify` fits a form's free values to the
targets:

1. a seeded Latin-hypercube screening of the free box (every point's thirteen
   runs in one batch);
2. from the best ``starts`` screened points, at least ``spread`` apart in the
   unit cube, a batched Levenberg-Marquardt refinement of the normalised
   residuals (forward-difference Jacobians, all perturbed points in one
   batch; steps clipped to the box).

Residuals are relative errors divided by their tolerance (Table 2: 5 %, the
designs' ``x_f``: 5 %, ``lambda_max``: 10 %), so ``|z| <= 1`` means "within
tolerance". The objective ``J`` is the mean of ``z^2`` over the 28 targets and
the Table 7 trend term ``z_ratio = (ratio - 0.74) / 0.05``, where ``ratio`` is
``lambda_max(b = 17) / lambda_max(b = 675)`` (the paper's 0.0539/0.0732). A
form *meets* the targets when every ``|z| <= 1`` and the Spearman correlation
of the nine Table 7 ``lambda_max`` with the paper's is at least 0.9.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import qmc, spearmanr

from .bounds import Bounds
from .paper import PAPER, TABLE7, Reference
from .progress import Progress
from .parameters import resolve
from .simulation import simulate_batch

__all__ = ["published_designs", "DEFAULT_TOLERANCES", "Form", "FormResult", "score",
           "residual_table", "secondary_table", "identify", "evaluate_values", "FAILED_J",
           "fixed_inertias", "select_ensemble", "ensemble_study", "gather"]

log = logging.getLogger(__name__)

FAILED_J = 1.0e3
TABLE2_QUANTITIES = ("x_f", "sigma_max", "lambda_max", "M_b_max")
DEFAULT_TOLERANCES = {"table2": 0.05, "x_f": 0.05, "lambda_max": 0.10, "spearman": 0.9,
                      "ratio": 0.05}
RATIO_PAPER = TABLE7[-1][4] / TABLE7[0][4]  # lambda_max(b = 17) / lambda_max(b = 675) = 0.736


def fixed_inertias(params: dict) -> dict:
    """Geometric estimates of the unpublished inertias ``J1``, ``J2``, ``J_wl`` [kg*m^2].

    ``J1`` and ``J2`` are the slender-rod inertias ``m L^2 / 12`` of the outer
    cylinder (length ``2 l0``) and the piston rod (``l2``); ``J_wl`` is the
    wheel's own inertia about its centre, ``J_w + J_t``. They are fixed, not
    fitted: an earlier search found ``J1`` of 5 or 58 fitting about equally
    (identification-leads), so the data do not pin it.
    """
    return {
        "J1": params["m1"] * (2.0 * params["l0"]) ** 2 / 12.0,
        "J2": params["m2"] * params["l2"] ** 2 / 12.0,
        "J_wl": params["J_w"] + params["J_t"],
    }


def published_designs(reference: Reference = PAPER) -> list[dict]:
    """The published operating points and their responses (the paper's: thirteen).

    Parameters
    ----------
    reference : Reference
        Where the targets come from (:data:`gearwalk.paper.PAPER`, or a user's data).

    Returns
    -------
    list of dict
        ``name`` (``baseline``, ``table4`` ... ``table7_9``), ``table``,
        ``overrides`` (the design's parameters; the baseline has none) and
        ``targets`` (``{quantity: published value}``). The Table 7 rows come in
        the order of decreasing ``b``.
    """
    t2 = reference.table2
    out = [{"name": "baseline", "table": 2, "overrides": {},
            "targets": {q: t2[q]["model"] for q in TABLE2_QUANTITIES if q in t2}}]
    for case, o in reference.optima.items():
        out.append({"name": f"table{o.get('table', case)}", "table": o.get("table", 4),
                    "case": case,
                    "overrides": {k: float(v) for k, v in o["variables"].items()},
                    "targets": {"x_f": o["x_f"], "lambda_max": o["lambda_max"]}})
    rows = sorted(reference.table7, key=lambda r: -float(r[3]))
    for i, (K_p, K_I, K_D, b, lam, xf) in enumerate(rows, start=1):
        out.append({"name": f"table7_{i}", "table": 7,
                    "overrides": {"K_p": float(K_p), "K_I": float(K_I), "K_D": float(K_D),
                                  "b": float(b)},
                    "targets": {"x_f": xf, "lambda_max": lam}})
    return out


# Published statements on the STFT amplitudes (secondary targets):
# Section 3.3, the baseline's references of Eqs. 16-18 ...
SECTION33 = {"A_lambda_max": 0.023, "A_Mb_max": 6600.0}
# ... and Section 5.1.4, the three single-objective optima: "apart from the maximum
# gear walk angle amplitudes, all the other amplitudes are smaller than 0.004 rad. When
# the frequency is high, the gear walk angle amplitudes are all smaller than 5e-4 rad
# and the braking torque amplitudes are smaller than 400 N m."
SECTION514 = {"A_lambda": 0.004, "A_lambda_hf": 5.0e-4, "A_Mb_hf": 400.0}


def secondary_table(criteria: pd.DataFrame, designs=None, tolerance: float = 0.10,
                    reference: Reference = PAPER) -> pd.DataFrame:
    """The published statements on amplitudes and feasibility, checked for one parameter set.

    Rows (``kind``):

    - ``section 3.3``: the baseline's ``A_lambda_max`` and ``A_Mb_max`` against
      0.023 rad and 6600 N m (two-sided);
    - ``section 5.1.4``: Tables 4-6's ``A_lambda <= 0.004`` rad,
      ``A_lambda_hf <= 5e-4`` rad, ``A_Mb_hf <= 400`` N m (one-sided);
    - ``feasible``: Eqs. 16-18 of every published design against this model's
      own baseline references (``A_lambda <= A_lambda_max0 / 2``,
      ``A_lambda_hf <= A_lambda_max0 / 10``, ``A_Mb_hf <= A_Mb_max0 / 10``),
      and Eq. 15 (``x_f <= x_f0``) for Tables 4-6, as the paper's optima
      satisfied them (one-sided).

    The Section 3.3 rows take the reference's ``A_lambda_max0`` and ``A_Mb_max0``
    (when it has them); the Section 5.1.4 rows are the paper's statements and
    are checked for the paper only.

    ``z`` is the relative excess over the limit divided by ``tolerance`` (0 when
    satisfied), or the relative error divided by it for the two-sided rows.
    """
    designs = designs or published_designs(reference)
    base = criteria.iloc[0]
    ok = (criteria["status"] == "ok").to_numpy()
    rows = []

    def add(kind, design, q, ours, limit, two_sided=False):
        ratio = ours / limit - 1.0 if np.isfinite(ours) else np.inf
        z = ratio / tolerance if two_sided else max(ratio, 0.0) / tolerance
        rows.append({"kind": kind, "design": design, "quantity": q, "limit": limit,
                     "ours": ours, "excess_pct": 100.0 * ratio, "z": z,
                     "two_sided": two_sided})

    sec33 = {q: reference.references[f"{q}0"] for q in SECTION33
             if f"{q}0" in reference.references}
    for q, v in sec33.items():
        add("section 3.3", "baseline", q, float(base[q]) if ok[0] else np.nan, v, True)
    refs = {"A_lambda": 0.5 * base["A_lambda_max"], "A_lambda_hf": 0.1 * base["A_lambda_max"],
            "A_Mb_hf": 0.1 * base["A_Mb_max"], "x_f": base["x_f"]}
    for i, (d, (_, c)) in enumerate(zip(designs, criteria.iterrows())):
        if d["table"] == 2:
            continue
        val = (lambda q: float(c[q]) if ok[i] else np.nan)
        if d["table"] in (4, 5, 6) and reference.is_paper:
            for q, v in SECTION514.items():
                add("section 5.1.4", d["name"], q, val(q), v)
        for q in ("A_lambda", "A_lambda_hf", "A_Mb_hf") + (("x_f",) if d["table"] != 7 else ()):
            add("feasible", d["name"], q, val(q), float(refs[q]))
    return pd.DataFrame(rows, columns=["kind", "design", "quantity", "limit", "ours",
                                       "excess_pct", "z", "two_sided"])


def _tolerance(design: dict, quantity: str, tol: dict) -> float:
    return tol["table2"] if design["table"] == 2 else tol[quantity]


def residual_table(criteria: pd.DataFrame, designs=None, tolerances=None) -> pd.DataFrame:
    """Every target's residual for one parameter set.

    Parameters
    ----------
    criteria : DataFrame
        The criteria of the designs' runs, one row per design in the order of
        ``designs`` (with ``status``).
    designs : list of dict, optional
        :func:`published_designs` (default).
    tolerances : dict, optional
        :data:`DEFAULT_TOLERANCES` keys.

    Returns
    -------
    DataFrame
        ``design table quantity paper ours error_pct tolerance_pct z status``.
    """
    designs = designs or published_designs()
    tol = {**DEFAULT_TOLERANCES, **(tolerances or {})}
    rows = []
    for d, (_, c) in zip(designs, criteria.iterrows()):
        for q, v in d["targets"].items():
            ours = float(c[q]) if c["status"] == "ok" else np.nan
            t = _tolerance(d, q, tol)
            err = ours / v - 1.0
            rows.append({"design": d["name"], "table": d["table"], "quantity": q, "paper": v,
                         "ours": ours, "error_pct": 100.0 * err, "tolerance_pct": 100.0 * t,
                         "z": err / t, "status": c["status"]})
    return pd.DataFrame(rows)


def score(res: pd.DataFrame, tolerances=None, subset=None, secondary=None,
          weight: float = 0.0) -> dict:
    """Objective and target checks of one residual table.

    Parameters
    ----------
    res : DataFrame
        From :func:`residual_table`.
    tolerances : dict, optional
        Overrides of :data:`DEFAULT_TOLERANCES`.
    subset : {'all', 'table2'}, optional
        Targets the objective ``J`` is computed over (default ``all``: the 28
        targets and the trend term). The checks are always over all targets.
    secondary : DataFrame, optional
        :func:`secondary_table` of the same parameter set.
    weight : float
        Weight of the secondary targets in ``J``: ``J`` adds ``weight`` times
        their sum of ``z^2`` divided by the number of primary terms.

    Returns
    -------
    dict
        ``J`` (the objective), ``J_all`` (over every target and the trend),
        ``max_abs_z``, ``n_met`` (targets within tolerance), ``n_targets``,
        ``ratio`` (Table 7 ``lambda_max`` at b = 17 over b = 675),
        ``z_ratio``, ``spearman`` (Table 7 ``lambda_max`` against the paper's),
        ``spearman_x_f``, ``worst`` (the target with the largest ``|z|``),
        ``meets`` (every ``|z| <= 1``, ``|z_ratio| <= 1``, Spearman >= the tolerance);
        with ``secondary``: ``n_secondary_met``, ``n_secondary``,
        ``secondary_worst``, ``J_secondary`` (mean ``z^2``).
    """
    tol = {**DEFAULT_TOLERANCES, **(tolerances or {})}
    z = res["z"].to_numpy(dtype=float)
    failed = not np.all(np.isfinite(z))
    t7 = res[res["table"] == 7]
    lam = t7[t7["quantity"] == "lambda_max"]
    xf = t7[t7["quantity"] == "x_f"]
    trend = len(lam) >= 2
    if failed or not trend:
        ratio = rho = rho_x = np.nan
        z_ratio = np.nan
    else:  # Table 7 rows come by decreasing b: ratio = lambda_max(smallest b) / (largest b)
        ours = lam["ours"].to_numpy()
        theirs = lam["paper"].to_numpy()
        ratio = float(ours[-1] / ours[0])
        z_ratio = (ratio - theirs[-1] / theirs[0]) / tol["ratio"]
        rho = float(spearmanr(ours, lam["paper"].to_numpy()).statistic)
        rho_x = float(spearmanr(xf["ours"].to_numpy(), xf["paper"].to_numpy()).statistic)
    if failed:
        J_all = J = FAILED_J
    else:
        terms = np.append(z, z_ratio) if np.isfinite(z_ratio) else z
        J_all = float(np.mean(terms ** 2))
        if subset == "table2":
            J = float(np.mean(res.loc[res["table"] == 2, "z"].to_numpy(dtype=float) ** 2))
        else:
            J = J_all
    absz = np.abs(np.where(np.isfinite(z), z, np.inf))
    i = int(np.argmax(absz))
    worst = f"{res['design'].iloc[i]} {res['quantity'].iloc[i]} {res['error_pct'].iloc[i]:+.1f} %"
    meets = (not failed and bool(np.all(absz <= 1.0))
             and (not trend or (abs(z_ratio) <= 1.0 and np.isfinite(rho)
                                and rho >= tol["spearman"])))
    out = {"J": J, "J_all": J_all, "max_abs_z": float(absz.max()),
           "n_met": int(np.sum(absz <= 1.0)), "n_targets": int(len(z)), "ratio": ratio,
           "z_ratio": float(z_ratio), "spearman": rho, "spearman_x_f": rho_x,
           "worst": worst, "meets": bool(meets)}
    if secondary is not None and len(secondary) == 0:
        out.update({"J_secondary": 0.0, "n_secondary_met": 0, "n_secondary": 0,
                    "secondary_worst": "none (no published statements)"})
    elif secondary is not None:
        zs = secondary["z"].to_numpy(dtype=float)
        zs = np.where(np.isfinite(zs), zs, 1.0e3)
        j = int(np.argmax(np.abs(zs)))
        out.update({"J_secondary": float(np.mean(zs ** 2)),
                    "n_secondary_met": int(np.sum(np.abs(zs) <= 1.0)),
                    "n_secondary": int(len(zs)),
                    "secondary_worst": f"{secondary['design'].iloc[j]} "
                                       f"{secondary['quantity'].iloc[j]} "
                                       f"{secondary['excess_pct'].iloc[j]:+.0f} %"})
        if weight > 0.0 and not failed:
            n_primary = len(TABLE2_QUANTITIES) if subset == "table2" else len(z) + 1
            out["J"] = J + weight * float(np.sum(zs ** 2)) / n_primary
    return out


@dataclass
class Form:
    """A model form: options and fixed values, free values with bounds.

    Attributes
    ----------
    name : str
    options : dict
        Parameter overrides that define the form (model-form options and fixed
        unpublished values), applied over the package defaults.
    free : Bounds
        The unpublished values fitted, with their bounds.
    targets : {'all', 'table2'}
        What the fit minimises (the checks are always over all targets).
    secondary_weight : float
        Weight of the secondary targets (:func:`secondary_table`) in the fit
        (0: checked and reported only).
    start : dict
        Free values refined from before the screened starts (a warm start, e.g.
        the values in use; empty: none).
    description : str
    """

    name: str
    options: dict
    free: Bounds
    targets: str = "all"
    secondary_weight: float = 0.0
    start: dict = field(default_factory=dict)
    description: str = ""

    @classmethod
    def from_config(cls, name: str, spec: dict) -> "Form":
        """Build a form from its config entry (``options``, ``free``, ``targets``, ``description``)."""
        return cls(name, dict(spec.get("options") or {}), Bounds.from_dict(spec["free"]),
                   spec.get("targets", "all"), float(spec.get("secondary_weight", 0.0)),
                   dict(spec.get("start") or {}), spec.get("description", ""))


def evaluate_values(form: Form, values_list, tolerances=None, designs=None, threads=None,
                    reference: Reference = PAPER):
    """Simulate the published designs for each parameter set of a form.

    Parameters
    ----------
    form : Form
    values_list : sequence of dict
        Values of the form's free parameters, one dict per parameter set.
    tolerances : dict, optional
    designs : list of dict, optional
        :func:`published_designs` of ``reference`` (default).
    threads : int, optional
    reference : Reference

    Returns
    -------
    scores : list of dict
        :func:`score` of each parameter set.
    tables : list of DataFrame
        :func:`residual_table` of each.
    secondaries : list of DataFrame
        :func:`secondary_table` of each.
    """
    designs = designs or published_designs(reference)
    runs = [{**form.options, **v, **d["overrides"]} for v in values_list for d in designs]
    df = simulate_batch(runs, threads=threads, model=None) if runs else pd.DataFrame()
    n = len(designs)
    scores, tables, secondaries = [], [], []
    for i in range(len(values_list)):
        crit = df.iloc[i * n:(i + 1) * n].reset_index(drop=True)
        res = residual_table(crit, designs, tolerances)
        sec = secondary_table(crit, designs, reference=reference)
        tables.append(res)
        secondaries.append(sec)
        scores.append(score(res, tolerances, form.targets, sec, form.secondary_weight))
    return scores, tables, secondaries


@dataclass
class FormResult:
    """Outcome of :func:`identify` for one form.

    Attributes
    ----------
    form : Form
    values : dict
        Best free values.
    score : dict
        :func:`score` at ``values``.
    residuals : DataFrame
        :func:`residual_table` at ``values``.
    secondary : DataFrame
        :func:`secondary_table` at ``values``.
    history : DataFrame
        Every evaluated parameter set: free values, ``J``, ``J_all``,
        ``max_abs_z``, ``meets``, ``phase`` (``screening``, ``refine <k>``).
    evaluations : int
        Parameter sets evaluated (each is thirteen simulations).
    """

    form: Form
    values: dict
    score: dict
    residuals: pd.DataFrame
    secondary: pd.DataFrame
    history: pd.DataFrame = field(repr=False)
    evaluations: int = 0

    @property
    def model(self) -> dict:
        """The identified parameter overrides: the form's options and its fitted values."""
        return {**self.form.options, **self.values}

    def to_dict(self) -> dict:
        """Plain summary (JSON-safe): form, values, model, score, evaluations."""
        f = self.form
        return {"form": f.name, "description": f.description, "options": f.options,
                "free": f.free.to_dict(), "targets": f.targets,
                "secondary_weight": f.secondary_weight, "start": f.start,
                "values": self.values, "model": self.model, "score": self.score,
                "evaluations": self.evaluations,
                "at_bound": [n for n, lo, hi in zip(f.free.names, f.free.low, f.free.high)
                             if min(abs(self.values[n] - lo), abs(self.values[n] - hi))
                             <= 1e-6 * (hi - lo)]}


class _Evaluator:
    """Batched evaluation of unit-cube points of a form, with a history."""

    def __init__(self, form, tolerances, threads, reference=PAPER):
        self.form = form
        self.tol = tolerances
        self.threads = threads
        self.reference = reference
        self.records = []
        self.best = (np.inf, None, None, None, None)
        self.designs = published_designs(reference)
        self.n_designs = len(self.designs)
        self.trend = sum(d["table"] == 7 for d in self.designs) >= 2

    def __call__(self, U, phase):
        U = np.atleast_2d(np.clip(U, 0.0, 1.0))
        values = [self.form.free.values_of(u) for u in U]
        scores, tables, secs = evaluate_values(self.form, values, self.tol, self.designs,
                                               self.threads, self.reference)
        J = np.array([s["J"] for s in scores])
        for u, v, s, t, sec in zip(U, values, scores, tables, secs):
            rec = {**v, **{k: s[k] for k in ("J", "J_all", "max_abs_z", "n_met", "ratio",
                                             "spearman", "meets", "J_secondary",
                                             "n_secondary_met")}, "phase": phase}
            self.records.append(rec)
            if s["J"] < self.best[0]:
                self.best = (s["J"], u.copy(), s, t, sec)
        zs = [self._vector(t, s, sec) for t, s, sec in zip(tables, scores, secs)]
        return J, zs, scores

    def _vector(self, table, score, sec):
        """The residual vector whose squared mean is J (what the LM works on)."""
        z = table["z"].to_numpy(dtype=float)
        if self.form.targets == "table2":
            r = z[:len(TABLE2_QUANTITIES)]
        else:
            zr = score["z_ratio"]
            r = np.append(z, zr if np.isfinite(zr) else 0.0) if self.trend else z
        if self.form.secondary_weight > 0.0 and len(sec):
            zs = sec["z"].to_numpy(dtype=float)
            zs = np.where(np.isfinite(zs), zs, 1.0e3)
            r = np.append(r, np.sqrt(self.form.secondary_weight) * zs)
        return r

    @property
    def history(self):
        return pd.DataFrame(self.records)


def _levenberg_marquardt(ev: _Evaluator, u0, max_iterations=20, fd_step=0.01, tol=1e-4,
                         phase="refine", bar=None):
    """Bounded Levenberg-Marquardt on the normalised residuals in the unit cube.

    Each iteration evaluates the forward-difference Jacobian (``n`` perturbed
    points) and three trial steps of different damping in one batch; a step is
    taken when it lowers ``J``. Failed runs (``J = FAILED_J``) are never
    accepted. Returns the best unit point and its ``J``.
    """
    n = len(u0)
    u = np.clip(np.asarray(u0, float), 0.0, 1.0)
    J, zs, _ = ev(u[None, :], phase)
    J, r = float(J[0]), zs[0]
    mu = 1e-2
    for it in range(max_iterations):
        if bar is not None:
            bar.update(step=1)
        if J >= FAILED_J:
            break
        # forward differences away from the nearer bound
        H = np.where(u + fd_step <= 1.0, fd_step, -fd_step)
        P = u[None, :] + np.diag(H)
        Jp, zp, _ = ev(P, f"{phase} jacobian")
        ok = Jp < FAILED_J  # a failed perturbed run leaves its column of the Jacobian zero
        R = np.array(zp)
        G = np.zeros((len(r), n))
        G[:, ok] = ((R[ok] - r[None, :]) / H[ok][:, None]).T
        JtJ = G.T @ G
        g = G.T @ r
        trials = []
        for m in (mu * 0.1, mu, mu * 10.0):
            A = JtJ + m * np.diag(np.diag(JtJ) + 1e-12)
            try:
                step = -np.linalg.solve(A, g)
            except np.linalg.LinAlgError:
                continue
            trials.append((m, np.clip(u + step, 0.0, 1.0)))
        if not trials:
            break
        Jt, zt, _ = ev(np.array([t[1] for t in trials]), phase)
        k = int(np.argmin(Jt))
        if Jt[k] < J - tol * max(J, 1e-12):
            du = np.max(np.abs(trials[k][1] - u))
            u, J = trials[k][1], float(Jt[k])
            r = zt[k]
            mu = max(trials[k][0] * 0.3, 1e-6)
            log.info("%s: iteration %d, J %.4f, step %.3g", phase, it + 1, J, du)
            if du < 1e-4:
                break
        else:
            mu *= 30.0
            if mu > 1e4:
                break
    return u, J


def identify(form: Form, screen: int = 200, starts: int = 3, spread: float = 0.2,
             max_iterations: int = 20, fd_step: float = 0.01, seed: int = 1,
             tolerances=None, threads=None, reference: Reference = PAPER) -> FormResult:
    """Fit a form's free values to the published results.

    Parameters
    ----------
    form : Form
    screen : int
        Latin-hypercube points screened (each is thirteen runs).
    starts : int
        Refinements from the best screened points at least ``spread`` apart (plus
        one from the form's ``start``, if it has one).
    spread : float
        Smallest distance between starts in the unit cube.
    max_iterations : int
        Levenberg-Marquardt iterations per start.
    fd_step : float
        Forward-difference step in the unit cube.
    seed : int
        Seed of the screening design.
    tolerances : dict, optional
        Overrides of :data:`DEFAULT_TOLERANCES`.
    threads : int, optional
    reference : Reference
        The targets (the paper's by default).

    Returns
    -------
    FormResult
    """
    ev = _Evaluator(form, tolerances, threads, reference)
    d = len(form.free)
    U = qmc.LatinHypercube(d=d, seed=seed).random(screen)
    J, _, _ = ev(U, "screening")
    log.info("form %s: screened %d points, best J %.4f", form.name, screen, float(J.min()))
    points = [form.free.unit_of(form.start)] if form.start else []
    for i in np.argsort(J, kind="stable"):
        if len(points) >= starts + bool(form.start) or J[i] >= FAILED_J:
            break
        if all(np.linalg.norm(U[i] - q) >= spread for q in points):
            points.append(U[i])
    bar = Progress(len(points) * max_iterations, f"identify {form.name}")
    for k, u0 in enumerate(points):
        bar.update(k * max_iterations)
        u, Jk = _levenberg_marquardt(ev, u0, max_iterations, fd_step, phase=f"refine {k + 1}",
                                     bar=bar)
        log.info("form %s: refinement %d/%d ends at J %.4f", form.name, k + 1, len(points), Jk)
    bar.update(len(points) * max_iterations)
    bar.close()
    _, u_best, s_best, t_best, sec_best = ev.best
    values = form.free.values_of(u_best)
    hist = ev.history
    return FormResult(form, values, s_best, t_best, sec_best, hist, len(hist))


# --- ensemble of admissible calibrations ------------------------------------------------

def refine_more(form: Form, history: pd.DataFrame, n: int = 3, spread: float = 0.2,
                max_iterations: int = 12, fd_step: float = 0.01, tolerances=None,
                threads=None, reference: Reference = PAPER) -> pd.DataFrame:
    """Independent fits of a form: refinements from more of its screened points.

    The ``n`` best screened points (``phase == "screening"``) that lie at least
    ``spread`` (unit cube) from every refinement start already used and from
    each other are refined as in :func:`identify`, so that an ensemble can hold
    distinct admissible calibrations rather than near-copies of one.

    Returns
    -------
    DataFrame
        The new evaluations (``phase`` = ``ensemble refine <k>``).
    """
    ev = _Evaluator(form, tolerances, threads, reference)
    names = list(form.free.names)
    U = form.free.to_unit(history[names].to_numpy(dtype=float))
    phase = history["phase"].astype(str)
    used = [U[i] for i in range(len(U)) if phase.iloc[i].startswith("refine")
            and (i == 0 or phase.iloc[i - 1] != phase.iloc[i])]
    scr = np.flatnonzero((phase == "screening").to_numpy())
    order = scr[np.argsort(history["J"].to_numpy()[scr], kind="stable")]
    k = 0
    for i in order:
        if k >= n or history["J"].iloc[i] >= FAILED_J:
            break
        if all(np.linalg.norm(U[i] - q) >= spread for q in used):
            used.append(U[i])
            k += 1
            _levenberg_marquardt(ev, U[i], max_iterations, fd_step, phase=f"ensemble refine {k}")
    return ev.history


def select_ensemble(candidates: list, n: int = 6, spread: float = 0.1) -> list:
    """Spread-out admissible parameter sets, best first.

    Parameters
    ----------
    candidates : list of (Form, DataFrame)
        Each form with its identification history; rows with ``meets`` true
        are admissible.
    n : int
        Members wanted (fewer if fewer are admissible).
    spread : float
        Smallest distance between two members of the same form, in its unit
        cube (members of different forms always count as distinct).

    Returns
    -------
    list of dict
        ``form``, ``values`` (free values), ``model`` (the form's options and
        values), ``J_all``; the best admissible set first, then greedily the
        one farthest from those chosen.
    """
    pool = []
    for form, hist in candidates:
        ok = hist[hist["meets"].astype(bool)]
        for _, r in ok.iterrows():
            v = {k: float(r[k]) for k in form.free.names}
            pool.append({"form": form, "values": v, "u": form.free.unit_of(v),
                         "J_all": float(r["J_all"])})
    pool.sort(key=lambda c: c["J_all"])
    chosen = []

    def dist(a, b):
        return np.linalg.norm(a["u"] - b["u"]) if a["form"].name == b["form"].name else np.inf

    while pool and len(chosen) < n:
        if not chosen:
            best = pool[0]
        else:
            d = [min(dist(c, m) for m in chosen) for c in pool]
            j = int(np.argmax(d))
            if d[j] < spread:
                break
            best = pool[j]
        chosen.append(best)
        pool = [c for c in pool if c is not best]
    return [{"form": c["form"].name, "values": c["values"],
             "model": {**c["form"].options, **c["values"]}, "J_all": c["J_all"]} for c in chosen]


@dataclass
class EnsembleStudy:
    """The paper's conclusions evaluated on each admissible calibration.

    Attributes
    ----------
    members : DataFrame
        One row per member: ``member``, ``form``, ``J_all`` and its values.
    designs : DataFrame
        The published designs' residuals on every member (``member`` column).
    cases : DataFrame
        The single-objective cases re-optimised on every member.
    conclusions : DataFrame
        ``conclusion``, ``paper``, ``min``, ``max``, ``n_members``, ``values``.
    """

    members: pd.DataFrame
    designs: pd.DataFrame
    cases: pd.DataFrame
    conclusions: pd.DataFrame


def fixed_form(name: str, model: dict) -> Form:
    """A form with nothing free: ``model`` as it stands (to score a given parameter set)."""
    return Form(name, dict(model), Bounds((), (), ()))


def _published_effects(table: pd.DataFrame) -> dict:
    """lambda_max reductions of the published optima and the Table 7 trend, from residuals."""
    lam = table[table["quantity"] == "lambda_max"].set_index("design")["ours"]
    xf = table[table["quantity"] == "x_f"].set_index("design")["ours"]
    out = {f"{d} design: lambda_max reduction [%]": 100.0 * (1.0 - lam[d] / lam["baseline"])
           for d in lam.index if d != "baseline" and not d.startswith("table7_")}
    t7 = [d for d in lam.index if d.startswith("table7_")]
    if len(t7) >= 2:  # by decreasing b: the last has the smallest
        out["Table 7: lambda_max(smallest b) / lambda_max(largest b)"] = lam[t7[-1]] / lam[t7[0]]
        out["Table 7: x_f(smallest b) - x_f(largest b) [m]"] = xf[t7[-1]] - xf[t7[0]]
    return out


def _reference_effects(designs: list) -> dict:
    """The same effects as :func:`_published_effects`, from the reference's own numbers."""
    t = pd.DataFrame([{"design": d["name"], "quantity": q, "ours": v}
                      for d in designs for q, v in d["targets"].items()])
    return _published_effects(t)


def ensemble_study(members: list, cases: dict, settings: dict, references: str = "self",
                   penalty: float = 10.0, criteria_settings=None, tolerances=None,
                   threads=None, reference: Reference = PAPER) -> EnsembleStudy:
    """Evaluate the published designs and re-run single-objective cases on each member.

    Parameters
    ----------
    members : list of dict
        From :func:`select_ensemble`.
    cases : dict
        ``{case: {"variables": {...}, "start": {...}}}`` (the optimisation config).
    settings : dict
        Reduced search budget: ``starts``, ``screen``, ``seed``,
        ``pattern_search``, ``nelder_mead``.
    references : {'self', 'paper'}
        Constraint references (``self``: each member's own baseline).
    penalty : float
        Exact-penalty weight.
    criteria_settings : dict, optional
    tolerances : dict, optional
    threads : int, optional

    Returns
    -------
    EnsembleStudy
    """
    from .optimisation import optimise, problem_from_case, references_from, start_values

    designs = published_designs(reference)
    mrows, drows, crows = [], [], []
    effects = []
    for i, m in enumerate(members, start=1):
        label = f"{i}: {m['form']}"
        form = fixed_form(label, m["model"])
        _, tables, _ = evaluate_values(form, [{}], tolerances, designs, threads, reference)
        table = tables[0].assign(member=label)
        drows.append(table)
        eff = _published_effects(table)
        baseline = simulate_batch([m["model"]], settings=criteria_settings, threads=threads,
                                  model=None).iloc[0]
        refs = references_from(references, baseline, reference)
        mrows.append({"member": label, "form": m["form"], "J_all": m["J_all"], **m["values"]})
        model = resolve(m["model"])
        for case, spec in cases.items():
            problem = problem_from_case(spec, m["model"], refs, criteria_settings,
                                        threads=threads, penalty=penalty)
            res = optimise(problem, start_values(spec, model), settings["pattern_search"],
                           settings["nelder_mead"], starts=settings["starts"],
                           seed=settings["seed"], screen=settings["screen"])
            imp = 100.0 * (1.0 - res.criteria["lambda_max"] / refs["lambda_max0"])
            crows.append({"member": label, "case": case, "lambda_improvement_pct": imp,
                          "x_f": res.criteria["x_f"],
                          "x_f_change_pct": 100.0 * (res.criteria["x_f"] / refs["x_f0"] - 1.0),
                          "feasible": res.feasible, "evaluations": len(res.history),
                          **res.variables})
            eff[f"{case} optimisation: lambda_max improvement [%]"] = imp
            log.info("member %s, case %s: lambda_max -%.1f %%, x_f %.1f m, feasible %s",
                     label, case, imp, res.criteria["x_f"], res.feasible)
        effects.append(eff)
    paper = {**_reference_effects(designs),
             **{f"{c} optimisation: lambda_max improvement [%]": reference.optima[c]["improvement"]
                for c in cases if c in reference.optima}}
    conc = []
    if not members:
        log.warning("no admissible calibration (no parameter set met every target): the "
                    "ensemble is empty")
    for key in (effects[0] if effects else {}):
        vals = np.array([e[key] for e in effects], dtype=float)
        conc.append({"conclusion": key, "paper": paper.get(key, np.nan),
                     "min": float(np.nanmin(vals)), "max": float(np.nanmax(vals)),
                     "n_members": len(vals),
                     "values": "; ".join(f"{v:.4g}" for v in vals)})
    return EnsembleStudy(
        pd.DataFrame(mrows, columns=["member", "form", "J_all"] if not mrows else None),
        pd.concat(drows, ignore_index=True) if drows else pd.DataFrame(
            columns=["design", "table", "quantity", "paper", "ours", "error_pct", "member"]),
        pd.DataFrame(crows, columns=None if crows else [
            "member", "case", "lambda_improvement_pct", "x_f", "x_f_change_pct", "feasible"]),
        pd.DataFrame(conc, columns=["conclusion", "paper", "min", "max", "n_members", "values"]))


@dataclass
class Gathered:
    """The identification gathered over forms (see :func:`gather`)."""

    ranking: pd.DataFrame
    residuals: pd.DataFrame
    study_residuals: pd.DataFrame
    summary: dict


def _matches(model: dict, candidate: dict, rtol: float = 0.05) -> bool:
    """Whether ``model`` sets every value of ``candidate`` (numbers within ``rtol``: the
    config's rounded values against a fit that a short search may move a little)."""
    for k, v in candidate.items():
        m = model.get(k)
        if isinstance(v, (int, float)) and isinstance(m, (int, float)):
            if abs(m - v) > rtol * max(abs(v), 1e-12):
                return False
        elif m != v:
            return False
    return True


def gather(results: list, residuals: dict, secondary: dict, model: dict,
           conclusions: pd.DataFrame | None = None, tolerances=None, threads=None,
           reference: Reference = PAPER) -> Gathered:
    """Rank the forms, collect their residuals and score the study's own model.

    Parameters
    ----------
    results : list of dict
        :meth:`FormResult.to_dict` of each form.
    residuals, secondary : dict
        ``{form: DataFrame}`` of :func:`residual_table` and :func:`secondary_table`.
    model : dict
        The study's baseline overrides (config ``model:``).
    conclusions : DataFrame, optional
        :attr:`EnsembleStudy.conclusions`.

    Returns
    -------
    Gathered
        ``ranking`` (forms meeting every target first, then by ``J_all``),
        ``residuals`` (long, with ``form``), ``study_residuals`` and ``summary``.
    """
    rows = []
    for r in results:
        s = r["score"]
        rows.append({"form": r["form"], "description": r["description"], "meets": s["meets"],
                     "J_all": s["J_all"], "J_fit": s["J"], "max_abs_z": s["max_abs_z"],
                     "n_met": s["n_met"], "n_targets": s["n_targets"], "ratio": s["ratio"],
                     "spearman": s["spearman"], "spearman_x_f": s["spearman_x_f"],
                     "worst": s["worst"], "n_secondary_met": s.get("n_secondary_met"),
                     "n_secondary": s.get("n_secondary"),
                     "secondary_worst": s.get("secondary_worst"),
                     "fitted_to": r["targets"], "evaluations": r["evaluations"],
                     "wall_time_s": r.get("wall_time_s"), "at_bound": ", ".join(r["at_bound"]),
                     "values": ", ".join(f"{k}={v:.4g}" for k, v in r["values"].items())})
    ranking = pd.DataFrame(rows).sort_values(["meets", "J_all"], ascending=[False, True],
                                             kind="stable").reset_index(drop=True)
    ranking.insert(0, "rank", np.arange(1, len(ranking) + 1))
    long = pd.concat([df.assign(form=f) for f, df in residuals.items()], ignore_index=True)
    study = fixed_form("study model", model)
    scores, tables, secs = evaluate_values(study, [{}], tolerances, threads=threads,
                                           reference=reference)
    matches = [r["form"] for r in results if _matches(model, r["model"])]
    summary = {"ranking": ranking.to_dict("records"), "best_form": ranking["form"].iloc[0],
               "study_model": {**scores[0], "matches_form": matches,
                               "secondary": secs[0].to_dict("records")},
               "ensemble": [] if conclusions is None else conclusions.to_dict("records")}
    return Gathered(ranking, long, tables[0].assign(form="study model"), summary)
