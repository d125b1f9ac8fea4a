"""Rhythmic motor primitives and the three-link biped (Calandra et al. 2014, Section 3.2).

Angles in radians, times in seconds. A primitive follows eq. 11,
``tau^2 q'' = alpha_z (beta_z (g - q) - tau q') + r sum_i psi_i w_i / sum_i psi_i`` with the phase
``phi = phi0 + 2 pi t / tau`` (``tau`` is the period) and von Mises basis functions
``psi_i = exp(h (cos(phi - c_i) - 1))``, ``c_i = 2 pi i / n``; see docs/rmp.md.

Main entry points: :func:`demonstration` (the paper's noisy gait), :func:`analyze` (period,
baseline, amplitude), :class:`RhythmicPrimitive` (rollout, :meth:`RhythmicPrimitive.fit`),
:func:`imitation_error` / :func:`objective` (eq. 12), :func:`walk` (the biped on three
primitives).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitbo import _core

__all__ = [
    "CHANNELS",
    "DEFAULT_ALPHA_Z",
    "MIN_AMPLITUDE",
    "Demonstration",
    "RhythmicPrimitive",
    "analyze",
    "biped_accel",
    "biped_energy",
    "biped_impact",
    "default_width",
    "demonstration",
    "imitation_error",
    "objective",
    "fit_demo",
    "primitives_for",
    "rollout_demo",
    "walk",
]

#: Channel order of a demonstration and of :func:`walk`'s weights.
CHANNELS = ("left leg", "right leg", "torso")
#: ``alpha_z`` of eq. 11 (``beta_z = alpha_z / 4``).
DEFAULT_ALPHA_Z = 25.0
#: Smallest amplitude ``r`` (rad): a constant channel's fundamental is at the noise level.
MIN_AMPLITUDE = 0.01


def default_width(n_basis: int) -> float:
    """Default von Mises width ``h = 2.5 n`` (see docs/rmp.md for why)."""
    return 2.5 * n_basis


@dataclass
class Demonstration:
    """A demonstration: times ``t`` (n,), ``noisy`` and ``clean`` (3, n) angles in rad."""

    t: np.ndarray
    noisy: np.ndarray
    clean: np.ndarray
    dt: float
    settings: dict[str, Any] = field(default_factory=dict)
    _spectrum: dict[str, Any] | None = field(default=None, repr=False, compare=False)

    @property
    def spectrum(self) -> dict[str, Any]:
        """:func:`analyze` of the noisy channels (computed once: it is O(n^2))."""
        if self._spectrum is None:
            self._spectrum = analyze(self.noisy, self.dt)
        return self._spectrum


def demonstration(
    seed: int = 0,
    *,
    amplitude_deg: float = 10.0,
    torso_deg: float = 30.0,
    period: float = 1.2,
    dt: float = 0.01,
    cycles: int = 10,
    noise_deg: float = 1.0,
) -> Demonstration:
    """The paper's demonstration: legs ``±amplitude_deg`` sinusoidal, equal and opposite, the
    torso constant at ``torso_deg`` forward, Gaussian noise of ``noise_deg`` per sample."""
    t, noisy, clean = _core.rmp_demonstration(
        int(seed),
        np.radians(amplitude_deg),
        np.radians(torso_deg),
        float(period),
        float(dt),
        int(cycles),
        np.radians(noise_deg),
    )
    settings = dict(
        seed=int(seed),
        amplitude_deg=amplitude_deg,
        torso_deg=torso_deg,
        period=period,
        dt=dt,
        cycles=cycles,
        noise_deg=noise_deg,
    )
    return Demonstration(t=t, noisy=noisy, clean=clean, dt=float(dt), settings=settings)


def analyze(y: Any, dt: float) -> dict[str, Any]:
    """Frequency analysis of ``y`` (channels, samples): the shared ``period`` (s) and, per
    channel, ``baseline`` (mean), ``amplitude`` of the fundamental, ``cos_coef``/``sin_coef``
    (``y ~ g + a cos(2 pi t / T) + b sin(2 pi t / T)``)."""
    y = np.atleast_2d(np.asarray(y, dtype=float))
    return dict(_core.rmp_analyze(np.ascontiguousarray(y), float(dt)))


class RhythmicPrimitive:
    """One rhythmic primitive (eq. 11) for one degree of freedom.

    Parameters: ``weights`` (n,), period ``tau`` (s), baseline ``g`` (rad), amplitude ``r``
    (rad), gains ``alpha_z`` (default 25), ``beta_z`` (default ``alpha_z / 4``), basis width
    ``h`` (default :func:`default_width`).
    """

    def __init__(
        self,
        weights: Any,
        tau: float,
        g: float,
        r: float,
        *,
        alpha_z: float = DEFAULT_ALPHA_Z,
        beta_z: float | None = None,
        h: float | None = None,
    ) -> None:
        self.weights = np.asarray(weights, dtype=float).ravel()
        self.tau, self.g, self.r = float(tau), float(g), float(r)
        self.alpha_z = float(alpha_z)
        self.beta_z = self.alpha_z / 4.0 if beta_z is None else float(beta_z)
        self.h = default_width(self.weights.size) if h is None else float(h)

    def rollout(
        self,
        dt: float,
        n: int,
        q0: float,
        qd0: float = 0.0,
        phi0: float = 0.0,
        substeps: int = 2,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` at ``t_k = k dt``, ``k < n``, from ``(q0, qd0)`` at phase ``phi0``
        (RK4, ``substeps`` per interval)."""
        return _core.rmp_rollout(
            self.weights,
            self.tau,
            self.g,
            self.r,
            float(q0),
            float(qd0),
            float(phi0),
            float(dt),
            int(n),
            alpha_z=self.alpha_z,
            beta_z=self.beta_z,
            h=self.h,
            substeps=int(substeps),
        )

    @classmethod
    def fit(
        cls,
        y: Any,
        dt: float,
        *,
        n_basis: int = 5,
        tau: float,
        g: float,
        r: float,
        method: str = "lwr",
        phi0: float = 0.0,
        alpha_z: float = DEFAULT_ALPHA_Z,
        beta_z: float | None = None,
        h: float | None = None,
    ) -> RhythmicPrimitive:
        """Fit the weights to ``y`` (rad, every ``dt`` s) by ``method`` ``"lwr"`` (locally
        weighted regression) or ``"least_squares"`` (global, normalized basis)."""
        w = _core.rmp_fit(
            np.ascontiguousarray(np.asarray(y, dtype=float).ravel()),
            float(dt),
            int(n_basis),
            float(tau),
            float(g),
            float(r),
            alpha_z=float(alpha_z),
            beta_z=beta_z,
            h=h,
            phi0=float(phi0),
            method=method,
        )
        return cls(w, tau, g, r, alpha_z=alpha_z, beta_z=beta_z, h=h)

    def __repr__(self) -> str:
        return (
            f"RhythmicPrimitive(weights={np.array2string(self.weights, precision=3)}, "
            f"tau={self.tau:.4g}, g={self.g:.4g}, r={self.r:.4g})"
        )


