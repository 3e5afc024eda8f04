"""Scoring a parameter set on each group of the paper's evidence.

- Group A, the 28 targets and the Table 7 trend (:func:`score`): the objective ``J`` is the
  mean of ``z^2`` over them; a form *meets* A when every ``|z| <= 1``, the trend's ``|z| <=
  1`` and the Spearman correlation of the nine Table 7 ``lambda_max`` with the paper's is at
  least 0.9.
- Group B, the statements (:func:`gearwalk.identification.targets.secondary_table`): met when
  at least ``b_statements`` (47) of them are within tolerance and at least ``b_designs`` (11)
  of the 12 published designs are feasible; fitted with the form's ``secondary_weight``.
- Group C, Table 3 (:func:`table3_evidence`): the percent contributions of the nine DOE
  parameters from a Latin hypercube on the candidate model over Table 3's ranges (a reduced
  design inside the study, the full one for the chosen form), per response column Spearman
  against the paper's; met when every column's is at least ``c_spearman`` (0.6).
- Group D, Fig. 6 (:func:`fig6_evidence`): the baseline's dominant brake-torque and gear-walk
  frequencies in 1.5-2.5 s and 8-9 s (FFT from 2 Hz, as the paper's Fig. 6(c), (d)) within
  ``d_hz`` (2 Hz) of the paper's (torque 4 Hz, then 6 or 11 Hz; gear walk 4 Hz), and the gear
  walk's frequency falling with time (its amplitude-weighted mean frequency below 15 Hz).

scipy.stats is not imported here (Spearman's rho is
:func:`gearwalk.analysis.sensitivity.rank_correlation`, the Latin hypercubes
:func:`gearwalk.analysis.sampling.latin_hypercube`, both held to scipy's by the tests): the workflow's
config check imports this package (the limits of group B) whenever Snakemake reads the
Snakefile, and scipy.stats alone took 1.5-2.5 s of every ``snakemake`` call, dry runs too,
and 1-1.5 s of each identification job's start-up.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..analysis.sampling import latin_hypercube
from ..analysis.sensitivity import rank_correlation
from ..definitions.paper import PAPER, Reference
from ..simulation import simulate_batch
from .forms import Form, fixed_form
from .targets import (
    DEFAULT_TOLERANCES,
    FAILED_J,
    TABLE2_QUANTITIES,
    published_designs,
    residual_table,
    secondary_table,
)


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
        ``meets`` (every ``|z| <= 1``, ``|z_ratio| <= 1``, Spearman >= the tolerance),
        ``ratio_paper``, ``ratio_tolerance`` and ``spearman_limit`` (what ``meets`` used);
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
        ratio = rho = rho_x = ratio_paper = np.nan
        z_ratio = np.nan
    else:  # Table 7 rows come by decreasing b: ratio = lambda_max(smallest b) / (largest b)
        ours = lam["ours"].to_numpy()
        theirs = lam["paper"].to_numpy()
        ratio = float(ours[-1] / ours[0])
        ratio_paper = float(theirs[-1] / theirs[0])
        z_ratio = (ratio - ratio_paper) / tol["ratio"]
        rho = rank_correlation(ours, lam["paper"].to_numpy())
        rho_x = rank_correlation(xf["ours"].to_numpy(), xf["paper"].to_numpy())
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
           "worst": worst, "meets": bool(meets), "ratio_paper": ratio_paper,
           "ratio_tolerance": float(tol["ratio"]), "spearman_limit": float(tol["spearman"])}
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
    runs = [{**form.fixed, **v, **d["overrides"]} for v in values_list for d in designs]
    df = simulate_batch(runs, threads=threads, model=None, with_inputs=False) if runs else pd.DataFrame()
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




# what meeting each group asks (the identification issue's targets)
GROUP_LIMITS = {"b_statements": 47, "b_designs": 11, "c_spearman": 0.6, "d_hz": 2.0}


def statements_summary(secondary: pd.DataFrame, limits=None) -> dict:
    """Group B of one parameter set: statements within tolerance, designs feasible.

    Returns ``n_met``, ``n``, ``designs_feasible`` (published designs meeting every one of
    their constraints strictly), ``n_designs``, ``worst``, ``meets`` and the counts meeting
    asks, ``need_statements`` and ``need_designs`` (the limits, capped at what there is).
    """
    lim = {**GROUP_LIMITS, **(limits or {})}
    z = secondary["z"].to_numpy(dtype=float)
    z = np.where(np.isfinite(z), z, 1.0e3)
    feas = secondary[secondary["kind"] == "feasible"]
    fz = feas["z"].to_numpy(dtype=float)
    by_design = feas.assign(z=np.where(np.isfinite(fz), fz, 1.0e3)).groupby("design")["z"].max()
    n_feasible = int((by_design <= 0.0).sum())
    n_met = int(np.sum(np.abs(z) <= 1.0))
    need_s = min(lim["b_statements"], len(z))
    need_d = min(lim["b_designs"], len(by_design))
    j = int(np.argmax(np.abs(z))) if len(z) else 0
    return {"n_met": n_met, "n": int(len(z)), "designs_feasible": n_feasible,
            "n_designs": int(len(by_design)),
            "worst": (f"{secondary['design'].iloc[j]} {secondary['quantity'].iloc[j]} "
                      f"{secondary['excess_pct'].iloc[j]:+.0f} %") if len(z) else "none",
            "meets": bool(len(z) and n_met >= need_s and n_feasible >= need_d),
            "need_statements": int(need_s), "need_designs": int(need_d)}


def table3_sample(ranges: dict, n: int, seed: int) -> pd.DataFrame:
    """A seeded Latin hypercube of ``n`` points over Table 3's ``ranges`` (no annealing: the
    reduced design of group C)."""
    names = list(ranges)
    lo = np.array([ranges[k][0] for k in names], dtype=float)
    hi = np.array([ranges[k][1] for k in names], dtype=float)
    U = latin_hypercube(n, len(names), seed)
    return pd.DataFrame(lo + U * (hi - lo), columns=names)


def table3_evidence(model: dict, ranges: dict | None = None, n: int = 120, seed: int = 3,
                    regression: str = "linear", criteria_settings=None, threads=None,
                    reference: Reference = PAPER, limits=None, samples=None) -> dict:
    """Group C of a parameter set: Table 3 from a Latin hypercube on it.

    Parameters
    ----------
    model : dict
        The candidate model (overrides over the package base).
    ranges : dict, optional
        Table 3's ranges (default :data:`gearwalk.definitions.paper.TABLE3_RANGES`).
    n, seed : int
        The design's size and seed (ignored with ``samples``).
    regression : {'linear', 'quadratic', 'auto'}
        The response surface of :func:`gearwalk.analysis.sensitivity.contributions`.
    samples : DataFrame, optional
        A given design (e.g. the DOE's) instead of a reduced one.

    Returns
    -------
    dict
        ``spearman`` per response column against the reference's, ``gains_lambda`` (the
        gains' summed share of ``lambda_max`` [%]), ``table`` (ours, percent), ``n``,
        ``min_spearman``, ``meets`` (every column's Spearman at least ``c_spearman``); empty
        ``spearman`` when the reference has no Table 3.
    """
    from ..analysis.sensitivity import contributions
    from ..definitions.paper import TABLE3_RANGES, TABLE3_RESPONSES

    lim = {**GROUP_LIMITS, **(limits or {})}
    ranges = {k: tuple(v) for k, v in (ranges or TABLE3_RANGES).items()}
    X = samples[list(ranges)] if samples is not None else table3_sample(ranges, n, seed)
    runs = X.to_dict("records")
    df = simulate_batch(runs, base=model, settings=criteria_settings, threads=threads,
                        model=None, with_inputs=False)
    df = pd.concat([X.reset_index(drop=True), df], axis=1)
    res = contributions(df, ranges, outputs=TABLE3_RESPONSES, model=regression, bootstrap=0,
                        n_samples=len(df))
    ours = res.table
    out = {"n": int(len(df)), "n_used": int(res.n_used), "table": ours.round(3).to_dict(),
           "gains_lambda": float(ours.loc[[k for k in ("K_p", "K_I", "K_D") if k in ours.index],
                                          "lambda_max"].sum()),
           "spearman": {}, "min_spearman": float("nan"), "meets": False,
           "limit": float(lim["c_spearman"])}
    if reference.table3:
        theirs = reference.table3_frame()
        common = [k for k in theirs.index if k in ours.index]
        rho = {c: rank_correlation(ours.loc[common, c], theirs.loc[common, c])
               for c in TABLE3_RESPONSES}
        rho = {c: (v if np.isfinite(v) else -1.0) for c, v in rho.items()}
        out["spearman"] = rho
        out["min_spearman"] = float(min(rho.values()))
        out["meets"] = bool(out["min_spearman"] >= lim["c_spearman"])
    return out


def _spectrum(t: np.ndarray, x: np.ndarray, t0: float, t1: float):
    """Amplitude spectrum of ``x`` in ``[t0, t1)`` (mean removed, Hann window), 2-40 Hz."""
    keep = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    seg = x[keep] - np.mean(x[keep])
    dt = float(t[1] - t[0])
    A = np.abs(np.fft.rfft(seg * np.hanning(len(seg)))) * 2.0 / max(np.sum(np.hanning(len(seg))), 1)
    f = np.fft.rfftfreq(len(seg), dt)
    band = (f >= 2.0) & (f <= 40.0)
    return f[band], A[band]


def fig6_evidence(series: pd.DataFrame, reference: Reference = PAPER, limits=None) -> dict:
    """Group D of a parameter set: the baseline's frequencies against Fig. 6.

    Parameters
    ----------
    series : DataFrame
        The baseline's series (``t``, ``M_b``, ``lambda``).

    Returns
    -------
    dict
        Per window ``torque_hz`` and ``gear_walk_hz`` (the dominant frequencies, 2-40 Hz),
        ``gear_walk_mean_hz`` (amplitude-weighted mean below 15 Hz); ``checks`` (each
        statement: met or not, with the numbers) and ``meets`` (all of them); empty checks
        when the reference is not the paper (Fig. 6 is the paper's).
    """
    from ..definitions.paper import FIG6

    lim = {**GROUP_LIMITS, **(limits or {})}
    t = series["t"].to_numpy()
    out = {"windows": [], "checks": [], "meets": False, "limit_hz": float(lim["d_hz"])}
    if not reference.is_paper:
        return out
    ended = []
    for (t0, t1), torque_ref, lam_ref in zip(FIG6["windows"], FIG6["torque"],
                                             FIG6["gear_walk"]):
        if t[-1] < t1:
            ended.append(f"{t0}-{t1} s")
            out["windows"].append({"window": f"{t0}-{t1} s", "ended": True})
            continue
        fM, AM = _spectrum(t, series["M_b"].to_numpy(), t0, t1)
        fL, AL = _spectrum(t, series["lambda"].to_numpy(), t0, t1)
        low = fL <= 15.0
        w = {"window": f"{t0}-{t1} s", "torque_hz": float(fM[np.argmax(AM)]),
             "gear_walk_hz": float(fL[np.argmax(AL)]),
             "gear_walk_mean_hz": float(np.sum(fL[low] * AL[low]) / max(np.sum(AL[low]), 1e-300)),
             "torque_ref_hz": list(torque_ref), "gear_walk_ref_hz": list(lam_ref)}
        out["windows"].append(w)
        for what, key, refs in (("brake torque", "torque_hz", torque_ref),
                                ("gear walk", "gear_walk_hz", lam_ref[:1])):
            miss = min(abs(w[key] - r) for r in refs)
            out["checks"].append({"statement": f"{what} dominant frequency in {t0}-{t1} s "
                                  f"within {lim['d_hz']:g} Hz of "
                                  + " or ".join(f"{r:g}" for r in refs) + " Hz",
                                  "ours": w[key], "miss_hz": float(miss),
                                  "met": bool(miss <= lim["d_hz"])})
    full = [w for w in out["windows"] if not w.get("ended")]
    if len(full) == 2 and FIG6["falling"]:
        a, b = full[0]["gear_walk_mean_hz"], full[1]["gear_walk_mean_hz"]
        out["checks"].append({"statement": "gear-walk frequency falls with time (mean below "
                              "15 Hz, 1.5-2.5 s against 8-9 s)", "ours": b - a,
                              "miss_hz": float(max(b - a, 0.0)), "met": bool(b < a)})
    if ended:
        out["checks"].append({"statement": "the baseline runs through 9 s", "ours": float(t[-1]),
                              "miss_hz": float("nan"), "met": False})
    out["meets"] = bool(out["checks"]) and all(c["met"] for c in out["checks"])
    return out


def groups_met(groups: dict) -> list:
    """The names of the groups (``A`` ... ``D``) a parameter set meets."""
    return [g for g in ("A", "B", "C", "D") if groups.get(g, {}).get("meets")]


def evaluate_groups(model: dict, tolerances=None, table3: dict | None = None,
                    criteria_settings=None, threads=None, reference: Reference = PAPER,
                    limits=None) -> dict:
    """All four groups of evidence for one parameter set.

    Parameters
    ----------
    model : dict
        The parameter set (overrides over the package base).
    table3 : dict, optional
        Keyword arguments of :func:`table3_evidence` (``ranges``, ``n``, ``seed``,
        ``regression``).

    Returns
    -------
    dict
        ``A`` (:func:`score`), ``B`` (:func:`statements_summary`), ``C``
        (:func:`table3_evidence`; empty when the reference has no Table 3), ``D``
        (:func:`fig6_evidence`; empty unless the reference is the paper), ``met`` (the groups
        met), and ``residuals``, ``secondary`` (the A and B tables).
    """
    from ..simulation import simulate

    scores, tables, secs = evaluate_values(fixed_form("model", model), [{}],
                                           tolerances, threads=threads, reference=reference)
    # a group the reference holds nothing of is not compared (empty): C needs its Table 3,
    # D is the paper's Fig. 6 (of the paper's aircraft)
    groups = {"A": scores[0], "B": statements_summary(secs[0], limits),
              "C": table3_evidence(model, criteria_settings=criteria_settings,
                                   threads=threads, reference=reference, limits=limits,
                                   **(table3 or {})) if reference.table3 else {},
              "D": fig6_evidence(simulate(model, model=None).to_frame(), reference, limits)
              if reference.is_paper else {}}
    groups["met"] = groups_met(groups)
    groups["residuals"] = tables[0]
    groups["secondary"] = secs[0]
    return groups

