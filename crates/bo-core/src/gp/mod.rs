//! Gaussian-process regression (paper Section 2.2): exact Cholesky inference, predictions with
//! input gradients, the log marginal likelihood with its analytic hyperparameter gradient, MAP
//! hyperparameters ([`map`]) and O(n²) incremental updates.
//!
//! # Model
//! `y_i = m + f(x_i) + ε_i`, `f ~ GP(0, k)`, `ε_i ~ N(0, s_w²)`, with `k` one of the ARD kernels
//! of [`crate::kernel`] and `m` the prior mean ([`MeanFunction`]: zero by default, the paper's
//! choice). Hyperparameters are [`Hyperparameters`]; their log vector
//! `θ = [log l_1, …, log l_d, log s_f², log s_w²]` is documented in [`prior`].
//!
//! # Units and shapes
//! The GP works in the caller's units: it neither scales inputs nor standardizes outputs (the
//! Bayesian optimizer does that before calling it). Point sets are **row-major** slices:
//! `n` points in `d` dimensions are `n·d` values, point `i` at `[i·d, (i+1)·d)`.
//!
//! # Numerics
//! `K = K_f + (s_w² + jitter) I` is factorized as `L Lᵀ`; `alpha = K⁻¹ (y − m)`. The jitter is 0
//! unless the factorization fails (or produces a pivot below `1e-12 ·` mean diagonal), in which
//! case `1e-10, 1e-9, …, 1e-2` times the mean diagonal of `K` are tried in turn; the one used is
//! reported by [`GaussianProcess::jitter`]. If even the largest fails, the result is
//! [`Error::NotPositiveDefinite`]. Predictive variances are clipped into `[0, s_f²]`, so they are
//! never negative or NaN.
//!
//! # Example
//! ```
//! use bo_core::gp::{FitOptions, GaussianProcess, Hyperparameters, MeanFunction};
//! use bo_core::kernel::KernelKind;
//!
//! // 20 points of a 1-D function on [0, 1] (row-major, d = 1).
//! let x: Vec<f64> = (0..20).map(|i| i as f64 / 19.0).collect();
//! let y: Vec<f64> = x.iter().map(|v| (6.0 * v).sin()).collect();
//! let init = Hyperparameters::isotropic(1, 0.5, 1.0, 1e-2);
//! let (mut gp, report) = GaussianProcess::fit(
//!     KernelKind::SeArd, &init, MeanFunction::Zero, &x, &y, &FitOptions::default(),
//! )?;
//! assert!(report.log_posterior.is_finite());
//! let (mean, var) = gp.predict(&[0.25, 0.75], false)?;
//! assert!((mean[0] - (1.5f64).sin()).abs() < 0.05 && var[0] >= 0.0);
//!
//! // Acquisition-style use: allocation-free value and input gradient at one point.
//! let mut ws = gp.workspace();
//! let (mut dmu, mut dvar) = ([0.0], [0.0]);
//! let (mu, _var) = gp.predict_with_grad(&[0.25], &mut ws, &mut dmu, &mut dvar);
//! assert!((dmu[0] - 6.0 * (1.5f64).cos()).abs() < 0.5 && mu.is_finite());
//!
//! // A new observation in O(n²), then a warm-started refit.
//! gp.add_observation(&[0.5], (3.0f64).sin())?;
//! gp.optimize_hyperparameters(&FitOptions { restarts: 1, ..FitOptions::default() })?;
//! # Ok::<(), bo_core::Error>(())
//! ```

pub mod classifier;
pub mod fall_time;
mod linalg;
pub mod map;
pub mod prior;

pub use map::{FitOptions, FitReport};
pub use prior::{HyperBounds, HyperPrior, Hyperparameters, LogNormalPrior};

use crate::cancel::{Interrupt, Never};
use crate::error::{Error, Result};
use crate::kernel::{Kernel, KernelKind, StationaryKernel, with_kernel};
use nalgebra::DMatrix;
use rayon::prelude::*;

/// A pivot `p` of the Cholesky factorization is accepted only if `p > PIVOT_RTOL · mean diag(K)`:
/// below that it is dominated by rounding and the factor would amplify noise.
const PIVOT_RTOL: f64 = 1e-12;
/// Jitter ladder, as multiples of the mean diagonal of `K`, tried after a plain factorization fails.
const JITTER_START: f64 = 1e-10;
const JITTER_MAX: f64 = 1e-2;

