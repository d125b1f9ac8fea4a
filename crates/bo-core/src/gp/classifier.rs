//! Gaussian-process classification of binomial counts (the fall model of gait optimization):
//! each training point `x_i` had `k_i` events (falls) in `m_i` trials (runs), and the model
//! gives `P(event | x)`, its input gradient and the latent mean and variance behind it.
//!
//! # Model
//! A latent function `f(x) = b + g(x)`, `g ~ GP(0, k)`, with `k` an ARD kernel of
//! [`crate::kernel`] (SE-ARD by default: `k(x, x') = s_f² exp(−½ Σ_p (x_p − x'_p)² / l_p²)`)
//! and a constant prior mean `b` (the *bias*, latent units). The counts are binomial,
//! `k_i ~ Binomial(m_i, σ(f(x_i)))`, with the response `σ` given by the [`Link`]: the logistic
//! function (`Link::Logit`, the default) or the standard normal cdf `Φ` (`Link::Probit`).
//! `m_i = 1` is ordinary binary GP classification.
//!
//! # Approximation (Rasmussen & Williams 2006, *GPML*, ch. 3 and 5)
//! The posterior of the latent values at the training points is approximated by a Gaussian at
//! its mode `f̂` (Laplace). The mode is found by Newton's method (Alg. 3.1, written for the
//! binomial log likelihood and a non-zero mean), with step halving so that no step lowers
//! `Ψ(f) = log p(k | f) − ½ (f − b)ᵀ K⁻¹ (f − b)` (`Ψ` is concave for both links, so this
//! converges from any start); it stops once the full Newton step moves no latent value by
//! more than `1e-9`, and takes that last step (Newton converges quadratically, so what remains
//! is of the order of that step squared).
//! With `W = −∇∇ log p(k | f̂)` (diagonal, `≥ 0`) and `B = I + W^½ K W^½ = L Lᵀ`:
//!
//! * approximate log marginal likelihood (nats):
//!   `log q(k | X, θ) = Ψ(f̂) − Σ_i log L_ii`, including the binomial coefficients
//!   `log C(m_i, k_i)` of `log p(k | f)`, so it is a log probability of the counts;
//! * its gradient in every hyperparameter (Alg. 5.1), including the implicit dependence of
//!   `f̂` on θ; for the bias `∂/∂b = Σ_i a_i + s₂ᵀ (I + K W)⁻¹ 1`, `a = K⁻¹ (f̂ − b)`;
//! * prediction at `x` (Alg. 3.2): latent mean `μ = b + k_*ᵀ a`, variance
//!   `V = s_f² − vᵀv`, `v = L⁻¹ W^½ k_*` (clipped into `[0, s_f²]`), and
//!   `P(event | x) = ∫ σ(f) N(f; μ, V) df`. For the probit link this is exactly
//!   `Φ(μ / √(1 + V))`. For the logit link it is MacKay's approximation `σ(κ μ)`,
//!   `κ = (1 + π V / 8)^{−½}` (GPML §3.4; Bishop 2006, eq. 4.154), exact at `V = 0`. Measured
//!   against the exact integral (`tests/classifier.rs`) over `μ ∈ [−8, 8]`, `V ∈ [0, 30]`: at
//!   most 0.015 off, and never below it where the probability is under 5 % (`μ ≤ −3`), so small
//!   risks are overstated, not understated. (The other common choice, `Φ(λ μ / √(1 + λ² V))`
//!   with `λ² = π/8`, inherits the Gaussian tail of `Φ(λ·)`: at `μ = −5`, `V = 0.01` it gives
//!   0.09 % for a 0.67 % risk, 7.6 times too small, which a risk bound cannot afford.)
//!   Both are returned as `P = g(z)` with the response `g` of the link ([`Link::response`])
//!   and the `z` of [`ClassifierPrediction`], so `P(no event) = g(−z)` and
//!   `log P(no event)` ([`Link::log_response`]`(−z)`) are available without cancellation.
//!
//! Jitter: `K` is used as it is unless the Cholesky factorization of `B` fails (a pivot not
//! above `1e-12 ·` its mean diagonal); then `1e-10, 1e-9, …, 1e-2 · s_f²` is added to the
//! diagonal of `K` in turn ([`GpClassifier::jitter`] reports the one used) and, if even the
//! largest fails, the result is [`Error::NotPositiveDefinite`]. Duplicate inputs need no jitter
//! (`B` stays positive definite when `K` is singular) and are equivalent to one point with the
//! summed counts.
//!
//! # Hyperparameters, priors, defaults
//! The vector θ = `[log l_1, …, log l_d, log s_f², b]` (length d + 2; note the bias is *not*
//! logged). MAP fitting ([`GpClassifier::optimize_hyperparameters`]) maximizes
//! `log q(k | X, θ) + log p(θ)` with this crate's L-BFGS-B from several starts (start 0: the
//! current θ; start `r ≥ 1`: a draw from the prior for the kernel parameters, made with
//! `Rng::from_stream(seed, r)`, and the bias that matches the base rate for the drawn `s_f²`),
//! keeping the best, ties to the lowest index. Defaults ([`ClassifierPrior::default`],
//! [`ClassifierBounds::default`]) assume inputs in the unit cube:
//!
//! | parameter | prior                          | 95 % prior range | bounds         |
//! |-----------|--------------------------------|------------------|----------------|
//! | `l_p`     | `log l ~ N(log 0.5, 1²)`       | 0.07 … 3.6       | `[1e-2, 1e2]`  |
//! | `s_f²`    | `log s_f² ~ N(log 4, 1²)`      | 0.56 … 28        | `[1e-3, 1e3]`  |
//! | `b`       | `b ~ N(0, 3²)` (when learned)  | −5.9 … 5.9       | `[−20, 20]`    |
//!
//! Why: the length-scale prior is the regression GP's (half the box, [`super::prior`]); a
//! latent standard deviation of 2 (`s_f² = 4`) moves a logit-link probability of 0.5 to 0.12
//! or 0.88 at ±1 s_f, and standard deviations up to 5 (0.007 or 0.993) stay inside the 95 %
//! range; the bias prior covers base rates from 0.3 % to 99.7 % at 2 σ (logit).
//!
//! The bias is chosen by [`BiasMode`]: learned with the kernel (the default), fixed, or tied to
//! the empirical base rate `p̂ = (Σ k_i + ½) / (Σ m_i + 1)` so that far from the data (where the
//! latent reverts to `N(b, s_f²)`) `P(event | x) = p̂` exactly.
//!
//! # Which model (measured)
//! `crates/fox-sim/examples/fall_model_check.rs` fits the models on 100 Fox gaits x 3 runs
//! and scores them on 400 held-out gaits x 3 runs (per-run log-loss, 3 seeds each). Near
//! `HAND_TUNED` (±15 % of each range, about 80 % of runs fall) the logit and probit
//! classifiers cut the base rate's log-loss from 0.471 to 0.351 and 0.349 on every seed, ahead
//! of a GP on the log fall time ([`super::fall_time`], 0.382). Uniform in the whole box (93 %
//! fall) nothing beats the base rate reliably (logit 0.255, base rate 0.254), and the probit's
//! thin Gaussian tails cost it (0.280): hence the logit link by default. A bias tied to the
//! base rate was slightly better in the box (0.249) and slightly worse near `HAND_TUNED`
//! (0.357) than a learned one, so the bias is learned by default.
//!
//! # Units and shapes
//! Inputs are **row-major**: `n` points in `d` dimensions are `n·d` values, point `i` at
//! `[i·d, (i+1)·d)`, in the units of the length-scales (the defaults are for the unit cube; the
//! classifier does not rescale). Counts are `u32` with `1 ≤ m_i` and `k_i ≤ m_i`. Latent values
//! are in logit (or probit) units; probabilities are in `[0, 1]`.
//!
//! # Example
//! ```
//! use bo_core::gp::classifier::{
//!     ClassifierFitOptions, ClassifierHyperparameters, GpClassifier, Link,
//! };
//! use bo_core::kernel::KernelKind;
//!
//! // 30 points on [0, 1]; 3 runs each; the right half falls in every run, the left in none.
//! let x: Vec<f64> = (0..30).map(|i| i as f64 / 29.0).collect();
//! let runs = vec![3u32; 30];
//! let falls: Vec<u32> = x.iter().map(|&v| if v > 0.5 { 3 } else { 0 }).collect();
//! let init = ClassifierHyperparameters::isotropic(1, 0.3, 4.0, 0.0);
//! let (clf, _report) = GpClassifier::fit(
//!     KernelKind::SeArd, Link::Logit, &init, &x, &falls, &runs, &ClassifierFitOptions::default(),
//! )?;
//! let mut ws = clf.workspace();
//! assert!(clf.prob(&[0.1], &mut ws) < 0.1 && clf.prob(&[0.9], &mut ws) > 0.9);
//!
//! // What an acquisition needs: P(fall | x) and its gradient, allocation-free.
//! let (mut dp, mut dz) = ([0.0], [0.0]);
//! let p = clf.predict_with_grad(&[0.5], &mut ws, &mut dp, &mut dz);
//! assert!(p.prob > 0.1 && p.prob < 0.9 && dp[0] > 0.0);
//! # Ok::<(), bo_core::Error>(())
//! ```

use super::linalg;
use super::prior::LogNormalPrior;
use crate::error::{Error, Result};
use crate::kernel::{Kernel, KernelKind};
use crate::lbfgs::{LbfgsOptions, Termination, minimize};
use crate::rng::Rng;
use crate::special::{dlog_norm_cdf, log_norm_cdf, norm_cdf, norm_pdf};
use nalgebra::DMatrix;
use rayon::prelude::*;

