"""Falls in the lab commands: ``observe``/``amend --falls K/M``, the fall question
``gaitbo session`` asks after each run, what ``status`` shows of the falls and the fall
model, and the known safe gaits of a space file (``[[falls.safe]]``), as docs/robot.md
describes them.

Every fall answer typed at a session must end up in the journal once, on the trial and run
it was typed for; a session stopped mid-trial records no fall count as a finished trial.
Commands that only check an answer run in this process; sessions run as child processes
driven through their stdin.
"""

from __future__ import annotations

import contextlib
import io
import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from gaitbo import BayesOpt
from gaitbo.journal import JournalError, read_journal
from gaitbo.lab import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, load_space, main, parse_falls

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and flock")

CLI = [sys.executable, "-u", "-c", "import sys; from gaitbo.cli import main; sys.exit(main())"]

PARAMS = """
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
FALLS = """
[falls]
ask = true
"""
SAFE = """
[[falls.safe]]
hip = 165
duty = 0.7

[[falls.safe]]
duty = 0.25
hip = 150.5
"""
FALL_PROMPT = "fell? (f = fell, Enter = walked, q = quit): "
VALUE_PROMPT = "(f = failed, s = skip, q = quit): "


def run(*args) -> tuple[int, str, str]:
    """A lab command in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main([str(a) for a in args])
        except SystemExit as exc:  # argparse
            rc = int(exc.code or 0)
    return rc, out.getvalue(), err.getvalue()


def ok(*args) -> str:
    rc, out, err = run(*args)
    assert rc == EXIT_OK, (args, out, err)
    return out


