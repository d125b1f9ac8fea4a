//! DIRECT global optimization on a box (Jones, Perttunen & Stuckman 1993) and its locally
//! biased variant DIRECT-L (Gablonsky & Kelley 2001).
//!
//! The implementation follows Gablonsky's DIRECT 2.0.4, the code that `scipy.optimize.direct`
//! wraps, down to its tie-breaking, so that runs are reproducible against both references:
//!
//! * the box is mapped to the unit cube; every hyper-rectangle stores its center, its
//!   objective value and, per dimension, how often that side was trisected (side `3^-k`);
//! * rectangles are grouped by a size *level*: the sum of the trisection counts (original
//!   DIRECT, size measure = center-to-vertex distance) or the smallest trisection count
//!   (DIRECT-L, size measure = `3^-k`, the longest side); each group is a min-heap by value
//!   (ties by insertion order, as Gablonsky's sorted lists), so an iteration costs
//!   O(groups² + new points · log N), not O(N);
//! * each iteration takes the best rectangle of every group and keeps the potentially optimal
//!   ones (see [`SelectionRule`]): with [`SelectionRule::ConvexHull`], those on the lower-right
//!   convex hull of (size, f) that pass the epsilon test `f_j - K d_j <= f_min - eps |f_min|`
//!   (the published rule, which reproduces the evaluation counts of both papers); with the
//!   default [`SelectionRule::Scipy`], the relaxed test that scipy's build applies (it
//!   reproduces scipy's counts). Original DIRECT also divides the other rectangles of a chosen
//!   group whose value ties with the best one (within `1e-13`); DIRECT-L divides at most one
//!   rectangle per group;
//! * a chosen rectangle is sampled at `c ± δ e_i` along all its longest sides (`δ` = a third
//!   of that side) and trisected along them, first along the dimension with the lowest
//!   `w_i = min(f(c + δ e_i), f(c − δ e_i))`, so that the best new point gets the biggest box.
//!
//! The stopping rules are scipy's: after each iteration the run stops when the rectangle of the
//! best point has a volume `<= vol_tol` (fraction of the box), a size measure `<= len_tol`,
//! the best value is within `f_min_rtol` of a known `f_min`, or more than `max_evals`
//! evaluations were made. Budgets are checked between iterations only, so `nfev` may exceed
//! `max_evals` by the size of the last iteration (as in scipy).
//!
//! Two entry points share one engine: [`minimize`] takes a scalar objective
//! `FnMut(&[f64]) -> Result<f64>` (the same shape as the L-BFGS-B optimizer), and
//! [`minimize_batch`] hands all the new points of an iteration to the objective at once
//! (useful when the objective, e.g. an acquisition function, is cheaper in batches). Both give
//! bit-identical results.

use crate::cancel::{self, Interrupt, Never};
use crate::error::{Error, Result};
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

/// Settings of [`minimize`]; the defaults are those of `scipy.optimize.direct`, except
/// `locally_biased` (original DIRECT by default here).
///
/// ```
/// use bo_core::direct::{DirectOptions, SelectionRule};
/// let opts = DirectOptions { locally_biased: true, rule: SelectionRule::ConvexHull, ..Default::default() };
/// assert_eq!(opts.max_iter, 1000);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DirectOptions {
    /// Evaluation budget; `None` means `1000 * d` (scipy's default). The run stops after the
    /// first iteration that ends with more than `max_evals` evaluations (an odd budget is
    /// rounded down to even, as scipy does; evaluation counts are always odd).
    pub max_evals: Option<usize>,
    /// Iteration budget (scipy's `maxiter`, default 1000). The initial sampling of the center
    /// and its `2d` neighbours is iteration 1 and the run stops before iteration `max_iter`
    /// starts, so at most `max_iter - 1` iterations run (scipy's convention). Must be >= 1.
    pub max_iter: usize,
    /// Jones' epsilon (default `1e-4`, must be finite and >= 0): a rectangle is divided only if
    /// it can improve on the best value by at least `eps * |f_min|`. Smaller is more local.
    pub eps: f64,
    /// `true` for DIRECT-L (Gablonsky & Kelley 2001): size measured by the longest side and at
    /// most one rectangle divided per size group. `false` (default) for the original DIRECT.
    pub locally_biased: bool,
    /// Known global minimum value, for benchmarking; `None` (default) disables the test.
    pub f_min: Option<f64>,
    /// Stop when `(f - f_min) / |f_min| <= f_min_rtol` (`f - f_min <= f_min_rtol` when
    /// `f_min == 0`). Default `1e-4`, must lie in `[0, 1]`. Ignored without `f_min`.
    pub f_min_rtol: f64,
    /// Stop when the rectangle holding the best point has a volume of at most `vol_tol` times
    /// the box volume. Default `1e-16`, in `[0, 1]`; `0` disables the test.
    pub vol_tol: f64,
    /// Stop when the size measure of the rectangle holding the best point (in the unit cube:
    /// half its diagonal for DIRECT, its longest side `3^-k` for DIRECT-L, as in Gablonsky's
    /// code) is at most `len_tol`. Default `1e-6`, in `[0, 1]`; `0` disables the test.
    pub len_tol: f64,
    /// Which rectangles are divided (default [`SelectionRule::Scipy`], see there).
    pub rule: SelectionRule,
    /// How many of the best evaluated points to return in [`DirectResult::best`] (default 1).
    pub keep_best: usize,
}

