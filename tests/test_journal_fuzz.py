"""Journal fuzzer: damaged and wrong files never lose a finished trial in silence.

A small journal with every record type (asks with optimizer state, session runs, ok, failed
and user trials, a retraction, an amendment, a claim and its release, a settings change, a
non-ASCII reason) is damaged in every way of one family at a time:

* truncated at every byte (a crash, a full disk, a copy cut short);
* one line duplicated at every other position (a copy-paste, a sync tool);
* one line moved to every other position, every pair of lines swapped (an edit, a sort);
* concatenated with itself, with another journal, with a torn prefix of itself;
* re-encoded (UTF-16/32 with and without byte-order mark, UTF-8 with BOM, latin-1, cp1252),
  whole or one line at a time;
* replaced by a wrong file (a space file, CSV, PNG, pretty-printed JSON, another tool's JSON
  lines, random bytes, a directory);
* one byte overwritten at seeded random places.

Reading must then either succeed or raise :class:`gaitbo.journal.JournalError` (a
``ValueError``) naming the file and the line; never another exception. When it succeeds:

* truncations and duplicates: the trials read are exactly those of the intact lines (an
  independent interpreter below replays the records);
* moves, swaps, concatenations: every trial finished before the first damaged line is still
  there with one of the results recorded for it, and no trial has a result that is not in the
  file (nothing lost, nothing invented);
* byte overwrites: only "no other exception" is required: without a checksum a digit changed
  inside a number reads as another number; how often that happened is counted, not hidden.

``python tests/test_journal_fuzz.py`` prints the counts (RELIABILITY.md has them).
"""

from __future__ import annotations

import codecs
import json
import os
import random
import sys
from pathlib import Path
from typing import Any

from gaitbo.journal import JournalError, read_journal

ROOT = Path(__file__).resolve().parents[1]

RECORDS: list[dict[str, Any]] = [
    {"type": "header", "format": "gaitbo-journal", "version": 2,
     "created": "2026-12-13T09:05:50.014+00:00", "gaitbo": "0.1.0",
     "space": {"names": ["hip", "duty"], "bounds": [[140.0, 180.0], [0.0, 1.0]]},
     "config": {"seed": 7, "n_init": 3, "kernel": "se_ard"}},
    {"type": "lab", "parameters": [{"name": "hip", "low": 140.0, "high": 180.0, "unit": "°"},
                                   {"name": "duty", "low": 0.0, "high": 1.0, "unit": ""}],
     "objective": {"name": "walking speed", "unit": "m/s", "direction": "maximize", "runs": 2},
     "space_file": "space.toml", "time": "t01"},
    {"type": "ask", "id": 0, "x": [163.89901358214428, 0.6985018593250875], "source": "init",
     "time": "t02"},
    {"type": "claim", "id": 0, "owner": "lab-pc:4242", "time": "t03"},
    {"type": "measurement", "id": 0, "run": 1, "value": 0.31, "status": "ok", "time": "t04"},
    {"type": "measurement", "id": 0, "run": 2, "value": 0.29, "status": "ok", "time": "t05"},
    {"type": "tell", "id": 0, "x": [163.89901358214428, 0.6985018593250875],
     "y": -0.30000000000000004, "status": "ok",
     "info": {"objective": "walking speed", "unit": "m/s", "direction": "maximize",
              "runs": [0.31, 0.29], "measured": 0.30000000000000004}, "source": "init",
     "time": "t06"},
    {"type": "ask", "id": 1, "x": [179.38681083719104, 0.6881496033383834], "source": "init",
     "state": {"log_hyperparameters": [-1.2, -1.2, -0.49, -4.6], "n_fit": 1, "n_refits": 1},
     "time": "t07"},
    {"type": "tell", "id": 1, "x": [179.38681083719104, 0.6881496033383834], "y": None,
     "status": "failed", "reason": "gefallen über die Kante", "source": "init", "time": "t08"},
    {"type": "ask", "id": 2, "x": [155.9595506791216, 0.5127324315750559], "source": "init",
     "time": "t09"},
    {"type": "tell", "id": 2, "x": [155.9595506791216, 0.5127324315750559], "y": -10.0,
     "status": "ok", "info": {"measured": 10.0, "runs": [10.0]}, "source": "init",
     "time": "t10"},
    {"type": "retract", "id": 2, "reason": "typo: 1_0 read as 10", "time": "t11"},
    {"type": "tell", "id": 3, "x": [150.0, 0.25], "y": -0.2, "status": "ok", "source": "user",
     "time": "t12"},
    {"type": "amend", "id": 3, "y": -0.22, "status": "ok", "reason": None,
     "info": {"measured": 0.22}, "time": "t13"},
    {"type": "config", "changes": {"kernel": ["se_ard", "matern52"]}, "time": "t14"},
    {"type": "ask", "id": 4, "x": [170.5, 0.125], "source": "bo", "time": "t15"},
    {"type": "claim", "id": 4, "owner": "lab-pc:4343", "time": "t16"},
    {"type": "release", "id": 4, "owner": "lab-pc:4343", "time": "t17"},
    {"type": "ask", "id": 5, "x": [141.0, 0.9], "source": "bo", "time": "t18"},
    {"type": "tell", "id": 5, "x": [141.0, 0.9], "y": -0.05, "status": "ok",
     "info": {"measured": 0.05, "energy_J": 41.5}, "source": "bo", "time": "t19"},
]  # fmt: skip
LINES = [(json.dumps(r, ensure_ascii=False) + "\n").encode() for r in RECORDS]
RAW = b"".join(LINES)
FINISHED = ("ok", "failed", "retracted")

