"""``benchmarks/fox_landscape.py``: the measurement behind docs/fox.md's "Where the
fast gaits are", on a small sample."""

import importlib.util
import json
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _load():
    path = os.path.join(ROOT, "benchmarks", "fox_landscape.py")
    spec = importlib.util.spec_from_file_location("fox_landscape", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


landscape = _load()


def test_small_run_is_consistent(tmp_path):
    out = tmp_path / "ls"
    assert (
        landscape.main(["--samples", "48", "--top", "3", "--sweep-runs", "1", "--out", str(out)])
        == 0
    )
    res = json.loads((out / "fox_landscape.json").read_text())
    counts = [res["counts"][str(t)] for t in landscape.THRESHOLDS]
    assert all(a >= b for a, b in zip(counts, counts[1:])), counts
    assert counts[0] <= 48
    one_run = [t["one_run"] for t in res["top"]]
    assert one_run == sorted(one_run, reverse=True) and len(one_run) == 3
    for t in res["top"]:
        x = t["x"]
        assert t["no_reach_phase"] == (x[2] >= x[0] and x[3] >= x[1])
        assert 0 <= t["falls"] <= 10
    # Each top gait's one-run speed is counted under every threshold below it.
    for thr, c in zip(landscape.THRESHOLDS, counts):
        assert c >= sum(o > thr for o in one_run)
    # Every sweep covers its parameter's bounds in 11 points.
    from gaitbo import fox

    for j, name in enumerate(fox.PARAMETER_NAMES):
        v = res["sweep"][name]["values"]
        assert v[0] == pytest.approx(fox.BOUNDS[j, 0]) and v[-1] == pytest.approx(fox.BOUNDS[j, 1])
        assert len(res["sweep"][name]["speed"]) == 11
    # The fastest known gait is fast somewhere along its own sweeps (a hop at ~0.8 m/s).
    best = max(max(s["speed"]) for s in res["sweep"].values())
    assert best > 0.5, best
    assert "share of the box" in (out / "fox_landscape.md").read_text()


@pytest.mark.parametrize(
    "argv, msg", [(["--samples", "0"], "--samples"), (["--samples", "5", "--top", "6"], "--top")]
)
def test_bad_arguments_are_named(argv, msg, capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        landscape.main(argv + ["--out", str(tmp_path)])
    assert e.value.code == 2
    assert msg in capsys.readouterr().err


def test_thresholds_are_increasing():
    assert np.all(np.diff(landscape.THRESHOLDS) > 0)
