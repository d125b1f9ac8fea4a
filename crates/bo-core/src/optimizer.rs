//! The Bayesian optimizer of the paper's Algorithm 1, as an ask/tell state machine.
//!
//! * Inputs are scaled to the unit cube and outputs transformed ([`crate::transform`]) before
//!   the GP sees them; everything the caller sees is in the user's units.
//! * Line 3 (train a model): the GP's hyperparameters are re-estimated by MAP after every
//!   observation by default, warm-started from the previous fit; for long runs the schedule
//!   can thin as the data grow ([`OptimizerConfig::refit_every`],
//!   [`OptimizerConfig::refit_growth`]), and in between observations extend the Cholesky
//!   factor in O(n²) with the hyperparameters kept.
//! * Lines 5–6 (acquisition and its optimum): the acquisition (GP-UCB by default) is minimized
//!   over the unit cube by the acquisition optimizer [`crate::acqopt::AcquisitionOptimizer`]:
//!   DIRECT (each iteration's candidates evaluated in one batch), then L-BFGS-B with analytic
//!   gradients from the best DIRECT points (paper Section 2.4), the starts in parallel.
//! * Long work can be cancelled: [`Optimizer::ask_with_interrupt`] polls a
//!   [`crate::cancel::Interrupt`] in the refit and the acquisition search.
//! * The recommendation is the evaluated point with the lowest posterior mean, not the luckiest
//!   observation: under noise the latter is biased low.
//!
//! Every random choice comes from `Rng::from_stream(seed, stream)` with a stream that depends
//! only on the number of observations, so a run resumed from its journal makes the same
//! choices as an uninterrupted one.

use crate::acqopt::{AcquisitionOptimizer, DuplicateFilter, GpAcquisition};
use crate::acquisition::{AcqContext, Acquisition};
use crate::cancel::{Interrupt, Never, check};
use crate::design::Design;
use crate::error::{Error, Result};
use crate::fall::{self, FallAware, FallConfig};
use crate::gp::classifier::GpClassifier;
use crate::gp::{
    FitOptions, GaussianProcess, HyperBounds, HyperPrior, Hyperparameters, LogNormalPrior,
    MeanFunction,
};
use crate::kernel::KernelKind;
use crate::lbfgs::LbfgsOptions;
use crate::rng::Rng;
use crate::transform::{FittedTransform, OutputTransform};

/// Default [`OptimizerConfig::refit_growth`]: 0, a refit at every observation (with the
/// default `refit_every = 1`). Measured on the 8-D stochastic LQR with the default settings
/// (BENCHMARKS.md, "Thinning the refits", 20 runs): mean regret 0.250 refitting at every step
/// against 0.284 with 0.02 and 0.317 with 0.05, while the median step of a 200-evaluation run
/// costs 15–18 ms either way (7–9 ms with 0.02–0.05): sample efficiency decides.
pub const DEFAULT_REFIT_GROWTH: f64 = 0.0;

/// Default [`OptimizerConfig::min_noise_variance`]: 1e-6 in standardized output units.
pub const DEFAULT_MIN_NOISE_VARIANCE: f64 = 1e-6;

/// A [`OptimizerConfig::min_noise_variance`] at or below this declares the objective
/// deterministic: [`Optimizer::recommend`] then returns the best *observed* point (an
/// observation is the truth, nothing to average) and [`OutputTransform::Auto`] always uses
/// the log-log tail (its squeeze hurts only by skewing noise; docs/design/output-transform.md,
/// "Deterministic objectives").
pub const DETERMINISTIC_NOISE_VARIANCE: f64 = 1e-10;

/// Length-scale prior of the MAP fit when the noise is estimated (the objective is not
/// declared deterministic) and [`OptimizerConfig::lengthscale_prior`] is `None`: `log l ~
/// N(log 0.3, 0.5²)` in unit-cube units, 95 % prior range 0.11–0.80.
///
/// Why narrower than [`HyperPrior::default`]'s `N(log 0.5, 1²)`: with the noise variance free,
/// the MAP fit can explain the variation along an input as noise and give that input a
/// length-scale of 1–3 box widths, and GP-UCB then stops searching along it (noisy
/// Hartmann-6, seeds 0–3: 1–4 of the 6 inputs at 1.05–2.7 after 200 evaluations;
/// docs/design/priors.md, "The length-scale prior"). Under this prior a length-scale of one
/// box width costs 2.9 nats of log prior against the median (0.24 under the wide one), 2.7
/// widths 9.6 nats (1.4).
/// Measured over 30 seeds against the wide prior: noisy Hartmann-6 median regret 0.089 vs
/// 0.282 (runs above 0.5: 4 vs 12; below 0.1: 15 vs 3), the
/// 8-D stochastic LQR 0.032 vs 0.045, noisy Six-hump camel and Hartmann-3 level or better,
/// noisy Branin and Goldstein-Price worse (0.106 vs 0.078, 32 vs 27). A deterministic
/// objective keeps the wide prior (its model cannot trade signal for noise, and its rows in
/// BENCHMARKS.md were measured with it).
pub const NOISY_LENGTHSCALE_PRIOR: LogNormalPrior = LogNormalPrior {
    mean: -1.203_972_804_325_936_1, // ln 0.3 (f64), as `LogNormalPrior::with_median(0.3, 0.5)`
    std: 0.5,
};

/// A noise-variance prior for [`OptimizerConfig::noise_prior`] when the user knows the
/// measurement noise is small: `log s_w² ~ N(log 1e-3, 0.5²)` in standardized output units
/// (after the output transform), 95 % prior range 3.8e-4–2.7e-3, a noise std of 2–5 % of the
/// output's spread (Python: `noise_prior="low"`).
///
/// Why it is not the default: it holds the noise estimate near 1e-3 against the data. With
/// noise std 0.3 or 0.6 on a 2-D signal of std 0.8, after 25 points the MAP noise variance
/// stayed at 1e-3–6e-3 in all of 10 seeds (the default prior `N(log 1e-2, 2²)`: 0.05–0.17
/// and 0.16–0.44); after 100 points it recovered at std 0.3 but stayed below 3e-3 in 7 of
/// 10 seeds at std 0.6. The model then interpolates the noise. Where the noise really is
/// small it keeps the fit from calling structure noise: over 30 seeds of the peers protocol
/// (noise std 5 % of the function's median above its minimum; docs/design/priors.md, "The
/// noise prior") noisy Rastrigin-4 ended at a median regret of 7.6 against the default's 17.3
/// (lower in 26 of 30 seeds), noisy Branin at 0.032 against 0.106.
pub const LOW_NOISE_PRIOR: LogNormalPrior = LogNormalPrior {
    mean: -6.907_755_278_982_137, // ln 1e-3 (f64), as `LogNormalPrior::with_median(1e-3, 0.5)`
    std: 0.5,
};

/// Budgets of the acquisition optimizer (DIRECT, then L-BFGS-B).
#[derive(Debug, Clone, PartialEq)]
pub struct InnerOptions {
    /// DIRECT evaluations per input dimension (default 250: 2,000 in 8-D).
    pub direct_evals_per_dim: usize,
    /// How many of the best DIRECT points (plus the best observed point) L-BFGS-B refines
    /// (default 5).
    pub lbfgs_starts: usize,
    /// L-BFGS-B iteration limit per start (default 100).
    pub lbfgs_max_iter: usize,
}

impl Default for InnerOptions {
    fn default() -> Self {
        InnerOptions {
            direct_evals_per_dim: 250,
            lbfgs_starts: 5,
            lbfgs_max_iter: 100,
        }
    }
}

