//! The classical fits of the weights of a [`Rhythmic`] primitive from a demonstration.
//!
//! Both regress the Ijspeert target forcing `f_target = tau^2 q'' - alpha_z (beta_z (g - q) -
//! tau q')`, with `q'`, `q''` from central differences of the demonstration (one-sided at the
//! ends), sampled at the phases `phi_k = phi0 + 2 pi k dt / tau`:
//! - [`fit_lwr`]: locally weighted regression (Schaal & Atkeson; Ijspeert et al. 2013): one
//!   weighted least-squares problem per basis, `w_i = sum_k psi_i(phi_k) r f_k / sum_k psi_i r^2`.
//! - [`fit_least_squares`]: one global least-squares problem on the normalized basis, the
//!   weights that best reproduce `f_target` through the forcing term exactly as eq. 11 uses it.

use crate::primitive::{Rhythmic, basis_raw};
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Gains and basis shared by the fits: `n_basis` von Mises functions of width `h`.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSpec {
    /// Number of basis functions (>= 1).
    pub n_basis: usize,
    /// Period `tau` (s).
    pub tau: f64,
    /// Baseline `g` (rad).
    pub g: f64,
    /// Amplitude `r` (rad, != 0).
    pub r: f64,
    /// `alpha_z`.
    pub alpha_z: f64,
    /// `beta_z`.
    pub beta_z: f64,
    /// Basis width `h`.
    pub h: f64,
    /// Phase (rad) of the first sample.
    pub phi0: f64,
}

/// Central-difference velocity and acceleration of `y` sampled every `dt` (zeros for fewer
/// than 2 samples).
pub fn derivatives(y: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    let n = y.len();
    if n < 2 {
        return (vec![0.0; n], vec![0.0; n]);
    }
    let mut v = vec![0.0; n];
    let mut a = vec![0.0; n];
    for (k, vk) in v.iter_mut().enumerate() {
        let (km, kp) = (k.saturating_sub(1), (k + 1).min(n - 1));
        *vk = (y[kp] - y[km]) / ((kp - km) as f64 * dt);
    }
    for (k, ak) in a.iter_mut().enumerate() {
        let (km, kp) = (k.saturating_sub(1), (k + 1).min(n - 1));
        *ak = (v[kp] - v[km]) / ((kp - km) as f64 * dt);
    }
    for k in 1..n - 1 {
        a[k] = (y[k + 1] - 2.0 * y[k] + y[k - 1]) / (dt * dt);
    }
    (v, a)
}

fn check(y: &[f64], dt: f64, spec: &FitSpec) -> Result<()> {
    if y.len() < 3 {
        return Err(Error::invalid(
            "y",
            format!("need at least 3 samples, got {}", y.len()),
        ));
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid("y", "contains a non-finite value"));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(
            "dt",
            format!("must be finite and > 0, got {dt}"),
        ));
    }
    if spec.n_basis == 0 {
        return Err(Error::invalid("n_basis", "must be >= 1, got 0"));
    }
    if !(spec.r.is_finite() && spec.r != 0.0) {
        return Err(Error::invalid(
            "r",
            format!("must be finite and non-zero, got {}", spec.r),
        ));
    }
    // The remaining fields are validated by Rhythmic::with_gains.
    Rhythmic::with_gains(
        vec![0.0; spec.n_basis],
        spec.tau,
        spec.g,
        spec.r,
        spec.alpha_z,
        spec.beta_z,
        spec.h,
    )?;
    Ok(())
}

/// The target forcing `f_target` (rad) at each sample of `y`, and the phase of each sample.
pub fn target_forcing(y: &[f64], dt: f64, spec: &FitSpec) -> Result<(Vec<f64>, Vec<f64>)> {
    check(y, dt, spec)?;
    let (v, a) = derivatives(y, dt);
    let f = (0..y.len())
        .map(|k| {
            spec.tau * spec.tau * a[k]
                - spec.alpha_z * (spec.beta_z * (spec.g - y[k]) - spec.tau * v[k])
        })
        .collect();
    let phi = (0..y.len())
        .map(|k| spec.phi0 + 2.0 * PI * k as f64 * dt / spec.tau)
        .collect();
    Ok((f, phi))
}

/// Locally weighted regression of the weights (length `n_basis`).
pub fn fit_lwr(y: &[f64], dt: f64, spec: &FitSpec) -> Result<Vec<f64>> {
    let (f, phi) = target_forcing(y, dt, spec)?;
    let mut num = vec![0.0; spec.n_basis];
    let mut den = vec![0.0; spec.n_basis];
    for (fk, pk) in f.iter().zip(&phi) {
        for (i, p) in basis_raw(spec.n_basis, spec.h, *pk).iter().enumerate() {
            num[i] += p * spec.r * fk;
            den[i] += p * spec.r * spec.r;
        }
    }
    Ok(num.iter().zip(&den).map(|(a, b)| a / b).collect())
}

/// Global least squares of the weights on the normalized basis (length `n_basis`).
pub fn fit_least_squares(y: &[f64], dt: f64, spec: &FitSpec) -> Result<Vec<f64>> {
    let (f, phi) = target_forcing(y, dt, spec)?;
    let n = spec.n_basis;
    let mut a = DMatrix::zeros(f.len(), n);
    for (k, pk) in phi.iter().enumerate() {
        let psi = basis_raw(n, spec.h, *pk);
        let s: f64 = psi.iter().sum();
        for i in 0..n {
            a[(k, i)] = spec.r * psi[i] / s;
        }
    }
    let ata = a.transpose() * &a;
    let atb = a.transpose() * DVector::from_vec(f);
    let sol = ata
        .cholesky()
        .ok_or(Error::NotPositiveDefinite { max_jitter: 0.0 })?
        .solve(&atb);
    Ok(sol.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_are_exact_for_a_quadratic_inside() {
        let dt = 0.1;
        let y: Vec<f64> = (0..20).map(|k| (k as f64 * dt).powi(2)).collect();
        let (v, a) = derivatives(&y, dt);
        for k in 1..19 {
            assert!((v[k] - 2.0 * k as f64 * dt).abs() < 1e-12);
            assert!((a[k] - 2.0).abs() < 1e-9);
        }
        assert_eq!(derivatives(&[], dt).0.len(), 0);
    }
}