/// The test that makes a rectangle "potentially optimal" (worth dividing).
///
/// In both rules the candidate `j` is the best rectangle of its size group, with value `f_j`
/// and size `d_j`; it is dropped when a larger group's best is not worse (`f_i <= f_j`).
/// The remaining candidates give a lower bound `K >= max_i (f_j - f_i) / (d_j - d_i)` from the
/// smaller groups that are kept and an upper bound `K <= min_i (f_i - f_j) / (d_i - d_j)` from
/// the larger groups; the epsilon test then asks `f_j - K d_j <= f_min - eps |f_min|`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SelectionRule {
    /// The published rule (Jones et al. 1993; Gablonsky & Kelley 2001): some `K` between the
    /// two bounds must pass the epsilon test, i.e. `j` lies on the lower-right convex hull of
    /// `(d, f)`. This reproduces the published evaluation counts (e.g. 155 on Shekel-5 and 571
    /// on Hartmann-6 for DIRECT, 147 and 295 for DIRECT-L) and usually needs the fewest
    /// evaluations.
    ConvexHull,
    /// The rule that `scipy.optimize.direct` (checked against scipy 1.17.1) actually applies:
    /// the upper bound is not enforced and the epsilon test uses the larger of the two bounds,
    /// so rectangles above the hull may be divided too. More global, more evaluations per
    /// iteration; reproduces scipy's evaluation counts exactly on the benchmark set.
    #[default]
    Scipy,
}

impl Default for DirectOptions {
    fn default() -> Self {
        DirectOptions {
            max_evals: None,
            max_iter: 1000,
            eps: 1e-4,
            locally_biased: false,
            f_min: None,
            f_min_rtol: 1e-4,
            vol_tol: 1e-16,
            len_tol: 1e-6,
            rule: SelectionRule::Scipy,
            keep_best: 1,
        }
    }
}

/// Why a DIRECT run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DirectTermination {
    /// More than `max_evals` evaluations were made.
    MaxEvals,
    /// `max_iter` was reached.
    MaxIter,
    /// The best value is within `f_min_rtol` of the known `f_min`.
    FMinReached,
    /// The rectangle of the best point is smaller than `vol_tol` (volume).
    VolTol,
    /// The rectangle of the best point is smaller than `len_tol` (size measure).
    LenTol,
    /// A rectangle reached the deepest allowed level (`max_iter + 1000` trisections).
    MaxDepth,
}

impl DirectTermination {
    /// `true` for the convergence criteria (`FMinReached`, `VolTol`, `LenTol`), `false` for
    /// exhausted budgets, the same split as scipy's `success`.
    pub fn is_success(self) -> bool {
        matches!(
            self,
            DirectTermination::FMinReached | DirectTermination::VolTol | DirectTermination::LenTol
        )
    }

    /// A one-line human-readable reason.
    pub fn message(self) -> &'static str {
        match self {
            DirectTermination::MaxEvals => {
                "number of function evaluations done is larger than max_evals"
            }
            DirectTermination::MaxIter => "number of iterations reached max_iter",
            DirectTermination::FMinReached => {
                "the best function value found is within f_min_rtol of the known global minimum f_min"
            }
            DirectTermination::VolTol => {
                "the volume of the hyperrectangle containing the lowest function value found is below vol_tol"
            }
            DirectTermination::LenTol => {
                "the side length measure of the hyperrectangle containing the lowest function value found is below len_tol"
            }
            DirectTermination::MaxDepth => "maximum number of levels has been reached",
        }
    }
}

