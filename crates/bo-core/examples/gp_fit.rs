//! Fit a GP with MAP hyperparameters and predict: `cargo run --example gp_fit`.
//!
//! 25 noisy samples of sin(6 x) on [0, 1]; prints the fitted hyperparameters and the
//! posterior mean and 95% band on a grid, next to the true function.
use bo_core::Result;
use bo_core::gp::{FitOptions, GaussianProcess, Hyperparameters, MeanFunction};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;

fn main() -> Result<()> {
    let mut rng = Rng::new(3);
    // Inputs are row-major n x d slices; here d = 1.
    let x: Vec<f64> = (0..25).map(|_| rng.uniform()).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|v| (6.0 * v).sin() + 0.1 * rng.normal())
        .collect();

    // The first start of the MAP fit: length-scale 0.5, signal variance 1, noise variance 0.01.
    let init = Hyperparameters::isotropic(1, 0.5, 1.0, 1e-2);
    let (gp, report) = GaussianProcess::fit(
        KernelKind::SeArd,
        &init,
        MeanFunction::Zero,
        &x,
        &y,
        &FitOptions::default(), // prior: docs/concepts.md; 5 L-BFGS-B starts
    )?;
    let h = gp.hyperparameters();
    println!(
        "MAP: length-scale {:.3}, signal std {:.3}, noise std {:.3} (true 0.1); log posterior {:.2}, {} evaluations",
        h.lengthscales[0],
        h.signal_variance.sqrt(),
        h.noise_variance.sqrt(),
        report.log_posterior,
        report.nfev
    );

    let grid: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
    let (mean, var) = gp.predict(&grid, false)?; // latent f: without the noise variance
    println!("   x    true    mean   95% band");
    for ((g, m), v) in grid.iter().zip(&mean).zip(&var) {
        let half = 1.96 * v.sqrt();
        println!(
            "{g:4.1} {:7.3} {m:7.3}  [{:.3}, {:.3}]",
            (6.0 * g).sin(),
            m - half,
            m + half
        );
    }
    Ok(())
}