/// Points per block of the batch prediction (one `n × PREDICT_CHUNK` matrix of `k_*`).
const PREDICT_CHUNK: usize = 256;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The prior mean function `m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeanFunction {
    /// `m ≡ 0` (the paper's choice; outputs should be centred, e.g. standardized).
    Zero,
    /// `m ≡ c` for the given constant `c` (output units).
    Fixed(f64),
    /// `m ≡ c` with `c` estimated from the data by generalized least squares,
    /// `c = 1ᵀK⁻¹y / 1ᵀK⁻¹1`, for the current kernel hyperparameters. This is the maximizer of
    /// the marginal likelihood in `c` (a flat prior on `c`), profiled out: the reported
    /// likelihood is at that `c`, and by the envelope theorem its gradient in θ is the partial
    /// gradient at fixed `c`, so MAP fitting optimizes `c` jointly at no extra cost. Predictions
    /// plug in the estimate (they do not add the variance of `c`).
    Estimated,
}

/// Reusable buffers for the single-point prediction paths ([`GaussianProcess::predict_one`],
/// [`GaussianProcess::predict_with_grad`]); create once with [`GaussianProcess::workspace`].
/// Grows (allocates) only if the GP has gained points since.
#[derive(Debug, Clone, Default)]
pub struct PredictWorkspace {
    /// Query point scaled by `1 / l` (length d).
    z: Vec<f64>,
    /// `k_*` (length n), then overwritten by `v = L⁻¹ k_*`, then by `K⁻¹ k_*`.
    k: Vec<f64>,
    /// `2 s_f² dρ/d(r²)` per training point (length n).
    g: Vec<f64>,
}

impl PredictWorkspace {
    fn ensure(&mut self, n: usize, d: usize) {
        if self.k.len() != n {
            self.k.resize(n, 0.0);
            self.g.resize(n, 0.0);
        }
        if self.z.len() != d {
            self.z.resize(d, 0.0);
        }
    }
}

/// Candidates per unit of work of [`GaussianProcess::predict_batch`]: the columns of one
/// blocked triangular solve, and the grain of the parallel split.
const BATCH_COLS: usize = 64;
/// Below this many training points a batch is solved on the calling thread: the solve is too
/// short to pay for handing work to the pool.
const BATCH_PAR_MIN_N: usize = 160;

/// Per-chunk scratch of [`BatchWorkspace`].
#[derive(Debug, Clone, Default)]
struct BatchScratch {
    /// Scaled query point (length d).
    z: Vec<f64>,
    /// Rows of the current diagonal block, copied out for the `gemm` update (≤ 32 × 64).
    top: Vec<f64>,
}

/// Reusable buffers for [`GaussianProcess::predict_batch`]; create once (e.g. per acquisition
/// optimization) with [`BatchWorkspace::default`]. It grows to the largest batch and GP seen
/// and is then reused without allocating.
#[derive(Debug, Clone, Default)]
pub struct BatchWorkspace {
    /// `k_*` of every candidate, then `L⁻¹ k_*`: n × m, column-major.
    kq: Vec<f64>,
    scratch: Vec<BatchScratch>,
}

/// An exact GP posterior on `n ≥ 1` training points.
///
/// Built by [`GaussianProcess::new`] (given hyperparameters) or [`GaussianProcess::fit`]
/// (MAP hyperparameters). Holds the training data, the Cholesky factor and `alpha`.
#[derive(Debug, Clone)]
pub struct GaussianProcess {
    kernel: Kernel,
    noise_variance: f64,
    mean: MeanFunction,
    prior: Option<HyperPrior>,
    d: usize,
    /// Training inputs, row-major n × d (caller's units).
    x: Vec<f64>,
    /// Training inputs scaled by `1 / l`, row-major n × d (so `r² = ‖xs_i − xs_j‖²`).
    xs: Vec<f64>,
    /// Training targets, length n.
    y: Vec<f64>,
    /// Lower Cholesky factor of `K` (n × n, strict upper triangle zero).
    l: DMatrix<f64>,
    /// `K⁻¹ (y − m)`, length n.
    alpha: Vec<f64>,
    /// The constant prior mean in use (0 for [`MeanFunction::Zero`]).
    mean_value: f64,
    /// Extra diagonal added to `K` beyond the noise (0 unless needed).
    jitter: f64,
    /// Log marginal likelihood at the current hyperparameters.
    lml: f64,
}

/// Validate a row-major point set and return its number of points.
fn check_points(name: &'static str, x: &[f64], d: usize) -> Result<usize> {
    if x.is_empty() {
        return Err(Error::invalid(name, "no points given (empty array)"));
    }
    if !x.len().is_multiple_of(d) {
        return Err(Error::invalid(
            name,
            format!(
                "has {} values, not a multiple of the dimension d = {d}",
                x.len()
            ),
        ));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            name,
            format!(
                "value at row {}, column {} is {} (must be finite)",
                i / d,
                i % d,
                x[i]
            ),
        ));
    }
    Ok(x.len() / d)
}

fn check_targets(y: &[f64], n: usize) -> Result<()> {
    if y.len() != n {
        return Err(Error::invalid(
            "y",
            format!("has {} values but X has {n} rows", y.len()),
        ));
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "y",
            format!("value {i} is {} (must be finite)", y[i]),
        ));
    }
    Ok(())
}

fn scale_points(x: &[f64], inv_l: &[f64]) -> Vec<f64> {
    let d = inv_l.len();
    x.chunks_exact(d)
        .flat_map(|row| row.iter().zip(inv_l).map(|(a, b)| a * b))
        .collect()
}

#[inline]
fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let t = x - y;
            t * t
        })
        .sum()
}

/// Fill the lower triangle (and diagonal) of `k` (n × n) with the noisy Gram matrix
/// `s_f² ρ(r²_ij) + s_w² δ_ij` of the scaled points `xs`.
pub(crate) fn gram_lower(
    kind: KernelKind,
    sf2: f64,
    sw2: f64,
    xs: &[f64],
    d: usize,
    k: &mut DMatrix<f64>,
) {
    with_kernel!(kind, K => gram_lower_with::<K>(sf2, sw2, xs, d, k))
}

fn gram_lower_with<K: StationaryKernel>(
    sf2: f64,
    sw2: f64,
    xs: &[f64],
    d: usize,
    k: &mut DMatrix<f64>,
) {
    let n = xs.len() / d;
    debug_assert_eq!(k.nrows(), n);
    let s = k.as_mut_slice();
    for j in 0..n {
        let xj = &xs[j * d..(j + 1) * d];
        let col = &mut s[j * n..(j + 1) * n];
        col[j] = sf2 + sw2;
        for i in j + 1..n {
            col[i] = sf2 * K::profile(sq_dist(&xs[i * d..(i + 1) * d], xj));
        }
    }
}

/// `k_j = s_f² ρ(‖xs_j − z‖²)` for the scaled training points `xs` (row-major, `out.len()`
/// rows) against the scaled query `z`, written to `out`; returns `mean + Σ_j k_j alpha_j`.
#[inline]
fn cross_kernel<K: StationaryKernel>(
    sf2: f64,
    xs: &[f64],
    d: usize,
    z: &[f64],
    mean: f64,
    alpha: &[f64],
    out: &mut [f64],
) -> f64 {
    let mut mu = mean;
    for (j, kv) in out.iter_mut().enumerate() {
        let v = sf2 * K::profile(sq_dist(&xs[j * d..(j + 1) * d], z));
        *kv = v;
        mu += v * alpha[j];
    }
    mu
}

/// Factor the (noisy, lower-triangle) Gram matrix `k` into `l` with the escalating-jitter ladder.
/// Returns the jitter used (absolute, added to the diagonal).
pub(crate) fn factor_with_jitter(k: &DMatrix<f64>, l: &mut DMatrix<f64>) -> Result<f64> {
    let n = k.nrows();
    let mean_diag = (0..n).map(|i| k[(i, i)]).sum::<f64>() / n as f64;
    if !(mean_diag.is_finite() && mean_diag > 0.0) {
        return Err(Error::NonFinite {
            what: format!("diagonal of the covariance matrix (mean {mean_diag})"),
        });
    }
    let floor = PIVOT_RTOL * mean_diag;
    let mut jitter = 0.0;
    loop {
        l.copy_from(k);
        if jitter > 0.0 {
            for i in 0..n {
                l[(i, i)] += jitter;
            }
        }
        if linalg::cholesky_in_place(l, floor) {
            return Ok(jitter);
        }
        let max = JITTER_MAX * mean_diag;
        if jitter >= max {
            return Err(Error::NotPositiveDefinite { max_jitter: max });
        }
        jitter = if jitter == 0.0 {
            JITTER_START * mean_diag
        } else {
            (jitter * 10.0).min(max)
        };
    }
}

/// Given the factor `l`, compute the mean constant, `alpha = K⁻¹(y − m)` (into `alpha`) and the
/// data-fit term `(y − m)ᵀ K⁻¹ (y − m)`. `u` is scratch of length n.
pub(crate) fn solve_alpha(
    l: &DMatrix<f64>,
    y: &[f64],
    mean: MeanFunction,
    alpha: &mut Vec<f64>,
    u: &mut Vec<f64>,
) -> (f64, f64) {
    let n = y.len();
    alpha.clear();
    alpha.extend_from_slice(y);
    // alpha ← w = L⁻¹ y
    linalg::solve_lower_vec(l, alpha);
    let c = match mean {
        MeanFunction::Zero => 0.0,
        MeanFunction::Fixed(c) => c,
        MeanFunction::Estimated => {
            u.clear();
            u.resize(n, 1.0);
            linalg::solve_lower_vec(l, u);
            let uu: f64 = u.iter().map(|v| v * v).sum();
            let uw: f64 = u.iter().zip(alpha.iter()).map(|(a, b)| a * b).sum();
            uw / uu
        }
    };
    if c != 0.0 {
        match mean {
            MeanFunction::Estimated => {
                for (a, ui) in alpha.iter_mut().zip(u.iter()) {
                    *a -= c * ui;
                }
            }
            _ => {
                // L⁻¹ (y − c1) = w − c L⁻¹ 1
                u.clear();
                u.resize(n, 1.0);
                linalg::solve_lower_vec(l, u);
                for (a, ui) in alpha.iter_mut().zip(u.iter()) {
                    *a -= c * ui;
                }
            }
        }
    }
    // alpha is now z = L⁻¹ (y − m); ‖z‖² is the data fit.
    let fit: f64 = alpha.iter().map(|v| v * v).sum();
    linalg::solve_lower_t_vec(l, alpha);
    (c, fit)
}

/// `log p(y | X, θ)` from the factor's diagonal and the data fit.
pub(crate) fn lml_from_parts(l: &DMatrix<f64>, fit: f64) -> f64 {
    let n = l.nrows();
    let logdet_half: f64 = (0..n).map(|i| l[(i, i)].ln()).sum();
    -0.5 * fit - logdet_half - 0.5 * n as f64 * LN_2PI
}

/// Gradient of the log marginal likelihood with respect to
/// `θ = [log l_1..d, log s_f², log s_w²]`, `½ tr((ααᵀ − K⁻¹) ∂K/∂θ_j)`, written to `grad`
/// (length d + 2). `k` is the Gram matrix of [`gram_lower`] (lower triangle read), `l` its
/// factor; `linv`, `kinv` are n × n scratch. Costs ≈ 2n³/3 flops for `K⁻¹` (in `gemm`) plus
/// O(n² d) for the traces (no transcendental calls: kernel values are reused from `k`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn lml_gradient(
    kind: KernelKind,
    sf2: f64,
    sw2: f64,
    xs: &[f64],
    d: usize,
    k: &DMatrix<f64>,
    l: &DMatrix<f64>,
    alpha: &[f64],
    linv: &mut DMatrix<f64>,
    kinv: &mut DMatrix<f64>,
    grad: &mut [f64],
) {
    with_kernel!(kind, K => lml_gradient_with::<K>(sf2, sw2, xs, d, k, l, alpha, linv, kinv, grad))
}

#[allow(clippy::too_many_arguments)]
fn lml_gradient_with<K: StationaryKernel>(
    sf2: f64,
    sw2: f64,
    xs: &[f64],
    d: usize,
    k: &DMatrix<f64>,
    l: &DMatrix<f64>,
    alpha: &[f64],
    linv: &mut DMatrix<f64>,
    kinv: &mut DMatrix<f64>,
    grad: &mut [f64],
) {
    let n = l.nrows();
    linalg::inverse_from_cholesky(l, linv, kinv);
    grad.iter_mut().for_each(|g| *g = 0.0);
    let ks = kinv.as_slice();
    let kk = k.as_slice();
    let mut g_sf = 0.0;
    let mut tr_w = 0.0;
    let mut acc = vec![0.0; d];
    for j in 0..n {
        let xj = &xs[j * d..(j + 1) * d];
        let kinv_col = &ks[j * n..(j + 1) * n];
        let k_col = &kk[j * n..(j + 1) * n];
        let aj = alpha[j];
        tr_w += aj * aj - kinv_col[j];
        // Off-diagonal pairs i > j (lower triangle), counted twice by symmetry (so no ½).
        for i in j + 1..n {
            let w = alpha[i] * aj - kinv_col[i];
            let xi = &xs[i * d..(i + 1) * d];
            let wk = w * k_col[i];
            g_sf += wk;
            // ∂K_ij/∂log l_p = −2 s_f² ρ'(r²) (xs_ip − xs_jp)², with −2 s_f² ρ'(r²) =
            // K_ij · (−2 ρ'/ρ): the stored value times the kernel's ratio (no second `exp`).
            let mut r2 = 0.0;
            for p in 0..d {
                let t = xi[p] - xj[p];
                let t2 = t * t;
                acc[p] = t2;
                r2 += t2;
            }
            let c = wk * K::neg2_dlog_profile(r2);
            for p in 0..d {
                grad[p] += c * acc[p];
            }
        }
    }
    // ∂K/∂log s_f² = K_f (diagonal s_f²); ∂K/∂log s_w² = s_w² I.
    grad[d] = g_sf + 0.5 * sf2 * tr_w;
    grad[d + 1] = 0.5 * sw2 * tr_w;
}

impl GaussianProcess {
    /// Condition a GP with the given hyperparameters on data.
    ///
    /// * `kind` — the kernel profile.
    /// * `hyp` — hyperparameters; `d = hyp.lengthscales.len()` is the input dimension.
    /// * `mean` — the prior mean.
    /// * `x` — training inputs, row-major n × d (`n ≥ 1`), finite.
    /// * `y` — training targets, length n, finite.
    ///
    /// Errors: [`Error::InvalidArgument`] naming `"X"`, `"y"`, or the hyperparameter;
    /// [`Error::NotPositiveDefinite`] if `K` cannot be factorized even with the largest jitter.
    pub fn new(
        kind: KernelKind,
        hyp: &Hyperparameters,
        mean: MeanFunction,
        x: &[f64],
        y: &[f64],
    ) -> Result<Self> {
        hyp.validate()?;
        if let MeanFunction::Fixed(c) = mean
            && !c.is_finite()
        {
            return Err(Error::invalid(
                "mean",
                format!("constant mean must be finite, got {c}"),
            ));
        }
        let d = hyp.dim();
        let n = check_points("X", x, d)?;
        check_targets(y, n)?;
        let kernel = Kernel::new(kind, hyp.lengthscales.clone(), hyp.signal_variance)?;
        let mut gp = GaussianProcess {
            xs: scale_points(x, kernel.inv_lengthscales()),
            kernel,
            noise_variance: hyp.noise_variance,
            mean,
            prior: None,
            d,
            x: x.to_vec(),
            y: y.to_vec(),
            l: DMatrix::zeros(0, 0),
            alpha: Vec::new(),
            mean_value: 0.0,
            jitter: 0.0,
            lml: f64::NAN,
        };
        gp.refactor()?;
        Ok(gp)
    }

    /// Condition on data with MAP (or, with `opts.prior = None`, maximum-likelihood)
    /// hyperparameters: [`GaussianProcess::new`] with `initial` followed by
    /// [`GaussianProcess::optimize_hyperparameters`]. `initial` is the first start of the
    /// optimizer (clamped into the bounds).
    pub fn fit(
        kind: KernelKind,
        initial: &Hyperparameters,
        mean: MeanFunction,
        x: &[f64],
        y: &[f64],
        opts: &FitOptions,
    ) -> Result<(Self, FitReport)> {
        GaussianProcess::fit_with_interrupt(kind, initial, mean, x, y, opts, &Never)
    }

    /// [`GaussianProcess::fit`] that polls `interrupt` during the MAP fit (see
    /// [`GaussianProcess::optimize_hyperparameters_with_interrupt`]); returns
    /// [`Error::Interrupted`] once it fires.
    pub fn fit_with_interrupt(
        kind: KernelKind,
        initial: &Hyperparameters,
        mean: MeanFunction,
        x: &[f64],
        y: &[f64],
        opts: &FitOptions,
        interrupt: &dyn Interrupt,
    ) -> Result<(Self, FitReport)> {
        let mut gp = GaussianProcess::new(kind, initial, mean, x, y)?;
        let report = gp.optimize_hyperparameters_with_interrupt(opts, interrupt)?;
        Ok((gp, report))
    }

    /// The lower triangle of `K = K_f + s_w² I` (n × n) at the current hyperparameters.
    fn training_gram(&self) -> DMatrix<f64> {
        let n = self.n();
        let mut k = DMatrix::zeros(n, n);
        gram_lower(
            self.kernel.kind(),
            self.kernel.signal_variance(),
            self.noise_variance,
            &self.xs,
            self.d,
            &mut k,
        );
        k
    }

    /// Rebuild `K`, its factor, `alpha` and the LML from the data and current hyperparameters.
    fn refactor(&mut self) -> Result<()> {
        let n = self.n();
        let k = self.training_gram();
        let mut l = DMatrix::zeros(n, n);
        self.jitter = factor_with_jitter(&k, &mut l)?;
        self.l = l;
        self.resolve();
        Ok(())
    }

    /// Recompute the mean constant, `alpha` and the LML from the current factor.
    fn resolve(&mut self) {
        let mut alpha = std::mem::take(&mut self.alpha);
        let mut u = Vec::new();
        let (c, fit) = solve_alpha(&self.l, &self.y, self.mean, &mut alpha, &mut u);
        self.alpha = alpha;
        self.mean_value = c;
        self.lml = lml_from_parts(&self.l, fit);
    }

    /// Number of training points n.
    pub fn n(&self) -> usize {
        self.y.len()
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// The kernel profile.
    pub fn kernel_kind(&self) -> KernelKind {
        self.kernel.kind()
    }

    /// The kernel (length-scales and signal variance).
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// Current hyperparameters.
    pub fn hyperparameters(&self) -> Hyperparameters {
        Hyperparameters {
            lengthscales: self.kernel.lengthscales().to_vec(),
            signal_variance: self.kernel.signal_variance(),
            noise_variance: self.noise_variance,
        }
    }

    /// Current log-hyperparameters `θ` (length d + 2).
    pub fn log_hyperparameters(&self) -> Vec<f64> {
        self.hyperparameters().to_log()
    }

    /// The prior mean function.
    pub fn mean_function(&self) -> MeanFunction {
        self.mean
    }

    /// The constant prior mean in use (output units): 0, the fixed value, or the GLS estimate.
    pub fn mean_value(&self) -> f64 {
        self.mean_value
    }

    /// Jitter added to the diagonal of `K` beyond the noise variance (output units squared);
    /// 0 unless the plain factorization failed.
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Training inputs, row-major n × d.
    pub fn x_train(&self) -> &[f64] {
        &self.x
    }

    /// Training targets, length n.
    pub fn y_train(&self) -> &[f64] {
        &self.y
    }

    /// `alpha = K⁻¹ (y − m)`, length n.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// The lower Cholesky factor `L` of `K` (n × n).
    pub fn cholesky_factor(&self) -> &DMatrix<f64> {
        &self.l
    }

    /// The hyperparameter prior used by [`GaussianProcess::log_posterior`] (set by
    /// [`GaussianProcess::set_prior`] or by fitting).
    pub fn prior(&self) -> Option<&HyperPrior> {
        self.prior.as_ref()
    }

    /// Set the hyperparameter prior used by [`GaussianProcess::log_posterior`].
    pub fn set_prior(&mut self, prior: Option<HyperPrior>) -> Result<()> {
        if let Some(p) = &prior {
            p.validate()?;
        }
        self.prior = prior;
        Ok(())
    }

    /// Replace the hyperparameters (same dimension) and refactorize (O(n³)).
    pub fn set_hyperparameters(&mut self, hyp: &Hyperparameters) -> Result<()> {
        hyp.validate()?;
        if hyp.dim() != self.d {
            return Err(Error::invalid(
                "lengthscales",
                format!("has {} entries but the data have d = {}", hyp.dim(), self.d),
            ));
        }
        let old = (self.kernel.clone(), self.noise_variance, self.xs.clone());
        self.kernel = Kernel::new(
            self.kernel.kind(),
            hyp.lengthscales.clone(),
            hyp.signal_variance,
        )?;
        self.noise_variance = hyp.noise_variance;
        self.xs = scale_points(&self.x, self.kernel.inv_lengthscales());
        if let Err(e) = self.refactor() {
            // Leave the GP as it was rather than half-updated.
            (self.kernel, self.noise_variance, self.xs) = old;
            return Err(e);
        }
        Ok(())
    }

    /// Log marginal likelihood `log p(y | X, θ)` (nats), including `−n/2 log 2π`; with
    /// [`MeanFunction::Estimated`] at the GLS constant.
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }

    /// Log prior density of the current θ (0 without a prior).
    pub fn log_prior(&self) -> f64 {
        match &self.prior {
            Some(p) => p.log_density(&self.log_hyperparameters(), None),
            None => 0.0,
        }
    }

    /// Unnormalized log posterior `LML(θ) + log p(θ)` (equal to the LML without a prior); the
    /// quantity that MAP fitting maximizes.
    pub fn log_posterior(&self) -> f64 {
        self.lml + self.log_prior()
    }

    /// Gradient of the log marginal likelihood with respect to θ (length d + 2). O(n³).
    pub fn log_marginal_likelihood_gradient(&self) -> Vec<f64> {
        let n = self.n();
        let k = self.training_gram();
        let mut linv = DMatrix::zeros(n, n);
        let mut kinv = DMatrix::zeros(n, n);
        let mut g = vec![0.0; self.d + 2];
        lml_gradient(
            self.kernel.kind(),
            self.kernel.signal_variance(),
            self.noise_variance,
            &self.xs,
            self.d,
            &k,
            &self.l,
            &self.alpha,
            &mut linv,
            &mut kinv,
            &mut g,
        );
        g
    }

    /// Gradient of [`GaussianProcess::log_posterior`] with respect to θ (length d + 2).
    pub fn log_posterior_gradient(&self) -> Vec<f64> {
        let mut g = self.log_marginal_likelihood_gradient();
        if let Some(p) = &self.prior {
            p.log_density(&self.log_hyperparameters(), Some(&mut g));
        }
        g
    }

    /// A workspace for the single-point prediction paths, sized for this GP.
    pub fn workspace(&self) -> PredictWorkspace {
        let mut ws = PredictWorkspace::default();
        ws.ensure(self.n(), self.d);
        ws
    }

    /// Predictive mean and variance of the latent `f` at many points.
    ///
    /// * `xs` — query points, row-major m × d, finite (validated).
    /// * `include_noise` — add `s_w²` to the variance (predict a noisy observation `y`).
    /// * `mean_out`, `var_out` — length m; the variance is clipped into `[0, s_f²]` (plus
    ///   `s_w²` with noise).
    ///
    /// Cost O(m n d + m n²), done in blocks of 256 points (in parallel when there are several)
    /// through `gemm`-based triangular solves.
    pub fn predict_into(
        &self,
        xs: &[f64],
        include_noise: bool,
        mean_out: &mut [f64],
        var_out: &mut [f64],
    ) -> Result<()> {
        let m = check_points("x", xs, self.d)?;
        if mean_out.len() != m || var_out.len() != m {
            return Err(Error::invalid(
                "out",
                format!(
                    "output buffers have lengths {} and {}, expected {m}",
                    mean_out.len(),
                    var_out.len()
                ),
            ));
        }
        let noise = if include_noise {
            self.noise_variance
        } else {
            0.0
        };
        let d = self.d;
        // Blocks of PREDICT_CHUNK points are independent, so they run on the rayon pool when
        // there are several; each block's arithmetic is the same either way (deterministic).
        let blocks = xs
            .chunks(PREDICT_CHUNK * d)
            .zip(mean_out.chunks_mut(PREDICT_CHUNK))
            .zip(var_out.chunks_mut(PREDICT_CHUNK));
        if m > PREDICT_CHUNK {
            blocks
                .par_bridge()
                .for_each(|((q, mu), var)| self.predict_block(q, noise, mu, var));
        } else {
            blocks.for_each(|((q, mu), var)| self.predict_block(q, noise, mu, var));
        }
        Ok(())
    }

    /// One block of [`GaussianProcess::predict_into`]: `q` holds `cnt = mu.len()` points.
    fn predict_block(&self, q: &[f64], noise: f64, mean_out: &mut [f64], var_out: &mut [f64]) {
        let n = self.n();
        let d = self.d;
        let cnt = mean_out.len();
        let sf2 = self.kernel.signal_variance();
        let il = self.kernel.inv_lengthscales();
        let mut kq = DMatrix::zeros(n, cnt);
        let mut z = vec![0.0; d];
        with_kernel!(self.kernel.kind(), K => {
            let cols = kq.as_mut_slice();
            for c in 0..cnt {
                let qc = &q[c * d..(c + 1) * d];
                for p in 0..d {
                    z[p] = qc[p] * il[p];
                }
                let col = &mut cols[c * n..(c + 1) * n];
                mean_out[c] =
                    cross_kernel::<K>(sf2, &self.xs, d, &z, self.mean_value, &self.alpha, col);
            }
        });
        linalg::solve_lower_in_place(self.l.as_view(), kq.as_view_mut());
        for (c, out) in var_out.iter_mut().enumerate() {
            let vv: f64 = kq.column(c).iter().map(|v| v * v).sum();
            *out = (sf2 - vv).clamp(0.0, sf2) + noise;
        }
    }

    /// Predictive mean and latent variance at `m` points, for an inner loop that evaluates many
    /// candidates at once (the DIRECT stage of the acquisition search): unvalidated (the points
    /// must be finite), allocation-free once `ws` has grown, and O(m n d + m n²) with the
    /// triangular solves blocked through `gemm` for all `m` points together (see
    /// `linalg::solve_lower_multi`). Large batches on large GPs are split into chunks of 64
    /// points that run on the rayon pool; each point's arithmetic is the same either way.
    ///
    /// * `xs` — row-major m × d query points (same units as the training inputs).
    /// * `mean_out`, `var_out` — length m; the variance is clipped into `[0, s_f²]`.
    ///
    /// Agrees with [`GaussianProcess::predict_one`] to rounding. Panics if the lengths disagree
    /// (a programming error).
    pub fn predict_batch(
        &self,
        xs: &[f64],
        ws: &mut BatchWorkspace,
        mean_out: &mut [f64],
        var_out: &mut [f64],
    ) {
        let (n, d, m) = (self.n(), self.d, mean_out.len());
        assert!(
            xs.len() == m * d && var_out.len() == m,
            "predict_batch: buffers have the wrong length"
        );
        if m == 0 {
            return;
        }
        if ws.kq.len() < n * m {
            ws.kq.resize(n * m, 0.0);
        }
        let chunks = m.div_ceil(BATCH_COLS);
        if ws.scratch.len() < chunks {
            ws.scratch.resize_with(chunks, BatchScratch::default);
        }
        let kq = &mut ws.kq[..n * m];
        let scratch = &mut ws.scratch[..chunks];
        if chunks > 1 && n >= BATCH_PAR_MIN_N {
            kq.par_chunks_mut(n * BATCH_COLS)
                .zip(mean_out.par_chunks_mut(BATCH_COLS))
                .zip(var_out.par_chunks_mut(BATCH_COLS))
                .zip(xs.par_chunks(BATCH_COLS * d))
                .zip(scratch.par_iter_mut())
                .for_each(|((((k, mu), var), q), s)| self.batch_chunk(q, k, mu, var, s));
        } else {
            for ((((k, mu), var), q), s) in kq
                .chunks_mut(n * BATCH_COLS)
                .zip(mean_out.chunks_mut(BATCH_COLS))
                .zip(var_out.chunks_mut(BATCH_COLS))
                .zip(xs.chunks(BATCH_COLS * d))
                .zip(scratch.iter_mut())
            {
                self.batch_chunk(q, k, mu, var, s);
            }
        }
    }

    /// One chunk of [`GaussianProcess::predict_batch`]: `q` holds `mu.len()` points.
    fn batch_chunk(
        &self,
        q: &[f64],
        kq: &mut [f64],
        mean_out: &mut [f64],
        var_out: &mut [f64],
        s: &mut BatchScratch,
    ) {
        let (n, d, cnt) = (self.n(), self.d, mean_out.len());
        let sf2 = self.kernel.signal_variance();
        let il = self.kernel.inv_lengthscales();
        s.z.resize(d, 0.0);
        with_kernel!(self.kernel.kind(), K => {
            for c in 0..cnt {
                for p in 0..d {
                    s.z[p] = q[c * d + p] * il[p];
                }
                let col = &mut kq[c * n..(c + 1) * n];
                mean_out[c] =
                    cross_kernel::<K>(sf2, &self.xs, d, &s.z, self.mean_value, &self.alpha, col);
            }
        });
        linalg::solve_lower_multi(&self.l, &mut kq[..n * cnt], cnt, &mut s.top);
        for (c, out) in var_out.iter_mut().enumerate() {
            let col = &kq[c * n..(c + 1) * n];
            let vv = linalg::dot(col, col);
            *out = (sf2 - vv).clamp(0.0, sf2);
        }
    }

    /// Predictive mean alone at one point `x` (length d): O(n d), no triangular solve (use it
    /// where the variance is not needed, e.g. to rank the training points by posterior mean).
    /// Allocation-free given a workspace from [`GaussianProcess::workspace`]. Panics if
    /// `x.len() != d`.
    pub fn predict_mean(&self, x: &[f64], ws: &mut PredictWorkspace) -> f64 {
        self.kstar(x, ws, false)
    }

    /// Allocating convenience form of [`GaussianProcess::predict_into`]: returns
    /// `(mean, variance)`, each of length m.
    pub fn predict(&self, xs: &[f64], include_noise: bool) -> Result<(Vec<f64>, Vec<f64>)> {
        let m = check_points("x", xs, self.d)?;
        let mut mu = vec![0.0; m];
        let mut var = vec![0.0; m];
        self.predict_into(xs, include_noise, &mut mu, &mut var)?;
        Ok((mu, var))
    }

    /// Fill `ws.k` with `k_*`, `ws.g` with `2 s_f² ρ'(r²)` and `ws.z` with the scaled point;
    /// return the predictive mean.
    #[inline]
    fn kstar(&self, x: &[f64], ws: &mut PredictWorkspace, need_grad: bool) -> f64 {
        let n = self.n();
        let d = self.d;
        assert_eq!(x.len(), d, "query point has the wrong dimension");
        ws.ensure(n, d);
        let il = self.kernel.inv_lengthscales();
        for p in 0..d {
            ws.z[p] = x[p] * il[p];
        }
        let sf2 = self.kernel.signal_variance();
        with_kernel!(self.kernel.kind(), K => {
            if need_grad {
                let mut mu = self.mean_value;
                for j in 0..n {
                    let r2 = sq_dist(&self.xs[j * d..(j + 1) * d], &ws.z);
                    let (rho, drho) = K::profile_and_derivative(r2);
                    ws.g[j] = 2.0 * sf2 * drho;
                    let kv = sf2 * rho;
                    ws.k[j] = kv;
                    mu += kv * self.alpha[j];
                }
                mu
            } else {
                cross_kernel::<K>(sf2, &self.xs, d, &ws.z, self.mean_value, &self.alpha, &mut ws.k)
            }
        })
    }

    /// Predictive mean and latent variance at one point `x` (length d), allocation-free.
    /// Panics if `x.len() != d` (a programming error; validate untrusted input first).
    pub fn predict_one(&self, x: &[f64], ws: &mut PredictWorkspace) -> (f64, f64) {
        let mu = self.kstar(x, ws, false);
        linalg::solve_lower_vec(&self.l, &mut ws.k);
        let sf2 = self.kernel.signal_variance();
        let vv = linalg::dot(&ws.k, &ws.k);
        (mu, (sf2 - vv).clamp(0.0, sf2))
    }

    /// Predictive mean `μ(x)` and latent variance `σ²(x)` at one point `x` (length d), and their
    /// gradients with respect to `x`, written to `dmu` and `dvar` (length d each).
    /// Allocation-free given a workspace from [`GaussianProcess::workspace`]; O(n² + n d).
    ///
    /// `∂μ/∂x = (∂k_*/∂x)ᵀ alpha`, `∂σ²/∂x = −2 (∂k_*/∂x)ᵀ K⁻¹ k_*`. Where the variance is
    /// clipped at 0 its gradient is reported as 0. Panics on wrong lengths (a programming error).
    pub fn predict_with_grad(
        &self,
        x: &[f64],
        ws: &mut PredictWorkspace,
        dmu: &mut [f64],
        dvar: &mut [f64],
    ) -> (f64, f64) {
        let d = self.d;
        assert!(
            dmu.len() == d && dvar.len() == d,
            "gradient buffers have the wrong length"
        );
        let mu = self.kstar(x, ws, true);
        let sf2 = self.kernel.signal_variance();
        linalg::solve_lower_vec(&self.l, &mut ws.k);
        let vv = linalg::dot(&ws.k, &ws.k);
        let raw = sf2 - vv;
        let var = raw.clamp(0.0, sf2);
        // ws.k ← β = K⁻¹ k_* = L⁻ᵀ v
        linalg::solve_lower_t_vec_fast(&self.l, &mut ws.k);
        dmu.iter_mut().for_each(|v| *v = 0.0);
        dvar.iter_mut().for_each(|v| *v = 0.0);
        let n = self.n();
        for j in 0..n {
            let xj = &self.xs[j * d..(j + 1) * d];
            let a = self.alpha[j] * ws.g[j];
            let b = -2.0 * ws.k[j] * ws.g[j];
            for p in 0..d {
                let t = ws.z[p] - xj[p];
                dmu[p] += a * t;
                dvar[p] += b * t;
            }
        }
        // ∂r²/∂x_p = 2 (z_p − xs_jp) / l_p; the 2 is inside g.
        let il = self.kernel.inv_lengthscales();
        let clipped = raw <= 0.0;
        for p in 0..d {
            dmu[p] *= il[p];
            dvar[p] = if clipped { 0.0 } else { dvar[p] * il[p] };
        }
        (mu, var)
    }

    /// Add one observation `(x, y)` (x of length d, finite) with the hyperparameters fixed,
    /// extending the Cholesky factor in O(n²): the new row `l` solves `L l = k(X, x)` and the
    /// new diagonal is `√(s_f² + s_w² + jitter − lᵀl)`. The current jitter is kept, so the result
    /// equals a full refactorization of the enlarged `K` with that jitter. If the new pivot is
    /// not positive (e.g. a duplicate input with tiny noise) the GP is refactorized from scratch
    /// with the jitter ladder (O(n³)).
    pub fn add_observation(&mut self, x: &[f64], y: f64) -> Result<()> {
        if x.len() != self.d {
            return Err(Error::invalid(
                "x",
                format!("has {} values, expected d = {}", x.len(), self.d),
            ));
        }
        check_points("x", x, self.d)?;
        if !y.is_finite() {
            return Err(Error::invalid("y", format!("must be finite, got {y}")));
        }
        let n = self.n();
        let d = self.d;
        let z = scale_points(x, self.kernel.inv_lengthscales());
        let sf2 = self.kernel.signal_variance();
        let mut row: Vec<f64> = with_kernel!(self.kernel.kind(), K => (0..n)
            .map(|j| sf2 * K::profile(sq_dist(&self.xs[j * d..(j + 1) * d], &z)))
            .collect());
        linalg::solve_lower_vec(&self.l, &mut row);
        let knn = sf2 + self.noise_variance + self.jitter;
        let piv = knn - row.iter().map(|v| v * v).sum::<f64>();
        // Same pivot floor as the full factorization (relative to the jitter-free diagonal).
        let mean_diag = sf2 + self.noise_variance;
        self.x.extend_from_slice(x);
        self.xs.extend_from_slice(&z);
        self.y.push(y);
        if piv.is_finite() && piv > PIVOT_RTOL * mean_diag {
            let l = std::mem::replace(&mut self.l, DMatrix::zeros(0, 0));
            let mut l = l.resize(n + 1, n + 1, 0.0);
            for (j, v) in row.iter().enumerate() {
                l[(n, j)] = *v;
            }
            l[(n, n)] = piv.sqrt();
            self.l = l;
            self.resolve();
            Ok(())
        } else if let Err(e) = self.refactor() {
            self.x.truncate(n * d);
            self.xs.truncate(n * d);
            self.y.truncate(n);
            Err(e)
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batched path (blocked solves, chunks, parallel split) agrees with the one-point
    /// path, across the block size (128) and the chunk/parallel thresholds.
    #[test]
    fn predict_batch_matches_predict_one() {
        use crate::rng::Rng;
        let d = 3;
        for &n in &[1usize, 40, 130, 300] {
            let mut rng = Rng::new(n as u64);
            let x: Vec<f64> = (0..n * d).map(|_| rng.uniform()).collect();
            let y: Vec<f64> = x
                .chunks_exact(d)
                .map(|r| (5.0 * r[0]).sin() + r[1])
                .collect();
            let hyp = Hyperparameters::isotropic(d, 0.3, 1.5, 1e-4);
            let gp =
                GaussianProcess::new(KernelKind::Matern52, &hyp, MeanFunction::Estimated, &x, &y)
                    .unwrap();
            let mut bws = BatchWorkspace::default();
            let mut ws = gp.workspace();
            for &m in &[1usize, 7, 64, 65, 200] {
                let q: Vec<f64> = (0..m * d).map(|_| rng.uniform()).collect();
                let (mut mu, mut var) = (vec![0.0; m], vec![0.0; m]);
                gp.predict_batch(&q, &mut bws, &mut mu, &mut var);
                for (i, p) in q.chunks_exact(d).enumerate() {
                    let (m1, v1) = gp.predict_one(p, &mut ws);
                    assert!(
                        (mu[i] - m1).abs() < 1e-10,
                        "n={n} m={m} mean {} vs {m1}",
                        mu[i]
                    );
                    assert!(
                        (var[i] - v1).abs() < 1e-10,
                        "n={n} m={m} var {} vs {v1}",
                        var[i]
                    );
                    assert_eq!(gp.predict_mean(p, &mut ws), m1);
                }
            }
        }
    }

    #[test]
    fn indefinite_matrix_exhausts_the_jitter_ladder() {
        // Eigenvalues 3 and -1: no jitter up to 1e-2 · mean diagonal can fix it.
        let k = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let mut l = DMatrix::zeros(2, 2);
        match factor_with_jitter(&k, &mut l) {
            Err(Error::NotPositiveDefinite { max_jitter }) => {
                assert!((max_jitter - 1e-2).abs() < 1e-15)
            }
            other => panic!("expected NotPositiveDefinite, got {other:?}"),
        }
        // Singular (rank one) but PSD: fixed by a small jitter.
        let k = DMatrix::from_element(3, 3, 1.0);
        let j = factor_with_jitter(&k, &mut l.resize(3, 3, 0.0)).unwrap();
        assert!(j > 0.0 && j <= 1e-2);
    }
}
