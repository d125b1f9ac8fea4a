//! Acquisition functions: GP-UCB (the paper's eq. 7), expected improvement and probability of
//! improvement, each with an analytic gradient.
//!
//! # Conventions
//!
//! We **minimize** the objective, and the inner optimizer (DIRECT, then L-BFGS-B) **minimizes**
//! the acquisition value `alpha(x)`. Every function here is a pure, allocation-free function of
//! the GP's predictive mean `mu(x)` and variance `var(x)` at one candidate `x` (in the GP's
//! output units) and, for gradients, of `dmu = ∂mu/∂x` and `dvar = ∂var/∂x` (length `d`, in
//! output units per unit of `x`, in whatever input coordinates the GP uses). The GP supplies
//! those; this module knows nothing about kernels.
//!
//! - **UCB** (`Acquisition::Ucb`): `alpha = mu - kappa sigma`, the lower confidence bound that
//!   Calandra et al. (2014) minimize (their eq. 7), `sigma = sqrt(var)`.
//! - **EI** (`Acquisition::Ei`): with `z = (best - xi - mu)/sigma`, the expected improvement
//!   below the incumbent is `EI = sigma h(z)`, `h(z) = φ(z) + z Φ(z)` (Jones et al. 1998). We
//!   return `alpha = -ln EI = -ln sigma - ln h(z)`. Since `ln` is strictly increasing, this has
//!   exactly the minimizers of `-EI`, but it is far better conditioned: `EI` underflows to 0
//!   (flat, zero gradient) a few standard deviations away from the incumbent, whereas `ln h(z)`
//!   behaves like `-z^2/2` there and always points back to promising regions (Ament et al.
//!   2023, "Unexpected improvements to expected improvement for Bayesian optimization",
//!   NeurIPS; see [`crate::special::log_h`] for the numerics).
//! - **PI** (`Acquisition::Pi`): `PI = Φ(z)`; we return `alpha = -ln Φ(z)` (stable `ln Φ`:
//!   [`crate::special::log_norm_cdf`]), for the same reasons.
//!
//! `best` (the incumbent, e.g. the minimum posterior mean over the data, or the best
//! observation) and `xi >= 0` (a margin in output units that asks for improvement by at least
//! `xi`, more exploratory) are in the GP's output units, like `mu`. Use [`Acquisition::utility`]
//! for the natural-scale quantities (LCB, EI, PI) when reporting.
//!
//! # Components
//!
//! Each acquisition is one file with its value, its gradient in x and its natural-scale
//! utility: [`ucb`] ([`Ucb`], [`GpUcb`]), [`ei`] ([`Ei`]), [`pi`] ([`Pi`]). All implement
//! [`AcquisitionFunction`], the interface of the acquisition optimizer
//! ([`crate::acqopt::AcquisitionOptimizer`]): a user-defined acquisition (e.g. one that
//! also depends on the candidate `x` itself, through a penalty) implements the same trait
//! and is searched the same way (`crates/bo-core/examples/custom_acquisition.rs`). The enum
//! [`Acquisition`] is the configuration-level choice among the built-in ones (what
//! [`parse`] returns and the optimizer's configuration holds); its methods dispatch to the
//! files with a `match` (static dispatch).
//!
//! # The GP-UCB schedule
//!
//! With [`Kappa::GpUcb`], `kappa_t = sqrt(nu beta_t)` with
//!
//! ```text
//! beta_t = 2 ln( t^(d/2 + 2) pi^2 / (3 delta) ),
//! ```
//!
//! `d` the input dimension, `delta ∈ (0, 1)` (default [`DEFAULT_DELTA`] = 0.1) and `t >= 1` the
//! **number of observations the GP was fitted on** (limbo's choice, "number of past
//! evaluations"; the optimizer may pass the BO step instead, as long as it is >= 1). This is
//! the schedule of Srinivas et al. (2010), "Gaussian process optimization in the bandit
//! setting: no regret and experimental design" (ICML), Theorem 1 (finite domain `D`:
//! `beta_t = 2 ln(|D| t^2 pi^2 / (6 delta))`), with `|D|` replaced by `t^(d/2)` for a
//! continuous domain, as is done in practice: it is the form given by Brochu, Cora & de
//! Freitas (2010), "A tutorial on Bayesian optimization of expensive cost functions", p. 15
//! (`kappa = sqrt(nu tau_t)`, `tau_t = 2 log(t^(d/2+2) pi^2 / 3 delta)`, with `nu = 1`), and
//! the formula of limbo's `acqui::GP_UCB` (`src/limbo/acqui/gp_ucb.hpp`, which cites that
//! page). Note the `3 delta` of that form where Theorem 1 has `6 delta`: we follow the
//! tutorial and limbo. The paper uses GP-UCB (its refs. 18, 19), so this is the default
//! acquisition. `beta_t` is computed as `2[(d/2 + 2) ln t + 2 ln pi - ln(3 delta)]`, so it
//! never overflows; at `t = 1` it is `2 ln(pi^2 / (3 delta)) > 0` for every `delta < 1`.
//!
//! **The scale `nu` (default [`DEFAULT_NU`] = 0.1).** `nu = 1` is the theoretical schedule.
//! Its bound is known to be conservative (Srinivas et al. themselves scale `beta_t` down by a
//! factor of 5 in their experiments): with `nu = 1`, `kappa` is about 7 after 100 evaluations
//! in 6-D and the search keeps sampling the corners of the box instead of refining. The
//! default is Brochu et al.'s `nu` in `kappa = sqrt(nu tau_t)` at 0.1; the schedule keeps its
//! shape (`kappa` grows like `sqrt(log t)`). Pass `nu = 1` (Python: `kappa_scale=1`) for the
//! textbook schedule. The measurements behind the default are in `docs/concepts.md` ("The
//! acquisition") and docs/design/seeds-and-exploration.md ("ν = 0.05 against ν = 0.1").
//!
//! # Vanishing variance
//!
//! A noise-free GP has `var -> 0` at its data, and round-off can make `var` slightly negative.
//! We use `sigma = sqrt(max(var, VAR_FLOOR))` with [`VAR_FLOOR`] = 1e-30, far below any
//! meaningful predictive variance of a GP on standardized outputs (jitter alone is ~1e-10) but
//! large enough that `z = (best - mu)/sigma` and `z^2` stay finite for `|best - mu|` up to
//! ~1e130. Where the floor is active, `sigma` is constant, so its gradient is taken as zero
//! (the exact one-sided derivative of the floored function) instead of `dvar / (2 sigma)`,
//! which would blow up. The floored functions are continuous in `var`. NaN inputs give NaN.
//!
//! # Example
//!
//! ```
//! use bo_core::acquisition::{self, AcqContext};
//!
//! let acq = acquisition::parse("gp-ucb", None, None, None)?; // the paper's choice, delta = 0.1
//! // 10 observations so far, 2 inputs, incumbent -0.3 (all in the GP's output units).
//! let ctx = AcqContext::new(10, 2, -0.3)?;
//! // The GP's prediction at one candidate x: mu, var and their gradients w.r.t. x.
//! let (mu, var, dmu, dvar) = (0.1, 0.04, [1.0, 0.0], [0.0, -0.1]);
//! let mut grad = [0.0; 2];
//! let alpha = acq.value_and_grad(&ctx, mu, var, &dmu, &dvar, &mut grad);
//! let kappa = acq.kappa(&ctx).unwrap();
//! assert_eq!(alpha, mu - kappa * var.sqrt());
//! assert_eq!(grad[0], 1.0);
//! assert!((grad[1] - kappa * 0.1 / (2.0 * var.sqrt())).abs() < 1e-15);
//! # Ok::<(), bo_core::Error>(())
//! ```

