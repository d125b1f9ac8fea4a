"""gaitbo against its peers: egobox, scikit-optimize and bayesian-optimization.

The limbo protocol (Branin, Goldstein-Price, Six-hump camel, Hartmann-3, Hartmann-6, 4-D
Rastrigin; 10 uniform random points then 190 iterations), the same functions with additive
Gaussian noise, and the default StochasticLQR (15 + 200, every evaluation a fresh noisy rollout
of ``log(J/N)``). Per library, problem and seed it records

* the simple regret at the library's *recommended* point, measured on the noise-free function
  (for the LQR: the exact expected log cost minus its optimum), after every iteration;
* the optimizer overhead of every iteration: wall time spent in the library, objective excluded.

What each library recommends is what its user gets back: gaitbo the evaluated point of lowest
posterior mean (``BayesOpt.recommend``), egobox ``x_opt``, scikit-optimize ``result.x`` and
bayesian-optimization ``max`` (the three peers: the best *observed* point). Every library starts
from the same uniform random initial points (seeded per seed) and sees the same noise draws.
Peers run with their defaults; gaitbo with its defaults, on the noise-free functions also as
``gaitbo-det`` (``min_noise_variance=1e-14``: the user declares the objective deterministic, as
egobox assumes by default), and on the LQR also with the settings of
``gaitbo lqr`` (Matern-5/2, ``log-log-tail``, a larger acquisition search; docs/lqr.md).
``gaitbo-log-tail`` and ``gaitbo-log-log-tail`` are the defaults with the output transform
fixed instead of ``"auto"`` (in the table only, not in the figures). ``gaitbo-lownoise``
(noisy problems and the LQR) adds ``noise_prior="low"``: the user declares the measurement
noise small (a std of a few percent of the spread of the results), as ``gaitbo-det`` declares
it absent.

Noise of the noisy versions: sigma = 5 % of (median of f over the box - f_opt), the median
from 4,096 uniform points with a fixed seed (the values are printed in the report).

Every finished run is appended to ``<out>/runs.jsonl`` at once (fsync), so an interrupted
benchmark resumes where it stopped; ``--report`` (also run at the end) writes
``<out>/peers.md``, ``<out>/peers.json`` and the figures ``peers_regret.png`` and
``peers_overhead.png``.

Usage (the extra ``bench`` installs the peers)::

    pip install ".[bench]"
    python benchmarks/peers.py --out results/bench/peers --seeds 10 --jobs 2
    python benchmarks/peers.py --out results/bench/peers --report
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import traceback
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

LIBRARIES = (
    "gaitbo",
    "gaitbo-wide",
    "gaitbo-det",
    "gaitbo-lownoise",
    "gaitbo-lqr",
    "gaitbo-log-tail",
    "gaitbo-log-log-tail",
    "egobox",
    "skopt",
    "bayes_opt",
)
# gaitbo's defaults with one output transform fixed instead of "auto"
# (docs/design/output-transform.md); in the table, not in the figures.
TRANSFORM_VARIANTS = {"gaitbo-log-tail": "log-tail", "gaitbo-log-log-tail": "log-log-tail"}
# The wide length-scale prior (median 0.5, log std 1 in every noise mode), which the defaults
# used under noise before N(log 0.3, 0.5^2) (docs/design/priors.md): `gaitbo-wide` is the
# defaults with it, and the transform variants above keep it (their rows were measured with it).
WIDE_PRIOR = (0.5, 1.0)
LIMBO = ("branin", "goldstein_price", "six_hump_camel", "hartmann3", "hartmann6", "rastrigin4")
NOISE_FRACTION = 0.05


# ----------------------------------------------------------------------------- problems
@dataclass
class Problem:
    """One benchmark: ``value(x, k)`` is what the optimizer sees at its k-th evaluation."""

    name: str
    bounds: np.ndarray  # (d, 2)
    n_init: int
    n_iter: int
    truth: Callable[[np.ndarray], float]  # noise-free value at x
    f_opt: float
    noise: float  # std of the additive Gaussian noise (0: noise-free)
    lqr: Any = None

    @property
    def dim(self) -> int:
        return self.bounds.shape[0]

    def value(self, x: np.ndarray, seed: int, k: int) -> float:
        """Observation k of seed ``seed`` (deterministic: every library sees the same draws)."""
        if self.lqr is not None:
            return float(self.lqr.evaluate(x, seed=1000 * seed + k + 1))
        y = self.truth(x)
        if self.noise > 0:
            rng = np.random.default_rng([seed, k, 7919])
            y += self.noise * float(rng.standard_normal())
        return float(y)

    def regret(self, x: np.ndarray) -> float:
        return float(self.truth(np.asarray(x, dtype=float)) - self.f_opt)


def _testfn(name: str):
    from gaitbo import testfns

    return testfns.get("rastrigin", 4) if name == "rastrigin4" else testfns.get(name)


def noise_std(name: str, fraction: float = NOISE_FRACTION) -> float:
    """sigma of the noisy version of limbo function ``name`` (see the module docstring):
    ``fraction`` of (median of f over the box - f_opt), the protocol's 5 % by default."""
    f = _testfn(name)
    b = np.asarray(f.bounds)
    u = np.random.default_rng(12345).uniform(b[:, 0], b[:, 1], size=(4096, b.shape[0]))
    med = float(np.median([f(x) for x in u]))
    return fraction * (med - float(f.f_opt))