/// `c² = π/8` of MacKay's `κ = (1 + c² V)^{−½}` for the logit (`c = √(π/8)`).
const LOGIT_C2: f64 = std::f64::consts::PI / 8.0;
/// Newton stops once its full step moves no latent value by more than this (latent units). A
/// criterion on the gain in `Ψ` instead leaves an error of order √gain in `f̂` before the last
/// step and so a noise of ~1e-8 in the LML, which the log-determinant feels to first order.
const NEWTON_XTOL: f64 = 1e-9;
/// A step may lower `Ψ` by this much relative to `max(1, |Ψ|)` and still be accepted: the
/// rounding of a sum of n log likelihoods is far below it, a real loss far above.
const PSI_SLACK: f64 = 1e-12;
/// Most Newton iterations of one mode search (each is one n × n factorization); with step
/// halving the search converges in well under 30 on every problem tried.
const MAX_NEWTON: usize = 100;
/// Most halvings of one Newton step before the step is given up (converged to rounding).
const MAX_HALVINGS: usize = 40;
/// Pivot floor of the factorization of `B`, relative to its mean diagonal (as in the GP).
const PIVOT_RTOL: f64 = 1e-12;
/// Jitter ladder on the diagonal of `K`, as multiples of `s_f²`.
const JITTER_START: f64 = 1e-10;
const JITTER_MAX: f64 = 1e-2;

/// The response function linking the latent `f` to the event probability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Link {
    /// `P = σ(f) = 1 / (1 + e^{−f})`; predictions use MacKay's approximation (module docs).
    #[default]
    Logit,
    /// `P = Φ(f)`, the standard normal cdf; predictions are exact given the Laplace posterior.
    Probit,
}

impl Link {
    /// The link's name as the Python layer spells it: `"logit"` or `"probit"`.
    pub fn name(self) -> &'static str {
        match self {
            Link::Logit => "logit",
            Link::Probit => "probit",
        }
    }

    /// Parse [`Link::name`]; `arg` names the argument in the error.
    pub fn from_name(arg: &'static str, name: &str) -> Result<Self> {
        match name {
            "logit" => Ok(Link::Logit),
            "probit" => Ok(Link::Probit),
            other => Err(Error::invalid(
                arg,
                format!("unknown link {other:?}; expected \"logit\" or \"probit\""),
            )),
        }
    }

    /// The response `g(t)`: the logistic `σ(t)` or the normal cdf `Φ(t)`.
    pub fn response(self, t: f64) -> f64 {
        match self {
            Link::Logit => logistic(t).0,
            Link::Probit => norm_cdf(t),
        }
    }

    /// `log g(t)`, accurate where `g(t)` underflows (`−softplus(−t)` or `log Φ(t)`).
    pub fn log_response(self, t: f64) -> f64 {
        match self {
            Link::Logit => -softplus(-t),
            Link::Probit => log_norm_cdf(t),
        }
    }

    /// `g'(t)`: `σ(t) σ(−t)` or `φ(t)`.
    fn response_derivative(self, t: f64) -> f64 {
        match self {
            Link::Logit => {
                let (p, q) = logistic(t);
                p * q
            }
            Link::Probit => norm_pdf(t),
        }
    }

    /// `d log g(t) / dt`: `σ(−t)` or `φ(t)/Φ(t)`, accurate where `g(t)` underflows.
    pub fn dlog_response(self, t: f64) -> f64 {
        match self {
            Link::Logit => logistic(-t).0,
            Link::Probit => crate::special::dlog_norm_cdf(t),
        }
    }

    /// The inverse response `g⁻¹(p)` for `0 < p < 1`.
    pub fn inverse_response(self, p: f64) -> f64 {
        match self {
            Link::Logit => (p / (1.0 - p)).ln(),
            Link::Probit => norm_quantile(p),
        }
    }

    /// `c²` of `P(event | x) = g(μ / √(1 + c² V))`: π/8 for the logit (MacKay), 1 for the
    /// probit (exact).
    fn c2(self) -> f64 {
        match self {
            Link::Logit => LOGIT_C2,
            Link::Probit => 1.0,
        }
    }

    /// `log p(k | f)` without the binomial coefficient, its first derivative in `f`, `W` (minus
    /// the second, clipped at 0 against rounding) and the third derivative, for `k` of `m`.
    #[inline]
    fn derivatives(self, k: f64, m: f64, f: f64) -> LikDerivs {
        let j = m - k;
        match self {
            Link::Logit => {
                let (p, q) = logistic(f);
                // log σ(f) = −softplus(−f), log(1 − σ(f)) = −softplus(f).
                let lp = -k * softplus(-f) - j * softplus(f);
                let w = m * p * q;
                LikDerivs {
                    lp,
                    d1: k * q - j * p,
                    w,
                    d3: -w * (q - p),
                }
            }
            Link::Probit => {
                // r(z) = φ(z)/Φ(z) and its derivatives r' = −r (z + r),
                // r'' = −r' (z + r) − r (1 + r').
                let (rp, rp1, rp2) = inv_mills_derivs(f);
                let (rn, rn1, rn2) = inv_mills_derivs(-f);
                let mut lp = 0.0;
                if k > 0.0 {
                    lp += k * log_norm_cdf(f);
                }
                if j > 0.0 {
                    lp += j * log_norm_cdf(-f);
                }
                LikDerivs {
                    lp,
                    d1: k * rp - j * rn,
                    w: (-(k * rp1 + j * rn1)).max(0.0),
                    d3: k * rp2 - j * rn2,
                }
            }
        }
    }
}

/// Per-point log likelihood and its derivatives in the latent value.
#[derive(Debug, Clone, Copy)]
pub(super) struct LikDerivs {
    /// `log p(y_i | f_i)` without the f-independent terms of [`PointLikelihood::constant`].
    pub(super) lp: f64,
    /// `∂ lp / ∂f`.
    pub(super) d1: f64,
    /// `W = −∂² lp / ∂f²`, `≥ 0` (log-concave likelihoods only).
    pub(super) w: f64,
    /// `∂³ lp / ∂f³`.
    pub(super) d3: f64,
}

/// A log-concave likelihood that factorizes over the training points,
/// `log p(y | f) = Σ_i lp_i(f_i) + constant`: what the Laplace engine needs of a model.
pub(super) trait PointLikelihood {
    /// `lp_i` and its derivatives at `f`.
    fn derivs(&self, i: usize, f: f64) -> LikDerivs;
    /// The f-independent part of `log p(y | f)` (nats).
    fn constant(&self) -> f64;
}

/// Binomial counts with a link: `k_i` events of `m_i` trials.
struct Binomial<'a> {
    link: Link,
    falls: &'a [u32],
    runs: &'a [u32],
}

impl PointLikelihood for Binomial<'_> {
    #[inline]
    fn derivs(&self, i: usize, f: f64) -> LikDerivs {
        self.link
            .derivatives(self.falls[i] as f64, self.runs[i] as f64, f)
    }

    fn constant(&self) -> f64 {
        self.falls
            .iter()
            .zip(self.runs)
            .map(|(&k, &m)| log_binomial(m, k))
            .sum()
    }
}

/// `(σ(f), 1 − σ(f))`, each to full relative precision.
#[inline]
fn logistic(f: f64) -> (f64, f64) {
    if f >= 0.0 {
        let e = (-f).exp();
        (1.0 / (1.0 + e), e / (1.0 + e))
    } else {
        let e = f.exp();
        (e / (1.0 + e), 1.0 / (1.0 + e))
    }
}

/// `log(1 + e^t)` without overflow.
#[inline]
fn softplus(t: f64) -> f64 {
    t.max(0.0) + (-t.abs()).exp().ln_1p()
}

/// `r(z) = φ(z)/Φ(z)` and its first two derivatives.
#[inline]
fn inv_mills_derivs(z: f64) -> (f64, f64, f64) {
    let r = dlog_norm_cdf(z);
    let s = z + r;
    let r1 = -r * s;
    (r, r1, -r1 * s - r * (1.0 + r1))
}

/// `log C(m, k)` for `k ≤ m`, exact up to rounding (a sum of `min(k, m − k)` logs).
fn log_binomial(m: u32, k: u32) -> f64 {
    let j = k.min(m - k);
    (1..=j).map(|i| ((m - j + i) as f64 / i as f64).ln()).sum()
}

