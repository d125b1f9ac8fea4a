//! The censored log-time GP (`bo_core::gp::fall_time`): the approximate log marginal
//! likelihood's gradient in every hyperparameter (the run-to-run noise included) and the input
//! gradients of `P(fall within h | x)` against central finite differences over seeded draws,
//! recovery of a known fall-time surface, edge cases and input errors.

use bo_core::Error;
use bo_core::gp::fall_time::{
    FallTimeFitOptions, FallTimeHyperparameters, FallTimePrior, GpFallTime,
};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;
use bo_core::special::norm_cdf;

const DURATION: f64 = 12.0;

/// The latent log time to fall of the test surface (log seconds).
fn truth(x: &[f64]) -> f64 {
    1.2 + 2.0 * (3.0 * x[0]).sin() + if x.len() > 1 { x[1] - 0.5 } else { 0.0 }
}

/// `n` uniform points in `d` dimensions, `1..=max_runs` runs each with log-normal fall times
/// around [`truth`] (noise `s`), censored at [`DURATION`].
fn outcomes(
    n: usize,
    d: usize,
    max_runs: u64,
    s: f64,
    rng: &mut Rng,
) -> (Vec<f64>, Vec<Vec<Option<f64>>>) {
    let x: Vec<f64> = (0..n * d).map(|_| rng.uniform()).collect();
    let o = x
        .chunks_exact(d)
        .map(|r| {
            let runs = 1 + rng.below(max_runs);
            (0..runs)
                .map(|_| {
                    let t = (truth(r) + s * rng.normal()).exp();
                    (t <= DURATION).then_some(t)
                })
                .collect()
        })
        .collect();
    (x, o)
}

fn random_theta(d: usize, rng: &mut Rng) -> Vec<f64> {
    let mut t: Vec<f64> = (0..d).map(|_| rng.uniform_in(-1.5, 0.3)).collect();
    t.push(rng.uniform_in(-1.0, 1.5));
    t.push(rng.uniform_in(0.0, 3.0));
    t.push(rng.uniform_in(-1.5, 0.5));
    t
}

fn assert_close(what: &str, an: f64, fd: f64, rtol: f64) {
    let scale = an.abs().max(fd.abs()).max(1.0);
    assert!(
        (an - fd).abs() <= rtol * scale,
        "{what}: analytic {an:e} vs finite difference {fd:e} (diff {:e})",
        (an - fd).abs()
    );
}

#[test]
fn lml_and_log_posterior_gradients_match_finite_differences() {
    let prior = FallTimePrior::default();
    for seed in 0..8u64 {
        let mut rng = Rng::new(40 + seed);
        let d = 1 + (seed as usize % 3);
        let (x, o) = outcomes(10 + 3 * seed as usize, d, 4, 0.5, &mut rng);
        let theta = random_theta(d, &mut rng);
        let hyp = FallTimeHyperparameters::from_theta(&theta).unwrap();
        let m = GpFallTime::new(KernelKind::SeArd, &hyp, &x, &o, DURATION).unwrap();
        for p in [None, Some(&prior)] {
            let mut grad = vec![0.0; d + 3];
            let v = m.log_posterior_at(&theta, p, &mut grad).unwrap();
            if p.is_none() {
                assert!((v - m.log_marginal_likelihood()).abs() < 1e-10 * v.abs().max(1.0));
            }
            let mut scratch = vec![0.0; d + 3];
            for j in 0..d + 3 {
                let h = 1e-5;
                let mut tp = theta.clone();
                tp[j] += h;
                let mut tm = theta.clone();
                tm[j] -= h;
                let fp = m.log_posterior_at(&tp, p, &mut scratch).unwrap();
                let fm = m.log_posterior_at(&tm, p, &mut scratch).unwrap();
                assert_close(
                    &format!("seed {seed} d={d} prior={} dθ_{j}", p.is_some()),
                    grad[j],
                    (fp - fm) / (2.0 * h),
                    2e-6,
                );
            }
        }
    }
}

#[test]
fn prob_and_z_gradients_match_finite_differences() {
    for seed in 0..5u64 {
        let mut rng = Rng::new(70 + seed);
        let d = 1 + (seed as usize % 3);
        let (x, o) = outcomes(25, d, 3, 0.5, &mut rng);
        let hyp = FallTimeHyperparameters::from_theta(&random_theta(d, &mut rng)).unwrap();
        let m = GpFallTime::new(KernelKind::SeArd, &hyp, &x, &o, DURATION).unwrap();
        let mut ws = m.workspace();
        let (mut dp, mut dz) = (vec![0.0; d], vec![0.0; d]);
        for horizon in [DURATION, 120.0] {
            for _ in 0..4 {
                let q: Vec<f64> = (0..d).map(|_| rng.uniform_in(-0.2, 1.2)).collect();
                let pred = m.predict_with_grad(&q, horizon, &mut ws, &mut dp, &mut dz);
                assert_eq!(pred, m.predict_one(&q, horizon, &mut ws));
                for p in 0..d {
                    let h = 1e-6;
                    let mut qp = q.clone();
                    qp[p] += h;
                    let mut qm = q.clone();
                    qm[p] -= h;
                    let (a, b) = (
                        m.predict_one(&qp, horizon, &mut ws),
                        m.predict_one(&qm, horizon, &mut ws),
                    );
                    let what = format!("seed {seed} d={d} h={horizon} p={p}");
                    let fd = (a.prob - b.prob) / (2.0 * h);
                    assert_close(&format!("{what} dP/dx"), dp[p], fd, 1e-6);
                    let fd = (a.z - b.z) / (2.0 * h);
                    assert_close(&format!("{what} dz/dx"), dz[p], fd, 1e-6);
                }
            }
        }
    }
}

