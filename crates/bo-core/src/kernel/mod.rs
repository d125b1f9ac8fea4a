//! Stationary ARD covariance functions: squared exponential (SE-ARD, the paper's choice),
//! Matérn-5/2 and Matérn-3/2 ARD, one file each.
//!
//! Every kernel depends on the inputs only through the *scaled squared distance*
//! `r² = Σ_i (a_i − b_i)² / l_i²` (length-scales `l_i` in the units of the inputs), so each is
//! a signal variance `s_f²` (units of the output squared) times a unit-variance *profile*
//! `ρ(r²)`, `ρ(0) = 1`:
//!
//! | kernel      | name         | `ρ(r²)`                                     | file          |
//! |-------------|--------------|---------------------------------------------|---------------|
//! | SE-ARD      | `"se_ard"`   | `exp(−r²/2)`                                | `se_ard.rs`   |
//! | Matérn-5/2  | `"matern52"` | `(1 + √5 r + 5/3 r²) exp(−√5 r)`, `r = √r²` | `matern52.rs` |
//! | Matérn-3/2  | `"matern32"` | `(1 + √3 r) exp(−√3 r)`                     | `matern32.rs` |
//!
//! Gradients with respect to the inputs and to the log-hyperparameters all follow from
//! `dρ/d(r²)`, which is finite at `r = 0` for these kernels (−1/2, −5/6, −3/2), so no special
//! case is needed for coincident points:
//!
//! * `∂k/∂a_i = 2 s_f² ρ'(r²) (a_i − b_i) / l_i²` ([`Kernel::eval_grad_a`], and the GP's
//!   predictive gradients);
//! * `∂k/∂log l_i = −2 s_f² ρ'(r²) (a_i − b_i)² / l_i²`, `∂k/∂log s_f² = k`
//!   ([`Kernel::eval_grad_log_params`]); the GP's log-likelihood gradient uses the same
//!   formula written as `k · (−2 ρ'/ρ) · (a_i − b_i)² / l_i²`, so it can reuse the stored
//!   Gram matrix without a second `exp` ([`StationaryKernel::neg2_dlog_profile`]).
//!
//! Hyperparameters are handled in log space (`log l_1, …, log l_d, log s_f²`), the space in which
//! [`crate::gp`] optimizes them. The observation noise is not part of the kernel: it belongs to
//! the GP ([`crate::gp::Hyperparameters`]).
//!
//! # Adding a kernel
//!
//! A kernel is one file in this folder with a unit struct implementing [`StationaryKernel`]
//! (its name, `ρ`, `dρ/d(r²)` and optionally the ratio `−2 ρ'/ρ`), plus one line in the
//! `kernels!` registry at the top of `kernel/mod.rs`, e.g.
//! `Matern32 => matern32::Matern32,`. The registry declares the module, re-exports the type
//! and adds a [`KernelKind`] variant with its name, parser and dispatch. Dispatch is
//! static: the GP's loops are generic in the kernel type and one `match` on the variant,
//! outside the loop, picks the monomorphized loop (no function pointer or trait object, and
//! no branch per kernel evaluation). The gradient tests in `tests/kernels.rs` run over
//! [`KernelKind::ALL`], so the new kernel is checked against finite differences without
//! further code.
//!
//! The GP's hyperparameter vector is `[log l_1..d, log s_f², log s_w²]` whatever the kernel,
//! so a kernel here is a profile of the scaled distance with no parameters of its own. The
//! trait describes that profile; the struct [`Kernel`] is a profile chosen by [`KernelKind`]
//! together with its length-scales and signal variance.

use crate::error::{Error, Result};

/// The unit-variance profile `ρ(r²)` of a stationary ARD kernel
/// `k(a, b) = s_f² ρ(Σ_i (a_i − b_i)² / l_i²)`; implemented by a unit struct per kernel file.
///
/// The functions take `r² ≥ 0` (finite) and are called in the innermost loops of the GP, so
/// they should be `#[inline]` and allocation-free.
pub trait StationaryKernel {
    /// The kernel's name as configuration and the Python layer spell it (e.g. `"matern32"`).
    const NAME: &'static str;

