//! The biped walks on primitives fitted to the paper's demonstration, and the controller
//! tracks its outputs.

use nalgebra::Vector3;
use rmp_sim::biped::BipedParams;
use rmp_sim::controller::{Controller, References};
use rmp_sim::demo::{DemoConfig, make_demonstration};
use rmp_sim::frequency::{amplitude_scale, analyze};
use rmp_sim::lwr::{FitSpec, fit_least_squares};
use rmp_sim::primitive::{DEFAULT_ALPHA_Z, Rhythmic, default_width};
use rmp_sim::walk::{WalkConfig, walk};

fn controller() -> Controller {
    let cfg = DemoConfig::default();
    let d = make_demonstration(&cfg, 0).unwrap();
    let sp = analyze(&d.noisy, cfg.dt).unwrap();
    let prims: Vec<Rhythmic> = (0..3)
        .map(|c| {
            let r = amplitude_scale(sp.amplitude[c]);
            let spec = FitSpec {
                n_basis: 5,
                tau: sp.period,
                g: sp.baseline[c],
                r,
                alpha_z: DEFAULT_ALPHA_Z,
                beta_z: DEFAULT_ALPHA_Z / 4.0,
                h: default_width(5),
                phi0: 0.0,
            };
            let w = fit_least_squares(&d.noisy[c], cfg.dt, &spec).unwrap();
            Rhythmic::new(w, sp.period, sp.baseline[c], r).unwrap()
        })
        .collect();
    let refs = References::from_primitives(&prims[0], &prims[1], &prims[2], 512, 6).unwrap();
    Controller::new(refs, 1600.0, 80.0).unwrap()
}

#[test]
fn walks_ten_steps_without_falling() {
    let ctrl = controller();
    let cfg = WalkConfig {
        max_steps: 10,
        ..Default::default()
    };
    let res = walk(&BipedParams::default(), &ctrl, &cfg).unwrap();
    assert_eq!(res.steps, 10, "{}", res.reason);
    assert!(!res.fell);
    assert!(res.distance > 2.0, "distance {}", res.distance);
    // Legs alternate: the recorded stance side changes at every step.
    let changes = res.stance_left.windows(2).filter(|w| w[0] != w[1]).count();
    assert_eq!(changes, 10);
}

#[test]
fn computed_torque_zeroes_the_output_acceleration_error() {
    // With the torque of the controller, y'' = -kp y - kd y' exactly (checked by finite
    // differences of y along the closed-loop flow).
    let ctrl = controller();
    let p = BipedParams::default();
    let q = Vector3::new(-0.05, 0.1, 0.55);
    let qd = Vector3::new(1.2, -0.8, 0.3);
    let (y, yd) = ctrl.outputs(true, &q, &qd);
    let h = 1e-5;
    let flow = |s: f64| {
        let (q1, qd1) = p
            .rk4_step(&q, &qd, s, |a, b| ctrl.torque(&p, true, a, b))
            .unwrap();
        ctrl.outputs(true, &q1, &qd1).1
    };
    let ydd = (flow(h) - flow(-h)) / (2.0 * h);
    let want = -ctrl.kp * y - ctrl.kd * yd;
    assert!(
        (ydd - want).norm() < 1e-3 * (1.0 + want.norm()),
        "{ydd} vs {want}"
    );
}
