//! Matérn ν = 5/2 ARD: `ρ(r²) = (1 + s + s²/3) e^{−s}` with `s = √5 r`, `r = √r²` (twice
//! differentiable samples).
//!
//! | quantity                      | formula                                    |
//! |-------------------------------|--------------------------------------------|
//! | value `ρ(r²)`                 | `(1 + s + s²/3) e^{−s}`                    |
//! | `dρ/d(r²)` (x and length-scale gradients) | `−(5/6)(1 + s) e^{−s}` (−5/6 at 0) |
//! | `−2 ρ'/ρ` (log-likelihood gradient)       | `(5/3)(1 + s) / (1 + s + s²/3)`    |
//!
//! From `dρ/dr = −(5/3) r (1 + s) e^{−s}` and `dρ/d(r²) = (dρ/dr) / (2r)`.

use super::StationaryKernel;

const SQRT5: f64 = 2.236_067_977_499_79;

/// Matérn ν = 5/2 with automatic relevance determination (`"matern52"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Matern52;

impl StationaryKernel for Matern52 {
    const NAME: &'static str = "matern52";

    #[inline]
    fn profile(r2: f64) -> f64 {
        let s = SQRT5 * r2.sqrt();
        (1.0 + s + s * s / 3.0) * (-s).exp()
    }

    #[inline]
    fn profile_and_derivative(r2: f64) -> (f64, f64) {
        let r = r2.sqrt();
        let s = SQRT5 * r;
        let e = (-s).exp();
        ((1.0 + s + s * s / 3.0) * e, -(5.0 / 6.0) * (1.0 + s) * e)
    }

    /// The ratio without an `exp`; `s` is computed as `√(5 r²)` here (the log-likelihood
    /// gradient has always used this form; it differs from `√5 · √r²` only by rounding).
    #[inline]
    fn neg2_dlog_profile(r2: f64) -> f64 {
        let s = (5.0 * r2).sqrt();
        (5.0 / 3.0) * (1.0 + s) / (1.0 + s + s * s / 3.0)
    }
}
