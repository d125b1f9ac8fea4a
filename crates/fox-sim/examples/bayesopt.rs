//! Bayesian gait optimization of Fox from Rust alone: bo-core's ask/tell optimizer on
//! fox-sim's eq. 13, the loop that `gaitbo fox` runs from Python.
//!
//! `cargo run --example bayesopt -- [evaluations] [seed]` (defaults 30,
//! 0). Evaluation `k` simulates 3 runs of 12 s with the noise seeds `run_seed(1000 seed + k, i)`.
use bo_core::Result;
use bo_core::optimizer::{Optimizer, OptimizerConfig};
use fox_sim::{EpisodeConfig, GaitParams, PARAMETERS, objective};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n_evals: usize = args.first().map_or(30, |a| a.parse().expect("evaluations"));
    let seed: u64 = args.get(1).map_or(0, |a| a.parse().expect("seed"));

    // The 8 parameters and their bounds: hip thresholds in paper degrees, duties in [0, 1].
    let bounds: Vec<(f64, f64)> = PARAMETERS.iter().map(|p| (p.lo, p.hi)).collect();
    let mut cfg = OptimizerConfig::new(bounds);
    cfg.seed = seed;
    cfg.n_init = 3; // the paper's three random gaits
    let mut opt = Optimizer::new(cfg)?;
    let config = EpisodeConfig::default();

    let mut best = f64::INFINITY;
    for k in 0..n_evals {
        let s = opt.ask(&[])?;
        let gait = GaitParams::from_array(&s.x)?;
        let f = objective(&gait, 3, 1000 * seed + k as u64, &config)?; // -mean speed, m/s
        best = best.min(f);
        println!(
            "eval {:3} [{}] speed {:.3} m/s, best {:.3} m/s",
            k + 1,
            s.source.name(),
            -f,
            -best
        );
        opt.tell(&s.x, f)?;
    }
    let rec = opt.recommend()?;
    let names: Vec<&str> = PARAMETERS.iter().map(|p| p.name).collect();
    println!(
        "recommended gait (posterior mean {:.3} m/s): {:?} = {:.3?}",
        -rec.mean, names, rec.x
    );
    Ok(())
}
