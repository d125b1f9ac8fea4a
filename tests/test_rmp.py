"""gaitbo.rmp: rhythmic primitives, their fits, the biped, and the `gaitbo rmp` command."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from gaitbo import rmp
from scipy.integrate import solve_ivp


def _basis(phi: float, n: int, h: float) -> np.ndarray:
    c = 2 * np.pi * np.arange(n) / n
    return np.exp(h * (np.cos(phi - c) - 1))


def test_rollout_matches_scipy_integration_of_eq11():
    w = np.array([80.0, -40.0, 120.0, -150.0, 10.0])
    p = rmp.RhythmicPrimitive(w, tau=1.1, g=0.2, r=0.15)
    dt, n = 0.01, 300
    q, qd, qdd = p.rollout(dt, n, q0=0.3, qd0=-0.5, phi0=0.4, substeps=4)

    def rhs(t, s):
        phi = 0.4 + 2 * np.pi * t / p.tau
        psi = _basis(phi, 5, p.h)
        f = p.r * psi @ w / psi.sum()
        a = (p.alpha_z * (p.beta_z * (p.g - s[0]) - p.tau * s[1]) + f) / p.tau**2
        return [s[1], a]

    t = dt * np.arange(n)
    sol = solve_ivp(rhs, (0, t[-1]), [0.3, -0.5], t_eval=t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(q, sol.y[0], atol=1e-7)
    np.testing.assert_allclose(qd, sol.y[1], atol=1e-5)
    assert p.h == 12.5 and p.beta_z == 25.0 / 4


def test_lwr_and_least_squares_match_numpy():
    demo = rmp.demonstration(3, cycles=4)
    sp = demo.spectrum
    y, tau, g, r = demo.noisy[0], sp["period"], sp["baseline"][0], sp["amplitude"][0]
    dt = demo.dt
    v = np.gradient(y, dt)
    a = np.gradient(v, dt)
    a[1:-1] = (y[2:] - 2 * y[1:-1] + y[:-2]) / dt**2
    f = tau**2 * a - 25.0 * (25.0 / 4 * (g - y) - tau * v)
    phi = 2 * np.pi * dt * np.arange(y.size) / tau
    psi = np.array([_basis(p, 5, 12.5) for p in phi])
    w_lwr = (psi * (r * f)[:, None]).sum(0) / (psi * r * r).sum(0)
    A = r * psi / psi.sum(1, keepdims=True)
    w_ls = np.linalg.lstsq(A, f, rcond=None)[0]
    got_lwr = rmp.RhythmicPrimitive.fit(y, dt, tau=tau, g=g, r=r).weights
    got_ls = rmp.RhythmicPrimitive.fit(y, dt, tau=tau, g=g, r=r, method="least_squares").weights
    np.testing.assert_allclose(got_lwr, w_lwr, rtol=1e-8)
    np.testing.assert_allclose(got_ls, w_ls, rtol=1e-6)


def test_demonstration_and_frequency_analysis():
    demo = rmp.demonstration(0, period=1.3, noise_deg=0.0)
    assert demo.noisy.shape == (3, 1300)  # 10 cycles of 1.3 s at 0.01 s
    np.testing.assert_allclose(demo.noisy[0], -demo.noisy[1])
    np.testing.assert_allclose(demo.noisy[2], np.radians(30.0))
    np.testing.assert_allclose(np.abs(demo.noisy[0]).max(), np.radians(10.0), rtol=1e-3)
    sp = demo.spectrum
    assert abs(sp["period"] - 1.3) < 1e-7
    np.testing.assert_allclose(sp["amplitude"][:2], np.radians(10.0), rtol=1e-6)
    noisy = rmp.demonstration(0)
    assert np.std(noisy.noisy[2] - noisy.clean[2]) == pytest.approx(np.radians(1.0), rel=0.1)


def test_objective_is_exp_of_the_mean_squared_error():
    demo = rmp.demonstration(1, cycles=3)
    w = rmp.fit_demo(demo)
    e = [rmp.imitation_error(demo, c, w[c]) for c in range(3)]
    assert rmp.objective(demo, [0, 1, 2], w) == pytest.approx(np.exp(np.mean(e)))
    gen = rmp.rollout_demo(demo, w)
    assert e[0] == pytest.approx(np.mean((gen[0] - demo.noisy[0]) ** 2))
    # The LWR fit is far better than no forcing at all.
    assert e[0] < 0.2 * rmp.imitation_error(demo, 0, np.zeros(5))


def test_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="tau"):
        rmp.RhythmicPrimitive(np.zeros(5), tau=-1.0, g=0.0, r=1.0).rollout(0.01, 10, 0.0)
    with pytest.raises(ValueError, match="dt"):
        rmp.RhythmicPrimitive(np.zeros(5), tau=1.0, g=0.0, r=1.0).rollout(0.0, 10, 0.0)
    with pytest.raises(ValueError, match="weights"):
        rmp.RhythmicPrimitive([], tau=1.0, g=0.0, r=1.0).rollout(0.01, 10, 0.0)
    with pytest.raises(ValueError, match="method"):
        rmp.RhythmicPrimitive.fit(np.zeros(50), 0.01, tau=1.0, g=0.0, r=1.0, method="magic")
    with pytest.raises(ValueError, match="weights"):
        rmp.walk(rmp.demonstration(0, cycles=2), np.zeros((2, 5)))
    with pytest.raises(ValueError, match="theta1_dot0"):
        demo = rmp.demonstration(0, cycles=2)
        rmp.walk(demo, rmp.fit_demo(demo), theta1_dot0=-1.0)
    with pytest.raises(ValueError, match="q"):
        rmp.biped_energy([0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="noise"):
        rmp.demonstration(0, noise_deg=-1.0)
    with pytest.raises(ValueError, match="channel"):
        rmp.imitation_error(rmp.demonstration(0, cycles=2), 3, np.zeros(5))


def test_biped_energy_is_conserved_without_torques():
    def rhs(t, s):
        return np.concatenate([s[3:], rmp.biped_accel(s[:3], s[3:], [0.0, 0.0])])

    s0 = np.array([0.1, -0.2, 0.3, 0.5, -1.0, 0.8])
    sol = solve_ivp(rhs, (0, 0.5), s0, rtol=1e-11, atol=1e-12)
    e = [rmp.biped_energy(s[:3], s[3:]) for s in sol.y.T]
    assert np.ptp(e) < 1e-6
    # Gravity does work: the state actually moved.
    assert abs(sol.y[0, -1] - s0[0]) > 0.05


def _points(q):
    """Masses (stance leg, hip, torso, swing leg) relative to the stance foot."""
    e = lambda a: np.array([np.sin(a), np.cos(a)])  # noqa: E731
    hip = e(q[0])
    return [0.5 * e(q[0]), hip, hip + 0.5 * e(q[2]), hip - 0.5 * e(q[1])], hip - e(q[1])


def _ang_mom(q, qd, about):
    masses = [5.0, 15.0, 10.0, 5.0]
    pts, _ = _points(q)
    eps = 1e-7
    pp, _ = _points(q + eps * qd)
    pm, _ = _points(q - eps * qd)
    h = 0.0
    for m, p, a, b in zip(masses, pts, pp, pm):
        rel, v = p - about, (a - b) / (2 * eps)
        h += m * (rel[0] * v[1] - rel[1] * v[0])
    return h


def test_impact_conserves_angular_momentum_about_the_new_contact_point():
    q = np.array([0.17, -0.17, 0.52])
    qd = np.array([1.5, 0.3, -0.2])
    _, foot = _points(q)
    assert abs(foot[1]) < 1e-12
    qp, qdp = rmp.biped_impact(q, qd)
    np.testing.assert_allclose(qp, [q[1], q[0], q[2]])
    # After the swap the new stance foot (the old swing foot) is the pinned origin.
    h_before = _ang_mom(q, qd, foot)
    h_after = _ang_mom(qp, qdp, np.zeros(2))
    assert h_after == pytest.approx(h_before, rel=1e-8)
    e_before = rmp.biped_energy(q, qd)
    assert rmp.biped_energy(qp, qdp) < e_before


def test_the_biped_walks_on_least_squares_primitives():
    demo = rmp.demonstration(0)
    w = rmp.fit_demo(demo, method="least_squares")
    wk = rmp.walk(demo, w, max_steps=8)
    assert wk["steps"] == 8 and not wk["fell"], wk["reason"]
    assert wk["points"].shape[1] == 8
    assert np.all(np.diff(wk["t"]) > 0)
    # Steps near the demonstrated length 2 r sin(10 deg) = 0.35 m.
    assert 0.2 < np.mean(wk["step_lengths"]) < 0.4
    # Zero weights give a leg primitive that does not swing: refused, not a crash.
    with pytest.raises(ValueError, match="left"):
        rmp.walk(demo, np.zeros((3, 5)))


def test_cli_quick_end_to_end(tmp_path):
    out = tmp_path / "rmp"
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            "from gaitbo.cli import main; raise SystemExit(main())",
            "rmp",
            "--quick",
            "--evals",
            "8",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["settings"]["evals_per_trajectory"] == 8
    # Per joint: 8 evaluations for each of the 3 trajectories; jointly the same total budget.
    assert s["bo_per_joint"]["evals"] == 24 and s["bo_joint"]["evals"] == 24
    # The ratios are the BO fits' errors over the LWR fit's (on the noisy demonstration), per
    # trajectory.
    bo_mse, lwr_mse = (np.array(s[k]["mse"]["noisy"]) for k in ("bo_per_joint", "lwr"))
    assert np.allclose(s["bo_per_joint"]["ratio_to_lwr"], bo_mse / lwr_mse)
    from matplotlib.image import imread
    from PIL import Image

    for name in ("rmp_fig5_trajectories.png", "rmp_convergence.png", "rmp_walk_strip.png"):
        img = imread(out / name)
        assert img.ndim == 3 and img[..., :3].std() > 0.01, name  # an image, not a blank
    # The animation is the BO walk in real time: a 40-ms frame every 0.04 s of the walk, from
    # its start to its end.
    walk = s["walks"]["bo_per_joint"]
    with Image.open(out / "rmp_walk.gif") as gif:
        assert gif.info["duration"] == 40
        assert abs((gif.n_frames - 1) * 0.04 - walk["duration"]) <= 0.04
    assert "walk (lwr)" in proc.stdout