def refused(*args) -> str:
    """The command exits 2 with one line on stderr; that line."""
    rc, out, err = run(*args)
    assert rc == EXIT_USAGE, (args, rc, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def records(journal) -> list[dict]:
    return [json.loads(line) for line in Path(journal).read_text().splitlines()]


def tells(journal) -> dict[int, dict]:
    out: dict[int, dict] = {}
    for rec in records(journal):
        if rec["type"] == "tell":
            assert rec["id"] not in out, f"trial {rec['id']} told twice"
            out[rec["id"]] = rec
    return out


@pytest.fixture
def space(tmp_path) -> Path:
    """A space file whose robot can fall: the session asks the fall question."""
    p = tmp_path / "space.toml"
    p.write_text(PARAMS + FALLS)
    return p


@pytest.fixture
def plain(tmp_path) -> Path:
    """A space file without [falls]: the session asks nothing about falls."""
    p = tmp_path / "plain.toml"
    p.write_text(PARAMS)
    return p


def session(*args, stdin: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        CLI + ["session", *map(str, args)], input=stdin, capture_output=True, text=True, timeout=120
    )


# ---------------------------------------------------------------------------- --falls K/M
def test_parse_falls_reads_k_of_m_strictly():
    assert parse_falls("1/3") == (1, 3)
    assert parse_falls(" 0/3 ") == (0, 3)
    assert parse_falls("3/3") == (3, 3)
    for bad, why in [
        ("4/3", "more falls than runs"),
        ("1/0", "counts no runs"),
        ("x", "need K/M"),
        ("", "need K/M"),
        ("1", "need K/M"),
        ("1 / 3", "need K/M"),
        ("-1/3", "need K/M"),
        ("1/3/3", "need K/M"),
        ("1_0/30", "need K/M"),
        ("1.0/3", "need K/M"),
        ("\u0661/3", "need K/M"),  # an Arabic-Indic 1: int() would read it
    ]:
        with pytest.raises(ValueError, match=why) as exc:
            parse_falls(bad)
        assert str(exc.value).startswith("--falls: ") and repr(bad) in str(exc.value)


def test_observe_falls_is_journaled_and_bad_counts_are_refused_with_one_line(tmp_path, space):
    j = tmp_path / "j.jsonl"
    ok("suggest", "--space", space, "--journal", j)
    before = Path(j).read_bytes()
    for bad in ("4/3", "x", "1/0", "1/2", "1_0/3"):
        line = refused("observe", "--journal", j, "--runs", "0.1", "0.2", "0.3", "--falls", bad)
        assert line.startswith("gaitbo observe: error: --falls: ") and repr(bad) in line, line
        assert line.endswith("(nothing recorded)"), line
    assert "--runs gives 3 runs" in refused(
        "observe", "--journal", j, "--runs", "0.1", "0.2", "0.3", "--falls", "1/2"
    )
    assert Path(j).read_bytes() == before  # nothing was written by the refused commands

    out = ok("observe", "--journal", j, "--runs", "0.1", "0.2", "0.3", "--falls", "1/3")
    assert "  falls: 1 of 3 runs fell" in out
    assert tells(j)[0]["falls"] == [1, 3]
    assert read_journal(j).trials[0].falls == (1, 3)

    # --value: the runs are not listed, so M is the operator's; --failed: M may exceed the
    # runs with a value (the run that failed has none).
    ok("suggest", "--journal", j)
    ok("observe", "--journal", j, "--value", "0.25", "--falls", "0/5")
    ok("suggest", "--journal", j)
    ok("observe", "--journal", j, "--failed", "--runs", "0.2", "--falls", "1/2", "--reason", "x")
    ok("suggest", "--journal", j)
    ok("observe", "--journal", j, "--runs", "0.2", "0.3", "0.25")  # no --falls: none recorded
    t = tells(j)
    assert t[1]["falls"] == [0, 5] and t[2]["falls"] == [1, 2] and t[2]["status"] == "failed"
    assert "falls" not in t[3]


def test_without_falls_nothing_about_falls_is_recorded_or_shown(tmp_path, plain):
    j = tmp_path / "j.jsonl"
    out = ok("suggest", "--space", plain, "--journal", j)
    assert "--falls" not in out and "P(fall)" not in out
    out = ok("observe", "--journal", j, "--runs", "0.1", "0.2", "0.3")
    assert "fall" not in out.lower()
    assert "falls" not in tells(j)[0]
    assert "falls" not in read_journal(j).lab
    out = ok("status", "--journal", j)
    header = next(ln for ln in out.splitlines() if ln.startswith("id "))
    assert "falls" not in header and "P(fall)" not in out and "falls so far" not in out
    data = json.loads(ok("status", "--journal", j, "--json"))
    assert data["falls"] == {"trials": 0, "trials_with_fall": 0, "runs": 0, "runs_fell": 0}
    assert data["trials"][0]["falls"] is None and data["trials"][0]["p_fall"] is None
    assert data["recommendation"]["p_fall"] is None


def test_amend_replaces_the_fall_count_and_keeps_it_when_not_given(tmp_path, space):
    j = tmp_path / "j.jsonl"
    ok("suggest", "--space", space, "--journal", j)
    ok("observe", "--journal", j, "--runs", "0.1", "0.2", "0.3", "--falls", "1/3")
    for bad in ("4/3", "x", "1/0"):
        line = refused("amend", "--journal", j, "--id", "0", "--value", "0.2", "--falls", bad)
        assert line.startswith("gaitbo amend: error: --falls: ") and repr(bad) in line, line
    assert "--runs gives 3" in refused(
        "amend", "--journal", j, "--id", "0", "--runs", "0.1", "0.2", "0.3", "--falls", "0/2"
    )
    out = ok("amend", "--journal", j, "--id", "0", "--runs", "0.1", "0.2", "0.4", "--falls", "2/3")
    assert "falls: 1/3 -> 2/3" in out
    assert read_journal(j).trials[0].falls == (2, 3)
    ok("amend", "--journal", j, "--id", "0", "--value", "0.5")  # the falls stay
    assert read_journal(j).trials[0].falls == (2, 3)
    amends = [r for r in records(j) if r["type"] == "amend"]
    assert [a["falls"] for a in amends] == [[2, 3], [2, 3]]
    # The model sees what the journal says: the replayed optimizer has the trial's count.
    opt = BayesOpt.resume(str(j), read_only=True)
    _X, k, m = opt._study.fall_data()
    assert (list(k), list(m)) == ([2], [3])


# ---------------------------------------------------------------------------- the session
def test_session_fall_answers_land_on_their_trial_and_run(tmp_path, space):
    j = tmp_path / "j.jsonl"
    answers = [
        "0.20", "",  # trial 0 run 1: walked (Enter)
        "0.25", "f",  # run 2: fell
        "0.30", "0.22", "w",  # run 3: a number at the fall question is refused; walked
        "0.10", "fell",  # trial 1 run 1: fell
        "0.12", "F",
        "0.11", "walked",
        "q",
    ]  # fmt: skip
    r = session("--space", space, "--journal", j, stdin="\n".join(answers) + "\n")
    assert r.returncode == EXIT_OK, r.stderr
    assert "After each run: did the robot fall (f = fell, Enter = walked)?" in r.stdout
    assert r.stdout.count(FALL_PROMPT) == 7
    assert "'0.22' does not answer whether the robot fell in run 3" in r.stdout
    assert "trial 0: walking speed = 0.25 m/s (mean of 0.2, 0.25, 0.3); falls: 1 of 3 runs" in (
        r.stdout
    )
    assert "trial 1: walking speed = 0.11 m/s (mean of 0.1, 0.12, 0.11); falls: 2 of 3" in (
        r.stdout
    )
    t = tells(j)
    assert t[0]["falls"] == [1, 3] and t[1]["falls"] == [2, 3]
    assert t[0]["info"]["runs"] == [0.2, 0.25, 0.3]  # 0.22 was not taken as a value
    answered = [(r["id"], r["run"], r["fell"]) for r in records(j) if r["type"] == "fall"]
    assert answered == [
        (0, 1, False), (0, 2, True), (0, 3, False), (1, 1, True), (1, 2, True), (1, 3, False)
    ]  # fmt: skip
    # Each fall record follows the measurement of its own run.
    recs = records(j)
    for i, rec in enumerate(recs):
        if rec["type"] == "fall":
            prev = recs[i - 1]
            assert prev["type"] == "measurement" and (prev["id"], prev["run"]) == (
                rec["id"],
                rec["run"],
            )
    assert read_journal(j).trials[1].falls == (2, 3)


def test_session_failed_and_skipped_runs_count_the_runs_made(tmp_path, space):
    j = tmp_path / "j.jsonl"
    answers = [
        "0.2", "",  # trial 0 run 1 walked
        "fell",  # run 2: failed, and "fell" answers the fall question
        "0.3", "f",  # trial 1 run 1: fell
        "f cable loose", "",  # run 2 failed (not a fall): the question is asked, walked
        "0.1", "f",  # trial 2 run 1 fell
        "s",  # skipped: run 2 and 3 were not run
        "q",
    ]  # fmt: skip
    r = session("--space", space, "--journal", j, stdin="\n".join(answers) + "\n")
    assert r.returncode == EXIT_OK, r.stderr
    t = tells(j)
    assert t[0]["status"] == "failed" and t[0]["falls"] == [1, 2]
    assert t[1]["status"] == "failed" and t[1]["falls"] == [1, 2]
    assert t[2]["reason"] == "skipped by the operator" and t[2]["falls"] == [1, 1]
    assert r.stdout.count(FALL_PROMPT) == 4  # not after "fell", which answered it


def test_no_falls_and_a_space_without_falls_ask_nothing(tmp_path, space, plain):
    for i, (sp, extra) in enumerate([(space, ["--no-falls"]), (plain, [])]):
        j = tmp_path / f"j{i}.jsonl"
        r = session("--space", sp, "--journal", j, *extra, stdin="0.2\n0.3\n0.25\nq\n")
        assert r.returncode == EXIT_OK, r.stderr
        assert "fell?" not in r.stdout and "did the robot fall" not in r.stdout
        assert tells(j)[0]["info"]["runs"] == [0.2, 0.3, 0.25]
        assert "falls" not in tells(j)[0]
        assert not [rec for rec in records(j) if rec["type"] == "fall"]


def _reader(stream, sink: list[str]) -> threading.Thread:
    def read():
        while chunk := stream.read1(4096):
            sink.append(chunk.decode())

    th = threading.Thread(target=read, daemon=True)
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
        raise AssertionError(f"{text!r} not in {''.join(self.out)[self.seen :]!r}; {self.err}")

    def send(self, line: str) -> None:
        self.p.stdin.write((line + "\n").encode())
        self.p.stdin.flush()

    def stop(self, sig: int | None = None) -> int:
        """Send ``sig`` (``None``: none, the session ends by itself) and wait for the exit."""
        if sig is not None:
            self.p.send_signal(sig)
        rc = self.p.wait(timeout=60)
        for th in self.threads:
            th.join(timeout=10)
        for stream in (self.p.stdin, self.p.stdout, self.p.stderr):
            with contextlib.suppress(BrokenPipeError):
                stream.close()
        return rc


def test_a_session_stopped_mid_trial_records_no_fall_count_and_the_next_one_goes_on(
    tmp_path, space
):
    j = tmp_path / "j.jsonl"
    # Killed after run 1's value, before its fall answer: the value is kept, nothing is told.
    s = Session("--space", space, "--journal", j)
    s.expect("run 1/3 walking speed [m/s] " + VALUE_PROMPT)
    s.send("0.2")
    s.expect("run 1/3 (0.2) " + FALL_PROMPT)
    deadline = time.monotonic() + 30
    while not any(r["type"] == "measurement" for r in records(j)):
        assert time.monotonic() < deadline
        time.sleep(0.02)
    s.stop(signal.SIGKILL)
    assert not tells(j)
    assert [m["fell"] for m in read_journal(j).trials[0].measurements] == [None]

    # The next session asks run 1's fall question first, then goes on; Ctrl-C after run 2's
    # answer: exit 130, still no tell (no partial fall count becomes a finished trial).
    s = Session("--journal", j)
    s.expect("# trial 0 (init, resumed)")
    s.expect("run 1/3: 0.2 (recorded earlier)")
    s.expect("run 1/3 (0.2) " + FALL_PROMPT)
    s.send("f")
    s.expect("run 2/3 walking speed [m/s] " + VALUE_PROMPT)
    s.send("0.3")
    s.expect("run 2/3 (0.3) " + FALL_PROMPT)
    s.send("")
    s.expect("run 3/3 walking speed [m/s] " + VALUE_PROMPT)
    assert s.stop(signal.SIGINT) == EXIT_INTERRUPTED
    assert not tells(j)
    t0 = read_journal(j).trials[0]
    assert t0.status == "pending" and t0.claimed_by is None
    assert [(m["value"], m["fell"]) for m in t0.measurements] == [(0.2, True), (0.3, False)]
    row = next(ln for ln in ok("status", "--journal", j).splitlines() if ln.startswith("0 "))
    assert "1/2 so far" in row and "pending (2/3 runs)" in row

    # The third session finishes the trial: the count holds every answer once.
    r = session("--journal", j, "--trials", "1", stdin="0.25\nf\n")
    assert r.returncode == EXIT_OK, r.stderr
    assert "run 1/3: 0.2, fell (recorded earlier)" in r.stdout
    assert "run 2/3: 0.3, walked (recorded earlier)" in r.stdout
    assert tells(j)[0]["falls"] == [2, 3]
    assert tells(j)[0]["info"]["runs"] == [0.2, 0.3, 0.25]


def test_a_fall_answer_for_a_trial_recorded_meanwhile_is_not_recorded(tmp_path, space):
    j = tmp_path / "j.jsonl"
    s = Session("--space", space, "--journal", j)
    s.expect(VALUE_PROMPT)
    s.send("0.2")
    s.expect(FALL_PROMPT)
    r = subprocess.run(
        CLI + ["observe", "--journal", str(j), "--id", "0", "--force"]
        + ["--runs", "0.4", "0.5", "--falls", "0/2"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    s.send("f")
    s.expect("not recorded: 'f' for trial 0 run 1: the trial was recorded by another command")
    s.expect(VALUE_PROMPT)  # the session moved on to another trial
    s.send("q")
    assert s.stop() == EXIT_OK
    # observe merged the run gaitbo session recorded (no answer yet) with its own two runs:
    # 0 of those 2 fell.
    assert tells(j)[0]["falls"] == [0, 2] and tells(j)[0]["info"]["runs"] == [0.2, 0.4, 0.5]
    assert not [rec for rec in records(j) if rec["type"] == "fall"]


def test_observe_adds_its_falls_to_the_answers_a_session_saved(tmp_path, space):
    j = tmp_path / "j.jsonl"
    r = session("--space", space, "--journal", j, stdin="0.2\nf\n0.3\n\nq\n")
    assert r.returncode == EXIT_OK, r.stderr
    line = refused("observe", "--journal", j, "--runs", "0.25", "--falls", "1/3")
    assert (
        "--runs gives 1 run" in line
        and "fall answers of the 2 runs gaitbo session recorded are added" in line
    )
    out = ok("observe", "--journal", j, "--runs", "0.25", "--falls", "1/1")
    assert "falls: 2 of 3 runs fell" in out
    assert tells(j)[0]["falls"] == [2, 3]


# ---------------------------------------------------------------------------- status
def test_status_shows_falls_so_far_and_the_fall_models_estimates(tmp_path, space):
    j = tmp_path / "j.jsonl"
    results = [("0.30 0.31 0.29", "0/3"), ("0.05 0.10 0.02", "3/3"), ("0.2 0.1 0.15", "1/3")]
    for runs, falls in results:
        ok("suggest", "--space", space, "--journal", j)
        ok("observe", "--journal", j, "--runs", *runs.split(), "--falls", falls)
    out = ok("suggest", "--journal", j)  # trial 3, pending
    assert "# P(fall) " in out and "--falls K/3" in out
    text = ok("status", "--journal", j)
    assert (
        "falls so far: 2 of 3 trials with a fall (of the finished trials that reported falls), "
        "4 of 9 runs fell"
    ) in text
    header = next(ln for ln in text.splitlines() if ln.startswith("id "))
    assert "falls" in header and "P(fall)" in header
    data = json.loads(ok("status", "--json", "--journal", j))
    assert data["falls"] == {"trials": 3, "trials_with_fall": 2, "runs": 9, "runs_fell": 4}
    assert [t["falls"] for t in data["trials"]] == [[0, 3], [3, 3], [1, 3], None]

    # The numbers are the fall model's: the same as the replayed optimizer computes.
    opt = BayesOpt.resume(str(j), read_only=True)
    X = np.array([t.x for t in read_journal(j).trials])
    p = opt.fall_probability(X)
    assert np.all(np.isfinite(p))
    np.testing.assert_allclose([t["p_fall"] for t in data["trials"]], p, rtol=1e-12)
    assert data["next"] == {"trial": 3, "p_fall": pytest.approx(p[3], rel=1e-12)}
    assert f"next suggestion (trial 3, pending): P(fall) {p[3]:.2g} per run" in text
    rec = data["recommendation"]
    x, _mean, _std = opt.recommend()
    assert rec["p_fall"] == pytest.approx(float(opt.fall_probability(x[None])[0]), rel=1e-12)
    line = next(ln for ln in text.splitlines() if ln.startswith("recommendation"))
    assert f"P(fall) {rec['p_fall']:.2g} per run" in line
    assert ("no evaluated gait has P(fall) <= 0.1 yet" in line) == (rec["p_fall"] > 0.1)


def test_status_with_fall_model_none_counts_falls_without_estimates(tmp_path):
    sp = tmp_path / "space.toml"
    sp.write_text(PARAMS + 'fall_model = "none"\n' + FALLS)
    j = tmp_path / "j.jsonl"
    ok("suggest", "--space", sp, "--journal", j)
    ok("observe", "--journal", j, "--runs", "0.1", "0.2", "0.3", "--falls", "2/3")
    text = ok("status", "--journal", j)
    assert "falls so far: 1 of 1 trials with a fall" in text and "2 of 3 runs fell" in text
    assert "P(fall)" not in text


# ---------------------------------------------------------------------------- safe gaits
def test_safe_gaits_of_the_space_file_are_the_first_trials_and_in_the_header(tmp_path):
    sp = tmp_path / "space.toml"
    sp.write_text(PARAMS + FALLS + SAFE)
    s = load_space(sp)
    assert s.optimizer["safe_points"] == [[165.0, 0.7], [150.5, 0.25]]  # parameter order
    j = tmp_path / "j.jsonl"
    out = ok("suggest", "--space", sp, "--journal", j)
    assert "hip  = 165 deg" in out and "duty = 0.7" in out
    assert read_journal(j).header["config"]["safe_points"] == [[165.0, 0.7], [150.5, 0.25]]
    ok("observe", "--journal", j, "--runs", "0.3", "0.3", "0.3", "--falls", "0/3")
    out = ok("suggest", "--journal", j)
    assert "hip  = 150.5 deg" in out and "duty = 0.25" in out
    # The same space file again is accepted; other safe gaits are a changed setting.
    ok("status", "--journal", j)
    ok("suggest", "--space", sp, "--journal", j)
    sp2 = tmp_path / "other.toml"
    sp2.write_text(PARAMS + FALLS + SAFE.replace("duty = 0.7", "duty = 0.6"))
    line = refused("suggest", "--space", sp2, "--journal", j)
    assert "safe_points (the [[falls.safe]] gaits)" in line and "--allow-changes" in line


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[[falls.safe]]\nhip = 200\nduty = 0.5\n",
         "[[falls.safe]] table 1: hip = 200 is outside its bounds [140.0, 180.0]"),
        ("[[falls.safe]]\nhip = 150\nduty = 0.5\n[[falls.safe]]\nhip = 150\n",
         "[[falls.safe]] table 2: missing duty"),
        ("[[falls.safe]]\nhip = 150\nduty = 0.5\nknee = 3\n",
         "[[falls.safe]] table 1: unknown key 'knee' (value 3); expected one of hip, duty"),
        ('[[falls.safe]]\nhip = "150"\nduty = 0.5\n',
         "[[falls.safe]] table 1: hip must be a finite number, got '150'"),
        ("[[falls.safe]]\nhip = nan\nduty = 0.5\n",
         "[[falls.safe]] table 1: hip must be a finite number, got nan"),
        ("[falls]\nsafe = [[150, 0.5]]\n", "[falls]: safe must be [[falls.safe]] tables"),
        ('[falls]\nask = "yes"\n', "[falls]: ask must be true or false, got 'yes'"),
        ("[falls]\nasked = true\n", "[falls]: unknown key 'asked' (value True)"),
    ],
)  # fmt: skip
def test_bad_safe_gaits_are_refused_naming_the_file_key_and_value(tmp_path, text, message):
    sp = tmp_path / "space.toml"
    sp.write_text(PARAMS + text)
    with pytest.raises(ValueError) as exc:
        load_space(sp)
    assert str(exc.value).startswith(f"{sp} ") and message in str(exc.value), exc.value
    j = tmp_path / "j.jsonl"
    line = refused("suggest", "--space", sp, "--journal", j)
    assert message in line
    assert not j.exists()  # nothing was started


