"""Gaussian-process regression with a scikit-learn style interface (Rust core).

The model is ``y = m + f(x) + eps`` with ``f ~ GP(0, k)``, ``eps ~ N(0, noise_variance)`` and
``k`` the SE-ARD kernel ``s_f^2 exp(-0.5 sum_i (a_i - b_i)^2 / l_i^2)`` (or Matern-5/2 or
Matern-3/2 ARD: every kernel the engine registers, :func:`gaitbo.kernel_names`).
Hyperparameters are optimized in log space as ``theta = [log l_1..l_d, log s_f^2, log s_w^2]``.

Unlike the Bayesian optimizer, this class works in the user's units: it neither scales inputs
nor standardizes outputs. With ``optimize=False`` it therefore reproduces
``sklearn.gaussian_process.GaussianProcessRegressor`` with kernel
``ConstantKernel(s_f^2) * RBF(l) + WhiteKernel(s_w^2)``, ``optimizer=None``, ``alpha=0`` exactly;
note that scikit-learn's ``predict(return_std=True)`` includes the white noise, which is
``predict(X, return_std=True, include_noise=True)`` here (the default here is the latent ``f``).

The default priors and bounds (see :func:`default_prior`, :func:`default_bounds`) are chosen
for inputs in the unit cube and standardized outputs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from gaitbo import _core

__all__ = ["GaussianProcess", "default_bounds", "default_prior", "kernel_names"]

_PRIOR_KEYS = ("lengthscale", "signal_variance", "noise_variance")


def default_prior() -> dict[str, tuple[float, float]]:
    """The default MAP prior: for each of ``lengthscale``, ``signal_variance`` and
    ``noise_variance`` a pair ``(median, log_std)`` of a log-normal prior (a Gaussian on the log
    with mean ``log(median)`` and standard deviation ``log_std``)."""
    p = _core.gp_default_prior()
    return {k: (float(np.exp(p[2 * i])), float(p[2 * i + 1])) for i, k in enumerate(_PRIOR_KEYS)}


def default_bounds() -> dict[str, tuple[float, float]]:
    """The default hyperparameter box bounds ``(lower, upper)`` in natural units."""
    b = _core.gp_default_bounds()
    return {k: (float(lo), float(hi)) for k, (lo, hi) in zip(_PRIOR_KEYS, b)}


def kernel_names() -> tuple[str, ...]:
    """Every kernel the engine registers, in registration order: what ``kernel=`` accepts in
    :class:`GaussianProcess`, :class:`gaitbo.BayesOpt` and :func:`gaitbo.minimize`."""
    return tuple(_core.kernel_names())


def _prior_vector(prior: Any) -> list[float] | None:
    if prior is None:
        return None
    if isinstance(prior, str):
        if prior != "default":
            raise ValueError(f"prior must be 'default', None or a dict, got {prior!r}")
        return list(_core.gp_default_prior())
    if not isinstance(prior, Mapping):
        raise ValueError(f"prior must be 'default', None or a dict, got {type(prior).__name__}")
    unknown = set(prior) - set(_PRIOR_KEYS)
    if unknown:
        raise ValueError(f"prior has unknown keys {sorted(unknown)}; expected {_PRIOR_KEYS}")
    merged = {**default_prior(), **prior}
    out: list[float] = []
    for k in _PRIOR_KEYS:
        try:
            median, log_std = (float(v) for v in merged[k])
        except (TypeError, ValueError) as e:
            raise ValueError(
                f"prior[{k!r}] must be a pair (median, log_std), got {merged[k]!r}"
            ) from e
        if not (median > 0 and np.isfinite(median)):
            raise ValueError(f"prior[{k!r}] median must be finite and > 0, got {median}")
        out += [float(np.log(median)), log_std]
    return out


def _bounds_vector(name: str, b: Any, default: tuple[float, float]) -> tuple[float, float]:
    if b is None:
        return default
    try:
        lo, hi = (float(v) for v in b)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name} must be a pair (lower, upper), got {b!r}") from e
    if not (0 < lo <= hi < np.inf):
        raise ValueError(f"{name} must satisfy 0 < lower <= upper < inf, got ({lo}, {hi})")
    return lo, hi


def _as_2d(name: str, X: Any) -> np.ndarray:
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array of shape (n, d), got shape {X.shape}")
    if X.shape[0] == 0 or X.shape[1] == 0:
        raise ValueError(f"{name} must have at least one row and one column, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        r, c = np.argwhere(~np.isfinite(X))[0]
        raise ValueError(f"{name} has a non-finite value {X[r, c]} at row {r}, column {c}")
    return np.ascontiguousarray(X)


def _as_1d(name: str, y: Any, n: int | None = None) -> np.ndarray:
    y = np.asarray(y, dtype=np.float64)
    if y.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array, got shape {y.shape}")
    if n is not None and y.shape[0] != n:
        raise ValueError(f"{name} has {y.shape[0]} values but X has {n} rows")
    if not np.all(np.isfinite(y)):
        i = int(np.argwhere(~np.isfinite(y))[0, 0])
        raise ValueError(f"{name} has a non-finite value {y[i]} at index {i}")
    return np.ascontiguousarray(y)


class GaussianProcess:
    """Exact GP regression with an ARD kernel (SE, Matern-5/2, Matern-3/2) and MAP
    hyperparameters.

    Parameters
    ----------
    kernel : {"se_ard", "matern52", "matern32"}
        Covariance profile: one of :func:`gaitbo.kernel_names` (default ``"se_ard"``).
    lengthscales : array of shape (d,) or None
        Length-scales (input units); the fixed values if ``optimize=False``, otherwise the first
        optimizer start. ``None`` means all ones.
    signal_variance, noise_variance : float
        ``s_f^2`` and ``s_w^2`` (output units squared), fixed or first start as above.
    mean : "zero", "constant" or float
        Prior mean: zero (the paper's choice), a constant estimated by generalized least
        squares (the likelihood maximizer, profiled out during fitting), or the given constant.
    optimize : bool
        Fit the hyperparameters in :meth:`fit` (MAP with ``prior``, maximum likelihood if
        ``prior=None``), or use the given values as they are.
    prior : "default", None or dict
        ``"default"`` (see :func:`default_prior`), ``None`` for maximum likelihood, or a dict
        mapping any of ``lengthscale``, ``signal_variance``, ``noise_variance`` to
        ``(median, log_std)`` (missing keys keep their defaults).
    restarts : int
        Total number of L-BFGS-B starts (the first from the initial or warm values, the others
        drawn from the prior, or log-uniformly within the bounds for maximum likelihood).
    seed : int
        Seed of the random starts (results are deterministic).
    lengthscale_bounds, signal_variance_bounds, noise_variance_bounds : pair or None
        Box bounds ``(lower, upper)`` in natural units; ``None`` for :func:`default_bounds`.
    warm_start : bool
        If True, a repeated :meth:`fit` starts from the previously fitted hyperparameters.
    """

    def __init__(
        self,
        kernel: str = "se_ard",
        lengthscales: Any = None,
        signal_variance: float = 1.0,
        noise_variance: float = 1e-2,
        mean: str | float = "zero",
        optimize: bool = True,
        prior: Any = "default",
        restarts: int = 5,
        seed: int = 0,
        lengthscale_bounds: Any = None,
        signal_variance_bounds: Any = None,
        noise_variance_bounds: Any = None,
        warm_start: bool = False,
    ) -> None:
        self.kernel = kernel
        self.lengthscales = lengthscales
        self.signal_variance = signal_variance
        self.noise_variance = noise_variance
        self.mean = mean
        self.optimize = optimize
        self.prior = prior
        self.restarts = restarts
        self.seed = seed
        self.lengthscale_bounds = lengthscale_bounds
        self.signal_variance_bounds = signal_variance_bounds
        self.noise_variance_bounds = noise_variance_bounds
        self.warm_start = warm_start
        self._model: Any = None
        self.fit_report_: dict[str, Any] | None = None

    # -- validation --------------------------------------------------------------------------
    def _mean_args(self) -> tuple[str, float]:
        m = self.mean
        if isinstance(m, str):
            if m not in ("zero", "constant"):
                raise ValueError(f"mean must be 'zero', 'constant' or a float, got {m!r}")
            return m, 0.0
        if isinstance(m, bool) or not isinstance(m, (int, float, np.floating, np.integer)):
            raise ValueError(f"mean must be 'zero', 'constant' or a float, got {m!r}")
        if not np.isfinite(m):
            raise ValueError(f"mean must be finite, got {m}")
        return "fixed", float(m)

    def _initial_lengthscales(self, d: int) -> np.ndarray:
        if (
            self.warm_start
            and self._model is not None
            and self._model.dim == d
            and self._model.kernel == self.kernel
        ):
            return np.asarray(self._model.lengthscales)
        if self.lengthscales is None:
            return np.ones(d)
        ls = np.atleast_1d(np.asarray(self.lengthscales, dtype=np.float64))
        if ls.ndim != 1 or ls.shape[0] != d:
            raise ValueError(f"lengthscales must have shape ({d},) to match X, got {ls.shape}")
        if not np.all(np.isfinite(ls) & (ls > 0)):
            raise ValueError(f"lengthscales must be finite and > 0, got {ls}")
        return np.ascontiguousarray(ls)

    def _bounds(self) -> list[tuple[float, float]]:
        db = default_bounds()
        return [
            _bounds_vector("lengthscale_bounds", self.lengthscale_bounds, db["lengthscale"]),
            _bounds_vector(
                "signal_variance_bounds", self.signal_variance_bounds, db["signal_variance"]
            ),
            _bounds_vector(
                "noise_variance_bounds", self.noise_variance_bounds, db["noise_variance"]
            ),
        ]

    def _fitted(self) -> Any:
        if self._model is None:
            raise RuntimeError("this GaussianProcess is not fitted yet; call fit(X, y) first")
        return self._model

    # -- fitting -----------------------------------------------------------------------------
    def fit(self, X: Any, y: Any) -> GaussianProcess:
        """Condition on ``X`` (n, d) and ``y`` (n,), fitting the hyperparameters if
        ``optimize``. Releases the GIL during the numerics. Returns ``self``."""
        X = _as_2d("X", X)
        y = _as_1d("y", y, X.shape[0])
        if self.kernel not in kernel_names():
            raise ValueError(f"kernel must be one of {kernel_names()}, got {self.kernel!r}")
        mean_kind, mean_value = self._mean_args()
        prior = _prior_vector(self.prior)
        bounds = self._bounds()
        ls = self._initial_lengthscales(X.shape[1])
        sf2, sw2 = float(self.signal_variance), float(self.noise_variance)
        if self.warm_start and self._model is not None and self._model.dim == X.shape[1]:
            sf2, sw2 = self._model.signal_variance, self._model.noise_variance
        for name, v in (("signal_variance", sf2), ("noise_variance", sw2)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        if isinstance(self.restarts, bool) or not isinstance(self.restarts, (int, np.integer)):
            raise ValueError(f"restarts must be an int >= 1, got {self.restarts!r}")
        if self.restarts < 1:
            raise ValueError(f"restarts must be an int >= 1, got {self.restarts}")
        if self.optimize:
            # Start inside the box (the optimizer clamps too; this keeps the first
            # factorization well posed for extreme initial values).
            ls = np.clip(ls, *bounds[0])
            sf2 = float(np.clip(sf2, *bounds[1]))
            sw2 = float(np.clip(sw2, *bounds[2]))
        model = _core.GpModel(X, y, self.kernel, ls, sf2, sw2, mean_kind, mean_value)
        if self.optimize:
            # Ctrl-C stops a long fit within one L-BFGS-B iteration (KeyboardInterrupt); this
            # GP then keeps its previous model.
            self.fit_report_ = model.optimize(prior, bounds, int(self.restarts), int(self.seed))
        else:
            model.set_prior(prior)
            self.fit_report_ = None
        self._model = model
        return self

    def add_observation(self, x: Any, y: float) -> GaussianProcess:
        """Add one observation ``x`` (d,), ``y`` with the hyperparameters kept fixed: an O(n^2)
        extension of the Cholesky factor, no refit. Returns ``self``."""
        model = self._fitted()
        x = np.asarray(x, dtype=np.float64).ravel()
        if x.shape[0] != model.dim:
            raise ValueError(f"x must have {model.dim} values, got {x.shape[0]}")
        model.add_observation(np.ascontiguousarray(x), float(y))
        return self

    # -- prediction --------------------------------------------------------------------------
    def predict(
        self, X: Any, return_std: bool = False, include_noise: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Predictive mean at ``X`` (m, d), and with ``return_std`` the standard deviation of
        the latent ``f`` (of a noisy observation if ``include_noise``)."""
        model = self._fitted()
        X = _as_2d("X", X)
        if X.shape[1] != model.dim:
            raise ValueError(f"X has {X.shape[1]} columns but the GP was fitted with {model.dim}")
        mu, var = model.predict(X, bool(include_noise))
        if return_std:
            return mu, np.sqrt(var)
        return mu

    def predict_with_gradients(self, x: Any) -> tuple[float, float, np.ndarray, np.ndarray]:
        """``(mean, variance, dmean/dx, dvariance/dx)`` of the latent ``f`` at one point ``x``."""
        model = self._fitted()
        x = np.ascontiguousarray(np.asarray(x, dtype=np.float64).ravel())
        return model.predict_with_gradients(x)

    # -- inspection --------------------------------------------------------------------------
    def log_marginal_likelihood(self) -> float:
        """Log marginal likelihood ``log p(y | X, theta)`` (nats) at the current hyperparameters."""
        return float(self._fitted().log_marginal_likelihood())

    def log_posterior(self) -> float:
        """Log marginal likelihood plus the log prior density of ``theta`` (nats); equal to the
        log marginal likelihood when ``prior=None``. The quantity MAP fitting maximizes."""
        return float(self._fitted().log_posterior())

    def log_marginal_likelihood_gradient(self) -> np.ndarray:
        """Gradient of the log marginal likelihood w.r.t. ``theta`` (shape (d + 2,))."""
        return np.asarray(self._fitted().log_marginal_likelihood_gradient())

    @property
    def hyperparameters(self) -> dict[str, Any]:
        """``{"lengthscales": ndarray (d,), "signal_variance": float, "noise_variance": float}``."""
        m = self._fitted()
        return {
            "lengthscales": np.asarray(m.lengthscales),
            "signal_variance": float(m.signal_variance),
            "noise_variance": float(m.noise_variance),
        }

    @property
    def log_hyperparameters_(self) -> np.ndarray:
        """``theta = [log l_1..l_d, log s_f^2, log s_w^2]``."""
        return np.asarray(self._fitted().log_hyperparameters)

    @property
    def mean_value_(self) -> float:
        """Constant prior mean in use (0, the given constant, or the GLS estimate)."""
        return float(self._fitted().mean_value)

    @property
    def jitter_(self) -> float:
        """Extra diagonal added to K beyond the noise variance (0 unless it was needed)."""
        return float(self._fitted().jitter)

    @property
    def X_train_(self) -> np.ndarray:
        """Training inputs (n, d) (a copy)."""
        return np.asarray(self._fitted().x_train)

    @property
    def y_train_(self) -> np.ndarray:
        """Training targets (n,) (a copy)."""
        return np.asarray(self._fitted().y_train)

    def __repr__(self) -> str:
        return (
            f"GaussianProcess(kernel={self.kernel!r}, mean={self.mean!r}, "
            f"optimize={self.optimize}, prior={self.prior!r}, restarts={self.restarts}, "
            f"seed={self.seed})"
        )
