//! Uniform random parameter sets: share that walks and the best ones.
//! `cargo run --example random_search -- [n] [seed]`
use bo_core::rng::Rng;
use fox_sim::{EpisodeConfig, GaitParams, PARAMETERS, simulate_batch};

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let n = args.first().copied().unwrap_or(1000) as usize;
    let seed = args.get(1).copied().unwrap_or(1);
    let mut rng = Rng::new(seed);
    let params: Vec<GaitParams> = (0..n)
        .map(|_| {
            let x: Vec<f64> = PARAMETERS
                .iter()
                .map(|s| rng.uniform_in(s.lo, s.hi))
                .collect();
            GaitParams::from_array(&x).unwrap()
        })
        .collect();
    let seeds: Vec<u64> = (0..n as u64).collect();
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
    let t0 = std::time::Instant::now();
    let res = simulate_batch(&params, &seeds, &config).unwrap();
    let el = t0.elapsed().as_secs_f64();
    let walk = res.iter().filter(|r| r.mean_velocity > 0.1).count();
    let fell = res.iter().filter(|r| r.fell).count();
    let early = res.iter().filter(|r| r.fell && r.steps <= 2).count();
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| {
        res[b]
            .mean_velocity
            .partial_cmp(&res[a].mean_velocity)
            .unwrap()
    });
    println!(
        "n={n} walking(>0.1)={walk} ({:.1}%) fell={fell} early_falls={early} wall={el:.1}s",
        100.0 * walk as f64 / n as f64
    );
    for &i in idx.iter().take(12) {
        let r = &res[i];
        println!(
            "v={:.3} fell={} steps={} t_fall={:?} cot={:.2} x={:?}",
            r.mean_velocity,
            r.fell,
            r.steps,
            r.fall_time.map(|t| (t * 100.0).round() / 100.0),
            r.cost_of_transport,
            params[i].to_array().map(|v| (v * 100.0).round() / 100.0)
        );
    }
}
