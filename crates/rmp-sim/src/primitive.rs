//! The rhythmic dynamic movement primitive of eq. 11 (Ijspeert et al. 2013, rhythmic form):
//!
//! `tau^2 q'' = alpha_z (beta_z (g - q) - tau q') + r * sum_i psi_i(phi) w_i / sum_i psi_i(phi)`,
//! with the phase `phi(t) = phi0 + 2 pi t / tau` (so `tau` is the period in seconds, as in the
//! paper) and von Mises basis functions `psi_i(phi) = exp(h (cos(phi - c_i) - 1))`, centres
//! `c_i = 2 pi i / n`. The phase is integrated exactly (it is linear in time); the state
//! `(q, q')` is integrated by classical RK4 with `substeps` steps per sample interval.

use crate::{Error, Result};
use bo_core::error::require_positive;
use std::f64::consts::PI;

/// Default `alpha_z` of eq. 11 (Ijspeert et al. 2013).
pub const DEFAULT_ALPHA_Z: f64 = 25.0;

/// Default basis width for `n` basis functions: `h = 2.5 n`. Measured on the paper's
/// demonstration (`benchmarks/rmp_width.py`, docs/rmp.md): wider bases (e.g. neighbours
/// crossing at half height, `h = 3.6` for `n = 5`) make the classical LWR fit over-smooth
/// (its imitation error rises 1.8x), narrower ones (`h = 20`) raise it again.
pub fn default_width(n: usize) -> f64 {
    2.5 * n as f64
}

/// One rhythmic primitive (one degree of freedom).
#[derive(Debug, Clone, PartialEq)]
pub struct Rhythmic {
    /// Weights `w_i` of the forcing term (dimensionless; scaled by `r`), length `n >= 1`.
    pub weights: Vec<f64>,
    /// Period `tau` (s), > 0.
    pub tau: f64,
    /// Baseline `g` (rad).
    pub g: f64,
    /// Amplitude `r` (rad) that scales the forcing term.
    pub r: f64,
    /// Attractor gain `alpha_z` (> 0).
    pub alpha_z: f64,
    /// Attractor gain `beta_z` (> 0); `alpha_z / 4` makes the attractor critically damped.
    pub beta_z: f64,
    /// Basis width `h` (> 0).
    pub h: f64,
}

/// A rollout sampled at `t_k = k dt`: positions (rad), velocities (rad/s), accelerations (rad/s^2).
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// `q(t_k)`, length `n_samples`.
    pub q: Vec<f64>,
    /// `q'(t_k)`.
    pub qd: Vec<f64>,
    /// `q''(t_k)` from eq. 11.
    pub qdd: Vec<f64>,
}

fn finite(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(name, format!("must be finite, got {v}")))
    }
}

impl Rhythmic {
    /// A primitive with the default gains (`alpha_z = 25`, `beta_z = alpha_z / 4`) and width
    /// ([`default_width`]).
    pub fn new(weights: Vec<f64>, tau: f64, g: f64, r: f64) -> Result<Self> {
        let h = default_width(weights.len());
        Self::with_gains(
            weights,
            tau,
            g,
            r,
            DEFAULT_ALPHA_Z,
            DEFAULT_ALPHA_Z / 4.0,
            h,
        )
    }

    /// A primitive with explicit gains and basis width (all validated).
    pub fn with_gains(
        weights: Vec<f64>,
        tau: f64,
        g: f64,
        r: f64,
        alpha_z: f64,
        beta_z: f64,
        h: f64,
    ) -> Result<Self> {
        if weights.is_empty() {
            return Err(Error::invalid("weights", "need at least one weight, got 0"));
        }
        if let Some(w) = weights.iter().find(|w| !w.is_finite()) {
            return Err(Error::invalid(
                "weights",
                format!("must be finite, got {w}"),
            ));
        }
        require_positive("tau", tau)?;
        finite("g", g)?;
        finite("r", r)?;
        require_positive("alpha_z", alpha_z)?;
        require_positive("beta_z", beta_z)?;
        require_positive("h", h)?;
        Ok(Rhythmic {
            weights,
            tau,
            g,
            r,
            alpha_z,
            beta_z,
            h,
        })
    }

    /// Number of basis functions.
    pub fn n_basis(&self) -> usize {
        self.weights.len()
    }

    /// Centre of basis `i`: `2 pi i / n` (rad).
    pub fn center(&self, i: usize) -> f64 {
        2.0 * PI * i as f64 / self.n_basis() as f64
    }