OTHER = [  # a second, different journal (concatenations)
    dict(RECORDS[0], created="2026-12-14T10:00:00.000+00:00", config={"seed": 8}),
    {"type": "ask", "id": 0, "x": [150.0, 0.5], "source": "init", "time": "u1"},
    {"type": "tell", "id": 0, "x": [150.0, 0.5], "y": -0.4, "status": "ok", "time": "u2"},
]
OTHER_RAW = b"".join((json.dumps(r) + "\n").encode() for r in OTHER)


def interpret(records: list[dict[str, Any]]) -> dict[int, tuple[str, float | None]]:
    """Trial id -> (status, y) of intact records, replayed independently of the reader."""
    state: dict[int, tuple[str, float | None]] = {}
    for r in records[1:]:
        kind, tid = r["type"], r.get("id")
        if kind == "ask":
            state[tid] = ("pending", None)
        elif kind == "tell" and state.get(tid, ("pending",))[0] == "pending":
            state[tid] = (r["status"], r["y"] if r["status"] == "ok" else None)
        elif kind == "retract":
            state[tid] = ("retracted", state[tid][1])
        elif kind == "amend":
            state[tid] = (r["status"], r["y"] if r["status"] == "ok" else None)
    return state


FULL = interpret(RECORDS)


def _results_in_file() -> dict[int, set[tuple[str, float | None]]]:
    """Every result the file records for each trial (its tell, its amends; retracted)."""
    out: dict[int, set[tuple[str, float | None]]] = {}
    for r in RECORDS:
        if r["type"] in ("tell", "amend"):
            out.setdefault(r["id"], set()).add(
                (r["status"], r["y"] if r["status"] == "ok" else None)
            )
    for r in RECORDS:
        if r["type"] == "retract":
            out[r["id"]] |= {("retracted", y) for _, y in out[r["id"]]}
    return out


RESULTS = _results_in_file()


def _state(path: Path) -> dict[int, tuple[str, float | None]]:
    c = read_journal(path)
    return {t.id: (t.status, t.y if t.status != "failed" else None) for t in c.trials}


class Tally:
    """Counts per family: cases, reads that succeeded, JournalErrors, losses, other errors."""

    def __init__(self) -> None:
        self.rows: dict[str, dict[str, int]] = {}
        self.failures: list[str] = []

    def row(self, family: str) -> dict[str, int]:
        return self.rows.setdefault(
            family, {"cases": 0, "read": 0, "refused": 0, "lost": 0, "other": 0, "changed": 0}
        )

    def run(self, family: str, path: Path, data: bytes | None, check: Any, label: str) -> None:
        """Write ``data`` (None: leave ``path`` as it is), read, and apply ``check``."""
        row = self.row(family)
        row["cases"] += 1
        if data is not None:
            path.write_bytes(data)
        try:
            got = _state(path)
        except JournalError as exc:
            row["refused"] += 1
            whole_file = exc.line is None
            if str(path) not in str(exc) or (whole_file and not _whole_file_problem(path)):
                row["other"] += 1
                self.failures.append(f"{family} {label}: error without file/line: {exc}")
            return
        except Exception as exc:  # noqa: BLE001 - exactly what the fuzzer looks for
            row["other"] += 1
            self.failures.append(f"{family} {label}: {type(exc).__name__}: {exc}")
            return
        row["read"] += 1
        verdict = check(got)
        if verdict == "changed":
            row["changed"] += 1
        elif verdict:
            row["lost"] += 1
            self.failures.append(f"{family} {label}: {verdict}")


