"""Publication figures of the post-hoc analyses (matplotlib, Agg backend), one style for all.

Every function returns a :class:`matplotlib.figure.Figure`; :func:`to_png` gives its PNG bytes and :func:`save`
writes it. Inputs are the plain outputs of :mod:`collocate.gait` (curves over % stance, ``summarize``
dicts), so the figures never recompute an analysis. Pre (experiment) is drawn grey-blue, post (simulation)
orange; one thin line per trial, the participant mean as a thick line with a ± SD band.
"""

from __future__ import annotations

import io
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PRE, POST, CRITICAL = "#3b6ea5", "#e07b28", "#c0392b"
COLOURS = {"pre": PRE, "post": POST}
LABELS = {"pre": "pre (experiment)", "post": "post (simulation)"}
STYLE = {
    "font.family": "DejaVu Sans", "font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9,
    "axes.spines.top": False, "axes.spines.right": False, "axes.linewidth": 0.8, "axes.grid": True,
    "grid.color": "#dddddd", "grid.linewidth": 0.5, "legend.frameon": False, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "lines.linewidth": 1.0, "savefig.dpi": 200,
    "savefig.bbox": "tight", "figure.dpi": 100,
}


def style():
    """Context manager applying the one figure style: ``with style(): fig = ...``."""
    return plt.rc_context(STYLE)


