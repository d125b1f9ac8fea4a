"""Tuning a real robot: the ask/tell loop across processes, across a day, with a person in it.

Six commands share one journal (see ``docs/robot.md`` for the guide):

``gaitbo suggest --space space.toml --journal trials.jsonl``
    Print the parameters to try next (and record them as a *pending* trial). While a trial is
    pending, ``suggest`` prints that trial again; ``--new`` / ``--batch N`` hand out more.
``gaitbo observe --journal trials.jsonl --value V`` (or ``--runs V1 V2 V3``, or ``--failed``)
    Record the measured result of the oldest pending trial (or ``--id K``). Runs a session
    recorded for that trial before are merged with the given ones. ``--falls K/M``: K of the
    M runs fell (the fall model of :class:`gaitbo.BayesOpt` learns from it).
``gaitbo status --journal trials.jsonl``
    The table of trials and the current recommendation (``--json`` for scripts).
``gaitbo session --space space.toml --journal trials.jsonl``
    Interactive: asks the operator for every run of every trial at a prompt and records each
    answer the moment it is typed; closing the terminal at any point loses nothing. When the
    space file's ``[falls]`` has ``ask = true``, it also asks after each run whether the
    robot fell (one key; ``--no-falls`` switches the question off).
``gaitbo retract --journal trials.jsonl --id K`` / ``gaitbo amend --journal ... --id K --value V``
    Append-only corrections: the trial's result is withdrawn or replaced; ``status`` and the
    model use the corrected data, the original records stay in the journal.

A space file's ``[falls]`` table also names gaits known to walk (``[[falls.safe]]``, one value
per parameter by name): the ``safe_points`` setting of a new journal, evaluated first.
``status`` shows the falls so far and, once trials reported falls, the fall model's P(fall)
per run of each trial, of the next suggestion and of the recommendation.

Values are entered in the user's direction (``maximize`` a walking speed): the journal's ``y``
is the value the minimizer sees (negated for ``maximize``), ``info.measured`` the value as
entered, ``info.runs`` the individual runs. Numbers are read strictly: ``1_0``, ``0,5``,
``0x1``, non-ASCII digits, ``nan`` and ``inf`` are refused, with the reason.

Several commands may work on one journal at once. Every read-modify-write holds an exclusive
lock on ``<journal>.lock``, so no trial is handed out or recorded twice. A session *claims*
the trial it shows (a ``claim`` record with its owner ``host:pid``): another session, a
``suggest`` or an ``observe`` without ``--id`` leaves it alone, and ``observe --id`` on it is
refused (exit 4) unless ``--force``. The claim ends when the trial is recorded or the session
stops; a claim whose process is gone (same host, pid not running) is released by the next
command that meets it, with a message.

Exit status of every ``gaitbo`` command (these and the others: :func:`run_command` runs each):

====  ===================================================================================
0     success
1     internal error (a bug: the one-line message names the exception)
2     bad input: a bad flag, value, space file or request (e.g. no pending trial)
3     journal or file problem: the journal is missing, empty, not a journal, damaged,
      unreadable or unwritable, or another file the command reads or writes cannot be used
      (e.g. ``--out`` names an existing file)
4     in use: the trial is claimed by a running session (``observe --id K --force``
      records it anyway), or a Python run (``minimize``) holds the journal
130   interrupted (Ctrl-C); everything recorded so far is kept
141   the output pipe was closed (e.g. ``gaitbo status | head``); nothing is lost
====  ===================================================================================

Errors are one line on stderr, ``gaitbo COMMAND: error: ...`` (no traceback); when a
command that records (``observe``, ``amend``, ``retract``) fails before writing, the line
ends with ``(nothing recorded)``. Warnings (a torn last line, ...) are one line each,
``gaitbo COMMAND: warning: ...``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import socket
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitbo._bayesopt import BayesOpt, Config
from gaitbo.journal import Contents, Journal, JournalError, JournalInUseError, Trial, read_journal

try:  # POSIX advisory locks; absent on Windows, where a single operator is assumed.
    import fcntl as _fcntl
except ImportError:  # pragma: no cover
    _fcntl = None

__all__ = [
    "EXIT_OK",
    "EXIT_ERROR",
    "EXIT_USAGE",
    "EXIT_JOURNAL",
    "EXIT_IN_USE",
    "EXIT_INTERRUPTED",
    "EXIT_PIPE",
    "RESERVED_INFO_KEYS",
    "InUseError",
    "Objective",
    "Parameter",
    "Space",
    "add_parsers",
    "cmd_amend",
    "cmd_observe",
    "cmd_retract",
    "cmd_session",
    "cmd_status",
    "cmd_suggest",
    "load_space",
    "main",
    "parse_falls",
    "parse_integer",
    "parse_number",
    "parse_space",
    "run_command",
]

#: Exit status: success.
EXIT_OK = 0
#: Exit status: internal error (a bug).
EXIT_ERROR = 1
#: Exit status: bad input (flag, value, space file, request).
EXIT_USAGE = 2
#: Exit status: the journal is missing, empty, not a journal, damaged or unreadable, or another
#: file the command reads or writes cannot be used.
EXIT_JOURNAL = 3
#: Exit status: the trial is claimed by a running session.
EXIT_IN_USE = 4
#: Exit status: interrupted (Ctrl-C).
EXIT_INTERRUPTED = 130
#: Exit status: the output pipe was closed by its reader.
EXIT_PIPE = 141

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
    "fall_model": (str,),
    "fall_weight": (bool,),
    "max_fall_risk": (int, float),
    "fall_prior_risk": (int, float),
    "recommend_fall_risk": (int, float),
}
DIRECTIONS = ("maximize", "minimize")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
#: Answers of the session prompt that mean "this run failed" (optionally followed by a reason).
FAILED_WORDS = ("f", "fail", "failed", "fell")
#: ``info`` keys a lab trial's result carries itself (and the journal's own field names):
#: ``--info`` cannot set them, so extra criteria never overwrite the trial's own data.
RESERVED_INFO_KEYS: dict[str, str] = {
    "measured": "the value as entered",
    "runs": "the runs of the trial",
    "direction": "the objective's direction",
    "objective": "the objective's name",
    "unit": "the objective's unit",
    **{
        k: "a field of the journal's records"
        for k in (
            "type",
            "id",
            "x",
            "y",
            "status",
            "reason",
            "info",
            "duration",
            "source",
            "time",
            "run",
            "value",
            "owner",
        )
    },
}


class InUseError(RuntimeError):
    """The trial (or journal) is being used by another running command (exit status 4)."""


# ---------------------------------------------------------------------------- numbers
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def parse_number(text: str, what: str = "value") -> float:
    """``text`` as a finite float, read strictly (surrounding spaces are ignored).

    Python's ``float`` also accepts ``1_0`` (as 10), non-ASCII digits, ``nan`` and
    ``infinity``; a measurement typed at a robot must not be read as something else, so these
    raise ``ValueError`` naming ``what``, the text and the reason. Decimal commas (``0,5``)
    and hexadecimal are refused too.
    """
    s = text.strip()
    if not s:
        raise ValueError(f"{what}: empty; need a number")
    if "_" in s:
        raise ValueError(
            f"{what}: {text!r} contains '_'; type the number without it (Python would read "
            f"'1_0' as 10, which may not be what was meant)"
        )
    if "," in s and _NUMBER.fullmatch(s.replace(",", ".", 1)):
        raise ValueError(
            f"{what}: {text!r} has a decimal comma; use a point ({s.replace(',', '.', 1)})"
        )
    if not _NUMBER.fullmatch(s):
        if s.lower().lstrip("+-") in ("nan", "inf", "infinity"):
            raise ValueError(f"{what}: need a finite number, got {text!r}")
        raise ValueError(f"{what}: not a number: {text!r}")
    v = float(s)
    if not math.isfinite(v):
        raise ValueError(f"{what}: {text!r} is too large to be a finite number")
    return v


def parse_integer(text: str, what: str = "value") -> int:
    """``text`` as an int, read strictly: ASCII digits with an optional sign (surrounding
    spaces ignored). Python's ``int`` also accepts ``1_0`` (as 10) and non-ASCII digits
    (``"١"`` as 1); a trial id must not be read as another one, so these raise ``ValueError``
    naming ``what`` and the text."""
    s = text.strip()
    if re.fullmatch(r"[+-]?[0-9]+", s):
        return int(s)
    why = " (contains '_')" if "_" in s else ""
    raise ValueError(f"{what}: not an integer: {text!r}{why}")


_FALLS = re.compile(r"([0-9]+)/([0-9]+)")


def parse_falls(text: str, what: str = "--falls") -> tuple[int, int]:
    """``text`` as a fall count ``K/M`` (K of M runs fell): ASCII digits, ``0 <= K <= M``,
    ``M >= 1`` (surrounding spaces ignored); ``ValueError`` naming ``what`` and the text."""
    m = _FALLS.fullmatch(text.strip())
    if m is None:
        raise ValueError(
            f"{what}: need K/M (K of M runs fell, e.g. 1/3 for one fall in three runs), "
            f"got {text!r}"
        )
    k, n = int(m[1]), int(m[2])
    if n < 1:
        raise ValueError(f"{what}: {text!r} counts no runs; M must be at least 1")
    if k > n:
        raise ValueError(f"{what}: {text!r} has more falls than runs; need K <= M")
    return k, n


def _integer_arg(text: str) -> int:
    """argparse ``type=`` for trial ids and counts (``parse_integer``)."""
    try:
        return parse_integer(text, "value")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("value: ")) from None


def _number_arg(text: str) -> float:
    """argparse ``type=`` for measured values (``parse_number``)."""
    try:
        return parse_number(text, "value")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("value: ")) from None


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
    """A parsed space file: parameters (in file order), the objective, optimizer settings
    (known safe gaits as ``safe_points``), and whether the session asks about falls."""

    parameters: tuple[Parameter, ...]
    objective: Objective
    optimizer: dict[str, Any] = field(default_factory=dict)
    source: str = "space.toml"
    #: ``[falls] ask``: the robot can fall, so ``gaitbo session`` asks after each run whether
    #: it fell (default ``False``: no question, as for a robot without a notion of falling).
    ask_falls: bool = False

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
        } | ({"falls": {"ask": True}} if self.ask_falls else {})

    @classmethod
    def from_journal(cls, contents: Contents) -> Space:
        """The space a journal was recorded with: its ``lab`` set-up, else its header (then the
        objective is an unnamed minimization with one run per trial, as for Python runs).

        Raises :class:`gaitbo.journal.JournalError` naming the line of a malformed set-up.
        """
        header_space = contents.header.get("space") or {}
        bounds = header_space.get("bounds") or []
        names = list(header_space.get("names") or [f"x{i}" for i in range(len(bounds))])
        lab = contents.lab
        if lab is None:
            params = tuple(Parameter(n, float(lo), float(hi)) for n, (lo, hi) in zip(names, bounds))
            return cls(params, Objective(), {}, source="")
        try:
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
            ask_falls = (lab.get("falls") or {}).get("ask", False)
            if not isinstance(ask_falls, bool):
                raise ValueError(f"falls.ask is {ask_falls!r}, not true or false")
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise JournalError(
                contents.path or "?",
                contents.lab_line,
                f"the lab set-up (parameters, objective) is malformed: {type(exc).__name__}: {exc}",
            ) from None
        if obj.direction not in DIRECTIONS or obj.runs < 1 or [p.name for p in params] != names:
            raise JournalError(
                contents.path or "?",
                contents.lab_line,
                f"the lab set-up does not match the header: parameters "
                f"{[p.name for p in params]} (header {names}), direction {obj.direction!r}, "
                f"runs {obj.runs}",
            )
        return cls(params, obj, {}, source=str(lab.get("space_file", "")), ask_falls=ask_falls)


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
    top = _check_keys(source, data, ("parameters", "objective", "optimizer", "falls"))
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
    if isinstance(top.get("optimizer"), dict) and "safe_points" in top["optimizer"]:
        raise ValueError(
            f"{where}: safe_points = {top['optimizer']['safe_points']!r}: name the known safe "
            "gaits as [[falls.safe]] tables instead, one value per parameter by name"
        )
    opt = dict(_check_keys(where, top.get("optimizer", {}), list(OPTIMIZER_KEYS)))
    for key, value in opt.items():
        types = OPTIMIZER_KEYS[key]
        if (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
            kind = " or ".join("true or false" if t is bool else t.__name__ for t in types)
            raise ValueError(f"{where}: {key} must be {kind}, got {value!r}")
    if opt.get("on_error") == "raise":
        raise ValueError(
            f"{where}: on_error = 'raise' would stop the lab loop at the first failed trial; "
            "use 'penalize' (default) or 'skip'"
        )
    ask_falls, safe = _parse_falls_table(source, top.get("falls", {}), params)
    if safe:
        opt["safe_points"] = safe
    space = Space(tuple(params), objective, opt, source=source, ask_falls=ask_falls)
    _build(space, journal=None)  # let BayesOpt check the optimizer values now, with the file named
    return space


def _parse_falls_table(
    source: str, table: Any, params: Sequence[Parameter]
) -> tuple[bool, list[list[float]]]:
    """``[falls]`` of a space file: ``(ask, safe points)``. ``ask`` makes ``gaitbo session``
    ask after each run whether the robot fell; each ``[[falls.safe]]`` table is a gait known
    to walk, one value per parameter by name, inside the bounds (the ``safe_points``
    setting, in parameter order)."""
    where = f"{source} [falls]"
    falls = _check_keys(where, table, ("ask", "safe"))
    ask = falls.get("ask", False)
    if not isinstance(ask, bool):
        raise ValueError(f"{where}: ask must be true or false, got {ask!r}")
    safe = falls.get("safe", [])
    if not isinstance(safe, list) or not all(isinstance(p, dict) for p in safe):
        raise ValueError(
            f"{where}: safe must be [[falls.safe]] tables (a known safe gait each, one value "
            f"per parameter by name, e.g. {params[0].name} = {params[0].low!r}), got {safe!r}"
        )
    names = [p.name for p in params]
    points: list[list[float]] = []
    for k, point in enumerate(safe, 1):
        at = f"{source} [[falls.safe]] table {k}"
        _check_keys(at, point, names)
        missing = [n for n in names if n not in point]
        if missing:
            raise ValueError(
                f"{at}: missing {', '.join(missing)}; a safe gait gives every parameter a value"
            )
        for p in params:
            v = point[p.name]
            if not _is_number(v) or not math.isfinite(v):
                raise ValueError(f"{at}: {p.name} must be a finite number, got {v!r}")
            if not p.low <= v <= p.high:
                raise ValueError(
                    f"{at}: {p.name} = {v!r} is outside its bounds [{p.low!r}, {p.high!r}]"
                )
        points.append([float(point[n]) for n in names])
    return ask, points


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


_BOMS = (
    (b"\xff\xfe\x00\x00", "UTF-32LE"),
    (b"\x00\x00\xfe\xff", "UTF-32BE"),
    (b"\xff\xfe", "UTF-16LE"),
    (b"\xfe\xff", "UTF-16BE"),
)


def load_space(path: str | os.PathLike[str]) -> Space:
    """Read and validate a space file (TOML); ``ValueError`` naming the key and the value."""
    p = os.fspath(path)
    tomllib = _toml_module()
    try:
        with open(p, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ValueError(f"space: file {p!r} not found") from None
    except IsADirectoryError:
        raise ValueError(f"space: {p!r} is a directory, not a space file") from None
    except OSError as exc:
        raise ValueError(f"space: cannot read {p!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        with open(p, "rb") as fh:
            head = fh.read(4)
        enc = next((name for bom, name in _BOMS if head.startswith(bom)), None)
        what = f"is {enc} text" if enc else f"is not UTF-8 text ({exc.reason} at byte {exc.start})"
        raise ValueError(f"space: {p} {what}; save it as UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        hint = ""
        with contextlib.suppress(OSError):
            with open(p, "rb") as fh:
                if fh.read(16).lstrip().startswith(b'{"type":'):
                    hint = " (it looks like a journal: pass it as --journal)"
        raise ValueError(f"space: {p} is not valid TOML: {exc}{hint}") from None
    return parse_space(data, source=p)


def _build(space: Space, journal: str | None, **extra: Any) -> BayesOpt:
    try:
        return BayesOpt(
            space.bounds, names=space.names, journal=journal, **space.optimizer, **extra
        )
    except ValueError as exc:
        raise ValueError(f"{space.source} [optimizer]: {exc}") from None


# ---------------------------------------------------------------------------- the engine
def _resume(
    journal: str,
    contents: Contents,
    overrides: dict[str, Any],
    settings: dict[str, Any],
    allow_changes: bool,
    read_only: bool,
) -> BayesOpt:
    """The optimizer replayed from ``journal``, held shared (the lab commands coordinate
    among themselves, under the lab lock and with claims); ``settings`` are a space file's
    [optimizer] table, refused where they differ from the journal's unless ``allow_changes``
    (then the engine journals the change)."""
    changes = _setting_changes(contents, settings) if settings else []
    if changes and not allow_changes:
        named = {"safe_points": "safe_points (the [[falls.safe]] gaits)"}
        diff = ", ".join(f"{named.get(k, k)}: {old!r} in the journal, {new!r} in the space file"
                         for k, old, new in changes)  # fmt: skip
        raise ValueError(
            f"space: the [optimizer] settings differ from those {journal} was recorded with "
            f"({diff}); put them back, or pass --allow-changes to continue with the new ones "
            "(the change is recorded in the journal)"
        )
    kw: dict[str, Any] = dict(overrides)
    if read_only:
        kw["read_only"] = True
    else:
        kw["exclusive"] = False
    if changes:
        kw.update({k: settings[k] for k, _old, _new in changes}, allow_changes=True)
    with warnings.catch_warnings(), contextlib.redirect_stdout(sys.stderr):
        # The lab prints the journal's read warnings itself (one line each).
        warnings.filterwarnings("ignore", message="gaitbo: ", category=RuntimeWarning)
        try:
            return BayesOpt.resume(journal, **kw)
        except RuntimeError as exc:
            # An exclusive run (minimize) holds the journal. The engine's hold raises a plain
            # RuntimeError with this wording until it raises JournalInUseError.
            if isinstance(exc, JournalInUseError) or " is in use by " in str(exc):
                raise InUseError(str(exc)) from None
            raise


def _setting_changes(contents: Contents, settings: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """``(name, journal's value, space file's value)`` for each setting that differs: the
    journal's settings are its header's with its ``config`` records applied."""
    header = contents.header
    try:
        cfg = Config.from_journal(header.get("config") or {}, int(header.get("config_version", 1)))
        for rec in contents.config_changes:
            cfg = cfg.replace(**{k: new for k, (_old, new) in rec["changes"].items()})
    except ValueError as exc:
        raise JournalError(contents.path or "?", 1, f"header settings: {exc}") from None
    return [tuple(d) for d in cfg.diff(cfg.replace(**settings))]


def _tell(
    run: _Run,
    t: Trial,
    value: float | None,
    runs: list[float] | None,
    failed: bool,
    reason: str | None,
    extra: dict[str, Any] | None = None,
    falls: tuple[int, int] | None = None,
) -> None:
    """Record trial ``t``'s result: ``value`` in the user's direction, or a failure; ``falls``
    ``(k, m)``: k of m runs fell (``None``: not reported)."""
    info = _result_info(run.space.objective, value, runs, extra)
    y = None if failed or value is None else run.space.objective.sign * value
    run.opt.tell(
        t.x, y, id=t.id, failed=failed, reason=reason if failed else None, info=info, falls=falls
    )
    _WROTE[0] = True


def _session_falls(t: Trial) -> tuple[int, int]:
    """``(k, m)`` of a pending trial's recorded runs: k fell, m have a fall answer."""
    answered = [m["fell"] for m in t.measurements if m.get("fell") is not None]
    return sum(answered), len(answered)