    /// `ρ(r²)`, with `ρ(0) = 1`.
    fn profile(r2: f64) -> f64;

    /// `(ρ(r²), dρ/d(r²))`; the derivative must be finite at `r² = 0`. It gives both the
    /// gradient in x and the gradient in the log length-scales (module docs).
    fn profile_and_derivative(r2: f64) -> (f64, f64);

    /// `−2 (dρ/d(r²)) / ρ(r²)`, the factor that turns a stored kernel value into its
    /// log-length-scale derivative in the log-likelihood gradient. The default divides the
    /// two values of [`StationaryKernel::profile_and_derivative`]; a kernel overrides it
    /// with a closed form that needs no `exp` (and stays finite where `ρ` underflows).
    #[inline]
    fn neg2_dlog_profile(r2: f64) -> f64 {
        let (rho, drho) = Self::profile_and_derivative(r2);
        -2.0 * drho / rho
    }
}

/// Declares the kernel modules and builds [`KernelKind`] and `with_kernel!` from them: one
/// line per kernel, `Variant => module::Type,` (the leading `$` is passed through to the
/// inner macro's metavariables).
macro_rules! kernels {
    ($d:tt $($variant:ident => $module:ident :: $ty:ident,)+) => {
        $(pub mod $module;)+
        $(pub use $module::$ty;)+

        /// Which covariance profile a [`Kernel`] uses: one variant per registered kernel.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum KernelKind {
            $(
                #[doc = concat!("The kernel [`", stringify!($ty), "`] (file `kernel/", stringify!($module), ".rs`).")]
                $variant,
            )+
        }

        impl KernelKind {
            /// Every registered kernel, in registration order.
            pub const ALL: &'static [KernelKind] = &[$(KernelKind::$variant),+];

            /// The kernel's name as the Python layer spells it (e.g. `"se_ard"`, `"matern52"`).
            pub fn name(self) -> &'static str {
                match self {
                    $(KernelKind::$variant => <$ty as StationaryKernel>::NAME,)+
                }
            }

            /// Unit-variance profile `ρ(r²)` and its derivative `dρ/d(r²)`, for `r² ≥ 0`.
            #[inline]
            pub fn profile(self, r2: f64) -> (f64, f64) {
                match self {
                    $(KernelKind::$variant => <$ty as StationaryKernel>::profile_and_derivative(r2),)+
                }
            }

            /// Unit-variance profile `ρ(r²)` alone.
            #[inline]
            pub fn value(self, r2: f64) -> f64 {
                match self {
                    $(KernelKind::$variant => <$ty as StationaryKernel>::profile(r2),)+
                }
            }

            /// `−2 (dρ/d(r²)) / ρ(r²)` (see [`StationaryKernel::neg2_dlog_profile`]).
            #[inline]
            pub fn neg2_dlog_profile(self, r2: f64) -> f64 {
                match self {
                    $(KernelKind::$variant => <$ty as StationaryKernel>::neg2_dlog_profile(r2),)+
                }
            }
        }

        /// `with_kernel!(kind, K => expr)` evaluates `expr` with the type alias `K` naming the
        /// kernel type of `kind`: the loops of the GP are generic in `K: StationaryKernel` and
        /// dispatch once, outside the loop, instead of once per kernel evaluation.
        macro_rules! with_kernel {
            ($d kind:expr, $d k:ident => $d body:expr) => {
                match $d kind {
                    $(crate::kernel::KernelKind::$variant => {
                        type $d k = crate::kernel::$ty;
                        $d body
                    })+
                }
            };
        }
        pub(crate) use with_kernel;
    };
}

// The registry: one line per kernel file.
kernels! { $
    SeArd => se_ard::SeArd,
    Matern52 => matern52::Matern52,
    Matern32 => matern32::Matern32,
}

