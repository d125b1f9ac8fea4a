"""``gaitbo fox``: Bayesian gait optimization of the simulated biped Fox (paper Section 3.3).

The paper's experiment 3 (Fig. 8): GP-UCB on the 8 gait parameters of :mod:`gaitbo.fox`,
3 uniform random initial parameter sets, then Bayesian optimization of eq. 13 (minus the mean
walking velocity over 3 runs of 12 s), 100 evaluations. Afterwards the recommended gait (the
evaluated gait of lowest posterior mean) is checked the paper's way, walking 2 minutes on
several seeds, and drawn (stick-figure GIF, run plot). Baselines with the same budget (uniform
random search, the paper's 2-level grid with 2^8 = 256 evaluations, ``HAND_TUNED``) and a
re-fit of the journal's trials under another criterion (energy, cost of transport) without
new simulation are options of the same command.

Noise: evaluation ``k`` of a run with ``--seed s`` simulates its 3 runs with the seeds
``fox.run_seed(eval_seed(s, k), i)``, so every evaluation sees new noise (as on the robot)
and a run is reproducible bit for bit from its seed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gaitbo import fox
from gaitbo._bayesopt import SETTINGS, BayesOpt
from gaitbo._minimize import Outcome, run_loop
from gaitbo.journal import read_journal
from gaitbo.lab import run_command

__all__ = [
    "BASELINES",
    "WALK_SPEED",
    "CHECK_SEED",
    "ASSESS_SEED",
    "CRITERIA",
    "KAPPA_SCALE",
    "LENGTHSCALE_PRIOR",
    "DIRECT_EVALS_PER_DIM",
    "LBFGS_STARTS",
    "STRATEGIES",
    "add_parser",
    "check_gait",
    "criterion_value",
    "eval_seed",
    "evaluate",
    "evaluate_many",
    "grid_design",
    "journal_records",
    "main",
    "refit_journal",
    "run",
    "run_baseline",
    "run_bo",
]

CRITERIA = ("speed", "energy", "cost_of_transport")
"""Criteria a journal can be (re-)fitted on: eq. 13 (minus the mean speed, m/s), the mean
motor energy of a 12-s run (J) and the mean cost of transport (dimensionless). The last two
only count gaits that walk: no fall in any run and a mean speed of at least ``WALK_SPEED``
(a fallen or standing robot uses little energy); the others are failed trials, penalized by
the optimizer's ``on_error`` policy."""

WALK_SPEED = 0.1
"""m/s; the paper: "average velocities below 0.1 m/s typically indicate a fall"."""

BASELINES = ("none", "random", "grid", "hand", "all")

CHECK_SEED = fox.CHECK_SEED
"""Base seed of the long verification walks (:data:`gaitbo.fox.CHECK_SEED`)."""

ASSESS_SEED = 2_000_000_011
"""Base seed of the benchmarks' assessment runs, ``check_gait(x, duration=12.0, n_seeds=n,
base_seed=ASSESS_SEED)``: fresh noise, disjoint from every optimization's seeds and from
:data:`CHECK_SEED`."""

KAPPA_SCALE = 0.3
"""GP-UCB's ``nu`` for Fox (the engine's default is 0.1). Fox's objective is a plateau: about
98% of the box falls at once (speed ~0.02 m/s). With 0.1, 4 of 10 seeds never found a walking
gait in 100 evaluations; with 0.3, 9 of 10 did (docs/design/fox-settings.md, "ν = 0.3")."""

LENGTHSCALE_PRIOR = (0.5, 1.0)
"""Length-scale prior ``(median, log std)`` of Fox's MAP fits, unit-cube units: the wide prior
every Fox measurement in docs/fox.md was made with. The engine's default for a noisy objective
is ``(0.3, 0.5)`` (better on noisy Hartmann-6 and the LQR, docs/design/priors.md, "The
length-scale prior"); on Fox that prior measured 0.443 m/s median against 0.494 over 30 seeds
(docs/design/fox-settings.md, variant ``fox_ls_0.3_narrow``), so Fox keeps this one."""

DIRECT_EVALS_PER_DIM = 500
"""DIRECT budget of each acquisition search for Fox, per dimension (the engine's default is
250). A trial costs 36 s of simulated walking (minutes on a robot), so a more thorough search
of the acquisition is cheap: measured over 100 seeds, 500 (with :data:`LBFGS_STARTS` = 10)
raised the median assessed speed of the recommended gait from 0.485 to 0.494 m/s (mean 0.454
to 0.464) and cut the seeds without any walking gait from 11 to 6 (docs/design/fox-settings.md,
"What was measured")."""

LBFGS_STARTS = 10
"""L-BFGS-B refinements of the best DIRECT points per acquisition search (engine: 5)."""

OUTPUT_TRANSFORM = "log-tail"
"""Output transform for Fox. Every Fox number in the docs was measured with it (it was the
engine's default until the engine switched to ``"auto"``); squeezing the worse half instead
(``"log-log-tail"``) found a walking gait in every seed but climbed less, median 0.440 vs
0.494 m/s over 30 seeds (docs/design/fox-settings.md, "What was measured")."""

_EVAL_STRIDE = 1_000_003  # seeds of evaluation k of run s: s * stride + k (k < stride)


