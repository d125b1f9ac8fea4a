"""Evaluations in flight: Ctrl-C-safe Rust calls, and the batch loop over any executor.

Two things live here, both used by :mod:`gaitbo._bayesopt`:

* :func:`core_ask` runs the Rust optimizer's ``ask`` (which releases the GIL and may take
  seconds with thousands of observations) in a helper thread while the main thread waits in
  short, signal-aware slices, so Ctrl-C raises ``KeyboardInterrupt`` at once instead of after
  the Rust call returns. The interrupted computation finishes in the background; its result is
  kept and handed to the next ``ask`` if nothing changed meanwhile, so an interrupted-then-
  continued run makes exactly the same suggestions as an uninterrupted one.
* :func:`minimize_parallel` keeps ``batch_size`` evaluations in flight on any
  :class:`concurrent.futures.Executor` (threads, processes, or a Dask cluster through
  ``distributed.Client.get_executor()``), tells results as they arrive, enforces a per-trial
  ``timeout`` and retries evaluations lost to the infrastructure (a killed worker).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from gaitbo._errors import as_exception

if TYPE_CHECKING:  # pragma: no cover
    from gaitbo._bayesopt import BayesOpt
    from gaitbo._result import OptimizeResult

__all__ = ["core_ask", "settle", "minimize_parallel", "check_options", "DaemonThreadExecutor"]

#: How often (seconds) a waiting main thread wakes up to let Python run signal handlers.
_SLICE = 0.05


# ---------------------------------------------------------------------- interruptible calls
class _BackgroundCall:
    """``fn(*args)`` in a daemon thread; :meth:`wait` returns its result or re-raises."""

    def __init__(self, fn: Callable[..., Any], *args: Any) -> None:
        self._fn, self._args = fn, args
        self._done = threading.Event()
        self._result: Any = None
        self._error: BaseException | None = None
        # Daemon: a process that is exiting after Ctrl-C must not wait for the Rust call.
        # (PyO3 >= 0.24 parks, rather than kills, a thread that comes back during shutdown.)
        self._thread = threading.Thread(target=self._run, name="gaitbo-core", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            self._result = self._fn(*self._args)
        except BaseException as exc:  # re-raised in the waiting thread
            self._error = exc
        finally:
            self._done.set()

    def wait(self) -> Any:
        # Short timed waits: the main thread returns to the interpreter between them, so a
        # SIGINT handler (KeyboardInterrupt) runs within ~_SLICE seconds.
        while not self._done.wait(_SLICE):
            pass
        if self._error is not None:
            raise as_exception(self._error)
        return self._result


def _ask_key(opt: BayesOpt, pending: np.ndarray) -> tuple[int, int, bytes]:
    return (opt._core.n_obs(), pending.shape[0], np.ascontiguousarray(pending).tobytes())


def settle(opt: BayesOpt) -> None:
    """Wait for an ``ask`` interrupted by Ctrl-C to finish (the Rust object is busy until then).

    Its result stays cached for the next :func:`core_ask`, which uses it only if the
    observations and pending points are still the same.
    """
    inflight = getattr(opt, "_inflight_ask", None)
    if inflight is None:
        return
    call, key = inflight
    try:
        result = call.wait()
    except (KeyboardInterrupt, SystemExit):
        raise  # still running: keep it for the next attempt
    except BaseException:
        opt._inflight_ask = None
        _restore_init_counter(opt)
        return
    opt._inflight_ask = ("done", key, result)


def _restore_init_counter(opt: BayesOpt) -> None:
    # An abandoned ask may have consumed an initial-design point: the points handed out are
    # exactly the trials recorded with source "init".
    n_init = sum(1 for t in opt._trials.values() if t.get("source") == "init")
    opt._core.set_init_used(n_init)


def core_ask(opt: BayesOpt, pending: np.ndarray) -> tuple[Any, str, dict[str, Any]]:
    """``opt._core.ask(pending)``, interruptible by Ctrl-C, reusing an interrupted result."""
    inflight = getattr(opt, "_inflight_ask", None)
    if inflight is not None and inflight[0] != "done":
        settle(opt)
        inflight = getattr(opt, "_inflight_ask", None)
    key = _ask_key(opt, pending)
    if inflight is not None:
        opt._inflight_ask = None
        _, old_key, result = inflight
        if old_key == key:
            return result
        if result[1] == "init":
            _restore_init_counter(opt)
    if threading.current_thread() is not threading.main_thread():
        # Signals are delivered to the main thread only: nothing to gain from a helper here.
        try:
            return opt._core.ask(pending)
        except BaseException as exc:
            raise as_exception(exc) from None
    call = _BackgroundCall(opt._core.ask, pending)
    opt._inflight_ask = (call, key)
    try:
        result = call.wait()
    except (KeyboardInterrupt, SystemExit):
        raise  # the Rust call may still run: settle() or the next ask collects it
    except BaseException:
        opt._inflight_ask = None  # it failed (e.g. ValueError): nothing left to collect
        raise
    opt._inflight_ask = None
    return result


# ---------------------------------------------------------------------- executors
class DaemonThreadExecutor(cf.Executor):
    """One daemon thread per call: the default executor of ``minimize(batch_size=q)``.

    Unlike a thread pool, an evaluation that hangs past its ``timeout`` does not block the
    ones after it, and does not keep the process alive at exit.
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        fut: cf.Future = cf.Future()

        def run() -> None:
            if not fut.set_running_or_notify_cancel():
                return
            try:
                fut.set_result(fn(*args, **kwargs))
            except BaseException as exc:
                fut.set_exception(exc)

        threading.Thread(target=run, name="gaitbo-eval", daemon=True).start()
        return fut


