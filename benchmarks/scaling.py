"""Scaling study of the engine: time per ``ask`` against the number of observations.

For each n in ``--sizes`` (default 50, 100, 200, 500, 1000, 2000) in d = 8, an optimizer
(:class:`gaitbo.BayesOpt` without a journal) is told n - 1 uniform random points of a smooth
8-D test function and fitted once by its first ``ask``; then ``--reps`` times the asked point
is told and the next ``ask`` is timed. Two schedules are measured:

* ``refit every step`` (``refit_every=1, refit_growth=0``): every timed ask re-estimates the
  MAP hyperparameters (one warm-started L-BFGS-B run; O(n^3) per likelihood evaluation) and
  then searches the acquisition;
* ``between refits`` (``refit_every`` huge): the new observation extends the Cholesky factor
  in O(n^2) and only the acquisition search runs. With the schedule ``refit_growth=0.05``
  this is what most steps cost; its amortized cost is
  ``between + (refit - between) / k`` with ``k = max(1, ceil(0.05 (n - 1)))`` steps per refit,
  reported as a computed column.

The log-log slope of time against n is fitted by least squares over n >= 200 (the asymptotic
regime) and over all sizes. With ``--minimize`` it also runs ``gaitbo.minimize`` with its
default settings for 200 evaluations on the 8-D stochastic LQR and reports the median ask time
per iteration (objective time excluded).

With ``--schedule 0.05,0`` it instead compares refit schedules on the LQR experiment of
``docs/lqr.md`` (``gaitbo.experiments.lqr.run_one``: 15 random gains + 200 BO steps, the
experiment's settings or, with ``--schedule-options default``, the engine's defaults), one
``refit_growth`` value at a time over ``--schedule-runs`` runs: the regret of the
recommendation in exact log expected cost and the wall time per run.

Run (release build: ``maturin develop --release``)::

    python benchmarks/scaling.py --minimize --out results/scaling --img docs/img/scaling_ask.png
    python benchmarks/scaling.py --schedule 0.05,0 --schedule-runs 10

Writes ``scaling.md`` and ``scaling.json`` to ``--out`` and the figure to ``--img``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from typing import Any

import numpy as np

D = 8
REFIT_GROWTH = 0.05


def _objective(x: np.ndarray) -> float:
    """A smooth 8-D function on the unit cube (values of order 1)."""
    return float(
        math.sin(4.0 * x[0]) + 3.0 * (x[1] - 0.5) ** 2 + x[2] * x[3] + np.sum((x[4:] - 0.3) ** 2)
    )


def time_asks(n: int, refit_every: int, reps: int, seed: int = 7) -> dict[str, Any]:
    """Median wall time of ``reps`` asks at n observations (see the module docs)."""
    from gaitbo import BayesOpt

    rng = np.random.default_rng(seed + n)
    bounds = np.tile([0.0, 1.0], (D, 1))
    opt = BayesOpt(
        bounds, n_init=0, seed=1, journal=None, refit_every=refit_every, refit_growth=0.0
    )
    for _ in range(n - 1):
        x = rng.uniform(size=D)
        opt.tell(x, _objective(x))
    # The set-up fit is the first one, with random restarts; the timed refits that follow are
    # warm-started single-start fits (a full refit comes only every fifth refit). Every asked
    # point is told at once, so no pending point enters the next ask.
    t0 = time.perf_counter()
    x = opt.ask()
    setup = time.perf_counter() - t0
    times = []
    for _ in range(reps):
        opt.tell(x, _objective(x))
        t0 = time.perf_counter()
        x = opt.ask()
        times.append(time.perf_counter() - t0)
    return {"n": n, "median": statistics.median(times), "times": times, "setup_fit": setup}


def loglog_slope(ns: list[int], ts: list[float], n_min: int = 0) -> float:
    """Least-squares slope of log t against log n over the sizes n >= n_min."""
    pts = [(math.log(n), math.log(t)) for n, t in zip(ns, ts) if n >= n_min]
    if len(pts) < 2:
        return float("nan")
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def minimize_run(n_evals: int, seeds: list[int]) -> dict[str, Any]:
    """Median ask time per iteration of default ``gaitbo.minimize`` runs on the 8-D LQR."""
    import gaitbo
    from gaitbo.problems import StochasticLQR

    p = StochasticLQR()
    out = []
    for s in seeds:

        def f(x: np.ndarray, s: int = s, k: list[int] = [0]) -> float:  # noqa: B006
            k[0] += 1
            return float(p.evaluate(x, seed=1000 * s + k[0]))

        t0 = time.perf_counter()
        res = gaitbo.minimize(f, p.bounds, n_evals=n_evals, seed=s)
        wall = time.perf_counter() - t0
        asks = [h["ask_time"] for h in res.history]
        evals = [h.get("eval_time", 0.0) for h in res.history]
        out.append(
            {
                "seed": s,
                "median_ask": statistics.median(asks),
                "mean_ask": statistics.fmean(asks),
                "max_ask": max(asks),
                "wall": wall,
                "objective_time": sum(evals),
                "regret": float(p.expected_log_cost(res.x) - p.f_opt),
            }
        )
    return {"n_evals": n_evals, "runs": out}


def schedule_study(
    growths: list[float], runs: int, which: str, first_run: int = 0, warm: int = 0
) -> list[str]:
    """Regret and wall time of the LQR experiment per ``refit_growth`` (see the module docs)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    jobs = [(r, g, which, warm) for g in growths for r in range(first_run, first_run + runs)]
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1, mp_context=ctx) as ex:
        res = list(ex.map(_schedule_job, jobs))
    lines = [
        f"| `refit_growth` ({which} settings, `warm_refit_max_iter={warm}`, {runs} runs) "
        "| mean regret | median regret "
        "| wall per run |",
        "|---|---|---|---|",
    ]
    for g in growths:
        regs = [r[2] for r in res if r[1] == g]
        walls = [r[3] for r in res if r[1] == g]
        lines.append(
            f"| {g} | {statistics.fmean(regs):.4f} | {statistics.median(regs):.4f} "
            f"| {statistics.fmean(walls):.1f} s |"
        )
    # The runs share their random design and evaluation noise across the values compared, so
    # the per-run differences to the first value are the sharper comparison.
    base = {r[0]: r[2] for r in res if r[1] == growths[0]}
    for g in growths[1:]:
        diff = [r[2] - base[r[0]] for r in res if r[1] == g]
        se = statistics.stdev(diff) / math.sqrt(len(diff)) if len(diff) > 1 else math.nan
        lines.append(
            f"| paired: regret({g}) - regret({growths[0]}) | {statistics.fmean(diff):+.4f} "
            f"± {se:.4f} (s.e.) | | |"
        )
    lines.append("")
    lines.append("per run: " + ", ".join(f"({r[0]}, {r[1]}): {r[2]:.3f}" for r in res))
    return lines


