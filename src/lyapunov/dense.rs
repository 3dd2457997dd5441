//! Kernels for the large blocks of Lemma 1 (N ≥ `DENSE_MIN`): products in faer, and the two
//! extreme eigenvalues of a symmetric matrix by bisection on its tridiagonal form (Sturm counts)
//! instead of all N eigenvalues by implicit QR. nalgebra matrices are converted at the boundary
//! (one copy each way).
//!
//! The Schur form stays nalgebra's: faer (0.24) keeps its real Schur form private (only
//! eigenvalues and eigenvectors are public). From `EIGENVECTORS_MIN` players on the Lyapunov
//! equation is solved through faer's eigenvectors instead ([`lyapunov_by_eigenvectors`]),
//! with Bartels–Stewart as the fallback when the residual shows an ill-conditioned V. Tried and
//! rejected: a Newton iteration for the matrix sign function (LU inversions and products only),
//! which on a random N = 200 problem (min Re λ(H_j) ≈ 9e-4, ‖P_j‖ ≈ 1e3) was slower than
//! Bartels–Stewart with a residual 40 times larger (2.5e-14 against 6.4e-16; λ_min(Q) off by
//! 9e-10 instead of 6e-11); tuning faer's shift count and deflation window (at most 5 % at
//! N = 200, on one machine).

use faer::{Accum, Mat, MatRef, Par};
use nalgebra::DMatrix;

pub fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

pub fn to_nalgebra(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// lhs · rhs, sequential (the blocks are already solved in parallel).
pub fn mul(lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>) -> Mat<f64> {
    let mut out = Mat::zeros(lhs.nrows(), rhs.ncols());
    faer::linalg::matmul::matmul(out.as_mut(), Accum::Replace, lhs, rhs, 1.0, Par::Seq);
    out
}

/// The tridiagonal form (diagonal, subdiagonal) of a symmetric matrix (its lower triangle), by
/// faer's blocked Householder reduction (faer 0.24, release, one thread, `parts` scratch bench:
/// N = 64 0.10 ms against nalgebra's 0.13 ms, N = 128 0.43 / 0.80 ms, N = 200 0.60 / 1.41 ms,
/// N = 500 13 / 43 ms; with faer 0.21 nalgebra's was the faster one below 384 players).
/// nalgebra's `symmetric_eigenvalues` took 5.2 ms at N = 200, most of it the implicit QR that
/// bisection replaces here.
fn tridiagonal(m: MatRef<'_, f64>) -> (Vec<f64>, Vec<f64>) {
    let n = m.nrows();
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::tridiag;
    let mut a = m.to_owned();
    let block = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n, n);
    let mut householder = Mat::<f64>::zeros(block, n - 1);
    let mut buf = MemBuffer::new(tridiag::tridiag_in_place_scratch::<f64>(
        n,
        Par::Seq,
        Default::default(),
    ));
    tridiag::tridiag_in_place(
        a.as_mut(),
        householder.as_mut(),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    );
    let d = (0..n).map(|i| a[(i, i)]).collect();
    let e = (0..n - 1).map(|i| a[(i + 1, i)]).collect();
    (d, e)
}

/// The number of eigenvalues below x of the symmetric tridiagonal (d, e) (Sturm count of the
/// LDLᵀ factorisation of T − x I, with the usual guard against a zero pivot).
fn count_below(d: &[f64], e: &[f64], x: f64, pivmin: f64) -> usize {
    let mut count = 0;
    let mut q = 1.0;
    for i in 0..d.len() {
        let off = if i == 0 { 0.0 } else { e[i - 1] * e[i - 1] / q };
        q = d[i] - x - off;
        if q.abs() < pivmin {
            q = -pivmin;
        }
        if q < 0.0 {
            count += 1;
        }
    }
    count
}

