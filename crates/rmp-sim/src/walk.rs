//! A walking episode of the biped under the RMP tracking controller.
//!
//! The episode starts on the references at the beginning of a left stance (`theta1 = theta_a`,
//! swing leg and torso on their references, `y' = 0`) with stance-leg speed `theta1_dot0`, and
//! integrates the swing phase by RK4 with step `dt`. An impact happens when the swing foot
//! crosses the ground from above, ahead of the stance foot, after mid-stance (`s > mid_stance`)
//! and after having been above the ground since mid-stance: the straight-legged model cannot
//! avoid touching the ground when the legs pass each other, and that scuffing is ignored, as
//! usual for this model. The crossing time is found by bisection of the RK4 step. The episode
//! ends after `max_steps` impacts, or with a fall: hip lower than `min_hip_height`, torso
//! beyond `max_torso` from the vertical, the stance leg stopping or turning back
//! (`theta1' <= 0`: the phase would run backwards), a step longer than `max_step_time`, an
//! impact that does not lift the trailing foot (invalid for the rigid model), or a
//! non-finite state.

use crate::biped::BipedParams;
use crate::controller::Controller;
use crate::{Error, Result};
use nalgebra::{Vector2, Vector3};

/// Settings of an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct WalkConfig {
    /// Steps (impacts) after which the episode stops successfully.
    pub max_steps: usize,
    /// RK4 step (s).
    pub dt: f64,
    /// Initial stance-leg angular velocity (rad/s), > 0.
    pub theta1_dot0: f64,
    /// A step lasting longer than this is a fall (s).
    pub max_step_time: f64,
    /// A hip lower than this is a fall (m).
    pub min_hip_height: f64,
    /// A torso further than this from the vertical is a fall (rad).
    pub max_torso: f64,
    /// Step progress after which a swing-foot touchdown counts as an impact.
    pub mid_stance: f64,
    /// Keep every `record_every`-th integration step in the recording (>= 1).
    pub record_every: usize,
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            max_steps: 30,
            dt: 1e-3,
            theta1_dot0: 1.0,
            max_step_time: 3.0,
            min_hip_height: 0.7,
            max_torso: 80f64.to_radians(),
            mid_stance: 0.75,
            record_every: 10,
        }
    }
}

/// The outcome and the recording of an episode.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WalkResult {
    /// Completed steps (valid impacts).
    pub steps: usize,
    /// Whether the episode ended with a fall.
    pub fell: bool,
    /// Why the episode ended (`"max_steps"` or the fall criterion).
    pub reason: String,
    /// Simulated time (s).
    pub duration: f64,
    /// Final hip x position (m) from the first stance foot.
    pub distance: f64,
    /// Duration (s) of each completed step.
    pub step_times: Vec<f64>,
    /// Length (m) of each completed step (swing-foot x at impact).
    pub step_lengths: Vec<f64>,
    /// Stance-leg speed `theta1'` (rad/s) just after each impact.
    pub post_impact_speed: Vec<f64>,
    /// Largest absolute hip torque (N m) over the episode.
    pub max_torque: f64,
    /// Recorded times (s).
    pub t: Vec<f64>,
    /// Recorded `(theta1, theta2, theta3)` (rad) in the current labels.
    pub q: Vec<[f64; 3]>,
    /// Recorded physical angles `(left leg, right leg, torso)` (rad).
    pub q_physical: Vec<[f64; 3]>,
    /// Recorded references of the physical channels at the current phase (rad); the stance
    /// leg's entry is its own primitive at the phase.
    pub q_reference: Vec<[f64; 3]>,
    /// Recorded torques `(u1, u2)` (N m).
    pub u: Vec<[f64; 2]>,
    /// Recorded stick figure in world coordinates (m): stance foot, hip, torso mass, swing
    /// foot, as `(x, y)` pairs.
    pub points: Vec<[f64; 8]>,
    /// Recorded stance side (`true` = left).
    pub stance_left: Vec<bool>,
}

fn fall(res: &mut WalkResult, why: &str) {
    res.fell = true;
    res.reason = why.to_string();
}

