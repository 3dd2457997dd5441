//! Kernels for the large blocks of Lemma 1 (N ≥ `DENSE_MIN`): products in faer, and bounds on
//! the extreme eigenvalues of a symmetric matrix instead of all N eigenvalues by implicit QR:
//! Lanczos estimates, each proved on the safe side by one Cholesky factorisation
//! ([`eigenvalue_bounds`]), with bisection on the tridiagonal form (Sturm counts) as the
//! fallback. nalgebra matrices are converted at the boundary (one copy each way).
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

/// MᵀM, sequential, as a symmetric syrk: the lower triangle by faer's triangular product (half
/// the flops of [`mul`]), then mirrored, so the result is exactly symmetric.
pub fn gram(m: MatRef<'_, f64>) -> Mat<f64> {
    use faer::linalg::matmul::triangular::{matmul, BlockStructure};
    let n = m.ncols();
    let mut out = Mat::zeros(n, n);
    matmul(
        out.as_mut(),
        BlockStructure::TriangularLower,
        Accum::Replace,
        m.transpose(),
        BlockStructure::Rectangular,
        m,
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
    for k in 0..n {
        for i in 0..k {
            out[(i, k)] = out[(k, i)];
        }
    }
    out
}

/// An LU factorisation with partial pivoting, PA = LU, on one thread. faer's `partial_piv_lu`
/// and its solves take faer's global parallelism (every core); nested in the parallel loop over
/// the blocks of Lemma 1 that splitting only costs (at N = 200: the factorisation 0.45 against
/// 0.25 ms, a whole `lyap` block 21.3 against 19.2 ms).
pub struct SeqLu {
    /// L (strictly below the diagonal, unit diagonal implied) and U (on and above it).
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
}

impl SeqLu {
    /// Factors a square `a`. A singular `a` still factors; its solves then hold non-finite
    /// entries, which the callers check.
    pub fn new(a: MatRef<'_, f64>) -> Self {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::lu::partial_pivoting::factor;
        let n = a.nrows();
        let mut lu = a.to_owned();
        let mut perm = vec![0usize; n];
        let mut perm_inv = vec![0usize; n];
        let mut buf = MemBuffer::new(factor::lu_in_place_scratch::<usize, f64>(
            n,
            n,
            Par::Seq,
            Default::default(),
        ));
        factor::lu_in_place(
            lu.as_mut(),
            &mut perm,
            &mut perm_inv,
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        );
        Self { lu, perm, perm_inv }
    }

    fn perm(&self) -> faer::perm::PermRef<'_, usize> {
        faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, self.perm.len())
    }

    fn scratch(&self, rhs: &faer::MatMut<'_, f64>) -> faer::dyn_stack::MemBuffer {
        faer::dyn_stack::MemBuffer::new(
            faer::linalg::lu::partial_pivoting::solve::solve_in_place_scratch::<usize, f64>(
                self.lu.nrows(),
                rhs.ncols(),
                Par::Seq,
            ),
        )
    }

    /// rhs ← A⁻¹ rhs.
    pub fn solve_in_place(&self, rhs: faer::MatMut<'_, f64>) {
        self.solve(rhs, false);
    }

    /// rhs ← A⁻ᵀ rhs.
    pub fn solve_transpose_in_place(&self, rhs: faer::MatMut<'_, f64>) {
        self.solve(rhs, true);
    }

    fn solve(&self, mut rhs: faer::MatMut<'_, f64>, transpose: bool) {
        use faer::linalg::lu::partial_pivoting::solve;
        let mut buf = self.scratch(&rhs);
        let kernel = if transpose {
            solve::solve_transpose_in_place_with_conj::<usize, f64>
        } else {
            solve::solve_in_place_with_conj::<usize, f64>
        };
        kernel(
            self.lu.as_ref(),
            self.lu.as_ref(),
            self.perm(),
            faer::Conj::No,
            rhs.as_mut(),
            Par::Seq,
            faer::dyn_stack::MemStack::new(&mut buf),
        );
    }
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

