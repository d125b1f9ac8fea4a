//! One `ask` of the Bayesian optimizer at n = 50, 200, 500, 1000 observations in d = 8 and
//! d = 20.
//!
//! `ask_dD/refit` is a BO step whose refit is due: one new observation arrived, the MAP
//! hyperparameters are re-estimated from the previous optimum (a warm, single-start refit:
//! `refit_every = 1`, `refit_growth = 0`) and the acquisition is minimized (DIRECT, then
//! L-BFGS-B). `ask_dD/incremental` is a step between refits (`refit_every` large): the new
//! observation extends the Cholesky factor in O(n²) and only the acquisition search runs;
//! with the default schedule (`refit_growth = 0.05`) most steps past n = 20 are of this kind.
//!
//! Run: `cargo bench -p bo-core --bench optimizer` (about 10 minutes: the set-up fits the MAP
//! hyperparameters with restarts at every n; `-- ask_d8` for d = 8 alone).

use bo_core::optimizer::{Optimizer, OptimizerConfig};
use bo_core::rng::Rng;
use bo_problems::testfns;
use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

fn prepared(d: usize, n: usize, refit_every: usize) -> Optimizer {
    let f = testfns::by_name_dim("rastrigin", Some(d)).expect("rastrigin exists");
    let mut cfg = OptimizerConfig::new(f.bounds.clone());
    cfg.n_init = 0;
    cfg.seed = 1;
    cfg.refit_every = refit_every;
    cfg.refit_growth = 0.0;
    let mut opt = Optimizer::new(cfg).expect("valid config");
    let mut rng = Rng::new(7);
    for _ in 0..n - 1 {
        let x: Vec<f64> = f
            .bounds
            .iter()
            .map(|&(lo, hi)| rng.uniform_in(lo, hi))
            .collect();
        let y = f.eval(&x);
        opt.tell(&x, y).expect("finite");
    }
    // Fit once on n - 1 points (with restarts: the first fit), then one more observation.
    opt.ask(&[]).expect("ask");
    let x: Vec<f64> = f
        .bounds
        .iter()
        .map(|&(lo, hi)| rng.uniform_in(lo, hi))
        .collect();
    let y = f.eval(&x);
    opt.tell(&x, y).expect("finite");
    opt
}

fn bench_ask(c: &mut Criterion) {
    for d in [8usize, 20] {
        let mut group = c.benchmark_group(format!("ask_d{d}"));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(200))
            .measurement_time(Duration::from_secs(2));
        for &n in &[50usize, 200, 500, 1000] {
            let refit = prepared(d, n, 1);
            group.bench_with_input(BenchmarkId::new("refit", n), &n, |b, _| {
                b.iter_batched(
                    || refit.clone(),
                    |mut o| black_box(o.ask(&[]).expect("ask")),
                    BatchSize::LargeInput,
                )
            });
            drop(refit);
            let inc = prepared(d, n, 1_000_000);
            group.bench_with_input(BenchmarkId::new("incremental", n), &n, |b, _| {
                b.iter_batched(
                    || inc.clone(),
                    |mut o| black_box(o.ask(&[]).expect("ask")),
                    BatchSize::LargeInput,
                )
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_ask);
criterion_main!(benches);
