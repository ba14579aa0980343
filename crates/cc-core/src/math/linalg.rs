//! Small dense linear algebra that never allocates: in-place Cholesky and triangular solves on
//! preallocated matrices (nalgebra's `cholesky()` consumes its input, which would force a copy
//! on the heap on every call).

use nalgebra::{DMatrix, Dim, Matrix, RawStorage, RawStorageMut, U1};

/// Relative pivot threshold of [`cholesky_in_place`]: a pivot below this fraction of the
/// largest diagonal entry means the matrix is singular to working precision.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// Calls `$f::<N>($args)` with `N` the size when it is one of the sizes of two- and three-arm
/// chains of 6- and 7-joint arms (and their 6×6 and 12×12 Schur complements), so that the
/// loops have constant trip counts and no bounds checks; `$f::<0>` (the size from the
/// arguments) otherwise.
macro_rules! by_size {
    ($n:expr, $f:ident($($arg:expr),*)) => {
        match $n {
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            12 => $f::<12>($($arg),*),
            13 => $f::<13>($($arg),*),
            14 => $f::<14>($($arg),*),
            18 => $f::<18>($($arg),*),
            19 => $f::<19>($($arg),*),
            20 => $f::<20>($($arg),*),
            21 => $f::<21>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}

/// `a · b` for slices of one length, four partial sums (independent chains).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `‖v‖₂`, summed in order (short vectors: a cone's rows).
#[inline(always)]
pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `a · b` for 6-vectors given as slices.
#[inline(always)]
pub(crate) fn dot6(a: &[f64], b: &[f64]) -> f64 {
    let (a, b) = (&a[..6], &b[..6]);
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
}

/// Overwrites the lower triangle of the symmetric positive-definite `a` (n×n) with its Cholesky
/// factor `L` (`a = L Lᵀ`). The strict upper triangle is left untouched. Fails with the index of
/// the first pivot that is not positive, or below [`PIVOT_TOLERANCE`] of the largest diagonal
/// entry (singular to working precision).
///
/// Right-looking, column by column on the column-major storage: once pivot `j` is known, every
/// later column `c` has `a_cj / a_jj` times column `j` subtracted (contiguous updates, in the
/// order of the textbook sums `a_ij − Σ_k L_ik L_jk`), and column `j` is scaled by `1/√a_jj`.
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), usize> {
    let n = a.nrows();
    cholesky_slice(a.as_mut_slice(), n, PIVOT_TOLERANCE)
}

/// Calls `$f::<N, LD>($args)` with the block size `N` and leading dimension `LD` as constants
/// when the block is one arm (6 or 7 joints) of a two- or three-arm chain of such arms, so the
/// strides are known at compile time too; `$f::<0, 0>` (both from the arguments) otherwise.
macro_rules! by_block {
    ($n:expr, $ld:expr, $f:ident($($arg:expr),*)) => {
        match ($n, $ld) {
            (6, 12) => $f::<6, 12>($($arg),*),
            (6, 13) => $f::<6, 13>($($arg),*),
            (7, 13) => $f::<7, 13>($($arg),*),
            (7, 14) => $f::<7, 14>($($arg),*),
            (6, 18) => $f::<6, 18>($($arg),*),
            (6, 19) => $f::<6, 19>($($arg),*),
            (7, 19) => $f::<7, 19>($($arg),*),
            (6, 20) => $f::<6, 20>($($arg),*),
            (7, 20) => $f::<7, 20>($($arg),*),
            (7, 21) => $f::<7, 21>($($arg),*),
            _ => $f::<0, 0>($($arg),*),
        }
    };
}

/// [`cholesky_in_place`] on the column-major n×n `s`, with relative pivot threshold `tolerance`
/// (0: fail only on a pivot that is not positive, as nalgebra's `cholesky()` does).
pub fn cholesky_slice(s: &mut [f64], n: usize, tolerance: f64) -> Result<(), usize> {
    let scale = max_diagonal(s, n, n);
    cholesky_slice_with_threshold(s, n, tolerance * scale)
}

/// [`cholesky_slice`] with an absolute pivot threshold: a pivot fails when it is not above
/// `threshold` (the caller scales it, e.g. by the largest diagonal entry of a block-diagonal
/// matrix of which `s` is one block).
pub fn cholesky_slice_with_threshold(s: &mut [f64], n: usize, threshold: f64) -> Result<(), usize> {
    by_size!(n, cholesky_dense(s, n, threshold))
}

/// [`cholesky_slice`] on the n×n diagonal block of a column-major matrix with leading dimension
/// `ld` (`ld ≥ n`): `s` starts at the block's top-left entry, column `c` of the block is
/// `s[c·ld..c·ld + n]`. A pivot fails when it is not above `threshold` (absolute: the caller
/// scales it, e.g. by the largest diagonal entry of the whole matrix). Only the block's lower
/// triangle is read and written. On a block-diagonal matrix, factoring each diagonal block is
/// the dense factorisation exactly: the dense algorithm's updates of later blocks subtract
/// products with zeros.
pub fn cholesky_block(s: &mut [f64], n: usize, ld: usize, threshold: f64) -> Result<(), usize> {
    by_block!(n, ld, cholesky_kernel(s, n, ld, threshold))
}

/// The largest |diagonal entry| of the n×n column-major `s` with leading dimension `ld`.
pub fn max_diagonal(s: &[f64], n: usize, ld: usize) -> f64 {
    (0..n).map(|i| s[i * ld + i].abs()).fold(0.0, f64::max)
}

#[inline(always)]
fn cholesky_dense<const N: usize>(s: &mut [f64], n: usize, threshold: f64) -> Result<(), usize> {
    cholesky_kernel::<N, N>(s, n, n, threshold)
}

/// The factorisation proper: size `N` and leading dimension `LD` fixed at compile time when not
/// 0 (else `n`, `ld`).
#[inline(always)]
fn cholesky_kernel<const N: usize, const LD: usize>(
    s: &mut [f64],
    n: usize,
    ld: usize,
    threshold: f64,
) -> Result<(), usize> {
    let n = if N == 0 { n } else { N };
    let ld = if LD == 0 { ld } else { LD };
    if n == 0 {
        return Ok(());
    }
    let len = (n - 1) * ld + n;
    let s = &mut s[..len];
    for j in 0..n {
        let (left, right) = s.split_at_mut(((j + 1) * ld).min(len));
        let col = &mut left[j * ld..j * ld + n];
        let d = col[j];
        if !(d > threshold) || !d.is_finite() {
            return Err(j);
        }
        // The trailing update with the unscaled column, a_ci −= (a_cj / d) a_ij, so the square
        // root (for the scaling below) is off the critical path from one pivot to the next.
        let inv_d = 1.0 / d;
        for (c, later) in (j + 1..n).zip(right.chunks_mut(ld)) {
            let f = col[c] * inv_d;
            for (x, a) in later[c..n].iter_mut().zip(&col[c..]) {
                *x -= a * f;
            }
        }
        let inv_sqrt = inv_d.sqrt();
        col[j] = d.sqrt();
        for x in &mut col[j + 1..] {
            *x *= inv_sqrt;
        }
    }
    Ok(())
}

/// `G = BᵀB` (m×m, both triangles, column-major) for the column-major n×m `b`: the Gram matrix
/// of its columns, each entry one dot product of length n (fixed at compile time for the arm
/// and Schur sizes, as for the factorisations).
pub fn gram(b: &[f64], n: usize, m: usize, g: &mut [f64]) {
    by_size!(n, gram_kernel(b, n, m, g))
}

#[inline(always)]
fn gram_kernel<const N: usize>(b: &[f64], n: usize, m: usize, g: &mut [f64]) {
    let n = if N == 0 { n } else { N };
    let (b, g) = (&b[..n * m], &mut g[..m * m]);
    for c in 0..m {
        let b_c = &b[c * n..c * n + n];
        for r in c..m {
            let b_r = &b[r * n..r * n + n];
            let v = b_c.iter().zip(b_r).fold(0.0, |acc, (x, y)| acc + x * y);
            g[c * m + r] = v;
            g[r * m + c] = v;
        }
    }
}

/// Solves `Lᵀ x = y` in place (back substitution, `L` the lower triangle of column-major `l`,
/// n×n, `b` of length n).
pub fn back_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    by_size!(n, back_kernel(l, n, b))
}