def to_png(fig) -> bytes:
    """PNG bytes of a figure (closes it)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def save(fig, path: str | os.PathLike) -> None:
    """Write a figure to ``path`` (format from the suffix, e.g. .png, .pdf) and close it."""
    fig.savefig(os.fspath(path))
    plt.close(fig)


def _curve_panel(ax, percent, curves: dict, ylabel: str, title: str):
    """One panel: each trial thin, mean thick with ± SD band, for 'pre' and 'post' lists of curves."""
    for phase, trials in curves.items():
        stack = np.atleast_2d(np.asarray(trials, float))
        for trial in stack:
            ax.plot(percent, trial, color=COLOURS[phase], alpha=0.35, lw=0.6)
        mean, sd = stack.mean(axis=0), stack.std(axis=0, ddof=1) if len(stack) > 1 else np.zeros(stack.shape[1])
        ax.fill_between(percent, mean - sd, mean + sd, color=COLOURS[phase], alpha=0.18, lw=0)
        ax.plot(percent, mean, color=COLOURS[phase], lw=1.8, label=f"{LABELS[phase]}, mean ± SD (n={len(stack)})")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set(xlim=(0, 100), xlabel="stance of the trial (%, heel strike → toe-off)", ylabel=ylabel, title=title)


def knee_moments_figure(percent, kam: dict, kfm: dict, unit: str = "N·m"):
    """External KAM and KFM against % stance. ``kam``/``kfm``: ``{"pre": [curve, ...], "post": [curve, ...]}``,
    one curve per trial on ``percent`` (0–100, e.g. from :func:`collocate.gait.summaries.over_stance`); ``unit`` of
    the curves (N·m, %BW·Ht or N·m/kg). Positive = varus (KAM), flexion (KFM)."""
    with style():
        fig, axes = plt.subplots(1, 2, figsize=(7.0, 2.8), sharex=True)
        _curve_panel(axes[0], percent, kam, f"external KAM ({unit})", "Knee adduction moment")
        _curve_panel(axes[1], percent, kfm, f"external KFM ({unit})", "Knee flexion moment")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.tight_layout(rect=(0, 0.1, 1, 1))
        fig.legend(handles, labels, loc="lower center", ncol=2)
    return fig


def coordinate_changes_figure(delta_deg: dict, critical=(), threshold_deg: float | None = None, sd_deg=None):
    """Mean change post − pre (deg) of each rotational coordinate, bars; critical ones in red and starred.
    ``sd_deg``: optional {name: SD across trials} error bars; ``threshold_deg``: the critical threshold drawn
    as a dashed ±band."""
    names = list(delta_deg)
    values = np.array([delta_deg[n] for n in names], float)
    err = None if sd_deg is None else np.array([sd_deg.get(n, 0.0) for n in names], float)
    colours = [CRITICAL if n in set(critical) else "#9aa5b1" for n in names]
    with style():
        fig, ax = plt.subplots(figsize=(max(4.0, 0.32 * len(names) + 1.0), 3.0))
        x = np.arange(len(names))
        ax.bar(x, values, color=colours, yerr=err, error_kw={"lw": 0.7, "capsize": 2})
        for k, n in enumerate(names):
            if n in set(critical):
                ax.annotate("*", (x[k], values[k]), ha="center", va="bottom" if values[k] >= 0 else "top",
                            fontsize=12, color=CRITICAL, xytext=(0, 2 if values[k] >= 0 else -2),
                            textcoords="offset points")
        if threshold_deg is not None:
            for sign in (1, -1):
                ax.axhline(sign * threshold_deg, color=CRITICAL, ls="--", lw=0.7)
        ax.axhline(0.0, color="black", lw=0.6)
        ax.margins(y=0.15)
        ax.set_xticks(x, names, rotation=60, ha="right")
        ax.set(ylabel="mean change post − pre (deg)", title="Coordinate changes (* critical)")
        fig.tight_layout()
    return fig


def _pre_post_panel(ax, pre, post, ylabel: str, title: str):
    """Paired pre/post values: one grey line per trial, mean ± SD markers."""
    pre, post = np.asarray(pre, float), np.asarray(post, float)
    for a, b in zip(pre, post):
        ax.plot([0, 1], [a, b], color="#b0b0b0", lw=0.7, marker="o", ms=2.5)
    for x, values, phase in ((-0.15, pre, "pre"), (1.15, post, "post")):  # beside the trial points
        sd = values.std(ddof=1) if values.size > 1 else 0.0
        ax.errorbar(x, values.mean(), yerr=sd, color=COLOURS[phase], marker="s", ms=6, capsize=4, lw=1.4)
    ax.set_xticks([0, 1], ["pre", "post"])
    ax.set(xlim=(-0.5, 1.5), ylabel=ylabel, title=title)
    ax.grid(axis="x", visible=False)


def _panels(panels, summaries, ncols: int, width: float):
    """A row of pre/post panels; ``panels`` = [(getter(summary, phase) -> value, ylabel, title), ...]."""
    with style():
        fig, axes = plt.subplots(1, ncols, figsize=(width, 2.8))
        for ax, (get, ylabel, title) in zip(np.atleast_1d(axes), panels):
            _pre_post_panel(ax, [get(s, "pre") for s in summaries], [get(s, "post") for s in summaries],
                            ylabel, title)
        fig.tight_layout()
    return fig


def step_parameters_figure(summaries):
    """Step length (cm), step width (cm), step time (s) and foot progression angle (deg), pre vs post, one
    point per trial of :func:`collocate.gait.summaries.summarize` and the mean ± SD."""
    panels = [(lambda s, p: 100 * s["step"][p]["step_length_m"], "step length (cm)", "Step length"),
              (lambda s, p: 100 * s["step"][p]["step_width_m"], "step width (cm)", "Step width"),
              (lambda s, p: s["step"][p]["step_time_s"], "step time (s)", "Step time"),
              (lambda s, p: s["foot_progression_angle_deg"][p], "FPA (deg, + toe-out)", "Foot progression")]
    return _panels(panels, summaries, 4, 8.5)


def lever_arms_figure(summaries):
    """GRF lever arm about the knee centre (cm, mean absolute over stance), frontal and sagittal, pre vs post."""
    panels = [(lambda s, p: 100 * s["lever_arm"][p]["frontal_abs_m"], "lever arm (cm)", "Frontal plane"),
              (lambda s, p: 100 * s["lever_arm"][p]["sagittal_abs_m"], "lever arm (cm)", "Sagittal plane")]
    return _panels(panels, summaries, 2, 4.6)


SIMULATED = "#7f8c8d"


def peak_bars_figure(trials, peaks: dict):
    """Knee-moment peaks per trial (paper 004 Fig. 1): for KAM and KFM, the first and second peak (N·m) of the
    measured trial (pre), the simulated baseline (when given) and the design (post). ``peaks``:
    ``{"kam"|"kfm": {"pre"|"simulated"|"post": [[first, second] per trial] or None}}``."""
    with style():
        fig, axes = plt.subplots(1, 4, figsize=(max(8.0, 1.1 * len(trials) * 4), 2.9), sharey=False)
        x = np.arange(len(trials))
        for col, (moment, k) in enumerate((m, k) for m in ("kam", "kfm") for k in (0, 1)):
            ax = axes[col]
            series = [(name, colour) for name, colour in (("pre", PRE), ("simulated", SIMULATED), ("post", POST))
                      if peaks[moment].get(name) is not None]
            width = 0.8 / len(series)
            for s, (name, colour) in enumerate(series):
                values = [row[k] if row is not None else np.nan for row in peaks[moment][name]]
                ax.bar(x + (s - (len(series) - 1) / 2) * width, values, width, color=colour,
                       label={"pre": "measured", "simulated": "simulated baseline", "post": "design"}[name])
            ax.set_xticks(x, trials, rotation=45, ha="right")
            ax.set(ylabel="N·m", title=f"{moment.upper()} {'first' if k == 0 else 'second'} peak")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.tight_layout(rect=(0, 0, 1, 0.9))
        fig.legend(handles, labels, loc="upper center", ncol=len(labels))
    return fig


def tradeoff_figure(points):
    """KAM reduction (%) of each peak against the joint-angle RMS change (deg), one point per variant.
    ``points``: [(label, rms_deg, [first %, second %]), ...]."""
    with style():
        fig, ax = plt.subplots(figsize=(4.6, 3.2))
        rms = np.array([p[1] for p in points], float)
        for k, marker in ((0, "o"), (1, "s")):
            ax.plot(rms, [p[2][k] for p in points], marker=marker, lw=0.8,
                    label=f"{'first' if k == 0 else 'second'} KAM peak")
        for label, x, y in points:
            ax.annotate(label, (x, max(y)), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set(xlabel="joint-angle RMS change (deg)", ylabel="KAM reduction (%)", title="Trade-off over variants")
        ax.legend()
        fig.tight_layout()
    return fig


#: the series of a comparison (``collocate compare``): colour, line style, legend label
COMPARE_SERIES = {"measured": (PRE, "-", "measured trial"), "collocation": (POST, "-", "collocation"),
                  "inverse": ("#2e8b57", "-", "inverse"), "reference": ("#8e44ad", "-", "reference"),
                  "realized": ("#7f8c8d", "--", "collocation tracking the inverse design")}


def overlay_figure(percent, panels, ncols: int = 2, series=None):
    """Curves of several series overlaid over % stance, one panel each. ``panels``: ``[(title, ylabel, {series
    name: curve on percent}), ...]``; ``series``: name → (colour, line style, label), default
    :data:`COMPARE_SERIES` (unknown names get the default colour cycle). One legend below the panels."""
    series = {**COMPARE_SERIES, **(series or {})}
    rows = -(-len(panels) // ncols)
    with style():
        fig, axes = plt.subplots(rows, ncols, figsize=(3.6 * ncols, 2.6 * rows), squeeze=False)
        handles = {}
        for ax, (title, ylabel, curves) in zip(axes.ravel(), panels):
            for name, curve in curves.items():
                colour, line, label = series.get(name, (None, "-", name))
                (handle,) = ax.plot(percent, curve, color=colour, ls=line, lw=1.4, label=label)
                handles.setdefault(label, handle)
            ax.axhline(0.0, color="black", lw=0.5)
            ax.set(xlim=(0, 100), xlabel="stance (%, heel strike → toe-off)", ylabel=ylabel, title=title)
        for ax in axes.ravel()[len(panels):]:
            ax.set_visible(False)
        fig.tight_layout(rect=(0, 0.06 if rows > 1 else 0.12, 1, 1))
        fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=min(len(handles), 3))
    return fig
