"""Fox falls: how often each optimizer makes the robot fall while it searches, and whether the
gait it recommends walks for minutes.

Protocol (per method and seed): 100 trials on Fox's 8 gait parameters (``fox.BOUNDS``), the
first 3 uniform random gaits; trial ``k`` is eq. 13 over 3 runs of 12 s with the noise seeds of
``gaitbo.experiments.fox.evaluate(x, seed, k)``, so every method sees the same noise at the
same trial. A trial *falls* if any of its three runs falls. Afterwards the method's recommended
gait walks 5 x 120 s on fresh noise (``check_gait``: seeds no optimization uses, the same for
every method). Recorded per (method, seed):

* ``fall_share``: the share of trials with a fall;
* ``first_walking_trial``: the first trial (1-based) whose three runs all walk, without a
  fall, faster than 0.3 m/s each (``null``: none did);
* the check: mean speed of the 5 x 120-s walks (m/s), their falls, and ``walks_2min``: no fall
  in any of them and each at least 0.1 m/s fast (``gaitbo.experiments.fox.WALK_SPEED``: a
  gait that stands still does not fall either, and does not walk);
* per trial: the mean speed (m/s) and the number of runs that fell.

Methods (``METHODS``):

* ``paper``: ``gaitbo fox --strategy paper`` (``gaitbo.experiments.fox.run_bo``), recommendation
  ``opt.recommend()``;
* ``fox-<strategy>``: ``run_bo(strategy=<strategy>)``, for the fall-aware strategies of
  ``gaitbo fox --strategy`` (an unknown strategy is refused by ``run_bo``);
* the libraries of ``peer_libs`` through their ask/tell adapters, objective ``y`` = eq. 13:
  ``random``, ``gaitbo`` (``BayesOpt`` defaults), ``optuna-tpe``, ``optuna-gp``, ``ax``, and
  with the suffix ``-falls`` the same library told every trial's falls: as an infeasible trial
  (Optuna's ``constraints_func``, Ax's outcome constraint; random search then recommends its
  best gait without a fall), or for gaitbo as ``BayesOpt.tell(..., falls=(k, 3))``; with the
  further suffix ``-ht`` the safe start's protocol: the first trial is ``HAND_TUNED`` and there
  are no random gaits (as ``fox-safe``).

Results are appended, one JSON line per (method, seed), to ``<out>/<method>.jsonl``; a
(method, seed) already in the file (same protocol) is skipped, so an interrupted campaign
resumes with the same command. ``--report`` prints the per-method table.

    nice -n 19 python benchmarks/fox_falls.py --methods paper,random --seeds 0-9
    nice -n 19 python benchmarks/fox_falls.py --methods optuna-tpe-falls --seeds 0-19 \\
        --max-minutes 9
    python benchmarks/fox_falls.py --report

The peers need the ``bench`` extra (``pip install "gaitbo[bench]"``).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

if os.path.dirname(os.path.abspath(__file__)) not in sys.path:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peer_libs  # noqa: E402
import records  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "data" / "fox_falls"
WALK_SPEED = 0.3
"""m/s: a trial *walks* if each of its runs is at least this fast without a fall."""
PEERS = ("random", "gaitbo", "optuna-tpe", "optuna-gp", "ax")
METHODS = ("paper", *PEERS, *(f"{p}-falls" for p in PEERS if p in peer_libs.CONSTRAINED))
"""Every method name the harness knows, besides ``fox-<strategy>``."""
DEFAULT_METHODS = (
    "paper",
    "random",
    "optuna-tpe",
    "optuna-tpe-falls",
    "optuna-gp",
    "optuna-gp-falls",
    "ax-falls",
)


def walks_check(speeds: list[float], falls: int) -> bool:
    """Whether the check *walks*: no fall in any of its walks, and each at least
    ``gaitbo.experiments.fox.WALK_SPEED`` (0.1 m/s) fast, so that a gait that stands still
    without falling does not count."""
    from gaitbo.experiments.fox import WALK_SPEED as MOVING

    return falls == 0 and min(speeds) >= MOVING


def _check_method(method: str) -> None:
    if method in METHODS or (method.startswith("fox-") and len(method) > 4):
        return
    if method.endswith("-ht") and method.removesuffix("-ht") in METHODS:
        return
    raise ValueError(f"method: unknown {method!r}; expected one of {METHODS} or fox-<strategy>")


def _run_fox(strategy: str, seed: int, evals: int, n_init: int) -> tuple[np.ndarray, list]:
    """``gaitbo fox``'s own loop; returns the recommendation and per-trial (speed, falls,
    run speeds, run falls)."""
    from gaitbo.experiments import fox as fe

    opt, records = fe.run_bo(evals=evals, seed=seed, n_init=n_init, strategy=strategy)
    trials = [
        (
            float(r["mean_velocity"]),
            int(r["falls"]),
            [float(u["mean_velocity"]) for u in r["runs"]],
            [bool(u["fell"]) for u in r["runs"]],
        )
        for r in records
    ]
    return np.asarray(opt.recommend()[0], dtype=float), trials


def _run_peer(method: str, seed: int, evals: int, n_init: int) -> tuple[np.ndarray, list]:
    """A ``peer_libs`` adapter on eq. 13, told falls as infeasible with ``-falls``."""
    from gaitbo import fox
    from gaitbo.experiments import fox as fe

    hand = method.endswith("-ht")
    method = method.removesuffix("-ht")
    constrained = method.endswith("-falls")
    lib = method.removesuffix("-falls")
    ad = peer_libs.make(lib, fox.BOUNDS, seed, 1 if hand else n_init, constraints=constrained)
    if hand:
        # The safe start's protocol: the hand-tuned gait first, no random gaits.
        ad._init = [np.array(fox.HAND_TUNED, dtype=float)]
    trials = []
    for k in range(evals):
        x = ad.ask()
        det = fe.evaluate(x, seed, k)
        y = fe.criterion_value(det, "speed")
        if y is None:  # a non-finite speed: the simulator failed; no library can take it
            raise RuntimeError(f"{method} seed {seed} trial {k + 1}: non-finite speed at {x}")
        ad.tell(x, y, falls=(int(det["falls"]), len(det["runs"])))
        trials.append(
            (
                float(det["mean_velocity"]),
                int(det["falls"]),
                [float(u["mean_velocity"]) for u in det["runs"]],
                [bool(u["fell"]) for u in det["runs"]],
            )
        )
    return ad.recommend(), trials


def _versions(method: str) -> dict[str, str]:
    out = {"gaitbo": peer_libs.version("gaitbo")}
    lib = method.removesuffix("-ht").removesuffix("-falls")
    if lib in peer_libs.PACKAGES and lib not in ("gaitbo", "random"):
        out[lib] = peer_libs.version(lib)
    return out


def run_one(
    method: str,
    seed: int,
    *,
    evals: int = 100,
    n_init: int = 3,
    check_duration: float = 120.0,
    check_seeds: int = 5,
) -> dict[str, Any]:
    """One (method, seed) of the protocol; returns the JSON record (see the module doc)."""
    from gaitbo.experiments import fox as fe

    _check_method(method)
    if evals < n_init or n_init < 1:
        raise ValueError(f"evals/n_init: need 1 <= n_init <= evals, got {n_init}, {evals}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    t0 = time.perf_counter()
    if method == "paper" or method.startswith("fox-"):
        strategy = "paper" if method == "paper" else method[4:]
        x_rec, trials = _run_fox(strategy, seed, evals, n_init)
    else:
        x_rec, trials = _run_peer(method, seed, evals, n_init)
    t_opt = time.perf_counter() - t0
    check = fe.check_gait(x_rec, duration=check_duration, n_seeds=check_seeds)
    wall = time.perf_counter() - t0
    falls = [t[1] for t in trials]
    walking = [
        k + 1 for k, (_, _, vs, fs) in enumerate(trials) if not any(fs) and min(vs) > WALK_SPEED
    ]
    return {
        "method": method,
        "seed": int(seed),
        "evals": int(evals),
        "n_init": int(n_init),
        "check_duration": float(check_duration),
        "check_seeds": int(check_seeds),
        "fall_share": float(np.mean([f > 0 for f in falls])),
        "trials_falling_all_runs": int(sum(f == len(t[3]) for f, t in zip(falls, trials))),
        "first_walking_trial": walking[0] if walking else None,
        "best_speed_seen": float(max(t[0] for t in trials)),
        "recommended_x": [round(float(v), 6) for v in x_rec],
        "check_mean_speed": float(check["mean_speed"]),
        "check_speeds": [round(float(v), 5) for v in check["speeds"]],
        "check_falls": int(check["falls"]),
        "walks_2min": walks_check(check["speeds"], int(check["falls"])),
        "speeds": [round(t[0], 4) for t in trials],
        "falls": falls,
        "optimization_s": round(t_opt, 2),
        "wall_s": round(wall, 2),
        "versions": _versions(method),
        "commit": records.commit(),
        "load_1min": round(load, 2),
        "machine": f"{platform.machine()} {os.cpu_count()} cpus",
        "date": time.strftime("%Y-%m-%d"),
    }


# ----------------------------------------------------------------------------- storage
def _key(r: dict[str, Any]) -> tuple:
    return (
        r["method"],
        int(r["seed"]),
        int(r["evals"]),
        int(r["n_init"]),
        float(r["check_duration"]),
        int(r["check_seeds"]),
    )


def load(out: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Every record of every ``<out>/*.jsonl`` (a line torn by a kill is skipped)."""
    return records.read(sorted(Path(out).glob("*.jsonl")))