/// Which extreme eigenvalues a caller needs (Lanczos converges at each end at its own speed,
/// slowly where the spectrum clusters, as at the bottom of a Gram matrix).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Ends {
    Lower,
    Upper,
    Both,
}

impl Ends {
    fn lower(self) -> bool {
        self != Ends::Upper
    }
    fn upper(self) -> bool {
        self != Ends::Lower
    }
}

/// (λ_min, λ_max) of a symmetric matrix by bisection on its tridiagonal form (its lower triangle
/// is read), each to the last bits: the fallback of [`eigenvalue_bounds`]. The end not asked for
/// is NaN.
fn extremes_by_bisection(m: MatRef<'_, f64>, ends: Ends) -> Option<(f64, f64)> {
    let n = m.nrows();
    let (d, e) = tridiagonal(m);
    let lo = if ends.lower() {
        tridiagonal_eigenvalue(&d, &e, 0)?
    } else {
        f64::NAN
    };
    let hi = if ends.upper() {
        tridiagonal_eigenvalue(&d, &e, n - 1)?
    } else {
        f64::NAN
    };
    Some((lo, hi))
}

/// The largest number of Lanczos steps [`lanczos_extremes`] takes before it gives up (and
/// [`eigenvalue_bounds`] falls back to the tridiagonal reduction).
const LANCZOS_STEPS_MAX: usize = 120;

/// The extreme Ritz values (θ_min, θ_max) (the end not asked for NaN) of a symmetric operator
/// on ℝⁿ (`apply(q, w)` writes w = A q) from Lanczos with full reorthogonalisation (twice,
/// against the whole basis), run until the ends asked for changed by at most `settle(θ)` in the
/// last step, or the Krylov space became invariant; `None` when they did not settle within [`LANCZOS_STEPS_MAX`] steps. Only
/// an estimate: the bounds are proved by [`cholesky_factor`]. The start vector is fixed, so the
/// result is reproducible.
fn lanczos_extremes(
    n: usize,
    mut apply: impl FnMut(MatRef<'_, f64>, faer::MatMut<'_, f64>),
    ends: Ends,
    settle: impl Fn(f64) -> f64,
) -> Option<(f64, f64)> {
    let steps = n.min(LANCZOS_STEPS_MAX);
    let mut basis = Mat::<f64>::zeros(n, steps + 1);
    // a start vector in general position (a Weyl sequence), with a component along every
    // eigenvector unless the operator is special
    let start = |i: usize| ((i as f64 + 1.0) * 0.754_877_666_246_692_8).fract() - 0.5 + 1e-3;
    let norm0 = (0..n).map(|i| start(i).powi(2)).sum::<f64>().sqrt();
    for i in 0..n {
        basis[(i, 0)] = start(i) / norm0;
    }
    let (mut alpha, mut beta) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    let mut w = Mat::<f64>::zeros(n, 1);
    let mut coef = Mat::<f64>::zeros(steps + 1, 1);
    let mut last: Option<(f64, f64)> = None;
    for j in 0..steps {
        apply(basis.as_ref().subcols(j, 1), w.as_mut());
        let q = basis.as_ref().subcols(0, j + 1);
        alpha.push(faer::linalg::matmul::dot::inner_prod(
            basis.col(j).transpose(),
            faer::Conj::No,
            w.col(0),
            faer::Conj::No,
        ));
        // w ← w − Q (Qᵀ w), twice ("twice is enough", Parlett)
        for _ in 0..2 {
            let mut c = coef.as_mut().subrows_mut(0, j + 1);
            faer::linalg::matmul::matmul(
                c.as_mut(),
                Accum::Replace,
                q.transpose(),
                w.as_ref(),
                1.0,
                Par::Seq,
            );
            faer::linalg::matmul::matmul(w.as_mut(), Accum::Add, q, c.as_ref(), -1.0, Par::Seq);
        }
        let b = w.norm_l2();
        // only the ends asked for (the bisection on T_j is a tenth of the cost otherwise)
        let theta = (
            if ends.lower() {
                tridiagonal_eigenvalue(&alpha, &beta, 0)?
            } else {
                f64::NAN
            },
            if ends.upper() {
                tridiagonal_eigenvalue(&alpha, &beta, alpha.len() - 1)?
            } else {
                f64::NAN
            },
        );
        let settled = last.is_some_and(|prev| {
            (!ends.lower() || (theta.0 - prev.0).abs() <= settle(theta.0))
                && (!ends.upper() || (theta.1 - prev.1).abs() <= settle(theta.1))
        });
        // b NaN counts as invariant: the loop stops, and the proof refuses what it found
        let size = [theta.0, theta.1]
            .into_iter()
            .filter(|t| !t.is_nan())
            .fold(0.0f64, |m, t| m.max(t.abs()));
        let invariant = b.partial_cmp(&(f64::EPSILON * size)) != Some(std::cmp::Ordering::Greater);
        if settled || invariant {
            return Some(theta);
        }
        last = Some(theta);
        beta.push(b);
        for i in 0..n {
            basis[(i, j + 1)] = w[(i, 0)] / b;
        }
    }
    None
}

