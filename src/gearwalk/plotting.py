"""Figures of the paper, regenerated from the (Parquet) results.

Every function takes DataFrames as read from the results and writes one PNG
(200 dpi) and, beside it, the same figure as SVG (same name, ``.svg``).
Labels use the paper's symbols.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .performance import stft_amplitude  # noqa: E402

# the paper's symbols for labels (mathtext)
PRETTY = {"x_f": "$x_f$", "lambda_max": r"$\lambda_{max}$", "A_lambda": r"$A_\lambda$",
          "A_lambda_hf": r"$A_{\lambda}(\geq 10$ Hz$)$", "A_Mb_hf": r"$A_{Mb}(\geq 10$ Hz$)$",
          "k_lambda": r"$k_\lambda$", "c_lambda": r"$c_\lambda$", "k_tx": "$k_{tx}$",
          "c_tx": "$c_{tx}$", "P_0": "$P_0$", "P_x": "$P_x$", "K_p": "$K_p$", "K_I": "$K_I$",
          "K_D": "$K_D$", "b": "$b$", "sigma": r"$\sigma$", "lambda": r"$\lambda$",
          "M_b": "$M_b$", "sigma_max": r"$\sigma_{max}$", "A_lambda_max": r"$A_{\lambda max}$",
          "A_Mb_max": r"$A_{Mb\,max}$"}


def _pretty(name: str) -> str:
    return PRETTY.get(name, name)


DPI = 200


def legend_cover(fig) -> float:
    """The largest share of one axes' plotted points that a legend covers (0: none hidden).

    Every legend (of an axes or of the figure) is laid out as drawn; the points are the
    vertices of the visible lines and the offsets of the scatter collections of every axes
    the legend overlaps, in display coordinates, inside that axes. ``_save`` writes the value
    into each PNG (text chunk ``legend_cover``), and the tests hold every figure of the study
    to a small share.
    """
    fig.draw_without_rendering()  # the layout, without rasterising
    renderer = fig.canvas.get_renderer()
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None]
    legends += list(fig.legends)
    worst = 0.0
    for leg in legends:
        if not leg.get_visible():
            continue
        box = leg.get_window_extent(renderer)
        for a in fig.axes:
            if not a.get_visible() or not a.bbox.overlaps(box):
                continue
            pts = [a.transData.transform(np.asarray(ln.get_xydata(), dtype=float))
                   for ln in a.get_lines() if ln.get_visible() and len(ln.get_xydata())]
            for c in a.collections:
                off = np.asarray(c.get_offsets(), dtype=float)
                if c.get_visible() and off.ndim == 2 and len(off):
                    pts.append(c.get_offset_transform().transform(off))
            if not pts:
                continue
            P = np.vstack(pts)
            P = P[np.all(np.isfinite(P), axis=1)]
            ab = a.bbox
            P = P[(P[:, 0] >= ab.x0) & (P[:, 0] <= ab.x1) & (P[:, 1] >= ab.y0)
                  & (P[:, 1] <= ab.y1)]
            if len(P):
                under = ((P[:, 0] >= box.x0) & (P[:, 0] <= box.x1) & (P[:, 1] >= box.y0)
                         & (P[:, 1] <= box.y1))
                worst = max(worst, float(under.mean()))
    return worst


def _save(fig, path):
    """Write ``path`` (its suffix's format) and, for a PNG, the SVG beside it."""
    from .io import atomic_path

    path = Path(path)
    try:
        if path.suffix.lower() in ("", ".png"):
            meta = {"legend_cover": f"{legend_cover(fig):.4f}"}  # lays the figure out
        else:
            meta = None
            fig.draw_without_rendering()
        box = fig.get_tightbbox(fig.canvas.get_renderer()).padded(
            matplotlib.rcParams["savefig.pad_inches"])
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=DPI, bbox_inches=box, format=path.suffix[1:] or "png",
                        metadata=meta)
        if path.suffix.lower() == ".png":
            with atomic_path(path.with_suffix(".svg")) as tmp:
                fig.savefig(tmp, bbox_inches=box, format="svg")
    finally:
        plt.close(fig)


