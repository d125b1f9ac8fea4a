"""Bayesian optimization (the paper's Algorithm 1): the ask/tell engine and ``minimize``.

The numerics (scaling, GP fit with MAP hyperparameters, acquisition, DIRECT then L-BFGS-B)
run in Rust (``gaitbo._core.Optimizer``). This module adds what a lab needs around it: input
validation, the crash-safe journal, failed-trial policies, pending trials, and the loop.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from gaitbo import _parallel
from gaitbo._errors import core as _core
from gaitbo._result import OptimizeResult
from gaitbo.journal import Journal, read_journal

__all__ = [
    "BayesOpt",
    "minimize",
    "ACQUISITIONS",
    "INIT_DESIGNS",
    "ON_ERROR",
    "OUTPUT_TRANSFORMS",
]

ACQUISITIONS = ("gp-ucb", "ucb", "ei", "pi")
#: Output transforms of the Rust core (``bo_core::transform``), applied to the observed values
#: before the GP sees them; see :class:`BayesOpt`.
OUTPUT_TRANSFORMS = ("standardize", "log-tail", "log-log-tail", "copula", "auto")
INIT_DESIGNS = ("uniform", "lhs", "sobol")
ON_ERROR = ("penalize", "skip", "raise")

#: Failed trials under ``on_error="penalize"`` get ``worst + PENALTY_MARGIN * spread`` where
#: ``worst`` and ``spread`` (max - min, or 1 when fewer than two distinct values) are taken over
#: the successful values told so far (1.0 if none): worse than anything seen, but on the same
#: scale, so the GP learns "bad here" without one huge outlier wrecking its fit.
PENALTY_MARGIN = 0.1

#: Default ``refit_growth`` of :class:`BayesOpt` and :func:`minimize` (see there).
DEFAULT_REFIT_GROWTH = 0.0


def _check_bounds(bounds: Any) -> np.ndarray:
    try:
        b = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bounds: need a sequence of (lo, hi) pairs, got {bounds!r}") from exc
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] == 0:
        raise ValueError(f"bounds: need shape (d, 2) with d >= 1, got shape {b.shape}")
    for i, (lo, hi) in enumerate(b):
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError(f"bounds: dimension {i} has a non-finite bound ({lo}, {hi})")
        if not lo < hi:
            raise ValueError(f"bounds: dimension {i} needs lo < hi, got ({lo}, {hi})")
    return b


def _check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value.lower() not in choices:
        raise ValueError(f"{name}: unknown value {value!r}; expected one of {', '.join(choices)}")
    return value.lower()


def _check_x(x: Any, d: int, bounds: np.ndarray, name: str = "x") -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: need a 1-D array of {d} numbers, got {x!r}") from exc
    if arr.shape != (d,):
        raise ValueError(f"{name}: need {d} values (the dimension of bounds), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains non-finite values {arr.tolist()}")
    if np.any(arr < bounds[:, 0]) or np.any(arr > bounds[:, 1]):
        raise ValueError(f"{name}: {arr.tolist()} lies outside bounds {bounds.tolist()}")
    return arr


LENGTHSCALE_PRIORS = ("dim-scaled",)
NOISE_PRIORS = {"low": (1e-3, 0.5)}  # bo_core::optimizer::LOW_NOISE_PRIOR


def _positive_pair(value: Any) -> list[float] | None:
    """``value`` as two finite numbers > 0 (a prior's median and log std), else ``None``."""
    if isinstance(value, str):  # iterating "12" would give (1, 2)
        return None
    try:
        pair = [float(v) for v in value]
    except (TypeError, ValueError):
        return None
    return pair if len(pair) == 2 and all(math.isfinite(v) and v > 0 for v in pair) else None


def _check_lengthscale_prior(value: Any) -> str | list[float] | None:
    if value is None:
        return None
    if isinstance(value, str):
        return _check_choice("lengthscale_prior", value, LENGTHSCALE_PRIORS)
    pair = _positive_pair(value)
    if pair is None:
        raise ValueError(
            f"lengthscale_prior: need None, 'dim-scaled' or (median > 0, log_std > 0), "
            f"got {value!r}"
        )
    return pair


def _check_noise_prior(value: Any) -> str | list[float] | None:
    if value is None:
        return None
    if isinstance(value, str):
        return _check_choice("noise_prior", value, tuple(NOISE_PRIORS))
    pair = _positive_pair(value)
    if pair is None:
        raise ValueError(
            f"noise_prior: need None, 'low' or (median > 0, log_std > 0), got {value!r}"
        )
    return pair


def _noise_prior_pair(value: str | list[float] | None) -> tuple[float, float] | None:
    """(median, log std) of the noise prior for the core, or None (its default)."""
    if value is None:
        return None
    return NOISE_PRIORS[value] if isinstance(value, str) else (value[0], value[1])


def _lengthscale_prior_pair(value: str | list[float] | None, d: int) -> tuple[float, float] | None:
    """(median, log std) of the length-scale prior for the core, or None (its default)."""
    if value is None:
        return None
    if value == "dim-scaled":
        return (math.exp(math.sqrt(2.0) + 0.5 * math.log(d)), math.sqrt(3.0))
    return (float(value[0]), float(value[1]))


class BayesOpt:
    """Ask/tell Bayesian optimizer (GP-UCB by default) for *minimization*.

    Parameters
    ----------
    bounds : (d, 2) array-like
        Box of the search space in the user's units; every row ``lo < hi``, finite.
    acquisition : {"gp-ucb", "ucb", "ei", "pi"}
        ``"gp-ucb"``: ``mu - kappa_t sigma`` with the GP-UCB schedule of Srinivas et al. (2010)
        (or a fixed ``kappa`` if given); ``"ucb"`` needs a fixed ``kappa``; ``"ei"``/``"pi"``:
        expected improvement / probability of improvement (log-space, stable).
    kappa : float, optional
        Fixed exploration weight for UCB (overrides the schedule).
    n_init : int, optional
        Size of the initial design, evaluated before the model is used. Default ``d + 1``.
    init : {"uniform", "lhs", "sobol"}
        Initial design: uniform random (the paper's), Latin hypercube, or scrambled Sobol.
    seed : int, optional
        Seed of every random choice. ``None`` draws one (recorded in the journal, so a resumed
        run is still reproducible).
    journal : path, optional
        JSON-lines file that receives every ask and tell, fsync'ed as it happens. If the file
        exists, the run resumes from it (same bounds required).
    names : sequence of str, optional
        Parameter names (recorded in the journal, used in tables).
    on_error : {"penalize", "skip", "raise"}
        What a failed trial (``tell(x, failed=True)``, or a NaN/inf value) does to the model:
        ``penalize`` tells ``worst + 0.1 * spread`` of the values so far; ``skip`` records it but
        leaves it out of the model; ``raise`` raises ``ValueError`` (after recording it).
    kernel : {"se_ard", "matern52"}
        GP covariance; the paper's is SE-ARD.
    refit_every : int
        Re-estimate the MAP hyperparameters at most every ``refit_every`` observations (with
        ``refit_growth=0``, exactly every ``refit_every``; 1 = always); in between,
        observations are added to the Cholesky factor incrementally.
    refit_growth : float
        Also wait until the data have grown by this fraction since the last fit: a refit is
        due once ``n - n_fit >= max(refit_every, ceil(refit_growth * n_fit))``. Default ``0``
        (``refit_every`` alone decides). ``0.05`` refits every observation up to n = 20,
        every 5th at n = 100 and every 50th at n = 1000: for long runs (an ask at n = 2000 in
        8-D then costs 0.67 s amortized instead of 6.9 s), at some cost in sample efficiency
        on noisy problems (measured in ``BENCHMARKS.md``).
    warm_refit_max_iter : int
        Iteration limit of the L-BFGS-B runs of the refits that start from the previous
        hyperparameters only (full refits with random restarts always converge). ``0`` (the
        default) means no limit.
    prior_data : (X, y), optional
        Earlier evaluations (Algorithm 1, line 1) that seed the model; they count as data but
        not as evaluations of this run.
    delta : float
        GP-UCB confidence parameter (default 0.1).
    kappa_scale : float, optional
        GP-UCB's ``nu``: ``kappa_t = sqrt(nu * 2 log(t^(d/2+2) pi^2 / (3 delta)))``. Default
        0.1 (measured: the theoretical ``nu = 1`` over-explores; see the Concepts guide);
        ``1`` gives the textbook schedule.
    output_transform : {"auto", "log-tail", "log-log-tail", "standardize", "copula"}
        How observed values are mapped before the GP sees them (always monotone, so the
        minimum stays where it is). ``"standardize"``: affine. ``"log-tail"``: values far
        above the median grow logarithmically. ``"log-log-tail"``: everything above the median
        is squeezed doubly-logarithmically onto the scale of the better half (for objectives
        whose bad region is orders of magnitude worse, e.g. unstable controllers; see
        ``docs/lqr.md``). ``"copula"``: normal scores of the ranks. ``"auto"`` (default):
        at each model fit, ``"log-log-tail"`` if the worst observation lies more than 300
        times as far above the median as the best lies below it, else ``"log-tail"``
        (measured: the squeeze pays off for such heavy tails, but under moderate noise it
        skews the noise and hurts; BENCHMARKS.md, "Output transform").
    direct_evals_per_dim : int
        Budget of the DIRECT search of the acquisition, per input dimension (default 250).
    lbfgs_starts : int
        How many of the best DIRECT points L-BFGS-B refines (default 5; the best observed
        point is always refined too).
    min_noise_variance : float
        Lower bound of the model's noise variance, in standardized output units (the
        transformed observations have variance 1). Default 1e-6: a noise floor of 0.1 % of
        the output's standard deviation, right for measured objectives. For a deterministic
        objective (an analytic function, a noise-free simulation) ``1e-14`` lets the model
        interpolate and the search refine the optimum to many more digits (BENCHMARKS.md).
        At or below ``1e-10`` the objective counts as deterministic: :meth:`recommend`
        returns the best observed point, ``"auto"`` uses the log-log tail, and :meth:`ask`
        never repeats an evaluated or pending point (a candidate closer than 1e-3
        length-scales to one is skipped for the next-best unless its posterior mean improves
        on the best; nothing new is learned there).
    lengthscale_prior : {None, "dim-scaled"} or (median, log_std)
        Log-normal prior of the MAP fit on every length-scale, in unit-cube units (the box's
        side is 1). ``None``: the engine's default, which depends on the noise: median 0.3
        and log std 0.5 when the noise is estimated (a length-scale beyond the box costs
        several nats, so the fit does not explain an input's effect away as noise;
        BENCHMARKS.md, "Length-scale prior"), median 0.5 and log std 1 for a deterministic
        objective (``min_noise_variance <= 1e-10``).
        ``"dim-scaled"``: median ``exp(sqrt(2) + log(d) / 2)`` and log std ``sqrt(3)``
        (Hvarfner, Hellsten & Nardi, "Vanilla Bayesian optimization performs great in high
        dimensions", ICML 2024): smoother models, and less of the search spent at the box's
        corners, as ``d`` grows. A pair gives the median and log std directly.
    noise_prior : None or (median, log_std)
        Log-normal prior of the MAP fit on the noise variance, in standardized output units
        (the transformed observations have variance 1). ``None``: the engine's default,
        median 1e-2 and log std 2 (wide: the data decide). ``"low"``: median 1e-3 and log std
        0.5, for a user who knows the noise std is a few percent of the spread of the
        results: the fit then does not call structure noise (on noisy Rastrigin-4 and noisy
        Branin it cut the median regret 2-3x), but it holds the noise estimate near 1e-3
        even when the data say otherwise, so it is wrong for a noisy robot (BENCHMARKS.md,
        "Declared low noise"). A user who knows the measurement noise (for example from
        repeated trials of one gait) can centre the prior on it: a noise std of a fraction
        ``r`` of the spread is a median of ``r**2``.
    """

    def __init__(
        self,
        bounds: Any,
        *,
        acquisition: str = "gp-ucb",
        kappa: float | None = None,
        n_init: int | None = None,
        init: str = "uniform",
        seed: int | None = None,
        journal: str | os.PathLike[str] | None = None,
        names: Sequence[str] | None = None,
        on_error: str = "penalize",
        kernel: str = "se_ard",
        refit_every: int = 1,
        refit_growth: float = DEFAULT_REFIT_GROWTH,
        warm_refit_max_iter: int = 0,
        prior_data: tuple[Any, Any] | None = None,
        delta: float = 0.1,
        kappa_scale: float | None = None,
        output_transform: str = "auto",
        direct_evals_per_dim: int = 250,
        lbfgs_starts: int = 5,
        min_noise_variance: float = 1e-6,
        lengthscale_prior: str | Sequence[float] | None = None,
        noise_prior: Sequence[float] | None = None,
    ) -> None:
        self.bounds = _check_bounds(bounds)
        d = self.bounds.shape[0]
        self.dim = d
        self.acquisition = _check_choice("acquisition", acquisition, ACQUISITIONS)
        if kappa is not None and not (
            isinstance(kappa, (int, float)) and math.isfinite(kappa) and kappa >= 0
        ):
            raise ValueError(f"kappa: need a finite number >= 0, got {kappa!r}")
        if self.acquisition == "ucb" and kappa is None:
            raise ValueError("kappa: acquisition 'ucb' needs a fixed kappa (or use 'gp-ucb')")
        self.kappa = None if kappa is None else float(kappa)
        if n_init is None:
            n_init = d + 1
        if not isinstance(n_init, (int, np.integer)) or isinstance(n_init, bool) or n_init < 0:
            raise ValueError(f"n_init: need an integer >= 0, got {n_init!r}")
        self.n_init = int(n_init)
        self.init = _check_choice("init", init, INIT_DESIGNS)
        if seed is None:
            seed = int.from_bytes(os.urandom(4), "little")
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
            raise ValueError(f"seed: need an integer >= 0, got {seed!r}")
        self.seed = int(seed)
        self.on_error = _check_choice("on_error", on_error, ON_ERROR)
        self.kernel = _check_choice("kernel", kernel, ("se_ard", "matern52"))
        if not isinstance(refit_every, (int, np.integer)) or refit_every < 1:
            raise ValueError(f"refit_every: need an integer >= 1, got {refit_every!r}")
        self.refit_every = int(refit_every)
        if (
            not isinstance(refit_growth, (int, float, np.integer, np.floating))
            or isinstance(refit_growth, bool)
            or not math.isfinite(refit_growth)
            or refit_growth < 0
        ):
            raise ValueError(f"refit_growth: need a finite number >= 0, got {refit_growth!r}")
        self.refit_growth = float(refit_growth)
        if (
            not isinstance(warm_refit_max_iter, (int, np.integer))
            or isinstance(warm_refit_max_iter, bool)
            or warm_refit_max_iter < 0
        ):
            raise ValueError(
                f"warm_refit_max_iter: need an integer >= 0, got {warm_refit_max_iter!r}"
            )
        self.warm_refit_max_iter = int(warm_refit_max_iter)
        if not (isinstance(delta, (int, float)) and 0.0 < delta < 1.0):
            raise ValueError(f"delta: need 0 < delta < 1, got {delta!r}")
        self.delta = float(delta)
        if kappa_scale is not None and not (
            isinstance(kappa_scale, (int, float)) and math.isfinite(kappa_scale) and kappa_scale > 0
        ):
            raise ValueError(f"kappa_scale: need a finite number > 0, got {kappa_scale!r}")
        self.kappa_scale = None if kappa_scale is None else float(kappa_scale)
        self.output_transform = _check_choice(
            "output_transform", output_transform, OUTPUT_TRANSFORMS
        )
        for name, v in (
            ("direct_evals_per_dim", direct_evals_per_dim),
            ("lbfgs_starts", lbfgs_starts),
        ):
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ValueError(f"{name}: need an integer >= 1, got {v!r}")
        self.direct_evals_per_dim = int(direct_evals_per_dim)
        self.lbfgs_starts = int(lbfgs_starts)
        if not (
            isinstance(min_noise_variance, (int, float, np.floating))
            and not isinstance(min_noise_variance, bool)
            and 0.0 < float(min_noise_variance) < 100.0
        ):
            raise ValueError(
                f"min_noise_variance: need a number with 0 < value < 100, "
                f"got {min_noise_variance!r}"
            )
        self.min_noise_variance = float(min_noise_variance)
        self.lengthscale_prior = _check_lengthscale_prior(lengthscale_prior)
        self.noise_prior = _check_noise_prior(noise_prior)
        if names is None:
            names = [f"x{i}" for i in range(d)]
        names = [str(n) for n in names]
        if len(names) != d:
            raise ValueError(f"names: need {d} names (one per dimension), got {len(names)}")
        self.names = names

        self._core = _core.Optimizer(
            self.bounds,
            acquisition=self.acquisition,
            kappa=self.kappa,
            delta=self.delta,
            n_init=self.n_init,
            init=self.init,
            seed=self.seed,
            kernel=self.kernel,
            refit_every=self.refit_every,
            refit_growth=self.refit_growth,
            warm_refit_max_iter=self.warm_refit_max_iter,
            kappa_scale=self.kappa_scale,
            output_transform=self.output_transform,
            direct_evals_per_dim=self.direct_evals_per_dim,
            lbfgs_starts=self.lbfgs_starts,
            min_noise_variance=self.min_noise_variance,
            lengthscale_prior=_lengthscale_prior_pair(self.lengthscale_prior, d),
            noise_prior=_noise_prior_pair(self.noise_prior),
        )
        # Trials: id -> dict(x, source, status, y, ...). Pending ones wait for their tell.
        self._trials: dict[int, dict[str, Any]] = {}
        self._pending: list[int] = []
        self._reoffer: list[int] = []
        self._next_id = 0
        self._ok_values: list[float] = []
        self._X: list[np.ndarray] = []
        self._y: list[float] = []  # effective values told to the model
        self._n_evaluated = 0
        self._n_prior = 0
        self.history: list[dict[str, Any]] = []

        if prior_data is not None:
            Xp, yp = prior_data
            Xp = np.atleast_2d(np.asarray(Xp, dtype=float))
            yp = np.asarray(yp, dtype=float).reshape(-1)
            if Xp.shape[0] != yp.shape[0] or Xp.shape[1] != d:
                raise ValueError(
                    f"prior_data: need X of shape (n, {d}) and y of shape (n,), "
                    f"got {Xp.shape} and {yp.shape}"
                )
            for xi, yi in zip(Xp, yp):
                self._core.tell(_check_x(xi, d, self.bounds, "prior_data"), float(yi))
            self._n_prior = len(yp)

        self.journal: Journal | None = None
        if journal is not None:
            path = os.fspath(journal)
            if os.path.exists(path) and os.path.getsize(path) > 0:
                self._replay(path)
            else:
                self.journal = Journal.create(path, self._header())

    # ------------------------------------------------------------------ journal / resume
    def _config(self) -> dict[str, Any]:
        return {
            "acquisition": self.acquisition,
            "kappa": self.kappa,
            "delta": self.delta,
            "n_init": self.n_init,
            "init": self.init,
            "seed": self.seed,
            "on_error": self.on_error,
            "kernel": self.kernel,
            "refit_every": self.refit_every,
            "refit_growth": self.refit_growth,
            "warm_refit_max_iter": self.warm_refit_max_iter,
            "kappa_scale": self.kappa_scale,
            "output_transform": self.output_transform,
            "direct_evals_per_dim": self.direct_evals_per_dim,
            "lbfgs_starts": self.lbfgs_starts,
            "min_noise_variance": self.min_noise_variance,
            "lengthscale_prior": self.lengthscale_prior,
            "noise_prior": self.noise_prior,
        }

    def _header(self) -> dict[str, Any]:
        return {
            "gaitbo": _core.__version__,
            "space": {"names": self.names, "bounds": self.bounds.tolist()},
            "config": self._config(),
        }

    @classmethod
    def resume(cls, path: str | os.PathLike[str], **overrides: Any) -> BayesOpt:
        """Continue the run recorded in journal ``path`` exactly where it stopped.

        The optimizer is rebuilt from the journal's header (bounds, names, configuration,
        seed); every finished trial is told again in the order it was recorded, nothing is
        evaluated twice, and pending trials (asked but never told) are offered again by the
        next :meth:`ask`. ``overrides`` may change settings that do not alter the past
        (e.g. ``on_error``).
        """
        contents = read_journal(path)
        space = contents.header.get("space", {})
        config = dict(contents.header.get("config", {}))
        # Journals written before these settings existed were run without them: resume the
        # same schedule, not today's default.
        config.setdefault("refit_growth", 0.0)
        config.setdefault("warm_refit_max_iter", 0)
        # Before "auto" the default transform was the log tail.
        config.setdefault("output_transform", "log-tail")
        config.update(overrides)
        return cls(space["bounds"], names=space.get("names"), journal=path, **config)

    def _replay(self, path: str) -> None:
        contents = read_journal(path)
        # A warning, not a print: stdout may be a machine-read channel (`gaitbo suggest`).
        for w in contents.warnings:
            warnings.warn(f"gaitbo: {w}", RuntimeWarning, stacklevel=3)
        space = contents.header.get("space", {})
        jb = np.asarray(space.get("bounds"), dtype=float)
        if jb.shape != self.bounds.shape or not np.allclose(jb, self.bounds, rtol=0, atol=0):
            raise ValueError(
                f"journal: {path} was recorded with bounds {jb.tolist()}, "
                f"not {self.bounds.tolist()}"
            )
        self.journal = Journal(path)
        jseed = contents.header.get("config", {}).get("seed")
        if jseed is not None:
            self.seed = int(jseed)
            self._core.set_seed(self.seed)
        for t in contents.trials:
            self._trials[t.id] = {
                "x": np.asarray(t.x, dtype=float),
                "source": t.source,
                "status": "pending",
            }
        n_init_used = sum(1 for t in contents.trials if t.source == "init")
        self._core.set_init_used(n_init_used)
        for t in contents.in_tell_order:
            self._record_result(
                t.id, np.asarray(t.x, dtype=float), t.y, t.status == "failed", t.reason, write=False
            )
        last_state = None
        for t in contents.trials:
            if t.state is not None:
                last_state = t.state
        if last_state is not None:
            self._core.set_state(last_state)
        self._pending = [t.id for t in contents.pending]
        self._reoffer = list(self._pending)
        self._next_id = contents.next_id

    # ------------------------------------------------------------------ ask / tell
    def ask(self, n: int | None = None) -> np.ndarray:
        """Next point to evaluate (1-D array of length d), or ``n`` distinct points ((n, d)).

        Pending points of a resumed run are offered first. With ``n > 1`` (or when other
        points are still pending) the batch is chosen by the kriging believer: each chosen
        point is added to the model at its predicted mean before the next one is chosen.
        """
        if n is None:
            return self._ask_batch(1)[0]
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n: need an integer >= 1, got {n!r}")
        return self._ask_batch(int(n))

    def _ask_batch(self, n: int) -> np.ndarray:
        out: list[np.ndarray] = []
        while self._reoffer and len(out) < n:
            tid = self._reoffer.pop(0)
            out.append(self._trials[tid]["x"].copy())
        while len(out) < n:
            t0 = time.perf_counter()
            pending = [self._trials[i]["x"] for i in self._pending]
            pend = np.asarray(pending, dtype=float).reshape(-1, self.dim)
            x, source, info = _parallel.core_ask(self, pend)  # Ctrl-C stays prompt
            x = np.asarray(x, dtype=float)
            step = time.perf_counter() - t0
            tid = self._next_id
            self._next_id += 1
            state = self._core.state()
            self._trials[tid] = {"x": x, "source": source, "status": "pending"}
            self._pending.append(tid)
            if self.journal is not None:
                self.journal.ask(tid, x, source, state=state)
            rec = {"id": tid, "source": source, "ask_time": step}
            rec.update(info)
            self.history.append(rec)
            out.append(x.copy())
        return np.asarray(out)

    def tell(
        self,
        x: Any,
        y: float | None = None,
        *,
        failed: bool = False,
        reason: str | None = None,
        info: Mapping[str, Any] | None = None,
        duration: float | None = None,
    ) -> None:
        """Record the measured value ``y`` of point ``x`` (or a failed trial).

        ``x`` must be a point returned by :meth:`ask` that is still pending, or any point inside
        the bounds (then it counts as user-supplied data). ``y`` NaN/inf or ``failed=True``
        marks a failed trial, handled by the ``on_error`` policy. ``info`` keeps any other
        measured criteria in the journal.
        """
        _parallel.settle(self)  # an ask interrupted by Ctrl-C may still hold the Rust object
        xa = _check_x(x, self.dim, self.bounds)
        if not failed:
            if y is None:
                raise ValueError("y: need a value (or failed=True)")
            try:
                yf = float(y)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"y: need a number, got {y!r}") from exc
            if not math.isfinite(yf):
                failed = True
                reason = reason or f"non-finite value {yf!r}"
                y = None
            else:
                y = yf
        tid = None
        for i in self._pending:
            if np.array_equal(self._trials[i]["x"], xa):
                tid = i
                break
        if tid is None:
            tid = self._next_id
            self._next_id += 1
            self._trials[tid] = {"x": xa, "source": "user", "status": "pending"}
        else:
            self._pending.remove(tid)
            if tid in self._reoffer:
                self._reoffer.remove(tid)
        if self.journal is not None:
            self.journal.tell(
                tid,
                xa,
                None if failed else y,
                status="failed" if failed else "ok",
                reason=reason if failed else None,
                info=dict(info) if info else None,
                duration=duration,
                source=self._trials[tid]["source"],
            )
        self._record_result(tid, xa, y, failed, reason, write=True)

    def _record_result(
        self,
        tid: int,
        x: np.ndarray,
        y: float | None,
        failed: bool,
        reason: str | None,
        write: bool,
    ) -> None:
        trial = self._trials.setdefault(tid, {"x": x, "source": "user"})
        trial.update(status="failed" if failed else "ok", y=y, reason=reason)
        if tid in self._pending:
            self._pending.remove(tid)
        self._n_evaluated += 1
        if not failed:
            assert y is not None
            self._ok_values.append(float(y))
            self._tell_model(x, float(y))
            return
        if self.on_error == "skip":
            return
        if self.on_error == "raise" and write:
            raise ValueError(f"trial {tid} at x={x.tolist()} failed: {reason or 'failed=True'}")
        self._tell_model(x, self.penalty())

    def _tell_model(self, x: np.ndarray, y: float) -> None:
        self._core.tell(x, y)
        self._X.append(x)
        self._y.append(y)

    def penalty(self) -> float:
        """Value told to the model for a failed trial under ``on_error="penalize"``."""
        if not self._ok_values:
            return 1.0
        worst, best = max(self._ok_values), min(self._ok_values)
        spread = worst - best if worst > best else 1.0
        return worst + PENALTY_MARGIN * spread

    # ------------------------------------------------------------------ results
    def recommend(self) -> tuple[np.ndarray, float, float]:
        """``(x, mean, std)``: the evaluated point with the lowest posterior mean.

        Under noise this is the honest choice: the luckiest single observation is biased low,
        the posterior mean averages the noise over nearby evaluations. For a deterministic
        objective (``min_noise_variance <= 1e-10``) it is the best observed point. ``std`` is the
        posterior std of the latent function at ``x`` (user units).
        """
        if self._core.n_obs() == 0:
            raise ValueError("recommend: no observations yet; tell at least one result first")
        x, mean, std = self._core.recommend()
        return np.asarray(x, dtype=float), float(mean), float(std)

    def predict(self, X: Any, return_std: bool = True) -> Any:
        """Posterior mean (and std) of the latent objective at ``X`` ((m, d), user units)."""
        Xa = np.atleast_2d(np.asarray(X, dtype=float))
        if Xa.shape[1] != self.dim:
            raise ValueError(f"X: need shape (m, {self.dim}), got {Xa.shape}")
        mean, std = self._core.predict(Xa)
        return (mean, std) if return_std else mean

    @property
    def model(self) -> Any:
        """A snapshot of the fitted GP, as a :class:`gaitbo.GaussianProcess` in *model units*.

        Model units: inputs scaled to the unit cube (``u = (x - lo) / width``, see
        ``model.input_lo_`` and ``model.input_width_``) and outputs transformed
        (``model.output_transform_``: kind, shift, scale). Its hyperparameters are the MAP
        estimates in those units. For predictions in the user's units use :meth:`predict`.
        ``None`` before the first observation.
        """
        from gaitbo._gp import GaussianProcess

        m = self._core.model()
        if m is None:
            return None
        d = int(m["dim"])
        theta = np.asarray(m["log_hyperparameters"], dtype=float)
        gp = GaussianProcess(
            kernel=m["kernel"],
            lengthscales=np.exp(theta[:d]),
            signal_variance=float(np.exp(theta[d])),
            noise_variance=float(np.exp(theta[d + 1])),
            optimize=False,
        )
        gp.fit(
            np.asarray(m["X_unit"], dtype=float).reshape(-1, d),
            np.asarray(m["y_model"], dtype=float),
        )
        gp.input_lo_ = np.asarray(m["lo"], dtype=float)
        gp.input_width_ = np.asarray(m["width"], dtype=float)
        gp.output_transform_ = {"kind": m["transform"], "shift": m["shift"], "scale": m["scale"]}
        return gp

    @property
    def X(self) -> np.ndarray:
        """Inputs told to the model, (n, d) (prior data not included)."""
        return np.asarray(self._X, dtype=float).reshape(-1, self.dim)

    @property
    def y(self) -> np.ndarray:
        """Values told to the model, (n,) (penalties included for failed trials)."""
        return np.asarray(self._y, dtype=float)

    @property
    def n_evaluated(self) -> int:
        """Finished evaluations of this run (failed ones included)."""
        return self._n_evaluated

    @property
    def pending(self) -> np.ndarray:
        """Points asked but not yet told, (p, d)."""
        return np.asarray([self._trials[i]["x"] for i in self._pending], dtype=float).reshape(
            -1, self.dim
        )

    def trials(self) -> list[dict[str, Any]]:
        """All trials so far (id, x, source, status, y, reason), in id order."""
        return [dict(id=i, **{k: v for k, v in t.items()}) for i, t in sorted(self._trials.items())]


