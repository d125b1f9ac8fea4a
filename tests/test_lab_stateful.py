"""Two operators on one journal, driven by hypothesis: nothing typed is lost or misattributed.

A ``RuleBasedStateMachine`` interleaves what two people at a robot do: ``gaitbo suggest``
then ``gaitbo observe --id`` of the trial they were shown, interactive ``gaitbo session``s
(values typed at the prompt, ``q``, the terminal killed with SIGKILL at the prompt or right
after a value was typed), ``gaitbo retract`` and ``gaitbo amend``, all on real files. After
every step it checks the integrity rule of the lab (docs/robot.md, "Two terminals"):

* every value an operator was told is recorded (``observe``/``amend`` exit 0; at a session:
  the next prompt without a "not recorded" line) is in the journal exactly once, attributed
  to the trial shown to that operator, and to no other trial;
* every value the operator was told is *not* recorded (an error, "not recorded: ...") is
  nowhere in the journal;
* a value typed into a session killed before it answered is in the journal at most once, and
  only with the trial shown;
* the runs of a finished trial include each run saved for it before (merges), and its value
  is their mean; the journal always reads.

Sessions run as real processes (their claims carry their pid), forked from a small server
that imported gaitbo once, so a session starts in milliseconds; ``suggest``/``observe``/
``retract``/``amend`` run in this process through :func:`gaitbo.lab.main`.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from gaitbo import lab
from gaitbo.journal import read_journal
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
)

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and fork")

SPACE = """
[parameters.hip]
low = 140
high = 180
[parameters.duty]
low = 0
high = 1
[objective]
name = "speed"
direction = "maximize"
runs = 2
[optimizer]
seed = 3
n_init = 2
"""
PROMPT = "(f = failed, s = skip, q = quit): "

# A fork server: imports gaitbo once, then forks one `gaitbo session` per request. It never
# runs the Rust core itself, so its children start clean (no thread pool to inherit).
SERVER = r"""
import json, os, sys
import gaitbo.lab
for line in sys.stdin:
    req = json.loads(line)
    if req["op"] == "start":
        pid = os.fork()
        if pid == 0:
            import io
            sys.stdin = io.TextIOWrapper(io.FileIO(os.open(req["fifo"], os.O_RDONLY), "r"),
                                         encoding="utf-8")
            sys.stdout = open(req["out"], "w", buffering=1, encoding="utf-8")
            sys.stderr = open(req["err"], "w", buffering=1, encoding="utf-8")
            code = gaitbo.lab.main(["session", "--space", req["space"],
                                    "--journal", req["journal"]])
            sys.stdout.flush(); sys.stderr.flush()
            os._exit(code)
        print(json.dumps({"pid": pid}), flush=True)
    else:  # wait
        _, status = os.waitpid(req["pid"], 0)
        print(json.dumps({"status": os.waitstatus_to_exitcode(status)}), flush=True)