/// Outcome of a DIRECT run.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectResult {
    /// Best point found, in the original box (length `d`).
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub f: f64,
    /// Number of objective evaluations.
    pub nfev: usize,
    /// Number of iterations, the initial sampling counting as iteration 1.
    pub nit: usize,
    /// Why the run stopped.
    pub termination: DirectTermination,
    /// Up to `keep_best` best evaluated points `(x, f)` with finite values, best first;
    /// the points are distinct (every evaluation is the center of its own rectangle).
    pub best: Vec<(Vec<f64>, f64)>,
}

/// Minimize `f` over the box `bounds` (`(lo, hi)` per dimension) with DIRECT.
///
/// `f` gets a point of length `d` inside the box and returns its value; an `Err` from `f`
/// stops the run at once and is returned unchanged. Non-finite values (NaN, ±inf) are treated
/// as failed evaluations: the rectangle keeps the largest finite value seen so far (so it is
/// never preferred) and the point never becomes the result; if no evaluation is finite the
/// run fails with [`Error::NonFinite`].
///
/// ```
/// use bo_core::direct::{minimize, DirectOptions};
/// let opts = DirectOptions { max_evals: Some(2000), ..Default::default() };
/// let r = minimize(|x| Ok((x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2)), &[(-1.0, 1.0); 2], &opts)
///     .unwrap();
/// assert!(r.f < 1e-6);
/// ```
pub fn minimize<F>(f: F, bounds: &[(f64, f64)], opts: &DirectOptions) -> Result<DirectResult>
where
    F: FnMut(&[f64]) -> Result<f64>,
{
    minimize_with_interrupt(f, bounds, opts, &Never)
}

/// [`minimize`] that polls `interrupt` before every iteration and stops with
/// [`Error::Interrupted`] once it fires ([`crate::cancel`]).
pub fn minimize_with_interrupt<F>(
    mut f: F,
    bounds: &[(f64, f64)],
    opts: &DirectOptions,
    interrupt: &dyn Interrupt,
) -> Result<DirectResult>
where
    F: FnMut(&[f64]) -> Result<f64>,
{
    let d = bounds.len().max(1);
    run(
        |xs: &[f64], out: &mut [f64]| {
            for (x, o) in xs.chunks_exact(d).zip(out.iter_mut()) {
                *o = f(x)?;
            }
            Ok(())
        },
        bounds,
        opts,
        interrupt,
    )
}

/// [`minimize`] with a batch objective: `f(xs, out)` gets `m` points as a row-major `m × d`
/// slice (`xs.len() == m * d`) and must write their values to `out` (`out.len() == m`).
/// All the new points of one iteration come in one call. Results are identical to
/// [`minimize`] with the same objective.
pub fn minimize_batch<F>(f: F, bounds: &[(f64, f64)], opts: &DirectOptions) -> Result<DirectResult>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<()>,
{
    run(f, bounds, opts, &Never)
}

/// [`minimize_batch`] that polls `interrupt` before every iteration and stops with
/// [`Error::Interrupted`] once it fires ([`crate::cancel`]).
pub fn minimize_batch_with_interrupt<F>(
    f: F,
    bounds: &[(f64, f64)],
    opts: &DirectOptions,
    interrupt: &dyn Interrupt,
) -> Result<DirectResult>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<()>,
{
    run(f, bounds, opts, interrupt)
}

/// Check `bounds` and `opts`; returns the evaluation budget as used by the stopping test.
fn validate(bounds: &[(f64, f64)], opts: &DirectOptions) -> Result<usize> {
    if bounds.is_empty() {
        return Err(Error::invalid(
            "bounds",
            "must hold at least one (lo, hi) pair, got none",
        ));
    }
    for (i, &(lo, hi)) in bounds.iter().enumerate() {
        if !lo.is_finite() || !hi.is_finite() {
            return Err(Error::invalid(
                "bounds",
                format!("bounds[{i}] = ({lo}, {hi}) must be finite"),
            ));
        }
        if lo >= hi {
            return Err(Error::invalid(
                "bounds",
                format!("bounds[{i}] = ({lo}, {hi}) must satisfy lo < hi"),
            ));
        }
        if !(hi - lo).is_finite() {
            return Err(Error::invalid(
                "bounds",
                format!("bounds[{i}] = ({lo}, {hi}) has a width that overflows f64"),
            ));
        }
    }
    let max_evals = match opts.max_evals {
        Some(0) => return Err(Error::invalid("max_evals", "must be >= 1, got 0")),
        Some(m) => m,
        None => 1000usize.saturating_mul(bounds.len()),
    };
    if opts.max_iter == 0 {
        return Err(Error::invalid("max_iter", "must be >= 1, got 0"));
    }
    if !(opts.eps.is_finite() && opts.eps >= 0.0) {
        return Err(Error::invalid(
            "eps",
            format!("must be finite and >= 0, got {}", opts.eps),
        ));
    }
    if let Some(fm) = opts.f_min
        && !fm.is_finite()
    {
        return Err(Error::invalid(
            "f_min",
            format!("must be finite (or None), got {fm}"),
        ));
    }
    for (name, v) in [
        ("f_min_rtol", opts.f_min_rtol),
        ("vol_tol", opts.vol_tol),
        ("len_tol", opts.len_tol),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(Error::invalid(name, format!("must lie in [0, 1], got {v}")));
        }
    }
    // Gablonsky's driver (as called by scipy) sizes its arrays to 1.5 * maxf + 1000 and then
    // sets maxf = 2 * (size - 1000) / 3, which rounds an odd budget down to even.
    Ok(max_evals - max_evals % 2)
}

