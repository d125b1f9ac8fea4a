//! Episode-level contracts: determinism, thread-count independence, the objective, the
//! hand-tuned gait, random parameter sets, environments and input validation.

use bo_core::rng::Rng;
use fox_sim::{
    EpisodeConfig, EpisodeResult, GaitParams, PARAMETERS, objective, objective_runs, run_episode,
    run_seed, simulate_batch,
};

fn short(duration: f64) -> EpisodeConfig {
    EpisodeConfig {
        duration,
        ..EpisodeConfig::default()
    }
}

fn random_gaits(n: usize, seed: u64) -> Vec<GaitParams> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            let x: Vec<f64> = PARAMETERS
                .iter()
                .map(|s| rng.uniform_in(s.lo, s.hi))
                .collect();
            GaitParams::from_array(&x).unwrap()
        })
        .collect()
}

fn same(a: &EpisodeResult, b: &EpisodeResult) -> bool {
    // Bit-for-bit, NaN included.
    let bits = |r: &EpisodeResult| {
        [
            r.distance,
            r.energy,
            r.positive_work,
            r.step_variability,
            r.step_time_variability,
            r.flight_fraction,
        ]
        .map(f64::to_bits)
    };
    bits(a) == bits(b) && a.steps == b.steps && a.fell == b.fell && a.fall_time == b.fall_time
}

#[test]
fn same_seed_same_result_bit_for_bit() {
    let c = short(3.0);
    let a = run_episode(&GaitParams::HAND_TUNED, 17, &c).unwrap();
    let b = run_episode(&GaitParams::HAND_TUNED, 17, &c).unwrap();
    assert!(same(&a, &b));
    let other = run_episode(&GaitParams::HAND_TUNED, 18, &c).unwrap();
    assert_ne!(a.distance.to_bits(), other.distance.to_bits());
}

#[test]
fn batches_do_not_depend_on_the_thread_count() {
    let c = short(2.0);
    let gaits = random_gaits(12, 5);
    let seeds: Vec<u64> = (0..12).collect();
    let run_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| simulate_batch(&gaits, &seeds, &c).unwrap())
    };
    let one = run_with(1);
    let three = run_with(3);
    for (i, (a, b)) in one.iter().zip(&three).enumerate() {
        assert!(same(a, b), "episode {i} differs between 1 and 3 threads");
        let alone = run_episode(&gaits[i], seeds[i], &c).unwrap();
        assert!(same(a, &alone), "episode {i} differs from a lone run");
    }
}

#[test]
fn objective_is_minus_the_mean_velocity_of_the_replayable_runs() {
    let c = short(3.0);
    let f = objective(&GaitParams::HAND_TUNED, 3, 9, &c).unwrap();
    let v: Vec<f64> = (0..3)
        .map(|i| {
            run_episode(&GaitParams::HAND_TUNED, run_seed(9, i), &c)
                .unwrap()
                .mean_velocity
        })
        .collect();
    assert_eq!(f, -(v[0] + v[1] + v[2]) / 3.0);
    let runs = objective_runs(&GaitParams::HAND_TUNED, 3, 9, &c).unwrap();
    assert_eq!(runs[1].seed, run_seed(9, 1));
    assert!(objective(&GaitParams::HAND_TUNED, 0, 9, &c).is_err());
}

#[test]
fn hand_tuned_walks_the_papers_12_s_episodes() {
    let c = EpisodeConfig::default();
    let runs = objective_runs(&GaitParams::HAND_TUNED, 3, 0, &c).unwrap();
    for r in &runs {
        assert!(!r.fell, "seed {} fell at {:?}", r.seed, r.fall_time);
        assert!(
            r.mean_velocity > 0.3,
            "seed {}: {} m/s",
            r.seed,
            r.mean_velocity
        );
        assert!(r.steps > 20 && r.mean_step_length > 0.05, "{r:?}");
        assert!(
            r.flight_fraction < 0.1,
            "a walk, not a run: {}",
            r.flight_fraction
        );
        assert!(r.cost_of_transport.is_finite() && r.cost_of_transport > 0.0);
    }
}

