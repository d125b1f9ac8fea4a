"""Tune your own function with ``gaitbo.minimize``.

The objective stands in for one experiment: it takes the parameter vector ``x`` (user units)
and returns a cost to minimize, here a noisy, 3-D bowl with its minimum at (0.3, -1.0, 2.0).
An exception or a NaN is a failed trial (recorded, and penalized in the model).

    python examples/own_objective.py --out results/own          # 40 evaluations
    python examples/own_objective.py --out /tmp/own --quick     # 12 evaluations (tests)

Writes ``journal.jsonl`` (every evaluation) and ``result.json`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import gaitbo
import numpy as np

OPTIMUM = np.array([0.3, -1.0, 2.0])
BOUNDS = [(-1.0, 1.0), (-3.0, 3.0), (0.0, 5.0)]  # one (lo, hi) per parameter
NOISE = 0.01  # std of the measurement noise, in the cost's units


def experiment(x: np.ndarray, rng: np.random.Generator) -> float:
    """One noisy trial: the cost of parameters ``x`` (shape (3,))."""
    return float(np.sum((x - OPTIMUM) ** 2) + NOISE * rng.standard_normal())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/own"), help="output folder")
    ap.add_argument("--evals", type=int, help="evaluation budget (40; --quick: 12)")
    ap.add_argument("--quick", action="store_true", help="small budget (also GAITBO_QUICK=1)")
    args = ap.parse_args(argv)
    quick = args.quick or os.environ.get("GAITBO_QUICK") == "1"
    n_evals = args.evals or (12 if quick else 40)
    args.out.mkdir(parents=True, exist_ok=True)
    journal = args.out / "journal.jsonl"
    journal.unlink(missing_ok=True)  # a fresh run (an existing journal would be resumed)

    rng = np.random.default_rng(0)
    res = gaitbo.minimize(
        lambda x: experiment(x, rng),
        BOUNDS,
        n_evals=n_evals,
        seed=0,
        names=["gain", "offset", "period"],
        journal=journal,
    )
    # res.x: the evaluated point of lowest posterior mean (not the luckiest observation).
    summary = {
        "x": res.x.tolist(),
        "posterior_mean": res.fun,
        "posterior_std": res.std,
        "x_best_observed": res.x_best_observed.tolist(),
        "fun_best_observed": res.fun_best_observed,
        "evaluations": res.nfev,
        "distance_to_optimum": float(np.linalg.norm(res.x - OPTIMUM)),
    }
    (args.out / "result.json").write_text(json.dumps(summary, indent=2))
    print(
        f"{res.nfev} evaluations: recommended x = {np.round(res.x, 3).tolist()} "
        f"(cost {res.fun:.4f} +/- {res.std:.4f}); true optimum {OPTIMUM.tolist()}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
