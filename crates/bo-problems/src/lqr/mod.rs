//! The stochastic linear-quadratic regulator of Calandra et al. (2014), Section 3.1, as a
//! benchmark problem with a known optimum.
//!
//! Dynamics `x_{t+1} = A x_t + B u_t + w_t`, `w_t ~ N(0, W)`, `x_0 ~ N(0, I)`, linear policy
//! `u_t = L x_t`, cost `J = x_Nᵀ Q x_N + Σ_{t<N} (x_tᵀ Q x_t + u_tᵀ R u_t)`. The parameters are
//! `θ = vec(L)` in row-major order (`θ[i·n + j] = L[i, j]`, `L` is m×n), and the objective is
//! the paper's eq. 10, `f(θ) = log(J / N)` of one noisy rollout.
//!
//! # Unstable gains
//! Most of the default box gives a closed loop `A + BL` with spectral radius `ρ > 1`, so the
//! state grows like `ρ^t` and `J` like `ρ^{2N}` (e.g. `e^{2400}` for the worst gains of the
//! default box), far beyond `f64`. We do **not** cap anything: rollouts and the exact
//! expectation are computed with a scaled state `x_t = e^{s_t} y_t` (the scale `s_t` is
//! bumped whenever `‖y‖_∞` passes a threshold, and the running cost is kept in units of
//! `e^{2 s_t}`), so `log J` is exact up to rounding for every finite gain, finite, and grows
//! like `2N log ρ`: a more unstable gain is worse, with no plateau the optimizer could get lost
//! on. In stable runs the threshold is never reached, so the hot loop is plain arithmetic.
//! Over 10,000 uniform draws from the default box `f` ranges from about −3.6 (stable gains
//! span −3.6 to 4) to 2,200–2,450 (max 2,172 and 2,436 in two samples; median ≈ 600);
//! callers that prefer a bounded objective can transform it.
//!
//! # Example
//! ```
//! use bo_problems::lqr::StochasticLqr;
//! let lqr = StochasticLqr::with_defaults();
//! let theta = lqr.optimal_theta().unwrap();
//! let f = lqr.evaluate(&theta, 7).unwrap(); // one noisy rollout, log(J / N)
//! let f_star = lqr.expected_log_cost(&theta).unwrap(); // log(E[J] / N), exact
//! assert!((f - f_star).abs() < 1.0);
//! ```

use nalgebra::{DMatrix, Schur};
use rayon::prelude::*;

use bo_core::rng::Rng;
use bo_core::{Error, Result};

mod dare;
pub use dare::{DareSolution, dare_residual, solve_dare};

/// Largest `|θ_i|` accepted: gains beyond this are meaningless and would overflow `LᵀRL`.
pub const MAX_ABS_GAIN: f64 = 1e100;

/// Once the state has been rescaled by more than 1e200, the (rescaled) noise is flushed to 0.
const NOISE_FLUSH: f64 = 1e-200;

/// Relative tolerance for the symmetry test of `Q`, `R`, `W` (of the largest entry).
const SYMMETRY_TOL: f64 = 1e-10;
/// Relative tolerance for PSD tests (smallest eigenvalue ≥ −tol · largest |eigenvalue|).
const PSD_TOL: f64 = 1e-12;

/// The problem's matrices and settings; `Default` gives our defaults (the paper gives none).
///
/// Defaults: `A = [[0.9, 0.3], [−0.2, 0.95]]`, `B = [[0.5, 0, 0.2, −0.1], [0, 0.4, 0.1, 0.3]]`,
/// `Q = I₂`, `R = 0.1 I₄`, `W = 0.01 I₂`, `horizon = 1000`, `bounds = None` (= `[−2, 2]` for
/// each of the `m·n` gains).
#[derive(Debug, Clone, PartialEq)]
pub struct LqrConfig {
    /// State matrix `A` (n×n).
    pub a: DMatrix<f64>,
    /// Input matrix `B` (n×m).
    pub b: DMatrix<f64>,
    /// State cost `Q` (n×n, symmetric PSD, not zero).
    pub q: DMatrix<f64>,
    /// Control cost `R` (m×m, symmetric PD).
    pub r: DMatrix<f64>,
    /// Process-noise covariance `W` (n×n, symmetric PSD).
    pub w: DMatrix<f64>,
    /// Horizon `N ≥ 1` (number of controlled steps).
    pub horizon: usize,
    /// Box for `θ`, one `(lo, hi)` per gain in row-major order; `None` = `[−2, 2]^{m·n}`.
    pub bounds: Option<Vec<(f64, f64)>>,
}