/// `Φ⁻¹(p)` for `0 < p < 1` by bisection (called once per fit, so simplicity wins).
fn norm_quantile(p: f64) -> f64 {
    let (mut lo, mut hi) = (-40.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if norm_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * mid.abs().max(1.0) {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Classifier hyperparameters in natural units.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassifierHyperparameters {
    /// Length-scales `l_p` (input units), one per input dimension, each finite and `> 0`.
    pub lengthscales: Vec<f64>,
    /// Latent signal variance `s_f²` (latent units squared), finite and `> 0`.
    pub signal_variance: f64,
    /// The constant prior mean `b` of the latent (latent units), finite.
    pub bias: f64,
}

impl ClassifierHyperparameters {
    /// The same length-scale in all `d` dimensions.
    pub fn isotropic(d: usize, lengthscale: f64, signal_variance: f64, bias: f64) -> Self {
        ClassifierHyperparameters {
            lengthscales: vec![lengthscale; d],
            signal_variance,
            bias,
        }
    }

    /// Input dimension `d`.
    pub fn dim(&self) -> usize {
        self.lengthscales.len()
    }

    /// Check every value: at least one length-scale, all finite, scales `> 0`.
    pub fn validate(&self) -> Result<()> {
        // The kernel checks the length-scales and the signal variance with named errors.
        Kernel::new(
            KernelKind::SeArd,
            self.lengthscales.clone(),
            self.signal_variance,
        )?;
        if !self.bias.is_finite() {
            return Err(Error::invalid(
                "bias",
                format!("must be finite, got {}", self.bias),
            ));
        }
        Ok(())
    }

    /// θ = `[log l_1, …, log l_d, log s_f², b]` (length d + 2).
    pub fn to_theta(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.lengthscales.iter().map(|l| l.ln()).collect();
        t.push(self.signal_variance.ln());
        t.push(self.bias);
        t
    }

    /// Inverse of [`ClassifierHyperparameters::to_theta`]; `theta` has length d + 2 ≥ 3.
    pub fn from_theta(theta: &[f64]) -> Result<Self> {
        if theta.len() < 3 {
            return Err(Error::invalid(
                "theta",
                format!("need d + 2 >= 3 hyperparameters, got {}", theta.len()),
            ));
        }
        let d = theta.len() - 2;
        let h = ClassifierHyperparameters {
            lengthscales: theta[..d].iter().map(|t| t.exp()).collect(),
            signal_variance: theta[d].exp(),
            bias: theta[d + 1],
        };
        h.validate().map_err(|_| {
            Error::invalid(
                "theta",
                format!("{theta:?} does not map to finite positive scales and a finite bias"),
            )
        })?;
        Ok(h)
    }
}

/// A Gaussian prior `N(mean, std²)` on a hyperparameter that is not logged (the bias).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalPrior {
    /// Mean (latent units).
    pub mean: f64,
    /// Standard deviation, finite and `> 0`.
    pub std: f64,
}

impl NormalPrior {
    /// `log N(t; mean, std²)` and its derivative in `t`.
    #[inline]
    pub fn log_density(&self, t: f64) -> (f64, f64) {
        // A Gaussian in t: the same formula as the log-normal prior's density of log-values.
        LogNormalPrior {
            mean: self.mean,
            std: self.std,
        }
        .log_density(t)
    }
}

/// Independent priors on the classifier's hyperparameters (the "P" of MAP); the same prior for
/// every length-scale. `log p(θ)` is taken in θ-space and includes the normalizing constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassifierPrior {
    /// Prior on each `log l_p`. Default `N(log 0.5, 1²)`.
    pub lengthscale: LogNormalPrior,
    /// Prior on `log s_f²`. Default `N(log 4, 1²)`.
    pub signal_variance: LogNormalPrior,
    /// Prior on the bias `b`, used only when it is learned ([`BiasMode::Learned`]).
    /// Default `N(0, 3²)`.
    pub bias: NormalPrior,
}

impl Default for ClassifierPrior {
    fn default() -> Self {
        ClassifierPrior {
            lengthscale: LogNormalPrior::with_median(0.5, 1.0),
            signal_variance: LogNormalPrior::with_median(4.0, 1.0),
            bias: NormalPrior {
                mean: 0.0,
                std: 3.0,
            },
        }
    }
}

impl ClassifierPrior {
    /// Check every component has a finite mean and a finite std `> 0`.
    pub fn validate(&self) -> Result<()> {
        self.lengthscale.validate("prior")?;
        self.signal_variance.validate("prior")?;
        LogNormalPrior {
            mean: self.bias.mean,
            std: self.bias.std,
        }
        .validate("prior")
    }

    /// `log p` of the kernel part `θ[..d+1]` (and of `θ[d+1]` if `with_bias`), adding the
    /// gradient to `grad` (length d + 2).
    fn log_density(&self, theta: &[f64], with_bias: bool, grad: &mut [f64]) -> f64 {
        let d = theta.len() - 2;
        let mut total = 0.0;
        for (p, g) in theta[..d].iter().zip(grad.iter_mut()) {
            let (v, dv) = self.lengthscale.log_density(*p);
            total += v;
            *g += dv;
        }
        let (v, dv) = self.signal_variance.log_density(theta[d]);
        total += v;
        grad[d] += dv;
        if with_bias {
            let (v, dv) = self.bias.log_density(theta[d + 1]);
            total += v;
            grad[d + 1] += dv;
        }
        total
    }
}

/// Box bounds on the hyperparameters in natural units, `(lower, upper)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassifierBounds {
    /// Bounds on every length-scale (input units), `0 < lower ≤ upper < ∞`. Default `(1e-2, 1e2)`.
    pub lengthscale: (f64, f64),
    /// Bounds on `s_f²` (latent units squared), `0 < lower ≤ upper < ∞`. Default `(1e-3, 1e3)`.
    pub signal_variance: (f64, f64),
    /// Bounds on a learned bias (latent units), finite, `lower ≤ upper`. Default `(−20, 20)`.
    pub bias: (f64, f64),
}

impl Default for ClassifierBounds {
    fn default() -> Self {
        ClassifierBounds {
            lengthscale: (1e-2, 1e2),
            signal_variance: (1e-3, 1e3),
            bias: (-20.0, 20.0),
        }
    }
}

impl ClassifierBounds {
    /// Check each pair.
    pub fn validate(&self) -> Result<()> {
        for (what, (lo, hi)) in [
            ("lengthscale", self.lengthscale),
            ("signal_variance", self.signal_variance),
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
        let (lo, hi) = self.bias;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(Error::invalid(
                "bounds",
                format!("bias bounds must be finite with lower <= upper, got ({lo}, {hi})"),
            ));
        }
        Ok(())
    }
}

/// How the bias (the constant prior mean of the latent) is set when hyperparameters are fitted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum BiasMode {
    /// Fitted by MAP with the kernel hyperparameters (prior [`ClassifierPrior::bias`],
    /// bounds [`ClassifierBounds::bias`]). The default.
    #[default]
    Learned,
    /// Held at the given value (latent units), e.g. `Fixed(0.0)` for the zero-mean classifier
    /// of GPML and scikit-learn.
    Fixed(f64),
    /// Tied to the empirical base rate `p̂ = (Σ k_i + ½) / (Σ m_i + 1)`:
    /// `b = g⁻¹(p̂) √(1 + c² s_f²)` (`g⁻¹` the logit or `Φ⁻¹`, `c² = π/8` for the logit and 1
    /// for the probit), so that the prior predictive probability, the model's answer far from
    /// all data, is `p̂` for every `s_f²`.
    BaseRate,
    /// Tied the same way to a given probability `p` (`0 < p < 1`) instead of `p̂`: far from
    /// all data the model answers `p` (e.g. a pessimistic prior for a safe start).
    Rate(f64),
}

impl BiasMode {
    /// Whether the bias follows `s_f²` ([`BiasMode::BaseRate`], [`BiasMode::Rate`]).
    fn matched(self) -> bool {
        matches!(self, BiasMode::BaseRate | BiasMode::Rate(_))
    }
}

/// Options of [`GpClassifier::optimize_hyperparameters`].
#[derive(Debug, Clone)]
pub struct ClassifierFitOptions {
    /// Prior on θ; `None` means maximum (approximate) likelihood within the same bounds.
    /// Default `Some(ClassifierPrior::default())`.
    pub prior: Option<ClassifierPrior>,
    /// Box bounds. Default [`ClassifierBounds::default`].
    pub bounds: ClassifierBounds,
    /// How the bias is set. Default [`BiasMode::Learned`].
    pub bias: BiasMode,
    /// Total number of L-BFGS-B starts (≥ 1), the warm start included. Default 5.
    pub restarts: usize,
    /// Seed of the random starts. Default 0.
    pub seed: u64,
    /// Options of each L-BFGS-B run. Default: `LbfgsOptions` with `gtol = 1e-6`,
    /// `max_iter = 200` (θ is known to a few digits at best; tighter only costs evaluations).
    pub lbfgs: LbfgsOptions,
    /// Run the starts on the rayon pool (same result either way). Default true.
    pub parallel: bool,
}

impl Default for ClassifierFitOptions {
    fn default() -> Self {
        ClassifierFitOptions {
            prior: Some(ClassifierPrior::default()),
            bounds: ClassifierBounds::default(),
            bias: BiasMode::Learned,
            restarts: 5,
            seed: 0,
            lbfgs: LbfgsOptions {
                gtol: 1e-6,
                max_iter: 200,
                ..LbfgsOptions::default()
            },
            parallel: true,
        }
    }
}

/// What one L-BFGS-B start of a classifier fit did.
#[derive(Debug, Clone)]
pub struct ClassifierRestart {
    /// Starting θ (length d + 2).
    pub start: Vec<f64>,
    /// Final θ (equal to `start` if the run failed). With [`BiasMode::BaseRate`] its bias
    /// entry is the derived bias.
    pub theta: Vec<f64>,
    /// Final log posterior (the approximate LML without a prior); `-inf` if the run failed.
    pub log_posterior: f64,
    /// Objective evaluations used (each one Laplace approximation and its gradient).
    pub nfev: usize,
    /// Why L-BFGS-B stopped, or `None` if it failed with `error`.
    pub termination: Option<Termination>,
    /// The error that stopped this start, if any.
    pub error: Option<Error>,
}

/// Summary of a classifier hyperparameter fit.
#[derive(Debug, Clone)]
pub struct ClassifierFitReport {
    /// Index of the winning start in `restarts`.
    pub best: usize,
    /// One entry per start, in start order.
    pub restarts: Vec<ClassifierRestart>,
    /// Log posterior of the fitted classifier (nats).
    pub log_posterior: f64,
    /// Approximate log marginal likelihood of the fitted classifier (nats).
    pub log_marginal_likelihood: f64,
    /// Total objective evaluations over all starts.
    pub nfev: usize,
}

