"""One ask/tell interface over gaitbo and the optimization libraries it is compared with.

``make(lib, bounds, seed, n_init, constraints=False)`` returns an :class:`Adapter`:

* ``ask() -> x``: the next point, shape (d,), inside ``bounds``;
* ``tell(x, y, feasible=None, falls=None)``: the value ``y`` (minimized) measured at the point
  just asked, and, with ``constraints=True``, whether the trial was feasible (for a robot: it
  did not fall), or ``falls=(k, m)``: k of the trial's m runs fell (feasible if k = 0);
* ``recommend() -> x``: the point the library would hand its user now.

Every adapter starts from the same ``n_init`` uniform random points (:func:`initial_design`,
seeded by ``seed``), which the library is told as its initial design; from then on it proposes
the points itself, with its defaults. One point is asked and told at a time.

Libraries (``LIBRARIES``):

============  ==================================================================  ==========
name          what runs                                                            recommends
============  ==================================================================  ==========
random        uniform random search                                                best seen
gaitbo        ``gaitbo.BayesOpt(bounds, n_init=0, seed=seed)``: the defaults       lowest
              (the initial points are told)                                        posterior
                                                                                   mean
gaitbo-det    the same, the objective declared deterministic (``noise="none"``,    lowest
              or ``min_noise_variance=1e-14`` where that setting does not exist)   post. mean
optuna-tpe    ``optuna.samplers.TPESampler(seed, n_startup_trials=n_init)``         best seen
optuna-gp     ``optuna.samplers.GPSampler(seed, n_startup_trials=n_init)``          best seen
ax            Ax's ``Client`` with its default generation strategy, the initial    model's
              points attached as trials (``initialization_budget=n_init``)         best arm
egobox        ``egobox.Egor(bounds, seed=seed).suggest(X, Y)``                     best seen
skopt         ``skopt.Optimizer(base_estimator="GP", n_initial_points=n_init)``    best seen
bayes_opt     ``bayes_opt.BayesianOptimization(f=None, ...)``, ``suggest()``       best seen
============  ==================================================================  ==========

With ``constraints=True`` a trial told ``feasible=False`` is an infeasible trial for the
library: Optuna gets a ``constraints_func`` returning 1.0 for it and 0.0 otherwise (Optuna's
convention: > 0 is violated), Ax an outcome constraint ``infeasible <= 0.5`` on a metric that
is 1.0 for it and 0.0 otherwise, random search recommends the best feasible point seen, gaitbo
gets ``BayesOpt.tell(..., falls=(k, m))`` (``(1, 1)`` or ``(0, 1)`` when only ``feasible`` is
known), for whatever its settings do with falls. Its ``y`` is still told as measured. The
libraries in ``CONSTRAINED`` accept the flag; the others raise ``ValueError``.

Only numpy and, for ``gaitbo``, gaitbo itself are imported up front; each peer is imported when
its adapter is made, and a missing one raises :class:`MissingPeer` naming the package and the
``bench`` extra (``pip install "gaitbo[bench]"``).
"""

from __future__ import annotations

import importlib
import logging
import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "CONSTRAINED",
    "LIBRARIES",
    "PACKAGES",
    "Adapter",
    "MissingPeer",
    "initial_design",
    "make",
    "version",
]

LIBRARIES = (
    "random",
    "gaitbo",
    "gaitbo-det",
    "optuna-tpe",
    "optuna-gp",
    "ax",
    "egobox",
    "skopt",
    "bayes_opt",
)
"""Every library :func:`make` knows, in the order the reports list them."""

CONSTRAINED = frozenset({"random", "gaitbo", "optuna-tpe", "optuna-gp", "ax"})
"""Libraries whose adapter accepts ``constraints=True``."""

PACKAGES: dict[str, tuple[str, ...]] = {
    "random": (),
    "gaitbo": (),
    "gaitbo-det": (),
    "optuna-tpe": ("optuna",),
    "optuna-gp": ("optuna", "torch"),
    "ax": ("ax-platform", "botorch", "torch"),
    "egobox": ("egobox",),
    "skopt": ("scikit-optimize",),
    "bayes_opt": ("bayesian-optimization",),
}
"""The PyPI distributions each library needs beyond gaitbo's own dependencies."""