def fig4(series: dict, path, title="Fig. 4: baseline (this model)"):
    """Taxiing distance, slip, gear walk and brake torque of one or more runs.

    Parameters
    ----------
    series : dict
        ``{label: DataFrame}`` of simulation series (columns of
        :data:`gearwalk.simulation.COLUMNS`).
    path : path-like
        PNG to write.
    """
    fig, _ = _series_panels(list(series.items()), r"target $\sigma_{ref}$", legend=(0, 1))
    fig.suptitle(title)
    _save(fig, path)


def _series_panels(series: list, ref_label: str, legend: tuple):
    """Fig. 4's four panels (x_f, slip with the first run's target, lambda, M_b) for the
    ``(label, series)`` pairs given; the legend on panel ``legend``."""
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for label, df in series:
        ax[0, 0].plot(df["t"], df["x_f"], label=label)
        ax[0, 1].plot(df["t"], df["sigma"], lw=0.8, label=label)
        ax[1, 0].plot(df["t"], df["lambda"], lw=0.8, label=label)
        ax[1, 1].plot(df["t"], df["M_b"], lw=0.8, label=label)
    first = series[0][1]
    ax[0, 1].plot(first["t"], first["sigma_ref"], "k--", lw=0.8, label=ref_label)
    for a, lab in zip(ax.flat, ["(a) taxiing distance $x_f$ [m]", r"(b) slip $\sigma$ [-]",
                                r"(c) gear-walk angle $\lambda$ [rad]",
                                "(d) brake torque $M_b$ [N m]"]):
        a.set_title(lab, fontsize=10)
        a.grid(alpha=0.3)
    ax[0, 1].set_ylim(-0.1, 1.05)
    for a in ax[1]:
        a.set_xlabel("t [s]")
    ax[legend].legend(fontsize=8)
    return fig, ax


