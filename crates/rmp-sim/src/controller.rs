//! Tracking controller of the two hip torques on RMP references (input-output linearization).
//!
//! The robot is under-actuated (3 angles, 2 torques), so only two outputs can be imposed:
//! the swing-leg angle and the torso angle. A pure clock (`phi = 2 pi t / tau`) would leave the
//! unactuated stance leg free to drift out of step with its reference, so the reference phase
//! is driven by the stance-leg angle instead (the virtual-constraint approach of Grizzle et al.
//! 2001 / Westervelt et al. 2007): during a step the stance leg's own primitive rises from its
//! minimum to its maximum; `theta1` is mapped linearly onto that phase interval,
//! `phi(theta1) = phi_min + (theta1 - q_min) (phi_max - phi_min) / (q_max - q_min)`, and the
//! outputs are `y = (theta2 - R_swing(phi), theta3 - R_torso(phi))`, where `R_swing` is the
//! primitive of the physical leg that is swinging. The torques solve
//! `y'' = -kp y - kd y'` exactly (computed torque on the outputs).

use crate::biped::{BipedParams, input_matrix};
use crate::primitive::{CycleTable, Rhythmic};
use crate::{Error, Result};
use nalgebra::{Matrix2, SMatrix, Vector2, Vector3};
use std::f64::consts::PI;

/// Phase map of one step: `phi = phi_a + c (theta1 - theta_a)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepPhase {
    /// Phase (rad) at the start of the step (the stance primitive's minimum).
    pub phi_a: f64,
    /// Stance-leg angle (rad) at the start of the step.
    pub theta_a: f64,
    /// Stance-leg angle (rad) at the end of the step (the stance primitive's maximum).
    pub theta_b: f64,
    /// `dphi / dtheta1` (rad/rad), > 0.
    pub c: f64,
}

/// The three steady-state reference cycles, physical order: left leg, right leg, torso.
#[derive(Debug, Clone, PartialEq)]
pub struct References {
    /// One table per channel `[left, right, torso]`.
    pub tables: [CycleTable; 3],
    /// Phase maps for a left stance (`[0]`) and a right stance (`[1]`).
    pub phases: [StepPhase; 2],
}

fn step_phase(t: &CycleTable, name: &'static str) -> Result<StepPhase> {
    let (pmin, pmax) = t.argmin_argmax();
    let (qa, qb) = (t.eval(pmin).0, t.eval(pmax).0);
    if qb - qa <= 1e-3 || qb.is_nan() || qa.is_nan() {
        return Err(Error::invalid(
            name,
            format!(
                "leg primitive must swing by more than 1e-3 rad, got {} rad",
                qb - qa
            ),
        ));
    }
    let dphi = (pmax - pmin).rem_euclid(2.0 * PI);
    Ok(StepPhase {
        phi_a: pmin,
        theta_a: qa,
        theta_b: qb,
        c: dphi / (qb - qa),
    })
}

impl References {
    /// Tabulate the limit cycles of the three primitives (`n_grid` phases, after
    /// `settle_cycles` cycles).
    pub fn from_primitives(
        left: &Rhythmic,
        right: &Rhythmic,
        torso: &Rhythmic,
        n_grid: usize,
        settle_cycles: usize,
    ) -> Result<Self> {
        let tables = [
            CycleTable::from_primitive(left, n_grid, settle_cycles)?,
            CycleTable::from_primitive(right, n_grid, settle_cycles)?,
            CycleTable::from_primitive(torso, n_grid, settle_cycles)?,
        ];
        let phases = [
            step_phase(&tables[0], "left")?,
            step_phase(&tables[1], "right")?,
        ];
        Ok(References { tables, phases })
    }

    /// Phase map of a step on the left (`true`) or right leg.
    pub fn phase(&self, stance_left: bool) -> &StepPhase {
        &self.phases[if stance_left { 0 } else { 1 }]
    }

    /// Step progress `s = (theta1 - theta_a) / (theta_b - theta_a)` (0 at the start, 1 at the end).
    pub fn progress(&self, stance_left: bool, theta1: f64) -> f64 {
        let p = self.phase(stance_left);
        (theta1 - p.theta_a) / (p.theta_b - p.theta_a)
    }

    /// The swing and torso references at stance angle `theta1`: per output
    /// `(value, d/dtheta1, d2/dtheta1^2)`, and the phase (rad).
    pub fn evaluate(&self, stance_left: bool, theta1: f64) -> ([(f64, f64, f64); 2], f64) {
        let p = self.phase(stance_left);
        let phi = p.phi_a + p.c * (theta1 - p.theta_a);
        let swing = &self.tables[if stance_left { 1 } else { 0 }];
        let mut out = [(0.0, 0.0, 0.0); 2];
        for (o, t) in out.iter_mut().zip([swing, &self.tables[2]]) {
            let (q, dq, ddq) = t.eval(phi);
            *o = (q, dq * p.c, ddq * p.c * p.c);
        }
        (out, phi)
    }
}

/// Computed-torque controller on the outputs `y` (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The references.
    pub refs: References,
    /// Proportional gain (1/s^2) of the output error dynamics.
    pub kp: f64,
    /// Derivative gain (1/s).
    pub kd: f64,
}

impl Controller {
    /// A controller with the given gains (finite, >= 0).
    pub fn new(refs: References, kp: f64, kd: f64) -> Result<Self> {
        for (name, v) in [("kp", kp), ("kd", kd)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        Ok(Controller { refs, kp, kd })
    }

    /// Outputs `y` (rad) and `y'` (rad/s).
    pub fn outputs(
        &self,
        stance_left: bool,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
    ) -> (Vector2<f64>, Vector2<f64>) {
        let (r, _) = self.refs.evaluate(stance_left, q[0]);
        let y = Vector2::new(q[1] - r[0].0, q[2] - r[1].0);
        let yd = Vector2::new(qd[1] - r[0].1 * qd[0], qd[2] - r[1].1 * qd[0]);
        (y, yd)
    }

    /// Hip torques `u` (N m) for the state `(q, q')` of a step on the given leg.
    pub fn torque(
        &self,
        params: &BipedParams,
        stance_left: bool,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
    ) -> Result<Vector2<f64>> {
        let (r, _) = self.refs.evaluate(stance_left, q[0]);
        let h = SMatrix::<f64, 2, 3>::new(-r[0].1, 1.0, 0.0, -r[1].1, 0.0, 1.0);
        let y = Vector2::new(q[1] - r[0].0, q[2] - r[1].0);
        let yd = h * qd;
        let curv = Vector2::new(-r[0].2, -r[1].2) * (qd[0] * qd[0]);
        let chol = params
            .mass_matrix(q)
            .cholesky()
            .ok_or(Error::NotPositiveDefinite { max_jitter: 0.0 })?;
        let dinv_b = chol.solve(&input_matrix());
        let dinv_bias = chol.solve(&params.bias(q, qd));
        let a: Matrix2<f64> = h * dinv_b;
        let v = -self.kp * y - self.kd * yd;
        let rhs = v - curv + h * dinv_bias;
        a.lu().solve(&rhs).ok_or_else(|| Error::NonFinite {
            what: "decoupling matrix of the controller is singular".into(),
        })
    }
}