#[inline(always)]
fn back_kernel<const N: usize>(l: &[f64], n: usize, b: &mut [f64]) {
    let n = if N == 0 { n } else { N };
    let (l, b) = (&l[..n * n], &mut b[..n]);
    for i in (0..n).rev() {
        let col = &l[i * n..i * n + n];
        let mut s = b[i];
        for (x, l) in b[i + 1..].iter().zip(&col[i + 1..]) {
            s -= l * x;
        }
        b[i] = s / col[i];
    }
}

/// Solves `L Lᵀ x = b` for a contiguous `b` (length n) in place.
pub fn cholesky_solve_slice(l: &[f64], n: usize, b: &mut [f64]) {
    by_size!(n, solve_kernel(l, n, b))
}

/// The sweeps of the many-right-hand-side solves with one column: they multiply by the
/// reciprocal pivots, computed up front (independent divisions) instead of dividing on the
/// recurrence's critical path.
#[inline(always)]
fn solve_kernel<const N: usize>(l: &[f64], n: usize, b: &mut [f64]) {
    forward_many_kernel::<N, N>(l, n, n, b, 1);
    back_many_kernel::<N, N>(l, n, n, b, 1);
}

/// Solves `L Lᵀ x = b` in place, `l` holding the factor from [`cholesky_in_place`].
pub fn cholesky_solve_in_place<R: Dim, S: RawStorageMut<f64, R, U1>>(l: &DMatrix<f64>, b: &mut Matrix<f64, R, U1, S>) {
    let n = l.nrows();
    let ls = l.as_slice();
    for k in 0..n {
        let col = &ls[k * n + k..k * n + n];
        let y = b[k] / col[0];
        b[k] = y;
        for (i, l) in (k + 1..n).zip(&col[1..]) {
            b[i] -= l * y;
        }
    }
    for i in (0..n).rev() {
        let col = &ls[i * n + i..i * n + n];
        let mut s = b[i];
        for (k, l) in (i + 1..n).zip(&col[1..]) {
            s -= l * b[k];
        }
        b[i] = s / col[0];
    }
}

