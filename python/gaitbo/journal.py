"""The trial journal: an append-only JSON-lines log that never loses a finished trial.

Format (version 2; docs/journal.md has every field). One JSON object per line, UTF-8 without a
byte-order mark, each line ending in ``\\n``:

``{"type": "header", "format": "gaitbo-journal", "version": 2, ...}``
    Always the first line. Holds ``space`` (``names`` and ``bounds``), the optimizer
    ``config`` and ``created`` (ISO 8601, UTC).
``{"type": "ask", "id": 3, "x": [...], "source": "init" | "bo" | "user", ...}``
    A point was handed out for evaluation (a *pending* trial until its ``tell`` arrives).
    ``state`` may carry the optimizer state that produced it (the GP hyperparameters), so
    that a resumed run continues exactly where it stopped.
``{"type": "tell", "id": 3, "x": [...], "y": -0.41, "status": "ok" | "failed", ...}``
    A finished evaluation. ``y`` is the objective value (``null`` for a failed trial),
    ``reason`` says why a trial failed, ``info`` keeps every other measured criterion,
    ``duration`` is in seconds.
``{"type": "measurement", "id": 3, "run": 1, "value": 0.41, "status": "ok" | "failed", ...}``
    One run of a trial that is measured several times (``gaitbo session``), written the moment
    the operator enters it; the trial's ``tell`` (with the mean) follows after the last run.
    ``fell`` (``true``/``false``, optional) says whether the robot fell in that run.
``{"type": "fall", "id": 3, "run": 1, "fell": true, "time": ...}``
    The operator's answer to "did the robot fall in run 1 of trial 3?" (``gaitbo session``
    asks it after the run's value was recorded); it sets that measurement's ``fell``.
``{"type": "lab", ...}``
    The lab set-up of ``gaitbo suggest``/``session`` (parameter units, the objective's name,
    unit, direction and runs per trial, prior data); the last one (or the header's ``lab``)
    is in force: :attr:`Contents.lab`.
``{"type": "retract", "id": 3, "reason": ..., "time": ...}`` (version 2)
    Trial 3's result is withdrawn: it reads as ``status == "retracted"``, is neither finished
    nor pending, and is not replayed into the model.
``{"type": "amend", "id": 3, "y": ..., "status": "ok" | "failed", "reason": ..., "info": {...}}``
    (version 2) Trial 3's result is replaced (``info``, when given, replaces the trial's
    ``info``). The trial keeps its place in the order results arrived; the record is listed in
    :attr:`Trial.corrections`. An amend after a retract reinstates the trial.
``{"type": "config", "changes": {"name": [old, new]}, "time": ...}`` (version 2)
    An explicit change of settings on resume; :attr:`Contents.config_changes` lists them.
``{"type": "claim", "id": 3, "owner": "host:pid", ...}`` / ``{"type": "release", ...}``
    A command (``gaitbo session``) is measuring trial 3; the claim ends with a ``release``
    record of that owner, or with the trial's ``tell`` or ``retract``.
    :attr:`Trial.claimed_by` is the owner of the claim in force.

Corrections change what old data mean, so a version-1 reader must refuse a journal that has
them (it would silently use a retracted value): the first ``retract``, ``amend`` or ``config``
record written to a version-1 journal turns the header's ``"version": 1`` into ``2`` in place
(one byte, under the file lock) before it is appended. Version-1 journals are read as before.

Each record is written with a single ``write`` of the whole line, flushed and ``fsync``'ed
before the call returns, under an exclusive ``flock`` so several processes can share one
journal. A last line without its newline, or one that is not valid JSON, is what a power cut
leaves behind: :func:`read_journal` reports it in ``Contents.warnings`` and skips it, and the
next append moves those bytes to ``<path>.torn`` (kept for inspection) before writing.
Anything else that is wrong raises :class:`JournalError` (a ``ValueError``) naming the file,
the line and the problem: a file that is empty, not a journal (a TOML file, a CSV), in another
encoding (UTF-16, a byte-order mark, latin-1), corrupt before its last line, concatenated
from two journals, out of order (a tell before its ask), or holding non-finite numbers.
Exact duplicate lines are reported in ``Contents.warnings`` and skipped. Warnings are returned,
never issued through Python's ``warnings`` module: callers print them (the CLI as one line
each on stderr).
"""

from __future__ import annotations

import codecs
import datetime as _dt
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

try:  # POSIX advisory locks; absent on Windows, where a single writer is assumed.
    import fcntl as _fcntl
except ImportError:  # pragma: no cover
    _fcntl = None

FORMAT = "gaitbo-journal"
#: Format version written by this gaitbo; versions 1 and 2 are read.
VERSION = 2
#: Record types that make a journal version 2 (an old reader must refuse it).
VERSION_2_TYPES = ("retract", "amend", "config")
#: Trial states of :attr:`Trial.status`.
STATUSES = ("pending", "ok", "failed", "retracted")

__all__ = [
    "Journal",
    "JournalError",
    "JournalInUseError",
    "Contents",
    "Trial",
    "read_journal",
    "json_safe",
    "FORMAT",
    "VERSION",
    "STATUSES",
]