pub mod ei;
pub mod pi;
pub mod ucb;

pub use ei::Ei;
pub use pi::Pi;
pub use ucb::{GpUcb, Ucb};

use crate::{Error, Result};
use std::fmt;

/// Predictive variances below this (in squared output units) are raised to it; see the module
/// docs ("Vanishing variance").
pub const VAR_FLOOR: f64 = 1e-30;

/// Default confidence parameter `delta` of the GP-UCB schedule (Srinivas et al. 2010; limbo).
pub const DEFAULT_DELTA: f64 = 0.1;

/// Default scale `nu` of the GP-UCB `beta_t`: 0.1 (why: module docs); Srinivas et al.
/// (2010) use 0.2 in their experiments, 1 is the theoretical schedule.
pub const DEFAULT_NU: f64 = 0.1;

/// Default exploration margin `xi` of EI and PI (in output units): 0, the textbook criterion.
pub const DEFAULT_XI: f64 = 0.0;

/// How UCB's exploration weight `kappa` is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kappa {
    /// A constant `kappa >= 0` (dimensionless: a number of standard deviations).
    Fixed(f64),
    /// The GP-UCB schedule `kappa_t = sqrt(nu beta_t)` ([`gp_ucb_kappa`] times `sqrt(nu)`),
    /// `0 < delta < 1`, `nu > 0` (see the module docs for the default `nu`).
    GpUcb {
        /// Confidence parameter; the regret bound holds with probability `1 - delta`.
        delta: f64,
        /// Scale of `beta_t` (Brochu et al.'s `nu`); 1 is the theoretical schedule.
        nu: f64,
    },
}