/// 200 points with 3 runs each of a known log-normal fall-time surface (noise 0.4 log s), a
/// quarter to three quarters of the runs censored: the fitted run-to-run noise is close to the
/// truth, and `P(fall within 12 s)` is close to `Φ((log 12 − f(x)) / s)` on a grid (measured:
/// noise 0.423, mean error 0.023, worst 0.150 at the edge of the box).
#[test]
fn recovers_a_known_fall_time_surface() {
    let s = 0.4;
    let mut rng = Rng::new(3);
    let (x, o) = outcomes(200, 2, 1, s, &mut rng);
    let o: Vec<Vec<Option<f64>>> = x
        .chunks_exact(2)
        .zip(&o)
        .map(|(r, _)| {
            (0..3)
                .map(|_| {
                    let t = (truth(r) + s * rng.normal()).exp();
                    (t <= DURATION).then_some(t)
                })
                .collect()
        })
        .collect();
    let censored = o.iter().flatten().filter(|t| t.is_none()).count();
    assert!((150..450).contains(&censored), "{censored} of 600 censored");
    let init = FallTimeHyperparameters::isotropic(2, 0.5, 1.0, 0.0, 0.5);
    let (m, _) = GpFallTime::fit(
        KernelKind::SeArd,
        &init,
        &x,
        &o,
        DURATION,
        &FallTimeFitOptions::default(),
    )
    .unwrap();
    let h = m.hyperparameters();
    assert!((h.noise_std / s - 1.0).abs() < 0.2, "noise {}", h.noise_std);
    let mut ws = m.workspace();
    let (mut err, mut worst, g) = (0.0, 0.0f64, 21);
    for i in 0..g {
        for j in 0..g {
            let q = [i as f64 / (g - 1) as f64, j as f64 / (g - 1) as f64];
            let want = norm_cdf((DURATION.ln() - truth(&q)) / s);
            let e = (m.prob_within(&q, DURATION, &mut ws) - want).abs();
            err += e;
            worst = worst.max(e);
        }
    }
    let mean = err / (g * g) as f64;
    assert!(
        mean < 0.04 && worst < 0.25,
        "mean {mean:.4} worst {worst:.4}"
    );
}

#[test]
fn all_walk_all_fall_one_point_and_bad_input() {
    let mut rng = Rng::new(9);
    let x: Vec<f64> = (0..30).map(|_| rng.uniform()).collect();
    let walk = vec![vec![None; 3]; 15];
    let fall: Vec<Vec<Option<f64>>> = (0..15)
        .map(|_| (0..3).map(|_| Some(rng.uniform_in(0.3, 1.5))).collect())
        .collect();
    let init = FallTimeHyperparameters::isotropic(2, 0.5, 1.0, 0.0, 0.5);
    let opts = FallTimeFitOptions::default();
    let (w, _) = GpFallTime::fit(KernelKind::SeArd, &init, &x, &walk, DURATION, &opts).unwrap();
    let (f, _) = GpFallTime::fit(KernelKind::SeArd, &init, &x, &fall, DURATION, &opts).unwrap();
    let mut ws = w.workspace();
    for q in x.chunks_exact(2) {
        assert!(f.prob_within(q, DURATION, &mut ws) > 0.95);
        assert!(w.prob_within(q, DURATION, &mut ws) < f.prob_within(q, DURATION, &mut ws));
    }
    let one = GpFallTime::new(
        KernelKind::SeArd,
        &init,
        &[0.5, 0.5],
        &[vec![Some(2.0)]],
        12.0,
    );
    assert!(one.unwrap().log_marginal_likelihood().is_finite());

    let named = |e: Error, name: &str, needle: &str| match e {
        Error::InvalidArgument { name: n, message } => {
            assert_eq!(n, name, "{message}");
            assert!(message.contains(needle), "{message:?} lacks {needle:?}");
        }
        other => panic!("expected InvalidArgument({name}), got {other:?}"),
    };
    let new = |o: &[Vec<Option<f64>>], duration: f64| {
        GpFallTime::new(KernelKind::SeArd, &init, &[0.1, 0.2, 0.3, 0.4], o, duration).unwrap_err()
    };
    let ok = vec![Some(1.0)];
    named(
        new(std::slice::from_ref(&ok), 12.0),
        "outcomes",
        "has 1 entries but x has 2 rows",
    );
    named(
        new(&[ok.clone(), vec![]], 12.0),
        "outcomes",
        "outcomes[1] is empty",
    );
    named(
        new(&[ok.clone(), vec![None, Some(0.0)]], 12.0),
        "outcomes",
        "outcomes[1][1]",
    );
    named(
        new(&[ok.clone(), vec![Some(13.0)]], 12.0),
        "outcomes",
        "got 13",
    );
    named(
        new(&[ok.clone(), vec![Some(f64::NAN)]], 12.0),
        "outcomes",
        "NaN",
    );
    named(new(&[ok.clone(), ok.clone()], 0.0), "duration", "got 0");
    let m = GpFallTime::new(KernelKind::SeArd, &init, &[0.1, 0.2], &[ok], 12.0).unwrap();
    named(
        m.predict(&[0.5, 0.5], -1.0).unwrap_err(),
        "horizon",
        "got -1",
    );
    let bad = FallTimeHyperparameters::isotropic(2, 0.5, 1.0, 0.0, 0.0);
    named(
        GpFallTime::new(KernelKind::SeArd, &bad, &[0.1, 0.2], &[vec![None]], 12.0).unwrap_err(),
        "noise_std",
        "> 0",
    );
}
