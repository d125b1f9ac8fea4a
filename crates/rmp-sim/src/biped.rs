//! The three-link planar biped with torso of Grizzle, Abba & Plestan (2001) and Westervelt et
//! al., "Feedback Control of Dynamic Bipedal Robot Locomotion" (2007), Section 3.
//!
//! Two legs of length `r` with a point mass `m` at their midpoints, a point mass `M_h` at the
//! hip, a torso of length `L` with a point mass `M_t` at its end, point feet. Coordinates
//! `q = (theta1, theta2, theta3)`: absolute angles (rad) from the vertical of the stance leg,
//! the swing leg and the torso, positive clockwise when walking towards `+x`, i.e. a leg angle
//! is positive when its hip is ahead of its foot and the torso angle is positive when the torso
//! leans forward. With the stance foot at `(x0, y0)`:
//! hip `= foot + r (sin theta1, cos theta1)`, swing foot `= hip - r (sin theta2, cos theta2)`,
//! torso mass `= hip + L (sin theta3, cos theta3)`.
//!
//! Swing phase (stance foot pinned): `D(q) q'' + C(q, q') q' + G(q) = B u`, derived for point
//! masses as `sum_i m_i J_i^T (J_i q'' + J_i' q') + G = B u` (d'Alembert; equivalent to
//! Lagrange's equations), with `u = (u1, u2)` (N m) the hip torques between the torso and the
//! stance leg and between the torso and the swing leg: `B = [[-1, 0], [0, -1], [1, 1]]`.
//!
//! Impact (5 DOF: `q`, stance-foot position): rigid, instantaneous, the swing foot's velocity
//! becomes zero and the old stance foot lifts off; then the legs swap labels.

use crate::{Error, Result};
use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

/// Physical parameters (SI units). Defaults are those of Westervelt et al. (2007).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BipedParams {
    /// Leg length `r` (m).
    pub r: f64,
    /// Leg mass `m` (kg), at the leg's midpoint.
    pub m: f64,
    /// Hip mass `M_h` (kg).
    pub mh: f64,
    /// Torso mass `M_t` (kg), at distance `L` from the hip.
    pub mt: f64,
    /// Torso length `L` (m).
    pub l: f64,
    /// Gravity (m/s^2).
    pub g: f64,
}

impl Default for BipedParams {
    fn default() -> Self {
        BipedParams {
            r: 1.0,
            m: 5.0,
            mh: 15.0,
            mt: 10.0,
            l: 0.5,
            g: 9.81,
        }
    }
}

/// What the impact map returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactResult {
    /// Post-impact coordinates, relabelled (the old swing leg is the new stance leg).
    pub q: Vector3<f64>,
    /// Post-impact velocities, relabelled.
    pub qd: Vector3<f64>,
    /// Post-impact velocity of all 5 extended coordinates before relabelling:
    /// `(theta1', theta2', theta3', x0', y0')` of the old labels.
    pub qe_dot: SVector<f64, 5>,
    /// Impulse (N s) on the swing foot, `(Fx, Fy)`; valid impacts have `Fy > 0`.
    pub impulse: Vector2<f64>,
}

/// The coefficients `a_k` of the points `foot + sum_k a_k (sin theta_k, cos theta_k)`.
fn coefficients(p: &BipedParams) -> [([f64; 3], f64); 4] {
    [
        ([0.5 * p.r, 0.0, 0.0], p.m),
        ([p.r, 0.0, 0.0], p.mh),
        ([p.r, 0.0, p.l], p.mt),
        ([p.r, -0.5 * p.r, 0.0], p.m),
    ]
}

const SWING_FOOT: fn(&BipedParams) -> [f64; 3] = |p| [p.r, -p.r, 0.0];

fn point(a: &[f64; 3], q: &Vector3<f64>) -> Vector2<f64> {
    let mut v = Vector2::zeros();
    for k in 0..3 {
        v += a[k] * Vector2::new(q[k].sin(), q[k].cos());
    }
    v
}

/// Jacobian (2 x 5) of a point in the extended coordinates.
fn jacobian_ext(a: &[f64; 3], q: &Vector3<f64>) -> SMatrix<f64, 2, 5> {
    let mut j = SMatrix::<f64, 2, 5>::zeros();
    for k in 0..3 {
        j[(0, k)] = a[k] * q[k].cos();
        j[(1, k)] = -a[k] * q[k].sin();
    }
    j[(0, 3)] = 1.0;
    j[(1, 4)] = 1.0;
    j
}

/// Input matrix `B` (3 x 2).
pub fn input_matrix() -> SMatrix<f64, 3, 2> {
    SMatrix::<f64, 3, 2>::new(-1.0, 0.0, 0.0, -1.0, 1.0, 1.0)
}

impl BipedParams {
    /// Check that every parameter is finite and positive.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("r", self.r),
            ("m", self.m),
            ("mh", self.mh),
            ("mt", self.mt),
            ("l", self.l),
            ("g", self.g),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Positions (m) relative to the stance foot of: stance-leg mass, hip, torso mass,
    /// swing-leg mass, swing foot.
    pub fn points(&self, q: &Vector3<f64>) -> [Vector2<f64>; 5] {
        let c = coefficients(self);
        [
            point(&c[0].0, q),
            point(&c[1].0, q),
            point(&c[2].0, q),
            point(&c[3].0, q),
            point(&SWING_FOOT(self), q),
        ]
    }

    /// Swing-foot position relative to the stance foot (m).
    pub fn swing_foot(&self, q: &Vector3<f64>) -> Vector2<f64> {
        point(&SWING_FOOT(self), q)
    }