def _schedule_job(job: tuple[int, float, str, int]) -> tuple[int, float, float, float]:
    from gaitbo.experiments.lqr import run_one

    run, growth, which, warm = job
    opts: dict[str, Any] = {"refit_growth": growth, "warm_refit_max_iter": warm}
    if which == "lqr":  # the experiment's defaults (docs/lqr.md)
        opts.update(
            output_transform="log-log-tail",
            direct_evals_per_dim=500,
            lbfgs_starts=10,
            kernel="matern52",
        )
    t0 = time.perf_counter()
    r = run_one(run, 0, 215, 15, 100, opts)
    return run, growth, float(r["regret"]), time.perf_counter() - t0


def _figure(rows: list[dict[str, Any]], path: str, slopes: dict[str, float]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ns = [r["n"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.loglog(
        ns,
        [r["refit"] for r in rows],
        "o-",
        color="#c0392b",
        label=f"refit every step (slope {slopes['refit']:.2f})",
    )
    ax.loglog(
        ns,
        [r["amortized"] for r in rows],
        "s--",
        color="#7f8c8d",
        label=f"refit_growth=0.05, amortized (slope {slopes['amortized']:.2f})",
    )
    ax.loglog(
        ns,
        [r["between"] for r in rows],
        "^-",
        color="#2471a3",
        label=f"between refits (slope {slopes['between']:.2f})",
    )
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.text(ns[0], 1.08, "1 s", fontsize=8)
    ax.set_xlabel("observations n (d = 8)")
    ax.set_ylabel("time per ask [s]")
    ax.set_title("gaitbo: one ask vs n (slopes fitted over n >= 200)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="50,100,200,500,1000,2000")
    ap.add_argument("--reps", type=int, default=3, help="timed asks per size and schedule")
    ap.add_argument("--out", default="results/scaling")
    ap.add_argument("--img", default=None, help="write the figure here (e.g. docs/img/...)")
    ap.add_argument("--minimize", action="store_true", help="also time 200-evaluation runs")
    ap.add_argument("--minimize-seeds", default="0,1,2")
    ap.add_argument("--schedule", default=None, help="compare these refit_growth values")
    ap.add_argument("--schedule-runs", type=int, default=10)
    ap.add_argument("--schedule-options", choices=("lqr", "default"), default="lqr")
    ap.add_argument("--schedule-first-run", type=int, default=0)
    ap.add_argument("--schedule-warm-iter", type=int, default=0, help="warm_refit_max_iter")
    args = ap.parse_args(argv)
    if args.schedule is not None:
        growths = [float(g) for g in args.schedule.split(",")]
        lines = schedule_study(
            growths,
            args.schedule_runs,
            args.schedule_options,
            args.schedule_first_run,
            args.schedule_warm_iter,
        )
        print("\n".join(lines))
        return 0
    sizes = [int(s) for s in args.sizes.split(",")]
    rows = []
    for n in sizes:
        r = time_asks(n, 1, args.reps)
        b = time_asks(n, 10**9, args.reps)
        k = max(1, math.ceil(REFIT_GROWTH * (n - 1)))
        amort = b["median"] + max(r["median"] - b["median"], 0.0) / k
        rows.append(
            {
                "n": n,
                "refit": r["median"],
                "between": b["median"],
                "k": k,
                "amortized": amort,
                "refit_times": r["times"],
                "between_times": b["times"],
            }
        )
        print(
            f"n={n}: refit {r['median']:.4f} s, between {b['median']:.4f} s, "
            f"amortized (k={k}) {amort:.4f} s",
            flush=True,
        )
    ns = [r["n"] for r in rows]
    slopes = {
        key: loglog_slope(ns, [r[key] for r in rows], 200)
        for key in rows[0]
        if key in ("refit", "between", "amortized")
    }
    slopes_all = {key: loglog_slope(ns, [r[key] for r in rows]) for key in slopes}
    lines = [
        "| n | ask, refit every step | ask, between refits | `refit_growth=0.05`: steps per "
        "refit k | amortized per ask |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['refit'] * 1e3:.1f} ms | {r['between'] * 1e3:.1f} ms | {r['k']} "
            f"| {r['amortized'] * 1e3:.1f} ms |"
        )
    lines.append(
        "| log-log slope, n >= 200 (all n) | "
        + " | ".join(
            f"{slopes[k]:.2f} ({slopes_all[k]:.2f})" if k != "k" else "—"
            for k in ("refit", "between", "k", "amortized")
        )
        + " |"
    )
    result: dict[str, Any] = {
        "rows": rows,
        "slopes_n_ge_200": slopes,
        "slopes_all": slopes_all,
        "load_before": os.getloadavg(),
    }
    if args.minimize:
        seeds = [int(s) for s in args.minimize_seeds.split(",")]
        m = minimize_run(200, seeds)
        result["minimize"] = m
        lines.append("")
        lines.append(
            "| `gaitbo.minimize` run, 8-D LQR, 200 evaluations, defaults | median ask | mean ask "
            "| max ask | wall (objective) | regret |"
        )
        lines.append("|---|---|---|---|---|---|")
        for run in m["runs"]:
            lines.append(
                f"| seed {run['seed']} | {run['median_ask'] * 1e3:.1f} ms "
                f"| {run['mean_ask'] * 1e3:.1f} ms | {run['max_ask'] * 1e3:.0f} ms "
                f"| {run['wall']:.1f} s ({run['objective_time']:.2f} s) | {run['regret']:.3f} |"
            )
    result["load_after"] = os.getloadavg()
    table = "\n".join(lines)
    print(table)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "scaling.md"), "w") as fh:
        fh.write(table + "\n")
    with open(os.path.join(args.out, "scaling.json"), "w") as fh:
        json.dump(result, fh, indent=1)
    if args.img:
        _figure(rows, args.img, slopes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
