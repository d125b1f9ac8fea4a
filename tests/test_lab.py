"""The real-robot loop end to end from subprocesses: suggest -> observe -> status,
the interactive session driven through stdin, SIGKILLs in the middle, and bad input.

The "robot" is a known function measured with noise by the test; every value the test enters
is checked to be in the journal exactly once, with the sign convention of docs/robot.md.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from gaitbo.journal import read_journal
from gaitbo.lab import Objective, load_space, main, parse_space

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and flock")

MAIN = "import sys; from gaitbo.lab import main; sys.exit(main(sys.argv[1:]))"
LAB = [sys.executable, "-u", "-c", MAIN]
ROOT = Path(__file__).resolve().parents[1]
FOX_SPACE = ROOT / "examples" / "fox_space.toml"

SPACE = """
[parameters.hip]
low = 140
high = 180
unit = "deg"
description = "hip threshold"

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


def speed(x) -> float:
    """The test robot: fastest (0.5 m/s) at hip = 165 deg, duty = 0.7."""
    hip, duty = x
    return 0.5 - 0.3 * ((hip - 165.0) / 40.0) ** 2 - 0.4 * (duty - 0.7) ** 2


def lab(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        LAB + [str(a) for a in args], input=stdin, capture_output=True, text=True, timeout=60
    )


BATCH = r"""
import contextlib, io, json, sys
from gaitbo.lab import main
results = []
for argv in json.loads(sys.stdin.read()):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse
            rc = exc.code
    results.append({"rc": rc, "out": out.getvalue(), "err": err.getvalue()})
print(json.dumps(results))
"""


def lab_batch(*commands) -> list[dict]:
    """Run lab commands one after the other in one child process (one interpreter start)."""
    argvs = [[str(a) for a in c] for c in commands]
    r = subprocess.run([sys.executable, "-c", BATCH], input=json.dumps(argvs),
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def ok(*args: str) -> str:
    r = lab(*args)
    assert r.returncode == 0, f"{args}: rc={r.returncode}\n{r.stdout}\n{r.stderr}"
    return r.stdout


@pytest.fixture
def space(tmp_path) -> Path:
    p = tmp_path / "space.toml"
    p.write_text(SPACE)
    return p


def told(journal) -> dict[int, dict]:
    """Every tell record of the journal, by trial id (raw lines: duplicates would show)."""
    out: dict[int, dict] = {}
    for line in Path(journal).read_text().splitlines():
        rec = json.loads(line)
        if rec["type"] == "tell":
            assert rec["id"] not in out, f"trial {rec['id']} told twice"
            out[rec["id"]] = rec
    return out


# ---------------------------------------------------------------------------- the space file
def test_fox_space_example_matches_the_simulator_parameters():
    s = load_space(FOX_SPACE)
    assert s.names == [
        "th_l1",
        "th_r1",
        "th_l2",
        "th_r2",
        "u_hip_flex",
        "u_hip_ext",
        "u_knee_flex",
        "u_knee_ext",
    ]  # fmt: skip  (gaitbo.fox.PARAMETER_NAMES, crates/fox-sim/src/controller.rs)
    assert s.bounds == [[140, 180]] * 2 + [[125, 170]] * 2 + [[0, 1]] * 4
    assert s.parameters[0].unit == "deg" and s.parameters[4].unit == ""
    assert s.objective == Objective("walking speed", "m/s", "maximize", 3)
    assert s.objective.sign == -1.0


@pytest.mark.parametrize(
    "edit, message",
    [
        ({"parameters": {"a": {"low": 0, "high": 1, "hihg": 2}}}, "unknown key 'hihg'"),
        ({"parameters": {"a": {"low": 1, "high": 1}}}, "low < high, got low = 1.0, high = 1.0"),
        ({"parameters": {"a": {"low": 0, "high": "1"}}}, "high must be a finite number, got '1'"),
        ({"parameters": {"a": {"low": 0}}}, "missing key 'high'"),
        ({"parameters": {"a b": {"low": 0, "high": 1}}}, "parameter name 'a b'"),
        ({"parameters": {}}, "at least one parameter"),
        ({"objective": {"runs": 3}}, "missing key 'direction'"),
        ({"objective": {"direction": "up"}}, "got 'up'"),
        ({"objective": {"direction": "maximize", "runs": 0}}, "runs must be an integer >= 1"),
        ({"optimizer": {"acquisition": "foo"}}, r'\[optimizer\]: invalid `acquisition`: .*"foo"'),
        ({"optimizer": {"n_init": 2.5}}, "n_init must be int, got 2.5"),
        ({"optimizer": {"seeds": 1}}, "unknown key 'seeds'"),
        ({"optimizer": {"on_error": "raise"}}, "on_error = 'raise'"),
        ({"objectives": {}}, "unknown key 'objectives'"),
    ],
)  # fmt: skip
def test_bad_space_raises_naming_key_and_value(edit, message):
    data = {
        "parameters": {"a": {"low": 0, "high": 1}},
        "objective": {"direction": "maximize"},
    }
    data.update(edit)
    with pytest.raises(ValueError, match=message):
        parse_space(data, source="s.toml")


def test_bad_space_file_from_the_command_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SPACE.replace("high = 180", "high = 180\nhgih = 3"))
    r = lab("suggest", "--space", bad, "--journal", tmp_path / "j.jsonl")
    assert r.returncode == 2 and "unknown key 'hgih' (value 3)" in r.stderr
    bad.write_text(SPACE.replace("low = 140", "low = 190"))
    r = lab("suggest", "--space", bad, "--journal", tmp_path / "j.jsonl")
    assert r.returncode == 2 and "need low < high, got low = 190.0, high = 180.0" in r.stderr
    bad.write_text("[parameters.a\nlow = 1")
    r = lab("suggest", "--space", bad, "--journal", tmp_path / "j.jsonl")
    assert r.returncode == 2 and "not valid TOML" in r.stderr
    assert not (tmp_path / "j.jsonl").exists()  # nothing was started


