"""Experiment 2 of Calandra et al. (2014), Section 3.2 and Fig. 5: trajectory imitation with
rhythmic motor primitives, and the three-link biped walking on them.

The demonstration is the paper's (legs sinusoidal between +10 and -10 degrees, equal and
opposite, torso constant at +30 degrees forward, Gaussian noise of 1 degree per sample, 10
cycles). Each trajectory gets a primitive with 5 von Mises basis functions; Bayesian
optimization (``gaitbo.minimize``) chooses the 5 weights of each trajectory (``per-joint``:
three 5-D problems with ``--evals`` evaluations each) and/or all 15 at once (``joint``: one
15-D problem with ``3 * --evals`` evaluations), minimizing eq. 12, ``exp(mse)``, with ``mse``
the mean squared difference (rad^2) between the noisy demonstration and the rollout over all
samples. The classical locally weighted regression (LWR) fit is the benchmark, and the global
least-squares fit is reported too. The biped then walks on the optimized primitives.

Outputs under ``--out``: ``summary.json``; ``rmp_fig5_trajectories.png`` (demonstration vs
generated per joint), ``rmp_convergence.png`` (imitation error per evaluation),
``rmp_walk_strip.png`` (stick figures, number of steps), ``rmp_walk_angles.png`` (the walk's
angles against their references), ``rmp_walk.gif`` (animation).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitbo.lab import run_command

__all__ = ["add_parser", "run", "main", "bounds_from_lwr", "optimize_weights"]

#: Half-width of the search box of each weight, in units of the channel's largest |LWR weight|.
BOX_SCALE = 2.0
#: Smallest half-width of the box (the torso's LWR weights are noise-sized).
MIN_HALF_WIDTH = 10.0


def bounds_from_lwr(w_lwr: np.ndarray) -> np.ndarray:
    """Search box (n, 2) of one channel's weights: ``[-B, B]`` for every weight with
    ``B = max(BOX_SCALE * max |w_lwr|, MIN_HALF_WIDTH)`` (centred on 0, not on the LWR fit)."""
    b = max(BOX_SCALE * float(np.max(np.abs(w_lwr))), MIN_HALF_WIDTH)
    return np.tile([-b, b], (len(w_lwr), 1))


def optimize_weights(
    demo: Any, channels: Sequence[int], bounds: np.ndarray, n_evals: int, seed: int
) -> dict[str, Any]:
    """BO of the weights of ``channels`` (concatenated) on eq. 12; returns the best weights
    (n_channels, n_basis), the per-evaluation mse and the wall time."""
    from gaitbo import minimize, rmp

    nb = bounds.shape[0] // len(channels)

    def f(x: np.ndarray) -> float:
        return rmp.objective(demo, channels, x.reshape(len(channels), nb))

    t0 = time.perf_counter()
    # docs/rmp.md was measured with the log tail (the engine's default until "auto") and the
    # wide length-scale prior (the engine's earlier default for a noisy objective).
    res = minimize(
        f,
        bounds,
        n_evals=int(n_evals),
        seed=int(seed),
        output_transform="log-tail",
        lengthscale_prior=(0.5, 1.0),
    )
    wall = time.perf_counter() - t0
    mse = np.log(np.asarray(res.func_vals, dtype=float))
    # The objective is deterministic: keep the best evaluated weights.
    x = np.asarray(res.x_best_observed, dtype=float).reshape(len(channels), nb)
    return {"weights": x, "mse": mse, "wall_time": wall, "recommended": np.asarray(res.x)}


def _errors(demo: Any, weights: np.ndarray) -> dict[str, list[float]]:
    from gaitbo import rmp

    return {
        "noisy": [rmp.imitation_error(demo, c, weights[c]) for c in range(3)],
        "clean": [rmp.imitation_error(demo, c, weights[c], clean=True) for c in range(3)],
    }


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the experiment described by parsed ``args`` (see :func:`add_parser`); returns the
    summary that is also written to ``<out>/summary.json``."""
    from gaitbo import rmp

    t_start = time.perf_counter()
    evals = args.evals if args.evals is not None else (12 if args.quick else 50)
    demo = rmp.demonstration(args.seed)
    sp = demo.spectrum
    w_lwr = rmp.fit_demo(demo, method="lwr")
    w_ls = rmp.fit_demo(demo, method="least_squares")
    bounds = [bounds_from_lwr(w_lwr[c]) for c in range(3)]
    summary: dict[str, Any] = {
        "settings": {
            "evals_per_trajectory": evals,
            "seed": args.seed,
            "mode": args.mode,
            "quick": bool(args.quick),
            "demonstration": demo.settings,
            "n_basis": 5,
            "alpha_z": rmp.DEFAULT_ALPHA_Z,
            "beta_z": rmp.DEFAULT_ALPHA_Z / 4,
            "width_h": rmp.default_width(5),
            "box_half_width": [float(b[0, 1]) for b in bounds],
        },
        "frequency_analysis": {
            "period": sp["period"],
            "baseline": list(map(float, sp["baseline"])),
            "amplitude": list(map(float, sp["amplitude"])),
        },
        "noise_floor_mse": float(np.radians(demo.settings["noise_deg"]) ** 2),
        "lwr": {"weights": w_lwr.tolist(), "mse": _errors(demo, w_lwr)},
        "least_squares": {"weights": w_ls.tolist(), "mse": _errors(demo, w_ls)},
    }
    curves: dict[str, np.ndarray] = {}
    results: dict[str, np.ndarray] = {}
    if args.mode in ("per-joint", "both"):
        ws, wall = [], 0.0
        for c in range(3):
            r = optimize_weights(demo, [c], bounds[c], evals, args.seed * 10 + c)
            ws.append(r["weights"][0])
            curves[rmp.CHANNELS[c]] = r["mse"]
            wall += r["wall_time"]
        w = np.asarray(ws)
        results["per-joint"] = w
        err = _errors(demo, w)
        summary["bo_per_joint"] = {
            "weights": w.tolist(),
            "mse": err,
            "ratio_to_lwr": [
                e / ref for e, ref in zip(err["noisy"], summary["lwr"]["mse"]["noisy"])
            ],
            "wall_time": wall,
            "evals": 3 * evals,
        }
    if args.mode in ("joint", "both"):
        r = optimize_weights(demo, [0, 1, 2], np.vstack(bounds), 3 * evals, args.seed * 10 + 3)
        w = r["weights"]
        results["joint"] = w
        curves["joint (15-D)"] = r["mse"]
        err = _errors(demo, w)
        summary["bo_joint"] = {
            "weights": w.tolist(),
            "mse": err,
            "ratio_to_lwr": float(np.mean(err["noisy"]) / np.mean(summary["lwr"]["mse"]["noisy"])),
            "wall_time": r["wall_time"],
            "evals": 3 * evals,
        }
    main_mode = "per-joint" if "per-joint" in results else "joint"
    w_main = results[main_mode]
    max_steps = 10 if args.quick else 30
    walks = {}
    for name, w in [
        ("bo_" + main_mode.replace("-", "_"), w_main),
        ("lwr", w_lwr),
        ("least_squares", w_ls),
    ]:
        wk = rmp.walk(demo, w, max_steps=max_steps)
        walks[name] = wk
        summary.setdefault("walks", {})[name] = {
            k: (float(v) if isinstance(v, (float, np.floating)) else v)
            for k, v in wk.items()
            if k in ("steps", "fell", "reason", "duration", "distance", "max_torque")
        } | {
            "mean_step_length": float(np.mean(wk["step_lengths"])) if wk["steps"] else None,
            "mean_step_time": float(np.mean(wk["step_times"])) if wk["steps"] else None,
        }
    os.makedirs(args.out, exist_ok=True)
    figs = _figures(
        args,
        demo,
        w_main,
        w_lwr,
        curves,
        summary,
        walks["bo_" + main_mode.replace("-", "_")],
        main_mode,
    )
    summary["figures"] = figs
    summary["wall_time"] = time.perf_counter() - t_start
    with open(os.path.join(args.out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    return summary


def _figures(
    args: argparse.Namespace,
    demo: Any,
    w_bo: np.ndarray,
    w_lwr: np.ndarray,
    curves: dict[str, np.ndarray],
    summary: dict[str, Any],
    wk: dict[str, Any],
    mode: str,
) -> list[str]:
    """The four figures (and the GIF) in the figure style of :mod:`gaitbo.plotting`."""
    from gaitbo import rmp
    from gaitbo.plotting import WIDE, WIDTH, legend_below, save, style

    out = []
    gen = rmp.rollout_demo(demo, w_bo)
    gen_lwr = rmp.rollout_demo(demo, w_lwr)
    keep = demo.t <= 3 * summary["frequency_analysis"]["period"] + 1e-9
    with style() as plt:
        fig, axes = plt.subplots(3, 1, figsize=(WIDTH, 7.4), sharex=True)
        for c, ax in enumerate(axes):
            ax.plot(
                demo.t[keep],
                np.degrees(demo.noisy[c][keep]),
                "o",
                ms=3,
                color="tab:blue",
                mfc="none",
                mew=0.8,
                label="demonstration (noisy samples)",
            )
            ax.plot(
                demo.t[keep][::3],
                np.degrees(gen[c][keep][::3]),
                "x",
                ms=4.5,
                color="tab:red",
                label=f"RMP with BO weights ({mode}), every 3rd sample",
            )
            ax.plot(
                demo.t[keep],
                np.degrees(gen_lwr[c][keep]),
                "-",
                lw=1.2,
                color="0.35",
                label="RMP with LWR weights",
            )
            ax.set_ylabel(f"{rmp.CHANNELS[c]} (deg)")
            e = summary["bo_per_joint" if mode == "per-joint" else "bo_joint"]["mse"]["noisy"][c]
            ax.set_title(
                f"{rmp.CHANNELS[c]}: imitation mse {e:.2e} rad$^2$ "
                f"(LWR {summary['lwr']['mse']['noisy'][c]:.2e})",
                fontsize=10,
            )
        axes[-1].set_xlabel("time (s), first 3 of 10 cycles")
        fig.tight_layout()
        legend_below(axes[-1])
        p = os.path.join(args.out, "rmp_fig5_trajectories.png")
        save(fig, p)
        plt.close(fig)
        out.append(p)

        fig, ax = plt.subplots(figsize=(WIDTH, 4.6))
        colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]
        lw = summary["lwr"]["mse"]["noisy"]
        refs = {rmp.CHANNELS[c]: lw[c] for c in range(3)}
        refs["joint (15-D)"] = float(np.mean(lw))
        for (name, mse), col in zip(curves.items(), colors):
            n = np.arange(1, mse.size + 1)
            ax.plot(n, mse, ".", color=col, alpha=0.45, ms=4, label=f"{name}: each evaluation")
            ax.plot(
                n, np.minimum.accumulate(mse), "-", color=col, lw=1.6, label=f"{name}: best so far"
            )
            if name in refs:
                ax.axhline(
                    refs[name],
                    color=col,
                    ls=(0, (6, 3)),
                    lw=1.2,
                    label=f"{name}: LWR fit" + (" (mean of the 3)" if "joint" in name else ""),
                )
        ax.axhline(
            summary["noise_floor_mse"],
            color="k",
            ls=":",
            lw=1.2,
            label="noise variance of the demonstration",
        )
        ax.set_yscale("log")
        ax.set_xlabel("evaluation")
        ax.set_ylabel("imitation mse (rad$^2$) = log f")
        ax.set_title("BO convergence; dashed: the LWR fit of the same trajectory")
        fig.tight_layout()
        legend_below(ax, ncol=2)
        p = os.path.join(args.out, "rmp_convergence.png")
        save(fig, p)
        plt.close(fig)
        out.append(p)

        pts = wk["points"]
        t = wk["t"]
        fig, ax = plt.subplots(figsize=(WIDE, 2.9))
        # One figure at the start of every step (just after each impact), and the last pose.
        starts = [0] + [
            i for i in range(1, len(t)) if wk["stance_left"][i] != wk["stance_left"][i - 1]
        ]
        for k, i in enumerate(starts):
            _stick(
                ax,
                pts[i],
                alpha=0.3 + 0.7 * k / max(len(starts), 1),
                left=bool(wk["stance_left"][i]),
            )
        _stick(ax, pts[-1], alpha=1.0, left=bool(wk["stance_left"][-1]))
        ax.axhline(0, color="k", lw=1)
        ax.set_aspect("equal")
        ax.set_xlim(pts[:, [0, 2, 4, 6]].min() - 0.3, pts[:, [0, 2, 4, 6]].max() + 0.3)
        ax.set_ylim(-0.1, 1.6)
        ax.grid(False)
        status = "fell: " + wk["reason"] if wk["fell"] else "no fall"
        ax.set_title(
            f"three-link biped on the BO primitives: {wk['steps']} steps, "
            f"{wk['distance']:.2f} m in {wk['duration']:.1f} s ({status}); "
            "one pose per step, later steps darker"
        )
        ax.set_xlabel("x (m)")
        ax.set_ylabel("height (m)")
        from matplotlib.lines import Line2D

        handles = [
            Line2D([], [], color="tab:blue", lw=1.8, label="left leg"),
            Line2D([], [], color="tab:red", lw=1.8, label="right leg"),
            Line2D([], [], color="k", lw=1.8, label="torso"),
        ]
        fig.tight_layout()
        ax.legend(
            handles=handles, loc="upper left", ncol=3, bbox_to_anchor=(0, -0.3), frameon=False
        )
        p = os.path.join(args.out, "rmp_walk_strip.png")
        save(fig, p)
        plt.close(fig)
        out.append(p)

        fig, axes = plt.subplots(3, 1, figsize=(WIDTH, 6.4), sharex=True)
        for c, ax in enumerate(axes):
            ax.plot(t, np.degrees(wk["q_physical"][:, c]), color="tab:red", lw=1.2, label="biped")
            ax.plot(
                t,
                np.degrees(wk["q_reference"][:, c]),
                "--",
                color="k",
                lw=1.0,
                label="RMP reference at the current phase",
            )
            ax.set_ylabel(f"{rmp.CHANNELS[c]} (deg)")
        axes[-1].set_xlabel("time (s)")
        fig.suptitle("the walk: physical angles (a leg is unactuated while it is the stance leg)")
        fig.tight_layout()
        legend_below(axes[-1], ncol=2)
        p = os.path.join(args.out, "rmp_walk_angles.png")
        save(fig, p)
        plt.close(fig)
        out.append(p)

        if not args.no_gif:
            out.append(_gif(os.path.join(args.out, "rmp_walk.gif"), wk, plt))
    return out


def _stick(ax: Any, p: np.ndarray, alpha: float, left: bool) -> None:
    """One stick figure: stance leg, swing leg, torso (left leg blue, right red)."""
    stance_col, swing_col = ("tab:blue", "tab:red") if left else ("tab:red", "tab:blue")
    ax.plot([p[0], p[2]], [p[1], p[3]], color=stance_col, lw=1.5, alpha=alpha)
    ax.plot([p[2], p[6]], [p[3], p[7]], color=swing_col, lw=1.5, alpha=alpha)
    ax.plot([p[2], p[4]], [p[3], p[5]], color="k", lw=1.5, alpha=alpha)
    ax.plot([p[2]], [p[3]], "o", color="k", ms=3, alpha=alpha)


def _gif(path: str, wk: dict[str, Any], plt: Any) -> str:
    from matplotlib.animation import FuncAnimation, PillowWriter

    pts, t = wk["points"], wk["t"]
    step = max(1, int(round(0.04 / max(np.median(np.diff(t)), 1e-9))))
    frames = list(range(0, len(t), step))
    fig, ax = plt.subplots(figsize=(6, 2.8))

    def draw(i: int) -> list[Any]:
        ax.clear()
        p = pts[i]
        _stick(ax, p, 1.0, bool(wk["stance_left"][i]))
        ax.axhline(0, color="k", lw=1)
        ax.set_xlim(p[2] - 1.5, p[2] + 1.5)
        ax.set_ylim(-0.1, 1.6)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t[i]:.2f} s, x = {p[2]:.2f} m", fontsize=9)
        return []

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(path, writer=PillowWriter(fps=25))
    plt.close(fig)
    return path


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``rmp`` subcommand on an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "rmp",
        help="trajectory imitation with rhythmic motor primitives + the three-link biped (Fig. 5)",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument(
        "--evals",
        type=int,
        default=None,
        help="BO evaluations per trajectory (50; the joint run gets 3x)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the demonstration noise and BO (0)")
    p.add_argument(
        "--mode",
        choices=("per-joint", "joint", "both"),
        default="both",
        help="optimize each trajectory's weights, all at once, or both (both)",
    )
    p.add_argument("--out", default=os.path.join("results", "rmp"), help="output folder")
    p.add_argument(
        "--quick",
        action="store_true",
        help="a CI-sized run: 12 evaluations per trajectory, 10 steps (unless given)",
    )
    p.add_argument("--no-gif", action="store_true", help="skip the animation")
    p.set_defaults(func=_cmd)
    return p


