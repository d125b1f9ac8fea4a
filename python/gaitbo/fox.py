"""Fox, the boom-mounted biped of Calandra et al. (2014) Section 3.3, simulated in rapier2d.

The physics, the four-state controller and the objective run in Rust (``fox-sim``); this
module converts arguments and results and draws pictures.

Parameters (``PARAMETERS``, bounds ``BOUNDS``): four FSM thresholds in the paper's degrees
(Fig. 7: a hip below 180 deg has the thigh in front) and four motor duties in [0, 1]::

    th_l1, th_r1   [140, 180] deg   hip angle ending the lift state (knee flex -> extend)
    th_l2, th_r2   [125, 170] deg   hip angle ending the reach state if no touchdown yet
    u_hip_flex, u_hip_ext, u_knee_flex, u_knee_ext   [0, 1]

Options (keyword arguments of :func:`simulate`, :func:`simulate_batch`, :func:`objective`;
defaults from :func:`defaults`):

* environment: ``friction`` (0.9), ``slope`` (deg, 0, + = uphill), ``motor_gain`` (scalar or
  ``[LH, LK, RH, RK]`` gain on the torque constant, 1 = nominal: a "replaced motor"),
  ``motor_friction`` (extra dry joint friction, N m, scalar or 4 values, 0);
* noise: ``noise=False`` turns all noise off; ``init_angle_deg`` (3, uniform half-width),
  ``drop_height`` ((0.01, 0.03) m), ``sensor_noise_deg`` (0.5, Gaussian std),
  ``motor_gain_spread`` (0.05, std of the log-gain per episode);
* robot: ``pitch_locked`` (True), ``boom_damping`` (4 N s/m), ``trunk_mass``,
  ``thigh_length``, ``thigh_mass``, ``shank_length``, ``shank_mass``, ``lower_shank_length``,
  ``foot_radius``, ``foot_mass``,
  ``spring_stiffness``, ``spring_damping``, ``spring_preload``, ``spring_travel``,
  ``gear_ratio``, ``supply_voltage``, ``current_limit``, ``rotor_inertia``, ``dry_friction``;
* episode and solver: ``fall_hip_height`` (0.31 m), ``initial_pose_deg``, ``touch_threshold``
  (1 N), ``min_swing_time`` (0.02 s), ``min_state_time`` (0.03 s), ``dt`` (0.002 s),
  ``iterations`` (2), ``record_every`` (10 steps).

An unknown option or a bad value raises ``ValueError`` naming it.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from gaitbo import _core

__all__ = [
    "CHECK_SEED",
    "BOUNDS",
    "HAND_TUNED",
    "PARAMETERS",
    "PARAMETER_NAMES",
    "FoxRun",
    "ParamSpec",
    "animate",
    "cli_fox_sim",
    "defaults",
    "objective",
    "objective_details",
    "plot_run",
    "run_seed",
    "save_frame",
    "simulate",
    "simulate_batch",
]


class ParamSpec(NamedTuple):
    """One gait parameter: name, unit, search bounds and meaning."""

    name: str
    unit: str
    lo: float
    hi: float
    description: str


PARAMETERS: tuple[ParamSpec, ...] = tuple(ParamSpec(*p) for p in _core.fox_parameters())
"""The 8 gait parameters in the order every parameter vector uses."""

PARAMETER_NAMES: tuple[str, ...] = tuple(p.name for p in PARAMETERS)

BOUNDS: np.ndarray = np.array([(p.lo, p.hi) for p in PARAMETERS], dtype=float)
"""Search box, shape (8, 2): column 0 lower, column 1 upper bounds."""
BOUNDS.flags.writeable = False

HAND_TUNED: np.ndarray = np.array(_core.fox_hand_tuned(), dtype=float)
"""A hand-found gait that walks (see docs/fox-sim.md)."""
HAND_TUNED.flags.writeable = False

CHECK_SEED = 1_000_000_007
"""Base seed of the long verification walks of a recommended gait (``gaitbo fox``'s check and
the dashboard's animation): disjoint from every optimization's seeds."""

_METRICS = (
    "distance",
    "mean_velocity",
    "fell",
    "fall_time",
    "steps",
    "energy",
    "positive_work",
    "cost_of_transport",
    "mean_step_length",
    "step_variability",
    "step_time_variability",
    "flight_fraction",
    "walked_time",
    "release_time",
    "seed",
    "motor_gains",
)


def defaults() -> dict[str, Any]:
    """Default value of every option, plus derived robot numbers (mass, motor constants)."""
    return dict(_core.fox_defaults())


def run_seed(seed: int, i: int) -> int:
    """Seed of run ``i`` of ``objective(..., seed=seed)``: replay one run with ``simulate``."""
    return int(_core.fox_run_seed(int(seed), int(i)))


def _params_list(params: Any) -> list[float]:
    x = np.asarray(params, dtype=float)
    if x.shape != (8,):
        raise ValueError(f"invalid `params`: expected 8 gait parameters, got shape {x.shape}")
    return [float(v) for v in x]


def _seed(seed: Any, name: str = "seed") -> int:
    s = int(seed)
    if s != seed or s < 0 or s >= 2**64:
        raise ValueError(f"invalid `{name}`: expected an integer in [0, 2**64), got {seed!r}")
    return s


@dataclass
class FoxRun:
    """One simulated episode.

    Metrics: ``distance`` (m, hip travel from the first touchdown to the end or the fall),
    ``mean_velocity`` (m/s, distance / duration: the paper's V_i), ``fell``, ``fall_time``
    (s after the first touchdown, or None), ``steps`` (debounced touchdowns), ``energy`` (J
    drawn by the motors), ``positive_work`` (J), ``cost_of_transport`` (energy / (m g
    distance), inf without progress), ``mean_step_length`` (m, hip travel between
    consecutive touchdowns), ``step_variability`` and
    ``step_time_variability`` (coefficients of variation of step lengths and durations, nan
    with fewer than 3 steps), ``flight_fraction``, ``walked_time`` (s), ``release_time`` (s
    from release to the first touchdown), ``motor_gains`` (the 4 drawn gains).

    With ``record=True``, arrays sampled every ``record_every`` physics steps (n samples):
    ``t`` (n,) s relative to the first touchdown (negative before it), ``trunk_xy`` (n, 2)
    hip position in m, ``trunk_pitch`` (n,), ``joint_angles`` (n, 4) paper degrees
    [LH, LK, RH, RK], ``state`` (n,) FSM state 1-4 (0 before the first touchdown),
    ``contacts`` (n, 2) bool [left, right], ``knees`` and ``feet`` (n, 2, 2) positions
    [leg, xy], ``foot_forces`` (n, 2) N, ``springs`` (n, 2) compression m, ``torques``
    (n, 4) N m in the flexion direction. Otherwise these are None.
    """

    params: np.ndarray
    distance: float
    mean_velocity: float
    fell: bool
    fall_time: float | None
    steps: int
    energy: float
    positive_work: float
    cost_of_transport: float
    mean_step_length: float
    step_variability: float
    step_time_variability: float
    flight_fraction: float
    walked_time: float
    release_time: float
    seed: int
    motor_gains: list[float]
    duration: float = 12.0
    options: dict[str, Any] = field(default_factory=dict)
    t: np.ndarray | None = None
    trunk_xy: np.ndarray | None = None
    trunk_pitch: np.ndarray | None = None
    joint_angles: np.ndarray | None = None
    state: np.ndarray | None = None
    contacts: np.ndarray | None = None
    knees: np.ndarray | None = None
    feet: np.ndarray | None = None
    foot_forces: np.ndarray | None = None
    springs: np.ndarray | None = None
    torques: np.ndarray | None = None

    @property
    def recorded(self) -> bool:
        """True if the time series were recorded."""
        return self.t is not None

    @property
    def hip(self) -> np.ndarray | None:
        """Hip positions (n, 2), the same as ``trunk_xy``."""
        return self.trunk_xy

    def metrics(self) -> dict[str, Any]:
        """All scalar criteria as plain Python values (JSON-friendly except inf/nan)."""
        out = {k: getattr(self, k) for k in _METRICS}
        out["params"] = [float(v) for v in self.params]
        out["duration"] = self.duration
        return out

    @classmethod
    def _from_core(
        cls, d: dict[str, Any], params: Sequence[float], duration: float, options: dict
    ) -> FoxRun:
        kw = {k: d[k] for k in _METRICS}
        run = cls(
            params=np.array(params, dtype=float),
            duration=duration,
            options=dict(options),
            **kw,
        )
        rec = d.get("recording")
        if rec is not None:
            run.t = rec["t"]
            run.trunk_xy = rec["hip"]
            run.trunk_pitch = rec["trunk_pitch"]
            run.joint_angles = rec["angles_deg"]
            run.state = rec["state"]
            run.contacts = rec["contacts"]
            run.knees = rec["knees"]
            run.feet = rec["feet"]
            run.foot_forces = rec["foot_forces"]
            run.springs = rec["springs"]
            run.torques = rec["torques"]
        return run


def simulate(
    params: Any,
    *,
    duration: float = 12.0,
    seed: int = 0,
    record: bool = False,
    **options: Any,
) -> FoxRun:
    """Simulate one episode of gait ``params`` (8 values) and return a :class:`FoxRun`.

    The robot is released from a randomized pose (``seed``), the ``duration``-second clock
    starts at the first touchdown; options are listed in the module docstring.
    """
    p = _params_list(params)
    opts = dict(options, duration=float(duration), record=bool(record))
    d = _core.fox_simulate(p, _seed(seed), opts)
    return FoxRun._from_core(d, p, float(duration), options)


def simulate_batch(
    params: Any,
    seeds: Sequence[int],
    *,
    duration: float = 12.0,
    record: bool = False,
    **options: Any,
) -> list[FoxRun]:
    """Simulate episode ``i`` = (``params[i]``, ``seeds[i]``) for all i in parallel (Rust
    threads, GIL released). ``params``: shape (n, 8). Results do not depend on the number
    of threads."""
    x = np.asarray(params, dtype=float)
    if x.ndim != 2 or x.shape[1] != 8:
        raise ValueError(f"invalid `params`: expected shape (n, 8), got {x.shape}")
    seeds = [_seed(s, "seeds") for s in seeds]
    if len(seeds) != x.shape[0]:
        raise ValueError(
            f"invalid `seeds`: need one seed per parameter set, got {len(seeds)} for {x.shape[0]}"
        )
    rows = [[float(v) for v in row] for row in x]
    opts = dict(options, duration=float(duration), record=bool(record))
    ds = _core.fox_simulate_batch(rows, seeds, opts)
    return [FoxRun._from_core(d, r, float(duration), options) for d, r in zip(ds, rows)]


def _objective_runs(params: Any, n_runs: int, seed: int, options: dict) -> list[FoxRun]:
    if int(n_runs) != n_runs or n_runs < 1:
        raise ValueError(f"invalid `n_runs`: must be an integer >= 1, got {n_runs!r}")
    s = _seed(seed)
    p = _params_list(params)
    seeds = [run_seed(s, i) for i in range(int(n_runs))]
    return simulate_batch([p] * int(n_runs), seeds, **options)


def objective(params: Any, *, n_runs: int = 3, seed: int = 0, **options: Any) -> float:
    """Eq. 13 of the paper: minus the mean walking velocity (m/s) over ``n_runs`` runs with
    different noise (run i has seed ``run_seed(seed, i)``). Lower is better."""
    runs = _objective_runs(params, n_runs, seed, options)
    return -float(np.mean([r.mean_velocity for r in runs]))


def objective_details(
    params: Any, *, n_runs: int = 3, seed: int = 0, **options: Any
) -> dict[str, Any]:
    """The objective together with every criterion of every run, for a journal.

    Returns ``{"objective", "mean_velocity", "falls", "energy", "cost_of_transport",
    "step_variability", "runs": [FoxRun.metrics(), ...]}`` where the aggregated entries are
    means over the runs (``falls`` is a count).
    """
    return summarize_runs(_objective_runs(params, n_runs, seed, options))


def summarize_runs(runs: Sequence[FoxRun]) -> dict[str, Any]:
    """Eq. 13 and the mean of every criterion over already simulated runs.

    The dict of :func:`objective_details`: ``objective`` (minus the mean velocity),
    ``mean_velocity``, ``falls`` (a count), the means of ``energy``, ``cost_of_transport`` and
    ``step_variability``, and ``runs`` (each run's ``FoxRun.metrics()``).
    """
    v = float(np.mean([r.mean_velocity for r in runs]))

    def mean(key: str) -> float:
        return float(np.mean([getattr(r, key) for r in runs]))

    return {
        "objective": -v,
        "mean_velocity": v,
        "falls": int(sum(r.fell for r in runs)),
        "energy": mean("energy"),
        "cost_of_transport": mean("cost_of_transport"),
        "step_variability": mean("step_variability"),
        "runs": [r.metrics() for r in runs],
    }


# --------------------------------------------------------------------------- drawing

_LEG_COLORS = ("tab:blue", "tab:orange")
_JOINT_LABELS = ("left hip", "left knee", "right hip", "right knee")


def _require_recording(run: FoxRun) -> None:
    if not isinstance(run, FoxRun) or not run.recorded:
        raise ValueError("invalid `run`: need a FoxRun simulated with record=True")


def _new_figure(**kw):
    """A matplotlib Figure on an Agg canvas, without touching pyplot's global state (so a
    later ``--show`` still gets an interactive backend)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def plot_run(run: FoxRun, path: str | Path | None = None, *, title: str | None = None):
    """Plot joint angles, FSM state, contacts and hip motion over time.

    Writes the figure to ``path`` (any matplotlib format) if given and returns the figure.
    """
    _require_recording(run)
    t = run.t
    fig = _new_figure(figsize=(9, 8))
    axes = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1, 1, 1.5]})
    ax = axes[0]
    for j in range(4):
        ax.plot(
            t,
            run.joint_angles[:, j],
            color=_LEG_COLORS[j // 2],
            ls="-" if j % 2 == 0 else "--",
            label=_JOINT_LABELS[j],
        )
    p = run.params
    for leg, (th1, th2) in enumerate(((p[0], p[2]), (p[1], p[3]))):
        for th in (th1, th2):
            ax.axhline(th, color=_LEG_COLORS[leg], lw=0.6, ls=":")
    ax.set_ylabel("angle (paper deg)")
    ax.legend(ncol=4, fontsize=8, loc="upper right")
    axes[1].step(t, run.state, where="post", color="k")
    axes[1].set_yticks([0, 1, 2, 3, 4])
    axes[1].set_ylabel("FSM state")
    for leg in range(2):
        axes[2].fill_between(
            t,
            leg,
            leg + 0.8 * run.contacts[:, leg],
            step="post",
            color=_LEG_COLORS[leg],
            label=("left", "right")[leg],
        )
    axes[2].set_yticks([0.4, 1.4])
    axes[2].set_yticklabels(["left", "right"])
    axes[2].set_ylabel("contact")
    axes[3].plot(t, run.trunk_xy[:, 0] - run.trunk_xy[0, 0], color="k", label="hip x")
    ax2 = axes[3].twinx()
    ax2.plot(t, run.trunk_xy[:, 1], color="tab:green", label="hip height")
    ax2.set_ylabel("hip height (m)", color="tab:green")
    axes[3].set_ylabel("hip x (m)")
    axes[3].set_xlabel("time since first touchdown (s)")
    status = f"fell at {run.fall_time:.2f} s" if run.fell else "no fall"
    fig.suptitle(
        title or f"Fox: {run.mean_velocity:.3f} m/s, {run.steps} steps, {status} (seed {run.seed})"
    )
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    return fig


def _draw_frame(ax, run: FoxRun, i: int, window: float) -> None:
    hip = run.trunk_xy[i]
    ax.clear()
    ax.set_aspect("equal")
    ax.set_xlim(hip[0] - window / 2, hip[0] + window / 2)
    ax.set_ylim(-0.05, 0.6)
    ax.axhline(0.0, color="0.4", lw=1.5)
    x0 = math.floor((hip[0] - window / 2) * 10) / 10
    for xm in np.arange(x0, hip[0] + window / 2, 0.1):
        ax.plot([xm, xm - 0.02], [0, -0.02], color="0.6", lw=0.8)
    w, h = 0.10, 0.12
    ax.add_patch(_rect((hip[0] - w / 2, hip[1]), w, h, facecolor="0.75", edgecolor="k", lw=1.2))
    for leg in (1, 0):  # right leg behind
        k = run.knees[i, leg]
        f = run.feet[i, leg]
        c = _LEG_COLORS[leg]
        ax.plot([hip[0], k[0], f[0]], [hip[1], k[1], f[1]], color=c, lw=3, solid_capstyle="round")
        ax.add_patch(
            _circle(f, 0.02, facecolor=c if run.contacts[i, leg] else "white", edgecolor=c)
        )
    ax.plot(*hip, "ko", ms=4)
    ax.set_title(
        f"t = {run.t[i]:5.2f} s   state S{int(run.state[i])}   x = {hip[0]:.2f} m", fontsize=10
    )


def _rect(*a, **k):
    from matplotlib.patches import Rectangle

    return Rectangle(*a, **k)


def _circle(*a, **k):
    from matplotlib.patches import Circle

    return Circle(*a, **k)


def animate(
    run: FoxRun,
    path: str | Path,
    *,
    fps: int = 25,
    speed: float = 1.0,
    window: float = 1.2,
    max_frames: int | None = None,
) -> Path:
    """Write a stick-figure animation of a recorded run to ``path`` (``.gif`` via Pillow,
    ``.mp4`` via ffmpeg). ``speed`` > 1 plays faster than real time. Returns the path."""
    _require_recording(run)
    path = Path(path)
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"invalid `path`: expected a .gif or .mp4 file, got {path}")
    if fps <= 0 or speed <= 0:
        raise ValueError(f"invalid `fps`/`speed`: must be > 0, got {fps}, {speed}")
    from matplotlib import animation

    path.parent.mkdir(parents=True, exist_ok=True)
    dt = float(np.median(np.diff(run.t))) if len(run.t) > 1 else 1.0 / fps
    stride = max(1, round(speed / (fps * dt)))
    frames = list(range(0, len(run.t), stride))
    if max_frames is not None:
        frames = frames[: int(max_frames)]
    fig = _new_figure(figsize=(6, 3.6))
    ax = fig.subplots()
    anim = animation.FuncAnimation(
        fig, lambda i: _draw_frame(ax, run, i, window), frames=frames, blit=False
    )
    if path.suffix.lower() == ".gif":
        writer = animation.PillowWriter(fps=fps)
    else:
        writer = animation.FFMpegWriter(fps=fps)
    anim.save(str(path), writer=writer, dpi=80)
    return path