impl Default for LqrConfig {
    fn default() -> Self {
        LqrConfig {
            a: DMatrix::from_row_slice(2, 2, &[0.9, 0.3, -0.2, 0.95]),
            b: DMatrix::from_row_slice(2, 4, &[0.5, 0.0, 0.2, -0.1, 0.0, 0.4, 0.1, 0.3]),
            q: DMatrix::identity(2, 2),
            r: DMatrix::identity(4, 4) * 0.1,
            w: DMatrix::identity(2, 2) * 0.01,
            horizon: 1000,
            bounds: None,
        }
    }
}

/// The stochastic LQR benchmark: validated matrices, the box, and the DARE optimum.
#[derive(Debug, Clone)]
pub struct StochasticLqr {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    w: DMatrix<f64>,
    /// `F` (n×n, row-major) with `F Fᵀ = W`, from the eigendecomposition (W may be singular).
    noise_factor: Vec<f64>,
    horizon: usize,
    bounds: Vec<(f64, f64)>,
    /// The DARE solution, or why there is none (kept so that construction does not fail for
    /// problems that are valid benchmarks but have no stabilizing solution).
    optimum: std::result::Result<DareSolution, Error>,
}

/// The closed loop of one gain: `M = A + BL` and the per-step cost matrix `C = Q + LᵀRL`, both
/// n×n row-major, plus a state threshold that keeps every product finite.
struct ClosedLoop {
    n: usize,
    m: Vec<f64>,
    c: Vec<f64>,
    /// Rescale the state when `‖y‖_∞` exceeds this.
    threshold: f64,
}

/// Standard normal draws for the rollouts: Marsaglia's polar method on pairs of
/// [`Rng::uniform`] draws, using both normals of each accepted pair.
///
/// Why not [`Rng::normal`]: that Box–Muller draw discards half its work and needs a cosine;
/// the noise dominates a rollout's run time, and the polar method roughly halves it.
/// The sequence is a pure function of the seed (part of the reproducibility contract).
#[derive(Debug, Clone)]
pub struct NormalStream {
    rng: Rng,
    spare: Option<f64>,
}

impl NormalStream {
    /// The stream for `seed` (`Rng::new(seed)` underneath).
    pub fn new(seed: u64) -> Self {
        NormalStream {
            rng: Rng::new(seed),
            spare: None,
        }
    }

    /// The next standard normal draw.
    #[inline]
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.rng.uniform() - 1.0;
            let v = 2.0 * self.rng.uniform() - 1.0;
            let s = u * u + v * v;
            // s = 0 has probability 2^-106; reject it to keep the log finite.
            if s < 1.0 && s > 0.0 {
                let k = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(v * k);
                return u * k;
            }
        }
    }
}

