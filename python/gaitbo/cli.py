"""The ``gaitbo`` command line.

Every command writes its results (figures as PNG, numbers as JSON) under ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

import numpy as np

from gaitbo import __version__


def _demo_objective(theta: np.ndarray) -> np.ndarray:
    """A 1-D function with a local minimum near 1.6 and the global one near -0.41 (the demo)."""
    t = np.asarray(theta, dtype=float)
    return np.sin(3.0 * t) + 0.3 * (t - 0.5) ** 2 + 0.1 * np.cos(9.0 * t)


def cmd_demo(args: argparse.Namespace) -> int:
    """The paper's Fig. 2: a 1-D Bayesian optimization, panel by panel."""
    from gaitbo import BayesOpt
    from gaitbo.plotting import plot_1d_iterations

    bounds = [(-1.5, 2.5)]
    opt = BayesOpt(bounds, n_init=args.n_init, seed=args.seed, journal=None)
    grid = np.linspace(bounds[0][0], bounds[0][1], 400)
    frames = []
    for _ in range(args.n_init):
        x = opt.ask()
        opt.tell(x, float(_demo_objective(x[0])))
    for it in range(1, args.iterations + 1):
        x = opt.ask()
        mean, std = opt.predict(grid[:, None])
        frames.append(
            {
                "X": opt.X[:, 0].copy(),
                "y": opt.y.copy(),
                "grid": grid,
                "mean": mean,
                "std": std,
                "next_x": float(x[0]),
                "iteration": it,
            }
        )
        opt.tell(x, float(_demo_objective(x[0])))
    xr, mr, sr = opt.recommend()
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "fig2_bo_1d.png")
    keep = [f for f in frames if f["iteration"] in set(args.panels)] or frames
    plot_1d_iterations(keep, _demo_objective, path)
    true_x = grid[np.argmin(_demo_objective(grid))]
    summary = {
        "recommended_x": float(xr[0]),
        "posterior_mean": mr,
        "posterior_std": sr,
        "true_argmin_on_grid": float(true_x),
        "evaluations": int(opt.n_evaluated),
        "figure": path,
    }
    with open(os.path.join(args.out, "demo.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    print(
        f"gaitbo demo: {opt.n_evaluated} evaluations; recommended theta = {xr[0]:.4f} "
        f"(true minimum near {true_x:.4f}); figure: {path}"
    )
    return 0


def _fox_sim(argv: list[str]) -> int:
    from gaitbo.fox import cli_fox_sim

    return cli_fox_sim(argv)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gaitbo", description="Bayesian optimization of robot gaits (Calandra et al. 2014)."
    )
    parser.add_argument("--version", action="version", version=f"gaitbo {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("demo", help="1-D Bayesian optimization, the paper's Fig. 2")
    p.add_argument("--out", default=os.path.join("results", "demo"), help="output folder")
    p.add_argument("--seed", type=int, default=1, help="random seed")
    p.add_argument("--n-init", type=int, default=4, help="initial random evaluations (paper: 4)")
    p.add_argument("--iterations", type=int, default=8, help="BO iterations after the initial ones")
    p.add_argument(
        "--panels", type=int, nargs="*", default=[1, 2, 3, 4, 6, 8], help="iterations to draw"
    )
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser(
        "fox-sim",
        help="simulate one Fox gait: metrics, run plot, animation",
        add_help=False,
    )
    p.add_argument("fox_sim_args", nargs=argparse.REMAINDER)
    p.set_defaults(func=lambda a: _fox_sim(a.fox_sim_args))

    from gaitbo import lab
    from gaitbo.experiments import fox, lqr, rmp

    fox.add_parser(sub)
    lqr.add_parser(sub)
    rmp.add_parser(sub)
    lab.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["fox-sim"]:  # its own argument parser (gaitbo.fox.cli_fox_sim)
        return _fox_sim(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:
        print(f"gaitbo {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `gaitbo status | head`
        return 0
    except KeyboardInterrupt:
        print(
            f"gaitbo {args.command}: interrupted; everything recorded so far is kept",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