/// Run one episode.
pub fn walk(params: &BipedParams, ctrl: &Controller, cfg: &WalkConfig) -> Result<WalkResult> {
    params.validate()?;
    for (name, v) in [
        ("dt", cfg.dt),
        ("theta1_dot0", cfg.theta1_dot0),
        ("max_step_time", cfg.max_step_time),
        ("max_torso", cfg.max_torso),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                name,
                format!("must be finite and > 0, got {v}"),
            ));
        }
    }
    if !(cfg.min_hip_height.is_finite()) {
        return Err(Error::invalid(
            "min_hip_height",
            format!("must be finite, got {}", cfg.min_hip_height),
        ));
    }
    if !(cfg.mid_stance.is_finite() && (0.0..1.0).contains(&cfg.mid_stance)) {
        return Err(Error::invalid(
            "mid_stance",
            format!("must be in [0, 1), got {}", cfg.mid_stance),
        ));
    }
    if cfg.record_every == 0 {
        return Err(Error::invalid("record_every", "must be >= 1, got 0"));
    }
    let refs = &ctrl.refs;
    let mut stance_left = true;
    let ph = *refs.phase(true);
    let th1 = ph.theta_a;
    let (r0, _) = refs.evaluate(true, th1);
    let w = cfg.theta1_dot0;
    let mut q = Vector3::new(th1, r0[0].0, r0[1].0);
    let mut qd = Vector3::new(w, r0[0].1 * w, r0[1].1 * w);
    let mut foot_x = 0.0;
    let mut t = 0.0;
    let mut t_step = 0.0;
    let mut res = WalkResult::default();
    let mut k: usize = 0;
    let mut above_since_mid = false;

    let record = |res: &mut WalkResult,
                  t: f64,
                  q: &Vector3<f64>,
                  u: &Vector2<f64>,
                  foot_x: f64,
                  left: bool| {
        let pts = params.points(q);
        let (rr, phi) = refs.evaluate(left, q[0]);
        let stance_ref = refs.tables[if left { 0 } else { 1 }].eval(phi).0;
        let (l, r) = if left { (q[0], q[1]) } else { (q[1], q[0]) };
        let (lr, rrf) = if left {
            (stance_ref, rr[0].0)
        } else {
            (rr[0].0, stance_ref)
        };
        res.t.push(t);
        res.q.push([q[0], q[1], q[2]]);
        res.q_physical.push([l, r, q[2]]);
        res.q_reference.push([lr, rrf, rr[1].0]);
        res.u.push([u[0], u[1]]);
        res.points.push([
            foot_x,
            0.0,
            foot_x + pts[1].x,
            pts[1].y,
            foot_x + pts[2].x,
            pts[2].y,
            foot_x + pts[4].x,
            pts[4].y,
        ]);
        res.stance_left.push(left);
    };

    loop {
        let u = ctrl.torque(params, stance_left, &q, &qd)?;
        res.max_torque = res.max_torque.max(u[0].abs()).max(u[1].abs());
        if k.is_multiple_of(cfg.record_every) {
            record(&mut res, t, &q, &u, foot_x, stance_left);
        }
        k += 1;
        let step = |q: &Vector3<f64>, qd: &Vector3<f64>, h: f64| {
            params.rk4_step(q, qd, h, |q, v| ctrl.torque(params, stance_left, q, v))
        };
        let (qn, qdn) = step(&q, &qd, cfg.dt)?;
        if !(qn.iter().chain(qdn.iter()).all(|v| v.is_finite())) {
            fall(&mut res, "non-finite state");
            break;
        }
        let h_old = params.swing_foot(&q).y;
        let foot_new = params.swing_foot(&qn);
        let s_new = refs.progress(stance_left, qn[0]);
        let past_mid = s_new > cfg.mid_stance;
        if past_mid && foot_new.y > 0.0 {
            above_since_mid = true;
        }
        if past_mid && above_since_mid && h_old > 0.0 && foot_new.y <= 0.0 && foot_new.x > 0.0 {
            // Bisection of the step for the touchdown instant.
            let (mut lo, mut hi) = (0.0, cfg.dt);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                let (qm, _) = step(&q, &qd, mid)?;
                if params.swing_foot(&qm).y > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let (qi, qdi) = step(&q, &qd, hi)?;
            t += hi;
            t_step += hi;
            let imp = params.impact(&qi, &qdi)?;
            let sf = params.swing_foot(&qi);
            if imp.qe_dot[4] < 0.0 || imp.impulse.y <= 0.0 {
                q = qi;
                fall(
                    &mut res,
                    "invalid impact (the trailing foot does not lift off)",
                );
                break;
            }
            res.steps += 1;
            res.step_times.push(t_step);
            res.step_lengths.push(sf.x);
            res.post_impact_speed.push(imp.qd[0]);
            foot_x += sf.x;
            q = imp.q;
            qd = imp.qd;
            stance_left = !stance_left;
            t_step = 0.0;
            above_since_mid = false;
            if res.steps >= cfg.max_steps {
                res.reason = "max_steps".into();
                break;
            }
            continue;
        }
        q = qn;
        qd = qdn;
        t += cfg.dt;
        t_step += cfg.dt;
        let hip = params.points(&q)[1];
        if hip.y < cfg.min_hip_height {
            fall(&mut res, "hip below min_hip_height");
            break;
        }
        if q[2].abs() > cfg.max_torso {
            fall(&mut res, "torso beyond max_torso");
            break;
        }
        if qd[0] <= 0.0 {
            fall(&mut res, "stance leg stopped (theta1' <= 0)");
            break;
        }
        if t_step > cfg.max_step_time {
            fall(&mut res, "step longer than max_step_time");
            break;
        }
    }
    let u = ctrl
        .torque(params, stance_left, &q, &qd)
        .unwrap_or_else(|_| Vector2::zeros());
    record(&mut res, t, &q, &u, foot_x, stance_left);
    res.duration = t;
    res.distance = foot_x + params.points(&q)[1].x;
    Ok(res)
}
