//! L-BFGS-B: limited-memory BFGS for smooth objectives under box bounds.
//!
//! This is the algorithm of Byrd, Lu, Nocedal and Zhu (1995), "A limited memory algorithm for
//! bound constrained optimization", with the projected subspace step of Morales and Nocedal
//! (2011, "L-BFGS-B 3.0"), i.e. the method behind `scipy.optimize.minimize(method="L-BFGS-B")`.
//! Each iteration
//!
//! 1. builds the compact limited-memory quasi-Newton model `B = θI − W M Wᵀ` with
//!    `W = [Y, θS]` (`n × 2k`, `k ≤ m` stored pairs) and the `2k × 2k` middle matrix `M`;
//! 2. finds the *generalized Cauchy point* `x^c`: the first local minimizer of the quadratic
//!    model along the projected steepest-descent path `P(x − t g)`, walking its breakpoints;
//!    variables that hit a bound on the way form the active set;
//! 3. minimizes the model over the remaining free variables (direct primal method, using the
//!    Sherman–Morrison–Woodbury form of the reduced inverse Hessian), projects that point onto
//!    the box and falls back to truncating the step if the projection is not a descent
//!    direction;
//! 4. runs a Moré–Thuente line search (strong Wolfe conditions, `c1`, `c2` of
//!    [`LbfgsOptions`]) along `d = x̄ − x`, with the step capped at the largest feasible step
//!    so every trial point lies in the box (the search is *not* a projected backtracking
//!    search: feasibility comes from the cap, exactly as in L-BFGS-B).
//!
//! Unbounded problems (no bounds, or all bounds infinite) skip the Cauchy step once memory
//! exists, so the iteration reduces to plain L-BFGS.
//!
//! Robustness beyond the reference code: a trial point whose value or gradient is NaN/±inf
//! is never accepted; the line search shrinks its maximum step to halfway between the best
//! finite step and the failed one and continues. A line search that fails (no acceptable
//! point within [`MAX_LINE_SEARCH_EVALS`] evaluations, or a non-descent direction) discards
//! the memory and retries from steepest descent, unless the model's predicted relative
//! decrease is already `<= ftol` (then the run ends with [`Termination::RelativeDecrease`]:
//! near the optimum f often cannot resolve the remaining decrease); only a failure with empty
//! memory ends the run with [`Termination::LineSearchFailed`]. The objective never increases from one
//! iterate to the next.
//!
//! Differences from scipy's Fortran code, on purpose: the curvature guard skips a pair when
//! `sᵀy <= ε yᵀy` (scipy: `sᵀy <= −ε gᵀs`), the default Armijo constant is `c1 = 1e-4`
//! (scipy: `1e-3`), and a line-search "warning" exit (rounding limits, `xtol`) is accepted only
//! if it lowers or keeps `f` at a new point. On the test problems (Rosenbrock 2-D/10-D, random
//! box QPs) iteration and evaluation counts equal scipy's.
//!
//! Cost per iteration: `O(n k²)` flops plus `O(k³)` for the `2k × 2k` systems; memory
//! `O(n m)`.
//!
//! ```
//! use bo_core::lbfgs::{LbfgsOptions, Termination, minimize};
//! // f(x) = (x0 − 3)² + (x1 + 1)² on [0, 2] × ℝ: the optimum (2, −1) has x0 on its bound.
//! let f = |x: &[f64], g: &mut [f64]| {
//!     g[0] = 2.0 * (x[0] - 3.0);
//!     g[1] = 2.0 * (x[1] + 1.0);
//!     Ok((x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2))
//! };
//! let bounds = [(0.0, 2.0), (f64::NEG_INFINITY, f64::INFINITY)];
//! let res = minimize(f, &[0.5, 0.5], Some(&bounds), &LbfgsOptions::default())?;
//! assert_eq!(res.x[0], 2.0);
//! assert!((res.x[1] + 1.0).abs() < 1e-9);
//! assert!(res.termination.is_success());
//! # Ok::<(), bo_core::Error>(())
//! ```

// Parallel arrays (x, g, d, bounds) indexed together read clearer with explicit indices.
#![allow(clippy::needless_range_loop)]

use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector};

use crate::cancel::{self, Interrupt, Never};
use crate::error::{Error, Result};

/// Most function evaluations one line search may use before it counts as failed (as in the
/// reference L-BFGS-B code).
pub const MAX_LINE_SEARCH_EVALS: usize = 20;

/// Largest step considered when no bound limits the step (the reference code's `big`).
const BIG_STEP: f64 = 1e10;

/// Moré–Thuente interval tolerance: stop when the bracket is shorter than `xtol` times its
/// upper end (the reference code uses 0.1).
const LS_XTOL: f64 = 0.1;

/// Options of [`minimize`].
///
/// `Default` gives `m = 10`, `gtol = 1e-8`, `ftol = 2.2e-9`, `max_iter = 1000`,
/// `max_fev = 15000`, `c1 = 1e-4`, `c2 = 0.9`.
#[derive(Debug, Clone)]
pub struct LbfgsOptions {
    /// Number of stored correction pairs `(s, y)` (the memory); must be `>= 1`. Default 10.
    pub m: usize,
    /// Stop when the infinity norm of the projected gradient is `<= gtol` (units of the
    /// gradient). Default `1e-8`.
    pub gtol: f64,
    /// Stop when the relative decrease `(f_k − f_{k+1}) / max(|f_k|, |f_{k+1}|, 1) <= ftol`
    /// (dimensionless; scipy's `factr * eps`). Default `2.2e-9`.
    pub ftol: f64,
    /// Most iterations (accepted line searches). Default 1000.
    pub max_iter: usize,
    /// Most objective evaluations, including the one at `x0`; must be `>= 1`. The run stops
    /// *before* exceeding it and returns the last accepted iterate. Default 15000.
    pub max_fev: usize,
    /// Sufficient-decrease (Armijo) constant of the strong Wolfe conditions, `0 < c1 < c2`.
    /// Default `1e-4`.
    pub c1: f64,
    /// Curvature constant of the strong Wolfe conditions, `c1 < c2 < 1`. Default `0.9`.
    pub c2: f64,
}

impl Default for LbfgsOptions {
    fn default() -> Self {
        LbfgsOptions {
            m: 10,
            gtol: 1e-8,
            ftol: 2.2e-9,
            max_iter: 1000,
            max_fev: 15000,
            c1: 1e-4,
            c2: 0.9,
        }
    }
}

impl LbfgsOptions {
    /// Check every field; the error names the offending field.
    pub fn validate(&self) -> Result<()> {
        if self.m == 0 {
            return Err(Error::invalid("m", "memory m must be >= 1, got 0"));
        }
        if self.gtol.is_nan() || self.gtol < 0.0 {
            return Err(Error::invalid(
                "gtol",
                format!(
                    "gtol must be a finite number >= 0 (or +inf), got {}",
                    self.gtol
                ),
            ));
        }
        if self.ftol.is_nan() || self.ftol < 0.0 {
            return Err(Error::invalid(
                "ftol",
                format!("ftol must be a number >= 0, got {}", self.ftol),
            ));
        }
        if self.max_fev == 0 {
            return Err(Error::invalid(
                "max_fev",
                "max_fev must be >= 1 (x0 itself needs one evaluation), got 0",
            ));
        }
        if !(self.c1 > 0.0 && self.c1 < 1.0) {
            return Err(Error::invalid(
                "c1",
                format!("c1 must lie in (0, 1), got {}", self.c1),
            ));
        }
        if !(self.c2 > self.c1 && self.c2 < 1.0) {
            return Err(Error::invalid(
                "c2",
                format!("c2 must lie in (c1, 1) = ({}, 1), got {}", self.c1, self.c2),
            ));
        }
        Ok(())
    }
}