/// Configuration of an [`Optimizer`]. `Default` is the paper's set-up except for the box,
/// which the caller must give.
#[derive(Debug, Clone)]
pub struct OptimizerConfig {
    /// Search box in user units, `(lo, hi)` per dimension, `lo < hi`, finite.
    pub bounds: Vec<(f64, f64)>,
    /// The acquisition (default GP-UCB with delta = 0.1).
    pub acquisition: Acquisition,
    /// Number of initial-design points handed out before the model is used (default `d + 1`
    /// when built with [`OptimizerConfig::new`]).
    pub n_init: usize,
    /// Initial design (default uniform random, the paper's).
    pub design: Design,
    /// Seed of every random choice.
    pub seed: u64,
    /// GP kernel (default SE-ARD, the paper's).
    pub kernel: KernelKind,
    /// Hyperparameter prior for MAP (default [`HyperPrior::default`]); `None` = maximum likelihood.
    /// Its `lengthscale` component is used only for a deterministic objective or when
    /// [`OptimizerConfig::lengthscale_prior`] says so.
    pub prior: Option<HyperPrior>,
    /// Prior on every log length-scale (unit-cube units), replacing `prior.lengthscale`.
    /// `None` (default): [`NOISY_LENGTHSCALE_PRIOR`] when the noise is estimated, and
    /// `prior.lengthscale` when the objective is declared deterministic
    /// (`min_noise_variance <= DETERMINISTIC_NOISE_VARIANCE`). Ignored when `prior` is `None`.
    pub lengthscale_prior: Option<LogNormalPrior>,
    /// Prior on the log noise variance (standardized output units), replacing
    /// `prior.noise_variance` (e.g. [`LOW_NOISE_PRIOR`] when the noise is known to be small).
    /// `None` (default): `prior.noise_variance`. Ignored when `prior` is `None`.
    pub noise_prior: Option<LogNormalPrior>,
    /// Random restarts of the MAP fit in addition to the warm start, at a *full* refit
    /// (default 4). The MAP problem has local optima (e.g. a short length-scale that explains
    /// everything as signal vs. a long one that calls it noise); restarts drawn from the prior
    /// find the better one, and the warm start keeps it cheap in between.
    pub restarts: usize,
    /// Every `full_refit_every`-th refit (and the first) uses the random restarts; the others
    /// start only from the previous optimum (default 5).
    pub full_refit_every: usize,
    /// Re-estimate the hyperparameters at most every `refit_every` observations (default 1;
    /// see `refit_growth` for the default schedule).
    pub refit_every: usize,
    /// Also wait until the data have grown by this fraction since the last fit: a refit is due
    /// once `n - n_fit >= max(refit_every, ceil(refit_growth * n_fit))` (finite, >= 0; default
    /// [`DEFAULT_REFIT_GROWTH`] = 0: `refit_every` alone decides). With 0.05 the
    /// hyperparameters are re-estimated every observation up to n = 20, every 5 at n = 100
    /// and every 50 at n = 1000: for large data sets, where one more point barely moves the
    /// MAP estimate and an O(n³) refit at every step would dominate the cost of an `ask`
    /// (measured: 0.67 s amortized per ask at n = 2,000 in 8-D, against 6.9 s refitting every
    /// step). On noisy problems with few hundred evaluations it costs sample efficiency (see
    /// [`DEFAULT_REFIT_GROWTH`]).
    pub refit_growth: f64,
    /// L-BFGS-B iteration limit of the MAP refits that start only from the previous optimum
    /// (default 0 = no limit beyond the optimizer's own). A warm start is already close to the
    /// optimum after one new observation, so a few quasi-Newton steps recover nearly all of
    /// the log posterior; full refits (with restarts) always run to convergence.
    pub warm_refit_max_iter: usize,
    /// Lower bound of the MAP noise variance, in standardized output units (variance of the
    /// transformed observations = 1; default [`DEFAULT_MIN_NOISE_VARIANCE`] = 1e-6). The
    /// default keeps a noise floor of 0.1 % of the output's standard deviation, safe for
    /// measured (noisy) objectives; a deterministic objective (a simulation without noise,
    /// an analytic function) can use 1e-14 so the model may interpolate and the search
    /// refine the optimum to many digits (BENCHMARKS.md, "Test functions and the noisy LQR").
    pub min_noise_variance: f64,
    /// Output transform (default [`OutputTransform::Auto`]).
    pub output_transform: OutputTransform,
    /// Acquisition-optimizer budgets.
    pub inner: InnerOptions,
    /// The fall model and how it shapes the search and the recommendation (default: none;
    /// [`crate::fall`]).
    pub fall: FallConfig,
    /// Points (user units, each of length d, inside the box) known to be safe, e.g. gaits
    /// known to walk: handed out first, before the initial design (default none).
    pub safe_points: Vec<Vec<f64>>,
}

impl OptimizerConfig {
    /// The default configuration for a box.
    pub fn new(bounds: Vec<(f64, f64)>) -> Self {
        let d = bounds.len();
        OptimizerConfig {
            bounds,
            acquisition: Acquisition::default(),
            n_init: d + 1,
            design: Design::Uniform,
            seed: 0,
            kernel: KernelKind::SeArd,
            prior: Some(HyperPrior::default()),
            lengthscale_prior: None,
            noise_prior: None,
            restarts: 4,
            full_refit_every: 5,
            refit_every: 1,
            refit_growth: DEFAULT_REFIT_GROWTH,
            warm_refit_max_iter: 0,
            min_noise_variance: DEFAULT_MIN_NOISE_VARIANCE,
            output_transform: OutputTransform::default(),
            inner: InnerOptions::default(),
            fall: FallConfig::default(),
            safe_points: Vec::new(),
        }
    }

