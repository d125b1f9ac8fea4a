//! # bo-core
//!
//! The numerical core of gaitbo: Gaussian-process regression with an SE-ARD (or Matérn-5/2)
//! kernel and MAP hyperparameters, acquisition functions, and the two inner optimizers of
//! Calandra et al. (2014), DIRECT and L-BFGS-B, all written here on top of `nalgebra`.
//!
//! Data flows one way: objective → GP ([`gp`]) → acquisition → DIRECT ([`direct`]) →
//! L-BFGS-B ([`lbfgs`]) → next point. All floating point is `f64`; all randomness goes through
//! an explicit [`rng::Rng`]. No Python is involved: the `gaitbo` Python package is a thin
//! binding of this crate (`crates/gaitbo-py`).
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
//! use bo_core::testfns;
//!
//! let branin = testfns::branin();
//! let mut cfg = OptimizerConfig::new(branin.bounds.clone()); // [(-5, 10), (0, 15)]
//! cfg.seed = 1;
//! cfg.inner.direct_evals_per_dim = 100; // a smaller acquisition search keeps the doc test fast
//! let mut opt = Optimizer::new(cfg)?;
//! for _ in 0..15 {
//!     let s = opt.ask(&[])?; // no other points pending
//!     assert!(s.source == Source::Init || s.mean.is_finite()); // the model's prediction at x
//!     opt.tell(&s.x, branin.eval(&s.x))?;
//! }
//! // The recommendation: the evaluated point with the lowest posterior mean.
//! let rec = opt.recommend()?;
//! assert!(branin.eval(&rec.x) < 10.0, "f = {}", branin.eval(&rec.x)); // f* = 0.398
//! # Ok::<(), bo_core::Error>(())
//! ```
//!
//! # The pieces on their own
//!
//! * [`gp::GaussianProcess`]: exact GP regression, `new` (given hyperparameters), `fit` (MAP),
//!   `predict`, `predict_with_grad`, `add_observation` (O(n²)); see the [`gp`] module example.
//! * [`direct::minimize`]: DIRECT / DIRECT-L on a box, derivative-free (example there).
//! * [`lbfgs::minimize`]: L-BFGS-B with box bounds and a user gradient (example there).
//! * [`acquisition`]: GP-UCB (with the schedule of Srinivas et al.), EI, PI with gradients.
//! * [`transform`]: the monotone output transforms; [`design`]: uniform, LHS, Sobol designs;
//!   [`testfns`]: Branin, Hartmann, Shekel, ... with known optima; [`lqr`]: the paper's
//!   stochastic LQR problem.
//!
//! Errors are [`Error`]: `InvalidArgument { name, message }` for bad input (naming the
//! argument and the value), `NotPositiveDefinite`, `NonFinite`, and `Aborted` (a callback
//! asked to stop). Nothing in this crate panics on bad input.
//!
//! Runnable programs: `cargo run -p bo-core --example ask_tell`, `--example gp_fit`,
//! `--example direct_lbfgs` (in `crates/bo-core/examples/`). The guide is `docs/rust.md`.

pub mod acquisition;
pub mod design;
pub mod direct;
pub mod error;
pub mod gp;
pub mod kernel;
pub mod lbfgs;
pub mod ledger;
pub mod lqr;
pub mod optimizer;
pub mod rng;
pub mod settings;
pub mod special;
pub mod study;
pub mod testfns;
pub mod transform;

pub use error::{Error, Result};
