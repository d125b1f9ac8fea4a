"""Integrity of the lab commands where the user meets them: the ``gaitbo`` command line.

Each test is a case that once lost, misattributed or silently changed a measurement, or
answered a journal problem with a traceback or the wrong diagnosis: two sessions on one
journal, a session killed mid-trial, ``observe`` after a session saved some runs, typos that
need retracting or amending, ``--info`` keys that shadow a trial's own fields, a space file
whose unit or direction changed, lenient number parsing, too few digits in the table, and the
exit status of every kind of failure (docs/robot.md, "Exit status").

Commands run through ``gaitbo.cli.main`` in child processes. Cases that only check a
command's answer run as a batch in one child (one interpreter start for many commands, each
with its own captured stdout/stderr and fresh warning filters); sessions and signals get a
process each.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from gaitbo import lab
from gaitbo.journal import read_journal

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and flock")

CLI = [sys.executable, "-u", "-c", "import sys; from gaitbo.cli import main; sys.exit(main())"]
BATCH = r"""
import contextlib, io, json, sys, warnings
from gaitbo.cli import main
results = []
for argv in json.loads(sys.stdin.read()):
    out, err = io.StringIO(), io.StringIO()
    warnings.simplefilter("default")  # as in a fresh process: every warning is shown
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse
            rc = exc.code
    results.append({"rc": rc, "out": out.getvalue(), "err": err.getvalue()})
print(json.dumps(results))
"""

SPACE = """
[parameters.hip]
low = 140
high = 180
unit = "deg"

[parameters.duty]
low = 0
high = 1

[objective]
name = "walking speed"
unit = "m/s"
direction = "maximize"
runs = 3