impl KernelKind {
    /// Parse [`KernelKind::name`]; `arg` names the argument in the error.
    pub fn from_name(arg: &'static str, name: &str) -> Result<Self> {
        if let Some(k) = KernelKind::ALL.iter().find(|k| k.name() == name) {
            return Ok(*k);
        }
        let known: Vec<String> = KernelKind::ALL
            .iter()
            .map(|k| format!("{:?}", k.name()))
            .collect();
        Err(Error::invalid(
            arg,
            format!(
                "unknown kernel {name:?}; expected one of {}",
                known.join(", ")
            ),
        ))
    }
}

/// A stationary ARD kernel `k(a, b) = s_f² ρ(Σ_i (a_i − b_i)² / l_i²)`.
///
/// Invariant: `d ≥ 1` length-scales, all finite and `> 0`; `s_f² > 0` finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    kind: KernelKind,
    lengthscales: Vec<f64>,
    /// `1 / l_i`, cached because every distance uses it.
    inv_lengthscales: Vec<f64>,
    signal_variance: f64,
}

impl Kernel {
    /// A kernel with `lengthscales` (length `d ≥ 1`, input units, each finite and `> 0`) and
    /// `signal_variance` `s_f²` (output units squared, finite and `> 0`).
    pub fn new(kind: KernelKind, lengthscales: Vec<f64>, signal_variance: f64) -> Result<Self> {
        if lengthscales.is_empty() {
            return Err(Error::invalid(
                "lengthscales",
                "need at least one length-scale (got an empty vector)",
            ));
        }
        if let Some((i, &l)) = lengthscales
            .iter()
            .enumerate()
            .find(|(_, l)| !(l.is_finite() && **l > 0.0))
        {
            return Err(Error::invalid(
                "lengthscales",
                format!("length-scale {i} must be finite and > 0, got {l}"),
            ));
        }
        if !(signal_variance.is_finite() && signal_variance > 0.0) {
            return Err(Error::invalid(
                "signal_variance",
                format!("must be finite and > 0, got {signal_variance}"),
            ));
        }
        let inv_lengthscales = lengthscales.iter().map(|l| 1.0 / l).collect();
        Ok(Kernel {
            kind,
            lengthscales,
            inv_lengthscales,
            signal_variance,
        })
    }

    /// A kernel from log-hyperparameters `theta = [log l_1, …, log l_d, log s_f²]` (length d + 1).
    pub fn from_log_params(kind: KernelKind, theta: &[f64]) -> Result<Self> {
        if theta.len() < 2 {
            return Err(Error::invalid(
                "theta",
                format!("need d + 1 >= 2 log-hyperparameters, got {}", theta.len()),
            ));
        }
        let d = theta.len() - 1;
        Kernel::new(
            kind,
            theta[..d].iter().map(|t| t.exp()).collect(),
            theta[d].exp(),
        )
    }

    /// Log-hyperparameters `[log l_1, …, log l_d, log s_f²]` (length d + 1).
    pub fn log_params(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.lengthscales.iter().map(|l| l.ln()).collect();
        v.push(self.signal_variance.ln());
        v
    }

    /// The profile in use.
    pub fn kind(&self) -> KernelKind {
        self.kind
    }

    /// Input dimension `d`.
    pub fn dim(&self) -> usize {
        self.lengthscales.len()
    }

    /// Length-scales `l_i` (input units), length `d`.
    pub fn lengthscales(&self) -> &[f64] {
        &self.lengthscales
    }

    /// `1 / l_i`, length `d`.
    pub fn inv_lengthscales(&self) -> &[f64] {
        &self.inv_lengthscales
    }

    /// Signal variance `s_f²` (output units squared) = `k(a, a)`.
    pub fn signal_variance(&self) -> f64 {
        self.signal_variance
    }

