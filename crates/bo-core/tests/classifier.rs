//! The binomial GP classifier (`bo_core::gp::classifier`): analytic gradients against central
//! finite differences over seeded draws (the approximate log marginal likelihood in θ for both
//! links and every bias mode, `P(event | x)` and `z` in x), agreement with scikit-learn's
//! Laplace classifier, recovery of a known probability surface from simulated counts, the
//! accuracy of the logit's probit approximation, edge cases and input errors, and an
//! allocation-free prediction path.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use bo_core::Error;
use bo_core::gp::classifier::{
    BiasMode, ClassifierFitOptions, ClassifierHyperparameters, ClassifierPrior, GpClassifier, Link,
};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;

/// Counts the allocations of the current thread, so that one test can check that the
/// prediction path allocates nothing while other tests run on other threads.
struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

const LINKS: [Link; 2] = [Link::Logit, Link::Probit];

fn logistic(f: f64) -> f64 {
    1.0 / (1.0 + (-f).exp())
}

/// `n` uniform points in the unit cube of dimension `d` with binomial counts of
/// `P(x) = σ(2.5 sin(4 x_0) + x_1 − 1)` (d = 1: without the `x_1` term), `m_i` in `1..=max_m`.
fn counts(n: usize, d: usize, max_m: u32, rng: &mut Rng) -> (Vec<f64>, Vec<u32>, Vec<u32>) {
    let x: Vec<f64> = (0..n * d).map(|_| rng.uniform()).collect();
    let mut falls = Vec::with_capacity(n);
    let mut runs = Vec::with_capacity(n);
    for row in x.chunks_exact(d) {
        let f = 2.5 * (4.0 * row[0]).sin() + if d > 1 { row[1] - 1.0 } else { 0.0 };
        let p = logistic(f);
        let m = 1 + rng.below(max_m as u64) as u32;
        let k = (0..m).filter(|_| rng.uniform() < p).count() as u32;
        falls.push(k);
        runs.push(m);
    }
    (x, falls, runs)
}

