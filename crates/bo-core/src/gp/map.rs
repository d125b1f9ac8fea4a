//! MAP (or maximum-likelihood) hyperparameters: maximize `LML(θ) + log p(θ)` over the box
//! bounds with our L-BFGS-B from several deterministic starts and keep the best.
//!
//! Starts: start 0 is the GP's current θ clamped into the bounds — the previous fit when data
//! were added (a warm start), or the caller's initial values; start `r ≥ 1` is a draw from the
//! prior (clamped into the bounds), or uniform in the log-bounds for maximum likelihood, made
//! with `Rng::from_stream(seed, r)`. Every start owns its generator and buffers and the best is
//! chosen by value with ties going to the lowest index, so the result does not depend on
//! whether, or on how many threads, the starts run in parallel.

use super::prior::{HyperBounds, HyperPrior, Hyperparameters};
use super::{GaussianProcess, MeanFunction, factor_with_jitter, gram_lower, lml_from_parts};
use super::{lml_gradient, solve_alpha};
use crate::cancel::{Interrupt, Never};
use crate::error::{Error, Result};
use crate::kernel::KernelKind;
use crate::lbfgs::{LbfgsOptions, Termination, minimize_with_interrupt};
use crate::rng::Rng;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// Options of [`GaussianProcess::optimize_hyperparameters`].
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// Prior on θ; `None` means maximum likelihood (within the same bounds).
    /// Default: `Some(HyperPrior::default())` (see [`super::prior`]).
    pub prior: Option<HyperPrior>,
    /// Box bounds on the hyperparameters. Default: [`HyperBounds::default`].
    pub bounds: HyperBounds,
    /// Total number of L-BFGS-B starts (≥ 1), the warm start included. Default 5.
    pub restarts: usize,
    /// Seed of the random starts. Default 0.
    pub seed: u64,
    /// Options of each L-BFGS-B run. Default: `LbfgsOptions::default()`.
    pub lbfgs: LbfgsOptions,
    /// Run the starts on the rayon pool (same result either way). Default true.
    pub parallel: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            prior: Some(HyperPrior::default()),
            bounds: HyperBounds::default(),
            restarts: 5,
            seed: 0,
            lbfgs: LbfgsOptions::default(),
            parallel: true,
        }
    }
}

/// What one L-BFGS-B start did.
#[derive(Debug, Clone)]
pub struct RestartOutcome {
    /// Starting θ (log space, length d + 2).
    pub start: Vec<f64>,
    /// Final θ (equal to `start` if the run failed).
    pub theta: Vec<f64>,
    /// Final log posterior (the LML for maximum likelihood); `-inf` if the run failed.
    pub log_posterior: f64,
    /// Objective evaluations used.
    pub nfev: usize,
    /// Why L-BFGS-B stopped, or `None` if it failed with `error`.
    pub termination: Option<Termination>,
    /// The error that stopped this start, if any.
    pub error: Option<Error>,
}

/// Summary of a hyperparameter fit.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// Index of the winning start in `restarts`.
    pub best: usize,
    /// One entry per start, in start order.
    pub restarts: Vec<RestartOutcome>,
    /// Log posterior of the fitted GP (LML for maximum likelihood).
    pub log_posterior: f64,
    /// Log marginal likelihood of the fitted GP.
    pub log_marginal_likelihood: f64,
    /// Total objective evaluations over all starts.
    pub nfev: usize,
}

/// The negative log posterior as a function of θ, with its buffers (one per start).
struct Objective<'a> {
    kind: KernelKind,
    mean: MeanFunction,
    x: &'a [f64],
    y: &'a [f64],
    d: usize,
    prior: Option<&'a HyperPrior>,
    /// `1 / l_p` at the current θ (length d).
    inv_l: Vec<f64>,
    xs: Vec<f64>,
    k: DMatrix<f64>,
    l: DMatrix<f64>,
    linv: DMatrix<f64>,
    kinv: DMatrix<f64>,
    alpha: Vec<f64>,
    u: Vec<f64>,
    /// Polled between the factorization and the gradient, the two O(n³) halves of `eval`.
    interrupt: &'a dyn Interrupt,
}

