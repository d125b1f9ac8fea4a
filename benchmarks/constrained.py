"""Constrained optimization with a known optimum: how close each optimizer gets to the best
feasible value, how many infeasible trials it spends on the way, and whether the point it
recommends is feasible.

Problems (``PROBLEMS``; each optimum verified here with scipy, see :func:`verify_optimum`):

* ``gramacy``: the toy problem of Gramacy et al. (2016, "Modeling an augmented Lagrangian for
  blackbox constrained optimization", Technometrics 58): minimize ``f(x) = x1 + x2`` on
  ``[0, 1]^2`` subject to ``c1(x) = 1.5 - x1 - 2 x2 - 0.5 sin(2 pi (x1^2 - 2 x2)) <= 0`` and
  ``c2(x) = x1^2 + x2^2 - 1.5 <= 0``. The objective is measured at infeasible points too;
  published optimum about 0.5998 at about (0.1954, 0.4044). 46% of the box is feasible.
* ``branin-crash``: Branin on ``[-5, 10] x [0, 15]``, where every point outside the disk of
  radius 5 around the centre of the box, ``(x1 - 2.5)^2 + (x2 - 7.5)^2 > 25``, *crashes*: it
  returns no value at all. The crash region holds all three unconstrained minima (0.397887);
  the constrained optimum, 0.458377 at (3.0985, 2.5359), lies on the rim of the disk. 35% of
  the box is feasible.

Protocol (per problem, method and seed): 40 evaluations, the first 3 of them the uniform
random points of ``peer_libs.initial_design(bounds, seed, 3)``, the same for every method of a
seed; one point asked and told at a time. What each method is told of an infeasible trial:

* ``gaitbo-cei``: ``BayesOpt(bounds, seed=seed, n_init=0, acquisition="ei")``, the fall model
  on (its default ``"gp-logit"``): every trial is told with ``falls=(1, 1)`` if infeasible,
  ``(0, 1)`` if feasible, so EI is weighted by the model's ``P(feasible)`` (constrained EI,
  Gardner et al. 2014). On ``gramacy`` the infeasible trial's value is told; a crash is told
  ``tell(x, None, failed=True, reason="crash", falls=(1, 1))`` (a failure without a value,
  which the objective model sees at gaitbo's penalty, ``on_error="penalize"``).
* ``gaitbo-bound``: ``BayesOpt(bounds, seed=seed, n_init=0, max_fall_risk=0.5)``, the defaults
  (GP-UCB) otherwise, told the same. The bound was set at 0.5 before any run, for a reason
  of principle: both optima lie on the boundary of the feasible set, where a calibrated
  classifier says ``P(infeasible)`` of about one half, so any tighter bound keeps the search
  off the optimum, while 0.5 still excludes every point the model believes more likely
  infeasible than not.
* ``gaitbo-plain``: ``BayesOpt(bounds, seed=seed, n_init=0, fall_model="none")``, the defaults
  otherwise: an infeasible trial (on both problems) is told as a failure without a value,
  ``tell(x, None, failed=True, reason="infeasible")``, with no fall counts, so it is only
  penalized (``on_error="penalize"``: the worst successful value so far plus 0.1 of their
  spread, 1.0 while there is none).
* ``gaitbo-cei-novalue`` (a diagnostic, not one of the compared methods): ``gaitbo-cei`` told
  every infeasible trial as a failure without its value, ``tell(x, None, failed=True,
  reason="infeasible", falls=(1, 1))``, also on ``gramacy``; it shows what the objective
  values of infeasible points do to ``gaitbo-cei`` (on ``branin-crash`` it is ``gaitbo-cei``).
* the peers, through ``peer_libs.make(lib, bounds, seed, 3, constraints=True)``:
  ``random`` (uniform; recommends its best feasible point), ``optuna-tpe`` and
  ``optuna-gp`` (Optuna's ``constraints_func``, 1.0 for an infeasible trial, 0.0 otherwise),
  ``ax`` (Ax's ``Client``, outcome constraint ``infeasible <= 0.5`` on a 0/1 metric). Each
  trial is told ``tell(x, y, feasible=...)``; on ``gramacy`` ``y`` is ``f(x)``, and for a
  crash, which has no value and which no adapter can take without one, ``y`` is gaitbo's
  penalty rule applied to the feasible values told so far (worst plus 0.1 of their spread,
  1.0 while there is none), fixed when told, as gaitbo fixes it.

Recorded per (problem, method, seed), one JSON line appended to
``<out>/<problem>/<method>.jsonl`` (a record already there, same protocol, is skipped, so an
interrupted campaign resumes with the same command):

* ``best_feasible``: per trial, the best feasible value found so far (``null`` until the first
  feasible trial), so ``regret = best_feasible - optimum`` is the regret curve;
* ``final_regret`` (``null``: no feasible trial at all), ``first_feasible_trial`` (1-based);
* the recommendation: ``recommended_x``, ``recommended_feasible`` and ``recommended_regret``
  (its true ``f`` minus the optimum, ``null`` if infeasible or if there was none);
* ``infeasible_trials``, ``feasible`` (per trial), ``wall_s``, ``versions``, the commit, the
  1-min load and the machine.

``--report`` prints, per problem, a markdown table. Commands (peers need the ``bench`` extra,
``pip install "gaitbo[bench]"``; Optuna's GPSampler and Ax need torch, here in the benchmark
virtualenv):

    nice -n 19 python benchmarks/constrained.py --methods gaitbo-cei,gaitbo-bound,gaitbo-plain,\\
        random,optuna-tpe --seeds 0-19 --max-minutes 9
    nice -n 19 /work/benchenv/bin/python benchmarks/constrained.py --methods optuna-gp,ax \\
        --seeds 0-19 --max-minutes 9
    python benchmarks/constrained.py --report
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

if os.path.dirname(os.path.abspath(__file__)) not in sys.path:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peer_libs  # noqa: E402
import records  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "data" / "constrained"
GAITBO = ("gaitbo-cei", "gaitbo-bound", "gaitbo-plain", "gaitbo-cei-novalue")
PEERS = ("random", "optuna-tpe", "optuna-gp", "ax")
METHODS = (*GAITBO[:3], *PEERS, GAITBO[3])
"""Every method the harness knows, in the order the report lists them."""
MAX_FALL_RISK = 0.5
"""``gaitbo-bound``'s ``max_fall_risk`` (why 0.5: see the module docstring)."""
PENALTY_MARGIN = 0.1
"""The share of the spread of the feasible values added to the worst of them to make the
value the peers are told for a crash (gaitbo's own ``on_error="penalize"`` rule)."""