def make_problem(
    name: str, n_iter: int | None = None, noise_fraction: float = NOISE_FRACTION
) -> Problem:
    """``branin`` ... ``rastrigin4``, ``<name>_noisy`` (noise std ``noise_fraction`` of the
    median's gap to the optimum, :func:`noise_std`), or ``lqr``."""
    if name == "lqr":
        from gaitbo.problems import StochasticLQR

        p = StochasticLQR()
        return Problem(
            name="lqr",
            bounds=np.asarray(p.bounds, dtype=float),
            n_init=15,
            n_iter=200 if n_iter is None else n_iter,
            truth=p.expected_log_cost,
            f_opt=float(p.f_opt),
            noise=float("nan"),
            lqr=p,
        )
    base = name.removesuffix("_noisy")
    if base not in LIMBO:
        raise ValueError(f"problem: unknown {name!r}; choose from {all_problems()}")
    f = _testfn(base)
    return Problem(
        name=name,
        bounds=np.asarray(f.bounds, dtype=float),
        n_init=10,
        n_iter=190 if n_iter is None else n_iter,
        truth=lambda x, f=f: float(f(np.asarray(x, dtype=float))),
        f_opt=float(f.f_opt),
        noise=noise_std(base, noise_fraction) if name.endswith("_noisy") else 0.0,
    )


def all_problems() -> list[str]:
    return [*LIMBO, *(f"{n}_noisy" for n in LIMBO), "lqr"]


def initial_design(p: Problem, seed: int) -> np.ndarray:
    """The shared uniform random initial points of ``seed``, (n_init, d)."""
    rng = np.random.default_rng([seed, 4242])
    return rng.uniform(p.bounds[:, 0], p.bounds[:, 1], size=(p.n_init, p.dim))


# ----------------------------------------------------------------------------- one run
class Tracker:
    """Collects per-iteration regret and overhead of one run."""

    def __init__(self, p: Problem, seed: int) -> None:
        self.p, self.seed = p, seed
        self.k = 0  # evaluations so far
        self.best_y = math.inf
        self.best_x: np.ndarray | None = None
        self.regret: list[float] = []  # after each iteration (initial design excluded)
        self.overhead: list[float] = []  # seconds per iteration

    def observe(self, x: np.ndarray) -> float:
        y = self.p.value(np.asarray(x, dtype=float), self.seed, self.k)
        self.k += 1
        if y < self.best_y:
            self.best_y, self.best_x = y, np.asarray(x, dtype=float).copy()
        return y


# `gaitbo lqr`'s settings (docs/lqr.md): the `gaitbo-lqr` row.
LQR_SETTINGS: dict[str, Any] = {
    "kernel": "matern52",
    "output_transform": "log-log-tail",
    "direct_evals_per_dim": 500,
    "lbfgs_starts": 10,
    "lengthscale_prior": WIDE_PRIOR,  # gaitbo lqr's (gaitbo.experiments.lqr.LENGTHSCALE_PRIOR)
}


