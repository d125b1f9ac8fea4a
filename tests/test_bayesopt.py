"""The Bayesian-optimization engine: sample efficiency, noise, determinism, ask/tell, resume."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time

import gaitbo
import numpy as np
import pytest
from gaitbo import BayesOpt, minimize, testfns
from gaitbo.journal import read_journal


def _regrets(fun, n_init, n_evals, seeds, **kw):
    out = []
    for seed in seeds:
        res = minimize(fun, fun.bounds, n_evals=n_evals, n_init=n_init, seed=seed, **kw)
        out.append(fun(res.x) - fun.f_opt)
    return np.asarray(out)


def test_branin_median_regret_below_1e3():
    regrets = _regrets(testfns.branin, 5, 50, range(5))
    assert np.median(regrets) < 1e-3, regrets


def test_hartmann6_median_regret_below_1e2():
    regrets = _regrets(testfns.hartmann6, 10, 100, range(5))
    assert np.median(regrets) < 1e-2, regrets


def test_noisy_quadratic_recommendation_beats_best_observation():
    """Under noise the luckiest observation is biased; the posterior-mean choice is not."""
    x_star = np.array([0.3, -0.2])
    sigma = 0.1

    def clean(x):
        return float(np.sum((x - x_star) ** 2) * 4.0)

    d_rec, d_obs = [], []
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)

        def noisy(x, rng=rng):
            return clean(x) + sigma * rng.standard_normal()

        res = minimize(noisy, [(-1, 1), (-1, 1)], n_evals=40, n_init=5, seed=seed)
        d_rec.append(np.linalg.norm(res.x - x_star))
        d_obs.append(np.linalg.norm(res.x_best_observed - x_star))
    assert np.mean(d_rec) < np.mean(d_obs), (d_rec, d_obs)


def test_same_seed_same_run_and_result_fields():
    f = testfns.six_hump_camel
    a = minimize(f, f.bounds, n_evals=15, n_init=4, seed=3)
    b = minimize(f, f.bounds, n_evals=15, n_init=4, seed=3)
    np.testing.assert_array_equal(a.x_iters, b.x_iters)
    np.testing.assert_array_equal(a.func_vals, b.func_vals)
    assert a.nfev == 15 and a.x_iters.shape == (15, 2) and a.func_vals.shape == (15,)
    for key in ("x", "fun", "std", "x_best_observed", "fun_best_observed", "history", "model"):
        assert key in a
    assert a.fun_best_observed == pytest.approx(a.func_vals.min())
    bo_steps = [h for h in a.history if h["source"] == "bo"]
    assert len(bo_steps) == 11
    for h in bo_steps:
        assert h["kappa"] > 0 and np.isfinite(h["mean"]) and h["std"] >= 0 and h["ask_time"] >= 0
    assert isinstance(a.model, gaitbo.GaussianProcess)
    c = minimize(f, f.bounds, n_evals=15, n_init=4, seed=4)
    assert not np.array_equal(a.x_iters, c.x_iters)


def test_ask_tell_surface():
    opt = BayesOpt([(0, 1), (-2, 2)], n_init=3, seed=0)
    for _ in range(6):
        x = opt.ask()
        assert x.shape == (2,)
        assert 0 <= x[0] <= 1 and -2 <= x[1] <= 2
        opt.tell(x, float((x[0] - 0.5) ** 2 + x[1] ** 2))
    xr, mean, std = opt.recommend()
    assert xr.shape == (2,) and np.isfinite(mean) and std >= 0
    assert opt.X.shape == (6, 2) and opt.y.shape == (6,)
    assert isinstance(opt.model, gaitbo.GaussianProcess)
    batch = opt.ask(3)
    assert batch.shape == (3, 2)
    assert len({tuple(r) for r in batch}) == 3, "batch points must be distinct"
    assert opt.pending.shape == (3, 2)
    mean, std = opt.predict(batch)
    assert mean.shape == (3,) and np.all(std >= 0)


def test_user_prior_data_seeds_the_model():
    f = testfns.branin
    rng = np.random.default_rng(0)
    Xp = rng.uniform(f.bounds[:, 0], f.bounds[:, 1], size=(20, 2))
    yp = np.array([f(x) for x in Xp])
    opt = BayesOpt(f.bounds, n_init=0, seed=1, prior_data=(Xp, yp))
    x = opt.ask()
    assert opt.history[-1]["source"] == "bo"
    assert np.isfinite(opt.history[-1]["mean"])
    opt.tell(x, f(x))
    assert opt.n_evaluated == 1


def test_gp_ucb_kappa_schedule_and_scale():
    f = testfns.branin
    a = minimize(f, f.bounds, n_evals=8, n_init=3, seed=0)
    b = minimize(f, f.bounds, n_evals=8, n_init=3, seed=0, kappa_scale=1.0)
    ka = [h["kappa"] for h in a.history if h["source"] == "bo"]
    kb = [h["kappa"] for h in b.history if h["source"] == "bo"]
    # kappa_t = sqrt(nu * 2 log(t^(d/2+2) pi^2 / (3 delta))), t = number of observations.
    t = 3
    expected = np.sqrt(2 * np.log(t ** (2 / 2 + 2) * np.pi**2 / (3 * 0.1)))
    assert kb[0] == pytest.approx(expected, rel=1e-12)
    assert ka[0] == pytest.approx(np.sqrt(0.1) * expected, rel=1e-12)
    assert all(k2 > k1 for k1, k2 in zip(kb, kb[1:]))
    fixed = minimize(f, f.bounds, n_evals=6, n_init=3, seed=0, kappa=1.5)
    assert all(h["kappa"] == 1.5 for h in fixed.history if h["source"] == "bo")


@pytest.mark.parametrize("acquisition", ["ei", "pi"])
def test_other_acquisitions_run(acquisition):
    f = testfns.branin
    res = minimize(f, f.bounds, n_evals=20, n_init=5, seed=0, acquisition=acquisition)
    assert f(res.x) - f.f_opt < 0.5


def test_journal_resume_equals_uninterrupted_run(tmp_path):
    f = testfns.hartmann3
    full = minimize(f, f.bounds, n_evals=20, n_init=5, seed=7)
    path = tmp_path / "run.jsonl"
    minimize(f, f.bounds, n_evals=12, n_init=5, seed=7, journal=path)
    resumed = minimize(f, f.bounds, n_evals=20, n_init=5, seed=7, journal=path)
    np.testing.assert_allclose(resumed.x_iters, full.x_iters, rtol=0, atol=1e-9)
    contents = read_journal(path)
    assert len(contents.finished) == 20 and not contents.pending
    ids = [t.id for t in contents.finished]
    assert len(set(ids)) == 20


def test_resume_reoffers_pending_trial(tmp_path):
    path = tmp_path / "j.jsonl"
    opt = BayesOpt([(0, 1)], n_init=2, seed=0, journal=path)
    x0 = opt.ask()
    opt.tell(x0, 1.0)
    x1 = opt.ask()  # asked, never told: the process "dies" here
    again = BayesOpt.resume(path)
    np.testing.assert_array_equal(again.ask(), x1)
    again.tell(x1, 0.5)
    contents = read_journal(path)
    assert [t.status for t in contents.trials] == ["ok", "ok"]


_KILL_SCRIPT = textwrap.dedent(
    """
    import sys, time, numpy as np
    from gaitbo import minimize, testfns
    journal, side = sys.argv[1], sys.argv[2]
    f = testfns.hartmann3
    def slow(x):
        time.sleep(0.03)
        y = f(x)
        with open(side, "a") as fh:
            fh.write(repr(list(map(float, x))) + "\\n")
        return y
    minimize(slow, f.bounds, n_evals=int(sys.argv[3]), n_init=4, seed=11, journal=journal)
    """
)


def _run_until_killed(script, args, delay):
    proc = subprocess.Popen([sys.executable, script, *args])
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait()


def test_sigkill_mid_run_then_resume_loses_nothing(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(_KILL_SCRIPT)
    journal = tmp_path / "trials.jsonl"
    side = tmp_path / "done.txt"
    n_evals = 30
    rng = np.random.default_rng(5)
    for _ in range(3):
        _run_until_killed(
            str(script), [str(journal), str(side), str(n_evals)], rng.uniform(1.5, 3.0)
        )
        if journal.exists():
            contents = read_journal(journal)
            if len(contents.finished) >= n_evals:
                break
    # Finish the run in this process.
    f = testfns.hartmann3
    res = minimize(f, f.bounds, n_evals=n_evals, n_init=4, seed=11, journal=journal)
    contents = read_journal(journal)
    assert len(contents.finished) == n_evals and res.nfev == n_evals
    ids = [t.id for t in contents.finished]
    assert len(ids) == len(set(ids)), "a trial was recorded twice"
    # Every evaluation the killed processes finished and recorded is in the journal once;
    # at most one in flight per kill may have finished without being recorded.
    done = [tuple(json.loads(line.replace("'", '"'))) for line in side.read_text().splitlines()]
    recorded = {tuple(t.x) for t in contents.finished}
    unrecorded = [x for x in done if x not in recorded]
    assert len(unrecorded) <= 3
    xs = [tuple(t.x) for t in contents.finished]
    assert len(set(xs)) == len(xs)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"bounds": [(1, 0)]}, "bounds"),
        ({"bounds": [(0, float("nan"))]}, "bounds"),
        ({"bounds": [(0, 1)], "acquisition": "foo"}, "acquisition"),
        ({"bounds": [(0, 1)], "init": "grid"}, "init"),
        ({"bounds": [(0, 1)], "n_init": -1}, "n_init"),
        ({"bounds": [(0, 1)], "acquisition": "ucb"}, "kappa"),
        ({"bounds": [(0, 1)], "kappa_scale": 0.0}, "kappa_scale"),
        ({"bounds": [(0, 1)], "on_error": "ignore"}, "on_error"),
    ],
)
def test_bad_input_names_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        BayesOpt(**kwargs)


def test_bad_tell_and_minimize_arguments():
    opt = BayesOpt([(0, 1), (0, 1)], seed=0)
    with pytest.raises(ValueError, match="x"):
        opt.tell([0.5], 1.0)
    with pytest.raises(ValueError, match="x"):
        opt.tell([0.5, 2.0], 1.0)
    with pytest.raises(ValueError, match="n_init"):
        minimize(lambda x: 0.0, [(0, 1)], n_evals=3, n_init=5)
    with pytest.raises(ValueError, match="n_evals"):
        minimize(lambda x: 0.0, [(0, 1)], n_evals=0)


def test_fig4_plot_from_history(tmp_path):
    from gaitbo.plotting import plot_predicted_band

    f = testfns.branin
    res = minimize(f, f.bounds, n_evals=12, n_init=4, seed=0)
    mean = [h["mean"] for h in res.history]
    std = [h["std"] for h in res.history]
    path = tmp_path / "fig4.png"
    plot_predicted_band(res.func_vals, mean, std, path, reference=f.f_opt)
    assert path.stat().st_size > 10_000


def test_progress_bar_runs(capsys):
    pytest.importorskip("tqdm")
    res = minimize(
        lambda x: float(x[0] ** 2), [(-1, 1)], n_evals=5, n_init=2, seed=0, progress=True
    )
    assert res.nfev == 5
    assert "5/5" in capsys.readouterr().err


def test_auto_transform_squeezes_only_a_heavy_upper_tail():
    """The default "auto" picks the log-log tail for a controller-like objective whose worst
    values are orders of magnitude above the rest, and the log tail for a mild one; the
    model then matches an optimizer given that transform explicitly."""
    rng = np.random.default_rng(3)
    X = rng.uniform(0.0, 1.0, size=(12, 2))
    mild = np.sum((X - 0.3) ** 2, axis=1)
    heavy = mild.copy()
    heavy[:2] = [1e4, 3e5]  # two "unstable" trials

    def fitted(y, transform=None):
        kw = {} if transform is None else {"output_transform": transform}
        opt = BayesOpt([(0.0, 1.0)] * 2, n_init=0, seed=0, **kw)
        assert transform is not None or opt.output_transform == "auto"
        for x, v in zip(X, y):
            opt.tell(x, float(v))
        return opt

    for y, expect in ((heavy, "log-log-tail"), (mild, "log-tail")):
        auto, fixed = fitted(y), fitted(y, expect)
        assert auto.model.output_transform_["kind"] == expect
        Q = rng.uniform(0.0, 1.0, size=(5, 2))
        np.testing.assert_array_equal(auto.predict(Q)[0], fixed.predict(Q)[0])


def test_resume_of_a_journal_without_output_transform_uses_the_log_tail(tmp_path):
    """Journals written before "auto" became the default have no output_transform key and
    ran with the log tail: resuming keeps it."""
    path = tmp_path / "old.jsonl"
    opt = BayesOpt([(0.0, 1.0)], n_init=2, seed=1, journal=path, output_transform="log-tail")
    for _ in range(3):
        x = opt.ask()
        opt.tell(x, float((x[0] - 0.2) ** 2))
    lines = path.read_text().splitlines()
    header = json.loads(lines[0])
    del header["config"]["output_transform"]
    del header["config_version"]  # as written before the settings had a version
    path.write_text("\n".join([json.dumps(header), *lines[1:]]) + "\n")
    assert BayesOpt.resume(path).output_transform == "log-tail"


def test_deterministic_objective_recommends_its_best_observation():
    f = testfns.branin
    opt = BayesOpt(f.bounds, n_init=5, seed=2, min_noise_variance=1e-14)
    ys = []
    for _ in range(15):
        x = opt.ask()
        ys.append(float(f(x)))
        opt.tell(x, ys[-1])
    x_rec, _, _ = opt.recommend()
    assert float(f(x_rec)) == min(ys)
    assert opt.model.output_transform_["kind"] == "log-log-tail"


def _ramp_run(min_noise_variance, steps, journal=None):
    """Asks of a run on a ramp whose minimum is a corner of the box (there the noise-free
    model's acquisition minimum tends to sit on the evaluated corner)."""
    opt = BayesOpt(
        [(0.0, 1.0), (0.0, 1.0)],
        n_init=3,
        seed=5,
        journal=journal,
        min_noise_variance=min_noise_variance,
        direct_evals_per_dim=60,
    )
    return _ramp_steps(opt, steps)


def _ramp_steps(opt, steps):
    xs = []
    for _ in range(steps):
        x = opt.ask()
        xs.append(np.asarray(x, dtype=float))
        opt.tell(x, float(x[0] + 2.0 * x[1]))
    return xs


def _repeats(xs):
    X = np.array(xs)
    d = np.linalg.norm(X[:, None, :] - X[None, :, :], axis=-1)
    return int(np.sum(d[np.triu_indices(len(X), 1)] < 1e-9))


def test_deterministic_objective_never_repeats_a_point_and_resumes_exactly(tmp_path):
    # With noise allowed, re-measuring the corner is legitimate, and this scenario does it.
    assert _repeats(_ramp_run(1e-6, 25)) > 0
    xs = _ramp_run(1e-14, 25)
    assert _repeats(xs) == 0
    # The skip (and its random fallback) is a function of the data: a resumed run asks the
    # same points as the uninterrupted one.
    path = tmp_path / "ramp.jsonl"
    first = _ramp_run(1e-14, 15, journal=path)
    rest = _ramp_steps(BayesOpt.resume(path), 10)
    np.testing.assert_array_equal(np.array(first + rest), np.array(xs))


def test_fig2_panels_share_the_functions_y_range(tmp_path):
    # A band that explodes at the box's edge must not squash the function into a line: every
    # panel shows the objective's and the data's range widened by half on each side.
    from gaitbo.plotting import plot_1d_iterations

    grid = np.linspace(0.0, 1.0, 50)
    frames = [
        {"grid": grid, "mean": np.sin(6 * grid), "std": np.where(grid > 0.9, 50.0, 0.1),
         "X": [0.2, 0.5], "y": [np.sin(1.2), np.sin(3.0)], "next_x": 0.7, "iteration": k}
        for k in (1, 2)
    ]  # fmt: skip
    fig = plot_1d_iterations(frames, lambda t: np.sin(6 * t), tmp_path / "fig2.png")
    lo, hi = float(np.sin(6 * grid).min()), float(np.sin(6 * grid).max())
    for ax in fig.axes[:2]:
        np.testing.assert_allclose(ax.get_ylim(), (lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo)))
    assert (tmp_path / "fig2.png").stat().st_size > 0