"""


class Server:
    def __init__(self) -> None:
        self.p = subprocess.Popen(
            [sys.executable, "-c", SERVER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )

    def ask(self, **req) -> dict:
        self.p.stdin.write(json.dumps(req) + "\n")
        self.p.stdin.flush()
        return json.loads(self.p.stdout.readline())

    def close(self) -> None:
        self.p.stdin.close()
        self.p.wait(timeout=30)
        self.p.stdout.close()


class Session:
    """One operator's running ``gaitbo session``: its input pipe and its output file."""

    def __init__(self, server: Server, folder: Path, name: str, journal: Path, space: Path):
        self.server = server
        # New names for every session: a file of an earlier one must never be read as its.
        self.fifo = folder / f"{name}.in"
        self.out = folder / f"{name}.out"
        self.err = folder / f"{name}.err"
        os.mkfifo(self.fifo)
        self.fd = os.open(self.fifo, os.O_RDWR)  # never blocks; closing it is end of input
        paths = {"fifo": self.fifo, "out": self.out, "err": self.err, "journal": journal}
        req = {k: str(v) for k, v in paths.items()}
        self.pid = server.ask(op="start", space=str(space), **req)["pid"]
        self.cursor = 0  # output read so far
        self.exit: int | None = None
        self.trial: int | None = None

    def text(self) -> str:
        return self.out.read_text(encoding="utf-8") if self.out.exists() else ""

    def running(self) -> bool:
        if self.exit is not None:
            return False
        try:
            with open(f"/proc/{self.pid}/stat", "rb") as fh:
                return fh.read().rsplit(b")", 1)[1].split()[0] != b"Z"
        except FileNotFoundError:
            return False

    def next_prompt(self, timeout: float = 60.0) -> str | None:
        """Wait for the next prompt; the output up to it (``None``: the session ended)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            full = self.text()
            i = full.find(PROMPT, self.cursor)
            if i >= 0:
                chunk = full[self.cursor : i + len(PROMPT)]
                self.cursor = i + len(PROMPT)
                shown = chunk.rsplit("# trial ", 1)
                if len(shown) == 2:
                    self.trial = int(shown[1].split()[0])
                return chunk
            if not self.running():
                self.wait()
                return None
            time.sleep(0.005)
        raise AssertionError(f"no prompt: {self.text()[self.cursor :]!r}")

    def send(self, line: str) -> None:
        os.write(self.fd, (line + "\n").encode())

    def wait(self) -> int:
        if self.exit is None:
            self.exit = self.server.ask(op="wait", pid=self.pid)["status"]
            os.close(self.fd)
        return self.exit

    def kill(self) -> int:
        os.kill(self.pid, signal.SIGKILL)
        return self.wait()


def run_lab(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = lab.main([str(a) for a in args])
    return rc, out.getvalue(), err.getvalue()


def values_by_trial(journal: Path) -> dict[str, list[int]]:
    """Each typed value (its text) -> the trials it is recorded for, once per record.

    A value is in a session's ``measurement`` record, or in the runs of a ``tell`` that no
    measurement accounts for, or in an ``amend``. Also checks the merge rule: a finished
    trial's runs hold each of its measurements and its value is their mean.
    """
    recs = [json.loads(line) for line in journal.read_text().splitlines()]
    where: dict[str, list[int]] = {}
    meas: dict[int, list[float]] = {}
    for r in recs:
        if r["type"] == "measurement" and r["status"] == "ok":
            meas.setdefault(r["id"], []).append(r["value"])
            where.setdefault(repr(r["value"]), []).append(r["id"])
    for r in recs:
        info = r.get("info") or {}
        if r["type"] == "tell":
            runs = list(info.get("runs") or [])
            for v in meas.get(r["id"], []):
                assert v in runs, f"run {v} of trial {r['id']} missing from its result {runs}"
                runs.remove(v)
            if r["status"] == "ok" and info.get("runs"):
                mean = sum(info["runs"]) / len(info["runs"])
                assert abs(info["measured"] - mean) < 1e-12, r
            for v in runs:
                where.setdefault(repr(v), []).append(r["id"])
        elif r["type"] == "amend":
            typed = info.get("runs") or ([info["measured"]] if "measured" in info else [])
            for v in typed:
                where.setdefault(repr(v), []).append(r["id"])
    return where


class TwoOperators(RuleBasedStateMachine):
    def __init__(self) -> None:
        super().__init__()
        shm = Path("/dev/shm")
        base = shm if shm.is_dir() and os.access(shm, os.W_OK) else None
        self.folder = Path(tempfile.mkdtemp(prefix="gaitbo-stateful-", dir=base))
        self.space = self.folder / "space.toml"
        self.space.write_text(SPACE)
        self.journal = self.folder / "trials.jsonl"
        self.server = Server()
        self.shown: dict[str, int | None] = {"A": None, "B": None}
        self.sessions: dict[str, Session | None] = {"A": None, "B": None}
        self.counter = 0
        self.recorded: list[tuple[str, int]] = []  # (value, trial): told "recorded"
        self.refused: list[str] = []  # told "not recorded"
        self.unknown: list[tuple[str, int]] = []  # typed, then the session was killed
        self.outcomes: dict[str, int] = {}
        self.n_sessions = 0
        self.steps = 0

    def value(self) -> str:
        """A new value to type, unlike every other one: its shortest text (as the journal
        keys it, ``repr``), so "recorded exactly once" can be checked by value."""
        self.counter += 1
        return repr(round(0.1 + 0.0137 * self.counter, 4))

    def started(self) -> bool:
        return self.journal.exists()

    # ------------------------------------------------------------ who can do what
    # Rules are chosen from the test's own state only (who runs a session, who holds a
    # suggestion), never from the journal: after a kill the journal depends on timing, and
    # hypothesis must be able to replay the same choices.
    def idle(self) -> list[str]:
        return [op for op in "AB" if self.sessions[op] is None]

    def holding(self) -> list[str]:
        return [op for op in self.idle() if self.shown[op] is not None]

    def at_prompt(self) -> list[str]:
        return [op for op in "AB" if self.sessions[op] is not None]

    @staticmethod
    def pick(data, ops: list[str]) -> str:
        op = data.draw(st.sampled_from("AB"), label="operator")
        return op if op in ops else ops[0]

    # ------------------------------------------------------------ one-shot commands
    @initialize(force=st.booleans())
    def contend(self, force):
        """Every run begins with two people measuring one trial: operator A starts the
        journal and is shown its first trial, operator B starts a session, which claims that
        very trial, and A records it (refused, exit 4; or with ``--force``: recorded, and B's
        session must then say its next value is not recorded)."""
        self.suggest_for("A")
        self.open_session("B")
        self.observe_as("A", force)

    def suggest_for(self, op: str) -> None:
        args = ("suggest", "--space", self.space, "--journal", self.journal, "--json")
        rc, out, err = run_lab(*args)
        assert rc == 0, err
        self.shown[op] = json.loads(out)["trials"][0]["id"]

    @precondition(lambda self: self.idle())
    @rule(data=st.data())
    def suggest(self, data):
        self.suggest_for(self.pick(data, self.idle()))

    @precondition(lambda self: self.holding())
    @rule(data=st.data(), force=st.booleans())
    def observe(self, data, force):
        """``observe --id`` of the trial this operator was shown; with ``--force`` even if a
        session claims it (that session must then say its next value is not recorded)."""
        self.observe_as(self.pick(data, self.holding()), force)

    def observe_as(self, op: str, force: bool) -> None:
        tid, self.shown[op] = self.shown[op], None
        runs = [self.value(), self.value()]
        extra = ["--force"] if force else []
        rc, out, err = run_lab(
            "observe", "--journal", self.journal, "--id", tid, "--runs", *runs, *extra
        )
        self.outcomes[f"observe exit {rc}"] = self.outcomes.get(f"observe exit {rc}", 0) + 1
        if rc == 0:
            assert f"trial {tid}: recorded" in out
            self.recorded += [(v, tid) for v in runs]
        else:
            # Told plainly: a claimed trial (4) or one that has a result already (2).
            assert rc in (lab.EXIT_IN_USE, lab.EXIT_USAGE), err
            assert err.strip().endswith("(nothing recorded)"), err
            self.refused += runs

    @precondition(lambda self: self.started())
    @rule(pick=st.integers(0, 1000))
    def retract(self, pick):
        done = [t.id for t in read_journal(self.journal).finished]
        if done:
            tid = done[pick % len(done)]
            rc, out, err = run_lab("retract", "--journal", self.journal, "--id", tid)
            assert rc == 0 and f"trial {tid}: retracted" in out, err

    @precondition(lambda self: self.started())
    @rule(pick=st.integers(0, 1000))
    def amend(self, pick):
        c = read_journal(self.journal)
        done = [t.id for t in c.trials if t.status in ("ok", "failed", "retracted")]
        if done:
            tid = done[pick % len(done)]
            v = self.value()
            rc, out, err = run_lab("amend", "--journal", self.journal, "--id", tid, "--value", v)
            assert rc == 0 and f"trial {tid}: amended" in out, err
            self.recorded.append((v, tid))

    # ------------------------------------------------------------ sessions
    @precondition(lambda self: self.idle())
    @rule(data=st.data())
    def start_session(self, data):
        # An operator who holds no suggested trial goes to the robot first: the session then
        # claims the trial the other one holds, the contention this test is about.
        free = [op for op in self.idle() if self.shown[op] is None]
        self.open_session(self.pick(data, free or self.idle()))

    def open_session(self, op: str) -> None:
        self.n_sessions += 1
        name = f"{op}{self.n_sessions}"
        s = Session(self.server, self.folder, name, self.journal, self.space)
        self.sessions[op] = s
        if s.next_prompt() is None:
            raise AssertionError(f"session ended: {s.text()} {s.err.read_text()}")

    @precondition(lambda self: self.at_prompt())
    @rule(data=st.data(), n=st.integers(1, 3))
    def type_values(self, data, n):
        s = self.sessions[self.pick(data, self.at_prompt())]
        for _ in range(n):
            tid, v = s.trial, self.value()
            s.send(v)
            chunk = s.next_prompt()
            assert chunk is not None, s.err.read_text()
            if "not recorded:" in chunk:
                assert f"not recorded: '{v}' for trial {tid}" in chunk
                self.refused.append(v)
                key = "session: not recorded"
                self.outcomes[key] = self.outcomes.get(key, 0) + 1
            else:
                self.recorded.append((v, tid))

    @precondition(lambda self: self.at_prompt())
    @rule(data=st.data(), how=st.sampled_from(["type then kill", "kill", "quit"]))
    def stop_session(self, data, how):
        op = self.pick(data, self.at_prompt())
        s, self.sessions[op] = self.sessions[op], None
        self.outcomes[f"session stopped: {how}"] = (
            self.outcomes.get(f"session stopped: {how}", 0) + 1
        )
        if how == "type then kill":  # killed right after a value was typed: no answer seen
            v = self.value()
            s.send(v)
            assert s.kill() == -signal.SIGKILL
            self.unknown.append((v, s.trial))
        elif how == "kill":
            assert s.kill() == -signal.SIGKILL
        else:
            s.send("q")
            assert s.next_prompt() is None and s.wait() == 0, s.err.read_text()

    # ------------------------------------------------------------ the rule
    @invariant()
    def nothing_lost_or_misattributed(self):
        self.steps += 1
        if not self.started():
            return
        read_journal(self.journal)  # always readable
        where = values_by_trial(self.journal)
        for v, tid in self.recorded:
            assert where.get(v) == [tid], f"{v} told recorded for trial {tid}: {where.get(v)}"
        for v in self.refused:
            assert v not in where, f"{v} told not recorded, found with {where[v]}"
        for v, tid in self.unknown:
            assert where.get(v, [tid]) == [tid], f"{v} typed for trial {tid}: {where.get(v)}"

    def teardown(self):
        counts = {
            "runs of the machine": 1,
            "steps": self.steps,
            "sessions started": self.n_sessions,
            "values told recorded": len(self.recorded),
            "values told not recorded": len(self.refused),
            "values typed into a session killed before it answered": len(self.unknown),
            **self.outcomes,
        }
        for key, n in counts.items():
            TOTALS[key] = TOTALS.get(key, 0) + n
        for s in self.sessions.values():
            if s is not None and s.exit is None:
                s.kill()
        self.server.close()
        shutil.rmtree(self.folder, ignore_errors=True)


#: Counts over every run of the machine in this process (printed by ``teardown_module``).
TOTALS: dict[str, int] = {}

SETTINGS = settings(
    max_examples=15,
    stateful_step_count=12,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=list(HealthCheck),
    # No shrinking: with real processes it can take many minutes; a failing run of at most
    # 12 steps is printed as it is.
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
)
TwoOperators.TestCase.settings = SETTINGS
test_two_operators = TwoOperators.TestCase


def teardown_module() -> None:
    """Print the counts of the runs (shown with ``pytest -s tests/test_lab_stateful.py``;
    RELIABILITY.md quotes them)."""
    print()
    for key, n in TOTALS.items():
        print(f"{key}: {n}")