def _whole_file_problem(path: Path) -> bool:
    return path.is_dir() or not path.read_bytes().strip()


def exact(expected: dict[int, tuple[str, float | None]]) -> Any:
    def check(got: dict[int, tuple[str, float | None]]) -> str | None:
        return None if got == expected else f"read {got}, expected {expected}"

    return check


def intact(before: dict[int, tuple[str, float | None]]) -> Any:
    """Nothing lost (trials finished in ``before`` still have a recorded result), nothing
    invented (no result that the file does not record)."""

    def check(got: dict[int, tuple[str, float | None]]) -> str | None:
        for tid, (status, _y) in before.items():
            if status in FINISHED and got.get(tid) not in RESULTS[tid]:
                return f"trial {tid} finished before the damage reads as {got.get(tid)}"
        for tid, result in got.items():
            if result[0] in FINISHED and result not in RESULTS.get(tid, set()):
                return f"trial {tid} reads as {result}, which the file does not record"
        return None

    return check


def fuzz(folder: Path) -> Tally:
    """Run every family of damage in ``folder``; returns the tally."""
    tally = Tally()
    p = folder / "trials.jsonl"
    n = len(LINES)
    ends = [sum(len(x) for x in LINES[: k + 1]) for k in range(n)]  # byte after line k

    # Truncation at every byte: exactly the complete lines are read (no header: refused).
    for cut in range(len(RAW) + 1):
        complete = sum(1 for e in ends if e <= cut)
        expected = interpret(RECORDS[:complete]) if complete else None
        check = exact(expected) if expected is not None else (lambda got: "read without header")
        tally.run("truncated at every byte", p, RAW[:cut], check, f"cut={cut}")

    # One line duplicated at every other position: refused, or read exactly as intact.
    for i in range(n):
        for j in range(1, n + 1):
            if j in (i, i + 1):
                continue
            lines = LINES[:j] + [LINES[i]] + LINES[j:]
            tally.run("line duplicated", p, b"".join(lines), exact(FULL), f"line {i} at {j}")

    # One line moved, two lines swapped.
    for i in range(n):
        for j in range(n):
            if j in (i, i + 1):
                continue
            lines = list(LINES)
            lines.insert(j if j < i else j - 1, lines.pop(i))
            first = min(i, j)
            check = intact(interpret(RECORDS[:first]))
            tally.run("line moved", p, b"".join(lines), check, f"line {i} to {j}")
    for i in range(n):
        for j in range(i + 1, n):
            lines = list(LINES)
            lines[i], lines[j] = lines[j], lines[i]
            check = intact(interpret(RECORDS[:i]))
            tally.run("two lines swapped", p, b"".join(lines), check, f"{i}<->{j}")

    # Concatenations.
    cases = {"itself twice": RAW + RAW, "with another journal": RAW + OTHER_RAW,
             "another journal first": OTHER_RAW + RAW,
             "with another journal's records": RAW + OTHER_RAW.split(b"\n", 1)[1]}  # fmt: skip
    for cut in range(97, len(RAW), 97):
        cases[f"torn prefix ({cut} bytes) then itself"] = RAW[:cut] + RAW
    for label, data in cases.items():
        tally.run("concatenated", p, data, intact(FULL), label)

    # Encodings: the whole file, and one line at a time.
    text = RAW.decode("utf-8")
    encodings = {"utf-16": text.encode("utf-16"), "utf-16-le": text.encode("utf-16-le"),
                 "utf-16-be": text.encode("utf-16-be"), "utf-32": text.encode("utf-32"),
                 "utf-32-be": text.encode("utf-32-be"), "utf-8 with BOM": codecs.BOM_UTF8 + RAW,
                 "latin-1": text.encode("latin-1"), "cp1252": text.encode("cp1252")}  # fmt: skip
    for label, data in encodings.items():
        tally.run("re-encoded", p, data, intact({}), label)
    for i, line in enumerate(LINES):
        try:
            other = line.decode().encode("latin-1")
        except UnicodeEncodeError:  # pragma: no cover - every line is latin-1 here
            continue
        if other != line:
            lines = LINES[:i] + [other] + LINES[i + 1 :]
            check = intact(interpret(RECORDS[:i]))
            tally.run("re-encoded", p, b"".join(lines), check, f"line {i} in latin-1")

    # Wrong files.
    png = next((ROOT / "docs" / "img").glob("*.png")).read_bytes()[:4096]
    wrong = {
        "space file": (ROOT / "examples" / "fox_space.toml").read_bytes(),
        "CSV": b"hip,duty,speed\n150,0.5,0.3\n",
        "PNG": png,
        "pretty JSON": json.dumps(RECORDS[0], indent=2).encode(),
        "JSON results": json.dumps({"recommended_x": 0.1, "evaluations": 12}).encode() + b"\n",
        "other JSON lines": b'{"event": "start"}\n{"event": "stop"}\n',
        "empty": b"",
        "blank lines": b"\n\n   \n",
        "null": b"null\n",
        "empty object": b"{}\n",
        "Python": (ROOT / "python" / "gaitbo" / "journal.py").read_bytes()[:2000],
    }
    rng = random.Random(21)
    for k in range(25):
        wrong[f"random bytes {k}"] = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 600)))
    for label, data in wrong.items():
        tally.run("wrong file", p, data, lambda got: "a wrong file was read", label)
    folder_as_journal = folder / "a-folder.jsonl"
    folder_as_journal.mkdir(exist_ok=True)
    tally.run("wrong file", folder_as_journal, None, lambda got: "a folder was read", "folder")

    # One byte overwritten at random places: no exception but JournalError.
    for _ in range(400):
        pos = rng.randrange(len(RAW))
        data = RAW[:pos] + bytes([rng.randrange(256)]) + RAW[pos + 1 :]

        def changed(got, data=data):
            return None if data == RAW or got == FULL else "changed"

        tally.run("one byte overwritten", p, data, changed, f"pos={pos}")
    return tally


