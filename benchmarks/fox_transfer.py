"""Fox transfer experiment (paper Sections 1 and 2.1, Algorithm 1 lines 1-2).

Per seed: optimize the nominal robot (GP-UCB, ``--source-evals`` evaluations), then change
the hardware and re-optimize for ``--evals`` evaluations in four ways:

``scratch``
    3 uniform random initial gaits, then GP-UCB: nothing re-used.
``old data``
    the old journal's (X, y) told to the model as ``prior_data`` (Algorithm 1 line 1), no
    random initial gaits. The old y were measured on the *old* robot, so they are biased
    after the change; the model only learns that from new evaluations.
``old model``
    the old model's fitted hyperparameters (Algorithm 1 line 2: the prior over functions)
    and the initial design = the old run's 3 best gaits by posterior mean, re-measured on the
    new robot; no old y enters the model.
``old data + model``
    both: old (X, y) as prior data and the old hyperparameters as the fit's start.

Hardware changes (``--change``): ``knee`` = the left knee motor replaced by a weaker one
(gain 0.6, extra 0.05 N m dry friction), ``floor`` = floor friction 0.35 instead of 0.9.

Each curve is the best observed speed so far on the changed robot; the final recommended
gait of each method is assessed on fresh noise (20 runs of 12 s).

    python benchmarks/fox_transfer.py --out results/bench/fox   # ~10 min on 2 cores
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

CHANGES = {
    "knee": {"motor_gain": [1.0, 0.6, 1.0, 1.0], "motor_friction": [0.0, 0.05, 0.0, 0.0]},
    "floor": {"friction": 0.35},
}
METHODS = ("scratch", "old data", "old model", "old data + model")


def assess(x, options, n_runs=20) -> float:
    from gaitbo.experiments.fox import ASSESS_SEED, check_gait

    walk = check_gait(x, duration=12.0, n_seeds=n_runs, options=options, base_seed=ASSESS_SEED)
    return walk["mean_speed"]


def one_seed(seed: int, change: str, source_evals: int, evals: int) -> dict:
    from gaitbo.experiments.fox import run_bo

    opts = CHANGES[change]
    src, recs = run_bo(evals=source_evals, seed=seed, n_init=3)
    X_old, y_old = src.X, src.y
    theta = src._core.state()["log_hyperparameters"]
    mu_old = src.predict(X_old, return_std=False)
    top3 = X_old[np.argsort(mu_old)[:3]]
    x_src = src.recommend()[0]
    out = {
        "seed": seed,
        "source_recommended_nominal": assess(x_src, {}),
        "source_recommended_changed": assess(x_src, opts),
        "methods": {},
    }
    # New noise after the change: seeds offset from the source run's.
    tseed = seed + 5000
    for m in METHODS:
        kw: dict = {}
        if m == "scratch":
            kw = {"n_init": 3}
        elif m == "old data":
            kw = {"n_init": 0, "prior_data": (X_old, y_old)}
        elif m == "old model":
            kw = {"n_init": 0, "initial_points": top3, "hyperparameters": theta}
        else:
            kw = {"n_init": 0, "prior_data": (X_old, y_old), "hyperparameters": theta}
        t0 = time.perf_counter()
        opt, r = run_bo(evals=evals, seed=tseed, options=opts, **kw)
        sp = np.array([q["speed"] for q in r])
        x_rec = opt.recommend()[0]
        out["methods"][m] = {
            "curve": np.maximum.accumulate(sp).tolist(),
            "speeds": sp.tolist(),
            "recommended_speed": assess(x_rec, opts),
            "best_observed_assessed": assess(r[int(np.argmax(sp))]["x"], opts),
            "time_s": time.perf_counter() - t0,
        }
    return out


def first_reaching(curve, level):
    idx = np.nonzero(np.asarray(curve) >= level)[0]
    return int(idx[0]) + 1 if idx.size else None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--source-evals", type=int, default=100)
    ap.add_argument("--evals", type=int, default=40)
    ap.add_argument("--change", choices=sorted(CHANGES), default="knee")
    ap.add_argument("--level", type=float, default=0.4, help="'good gait' speed, m/s")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("results/bench/fox"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as ex:
        futs = [
            ex.submit(one_seed, s, args.change, args.source_evals, args.evals)
            for s in range(args.seeds)
        ]
        rows = []
        for f in futs:
            rows.append(f.result())
            r = rows[-1]
            print(
                f"seed {r['seed']}: "
                + ", ".join(
                    f"{m} best {v['curve'][-1]:.3f} rec {v['recommended_speed']:.3f}"
                    for m, v in r["methods"].items()
                ),
                flush=True,
            )
    wall = time.perf_counter() - t0
    name = f"fox_transfer_{args.change}"
    summary = {}
    for m in METHODS:
        curves = np.array([r["methods"][m]["curve"] for r in rows])
        reach = [first_reaching(c, args.level) for c in curves]
        summary[m] = {
            "mean_curve": curves.mean(0).tolist(),
            "evals_to_level": reach,
            "median_evals_to_level": (
                float(np.median([e if e is not None else np.inf for e in reach]))
            ),
            "reached": int(sum(e is not None for e in reach)),
            "best_after_10": float(curves[:, min(9, curves.shape[1] - 1)].mean()),
            "best_final": float(curves[:, -1].mean()),
            "recommended_assessed": float(
                np.mean([r["methods"][m]["recommended_speed"] for r in rows])
            ),
        }
    result = {
        "settings": vars(args) | {"out": str(args.out), "change_options": CHANGES[args.change]},
        "wall_time_s": wall,
        "rows": rows,
        "summary": summary,
        "source_recommended_nominal": float(
            np.mean([r["source_recommended_nominal"] for r in rows])
        ),
        "source_recommended_changed": float(
            np.mean([r["source_recommended_changed"] for r in rows])
        ),
    }
    (args.out / f"{name}.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [
        f"Change `{args.change}` ({CHANGES[args.change]}), {len(rows)} seeds, source "
        f"{args.source_evals} evaluations on the nominal robot, {args.evals} after the change. "
        f"The source run's recommended gait: {result['source_recommended_nominal']:.3f} m/s "
        f"nominal, {result['source_recommended_changed']:.3f} m/s after the change (assessed).",
        "",
        f"| method | seeds reaching {args.level} m/s | median evaluations to {args.level} m/s | "
        "best after 10 (mean) | best after "
        f"{args.evals} (mean) | recommended gait, assessed (mean) |",
        "|---|---|---|---|---|---|",
    ]
    for m, s in summary.items():
        lines.append(
            f"| {m} | {s['reached']}/{len(rows)} | {s['median_evals_to_level']:g} | "
            f"{s['best_after_10']:.3f} | {s['best_final']:.3f} | {s['recommended_assessed']:.3f} |"
        )
    lines.append(f"\nWall time {wall:.0f} s with {args.workers} workers.")
    (args.out / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    from gaitbo.plotting import plot_best_so_far

    plot_best_so_far(
        np.array([[r["methods"][m]["curve"] for r in rows] for m in METHODS]),
        args.out / f"{name}.png",
        reference=result["source_recommended_nominal"],
        reference_label="old recommended gait on the old robot",
        ylabel="best observed speed so far (m/s)",
        labels=list(METHODS),
        title=f"Fox after a hardware change ({args.change}): re-optimizing, {len(rows)} seeds",
    )
    return 0


if __name__ == "__main__":
    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    raise SystemExit(main())
