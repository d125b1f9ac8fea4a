//! A GP on the log time to fall, with censoring: the survival-margin alternative to the
//! binomial classifier of [`super::classifier`], which uses *when* each run fell, not only
//! whether it did.
//!
//! # Model
//! Each training point `x_i` (a gait) has runs of length `c` seconds (the episode duration);
//! run `j` either fell at time `t_ij ≤ c` or walked the whole episode (censored: `T_ij > c`).
//! The log time to fall of a run is `log T_ij = f(x_i) + ε_ij`, `ε_ij ~ N(0, s²)` (run-to-run
//! noise, log seconds), and `f(x) = b + g(x)`, `g ~ GP(0, k)` with an ARD kernel of
//! [`crate::kernel`] (SE-ARD by default) and a constant mean `b` (log seconds). A run that fell
//! contributes the density `N(log t_ij; f_i, s²)`, a censored run `P(log T > log c) =
//! Φ((f_i − log c) / s)`; both are log-concave in `f_i`, so the Laplace engine of
//! [`super::classifier`] (Newton for the mode, GPML Alg. 3.1; the approximate log marginal
//! likelihood and its gradient, Alg. 5.1) applies unchanged, plus the gradient in `log s`
//! (module docs of [`GpFallTime::log_posterior_at`]).
//!
//! # Prediction
//! A new run of length `h` seconds at `x` falls when its log time is below `log h`:
//! `P(fall within h | x) = Φ(z)`, `z = (log h − μ) / √(s² + V)` with the latent posterior
//! mean `μ` and variance `V` (exact given the Laplace posterior). `h = c` gives the training
//! question (does a 12-s run fall?); a longer `h` extrapolates along the fitted log-normal
//! (e.g. a 120-s check), which the data can only support as far as the model is right.
//!
//! # Limitation (measured)
//! A gait whose runs all walked only bounds its latent from below (`f > log c`); the censored
//! likelihood is nearly flat above the bound, so the Laplace Gaussian at the mode keeps almost
//! the prior variance there and spreads mass below `log c` that the likelihood excludes. Such
//! gaits keep a sizeable `P(fall)` (0.19 at a walking point of the example below, against
//! more than 0.99 on its falling side). On held-out Fox gaits
//! (`crates/fox-sim/examples/fall_model_check.rs`, 100 training and 400 held-out gaits x 3
//! runs, 3 seeds each) its per-run log-loss was worse than the binomial classifier's on 5 of
//! 6 data sets (mean 0.353 against 0.255 in the whole box, 0.382 against 0.351 near
//! `HAND_TUNED`), though its Brier score was close (0.063 against 0.065 in the box).
//! Expectation propagation would treat the one-sided censored factors better; it is not
//! implemented.
//!
//! # Hyperparameters, priors, defaults
//! θ = `[log l_1, …, log l_d, log s_f², b, log s]` (length d + 3). MAP fitting with L-BFGS-B
//! from several starts, as for the classifier. Defaults assume inputs in the unit cube:
//!
//! | parameter | prior                        | 95 % prior range  | bounds          |
//! |-----------|------------------------------|-------------------|-----------------|
//! | `l_p`     | `log l ~ N(log 0.5, 1²)`     | 0.07 … 3.6        | `[1e-2, 1e2]`   |
//! | `s_f²`    | `log s_f² ~ N(log 1, 1.5²)`  | 0.05 … 19         | `[1e-3, 1e3]`   |
//! | `b`       | `b ~ N(0, 3²)` (log s)       | 0.003 s … 360 s   | `[−20, 20]`     |
//! | `s`       | `log s ~ N(log 0.5, 1²)`     | 0.07 … 3.6        | `[1e-2, 1e1]`   |
//!
//! Why: a latent standard deviation of 1 log second is a factor e in the time to fall between
//! gaits, and the wide log-prior lets it range from nearly flat to a factor 80; the run-to-run
//! noise is centred at a factor 1.6 between runs of one gait; the mean is only weakly held.
//!
//! # Units and shapes
//! Inputs are row-major n × d (unit-cube defaults); `outcomes[i]` lists point `i`'s runs:
//! `Some(t)` fell `t` seconds (`0 < t ≤ duration`) after the start, `None` walked the whole
//! episode. Latent values are in log seconds.
//!
//! ```
//! use bo_core::gp::fall_time::{FallTimeFitOptions, FallTimeHyperparameters, GpFallTime};
//! use bo_core::kernel::KernelKind;
//!
//! // 20 gaits on [0, 1], 3 runs of 12 s: the left half walks; the right half falls, sooner
//! // the further right, with run-to-run spread.
//! let x: Vec<f64> = (0..20).map(|i| i as f64 / 19.0).collect();
//! let outcomes: Vec<Vec<Option<f64>>> = x
//!     .iter()
//!     .map(|&v| {
//!         [0.7, 1.0, 1.4]
//!             .iter()
//!             .map(|k| (v >= 0.5).then(|| (k * 12.0 * (1.0 - v) + 0.2).min(12.0)))
//!             .collect()
//!     })
//!     .collect();
//! let init = FallTimeHyperparameters::isotropic(1, 0.3, 1.0, 1.0, 0.5);
//! let (m, _) = GpFallTime::fit(
//!     KernelKind::SeArd, &init, &x, &outcomes, 12.0, &FallTimeFitOptions::default(),
//! )?;
//! let mut ws = m.workspace();
//! assert!(m.prob_within(&[0.9], 12.0, &mut ws) > 0.99);
//! assert!(m.prob_within(&[0.1], 12.0, &mut ws) < 0.3); // one-sided data: see Limitation
//! // A 2-minute walk is riskier than a 12-s one.
//! assert!(m.prob_within(&[0.3], 120.0, &mut ws) > m.prob_within(&[0.3], 12.0, &mut ws));
//! # Ok::<(), bo_core::Error>(())
//! ```

