"""The study's figures, regenerated from the (Parquet) results: the sensitivity bars,
Figs. 8-10 and 12, the robustness heat map, the identification's, the GSA's, the robust and
the uncertain stage's figures.

Every function takes the tables as read from the results and returns its ``Figure``; given
a ``path`` it writes it there (a PNG at 200 dpi with an SVG beside it,
:func:`gearwalk.runplots.save_figure`) and closes it. A function that draws one axes takes
``ax=`` (an axes of your own figure to draw on). No backend is chosen on import. Labels use
the paper's symbols.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..runplots import pretty as _pretty
from ..runplots import save_figure


def pareto_of_effects(res, path=None, confidence: float = 0.95, reference=None):
    """Pareto-of-effects bars per response (ours with bootstrap CIs, the reference's as
    dots where it has a Table 3).

    Parameters
    ----------
    res : SensitivityResult
        From :func:`gearwalk.analysis.sensitivity.contributions`.
    path : path-like, optional
        Where to write it (none: the figure is returned open).
    confidence : float
        Of the intervals drawn.
    reference : Reference, optional
        Whose Table 3 is drawn beside (default the paper's; none without its ``table3``).
    """
    from ..definitions.paper import PAPER

    reference = reference or PAPER
    paper = reference.table3_frame() if reference.table3 else pd.DataFrame()
    cols = list(res.table.columns)
    fig, axes = plt.subplots(2, 3, figsize=(14, 8))
    for ax, col in zip(axes.flat, cols):
        order = res.table[col].sort_values(ascending=True)
        y = np.arange(len(order))
        lo = (order - res.ci_low.loc[order.index, col]).clip(lower=0)
        hi = (res.ci_high.loc[order.index, col] - order).clip(lower=0)
        ax.barh(y, order.values, xerr=[lo.values, hi.values], color="tab:blue", alpha=0.8,
                label=f"this model ({100 * confidence:g} % CI)" if col == cols[0] else None)
        if col in paper.columns:
            pv = paper.reindex(order.index)[col]
            ax.plot(pv.values, y, "o", color="tab:red",
                    label=reference.name if col == cols[0] else None)
        ax.set_yticks(y, order.index)
        ax.set_xlabel("contribution [%]")
        fit = res.fits.set_index("response")
        extra = (f" ({fit.loc[col, 'model']}, R2 {fit.loc[col, 'r2']:.2f})"
                 if col in fit.index else "")
        ax.set_title(f"{col}{extra}", fontsize=10)
        ax.grid(alpha=0.3, axis="x")
    fig.legend(loc="lower center", ncol=2)
    fig.suptitle(f"Pareto of effects (Table 3); {res.n_used} samples used, "
                 f"{res.n_left_out} left out")
    fig.tight_layout(rect=(0, 0.04, 1, 0.96))
    return _finish(fig, path)


def _panels(frames: dict, cols, titles, path, suptitle, ncols=2):
    n = len(cols)
    nrows = int(np.ceil(n / ncols))
    fig, ax = plt.subplots(nrows, ncols, figsize=(5.5 * ncols, 3.4 * nrows), sharex=True,
                           squeeze=False)
    for a, col, title in zip(ax.flat, cols, titles):
        for label, df in frames.items():
            a.plot(df["t"], df[col], lw=0.8, label=label)
        a.set_title(title, fontsize=10)
        a.grid(alpha=0.3)
    for a in ax.flat[n:]:
        a.set_visible(False)
    for a in ax[-1]:
        a.set_xlabel("t [s]")
    ax.flat[0].legend(fontsize=8)
    fig.suptitle(suptitle)
    fig.tight_layout()
    return _finish(fig, path)


def fig8(series, path=None):
    """Fig. 8 as the paper's three panels: (a) slip with the target, (b) gear walk, (c) torque.

    ``series`` has a ``design`` column (``baseline`` and the case names).
    """
    frames = {d: g for d, g in series.groupby("design", sort=False)}
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.6), sharex=True)
    for k, (label, df) in enumerate(frames.items()):
        color = f"C{k}"
        ax[0].plot(df["t"], df["sigma"], lw=0.8, color=color, label=label)
        ax[0].plot(df["t"], df["sigma_ref"], "--", lw=1.0, color=color, alpha=0.8)
        ax[1].plot(df["t"], df["lambda"], lw=0.8, color=color, label=label)
        ax[2].plot(df["t"], df["M_b"], lw=0.8, color=color, label=label)
    ax[0].plot([], [], "k--", lw=1.0, label=r"targets $\sigma_{ref}$ (dashed)")
    ax[0].set_ylim(-0.05, 1.02)
    for a, title in zip(ax, [r"(a) slip rate $\sigma$ [-]", r"(b) gear-walk angle $\lambda$ [rad]",
                             "(c) braking torque $M_b$ [N m]"]):
        a.set_title(title, fontsize=10)
        a.set_xlabel("t [s]")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.suptitle("Fig. 8: single-objective optima against the baseline (this model)")
    fig.tight_layout()
    return _finish(fig, path)


def fig9(series, path=None, design="feedforward"):
    """Fig. 9: one design on each runway (``runway`` column)."""
    frames = {rw: g for rw, g in series.groupby("runway", sort=False)}
    return _panels(frames, ["x_f", "sigma", "lambda", "M_b"],
            ["(a) taxiing distance $x_f$ [m]", r"(b) slip $\sigma$ [-]",
             r"(c) gear walk $\lambda$ [rad]", "(d) brake torque $M_b$ [N m]"], path,
            f"Fig. 9: runway surfaces, {design} design")


def fig10(series, path=None, design="feedforward"):
    """Fig. 10: one design at each sink speed (``sink_speed`` column)."""
    frames = {f"{v:g} m/s": g for v, g in series.groupby("sink_speed", sort=False)}
    return _panels(frames, ["lambda", "s", "sigma", "M_b"],
            [r"(a) gear walk $\lambda$ [rad]", "(b) shock-absorber stroke $s$ [m]",
             r"(c) slip $\sigma$ [-]", "(d) brake torque $M_b$ [N m]"], path,
            f"Fig. 10: sink speeds, {design} design")


def fig12(front, optima: dict, baseline: dict, path=None, reference=None, ax=None):
    """Fig. 12 on one set of axes: our front and optima, the reference's Table 7 and
    baseline.

    Parameters
    ----------
    front : DataFrame
        The NSGA-II front (``x_f``, ``lambda_max``).
    optima : dict
        ``{case: OptimisationResult}``.
    baseline : dict
        The baseline's criteria.
    path : path-like, optional
        Where to write it.
    reference : Reference, optional
        Whose Table 7 and baseline are drawn (default the paper's).
    ax : matplotlib axes, optional
        Draw on this axes (of a figure of your own).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..definitions.paper import PAPER

    reference = reference or PAPER
    fig, a = _axes(ax, (8.5, 5.6))
    f = front.sort_values("x_f")
    a.plot(f["x_f"], f["lambda_max"], "o-", ms=4, lw=1, label=f"this model: NSGA-II front ({len(f)})")
    a.plot(baseline["x_f"], baseline["lambda_max"], "*", color="C0", ms=15, mec="k",
           label="this model: baseline")
    for (case, opt), m in zip(optima.items(), ["s", "^", "D", "v", "P", "X"]):
        a.plot(opt.criteria["x_f"], opt.criteria["lambda_max"], m, color="C2", ms=8, mec="k",
               label=f"this model: {case} optimum")
    if reference.table7:
        t7 = np.array(reference.table7, dtype=float)
        a.plot(t7[:, 5], t7[:, 4], "o-", color="C3", ms=6, lw=1.5,
               label=f"{reference.name}: Table 7 ({len(t7)})")
    if "x_f" in reference.table2:
        a.plot(reference.table2["x_f"]["model"], reference.table2["lambda_max"]["model"], "*",
               color="C3", ms=15, mec="k", label=f"{reference.name}: baseline")
    a.set_xlabel("taxiing distance $x_f$ [m]")
    a.set_ylabel(r"peak gear-walk angle $\lambda_{max}$ [rad]")
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    a.set_title("Fig. 12: Pareto front of $\\lambda_{max}$ against $x_f$, ours and the paper's",
                fontsize=11)
    if ax is None:
        fig.tight_layout()
    return _finish(fig, path)


def hypervolume_plot(hv, path=None, ax=None):
    """Hypervolume of the feasible front per generation (``generation``, ``hypervolume``
    columns); on ``ax`` when given. Returns the figure."""
    fig, ax = _axes(ax, (6, 3.5))
    ax.plot(hv["generation"], hv["hypervolume"])
    ax.set_xlabel("generation")
    ax.set_ylabel("hypervolume of the feasible front\n(objectives / baseline, reference point 1.2, 1.2)")
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def heatmap(tables, path=None):
    """Heat maps of lambda_max and x_f over designs x (runway, sink speed), coloured relative
    to the baseline in the same condition (:func:`gearwalk.analysis.robustness.heatmap_table`
    shapes the grid into ``tables``); each cell's text dark or light against its colour.
    Returns the figure."""
    lam, xf, st = tables["lambda_max"], tables["x_f"], tables["status"]
    fig, ax = plt.subplots(1, 2, figsize=(3.0 + 2.0 * lam.shape[1], 2.0 + 0.6 * len(lam)))
    cmap = plt.get_cmap("RdBu_r")
    for a, tab, title, fmt in [(ax[0], lam, r"$\lambda_{max}$ [rad]", "{:.4f}"),
                               (ax[1], xf, "$x_f$ [m]", "{:.0f}")]:
        rel = tab / tab.loc["baseline"] if "baseline" in tab.index else tab / tab.mean()
        m = a.imshow(rel.to_numpy(dtype=float), aspect="auto", cmap=cmap, vmin=0.6, vmax=1.4)
        a.set_xticks(range(tab.shape[1]), tab.columns, rotation=35, ha="right", fontsize=9)
        a.set_yticks(range(tab.shape[0]), tab.index, fontsize=9)
        for i in range(tab.shape[0]):
            for j in range(tab.shape[1]):
                txt = fmt.format(tab.iat[i, j]) + f"\n{100 * (rel.iat[i, j] - 1):+.0f} %"
                if st.iat[i, j] != "ok":
                    txt += f"\n{st.iat[i, j]}"
                r, g, b, _ = cmap(m.norm(rel.iat[i, j])) if np.isfinite(rel.iat[i, j]) else (
                    1, 1, 1, 1)
                dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5  # the cell's luminance
                a.text(j, i, txt, ha="center", va="center", fontsize=8,
                       color="white" if dark else "black")
        a.set_title(f"{title}: value and change against the baseline", fontsize=10)
        fig.colorbar(m, ax=a, label="ratio to the baseline (same runway and sink speed)")
    fig.suptitle("Robustness grid: designs x runway and sink speed")
    fig.tight_layout()
    return _finish(fig, path)


def table7_trend(residuals, study=None, path=None, reference=None):
    """Fig. "Table 7 trend": lambda_max and x_f of the nine Table 7 designs against b.

    Parameters
    ----------
    residuals : DataFrame
        The identification's residuals in long form (``form design quantity paper
        ours``); each form's best fit is drawn, the paper's values in black.
    study : DataFrame, optional
        The study model's residuals (drawn thick).
    path : path-like, optional
        Where to write it (none: the figure is returned open).
    """
    from ..definitions.paper import PAPER
    from ..identification import published_designs

    reference = reference or PAPER
    t7 = [d for d in published_designs(reference) if d["table"] == 7]  # by decreasing b
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
    if len(t7) < 2:
        for a in ax:
            a.text(0.5, 0.5, f"{reference.name} has no Table 7 designs", ha="center",
                   transform=a.transAxes)
            a.set_axis_off()
        return _finish(fig, path)
    b = np.array([d["overrides"]["b"] for d in t7])
    names = [d["name"] for d in t7]
    for a, q, lab in [(ax[0], "lambda_max", r"$\lambda_{max}$ [rad]"), (ax[1], "x_f", r"$x_f$ [m]")]:
        paper = [d["targets"][q] for d in t7]
        a.plot(b, paper, "ko-", lw=2, ms=6, label=f"{reference.name}, Table 7", zorder=5)
        frames = [(f, g) for f, g in residuals.groupby("form", sort=False)]
        if study is not None:
            frames.append(("study model", study))
        for f, g in frames:
            g = g[(g["quantity"] == q) & g["design"].isin(names)].set_index("design").loc[names]
            style = dict(lw=2.5, marker="s") if f == "study model" else dict(lw=1.0, marker=".")
            a.plot(b, g["ours"].to_numpy(dtype=float), label=f, **style)
        a.set_xscale("log")
        a.set_xticks(b, [f"{v:g}" for v in b], fontsize=8)
        a.minorticks_off()
        a.set_xlabel("feedforward pole b [rad/s] (Eq. 20)")
        a.set_ylabel(lab)
        a.grid(alpha=0.3, which="both")
    ax[0].legend(fontsize=7)
    ax[0].set_title("(a) peak gear-walk angle of the Table 7 designs", fontsize=10)
    ax[1].set_title("(b) taxiing distance of the Table 7 designs", fontsize=10)
    fig.suptitle("Table 7 trend: the paper's Pareto designs on each identified form")
    fig.tight_layout()
    return _finish(fig, path)


def gsa_figure(indices, contributions, path=None):
    """The GSA indices beside the regression contributions, one panel per response.

    Each method's indices are shown as shares of their sum per response (so the
    regression's percentages, Sobol' S1/ST, delta and RBD-FAST sit on one scale).
    """
    methods = ["regression", "sobol_S1", "sobol_ST", "delta", "rbd_fast_S1"]
    labels = {"regression": "regression share", "sobol_S1": "Sobol' $S_1$",
              "sobol_ST": "Sobol' $S_T$", "delta": r"$\delta$ (Borgonovo)",
              "rbd_fast_S1": "RBD-FAST $S_1$"}
    outs = list(dict.fromkeys(indices["response"]))
    params = list(contributions.index)
    fig, axes = plt.subplots(1, len(outs), figsize=(3.4 * len(outs), 4.8), sharey=True)
    axes = np.atleast_1d(axes)
    y = np.arange(len(params))
    h = 0.8 / len(methods)
    for ax, out in zip(axes, outs):
        for k, m in enumerate(methods):
            if m == "regression":
                v = contributions[out].reindex(params).to_numpy(dtype=float)
            else:
                g = indices[(indices["response"] == out) & (indices["method"] == m)]
                v = g.set_index("parameter")["index"].reindex(params).clip(lower=0).to_numpy()
            tot = np.nansum(v)
            ax.barh(y + (k - len(methods) / 2 + 0.5) * h, v / tot if tot > 0 else v, h,
                    label=labels[m])
        ax.set_title(_pretty(out), fontsize=10)
        ax.set_xlabel("share of the response's total")
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(y, [_pretty(p) for p in params])
    axes[0].invert_yaxis()
    fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=len(methods),
               fontsize=8)
    fig.suptitle("Global sensitivity (SALib) beside the regression contributions")
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    return _finish(fig, path)


def robust_figure(front, nominal, picks, conditions, nominal_condition, path=None):
    """The robust front beside the nominal front on all conditions, and the picks.

    (a) worst-case lambda_max over every runway and sink speed against x_f on the
    nominal condition: the robust front, and the nominal (dry-only) front evaluated on
    all conditions; (b) lambda_max and (c) x_f of the baseline, the nominal pick and
    the robust pick on every condition.
    """
    from ..analysis.robust import condition_name

    nom = condition_name(*nominal_condition)
    fig, ax = plt.subplots(1, 3, figsize=(17, 5))
    a = ax[0]
    if len(front):
        f = front.sort_values("x_f_nominal")
        a.plot(f["x_f_nominal"], f["worst_lambda_max"], "o-", ms=4,
               label=f"robust front ({len(f)})")
    if len(nominal):
        n = nominal.sort_values(f"x_f@{nom}")
        a.plot(n[f"x_f@{nom}"], n["worst_lambda_max"], "s", ms=4, alpha=0.7,
               label=f"nominal front ({len(n)}) on all conditions")
    for d, m in (("baseline", "*"), ("nominal pick", "D"), ("robust pick", "P")):
        g = picks[picks["design"] == d]
        if len(g):
            a.plot(g.loc[g["condition"] == nom, "x_f"], [g["lambda_max"].max()], m, ms=12,
                   mec="k", label=d)
    a.set_xlabel(f"$x_f$ on the nominal condition ({nom}) [m]")
    a.set_ylabel(r"worst-case $\lambda_{max}$ over all conditions [rad]")
    a.set_title("(a) robust and nominal fronts, worst case", fontsize=10)
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    names = [condition_name(*c) for c in conditions]
    x = np.arange(len(names))
    designs = list(dict.fromkeys(picks["design"]))
    w = 0.8 / max(len(designs), 1)
    base = picks[picks["design"] == "baseline"].set_index("condition")
    for k, d in enumerate(designs):
        g = picks[picks["design"] == d].set_index("condition").reindex(names)
        ax[1].bar(x + (k - len(designs) / 2 + 0.5) * w, g["lambda_max"], w, label=d)
        if len(base):
            rel = 100 * (g["x_f"] / base["x_f"].reindex(names) - 1)
            ax[2].bar(x + (k - len(designs) / 2 + 0.5) * w, rel, w, label=d)
    ax[1].set_ylabel(r"$\lambda_{max}$ [rad]")
    ax[1].set_title(r"(b) $\lambda_{max}$ on every condition", fontsize=10)
    ax[2].set_ylabel("$x_f$ against the baseline on the same condition [%]")
    ax[2].set_title("(c) taxiing distance on every condition", fontsize=10)
    ax[2].axhline(0, color="k", lw=0.8)
    for a in ax[1:]:
        a.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
        a.grid(alpha=0.3, axis="y")
        a.legend(fontsize=8)
    fig.suptitle("Robust design across runways and sink speeds (runway/sink speed [m/s])")
    fig.tight_layout()
    return _finish(fig, path)


def tradeoff_figure(table, path=None, form: str = "", c_limit: float = 0.6):
    """Fig. "A-C trade-off": the targets' fit (group A) against Table 3 (group C).

    Parameters
    ----------
    table : DataFrame
        :func:`gearwalk.identification.tradeoff`'s rows (one per Table 3 weight).
    path : path-like, optional
        Where to write it (none: the figure is returned open).
    """
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    a = ax[0]
    t = table.sort_values("J_A")
    a.plot(t["J_A"], t["gains_lambda"], "-", color="C0", lw=1)
    met = t["meets_A"].astype(bool)
    a.plot(t.loc[met, "J_A"], t.loc[met, "gains_lambda"], "o", color="C0",
           label="group A met")
    a.plot(t.loc[~met, "J_A"], t.loc[~met, "gains_lambda"], "o", mfc="white", color="C0",
           label="group A missed")
    for k, (_, r) in enumerate(t.iterrows()):
        a.annotate(f"{r['value']:.4g}", (r["J_A"], r["gains_lambda"]), fontsize=7,
                   xytext=(5, 6 if k % 2 else -10), textcoords="offset points")
    a.axhline(32.4, color="k", ls="--", lw=0.8, label="the paper's 32.4 % (Table 3)")
    a.axvline(1.0, color="grey", ls=":", lw=0.8, label="J_A = 1 (about the tolerance)")
    a.set_xscale("log")
    a.set_xlabel("J_A: mean (error / tolerance)^2 of the 28 targets")
    a.set_ylabel(r"gains' share of $\lambda_{max}$ [%] (K_p + K_I + K_D)")
    if len(t):
        from ..definitions.parameters import PARAMETERS

        par = t["parameter"].iloc[0]
        a.set_title(f"labels: {par} [{PARAMETERS[par].unit}]", fontsize=8)
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    b = ax[1]
    cols = [c for c in table.columns if c.startswith("spearman_")]
    for c in cols:
        b.plot(table["J_A"], table[c], "o-", label=c.replace("spearman_", ""))
    b.axhline(c_limit, color="k", ls="--", lw=0.8, label=f"group C asks {c_limit:g}")
    b.set_xscale("log")
    b.set_xlabel("J_A")
    b.set_ylabel("Spearman against Table 3's column")
    b.legend(fontsize=7, ncol=2)
    b.grid(alpha=0.3)
    par = table["parameter"].iloc[0] if len(table) else ""
    fig.suptitle(f"The 28 targets against Table 3: form {form} with {par} fixed at each value "
                 "and the rest refitted to the targets", fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


def uncertain_figure(long, price, front, path=None):
    """Fig. "design under uncertainty": each pick on every admissible calibration.

    (a) ``lambda_max`` per member: the worst over the conditions (markers) and the range
    over them (bars); (b) ``x_f`` on the nominal condition per member; (c) the worst case
    against the nominal price, one point per design, with the uncertainty NSGA-II's front.
    """
    designs = list(dict.fromkeys(long["design"]))
    members = list(dict.fromkeys(long["member"]))
    nominal = long["condition"].iloc[0]
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    x = np.arange(len(members))
    w = 0.8 / max(len(designs), 1)
    for j, d in enumerate(designs):
        g = long[long["design"] == d].groupby("member", sort=False)["lambda_max"]
        hi, lo = g.max().reindex(members), g.min().reindex(members)
        ax[0].bar(x + j * w, hi - lo, bottom=lo, width=w, alpha=0.35, color=f"C{j}")
        ax[0].plot(x + j * w, hi, "o", color=f"C{j}", label=d)
        n = long[(long["design"] == d) & (long["condition"] == nominal)].set_index("member")
        ax[1].plot(x, n["x_f"].reindex(members), "o-", color=f"C{j}", label=d)
    for a in ax[:2]:
        a.set_xticks(x + 0.4 - w / 2 if a is ax[0] else x)
        a.set_xticklabels(members, rotation=35, ha="right", fontsize=8)
        a.grid(alpha=0.3)
    ax[0].set_ylabel(r"$\lambda_{max}$ [rad]: worst over the conditions (bar: their range)")
    ax[0].set_title("(a) gear walk on each admissible calibration", fontsize=10)
    ax[1].set_ylabel(f"$x_f$ [m] on the nominal condition ({nominal})")
    ax[1].set_title("(b) braking distance on each calibration", fontsize=10)
    a = ax[2]
    if len(front):
        a.plot(front["worst_x_f_nominal"], front["worst_lambda_max"], ".", color="grey",
               label="uncertainty NSGA-II front")
    for j, (_, r) in enumerate(price.iterrows()):
        a.plot(r["worst_x_f_nominal"], r["worst_lambda_max"], "s", color=f"C{j}",
               label=r["design"])
    a.set_xlabel("worst $x_f$ over the calibrations, nominal condition [m]")
    a.set_ylabel(r"worst $\lambda_{max}$ over calibrations and conditions [rad]")
    a.set_title("(c) worst cases", fontsize=10)
    a.grid(alpha=0.3)
    handles, labels = a.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8,
               frameon=False)
    fig.suptitle("Design under model uncertainty: the picks on every admissible calibration")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return _finish(fig, path)


def _finish(fig, path):
    """Write and close ``fig`` when a ``path`` is given; return it either way."""
    return save_figure(fig, path) if path is not None else fig


def _axes(ax, figsize):
    """``(figure, axes)``: the axes given, or a new figure's one."""
    if ax is not None:
        return ax.figure, ax
    return plt.subplots(figsize=figsize)