/// The prediction at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassifierPrediction {
    /// Posterior mean `μ` of the latent (latent units).
    pub latent_mean: f64,
    /// Posterior variance `V` of the latent (latent units squared), in `[0, s_f²]`.
    pub latent_var: f64,
    /// `z = μ / √(1 + c² V)` (`c² = π/8` for the logit, 1 for the probit), so that
    /// `prob = g(z)` and `P(no event) = g(−z)` with `g` = [`Link::response`].
    pub z: f64,
    /// `P(event | x)`, the response averaged over the latent posterior (module docs).
    pub prob: f64,
}

/// Reusable buffers of the one-point prediction paths; create with [`GpClassifier::workspace`].
/// Grows (allocates) only for a classifier with more points or dimensions than it has seen.
#[derive(Debug, Clone, Default)]
pub struct ClassifierWorkspace {
    /// `k_*`, then `W^½ k_*`, `v = L⁻¹ W^½ k_*`, `L⁻ᵀ v` (length n).
    k: Vec<f64>,
    /// `∂k(x, x_j)/∂x`, row-major n × d.
    dk: Vec<f64>,
}

impl ClassifierWorkspace {
    pub(super) fn ensure(&mut self, n: usize, d: usize) {
        if self.k.len() != n {
            self.k.resize(n, 0.0);
        }
        if self.dk.len() != n * d {
            self.dk.resize(n * d, 0.0);
        }
    }
}

/// The training data, borrowed.
#[derive(Clone, Copy)]
struct Data<'a> {
    x: &'a [f64],
    d: usize,
    falls: &'a [u32],
    runs: &'a [u32],
}

/// `y = K x` for the symmetric `k` (n × n, both triangles stored). Allocation-free.
pub(super) fn symv(k: &DMatrix<f64>, x: &[f64], y: &mut [f64]) {
    let n = k.nrows();
    y.iter_mut().for_each(|v| *v = 0.0);
    let s = k.as_slice();
    for (j, &xj) in x.iter().enumerate() {
        if xj != 0.0 {
            for (yi, kij) in y.iter_mut().zip(&s[j * n..(j + 1) * n]) {
                *yi += kij * xj;
            }
        }
    }
}

/// One Laplace approximation at fixed hyperparameters: `K`, the mode and the factor of `B`.
#[derive(Debug, Clone)]
pub(super) struct Laplace {
    /// `K_f + jitter I`, n × n, both triangles.
    k: DMatrix<f64>,
    /// Lower Cholesky factor of `B = I + W^½ K W^½` at the mode.
    l: DMatrix<f64>,
    /// `a = K⁻¹ (f̂ − b)` (the Newton iterate that defines the mode).
    a: Vec<f64>,
    /// The mode `f̂ = b + K a`.
    f: Vec<f64>,
    /// `∂ log p / ∂f` at `f̂`.
    d1: Vec<f64>,
    /// `W^½` at `f̂`.
    sw: Vec<f64>,
    /// `∂³ log p / ∂f³` at `f̂`.
    d3: Vec<f64>,
    /// `Ψ(f̂)` including the binomial coefficients.
    psi: f64,
    /// Jitter on the diagonal of `K` (absolute).
    jitter: f64,
    /// Newton iterations of the last mode search.
    iters: usize,
    /// `a` is a valid warm start for the next mode search.
    warm: bool,
    // Scratch (length n each).
    w: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    da: Vec<f64>,
    kda: Vec<f64>,
}

impl Laplace {
    pub(super) fn new(n: usize) -> Self {
        Laplace {
            k: DMatrix::zeros(n, n),
            l: DMatrix::zeros(n, n),
            a: vec![0.0; n],
            f: vec![0.0; n],
            d1: vec![0.0; n],
            sw: vec![0.0; n],
            d3: vec![0.0; n],
            psi: f64::NEG_INFINITY,
            jitter: 0.0,
            iters: 0,
            warm: false,
            w: vec![0.0; n],
            t1: vec![0.0; n],
            t2: vec![0.0; n],
            da: vec![0.0; n],
            kda: vec![0.0; n],
        }
    }

    pub(super) fn n(&self) -> usize {
        self.a.len()
    }

    /// `K` (n × n, both triangles, jitter on the diagonal).
    pub(super) fn kernel_matrix(&self) -> &DMatrix<f64> {
        &self.k
    }

    /// The mode `f̂` (length n).
    pub(super) fn mode(&self) -> &[f64] {
        &self.f
    }

    /// The jitter on the diagonal of `K`.
    pub(super) fn jitter_used(&self) -> f64 {
        self.jitter
    }

    /// Start the next mode search from `other`'s mode (same number of points).
    pub(super) fn warm_start_from(&mut self, other: &Laplace) {
        self.a.copy_from_slice(&other.a);
        self.warm = true;
    }

    /// Fill `K` from the kernel on the row-major n × d inputs `x` and find the mode, with the
    /// jitter ladder.
    pub(super) fn compute<L: PointLikelihood>(
        &mut self,
        kernel: &Kernel,
        lik: &L,
        bias: f64,
        x: &[f64],
    ) -> Result<()> {
        let n = self.n();
        let d = kernel.dim();
        {
            let s = self.k.as_mut_slice();
            for j in 0..n {
                let xj = &x[j * d..(j + 1) * d];
                for i in j + 1..n {
                    let v = kernel.eval(&x[i * d..(i + 1) * d], xj);
                    s[j * n + i] = v;
                    s[i * n + j] = v;
                }
            }
        }
        self.mode_with_ladder(kernel.signal_variance(), lik, bias)
    }

    /// Find the mode for the off-diagonal `K` already in place and diagonal `sf2 + jitter`,
    /// escalating the jitter while `B` cannot be factorized.
    fn mode_with_ladder<L: PointLikelihood>(&mut self, sf2: f64, lik: &L, bias: f64) -> Result<()> {
        let n = self.n();
        let max = JITTER_MAX * sf2;
        let mut jitter = 0.0;
        loop {
            for i in 0..n {
                self.k[(i, i)] = sf2 + jitter;
            }
            self.jitter = jitter;
            match self.newton(lik, bias) {
                Err(Error::NotPositiveDefinite { .. }) => {
                    self.warm = false;
                    if jitter >= max {
                        return Err(Error::NotPositiveDefinite { max_jitter: max });
                    }
                    jitter = if jitter == 0.0 {
                        JITTER_START * sf2
                    } else {
                        (jitter * 10.0).min(max)
                    };
                }
                other => return other,
            }
        }
    }

    /// `Σ_i lp_i(f_i)` (without the constant) at `f`.
    fn loglik<L: PointLikelihood>(lik: &L, f: &[f64]) -> f64 {
        f.iter()
            .enumerate()
            .map(|(i, &fi)| lik.derivs(i, fi).lp)
            .sum()
    }

    /// Derivatives at `self.f` into `d1`, `w`, `sw`, `d3`; returns `Σ lp_i`.
    fn derivs_at_mode<L: PointLikelihood>(&mut self, lik: &L) -> f64 {
        let mut lp = 0.0;
        for i in 0..self.n() {
            let r = lik.derivs(i, self.f[i]);
            lp += r.lp;
            self.d1[i] = r.d1;
            self.w[i] = r.w;
            self.sw[i] = r.w.sqrt();
            self.d3[i] = r.d3;
        }
        lp
    }

    /// Factor `B = I + W^½ K W^½` into `l`; `Err(NotPositiveDefinite)` if a pivot fails.
    fn factor_b(&mut self) -> Result<()> {
        let n = self.n();
        let ks = self.k.as_slice();
        let ls = self.l.as_mut_slice();
        for j in 0..n {
            let swj = self.sw[j];
            for i in j..n {
                ls[j * n + i] = self.sw[i] * ks[j * n + i] * swj;
            }
            ls[j * n + j] += 1.0;
        }
        let mean_diag = (0..n).map(|i| ls[i * n + i]).sum::<f64>() / n as f64;
        if !mean_diag.is_finite() {
            return Err(Error::NonFinite {
                what: format!("diagonal of B = I + W^1/2 K W^1/2 (mean {mean_diag})"),
            });
        }
        if linalg::cholesky_in_place(&mut self.l, PIVOT_RTOL * mean_diag) {
            Ok(())
        } else {
            Err(Error::NotPositiveDefinite {
                max_jitter: self.jitter,
            })
        }
    }