use super::classifier::{
    ClassifierWorkspace, GradScratch, Laplace, LikDerivs, NormalPrior, PointLikelihood, symv,
};
use super::prior::LogNormalPrior;
use crate::error::{Error, Result};
use crate::kernel::{Kernel, KernelKind};
use crate::lbfgs::{LbfgsOptions, Termination, minimize};
use crate::rng::Rng;
use crate::special::{dlog_norm_cdf, log_norm_cdf, norm_cdf, norm_pdf};
use rayon::prelude::*;

/// `½ log 2π`.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// Reusable buffers of [`GpFallTime`]'s one-point predictions (the classifier's workspace).
pub type FallTimeWorkspace = ClassifierWorkspace;

/// Sufficient statistics of one point's runs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RunStats {
    /// Runs that fell.
    fell: f64,
    /// `Σ log t` over the runs that fell.
    sum: f64,
    /// `Σ (log t)²` over the runs that fell.
    sum_sq: f64,
    /// Runs that walked the whole episode.
    walked: f64,
}

/// The censored log-normal likelihood at noise `s` and threshold `log c`.
struct Censored<'a> {
    stats: &'a [RunStats],
    s: f64,
    log_c: f64,
}

/// `r(u) = φ(u)/Φ(u)`, `r'`, `r''`.
#[inline]
fn inv_mills(u: f64) -> (f64, f64, f64) {
    let r = dlog_norm_cdf(u);
    let q = u + r;
    let r1 = -r * q;
    (r, r1, -r1 * q - r * (1.0 + r1))
}

impl Censored<'_> {
    /// `(∂lp/∂log s, ∂d1/∂log s, ∂(∂²lp/∂f²)/∂log s)` at `f` for point `i` (f-dependent part
    /// of `lp` only; the `−fell · log s` of the constant is added by the caller).
    fn noise_derivs(&self, i: usize, f: f64) -> (f64, f64, f64) {
        let st = &self.stats[i];
        let s2 = self.s * self.s;
        let g = st.sum_sq - 2.0 * f * st.sum + st.fell * f * f;
        let e = st.sum - st.fell * f;
        let (mut dlp, mut dd1, mut dd2) = (g / s2, -2.0 * e / s2, 2.0 * st.fell / s2);
        if st.walked > 0.0 {
            let u = (f - self.log_c) / self.s;
            let (r, r1, r2) = inv_mills(u);
            dlp -= st.walked * u * r;
            dd1 -= st.walked * (u * r1 + r) / self.s;
            dd2 -= st.walked * (u * r2 + 2.0 * r1) / s2;
        }
        (dlp, dd1, dd2)
    }
}

impl PointLikelihood for Censored<'_> {
    #[inline]
    fn derivs(&self, i: usize, f: f64) -> LikDerivs {
        let st = &self.stats[i];
        let s2 = self.s * self.s;
        let mut lp = -(st.sum_sq - 2.0 * f * st.sum + st.fell * f * f) / (2.0 * s2);
        let mut d1 = (st.sum - st.fell * f) / s2;
        let mut w = st.fell / s2;
        let mut d3 = 0.0;
        if st.walked > 0.0 {
            let u = (f - self.log_c) / self.s;
            let (r, r1, r2) = inv_mills(u);
            lp += st.walked * log_norm_cdf(u);
            d1 += st.walked * r / self.s;
            w -= st.walked * r1 / s2;
            d3 += st.walked * r2 / (s2 * self.s);
        }
        LikDerivs {
            lp,
            d1,
            w: w.max(0.0),
            d3,
        }
    }

    fn constant(&self) -> f64 {
        let fell: f64 = self.stats.iter().map(|s| s.fell).sum();
        -fell * (self.s.ln() + HALF_LN_2PI)
    }
}