/// One entry of a size group: ordered by value, ties by insertion sequence. An entry is live
/// while `seq` equals the rectangle's current sequence number (removal is lazy).
#[derive(Debug, Clone, Copy)]
struct Entry {
    f: f64,
    seq: i64,
    idx: u32,
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.f.total_cmp(&other.f).then(self.seq.cmp(&other.seq))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Entry {}

/// A size group: a min-heap of entries with lazy deletion.
type Group = BinaryHeap<Reverse<Entry>>;

/// The state of one run: all rectangles (struct of arrays, index = evaluation order) and the
/// size groups.
struct Engine {
    n: usize,
    locally_biased: bool,
    /// `x = (c + shift) * scale` maps the unit cube to the box (Gablonsky's exact formula).
    scale: Vec<f64>,
    shift: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Centers in the unit cube, `n` per rectangle.
    centers: Vec<f64>,
    /// Trisection counts per side, `n` per rectangle.
    lengths: Vec<u32>,
    /// Stored value (the objective, or the replacement of a non-finite one).
    fvals: Vec<f64>,
    finite: Vec<bool>,
    /// Size group and tie-break key of the rectangle's current list entry.
    level: Vec<u32>,
    seq: Vec<i64>,
    /// Size groups (min-heaps, O(log n) insertion: DIRECT-L groups hold thousands).
    groups: Vec<Group>,
    counter: i64,
    /// `3^k`, built by repeated multiplication exactly as Gablonsky's tables.
    pow3: Vec<f64>,
    /// `sqrt(n - p + p/9) / 2`: half diagonal of a cube with `p` sides trisected once more.
    half_diag: Vec<f64>,
    minf: f64,
    minpos: usize,
    fmax: f64,
    any_finite: bool,
}

impl Engine {
    fn new(bounds: &[(f64, f64)], locally_biased: bool) -> Self {
        let n = bounds.len();
        let scale: Vec<f64> = bounds.iter().map(|&(l, u)| u - l).collect();
        let shift: Vec<f64> = bounds.iter().map(|&(l, u)| l / (u - l)).collect();
        let half_diag = (0..n)
            .map(|p| ((n - p) as f64 + p as f64 / 9.0).sqrt() * 0.5)
            .collect();
        Engine {
            n,
            locally_biased,
            scale,
            shift,
            lo: bounds.iter().map(|b| b.0).collect(),
            hi: bounds.iter().map(|b| b.1).collect(),
            centers: Vec::new(),
            lengths: Vec::new(),
            fvals: Vec::new(),
            finite: Vec::new(),
            level: Vec::new(),
            seq: Vec::new(),
            groups: Vec::new(),
            counter: 0,
            pow3: vec![1.0],
            half_diag,
            minf: f64::INFINITY,
            minpos: 0,
            fmax: f64::NEG_INFINITY,
            any_finite: false,
        }
    }

    /// Reserve room for `cap` rectangles (one per evaluation), avoiding regrowth in the loop.
    fn reserve(&mut self, cap: usize) {
        self.centers.reserve(cap * self.n);
        self.lengths.reserve(cap * self.n);
        self.fvals.reserve(cap);
        self.finite.reserve(cap);
        self.level.reserve(cap);
        self.seq.reserve(cap);
    }