    /// Damped Newton iteration for the mode (GPML Alg. 3.1 with a mean `bias`), then the
    /// derivatives and the factor of `B` at the mode.
    fn newton<L: PointLikelihood>(&mut self, lik: &L, bias: f64) -> Result<()> {
        let n = self.n();
        let lnc = lik.constant();
        // Start: the previous mode's `a` if it beats a = 0 under the new K (GPML's rule).
        self.f.iter_mut().for_each(|v| *v = bias);
        let psi0 = Self::loglik(lik, &self.f);
        let mut psi = psi0;
        if self.warm {
            // t1 ← f = b + K a under the new K.
            symv(&self.k, &self.a, &mut self.t1);
            self.t1.iter_mut().for_each(|v| *v += bias);
            let quad: f64 = self
                .a
                .iter()
                .zip(&self.t1)
                .map(|(a, f)| a * (f - bias))
                .sum();
            let psi_w = Self::loglik(lik, &self.t1) - 0.5 * quad;
            if psi_w > psi0 {
                self.f.copy_from_slice(&self.t1);
                psi = psi_w;
            } else {
                self.a.iter_mut().for_each(|v| *v = 0.0);
            }
        } else {
            self.a.iter_mut().for_each(|v| *v = 0.0);
        }
        if !psi.is_finite() {
            return Err(Error::NonFinite {
                what: format!("log likelihood at the start of the mode search (bias {bias})"),
            });
        }
        self.warm = false;
        let mut iters = 0;
        while iters < MAX_NEWTON {
            iters += 1;
            self.derivs_at_mode(lik);
            self.factor_b()?;
            // a_new = bb − W^½ B⁻¹ W^½ K bb,  bb = W (f − b) + ∇ log p.
            for i in 0..n {
                self.t2[i] = self.w[i] * (self.f[i] - bias) + self.d1[i];
            }
            symv(&self.k, &self.t2, &mut self.t1);
            for (t, s) in self.t1.iter_mut().zip(&self.sw) {
                *t *= s;
            }
            linalg::solve_lower_vec(&self.l, &mut self.t1);
            linalg::solve_lower_t_vec(&self.l, &mut self.t1);
            for i in 0..n {
                self.da[i] = self.t2[i] - self.sw[i] * self.t1[i] - self.a[i];
            }
            symv(&self.k, &self.da, &mut self.kda);
            let full = self.kda.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if full <= NEWTON_XTOL {
                // Converged: take the step without a line search, whose comparison of Ψ values
                // would be decided by rounding (the gain is of order 1e-18).
                for i in 0..n {
                    self.a[i] += self.da[i];
                    self.f[i] += self.kda[i];
                }
                break;
            }
            // Step halving: accept the first step that does not lower Ψ beyond its rounding
            // (near the mode the gain of a full step, ~1e-15, is below the rounding of Ψ, and
            // a strict comparison would reject the step that finishes the search).
            let slack = PSI_SLACK * psi.abs().max(1.0);
            let mut step = 1.0;
            let mut accepted = None;
            for _ in 0..MAX_HALVINGS {
                for i in 0..n {
                    self.t1[i] = self.a[i] + step * self.da[i];
                    self.t2[i] = self.f[i] + step * self.kda[i];
                }
                let quad: f64 = self
                    .t1
                    .iter()
                    .zip(&self.t2)
                    .map(|(a, f)| a * (f - bias))
                    .sum();
                let psi_t = Self::loglik(lik, &self.t2) - 0.5 * quad;
                if psi_t >= psi - slack {
                    accepted = Some(psi_t);
                    break;
                }
                step *= 0.5;
            }
            let Some(psi_t) = accepted else {
                break; // no step improves Ψ: the mode is reached to rounding
            };
            self.a.copy_from_slice(&self.t1);
            self.f.copy_from_slice(&self.t2);
            psi = psi_t;
            if step * full <= NEWTON_XTOL {
                break; // a step shortened to nothing: limited by rounding
            }
        }
        self.iters = iters;
        let lp = self.derivs_at_mode(lik);
        self.factor_b()?;
        let quad: f64 = self
            .a
            .iter()
            .zip(&self.f)
            .map(|(a, f)| a * (f - bias))
            .sum();
        self.psi = lp - 0.5 * quad + lnc;
        if !self.psi.is_finite() {
            return Err(Error::NonFinite {
                what: "log likelihood at the Laplace mode".into(),
            });
        }
        self.warm = true;
        Ok(())
    }

    /// The approximate log marginal likelihood `Ψ(f̂) − Σ log L_ii`.
    pub(super) fn lml(&self) -> f64 {
        let half_logdet: f64 = (0..self.n()).map(|i| self.l[(i, i)].ln()).sum();
        self.psi - half_logdet
    }

    /// Latent mean `μ = b + k_*ᵀ a` and variance `V = s_f² − ‖L⁻¹ W^½ k_*‖²` (clipped into
    /// `[0, s_f²]`) at `x` (length d), for training inputs `x_train` (row-major n × d).
    /// Allocation-free once `ws` has the size. Panics if `x.len() != d`.
    pub(super) fn latent(
        &self,
        kernel: &Kernel,
        x_train: &[f64],
        bias: f64,
        x: &[f64],
        ws: &mut ClassifierWorkspace,
    ) -> (f64, f64) {
        let (n, d) = (self.n(), kernel.dim());
        assert_eq!(x.len(), d, "query point has the wrong dimension");
        ws.ensure(n, d);
        let mut mu = bias;
        for j in 0..n {
            let kv = kernel.eval(x, &x_train[j * d..(j + 1) * d]);
            mu += kv * self.a[j];
            ws.k[j] = kv * self.sw[j];
        }
        linalg::solve_lower_vec(&self.l, &mut ws.k);
        let sf2 = kernel.signal_variance();
        (mu, (sf2 - linalg::dot(&ws.k, &ws.k)).clamp(0.0, sf2))
    }

    /// [`Laplace::latent`] with `∂μ/∂x` into `dmu` and `∂V/∂x` into `dvar` (length d each):
    /// `∂μ/∂x = Σ_j a_j ∂k(x, x_j)/∂x`, `∂V/∂x = −2 Σ_j β_j ∂k(x, x_j)/∂x` with
    /// `β = W^½ B⁻¹ W^½ k_*` (0 where `V` is clipped at 0). Panics on wrong lengths.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn latent_with_grad(
        &self,
        kernel: &Kernel,
        x_train: &[f64],
        bias: f64,
        x: &[f64],
        ws: &mut ClassifierWorkspace,
        dmu: &mut [f64],
        dvar: &mut [f64],
    ) -> (f64, f64) {
        let (n, d) = (self.n(), kernel.dim());
        assert_eq!(x.len(), d, "query point has the wrong dimension");
        assert!(
            dmu.len() == d && dvar.len() == d,
            "gradient buffers have the wrong length"
        );
        ws.ensure(n, d);
        let mut mu = bias;
        dmu.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..n {
            let g = &mut ws.dk[j * d..(j + 1) * d];
            let kv = kernel.eval_grad_a(x, &x_train[j * d..(j + 1) * d], g);
            let aj = self.a[j];
            mu += kv * aj;
            for (o, gp) in dmu.iter_mut().zip(g.iter()) {
                *o += aj * gp;
            }
            ws.k[j] = kv * self.sw[j];
        }
        linalg::solve_lower_vec(&self.l, &mut ws.k);
        let sf2 = kernel.signal_variance();
        let raw = sf2 - linalg::dot(&ws.k, &ws.k);
        dvar.iter_mut().for_each(|v| *v = 0.0);
        if raw > 0.0 {
            linalg::solve_lower_t_vec_fast(&self.l, &mut ws.k);
            for j in 0..n {
                let beta = self.sw[j] * ws.k[j];
                if beta != 0.0 {
                    let g = &ws.dk[j * d..(j + 1) * d];
                    for (o, gp) in dvar.iter_mut().zip(g) {
                        *o -= 2.0 * beta * gp;
                    }
                }
            }
        }
        (mu, raw.clamp(0.0, sf2))
    }
}

/// Buffers of the LML gradient (GPML Alg. 5.1).
#[derive(Debug, Clone)]
pub(super) struct GradScratch {
    linv: DMatrix<f64>,
    /// `Z = W^½ B⁻¹ W^½ = (K + W⁻¹)⁻¹`.
    z: DMatrix<f64>,
    /// `C = L⁻¹ W^½ K`.
    c: DMatrix<f64>,
    dk: Vec<f64>,
    s2: Vec<f64>,
    ks2: Vec<f64>,
    /// `r = s₂ − Z K s₂`: `s₂ᵀ (I + K W)⁻¹ v = rᵀ v` for any `v` (the implicit term).
    pub(super) r: Vec<f64>,
    /// `diag((K⁻¹ + W)⁻¹)`: the Laplace posterior variances at the training points.
    pub(super) post_var: Vec<f64>,
}

impl GradScratch {
    pub(super) fn new(n: usize, d: usize) -> Self {
        GradScratch {
            linv: DMatrix::zeros(n, n),
            z: DMatrix::zeros(n, n),
            c: DMatrix::zeros(n, n),
            dk: vec![0.0; d + 1],
            s2: vec![0.0; n],
            ks2: vec![0.0; n],
            r: vec![0.0; n],
            post_var: vec![0.0; n],
        }
    }

