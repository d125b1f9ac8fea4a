"""Experiment 1 of Calandra et al. (2014), Section 3.1: the stochastic LQR proof of concept.

Each run draws ``n_init`` uniform random gains (15 in the paper), then lets Bayesian
optimization choose the rest (200 in the paper: 215 evaluations in all); every evaluation is
one noisy rollout, ``f = log(J / N)`` (eq. 10). The recommended gain of each run (the evaluated
gain with the lowest posterior mean) and the analytic optimum ``L*`` (from the Riccati
equation) are then evaluated ``n_test`` = 100 times each with fresh noise. Outputs, under
``--out``:

- ``table1.json`` / ``table1.csv`` / ``table1.md``: the paper's Table 1 (mean ± std over runs
  of the 100-evaluation means, analytic vs BO) and the regret in exact log expected cost,
  ``log E[J](L_BO) - log E[J](L*)`` (computed from the state-covariance recursion, no noise);
- ``fig3_best_so_far.png``: the paper's Fig. 3, the mean over runs of the exact value
  ``log(E[J]/N)`` of the current recommendation after each evaluation, with the analytic line;
  ``fig3_regret.png``: the same as regret on a log scale (median and quartiles);
- ``fig4_one_run.png``: the paper's Fig. 4 for the first run: observed values with the 95%
  band the model predicted at each chosen gain before evaluating it, and the analytic line;
- ``fig3_curves.csv``, ``fig4_one_run.csv``: the plotted numbers; ``summary.json``: settings,
  wall time, per-run results.

Runs are independent and run in parallel processes (``--workers``, default all cores).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import multiprocessing
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np

from gaitbo.lab import run_command

__all__ = ["add_parser", "run", "main", "run_one", "PAPER_TABLE1"]

#: Table 1 of the paper (their matrices, which are not published, so compare gaps).
PAPER_TABLE1 = {"analytic": (-5.57, 0.01), "bo": (-5.54, 0.01)}

LENGTHSCALE_PRIOR = (0.5, 1.0)
"""Length-scale prior ``(median, log std)`` of ``gaitbo lqr``'s MAP fits (``--lengthscale-prior``):
the wide prior docs/lqr.md was measured with. The engine's default for a noisy objective is
``(0.3, 0.5)`` (docs/design/priors.md, "The length-scale prior"; measured there with the
engine's other defaults, not with ``gaitbo lqr``'s Matérn-5/2 and log-log tail)."""

# Streams of the seed sequence of one run (see `_seeds`).
_STREAM_EVALS, _STREAM_TEST_BO, _STREAM_TEST_ANALYTIC, _STREAM_OPTIMIZER = 0, 1, 2, 3


def _seeds(seed: int, run: int, stream: int, n: int) -> np.ndarray:
    """``n`` distinct-looking uint64 seeds for (base seed, run, stream), reproducible."""
    return np.random.SeedSequence([seed, run, stream]).generate_state(n, dtype=np.uint64)


def run_one(
    run: int,
    seed: int,
    n_evals: int,
    n_init: int,
    n_test: int,
    options: dict[str, Any],
) -> dict[str, Any]:
    """One independent BO run on the default :class:`~gaitbo.problems.StochasticLQR`.

    ``options`` are extra :class:`~gaitbo.BayesOpt` keywords (e.g. ``output_transform``).
    Returns plain Python data (picklable, JSON-friendly): the recommendation, its exact regret,
    the test means, the per-evaluation curves.
    """
    from gaitbo import BayesOpt
    from gaitbo.problems import StochasticLQR

    t0 = time.perf_counter()
    p = StochasticLQR()
    f_opt = p.f_opt
    bo_seed = int(_seeds(seed, run, _STREAM_OPTIMIZER, 1)[0] >> np.uint64(33))
    eval_seeds = _seeds(seed, run, _STREAM_EVALS, n_evals)
    opt = BayesOpt(p.bounds, n_init=n_init, seed=bo_seed, **options)
    observed, pred_mean, pred_std, sources, ask_times = [], [], [], [], []
    lower95, upper95 = [], []
    rec_value, rec_post_mean, best_observed = [], [], []
    true_values = []
    for k in range(n_evals):
        x = opt.ask()
        h = opt.history[-1]
        y = p.evaluate(x, seed=int(eval_seeds[k]))
        opt.tell(x, y)
        observed.append(y)
        pred_mean.append(float(h.get("mean", math.nan)))
        pred_std.append(float(h.get("std", math.nan)))
        lower95.append(float(h.get("lower95", math.nan)))
        upper95.append(float(h.get("upper95", math.nan)))
        sources.append(h["source"])
        ask_times.append(h["ask_time"])
        true_values.append(p.expected_log_cost(x))
        xr, mr, _ = opt.recommend()
        rec_value.append(p.expected_log_cost(xr))
        rec_post_mean.append(mr)
        best_observed.append(min(observed))
    x_rec, mean_rec, std_rec = opt.recommend()
    test_bo = p.evaluate_many(
        np.tile(x_rec, (n_test, 1)), _seeds(seed, run, _STREAM_TEST_BO, n_test)
    )
    theta_star = p.optimal_theta()
    test_star = p.evaluate_many(
        np.tile(theta_star, (n_test, 1)), _seeds(seed, run, _STREAM_TEST_ANALYTIC, n_test)
    )
    true_arr = np.asarray(true_values)
    i_obs = int(np.argmin(observed))
    bo_steps = [t for t, s in zip(ask_times, sources) if s == "bo"]
    return {
        "run": run,
        "bo_seed": bo_seed,
        "x_rec": [float(v) for v in x_rec],
        "posterior_mean": float(mean_rec),
        "posterior_std": float(std_rec),
        "exact_value": float(p.expected_log_cost(x_rec)),
        "regret": float(p.expected_log_cost(x_rec) - f_opt),
        "regret_best_evaluated": float(true_arr.min() - f_opt),
        "regret_best_observed": float(true_arr[i_obs] - f_opt),
        "test_mean_bo": float(np.mean(test_bo)),
        "test_std_bo": float(np.std(test_bo, ddof=1)) if n_test > 1 else math.nan,
        "test_mean_analytic": float(np.mean(test_star)),
        "test_std_analytic": float(np.std(test_star, ddof=1)) if n_test > 1 else math.nan,
        "n_stable_evaluated": int(np.sum([p.spectral_radius(x) < 1.0 for x in opt.X])),
        "median_ask_ms": float(np.median(bo_steps) * 1e3) if bo_steps else math.nan,
        "max_ask_ms": float(np.max(bo_steps) * 1e3) if bo_steps else math.nan,
        "wall_s": time.perf_counter() - t0,
        "curves": {
            "observed": [float(v) for v in observed],
            "pred_mean": pred_mean,
            "pred_std": pred_std,
            "lower95": lower95,
            "upper95": upper95,
            "source": sources,
            "recommended_exact": [float(v) for v in rec_value],
            "recommended_posterior_mean": [float(v) for v in rec_post_mean],
            "best_observed": [float(v) for v in best_observed],
        },
    }


def _run_one_star(job: tuple[Any, ...]) -> dict[str, Any]:
    return run_one(*job)


def _stats(v: Sequence[float]) -> dict[str, float]:
    a = np.asarray(v, dtype=float)
    return {
        "mean": float(a.mean()),
        "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
        "median": float(np.median(a)),
        "min": float(a.min()),
        "max": float(a.max()),
        "q25": float(np.percentile(a, 25)),
        "q75": float(np.percentile(a, 75)),
    }


def _table1(results: list[dict[str, Any]], f_opt: float) -> dict[str, Any]:
    analytic = _stats([r["test_mean_analytic"] for r in results])
    bo = _stats([r["test_mean_bo"] for r in results])
    gap = _stats([r["test_mean_bo"] - r["test_mean_analytic"] for r in results])
    return {
        "f_opt_exact": f_opt,
        "analytic": analytic,
        "bo": bo,
        "gap_bo_minus_analytic": gap,
        "regret_exact": _stats([r["regret"] for r in results]),
        "regret_best_evaluated": _stats([r["regret_best_evaluated"] for r in results]),
        "paper": {
            "analytic_mean": PAPER_TABLE1["analytic"][0],
            "analytic_std": PAPER_TABLE1["analytic"][1],
            "bo_mean": PAPER_TABLE1["bo"][0],
            "bo_std": PAPER_TABLE1["bo"][1],
            "gap": PAPER_TABLE1["bo"][0] - PAPER_TABLE1["analytic"][0],
        },
        "runs": len(results),
    }


def _write_tables(out: str, t: dict[str, Any], n_test: int) -> None:
    with open(os.path.join(out, "table1.json"), "w") as fh:
        json.dump(t, fh, indent=2)
    a, b, g, r = t["analytic"], t["bo"], t["gap_bo_minus_analytic"], t["regret_exact"]
    pa, pb = PAPER_TABLE1["analytic"], PAPER_TABLE1["bo"]
    with open(os.path.join(out, "table1.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["row", "mean", "std", "median", "min", "max", "paper_mean", "paper_std"])
        w.writerow(["analytic", a["mean"], a["std"], a["median"], a["min"], a["max"], *pa])
        w.writerow(["bo", b["mean"], b["std"], b["median"], b["min"], b["max"], *pb])
        w.writerow(
            [
                "gap_bo_minus_analytic",
                g["mean"],
                g["std"],
                g["median"],
                g["min"],
                g["max"],
                pb[0] - pa[0],
                "",
            ]
        )
        w.writerow(
            [
                "regret_exact_log_expected_cost",
                r["mean"],
                r["std"],
                r["median"],
                r["min"],
                r["max"],
                "",
                "",
            ]
        )
    lines = [
        f"Table 1 ({t['runs']} runs; mean ± std over runs of the {n_test}-evaluation means "
        "of f = log(J/N))",
        "",
        "| | ours | paper |",
        "|---|---|---|",
        f"| analytic L* | {a['mean']:.4f} ± {a['std']:.4f} | {pa[0]:.2f} ± {pa[1]:.2f} |",
        f"| BO | {b['mean']:.4f} ± {b['std']:.4f} | {pb[0]:.2f} ± {pb[1]:.2f} |",
        f"| gap BO − analytic | {g['mean']:.4f} ± {g['std']:.4f} | {pb[0] - pa[0]:.2f} |",
        "",
        "Regret in exact log expected cost, log E[J](L_BO) − log E[J](L*): "
        f"mean {r['mean']:.4f}, median {r['median']:.4f}, std {r['std']:.4f}, "
        f"min {r['min']:.4f}, max {r['max']:.4f}.",
        "",
    ]
    with open(os.path.join(out, "table1.md"), "w") as fh:
        fh.write("\n".join(lines))


def _figures(out: str, results: list[dict[str, Any]], f_opt: float, n_init: int) -> None:
    """Figs. 3 and 4 in the figure style of :mod:`gaitbo.plotting`, and their numbers as CSV."""
    from gaitbo.plotting import (
        BAND_LABELS,
        BLUE,
        GREEN,
        GREY,
        RED,
        WIDTH,
        legend_below,
        plot_best_so_far,
        save,
        style,
    )

    rec = np.asarray([r["curves"]["recommended_exact"] for r in results])
    n_evals = rec.shape[1]
    # The first recommendations are unstable gains (values in the hundreds): the main panel
    # zooms on the end, the overview above it shows every evaluation on the full range.
    mean_curve = rec.mean(axis=0)
    late = mean_curve[n_init + (n_evals - n_init) // 5 :]
    top = float(late.max()) if late.size else float(mean_curve[-1])
    zoom = (f_opt - 0.1, min(max(top + 0.1, f_opt + 0.3), f_opt + 3.0))
    fig = plot_best_so_far(
        rec,
        None,
        reference=f_opt,
        reference_label=r"analytic optimum $\log(E[J](L^*)/N)$",
        ylabel=r"$\log(E[J]/N)$ of the recommendation",
        title=f"Stochastic LQR: {len(results)} runs ({n_init} random + {n_evals - n_init} BO), "
        "all evaluations",
        overview=True,
        ylim=zoom,
        marker=n_init + 0.5,
        marker_label=f"end of the {n_init} random gains",
    )
    save(fig, os.path.join(out, "fig3_best_so_far.png"))

    regret = np.maximum(rec - f_opt, 1e-6)
    it = np.arange(1, n_evals + 1)
    with style() as plt:
        fig, ax = plt.subplots(figsize=(WIDTH, 3.8))
        lo, med, hi = np.percentile(regret, [25, 50, 75], axis=0)
        ax.fill_between(it, lo, hi, color=BLUE, alpha=0.25, lw=0, label=BAND_LABELS["quartiles"])
        ax.plot(it, med, color=BLUE, lw=1.5, label=f"median over {len(results)} runs")
        ax.plot(it, regret.mean(axis=0), color=RED, lw=1.2, label=f"mean over {len(results)} runs")
        ax.axhline(0.05, color=GREEN, ls="--", lw=1.2, label="acceptance: regret 0.05")
        ax.axvline(
            n_init + 0.5, color=GREY, ls=":", lw=1.2, label=f"end of the {n_init} random gains"
        )
        ax.set_yscale("log")
        ax.set_xlabel("evaluation")
        ax.set_ylabel(r"regret $\log E[J](L_{rec}) - \log E[J](L^*)$")
        ax.set_title("Stochastic LQR: regret of the recommendation")
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        legend_below(ax)
        save(fig, os.path.join(out, "fig3_regret.png"))
        plt.close(fig)
    plt.close("all")

    with open(os.path.join(out, "fig3_curves.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["evaluation", "mean", "median", "q25", "q75", "mean_regret", "median_regret"])
        mean = rec.mean(axis=0)
        q25, q50, q75 = np.percentile(rec, [25, 50, 75], axis=0)
        for k in range(n_evals):
            w.writerow([k + 1, mean[k], q50[k], q25[k], q75[k], mean[k] - f_opt, q50[k] - f_opt])

    c = results[0]["curves"]
    y = np.asarray(c["observed"])
    lo95 = np.asarray(c["lower95"])
    hi95 = np.asarray(c["upper95"])
    init = np.asarray([s == "init" for s in c["source"]])
    fig4_one_run(
        y, lo95, hi95, init, f_opt, results[0]["run"], os.path.join(out, "fig4_one_run.png")
    )
    with open(os.path.join(out, "fig4_one_run.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["evaluation", "source", "observed", "pred_median", "lower95", "upper95"])
        for k in range(len(y)):
            w.writerow([k + 1, c["source"][k], y[k], c["pred_mean"][k], lo95[k], hi95[k]])


#: Zoom of Fig. 4's lower panel around the analytic optimum ``f*``: ``(f* - 0.6, f* + 1.4)``.
FIG4_ZOOM = (-0.6, 1.4)


def fig4_one_run(
    y: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    init: np.ndarray,
    f_opt: float,
    run: int,
    path: str | None,
) -> Any:
    """The paper's Fig. 4 for one run: the observed ``f`` of every evaluation, with the band of
    the latent mean value the model predicted before it (``lower``/``upper``, the engine's
    exact 95% band through the output transform; no measurement noise).

    Top: every observation on a linear axis (no band: early bands reach 10^7), the zoomed
    region shaded. Bottom: the zoom around ``f_opt`` (:data:`FIG4_ZOOM`), each band its own
    bar clipped to the panel, observations beyond the panel as triangles on its edge (counted
    in the legend).
    """
    from gaitbo.plotting import GREEN, RED, WIDTH, plot_predicted_band, save, style

    zoom = (f_opt + FIG4_ZOOM[0], f_opt + FIG4_ZOOM[1])
    it = np.arange(1, len(y) + 1)
    with style() as plt:
        fig, (ax1, ax2) = plt.subplots(
            2, 1, figsize=(WIDTH, 6.6), sharex=True, gridspec_kw={"height_ratios": [1, 2.2]}
        )
        ax1.plot(it, y, "o", color=RED, ms=2.5, label="observed $f$")
        ax1.axhspan(*zoom, color="0.85", zorder=0, label="region shown below")
        ax1.axhline(f_opt, color=GREEN, ls="--", lw=1.2)
        ax1.set_ylabel(r"$f = \log(J/N)$")
        ax1.set_title(f"Stochastic LQR, run {run}: every evaluation (linear axis)")
        ax1.legend(loc="upper right", fontsize=8, frameon=True)
        mean = np.where(np.isfinite(lower) & np.isfinite(upper), 0.5 * (lower + upper), np.nan)
        plot_predicted_band(
            y,
            mean,
            np.zeros_like(y),
            None,
            lower=np.where(init, np.nan, lower),
            upper=np.where(init, np.nan, upper),
            band="latent",
            reference=f_opt,
            reference_label=r"analytic optimum $\log(E[J](L^*)/N)$",
            ylabel=r"$f = \log(J/N)$",
            observed_label="observed $f$",
            title="zoom on the optimum: the band each evaluation was predicted with",
            highlight=init,
            highlight_label=f"random initial gains ({int(init.sum())})",
            ylim=zoom,
            ax=ax2,
        )
        save(fig, path)
        plt.close(fig)
    return fig


def _positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"need an integer >= 1, got {text}")
    return v


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``lqr`` subcommand on an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "lqr",
        help="stochastic LQR proof of concept: the paper's Table 1, Figs. 3 and 4",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("--runs", type=_positive_int, default=None, help="independent runs (50)")
    p.add_argument(
        "--evals",
        type=_positive_int,
        default=None,
        help="evaluations per run, initial ones included (215 = 15 + 200)",
    )
    p.add_argument("--n-init", type=int, default=None, help="uniform random gains first (15)")
    p.add_argument(
        "--n-test",
        type=_positive_int,
        default=100,
        help="evaluations of each recommended gain and of L* (100)",
    )
    p.add_argument("--seed", type=int, default=0, help="base seed of every run (0)")
    p.add_argument("--out", default=os.path.join("results", "lqr"), help="output folder")
    p.add_argument(
        "--quick",
        action="store_true",
        help="a CI-sized run: 4 runs x 40 evaluations (unless given explicitly)",
    )
    p.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="parallel processes (default: all cores)",
    )
    p.add_argument(
        "--output-transform",
        default="log-log-tail",
        help="BayesOpt output_transform (default log-log-tail; see docs/lqr.md)",
    )
    p.add_argument("--kappa-scale", type=float, default=None, help="BayesOpt kappa_scale (nu)")
    p.add_argument(
        "--kernel",
        default="matern52",
        help="BayesOpt kernel (default matern52; the paper uses se_ard, see docs/lqr.md)",
    )
    p.add_argument(
        "--direct-evals-per-dim",
        type=_positive_int,
        default=500,
        help="BayesOpt direct_evals_per_dim (default 500; the engine's default is 250)",
    )
    p.add_argument(
        "--lbfgs-starts",
        type=_positive_int,
        default=10,
        help="BayesOpt lbfgs_starts (default 10; the engine's default is 5)",
    )
    p.add_argument(
        "--lengthscale-prior",
        type=_prior_pair,
        default=LENGTHSCALE_PRIOR,
        metavar="MEDIAN,LOG_STD",
        help="BayesOpt lengthscale_prior (default 0.5,1: the wide prior docs/lqr.md was "
        "measured with; the engine's default for a noisy objective is 0.3,0.5)",
    )
    p.set_defaults(func=run)
    return p


def _prior_pair(text: str) -> tuple[float, float]:
    """``"0.5,1"`` -> ``(0.5, 1.0)``: median and log std, both finite and > 0 (checked by the
    engine's own ``lengthscale_prior`` setting)."""
    from gaitbo import Config

    try:
        pair = [float(v) for v in text.split(",")]
        Config(lengthscale_prior=pair)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"need MEDIAN,LOG_STD (two finite numbers > 0), got {text!r}"
        ) from None
    return (pair[0], pair[1])