def eval_seed(seed: int, k: int) -> int:
    """Noise seed of evaluation ``k`` (0-based) of an optimization run with seed ``seed``."""
    return int(seed) * _EVAL_STRIDE + int(k)


def _summarize_runs(runs: Sequence[fox.FoxRun], seed: int) -> dict[str, Any]:
    """:func:`gaitbo.fox.summarize_runs` plus the evaluation's noise seed."""
    out = fox.summarize_runs(runs)
    out["eval_seed"] = int(seed)
    return out


def evaluate(
    x: Any, seed: int, k: int, *, n_runs: int = 3, options: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Evaluation ``k`` of gait ``x``: eq. 13 over ``n_runs`` 12-s runs and every criterion
    (see :func:`gaitbo.fox.objective_details`), plus ``eval_seed``."""
    s = eval_seed(seed, k)
    det = fox.objective_details(x, n_runs=n_runs, seed=s, **(options or {}))
    det["eval_seed"] = s
    return det


def evaluate_many(
    X: Any,
    seed: int,
    first_k: int = 0,
    *,
    n_runs: int = 3,
    options: dict[str, Any] | None = None,
    chunk: int = 64,
) -> list[dict[str, Any]]:
    """:func:`evaluate` for every row of ``X`` ((n, 8)) as evaluations ``first_k, ...``, all
    runs simulated in parallel batches (identical numbers to one-by-one evaluation)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    out: list[dict[str, Any]] = []
    for c0 in range(0, X.shape[0], chunk):
        rows = X[c0 : c0 + chunk]
        seeds = [eval_seed(seed, first_k + c0 + j) for j in range(rows.shape[0])]
        run_seeds = [fox.run_seed(s, i) for s in seeds for i in range(n_runs)]
        runs = fox.simulate_batch(np.repeat(rows, n_runs, axis=0), run_seeds, **(options or {}))
        for j, s in enumerate(seeds):
            out.append(_summarize_runs(runs[j * n_runs : (j + 1) * n_runs], s))
    return out


def criterion_value(details: dict[str, Any], criterion: str) -> float | None:
    """The value to minimize for ``criterion`` from an evaluation's details; ``None`` marks a
    failed trial (energy or cost of transport of a gait that fell, or a non-finite value)."""
    if criterion == "speed":
        v = float(details["objective"])
    elif criterion in ("energy", "cost_of_transport"):
        if int(details.get("falls", 0)) > 0 or float(details["mean_velocity"]) < WALK_SPEED:
            return None
        v = float(details[criterion])
    else:
        raise ValueError(f"criterion: unknown value {criterion!r}; expected one of {CRITERIA}")
    return v if math.isfinite(v) else None


def check_gait(
    x: Any,
    *,
    duration: float = 120.0,
    n_seeds: int = 5,
    options: dict[str, Any] | None = None,
    base_seed: int = CHECK_SEED,
) -> dict[str, Any]:
    """The paper's verification: walk ``duration`` seconds on ``n_seeds`` noise seeds.

    Returns the mean speed (m/s), per-seed speeds, falls and fall times (s).
    """
    seeds = [base_seed + i for i in range(int(n_seeds))]
    runs = fox.simulate_batch(
        np.repeat(np.asarray(x, dtype=float)[None], len(seeds), axis=0),
        seeds,
        duration=float(duration),
        **(options or {}),
    )
    return {
        "duration": float(duration),
        "seeds": seeds,
        "speeds": [r.mean_velocity for r in runs],
        "mean_speed": float(np.mean([r.mean_velocity for r in runs])),
        "falls": int(sum(r.fell for r in runs)),
        "fall_times": [r.fall_time for r in runs],
    }


# --------------------------------------------------------------------------- BO


def journal_records(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Finished trials of a ``gaitbo fox`` journal in evaluation order: ``x``, ``y``,
    ``status``, ``source`` and the ``info`` written by :func:`run_bo` (criteria, prediction)."""
    contents = read_journal(path)
    return [
        {"id": t.id, "x": list(t.x), "y": t.y, "status": t.status, "source": t.source, **t.info}
        for t in contents.in_tell_order
    ]


STRATEGIES = ("paper", "fall-aware", "safe")
"""Gait-search strategies of :func:`run_bo` (``gaitbo fox --strategy``), each a set of BayesOpt
settings over Fox's shipped ones (:data:`STRATEGY_SETTINGS`):

* ``"paper"``: GP-UCB on eq. 13 with Fox's shipped settings, the paper's experiment 3; the
  optimizer is not told the falls (they are recorded in each trial's details).
* ``"fall-aware"``: the engine's default model and GP-UCB schedule on eq. 13, each trial's
  falls told to the fall model (``falls=(k, 3)``), and a risk bound: once some evaluated gait
  is believed to fall in at most :data:`FALL_RISK` of its runs, only such gaits are proposed.
  The recommendation is the gait of best posterior mean among those with ``P(fall) <= 0.1``.
* ``"safe"``: as ``"fall-aware"``, but the search starts from :data:`gaitbo.fox.HAND_TUNED`
  instead of random gaits and the fall model presumes a fall likely (0.9 per run) far from the
  gaits that walked, so the allowed region grows outward from the known walking gait.
"""

DEFAULT_STRATEGY = "safe"
"""The strategy of ``gaitbo fox`` without ``--strategy``."""

FALL_RISK = 0.1
"""``max_fall_risk`` of the fall-aware strategies: the largest probability that one 12-s run
of a proposed gait falls (a 3-run trial then falls with at most about 27 %)."""

STRATEGY_SETTINGS: dict[str, dict[str, Any]] = {
    "paper": {},
    "fall-aware": {
        "kappa_scale": None,
        "output_transform": "auto",
        "lengthscale_prior": None,
        "direct_evals_per_dim": 250,
        "lbfgs_starts": 5,
        "max_fall_risk": FALL_RISK,
    },
    "safe": {
        "kappa_scale": None,
        "output_transform": "auto",
        "lengthscale_prior": None,
        "direct_evals_per_dim": 250,
        "lbfgs_starts": 5,
        "max_fall_risk": FALL_RISK,
        "fall_prior_risk": 0.9,
        "safe_points": [fox.HAND_TUNED.tolist()],
        "n_init": 0,
    },
}
"""The BayesOpt settings each strategy puts over :func:`run_bo`'s own (see :data:`STRATEGIES`);
every strategy but ``"paper"`` also tells the optimizer each trial's falls."""


def run_bo(
    *,
    evals: int,
    seed: int,
    n_init: int = 3,
    acquisition: str = "gp-ucb",
    kappa: float | None = None,
    kappa_scale: float | None = KAPPA_SCALE,
    kernel: str = "se_ard",
    direct_evals_per_dim: int = DIRECT_EVALS_PER_DIM,
    lbfgs_starts: int = LBFGS_STARTS,
    output_transform: str = OUTPUT_TRANSFORM,
    lengthscale_prior: Any = LENGTHSCALE_PRIOR,
    criterion: str = "speed",
    journal: str | os.PathLike[str] | None = None,
    options: dict[str, Any] | None = None,
    prior_data: tuple[Any, Any] | None = None,
    initial_points: Any = None,
    hyperparameters: Sequence[float] | None = None,
    progress: Callable[[str], Any] | None = None,
    strategy: str = "paper",
    settings: dict[str, Any] | None = None,
    report_falls: bool | None = None,
) -> tuple[BayesOpt, list[dict[str, Any]]]:
    """Bayesian optimization of Fox's gait, ``evals`` evaluations in total.

    ``prior_data``: earlier ``(X, y)`` told to the model before this run (Algorithm 1 line 1);
    ``initial_points``: gaits (m, 8) evaluated first (e.g. an earlier run's best ones) in
    addition to the ``n_init`` random ones; ``hyperparameters``: log-hyperparameters of an
    earlier fitted model (Algorithm 1 line 2) used as the start of every MAP fit, instead of
    the default start and random restarts, until the fifth refit. With ``journal``, an
    existing file is resumed (its settings win; ``settings`` that differ are refused) and
    every evaluation is appended. ``strategy``: one of :data:`STRATEGIES` (default
    ``"paper"``), whose :data:`STRATEGY_SETTINGS` go over the arguments above. ``settings``:
    further :class:`gaitbo.Config` settings, applied over the strategy's. ``report_falls``:
    tell the optimizer each trial's falls, ``(falls, runs)`` (default ``None``: every strategy
    but ``"paper"`` does; the paper's optimizer sees only eq. 13). ``progress(line)`` receives
    one line per evaluation. The evaluations run through :func:`gaitbo.minimize`'s loop.

    Returns the optimizer and one record per evaluation (``x``, ``y``, ``speed``, ``falls``,
    ``pred_mean``/``pred_std`` of eq. 13 before the evaluation, ``source``, criteria).
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy: unknown value {strategy!r}; expected one of {STRATEGIES}")
    if criterion not in CRITERIA:
        raise ValueError(f"criterion: unknown value {criterion!r}; expected one of {CRITERIA}")
    extra = {**STRATEGY_SETTINGS[strategy], **(settings or {})}
    if report_falls is None:
        report_falls = strategy != "paper"
    unknown = sorted(set(extra) - set(SETTINGS))
    if unknown:
        raise ValueError(f"settings: unknown setting(s) {unknown}; expected names of gaitbo.Config")
    own = {
        "acquisition": acquisition,
        "kappa": kappa,
        "kappa_scale": kappa_scale,
        "kernel": kernel,
        "direct_evals_per_dim": direct_evals_per_dim,
        "lbfgs_starts": lbfgs_starts,
        "output_transform": output_transform,
        "lengthscale_prior": lengthscale_prior,
        "n_init": n_init,
        "seed": seed,
        "on_error": "penalize",
    }
    opt, records = _open_bo(journal, {**own, **extra}, extra, prior_data, hyperparameters)
    loop = _FoxLoop(opt, records, evals, criterion, options, initial_points, report_falls, progress)
    run_loop(opt, loop.objective, int(evals), ask=loop.ask, catch=False)
    return opt, records


def _open_bo(
    journal: Any,
    fresh: dict[str, Any],
    extra: dict[str, Any],
    prior_data: Any,
    hyperparameters: Sequence[float] | None,
) -> tuple[BayesOpt, list[dict[str, Any]]]:
    """:func:`run_bo`'s optimizer and the records of the trials its journal already holds."""
    if journal is not None and os.path.exists(journal) and os.path.getsize(journal) > 0:
        records = [r for r in journal_records(journal) if r["status"] in ("ok", "failed")]
        return BayesOpt.resume(journal, **extra), records
    opt = BayesOpt(
        fox.BOUNDS, journal=journal, names=fox.PARAMETER_NAMES, prior_data=prior_data, **fresh
    )
    if hyperparameters is not None:
        # Algorithm 1 line 2: the old model's hyperparameters start the MAP fits; the
        # periodic full refit adds random restarts again in case the hardware change
        # moved the optimum far.
        opt.warm_start(hyperparameters)
    return opt, []


class _FoxLoop:
    """The Fox-specific parts of :func:`run_bo`'s evaluations: which gait comes next (the
    ``initial_points`` first), its noise seed and prediction, its record and progress line.

    ``ask`` and ``objective`` alternate (the loop's inline executor): ``ask`` leaves the
    trial's index, source and prediction in ``now`` for the evaluation that follows.
    """

    def __init__(
        self, opt, records, evals, criterion, options, initial_points, report_falls, progress
    ) -> None:
        self.opt, self.records, self.evals, self.criterion = opt, records, int(evals), criterion
        self.options, self.report_falls = dict(options or {}), bool(report_falls)
        self.progress: Callable[[str], Any] | None = progress
        self.seed = opt.seed  # a resumed journal's seed wins
        queue = [] if initial_points is None else [np.asarray(p, float) for p in initial_points]
        self.queue = queue[len(records) :]
        self.best = max((r["speed"] for r in records), default=-math.inf)
        self.now: dict[str, Any] = {}

    def ask(self) -> np.ndarray:
        opt = self.opt
        k, n_hist = opt.n_evaluated, len(opt.history)
        if self.queue:
            x = np.clip(self.queue.pop(0), fox.BOUNDS[:, 0], fox.BOUNDS[:, 1])
            mu, sd = opt.predict(x[None]) if opt.n_obs > 0 else ([math.nan], [math.nan])
            self.now = {"k": k, "source": "prior", "pred": (float(mu[0]), float(sd[0]))}
            return x
        x = opt.ask()
        h = opt.history[-1] if len(opt.history) > n_hist else {}
        m, s = h.get("mean"), h.get("std")
        pred = (math.nan if m is None else float(m), math.nan if s is None else float(s))
        self.now = {"k": k, "source": h.get("source", "resumed"), "pred": pred}
        return x

    def objective(self, x: np.ndarray) -> Outcome:
        k, source, pred = self.now["k"], self.now["source"], self.now["pred"]
        crit = self.criterion
        t0 = time.perf_counter()
        det = evaluate(x, self.seed, k, options=self.options)
        dt = time.perf_counter() - t0
        value = criterion_value(det, crit)
        speed = det["mean_velocity"]
        info = dict(det, speed=speed, criterion=crit, pred_mean=pred[0], pred_std=pred[1])
        info["source"] = source
        rec = {"x": x.tolist(), "y": value, "status": "ok" if value is not None else "failed"}
        rec.update(info)
        self.records.append(rec)
        self.best = max(self.best, speed)
        if self.progress is not None:
            state = "walked" if det["falls"] == 0 else f"fell {det['falls']}/3"
            extra = "" if crit == "speed" else f"  {crit} {value}"
            self.progress(
                f"eval {k + 1:3d}/{self.evals} [{source:>5}]  speed {speed:6.3f} m/s  "
                f"best {self.best:6.3f} m/s  {state}{extra}  ({dt:.2f} s)"
            )
        return Outcome(
            value,
            info,
            falls=(int(det["falls"]), len(det["runs"])) if self.report_falls else None,
            reason=None if value is not None else f"{crit}: gait fell",
        )


def refit_journal(
    path: str | os.PathLike[str], criterion: str, *, kernel: str = "se_ard"
) -> dict[str, Any]:
    """Fit a GP on the journal's trials under ``criterion`` (no new simulation) and return
    its recommendation: the evaluated gait of lowest posterior mean of that criterion."""
    recs = [r for r in journal_records(path) if "runs" in r]
    if not recs:
        raise ValueError(f"journal: {path} has no finished gaitbo fox trial")
    opt = BayesOpt(
        fox.BOUNDS,
        n_init=0,
        seed=0,
        names=fox.PARAMETER_NAMES,
        kernel=kernel,
        output_transform=OUTPUT_TRANSFORM,
        lengthscale_prior=LENGTHSCALE_PRIOR,
    )
    vals = [criterion_value(r, criterion) for r in recs]
    n_ok = sum(v is not None for v in vals)
    # Valid trials first: the optimizer's penalty for a failed trial (a gait that fell) is
    # "worse than the worst valid value so far", which needs the valid values told already.
    for r, v in sorted(zip(recs, vals), key=lambda rv: rv[1] is None):
        opt.tell(r["x"], v, failed=v is None)
    if n_ok == 0:
        raise ValueError(f"journal: no trial of {path} has a valid {criterion} (all fell?)")
    x, mean, std = opt.recommend()
    i = int(np.argmin([np.max(np.abs(np.asarray(r["x"]) - x)) for r in recs]))
    r = recs[i]
    return {
        "criterion": criterion,
        "journal": str(path),
        "trials": len(recs),
        "valid_trials": n_ok,
        "recommended_x": x.tolist(),
        "recommended_evaluation": i + 1,
        "posterior_mean": mean,
        "posterior_std": std,
        "observed": {
            "speed": float(r["mean_velocity"]),
            "falls": int(r["falls"]),
            "energy": float(r["energy"]),
            "cost_of_transport": float(r["cost_of_transport"]),  # the journal writes inf as "inf"
        },
    }


# --------------------------------------------------------------------------- baselines


def grid_design(levels: Sequence[float] = (0.25, 0.75)) -> np.ndarray:
    """The paper's 2-level grid (Section 3.3): every combination of the given fractions of
    each parameter's range, (2^8, 8) for two levels. The levels are the centres of a
    2-cell split of each range (the bounds themselves are extreme gaits)."""
    lv = np.asarray(levels, dtype=float)
    idx = np.stack(np.meshgrid(*([np.arange(len(lv))] * 8), indexing="ij"), -1).reshape(-1, 8)
    lo, hi = fox.BOUNDS[:, 0], fox.BOUNDS[:, 1]
    return lo + lv[idx] * (hi - lo)


def run_baseline(
    method: str,
    *,
    evals: int,
    seed: int,
    options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One baseline: ``random`` (``evals`` uniform random gaits), ``grid`` (the 256-point
    2-level grid) or ``hand`` (``HAND_TUNED``, one evaluation). Each gait gets one eq. 13
    evaluation with the same noise seeds a BO run of ``seed`` would use; the chosen gait is
    the best observed one."""
    if method == "random":
        rng = np.random.default_rng([int(seed), 7])
        lo, hi = fox.BOUNDS[:, 0], fox.BOUNDS[:, 1]
        X = lo + rng.random((int(evals), 8)) * (hi - lo)
    elif method == "grid":
        X = grid_design()
    elif method == "hand":
        X = np.asarray(fox.HAND_TUNED, dtype=float)[None]
    else:
        raise ValueError(f"baseline: unknown method {method!r}; expected random, grid or hand")
    dets = evaluate_many(X, seed, 0, options=options)
    speeds = np.array([d["mean_velocity"] for d in dets])
    i = int(np.argmax(speeds))
    return {
        "method": method,
        "evaluations": len(dets),
        "best_observed_speed": float(speeds[i]),
        "best_x": X[i].tolist(),
        "best_falls": dets[i]["falls"],
        "walking_fraction": float(np.mean([d["falls"] == 0 for d in dets])),
        "speeds": speeds.tolist(),
    }


# --------------------------------------------------------------------------- figures


def fig8_data(
    records: Sequence[dict[str, Any]], journal: str | os.PathLike[str] | None = None
) -> dict[str, np.ndarray]:
    """The numbers Fig. 8 draws, one entry per evaluation in evaluation order: ``speed`` (m/s,
    measured), ``init`` (True for the random initial gaits), ``falls`` (runs of the trial that
    fell, of 3), and the 95% interval the model
    predicted for the measurement before the evaluation, ``lower``/``upper`` (m/s; NaN for the
    initial gaits), with ``band`` saying which interval it is.

    With ``journal`` (the run's journal) the interval is the model's *predictive* interval of
    the measurement, its noise included (:func:`gaitbo.dashboard.one_step_predictions`, which
    rebuilds each step's model from the journal); without, only the band of the latent mean
    speed recorded in ``records`` (``pred_mean``/``pred_std``) is available.
    """
    speed = np.array([r["speed"] for r in records], dtype=float)
    init = np.array([r.get("source") == "init" for r in records])
    if journal is not None:
        from gaitbo.dashboard import one_step_predictions

        preds = one_step_predictions(journal)
        trials = read_journal(journal).in_tell_order
        if len(trials) != len(records):
            raise ValueError(
                f"journal: {journal} has {len(trials)} finished trials, records {len(records)}"
            )
        mean = np.full(len(trials), math.nan)
        sd = np.full(len(trials), math.nan)
        for k, t in enumerate(trials):
            p = preds.get(t.id)
            if p is not None:
                mean[k], sd[k] = -p["mean"], p["std_meas"]
        band = "predictive"
    else:
        mean = -np.array([r.get("pred_mean", math.nan) for r in records], dtype=float)
        sd = np.array([r.get("pred_std", math.nan) for r in records], dtype=float)
        band = "latent"
    mean[init], sd[init] = math.nan, math.nan
    z95 = 1.959963984540054
    return {
        "speed": speed,
        "init": init,
        "falls": np.array([int(r.get("falls", 0)) for r in records], dtype=int),
        "mean": mean,
        "lower": mean - z95 * sd,
        "upper": mean + z95 * sd,
        "band": np.array(band),
    }


def plot_fig8(
    records: Sequence[dict[str, Any]],
    path: str | os.PathLike[str],
    n_init: int,
    journal: str | os.PathLike[str] | None = None,
):
    """The paper's Fig. 8: the measured walking speed of every evaluation (red) with the 95%
    interval the model predicted for that measurement before the evaluation (blue bars), the
    random initial gaits shaded grey, trials in which the robot fell marked with a cross. The
    legend states how many measurements fall outside their interval. With ``journal`` the
    interval includes the model's measurement noise (see :func:`fig8_data`); ``n_init`` is kept
    for callers (the initial gaits are read from the records' ``source``)."""
    from gaitbo.plotting import legend_below, plot_predicted_band

    d = fig8_data(records, journal)
    speed = d["speed"]
    top = max(0.8, float(np.nanmax(speed)) + 0.1)
    fig = plot_predicted_band(
        speed,
        d["mean"],
        np.zeros_like(speed),
        None,
        lower=d["lower"],
        upper=d["upper"],
        band=str(d["band"]),
        ylabel="average walking speed (m/s)",
        observed_label="measured speed (eq. 13, 3 runs of 12 s)",
        title="Fox: Bayesian gait optimization (cf. paper Fig. 8)",
        highlight=d["init"],
        highlight_label=f"initial gaits ({int(d['init'].sum())})",
        ylim=(min(-0.05, float(np.nanmin(speed)) - 0.02), top),
    )
    fell = d["falls"] > 0
    if fell.any():
        ax = fig.axes[0]
        it = np.arange(1, len(speed) + 1)
        ax.scatter(
            it[fell],
            speed[fell],
            marker="x",
            s=22,
            lw=1.0,
            color="black",
            zorder=6,
            label=f"a run fell ({int(fell.sum())} of {len(speed)} trials)",
        )
        if ax.get_legend() is not None:
            ax.get_legend().remove()  # redrawn with the fall marks
        legend_below(ax)
    from gaitbo.plotting import save

    save(fig, path)
    return fig


def plot_gait_run(run: fox.FoxRun, path: str | os.PathLike[str]):
    """``best_gait_run.png``: the recommended gait's recorded check walk
    (:func:`gaitbo.plotting.plot_fox_run`: labelled thresholds, legends outside the traces)."""
    from gaitbo.plotting import plot_fox_run

    return plot_fox_run(run, path)


# --------------------------------------------------------------------------- command


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``gaitbo fox`` on an ``argparse`` sub-parsers object."""
    p = subparsers.add_parser(
        "fox",
        help="Bayesian gait optimization of the simulated biped Fox (paper Fig. 8)",
        description=__doc__.split("\n\n")[0],
    )
    _add_arguments(p)
    p.set_defaults(func=run)
    return p


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--evals", type=int, default=100, help="evaluations incl. initial (100)")
    p.add_argument("--seed", type=int, default=0, help="seed of the design and the noise (0)")
    p.add_argument("--n-init", type=int, default=3, help="uniform random initial gaits (3)")
    p.add_argument(
        "--strategy",
        default=DEFAULT_STRATEGY,
        choices=STRATEGIES,
        help="paper: GP-UCB on eq. 13 (the paper's experiment); fall-aware: falls told to a "
        "fall model that bounds the risk of each proposed gait; safe: fall-aware, starting "
        f"from the hand-tuned gait ({DEFAULT_STRATEGY})",
    )
    p.add_argument(
        "--acquisition", default="gp-ucb", choices=("gp-ucb", "ucb", "ei", "pi"), help="(gp-ucb)"
    )
    p.add_argument("--kappa", type=float, help="fixed UCB exploration weight (for ucb)")
    p.add_argument(
        "--kappa-scale",
        type=float,
        help=f"GP-UCB nu (paper: {KAPPA_SCALE}; the other strategies: the engine's default)",
    )
    p.add_argument(
        "--direct-evals-per-dim",
        type=int,
        help="DIRECT budget of the acquisition search per dimension (paper: "
        f"{DIRECT_EVALS_PER_DIM}; the other strategies: the engine's default)",
    )
    p.add_argument(
        "--lbfgs-starts",
        type=int,
        help="L-BFGS-B refinements per acquisition search (paper: "
        f"{LBFGS_STARTS}; the other strategies: the engine's default)",
    )
    p.add_argument("--resume", action="store_true", help="continue the journal in --out")
    p.add_argument("--out", type=Path, default=Path("results/fox"), help="(results/fox/)")
    p.add_argument(
        "--criterion",
        default="speed",
        choices=CRITERIA,
        help="speed: optimize eq. 13; energy / cost_of_transport: re-fit the existing journal in "
        "--out on that criterion and report its recommended gait (no new simulation)",
    )
    p.add_argument("--baseline", default="none", choices=BASELINES, help="also run baselines")
    p.add_argument("--no-animation", action="store_true", help="skip the GIF")
    p.add_argument("--check-duration", type=float, default=120.0, help="check walk, s (120)")
    p.add_argument("--check-seeds", type=int, default=5, help="check walks (5)")
    p.add_argument("--quick", action="store_true", help="tiny budget (tests, smoke runs)")


def main(argv: Sequence[str] | None = None) -> int:
    """``gaitbo fox`` as a stand-alone program (for tests and ``python -m``)."""
    p = argparse.ArgumentParser(prog="gaitbo fox", description=__doc__.split("\n\n")[0])
    _add_arguments(p)
    args = p.parse_args(list(sys.argv[1:] if argv is None else argv))
    return run_command(run, args, "fox")


def _write_json(path: Path, obj: Any) -> None:
    from gaitbo.journal import json_safe

    path.write_text(json.dumps(json_safe(obj), indent=2) + "\n")


def run(args: argparse.Namespace) -> int:
    """Run ``gaitbo fox`` with parsed arguments; returns the exit status."""
    t_start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    journal = out / "journal.jsonl"
    evals, n_init = int(args.evals), int(args.n_init)
    check_duration, check_seeds = float(args.check_duration), int(args.check_seeds)
    gif_seconds, gif_fps = 6.0, 15
    if args.quick:
        evals, n_init = min(evals, 8), min(n_init, 3)
        check_duration, check_seeds, gif_seconds = (
            min(check_duration, 12.0),
            min(check_seeds, 2),
            1.0,
        )
    if evals < 1 or n_init < 0 or n_init > evals:
        raise ValueError(f"--evals/--n-init: need 0 <= n_init <= evals, got {n_init}, {evals}")
    if check_seeds < 1 or check_duration <= 0:
        raise ValueError("--check-seeds/--check-duration: need >= 1 seed and a duration > 0")

    if args.criterion != "speed" and journal.exists() and journal.stat().st_size > 0:
        res = refit_journal(journal, args.criterion)
        res["wall_time_s"] = time.perf_counter() - t_start
        _write_json(out / f"criterion_{args.criterion}.json", res)
        o = res["observed"]
        print(
            f"gaitbo fox: re-fit {res['trials']} journal trials on {args.criterion} "
            f"({res['valid_trials']} valid, no new simulation)\n"
            f"  recommended: evaluation {res['recommended_evaluation']}, posterior mean "
            f"{res['posterior_mean']:.4g} +- {res['posterior_std']:.2g}; observed: speed "
            f"{o['speed']:.3f} m/s, falls {o['falls']}, energy {o['energy']:.1f} J, "
            f"cost of transport {o['cost_of_transport']:.2f}\n"
            f"  x = {np.round(res['recommended_x'], 3).tolist()}\n"
            f"  wrote {out / f'criterion_{args.criterion}.json'}"
        )
        return 0
    if args.criterion != "speed":
        # A fresh run on energy would tell its first trials (that fall) the optimizer's
        # penalty before any valid value exists, i.e. 1.0 J: better than any walking gait.
        raise ValueError(
            f"--criterion {args.criterion}: needs an existing journal in --out to re-fit "
            f"({journal} not found); optimize speed first"
        )
    if journal.exists() and journal.stat().st_size > 0 and not args.resume:
        raise ValueError(f"--out: {journal} exists; pass --resume to continue it or another --out")

    start = "the hand-tuned gait" if args.strategy == "safe" else f"{n_init} random"
    print(
        f"gaitbo fox: {evals} evaluations ({start}, then {args.acquisition}, strategy "
        f"{args.strategy}) of eq. 13 (3 runs x 12 s), seed {args.seed}, criterion "
        f"{args.criterion}; journal {journal}"
    )
    given = {
        "kappa_scale": args.kappa_scale,
        "direct_evals_per_dim": args.direct_evals_per_dim,
        "lbfgs_starts": args.lbfgs_starts,
    }
    t0 = time.perf_counter()
    opt, records = run_bo(
        evals=evals,
        seed=int(args.seed),
        n_init=n_init,
        acquisition=args.acquisition,
        kappa=args.kappa,
        criterion=args.criterion,
        journal=journal,
        progress=lambda s: print(s, flush=True),
        strategy=args.strategy,
        settings={k: v for k, v in given.items() if v is not None},
    )
    t_bo = time.perf_counter() - t0
    x_rec, mean_rec, std_rec = opt.recommend()
    p_fall_rec = float(opt.fall_probability(x_rec[None])[0])
    speeds = np.array([r["speed"] for r in records])
    ib = int(np.argmax(speeds))
    i_rec = int(np.argmin([np.max(np.abs(np.asarray(r["x"]) - x_rec)) for r in records]))

    t0 = time.perf_counter()
    check = check_gait(x_rec, duration=check_duration, n_seeds=check_seeds)
    check_best = check_gait(records[ib]["x"], duration=check_duration, n_seeds=check_seeds)
    t_check = time.perf_counter() - t0
    print(
        f"recommended gait (evaluation {i_rec + 1}, lowest posterior mean): measured "
        f"{speeds[i_rec]:.3f} m/s"
        + ("" if math.isnan(p_fall_rec) else f", P(fall) per run {p_fall_rec:.3f}")
        + f"; {check_seeds} x {check_duration:g} s walk: mean "
        f"{check['mean_speed']:.3f} m/s, {check['falls']} falls"
    )
    print(
        f"best observed (evaluation {ib + 1}): {speeds[ib]:.3f} m/s; {check_seeds} x "
        f"{check_duration:g} s walk: mean {check_best['mean_speed']:.3f} m/s, "
        f"{check_best['falls']} falls"
    )

    t0 = time.perf_counter()
    n_init_used = sum(r.get("source") == "init" for r in records)
    plot_fig8(records, out / "fig8_speed.png", n_init_used, journal=journal)
    run_rec = fox.simulate(x_rec, seed=CHECK_SEED, record=True)
    plot_gait_run(run_rec, out / "best_gait_run.png")
    gif = None
    if not args.no_animation:
        gif = out / "best_gait.gif"
        fox.animate(run_rec, gif, fps=gif_fps, max_frames=int(gif_seconds * gif_fps) + 1)
    t_fig = time.perf_counter() - t0

    baselines: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    methods = {"none": [], "all": ["random", "grid", "hand"]}.get(args.baseline, [args.baseline])
    for m in methods:
        b = run_baseline(m, evals=evals, seed=int(args.seed))
        b["check"] = check_gait(b["best_x"], duration=check_duration, n_seeds=check_seeds)
        baselines.append(b)
        print(
            f"baseline {m}: {b['evaluations']} evaluations, best observed "
            f"{b['best_observed_speed']:.3f} m/s; check mean {b['check']['mean_speed']:.3f} "
            f"m/s, {b['check']['falls']} falls"
        )
    t_base = time.perf_counter() - t0
    if baselines:
        _write_baselines(out, records, speeds, i_rec, check, baselines, check_seeds, check_duration)

    summary = {
        "command": "gaitbo fox",
        "settings": {
            "evals": evals,
            "strategy": args.strategy,
            "seed": int(opt.seed),
            "n_init": n_init,
            "acquisition": opt.acquisition,
            "kappa": opt.kappa,
            "kappa_scale": opt.kappa_scale,
            "direct_evals_per_dim": opt.direct_evals_per_dim,
            "lbfgs_starts": opt.lbfgs_starts,
            "criterion": args.criterion,
            "quick": bool(args.quick),
            "check_duration_s": check_duration,
            "check_seeds": check_seeds,
            "runs_per_evaluation": 3,
            "run_duration_s": 12.0,
        },
        "evaluations": len(records),
        "speeds": speeds.tolist(),
        "falls": [r["falls"] for r in records],
        "walked_fraction": float(np.mean([r["falls"] == 0 for r in records])),
        "trials_with_fall": int(sum(r["falls"] > 0 for r in records)),
        "runs_fallen": int(sum(r["falls"] for r in records)),
        "recommended": {
            "x": x_rec.tolist(),
            "params": dict(zip(fox.PARAMETER_NAMES, x_rec.tolist())),
            "evaluation": i_rec + 1,
            "posterior_mean_speed": -mean_rec,
            "posterior_std": std_rec,
            "measured_speed": float(speeds[i_rec]),
            "p_fall_per_run": None if math.isnan(p_fall_rec) else p_fall_rec,
            "check": check,
        },
        "best_observed": {
            "x": records[ib]["x"],
            "evaluation": ib + 1,
            "speed": float(speeds[ib]),
            "check": check_best,
        },
        "first_evaluation_over_0.4": next((i + 1 for i, v in enumerate(speeds) if v > 0.4), None),
        "baselines": baselines,
        "files": {
            "journal": str(journal),
            "fig8": str(out / "fig8_speed.png"),
            "run_plot": str(out / "best_gait_run.png"),
            "animation": None if gif is None else str(gif),
        },
        "paper": {"speed_m_s": 0.45, "evaluations": 80, "check": "2 minutes without falling"},
        "wall_time_s": {
            "optimization": t_bo,
            "check": t_check,
            "figures": t_fig,
            "baselines": t_base,
            "total": time.perf_counter() - t_start,
        },
    }
    _write_json(out / "summary.json", summary)
    print(f"wrote {out}/: journal.jsonl, summary.json, fig8_speed.png, best_gait_run.png", end="")
    print(", best_gait.gif" if gif else "", end="")
    print(", baselines.md" if baselines else "")
    print(f"total {summary['wall_time_s']['total']:.1f} s")
    return 0


def _write_baselines(out, records, speeds, i_rec, check, baselines, n_seeds, duration) -> None:
    rows = [
        {
            "method": f"BO ({records[0].get('criterion', 'speed')}, recommended)",
            "evaluations": len(records),
            "best_observed_speed": float(np.max(speeds)),
            "chosen_speed": float(speeds[i_rec]),
            "check_mean_speed": check["mean_speed"],
            "check_falls": check["falls"],
        }
    ]
    for b in baselines:
        rows.append(
            {
                "method": b["method"],
                "evaluations": b["evaluations"],
                "best_observed_speed": b["best_observed_speed"],
                "chosen_speed": b["best_observed_speed"],
                "check_mean_speed": b["check"]["mean_speed"],
                "check_falls": b["check"]["falls"],
            }
        )
    _write_json(out / "baselines.json", rows)
    lines = [
        f"| method | evaluations | best observed (m/s) | chosen gait, measured (m/s) | "
        f"{n_seeds} x {duration:g} s check (m/s) | check falls |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['evaluations']} | {r['best_observed_speed']:.3f} | "
            f"{r['chosen_speed']:.3f} | {r['check_mean_speed']:.3f} | {r['check_falls']} |"
        )
    (out / "baselines.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