def _cmd(args: argparse.Namespace) -> int:
    if args.evals is not None and args.evals < 2:
        raise ValueError(f"--evals: need an integer >= 2, got {args.evals}")
    s = run(args)
    lines = [
        f"gaitbo rmp: period {s['frequency_analysis']['period']:.4f} s; "
        f"LWR mse {np.round(s['lwr']['mse']['noisy'], 6).tolist()}"
    ]
    if "bo_per_joint" in s:
        b = s["bo_per_joint"]
        lines.append(
            f"  BO per joint: mse {np.round(b['mse']['noisy'], 6).tolist()}, "
            f"ratio to LWR {np.round(b['ratio_to_lwr'], 3).tolist()}"
        )
    if "bo_joint" in s:
        b = s["bo_joint"]
        lines.append(
            f"  BO joint (15-D): mse {np.round(b['mse']['noisy'], 6).tolist()}, "
            f"ratio of means {b['ratio_to_lwr']:.3f}"
        )
    for name, w in s["walks"].items():
        lines.append(
            f"  walk ({name}): {w['steps']} steps, {w['distance']:.2f} m, "
            f"{'fell: ' + w['reason'] if w['fell'] else 'no fall'}"
        )
    lines.append(f"  outputs in {args.out} ({s['wall_time']:.1f} s)")
    print("\n".join(lines))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m gaitbo.experiments.rmp ...``: the same as ``gaitbo rmp ...``."""
    parser = argparse.ArgumentParser(prog="gaitbo-rmp")
    sub = parser.add_subparsers(dest="command")
    add_parser(sub)
    args = parser.parse_args(["rmp", *(argv or [])])
    return run_command(_cmd, args, "rmp")