/// Which acquisition; all are **minimized** by the inner optimizer (we minimize the objective).
#[derive(Debug, Clone, PartialEq)]
pub enum Acquisition {
    /// `alpha = mu - kappa sigma` (paper eq. 7), `kappa` fixed or by the GP-UCB schedule.
    Ucb {
        /// The exploration weight.
        kappa: Kappa,
    },
    /// Expected improvement below `best - xi`; `alpha = -ln EI`, same minimizers as `-EI`.
    Ei {
        /// Exploration margin `xi >= 0` in output units.
        xi: f64,
    },
    /// Probability of improvement below `best - xi`; `alpha = -ln PI = -ln Φ(z)`.
    Pi {
        /// Exploration margin `xi >= 0` in output units.
        xi: f64,
    },
}

impl Default for Acquisition {
    /// GP-UCB with `delta = 0.1`, the paper's acquisition.
    fn default() -> Self {
        Acquisition::Ucb {
            kappa: Kappa::GpUcb {
                delta: DEFAULT_DELTA,
                nu: DEFAULT_NU,
            },
        }
    }
}

impl fmt::Display for Acquisition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Acquisition::Ucb {
                kappa: Kappa::GpUcb { delta, nu },
            } => write!(f, "gp-ucb(delta={delta}, nu={nu})"),
            Acquisition::Ucb {
                kappa: Kappa::Fixed(k),
            } => write!(f, "ucb(kappa={k})"),
            Acquisition::Ei { xi } => write!(f, "ei(xi={xi})"),
            Acquisition::Pi { xi } => write!(f, "pi(xi={xi})"),
        }
    }
}

/// `beta_t = 2 ln(t^(d/2+2) pi^2 / (3 delta))` of the GP-UCB schedule (module docs).
///
/// Preconditions (checked by [`AcqContext::new`] and [`Acquisition::validate`], not here, so
/// that this stays a cheap pure function): `t >= 1`, `d >= 1`, `0 < delta < 1`. Outside them
/// the result is meaningless (`t = 0` gives `-inf`).
pub fn gp_ucb_beta(t: usize, d: usize, delta: f64) -> f64 {
    let ln_t = (t as f64).ln();
    2.0 * ((d as f64 / 2.0 + 2.0) * ln_t + 2.0 * std::f64::consts::PI.ln() - (3.0 * delta).ln())
}