def run_gaitbo(
    p: Problem, seed: int, options: dict[str, Any] | None = None, design: str = "peers"
) -> Tracker:
    """gaitbo's ``BayesOpt`` with extra keywords ``options`` (none: the defaults).

    ``design="peers"``: start from the initial points every library shares;
    ``"engine"``: from ``BayesOpt``'s own initial design (``p.n_init`` points from ``seed``,
    as ``gaitbo.minimize`` runs it; its steps are recorded like the iterations)."""
    from gaitbo import BayesOpt

    t = Tracker(p, seed)
    n_init = p.n_init if design == "engine" else 0
    opt = BayesOpt(p.bounds, n_init=n_init, seed=seed, journal=None, **(options or {}))
    if design != "engine":
        for x in initial_design(p, seed):
            opt.tell(x, t.observe(x))
    for _ in range(n_init + p.n_iter):
        a = time.perf_counter()
        x = opt.ask()
        b = time.perf_counter()
        y = t.observe(x)
        c = time.perf_counter()
        opt.tell(x, y)
        x_rec = opt.recommend()[0]
        e = time.perf_counter()
        # Timed with the recommendation: `tell` only stores the value, the next model update
        # (the MAP refit) happens in whichever call needs the model first, here `recommend`.
        t.overhead.append((b - a) + (e - c))
        t.regret.append(p.regret(x_rec))
    return t


def run_skopt(p: Problem, seed: int) -> Tracker:
    from skopt import Optimizer

    t = Tracker(p, seed)
    opt = Optimizer(
        dimensions=[(float(lo), float(hi)) for lo, hi in p.bounds],
        base_estimator="GP",
        n_initial_points=p.n_init,
        random_state=seed,
    )
    X0 = initial_design(p, seed)
    opt.tell([list(map(float, x)) for x in X0], [t.observe(x) for x in X0])
    for _ in range(p.n_iter):
        a = time.perf_counter()
        x = opt.ask()
        b = time.perf_counter()
        y = t.observe(np.asarray(x))
        c = time.perf_counter()
        res = opt.tell(x, y)
        e = time.perf_counter()
        t.overhead.append((b - a) + (e - c))
        t.regret.append(p.regret(np.asarray(res.x)))  # skopt returns the best observed point
    return t


def run_bayes_opt(p: Problem, seed: int) -> Tracker:
    from bayes_opt import BayesianOptimization

    t = Tracker(p, seed)
    keys = [f"x{i:02d}" for i in range(p.dim)]
    opt = BayesianOptimization(
        f=None,
        pbounds={k: (float(lo), float(hi)) for k, (lo, hi) in zip(keys, p.bounds)},
        random_state=seed,
        verbose=0,
        allow_duplicate_points=True,
    )
    for x in initial_design(p, seed):
        opt.register(params=dict(zip(keys, map(float, x))), target=-t.observe(x))
    for _ in range(p.n_iter):
        a = time.perf_counter()
        s = opt.suggest()
        b = time.perf_counter()
        x = np.array([s[k] for k in keys])
        y = t.observe(x)
        c = time.perf_counter()
        opt.register(params=s, target=-y)
        e = time.perf_counter()
        t.overhead.append((b - a) + (e - c))
        best = opt.max["params"]  # the best observed point
        t.regret.append(p.regret(np.array([best[k] for k in keys])))
    return t


