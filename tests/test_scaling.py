"""The refit schedule knobs (``refit_growth``, ``warm_refit_max_iter``) and the scaling study's
functions.

Timings are not tested here (they belong to criterion and ``benchmarks/scaling.py``); these
tests check validation, the exact-resume contract under the thinned schedule, the
backward-compatible resume of journals written before the knobs existed, and the log-log fit.
"""

import importlib.util
import json
import math
import os

import numpy as np
import pytest
from gaitbo import BayesOpt, minimize

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _quad(x):
    return float(np.sum((np.asarray(x) - 0.3) ** 2))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"refit_growth": -0.1}, "refit_growth"),
        ({"refit_growth": math.nan}, "refit_growth"),
        ({"refit_growth": math.inf}, "refit_growth"),
        ({"refit_growth": "0.1"}, "refit_growth"),
        ({"refit_growth": True}, "refit_growth"),
        ({"warm_refit_max_iter": -1}, "warm_refit_max_iter"),
        ({"warm_refit_max_iter": 2.5}, "warm_refit_max_iter"),
        ({"warm_refit_max_iter": True}, "warm_refit_max_iter"),
    ],
)
def test_bad_schedule_knobs_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        BayesOpt([(0.0, 1.0)] * 2, seed=0, **kwargs)
    with pytest.raises(ValueError, match=name):
        minimize(_quad, [(0.0, 1.0)] * 2, n_evals=3, seed=0, **kwargs)


def test_schedule_is_recorded_and_resume_is_exact(tmp_path):
    path = tmp_path / "j.jsonl"
    kw = {"n_init": 3, "seed": 5, "refit_growth": 0.25, "warm_refit_max_iter": 3}
    full = minimize(_quad, [(0.0, 1.0)] * 2, n_evals=26, direct_evals_per_dim=40, **kw)
    minimize(_quad, [(0.0, 1.0)] * 2, n_evals=15, direct_evals_per_dim=40, journal=path, **kw)
    header = json.loads(path.read_text().splitlines()[0])
    assert header["config"]["refit_growth"] == 0.25
    assert header["config"]["warm_refit_max_iter"] == 3
    res = minimize(_quad, [(0.0, 1.0)] * 2, n_evals=26, journal=path)
    np.testing.assert_array_equal(res.x_iters, full.x_iters)


def test_journal_without_the_knobs_resumes_the_old_schedule(tmp_path):
    path = tmp_path / "old.jsonl"
    opt = BayesOpt([(0.0, 1.0)] * 2, n_init=2, seed=1, journal=path)
    for _ in range(3):
        x = opt.ask()
        opt.tell(x, _quad(x))
    lines = path.read_text().splitlines()
    header = json.loads(lines[0])
    del header["config"]["refit_growth"], header["config"]["warm_refit_max_iter"]
    path.write_text("\n".join([json.dumps(header), *lines[1:]]) + "\n")
    again = BayesOpt.resume(path)
    assert again.refit_growth == 0.0 and again.warm_refit_max_iter == 0
    fresh = BayesOpt([(0.0, 1.0)], seed=0)
    assert fresh.refit_growth == 0.0 and fresh.warm_refit_max_iter == 0  # the defaults


def test_loglog_slope_recovers_a_power_law():
    spec = importlib.util.spec_from_file_location(
        "scaling", os.path.join(ROOT, "benchmarks", "scaling.py")
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ns = [50, 100, 200, 500, 1000, 2000]
    ts = [3e-7 * n**2.5 for n in ns]
    assert mod.loglog_slope(ns, ts) == pytest.approx(2.5, abs=1e-9)
    # Only sizes >= n_min count: a flat start does not bend the fitted asymptote.
    ts2 = [1.0 if n < 200 else 1e-6 * n**2 for n in ns]
    assert mod.loglog_slope(ns, ts2, 200) == pytest.approx(2.0, abs=1e-9)
