"""Fox: which BO settings find fast, reliable gaits in 100 evaluations?

Every variant is GP-UCB as in ``gaitbo fox`` (3 uniform random gaits, then BO on eq. 13, the
same evaluation noise seeds) with one thing changed. Per (variant, seed): the recommended gait
(evaluated gait of lowest posterior mean) is assessed on ``--assess-runs`` fresh 12-s runs
(seeds no optimization uses); also recorded: the best observed speed and the first
evaluation that walked (> 0.1 m/s). Results are appended to ``<out>/runs.jsonl`` (a rerun
skips the pairs already there); ``--report`` writes ``<out>/fox_variants.md``.

    python benchmarks/fox_variants.py --variants all --seeds 30   # results/bench/fox_variants
    python benchmarks/fox_variants.py --report

A variant is a dict of ``BayesOpt`` settings, plus optionally a ``strategy`` that replaces
some asks (local search around the incumbent, re-measuring the best gaits, switching the
length-scale prior once a gait walks). ~3-4 s per run on one core.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

WALK = 0.1  # m/s


class Local:
    """Replace asks by UCB maximized over ``n_cand`` uniform candidates in a box of side ``L``
    (unit-cube units) around the current recommendation, once a gait walked. ``mode``:
    "alt" every other ask, "all" every ask (from ``start`` x budget on); ``adapt``: TuRBO's
    rule (3 successes double L, 4 failures halve it)."""

    def __init__(self, L=0.25, mode="alt", start=0.0, adapt=False, n_cand=2000):
        self.L, self.mode, self.start, self.adapt, self.n_cand = L, mode, start, adapt, n_cand
        self.rng = np.random.default_rng(0)
        self.succ = self.fail = 0
        self.best = np.inf
        self.local_last = False

    def _use_local(self, k, budget, speeds):
        if k < 3 or max(speeds, default=0.0) < WALK or k < self.start * budget:
            return False
        return self.mode == "all" or k % 2 == 0

    def ask(self, opt, k, budget, speeds):
        self.local_last = self._use_local(k, budget, speeds)
        if not self.local_last:
            return opt.ask()
        lo, hi = opt.bounds[:, 0], opt.bounds[:, 1]
        u0 = (opt.recommend()[0] - lo) / (hi - lo)
        a, b = np.clip(u0 - self.L / 2, 0, 1), np.clip(u0 + self.L / 2, 0, 1)
        X = lo + (a + self.rng.random((self.n_cand, u0.size)) * (b - a)) * (hi - lo)
        mu, sd = opt.predict(X)
        kappa = (opt.history[-1].get("kappa") if opt.history else None) or 2.0
        return X[int(np.argmin(mu - kappa * sd))]

    def tell(self, opt, x, y):
        if self.adapt and self.local_last:
            if y < self.best - 1e-3:
                self.succ, self.fail = self.succ + 1, 0
            else:
                self.succ, self.fail = 0, self.fail + 1
            if self.succ >= 3:
                self.L, self.succ = min(2 * self.L, 0.8), 0
            if self.fail >= 4:
                self.L, self.fail = max(self.L / 2, 0.02), 0
        self.best = min(self.best, y)
        opt.tell(x, y)
        return opt


class Reeval:
    """GP-UCB, but the last ``m`` evaluations re-measure the evaluated gait of largest
    posterior std among the ``k`` of lowest posterior mean (to choose more reliably)."""

    def __init__(self, m=10, k=5):
        self.m, self.k = m, k

    def ask(self, opt, k, budget, speeds):
        if k < budget - self.m:
            return opt.ask()
        X = np.asarray(opt.X, float)
        mu, sd = opt.predict(X)
        top = np.argsort(mu)[: self.k]
        return X[top[int(np.argmax(sd[top]))]]

    def tell(self, opt, x, y):
        opt.tell(x, y)
        return opt


class Switch:
    """Run with one length-scale prior until a gait walks, then continue with ``then`` (a new
    optimizer told all data so far, the GP-UCB schedule restarting at t = n)."""

    def __init__(self, then=None):
        self.then, self.opt = then, None

    def ask(self, opt, k, budget, speeds):
        return (self.opt or opt).ask()

    def tell(self, opt, x, y):
        if self.opt is not None:
            self.opt.tell(x, y)
            return self.opt
        opt.tell(x, y)
        if -y > WALK:
            from gaitbo import BayesOpt
            from gaitbo.experiments.fox import LENGTHSCALE_PRIOR

            self.opt = BayesOpt(
                opt.bounds,
                n_init=0,
                seed=opt.seed,
                kappa_scale=opt.kappa_scale,
                direct_evals_per_dim=opt.direct_evals_per_dim,
                lbfgs_starts=opt.lbfgs_starts,
                output_transform=opt.output_transform,
                lengthscale_prior=LENGTHSCALE_PRIOR if self.then is None else self.then,
                prior_data=(np.asarray(opt.X), np.asarray(opt.y)),
            )
            return self.opt
        return opt


# The engine's acquisition search (250 DIRECT evaluations per dimension, 5 L-BFGS-B starts)
# with gaitbo fox's nu = 0.3: the setting of gaitbo fox before this study.
ENGINE = {"direct_evals_per_dim": 250, "lbfgs_starts": 5}
VARIANTS: dict[str, dict] = {
    "engine": ENGINE,
    "fox": {"direct_evals_per_dim": 500, "lbfgs_starts": 10},  # gaitbo fox's default now
    "fox_1000x20": {"direct_evals_per_dim": 1000, "lbfgs_starts": 20},
    "standardize": ENGINE | {"output_transform": "standardize"},
    "copula": ENGINE | {"output_transform": "copula"},
    "matern52": ENGINE | {"kernel": "matern52"},
    "ei": ENGINE | {"acquisition": "ei", "kappa_scale": None},
    "nu0.2_copula": ENGINE | {"kappa_scale": 0.2, "output_transform": "copula"},
    "nu0.5_copula": ENGINE | {"kappa_scale": 0.5, "output_transform": "copula"},
    "local_alt_0.25": ENGINE | {"strategy": lambda: Local(0.25, "alt")},
    "local_alt_0.10": ENGINE | {"strategy": lambda: Local(0.10, "alt")},
    "local_all_0.25": ENGINE | {"strategy": lambda: Local(0.25, "all")},
    "trust_region": ENGINE | {"strategy": lambda: Local(0.4, "all", adapt=True)},
    "local_last_half": ENGINE | {"strategy": lambda: Local(0.2, "all", start=0.5)},
    "reeval_last10": ENGINE | {"strategy": lambda: Reeval(10, 5)},
    "ls_dim_scaled": ENGINE | {"lengthscale_prior": "dim-scaled"},
    "ls_dim_scaled_nu1": ENGINE | {"lengthscale_prior": "dim-scaled", "kappa_scale": 1.0},
    "ls_0.2": ENGINE | {"lengthscale_prior": (0.2, 1.0)},
    "ls_0.3_narrow": ENGINE | {"lengthscale_prior": (0.3, 0.5)},
    "ls_1.0": ENGINE | {"lengthscale_prior": (1.0, 1.0)},
    "ls_0.2_then_default": ENGINE
    | {"lengthscale_prior": (0.2, 1.0), "strategy": lambda: Switch(None)},
    "fox_nu0.2": {"direct_evals_per_dim": 500, "lbfgs_starts": 10, "kappa_scale": 0.2},
    "fox_nu0.4": {"direct_evals_per_dim": 500, "lbfgs_starts": 10, "kappa_scale": 0.4},
    "fox_log_log_tail": {
        "direct_evals_per_dim": 500,
        "lbfgs_starts": 10,
        "output_transform": "log-log-tail",
    },
    "fox_ls_0.3_narrow": {
        "direct_evals_per_dim": 500,
        "lbfgs_starts": 10,
        "lengthscale_prior": (0.3, 0.5),
    },
    "fox_noise_low": {  # noise_prior="low": the user declares the noise a few % of the spread
        "direct_evals_per_dim": 500,
        "lbfgs_starts": 10,
        "noise_prior": "low",
    },
}


def assess(x, n_runs: int) -> tuple[float, int]:
    from gaitbo.experiments.fox import ASSESS_SEED, check_gait

    runs = check_gait(x, duration=12.0, n_seeds=n_runs, base_seed=ASSESS_SEED)
    return runs["mean_speed"], runs["falls"]


def optimize(name: str, seed: int, evals: int):
    """Run variant ``name`` on ``seed``: ``(optimizer, observed speeds, first walk, wall s)``."""
    from gaitbo import BayesOpt, fox
    from gaitbo.experiments.fox import (
        KAPPA_SCALE,
        LENGTHSCALE_PRIOR,
        OUTPUT_TRANSFORM,
        evaluate,
    )

    kw = dict(VARIANTS[name])
    make = kw.pop("strategy", None)
    strategy = make() if make is not None else None
    settings = {
        "kappa_scale": KAPPA_SCALE,
        "output_transform": OUTPUT_TRANSFORM,
        "lengthscale_prior": LENGTHSCALE_PRIOR,
        "n_init": 3,
        "seed": seed,
        "on_error": "penalize",
    }
    opt = BayesOpt(fox.BOUNDS, **(settings | kw))
    t0 = time.perf_counter()
    speeds: list[float] = []
    first_walk = None
    for k in range(evals):
        x = opt.ask() if strategy is None else strategy.ask(opt, k, evals, speeds)
        det = evaluate(x, seed, k)
        if strategy is None:
            opt.tell(x, det["objective"])
        else:
            opt = strategy.tell(opt, x, det["objective"])
        speeds.append(det["mean_velocity"])
        if first_walk is None and det["mean_velocity"] > WALK:
            first_walk = k
    return opt, speeds, first_walk, time.perf_counter() - t0


def one(name: str, seed: int, evals: int, n_assess: int, out: str) -> dict:
    opt, speeds, first_walk, wall = optimize(name, seed, evals)
    speed, falls = assess(opt.recommend()[0], n_assess)
    row = {
        "name": name,
        "seed": seed,
        "rec": speed,
        "rec_falls": falls,
        "best_obs": max(speeds),
        "first_walk": first_walk,
        "time": wall,
    }
    with open(out, "a") as fh:
        fh.write(json.dumps(row) + "\n")
    return row


def check(name: str, seed: int, evals: int) -> dict:
    """Re-run one (variant, seed) and assess its recommended gait as the benchmark does:
    20 fresh 12-s runs (``fox_bo_vs_random.py``'s assessment) and the 2-minute walk."""
    from gaitbo.experiments.fox import check_gait

    opt, _, _, _ = optimize(name, seed, evals)
    x = opt.recommend()[0]
    speed, falls = assess(x, 20)
    walk = check_gait(x)
    return {
        "name": name,
        "seed": seed,
        "x": [float(v) for v in x],
        "speed_12s": speed,
        "falls_12s": falls,
        "speed_2min": walk["mean_speed"],
        "falls_2min": walk["falls"],
    }


def report(rows: list[dict], path: Path) -> str:
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(r["name"], []).append(r)
    lines = [
        "| variant | seeds | recommended gait, assessed: median | quartiles | mean "
        "| seeds that never walked | median best observed |",
        "|---|---|---|---|---|---|---|",
    ]
    # Rows of the variants run on more seeds, restricted to the seeds all variants share (so
    # that a 30-seed variant is compared with its baseline on the same seeds).
    common = min(len(v) for v in by.values()) if by else 0
    entries = []
    for name in [n for n in VARIANTS if n in by]:
        entries.append((name, by[name]))
        if len(by[name]) > common:
            same = [r for r in by[name] if r["seed"] < common]
            entries.append((f"{name} (seeds 0-{common - 1})", same))
    for name, v in entries:
        rec = np.array([r["rec"] for r in v])
        q1, q3 = np.quantile(rec, [0.25, 0.75])
        never = sum(r["first_walk"] is None for r in v)
        best = np.median([r["best_obs"] for r in v])
        lines.append(
            f"| {name} | {len(v)} | {np.median(rec):.3f} | {q1:.3f}-{q3:.3f} | {rec.mean():.3f} "
            f"| {never}/{len(v)} | {best:.3f} |"
        )
    text = "\n".join(lines) + "\n"
    path.write_text(text)
    return text


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variants", default="engine,fox", help="comma list, or 'all'")
    ap.add_argument("--seeds", default="30", help="N (0..N-1) or A-B (A..B-1)")
    ap.add_argument("--evals", type=int, default=100)
    ap.add_argument("--assess-runs", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report", action="store_true", help="only write the report")
    ap.add_argument(
        "--check",
        metavar="VARIANT:SEED,...",
        help="re-run these (variant, seed) pairs and print the recommended gait, assessed on "
        "20 fresh 12-s runs and 5 two-minute walks",
    )
    ap.add_argument("--out", type=Path, default=Path("results/bench/fox_variants"))
    args = ap.parse_args()
    if args.check:
        for item in args.check.split(","):
            name, _, seed = item.partition(":")
            if name not in VARIANTS or not seed.isdigit():
                ap.error(f"--check: need VARIANT:SEED with a known variant, got {item!r}")
            print(json.dumps(check(name, int(seed), args.evals)))
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    runs = args.out / "runs.jsonl"
    if not args.report:
        names = list(VARIANTS) if args.variants == "all" else args.variants.split(",")
        unknown = [n for n in names if n not in VARIANTS]
        if unknown:
            ap.error(f"--variants: unknown {unknown}; known: {', '.join(VARIANTS)}")
        a, _, b = args.seeds.partition("-")
        seeds = range(int(a), int(b)) if b else range(int(a))
        done = set()
        if runs.exists():
            done = {(r["name"], r["seed"]) for r in map(json.loads, runs.read_text().splitlines())}
        todo = [(n, s) for n in names for s in seeds if (n, s) not in done]
        with ProcessPoolExecutor(args.workers) as ex:
            futs = [ex.submit(one, n, s, args.evals, args.assess_runs, str(runs)) for n, s in todo]
            for f in futs:
                r = f.result()
                print(f"{r['name']:>20} seed {r['seed']:3d}: recommended {r['rec']:.3f} m/s")
    rows = [json.loads(line) for line in runs.read_text().splitlines()] if runs.exists() else []
    print(report(rows, args.out / "fox_variants.md"))
    return 0


if __name__ == "__main__":
    os.environ.setdefault("RAYON_NUM_THREADS", "1")  # one simulation thread per worker
    raise SystemExit(main())