/// `kappa_t = sqrt(beta_t)` of the GP-UCB schedule: `t` = number of observations (>= 1), `d` =
/// input dimension (>= 1), `delta ∈ (0, 1)`. E.g. `t = 1, d = 1, delta = 0.1` gives
/// `sqrt(2 ln(10 pi^2 / 3)) ≈ 2.643`. See [`gp_ucb_beta`] for the preconditions; `t = 0`
/// gives NaN.
pub fn gp_ucb_kappa(t: usize, d: usize, delta: f64) -> f64 {
    gp_ucb_beta(t, d, delta).sqrt()
}

/// Per-iteration data the acquisitions need besides the GP's prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcqContext {
    t: usize,
    d: usize,
    best: f64,
}

impl AcqContext {
    /// `t`: number of observations the GP was fitted on (>= 1; drives GP-UCB's `kappa_t`);
    /// `d`: input dimension (>= 1); `best`: the incumbent in the GP's output units (finite),
    /// the level below which EI/PI count improvement.
    pub fn new(t: usize, d: usize, best: f64) -> Result<Self> {
        if t == 0 {
            return Err(Error::invalid(
                "t",
                "the iteration count t must be >= 1 (number of observations), got 0",
            ));
        }
        if d == 0 {
            return Err(Error::invalid("d", "the dimension d must be >= 1, got 0"));
        }
        if !best.is_finite() {
            return Err(Error::invalid(
                "best",
                format!("the incumbent must be finite, got {best}"),
            ));
        }
        Ok(AcqContext { t, d, best })
    }

    /// Number of observations (>= 1).
    pub fn t(&self) -> usize {
        self.t
    }

    /// Input dimension (>= 1).
    pub fn d(&self) -> usize {
        self.d
    }

    /// The incumbent, in output units.
    pub fn best(&self) -> f64 {
        self.best
    }
}

/// `sigma = sqrt(max(var, VAR_FLOOR))` and the factor `c` with `∂sigma/∂x = c ∂var/∂x`
/// (`1/(2 sigma)`, or 0 where the floor is active); NaN `var` gives NaN for both. The
/// built-in acquisitions use it for the standard deviation (module docs, "Vanishing
/// variance"); a custom [`AcquisitionFunction`] can use it to get the same behaviour.
#[inline]
pub fn floored_sigma(var: f64) -> (f64, f64) {
    if var > VAR_FLOOR {
        let s = var.sqrt();
        (s, 0.5 / s)
    } else if var.is_nan() {
        (f64::NAN, f64::NAN)
    } else {
        (VAR_FLOOR.sqrt(), 0.0)
    }
}

/// Panics unless `dmu`, `dvar` and `grad` have equal lengths (a caller bug, never user input).
#[inline]
fn check_grad_lengths(dmu: &[f64], dvar: &[f64], grad: &[f64]) {
    assert!(
        dmu.len() == grad.len() && dvar.len() == grad.len(),
        "acquisition gradient: dmu ({}), dvar ({}) and grad ({}) must have equal lengths",
        dmu.len(),
        dvar.len(),
        grad.len()
    );
}

fn check_xi(xi: f64) -> Result<()> {
    if xi.is_finite() && xi >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "xi",
            format!("the exploration margin xi must be finite and >= 0, got {xi}"),
        ))
    }
}

fn check_kappa(kappa: f64) -> Result<()> {
    if kappa.is_finite() && kappa >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "kappa",
            format!("kappa must be finite and >= 0, got {kappa}"),
        ))
    }
}

fn check_nu(nu: f64) -> Result<()> {
    if nu.is_finite() && nu > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "kappa_scale",
            format!("the GP-UCB scale nu must be finite and > 0, got {nu}"),
        ))
    }
}

fn check_delta(delta: f64) -> Result<()> {
    if delta > 0.0 && delta < 1.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "delta",
            format!("the GP-UCB confidence delta must lie in (0, 1), got {delta}"),
        ))
    }
}

