"""Every script in examples/ runs with a small budget and writes what it says it writes.

Each script is run as a user would run it (a subprocess, ``--quick --out TMP``); the checks
recompute what the outputs claim from the journal and from the problem itself.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from gaitbo.journal import read_journal

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
TESTED = {
    "own_objective.py",
    "ask_tell_external.py",
    "resume_journal.py",
    "dask_batch.py",
    "plot_run.py",
}


def run_example(name: str, *args: str, timeout: float = 180) -> str:
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("GAITBO_QUICK", None)  # the scripts must honour --quick on their own
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        cwd=ROOT,
    )
    assert p.returncode == 0, f"{name} {args}: exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p.stdout


def test_every_example_script_is_tested():
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert scripts == TESTED, f"untested examples: {scripts - TESTED}; gone: {TESTED - scripts}"


def _is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 1000


def test_own_objective(tmp_path):
    run_example("own_objective.py", "--quick", "--out", str(tmp_path))
    res = json.loads((tmp_path / "result.json").read_text())
    contents = read_journal(tmp_path / "journal.jsonl")
    assert res["evaluations"] == len(contents.finished) == 12
    assert not contents.pending
    ys = [t.y for t in contents.finished]
    assert res["fun_best_observed"] == min(ys)
    # The recommendation is one of the evaluated points (lowest posterior mean).
    assert any(np.allclose(t.x, res["x"]) for t in contents.finished)
    bounds = np.array([(-1.0, 1.0), (-3.0, 3.0), (0.0, 5.0)])
    assert np.all((bounds[:, 0] <= res["x"]) & (res["x"] <= bounds[:, 1]))
    # Journaled values are the bowl plus noise of std 0.01: within 6 std of the bowl.
    for t in contents.finished:
        bowl = float(np.sum((np.asarray(t.x) - [0.3, -1.0, 2.0]) ** 2))
        assert abs(t.y - bowl) < 0.06


def test_ask_tell_external(tmp_path):
    run_example("ask_tell_external.py", "--quick", "--out", str(tmp_path))
    contents = read_journal(tmp_path / "journal.jsonl")
    assert len(contents.finished) == 8 and not contents.pending
    for t in contents.finished:
        a, b = t.x
        if a < 0.1 and b > 0.9:  # the external program exits with status 3 there
            assert t.status == "failed" and t.reason == "exit status 3"
        else:
            expected = (a - 0.7) ** 2 + 2 * (b - 0.2) ** 2 + 0.1 * math.sin(9 * a)
            assert t.status == "ok" and abs(t.y - expected) <= 1e-6
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["finished"] == 8
    # Running it again with a larger budget continues the same journal.
    run_example("ask_tell_external.py", "--trials", "10", "--out", str(tmp_path))
    again = read_journal(tmp_path / "journal.jsonl")
    assert len(again.finished) == 10
    assert [t.x for t in again.finished[:8]] == [t.x for t in contents.finished]


def test_resume_journal(tmp_path):
    out = run_example("resume_journal.py", "--quick", "--out", str(tmp_path))
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["pending_at_crash"] == [res["finished_before_crash"]]
    assert res["pending_reoffered_first"] and res["finished_trials_kept"]
    assert res["same_as_uninterrupted"]
    contents = read_journal(tmp_path / "journal.jsonl")
    assert len(contents.finished) == res["evaluations"] == 10 and not contents.pending
    assert sorted(t.id for t in contents.trials) == list(range(10))  # nothing asked twice
    assert "same trials as an uninterrupted run: True" in out


def test_dask_batch(tmp_path):
    pytest.importorskip("distributed")
    run_example("dask_batch.py", "--quick", "--out", str(tmp_path))
    res = json.loads((tmp_path / "result.json").read_text())
    contents = read_journal(tmp_path / "journal.jsonl")
    assert res["evaluations"] == len(contents.finished) == 8 and res["failed"] == 0
    assert res["workers"] == 2
    # Hartmann-3 (Dixon and Szegő), written out here independently of the Rust core (with
    # P[3][0] = 0.03815, the value that gives f* = -3.86278 at the published minimizer).
    alpha = np.array([1.0, 1.2, 3.0, 3.2])
    A = np.array([[3.0, 10, 30], [0.1, 10, 35], [3.0, 10, 30], [0.1, 10, 35]])
    P = 1e-4 * np.array(
        [[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381.5, 5743, 8828]]
    )
    for t in contents.finished:
        x = np.asarray(t.x)
        expected = -np.sum(alpha * np.exp(-np.sum(A * (x - P) ** 2, axis=1)))
        assert abs(t.y - expected) < 1e-9
        assert "worker_pid" in t.info


def test_plot_run(tmp_path):
    run_example("plot_run.py", "--quick", "--out", str(tmp_path))
    for name in ("best_so_far.png", "predicted_band.png"):
        assert _is_png(tmp_path / name), name
    res = json.loads((tmp_path / "plot_run.json").read_text())
    contents = read_journal(tmp_path / "journal.jsonl")
    assert res["evaluations"] == len(contents.finished) == 10
    assert res["best"] == min(t.y for t in contents.finished)
    assert res["predicted"] == 9  # every evaluation but the first had a model before it


def test_plot_run_on_another_runs_journal(tmp_path):
    run_example("own_objective.py", "--quick", "--out", str(tmp_path / "own"))
    run_example("plot_run.py", str(tmp_path / "own" / "journal.jsonl"), "--out", str(tmp_path))
    assert _is_png(tmp_path / "predicted_band.png")
    assert json.loads((tmp_path / "plot_run.json").read_text())["evaluations"] == 12
