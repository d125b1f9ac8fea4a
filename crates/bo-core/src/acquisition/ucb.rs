//! Upper confidence bound, written for minimization as the lower confidence bound
//! `alpha = mu - kappa sigma` (the paper's eq. 7), with a fixed `kappa` ([`Ucb`]) or the
//! GP-UCB schedule `kappa_t = sqrt(nu beta_t)` ([`GpUcb`], see the module docs of
//! [`crate::acquisition`] for the schedule and its default scale).
//!
//! Gradient: `∂alpha/∂x = ∂mu/∂x - kappa ∂sigma/∂x`, `∂sigma/∂x = ∂var/∂x / (2 sigma)` (0
//! where the variance floor is active).

use super::gp_ucb_beta;
use super::{
    AcqContext, AcquisitionFunction, check_delta, check_grad_lengths, check_kappa, check_nu,
    floored_sigma,
};
use crate::Result;

/// `alpha = mu - kappa sigma` with a constant `kappa >= 0` (a number of standard deviations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ucb {
    /// The exploration weight, finite and `>= 0`.
    pub kappa: f64,
}

impl Ucb {
    /// UCB with a fixed `kappa` (finite, `>= 0`; the error names `"kappa"`).
    pub fn new(kappa: f64) -> Result<Self> {
        check_kappa(kappa)?;
        Ok(Ucb { kappa })
    }

    /// The lower confidence bound `mu - kappa sigma` (the value itself), for reporting.
    pub fn utility(&self, _ctx: &AcqContext, mu: f64, var: f64) -> f64 {
        lcb(self.kappa, mu, var)
    }
}

/// `alpha = mu - kappa_t sigma` with the GP-UCB schedule `kappa_t = sqrt(nu beta_t)`,
/// `beta_t = 2 ln(t^(d/2+2) pi^2 / (3 delta))` at the context's `t` and `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpUcb {
    /// Confidence parameter in `(0, 1)` (default [`super::DEFAULT_DELTA`] = 0.1).
    pub delta: f64,
    /// Scale of `beta_t`, finite and `> 0` (default [`super::DEFAULT_NU`] = 0.1; 1 is the
    /// theoretical schedule).
    pub nu: f64,
}

impl GpUcb {
    /// GP-UCB with confidence `delta ∈ (0, 1)` and scale `nu > 0` (errors name `"delta"`
    /// and `"kappa_scale"`).
    pub fn new(delta: f64, nu: f64) -> Result<Self> {
        check_delta(delta)?;
        check_nu(nu)?;
        Ok(GpUcb { delta, nu })
    }

    /// `kappa_t = sqrt(nu beta_t)` at `ctx.t()`, `ctx.d()`.
    #[inline]
    pub fn kappa(&self, ctx: &AcqContext) -> f64 {
        (self.nu * gp_ucb_beta(ctx.t(), ctx.d(), self.delta)).sqrt()
    }

    /// The lower confidence bound `mu - kappa_t sigma` (the value itself), for reporting.
    pub fn utility(&self, ctx: &AcqContext, mu: f64, var: f64) -> f64 {
        lcb(self.kappa(ctx), mu, var)
    }
}

/// `mu - kappa sigma`.
#[inline]
pub(super) fn lcb(kappa: f64, mu: f64, var: f64) -> f64 {
    let (sigma, _) = floored_sigma(var);
    mu - kappa * sigma
}

/// `mu - kappa sigma` and its gradient into `grad`.
#[inline]
pub(super) fn lcb_and_grad(
    kappa: f64,
    mu: f64,
    var: f64,
    dmu: &[f64],
    dvar: &[f64],
    grad: &mut [f64],
) -> f64 {
    let (sigma, c) = floored_sigma(var);
    for ((g, &dm), &dv) in grad.iter_mut().zip(dmu).zip(dvar) {
        *g = dm - kappa * c * dv;
    }
    mu - kappa * sigma
}

impl AcquisitionFunction for Ucb {
    #[inline]
    fn value(&self, _ctx: &AcqContext, _x: &[f64], mu: f64, var: f64) -> f64 {
        lcb(self.kappa, mu, var)
    }

    #[inline]
    fn value_and_grad(
        &self,
        _ctx: &AcqContext,
        _x: &[f64],
        mu: f64,
        var: f64,
        dmu: &[f64],
        dvar: &[f64],
        grad: &mut [f64],
    ) -> f64 {
        check_grad_lengths(dmu, dvar, grad);
        lcb_and_grad(self.kappa, mu, var, dmu, dvar, grad)
    }
}

impl AcquisitionFunction for GpUcb {
    #[inline]
    fn value(&self, ctx: &AcqContext, _x: &[f64], mu: f64, var: f64) -> f64 {
        lcb(self.kappa(ctx), mu, var)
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
        lcb_and_grad(self.kappa(ctx), mu, var, dmu, dvar, grad)
    }
}