/// Parse an acquisition by name, as the Python front and the CLI spell it.
///
/// Names (case-insensitive): `"gp-ucb"` (alias `"gp_ucb"`, `"gpucb"`; optional `delta`,
/// default 0.1), `"ucb"` (requires `kappa`), `"ei"` and `"pi"` (optional `xi`, default 0).
/// A parameter that the named acquisition does not use is an error, not silently ignored.
pub fn parse(
    name: &str,
    kappa: Option<f64>,
    delta: Option<f64>,
    xi: Option<f64>,
) -> Result<Acquisition> {
    let lower = name.to_ascii_lowercase();
    let unused = |arg: &'static str, v: f64| {
        Err(Error::invalid(
            arg,
            format!("{arg}={v} is not used by acquisition {name:?}"),
        ))
    };
    let acq = match lower.as_str() {
        "gp-ucb" | "gp_ucb" | "gpucb" => {
            if let Some(k) = kappa {
                return Err(Error::invalid(
                    "kappa",
                    format!(
                        "kappa={k} conflicts with acquisition {name:?}, whose kappa follows the \
                         GP-UCB schedule; use \"ucb\" for a fixed kappa"
                    ),
                ));
            }
            if let Some(x) = xi {
                return unused("xi", x);
            }
            Acquisition::Ucb {
                kappa: Kappa::GpUcb {
                    delta: delta.unwrap_or(DEFAULT_DELTA),
                    nu: DEFAULT_NU,
                },
            }
        }
        "ucb" => {
            if let Some(v) = delta {
                return unused("delta", v);
            }
            if let Some(x) = xi {
                return unused("xi", x);
            }
            match kappa {
                Some(k) => Acquisition::Ucb {
                    kappa: Kappa::Fixed(k),
                },
                None => {
                    return Err(Error::invalid(
                        "kappa",
                        "acquisition \"ucb\" needs a fixed kappa >= 0 (got none); use \
                         \"gp-ucb\" for the GP-UCB schedule",
                    ));
                }
            }
        }
        "ei" | "pi" => {
            if let Some(k) = kappa {
                return unused("kappa", k);
            }
            if let Some(v) = delta {
                return unused("delta", v);
            }
            let xi = xi.unwrap_or(DEFAULT_XI);
            if lower == "ei" {
                Acquisition::Ei { xi }
            } else {
                Acquisition::Pi { xi }
            }
        }
        _ => {
            return Err(Error::invalid(
                "acquisition",
                format!(
                    "unknown acquisition {name:?}; expected one of \"gp-ucb\", \"ucb\", \"ei\", \"pi\""
                ),
            ));
        }
    };
    acq.validate()?;
    Ok(acq)
}

impl Acquisition {
    /// GP-UCB with confidence `delta ∈ (0, 1)` and the default scale [`DEFAULT_NU`].
    pub fn gp_ucb(delta: f64) -> Result<Self> {
        Self::gp_ucb_scaled(delta, DEFAULT_NU)
    }

    /// GP-UCB with confidence `delta ∈ (0, 1)` and scale `nu > 0` of `beta_t`
    /// (`nu = 1`: the theoretical schedule).
    pub fn gp_ucb_scaled(delta: f64, nu: f64) -> Result<Self> {
        check_delta(delta)?;
        check_nu(nu)?;
        Ok(Acquisition::Ucb {
            kappa: Kappa::GpUcb { delta, nu },
        })
    }

    /// The same acquisition with GP-UCB scale `nu` (an error for anything but GP-UCB).
    pub fn with_nu(self, nu: f64) -> Result<Self> {
        match self {
            Acquisition::Ucb {
                kappa: Kappa::GpUcb { delta, .. },
            } => Self::gp_ucb_scaled(delta, nu),
            other => Err(Error::invalid(
                "kappa_scale",
                format!(
                    "kappa_scale={nu} applies only to \"gp-ucb\", not {:?}",
                    other.name()
                ),
            )),
        }
    }

