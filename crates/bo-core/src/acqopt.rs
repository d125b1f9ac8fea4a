//! The acquisition optimizer: a global stage over the box (DIRECT by default) whose best
//! points seed a local stage (L-BFGS-B with analytic gradients by default), the inner loop of
//! the paper's Section 2.4 as a component of its own.
//!
//! [`AcquisitionOptimizer`] works on any [`SearchObjective`]: an acquisition on a GP posterior
//! ([`GpAcquisition`], for the built-in acquisitions or any [`AcquisitionFunction`]) or a plain
//! closure `Fn(&[f64], &mut [f64]) -> f64` returning the value and writing the gradient
//! ([`FnObjective`]). Both stages are type parameters: replace DIRECT by another
//! [`GlobalSearch`], or L-BFGS-B by another [`LocalSearch`] (e.g. [`NoRefinement`]). The
//! Bayesian optimizer ([`crate::optimizer::Optimizer`]) uses exactly this component.
//!
//! What one search does:
//!
//! 1. the global stage evaluates the objective over the box (DIRECT hands each iteration's
//!    new points over in one batch, which a GP evaluates with one blocked triangular solve)
//!    and returns its best point and its `local_starts` best distinct points;
//! 2. the local stage refines each of these, plus any extra starts of the caller (the
//!    Bayesian optimizer adds the observed point of lowest posterior mean), each with its own
//!    scratch; the starts run on the rayon pool when [`AcquisitionOptimizer::parallel`] is
//!    set; a failed refinement keeps the global answer and is never fatal;
//! 3. every point (the global best, the refined starts in start order, the global best
//!    list) is clamped into the box and the list is sorted by value, stable, so ties go to
//!    the earlier entry and the result does not depend on the number of threads
//!    ([`Candidates`]).
//!
//! [`DuplicateFilter`] picks from the candidates the best one that is not a re-evaluation of
//! a training point without a predicted gain (what the Bayesian optimizer does for a
//! deterministic objective).
//!
//! Every stage polls an [`Interrupt`] between iterations ([`crate::cancel`]).
//!
//! ```
//! use bo_core::acqopt::AcquisitionOptimizer;
//!
//! // Any smooth function with its gradient: here a shifted quadratic on [-1, 1]².
//! let f = |x: &[f64], g: &mut [f64]| {
//!     g[0] = 2.0 * (x[0] - 0.3);
//!     g[1] = 2.0 * (x[1] + 0.2);
//!     (x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2)
//! };
//! let search = AcquisitionOptimizer::new().direct_evals_per_dim(100);
//! let (x, v) = search.minimize_fn(f, &[(-1.0, 1.0); 2])?;
//! assert!((x[0] - 0.3).abs() < 1e-6 && (x[1] + 0.2).abs() < 1e-6 && v < 1e-12);
//! # Ok::<(), bo_core::Error>(())
//! ```
//!
//! A custom acquisition composed with this optimizer on a fitted GP is in
//! `crates/bo-core/examples/custom_acquisition.rs`.

use crate::acquisition::{AcqContext, AcquisitionFunction};
use crate::cancel::{Interrupt, Never};
use crate::direct::{self, DirectOptions, SelectionRule};
use crate::error::{Error, Result};
use crate::gp::{BatchWorkspace, GaussianProcess, PredictWorkspace};
use crate::lbfgs::{self, LbfgsOptions};
use rayon::prelude::*;

/// A point and its objective value.
type Scored = (Vec<f64>, f64);

/// Default [`Direct::evals_per_dim`]: 250 DIRECT evaluations per input dimension.
pub const DEFAULT_DIRECT_EVALS_PER_DIM: usize = 250;
/// Default [`AcquisitionOptimizer::local_starts`]: the 5 best global points are refined.
pub const DEFAULT_LOCAL_STARTS: usize = 5;
/// Default L-BFGS-B iteration limit per start of [`Lbfgsb`]: 100.
pub const DEFAULT_LBFGS_MAX_ITER: usize = 100;
/// Default projected-gradient tolerance of [`Lbfgsb`]: 1e-9 (units of the objective per
/// unit of x).
pub const DEFAULT_LBFGS_GTOL: f64 = 1e-9;

