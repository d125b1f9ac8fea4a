"""The journal format (docs/journal.md): round trips, torn lines, the record types of versions
1 and 2, and the diagnosis of every kind of damaged or wrong file.

The expected contents are written here by hand as JSON lines (the format as documented), not
produced by the writer under test, so a writer and reader that agree on a wrong format fail.
"""

import codecs
import json
import os

import pytest
from gaitbo.journal import FORMAT, VERSION, Journal, JournalError, read_journal

HEADER = {
    "type": "header",
    "format": "gaitbo-journal",
    "version": 1,
    "created": "2026-12-13T09:05:50.014+00:00",
    "space": {"names": ["a", "b"], "bounds": [[0.0, 1.0], [-2.0, 2.0]]},
    "config": {"seed": 3},
}
ASK0 = {"type": "ask", "id": 0, "x": [0.5, 1.0], "source": "init", "time": "t0"}
TELL0 = {"type": "tell", "id": 0, "x": [0.5, 1.0], "y": 0.41, "status": "ok", "time": "t1"}
ASK1 = {"type": "ask", "id": 1, "x": [0.25, -1.0], "source": "bo"}
TELL1 = {"type": "tell", "id": 1, "x": [0.25, -1.0], "y": -0.2, "status": "ok"}


def _write(path, records, tail=b""):
    with open(path, "wb") as fh:
        for rec in records:
            fh.write((json.dumps(rec) + "\n").encode())
        fh.write(tail)


def test_reads_a_hand_written_version_1_journal(tmp_path):
    # The example of docs/journal.md, extended by a failed trial, a pending one and user data.
    p = tmp_path / "j.jsonl"
    _write(
        p,
        [
            HEADER,
            ASK0,
            TELL0,
            {"type": "ask", "id": 1, "x": [0.25, -1.0], "source": "bo", "state": {"n_fit": 1}},
            {"type": "ask", "id": 2, "x": [0.75, 0.0], "source": "bo"},
            {"type": "tell", "id": 2, "x": [0.75, 0.0], "y": None, "status": "failed",
             "reason": "fell", "info": {"energy": 3.5}, "duration": 12.0},
            {"type": "tell", "id": 3, "x": [0.1, 0.2], "y": -1.5, "status": "ok"},
        ],
    )  # fmt: skip
    c = read_journal(p)
    assert c.warnings == [] and c.torn_bytes == 0 and c.lab is None and c.version == 1
    assert [t.id for t in c.trials] == [0, 1, 2, 3]
    t0, t1, t2, t3 = c.trials
    assert (t0.y, t0.status, t0.source, t0.asked, t0.told) == (0.41, "ok", "init", "t0", "t1")
    assert t1.status == "pending" and t1.state == {"n_fit": 1} and t1.measurements == []
    assert (t2.y, t2.status, t2.reason, t2.info, t2.duration) == (
        None,
        "failed",
        "fell",
        {"energy": 3.5},
        12.0,
    )
    assert t3.source == "user" and t3.x == [0.1, 0.2]
    assert [t.id for t in c.pending] == [1]
    assert [t.id for t in c.in_tell_order] == [0, 2, 3]
    assert c.next_id == 4
    assert all(t.corrections == [] and t.claimed_by is None for t in c.trials)