# ---------------------------------------------------------------------------- the loop
def test_suggest_observe_status_loop(tmp_path, space):
    j = tmp_path / "trials.jsonl"
    rng = np.random.default_rng(0)
    entered: dict[int, list[float]] = {}
    for k in range(8):
        out = json.loads(ok("suggest", "--space", space, "--journal", j, "--json"))
        assert out["new"] is True and len(out["trials"]) == 1
        trial = out["trials"][0]
        assert trial["id"] == k
        assert trial["source"] == ("init" if k < 3 else "bo")
        x = [trial["parameters"]["hip"], trial["parameters"]["duty"]]
        assert 140 <= x[0] <= 180 and 0 <= x[1] <= 1
        # Asking again while it is pending gives the same trial, not a second point.
        again = json.loads(ok("suggest", "--journal", j, "--json"))
        assert again["new"] is False and again["trials"] == [trial]
        runs = [round(speed(x) + 0.01 * rng.normal(), 4) for _ in range(3)]
        entered[k] = runs
        text = ok("observe", "--journal", j, "--runs", *map(str, runs))
        assert f"trial {k}: recorded walking speed = " in text
    status = json.loads(ok("status", "--journal", j, "--json"))
    assert status["n_finished"] == 8 and status["n_pending"] == 0
    tells = told(j)
    assert sorted(tells) == list(range(8))
    for t in status["trials"]:
        runs = entered[t["id"]]
        assert t["runs"] == runs and t["status"] == "ok"
        assert t["value"] == pytest.approx(np.mean(runs), abs=1e-12)
        assert t["y"] == pytest.approx(-np.mean(runs), abs=1e-12)  # the minimizer's sign
        assert tells[t["id"]]["info"]["measured"] == t["value"]
    rec = status["recommendation"]
    assert rec["direction"] == "maximize" and rec["trial"] is not None
    best = max(status["trials"], key=lambda t: t["value"])
    # The recommendation is an evaluated trial whose posterior mean is close to its measured
    # mean (noise 0.01/sqrt(3)); it is one of the best measured ones.
    chosen = next(t for t in status["trials"] if t["id"] == rec["trial"])
    assert abs(rec["mean"] - chosen["value"]) < 0.05
    assert chosen["value"] > best["value"] - 0.05
    assert 0 < rec["std"] < 0.1
    table = ok("status", "--journal", j)
    assert "walking speed [m/s]" in table and "hip [deg]" in table
    assert table.count(" ok") == 8 and "recommendation (trial" in table
    # The loop continues: BO proposes the next point.
    nxt = json.loads(ok("suggest", "--journal", j, "--json"))
    assert nxt["new"] and nxt["trials"][0]["id"] == 8 and nxt["trials"][0]["source"] == "bo"