/// The Cholesky factor L (lower) of sign·(M − c I) (M's lower triangle), when the factorisation
/// runs to completion, which proves sign·(M − c I) ⪰ −δ I with δ = [`cholesky_backward_error`]
/// (Higham, *Accuracy and Stability of Numerical Algorithms*, Thm 10.3, with
/// ‖ |R̂ᵀ| |R̂| ‖₂ ≤ n ‖R̂ᵀR̂‖₂; faer divides through a computed reciprocal, one rounding more
/// per entry, γ_{n+2} for γ_{n+1}, inside δ: proofs/lemma1.md O4). Sequential: the blocks are
/// already solved in parallel.
fn cholesky_factor(m: MatRef<'_, f64>, c: f64, sign: f64) -> Option<Mat<f64>> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::llt::factor;
    let n = m.nrows();
    let mut a = Mat::from_fn(n, n, |i, k| {
        if k > i {
            0.0
        } else if i == k {
            sign * (m[(i, i)] - c)
        } else {
            sign * m[(i, k)]
        }
    });
    let mut buf = MemBuffer::new(factor::cholesky_in_place_scratch::<f64>(
        n,
        Par::Seq,
        Default::default(),
    ));
    factor::cholesky_in_place(
        a.as_mut(),
        Default::default(),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .ok()?;
    Some(a)
}

/// δ with ‖ΔA‖₂ ≤ δ for the backward error of a Cholesky factorisation of A = ±(M − c I) that
/// ran to completion, for ‖M‖₂ ≤ `scale` and |c| ≤ 2 `scale`: (n + 1) u · n ‖A + ΔA‖₂ with
/// ‖A‖₂ ≤ 3 scale, u = ε/2, plus the rounding of M_ii − c; bounded by 2 (n + 2)² ε scale.
pub(crate) fn cholesky_backward_error(n: usize, scale: f64) -> f64 {
    2.0 * ((n + 2) as f64).powi(2) * f64::EPSILON * scale
}

/// An estimate of λ_min(M) for the proof of [`eigenvalue_bounds`], settled to within
/// `settle(λ)` in its last step. For M ≻ 0 (its Cholesky
/// factor L exists) Lanczos on M⁻¹ = L⁻ᵀL⁻¹ (two triangular solves a step), whose top is
/// 1/λ_min(M) and well separated where M's bottom is clustered relative to ‖M‖ (as for the P_j
/// of Lemma 1, condition numbers up to 2.5·10⁴ at 200 players, where Lanczos on M took three
/// times as long); otherwise Lanczos on M.
fn lowest_ritz_value(m: MatRef<'_, f64>, settle: impl Fn(f64) -> f64) -> Option<f64> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let n = m.nrows();
    if let Some(l) = cholesky_factor(m, 0.0, 1.0) {
        // |Δ(1/ν)| = |Δν| / ν²
        let inverse = |q: MatRef<'_, f64>, mut w: faer::MatMut<'_, f64>| {
            w.copy_from(q);
            solve_lower_triangular_in_place(l.as_ref(), w.as_mut(), Par::Seq);
            solve_upper_triangular_in_place(l.transpose(), w.as_mut(), Par::Seq);
        };
        if let Some((_, nu)) =
            lanczos_extremes(n, inverse, Ends::Upper, |nu| settle(1.0 / nu) * nu * nu)
        {
            if nu > 0.0 && nu.is_finite() {
                return Some(1.0 / nu);
            }
        }
    }
    lanczos_extremes(n, product(m), Ends::Lower, settle).map(|t| t.0)
}

/// λ_min of a symmetric M (its lower triangle) for a report, not a proof: the Lanczos
/// estimate of [`lowest_ritz_value`] settled to a relative 10⁻⁹ (a Ritz value, so never below
/// λ_min by more than rounding), or `None` when it did not settle in [`LANCZOS_STEPS_MAX`] steps.
/// O(n²) a step where the eigenvalues cost 4n³/3 flops of tridiagonal reduction.
pub fn lowest_eigenvalue_estimate(m: MatRef<'_, f64>) -> Option<f64> {
    if m.nrows() == 0 {
        return None;
    }
    lowest_ritz_value(m, |lambda| 1e-9 * lambda.abs())
}

/// The largest eigenvalue of the pencil (Δ, A) for symmetric Δ and A ≻ 0 (lower triangles),
/// max_x xᵀΔx / xᵀAx, as an estimate (not a proof): Lanczos on L⁻¹ Δ L⁻ᵀ with A = L Lᵀ,
/// two triangular solves and one product a step, without forming the n × n matrix (two
/// triangular solves with n right-hand sides and all its eigenvalues, 5n³ flops). The top Ritz
/// value, settled to a relative 10⁻⁹ (never above the eigenvalue by more than rounding);
/// `None` when A has no Cholesky factor or Lanczos did not settle.
pub fn pencil_top_eigenvalue(a: MatRef<'_, f64>, delta: MatRef<'_, f64>) -> Option<f64> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let n = a.nrows();
    if n == 0 {
        return None;
    }
    let l = cholesky_factor(a, 0.0, 1.0)?;
    let mut t = Mat::<f64>::zeros(n, 1);
    let apply = |q: MatRef<'_, f64>, mut w: faer::MatMut<'_, f64>| {
        t.copy_from(q);
        solve_upper_triangular_in_place(l.transpose(), t.as_mut(), Par::Seq);
        faer::linalg::matmul::matmul(w.as_mut(), Accum::Replace, delta, t.as_ref(), 1.0, Par::Seq);
        solve_lower_triangular_in_place(l.as_ref(), w.as_mut(), Par::Seq);
    };
    lanczos_extremes(n, apply, Ends::Upper, |theta| 1e-9 * theta.abs()).map(|e| e.1)
}