/// A function to minimize over a box, evaluated in batches by the global stage and with its
/// gradient by the local stage.
///
/// `Scratch` is per-thread working memory (e.g. GP prediction buffers): the global stage
/// makes one, every local start makes its own, so the starts can run in parallel on a shared
/// `&self`.
pub trait SearchObjective: Sync {
    /// Working memory of one thread of evaluations.
    type Scratch: Send;

    /// Fresh working memory.
    fn scratch(&self) -> Self::Scratch;

    /// Values at `m = out.len()` points, `xs` row-major `m × d`, written to `out`.
    fn values(&self, xs: &[f64], out: &mut [f64], scratch: &mut Self::Scratch);

    /// The value at `x` (length `d`), with the gradient written to `grad` (length `d`).
    fn value_and_grad(&self, x: &[f64], grad: &mut [f64], scratch: &mut Self::Scratch) -> f64;
}

/// A closure `f(x, grad) -> value` as a [`SearchObjective`]; the global stage calls it one
/// point at a time (its gradient goes to a scratch buffer).
#[derive(Debug, Clone, Copy)]
pub struct FnObjective<F> {
    f: F,
    dim: usize,
}

impl<F: Fn(&[f64], &mut [f64]) -> f64 + Sync> FnObjective<F> {
    /// Wrap `f` for `dim`-dimensional points.
    pub fn new(dim: usize, f: F) -> Self {
        FnObjective { f, dim }
    }
}

impl<F: Fn(&[f64], &mut [f64]) -> f64 + Sync> SearchObjective for FnObjective<F> {
    type Scratch = Vec<f64>;

    fn scratch(&self) -> Vec<f64> {
        vec![0.0; self.dim]
    }

    fn values(&self, xs: &[f64], out: &mut [f64], grad: &mut Vec<f64>) {
        for (x, o) in xs.chunks_exact(self.dim).zip(out.iter_mut()) {
            *o = (self.f)(x, grad);
        }
    }

    fn value_and_grad(&self, x: &[f64], grad: &mut [f64], _scratch: &mut Vec<f64>) -> f64 {
        (self.f)(x, grad)
    }
}

/// An acquisition on a GP posterior as a [`SearchObjective`]: the global stage evaluates it
/// through [`GaussianProcess::predict_batch`], the local stage through
/// [`GaussianProcess::predict_with_grad`]. Points are in the GP's input coordinates.
#[derive(Debug)]
pub struct GpAcquisition<'a, A: ?Sized> {
    /// The posterior.
    pub gp: &'a GaussianProcess,
    /// The acquisition (built-in [`crate::acquisition::Acquisition`] or user-defined).
    pub acquisition: &'a A,
    /// Iteration count, dimension and incumbent for the acquisition.
    pub ctx: AcqContext,
}

impl<'a, A: AcquisitionFunction + ?Sized> GpAcquisition<'a, A> {
    /// The acquisition `acquisition` on `gp` in context `ctx`.
    pub fn new(gp: &'a GaussianProcess, acquisition: &'a A, ctx: AcqContext) -> Self {
        GpAcquisition {
            gp,
            acquisition,
            ctx,
        }
    }
}

/// Working memory of [`GpAcquisition`]: prediction buffers for batches and for one point.
#[derive(Debug, Clone, Default)]
pub struct GpScratch {
    batch: BatchWorkspace,
    mu: Vec<f64>,
    var: Vec<f64>,
    one: PredictWorkspace,
    dmu: Vec<f64>,
    dvar: Vec<f64>,
}

