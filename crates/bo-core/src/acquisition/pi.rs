//! Probability of improvement below `best - xi`, minimized as `alpha = -ln PI = -ln Φ(z)`,
//! `z = (best - xi - mu) / sigma`, with a stable `ln Φ` ([`crate::special::log_norm_cdf`]).
//!
//! Gradient: with `λ(z) = φ(z) / Φ(z)`,
//! `∂alpha/∂x = λ(z) (∂mu/∂x + z ∂sigma/∂x) / sigma`.

use super::{AcqContext, AcquisitionFunction, check_grad_lengths, check_xi, floored_sigma};
use crate::Result;
use crate::special::{dlog_norm_cdf, log_norm_cdf, norm_cdf};

/// Probability of improvement with margin `xi >= 0` (output units); `alpha = -ln PI`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi {
    /// Exploration margin, finite and `>= 0` (default [`super::DEFAULT_XI`] = 0).
    pub xi: f64,
}

impl Pi {
    /// PI with margin `xi` (finite, `>= 0`; the error names `"xi"`).
    pub fn new(xi: f64) -> Result<Self> {
        check_xi(xi)?;
        Ok(Pi { xi })
    }

    /// `PI = Φ(z)` itself, for reporting.
    pub fn utility(&self, ctx: &AcqContext, mu: f64, var: f64) -> f64 {
        pi(self.xi, ctx.best(), mu, var)
    }
}

/// `-ln Φ(z)`.
#[inline]
pub(super) fn neg_log_pi(xi: f64, best: f64, mu: f64, var: f64) -> f64 {
    let (sigma, _) = floored_sigma(var);
    -log_norm_cdf((best - xi - mu) / sigma)
}

/// `-ln Φ(z)` and its gradient into `grad`.
#[inline]
pub(super) fn neg_log_pi_and_grad(
    xi: f64,
    best: f64,
    mu: f64,
    var: f64,
    dmu: &[f64],
    dvar: &[f64],
    grad: &mut [f64],
) -> f64 {
    let (sigma, c) = floored_sigma(var);
    let z = (best - xi - mu) / sigma;
    let lam = dlog_norm_cdf(z);
    let inv_s = 1.0 / sigma;
    for ((g, &dm), &dv) in grad.iter_mut().zip(dmu).zip(dvar) {
        *g = lam * (dm + z * c * dv) * inv_s;
    }
    -log_norm_cdf(z)
}

/// `PI = Φ(z)`.
pub(super) fn pi(xi: f64, best: f64, mu: f64, var: f64) -> f64 {
    let (sigma, _) = floored_sigma(var);
    norm_cdf((best - xi - mu) / sigma)
}

impl AcquisitionFunction for Pi {
    #[inline]
    fn value(&self, ctx: &AcqContext, _x: &[f64], mu: f64, var: f64) -> f64 {
        neg_log_pi(self.xi, ctx.best(), mu, var)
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
        check_grad_lengths(dmu, dvar, grad);
        neg_log_pi_and_grad(self.xi, ctx.best(), mu, var, dmu, dvar, grad)
    }
}
