//! GP benchmarks at n = 50, 200, 1000 training points in d = 8: MAP fits (5 starts at
//! n ≤ 200; one start at every n), one
//! log-posterior + gradient evaluation (the fit's inner step), batch prediction of 1,000
//! points, the acquisition search's batched prediction (2,000 candidates in DIRECT-sized
//! batches of 64 through one reused workspace) against 2,000 one-point predictions, one
//! allocation-free prediction with input gradients, and the O(n²) incremental add.
//!
//! Run: `cargo bench -p bo-core --bench gp` (sample counts are small so that the whole run takes
//! a few minutes; add `-- --quick` for a faster, rougher pass).

use std::hint::black_box;
use std::time::Duration;

use bo_core::gp::{
    BatchWorkspace, FitOptions, GaussianProcess, HyperPrior, Hyperparameters, MeanFunction,
};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;
use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};

const D: usize = 8;
const SIZES: [usize; 3] = [50, 200, 1000];

/// `n` points in the unit cube and standardized targets of a smooth function with noise.
fn data(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let x: Vec<f64> = (0..n * D).map(|_| rng.uniform()).collect();
    let mut y: Vec<f64> = x
        .chunks_exact(D)
        .map(|r| {
            (4.0 * r[0]).sin() + (r[1] - 0.5).powi(2) * 3.0 + r[2] * r[3] + 0.05 * rng.normal()
        })
        .collect();
    let m = y.iter().sum::<f64>() / n as f64;
    let s = (y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n as f64).sqrt();
    y.iter_mut().for_each(|v| *v = (*v - m) / s);
    (x, y)
}

fn hyp() -> Hyperparameters {
    Hyperparameters::isotropic(D, 0.5, 1.0, 1e-2)
}

fn bench_gp(c: &mut Criterion) {
    let mut g = c.benchmark_group("gp");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for &n in &SIZES {
        let (x, y) = data(n, n as u64);
        let gp =
            GaussianProcess::new(KernelKind::SeArd, &hyp(), MeanFunction::Zero, &x, &y).unwrap();

        // A full MAP fit (5 starts, the default) where it takes under a second or so; at every
        // size a single-start refit, the per-iteration cost of a warm-started BO refit.
        for starts in [5usize, 1] {
            if starts == 5 && n > 200 {
                continue;
            }
            let opts = FitOptions {
                restarts: starts,
                ..FitOptions::default()
            };
            let name = format!("fit_map_{starts}start{}", if starts > 1 { "s" } else { "" });
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    let (gp, _) = GaussianProcess::fit(
                        KernelKind::SeArd,
                        &hyp(),
                        MeanFunction::Zero,
                        &x,
                        &y,
                        &opts,
                    )
                    .unwrap();
                    black_box(gp.log_posterior())
                })
            });
        }

        let prior = HyperPrior::default();
        let theta = hyp().to_log();
        let mut grad = vec![0.0; D + 2];
        g.bench_with_input(BenchmarkId::new("log_posterior_and_grad", n), &n, |b, _| {
            b.iter(|| {
                black_box(
                    gp.log_posterior_at(black_box(&theta), Some(&prior), &mut grad)
                        .unwrap(),
                )
            })
        });

        let mut rng = Rng::new(99);
        let q: Vec<f64> = (0..1000 * D).map(|_| rng.uniform()).collect();
        let mut mu = vec![0.0; 1000];
        let mut var = vec![0.0; 1000];
        g.bench_with_input(BenchmarkId::new("predict_1000", n), &n, |b, _| {
            b.iter(|| {
                gp.predict_into(black_box(&q), false, &mut mu, &mut var)
                    .unwrap()
            })
        });

        let cand: Vec<f64> = (0..2000 * D).map(|_| rng.uniform()).collect();
        let mut bws = BatchWorkspace::default();
        let (mut bmu, mut bvar) = (vec![0.0; 64], vec![0.0; 64]);
        g.bench_with_input(
            BenchmarkId::new("predict_batch_2000_by_64", n),
            &n,
            |b, _| {
                b.iter(|| {
                    for (k, chunk) in black_box(&cand).chunks(64 * D).enumerate() {
                        let m = chunk.len() / D;
                        gp.predict_batch(chunk, &mut bws, &mut bmu[..m], &mut bvar[..m]);
                        black_box(bvar[k % m]);
                    }
                })
            },
        );
        let mut ws = gp.workspace();
        g.bench_with_input(BenchmarkId::new("predict_one_x2000", n), &n, |b, _| {
            b.iter(|| {
                let mut s = 0.0;
                for p in black_box(&cand).chunks_exact(D) {
                    s += gp.predict_one(p, &mut ws).1;
                }
                black_box(s)
            })
        });
        let (mut dmu, mut dvar) = (vec![0.0; D], vec![0.0; D]);
        g.bench_with_input(BenchmarkId::new("predict_with_grad_1pt", n), &n, |b, _| {
            b.iter(|| {
                black_box(gp.predict_with_grad(black_box(&q[..D]), &mut ws, &mut dmu, &mut dvar))
            })
        });

        let newx: Vec<f64> = (0..D).map(|_| rng.uniform()).collect();
        g.bench_with_input(BenchmarkId::new("add_observation", n), &n, |b, _| {
            b.iter_batched(
                || gp.clone(),
                |mut gp| {
                    gp.add_observation(black_box(&newx), 0.3).unwrap();
                    gp
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench_gp);
criterion_main!(benches);