def _merge_falls(
    t: Trial, given: tuple[int, int] | None, n_given: int | None, failed: bool
) -> tuple[int, int] | None:
    """The fall count of a trial recorded now: the session's answers for its recorded runs plus
    ``given`` (``--falls K/M``) for the ``n_given`` runs of the command line (``None`` with
    ``--value``/``--failed`` and no runs). M must equal ``n_given`` (at least it, for a failed
    trial, whose last run may have no value), so that no run is counted twice or left out."""
    ks, ms = _session_falls(t)
    if given is None:
        return (ks, ms) if ms else None
    k, m = given
    if n_given is not None and (m < n_given if failed else m != n_given):
        runs = f"{n_given} run{'s' if n_given != 1 else ''}"
        also = (
            f"; the fall answers of the {ms} runs gaitbo session recorded are added" if ms else ""
        )
        raise ValueError(
            f"--falls: '{k}/{m}' counts {m} runs, but --runs gives {runs}; --falls counts "
            f"the runs of this command (e.g. K/{n_given}){also}"
        )
    return ks + k, ms + m


def _result_info(
    obj: Objective, value: float | None, runs: list[float] | None, extra: dict[str, Any] | None
) -> dict[str, Any]:
    info: dict[str, Any] = {"objective": obj.name, "unit": obj.unit, "direction": obj.direction}
    if runs is not None:
        info["runs"] = runs
    if value is not None:
        info["measured"] = value
    info.update(extra or {})
    return info


