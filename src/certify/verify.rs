//! A-posteriori verification of a floating-point certificate (proofs/certify.md, §4).
//!
//! 1. Each LMI block is formed from the binary64 values of the decision variables and the data
//!    by [`EvalSink`], which also accumulates Σ|terms| per entry. With T terms of at most F
//!    factors in an entry, the computed entry differs from the exact one by at most
//!    γ_{T+(1+k)F} Σ|terms| (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed.,
//!    Lemma 3.1 and eq. (3.5)), where every data value may carry a relative error of k unit
//!    roundoffs (k = [`super::lmi::LqSystem::data_units`], at least 2). Hence
//!    ‖G_exact − G_computed‖₂ ≤ ‖E‖_F ≤ ρ with E_pq that bound and ρ from
//!    [`frobenius_upper_bound`].
//! 2. [`is_positive_definite`] decides A ≻ ρ I by a floating-point Cholesky factorisation of
//!    fl(A − cI): if it runs to completion, R̂ᵀR̂ = Ã + ΔÃ with |ΔÃ| ≤ γ_{n+1}|R̂ᵀ||R̂|
//!    (Higham, Theorem 10.3; Demmel 1989), so ‖ΔÃ‖₂ ≤ γ_{n+1}/(1 − γ_{n+1}) tr Ã, and with
//!    c > ρ + that + u·max|ã_ii| (plus an absolute underflow term, after Rump, *Verification of
//!    positive definiteness*, BIT 46 (2006), Corollary 2.4) A ⪰ (c − ‖ΔÃ‖ − u max|ã_ii|) I ≻ ρ I.

use super::lmi::Sink;
use nalgebra::DMatrix;

/// Unit roundoff of binary64.
pub const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;

/// γ_k = k u / (1 − k u) (Higham eq. (3.8)); +∞ when k u ≥ 1.
pub fn gamma_k(k: usize) -> f64 {
    let ku = k as f64 * UNIT_ROUNDOFF;
    if ku >= 0.5 {
        f64::INFINITY
    } else {
        // the division and product round; (1 + 4u) covers them
        ku / (1.0 - ku) * (1.0 + 4.0 * UNIT_ROUNDOFF)
    }
}

/// The factor f with √S ≤ fl(fl(√Ŝ)·f) for every sum S = Σ_k t_k of `terms` nonnegative
/// numbers whose computed squares or products t̂_k = t_k(1 + δ_k), |δ_k| ≤ u, were summed in
/// floating point, in any order, to Ŝ (proofs/certify.md §4, item 2). Derivation: any summation
/// order gives Ŝ = Σ t̂_k(1 + θ_k) with |θ_k| ≤ γ_{n−1} (Higham (4.4)), so
/// S ≤ Ŝ/((1 − u)(1 − γ_{n−1})); fl(√Ŝ) ≥ √Ŝ(1 − u); hence √S ≤ fl(√Ŝ)/(1 − γ_{n+1})
/// (as (1 − u)^{3/2}(1 − γ_{n−1})^{1/2} ≥ (1 − u)²(1 − γ_{n−1}) ≥ 1 − γ_{n+1}). With
/// f = 1 + 2γ_{n+2}, fl(r·f) ≥ r(1 + 2γ_{n+2})(1 − u)² ≥ r/(1 − γ_{n+1}) whenever
/// (n + 2)u ≤ 10⁻² (the first-order terms leave (n + 1)u, the second-order ones are below
/// 2((n + 2)u)²). +∞ beyond that (n > 9·10¹³): nothing is then proved.
pub fn sqrt_sum_factor(terms: usize) -> f64 {
    let g = gamma_k(terms.saturating_add(2));
    if !(g <= 1e-2) {
        return f64::INFINITY;
    }
    1.0 + 2.0 * g
}

/// A rigorous upper bound of √(Σ_k t_k²) for the binary64 numbers `values` (t_k = the values):
/// the Frobenius norm of a matrix from its entries. See [`sqrt_sum_factor`].
pub fn frobenius_upper_bound(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut sum = 0.0;
    let mut terms = 0usize;
    for v in values {
        sum += v * v;
        terms += 1;
    }
    sum.sqrt() * sqrt_sum_factor(terms)
}