    fn validate(&self) -> Result<()> {
        if self.bounds.is_empty() {
            return Err(Error::invalid(
                "bounds",
                "need at least one (lo, hi) pair, got none",
            ));
        }
        for (i, &(lo, hi)) in self.bounds.iter().enumerate() {
            if !lo.is_finite() || !hi.is_finite() {
                return Err(Error::invalid(
                    "bounds",
                    format!("dimension {i} has a non-finite bound ({lo}, {hi})"),
                ));
            }
            if lo >= hi {
                return Err(Error::invalid(
                    "bounds",
                    format!("dimension {i} needs lo < hi, got ({lo}, {hi})"),
                ));
            }
        }
        if self.refit_every == 0 {
            return Err(Error::invalid("refit_every", "must be >= 1, got 0"));
        }
        if !(self.refit_growth.is_finite() && self.refit_growth >= 0.0) {
            return Err(Error::invalid(
                "refit_growth",
                format!("must be finite and >= 0, got {}", self.refit_growth),
            ));
        }
        if self.full_refit_every == 0 {
            return Err(Error::invalid("full_refit_every", "must be >= 1, got 0"));
        }
        let hi = HyperBounds::default().noise_variance.1;
        if !(self.min_noise_variance > 0.0 && self.min_noise_variance < hi) {
            return Err(Error::invalid(
                "min_noise_variance",
                format!("must be > 0 and < {hi}, got {}", self.min_noise_variance),
            ));
        }
        if self.inner.direct_evals_per_dim == 0 {
            return Err(Error::invalid(
                "direct_evals_per_dim",
                "must be >= 1, got 0",
            ));
        }
        self.acquisition.validate()?;
        if let Some(p) = &self.prior {
            p.validate()?;
        }
        if let Some(l) = &self.lengthscale_prior {
            l.validate("lengthscale_prior")?;
        }
        if let Some(w) = &self.noise_prior {
            w.validate("noise_prior")?;
        }
        self.fall.validate()?;
        let d = self.bounds.len();
        for (i, p) in self.safe_points.iter().enumerate() {
            let bad = |why: String| Err(Error::invalid("safe_points", format!("point {i}: {why}")));
            if p.len() != d {
                return bad(format!(
                    "need {d} values (the dimension of bounds), got {}",
                    p.len()
                ));
            }
            for (j, (&v, &(lo, hi))) in p.iter().zip(&self.bounds).enumerate() {
                if !(v.is_finite() && v >= lo && v <= hi) {
                    return bad(format!(
                        "component {j} = {v} lies outside the bounds ({lo}, {hi})"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Where a suggested point came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The initial design (Algorithm 1 before the model is used).
    Init,
    /// The acquisition optimum.
    Bo,
}

impl Source {
    /// `"init"` or `"bo"`, as written in the journal.
    pub fn name(self) -> &'static str {
        match self {
            Source::Init => "init",
            Source::Bo => "bo",
        }
    }
}

/// A suggestion from [`Optimizer::ask`].
#[derive(Debug, Clone, PartialEq)]
pub struct Suggestion {
    /// The point, user units (length d).
    pub x: Vec<f64>,
    /// Initial design or acquisition optimum.
    pub source: Source,
    /// The UCB weight used (`None` for the initial design and for EI/PI).
    pub kappa: Option<f64>,
    /// Posterior mean of the objective at `x` before evaluating it (user units; NaN for the
    /// initial design when there is no model yet).
    pub mean: f64,
    /// Posterior std of the latent objective at `x` (user units; NaN without a model).
    pub std: f64,
    /// Acquisition value at `x` (model units; NaN for the initial design).
    pub acquisition: f64,
    /// Central 95% interval of the latent objective at `x` (user units): the model-space
    /// interval `mu ± 1.96 sigma` mapped through the inverse output transform, so it is exact
    /// for the model (and asymmetric where the transform is nonlinear), unlike `mean ±
    /// 1.96 std`. NaN without a model.
    pub band95: (f64, f64),
    /// `P(fall | x)` of the fall model ([`crate::fall`]); `None` without one.
    pub p_fall: Option<f64>,
}

/// The recommendation: the evaluated point with the lowest posterior mean.
#[derive(Debug, Clone, PartialEq)]
pub struct Recommendation {
    /// The point, user units.
    pub x: Vec<f64>,
    /// Posterior mean there (user units).
    pub mean: f64,
    /// Posterior std of the latent objective there (user units).
    pub std: f64,
    /// Index of the point among the observations.
    pub index: usize,
    /// `P(fall | x)` of the fall model there; `None` without one.
    pub p_fall: Option<f64>,
}

/// The state that a journal needs to resume a run exactly: the hyperparameters of the last
/// fit and how many observations it used.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizerState {
    /// `[log l_1..log l_d, log s_f^2, log s_w^2]` of the last MAP fit (model units).
    pub log_hyperparameters: Vec<f64>,
    /// Number of observations the last MAP fit (and the output transform) used.
    pub n_fit: usize,
    /// Number of MAP refits so far.
    pub n_refits: usize,
}

/// Ask/tell Bayesian optimizer. See the module docs.
#[derive(Debug, Clone)]
pub struct Optimizer {
    cfg: OptimizerConfig,
    d: usize,
    lo: Vec<f64>,
    width: Vec<f64>,
    init_points: Vec<Vec<f64>>,
    init_used: usize,
    /// Observations, unit cube, row-major n × d.
    xu: Vec<f64>,
    /// Observed values, user units.
    y: Vec<f64>,
    gp: Option<GaussianProcess>,
    transform: FittedTransform,
    /// Number of observations in `gp` (<= n).
    n_in_gp: usize,
    /// Number of observations at the last MAP fit (transform fitted on those).
    n_fit: usize,
    /// Number of MAP refits so far (decides which ones restart).
    n_refits: usize,
    warm: Option<Vec<f64>>,
    /// Fall data (unit cube, row-major, with falls and runs per point), set by the caller
    /// before each ask ([`Optimizer::set_fall_data`]).
    fall_xu: Vec<f64>,
    fall_k: Vec<u32>,
    fall_m: Vec<u32>,
    /// The fall model fitted on exactly the fall data above.
    classifier: Option<GpClassifier>,
    classifier_current: bool,
}

/// Two-sided 95% standard normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// From this many training points on, the L-BFGS-B starts of the acquisition search run in
/// parallel (below, one start takes well under a millisecond and the pool overhead dominates).
const PAR_LBFGS_MIN_N: usize = 100;

const STREAM_DESIGN: u64 = 0x1000_0000;
const STREAM_FIT: u64 = 0x2000_0000;
const STREAM_RANDOM: u64 = 0x3000_0000;
const STREAM_DUPLICATE: u64 = 0x4000_0000;

/// With a deterministic objective, a candidate closer than this to an evaluated point (or a
/// pending one), in length-scale units (`sqrt(sum(((u - x_i) / l_i)^2))`), is taken only if
/// its posterior mean improves on the incumbent; otherwise the next-best candidate is
/// ([`crate::acqopt::DuplicateFilter`]). Why: that close to noise-free data the predictive std
/// is too small (and too much round-off) to justify a trial by optimism, and the
/// acquisition's minimum can then sit on an evaluated point, so the search would spend its
/// trials re-evaluating one point; the predicted-improvement exception keeps the fine
/// convergence next to the best point, which a plain exclusion at this radius loses. The
/// measurements are in docs/design/deterministic-objectives.md, "Why the duplicate rule".
pub const DUPLICATE_SCALED_DISTANCE: f64 = 1e-3;

impl Optimizer {
    /// A new optimizer; draws the initial design from `cfg.seed`.
    pub fn new(cfg: OptimizerConfig) -> Result<Self> {
        cfg.validate()?;
        let d = cfg.bounds.len();
        let lo: Vec<f64> = cfg.bounds.iter().map(|b| b.0).collect();
        let width: Vec<f64> = cfg.bounds.iter().map(|b| b.1 - b.0).collect();
        let mut opt = Optimizer {
            transform: FittedTransform::identity(cfg.output_transform),
            d,
            lo,
            width,
            init_points: Vec::new(),
            init_used: 0,
            xu: Vec::new(),
            y: Vec::new(),
            gp: None,
            n_in_gp: 0,
            n_fit: 0,
            n_refits: 0,
            warm: None,
            fall_xu: Vec::new(),
            fall_k: Vec::new(),
            fall_m: Vec::new(),
            classifier: None,
            classifier_current: true,
            cfg,
        };
        opt.draw_design()?;
        Ok(opt)
    }

    fn draw_design(&mut self) -> Result<()> {
        let safe: Vec<Vec<f64>> = self
            .cfg
            .safe_points
            .iter()
            .map(|p| self.to_unit(p))
            .collect();
        let design = if self.cfg.n_init == 0 {
            Vec::new()
        } else {
            let mut rng = Rng::from_stream(self.cfg.seed, STREAM_DESIGN);
            self.cfg.design.sample(self.cfg.n_init, self.d, &mut rng)?
        };
        self.init_points = safe.into_iter().chain(design).collect();
        Ok(())
    }

    /// The fall data the fall model is fitted on: points `x` (user units, row-major n × d,
    /// inside the box), of whose `runs[i] >= 1` runs `falls[i]` fell. Replaces the previous
    /// data; the model is refitted at the next use if they changed.
    pub fn set_fall_data(&mut self, x: &[f64], falls: &[u32], runs: &[u32]) -> Result<()> {
        let n = falls.len();
        if x.len() != n * self.d || runs.len() != n {
            return Err(Error::invalid(
                "falls",
                format!(
                    "need n x d = {n} x {} points and {n} run counts, got {} values and {} counts",
                    self.d,
                    x.len(),
                    runs.len()
                ),
            ));
        }
        for (i, (&k, &m)) in falls.iter().zip(runs).enumerate() {
            if m == 0 || k > m {
                return Err(Error::invalid(
                    "falls",
                    format!("trial {i}: need 0 <= falls <= runs and runs >= 1, got {k} of {m}"),
                ));
            }
        }
        let mut xu = Vec::with_capacity(x.len());
        for p in x.chunks_exact(self.d) {
            self.check_point("falls", p)?;
            xu.extend(self.to_unit(p));
        }
        if xu != self.fall_xu || falls != self.fall_k.as_slice() || runs != self.fall_m.as_slice() {
            self.fall_xu = xu;
            self.fall_k = falls.to_vec();
            self.fall_m = runs.to_vec();
            self.classifier_current = false;
        }
        Ok(())
    }

    /// The fall model on the current fall data (fitted if needed); `None` without a link or
    /// without fall data.
    pub fn fall_model(&mut self) -> Result<Option<&GpClassifier>> {
        if !self.classifier_current {
            self.classifier = fall::fit(
                &self.cfg.fall,
                self.cfg.kernel,
                &self.fall_xu,
                &self.fall_k,
                &self.fall_m,
                self.d,
                self.cfg.seed,
            )?;
            self.classifier_current = true;
        }
        Ok(self.classifier.as_ref())
    }

    /// [`Optimizer::fall_model`] polling `interrupt` before and after a refit of the fall
    /// model (the classifier's own fit does not poll). A fit that completed stays cached even
    /// if the interrupt fires after it: it is the fit the next call would make.
    fn fall_model_with(&mut self, interrupt: &dyn Interrupt) -> Result<Option<&GpClassifier>> {
        if !self.classifier_current {
            check(interrupt)?;
            self.fall_model()?;
            check(interrupt)?;
        }
        Ok(self.classifier.as_ref())
    }

    /// `P(fall | x)` at points `x` (user units, row-major m × d); NaN without a fall model.
    pub fn fall_probability(&mut self, x: &[f64]) -> Result<Vec<f64>> {
        self.fall_probability_with_interrupt(x, &Never)
    }

    /// [`Optimizer::fall_probability`] polling `interrupt` around the fall-model refit;
    /// [`Error::Interrupted`] once it fires.
    pub fn fall_probability_with_interrupt(
        &mut self,
        x: &[f64],
        interrupt: &dyn Interrupt,
    ) -> Result<Vec<f64>> {
        if !x.len().is_multiple_of(self.d) {
            return Err(Error::invalid(
                "X",
                format!("length {} is not a multiple of d = {}", x.len(), self.d),
            ));
        }
        for p in x.chunks_exact(self.d) {
            if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                return Err(Error::invalid("X", format!("non-finite value {v}")));
            }
        }
        let us: Vec<Vec<f64>> = x.chunks_exact(self.d).map(|p| self.to_unit(p)).collect();
        let Some(clf) = self.fall_model_with(interrupt)? else {
            return Ok(vec![f64::NAN; us.len()]);
        };
        let mut ws = clf.workspace();
        Ok(us.iter().map(|u| clf.prob(u, &mut ws)).collect())
    }

    /// The configuration.
    pub fn config(&self) -> &OptimizerConfig {
        &self.cfg
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// Number of observations told.
    pub fn n_obs(&self) -> usize {
        self.y.len()
    }

    /// Observations in user units: (row-major n × d inputs, n values).
    pub fn data(&self) -> (Vec<f64>, Vec<f64>) {
        let mut x = Vec::with_capacity(self.xu.len());
        for p in self.xu.chunks_exact(self.d) {
            x.extend(self.to_user(p));
        }
        (x, self.y.clone())
    }

    /// Change the seed (redraws the initial design; use before any ask).
    pub fn set_seed(&mut self, seed: u64) -> Result<()> {
        self.cfg.seed = seed;
        self.draw_design()
    }

    /// Mark the first `k` initial-design points as already handed out (when resuming).
    pub fn set_init_used(&mut self, k: usize) {
        self.init_used = k.min(self.init_points.len());
    }

    /// How many initial-design points have been handed out.
    pub fn init_used(&self) -> usize {
        self.init_used
    }

    fn to_unit(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.lo.iter().zip(&self.width))
            .map(|(&v, (&l, &w))| ((v - l) / w).clamp(0.0, 1.0))
            .collect()
    }

    fn to_user(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.lo.iter().zip(&self.width))
            .zip(&self.cfg.bounds)
            .map(|((&v, (&l, &w)), &(blo, bhi))| (l + v * w).clamp(blo, bhi))
            .collect()
    }

    fn check_point(&self, name: &'static str, x: &[f64]) -> Result<()> {
        if x.len() != self.d {
            return Err(Error::invalid(
                name,
                format!(
                    "need {} values (the dimension of bounds), got {}",
                    self.d,
                    x.len()
                ),
            ));
        }
        for (i, (&v, &(lo, hi))) in x.iter().zip(&self.cfg.bounds).enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(name, format!("component {i} is {v}")));
            }
            // Allow rounding-level excursions from a user-units round trip.
            let tol = 1e-9 * (hi - lo);
            if v < lo - tol || v > hi + tol {
                return Err(Error::invalid(
                    name,
                    format!("component {i} = {v} lies outside the bounds ({lo}, {hi})"),
                ));
            }
        }
        Ok(())
    }

    /// Record the observed value `y` (finite, user units) at `x` (user units, inside the box).
    pub fn tell(&mut self, x: &[f64], y: f64) -> Result<()> {
        self.check_point("x", x)?;
        if !y.is_finite() {
            return Err(Error::invalid(
                "y",
                format!("observed value must be finite, got {y} (tell failed trials by policy)"),
            ));
        }
        let u = self.to_unit(x);
        self.xu.extend_from_slice(&u);
        self.y.push(y);
        Ok(())
    }

    /// Forget every observation (the initial design's progress and the fitted
    /// hyperparameters stay: the next fit starts from them). Used to re-derive the data after
    /// a correction ([`crate::study::Study::retract`]).
    pub fn clear_observations(&mut self) {
        self.xu.clear();
        self.y.clear();
        self.gp = None;
        self.n_in_gp = 0;
        self.n_fit = 0;
        self.transform = FittedTransform::identity(self.cfg.output_transform);
    }

    /// The resume state (see [`OptimizerState`]); `None` before the first fit.
    pub fn state(&self) -> Option<OptimizerState> {
        self.warm.as_ref().map(|w| OptimizerState {
            log_hyperparameters: w.clone(),
            n_fit: self.n_fit,
            n_refits: self.n_refits,
        })
    }

    /// Restore a state saved by [`Optimizer::state`] after re-telling the same observations.
    pub fn set_state(&mut self, state: &OptimizerState) -> Result<()> {
        if state.log_hyperparameters.len() != self.d + 2 {
            return Err(Error::invalid(
                "state",
                format!(
                    "need {} log-hyperparameters, got {}",
                    self.d + 2,
                    state.log_hyperparameters.len()
                ),
            ));
        }
        if state.n_fit > self.n_obs() {
            return Err(Error::invalid(
                "state",
                format!(
                    "state was fitted on {} observations but only {} were told",
                    state.n_fit,
                    self.n_obs()
                ),
            ));
        }
        Hyperparameters::from_log(&state.log_hyperparameters)?;
        self.warm = Some(state.log_hyperparameters.clone());
        self.n_fit = state.n_fit;
        self.n_refits = state.n_refits;
        if state.n_fit > 0 {
            self.transform = FittedTransform::fit(self.transform_kind(), &self.y[..state.n_fit])?;
            // Rebuild the model exactly as it stood after that fit: the first `n_fit`
            // observations; later ones are added (or trigger a refit) as in an
            // uninterrupted run.
            let hyp = Hyperparameters::from_log(&state.log_hyperparameters)?;
            let n = state.n_fit;
            let w = self.transformed(0, n);
            let mut gp = GaussianProcess::new(
                self.cfg.kernel,
                &hyp,
                MeanFunction::Zero,
                &self.xu[..n * self.d],
                &w,
            )?;
            gp.set_prior(self.map_prior())?;
            self.gp = Some(gp);
            self.n_in_gp = n;
        }
        Ok(())
    }

    fn transformed(&self, from: usize, to: usize) -> Vec<f64> {
        self.y[from..to]
            .iter()
            .map(|&v| self.transform.forward(v))
            .collect()
    }

    fn default_hyperparameters(&self) -> Hyperparameters {
        // Unit cube inputs, standardized outputs: length-scale 0.5, unit signal, small noise.
        Hyperparameters::isotropic(self.d, 0.5, 1.0, 1e-2)
    }

    /// How many observations past the last fit make a refit due (see
    /// [`OptimizerConfig::refit_growth`]).
    fn refit_gap(&self) -> usize {
        let grown = (self.cfg.refit_growth * self.n_fit as f64).ceil();
        // `grown` is finite and >= 0 (validated); saturate for absurd growth factors.
        let grown = if grown >= usize::MAX as f64 {
            usize::MAX
        } else {
            grown as usize
        };
        self.cfg.refit_every.max(grown)
    }

    /// Bring the GP up to date with all observations: a MAP refit when due, otherwise
    /// incremental rank-one extensions with the current hyperparameters; `interrupt` is
    /// polled in the MAP refit. An interrupted refit leaves the model as it was (the next
    /// call redoes the same refit).
    fn update_model_with(&mut self, interrupt: &dyn Interrupt) -> Result<()> {
        let n = self.n_obs();
        if n == 0 || (self.gp.is_some() && self.n_in_gp == n) {
            return Ok(());
        }
        let due = self.gp.is_none() || n - self.n_fit >= self.refit_gap();
        if due {
            self.transform = FittedTransform::fit(self.transform_kind(), &self.y)?;
            let w = self.transformed(0, n);
            let initial = match &self.warm {
                Some(theta) => Hyperparameters::from_log(theta)?,
                None => self.default_hyperparameters(),
            };
            let full =
                self.warm.is_none() || self.n_refits.is_multiple_of(self.cfg.full_refit_every);
            let restarts = if full { 1 + self.cfg.restarts } else { 1 };
            let mut lbfgs = LbfgsOptions::default();
            if !full && self.cfg.warm_refit_max_iter > 0 {
                lbfgs.max_iter = self.cfg.warm_refit_max_iter;
            }
            let opts = FitOptions {
                prior: self.map_prior(),
                bounds: HyperBounds {
                    noise_variance: (
                        self.cfg.min_noise_variance,
                        HyperBounds::default().noise_variance.1,
                    ),
                    ..HyperBounds::default()
                },
                restarts,
                lbfgs,
                seed: Rng::from_stream(self.cfg.seed, STREAM_FIT + n as u64).next_u64(),
                ..FitOptions::default()
            };
            let (gp, _report) = GaussianProcess::fit_with_interrupt(
                self.cfg.kernel,
                &initial,
                MeanFunction::Zero,
                &self.xu,
                &w,
                &opts,
                interrupt,
            )?;
            self.warm = Some(gp.log_hyperparameters());
            self.gp = Some(gp);
            self.n_fit = n;
            self.n_refits += 1;
            self.n_in_gp = n;
        } else {
            let d = self.d;
            let from = self.n_in_gp;
            let w = self.transformed(from, n);
            let gp = self.gp.as_mut().expect("checked above");
            for (k, wi) in w.into_iter().enumerate() {
                let i = from + k;
                gp.add_observation(&self.xu[i * d..(i + 1) * d], wi)?;
            }
            self.n_in_gp = n;
        }
        Ok(())
    }

    /// The next point to evaluate, given points `pending` (user units, row-major p × d) that are
    /// being evaluated but not yet told. Pending points are added to a copy of the model at
    /// their predicted mean (kriging believer), so a batch spreads out.
    pub fn ask(&mut self, pending: &[f64]) -> Result<Suggestion> {
        self.ask_with_interrupt(pending, &Never)
    }

    /// [`Optimizer::ask`] that polls `interrupt` ([`crate::cancel`]) in the MAP refit and in
    /// the acquisition search (between DIRECT iterations, L-BFGS-B iterations and MAP starts)
    /// and returns [`Error::Interrupted`] once it fires. The optimizer stays usable: nothing
    /// is handed out, and the next `ask` returns what an uninterrupted one would have.
    pub fn ask_with_interrupt(
        &mut self,
        pending: &[f64],
        interrupt: &dyn Interrupt,
    ) -> Result<Suggestion> {
        if !pending.len().is_multiple_of(self.d) {
            return Err(Error::invalid(
                "pending",
                format!(
                    "length {} is not a multiple of d = {}",
                    pending.len(),
                    self.d
                ),
            ));
        }
        for p in pending.chunks_exact(self.d) {
            self.check_point("pending", p)?;
        }
        if self.init_used < self.init_points.len() {
            let u = self.init_points[self.init_used].clone();
            let p_fall = self
                .fall_model_with(interrupt)?
                .map(|c| c.prob(&u, &mut c.workspace()));
            let (mean, std, band95) = if self.n_obs() > 0 {
                self.update_model_with(interrupt)?;
                let gp = self.gp.as_ref().expect("model updated");
                let mut ws = gp.workspace();
                let (mu, var) = gp.predict_one(&u, &mut ws);
                self.user_prediction(mu, var)
            } else {
                (f64::NAN, f64::NAN, (f64::NAN, f64::NAN))
            };
            // Counted only once the point is handed out (a failed refit hands out nothing).
            self.init_used += 1;
            return Ok(Suggestion {
                x: self.to_user(&u),
                source: Source::Init,
                kappa: None,
                mean,
                std,
                acquisition: f64::NAN,
                band95,
                p_fall,
            });
        }
        if self.n_obs() == 0 {
            // No data and no design left: a uniform random point.
            let stream = STREAM_RANDOM + (pending.len() / self.d) as u64;
            let mut rng = Rng::from_stream(self.cfg.seed, stream);
            let u: Vec<f64> = (0..self.d).map(|_| rng.uniform()).collect();
            return Ok(Suggestion {
                x: self.to_user(&u),
                source: Source::Bo,
                kappa: None,
                mean: f64::NAN,
                std: f64::NAN,
                acquisition: f64::NAN,
                band95: (f64::NAN, f64::NAN),
                p_fall: None,
            });
        }
        self.update_model_with(interrupt)?;
        self.fall_model_with(interrupt)?;
        let clf = self.classifier.as_ref();
        let base = self.gp.as_ref().expect("model updated");
        let believer;
        let gp = if pending.is_empty() {
            base
        } else {
            let mut g = base.clone();
            let mut ws = g.workspace();
            for p in pending.chunks_exact(self.d) {
                let u = self.to_unit(p);
                let (mu, _) = g.predict_one(&u, &mut ws);
                g.add_observation(&u, mu)?;
                ws = g.workspace();
            }
            believer = g;
            &believer
        };
        let t = self.n_obs() + pending.len() / self.d;
        let (ib, best) = self.best_posterior_mean(gp);
        // Constrained improvement is improvement over the best point believed feasible
        // (Gardner et al. 2014): a low value where the robot falls is no incumbent.
        let incumbent = match clf {
            Some(c) if self.cfg.fall.weight => {
                let mut ws = gp.workspace();
                let mut cws = c.workspace();
                let feasible = self
                    .xu
                    .chunks_exact(self.d)
                    .filter(|u| c.prob(u, &mut cws) <= 0.5)
                    .map(|u| gp.predict_mean(u, &mut ws))
                    .fold(f64::INFINITY, f64::min);
                if feasible.is_finite() { feasible } else { best }
            }
            _ => best,
        };
        let ctx = AcqContext::new(t.max(1), self.d, incumbent)?;
        let best_obs = best
            .is_finite()
            .then(|| &self.xu[ib * self.d..(ib + 1) * self.d]);
        // A deterministic objective learns nothing from a point it has already seen: the
        // search then skips candidates that re-evaluate one without a predicted gain
        // (`DUPLICATE_SCALED_DISTANCE`); the fallback random point comes from a stream fixed
        // by the data count, so a resumed run asks the same.
        let exclude = self
            .deterministic()
            .then(|| Rng::from_stream(self.cfg.seed, STREAM_DUPLICATE + t as u64));
        let shaping = clf.filter(|_| self.cfg.fall.shapes_search());
        // Without safe points, the bound applies once some evaluated point meets it: before,
        // every gait is believed risky, and the bound would only steer the search to the least
        // risky corner, away from what the objective has learned (measured on Fox: a bound
        // relaxed to the safest evaluated point confined the search to gaits that stand still,
        // docs/fox.md "Falls"). Safe points are known to walk: there the bound holds from the
        // first trial.
        let fall_cfg = match (shaping, self.cfg.fall.max_risk) {
            (Some(c), Some(r)) if self.cfg.safe_points.is_empty() => {
                let mut ws = c.workspace();
                let met = self
                    .fall_xu
                    .chunks_exact(self.d)
                    .any(|u| c.prob(u, &mut ws) <= r);
                FallConfig {
                    max_risk: met.then_some(r),
                    ..self.cfg.fall.clone()
                }
            }
            _ => self.cfg.fall.clone(),
        };
        let (u, acq) = optimize_acquisition(
            GpAcquisition::new(gp, &self.cfg.acquisition, ctx),
            &self.cfg.inner,
            best_obs,
            exclude,
            shaping.map(|c| (c, &fall_cfg)),
            interrupt,
        )?;
        let kappa = self.cfg.acquisition.kappa(&ctx);
        let mut ws = gp.workspace();
        let (mu, var) = gp.predict_one(&u, &mut ws);
        let (mean, std, band95) = self.user_prediction(mu, var);
        let p_fall = clf.map(|c| c.prob(&u, &mut c.workspace()));
        Ok(Suggestion {
            x: self.to_user(&u),
            source: Source::Bo,
            kappa,
            mean,
            std,
            acquisition: acq,
            band95,
            p_fall,
        })
    }

    /// A model-space prediction `(mu, var)` in user units: (median, delta-method std, 95%
    /// interval through the inverse transform).
    fn user_prediction(&self, mu: f64, var: f64) -> (f64, f64, (f64, f64)) {
        let sd = var.max(0.0).sqrt();
        let (mean, std) = self.transform.inverse_normal(mu, sd);
        let lo = self.transform.inverse(mu - Z95 * sd).0;
        let hi = self.transform.inverse(mu + Z95 * sd).0;
        (mean, std, (lo, hi))
    }

    /// The observed point of lowest posterior mean: `(index, mean)` (model units). O(n² d):
    /// the mean needs no triangular solve.
    fn best_posterior_mean(&self, gp: &GaussianProcess) -> (usize, f64) {
        let mut ws = gp.workspace();
        let mut best = (0, f64::INFINITY);
        for (i, p) in self.xu.chunks_exact(self.d).enumerate() {
            let mu = gp.predict_mean(p, &mut ws);
            if mu < best.1 {
                best = (i, mu);
            }
        }
        best
    }

    /// The prior of the MAP fits: `cfg.prior` with the length-scale component of
    /// [`OptimizerConfig::lengthscale_prior`] (module constant [`NOISY_LENGTHSCALE_PRIOR`]
    /// when that is `None` and the noise is estimated) and the noise component of
    /// [`OptimizerConfig::noise_prior`] when that is set.
    pub fn map_prior(&self) -> Option<HyperPrior> {
        let mut p = self.cfg.prior?;
        match self.cfg.lengthscale_prior {
            Some(l) => p.lengthscale = l,
            None if !self.deterministic() => p.lengthscale = NOISY_LENGTHSCALE_PRIOR,
            None => {}
        }
        if let Some(w) = self.cfg.noise_prior {
            p.noise_variance = w;
        }
        Some(p)
    }

    /// Whether the configuration declares the objective deterministic
    /// ([`DETERMINISTIC_NOISE_VARIANCE`]).
    pub fn deterministic(&self) -> bool {
        self.cfg.min_noise_variance <= DETERMINISTIC_NOISE_VARIANCE
    }

    /// The output transform fitted at the next refit: the configured one, except that
    /// [`OutputTransform::Auto`] is the log-log tail for a deterministic objective.
    fn transform_kind(&self) -> OutputTransform {
        match self.cfg.output_transform {
            OutputTransform::Auto if self.deterministic() => OutputTransform::LogLogTail,
            k => k,
        }
    }

    /// The evaluated point with the lowest posterior mean (fits the model if needed); for a
    /// deterministic objective ([`Optimizer::deterministic`]) the best observed point. With
    /// a fall model, only points with `P(fall) <= FallConfig::recommend_risk` compete; if
    /// there is none, the point of lowest `P(fall)`.
    pub fn recommend(&mut self) -> Result<Recommendation> {
        self.recommend_among(None, &Never)
    }

    /// [`Optimizer::recommend`] polling `interrupt` in the MAP refit and around the
    /// fall-model refit; [`Error::Interrupted`] once it fires (the optimizer stays as it was).
    pub fn recommend_with_interrupt(
        &mut self,
        interrupt: &dyn Interrupt,
    ) -> Result<Recommendation> {
        self.recommend_among(None, interrupt)
    }

    /// [`Optimizer::recommend_with_interrupt`] among the observations `i` with `allowed[i]`
    /// (length [`Optimizer::n_obs`]; e.g. the trials that succeeded); all of them when none
    /// is allowed or `allowed` is `None`.
    pub fn recommend_among(
        &mut self,
        allowed: Option<&[bool]>,
        interrupt: &dyn Interrupt,
    ) -> Result<Recommendation> {
        if self.n_obs() == 0 {
            return Err(Error::invalid("recommend", "no observations yet"));
        }
        if let Some(a) = allowed
            && a.len() != self.n_obs()
        {
            return Err(Error::invalid(
                "allowed",
                format!(
                    "need {} flags (one per observation), got {}",
                    self.n_obs(),
                    a.len()
                ),
            ));
        }
        let usable = |i: usize| allowed.is_none_or(|a| a[i] || !a.contains(&true));
        self.update_model_with(interrupt)?;
        self.fall_model_with(interrupt)?;
        let gp = self.gp.as_ref().expect("model updated");
        let d = self.d;
        let p_fall: Vec<f64> = match &self.classifier {
            Some(c) => {
                let mut ws = c.workspace();
                self.xu
                    .chunks_exact(d)
                    .map(|u| c.prob(u, &mut ws))
                    .collect()
            }
            None => vec![f64::NAN; self.y.len()],
        };
        let pool: Vec<usize> = (0..self.y.len()).filter(|&i| usable(i)).collect();
        let allowed: Vec<usize> = if self.classifier.is_some() {
            let r = self.cfg.fall.recommend_risk;
            let ok: Vec<usize> = pool.iter().copied().filter(|&i| p_fall[i] <= r).collect();
            if ok.is_empty() {
                let safest = pool
                    .iter()
                    .copied()
                    .min_by(|&a, &b| p_fall[a].total_cmp(&p_fall[b]))
                    .expect("at least one observation");
                vec![safest]
            } else {
                ok
            }
        } else {
            pool
        };
        let mut ws = gp.workspace();
        let i = if self.deterministic() {
            allowed
                .iter()
                .copied()
                .min_by(|&a, &b| self.y[a].total_cmp(&self.y[b]))
                .expect("at least one observation")
        } else {
            let means: Vec<f64> = allowed
                .iter()
                .map(|&i| gp.predict_mean(&self.xu[i * d..(i + 1) * d], &mut ws))
                .collect();
            let k = (0..allowed.len())
                .min_by(|&a, &b| means[a].total_cmp(&means[b]))
                .expect("at least one observation");
            allowed[k]
        };
        let (mu, var) = gp.predict_one(&self.xu[i * d..(i + 1) * d], &mut ws);
        let (mean, std) = self.transform.inverse_normal(mu, var.max(0.0).sqrt());
        Ok(Recommendation {
            x: self.to_user(&self.xu[i * d..(i + 1) * d]),
            mean,
            std,
            index: i,
            p_fall: self.classifier.as_ref().map(|_| p_fall[i]),
        })
    }

    /// Posterior mean and std of the latent objective at points `x` (user units, row-major
    /// m × d), in user units.
    pub fn predict(&mut self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        self.predict_with_interrupt(x, &Never)
    }

    /// [`Optimizer::predict`] polling `interrupt` in the MAP refit; [`Error::Interrupted`]
    /// once it fires (the optimizer stays as it was).
    pub fn predict_with_interrupt(
        &mut self,
        x: &[f64],
        interrupt: &dyn Interrupt,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        if !x.len().is_multiple_of(self.d) {
            return Err(Error::invalid(
                "X",
                format!("length {} is not a multiple of d = {}", x.len(), self.d),
            ));
        }
        if self.n_obs() == 0 {
            return Err(Error::invalid(
                "X",
                "no observations yet: nothing to predict from",
            ));
        }
        self.update_model_with(interrupt)?;
        let gp = self.gp.as_ref().expect("model updated");
        let mut ws = gp.workspace();
        let m = x.len() / self.d;
        let (mut means, mut stds) = (Vec::with_capacity(m), Vec::with_capacity(m));
        for p in x.chunks_exact(self.d) {
            if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                return Err(Error::invalid("X", format!("non-finite value {v}")));
            }
            let u: Vec<f64> = p
                .iter()
                .zip(self.lo.iter().zip(&self.width))
                .map(|(&v, (&l, &w))| (v - l) / w)
                .collect();
            let (mu, var) = gp.predict_one(&u, &mut ws);
            let (a, b) = self.transform.inverse_normal(mu, var.max(0.0).sqrt());
            means.push(a);
            stds.push(b);
        }
        Ok((means, stds))
    }

    /// The fitted GP in model units (inputs in the unit cube, outputs transformed), with the
    /// fitted output transform; `None` before any observation.
    pub fn model(&mut self) -> Result<Option<(&GaussianProcess, &FittedTransform)>> {
        self.model_with_interrupt(&Never)
    }

    /// [`Optimizer::model`] polling `interrupt` in the MAP refit; [`Error::Interrupted`] once
    /// it fires (the optimizer stays as it was).
    pub fn model_with_interrupt(
        &mut self,
        interrupt: &dyn Interrupt,
    ) -> Result<Option<(&GaussianProcess, &FittedTransform)>> {
        if self.n_obs() == 0 {
            return Ok(None);
        }
        self.update_model_with(interrupt)?;
        Ok(self.gp.as_ref().map(|g| (g, &self.transform)))
    }

    /// Lower corner and widths of the box (the unit-cube map is `u = (x - lo) / width`).
    pub fn scaling(&self) -> (&[f64], &[f64]) {
        (&self.lo, &self.width)
    }
}

