//! Dense symmetric-positive-definite kernels for the GP, on column-major `nalgebra` matrices.
//!
//! Why not `nalgebra::Cholesky`: it is unblocked (one `axpy` per pair of columns), which is
//! memory-bound and about an order of magnitude slower than a blocked factorization whose
//! trailing updates go through `gemm` (nalgebra dispatches large dynamic `gemm` to
//! `matrixmultiply`). At n = 1000 that is the difference between a usable and an unusable
//! hyperparameter fit. We also need our own pivot floor (a pivot that is positive but tiny
//! relative to the diagonal is rounding noise, not information) and in-place buffers.

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};

/// Block size of the blocked algorithms: the inner dimension handed to `gemm`.
const NB: usize = 128;
/// Block size of [`solve_lower_multi`]: smaller than `NB` because its diagonal blocks are
/// solved one right-hand side at a time (vector `axpy`s), which is several times slower per
/// flop than the `gemm` update below them; with 32 most of the work goes to `gemm` already at
/// n = 100 (measured: 2,000 candidates at n = 200, d = 8 take 1.3× less time than with 128).
const NB_MULTI: usize = 32;
/// Column-chunk width of the Cholesky trailing update (fewer, larger `gemm` calls).
const TRAIL_W: usize = 256;

/// In-place lower Cholesky factorization `A = L Lᵀ` of the symmetric `a` (n × n; only the lower
/// triangle is read). On success the lower triangle holds `L`, the strict upper triangle is
/// zeroed, and `true` is returned. Returns `false` (leaving `a` partly overwritten) as soon as a
/// pivot is not finite or not `> floor` (`floor ≥ 0`, in the units of `a`).
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>, floor: f64) -> bool {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    let mut k0 = 0;
    while k0 < n {
        let k1 = (k0 + NB).min(n);
        // Block column k0..k1, rows k0..n: all updates from earlier block columns are already
        // applied, so a left-looking sweep inside the block factors the diagonal block and
        // solves the panel below it in one go.
        {
            let s = a.as_mut_slice();
            for j in k0..k1 {
                let (left, right) = s.split_at_mut(j * n);
                let cj = &mut right[..n];
                for p in k0..j {
                    let cp = &left[p * n..(p + 1) * n];
                    let f = cp[j];
                    if f != 0.0 {
                        for (x, &y) in cj[j..].iter_mut().zip(&cp[j..]) {
                            *x -= f * y;
                        }
                    }
                }
                let piv = cj[j];
                if !(piv.is_finite() && piv > floor) {
                    return false;
                }
                let r = piv.sqrt();
                cj[j] = r;
                let inv = 1.0 / r;
                for x in &mut cj[j + 1..] {
                    *x *= inv;
                }
            }
        }
        // Trailing update A22 -= P Pᵀ, P = L[k1.., k0..k1], by column chunks of width TRAIL_W:
        // only the lower part (plus the upper half of each diagonal chunk) is computed, in few,
        // large `gemm` calls.
        if k1 < n {
            let m = n - k1;
            let p = a.view((k1, k0), (m, k1 - k0)).clone_owned();
            let pt = p.transpose();
            let mut c0 = k1;
            while c0 < n {
                let c1 = (c0 + TRAIL_W).min(n);
                let mut target = a.view_mut((c0, c0), (n - c0, c1 - c0));
                target.gemm(
                    -1.0,
                    &p.rows(c0 - k1, n - c0),
                    &pt.columns(c0 - k1, c1 - c0),
                    1.0,
                );
                c0 = c1;
            }
        }
        k0 = k1;
    }
    a.fill_upper_triangle(0.0, 1);
    true
}

/// Solve `L X = B` in place (`B` ← `X`) for lower-triangular `l` (n × n) and `b` (n × m).
pub(crate) fn solve_lower_in_place(l: DMatrixView<'_, f64>, mut b: DMatrixViewMut<'_, f64>) {
    let n = l.nrows();
    let m = b.ncols();
    debug_assert_eq!(b.nrows(), n);
    let mut ld = Vec::with_capacity(NB * NB);
    let mut x = Vec::with_capacity(NB);
    let mut k0 = 0;
    while k0 < n {
        let k1 = (k0 + NB).min(n);
        let w = k1 - k0;
        // Dense copy of the diagonal block (column-major, w × w) for slice access.
        ld.clear();
        for j in 0..w {
            ld.extend(l.view((k0, k0 + j), (w, 1)).iter().copied());
        }
        for c in 0..m {
            x.clear();
            x.extend(b.view((k0, c), (w, 1)).iter().copied());
            for j in 0..w {
                let col = &ld[j * w..(j + 1) * w];
                let v = x[j] / col[j];
                x[j] = v;
                if v != 0.0 {
                    for (xi, li) in x[j + 1..].iter_mut().zip(&col[j + 1..]) {
                        *xi -= li * v;
                    }
                }
            }
            for (dst, src) in b.view_mut((k0, c), (w, 1)).iter_mut().zip(&x) {
                *dst = *src;
            }
        }
        if k1 < n {
            let top = b.rows(k0, w).clone_owned();
            b.rows_mut(k1, n - k1)
                .gemm(-1.0, &l.view((k1, k0), (n - k1, w)), &top, 1.0);
        }
        k0 = k1;
    }
}