    /// UCB with a fixed `kappa >= 0`.
    pub fn ucb(kappa: f64) -> Result<Self> {
        check_kappa(kappa)?;
        Ok(Acquisition::Ucb {
            kappa: Kappa::Fixed(kappa),
        })
    }

    /// Expected improvement with margin `xi >= 0` (output units).
    pub fn ei(xi: f64) -> Result<Self> {
        check_xi(xi)?;
        Ok(Acquisition::Ei { xi })
    }

    /// Probability of improvement with margin `xi >= 0` (output units).
    pub fn pi(xi: f64) -> Result<Self> {
        check_xi(xi)?;
        Ok(Acquisition::Pi { xi })
    }

    /// Check the parameters (for values built with a struct literal): `kappa` finite `>= 0`,
    /// `delta ∈ (0, 1)`, `xi` finite `>= 0`.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Acquisition::Ucb {
                kappa: Kappa::Fixed(k),
            } => check_kappa(k),
            Acquisition::Ucb {
                kappa: Kappa::GpUcb { delta, nu },
            } => check_delta(delta).and_then(|_| check_nu(nu)),
            Acquisition::Ei { xi } | Acquisition::Pi { xi } => check_xi(xi),
        }
    }

    /// The canonical name accepted by [`parse`]: `"gp-ucb"`, `"ucb"`, `"ei"` or `"pi"`.
    pub fn name(&self) -> &'static str {
        match self {
            Acquisition::Ucb {
                kappa: Kappa::GpUcb { .. },
            } => "gp-ucb",
            Acquisition::Ucb {
                kappa: Kappa::Fixed(_),
            } => "ucb",
            Acquisition::Ei { .. } => "ei",
            Acquisition::Pi { .. } => "pi",
        }
    }

    /// UCB's `kappa` in this context (the schedule evaluated at `ctx.t()`, `ctx.d()`), `None` for
    /// EI/PI.
    pub fn kappa(&self, ctx: &AcqContext) -> Option<f64> {
        match *self {
            Acquisition::Ucb { kappa } => Some(kappa_value(kappa, ctx)),
            _ => None,
        }
    }

    /// The acquisition value `alpha` to minimize (module docs), without gradient.
    #[inline]
    pub fn value(&self, ctx: &AcqContext, mu: f64, var: f64) -> f64 {
        match *self {
            Acquisition::Ucb { kappa } => ucb::lcb(kappa_value(kappa, ctx), mu, var),
            Acquisition::Ei { xi } => ei::neg_log_ei(xi, ctx.best, mu, var),
            Acquisition::Pi { xi } => pi::neg_log_pi(xi, ctx.best, mu, var),
        }
    }

    /// The acquisition value `alpha` and its gradient w.r.t. `x`, written into `grad`.
    ///
    /// `dmu`, `dvar` are `∂mu/∂x`, `∂var/∂x` at the same point (length `d`); `grad` receives
    /// `∂alpha/∂x` (length `d`). Allocation-free.
    ///
    /// # Panics
    /// If the three slices differ in length (a caller bug, never user input).
    #[inline]
    pub fn value_and_grad(
        &self,
        ctx: &AcqContext,
        mu: f64,
        var: f64,
        dmu: &[f64],
        dvar: &[f64],
        grad: &mut [f64],
    ) -> f64 {
        check_grad_lengths(dmu, dvar, grad);
        match *self {
            Acquisition::Ucb { kappa } => {
                ucb::lcb_and_grad(kappa_value(kappa, ctx), mu, var, dmu, dvar, grad)
            }
            Acquisition::Ei { xi } => {
                ei::neg_log_ei_and_grad(xi, ctx.best, mu, var, dmu, dvar, grad)
            }
            Acquisition::Pi { xi } => {
                pi::neg_log_pi_and_grad(xi, ctx.best, mu, var, dmu, dvar, grad)
            }
        }
    }

    /// The natural-scale quantity, for reporting: UCB's lower confidence bound
    /// `mu - kappa sigma`, `EI = sigma h(z)` (may underflow to 0), or `PI = Φ(z)`.
    pub fn utility(&self, ctx: &AcqContext, mu: f64, var: f64) -> f64 {
        match *self {
            Acquisition::Ucb { kappa } => ucb::lcb(kappa_value(kappa, ctx), mu, var),
            Acquisition::Ei { xi } => ei::ei(xi, ctx.best, mu, var),
            Acquisition::Pi { xi } => pi::pi(xi, ctx.best, mu, var),
        }
    }
}