def test_writer_round_trip_with_measurements_and_lab(tmp_path):
    p = tmp_path / "j.jsonl"
    j = Journal.create(p, {"space": HEADER["space"], "lab": {"objective": {"runs": 3}}})
    j.ask(0, [0.5, 1.0], "init")
    j.measurement(0, 1, 0.41)
    j.measurement(0, 2, None, status="failed", reason="fell")
    j.ask(1, [0.2, 0.0], "bo")
    j.measurement(1, 1, 0.3)
    j.measurement(1, 2, 0.5)
    j.measurement(1, 3, 0.4)
    j.tell(1, [0.2, 0.0], -0.4, info={"runs": [0.3, 0.5, 0.4], "measured": 0.4})
    j.lab({"objective": {"runs": 2}})
    lines = [json.loads(line) for line in p.read_text().splitlines()]
    assert lines[0]["format"] == FORMAT and lines[0]["version"] == VERSION == 2
    assert [r["type"] for r in lines] == ["header", "ask", "measurement", "measurement", "ask"] + [
        "measurement"
    ] * 3 + ["tell", "lab"]
    assert lines[3] == {
        "type": "measurement",
        "id": 0,
        "run": 2,
        "value": None,
        "status": "failed",
        "reason": "fell",
        "time": lines[3]["time"],
    }
    c = read_journal(p)
    t0, t1 = c.trials
    assert t0.status == "pending"
    assert [(m["run"], m["value"], m["status"]) for m in t0.measurements] == [
        (1, 0.41, "ok"),
        (2, None, "failed"),
    ]
    assert t0.measurements[1]["reason"] == "fell"
    assert [m["value"] for m in t1.measurements] == [0.3, 0.5, 0.4]
    assert t1.y == -0.4 and t1.info["runs"] == [0.3, 0.5, 0.4]
    assert c.lab["objective"] == {"runs": 2}  # the last lab record replaces the header's
    assert c.lab_line == 10


def test_measurement_edge_cases_warn_with_the_line_and_keep_the_first(tmp_path):
    p = tmp_path / "j.jsonl"
    _write(
        p,
        [
            HEADER,
            {"type": "ask", "id": 0, "x": [0.5, 1.0]},
            {"type": "measurement", "id": 0, "run": 2, "value": 0.2},
            {"type": "measurement", "id": 0, "run": 1, "value": 0.1},
            {"type": "measurement", "id": 0, "run": 1, "value": 0.9},  # line 5: run 1 again
            {"type": "measurement", "id": 7, "run": 1, "value": 0.9},  # line 6: unknown trial
            {"type": "tell", "id": 0, "x": [0.5, 1.0], "y": 0.15, "status": "ok"},
            {"type": "measurement", "id": 0, "run": 3, "value": 0.9},  # line 8: after the tell
            {"type": "tell", "id": 0, "x": [0.5, 1.0], "y": 9.0, "status": "ok"},  # line 9
            {"type": "future-kind", "id": 0, "payload": [1, 2]},
        ],
    )
    c = read_journal(p)
    (t,) = c.trials
    assert [(m["run"], m["value"]) for m in t.measurements] == [(1, 0.1), (2, 0.2)]
    assert t.y == 0.15
    assert len(c.warnings) == 4
    where = f"journal {p}, line"
    assert any(w.startswith(f"{where} 5:") and "recorded twice" in w for w in c.warnings)
    assert any(w.startswith(f"{where} 6:") and "unknown trial 7" in w for w in c.warnings)
    assert any(w.startswith(f"{where} 8:") and "finished trial 0" in w for w in c.warnings)
    assert any(
        w.startswith(f"{where} 9:") and "told a second time (first at line 7)" in w
        for w in c.warnings
    )
    assert c.other == [{"type": "future-kind", "id": 0, "payload": [1, 2]}]


@pytest.mark.parametrize(
    "tail", [b'{"type":"tell","id":0,"x":[0.5', b'{"type":"tell"\x00\x00\x00\n', b"\x00\x00\n"]
)
def test_torn_last_line_is_skipped_then_moved_aside(tmp_path, tail):
    p = tmp_path / "j.jsonl"
    _write(p, [HEADER, {"type": "ask", "id": 0, "x": [0.5, 1.0], "source": "init"}], tail)
    c = read_journal(p)
    (warning,) = c.warnings
    assert warning.startswith(f"journal {p}, line 3: last line is torn")
    assert c.torn_bytes == len(tail)
    assert [t.status for t in c.trials] == ["pending"]
    good = p.read_bytes()[: -len(tail)]
    Journal(p).tell(0, [0.5, 1.0], 0.3)
    raw = p.read_bytes()
    assert raw.startswith(good) and raw.endswith(b"\n")
    c2 = read_journal(p)
    assert c2.warnings == [] and c2.trials[0].y == 0.3
    side = (tmp_path / "j.jsonl.torn").read_bytes()
    assert side.rstrip(b"\n") == tail.rstrip(b"\n")