    fn pow3(&mut self, k: usize) -> f64 {
        while self.pow3.len() <= k {
            let last = *self.pow3.last().expect("pow3 starts non-empty");
            self.pow3.push(last * 3.0);
        }
        self.pow3[k]
    }

    /// Size measure of a group (Gablonsky's `levels` table).
    fn measure(&mut self, level: u32) -> f64 {
        let level = level as usize;
        if self.locally_biased {
            1.0 / self.pow3(level)
        } else {
            let (k, p) = (level / self.n, level % self.n);
            self.half_diag[p] / self.pow3(k)
        }
    }

    fn lengths_of(&self, i: usize) -> &[u32] {
        &self.lengths[i * self.n..(i + 1) * self.n]
    }

    fn min_length(&self, i: usize) -> u32 {
        *self.lengths_of(i).iter().min().expect("n >= 1")
    }

    fn level_of(&self, i: usize) -> u32 {
        if self.locally_biased {
            self.min_length(i)
        } else {
            self.lengths_of(i).iter().sum()
        }
    }

    /// Write the box coordinates of rectangle `i`'s center to `out`.
    fn point(&self, i: usize, out: &mut Vec<f64>) {
        let c = &self.centers[i * self.n..(i + 1) * self.n];
        for (j, cj) in c.iter().enumerate() {
            let x = (cj + self.shift[j]) * self.scale[j];
            // Rounding can put a center within an ulp outside the box; never hand that out.
            out.push(x.max(self.lo[j]).min(self.hi[j]));
        }
    }

    /// Store the raw value of rectangle `i` (evaluation order), tracking the best and the
    /// largest finite value.
    fn store(&mut self, i: usize, raw: f64) {
        let ok = raw.is_finite();
        let v = if ok {
            self.any_finite = true;
            if raw > self.fmax {
                self.fmax = raw;
            }
            raw + 0.0 // turns -0.0 into +0.0 so that ordering matches C's `<`
        } else if self.any_finite {
            self.fmax
        } else {
            f64::MAX
        };
        self.fvals[i] = v;
        self.finite[i] = ok;
        if v < self.minf {
            self.minf = v;
            self.minpos = i;
        }
    }

    /// Append a rectangle copying `parent`'s center and lengths, with coordinate `dim` moved by
    /// `offset`. Its value is set later by [`Engine::store`].
    fn push_child(&mut self, parent: usize, dim: usize, offset: f64) -> usize {
        let n = self.n;
        let idx = self.fvals.len();
        self.centers
            .extend_from_within(parent * n..(parent + 1) * n);
        self.centers[idx * n + dim] += offset;
        self.lengths
            .extend_from_within(parent * n..(parent + 1) * n);
        self.fvals.push(f64::NAN);
        self.finite.push(false);
        self.level.push(0);
        self.seq.push(0);
        idx
    }

    fn next_seq(&mut self) -> i64 {
        self.counter += 1;
        self.counter
    }

    fn group_mut(&mut self, level: u32) -> &mut Group {
        let level = level as usize;
        if self.groups.len() <= level {
            self.groups.resize_with(level + 1, Group::new);
        }
        &mut self.groups[level]
    }

    /// The best live entry of group `level`, discarding removed entries on top.
    fn head(&mut self, level: u32) -> Option<Entry> {
        let Engine { groups, seq, .. } = self;
        let g = groups.get_mut(level as usize)?;
        while let Some(&Reverse(e)) = g.peek() {
            if seq[e.idx as usize] == e.seq {
                return Some(e);
            }
            g.pop();
        }
        None
    }

    fn entry(&self, i: usize) -> Entry {
        Entry {
            f: self.fvals[i],
            seq: self.seq[i],
            idx: i as u32,
        }
    }

    /// Insert rectangle `i` (with its `level`/`seq` already set) into its group.
    fn insert(&mut self, i: usize) {
        let e = self.entry(i);
        self.group_mut(self.level[i]).push(Reverse(e));
    }

    /// Take rectangle `i` out of its group (its entry goes stale; sequence 0 is never issued).
    fn remove(&mut self, i: usize) {
        self.seq[i] = 0;
    }

    /// Insert the two children of one trisection, reproducing the order of Gablonsky's linked
    /// lists: values ascending, ties in insertion order, except that the `c − δ` child goes
    /// before an equal-valued group head when its sibling becomes the new head.
    fn insert_pair(&mut self, p1: usize, p2: usize) {
        let level = self.level_of(p1);
        self.level[p1] = level;
        self.level[p2] = level;
        let (f1, f2) = (self.fvals[p1], self.fvals[p2]);
        let head = self.head(level).map(|e| e.f);
        self.seq[p1] = self.next_seq();
        let s2 = self.next_seq();
        self.seq[p2] = match head {
            Some(fa) if f1 <= f2 && f1 < fa && f2 == fa => -s2, // stored values are never NaN
            _ => s2,
        };
        self.insert(p1);
        self.insert(p2);
    }

