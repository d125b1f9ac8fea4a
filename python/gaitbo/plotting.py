"""Figures in the style of Calandra et al. (2014), made with matplotlib, in one house style.

- :func:`plot_1d_iterations`: the paper's Fig. 2 (a 1-D run: objective, 95% band, observations,
  next point), one panel per iteration.
- :func:`plot_predicted_band`: the paper's Figs. 4 and 8 (the measured value of each evaluation
  with the 95% interval the model predicted for it *before* it was evaluated).
- :func:`plot_best_so_far`: the paper's Fig. 3 (best-so-far value per evaluation: one run, or
  the mean over runs with their quartiles).
- :func:`plot_fox_run`: one recorded Fox episode (joint angles against the switching
  thresholds, FSM state, contacts, hip motion).

The figure style (:data:`STYLE`, applied by :func:`style`) is the one place where sizes, fonts
and resolution are set for every figure the command line writes (``gaitbo demo``, ``fox``,
``lqr``, ``rmp``):

- widths :data:`WIDTH` (7 in, one column) or :data:`WIDE` (10 in); saved at :data:`DPI` (150),
  so a one-column figure is 1050 px wide; text 10 pt (titles 11, legends and ticks 9): the
  smallest text is 9 pt at any width;
- a band always says in its legend what it is (:data:`BAND_LABELS`): the model's belief about
  the *mean* objective (latent, no measurement noise), the model's prediction of a *measurement*
  (noise included), or a spread over runs (quartiles);
- legends sit outside the data (below the axes, or in a free margin), so they never cover a
  trace; every line drawn (thresholds, references, initial designs) has a legend entry or an
  axis label;
- colours of the paper: measurements and the objective red, the model blue, references green.

Every plotting function returns the matplotlib ``Figure`` and, given ``path``, saves it as PNG.
The Agg backend is used when no display is configured, so the functions work headless.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

__all__ = [
    "BAND_LABELS",
    "DPI",
    "STYLE",
    "WIDE",
    "WIDTH",
    "Frame1D",
    "interval_share",
    "legend_below",
    "plot_1d_iterations",
    "plot_best_so_far",
    "plot_fox_run",
    "plot_predicted_band",
    "save",
    "style",
]

# Colours of the paper's figures: objective/observations red, model blue, reference green.
RED = "#c0392b"
BLUE = "#2e6fb5"
GREEN = "#1e8449"
GREY = "0.55"
Z95 = 1.959963984540054  # two-sided 95% normal quantile

WIDTH = 7.0
"""Width of a one-column figure, inches (1050 px at :data:`DPI`)."""
WIDE = 10.0
"""Width of a wide figure (several panels side by side, a strip), inches."""
DPI = 150
"""Resolution of every saved PNG, dots per inch."""

STYLE: dict[str, Any] = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "figure.titlesize": 12,
    "lines.linewidth": 1.5,
    "lines.markersize": 5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.frameon": False,
    "savefig.dpi": DPI,
    "savefig.bbox": "tight",
    "figure.dpi": 100,
}
"""matplotlib rc settings of every CLI figure (see the module docstring)."""

BAND_LABELS = {
    "latent": "model's 95% band of the mean value (no measurement noise)",
    "predictive": "model's 95% predictive interval of a measurement (noise included)",
    "quartiles": "25-75% of runs (quartiles)",
}
"""Legend text of each kind of band: what the shaded region means, in words."""


def _pyplot():
    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() not in ("agg", "pdf"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


@contextlib.contextmanager
def style() -> Iterator[Any]:
    """Context in which figures get :data:`STYLE`; yields ``matplotlib.pyplot``.

    Create, draw and save a figure inside the context (font sizes are fixed when an artist
    is created)::

        with style() as plt:
            fig, ax = plt.subplots(figsize=(WIDTH, 3.5))
            ...
            save(fig, "out.png")
    """
    plt = _pyplot()
    import matplotlib

    with matplotlib.rc_context(STYLE):
        yield plt


def save(fig: Any, path: str | os.PathLike[str] | None) -> None:
    """Save ``fig`` as PNG at :data:`DPI` (tight bounding box), creating missing folders."""
    if path is not None:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        fig.savefig(path, dpi=DPI, bbox_inches="tight")


def legend_below(ax: Any, handles: Sequence[Any] | None = None, ncol: int | None = None) -> Any:
    """A legend under the axes ``ax`` (outside the data): two columns, or one when the labels
    are long. Call it after ``tight_layout`` (which would shrink the axes to make room for
    it); :func:`save`'s tight bounding box then includes it."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    else:
        labels = [h.get_label() for h in handles]
    if ncol is None:
        ncol = 1 if max((len(t) for t in labels), default=0) > 48 else min(2, max(1, len(labels)))
    # Just under everything the axes draw below themselves (tick labels, the x label).
    try:
        box = ax.get_tightbbox(ax.figure.canvas.get_renderer())
        y0 = float(ax.transAxes.inverted().transform((0.0, box.y0))[1])
    except (AttributeError, ValueError):  # a backend without a renderer
        y0 = -0.18
    leg = ax.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, y0 - 0.02),
        ncol=ncol,
        frameon=False,
        borderaxespad=0.0,
    )
    return leg