/// Solves `L Lᵀ X = B` in place for every column of `b`.
pub fn cholesky_solve_columns(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let (n, m) = (l.nrows(), b.ncols());
    assert_eq!(b.nrows(), n, "cholesky_solve_columns: B has {} rows, L is {n}×{n}", b.nrows());
    cholesky_solve_many(l.as_slice(), n, b.as_mut_slice(), m, false);
}

/// The condition number estimate `(max Lᵢᵢ / min Lᵢᵢ)²` of a matrix from its Cholesky factor —
/// a lower bound of the 2-norm condition number, free once the factor exists.
pub fn cholesky_condition_estimate(l: &DMatrix<f64>) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..l.nrows() {
        let d = l[(i, i)];
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (hi / lo).powi(2)
}

/// Inverts the square matrix `a` in place by Gauss–Jordan elimination with partial pivoting;
/// `swaps` (length n) is scratch. Fails with the column of the first pivot that is zero to
/// working precision. Allocates nothing.
pub fn invert_in_place(a: &mut DMatrix<f64>, swaps: &mut [usize]) -> Result<(), usize> {
    let n = a.nrows();
    let scale = a.amax().max(f64::MIN_POSITIVE);
    for c in 0..n {
        let (mut best, mut row) = (0.0, c);
        for r in c..n {
            if a[(r, c)].abs() > best {
                best = a[(r, c)].abs();
                row = r;
            }
        }
        if !(best > 1e-14 * scale) {
            return Err(c);
        }
        swaps[c] = row;
        if row != c {
            a.swap_rows(row, c);
        }
        let inv = 1.0 / a[(c, c)];
        a[(c, c)] = 1.0;
        for k in 0..n {
            a[(c, k)] *= inv;
        }
        for r in 0..n {
            if r != c {
                let f = a[(r, c)];
                if f != 0.0 {
                    a[(r, c)] = 0.0;
                    for k in 0..n {
                        let v = a[(c, k)];
                        a[(r, k)] -= f * v;
                    }
                }
            }
        }
    }
    // The loop inverted P·A; A⁻¹ = (P·A)⁻¹·P undoes the row swaps as column swaps, last first.
    for c in (0..n).rev() {
        if swaps[c] != c {
            a.swap_columns(swaps[c], c);
        }
    }
    Ok(())
}

