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

DEMO_KERNEL = "matern52"
"""Kernel of ``gaitbo demo`` (see :func:`cmd_demo` for why not the SE default)."""
DEMO_OUTPUT_TRANSFORM = "standardize"
"""Output transform of ``gaitbo demo``: affine, so the drawn band is exactly the model's."""
Z95 = 1.959963984540054  # two-sided 95% normal quantile


def _demo_objective(theta: np.ndarray) -> np.ndarray:
    """A 1-D function with a local minimum near 1.6 and the global one near -0.41 (the demo)."""
    t = np.asarray(theta, dtype=float)
    return np.sin(3.0 * t) + 0.3 * (t - 0.5) ** 2 + 0.1 * np.cos(9.0 * t)


def demo_frames(
    seed: int = 1, n_init: int = 4, iterations: int = 8
) -> tuple[object, list[dict[str, object]], np.ndarray]:
    """The run of ``gaitbo demo``: ``(optimizer, frames, grid)``, one frame per BO iteration
    (``X``, ``y``, the model's ``mean``/``std`` on ``grid`` (400 points) before the step,
    ``next_x``, ``iteration``), as :func:`gaitbo.plotting.plot_1d_iterations` draws them.

    The demo's function is smooth, deterministic and without a heavy tail, so the model uses
    the plain standardization of the outputs (:data:`DEMO_OUTPUT_TRANSFORM`; the drawn band is
    then exactly the model's) and the Matern-5/2 kernel (:data:`DEMO_KERNEL`). With the
    engine's defaults (log-tail transform, SE kernel) the panels of iterations 6 and 8 showed
    the mean overshooting to 4.4-4.5 near the box's right edge (the function's maximum is
    2.24) with a posterior std up to 6.0: the log tail's inverse stretches the upper band
    exponentially, and an SE fit on 9-11 points rings between them. With these settings the
    band of every panel from iteration 3 on contains the function on the whole grid (seed 1;
    ``tests/test_figures.py`` checks it from the figure's own data).
    """
    from gaitbo import BayesOpt

    bounds = [(-1.5, 2.5)]
    opt = BayesOpt(
        bounds,
        n_init=n_init,
        seed=seed,
        journal=None,
        kernel=DEMO_KERNEL,
        output_transform=DEMO_OUTPUT_TRANSFORM,
    )
    grid = np.linspace(bounds[0][0], bounds[0][1], 400)
    frames: list[dict[str, object]] = []
    for _ in range(n_init):
        x = opt.ask()
        opt.tell(x, float(_demo_objective(x[0])))
    for it in range(1, iterations + 1):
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
    return opt, frames, grid