# ----------------------------------------------------------------------------- problems
def gramacy_f(x: Any) -> float:
    """``x1 + x2``."""
    return float(x[0] + x[1])


def gramacy_constraints(x: Any) -> tuple[float, float]:
    """``(c1, c2)`` of Gramacy et al. (2016); feasible iff both are <= 0."""
    x1, x2 = float(x[0]), float(x[1])
    c1 = 1.5 - x1 - 2.0 * x2 - 0.5 * math.sin(2.0 * math.pi * (x1 * x1 - 2.0 * x2))
    c2 = x1 * x1 + x2 * x2 - 1.5
    return c1, c2


def branin(x: Any) -> float:
    """Branin(-Hoo) with its usual constants; minimum 0.397887 at three points."""
    x1, x2 = float(x[0]), float(x[1])
    b, c, t = 5.1 / (4.0 * math.pi**2), 5.0 / math.pi, 1.0 / (8.0 * math.pi)
    return (x2 - b * x1 * x1 + c * x1 - 6.0) ** 2 + 10.0 * (1.0 - t) * math.cos(x1) + 10.0


CRASH_CENTRE = (2.5, 7.5)
CRASH_RADIUS = 5.0
"""``branin-crash`` returns a value only inside this disk (the centre of the box)."""


def branin_disk(x: Any) -> tuple[float]:
    """``(x1 - 2.5)^2 + (x2 - 7.5)^2 - 25``: the point crashes iff this is > 0."""
    return ((float(x[0]) - CRASH_CENTRE[0]) ** 2 + (float(x[1]) - CRASH_CENTRE[1]) ** 2 - 25.0,)


