//! Speed of the stochastic LQR benchmark: one rollout of N = 1000 (target: tens of
//! microseconds), the exact expectation, the DARE, and a parallel batch.

use bo_problems::lqr::{LqrConfig, StochasticLqr, solve_dare};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use std::hint::black_box;

fn lqr(c: &mut Criterion) {
    let lqr = StochasticLqr::with_defaults();
    let star = lqr.optimal_theta().unwrap();
    let unstable = vec![2.0; 8];
    let mut seed = 0_u64;
    c.bench_function("lqr/evaluate N=1000 at theta*", |b| {
        b.iter(|| {
            seed += 1;
            lqr.evaluate(black_box(&star), seed).unwrap()
        })
    });
    c.bench_function("lqr/evaluate N=1000 unstable (rescaling)", |b| {
        b.iter(|| lqr.evaluate(black_box(&unstable), 1).unwrap())
    });
    c.bench_function("lqr/expected_log_cost N=1000", |b| {
        b.iter(|| lqr.expected_log_cost(black_box(&star)).unwrap())
    });
    let cfg = LqrConfig::default();
    c.bench_function("lqr/solve_dare n=2 m=4", |b| {
        b.iter(|| solve_dare(black_box(&cfg.a), &cfg.b, &cfg.q, &cfg.r).unwrap())
    });
    let k = 1000;
    let thetas = DMatrix::from_fn(k, 8, |_, j| star[j]);
    let seeds: Vec<u64> = (0..k as u64).collect();
    c.bench_function("lqr/evaluate_many 1000 rollouts", |b| {
        b.iter(|| lqr.evaluate_many(black_box(&thetas), &seeds).unwrap())
    });
}

criterion_group!(benches, lqr);
criterion_main!(benches);