/// The walking criterion: 60 s in at least 9 of 10 seeds at a steady speed.
/// About 10 s of CPU in the dev profile: `cargo test -p fox-sim -- --ignored`.
#[test]
#[ignore]
fn hand_tuned_walks_60_s_in_9_of_10_seeds() {
    let c = short(60.0);
    let seeds: Vec<u64> = (0..10).collect();
    let runs = simulate_batch(&vec![GaitParams::HAND_TUNED; 10], &seeds, &c).unwrap();
    let ok: Vec<&EpisodeResult> = runs
        .iter()
        .filter(|r| !r.fell && r.mean_velocity > 0.3)
        .collect();
    assert!(ok.len() >= 9, "{} of 10 walked", ok.len());
    let v: Vec<f64> = ok.iter().map(|r| r.mean_velocity).collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        v.iter().all(|x| (x - mean).abs() < 0.25 * mean),
        "speeds {v:?}"
    );
}

#[test]
fn many_random_parameter_sets_give_finite_results() {
    // 1000 uniform random gaits (3-s episodes to keep the test quick): no NaN, no panic,
    // and walking is rare but the search space is not dead.
    let c = short(3.0);
    let gaits = random_gaits(1000, 2024);
    let seeds: Vec<u64> = (0..1000).collect();
    let runs = simulate_batch(&gaits, &seeds, &c).unwrap();
    for r in &runs {
        assert!(
            r.distance.is_finite() && r.energy.is_finite() && r.energy >= 0.0,
            "{r:?}"
        );
        assert!(r.walked_time <= 3.0 + 1e-9);
    }
    let falls = runs.iter().filter(|r| r.fell).count();
    assert!(falls > 300, "falls should be common: {falls} of 1000");
}

#[test]
fn environment_changes_the_walk() {
    let mut c = short(6.0);
    c.noise = fox_sim::NoiseConfig::none();
    let base = run_episode(&GaitParams::HAND_TUNED, 0, &c).unwrap();
    c.environment.slope_deg = 4.0;
    let uphill = run_episode(&GaitParams::HAND_TUNED, 0, &c).unwrap();
    assert!(
        uphill.distance < base.distance,
        "{} vs {}",
        uphill.distance,
        base.distance
    );
    c.environment.slope_deg = 0.0;
    c.environment.motor_gain = [0.6, 1.0, 0.6, 1.0];
    c.environment.motor_friction = [0.1; 4];
    let replaced = run_episode(&GaitParams::HAND_TUNED, 0, &c).unwrap();
    assert!(replaced.distance != base.distance);
    assert_eq!(replaced.motor_gains, [0.6, 1.0, 0.6, 1.0]);
}

#[test]
fn bad_configuration_names_the_argument() {
    let mut c = EpisodeConfig::default();
    c.environment.friction = -0.1;
    let e = run_episode(&GaitParams::HAND_TUNED, 0, &c)
        .unwrap_err()
        .to_string();
    assert!(e.contains("friction") && e.contains("-0.1"), "{e}");
    let mut c = EpisodeConfig::default();
    c.solver.dt = 0.0;
    assert!(
        run_episode(&GaitParams::HAND_TUNED, 0, &c)
            .unwrap_err()
            .to_string()
            .contains("dt")
    );
    let mut c = EpisodeConfig::default();
    c.robot.spring_stiffness = f64::NAN;
    let e = run_episode(&GaitParams::HAND_TUNED, 0, &c)
        .unwrap_err()
        .to_string();
    assert!(e.contains("spring_stiffness"), "{e}");
    let e = simulate_batch(
        &[GaitParams::HAND_TUNED],
        &[1, 2],
        &EpisodeConfig::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("seeds"), "{e}");
}