    /// Trisect rectangle `parent` (min trisection count `k`, sampled along `dims`, children
    /// `first..first + 2 * dims.len()` as `+δ, −δ` pairs in `dims` order) and file the
    /// children and the shrunk parent into their groups.
    fn divide(
        &mut self,
        parent: usize,
        k: u32,
        dims: &[usize],
        first: usize,
        order: &mut Vec<usize>,
    ) {
        let n = self.n;
        let m = dims.len();
        // w_q = min(f(c + δ e), f(c − δ e)); C's MIN(a, b) is `a < b ? a : b`.
        let w = |e: &Engine, q: usize| {
            let (a, b) = (e.fvals[first + 2 * q + 1], e.fvals[first + 2 * q]);
            if a < b { a } else { b }
        };
        order.clear();
        order.extend(0..m);
        // Stable: equal w keep the order of `dims`, as Gablonsky's insertion list does.
        order.sort_by(|&a, &b| w(self, a).total_cmp(&w(self, b)));
        for r in 0..m {
            let dim = dims[order[r]];
            self.lengths[parent * n + dim] = k + 1;
            for &q in &order[r..] {
                self.lengths[(first + 2 * q) * n + dim] = k + 1;
                self.lengths[(first + 2 * q + 1) * n + dim] = k + 1;
            }
        }
        for q in 0..m {
            self.insert_pair(first + 2 * q, first + 2 * q + 1);
        }
        self.level[parent] = self.level_of(parent);
        self.seq[parent] = self.next_seq();
        self.insert(parent);
    }

    /// Potentially optimal rectangles (Gablonsky's DIRChoose + DIRDoubleInsert), as
    /// `(rectangle, level)` in processing order.
    // `!(a > b)` on purpose: a NaN from `inf * 0` at extreme depths passes, as in the C code.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn choose(
        &mut self,
        eps: f64,
        rule: SelectionRule,
        sel: &mut Vec<(usize, u32)>,
        meas: &mut Vec<f64>,
        alive: &mut Vec<bool>,
    ) {
        sel.clear();
        for lvl in 0..self.groups.len() as u32 {
            if let Some(e) = self.head(lvl) {
                sel.push((e.idx as usize, lvl));
            }
        }
        meas.clear();
        for &(_, lvl) in sel.iter() {
            let m = self.measure(lvl);
            meas.push(m);
        }
        alive.clear();
        alive.resize(sel.len(), true);
        let target = {
            let a = self.minf - eps * self.minf.abs();
            let b = self.minf; // minus an absolute epsilon of 0, as scipy calls it
            if a < b { a } else { b }
        };
        // From the smallest group up: against every larger group (not yet decided) and the
        // smaller groups that survived, exactly as the reference code does.
        for j in (0..sel.len()).rev() {
            let fj = self.fvals[sel[j].0];
            let mut lower = f64::INFINITY;
            let mut greater = 0.0f64;
            let mut keep = true;
            for i in 0..j {
                if alive[i] {
                    let h = (self.fvals[sel[i].0] - fj) / (meas[i] - meas[j]);
                    if h <= 0.0 {
                        keep = false;
                        break;
                    }
                    if h < lower {
                        lower = h;
                    }
                }
            }
            if keep {
                for i in j + 1..sel.len() {
                    if alive[i] {
                        let h = (self.fvals[sel[i].0] - fj) / (meas[i] - meas[j]);
                        if h <= 0.0 {
                            keep = false;
                            break;
                        }
                        if h > greater {
                            greater = h;
                        }
                    }
                }
            }
            if keep {
                keep = match rule {
                    // K must lie in [greater, lower] and reach the target.
                    SelectionRule::ConvexHull => {
                        greater <= lower && !(fj - lower * meas[j] > target)
                    }
                    // scipy drops the upper bound K <= lower and tests the largest bound.
                    SelectionRule::Scipy => {
                        let k = if greater > lower { greater } else { lower };
                        !(fj - k * meas[j] > target)
                    }
                };
            }
            alive[j] = keep;
        }
        let mut w = 0;
        for q in 0..sel.len() {
            if alive[q] {
                sel[w] = sel[q];
                w += 1;
            }
        }
        sel.truncate(w);
        if !self.locally_biased {
            // Original DIRECT divides every rectangle of a chosen group that ties with its
            // best one (values within 1e-13).
            let heads = sel.len();
            let mut taken: Vec<Entry> = Vec::new();
            for q in 0..heads {
                let (head, lvl) = sel[q];
                let fh = self.fvals[head];
                // Pop the live entries in order (the head first) and push them back.
                taken.clear();
                while let Some(e) = self.head(lvl) {
                    if e.idx as usize != head && e.f - fh > 1e-13 {
                        break;
                    }
                    self.groups[lvl as usize].pop();
                    taken.push(e);
                    if e.idx as usize != head {
                        sel.push((e.idx as usize, lvl));
                    }
                }
                let g = &mut self.groups[lvl as usize];
                g.extend(taken.iter().map(|&e| Reverse(e)));
            }
        }
    }
}