/// Solve `L X = B` in place for lower-triangular `l` (n × n) and `m` right-hand sides stored
/// column-major in `b` (`b.len() == n · m`, column `c` at `[c·n, (c+1)·n)`). Blocked: each
/// diagonal block is solved column by column with the block in cache, and the rows below it
/// are updated by one `gemm` for all `m` columns, so `L` streams through memory once per
/// block instead of once per right-hand side. `top` is scratch (grows to `NB · m`); no other
/// allocation.
pub(crate) fn solve_lower_multi(l: &DMatrix<f64>, b: &mut [f64], m: usize, top: &mut Vec<f64>) {
    let n = l.nrows();
    debug_assert_eq!(b.len(), n * m);
    let s = l.as_slice();
    let mut k0 = 0;
    while k0 < n {
        let k1 = (k0 + NB_MULTI).min(n);
        let w = k1 - k0;
        for c in 0..m {
            let x = &mut b[c * n + k0..c * n + k1];
            for j in 0..w {
                let col = &s[(k0 + j) * n + k0..(k0 + j) * n + k1];
                let v = x[j] / col[j];
                x[j] = v;
                if v != 0.0 {
                    for (xi, &li) in x[j + 1..].iter_mut().zip(&col[j + 1..]) {
                        *xi -= li * v;
                    }
                }
            }
        }
        if k1 < n {
            top.clear();
            for c in 0..m {
                top.extend_from_slice(&b[c * n + k0..c * n + k1]);
            }
            let tv = DMatrixView::from_slice(top, w, m);
            let mut rest =
                DMatrixViewMut::from_slice_with_strides_mut(&mut b[k1..], n - k1, m, 1, n);
            rest.gemm(-1.0, &l.view((k1, k0), (n - k1, w)), &tv, 1.0);
        }
        k0 = k1;
    }
}

/// `Σ a_i b_i` over the common length, with eight independent partial sums: a plain
/// `iter().sum()` is one serial chain of floating-point adds (the compiler may not reorder
/// them), bound by the add latency; eight chains vectorize and pipeline. The summation order
/// is fixed, so the result is deterministic.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut acc = [0.0f64; 8];
    let (ac, bc) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// Solve `L x = b` in place for one right-hand side (`b` has length n). Allocation-free.
#[inline]
pub(crate) fn solve_lower_vec(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    debug_assert_eq!(b.len(), n);
    let s = l.as_slice();
    for j in 0..n {
        let col = &s[j * n..(j + 1) * n];
        let x = b[j] / col[j];
        b[j] = x;
        if x != 0.0 {
            for (bi, &li) in b[j + 1..].iter_mut().zip(&col[j + 1..]) {
                *bi -= li * x;
            }
        }
    }
}

/// Solve `Lᵀ x = b` in place for one right-hand side (`b` has length n). Allocation-free.
///
/// The dot products are summed serially, in index order. This is the solve behind
/// `alpha = K⁻¹ y`, where the order matters on degenerate data: with hundreds of duplicated
/// inputs and tiny noise, `alpha` is of order 1e11 with alternating signs and the predictive
/// mean `k_*ᵀ alpha` is a massive cancellation that the serial order gets exactly right
/// (`tests/test_reliability.py::test_gp_hundreds_of_duplicates`); the blocked [`dot`]
/// misses it by 0.09. See [`solve_lower_t_vec_fast`] for the hot path.
#[inline]
pub(crate) fn solve_lower_t_vec(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    debug_assert_eq!(b.len(), n);
    let s = l.as_slice();
    for j in (0..n).rev() {
        let col = &s[j * n..(j + 1) * n];
        let dot: f64 = b[j + 1..]
            .iter()
            .zip(&col[j + 1..])
            .map(|(x, y)| x * y)
            .sum();
        b[j] = (b[j] - dot) / col[j];
    }
}

/// [`solve_lower_t_vec`] with the dot products in eight independent partial sums ([`dot`]):
/// 1.5× faster at n = 100 (a serial sum is bound by the floating-point add latency). Used for
/// `K⁻¹ k_*` in the gradient of the predictive variance, evaluated hundreds of times per
/// acquisition search, where the summation order does not matter.
#[inline]
pub(crate) fn solve_lower_t_vec_fast(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    debug_assert_eq!(b.len(), n);
    let s = l.as_slice();
    for j in (0..n).rev() {
        let col = &s[j * n..(j + 1) * n];
        b[j] = (b[j] - dot(&b[j + 1..], &col[j + 1..])) / col[j];
    }
}