/// Hyperparameters of [`GpFallTime`] in natural units.
#[derive(Debug, Clone, PartialEq)]
pub struct FallTimeHyperparameters {
    /// Length-scales `l_p` (input units), each finite and `> 0`.
    pub lengthscales: Vec<f64>,
    /// Latent signal variance `s_f²` (log seconds squared), finite and `> 0`.
    pub signal_variance: f64,
    /// Constant prior mean `b` of the log time to fall (log seconds), finite.
    pub mean: f64,
    /// Run-to-run standard deviation `s` of the log time to fall (log seconds), finite, `> 0`.
    pub noise_std: f64,
}

impl FallTimeHyperparameters {
    /// The same length-scale in all `d` dimensions.
    pub fn isotropic(
        d: usize,
        lengthscale: f64,
        signal_variance: f64,
        mean: f64,
        noise_std: f64,
    ) -> Self {
        FallTimeHyperparameters {
            lengthscales: vec![lengthscale; d],
            signal_variance,
            mean,
            noise_std,
        }
    }

    /// Input dimension `d`.
    pub fn dim(&self) -> usize {
        self.lengthscales.len()
    }

    /// Check every value (named errors).
    pub fn validate(&self) -> Result<()> {
        Kernel::new(
            KernelKind::SeArd,
            self.lengthscales.clone(),
            self.signal_variance,
        )?;
        if !self.mean.is_finite() {
            return Err(Error::invalid(
                "mean",
                format!("must be finite, got {}", self.mean),
            ));
        }
        if !(self.noise_std.is_finite() && self.noise_std > 0.0) {
            return Err(Error::invalid(
                "noise_std",
                format!("must be finite and > 0, got {}", self.noise_std),
            ));
        }
        Ok(())
    }

    /// θ = `[log l_1, …, log l_d, log s_f², b, log s]` (length d + 3).
    pub fn to_theta(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.lengthscales.iter().map(|l| l.ln()).collect();
        t.push(self.signal_variance.ln());
        t.push(self.mean);
        t.push(self.noise_std.ln());
        t
    }

    /// Inverse of [`FallTimeHyperparameters::to_theta`]; `theta` has length d + 3 ≥ 4.
    pub fn from_theta(theta: &[f64]) -> Result<Self> {
        if theta.len() < 4 {
            return Err(Error::invalid(
                "theta",
                format!("need d + 3 >= 4 hyperparameters, got {}", theta.len()),
            ));
        }
        let d = theta.len() - 3;
        let h = FallTimeHyperparameters {
            lengthscales: theta[..d].iter().map(|t| t.exp()).collect(),
            signal_variance: theta[d].exp(),
            mean: theta[d + 1],
            noise_std: theta[d + 2].exp(),
        };
        h.validate().map_err(|_| {
            Error::invalid(
                "theta",
                format!("{theta:?} does not map to finite positive scales and a finite mean"),
            )
        })?;
        Ok(h)
    }
}

/// Independent priors on θ of [`GpFallTime`] (module docs for the defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallTimePrior {
    /// On each `log l_p`. Default `N(log 0.5, 1²)`.
    pub lengthscale: LogNormalPrior,
    /// On `log s_f²`. Default `N(log 1, 1.5²)`.
    pub signal_variance: LogNormalPrior,
    /// On `b` (log seconds). Default `N(0, 3²)`.
    pub mean: NormalPrior,
    /// On `log s`. Default `N(log 0.5, 1²)`.
    pub noise_std: LogNormalPrior,
}

impl Default for FallTimePrior {
    fn default() -> Self {
        FallTimePrior {
            lengthscale: LogNormalPrior::with_median(0.5, 1.0),
            signal_variance: LogNormalPrior::with_median(1.0, 1.5),
            mean: NormalPrior {
                mean: 0.0,
                std: 3.0,
            },
            noise_std: LogNormalPrior::with_median(0.5, 1.0),
        }
    }
}

impl FallTimePrior {
    /// Check every component has a finite mean and a finite std `> 0`.
    pub fn validate(&self) -> Result<()> {
        self.lengthscale.validate("prior")?;
        self.signal_variance.validate("prior")?;
        self.noise_std.validate("prior")?;
        LogNormalPrior {
            mean: self.mean.mean,
            std: self.mean.std,
        }
        .validate("prior")
    }

    /// `log p(θ)`, adding its gradient to `grad` (length d + 3).
    fn log_density(&self, theta: &[f64], grad: &mut [f64]) -> f64 {
        let d = theta.len() - 3;
        let mut total = 0.0;
        for j in 0..d + 3 {
            let (v, g) = if j < d {
                self.lengthscale.log_density(theta[j])
            } else if j == d {
                self.signal_variance.log_density(theta[j])
            } else if j == d + 1 {
                self.mean.log_density(theta[j])
            } else {
                self.noise_std.log_density(theta[j])
            };
            total += v;
            grad[j] += g;
        }
        total
    }
}