/// The k-th smallest eigenvalue (0-based) of the symmetric tridiagonal (d, e) by bisection on
/// the Sturm count, to the last bits (LAPACK's dstebz, one eigenvalue).
fn tridiagonal_eigenvalue(d: &[f64], e: &[f64], k: usize) -> Option<f64> {
    let n = d.len();
    // Gershgorin interval
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let r = if i > 0 { e[i - 1].abs() } else { 0.0 } + if i + 1 < n { e[i].abs() } else { 0.0 };
        lo = lo.min(d[i] - r);
        hi = hi.max(d[i] + r);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let norm = lo.abs().max(hi.abs());
    let pivmin =
        f64::MIN_POSITIVE.max(f64::MIN_POSITIVE * e.iter().fold(1.0_f64, |m, v| m.max(v * v)));
    let widen = 2.0 * f64::EPSILON * norm * n as f64 + 2.0 * pivmin;
    lo -= widen;
    hi += widen;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hi - lo <= 2.0 * f64::EPSILON * lo.abs().max(hi.abs()) + pivmin || mid <= lo || mid >= hi
        {
            break;
        }
        if count_below(d, e, mid, pivmin) > k {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// (λ_min, λ_max) of a symmetric matrix (its lower triangle).
pub fn extremes(m: MatRef<'_, f64>) -> Option<(f64, f64)> {
    let n = m.nrows();
    if n == 0 {
        return None;
    }
    let (d, e) = tridiagonal(m);
    Some((
        tridiagonal_eigenvalue(&d, &e, 0)?,
        tridiagonal_eigenvalue(&d, &e, n - 1)?,
    ))
}

/// The largest singular value, as √λ_max(MᵀM) (as [`crate::network::spectral_norm`] does).
pub fn spectral_norm(m: MatRef<'_, f64>) -> Option<f64> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Some(0.0);
    }
    let gram = mul(m.transpose(), m);
    let (d, e) = tridiagonal(gram.as_ref());
    let top = tridiagonal_eigenvalue(&d, &e, d.len() - 1)?;
    Some(top.max(0.0).sqrt())
}

/// Aᵀ X + X A = I for a diagonalisable A by its real eigendecomposition A V = V D (faer's
/// multishift QR with aggressive early deflation, then the eigenvectors; D real block diagonal
/// with 1×1 blocks λ and 2×2 blocks [[a, b], [−b, a]] for a ± ib, V's two columns the real and
/// imaginary parts): with X = V⁻ᵀ Y V⁻¹, Dᵀ Y + Y D = Vᵀ V decouples into 1×1 to 2×2 Sylvester
/// equations, one per pair of blocks. Returns X (symmetrised) and the real parts of the
/// eigenvalues. The accuracy depends on the conditioning of V, so the caller checks the residual
/// and falls back to Bartels–Stewart ([`super::solve_lyapunov`]); `None` when faer fails or a
/// small equation is singular.
pub fn lyapunov_by_eigenvectors(a: MatRef<'_, f64>) -> Option<(Mat<f64>, Vec<f64>)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors};
    use faer::linalg::solvers::SolveCore;
    let n = a.nrows();
    let mut v = Mat::<f64>::zeros(n, n);
    let mut re = faer::diag::Diag::<f64>::zeros(n);
    let mut im = faer::diag::Diag::<f64>::zeros(n);
    let scratch = evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        Par::Seq,
        Default::default(),
    );
    let mut buf = MemBuffer::new(scratch);
    evd::evd_real(
        a,
        re.as_mut(),
        im.as_mut(),
        None,
        Some(v.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .ok()?;
    // (start, size) of D's blocks
    let mut blocks = Vec::new();
    let mut k = 0;
    while k < n {
        let size = if im[k] == 0.0 { 1 } else { 2 };
        if k + size > n {
            return None;
        }
        blocks.push((k, size));
        k += size;
    }
    let d_block = |s: usize, size: usize| -> [[f64; 2]; 2] {
        if size == 1 {
            [[re[s], 0.0], [0.0, 0.0]]
        } else {
            [[re[s], im[s]], [-im[s], re[s]]]
        }
    };
    let g = mul(v.transpose(), v.as_ref());
    let mut y = Mat::<f64>::zeros(n, n);
    for &(ks, ka) in &blocks {
        let dk = d_block(ks, ka);
        for &(ls, lb) in &blocks {
            if ka == 1 && lb == 1 {
                // two real eigenvalues: (λ_k + λ_l) y_kl = g_kl
                let value = g[(ks, ls)] / (re[ks] + re[ls]);
                if !value.is_finite() {
                    return None;
                }
                y[(ks, ls)] = value;
                continue;
            }
            if ka == 2 && lb == 2 {
                let gkl = [
                    [g[(ks, ls)], g[(ks, ls + 1)]],
                    [g[(ks + 1, ls)], g[(ks + 1, ls + 1)]],
                ];
                let x = sylvester_rotation_pair((re[ks], im[ks]), (re[ls], im[ls]), gkl)?;
                for i in 0..2 {
                    for j in 0..2 {
                        y[(ks + i, ls + j)] = x[i][j];
                    }
                }
                continue;
            }
            let dl = d_block(ls, lb);
            // D_kᵀ Y_kl + Y_kl D_l = G_kl, as a Kronecker system of size ka·lb ≤ 4
            let m = ka * lb;
            let mut sys = [[0.0f64; 5]; 4];
            for i in 0..ka {
                for j in 0..lb {
                    let row = i * lb + j;
                    sys[row][4] = g[(ks + i, ls + j)];
                    for p in 0..ka {
                        sys[row][p * lb + j] += dk[p][i];
                    }
                    for q in 0..lb {
                        sys[row][i * lb + q] += dl[q][j];
                    }
                }
            }
            let x = solve_small(&mut sys, m)?;
            for i in 0..ka {
                for j in 0..lb {
                    y[(ks + i, ls + j)] = x[i * lb + j];
                }
            }
        }
    }
    // X = V⁻ᵀ Y V⁻¹: Z = V⁻ᵀ Y, then Xᵀ = V⁻ᵀ Zᵀ
    let lu = v.partial_piv_lu();
    let mut z = y;
    lu.solve_transpose_in_place_with_conj(faer::Conj::No, z.as_mut());
    let mut xt = z.transpose().to_owned();
    lu.solve_transpose_in_place_with_conj(faer::Conj::No, xt.as_mut());
    let x = Mat::from_fn(n, n, |i, k| 0.5 * (xt[(i, k)] + xt[(k, i)]));
    if !(0..n).all(|k| x.col(k).iter().all(|v| v.is_finite())) {
        return None;
    }
    Some((x, (0..n).map(|i| re[i]).collect()))
}

/// D_kᵀ Y + Y D_l = G for two 2×2 blocks D = aI + bJ of complex pairs a ± ib (J = [[0, 1],
/// [−1, 0]], D_k = (a, b), D_l = (c, d)), in closed form. With s = a + c the equation is
/// (sI + T)Y = G for T(Y) = −bJY + dYJ. The involution M(Y) = JYJ is symmetric in the
/// Frobenius inner product and commutes with T; on its eigenspaces T = −(b + d)J· (M = +1) and
/// T = (d − b)J· (M = −1), where (J·)² = −I, so with G± = (G ± JGJ)/2 and ω± = b ± d
/// Y = Σ± (s G± + ω± J G±) / (s² + ω±²). Each part divides by |s + iω±|² after a product of
/// size |s + iω±|, so the error is of the size of the solution's own conditioning, also when
/// k = l (ω₋ = 0, the pair that meets the slowest mode). `None` when the equation is singular
/// (s = 0 and b = ±d) or the result is not finite.
fn sylvester_rotation_pair(
    (a, b): (f64, f64),
    (c, d): (f64, f64),
    g: [[f64; 2]; 2],
) -> Option<[[f64; 2]; 2]> {
    let s = a + c;
    // G₊ = [[p, q], [q, −p]], J G₊ = [[q, −p], [−p, −q]]
    let (p, q) = (0.5 * (g[0][0] - g[1][1]), 0.5 * (g[0][1] + g[1][0]));
    // G₋ = [[r, t], [−t, r]], J G₋ = [[−t, r], [−r, −t]]
    let (r, t) = (0.5 * (g[0][0] + g[1][1]), 0.5 * (g[0][1] - g[1][0]));
    let (wp, wm) = (b + d, b - d);
    let (dp, dm) = (s * s + wp * wp, s * s + wm * wm);
    let y = [
        [
            (s * p + wp * q) / dp + (s * r - wm * t) / dm,
            (s * q - wp * p) / dp + (s * t + wm * r) / dm,
        ],
        [
            (s * q - wp * p) / dp + (-s * t - wm * r) / dm,
            (-s * p - wp * q) / dp + (s * r - wm * t) / dm,
        ],
    ];
    y.iter().flatten().all(|v| v.is_finite()).then_some(y)
}

/// Gaussian elimination with partial pivoting on an m×m system (m ≤ 4), right side in column 4.
fn solve_small(sys: &mut [[f64; 5]; 4], m: usize) -> Option<[f64; 4]> {
    for c in 0..m {
        let piv = (c..m).max_by(|&a, &b| sys[a][c].abs().total_cmp(&sys[b][c].abs()))?;
        sys.swap(c, piv);
        if sys[c][c] == 0.0 {
            return None;
        }
        for r in c + 1..m {
            let f = sys[r][c] / sys[c][c];
            for cc in c..5 {
                sys[r][cc] -= f * sys[c][cc];
            }
        }
    }
    let mut x = [0.0f64; 4];
    for c in (0..m).rev() {
        let mut s = sys[c][4];
        for cc in c + 1..m {
            s -= sys[c][cc] * x[cc];
        }
        x[c] = s / sys[c][c];
        if !x[c].is_finite() {
            return None;
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form of [`sylvester_rotation_pair`] solves D_kᵀ Y + Y D_l = G (residual
    /// checked directly) on pairs with b = ±d and s small, where the denominator is smallest.
    #[test]
    fn the_rotation_pair_closed_form_solves_the_small_sylvester_equation() {
        let block = |a: f64, b: f64| [[a, b], [-b, a]];
        let cases = [
            ((0.3, 1.7), (2.1, -0.4)),
            ((1e-3, 2.0), (2e-3, 2.0)),
            ((1e-3, 2.0), (2e-3, -2.0)),
            ((5.0, 1e-6), (0.5, 7.0)),
            ((1e-8, 1.0), (1e-8, 1.0)),
        ];
        for (k, &((a, b), (c, d))) in cases.iter().enumerate() {
            let g = [[1.0 + k as f64, -0.5], [0.25, 2.0 - k as f64]];
            let y = sylvester_rotation_pair((a, b), (c, d), g).unwrap();
            let (dk, dl) = (block(a, b), block(c, d));
            let scale = y.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..2 {
                for j in 0..2 {
                    // (D_kᵀ Y)_ij + (Y D_l)_ij
                    let lhs: f64 = (0..2)
                        .map(|p| dk[p][i] * y[p][j] + y[i][p] * dl[p][j])
                        .sum();
                    assert!(
                        (lhs - g[i][j]).abs()
                            <= 1e-14 * (1.0 + scale * (a.abs() + b.abs() + c.abs() + d.abs())),
                        "case {k} ({i}, {j}): {lhs} against {}",
                        g[i][j]
                    );
                }
            }
        }
        // singular: s = 0 with b = d
        assert!(
            sylvester_rotation_pair((1.0, 2.0), (-1.0, 2.0), [[1.0, 0.0], [0.0, 1.0]]).is_none()
        );
    }
}