/// `K⁻¹ = L⁻ᵀ L⁻¹` from the Cholesky factor `l` (n × n), written in full (both triangles) to
/// `kinv`. `linv` is scratch of the same size. Costs about 2n³/3 flops, mostly in `gemm`.
pub(crate) fn inverse_from_cholesky(
    l: &DMatrix<f64>,
    linv: &mut DMatrix<f64>,
    kinv: &mut DMatrix<f64>,
) {
    let n = l.nrows();
    // L⁻¹ is lower triangular: block column J solves only the trailing system.
    linv.fill(0.0);
    let mut j0 = 0;
    while j0 < n {
        let j1 = (j0 + NB).min(n);
        for j in j0..j1 {
            linv[(j, j)] = 1.0;
        }
        solve_lower_in_place(
            l.view((j0, j0), (n - j0, n - j0)),
            linv.view_mut((j0, j0), (n - j0, j1 - j0)),
        );
        j0 = j1;
    }
    // K⁻¹[I, J] = Σ_{K ≥ I} L⁻¹[K, I]ᵀ L⁻¹[K, J] for block rows I ≥ J: one `gemm` per block
    // row I computes K⁻¹[I, 0..I1] (the lower triangle and the diagonal block).
    let linv_t = linv.transpose();
    let mut i0 = 0;
    while i0 < n {
        let i1 = (i0 + NB).min(n);
        let mut target = kinv.view_mut((i0, 0), (i1 - i0, i1));
        target.gemm(
            1.0,
            &linv_t.view((i0, i0), (i1 - i0, n - i0)),
            &linv.view((i0, 0), (n - i0, i1)),
            0.0,
        );
        i0 = i1;
    }
    kinv.fill_upper_triangle_with_lower_triangle();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn random_spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut r = Rng::new(seed);
        let a = DMatrix::from_fn(n, n, |_, _| r.normal());
        &a * a.transpose() + DMatrix::identity(n, n) * (n as f64)
    }

    #[test]
    fn blocked_cholesky_matches_nalgebra() {
        for &n in &[1usize, 5, 63, 64, 65, 150, 333] {
            let a = random_spd(n, n as u64);
            let mut l = a.clone();
            assert!(cholesky_in_place(&mut l, 0.0));
            let want = nalgebra::Cholesky::new(a.clone()).unwrap().unpack();
            let err = (&l - &want).abs().max();
            assert!(err < 1e-10 * a.abs().max(), "n={n} err={err}");
        }
    }

    #[test]
    fn cholesky_rejects_indefinite_and_nan() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut a, 0.0));
        let mut b = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, f64::NAN]);
        assert!(!cholesky_in_place(&mut b, 0.0));
    }

    #[test]
    fn solves_and_inverse() {
        for &n in &[3usize, 70, 140, 300] {
            let a = random_spd(n, 100 + n as u64);
            let mut l = a.clone();
            assert!(cholesky_in_place(&mut l, 0.0));
            let mut r = Rng::new(5);
            let bmat = DMatrix::from_fn(n, 7, |_, _| r.normal());
            let mut x = bmat.clone();
            solve_lower_in_place(l.as_view(), x.as_view_mut());
            assert!((&l * &x - &bmat).abs().max() < 1e-10);
            let b: Vec<f64> = (0..n).map(|_| r.normal()).collect();
            let mut v = b.clone();
            solve_lower_vec(&l, &mut v);
            let mut v2 = v.clone();
            solve_lower_t_vec(&l, &mut v);
            solve_lower_t_vec_fast(&l, &mut v2);
            assert!(
                v.iter()
                    .zip(&v2)
                    .all(|(a, b)| (a - b).abs() <= 1e-12 * a.abs().max(1.0))
            );
            let res = &a * nalgebra::DVector::from_vec(v) - nalgebra::DVector::from_vec(b);
            assert!(res.abs().max() < 1e-9);
            let mut bm: Vec<f64> = bmat.as_slice().to_vec();
            let mut top = Vec::new();
            solve_lower_multi(&l, &mut bm, 7, &mut top);
            let xm = DMatrix::from_column_slice(n, 7, &bm);
            assert!((&l * &xm - &bmat).abs().max() < 1e-10);
            let mut linv = DMatrix::zeros(n, n);
            let mut kinv = DMatrix::zeros(n, n);
            inverse_from_cholesky(&l, &mut linv, &mut kinv);
            let eye = &a * &kinv;
            assert!((eye - DMatrix::<f64>::identity(n, n)).abs().max() < 1e-10);
        }
    }
}
