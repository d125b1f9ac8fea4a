"""Record the reference journals that pin the engine's behaviour.

``python tests/data/record_journals.py`` writes ``tests/data/journals/*.jsonl``: the stochastic
LQR with ``gaitbo lqr``'s settings, ``gaitbo fox``'s optimization (seed 0, 100 trials) and
three of the peers problems through ``gaitbo.minimize``. ``tests/test_reference_journals.py``
re-runs the same cases and checks that every ask (point, source, optimizer state) and every
tell (value, status) is identical; only the header and the wall-clock fields may differ.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "journals"


sys.path.insert(0, str(HERE.parent.parent / "benchmarks"))
import peers  # noqa: E402  (benchmarks/peers.py: the problems and their noise draws)


def peers_case(name: str):
    """``(objective, bounds)`` of a peers problem with its seed-0 noise draws."""

    p = peers.make_problem(name)
    k = [0]

    def f(x):
        y = p.value(np.asarray(x, dtype=float), 0, k[0])
        k[0] += 1
        return y

    return f, p.bounds


CASES = {
    "branin_noisy": 30,
    "hartmann3": 30,
    "goldstein_price_noisy": 30,
}


def record(path: Path, which: str) -> None:
    import gaitbo

    if path.exists():
        path.unlink()
    if which == "fox":
        from gaitbo.experiments import fox

        fox.run_bo(evals=100, seed=0, journal=str(path))
    elif which == "lqr":
        f, bounds = peers_case("lqr")
        gaitbo.minimize(
            f, bounds, n_evals=40, n_init=15, seed=0, journal=str(path), **peers.LQR_SETTINGS
        )
    else:
        f, bounds = peers_case(which)
        gaitbo.minimize(f, bounds, n_evals=CASES[which], seed=0, journal=str(path))


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for which in ["lqr", "fox", *CASES]:
        record(OUT / f"{which}.jsonl", which)
        print(which, os.path.getsize(OUT / f"{which}.jsonl"), "bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