    /// Scaled squared distance `Σ_i (a_i − b_i)² / l_i²`. `a`, `b` have length `d`.
    #[inline]
    pub fn scaled_sq_dist(&self, a: &[f64], b: &[f64]) -> f64 {
        debug_assert_eq!(a.len(), self.dim());
        debug_assert_eq!(b.len(), self.dim());
        a.iter()
            .zip(b)
            .zip(&self.inv_lengthscales)
            .map(|((x, y), il)| {
                let t = (x - y) * il;
                t * t
            })
            .sum()
    }

    /// `k(a, b)` (output units squared). `a`, `b` have length `d`.
    #[inline]
    pub fn eval(&self, a: &[f64], b: &[f64]) -> f64 {
        self.signal_variance * self.kind.value(self.scaled_sq_dist(a, b))
    }

    /// `k(a, b)` and its gradient with respect to `a`, written to `grad_a` (length `d`).
    pub fn eval_grad_a(&self, a: &[f64], b: &[f64], grad_a: &mut [f64]) -> f64 {
        let (rho, drho) = self.kind.profile(self.scaled_sq_dist(a, b));
        // ∂r²/∂a_i = 2 (a_i − b_i) / l_i².
        let c = 2.0 * self.signal_variance * drho;
        for i in 0..self.dim() {
            let il = self.inv_lengthscales[i];
            grad_a[i] = c * (a[i] - b[i]) * il * il;
        }
        self.signal_variance * rho
    }

    /// `k(a, b)` and its gradient with respect to the log-hyperparameters
    /// `[log l_1, …, log l_d, log s_f²]`, written to `grad` (length d + 1).
    pub fn eval_grad_log_params(&self, a: &[f64], b: &[f64], grad: &mut [f64]) -> f64 {
        let d = self.dim();
        let (rho, drho) = self.kind.profile(self.scaled_sq_dist(a, b));
        // ∂r²/∂log l_i = −2 (a_i − b_i)² / l_i².
        let c = -2.0 * self.signal_variance * drho;
        for i in 0..d {
            let t = (a[i] - b[i]) * self.inv_lengthscales[i];
            grad[i] = c * t * t;
        }
        let k = self.signal_variance * rho;
        grad[d] = k;
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let k = Kernel::new(KernelKind::SeArd, vec![1.0, 2.0], 3.0).unwrap();
        let v = k.eval(&[0.0, 0.0], &[1.0, 2.0]);
        assert!((v - 3.0 * (-1.0f64).exp()).abs() < 1e-15);
        let m = Kernel::new(KernelKind::Matern52, vec![1.0], 1.0).unwrap();
        let r = 0.7f64;
        let want = (1.0 + 5f64.sqrt() * r + 5.0 / 3.0 * r * r) * (-(5f64.sqrt()) * r).exp();
        assert!((m.eval(&[0.0], &[r]) - want).abs() < 1e-15);
        assert_eq!(m.eval(&[0.3], &[0.3]), 1.0);
    }

    #[test]
    fn profile_derivative_matches_finite_differences() {
        for kind in [KernelKind::SeArd, KernelKind::Matern52] {
            for &r2 in &[0.01, 0.3, 1.0, 4.0, 17.0] {
                let h = 1e-6 * r2;
                let fd = (kind.value(r2 + h) - kind.value(r2 - h)) / (2.0 * h);
                let (_, d) = kind.profile(r2);
                assert!((fd - d).abs() <= 1e-7 * d.abs().max(1e-12), "{kind:?} {r2}");
            }
        }
    }

    #[test]
    fn rejects_bad_hyperparameters() {
        assert!(Kernel::new(KernelKind::SeArd, vec![], 1.0).is_err());
        assert!(Kernel::new(KernelKind::SeArd, vec![0.0], 1.0).is_err());
        assert!(Kernel::new(KernelKind::SeArd, vec![f64::NAN], 1.0).is_err());
        assert!(Kernel::new(KernelKind::SeArd, vec![1.0], -1.0).is_err());
        assert!(KernelKind::from_name("kernel", "rbf").is_err());
        assert_eq!(
            KernelKind::from_name("kernel", "matern52").unwrap(),
            KernelKind::Matern52
        );
    }
}