def _p_fall(opt: BayesOpt, X: Sequence[Sequence[float]]) -> list[float | None]:
    """P(fall) per run at each point of the fitted fall model; ``None`` while there is none
    (no trial reported falls, or ``fall_model = "none"``)."""
    if not len(X):
        return []
    p = opt.fall_probability(np.asarray(X, dtype=float))
    return [float(v) if math.isfinite(v) else None for v in p]


def _recommend(opt: BayesOpt) -> tuple[np.ndarray, float, float] | None:
    try:
        return opt.recommend()
    except ValueError:  # no observation yet
        return None


# ---------------------------------------------------------------------------- journal access
@contextlib.contextmanager
def _locked(journal: str, create: bool = False) -> Iterator[None]:
    """Hold the exclusive lab lock of ``journal`` (``<journal>.lock``, never deleted).

    Without ``create``, a journal that does not exist is an error before anything (the lock
    file, a folder) is created.
    """
    if not create and not os.path.exists(journal):
        raise JournalError(
            journal,
            None,
            f"does not exist; start it with `gaitbo suggest --space SPACE.toml --journal "
            f"{journal}`",
        )
    parent = os.path.dirname(os.path.abspath(journal))
    if not os.path.isdir(parent):
        if os.path.exists(parent):
            raise JournalError(journal, None, f"cannot be created: {parent} is not a folder")
        os.makedirs(parent, exist_ok=True)
    if _fcntl is None:  # pragma: no cover
        yield
        return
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

    def trial(self, tid: int) -> Trial | None:
        return next((t for t in self.contents.trials if t.id == tid), None)


def _space_differences(file_space: Space, space: Space) -> tuple[list[str], list[str]]:
    """(refused, recorded): differences between a space file and a journal's set-up."""
    refused: list[str] = []
    if file_space.names != space.names or file_space.bounds != space.bounds:
        refused.append(
            f"parameters {file_space.names} with bounds {file_space.bounds} (the journal: "
            f"{space.names}, {space.bounds})"
        )
    else:
        for a, b in zip(file_space.parameters, space.parameters):
            if a.unit != b.unit:
                refused.append(
                    f"the unit of {a.name} is {a.unit!r} (the journal's values are in {b.unit!r})"
                )
    fo, jo = file_space.objective, space.objective
    if fo.direction != jo.direction:
        refused.append(
            f"direction {fo.direction!r} (the journal's values were measured to {jo.direction})"
        )
    if fo.unit != jo.unit:
        refused.append(f"objective unit {fo.unit!r} (the journal's values are in {jo.unit!r})")
    if fo.name != jo.name:
        refused.append(f"objective {fo.name!r} (the journal's values are of {jo.name!r})")
    recorded: list[str] = []
    if fo.runs != jo.runs:
        recorded.append(f"runs per trial {jo.runs} -> {fo.runs}")
    if file_space.ask_falls != space.ask_falls:
        recorded.append(f"the fall question {'on' if file_space.ask_falls else 'off'}")
    if not refused and any(
        a.description != b.description for a, b in zip(file_space.parameters, space.parameters)
    ):
        recorded.append("parameter descriptions")
    return refused, recorded


def _load_prior(paths: Sequence[str], space: Space) -> dict[str, Any] | None:
    """Finished trials of earlier journals as prior data for a new one, in the minimizer's sign
    (a lab trial's ``info.measured`` re-signed for this space's direction, else its ``y``);
    failed and retracted trials and points outside the new bounds are left out."""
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
        _report(contents.warnings)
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
            + (f", {len(contents.retracted)} retracted" if contents.retracted else "")
        )
    return {"journals": list(paths), "X": X, "y": y, "notes": notes}


