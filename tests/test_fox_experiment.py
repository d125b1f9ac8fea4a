"""`gaitbo fox` (gaitbo.experiments.fox) end to end in --quick mode."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from gaitbo import fox
from gaitbo.experiments import fox as exp
from gaitbo.journal import read_journal


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fox") / "run"
    assert exp.main(["--quick", "--out", str(out)]) == 0
    return out


def test_quick_run_writes_every_file(quick_run):
    for name in ("journal.jsonl", "summary.json", "fig8_speed.png", "best_gait_run.png"):
        assert (quick_run / name).stat().st_size > 0, name
    from PIL import Image

    # --quick animates at most the first second of the recommended gait (less if it falls
    # sooner), in real time at 15 frames per second: each frame lasts 1/15 s to the GIF's
    # 10-ms resolution.
    with Image.open(quick_run / "best_gait.gif") as gif:
        assert gif.format == "GIF" and 1 <= gif.n_frames <= 15 + 1
        for i in range(gif.n_frames):
            gif.seek(i)
            assert gif.info["duration"] in (60, 70), i
    assert (quick_run / "fig8_speed.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_paper_strategy_starts_from_random_gaits_and_hides_the_falls(tmp_path):
    out = tmp_path / "paper"
    assert exp.main(["--quick", "--strategy", "paper", "--evals", "4", "--out", str(out)]) == 0
    trials = read_journal(out / "journal.jsonl").in_tell_order
    assert [t.source for t in trials] == ["init"] * 3 + ["bo"]
    assert all(t.falls is None for t in trials)  # the paper's optimizer sees eq. 13 alone
    assert json.loads((out / "summary.json").read_text())["settings"]["strategy"] == "paper"


def test_quick_summary_matches_the_simulator(quick_run):
    s = json.loads((quick_run / "summary.json").read_text())
    assert s["evaluations"] == 8 and len(s["speeds"]) == 8
    contents = read_journal(quick_run / "journal.jsonl")
    trials = contents.in_tell_order
    assert len(trials) == 8
    # The default strategy, the safe start: the hand-tuned gait first, then the search.
    assert s["settings"]["strategy"] == exp.DEFAULT_STRATEGY == "safe"
    assert [t.source for t in trials[:2]] == ["init", "bo"]
    assert np.array_equal(trials[0].x, fox.HAND_TUNED)
    assert all(t.falls == (r, 3) for t, r in zip(trials, s["falls"]))
    # Each journaled speed is eq. 13 recomputed independently through gaitbo.fox.
    for k in (0, 7):
        t = trials[k]
        v = -fox.objective(t.x, n_runs=3, seed=exp.eval_seed(0, k))
        assert v == pytest.approx(s["speeds"][k], abs=1e-12)
        assert t.y == pytest.approx(-v, abs=1e-12)
    rec = s["recommended"]
    x = np.asarray(rec["x"])
    assert np.all(x >= fox.BOUNDS[:, 0]) and np.all(x <= fox.BOUNDS[:, 1])
    assert np.allclose(x, trials[rec["evaluation"] - 1].x)  # an evaluated gait
    check = rec["check"]
    assert len(check["speeds"]) == 2 and 0 <= check["falls"] <= 2
    assert s["best_observed"]["speed"] == pytest.approx(max(s["speeds"]))
    assert s["wall_time_s"]["total"] > 0


def test_existing_journal_needs_resume(quick_run):
    assert exp.main(["--quick", "--out", str(quick_run)]) == 2


def test_resume_continues_like_an_uninterrupted_run(tmp_path):
    # The loop behind `gaitbo fox --resume` (run_bo on an existing journal), without the
    # figures and checks of the command; docs/fox.md runs the command itself with --resume.
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    exp.run_bo(evals=5, seed=0, journal=a)
    exp.run_bo(evals=8, seed=0, journal=a)
    exp.run_bo(evals=8, seed=0, journal=b)
    ta = read_journal(a).in_tell_order
    tb = read_journal(b).in_tell_order
    assert len(ta) == len(tb) == 8
    for u, v in zip(ta, tb):
        assert np.allclose(u.x, v.x, rtol=0, atol=1e-9)
        assert u.y == v.y


def test_run_bo_refuses_an_unknown_strategy_or_setting():
    with pytest.raises(ValueError, match=r"strategy: .*'walk-safely'"):
        exp.run_bo(evals=1, seed=0, strategy="walk-safely")
    with pytest.raises(ValueError, match=r"settings: .*'kapa'"):
        exp.run_bo(evals=1, seed=0, settings={"kapa": 1.0})


def test_run_bo_settings_win_over_its_own_and_must_match_on_resume(tmp_path):
    j = tmp_path / "j.jsonl"
    opt, _ = exp.run_bo(evals=1, seed=0, journal=j, settings={"kappa_scale": 0.5})
    assert opt.kappa_scale == 0.5 and exp.run_bo(evals=1, seed=0)[0].kappa_scale == exp.KAPPA_SCALE
    opt.close()
    with pytest.raises(ValueError, match="kappa_scale"):
        exp.run_bo(evals=2, seed=0, journal=j, settings={"kappa_scale": 0.7})


def test_report_falls_tells_the_falls_and_changes_nothing_else(tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    lines: list[str] = []
    exp.run_bo(evals=2, seed=0, journal=a, progress=lines.append)
    exp.run_bo(evals=2, seed=0, journal=b, report_falls=True)
    ta, tb = read_journal(a).in_tell_order, read_journal(b).in_tell_order
    assert [t.falls for t in ta] == [None, None]
    assert [t.falls for t in tb] == [(t.info["falls"], 3) for t in ta]
    assert [(t.x, t.y, t.info["runs"]) for t in ta] == [(t.x, t.y, t.info["runs"]) for t in tb]
    pattern = (
        r"eval   [12]/2 \[ init\]  speed +-?\d\.\d{3} m/s  best +-?\d\.\d{3} m/s  "
        r"(walked|fell [123]/3)  \(\d+\.\d\d s\)"
    )
    assert len(lines) == 2 and all(re.fullmatch(pattern, line) for line in lines), lines


def test_a_gait_without_a_valid_criterion_is_a_failed_trial_with_its_record(tmp_path):
    # Seed 0's first random gait falls: no energy, a failed trial that keeps its details.
    j = tmp_path / "j.jsonl"
    _, recs = exp.run_bo(evals=1, seed=0, criterion="energy", journal=j)
    (t,) = read_journal(j).in_tell_order
    assert recs[0]["status"] == t.status == "failed" and t.reason == "energy: gait fell"
    assert t.info["falls"] > 0 and len(t.info["runs"]) == 3


def test_a_simulator_error_stops_the_run_and_leaves_the_trial_pending(tmp_path):
    j = tmp_path / "j.jsonl"
    with pytest.raises(ValueError, match="no_such"):
        exp.run_bo(evals=3, seed=0, journal=j, options={"no_such": 1})
    c = read_journal(j)
    assert [t.status for t in c.trials] == ["pending"] and not c.in_tell_order


def test_criterion_refit_uses_no_new_simulation(tmp_path, monkeypatch):
    out = tmp_path / "crit"
    out.mkdir()
    # A journal with a walking gait (HAND_TUNED) among falling random ones.
    exp.run_bo(
        evals=5, seed=3, n_init=0, initial_points=[fox.HAND_TUNED], journal=out / "journal.jsonl"
    )
    recs = exp.journal_records(out / "journal.jsonl")
    walking = [
        i for i, r in enumerate(recs) if r["falls"] == 0 and r["mean_velocity"] >= exp.WALK_SPEED
    ]
    assert 0 in walking

    def no_sim(*a, **k):
        raise AssertionError("a criterion re-fit must not simulate")

    monkeypatch.setattr(fox, "simulate_batch", no_sim)
    monkeypatch.setattr(fox, "simulate", no_sim)
    assert exp.main(["--criterion", "energy", "--out", str(out)]) == 0
    res = json.loads((out / "criterion_energy.json").read_text())
    assert res["trials"] == 5 and res["valid_trials"] == len(walking)
    i = res["recommended_evaluation"] - 1
    assert i in walking  # a gait that fell is never recommended for energy
    assert np.allclose(res["recommended_x"], recs[i]["x"])
    assert res["observed"]["energy"] == pytest.approx(recs[i]["energy"])
    if len(walking) == 1:
        assert res["posterior_mean"] == pytest.approx(recs[i]["energy"], rel=0.2)


def test_criterion_value():
    d = {"objective": -0.4, "falls": 1, "energy": 20.0, "cost_of_transport": 5.0}
    d["mean_velocity"] = 0.05
    assert exp.criterion_value(d, "speed") == -0.4
    assert exp.criterion_value(d, "energy") is None
    d["falls"] = 0
    assert exp.criterion_value(d, "energy") is None  # did not fall, but did not walk either
    d["mean_velocity"] = 0.3
    assert exp.criterion_value(d, "energy") == 20.0
    assert exp.criterion_value(dict(d, cost_of_transport=float("inf")), "cost_of_transport") is None
    with pytest.raises(ValueError, match="criterion"):
        exp.criterion_value(d, "beauty")


def test_grid_design_is_the_2_level_grid():
    g = exp.grid_design()
    assert g.shape == (256, 8)
    assert len({tuple(r) for r in g}) == 256
    lo, hi = fox.BOUNDS[:, 0], fox.BOUNDS[:, 1]
    for j in range(8):
        assert np.allclose(
            np.unique(g[:, j]), [lo[j] + 0.25 * (hi[j] - lo[j]), lo[j] + 0.75 * (hi[j] - lo[j])]
        )


def test_evaluate_many_equals_one_by_one():
    rng = np.random.default_rng(0)
    X = fox.BOUNDS[:, 0] + rng.random((3, 8)) * (fox.BOUNDS[:, 1] - fox.BOUNDS[:, 0])
    X[1] = fox.HAND_TUNED
    many = exp.evaluate_many(X, seed=4, first_k=2, chunk=2)
    for j in range(3):
        one = exp.evaluate(X[j], 4, 2 + j)
        assert many[j]["objective"] == one["objective"]
        assert many[j]["falls"] == one["falls"]


def test_fox_plots_create_parent_directories(tmp_path):
    run = fox.simulate(fox.HAND_TUNED, duration=0.5, seed=0, record=True)
    fox.plot_run(run, tmp_path / "a" / "run.png")
    fox.save_frame(run, 3, tmp_path / "b" / "frame.png")
    fox.animate(run, tmp_path / "c" / "walk.gif", max_frames=3)
    for p in ("a/run.png", "b/frame.png", "c/walk.gif"):
        assert (tmp_path / p).stat().st_size > 0


def test_quick_baselines_table(tmp_path):
    out = tmp_path / "base"
    args = ["--quick", "--no-animation", "--check-duration", "2", "--check-seeds", "1"]
    assert exp.main(args + ["--baseline", "random", "--out", str(out)]) == 0
    rows = json.loads((out / "baselines.json").read_text())
    assert [r["method"] for r in rows][1:] == ["random"]
    assert rows[1]["evaluations"] == 8
    s = json.loads((out / "summary.json").read_text())
    b = s["baselines"][0]
    assert b["best_observed_speed"] == pytest.approx(max(b["speeds"]))
    # The chosen random gait re-evaluated on its own evaluation seed gives the same number.
    k = int(np.argmax(b["speeds"]))
    assert -fox.objective(b["best_x"], seed=exp.eval_seed(0, k)) == pytest.approx(
        b["best_observed_speed"], abs=1e-12
    )
    assert "| random | 8 |" in (out / "baselines.md").read_text()


def test_add_parser_registers_the_fox_command(tmp_path):
    import argparse

    parser = argparse.ArgumentParser(prog="gaitbo")
    exp.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["fox", "--out", str(tmp_path), "--criterion", "energy"])
    assert args.func is exp.run
    assert (args.evals, args.seed, args.n_init, args.acquisition) == (100, 0, 3, "gp-ucb")
    assert (args.check_duration, args.check_seeds, args.baseline) == (120.0, 5, "none")
    # energy without a journal to re-fit is refused, naming the flag
    with pytest.raises(ValueError, match="--criterion energy"):
        args.func(args)


def test_variants_benchmark_runs_and_replays_gaitbo_fox(tmp_path):
    # benchmarks/fox_variants.py's "fox" variant is gaitbo fox's BO: the same gaits as
    # run_bo for the same seed, so the study's numbers describe the shipped setting.
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "fox_variants.py"
    out = tmp_path / "fv"
    cmd = [sys.executable, str(script), "--variants", "fox,engine", "--seeds", "1"]
    cmd += ["--evals", "6", "--assess-runs", "2", "--workers", "1", "--out", str(out)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert sorted(r["name"] for r in rows) == ["engine", "fox"]
    table = (out / "fox_variants.md").read_text()
    assert "| fox | 1 |" in table and "| engine | 1 |" in table
    _, recs = exp.run_bo(evals=6, seed=0)
    fox_row = next(r for r in rows if r["name"] == "fox")
    assert fox_row["best_obs"] == max(r["speed"] for r in recs)


def test_gaitbo_fox_keeps_the_prior_its_docs_were_measured_with(tmp_path):
    # docs/fox.md states the length-scale prior its numbers were measured with; the run uses
    # that prior rather than the engine's noisy-mode default, journals it, and a resume keeps it.
    import re
    from pathlib import Path

    from gaitbo import BayesOpt
    from gaitbo.experiments.fox import LENGTHSCALE_PRIOR, run_bo

    doc = (Path(__file__).resolve().parents[1] / "docs" / "fox.md").read_text(encoding="utf-8")
    m = re.search(r"wide length-scale prior `N\(log ([\d.]+), ([\d.]+)\)`", doc)
    assert m, "docs/fox.md no longer states gaitbo fox's length-scale prior"
    documented = [float(m[1]), float(m[2])]
    assert list(LENGTHSCALE_PRIOR) == documented
    path = tmp_path / "fox.jsonl"
    opt, _ = run_bo(evals=1, seed=0, journal=str(path))
    assert opt.lengthscale_prior == documented
    assert BayesOpt.resume(path).lengthscale_prior == documented
    assert BayesOpt(fox.BOUNDS, seed=0).lengthscale_prior != documented  # not the default