def run(args: argparse.Namespace) -> int:
    """Run the experiment described by parsed ``args`` (see :func:`add_parser`)."""
    from gaitbo import __version__
    from gaitbo.problems import StochasticLQR

    runs = args.runs if args.runs is not None else (4 if args.quick else 50)
    n_evals = args.evals if args.evals is not None else (40 if args.quick else 215)
    n_init = args.n_init if args.n_init is not None else 15
    if not 0 <= n_init <= n_evals:
        raise ValueError(f"--n-init: need 0 <= n_init <= evals = {n_evals}, got {n_init}")
    if args.seed < 0:
        raise ValueError(f"--seed: need an integer >= 0, got {args.seed}")
    workers = args.workers or os.cpu_count() or 1
    options: dict[str, Any] = {
        "output_transform": args.output_transform,
        "direct_evals_per_dim": args.direct_evals_per_dim,
        "lbfgs_starts": args.lbfgs_starts,
        "kernel": args.kernel,
        "lengthscale_prior": list(args.lengthscale_prior),
    }
    if args.kappa_scale is not None:
        options["kappa_scale"] = args.kappa_scale
    # Validate the options once here, so that a typo fails before any process starts.
    from gaitbo import BayesOpt

    BayesOpt([(0.0, 1.0)], seed=0, **options)
    os.makedirs(args.out, exist_ok=True)
    f_opt = StochasticLQR().f_opt
    print(
        f"gaitbo lqr: {runs} runs x {n_evals} evaluations ({n_init} random), "
        f"{workers} workers, options {options}",
        flush=True,
    )
    t0 = time.perf_counter()
    jobs = [(r, args.seed, n_evals, n_init, args.n_test, options) for r in range(runs)]
    results: list[dict[str, Any]] = []
    if workers == 1:
        for j in jobs:
            results.append(_run_one_star(j))
            _report(results[-1], len(results), runs)
    else:
        # "spawn": fresh interpreters, no fork of a process that may hold Rust thread pools.
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(workers, runs), mp_context=ctx) as ex:
            futures = [ex.submit(_run_one_star, j) for j in jobs]
            for fut in as_completed(futures):
                results.append(fut.result())
                _report(results[-1], len(results), runs)
    wall = time.perf_counter() - t0
    results.sort(key=lambda r: r["run"])
    table = _table1(results, f_opt)
    _write_tables(args.out, table, args.n_test)
    _figures(args.out, results, f_opt, n_init)
    summary = {
        "command": " ".join(["gaitbo", "lqr", *args.argv])
        if hasattr(args, "argv")
        else " ".join(sys.argv),
        "gaitbo": __version__,
        "settings": {
            "runs": runs,
            "evals": n_evals,
            "n_init": n_init,
            "n_test": args.n_test,
            "seed": args.seed,
            "workers": workers,
            "options": options,
            "quick": bool(args.quick),
        },
        "wall_time_s": wall,
        "cpu_count": os.cpu_count(),
        "f_opt_exact": f_opt,
        "regret_exact": table["regret_exact"],
        "regret_best_evaluated": table["regret_best_evaluated"],
        "median_ask_ms": float(np.median([r["median_ask_ms"] for r in results])),
        "max_ask_ms": float(np.max([r["max_ask_ms"] for r in results])),
        "per_run": [{k: v for k, v in r.items() if k != "curves"} for r in results],
    }
    with open(os.path.join(args.out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    r = table["regret_exact"]
    with open(os.path.join(args.out, "table1.md")) as fh:
        print(fh.read())
    print(
        f"gaitbo lqr: wall time {wall:.1f} s; regret mean {r['mean']:.4f} median "
        f"{r['median']:.4f}; results in {args.out}",
        flush=True,
    )
    return 0


def _report(r: dict[str, Any], done: int, total: int) -> None:
    print(
        f"  run {r['run']:3d} ({done}/{total}): regret {r['regret']:.4f}, "
        f"test mean {r['test_mean_bo']:.4f}, {r['wall_s']:.1f} s",
        flush=True,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """``gaitbo lqr`` on its own: ``main(["--quick", "--out", path])``."""
    parser = argparse.ArgumentParser(prog="gaitbo")
    sub = parser.add_subparsers(dest="command")
    add_parser(sub)
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(["lqr", *argv])
    args.argv = argv
    return run_command(args.func, args, "lqr")


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
