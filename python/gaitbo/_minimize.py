"""``minimize``: the one evaluation loop, serial or with evaluations in flight on an executor.

Points come from :meth:`BayesOpt.ask` one at a time, each chosen with the others still in
flight held as pending (kriging believer); a result is told the moment it arrives and a new
trial submitted in its place. The serial case is the same loop on an inline executor (the
evaluation runs in the calling thread), so every feature (journal, failure policy, timeout,
retries, stop rules, progress, callbacks) is the same code whichever way it runs.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from gaitbo._bayesopt import (
    BayesOpt,
    Config,
    as_value,
    check_bounds,
    make_config,
    with_settings_signature,
)
from gaitbo._result import OptimizeResult

__all__ = ["minimize", "DaemonThreadExecutor", "InlineExecutor", "Outcome"]

#: How often (seconds) the loop wakes up while waiting, so Ctrl-C stays prompt.
_SLICE = 0.2


class InlineExecutor(cf.Executor):
    """Runs each submitted call at once, in the calling thread: the serial ``minimize``."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        fut: cf.Future = cf.Future()
        fut.set_running_or_notify_cancel()
        try:
            fut.set_result(fn(*args, **kwargs))
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as exc:
            fut.set_exception(exc)
        return fut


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


class _BadReturn:
    """What an objective returned that is not a value: a programming error, raised at once."""

    def __init__(self, message: str) -> None:
        self.message = message


class Outcome(NamedTuple):
    """What an objective may return to say exactly how its trial is recorded.

    ``value``: the measured number, or ``None`` for a failed trial (handled by ``on_error``)
    with ``reason`` (a string, journaled); ``info``: other measured criteria, journaled as
    given (no key is special, unlike the ``(number, info_dict)`` form); ``falls``: ``(k, m)``,
    k of the trial's m runs fell, or ``None`` (nothing reported).
    """

    value: Any
    info: Mapping[str, Any] = {}
    falls: tuple[int, int] | None = None
    reason: str | None = None


def call_objective(fun: Callable[..., Any], x: np.ndarray, catch: bool = True) -> tuple:
    """Evaluate ``fun(x)``: ``(value or None if failed, info, failure reason, falls)``.

    ``fun`` returns a number (a 0-d or one-element array counts), ``(number, info_dict)``
    (``info_dict["falls"] = (k, m)`` reports that k of the trial's m runs fell) or an
    :class:`Outcome`. A NaN/inf value is a failed trial, and so is an exception (with
    ``catch=False`` the exception propagates instead). Any other return value gives a
    :class:`_BadReturn` in place of the reason.
    """
    try:
        out = fun(x)
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # a failed trial, recorded with its reason
        if not catch:
            raise
        return None, {}, f"{type(exc).__name__}: {exc}", None
    info: dict[str, Any] = {}
    falls = None
    reason = None
    if isinstance(out, Outcome):
        out, info, falls, reason = out.value, dict(out.info), out.falls, out.reason
        if out is None:
            return None, info, reason or "objective reported a failed trial", falls
    elif isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], Mapping):
        out, info = out[0], dict(out[1])
        falls = info.pop("falls", None)
    try:
        value = as_value(out, "objective")
    except TypeError as exc:
        return (
            None,
            info,
            _BadReturn(f"{exc} (return a number, or (number, info_dict)); the trial stays pending"),
            falls,
        )
    if not math.isfinite(value):
        return None, info, reason or f"objective returned non-finite value {value!r}", falls
    return value, info, None, falls


def _evaluate(
    fun: Callable[..., Any], x: np.ndarray, trial: int | None, attempt: int, catch: bool = True
) -> tuple:
    """Run on the worker: ``(value or None, info, reason, falls, seconds)``.

    Exceptions of the objective become a failure reason *here*, so they need not be picklable
    and cannot be confused with a lost worker (with ``catch=False`` the exception itself is
    handed back, as reason ``("raise", exc)``, for the loop to raise). ``trial`` and
    ``attempt`` make every submission unique (Dask caches "pure" tasks by their arguments: a
    retry must not be answered from the failed attempt).
    """
    del trial, attempt
    t0 = time.perf_counter()
    try:
        value, info, reason, falls = call_objective(fun, np.asarray(x, dtype=float), catch)
    except Exception as exc:  # only with catch=False
        return None, {}, ("raise", exc), None, time.perf_counter() - t0
    if isinstance(reason, _BadReturn):
        reason = ("bad-return", reason.message)
    return value, info, reason, falls, time.perf_counter() - t0