impl<A: AcquisitionFunction + ?Sized> SearchObjective for GpAcquisition<'_, A> {
    type Scratch = GpScratch;

    fn scratch(&self) -> GpScratch {
        let d = self.gp.dim();
        GpScratch {
            one: self.gp.workspace(),
            dmu: vec![0.0; d],
            dvar: vec![0.0; d],
            ..GpScratch::default()
        }
    }

    fn values(&self, xs: &[f64], out: &mut [f64], s: &mut GpScratch) {
        let m = out.len();
        s.mu.resize(m, 0.0);
        s.var.resize(m, 0.0);
        self.gp
            .predict_batch(xs, &mut s.batch, &mut s.mu, &mut s.var);
        let d = self.gp.dim();
        for (((o, &mu), &var), x) in out
            .iter_mut()
            .zip(&s.mu)
            .zip(&s.var)
            .zip(xs.chunks_exact(d))
        {
            *o = self.acquisition.value(&self.ctx, x, mu, var);
        }
    }

    fn value_and_grad(&self, x: &[f64], grad: &mut [f64], s: &mut GpScratch) -> f64 {
        let (mu, var) = self
            .gp
            .predict_with_grad(x, &mut s.one, &mut s.dmu, &mut s.dvar);
        self.acquisition
            .value_and_grad(&self.ctx, x, mu, var, &s.dmu, &s.dvar, grad)
    }
}

/// What a global stage found.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalResult {
    /// The best point (length d).
    pub x: Vec<f64>,
    /// Its value.
    pub f: f64,
    /// Up to `keep` best distinct evaluated points with finite values, best first: the
    /// starts of the local stage.
    pub best: Vec<(Vec<f64>, f64)>,
    /// Objective evaluations made.
    pub nfev: usize,
}

/// The global stage of an [`AcquisitionOptimizer`].
pub trait GlobalSearch: Sync {
    /// Search `bounds` (`(lo, hi)` per dimension) for low values of `obj` and return the best
    /// point and the `keep` best distinct points. Poll `interrupt` between iterations and
    /// return [`Error::Interrupted`] once it fires.
    fn search<O: SearchObjective + ?Sized>(
        &self,
        obj: &O,
        bounds: &[(f64, f64)],
        keep: usize,
        interrupt: &dyn Interrupt,
    ) -> Result<GlobalResult>;
}

/// DIRECT as the global stage ([`crate::direct`]), with a budget proportional to the
/// dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Direct {
    /// Evaluations per input dimension (budget `evals_per_dim · d`, >= 1). Default
    /// [`DEFAULT_DIRECT_EVALS_PER_DIM`] = 250.
    pub evals_per_dim: usize,
    /// The other DIRECT settings; `max_evals` and `keep_best` are set from `evals_per_dim`
    /// and the number of local starts. Default: [`DirectOptions::default`] with the
    /// [`SelectionRule::ConvexHull`] rule (the published rule, fewer evaluations than scipy's
    /// variant for the same accuracy; an acquisition is evaluated thousands of times).
    pub options: DirectOptions,
}

impl Default for Direct {
    fn default() -> Self {
        Direct {
            evals_per_dim: DEFAULT_DIRECT_EVALS_PER_DIM,
            options: DirectOptions {
                rule: SelectionRule::ConvexHull,
                ..DirectOptions::default()
            },
        }
    }
}

impl GlobalSearch for Direct {
    fn search<O: SearchObjective + ?Sized>(
        &self,
        obj: &O,
        bounds: &[(f64, f64)],
        keep: usize,
        interrupt: &dyn Interrupt,
    ) -> Result<GlobalResult> {
        if self.evals_per_dim == 0 {
            return Err(Error::invalid(
                "direct_evals_per_dim",
                "must be >= 1, got 0",
            ));
        }
        let opts = DirectOptions {
            max_evals: Some(self.evals_per_dim * bounds.len()),
            keep_best: keep,
            ..self.options.clone()
        };
        let mut scratch = obj.scratch();
        let r = direct::minimize_batch_with_interrupt(
            |xs, out| {
                obj.values(xs, out, &mut scratch);
                Ok(())
            },
            bounds,
            &opts,
            interrupt,
        )?;
        Ok(GlobalResult {
            x: r.x,
            f: r.f,
            best: r.best,
            nfev: r.nfev,
        })
    }
}