class JournalError(ValueError):
    """A file that cannot be read as a gaitbo journal.

    ``path`` is the file, ``line`` the 1-based line where the problem is (``None`` when it is
    about the whole file), ``problem`` what is wrong. ``str(error)`` says all three.
    """

    def __init__(self, path: str | os.PathLike[str], line: int | None, problem: str):
        self.path = Path(path)
        self.line = line
        self.problem = problem
        where = f"journal {self.path}" + (f", line {line}" if line is not None else "")
        super().__init__(f"{where}: {problem}")


class JournalInUseError(RuntimeError):
    """The journal is held by another process that owns it exclusively (a running
    ``minimize`` or script); the message names the holder."""


class _Bad(Exception):
    """A record that is valid JSON but not a valid journal record (message: what is wrong)."""


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


def json_safe(value: Any) -> Any:
    """Make a value JSON-safe: numpy scalars/arrays to Python, non-finite floats to strings
    (``"nan"``, ``"inf"``, ``"-inf"``: strict JSON has no such numbers)."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value


_clean = json_safe  # the name experiments/fox.py imports; json_safe is the public one


@dataclass
class Trial:
    """One trial as reconstructed from the journal (corrections applied)."""

    id: int
    x: list[float]
    source: str = "bo"
    y: float | None = None
    status: str = "pending"  # one of STATUSES
    reason: str | None = None
    info: dict[str, Any] = field(default_factory=dict)
    state: dict[str, Any] | None = None
    asked: str | None = None
    told: str | None = None
    duration: float | None = None
    seq: int | None = None  # position of the tell in the file: the order results arrived
    # Runs, in run order: run, value, status, reason, time, fell (True/False/None: unanswered)
    measurements: list[dict[str, Any]] = field(default_factory=list)
    corrections: list[dict[str, Any]] = field(default_factory=list)  # retract/amend, in order
    claimed_by: str | None = None  # owner ("host:pid") of the claim in force
    claimed_at: str | None = None  # time of that claim
    falls: tuple[int, int] | None = None  # (k, m): k of the trial's m runs fell, if reported
    line: int | None = None  # line of the record that created the trial (ask, or user tell)

    @property
    def finished(self) -> bool:
        """Has a result in force (``ok`` or ``failed``; a retracted trial has none)."""
        return self.status in ("ok", "failed")


@dataclass
class Contents:
    """Everything a journal holds: its header, trials in ``id`` order, and read warnings.

    ``warnings`` are one-line messages naming the file and the line (a torn last line, an
    exact duplicate line, a second result for one trial, ...): the caller prints them.
    """

    header: dict[str, Any]
    trials: list[Trial]
    warnings: list[str]
    torn_bytes: int = 0
    lab: dict[str, Any] | None = None  # the lab set-up in force: header "lab" or last record
    other: list[dict[str, Any]] = field(default_factory=list)  # records of unknown types
    config_changes: list[dict[str, Any]] = field(default_factory=list)  # config records
    lab_line: int | None = None  # line of the lab set-up in force (1: the header's)
    path: Path | None = None

    @property
    def version(self) -> int:
        """The format version of the file (its header's ``version``; 1 if absent)."""
        return int(self.header.get("version", 1))

    @property
    def finished(self) -> list[Trial]:
        return [t for t in self.trials if t.finished]

    @property
    def pending(self) -> list[Trial]:
        return [t for t in self.trials if t.status == "pending"]

    @property
    def retracted(self) -> list[Trial]:
        """Trials whose result was withdrawn (``gaitbo retract``), in ``id`` order."""
        return [t for t in self.trials if t.status == "retracted"]

    @property
    def in_tell_order(self) -> list[Trial]:
        """Finished trials in the order their results were recorded (the order to replay)."""
        return sorted(self.finished, key=lambda t: t.seq if t.seq is not None else -1)

    @property
    def next_id(self) -> int:
        return 1 + max((t.id for t in self.trials), default=-1)

    @property
    def config(self) -> dict[str, Any]:
        """The header's ``config`` with every ``config`` record's new values applied."""
        cfg = dict(self.header.get("config") or {})
        for rec in self.config_changes:
            for name, (_old, new) in rec["changes"].items():
                cfg[name] = new
        return cfg


# --------------------------------------------------------------------------- parsing
def _reject_constant(name: str) -> Any:
    raise _Bad(
        f"holds the non-finite number {name}, which JSON does not allow "
        f'(gaitbo writes non-finite values as the strings "nan", "inf", "-inf")'
    )


def _utf16_like(line: bytes) -> str | None:
    """``"UTF-16LE"``/``"UTF-16BE"`` if ``line`` looks like UTF-16 text without a BOM."""
    sample = line[:200]
    if len(sample) < 4:
        return None
    even, odd = sample[0::2], sample[1::2]
    if odd.count(0) >= 0.8 * len(odd) and even.count(0) == 0:
        return "UTF-16LE"
    if even.count(0) >= 0.8 * len(even) and odd.count(0) == 0:
        return "UTF-16BE"
    return None


def _guess_kind(text: str, path: Path) -> str:
    """A hint at what a non-journal file is, from its first line and name."""
    s = text.strip()
    if path.suffix.lower() == ".toml" or re.match(r"^\[[A-Za-z0-9_.\-\" ]+\]$", s):
        return "; it looks like a TOML file (a space file goes to --space, not --journal)"
    if re.match(r"^[A-Za-z_][\w\-]*\s*=", s):
        return "; it looks like a TOML or INI file"
    if s in ("{", "[") or path.suffix.lower() == ".json":
        return "; it looks like a JSON document spread over several lines, not JSON lines"
    if "," in s and not s.startswith("{"):
        return "; it looks like a CSV file"
    return ""


def _short(text: str, n: int = 60) -> str:
    return repr(text if len(text) <= n else text[:n] + "...")


def _decode(line: bytes) -> str:
    """Decode one line as UTF-8; ``_Bad`` saying what the encoding problem is."""
    try:
        return line.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _Bad(
            f"is not valid UTF-8: byte 0x{line[exc.start]:02x} at column {exc.start + 1} "
            "(the file was saved in another encoding, e.g. latin-1 / Windows-1252, by an "
            "editor?); gaitbo journals are UTF-8"
        ) from None


def _load(line: bytes) -> Any:
    """One line as a JSON value; ``_Bad`` (encoding, non-finite) or ``json.JSONDecodeError``."""
    return json.loads(_decode(line), parse_constant=_reject_constant)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _finite_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _tid(rec: dict[str, Any]) -> int:
    tid = rec.get("id")
    if not _is_int(tid) or tid < 0:
        raise _Bad(f"{rec['type']} record has id {tid!r}; need an integer >= 0")
    return tid


def _x(rec: dict[str, Any], bounds: list[list[float]] | None) -> list[float]:
    x = rec.get("x")
    if not isinstance(x, list) or not all(_finite_number(v) for v in x):
        raise _Bad(f"{rec['type']} of trial {rec['id']} has x = {x!r}; need a list of numbers")
    if bounds is not None:
        if len(x) != len(bounds):
            raise _Bad(
                f"{rec['type']} of trial {rec['id']} has {len(x)} values in x; the header's "
                f"space has {len(bounds)}"
            )
        # Whether x lies inside the bounds is the optimizer's check (on replay), not the
        # format's: a journal is also a plain record of points.
    return [float(v) for v in x]


def _status(rec: dict[str, Any], value_key: str) -> tuple[str, float | None]:
    status = rec.get("status", "ok")
    if status not in ("ok", "failed"):
        raise _Bad(f"{rec['type']} of trial {rec['id']} has status {status!r}; need ok or failed")
    value = rec.get(value_key)
    if status == "ok":
        if not _finite_number(value):
            raise _Bad(
                f"{rec['type']} of trial {rec['id']} has status ok and {value_key} = "
                f"{value!r}; need a finite number"
            )
        return status, float(value)
    # A failed result carries no value that anything uses; a number is tolerated.
    if value is not None and not _finite_number(value):
        raise _Bad(f"{rec['type']} of trial {rec['id']} has {value_key} = {value!r}")
    return status, None if value is None else float(value)


def _opt_str(rec: dict[str, Any], key: str) -> str | None:
    v = rec.get(key)
    if v is not None and not isinstance(v, str):
        raise _Bad(f"{rec['type']} record has {key} = {v!r}; need a string or null")
    return v


def _falls(rec: dict[str, Any]) -> tuple[int, int] | None:
    """``falls`` of a tell/amend record: ``[k, m]`` with ``0 <= k <= m``, ``m >= 1``."""
    v = rec.get("falls")
    if v is None:
        return None
    if (
        not (
            isinstance(v, list) and len(v) == 2 and all(_is_int(i) for i in v) and 0 <= v[0] <= v[1]
        )
        or v[1] < 1
    ):
        raise _Bad(f"falls must be [k, m] with 0 <= k <= m and m >= 1, got {v!r}")
    return (int(v[0]), int(v[1]))


def _fell(rec: dict[str, Any], required: bool) -> bool | None:
    """``fell`` of a measurement (optional) or fall record (required): ``true``/``false``."""
    v = rec.get("fell")
    if v is None and not required:
        return None
    if not isinstance(v, bool):
        raise _Bad(f"{rec['type']} of trial {rec['id']} has fell = {v!r}; need true or false")
    return v


def _opt_dict(rec: dict[str, Any], key: str) -> dict[str, Any] | None:
    v = rec.get(key)
    if v is not None and not isinstance(v, dict):
        raise _Bad(f"{rec['type']} record has {key} = {v!r}; need an object or null")
    return v


def _check_header(header: dict[str, Any]) -> list[list[float]] | None:
    if header.get("format") != FORMAT:
        raise _Bad(f"header has format {header.get('format')!r}, not {FORMAT!r}")
    version = header.get("version")
    if not _is_int(version) or version < 1:
        raise _Bad(f"header has version {version!r}; need an integer >= 1")
    if version > VERSION:
        raise _Bad(
            f"header has format version {version}, newer than this gaitbo reads "
            f"({VERSION}); upgrade gaitbo"
        )
    space = header.get("space")
    if space is None:
        return None
    bounds = space.get("bounds") if isinstance(space, dict) else None
    if not isinstance(bounds, list) or not bounds:
        raise _Bad(f"header has space.bounds = {bounds!r}; need a list of [lo, hi] pairs")
    for i, b in enumerate(bounds):
        if (
            not isinstance(b, list)
            or len(b) != 2
            or not all(_finite_number(v) for v in b)
            or not b[0] < b[1]
        ):
            raise _Bad(f"header has space.bounds[{i}] = {b!r}; need [lo, hi] with lo < hi")
    names = space.get("names")
    if names is not None and (
        not isinstance(names, list)
        or len(names) != len(bounds)
        or not all(isinstance(n, str) for n in names)
    ):
        raise _Bad(f"header has space.names = {names!r}; need {len(bounds)} strings")
    if header.get("config") is not None and not isinstance(header["config"], dict):
        raise _Bad(f"header has config = {header['config']!r}; need an object")
    if header.get("lab") is not None and not isinstance(header["lab"], dict):
        raise _Bad(f"header has lab = {header['lab']!r}; need an object")
    return [[float(lo), float(hi)] for lo, hi in bounds]


def _split(raw: bytes, p: Path) -> tuple[list[tuple[int, bytes]], list[str], int]:
    """Complete, non-blank lines as (number, bytes); warnings and torn bytes of the tail."""
    if raw.startswith(codecs.BOM_UTF8):
        raise JournalError(
            p,
            1,
            "starts with a UTF-8 byte-order mark (bytes EF BB BF), probably added by an "
            "editor; gaitbo journals are UTF-8 without one: remove the first 3 bytes",
        )
    for bom, name in (
        (codecs.BOM_UTF32_LE, "UTF-32LE"),
        (codecs.BOM_UTF32_BE, "UTF-32BE"),
        (codecs.BOM_UTF16_LE, "UTF-16LE"),
        (codecs.BOM_UTF16_BE, "UTF-16BE"),
    ):
        if raw.startswith(bom):
            raise JournalError(
                p,
                1,
                f"is {name} text (it starts with a {name} byte-order mark); gaitbo journals "
                f"are UTF-8: convert it, e.g. `iconv -f {name} -t UTF-8`",
            )
    pieces = raw.split(b"\n")
    tail = pieces.pop()  # after the last newline: nothing, or a torn (unterminated) line
    lines = [(n, line) for n, line in enumerate(pieces, start=1) if line.strip()]
    warnings: list[str] = []
    torn = 0
    if lines and not tail:
        # A complete-looking last line that is not JSON is also a torn write (some file
        # systems leave NUL bytes after a crash). Other faults of the last line (valid JSON,
        # wrong content; another encoding) are reported like anywhere else.
        n, last = lines[-1]
        if len(lines) > 1 and _torn(last):
            lines.pop()
            torn = len(last) + 1
            warnings.append(
                f"journal {p}, line {n}: last line is torn (not JSON, e.g. a power cut during "
                "a write); skipped"
            )
    if tail:
        if not lines:
            return [(len(pieces) + 1, tail)], warnings, 0  # the header itself: decided later
        torn += len(tail)
        warnings.append(
            f"journal {p}, line {len(pieces) + 1}: last line is torn ({len(tail)} bytes "
            "without a newline, e.g. a power cut during a write); skipped"
        )
    return lines, warnings, torn


def _torn(line: bytes) -> bool:
    """Is this complete last line a torn write (not JSON), not another kind of fault?"""
    try:
        _load(line)
        return False
    except json.JSONDecodeError:
        pass
    except _Bad:
        return False  # decodes as JSON apart from a non-finite constant or the encoding
    try:
        json.loads(line.decode("latin-1"))
        return False  # a whole line in another encoding, not a torn write
    except ValueError:
        return True


def read_journal(path: str | os.PathLike[str]) -> Contents:
    """Read a journal and apply its corrections.

    Returns its :class:`Contents`; problems that lose nothing (a torn last line, an exact
    duplicate line, a second result for a trial) are in ``Contents.warnings``. Raises
    :class:`JournalError` (a ``ValueError``) naming the file and the line for anything else;
    ``FileNotFoundError`` if there is no such file.
    """
    p = Path(path)
    if p.is_dir():
        raise JournalError(p, None, "is a directory, not a journal file")
    raw = p.read_bytes()
    if not raw:
        raise JournalError(p, None, "is empty (0 bytes); a gaitbo journal starts with its header")
    lines, warnings, torn = _split(raw, p)
    if not lines:
        raise JournalError(p, None, "holds only blank lines; a gaitbo journal starts with a header")
    return _Reader(p, lines, warnings, torn).read(raw)


#: Record types whose exact copy is skipped with a warning (any other copy is an error).
_SKIPPABLE_DUPLICATES = ("ask", "tell", "measurement")


class _Reader:
    """The state of one read: records are applied in file order."""

    def __init__(self, p: Path, lines: list[tuple[int, bytes]], warnings: list[str], torn: int):
        self.p = p
        self.lines = lines
        self.warnings = warnings
        self.torn = torn
        self.trials: dict[int, Trial] = {}
        self.first_ref: dict[int, int] = {}  # id -> first line that referred to it before an ask
        self.tell_line: dict[int, int] = {}
        self.seen: dict[bytes, int] = {}
        self.seq = 0
        self.bounds: list[list[float]] | None = None
        self.lab: dict[str, Any] | None = None
        self.lab_line: int | None = None
        self.other: list[dict[str, Any]] = []
        self.config_changes: list[dict[str, Any]] = []
        self.early: dict[int, tuple[int, str]] = {}  # id -> (line, kind) of a correction
        # that came before the trial had a result

    def warn(self, n: int, text: str) -> None:
        self.warnings.append(f"journal {self.p}, line {n}: {text}")

    def read(self, raw: bytes) -> Contents:
        header = self._header(raw)
        header_key = self.lines[0][1].strip()
        for n, line in self.lines[1:]:
            key = line.strip()
            if key == header_key:
                raise JournalError(
                    self.p,
                    n,
                    "repeats the header (line 1): the journal was concatenated with a copy of "
                    f"itself (e.g. `cat a.jsonl a.jsonl`); the first copy ends at line {n - 1}",
                )
            first = self.seen.setdefault(key, n)
            try:
                rec = _load(line)
            except _Bad as exc:
                raise JournalError(self.p, n, str(exc)) from None
            except json.JSONDecodeError as exc:
                raise JournalError(
                    self.p,
                    n,
                    f"is not valid JSON ({exc.msg} at column {exc.colno}: "
                    f"{_short(_decode(line))}); only the last line can be torn by a crash, so "
                    "the file was damaged or edited",
                ) from None
            if not isinstance(rec, dict) or not isinstance(rec.get("type"), str):
                raise JournalError(
                    self.p, n, f'is not a gaitbo record (no "type"): {_short(_decode(line))}'
                )
            if first != n:
                if rec["type"] not in _SKIPPABLE_DUPLICATES:
                    raise JournalError(
                        self.p,
                        n,
                        f"repeats line {first} exactly: a {rec['type']} record cannot occur "
                        "twice (the file was edited or merged); remove one of the two lines",
                    )
                # An ask, tell or measurement is identified by its id (and run): the copy
                # adds nothing, wherever it stands.
                self.warn(n, f"repeats line {first} exactly; skipped")
                continue
            try:
                self._apply(n, rec)
            except _Bad as exc:
                raise JournalError(self.p, n, str(exc)) from None
        ordered = [self.trials[k] for k in sorted(self.trials)]
        return Contents(
            header=header,
            trials=ordered,
            warnings=self.warnings,
            torn_bytes=self.torn,
            lab=self.lab,
            other=self.other,
            config_changes=self.config_changes,
            lab_line=self.lab_line,
            path=self.p,
        )

    def _header(self, raw: bytes) -> dict[str, Any]:
        n, line = self.lines[0]
        complete = raw.count(b"\n") >= n
        try:
            rec = _load(line)
        except _Bad as exc:
            raise JournalError(self.p, n, f"is not a gaitbo journal: line {n} {exc}") from None
        except json.JSONDecodeError as exc:
            enc = _utf16_like(line)
            if enc is not None:
                raise JournalError(
                    self.p,
                    n,
                    f"is {enc} text without a byte-order mark (every other byte is NUL); "
                    f"gaitbo journals are UTF-8: convert it, e.g. `iconv -f {enc} -t UTF-8`",
                ) from None
            text = line.decode("utf-8", errors="replace")
            if not complete and text.replace(" ", "").startswith('{"type":"header"'):
                raise JournalError(
                    self.p,
                    n,
                    f"the header is incomplete ({len(line)} bytes without a newline): the "
                    "file was cut short while it was created; nothing was recorded in it",
                ) from None
            raise JournalError(
                self.p,
                n,
                f"is not a gaitbo journal: line {n} is not JSON ({exc.msg}: {_short(text)})"
                + _guess_kind(text, self.p),
            ) from None
        if not complete and isinstance(rec, dict) and rec.get("type") == "header":
            # Complete JSON but no newline: the write was cut short; the next append would
            # move it aside as a torn line, leaving a journal without header.
            raise JournalError(
                self.p,
                n,
                f"the header is incomplete ({len(line)} bytes without a newline): the file was "
                "cut short while it was created; nothing was recorded in it",
            )
        if not isinstance(rec, dict) or not isinstance(rec.get("type"), str):
            raise JournalError(
                self.p,
                n,
                f"is not a gaitbo journal: line {n} is JSON but not a gaitbo record "
                f'(no "type"): {_short(line.decode("utf-8", errors="replace"))}',
            )
        if rec["type"] != "header":
            later = next(
                (m for m, ln in self.lines[1:] if b'"type":"header"' in ln.replace(b" ", b"")),
                None,
            )
            if later is not None:
                raise JournalError(
                    self.p,
                    n,
                    f"is a {rec['type']!r} record and the header is at line {later}: the lines "
                    "are out of order (sorted or edited?); the header must come first",
                )
            raise JournalError(
                self.p,
                n,
                f"has no header: line {n} is a {rec['type']!r} record; a gaitbo journal "
                "starts with its header line",
            )
        try:
            self.bounds = _check_header(rec)
        except _Bad as exc:
            raise JournalError(self.p, n, str(exc)) from None
        self.seen[line.strip()] = n
        if rec.get("lab") is not None:
            self.lab, self.lab_line = rec["lab"], n
        return rec

    def _ref(self, n: int, tid: int) -> Trial | None:
        """The trial ``tid`` if it was asked or told already; remember an early reference."""
        t = self.trials.get(tid)
        if t is None:
            self.first_ref.setdefault(tid, n)
        return t

    def _apply(self, n: int, rec: dict[str, Any]) -> None:
        kind = rec["type"]
        if kind == "header":
            raise _Bad(
                "is a second header: two journals were concatenated (e.g. `cat a.jsonl "
                f"b.jsonl`); the first journal ends at line {n - 1}: split the file there"
            )
        if kind == "ask":
            self._ask(n, rec)
        elif kind == "tell":
            self._tell(n, rec)
        elif kind == "measurement":
            self._measurement(n, rec)
        elif kind == "fall":
            self._fall(n, rec)
        elif kind in ("retract", "amend"):
            self._correction(n, rec)
        elif kind in ("claim", "release"):
            self._claim(n, rec)
        elif kind == "config":
            changes = rec.get("changes")
            if not isinstance(changes, dict) or not all(
                isinstance(v, list) and len(v) == 2 for v in changes.values()
            ):
                raise _Bad(f"config record has changes = {changes!r}; need {{name: [old, new]}}")
            self.config_changes.append(rec)
        elif kind == "lab":
            self.lab, self.lab_line = rec, n
        else:
            # Unknown record types are kept for forward compatibility and ignored here.
            self.other.append(rec)

    def _ask(self, n: int, rec: dict[str, Any]) -> None:
        tid = _tid(rec)
        x = _x(rec, self.bounds)
        if tid in self.trials:
            t = self.trials[tid]
            if self.tell_line.get(tid) == t.line:  # the trial was created by its tell
                raise _Bad(
                    f"the ask of trial {tid} comes after its tell (line {self.tell_line[tid]}): "
                    "the lines are out of order (sorted or edited?)"
                )
            raise _Bad(
                f"a second ask of trial {tid} (the first is at line {t.line}); two runs were "
                "written into one file, or it was edited"
            )
        if tid in self.first_ref:
            raise _Bad(
                f"the ask of trial {tid} comes after a record of it at line "
                f"{self.first_ref[tid]}: the lines are out of order (sorted or edited?)"
            )
        source = _opt_str(rec, "source") or "bo"
        self.trials[tid] = Trial(
            id=tid,
            x=x,
            source=source,
            state=_opt_dict(rec, "state"),
            asked=rec.get("time"),
            line=n,
        )

    def _tell(self, n: int, rec: dict[str, Any]) -> None:
        tid = _tid(rec)
        x = _x(rec, self.bounds)
        status, y = _status(rec, "y")
        if tid in self.early and tid not in self.tell_line:
            line, kind = self.early[tid]
            raise _Bad(
                f"the tell of trial {tid} comes after its {kind} (line {line}): the lines are "
                "out of order (sorted or edited?)"
            )
        trial = self.trials.get(tid)
        if trial is None:  # a tell without ask: user data told directly
            if tid in self.first_ref:
                raise _Bad(
                    f"the tell of trial {tid} comes after a record of it at line "
                    f"{self.first_ref[tid]} and there is no ask: the lines are out of order"
                )
            trial = Trial(id=tid, x=x, source=_opt_str(rec, "source") or "user", line=n)
            self.trials[tid] = trial
        elif x != trial.x:
            raise _Bad(
                f"the tell of trial {tid} has x = {x!r}, its ask (line {trial.line}) "
                f"x = {trial.x!r}"
            )
        if tid in self.tell_line:
            self.warn(
                n,
                f"trial {tid} told a second time (first at line {self.tell_line[tid]}); the "
                "first result is kept (correct it with an amend if the second is right)",
            )
            return
        info = _opt_dict(rec, "info") or {}
        trial.y = y
        trial.status = status
        trial.reason = _opt_str(rec, "reason")
        trial.info = info
        trial.told = rec.get("time")
        trial.duration = rec.get("duration")
        trial.falls = _falls(rec)
        trial.seq = self.seq
        trial.claimed_by = trial.claimed_at = None  # a result ends any claim
        self.tell_line[tid] = n
        self.seq += 1

    def _measurement(self, n: int, rec: dict[str, Any]) -> None:
        tid = _tid(rec)
        run = rec.get("run")
        if not _is_int(run) or run < 1:
            raise _Bad(f"measurement of trial {tid} has run = {run!r}; need an integer >= 1")
        status, value = _status(rec, "value")
        trial = self._ref(n, tid)
        if trial is None:
            self.warn(n, f"measurement for unknown trial {tid}; skipped")
            return
        if trial.status != "pending":
            self.warn(n, f"measurement for finished trial {tid} (run {run}); skipped")
            return
        if any(m["run"] == run for m in trial.measurements):
            self.warn(n, f"trial {tid} run {run} recorded twice; the first value is kept")
            return
        trial.measurements.append(
            {
                "run": run,
                "value": value if status == "ok" else None,
                "status": status,
                "reason": _opt_str(rec, "reason"),
                "time": rec.get("time"),
                "fell": _fell(rec, required=False),
            }
        )
        trial.measurements.sort(key=lambda m: m["run"])

    def _fall(self, n: int, rec: dict[str, Any]) -> None:
        tid = _tid(rec)
        run = rec.get("run")
        if not _is_int(run) or run < 1:
            raise _Bad(f"fall of trial {tid} has run = {run!r}; need an integer >= 1")
        fell = _fell(rec, required=True)
        trial = self._ref(n, tid)
        if trial is None:
            self.warn(n, f"fall answer for unknown trial {tid}; skipped")
            return
        if trial.status != "pending":
            self.warn(n, f"fall answer for finished trial {tid} (run {run}); skipped")
            return
        m = next((m for m in trial.measurements if m["run"] == run), None)
        if m is None:
            self.warn(
                n, f"fall answer for trial {tid} run {run}, which has no measurement; skipped"
            )
            return
        if m["fell"] is not None:
            self.warn(n, f"trial {tid} run {run}: fall answered twice; the first answer is kept")
            return
        m["fell"] = fell

    def _correction(self, n: int, rec: dict[str, Any]) -> None:
        tid = _tid(rec)
        kind = rec["type"]
        reason = _opt_str(rec, "reason")
        if kind == "amend":
            status, y = _status(rec, "y")
            info = _opt_dict(rec, "info")
        trial = self._ref(n, tid)
        if trial is None or trial.status == "pending":
            self.early.setdefault(tid, (n, kind))
            what = "unknown trial" if trial is None else "trial"
            tail = "" if trial is None else ", which has no result yet"
            self.warn(n, f"{kind} of {what} {tid}{tail}; skipped")
            return
        applied = dict(rec, line=n)
        if kind == "retract":
            trial.status = "retracted"
        else:
            trial.status, trial.y, trial.reason = status, y, reason
            if info is not None:
                trial.info = info
            if "falls" in rec:
                trial.falls = _falls(rec)
        trial.corrections.append(applied)

    def _claim(self, n: int, rec: dict[str, Any]) -> None:
        tid = _tid(rec)
        owner = rec.get("owner")
        if not isinstance(owner, str) or not owner:
            raise _Bad(f"{rec['type']} of trial {tid} has owner = {owner!r}; need a string")
        trial = self._ref(n, tid)
        if trial is None:
            self.warn(n, f"{rec['type']} of unknown trial {tid}; skipped")
            return
        if rec["type"] == "claim":
            if trial.status == "pending":
                trial.claimed_by, trial.claimed_at = owner, rec.get("time")
        elif trial.claimed_by == owner:
            trial.claimed_by = trial.claimed_at = None


# --------------------------------------------------------------------------- writing
class Journal:
    """An open journal file: append records durably; read it back with :func:`read_journal`."""

    def __init__(self, path: str | os.PathLike[str]):
        self.path = Path(path)

    @classmethod
    def create(cls, path: str | os.PathLike[str], header: dict[str, Any]) -> Journal:
        """Create a new journal with ``header``; refuses to overwrite an existing file."""
        p = Path(path)
        if p.exists() and p.stat().st_size > 0:
            raise FileExistsError(f"journal {p} already exists; resume it instead")
        p.parent.mkdir(parents=True, exist_ok=True)
        journal = cls(p)
        rec = {"type": "header", "format": FORMAT, "version": VERSION, "created": _now()}
        rec.update(header)
        journal._append(rec)
        return journal

    def read(self) -> Contents:
        """Read the file back: ``read_journal(self.path)``."""
        return read_journal(self.path)

    def ask(self, tid: int, x: Any, source: str, state: dict[str, Any] | None = None) -> None:
        """Record that point ``x`` (user units) was handed out as trial ``tid``."""
        rec: dict[str, Any] = {"type": "ask", "id": int(tid), "x": x, "source": source}
        if state is not None:
            rec["state"] = state
        rec["time"] = _now()
        self._append(rec)

    def tell(
        self,
        tid: int,
        x: Any,
        y: float | None,
        status: str = "ok",
        reason: str | None = None,
        info: dict[str, Any] | None = None,
        duration: float | None = None,
        source: str | None = None,
        falls: tuple[int, int] | None = None,
    ) -> None:
        """Record the result of trial ``tid`` (``y`` ``None`` for a failed one); ``falls``
        ``(k, m)``: k of its m runs fell."""
        rec: dict[str, Any] = {"type": "tell", "id": int(tid), "x": x, "y": y, "status": status}
        if reason is not None:
            rec["reason"] = reason
        if info:
            rec["info"] = info
        if duration is not None:
            rec["duration"] = duration
        if source is not None:
            rec["source"] = source
        if falls is not None:
            rec["falls"] = [int(falls[0]), int(falls[1])]
        rec["time"] = _now()
        self._append(rec)

    def measurement(
        self,
        tid: int,
        run: int,
        value: float | None,
        status: str = "ok",
        reason: str | None = None,
        fell: bool | None = None,
    ) -> None:
        """Record run ``run`` (1, 2, ...) of pending trial ``tid``: its value or a failure, and
        ``fell`` (whether the robot fell in it) when known already."""
        rec: dict[str, Any] = {
            "type": "measurement",
            "id": int(tid),
            "run": int(run),
            "value": value,
            "status": status,
        }
        if reason is not None:
            rec["reason"] = reason
        if fell is not None:
            rec["fell"] = bool(fell)
        rec["time"] = _now()
        self._append(rec)

    def fall(self, tid: int, run: int, fell: bool) -> None:
        """Record whether the robot fell in run ``run`` of pending trial ``tid`` (the run's
        ``measurement`` is recorded already)."""
        rec = {"type": "fall", "id": int(tid), "run": int(run), "fell": bool(fell), "time": _now()}
        self._append(rec)

    def lab(self, setup: dict[str, Any]) -> None:
        """Record the lab set-up (units, objective, direction, runs, prior data)."""
        rec: dict[str, Any] = {"type": "lab"}
        rec.update(setup)
        rec["time"] = _now()
        self._append(rec)

    def retract(self, tid: int, reason: str | None = None) -> None:
        """Withdraw trial ``tid``'s result (a ``retract`` record; the journal becomes
        version 2)."""
        rec = {"type": "retract", "id": int(tid), "reason": reason, "time": _now()}
        self._append(rec)

    def amend(
        self,
        tid: int,
        y: float | None,
        status: str = "ok",
        reason: str | None = None,
        info: dict[str, Any] | None = None,
        falls: tuple[int, int] | None = None,
    ) -> None:
        """Replace trial ``tid``'s result: ``y`` with ``status="ok"``, or ``status="failed"``
        (``y`` ``None``) with its ``reason``; ``info`` and ``falls``, when given, replace the
        trial's."""
        if status not in ("ok", "failed"):
            raise ValueError(f"status: need 'ok' or 'failed', got {status!r}")
        if status == "ok" and not _finite_number(y):
            raise ValueError(f"y: an ok result needs a finite number, got {y!r}")
        rec: dict[str, Any] = {
            "type": "amend",
            "id": int(tid),
            "y": None if status == "failed" else float(y),  # type: ignore[arg-type]
            "status": status,
            "reason": reason,
        }
        if info is not None:
            rec["info"] = info
        if falls is not None:
            rec["falls"] = [int(falls[0]), int(falls[1])]
        rec["time"] = _now()
        self._append(rec)

    def config(self, changes: dict[str, tuple[Any, Any] | list[Any]]) -> None:
        """Record an explicit change of settings: ``{name: (old, new)}``."""
        rec = {
            "type": "config",
            "changes": {str(k): [v[0], v[1]] for k, v in changes.items()},
            "time": _now(),
        }
        self._append(rec)

    def claim(self, tid: int, owner: str) -> None:
        """Record that ``owner`` (``"host:pid"``) is measuring pending trial ``tid``."""
        self._append({"type": "claim", "id": int(tid), "owner": owner, "time": _now()})

    def release(
        self, tid: int, owner: str, by: str | None = None, reason: str | None = None
    ) -> None:
        """End ``owner``'s claim of trial ``tid``; ``by`` and ``reason`` when another command
        releases it (a stale claim of a process that is gone)."""
        rec: dict[str, Any] = {"type": "release", "id": int(tid), "owner": owner}
        if by is not None:
            rec["by"] = by
        if reason is not None:
            rec["reason"] = reason
        rec["time"] = _now()
        self._append(rec)

    def _append(self, rec: dict[str, Any]) -> None:
        line = (json.dumps(json_safe(rec), allow_nan=False, separators=(",", ":")) + "\n").encode()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            if _fcntl is not None:
                _fcntl.flock(fd, _fcntl.LOCK_EX)
            self._repair_tail(fd)
            if rec["type"] in VERSION_2_TYPES:
                self._upgrade(fd)
            os.lseek(fd, 0, os.SEEK_END)
            view = memoryview(line)
            while view:
                written = os.write(fd, view)
                view = view[written:]
            os.fsync(fd)
        finally:
            os.close(fd)  # closing releases the lock

    def _upgrade(self, fd: int) -> None:
        """Turn a version-1 header into version 2 in place (one byte), so that an old reader
        refuses the journal instead of ignoring the correction about to be appended."""
        os.lseek(fd, 0, os.SEEK_SET)
        head = b""
        while b"\n" not in head:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                break
            head += chunk
        first = head.split(b"\n", 1)[0]
        try:
            header = json.loads(first.decode("utf-8"))
        except ValueError as exc:
            raise JournalError(
                self.path, 1, f"header is not JSON ({exc}); nothing written"
            ) from None
        if not isinstance(header, dict) or header.get("type") != "header":
            raise JournalError(self.path, 1, "is not a header; nothing written")
        if header.get("version") != 1:
            return
        spots = [m.start(1) for m in re.finditer(rb'"version"\s*:\s*(1)(?![0-9.eE])', first)]
        patched = None
        if len(spots) == 1:
            candidate = first[: spots[0]] + b"2" + first[spots[0] + 1 :]
            if json.loads(candidate.decode("utf-8")) == dict(header, version=2):
                patched = spots[0]
        if patched is None:
            raise JournalError(
                self.path,
                1,
                'cannot mark this version-1 header as version 2 (no single "version": 1 in '
                "it); nothing written",
            )
        os.pwrite(fd, b"2", patched)
        os.fsync(fd)

    def _repair_tail(self, fd: int) -> None:
        """Move a torn last line aside (to ``<path>.torn``) so the next record starts clean.

        Torn means: no trailing newline, or not valid JSON (some file systems leave NUL bytes
        after a crash). Only the last line is ever inspected: it is the only one a crash can tear.
        """
        size = os.lseek(fd, 0, os.SEEK_END)
        if size == 0:
            return
        block = min(size, 1 << 20)
        os.lseek(fd, size - block, os.SEEK_SET)
        data = os.read(fd, block)
        body = data[:-1] if data.endswith(b"\n") else data
        cut = body.rfind(b"\n")
        start = size - block + cut + 1 if cut >= 0 else size - block
        last = body[cut + 1 :]
        if data.endswith(b"\n") and (not last.strip() or not _torn(last)):
            return
        with open(str(self.path) + ".torn", "ab") as side:
            side.write(data[len(data) - (size - start) :] + b"\n")
            side.flush()
            os.fsync(side.fileno())
        os.ftruncate(fd, start)
        os.fsync(fd)
