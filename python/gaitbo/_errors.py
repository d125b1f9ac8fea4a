"""Rust panics as Python ``RuntimeError``s.

PyO3 turns a panic in the Rust core into ``pyo3_runtime.PanicException``, a ``BaseException``
that ``except Exception`` does not catch and whose type says nothing to a user. The package
reaches the extension only through :data:`core`, a guarded view of ``gaitbo._core``: every
call (and every method of the Rust objects it creates) goes through :func:`call`, which
re-raises such a panic as ``RuntimeError("internal error in gaitbo's Rust core (panic):
...")`` with the panic as its cause. No panic has been observed; this is the last line of
defence behind the typed errors (``ValueError`` for bad input, ``RuntimeError`` for
numerical failure).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from gaitbo import _core


def as_exception(exc: BaseException) -> BaseException:
    """``exc`` itself, or a ``RuntimeError`` naming it if it is a Rust panic."""
    if type(exc).__name__ == "PanicException":
        err = RuntimeError(f"internal error in gaitbo's Rust core (panic): {exc}")
        err.__cause__ = exc
        return err
    return exc


def call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` with a Rust panic re-raised as ``RuntimeError``."""
    try:
        out = fn(*args, **kwargs)
    except BaseException as exc:
        err = as_exception(exc)
        if err is exc:
            raise
        raise err from exc
    # A Rust object made by the core (an optimizer, a GP model, ...) is guarded in turn.
    return Guarded(out) if type(out).__module__ == _core.__name__ else out


class Guarded:
    """A Rust module or object whose calls go through :func:`call`; attributes pass through."""

    __slots__ = ("_target",)

    def __init__(self, target: Any) -> None:
        self._target = target

    def __getattr__(self, name: str) -> Any:
        # Only reached for names the proxy lacks; never look up `_target` through itself
        # (unpickling and copy probe attributes before `__init__` has run).
        if name == "_target":
            raise AttributeError(name)
        attr = getattr(self._target, name)
        if not callable(attr):
            return attr  # data, `__version__` included
        if name.startswith("__") and name.endswith("__"):
            raise AttributeError(name)  # protocol methods stay the proxy's own
        return functools.partial(call, attr)

    def __repr__(self) -> str:
        return repr(self._target)


core = Guarded(_core)
"""``gaitbo._core`` with Rust panics as ``RuntimeError``: what the package imports."""