/// Why [`minimize`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The projected-gradient infinity norm fell to `gtol` or below.
    GradientTolerance,
    /// The relative decrease of `f` in one iteration fell to `ftol` or below (or, after a
    /// line search that found no decrease, the model's predicted relative decrease did).
    RelativeDecrease,
    /// `max_iter` iterations were done.
    MaxIterations,
    /// Another evaluation would have exceeded `max_fev`.
    MaxEvaluations,
    /// No acceptable step was found even along the steepest-descent direction (usually at
    /// the optimum within rounding, or because of a non-smooth / inconsistent gradient).
    LineSearchFailed,
}

impl Termination {
    /// True for the two convergence criteria (`GradientTolerance`, `RelativeDecrease`).
    pub fn is_success(&self) -> bool {
        matches!(
            self,
            Termination::GradientTolerance | Termination::RelativeDecrease
        )
    }

    /// A human-readable reason, worded like scipy's L-BFGS-B messages.
    pub fn message(&self) -> &'static str {
        match self {
            Termination::GradientTolerance => "CONVERGENCE: NORM OF PROJECTED GRADIENT <= PGTOL",
            Termination::RelativeDecrease => "CONVERGENCE: RELATIVE REDUCTION OF F <= FACTR*EPSMCH",
            Termination::MaxIterations => "STOP: TOTAL NO. OF ITERATIONS REACHED LIMIT",
            Termination::MaxEvaluations => "STOP: TOTAL NO. OF F,G EVALUATIONS EXCEEDS LIMIT",
            Termination::LineSearchFailed => "ABNORMAL: LINE SEARCH FAILED",
        }
    }
}

/// Outcome of [`minimize`].
#[derive(Debug, Clone)]
pub struct LbfgsResult {
    /// The final iterate (length `n`, inside the box).
    pub x: Vec<f64>,
    /// The objective at `x` (finite).
    pub f: f64,
    /// The gradient at `x` (length `n`, finite).
    pub grad: Vec<f64>,
    /// Infinity norm of the projected gradient at `x`.
    pub grad_norm: f64,
    /// Iterations done (accepted line searches).
    pub nit: usize,
    /// Objective evaluations done, including the one at `x0`.
    pub nfev: usize,
    /// Why the run stopped.
    pub termination: Termination,
}

/// Validated box: `lo[i] <= hi[i]`, either may be infinite.
struct BoxBounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Some bound is finite (the Cauchy step is needed every iteration).
    constrained: bool,
    /// Every variable has both bounds finite.
    boxed: bool,
}

