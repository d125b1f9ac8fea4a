//! Cancellation ([`bo_core::cancel`]): an interrupt that fires after N checks stops DIRECT,
//! L-BFGS-B, a large MAP fit and an optimizer `ask` at the next check with
//! `Error::Interrupted`, and an interrupted `ask` leaves the optimizer as it was.

use bo_core::Error;
use bo_core::cancel::{Interrupt, Never};
use bo_core::direct::{self, DirectOptions};
use bo_core::gp::{FitOptions, GaussianProcess, Hyperparameters, MeanFunction};
use bo_core::kernel::KernelKind;
use bo_core::lbfgs::{self, LbfgsOptions};
use bo_core::optimizer::{Optimizer, OptimizerConfig};
use bo_core::rng::Rng;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Fires from check `n + 1` on and counts every check.
struct AfterChecks {
    n: usize,
    checks: AtomicUsize,
}

impl AfterChecks {
    fn new(n: usize) -> Self {
        AfterChecks {
            n,
            checks: AtomicUsize::new(0),
        }
    }

    fn checks(&self) -> usize {
        self.checks.load(Ordering::SeqCst)
    }
}

impl Interrupt for AfterChecks {
    fn should_stop(&self) -> bool {
        self.checks.fetch_add(1, Ordering::SeqCst) >= self.n
    }
}

#[test]
fn direct_stops_before_the_iteration_after_the_interrupt() {
    let bounds = [(-1.0, 1.0); 3];
    let opts = DirectOptions {
        max_evals: Some(100_000),
        ..DirectOptions::default()
    };
    let f = |x: &[f64]| Ok(x.iter().map(|v| (v - 0.1).powi(2)).sum::<f64>());
    let full = direct::minimize(f, &bounds, &opts).unwrap();
    for n in [0usize, 1, 5] {
        let stop = AfterChecks::new(n);
        let mut batches = 0;
        let r = direct::minimize_batch_with_interrupt(
            |xs, out| {
                batches += 1;
                for (x, o) in xs.chunks_exact(3).zip(out.iter_mut()) {
                    *o = f(x)?;
                }
                Ok(())
            },
            &bounds,
            &opts,
            &stop,
        );
        assert_eq!(r.unwrap_err(), Error::Interrupted);
        // The initial sampling, then one batch per iteration that passed its check.
        assert_eq!((batches, stop.checks()), (n + 1, n + 1));
        assert!(n + 1 < full.nit);
    }
    // A flag that never fires changes nothing.
    let flag = AtomicBool::new(false);
    let same = direct::minimize_with_interrupt(f, &bounds, &opts, &flag).unwrap();
    assert_eq!((same.x, same.nfev), (full.x, full.nfev));
}

#[test]
fn lbfgs_stops_at_the_next_iteration() {
    let rosenbrock = |x: &[f64], g: &mut [f64]| {
        let (a, b) = (1.0 - x[0], x[1] - x[0] * x[0]);
        g[0] = -2.0 * a - 400.0 * x[0] * b;
        g[1] = 200.0 * b;
        Ok(a * a + 100.0 * b * b)
    };
    let opts = LbfgsOptions::default();
    let full = lbfgs::minimize(rosenbrock, &[-1.2, 1.0], None, &opts).unwrap();
    assert!(full.nit > 20);
    let stop = AfterChecks::new(10);
    let r = lbfgs::minimize_with_interrupt(rosenbrock, &[-1.2, 1.0], None, &opts, &stop);
    assert_eq!(r.unwrap_err(), Error::Interrupted);
    assert_eq!(stop.checks(), 11);
    let same = lbfgs::minimize_with_interrupt(rosenbrock, &[-1.2, 1.0], None, &opts, &Never);
    assert_eq!(same.unwrap().x, full.x);
}