def save_frame(run: FoxRun, index: int, path: str | Path, *, window: float = 1.2) -> Path:
    """Save frame ``index`` of a recorded run as a still image (to inspect an animation)."""
    _require_recording(run)
    fig = _new_figure(figsize=(6, 3.6))
    _draw_frame(fig.subplots(), run, int(index), window)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    return Path(path)


# --------------------------------------------------------------------------- command line


def cli_fox_sim(argv: list[str] | None = None) -> int:
    """``gaitbo fox-sim``: simulate one gait and print, plot, animate or show it."""
    ap = argparse.ArgumentParser(
        prog="gaitbo fox-sim", description="Simulate one Fox gait (paper Section 3.3)."
    )
    ap.add_argument(
        "--params",
        nargs=8,
        type=float,
        metavar="X",
        help=f"the 8 gait parameters {', '.join(PARAMETER_NAMES)} (default: HAND_TUNED)",
    )
    ap.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    ap.add_argument("--duration", type=float, default=12.0, help="timed walk in s (12)")
    ap.add_argument("--runs", type=int, default=1, help="with > 1: report eq. 13 over runs")
    ap.add_argument("--no-noise", action="store_true", help="turn all noise off")
    ap.add_argument("--friction", type=float, help="floor friction coefficient")
    ap.add_argument("--slope", type=float, help="floor slope in degrees (+ = uphill)")
    ap.add_argument("--motor-gain", type=float, nargs=4, metavar="G", help="LH LK RH RK gains")
    ap.add_argument("--show", action="store_true", help="open a window with the animation")
    ap.add_argument("--out", type=Path, help="write an animation (.gif/.mp4)")
    ap.add_argument("--plot", type=Path, help="write joint angles/states/contacts (.png/.pdf)")
    ap.add_argument("--speed", type=float, default=1.0, help="animation speed-up (1)")
    ap.add_argument("--json", action="store_true", help="print the metrics as JSON")
    args = ap.parse_args(argv)
    from gaitbo.lab import run_command  # the exit statuses of every gaitbo command

    return run_command(_fox_sim_command, args, "fox-sim")


