//! The three-link biped: dynamics against the Lagrangian, energy conservation, the impact map.

use bo_core::rng::Rng;
use nalgebra::{SVector, Vector2, Vector3};
use rmp_sim::biped::{BipedParams, input_matrix};

fn random_state(rng: &mut Rng) -> (Vector3<f64>, Vector3<f64>) {
    let q = Vector3::new(
        rng.uniform_in(-0.4, 0.4),
        rng.uniform_in(-0.4, 0.4),
        rng.uniform_in(-0.6, 0.6),
    );
    let qd = Vector3::new(
        rng.uniform_in(-2.0, 2.0),
        rng.uniform_in(-2.0, 2.0),
        rng.uniform_in(-2.0, 2.0),
    );
    (q, qd)
}

/// The Lagrangian from the point positions only (velocities by central differences), an
/// independent formulation of the model.
fn lagrangian(p: &BipedParams, q: &Vector3<f64>, qd: &Vector3<f64>) -> f64 {
    let masses = [p.m, p.mh, p.mt, p.m];
    let eps = 1e-6;
    let a = p.points(&(q + eps * qd));
    let b = p.points(&(q - eps * qd));
    let c = p.points(q);
    (0..4)
        .map(|i| {
            let v = (a[i] - b[i]) / (2.0 * eps);
            0.5 * masses[i] * v.norm_squared() - masses[i] * p.g * c[i].y
        })
        .sum()
}

#[test]
fn dynamics_satisfy_euler_lagrange_by_finite_differences() {
    let p = BipedParams::default();
    let mut rng = Rng::new(2);
    for _ in 0..5 {
        let (q, qd) = random_state(&mut rng);
        let u = Vector2::new(rng.uniform_in(-50.0, 50.0), rng.uniform_in(-50.0, 50.0));
        let qdd = p.accel(&q, &qd, &u).unwrap();
        let h = 1e-4;
        let e = |k: usize| {
            let mut v = Vector3::zeros();
            v[k] = 1.0;
            v
        };
        // dL/dqd_k as a function of (q, qd), by central differences.
        let dl_dqd = |q: &Vector3<f64>, qd: &Vector3<f64>, k: usize| {
            (lagrangian(&p, q, &(qd + h * e(k))) - lagrangian(&p, q, &(qd - h * e(k)))) / (2.0 * h)
        };
        // d/dt dL/dqd along (q + t qd + t^2/2 qdd, qd + t qdd).
        let dt = 1e-4;
        let bu = input_matrix() * u;
        for k in 0..3 {
            let fwd = dl_dqd(&(q + dt * qd + 0.5 * dt * dt * qdd), &(qd + dt * qdd), k);
            let bwd = dl_dqd(&(q - dt * qd + 0.5 * dt * dt * qdd), &(qd - dt * qdd), k);
            let ddt = (fwd - bwd) / (2.0 * dt);
            let dl_dq = (lagrangian(&p, &(q + h * e(k)), &qd)
                - lagrangian(&p, &(q - h * e(k)), &qd))
                / (2.0 * h);
            let residual = ddt - dl_dq - bu[k];
            assert!(
                residual.abs() < 1e-2 * (1.0 + bu[k].abs()),
                "k {k}: residual {residual}"
            );
        }
    }
}

fn drift(p: &BipedParams, h: f64) -> f64 {
    let (mut q, mut qd) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.5, -1.0, 0.8));
    let e0 = p.energy(&q, &qd);
    let steps = (0.5 / h).round() as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        let (a, b) = p.rk4_step(&q, &qd, h, |_, _| Ok(Vector2::zeros())).unwrap();
        q = a;
        qd = b;
        worst = worst.max((p.energy(&q, &qd) - e0).abs());
    }
    worst
}

#[test]
fn unforced_swing_phase_conserves_energy_to_rk4_accuracy() {
    let p = BipedParams::default();
    let (d1, d2) = (drift(&p, 4e-3), drift(&p, 2e-3));
    assert!(d1 < 1e-4, "drift {d1} J");
    // Fourth order: halving the step divides the error by about 16.
    let ratio = d1 / d2;
    assert!(ratio > 10.0 && ratio < 24.0, "ratio {ratio} ({d1}, {d2})");
}

#[test]
fn impact_conserves_angular_momentum_about_the_contact_point() {
    let p = BipedParams::default();
    let mut rng = Rng::new(4);
    for _ in 0..5 {
        let th = rng.uniform_in(0.05, 0.35);
        let q = Vector3::new(th, -th, rng.uniform_in(-0.5, 0.6));
        let qd = Vector3::new(
            rng.uniform_in(0.5, 2.0),
            rng.uniform_in(-2.0, 2.0),
            rng.uniform_in(-1.0, 1.0),
        );
        let contact = p.swing_foot(&q);
        assert!(contact.y.abs() < 1e-12);
        let before = SVector::<f64, 5>::new(qd[0], qd[1], qd[2], 0.0, 0.0);
        let imp = p.impact(&q, &qd).unwrap();
        let h0 = p.angular_momentum(&q, &before, &contact);
        let h1 = p.angular_momentum(&q, &imp.qe_dot, &contact);
        assert!((h0 - h1).abs() < 1e-9 * (1.0 + h0.abs()), "{h0} vs {h1}");
        // The new stance foot (the old swing foot) is at rest after the impact.
        let mut qe = imp.qe_dot;
        let foot_vel = {
            let eps = 1e-7;
            let dq = Vector3::new(qe[0], qe[1], qe[2]);
            (p.swing_foot(&(q + eps * dq)) - p.swing_foot(&(q - eps * dq))) / (2.0 * eps)
                + Vector2::new(qe[3], qe[4])
        };
        assert!(foot_vel.norm() < 1e-6, "{foot_vel}");
        // Relabelling: the new stance leg is the old swing leg.
        assert_eq!(imp.q, Vector3::new(q[1], q[0], q[2]));
        qe[0] = 0.0;
        assert_eq!(imp.qd[0], imp.qe_dot[1]);
        // A rigid impact loses energy.
        let e_before = 0.5 * before.dot(&(p.mass_matrix_ext(&q) * before));
        let e_after = 0.5 * imp.qe_dot.dot(&(p.mass_matrix_ext(&q) * imp.qe_dot));
        assert!(e_after <= e_before + 1e-9);
    }
}

#[test]
fn bad_parameters_are_named() {
    let p = BipedParams {
        mh: -1.0,
        ..Default::default()
    };
    let e = p.validate().unwrap_err();
    assert!(format!("{e}").contains("mh"));
}
