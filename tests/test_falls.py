"""Falls as information: the fall model's settings, what it changes in the search and the
recommendation, and that a run with it is journaled and resumed exactly."""

from __future__ import annotations

import json

import numpy as np
import pytest
from gaitbo import BayesOpt, minimize

BOUNDS = [(0.0, 1.0), (0.0, 1.0)]


def _value(x) -> float:
    # Best at (0.75, 0.5), inside the region that falls.
    return float((x[0] - 0.75) ** 2 + (x[1] - 0.5) ** 2)


def _falls(x) -> tuple[int, int]:
    return (3, 3) if x[0] > 0.5 else (0, 3)


def _run(opt: BayesOpt, n: int) -> list[tuple[np.ndarray, tuple[int, int]]]:
    out = []
    for _ in range(n):
        x = opt.ask()
        f = _falls(x)
        opt.tell(x, _value(x), falls=f)
        out.append((np.asarray(x, dtype=float), f))
    return out


def test_without_fall_reports_there_is_no_fall_model():
    opt = BayesOpt(BOUNDS, seed=0, n_init=3)
    for _ in range(4):
        x = opt.ask()
        opt.tell(x, _value(x))
    assert np.isnan(opt.fall_probability([[0.2, 0.2], [0.9, 0.9]])).all()
    assert "p_fall" not in opt.history[-1]


def test_the_fall_model_learns_where_the_robot_falls():
    opt = BayesOpt(BOUNDS, seed=1, n_init=6, init="sobol")
    _run(opt, 12)
    p = opt.fall_probability([[0.9, 0.5], [0.1, 0.5]])
    assert p[0] > 0.7 and p[1] < 0.3, p
    assert 0.0 <= opt.history[-1]["p_fall"] <= 1.0


def test_a_risk_bound_keeps_the_search_out_of_the_falling_region():
    # Unbounded, the search goes where the value is best, which falls; bounded at 15 % per run
    # (met by the model at the gaits that walked) it stays out once it has seen both regions.
    runs = {}
    for bound in (None, 0.15):
        opt = BayesOpt(BOUNDS, seed=2, n_init=6, init="sobol", max_fall_risk=bound)
        runs[bound] = _run(opt, 30)[10:]
    fell = {b: sum(f[0] > 0 for _, f in r) for b, r in runs.items()}
    assert fell[0.15] <= 3 < fell[None], fell


def test_the_recommendation_is_a_gait_the_model_believes_safe():
    opt = BayesOpt(BOUNDS, seed=3, n_init=6, init="sobol")
    trials = _run(opt, 20)
    x, _, _ = opt.recommend()
    assert x[0] <= 0.5, x  # the best value seen fell; the recommendation walks
    assert any(t[0] > 0.5 for t, _ in trials)
    assert opt.fall_probability(x[None])[0] <= 0.1
    plain = BayesOpt(BOUNDS, seed=3, n_init=6, init="sobol", fall_model="none")
    _run(plain, 20)
    assert plain.recommend()[0][0] > 0.5  # without the model: the best value, which falls


def test_safe_points_come_first_and_errors_name_the_setting():
    safe = [[0.2, 0.3], [0.1, 0.9]]
    opt = BayesOpt(BOUNDS, seed=4, n_init=2, safe_points=safe)
    first = [np.asarray(opt.ask()) for _ in range(2)]
    assert np.allclose(first, safe)
    assert opt.history[0]["source"] == "init"
    for kw, name in [
        ({"max_fall_risk": 1.5}, "max_fall_risk"),
        ({"fall_prior_risk": 0.0}, "fall_prior_risk"),
        ({"recommend_fall_risk": 0.0}, "recommend_fall_risk"),
        ({"fall_model": "svm"}, "fall_model"),
        ({"fall_weight": True}, "fall_weight"),  # gp-ucb has no product with P(no fall)
        ({"safe_points": [[0.5]]}, "safe_points"),
        ({"safe_points": [[0.5, 2.0]]}, "safe_points"),
    ]:
        with pytest.raises(ValueError, match=name):
            BayesOpt(BOUNDS, seed=0, **kw)


def test_a_run_with_the_fall_model_resumes_exactly(tmp_path):
    path = tmp_path / "run.jsonl"
    kw = dict(seed=5, n_init=4, acquisition="ei", max_fall_risk=0.2)
    ref = BayesOpt(BOUNDS, **kw)
    want = [x for x, _ in _run(ref, 14)]
    opt = BayesOpt(BOUNDS, journal=path, **kw)
    _run(opt, 8)
    opt.close()
    again = BayesOpt.resume(path)
    got = [x for x, _ in _run(again, 6)]
    assert np.array_equal(np.array(got), np.array(want[8:]))
    tells = [json.loads(s) for s in path.read_text().splitlines() if '"tell"' in s]
    assert [t["falls"] for t in tells[:3]] == [list(_falls(x)) for x in want[:3]]


def test_journals_from_before_the_fall_model_resume_without_it(tmp_path):
    path = tmp_path / "old.jsonl"
    opt = BayesOpt(BOUNDS, seed=6, n_init=3, journal=path)
    _run(opt, 5)
    opt.close()
    lines = path.read_text().splitlines()
    head = json.loads(lines[0])
    for k in ("fall_model", "fall_weight", "max_fall_risk", "fall_prior_risk"):
        head["config"].pop(k)
    for k in ("recommend_fall_risk", "safe_points"):
        head["config"].pop(k)
    path.write_text("\n".join([json.dumps(head), *lines[1:]]) + "\n")
    old = BayesOpt.resume(path)
    assert old.config.fall_model == "none"
    assert np.isnan(old.fall_probability([[0.9, 0.5]])).all()


def test_minimize_objectives_report_falls_in_their_info():
    def fun(x):
        return _value(x), {"falls": _falls(x)}

    res = minimize(fun, BOUNDS, n_evals=14, seed=7, n_init=6, init="sobol")
    assert res.success
    p = res.optimizer.fall_probability([[0.9, 0.5], [0.1, 0.5]])
    assert p[0] > 0.5 > p[1], p
    assert res.x[0] <= 0.5  # the recommendation walks