    /// Unnormalized von Mises basis values at phase `phi` (rad), length `n`.
    pub fn basis_raw(&self, phi: f64) -> Vec<f64> {
        basis_raw(self.n_basis(), self.h, phi)
    }

    /// Forcing term `r sum_i psi_i w_i / sum_i psi_i` at phase `phi` (rad/s^2 times s^2, i.e. rad).
    pub fn forcing(&self, phi: f64) -> f64 {
        let psi = self.basis_raw(phi);
        let s: f64 = psi.iter().sum();
        let num: f64 = psi.iter().zip(&self.weights).map(|(p, w)| p * w).sum();
        self.r * num / s
    }

    /// `q''` (rad/s^2) of eq. 11 at state `(q, qd)` and phase `phi`.
    pub fn accel(&self, q: f64, qd: f64, phi: f64) -> f64 {
        let attractor = self.alpha_z * (self.beta_z * (self.g - q) - self.tau * qd);
        (attractor + self.forcing(phi)) / (self.tau * self.tau)
    }

    /// Phase velocity `phi'` (rad/s) = `2 pi / tau`.
    pub fn omega(&self) -> f64 {
        2.0 * PI / self.tau
    }

    /// Integrate from `(q0, qd0)` at phase `phi0` and sample at `t_k = k dt`, `k < n_samples`,
    /// with `substeps` RK4 steps per interval.
    pub fn rollout(
        &self,
        q0: f64,
        qd0: f64,
        phi0: f64,
        dt: f64,
        n_samples: usize,
        substeps: usize,
    ) -> Result<Rollout> {
        finite("q0", q0)?;
        finite("qd0", qd0)?;
        finite("phi0", phi0)?;
        require_positive("dt", dt)?;
        if n_samples == 0 {
            return Err(Error::invalid("n_samples", "must be >= 1, got 0"));
        }
        if substeps == 0 {
            return Err(Error::invalid("substeps", "must be >= 1, got 0"));
        }
        let h = dt / substeps as f64;
        let w = self.omega();
        let (mut q, mut v) = (q0, qd0);
        let mut out = Rollout {
            q: Vec::with_capacity(n_samples),
            qd: Vec::with_capacity(n_samples),
            qdd: Vec::with_capacity(n_samples),
        };
        for k in 0..n_samples {
            let t = k as f64 * dt;
            out.q.push(q);
            out.qd.push(v);
            out.qdd.push(self.accel(q, v, phi0 + w * t));
            if k + 1 == n_samples {
                break;
            }
            for j in 0..substeps {
                let ts = t + j as f64 * h;
                let p0 = phi0 + w * ts;
                let p1 = phi0 + w * (ts + 0.5 * h);
                let p2 = phi0 + w * (ts + h);
                let (k1q, k1v) = (v, self.accel(q, v, p0));
                let (k2q, k2v) = (
                    v + 0.5 * h * k1v,
                    self.accel(q + 0.5 * h * k1q, v + 0.5 * h * k1v, p1),
                );
                let (k3q, k3v) = (
                    v + 0.5 * h * k2v,
                    self.accel(q + 0.5 * h * k2q, v + 0.5 * h * k2v, p1),
                );
                let (k4q, k4v) = (v + h * k3v, self.accel(q + h * k3q, v + h * k3v, p2));
                q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
                v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            }
            if !(q.is_finite() && v.is_finite()) {
                return Err(Error::NonFinite {
                    what: format!("RMP rollout state at t = {t}"),
                });
            }
        }
        Ok(out)
    }
}

/// Unnormalized von Mises basis `exp(h (cos(phi - c_i) - 1))`, `c_i = 2 pi i / n`, length `n`.
pub fn basis_raw(n: usize, h: f64, phi: f64) -> Vec<f64> {
    (0..n)
        .map(|i| (h * ((phi - 2.0 * PI * i as f64 / n as f64).cos() - 1.0)).exp())
        .collect()
}

/// Mean squared difference (rad^2) between `a` and `b` over all samples: the norm of eq. 12,
/// `||tau - RMP(theta)||^2 := mean_k (tau_k - q_k)^2`, so that `exp(.)` stays finite and
/// independent of the number of samples.
pub fn mean_squared_error(a: &[f64], b: &[f64]) -> Result<f64> {
    if a.len() != b.len() || a.is_empty() {
        return Err(Error::invalid(
            "b",
            format!(
                "need two non-empty series of equal length, got {} and {}",
                a.len(),
                b.len()
            ),
        ));
    }
    let s: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    if !s.is_finite() {
        return Err(Error::NonFinite {
            what: "imitation error".into(),
        });
    }
    Ok(s / a.len() as f64)
}

