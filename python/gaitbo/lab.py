"""Tuning a real robot: the ask/tell loop across processes, across a day, with a person in it.

Four commands share one journal (see ``docs/robot.md`` for the guide):

``gaitbo suggest --space space.toml --journal trials.jsonl``
    Print the parameters to try next (and record them as a *pending* trial). While a trial is
    pending, ``suggest`` prints that trial again; ``--new`` / ``--batch N`` hand out more.
``gaitbo observe --journal trials.jsonl --value V`` (or ``--runs V1 V2 V3``, or ``--failed``)
    Record the measured result of the oldest pending trial (or ``--id K``).
``gaitbo status --journal trials.jsonl``
    The table of trials and the current recommendation (``--json`` for scripts).
``gaitbo session --space space.toml --journal trials.jsonl``
    Interactive: asks the operator for every run of every trial at a prompt and records each
    answer the moment it is typed; closing the terminal at any point loses nothing.

Values are entered in the user's direction (``maximize`` a walking speed): the journal's ``y``
is the value the minimizer sees (negated for ``maximize``), ``info.measured`` the value as
entered, ``info.runs`` the individual runs. Every read-modify-write of the journal holds an
exclusive lock on ``<journal>.lock``, so commands in several terminals never hand out the same
trial twice or record one result twice.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitbo._bayesopt import BayesOpt
from gaitbo.journal import Contents, Journal, Trial, read_journal

try:  # POSIX advisory locks; absent on Windows, where a single operator is assumed.
    import fcntl as _fcntl
except ImportError:  # pragma: no cover
    _fcntl = None

__all__ = [
    "Objective",
    "Parameter",
    "Space",
    "add_parsers",
    "cmd_observe",
    "cmd_session",
    "cmd_status",
    "cmd_suggest",
    "load_space",
    "main",
    "parse_space",
]

#: Settings of ``[optimizer]`` in a space file and the type each must have; the values are
#: checked by :class:`gaitbo.BayesOpt` (errors are reported with the file and the key).
OPTIMIZER_KEYS: dict[str, tuple[type, ...]] = {
    "seed": (int,),
    "n_init": (int,),
    "acquisition": (str,),
    "kappa": (int, float),
    "kappa_scale": (int, float),
    "delta": (int, float),
    "init": (str,),
    "kernel": (str,),
    "refit_every": (int,),
    "on_error": (str,),
    "min_noise_variance": (int, float),
    "lengthscale_prior": (str, list),
    "noise_prior": (str, list),
}
DIRECTIONS = ("maximize", "minimize")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
#: Answers of the session prompt that mean "this run failed" (optionally followed by a reason).
FAILED_WORDS = ("f", "fail", "failed", "fell")


# ---------------------------------------------------------------------------- the space file
@dataclass(frozen=True)
class Parameter:
    """One tuned parameter: its name, search interval ``[low, high]`` (user units) and unit."""

    name: str
    low: float
    high: float
    unit: str = ""
    description: str = ""


@dataclass(frozen=True)
class Objective:
    """What is measured: ``name`` in ``unit``, to ``maximize`` or ``minimize``, ``runs`` times
    per trial (the trial's value is the mean of its runs; the paper uses 3)."""

    name: str = "objective"
    unit: str = ""
    direction: str = "minimize"
    runs: int = 1

    @property
    def sign(self) -> float:
        """Factor from the measured value to the minimizer's ``y`` (-1 for ``maximize``)."""
        return -1.0 if self.direction == "maximize" else 1.0

    def label(self) -> str:
        return f"{self.name} [{self.unit}]" if self.unit else self.name


@dataclass(frozen=True)
class Space:
    """A parsed space file: parameters (in file order), the objective, optimizer settings."""

    parameters: tuple[Parameter, ...]
    objective: Objective
    optimizer: dict[str, Any] = field(default_factory=dict)
    source: str = "space.toml"

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    @property
    def bounds(self) -> list[list[float]]:
        return [[p.low, p.high] for p in self.parameters]

    def to_record(self) -> dict[str, Any]:
        """The ``lab`` journal record (everything but the optimizer, which the header holds)."""
        return {
            "parameters": [
                {"name": p.name, "low": p.low, "high": p.high, "unit": p.unit}
                | ({"description": p.description} if p.description else {})
                for p in self.parameters
            ],
            "objective": {
                "name": self.objective.name,
                "unit": self.objective.unit,
                "direction": self.objective.direction,
                "runs": self.objective.runs,
            },
            "space_file": self.source,
        }

    @classmethod
    def from_journal(cls, contents: Contents) -> Space:
        """The space a journal was recorded with: its ``lab`` record, else its header (then the
        objective is an unnamed minimization with one run per trial, as for Python runs)."""
        header_space = contents.header.get("space", {})
        names = list(header_space.get("names") or [])
        bounds = header_space.get("bounds") or []
        if not names:
            names = [f"x{i}" for i in range(len(bounds))]
        lab = contents.lab
        if lab is None:
            params = tuple(Parameter(n, float(lo), float(hi)) for n, (lo, hi) in zip(names, bounds))
            return cls(params, Objective(), {}, source="")
        params = tuple(
            Parameter(
                str(p["name"]),
                float(p["low"]),
                float(p["high"]),
                str(p.get("unit", "")),
                str(p.get("description", "")),
            )
            for p in lab["parameters"]
        )
        o = lab.get("objective", {})
        obj = Objective(
            str(o.get("name", "objective")),
            str(o.get("unit", "")),
            str(o.get("direction", "minimize")),
            int(o.get("runs", 1)),
        )
        return cls(params, obj, {}, source=str(lab.get("space_file", "")))


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_keys(where: str, table: Any, allowed: Sequence[str]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ValueError(f"{where}: need a table, got {table!r}")
    for key in table:
        if key not in allowed:
            raise ValueError(
                f"{where}: unknown key {key!r} (value {table[key]!r}); "
                f"expected one of {', '.join(allowed)}"
            )
    return table


def parse_space(data: dict[str, Any], source: str = "space.toml") -> Space:
    """Validate the contents of a space file (a dict as read from TOML) into a :class:`Space`.

    Raises ``ValueError`` naming the file, the key and the offending value.
    """
    top = _check_keys(source, data, ("parameters", "objective", "optimizer"))
    if "parameters" not in top:
        raise ValueError(f"{source}: no [parameters] table; add e.g. [parameters.x] low=0 high=1")
    ptable = _check_keys(f"{source} [parameters]", top["parameters"], list(top["parameters"]))
    if not ptable:
        raise ValueError(f"{source} [parameters]: need at least one parameter")
    params: list[Parameter] = []
    for name, spec in ptable.items():
        where = f"{source} [parameters.{name}]"
        if not _NAME.match(name):
            raise ValueError(
                f"{where}: parameter name {name!r} must start with a letter or '_' and "
                "contain only letters, digits, '_' and '-'"
            )
        spec = _check_keys(where, spec, ("low", "high", "unit", "description"))
        for key in ("low", "high"):
            if key not in spec:
                raise ValueError(f"{where}: missing key {key!r}")
            v = spec[key]
            if not _is_number(v) or not math.isfinite(v):
                raise ValueError(f"{where}: {key} must be a finite number, got {v!r}")
        low, high = float(spec["low"]), float(spec["high"])
        if not low < high:
            raise ValueError(f"{where}: need low < high, got low = {low!r}, high = {high!r}")
        for key in ("unit", "description"):
            if key in spec and not isinstance(spec[key], str):
                raise ValueError(f"{where}: {key} must be a string, got {spec[key]!r}")
        params.append(Parameter(name, low, high, spec.get("unit", ""), spec.get("description", "")))

    if "objective" not in top:
        raise ValueError(
            f'{source}: no [objective] table; add e.g. [objective] direction = "maximize"'
        )
    where = f"{source} [objective]"
    o = _check_keys(where, top["objective"], ("name", "unit", "direction", "runs"))
    if "direction" not in o:
        raise ValueError(f'{where}: missing key \'direction\' ("maximize" or "minimize")')
    direction = o["direction"]
    if direction not in DIRECTIONS:
        raise ValueError(f"{where}: direction must be 'maximize' or 'minimize', got {direction!r}")
    runs = o.get("runs", 1)
    if not isinstance(runs, int) or isinstance(runs, bool) or runs < 1:
        raise ValueError(f"{where}: runs must be an integer >= 1, got {runs!r}")
    for key in ("name", "unit"):
        if key in o and not isinstance(o[key], str):
            raise ValueError(f"{where}: {key} must be a string, got {o[key]!r}")
    objective = Objective(o.get("name", "objective"), o.get("unit", ""), direction, runs)

    where = f"{source} [optimizer]"
    opt = dict(_check_keys(where, top.get("optimizer", {}), list(OPTIMIZER_KEYS)))
    for key, value in opt.items():
        types = OPTIMIZER_KEYS[key]
        if isinstance(value, bool) or not isinstance(value, types):
            kind = " or ".join(t.__name__ for t in types)
            raise ValueError(f"{where}: {key} must be {kind}, got {value!r}")
    if opt.get("on_error") == "raise":
        raise ValueError(
            f"{where}: on_error = 'raise' would stop the lab loop at the first failed trial; "
            "use 'penalize' (default) or 'skip'"
        )
    space = Space(tuple(params), objective, opt, source=source)
    _build(space, journal=None)  # let BayesOpt check the optimizer values now, with the file named
    return space


def _toml_module() -> Any:
    try:
        import tomllib  # Python >= 3.11
    except ImportError:  # pragma: no cover - depends on the interpreter
        try:
            import tomli as tomllib
        except ImportError:
            raise ValueError(
                "space: reading a .toml space file needs Python >= 3.11 or the 'tomli' "
                "package (pip install tomli)"
            ) from None
    return tomllib


def load_space(path: str | os.PathLike[str]) -> Space:
    """Read and validate a space file (TOML); ``ValueError`` naming the key and the value."""
    p = os.fspath(path)
    tomllib = _toml_module()
    try:
        with open(p, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ValueError(f"space: file {p!r} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"space: {p} is not valid TOML: {exc}") from None
    return parse_space(data, source=p)


def _build(space: Space, journal: str | None, **extra: Any) -> BayesOpt:
    try:
        return BayesOpt(
            space.bounds, names=space.names, journal=journal, **space.optimizer, **extra
        )
    except ValueError as exc:
        raise ValueError(f"{space.source} [optimizer]: {exc}") from None


# ---------------------------------------------------------------------------- journal access
@contextlib.contextmanager
def _locked(journal: str) -> Iterator[None]:
    """Hold the exclusive lab lock of ``journal`` (``<journal>.lock``, never deleted)."""
    if _fcntl is None:  # pragma: no cover
        yield
        return
    parent = os.path.dirname(os.path.abspath(journal))
    os.makedirs(parent, exist_ok=True)
    fd = os.open(journal + ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            _fcntl.flock(fd, _fcntl.LOCK_EX | _fcntl.LOCK_NB)
        except BlockingIOError:
            print(
                f"gaitbo: waiting for {journal}.lock (another gaitbo command is using the journal)",
                file=sys.stderr,
                flush=True,
            )
            _fcntl.flock(fd, _fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


@dataclass
class _Run:
    """A journal opened for one step: the optimizer replayed from it, its contents, its space."""

    opt: BayesOpt
    contents: Contents
    space: Space


def _same_space(a: Space, b: Space) -> bool:
    return (
        a.names == b.names
        and a.bounds == b.bounds
        and a.objective.direction == b.objective.direction
    )


def _load_prior(paths: Sequence[str], space: Space) -> dict[str, Any] | None:
    """Finished trials of earlier journals as prior data for a new one, in the minimizer's sign
    (a lab trial's ``info.measured`` re-signed for this space's direction, else its ``y``);
    failed trials and points outside the new bounds are left out."""
    if not paths:
        return None
    X: list[list[float]] = []
    y: list[float] = []
    notes: list[str] = []
    lo = np.array([p.low for p in space.parameters])
    hi = np.array([p.high for p in space.parameters])
    for path in paths:
        try:
            contents = read_journal(path)
        except FileNotFoundError:
            raise ValueError(f"prior: journal {path!r} not found") from None
        old = Space.from_journal(contents)
        if sorted(old.names) != sorted(space.names):
            raise ValueError(
                f"prior: {path} has parameters {old.names}, this space has {space.names}"
            )
        order = [old.names.index(n) for n in space.names]
        used = outside = failed = 0
        for t in contents.finished:
            if t.status != "ok" or t.y is None:
                failed += 1
                continue
            x = np.asarray(t.x, dtype=float)[order]
            if np.any(x < lo) or np.any(x > hi):
                outside += 1
                continue
            measured = t.info.get("measured") if isinstance(t.info, dict) else None
            X.append(x.tolist())
            # A lab trial carries the value as measured: re-sign it for this space. Any other
            # (a run driven from Python) has only ``y``, already the minimizer's value.
            y.append(space.objective.sign * float(measured) if measured is not None else t.y)
            used += 1
        notes.append(
            f"{path}: {used} trials used, {failed} failed and {outside} outside the bounds left out"
        )
    return {"journals": list(paths), "X": X, "y": y, "notes": notes}


def _open(journal: str, space_path: str | None, create: bool, prior: Sequence[str] = ()) -> _Run:
    """Open (or, with ``create``, start) the run of ``journal``; call with the lab lock held."""
    exists = os.path.exists(journal) and os.path.getsize(journal) > 0
    file_space = load_space(space_path) if space_path else None
    if not exists:
        if not create or file_space is None:
            raise ValueError(
                f"journal: {journal!r} does not exist; start it with "
                f"`gaitbo suggest --space SPACE.toml --journal {journal}`"
            )
        prior_rec = _load_prior(prior, file_space)
        extra: dict[str, Any] = {}
        if prior_rec is not None and prior_rec["y"]:
            extra["prior_data"] = (np.asarray(prior_rec["X"]), np.asarray(prior_rec["y"]))
        # The lab set-up goes into the header itself, so that a journal never exists without
        # it (a kill between two records would otherwise leave one without units/direction).
        probe = _build(file_space, None, **extra)
        header = probe._header()
        rec = file_space.to_record()
        if prior_rec is not None:
            rec["prior"] = prior_rec
            for note in prior_rec["notes"]:
                print(f"gaitbo: prior data: {note}", file=sys.stderr)
        header["lab"] = rec
        Journal.create(journal, header)
        contents = read_journal(journal)
        with contextlib.redirect_stdout(sys.stderr):
            opt = BayesOpt.resume(journal, **extra)
        return _Run(opt, contents, Space.from_journal(contents))
    if prior:
        raise ValueError(
            f"prior: journal {journal!r} already exists; prior data can only seed a new journal"
        )
    contents = read_journal(journal)
    space = Space.from_journal(contents)
    if file_space is not None:
        if not _same_space(file_space, space):
            raise ValueError(
                f"space: {file_space.source} (parameters {file_space.names}, bounds "
                f"{file_space.bounds}, {file_space.objective.direction}) differs from the one "
                f"{journal} was recorded with ({space.names}, {space.bounds}, "
                f"{space.objective.direction}); start a new journal (see docs/robot.md)"
            )
        new_rec = file_space.to_record()
        keys = ("parameters", "objective")
        if contents.lab is None or any(new_rec[k] != contents.lab.get(k) for k in keys):
            # Units, descriptions or runs changed (or a Python-made journal gets its lab set-up).
            if contents.lab is not None and "prior" in contents.lab:
                new_rec["prior"] = contents.lab["prior"]
            Journal(journal).lab(new_rec)
            contents = read_journal(journal)
            space = Space.from_journal(contents)
    overrides: dict[str, Any] = {}
    prior_rec = (contents.lab or {}).get("prior")
    if prior_rec and prior_rec.get("y"):
        overrides["prior_data"] = (np.asarray(prior_rec["X"]), np.asarray(prior_rec["y"]))
    # BayesOpt prints read warnings (e.g. a torn last line) to stdout; keep stdout for results.
    with contextlib.redirect_stdout(sys.stderr):
        opt = BayesOpt.resume(journal, **overrides)
    return _Run(opt, contents, space)


def _new_trials(run: _Run, journal: str, n: int) -> list[Trial]:
    """Hand out ``n`` new points (pending ones are taken into account, not repeated)."""
    before = {t.id for t in run.contents.trials}
    p = len(run.contents.pending)
    run.opt.ask(p + n)  # the first p are the pending trials offered again; the rest are new
    run.contents = read_journal(journal)
    return [t for t in run.contents.trials if t.id not in before]


# ---------------------------------------------------------------------------- formatting
def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _params(space: Space, x: Sequence[float]) -> dict[str, float]:
    return {n: float(v) for n, v in zip(space.names, x)}


def _param_lines(space: Space, x: Sequence[float]) -> list[str]:
    width = max(len(n) for n in space.names)
    return [
        f"{p.name:<{width}} = {_fmt(v)}{' ' + p.unit if p.unit else ''}".rstrip()
        for p, v in zip(space.parameters, x)
    ]


def _measured(space: Space, t: Trial) -> float | None:
    """A finished trial's value in the user's direction (``info.measured``, else from ``y``)."""
    if t.status != "ok" or t.y is None:
        return None
    m = t.info.get("measured") if isinstance(t.info, dict) else None
    return float(m) if m is not None else space.objective.sign * t.y


def _trial_json(space: Space, t: Trial) -> dict[str, Any]:
    return {
        "id": t.id,
        "source": t.source,
        "parameters": _params(space, t.x),
        "status": t.status,
        "value": _measured(space, t),
        "y": t.y,
        "reason": t.reason,
        "runs": (t.info or {}).get("runs"),
        "measurements": t.measurements,
        "asked": t.asked,
        "told": t.told,
    }


def _recommendation(run: _Run) -> dict[str, Any] | None:
    if run.opt._core.n_obs() == 0:
        return None
    x, mean, std = run.opt.recommend()
    tid = None
    for t in run.contents.finished:
        if np.array_equal(np.asarray(t.x, dtype=float), x):
            tid = t.id
            break
    return {
        "trial": tid,
        "parameters": _params(run.space, x),
        "mean": run.space.objective.sign * mean,
        "std": std,
        "direction": run.space.objective.direction,
    }


def _rec_lines(run: _Run, rec: dict[str, Any] | None) -> list[str]:
    obj = run.space.objective
    if rec is None:
        return ["recommendation: none yet (no finished trial)"]
    where = f"trial {rec['trial']}" if rec["trial"] is not None else "a prior-data point"
    unit = f" {obj.unit}" if obj.unit else ""
    head = (
        f"recommendation ({where}): {obj.name} {rec['mean']:.4g} +/- {rec['std']:.2g}{unit}"
        f" (posterior mean +/- std, {obj.direction})"
    )
    return [head] + [
        "  " + line for line in _param_lines(run.space, list(rec["parameters"].values()))
    ]


def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


# ---------------------------------------------------------------------------- suggest
def cmd_suggest(args: argparse.Namespace) -> int:
    """Print the trial to run next: the pending one if there is one, else a new one."""
    if args.batch is not None and args.batch < 1:
        raise ValueError(f"--batch: need an integer >= 1, got {args.batch}")
    with _locked(args.journal):
        run = _open(args.journal, args.space, create=True, prior=args.prior or ())
        n_new = args.batch if args.batch is not None else (1 if args.new else 0)
        pending = run.contents.pending
        if n_new == 0 and pending:
            shown, new = pending, False
        else:
            shown, new = _new_trials(run, args.journal, max(n_new, 1)), True
    obj = run.space.objective
    if args.json:
        _print_json(
            {
                "journal": args.journal,
                "new": new,
                "trials": [
                    {"id": t.id, "source": t.source, "parameters": _params(run.space, t.x)}
                    for t in shown
                ],
                "objective": {"name": obj.name, "unit": obj.unit, "runs": obj.runs},
            }
        )
        return 0
    for k, t in enumerate(shown):
        if k:
            print()
        state = "new" if new else "pending, not yet observed"
        print(f"# trial {t.id} ({t.source}, {state})")
        for line in _param_lines(run.space, t.x):
            print(line)
    runs = f"{obj.runs} runs, " if obj.runs > 1 else ""
    print(
        f"# measure {obj.label()} ({runs}{obj.direction}), then: gaitbo observe --journal "
        f"{args.journal} {'--runs V1 V2 ...' if obj.runs > 1 else '--value V'}"
    )
    return 0


# ---------------------------------------------------------------------------- observe
def _finite(name: str, v: float) -> float:
    if not math.isfinite(v):
        raise ValueError(f"{name}: need a finite number, got {v!r} (a failed trial is --failed)")
    return float(v)


def _parse_info(items: Sequence[str] | None) -> dict[str, Any]:
    info: dict[str, Any] = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--info: need KEY=VALUE, got {item!r}")
        try:
            info[key] = float(raw)
        except ValueError:
            info[key] = raw
    return info


def _tell(
    run: _Run,
    t: Trial,
    value: float | None,
    runs: list[float] | None,
    failed: bool,
    reason: str | None,
    extra: dict[str, Any] | None = None,
) -> None:
    """Record trial ``t``'s result: ``value`` in the user's direction, or a failure."""
    obj = run.space.objective
    info: dict[str, Any] = {"objective": obj.name, "unit": obj.unit, "direction": obj.direction}
    if runs is not None:
        info["runs"] = runs
    if value is not None:
        info["measured"] = value
    info.update(extra or {})
    y = None if failed or value is None else obj.sign * value
    run.opt.tell(t.x, y, failed=failed, reason=reason if failed else None, info=info)


def cmd_observe(args: argparse.Namespace) -> int:
    """Record the result of the oldest pending trial (or ``--id``)."""
    if args.value is not None and args.runs is not None:
        raise ValueError("give --value or --runs, not both")
    if args.failed and args.value is not None:
        raise ValueError(
            "a failed trial has no value; give --runs for runs measured before it failed"
        )
    if not args.failed and args.value is None and args.runs is None:
        raise ValueError("give --value V, --runs V1 V2 ..., or --failed")
    if args.reason is not None and not args.failed:
        raise ValueError("--reason goes with --failed")
    runs = None if args.runs is None else [_finite("--runs", v) for v in args.runs]
    value = None
    if args.value is not None:
        value = _finite("--value", args.value)
    elif runs is not None and not args.failed:
        value = float(np.mean(runs))
    extra = _parse_info(args.info)
    with _locked(args.journal):
        run = _open(args.journal, None, create=False)
        pending = run.contents.pending
        if args.id is not None:
            matches = [t for t in run.contents.trials if t.id == args.id]
            if not matches:
                raise ValueError(f"--id: no trial {args.id} in {args.journal}")
            t = matches[0]
            if t.finished:
                raise ValueError(
                    f"--id: trial {args.id} already has a result ({t.status}); "
                    "nothing recorded (see `gaitbo status`)"
                )
        elif not pending:
            raise ValueError(
                f"no pending trial in {args.journal}; run `gaitbo suggest --journal "
                f"{args.journal}` first (nothing recorded)"
            )
        else:
            t = pending[0]
        obj = run.space.objective
        if runs is not None and len(runs) != obj.runs:
            print(
                f"gaitbo observe: note: {len(runs)} runs given, the space asks for {obj.runs}",
                file=sys.stderr,
            )
        reason = (args.reason or "failed") if args.failed else None
        _tell(run, t, value, runs, args.failed, reason, extra)
        run.contents = read_journal(args.journal)
        rec = _recommendation(run)
    done = [x for x in run.contents.trials if x.id == t.id][0]
    if args.json:
        _print_json({"trial": _trial_json(run.space, done), "recommendation": rec})
        return 0
    unit = f" {obj.unit}" if obj.unit else ""
    if args.failed:
        print(f"trial {t.id}: recorded as failed ({done.reason})")
    else:
        assert value is not None
        print(f"trial {t.id}: recorded {obj.name} = {_fmt(value)}{unit}")
    print(_rec_lines(run, rec)[0] + "; `gaitbo status` shows its parameters")
    return 0


# ---------------------------------------------------------------------------- status
def _status_word(space: Space, t: Trial) -> str:
    if t.status == "failed":
        return f"failed ({t.reason})" if t.reason else "failed"
    if t.status == "pending":
        ok = len(t.measurements)
        return f"pending ({ok}/{space.objective.runs} runs)" if ok else "pending"
    return "ok"


def cmd_status(args: argparse.Namespace) -> int:
    """Print the table of trials and the current recommendation."""
    with _locked(args.journal):
        run = _open(args.journal, None, create=False)
        rec = _recommendation(run)
    space, obj = run.space, run.space.objective
    trials = run.contents.trials
    if args.json:
        _print_json(
            {
                "journal": args.journal,
                "parameters": [
                    {"name": p.name, "low": p.low, "high": p.high, "unit": p.unit}
                    for p in space.parameters
                ],
                "objective": {
                    "name": obj.name,
                    "unit": obj.unit,
                    "direction": obj.direction,
                    "runs": obj.runs,
                },
                "trials": [_trial_json(space, t) for t in trials],
                "n_finished": len(run.contents.finished),
                "n_pending": len(run.contents.pending),
                "n_prior": len(((run.contents.lab or {}).get("prior") or {}).get("y", [])),
                "recommendation": rec,
                "warnings": run.contents.warnings,
            }
        )
        return 0
    header = ["id", "source"] + [
        f"{p.name} [{p.unit}]" if p.unit else p.name for p in space.parameters
    ]
    header += [obj.label(), "status"]
    rows = []
    for t in trials:
        v = _measured(space, t)
        rows.append(
            [str(t.id), t.source]
            + [_fmt(x) for x in t.x]
            + ["" if v is None else _fmt(v), _status_word(space, t)]
        )
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    print(
        f"journal {args.journal}: {len(run.contents.finished)} finished, "
        f"{len(run.contents.pending)} pending; {obj.label()}, {obj.direction}, "
        f"{obj.runs} run{'s' if obj.runs != 1 else ''} per trial"
    )
    for r in [header, *rows]:
        print(
            "  ".join(
                c.rjust(w) if i >= 2 and i < len(r) - 1 else c.ljust(w)
                for i, (c, w) in enumerate(zip(r, widths))
            ).rstrip()
        )
    for line in _rec_lines(run, rec):
        print(line)
    for w in run.contents.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return 0


# ---------------------------------------------------------------------------- session
class _Quit(Exception):
    """The operator asked to stop (``q``)."""


def _ask(prompt: str) -> str:
    sys.stdout.flush()
    return input(prompt).strip()


def _session_trial(journal: str, t_id: int, space: Space) -> str:
    """Run the prompts of one trial; returns ``"done"``, or raises _Quit / EOFError."""
    obj = space.objective
    unit = f" [{obj.unit}]" if obj.unit else ""
    while True:
        with _locked(journal):
            contents = read_journal(journal)
        t = next(x for x in contents.trials if x.id == t_id)
        if t.finished:
            return "elsewhere"
        ok = [m["value"] for m in t.measurements if m["status"] == "ok"]
        bad = [m for m in t.measurements if m["status"] != "ok"]
        if bad or len(t.measurements) >= obj.runs:
            break  # all runs are in (or one failed): record the trial below
        k = len(t.measurements) + 1
        answer = _ask(f"run {k}/{obj.runs} {obj.name}{unit} (f = failed, s = skip, q = quit): ")
        word = answer.split(maxsplit=1)[0].lower() if answer else ""
        if not answer:
            continue
        if word in ("q", "quit", "exit"):
            raise _Quit
        if word in ("s", "skip"):
            with _locked(journal):
                run = _open(journal, None, create=False)
                t = next(x for x in run.contents.trials if x.id == t_id)
                if t.finished:
                    return "elsewhere"
                _tell(run, t, None, ok, True, "skipped by the operator")
            print(f"trial {t_id}: skipped (recorded as failed)")
            return "done"
        if word in FAILED_WORDS:
            rest = answer.split(maxsplit=1)[1] if " " in answer else ""
            reason = rest or ("fell" if word == "fell" else "failed")
            with _locked(journal):
                contents = read_journal(journal)
                t = next(x for x in contents.trials if x.id == t_id)
                if t.finished:
                    return "elsewhere"
                Journal(journal).measurement(t_id, k, None, status="failed", reason=reason)
            continue
        try:
            value = float(answer)
            if not math.isfinite(value):
                raise ValueError
        except ValueError:
            print(
                f"  not a number: {answer!r}; enter the measured {obj.name}, "
                "or f = failed run, s = skip trial, q = quit"
            )
            continue
        with _locked(journal):
            contents = read_journal(journal)
            t = next(x for x in contents.trials if x.id == t_id)
            if t.finished:
                return "elsewhere"
            if len(t.measurements) + 1 != k:
                continue  # another terminal recorded this run meanwhile: ask again
            Journal(journal).measurement(t_id, k, value)
    # All runs in (or a failed one): record the trial's result.
    with _locked(journal):
        run = _open(journal, None, create=False)
        t = next(x for x in run.contents.trials if x.id == t_id)
        if t.finished:
            return "elsewhere"
        ok = [m["value"] for m in t.measurements if m["status"] == "ok"]
        bad = [m for m in t.measurements if m["status"] != "ok"]
        if bad:
            reason = f"run {bad[0]['run']}: {bad[0]['reason'] or 'failed'}"
            _tell(run, t, None, ok, True, reason)
            print(f"trial {t_id}: recorded as failed ({reason})")
        else:
            mean = float(np.mean(ok))
            _tell(run, t, mean, ok, False, None)
            runs = ", ".join(_fmt(v) for v in ok)
            print(
                f"trial {t_id}: {obj.name} = {_fmt(mean)}{' ' + obj.unit if obj.unit else ''}"
                f" (mean of {runs})"
            )
    return "done"


def cmd_session(args: argparse.Namespace) -> int:
    """Interactive loop: suggest, ask the operator for every run, record, repeat."""
    if args.trials is not None and args.trials < 1:
        raise ValueError(f"--trials: need an integer >= 1, got {args.trials}")
    with _locked(args.journal):
        run = _open(args.journal, args.space, create=True, prior=args.prior or ())
    space, obj = run.space, run.space.objective
    print(
        f"gaitbo session: journal {args.journal}; {obj.label()}, {obj.direction}, {obj.runs} "
        f"run{'s' if obj.runs != 1 else ''} per trial. Every answer is saved as you type it; "
        "close the terminal or press Ctrl-C at any time and run the same command to go on."
    )
    done = 0
    status = 0
    try:
        while args.trials is None or done < args.trials:
            with _locked(args.journal):
                run = _open(args.journal, None, create=False)
                pending = run.contents.pending
                t = pending[0] if pending else _new_trials(run, args.journal, 1)[0]
            print()
            resumed = ", resumed" if t.measurements else ""
            print(f"# trial {t.id} ({t.source}{resumed})")
            for line in _param_lines(space, t.x):
                print(line)
            for m in t.measurements:
                v = _fmt(m["value"]) if m["value"] is not None else f"failed ({m['reason']})"
                print(f"run {m['run']}/{obj.runs}: {v} (recorded earlier)")
            outcome = _session_trial(args.journal, t.id, space)
            if outcome == "elsewhere":
                print(f"trial {t.id} was recorded by another command; moving on")
                continue
            done += 1
            with _locked(args.journal):
                run = _open(args.journal, None, create=False)
            for line in _rec_lines(run, _recommendation(run)):
                print(line)
    except _Quit:
        pass
    except EOFError:
        print()
        print("gaitbo session: input closed")
    except KeyboardInterrupt:
        print()
        status = 130
    with _locked(args.journal):
        contents = read_journal(args.journal)
    partial = [t for t in contents.pending if t.measurements]
    print(
        f"gaitbo session: {done} trial{'s' if done != 1 else ''} recorded in this session, "
        f"{len(contents.finished)} in the journal; everything is saved."
    )
    for t in partial:
        print(
            f"trial {t.id} has {len(t.measurements)} of {obj.runs} runs; the next session "
            "starts at the next run."
        )
    return status


# ---------------------------------------------------------------------------- parsers
def add_parsers(subparsers: Any) -> None:
    """Register ``suggest``, ``observe``, ``status`` and ``session`` on ``subparsers`` (the
    object returned by ``ArgumentParser.add_subparsers``)."""
    jhelp = "journal file (JSON lines), created by the first suggest/session"
    p = subparsers.add_parser(
        "suggest", help="print the parameters to try next (recorded as pending)"
    )
    p.add_argument("--space", help="space file (TOML); needed to start a journal")
    p.add_argument("--journal", required=True, help=jhelp)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--new", action="store_true", help="hand out a new trial even if one is pending")
    g.add_argument("--batch", type=int, metavar="N", help="hand out N new trials at once")
    p.add_argument(
        "--prior",
        nargs="+",
        metavar="JOURNAL",
        help="seed a new journal with the finished trials of earlier journals",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_suggest)

    p = subparsers.add_parser("observe", help="record the measured result of a pending trial")
    p.add_argument("--journal", required=True, help=jhelp)
    p.add_argument("--value", type=float, help="the measured value (the user's direction)")
    p.add_argument(
        "--runs",
        type=float,
        nargs="+",
        metavar="V",
        help="the values of the runs (their mean is the trial's value)",
    )
    p.add_argument("--failed", action="store_true", help="the trial failed (no value)")
    p.add_argument("--reason", help="why it failed (with --failed), e.g. 'fell'")
    p.add_argument("--id", type=int, help="trial id (default: the oldest pending trial)")
    p.add_argument(
        "--info",
        nargs="+",
        metavar="KEY=VALUE",
        help="other measured criteria kept in the journal, e.g. energy=12.5",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_observe)

    p = subparsers.add_parser("status", help="table of trials and the current recommendation")
    p.add_argument("--journal", required=True, help=jhelp)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_status)

    p = subparsers.add_parser("session", help="interactive loop: the operator types each run")
    p.add_argument("--space", help="space file (TOML); needed to start a journal")
    p.add_argument("--journal", required=True, help=jhelp)
    p.add_argument("--trials", type=int, metavar="N", help="stop after N trials (default: ask)")
    p.add_argument(
        "--prior",
        nargs="+",
        metavar="JOURNAL",
        help="seed a new journal with the finished trials of earlier journals",
    )
    p.set_defaults(func=cmd_session)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one lab command (``suggest``, ``observe``, ``status``, ``session``); exit status.

    ``gaitbo.cli`` registers the same commands with :func:`add_parsers`; this entry point is
    for tests and for ``python -m gaitbo.lab``.
    """
    parser = argparse.ArgumentParser(prog="gaitbo", description="Tune a real robot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    add_parsers(sub)
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileExistsError) as exc:
        print(f"gaitbo {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"gaitbo {args.command}: interrupted; everything recorded so far is kept",
            file=sys.stderr,
        )
        return 130
    except BrokenPipeError:  # e.g. `gaitbo status | head`: the reader left; nothing is lost
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
