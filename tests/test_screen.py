"""``benchmarks/screen.py``: the settings screen runs the loop of ``peers.py``.

The design notes (docs/design/) compare the screen's numbers with the peers table, which is
only fair if a screen run with no extra keywords is the peers' ``run_gaitbo`` run; checked here
on short runs.
"""

import importlib.util
import json
import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _load(name):
    path = os.path.join(ROOT, "benchmarks", f"{name}.py")
    sys.path.insert(0, os.path.dirname(path))
    try:
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(os.path.dirname(path))
    return mod


screen = _load("screen")
peers = _load("peers")


def test_a_default_screen_run_is_the_peers_run():
    for problem in ("branin_noisy", "hartmann3"):
        p = peers.make_problem(problem, 4)
        t = peers.run_gaitbo(p, 1)
        rec, best = screen.run(problem, 1, {}, n_iter=4)
        assert rec == t.regret[-1]
        assert best >= 0.0 and np.isfinite(best)


def test_extra_keywords_change_the_run():
    a = screen.run("branin_noisy", 2, {}, n_iter=4)
    b = screen.run("branin_noisy", 2, {"kappa_scale": 5.0}, n_iter=4)
    assert a != b


def test_engine_design_uses_the_optimizers_own_initial_points():
    a = screen.run("branin", 0, {}, n_iter=2, design="engine")
    b = screen.run("branin", 0, {}, n_iter=2, design="peers")
    assert a != b


def test_main_appends_resumes_and_summarizes(tmp_path, capsys):
    out = tmp_path / "s.jsonl"
    argv = [
        "--variants",
        '{"default": {}, "ks1": {"kappa_scale": 1.0}}',
        "--problems",
        "branin",
        "--seeds",
        "0-1",
        "--iters",
        "2",
        "--out",
        str(out),
    ]
    assert screen.main(argv) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert sorted((r["variant"], r["seed"]) for r in rows) == [
        ("default", 0),
        ("default", 1),
        ("ks1", 0),
        ("ks1", 1),
    ]
    assert all(r["n_iter"] == 2 and r["design"] == "peers" for r in rows)
    assert "| branin | 2 | peers | 0.05 | ks1 | 2 |" in capsys.readouterr().out
    assert screen.main(argv) == 0  # everything is done: nothing is run or appended twice
    assert len(out.read_text().splitlines()) == 4


def test_noise_fraction_is_recorded_and_scales_the_noise(tmp_path, capsys):
    out = tmp_path / "s.jsonl"
    protocol_fraction = screen.peers.NOISE_FRACTION
    argv = ["--variants", '{"default": {}}', "--problems", "branin_noisy", "--seeds", "0-0"]
    argv += ["--iters", "2", "--out", str(out)]
    assert screen.main(argv) == 0
    assert screen.main([*argv, "--noise-fraction", "0.2"]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    # The default is the protocol's fraction; 0.2 is a separate run, not "done".
    assert [r["noise_fraction"] for r in rows] == [protocol_fraction, 0.2]
    assert rows[0]["regret"] != rows[1]["regret"]
    assert "| branin_noisy | 2 | peers | 0.2 | default | 1 |" in capsys.readouterr().out
    # The fraction is an argument, not module state: the protocol's is untouched.
    assert screen.peers.NOISE_FRACTION == protocol_fraction
    with pytest.raises(SystemExit, match="--noise-fraction.*-1"):
        screen.main([*argv, "--noise-fraction", "-1"])


@pytest.mark.parametrize(
    ("flag", "value", "named"),
    [
        ("--variants", "[1]", "[1]"),
        ("--variants", "{not json", "{not json"),
        ("--variants", '{"v": {"kapa_scale": 1}}', "kapa_scale"),
        ("--variants", '{"v": {"kappa_scale": -1}}', "kappa_scale"),
        ("--problems", "branin_typo", "branin_typo"),
    ],
)
def test_bad_arguments_name_the_flag_and_the_value(tmp_path, flag, value, named):
    argv = ["--variants", "{}", "--problems", "branin", "--out", str(tmp_path / "s.jsonl")]
    argv[argv.index(flag) + 1] = value
    with pytest.raises(SystemExit) as e:
        screen.main(argv)
    assert flag in str(e.value) and named in str(e.value)
    assert not (tmp_path / "s.jsonl").exists()  # nothing ran
