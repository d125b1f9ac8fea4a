//! DIRECT throughput: Hartmann-6 with a 2,000-evaluation budget and an 8-D quadratic (as cheap
//! as an objective gets, so this measures DIRECT's own overhead) with 5,000 evaluations.
//! Volume and length tolerances are off so that the evaluation budget binds.

use bo_core::direct::{DirectOptions, SelectionRule, minimize, minimize_batch};
use bo_problems::testfns;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn opts(max_evals: usize, locally_biased: bool, rule: SelectionRule) -> DirectOptions {
    DirectOptions {
        max_evals: Some(max_evals),
        locally_biased,
        rule,
        vol_tol: 0.0,
        len_tol: 0.0,
        ..Default::default()
    }
}

fn quadratic(x: &[f64]) -> f64 {
    x.iter()
        .enumerate()
        .map(|(i, v)| (1.0 + i as f64) * (v - 0.123 * (i as f64 + 1.0)).powi(2))
        .sum()
}

fn bench(c: &mut Criterion) {
    let h6 = testfns::hartmann6();
    let mut g = c.benchmark_group("direct");
    for (label, lb, rule) in [
        ("direct", false, SelectionRule::Scipy),
        ("direct_l", true, SelectionRule::Scipy),
        ("direct_hull", false, SelectionRule::ConvexHull),
    ] {
        let o = opts(2000, lb, rule);
        g.bench_function(format!("hartmann6_2000/{label}"), |b| {
            b.iter(|| minimize(|x| Ok(h6.eval(x)), black_box(&h6.bounds), &o).unwrap())
        });
    }
    let bounds = vec![(-1.0, 1.0); 8];
    for (label, lb) in [("direct", false), ("direct_l", true)] {
        let o = opts(5000, lb, SelectionRule::Scipy);
        g.bench_function(format!("quadratic8_5000/{label}"), |b| {
            b.iter(|| minimize(|x| Ok(quadratic(x)), black_box(&bounds), &o).unwrap())
        });
        g.bench_function(format!("quadratic8_5000/{label}_batch"), |b| {
            b.iter(|| {
                minimize_batch(
                    |xs, out| {
                        for (x, o) in xs.chunks_exact(8).zip(out.iter_mut()) {
                            *o = quadratic(x);
                        }
                        Ok(())
                    },
                    black_box(&bounds),
                    &o,
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