def _call_objective(
    fun: Callable[..., Any], x: np.ndarray
) -> tuple[float | None, dict[str, Any], str | None]:
    """Evaluate; returns (value or None if failed, info, failure reason)."""
    try:
        out = fun(x)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # a failed trial, recorded with its reason
        return None, {}, f"{type(exc).__name__}: {exc}"
    info: dict[str, Any] = {}
    if isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], Mapping):
        out, info = out[0], dict(out[1])
    try:
        value = float(out)
    except (TypeError, ValueError):
        return None, info, f"objective returned {out!r}, not a number"
    if not math.isfinite(value):
        return None, info, f"objective returned non-finite value {value!r}"
    return value, info, None


def minimize(
    fun: Callable[[np.ndarray], Any],
    bounds: Any,
    *,
    n_evals: int = 100,
    n_init: int | None = None,
    acquisition: str = "gp-ucb",
    kappa: float | None = None,
    seed: int | None = None,
    journal: str | os.PathLike[str] | None = None,
    callback: Callable[[OptimizeResult], Any] | None = None,
    progress: bool = False,
    on_error: str = "penalize",
    init: str = "uniform",
    kernel: str = "se_ard",
    refit_every: int = 1,
    refit_growth: float = DEFAULT_REFIT_GROWTH,
    warm_refit_max_iter: int = 0,
    names: Sequence[str] | None = None,
    kappa_scale: float | None = None,
    output_transform: str = "auto",
    direct_evals_per_dim: int = 250,
    lbfgs_starts: int = 5,
    min_noise_variance: float = 1e-6,
    lengthscale_prior: str | Sequence[float] | None = None,
    noise_prior: Sequence[float] | None = None,
    batch_size: int = 1,
    executor: Any = None,
    timeout: float | None = None,
    max_retries: int = 1,
) -> OptimizeResult:
    """Minimize ``fun`` over the box ``bounds`` with Bayesian optimization.

    ``fun(x)`` takes a 1-D array and returns a float, or ``(float, info_dict)`` to keep other
    measured criteria in the journal. An exception or a NaN/inf value is a failed trial
    (policy ``on_error``). With ``journal=PATH``, every evaluation is appended to the file as
    it finishes; calling ``minimize`` again with the same journal continues the run (the
    ``n_evals`` budget counts the evaluations already in it). ``callback(res)`` is called after
    every evaluation with the partial result; returning ``True`` stops the run.

    Returns an :class:`OptimizeResult` (scipy-compatible) with ``x`` (the recommendation: the
    evaluated point of lowest posterior mean), ``fun`` (its posterior mean), ``std``,
    ``x_best_observed``, ``fun_best_observed``, ``x_iters``, ``func_vals``, ``nfev``,
    ``history`` (per step: source, kappa, predicted mean/std at the chosen point, ask time,
    evaluation time), ``model`` and ``optimizer``.

    Parallel evaluation (see docs/scaling.md): ``batch_size=q`` keeps ``q`` evaluations in
    flight on ``executor`` (any ``concurrent.futures.Executor``: a ``ProcessPoolExecutor``, or
    ``distributed.Client(...).get_executor()`` for a Dask cluster; default: one thread per
    evaluation), telling results as they arrive. ``timeout`` (seconds) makes a slower
    evaluation a failed trial; ``max_retries`` is how often an evaluation lost to the
    infrastructure (a killed worker) is submitted again before it is recorded as failed.
    """
    _parallel.check_options(batch_size, executor, timeout, max_retries)
    if not isinstance(n_evals, (int, np.integer)) or n_evals < 1:
        raise ValueError(f"n_evals: need an integer >= 1, got {n_evals!r}")
    b = _check_bounds(bounds)
    if n_init is None:
        n_init = min(b.shape[0] + 1, int(n_evals))
    if isinstance(n_init, (int, np.integer)) and n_init > n_evals:
        raise ValueError(f"n_init: {n_init} initial points exceed n_evals={n_evals}")
    if not callable(fun):
        raise ValueError(f"fun: need a callable, got {fun!r}")
    if journal is not None and os.path.exists(journal) and os.path.getsize(journal) > 0:
        opt = BayesOpt.resume(journal, on_error=on_error)
    else:
        opt = BayesOpt(
            b,
            acquisition=acquisition,
            kappa=kappa,
            n_init=n_init,
            init=init,
            seed=seed,
            journal=journal,
            on_error=on_error,
            kernel=kernel,
            refit_every=refit_every,
            refit_growth=refit_growth,
            warm_refit_max_iter=warm_refit_max_iter,
            names=names,
            kappa_scale=kappa_scale,
            output_transform=output_transform,
            direct_evals_per_dim=direct_evals_per_dim,
            lbfgs_starts=lbfgs_starts,
            min_noise_variance=min_noise_variance,
            lengthscale_prior=lengthscale_prior,
            noise_prior=noise_prior,
        )
    if batch_size > 1 or executor is not None or timeout is not None:
        return _parallel.minimize_parallel(
            opt,
            fun,
            int(n_evals),
            callback=callback,
            progress=progress,
            batch_size=int(batch_size),
            executor=executor,
            timeout=timeout,
            max_retries=int(max_retries),
        )
    bar = _progress_bar(opt, int(n_evals)) if progress else None
    eval_times: dict[int, float] = {}
    stopped = False
    try:
        while opt.n_evaluated < n_evals and not stopped:
            x = opt.ask()
            t0 = time.perf_counter()
            value, info, reason = _call_objective(fun, x)
            dt = time.perf_counter() - t0
            if opt.history:
                opt.history[-1]["eval_time"] = dt
                eval_times[opt.history[-1]["id"]] = dt
            opt.tell(x, value, failed=value is None, reason=reason, info=info, duration=dt)
            if bar is not None:
                best = min(opt._ok_values) if opt._ok_values else float("nan")
                bar.set_postfix(
                    best=f"{best:.4g}", last=f"{value:.4g}" if value is not None else "failed"
                )
                bar.update(1)
            if callback is not None and callback(_result(opt, partial=True)) is True:
                stopped = True
    finally:
        if bar is not None:
            bar.close()
    res = _result(opt, partial=False)
    if stopped:
        res.message = "stopped by callback"
    return res


