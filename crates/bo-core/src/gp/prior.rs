//! Hyperparameters, their box bounds and their prior (the "P" of MAP).
//!
//! # The parameter vector
//! Everywhere in [`crate::gp`] the hyperparameters are optimized as the vector
//! `θ = [log l_1, …, log l_d, log s_f², log s_w²]` (length d + 2): length-scales `l_i` (input
//! units), signal variance `s_f²` and noise variance `s_w²` (output units squared).
//!
//! # Defaults (for inputs scaled to the unit cube and standardized outputs)
//! This is how the Bayesian optimizer calls the GP, so the defaults are chosen for it:
//!
//! | parameter | prior on its log (Gaussian)            | 95 % prior range | bounds          |
//! |-----------|----------------------------------------|------------------|-----------------|
//! | `l_i`     | `N(log 0.5, 1²)`                       | 0.07 … 3.6       | `[1e-3, 1e3]`   |
//! | `s_f²`    | `N(log 1, 1²)`                         | 0.14 … 7.1       | `[1e-4, 1e4]`   |
//! | `s_w²`    | `N(log 1e-2, 2²)`                      | 2e-4 … 0.5       | `[1e-6, 1e2]`   |
//!
//! Why: a length-scale of half the box is the natural middle between "wiggles at the data
//! spacing" (~0.1 for tens of points in a few dimensions) and "flat across the box" (> 1); one
//! unit of log standard deviation keeps both ends plausible, and a length-scale far above the
//! box (an irrelevant input) costs only a few nats. Standardized outputs have unit variance, so
//! the signal variance is centred at 1. The noise prior is centred at 1 % of the output variance
//! (measurements are informative, which is why one optimizes them) but is wide (σ = 2 in log
//! space, a factor 7.4 per σ) so that a genuinely noisy objective (noise comparable to the signal)
//! is still reached once a few dozen points say so.
//!
//! The bounds keep the problem well posed whether or not a prior is used (maximum likelihood
//! with `prior = None` uses the same bounds): length-scales three decades either side of the
//! box, signal variances four decades either side of the standardized variance, and a noise
//! floor of 1e-6 (relative to unit output variance) that keeps `K` well conditioned
//! (condition number ≲ n·10⁶) even for repeated inputs.

use crate::error::{Error, Result};
use crate::rng::Rng;

/// GP hyperparameters in natural units.
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperparameters {
    /// Length-scales `l_i` (input units), one per input dimension, each finite and `> 0`.
    pub lengthscales: Vec<f64>,
    /// Signal variance `s_f²` (output units squared), finite and `> 0`.
    pub signal_variance: f64,
    /// Observation-noise variance `s_w²` (output units squared), finite and `> 0`.
    pub noise_variance: f64,
}

impl Hyperparameters {
    /// The same length-scale `lengthscale` in all `d` dimensions.
    pub fn isotropic(
        d: usize,
        lengthscale: f64,
        signal_variance: f64,
        noise_variance: f64,
    ) -> Self {
        Hyperparameters {
            lengthscales: vec![lengthscale; d],
            signal_variance,
            noise_variance,
        }
    }

    /// Input dimension `d`.
    pub fn dim(&self) -> usize {
        self.lengthscales.len()
    }

    /// Check every value is finite and `> 0` and there is at least one length-scale.
    pub fn validate(&self) -> Result<()> {
        if self.lengthscales.is_empty() {
            return Err(Error::invalid(
                "lengthscales",
                "need at least one length-scale (got an empty vector)",
            ));
        }
        if let Some((i, l)) = self
            .lengthscales
            .iter()
            .enumerate()
            .find(|(_, l)| !(l.is_finite() && **l > 0.0))
        {
            return Err(Error::invalid(
                "lengthscales",
                format!("length-scale {i} must be finite and > 0, got {l}"),
            ));
        }
        let sf2 = self.signal_variance;
        if !(sf2.is_finite() && sf2 > 0.0) {
            return Err(Error::invalid(
                "signal_variance",
                format!("must be finite and > 0, got {sf2}"),
            ));
        }
        let sw2 = self.noise_variance;
        if !(sw2.is_finite() && sw2 > 0.0) {
            return Err(Error::invalid(
                "noise_variance",
                format!("must be finite and > 0, got {sw2}"),
            ));
        }
        Ok(())
    }

    /// `θ = [log l_1, …, log l_d, log s_f², log s_w²]` (length d + 2).
    pub fn to_log(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.lengthscales.iter().map(|l| l.ln()).collect();
        t.push(self.signal_variance.ln());
        t.push(self.noise_variance.ln());
        t
    }

    /// Inverse of [`Hyperparameters::to_log`]; `theta` has length d + 2 ≥ 3.
    pub fn from_log(theta: &[f64]) -> Result<Self> {
        if theta.len() < 3 {
            return Err(Error::invalid(
                "theta",
                format!("need d + 2 >= 3 log-hyperparameters, got {}", theta.len()),
            ));
        }
        let d = theta.len() - 2;
        let h = Hyperparameters {
            lengthscales: theta[..d].iter().map(|t| t.exp()).collect(),
            signal_variance: theta[d].exp(),
            noise_variance: theta[d + 1].exp(),
        };
        h.validate().map_err(|_| {
            Error::invalid(
                "theta",
                format!("log-hyperparameters {theta:?} do not map to finite positive values"),
            )
        })?;
        Ok(h)
    }
}

/// A Gaussian prior `N(mean, std²)` on the *log* of one hyperparameter (a log-normal prior on
/// the hyperparameter itself).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogNormalPrior {
    /// Mean of the log (so `exp(mean)` is the prior median, in natural units).
    pub mean: f64,
    /// Standard deviation of the log, finite and `> 0`.
    pub std: f64,
}

