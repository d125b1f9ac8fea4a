"""What the declared low noise (``noise_prior="low"``) does to a genuinely noisy objective.

A 2-D signal ``sin(3 x0) + 0.5 cos(2 x1)`` on [0, 2]^2 (std ~0.8) plus Gaussian noise of std
``--noise``, ``--n`` uniform random points (the initial design of ``BayesOpt``), one MAP fit;
prints the fitted noise variance (standardized output units) per seed under the default prior
and under ``"low"`` (docs/design/priors.md, "The noise prior")::

    python benchmarks/noise_prior_check.py --noise 0.3,0.6 --n 25,100 --seeds 10
"""

from __future__ import annotations

import argparse

import numpy as np


def fitted_noise(noise_prior, sd: float, n: int, seed: int) -> float:
    from gaitbo import BayesOpt

    rng = np.random.default_rng(seed)
    opt = BayesOpt([(0.0, 2.0)] * 2, n_init=n, seed=seed + 3, noise_prior=noise_prior)
    for _ in range(n):
        x = opt.ask()
        opt.tell(x, float(np.sin(3.0 * x[0]) + 0.5 * np.cos(2.0 * x[1])) + sd * rng.normal())
    return float(opt.model.hyperparameters["noise_variance"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--noise", default="0.3,0.6", help="comma list of noise std")
    ap.add_argument("--n", default="25,100", help="comma list of numbers of points")
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args(argv)
    print("| noise std | points | prior | fitted noise variance, min / median / max |")
    print("|---|---|---|---|")
    for sd in (float(v) for v in args.noise.split(",")):
        for n in (int(v) for v in args.n.split(",")):
            for name, prior in (("default", None), ("low", "low")):
                v = [fitted_noise(prior, sd, n, s) for s in range(args.seeds)]
                print(f"| {sd} | {n} | {name} | {min(v):.3g} / {np.median(v):.3g} / {max(v):.3g} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