def test_create_refuses_to_overwrite(tmp_path):
    p = tmp_path / "j.jsonl"
    Journal.create(p, {"space": HEADER["space"]})
    size = os.path.getsize(p)
    with pytest.raises(FileExistsError):
        Journal.create(p, {"space": HEADER["space"]})
    assert os.path.getsize(p) == size


def test_non_finite_values_are_written_as_strings(tmp_path):
    p = tmp_path / "j.jsonl"
    j = Journal.create(p, {"space": HEADER["space"]})
    j.tell(0, [0.5, 1.0], 1.0, info={"energy": float("nan"), "peak": float("inf")})
    rec = json.loads(p.read_text().splitlines()[1])
    assert rec["info"] == {"energy": "nan", "peak": "inf"}
    assert read_journal(p).trials[0].info == {"energy": "nan", "peak": "inf"}


# ---------------------------------------------------------------------------- version 2
def test_retract_and_amend_are_applied_in_order(tmp_path):
    p = tmp_path / "j.jsonl"
    _write(
        p,
        [
            dict(HEADER, version=2),
            ASK0,
            TELL0,
            ASK1,
            TELL1,
            {"type": "tell", "id": 2, "x": [0.9, 0.0], "y": 5.0, "status": "ok",
             "info": {"measured": 5.0, "energy": 1.0}},
            {"type": "retract", "id": 0, "reason": "typo: 1_0", "time": "t5"},
            {"type": "amend", "id": 1, "y": -0.3, "status": "ok", "reason": None,
             "info": {"measured": 0.3}, "time": "t6"},
            {"type": "amend", "id": 2, "y": None, "status": "failed", "reason": "cable"},
            {"type": "retract", "id": 1, "reason": None},
            {"type": "amend", "id": 1, "y": -0.35, "status": "ok", "reason": None},
        ],
    )  # fmt: skip
    c = read_journal(p)
    assert c.warnings == []
    t0, t1, t2 = c.trials
    assert t0.status == "retracted" and t0.y == 0.41  # the original value stays readable
    assert [r["type"] for r in t0.corrections] == ["retract"]
    assert t0.corrections[0]["reason"] == "typo: 1_0" and t0.corrections[0]["line"] == 7
    # Amended, retracted, amended again: the last correction wins; an amend without info
    # keeps the info of the one before.
    assert (t1.status, t1.y, t1.info) == ("ok", -0.35, {"measured": 0.3})
    assert [r["type"] for r in t1.corrections] == ["amend", "retract", "amend"]
    assert (t2.status, t2.y, t2.reason) == ("failed", None, "cable")
    assert t2.info == {"measured": 5.0, "energy": 1.0}
    # Retracted trials are neither finished nor pending; amended ones keep their tell position.
    assert [t.id for t in c.finished] == [1, 2] and c.pending == []
    assert [t.id for t in c.in_tell_order] == [1, 2]
    assert [t.id for t in c.retracted] == [0]


def test_corrections_of_unknown_or_pending_trials_warn(tmp_path):
    p = tmp_path / "j.jsonl"
    _write(
        p,
        [
            dict(HEADER, version=2),
            ASK0,
            {"type": "retract", "id": 9, "reason": None},
            {"type": "amend", "id": 0, "y": 1.0, "status": "ok"},
        ],
    )
    c = read_journal(p)
    assert c.trials[0].status == "pending" and c.trials[0].y is None
    assert len(c.warnings) == 2
    assert "line 3: retract of unknown trial 9" in c.warnings[0]
    assert "line 4: amend of trial 0, which has no result yet" in c.warnings[1]