impl<'a> Objective<'a> {
    fn new(gp: &'a GaussianProcess, prior: Option<&'a HyperPrior>) -> Self {
        let n = gp.n();
        Objective {
            kind: gp.kernel.kind(),
            mean: gp.mean,
            x: &gp.x,
            y: &gp.y,
            d: gp.d,
            prior,
            inv_l: Vec::with_capacity(gp.d),
            xs: vec![0.0; n * gp.d],
            k: DMatrix::zeros(n, n),
            l: DMatrix::zeros(n, n),
            linv: DMatrix::zeros(n, n),
            kinv: DMatrix::zeros(n, n),
            alpha: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            interrupt: &Never,
        }
    }

    /// `−(LML(θ) + log p(θ))`, gradient into `grad`.
    fn eval(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        let d = self.d;
        if let Some(i) = theta.iter().position(|t| !t.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("log-hyperparameter {i} ({})", theta[i]),
            });
        }
        let sf2 = theta[d].exp();
        let sw2 = theta[d + 1].exp();
        self.inv_l.clear();
        self.inv_l.extend(theta[..d].iter().map(|t| (-t).exp()));
        for (row_s, row) in self.xs.chunks_exact_mut(d).zip(self.x.chunks_exact(d)) {
            for ((s, v), il) in row_s.iter_mut().zip(row).zip(&self.inv_l) {
                *s = v * il;
            }
        }
        gram_lower(self.kind, sf2, sw2, &self.xs, d, &mut self.k);
        factor_with_jitter(&self.k, &mut self.l)?;
        let (_, fit) = solve_alpha(&self.l, self.y, self.mean, &mut self.alpha, &mut self.u);
        let lml = lml_from_parts(&self.l, fit);
        crate::cancel::check(self.interrupt)?;
        lml_gradient(
            self.kind,
            sf2,
            sw2,
            &self.xs,
            d,
            &self.k,
            &self.l,
            &self.alpha,
            &mut self.linv,
            &mut self.kinv,
            grad,
        );
        let lp = match self.prior {
            Some(p) => p.log_density(theta, Some(grad)),
            None => 0.0,
        };
        let value = lml + lp;
        if !value.is_finite() || grad.iter().any(|g| !g.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("log posterior at theta = {theta:?}"),
            });
        }
        grad.iter_mut().for_each(|g| *g = -*g);
        Ok(-value)
    }
}

impl GaussianProcess {
    /// The fitting objective at an arbitrary θ (length d + 2) on this GP's data, without
    /// changing the GP: returns `LML(θ) + log p(θ)` for `prior` (`None`: the LML) and writes
    /// its gradient to `grad` (length d + 2). O(n³) (one factorization and `K⁻¹`).
    pub fn log_posterior_at(
        &self,
        theta: &[f64],
        prior: Option<&HyperPrior>,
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
        let mut obj = Objective::new(self, prior);
        let v = obj.eval(theta, grad)?;
        grad.iter_mut().for_each(|g| *g = -*g);
        Ok(-v)
    }

    /// Fit the hyperparameters by MAP (maximum likelihood with `opts.prior = None`), then
    /// refactorize with the winner. The first start is the current θ (a warm start: call this
    /// after [`GaussianProcess::add_observation`] to refit from the previous solution). The
    /// mean function is kept (an [`MeanFunction::Estimated`] constant is profiled out). The
    /// prior is remembered for [`GaussianProcess::log_posterior`].
    ///
    /// Errors: invalid options ([`Error::InvalidArgument`] naming `"restarts"`, `"bounds"` or
    /// `"prior"`), or the error of the first start if every start failed.
    pub fn optimize_hyperparameters(&mut self, opts: &FitOptions) -> Result<FitReport> {
        self.optimize_hyperparameters_with_interrupt(opts, &Never)
    }