def _evaluate(fun: Callable[..., Any], x: np.ndarray, trial: int, attempt: int) -> tuple:
    """Run on the worker: ``(value or None, info, reason, seconds)``.

    Exceptions of the objective become a failure reason *here*, so they need not be picklable
    and cannot be confused with a lost worker. ``trial`` and ``attempt`` make every
    submission unique (Dask caches "pure" tasks by their arguments: a retry must not be
    answered from the failed attempt).
    """
    from gaitbo._bayesopt import _call_objective

    del trial, attempt
    t0 = time.perf_counter()
    value, info, reason = _call_objective(fun, np.asarray(x, dtype=float))
    return value, info, reason, time.perf_counter() - t0


def check_options(batch_size: Any, executor: Any, timeout: Any, max_retries: Any) -> None:
    """Validate the parallel options of ``minimize``; ``ValueError`` names the argument."""
    if (
        not isinstance(batch_size, (int, np.integer))
        or isinstance(batch_size, bool)
        or batch_size < 1
    ):
        raise ValueError(f"batch_size: need an integer >= 1, got {batch_size!r}")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise ValueError(
            f"executor: need a concurrent.futures.Executor (with .submit), got {executor!r}"
        )
    if timeout is not None and not (
        isinstance(timeout, (int, float))
        and not isinstance(timeout, bool)
        and math.isfinite(timeout)
        and timeout > 0
    ):
        raise ValueError(f"timeout: need a finite number of seconds > 0, got {timeout!r}")
    if (
        not isinstance(max_retries, (int, np.integer))
        or isinstance(max_retries, bool)
        or max_retries < 0
    ):
        raise ValueError(f"max_retries: need an integer >= 0, got {max_retries!r}")


class _Flight:
    """One submitted evaluation."""

    __slots__ = ("x", "tid", "attempt", "submitted")

    def __init__(self, x: np.ndarray, tid: int, attempt: int) -> None:
        self.x, self.tid, self.attempt = x, tid, attempt
        self.submitted = time.monotonic()


#: Exception type names that mean "the worker (or its connection) went away": the evaluation
#: may succeed elsewhere. Dask's types are matched by name so that dask stays optional.
_LOST_NAMES = frozenset({"KilledWorker", "CommClosedError", "FutureCancelledError"})


def _is_lost(exc: BaseException) -> bool:
    """True for an evaluation lost to the infrastructure (retry it), False for a setup error."""
    if isinstance(exc, (cf.BrokenExecutor, cf.CancelledError, OSError, EOFError)):
        return True
    return any(t.__name__ in _LOST_NAMES for t in type(exc).__mro__)


def _pending_id(opt: BayesOpt, x: np.ndarray) -> int:
    # The trial ``tell`` will match: the first pending one at exactly this point.
    for tid in opt._pending:
        if np.array_equal(opt._trials[tid]["x"], x):
            return tid
    raise AssertionError("asked point is not pending")  # pragma: no cover