impl BoxBounds {
    fn new(n: usize, bounds: Option<&[(f64, f64)]>) -> Result<Self> {
        let (lo, hi): (Vec<f64>, Vec<f64>) = match bounds {
            None => (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]),
            Some(b) => {
                if b.len() != n {
                    return Err(Error::invalid(
                        "bounds",
                        format!(
                            "need one (lo, hi) pair per dimension: x0 has {n} entries, bounds has {}",
                            b.len()
                        ),
                    ));
                }
                for (i, &(l, h)) in b.iter().enumerate() {
                    if l.is_nan() || h.is_nan() {
                        return Err(Error::invalid(
                            "bounds",
                            format!("bounds[{i}] = ({l}, {h}) contains NaN"),
                        ));
                    }
                    if l > h {
                        return Err(Error::invalid(
                            "bounds",
                            format!("bounds[{i}] = ({l}, {h}) has lo > hi"),
                        ));
                    }
                    if l == f64::INFINITY || h == f64::NEG_INFINITY {
                        return Err(Error::invalid(
                            "bounds",
                            format!("bounds[{i}] = ({l}, {h}) leaves no finite point"),
                        ));
                    }
                }
                b.iter().copied().unzip()
            }
        };
        let constrained = lo.iter().chain(hi.iter()).any(|v| v.is_finite());
        let boxed = lo
            .iter()
            .zip(&hi)
            .all(|(l, h)| l.is_finite() && h.is_finite());
        Ok(BoxBounds {
            lo,
            hi,
            constrained,
            boxed,
        })
    }

    fn project(&self, x: &mut [f64]) {
        for ((xi, &l), &h) in x.iter_mut().zip(&self.lo).zip(&self.hi) {
            *xi = xi.clamp(l, h);
        }
    }

    /// Infinity norm of the projected gradient `P(x − g) − x` (componentwise clipped `g`).
    fn projected_grad_norm(&self, x: &[f64], g: &[f64]) -> f64 {
        let mut norm = 0.0_f64;
        for i in 0..x.len() {
            let mut gi = g[i];
            if gi < 0.0 {
                gi = gi.max(x[i] - self.hi[i]);
            } else {
                gi = gi.min(x[i] - self.lo[i]);
            }
            norm = norm.max(gi.abs());
        }
        norm
    }

    /// Largest `t` with `x + t d` inside the box (at most [`BIG_STEP`]).
    fn max_step(&self, x: &[f64], d: &[f64]) -> f64 {
        let mut stpmx = BIG_STEP;
        for i in 0..x.len() {
            let a1 = d[i];
            if a1 < 0.0 && self.lo[i].is_finite() {
                let a2 = self.lo[i] - x[i];
                if a2 >= 0.0 {
                    stpmx = 0.0;
                } else if a1 * stpmx < a2 {
                    stpmx = a2 / a1;
                }
            } else if a1 > 0.0 && self.hi[i].is_finite() {
                let a2 = self.hi[i] - x[i];
                if a2 <= 0.0 {
                    stpmx = 0.0;
                } else if a1 * stpmx > a2 {
                    stpmx = a2 / a1;
                }
            }
        }
        stpmx
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The limited memory: the last `k <= m` pairs and the matrices of the compact form.
struct Memory {
    m: usize,
    /// Maintain the compact form (`SᵀS`, `SᵀY`, `M`, `M⁻¹`). Only bounded problems need
    /// it; unbounded ones use the two-loop recursion, which gives the same direction
    /// `−B⁻¹g` in `O(nk)` instead of `O(nk²)`.
    compact: bool,
    s: VecDeque<Vec<f64>>,
    y: VecDeque<Vec<f64>>,
    /// `1 / s_jᵀy_j` per pair (two-loop recursion).
    rho: VecDeque<f64>,
    /// `SᵀS` (`k × k`).
    ss: DMatrix<f64>,
    /// `SᵀY` (`k × k`), `sy[(i, j)] = s_iᵀ y_j`.
    sy: DMatrix<f64>,
    /// Scaling `θ = yᵀy / sᵀy` of the newest pair (1 with empty memory).
    theta: f64,
    /// Middle matrix `M` (`2k × 2k`) of `B = θI − W M Wᵀ`.
    mid: DMatrix<f64>,
    /// `M⁻¹ = [[−D, Lᵀ], [L, θ SᵀS]]` (`2k × 2k`).
    mid_inv: DMatrix<f64>,
}

impl Memory {
    fn new(m: usize, compact: bool) -> Self {
        Memory {
            m,
            compact,
            s: VecDeque::with_capacity(m),
            y: VecDeque::with_capacity(m),
            rho: VecDeque::with_capacity(m),
            ss: DMatrix::zeros(0, 0),
            sy: DMatrix::zeros(0, 0),
            theta: 1.0,
            mid: DMatrix::zeros(0, 0),
            mid_inv: DMatrix::zeros(0, 0),
        }
    }

    fn len(&self) -> usize {
        self.s.len()
    }

    fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    fn reset(&mut self) {
        *self = Memory::new(self.m, self.compact);
    }

    /// Add a pair (caller checked the curvature `sᵀy > 0`). Returns false if the middle
    /// matrix cannot be formed (then the caller resets the memory).
    fn push(&mut self, s: Vec<f64>, y: Vec<f64>) -> bool {
        let yy = dot(&y, &y);
        let sty = dot(&s, &y);
        let drop = usize::from(self.s.len() == self.m);
        if drop == 1 {
            self.s.pop_front();
            self.y.pop_front();
            self.rho.pop_front();
        }
        self.s.push_back(s);
        self.y.push_back(y);
        self.rho.push_back(1.0 / sty);
        if !self.compact {
            self.theta = yy / sty;
            return self.theta.is_finite() && self.theta > 0.0;
        }
        let k = self.s.len();
        let new = k - 1;
        let (s_all, y_all) = (&self.s, &self.y);
        let ss = DMatrix::from_fn(k, k, |i, j| {
            if i < new && j < new {
                self.ss[(i + drop, j + drop)]
            } else {
                dot(&s_all[i], &s_all[j])
            }
        });
        let sy = DMatrix::from_fn(k, k, |i, j| {
            if i < new && j < new {
                self.sy[(i + drop, j + drop)]
            } else {
                dot(&s_all[i], &y_all[j])
            }
        });
        self.ss = ss;
        self.sy = sy;
        self.theta = yy / sty;
        self.form_middle()
    }

    /// Form `M⁻¹ = [[−D, Lᵀ], [L, θSᵀS]]` and `M` from `SᵀS`, `SᵀY`, `θ`. `M` comes from the
    /// block inverse through the Schur complement `T = θSᵀS + L D⁻¹ Lᵀ` (SPD, Cholesky), as
    /// in the reference code, rather than from inverting the indefinite `M⁻¹` directly:
    /// `M₂₂ = T⁻¹`, `M₁₂ = D⁻¹LᵀT⁻¹ = M₂₁ᵀ`, `M₁₁ = −D⁻¹ + D⁻¹LᵀT⁻¹LD⁻¹`.
    fn form_middle(&mut self) -> bool {
        let k = self.len();
        let theta = self.theta;
        let dinv: Vec<f64> = (0..k).map(|i| 1.0 / self.sy[(i, i)]).collect();
        if dinv.iter().any(|&d| !(d > 0.0 && d.is_finite())) {
            return false;
        }
        let lower = DMatrix::from_fn(k, k, |i, j| if i > j { self.sy[(i, j)] } else { 0.0 });
        // ld = L D⁻¹ (columns scaled).
        let ld = DMatrix::from_fn(k, k, |i, j| lower[(i, j)] * dinv[j]);
        let t = &self.ss * theta + &ld * lower.transpose();
        let Some(chol) = t.cholesky() else {
            return false;
        };
        let tinv = chol.inverse();
        let m12 = ld.transpose() * &tinv;
        let mut m11 = &m12 * &ld;
        for i in 0..k {
            m11[(i, i)] -= dinv[i];
        }
        let mut mid = DMatrix::zeros(2 * k, 2 * k);
        let mut mid_inv = DMatrix::zeros(2 * k, 2 * k);
        for j in 0..k {
            for i in 0..k {
                // Symmetrize away rounding.
                mid[(i, j)] = 0.5 * (m11[(i, j)] + m11[(j, i)]);
                mid[(i, k + j)] = m12[(i, j)];
                mid[(k + j, i)] = m12[(i, j)];
                mid[(k + i, k + j)] = 0.5 * (tinv[(i, j)] + tinv[(j, i)]);
                mid_inv[(k + i, k + j)] = theta * self.ss[(i, j)];
                mid_inv[(k + i, j)] = lower[(i, j)];
                mid_inv[(j, k + i)] = lower[(i, j)];
            }
            mid_inv[(j, j)] = -self.sy[(j, j)];
        }
        if mid.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.mid = mid;
        self.mid_inv = mid_inv;
        true
    }

    /// Row `i` of `W = [Y, θS]` (length `2k`).
    fn w_row(&self, i: usize, out: &mut [f64]) {
        let k = self.len();
        for j in 0..k {
            out[j] = self.y[j][i];
            out[k + j] = self.theta * self.s[j][i];
        }
    }

    /// `−H g` by the two-loop recursion (Nocedal & Wright Alg. 7.4) with `H₀ = I/θ`, the
    /// same scaling as the compact form.
    fn two_loop(&self, g: &[f64]) -> Vec<f64> {
        let k = self.len();
        let mut q = g.to_vec();
        let mut alpha = vec![0.0; k];
        for j in (0..k).rev() {
            alpha[j] = self.rho[j] * dot(&self.s[j], &q);
            for (qi, yi) in q.iter_mut().zip(&self.y[j]) {
                *qi -= alpha[j] * yi;
            }
        }
        for qi in q.iter_mut() {
            *qi /= self.theta;
        }
        for j in 0..k {
            let beta = self.rho[j] * dot(&self.y[j], &q);
            for (qi, si) in q.iter_mut().zip(&self.s[j]) {
                *qi += (alpha[j] - beta) * si;
            }
        }
        q.iter_mut().for_each(|v| *v = -*v);
        q
    }

    /// `dᵀ B d = θ dᵀd − (Wᵀd)ᵀ M (Wᵀd)` for the compact model `B`.
    fn quad_form(&self, d: &[f64]) -> f64 {
        let k = self.len();
        let mut wtd = vec![0.0; 2 * k];
        for j in 0..k {
            wtd[j] = dot(&self.y[j], d);
            wtd[k + j] = self.theta * dot(&self.s[j], d);
        }
        let mut mw = vec![0.0; 2 * k];
        self.mid_times(&wtd, &mut mw);
        self.theta * dot(d, d) - dot(&wtd, &mw)
    }

    /// `out = M v` (`M` is symmetric, so row `i` is the contiguous column `i`).
    fn mid_times(&self, v: &[f64], out: &mut [f64]) {
        let k2 = v.len();
        let data = self.mid.as_slice();
        for (i, o) in out.iter_mut().enumerate() {
            *o = dot(&data[i * k2..(i + 1) * k2], v);
        }
    }
}

/// Generalized Cauchy point. Returns `(x^c, c = Wᵀ(x^c − x), free)`, or `None` if the model
/// curvature is not positive (the caller resets the memory).
fn cauchy_point(
    x: &[f64],
    g: &[f64],
    bx: &BoxBounds,
    mem: &Memory,
) -> Option<(Vec<f64>, Vec<f64>, Vec<bool>)> {
    let n = x.len();
    let k2 = 2 * mem.len();
    let theta = mem.theta;
    let mut xcp = x.to_vec();
    let mut d = vec![0.0; n];
    let mut free = vec![true; n];
    let mut breaks: Vec<(f64, usize)> = Vec::new();
    // True while every moving variable eventually meets a bound.
    let mut bnded = true;
    let mut f1 = 0.0;
    for i in 0..n {
        let (lo, hi, gi) = (bx.lo[i], bx.hi[i], g[i]);
        if lo == hi || (x[i] <= lo && gi >= 0.0) || (x[i] >= hi && gi <= 0.0) {
            // Fixed, or on a bound with the gradient pushing outwards: stays put, active.
            free[i] = false;
            continue;
        }
        if gi == 0.0 {
            continue;
        }
        d[i] = -gi;
        f1 -= gi * gi;
        let t = if gi < 0.0 {
            (hi - x[i]) / -gi
        } else {
            (x[i] - lo) / gi
        };
        if t.is_finite() {
            breaks.push((t, i));
        } else {
            bnded = false;
        }
    }
    let mut c = vec![0.0; k2];
    if f1 == 0.0 {
        return Some((xcp, c, free));
    }
    // p = Wᵀ d.
    let mut p = vec![0.0; k2];
    let mut wrow = vec![0.0; k2];
    for i in 0..n {
        if d[i] != 0.0 {
            mem.w_row(i, &mut wrow);
            for j in 0..k2 {
                p[j] += wrow[j] * d[i];
            }
        }
    }
    let mut v = vec![0.0; k2];
    mem.mid_times(&p, &mut v);
    let mut f2 = -theta * f1 - dot(&p, &v);
    if !(f2 > 0.0 && f2.is_finite()) {
        return None;
    }
    let f2_org = f2;
    let mut dtm = -f1 / f2;
    let mut tsum = 0.0;
    let mut t_old = 0.0;
    breaks.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nbreak = breaks.len();
    let mut idx = 0;
    while idx < nbreak {
        let (tj, b) = breaks[idx];
        let dt = tj - t_old;
        if dtm < dt {
            break;
        }
        tsum += dt;
        idx += 1;
        let dib = d[b];
        d[b] = 0.0;
        let zb = if dib > 0.0 {
            xcp[b] = bx.hi[b];
            bx.hi[b] - x[b]
        } else {
            xcp[b] = bx.lo[b];
            bx.lo[b] - x[b]
        };
        free[b] = false;
        if idx == nbreak && nbreak == n {
            // Every variable is on a bound: x^c is a vertex.
            for j in 0..k2 {
                c[j] += dt * p[j];
            }
            return Some((xcp, c, free));
        }
        let dib2 = dib * dib;
        f1 += dt * f2 + dib2 - theta * dib * zb;
        f2 -= theta * dib2;
        if k2 > 0 {
            for j in 0..k2 {
                c[j] += dt * p[j];
            }
            mem.w_row(b, &mut wrow);
            mem.mid_times(&wrow, &mut v);
            let wmc = dot(&c, &v);
            let wmp = dot(&p, &v);
            let wmw = dot(&wrow, &v);
            for j in 0..k2 {
                p[j] -= dib * wrow[j];
            }
            f1 += dib * wmc;
            f2 += 2.0 * dib * wmp - dib2 * wmw;
        }
        f2 = f2.max(f64::EPSILON * f2_org);
        t_old = tj;
        if idx < nbreak || !bnded {
            dtm = -f1 / f2;
        } else {
            dtm = 0.0;
        }
    }
    let dtm = dtm.max(0.0);
    tsum += dtm;
    for i in 0..n {
        if d[i] != 0.0 {
            xcp[i] = (x[i] + tsum * d[i]).clamp(bx.lo[i], bx.hi[i]);
        }
    }
    for j in 0..k2 {
        c[j] += dtm * p[j];
    }
    Some((xcp, c, free))
}

/// Minimize the model over the free variables starting from `x^c` (overwritten with the
/// subspace point `x̄`). Returns false if the reduced system is singular.
fn subspace_min(
    x: &[f64],
    g: &[f64],
    bx: &BoxBounds,
    mem: &Memory,
    xcp: &mut [f64],
    c: &[f64],
    free: &[bool],
) -> bool {
    let k2 = 2 * mem.len();
    let theta = mem.theta;
    let free_idx: Vec<usize> = (0..x.len()).filter(|&i| free[i]).collect();
    if free_idx.is_empty() || k2 == 0 {
        return true;
    }
    let k = mem.len();
    let nf = free_idx.len();
    // A = Zᵀ W (free rows of W = [Y, θS]), filled column by column (column-major storage).
    let mut amat = DMatrix::zeros(nf, k2);
    for j in 0..k {
        let (yj, sj) = (&mem.y[j], &mem.s[j]);
        for (row, &i) in free_idx.iter().enumerate() {
            amat[(row, j)] = yj[i];
            amat[(row, k + j)] = theta * sj[i];
        }
    }
    // Reduced gradient r = Zᵀ(g + θ(x^c − x) − W M c); then with q = Aᵀ r and
    // N = M⁻¹ − AᵀA/θ: B̂⁻¹ r = r/θ + A N⁻¹ q / θ² (Sherman–Morrison–Woodbury).
    let mut r = DVector::from_fn(nf, |row, _| {
        let i = free_idx[row];
        g[i] + theta * (xcp[i] - x[i])
    });
    if c.iter().any(|&v| v != 0.0) {
        let mut mc = vec![0.0; k2];
        mem.mid_times(c, &mut mc);
        r -= &amat * DVector::from_column_slice(&mc);
    }
    let q = amat.tr_mul(&r);
    let nmat = &mem.mid_inv - amat.tr_mul(&amat) / theta;
    let Some(z) = nmat.lu().solve(&q) else {
        return false;
    };
    if z.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let az = &amat * z;
    let mut du: Vec<f64> = (0..nf)
        .map(|row| -(r[row] / theta + az[row] / (theta * theta)))
        .collect();
    // L-BFGS-B 3.0: project x^c + du onto the box; keep it if it is a descent direction.
    let saved: Vec<f64> = xcp.to_vec();
    for (pos, &i) in free_idx.iter().enumerate() {
        xcp[i] = (xcp[i] + du[pos]).clamp(bx.lo[i], bx.hi[i]);
    }
    let dd_p: f64 = (0..x.len()).map(|i| (xcp[i] - x[i]) * g[i]).sum();
    if dd_p <= 0.0 {
        return true;
    }
    // Otherwise truncate: the longest feasible step alpha <= 1 along du from x^c.
    xcp.copy_from_slice(&saved);
    let mut alpha = 1.0_f64;
    let mut ibd = None;
    for (pos, &i) in free_idx.iter().enumerate() {
        let dk = du[pos];
        let mut temp1 = alpha;
        if dk < 0.0 && bx.lo[i].is_finite() {
            let temp2 = bx.lo[i] - xcp[i];
            if temp2 >= 0.0 {
                temp1 = 0.0;
            } else if dk * alpha < temp2 {
                temp1 = temp2 / dk;
            }
        } else if dk > 0.0 && bx.hi[i].is_finite() {
            let temp2 = bx.hi[i] - xcp[i];
            if temp2 <= 0.0 {
                temp1 = 0.0;
            } else if dk * alpha > temp2 {
                temp1 = temp2 / dk;
            }
        }
        if temp1 < alpha {
            alpha = temp1;
            ibd = Some(pos);
        }
    }
    if alpha < 1.0
        && let Some(pos) = ibd
    {
        let i = free_idx[pos];
        xcp[i] = if du[pos] > 0.0 { bx.hi[i] } else { bx.lo[i] };
        du[pos] = 0.0;
    }
    for (pos, &i) in free_idx.iter().enumerate() {
        xcp[i] = (xcp[i] + alpha * du[pos]).clamp(bx.lo[i], bx.hi[i]);
    }
    true
}

/// What the Moré–Thuente search asks for next.
enum LsTask {
    /// Evaluate at the updated step.
    Evaluate,
    /// The strong Wolfe conditions hold.
    Converged,
    /// The search cannot progress (rounding, tolerance, or a step limit reached).
    Warning,
}

/// State of the Moré–Thuente line search (MINPACK-2 `dcsrch`), in terms of the step `stp`,
/// `φ(stp) = f(x + stp d)` and `φ'(stp) = ∇f(x + stp d)ᵀ d`.
struct MoreThuente {
    c2: f64,
    stpmin: f64,
    stpmax: f64,
    brackt: bool,
    stage: u8,
    finit: f64,
    ginit: f64,
    gtest: f64,
    width: f64,
    width1: f64,
    stx: f64,
    fx: f64,
    gx: f64,
    sty: f64,
    fy: f64,
    gy: f64,
    stmin: f64,
    stmax: f64,
}

impl MoreThuente {
    /// Start at `φ(0) = finit`, `φ'(0) = ginit < 0`, first trial `stp` in `[stpmin, stpmax]`.
    fn new(finit: f64, ginit: f64, stp: f64, c1: f64, c2: f64, stpmin: f64, stpmax: f64) -> Self {
        let width = stpmax - stpmin;
        MoreThuente {
            c2,
            stpmin,
            stpmax,
            brackt: false,
            stage: 1,
            finit,
            ginit,
            gtest: c1 * ginit,
            width,
            width1: width / 0.5,
            stx: 0.0,
            fx: finit,
            gx: ginit,
            sty: 0.0,
            fy: finit,
            gy: ginit,
            stmin: 0.0,
            stmax: stp + 4.0 * stp,
        }
    }

    /// A trial at `bad` gave a non-finite value: never go that far again. Returns the next
    /// trial, halfway between the best finite step and `bad`.
    fn reject_nonfinite(&mut self, bad: f64) -> f64 {
        let next = self.stx + 0.5 * (bad - self.stx);
        self.stpmax = self.stpmax.min(next).max(self.stpmin);
        self.stmax = self.stmax.min(self.stpmax);
        self.stmin = self.stmin.min(self.stmax);
        self.stpmax
    }

    /// Feed `φ(stp) = f`, `φ'(stp) = g`; on `Evaluate`, `stp` holds the next trial step.
    fn iterate(&mut self, f: f64, g: f64, stp: &mut f64) -> LsTask {
        let ftest = self.finit + *stp * self.gtest;
        if self.stage == 1 && f <= ftest && g >= 0.0 {
            self.stage = 2;
        }
        if f <= ftest && g.abs() <= self.c2 * (-self.ginit) {
            return LsTask::Converged;
        }
        if (self.brackt
            && (*stp <= self.stmin
                || *stp >= self.stmax
                || self.stmax - self.stmin <= LS_XTOL * self.stmax))
            || (*stp == self.stpmax && f <= ftest && g <= self.gtest)
            || (*stp == self.stpmin && (f > ftest || g >= self.gtest))
        {
            return LsTask::Warning;
        }
        // In stage 1, while the decrease is not sufficient but f is lower, work with the
        // modified function ψ(t) = φ(t) − φ(0) − t·gtest (Moré–Thuente §3).
        if self.stage == 1 && f <= self.fx && f > ftest {
            let fm = f - *stp * self.gtest;
            let mut fxm = self.fx - self.stx * self.gtest;
            let mut fym = self.fy - self.sty * self.gtest;
            let gm = g - self.gtest;
            let mut gxm = self.gx - self.gtest;
            let mut gym = self.gy - self.gtest;
            dcstep(
                &mut self.stx,
                &mut fxm,
                &mut gxm,
                &mut self.sty,
                &mut fym,
                &mut gym,
                stp,
                fm,
                gm,
                &mut self.brackt,
                self.stmin,
                self.stmax,
            );
            self.fx = fxm + self.stx * self.gtest;
            self.fy = fym + self.sty * self.gtest;
            self.gx = gxm + self.gtest;
            self.gy = gym + self.gtest;
        } else {
            dcstep(
                &mut self.stx,
                &mut self.fx,
                &mut self.gx,
                &mut self.sty,
                &mut self.fy,
                &mut self.gy,
                stp,
                f,
                g,
                &mut self.brackt,
                self.stmin,
                self.stmax,
            );
        }
        if self.brackt {
            // Force a sufficient shrink of the bracket (bisection fallback).
            if (self.sty - self.stx).abs() >= 0.66 * self.width1 {
                *stp = self.stx + 0.5 * (self.sty - self.stx);
            }
            self.width1 = self.width;
            self.width = (self.sty - self.stx).abs();
            self.stmin = self.stx.min(self.sty);
            self.stmax = self.stx.max(self.sty);
        } else {
            self.stmin = *stp + 1.1 * (*stp - self.stx);
            self.stmax = *stp + 4.0 * (*stp - self.stx);
        }
        *stp = stp.max(self.stpmin).min(self.stpmax);
        if self.brackt
            && (*stp <= self.stmin
                || *stp >= self.stmax
                || self.stmax - self.stmin <= LS_XTOL * self.stmax)
        {
            *stp = self.stx;
        }
        LsTask::Evaluate
    }
}

/// One safeguarded cubic/quadratic step of Moré–Thuente (MINPACK-2 `dcstep`): updates the
/// interval `[stx, sty]` known to contain a step satisfying the conditions and computes the
/// next trial `stp` within `[stpmin, stpmax]`.
#[allow(clippy::too_many_arguments)]
fn dcstep(
    stx: &mut f64,
    fx: &mut f64,
    dx: &mut f64,
    sty: &mut f64,
    fy: &mut f64,
    dy: &mut f64,
    stp: &mut f64,
    fp: f64,
    dp: f64,
    brackt: &mut bool,
    stpmin: f64,
    stpmax: f64,
) {
    let sgnd = dp * (*dx / dx.abs());
    let stpf;
    if fp > *fx {
        // Case 1: higher value, the minimum is bracketed.
        let theta = 3.0 * (*fx - fp) / (*stp - *stx) + *dx + dp;
        let s = theta.abs().max(dx.abs()).max(dp.abs());
        let mut gamma = s * ((theta / s).powi(2) - (*dx / s) * (dp / s)).sqrt();
        if *stp < *stx {
            gamma = -gamma;
        }
        let p = (gamma - *dx) + theta;
        let q = ((gamma - *dx) + gamma) + dp;
        let r = p / q;
        let stpc = *stx + r * (*stp - *stx);
        let stpq = *stx + ((*dx / ((*fx - fp) / (*stp - *stx) + *dx)) / 2.0) * (*stp - *stx);
        stpf = if (stpc - *stx).abs() < (stpq - *stx).abs() {
            stpc
        } else {
            stpc + (stpq - stpc) / 2.0
        };
        *brackt = true;
    } else if sgnd < 0.0 {
        // Case 2: lower value, derivatives of opposite sign: bracketed.
        let theta = 3.0 * (*fx - fp) / (*stp - *stx) + *dx + dp;
        let s = theta.abs().max(dx.abs()).max(dp.abs());
        let mut gamma = s * ((theta / s).powi(2) - (*dx / s) * (dp / s)).sqrt();
        if *stp > *stx {
            gamma = -gamma;
        }
        let p = (gamma - dp) + theta;
        let q = ((gamma - dp) + gamma) + *dx;
        let r = p / q;
        let stpc = *stp + r * (*stx - *stp);
        let stpq = *stp + (dp / (dp - *dx)) * (*stx - *stp);
        stpf = if (stpc - *stp).abs() > (stpq - *stp).abs() {
            stpc
        } else {
            stpq
        };
        *brackt = true;
    } else if dp.abs() < dx.abs() {
        // Case 3: lower value, same sign, derivative magnitude decreases.
        let theta = 3.0 * (*fx - fp) / (*stp - *stx) + *dx + dp;
        let s = theta.abs().max(dx.abs()).max(dp.abs());
        let mut gamma = s * 0.0_f64
            .max((theta / s).powi(2) - (*dx / s) * (dp / s))
            .sqrt();
        if *stp > *stx {
            gamma = -gamma;
        }
        let p = (gamma - dp) + theta;
        let q = (gamma + (*dx - dp)) + gamma;
        let r = p / q;
        let stpc = if r < 0.0 && gamma != 0.0 {
            *stp + r * (*stx - *stp)
        } else if *stp > *stx {
            stpmax
        } else {
            stpmin
        };
        let stpq = *stp + (dp / (dp - *dx)) * (*stx - *stp);
        if *brackt {
            let mut sf = if (stpc - *stp).abs() < (stpq - *stp).abs() {
                stpc
            } else {
                stpq
            };
            if *stp > *stx {
                sf = sf.min(*stp + 0.66 * (*sty - *stp));
            } else {
                sf = sf.max(*stp + 0.66 * (*sty - *stp));
            }
            stpf = sf;
        } else {
            let sf = if (stpc - *stp).abs() > (stpq - *stp).abs() {
                stpc
            } else {
                stpq
            };
            stpf = sf.min(stpmax).max(stpmin);
        }
    } else {
        // Case 4: lower value, same sign, derivative magnitude does not decrease.
        stpf = if *brackt {
            let theta = 3.0 * (fp - *fy) / (*sty - *stp) + *dy + dp;
            let s = theta.abs().max(dy.abs()).max(dp.abs());
            let mut gamma = s * ((theta / s).powi(2) - (*dy / s) * (dp / s)).sqrt();
            if *stp > *sty {
                gamma = -gamma;
            }
            let p = (gamma - dp) + theta;
            let q = ((gamma - dp) + gamma) + *dy;
            let r = p / q;
            *stp + r * (*sty - *stp)
        } else if *stp > *stx {
            stpmax
        } else {
            stpmin
        };
    }
    // Update the interval that contains a minimizer.
    if fp > *fx {
        *sty = *stp;
        *fy = fp;
        *dy = dp;
    } else {
        if sgnd < 0.0 {
            *sty = *stx;
            *fy = *fx;
            *dy = *dx;
        }
        *stx = *stp;
        *fx = fp;
        *dx = dp;
    }
    *stp = stpf;
}

/// Result of one line search.
enum LineSearch {
    /// Accepted point: x, f, grad.
    Accepted(Vec<f64>, f64, Vec<f64>),
    /// No acceptable point.
    Failed,
    /// `max_fev` reached during the search.
    OutOfEvaluations,
}

/// Search along `d` from `x` (value `fx`, gradient `g`); every trial point lies in the box.
#[allow(clippy::too_many_arguments)]
fn line_search<F>(
    f: &mut F,
    x: &[f64],
    fx: f64,
    g: &[f64],
    d: &[f64],
    bx: &BoxBounds,
    first_iteration: bool,
    opts: &LbfgsOptions,
    nfev: &mut usize,
) -> Result<LineSearch>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
{
    let n = x.len();
    let gd = dot(g, d);
    // Also catches NaN.
    if gd.is_nan() || gd >= 0.0 {
        return Ok(LineSearch::Failed);
    }
    let stpmax = if !bx.constrained {
        BIG_STEP
    } else if first_iteration {
        1.0
    } else {
        bx.max_step(x, d)
    };
    if stpmax.is_nan() || stpmax <= 0.0 {
        return Ok(LineSearch::Failed);
    }
    let dnorm = dot(d, d).sqrt();
    let mut stp = if first_iteration && !bx.boxed {
        (1.0 / dnorm).min(stpmax)
    } else {
        1.0_f64.min(stpmax)
    };
    let mut ls = MoreThuente::new(fx, gd, stp, opts.c1, opts.c2, 0.0, stpmax);
    let mut xt = vec![0.0; n];
    let mut gt = vec![0.0; n];
    for _ in 0..MAX_LINE_SEARCH_EVALS {
        if *nfev >= opts.max_fev {
            return Ok(LineSearch::OutOfEvaluations);
        }
        for i in 0..n {
            xt[i] = x[i] + stp * d[i];
        }
        bx.project(&mut xt);
        let ft = f(&xt, &mut gt)?;
        *nfev += 1;
        if !ft.is_finite() || gt.iter().any(|v| !v.is_finite()) {
            stp = ls.reject_nonfinite(stp);
            if stp.is_nan() || stp <= 0.0 {
                return Ok(LineSearch::Failed);
            }
            continue;
        }
        let dg = dot(&gt, d);
        match ls.iterate(ft, dg, &mut stp) {
            LsTask::Evaluate => {}
            LsTask::Converged => return Ok(LineSearch::Accepted(xt, ft, gt)),
            LsTask::Warning => {
                // Accept only real progress: never a higher value, never the start point.
                return Ok(if ft <= fx && xt.as_slice() != x {
                    LineSearch::Accepted(xt, ft, gt)
                } else {
                    LineSearch::Failed
                });
            }
        }
    }
    Ok(LineSearch::Failed)
}

/// Search direction `d = x̄ − x` (Cauchy point, then subspace minimization), or `None`
/// when the model is numerically unusable (the caller resets the memory).
fn search_direction(x: &[f64], g: &[f64], bx: &BoxBounds, mem: &Memory) -> Option<Vec<f64>> {
    if !bx.constrained && !mem.is_empty() {
        // No bounds: the Cauchy point is x itself and every variable is free, so the
        // subspace step is the plain quasi-Newton step.
        let d = mem.two_loop(g);
        return d.iter().all(|v| v.is_finite()).then_some(d);
    }
    let (mut xbar, c, free) = cauchy_point(x, g, bx, mem)?;
    if !mem.is_empty() && !subspace_min(x, g, bx, mem, &mut xbar, &c, &free) {
        return None;
    }
    Some(xbar.iter().zip(x).map(|(a, b)| a - b).collect())
}

/// Minimize `f` over the box `bounds` by L-BFGS-B (see the module docs).
///
/// `f(x, grad) -> Result<f64>` receives `x` (length `n`) and writes the gradient into `grad`
/// (length `n`), returning the value. An `Err` from `f` (e.g. [`Error::Aborted`]) stops the
/// run at once and is returned unchanged.
///
/// `bounds`: `None` (unbounded) or one `(lo, hi)` per dimension with `lo <= hi`; `lo` may be
/// `-inf`, `hi` may be `+inf`. `x0` (length `n >= 1`, finite) is projected into the box
/// first.
///
/// Errors: [`Error::InvalidArgument`] for a non-finite or empty `x0`, a bounds length
/// mismatch, NaN bounds, `lo > hi`, or invalid options; [`Error::NonFinite`] if `f` or its
/// gradient is not finite at the (projected) start point.
pub fn minimize<F>(
    f: F,
    x0: &[f64],
    bounds: Option<&[(f64, f64)]>,
    opts: &LbfgsOptions,
) -> Result<LbfgsResult>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
{
    minimize_with_interrupt(f, x0, bounds, opts, &Never)
}

/// [`minimize`] that polls `interrupt` before every iteration and stops with
/// [`Error::Interrupted`] once it fires ([`crate::cancel`]); the iterate reached so far is
/// dropped.
pub fn minimize_with_interrupt<F>(
    mut f: F,
    x0: &[f64],
    bounds: Option<&[(f64, f64)]>,
    opts: &LbfgsOptions,
    interrupt: &dyn Interrupt,
) -> Result<LbfgsResult>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
{
    opts.validate()?;
    let n = x0.len();
    if n == 0 {
        return Err(Error::invalid(
            "x0",
            "x0 is empty; need at least one variable",
        ));
    }
    if let Some((i, v)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::invalid("x0", format!("x0[{i}] = {v} is not finite")));
    }
    let bx = BoxBounds::new(n, bounds)?;
    let mut x = x0.to_vec();
    bx.project(&mut x);
    let mut g = vec![0.0; n];
    let mut fx = f(&x, &mut g)?;
    let mut nfev = 1;
    if !fx.is_finite() || g.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            what: format!(
                "the objective or its gradient at the (projected) start point x0 (f = {fx})"
            ),
        });
    }
    let mut mem = Memory::new(opts.m, bx.constrained);
    let mut nit = 0;
    let finish = |x: Vec<f64>, f: f64, g: Vec<f64>, nit, nfev, termination| {
        let grad_norm = bx.projected_grad_norm(&x, &g);
        Ok(LbfgsResult {
            x,
            f,
            grad: g,
            grad_norm,
            nit,
            nfev,
            termination,
        })
    };
    if bx.projected_grad_norm(&x, &g) <= opts.gtol {
        return finish(x, fx, g, nit, nfev, Termination::GradientTolerance);
    }
    loop {
        if nit >= opts.max_iter {
            return finish(x, fx, g, nit, nfev, Termination::MaxIterations);
        }
        cancel::check(interrupt)?;
        let Some(d) = search_direction(&x, &g, &bx, &mem) else {
            if mem.is_empty() {
                // Even the steepest-descent model is unusable (e.g. |g|² overflows).
                return finish(x, fx, g, nit, nfev, Termination::LineSearchFailed);
            }
            // The model is numerically broken: forget it and take a steepest-descent step.
            mem.reset();
            continue;
        };
        let outcome = line_search(&mut f, &x, fx, &g, &d, &bx, nit == 0, opts, &mut nfev)?;
        let (xn, fxn, gn) = match outcome {
            LineSearch::Accepted(xn, fxn, gn) => (xn, fxn, gn),
            LineSearch::OutOfEvaluations => {
                return finish(x, fx, g, nit, nfev, Termination::MaxEvaluations);
            }
            LineSearch::Failed => {
                if mem.is_empty() {
                    return finish(x, fx, g, nit, nfev, Termination::LineSearchFailed);
                }
                // Near the optimum the decrease the model promises can sink below what f can
                // resolve. If the promised relative decrease is already <= ftol, that is the
                // relative-decrease criterion (no step can beat it by more than the model
                // error), so stop instead of wasting evaluations on steepest descent.
                let gd = dot(&g, &d);
                let predicted = if mem.compact {
                    -(gd + 0.5 * mem.quad_form(&d))
                } else {
                    // d = −Hg, so dᵀBd = −gᵀd.
                    -0.5 * gd
                };
                if predicted >= 0.0 && predicted <= opts.ftol * fx.abs().max(1.0) {
                    return finish(x, fx, g, nit, nfev, Termination::RelativeDecrease);
                }
                mem.reset();
                continue;
            }
        };
        nit += 1;
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        let fold = fx;
        x = xn;
        fx = fxn;
        g = gn;
        if bx.projected_grad_norm(&x, &g) <= opts.gtol {
            return finish(x, fx, g, nit, nfev, Termination::GradientTolerance);
        }
        if fold - fx <= opts.ftol * fold.abs().max(fx.abs()).max(1.0) {
            return finish(x, fx, g, nit, nfev, Termination::RelativeDecrease);
        }
        // Curvature guard: keep B positive definite.
        let sty = dot(&s, &y);
        let yy = dot(&y, &y);
        if sty > f64::EPSILON * yy && !mem.push(s, y) {
            mem.reset();
        }
    }
}