def run_egobox(p: Problem, seed: int) -> Tracker:
    import egobox as egx

    t = Tracker(p, seed)
    X0 = initial_design(p, seed)
    y0 = np.array([[t.observe(x)] for x in X0])
    stamps: list[tuple[float, float]] = []

    def fun(X: np.ndarray) -> np.ndarray:
        a = time.perf_counter()
        out = np.array([[t.observe(x)] for x in np.atleast_2d(X)])
        stamps.append((a, time.perf_counter()))
        # egobox keeps its best observed point: follow it after every iteration.
        t.regret.append(p.regret(t.best_x))
        return out

    egor = egx.Egor(p.bounds.tolist(), x_doe=X0, y_doe=y0, seed=seed)
    start = time.perf_counter()
    res = egor.minimize(fun, max_iters=p.n_iter)
    # Overhead of iteration i: from the end of evaluation i-1 (or the start) to the start of
    # evaluation i, the model fit and infill search that chose the point.
    prev = start
    for a, b in stamps:
        t.overhead.append(a - prev)
        prev = b
    # What the user gets back is res.x_opt; report its regret as the final value.
    if t.regret:
        t.regret[-1] = p.regret(np.asarray(res.x_opt, dtype=float))
    return t


RUNNERS: dict[str, Callable[[Problem, int], Tracker]] = {
    "gaitbo": lambda p, s: run_gaitbo(p, s),
    "gaitbo-wide": lambda p, s: run_gaitbo(p, s, {"lengthscale_prior": WIDE_PRIOR}),
    "gaitbo-det": lambda p, s: run_gaitbo(p, s, {"min_noise_variance": 1e-14}),
    "gaitbo-lownoise": lambda p, s: run_gaitbo(p, s, {"noise_prior": "low"}),
    "gaitbo-lqr": lambda p, s: run_gaitbo(p, s, LQR_SETTINGS),
    **{
        lib: (
            lambda p, s, tr=tr: run_gaitbo(
                p, s, {"output_transform": tr, "lengthscale_prior": WIDE_PRIOR}
            )
        )
        for lib, tr in TRANSFORM_VARIANTS.items()
    },
    "egobox": run_egobox,
    "skopt": run_skopt,
    "bayes_opt": run_bayes_opt,
}


def one_run(
    lib: str, problem: str, seed: int, n_iter: int | None, path: str | None = None
) -> dict[str, Any] | None:
    """Run one (library, problem, seed); returns the record written to runs.jsonl.

    ``None`` if ``path`` already holds that run (another benchmark process sharing the file
    finished it while this one was queued).
    """
    warnings.simplefilter("ignore")  # peers warn about convergence at every fit
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    p = make_problem(problem, n_iter)
    if path is not None and any(
        (r["library"], r["problem"], r["seed"], r["n_iter"]) == (lib, problem, seed, p.n_iter)
        for r in load_runs(path)
    ):
        return None
    a = time.perf_counter()
    t = RUNNERS[lib](p, seed)
    wall = time.perf_counter() - a
    return {
        "library": lib,
        "problem": problem,
        "seed": seed,
        "n_init": p.n_init,
        "n_iter": p.n_iter,
        "final_regret": t.regret[-1],
        "regret": t.regret,
        "overhead": t.overhead,
        "median_overhead": float(np.median(t.overhead)),
        "wall": wall,
        "noise": p.noise,
        "version": _version(lib),
    }