def _start(journal: str, file_space: Space, prior: Sequence[str]) -> None:
    """Create ``journal`` with its header and lab set-up at once (the file appears complete:
    it is written under a temporary name and linked into place)."""
    prior_rec = _load_prior(prior, file_space)
    extra: dict[str, Any] = {}
    if prior_rec is not None and prior_rec["y"]:
        extra["prior_data"] = (np.asarray(prior_rec["X"]), np.asarray(prior_rec["y"]))
    folder, name = os.path.split(os.path.abspath(journal))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".new")
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o644 & ~umask)  # as an ordinary new file (mkstemp makes it private)
    try:
        with contextlib.redirect_stdout(sys.stderr):
            _build(file_space, tmp, exclusive=False, **extra).close()  # writes the header
        rec = file_space.to_record()
        if prior_rec is not None:
            rec["prior"] = prior_rec
            for note in prior_rec["notes"]:
                print(f"gaitbo: prior data: {note}", file=sys.stderr)
        Journal(tmp).lab(rec)
        if os.path.exists(journal):  # an empty file (checked by the caller): replace it
            os.replace(tmp, journal)
        else:
            try:
                os.link(tmp, journal)  # fails if another process created it meanwhile
            except FileExistsError:
                raise InUseError(
                    f"journal {journal} was created by another process meanwhile; run the "
                    "command again to use it"
                ) from None
            except OSError:  # no hard links on this file system; we hold the lab lock
                os.replace(tmp, journal)
    finally:
        for leftover in (tmp, tmp + ".owner"):  # the optimizer's hold file of the new name
            with contextlib.suppress(FileNotFoundError):
                os.unlink(leftover)


def _open(
    journal: str,
    space_path: str | None = None,
    *,
    create: bool = False,
    prior: Sequence[str] = (),
    allow_changes: bool = False,
    read_only: bool = False,
) -> _Run:
    """Open (or, with ``create``, start) the run of ``journal``; call with the lab lock held."""
    if os.path.isdir(journal):
        raise JournalError(journal, None, "is a directory, not a journal file")
    exists = os.path.exists(journal)
    empty = exists and os.path.getsize(journal) == 0
    file_space = load_space(space_path) if space_path else None
    start = f"`gaitbo suggest --space SPACE.toml --journal {journal}`"
    if not exists or empty:
        if not create or file_space is None:
            if empty:
                raise JournalError(
                    journal,
                    None,
                    f"is empty (0 bytes): no trial was ever recorded in it; start it with {start}",
                )
            raise JournalError(journal, None, f"does not exist; start it with {start}")
        _start(journal, file_space, prior)
    elif prior:
        raise ValueError(
            f"prior: journal {journal!r} already exists; prior data can only seed a new journal"
        )
    contents = read_journal(journal)
    _report(contents.warnings)
    space = Space.from_journal(contents)
    settings: dict[str, Any] = {}
    if file_space is not None and exists and not empty:
        refused, recorded = _space_differences(file_space, space)
        if contents.lab is None:  # a journal made from Python gets its lab set-up
            refused = [r for r in refused if r.startswith("parameters")]
            recorded = ["the lab set-up"]
        if refused:
            raise ValueError(
                f"space: {file_space.source} differs from the set-up {journal} was recorded "
                f"with: {'; '.join(refused)}. gaitbo never relabels recorded values: put the "
                "space file back, or start a new journal (--prior reuses this one's data, "
                "converted to a new direction)"
            )
        if recorded:
            new_rec = file_space.to_record()
            if contents.lab is not None and "prior" in contents.lab:
                new_rec["prior"] = contents.lab["prior"]
            Journal(journal).lab(new_rec)
            print(f"gaitbo: {file_space.source}: recorded {', '.join(recorded)}", file=sys.stderr)
            contents = read_journal(journal)
            space = Space.from_journal(contents)
        settings = dict(file_space.optimizer)
    overrides: dict[str, Any] = {}
    prior_rec = (contents.lab or {}).get("prior")
    if prior_rec and prior_rec.get("y"):
        overrides["prior_data"] = (np.asarray(prior_rec["X"]), np.asarray(prior_rec["y"]))
    opt = _resume(journal, contents, overrides, settings, allow_changes, read_only)
    if settings:
        contents = read_journal(journal)  # a config record may have been added
    return _Run(opt, contents, space)


def _new_trials(run: _Run, journal: str, n: int) -> list[Trial]:
    """Hand out ``n`` new trials (chosen knowing the pending ones, which are not repeated)."""
    known = {t.id for t in run.contents.trials}
    new: list[int] = []
    for _ in range(len(run.contents.pending) + n):  # ask() offers pending trials again first
        x = run.opt.ask()
        tid = int(x.id)
        if tid not in known:
            known.add(tid)
            new.append(tid)
            if len(new) == n:
                break
    _WROTE[0] = True
    run.contents = read_journal(journal)
    return [t for t in run.contents.trials if t.id in new]


# ---------------------------------------------------------------------------- claims
def _owner() -> str:
    """This process as a claim owner: ``host:pid``."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _pid_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    try:  # a killed process not yet reaped by its parent is a zombie: gone
        with open(f"/proc/{pid}/stat", "rb") as fh:
            return fh.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except (OSError, IndexError):
        return True


def _claim_gone(owner: str) -> bool:
    """Is ``owner``'s process certainly gone? (Only a process on this host can be checked.)"""
    host, _, pid = owner.rpartition(":")
    if host != socket.gethostname() or not pid.isdigit():
        return False
    return int(pid) != os.getpid() and not _pid_running(int(pid))


def _sort_pending(run: _Run, journal: str, me: str) -> tuple[list[Trial], list[Trial]]:
    """(free, held) pending trials. Claims of processes that are gone are released here (with
    a message); trials claimed by ``me`` count as free."""
    free: list[Trial] = []
    held: list[Trial] = []
    released = False
    for t in run.contents.pending:
        owner = t.claimed_by
        if owner is None or owner == me:
            free.append(t)
        elif _claim_gone(owner):
            Journal(journal).release(t.id, owner, by=me, reason="its process is no longer running")
            print(
                f"gaitbo: trial {t.id} was claimed by session {owner}, which is no longer "
                "running; released",
                file=sys.stderr,
            )
            released = True
            free.append(t)
        else:
            held.append(t)
    if released:
        run.contents = read_journal(journal)
        ids = {t.id for t in free}
        free = [t for t in run.contents.pending if t.id in ids]
    return free, held


def _held_message(t: Trial) -> str:
    since = f" since {t.claimed_at}" if t.claimed_at else ""
    return f"trial {t.id} is being measured by session {t.claimed_by}{since}"


# ---------------------------------------------------------------------------- formatting
def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _exact(v: float) -> str:
    """The shortest text that reads back as exactly ``v`` (what the journal holds)."""
    return repr(float(v))


def _show(v: float) -> str:
    """``v`` for a message: 6 significant digits if that is exact, else the exact value if it
    has at most 12 digits (a typed 0.1234567), else 6 digits (a mean's rounding noise)."""
    short = _fmt(v)
    if float(short) == v:
        return short
    exact = _exact(v)
    digits = len(re.sub(r"[^0-9]", "", exact.split("e")[0]).lstrip("0"))
    return exact if digits <= 12 else short


def _column(values: Sequence[float | None], tol: float = 0.0) -> list[str]:
    """Values of one table column with 6 significant digits, or as many more as it takes for
    distinct values to print differently and each to be within ``tol`` of its value (up to
    the exact value)."""
    present = [v for v in values if v is not None]
    for digits in range(6, 18):
        texts = {v: f"{v:.{digits}g}" for v in present}
        if len(set(texts.values())) == len(texts) and all(
            abs(float(t) - v) <= tol for v, t in texts.items()
        ):
            return ["" if v is None else texts[v] for v in values]
    return ["" if v is None else _exact(v) for v in values]


#: A printed parameter value is within this fraction of the parameter's range of the trial's
#: value: the operator sets what is printed, so it must be the trial (a range 1e-6 wide at
#: 1.0 needs 13 digits, not 6).
PARAMETER_PRINT_TOLERANCE = 1e-6


def _param_text(p: Parameter, v: float) -> str:
    return _column([v], PARAMETER_PRINT_TOLERANCE * (p.high - p.low))[0]


def _params(space: Space, x: Sequence[float]) -> dict[str, float]:
    return {n: float(v) for n, v in zip(space.names, x)}


def _param_lines(space: Space, x: Sequence[float]) -> list[str]:
    width = max(len(n) for n in space.names)
    return [
        f"{p.name:<{width}} = {_param_text(p, v)}{' ' + p.unit if p.unit else ''}".rstrip()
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
        "falls": list(t.falls) if t.falls is not None else None,
        "info": t.info,
        "measurements": t.measurements,
        "corrections": t.corrections,
        "claimed_by": t.claimed_by,
        "asked": t.asked,
        "told": t.told,
    }


