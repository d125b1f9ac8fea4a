//! Rhythmic primitives: limit cycle, the LWR / least-squares fits, frequency analysis.

use bo_core::rng::Rng;
use rmp_sim::frequency::analyze;
use rmp_sim::lwr::{FitSpec, fit_least_squares, fit_lwr};
use rmp_sim::primitive::{Rhythmic, default_width};
use std::f64::consts::PI;

fn random_primitive(seed: u64) -> Rhythmic {
    let mut rng = Rng::new(seed);
    let w: Vec<f64> = (0..5).map(|_| rng.uniform_in(-100.0, 100.0)).collect();
    Rhythmic::new(w, 1.1, 0.2, 0.15).unwrap()
}

#[test]
fn converges_to_one_limit_cycle_from_perturbed_starts() {
    let p = random_primitive(3);
    let n_per = 440; // samples per cycle (dt = tau / 440)
    let dt = p.tau / n_per as f64;
    let cycles = 8;
    let reference = p.rollout(p.g, 0.0, 0.0, dt, n_per * cycles + 1, 2).unwrap();
    let mut rng = Rng::new(9);
    for _ in 0..5 {
        let (q0, v0) = (p.g + rng.uniform_in(-1.0, 1.0), rng.uniform_in(-5.0, 5.0));
        let ro = p.rollout(q0, v0, 0.0, dt, n_per * cycles + 1, 2).unwrap();
        // The deviation from the reference decays like exp(-alpha_z t / (2 tau)); after one
        // cycle it is below exp(-12.5) ~ 4e-6 of the start, after eight it is at round-off.
        let dev = |k: usize| (ro.q[k] - reference.q[k]).abs();
        assert!(dev(0) > 1e-3);
        let last = n_per * cycles;
        assert!(
            dev(last) < 1e-9,
            "deviation after {cycles} cycles {}",
            dev(last)
        );
        // Successive cycles of the perturbed rollout agree: it is on a periodic orbit.
        for k in (last - n_per..last).step_by(37) {
            assert!((ro.q[k] - ro.q[k - n_per]).abs() < 1e-8);
            assert!((ro.qd[k] - ro.qd[k - n_per]).abs() < 1e-7);
        }
    }
}

#[test]
fn steady_state_matches_the_analytic_one_for_a_constant_forcing() {
    // Equal weights give a constant forcing r w: the limit cycle degenerates to the fixed
    // point q = g + r w / (alpha_z beta_z).
    let p = Rhythmic::new(vec![40.0; 5], 0.8, 0.1, 0.2).unwrap();
    let ro = p.rollout(-0.5, 2.0, 0.0, 0.005, 2000, 2).unwrap();
    let expect = 0.1 + 0.2 * 40.0 / (25.0 * 6.25);
    assert!(
        (ro.q[1999] - expect).abs() < 1e-10,
        "{} vs {}",
        ro.q[1999],
        expect
    );
}

fn spec_of(p: &Rhythmic) -> FitSpec {
    FitSpec {
        n_basis: p.n_basis(),
        tau: p.tau,
        g: p.g,
        r: p.r,
        alpha_z: p.alpha_z,
        beta_z: p.beta_z,
        h: p.h,
        phi0: 0.0,
    }
}

#[test]
fn lwr_recovers_a_constant_forcing_and_least_squares_recovers_known_weights() {
    let dt = 1e-3;
    // Constant forcing: every local model sees the same target, LWR is exact.
    let p = Rhythmic::new(vec![30.0; 5], 1.0, 0.0, 0.1).unwrap();
    let ro = p.rollout(0.0, 0.0, 0.0, dt, 6000, 4).unwrap();
    let w = fit_lwr(
        &ro.q[1000..],
        dt,
        &FitSpec {
            phi0: 2.0 * PI,
            ..spec_of(&p)
        },
    )
    .unwrap();
    for wi in &w {
        assert!((wi - 30.0).abs() < 1e-3, "{w:?}");
    }
    // Known random weights from a noise-free steady-state rollout: the global least squares on
    // the normalized basis is the exact inverse (up to finite-difference error).
    let p = random_primitive(5);
    let ro = p.rollout(p.g, 0.0, 0.0, dt, 8000, 4).unwrap();
    let skip = 2200; // start two cycles in (phase 2 * 2 pi * 2200 dt / tau)
    let spec = FitSpec {
        phi0: 2.0 * PI * skip as f64 * dt / p.tau,
        ..spec_of(&p)
    };
    let w = fit_least_squares(&ro.q[skip..], dt, &spec).unwrap();
    for (a, b) in w.iter().zip(&p.weights) {
        assert!(
            (a - b).abs() < 1e-2 * (1.0 + b.abs()),
            "{w:?} vs {:?}",
            p.weights
        );
    }
    // LWR is a local average of the target: the same sign pattern, smaller or equal magnitude.
    let wl = fit_lwr(&ro.q[skip..], dt, &spec).unwrap();
    let corr: f64 = wl.iter().zip(&p.weights).map(|(a, b)| a * b).sum::<f64>()
        / (wl.iter().map(|a| a * a).sum::<f64>() * p.weights.iter().map(|b| b * b).sum::<f64>())
            .sqrt();
    assert!(corr > 0.9, "correlation {corr}");
}

#[test]
fn frequency_analysis_recovers_period_baseline_and_amplitude() {
    let dt = 0.01;
    let (t_true, g, a) = (1.237, 0.3, 0.17);
    let mut rng = Rng::new(1);
    let n = 1000; // 8.08 cycles, not an integer number
    let y: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            g + a * (2.0 * PI * t / t_true + 0.4).sin() + 0.01 * rng.normal()
        })
        .collect();
    let other: Vec<f64> = y.iter().map(|v| -v).collect();
    let sp = analyze(&[y, other], dt).unwrap();
    assert!((sp.period - t_true).abs() < 1e-3, "period {}", sp.period);
    assert!((sp.baseline[0] - g).abs() < 3e-3);
    assert!((sp.amplitude[0] - a).abs() < 3e-3);
    assert!((sp.amplitude[1] - a).abs() < 3e-3);
    assert!(analyze(&[vec![1.0; 20]], dt).is_err());
    assert!(analyze(&[vec![1.0; 20]], -1.0).is_err());
}

#[test]
fn default_width_and_validation() {
    assert_eq!(default_width(5), 12.5);
    let p = random_primitive(1);
    assert!(fit_lwr(&[0.0, 1.0], 0.01, &spec_of(&p)).is_err());
    assert!(
        fit_lwr(
            &[0.0; 10],
            0.01,
            &FitSpec {
                r: 0.0,
                ..spec_of(&p)
            }
        )
        .is_err()
    );
}
