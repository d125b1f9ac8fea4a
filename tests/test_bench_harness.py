"""The benchmark harnesses on tiny cases: ``benchmarks/peer_libs.py`` (one ask/tell interface
over gaitbo and its peers), ``benchmarks/fox_falls.py`` (falls while searching Fox, and the
recommended gait's 2-minute check) and ``benchmarks/bbob.py`` (the COCO/BBOB suite).

Each harness must write its records, skip what is already done when run again (no duplicate
rows) and report from the records. Only gaitbo and random search are in the test extra; the
peers (and ``coco-experiment`` for BBOB) are in the bench extra, and their tests are skipped
when it is not installed.
"""

import importlib.util
import json
import math
import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH = os.path.join(ROOT, "benchmarks")


def _load(name):
    if BENCH not in sys.path:
        sys.path.insert(0, BENCH)
    spec = importlib.util.spec_from_file_location(name, os.path.join(BENCH, f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


peer_libs = _load("peer_libs")
fox_falls = _load("fox_falls")
bbob = _load("bbob")

BOUNDS = np.array([[-2.0, 2.0], [-1.0, 3.0]])


def _quad(x):
    return float((x[0] - 0.5) ** 2 + (x[1] - 1.0) ** 2)


def _drive(ad, n, feasible=None):
    for _ in range(n):
        x = ad.ask()
        assert np.all(x >= BOUNDS[:, 0]) and np.all(x <= BOUNDS[:, 1])
        ad.tell(x, _quad(x), feasible=None if feasible is None else feasible(x))
    return ad.recommend()


@pytest.mark.parametrize("lib", ["random", "gaitbo", "gaitbo-det"])
def test_test_extra_adapters_start_from_the_shared_design_and_recommend_a_told_point(lib):
    ad = peer_libs.make(lib, BOUNDS, seed=3, n_init=3)
    x_rec = _drive(ad, 8)
    X = np.array(ad.X)
    np.testing.assert_array_equal(X[:3], peer_libs.initial_design(BOUNDS, 3, 3))
    assert len(ad.y) == 8 and ad.feasible == [True] * 8
    # both recommend an evaluated point; random search the best one seen
    assert np.min(np.max(np.abs(X - x_rec), axis=1)) < 1e-9
    if lib == "random":
        np.testing.assert_array_equal(x_rec, X[int(np.argmin(ad.y))])
    # the proposals after the initial design differ between seeds
    other = peer_libs.make(lib, BOUNDS, seed=4, n_init=3)
    _drive(other, 4)
    assert not np.allclose(np.array(other.X)[3], X[3])


def test_random_search_with_constraints_recommends_the_best_feasible_point():
    ad = peer_libs.make("random", BOUNDS, seed=0, n_init=2, constraints=True)
    x_rec = _drive(ad, 30, feasible=lambda x: x[0] < 0.0)
    assert x_rec[0] < 0.0
    ok = [i for i in range(30) if ad.feasible[i]]
    assert ad.y[min(ok, key=lambda i: ad.y[i])] == _quad(x_rec)
    assert min(ad.y) < _quad(x_rec)  # a better, infeasible point was seen


def test_gaitbo_told_falls_records_them():
    ad = peer_libs.make("gaitbo", BOUNDS, seed=0, n_init=2, constraints=True)
    for k in range(4):
        x = ad.ask()
        ad.tell(x, _quad(x), falls=(k % 2, 3))
    assert ad.feasible == [True, False, True, False]
    assert [t["falls"] for t in ad._opt.trials()] == [(0, 3), (1, 3), (0, 3), (1, 3)]
    assert ad.recommend().shape == (2,)


def test_adapter_misuse_is_refused_with_the_argument_named():
    with pytest.raises(ValueError, match="lib: unknown library 'nope'"):
        peer_libs.make("nope", BOUNDS, 0, 2)
    with pytest.raises(ValueError, match="constraints: library 'egobox'"):
        peer_libs.make("egobox", BOUNDS, 0, 2, constraints=True)
    with pytest.raises(ValueError, match="bounds"):
        peer_libs.make("random", [[1.0, 0.0]], 0, 2)
    with pytest.raises(ValueError, match="n_init"):
        peer_libs.make("random", BOUNDS, 0, 0)
    ad = peer_libs.make("random", BOUNDS, 0, 2, constraints=True)
    with pytest.raises(ValueError, match="tell: nothing was asked"):
        ad.tell([0.0, 0.0], 1.0, feasible=True)
    with pytest.raises(ValueError, match="recommend: nothing was told"):
        ad.recommend()
    x = ad.ask()
    with pytest.raises(ValueError, match="ask: the point asked before"):
        ad.ask()
    with pytest.raises(ValueError, match="is not the point asked"):
        ad.tell(x + 0.1, 1.0, feasible=True)
    with pytest.raises(ValueError, match="feasible or falls must be given"):
        ad.tell(x, 1.0)
    with pytest.raises(ValueError, match="falls needs 0 <= k <= m"):
        ad.tell(x, 1.0, falls=(4, 3))
    with pytest.raises(ValueError, match="falls must be"):
        ad.tell(x, 1.0, falls=3)
    with pytest.raises(ValueError, match="contradicts"):
        ad.tell(x, 1.0, feasible=True, falls=(1, 3))
    with pytest.raises(ValueError, match="y must be finite"):
        ad.tell(x, math.nan, feasible=True)
    ad.tell(x, 1.0, feasible=False)
    assert ad.feasible == [False]


def test_a_missing_peer_names_its_package_and_the_bench_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "egobox", None)  # makes `import egobox` fail
    with pytest.raises(peer_libs.MissingPeer, match=r"'egobox'.*gaitbo\[bench\]"):
        peer_libs.make("egobox", BOUNDS, 0, 2)


def _make_or_skip(lib, **kw):
    try:
        return peer_libs.make(lib, BOUNDS, seed=1, n_init=2, **kw)
    except peer_libs.MissingPeer as exc:
        pytest.skip(f"{lib} is in the bench extra, not installed here: {exc}")


@pytest.mark.parametrize("lib", [p for p in peer_libs.LIBRARIES if peer_libs.PACKAGES[p]])
def test_bench_extra_peers_follow_the_protocol(lib):
    ad = _make_or_skip(lib)
    x_rec = _drive(ad, 4)
    np.testing.assert_array_equal(np.array(ad.X)[:2], peer_libs.initial_design(BOUNDS, 1, 2))
    assert x_rec.shape == (2,)
    if lib in peer_libs.CONSTRAINED:
        ad = _make_or_skip(lib, constraints=True)
        x_rec = _drive(ad, 4, feasible=lambda x: x[0] < 0.0)
        assert x_rec.shape == (2,)


# ----------------------------------------------------------------------------- Fox falls
TINY_FOX = ["--evals", "5", "--n-init", "3", "--check-duration", "2", "--check-seeds", "1"]


def test_fox_falls_writes_resumes_and_reports(tmp_path, capsys):
    out = str(tmp_path / "fox")
    args = ["--out", out, "--methods", "paper,random", "--seeds", "0", *TINY_FOX]
    assert fox_falls.main(args) == 0
    assert "2 runs to do" in capsys.readouterr().out
    recs = fox_falls.load(out)
    assert sorted(r["method"] for r in recs) == ["paper", "random"]
    for r in recs:
        assert r["seed"] == 0 and len(r["speeds"]) == 5 and len(r["falls"]) == 5
        assert r["fall_share"] == np.mean([f > 0 for f in r["falls"]])
        assert r["walks_2min"] == (r["check_falls"] == 0 and min(r["check_speeds"]) >= 0.1)
        assert len(r["check_speeds"]) == 1 and len(r["recommended_x"]) == 8
        first = r["first_walking_trial"]
        assert first is None or (1 <= first <= 5 and r["falls"][first - 1] == 0)
    # the same trial k sees the same noise in every method: the initial random gaits differ,
    # but a re-run reproduces a record exactly (apart from timing and provenance)
    again = fox_falls.run_one("random", 0, evals=5, n_init=3, check_duration=2, check_seeds=1)
    old = next(r for r in recs if r["method"] == "random")
    for k in ("speeds", "falls", "recommended_x", "check_speeds", "first_walking_trial"):
        assert again[k] == old[k]

    # a second call, and one with an extra seed, run only what is missing
    assert fox_falls.main(args) == 0
    assert "0 runs to do (2 already done)" in capsys.readouterr().out
    args1 = ["--out", out, "--methods", "random", "--seeds", "0-1", *TINY_FOX]
    assert fox_falls.main(args1) == 0
    assert "1 runs to do (1 already done)" in capsys.readouterr().out
    lines = (tmp_path / "fox" / "random.jsonl").read_text().splitlines()
    assert [json.loads(s)["seed"] for s in lines] == [0, 1]

    assert fox_falls.main(["--out", out, "--report"]) == 0
    table = capsys.readouterr().out
    rows = [s for s in table.splitlines() if s.startswith("| paper") or s.startswith("| random")]
    assert len(rows) == 2
    assert "| random (1 x 2 s) | 5 | 2 |" in table
    assert rows[1].count(" of 2 |") == 2 and rows[0].count(" of 1 |") == 2


def test_a_check_that_stands_still_does_not_walk():
    assert fox_falls.walks_check([0.4, 0.5], 0)
    assert not fox_falls.walks_check([0.4, 0.5], 1)
    assert not fox_falls.walks_check([0.4, -0.004], 0)  # no fall, but it did not move


def test_fox_falls_keeps_a_record_after_a_torn_line(tmp_path):
    out = tmp_path / "fox"
    out.mkdir()
    (out / "random.jsonl").write_text('{"method": "random", "se')  # killed mid-write
    rec = fox_falls.run_one("random", 2, evals=3, n_init=3, check_duration=1, check_seeds=1)
    fox_falls.append(out, rec)
    assert [r["seed"] for r in fox_falls.load(out)] == [2]


def test_fox_falls_refuses_unknown_methods_and_seeds(capsys):
    assert fox_falls.main(["--methods", "paper,nope"]) == 2
    assert "method: unknown 'nope'" in capsys.readouterr().err
    assert fox_falls.main(["--seeds", "a-b"]) == 2
    assert "seeds: expected" in capsys.readouterr().err


def test_an_unknown_fox_strategy_is_refused_by_name():
    with pytest.raises(ValueError, match="strategy: unknown value 'nope'"):
        fox_falls.run_one("fox-nope", 0, evals=3, n_init=3)


# ----------------------------------------------------------------------------- BBOB
def _cocoex():
    return pytest.importorskip(
        "cocoex", reason="coco-experiment is in the bench extra, not installed here"
    )


def test_bbob_optimum_is_the_lowest_value():
    _cocoex()
    for f, d in ((1, 2), (8, 5), (21, 2)):
        p = bbob._problem(f, d, 2)
        x_opt, f_opt = bbob.optimum(p)
        U = np.random.default_rng(0).uniform(-5, 5, size=(500, d))
        assert min(p(u) for u in U) > f_opt
        assert p(np.clip(x_opt + 1e-3, -5, 5)) > f_opt


def test_bbob_writes_resumes_and_reports(tmp_path, capsys):
    _cocoex()
    out = str(tmp_path / "bbob")
    base = ["--out", out, "--methods", "gaitbo,random", "--functions", "1,8", "--dims", "2"]
    base += ["--instances", "1", "--budget-per-dim", "4", "--init-per-dim", "2"]
    assert bbob.main(base) == 0
    assert "4 runs to do (0 already done)" in capsys.readouterr().out
    recs = bbob.load(out)
    assert len(recs) == 4
    for r in recs:
        assert r["budget"] == 8 and r["n_init"] == 4 and r["variant"] == "noiseless"
        p = bbob._problem(r["function"], 2, 1)
        assert r["regret"] == pytest.approx(p(np.array(r["x_rec"])) - r["f_opt"])
        assert r["regret"] >= r["regret_best_seen"] >= 0
    assert bbob.main([*base, "--instances", "1-2"]) == 0
    assert "4 runs to do (4 already done)" in capsys.readouterr().out
    assert len(bbob.load(out)) == 8

    assert bbob.main([*base, "--noise", "0.05", "--functions", "1"]) == 0
    noisy = [r for r in bbob.load(out) if r["variant"] == "noisy0.05"]
    assert len(noisy) == 2 and all(r["sigma"] > 0 for r in noisy)
    assert os.path.exists(os.path.join(out, "noisy0.05-gaitbo.jsonl"))
    capsys.readouterr()

    assert bbob.main(["--out", out, "--report"]) == 0
    text = (tmp_path / "bbob" / "report.md").read_text()
    assert "## noiseless, d = 2" in text and "## noisy0.05, d = 2" in text
    assert "| f8 | Rosenbrock |" in text
    assert "gaitbo's median lower than: random" in text
    assert (tmp_path / "bbob" / "profile.png").stat().st_size > 10_000


def test_bbob_rows_leave_out_a_method_that_has_not_run_every_instance():
    def rec(m, i, regret):
        return {
            "method": m,
            "variant": "noiseless",
            "dim": 2,
            "function": 1,
            "instance": i,
            "regret": regret,
        }

    recs = [rec("gaitbo", 1, 1.0), rec("gaitbo", 2, 3.0), rec("gaitbo", 3, 2.0)]
    recs += [rec("random", 1, 0.5), rec("random", 2, 0.0)]
    assert bbob._medians(recs) == {("noiseless", 2, 1): {"gaitbo": 2.0}}
    recs.append(rec("random", 3, 4.0))
    assert bbob._medians(recs) == {("noiseless", 2, 1): {"gaitbo": 2.0, "random": 0.5}}


def test_bbob_refuses_bad_arguments(capsys):
    _cocoex()
    assert bbob.main(["--methods", "nope"]) == 2
    assert "methods: unknown 'nope'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="function: expected 1-24"):
        bbob.run_one("random", 25, 2, 1)
    with pytest.raises(ValueError, match="noise"):
        bbob.run_one("random", 1, 2, 1, noise=-1.0)