/// `c = α a b + β c` by plain loops. nalgebra's `gemm` hands larger products to
/// `matrixmultiply`, which allocates packing buffers on every call; the matrices of a closed
/// chain (at most a few dozen rows) are faster this way, and nothing is allocated.
pub fn gemm_small<R1, C1, S1, R2, C2, S2, R3, C3, S3>(
    c: &mut Matrix<f64, R1, C1, S1>,
    alpha: f64,
    a: &Matrix<f64, R2, C2, S2>,
    b: &Matrix<f64, R3, C3, S3>,
    beta: f64,
) where
    R1: Dim,
    C1: Dim,
    S1: RawStorageMut<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
    R3: Dim,
    C3: Dim,
    S3: RawStorage<f64, R3, C3>,
{
    let (m, n, inner) = (c.nrows(), c.ncols(), a.ncols());
    debug_assert!(a.nrows() == m && b.nrows() == inner && b.ncols() == n, "gemm_small: shapes do not match");
    for j in 0..n {
        for i in 0..m {
            c[(i, j)] *= beta;
        }
        for k in 0..inner {
            let bkj = alpha * b[(k, j)];
            if bkj != 0.0 {
                for i in 0..m {
                    c[(i, j)] += a[(i, k)] * bkj;
                }
            }
        }
    }
}

/// Copies the column-major `rows`×`cols` block `src` (contiguous, `src.len() == rows·cols`) into
/// `dst` with its top-left corner at `(r0, c0)`: one slice copy per column (nalgebra's view
/// copies walk element by element through strides).
#[inline]
pub fn put_block(dst: &mut DMatrix<f64>, r0: usize, c0: usize, src: &[f64], rows: usize) {
    let ld = dst.nrows();
    let d = dst.as_mut_slice();
    for (c, col) in src.chunks_exact(rows).enumerate() {
        let start = (c0 + c) * ld + r0;
        d[start..start + rows].copy_from_slice(col);
    }
}

/// The 6×6 block of `src` with its top-left corner at `(r0, c0)`.
#[inline]
pub fn get_block6(src: &DMatrix<f64>, r0: usize, c0: usize) -> nalgebra::Matrix6<f64> {
    let ld = src.nrows();
    let s = src.as_slice();
    let mut out = nalgebra::Matrix6::zeros();
    for (c, col) in out.as_mut_slice().chunks_exact_mut(6).enumerate() {
        let start = (c0 + c) * ld + r0;
        col.copy_from_slice(&s[start..start + 6]);
    }
    out
}

/// Solves `L Lᵀ X = B` in place for the `m` columns of the column-major `b` (n×m), all columns
/// in one sweep (forward, then back): each entry of `L` is loaded once for all right-hand
/// sides, and the `m` independent recurrences overlap. With `forward_only` it stops after the
/// forward sweep, leaving `L⁻¹B`.
pub fn cholesky_solve_many(l: &[f64], n: usize, b: &mut [f64], m: usize, forward_only: bool) {
    by_size!(n, solve_many_dense(l, n, b, m, forward_only))
}

/// The back sweep of [`cholesky_solve_many`] alone: `X = L⁻ᵀ B`.
pub fn back_substitute_many(l: &[f64], n: usize, b: &mut [f64], m: usize) {
    by_size!(n, back_many_dense(l, n, b, m))
}

/// The forward sweep of [`cholesky_solve_many`], `B ← L⁻¹B`, for an n×n factor `L` that is a
/// diagonal block of a column-major matrix with leading dimension `ld` (as in
/// [`cholesky_block`]) and the `m` right-hand sides the matching rows of a column-major matrix
/// with the same leading dimension: `l` starts at the block's top-left entry, `b` at the block's
/// first row of its first column, column `c` is `b[c·ld..c·ld + n]`.
pub fn forward_substitute_many_block(l: &[f64], n: usize, ld: usize, b: &mut [f64], m: usize) {
    by_block!(n, ld, forward_many_kernel(l, n, ld, b, m))
}

/// The back sweep `B ← L⁻ᵀB` on a block, laid out as in [`forward_substitute_many_block`].
pub fn back_substitute_many_block(l: &[f64], n: usize, ld: usize, b: &mut [f64], m: usize) {
    by_block!(n, ld, back_many_kernel(l, n, ld, b, m))
}

/// The largest n for which the many-right-hand-side solves multiply by reciprocals of the
/// pivots (kept on the stack) instead of dividing `m` times by each.
const RECIPROCALS: usize = 32;