def test_optimizer_fall_settings_and_safe_points_in_the_optimizer_table(tmp_path):
    sp = tmp_path / "space.toml"
    sp.write_text(PARAMS.replace('n_init = 3', 'n_init = 3\nacquisition = "ei"\n'
                                 "fall_weight = true\nmax_fall_risk = 0.3\n"
                                 "recommend_fall_risk = 0.05"))  # fmt: skip
    s = load_space(sp)
    assert s.optimizer["fall_weight"] is True and s.optimizer["max_fall_risk"] == 0.3
    j = tmp_path / "j.jsonl"
    ok("suggest", "--space", sp, "--journal", j)
    cfg = read_journal(j).header["config"]
    assert cfg["fall_weight"] is True and cfg["max_fall_risk"] == 0.3
    assert cfg["recommend_fall_risk"] == 0.05
    sp.write_text(PARAMS.replace("n_init = 3", "n_init = 3\nfall_weight = 1"))
    with pytest.raises(ValueError, match="fall_weight must be true or false, got 1"):
        load_space(sp)
    sp.write_text(PARAMS.replace("n_init = 3", "n_init = 3\nsafe_points = [[150, 0.5]]"))
    with pytest.raises(ValueError, match=r"safe_points = \[\[150, 0.5\]\]: name the known safe"):
        load_space(sp)