impl StochasticLqr {
    /// Validate `config` and solve the DARE once.
    ///
    /// Errors ([`Error::InvalidArgument`], naming the argument `A`, `B`, `Q`, `R`, `W`,
    /// `horizon` or `bounds`): wrong shapes (A square n×n, B n×m with m ≥ 1, Q and W n×n, R m×m,
    /// bounds of length m·n), non-finite entries, asymmetric or indefinite Q/W, Q = 0, R not
    /// PD, horizon 0, bounds with `lo ≥ hi` or non-finite ends.
    pub fn new(config: LqrConfig) -> Result<Self> {
        let LqrConfig {
            a,
            b,
            q,
            r,
            w,
            horizon,
            bounds,
        } = config;
        let n = a.nrows();
        if n == 0 || a.ncols() != n {
            return Err(Error::invalid(
                "A",
                format!(
                    "must be square and non-empty, got {}x{}",
                    a.nrows(),
                    a.ncols()
                ),
            ));
        }
        check_finite("A", &a)?;
        if b.nrows() != n || b.ncols() == 0 {
            return Err(Error::invalid(
                "B",
                format!(
                    "must be n x m with n = {n} rows (as A) and m >= 1 columns, got {}x{}",
                    b.nrows(),
                    b.ncols()
                ),
            ));
        }
        check_finite("B", &b)?;
        let m = b.ncols();
        check_shape("Q", &q, n, n)?;
        check_finite("Q", &q)?;
        let q = check_psd("Q", &q)?;
        if q.iter().all(|&v| v == 0.0) {
            return Err(Error::invalid(
                "Q",
                "must not be zero (the cost would be identically zero)",
            ));
        }
        check_shape("R", &r, m, m)?;
        check_finite("R", &r)?;
        let r = check_pd("R", &r)?;
        check_shape("W", &w, n, n)?;
        check_finite("W", &w)?;
        let w = check_psd("W", &w)?;
        if horizon == 0 {
            return Err(Error::invalid("horizon", "must be at least 1, got 0"));
        }
        let d = n * m;
        let bounds = match bounds {
            None => vec![(-2.0, 2.0); d],
            Some(bd) => {
                if bd.len() != d {
                    return Err(Error::invalid(
                        "bounds",
                        format!("needs m*n = {d} (lo, hi) pairs, got {}", bd.len()),
                    ));
                }
                for (i, &(lo, hi)) in bd.iter().enumerate() {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(Error::invalid(
                            "bounds",
                            format!("pair {i} must be finite with lo < hi, got ({lo}, {hi})"),
                        ));
                    }
                }
                bd
            }
        };
        // F = V diag(sqrt(max(λ, 0))) so that F Fᵀ = W even for a singular W.
        let eig = w.clone().symmetric_eigen();
        let mut noise_factor = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                noise_factor[i * n + j] =
                    eig.eigenvectors[(i, j)] * eig.eigenvalues[j].max(0.0).sqrt();
            }
        }
        let optimum = dare::solve_dare_unchecked(&a, &b, &q, &r);
        Ok(StochasticLqr {
            a,
            b,
            q,
            r,
            w,
            noise_factor,
            horizon,
            bounds,
            optimum,
        })
    }

    /// The problem with the defaults of [`LqrConfig::default`] (2 states, 4 controls, 8 gains).
    pub fn with_defaults() -> Self {
        Self::new(LqrConfig::default()).expect("the default LQR configuration is valid")
    }

    /// Number of parameters `d = m·n`.
    pub fn dim(&self) -> usize {
        self.a.nrows() * self.b.ncols()
    }

    /// State dimension `n`.
    pub fn state_dim(&self) -> usize {
        self.a.nrows()
    }

    /// Control dimension `m`.
    pub fn control_dim(&self) -> usize {
        self.b.ncols()
    }

    /// Horizon `N`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The box for `θ`, one `(lo, hi)` per gain in row-major order (length `m·n`).
    pub fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// `A` (n×n).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// `B` (n×m).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// `Q` (n×n, symmetrized).
    pub fn q(&self) -> &DMatrix<f64> {
        &self.q
    }
    /// `R` (m×m, symmetrized).
    pub fn r(&self) -> &DMatrix<f64> {
        &self.r
    }
    /// `W` (n×n, symmetrized).
    pub fn w(&self) -> &DMatrix<f64> {
        &self.w
    }

    /// The gain `L` (m×n) of `θ` (row-major), after validating `θ` (length `m·n`, finite,
    /// `|θ_i| ≤` [`MAX_ABS_GAIN`]); `name` is the argument named in the error.
    fn gain_checked(&self, theta: &[f64], name: &'static str) -> Result<DMatrix<f64>> {
        let d = self.dim();
        if theta.len() != d {
            return Err(Error::invalid(
                name,
                format!("needs length m*n = {d}, got {}", theta.len()),
            ));
        }
        if let Some((i, v)) = theta
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_ABS_GAIN))
        {
            return Err(Error::invalid(
                name,
                format!("entry {i} must be finite with |value| <= {MAX_ABS_GAIN:e}, got {v}"),
            ));
        }
        Ok(DMatrix::from_row_slice(
            self.control_dim(),
            self.state_dim(),
            theta,
        ))
    }

    /// The gain `L` (m×n) for `θ = vec(L)` (row-major). Errors name `theta`.
    pub fn gain(&self, theta: &[f64]) -> Result<DMatrix<f64>> {
        self.gain_checked(theta, "theta")
    }

    fn closed_loop(&self, theta: &[f64], name: &'static str) -> Result<ClosedLoop> {
        let l = self.gain_checked(theta, name)?;
        let n = self.state_dim();
        let m = &self.a + &self.b * &l;
        let c = symmetrize(&self.q + l.transpose() * &self.r * &l);
        if !(m.iter().all(|v| v.is_finite()) && c.iter().all(|v| v.is_finite())) {
            return Err(Error::invalid(
                name,
                "gain too large for these A, B, R: A + BL or LᵀRL overflows",
            ));
        }
        let row_major = |x: &DMatrix<f64>| -> Vec<f64> {
            let mut v = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    v[i * n + j] = x[(i, j)];
                }
            }
            v
        };
        let nf = n as f64;
        let m_max = m.amax().max(f64::MIN_POSITIVE) * nf;
        let c_max = c.amax().max(f64::MIN_POSITIVE) * nf * nf;
        // With ‖y‖_∞ ≤ threshold: |yᵀCy| ≤ 1e250 (so the running sum cannot overflow for any
        // horizon below 1e50) and |(M y)_i| ≤ 1e250; the 1e100 ceiling keeps stable runs
        // far from both.
        let threshold = 1e100_f64.min((1e250 / c_max).sqrt()).min(1e250 / m_max);
        Ok(ClosedLoop {
            n,
            m: row_major(&m),
            c: row_major(&c),
            threshold,
        })
    }

    /// One noisy rollout: `f(θ) = log(J / N)` (eq. 10), deterministic for a given `seed`.
    ///
    /// Draw order (part of the reproducibility contract): [`NormalStream::new`]`(seed)`
    /// gives `x_0` (n normals), then `z_t` (n normals) for `w_t = F z_t`, `t = 0, …, N−1`, with
    /// `F Fᵀ = W` (`F = V diag(√λ)` from the eigendecomposition `W = V diag(λ) Vᵀ`).
    /// Finite for every finite gain (see the module docs on unstable gains).
    /// Errors name `theta` (wrong length, non-finite, or `|θ_i| >` [`MAX_ABS_GAIN`]).
    pub fn evaluate(&self, theta: &[f64], seed: u64) -> Result<f64> {
        let cl = self.closed_loop(theta, "theta")?;
        Ok(self.rollout_log_cost(&cl, seed) - (self.horizon as f64).ln())
    }

    /// [`evaluate`](Self::evaluate) for each row of `thetas` (k×d) with `seeds[i]` for row
    /// `i`, in parallel (rayon). Each rollout depends only on its row and seed, so the result
    /// does not depend on the number of threads. Errors name `thetas` or `seeds`.
    pub fn evaluate_many(&self, thetas: &DMatrix<f64>, seeds: &[u64]) -> Result<Vec<f64>> {
        let d = self.dim();
        if thetas.ncols() != d {
            return Err(Error::invalid(
                "thetas",
                format!("needs d = m*n = {d} columns, got {}", thetas.ncols()),
            ));
        }
        if seeds.len() != thetas.nrows() {
            return Err(Error::invalid(
                "seeds",
                format!(
                    "needs one seed per row of thetas ({}), got {}",
                    thetas.nrows(),
                    seeds.len()
                ),
            ));
        }
        let rows: Vec<Vec<f64>> = (0..thetas.nrows())
            .map(|i| thetas.row(i).iter().copied().collect())
            .collect();
        let loops = rows
            .iter()
            .map(|row| self.closed_loop(row, "thetas"))
            .collect::<Result<Vec<_>>>()?;
        let log_n = (self.horizon as f64).ln();
        Ok(loops
            .par_iter()
            .zip(seeds.par_iter())
            .map(|(cl, &seed)| self.rollout_log_cost(cl, seed) - log_n)
            .collect())
    }

    /// `log J` of one rollout; no allocation inside the time loop.
    fn rollout_log_cost(&self, cl: &ClosedLoop, seed: u64) -> f64 {
        let n = cl.n;
        let (mm, cc, ff, q) = (&cl.m, &cl.c, &self.noise_factor, &self.q);
        let mut rng = NormalStream::new(seed);
        let mut y: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let mut y_next = vec![0.0; n];
        let mut z = vec![0.0; n];
        // x_t = e^{log_scale} y_t; `acc` is the running cost in units of e^{2 log_scale};
        // `noise_scale` = e^{−log_scale}.
        let mut log_scale = 0.0_f64;
        let mut noise_scale = 1.0_f64;
        let mut acc = 0.0_f64;
        for _ in 0..self.horizon {
            acc += quad_form(cc, &y);
            for zi in z.iter_mut() {
                *zi = rng.next();
            }
            let mut big = 0.0_f64;
            for i in 0..n {
                let (mrow, frow) = (&mm[i * n..(i + 1) * n], &ff[i * n..(i + 1) * n]);
                let mut drift = 0.0;
                let mut noise = 0.0;
                for j in 0..n {
                    drift += mrow[j] * y[j];
                    noise += frow[j] * z[j];
                }
                let v = drift + noise_scale * noise;
                y_next[i] = v;
                big = big.max(v.abs());
            }
            std::mem::swap(&mut y, &mut y_next);
            if big > cl.threshold {
                let inv = 1.0 / big;
                for yi in y.iter_mut() {
                    *yi *= inv;
                }
                acc *= inv * inv;
                noise_scale *= inv;
                log_scale += big.ln();
                if noise_scale < NOISE_FLUSH {
                    // The noise is below 1e-200 of a state of norm ≥ 1: drop it rather than
                    // let it turn subnormal (which is slow and changes nothing).
                    noise_scale = 0.0;
                }
            }
        }
        let mut terminal = 0.0;
        for i in 0..n {
            let mut qi = 0.0;
            for j in 0..n {
                qi += q[(i, j)] * y[j];
            }
            terminal += y[i] * qi;
        }
        acc += terminal;
        2.0 * log_scale + acc.ln()
    }

    /// `log E[J]` exactly, by the state-covariance recursion `S_{t+1} = M S_t Mᵀ + W`,
    /// `S_0 = I`, `E[J] = Σ_{t<N} tr(C S_t) + tr(Q S_N)` with `M = A + BL`, `C = Q + LᵀRL`,
    /// carried out on a scaled covariance so that it is finite for every finite gain.
    pub fn log_expected_cost(&self, theta: &[f64]) -> Result<f64> {
        let cl = self.closed_loop(theta, "theta")?;
        let n = cl.n;
        let (mm, cc) = (&cl.m, &cl.c);
        let w: Vec<f64> = (0..n * n).map(|k| self.w[(k / n, k % n)]).collect();
        let q: Vec<f64> = (0..n * n).map(|k| self.q[(k / n, k % n)]).collect();
        // S_t = e^{log_scale} Σ_t (all n×n row-major); `acc` in units of e^{log_scale};
        // `w_scale` = e^{−log_scale}. Plain loops: for the small n of interest they beat gemm
        // calls and allocate nothing inside the time loop.
        let mut sigma = vec![0.0; n * n];
        for i in 0..n {
            sigma[i * n + i] = 1.0;
        }
        let mut tmp = vec![0.0; n * n];
        let mut log_scale = 0.0_f64;
        let mut w_scale = 1.0_f64;
        let mut acc = 0.0_f64;
        // Σ ≤ threshold² entrywise keeps tr(CΣ) ≤ 1e250 and MΣMᵀ ≤ 1e250 (cf. `closed_loop`).
        let threshold = cl.threshold * cl.threshold;
        for _ in 0..self.horizon {
            acc += trace_of_product(cc, &sigma, n);
            // tmp = M Σ
            for i in 0..n {
                for j in 0..n {
                    let mut v = 0.0;
                    for k in 0..n {
                        v += mm[i * n + k] * sigma[k * n + j];
                    }
                    tmp[i * n + j] = v;
                }
            }
            // Σ = tmp Mᵀ + w_scale W
            let mut big = 0.0_f64;
            for i in 0..n {
                for j in 0..n {
                    let mut v = w_scale * w[i * n + j];
                    for k in 0..n {
                        v += tmp[i * n + k] * mm[j * n + k];
                    }
                    sigma[i * n + j] = v;
                    big = big.max(v.abs());
                }
            }
            if big > threshold {
                let inv = 1.0 / big;
                for v in sigma.iter_mut() {
                    *v *= inv;
                }
                acc *= inv;
                w_scale *= inv;
                log_scale += big.ln();
                if w_scale < NOISE_FLUSH {
                    w_scale = 0.0; // as in the rollout: negligible, and avoids subnormals
                }
            }
        }
        acc += trace_of_product(&q, &sigma, n);
        Ok(log_scale + acc.ln())
    }

    /// `E[J]` (exact); saturates at `f64::MAX` when `E[J] > 1.8e308` (unstable gains), so it
    /// stays finite and monotone; use [`expected_log_cost`](Self::expected_log_cost) there.
    pub fn expected_cost(&self, theta: &[f64]) -> Result<f64> {
        Ok(self.log_expected_cost(theta)?.exp().min(f64::MAX))
    }

    /// `log(E[J] / N)`, exact: what regret is measured in. Note `E[log(J/N)]` (the mean of
    /// [`evaluate`](Self::evaluate)) is slightly lower (Jensen).
    pub fn expected_log_cost(&self, theta: &[f64]) -> Result<f64> {
        Ok(self.log_expected_cost(theta)? - (self.horizon as f64).ln())
    }

    /// The DARE solution (stationary optimum), or why there is none (error naming `A`).
    pub fn dare(&self) -> Result<&DareSolution> {
        self.optimum.as_ref().map_err(Clone::clone)
    }

    /// The optimal stationary gain `L* = −(R + BᵀPB)⁻¹BᵀPA` (m×n) for `u = L x`.
    pub fn optimal_gain(&self) -> Result<DMatrix<f64>> {
        Ok(self.dare()?.gain.clone())
    }

    /// `vec(L*)` in row-major order (length `m·n`). It may lie outside [`bounds`](Self::bounds)
    /// for user-supplied boxes.
    pub fn optimal_theta(&self) -> Result<Vec<f64>> {
        let g = &self.dare()?.gain;
        let (m, n) = g.shape();
        Ok((0..m)
            .flat_map(|i| (0..n).map(move |j| g[(i, j)]))
            .collect())
    }

    /// Spectral radius of the closed loop `A + BL` (stable iff < 1). Errors name `theta`.
    pub fn spectral_radius(&self, theta: &[f64]) -> Result<f64> {
        let l = self.gain(theta)?;
        spectral_radius(&(&self.a + &self.b * l)).ok_or_else(|| Error::NonFinite {
            what: "eigenvalues of A + BL (Schur iteration did not converge)".into(),
        })
    }
}