/// Evaluates an LMI block from variable values with per-entry rounding bookkeeping.
pub struct EvalSink<'a> {
    values: &'a [f64],
    dim: usize,
    /// Unit roundoffs of relative error allowed in every data value (≥ 2).
    data_units: usize,
    /// upper triangle, row-major p * dim + q with p ≤ q
    value: Vec<f64>,
    abs: Vec<f64>,
    terms: Vec<u32>,
    max_factors: usize,
    /// Every term so far was a decision variable times the single factor 1.
    only_values: bool,
}

impl<'a> EvalSink<'a> {
    /// `values`: the SDP vector; `dim`: the block's size; `data_units`: the relative error, in
    /// unit roundoffs, that every data factor may carry (2 covers decimal input and one derived
    /// operation; more when a weighted in-degree is not summed exactly, see
    /// [`super::lmi::LqSystem::data_units`]).
    pub fn new(values: &'a [f64], dim: usize, data_units: usize) -> Self {
        Self {
            values,
            dim,
            data_units: data_units.max(2),
            value: vec![0.0; dim * dim],
            abs: vec![0.0; dim * dim],
            terms: vec![0; dim * dim],
            max_factors: 0,
            only_values: true,
        }
    }

    /// The computed symmetric matrix and ρ, a rigorous bound of ‖G_exact − G_computed‖₂: 0 when
    /// every entry is at most one decision variable times 1 (a Lyapunov matrix whose entries are
    /// the certificate itself: nothing was rounded).
    pub fn finish(self) -> (DMatrix<f64>, f64) {
        let d = self.dim;
        let mut m = DMatrix::zeros(d, d);
        let mut frob2 = 0.0;
        let mut summands = 0usize;
        // each product of F factors: F − 1 multiplications and F data values of k units each
        let per_factor = 1 + self.data_units;
        for p in 0..d {
            for q in p..d {
                let k = p * d + q;
                m[(p, q)] = self.value[k];
                m[(q, p)] = self.value[k];
                if self.terms[k] > 0 {
                    // error bound of the entry; Σ|terms| was itself formed and summed in
                    // floating point from rounded products: (1 + γ)² covers both
                    let g = gamma_k(self.terms[k] as usize + per_factor * self.max_factors + 2);
                    let e = g * (1.0 + g) * (1.0 + g) * self.abs[k];
                    frob2 += if p == q { e * e } else { 2.0 * e * e };
                    summands += 1;
                }
            }
        }
        if self.only_values && self.terms.iter().all(|&t| t <= 1) {
            return (m, 0.0);
        }
        // the Frobenius norm is summed in floating point too: the factor is derived for the
        // number of summands at hand (sqrt_sum_factor)
        (m, frob2.sqrt() * sqrt_sum_factor(summands))
    }
}

impl Sink for EvalSink<'_> {
    fn add(&mut self, p: usize, q: usize, var: usize, factors: &[f64]) {
        let mut t = self.values[var];
        for f in factors {
            t *= f;
        }
        let k = p.min(q) * self.dim + p.max(q);
        self.value[k] += t;
        self.abs[k] += t.abs();
        self.terms[k] += 1;
        // the variable is one more factor
        self.max_factors = self.max_factors.max(factors.len() + 1);
        self.only_values &= factors == [1.0];
    }
}

/// Outcome of the positive-definiteness test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdCheck {
    /// The Cholesky factorisation of fl(A − cI) ran to completion.
    pub passed: bool,
    /// The shift c used.
    pub shift: f64,
    /// The margin m that was proved: A_exact ⪰ m I with m ≥ 0 (m = 0 means "≻ 0" only).
    pub proved_margin: f64,
    /// First failing pivot (0-based), when it failed.
    pub failed_at: Option<usize>,
}

/// The shift c of the Cholesky test for A ≻ ρ I (see the module docs).
fn cholesky_shift(a: &DMatrix<f64>, rho: f64) -> f64 {
    let n = a.nrows();
    let u = UNIT_ROUNDOFF;
    let g = gamma_k(n + 1);
    let mut trace = 0.0;
    let mut max_diag: f64 = 0.0;
    for i in 0..n {
        trace += a[(i, i)].max(0.0);
        max_diag = max_diag.max(a[(i, i)].abs());
    }
    // tr Ã ≤ (1 + u) tr A for c ≥ 0; the sum above rounds: (1 + γ_n)
    let trace = trace * (1.0 + gamma_k(n + 1));
    // Rump's absolute underflow term, with the smallest normal number for η (larger, safer)
    let underflow =
        4.0 * (n as f64 + 1.0) * (2.0 * (n as f64 + 2.0) + max_diag) * f64::MIN_POSITIVE;
    let c = rho + g / (1.0 - g) * trace * (1.0 + u) + u * (max_diag + rho) + underflow;
    // c / (1 − u) covers u·c in the diagonal rounding; (1 + 16u) the arithmetic above
    c / (1.0 - u) * (1.0 + 16.0 * u)
}

