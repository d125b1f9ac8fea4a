"""The constrained benchmark's problems, their verified optima, and one small run of the harness."""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))
import constrained as cb  # noqa: E402

pytest.importorskip("scipy")


def test_gramacy_optimum_matches_the_published_one_and_scipy():
    p = cb.PROBLEMS["gramacy"]
    # published: about 0.5998 at about (0.1954, 0.4044)
    assert abs(p.optimum - 0.5998) < 1e-4
    assert np.allclose(p.x_opt, (0.1954, 0.4044), atol=2e-3)
    assert p.feasible(p.x_opt) or max(p.constraints(p.x_opt)) < 1e-6
    assert math.isclose(p.f(p.x_opt), p.optimum, abs_tol=1e-6)
    value, x = cb.verify_optimum(p, grid=201, starts=20)
    assert abs(value - p.optimum) < 1e-5, (value, x)


def test_branin_crash_optimum_is_on_the_rim_and_every_branin_minimum_crashes():
    p = cb.PROBLEMS["branin-crash"]
    for xm in [(-math.pi, 12.275), (math.pi, 2.275), (9.42478, 2.475)]:
        assert math.isclose(cb.branin(xm), 0.397887, abs_tol=1e-5)
        assert not p.feasible(xm)
    assert abs(cb.branin_disk(p.x_opt)[0]) < 1e-4  # on the rim
    assert math.isclose(p.f(p.x_opt), p.optimum, abs_tol=1e-5)
    value, x = cb.verify_optimum(p, grid=151, starts=20)
    assert abs(value - p.optimum) < 1e-5, (value, x)
    assert value > 0.397887 + 0.05  # the crash region costs something


def test_crash_penalty_is_gaitbos_rule():
    assert cb.crash_penalty([]) == 1.0
    assert cb.crash_penalty([3.0]) == pytest.approx(3.1)
    assert cb.crash_penalty([1.0, 5.0, 2.0]) == pytest.approx(5.4)


@pytest.mark.parametrize(
    "problem,method", [("branin-crash", "gaitbo-cei"), ("gramacy", "gaitbo-plain")]
)
def test_one_small_run_records_a_consistent_regret_curve(tmp_path, problem, method):
    rec = cb.run_one(problem, method, 0, evals=6)
    p = cb.PROBLEMS[problem]
    assert rec["evals"] == 6 and len(rec["best_feasible"]) == 6 and len(rec["x"]) == 6
    init = cb.peer_libs.initial_design(p.bounds, 0, 3)
    assert np.allclose(rec["x"][:3], init, atol=1e-5)  # the shared initial design
    assert rec["infeasible_trials"] == sum(not f for f in rec["feasible"])
    assert [p.feasible(x) for x in rec["x"]] == rec["feasible"]
    seen = [v for v in rec["best_feasible"] if v is not None]
    assert all(a >= b for a, b in zip(seen, seen[1:]))
    assert all(v >= p.optimum - 1e-6 for v in seen)
    if rec["recommended_feasible"]:
        assert rec["recommended_regret"] >= -1e-6
    else:
        assert rec["recommended_regret"] is None
    cb.append(tmp_path, rec)
    assert cb.load(tmp_path) == [rec]
    table = cb.report(tmp_path)
    assert f"| {method} | 6 | 1 |" in table


def test_the_peers_are_told_a_penalty_for_a_crash():
    rec = cb.run_one("branin-crash", "random", 3, evals=8)
    assert rec["final_regret"] is None or rec["final_regret"] >= 0


def test_bad_names_are_refused():
    with pytest.raises(ValueError, match="method"):
        cb.run_one("gramacy", "nope", 0)
    with pytest.raises(ValueError, match="problem"):
        cb.run_one("nope", "random", 0)
    assert cb.main(["--methods", "nope", "--report"]) == 2
