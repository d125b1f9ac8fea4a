//! # bo-core
//!
//! The numerical core of gaitbo: Gaussian-process regression with an SE-ARD (or Matérn)
//! kernel and MAP hyperparameters, acquisition functions, and the two inner optimizers of
//! Calandra et al. (2014), DIRECT and L-BFGS-B, all written here on top of `nalgebra`.
//!
//! Data flows one way: objective → GP ([`gp`]) → acquisition ([`acquisition`]) → DIRECT
//! ([`direct`]) → L-BFGS-B ([`lbfgs`]) → next point, the last two composed by [`acqopt`].
//! All floating point is `f64`; all randomness goes through an explicit [`rng::Rng`]. No
//! Python is involved: the `gaitbo` Python package is a thin binding of this crate
//! (`crates/gaitbo-py`).
//!
//! # The ask/tell loop (the paper's Algorithm 1)
//!
//! [`optimizer::Optimizer`] is a state machine: [`ask`](optimizer::Optimizer::ask) fits the
//! model and returns the next point, the caller evaluates it (one robot trial),
//! [`tell`](optimizer::Optimizer::tell) records the value. Points are in the caller's units;
//! the optimizer *minimizes*.
//!
//! ```
//! use bo_core::optimizer::{Optimizer, OptimizerConfig, Source};
//! use std::f64::consts::PI;
//!
//! // Branin on [-5, 10] x [0, 15]; minimum 0.398 (bo-problems has it with its optima).
//! let branin = |x: &[f64]| {
//!     let t = x[1] - 5.1 / (4.0 * PI * PI) * x[0] * x[0] + 5.0 / PI * x[0] - 6.0;
//!     t * t + 10.0 * (1.0 - 1.0 / (8.0 * PI)) * x[0].cos() + 10.0
//! };
//! let mut cfg = OptimizerConfig::new(vec![(-5.0, 10.0), (0.0, 15.0)]);
//! cfg.seed = 1;
//! cfg.inner.direct_evals_per_dim = 100; // a smaller acquisition search keeps the doc test fast
//! let mut opt = Optimizer::new(cfg)?;
//! for _ in 0..15 {
//!     let s = opt.ask(&[])?; // no other points pending
//!     assert!(s.source == Source::Init || s.mean.is_finite()); // the model's prediction at x
//!     opt.tell(&s.x, branin(&s.x))?;
//! }
//! // The recommendation: the evaluated point with the lowest posterior mean.
//! let rec = opt.recommend()?;
//! assert!(branin(&rec.x) < 10.0, "f = {}", branin(&rec.x)); // f* = 0.398
//! # Ok::<(), bo_core::Error>(())
//! ```
//!
//! # The pieces on their own
//!
//! * [`gp::GaussianProcess`]: exact GP regression, `new` (given hyperparameters), `fit` (MAP),
//!   `predict`, `predict_with_grad`, `add_observation` (O(n²)); see the [`gp`] module example.
//! * [`kernel`]: the stationary ARD kernels (SE-ARD, Matérn-5/2, Matérn-3/2), one file each
//!   behind the [`kernel::StationaryKernel`] trait and the [`kernel::KernelKind`] registry.
//! * [`acquisition`]: GP-UCB (with the schedule of Srinivas et al.), UCB, EI, PI with
//!   gradients, one file each behind the [`acquisition::AcquisitionFunction`] trait.
//! * [`acqopt::AcquisitionOptimizer`]: DIRECT then L-BFGS-B on any acquisition or closure,
//!   each stage replaceable; the optimizer's inner loop (example there).
//! * [`direct::minimize`]: DIRECT / DIRECT-L on a box, derivative-free (example there).
//! * [`lbfgs::minimize`]: L-BFGS-B with box bounds and a user gradient (example there).
//! * [`cancel`]: stop long work from outside ([`cancel::Interrupt`]), e.g.
//!   [`optimizer::Optimizer::ask_with_interrupt`].
//! * [`transform`]: the monotone output transforms; [`design`]: uniform, LHS, Sobol designs.
//!
//! The benchmark problems (test functions with known optima, the paper's stochastic LQR) are
//! the crate `bo-problems` (`crates/bo-problems`).
//!
//! Errors are [`Error`]: `InvalidArgument { name, message }` for bad input (naming the
//! argument and the value), `NotPositiveDefinite`, `NonFinite`, `Aborted` (a callback asked
//! to stop) and `Interrupted` (the caller's [`cancel::Interrupt`] did). Nothing in this crate
//! panics on bad input.
//!
//! Runnable programs: `cargo run --example ask_tell`, `--example gp_fit`,
//! `--example direct_lbfgs`, `--example custom_acquisition` (in `crates/bo-core/examples/`).
//! The guide is `docs/rust.md`.

pub mod acqopt;
pub mod acquisition;
pub mod cancel;
pub mod design;
pub mod direct;
pub mod error;
pub mod fall;
pub mod gp;
pub mod kernel;
pub mod lbfgs;
pub mod ledger;
pub mod optimizer;
pub mod rng;
pub mod settings;
pub mod special;
pub mod study;
pub mod transform;

pub use error::{Error, Result};