#[inline(always)]
fn reciprocal_pivots(l: &[f64], n: usize, ld: usize) -> [f64; RECIPROCALS] {
    let mut r = [0.0; RECIPROCALS];
    if n <= RECIPROCALS {
        for (k, x) in r[..n].iter_mut().enumerate() {
            *x = 1.0 / l[k * ld + k];
        }
    }
    r
}

#[inline(always)]
fn solve_many_dense<const N: usize>(l: &[f64], n: usize, b: &mut [f64], m: usize, forward_only: bool) {
    forward_many_kernel::<N, N>(l, n, n, b, m);
    if !forward_only {
        back_many_kernel::<N, N>(l, n, n, b, m);
    }
}

#[inline(always)]
fn back_many_dense<const N: usize>(l: &[f64], n: usize, b: &mut [f64], m: usize) {
    back_many_kernel::<N, N>(l, n, n, b, m)
}

/// `B ← L⁻¹B`: size `N` and leading dimension `LD` (of `l` and of `b`) fixed at compile time
/// when not 0 (else `n`, `ld`).
#[inline(always)]
fn forward_many_kernel<const N: usize, const LD: usize>(l: &[f64], n: usize, ld: usize, b: &mut [f64], m: usize) {
    let n = if N == 0 { n } else { N };
    let ld = if LD == 0 { ld } else { LD };
    if n == 0 || m == 0 {
        return;
    }
    let (l, b) = (&l[..(n - 1) * ld + n], &mut b[..(m - 1) * ld + n]);
    let recip = reciprocal_pivots(l, n, ld);
    for k in 0..n {
        let col = &l[k * ld..k * ld + n];
        let pivot = col[k];
        for rhs in b.chunks_mut(ld) {
            let rhs = &mut rhs[..n];
            let y = if n <= RECIPROCALS { rhs[k] * recip[k] } else { rhs[k] / pivot };
            rhs[k] = y;
            for (x, l) in rhs[k + 1..].iter_mut().zip(&col[k + 1..]) {
                *x -= l * y;
            }
        }
    }
}