@dataclass(frozen=True)
class Problem:
    """One constrained test problem (minimized).

    ``bounds`` is (d, 2); ``constraints(x)`` returns the constraint values, feasible iff all
    are <= 0; ``crash``: an infeasible point returns no value at all. ``optimum`` and
    ``x_opt`` are the verified constrained optimum (see :func:`verify_optimum`)."""

    name: str
    bounds: tuple[tuple[float, float], ...]
    f: Callable[[Any], float]
    constraints: Callable[[Any], tuple[float, ...]]
    crash: bool
    optimum: float
    x_opt: tuple[float, ...]
    evals: int = 40

    def feasible(self, x: Any) -> bool:
        """Whether ``x`` meets every constraint."""
        return all(c <= 0.0 for c in self.constraints(x))


PROBLEMS: dict[str, Problem] = {
    # Optimum: a 2001 x 2001 grid (best feasible 0.6000 at (0.1965, 0.4035)), then SLSQP
    # (ftol 1e-14) from the 50 best feasible grid points; the best converged feasible end
    # point is 0.5997881 at (0.195123, 0.404665), c1 = 9e-14: the published 0.5998 at
    # (0.1954, 0.4044) to 4 digits.
    "gramacy": Problem(
        name="gramacy",
        bounds=((0.0, 1.0), (0.0, 1.0)),
        f=gramacy_f,
        constraints=gramacy_constraints,
        crash=False,
        optimum=0.5997881,
        x_opt=(0.195123, 0.404665),
    ),
    # Optimum: a 1501 x 1501 grid (best feasible 0.4602 at (3.10, 2.54)), then SLSQP
    # (ftol 1e-14) from every 20th of the 2000 best feasible grid points: all converge to
    # 0.458377 at (3.0985, 2.5359), on the rim of the disk.
    "branin-crash": Problem(
        name="branin-crash",
        bounds=((-5.0, 10.0), (0.0, 15.0)),
        f=branin,
        constraints=branin_disk,
        crash=True,
        optimum=0.4583770,
        x_opt=(3.098466, 2.535945),
    ),
}


def verify_optimum(problem: Problem, grid: int = 801, starts: int = 40) -> tuple[float, np.ndarray]:
    """The constrained optimum of ``problem`` recomputed: the best feasible points of a
    ``grid x grid`` grid, each refined by SLSQP under the constraints; returns the best
    converged feasible ``(value, x)``. Needs scipy."""
    from scipy.optimize import minimize

    b = np.asarray(problem.bounds, dtype=float)
    axes = [np.linspace(lo, hi, grid) for lo, hi in b]
    pts = np.stack([g.ravel() for g in np.meshgrid(*axes)], axis=1)
    vals = np.array([problem.f(p) if problem.feasible(p) else np.inf for p in pts])
    order = np.argsort(vals)[:starts]
    cons = [
        {"type": "ineq", "fun": (lambda x, i=i: -problem.constraints(x)[i])}
        for i in range(len(problem.constraints(pts[0])))
    ]
    best_v, best_x = math.inf, None
    for i in order:
        r = minimize(
            problem.f,
            pts[i],
            method="SLSQP",
            bounds=b.tolist(),
            constraints=cons,
            options={"ftol": 1e-14, "maxiter": 500},
        )
        ok = all(c <= 1e-9 for c in problem.constraints(r.x))
        if r.success and ok and r.fun < best_v:
            best_v, best_x = float(r.fun), np.asarray(r.x, dtype=float)
    if best_x is None:
        raise RuntimeError(f"{problem.name}: SLSQP converged to no feasible point")
    return best_v, best_x


# ----------------------------------------------------------------------------- methods
def crash_penalty(feasible_values: list[float]) -> float:
    """The value a peer is told for a crash: the worst feasible value so far plus
    ``PENALTY_MARGIN`` of their spread (spread 1 for a single value), 1.0 while there is none:
    gaitbo's ``on_error="penalize"`` rule."""
    if not feasible_values:
        return 1.0
    worst, best = max(feasible_values), min(feasible_values)
    spread = worst - best if worst > best else 1.0
    return worst + PENALTY_MARGIN * spread


