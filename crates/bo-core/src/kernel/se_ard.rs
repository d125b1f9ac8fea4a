//! Squared exponential ARD: `ρ(r²) = exp(−r²/2)`, the paper's kernel (infinitely smooth
//! samples).
//!
//! | quantity                      | formula                    |
//! |-------------------------------|----------------------------|
//! | value `ρ(r²)`                 | `exp(−r²/2)`               |
//! | `dρ/d(r²)` (x and length-scale gradients) | `−ρ/2`         |
//! | `−2 ρ'/ρ` (log-likelihood gradient)       | `1`            |

use super::StationaryKernel;

/// Squared exponential with automatic relevance determination (`"se_ard"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SeArd;

impl StationaryKernel for SeArd {
    const NAME: &'static str = "se_ard";

    #[inline]
    fn profile(r2: f64) -> f64 {
        (-0.5 * r2).exp()
    }

    #[inline]
    fn profile_and_derivative(r2: f64) -> (f64, f64) {
        let e = (-0.5 * r2).exp();
        (e, -0.5 * e)
    }

    #[inline]
    fn neg2_dlog_profile(_r2: f64) -> f64 {
        1.0
    }
}