def _check_options(n_evals: Any, batch_size: Any, executor: Any, timeout: Any, max_retries: Any):
    """Validate the loop's own options; ``ValueError`` names the argument."""

    def whole(v: Any, lo: int) -> bool:
        return isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= lo

    if not whole(n_evals, 1):
        raise ValueError(f"n_evals: need an integer >= 1, got {n_evals!r}")
    if not whole(batch_size, 1):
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
    if not whole(max_retries, 0):
        raise ValueError(f"max_retries: need an integer >= 0, got {max_retries!r}")


class _Flight:
    """One submitted evaluation."""

    __slots__ = ("x", "tid", "attempt", "submitted")

    def __init__(self, x: np.ndarray, tid: int | None, attempt: int) -> None:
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


def _progress_bar(opt: BayesOpt, n_evals: int) -> Any:
    """A tqdm bar over the evaluation budget, starting at what the journal already holds."""
    from tqdm import tqdm

    return tqdm(total=n_evals, initial=min(opt.n_evaluated, n_evals), desc="gaitbo", unit="eval")


def run_loop(
    opt: BayesOpt,
    fun: Callable[[np.ndarray], Any],
    n_evals: int,
    *,
    callback: Callable[[OptimizeResult], Any] | None = None,
    progress: bool = False,
    batch_size: int = 1,
    executor: cf.Executor | None = None,
    timeout: float | None = None,
    max_retries: int = 1,
    ask: Callable[[], Any] | None = None,
    catch: bool = True,
) -> OptimizeResult:
    """Evaluate ``fun`` on trials of ``opt`` until it holds ``n_evals`` finished evaluations.

    With ``batch_size`` q, q evaluations are in flight on ``executor`` (default: the calling
    thread for q = 1, one daemon thread per evaluation otherwise). An evaluation that raises
    or returns NaN/inf is a failed trial (``on_error``); one that exceeds ``timeout`` seconds
    (from submission) is a failed trial with reason ``timeout`` (its worker is not stopped:
    Python cannot kill a thread, and Dask cannot stop a running task); one lost to the
    infrastructure (``KilledWorker``, ``BrokenProcessPool``, ...) is submitted again up to
    ``max_retries`` times, then recorded as failed with the last error. An objective that
    returns something other than a number raises ``TypeError`` at once. If the executor
    refuses new work the run stops with ``RuntimeError``. In every stop (these, Ctrl-C), the
    trials in flight stay pending in the journal and are evaluated first on resume.
    ``callback(partial_result)`` returning ``True`` stops the run.

    ``ask()`` gives the next point to evaluate (default ``opt.ask``): a :class:`Trial` is told
    by its id, a plain array by its point (a user-supplied trial, see :meth:`BayesOpt.tell`).
    ``catch=False`` lets an exception of ``fun`` stop the run at once (the trial stays
    pending), for objectives that report their failed trials as an :class:`Outcome`.
    """
    next_point = opt.ask if ask is None else ask
    if executor is None:
        ex: cf.Executor = (
            InlineExecutor() if batch_size == 1 and timeout is None else (DaemonThreadExecutor())
        )
    else:
        ex = executor
    bar = _progress_bar(opt, int(n_evals)) if progress else None
    inflight: dict[cf.Future, _Flight] = {}
    stopped = False
    best = math.inf

    def submit(x: np.ndarray, tid: int | None, attempt: int) -> None:
        try:
            fut = ex.submit(_evaluate, fun, np.asarray(x), tid, attempt, catch)
        except Exception as exc:
            raise RuntimeError(
                f"executor {ex!r} refused trial {tid} ({type(exc).__name__}: {exc}); "
                f"{len(inflight) + 1} trial(s) stay pending in the journal and are evaluated "
                "first on resume"
            ) from exc
        inflight[fut] = _Flight(x, tid, attempt)

    def record(
        fl: _Flight, value: Any, info: dict, reason: Any, falls: Any, dt: float | None
    ) -> None:
        nonlocal best
        if isinstance(reason, tuple) and reason[:1] == ("bad-return",):
            raise TypeError(f"trial {fl.tid}: {reason[1]}")
        if isinstance(reason, tuple) and reason[:1] == ("raise",):
            raise reason[1]
        for h in reversed(opt.history):
            if h.get("id") == fl.tid:
                h["eval_time"] = dt
                if fl.attempt:
                    h["attempts"] = fl.attempt + 1
                break
        if fl.attempt and info is not None:
            info = dict(info, attempts=fl.attempt + 1)
        opt.tell(
            fl.x if fl.tid is None else None,
            value,
            id=fl.tid,
            failed=value is None,
            reason=reason,
            info=dict(info or {}),
            duration=dt,
            falls=None if falls is None else tuple(falls),
        )
        if value is not None:
            best = min(best, value)
        if bar is not None:
            last = f"{value:.4g}" if value is not None else "failed"
            bar.set_postfix(best=f"{best:.4g}" if math.isfinite(best) else "nan", last=last)
            bar.update(1)

    try:
        while True:
            while (
                not stopped
                and len(inflight) < batch_size
                and opt.n_evaluated + len(inflight) < n_evals
            ):
                trial = next_point()
                submit(trial, getattr(trial, "id", None), 0)
            if not inflight:
                break
            wait_for = None
            if timeout is not None:
                first = min(fl.submitted for fl in inflight.values())
                wait_for = max(0.0, first + timeout - time.monotonic())
            slice_ = _SLICE if wait_for is None else min(wait_for, _SLICE)
            done, _ = cf.wait(list(inflight), timeout=slice_, return_when=cf.FIRST_COMPLETED)
            now = time.monotonic()
            finished: list[tuple[_Flight, Any, dict, Any, Any, float | None]] = []
            for fut in done:
                fl = inflight.pop(fut)
                try:
                    value, info, reason, falls, dt = fut.result()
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
                    finished.append((fl, None, {}, reason, None, None))
                    continue
                finished.append((fl, value, info, reason, falls, dt))
            if timeout is not None:
                for fut, fl in list(inflight.items()):
                    if now - fl.submitted >= timeout:
                        fut.cancel()
                        del inflight[fut]
                        reason = f"timeout: no result after {timeout:g} s"
                        finished.append((fl, None, {}, reason, None, now - fl.submitted))
            for fl, value, info, reason, falls, dt in finished:
                record(fl, value, info, reason, falls, dt)
                if (
                    callback is not None
                    and not stopped
                    and callback(result(opt, partial=True)) is True
                ):
                    stopped = True
    finally:
        for fut in inflight:
            fut.cancel()  # best effort: they stay pending in the journal
        if bar is not None:
            bar.close()
    res = result(opt, partial=False)
    if stopped:
        res.message = "stopped by callback"
    return res