    /// Gradient of the approximate LML in θ = `[log l, log s_f², b]`, written to `grad`
    /// (length d + 2), for the mode in `lap` on the row-major n × d inputs `x`. Leaves `r` and
    /// `post_var` for the gradient in a likelihood's own parameters.
    pub(super) fn lml_gradient(
        &mut self,
        lap: &Laplace,
        kernel: &Kernel,
        x: &[f64],
        grad: &mut [f64],
    ) {
        let n = lap.n();
        let d = kernel.dim();
        linalg::inverse_from_cholesky(&lap.l, &mut self.linv, &mut self.z);
        {
            let zs = self.z.as_mut_slice();
            for j in 0..n {
                for i in 0..n {
                    zs[j * n + i] *= lap.sw[i] * lap.sw[j];
                }
            }
        }
        // C = L⁻¹ W^½ K; the posterior variances at the training points are
        // diag((K⁻¹ + W)⁻¹) = diag(K) − ‖C_{:,i}‖².
        {
            let cs = self.c.as_mut_slice();
            let ks = lap.k.as_slice();
            for j in 0..n {
                for i in 0..n {
                    cs[j * n + i] = lap.sw[i] * ks[j * n + i];
                }
            }
        }
        linalg::solve_lower_in_place(lap.l.as_view(), self.c.as_view_mut());
        let cs = self.c.as_slice();
        for i in 0..n {
            let col = &cs[i * n..(i + 1) * n];
            let post_var = lap.k[(i, i)] - linalg::dot(col, col);
            self.post_var[i] = post_var;
            // s₂ = ∂ log q / ∂f̂ = −½ diag((K⁻¹ + W)⁻¹) ∂W/∂f̂ = ½ diag(…) ∂³ log p (the
            // sign GPML's code and scikit-learn use; W is minus the second derivative).
            self.s2[i] = 0.5 * post_var * lap.d3[i];
        }
        // The implicit part s₂ᵀ (I + K W)⁻¹ v = rᵀ v with r = s₂ − Z K s₂.
        symv(&lap.k, &self.s2, &mut self.ks2);
        symv(&self.z, &self.ks2, &mut self.r);
        for (r, s) in self.r.iter_mut().zip(&self.s2) {
            *r = s - *r;
        }
        grad.iter_mut().for_each(|g| *g = 0.0);
        let zs = self.z.as_slice();
        let (a, d1, r) = (&lap.a, &lap.d1, &self.r);
        for j in 0..n {
            let xj = &x[j * d..(j + 1) * d];
            let zcol = &zs[j * n..(j + 1) * n];
            // Diagonal: ∂K_jj/∂θ is s_f² for log s_f² and 0 for the length-scales.
            let wjj = 0.5 * (a[j] * a[j] - zcol[j]) + r[j] * d1[j];
            grad[d] += wjj * kernel.signal_variance();
            for i in j + 1..n {
                // Off-diagonal pairs, both orders: ½ (aaᵀ − Z) and r d1ᵀ terms, twice.
                let w = a[i] * a[j] - zcol[i] + r[i] * d1[j] + r[j] * d1[i];
                kernel.eval_grad_log_params(&x[i * d..(i + 1) * d], xj, &mut self.dk);
                for (g, dk) in grad[..=d].iter_mut().zip(&self.dk) {
                    *g += w * dk;
                }
            }
        }
        // ∂/∂b: explicit Σ a_i, implicit rᵀ 1 (∂f̂/∂b = (I + K W)⁻¹ 1).
        grad[d + 1] = a.iter().sum::<f64>() + r.iter().sum::<f64>();
    }
}

/// Validate the training data and return n.
fn check_data(x: &[f64], d: usize, falls: &[u32], runs: &[u32]) -> Result<usize> {
    if x.is_empty() {
        return Err(Error::invalid("x", "no points given (empty array)"));
    }
    if !x.len().is_multiple_of(d) {
        return Err(Error::invalid(
            "x",
            format!(
                "has {} values, not a multiple of the dimension d = {d}",
                x.len()
            ),
        ));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "x",
            format!(
                "value at row {}, column {} is {} (must be finite)",
                i / d,
                i % d,
                x[i]
            ),
        ));
    }
    let n = x.len() / d;
    if runs.len() != n {
        return Err(Error::invalid(
            "runs",
            format!("has {} values but x has {n} rows", runs.len()),
        ));
    }
    if falls.len() != n {
        return Err(Error::invalid(
            "falls",
            format!("has {} values but x has {n} rows", falls.len()),
        ));
    }
    if let Some(i) = runs.iter().position(|&m| m == 0) {
        return Err(Error::invalid(
            "runs",
            format!("runs[{i}] = 0: every point needs at least one run"),
        ));
    }
    if let Some(i) = falls.iter().zip(runs).position(|(k, m)| k > m) {
        return Err(Error::invalid(
            "falls",
            format!(
                "falls[{i}] = {} exceeds runs[{i}] = {} (at most one fall per run)",
                falls[i], runs[i]
            ),
        ));
    }
    Ok(n)
}

/// A Laplace-approximated GP classifier of binomial counts on `n ≥ 1` points (module docs).
///
/// Built by [`GpClassifier::new`] (given hyperparameters) or [`GpClassifier::fit`] (MAP).
#[derive(Debug, Clone)]
pub struct GpClassifier {
    kernel: Kernel,
    link: Link,
    bias: f64,
    d: usize,
    /// Training inputs, row-major n × d.
    x: Vec<f64>,
    falls: Vec<u32>,
    runs: Vec<u32>,
    lap: Laplace,
    lml: f64,
    prior: Option<ClassifierPrior>,
    bias_mode: BiasMode,
}

/// The fitting objective with its buffers (one per start).
struct Objective<'a> {
    kind: KernelKind,
    link: Link,
    data: Data<'a>,
    prior: Option<&'a ClassifierPrior>,
    bias_mode: BiasMode,
    /// `g⁻¹(p̂)` for [`BiasMode::BaseRate`].
    q: f64,
    lap: Laplace,
    scratch: GradScratch,
}

impl<'a> Objective<'a> {
    fn new(clf: &'a GpClassifier, prior: Option<&'a ClassifierPrior>, bias_mode: BiasMode) -> Self {
        let n = clf.n();
        let mut lap = Laplace::new(n);
        // Warm start from the classifier's own mode (same data).
        lap.a.copy_from_slice(&clf.lap.a);
        lap.warm = true;
        Objective {
            kind: clf.kernel.kind(),
            link: clf.link,
            data: clf.data(),
            prior,
            bias_mode,
            q: match bias_mode {
                BiasMode::Rate(p) => clf.link.inverse_response(p),
                _ => clf.link.inverse_response(clf.base_rate()),
            },
            lap,
            scratch: GradScratch::new(n, clf.d),
        }
    }

    /// The bias at θ and `∂b/∂log s_f²`.
    fn bias(&self, theta: &[f64]) -> (f64, f64) {
        let d = self.data.d;
        match self.bias_mode {
            BiasMode::Learned => (theta[d + 1], 0.0),
            BiasMode::Fixed(b) => (b, 0.0),
            BiasMode::BaseRate | BiasMode::Rate(_) => {
                let c2 = self.link.c2();
                let sf2 = theta[d].exp();
                let s = (1.0 + c2 * sf2).sqrt();
                (self.q * s, self.q * c2 * sf2 / (2.0 * s))
            }
        }
    }

    /// `log q(k | X, θ) + log p(θ)`, gradient into `grad` (length d + 2).
    fn eval(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        let d = self.data.d;
        if let Some(i) = theta.iter().position(|t| !t.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("hyperparameter {i} ({})", theta[i]),
            });
        }
        let kernel = Kernel::from_log_params(self.kind, &theta[..=d])?;
        let (bias, dbias) = self.bias(theta);
        let lik = Binomial {
            link: self.link,
            falls: self.data.falls,
            runs: self.data.runs,
        };
        self.lap.compute(&kernel, &lik, bias, self.data.x)?;
        let lml = self.lap.lml();
        self.scratch
            .lml_gradient(&self.lap, &kernel, self.data.x, grad);
        match self.bias_mode {
            BiasMode::Learned => {}
            BiasMode::Fixed(_) => grad[d + 1] = 0.0,
            BiasMode::BaseRate | BiasMode::Rate(_) => {
                grad[d] += grad[d + 1] * dbias;
                grad[d + 1] = 0.0;
            }
        }
        let lp = match self.prior {
            Some(p) => p.log_density(theta, self.bias_mode == BiasMode::Learned, grad),
            None => 0.0,
        };
        let value = lml + lp;
        if !value.is_finite() || grad.iter().any(|g| !g.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("classifier log posterior at theta = {theta:?}"),
            });
        }
        Ok(value)
    }
}

impl GpClassifier {
    /// Condition a classifier with the given hyperparameters on counts.
    ///
    /// * `kind` — the kernel profile ([`KernelKind::SeArd`] is the documented default).
    /// * `link` — the response function.
    /// * `hyp` — hyperparameters; `d = hyp.lengthscales.len()` is the input dimension.
    /// * `x` — training inputs, row-major n × d (`n ≥ 1`), finite.
    /// * `falls`, `runs` — length n each: `falls[i]` events out of `runs[i] ≥ 1` trials,
    ///   `falls[i] ≤ runs[i]`.
    ///
    /// Errors: [`Error::InvalidArgument`] naming `"x"`, `"falls"`, `"runs"` or the
    /// hyperparameter (with the index and the value); [`Error::NotPositiveDefinite`] if `B`
    /// cannot be factorized even with the largest jitter.
    pub fn new(
        kind: KernelKind,
        link: Link,
        hyp: &ClassifierHyperparameters,
        x: &[f64],
        falls: &[u32],
        runs: &[u32],
    ) -> Result<Self> {
        hyp.validate()?;
        let d = hyp.dim();
        let n = check_data(x, d, falls, runs)?;
        let kernel = Kernel::new(kind, hyp.lengthscales.clone(), hyp.signal_variance)?;
        let mut clf = GpClassifier {
            kernel,
            link,
            bias: hyp.bias,
            d,
            x: x.to_vec(),
            falls: falls.to_vec(),
            runs: runs.to_vec(),
            lap: Laplace::new(n),
            lml: f64::NAN,
            prior: None,
            bias_mode: BiasMode::Fixed(hyp.bias),
        };
        clf.recompute()?;
        Ok(clf)
    }

    /// [`GpClassifier::new`] with `initial`, then
    /// [`GpClassifier::optimize_hyperparameters`] with `opts` (`initial` is the first start,
    /// clamped into the bounds; its bias is replaced as `opts.bias` says).
    pub fn fit(
        kind: KernelKind,
        link: Link,
        initial: &ClassifierHyperparameters,
        x: &[f64],
        falls: &[u32],
        runs: &[u32],
        opts: &ClassifierFitOptions,
    ) -> Result<(Self, ClassifierFitReport)> {
        let mut clf = GpClassifier::new(kind, link, initial, x, falls, runs)?;
        let report = clf.optimize_hyperparameters(opts)?;
        Ok((clf, report))
    }