def plot_runs(results, labels=None, path=None, title=None):
    """Fig. 4's panels for one or more runs overlaid (``gearwalk.plot``).

    Parameters
    ----------
    results : sequence of SimulationResult (or DataFrames of their series)
    labels : sequence of str, optional
        One per run (default: the parameters in which each differs from the first).
    path : path-like, optional
        Where to write the figure (PNG with an SVG beside it, or any matplotlib format).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    frames = [r.to_frame() if hasattr(r, "to_frame") else r for r in results]
    if labels is None:
        params = [getattr(r, "params", {}) for r in results]
        labels = []
        for i, p in enumerate(params):
            diff = {k: v for k, v in p.items() if params and params[0].get(k) != v}
            labels.append(", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                    for k, v in list(diff.items())[:3]) or f"run {i + 1}")
    fig, _ = _series_panels(list(zip(labels, frames)), r"target $\sigma_{ref}$ (first run)",
                            legend=(0, 0))
    fig.suptitle(title or "gearwalk: " + " vs ".join(labels[:3]))
    fig.tight_layout()
    if path is not None:
        _save(fig, path)
    return fig


def _fft_window(df, col, t0, t1):
    seg = df[(df["t"] >= t0) & (df["t"] < t1)][col].to_numpy()
    seg = seg - seg.mean()
    amp = 2.0 * np.abs(np.fft.rfft(seg)) / max(seg.size, 1)
    fs = 1.0 / float(df["t"].iloc[1] - df["t"].iloc[0])
    return np.fft.rfftfreq(seg.size, 1.0 / fs), amp


def fig6(df, path, t_brake=1.0, settings=None):
    """STFT spectrograms of gear walk and brake torque, and two FFT windows.

    Parameters
    ----------
    df : DataFrame
        Baseline series.
    path : path-like
        PNG to write.
    t_brake : float
        Brake onset [s]; the STFT starts there, as the criteria do.
    settings : dict, optional
        ``window`` and ``overlap`` (default 512, 256).
    """
    s = {"window": 512, "overlap": 256, **(settings or {})}
    d = df[df["t"] >= t_brake - 1e-9]
    fs = 1.0 / float(df["t"].iloc[1] - df["t"].iloc[0])
    fig, ax = plt.subplots(2, 2, figsize=(12, 7.5))
    for a, col, lab, unit in [(ax[0, 0], "lambda", r"(a) gear walk $\lambda$", "rad"),
                              (ax[0, 1], "M_b", "(b) brake torque $M_b$", "N m")]:
        t, f, A = stft_amplitude(d[col].to_numpy(), fs, int(s["window"]), int(s["overlap"]),
                                 t0=float(d["t"].iloc[0]))
        keep = f <= 40.0
        if len(t) == 0:  # the braked run is shorter than one window: no STFT frame
            a.text(0.5, 0.5, f"braked run {d['t'].iloc[-1] - d['t'].iloc[0]:.2f} s: shorter "
                   f"than one {int(s['window'])}-sample window", ha="center", va="center",
                   transform=a.transAxes)
        else:
            m = a.pcolormesh(t, f[keep], A[:, keep].T, shading="nearest", cmap="viridis")
            fig.colorbar(m, ax=a, label=f"amplitude [{unit}]")
        a.set_title(f"{lab} STFT ({int(s['window'])} Hamming, {int(s['overlap'])} overlap, "
                    "mean removed)", fontsize=9)
        a.set_xlabel("t [s]")
        a.set_ylabel("f [Hz]")
    for a, (t0, t1) in zip(ax[1], [(1.5, 2.5), (8.0, 9.0)]):
        if d["t"].iloc[-1] < t1:
            a.set_title(f"FFT {t0}-{t1} s: run ended at {d['t'].iloc[-1]:.1f} s", fontsize=9)
            continue
        f, Am = _fft_window(df, "M_b", t0, t1)
        f, Al = _fft_window(df, "lambda", t0, t1)
        keep = (f >= 2.0) & (f <= 40.0)
        h1 = a.plot(f[keep], Am[keep], "k", label="brake torque $M_b$ [N m] (left axis)")
        a.set_ylabel("$M_b$ amplitude [N m]")
        a2 = a.twinx()
        h2 = a2.plot(f[keep], Al[keep], "r", label=r"gear walk $\lambda$ [rad] (right axis)")
        a2.set_ylabel(r"$\lambda$ amplitude [rad]", color="r")
        a.legend(handles=h1 + h2, fontsize=8, loc="upper right")
        a.set_title(f"({'c' if t0 < 5 else 'd'}) FFT {t0}-{t1} s", fontsize=9)
        a.set_xlabel("f [Hz]")
        a.grid(alpha=0.3)
    fig.suptitle("Fig. 6: amplitude-frequency content of the baseline (this model)")
    fig.tight_layout()
    _save(fig, path)


def pareto_of_effects(res, path, confidence: float = 0.95, reference=None):
    """Pareto-of-effects bars per response (ours with bootstrap CIs, the reference's as
    dots where it has a Table 3).

    Parameters
    ----------
    res : SensitivityResult
        From :func:`gearwalk.sensitivity.contributions`.
    path : path-like
        PNG to write.
    confidence : float
        Of the intervals drawn.
    reference : Reference, optional
        Whose Table 3 is drawn beside (default the paper's; none without its ``table3``).
    """
    from .paper import PAPER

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
    _save(fig, path)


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
    _save(fig, path)


def fig8(series, path):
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
    _save(fig, path)


def fig9(series, path, design="feedforward"):
    """Fig. 9: one design on each runway (``runway`` column)."""
    frames = {rw: g for rw, g in series.groupby("runway", sort=False)}
    _panels(frames, ["x_f", "sigma", "lambda", "M_b"],
            ["(a) taxiing distance $x_f$ [m]", r"(b) slip $\sigma$ [-]",
             r"(c) gear walk $\lambda$ [rad]", "(d) brake torque $M_b$ [N m]"], path,
            f"Fig. 9: runway surfaces, {design} design")


def fig10(series, path, design="feedforward"):
    """Fig. 10: one design at each sink speed (``sink_speed`` column)."""
    frames = {f"{v:g} m/s": g for v, g in series.groupby("sink_speed", sort=False)}
    _panels(frames, ["lambda", "s", "sigma", "M_b"],
            [r"(a) gear walk $\lambda$ [rad]", "(b) shock-absorber stroke $s$ [m]",
             r"(c) slip $\sigma$ [-]", "(d) brake torque $M_b$ [N m]"], path,
            f"Fig. 10: sink speeds, {design} design")


def fig12(front, optima: dict, baseline: dict, path, reference=None):
    """Fig. 12 on one set of axes: our front and optima, the paper's Table 7 and baseline."""
    from .paper import PAPER

    reference = reference or PAPER
    fig, a = plt.subplots(figsize=(8.5, 5.6))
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
    fig.tight_layout()
    _save(fig, path)


def hypervolume_plot(hv, path):
    """Hypervolume of the feasible front per generation."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(hv["generation"], hv["hypervolume"])
    ax.set_xlabel("generation")
    ax.set_ylabel("hypervolume of the feasible front\n(objectives / baseline, reference point 1.2, 1.2)")
    ax.grid(alpha=0.3)
    _save(fig, path)


def heatmap(grid, path):
    """Heat maps of lambda_max and x_f over designs x (runway, sink speed), coloured relative
    to the baseline in the same condition (each runway's own scale); returns the table."""
    g = grid.copy()
    g["condition"] = g["runway"] + " " + g["sink_speed"].map(lambda v: f"{v:g} m/s")
    lam = g.pivot_table(index="design", columns="condition", values="lambda_max", sort=False)
    xf = g.pivot_table(index="design", columns="condition", values="x_f", sort=False)
    st = g.pivot_table(index="design", columns="condition", values="status",
                       aggfunc=lambda s: ",".join(sorted(set(s))), sort=False)
    fig, ax = plt.subplots(1, 2, figsize=(3.0 + 2.0 * lam.shape[1], 2.0 + 0.6 * len(lam)))
    for a, tab, title, fmt in [(ax[0], lam, r"$\lambda_{max}$ [rad]", "{:.4f}"),
                               (ax[1], xf, "$x_f$ [m]", "{:.0f}")]:
        rel = tab / tab.loc["baseline"] if "baseline" in tab.index else tab / tab.mean()
        m = a.imshow(rel.to_numpy(dtype=float), aspect="auto", cmap="RdBu_r", vmin=0.6, vmax=1.4)
        a.set_xticks(range(tab.shape[1]), tab.columns, rotation=35, ha="right", fontsize=9)
        a.set_yticks(range(tab.shape[0]), tab.index, fontsize=9)
        for i in range(tab.shape[0]):
            for j in range(tab.shape[1]):
                txt = fmt.format(tab.iat[i, j]) + f"\n{100 * (rel.iat[i, j] - 1):+.0f} %"
                if st.iat[i, j] != "ok":
                    txt += f"\n{st.iat[i, j]}"
                a.text(j, i, txt, ha="center", va="center", fontsize=8)
        a.set_title(f"{title}: value and change against the baseline", fontsize=10)
        fig.colorbar(m, ax=a, label="ratio to the baseline (same runway and sink speed)")
    fig.suptitle("Robustness grid: designs x runway and sink speed")
    fig.tight_layout()
    _save(fig, path)
    out = pd.concat({"lambda_max": lam, "x_f": xf, "status": st}, axis=1)
    return out


def table7_trend(residuals, study=None, path=None, reference=None):
    """Fig. "Table 7 trend": lambda_max and x_f of the nine Table 7 designs against b.

    Parameters
    ----------
    residuals : DataFrame
        The identification's residuals in long form (``form design quantity paper
        ours``); each form's best fit is drawn, the paper's values in black.
    study : DataFrame, optional
        The study model's residuals (drawn thick).
    path : path-like
        PNG to write.
    """
    from .identification import published_designs
    from .paper import PAPER

    reference = reference or PAPER
    t7 = [d for d in published_designs(reference) if d["table"] == 7]  # by decreasing b
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
    if len(t7) < 2:
        for a in ax:
            a.text(0.5, 0.5, f"{reference.name} has no Table 7 designs", ha="center",
                   transform=a.transAxes)
            a.set_axis_off()
        _save(fig, path)
        return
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
    _save(fig, path)


def gsa_figure(indices, contributions, path):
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
    _save(fig, path)


def robust_figure(front, nominal, picks, conditions, nominal_condition, path):
    """The robust front beside the nominal front on all conditions, and the picks.

    (a) worst-case lambda_max over every runway and sink speed against x_f on the
    nominal condition: the robust front, and the nominal (dry-only) front evaluated on
    all conditions; (b) lambda_max and (c) x_f of the baseline, the nominal pick and
    the robust pick on every condition.
    """
    from .robust import condition_name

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
    _save(fig, path)


def tradeoff_figure(table, path, form: str = "", c_limit: float = 0.6):
    """Fig. "A-C trade-off": the targets' fit (group A) against Table 3 (group C).

    Parameters
    ----------
    table : DataFrame
        :func:`gearwalk.identification.tradeoff`'s rows (one per Table 3 weight).
    path : path-like
        PNG to write.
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
        from .parameters import PARAMETERS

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
    _save(fig, path)


def uncertain_figure(long, price, front, path):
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
    _save(fig, path)
