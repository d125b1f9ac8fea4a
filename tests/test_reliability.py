"""Trials are precious: failed and bad evaluations, bad input, hostile data, Ctrl-C, SIGKILL.

Every fault here is one row of RELIABILITY.md. The oracles are independent of the code under
test: the penalty is recomputed from its documented formula, hostile-data predictions are
checked against the GP's analytic limits, and a run that was killed 20 times is compared
with an uninterrupted run of the same seed.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
from gaitbo import BayesOpt, GaussianProcess, minimize, testfns
from gaitbo.journal import read_journal

#: The penalty margin documented for ``on_error="penalize"`` (worst + 0.1 * spread).
PENALTY_MARGIN = 0.1


def _quad(x):
    return float(np.sum((np.asarray(x) - 0.3) ** 2))


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: BayesOpt([(1.0, 0.0)]), "bounds"),  # lo > hi
        (lambda: BayesOpt([(0.5, 0.5)]), "bounds"),  # lo == hi
        (lambda: BayesOpt([(0.0, math.nan)]), "bounds"),
        (lambda: BayesOpt([(-math.inf, 1.0)]), "bounds"),
        (lambda: BayesOpt([]), "bounds"),  # empty
        (lambda: BayesOpt([(0, 1)], acquisition="thompson"), "acquisition"),
        (lambda: minimize(_quad, [(0, 1)], acquisition="nope", n_evals=2), "acquisition"),
        (lambda: minimize(_quad, [(0, 1)], n_evals=3, n_init=4), "n_init"),
        (lambda: minimize(_quad, [(0, 1)], n_evals=3, batch_size=0), "batch_size"),
        (lambda: minimize(_quad, [(0, 1)], n_evals=3, timeout=-1.0), "timeout"),
        (lambda: minimize(_quad, [(0, 1)], n_evals=3, timeout=math.inf), "timeout"),
        (lambda: minimize(_quad, [(0, 1)], n_evals=3, max_retries=-1), "max_retries"),
        (lambda: minimize(_quad, [(0, 1)], n_evals=3, executor=object()), "executor"),
        (lambda: BayesOpt([(0, 1)]).ask(0), "n"),
        (lambda: GaussianProcess().fit(np.zeros((0, 2)), np.zeros(0)), "X"),  # empty data
        (lambda: GaussianProcess().fit([[0.0], [math.nan]], [1.0, 2.0]), "X"),
        (lambda: GaussianProcess().fit([[0.0], [1.0]], [1.0, math.inf]), "y"),
        (lambda: GaussianProcess().fit([[0.0], [1.0]], [1.0]), "y"),  # length mismatch
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(call, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        call()


@pytest.mark.parametrize(
    ("x", "y"),
    [
        ([0.5], 1.0),  # wrong dimension
        ([0.5, 0.5, 0.5], 1.0),
        ([0.5, math.nan], 1.0),  # non-finite x
        ([0.5, 1.5], 1.0),  # outside the box
    ],
)
def test_tell_rejects_bad_x(x, y, tmp_path):
    path = tmp_path / "j.jsonl"
    opt = BayesOpt([(0, 1), (0, 1)], seed=0, journal=path)
    with pytest.raises(ValueError, match=r"\bx\b"):
        opt.tell(x, y)
    # Nothing half-written: the journal holds the header only.
    assert read_journal(path).trials == []


def test_tell_rejects_bad_y():
    opt = BayesOpt([(0, 1)], seed=0)
    with pytest.raises(ValueError, match=r"\by\b"):
        opt.tell([0.5], "fast")
    with pytest.raises(ValueError, match=r"\by\b"):
        opt.tell([0.5])


# ---------------------------------------------------------------------- failed evaluations
def _flaky(kind):
    """An objective whose 3rd call fails in the way ``kind`` says."""
    calls = []

    def f(x):
        calls.append(1)
        if len(calls) == 3:
            if kind == "raise":
                raise RuntimeError("robot fell over")
            if kind == "nan":
                return math.nan
            if kind == "inf":
                return math.inf
        return _quad(x)

    return f


@pytest.mark.parametrize("kind", ["raise", "nan", "inf"])
def test_failed_evaluation_is_journaled_and_penalized(kind, tmp_path):
    path = tmp_path / "j.jsonl"
    res = minimize(_flaky(kind), [(0, 1), (0, 1)], n_evals=6, n_init=4, seed=1, journal=path)
    assert res.nfev == 6 and res.n_failed == 1
    c = read_journal(path)
    failed = [t for t in c.trials if t.status == "failed"]
    assert len(failed) == 1 and failed[0].id == 2 and failed[0].y is None
    expect = {"raise": "robot fell over", "nan": "nan", "inf": "inf"}[kind]
    assert expect in failed[0].reason
    # The documented penalty: worst + PENALTY_MARGIN * (worst - best) of the values before it.
    ok_before = [t.y for t in c.in_tell_order[:2]]
    worst, best = max(ok_before), min(ok_before)
    assert res.optimizer.y[2] == pytest.approx(worst + PENALTY_MARGIN * (worst - best))
    assert len(c.finished) == 6


def test_skip_and_raise_policies(tmp_path):
    res = minimize(_flaky("raise"), [(0, 1)], n_evals=5, n_init=3, seed=0, on_error="skip")
    assert res.nfev == 5 and res.n_failed == 1
    assert res.optimizer.y.shape == (4,)  # the failed trial is not in the model
    path = tmp_path / "r.jsonl"
    with pytest.raises(ValueError, match="robot fell over"):
        minimize(_flaky("raise"), [(0, 1)], n_evals=5, n_init=3, seed=0, on_error="raise",
                 journal=path)  # fmt: skip
    c = read_journal(path)  # recorded before raising: nothing lost
    assert [t.status for t in c.finished] == ["ok", "ok", "failed"]


def test_ask_tell_failed_flag_uses_the_same_policy(tmp_path):
    opt = BayesOpt([(0, 1)], n_init=3, seed=0, journal=tmp_path / "j.jsonl")
    ys = [0.2, 1.2]
    for y in ys:
        opt.tell(opt.ask(), y)
    x = opt.ask()
    opt.tell(x, failed=True, reason="sensor dropped out")
    assert opt.y[-1] == pytest.approx(1.2 + PENALTY_MARGIN * 1.0)
    t = read_journal(tmp_path / "j.jsonl").trials[-1]
    assert (t.status, t.reason, t.y) == ("failed", "sensor dropped out", None)
    skip = BayesOpt([(0, 1)], n_init=2, seed=0, on_error="skip")
    skip.tell(skip.ask(), failed=True)
    assert skip.y.shape == (0,) and skip.n_evaluated == 1


def test_timeout_is_a_failed_trial(tmp_path):
    def slow_left(x):
        if x[0] < 0.5:
            time.sleep(3.0)
        return _quad(x)

    path = tmp_path / "j.jsonl"
    t0 = time.perf_counter()
    res = minimize(slow_left, [(0, 1)], n_evals=6, n_init=4, seed=3, timeout=0.3, journal=path)
    c = read_journal(path)
    timed_out = [t for t in c.finished if t.status == "failed"]
    assert timed_out and all("timeout" in t.reason for t in timed_out)
    assert all(t.x[0] < 0.5 for t in timed_out)
    assert all(t.x[0] >= 0.5 for t in c.finished if t.status == "ok")
    assert len(c.finished) == res.nfev == 6
    assert time.perf_counter() - t0 < 6 * 0.3 + 2.5  # nobody waited for the sleeps


# ---------------------------------------------------------------------- hostile data
def _check_gp(gp, X, sf2_bound=None):
    rng = np.random.default_rng(0)
    Q = np.vstack([X[:5], rng.uniform(X.min(0), X.max(0) + 1e-9, (20, X.shape[1]))])
    mu, sd = gp.predict(Q, return_std=True)
    assert np.all(np.isfinite(mu)) and np.all(np.isfinite(sd)) and np.all(sd >= 0)
    if sf2_bound is not None:
        assert np.all(sd**2 <= sf2_bound * (1 + 1e-9))


def test_gp_hundreds_of_duplicates():
    X = np.full((400, 1), 0.25)
    y = np.where(np.arange(400) % 2 == 0, 1.0, 0.0)
    gp = GaussianProcess(lengthscales=[0.3], noise_variance=1e-12, optimize=False).fit(X, y)
    _check_gp(gp, X, sf2_bound=1.0)
    # 400 noisy copies of one point: the mean there is their average (analytic limit).
    assert gp.predict([[0.25]])[0] == pytest.approx(0.5, abs=1e-3)
    fitted = GaussianProcess(restarts=2).fit(X, y)
    _check_gp(fitted, X)


def test_gp_points_1e12_apart_and_y_spanning_1e12():
    X = np.array([[0.5], [0.5 + 1e-12], [0.5 + 2e-12], [0.9]])
    y = np.array([1.0, 1.0 + 1e-6, 1.0 - 1e-6, 2.0])
    gp = GaussianProcess(lengthscales=[0.2], noise_variance=1e-14, optimize=False).fit(X, y)
    _check_gp(gp, X, sf2_bound=1.0)
    rng = np.random.default_rng(1)
    Xw = rng.uniform(0, 1, (30, 2))
    yw = 10.0 ** rng.uniform(-6, 6, 30) * rng.choice([-1, 1], 30)  # |y| over 12 decades
    for kernel in ("se_ard", "matern52"):
        gpw = GaussianProcess(kernel=kernel, restarts=2).fit(Xw, yw)
        _check_gp(gpw, Xw)


def test_gp_single_point_interpolates():
    gp = GaussianProcess(lengthscales=[0.5, 0.5], signal_variance=2.0, noise_variance=1e-10,
                         optimize=False).fit([[0.1, 0.2]], [3.0])  # fmt: skip
    mu, sd = gp.predict([[0.1, 0.2], [10.0, 10.0]], return_std=True)
    # Analytic: k(x,x)=2 so mu = 2/(2+1e-10)*3 at the datum, prior (0, sqrt 2) far away.
    assert mu[0] == pytest.approx(3.0, abs=1e-8) and sd[0] < 1e-4
    assert mu[1] == pytest.approx(0.0, abs=1e-12) and sd[1] == pytest.approx(math.sqrt(2.0))
    GaussianProcess().fit([[0.1, 0.2]], [3.0])  # MAP fit on one point: no exception


def test_optimizer_survives_hostile_observations():
    opt = BayesOpt([(0, 1), (0, 1)], n_init=0, seed=0)
    rng = np.random.default_rng(2)
    for _ in range(150):
        opt.tell([0.5, 0.5], float(rng.normal()))  # duplicates
    for k in range(5):
        opt.tell([0.2, 0.2 + k * 1e-12], 1e12 if k % 2 else -1e-3)  # near-duplicates, 1e12
    for _ in range(3):
        x = opt.ask()
        assert np.all((x >= 0) & (x <= 1))
        opt.tell(x, float(rng.normal()))
    mean, std = opt.predict([[0.5, 0.5], [0.2, 0.2]])
    assert np.all(np.isfinite(mean)) and np.all(std >= 0)
    one = BayesOpt([(0, 1)], n_init=0, seed=0)
    one.tell([0.3], 7.0)  # a single observation
    assert 0 <= one.ask()[0] <= 1


# ---------------------------------------------------------------------- Ctrl-C
_SIGINT_SCRIPT = textwrap.dedent(
    """
    import sys, time, numpy as np
    from gaitbo import BayesOpt
    journal = sys.argv[1]
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (int(sys.argv[2]), 3))
    y = np.sin(5 * X.sum(1)) + 0.1 * rng.standard_normal(len(X))
    opt = BayesOpt([(0, 1)] * 3, n_init=0, seed=0, prior_data=(X, y), journal=journal)
    opt.tell([0.5, 0.5, 0.5], 0.0)
    print("ASKING", flush=True)
    try:
        opt.ask()
        print("FINISHED", flush=True)
    except KeyboardInterrupt:
        print("INTERRUPTED", time.monotonic(), flush=True)
        raise
    """
)


def test_ctrl_c_during_a_long_ask_is_prompt_and_keeps_the_journal(tmp_path):
    script = tmp_path / "ask.py"
    script.write_text(_SIGINT_SCRIPT)
    journal = tmp_path / "j.jsonl"
    # 600 observations: the ask (MAP refit + acquisition) takes ~5 s on this machine.
    proc = subprocess.Popen(
        [sys.executable, str(script), str(journal), "600"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline().strip() == "ASKING"
    time.sleep(0.5)  # inside the Rust refit by now
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    line = proc.stdout.readline().split()
    _, err = proc.communicate(timeout=30)
    exited = time.monotonic()
    assert line and line[0] == "INTERRUPTED", (line, err)
    assert float(line[1]) - sent < 1.0, "KeyboardInterrupt took more than a second"
    assert exited - sent < 2.0, "the process did not exit promptly"
    assert proc.returncode != 0 and "KeyboardInterrupt" in err
    c = read_journal(journal)
    assert c.warnings == [] and [t.status for t in c.trials] == ["ok"]
    again = BayesOpt.resume(journal)  # still a valid journal
    assert again.n_evaluated == 1


def test_interrupted_ask_in_process_then_continue_is_exact():
    rng = np.random.default_rng(3)
    X = rng.uniform(0, 1, (250, 2))
    y = np.sin(4 * X.sum(1))

    def run(interrupt):
        opt = BayesOpt([(0, 1)] * 2, n_init=0, seed=4, prior_data=(X, y))
        xs = []
        for i in range(3):
            if interrupt and i == 1:
                # SIGINT to ourselves while the Rust ask (~0.3 s) runs in its helper thread.
                threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()
                with pytest.raises(KeyboardInterrupt):
                    opt.ask()
            x = opt.ask()
            xs.append(x)
            opt.tell(x, _quad(x))
        return np.asarray(xs)

    np.testing.assert_array_equal(run(True), run(False))


# ---------------------------------------------------------------------- crash safety
def test_torn_last_line_is_reported_skipped_and_redone(tmp_path, capsys):
    f = testfns.branin
    full = minimize(f, f.bounds, n_evals=9, n_init=4, seed=5)
    path = tmp_path / "j.jsonl"
    minimize(f, f.bounds, n_evals=7, n_init=4, seed=5, journal=path)
    raw = path.read_bytes()
    path.write_bytes(raw[: raw.rfind(b"\n", 0, len(raw) - 1) + 25])  # power cut mid-line
    c = read_journal(path)
    assert c.torn_bytes > 0 and c.warnings and len(c.finished) == 6
    with pytest.warns(RuntimeWarning, match="torn"):
        res = minimize(f, f.bounds, n_evals=9, n_init=4, seed=5, journal=path)
    # Reported as a warning (stderr), never on stdout, which `gaitbo suggest` prints to.
    assert capsys.readouterr().out == ""
    np.testing.assert_allclose(res.x_iters, full.x_iters, rtol=0, atol=1e-9)
    assert (tmp_path / "j.jsonl.torn").exists()
    assert len(read_journal(path).finished) == 9


_KILL_SCRIPT = textwrap.dedent(
    """
    import sys, time
    from gaitbo import minimize, testfns
    f = testfns.hartmann3
    def slow(x):
        time.sleep(0.25)
        return f(x)
    minimize(slow, f.bounds, n_evals=int(sys.argv[2]), n_init=4, seed=13, journal=sys.argv[1])
    """
)


def test_twenty_sigkills_then_resume_lose_nothing(tmp_path):
    """SIGKILL at 20 seeded random moments (import, ask, evaluation, journal write)."""
    script = tmp_path / "run.py"
    script.write_text(_KILL_SCRIPT)
    path = tmp_path / "trials.jsonl"
    n_evals = 50
    rng = np.random.default_rng(2026)
    kills, torn, progress = 0, 0, []
    for _ in range(20):
        proc = subprocess.Popen([sys.executable, str(script), str(path), str(n_evals)])
        time.sleep(rng.uniform(0.2, 1.2))
        if proc.poll() is None:
            kills += 1
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if path.exists():
            c = read_journal(path)  # readable after every single kill
            assert len(c.finished) < n_evals
            torn += bool(c.warnings)
            progress.append(len(c.finished))
    assert kills == 20, "the run finished before it could be killed; lengthen it"
    print(f"20 SIGKILLs: torn last line after {torn}; finished trials after each: {progress}")
    f = testfns.hartmann3
    res = minimize(f, f.bounds, n_evals=n_evals, n_init=4, seed=13, journal=path)
    # Every finished trial is in the journal exactly once...
    tells = [json.loads(line) for line in path.read_text().splitlines()]
    told_ids = [r["id"] for r in tells if r["type"] == "tell"]
    assert len(told_ids) == len(set(told_ids)) == n_evals
    c = read_journal(path)
    assert not c.pending and [t.id for t in c.trials] == list(range(n_evals))
    # ... and the killed-and-resumed run is the uninterrupted one.
    ref = minimize(f, f.bounds, n_evals=n_evals, n_init=4, seed=13)
    np.testing.assert_allclose(res.x_iters, ref.x_iters, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.func_vals, ref.func_vals, rtol=0, atol=1e-8)
