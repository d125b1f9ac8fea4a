//! The discrete algebraic Riccati equation (DARE) of the infinite-horizon LQR,
//!
//! `P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q`,
//!
//! solved by the structure-preserving doubling algorithm (SDA) of Chu, Fan and Lin (2005,
//! "A structure-preserving doubling algorithm for discrete-time algebraic Riccati equations").
//! Why SDA: it needs only n×n solves, converges quadratically (each iteration doubles the
//! horizon of the implied finite-horizon Riccati recursion), and its `A_k` iterate is the
//! closed-loop matrix raised to the power `2^k`, so convergence itself certifies that the
//! solution is the stabilizing one.

use nalgebra::DMatrix;

use super::{check_finite, check_pd, check_psd, check_shape, spectral_radius, symmetrize};
use bo_core::{Error, Result};

/// Largest number of doubling steps; 2^64 implied Riccati steps is far beyond any horizon, so
/// hitting it means there is no stabilizing solution (or the closed loop is marginally stable).
const MAX_DOUBLINGS: usize = 64;

/// Relative change of the `H_k` iterate (Frobenius norm) below which SDA has converged.
/// SDA's increments shrink quadratically to exact zeros, so this can sit at machine precision.
const SDA_TOL: f64 = 1e-15;

/// Relative DARE residual above which a converged iterate is still rejected.
const MAX_RELATIVE_RESIDUAL: f64 = 1e-9;

/// The stabilizing solution of the DARE and the stationary LQR gain derived from it.
#[derive(Debug, Clone, PartialEq)]
pub struct DareSolution {
    /// The stabilizing solution `P` (n×n, symmetric positive semi-definite): the cost-to-go is
    /// `xᵀPx` per unit initial state in the noiseless infinite-horizon problem.
    pub p: DMatrix<f64>,
    /// The optimal stationary gain `L*` (m×n) for the convention `u = L x`:
    /// `L* = −(R + BᵀPB)⁻¹ BᵀPA`.
    pub gain: DMatrix<f64>,
    /// Doubling iterations used.
    pub iterations: usize,
    /// Relative residual `‖DARE(P)‖_F / max(1, ‖P‖_F)` of the returned `P`.
    pub residual: f64,
    /// Spectral radius of the closed loop `A + B L*` (< 1 for the stabilizing solution).
    pub closed_loop_spectral_radius: f64,
}

/// The DARE residual `AᵀPA − P − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q` (n×n) for a candidate `P`;
/// `None` when `R + BᵀPB` is not positive definite. Shapes are not checked here.
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let pa = p * a;
    let pb = p * b;
    let s = symmetrize(r + b.transpose() * &pb);
    let chol = s.cholesky()?;
    let k = chol.solve(&(b.transpose() * &pa));
    Some(a.transpose() * &pa - p - (a.transpose() * &pb) * k + q)
}

/// Solve the DARE for `A` (n×n), `B` (n×m), `Q` (n×n, symmetric PSD) and `R` (m×m, symmetric
/// PD) and return the stabilizing solution and the optimal gain for `u = L x`.
///
/// Errors: [`Error::InvalidArgument`] naming the argument for bad shapes, non-finite entries,
/// an asymmetric or indefinite `Q`/`R`; [`Error::InvalidArgument`] naming `A` when no
/// stabilizing solution exists (`(A, B)` not stabilizable or `(A, Q)` not detectable).
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DareSolution> {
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
    check_finite("A", a)?;
    let m = b.ncols();
    check_shape("B", b, n, m.max(1))?;
    check_finite("B", b)?;
    check_shape("Q", q, n, n)?;
    check_finite("Q", q)?;
    let q = check_psd("Q", q)?;
    check_shape("R", r, m, m)?;
    check_finite("R", r)?;
    let r = check_pd("R", r)?;
    solve_dare_unchecked(a, b, &q, &r)
}