    /// Mass matrix `D(q)` (3 x 3, kg m^2): `D_kl = sum_i m_i a_ik a_il cos(theta_k - theta_l)`.
    pub fn mass_matrix(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let mut d = Matrix3::zeros();
        for (a, m) in coefficients(self) {
            for k in 0..3 {
                for l in 0..3 {
                    d[(k, l)] += m * a[k] * a[l] * (q[k] - q[l]).cos();
                }
            }
        }
        d
    }

    /// `C(q, q') q' + G(q)` (N m).
    pub fn bias(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Vector3<f64> {
        let mut h = Vector3::zeros();
        for (a, m) in coefficients(self) {
            for k in 0..3 {
                for l in 0..3 {
                    h[k] -= m * a[k] * a[l] * qd[l] * qd[l] * (q[l] - q[k]).sin();
                }
                h[k] -= m * self.g * a[k] * q[k].sin();
            }
        }
        h
    }

    /// Swing-phase accelerations `q''` (rad/s^2) under hip torques `u` (N m).
    pub fn accel(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        u: &Vector2<f64>,
    ) -> Result<Vector3<f64>> {
        let rhs = input_matrix() * u - self.bias(q, qd);
        self.mass_matrix(q)
            .cholesky()
            .map(|c| c.solve(&rhs))
            .ok_or(Error::NotPositiveDefinite { max_jitter: 0.0 })
    }

    /// Total energy `T + V` (J) with the stance foot pinned at height 0.
    pub fn energy(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> f64 {
        let t = 0.5 * qd.dot(&(self.mass_matrix(q) * qd));
        let v: f64 = coefficients(self)
            .iter()
            .map(|(a, m)| m * self.g * point(a, q).y)
            .sum();
        t + v
    }

    /// Extended mass matrix (5 x 5) in `(theta1, theta2, theta3, x0, y0)`.
    pub fn mass_matrix_ext(&self, q: &Vector3<f64>) -> SMatrix<f64, 5, 5> {
        let mut d = SMatrix::<f64, 5, 5>::zeros();
        for (a, m) in coefficients(self) {
            let j = jacobian_ext(&a, q);
            d += m * j.transpose() * j;
        }
        d
    }

    /// Angular momentum (kg m^2/s, counter-clockwise positive) about `about` (relative to the
    /// stance foot) for extended velocities `qe_dot = (q', x0', y0')`.
    pub fn angular_momentum(
        &self,
        q: &Vector3<f64>,
        qe_dot: &SVector<f64, 5>,
        about: &Vector2<f64>,
    ) -> f64 {
        coefficients(self)
            .iter()
            .map(|(a, m)| {
                let rel = point(a, q) - about;
                let v = jacobian_ext(a, q) * qe_dot;
                m * (rel.x * v.y - rel.y * v.x)
            })
            .sum()
    }

    /// The rigid impact of the swing foot (stance foot pinned before it), with leg relabelling.
    pub fn impact(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Result<ImpactResult> {
        if !(q.iter().chain(qd.iter()).all(|v| v.is_finite())) {
            return Err(Error::invalid("q", "state must be finite"));
        }
        let de = self.mass_matrix_ext(q);
        let e = jacobian_ext(&SWING_FOOT(self), q);
        let mut a = SMatrix::<f64, 7, 7>::zeros();
        a.fixed_view_mut::<5, 5>(0, 0).copy_from(&de);
        a.fixed_view_mut::<5, 2>(0, 5).copy_from(&(-e.transpose()));
        a.fixed_view_mut::<2, 5>(5, 0).copy_from(&e);
        let vminus = SVector::<f64, 5>::new(qd[0], qd[1], qd[2], 0.0, 0.0);
        let mut b = SVector::<f64, 7>::zeros();
        b.fixed_rows_mut::<5>(0).copy_from(&(de * vminus));
        let x = a.lu().solve(&b).ok_or_else(|| Error::NonFinite {
            what: "impact map (singular system)".into(),
        })?;
        let qe_dot = x.fixed_rows::<5>(0).into_owned();
        Ok(ImpactResult {
            q: Vector3::new(q[1], q[0], q[2]),
            qd: Vector3::new(qe_dot[1], qe_dot[0], qe_dot[2]),
            qe_dot,
            impulse: Vector2::new(x[5], x[6]),
        })
    }

    /// One classical RK4 step of the swing phase with the torque law `u(q, q')`.
    pub fn rk4_step<F>(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        h: f64,
        mut u: F,
    ) -> Result<(Vector3<f64>, Vector3<f64>)>
    where
        F: FnMut(&Vector3<f64>, &Vector3<f64>) -> Result<Vector2<f64>>,
    {
        let mut f = |q: &Vector3<f64>, v: &Vector3<f64>| -> Result<Vector3<f64>> {
            let uu = u(q, v)?;
            self.accel(q, v, &uu)
        };
        let a1 = f(q, qd)?;
        let (q2, v2) = (q + 0.5 * h * qd, qd + 0.5 * h * a1);
        let a2 = f(&q2, &v2)?;
        let (q3, v3) = (q + 0.5 * h * v2, qd + 0.5 * h * a2);
        let a3 = f(&q3, &v3)?;
        let (q4, v4) = (q + h * v3, qd + h * a3);
        let a4 = f(&q4, &v4)?;
        let qn = q + h / 6.0 * (qd + 2.0 * v2 + 2.0 * v3 + v4);
        let vn = qd + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        Ok((qn, vn))
    }
}