def test_pending_rules_new_batch_id_and_failures(tmp_path, space):
    j = tmp_path / "j.jsonl"
    first = ok("suggest", "--space", space, "--journal", j)
    assert first.startswith("# trial 0 (init, new)\n")
    assert "\nhip  = " in first and " deg\n" in first
    assert "pending, not yet observed" in ok("suggest", "--journal", j)
    new = json.loads(ok("suggest", "--journal", j, "--new", "--json"))["trials"]
    batch = json.loads(ok("suggest", "--journal", j, "--batch", "2", "--json"))["trials"]
    assert [t["id"] for t in new + batch] == [1, 2, 3]
    # Without --new, all pending trials are printed again.
    again = json.loads(ok("suggest", "--journal", j, "--json"))["trials"]
    assert [t["id"] for t in again] == [0, 1, 2, 3]
    ok("observe", "--journal", j, "--id", "2", "--value", "0.25", "--info", "energy=4.5", "note=x")
    ok("observe", "--journal", j, "--failed", "--reason", "fell")  # the oldest pending: 0
    ok("observe", "--journal", j, "--failed", "--runs", "0.1", "0.2")  # then 1
    r = lab("observe", "--journal", j, "--id", "2", "--value", "0.3")
    assert r.returncode == 2 and "trial 2 already has a result" in r.stderr
    tells = told(j)
    assert tells[2]["y"] == -0.25 and tells[2]["info"]["energy"] == 4.5
    assert tells[2]["info"]["note"] == "x" and tells[2]["info"]["measured"] == 0.25
    assert tells[0]["status"] == "failed" and tells[0]["reason"] == "fell" and tells[0]["y"] is None
    assert tells[1]["status"] == "failed" and tells[1]["info"]["runs"] == [0.1, 0.2]
    assert json.loads(ok("status", "--journal", j, "--json"))["n_pending"] == 1  # trial 3
    assert "failed (fell)" in ok("status", "--journal", j)


def test_bad_observe_input_records_nothing(tmp_path, space):
    j = tmp_path / "j.jsonl"
    ok("suggest", "--space", space, "--journal", j)
    before = j.read_bytes()
    cases = [
        (["--value", "fast"], "argument --value: not a number: 'fast'"),
        (["--value", "1_0"], "'1_0' contains '_'"),
        (["--value", "0,31"], "has a decimal comma; use a point (0.31)"),
        (["--info", "runs=3", "--value", "0.1"], "--info: key 'runs' is reserved"),
        (["--value", "nan"], "need a finite number"),
        (["--runs", "0.1", "inf"], "need a finite number"),
        (["--value", "0.1", "--runs", "0.1"], "not both"),
        (["--value", "0.1", "--failed"], "a failed trial has no value"),
        ([], "give --value V"),
        (["--value", "0.1", "--reason", "x"], "--reason goes with --failed"),
        (["--id", "9", "--value", "0.1"], "no trial 9"),
        (["--info", "energy", "--value", "0.1"], "KEY=VALUE"),
    ]
    other = tmp_path / "other.toml"
    other.write_text(SPACE.replace("high = 180", "high = 170"))
    results = lab_batch(*[["observe", "--journal", j, *extra] for extra, _ in cases])
    for (extra, message), r in zip(cases, results):
        assert r["rc"] == 2 and message in r["err"], (extra, r)
    assert j.read_bytes() == before
    recorded, no_pending, missing, other_space = lab_batch(
        ["observe", "--journal", j, "--value", "0.2"],
        ["observe", "--journal", j, "--value", "0.3"],
        ["status", "--journal", tmp_path / "missing.jsonl"],
        ["suggest", "--space", other, "--journal", j],
    )
    assert recorded["rc"] == 0
    assert no_pending["rc"] == 2 and "no pending trial" in no_pending["err"]
    assert missing["rc"] == 3 and "does not exist" in missing["err"]
    assert not (tmp_path / "missing.jsonl.lock").exists()  # a read creates nothing
    assert other_space["rc"] == 2 and "start a new journal" in other_space["err"]
    assert list(told(j)) == [0] and told(j)[0]["info"]["measured"] == 0.2