def minimize_parallel(
    opt: BayesOpt,
    fun: Callable[[np.ndarray], Any],
    n_evals: int,
    *,
    callback: Callable[[OptimizeResult], Any] | None,
    progress: bool,
    batch_size: int,
    executor: cf.Executor | None,
    timeout: float | None,
    max_retries: int,
) -> OptimizeResult:
    """The loop of ``minimize`` with ``batch_size`` evaluations in flight on ``executor``.

    Points come from ``opt.ask()`` one at a time, each chosen with the others still in flight
    as pending (kriging believer), so a batch is spread out; pending points of a resumed run
    are evaluated first. A result is told the moment it arrives and a new point is submitted
    in its place. An evaluation that raises or returns NaN/inf is a failed trial (``on_error``);
    one that exceeds ``timeout`` seconds (from submission) is a failed trial with reason
    ``timeout`` (its worker is not stopped: Python cannot kill a thread, and Dask cannot stop a
    running task); one lost to the infrastructure (a killed worker: ``KilledWorker``,
    ``BrokenProcessPool``, ...) is submitted again up to ``max_retries`` times, then recorded as
    failed with the last error. If the executor refuses new work (shut down, broken pool), the
    run stops with ``RuntimeError``; the trials in flight stay pending in the journal and are
    evaluated first when the run is resumed. On Ctrl-C the same holds: nothing finished is lost.
    """
    from gaitbo._bayesopt import _progress_bar, _result

    own = executor is None
    ex: cf.Executor = DaemonThreadExecutor() if own else executor  # type: ignore[assignment]
    bar = _progress_bar(opt, int(n_evals)) if progress else None
    inflight: dict[cf.Future, _Flight] = {}
    stopped = False

    def submit(x: np.ndarray, tid: int, attempt: int) -> None:
        try:
            fut = ex.submit(_evaluate, fun, x, tid, attempt)
        except Exception as exc:
            raise RuntimeError(
                f"executor {ex!r} refused trial {tid} ({type(exc).__name__}: {exc}); "
                f"{len(inflight) + 1} trial(s) stay pending in the journal and are evaluated "
                "first on resume"
            ) from exc
        inflight[fut] = _Flight(x, tid, attempt)

    def record(fl: _Flight, value: Any, info: dict, reason: str | None, dt: float | None):
        for h in reversed(opt.history):
            if h.get("id") == fl.tid:
                h["eval_time"] = dt
                if fl.attempt:
                    h["attempts"] = fl.attempt + 1
                break
        if fl.attempt and info is not None:
            info = dict(info, attempts=fl.attempt + 1)
        opt.tell(fl.x, value, failed=value is None, reason=reason, info=info, duration=dt)
        if bar is not None:
            best = min(opt._ok_values) if opt._ok_values else float("nan")
            last = f"{value:.4g}" if value is not None else "failed"
            bar.set_postfix(best=f"{best:.4g}", last=last)
            bar.update(1)

    try:
        while True:
            while (
                not stopped
                and len(inflight) < batch_size
                and opt.n_evaluated + len(inflight) < n_evals
            ):
                x = opt.ask()
                submit(x, _pending_id(opt, x), 0)
            if not inflight:
                break
            wait_for = None
            if timeout is not None:
                first = min(fl.submitted for fl in inflight.values())
                wait_for = max(0.0, first + timeout - time.monotonic())
            # Short slices keep Ctrl-C prompt even where a wait is not interruptible.
            slice_ = _SLICE * 4 if wait_for is None else min(wait_for, _SLICE * 4)
            done, _ = cf.wait(list(inflight), timeout=slice_, return_when=cf.FIRST_COMPLETED)
            now = time.monotonic()
            finished: list[tuple[_Flight, Any, dict, str | None, float | None]] = []
            for fut in done:
                fl = inflight.pop(fut)
                try:
                    value, info, reason, dt = fut.result()
                except Exception as exc:  # the objective's own errors never get here
                    if not _is_lost(exc):
                        raise RuntimeError(
                            f"trial {fl.tid} could not be run by {ex!r}: "
                            f"{type(exc).__name__}: {exc} (with a ProcessPoolExecutor the "
                            "objective must be picklable, e.g. a module-level function); "
                            "the trials in flight stay pending in the journal"
                        ) from exc
                    why = f"{type(exc).__name__}: {exc}"
                    if fl.attempt < max_retries:
                        submit(fl.x, fl.tid, fl.attempt + 1)
                        continue
                    reason = f"evaluation lost {fl.attempt + 1} time(s); last error {why}"
                    finished.append((fl, None, {}, reason, None))
                    continue
                finished.append((fl, value, info, reason, dt))
            if timeout is not None:
                for fut, fl in list(inflight.items()):
                    if now - fl.submitted >= timeout:
                        fut.cancel()
                        del inflight[fut]
                        reason = f"timeout: no result after {timeout:g} s"
                        finished.append((fl, None, {}, reason, now - fl.submitted))
            for fl, value, info, reason, dt in finished:
                record(fl, value, info, reason, dt)
                if (
                    callback is not None
                    and not stopped
                    and callback(_result(opt, partial=True)) is True
                ):
                    stopped = True
    finally:
        for fut in inflight:
            fut.cancel()  # best effort: they stay pending in the journal
        if bar is not None:
            bar.close()
    res = _result(opt, partial=False)
    if stopped:
        res.message = "stopped by callback"
    return res