#[inline]
fn kappa_value(kappa: Kappa, ctx: &AcqContext) -> f64 {
    match kappa {
        Kappa::Fixed(k) => k,
        Kappa::GpUcb { delta, nu } => GpUcb { delta, nu }.kappa(ctx),
    }
}

/// An acquisition function for the acquisition optimizer: a value `alpha(x)` to **minimize**
/// and its gradient in `x`, given the GP posterior at `x`.
///
/// `x` is the candidate (length `d`, in the GP's input coordinates: the unit cube inside the
/// optimizer), `mu` and `var` the GP's predictive mean and latent variance there (output
/// units; `var >= 0` up to rounding, see [`floored_sigma`]), `dmu` and `dvar` their
/// gradients in `x` (length `d`). The built-in acquisitions depend on `x` only through `mu`
/// and `var`; a custom one may use `x` directly (a penalty, a trust region, a cost model).
///
/// `Sync` because the local refinement of the acquisition optimizer may run its starts on
/// several threads.
pub trait AcquisitionFunction: Sync {
    /// `alpha(x)`.
    fn value(&self, ctx: &AcqContext, x: &[f64], mu: f64, var: f64) -> f64;

    /// `alpha(x)`, with `∂alpha/∂x` written into `grad` (length `d`).
    #[allow(clippy::too_many_arguments)]
    fn value_and_grad(
        &self,
        ctx: &AcqContext,
        x: &[f64],
        mu: f64,
        var: f64,
        dmu: &[f64],
        dvar: &[f64],
        grad: &mut [f64],
    ) -> f64;
}

/// The enum dispatches to the per-acquisition files; `x` is not used.
impl AcquisitionFunction for Acquisition {
    #[inline]
    fn value(&self, ctx: &AcqContext, _x: &[f64], mu: f64, var: f64) -> f64 {
        Acquisition::value(self, ctx, mu, var)
    }

    #[inline]
    fn value_and_grad(
        &self,
        ctx: &AcqContext,
        _x: &[f64],
        mu: f64,
        var: f64,
        dmu: &[f64],
        dvar: &[f64],
        grad: &mut [f64],
    ) -> f64 {
        Acquisition::value_and_grad(self, ctx, mu, var, dmu, dvar, grad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_makes_zero_variance_safe() {
        let ctx = AcqContext::new(5, 2, 0.0).unwrap();
        for acq in [
            Acquisition::default(),
            Acquisition::ei(0.0).unwrap(),
            Acquisition::pi(0.0).unwrap(),
        ] {
            for &var in &[0.0, -1e-18, 1e-40] {
                for &mu in &[-1.0, 0.0, 1.0] {
                    let mut g = [0.0; 2];
                    let v = acq.value_and_grad(&ctx, mu, var, &[1.0, -2.0], &[3.0, 4.0], &mut g);
                    assert!(!v.is_nan(), "{acq} mu={mu} var={var}");
                    assert!(g.iter().all(|x| x.is_finite()), "{acq} {g:?}");
                    assert_eq!(v, acq.value(&ctx, mu, var));
                }
            }
        }
    }

    #[test]
    fn nan_propagates() {
        let ctx = AcqContext::new(1, 1, 0.0).unwrap();
        let acq = Acquisition::ei(0.0).unwrap();
        assert!(acq.value(&ctx, 0.0, f64::NAN).is_nan());
        assert!(acq.value(&ctx, f64::NAN, 1.0).is_nan());
    }
}