/// w = M q.
fn product(m: MatRef<'_, f64>) -> impl FnMut(MatRef<'_, f64>, faer::MatMut<'_, f64>) + '_ {
    move |q, w| faer::linalg::matmul::matmul(w, Accum::Replace, m, q, 1.0, Par::Seq)
}

/// Bounds (lo, hi) with lo ≤ λ_min(M) and λ_max(M) ≤ hi for a symmetric M (its lower
/// triangle), for the ends asked for (the other is NaN), each within 2δ = 4 (n + 2)² ε ‖M‖_F
/// of the eigenvalue (3.6e-11 ‖M‖_F at n = 200). An estimate θ of each end (Lanczos, O(n²) a
/// step: [`lanczos_extremes`], [`lowest_ritz_value`]) is moved out by δ to c = θ ∓ δ, and
/// Cholesky's factorisation of ±(M − c I) running to completion proves ±(M − c I) ⪰ −δ I, so
/// θ_min − 2δ and θ_max + 2δ are bounds. That is n³/3 flops per end (n³/3 more for the lower
/// end's inverse) at the speed of a blocked factorisation, where the tridiagonal reduction
/// takes 4n³/3 at half of it. When an estimate does not settle or a factorisation fails, the
/// ends come from bisection on the tridiagonal form ([`extremes_by_bisection`], to the last
/// bits).
pub fn eigenvalue_bounds(m: MatRef<'_, f64>, ends: Ends) -> Option<(f64, f64)> {
    if m.nrows() == 0 {
        return None;
    }
    proved_bounds(m, ends).or_else(|| extremes_by_bisection(m, ends))
}

/// The Lanczos and Cholesky bounds of [`eigenvalue_bounds`], `None` when an estimate does not
/// settle or a factorisation fails.
fn proved_bounds(m: MatRef<'_, f64>, ends: Ends) -> Option<(f64, f64)> {
    // ‖M‖_F ≥ ‖M‖₂; an estimate with |θ| ≤ ‖M‖_F gives |c| = |θ ∓ δ| ≤ 2 ‖M‖_F, as δ needs
    let frobenius = m.norm_l2();
    let d = cholesky_backward_error(m.nrows(), frobenius);
    if !(d > 0.0 && d.is_finite()) {
        return None;
    }
    let within = |theta: f64| (theta.abs() <= frobenius).then_some(theta);
    let lo = if ends.lower() {
        let theta = within(lowest_ritz_value(m, |_| 0.1 * d)?)?;
        cholesky_factor(m, theta - d, 1.0)?;
        theta - 2.0 * d
    } else {
        f64::NAN
    };
    let hi = if ends.upper() {
        let theta = lanczos_extremes(m.nrows(), product(m), Ends::Upper, |_| 0.1 * d)?.1;
        let theta = within(theta)?;
        cholesky_factor(m, theta + d, -1.0)?;
        theta + 2.0 * d
    } else {
        f64::NAN
    };
    Some((lo, hi))
}

/// Bounds on (λ_min, λ_max) of a symmetric matrix: [`eigenvalue_bounds`] at both ends.
pub fn extremes(m: MatRef<'_, f64>) -> Option<(f64, f64)> {
    eigenvalue_bounds(m, Ends::Both)
}

/// The largest singular value, as √λ_max(MᵀM) with λ_max the upper bound of
/// [`eigenvalue_bounds`] (so an upper bound of ‖M‖₂ within a relative 2 (n + 2)² ε ‖MᵀM‖_F /
/// ‖M‖₂²).
pub fn spectral_norm(m: MatRef<'_, f64>) -> Option<f64> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Some(0.0);
    }
    let top = eigenvalue_bounds(gram(m).as_ref(), Ends::Upper)?.1;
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
    let g = gram(v.as_ref());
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
    let lu = SeqLu::new(v.as_ref());
    let mut z = y;
    lu.solve_transpose_in_place(z.as_mut());
    let mut xt = z.transpose().to_owned();
    lu.solve_transpose_in_place(xt.as_mut());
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

    /// Symmetric test matrices of size n: indefinite (GGᵀ − I/2), a Gram matrix with a cluster
    /// at 0, an SPD matrix with a spread bottom (eigenvalues 10⁻³(1 + k/n) for k < n/2, then up
    /// to 10³: the shape of Lemma 1's P_j) in a rotated basis, and the same with the n/2 bottom
    /// eigenvalues clustered within 5 %, where Lanczos on M⁻¹ settles before it converges (at
    /// n = 200 its estimate is 5.5 times 2δ above λ_min: the factorisation must refuse it).
    fn test_matrices(n: usize) -> Vec<(&'static str, nalgebra::DMatrix<f64>)> {
        let g = DMatrix::from_fn(n, n, |i, j| ((i * 31 + j * 17) as f64 * 0.61).sin());
        let indefinite = &g * g.transpose() - DMatrix::identity(n, n) * 0.5;
        let thin = DMatrix::from_fn(n, n.div_ceil(3), |i, j| {
            ((i * 7 + j * 13) as f64 * 0.37).cos()
        });
        let gram = &thin * thin.transpose();
        let q = nalgebra::linalg::QR::new(g.clone()).q();
        let spd = |cluster: f64| {
            let spread = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |k, _| {
                if k < n / 2 {
                    1e-3 * (1.0 + k as f64 / cluster)
                } else {
                    1e3 * (k as f64 / n as f64).powi(4)
                }
            }));
            let m = &q * spread * q.transpose();
            (&m + m.transpose()) * 0.5
        };
        vec![
            ("indefinite", indefinite),
            ("gram", gram),
            ("spread", spd(n as f64)),
            ("clustered", spd(10.0 * n as f64)),
        ]
    }

    /// [`pencil_top_eigenvalue`] against the dense route (λ_max of L⁻¹ΔL⁻ᵀ from all its
    /// eigenvalues), for A the spread SPD matrix of [`test_matrices`] and Δ each of them:
    /// an indefinite Δ, a semidefinite one, and a negative definite one (λ_max < 0).
    #[test]
    fn the_pencil_estimate_agrees_with_the_dense_eigenvalues() {
        let n = 150;
        let mats = test_matrices(n);
        let a = &mats[2].1;
        let chol = a.clone().cholesky().unwrap();
        for (name, delta) in mats
            .iter()
            .map(|(k, m)| (*k, m.clone()))
            .chain([("negative", -a.clone())])
        {
            let half = chol.l().solve_lower_triangular(&delta).unwrap();
            let m = chol.l().solve_lower_triangular(&half.transpose()).unwrap();
            let exact = ((&m + m.transpose()) * 0.5).symmetric_eigenvalues().max();
            let estimate = pencil_top_eigenvalue(to_faer(a).as_ref(), to_faer(&delta).as_ref())
                .unwrap_or_else(|| panic!("{name}: did not settle"));
            assert!(
                (estimate - exact).abs() <= 1e-7 * exact.abs(),
                "{name}: {estimate} against {exact}"
            );
        }
    }

    /// [`eigenvalue_bounds`] encloses the extreme eigenvalues (nalgebra's, accurate to
    /// n ε ‖M‖₂) within its stated 2δ, by the proved path (not the bisection fallback) on every
    /// matrix of [`test_matrices`] from 5 rows on; and a factorisation of M − c I with c past
    /// λ_min by a hair fails, so a completed one is evidence.
    #[test]
    fn the_lanczos_bounds_enclose_the_extreme_eigenvalues() {
        for n in [1usize, 2, 5, 40, 200] {
            for (name, m) in test_matrices(n) {
                let ev = m.clone().symmetric_eigenvalues();
                let lo = ev.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = ev.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let scale = lo.abs().max(hi.abs());
                // nalgebra's rounding, and bisection's pivot guard on the zero matrix
                let reference = 4.0 * n as f64 * f64::EPSILON * scale + 4.0 * f64::MIN_POSITIVE;
                let mf = to_faer(&m);
                let two_delta = 2.0 * cholesky_backward_error(n, m.norm());
                let (blo, bhi) = extremes(mf.as_ref()).unwrap();
                assert!(
                    blo <= lo + reference,
                    "{name} n = {n}: {blo} above λ_min {lo}"
                );
                assert!(
                    lo - blo <= two_delta + reference,
                    "{name} n = {n}: {blo} vs {lo}"
                );
                assert!(
                    bhi >= hi - reference,
                    "{name} n = {n}: {bhi} below λ_max {hi}"
                );
                assert!(
                    bhi - hi <= two_delta + reference,
                    "{name} n = {n}: {bhi} vs {hi}"
                );
                if n >= 5 && name != "clustered" {
                    let (plo, phi) = proved_bounds(mf.as_ref(), Ends::Both)
                        .unwrap_or_else(|| panic!("{name} n = {n}: fell back to bisection"));
                    assert_eq!((plo, phi), (blo, bhi));
                    // one end at a time gives the same bound
                    assert_eq!(eigenvalue_bounds(mf.as_ref(), Ends::Lower).unwrap().0, blo);
                    assert_eq!(eigenvalue_bounds(mf.as_ref(), Ends::Upper).unwrap().1, bhi);
                    let hair = 1e-6 * (hi - lo);
                    assert!(cholesky_factor(mf.as_ref(), lo + hair, 1.0).is_none());
                    assert!(cholesky_factor(mf.as_ref(), hi - hair, -1.0).is_none());
                }
            }
        }
    }

    /// The fallback: bisection on the tridiagonal form gives both extremes to the last bits.
    #[test]
    fn bisection_extremes_match_the_symmetric_eigensolver() {
        for n in [1usize, 2, 5, 40, 400] {
            let (_, s) = test_matrices(n).swap_remove(0);
            let ev = s.clone().symmetric_eigenvalues();
            let lo = ev.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = ev.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let (blo, bhi) = extremes_by_bisection(to_faer(&s).as_ref(), Ends::Both).unwrap();
            let scale = lo.abs().max(hi.abs());
            assert!((blo - lo).abs() <= 1e-13 * scale, "n = {n}: {blo} vs {lo}");
            assert!((bhi - hi).abs() <= 1e-13 * scale, "n = {n}: {bhi} vs {hi}");
        }
    }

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

    /// [`SeqLu`] solves A x = b and Aᵀ x = b to a residual at rounding level, also where
    /// partial pivoting must permute rows (a zero leading entry), and [`gram`] is exactly
    /// symmetric and equal to the full product MᵀM to rounding.
    #[test]
    fn the_sequential_lu_and_the_gram_product_agree_with_the_dense_ones() {
        for n in [1usize, 7, 64, 129] {
            let a = Mat::<f64>::from_fn(n, n, |i, j| {
                if i == 0 && j == 0 && n > 1 {
                    0.0
                } else {
                    ((i * 13 + j * 7) as f64 * 0.37).sin() + if i == j { 2.0 } else { 0.0 }
                }
            });
            let b = Mat::<f64>::from_fn(n, 3, |i, j| (i + 2 * j) as f64 - 1.5);
            let lu = SeqLu::new(a.as_ref());
            let mut x = b.clone();
            lu.solve_in_place(x.as_mut());
            let mut xt = b.clone();
            lu.solve_transpose_in_place(xt.as_mut());
            let scale = a.norm_l2() * x.norm_l2().max(xt.norm_l2()) + b.norm_l2();
            assert!(
                (mul(a.as_ref(), x.as_ref()) - &b).norm_l2() <= 1e-13 * scale,
                "n = {n}"
            );
            assert!(
                (mul(a.transpose(), xt.as_ref()) - &b).norm_l2() <= 1e-13 * scale,
                "n = {n}"
            );
            let g = gram(a.as_ref());
            let full = mul(a.transpose(), a.as_ref());
            for i in 0..n {
                for k in 0..n {
                    assert_eq!(g[(i, k)], g[(k, i)]);
                }
            }
            assert!((&g - &full).norm_l2() <= 1e-14 * full.norm_l2(), "n = {n}");
        }
    }
}