def primitives_for(demo: Demonstration, weights: Any) -> list[RhythmicPrimitive]:
    """The three primitives (left, right, torso) of ``demo`` (period, baselines and amplitudes
    from :func:`analyze`) with ``weights`` (3, n)."""
    sp = demo.spectrum
    w = np.atleast_2d(np.asarray(weights, dtype=float))
    if w.shape[0] != 3:
        raise ValueError(f"weights: need 3 rows (left, right, torso), got shape {w.shape}")
    return [
        RhythmicPrimitive(w[c], sp["period"], sp["baseline"][c], _scale(sp["amplitude"][c]))
        for c in range(3)
    ]


def _scale(amplitude: float) -> float:
    return max(float(amplitude), MIN_AMPLITUDE)


def _start(sp: dict[str, Any], c: int) -> tuple[float, float]:
    """Initial state of channel ``c``: the fitted fundamental at ``t = 0``."""
    w = 2.0 * np.pi / sp["period"]
    return (
        float(sp["baseline"][c] + sp["cos_coef"][c]),
        float(sp["sin_coef"][c] * w),
    )


def imitation_error(
    demo: Demonstration, channel: int, weights: Any, *, clean: bool = False
) -> float:
    """The norm of eq. 12 for one channel: ``mean_k (tau_k - RMP(theta)_k)^2`` (rad^2) over
    all samples of the demonstration (noisy, or the noise-free reference if ``clean``).

    The primitive starts at ``t = 0`` on the fitted fundamental of the demonstration, phase 0.
    """
    if channel not in (0, 1, 2):
        raise ValueError(f"channel: need 0, 1 or 2 (left, right, torso), got {channel!r}")
    sp = demo.spectrum
    p = RhythmicPrimitive(
        weights, sp["period"], sp["baseline"][channel], _scale(sp["amplitude"][channel])
    )
    q0, qd0 = _start(sp, channel)
    q, _, _ = p.rollout(demo.dt, demo.t.size, q0, qd0)
    ref = (demo.clean if clean else demo.noisy)[channel]
    return float(np.mean((ref - q) ** 2))