/// Columns per panel of [`cholesky_runs`].
const PANEL: usize = 64;

/// Cholesky of a symmetric matrix (its lower triangle, in place); `Err(k)` at the first pivot
/// that is not > 0 (or not finite). Partitioned by panels of [`PANEL`] columns, left-looking:
/// the panel's columns first receive −L_{·,<j0} L_{panel,<j0}ᵀ by faer's conventional matrix
/// product (parallel), then the panel is factored column by column (right-looking inside it).
/// Every entry is still l_ij = (a_ij − Σ_{k<j} l_ik l_jk)/l_jj and l_jj = (a_jj − Σ_k l_jk²)^½,
/// only with the sum evaluated in another order (partial sums of blocks, FMA in the product),
/// and Higham's Lemma 8.4, on which Theorem 10.3 rests, holds for any order of evaluation:
/// the bound of the module docs is that of this computation. (faer's own factorisation
/// multiplies by a computed reciprocal of l_jj, one rounding more than the bound assumes.)
fn cholesky_runs(a: &mut faer::Mat<f64>) -> Result<(), usize> {
    use faer::prelude::IntoConst;
    use faer::{Accum, Par};
    let n = a.nrows();
    let par = if n >= 4 * PANEL {
        Par::rayon(0)
    } else {
        Par::Seq
    };
    for j0 in (0..n).step_by(PANEL) {
        let width = PANEL.min(n - j0);
        if j0 > 0 {
            let (done, rest) = a.as_mut().split_at_col_mut(j0);
            let done = done.into_const();
            let lhs = done.submatrix(j0, 0, n - j0, j0);
            let rhs = done.submatrix(j0, 0, width, j0).transpose();
            let dst = rest.submatrix_mut(j0, 0, n - j0, width);
            faer::linalg::matmul::matmul(dst, Accum::Add, lhs, rhs, -1.0, par);
        }
        for j in j0..j0 + width {
            let d = a[(j, j)];
            if !(d > 0.0) || !d.is_finite() {
                return Err(j);
            }
            let djj = d.sqrt();
            a[(j, j)] = djj;
            for i in j + 1..n {
                a[(i, j)] /= djj;
            }
            for k in j + 1..j0 + width {
                let lkj = a[(k, j)];
                for i in k..n {
                    a[(i, k)] -= a[(i, j)] * lkj;
                }
            }
        }
    }
    Ok(())
}

/// Proves A_exact ≻ 0 for every symmetric A_exact with ‖A_exact − A‖₂ ≤ ρ, where A is the
/// given binary64 symmetric matrix; also tries to prove the margin `target` (A_exact ⪰ target·I).
pub fn is_positive_definite(a: &DMatrix<f64>, rho: f64, target: f64) -> PdCheck {
    let n = a.nrows();
    if !a.iter().all(|v| v.is_finite()) || !rho.is_finite() {
        return PdCheck {
            passed: false,
            shift: f64::NAN,
            proved_margin: 0.0,
            failed_at: Some(0),
        };
    }
    let attempt = |margin: f64| {
        let c = cholesky_shift(a, rho + margin);
        // fl(A − cI), lower triangle (the upper one is never read)
        let mut shifted = faer::Mat::from_fn(n, n, |i, j| {
            if i == j {
                a[(i, i)] - c
            } else if i > j {
                a[(i, j)]
            } else {
                0.0
            }
        });
        (c, cholesky_runs(&mut shifted))
    };
    if target > 0.0 && target.is_finite() {
        if let (c, Ok(())) = attempt(target) {
            return PdCheck {
                passed: true,
                shift: c,
                proved_margin: target,
                failed_at: None,
            };
        }
    }
    let (c, r) = attempt(0.0);
    PdCheck {
        passed: r.is_ok(),
        shift: c,
        proved_margin: 0.0,
        failed_at: r.err(),
    }
}