# ---------------------------------------------------------------------------- kills
def _wait_for(stream_lines: list[str], text: str, timeout: float = 20.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if any(text in s for s in stream_lines):
            return
        time.sleep(0.01)
    raise AssertionError(f"{text!r} not seen in {stream_lines!r}")


def _reader(stream, sink: list[str]) -> threading.Thread:
    """Collect a pipe's output into ``sink`` chunk by chunk (prompts have no newline)."""

    def run():
        while True:
            chunk = stream.read1(4096) if hasattr(stream, "read1") else stream.read(1)
            if not chunk:
                return
            sink.append(chunk.decode() if isinstance(chunk, bytes) else chunk)

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


def test_sigkill_while_waiting_on_the_lock_loses_nothing(tmp_path, space):
    import fcntl

    j = tmp_path / "j.jsonl"
    ok("suggest", "--space", space, "--journal", j)
    before = j.read_bytes()
    fd = os.open(str(j) + ".lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)  # another command is "in the middle" of its update
    try:
        procs = {
            "observe": subprocess.Popen(
                LAB + ["observe", "--journal", str(j), "--value", "0.3"], stderr=subprocess.PIPE
            ),
            "suggest": subprocess.Popen(
                LAB + ["suggest", "--journal", str(j), "--new"], stderr=subprocess.PIPE
            ),
        }
        for p in procs.values():
            err: list[str] = []
            th = _reader(p.stderr, err)
            _wait_for(err, "waiting for")  # blocked on the lock, not yet recorded anything
            p.send_signal(signal.SIGKILL)
            p.wait(timeout=10)
            th.join(timeout=10)
            p.stderr.close()
            assert p.returncode == -signal.SIGKILL
    finally:
        os.close(fd)
    assert j.read_bytes() == before
    ok("observe", "--journal", j, "--value", "0.3")
    assert [r["info"]["measured"] for r in told(j).values()] == [0.3]
    assert json.loads(ok("suggest", "--journal", j, "--json"))["trials"][0]["id"] == 1


def test_sigkill_at_random_moments_then_the_loop_continues(tmp_path, space):
    j = tmp_path / "j.jsonl"
    rng = np.random.default_rng(1)
    values: list[float] = []
    for k in range(6):
        # A suggest killed at a random moment: either it handed out the trial or it did not.
        p = subprocess.Popen(LAB + ["suggest", "--space", str(space), "--journal", str(j)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        time.sleep(rng.uniform(0.0, 0.6))
        p.kill()
        p.wait(timeout=10)
        out = json.loads(ok("suggest", "--space", space, "--journal", j, "--json"))
        assert [t["id"] for t in out["trials"]] == [k]  # one pending trial, never two
        value = round(float(rng.uniform(0.1, 0.5)), 6)
        p = subprocess.Popen(LAB + ["observe", "--journal", str(j), "--value", str(value)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        time.sleep(rng.uniform(0.0, 0.6))
        p.kill()
        p.wait(timeout=10)
        contents = read_journal(j)  # always readable
        assert contents.warnings == []
        if k not in told(j):  # killed before it recorded: the operator enters it again
            ok("observe", "--journal", j, "--value", str(value))
        values.append(value)
    tells = told(j)
    assert [tells[k]["info"]["measured"] for k in range(6)] == values
    assert json.loads(ok("status", "--journal", j, "--json"))["n_finished"] == 6


# ---------------------------------------------------------------------------- session
class Session:
    """A ``gaitbo session`` subprocess driven through its stdin."""

    def __init__(self, *args):
        self.p = subprocess.Popen(
            LAB + ["session", *map(str, args)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        self.out: list[str] = []
        self.err: list[str] = []
        self.threads = [_reader(self.p.stdout, self.out), _reader(self.p.stderr, self.err)]
        self.seen = 0

    def expect(self, text: str, timeout: float = 20.0) -> str:
        """Wait until ``text`` appears in the output after the previous expectation."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            full = "".join(self.out)
            i = full.find(text, self.seen)
            if i >= 0:
                chunk = full[self.seen : i + len(text)]
                self.seen = i + len(text)
                return chunk
            if self.p.poll() is not None and i < 0:
                time.sleep(0.05)
                if text not in "".join(self.out)[self.seen :]:
                    break
            time.sleep(0.01)
        raise AssertionError(f"{text!r} not in {''.join(self.out)[self.seen :]!r}; {self.err}")

    def send(self, line: str) -> None:
        self.p.stdin.write((line + "\n").encode())
        self.p.stdin.flush()

    def wait(self) -> int:
        """Wait for the exit; collect all output and close the pipes."""
        rc = self.p.wait(timeout=20)
        for th in self.threads:
            th.join(timeout=10)
        for stream in (self.p.stdin, self.p.stdout, self.p.stderr):
            if not stream.closed:
                try:
                    stream.close()
                except BrokenPipeError:
                    pass
        return rc

    def kill(self, sig: int = signal.SIGKILL) -> int:
        self.p.send_signal(sig)
        return self.wait()

    def close(self) -> int:
        """Close stdin (the operator closed the terminal) and wait."""
        self.p.stdin.close()
        return self.wait()


def _runs_of(journal, tid):
    return [
        (m["run"], m["value"])
        for t in read_journal(journal).trials
        if t.id == tid
        for m in t.measurements
    ]


def test_session_through_stdin_with_kill_between_runs(tmp_path, space):
    j = tmp_path / "j.jsonl"
    s = Session("--space", space, "--journal", j)
    s.expect("# trial 0 (init)")
    s.expect("run 1/3 walking speed [m/s]")
    s.send("0.31")
    s.expect("run 2/3")
    s.send("not a number")
    s.expect("not a number: 'not a number'")
    s.expect("run 2/3")
    s.send("0.29")
    s.expect("run 3/3")
    assert s.kill() == -signal.SIGKILL  # the terminal dies between run 2 and run 3
    assert _runs_of(j, 0) == [(1, 0.31), (2, 0.29)]
    assert told(j) == {}

    s = Session("--journal", j)  # no --space needed once the journal exists
    s.expect("# trial 0 (init, resumed)")
    s.expect("run 1/3: 0.31 (recorded earlier)")
    s.expect("run 2/3: 0.29 (recorded earlier)")
    s.expect("run 3/3")
    s.send("0.33")
    s.expect("trial 0: walking speed = 0.31 m/s (mean of 0.31, 0.29, 0.33)")
    s.expect("recommendation (trial 0)")
    s.expect("# trial 1 (init)")
    s.expect("run 1/3")
    s.send("fell")
    s.expect("trial 1: recorded as failed (run 1: fell)")
    s.expect("# trial 2 (init)")
    s.expect("run 1/3")
    s.send("0.2")
    s.expect("run 2/3")
    s.send("s")
    s.expect("trial 2: skipped (recorded as failed)")
    s.expect("# trial 3 (bo)")
    s.expect("run 1/3")
    s.send("0.4")
    s.expect("run 2/3")
    assert s.close() == 0  # EOF: the operator closed the terminal
    s.expect("input closed")
    s.expect("everything is saved")
    s.expect("trial 3 has 1 of 3 runs")

    s = Session("--journal", j)  # Ctrl-C at the prompt
    s.expect("run 1/3: 0.4 (recorded earlier)")
    s.expect("run 2/3")
    s.send("0.42")
    s.expect("run 3/3")
    assert s.kill(signal.SIGINT) == 130
    s.expect("trial 3 has 2 of 3 runs")

    s = Session("--journal", j, "--trials", "1")
    s.expect("run 3/3")
    s.send("0.44")
    s.expect("trial 3: walking speed = ")
    assert s.wait() == 0  # --trials 1: stops by itself

    tells = told(j)
    assert sorted(tells) == [0, 1, 2, 3]
    assert tells[0]["info"]["runs"] == [0.31, 0.29, 0.33]
    assert tells[0]["y"] == pytest.approx(-0.31, abs=1e-12)
    assert tells[1]["status"] == "failed" and tells[1]["reason"] == "run 1: fell"
    assert tells[2]["status"] == "failed" and tells[2]["info"]["runs"] == [0.2]
    assert tells[3]["info"]["runs"] == [0.4, 0.42, 0.44]
    assert _runs_of(j, 3) == [(1, 0.4), (2, 0.42), (3, 0.44)]
    # The command-line loop continues the same journal.
    out = json.loads(ok("suggest", "--journal", j, "--json"))
    assert out["new"] and out["trials"][0]["id"] == 4
    r = subprocess.run(LAB + ["session", "--journal", str(j)], input="q\n", capture_output=True,
                       text=True, timeout=60)  # fmt: skip
    assert r.returncode == 0 and "# trial 4 (bo)" in r.stdout  # the pending trial comes first
    assert sorted(told(j)) == [0, 1, 2, 3]


# ---------------------------------------------------------------------------- prior data
def test_new_journal_seeded_with_an_old_one(tmp_path, space):
    old = tmp_path / "old.jsonl"
    for v in (0.2, 0.35, 0.3):
        ok("suggest", "--space", space, "--journal", old)
        ok("observe", "--journal", old, "--value", str(v))
    ok("suggest", "--journal", old, "--new")  # a pending trial is not data
    new = tmp_path / "new.jsonl"
    r = lab("suggest", "--space", space, "--journal", new, "--prior", old)
    assert r.returncode == 0 and "3 trials used" in r.stderr
    status = json.loads(ok("status", "--journal", new, "--json"))
    assert status["n_prior"] == 3 and status["n_finished"] == 0
    rec = status["recommendation"]  # available before any new trial: the model has the data
    assert rec is not None and rec["trial"] is None
    old_trials = json.loads(ok("status", "--journal", old, "--json"))["trials"]
    best_old = max((t for t in old_trials if t["value"] is not None), key=lambda t: t["value"])
    assert rec["parameters"] == best_old["parameters"]
    assert abs(rec["mean"] - 0.35) < 0.05
    r = lab("suggest", "--journal", new, "--prior", old)
    assert r.returncode == 2 and "only seed a new journal" in r.stderr


def test_main_in_process_returns_exit_codes(tmp_path, space, capsys):
    j = tmp_path / "j.jsonl"
    assert main(["suggest", "--space", str(space), "--journal", str(j)]) == 0
    assert main(["observe", "--journal", str(j), "--value", "0.3"]) == 0
    assert main(["observe", "--journal", str(j), "--value", "0.3"]) == 2
    assert "no pending trial" in capsys.readouterr().err
    assert main([]) == 2


def test_without_tomllib_or_tomli_the_error_says_what_to_install(monkeypatch, space):
    # Python 3.9/3.10 have no tomllib; gaitbo then uses tomli if it is installed.
    monkeypatch.setitem(sys.modules, "tomllib", None)  # makes `import tomllib` fail
    monkeypatch.setitem(sys.modules, "tomli", None)
    with pytest.raises(ValueError, match=r"Python >= 3.11 or the 'tomli' package"):
        load_space(space)


def test_prior_from_a_python_run_uses_its_y(tmp_path, space):
    from gaitbo import BayesOpt

    py = tmp_path / "py.jsonl"
    opt = BayesOpt([(140, 180), (0, 1)], names=["hip", "duty"], journal=py, seed=2, n_init=2)
    costs = [-0.25, -0.4]  # a Python run minimizing minus the speed
    for c in costs:
        opt.tell(opt.ask(), c)
    opt.tell([170.0, 0.5], -0.3)  # user data, inside the bounds: used as well
    new = tmp_path / "new.jsonl"
    r = lab("suggest", "--space", space, "--journal", new, "--prior", py)
    assert r.returncode == 0 and "3 trials used, 0 failed" in r.stderr
    prior = read_journal(new).lab["prior"]
    assert prior["y"] == [-0.25, -0.4, -0.3] and prior["journals"] == [str(py)]
    # The new run's model holds the prior data: it recommends the best prior point.
    rec = json.loads(ok("status", "--journal", new, "--json"))["recommendation"]
    assert rec["trial"] is None and abs(rec["mean"] - 0.4) < 0.05  # speed = -cost


def test_space_file_sets_the_priors_and_the_journal_keeps_them(tmp_path):
    p = tmp_path / "space.toml"
    p.write_text(SPACE + "noise_prior = [0.001, 1.0]\nlengthscale_prior = [0.3, 0.5]\n")
    journal = tmp_path / "trials.jsonl"
    ok("suggest", "--space", p, "--journal", journal)
    config = read_journal(journal).header["config"]
    assert config["noise_prior"] == [0.001, 1.0]
    assert config["lengthscale_prior"] == [0.3, 0.5]
    p.write_text(SPACE + "noise_prior = [0.0, 1.0]\n")
    r = lab("suggest", "--space", p, "--journal", tmp_path / "other.jsonl")
    assert r.returncode != 0 and "noise_prior" in r.stderr, r.stderr
    p.write_text(SPACE + 'noise_prior = "low"\n')  # the declared low noise, by name
    ok("suggest", "--space", p, "--journal", tmp_path / "low.jsonl")
    assert read_journal(tmp_path / "low.jsonl").header["config"]["noise_prior"] == "low"
    p.write_text(SPACE + 'noise_prior = "tiny"\n')
    r = lab("suggest", "--space", p, "--journal", tmp_path / "tiny.jsonl")
    assert r.returncode != 0 and "noise_prior" in r.stderr and "tiny" in r.stderr, r.stderr