_MODULES = {
    "optuna": "optuna",
    "torch": "torch",
    "ax-platform": "ax",
    "botorch": "botorch",
    "egobox": "egobox",
    "scikit-optimize": "skopt",
    "bayesian-optimization": "bayes_opt",
}


class MissingPeer(ImportError):
    """A peer library is not installed; the message names the package and the extra."""


def _require(lib: str) -> None:
    for dist in PACKAGES[lib]:
        try:
            importlib.import_module(_MODULES[dist])
        except ImportError as exc:
            raise MissingPeer(
                f"library {lib!r} needs the package {dist!r}, which is not installed or does "
                f'not import ({exc}); install the peers with: pip install "gaitbo[bench]"'
            ) from exc


def version(lib: str) -> str:
    """The installed version of the library behind ``lib`` (gaitbo's for ``random``)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _v

    if lib not in PACKAGES:
        raise ValueError(f"lib: unknown library {lib!r}; expected one of {LIBRARIES}")
    dist = PACKAGES[lib][0] if PACKAGES[lib] else "gaitbo"
    try:
        return _v(dist)
    except PackageNotFoundError:
        return "not installed"


def _bounds(bounds: Any) -> np.ndarray:
    b = np.asarray(bounds, dtype=float)
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ValueError(f"bounds: expected shape (d, 2), got {b.shape}")
    if not np.all(np.isfinite(b)) or np.any(b[:, 0] >= b[:, 1]):
        raise ValueError(f"bounds: need finite lower < upper in every row, got {b.tolist()}")
    return b


def initial_design(bounds: Any, seed: int, n_init: int) -> np.ndarray:
    """The ``n_init`` uniform random initial points every adapter of ``seed`` starts from,
    shape (n_init, d)."""
    b = _bounds(bounds)
    rng = np.random.default_rng([int(seed), 4242])
    return rng.uniform(b[:, 0], b[:, 1], size=(int(n_init), b.shape[0]))


class Adapter:
    """Ask/tell over one library (see the module docstring); make one with :func:`make`.

    Attributes: ``lib`` (name), ``bounds`` ((d, 2)), ``seed``, ``n_init``, ``constraints``,
    and the data told so far, ``X`` (list of (d,) arrays), ``y`` (floats), ``feasible``
    (bools; all True without constraints).
    """

    lib = "?"

    def __init__(self, bounds: Any, seed: int, n_init: int, constraints: bool) -> None:
        self.bounds = _bounds(bounds)
        self.dim = self.bounds.shape[0]
        self.seed = int(seed)
        if int(n_init) != n_init or n_init < 1:
            raise ValueError(f"n_init: expected an integer >= 1, got {n_init!r}")
        self.n_init = int(n_init)
        self.constraints = bool(constraints)
        self.X: list[np.ndarray] = []
        self.y: list[float] = []
        self.feasible: list[bool] = []
        self._init = list(initial_design(self.bounds, self.seed, self.n_init))
        self._pending: np.ndarray | None = None

    # -- the interface
    def ask(self) -> np.ndarray:
        """The next point to evaluate, shape (d,)."""
        if self._pending is not None:
            raise ValueError("ask: the point asked before has not been told yet (one at a time)")
        x0 = self._init.pop(0) if self._init else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # peers warn at every fit
            x = np.asarray(self._ask(x0), dtype=float).reshape(-1)
        if x.shape != (self.dim,):
            raise RuntimeError(f"{self.lib}: proposed a point of shape {x.shape}, need {self.dim}")
        x = np.clip(x, self.bounds[:, 0], self.bounds[:, 1])
        self._pending = x
        return x.copy()

    def tell(
        self,
        x: Any,
        y: float,
        feasible: bool | None = None,
        falls: tuple[int, int] | None = None,
    ) -> None:
        """Report ``y`` (to minimize) at the point just asked. With ``constraints=True``
        ``feasible`` or ``falls=(k, m)`` (k of m runs fell; feasible means k = 0) is required;
        without, both are ignored."""
        x = np.asarray(x, dtype=float).reshape(-1)
        if self._pending is None:
            raise ValueError("tell: nothing was asked")
        if x.shape != self._pending.shape or not np.allclose(x, self._pending, rtol=0, atol=1e-9):
            raise ValueError(f"tell: x {x.tolist()} is not the point asked, {self._pending}")
        y = float(y)
        if not math.isfinite(y):
            raise ValueError(f"tell: y must be finite, got {y}")
        if falls is not None:
            try:
                k, m = (int(v) for v in falls)
            except (TypeError, ValueError):
                raise ValueError(f"tell: falls must be (k, m), got {falls!r}") from None
            if not 0 <= k <= m or m < 1:
                raise ValueError(f"tell: falls needs 0 <= k <= m and m >= 1, got {falls!r}")
            if feasible is not None and bool(feasible) != (k == 0):
                raise ValueError(f"tell: feasible={feasible} contradicts falls={falls!r}")
            falls, feasible = (k, m), k == 0
        if self.constraints:
            if feasible is None:
                raise ValueError("tell: feasible or falls must be given with constraints=True")
            ok = bool(feasible)
            falls = falls if falls is not None else (0 if ok else 1, 1)
        else:
            ok, falls = True, None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._tell(self._pending, y, ok, falls)
        self.X.append(self._pending)
        self.y.append(y)
        self.feasible.append(ok)
        self._pending = None

    def recommend(self) -> np.ndarray:
        """The point the library hands its user now, shape (d,)."""
        if not self.y:
            raise ValueError("recommend: nothing was told yet")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x = np.asarray(self._recommend(), dtype=float).reshape(-1)
        return np.clip(x, self.bounds[:, 0], self.bounds[:, 1])

    # -- helpers for the subclasses
    def _best_seen(self, feasible_only: bool = False) -> np.ndarray:
        """The told point of lowest ``y`` (among the feasible ones if asked and any exist)."""
        idx = range(len(self.y))
        if feasible_only and any(self.feasible):
            idx = [i for i in idx if self.feasible[i]]
        return self.X[min(idx, key=lambda i: self.y[i])]

    def _ask(self, x0: np.ndarray | None) -> np.ndarray:
        raise NotImplementedError

    def _tell(self, x: np.ndarray, y: float, feasible: bool, falls: tuple[int, int] | None) -> None:
        raise NotImplementedError

    def _recommend(self) -> np.ndarray:
        raise NotImplementedError


class _Random(Adapter):
    lib = "random"

    def __init__(self, *a: Any) -> None:
        super().__init__(*a)
        self._rng = np.random.default_rng([self.seed, 9001])

    def _ask(self, x0):
        if x0 is not None:
            return x0
        return self._rng.uniform(self.bounds[:, 0], self.bounds[:, 1])

    def _tell(self, x, y, feasible, falls):
        pass

    def _recommend(self):
        return self._best_seen(feasible_only=self.constraints)


class _Gaitbo(Adapter):
    lib = "gaitbo"

    def __init__(self, *a: Any) -> None:
        super().__init__(*a)
        from gaitbo import BayesOpt

        self._opt = BayesOpt(self.bounds, n_init=0, seed=self.seed, **self._settings(BayesOpt))
        self._trial = None

    def _settings(self, cls: Any) -> dict[str, Any]:
        return {}

    def _ask(self, x0):
        if x0 is not None:
            self._trial = None
            return x0
        self._trial = self._opt.ask()
        return np.asarray(self._trial, dtype=float)

    def _tell(self, x, y, feasible, falls):
        if self._trial is not None:
            self._opt.tell(id=self._trial.id, y=y, falls=falls)
        else:
            self._opt.tell(x, y, falls=falls)
        self._trial = None

    def _recommend(self):
        return self._opt.recommend()[0]


class _GaitboDet(_Gaitbo):
    lib = "gaitbo-det"

    def _settings(self, cls: Any) -> dict[str, Any]:
        import inspect

        if "noise" in inspect.signature(cls.__init__).parameters:
            return {"noise": "none"}
        return {"min_noise_variance": 1e-14}


def _quiet_optuna() -> Any:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


class _Optuna(Adapter):
    lib = "optuna-tpe"
    _CONSTRAINT = "infeasible"

    def __init__(self, *a: Any) -> None:
        super().__init__(*a)
        optuna = _quiet_optuna()
        self._names = [f"x{i:02d}" for i in range(self.dim)]
        self._dists = {
            n: optuna.distributions.FloatDistribution(float(lo), float(hi))
            for n, (lo, hi) in zip(self._names, self.bounds)
        }
        cf = self._constraint_values if self.constraints else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # constraints_func is marked experimental
            sampler = self._sampler(optuna, cf)
        self._study = optuna.create_study(direction="minimize", sampler=sampler)
        self._trial = None

    def _sampler(self, optuna: Any, cf: Any) -> Any:
        return optuna.samplers.TPESampler(
            seed=self.seed, n_startup_trials=self.n_init, constraints_func=cf
        )

    @classmethod
    def _constraint_values(cls, trial: Any) -> Sequence[float]:
        return [float(trial.user_attrs[cls._CONSTRAINT])]

    def _ask(self, x0):
        if x0 is not None:
            self._study.enqueue_trial(dict(zip(self._names, map(float, x0))))
        self._trial = self._study.ask(self._dists)
        return np.array([self._trial.params[n] for n in self._names])

    def _tell(self, x, y, feasible, falls):
        if self.constraints:
            self._trial.set_user_attr(self._CONSTRAINT, 0.0 if feasible else 1.0)
        self._study.tell(self._trial, y)
        self._trial = None

    def _recommend(self):
        try:
            best = self._study.best_trial  # among the feasible ones with constraints
        except ValueError:  # no feasible trial yet
            return self._best_seen()
        return np.array([best.params[n] for n in self._names])


class _OptunaGP(_Optuna):
    lib = "optuna-gp"

    def _sampler(self, optuna: Any, cf: Any) -> Any:
        return optuna.samplers.GPSampler(
            seed=self.seed, n_startup_trials=self.n_init, constraints_func=cf
        )


class _Ax(Adapter):
    lib = "ax"

    def __init__(self, *a: Any) -> None:
        super().__init__(*a)
        for name in ("ax", "botorch", "gpytorch", "linear_operator"):
            logging.getLogger(name).setLevel(logging.WARNING)
        from ax.api.client import Client
        from ax.api.configs import RangeParameterConfig

        self._names = [f"x{i:02d}" for i in range(self.dim)]
        self._client = Client(random_seed=self.seed)
        self._client.configure_experiment(
            parameters=[
                RangeParameterConfig(name=n, parameter_type="float", bounds=(float(lo), float(hi)))
                for n, (lo, hi) in zip(self._names, self.bounds)
            ]
        )
        self._client.configure_optimization(
            objective="-objective",
            outcome_constraints=["infeasible <= 0.5"] if self.constraints else None,
        )
        # The default strategy (Sobol, then a GP with LogEI), its initialization being the
        # shared initial points attached as trials.
        self._client.configure_generation_strategy(initialization_budget=self.n_init)
        self._index: int | None = None

    def _ask(self, x0):
        if x0 is not None:
            params = dict(zip(self._names, map(float, x0)))
            self._index = self._client.attach_trial(parameters=params)
            return x0
        ((self._index, params),) = self._client.get_next_trials(max_trials=1).items()
        return np.array([params[n] for n in self._names], dtype=float)

    def _tell(self, x, y, feasible, falls):
        data = {"objective": y}
        if self.constraints:
            data["infeasible"] = 0.0 if feasible else 1.0
        self._client.complete_trial(trial_index=self._index, raw_data=data)
        self._index = None

    def _recommend(self):
        try:
            params = self._client.get_best_parameterization()[0]
        except Exception:  # e.g. no feasible arm yet: the best seen is all a user could take
            return self._best_seen(feasible_only=self.constraints)
        return np.array([params[n] for n in self._names], dtype=float)


class _Egobox(Adapter):
    lib = "egobox"

    def __init__(self, *a: Any) -> None:
        super().__init__(*a)
        import egobox as egx

        self._egor = egx.Egor(self.bounds.tolist(), seed=self.seed)

    def _ask(self, x0):
        if x0 is not None:
            return x0
        X = np.array(self.X)
        Y = np.array(self.y)[:, None]
        return np.asarray(self._egor.suggest(X, Y))[0]

    def _tell(self, x, y, feasible, falls):
        pass  # egobox refits on the whole data at every suggest

    def _recommend(self):
        res = self._egor.best_result(np.array(self.X), np.array(self.y)[:, None])
        return np.asarray(res.x_opt, dtype=float)


class _Skopt(Adapter):
    lib = "skopt"

    def __init__(self, *a: Any) -> None:
        super().__init__(*a)
        from skopt import Optimizer

        self._opt = Optimizer(
            dimensions=[(float(lo), float(hi)) for lo, hi in self.bounds],
            base_estimator="GP",
            n_initial_points=self.n_init,
            random_state=self.seed,
        )
        self._result = None

    def _ask(self, x0):
        return x0 if x0 is not None else np.asarray(self._opt.ask(), dtype=float)

    def _tell(self, x, y, feasible, falls):
        self._result = self._opt.tell([float(v) for v in x], y)

    def _recommend(self):
        return np.asarray(self._result.x, dtype=float)  # the best observed point


class _BayesOpt(Adapter):
    lib = "bayes_opt"

    def __init__(self, *a: Any) -> None:
        super().__init__(*a)
        from bayes_opt import BayesianOptimization

        self._keys = [f"x{i:02d}" for i in range(self.dim)]
        self._opt = BayesianOptimization(
            f=None,
            pbounds={k: (float(lo), float(hi)) for k, (lo, hi) in zip(self._keys, self.bounds)},
            random_state=self.seed,
            verbose=0,
            allow_duplicate_points=True,
        )

    def _ask(self, x0):
        if x0 is not None:
            return x0
        s = self._opt.suggest()
        return np.array([s[k] for k in self._keys], dtype=float)

    def _tell(self, x, y, feasible, falls):
        self._opt.register(params=dict(zip(self._keys, map(float, x))), target=-y)

    def _recommend(self):
        best = self._opt.max["params"]  # the best observed point (it maximizes -y)
        return np.array([best[k] for k in self._keys], dtype=float)


_ADAPTERS: dict[str, type[Adapter]] = {
    "random": _Random,
    "gaitbo": _Gaitbo,
    "gaitbo-det": _GaitboDet,
    "optuna-tpe": _Optuna,
    "optuna-gp": _OptunaGP,
    "ax": _Ax,
    "egobox": _Egobox,
    "skopt": _Skopt,
    "bayes_opt": _BayesOpt,
}


def make(lib: str, bounds: Any, seed: int, n_init: int, constraints: bool = False) -> Adapter:
    """An :class:`Adapter` for library ``lib`` on the box ``bounds`` ((d, 2)), starting from
    ``n_init`` shared uniform random points of ``seed``; ``constraints=True`` makes the
    ``feasible`` flag of every ``tell`` a constraint of the library (``CONSTRAINED`` only).

    Raises ``ValueError`` for an unknown library or one that cannot express constraints, and
    :class:`MissingPeer` if the library's package is not installed."""
    if lib not in _ADAPTERS:
        raise ValueError(f"lib: unknown library {lib!r}; expected one of {LIBRARIES}")
    if constraints and lib not in CONSTRAINED:
        raise ValueError(
            f"constraints: library {lib!r} has no way to be told infeasible trials here; "
            f"the ones that do: {sorted(CONSTRAINED)}"
        )
    _require(lib)
    return _ADAPTERS[lib](bounds, seed, n_init, constraints)