def _version(lib: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    dist = {
        "gaitbo": "gaitbo",
        "gaitbo-lqr": "gaitbo",
        "gaitbo-det": "gaitbo",
        "gaitbo-wide": "gaitbo",
        "gaitbo-lownoise": "gaitbo",
        **{lib: "gaitbo" for lib in TRANSFORM_VARIANTS},
        "egobox": "egobox",
        "skopt": "scikit-optimize",
        "bayes_opt": "bayesian-optimization",
    }[lib]
    try:
        return version(dist)
    except PackageNotFoundError:
        return "?"


# ----------------------------------------------------------------------------- storage
def load_runs(path: str) -> list[dict[str, Any]]:
    if not os.path.exists(path):
        return []
    out = []
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass  # a line torn by a kill: that run is simply run again
    return out


def append_run(path: str, rec: dict[str, Any]) -> None:
    """Append one record durably; a lock keeps lines whole when two benchmarks share a file."""
    import fcntl

    with open(path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        fh.write(json.dumps(rec) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


# ----------------------------------------------------------------------------- report
def _q(v: list[float]) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    return tuple(float(x) for x in np.percentile(a, [25, 50, 75]))  # type: ignore[return-value]


def report(out: str) -> str:
    runs = load_runs(os.path.join(out, "runs.jsonl"))
    if not runs:
        raise SystemExit(f"no runs in {out}/runs.jsonl")
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault((r["problem"], r["library"]), []).append(r)
    problems = [p for p in all_problems() if any(k[0] == p for k in groups)]
    libs = [lib for lib in LIBRARIES if any(k[1] == lib for k in groups)]
    summary: dict[str, Any] = {}
    lines = [
        "| problem | library | seeds | regret median [q25, q75] | overhead / iteration (median) |",
        "|---|---|---|---|---|",
    ]
    for prob in problems:
        for lib in libs:
            rs = groups.get((prob, lib))
            if not rs:
                continue
            q25, q50, q75 = _q([r["final_regret"] for r in rs])
            ov = float(np.median([r["median_overhead"] for r in rs]))
            summary.setdefault(prob, {})[lib] = {
                "seeds": sorted(r["seed"] for r in rs),
                "regret_q25": q25,
                "regret_median": q50,
                "regret_q75": q75,
                "overhead_median_s": ov,
                "version": rs[0]["version"],
            }
            lines.append(
                f"| {prob} | {lib} | {len(rs)} | {q50:.3g} [{q25:.3g}, {q75:.3g}] | {_fmt_s(ov)} |"
            )
    noise = {
        p: next(r["noise"] for r in runs if r["problem"] == p)
        for p in problems
        if p.endswith("_noisy")
    }
    text = "\n".join(lines)
    text += "\n\nNoise sigma of the noisy versions: " + ", ".join(
        f"{k} {v:.3g}" for k, v in noise.items()
    )
    with open(os.path.join(out, "peers.md"), "w") as fh:
        fh.write(text + "\n")
    with open(os.path.join(out, "peers.json"), "w") as fh:
        json.dump({"summary": summary, "noise": noise}, fh, indent=1)
    # The figures show the libraries as a user gets them; the variants of gaitbo's defaults
    # (other transforms, the wide length-scale prior) are in the table only.
    hidden = {*TRANSFORM_VARIANTS, "gaitbo-wide"}
    _figures(out, groups, problems, [lib for lib in libs if lib not in hidden])
    return text


def _fmt_s(s: float) -> str:
    return f"{s * 1e3:.1f} ms" if s < 1 else f"{s:.2f} s"


COLORS = {
    "gaitbo": "#1f77b4",
    "gaitbo-lqr": "#17becf",
    "gaitbo-det": "#ff7f0e",
    "gaitbo-lownoise": "#8c564b",
    "egobox": "#d62728",
    "skopt": "#2ca02c",
    "bayes_opt": "#9467bd",
}


def _figures(out: str, groups, problems: list[str], libs: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ncol = 5
    nrow = math.ceil(len(problems) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 2.6 * nrow), squeeze=False)
    for ax, prob in zip(axes.flat, problems):
        for lib in libs:
            rs = groups.get((prob, lib))
            if not rs:
                continue
            n = min(len(r["regret"]) for r in rs)
            R = np.array([r["regret"][:n] for r in rs])
            R = np.maximum(R, 1e-12)
            it = np.arange(1, n + 1)
            q25, q50, q75 = np.percentile(R, [25, 50, 75], axis=0)
            ax.plot(it, q50, color=COLORS[lib], lw=1.4, label=lib)
            ax.fill_between(it, q25, q75, color=COLORS[lib], alpha=0.15, lw=0)
        ax.set_yscale("log")
        ax.set_title(prob, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, lw=0.5)
    for ax in list(axes.flat)[len(problems) :]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("iteration", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("regret at recommendation", fontsize=8)
    by_lib: dict[str, Any] = {}  # one legend entry per library, from whichever panel has it
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            by_lib.setdefault(lab, h)
    fig.legend(
        list(by_lib.values()),
        list(by_lib),
        loc="lower center",
        ncol=len(by_lib),
        fontsize=9,
        frameon=False,
    )
    fig.suptitle("Simple regret (noise-free) at each library's recommended point: median, IQR")
    fig.tight_layout(rect=(0, 0.1 / nrow, 1, 1))
    fig.savefig(os.path.join(out, "peers_regret.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4.0))
    width = 0.8 / max(1, len(libs))
    for j, lib in enumerate(libs):
        xs, ys = [], []
        for i, prob in enumerate(problems):
            rs = groups.get((prob, lib))
            if rs:
                xs.append(i + (j - (len(libs) - 1) / 2) * width)
                ys.append(float(np.median([r["median_overhead"] for r in rs])))
        ax.bar(xs, ys, width=width, color=COLORS[lib], label=lib)
    ax.set_yscale("log")
    ax.set_xticks(range(len(problems)))
    ax.set_xticklabels(problems, rotation=45, ha="right", fontsize=7)
    ax.set_ylabel("median overhead per iteration (s)")
    ax.set_ylim(1e-3, None)
    ax.legend(
        fontsize=8, ncol=len(libs), frameon=False, loc="lower center", bbox_to_anchor=(0.5, 1.0)
    )
    ax.grid(axis="y", alpha=0.3, lw=0.5)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "peers_overhead.png"), dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------- main
def _parse_seeds(text: str) -> list[int]:
    """``10`` -> seeds 0..9; ``3-7`` -> 3..7; ``1,4,5`` -> those."""
    if "," in text:
        return [int(s) for s in text.split(",")]
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return list(range(int(text)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="results/bench/peers")
    ap.add_argument("--libs", default=",".join(LIBRARIES), help="comma-separated subset")
    ap.add_argument("--problems", default="all", help="comma-separated subset, or 'all'")
    ap.add_argument("--seeds", default="10", help="N (0..N-1), A-B or a comma list")
    ap.add_argument("--iters", type=int, default=None, help="override the iteration budget")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report", action="store_true", help="only write the report")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    if args.report:
        print(report(args.out))
        return 0
    libs = args.libs.split(",")
    for lib in libs:
        if lib not in RUNNERS:
            raise SystemExit(f"--libs: unknown library {lib!r}; choose from {LIBRARIES}")
    problems = all_problems() if args.problems == "all" else args.problems.split(",")
    for prob in problems:
        if prob not in all_problems():
            raise SystemExit(f"--problems: unknown problem {prob!r}; choose {all_problems()}")
    seeds = _parse_seeds(args.seeds)
    path = os.path.join(args.out, "runs.jsonl")
    done = {(r["library"], r["problem"], r["seed"], r["n_iter"]) for r in load_runs(path)}
    todo = []
    for prob in problems:
        n_iter = make_problem(prob, args.iters).n_iter
        for lib in libs:
            if lib == "gaitbo-lqr" and prob != "lqr":
                continue
            measured = prob == "lqr" or prob.endswith("_noisy")
            if lib == "gaitbo-det" and measured:
                continue  # the deterministic setting is for noise-free objectives only
            if lib == "gaitbo-lownoise" and not measured:
                continue  # the declared low noise is for measured objectives only
            for s in seeds:
                if (lib, prob, s, n_iter) not in done:
                    todo.append((lib, prob, s))
    print(f"{len(todo)} runs to do ({len(done)} already in {path})", flush=True)
    t0 = time.time()
    with ProcessPoolExecutor(max(1, args.jobs)) as ex:
        futs = {
            ex.submit(one_run, lib, prob, s, args.iters, path): (lib, prob, s)
            for lib, prob, s in todo
        }
        for i, fut in enumerate(as_completed(futs), 1):
            lib, prob, s = futs[fut]
            try:
                rec = fut.result()
            except Exception:  # one broken run must not lose the others
                print(f"FAILED {lib} {prob} seed {s}:\n{traceback.format_exc()}", flush=True)
                continue
            if rec is None:
                print(f"[{i}/{len(todo)}] {lib} {prob} seed {s}: done by another process")
                continue
            append_run(path, rec)
            print(
                f"[{i}/{len(todo)} {time.time() - t0:7.0f} s] {lib:10s} {prob:22s} seed {s}: "
                f"regret {rec['final_regret']:.3g}, overhead {_fmt_s(rec['median_overhead'])}, "
                f"wall {rec['wall']:.0f} s",
                flush=True,
            )
    print(report(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