/// The steady-state cycle of a primitive, tabulated on `n_grid` phases `phi_j = 2 pi j / n_grid`
/// (after `settle_cycles` cycles from `q = g`, `q' = 0`), with derivatives with respect to the
/// phase: `dq/dphi = q' / omega`, `d2q/dphi2 = q'' / omega^2`.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleTable {
    /// `q(phi_j)` (rad), length `n_grid`.
    pub q: Vec<f64>,
    /// `dq/dphi (phi_j)` (rad/rad).
    pub dq: Vec<f64>,
    /// `d2q/dphi2 (phi_j)`.
    pub ddq: Vec<f64>,
}

impl CycleTable {
    /// Tabulate the limit cycle of `p` (see the type's documentation).
    pub fn from_primitive(p: &Rhythmic, n_grid: usize, settle_cycles: usize) -> Result<Self> {
        if n_grid < 8 {
            return Err(Error::invalid(
                "n_grid",
                format!("must be >= 8, got {n_grid}"),
            ));
        }
        let dt = p.tau / n_grid as f64;
        let n = n_grid * (settle_cycles + 1) + 1;
        let ro = p.rollout(p.g, 0.0, 0.0, dt, n, 2)?;
        let w = p.omega();
        let start = n_grid * settle_cycles;
        Ok(CycleTable {
            q: ro.q[start..start + n_grid].to_vec(),
            dq: ro.qd[start..start + n_grid].iter().map(|v| v / w).collect(),
            ddq: ro.qdd[start..start + n_grid]
                .iter()
                .map(|a| a / (w * w))
                .collect(),
        })
    }

    /// `(q, dq/dphi, d2q/dphi2)` at any phase (periodic): cubic Hermite interpolation of `q`
    /// from `q` and `dq`, linear interpolation of the second derivative.
    pub fn eval(&self, phi: f64) -> (f64, f64, f64) {
        let n = self.q.len();
        let step = 2.0 * PI / n as f64;
        let x = phi.rem_euclid(2.0 * PI) / step;
        let i = (x.floor() as usize).min(n - 1);
        let j = (i + 1) % n;
        let s = x - i as f64;
        let (q0, q1) = (self.q[i], self.q[j]);
        let (m0, m1) = (self.dq[i] * step, self.dq[j] * step);
        let s2 = s * s;
        let s3 = s2 * s;
        let q = (2.0 * s3 - 3.0 * s2 + 1.0) * q0
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * q1
            + (s3 - s2) * m1;
        let dq = ((6.0 * s2 - 6.0 * s) * q0
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (-6.0 * s2 + 6.0 * s) * q1
            + (3.0 * s2 - 2.0 * s) * m1)
            / step;
        let ddq = (1.0 - s) * self.ddq[i] + s * self.ddq[j];
        (q, dq, ddq)
    }

    /// Phases (rad) of the minimum and the maximum of `q` on the grid.
    pub fn argmin_argmax(&self) -> (f64, f64) {
        let n = self.q.len();
        let step = 2.0 * PI / n as f64;
        let (mut imin, mut imax) = (0, 0);
        for k in 0..n {
            if self.q[k] < self.q[imin] {
                imin = k;
            }
            if self.q[k] > self.q[imax] {
                imax = k;
            }
        }
        (imin as f64 * step, imax as f64 * step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_input_is_named() {
        let e = Rhythmic::new(vec![0.0; 5], -1.0, 0.0, 1.0).unwrap_err();
        assert!(matches!(e, Error::InvalidArgument { name: "tau", .. }));
        let e = Rhythmic::new(vec![], 1.0, 0.0, 1.0).unwrap_err();
        assert!(matches!(
            e,
            Error::InvalidArgument {
                name: "weights",
                ..
            }
        ));
        let p = Rhythmic::new(vec![0.0; 5], 1.0, 0.0, 1.0).unwrap();
        let e = p.rollout(0.0, 0.0, 0.0, 0.0, 10, 1).unwrap_err();
        assert!(matches!(e, Error::InvalidArgument { name: "dt", .. }));
    }

    #[test]
    fn zero_weights_converge_to_the_baseline() {
        let p = Rhythmic::new(vec![0.0; 5], 1.0, 0.3, 1.0).unwrap();
        let ro = p.rollout(1.0, 0.0, 0.0, 0.01, 500, 2).unwrap();
        assert!((ro.q[499] - 0.3).abs() < 1e-8);
    }
}
