//! # bo-problems
//!
//! Problems to optimize with [`bo_core`], kept out of the engine crate:
//!
//! * [`testfns`]: benchmark functions with their bounds and known global minima (Branin,
//!   Goldstein-Price, six-hump camel, Shekel-5/7/10, Hartmann-3/6, and Rastrigin, Rosenbrock
//!   and the sphere in any dimension);
//! * [`lqr`]: the stochastic linear-quadratic regulator of Calandra et al. (2014), Section
//!   3.1, with its exact expected cost and optimal gain (from the discrete algebraic Riccati
//!   equation).
//!
//! ```
//! use bo_core::optimizer::{Optimizer, OptimizerConfig};
//! use bo_problems::testfns;
//!
//! let branin = testfns::branin();
//! let mut cfg = OptimizerConfig::new(branin.bounds.clone());
//! cfg.inner.direct_evals_per_dim = 100; // a smaller acquisition search keeps the doc test fast
//! let mut opt = Optimizer::new(cfg)?;
//! for _ in 0..12 {
//!     let s = opt.ask(&[])?;
//!     opt.tell(&s.x, branin.eval(&s.x))?;
//! }
//! assert!(branin.eval(&opt.recommend()?.x) < 10.0); // f* = 0.398
//! # Ok::<(), bo_core::Error>(())
//! ```

pub mod lqr;
pub mod testfns;