/// Box bounds on the hyperparameters of [`GpFallTime`] in natural units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallTimeBounds {
    /// Every length-scale. Default `(1e-2, 1e2)`.
    pub lengthscale: (f64, f64),
    /// `s_f²`. Default `(1e-3, 1e3)`.
    pub signal_variance: (f64, f64),
    /// `b` (log seconds, not logged). Default `(−20, 20)`.
    pub mean: (f64, f64),
    /// `s`. Default `(1e-2, 1e1)`.
    pub noise_std: (f64, f64),
}

impl Default for FallTimeBounds {
    fn default() -> Self {
        FallTimeBounds {
            lengthscale: (1e-2, 1e2),
            signal_variance: (1e-3, 1e3),
            mean: (-20.0, 20.0),
            noise_std: (1e-2, 1e1),
        }
    }
}

impl FallTimeBounds {
    /// Check each pair (`0 < lower ≤ upper < ∞` for the scales; finite, ordered for the mean).
    pub fn validate(&self) -> Result<()> {
        for (what, (lo, hi)) in [
            ("lengthscale", self.lengthscale),
            ("signal_variance", self.signal_variance),
            ("noise_std", self.noise_std),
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
        let (lo, hi) = self.mean;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(Error::invalid(
                "bounds",
                format!("mean bounds must be finite with lower <= upper, got ({lo}, {hi})"),
            ));
        }
        Ok(())
    }

    fn theta_bounds(&self, d: usize) -> Vec<(f64, f64)> {
        let lg = |(a, b): (f64, f64)| (a.ln(), b.ln());
        let mut v = vec![lg(self.lengthscale); d];
        v.push(lg(self.signal_variance));
        v.push(self.mean);
        v.push(lg(self.noise_std));
        v
    }
}

/// Options of [`GpFallTime::optimize_hyperparameters`].
#[derive(Debug, Clone)]
pub struct FallTimeFitOptions {
    /// Prior on θ; `None` for maximum approximate likelihood. Default `Some(default)`.
    pub prior: Option<FallTimePrior>,
    /// Box bounds. Default [`FallTimeBounds::default`].
    pub bounds: FallTimeBounds,
    /// L-BFGS-B starts (≥ 1), the warm start included. Default 5.
    pub restarts: usize,
    /// Seed of the random starts. Default 0.
    pub seed: u64,
    /// Options of each L-BFGS-B run. Default `gtol = 1e-6`, `max_iter = 200`.
    pub lbfgs: LbfgsOptions,
    /// Run the starts on the rayon pool (same result either way). Default true.
    pub parallel: bool,
}

