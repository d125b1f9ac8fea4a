"""L-BFGS-B with a scipy-like interface, backed by ``bo_core::lbfgs`` (Rust)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from gaitbo import _core
from gaitbo._result import OptimizeResult

__all__ = ["lbfgs"]


def _as_bounds(bounds: Any, n: int) -> list[tuple[float, float]] | None:
    """Turn scipy-style bounds (``n`` pairs, ``None`` = unbounded side) into float pairs."""
    if bounds is None:
        return None
    try:
        pairs = list(bounds)
    except TypeError:
        raise ValueError(
            f"bounds must be a sequence of (lo, hi) pairs, got {type(bounds).__name__}"
        ) from None
    if len(pairs) != n:
        raise ValueError(
            f"bounds must have one (lo, hi) pair per entry of x0 ({n}), got {len(pairs)}"
        )
    out = []
    for i, pair in enumerate(pairs):
        try:
            lo, hi = pair
        except (TypeError, ValueError):
            raise ValueError(f"bounds[{i}] = {pair!r} is not a (lo, hi) pair") from None
        try:
            lo = -math.inf if lo is None else float(lo)
            hi = math.inf if hi is None else float(hi)
        except (TypeError, ValueError):
            raise ValueError(f"bounds[{i}] = {pair!r} is not numeric") from None
        if math.isnan(lo) or math.isnan(hi):
            raise ValueError(f"bounds[{i}] = {pair!r} contains NaN")
        if lo > hi:
            raise ValueError(f"bounds[{i}] = {pair!r} has lo > hi")
        out.append((lo, hi))
    return out


def _as_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)


def _as_float(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not v >= 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def lbfgs(
    fun: Callable[..., Any],
    x0: Any,
    *,
    jac: bool = True,
    bounds: Sequence[tuple[float | None, float | None]] | None = None,
    m: int = 10,
    gtol: float = 1e-8,
    ftol: float = 2.2e-9,
    max_iter: int = 1000,
    max_fev: int = 15000,
) -> OptimizeResult:
    """Minimize a smooth function under box bounds by L-BFGS-B.

    The algorithm of Byrd, Lu, Nocedal & Zhu (1995) with the L-BFGS-B 3.0 subspace step and a
    Moré–Thuente line search (strong Wolfe, ``c1 = 1e-4``, ``c2 = 0.9``), as in
    ``scipy.optimize.minimize(method="L-BFGS-B")``. Trial points where ``fun`` returns NaN or
    inf are rejected and the step shrinks.

    Parameters
    ----------
    fun
        ``fun(x) -> (f, grad)`` when ``jac`` is true, ``fun(x) -> f`` otherwise; ``x`` is a
        float64 array of shape ``(n,)`` (a fresh copy each call).
    x0
        Start point, shape ``(n,)``, finite; projected into the bounds first.
    jac
        Whether ``fun`` also returns the gradient. If false, central finite differences with
        step ``eps**(1/3) * max(1, |x_i|)`` are used (one-sided near bounds, never outside).
    bounds
        ``None`` or ``n`` pairs ``(lo, hi)``; ``None`` (or ``±inf``) means unbounded on that side.
    m
        Number of stored correction pairs (>= 1).
    gtol
        Stop when the infinity norm of the projected gradient is ``<= gtol``.
    ftol
        Stop when ``(f_k - f_{k+1}) / max(|f_k|, |f_{k+1}|, 1) <= ftol`` (scipy's ``ftol``).
    max_iter, max_fev
        Iteration limit; limit on gradient evaluations (each costs ``2n + 1`` calls of ``fun``
        when ``jac`` is false).

    Returns
    -------
    OptimizeResult
        ``x``, ``fun``, ``jac`` (gradient at ``x``), ``grad_norm`` (projected, inf-norm),
        ``nit``, ``nfev`` (calls of ``fun``), ``njev`` (gradient evaluations), ``success``,
        ``status`` (0 converged, 1 limit reached, 2 line search failed), ``message``.

    Raises
    ------
    ValueError
        For a bad ``x0`` (not 1-D, empty, non-finite), bad ``bounds`` or bad options; or if
        ``fun`` returns a value of the wrong shape.
    RuntimeError
        If ``fun`` is not finite at the start point.
    Exception
        Whatever ``fun`` raises propagates unchanged.
    """
    try:
        x = np.array(x0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"x0 must be a 1-D array of numbers, got {x0!r}") from None
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"x0 must be a non-empty 1-D array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be finite, got {x}")
    n = x.size
    pairs = _as_bounds(bounds, n)
    m = _as_int("m", m, 1)
    max_iter = _as_int("max_iter", max_iter, 0)
    max_fev = _as_int("max_fev", max_fev, 1)
    gtol = _as_float("gtol", gtol)
    ftol = _as_float("ftol", ftol)

    if jac:

        def wrapped(z: np.ndarray) -> tuple[float, np.ndarray]:
            out = fun(z)
            try:
                f, g = out
            except (TypeError, ValueError):
                raise ValueError(
                    f"with jac=True, fun must return a pair (f, grad), got {type(out).__name__}"
                ) from None
            g = np.ascontiguousarray(g, dtype=np.float64)
            if g.shape != (n,):
                raise ValueError(f"grad returned by fun has shape {g.shape}, expected ({n},)")
            return _scalar(f), g

    else:

        def wrapped(z: np.ndarray) -> float:  # type: ignore[misc]
            return _scalar(fun(z))

    raw = _core.lbfgs_minimize(wrapped, x, bool(jac), pairs, m, gtol, ftol, max_iter, max_fev)
    return OptimizeResult(raw)


def _scalar(f: Any) -> float:
    a = np.asarray(f, dtype=np.float64)
    if a.size != 1:
        raise ValueError(f"fun must return a scalar objective value, got shape {a.shape}")
    return float(a.reshape(()))
