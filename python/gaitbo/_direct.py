"""DIRECT global optimization on a box (thin wrapper over the Rust core)."""

from __future__ import annotations

import operator
from typing import Any, Callable

import numpy as np

from gaitbo import _core
from gaitbo._result import OptimizeResult

__all__ = ["direct"]


def _as_bounds(bounds: Any) -> list[tuple[float, float]]:
    """``[(lo, hi), ...]`` from a sequence of pairs, an ``(d, 2)`` array or a ``Bounds``."""
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):  # scipy.optimize.Bounds
        lb = np.atleast_1d(np.asarray(bounds.lb, dtype=float))
        ub = np.atleast_1d(np.asarray(bounds.ub, dtype=float))
        arr = np.stack(np.broadcast_arrays(lb, ub), axis=1)
    else:
        try:
            arr = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"invalid `bounds`: expected (lo, hi) pairs, got {bounds!r}") from exc
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
        raise ValueError(
            f"invalid `bounds`: expected a non-empty sequence of (lo, hi) pairs, "
            f"got shape {arr.shape}"
        )
    return [(float(lo), float(hi)) for lo, hi in arr]


def _as_int(name: str, value: Any) -> int:
    if isinstance(value, bool):
        raise ValueError(f"invalid `{name}`: must be an integer, got {value!r}")
    try:
        return operator.index(value)
    except TypeError as exc:
        raise ValueError(f"invalid `{name}`: must be an integer, got {value!r}") from exc


def direct(
    fun: Callable[[np.ndarray], float],
    bounds: Any,
    *,
    max_evals: int | None = None,
    max_iter: int | None = None,
    eps: float = 1e-4,
    locally_biased: bool = False,
    f_min: float | None = None,
    f_min_rtol: float = 1e-4,
    vol_tol: float = 1e-16,
    len_tol: float = 1e-6,
    rule: str = "scipy",
    vectorized: bool = False,
) -> OptimizeResult:
    """Minimize ``fun`` over a box with DIRECT (Jones et al. 1993) or DIRECT-L (Gablonsky &
    Kelley 2001), following the conventions of ``scipy.optimize.direct``.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> float`` with ``x`` a 1-D float64 array inside the box. Exceptions raised
        by ``fun`` propagate unchanged. NaN or infinite values count as failed evaluations
        (never chosen as the result).
    bounds : sequence of (lo, hi), array of shape (d, 2), or ``scipy.optimize.Bounds``
        Finite bounds with ``lo < hi``.
    max_evals : int, optional
        Evaluation budget (scipy's ``maxfun``), default ``1000 * d``. Checked after each
        iteration, so ``nfev`` may exceed it by one iteration.
    max_iter : int, optional
        Iteration budget (scipy's ``maxiter``), default 1000.
    eps : float
        Jones' epsilon (>= 0): the minimal relative improvement a divided rectangle must be
        able to offer. Smaller is more local.
    locally_biased : bool
        ``True`` for DIRECT-L, ``False`` (default) for the original DIRECT.
    f_min, f_min_rtol : float, optional
        Stop once ``(f - f_min) / |f_min| <= f_min_rtol`` (absolute when ``f_min == 0``).
    vol_tol, len_tol : float
        Stop when the rectangle holding the best point has a volume fraction ``<= vol_tol`` or
        a size measure ``<= len_tol`` (scipy's definitions); 0 disables.
    rule : {"scipy", "convex_hull"}
        ``"scipy"`` (default) selects rectangles exactly as ``scipy.optimize.direct`` does;
        ``"convex_hull"`` is the published rule of Jones et al., which reproduces the
        evaluation counts of the DIRECT papers and usually needs fewer evaluations.
    vectorized : bool
        If true, ``fun(X)`` receives all new points of an iteration as an ``(m, d)`` array and
        returns ``m`` values (one Python call per iteration). Results are identical.

    Returns
    -------
    OptimizeResult
        ``x``, ``fun``, ``nfev``, ``nit``, ``status`` (the termination reason),
        ``success`` (a convergence criterion was met) and ``message``.
    """
    res = _core.direct(
        fun,
        _as_bounds(bounds),
        max_evals=None if max_evals is None else _as_int("max_evals", max_evals),
        max_iter=1000 if max_iter is None else _as_int("max_iter", max_iter),
        eps=float(eps),
        locally_biased=bool(locally_biased),
        f_min=None if f_min is None else float(f_min),
        f_min_rtol=float(f_min_rtol),
        vol_tol=float(vol_tol),
        len_tol=float(len_tol),
        rule=str(rule),
        vectorized=bool(vectorized),
    )
    return OptimizeResult(res)
