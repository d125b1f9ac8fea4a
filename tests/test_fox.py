"""Tests of gaitbo.fox: the Fox simulator's Python front (paper Section 3.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gaitbo import fox


def test_parameters_and_bounds_are_the_papers_eight():
    assert len(fox.PARAMETERS) == 8
    assert fox.PARAMETER_NAMES == (
        "th_l1",
        "th_r1",
        "th_l2",
        "th_r2",
        "u_hip_flex",
        "u_hip_ext",
        "u_knee_flex",
        "u_knee_ext",
    )
    assert fox.BOUNDS.shape == (8, 2)
    assert np.all(fox.BOUNDS[:, 0] < fox.BOUNDS[:, 1])
    # Duties are in [0, 1]; thresholds are angles inside the hip's Fig. 7 range or below it.
    assert np.all(fox.BOUNDS[4:] == [0.0, 1.0])
    assert all(p.unit == "deg" for p in fox.PARAMETERS[:4])
    assert np.all((fox.HAND_TUNED >= fox.BOUNDS[:, 0]) & (fox.HAND_TUNED <= fox.BOUNDS[:, 1]))
    with pytest.raises(ValueError):
        fox.HAND_TUNED[0] = 1.0


def test_hand_tuned_walks_12_s():
    run = fox.simulate(fox.HAND_TUNED, seed=0)
    assert not run.fell
    assert 0.3 < run.mean_velocity < 0.7
    assert math.isclose(run.mean_velocity, run.distance / 12.0, rel_tol=1e-12)
    assert run.steps > 20
    assert run.energy > 0 and math.isfinite(run.cost_of_transport)
    assert math.isclose(
        run.cost_of_transport,
        run.energy / (fox.defaults()["total_mass"] * 9.81 * run.distance),
        rel_tol=1e-9,
    )
    assert not run.recorded and run.t is None


def test_recording_shapes_and_conventions():
    run = fox.simulate(fox.HAND_TUNED, seed=1, duration=2.0, record=True)
    n = len(run.t)
    assert n > 50
    assert run.trunk_xy.shape == (n, 2)
    assert run.joint_angles.shape == (n, 4)
    assert run.state.shape == (n,) and set(np.unique(run.state)) <= {0, 1, 2, 3, 4}
    assert run.contacts.shape == (n, 2) and run.contacts.dtype == bool
    assert run.knees.shape == (n, 2, 2) and run.feet.shape == (n, 2, 2)
    assert run.torques.shape == (n, 4)
    # Clock starts at the first touchdown: t < 0 before it (release), while state is 0.
    assert run.t[0] == pytest.approx(-run.release_time)
    assert np.all(np.diff(run.t) > 0)
    assert np.all(run.state[run.t < 0] == 0)
    assert np.all(run.state[run.t > 0.05] > 0)
    # Geometry: thigh 0.20 m, shank + sprung lower shank 0.18 m minus the spring compression.
    thigh = np.linalg.norm(run.knees - run.trunk_xy[:, None, :], axis=2)
    np.testing.assert_allclose(thigh, 0.20, atol=2e-3)
    shank = np.linalg.norm(run.feet - run.knees, axis=2)
    np.testing.assert_allclose(shank, 0.18 - run.springs, atol=2e-3)
    # Paper convention: a hip below 180 deg has the knee in front of the hip.
    lh = run.joint_angles[:, 0]
    dx = run.knees[:, 0, 0] - run.trunk_xy[:, 0]
    front = lh < 175
    back = lh > 185
    assert np.all(dx[front] > 0) and np.all(dx[back] < 0)
    # Fig. 7 ranges.
    assert np.all((run.joint_angles[:, [0, 2]] >= 135) & (run.joint_angles[:, [0, 2]] <= 205))
    assert np.all((run.joint_angles[:, [1, 3]] >= 60) & (run.joint_angles[:, [1, 3]] <= 185))


def test_same_seed_same_result_and_seeds_differ():
    a = fox.simulate(fox.HAND_TUNED, seed=5, duration=3.0)
    b = fox.simulate(fox.HAND_TUNED, seed=5, duration=3.0)
    c = fox.simulate(fox.HAND_TUNED, seed=6, duration=3.0)
    np.testing.assert_equal(a.metrics(), b.metrics())
    assert a.distance != c.distance


def test_noise_off_makes_seeds_irrelevant():
    a = fox.simulate(fox.HAND_TUNED, seed=1, duration=2.0, noise=False)
    b = fox.simulate(fox.HAND_TUNED, seed=2, duration=2.0, noise=False)
    assert a.distance == b.distance
    assert a.motor_gains == [1.0, 1.0, 1.0, 1.0]


def test_batch_equals_single_runs_and_objective_is_eq13():
    rng = np.random.default_rng(3)
    params = rng.uniform(fox.BOUNDS[:, 0], fox.BOUNDS[:, 1], size=(5, 8))
    params[0] = fox.HAND_TUNED
    seeds = [11, 12, 13, 14, 15]
    batch = fox.simulate_batch(params, seeds, duration=3.0)
    for p, s, r in zip(params, seeds, batch):
        np.testing.assert_equal(r.metrics(), fox.simulate(p, seed=s, duration=3.0).metrics())
    f = fox.objective(fox.HAND_TUNED, n_runs=3, seed=7, duration=3.0)
    v = [
        fox.simulate(fox.HAND_TUNED, seed=fox.run_seed(7, i), duration=3.0).mean_velocity
        for i in range(3)
    ]
    assert f == -np.mean(v)
    det = fox.objective_details(fox.HAND_TUNED, n_runs=3, seed=7, duration=3.0)
    assert det["objective"] == f
    assert len(det["runs"]) == 3
    assert {"energy", "cost_of_transport", "step_variability", "fell"} <= set(det["runs"][0])


def test_environment_options_change_the_outcome():
    base = fox.simulate(fox.HAND_TUNED, seed=0, duration=4.0, noise=False)
    icy = fox.simulate(fox.HAND_TUNED, seed=0, duration=4.0, noise=False, friction=0.15)
    uphill = fox.simulate(fox.HAND_TUNED, seed=0, duration=4.0, noise=False, slope=5.0)
    weak = fox.simulate(
        fox.HAND_TUNED, seed=0, duration=4.0, noise=False, motor_gain=[0.7, 1, 1, 1]
    )
    for other in (icy, uphill, weak):
        assert other.distance != base.distance
    assert uphill.distance < base.distance
    assert weak.motor_gains[0] == pytest.approx(0.7)


def test_free_pitch_and_robot_options_run():
    free = fox.simulate(fox.HAND_TUNED, seed=0, duration=2.0, pitch_locked=False, record=True)
    assert np.all(np.isfinite(free.trunk_pitch))
    assert np.ptp(free.trunk_pitch) > 0.0
    locked = fox.simulate(fox.HAND_TUNED, seed=0, duration=2.0, record=True)
    assert np.all(locked.trunk_pitch == 0.0)
    stiff = fox.simulate(fox.HAND_TUNED, seed=0, duration=2.0, spring_stiffness=6000.0)
    assert stiff.distance != fox.simulate(fox.HAND_TUNED, seed=0, duration=2.0).distance
    d = fox.defaults()
    assert d["total_mass"] == pytest.approx(2.14)
    assert d["leg_length"] == pytest.approx(0.40)
    assert d["motor_max_torque"] == pytest.approx(66 * 0.75 * 0.012 * 4)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"friction": -1.0}, "friction"),
        ({"slope": 60.0}, "slope"),
        ({"motor_gain": [1.0, 1.0]}, "motor_gain"),
        ({"wind": 3.0}, "wind"),
        ({"dt": 0.5}, "dt"),
    ],
)
def test_bad_options_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        fox.simulate(fox.HAND_TUNED, duration=1.0, **kwargs)


def test_bad_params_raise_value_error():
    with pytest.raises(ValueError, match="params"):
        fox.simulate([1.0] * 7)
    bad = np.array(fox.HAND_TUNED)
    bad[5] = 1.5
    with pytest.raises(ValueError, match="u_hip_ext"):
        fox.simulate(bad)
    with pytest.raises(ValueError, match="seed"):
        fox.simulate(fox.HAND_TUNED, seed=-1)
    with pytest.raises(ValueError, match="n_runs"):
        fox.objective(fox.HAND_TUNED, n_runs=0)


def test_random_parameters_never_give_nan():
    rng = np.random.default_rng(0)
    params = rng.uniform(fox.BOUNDS[:, 0], fox.BOUNDS[:, 1], size=(40, 8))
    runs = fox.simulate_batch(params, list(range(40)), duration=3.0)
    for r in runs:
        assert math.isfinite(r.distance) and math.isfinite(r.energy)


def test_plot_and_animation_show_the_recorded_run(tmp_path):
    from matplotlib.image import imread
    from PIL import Image

    run = fox.simulate(fox.HAND_TUNED, seed=0, duration=1.0, record=True)
    png = tmp_path / "run.png"
    fig = fox.plot_run(run, png)
    # The figure's data are the run's records: four joint angles, the FSM state, the hip.
    angles, states, hips = fig.axes[0], fig.axes[1], fig.axes[3]
    curves = [ln for ln in angles.lines if len(ln.get_xdata()) == len(run.t)]
    assert len(curves) == 4
    for j, ln in enumerate(curves):
        assert np.array_equal(ln.get_xdata(), run.t)
        assert np.array_equal(ln.get_ydata(), run.joint_angles[:, j])
    # The dotted lines are the gait's switching thresholds th_l1, th_l2, th_r1, th_r2.
    levels = sorted(ln.get_ydata()[0] for ln in angles.lines if ln.get_linestyle() == ":")
    assert levels == sorted(fox.HAND_TUNED[:4])
    assert np.array_equal(states.lines[0].get_ydata(), run.state)
    assert np.allclose(hips.lines[0].get_ydata(), run.trunk_xy[:, 0] - run.trunk_xy[0, 0])
    assert any(f"{run.mean_velocity:.3f} m/s" in t.get_text() for t in fig.texts)  # the title
    # The file is that figure: 9 x 8 inches at 110 dpi.
    assert imread(png).shape[:2] == (880, 990)
    gif = fox.animate(run, tmp_path / "run.gif", max_frames=8)
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 8
        assert im.info["duration"] == 40  # 25 frames per second
    frame = fox.save_frame(run, 10, tmp_path / "frame.png")
    assert imread(frame).shape[:2] == (288, 480)  # 6 x 3.6 inches at 80 dpi
    with pytest.raises(ValueError, match="run"):
        fox.plot_run(fox.simulate(fox.HAND_TUNED, duration=0.5), png)
    with pytest.raises(ValueError, match="path"):
        fox.animate(run, tmp_path / "run.avi")


def test_cli(tmp_path, capsys):
    out = tmp_path / "walk.gif"
    plot = tmp_path / "walk.png"
    code = fox.cli_fox_sim(
        ["--duration", "1", "--out", str(out), "--plot", str(plot), "--speed", "4"]
    )
    assert code == 0
    assert out.exists() and plot.exists()
    assert "mean velocity" in capsys.readouterr().out
    assert fox.cli_fox_sim(["--runs", "2", "--duration", "1", "--json"]) == 0
    assert '"objective"' in capsys.readouterr().out
    assert fox.cli_fox_sim(["--duration", "1", "--friction", "-2"]) == 2