[optimizer]
seed = 7
n_init = 3
"""


def gaitbo(*args, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        CLI + [str(a) for a in args], input=stdin, capture_output=True, text=True, timeout=120
    )


def batch(*commands) -> list[dict]:
    """Run each command (a list of arguments) through ``gaitbo.cli.main`` in one child."""
    argvs = [[str(a) for a in c] for c in commands]
    r = subprocess.run(
        [sys.executable, "-c", BATCH],
        input=json.dumps(argvs),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def quiet(*args) -> str:
    """Run a lab command in this process (fast set-up); it must succeed."""
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = lab.main([str(a) for a in args])
    assert rc == 0, (args, out.getvalue(), err.getvalue())
    return out.getvalue()


def one_clean_line(err: str, prefix: str) -> str:
    """``err`` is exactly one line, starting with ``prefix``, with no Python internals."""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(prefix), err
    for internal in ("Traceback", "Warning:", "site-packages", ".py:", "warnings.warn"):
        assert internal not in err, err
    return lines[0]


@pytest.fixture
def space(tmp_path) -> Path:
    p = tmp_path / "space.toml"
    p.write_text(SPACE)
    return p


def records(journal) -> list[dict]:
    return [json.loads(line) for line in Path(journal).read_text().splitlines()]


def recorded_values(journal, tid) -> list[float]:
    """Every run value the journal holds for trial ``tid``: session measurements, plus the
    runs of its tell that no measurement accounts for (each typed value should be here once)."""
    recs = records(journal)
    meas = [r["value"] for r in recs if r["type"] == "measurement" and r["id"] == tid]
    tells = [r for r in recs if r["type"] == "tell" and r["id"] == tid]
    extra: list[float] = []
    for t in tells:
        runs = list((t.get("info") or {}).get("runs") or [])
        for v in meas:
            assert v in runs, f"measurement {v} of trial {tid} missing from its result {runs}"
            runs.remove(v)
        extra += runs
    return meas + extra


# ---------------------------------------------------------------------------- sessions
def _reader(stream, sink: list[str]) -> threading.Thread:
    def run():
        while True:
            chunk = stream.read1(4096)
            if not chunk:
                return
            sink.append(chunk.decode())

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


class Session:
    """``gaitbo session`` in a child process, driven through its stdin."""

    def __init__(self, *args):
        self.p = subprocess.Popen(
            CLI + ["session", *map(str, args)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        self.out: list[str] = []
        self.err: list[str] = []
        self.threads = [_reader(self.p.stdout, self.out), _reader(self.p.stderr, self.err)]
        self.seen = 0

    def expect(self, text: str, timeout: float = 60.0) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            full = "".join(self.out)
            i = full.find(text, self.seen)
            if i >= 0:
                chunk = full[self.seen : i + len(text)]
                self.seen = i + len(text)
                return chunk
            if self.p.poll() is not None:
                time.sleep(0.1)
                if text not in "".join(self.out)[self.seen :]:
                    break
            time.sleep(0.01)
        raise AssertionError(
            f"{text!r} not in {''.join(self.out)[self.seen :]!r}; stderr {''.join(self.err)!r}"
        )

    def send(self, line: str) -> None:
        self.p.stdin.write((line + "\n").encode())
        self.p.stdin.flush()

    def wait(self) -> int:
        rc = self.p.wait(timeout=60)
        for th in self.threads:
            th.join(timeout=10)
        for stream in (self.p.stdin, self.p.stdout, self.p.stderr):
            try:
                stream.close()
            except BrokenPipeError:
                pass
        return rc

    def kill(self, sig: int = signal.SIGKILL) -> int:
        self.p.send_signal(sig)
        return self.wait()

    def quit(self) -> int:
        self.send("q")
        return self.wait()

    def out_text(self) -> str:
        return "".join(self.out)

    @property
    def stderr(self) -> str:
        return "".join(self.err)


PROMPT = "(f = failed, s = skip, q = quit): "


# ---------------------------------------------------------------------------- journal errors
def test_journal_problems_are_one_line_with_the_right_diagnosis_and_exit_3(tmp_path, space):
    good = tmp_path / "good.jsonl"
    quiet("suggest", "--space", space, "--journal", good)
    quiet("observe", "--journal", good, "--runs", "0.1", "0.2", "0.3")
    quiet("suggest", "--journal", good)
    quiet("observe", "--journal", good, "--runs", "0.2", "0.2", "0.2")
    raw = good.read_bytes()
    lines = raw.splitlines(keepends=True)
    files = {
        "empty.jsonl": b"",
        "corrupt.jsonl": lines[0] + lines[1][:30] + b"\n" + b"".join(lines[2:]),
        "utf16.jsonl": raw.decode().encode("utf-16"),
        "bom.jsonl": b"\xef\xbb\xbf" + raw,
        "twice.jsonl": raw + raw,
        "reordered.jsonl": lines[0] + lines[1] + lines[3] + lines[2] + b"".join(lines[4:]),
        "nan.jsonl": raw.replace(b'"y":-0.2', b'"y":NaN', 1),
    }
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    (tmp_path / "folder.jsonl").mkdir()
    cases = [
        (["status", "--journal", tmp_path / "empty.jsonl"], "is empty (0 bytes)"),
        (["status", "--journal", space], "is not a gaitbo journal: line 2 is not JSON"),
        (["observe", "--journal", space, "--value", "1"], "looks like a TOML file"),
        (["status", "--journal", tmp_path / "corrupt.jsonl"], ", line 2: is not valid JSON"),
        (["status", "--journal", tmp_path / "utf16.jsonl"], "is UTF-16LE text"),
        (["status", "--journal", tmp_path / "bom.jsonl"], "UTF-8 byte-order mark"),
        (["status", "--journal", tmp_path / "twice.jsonl"], "repeats the header (line 1)"),
        (["status", "--journal", tmp_path / "reordered.jsonl"], "out of order"),
        (["status", "--journal", tmp_path / "nan.jsonl"], "non-finite number NaN"),
        (["status", "--journal", tmp_path / "folder.jsonl"], "is a directory"),
        (["status", "--journal", tmp_path / "missing.jsonl"], "does not exist; start it with"),
        # The journal under a path whose folder is a file (os.makedirs: FileExistsError).
        (["suggest", "--space", space, "--journal", space / "j.jsonl"], "is not a folder"),
    ]
    results = batch(*[argv for argv, _ in cases])
    for (argv, message), r in zip(cases, results):
        assert r["rc"] == lab.EXIT_JOURNAL, (argv, r)
        line = one_clean_line(r["err"], f"gaitbo {argv[0]}: error: journal ")
        assert message in line, (argv, line)
        assert r["out"] == ""
    assert not (tmp_path / "missing.jsonl.lock").exists()


def test_a_torn_last_line_is_one_warning_line_and_the_commands_go_on(tmp_path, space):
    j = tmp_path / "j.jsonl"
    quiet("suggest", "--space", space, "--journal", j)
    quiet("observe", "--journal", j, "--runs", "0.1", "0.2", "0.3")
    quiet("suggest", "--journal", j)
    raw = j.read_bytes()
    j.write_bytes(raw[:-20])  # a power cut during the ask of trial 1
    n = raw.count(b"\n")
    r = gaitbo("status", "--journal", j)
    assert r.returncode == 0, r.stderr
    line = one_clean_line(r.stderr, f"gaitbo status: warning: journal {j}, line {n}: ")
    assert "last line is torn" in line and "skipped" in line
    r = gaitbo("suggest", "--journal", j, "--json")  # writes: the torn bytes are moved aside
    assert r.returncode == 0, r.stderr
    one_clean_line(r.stderr, "gaitbo suggest: warning: ")
    assert json.loads(r.stdout)["trials"][0]["id"] == 1  # stdout stays machine-readable
    assert (tmp_path / "j.jsonl.torn").exists() and read_journal(j).warnings == []


# ---------------------------------------------------------------------------- two operators
def test_two_sessions_get_different_trials_and_keep_their_own_values(tmp_path, space):
    j = tmp_path / "j.jsonl"
    a = Session("--space", space, "--journal", j)
    a.expect("# trial 0 (init)")
    a.expect(PROMPT)
    b = Session("--journal", j)
    b.expect("# trial 1 (init)")  # trial 0 is claimed by the first session
    b.expect(PROMPT)
    typed = {0: ["0.31", "0.29", "0.33"], 1: ["0.12", "0.14", "0.13"]}
    for k in range(3):  # interleaved, as two people at two robots type
        a.send(typed[0][k])
        b.send(typed[1][k])
        if k < 2:
            a.expect(f"run {k + 2}/3")
            b.expect(f"run {k + 2}/3")
    a.expect("trial 0: walking speed = 0.31 m/s (mean of 0.31, 0.29, 0.33)")
    b.expect("trial 1: walking speed = 0.13 m/s (mean of 0.12, 0.14, 0.13)")
    a.expect("# trial ")
    b.expect("# trial ")
    a.expect(PROMPT)
    b.expect(PROMPT)
    shown = [int(x.out_text().rsplit("# trial ", 1)[1].split()[0]) for x in (a, b)]
    assert sorted(shown) == [2, 3]  # each a new trial, again not the other session's
    assert a.quit() == 0 and b.quit() == 0
    for tid in (0, 1):
        assert recorded_values(j, tid) == [float(v) for v in typed[tid]]
    c = read_journal(j)
    assert [t.claimed_by for t in c.pending] == [None, None]  # both released on quit
    assert "not recorded" not in "".join(a.out + b.out)


def test_a_killed_sessions_claim_is_released_with_a_message(tmp_path, space):
    j = tmp_path / "j.jsonl"
    a = Session("--space", space, "--journal", j)
    a.expect(PROMPT)
    a.send("0.31")
    a.expect("run 2/3")
    pid = a.p.pid
    observe = gaitbo("observe", "--journal", j, "--runs", "0.3", "0.3")
    assert observe.returncode == lab.EXIT_IN_USE
    line = one_clean_line(observe.stderr, "gaitbo observe: error: trial 0 is being measured by ")
    assert f"{socket.gethostname()}:{pid}" in line and line.endswith("(nothing recorded)")
    assert a.kill() == -signal.SIGKILL  # the terminal dies with the claim in the journal
    assert read_journal(j).trials[0].claimed_by == f"{socket.gethostname()}:{pid}"
    b = Session("--journal", j)
    b.expect("# trial 0 (init, resumed)")
    b.expect("run 1/3: 0.31 (recorded earlier)")
    b.expect("run 2/3")
    assert (
        f"trial 0 was claimed by session {socket.gethostname()}:{pid}, which is no longer "
        "running; released" in b.stderr
    )
    b.send("0.29")
    b.send("0.33")
    b.expect("trial 0: walking speed = 0.31 m/s (mean of 0.31, 0.29, 0.33)")
    assert b.quit() == 0
    assert recorded_values(j, 0) == [0.31, 0.29, 0.33]


def test_observe_on_a_claimed_trial_is_refused_then_forced_and_the_session_is_told(tmp_path, space):
    j = tmp_path / "j.jsonl"
    s = Session("--space", space, "--journal", j)
    s.expect("# trial 0 (init)")
    s.expect(PROMPT)
    r = gaitbo("observe", "--journal", j, "--id", "0", "--value", "0.3")
    assert r.returncode == lab.EXIT_IN_USE and "add --force" in r.stderr
    r = gaitbo("observe", "--journal", j, "--id", "0", "--runs", "0.3", "0.31", "0.32", "--force")
    assert r.returncode == 0, r.stderr
    s.send("0.2")  # typed at the session for trial 0, which is now recorded
    s.expect(
        "not recorded: '0.2' for trial 0 run 1: the trial was recorded by another command "
        "meanwhile (ok)"
    )
    s.expect("# trial 1 (init)")
    s.expect(PROMPT)
    assert s.quit() == 0
    assert recorded_values(j, 0) == [0.3, 0.31, 0.32]
    assert 0.2 not in recorded_values(j, 1)


def test_observe_merges_the_runs_a_session_saved(tmp_path, space):
    j = tmp_path / "j.jsonl"
    s = Session("--space", space, "--journal", j)
    s.expect(PROMPT)
    s.send("0.31")
    s.expect("run 2/3")
    assert s.quit() == 0  # run 1 saved, the trial released
    r = gaitbo("observe", "--journal", j, "--value", "0.3")
    assert r.returncode == lab.EXIT_USAGE
    assert "trial 0 already has 1 run(s) from a session (0.31)" in r.stderr
    r = gaitbo("observe", "--journal", j, "--runs", "0.29", "0.33")
    assert r.returncode == 0, r.stderr
    assert (
        "trial 0: recorded walking speed = 0.31 m/s (mean of 0.31, 0.29, 0.33; the first 1 "
        "recorded earlier)" in r.stdout
    )
    (tell,) = [x for x in records(j) if x["type"] == "tell"]
    assert tell["info"]["runs"] == [0.31, 0.29, 0.33]
    assert tell["info"]["measured"] == pytest.approx(0.31, abs=1e-15)
    assert tell["y"] == -tell["info"]["measured"]
    assert recorded_values(j, 0) == [0.31, 0.29, 0.33]  # each run once


# ---------------------------------------------------------------------------- corrections
def test_retract_and_amend_change_status_and_the_model(tmp_path, space):
    j = tmp_path / "j.jsonl"
    for v in ("0.21", "10", "0.18", "0.2"):  # trial 1: "1_0" meant 1.0, recorded as 10
        quiet("suggest", "--space", space, "--journal", j)
        quiet("observe", "--journal", j, "--value", v)
    quiet("suggest", "--journal", j)  # trial 4 pending
    before = j.read_bytes()
    status = json.loads(quiet("status", "--journal", j, "--json"))
    assert status["recommendation"]["trial"] == 1 and status["recommendation"]["mean"] > 5
    results = batch(
        ["retract", "--journal", j, "--id", "1", "--reason", "typo: 1_0"],
        ["retract", "--journal", j, "--id", "1"],
        ["retract", "--journal", j, "--id", "4"],
        ["retract", "--journal", j, "--id", "9"],
        ["amend", "--journal", j, "--id", "2", "--runs", "0.05", "0.07"],
        ["amend", "--journal", j, "--id", "3", "--failed", "--reason", "cable loose"],
        ["amend", "--journal", j, "--id", "4", "--value", "0.3"],
        ["amend", "--journal", j, "--id", "0", "--value", "0.1", "--failed"],
        ["status", "--journal", j, "--json"],
        ["status", "--journal", j],
    )
    rc = [r["rc"] for r in results]
    assert rc == [0, 2, 2, 2, 0, 0, 2, 2, 0, 0], results
    assert (
        "trial 1: retracted (typo: 1_0); its result (walking speed = 10 m/s) no longer"
        in (results[0]["out"])
    )
    assert "already retracted" in results[1]["err"]
    assert "trial 4 has no result yet" in results[2]["err"]
    assert "no trial 9" in results[3]["err"]
    assert (
        "trial 2: amended: walking speed = 0.18 m/s -> walking speed = 0.06 m/s"
        in (results[4]["out"])
    )
    assert "give one of --value V, --runs" in results[7]["err"]
    for r in results[1:4] + results[6:8]:
        one_clean_line(r["err"], "gaitbo ")
        assert r["err"].rstrip().endswith("(nothing recorded)")
    # Append-only: every earlier byte is kept; the corrections are new records.
    after = j.read_bytes()
    assert after.startswith(before.replace(b'"version":1', b'"version":2'))
    assert [x["type"] for x in records(j)[-3:]] == ["retract", "amend", "amend"]
    status = json.loads(results[8]["out"])
    by_id = {t["id"]: t for t in status["trials"]}
    assert by_id[1]["status"] == "retracted" and by_id[1]["value"] is None
    assert by_id[2]["value"] == pytest.approx(0.06) and by_id[2]["runs"] == [0.05, 0.07]
    assert by_id[3]["status"] == "failed" and by_id[3]["reason"] == "cable loose"
    assert status["n_finished"] == 3 and status["n_retracted"] == 1
    # The model uses the corrected data: the 10 m/s typo no longer leads.
    rec = status["recommendation"]
    assert rec["trial"] == 0 and rec["mean"] < 0.5
    table = results[9]["out"]
    assert "retracted (typo: 1_0)" in table and "ok (amended)" in table
    assert "failed (cable loose) (amended)" in table
    assert "1 retracted" in table.splitlines()[0]


def test_info_cannot_overwrite_reserved_fields(tmp_path, space):
    j = tmp_path / "j.jsonl"
    quiet("suggest", "--space", space, "--journal", j)
    before = j.read_bytes()
    keys = ["measured", "runs", "direction", "objective", "unit", "y", "status", "id"]
    results = batch(
        *[["observe", "--journal", j, "--value", "0.3", "--info", f"{k}=1"] for k in keys],
        ["observe", "--journal", j, "--value", "0.3", "--info", "energy=1", "energy=2"],
        ["observe", "--journal", j, "--value", "0.3", "--info", "energy=1_0"],
    )
    for k, r in zip(keys, results):
        assert r["rc"] == lab.EXIT_USAGE
        line = one_clean_line(r["err"], "gaitbo observe: error: --info: ")
        assert f"key {k!r} is reserved" in line and line.endswith("(nothing recorded)")
    assert "key 'energy' given twice" in results[-2]["err"]
    assert "'1_0' contains '_'" in results[-1]["err"]
    assert j.read_bytes() == before
    quiet("observe", "--journal", j, "--value", "0.3", "--info", "energy_J=41.5", "note=hot")
    info = read_journal(j).trials[0].info
    assert info["measured"] == 0.3 and info["energy_J"] == 41.5 and info["note"] == "hot"


def test_a_changed_unit_direction_or_objective_is_refused_never_relabelled(tmp_path, space):
    j = tmp_path / "j.jsonl"
    quiet("suggest", "--space", space, "--journal", j)
    quiet("observe", "--journal", j, "--runs", "0.3", "0.3", "0.3")
    before = j.read_bytes()
    edits = {
        "cm.toml": ('unit = "m/s"', 'unit = "cm/s"'),
        "min.toml": ('direction = "maximize"', 'direction = "minimize"'),
        "rad.toml": ('unit = "deg"', 'unit = "rad"'),
        "energy.toml": ('name = "walking speed"', 'name = "energy"'),
        "kernel.toml": ("n_init = 3", 'n_init = 3\nkernel = "matern52"'),
        "runs.toml": ("runs = 3", "runs = 2"),
    }
    for name, (old, new) in edits.items():
        (tmp_path / name).write_text(SPACE.replace(old, new))
    results = batch(
        *[["suggest", "--space", tmp_path / n, "--journal", j] for n in list(edits)[:5]],
    )
    messages = [
        "objective unit 'cm/s' (the journal's values are in 'm/s')",
        "direction 'minimize' (the journal's values were measured to maximize)",
        "the unit of hip is 'rad' (the journal's values are in 'deg')",
        "objective 'energy' (the journal's values are of 'walking speed')",
        "kernel",
    ]
    for message, r in zip(messages, results):
        assert r["rc"] == lab.EXIT_USAGE, r
        line = one_clean_line(r["err"], "gaitbo suggest: error: space: ")
        assert message in line, line
    assert "se_ard" in results[4]["err"] and "matern52" in results[4]["err"]
    assert "never relabels" in results[0]["err"]
    assert j.read_bytes() == before  # nothing written by a refused command
    results = batch(
        ["suggest", "--space", tmp_path / "kernel.toml", "--journal", j, "--allow-changes"],
        ["suggest", "--space", tmp_path / "runs.toml", "--journal", j],
    )
    assert [r["rc"] for r in results] == [0, 0], results
    assert "recorded runs per trial 3 -> 2" in results[1]["err"]
    c = read_journal(j)
    assert c.lab["objective"]["runs"] == 2
    assert [r["changes"] for r in c.config_changes] == [{"kernel": ["se_ard", "matern52"]}]


# ---------------------------------------------------------------------------- numbers, digits
def test_numbers_are_read_strictly_at_the_prompt_and_on_the_command_line(tmp_path, space):
    j = tmp_path / "j.jsonl"
    quiet("suggest", "--space", space, "--journal", j)
    quiet("suggest", "--journal", j, "--new")  # trials 0 and 1 pending
    utf16 = tmp_path / "utf16.toml"
    utf16.write_bytes(SPACE.encode("utf-16"))
    results = batch(
        *[["observe", "--journal", j, "--value", v] for v in ("1_0", "0,5", "0x1", "١٠", "nan")],
        # Trial ids too: int() reads "1_0" as 10 and "١" (Arabic-Indic one) as 1.
        *[["observe", "--journal", j, "--id", i, "--value", "0.3"] for i in ("1_0", "١")],
        ["suggest", "--space", utf16, "--journal", tmp_path / "other.jsonl"],
    )
    expected = [
        "argument --value: '1_0' contains '_'",
        "argument --value: '0,5' has a decimal comma; use a point (0.5)",
        "argument --value: not a number: '0x1'",
        "argument --value: not a number: '١٠'",
        "argument --value: need a finite number, got 'nan'",
        "argument --id: not an integer: '1_0' (contains '_')",
        "argument --id: not an integer: '١'",
        "space: " + str(utf16) + " is UTF-16LE text; save it as UTF-8",
    ]
    for message, r in zip(expected, results):
        assert r["rc"] == lab.EXIT_USAGE and message in r["err"], r
    assert all(t.status == "pending" for t in read_journal(j).trials)
    s = Session("--journal", j)
    s.expect(PROMPT)
    for typed, message in [("1_0", "contains '_'"), ("0,31", "decimal comma"), ("١", "not a")]:
        s.send(typed)
        s.expect(message)
        s.expect("run 1/3")  # asked again: nothing recorded
    s.send(" 0.31 ")  # surrounding spaces are harmless
    s.expect("run 2/3")
    assert s.quit() == 0
    assert recorded_values(j, 0) == [0.31]


def test_status_shows_enough_digits_to_tell_values_apart(tmp_path, space):
    j = tmp_path / "j.jsonl"
    values = ["0.1234567", "0.1234568", "0.5"]
    for v in values:
        quiet("suggest", "--space", space, "--journal", j)
        quiet("observe", "--journal", j, "--value", v)
    r = gaitbo("status", "--journal", j)
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines()[2:5]]
    # Six digits would print the first two alike (0.123457): the column gets seven.
    assert [row[4] for row in rows] == ["0.1234567", "0.1234568", "0.5"]
    status = json.loads(gaitbo("status", "--journal", j, "--json").stdout)
    assert [t["value"] for t in status["trials"]] == [float(v) for v in values]  # exact


def test_parameters_are_printed_precisely_enough_to_set_them(tmp_path):
    # The operator sets what `suggest` prints: in a range 1e-6 wide at 1.0, six significant
    # digits ("1") would be another gait than the trial's.
    space = tmp_path / "narrow.toml"
    space.write_text(
        "[parameters.gain]\nlow = 1.0\nhigh = 1.000001\n[parameters.big]\nlow = -1e300\n"
        'high = 1e300\n[objective]\ndirection = "minimize"\n'
    )
    j = tmp_path / "j.jsonl"
    r = gaitbo("suggest", "--space", space, "--journal", j)
    assert r.returncode == 0, r.stderr
    printed = dict(line.replace(" ", "").split("=") for line in r.stdout.splitlines()[1:3])
    x = read_journal(j).trials[0].x
    assert abs(float(printed["gain"]) - x[0]) <= 1e-6 * 1e-6
    assert abs(float(printed["big"]) - x[1]) <= 1e-6 * 2e300
    assert len(printed["big"].split("e")[0].replace("-", "").replace(".", "")) <= 6


# ---------------------------------------------------------------------------- exit status
def test_every_exit_status(tmp_path, space, capsys, monkeypatch):
    import fcntl

    j = tmp_path / "j.jsonl"
    quiet("suggest", "--space", space, "--journal", j)
    results = batch(
        ["status", "--journal", j],
        ["observe", "--journal", j, "--bogus"],
        ["observe", "--journal", j],
        ["status", "--journal", tmp_path / "none.jsonl"],
    )
    assert [r["rc"] for r in results] == [0, 2, 2, 3]
    assert "unrecognized arguments: --bogus" in results[1]["err"]
    # 4: claimed by a running session (see the tests above); 130: Ctrl-C while a command
    # waits for the journal's lock, before it recorded anything.
    fd = os.open(str(j) + ".lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        p = subprocess.Popen(
            CLI + ["observe", "--journal", str(j), "--value", "0.3"],
            stderr=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
        )
        err: list[str] = []
        th = _reader(p.stderr, err)
        end = time.monotonic() + 60
        while "waiting for" not in "".join(err) and time.monotonic() < end:
            time.sleep(0.02)
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=30) == lab.EXIT_INTERRUPTED
        th.join(timeout=10)
        p.stderr.close()
    finally:
        os.close(fd)
    assert "gaitbo observe: interrupted; everything recorded so far is kept" in "".join(err)
    assert read_journal(j).pending[0].id == 0  # nothing recorded
    # 141: the reader of the output went away (`gaitbo status | head -0`).
    p = subprocess.Popen(CLI + ["status", "--journal", str(j)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)  # fmt: skip
    p.stdout.close()
    assert p.wait(timeout=60) == lab.EXIT_PIPE
    assert p.stderr.read() == b""
    p.stderr.close()
    # 1: a bug in gaitbo is one line naming the exception, not a traceback.

    def broken(*args, **kwargs):
        raise KeyError("boom")

    monkeypatch.setattr(lab, "_open", broken)
    assert lab.main(["status", "--journal", str(j)]) == lab.EXIT_ERROR
    err_text = capsys.readouterr().err
    assert one_clean_line(err_text, "gaitbo status: error: internal error (KeyError: 'boom')")


def test_retract_and_amend_from_python_journal_without_lab_setup(tmp_path):
    # A journal written by a Python run (no lab set-up) is corrected the same way; its values
    # are the minimizer's y.
    from gaitbo import BayesOpt

    j = tmp_path / "py.jsonl"
    opt = BayesOpt([(0, 1)], journal=j, seed=1, n_init=2)
    for y in (0.5, -3.0, 0.2):
        opt.tell(opt.ask(), y)
    (held,) = batch(["retract", "--journal", j, "--id", "1"])
    assert held["rc"] == lab.EXIT_IN_USE, held  # the run still owns its journal
    one_clean_line(held["err"], f"gaitbo retract: error: journal {j} is in use by process ")
    opt.close()
    results = batch(
        ["retract", "--journal", j, "--id", "1", "--reason", "sensor glitch"],
        ["amend", "--journal", j, "--id", "2", "--value", "0.1"],
        ["status", "--journal", j, "--json"],
    )
    assert [r["rc"] for r in results] == [0, 0, 0], results
    status = json.loads(results[2]["out"])
    assert [t["status"] for t in status["trials"]] == ["ok", "retracted", "ok"]
    assert [t["y"] for t in status["trials"]] == [0.5, -3.0, 0.1]
    assert np.isclose(status["recommendation"]["mean"], 0.1, atol=0.2)