def test_a_tell_after_a_correction_of_its_trial_is_out_of_order(tmp_path):
    p = tmp_path / "j.jsonl"
    _write(p, [HEADER, ASK0, {"type": "retract", "id": 0, "reason": None}, TELL0])
    with pytest.raises(JournalError, match="line 4: the tell of trial 0 comes after its retract"):
        read_journal(p)


def test_claims_release_and_tell(tmp_path):
    p = tmp_path / "j.jsonl"
    j = Journal.create(p, {"space": HEADER["space"]})
    j.ask(0, [0.5, 1.0], "init")
    j.ask(1, [0.2, 0.0], "init")
    j.ask(2, [0.3, 0.0], "init")
    j.claim(0, "lab-pc:100")
    j.claim(1, "lab-pc:100")
    j.claim(2, "lab-pc:200")
    j.release(1, "lab-pc:100")
    j.release(2, "lab-pc:999")  # not the owner: no effect
    j.tell(0, [0.5, 1.0], 0.1)
    c = read_journal(p)
    assert [t.claimed_by for t in c.trials] == [None, None, "lab-pc:200"]
    assert c.trials[2].claimed_at is not None
    j.release(2, "lab-pc:200", by="lab-pc:300", reason="its process is no longer running")
    rec = json.loads(p.read_text().splitlines()[-1])
    assert rec["by"] == "lab-pc:300" and rec["reason"] == "its process is no longer running"
    assert read_journal(p).trials[2].claimed_by is None


def test_config_records_are_listed_and_applied(tmp_path):
    p = tmp_path / "j.jsonl"
    j = Journal.create(p, {"space": HEADER["space"], "config": {"kernel": "se_ard", "n_init": 3}})
    j.config({"kernel": ("se_ard", "matern52")})
    j.config({"n_init": [3, 5], "kernel": ["matern52", "se_ard"]})
    c = read_journal(p)
    assert [r["changes"] for r in c.config_changes] == [
        {"kernel": ["se_ard", "matern52"]},
        {"n_init": [3, 5], "kernel": ["matern52", "se_ard"]},
    ]
    assert c.config == {"kernel": "se_ard", "n_init": 5}
    assert c.header["config"] == {"kernel": "se_ard", "n_init": 3}  # the header is not changed


@pytest.mark.parametrize("kind", ["retract", "amend", "config"])
def test_a_correction_turns_a_version_1_journal_into_version_2(tmp_path, kind):
    p = tmp_path / "j.jsonl"
    _write(p, [HEADER, ASK0, TELL0])
    before = p.read_bytes()
    j = Journal(p)
    {
        "retract": lambda: j.retract(0, reason="typo"),
        "amend": lambda: j.amend(0, 0.5),
        "config": lambda: j.config({"seed": [3, 4]}),
    }[kind]()
    after = p.read_bytes()
    first, rest = before.split(b"\n", 1)
    # One byte changed in place (the version), every other byte kept, one record appended.
    assert after.startswith(first.replace(b'"version": 1', b'"version": 2') + b"\n" + rest)
    assert len(after.split(b"\n")) == len(before.split(b"\n")) + 1
    c = read_journal(p)
    assert c.version == 2 and c.header == dict(HEADER, version=2)
    # What a version-1 reader does with this journal: it refuses it (its check is
    # `version > VERSION`), instead of silently using the retracted or replaced value.
    assert c.header["version"] > 1
    j.retract(0) if kind != "retract" else j.amend(0, 0.6)  # already version 2: unchanged
    assert read_journal(p).version == 2


def test_claims_do_not_change_the_version(tmp_path):
    p = tmp_path / "j.jsonl"
    _write(p, [HEADER, ASK0])
    Journal(p).claim(0, "pc:1")
    assert read_journal(p).version == 1 and read_journal(p).trials[0].claimed_by == "pc:1"


