"""Fox benchmark: BO vs random search vs HAND_TUNED over several seeds.

Per seed: GP-UCB with 3 random initial gaits and ``--evals`` evaluations of eq. 13 in total
(the ``gaitbo fox`` defaults), and uniform random search with the same budget and the same
evaluation noise seeds. Every chosen gait (BO's recommendation, i.e. the evaluated gait of
lowest posterior mean, and its best observed; random search's best observed) is then
*assessed* on fresh noise: the mean speed over ``--assess-runs`` 12-s runs with seeds no
optimization used, plus the paper's 2-minute walk on 5 seeds. The reference "best speed any
method finds with 2,000 evaluations" is random search with ``--ref-evals`` evaluations on
``--ref-seeds`` seeds (its 10 best observed gaits assessed, the best assessed kept), maxed
with every other assessed gait of this benchmark.

    python benchmarks/fox_bo_vs_random.py --out results/bench/fox   # ~15 min on 2 cores

Writes ``fox_bo_vs_random.{json,md,png}`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def assess(x, n_runs: int) -> dict:
    from gaitbo.experiments.fox import ASSESS_SEED, check_gait

    runs = check_gait(x, duration=12.0, n_seeds=n_runs, base_seed=ASSESS_SEED)
    walk = check_gait(x, duration=120.0, n_seeds=5)
    return {
        "speed": runs["mean_speed"],
        "falls_12s": runs["falls"],
        "walk_2min_speed": walk["mean_speed"],
        "walk_2min_falls": walk["falls"],
    }


def one_seed(seed: int, evals: int, n_runs: int, kappa_scale: float | None) -> dict:
    from gaitbo.experiments.fox import KAPPA_SCALE, run_baseline, run_bo

    t0 = time.perf_counter()
    ks = KAPPA_SCALE if kappa_scale is None else kappa_scale
    opt, recs = run_bo(evals=evals, seed=seed, n_init=3, kappa_scale=ks)
    t_bo = time.perf_counter() - t0
    x_rec = opt.recommend()[0]
    bo_speeds = np.array([r["speed"] for r in recs])
    x_best = recs[int(np.argmax(bo_speeds))]["x"]
    rnd = run_baseline("random", evals=evals, seed=seed)
    return {
        "seed": seed,
        "bo_time_s": t_bo,
        "bo_curve": np.maximum.accumulate(bo_speeds).tolist(),
        "random_curve": np.maximum.accumulate(rnd["speeds"]).tolist(),
        "bo_recommended": {"x": x_rec.tolist(), **assess(x_rec, n_runs)},
        "bo_best_observed": {
            "x": list(x_best),
            "observed": float(bo_speeds.max()),
            **assess(x_best, n_runs),
        },
        "random": {
            "x": rnd["best_x"],
            "observed": rnd["best_observed_speed"],
            **assess(rnd["best_x"], n_runs),
        },
    }


def reference(seed: int, evals: int, n_runs: int) -> dict:
    from gaitbo.experiments.fox import run_baseline

    # Seeds far from the benchmark's, so the reference does not replay its noise.
    rnd = run_baseline("random", evals=evals, seed=10_000 + seed)
    sp = np.array(rnd["speeds"])
    rng = np.random.default_rng([10_000 + seed, 7])
    from gaitbo import fox

    lo, hi = fox.BOUNDS[:, 0], fox.BOUNDS[:, 1]
    X = lo + rng.random((evals, 8)) * (hi - lo)  # the same draw as run_baseline's
    assert np.allclose(X[int(np.argmax(sp))], rnd["best_x"])
    top = np.argsort(-sp)[:10]
    assessed = [dict(x=X[i].tolist(), observed=float(sp[i]), **assess(X[i], n_runs)) for i in top]
    best = max(assessed, key=lambda a: a["speed"])
    return {"seed": 10_000 + seed, "evals": evals, "best": best, "observed_max": float(sp.max())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--evals", type=int, default=100)
    ap.add_argument("--assess-runs", type=int, default=20)
    ap.add_argument("--ref-evals", type=int, default=2000)
    ap.add_argument("--ref-seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--kappa-scale", type=float, help="GP-UCB nu (gaitbo fox's default)")
    ap.add_argument(
        "--ref-from", type=Path, help="take the reference runs from an earlier result JSON"
    )
    ap.add_argument("--out", type=Path, default=Path("results/bench/fox"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as ex:
        futs = [
            ex.submit(one_seed, s, args.evals, args.assess_runs, args.kappa_scale)
            for s in range(args.seeds)
        ]
        if args.ref_from is not None:
            old = json.loads(args.ref_from.read_text())["reference"]
            refs = [ex.submit(dict, r) for r in old[: args.ref_seeds]]
        else:
            refs = [
                ex.submit(reference, s, args.ref_evals, args.assess_runs)
                for s in range(args.ref_seeds)
            ]
        hand = ex.submit(assess, __import__("gaitbo.fox").fox.HAND_TUNED.tolist(), args.assess_runs)
        rows = [f.result() for f in futs]
        for r in rows:
            print(
                f"seed {r['seed']}: BO rec {r['bo_recommended']['speed']:.3f}, BO best "
                f"{r['bo_best_observed']['speed']:.3f}, random {r['random']['speed']:.3f} m/s",
                flush=True,
            )
        ref = [f.result() for f in refs]
        hand = hand.result()
    wall = time.perf_counter() - t0

    assessed = [hand["speed"]] + [a["best"]["speed"] for a in ref]
    for r in rows:
        assessed += [
            r["bo_recommended"]["speed"],
            r["bo_best_observed"]["speed"],
            r["random"]["speed"],
        ]
    ref_speed = max(assessed)
    rec = np.array([r["bo_recommended"]["speed"] for r in rows])
    bbest = np.array([r["bo_best_observed"]["speed"] for r in rows])
    rnd = np.array([r["random"]["speed"] for r in rows])
    result = {
        "settings": vars(args) | {"out": str(args.out), "ref_from": str(args.ref_from)},
        "wall_time_s": wall,
        "rows": rows,
        "reference": ref,
        "hand_tuned": hand,
        "reference_speed": ref_speed,
        "wins_recommended_vs_random": int(np.sum(rec > rnd)),
        "wins_best_observed_vs_random": int(np.sum(bbest > rnd)),
        "median": {
            "bo_recommended": float(np.median(rec)),
            "bo_best_observed": float(np.median(bbest)),
            "random": float(np.median(rnd)),
        },
    }
    (args.out / "fox_bo_vs_random.json").write_text(json.dumps(result, indent=2) + "\n")

    lines = [
        f"Assessed speed (m/s): mean of {args.assess_runs} fresh 12-s runs; 2-min: mean speed / "
        "falls of 5 fresh 120-s walks.",
        "",
        "| seed | BO recommended | 2-min | BO best observed | 2-min | random best | 2-min |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cells = [
            f"{a['speed']:.3f} | {a['walk_2min_speed']:.3f} / {a['walk_2min_falls']}"
            for a in (r["bo_recommended"], r["bo_best_observed"], r["random"])
        ]
        lines.append(f"| {r['seed']} | " + " | ".join(cells) + " |")
    lines += [
        f"| median | {np.median(rec):.3f} | | {np.median(bbest):.3f} | | {np.median(rnd):.3f} | |",
        "",
        f"HAND_TUNED: {hand['speed']:.3f} m/s (2-min {hand['walk_2min_speed']:.3f}, "
        f"{hand['walk_2min_falls']} falls).",
        f"Reference (best assessed gait of any method, incl. random search with {args.ref_evals} "
        f"evaluations on {args.ref_seeds} seeds: "
        + ", ".join(f"{a['best']['speed']:.3f}" for a in ref)
        + f"): {ref_speed:.3f} m/s.",
        f"BO recommended faster than random in {result['wins_recommended_vs_random']}/{len(rows)} "
        f"seeds; BO best observed in {result['wins_best_observed_vs_random']}/{len(rows)}.",
        f"BO median / reference: recommended {np.median(rec) / ref_speed:.1%}, best observed "
        f"{np.median(bbest) / ref_speed:.1%}.",
        f"Wall time {wall:.0f} s with {args.workers} workers.",
    ]
    (args.out / "fox_bo_vs_random.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    from gaitbo.plotting import plot_best_so_far

    curves = np.array([[r["bo_curve"] for r in rows], [r["random_curve"] for r in rows]])
    plot_best_so_far(
        curves,
        args.out / "fox_bo_vs_random.png",
        reference=ref_speed,
        reference_label=f"best gait found with {args.ref_evals} evaluations",
        ylabel="best observed speed so far (m/s)",
        labels=["BO (GP-UCB)", "uniform random search"],
        title=f"Fox: best-so-far speed, {len(rows)} seeds (mean, quartiles)",
    )
    return 0


if __name__ == "__main__":
    os.environ.setdefault("RAYON_NUM_THREADS", "1")  # 2 worker processes on 2 cores
    raise SystemExit(main())