def cmd_demo(args: argparse.Namespace) -> int:
    """The paper's Fig. 2: a 1-D Bayesian optimization, panel by panel (see
    :func:`demo_frames`)."""
    from gaitbo.plotting import plot_1d_iterations

    opt, frames, grid = demo_frames(args.seed, args.n_init, args.iterations)
    xr, mr, sr = opt.recommend()  # type: ignore[attr-defined]
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "fig2_bo_1d.png")
    keep = [f for f in frames if f["iteration"] in set(args.panels)] or frames
    plot_1d_iterations(keep, _demo_objective, path)
    true_x = grid[np.argmin(_demo_objective(grid))]
    f_grid = _demo_objective(grid)
    summary = {
        "recommended_x": float(xr[0]),
        "posterior_mean": mr,
        "posterior_std": sr,
        "true_argmin_on_grid": float(true_x),
        "evaluations": int(opt.n_evaluated),  # type: ignore[attr-defined]
        "kernel": DEMO_KERNEL,
        "output_transform": DEMO_OUTPUT_TRANSFORM,
        "figure": path,
        "panels": [
            {
                "iteration": f["iteration"],
                "evaluations": len(f["X"]),  # type: ignore[arg-type]
                "band_covers_objective": float(
                    np.mean(np.abs(f_grid - f["mean"]) <= Z95 * f["std"])  # type: ignore[operator]
                ),
            }
            for f in keep
        ],
    }
    with open(os.path.join(args.out, "demo.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    print(
        f"gaitbo demo: {summary['evaluations']} evaluations; recommended theta = {xr[0]:.4f} "
        f"(true minimum near {true_x:.4f}); figure: {path}"
    )
    return 0


def _check_journal(path: str) -> None:
    """:class:`gaitbo.journal.JournalError` (exit status 3, as for the lab commands) naming
    the file and the problem unless ``path`` is a readable journal."""
    from gaitbo.journal import JournalError, read_journal

    if not os.path.exists(path):
        raise JournalError(path, None, "does not exist (--journal)")
    try:
        read_journal(path)
    except UnicodeDecodeError as exc:
        raise JournalError(path, None, f"is not a gaitbo journal ({exc})") from None


def _load_space_arg(path: str | None) -> object:
    if path is None:
        return None
    from gaitbo.lab import load_space

    try:
        return load_space(path)
    except ValueError as exc:
        raise ValueError(f"--space: {exc}") from None


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise ValueError(f"--port: need an integer 0-65535 (0 picks a free port), got {text!r}")
    return port


def cmd_dashboard(args: argparse.Namespace) -> int:
    """Serve the live dashboard of ``--journal`` until Ctrl-C (read-only)."""
    import time

    from gaitbo.dashboard import Dashboard, is_loopback

    port = _port(args.port)
    if not is_loopback(args.host) and not args.allow_remote:
        raise ValueError(
            f"--host: {args.host!r} is not a loopback address; pass --allow-remote as well to "
            "serve other machines (anyone who can reach the port can then read the journal)"
        )
    _check_journal(args.journal)
    space = _load_space_arg(args.space)
    print(f"gaitbo dashboard: reading {args.journal} ...", file=sys.stderr, flush=True)
    dash = Dashboard(
        args.journal,
        space,
        host=args.host,
        port=port,
        allow_remote=args.allow_remote,
        poll=args.poll,
        verbose=args.verbose,
    )
    dash.start()
    if not is_loopback(args.host):
        print(
            f"gaitbo dashboard: WARNING: listening on {args.host}, not only on this machine: "
            "anyone who can reach the port can read the journal (the page cannot change it)",
            file=sys.stderr,
            flush=True,
        )
    print(
        f"gaitbo dashboard: {dash.url} shows {args.journal} (read-only; Ctrl-C stops)",
        flush=True,
    )
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        print("gaitbo dashboard: stopped", file=sys.stderr)
    finally:
        dash.stop()
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Write the dashboard's views of ``--journal`` as one self-contained HTML file."""
    from gaitbo.dashboard import write_report

    _check_journal(args.journal)
    space = _load_space_arg(args.space)
    out = args.output
    if os.path.isdir(out):
        raise ValueError(f"-o/--output: {out!r} is a folder; give a file name (report.html)")
    path = write_report(args.journal, out, space)  # an OSError: exit 3, naming the file
    print(f"gaitbo report: wrote {path} ({path.stat().st_size} bytes; opens offline)")
    return 0


def _add_dashboard_parsers(sub: argparse._SubParsersAction) -> None:
    exits = (
        "Exit status: 0 when stopped with Ctrl-C (dashboard) or written (report); 2 for a bad "
        "argument (bad space file, port out of range or in use, non-loopback host without "
        "--allow-remote); 3 for a journal that is missing, not a journal or unreadable, or an "
        "output file that cannot be written; each with one error line naming it (the codes of "
        "every gaitbo command: gaitbo.lab)."
    )
    p = sub.add_parser(
        "dashboard",
        help="live web page of a run: trials, model, recommendation (read-only, offline)",
        description="Serve a live page of the run recorded in --journal; it updates the moment "
        "a trial lands (no reload) and never writes the journal. Works without internet.",
        epilog=exits,
    )
    p.add_argument("--journal", required=True, help="the run's journal (JSON lines)")
    p.add_argument(
        "--space", help="space file (TOML) with units and the objective, for a journal without"
    )
    p.add_argument(
        "--port", default="8765", help="TCP port (8765); 0 picks a free one (the URL is printed)"
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (127.0.0.1)")
    p.add_argument(
        "--allow-remote",
        action="store_true",
        help="allow a --host other than loopback (prints a warning: the page is then public)",
    )
    p.add_argument(
        "--poll", type=float, default=0.25, help="how often to check the journal, s (0.25)"
    )
    p.add_argument("--verbose", action="store_true", help="log every request to stderr")
    p.set_defaults(func=cmd_dashboard)

    p = sub.add_parser(
        "report",
        help="the dashboard's views as one self-contained HTML file (mail it, file it)",
        description="Write the dashboard's views of --journal as one HTML file with its style, "
        "script and data inline: it opens in a browser with no network and no server.",
        epilog=exits,
    )
    p.add_argument("--journal", required=True, help="the run's journal (JSON lines)")
    p.add_argument("-o", "--output", default="report.html", help="file to write (report.html)")
    p.add_argument(
        "--space", help="space file (TOML) with units and the objective, for a journal without"
    )
    p.set_defaults(func=cmd_report)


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

    _add_dashboard_parsers(sub)
    fox.add_parser(sub)
    lqr.add_parser(sub)
    rmp.add_parser(sub)
    lab.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``gaitbo`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit
    status. Every command runs through :func:`gaitbo.lab.run_command`: 0 success, 1 internal
    error, 2 bad input, 3 journal or file problem, 4 in use, 130 interrupted, 141 closed
    output pipe, each problem as one line on stderr (the table: :mod:`gaitbo.lab`)."""
    from gaitbo.lab import EXIT_USAGE, run_command

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["fox-sim"]:  # its own argument parser; it runs through run_command too
        return _fox_sim(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return EXIT_USAGE
    return run_command(args.func, args, args.command)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