def _recommendation(run: _Run) -> dict[str, Any] | None:
    rec = _recommend(run.opt)
    if rec is None:
        return None
    x, mean, std = rec
    # The core recommends an evaluated point: it is one of the finished trials' x, exactly.
    tid = next(
        (t.id for t in run.contents.finished if np.array_equal(np.asarray(t.x, dtype=float), x)),
        None,
    )
    return {
        "trial": tid,
        "parameters": _params(run.space, x),
        "mean": run.space.objective.sign * mean,
        "std": std,
        "direction": run.space.objective.direction,
        # P(fall) per run at the recommended gait (None without a fall model); the engine
        # recommends among the gaits with P(fall) <= fall_risk_limit, if there is any.
        "p_fall": _p_fall(run.opt, [x])[0],
        "fall_risk_limit": float(run.opt.recommend_fall_risk),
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
    p = rec.get("p_fall")
    if p is not None:
        head += f", P(fall) {_p_text(p)} per run"
        if p > rec["fall_risk_limit"]:
            head += (
                f" (no evaluated gait has P(fall) <= {rec['fall_risk_limit']:g} yet: this "
                "is the least risky one)"
            )
    return [head] + [
        "  " + line for line in _param_lines(run.space, list(rec["parameters"].values()))
    ]


def _falls_text(falls: tuple[int, int]) -> str:
    k, m = falls
    return f"falls: {k} of {m} run{'s' if m != 1 else ''} fell"


def _p_text(p: float) -> str:
    """A probability for a message: two significant digits, ``< 0.001`` near 0."""
    return "< 0.001" if p < 0.001 else f"{p:.2g}"


def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


# Per command (one per process; reset by the wrapper): the program name for messages, the
# warnings already printed, and whether anything was written to the journal yet.
_PROG = ["gaitbo"]
_WARNED: set[str] = set()
_WROTE = [False]


def _report(items: Sequence[str]) -> None:
    """Print journal read warnings, one line each on stderr, each once per command."""
    for w in items:
        if w not in _WARNED:
            _WARNED.add(w)
            print(f"{_PROG[0]}: warning: {w}", file=sys.stderr)


# ---------------------------------------------------------------------------- suggest
def cmd_suggest(args: argparse.Namespace) -> int:
    """Print the trial to run next: the pending one if there is one, else a new one."""
    if args.batch is not None and args.batch < 1:
        raise ValueError(f"--batch: need an integer >= 1, got {args.batch}")
    me = _owner()
    with _locked(args.journal, create=True):
        run = _open(
            args.journal,
            args.space,
            create=True,
            prior=args.prior or (),
            allow_changes=args.allow_changes,
        )
        n_new = args.batch if args.batch is not None else (1 if args.new else 0)
        free, held = _sort_pending(run, args.journal, me)
        for t in held:
            print(f"gaitbo: {_held_message(t)}; not shown", file=sys.stderr)
        if n_new == 0 and free:
            shown, new = free, False
        else:
            shown, new = _new_trials(run, args.journal, max(n_new, 1)), True
        p_fall = _p_fall(run.opt, [t.x for t in shown])
    obj = run.space.objective
    if args.json:
        _print_json(
            {
                "journal": args.journal,
                "new": new,
                "trials": [
                    {
                        "id": t.id,
                        "source": t.source,
                        "parameters": _params(run.space, t.x),
                        "p_fall": p,
                    }
                    for t, p in zip(shown, p_fall)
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
        if p_fall[k] is not None:
            print(f"# P(fall) {_p_text(p_fall[k])} per run (the fall model's estimate)")
    runs = f"{obj.runs} runs, " if obj.runs > 1 else ""
    ids = f" --id {shown[0].id}" if len(shown) > 1 or held else ""
    falls = f" --falls K/{obj.runs}" if run.space.ask_falls else ""
    print(
        f"# measure {obj.label()} ({runs}{obj.direction}), then: gaitbo observe --journal "
        f"{args.journal}{ids} {'--runs V1 V2 ...' if obj.runs > 1 else '--value V'}{falls}"
    )
    return 0


# ---------------------------------------------------------------------------- observe
def _parse_info(items: Sequence[str] | None, flag: str = "--info") -> dict[str, Any]:
    """``KEY=VALUE`` items: numbers (read strictly) or text; reserved keys are refused."""
    info: dict[str, Any] = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"{flag}: need KEY=VALUE, got {item!r}")
        if key in RESERVED_INFO_KEYS:
            raise ValueError(
                f"{flag}: key {key!r} is reserved ({RESERVED_INFO_KEYS[key]}, which gaitbo "
                f"records itself); use another name, e.g. {key}_2"
            )
        if key in info:
            raise ValueError(f"{flag}: key {key!r} given twice")
        try:
            info[key] = parse_number(raw, f"{flag} {key}")
        except ValueError as exc:
            try:
                float(raw)
            except ValueError:
                info[key] = raw  # text, e.g. note=left-motor-hot
            else:  # float() would accept it ("1_0", "nan"): say why it is refused
                raise exc from None
    return info


def _runs_of(t: Trial) -> tuple[list[float], list[dict[str, Any]]]:
    """(ok run values, failed runs) of a pending trial's recorded measurements."""
    ok = [m["value"] for m in t.measurements if m["status"] == "ok"]
    bad = [m for m in t.measurements if m["status"] != "ok"]
    return ok, bad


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
    if args.force and args.id is None:
        raise ValueError("--force goes with --id (the trial to record although it is claimed)")
    given_falls = None if args.falls is None else parse_falls(args.falls)
    extra = _parse_info(args.info)
    me = _owner()
    with _locked(args.journal):
        run = _open(args.journal)
        free, held = _sort_pending(run, args.journal, me)
        if args.id is not None:
            t = run.trial(args.id)
            if t is None:
                raise ValueError(f"--id: no trial {args.id} in {args.journal}")
            if t.status != "pending":
                raise ValueError(
                    f"--id: trial {args.id} already has a result ({t.status}); to correct it "
                    f"use `gaitbo amend --id {args.id}` or `gaitbo retract --id {args.id}`"
                )
            if any(h.id == t.id for h in held) and not args.force:
                raise InUseError(
                    f"{_held_message(t)}; its runs are typed there. Record them in that "
                    "session, or add --force to record these values (the session is then told "
                    "its values for this trial are not recorded)"
                )
        elif free:
            t = free[0]
        elif held:
            raise InUseError(
                "; ".join(_held_message(h) for h in held)
                + "; no other trial is pending. Give --id and --force to record one anyway"
            )
        else:
            raise ValueError(
                f"no pending trial in {args.journal}; run `gaitbo suggest --journal "
                f"{args.journal}` first"
            )
        obj = run.space.objective
        before, bad = _runs_of(t)
        if args.value is not None and t.measurements:
            raise ValueError(
                f"trial {t.id} already has {len(t.measurements)} run(s) from a session "
                f"({', '.join(_show(v) for v in before) or 'failed'}); give the other runs "
                "with --runs (they are merged with those)"
            )
        runs = None
        if args.runs is not None or t.measurements:
            runs = before + list(args.runs or [])
        failed = bool(args.failed or bad)
        value = args.value
        if not failed and runs is not None:
            value = float(np.mean(runs))
        reason = None
        if failed:
            reason = args.reason or (
                f"run {bad[0]['run']}: {bad[0]['reason'] or 'failed'}" if bad else "failed"
            )
        n_given = None if args.runs is None else len(args.runs)
        falls = _merge_falls(t, given_falls, n_given, failed)
        if runs is not None and len(runs) != obj.runs:
            print(
                f"gaitbo observe: note: {len(runs)} runs in all, the space asks for {obj.runs}",
                file=sys.stderr,
            )
        _tell(run, t, None if failed else value, runs, failed, reason, extra, falls)
        run.contents = read_journal(args.journal)
        rec = _recommendation(run)
    done = run.trial(t.id)
    assert done is not None
    if args.json:
        _print_json({"trial": _trial_json(run.space, done), "recommendation": rec})
        return 0
    unit = f" {obj.unit}" if obj.unit else ""
    if failed:
        print(f"trial {t.id}: recorded as failed ({done.reason})")
        if bad and not args.failed:
            print(
                f"  (a session recorded run {bad[0]['run']} as failed; the runs given are kept "
                "with the trial)"
            )
    else:
        assert value is not None
        how = ""
        if runs is not None and len(runs) > 1:
            how = f" (mean of {', '.join(_show(v) for v in runs)}"
            how += f"; the first {len(before)} recorded earlier)" if before else ")"
        print(f"trial {t.id}: recorded {obj.name} = {_show(value)}{unit}{how}")
    if falls is not None:
        print(f"  {_falls_text(falls)}")
    print(_rec_lines(run, rec)[0] + "; `gaitbo status` shows its parameters")
    return 0


# ---------------------------------------------------------------------------- corrections
def _trial_with_result(run: _Run, journal: str, tid: int, verb: str) -> Trial:
    t = run.trial(tid)
    if t is None:
        raise ValueError(f"--id: no trial {tid} in {journal}")
    if t.status == "pending":
        raise ValueError(
            f"--id: trial {tid} has no result yet, so there is nothing to {verb}; record it "
            f"with `gaitbo observe --id {tid}` (--failed if it will not be run)"
        )
    return t


def _describe(space: Space, t: Trial) -> str:
    obj = space.objective
    if t.status == "retracted":
        return "retracted"
    if t.status == "failed":
        return f"failed ({t.reason})" if t.reason else "failed"
    v = _measured(space, t)
    return f"{obj.name} = {_show(v) if v is not None else '?'}{' ' + obj.unit if obj.unit else ''}"


def cmd_retract(args: argparse.Namespace) -> int:
    """Withdraw a trial's result: a ``retract`` record; status and the model stop using it."""
    with _locked(args.journal):
        run = _open(args.journal)
        t = _trial_with_result(run, args.journal, args.id, "retract")
        if t.status == "retracted":
            raise ValueError(f"--id: trial {args.id} is already retracted")
        was = _describe(run.space, t)
        run.opt.retract(t.id, reason=args.reason)
        _WROTE[0] = True
        run = _open(args.journal, read_only=True)
        rec = _recommendation(run)
    done = run.trial(t.id)
    assert done is not None
    if args.json:
        _print_json({"trial": _trial_json(run.space, done), "recommendation": rec})
        return 0
    why = f" ({args.reason})" if args.reason else ""
    print(f"trial {t.id}: retracted{why}; its result ({was}) no longer counts")
    for line in _rec_lines(run, rec):
        print(line)
    return 0


def cmd_amend(args: argparse.Namespace) -> int:
    """Replace a trial's result: an ``amend`` record; status and the model use the new one."""
    given = [args.value is not None, args.runs is not None and not args.failed, args.failed]
    if sum(given) != 1:
        raise ValueError("give one of --value V, --runs V1 V2 ..., --failed")
    if args.reason is not None and not args.failed:
        raise ValueError("--reason goes with --failed")
    given_falls = None if args.falls is None else parse_falls(args.falls)
    if given_falls is not None and args.runs is not None:
        n = len(args.runs)
        if given_falls[1] < n if args.failed else given_falls[1] != n:
            raise ValueError(
                f"--falls: {args.falls.strip()!r} counts {given_falls[1]} runs, but --runs "
                f"gives {n}; give K/{n}"
            )
    extra = _parse_info(args.info)
    with _locked(args.journal):
        run = _open(args.journal)
        t = _trial_with_result(run, args.journal, args.id, "amend")
        obj = run.space.objective
        was = _describe(run.space, t)
        runs = None if args.runs is None else list(args.runs)
        value = args.value if args.value is not None else None
        if not args.failed and runs is not None:
            value = float(np.mean(runs))
        kept = {k: v for k, v in (t.info or {}).items() if k not in RESERVED_INFO_KEYS}
        info = _result_info(obj, None if args.failed else value, runs, {**kept, **extra})
        y = None if args.failed else obj.sign * float(value)  # type: ignore[arg-type]
        reason = (args.reason or "failed") if args.failed else None
        # Without --falls the trial keeps its fall count (given again, so that the record says
        # what is in force, as the journal's reader keeps it).
        falls = given_falls if given_falls is not None else t.falls
        run.opt.amend(t.id, y, failed=args.failed, reason=reason, info=info, falls=falls)
        _WROTE[0] = True
        run = _open(args.journal, read_only=True)
        rec = _recommendation(run)
    done = run.trial(t.id)
    assert done is not None
    if args.json:
        _print_json({"trial": _trial_json(run.space, done), "recommendation": rec})
        return 0
    print(f"trial {t.id}: amended: {was} -> {_describe(run.space, done)}")
    if given_falls is not None:
        old = f"{t.falls[0]}/{t.falls[1]}" if t.falls else "none reported"
        print(f"  falls: {old} -> {given_falls[0]}/{given_falls[1]} (K/M: K of M runs fell)")
    for line in _rec_lines(run, rec):
        print(line)
    return 0


# ---------------------------------------------------------------------------- status
def _status_word(space: Space, t: Trial) -> str:
    amended = " (amended)" if any(c["type"] == "amend" for c in t.corrections) else ""
    if t.status == "retracted":
        why = next(
            (c.get("reason") for c in reversed(t.corrections) if c["type"] == "retract"), None
        )
        return f"retracted ({why})" if why else "retracted"
    if t.status == "failed":
        return (f"failed ({t.reason})" if t.reason else "failed") + amended
    if t.status == "pending":
        ok = len(t.measurements)
        word = f"pending ({ok}/{space.objective.runs} runs)" if ok else "pending"
        return word + (f", claimed by {t.claimed_by}" if t.claimed_by else "")
    return "ok" + amended


def _falls_summary(contents: Contents) -> dict[str, int]:
    """Falls of the finished trials (retracted ones left out): how many reported falls, how
    many of those fell at least once, and their runs and fallen runs."""
    counts = [t.falls for t in contents.finished if t.falls is not None]
    return {
        "trials": len(counts),
        "trials_with_fall": sum(k > 0 for k, _m in counts),
        "runs": sum(m for _k, m in counts),
        "runs_fell": sum(k for k, _m in counts),
    }


def _falls_cell(t: Trial) -> str:
    """A trial's falls for the table: ``K/M``; a pending trial's session answers so far."""
    if t.falls is not None and t.status != "pending":
        return f"{t.falls[0]}/{t.falls[1]}"
    k, m = _session_falls(t)
    return f"{k}/{m} so far" if t.status == "pending" and m else ""


def cmd_status(args: argparse.Namespace) -> int:
    """Print the table of trials and the current recommendation, with the falls so far and,
    with a fall model, each trial's P(fall) per run."""
    with _locked(args.journal):
        run = _open(args.journal, read_only=True)
        rec = _recommendation(run)
    space, obj = run.space, run.space.objective
    contents = run.contents
    trials = contents.trials
    p_fall = _p_fall(run.opt, [t.x for t in trials])
    falls = _falls_summary(contents)
    pending = [t for t in contents.pending if t.claimed_by is None] or contents.pending
    nxt = pending[0] if pending else None
    p_next = p_fall[trials.index(nxt)] if nxt is not None else None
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
                "trials": [_trial_json(space, t) | {"p_fall": p} for t, p in zip(trials, p_fall)],
                "falls": falls,
                "next": None if nxt is None else {"trial": nxt.id, "p_fall": p_next},
                "n_finished": len(contents.finished),
                "n_pending": len(contents.pending),
                "n_retracted": len(contents.retracted),
                "n_prior": len(((contents.lab or {}).get("prior") or {}).get("y", [])),
                "config_changes": contents.config_changes,
                "recommendation": rec,
                "warnings": contents.warnings,
            }
        )
        return 0
    header = ["id", "source"] + [
        f"{p.name} [{p.unit}]" if p.unit else p.name for p in space.parameters
    ]
    header += [obj.label()]
    columns = [
        _column([t.x[i] for t in trials], PARAMETER_PRINT_TOLERANCE * (p.high - p.low))
        for i, p in enumerate(space.parameters)
    ]
    columns.append(_column([_measured(space, t) for t in trials]))
    if space.ask_falls or any(_falls_cell(t) for t in trials):
        header.append("falls")
        columns.append([_falls_cell(t) for t in trials])
    if any(p is not None for p in p_fall):
        header.append("P(fall)")
        columns.append(["" if p is None else _p_text(p) for p in p_fall])
    header.append("status")
    rows = [
        [str(t.id), t.source] + [col[k] for col in columns] + [_status_word(space, t)]
        for k, t in enumerate(trials)
    ]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    retracted = f", {len(contents.retracted)} retracted" if contents.retracted else ""
    print(
        f"journal {args.journal}: {len(contents.finished)} finished, "
        f"{len(contents.pending)} pending{retracted}; {obj.label()}, {obj.direction}, "
        f"{obj.runs} run{'s' if obj.runs != 1 else ''} per trial"
    )
    for r in [header, *rows]:
        print(
            "  ".join(
                c.rjust(w) if i >= 2 and i < len(r) - 1 else c.ljust(w)
                for i, (c, w) in enumerate(zip(r, widths))
            ).rstrip()
        )
    if falls["trials"] or space.ask_falls:
        print(
            f"falls so far: {falls['trials_with_fall']} of {falls['trials']} trials with a fall "
            f"(of the finished trials that reported falls), {falls['runs_fell']} of "
            f"{falls['runs']} runs fell"
        )
    if p_next is not None and nxt is not None:
        print(f"next suggestion (trial {nxt.id}, pending): P(fall) {_p_text(p_next)} per run")
    for line in _rec_lines(run, rec):
        print(line)
    return 0


# ---------------------------------------------------------------------------- session
class _Quit(Exception):
    """The operator asked to stop (``q``)."""


def _ask(prompt: str) -> str:
    sys.stdout.flush()
    return input(prompt).strip()


def _not_recorded(answer: str, t_id: int, k: int, why: str) -> None:
    print(f"  not recorded: {answer!r} for trial {t_id} run {k}: {why}")


def _gone_why(t: Trial) -> str:
    if t.status == "retracted":
        return "the trial was retracted by another command meanwhile"
    return f"the trial was recorded by another command meanwhile ({t.status})"


#: Answers of the fall question of ``gaitbo session``: the robot fell in the run / it walked.
FELL_WORDS = ("f", "fell")
WALKED_WORDS = ("", "w", "walked")


def _fall_question(journal: str, t_id: int, m: dict[str, Any], runs: int) -> str | None:
    """Ask whether the robot fell in the recorded run ``m`` of trial ``t_id`` and record the
    answer (a ``fall`` record); ``"elsewhere"`` if the trial was recorded meanwhile."""
    k = m["run"]
    what = _show(m["value"]) if m["value"] is not None else "failed"
    while True:
        answer = _ask(f"run {k}/{runs} ({what}) fell? (f = fell, Enter = walked, q = quit): ")
        word = answer.lower()
        if word in ("q", "quit", "exit"):
            raise _Quit
        if word in FELL_WORDS or word in WALKED_WORDS:
            break
        print(
            f"  {answer!r} does not answer whether the robot fell in run {k}: f = fell, "
            "Enter = walked, q = quit (the next run's value is asked after this)"
        )
    fell = word in FELL_WORDS
    typed = answer or "(Enter)"
    with _locked(journal):
        contents = read_journal(journal)
        t = next(x for x in contents.trials if x.id == t_id)
        if t.status != "pending":
            _not_recorded(typed, t_id, k, _gone_why(t))
            return "elsewhere"
        now = next(x for x in t.measurements if x["run"] == k)
        if now["fell"] is not None:  # answered by another command meanwhile: the first counts
            _not_recorded(typed, t_id, k, f"run {k} has a fall answer already ({now['fell']})")
            return None
        Journal(journal).fall(t_id, k, fell)
    return None


def _run_text(m: dict[str, Any]) -> str:
    """A recorded run for the session: its value (or failure) and its fall answer."""
    v = _show(m["value"]) if m["value"] is not None else f"failed ({m['reason']})"
    if m.get("fell") is not None:
        v += ", fell" if m["fell"] else ", walked"
    return v


def _session_trial(journal: str, t_id: int, space: Space, ask_falls: bool = False) -> str:
    """Run the prompts of one trial; ``"done"`` or ``"elsewhere"``; raises _Quit / EOFError.
    With ``ask_falls``, each recorded run's fall question is answered before the next run."""
    obj = space.objective
    unit = f" [{obj.unit}]" if obj.unit else ""
    while True:
        with _locked(journal):
            contents = read_journal(journal)
        _report(contents.warnings)
        t = next(x for x in contents.trials if x.id == t_id)
        if t.status != "pending":
            print(f"trial {t_id}: {_gone_why(t)}")
            return "elsewhere"
        ok, bad = _runs_of(t)
        unanswered = [m for m in t.measurements if m["fell"] is None] if ask_falls else []
        if unanswered:
            if _fall_question(journal, t_id, unanswered[0], obj.runs) == "elsewhere":
                return "elsewhere"
            continue
        if bad or len(t.measurements) >= obj.runs:
            break  # all runs are in (or one failed): record the trial below
        k = len(t.measurements) + 1
        answer = _ask(f"run {k}/{obj.runs} {obj.name}{unit} (f = failed, s = skip, q = quit): ")
        if not answer:
            continue
        word = answer.split(maxsplit=1)[0].lower()
        if word in ("q", "quit", "exit"):
            raise _Quit
        if word in ("s", "skip"):
            with _locked(journal):
                run = _open(journal)
                t = run.trial(t_id)  # type: ignore[assignment]
                if t.status != "pending":
                    _not_recorded(answer, t_id, k, _gone_why(t))
                    return "elsewhere"
                ok, _ = _runs_of(t)
                fk, fm = _session_falls(t)  # the runs made before the skip and answered
                falls = (fk, fm) if fm else None
                _tell(run, t, None, ok, True, "skipped by the operator", falls=falls)
            print(f"trial {t_id}: skipped (recorded as failed)")
            return "done"
        failed = word in FAILED_WORDS
        value = None
        if not failed:
            try:
                value = parse_number(answer, "value")
            except ValueError as exc:
                print(
                    f"  {str(exc).removeprefix('value: ')}; enter the measured {obj.name}, "
                    "or f = failed run, s = skip trial, q = quit"
                )
                continue
        try:
            with _locked(journal):
                contents = read_journal(journal)
                t = next(x for x in contents.trials if x.id == t_id)
                if t.status != "pending":
                    _not_recorded(answer, t_id, k, _gone_why(t))
                    return "elsewhere"
                run_no = max((m["run"] for m in t.measurements), default=0) + 1
                if failed:
                    rest = answer.split(maxsplit=1)[1] if " " in answer else ""
                    # "f cable loose" -> "cable loose"; "fell over" -> "fell over"
                    reason = answer if word == "fell" else (rest or "failed")
                    # "fell" answers the fall question too (when it is asked)
                    fell = True if ask_falls and word == "fell" else None
                    Journal(journal).measurement(t_id, run_no, None, "failed", reason, fell)
                else:
                    Journal(journal).measurement(t_id, run_no, value)
        except (OSError, ValueError) as exc:
            _not_recorded(answer, t_id, k, str(exc))
            raise
        if run_no != k:
            print(f"  recorded as run {run_no} (another command recorded run {k} meanwhile)")
    # All runs in (or a failed one): record the trial's result.
    with _locked(journal):
        run = _open(journal)
        t = run.trial(t_id)  # type: ignore[assignment]
        if t.status != "pending":
            print(f"trial {t_id}: {_gone_why(t)}; its runs typed here are in the journal")
            return "elsewhere"
        ok, bad = _runs_of(t)
        k, m = _session_falls(t)
        falls = (k, m) if m else None
        tail = f"; {_falls_text(falls)}" if falls is not None else ""
        if bad:
            reason = f"run {bad[0]['run']}: {bad[0]['reason'] or 'failed'}"
            _tell(run, t, None, ok, True, reason, falls=falls)
            print(f"trial {t_id}: recorded as failed ({reason}){tail}")
        else:
            mean = float(np.mean(ok))
            _tell(run, t, mean, ok, False, None, falls=falls)
            runs = ", ".join(_show(v) for v in ok)
            print(
                f"trial {t_id}: {obj.name} = {_show(mean)}{' ' + obj.unit if obj.unit else ''}"
                f" (mean of {runs}){tail}"
            )
    return "done"


def _take_trial(run: _Run, journal: str, me: str) -> Trial:
    """The trial an interactive `gaitbo session` measures next, claimed: a free pending one, else
    a new one."""
    free, _held = _sort_pending(run, journal, me)
    t = free[0] if free else _new_trials(run, journal, 1)[0]
    if t.claimed_by != me:
        Journal(journal).claim(t.id, me)
    return t


def cmd_session(args: argparse.Namespace) -> int:
    """Interactive loop: suggest, ask the operator for every run, record, repeat."""
    if args.trials is not None and args.trials < 1:
        raise ValueError(f"--trials: need an integer >= 1, got {args.trials}")
    me = _owner()
    with _locked(args.journal, create=True):
        run = _open(
            args.journal,
            args.space,
            create=True,
            prior=args.prior or (),
            allow_changes=args.allow_changes,
        )
    space, obj = run.space, run.space.objective
    ask_falls = space.ask_falls and not args.no_falls
    falls = " After each run: did the robot fall (f = fell, Enter = walked)?" if ask_falls else ""
    print(
        f"gaitbo session: journal {args.journal}; {obj.label()}, {obj.direction}, {obj.runs} "
        f"run{'s' if obj.runs != 1 else ''} per trial.{falls} Every answer is saved as you "
        "type it; close the terminal or press Ctrl-C at any time and run the same command to "
        "go on."
    )
    done = 0
    status = 0
    current: int | None = None
    try:
        while args.trials is None or done < args.trials:
            with _locked(args.journal):
                run = _open(args.journal)
                t = _take_trial(run, args.journal, me)
                p_fall = _p_fall(run.opt, [t.x])[0]
            current = t.id
            print()
            resumed = ", resumed" if t.measurements else ""
            print(f"# trial {t.id} ({t.source}{resumed})")
            for line in _param_lines(space, t.x):
                print(line)
            if p_fall is not None:
                print(f"# P(fall) {_p_text(p_fall)} per run (the fall model's estimate)")
            for m in t.measurements:
                print(f"run {m['run']}/{obj.runs}: {_run_text(m)} (recorded earlier)")
            outcome = _session_trial(args.journal, t.id, space, ask_falls)
            current = None
            if outcome == "elsewhere":
                print(f"moving on from trial {t.id}")
                continue
            done += 1
            with _locked(args.journal):
                run = _open(args.journal, read_only=True)
            for line in _rec_lines(run, _recommendation(run)):
                print(line)
    except _Quit:
        pass
    except EOFError:
        print()
        print("gaitbo session: input closed")
    except KeyboardInterrupt:
        print()
        status = EXIT_INTERRUPTED
    with _locked(args.journal):
        contents = read_journal(args.journal)
        if current is not None:
            t = next(x for x in contents.trials if x.id == current)
            if t.status == "pending" and t.claimed_by == me:
                Journal(args.journal).release(current, me)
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


# ---------------------------------------------------------------------------- command wrapper
_NOTHING = {
    "observe": "nothing recorded",
    "amend": "nothing recorded",
    "retract": "nothing recorded",
}


def run_command(func: Callable[[Any], int | None], args: Any, name: str) -> int:
    """Run ``gaitbo NAME``, ``func(args)``, with the one error handling of every command.

    Returns ``func``'s exit status (``None`` counts as 0), or the status of the module
    docstring's table for what it raised, with one line on stderr, ``gaitbo NAME: error:
    ...``, never a traceback: :class:`InUseError` 4, a :class:`gaitbo.journal.JournalError`
    3, any other ``ValueError`` 2, ``KeyboardInterrupt`` 130, a closed output pipe 141, any
    other ``OSError`` 3 (naming the file), anything else 1. ``gaitbo.cli.main`` and every
    ``main`` of a command module run their command through it.
    """
    prog = f"gaitbo {name}"
    _PROG[0] = prog
    _WARNED.clear()
    _WROTE[0] = False

    def fail(code: int, message: str) -> int:
        if name in _NOTHING and not _WROTE[0]:
            message += f" ({_NOTHING[name]})"
        print(f"{prog}: error: {message}", file=sys.stderr)
        return code

    try:
        code = int(func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except InUseError as exc:
        return fail(EXIT_IN_USE, str(exc))
    except JournalError as exc:
        return fail(EXIT_JOURNAL, str(exc))
    except ValueError as exc:
        return fail(EXIT_USAGE, str(exc))
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; everything recorded so far is kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `gaitbo status | head`: the reader left; nothing is lost
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PIPE
    except OSError as exc:
        what = exc.strerror or str(exc)
        where = f" {exc.filename}" if exc.filename else ""
        return fail(EXIT_JOURNAL, f"cannot use{where}: {what}")
    except Exception as exc:  # a bug: say what, in one line
        return fail(
            EXIT_ERROR,
            f"internal error ({type(exc).__name__}: {exc}); please report it with the "
            "command that caused it",
        )


# ---------------------------------------------------------------------------- parsers
def add_parsers(subparsers: Any) -> None:
    """Register ``suggest``, ``observe``, ``status``, ``session``, ``retract`` and ``amend``
    on ``subparsers`` (the object returned by ``ArgumentParser.add_subparsers``). Each
    command's ``func`` returns its exit status and raises on a problem; run it with
    :func:`run_command`, which turns the problem into one line and its exit status."""
    jhelp = "journal file (JSON lines), created by the first suggest/session"
    p = subparsers.add_parser(
        "suggest", help="print the parameters to try next (recorded as pending)"
    )
    p.add_argument("--space", help="space file (TOML); needed to start a journal")
    p.add_argument("--journal", required=True, help=jhelp)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--new", action="store_true", help="hand out a new trial even if one is pending")
    g.add_argument("--batch", type=_integer_arg, metavar="N", help="hand out N new trials at once")
    p.add_argument(
        "--prior",
        nargs="+",
        metavar="JOURNAL",
        help="seed a new journal with the finished trials of earlier journals",
    )
    p.add_argument(
        "--allow-changes",
        action="store_true",
        help="continue with [optimizer] settings of --space that differ from the journal's "
        "(the change is recorded)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_suggest)

    def result_flags(p: Any, what: str) -> None:
        p.add_argument("--value", type=_number_arg, help=f"the {what} value (user's direction)")
        p.add_argument(
            "--runs",
            type=_number_arg,
            nargs="+",
            metavar="V",
            help="the values of the runs (their mean is the trial's value)",
        )
        p.add_argument("--failed", action="store_true", help="the trial failed (no value)")
        p.add_argument("--reason", help="why it failed (with --failed), e.g. 'fell'")
        p.add_argument(
            "--falls",
            metavar="K/M",
            help="K of the M runs fell, e.g. 1/3 (M = the number of --runs given; "
            "for the fall model)",
        )
        p.add_argument(
            "--info",
            nargs="+",
            metavar="KEY=VALUE",
            help="other measured criteria kept in the journal, e.g. energy=12.5 (not the "
            "reserved keys measured, runs, direction, objective, unit)",
        )
        p.add_argument("--json", action="store_true", help="machine-readable output")

    p = subparsers.add_parser("observe", help="record the measured result of a pending trial")
    p.add_argument("--journal", required=True, help=jhelp)
    result_flags(p, "measured")
    p.add_argument("--id", type=_integer_arg, help="trial id (default: the oldest pending trial)")
    p.add_argument(
        "--force",
        action="store_true",
        help="with --id: record it although a running session has claimed the trial",
    )
    p.set_defaults(func=cmd_observe)

    p = subparsers.add_parser("status", help="table of trials and the current recommendation")
    p.add_argument("--journal", required=True, help=jhelp)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_status)

    p = subparsers.add_parser("session", help="interactive loop: the operator types each run")
    p.add_argument("--space", help="space file (TOML); needed to start a journal")
    p.add_argument("--journal", required=True, help=jhelp)
    p.add_argument(
        "--trials", type=_integer_arg, metavar="N", help="stop after N trials (default: ask)"
    )
    p.add_argument(
        "--no-falls",
        action="store_true",
        help="do not ask after each run whether the robot fell (asked when the space file's "
        "[falls] has ask = true)",
    )
    p.add_argument(
        "--prior",
        nargs="+",
        metavar="JOURNAL",
        help="seed a new journal with the finished trials of earlier journals",
    )
    p.add_argument(
        "--allow-changes",
        action="store_true",
        help="continue with [optimizer] settings of --space that differ from the journal's "
        "(the change is recorded)",
    )
    p.set_defaults(func=cmd_session)

    p = subparsers.add_parser(
        "retract", help="withdraw a trial's result (append-only; status and model drop it)"
    )
    p.add_argument("--journal", required=True, help=jhelp)
    p.add_argument("--id", type=_integer_arg, required=True, help="the trial to retract")
    p.add_argument("--reason", help="why, e.g. 'typo' (kept in the journal)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_retract)

    p = subparsers.add_parser(
        "amend", help="replace a trial's result (append-only; status and model use the new one)"
    )
    p.add_argument("--journal", required=True, help=jhelp)
    p.add_argument("--id", type=_integer_arg, required=True, help="the trial to correct")
    result_flags(p, "correct")
    p.set_defaults(func=cmd_amend)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one lab command (``suggest``, ``observe``, ``status``, ``session``, ``retract``,
    ``amend``); returns the exit status (see the module docstring).

    ``gaitbo.cli`` registers the same commands with :func:`add_parsers`; this entry point is
    for tests and for ``python -m gaitbo.lab``.
    """
    parser = argparse.ArgumentParser(prog="gaitbo", description="Tune a real robot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    add_parsers(sub)
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return EXIT_USAGE
    return run_command(args.func, args, args.command)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