/// The DIRECT engine behind [`minimize`] and [`minimize_batch`].
fn run<F>(
    mut f: F,
    bounds: &[(f64, f64)],
    opts: &DirectOptions,
    interrupt: &dyn Interrupt,
) -> Result<DirectResult>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<()>,
{
    let maxf = validate(bounds, opts)?;
    let n = bounds.len();
    let mut e = Engine::new(bounds, opts.locally_biased);
    // The budget is usually exhausted; the last iteration overshoots it by a little. Capped so
    // that a huge budget (e.g. together with f_min) does not reserve memory up front.
    e.reserve(
        maxf.saturating_add(maxf / 8)
            .saturating_add(2 * n + 1)
            .min(1 << 20),
    );
    let max_depth = opts.max_iter.saturating_add(1000);
    let fglobal = opts.f_min;
    let divfactor = match fglobal {
        Some(v) if v != 0.0 => v.abs(),
        _ => 1.0,
    };

    // Reused buffers: no allocation per evaluation beyond the stored rectangles.
    let mut xs: Vec<f64> = Vec::new();
    let mut vals: Vec<f64> = Vec::new();
    let mut sel: Vec<(usize, u32)> = Vec::new();
    let mut meas: Vec<f64> = Vec::new();
    let mut alive: Vec<bool> = Vec::new();
    let mut order: Vec<usize> = Vec::new();
    // Per selected rectangle: (rectangle, min trisection count, first child, dims start/end).
    let mut plan: Vec<(usize, u32, usize, usize, usize)> = Vec::new();
    let mut dims: Vec<usize> = Vec::new();

    // Iteration 1: the center, then c ± e_i / 3 along every dimension.
    e.centers.resize(n, 0.5);
    e.lengths.resize(n, 0);
    e.fvals.push(f64::NAN);
    e.finite.push(false);
    e.level.push(0);
    e.seq.push(0);
    xs.clear();
    e.point(0, &mut xs);
    vals.clear();
    vals.push(f64::NAN);
    f(&xs, &mut vals)?;
    e.minf = f64::INFINITY;
    e.store(0, vals[0]);

    let mut nfev = 1usize;
    let mut nit;
    let mut termination = DirectTermination::MaxIter;
    let mut t = 1usize;
    loop {
        cancel::check(interrupt)?;
        // Build the plan of this iteration: which rectangles to divide and their children.
        plan.clear();
        dims.clear();
        let mut stop_depth = false;
        if t == 1 {
            plan.push((0, 0, 0, 0, 0));
        } else {
            e.choose(opts.eps, opts.rule, &mut sel, &mut meas, &mut alive);
            for &(r, lvl) in &sel {
                if lvl as usize + 1 >= max_depth {
                    stop_depth = true;
                    break;
                }
                plan.push((r, 0, 0, 0, 0));
            }
        }
        for p in plan.iter_mut() {
            let r = p.0;
            let k = e.min_length(r);
            let start = dims.len();
            dims.extend((0..n).filter(|&j| e.lengths[r * n + j] == k));
            *p = (r, k, 0, start, dims.len());
        }
        let first_new = e.fvals.len();
        xs.clear();
        for p in plan.iter_mut() {
            let (r, k, _, a, b) = *p;
            let delta = 1.0 / e.pow3(k as usize + 1);
            p.2 = e.fvals.len();
            for &dim in &dims[a..b] {
                let c1 = e.push_child(r, dim, delta);
                let c2 = e.push_child(r, dim, -delta);
                e.point(c1, &mut xs);
                e.point(c2, &mut xs);
            }
        }
        let m = e.fvals.len() - first_new;
        vals.clear();
        vals.resize(m, f64::NAN);
        if m > 0 {
            f(&xs, &mut vals)?;
        }
        for (q, &v) in vals.iter().enumerate() {
            e.store(first_new + q, v);
        }
        for &(r, k, first, a, b) in &plan {
            if t > 1 {
                e.remove(r);
            }
            e.divide(r, k, &dims[a..b], first, &mut order);
        }
        nfev += m;
        nit = t;
        if stop_depth {
            termination = DirectTermination::MaxDepth;
            break;
        }
        if t >= 2 {
            // Termination tests, in Gablonsky's order.
            let best = e.minpos;
            let vol_level: u32 = e.lengths_of(best).iter().sum();
            let vol = 1.0 / e.pow3(vol_level as usize);
            if opts.vol_tol > 0.0 && vol <= opts.vol_tol {
                termination = DirectTermination::VolTol;
                break;
            }
            let lvl = e.level_of(best);
            if opts.len_tol > 0.0 && e.measure(lvl) <= opts.len_tol {
                termination = DirectTermination::LenTol;
                break;
            }
            if let Some(fg) = fglobal
                && (e.minf - fg) / divfactor <= opts.f_min_rtol
            {
                termination = DirectTermination::FMinReached;
                break;
            }
            if nfev > maxf {
                termination = DirectTermination::MaxEvals;
                break;
            }
        }
        t += 1;
        if t >= opts.max_iter.max(2) {
            break;
        }
    }

    if !e.any_finite {
        return Err(Error::NonFinite {
            what: format!("objective: all {nfev} evaluations returned NaN or infinity"),
        });
    }
    let mut x = Vec::with_capacity(n);
    e.point(e.minpos, &mut x);
    let best = best_points(&e, opts.keep_best);
    Ok(DirectResult {
        x,
        f: e.fvals[e.minpos],
        nfev,
        nit,
        termination,
        best,
    })
}