/// [`solve_dare`] for inputs already validated (square `A`, matching shapes, symmetric PSD
/// `Q`, symmetric PD `R`).
pub(crate) fn solve_dare_unchecked(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DareSolution> {
    let n = a.nrows();
    let no_solution = |why: String| {
        Error::invalid(
            "A",
            format!(
                "the DARE has no stabilizing solution ((A, B) not stabilizable or (A, Q) not \
                 detectable): {why}"
            ),
        )
    };
    let r_chol = r
        .clone()
        .cholesky()
        .ok_or_else(|| Error::invalid("R", "must be positive definite"))?;
    // G_0 = B R⁻¹ Bᵀ, H_0 = Q, A_0 = A.
    let mut g = symmetrize(b * r_chol.solve(&b.transpose()));
    let mut h = q.clone();
    let mut ak = a.clone();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut converged = false;
    let mut iterations = 0;
    for it in 1..=MAX_DOUBLINGS {
        iterations = it;
        // I + G_k H_k is nonsingular for PSD G_k, H_k (its eigenvalues are 1 + λ(GH) ≥ 1).
        let lu = (&eye + &g * &h).lu();
        let (Some(w_a), Some(w_g)) = (lu.solve(&ak), lu.solve(&g)) else {
            return Err(no_solution(format!(
                "I + G H became singular at doubling step {it}"
            )));
        };
        let a_next = &ak * &w_a;
        let g_next = symmetrize(&g + &ak * w_g * ak.transpose());
        let h_next = symmetrize(&h + ak.transpose() * &h * &w_a);
        if !(a_next.iter().all(|v| v.is_finite())
            && g_next.iter().all(|v| v.is_finite())
            && h_next.iter().all(|v| v.is_finite()))
        {
            return Err(no_solution(format!(
                "the doubling iterates overflowed at step {it}"
            )));
        }
        let change = (&h_next - &h).norm();
        let scale = h_next.norm();
        ak = a_next;
        g = g_next;
        h = h_next;
        if change <= SDA_TOL * scale.max(f64::MIN_POSITIVE) {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(no_solution(format!(
            "no convergence after {MAX_DOUBLINGS} doubling steps"
        )));
    }
    let p = h;
    let pb = &p * b;
    let s = symmetrize(r + b.transpose() * &pb);
    let s_chol = s
        .cholesky()
        .ok_or_else(|| no_solution("R + BᵀPB is not positive definite".into()))?;
    let gain = -s_chol.solve(&(pb.transpose() * a));
    let residual = dare_residual(a, b, q, r, &p)
        .map(|res| res.norm() / p.norm().max(1.0))
        .unwrap_or(f64::INFINITY);
    if residual.is_nan() || residual > MAX_RELATIVE_RESIDUAL {
        return Err(no_solution(format!(
            "relative residual {residual:.3e} after {iterations} doubling steps"
        )));
    }
    let rho = spectral_radius(&(a + b * &gain)).unwrap_or(f64::INFINITY);
    if rho.is_nan() || rho >= 1.0 {
        return Err(no_solution(format!(
            "the closed loop A + B L has spectral radius {rho:.6}"
        )));
    }
    Ok(DareSolution {
        p,
        gain,
        iterations,
        residual,
        closed_loop_spectral_radius: rho,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar DARE: P = a²P − a²b²P²/(r + b²P) + q, i.e. b²P² + (r − a²r − b²q)P − qr = 0,
    /// whose positive root is the stabilizing solution.
    #[test]
    fn scalar_dare_matches_the_quadratic_formula() {
        for &(a, b, q, r) in &[
            (0.9, 0.5, 1.0, 0.1),
            (1.7, -0.3, 2.0, 0.5),
            (-3.0, 2.0, 0.1, 4.0),
        ] {
            let s = solve_dare(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, b),
                &DMatrix::from_element(1, 1, q),
                &DMatrix::from_element(1, 1, r),
            )
            .unwrap();
            let (qa, qb, qc) = (b * b, r - a * a * r - b * b * q, -q * r);
            let p = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
            assert!(
                (s.p[(0, 0)] - p).abs() <= 1e-12 * p,
                "{} vs {p}",
                s.p[(0, 0)]
            );
            let l = -(b * p * a) / (r + b * b * p);
            assert!((s.gain[(0, 0)] - l).abs() <= 1e-12 * l.abs());
            assert!((a + b * l).abs() < 1.0);
        }
    }

    #[test]
    fn uncontrollable_unstable_mode_is_rejected() {
        // The second state is unstable (eigenvalue 1.5) and B cannot reach it.
        let a = DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 1.5]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        let err =
            solve_dare(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap_err();
        assert!(
            matches!(err, Error::InvalidArgument { name: "A", .. }),
            "{err}"
        );
    }
}