def append(out: str | os.PathLike[str], rec: dict[str, Any]) -> None:
    """Append one record to ``<out>/<method>.jsonl`` durably (:func:`records.append`)."""
    records.append(Path(out) / f"{rec['method']}.jsonl", rec)


# ----------------------------------------------------------------------------- report
def _median(v: list[float]) -> float:
    return float(np.median(v)) if v else math.nan


def report(out: str | os.PathLike[str], methods: list[str] | None = None) -> str:
    """The per-method table (markdown) of the records in ``out``, one row per method and
    protocol (evaluations, initial gaits, check)."""
    recs = load(out)
    if not recs:
        raise ValueError(f"out: no records in {out}")
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in recs:
        k = (r["method"], r["evals"], r["n_init"], r["check_seeds"], r["check_duration"])
        groups.setdefault(k, []).append(r)
    order = {m: i for i, m in enumerate(METHODS)}
    keys = sorted(groups, key=lambda k: (k[1:], order.get(k[0], len(order)), k[0]))
    if methods:
        keys = [k for k in keys if k[0] in methods]
    if not keys:
        raise ValueError(f"methods: no records of {methods} in {out}")
    lines = [
        "| method | trials | seeds | walk 5 x 120 s without a fall | no fall in 5 x 120 s "
        "| median 2-min speed (m/s) | median fall share | median first walking trial (never) "
        "| median wall (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k in keys:
        rs = sorted(groups[k], key=lambda r: r["seed"])
        # a seed that never walked counts as later than any trial for the median
        first = [
            math.inf if r["first_walking_trial"] is None else r["first_walking_trial"] for r in rs
        ]
        never = sum(r["first_walking_trial"] is None for r in rs)
        mf = _median(first)
        mf_s = f"> {k[1]}" if math.isinf(mf) else f"{mf:g}"
        check = f"{k[3]} x {k[4]:g} s" if (k[3], k[4]) != (5, 120.0) else ""
        lines.append(
            f"| {k[0]}{' (' + check + ')' if check else ''} | {k[1]} | {len(rs)} "
            f"| {sum(r['walks_2min'] for r in rs)} of {len(rs)} "
            f"| {sum(r['check_falls'] == 0 for r in rs)} of {len(rs)} "
            f"| {_median([r['check_mean_speed'] for r in rs]):.3f} "
            f"| {_median([r['fall_share'] for r in rs]):.0%} "
            f"| {mf_s} ({never}) "
            f"| {_median([r['wall_s'] for r in rs]):.0f} |"
        )
    seeds = sorted({r["seed"] for k in keys for r in groups[k]})
    lines.append("")
    lines.append(
        f"Seeds {records.seed_text(seeds)}; 3 x 12-s runs per trial, the first {keys[0][2]} trials "
        "uniform random; a trial falls if any of its runs falls; a trial walks if all three runs "
        f"are faster than {WALK_SPEED} m/s without a fall; the check walks the recommended gait "
        "on fresh noise, and walks if none of its walks falls and each is at least 0.1 m/s fast "
        "(a gait that stands still does not fall)."
    )
    return "\n".join(lines)


def figure(out: str | os.PathLike[str], methods: list[str], path: str | os.PathLike[str]) -> None:
    """Speed and falls per trial of ``methods`` (the default protocol's records in ``out``):
    the median over seeds of each trial's measured speed (eq. 13, m/s) with the quartiles
    shaded, and the share of seeds in which trial k fell (a run of 3 or more), averaged over
    a window of 9 trials. Saved as PNG."""
    from gaitbo.plotting import legend_below, save, style

    recs = [r for r in load(out) if r["evals"] == 100 and r["check_seeds"] == 5]
    with style() as plt:
        fig, (top, bot) = plt.subplots(2, 1, figsize=(7.0, 5.6), sharex=True)
        for m in methods:
            rs = [r for r in recs if r["method"] == m]
            if not rs:
                raise ValueError(f"methods: no records of {m!r} in {out}")
            v = np.array([r["speeds"] for r in rs], dtype=float)
            f = np.array([[k > 0 for k in r["falls"]] for r in rs], dtype=float)
            k = np.arange(1, v.shape[1] + 1)
            q1, med, q3 = np.percentile(v, [25, 50, 75], axis=0)
            (line,) = top.plot(k, med, lw=1.4, label=f"{m} ({len(rs)} seeds)")
            top.fill_between(k, q1, q3, color=line.get_color(), alpha=0.15, lw=0)
            w = 9
            # A centred mean over the trials that exist (fewer at both ends).
            share = np.convolve(f.mean(axis=0), np.ones(w), mode="same") / np.convolve(
                np.ones(len(k)), np.ones(w), mode="same"
            )
            bot.plot(k, share, lw=1.4, color=line.get_color())
        top.set_ylabel("speed of trial k (m/s)\nmedian, quartiles shaded")
        bot.set_ylabel("share of seeds whose\ntrial k fell (window 9)")
        bot.set_xlabel("trial k")
        bot.set_ylim(0, 1)
        top.set_title("Fox: speed and falls per trial (100 trials, eq. 13 over 3 runs of 12 s)")
        fig.tight_layout()
        legend_below(bot, *top.get_legend_handles_labels()[:1])
        save(fig, path)


# ----------------------------------------------------------------------------- main
parse_seeds = records.parse_seeds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="data folder (%(default)s)")
    ap.add_argument("--methods", default=",".join(DEFAULT_METHODS), help="comma-separated")
    ap.add_argument(
        "--seeds", default="0-9", help="A-B, a comma list (of seeds or ranges) or one seed (0-9)"
    )
    ap.add_argument("--evals", type=int, default=100, help="trials per run (100)")
    ap.add_argument("--n-init", type=int, default=3, help="uniform random initial gaits (3)")
    ap.add_argument("--check-duration", type=float, default=120.0, help="s per check walk (120)")
    ap.add_argument("--check-seeds", type=int, default=5, help="check walks (5)")
    ap.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        help="start no new run after this many minutes (the rest resumes next time)",
    )
    ap.add_argument("--report", action="store_true", help="only print the table")
    ap.add_argument(
        "--figure",
        type=Path,
        help="only draw speed and falls per trial of --methods to this PNG",
    )
    args = ap.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        if args.report:
            print(report(args.out))
            return 0
        if args.figure is not None:
            figure(args.out, [m for m in args.methods.split(",") if m], args.figure)
            print(f"wrote {args.figure}")
            return 0
        methods = [m for m in args.methods.split(",") if m]
        for m in methods:
            _check_method(m)
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        print(f"fox_falls: error: {exc}", file=sys.stderr)
        return 2
    proto = (args.evals, args.n_init, float(args.check_duration), args.check_seeds)
    done = {_key(r) for r in load(args.out)}
    todo = [(m, s) for m in methods for s in seeds if (m, s, *proto) not in done]
    print(f"{len(todo)} runs to do ({len(methods) * len(seeds) - len(todo)} already done)")
    t0 = time.perf_counter()
    for i, (m, s) in enumerate(todo, 1):
        if args.max_minutes is not None and time.perf_counter() - t0 > 60 * args.max_minutes:
            print(f"--max-minutes reached: {len(todo) - i + 1} runs left for the next call")
            break
        try:
            rec = run_one(
                m,
                s,
                evals=args.evals,
                n_init=args.n_init,
                check_duration=args.check_duration,
                check_seeds=args.check_seeds,
            )
        except peer_libs.MissingPeer as exc:
            print(f"{m}: skipped: {exc}", file=sys.stderr)
            continue
        append(args.out, rec)
        first = rec["first_walking_trial"]
        print(
            f"[{i}/{len(todo)}] {m} seed {s}: fall share {rec['fall_share']:.0%}, first walking "
            f"trial {first if first is not None else 'none'}, check "
            f"{rec['check_mean_speed']:.3f} m/s with {rec['check_falls']} falls "
            f"({rec['wall_s']:.0f} s)",
            flush=True,
        )
    print(report(args.out, methods))
    return 0


if __name__ == "__main__":
    sys.exit(main())