impl Default for StochasticLqr {
    fn default() -> Self {
        Self::with_defaults()
    }
}

/// `yᵀ C y` for C (n×n, row-major).
#[inline]
fn quad_form(c: &[f64], y: &[f64]) -> f64 {
    let n = y.len();
    let mut s = 0.0;
    for i in 0..n {
        let row = &c[i * n..(i + 1) * n];
        let mut ci = 0.0;
        for j in 0..n {
            ci += row[j] * y[j];
        }
        s += y[i] * ci;
    }
    s
}

/// `tr(X Y)` for n×n row-major matrices.
#[inline]
fn trace_of_product(x: &[f64], y: &[f64], n: usize) -> f64 {
    let mut t = 0.0;
    for i in 0..n {
        for k in 0..n {
            t += x[i * n + k] * y[k * n + i];
        }
    }
    t
}

/// `(X + Xᵀ) / 2`.
pub(crate) fn symmetrize(x: DMatrix<f64>) -> DMatrix<f64> {
    let t = x.transpose();
    (x + t) * 0.5
}

/// Largest eigenvalue modulus of a square matrix; `None` if the Schur iteration fails.
pub(crate) fn spectral_radius(x: &DMatrix<f64>) -> Option<f64> {
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let schur = Schur::try_new(x.clone(), f64::EPSILON, 10_000)?;
    Some(
        schur
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max),
    )
}

