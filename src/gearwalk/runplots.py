"""The figures of one run or a few: Fig. 4's panels (``SimulationResult.plot``,
``gearwalk.plot``), Fig. 6's spectrograms, and the figure writer every figure of the package
uses.

No backend is chosen here: matplotlib's own choice holds (a notebook's inline backend, a
desktop's window); the workflow's scripts and the command line choose a file backend
themselves. Every function returns its ``Figure``; given a ``path`` it writes the figure
there (a PNG at 200 dpi with an SVG beside it) and closes it.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from .kernel.criteria import stft_amplitude

__all__ = ["fig4", "fig6", "plot_runs", "save_figure", "legend_cover", "pretty", "PRETTY"]


# the paper's symbols for labels (mathtext)
PRETTY = {"x_f": "$x_f$", "lambda_max": r"$\lambda_{max}$", "A_lambda": r"$A_\lambda$",
          "A_lambda_hf": r"$A_{\lambda}(\geq 10$ Hz$)$", "A_Mb_hf": r"$A_{Mb}(\geq 10$ Hz$)$",
          "k_lambda": r"$k_\lambda$", "c_lambda": r"$c_\lambda$", "k_tx": "$k_{tx}$",
          "c_tx": "$c_{tx}$", "P_0": "$P_0$", "P_x": "$P_x$", "K_p": "$K_p$", "K_I": "$K_I$",
          "K_D": "$K_D$", "b": "$b$", "sigma": r"$\sigma$", "lambda": r"$\lambda$",
          "M_b": "$M_b$", "sigma_max": r"$\sigma_{max}$", "A_lambda_max": r"$A_{\lambda max}$",
          "A_Mb_max": r"$A_{Mb\,max}$"}


def pretty(name: str) -> str:
    """The paper's symbol of a parameter or criterion, for labels (mathtext)."""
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


def save_figure(fig, path):
    """Write ``fig`` to ``path`` (its suffix's format; a PNG at 200 dpi with the share of
    points its legends cover in its metadata, and the SVG beside it) and close it.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig`` (closed: it no longer shows in a notebook).
    """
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
    return fig


def fig4(series: dict, path=None, title="Fig. 4: baseline (this model)"):
    """Taxiing distance, slip, gear walk and brake torque of one or more runs.

    Parameters
    ----------
    series : dict
        ``{label: DataFrame}`` of simulation series (columns of
        :data:`gearwalk.simulation.COLUMNS`).
    path : path-like, optional
        Where to write it (:func:`save_figure`; none: the figure is returned open).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, _ = _series_panels(list(series.items()), r"target $\sigma_{ref}$", legend=(0, 1))
    fig.suptitle(title)
    return _finish(fig, path)


def _series_panels(series: list, ref_label: str, legend: tuple, ax=None):
    """Fig. 4's four panels (x_f, slip with the first run's target, lambda, M_b) for the
    ``(label, series)`` pairs given; the legend on panel ``legend``; into ``ax`` (four
    axes) when given."""
    if ax is None:
        fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    else:
        ax = np.asarray(ax, dtype=object)
        if ax.size != 4:
            raise ValueError(f"ax: {ax.size} axes given; allowed: one Axes or four (2 x 2)")
        ax = ax.reshape(2, 2)
        fig = ax[0, 0].figure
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
    # the slip's whole range: a locked wheel's 1, a spin-up's negative slip (not clipped)
    lo = min(float(np.nanmin(df["sigma"])) for _, df in series)
    hi = max(float(np.nanmax(df["sigma"])) for _, df in series)
    ax[0, 1].set_ylim(min(-0.1, lo - 0.05), max(1.05, hi + 0.05))
    for a in ax[1]:
        a.set_xlabel("t [s]")
    ax[legend].legend(fontsize=8)
    return fig, ax


PANELS = {"x_f": "taxiing distance $x_f$ [m]", "sigma": r"slip $\sigma$ [-]",
          "lambda": r"gear-walk angle $\lambda$ [rad]", "M_b": "brake torque $M_b$ [N m]"}


def plot_runs(results, labels=None, path=None, title=None, ax=None, quantity="lambda"):
    """Fig. 4's panels for one or more runs overlaid (``gearwalk.plot``).

    Parameters
    ----------
    results : sequence of SimulationResult (or DataFrames of their series)
    labels : sequence of str, optional
        One per run (default: the parameters in which each differs from the first).
    path : path-like, optional
        Where to write the figure (PNG with an SVG beside it, or any matplotlib format).
    title : str, optional
    ax : matplotlib Axes, or four of them, optional
        Draw into these: one Axes gets ``quantity`` only; four (e.g. ``plt.subplots(2, 2)``'s)
        get Fig. 4's panels. Default: a new figure with the four panels.
    quantity : {"x_f", "sigma", "lambda", "M_b"}
        The series drawn on a single ``ax``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on (``ax``'s when given).
    """
    frames = [r.to_frame() if hasattr(r, "to_frame") else r for r in results]
    if labels is None:
        params = [getattr(r, "params", {}) for r in results]
        labels = []
        for i, p in enumerate(params):
            diff = {k: v for k, v in p.items() if params and params[0].get(k) != v}
            labels.append(", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                    for k, v in list(diff.items())[:3]) or f"run {i + 1}")
    if ax is not None and hasattr(ax, "plot"):  # one Axes: one quantity
        if quantity not in PANELS:
            raise ValueError(f"quantity: {quantity!r} is not a series plot_runs draws; "
                             f"allowed: {', '.join(PANELS)}")
        for label, df in zip(labels, frames):
            ax.plot(df["t"], df[quantity], lw=0.8, label=label)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(PANELS[quantity])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        if title:
            ax.set_title(title)
        return _finish(ax.figure, path)
    fig, _ = _series_panels(list(zip(labels, frames)), r"target $\sigma_{ref}$ (first run)",
                            legend=(0, 0), ax=ax)
    if ax is None or title:  # a figure of the caller's keeps its own title and layout
        fig.suptitle(title or "gearwalk: " + " vs ".join(labels[:3]))
    if ax is None:
        fig.tight_layout()
    return _finish(fig, path)


def _fft_window(df, col, t0, t1):
    seg = df[(df["t"] >= t0) & (df["t"] < t1)][col].to_numpy()
    seg = seg - seg.mean()
    amp = 2.0 * np.abs(np.fft.rfft(seg)) / max(seg.size, 1)
    fs = 1.0 / float(df["t"].iloc[1] - df["t"].iloc[0])
    return np.fft.rfftfreq(seg.size, 1.0 / fs), amp


def fig6(df, path=None, t_brake=1.0, settings=None):
    """STFT spectrograms of gear walk and brake torque, and two FFT windows.

    Parameters
    ----------
    df : DataFrame
        Baseline series.
    path : path-like, optional
        Where to write it (none: the figure is returned open).
    t_brake : float
        Brake onset [s]; the STFT starts there, as the criteria do.
    settings : dict, optional
        ``window`` and ``overlap`` (default 512, 256).

    Returns
    -------
    matplotlib.figure.Figure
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
    return _finish(fig, path)


def _finish(fig, path):
    """Write and close ``fig`` when a ``path`` is given; return it either way."""
    return save_figure(fig, path) if path is not None else fig