def interval_share(observed: Any, lower: Any, upper: Any) -> tuple[int, int]:
    """``(inside, n)``: how many of the ``n`` finite intervals ``[lower, upper]`` contain their
    ``observed`` value (NaN intervals or values are not counted)."""
    y = np.asarray(observed, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    ok = np.isfinite(y) & np.isfinite(lo) & np.isfinite(hi)
    inside = ok & (y >= lo) & (y <= hi)
    return int(inside.sum()), int(ok.sum())


class Frame1D(dict):
    """One panel of :func:`plot_1d_iterations`.

    Keys: ``X`` (observed inputs, shape (n,)), ``y`` (observed values, (n,)), ``grid`` ((m,)),
    ``mean`` and ``std`` (the model's posterior on ``grid``, (m,)), ``next_x`` (float or None);
    optionally ``lower`` and ``upper`` ((m,)): the 95% band itself, when it is not
    ``mean ± 1.96 std`` (a nonlinear output transform).
    """


def plot_1d_iterations(
    frames: Sequence[dict[str, Any]],
    objective: Callable[[np.ndarray], np.ndarray] | None = None,
    path: str | os.PathLike[str] | None = None,
    *,
    ncols: int = 2,
    title: str | None = "Bayesian optimization of a 1-D function",
) -> Any:
    """The paper's Fig. 2: one panel per iteration of a 1-D run.

    ``objective``, if given, is evaluated on each frame's grid (vectorized over a 1-D array) and
    drawn as the red curve (the true, unknown function). The blue band is the model's 95% band
    of the latent function (``lower``/``upper`` if the frame has them, else ``mean ± 1.96
    std``). Every panel has the same y-range: the objective's and the observations' range with
    half its width added on either side, so the panels compare at a glance; a band wider than
    that (far from the data, at the box's edge) runs off the panel instead of squashing the
    function into a line.
    """
    n = len(frames)
    if n == 0:
        raise ValueError("frames: need at least one frame, got 0")
    seen = [np.asarray(fr["y"], dtype=float).ravel() for fr in frames]
    if objective is not None:
        seen += [np.asarray(objective(np.asarray(fr["grid"], dtype=float))) for fr in frames]
    seen = np.concatenate(seen) if seen else np.array([])
    seen = seen[np.isfinite(seen)]
    ylim = None
    if seen.size and np.ptp(seen) > 0:
        lo, hi = float(seen.min()), float(seen.max())
        ylim = (lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo))
    ncols = max(1, min(ncols, n))
    nrows = -(-n // ncols)
    with style() as plt:
        fig, axes = plt.subplots(
            nrows, ncols, figsize=(WIDE, 2.9 * nrows + 0.6), squeeze=False, sharex=True
        )
        for k, (ax, fr) in enumerate(zip(axes.flat, frames)):
            grid = np.asarray(fr["grid"], dtype=float)
            mean = np.asarray(fr["mean"], dtype=float)
            std = np.asarray(fr["std"], dtype=float)
            lower = np.asarray(fr.get("lower", mean - Z95 * std), dtype=float)
            upper = np.asarray(fr.get("upper", mean + Z95 * std), dtype=float)
            ax.fill_between(
                grid, lower, upper, color=BLUE, alpha=0.25, lw=0, label=BAND_LABELS["latent"]
            )
            ax.plot(grid, mean, color=BLUE, lw=1.3, label="model's mean")
            if objective is not None:
                ax.plot(grid, objective(grid), color=RED, lw=1.5, label="objective $f$ (unknown)")
            ax.plot(fr["X"], fr["y"], "o", color=RED, ms=5, mec="k", mew=0.5, label="evaluations")
            if fr.get("next_x") is not None:
                ax.axvline(
                    fr["next_x"], color=GREEN, ls="--", lw=1.5, label="next evaluation (GP-UCB)"
                )
            ax.set_title(f"iteration {fr.get('iteration', k + 1)} ({len(fr['X'])} evaluations)")
            if k % ncols == 0:
                ax.set_ylabel(r"$f(\theta)$")
            if k >= n - ncols:
                ax.set_xlabel(r"$\theta$")
                ax.xaxis.set_tick_params(labelbottom=True)
            if ylim is not None:
                ax.set_ylim(*ylim)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        handles, labels = axes.flat[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
        if title:
            fig.suptitle(title)
        fig.tight_layout(rect=(0, 0.07 if nrows > 1 else 0.14, 1, 1))
        save(fig, path)
    return fig


def plot_predicted_band(
    observed: Sequence[float],
    pred_mean: Sequence[float],
    pred_std: Sequence[float],
    path: str | os.PathLike[str] | None = None,
    *,
    lower: Sequence[float] | None = None,
    upper: Sequence[float] | None = None,
    band: str = "latent",
    reference: float | None = None,
    reference_label: str = "analytic optimum",
    first_evaluation: int = 1,
    ylabel: str = "objective value",
    title: str | None = None,
    observed_label: str = "measured value",
    highlight: Sequence[bool] | None = None,
    highlight_label: str = "initial design (random)",
    ylim: tuple[float, float] | None = None,
    ax: Any = None,
) -> Any:
    """The paper's Figs. 4 and 8: each measured value with the 95% interval the model predicted
    for it before it was evaluated.

    ``observed[i]`` is the value of evaluation ``first_evaluation + i``; ``pred_mean[i]`` and
    ``pred_std[i]`` the model's prediction for that point made *before* it was evaluated (NaN
    where there was none, e.g. the first evaluation; those get no interval). The interval is
    ``[lower[i], upper[i]]`` if given (e.g. mapped exactly through a nonlinear output transform),
    else ``pred_mean ± 1.96 pred_std``. ``band`` says what it is (a key of
    :data:`BAND_LABELS`): ``"latent"`` (the model's band of the mean value) or
    ``"predictive"`` (of a measurement, noise included); only a predictive interval should
    contain about 95% of the measurements, and the legend states the share that it does.

    Each interval is drawn as its own vertical bar (evaluations are separate points, not a
    continuum); a measurement outside its interval is drawn hollow. ``highlight`` marks
    evaluations (e.g. the initial design) with a grey background. ``ylim`` clips the view;
    values outside it are drawn as triangles on the edge and counted in the legend.
    """
    y = np.asarray(observed, dtype=float)
    mu = np.asarray(pred_mean, dtype=float)
    sd = np.asarray(pred_std, dtype=float)
    if not (y.shape == mu.shape == sd.shape) or y.ndim != 1:
        raise ValueError(
            "observed, pred_mean, pred_std: need equal 1-D shapes, "
            f"got {y.shape}, {mu.shape}, {sd.shape}"
        )
    if band not in BAND_LABELS or band == "quartiles":
        raise ValueError(f"band: need 'latent' or 'predictive', got {band!r}")
    lo = mu - Z95 * sd if lower is None else np.asarray(lower, dtype=float)
    hi = mu + Z95 * sd if upper is None else np.asarray(upper, dtype=float)
    if lo.shape != y.shape or hi.shape != y.shape:
        raise ValueError(f"lower, upper: need shape {y.shape}, got {lo.shape}, {hi.shape}")
    it = np.arange(first_evaluation, first_evaluation + len(y))
    with style() as plt:
        if ax is None:
            fig, ax = plt.subplots(figsize=(WIDTH, 3.6))
        else:
            fig = ax.figure
        if highlight is not None:
            h = np.asarray(highlight, dtype=bool)
            first = True
            for i in np.flatnonzero(h):
                ax.axvspan(
                    it[i] - 0.5,
                    it[i] + 0.5,
                    color="0.88",
                    lw=0,
                    zorder=0,
                    label=highlight_label if first else None,
                )
                first = False
        ok = np.isfinite(lo) & np.isfinite(hi)
        inside, n_pred = interval_share(y, lo, hi)
        ax.vlines(
            it[ok],
            lo[ok],
            hi[ok],
            color=BLUE,
            alpha=0.45,
            lw=2.4 if len(y) <= 120 else 1.2,
            label=f"{BAND_LABELS[band]}, made before the evaluation",
        )
        out = ok & np.isfinite(y) & ((y < lo) | (y > hi))
        fin = np.isfinite(y)
        ax.plot(
            it[fin & ~out],
            y[fin & ~out],
            "o",
            color=RED,
            ms=3.5,
            label=observed_label + (" (inside its interval)" if n_pred else ""),
        )
        if n_pred:
            ax.plot(
                it[out],
                y[out],
                "o",
                mfc="white",
                mec=RED,
                mew=1.2,
                ms=4,
                label=f"outside its interval: {n_pred - inside} of {n_pred} "
                f"({inside} inside, {100.0 * inside / n_pred:.0f}%)",
            )
        if reference is not None:
            ax.axhline(reference, color=GREEN, ls="--", lw=1.5, label=reference_label)
        if ylim is not None:
            ax.set_ylim(*ylim)
            above = fin & (y > ylim[1])
            below = fin & (y < ylim[0])
            if above.any():
                ax.plot(
                    it[above],
                    np.full(above.sum(), ylim[1]),
                    "^",
                    color=RED,
                    ms=5,
                    clip_on=False,
                    label=f"above the axis: {int(above.sum())} evaluations",
                )
            if below.any():
                ax.plot(
                    it[below],
                    np.full(below.sum(), ylim[0]),
                    "v",
                    color=RED,
                    ms=5,
                    clip_on=False,
                    label=f"below the axis: {int(below.sum())} evaluations",
                )
        ax.set_xlabel("evaluation")
        ax.set_ylabel(ylabel)
        ax.set_xlim(it[0] - 0.5 if len(it) else 0, it[-1] + 0.5 if len(it) else 1)
        if title:
            ax.set_title(title)
        fig.tight_layout()
        legend_below(ax)
        save(fig, path)
    return fig


def plot_best_so_far(
    curves: np.ndarray,
    path: str | os.PathLike[str] | None = None,
    *,
    reference: float | None = None,
    reference_label: str = "analytic optimum",
    ylabel: str = "best value so far",
    title: str | None = None,
    band: str = "quartiles",
    labels: Sequence[str] | None = None,
    overview: bool = False,
    ylim: tuple[float, float] | None = None,
    marker: float | None = None,
    marker_label: str = "end of the initial design",
) -> Any:
    """The paper's Fig. 3: the best-so-far value per evaluation.

    ``curves`` has shape (runs, evaluations), or (methods, runs, evaluations) to compare methods
    (then ``labels`` names them). With one run the curve is that run's ("best so far"); with
    several it is their mean, and ``band`` ("quartiles", "std" or "none") shades their spread
    (labelled). ``ylim`` zooms the main panel; with ``overview`` a small panel above it shows
    every evaluation on the full range, the zoomed region shaded, so nothing is off the page.
    ``marker`` draws a dotted vertical line (e.g. at the end of the initial design).
    """
    arr = np.asarray(curves, dtype=float)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3:
        raise ValueError(
            f"curves: need shape (runs, evals) or (methods, runs, evals), got {arr.shape}"
        )
    if band not in ("quartiles", "std", "none"):
        raise ValueError(f"band: need 'quartiles', 'std' or 'none', got {band!r}")
    colors = [RED, BLUE, "#8e44ad", "#d68910", "#566573"]
    it = np.arange(1, arr.shape[2] + 1)
    with style() as plt:
        if overview:
            fig, (ax0, ax) = plt.subplots(
                2, 1, figsize=(WIDTH, 5.4), sharex=True, gridspec_kw={"height_ratios": [1, 2.4]}
            )
        else:
            fig, ax = plt.subplots(figsize=(WIDTH, 3.8))
            ax0 = None
        for m, c in enumerate(arr):
            color = colors[m % len(colors)]
            runs = c.shape[0]
            what = "best so far" if runs == 1 else f"mean over {runs} runs"
            label = f"{labels[m]}: {what}" if labels is not None else what
            mean = np.nanmean(c, axis=0)
            for a in (ax0, ax):
                if a is None:
                    continue
                step = "steps-post" if runs == 1 else "default"
                a.plot(it, mean, color=color, lw=1.5, label=label, drawstyle=step)
                if band == "quartiles" and runs > 1:
                    lo, hi = np.nanpercentile(c, [25, 75], axis=0)
                    a.fill_between(
                        it, lo, hi, color=color, alpha=0.2, lw=0, label=BAND_LABELS["quartiles"]
                    )
                elif band == "std" and runs > 1:
                    sd = np.nanstd(c, axis=0)
                    a.fill_between(
                        it, mean - sd, mean + sd, color=color, alpha=0.2, lw=0, label="± 1 std"
                    )
        for a in (ax0, ax):
            if a is None:
                continue
            if reference is not None:
                a.axhline(reference, color=GREEN, ls="--", lw=1.5, label=reference_label)
            if marker is not None:
                a.axvline(marker, color=GREY, ls=":", lw=1.2, label=marker_label)
        if ylim is not None:
            ax.set_ylim(*ylim)
            if ax0 is not None:
                ax0.axhspan(*ylim, color="0.85", zorder=0, label="region shown below")
        if ax0 is not None:
            ax0.set_title(title or "all evaluations")
            ax0.set_ylabel("full range")
            span = [h for h in ax0.get_children() if h.get_label() == "region shown below"]
            ax0.legend(handles=span, loc="upper right", fontsize=8, frameon=True)
            ax.set_title("zoom", fontsize=10)
        elif title:
            ax.set_title(title)
        ax.set_xlabel("evaluation")
        ax.set_ylabel(ylabel)
        fig.tight_layout()
        handles, names = ax.get_legend_handles_labels()
        unique: dict[str, Any] = {}
        for h, n in zip(handles, names):
            unique.setdefault(n, h)
        legend_below(ax, list(unique.values()))
        save(fig, path)
    return fig


_LEG_COLORS = ("tab:blue", "tab:orange")
_JOINT_LABELS = ("left hip", "left knee", "right hip", "right knee")


def plot_fox_run(
    run: Any,
    path: str | os.PathLike[str] | None = None,
    *,
    title: str | None = None,
    window: tuple[float, float] | None = None,
) -> Any:
    """One recorded Fox episode (:class:`gaitbo.fox.FoxRun` simulated with ``record=True``):
    joint angles with the controller's switching thresholds, FSM state, foot contacts, and the
    hip's travel and height. ``window`` (s, s) limits the time axis (default: the whole run).

    The thresholds are the gait's parameters ``th_l1``/``th_r1`` (hip angle that ends the swing
    of the left/right leg) and ``th_l2``/``th_r2`` (knee angle that ends its flexion), drawn as
    dotted lines in the leg's colour and named in the legend; every legend sits above its
    panel so no trace is covered.
    """
    if not getattr(run, "recorded", False):
        raise ValueError("run: need a FoxRun simulated with record=True")
    t = np.asarray(run.t, dtype=float)
    with style() as plt:
        fig, axes = plt.subplots(
            4,
            1,
            figsize=(WIDE, 9.0),
            sharex=True,
            gridspec_kw={"height_ratios": [3, 1, 1, 1.6]},
        )
        ax = axes[0]
        for j in range(4):
            ax.plot(
                t,
                run.joint_angles[:, j],
                color=_LEG_COLORS[j // 2],
                ls="-" if j % 2 == 0 else "--",
                lw=1.2,
                label=_JOINT_LABELS[j],
            )
        p = np.asarray(run.params, dtype=float)
        names = (("th_l1", "th_l2"), ("th_r1", "th_r2"))
        for leg, (th1, th2) in enumerate(((p[0], p[2]), (p[1], p[3]))):
            side = ("left", "right")[leg]
            ax.axhline(
                th1,
                color=_LEG_COLORS[leg],
                lw=1.0,
                ls=":",
                label=f"{names[leg][0]} = {th1:.0f}: {side} hip threshold",
            )
            ax.axhline(
                th2,
                color=_LEG_COLORS[leg],
                lw=1.0,
                ls=(0, (1, 3)),
                label=f"{names[leg][1]} = {th2:.0f}: {side} knee threshold",
            )
        ax.set_ylabel("joint angle (paper deg)")
        ax.legend(ncol=4, loc="lower left", bbox_to_anchor=(0.0, 1.02), frameon=False, fontsize=8)
        axes[1].step(t, run.state, where="post", color="k", lw=1.0)
        axes[1].set_yticks([0, 1, 2, 3, 4])
        axes[1].set_ylabel("FSM state")
        for leg in range(2):
            axes[2].fill_between(
                t,
                leg,
                leg + 0.8 * np.asarray(run.contacts[:, leg], dtype=float),
                step="post",
                color=_LEG_COLORS[leg],
                lw=0,
            )
        axes[2].set_yticks([0.4, 1.4])
        axes[2].set_yticklabels(["left foot", "right foot"])
        axes[2].set_ylabel("contact")
        hip = np.asarray(run.trunk_xy, dtype=float)
        (l1,) = axes[3].plot(t, hip[:, 0] - hip[0, 0], color="k", lw=1.2, label="hip travel x")
        ax2 = axes[3].twinx()
        ax2.grid(False)
        (l2,) = ax2.plot(t, hip[:, 1], color=GREEN, lw=1.0, label="hip height (right axis)")
        ax2.set_ylabel("hip height (m)", color=GREEN)
        axes[3].set_ylabel("hip travel (m)")
        axes[3].set_xlabel("time since the first touchdown (s)")
        axes[3].legend(
            [l1, l2],
            [l1.get_label(), l2.get_label()],
            ncol=2,
            loc="lower left",
            bbox_to_anchor=(0.0, 1.02),
            frameon=False,
            fontsize=8,
        )
        if window is not None:
            axes[3].set_xlim(*window)
        status = f"fell at {run.fall_time:.2f} s" if run.fell else "no fall"
        fig.suptitle(
            title
            or f"Fox: {run.mean_velocity:.3f} m/s, {run.steps} steps, {status} (seed {run.seed})"
        )
        fig.tight_layout()
        save(fig, path)
    return fig