pub(crate) fn check_shape(
    name: &'static str,
    x: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<()> {
    if x.shape() != (rows, cols) {
        return Err(Error::invalid(
            name,
            format!("must be {rows}x{cols}, got {}x{}", x.nrows(), x.ncols()),
        ));
    }
    Ok(())
}

pub(crate) fn check_finite(name: &'static str, x: &DMatrix<f64>) -> Result<()> {
    if let Some(v) = x.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid(
            name,
            format!("entries must be finite, found {v}"),
        ));
    }
    Ok(())
}

/// Check symmetry (to [`SYMMETRY_TOL`] of the largest entry) and return the symmetrized matrix.
fn check_symmetric(name: &'static str, x: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let asym = (x - x.transpose()).amax();
    if asym > SYMMETRY_TOL * x.amax() {
        return Err(Error::invalid(
            name,
            format!("must be symmetric, max |X - Xᵀ| = {asym:e}"),
        ));
    }
    Ok(symmetrize(x.clone()))
}

/// Check symmetric positive semi-definite; returns the symmetrized matrix.
pub(crate) fn check_psd(name: &'static str, x: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let s = check_symmetric(name, x)?;
    let ev = s.clone().symmetric_eigenvalues();
    let min = ev.min();
    let scale = ev.amax();
    if min < -PSD_TOL * scale {
        return Err(Error::invalid(
            name,
            format!("must be positive semi-definite, smallest eigenvalue {min:e}"),
        ));
    }
    Ok(s)
}