/// Minimize the acquisition over the unit cube with the acquisition optimizer
/// ([`AcquisitionOptimizer`]: DIRECT, then L-BFGS-B from the best DIRECT points and from
/// `best_obs`, the observed point of lowest posterior mean, near which the acquisition is
/// often lowest). Returns `(u, value)`.
///
/// With `exclude` (a deterministic objective) the best candidate that the
/// [`DuplicateFilter`] accepts is taken; if it accepts none, a uniform random point from
/// `exclude`'s generator (scored for the report).
fn optimize_acquisition(
    base: GpAcquisition<'_, Acquisition>,
    inner: &InnerOptions,
    best_obs: Option<&[f64]>,
    exclude: Option<Rng>,
    falls: Option<(&GpClassifier, &FallConfig)>,
    interrupt: &dyn Interrupt,
) -> Result<(Vec<f64>, f64)> {
    let (gp, acq, ctx) = (base.gp, base.acquisition, &base.ctx);
    let d = gp.dim();
    let unit = vec![(0.0, 1.0); d];
    let search = AcquisitionOptimizer::new()
        .direct_evals_per_dim(inner.direct_evals_per_dim)
        .local_starts(inner.lbfgs_starts)
        .lbfgs_max_iter(inner.lbfgs_max_iter)
        .parallel(gp.n() >= PAR_LBFGS_MIN_N);
    let extra: Vec<&[f64]> = best_obs.into_iter().collect();
    let candidates = match falls {
        None => search.minimize(&base, &unit, &extra, interrupt)?,
        Some((classifier, cfg)) => {
            let obj = FallAware {
                base: GpAcquisition::new(gp, acq, *ctx),
                classifier,
                weight: cfg.weight,
                max_risk: cfg.max_risk,
            };
            search.minimize(&obj, &unit, &extra, interrupt)?
        }
    };
    let Some(mut rng) = exclude else {
        return Ok(candidates.into_best());
    };
    let filter = DuplicateFilter {
        min_scaled_distance: DUPLICATE_SCALED_DISTANCE,
    };
    let mut ws = gp.workspace();
    if let Some(c) = candidates.into_first_accepted(|u| filter.accepts(gp, u, ctx.best(), &mut ws))
    {
        return Ok(c);
    }
    // Every candidate re-evaluates a point without a predicted gain: the model has nothing
    // better to offer there, so explore (a uniform random point, scored for the report).
    let u: Vec<f64> = (0..d).map(|_| rng.uniform()).collect();
    let (mu, var) = gp.predict_one(&u, &mut ws);
    let v = acq.value(ctx, mu, var);
    Ok((u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn branin_like(x: &[f64]) -> f64 {
        (x[1] - 1.3 * x[0] * x[0] + 1.5 * x[0] - 0.6).powi(2) + 0.3 * (3.0 * x[0]).cos()
    }

    fn config(growth: f64) -> OptimizerConfig {
        let mut cfg = OptimizerConfig::new(vec![(-1.0, 2.0), (0.0, 3.0)]);
        cfg.n_init = 3;
        cfg.seed = 11;
        cfg.refit_growth = growth;
        cfg.inner.direct_evals_per_dim = 60;
        cfg
    }

    /// Run `steps` ask/tell steps and return the suggestions.
    fn run(opt: &mut Optimizer, steps: usize) -> Vec<Vec<f64>> {
        (0..steps)
            .map(|_| {
                let s = opt.ask(&[]).unwrap();
                opt.tell(&s.x, branin_like(&s.x)).unwrap();
                s.x
            })
            .collect()
    }

    #[test]
    fn a_deterministic_objective_gets_its_best_observation_and_the_log_log_tail() {
        let mut noisy = Optimizer::new(config(0.0)).unwrap();
        let mut cfg = config(0.0);
        cfg.min_noise_variance = 1e-14;
        let mut det = Optimizer::new(cfg).unwrap();
        assert!(det.deterministic() && !noisy.deterministic());
        for opt in [&mut noisy, &mut det] {
            run(opt, 15);
        }
        let best = (0..det.n_obs())
            .min_by(|&a, &b| det.y[a].total_cmp(&det.y[b]))
            .unwrap();
        let r = det.recommend().unwrap();
        assert_eq!(r.index, best);
        assert_eq!(det.transform.kind(), OutputTransform::LogLogTail);
        // The default noise floor keeps the posterior-mean rule and the data-driven choice
        // (this objective's tail is mild: the log tail).
        let r = noisy.recommend().unwrap();
        let gp = noisy.gp.as_ref().unwrap();
        assert_eq!(r.index, noisy.best_posterior_mean(gp).0);
        assert_eq!(noisy.transform.kind(), OutputTransform::LogTail);
    }

    /// Smallest distance of `u` from the model's training inputs, in length-scale units.
    fn scaled_gap(opt: &Optimizer, x: &[f64]) -> f64 {
        let gp = opt.gp.as_ref().unwrap();
        let u = opt.to_unit(x);
        gp.x_train()
            .chunks_exact(opt.d)
            .map(|p| gp.kernel().scaled_sq_dist(&u, p).sqrt())
            .fold(f64::INFINITY, f64::min)
    }

    /// Count the suggestions (after the design) that re-evaluate a point of a linear ramp,
    /// whose minimum is a corner of the box: the noise-free model's acquisition minimum then
    /// sits on the evaluated corner.
    fn ramp_duplicates(min_noise_variance: f64) -> usize {
        let mut cfg = OptimizerConfig::new(vec![(0.0, 1.0), (0.0, 1.0)]);
        cfg.n_init = 3;
        cfg.seed = 5;
        cfg.inner.direct_evals_per_dim = 60;
        cfg.min_noise_variance = min_noise_variance;
        let mut opt = Optimizer::new(cfg).unwrap();
        let mut dups = 0;
        for i in 0..25 {
            let s = opt.ask(&[]).unwrap();
            if i >= 3 && scaled_gap(&opt, &s.x) < DUPLICATE_SCALED_DISTANCE {
                dups += 1;
            }
            opt.tell(&s.x, s.x[0] + 2.0 * s.x[1]).unwrap();
        }
        dups
    }

    #[test]
    fn the_length_scale_prior_follows_the_noise_mode() {
        let narrow = LogNormalPrior::with_median(0.3, 0.5);
        assert_eq!(NOISY_LENGTHSCALE_PRIOR, narrow);
        let wide = HyperPrior::default().lengthscale;
        let prior_of = |cfg: OptimizerConfig| Optimizer::new(cfg).unwrap().map_prior();

        // Noise estimated (the default floor): the narrow prior, the rest of `prior` kept.
        let p = prior_of(config(0.0)).unwrap();
        assert_eq!(p.lengthscale, narrow);
        assert_eq!(p.noise_variance, HyperPrior::default().noise_variance);
        // Declared deterministic: `prior.lengthscale` as configured.
        let mut cfg = config(0.0);
        cfg.min_noise_variance = 1e-14;
        assert_eq!(prior_of(cfg).unwrap().lengthscale, wide);
        // An explicit choice wins in either mode.
        for floor in [1e-6, 1e-14] {
            let mut cfg = config(0.0);
            cfg.min_noise_variance = floor;
            cfg.lengthscale_prior = Some(wide);
            assert_eq!(prior_of(cfg).unwrap().lengthscale, wide);
        }
        // Maximum likelihood stays maximum likelihood.
        let mut cfg = config(0.0);
        cfg.prior = None;
        assert!(prior_of(cfg).is_none());
        // An invalid explicit prior is a typed error naming it.
        let mut cfg = config(0.0);
        cfg.lengthscale_prior = Some(LogNormalPrior {
            mean: 0.0,
            std: -1.0,
        });
        let Err(err) = Optimizer::new(cfg) else {
            panic!("a negative std must be refused")
        };
        assert!(err.to_string().contains("prior"), "{err}");
    }

    #[test]
    fn an_explicit_noise_prior_replaces_only_the_noise_component() {
        assert_eq!(LOW_NOISE_PRIOR, LogNormalPrior::with_median(1e-3, 0.5));
        let default = HyperPrior::default();
        let prior_of = |cfg: OptimizerConfig| Optimizer::new(cfg).unwrap().map_prior();
        for floor in [1e-6, 1e-14] {
            let mut cfg = config(0.0);
            cfg.min_noise_variance = floor;
            let before = prior_of(cfg.clone()).unwrap();
            assert_eq!(before.noise_variance, default.noise_variance);
            cfg.noise_prior = Some(LOW_NOISE_PRIOR);
            let p = prior_of(cfg).unwrap();
            assert_eq!(p.noise_variance, LOW_NOISE_PRIOR);
            assert_eq!(p.lengthscale, before.lengthscale);
            assert_eq!(p.signal_variance, before.signal_variance);
        }
        let mut cfg = config(0.0);
        cfg.noise_prior = Some(LogNormalPrior {
            mean: f64::NAN,
            std: 1.0,
        });
        let Err(err) = Optimizer::new(cfg) else {
            panic!("a NaN mean must be refused")
        };
        assert!(err.to_string().contains("noise_prior"), "{err}");
    }

    #[test]
    fn a_deterministic_objective_is_never_evaluated_twice_at_one_point() {
        // With noise allowed, re-measuring the corner is legitimate (and happens here: the
        // scenario does provoke duplicates); declared deterministic, it never does.
        assert!(ramp_duplicates(1e-6) > 0);
        assert_eq!(ramp_duplicates(1e-14), 0);
    }

    #[test]
    fn refit_growth_thins_the_refits_as_documented() {
        let steps = 40;
        let mut opt = Optimizer::new(config(0.1)).unwrap();
        run(&mut opt, steps);
        opt.model().unwrap();
        // Independent count: the first fit at n = 1 (the first model-based use is the second
        // init ask, which sees one observation), then a refit whenever
        // n - n_fit >= max(1, ceil(0.1 n_fit)), checked at every n the optimizer reaches.
        let mut n_fit = 1usize;
        let mut fits = 1usize;
        for n in 2..=steps {
            if n - n_fit >= 1usize.max((0.1 * n_fit as f64).ceil() as usize) {
                n_fit = n;
                fits += 1;
            }
        }
        let st = opt.state().unwrap();
        assert_eq!((st.n_refits, st.n_fit), (fits, n_fit));
        // Without growth every observation refits.
        let mut every = Optimizer::new(config(0.0)).unwrap();
        run(&mut every, steps);
        every.model().unwrap();
        assert_eq!(every.state().unwrap().n_refits, steps);
        assert!(fits < steps - 10, "{fits}");
    }

    #[test]
    fn resume_from_state_is_exact_with_thinned_refits() {
        let mut whole = Optimizer::new(config(0.2)).unwrap();
        let all = run(&mut whole, 30);
        let mut first = Optimizer::new(config(0.2)).unwrap();
        run(&mut first, 18);
        let state = first.state().unwrap();
        let (x, y) = first.data();
        let mut resumed = Optimizer::new(config(0.2)).unwrap();
        for (p, &v) in x.chunks_exact(2).zip(&y) {
            resumed.tell(p, v).unwrap();
        }
        resumed.set_init_used(first.init_used());
        resumed.set_state(&state).unwrap();
        assert_eq!(run(&mut resumed, 12), all[18..].to_vec());
    }

    #[test]
    fn rejects_bad_refit_growth() {
        for g in [f64::NAN, -0.1, f64::INFINITY] {
            match Optimizer::new(config(g)) {
                Err(Error::InvalidArgument { name, .. }) => assert_eq!(name, "refit_growth"),
                other => panic!("refit_growth = {g}: expected InvalidArgument, got {other:?}"),
            }
        }
    }

    #[test]
    fn rejects_bad_min_noise_variance() {
        for v in [0.0, -1e-6, f64::NAN, 100.0, f64::INFINITY] {
            let mut cfg = config(0.0);
            cfg.min_noise_variance = v;
            match Optimizer::new(cfg) {
                Err(Error::InvalidArgument { name, .. }) => assert_eq!(name, "min_noise_variance"),
                other => {
                    panic!("min_noise_variance = {v}: expected InvalidArgument, got {other:?}")
                }
            }
        }
    }
}
