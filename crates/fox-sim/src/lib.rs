//! # fox-sim
//!
//! A rapier2d planar simulator of Fox, the boom-mounted bio-inspired biped of Calandra et al.
//! (2014), with its four-state finite-state-machine controller and the paper's objective.
//!
//! An *episode* releases the robot, waits for the first touchdown and walks it for
//! [`EpisodeConfig::duration`] seconds (12 in the paper) under the gait [`GaitParams`]: four
//! hip-angle thresholds of the FSM (paper degrees) and four motor duties in `[0, 1]`. The
//! result ([`EpisodeResult`]) has the distance (m), mean velocity (m/s), falls, steps, energy
//! (J) and more. [`objective`] is the paper's eq. 13: minus the mean velocity over `n_runs`
//! episodes with different noise (run `i` uses the seed [`run_seed`]`(seed, i)`), run in
//! parallel; the same seed gives the same result bit for bit.
//!
//! ```
//! use fox_sim::{EpisodeConfig, GaitParams, objective, run_episode};
//!
//! // A 2-s walk keeps the doc test fast; the paper's episodes are 12 s (the default).
//! let config = EpisodeConfig { duration: 2.0, ..EpisodeConfig::default() };
//! let run = run_episode(&GaitParams::HAND_TUNED, 0, &config)?;
//! assert!(!run.fell && run.mean_velocity > 0.2, "{:.3} m/s", run.mean_velocity);
//! assert!((run.distance / config.duration - run.mean_velocity).abs() < 1e-9);
//!
//! let f = objective(&GaitParams::HAND_TUNED, 2, 0, &config)?; // eq. 13, 2 runs
//! assert!(f < -0.2);
//! // Bad input is an error naming the argument, never a panic.
//! assert!(GaitParams::from_array(&[0.0; 8]).is_err());
//! # Ok::<(), bo_core::Error>(())
//! ```
//!
//! Modules: [`robot`] (geometry, masses, the assumptions), [`motor`] (DC motor model),
//! [`controller`] (FSM and the eight parameters), [`environment`] (friction, slope, replaced
//! motors), [`world`] (the rapier state, the only place that steps it), [`episode`] (one
//! experiment, metrics, the objective, parallel batches). Example programs are in
//! `crates/fox-sim/examples/` (`cargo run --example walk`, `random_search`, ...);
//! the model and its measured numbers are in `docs/fox-sim.md`, the Rust guide in
//! `docs/rust.md`.

// The four joints and two legs live in small parallel arrays (`[LH, LK, RH, RK]` angles,
// speeds, motors, bodies); indexing them by joint number reads better than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod controller;
pub mod environment;
pub mod episode;
pub mod motor;
pub mod robot;
pub mod world;

pub use controller::{ControllerConfig, GaitParams, PARAMETERS, ParamSpec, State};
pub use environment::Environment;
pub use episode::{
    EpisodeConfig, EpisodeResult, NoiseConfig, Recording, objective, objective_runs, run_episode,
    run_seed, simulate_batch,
};
pub use motor::{DcMotor, MotorConfig};
pub use robot::RobotConfig;
pub use world::SolverConfig;