/// Check symmetric positive definite (Cholesky succeeds); returns the symmetrized matrix.
pub(crate) fn check_pd(name: &'static str, x: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let s = check_symmetric(name, x)?;
    if s.clone().cholesky().is_none() {
        let min = s.clone().symmetric_eigenvalues().min();
        return Err(Error::invalid(
            name,
            format!("must be positive definite, smallest eigenvalue {min:e}"),
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Moments of the polar-method stream: mean 0, variance 1, kurtosis 3, and the tail mass
    /// P(|z| > 2) = 0.0455.
    #[test]
    fn normal_stream_has_normal_moments() {
        let mut s = NormalStream::new(17);
        let n = 400_000;
        let (mut m1, mut m2, mut m4, mut tail) = (0.0, 0.0, 0.0, 0);
        for _ in 0..n {
            let z = s.next();
            m1 += z;
            m2 += z * z;
            m4 += z * z * z * z;
            if z.abs() > 2.0 {
                tail += 1;
            }
        }
        let nf = n as f64;
        assert!((m1 / nf).abs() < 0.005);
        assert!((m2 / nf - 1.0).abs() < 0.01);
        assert!((m4 / nf - 3.0).abs() < 0.06);
        assert!((tail as f64 / nf - 0.045_500).abs() < 0.002);
        // Consecutive draws (the pair members) are uncorrelated.
        let mut s = NormalStream::new(18);
        let mut c = 0.0;
        for _ in 0..n / 2 {
            c += s.next() * s.next();
        }
        assert!((c / (nf / 2.0)).abs() < 0.01);
    }

    #[test]
    fn quad_form_and_trace_match_nalgebra() {
        let c = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.1, 0.5, 1.0, -0.2, 0.1, -0.2, 3.0]);
        let y = [0.3, -1.2, 0.7];
        let yv = nalgebra::DVector::from_row_slice(&y);
        let rm: Vec<f64> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| c[(i, j)])
            .collect();
        let expect = (yv.transpose() * &c * &yv)[(0, 0)];
        assert!((quad_form(&rm, &y) - expect).abs() < 1e-14);
        let s = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, -1.0, 0.5, 4.0, 0.0, 1.0, 1.0]);
        let rm = |x: &DMatrix<f64>| -> Vec<f64> { (0..9).map(|k| x[(k / 3, k % 3)]).collect() };
        assert!((trace_of_product(&rm(&c), &rm(&s), 3) - (&c * &s).trace()).abs() < 1e-13);
    }
}