fn random_theta(d: usize, rng: &mut Rng) -> Vec<f64> {
    let mut t: Vec<f64> = (0..d).map(|_| rng.uniform_in(-1.5, 0.3)).collect();
    t.push(rng.uniform_in(-0.5, 2.0));
    t.push(rng.uniform_in(-2.0, 2.0));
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

fn classifier(link: Link, theta: &[f64], x: &[f64], falls: &[u32], runs: &[u32]) -> GpClassifier {
    let hyp = ClassifierHyperparameters::from_theta(theta).unwrap();
    GpClassifier::new(KernelKind::SeArd, link, &hyp, x, falls, runs).unwrap()
}

#[test]
fn lml_gradient_matches_finite_differences() {
    for seed in 0..8u64 {
        let mut rng = Rng::new(500 + seed);
        let d = 1 + (seed as usize % 3);
        let n = 8 + 4 * seed as usize;
        let (x, falls, runs) = counts(n, d, 1 + (seed as u32 % 5), &mut rng);
        for link in LINKS {
            let theta = random_theta(d, &mut rng);
            let clf = classifier(link, &theta, &x, &falls, &runs);
            let mut grad = vec![0.0; d + 2];
            let lml = clf.log_marginal_likelihood_at(&theta, &mut grad).unwrap();
            // The θ-evaluation and the classifier built at θ agree.
            assert!((lml - clf.log_marginal_likelihood()).abs() < 1e-10 * lml.abs().max(1.0));
            let mut scratch = vec![0.0; d + 2];
            for j in 0..d + 2 {
                let h = 1e-5;
                let mut tp = theta.clone();
                tp[j] += h;
                let mut tm = theta.clone();
                tm[j] -= h;
                let fp = clf.log_marginal_likelihood_at(&tp, &mut scratch).unwrap();
                let fm = clf.log_marginal_likelihood_at(&tm, &mut scratch).unwrap();
                let fd = (fp - fm) / (2.0 * h);
                assert_close(
                    &format!("seed {seed} {link:?} d={d} n={n} dLML/dθ_{j}"),
                    grad[j],
                    fd,
                    2e-6,
                );
            }
        }
    }
}

/// The fitting objective with the prior, for every bias mode: with `BaseRate` the bias moves
/// with `s_f²`, and its chain-rule term is in the `log s_f²` entry.
#[test]
fn log_posterior_gradient_matches_finite_differences_for_each_bias_mode() {
    let prior = ClassifierPrior::default();
    for seed in 0..4u64 {
        let mut rng = Rng::new(900 + seed);
        let d = 2;
        let (x, falls, runs) = counts(20, d, 4, &mut rng);
        for link in LINKS {
            for mode in [BiasMode::Learned, BiasMode::Fixed(0.7), BiasMode::BaseRate] {
                let theta = random_theta(d, &mut rng);
                let clf = classifier(link, &theta, &x, &falls, &runs);
                let mut grad = vec![0.0; d + 2];
                clf.log_posterior_at(&theta, Some(&prior), mode, &mut grad)
                    .unwrap();
                if mode != BiasMode::Learned {
                    assert_eq!(grad[d + 1], 0.0);
                }
                let mut scratch = vec![0.0; d + 2];
                for j in 0..d + 2 {
                    let h = 1e-5;
                    let mut tp = theta.clone();
                    tp[j] += h;
                    let mut tm = theta.clone();
                    tm[j] -= h;
                    let mut at = |t: &[f64]| {
                        clf.log_posterior_at(t, Some(&prior), mode, &mut scratch)
                            .unwrap()
                    };
                    let fd = (at(&tp) - at(&tm)) / (2.0 * h);
                    assert_close(
                        &format!("seed {seed} {link:?} {mode:?} dlogpost/dθ_{j}"),
                        grad[j],
                        fd,
                        2e-6,
                    );
                }
            }
        }
    }
}

#[test]
fn prob_and_z_gradients_match_finite_differences() {
    for seed in 0..6u64 {
        let mut rng = Rng::new(1300 + seed);
        let d = 1 + (seed as usize % 4);
        let (x, falls, runs) = counts(25, d, 3, &mut rng);
        for link in LINKS {
            let theta = random_theta(d, &mut rng);
            let clf = classifier(link, &theta, &x, &falls, &runs);
            let mut ws = clf.workspace();
            let (mut dp, mut dz) = (vec![0.0; d], vec![0.0; d]);
            for _ in 0..5 {
                let q: Vec<f64> = (0..d).map(|_| rng.uniform_in(-0.2, 1.2)).collect();
                let pred = clf.predict_with_grad(&q, &mut ws, &mut dp, &mut dz);
                assert_eq!(pred, clf.predict_one(&q, &mut ws));
                for p in 0..d {
                    let h = 1e-6;
                    let mut qp = q.clone();
                    qp[p] += h;
                    let mut qm = q.clone();
                    qm[p] -= h;
                    let (a, b) = (clf.predict_one(&qp, &mut ws), clf.predict_one(&qm, &mut ws));
                    let what = format!("seed {seed} {link:?} d={d} p={p}");
                    assert_close(
                        &format!("{what} dP/dx"),
                        dp[p],
                        (a.prob - b.prob) / (2.0 * h),
                        1e-6,
                    );
                    assert_close(
                        &format!("{what} dz/dx"),
                        dz[p],
                        (a.z - b.z) / (2.0 * h),
                        1e-6,
                    );
                }
            }
        }
    }
}

/// Reference values printed by `crates/bo-core/tests/data/gpc_reference.py`
/// (scikit-learn 1.9.1, numpy 2.4.6): `GaussianProcessClassifier(ConstantKernel(2.5, "fixed") *
/// RBF([0.3, 0.6], "fixed"), optimizer=None)`, binary Laplace, logit link, zero prior mean.
mod sklearn_reference {
    pub const X: [f64; 32] = [
        0.5488135039273248,
        0.7151893663724195,
        0.6027633760716439,
        0.5448831829968969,
        0.4236547993389047,
        0.6458941130666561,
        0.4375872112626925,
        0.8917730007820798,
        0.9636627605010293,
        0.3834415188257777,
        0.7917250380826646,
        0.5288949197529045,
        0.5680445610939323,
        0.925596638292661,
        0.07103605819788694,
        0.08712929970154071,
        0.02021839744032572,
        0.832619845547938,
        0.7781567509498505,
        0.8700121482468192,
        0.978618342232764,
        0.7991585642167236,
        0.46147936225293185,
        0.7805291762864555,
        0.11827442586893322,
        0.6399210213275238,
        0.1433532874090464,
        0.9446689170495839,
        0.5218483217500717,
        0.4146619399905236,
        0.26455561210462697,
        0.7742336894342167,
    ];
    pub const Y: [u32; 16] = [0, 1, 1, 0, 1, 1, 0, 0, 0, 0, 0, 1, 0, 0, 1, 0];
    pub const XQ: [f64; 10] = [
        0.31542835092418386,
        0.3637107709426226,
        0.5701967704178796,
        0.43860151346232035,
        0.9883738380592262,
        0.10204481074802807,
        0.2088767560948347,
        0.16130951788499626,
        0.6531083254653984,
        0.2532916025397821,
    ];
    /// The latent mode at the training points (`base_estimator_.f_cached`).
    pub const MODE: [f64; 16] = [
        0.05266257956625153,
        0.5997631989237625,
        -0.1195768823895198,
        -0.6232640635788049,
        0.5780871245840524,
        0.560503542846864,
        -0.4970126432319444,
        -0.9728450039982769,
        -1.5746792842860855,
        -0.40710880657508675,
        -0.355767307878386,
        -0.3112937314481529,
        -1.4191189219598237,
        -1.4849766876068853,
        0.7343510732330142,
        -1.0374512714920021,
    ];
    /// `log_marginal_likelihood_value_`.
    pub const LML: f64 = -10.744489779021022;
    /// `[∂/∂log s_f², ∂/∂log l_1, ∂/∂log l_2]` of the LML, scikit-learn's θ order.
    pub const GRAD_LOG_SF2_L1_L2: [f64; 3] = [
        0.16679866490453835,
        0.29342675909733174,
        -0.8250729138830066,
    ];
    /// `latent_mean_and_variance(XQ)`.
    pub const LATENT_MEAN: [f64; 5] = [
        -0.17310421523514563,
        0.8049132333196392,
        0.8203545062170096,
        -0.5548579568667742,
        1.189215598073964,
    ];
    pub const LATENT_VAR: [f64; 5] = [
        1.0190558258705353,
        0.7251778984882,
        1.5939639049666874,
        1.3553321642512552,
        1.0993435541871108,
    ];
    /// `predict_proba(XQ)[:, 1]`.
    pub const PROBA: [f64; 5] = [
        0.464379688230693,
        0.6677212481651509,
        0.6520285423694645,
        0.3924600665406217,
        0.7266100045607118,
    ];
}

#[test]
fn matches_scikit_learn_laplace_classifier_with_fixed_hyperparameters() {
    use sklearn_reference::*;
    let hyp = ClassifierHyperparameters {
        lengthscales: vec![0.3, 0.6],
        signal_variance: 2.5,
        bias: 0.0,
    };
    let runs = [1u32; 16];
    let clf = GpClassifier::new(KernelKind::SeArd, Link::Logit, &hyp, &X, &Y, &runs).unwrap();
    for (i, (ours, theirs)) in clf.latent_mode().iter().zip(MODE).enumerate() {
        assert!((ours - theirs).abs() < 1e-8, "mode {i}: {ours} vs {theirs}");
    }
    let lml = clf.log_marginal_likelihood();
    assert!((lml - LML).abs() < 1e-10, "LML {lml} vs {LML}");
    let mut grad = [0.0; 4];
    clf.log_marginal_likelihood_at(&hyp.to_theta(), &mut grad)
        .unwrap();
    let ours = [grad[2], grad[0], grad[1]];
    for (j, (a, b)) in ours.iter().zip(GRAD_LOG_SF2_L1_L2).enumerate() {
        assert!((a - b).abs() < 1e-8, "gradient {j}: {a} vs {b}");
    }
    let preds = clf.predict(&XQ).unwrap();
    for (i, p) in preds.iter().enumerate() {
        assert!((p.latent_mean - LATENT_MEAN[i]).abs() < 1e-8, "mean {i}");
        assert!((p.latent_var - LATENT_VAR[i]).abs() < 1e-8, "var {i}");
        // scikit-learn integrates the logistic with Williams & Barber's five-erf expansion
        // (within 1e-4 of the exact integral here), we with MacKay's approximation (within
        // 0.0035 of it here).
        assert!(
            (p.prob - PROBA[i]).abs() < 5e-3,
            "proba {i}: {} vs {}",
            p.prob,
            PROBA[i]
        );
    }
}

/// `∫ σ(f) N(f; μ, V) df` by the trapezoidal rule on ±12 standard deviations.
fn logistic_gaussian_integral(mu: f64, var: f64) -> f64 {
    if var == 0.0 {
        return logistic(mu);
    }
    let s = var.sqrt();
    let steps = 4000;
    let h = 24.0 / steps as f64;
    (0..=steps)
        .map(|i| {
            let t = -12.0 + i as f64 * h;
            let w = if i == 0 || i == steps { 0.5 } else { 1.0 };
            w * logistic(mu + s * t) * (-0.5 * t * t).exp()
        })
        .sum::<f64>()
        * h
        / (2.0 * std::f64::consts::PI).sqrt()
}

/// The documented accuracy of the logit's prediction (MacKay's approximation): within 0.015
/// of the exact logistic-Gaussian integral over latent means in [−8, 8] and variances in
/// [0, 30], and never below it where the probability is under 5 % (μ ≤ −3).
#[test]
fn logit_probability_is_within_the_documented_error_of_the_exact_integral() {
    // A one-point classifier with a far query point gives latent (b, s_f²) exactly; vary both.
    let mut worst: f64 = 0.0;
    for i in 0..=32 {
        let mu = -8.0 + 0.5 * i as f64;
        for &var in &[1e-3, 0.1, 0.5, 1.0, 2.0, 4.0, 8.0, 15.0, 30.0] {
            let hyp = ClassifierHyperparameters::isotropic(1, 0.1, var, mu);
            let clf = GpClassifier::new(KernelKind::SeArd, Link::Logit, &hyp, &[0.0], &[0], &[1])
                .unwrap();
            let p = clf.predict(&[100.0]).unwrap()[0];
            assert_eq!((p.latent_mean, p.latent_var), (mu, var));
            assert_eq!(p.prob, Link::Logit.response(p.z));
            let exact = logistic_gaussian_integral(mu, var);
            worst = worst.max((p.prob - exact).abs());
            if mu <= -3.0 {
                assert!(p.prob >= exact, "mu {mu} var {var}: {} < {exact}", p.prob);
            }
        }
    }
    assert!(worst < 0.015, "worst error {worst}");
}

/// 300 points, 5 runs each, of a known logistic surface in 2-D: the fitted `P` is close to
/// the truth on a 21 × 21 grid, for both links (the probit link fits it only approximately).
#[test]
fn recovers_a_known_probability_surface() {
    let truth =
        |x: &[f64]| logistic(3.0 * (x[0] - 0.5) + 2.0 * (2.0 * std::f64::consts::PI * x[1]).sin());
    let mut rng = Rng::new(7);
    let n = 300;
    let x: Vec<f64> = (0..2 * n).map(|_| rng.uniform()).collect();
    let runs = vec![5u32; n];
    let falls: Vec<u32> = x
        .chunks_exact(2)
        .map(|r| (0..5).filter(|_| rng.uniform() < truth(r)).count() as u32)
        .collect();
    // Measured: mean error 0.026 for both links, worst 0.15-0.16 (at the edges of the box).
    for link in LINKS {
        let init = ClassifierHyperparameters::isotropic(2, 0.3, 4.0, 0.0);
        let (clf, report) = GpClassifier::fit(
            KernelKind::SeArd,
            link,
            &init,
            &x,
            &falls,
            &runs,
            &ClassifierFitOptions::default(),
        )
        .unwrap();
        assert!(report.log_posterior.is_finite());
        let mut ws = clf.workspace();
        let mut err = 0.0;
        let mut worst: f64 = 0.0;
        let g = 21;
        for i in 0..g {
            for j in 0..g {
                let q = [i as f64 / (g - 1) as f64, j as f64 / (g - 1) as f64];
                let e = (clf.prob(&q, &mut ws) - truth(&q)).abs();
                err += e;
                worst = worst.max(e);
            }
        }
        let mean = err / (g * g) as f64;
        assert!(
            mean < 0.04 && worst < 0.25,
            "{link:?}: mean |P - truth| = {mean:.4}, worst {worst:.4}"
        );
    }
}

fn fit_default(link: Link, x: &[f64], falls: &[u32], runs: &[u32], d: usize) -> GpClassifier {
    let init = ClassifierHyperparameters::isotropic(d, 0.5, 4.0, 0.0);
    GpClassifier::fit(
        KernelKind::SeArd,
        link,
        &init,
        x,
        falls,
        runs,
        &ClassifierFitOptions::default(),
    )
    .unwrap()
    .0
}

#[test]
fn all_walk_and_all_fall_data_fit_to_low_and_high_probabilities() {
    let mut rng = Rng::new(3);
    let n = 20;
    let x: Vec<f64> = (0..2 * n).map(|_| rng.uniform()).collect();
    let runs = vec![3u32; n];
    for link in LINKS {
        let none = fit_default(link, &x, &vec![0; n], &runs, 2);
        let all = fit_default(link, &x, &runs, &runs, 2);
        let mut ws = none.workspace();
        for q in x.chunks_exact(2).chain([[0.5, 0.5].as_slice()]) {
            let (p0, p1) = (none.prob(q, &mut ws), all.prob(q, &mut ws));
            assert!(p0 < 0.05 && p1 > 0.95, "{link:?}: {p0} {p1}");
        }
        assert!(none.bias() < 0.0 && all.bias() > 0.0);
        assert!(none.log_marginal_likelihood().is_finite());
    }
}

#[test]
fn one_point_and_duplicates() {
    // One point: a valid classifier; at the point P moves towards the data from the prior.
    let hyp = ClassifierHyperparameters::isotropic(3, 0.4, 4.0, 0.0);
    let one = GpClassifier::new(
        KernelKind::SeArd,
        Link::Logit,
        &hyp,
        &[0.2, 0.3, 0.4],
        &[2],
        &[2],
    )
    .unwrap();
    let p = one.predict(&[0.2, 0.3, 0.4, 5.0, 5.0, 5.0]).unwrap();
    assert!(p[0].prob > 0.6 && (p[1].prob - 0.5).abs() < 1e-12);
    assert_eq!(one.jitter(), 0.0);

    // Repeating a point with counts (k1, m1), (k2, m2) is one point with (k1 + k2, m1 + m2):
    // the same posterior, and an LML that differs by the binomial coefficients only.
    let mut rng = Rng::new(11);
    let (x, falls, runs) = counts(12, 2, 4, &mut rng);
    let hyp = ClassifierHyperparameters::isotropic(2, 0.3, 3.0, 0.5);
    let mut xd = x.clone();
    xd.extend_from_slice(&x[..4]); // points 0 and 1 again
    let mut fd = falls.clone();
    fd.extend_from_slice(&[1, 2]);
    let mut rd = runs.clone();
    rd.extend_from_slice(&[2, 3]);
    let mut fm = falls.clone();
    let mut rm = runs.clone();
    fm[0] += 1;
    rm[0] += 2;
    fm[1] += 2;
    rm[1] += 3;
    for link in LINKS {
        let dup = GpClassifier::new(KernelKind::SeArd, link, &hyp, &xd, &fd, &rd).unwrap();
        let merged = GpClassifier::new(KernelKind::SeArd, link, &hyp, &x, &fm, &rm).unwrap();
        assert_eq!(dup.jitter(), 0.0);
        let q: Vec<f64> = (0..40).map(|_| rng.uniform()).collect();
        for (a, b) in dup
            .predict(&q)
            .unwrap()
            .iter()
            .zip(merged.predict(&q).unwrap())
        {
            assert!((a.prob - b.prob).abs() < 1e-9 && (a.latent_var - b.latent_var).abs() < 1e-9);
        }
        let lnc = |m: f64, k: f64| -> f64 {
            (1..=k as u32)
                .map(|i| ((m - k + i as f64) / i as f64).ln())
                .sum()
        };
        let shift = lnc(rd[0] as f64, fd[0] as f64)
            + lnc(2.0, 1.0)
            + lnc(rd[1] as f64, fd[1] as f64)
            + lnc(3.0, 2.0)
            - lnc(rm[0] as f64, fm[0] as f64)
            - lnc(rm[1] as f64, fm[1] as f64);
        let diff = dup.log_marginal_likelihood() - merged.log_marginal_likelihood();
        assert!((diff - shift).abs() < 1e-9, "{link:?}: {diff} vs {shift}");
    }
}

#[test]
fn bad_counts_and_inputs_are_named_errors() {
    let hyp = ClassifierHyperparameters::isotropic(2, 0.5, 1.0, 0.0);
    let x = [0.1, 0.2, 0.3, 0.4];
    let new = |x: &[f64], falls: &[u32], runs: &[u32]| {
        GpClassifier::new(KernelKind::SeArd, Link::Logit, &hyp, x, falls, runs).unwrap_err()
    };
    let named = |e: Error, name: &str, needle: &str| match e {
        Error::InvalidArgument { name: n, message } => {
            assert_eq!(n, name, "{message}");
            assert!(message.contains(needle), "{message:?} lacks {needle:?}");
        }
        other => panic!("expected InvalidArgument({name}), got {other:?}"),
    };
    named(new(&x, &[0, 0], &[3, 0]), "runs", "runs[1] = 0");
    named(
        new(&x, &[4, 0], &[3, 3]),
        "falls",
        "falls[0] = 4 exceeds runs[0] = 3",
    );
    named(
        new(&x, &[0], &[3, 3]),
        "falls",
        "has 1 values but x has 2 rows",
    );
    named(
        new(&x, &[0, 0], &[3]),
        "runs",
        "has 1 values but x has 2 rows",
    );
    named(new(&x[..3], &[0], &[1]), "x", "not a multiple");
    named(new(&[], &[], &[]), "x", "empty");
    named(
        new(&[0.1, f64::NAN, 0.3, 0.4], &[0, 0], &[1, 1]),
        "x",
        "row 0, column 1",
    );
    let bad = ClassifierHyperparameters::isotropic(2, 0.5, 1.0, f64::INFINITY);
    let e = GpClassifier::new(KernelKind::SeArd, Link::Logit, &bad, &x, &[0, 0], &[1, 1]);
    named(e.unwrap_err(), "bias", "finite");
    let clf =
        GpClassifier::new(KernelKind::SeArd, Link::Logit, &hyp, &x, &[0, 1], &[1, 1]).unwrap();
    named(clf.predict(&[0.5]).unwrap_err(), "x", "multiple");
    let mut c2 = clf.clone();
    let opts = ClassifierFitOptions {
        restarts: 0,
        ..ClassifierFitOptions::default()
    };
    named(
        c2.optimize_hyperparameters(&opts).unwrap_err(),
        "restarts",
        "0",
    );
    let opts = ClassifierFitOptions {
        bias: BiasMode::Fixed(f64::NAN),
        ..ClassifierFitOptions::default()
    };
    named(
        c2.optimize_hyperparameters(&opts).unwrap_err(),
        "bias",
        "finite",
    );
    assert!(Link::from_name("link", "cloglog").is_err());
    assert_eq!(Link::from_name("link", "probit").unwrap(), Link::Probit);
}

/// With the bias tied to the base rate, the answer far from the data is the base rate, and a
/// fit gives the same result whether or not its starts run in parallel.
#[test]
fn base_rate_bias_and_deterministic_fits() {
    let mut rng = Rng::new(21);
    let (x, falls, runs) = counts(40, 3, 3, &mut rng);
    for link in LINKS {
        let init = ClassifierHyperparameters::isotropic(3, 0.5, 4.0, 0.0);
        let opts = ClassifierFitOptions {
            bias: BiasMode::BaseRate,
            ..ClassifierFitOptions::default()
        };
        let (clf, _) =
            GpClassifier::fit(KernelKind::SeArd, link, &init, &x, &falls, &runs, &opts).unwrap();
        let far = clf.predict(&[30.0, -30.0, 30.0]).unwrap()[0].prob;
        assert!(
            (far - clf.base_rate()).abs() < 1e-12,
            "{far} vs {}",
            clf.base_rate()
        );
        let serial = ClassifierFitOptions {
            parallel: false,
            ..ClassifierFitOptions::default()
        };
        let (a, ra) = GpClassifier::fit(
            KernelKind::SeArd,
            link,
            &init,
            &x,
            &falls,
            &runs,
            &ClassifierFitOptions::default(),
        )
        .unwrap();
        let (b, rb) =
            GpClassifier::fit(KernelKind::SeArd, link, &init, &x, &falls, &runs, &serial).unwrap();
        assert_eq!(a.theta(), b.theta());
        assert_eq!(ra.best, rb.best);
        assert_eq!(a.bias_mode(), BiasMode::Learned);
        // The MAP fit is at least as good as the start.
        let start = GpClassifier::new(KernelKind::SeArd, link, &init, &x, &falls, &runs).unwrap();
        let mut g = vec![0.0; 5];
        let p0 = start
            .log_posterior_at(
                &init.to_theta(),
                Some(&ClassifierPrior::default()),
                BiasMode::Learned,
                &mut g,
            )
            .unwrap();
        assert!(a.log_posterior() >= p0, "{} < {p0}", a.log_posterior());
    }
}

#[test]
fn prediction_path_does_not_allocate() {
    let mut rng = Rng::new(5);
    let (x, falls, runs) = counts(60, 4, 3, &mut rng);
    let hyp = ClassifierHyperparameters::isotropic(4, 0.4, 4.0, 0.5);
    let clf = GpClassifier::new(KernelKind::SeArd, Link::Logit, &hyp, &x, &falls, &runs).unwrap();
    let mut ws = clf.workspace();
    let (mut dp, mut dz) = ([0.0; 4], [0.0; 4]);
    let q = [0.3, 0.6, 0.1, 0.9];
    let before = allocations();
    let mut acc = 0.0;
    for _ in 0..100 {
        acc += clf.predict_with_grad(&q, &mut ws, &mut dp, &mut dz).prob;
        acc += clf.predict_one(&q, &mut ws).latent_var;
        acc += clf.prob(&q, &mut ws);
    }
    assert_eq!(allocations() - before, 0);
    assert!(acc.is_finite());
}