/// The local stage of an [`AcquisitionOptimizer`].
pub trait LocalSearch: Sync {
    /// Refine `start` on `f(x, grad) -> value` inside `bounds`. `Ok(None)` when the
    /// refinement failed (the candidates then keep the global stage's points); an error only
    /// for [`Error::Interrupted`] (poll `interrupt` between iterations).
    fn refine<F: FnMut(&[f64], &mut [f64]) -> f64>(
        &self,
        f: F,
        start: &[f64],
        bounds: &[(f64, f64)],
        interrupt: &dyn Interrupt,
    ) -> Result<Option<(Vec<f64>, f64)>>;
}

/// L-BFGS-B as the local stage ([`crate::lbfgs`]).
#[derive(Debug, Clone)]
pub struct Lbfgsb {
    /// Options of every start. Default: [`LbfgsOptions::default`] with `max_iter` =
    /// [`DEFAULT_LBFGS_MAX_ITER`] = 100 and `gtol` = [`DEFAULT_LBFGS_GTOL`] = 1e-9.
    pub options: LbfgsOptions,
}

impl Default for Lbfgsb {
    fn default() -> Self {
        Lbfgsb {
            options: LbfgsOptions {
                max_iter: DEFAULT_LBFGS_MAX_ITER,
                gtol: DEFAULT_LBFGS_GTOL,
                ..LbfgsOptions::default()
            },
        }
    }
}

impl LocalSearch for Lbfgsb {
    fn refine<F: FnMut(&[f64], &mut [f64]) -> f64>(
        &self,
        mut f: F,
        start: &[f64],
        bounds: &[(f64, f64)],
        interrupt: &dyn Interrupt,
    ) -> Result<Option<(Vec<f64>, f64)>> {
        let r = lbfgs::minimize_with_interrupt(
            |x, g| Ok(f(x, g)),
            start,
            Some(bounds),
            &self.options,
            interrupt,
        );
        match r {
            Err(Error::Interrupted) => Err(Error::Interrupted),
            r => Ok(r.ok().filter(|r| r.f.is_finite()).map(|r| (r.x, r.f))),
        }
    }
}

/// A local stage that does nothing: the global stage's points are the result.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoRefinement;

impl LocalSearch for NoRefinement {
    fn refine<F: FnMut(&[f64], &mut [f64]) -> f64>(
        &self,
        _f: F,
        _start: &[f64],
        _bounds: &[(f64, f64)],
        _interrupt: &dyn Interrupt,
    ) -> Result<Option<(Vec<f64>, f64)>> {
        Ok(None)
    }
}

/// Every point a search produced, in the box, sorted by value (ties: global best first,
/// then the refined starts in start order, then the global best list).
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    /// `(x, value)`, best first; never empty.
    pub points: Vec<(Vec<f64>, f64)>,
    /// Objective evaluations of the global stage.
    pub global_nfev: usize,
}

impl Candidates {
    /// The best candidate.
    pub fn best(&self) -> (&[f64], f64) {
        let (x, v) = &self.points[0];
        (x, *v)
    }

    /// The best candidate, by value.
    pub fn into_best(mut self) -> (Vec<f64>, f64) {
        self.points.swap_remove(0)
    }

    /// The best candidate that `accept` takes, or `None` if it takes none.
    pub fn into_first_accepted(
        mut self,
        mut accept: impl FnMut(&[f64]) -> bool,
    ) -> Option<(Vec<f64>, f64)> {
        let i = self.points.iter().position(|(x, _)| accept(x))?;
        Some(self.points.swap_remove(i))
    }
}

/// Rejects candidates that re-evaluate a training point of the GP without a predicted gain:
/// a candidate closer than `min_scaled_distance` to a training input, in length-scale units
/// (`sqrt(sum(((x - x_i) / l_i)^2))`), is accepted only if its posterior mean is below the
/// incumbent `best`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DuplicateFilter {
    /// The radius in length-scale units (finite, >= 0).
    pub min_scaled_distance: f64,
}