impl Default for FallTimeFitOptions {
    fn default() -> Self {
        FallTimeFitOptions {
            prior: Some(FallTimePrior::default()),
            bounds: FallTimeBounds::default(),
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

/// What one start of a [`GpFallTime`] fit did.
#[derive(Debug, Clone)]
pub struct FallTimeRestart {
    /// Starting θ (length d + 3).
    pub start: Vec<f64>,
    /// Final θ (`start` if the run failed).
    pub theta: Vec<f64>,
    /// Final log posterior (nats); `-inf` if the run failed.
    pub log_posterior: f64,
    /// Objective evaluations used.
    pub nfev: usize,
    /// Why L-BFGS-B stopped, or `None` if it failed with `error`.
    pub termination: Option<Termination>,
    /// The error that stopped this start, if any.
    pub error: Option<Error>,
}

/// Summary of a [`GpFallTime`] fit.
#[derive(Debug, Clone)]
pub struct FallTimeFitReport {
    /// Index of the winning start.
    pub best: usize,
    /// One entry per start, in start order.
    pub restarts: Vec<FallTimeRestart>,
    /// Log posterior of the fitted model (nats).
    pub log_posterior: f64,
    /// Approximate log marginal likelihood of the fitted model (nats, of the log times).
    pub log_marginal_likelihood: f64,
    /// Total objective evaluations.
    pub nfev: usize,
}

/// A prediction of [`GpFallTime`] at one point for one horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallTimePrediction {
    /// Posterior mean `μ` of the latent log time to fall (log seconds).
    pub latent_mean: f64,
    /// Posterior variance `V` of the latent (log seconds squared), in `[0, s_f²]`.
    pub latent_var: f64,
    /// `z = (log h − μ) / √(s² + V)`: `prob = Φ(z)`, `P(no fall) = Φ(−z)`.
    pub z: f64,
    /// `P(a run of h seconds falls | x)`.
    pub prob: f64,
}

/// Validate the data and build the per-point statistics.
fn run_stats(
    x: &[f64],
    d: usize,
    outcomes: &[Vec<Option<f64>>],
    duration: f64,
) -> Result<Vec<RunStats>> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::invalid(
            "duration",
            format!("must be finite and > 0 (seconds), got {duration}"),
        ));
    }
    if x.is_empty() || !x.len().is_multiple_of(d) {
        return Err(Error::invalid(
            "x",
            format!(
                "has {} values, need a positive multiple of the dimension d = {d}",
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
    if outcomes.len() != n {
        return Err(Error::invalid(
            "outcomes",
            format!("has {} entries but x has {n} rows", outcomes.len()),
        ));
    }
    outcomes
        .iter()
        .enumerate()
        .map(|(i, runs)| {
            if runs.is_empty() {
                return Err(Error::invalid(
                    "outcomes",
                    format!("outcomes[{i}] is empty: every point needs at least one run"),
                ));
            }
            let mut st = RunStats {
                fell: 0.0,
                sum: 0.0,
                sum_sq: 0.0,
                walked: 0.0,
            };
            for (j, o) in runs.iter().enumerate() {
                match *o {
                    None => st.walked += 1.0,
                    Some(t) if t.is_finite() && t > 0.0 && t <= duration => {
                        let y = t.ln();
                        st.fell += 1.0;
                        st.sum += y;
                        st.sum_sq += y * y;
                    }
                    Some(t) => {
                        return Err(Error::invalid(
                            "outcomes",
                            format!(
                                "outcomes[{i}][{j}]: a fall time must lie in (0, duration = {duration}] s, got {t}"
                            ),
                        ));
                    }
                }
            }
            Ok(st)
        })
        .collect()
}

/// The censored log-time GP of the module docs, on `n ≥ 1` points.
#[derive(Debug, Clone)]
pub struct GpFallTime {
    kernel: Kernel,
    mean: f64,
    noise_std: f64,
    duration: f64,
    d: usize,
    x: Vec<f64>,
    stats: Vec<RunStats>,
    lap: Laplace,
    lml: f64,
    prior: Option<FallTimePrior>,
}

/// The fitting objective with its buffers (one per start).
struct Objective<'a> {
    kind: KernelKind,
    x: &'a [f64],
    stats: &'a [RunStats],
    log_c: f64,
    prior: Option<&'a FallTimePrior>,
    lap: Laplace,
    scratch: GradScratch,
    /// `K r` (length n).
    kr: Vec<f64>,
}

impl Objective<'_> {
    /// `log q + log p(θ)` at θ (length d + 3), gradient into `grad`.
    fn eval(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        if let Some(i) = theta.iter().position(|t| !t.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("hyperparameter {i} ({})", theta[i]),
            });
        }
        let d = theta.len() - 3;
        let kernel = Kernel::from_log_params(self.kind, &theta[..=d])?;
        let lik = Censored {
            stats: self.stats,
            s: theta[d + 2].exp(),
            log_c: self.log_c,
        };
        self.lap.compute(&kernel, &lik, theta[d + 1], self.x)?;
        let lml = self.lap.lml();
        self.scratch
            .lml_gradient(&self.lap, &kernel, self.x, &mut grad[..d + 2]);
        // ∂/∂log s: explicit Σ ∂lp/∂log s − Σ fell (the constant), the explicit part of
        // −½ log|B| (½ Σ diag((K⁻¹+W)⁻¹) ∂d2/∂log s), and the implicit rᵀ K ∂d1/∂log s.
        let n = self.lap.n();
        let mut g = -self.stats.iter().map(|s| s.fell).sum::<f64>();
        // rᵀ K v = (K r)ᵀ v: form K r once.
        self.kr.resize(n, 0.0);
        symv(self.lap.kernel_matrix(), &self.scratch.r, &mut self.kr);
        for i in 0..n {
            let (dlp, dd1, dd2) = lik.noise_derivs(i, self.lap.mode()[i]);
            g += dlp + 0.5 * self.scratch.post_var[i] * dd2 + self.kr[i] * dd1;
        }
        grad[d + 2] = g;
        let lp = match self.prior {
            Some(p) => p.log_density(theta, grad),
            None => 0.0,
        };
        let value = lml + lp;
        if !value.is_finite() || grad.iter().any(|g| !g.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("fall-time log posterior at theta = {theta:?}"),
            });
        }
        Ok(value)
    }
}

