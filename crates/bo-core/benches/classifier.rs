//! Fall-model benchmarks at n = 100 training points in d = 8 (the size of a Fox run's fall
//! data), 3 runs per point, for the binomial GP classifier (both links) and the censored
//! log-time GP: a MAP fit with the default 5 starts and with one start (a warm-started refit),
//! one Laplace approximation with its LML gradient (the fit's inner step), and the per-point
//! predictions an acquisition search makes (`P(fall | x)` alone, and with its input gradient).
//!
//! Run: `cargo bench -p bo-core --bench classifier` (add `-- --quick` for a rougher pass).

use std::hint::black_box;
use std::time::Duration;

use bo_core::gp::classifier::{
    BiasMode, ClassifierFitOptions, ClassifierHyperparameters, GpClassifier, Link,
};
use bo_core::gp::fall_time::{FallTimeFitOptions, FallTimeHyperparameters, GpFallTime};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;
use criterion::{Criterion, criterion_group, criterion_main};

const D: usize = 8;
const N: usize = 100;
const RUNS: u32 = 3;

/// `N` points in the unit cube with counts of `P(x) = σ(3 sin(3 x_0) + 2 x_1 x_2 − 2)`.
fn data(seed: u64) -> (Vec<f64>, Vec<u32>, Vec<u32>) {
    let mut rng = Rng::new(seed);
    let x: Vec<f64> = (0..N * D).map(|_| rng.uniform()).collect();
    let falls = x
        .chunks_exact(D)
        .map(|r| {
            let f = 3.0 * (3.0 * r[0]).sin() + 2.0 * r[1] * r[2] - 2.0;
            let p = 1.0 / (1.0 + (-f).exp());
            (0..RUNS).filter(|_| rng.uniform() < p).count() as u32
        })
        .collect();
    (x, falls, vec![RUNS; N])
}

fn bench_classifier(c: &mut Criterion) {
    let mut g = c.benchmark_group("classifier");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let (x, falls, runs) = data(1);
    let init = ClassifierHyperparameters::isotropic(D, 0.5, 4.0, 0.0);
    for link in [Link::Logit, Link::Probit] {
        let name = link.name();
        for starts in [5usize, 1] {
            let opts = ClassifierFitOptions {
                restarts: starts,
                ..ClassifierFitOptions::default()
            };
            g.bench_function(format!("fit_{name}_n{N}_d{D}_{starts}starts"), |b| {
                b.iter(|| {
                    GpClassifier::fit(KernelKind::SeArd, link, &init, &x, &falls, &runs, &opts)
                        .unwrap()
                })
            });
        }
        let (clf, _) = GpClassifier::fit(
            KernelKind::SeArd,
            link,
            &init,
            &x,
            &falls,
            &runs,
            &ClassifierFitOptions::default(),
        )
        .unwrap();
        let theta = clf.theta();
        let mut grad = vec![0.0; D + 2];
        g.bench_function(format!("lml_and_gradient_{name}_n{N}_d{D}"), |b| {
            b.iter(|| {
                clf.log_posterior_at(black_box(&theta), None, BiasMode::Learned, &mut grad)
                    .unwrap()
            })
        });
        let mut rng = Rng::new(2);
        let q: Vec<f64> = (0..D).map(|_| rng.uniform()).collect();
        let mut ws = clf.workspace();
        g.bench_function(format!("prob_one_point_{name}_n{N}_d{D}"), |b| {
            b.iter(|| clf.prob(black_box(&q), &mut ws))
        });
        let (mut dp, mut dz) = (vec![0.0; D], vec![0.0; D]);
        g.bench_function(format!("prob_with_grad_one_point_{name}_n{N}_d{D}"), |b| {
            b.iter(|| clf.predict_with_grad(black_box(&q), &mut ws, &mut dp, &mut dz))
        });
    }
    // The same points with log-normal fall times around log T = 1 + 2 sin(3 x_0) − x_1 (12-s
    // runs, noise 0.5 log s), walked runs censored.
    let mut rng = Rng::new(3);
    let outcomes: Vec<Vec<Option<f64>>> = x
        .chunks_exact(D)
        .map(|r| {
            (0..RUNS)
                .map(|_| {
                    let t = (1.0 + 2.0 * (3.0 * r[0]).sin() - r[1] + 0.5 * rng.normal()).exp();
                    (t <= 12.0).then_some(t)
                })
                .collect()
        })
        .collect();
    let init = FallTimeHyperparameters::isotropic(D, 0.5, 1.0, 0.0, 0.5);
    for starts in [5usize, 1] {
        let opts = FallTimeFitOptions {
            restarts: starts,
            ..FallTimeFitOptions::default()
        };
        g.bench_function(format!("fit_fall_time_n{N}_d{D}_{starts}starts"), |b| {
            b.iter(|| {
                GpFallTime::fit(KernelKind::SeArd, &init, &x, &outcomes, 12.0, &opts).unwrap()
            })
        });
    }
    let (m, _) = GpFallTime::fit(
        KernelKind::SeArd,
        &init,
        &x,
        &outcomes,
        12.0,
        &FallTimeFitOptions::default(),
    )
    .unwrap();
    let theta = m.theta();
    let mut grad = vec![0.0; D + 3];
    g.bench_function(format!("lml_and_gradient_fall_time_n{N}_d{D}"), |b| {
        b.iter(|| {
            m.log_posterior_at(black_box(&theta), None, &mut grad)
                .unwrap()
        })
    });
    let q: Vec<f64> = (0..D).map(|_| rng.uniform()).collect();
    let mut ws = m.workspace();
    let (mut dp, mut dz) = (vec![0.0; D], vec![0.0; D]);
    g.bench_function(
        format!("prob_with_grad_one_point_fall_time_n{N}_d{D}"),
        |b| b.iter(|| m.predict_with_grad(black_box(&q), 12.0, &mut ws, &mut dp, &mut dz)),
    );
    g.finish();
}

criterion_group!(benches, bench_classifier);
criterion_main!(benches);