def test_amend_checks_its_arguments(tmp_path):
    p = tmp_path / "j.jsonl"
    _write(p, [HEADER, ASK0, TELL0])
    before = p.read_bytes()
    with pytest.raises(ValueError, match="status: need 'ok' or 'failed', got 'bad'"):
        Journal(p).amend(0, 1.0, status="bad")
    with pytest.raises(ValueError, match="y: an ok result needs a finite number, got nan"):
        Journal(p).amend(0, float("nan"))
    assert p.read_bytes() == before


# ---------------------------------------------------------------------------- diagnoses
def _raw(records):
    return b"".join((json.dumps(r) + "\n").encode() for r in records)


GOOD = _raw([HEADER, ASK0, TELL0, ASK1, TELL1])


@pytest.mark.parametrize(
    "name, data, line, message",
    [
        ("empty", b"", None, "is empty (0 bytes)"),
        ("blank", b"\n  \n", None, "holds only blank lines"),
        ("space.toml", b'[parameters.hip]\nlow = 140\n', 1,
         "is not a gaitbo journal: line 1 is not JSON (Expecting value: '[parameters.hip]'); "
         "it looks like a TOML file (a space file goes to --space, not --journal)"),
        ("x.jsonl", b"low = 1\n", 1, "it looks like a TOML or INI file"),
        ("data.csv", b"hip,duty,speed\n1,2,3\n", 1, "it looks like a CSV file"),
        ("pretty.json", json.dumps(HEADER, indent=2).encode(), 1,
         "spread over several lines, not JSON lines"),
        ("bom", codecs.BOM_UTF8 + GOOD, 1, "starts with a UTF-8 byte-order mark"),
        ("utf16", "\ufeff".encode("utf-16-le") + GOOD.decode().encode("utf-16-le"), 1,
         "is UTF-16LE text (it starts with a UTF-16LE byte-order mark)"),
        ("utf16be", GOOD.decode().encode("utf-16-be"), 1,
         "is UTF-16BE text without a byte-order mark"),
        ("utf32", GOOD.decode().encode("utf-32"), 1, "is UTF-32LE text"),
        ("latin1", _raw([HEADER, ASK0]).replace(b"init", "ünit".encode("latin-1")) + GOOD[-60:],
         2, "is not valid UTF-8: byte 0xfc at column"),
        ("corrupt", _raw([HEADER]) + b'{"type": "ask", "id": 0, "x": [0.5\n' + _raw([ASK1]), 2,
         "is not valid JSON (Expecting ',' delimiter at column 35"),
        ("nan", _raw([HEADER, ASK0]) + b'{"type":"tell","id":0,"x":[0.5,1.0],"y":NaN}\n', 3,
         "holds the non-finite number NaN"),
        ("nan-string", _raw([HEADER, ASK0, dict(TELL0, y="nan")]), 3,
         "status ok and y = 'nan'; need a finite number"),
        ("no-header", _raw([ASK0, TELL0]), 1,
         "has no header: line 1 is a 'ask' record"),
        ("header-later", _raw([ASK0, HEADER, TELL0]), 1,
         "is a 'ask' record and the header is at line 2: the lines are out of order"),
        ("tell-before-ask", _raw([HEADER, TELL0, ASK0]), 3,
         "the ask of trial 0 comes after its tell (line 2): the lines are out of order"),
        ("measurement-before-ask",
         _raw([HEADER, {"type": "measurement", "id": 0, "run": 1, "value": 0.1}, ASK0]), 3,
         "the ask of trial 0 comes after a record of it at line 2"),
        ("second-ask", _raw([HEADER, ASK0, dict(ASK0, x=[0.1, 0.1])]), 3,
         "a second ask of trial 0 (the first is at line 2)"),
        ("concatenated", GOOD + _raw([dict(HEADER, created="later"), ASK0]), 6,
         "is a second header: two journals were concatenated"),
        ("twice", GOOD + GOOD, 6, "repeats the header (line 1)"),
        ("torn-header", GOOD[:40], 1, "the header is incomplete (40 bytes without a newline)"),
        ("wrong-dimension", _raw([HEADER, dict(ASK0, x=[0.5])]), 2,
         "ask of trial 0 has 1 values in x; the header's space has 2"),
        ("x-mismatch", _raw([HEADER, ASK0, dict(TELL0, x=[0.5, 1.5])]), 3,
         "the tell of trial 0 has x = [0.5, 1.5], its ask (line 2) x = [0.5, 1.0]"),
        ("bad-status", _raw([HEADER, ASK0, dict(TELL0, status="done")]), 3,
         "has status 'done'; need ok or failed"),
        ("bad-id", _raw([HEADER, dict(ASK0, id="0")]), 2, "ask record has id '0'"),
        ("no-x", _raw([HEADER, {"type": "ask", "id": 0}]), 2, "has x = None"),
        ("not-a-record", _raw([HEADER]) + b'[1, 2]\n' + _raw([ASK0]), 2,
         'is not a gaitbo record (no "type")'),
        ("newer", _raw([dict(HEADER, version=3)]), 1,
         "format version 3, newer than this gaitbo reads (2)"),
        ("other-format", _raw([dict(HEADER, format="other")]), 1, "format 'other'"),
        ("bad-bounds", _raw([dict(HEADER, space={"bounds": [[1, 0]]})]), 1,
         "space.bounds[0] = [1, 0]; need [lo, hi] with lo < hi"),
        ("bad-claim", _raw([HEADER, ASK0, {"type": "claim", "id": 0, "owner": ""}]), 3,
         "claim of trial 0 has owner = ''"),
        ("bad-config", _raw([HEADER, {"type": "config", "changes": {"seed": 4}}]), 2,
         "config record has changes = {'seed': 4}"),
        ("duplicated-claim",
         _raw([HEADER, ASK0, {"type": "claim", "id": 0, "owner": "pc:1", "time": "t"},
               {"type": "release", "id": 0, "owner": "pc:1"},
               {"type": "claim", "id": 0, "owner": "pc:1", "time": "t"}]), 5,
         "repeats line 3 exactly: a claim record cannot occur twice"),
    ],
)  # fmt: skip
def test_every_problem_is_named_with_file_and_line(tmp_path, name, data, line, message):
    p = tmp_path / name
    p.write_bytes(data)
    with pytest.raises(JournalError) as info:
        read_journal(p)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.path == p and err.line == line, str(err)
    where = f"journal {p}" + (f", line {line}" if line is not None else "")
    assert str(err).startswith(where + ": ") and message in str(err), str(err)


