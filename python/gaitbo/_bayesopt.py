"""Bayesian optimization (the paper's Algorithm 1): the ask/tell engine.

The run itself (settings, trial ledger, scaling, GP fit with MAP hyperparameters,
acquisition, DIRECT then L-BFGS-B) lives in Rust (``gaitbo._core.Study``, built from a
:class:`gaitbo.Config`). This module adds what a lab needs around it: the crash-safe
journal, its file lock, and the Python-facing types.
"""

from __future__ import annotations

import inspect
import math
import os
import socket
import threading
import time
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from gaitbo import _core
from gaitbo._core import Config
from gaitbo.journal import Journal, JournalInUseError, read_journal

try:  # POSIX advisory locks; absent on Windows, where a single writer is assumed.
    import fcntl as _fcntl
except ImportError:  # pragma: no cover
    _fcntl = None

__all__ = ["BayesOpt", "Config", "Trial", "TrialBatch", "SETTINGS", "DEFAULTS"]

#: Names of every setting, in the order of the Rust configuration (``bo_core::settings``).
SETTINGS: tuple[str, ...] = tuple(name for name, _, _ in Config.fields())
#: The default of every setting, from the Rust configuration.
DEFAULTS: dict[str, Any] = Config().to_dict()


class Trial(np.ndarray):
    """A point handed out by :meth:`BayesOpt.ask`: a 1-D float array in the user's units that
    also carries the trial's ``id`` and ``source`` (``"init"``, ``"bo"``, ...).

    Pass it back to :meth:`BayesOpt.tell` and the result is attributed by id. Arrays derived
    from it (copies, slices, arithmetic) are plain points without an id.
    """

    id: int | None
    source: str | None

    def __new__(cls, x: Any, id: int, source: str) -> Trial:
        obj = np.array(x, dtype=float).reshape(-1).view(cls)
        obj.id, obj.source = int(id), str(source)
        return obj

    def __array_finalize__(self, obj: Any) -> None:
        self.id, self.source = None, None

    def __reduce__(self) -> Any:  # pickles (process pools) as the plain point
        return (np.asarray, (np.asarray(self).copy(),))


class TrialBatch(np.ndarray):
    """``n`` points handed out by ``BayesOpt.ask(n)``: an (n, d) array with the trials' ``ids``."""

    ids: list[int] | None

    def __new__(cls, X: Any, ids: Sequence[int]) -> TrialBatch:
        obj = np.array(X, dtype=float).view(cls)
        obj.ids = [int(i) for i in ids]
        return obj

    def __array_finalize__(self, obj: Any) -> None:
        self.ids = None

    def __reduce__(self) -> Any:
        return (np.asarray, (np.asarray(self).copy(),))


def check_bounds(bounds: Any) -> np.ndarray:
    """``bounds`` as a (d, 2) float array; ``ValueError`` naming what is wrong."""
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


def as_value(y: Any, name: str = "y") -> float:
    """``y`` as a float: a number, a numpy scalar, a 0-d or one-element array.

    Anything else raises ``TypeError`` naming the type (a bool, ``None``, a string, a tuple, a
    longer array): those are programming errors, not failed measurements.
    """
    if isinstance(y, (bool, np.bool_)) or y is None or isinstance(y, (str, bytes)):
        raise TypeError(f"{name}: need a number, got {type(y).__name__} {y!r}")
    if isinstance(y, (int, float, np.integer, np.floating)):
        return float(y)
    if isinstance(y, np.ndarray):
        if y.size == 1 and y.dtype.kind in "iuf":
            return float(y.reshape(()).item())
        raise TypeError(
            f"{name}: need a number, got a numpy array of shape {y.shape} and dtype {y.dtype}"
        )
    raise TypeError(f"{name}: need a number, got {type(y).__name__} {y!r}")