/// `B ← L⁻ᵀB`, as [`forward_many_kernel`].
#[inline(always)]
fn back_many_kernel<const N: usize, const LD: usize>(l: &[f64], n: usize, ld: usize, b: &mut [f64], m: usize) {
    let n = if N == 0 { n } else { N };
    let ld = if LD == 0 { ld } else { LD };
    if n == 0 || m == 0 {
        return;
    }
    let (l, b) = (&l[..(n - 1) * ld + n], &mut b[..(m - 1) * ld + n]);
    let recip = reciprocal_pivots(l, n, ld);
    for i in (0..n).rev() {
        let col = &l[i * ld..i * ld + n];
        for rhs in b.chunks_mut(ld) {
            let rhs = &mut rhs[..n];
            let mut s = rhs[i];
            for (x, l) in rhs[i + 1..].iter().zip(&col[i + 1..]) {
                s -= l * x;
            }
            rhs[i] = if n <= RECIPROCALS { s * recip[i] } else { s / col[i] };
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;

    /// A symmetric positive-definite n×n matrix from a fixed pseudo-random sequence.
    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut state = seed;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let b = DMatrix::from_fn(n, n, |_, _| next());
        &b * b.transpose() + DMatrix::identity(n, n) * n as f64
    }

    /// `gram` is `BᵀB` for the specialised row counts and the general path.
    #[test]
    fn gram_is_b_transpose_b_for_every_size() {
        for n in 1..=22 {
            let b = spd(n.max(7), n as u64).view((0, 0), (n, 7)).into_owned();
            let mut g = [0.0; 49];
            gram(b.as_slice(), n, 7, &mut g);
            let want = b.transpose() * &b;
            let err = (DMatrix::from_column_slice(7, 7, &g) - &want).amax();
            assert!(err < 1e-13 * want.amax(), "n = {n}: BᵀB error {err:e}");
        }
    }

    /// Every size, the specialised ones (6, 7, 12–14, 18–21) and the general path alike:
    /// `L Lᵀ = A`, the upper triangle untouched, and every solve form agreeing with `A x = b`.
    #[test]
    fn factor_and_solves_reconstruct_for_every_size() {
        for n in 1..=24 {
            let a = spd(n, n as u64);
            let mut l = a.clone();
            cholesky_in_place(&mut l).expect("positive definite");
            let lower = l.lower_triangle();
            assert!((&lower * lower.transpose() - &a).amax() < 1e-12 * a.amax(), "n = {n}: L Lᵀ ≠ A");
            for r in 0..n {
                for c in r + 1..n {
                    assert_eq!(l[(r, c)], a[(r, c)], "n = {n}: upper triangle changed");
                }
            }
            let b = DMatrix::from_fn(n, 3, |r, c| (r as f64 + 1.0) * (c as f64 - 1.5));
            let mut x = b.clone();
            cholesky_solve_columns(&l, &mut x);
            assert!((&a * &x - &b).amax() < 1e-10, "n = {n}: cholesky_solve_columns");
            let mut x1 = DVector::from_column_slice(b.column(1).as_slice());
            cholesky_solve_in_place(&l, &mut x1);
            assert!((&a * &x1 - b.column(1)).amax() < 1e-10, "n = {n}: cholesky_solve_in_place");
            let mut x2 = b.column(2).into_owned();
            cholesky_solve_slice(l.as_slice(), n, x2.as_mut_slice());
            assert!((&a * &x2 - b.column(2)).amax() < 1e-10, "n = {n}: cholesky_solve_slice");
            let mut y = b.clone();
            cholesky_solve_many(l.as_slice(), n, y.as_mut_slice(), 3, true);
            assert!((&lower * &y - &b).amax() < 1e-10, "n = {n}: forward sweep");
            back_substitute_many(l.as_slice(), n, y.as_mut_slice(), 3);
            assert!((&y - &x).amax() < 1e-12 * x.amax().max(1.0), "n = {n}: back sweep");
        }
    }

    /// On a block-diagonal matrix (blocks of 6, 7, 6 and 3 rows — specialised and general
    /// sizes), factoring and solving block by block gives the dense factor and solutions bit for
    /// bit: the dense algorithm only adds products with zeros outside the blocks.
    #[test]
    fn block_diagonal_factor_and_solves_equal_the_dense_ones_exactly() {
        let sizes = [6usize, 7, 6, 3];
        let n: usize = sizes.iter().sum();
        let mut a = DMatrix::zeros(n, n);
        let mut off = 0;
        for (i, &s) in sizes.iter().enumerate() {
            a.view_mut((off, off), (s, s)).copy_from(&spd(s, 10 + i as u64));
            off += s;
        }
        let mut dense = a.clone();
        cholesky_in_place(&mut dense).expect("positive definite");
        let mut blocks = a.clone();
        let threshold = PIVOT_TOLERANCE * max_diagonal(a.as_slice(), n, n);
        let b = DMatrix::from_fn(n, 4, |r, c| ((r * 7 + c * 3) % 11) as f64 - 5.0);
        let (mut x_dense, mut x_blocks) = (b.clone(), b.clone());
        cholesky_solve_many(dense.as_slice(), n, x_dense.as_mut_slice(), 4, true);
        let mut y_dense = x_dense.clone();
        back_substitute_many(dense.as_slice(), n, y_dense.as_mut_slice(), 4);
        let mut off = 0;
        for &s in &sizes {
            let start = off * n + off;
            cholesky_block(&mut blocks.as_mut_slice()[start..], s, n, threshold).expect("positive definite");
            forward_substitute_many_block(&blocks.as_slice()[start..], s, n, &mut x_blocks.as_mut_slice()[off..], 4);
            off += s;
        }
        assert_eq!(blocks.lower_triangle(), dense.lower_triangle(), "factor");
        assert_eq!(x_blocks, x_dense, "forward sweep");
        let mut off = 0;
        for &s in &sizes {
            let start = off * n + off;
            back_substitute_many_block(&blocks.as_slice()[start..], s, n, &mut x_blocks.as_mut_slice()[off..], 4);
            off += s;
        }
        assert_eq!(x_blocks, y_dense, "back sweep");
        assert!((&a * &y_dense - &b).amax() < 1e-10, "A X = B");
    }

    #[test]
    fn singular_pivots_are_reported_with_their_index() {
        let mut a = spd(14, 3);
        for k in 0..14 {
            a[(5, k)] = 0.0;
            a[(k, 5)] = 0.0;
        }
        assert_eq!(cholesky_in_place(&mut a.clone()), Err(5));
        let mut s = a.as_slice().to_vec();
        assert_eq!(cholesky_slice(&mut s, 14, 0.0), Err(5));
    }
}
