"""Figures in the style of Calandra et al. (2014), made with matplotlib.

- :func:`plot_1d_iterations`: the paper's Fig. 2 (a 1-D run: objective, 95% band, observations,
  next point), one panel per iteration.
- :func:`plot_predicted_band`: the paper's Figs. 4 and 8 (observed value of each evaluation with
  the model's predicted 95% band at the chosen point, optionally a reference line).
- :func:`plot_best_so_far`: the paper's Fig. 3 (mean over runs of the best-so-far value).

Every function returns the matplotlib ``Figure`` and, given ``path``, saves it as PNG.
The Agg backend is used when no display is configured, so the functions work headless.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = ["plot_1d_iterations", "plot_predicted_band", "plot_best_so_far", "Frame1D"]

# Colours of the paper's figures: objective/observations red, model blue, reference green.
RED = "#c0392b"
BLUE = "#2e6fb5"
GREEN = "#1e8449"
Z95 = 1.959963984540054  # two-sided 95% normal quantile


def _pyplot():
    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() not in ("agg", "pdf"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: str | os.PathLike[str] | None) -> None:
    if path is not None:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        fig.savefig(path, dpi=150, bbox_inches="tight")


class Frame1D(dict):
    """One panel of :func:`plot_1d_iterations`.

    Keys: ``X`` (observed inputs, shape (n,)), ``y`` (observed values, (n,)), ``grid`` ((m,)),
    ``mean`` and ``std`` (the model's posterior on ``grid``, (m,)), ``next_x`` (float or None).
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
    drawn as the red curve (the true, unknown function). Every panel has the same y-range: the
    objective's and the observations' range with half its width added on either side, so the
    panels compare at a glance; a band wider than that (far from the data, at the box's edge)
    runs off the panel instead of squashing the function into a line.
    """
    plt = _pyplot()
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
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 2.8 * nrows), squeeze=False)
    for k, (ax, fr) in enumerate(zip(axes.flat, frames)):
        grid = np.asarray(fr["grid"], dtype=float)
        mean = np.asarray(fr["mean"], dtype=float)
        std = np.asarray(fr["std"], dtype=float)
        ax.fill_between(
            grid,
            mean - Z95 * std,
            mean + Z95 * std,
            color=BLUE,
            alpha=0.25,
            lw=0,
            label="95% confidence",
        )
        ax.plot(grid, mean, color=BLUE, lw=1.2, label="posterior mean")
        if objective is not None:
            ax.plot(grid, objective(grid), color=RED, lw=1.5, label="objective $f$")
        ax.plot(fr["X"], fr["y"], "o", color=RED, ms=5, mec="k", mew=0.5, label="evaluations")
        if fr.get("next_x") is not None:
            ax.axvline(fr["next_x"], color=GREEN, ls="--", lw=1.5, label="next evaluation")
        ax.set_title(
            f"iteration {fr.get('iteration', k + 1)} ({len(fr['X'])} evaluations)", fontsize=9
        )
        ax.set_xlabel(r"$\theta$")
        ax.set_ylabel(r"$f(\theta)$")
        if ylim is not None:
            ax.set_ylim(*ylim)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    _save(fig, path)
    return fig


def plot_predicted_band(
    observed: Sequence[float],
    pred_mean: Sequence[float],
    pred_std: Sequence[float],
    path: str | os.PathLike[str] | None = None,
    *,
    reference: float | None = None,
    reference_label: str = "analytic optimum",
    first_evaluation: int = 1,
    ylabel: str = "objective value",
    title: str | None = None,
    observed_label: str = "observed value",
    ax: Any = None,
) -> Any:
    """The paper's Figs. 4 and 8: observed values with the predicted 95% band at each point.

    ``observed[i]`` is the measured value of evaluation ``first_evaluation + i``; ``pred_mean[i]``
    and ``pred_std[i]`` are the model's prediction for that point made *before* it was evaluated
    (NaN where there was none, e.g. for the initial design; those are not drawn).
    """
    plt = _pyplot()
    y = np.asarray(observed, dtype=float)
    mu = np.asarray(pred_mean, dtype=float)
    sd = np.asarray(pred_std, dtype=float)
    if not (y.shape == mu.shape == sd.shape) or y.ndim != 1:
        raise ValueError(
            "observed, pred_mean, pred_std: need equal 1-D shapes, "
            f"got {y.shape}, {mu.shape}, {sd.shape}"
        )
    it = np.arange(first_evaluation, first_evaluation + len(y))
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 3.6))
    else:
        fig = ax.figure
    ok = np.isfinite(mu) & np.isfinite(sd)
    ax.fill_between(
        it,
        np.where(ok, mu - Z95 * sd, np.nan),
        np.where(ok, mu + Z95 * sd, np.nan),
        color=BLUE,
        alpha=0.3,
        lw=0,
        step=None,
        label="predicted 95% confidence",
    )
    ax.plot(it, y, color=RED, lw=1.2, marker="o", ms=2.5, label=observed_label)
    if reference is not None:
        ax.axhline(reference, color=GREEN, ls="--", lw=1.5, label=reference_label)
    ax.set_xlabel("evaluation")
    ax.set_ylabel(ylabel)
    ax.set_xlim(it[0] - 0.5 if len(it) else 0, it[-1] + 0.5 if len(it) else 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    _save(fig, path)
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
) -> Any:
    """The paper's Fig. 3: mean over runs of the best-so-far value per evaluation.

    ``curves`` has shape (runs, evaluations), or (methods, runs, evaluations) to compare methods
    (then ``labels`` names them). ``band`` is "quartiles", "std" or "none".
    """
    plt = _pyplot()
    arr = np.asarray(curves, dtype=float)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3:
        raise ValueError(
            f"curves: need shape (runs, evals) or (methods, runs, evals), got {arr.shape}"
        )
    fig, ax = plt.subplots(figsize=(7, 3.6))
    colors = [RED, BLUE, "#8e44ad", "#d68910", "#566573"]
    it = np.arange(1, arr.shape[2] + 1)
    for m, c in enumerate(arr):
        color = colors[m % len(colors)]
        label = labels[m] if labels is not None else "mean over runs"
        mean = np.nanmean(c, axis=0)
        ax.plot(it, mean, color=color, lw=1.5, label=label)
        if band == "quartiles" and c.shape[0] > 1:
            lo, hi = np.nanpercentile(c, [25, 75], axis=0)
            ax.fill_between(it, lo, hi, color=color, alpha=0.2, lw=0)
        elif band == "std" and c.shape[0] > 1:
            sd = np.nanstd(c, axis=0)
            ax.fill_between(it, mean - sd, mean + sd, color=color, alpha=0.2, lw=0)
    if reference is not None:
        ax.axhline(reference, color=GREEN, ls="--", lw=1.5, label=reference_label)
    ax.set_xlabel("evaluation")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    _save(fig, path)
    return fig