def _scratch() -> Any:
    """A temporary folder in memory when there is one (some 4,000 small files are written;
    on a busy disk that takes 4x longer), else on disk."""
    import tempfile

    shm = Path("/dev/shm")
    return tempfile.TemporaryDirectory(
        dir=shm if shm.is_dir() and os.access(shm, os.W_OK) else None
    )


def test_fuzzed_journals_lose_nothing_in_silence():
    with _scratch() as folder:
        tally = fuzz(Path(folder))
    assert tally.failures == []
    rows = tally.rows
    assert all(r["lost"] == 0 and r["other"] == 0 for r in rows.values())
    # Each family did what it is for: truncations mostly read (torn tail skipped), wrong
    # files and whole-file re-encodings were all refused.
    assert rows["truncated at every byte"]["cases"] == len(RAW) + 1
    assert rows["truncated at every byte"]["read"] == len(RAW) + 1 - len(LINES[0])
    assert rows["wrong file"]["refused"] == rows["wrong file"]["cases"]
    whole = rows["re-encoded"]
    assert whole["refused"] == whole["cases"]
    assert rows["concatenated"]["refused"] == rows["concatenated"]["cases"]
    assert rows["line duplicated"]["read"] > 0 and rows["line duplicated"]["refused"] > 0


def _table(tally: Tally) -> str:
    lines = [
        "| damage | cases | read | refused (JournalError with file and line) | data lost "
        "| other exceptions |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for family, r in tally.rows.items():
        note = f" ({r['changed']} read with a changed value)" if r["changed"] else ""
        lines.append(
            f"| {family} | {r['cases']} | {r['read']}{note} | {r['refused']} | {r['lost']} "
            f"| {r['other']} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    with _scratch() as d:
        result = fuzz(Path(d))
    print(_table(result))
    for failure in result.failures:
        print("FAILURE:", failure)
    sys.exit(1 if result.failures else 0)