impl GpFallTime {
    /// Condition the model with the given hyperparameters on fall outcomes.
    ///
    /// * `kind` — the kernel profile.
    /// * `hyp` — hyperparameters; `d = hyp.lengthscales.len()`.
    /// * `x` — inputs, row-major n × d (`n ≥ 1`), finite.
    /// * `outcomes` — length n; `outcomes[i]` has one entry per run of point `i` (at least
    ///   one): `Some(t)` fell at `t` s with `0 < t ≤ duration`, `None` walked the episode.
    /// * `duration` — the episode length `c` (s), finite and `> 0`.
    ///
    /// Errors: [`Error::InvalidArgument`] naming `"x"`, `"outcomes"`, `"duration"` or the
    /// hyperparameter; [`Error::NotPositiveDefinite`] as for the classifier.
    pub fn new(
        kind: KernelKind,
        hyp: &FallTimeHyperparameters,
        x: &[f64],
        outcomes: &[Vec<Option<f64>>],
        duration: f64,
    ) -> Result<Self> {
        hyp.validate()?;
        let d = hyp.dim();
        let stats = run_stats(x, d, outcomes, duration)?;
        let mut m = GpFallTime {
            kernel: Kernel::new(kind, hyp.lengthscales.clone(), hyp.signal_variance)?,
            mean: hyp.mean,
            noise_std: hyp.noise_std,
            duration,
            d,
            x: x.to_vec(),
            lap: Laplace::new(stats.len()),
            stats,
            lml: f64::NAN,
            prior: None,
        };
        m.recompute()?;
        Ok(m)
    }

    /// [`GpFallTime::new`] with `initial`, then [`GpFallTime::optimize_hyperparameters`].
    pub fn fit(
        kind: KernelKind,
        initial: &FallTimeHyperparameters,
        x: &[f64],
        outcomes: &[Vec<Option<f64>>],
        duration: f64,
        opts: &FallTimeFitOptions,
    ) -> Result<(Self, FallTimeFitReport)> {
        let mut m = GpFallTime::new(kind, initial, x, outcomes, duration)?;
        let report = m.optimize_hyperparameters(opts)?;
        Ok((m, report))
    }

    fn recompute(&mut self) -> Result<()> {
        let lik = Censored {
            stats: &self.stats,
            s: self.noise_std,
            log_c: self.duration.ln(),
        };
        self.lap.compute(&self.kernel, &lik, self.mean, &self.x)?;
        self.lml = self.lap.lml();
        Ok(())
    }

    /// Number of points n.
    pub fn n(&self) -> usize {
        self.stats.len()
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// The episode length the runs were censored at (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Current hyperparameters.
    pub fn hyperparameters(&self) -> FallTimeHyperparameters {
        FallTimeHyperparameters {
            lengthscales: self.kernel.lengthscales().to_vec(),
            signal_variance: self.kernel.signal_variance(),
            mean: self.mean,
            noise_std: self.noise_std,
        }
    }

    /// Current θ (length d + 3).
    pub fn theta(&self) -> Vec<f64> {
        self.hyperparameters().to_theta()
    }

    /// The latent mode at the training points (log seconds, length n).
    pub fn latent_mode(&self) -> &[f64] {
        self.lap.mode()
    }

    /// Jitter added to the diagonal of `K` (0 unless needed).
    pub fn jitter(&self) -> f64 {
        self.lap.jitter_used()
    }

    /// Approximate log marginal likelihood of the log fall times and censorings (nats).
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }

    /// `log q + log p(θ)` under the prior of the last fit (the LML without one).
    pub fn log_posterior(&self) -> f64 {
        match &self.prior {
            Some(p) => {
                let t = self.theta();
                let mut g = vec![0.0; t.len()];
                self.lml + p.log_density(&t, &mut g)
            }
            None => self.lml,
        }
    }

    /// Replace the hyperparameters (same dimension) and redo the Laplace approximation.
    pub fn set_hyperparameters(&mut self, hyp: &FallTimeHyperparameters) -> Result<()> {
        hyp.validate()?;
        if hyp.dim() != self.d {
            return Err(Error::invalid(
                "lengthscales",
                format!("has {} values, expected d = {}", hyp.dim(), self.d),
            ));
        }
        let old = (
            self.kernel.clone(),
            self.mean,
            self.noise_std,
            self.lap.clone(),
            self.lml,
        );
        self.kernel = Kernel::new(
            self.kernel.kind(),
            hyp.lengthscales.clone(),
            hyp.signal_variance,
        )?;
        self.mean = hyp.mean;
        self.noise_std = hyp.noise_std;
        if let Err(e) = self.recompute() {
            (self.kernel, self.mean, self.noise_std, self.lap, self.lml) = old;
            return Err(e);
        }
        Ok(())
    }

    fn objective<'a>(&'a self, prior: Option<&'a FallTimePrior>, warm: bool) -> Objective<'a> {
        let mut lap = Laplace::new(self.n());
        if warm {
            lap.warm_start_from(&self.lap);
        }
        Objective {
            kind: self.kernel.kind(),
            x: &self.x,
            stats: &self.stats,
            log_c: self.duration.ln(),
            prior,
            lap,
            scratch: GradScratch::new(self.n(), self.d),
            kr: Vec::new(),
        }
    }