def _gaitbo_settings(method: str) -> dict[str, Any]:
    if method in ("gaitbo-cei", "gaitbo-cei-novalue"):
        return {"acquisition": "ei"}
    if method == "gaitbo-bound":
        return {"max_fall_risk": MAX_FALL_RISK}
    if method == "gaitbo-plain":
        return {"fall_model": "none"}
    raise ValueError(f"method: {method!r} is not one of {GAITBO}")


def _run_gaitbo(
    method: str, problem: Problem, seed: int, evals: int, n_init: int
) -> tuple[list, list, list, np.ndarray | None]:
    """``BayesOpt`` on ``problem``; returns (points, values or None, feasible, recommendation)."""
    from gaitbo import BayesOpt

    opt = BayesOpt(np.asarray(problem.bounds), seed=seed, n_init=0, **_gaitbo_settings(method))
    init = list(peer_libs.initial_design(problem.bounds, seed, n_init))
    xs, ys, ok = [], [], []
    for _ in range(evals):
        trial = None
        if init:
            x = init.pop(0)
        else:
            trial = opt.ask()
            x = np.asarray(trial, dtype=float)
        feas = problem.feasible(x)
        y = problem.f(x) if (feas or not problem.crash) else None
        target = trial if trial is not None else x
        if method == "gaitbo-cei-novalue" and not feas:
            opt.tell(target, None, failed=True, reason="infeasible", falls=(1, 1))
        elif method == "gaitbo-plain":
            if feas:
                opt.tell(target, y)
            else:
                opt.tell(target, None, failed=True, reason="infeasible")
        elif y is None:
            opt.tell(target, None, failed=True, reason="crash", falls=(1, 1))
        else:
            opt.tell(target, y, falls=(0, 1) if feas else (1, 1))
        xs.append(np.asarray(x, dtype=float))
        ys.append(y)
        ok.append(feas)
    try:
        rec = np.asarray(opt.recommend()[0], dtype=float)
    except ValueError:  # no trial with a value: nothing to recommend
        rec = None
    return xs, ys, ok, rec


def _run_peer(
    method: str, problem: Problem, seed: int, evals: int, n_init: int
) -> tuple[list, list, list, np.ndarray | None]:
    """A ``peer_libs`` adapter with ``constraints=True`` on ``problem``."""
    ad = peer_libs.make(method, problem.bounds, seed, n_init, constraints=True)
    xs, ys, ok, told_ok = [], [], [], []
    for _ in range(evals):
        x = ad.ask()
        feas = problem.feasible(x)
        y = problem.f(x) if (feas or not problem.crash) else None
        ad.tell(x, y if y is not None else crash_penalty(told_ok), feasible=feas)
        if feas:
            told_ok.append(y)
        xs.append(x)
        ys.append(y)
        ok.append(feas)
    return xs, ys, ok, ad.recommend()


def _versions(method: str) -> dict[str, str]:
    out = {"gaitbo": peer_libs.version("gaitbo")}
    if method in PEERS and method != "random":
        out[method] = peer_libs.version(method)
    return out