#[test]
fn a_large_map_fit_stops_promptly_and_leaves_the_gp_unchanged() {
    let (n, d) = (400, 5);
    let mut rng = Rng::new(9);
    let x: Vec<f64> = (0..n * d).map(|_| rng.uniform()).collect();
    let y: Vec<f64> = x
        .chunks_exact(d)
        .map(|r| (4.0 * r[0]).sin() + r[1] * r[2] + 0.05 * rng.normal())
        .collect();
    let init = Hyperparameters::isotropic(d, 0.5, 1.0, 1e-2);
    let mut gp =
        GaussianProcess::new(KernelKind::Matern52, &init, MeanFunction::Zero, &x, &y).unwrap();
    let before = gp.log_hyperparameters();
    let opts = FitOptions {
        restarts: 6,
        ..FitOptions::default()
    };
    let stop = AfterChecks::new(8);
    let r = gp.optimize_hyperparameters_with_interrupt(&opts, &stop);
    assert_eq!(r.unwrap_err(), Error::Interrupted);
    // Each start sees the interrupt at most once and stops there: at most one check past
    // the firing one per start. An uninterrupted fit makes hundreds (one per iteration).
    assert!(
        stop.checks() <= 8 + opts.restarts,
        "{} checks",
        stop.checks()
    );
    assert_eq!(gp.log_hyperparameters(), before);
    let err = Error::Interrupted;
    assert!(!err.is_invalid_input() && err.to_string().contains("interrupted"));
}

fn objective(x: &[f64]) -> f64 {
    x.iter()
        .enumerate()
        .map(|(i, v)| (v - 0.2 * i as f64).powi(2))
        .sum::<f64>()
        + (5.0 * x[0]).sin()
}

/// An optimizer on 4-D with 110 observations (so the local starts run in parallel).
fn loaded_optimizer() -> Optimizer {
    let mut cfg = OptimizerConfig::new(vec![(-1.0, 1.0); 4]);
    cfg.inner.direct_evals_per_dim = 100;
    let mut opt = Optimizer::new(cfg).unwrap();
    let mut rng = Rng::new(4);
    for _ in 0..110 {
        let x: Vec<f64> = (0..4).map(|_| rng.uniform_in(-1.0, 1.0)).collect();
        opt.tell(&x, objective(&x)).unwrap();
    }
    opt.set_init_used(usize::MAX);
    opt
}

#[test]
fn an_interrupted_ask_stops_and_the_next_ask_is_unchanged() {
    // How many checks one uninterrupted ask makes (refit, DIRECT, L-BFGS-B starts).
    let counter = AfterChecks::new(usize::MAX);
    let mut reference = loaded_optimizer();
    let want = reference.ask_with_interrupt(&[], &counter).unwrap();
    let total = counter.checks();
    assert!(total > 50, "{total} checks");
    assert_eq!(loaded_optimizer().ask(&[]).unwrap(), want);
    // Interrupts inside the refit, inside DIRECT and in the last local start.
    for n in [0, total / 4, total / 2, total - 1] {
        let mut opt = loaded_optimizer();
        let stop = AfterChecks::new(n);
        let r = opt.ask_with_interrupt(&[], &stop);
        assert_eq!(
            r.unwrap_err(),
            Error::Interrupted,
            "fired after {n} of {total}"
        );
        assert_eq!(
            opt.ask(&[]).unwrap(),
            want,
            "after an interrupt at {n} of {total}"
        );
    }
    // A budget equal to the count is never exceeded.
    let exact = AfterChecks::new(total);
    assert_eq!(
        loaded_optimizer().ask_with_interrupt(&[], &exact).unwrap(),
        want
    );
}

#[test]
fn an_interrupted_initial_design_ask_hands_out_nothing() {
    let mut opt = Optimizer::new(OptimizerConfig::new(vec![(0.0, 1.0); 2])).unwrap();
    opt.tell(&[0.3, 0.4], 1.0).unwrap();
    // The design point needs the model (for its reported prediction): the refit is stopped.
    let r = opt.ask_with_interrupt(&[], &|| true);
    assert_eq!(r.unwrap_err(), Error::Interrupted);
    assert_eq!(opt.init_used(), 0);
    let s = opt.ask(&[]).unwrap();
    assert_eq!(opt.init_used(), 1);
    let mut fresh = Optimizer::new(OptimizerConfig::new(vec![(0.0, 1.0); 2])).unwrap();
    fresh.tell(&[0.3, 0.4], 1.0).unwrap();
    let f = fresh.ask(&[]).unwrap();
    // (The acquisition field of a design point is NaN, so compare the others.)
    assert_eq!(
        (f.x, f.mean, f.std, f.band95),
        (s.x, s.mean, s.std, s.band95)
    );
}
