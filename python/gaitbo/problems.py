"""Benchmark problems with known optima.

`StochasticLQR` is the stochastic linear-quadratic regulator of Calandra et al. (2014),
Section 3.1: ``x[t+1] = A x[t] + B u[t] + w[t]`` with ``w[t] ~ N(0, W)``, ``x[0] ~ N(0, I)``,
the linear policy ``u[t] = L x[t]`` and the cost
``J = x[N]' Q x[N] + sum_{t<N} (x[t]' Q x[t] + u[t]' R u[t])``. The parameters are
``theta = L.ravel()`` (row-major, ``L`` is m x n) and the objective is the paper's eq. 10,
``f(theta) = log(J / N)`` of one noisy rollout. The numerics live in Rust (`bo_core::lqr`).

Unstable gains (spectral radius of ``A + B L`` above 1; about three quarters of the default
box) are not capped: rollouts are computed on a rescaled state, so ``f`` is the exact
``log(J / N)``, finite for every finite gain, and grows like ``2 N log(rho)``: a more unstable
gain is worse. Over the default box ``f`` ranges from about -3.6 (stable gains: -3.6 to 4)
to about 2,200-2,450 (median about 600).
"""

from __future__ import annotations

import operator
from typing import Any

import numpy as np

from gaitbo import _core

__all__ = ["StochasticLQR"]

_U64_MAX = 2**64 - 1


def _matrix(name: str, value: Any) -> np.ndarray | None:
    """`value` as a 2-D float64 array, or None; ValueError naming `name` otherwise."""
    if value is None:
        return None
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"invalid `{name}`: not convertible to a float array ({exc})") from None
    if arr.ndim != 2:
        raise ValueError(f"invalid `{name}`: must be a 2-D array, got shape {arr.shape}")
    return arr


def _seed(name: str, value: Any) -> int:
    try:
        seed = operator.index(value)
    except TypeError:
        raise ValueError(f"invalid `{name}`: must be an integer, got {value!r}") from None
    if not 0 <= seed <= _U64_MAX:
        raise ValueError(f"invalid `{name}`: must be in [0, 2**64), got {seed}")
    return seed


