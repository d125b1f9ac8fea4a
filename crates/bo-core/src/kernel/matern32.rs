//! Matérn ν = 3/2 ARD: `ρ(r²) = (1 + s) e^{−s}` with `s = √3 r`, `r = √r²` (once
//! differentiable samples: rougher than Matérn-5/2, for objectives with kinks).
//!
//! | quantity                      | formula                          |
//! |-------------------------------|----------------------------------|
//! | value `ρ(r²)`                 | `(1 + s) e^{−s}`                 |
//! | `dρ/d(r²)` (x and length-scale gradients) | `−(3/2) e^{−s}` (−3/2 at 0) |
//! | `−2 ρ'/ρ` (log-likelihood gradient)       | `3 / (1 + s)`        |
//!
//! From `dρ/dr = −3 r e^{−s}` and `dρ/d(r²) = (dρ/dr) / (2r)`.

use super::StationaryKernel;

const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Matérn ν = 3/2 with automatic relevance determination (`"matern32"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Matern32;

impl StationaryKernel for Matern32 {
    const NAME: &'static str = "matern32";

    #[inline]
    fn profile(r2: f64) -> f64 {
        let s = SQRT3 * r2.sqrt();
        (1.0 + s) * (-s).exp()
    }

    #[inline]
    fn profile_and_derivative(r2: f64) -> (f64, f64) {
        let s = SQRT3 * r2.sqrt();
        let e = (-s).exp();
        ((1.0 + s) * e, -1.5 * e)
    }

    #[inline]
    fn neg2_dlog_profile(r2: f64) -> f64 {
        3.0 / (1.0 + SQRT3 * r2.sqrt())
    }
}