/// From this dimension on, [`lambda_min`] is a Lanczos estimate instead of all eigenvalues.
pub const LAMBDA_MIN_BY_LANCZOS_FROM: usize = 1024;

/// Up to this dimension an unsettled Lanczos estimate falls back to faer's eigenvalues
/// (4n³/3 flops of tridiagonal reduction: 6 s at n = 2600, release, 2 cores).
const LAMBDA_MIN_EIGENVALUES_UP_TO: usize = 4096;

/// The smallest eigenvalue (floating point, for the report and the margin to aim at; never part
/// of a proof). Below [`LAMBDA_MIN_BY_LANCZOS_FROM`] from all eigenvalues (nalgebra); from
/// there on a Lanczos estimate to a relative 10⁻⁹
/// (`lyapunov::dense::lowest_eigenvalue_estimate`; a block of −Φ_γ at 50 players has
/// dimension 2600, where the eigenvalues took 14 s in nalgebra and 6 s in faer), with faer's
/// eigenvalues when it does not settle, up to dimension 4096; NaN above that (then no margin is
/// aimed at, and only A ≻ 0 is tested).
pub fn lambda_min(a: &DMatrix<f64>) -> f64 {
    let n = a.nrows();
    if n < LAMBDA_MIN_BY_LANCZOS_FROM {
        return a
            .clone()
            .symmetric_eigenvalues()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
    }
    let m = crate::lyapunov::dense::to_faer(a);
    if let Some(estimate) = crate::lyapunov::dense::lowest_eigenvalue_estimate(m.as_ref()) {
        return estimate;
    }
    if n <= LAMBDA_MIN_EIGENVALUES_UP_TO {
        if let Ok(e) = m.self_adjoint_eigenvalues(faer::Side::Lower) {
            return e.first().copied().unwrap_or(f64::NAN);
        }
    }
    f64::NAN
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_is_positive_definite_with_margin() {
        let a = DMatrix::<f64>::identity(50, 50);
        let r = is_positive_definite(&a, 0.0, 0.5);
        assert!(r.passed);
        assert_eq!(r.proved_margin, 0.5);
    }

    #[test]
    fn singular_and_indefinite_matrices_fail() {
        // rank one: x xᵀ, PSD but singular: the shift must make it fail
        let x = nalgebra::DVector::from_fn(20, |i, _| (i as f64 + 1.0).sqrt());
        let a = &x * x.transpose();
        assert!(!is_positive_definite(&a, 0.0, 0.0).passed);
        let mut b = DMatrix::<f64>::identity(3, 3);
        b[(2, 2)] = -1e-300;
        assert!(!is_positive_definite(&b, 0.0, 0.0).passed);
    }

    #[test]
    fn nearly_singular_within_rounding_fails_but_clear_margin_passes() {
        // diag(1, 1e-17): positive definite, but 1e-17 is below the rounding shift of tr ≈ 1
        let mut a = DMatrix::<f64>::identity(2, 2);
        a[(1, 1)] = 1e-17;
        assert!(!is_positive_definite(&a, 0.0, 0.0).passed);
        a[(1, 1)] = 1e-6;
        assert!(is_positive_definite(&a, 0.0, 0.0).passed);
        // a perturbation radius larger than the smallest eigenvalue defeats it
        assert!(!is_positive_definite(&a, 2e-6, 0.0).passed);
    }

    /// The Frobenius bound for d = 10⁴ (10⁸ entries) on an adversarial sequence: every addition
    /// of the running sum loses almost half an ulp (terms 1 + 0.49·ulp(S)), so the computed sum
    /// falls ≈ 0.7·n·u below the exact one. The old factor 1 + 10⁻⁹, claimed for d ≤ 10⁴, does
    /// not cover it; the derived one does.
    #[test]
    fn frobenius_factor_covers_an_adversarial_sum_of_ten_to_the_eight_terms() {
        use std::cell::Cell;
        let n = 100_000_000usize;
        let running = Cell::new(0.0f64);
        // the exact Σ v_k² as a double-double (hi, lo): TwoSum of the products and their FMA
        // errors; its own error is ~n u² ≈ 10⁻²⁴ relative, far below what is measured
        let exact = Cell::new((0.0f64, 0.0f64));
        let two_sum = |a: f64, b: f64| {
            let s = a + b;
            let bb = s - a;
            (s, (a - (s - bb)) + (b - bb))
        };
        let mut k = 0usize;
        let values = std::iter::from_fn(|| {
            if k == n {
                return None;
            }
            k += 1;
            let s = running.get();
            let ulp = if s >= 1.0 {
                2f64.powi(s.log2().floor() as i32 - 52)
            } else {
                0.0
            };
            let v = (1.0 + 0.49 * ulp).sqrt();
            let p = v * v;
            running.set(s + p);
            let e = v.mul_add(v, -p);
            let (hi, lo) = exact.get();
            let (hi, err) = two_sum(hi, p);
            exact.set((hi, lo + err + e));
            Some(v)
        });
        let bound = frobenius_upper_bound(values);
        let (hi, lo) = exact.get();
        let computed = running.get();
        let exact_sum = hi + lo;
        // the sum really lost more than the old factor covers
        let old = computed.sqrt() * (1.0 + 1e-9);
        assert!(old * old < exact_sum, "old {old}² vs {exact_sum}");
        assert!(bound * bound > exact_sum, "new {bound}² vs {exact_sum}");
        assert!(sqrt_sum_factor(n) < 1.0 + 3e-8);
    }

    /// A = L Lᵀ from a known L (n = 300: five panels, the last one partial): the partitioned
    /// factorisation returns L, and lowering a_kk by more than l_kk² makes pivot k the first
    /// that fails (the leading k × k factor is unchanged, and the pivot is l_kk² − t < 0).
    #[test]
    fn the_partitioned_cholesky_returns_the_factor_and_the_first_failing_pivot() {
        let n = 300;
        let l = DMatrix::<f64>::from_fn(n, n, |i, j| match i.cmp(&j) {
            std::cmp::Ordering::Less => 0.0,
            std::cmp::Ordering::Equal => 1.0 + (i % 7) as f64 / 7.0,
            std::cmp::Ordering::Greater => (((i * 31 + j * 17) % 13) as f64 - 6.0) / 40.0,
        });
        let a = &l * l.transpose();
        let mut m = crate::lyapunov::dense::to_faer(&a);
        assert_eq!(cholesky_runs(&mut m), Ok(()));
        let mut err: f64 = 0.0;
        for j in 0..n {
            for i in j..n {
                err = err.max((m[(i, j)] - l[(i, j)]).abs());
            }
        }
        assert!(err < 1e-12, "factor off by {err:e}");
        for k in [0, 63, 64, 200, n - 1] {
            let mut b = crate::lyapunov::dense::to_faer(&a);
            b[(k, k)] -= l[(k, k)].powi(2) * 1.01;
            assert_eq!(cholesky_runs(&mut b), Err(k));
        }
    }

    /// From dimension 1024 λ_min is a Lanczos estimate: within 10⁻⁸ relative of the
    /// eigenvalue for a positive definite matrix whose bottom is clustered, and for an
    /// indefinite one.
    #[test]
    fn the_lanczos_lambda_min_agrees_with_the_eigenvalues() {
        let n = LAMBDA_MIN_BY_LANCZOS_FROM + 50;
        let x = DMatrix::<f64>::from_fn(n, n, |i, j| {
            (((i * 7919 + j * 104_729) % 1000) as f64) / 1000.0 - 0.5
        });
        let mut a = &x * x.transpose() / n as f64;
        for i in 0..n {
            a[(i, i)] += 1e-3 * i as f64;
        }
        for shift in [0.0, 0.5] {
            let mut b = a.clone();
            for i in 0..n {
                b[(i, i)] -= shift;
            }
            let exact = b.clone().symmetric_eigenvalues().min();
            let estimate = lambda_min(&b);
            assert!(
                (estimate - exact).abs() <= 1e-8 * exact.abs(),
                "shift {shift}: {estimate} against {exact}"
            );
        }
    }

    #[test]
    fn gamma_is_monotone_and_small() {
        assert!(gamma_k(10) > 10.0 * UNIT_ROUNDOFF);
        assert!(gamma_k(10) < 11.0 * UNIT_ROUNDOFF);
        assert!(gamma_k(usize::MAX / 2).is_infinite());
    }
}