def run_one(
    problem: str, method: str, seed: int, *, evals: int | None = None, n_init: int = 3
) -> dict[str, Any]:
    """One (problem, method, seed) of the protocol; returns the JSON record (module doc).
    ``evals`` defaults to the problem's budget (40)."""
    if problem not in PROBLEMS:
        raise ValueError(f"problem: unknown {problem!r}; expected one of {tuple(PROBLEMS)}")
    if method not in METHODS:
        raise ValueError(f"method: unknown {method!r}; expected one of {METHODS}")
    p = PROBLEMS[problem]
    evals = p.evals if evals is None else int(evals)
    if not 1 <= n_init <= evals:
        raise ValueError(f"evals/n_init: need 1 <= n_init <= evals, got {n_init}, {evals}")
    load_avg = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    t0 = time.perf_counter()
    run = _run_gaitbo if method in GAITBO else _run_peer
    xs, ys, ok, rec = run(method, p, int(seed), evals, n_init)
    wall = time.perf_counter() - t0
    best, curve = math.inf, []
    for y, feas in zip(ys, ok):
        if feas:
            best = min(best, y)
        curve.append(None if math.isinf(best) else round(best, 7))
    rec_ok = rec is not None and p.feasible(rec)
    first = next((k + 1 for k, f in enumerate(ok) if f), None)
    return {
        "problem": problem,
        "method": method,
        "seed": int(seed),
        "evals": evals,
        "n_init": int(n_init),
        "optimum": p.optimum,
        "best_feasible": curve,
        "final_regret": None if curve[-1] is None else round(curve[-1] - p.optimum, 7),
        "first_feasible_trial": first,
        "infeasible_trials": int(sum(not f for f in ok)),
        "feasible": [bool(f) for f in ok],
        "recommended_x": None if rec is None else [round(float(v), 6) for v in rec],
        "recommended_feasible": bool(rec_ok),
        "recommended_regret": round(p.f(rec) - p.optimum, 7) if rec_ok else None,
        "x": [[round(float(v), 5) for v in x] for x in xs],
        "wall_s": round(wall, 2),
        "versions": _versions(method),
        "commit": records.commit(),
        "load_1min": round(load_avg, 2),
        "machine": f"{platform.machine()} {os.cpu_count()} cpus",
        "date": time.strftime("%Y-%m-%d"),
    }


# ----------------------------------------------------------------------------- storage
def _key(r: dict[str, Any]) -> tuple:
    return (r["problem"], r["method"], int(r["seed"]), int(r["evals"]), int(r["n_init"]))


