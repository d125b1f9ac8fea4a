//! 10 seeds x 60 s of one gait: `cargo run --example robust -- [8 params] [n_seeds] [duration]`
use fox_sim::{EpisodeConfig, GaitParams, simulate_batch};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let p = if args.len() >= 8 {
        GaitParams::from_array(&args[..8]).unwrap()
    } else {
        GaitParams::HAND_TUNED
    };
    let n = args.get(8).copied().unwrap_or(10.0) as u64;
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
    config.duration = args.get(9).copied().unwrap_or(60.0);
    let seeds: Vec<u64> = (0..n).collect();
    let res = simulate_batch(&vec![p; n as usize], &seeds, &config).unwrap();
    let falls = res.iter().filter(|r| r.fell).count();
    for r in &res {
        println!(
            "seed {:2}: v={:.3} fell={} t_fall={:?} steps={} L={:.3} cv={:.3} flight={:.3} cot={:.2}",
            r.seed,
            r.mean_velocity,
            r.fell,
            r.fall_time,
            r.steps,
            r.mean_step_length,
            r.step_variability,
            r.flight_fraction,
            r.cost_of_transport
        );
    }
    let v: Vec<f64> = res.iter().map(|r| r.mean_velocity).collect();
    println!(
        "falls {falls}/{n}, mean v {:.3}",
        v.iter().sum::<f64>() / n as f64
    );
}
