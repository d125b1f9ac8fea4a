"""RMP benchmark: BO of the primitive weights vs the classical LWR fit.

Per seed (the seed of the demonstration noise and of BO): the paper's demonstration, the LWR
and least-squares fits of each trajectory, BO with ``--evals`` evaluations per trajectory
(three 5-D problems) and the joint 15-D BO with ``3 * --evals``, each scored by the imitation
error of eq. 12 (mean squared error over the samples, rad^2, against the noisy demonstration
and against the noise-free reference), and the biped walk (``--max-steps``) on the BO weights.

    python benchmarks/rmp_bo_vs_lwr.py --seeds 10 --out results/bench/rmp

Writes ``rmp_bo_vs_lwr.json`` and ``rmp_bo_vs_lwr.md`` (the table of docs/rmp.md) to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def one_seed(seed: int, evals: int, max_steps: int) -> dict:
    from gaitbo import rmp
    from gaitbo.experiments.rmp import bounds_from_lwr, optimize_weights

    t0 = time.perf_counter()
    demo = rmp.demonstration(seed)
    w_lwr = rmp.fit_demo(demo, method="lwr")
    w_ls = rmp.fit_demo(demo, method="least_squares")
    bounds = [bounds_from_lwr(w_lwr[c]) for c in range(3)]

    def errs(w):
        return [rmp.imitation_error(demo, c, w[c]) for c in range(3)]

    def clean(w):
        return [rmp.imitation_error(demo, c, w[c], clean=True) for c in range(3)]

    lwr = errs(w_lwr)
    per, first_hit = [], []
    for c in range(3):
        r = optimize_weights(demo, [c], bounds[c], evals, seed * 10 + c)
        per.append(r["weights"][0])
        best = np.minimum.accumulate(r["mse"])
        hit = np.nonzero(best <= 1.5 * lwr[c])[0]
        first_hit.append(int(hit[0]) + 1 if hit.size else None)
    w_bo = np.asarray(per)
    j = optimize_weights(demo, [0, 1, 2], np.vstack(bounds), 3 * evals, seed * 10 + 3)
    w_joint = j["weights"]
    wk = rmp.walk(demo, w_bo, max_steps=max_steps)
    wk_joint = rmp.walk(demo, w_joint, max_steps=max_steps)
    wk_lwr = rmp.walk(demo, w_lwr, max_steps=max_steps)
    bo, jt = errs(w_bo), errs(w_joint)
    return {
        "seed": seed,
        "lwr": lwr,
        "least_squares": errs(w_ls),
        "bo_per_joint": bo,
        "bo_joint": jt,
        "ratio_per_joint": [b / e for b, e in zip(bo, lwr)],
        "ratio_joint_mean": float(np.mean(jt) / np.mean(lwr)),
        "first_eval_within_1.5x_lwr": first_hit,
        "clean": {
            "lwr": clean(w_lwr),
            "least_squares": clean(w_ls),
            "bo_per_joint": clean(w_bo),
            "bo_joint": clean(w_joint),
        },
        "walk_steps": {
            "bo_per_joint": wk["steps"],
            "bo_joint": wk_joint["steps"],
            "lwr": wk_lwr["steps"],
        },
        "walk_fell": {
            "bo_per_joint": wk["fell"],
            "bo_joint": wk_joint["fell"],
            "lwr": wk_lwr["fell"],
        },
        "walk_distance_bo": wk["distance"],
        "wall_time": time.perf_counter() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--evals", type=int, default=50)
    ap.add_argument("--max-steps", type=int, default=30)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=os.path.join("results", "bench", "rmp"))
    a = ap.parse_args()
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(one_seed, range(a.seeds), [a.evals] * a.seeds, [a.max_steps] * a.seeds))
    wall = time.perf_counter() - t0
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "rmp_bo_vs_lwr.json").write_text(
        json.dumps({"rows": rows, "wall_time": wall, "args": vars(a)}, indent=2)
    )
    f = lambda v: f"{1e4 * v:.2f}"  # noqa: E731
    lines = [
        "| seed | LWR mse (L, R, T) | LS mse | BO per-joint mse | ratio BO/LWR "
        "| first eval <= 1.5x LWR | BO joint mse | joint ratio | steps (BO, joint, LWR) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['seed']} | {', '.join(map(f, r['lwr']))} | "
            f"{', '.join(map(f, r['least_squares']))} | {', '.join(map(f, r['bo_per_joint']))} | "
            f"{', '.join(f'{x:.2f}' for x in r['ratio_per_joint'])} | "
            f"{', '.join(str(x) for x in r['first_eval_within_1.5x_lwr'])} | "
            f"{', '.join(map(f, r['bo_joint']))} | {r['ratio_joint_mean']:.2f} | "
            f"{r['walk_steps']['bo_per_joint']}, {r['walk_steps']['bo_joint']}, "
            f"{r['walk_steps']['lwr']} |"
        )
    ratios = np.array([r["ratio_per_joint"] for r in rows])
    jr = np.array([r["ratio_joint_mean"] for r in rows])
    lines += [
        "",
        f"mse in 1e-4 rad^2 (the noise variance is {1e4 * np.radians(1.0) ** 2:.2f}e-4). "
        f"Per-joint ratio BO/LWR: median {np.median(ratios):.2f}, worst {ratios.max():.2f}; "
        f"joint (15-D) ratio: median {np.median(jr):.2f}, worst {jr.max():.2f}. "
        f"Walks of {a.max_steps} steps without a fall (BO per-joint): "
        f"{sum(r['walk_steps']['bo_per_joint'] >= a.max_steps for r in rows)}/{len(rows)}. "
        f"Wall time {wall:.0f} s with {a.workers} workers.",
    ]
    (out / "rmp_bo_vs_lwr.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