class StochasticLQR:
    """The stochastic LQR benchmark (Calandra et al. 2014, Section 3.1, eq. 10).

    Parameters
    ----------
    A, B : array_like, shape (n, n) and (n, m), optional
        Dynamics. Defaults: ``A = [[0.9, 0.3], [-0.2, 0.95]]``,
        ``B = [[0.5, 0, 0.2, -0.1], [0, 0.4, 0.1, 0.3]]`` (2 states, 4 controls).
    Q, R, W : array_like, optional
        State cost (n, n) symmetric PSD and not zero, control cost (m, m) symmetric PD,
        process-noise covariance (n, n) symmetric PSD. Defaults ``I_n``, ``0.1 I_m``,
        ``0.01 I_n`` for the dimensions of ``A`` and ``B``.
    horizon : int, default 1000
        Number of controlled steps ``N >= 1``.
    bounds : array_like, shape (m*n, 2), optional
        The box for ``theta``; default ``[-2, 2]`` for each gain.
    seed : int, default 0
        Start of the seed sequence used by ``__call__``: the k-th call (k = 0, 1, ...) returns
        ``evaluate(theta, seed + k)``.

    Raises
    ------
    ValueError
        Naming the argument, for wrong shapes, non-finite entries, asymmetric or indefinite
        ``Q``/``R``/``W``, ``horizon < 1`` or an invalid box.
    """

    def __init__(
        self,
        A: Any = None,
        B: Any = None,
        Q: Any = None,
        R: Any = None,
        W: Any = None,
        horizon: int = 1000,
        bounds: Any = None,
        *,
        seed: int = 0,
    ) -> None:
        try:
            horizon = operator.index(horizon)
        except TypeError:
            raise ValueError(f"invalid `horizon`: must be an integer, got {horizon!r}") from None
        if horizon < 1:
            raise ValueError(f"invalid `horizon`: must be at least 1, got {horizon}")
        self._core = _core.StochasticLqr(
            _matrix("A", A),
            _matrix("B", B),
            _matrix("Q", Q),
            _matrix("R", R),
            _matrix("W", W),
            horizon,
            _matrix("bounds", bounds),
        )
        self._seed = _seed("seed", seed)
        self._calls = 0

    # -- parameters ------------------------------------------------------------------------

    def _theta(self, theta: Any, name: str = "theta") -> np.ndarray:
        """`theta` as a contiguous 1-D float64 array of length d (an (m, n) gain is raveled)."""
        try:
            arr = np.asarray(theta, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"invalid `{name}`: not convertible to floats ({exc})") from None
        m, n = self.control_dim, self.state_dim
        if arr.ndim == 2 and arr.shape == (m, n):
            arr = arr.ravel()
        if arr.ndim != 1:
            raise ValueError(
                f"invalid `{name}`: must have shape ({self.dim},) or ({m}, {n}), got {arr.shape}"
            )
        return np.ascontiguousarray(arr)

    # -- objective ---------------------------------------------------------------------------

    def evaluate(self, theta: Any, seed: int = 0) -> float:
        """One noisy rollout, ``log(J / N)``; deterministic for a given ``seed``."""
        return self._core.evaluate(self._theta(theta), _seed("seed", seed))

    def __call__(self, theta: Any) -> float:
        """A fresh noisy rollout: the k-th call is ``evaluate(theta, seed + k)``."""
        value = self.evaluate(theta, (self._seed + self._calls) & _U64_MAX)
        self._calls += 1
        return value

    @property
    def calls(self) -> int:
        """Number of ``__call__`` evaluations so far."""
        return self._calls

    def evaluate_many(self, thetas: Any, seeds: Any = None) -> np.ndarray:
        """Rollouts for each row of ``thetas`` (k, d) with ``seeds[i]`` (default ``0..k-1``).

        Runs in parallel in Rust with the GIL released; each value depends only on its row and
        seed, so the result does not depend on the number of threads.
        """
        try:
            arr = np.asarray(thetas, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"invalid `thetas`: not convertible to floats ({exc})") from None
        if arr.ndim != 2:
            raise ValueError(f"invalid `thetas`: must be a 2-D array (k, d), got {arr.shape}")
        if seeds is None:
            seed_arr = np.arange(arr.shape[0], dtype=np.uint64)
        else:
            raw = np.asarray(seeds)
            if raw.ndim != 1 or not np.issubdtype(raw.dtype, np.integer):
                raise ValueError(
                    f"invalid `seeds`: must be a 1-D integer array, got {raw.dtype} {raw.shape}"
                )
            if raw.size and raw.min() < 0:
                raise ValueError(f"invalid `seeds`: must be non-negative, got {raw.min()}")
            seed_arr = raw.astype(np.uint64)
        return self._core.evaluate_many(arr, seed_arr)

    def expected_cost(self, theta: Any) -> float:
        """Exact ``E[J]`` by the state-covariance recursion.

        Saturates at the largest float for strongly unstable gains; use
        ``expected_log_cost`` there.
        """
        return self._core.expected_cost(self._theta(theta))

    def log_expected_cost(self, theta: Any) -> float:
        """Exact ``log E[J]`` (finite for every finite gain)."""
        return self._core.log_expected_cost(self._theta(theta))

    def expected_log_cost(self, theta: Any) -> float:
        """Exact ``log(E[J] / N)``: the noise-free objective that regret is measured in.

        The mean of ``evaluate`` over seeds, ``E[log(J / N)]``, is slightly lower (Jensen).
        """
        return self._core.expected_log_cost(self._theta(theta))

    def spectral_radius(self, theta: Any) -> float:
        """Spectral radius of the closed loop ``A + B L`` (stable iff below 1)."""
        return self._core.spectral_radius(self._theta(theta))

    # -- the optimum -------------------------------------------------------------------------

    def optimal_gain(self) -> np.ndarray:
        """The stationary optimal gain ``L* = -(R + B'PB)^-1 B'PA``, shape (m, n), ``u = L x``.

        From the stabilizing DARE solution (structure-preserving doubling, in Rust). Raises
        ValueError naming ``A`` if the DARE has no stabilizing solution.
        """
        return self._core.optimal_gain()

    def optimal_theta(self) -> np.ndarray:
        """``optimal_gain().ravel()``, shape (d,)."""
        return self._core.optimal_theta()

    def riccati_solution(self) -> np.ndarray:
        """The stabilizing DARE solution ``P``, shape (n, n)."""
        return self._core.riccati_solution()

    @property
    def f_opt(self) -> float:
        """``expected_log_cost(optimal_theta())``."""
        return self.expected_log_cost(self.optimal_theta())

    # -- description -------------------------------------------------------------------------

    @property
    def bounds(self) -> np.ndarray:
        """The box, shape (d, 2): column 0 lower, column 1 upper bounds."""
        return self._core.bounds

    @property
    def dim(self) -> int:
        """Number of parameters ``d = m * n``."""
        return self._core.dim

    @property
    def state_dim(self) -> int:
        """State dimension ``n``."""
        return self._core.state_dim

    @property
    def control_dim(self) -> int:
        """Control dimension ``m``."""
        return self._core.control_dim

    @property
    def horizon(self) -> int:
        """Horizon ``N``."""
        return self._core.horizon

    @property
    def A(self) -> np.ndarray:  # noqa: N802 - the paper's notation
        return self._core.A

    @property
    def B(self) -> np.ndarray:  # noqa: N802
        return self._core.B

    @property
    def Q(self) -> np.ndarray:  # noqa: N802
        return self._core.Q

    @property
    def R(self) -> np.ndarray:  # noqa: N802
        return self._core.R

    @property
    def W(self) -> np.ndarray:  # noqa: N802
        return self._core.W

    def __repr__(self) -> str:
        return (
            f"StochasticLQR(n={self.state_dim}, m={self.control_dim}, "
            f"horizon={self.horizon}, dim={self.dim})"
        )