impl DuplicateFilter {
    /// Whether `x` is worth evaluating on `gp` (see the type docs); `ws` is scratch from
    /// [`GaussianProcess::workspace`].
    pub fn accepts(
        &self,
        gp: &GaussianProcess,
        x: &[f64],
        best: f64,
        ws: &mut PredictWorkspace,
    ) -> bool {
        let r = self.min_scaled_distance;
        let far = gp
            .x_train()
            .chunks_exact(gp.dim())
            .all(|p| gp.kernel().scaled_sq_dist(x, p) >= r * r);
        far || gp.predict_mean(x, ws) < best
    }
}

/// A global stage followed by a local refinement of its best points (module docs).
///
/// Build with [`AcquisitionOptimizer::new`] (DIRECT, then L-BFGS-B, the defaults below) and
/// the setters; replace a stage with [`AcquisitionOptimizer::with_global`] or
/// [`AcquisitionOptimizer::with_local`].
#[derive(Debug, Clone)]
pub struct AcquisitionOptimizer<G = Direct, L = Lbfgsb> {
    /// The global stage. Default [`Direct::default`].
    pub global: G,
    /// The local stage. Default [`Lbfgsb::default`].
    pub local: L,
    /// How many of the best global points the local stage refines, besides the caller's extra
    /// starts (0 is taken as 1). Default [`DEFAULT_LOCAL_STARTS`] = 5.
    pub local_starts: usize,
    /// Run the local starts on the rayon pool (the result is the same either way; worth it
    /// when one evaluation costs more than the pool's overhead, e.g. a GP on a hundred points
    /// or more). Default true.
    pub parallel: bool,
}

impl Default for AcquisitionOptimizer {
    fn default() -> Self {
        AcquisitionOptimizer {
            global: Direct::default(),
            local: Lbfgsb::default(),
            local_starts: DEFAULT_LOCAL_STARTS,
            parallel: true,
        }
    }
}

impl AcquisitionOptimizer {
    /// DIRECT (250 evaluations per dimension, convex-hull rule) then L-BFGS-B (100 iterations,
    /// `gtol` 1e-9) from the 5 best DIRECT points, in parallel.
    pub fn new() -> Self {
        Self::default()
    }

    /// DIRECT's budget per input dimension (>= 1; default 250).
    #[must_use]
    pub fn direct_evals_per_dim(mut self, n: usize) -> Self {
        self.global.evals_per_dim = n;
        self
    }

    /// DIRECT's other settings (default: the convex-hull rule, otherwise
    /// [`DirectOptions::default`]); `max_evals` and `keep_best` are overridden.
    #[must_use]
    pub fn direct_options(mut self, options: DirectOptions) -> Self {
        self.global.options = options;
        self
    }
}

impl<G> AcquisitionOptimizer<G, Lbfgsb> {
    /// L-BFGS-B's iteration limit per start (default 100).
    #[must_use]
    pub fn lbfgs_max_iter(mut self, n: usize) -> Self {
        self.local.options.max_iter = n;
        self
    }

    /// All L-BFGS-B options of the local stage (default: see [`Lbfgsb`]).
    #[must_use]
    pub fn lbfgs_options(mut self, options: LbfgsOptions) -> Self {
        self.local.options = options;
        self
    }
}

impl<G, L> AcquisitionOptimizer<G, L> {
    /// How many of the best global points are refined (default 5; 0 is taken as 1).
    #[must_use]
    pub fn local_starts(mut self, n: usize) -> Self {
        self.local_starts = n;
        self
    }

    /// Whether the local starts run on the rayon pool (default true; same result).
    #[must_use]
    pub fn parallel(mut self, yes: bool) -> Self {
        self.parallel = yes;
        self
    }

    /// The same optimizer with another global stage.
    #[must_use]
    pub fn with_global<G2: GlobalSearch>(self, global: G2) -> AcquisitionOptimizer<G2, L> {
        AcquisitionOptimizer {
            global,
            local: self.local,
            local_starts: self.local_starts,
            parallel: self.parallel,
        }
    }

    /// The same optimizer with another local stage.
    #[must_use]
    pub fn with_local<L2: LocalSearch>(self, local: L2) -> AcquisitionOptimizer<G, L2> {
        AcquisitionOptimizer {
            global: self.global,
            local,
            local_starts: self.local_starts,
            parallel: self.parallel,
        }
    }
}

