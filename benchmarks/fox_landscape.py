"""Fox: how large is the region of fast gaits in the 8-D parameter box?

Two measurements, both on fresh noise seeds no optimization uses:

* **Volume.** ``--samples`` gaits drawn uniformly from ``fox.BOUNDS``, one 12-s run each;
  the fraction whose speed passes each threshold estimates the share of the box (in the
  uniform measure every method starts from) where such gaits lie. The ``--top`` fastest are
  then assessed on ``--assess-runs`` fresh 12-s runs, because one noisy run overrates a gait
  that happened not to fall.
* **Extent.** From ``--center`` (default the fastest gait known, a corner of the threshold
  box with full extend duties), each parameter alone is swept over its range (11 values,
  eq. 13 over ``--sweep-runs`` runs): how far the fast island reaches along each axis.

    python benchmarks/fox_landscape.py --out results/bench/fox_landscape   # ~2 min, 2 cores

Writes ``fox_landscape.{json,md}`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

THRESHOLDS = (0.1, 0.3, 0.5, 0.6, 0.7, 0.8)  # m/s
FASTEST_KNOWN = (140.0, 140.0, 170.0, 170.0, 0.6, 1.0, 0.9, 1.0)
VOLUME_SEED = 7_000_000  # evaluation seeds of the uniform sample: far from any run's
SWEEP_SEED = 7_500_000


def main(argv=None) -> int:
    from gaitbo import fox
    from gaitbo.experiments import fox as fx

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=30000, help="uniform gaits (30000)")
    ap.add_argument("--seed", type=int, default=0, help="sampling seed (0)")
    ap.add_argument("--top", type=int, default=20, help="fastest samples to assess (20)")
    ap.add_argument("--assess-runs", type=int, default=10, help="12-s runs per assessment")
    ap.add_argument("--center", type=float, nargs=8, default=FASTEST_KNOWN, metavar="X")
    ap.add_argument("--sweep-runs", type=int, default=5, help="runs per sweep point (5)")
    ap.add_argument("--out", type=Path, default=Path("results/bench/fox_landscape"))
    args = ap.parse_args(argv)
    if args.samples < 1:
        ap.error(f"--samples: must be >= 1, got {args.samples}")
    if not 0 <= args.top <= args.samples:
        ap.error(f"--top: must be in [0, --samples], got {args.top}")
    args.out.mkdir(parents=True, exist_ok=True)
    lo, hi = fox.BOUNDS[:, 0], fox.BOUNDS[:, 1]
    center = np.clip(np.asarray(args.center, float), lo, hi)

    t0 = time.perf_counter()
    rng = np.random.default_rng(args.seed)
    X = lo + rng.random((args.samples, 8)) * (hi - lo)
    det = fx.evaluate_many(X, VOLUME_SEED + args.seed, n_runs=1, chunk=256)
    speed = np.array([d["mean_velocity"] for d in det])
    counts = {t: int((speed > t).sum()) for t in THRESHOLDS}
    order = np.argsort(-speed)[: args.top]
    top = []
    for i in order:
        a = fx.check_gait(X[i], duration=12.0, n_seeds=args.assess_runs, base_seed=fx.ASSESS_SEED)
        top.append(
            {
                "x": X[i].round(4).tolist(),
                "one_run": float(speed[i]),
                "assessed": a["mean_speed"],
                "falls": a["falls"],
                "no_reach_phase": bool(X[i, 2] >= X[i, 0] and X[i, 3] >= X[i, 1]),
            }
        )
    t_volume = time.perf_counter() - t0

    sweep = {}
    for j, name in enumerate(fox.PARAMETER_NAMES):
        vals = np.linspace(lo[j], hi[j], 11)
        Xs = np.repeat(center[None], vals.size, axis=0)
        Xs[:, j] = vals
        d = fx.evaluate_many(Xs, SWEEP_SEED + j, n_runs=args.sweep_runs)
        sweep[name] = {"values": vals.tolist(), "speed": [r["mean_velocity"] for r in d]}
    res = {
        "samples": args.samples,
        "seed": args.seed,
        "counts": {str(t): c for t, c in counts.items()},
        "top": top,
        "center": center.tolist(),
        "sweep_runs": args.sweep_runs,
        "sweep": sweep,
        "seconds": {"volume": t_volume, "total": time.perf_counter() - t0},
    }
    md = report(res, fox.PARAMETER_NAMES)
    (args.out / "fox_landscape.json").write_text(json.dumps(res, indent=1))
    (args.out / "fox_landscape.md").write_text(md)
    print(md, end="")
    return 0


def report(res: dict, names) -> str:
    n = res["samples"]
    lines = [
        f"Uniform sample of {n} gaits, one 12-s run each (seed {res['seed']}):",
        "",
        "| speed above (m/s) | gaits | share of the box |",
        "|---|---|---|",
    ]
    for t, c in res["counts"].items():
        lines.append(f"| {t} | {c} | {c / n:.1e} |")
    lines += [
        "",
        f"The {len(res['top'])} fastest, assessed (fresh 12-s runs): "
        "one run → assessed m/s (falls), no reach phase (th_2 ≥ th_1 on both legs):",
        "",
    ]
    for t in res["top"]:
        x = ", ".join(f"{v:g}" for v in t["x"])
        lines.append(
            f"- {t['one_run']:.3f} → {t['assessed']:.3f} ({t['falls']}), "
            f"{'yes' if t['no_reach_phase'] else 'no'}: [{x}]"
        )
    c = ", ".join(f"{v:g}" for v in res["center"])
    lines += [
        "",
        f"One-parameter sweeps from [{c}] (eq. 13 over {res['sweep_runs']} runs, m/s):",
        "",
        "| parameter | " + " | ".join(f"{k}" for k in range(11)) + " |",
        "|---|" + "---|" * 11,
    ]
    for name in names:
        s = res["sweep"][name]
        cells = " | ".join(f"{v:g}: {sp:.2f}" for v, sp in zip(s["values"], s["speed"]))
        lines.append(f"| {name} | {cells} |")
    lines.append("")
    lines.append(f"Wall time {res['seconds']['total']:.0f} s.")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