def _progress_bar(opt: BayesOpt, n_evals: int) -> Any:
    """A tqdm bar over the evaluation budget, starting at what the journal already holds."""
    from tqdm import tqdm

    return tqdm(total=n_evals, initial=min(opt.n_evaluated, n_evals), desc="gaitbo", unit="eval")


def _result(opt: BayesOpt, partial: bool) -> OptimizeResult:
    trials = [t for t in opt.trials() if t["status"] in ("ok", "failed")]
    x_iters = np.asarray([t["x"] for t in trials], dtype=float).reshape(-1, opt.dim)
    func_vals = np.asarray([np.nan if t["y"] is None else t["y"] for t in trials], dtype=float)
    res = OptimizeResult(
        x_iters=x_iters,
        func_vals=func_vals,
        nfev=len(trials),
        n_failed=sum(t["status"] == "failed" for t in trials),
        history=list(opt.history),
        optimizer=opt,
        success=True,
        message="evaluation budget used",
    )
    ok = np.isfinite(func_vals)
    if ok.any():
        i = int(np.nanargmin(np.where(ok, func_vals, np.inf)))
        res.x_best_observed = x_iters[i]
        res.fun_best_observed = float(func_vals[i])
    if opt._core.n_obs() > 0:
        x, mean, std = opt.recommend()
        res.x, res.fun, res.std = x, mean, std
        if not partial:
            res.model = opt.model
    else:
        res.success = False
        res.message = "no successful evaluation"
    return res