def check_falls(falls: Any) -> tuple[int, int] | None:
    """``falls`` as ``(k, m)``: k falls in m >= 1 runs, 0 <= k <= m; ``None`` passes."""
    if falls is None:
        return None
    try:
        k, m = falls
        ok = all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in (k, m))
    except (TypeError, ValueError):
        ok = False
    if not ok or not (m >= 1 and 0 <= k <= m):
        raise ValueError(f"falls: need (k, m) with 0 <= k <= m and m >= 1, got {falls!r}")
    return (int(k), int(m))


def make_config(config: Any, settings: Mapping[str, Any]) -> Config:
    """``config`` (a :class:`Config`, or ``None`` for the defaults) with ``settings`` applied."""
    if config is None:
        base = Config()
    elif isinstance(config, Config):
        base = config
    else:
        raise ValueError(f"config: need a gaitbo.Config or None, got {config!r}")
    unknown = [k for k in settings if k not in SETTINGS]
    if unknown:
        raise TypeError(
            f"unknown setting(s) {', '.join(map(repr, unknown))}; known: {', '.join(SETTINGS)}"
        )
    return base.replace(**settings) if settings else base


class _OwnerLock:
    """A flock on ``<journal>.owner`` held while a :class:`BayesOpt` writes the journal.

    Exclusive for a run that owns the journal (``minimize``, a script's ``BayesOpt``): a second
    *process* on the same journal is refused, naming the holder, instead of evaluating the same
    points again. Shared for the lab commands, which coordinate among themselves trial by
    trial (``gaitbo.lab``) but must not run beside an exclusive owner. Within one process the
    hold is counted, so re-opening a journal (a notebook cell run again) is not refused.
    """

    _held: dict[str, list[int]] = {}  # realpath -> [fd, count]; one hold per process
    _guard = threading.Lock()

    def __init__(self, journal: str, exclusive: bool) -> None:
        self.key: str | None = None
        if _fcntl is None:  # pragma: no cover
            return
        key = os.path.realpath(journal)
        os.makedirs(os.path.dirname(key), exist_ok=True)  # a new journal's folder
        with self._guard:
            if key in self._held:
                self._held[key][1] += 1
                self.key = key
                return
            fd = os.open(journal + ".owner", os.O_RDWR | os.O_CREAT, 0o644)
            try:
                mode = _fcntl.LOCK_EX if exclusive else _fcntl.LOCK_SH
                _fcntl.flock(fd, mode | _fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
                os.close(fd)
                raise JournalInUseError(
                    f"journal {journal} is in use by {holder or 'another process'}; wait for "
                    "it to finish, or stop it (a run resumes from its journal)"
                ) from None
            if exclusive:
                me = f"process {os.getpid()} on {socket.gethostname()} since {time.ctime()}"
                os.ftruncate(fd, 0)
                os.pwrite(fd, me.encode(), 0)
            self._held[key] = [fd, 1]
            self.key = key

    def release(self) -> None:
        with self._guard:
            if self.key is None:
                return
            key, self.key = self.key, None
            held = self._held.get(key)
            if held is None:
                return
            held[1] -= 1
            if held[1] == 0:
                del self._held[key]
                os.close(held[0])  # releases the lock

    def __del__(self) -> None:
        self.release()


class BayesOpt:
    """Ask/tell Bayesian optimizer (GP-UCB by default) for *minimization*.

    Parameters
    ----------
    bounds : (d, 2) array-like
        Box of the search space in the user's units; every row ``lo < hi``, finite.
    config : gaitbo.Config, optional
        The settings; keyword settings (below) are applied on top of it.
    journal : path, optional
        JSON-lines file that receives every ask and tell, fsync'ed as it happens. If the file
        exists, the run resumes from it with the settings of its header; a setting given here
        that differs from the header is refused, naming the difference, unless
        ``allow_changes=True`` (then the change is journaled).
    names : sequence of str, optional
        Parameter names (recorded in the journal, used in tables).
    prior_data : (X, y), optional
        Earlier evaluations (Algorithm 1, line 1) that seed the model; they count as data but
        not as evaluations of this run, and each point takes the place of one point of the
        initial design.
    allow_changes : bool
        Accept settings that differ from an existing journal's header (journaled).
    read_only : bool
        Open an existing journal for inspection only: ``predict``, ``recommend``, ``trials``
        work; ``ask``, ``tell`` and corrections raise; nothing is written or locked.
    exclusive : bool
        Hold the journal exclusively while this object lives (default): a second process
        opening it is refused. ``False`` takes a shared hold (the lab commands).
    **settings
        Any setting of :class:`gaitbo.Config` (listed under "Other Parameters" with its
        default).
    """

    def __init__(
        self,
        bounds: Any,
        *,
        config: Config | None = None,
        journal: str | os.PathLike[str] | None = None,
        names: Sequence[str] | None = None,
        prior_data: tuple[Any, Any] | None = None,
        allow_changes: bool = False,
        read_only: bool = False,
        exclusive: bool = True,
        **settings: Any,
    ) -> None:
        self.bounds = check_bounds(bounds)
        d = self.bounds.shape[0]
        self.dim = d
        cfg = make_config(config, settings)
        explicit = dict(settings) if config is None else cfg.to_dict()
        path = None if journal is None else os.fspath(journal)
        exists = path is not None and os.path.exists(path) and os.path.getsize(path) > 0
        if read_only and not exists:
            raise ValueError(f"journal: read_only needs an existing journal, got {journal!r}")
        contents = read_journal(path) if exists else None
        changes: dict[str, list[Any]] = {}
        if contents is not None:
            cfg, changes = self._journal_config(path, contents, explicit, allow_changes)
            space = contents.header.get("space", {})
            names = space.get("names", names)
            jb = np.asarray(space.get("bounds"), dtype=float)
            if jb.shape != self.bounds.shape or not np.array_equal(jb, self.bounds):
                raise ValueError(
                    f"journal: {path} was recorded with bounds {jb.tolist()}, "
                    f"not {self.bounds.tolist()}"
                )
        if cfg.seed is None:
            cfg = cfg.replace(seed=int.from_bytes(os.urandom(4), "little"))
        if names is None:
            names = [f"x{i}" for i in range(d)]
        names = [str(n) for n in names]
        if len(names) != d:
            raise ValueError(f"names: need {d} names (one per dimension), got {len(names)}")
        self.names = names
        self.config: Config = cfg
        self._study = _core.Study(self.bounds, cfg)
        self.history: list[dict[str, Any]] = []
        self.read_only = bool(read_only)
        self._n_prior = 0
        self._last_failure: str | None = None
        if prior_data is not None:
            self._add_prior(prior_data)
        self.journal: Journal | None = None
        self._lock: _OwnerLock | None = None
        #: What reading the journal reported (a torn last line, ...), also issued as warnings.
        self.read_warnings: list[str] = []
        if path is None:
            return
        if not self.read_only:
            self._lock = _OwnerLock(path, exclusive)
        if contents is None:
            self.journal = Journal.create(path, self._header())
            return
        self.read_warnings = list(contents.warnings)
        for w in self.read_warnings:
            # A warning, not a print: stdout may be a machine-read channel (`gaitbo suggest`).
            warnings.warn(f"gaitbo: {w}", RuntimeWarning, stacklevel=2)
        if not self.read_only:
            self.journal = Journal(path)
            if changes:
                self.journal.config(changes)
        self._replay(contents)

    # ------------------------------------------------------------------ settings & journal
    def __getattr__(self, name: str) -> Any:
        # Settings read as attributes (``opt.kernel``): the configuration is their one home.
        if name in SETTINGS:
            return self.config.get(name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @staticmethod
    def _journal_config(
        path: str, contents: Any, explicit: Mapping[str, Any], allow_changes: bool
    ) -> tuple[Config, dict[str, list[Any]]]:
        header = contents.header
        try:
            cfg = Config.from_journal(
                header.get("config", {}), int(header.get("config_version", 1))
            )
            for rec in getattr(contents, "config_changes", []):
                cfg = cfg.replace(**{k: v[1] for k, v in rec.get("changes", {}).items()})
        except ValueError as exc:
            raise ValueError(f"journal {path}: header settings: {exc}") from None
        wanted = cfg.replace(**explicit) if explicit else cfg
        diff = cfg.diff(wanted)
        if diff and not allow_changes:
            listed = "; ".join(f"{n}: journal {a!r}, given {b!r}" for n, a, b in diff)
            raise ValueError(
                f"journal {path} was recorded with other settings ({listed}); resume without "
                "them, or pass allow_changes=True to change them from here on (journaled)"
            )
        return wanted, {n: [a, b] for n, a, b in diff}

    def _header(self) -> dict[str, Any]:
        return {
            "gaitbo": _core.__version__,
            "space": {"names": self.names, "bounds": self.bounds.tolist()},
            "config": self.config.to_dict(),
            "config_version": Config.version(),
        }

    def header(self) -> dict[str, Any]:
        """The journal header this run writes (space, settings, version)."""
        return self._header()

    def _add_prior(self, prior_data: tuple[Any, Any]) -> None:
        try:
            Xp, yp = prior_data
        except (TypeError, ValueError):
            raise ValueError(f"prior_data: need a pair (X, y), got {prior_data!r}") from None
        Xp = np.atleast_2d(np.asarray(Xp, dtype=float))
        yp = np.asarray(yp, dtype=float).reshape(-1)
        if Xp.shape[0] != yp.shape[0] or Xp.shape[1] != self.dim:
            raise ValueError(
                f"prior_data: need X of shape (n, {self.dim}) and y of shape (n,), "
                f"got {Xp.shape} and {yp.shape}"
            )
        for xi, yi in zip(Xp, yp):
            self._study.add_prior(_check_x(xi, self.dim, self.bounds, "prior_data").tolist(), yi)
        self._n_prior = len(yp)

    @classmethod
    def resume(cls, path: str | os.PathLike[str], **kwargs: Any) -> BayesOpt:
        """Continue the run recorded in journal ``path`` exactly where it stopped.

        The optimizer is rebuilt from the journal's header (bounds, names, settings, seed);
        every finished trial is told again in the order it was recorded, nothing is evaluated
        twice, and pending trials (asked but never told) are offered again by the next
        :meth:`ask`. ``kwargs`` are those of :class:`BayesOpt` (``read_only``,
        ``allow_changes``, ``prior_data``, settings: a setting that differs from the header
        needs ``allow_changes=True``).
        """
        contents = read_journal(path)
        space = contents.header.get("space", {})
        if "bounds" not in space:
            raise ValueError(f"journal {path}: header has no space bounds")
        return cls(space["bounds"], names=space.get("names"), journal=path, **kwargs)

    def _replay(self, contents: Any) -> None:
        st = self._study
        for t in contents.trials:
            st.restore_trial(t.id, [float(v) for v in t.x], t.source)
        st.restored_design()
        told = [t for t in contents.trials if t.seq is not None]
        told.sort(key=lambda t: t.seq)
        for t in told:
            failed = t.status == "failed" or t.y is None
            if t.status == "failed" and t.reason:
                self._last_failure = t.reason
            st.tell(t.id, None if failed else float(t.y), t.reason, True, t.falls)
        for t in told:
            if t.status == "retracted":
                st.retract(t.id)
        last_state, state_line = None, -1
        for t in contents.trials:
            if t.state is not None:
                last_state, state_line = t.state, t.line if t.line is not None else -1
        corrected = max(
            (c.get("line", -1) for t in contents.trials for c in t.corrections), default=-1
        )
        st.finish_restore(last_state, corrected > state_line)

    def close(self) -> None:
        """Release the journal (its owner lock); the object stays readable."""
        if self._lock is not None:
            self._lock.release()
            self._lock = None
        self.journal = None
        self.read_only = True

    def __enter__(self) -> BayesOpt:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _writable(self, what: str) -> None:
        if self.read_only:
            raise RuntimeError(f"{what}: this BayesOpt is read-only (opened with read_only=True)")

    def _call(self, name: str, *args: Any) -> Any:
        """A study method that may run long (a refit, an acquisition search). Ctrl-C stops it
        in Rust at the next DIRECT or L-BFGS-B iteration with ``KeyboardInterrupt`` and leaves
        the run exactly as it was (nothing handed out; the next call returns what an
        uninterrupted one would have)."""
        return getattr(self._study, name)(*args)

    # ------------------------------------------------------------------ ask / tell
    def ask(self, n: int | None = None) -> Trial | TrialBatch:
        """Next trial to evaluate (a :class:`Trial`: its point, 1-D, with ``id``), or ``n``
        trials (a :class:`TrialBatch`, (n, d), with ``ids``).

        Pending trials of a resumed run are offered first. New points are chosen with every
        pending trial held in the model at its predicted mean (kriging believer), so a batch
        spreads out.
        """
        self._writable("ask")
        if n is not None and (not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1):
            raise ValueError(f"n: need an integer >= 1, got {n!r}")
        k = 1 if n is None else int(n)
        t0 = time.perf_counter()
        asked = self._call("ask", k)
        step = (time.perf_counter() - t0) / max(1, sum(a["info"] is not None for a in asked))
        for a in asked:
            if a["info"] is None:
                continue  # offered again: already journaled
            if self.journal is not None:
                self.journal.ask(a["id"], a["x"], a["source"], state=a["state"])
            rec = {"id": a["id"], "source": a["source"], "ask_time": step}
            rec.update(a["info"])
            self.history.append(rec)
        if n is None:
            return Trial(asked[0]["x"], asked[0]["id"], asked[0]["source"])
        return TrialBatch([a["x"] for a in asked], [a["id"] for a in asked])

    def _trial_id(self, x: Any, id: int | None) -> tuple[int, np.ndarray]:
        """The trial a result belongs to: by ``id``, by a :class:`Trial`, or by its point."""
        if id is None and isinstance(x, Trial) and x.id is not None:
            id = x.id
        if id is not None:
            if not isinstance(id, (int, np.integer)) or isinstance(id, bool):
                raise ValueError(f"id: need an integer trial id, got {id!r}")
            t = self._study.trial(int(id))
            if x is not None:
                xa = _check_x(x, self.dim, self.bounds)
                if not np.array_equal(xa, t["x"]):
                    raise ValueError(
                        f"x: trial {id} was handed out at {t['x'].tolist()}, not {xa.tolist()}"
                    )
            return int(id), t["x"]
        xa = _check_x(x, self.dim, self.bounds)
        tid = self._study.open_trial_at(xa.tolist())
        if tid is None:
            tid = self._study.add_trial(xa.tolist(), "user")
        return int(tid), xa

    def tell(
        self,
        x: Any = None,
        y: Any = None,
        *,
        id: int | None = None,
        failed: bool = False,
        reason: str | None = None,
        info: Mapping[str, Any] | None = None,
        duration: float | None = None,
        falls: tuple[int, int] | None = None,
    ) -> int:
        """Record the measured value ``y`` of a trial (or that it failed); returns its id.

        The trial is ``x`` if it is a :class:`Trial` from :meth:`ask`, else the one with
        ``id=``, else the open trial at exactly the point ``x`` (an error if several share it),
        else a new user-supplied trial at ``x`` (inside the bounds). ``y`` is a number (a 0-d
        or one-element array counts); NaN/inf or ``failed=True`` marks a failed trial, handled
        by the ``on_error`` setting. ``info`` keeps any other measured criteria in the journal.
        ``falls=(k, m)``: k of the trial's m runs fell (a fall model learns from it).
        """
        self._writable("tell")
        falls = check_falls(falls)
        if not failed:
            if y is None:
                raise ValueError("y: need a value (or failed=True)")
            try:
                yf = as_value(y)
            except TypeError as exc:
                raise ValueError(str(exc)) from None
            if not math.isfinite(yf):
                failed, reason, y = True, reason or f"non-finite value {yf!r}", None
            else:
                y = yf
        else:
            y = None
        if x is None and id is None:
            raise ValueError("tell: need the trial (from ask), its id=, or its point x")
        tid, xa = self._trial_id(x, id)
        source = self._study.trial(tid)["source"]
        if self.journal is not None:
            self.journal.tell(
                tid,
                xa,
                y,
                status="failed" if failed else "ok",
                reason=reason if failed else None,
                info=dict(info) if info else None,
                duration=duration,
                source=source,
                falls=falls,
            )
        if failed:
            self._last_failure = reason or "failed=True"
        self._study.tell(tid, y, reason if failed else None, False, falls)
        return tid

    def retract(self, id: int, reason: str | None = None) -> None:
        """Withdraw the result of finished trial ``id`` (journaled; the model drops it)."""
        self._writable("retract")
        self._study.trial(int(id))  # names a missing id
        if self.journal is not None:
            self.journal.retract(int(id), reason=reason)
        self._study.retract(int(id))

    def amend(
        self,
        id: int,
        y: Any = None,
        *,
        failed: bool = False,
        reason: str | None = None,
        info: Mapping[str, Any] | None = None,
        falls: tuple[int, int] | None = None,
    ) -> None:
        """Replace the result of finished trial ``id`` (journaled; the model uses the new one)."""
        self._writable("amend")
        falls = check_falls(falls)
        if not failed:
            if y is None:
                raise ValueError("y: need a value (or failed=True)")
            try:
                y = as_value(y)
            except TypeError as exc:
                raise ValueError(str(exc)) from None
            if not math.isfinite(y):
                raise ValueError(f"y: need a finite value, got {y!r} (or failed=True)")
        else:
            y = None
        t = self._study.trial(int(id))
        if t["status"] not in ("ok", "failed", "retracted"):
            raise ValueError(f"id: trial {id} is {t['status']}; tell its result instead")
        if self.journal is not None:
            self.journal.amend(
                int(id),
                y,
                status="failed" if failed else "ok",
                reason=reason,
                info=dict(info) if info else None,
                falls=falls,
            )
        self._study.amend(int(id), y, reason, falls)

    def warm_start(self, hyperparameters: Sequence[float]) -> None:
        """Start the MAP fits from an earlier model's log-hyperparameters
        ``[log l_1..log l_d, log s_f², log s_w²]`` (model units; Algorithm 1, line 2)."""
        self._study.warm_start([float(v) for v in hyperparameters])

    def penalty(self) -> float:
        """Value told to the model for a failed trial under ``on_error="penalize"``."""
        return float(self._study.penalty())

    # ------------------------------------------------------------------ results
    def n_successful(self) -> int:
        """Finished trials with a value (corrections applied)."""
        return sum(t["status"] == "ok" for t in self._study.trials())

    def recommend(self) -> tuple[np.ndarray, float, float]:
        """``(x, mean, std)``: the evaluated point with the lowest posterior mean.

        Under noise this is the honest choice: the luckiest single observation is biased low,
        the posterior mean averages the noise over nearby evaluations. For a deterministic
        objective (``min_noise_variance <= 1e-10``) it is the best observed point. ``std`` is
        the posterior std of the latent function at ``x`` (user units). Raises ``ValueError``
        while no trial has succeeded (and there is no prior data), naming the last failure.
        """
        if self.n_successful() == 0 and self._n_prior == 0:
            why = f"; last failure: {self._last_failure}" if self._last_failure else ""
            raise ValueError(f"recommend: no successful trial yet{why}")
        x, mean, std = self._call("recommend")
        return np.asarray(x, dtype=float), float(mean), float(std)

    def predict(self, X: Any, return_std: bool = True) -> Any:
        """Posterior mean (and std) of the latent objective at ``X`` ((m, d), user units)."""
        Xa = np.atleast_2d(np.asarray(X, dtype=float))
        if Xa.shape[1] != self.dim:
            raise ValueError(f"X: need shape (m, {self.dim}), got {Xa.shape}")
        mean, std = self._call("predict", np.ascontiguousarray(Xa))
        return (mean, std) if return_std else mean

    def fall_probability(self, X: Any) -> np.ndarray:
        """``P(fall | x)`` of the fall model at ``X`` ((m, d), user units): shape (m,).

        The model is the ``fall_model`` setting's classifier, fitted on every finished trial
        that reported ``falls=(k, m)``; NaN everywhere while there is none (or with
        ``fall_model="none"``).
        """
        Xa = np.atleast_2d(np.asarray(X, dtype=float))
        if Xa.shape[1] != self.dim:
            raise ValueError(f"X: need shape (m, {self.dim}), got {Xa.shape}")
        return np.asarray(self._call("fall_probability", np.ascontiguousarray(Xa)), dtype=float)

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

        m = self._call("model")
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
        ids, _ = self._study.model_values()
        xs = {t["id"]: t["x"] for t in self._study.trials()}
        return np.asarray([xs[i] for i in ids], dtype=float).reshape(-1, self.dim)

    @property
    def y(self) -> np.ndarray:
        """Values told to the model, (n,) (penalties included for failed trials)."""
        _, values = self._study.model_values()
        return np.asarray(values, dtype=float)

    @property
    def n_obs(self) -> int:
        """Observations the model holds (prior data and penalized failures included)."""
        return int(self._study.n_obs())

    @property
    def n_evaluated(self) -> int:
        """Finished evaluations of this run (failed and retracted ones included)."""
        return int(self._study.n_evaluated())

    @property
    def pending(self) -> np.ndarray:
        """Points of the open trials (asked, no result yet), (p, d)."""
        xs = [t["x"] for t in self._study.trials() if t["status"] in ("pending", "running")]
        return np.asarray(xs, dtype=float).reshape(-1, self.dim)

    def trial(self, id: int) -> dict[str, Any]:
        """Trial ``id``: ``id``, ``x``, ``source``, ``status``, ``y``, ``reason``, ``runs``."""
        return dict(self._study.trial(int(id)))

    def trials(self) -> list[dict[str, Any]]:
        """All trials so far (``id``, ``x``, ``source``, ``status``, ``y``, ``reason``,
        ``runs``), in id order. ``status`` is pending, running, ok, failed, abandoned or
        retracted."""
        return [dict(t) for t in self._study.trials()]


def _settings_doc() -> str:
    lines = ["", "    Other Parameters", "    ----------------"]
    for name, accepts, doc in Config.fields():
        lines.append(f"    {name} : {accepts}")
        for para in doc.strip().splitlines():
            lines.append(f"        {para.strip()}")
    return "\n".join(lines) + "\n"


def settings_parameters() -> list[inspect.Parameter]:
    """The settings as keyword-only parameters with their Rust defaults (for signatures)."""
    return [
        inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=DEFAULTS[name])
        for name in SETTINGS
    ]


def with_settings_signature(fn: Any) -> None:
    """Give ``fn`` (taking ``**settings``) a signature and doc listing every setting."""
    sig = inspect.signature(fn)
    params = [p for p in sig.parameters.values() if p.kind is not inspect.Parameter.VAR_KEYWORD]
    fn.__signature__ = sig.replace(parameters=params + settings_parameters())
    fn.__doc__ = (fn.__doc__ or "") + _settings_doc()


with_settings_signature(BayesOpt.__init__)
BayesOpt.__doc__ = (BayesOpt.__doc__ or "") + _settings_doc()
