//! The ask/tell loop of the paper's Algorithm 1 on a function of your own.
//!
//! `cargo run --example ask_tell -- [evaluations] [seed]` (defaults 30 and 0).
//! The objective here is a noisy 2-D bowl; replace `experiment` with your trial.
use bo_core::Result;
use bo_core::optimizer::{Optimizer, OptimizerConfig, Source};
use bo_core::rng::Rng;

/// One noisy trial at `x` (user units): the cost to minimize. Minimum 0 at (0.6, -1.2).
fn experiment(x: &[f64], noise: &mut Rng) -> f64 {
    (x[0] - 0.6).powi(2) + 0.5 * (x[1] + 1.2).powi(2) + 0.01 * noise.normal()
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n_evals: usize = args.first().map_or(30, |a| a.parse().expect("evaluations"));
    let seed: u64 = args.get(1).map_or(0, |a| a.parse().expect("seed"));

    // The box in the user's units; everything else is the paper's set-up (SE-ARD kernel, MAP
    // hyperparameters, GP-UCB, DIRECT then L-BFGS-B, n_init = d + 1 uniform random points).
    let mut cfg = OptimizerConfig::new(vec![(0.0, 1.0), (-3.0, 3.0)]);
    cfg.seed = seed;
    let mut opt = Optimizer::new(cfg)?;
    let mut noise = Rng::new(seed ^ 0x5eed);

    for k in 0..n_evals {
        let s = opt.ask(&[])?; // `&[]`: no other evaluations are running
        let y = experiment(&s.x, &mut noise);
        match s.source {
            Source::Init => println!("{k:3} init x = {:?} -> {y:.4}", s.x),
            Source::Bo => println!(
                "{k:3} bo   x = [{:.3}, {:.3}] -> {y:.4} (predicted {:.4} +/- {:.4}, kappa {:.2})",
                s.x[0],
                s.x[1],
                s.mean,
                s.std,
                s.kappa.unwrap_or(f64::NAN)
            ),
        }
        opt.tell(&s.x, y)?;
    }
    let rec = opt.recommend()?;
    println!(
        "recommended x = [{:.3}, {:.3}]: posterior mean {:.4} +/- {:.4} (true optimum (0.6, -1.2))",
        rec.x[0], rec.x[1], rec.mean, rec.std
    );
    Ok(())
}