def test_the_fall_question_setting_is_recorded_when_the_space_file_changes(tmp_path, space, plain):
    j = tmp_path / "j.jsonl"
    ok("suggest", "--space", plain, "--journal", j)
    assert "--falls" not in ok("suggest", "--journal", j)
    rc, out, err = run("suggest", "--space", space, "--journal", j)
    assert rc == 0 and "recorded the fall question on" in err
    assert "--falls K/3" in out
    assert read_journal(j).lab["falls"] == {"ask": True}


# ---------------------------------------------------------------------------- the journal
def _journal_with_run(tmp_path) -> Path:
    j = tmp_path / "j.jsonl"
    r = session("--space", tmp_path / "space.toml", "--journal", j, stdin="0.2\nq\n")
    assert r.returncode == EXIT_OK, r.stderr
    return j


def test_journal_reader_applies_fall_answers_once_and_warns_about_strays(tmp_path, space):
    j = _journal_with_run(tmp_path)
    base = Path(j).read_text()

    def add(*recs) -> None:
        Path(j).write_text(base + "".join(json.dumps(r) + "\n" for r in recs))

    add({"type": "fall", "id": 0, "run": 1, "fell": True},
        {"type": "fall", "id": 0, "run": 1, "fell": False},
        {"type": "fall", "id": 0, "run": 2, "fell": True},
        {"type": "fall", "id": 9, "run": 1, "fell": True})  # fmt: skip
    c = read_journal(j)
    assert [m["fell"] for m in c.trials[0].measurements] == [True]
    text = " | ".join(c.warnings)
    assert "fall answered twice; the first answer is kept" in text
    assert "trial 0 run 2, which has no measurement" in text
    assert "fall answer for unknown trial 9" in text
    for bad in ("yes", None, 1):
        add({"type": "fall", "id": 0, "run": 1, "fell": bad})
        with pytest.raises(JournalError, match="need true or false"):
            read_journal(j)
    add({"type": "fall", "id": 0, "run": 0, "fell": True})
    with pytest.raises(JournalError, match="run = 0"):
        read_journal(j)