/// The `k` evaluated points with the lowest finite values, best first.
fn best_points(e: &Engine, k: usize) -> Vec<(Vec<f64>, f64)> {
    let mut idx: Vec<usize> = (0..e.fvals.len()).filter(|&i| e.finite[i]).collect();
    let k = k.min(idx.len());
    if k == 0 {
        return Vec::new();
    }
    let by_value = |a: &usize, b: &usize| e.fvals[*a].total_cmp(&e.fvals[*b]).then(a.cmp(b));
    if k < idx.len() {
        idx.select_nth_unstable_by(k - 1, by_value);
        idx.truncate(k);
    }
    idx.sort_by(by_value);
    idx.into_iter()
        .map(|i| {
            let mut x = Vec::with_capacity(e.n);
            e.point(i, &mut x);
            (x, e.fvals[i])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_iteration_samples_center_and_axis_points() {
        let mut seen = Vec::new();
        let opts = DirectOptions {
            max_iter: 1,
            ..Default::default()
        };
        let r = minimize(
            |x| {
                seen.push(x.to_vec());
                Ok(x[0] + 2.0 * x[1])
            },
            &[(0.0, 3.0), (-3.0, 3.0)],
            &opts,
        )
        .unwrap();
        assert_eq!(r.nfev, 5);
        assert_eq!(r.nit, 1);
        let expect = [[1.5, 0.0], [2.5, 0.0], [0.5, 0.0], [1.5, 2.0], [1.5, -2.0]];
        for (s, want) in seen.iter().zip(expect) {
            assert!(
                (s[0] - want[0]).abs() < 1e-12 && (s[1] - want[1]).abs() < 1e-12,
                "{s:?}"
            );
        }
        assert_eq!(r.x.len(), 2);
        assert!((r.f - (1.5 - 4.0)).abs() < 1e-12);
    }

    #[test]
    fn level_measures_match_geometry() {
        // Original DIRECT: half diagonal of the unit cube with per-side counts.
        let mut e = Engine::new(&[(0.0, 1.0); 3], false);
        // level 4 = k*n + p with k = 1, p = 1: sides 1/3, 1/3, 1/9.
        let want = 0.5 * (2.0 / 9.0f64 + 1.0 / 81.0).sqrt();
        assert!((e.measure(4) - want).abs() < 1e-15);
        let mut e = Engine::new(&[(0.0, 1.0); 3], true);
        assert!((e.measure(2) - 1.0 / 9.0).abs() < 1e-15);
    }
}