    /// [`GaussianProcess::optimize_hyperparameters`] that polls `interrupt` before every
    /// start, every L-BFGS-B iteration, and before and inside every evaluation of the log
    /// posterior, between its factorization and its gradient ([`crate::cancel`]). Once it fires, the starts still running stop at their next
    /// evaluation, the starts not yet begun do not begin, and the call returns [`Error::Interrupted`] with the GP unchanged.
    pub fn optimize_hyperparameters_with_interrupt(
        &mut self,
        opts: &FitOptions,
        interrupt: &dyn Interrupt,
    ) -> Result<FitReport> {
        if opts.restarts == 0 {
            return Err(Error::invalid("restarts", "need at least 1 start, got 0"));
        }
        opts.bounds.validate()?;
        if let Some(p) = &opts.prior {
            p.validate()?;
        }
        let d = self.d;
        let bounds = opts.bounds.log_bounds(d);
        let warm: Vec<f64> = self
            .log_hyperparameters()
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
                match &opts.prior {
                    Some(p) => p.sample(d, &bounds, &mut rng),
                    None => bounds
                        .iter()
                        .map(|(lo, hi)| rng.uniform_in(*lo, *hi))
                        .collect(),
                }
            })
            .collect();
        let gp: &GaussianProcess = self;
        let run = |start: &Vec<f64>| -> RestartOutcome {
            if interrupt.should_stop() {
                return RestartOutcome {
                    start: start.clone(),
                    theta: start.clone(),
                    log_posterior: f64::NEG_INFINITY,
                    nfev: 0,
                    termination: None,
                    error: Some(Error::Interrupted),
                };
            }
            let mut obj = Objective::new(gp, opts.prior.as_ref());
            obj.interrupt = interrupt;
            let mut nfev = 0usize;
            let res = minimize_with_interrupt(
                |t: &[f64], g: &mut [f64]| {
                    // Also before every evaluation of the line search: with thousands of
                    // points one evaluation (a Cholesky factorization) takes a good part of a
                    // second, and an iteration can take several.
                    if interrupt.should_stop() {
                        return Err(Error::Interrupted);
                    }
                    nfev += 1;
                    // A trial θ where K cannot be factorized or the value overflows is reported
                    // as +inf: L-BFGS-B then shortens the step instead of giving up the start.
                    match obj.eval(t, g) {
                        Err(Error::NotPositiveDefinite { .. } | Error::NonFinite { .. }) => {
                            Ok(f64::INFINITY)
                        }
                        other => other,
                    }
                },
                start,
                Some(&bounds),
                &opts.lbfgs,
                interrupt,
            );
            match res {
                Ok(r) => RestartOutcome {
                    start: start.clone(),
                    log_posterior: -r.f,
                    theta: r.x,
                    nfev,
                    termination: Some(r.termination),
                    error: None,
                },
                Err(e) => RestartOutcome {
                    start: start.clone(),
                    theta: start.clone(),
                    log_posterior: f64::NEG_INFINITY,
                    nfev,
                    termination: None,
                    error: Some(e),
                },
            }
        };
        let outcomes: Vec<RestartOutcome> = if opts.parallel && starts.len() > 1 {
            starts.par_iter().map(run).collect()
        } else {
            starts.iter().map(run).collect()
        };
        if outcomes.iter().any(|o| o.error == Some(Error::Interrupted)) {
            return Err(Error::Interrupted);
        }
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
                    what: "log posterior of every start".into(),
                }));
        };
        let hyp = Hyperparameters::from_log(&outcomes[best].theta)?;
        self.set_hyperparameters(&hyp)?;
        self.prior = opts.prior;
        let nfev = outcomes.iter().map(|o| o.nfev).sum();
        Ok(FitReport {
            best,
            restarts: outcomes,
            log_posterior: self.log_posterior(),
            log_marginal_likelihood: self.lml,
            nfev,
        })
    }
}