def test_exact_duplicates_of_data_lines_are_skipped_with_a_warning(tmp_path):
    p = tmp_path / "j.jsonl"
    _write(p, [HEADER, ASK0, TELL0, ASK0, ASK1, TELL0, TELL1, TELL1])
    c = read_journal(p)
    assert [(t.id, t.status, t.y) for t in c.trials] == [(0, "ok", 0.41), (1, "ok", -0.2)]
    assert [w.split(", ", 1)[1] for w in c.warnings] == [
        "line 4: repeats line 2 exactly; skipped",
        "line 6: repeats line 3 exactly; skipped",
        "line 8: repeats line 7 exactly; skipped",
    ]


def test_a_directory_and_a_missing_file(tmp_path):
    with pytest.raises(JournalError, match=r"is a directory, not a journal file") as info:
        read_journal(tmp_path)
    assert info.value.line is None
    with pytest.raises(FileNotFoundError):
        read_journal(tmp_path / "missing.jsonl")


def test_crlf_line_endings_read(tmp_path):
    # A journal copied through Windows: the lines end in \r\n; nothing is lost.
    p = tmp_path / "j.jsonl"
    p.write_bytes(GOOD.replace(b"\n", b"\r\n"))
    c = read_journal(p)
    assert c.warnings == [] and [t.y for t in c.finished] == [0.41, -0.2]
