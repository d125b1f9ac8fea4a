"""Screen variants of gaitbo's settings on the problems of ``peers.py``.

Each variant is a set of extra :class:`gaitbo.BayesOpt` keywords on top of the defaults; every
run is ``peers.py``'s ``run_gaitbo`` with them (same initial points, noise draws and budget).
Per run it records the simple regret at the recommended point (the number in the peers
table) and at the best observed point, both on the noise-free function. Results are appended
to ``--out`` (JSON lines, written and read as ``peers.py`` does its ``runs.jsonl``; a run
already there is skipped) and summarized as medians and quartiles per variant, problem and
seed range.

Example (docs/design/seeds-and-exploration.md)::

    python benchmarks/screen.py --variants '{"nu0.05": {"kappa_scale": 0.05}, "default": {}}' \\
        --problems hartmann6_noisy,branin_noisy --seeds 0-29 --out results/bench/screen.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peers  # noqa: E402  (the problems, the initial design and the noise live there)


def run(
    problem: str,
    seed: int,
    options: dict[str, Any],
    n_iter: int | None = None,
    design: str = "peers",
    noise_fraction: float = peers.NOISE_FRACTION,
) -> tuple[float, float]:
    """Regret at the recommended and at the best observed point after the budget (the
    problem's, or ``n_iter`` iterations after the initial points) of ``peers.run_gaitbo``.
    ``design="peers"``: the initial points of ``peers.py`` (shared with the peers);
    ``"engine"``: ``BayesOpt``'s own initial design, as ``gaitbo.minimize`` runs it.
    ``noise_fraction``: of the noisy problems (``peers.make_problem``)."""
    p = peers.make_problem(problem, n_iter, noise_fraction)
    t = peers.run_gaitbo(p, seed, options, design)
    return t.regret[-1], p.regret(t.best_x)


def _fraction(row: dict[str, Any]) -> float:
    """The run's noise fraction (rows written before the option existed used the protocol's)."""
    return float(row.get("noise_fraction", peers.NOISE_FRACTION))


def summary(path: str) -> str:
    """Median [q25, q75] of the recommended point's regret per variant and problem."""
    rows: dict[tuple[str, int, str, float, str], list[float]] = {}
    for r in peers.load_runs(path):
        key = (r["problem"], r["n_iter"], r["design"], _fraction(r), r["variant"])
        rows.setdefault(key, []).append(r["regret"])
    out = [
        "| problem | iterations | design | noise fraction | variant | seeds "
        "| regret median [q25, q75] |",
        "|---|---|---|---|---|---|---|",
    ]
    for (prob, n_iter, design, frac, var), v in sorted(rows.items()):
        q25, q50, q75 = peers._q(v)
        out.append(
            f"| {prob} | {n_iter} | {design} | {frac:g} | {var} | {len(v)} | "
            f"{q50:.3g} [{q25:.3g}, {q75:.3g}] |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--variants", required=True, help='JSON: {"name": {BayesOpt keywords}}')
    ap.add_argument("--problems", required=True, help="comma-separated peers.py problems")
    ap.add_argument("--seeds", default="10", help="N (0..N-1), A-B or a comma list")
    ap.add_argument("--iters", type=int, default=None, help="override the iteration budget")
    ap.add_argument(
        "--design",
        choices=("peers", "engine"),
        default="peers",
        help="initial points: peers.py's (default) or BayesOpt's own",
    )
    ap.add_argument(
        "--noise-fraction",
        type=float,
        default=peers.NOISE_FRACTION,
        help="noise std of the noisy problems as a fraction of (median of f - f_opt) "
        f"(default {peers.NOISE_FRACTION}, the peers protocol)",
    )
    ap.add_argument("--out", default="results/bench/screen.jsonl")
    args = ap.parse_args(argv)
    if not 0.0 < args.noise_fraction < 10.0:
        raise SystemExit(f"--noise-fraction: need 0 < value < 10, got {args.noise_fraction}")
    try:
        variants = json.loads(args.variants)
    except json.JSONDecodeError as e:
        raise SystemExit(f"--variants: not JSON ({e}): {args.variants!r}") from None
    if not isinstance(variants, dict) or not all(isinstance(v, dict) for v in variants.values()):
        raise SystemExit(f'--variants: need {{"name": {{keywords}}}}, got {args.variants!r}')
    from gaitbo import BayesOpt

    for name, options in variants.items():  # a typo fails before any run, not after hours
        try:
            BayesOpt([(0.0, 1.0)], seed=0, journal=None, **options)
        except (TypeError, ValueError) as e:
            raise SystemExit(f"--variants: {name!r}: {e}") from None
    problems = args.problems.split(",")
    for prob in problems:
        if prob not in peers.all_problems():
            raise SystemExit(f"--problems: unknown problem {prob!r}; choose {peers.all_problems()}")
    seeds = peers._parse_seeds(args.seeds)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fraction = args.noise_fraction
    done = {
        (r["variant"], r["problem"], r["seed"], r["n_iter"], r["design"], _fraction(r))
        for r in peers.load_runs(args.out)
    }
    for prob in problems:
        n_iter = peers.make_problem(prob, args.iters).n_iter
        for name, options in variants.items():
            for s in seeds:
                if (name, prob, s, n_iter, args.design, fraction) in done:
                    continue
                rec, best = run(prob, s, options, n_iter, args.design, fraction)
                row = {"variant": name, "options": options, "problem": prob, "seed": s}
                row |= {"n_iter": n_iter, "design": args.design, "noise_fraction": fraction}
                row |= {"regret": rec, "regret_best_observed": best}
                peers.append_run(args.out, row)
                print(f"{name} {prob} seed {s}: regret {rec:.3g}", flush=True)
    if os.path.exists(args.out):
        print(summary(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
