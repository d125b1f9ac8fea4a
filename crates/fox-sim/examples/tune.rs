//! Hill-climb gait parameters on the 3-run objective, from a start point or random.
//! `cargo run --example tune -- [generations] [seed] [8 start params]`
use bo_core::rng::Rng;
use fox_sim::{EpisodeConfig, GaitParams, PARAMETERS, objective_runs};
use rayon::prelude::*;

fn score(p: &GaitParams, seed: u64, config: &EpisodeConfig, n: usize) -> (f64, usize) {
    let runs = objective_runs(p, n, seed, config).unwrap();
    let v = runs.iter().map(|r| r.mean_velocity).sum::<f64>() / n as f64;
    (v, runs.iter().filter(|r| r.fell).count())
}

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let gens = args.first().copied().unwrap_or(30.0) as usize;
    let seed = args.get(1).copied().unwrap_or(7.0) as u64;
    let nruns: usize = std::env::var("NRUNS")
        .map(|s| s.parse().unwrap())
        .unwrap_or(6);
    let mut config = EpisodeConfig::default();
    if let Ok(v) = std::env::var("SUPPLY") {
        config.robot.motor.supply_voltage = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("BOOM") {
        config.robot.boom_damping = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("GEAR") {
        config.robot.motor.gear_ratio = v.parse().unwrap();
    }
    let mut rng = Rng::new(seed);
    let mut best = if args.len() >= 10 {
        GaitParams::from_array(&args[2..10]).unwrap()
    } else {
        let cands: Vec<GaitParams> = (0..400)
            .map(|_| {
                GaitParams::from_array(
                    &PARAMETERS
                        .iter()
                        .map(|s| rng.uniform_in(s.lo, s.hi))
                        .collect::<Vec<_>>(),
                )
                .unwrap()
            })
            .collect();
        let scores: Vec<f64> = cands
            .par_iter()
            .map(|p| score(p, 1, &config, 1).0)
            .collect();
        let i = (0..cands.len())
            .max_by(|&a, &b| scores[a].partial_cmp(&scores[b]).unwrap())
            .unwrap();
        cands[i]
    };
    let mut best_s = score(&best, 1000, &config, nruns);
    println!(
        "start v={:.3} falls={} x={:?}",
        best_s.0,
        best_s.1,
        best.to_array()
    );
    let mut sigma = 0.12;
    for g in 0..gens {
        let cands: Vec<GaitParams> = (0..12)
            .map(|_| {
                let x: Vec<f64> = PARAMETERS
                    .iter()
                    .zip(best.to_array())
                    .map(|(s, v)| (v + sigma * (s.hi - s.lo) * rng.normal()).clamp(s.lo, s.hi))
                    .collect();
                GaitParams::from_array(&x).unwrap()
            })
            .collect();
        let eval_seed = 1000 + g as u64;
        let scores: Vec<(f64, usize)> = cands
            .par_iter()
            .map(|p| score(p, eval_seed, &config, nruns))
            .collect();
        let cur = score(&best, eval_seed, &config, nruns);
        let i = (0..cands.len())
            .max_by(|&a, &b| scores[a].0.partial_cmp(&scores[b].0).unwrap())
            .unwrap();
        if scores[i].0 > cur.0 {
            best = cands[i];
            best_s = scores[i];
            sigma = (sigma * 1.1).min(0.2);
        } else {
            best_s = cur;
            sigma = (sigma * 0.85).max(0.02);
        }
        println!(
            "gen {g}: v={:.3} falls={}/{nruns} sigma={sigma:.3} x={:?}",
            best_s.0,
            best_s.1,
            best.to_array().map(|v| (v * 1000.0).round() / 1000.0)
        );
    }
}