impl LogNormalPrior {
    /// Prior with median `median` (natural units, `> 0`) and log standard deviation `std`.
    pub fn with_median(median: f64, std: f64) -> Self {
        LogNormalPrior {
            mean: median.ln(),
            std,
        }
    }

    /// `log N(t; mean, std²)` and its derivative in `t` (the log-hyperparameter).
    #[inline]
    pub fn log_density(&self, t: f64) -> (f64, f64) {
        let z = (t - self.mean) / self.std;
        let c = -0.5 * (2.0 * std::f64::consts::PI).ln() - self.std.ln();
        (c - 0.5 * z * z, -z / self.std)
    }

    pub(crate) fn validate(&self, name: &'static str) -> Result<()> {
        if !(self.mean.is_finite() && self.std.is_finite() && self.std > 0.0) {
            return Err(Error::invalid(
                name,
                format!(
                    "prior needs a finite mean and a finite std > 0, got mean {} std {}",
                    self.mean, self.std
                ),
            ));
        }
        Ok(())
    }
}

/// Independent log-normal priors on the hyperparameters; the same prior for every length-scale.
///
/// The log prior density is taken in θ-space: `log p(θ) = Σ_j log N(θ_j; μ_j, σ_j²)` (so the
/// MAP estimate is that of θ, and the log posterior reported by the GP is
/// `LML(θ) + log p(θ)`, including the normalizing constants).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HyperPrior {
    /// Prior on each `log l_i`.
    pub lengthscale: LogNormalPrior,
    /// Prior on `log s_f²`.
    pub signal_variance: LogNormalPrior,
    /// Prior on `log s_w²`.
    pub noise_variance: LogNormalPrior,
}

impl Default for HyperPrior {
    /// The unit-cube / standardized-output defaults of the module docs:
    /// `log l ~ N(log 0.5, 1)`, `log s_f² ~ N(0, 1)`, `log s_w² ~ N(log 1e-2, 2²)`.
    fn default() -> Self {
        HyperPrior {
            lengthscale: LogNormalPrior::with_median(0.5, 1.0),
            signal_variance: LogNormalPrior::with_median(1.0, 1.0),
            noise_variance: LogNormalPrior::with_median(1e-2, 2.0),
        }
    }
}

impl HyperPrior {
    /// Check every component has a finite mean and a finite positive std.
    pub fn validate(&self) -> Result<()> {
        self.lengthscale.validate("prior")?;
        self.signal_variance.validate("prior")?;
        self.noise_variance.validate("prior")
    }

    fn component(&self, j: usize, d: usize) -> &LogNormalPrior {
        if j < d {
            &self.lengthscale
        } else if j == d {
            &self.signal_variance
        } else {
            &self.noise_variance
        }
    }

    /// `log p(θ)` for `θ` of length d + 2; adds `∂ log p / ∂θ` to `grad` if given.
    pub fn log_density(&self, theta: &[f64], mut grad: Option<&mut [f64]>) -> f64 {
        let d = theta.len() - 2;
        let mut total = 0.0;
        for (j, &t) in theta.iter().enumerate() {
            let (v, g) = self.component(j, d).log_density(t);
            total += v;
            if let Some(gr) = grad.as_deref_mut() {
                gr[j] += g;
            }
        }
        total
    }

    /// A draw of θ (length d + 2) from the prior, clamped into `bounds` (log space).
    pub fn sample(&self, d: usize, bounds: &[(f64, f64)], rng: &mut Rng) -> Vec<f64> {
        (0..d + 2)
            .map(|j| {
                let p = self.component(j, d);
                (p.mean + p.std * rng.normal()).clamp(bounds[j].0, bounds[j].1)
            })
            .collect()
    }
}

/// Box bounds on the hyperparameters in natural units, `(lower, upper)` with
/// `0 < lower ≤ upper < ∞`; the optimizer works with their logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HyperBounds {
    /// Bounds on every length-scale (input units). Default `(1e-3, 1e3)`.
    pub lengthscale: (f64, f64),
    /// Bounds on the signal variance (output units squared). Default `(1e-4, 1e4)`.
    pub signal_variance: (f64, f64),
    /// Bounds on the noise variance (output units squared). Default `(1e-6, 1e2)`.
    pub noise_variance: (f64, f64),
}

impl Default for HyperBounds {
    fn default() -> Self {
        HyperBounds {
            lengthscale: (1e-3, 1e3),
            signal_variance: (1e-4, 1e4),
            noise_variance: (1e-6, 1e2),
        }
    }
}

impl HyperBounds {
    /// Check `0 < lower ≤ upper < ∞` for each pair.
    pub fn validate(&self) -> Result<()> {
        for (what, (lo, hi)) in [
            ("lengthscale", self.lengthscale),
            ("signal_variance", self.signal_variance),
            ("noise_variance", self.noise_variance),
        ] {
            if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
                return Err(Error::invalid(
                    "bounds",
                    format!(
                        "{what} bounds must satisfy 0 < lower <= upper < inf, got ({lo}, {hi})"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Bounds on θ (log space), length d + 2, in the order of the parameter vector.
    pub fn log_bounds(&self, d: usize) -> Vec<(f64, f64)> {
        let lg = |(a, b): (f64, f64)| (a.ln(), b.ln());
        let mut v = vec![lg(self.lengthscale); d];
        v.push(lg(self.signal_variance));
        v.push(lg(self.noise_variance));
        v
    }
}