def _fox_sim_command(args: argparse.Namespace) -> int:
    params = np.array(args.params) if args.params is not None else HAND_TUNED
    options: dict[str, Any] = {}
    if args.no_noise:
        options["noise"] = False
    if args.friction is not None:
        options["friction"] = args.friction
    if args.slope is not None:
        options["slope"] = args.slope
    if args.motor_gain is not None:
        options["motor_gain"] = args.motor_gain
    if args.runs > 1:
        det = objective_details(
            params, n_runs=args.runs, seed=args.seed, duration=args.duration, **options
        )
        print(json.dumps(det, indent=2, default=str) if args.json else _summary_runs(det))
        return 0
    need_rec = bool(args.show or args.out or args.plot)
    run = simulate(params, duration=args.duration, seed=args.seed, record=need_rec, **options)
    if args.json:
        print(json.dumps(run.metrics(), indent=2, default=str))
    else:
        print(_summary(run))
    if args.plot:
        plot_run(run, args.plot)
        print(f"wrote {args.plot}")
    if args.out:
        animate(run, args.out, speed=args.speed)
        print(f"wrote {args.out}")
    if args.show:
        _show(run, args.speed)
    return 0


def _summary(run: FoxRun) -> str:
    status = f"fell at {run.fall_time:.2f} s" if run.fell else "did not fall"
    return (
        f"mean velocity {run.mean_velocity:.3f} m/s, distance {run.distance:.2f} m in "
        f"{run.duration:g} s, {status}; {run.steps} steps, step length "
        f"{run.mean_step_length:.3f} m (CV {run.step_variability:.2f}); energy "
        f"{run.energy:.1f} J, cost of transport {run.cost_of_transport:.2f}"
    )


def _summary_runs(det: dict[str, Any]) -> str:
    lines = [
        f"objective (eq. 13) {det['objective']:.4f}: mean velocity "
        f"{det['mean_velocity']:.3f} m/s, falls {det['falls']}/{len(det['runs'])}"
    ]
    for r in det["runs"]:
        lines.append(f"  seed {r['seed']}: {r['mean_velocity']:.3f} m/s, fell={r['fell']}")
    return "\n".join(lines)


def _show(run: FoxRun, speed: float) -> None:
    import matplotlib.pyplot as plt
    from matplotlib import animation

    dt = float(np.median(np.diff(run.t))) if len(run.t) > 1 else 0.02
    fps = 25
    stride = max(1, round(speed / (fps * dt)))
    fig, ax = plt.subplots(figsize=(7, 4))
    anim = animation.FuncAnimation(
        fig,
        lambda i: _draw_frame(ax, run, i, 1.2),
        frames=range(0, len(run.t), stride),
        interval=1000 / fps,
        repeat=False,
    )
    fig._fox_anim = anim  # keep a reference while the window is open
    plt.show()