    fn data(&self) -> Data<'_> {
        Data {
            x: &self.x,
            d: self.d,
            falls: &self.falls,
            runs: &self.runs,
        }
    }

    fn recompute(&mut self) -> Result<()> {
        let lik = Binomial {
            link: self.link,
            falls: &self.falls,
            runs: &self.runs,
        };
        self.lap.compute(&self.kernel, &lik, self.bias, &self.x)?;
        self.lml = self.lap.lml();
        Ok(())
    }

    /// Number of training points n.
    pub fn n(&self) -> usize {
        self.falls.len()
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// The link function.
    pub fn link(&self) -> Link {
        self.link
    }

    /// The kernel (length-scales and latent signal variance).
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// The bias `b` in use (latent units).
    pub fn bias(&self) -> f64 {
        self.bias
    }

    /// How the bias was set by the last fit ([`BiasMode::Fixed`] with the given value for a
    /// classifier built by [`GpClassifier::new`]).
    pub fn bias_mode(&self) -> BiasMode {
        self.bias_mode
    }

    /// Current hyperparameters.
    pub fn hyperparameters(&self) -> ClassifierHyperparameters {
        ClassifierHyperparameters {
            lengthscales: self.kernel.lengthscales().to_vec(),
            signal_variance: self.kernel.signal_variance(),
            bias: self.bias,
        }
    }

    /// Current θ = `[log l_1, …, log l_d, log s_f², b]` (length d + 2).
    pub fn theta(&self) -> Vec<f64> {
        self.hyperparameters().to_theta()
    }

    /// Training inputs, row-major n × d.
    pub fn x_train(&self) -> &[f64] {
        &self.x
    }

    /// Events per training point (length n).
    pub fn falls(&self) -> &[u32] {
        &self.falls
    }

    /// Trials per training point (length n).
    pub fn runs(&self) -> &[u32] {
        &self.runs
    }

    /// The smoothed empirical base rate `p̂ = (Σ k_i + ½) / (Σ m_i + 1)`.
    pub fn base_rate(&self) -> f64 {
        let k: f64 = self.falls.iter().map(|&v| v as f64).sum();
        let m: f64 = self.runs.iter().map(|&v| v as f64).sum();
        (k + 0.5) / (m + 1.0)
    }

    /// The latent mode `f̂` at the training points (length n, latent units).
    pub fn latent_mode(&self) -> &[f64] {
        &self.lap.f
    }

    /// Newton iterations of the last mode search.
    pub fn newton_iterations(&self) -> usize {
        self.lap.iters
    }

    /// Jitter added to the diagonal of `K` (latent units squared); 0 unless `B` could not be
    /// factorized without it.
    pub fn jitter(&self) -> f64 {
        self.lap.jitter
    }

    /// Approximate log marginal likelihood `log q(k | X, θ)` (nats) at the current θ.
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }

    /// The prior remembered from the last fit (`None` for a classifier built by `new`).
    pub fn prior(&self) -> Option<&ClassifierPrior> {
        self.prior.as_ref()
    }

    /// `log p(θ)` under [`GpClassifier::prior`] (0 without a prior; the bias term only when
    /// the bias was learned).
    pub fn log_prior(&self) -> f64 {
        match &self.prior {
            Some(p) => {
                let theta = self.theta();
                let mut g = vec![0.0; theta.len()];
                p.log_density(&theta, self.bias_mode == BiasMode::Learned, &mut g)
            }
            None => 0.0,
        }
    }

    /// `log q(k | X, θ) + log p(θ)`, the quantity MAP fitting maximizes.
    pub fn log_posterior(&self) -> f64 {
        self.lml + self.log_prior()
    }

    /// Replace the hyperparameters (same dimension) and redo the Laplace approximation
    /// (O(n³) per Newton step). The bias mode becomes [`BiasMode::Fixed`] at `hyp.bias`.
    pub fn set_hyperparameters(&mut self, hyp: &ClassifierHyperparameters) -> Result<()> {
        hyp.validate()?;
        if hyp.dim() != self.d {
            return Err(Error::invalid(
                "lengthscales",
                format!("has {} values, expected d = {}", hyp.dim(), self.d),
            ));
        }
        let old = (self.kernel.clone(), self.bias, self.lap.clone(), self.lml);
        self.kernel = Kernel::new(
            self.kernel.kind(),
            hyp.lengthscales.clone(),
            hyp.signal_variance,
        )?;
        self.bias = hyp.bias;
        self.bias_mode = BiasMode::Fixed(hyp.bias);
        if let Err(e) = self.recompute() {
            (self.kernel, self.bias, self.lap, self.lml) = old;
            return Err(e);
        }
        Ok(())
    }

    /// The fitting objective at an arbitrary θ (length d + 2) on this classifier's data,
    /// without changing the classifier: `log q(k | X, θ) + log p(θ)` for `prior` (`None`: the
    /// approximate LML) with the bias set as `bias` says, and its gradient in θ written to
    /// `grad` (length d + 2; the bias entry is 0 unless the bias is learned, and with
    /// [`BiasMode::BaseRate`] the `log s_f²` entry includes the bias's dependence on it).
    /// O(n³) per Newton step.
    pub fn log_posterior_at(
        &self,
        theta: &[f64],
        prior: Option<&ClassifierPrior>,
        bias: BiasMode,
        grad: &mut [f64],
    ) -> Result<f64> {
        let want = self.d + 2;
        if theta.len() != want || grad.len() != want {
            return Err(Error::invalid(
                "theta",
                format!(
                    "theta and grad must have length d + 2 = {want}, got {} and {}",
                    theta.len(),
                    grad.len()
                ),
            ));
        }
        let mut obj = Objective::new(self, prior, bias);
        obj.lap.warm = false;
        obj.eval(theta, grad)
    }

    /// `log q(k | X, θ)` at θ (length d + 2, bias learned semantics: taken from `theta[d+1]`)
    /// and its gradient; shorthand for [`GpClassifier::log_posterior_at`] with no prior.
    pub fn log_marginal_likelihood_at(&self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        self.log_posterior_at(theta, None, BiasMode::Learned, grad)
    }

    /// Fit the hyperparameters by MAP (maximum approximate likelihood with `opts.prior =
    /// None`) from `opts.restarts` starts (module docs), then redo the Laplace approximation
    /// with the winner. Remembers the prior and the bias mode.
    ///
    /// Errors: invalid options ([`Error::InvalidArgument`] naming `"restarts"`, `"bounds"`,
    /// `"prior"` or `"bias"`), or the error of the first start if every start failed.
    pub fn optimize_hyperparameters(
        &mut self,
        opts: &ClassifierFitOptions,
    ) -> Result<ClassifierFitReport> {
        if opts.restarts == 0 {
            return Err(Error::invalid("restarts", "need at least 1 start, got 0"));
        }
        opts.bounds.validate()?;
        if let Some(p) = &opts.prior {
            p.validate()?;
        }
        opts.lbfgs.validate()?;
        if let BiasMode::Fixed(b) = opts.bias
            && !b.is_finite()
        {
            return Err(Error::invalid(
                "bias",
                format!("a fixed bias must be finite, got {b}"),
            ));
        }
        if let BiasMode::Rate(p) = opts.bias
            && !(p > 0.0 && p < 1.0)
        {
            return Err(Error::invalid(
                "bias",
                format!("a prior rate must satisfy 0 < p < 1, got {p}"),
            ));
        }
        let d = self.d;
        let lg = |(a, b): (f64, f64)| (a.ln(), b.ln());
        let mut bounds = vec![lg(opts.bounds.lengthscale); d];
        bounds.push(lg(opts.bounds.signal_variance));
        bounds.push(match opts.bias {
            BiasMode::Learned => opts.bounds.bias,
            BiasMode::Fixed(b) => (b, b),
            // The entry is unused (the bias follows s_f²); pin it.
            BiasMode::BaseRate | BiasMode::Rate(_) => (0.0, 0.0),
        });
        let q = match opts.bias {
            BiasMode::Rate(p) => self.link.inverse_response(p),
            _ => self.link.inverse_response(self.base_rate()),
        };
        let c2 = self.link.c2();
        let matched_bias = |log_sf2: f64| q * (1.0 + c2 * log_sf2.exp()).sqrt();
        let warm: Vec<f64> = self
            .theta()
            .iter()
            .zip(&bounds)
            .map(|(t, (lo, hi))| t.clamp(*lo, *hi))
            .collect();
        let starts: Vec<Vec<f64>> = (0..opts.restarts)
            .map(|r| {
                if r == 0 {
                    return warm.clone();
                }
                let mut rng = Rng::from_stream(opts.seed, r as u64);
                let mut t: Vec<f64> = (0..=d)
                    .map(|j| {
                        let (lo, hi) = bounds[j];
                        match &opts.prior {
                            Some(p) => {
                                let lp = if j < d {
                                    p.lengthscale
                                } else {
                                    p.signal_variance
                                };
                                (lp.mean + lp.std * rng.normal()).clamp(lo, hi)
                            }
                            None => rng.uniform_in(lo, hi),
                        }
                    })
                    .collect();
                let (lo, hi) = bounds[d + 1];
                t.push(matched_bias(t[d]).clamp(lo, hi));
                t
            })
            .collect();
        let clf: &GpClassifier = self;
        let run = |start: &Vec<f64>| -> ClassifierRestart {
            let mut obj = Objective::new(clf, opts.prior.as_ref(), opts.bias);
            let mut nfev = 0usize;
            let res = minimize(
                |t: &[f64], g: &mut [f64]| {
                    nfev += 1;
                    // A θ where B cannot be factorized or the value overflows is reported as
                    // +inf, so L-BFGS-B shortens the step instead of giving up the start.
                    match obj.eval(t, g) {
                        Ok(v) => {
                            g.iter_mut().for_each(|x| *x = -*x);
                            Ok(-v)
                        }
                        Err(Error::NotPositiveDefinite { .. } | Error::NonFinite { .. }) => {
                            Ok(f64::INFINITY)
                        }
                        Err(e) => Err(e),
                    }
                },
                start,
                Some(&bounds),
                &opts.lbfgs,
            );
            match res {
                Ok(r) => {
                    let mut theta = r.x;
                    if opts.bias.matched() {
                        theta[d + 1] = matched_bias(theta[d]);
                    }
                    ClassifierRestart {
                        start: start.clone(),
                        log_posterior: -r.f,
                        theta,
                        nfev,
                        termination: Some(r.termination),
                        error: None,
                    }
                }
                Err(e) => ClassifierRestart {
                    start: start.clone(),
                    theta: start.clone(),
                    log_posterior: f64::NEG_INFINITY,
                    nfev,
                    termination: None,
                    error: Some(e),
                },
            }
        };
        let outcomes: Vec<ClassifierRestart> = if opts.parallel && starts.len() > 1 {
            starts.par_iter().map(run).collect()
        } else {
            starts.iter().map(run).collect()
        };
        let mut best: Option<usize> = None;
        for (i, o) in outcomes.iter().enumerate() {
            if o.error.is_none()
                && o.log_posterior.is_finite()
                && best.is_none_or(|b| o.log_posterior > outcomes[b].log_posterior)
            {
                best = Some(i);
            }
        }
        let Some(best) = best else {
            return Err(outcomes
                .into_iter()
                .find_map(|o| o.error)
                .unwrap_or_else(|| Error::NonFinite {
                    what: "classifier log posterior of every start".into(),
                }));
        };
        let hyp = ClassifierHyperparameters::from_theta(&outcomes[best].theta)?;
        self.set_hyperparameters(&hyp)?;
        self.prior = opts.prior;
        self.bias_mode = opts.bias;
        let nfev = outcomes.iter().map(|o| o.nfev).sum();
        Ok(ClassifierFitReport {
            best,
            restarts: outcomes,
            log_posterior: self.log_posterior(),
            log_marginal_likelihood: self.lml,
            nfev,
        })
    }

    /// A workspace sized for this classifier.
    pub fn workspace(&self) -> ClassifierWorkspace {
        let mut ws = ClassifierWorkspace::default();
        ws.ensure(self.n(), self.d);
        ws
    }

    /// `P(event | x)` from the latent mean and variance.
    #[inline]
    fn finish(&self, mu: f64, var: f64) -> ClassifierPrediction {
        let z = mu / (1.0 + self.link.c2() * var).sqrt();
        ClassifierPrediction {
            latent_mean: mu,
            latent_var: var,
            z,
            prob: self.link.response(z),
        }
    }

    /// Latent mean and variance and `P(event | x)` at one point `x` (length d).
    /// Allocation-free given a workspace from [`GpClassifier::workspace`]; O(n² + n d).
    /// Panics if `x.len() != d` (a programming error; validate untrusted input first, or use
    /// [`GpClassifier::predict`]).
    pub fn predict_one(&self, x: &[f64], ws: &mut ClassifierWorkspace) -> ClassifierPrediction {
        let (mu, var) = self.lap.latent(&self.kernel, &self.x, self.bias, x, ws);
        self.finish(mu, var)
    }

    /// `P(event | x)` at one point (see [`GpClassifier::predict_one`]).
    pub fn prob(&self, x: &[f64], ws: &mut ClassifierWorkspace) -> f64 {
        self.predict_one(x, ws).prob
    }

    /// [`GpClassifier::predict_one`] with the input gradients of `P(event | x)` (into `dprob`)
    /// and of `z` (into `dz`), each of length d: `dprob = g'(z) dz`, and `dz` alone serves
    /// `log P(no event) = log g(−z)` where `g'(z)` underflows. Allocation-free; O(n² + n d).
    ///
    /// `∂μ/∂x = Σ_j a_j ∂k(x, x_j)/∂x`, `∂V/∂x = −2 Σ_j β_j ∂k(x, x_j)/∂x` with
    /// `β = W^½ B⁻¹ W^½ k_*` (0 where `V` is clipped at 0). Panics on wrong lengths.
    pub fn predict_with_grad(
        &self,
        x: &[f64],
        ws: &mut ClassifierWorkspace,
        dprob: &mut [f64],
        dz: &mut [f64],
    ) -> ClassifierPrediction {
        // dz holds ∂μ/∂x and dprob ∂V/∂x until the end.
        let (mu, var) =
            self.lap
                .latent_with_grad(&self.kernel, &self.x, self.bias, x, ws, dz, dprob);
        let pred = self.finish(mu, var);
        // z = μ s, s = (1 + c² V)^{-1/2}: dz = s dμ − ½ c² μ s³ dV; dP = g'(z) dz.
        let c2 = self.link.c2();
        let s = 1.0 / (1.0 + c2 * var).sqrt();
        let (a, b) = (s, -0.5 * c2 * mu * s * s * s);
        let phi = self.link.response_derivative(pred.z);
        for (zp, pp) in dz.iter_mut().zip(dprob.iter_mut()) {
            let g = a * *zp + b * *pp;
            *zp = g;
            *pp = phi * g;
        }
        pred
    }

    /// Predictions at `m` points (row-major m × d, finite), validated and allocating.
    pub fn predict(&self, xs: &[f64]) -> Result<Vec<ClassifierPrediction>> {
        if xs.is_empty() || !xs.len().is_multiple_of(self.d) {
            return Err(Error::invalid(
                "x",
                format!(
                    "has {} values, need a positive multiple of the dimension d = {}",
                    xs.len(),
                    self.d
                ),
            ));
        }
        if let Some(i) = xs.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "x",
                format!(
                    "value at row {}, column {} is {} (must be finite)",
                    i / self.d,
                    i % self.d,
                    xs[i]
                ),
            ));
        }
        let mut ws = self.workspace();
        Ok(xs
            .chunks_exact(self.d)
            .map(|p| self.predict_one(p, &mut ws))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-point derivatives of both links against central differences of `lp`.
    #[test]
    fn likelihood_derivatives_match_finite_differences() {
        for link in [Link::Logit, Link::Probit] {
            for &(k, m) in &[(0.0, 1.0), (1.0, 1.0), (2.0, 5.0), (5.0, 5.0), (0.0, 7.0)] {
                for &f in &[-6.0, -1.3, 0.0, 0.4, 2.5, 7.0] {
                    let h = 1e-4;
                    let at = |t: f64| link.derivatives(k, m, t);
                    let r = at(f);
                    let fd1 = (at(f + h).lp - at(f - h).lp) / (2.0 * h);
                    let fd2 = (at(f + h).d1 - at(f - h).d1) / (2.0 * h);
                    let fd3 = (at(f - h).w - at(f + h).w) / (2.0 * h);
                    let tol = |v: f64| 1e-6 * v.abs().max(1.0);
                    assert!((r.d1 - fd1).abs() < tol(fd1), "{link:?} d1 {k}/{m} f={f}");
                    assert!((r.w + fd2).abs() < tol(fd2), "{link:?} w {k}/{m} f={f}");
                    assert!((r.d3 - fd3).abs() < tol(fd3), "{link:?} d3 {k}/{m} f={f}");
                }
            }
        }
    }

    #[test]
    fn log_binomial_and_quantile() {
        assert_eq!(log_binomial(1, 0), 0.0);
        assert_eq!(log_binomial(1, 1), 0.0);
        assert!((log_binomial(5, 2) - 10f64.ln()).abs() < 1e-15);
        assert!((log_binomial(40, 20) - 137_846_528_820f64.ln()).abs() < 1e-12);
        for &p in &[1e-6, 0.02, 0.5, 0.83, 0.999] {
            assert!((norm_cdf(norm_quantile(p)) - p).abs() < 1e-14 * p.max(1e-3) * 1e3);
        }
    }

    /// A `K` that is indefinite beyond any jitter of the ladder ends in a typed error; a
    /// positive semi-definite one passes without jitter.
    #[test]
    fn indefinite_kernel_matrix_exhausts_the_jitter_ladder() {
        let (falls, runs) = ([3u32, 0], [3u32, 3]);
        let lik = Binomial {
            link: Link::Probit,
            falls: &falls,
            runs: &runs,
        };
        let mut lap = Laplace::new(2);
        // Off-diagonal 3 with unit diagonal: eigenvalues 4 and −2; B is indefinite for W > ½.
        lap.k[(0, 1)] = 3.0;
        lap.k[(1, 0)] = 3.0;
        match lap.mode_with_ladder(1.0, &lik, 0.0) {
            Err(Error::NotPositiveDefinite { max_jitter }) => assert_eq!(max_jitter, 1e-2),
            other => panic!("expected NotPositiveDefinite, got {other:?}"),
        }
        lap.k[(0, 1)] = 1.0;
        lap.k[(1, 0)] = 1.0;
        lap.mode_with_ladder(1.0, &lik, 0.0).unwrap();
        assert_eq!(lap.jitter, 0.0);
    }
}