def result(opt: BayesOpt, partial: bool) -> OptimizeResult:
    """The :class:`OptimizeResult` of the run so far (``partial``: without the model)."""
    trials = [t for t in opt.trials() if t["status"] in ("ok", "failed")]
    x_iters = np.asarray([t["x"] for t in trials], dtype=float).reshape(-1, opt.dim)
    func_vals = np.asarray([np.nan if t["y"] is None else t["y"] for t in trials], dtype=float)
    res = OptimizeResult(
        x=None,
        fun=None,
        std=None,
        x_best_observed=None,
        fun_best_observed=None,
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
    try:
        x, mean, std = opt.recommend()
    except ValueError as exc:
        res.success = False
        res.message = f"no successful evaluation ({exc})"
        return res
    res.x, res.fun, res.std = x, mean, std
    if not partial:
        res.model = opt.model
    return res


def minimize(
    fun: Callable[[np.ndarray], Any],
    bounds: Any,
    *,
    n_evals: int = 100,
    config: Config | None = None,
    journal: str | os.PathLike[str] | None = None,
    names: Sequence[str] | None = None,
    prior_data: tuple[Any, Any] | None = None,
    allow_changes: bool = False,
    callback: Callable[[OptimizeResult], Any] | None = None,
    progress: bool = False,
    batch_size: int = 1,
    executor: Any = None,
    timeout: float | None = None,
    max_retries: int = 1,
    **settings: Any,
) -> OptimizeResult:
    """Minimize ``fun`` over the box ``bounds`` with Bayesian optimization.

    ``fun(x)`` takes a 1-D array and returns a number (a 0-d or one-element array counts), or
    ``(number, info_dict)`` to keep other measured criteria in the journal. An exception or a
    NaN/inf value is a failed trial (setting ``on_error``); any other return value raises
    ``TypeError`` at once, naming its type. With ``journal=PATH``, every evaluation is
    appended to the file as it finishes; calling ``minimize`` again with the same journal
    continues the run (the ``n_evals`` budget counts the evaluations already in it; settings
    that differ from the journal's need ``allow_changes=True``). While a ``minimize`` holds a
    journal, a second process on it is refused. ``callback(res)`` is called after every
    evaluation with the partial result; returning ``True`` stops the run.

    Returns an :class:`OptimizeResult` (scipy-compatible) with ``x`` (the recommendation: the
    evaluated point of lowest posterior mean), ``fun`` (its posterior mean), ``std``,
    ``x_best_observed``, ``fun_best_observed``, ``x_iters``, ``func_vals``, ``nfev``,
    ``n_failed``, ``history`` (per step: source, kappa, predicted mean/std at the chosen
    point, ask time, evaluation time), ``model`` and ``optimizer``. With no successful
    evaluation, ``success`` is ``False``, ``message`` names the last failure and ``x``,
    ``fun``, ``x_best_observed`` and ``fun_best_observed`` are ``None``.

    Parallel evaluation (see docs/scaling.md): ``batch_size=q`` keeps ``q`` evaluations in
    flight on ``executor`` (any ``concurrent.futures.Executor``: a ``ProcessPoolExecutor``, or
    ``distributed.Client(...).get_executor()`` for a Dask cluster; default: one thread per
    evaluation), telling results as they arrive. ``timeout`` (seconds) makes a slower
    evaluation a failed trial; ``max_retries`` is how often an evaluation lost to the
    infrastructure (a killed worker) is submitted again before it is recorded as failed.
    """
    _check_options(n_evals, batch_size, executor, timeout, max_retries)
    if not callable(fun):
        raise ValueError(f"fun: need a callable, got {fun!r}")
    opt = _open(bounds, int(n_evals), config, journal, names, prior_data, allow_changes, settings)
    try:
        return run_loop(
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
    finally:
        opt.close()


def _open(
    bounds: Any,
    n_evals: int,
    config: Config | None,
    journal: Any,
    names: Any,
    prior_data: Any,
    allow_changes: bool,
    settings: dict[str, Any],
) -> BayesOpt:
    """The optimizer of ``minimize``: resumed from ``journal`` if it exists."""
    exists = journal is not None and os.path.exists(journal) and os.path.getsize(journal) > 0
    if not exists:
        cfg = make_config(config, settings)
        d = check_bounds(bounds).shape[0]
        n_init = cfg.n_init
        if n_init is None and d + 1 > n_evals:
            settings = dict(settings, n_init=n_evals)  # a budget smaller than the design
        elif n_init is not None and n_init > n_evals:
            raise ValueError(f"n_init: {n_init} initial points exceed n_evals={n_evals}")
    return BayesOpt(
        bounds,
        config=config,
        journal=journal,
        names=names,
        prior_data=prior_data,
        allow_changes=allow_changes,
        **settings,
    )


with_settings_signature(minimize)
