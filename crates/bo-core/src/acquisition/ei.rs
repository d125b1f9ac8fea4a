//! Expected improvement below `best - xi` (Jones et al. 1998), minimized as
//! `alpha = -ln EI = -ln sigma - ln h(z)`, `z = (best - xi - mu) / sigma`,
//! `h(z) = φ(z) + z Φ(z)`: the same minimizers as `-EI`, without its flat, underflowing
//! regions (see the module docs of [`crate::acquisition`]).
//!
//! Gradient: with `r = d ln h / dz = Φ(z) / h(z)` and `∂z/∂x = -(∂mu/∂x + z ∂sigma/∂x) / sigma`,
//! `∂alpha/∂x = (-∂sigma/∂x + r (∂mu/∂x + z ∂sigma/∂x)) / sigma`.

use super::{AcqContext, AcquisitionFunction, check_grad_lengths, check_xi, floored_sigma};
use crate::Result;
use crate::special::log_h_and_dlog;

/// Expected improvement with margin `xi >= 0` (output units); `alpha = -ln EI`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ei {
    /// Exploration margin, finite and `>= 0` (default [`super::DEFAULT_XI`] = 0).
    pub xi: f64,
}

impl Ei {
    /// EI with margin `xi` (finite, `>= 0`; the error names `"xi"`).
    pub fn new(xi: f64) -> Result<Self> {
        check_xi(xi)?;
        Ok(Ei { xi })
    }

    /// `EI = sigma h(z)` itself (may underflow to 0), for reporting.
    pub fn utility(&self, ctx: &AcqContext, mu: f64, var: f64) -> f64 {
        ei(self.xi, ctx.best(), mu, var)
    }
}

/// `-ln EI`.
#[inline]
pub(super) fn neg_log_ei(xi: f64, best: f64, mu: f64, var: f64) -> f64 {
    let (sigma, _) = floored_sigma(var);
    let z = (best - xi - mu) / sigma;
    -(sigma.ln() + log_h_and_dlog(z).0)
}

/// `-ln EI` and its gradient into `grad`.
#[inline]
pub(super) fn neg_log_ei_and_grad(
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
    let (log_h, r) = log_h_and_dlog(z);
    let inv_s = 1.0 / sigma;
    for ((g, &dm), &dv) in grad.iter_mut().zip(dmu).zip(dvar) {
        let ds = c * dv;
        *g = (-ds + r * (dm + z * ds)) * inv_s;
    }
    -(sigma.ln() + log_h)
}

/// `EI = sigma h(z)`.
pub(super) fn ei(xi: f64, best: f64, mu: f64, var: f64) -> f64 {
    let (sigma, _) = floored_sigma(var);
    let z = (best - xi - mu) / sigma;
    sigma * log_h_and_dlog(z).0.exp()
}

impl AcquisitionFunction for Ei {
    #[inline]
    fn value(&self, ctx: &AcqContext, _x: &[f64], mu: f64, var: f64) -> f64 {
        neg_log_ei(self.xi, ctx.best(), mu, var)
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
        neg_log_ei_and_grad(self.xi, ctx.best(), mu, var, dmu, dvar, grad)
    }
}