def objective(demo: Demonstration, channels: Any, weights: Any) -> float:
    """Eq. 12, ``exp(||tau - RMP(theta)||^2)``, with the norm the mean squared error (rad^2)
    over samples and over the given ``channels``; ``weights`` is (len(channels), n) or flat."""
    channels = list(np.atleast_1d(channels))
    w = np.asarray(weights, dtype=float).reshape(len(channels), -1)
    mse = np.mean([imitation_error(demo, int(c), w[i]) for i, c in enumerate(channels)])
    return float(np.exp(mse))


def rollout_demo(demo: Demonstration, weights: Any) -> np.ndarray:
    """The trajectory (3, n) the three primitives with ``weights`` (3, n_basis) generate on the
    demonstration's samples."""
    sp = demo.spectrum
    out = []
    for c, p in enumerate(primitives_for(demo, weights)):
        q0, qd0 = _start(sp, c)
        out.append(p.rollout(demo.dt, demo.t.size, q0, qd0)[0])
    return np.asarray(out)


def fit_demo(demo: Demonstration, n_basis: int = 5, method: str = "lwr") -> np.ndarray:
    """Weights (3, n_basis) fitted to each channel of ``demo`` by ``method``."""
    sp = demo.spectrum
    return np.asarray(
        [
            RhythmicPrimitive.fit(
                demo.noisy[c],
                demo.dt,
                n_basis=n_basis,
                tau=sp["period"],
                g=sp["baseline"][c],
                r=_scale(sp["amplitude"][c]),
                method=method,
            ).weights
            for c in range(3)
        ]
    )


def walk(demo: Demonstration, weights: Any, **options: Any) -> dict[str, Any]:
    """Walk the biped on the limit cycles of the three primitives of ``demo`` with ``weights``
    (3, n_basis). ``options``: ``max_steps`` (30), ``dt`` (1e-3 s), ``theta1_dot0`` (1 rad/s),
    ``kp`` (1600), ``kd`` (80), ``max_step_time`` (3 s), ``min_hip_height`` (0.7 m),
    ``max_torso`` (80 deg, in rad), ``mid_stance`` (0.75), ``record_every`` (10).

    Returns a dict: ``steps``, ``fell``, ``reason``, ``duration``, ``distance``, ``max_torque``,
    per step ``step_times``, ``step_lengths``, ``post_impact_speed``, and the recording ``t``,
    ``q`` (labels), ``q_physical`` / ``q_reference`` (left, right, torso), ``u``, ``points``
    (stance foot, hip, torso, swing foot; x, y each), ``stance_left``.
    """
    sp = demo.spectrum
    w = np.ascontiguousarray(np.atleast_2d(np.asarray(weights, dtype=float)))
    g = np.asarray(sp["baseline"], dtype=float)
    r = np.asarray([_scale(a) for a in sp["amplitude"]])
    return dict(_core.biped_walk(w, float(sp["period"]), g, r, **options))


def biped_accel(q: Any, qd: Any, u: Any) -> np.ndarray:
    """Swing-phase ``q''`` (rad/s^2) of the default biped at ``(q, qd)`` with torques ``u``."""
    return _core.biped_accel(*(np.asarray(a, dtype=float) for a in (q, qd, u)))


def biped_energy(q: Any, qd: Any) -> float:
    """Total energy (J) of the default biped."""
    return float(_core.biped_energy(np.asarray(q, dtype=float), np.asarray(qd, dtype=float)))


def biped_impact(q: Any, qd: Any) -> tuple[np.ndarray, np.ndarray]:
    """The impact map with leg relabelling: ``(q_plus, qd_plus)``."""
    return _core.biped_impact(np.asarray(q, dtype=float), np.asarray(qd, dtype=float))