/// Central finite-difference gradient of `f` at `x`, written into `grad` (length `n`);
/// returns `f(x)`.
///
/// Step `h_i = ε^(1/3) · max(1, |x_i|)` (ε = machine epsilon), which balances truncation
/// `O(h²)` against rounding `O(ε/h)`. Near a bound the step stays inside the box: the
/// second-order one-sided formula `(−3f(x) + 4f(x ± h) − f(x ± 2h)) / (±2h)` is used when
/// the central stencil would leave it (with `h` shortened to half the room when even that
/// does not fit); a fixed variable (`lo == hi`) gets 0. Costs at most `2n + 1` evaluations.
///
/// Errors: [`Error::InvalidArgument`] for length mismatches, invalid bounds, or an `x` that
/// is non-finite or outside the box (the stencil could not stay inside it); any `Err`
/// from `f` is returned unchanged. Non-finite function values are passed through (the
/// resulting gradient is non-finite, which [`minimize`] treats as a failed trial).
pub fn numerical_gradient<F: FnMut(&[f64]) -> Result<f64>>(
    mut f: F,
    x: &[f64],
    bounds: Option<&[(f64, f64)]>,
    grad: &mut [f64],
) -> Result<f64> {
    let n = x.len();
    if grad.len() != n {
        return Err(Error::invalid(
            "grad",
            format!("grad has length {} but x has length {n}", grad.len()),
        ));
    }
    let bx = BoxBounds::new(n, bounds)?;
    for i in 0..n {
        if !(x[i] >= bx.lo[i] && x[i] <= bx.hi[i]) {
            return Err(Error::invalid(
                "x",
                format!(
                    "x[{i}] = {} must be finite and inside its bounds [{}, {}]",
                    x[i], bx.lo[i], bx.hi[i]
                ),
            ));
        }
    }
    let f0 = f(x)?;
    let base = f64::EPSILON.cbrt();
    let mut xt = x.to_vec();
    for i in 0..n {
        let (lo, hi, xi) = (bx.lo[i], bx.hi[i], x[i]);
        if lo == hi {
            grad[i] = 0.0;
            continue;
        }
        let h = base * xi.abs().max(1.0);
        let mut eval = |xt: &mut Vec<f64>, v: f64| -> Result<f64> {
            xt[i] = v;
            let r = f(xt);
            xt[i] = xi;
            r
        };
        grad[i] = if xi - h >= lo && xi + h <= hi {
            let fp = eval(&mut xt, xi + h)?;
            let fm = eval(&mut xt, xi - h)?;
            (fp - fm) / (2.0 * h)
        } else {
            // One-sided second-order stencil on the side with more room, shortened so that
            // x ± 2h stays in the box.
            let (dir, room) = if hi - xi >= xi - lo {
                (1.0, hi - xi)
            } else {
                (-1.0, xi - lo)
            };
            let hs = h.min(0.5 * room);
            let f1 = eval(&mut xt, xi + dir * hs)?;
            let f2 = eval(&mut xt, xi + dir * 2.0 * hs)?;
            (-3.0 * f0 + 4.0 * f1 - f2) / (dir * 2.0 * hs)
        };
    }
    Ok(f0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn middle_matrix_inverts_its_inverse() {
        let mut mem = Memory::new(5, true);
        let s1 = vec![1.0, 0.5, -0.2];
        let y1 = vec![2.0, 0.7, -0.1];
        let s2 = vec![-0.3, 1.0, 0.4];
        let y2 = vec![-0.5, 1.6, 0.9];
        assert!(mem.push(s1, y1));
        assert!(mem.push(s2, y2));
        let prod = &mem.mid * &mem.mid_inv;
        let eye = DMatrix::<f64>::identity(4, 4);
        assert!((prod - eye).norm() < 1e-12);
    }

    /// The compact form must equal the dense BFGS recursion
    /// `B ← B − B s sᵀ B / (sᵀ B s) + y yᵀ / (yᵀ s)` from `B₀ = θ I` over the stored pairs.
    #[test]
    fn compact_form_equals_dense_bfgs_recursion() {
        let n = 5;
        let mut rng = crate::rng::Rng::new(5);
        let mut mem = Memory::new(4, true);
        let mut pairs = Vec::new();
        for _ in 0..4 {
            let s: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            // y = A s with A SPD keeps sᵀy > 0.
            let y: Vec<f64> = (0..n)
                .map(|i| 2.0 * s[i] + 0.3 * s[(i + 1) % n] + 0.3 * s[(i + n - 1) % n])
                .collect();
            pairs.push((s.clone(), y.clone()));
            assert!(mem.push(s, y));
        }
        let mut b = DMatrix::<f64>::identity(n, n) * mem.theta;
        for (s, y) in &pairs {
            let sv = DVector::from_column_slice(s);
            let yv = DVector::from_column_slice(y);
            let bs = &b * &sv;
            let sbs = sv.dot(&bs);
            b = &b - &bs * bs.transpose() / sbs + &yv * yv.transpose() / yv.dot(&sv);
        }
        for _ in 0..10 {
            let d: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            let dv = DVector::from_column_slice(&d);
            let dense = dv.dot(&(&b * &dv));
            let compact = mem.quad_form(&d);
            assert!(
                (dense - compact).abs() < 1e-10 * dense.abs(),
                "{dense} vs {compact}"
            );
        }
    }

    /// Unbounded problems use the two-loop recursion; it must give the same step as the
    /// compact-form subspace minimization with every variable free.
    #[test]
    fn two_loop_equals_compact_subspace_step() {
        let n = 6;
        let mut rng = crate::rng::Rng::new(9);
        let mut compact = Memory::new(3, true);
        let mut plain = Memory::new(3, false);
        for _ in 0..5 {
            let s: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            let y: Vec<f64> = (0..n)
                .map(|i| (1.0 + i as f64) * s[i] + 0.1 * s[(i + 2) % n])
                .collect();
            assert!(compact.push(s.clone(), y.clone()));
            assert!(plain.push(s, y));
        }
        let bx = BoxBounds::new(n, None).unwrap();
        let x: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let g: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mut xbar = x.clone();
        let c = vec![0.0; 2 * compact.len()];
        assert!(subspace_min(
            &x,
            &g,
            &bx,
            &compact,
            &mut xbar,
            &c,
            &vec![true; n]
        ));
        let d = plain.two_loop(&g);
        for i in 0..n {
            assert!(
                (xbar[i] - x[i] - d[i]).abs() < 1e-10,
                "{i}: {} vs {}",
                xbar[i] - x[i],
                d[i]
            );
        }
    }

    #[test]
    fn compact_form_satisfies_secant_equation() {
        // The compact B must map the newest s to the newest y (B s_k = y_k).
        let mut mem = Memory::new(3, true);
        let pairs = [
            (vec![1.0, 0.2, 0.0, -0.4], vec![1.5, 0.1, 0.3, -0.9]),
            (vec![0.1, -1.0, 0.5, 0.2], vec![0.3, -2.2, 0.8, 0.1]),
            (vec![0.3, 0.3, -0.7, 1.0], vec![0.2, 0.9, -1.4, 2.1]),
            (vec![-0.5, 0.1, 0.2, 0.6], vec![-0.9, 0.3, 0.1, 1.1]),
        ];
        for (s, y) in pairs.iter().cloned() {
            assert!(mem.push(s, y));
        }
        assert_eq!(mem.len(), 3);
        let (s, y) = &pairs[3];
        let k2 = 2 * mem.len();
        let mut wts = vec![0.0; k2];
        let mut row = vec![0.0; k2];
        for i in 0..4 {
            mem.w_row(i, &mut row);
            for j in 0..k2 {
                wts[j] += row[j] * s[i];
            }
        }
        let mut mw = vec![0.0; k2];
        mem.mid_times(&wts, &mut mw);
        for i in 0..4 {
            mem.w_row(i, &mut row);
            let bs = mem.theta * s[i] - dot(&row, &mw);
            assert!((bs - y[i]).abs() < 1e-10, "row {i}: {bs} vs {}", y[i]);
        }
    }
}