    /// The fitting objective at θ (length d + 3) without changing the model:
    /// `log q(outcomes | X, θ) + log p(θ)` (`prior = None`: the approximate LML), gradient in
    /// θ into `grad` (length d + 3). The `log s` entry is `Σ_i ∂lp_i/∂log s` (explicit) plus
    /// `½ Σ_i diag((K⁻¹ + W)⁻¹)_i ∂²lp_i/∂f∂f∂log s` (the log-determinant at fixed `f̂`) plus
    /// `s₂ᵀ ∂f̂/∂log s`, `∂f̂/∂log s = (K⁻¹ + W)⁻¹ ∂²lp/∂f∂log s` (the moving mode).
    pub fn log_posterior_at(
        &self,
        theta: &[f64],
        prior: Option<&FallTimePrior>,
        grad: &mut [f64],
    ) -> Result<f64> {
        let want = self.d + 3;
        if theta.len() != want || grad.len() != want {
            return Err(Error::invalid(
                "theta",
                format!(
                    "theta and grad must have length d + 3 = {want}, got {} and {}",
                    theta.len(),
                    grad.len()
                ),
            ));
        }
        self.objective(prior, false).eval(theta, grad)
    }

    /// MAP hyperparameters from `opts.restarts` starts (start 0: the current θ clamped into
    /// the bounds; start `r ≥ 1`: a prior draw made with `Rng::from_stream(seed, r)`, uniform
    /// in the bounds without a prior, and the mean of the runs' log times, censored ones at
    /// `log duration`), keeping the best (ties to the lowest index). Remembers the prior.
    ///
    /// Errors: invalid options (naming `"restarts"`, `"bounds"`, `"prior"`), or the first
    /// start's error if every start failed.
    pub fn optimize_hyperparameters(
        &mut self,
        opts: &FallTimeFitOptions,
    ) -> Result<FallTimeFitReport> {
        if opts.restarts == 0 {
            return Err(Error::invalid("restarts", "need at least 1 start, got 0"));
        }
        opts.bounds.validate()?;
        if let Some(p) = &opts.prior {
            p.validate()?;
        }
        opts.lbfgs.validate()?;
        let d = self.d;
        let bounds = opts.bounds.theta_bounds(d);
        let log_c = self.duration.ln();
        let runs: f64 = self.stats.iter().map(|s| s.fell + s.walked).sum();
        let mean_log_t = self
            .stats
            .iter()
            .map(|s| s.sum + s.walked * log_c)
            .sum::<f64>()
            / runs;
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
                (0..d + 3)
                    .map(|j| {
                        let (lo, hi) = bounds[j];
                        if j == d + 1 {
                            return mean_log_t.clamp(lo, hi);
                        }
                        match &opts.prior {
                            Some(p) => {
                                let lp = if j < d {
                                    p.lengthscale
                                } else if j == d {
                                    p.signal_variance
                                } else {
                                    p.noise_std
                                };
                                (lp.mean + lp.std * rng.normal()).clamp(lo, hi)
                            }
                            None => rng.uniform_in(lo, hi),
                        }
                    })
                    .collect()
            })
            .collect();
        let model: &GpFallTime = self;
        let run = |start: &Vec<f64>| -> FallTimeRestart {
            let mut obj = model.objective(opts.prior.as_ref(), true);
            let mut nfev = 0usize;
            let res = minimize(
                |t: &[f64], g: &mut [f64]| {
                    nfev += 1;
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
                Ok(r) => FallTimeRestart {
                    start: start.clone(),
                    log_posterior: -r.f,
                    theta: r.x,
                    nfev,
                    termination: Some(r.termination),
                    error: None,
                },
                Err(e) => FallTimeRestart {
                    start: start.clone(),
                    theta: start.clone(),
                    log_posterior: f64::NEG_INFINITY,
                    nfev,
                    termination: None,
                    error: Some(e),
                },
            }
        };
        let outcomes: Vec<FallTimeRestart> = if opts.parallel && starts.len() > 1 {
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
                    what: "fall-time log posterior of every start".into(),
                }));
        };
        let hyp = FallTimeHyperparameters::from_theta(&outcomes[best].theta)?;
        self.set_hyperparameters(&hyp)?;
        self.prior = opts.prior;
        let nfev = outcomes.iter().map(|o| o.nfev).sum();
        Ok(FallTimeFitReport {
            best,
            restarts: outcomes,
            log_posterior: self.log_posterior(),
            log_marginal_likelihood: self.lml,
            nfev,
        })
    }

    /// A workspace sized for this model.
    pub fn workspace(&self) -> FallTimeWorkspace {
        let mut ws = FallTimeWorkspace::default();
        ws.ensure(self.n(), self.d);
        ws
    }

    fn finish(&self, mu: f64, var: f64, horizon: f64) -> FallTimePrediction {
        let z = (horizon.ln() - mu) / (self.noise_std * self.noise_std + var).sqrt();
        FallTimePrediction {
            latent_mean: mu,
            latent_var: var,
            z,
            prob: norm_cdf(z),
        }
    }

    /// The prediction at `x` (length d) for a run of `horizon` seconds (finite, `> 0`; the
    /// training `duration` asks what the data measured). Allocation-free; O(n² + n d). Panics
    /// if `x.len() != d`.
    pub fn predict_one(
        &self,
        x: &[f64],
        horizon: f64,
        ws: &mut FallTimeWorkspace,
    ) -> FallTimePrediction {
        let (mu, var) = self.lap.latent(&self.kernel, &self.x, self.mean, x, ws);
        self.finish(mu, var, horizon)
    }

    /// `P(a run of horizon seconds falls | x)`.
    pub fn prob_within(&self, x: &[f64], horizon: f64, ws: &mut FallTimeWorkspace) -> f64 {
        self.predict_one(x, horizon, ws).prob
    }

    /// [`GpFallTime::predict_one`] with the input gradients of the probability (`dprob`) and
    /// of `z` (`dz`), length d each: `dz = −dμ / √(s² + V) − ½ (log h − μ) (s² + V)^{−3/2} dV`,
    /// `dprob = φ(z) dz`. Allocation-free. Panics on wrong lengths.
    pub fn predict_with_grad(
        &self,
        x: &[f64],
        horizon: f64,
        ws: &mut FallTimeWorkspace,
        dprob: &mut [f64],
        dz: &mut [f64],
    ) -> FallTimePrediction {
        let (mu, var) =
            self.lap
                .latent_with_grad(&self.kernel, &self.x, self.mean, x, ws, dz, dprob);
        let pred = self.finish(mu, var, horizon);
        let t = self.noise_std * self.noise_std + var;
        let s = 1.0 / t.sqrt();
        let (a, b) = (-s, -0.5 * (horizon.ln() - mu) * s / t);
        let phi = norm_pdf(pred.z);
        for (zp, pp) in dz.iter_mut().zip(dprob.iter_mut()) {
            let g = a * *zp + b * *pp;
            *zp = g;
            *pp = phi * g;
        }
        pred
    }

    /// Predictions at `m` points (row-major m × d) for `horizon` seconds, validated.
    pub fn predict(&self, xs: &[f64], horizon: f64) -> Result<Vec<FallTimePrediction>> {
        if !(horizon.is_finite() && horizon > 0.0) {
            return Err(Error::invalid(
                "horizon",
                format!("must be finite and > 0 (seconds), got {horizon}"),
            ));
        }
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
                format!("value {i} is {} (must be finite)", xs[i]),
            ));
        }
        let mut ws = self.workspace();
        Ok(xs
            .chunks_exact(self.d)
            .map(|p| self.predict_one(p, horizon, &mut ws))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-point derivatives in `f` and in `log s` against central differences.
    #[test]
    fn censored_likelihood_derivatives_match_finite_differences() {
        let stats = [
            RunStats {
                fell: 2.0,
                sum: 0.3,
                sum_sq: 0.9,
                walked: 1.0,
            },
            RunStats {
                fell: 0.0,
                sum: 0.0,
                sum_sq: 0.0,
                walked: 3.0,
            },
            RunStats {
                fell: 3.0,
                sum: -1.2,
                sum_sq: 1.1,
                walked: 0.0,
            },
        ];
        for i in 0..3 {
            for &f in &[-2.0, 0.1, 1.5, 2.4, 4.0] {
                for &s in &[0.2, 0.7, 1.9] {
                    let lik = |s: f64| Censored {
                        stats: &stats,
                        s,
                        log_c: 12f64.ln(),
                    };
                    let l = lik(s);
                    let r = l.derivs(i, f);
                    let h = 1e-5;
                    let (p, m) = (l.derivs(i, f + h), l.derivs(i, f - h));
                    let tol = |v: f64| 1e-6 * v.abs().max(1.0);
                    assert!((r.d1 - (p.lp - m.lp) / (2.0 * h)).abs() < tol(r.d1));
                    assert!((r.w + (p.d1 - m.d1) / (2.0 * h)).abs() < tol(r.w));
                    assert!((r.d3 + (p.w - m.w) / (2.0 * h)).abs() < tol(r.d3));
                    let (dlp, dd1, dd2) = l.noise_derivs(i, f);
                    let (sp, sm) = (lik(s * h.exp()), lik(s * (-h).exp()));
                    let (a, b) = (sp.derivs(i, f), sm.derivs(i, f));
                    assert!(
                        (dlp - (a.lp - b.lp) / (2.0 * h)).abs() < tol(dlp),
                        "{i} {f} {s}"
                    );
                    assert!(
                        (dd1 - (a.d1 - b.d1) / (2.0 * h)).abs() < tol(dd1),
                        "{i} {f} {s}"
                    );
                    assert!(
                        (dd2 + (a.w - b.w) / (2.0 * h)).abs() < tol(dd2),
                        "{i} {f} {s}"
                    );
                }
            }
        }
    }
}