impl<G: GlobalSearch, L: LocalSearch> AcquisitionOptimizer<G, L> {
    /// Minimize `obj` over `bounds` (`(lo, hi)` per dimension, finite, `lo < hi`): the global
    /// stage, then the local stage from its best points and from `extra_starts` (each of
    /// length d, inside the box), polling `interrupt` ([`crate::cancel`]). Returns every
    /// candidate, best first.
    ///
    /// Errors: the global stage's ([`Error::InvalidArgument`] for bad bounds or budgets,
    /// [`Error::NonFinite`] if no evaluation was finite), [`Error::InvalidArgument`] naming
    /// `"extra_starts"` for a start of the wrong length, [`Error::Interrupted`].
    pub fn minimize<O: SearchObjective + ?Sized>(
        &self,
        obj: &O,
        bounds: &[(f64, f64)],
        extra_starts: &[&[f64]],
        interrupt: &dyn Interrupt,
    ) -> Result<Candidates> {
        if let Some(s) = extra_starts.iter().find(|s| s.len() != bounds.len()) {
            return Err(Error::invalid(
                "extra_starts",
                format!(
                    "a start has {} values, the box has d = {}",
                    s.len(),
                    bounds.len()
                ),
            ));
        }
        let g = self
            .global
            .search(obj, bounds, self.local_starts.max(1), interrupt)?;
        let mut starts: Vec<&[f64]> = g.best.iter().map(|(x, _)| x.as_slice()).collect();
        starts.extend_from_slice(extra_starts);
        let refine = |s: &&[f64]| -> Result<Option<Scored>> {
            let mut scratch = obj.scratch();
            self.local.refine(
                |x, grad| obj.value_and_grad(x, grad, &mut scratch),
                s,
                bounds,
                interrupt,
            )
        };
        let refined: Vec<Result<Option<Scored>>> = if self.parallel && starts.len() > 1 {
            starts.par_iter().map(refine).collect()
        } else {
            starts.iter().map(refine).collect()
        };
        // The global answer first: on a tie it wins (a stable sort).
        let mut points = vec![(g.x, g.f)];
        for r in refined {
            points.extend(r?);
        }
        points.extend(g.best);
        for (x, _) in points.iter_mut() {
            for (v, &(lo, hi)) in x.iter_mut().zip(bounds) {
                *v = v.clamp(lo, hi);
            }
        }
        points.sort_by(|a, b| a.1.total_cmp(&b.1));
        Ok(Candidates {
            points,
            global_nfev: g.nfev,
        })
    }

    /// Minimize the acquisition `acquisition` on the posterior `gp` over `bounds` (the GP's
    /// input coordinates), with `extra_starts` for the local stage; see
    /// [`AcquisitionOptimizer::minimize`].
    pub fn minimize_acquisition<A: AcquisitionFunction + ?Sized>(
        &self,
        gp: &GaussianProcess,
        acquisition: &A,
        ctx: AcqContext,
        bounds: &[(f64, f64)],
        extra_starts: &[&[f64]],
        interrupt: &dyn Interrupt,
    ) -> Result<Candidates> {
        if bounds.len() != gp.dim() {
            return Err(Error::invalid(
                "bounds",
                format!(
                    "has {} pairs but the GP has d = {} inputs",
                    bounds.len(),
                    gp.dim()
                ),
            ));
        }
        let obj = GpAcquisition::new(gp, acquisition, ctx);
        self.minimize(&obj, bounds, extra_starts, interrupt)
    }

    /// Minimize a closure `f(x, grad) -> value` (writing the gradient into `grad`) over
    /// `bounds`; returns the best point and its value.
    pub fn minimize_fn<F>(&self, f: F, bounds: &[(f64, f64)]) -> Result<(Vec<f64>, f64)>
    where
        F: Fn(&[f64], &mut [f64]) -> f64 + Sync,
    {
        let obj = FnObjective::new(bounds.len(), f);
        Ok(self.minimize(&obj, bounds, &[], &Never)?.into_best())
    }
}