def load(out: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Every record of every ``<out>/<problem>/*.jsonl`` (a line torn by a kill is skipped)."""
    return records.read(sorted(Path(out).glob("*/*.jsonl")))


def append(out: str | os.PathLike[str], rec: dict[str, Any]) -> None:
    """Append one record to ``<out>/<problem>/<method>.jsonl`` durably (:func:`records.append`)."""
    records.append(Path(out) / rec["problem"] / f"{rec['method']}.jsonl", rec)


# ----------------------------------------------------------------------------- report
def _median(v: list[float]) -> float:
    return float(np.median(v)) if v else math.nan


def _fmt(v: float) -> str:
    if math.isnan(v):
        return "-"
    if math.isinf(v):
        return "none feasible"
    return f"{v:.2g}" if abs(v) < 0.01 else f"{v:.3f}"


def _regret(v: float | None) -> float:
    return math.inf if v is None else float(v)


def report(
    out: str | os.PathLike[str],
    problems: list[str] | None = None,
    methods: list[str] | None = None,
) -> str:
    """Per problem, the per-method table (markdown) of the records in ``out``.

    Medians over seeds; a run without a feasible trial, or whose recommendation is
    infeasible, counts as worse than any feasible result (infinite regret) in its median."""
    recs = load(out)
    if not recs:
        raise ValueError(f"out: no records in {out}")
    order = {m: i for i, m in enumerate(METHODS)}
    blocks = []
    for prob in problems or list(PROBLEMS):
        groups: dict[tuple, list[dict[str, Any]]] = {}
        for r in recs:
            if r["problem"] == prob and (not methods or r["method"] in methods):
                groups.setdefault((r["method"], r["evals"], r["n_init"]), []).append(r)
        if not groups:
            continue
        p = PROBLEMS[prob]
        lines = [
            f"**{prob}** (optimum {p.optimum:.6g} at ({', '.join(f'{v:.4f}' for v in p.x_opt)}))",
            "",
            "| method | evals | seeds | median regret, best feasible after 20 "
            "| median regret, best feasible at the end | median regret of the recommendation "
            "| recommendation feasible | median infeasible trials | median wall (s) |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        keys = sorted(groups, key=lambda k: (k[1:], order.get(k[0], len(order))))
        for k in keys:
            rs = sorted(groups[k], key=lambda r: r["seed"])
            at20 = [
                math.inf if r["best_feasible"][19] is None else r["best_feasible"][19] - p.optimum
                for r in rs
                if len(r["best_feasible"]) >= 20
            ]
            lines.append(
                f"| {k[0]} | {k[1]} | {len(rs)} | {_fmt(_median(at20))} "
                f"| {_fmt(_median([_regret(r['final_regret']) for r in rs]))} "
                f"| {_fmt(_median([_regret(r['recommended_regret']) for r in rs]))} "
                f"| {sum(r['recommended_feasible'] for r in rs)} of {len(rs)} "
                f"| {_median([r['infeasible_trials'] for r in rs]):g} "
                f"| {_median([r['wall_s'] for r in rs]):.1f} |"
            )
        seeds = sorted({r["seed"] for k in keys for r in groups[k]})
        lines.append("")
        lines.append(
            f"Seeds {records.seed_text(seeds)} (the seeds column: how many of them each "
            "method ran); "
            f"the first {keys[0][2]} evaluations are the same uniform "
            "random points for every method of a seed; regret = best feasible value - optimum; "
            "a run without a feasible point, or an infeasible recommendation, counts as worse "
            "than any in the medians."
        )
        blocks.append("\n".join(lines))
    if not blocks:
        raise ValueError(f"problems/methods: no records of {problems} / {methods} in {out}")
    return "\n\n".join(blocks)


# ----------------------------------------------------------------------------- main
parse_seeds = records.parse_seeds


def _names(text: str, known: tuple[str, ...], what: str) -> list[str]:
    names = [m for m in text.split(",") if m]
    for m in names:
        if m not in known:
            raise ValueError(f"{what}: unknown {m!r}; expected one of {known}")
    return names


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="data folder (%(default)s)")
    ap.add_argument("--problems", default=",".join(PROBLEMS), help="comma-separated (all)")
    ap.add_argument(
        "--methods",
        default=",".join(m for m in METHODS if m != "gaitbo-cei-novalue"),
        help="comma-separated (all but the diagnostic gaitbo-cei-novalue)",
    )
    ap.add_argument(
        "--seeds", default="0-19", help="A-B, a comma list (of seeds or ranges) or one seed"
    )
    ap.add_argument("--evals", type=int, default=None, help="evaluations per run (40)")
    ap.add_argument("--n-init", type=int, default=3, help="shared uniform random points (3)")
    ap.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        help="start no new run after this many minutes (the rest resumes next time)",
    )
    ap.add_argument("--report", action="store_true", help="only print the tables")
    args = ap.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        problems = _names(args.problems, tuple(PROBLEMS), "problems")
        methods = _names(args.methods, METHODS, "methods")
        if args.report:
            print(report(args.out, problems, methods))
            return 0
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        print(f"constrained: error: {exc}", file=sys.stderr)
        return 2
    done = {_key(r) for r in load(args.out)}
    # seed-major, so that a limited time covers the first seeds of every method and problem
    todo = [
        (p, m, s)
        for s in seeds
        for p in problems
        for m in methods
        if (p, m, s, args.evals or PROBLEMS[p].evals, args.n_init) not in done
    ]
    total = len(problems) * len(methods) * len(seeds)
    print(f"{len(todo)} runs to do ({total - len(todo)} already done)", flush=True)
    t0 = time.perf_counter()
    for i, (p, m, s) in enumerate(todo, 1):
        if args.max_minutes is not None and time.perf_counter() - t0 > 60 * args.max_minutes:
            print(f"--max-minutes reached: {len(todo) - i + 1} runs left for the next call")
            break
        try:
            rec = run_one(p, m, s, evals=args.evals, n_init=args.n_init)
        except peer_libs.MissingPeer as exc:
            print(f"{p} {m}: skipped: {exc}", file=sys.stderr)
            continue
        append(args.out, rec)
        reg = rec["final_regret"]
        print(
            f"[{i}/{len(todo)}] {p} {m} seed {s}: regret "
            f"{'none feasible' if reg is None else f'{reg:.3g}'}, recommendation "
            f"{'feasible' if rec['recommended_feasible'] else 'infeasible'}, "
            f"{rec['infeasible_trials']} infeasible trials ({rec['wall_s']:.1f} s)",
            flush=True,
        )
    try:
        print(report(args.out, problems, methods))
    except ValueError as exc:
        print(f"constrained: {exc}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
