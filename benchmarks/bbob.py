"""The COCO/BBOB noiseless suite (``coco-experiment``, ``import cocoex``) for gaitbo and its
peers, noise-free and with additive Gaussian noise.

Protocol: the 24 ``bbob`` functions in d = 2, 5 and 10, instances 1-5, on COCO's box
[-5, 5]^d; a budget of ``25 d`` evaluations, the first ``2 d`` of them the shared uniform
random points of ``peer_libs.initial_design`` (seed = the instance number, so every library
starts from the same points). The figure of merit is the regret ``f(x) - f_opt`` of the point
the library recommends at the end (``Adapter.recommend``), on the noise-free function;
``f_opt`` is ``f`` at the optimum that COCO writes for the problem. Regrets below
``REGRET_FLOOR`` count as solved (equal).

Noisy variant (``--noise S``): every evaluation adds Gaussian noise of standard deviation
``S x (median of f over 1,000 uniform points of the box - f_opt)`` (the points seeded by the
problem, the value recorded as ``sigma``); draw ``k`` of a run is seeded by (instance,
function, dimension, k), so every library sees the same noise. The recommendation is judged
on the noise-free function. The BBOB noisy suite is not served by ``cocoex``.

Each finished run is appended to ``<out>/<variant>-<method>.jsonl`` (``noiseless`` or
``noisy<S>``); a run already there is skipped, so the same command resumes an interrupted
campaign. ``--report`` writes ``<out>/report.md`` (per function and dimension the median
regret over the instances of every method, the best in bold; the share of problems where each
method is best; gaitbo's wins against each peer) and the performance profile
``<out>/profile.png``.

    nice -n 19 python benchmarks/bbob.py --methods gaitbo,random --dims 2,5 --instances 1-3 \\
        --max-minutes 9
    nice -n 19 python benchmarks/bbob.py --methods gaitbo,random --dims 2 --noise 0.05
    python benchmarks/bbob.py --report

The peers need the ``bench`` extra (``pip install "gaitbo[bench]"``, which has
``coco-experiment``).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import platform
import sys
import tempfile
import time
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

if os.path.dirname(os.path.abspath(__file__)) not in sys.path:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peer_libs  # noqa: E402
import records  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "data" / "bbob"
FUNCTIONS = tuple(range(1, 25))
DIMS = (2, 5, 10)
INSTANCES = (1, 2, 3, 4, 5)
BUDGET_PER_DIM = 25
INIT_PER_DIM = 2
REGRET_FLOOR = 1e-8
"""Regrets below this count as the optimum found (COCO's final target precision)."""
DEFAULT_METHODS = (
    "gaitbo",
    "random",
    "optuna-tpe",
    "optuna-gp",
    "ax",
    "egobox",
    "skopt",
    "bayes_opt",
)
NAMES = (
    "sphere",
    "ellipsoid separable",
    "Rastrigin separable",
    "Bueche-Rastrigin",
    "linear slope",
    "attractive sector",
    "step ellipsoid",
    "Rosenbrock",
    "Rosenbrock rotated",
    "ellipsoid",
    "discus",
    "bent cigar",
    "sharp ridge",
    "different powers",
    "Rastrigin",
    "Weierstrass",
    "Schaffer F7",
    "Schaffer F7 ill-conditioned",
    "Griewank-Rosenbrock",
    "Schwefel x sin(x)",
    "Gallagher 101 peaks",
    "Gallagher 21 peaks",
    "Katsuura",
    "Lunacek bi-Rastrigin",
)
"""The names of the 24 BBOB functions f1-f24."""


def _cocoex() -> Any:
    try:
        import cocoex
    except ImportError as exc:
        raise peer_libs.MissingPeer(
            "the BBOB suite needs the package 'coco-experiment' (import cocoex); install it "
            'with: pip install "gaitbo[bench]"'
        ) from exc
    return cocoex


@lru_cache(maxsize=4)
def _suite(dim: int) -> Any:
    cocoex = _cocoex()
    return cocoex.Suite("bbob", "", f"dimensions:{dim} instance_indices:1-15")


def _problem(function: int, dim: int, instance: int) -> Any:
    if function not in FUNCTIONS:
        raise ValueError(f"function: expected 1-24, got {function!r}")
    if int(dim) != dim or dim < 2:
        raise ValueError(f"dim: expected an integer >= 2 that COCO serves, got {dim!r}")
    if int(instance) != instance or not 1 <= instance <= 15:
        raise ValueError(f"instance: expected 1-15, got {instance!r}")
    return _suite(int(dim)).get_problem_by_function_dimension_instance(
        int(function), int(dim), int(instance)
    )


@contextlib.contextmanager
def _in_temp_dir():
    old = os.getcwd()
    with tempfile.TemporaryDirectory() as d:
        os.chdir(d)
        try:
            yield d
        finally:
            os.chdir(old)


def optimum(problem: Any) -> tuple[np.ndarray, float]:
    """``(x_opt, f_opt)`` of a ``cocoex`` problem: COCO writes the optimum to
    ``._bbob_problem_best_parameter.txt`` in the working folder (here a temporary one)."""
    with _in_temp_dir() as d:
        problem._best_parameter("print")
        x = np.atleast_1d(np.loadtxt(os.path.join(d, "._bbob_problem_best_parameter.txt")))
    if x.shape != (problem.dimension,):
        raise RuntimeError(f"{problem.id}: COCO wrote an optimum of shape {x.shape}")
    return x, float(problem(x))


def spread(problem: Any, f_opt: float) -> float:
    """Median of f over 1,000 uniform points of the box (seeded by the problem) minus f_opt:
    the scale the noise of the noisy variant is a share of."""
    lo, hi = np.asarray(problem.lower_bounds), np.asarray(problem.upper_bounds)
    rng = np.random.default_rng([int(problem.id_function), problem.dimension, 31337])
    U = rng.uniform(lo, hi, size=(1000, problem.dimension))
    return float(np.median([problem(u) for u in U]) - f_opt)


def run_one(
    method: str,
    function: int,
    dim: int,
    instance: int,
    *,
    noise: float = 0.0,
    budget_per_dim: int = BUDGET_PER_DIM,
    init_per_dim: int = INIT_PER_DIM,
) -> dict[str, Any]:
    """One run of ``method`` (a ``peer_libs`` library) on ``f<function>`` in ``dim``
    dimensions, instance ``instance``; ``noise`` the share of the spread (0: noise-free)."""
    if not (noise >= 0 and math.isfinite(noise)):
        raise ValueError(f"noise: expected a share >= 0, got {noise!r}")
    if budget_per_dim < init_per_dim or init_per_dim < 1:
        raise ValueError(
            f"budget_per_dim/init_per_dim: need 1 <= init <= budget, got "
            f"{init_per_dim}, {budget_per_dim}"
        )
    p = _problem(function, dim, instance)
    _, f_opt = optimum(p)
    sigma = noise * spread(p, f_opt) if noise > 0 else 0.0
    bounds = np.column_stack([p.lower_bounds, p.upper_bounds])
    budget, n_init = budget_per_dim * dim, init_per_dim * dim
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    t0 = time.perf_counter()
    ad = peer_libs.make(method, bounds, instance, n_init)
    overhead = 0.0
    truths = []
    for k in range(budget):
        a = time.perf_counter()
        x = ad.ask()
        b = time.perf_counter()
        f = float(p(x))
        truths.append(f)
        y = f
        if sigma > 0:
            rng = np.random.default_rng([int(instance), int(function), int(dim), k, 7919])
            y += sigma * float(rng.standard_normal())
        c = time.perf_counter()
        ad.tell(x, y)
        overhead += (b - a) + (time.perf_counter() - c)
    a = time.perf_counter()
    x_rec = ad.recommend()
    overhead += time.perf_counter() - a
    wall = time.perf_counter() - t0
    return {
        "method": method,
        "variant": variant_name(noise),
        "function": int(function),
        "dim": int(dim),
        "instance": int(instance),
        "budget": budget,
        "n_init": n_init,
        "noise": float(noise),
        "sigma": sigma,
        "f_opt": f_opt,
        "regret": float(p(x_rec)) - f_opt,
        "regret_best_seen": min(truths) - f_opt,
        "x_rec": [float(v) for v in x_rec],
        "overhead_s": round(overhead, 3),
        "wall_s": round(wall, 3),
        "version": peer_libs.version(method),
        "commit": records.commit(),
        "load_1min": round(load, 2),
        "machine": f"{platform.machine()} {os.cpu_count()} cpus",
        "date": time.strftime("%Y-%m-%d"),
    }


def variant_name(noise: float) -> str:
    """``noiseless``, or ``noisy<share>`` (``noisy0.05``)."""
    return "noiseless" if noise == 0 else f"noisy{noise:g}"


# ----------------------------------------------------------------------------- storage
def _key(r: dict[str, Any]) -> tuple:
    return (r["method"], r["variant"], r["function"], r["dim"], r["instance"], r["budget"])


def load(out: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Every record of ``<out>/*.jsonl`` (a line torn by a kill is skipped)."""
    return records.read(sorted(Path(out).glob("*.jsonl")))


def append(out: str | os.PathLike[str], rec: dict[str, Any]) -> None:
    """Append one record to ``<out>/<variant>-<method>.jsonl`` durably (:func:`records.append`)."""
    records.append(Path(out) / f"{rec['variant']}-{rec['method']}.jsonl", rec)


# ----------------------------------------------------------------------------- report
def _medians(recs: list[dict[str, Any]]) -> dict[tuple, dict[str, float]]:
    """``{(variant, dim, function): {method: median regret over the instances}}``, regrets
    floored at ``REGRET_FLOOR``. A row's instances are all those any method ran on it; a
    method that has not run every one of them is left out of the row (so that the medians
    of a row compare like with like, and a campaign still under way shrinks nobody's
    sample)."""
    runs: dict[tuple, dict[str, dict[int, float]]] = {}
    for r in recs:
        k = (r["variant"], r["dim"], r["function"])
        runs.setdefault(k, {}).setdefault(r["method"], {})[r["instance"]] = max(
            float(r["regret"]), REGRET_FLOOR
        )
    out: dict[tuple, dict[str, float]] = {}
    for k, by_m in runs.items():
        insts = set.union(*(set(v) for v in by_m.values()))
        out[k] = {
            m: float(np.median([v[i] for i in sorted(insts)]))
            for m, v in by_m.items()
            if set(v) == insts
        }
    return out


REPORT_ORDER = ("gaitbo", *(m for m in peer_libs.LIBRARIES if m != "gaitbo"))
"""Column order of the report: gaitbo, then the peers in ``peer_libs.LIBRARIES`` order."""


def _order(methods: set[str]) -> list[str]:
    rank = {m: i for i, m in enumerate(REPORT_ORDER)}
    return sorted(methods, key=lambda m: (rank.get(m, len(rank)), m))


def report(out: str | os.PathLike[str]) -> str:
    """Write ``report.md`` and ``profile.png`` to ``out`` from its records; returns the text."""
    recs = load(out)
    if not recs:
        raise ValueError(f"out: no records in {out}")
    med = _medians(recs)
    groups = sorted({(k[0], k[1]) for k in med}, key=lambda g: (g[0] != "noiseless", g))
    lines = [
        "# BBOB: median regret of the recommendation",
        "",
        f"Budget {BUDGET_PER_DIM} d evaluations, the first {INIT_PER_DIM} d shared uniform "
        f"random points; regret f(x) - f_opt on the noise-free function, floored at "
        f"{REGRET_FLOOR:g}; the median over the instances of the row (a method that has not run "
        "all of them yet is left blank). Bold: the lowest median of the row (ties all bold).",
        "",
        "Generated by `python benchmarks/bbob.py --report` from the records in this folder.",
    ]
    agg_lines = ["", "## Aggregate", ""]
    for variant, dim in groups:
        keys = sorted(k for k in med if k[:2] == (variant, dim))
        methods = _order({m for k in keys for m in med[k]})
        insts = sorted({r["instance"] for r in recs if (r["variant"], r["dim"]) == (variant, dim)})
        sig = sorted({r["noise"] for r in recs if r["variant"] == variant})
        title = f"## {variant}, d = {dim}"
        if variant != "noiseless":
            title += f" (noise std {sig[0]:g} x (median f - f_opt))"
        lines += ["", title, "", f"Instances {', '.join(map(str, insts))}.", ""]
        lines.append("| f | function | " + " | ".join(methods) + " |")
        lines.append("|---|---|" + "---|" * len(methods))
        best_count = dict.fromkeys(methods, 0)
        n_full = 0
        for k in keys:
            row = med[k]
            have = [m for m in methods if m in row]
            lo = min(row[m] for m in have)
            if len(have) == len(methods):
                n_full += 1
                for m in have:
                    best_count[m] += row[m] == lo
            cells = []
            for m in methods:
                if m not in row:
                    cells.append("")
                else:
                    s = f"{row[m]:.3g}"
                    cells.append(f"**{s}**" if row[m] == lo else s)
            lines.append(f"| f{k[2]} | {NAMES[k[2] - 1]} | " + " | ".join(cells) + " |")
        agg_lines.append(
            f"- {variant}, d = {dim}, {n_full} functions with every method: best (ties "
            "shared) " + ", ".join(f"{m} {best_count[m]}/{n_full}" for m in methods)
        )
        if "gaitbo" in methods:
            wins = []
            for m in methods:
                if m == "gaitbo":
                    continue
                both = [k for k in keys if "gaitbo" in med[k] and m in med[k]]
                w = sum(med[k]["gaitbo"] < med[k][m] for k in both)
                t = sum(med[k]["gaitbo"] == med[k][m] for k in both)
                wins.append(f"{m} {w} (ties {t}) of {len(both)}")
            agg_lines.append("  - gaitbo's median lower than: " + ", ".join(wins))
            if "gaitbo-det" in methods:
                both = [k for k in keys if "gaitbo" in med[k] and "gaitbo-det" in med[k]]
                near = sum(med[k]["gaitbo"] <= 2 * med[k]["gaitbo-det"] for k in both)
                agg_lines.append(
                    f"  - gaitbo's median within 2x of gaitbo-det's: {near} of {len(both)}"
                )
    text = "\n".join(lines + agg_lines) + "\n"
    text += (
        "\n![performance profile](profile.png)\n\nPerformance profile: per method the share "
        "of functions whose median regret is within a factor tau of the lowest median of "
        "the function.\n"
    )
    Path(out, "report.md").write_text(text)
    _profile(med, groups, Path(out) / "profile.png")
    return text


def _profile(med: dict[tuple, dict[str, float]], groups: list[tuple], path: Path) -> None:
    """Dolan-More performance profiles: one row of panels per variant, one column per
    dimension."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    variants = list(dict.fromkeys(g[0] for g in groups))
    dims = sorted({g[1] for g in groups})
    fig = Figure(figsize=(4.2 * len(dims), 3.2 * len(variants) + 0.8))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(variants), len(dims), squeeze=False)
    colors = {m: f"C{i}" for i, m in enumerate(REPORT_ORDER)}
    legend: dict[str, Any] = {}
    for r, variant in enumerate(variants):
        for c, dim in enumerate(dims):
            ax = axes[r][c]
            keys = [k for k in med if k[:2] == (variant, dim)]
            if not keys:
                ax.axis("off")
                continue
            methods = _order({m for k in keys for m in med[k]})
            full = [k for k in keys if all(m in med[k] for m in methods)]
            ratios = {
                m: np.array([med[k][m] / min(med[k].values()) for k in full]) for m in methods
            }
            worst = max((float(v.max()) for v in ratios.values() if v.size), default=1.0)
            # up to past the largest ratio, so that every curve reaches 1
            taus = np.logspace(0, max(2.0, math.log10(worst) + 0.3), 400)
            for m in methods:
                rho = [(ratios[m] <= t).mean() for t in taus] if full else np.zeros_like(taus)
                (line,) = ax.step(taus, rho, where="post", color=colors.get(m), label=m, lw=1.6)
                legend.setdefault(m, line)
            ax.set_xscale("log")
            ax.set_ylim(0, 1.02)
            ax.set_title(f"{variant}, d = {dim} ({len(full)} functions)", fontsize=10)
            ax.grid(alpha=0.3, lw=0.5)
            if r == len(variants) - 1:
                ax.set_xlabel("tau (regret / lowest regret of the function)")
            if c == 0:
                ax.set_ylabel("share within tau of the best")
    order = _order(set(legend))
    fig.legend(
        [legend[m] for m in order], order, loc="lower center", ncol=len(order), frameon=False
    )
    fig.suptitle("BBOB: performance profiles of the median regret at 25 d evaluations")
    fig.tight_layout(rect=(0, 0.6 / fig.get_figheight(), 1, 1))
    fig.savefig(path, dpi=110)


# ----------------------------------------------------------------------------- main
def parse_ints(text: str, name: str) -> list[int]:
    """``1-3`` -> 1, 2, 3; ``2,5`` -> 2, 5; ``4`` -> 4 (ranges may be mixed with commas)."""
    try:
        out: list[int] = []
        for part in text.split(","):
            a, sep, b = part.partition("-")
            out.extend(range(int(a), int(b) + 1) if sep else [int(a)])
    except ValueError:
        raise ValueError(f"{name}: expected A-B or a comma list, got {text!r}") from None
    if not out:
        raise ValueError(f"{name}: empty list {text!r}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="data folder (%(default)s)")
    ap.add_argument("--methods", default=",".join(DEFAULT_METHODS), help="comma-separated")
    ap.add_argument("--functions", default="1-24", help="(1-24)")
    ap.add_argument("--dims", default="2,5,10", help="(2,5,10)")
    ap.add_argument("--instances", default="1-5", help="(1-5)")
    ap.add_argument("--noise", type=float, default=0.0, help="noise share of the spread (0)")
    ap.add_argument("--budget-per-dim", type=int, default=BUDGET_PER_DIM, help="(25)")
    ap.add_argument("--init-per-dim", type=int, default=INIT_PER_DIM, help="(2)")
    ap.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        help="start no new run after this many minutes (the rest resumes next time)",
    )
    ap.add_argument("--report", action="store_true", help="only write the report")
    args = ap.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        if args.report:
            print(report(args.out))
            return 0
        methods = [m for m in args.methods.split(",") if m]
        for m in methods:
            if m not in peer_libs.LIBRARIES:
                raise ValueError(f"methods: unknown {m!r}; expected {peer_libs.LIBRARIES}")
        functions = parse_ints(args.functions, "functions")
        dims = parse_ints(args.dims, "dims")
        instances = parse_ints(args.instances, "instances")
        if args.noise < 0:
            raise ValueError(f"noise: expected a share >= 0, got {args.noise}")
        _cocoex()
    except (ValueError, peer_libs.MissingPeer) as exc:
        print(f"bbob: error: {exc}", file=sys.stderr)
        return 2
    variant = variant_name(args.noise)
    done = {_key(r) for r in load(args.out)}
    todo = [
        (m, f, d, i)
        for d in dims
        for m in methods
        for f in functions
        for i in instances
        if (m, variant, f, d, i, args.budget_per_dim * d) not in done
    ]
    total = len(methods) * len(functions) * len(dims) * len(instances)
    print(f"{len(todo)} runs to do ({total - len(todo)} already done)", flush=True)
    t0 = time.perf_counter()
    skipped: set[str] = set()
    for j, (m, f, d, i) in enumerate(todo, 1):
        if args.max_minutes is not None and time.perf_counter() - t0 > 60 * args.max_minutes:
            print(f"--max-minutes reached: {len(todo) - j + 1} runs left for the next call")
            break
        if m in skipped:
            continue
        try:
            rec = run_one(
                m,
                f,
                d,
                i,
                noise=args.noise,
                budget_per_dim=args.budget_per_dim,
                init_per_dim=args.init_per_dim,
            )
        except peer_libs.MissingPeer as exc:
            print(f"{m}: skipped: {exc}", file=sys.stderr)
            skipped.add(m)
            continue
        append(args.out, rec)
        print(
            f"[{j}/{len(todo)} {time.perf_counter() - t0:6.0f} s] {m} f{f} d{d} i{i}: regret "
            f"{rec['regret']:.3g} (best seen {rec['regret_best_seen']:.3g}), "
            f"{rec['wall_s']:.1f} s",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
