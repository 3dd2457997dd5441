//! Lemma 1 (PQ_lemma): P, Q ≻ 0 with (L ⊗ I_N + B_0)ᵀ P + P (L ⊗ I_N + B_0) = Q.
//!
//! H = L ⊗ I_N + B_0 is block diagonal once ordered by the estimated player (see
//! [`crate::network`]), so P and Q are taken block diagonal too and every quantity Theorem 1 uses
//! follows block by block: λ_min(Q) = min_j λ_min(Q_j), ‖P‖ = max_j ‖P_j‖,
//! ‖PH‖ = max_j ‖P_j H_j‖ (a permutation changes no eigenvalue or norm).
//!
//! Two strategies for P:
//! - [`PStrategy::Lyap`]: Q_j = I, P_j from the Lyapunov equation H_jᵀ P_j + P_j H_j = I solved by
//!   Bartels–Stewart on the real Schur form of H_j;
//! - [`PStrategy::Diagonal`]: P_j = diag(p) that makes Q_j = H_jᵀ P_j + P_j H_j strictly
//!   diagonally dominant with the largest Gershgorin margin, which bounds λ_min(Q_j) from below
//!   (a linear program whose optimum has a closed form: one linear solve per block, O3).
//!
//! Either way Q is recomputed from the P found and λ_min(Q) is computed from it (for `lyap` on
//! blocks of `DENSE_MIN` players or more as Weyl's lower bound 1 − ‖Q_j − I‖_F), so every
//! number reported is that of an actual pair (P, Q), with the residual of the equation.

mod bartels_stewart;
pub(crate) mod dense;

use bartels_stewart::{diagonal_blocks, schur_real_parts, solve_quasi_triangular};
pub use bartels_stewart::{real_schur, solve_lyapunov};

use crate::network::{spectral_norm, Digraph};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum LyapunovError {
    #[error("the real Schur form of H_{block} did not converge")]
    SchurFailed { block: usize },
    #[error("H_{block} has eigenvalues λ, μ with λ + μ = 0: the Lyapunov equation is singular")]
    Singular { block: usize },
    #[error("the diagonal-P program for H_{block} found no strictly diagonally dominant Q (best Gershgorin margin {margin:e})")]
    NoDiagonalCertificate { block: usize, margin: f64 },
}

/// How P is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PStrategy {
    /// Q = I, P from the Lyapunov equation.
    Lyap,
    /// P diagonal with the largest Gershgorin margin of Q (a linear program, solved in closed
    /// form), Q strictly diagonally dominant.
    Diagonal,
}

impl PStrategy {
    pub fn name(self) -> &'static str {
        match self {
            PStrategy::Lyap => "lyap",
            PStrategy::Diagonal => "diagonal",
        }
    }
}

/// What one block contributes.
#[derive(Debug, Clone)]
struct BlockResult {
    p: DMatrix<f64>,
    lambda_min_q: f64,
    gershgorin_q: f64,
    lambda_min_p: f64,
    lambda_max_p: f64,
    norm_ph: f64,
    residual: f64,
    min_real_eigenvalue_h: Option<f64>,
}

/// The block-diagonal P, Q of Lemma 1 and the numbers Theorem 1 uses.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct LyapunovSummary {
    pub strategy: PStrategy,
    /// λ = λ_min(Q) of the Q recomputed as Hᵀ P + P H. For the `lyap` strategy on blocks of
    /// `DENSE_MIN` = 32 players or more, Weyl's lower bound 1 − ‖Q_j − I‖_F of it (Q_j = I + R_j
    /// with R_j the residual of the solve, so the two differ by at most ‖R_j‖_F, a few 1e-13
    /// where it was measured): a lower bound is what Theorem 1 needs of λ.
    /// For the `diagonal` strategy on blocks of `DENSE_MIN` players or more, a proved lower bound
    /// within 2δ of it (see `lambda_min_p`).
    pub lambda_min_q: f64,
    /// The Gershgorin lower bound min_i (Q_ii − Σ_{k≠i} |Q_ik|) of λ_min(Q).
    pub gershgorin_lower_bound_q: f64,
    /// λ_m(P). On blocks of `DENSE_MIN` players or more this and λ_M(P), ‖PH‖ and the diagonal
    /// strategy's λ_min(Q) are bounds on the safe side (below a smallest, above a largest
    /// eigenvalue), each within 2δ = 4 (N + 2)² ε ‖M‖_F of the exact value (Lanczos estimates
    /// proved by a Cholesky factorisation: `lyapunov/dense.rs`, `eigenvalue_bounds`); below that
    /// size they are the eigenvalues of the symmetric QR, to rounding.
    pub lambda_min_p: f64,
    /// λ_M(P).
    pub lambda_max_p: f64,
    /// ‖P‖ (= λ_M(P) for P ≻ 0).
    pub norm_p: f64,
    /// ‖P (L ⊗ I_N + B_0)‖ (an upper bound within a relative 2δ at `DENSE_MIN` players or more).
    pub norm_ph: f64,
    /// max_j ‖H_jᵀ P_j + P_j H_j − Q_j‖_F / (2 ‖H_j‖_F ‖P_j‖_F + ‖Q_j‖_F), the normwise
    /// backward error of the solve (0 for the diagonal strategy, where Q is defined by P).
    pub relative_residual: f64,
    /// P ≻ 0 and Q ≻ 0, as Lemma 1 asserts.
    pub positive_definite: bool,
    /// Min over blocks of the smallest real part of an eigenvalue of H_j (from the Schur form;
    /// `None` for the diagonal strategy, which computes no Schur form).
    pub min_real_eigenvalue_h: Option<f64>,
}

fn gershgorin_lower(q: &DMatrix<f64>) -> f64 {
    (0..q.nrows())
        .map(|i| {
            let off: f64 = (0..q.ncols())
                .filter(|&k| k != i)
                .map(|k| q[(i, k)].abs())
                .sum();
            q[(i, i)] - off
        })
        .fold(f64::INFINITY, f64::min)
}

fn extremes(m: &DMatrix<f64>) -> (f64, f64) {
    let ev = m.clone().symmetric_eigenvalues();
    let lo = ev.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = ev.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

fn summarise_block(
    h: &DMatrix<f64>,
    p: &DMatrix<f64>,
    q_target: &DMatrix<f64>,
    eig: Option<f64>,
) -> BlockResult {
    let ph = p * h;
    let q = ph.transpose() + &ph;
    let residual = (&q - q_target).norm() / (2.0 * h.norm() * p.norm() + q_target.norm());
    let (lambda_min_q, _) = extremes(&q);
    let (lambda_min_p, lambda_max_p) = extremes(p);
    BlockResult {
        p: p.clone(),
        lambda_min_q,
        gershgorin_q: gershgorin_lower(&q),
        lambda_min_p,
        lambda_max_p,
        norm_ph: spectral_norm(&ph),
        residual,
        min_real_eigenvalue_h: eig,
    }
}

/// From this block size on, a block is summarised by [`summarise_block_dense`] (products in faer,
/// extreme eigenvalues as proved bounds from Lanczos and Cholesky: see `lyapunov/dense.rs`); smaller
/// blocks keep the nalgebra path, whose outputs are the stored reference outputs to the last bit
/// (`tests/golden.rs`; the residual of a solve is a rounding-level number that any change of
/// arithmetic changes entirely).
const DENSE_MIN: usize = 32;

/// [`summarise_block`] for large blocks (the same quantities, equal to rounding, except
/// λ_min(Q) when Q's target is I: the lower bound 1 − ‖Q − I‖_F, see [`LyapunovSummary`]).
/// `p_diagonal`: the diagonal of a diagonal P (its eigenvalues); `q_target`: the identity (the
/// only target [`lyap_block_dense`] solves for), or `None` when Q is defined by P (residual 0).
fn summarise_block_dense(
    h: &faer::Mat<f64>,
    p: &faer::Mat<f64>,
    p_diagonal: Option<&[f64]>,
    q_target: Option<faer::MatRef<'_, f64>>,
    eig: Option<f64>,
) -> Option<BlockResult> {
    let n = h.nrows();
    let ph = match p_diagonal {
        // row i of H times p_i: what the dense product computes, exactly, in N² flops
        Some(d) => faer::Mat::from_fn(n, n, |i, k| d[i] * h[(i, k)]),
        None => dense::mul(p.as_ref(), h.as_ref()),
    };
    let q = faer::Mat::from_fn(n, n, |i, k| ph[(k, i)] + ph[(i, k)]);
    let (residual, lambda_min_q) = match q_target {
        Some(target) => {
            // Q = I + R with R the residual: by Weyl's inequality
            // λ_min(Q) ≥ 1 − ‖R‖₂ ≥ 1 − ‖R‖_F, within ‖R‖_F (≤ 1e-10 for an accepted solve)
            // of λ_min(Q), and one tridiagonal reduction fewer per block
            let misfit = (&q - target).norm_l2();
            let residual = misfit / (2.0 * h.norm_l2() * p.norm_l2() + target.norm_l2());
            (residual, 1.0 - misfit)
        }
        None => (
            0.0,
            dense::eigenvalue_bounds(q.as_ref(), dense::Ends::Lower)?.0,
        ),
    };
    let (lambda_min_p, lambda_max_p) = match p_diagonal {
        Some(d) => (
            d.iter().cloned().fold(f64::INFINITY, f64::min),
            d.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        ),
        None => dense::extremes(p.as_ref())?,
    };
    let gershgorin_q = (0..n)
        .map(|i| {
            let off: f64 = (0..n).filter(|&k| k != i).map(|k| q[(i, k)].abs()).sum();
            q[(i, i)] - off
        })
        .fold(f64::INFINITY, f64::min);
    Some(BlockResult {
        p: dense::to_nalgebra(p.as_ref()),
        lambda_min_q,
        gershgorin_q,
        lambda_min_p,
        lambda_max_p,
        norm_ph: dense::spectral_norm(ph.as_ref())?,
        residual,
        min_real_eigenvalue_h: eig,
    })
}

/// From this block size on, P_j is first solved through faer's eigendecomposition
/// ([`dense::lyapunov_by_eigenvectors`]: its multishift QR with aggressive early deflation, where
/// nalgebra's double-shift QR is the cost of `bounds` at N ≥ 200), and kept when its normwise
/// backward error is below [`EIGENVECTOR_RESIDUAL_MAX`]; otherwise (an ill-conditioned
/// eigenvector basis) Bartels–Stewart on nalgebra's Schur form, as below this size.
const EIGENVECTORS_MIN: usize = 128;

/// The largest normwise backward error of the eigenvector solve that is kept (Bartels–Stewart's
/// is a few 1e-16; the eigenvector solve's grows with the condition of V).
const EIGENVECTOR_RESIDUAL_MAX: f64 = 1e-13;

/// P_j with Q_j = I for a large block: through the eigenvectors (N ≥ [`EIGENVECTORS_MIN`], when
/// accurate), else Bartels–Stewart on the same Schur form as [`solve_lyapunov`], the products in
/// faer. `None` when the Schur form fails or the equation is singular (the caller then reports
/// which).
fn lyap_block_dense(h: &DMatrix<f64>, hf: &faer::Mat<f64>) -> Option<BlockResult> {
    let n = h.nrows();
    if n >= EIGENVECTORS_MIN {
        if let Some((x, real_parts)) = dense::lyapunov_by_eigenvectors(hf.as_ref()) {
            let min_re = real_parts.into_iter().fold(f64::INFINITY, f64::min);
            let eye = faer::Mat::<f64>::identity(n, n);
            if let Some(result) =
                summarise_block_dense(hf, &x, None, Some(eye.as_ref()), Some(min_re))
            {
                if result.residual <= EIGENVECTOR_RESIDUAL_MAX {
                    return Some(result);
                }
            }
        }
    }
    let (u, t) = real_schur(h)?;
    let blocks = diagonal_blocks(&t)?;
    let uf = dense::to_faer(&u);
    // D = Uᵀ I U
    let d = dense::to_nalgebra(dense::mul(uf.transpose(), uf.as_ref()).as_ref());
    let y = dense::to_faer(&solve_quasi_triangular(&t, &blocks, &d)?);
    let x = dense::mul(dense::mul(uf.as_ref(), y.as_ref()).as_ref(), uf.transpose());
    let x = faer::Mat::from_fn(n, n, |i, k| 0.5 * (x[(i, k)] + x[(k, i)]));
    let min_re = schur_real_parts(&t, &blocks)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let eye = faer::Mat::<f64>::identity(n, n);
    summarise_block_dense(hf, &x, None, Some(eye.as_ref()), Some(min_re))
}

/// P_j with Q_j = I (`hf`: H_j as a faer matrix, read from `DENSE_MIN` players on).
fn lyap_block(
    h: &DMatrix<f64>,
    hf: &faer::Mat<f64>,
    block: usize,
) -> Result<BlockResult, LyapunovError> {
    let n = h.nrows();
    if n >= DENSE_MIN {
        if let Some(result) = lyap_block_dense(h, hf) {
            return Ok(result);
        }
    }
    let identity = DMatrix::<f64>::identity(n, n);
    let (p, eig) = solve_lyapunov(h, &identity).ok_or_else(|| {
        if real_schur(h).is_none() {
            LyapunovError::SchurFailed { block }
        } else {
            LyapunovError::Singular { block }
        }
    })?;
    let min_re = eig.iter().cloned().fold(f64::INFINITY, f64::min);
    Ok(summarise_block(h, &p, &identity, Some(min_re)))
}

/// P_j = diag(p) with the largest Gershgorin margin of Q_j = H_jᵀ P_j + P_j H_j: the linear
/// program max t subject to p_i (H_j 1)_i + (H_jᵀ p)_i ≥ t, 0 ≤ p_i ≤ 1. For a Z-matrix H_j
/// and p > 0 the left side is the margin of row i of Q_j, so t > 0 certifies λ_min(Q_j) ≥ t.
/// The program has a closed-form optimum (proofs/lemma1.md, O3): K = H_jᵀ + diag(H_j 1) is a
/// non-singular M-matrix with H_j, so s = K⁻¹1 > 0 and p = s / max(s), t = 1 / max(s). One LU
/// solve per block instead of an interior-point solve (the LP was 9–14 % of `bounds` at
/// N = 200–500); `tests/lyapunov_dense.rs` checks it against the LP solved by good_lp.
fn diagonal_block(
    h: &DMatrix<f64>,
    hf: &faer::Mat<f64>,
    block: usize,
) -> Result<BlockResult, LyapunovError> {
    let n = h.nrows();
    let k = faer::Mat::<f64>::from_fn(n, n, |i, c| {
        h[(c, i)] + if i == c { h.row(i).sum() } else { 0.0 }
    });
    let mut s = faer::Mat::<f64>::from_fn(n, 1, |_, _| 1.0);
    dense::SeqLu::new(k.as_ref()).solve_in_place(s.as_mut());
    let top = (0..n).map(|i| s[(i, 0)]).fold(f64::NEG_INFINITY, f64::max);
    if !(top.is_finite() && top > 0.0) {
        return Err(LyapunovError::NoDiagonalCertificate { block, margin: 0.0 });
    }
    let diag = DVector::from_fn(n, |i, _| (s[(i, 0)] / top).max(0.0));
    let certified = |margin: f64| margin > 0.0 && diag.iter().all(|&v| v > 0.0);
    if n >= DENSE_MIN {
        let pf = faer::Mat::from_fn(n, n, |i, k| if i == k { diag[i] } else { 0.0 });
        // the summary's Q and Gershgorin margin are the same floating-point operations as
        // below, so the margin is decided on the same number either way
        if let Some(result) = summarise_block_dense(hf, &pf, Some(diag.as_slice()), None, None) {
            let margin = result.gershgorin_q;
            return if certified(margin) {
                Ok(result)
            } else {
                Err(LyapunovError::NoDiagonalCertificate { block, margin })
            };
        }
    }
    let pm = DMatrix::from_diagonal(&diag);
    // P H for diagonal P: row i of H times p_i (what the dense product computes, exactly)
    let ph = if n >= DENSE_MIN {
        DMatrix::from_fn(n, n, |i, k| diag[i] * h[(i, k)])
    } else {
        &pm * h
    };
    let q = ph.transpose() + &ph;
    let margin = gershgorin_lower(&q);
    if !certified(margin) {
        return Err(LyapunovError::NoDiagonalCertificate { block, margin });
    }
    Ok(summarise_block(h, &pm, &q, None))
}

/// Solves Lemma 1 block by block for the chosen strategy.
pub fn lemma1(network: &Digraph, strategy: PStrategy) -> Result<LyapunovSummary, LyapunovError> {
    lemma1_with_blocks(network, strategy).map(|(summary, _)| summary)
}

/// Lemma 1 solved for one strategy, with its blocks P_j.
pub type Lemma1Blocks = (LyapunovSummary, Vec<DMatrix<f64>>);

/// [`lemma1`], also returning the blocks P_j (P_j acts on the estimates y_{1j}, …, y_{Nj} of
/// player j): V2 = ε_yᵀ P ε_y = Σ_j ε_{y,·j}ᵀ P_j ε_{y,·j}.
pub fn lemma1_with_blocks(
    network: &Digraph,
    strategy: PStrategy,
) -> Result<Lemma1Blocks, LyapunovError> {
    let [outcome] = lemma1_for(network, [strategy]);
    outcome
}

/// [`lemma1_with_blocks`] for both strategies ([`PStrategy::Lyap`], then
/// [`PStrategy::Diagonal`]), each beside its outcome, in one parallel pass over the blocks: each
/// H_j is built once, and the pass has one tail instead of two.
pub fn lemma1_both_with_blocks(
    network: &Digraph,
) -> [(PStrategy, Result<Lemma1Blocks, LyapunovError>); 2] {
    let strategies = [PStrategy::Lyap, PStrategy::Diagonal];
    let [lyap, diagonal] = lemma1_for(network, strategies);
    [(strategies[0], lyap), (strategies[1], diagonal)]
}

/// Lemma 1 for each of `strategies`, block by block in one parallel loop. A strategy that
/// fails on some block reports the failure of its first such block.
fn lemma1_for<const K: usize>(
    network: &Digraph,
    strategies: [PStrategy; K],
) -> [Result<Lemma1Blocks, LyapunovError>; K] {
    let n = network.players();
    // N blocks of N×N: from a hundred players on this takes seconds to minutes, so show progress
    // on a terminal (never in a pipe or a test)
    let bar = if n >= 100 && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let pb = indicatif::ProgressBar::new(n as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len}") {
            pb.set_style(style);
        }
        let names: Vec<&str> = strategies.iter().map(|s| s.name()).collect();
        pb.set_message(format!("Lemma 1 ({}), blocks H_j", names.join(", ")));
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let laplacian = network.laplacian();
    let per_block: Vec<[Result<BlockResult, LyapunovError>; K]> = (0..n)
        .into_par_iter()
        .map(|j| {
            let h = network.estimate_block_of(laplacian.clone(), j);
            let hf = dense::to_faer(&h);
            let results = strategies.map(|strategy| match strategy {
                PStrategy::Lyap => lyap_block(&h, &hf, j),
                PStrategy::Diagonal => diagonal_block(&h, &hf, j),
            });
            bar.inc(1);
            results
        })
        .collect();
    bar.finish_and_clear();
    let mut columns: [Vec<Result<BlockResult, LyapunovError>>; K] =
        std::array::from_fn(|_| Vec::with_capacity(n));
    for block in per_block {
        for (column, result) in columns.iter_mut().zip(block) {
            column.push(result);
        }
    }
    let mut columns = columns.into_iter();
    strategies.map(|strategy| {
        let results = columns
            .next()
            .into_iter()
            .flatten()
            .collect::<Result<Vec<_>, _>>()?;
        Ok(summarise_strategy(strategy, results))
    })
}

/// The summary of Lemma 1 over all blocks of one strategy, and the blocks P_j.
fn summarise_strategy(strategy: PStrategy, results: Vec<BlockResult>) -> Lemma1Blocks {
    let min = |f: fn(&BlockResult) -> f64| results.iter().map(f).fold(f64::INFINITY, f64::min);
    let max = |f: fn(&BlockResult) -> f64| results.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let lambda_min_q = min(|b| b.lambda_min_q);
    let lambda_min_p = min(|b| b.lambda_min_p);
    let lambda_max_p = max(|b| b.lambda_max_p);
    let min_real_eigenvalue_h = match strategy {
        PStrategy::Lyap => results
            .iter()
            .filter_map(|b| b.min_real_eigenvalue_h)
            .reduce(f64::min),
        PStrategy::Diagonal => None,
    };
    let summary = LyapunovSummary {
        strategy,
        lambda_min_q,
        gershgorin_lower_bound_q: min(|b| b.gershgorin_q),
        lambda_min_p,
        lambda_max_p,
        norm_p: lambda_max_p,
        norm_ph: max(|b| b.norm_ph),
        relative_residual: max(|b| b.residual),
        positive_definite: lambda_min_p > 0.0 && lambda_min_q > 0.0,
        min_real_eigenvalue_h,
    };
    (summary, results.into_iter().map(|b| b.p).collect())
}

/// V2 = ε_yᵀ P ε_y for block-diagonal P, with `estimates[i][j]` = y_ij and ε_{y,ij} = y_ij − x_j.
pub fn quadratic_form_v2(p_blocks: &[DMatrix<f64>], estimates: &[Vec<f64>], x: &[f64]) -> f64 {
    let n = x.len();
    let mut total = 0.0;
    for (j, p) in p_blocks.iter().enumerate() {
        let e = DVector::from_fn(n, |i, _| estimates[i][j] - x[j]);
        total += e.dot(&(p * &e));
    }
    total
}

/// H = L ⊗ I_N + B_0 is a non-singular M-matrix: it is a Z-matrix by construction, and a
/// Z-matrix is a non-singular M-matrix iff every diagonal block H_j is, iff every node is
/// reachable from the pinned out-neighbours of j (Lemma 1 of the paper, block by block).
pub fn is_nonsingular_m_matrix(network: &Digraph) -> bool {
    (0..network.players()).all(|j| network.block_is_pinned_everywhere(j))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kron_solve(a: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
        // vec(AᵀX + XA) = (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(X)
        let n = a.nrows();
        let eye = DMatrix::<f64>::identity(n, n);
        let k = eye.kronecker(&a.transpose()) + a.transpose().kronecker(&eye);
        let x = k
            .lu()
            .solve(&DVector::from_column_slice(c.as_slice()))
            .unwrap();
        DMatrix::from_column_slice(n, n, x.as_slice())
    }

    #[test]
    fn bartels_stewart_matches_the_kronecker_solve_with_complex_eigenvalues() {
        // a rotation-dominated stable matrix (complex eigenvalues → 2×2 Schur blocks)
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                2.0, -3.0, 0.5, 0.0, 3.0, 2.0, 0.0, 0.1, 0.0, 0.2, 1.0, -4.0, 0.3, 0.0, 4.0, 1.5,
            ],
        );
        let c = DMatrix::from_row_slice(
            4,
            4,
            &[
                2.0, 0.1, 0.0, 0.3, 0.1, 1.0, 0.2, 0.0, 0.0, 0.2, 3.0, 0.1, 0.3, 0.0, 0.1, 1.0,
            ],
        );
        let (x, eig) = solve_lyapunov(&a, &c).unwrap();
        let reference = kron_solve(&a, &c);
        assert!(
            (&x - &reference).norm() < 1e-12 * reference.norm(),
            "{x} vs {reference}"
        );
        assert!((a.transpose() * &x + &x * &a - &c).norm() < 1e-12);
        assert_eq!(eig.len(), 4);
    }

    #[test]
    fn clustered_eigenvalues_of_a_complete_digraph() {
        // H_5 of the complete digraph on 8 players with weights 0.1 has the eigenvalue 0.9 six
        // times; the Schur iteration at threshold ε_mach does not converge on it
        let n = 8;
        let a = DMatrix::from_fn(n, n, |i, j| if i != j { 0.1 } else { 0.0 });
        let g = Digraph::from_adjacency(a).unwrap();
        let h = g.estimate_block(4);
        let eye = DMatrix::<f64>::identity(n, n);
        let (x, eig) = solve_lyapunov(&h, &eye).expect("solved with a retried threshold");
        assert!((h.transpose() * &x + &x * &h - &eye).norm() < 1e-12);
        assert!(eig.iter().all(|&e| e > 0.0));
        assert!(lemma1(&g, PStrategy::Lyap).is_ok());
    }

    #[test]
    fn schur_that_nalgebra_does_not_converge_on() {
        // H_1 of a random strongly connected 4-player digraph (found by the O1 property test):
        // nalgebra's try_schur fails at every threshold; a fixed orthogonal similarity fixes it
        let d = [
            0.0,
            1.7824569892566418,
            0.6654440148158812,
            1.5002535334273663,
            1.8510490274594202,
            0.0,
            0.1514393987095522,
            0.8995636083746535,
            0.0,
            1.260374117291536,
            0.0,
            1.8702311914319736,
            0.7069411771708142,
            0.26731188799243244,
            0.0,
            0.0,
        ];
        let g = Digraph::from_adjacency(DMatrix::from_column_slice(4, 4, &d)).unwrap();
        let h = g.estimate_block(0);
        assert!(h.clone().try_schur(1e-12, 1000).is_none());
        let (u, t) = real_schur(&h).unwrap();
        assert!((&u * &t * u.transpose() - &h).norm() < 1e-12 * h.norm());
        assert!((u.transpose() * &u - DMatrix::<f64>::identity(4, 4)).norm() < 1e-12);
        let eye = DMatrix::<f64>::identity(4, 4);
        let (x, _) = solve_lyapunov(&h, &eye).unwrap();
        assert!((h.transpose() * &x + &x * &h - &eye).norm() < 1e-12);
    }

    #[test]
    fn scalar_case() {
        // 2 a x = c
        let a = DMatrix::from_element(1, 1, 3.0);
        let c = DMatrix::from_element(1, 1, 1.0);
        let (x, _) = solve_lyapunov(&a, &c).unwrap();
        assert!((x[(0, 0)] - 1.0 / 6.0).abs() < 1e-15);
    }

    /// A ring plus weighted chords i → 7i + 3 (mod n) on n players.
    fn ring_with_weighted_chords(n: usize) -> Digraph {
        let mut a = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            a[((i + 1) % n, i)] = 1.0;
            a[((i * 7 + 3) % n, i)] += 0.5 + (i as f64 * 0.37).sin().abs();
        }
        for i in 0..n {
            a[(i, i)] = 0.0;
        }
        Digraph::from_adjacency(a).unwrap()
    }

    /// The backward error ‖HᵀX + XH − I‖_F / (2‖H‖_F‖X‖_F + ‖I‖_F) of a candidate P.
    fn backward_error(h: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
        let n = h.nrows();
        let eye = DMatrix::<f64>::identity(n, n);
        (h.transpose() * x + x * h - &eye).norm() / (2.0 * h.norm() * x.norm() + eye.norm())
    }

    #[test]
    fn the_eigenvector_path_agrees_with_bartels_stewart_and_falls_back_when_ill_conditioned() {
        let n = EIGENVECTORS_MIN + 8;
        // a ring plus chords: a well-conditioned eigenvector basis
        let g = ring_with_weighted_chords(n);
        let h = g.estimate_block(3);
        let (x, re) = dense::lyapunov_by_eigenvectors(dense::to_faer(&h).as_ref()).unwrap();
        let x = dense::to_nalgebra(x.as_ref());
        let eye = DMatrix::<f64>::identity(n, n);
        let (p, eig) = solve_lyapunov(&h, &eye).unwrap();
        assert!(backward_error(&h, &x) < EIGENVECTOR_RESIDUAL_MAX);
        assert!((&x - &p).norm() <= 1e-10 * p.norm());
        let min = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!((min(&re) - min(&eig)).abs() <= 1e-10 * min(&eig).abs());
        let block = lyap_block_dense(&h, &dense::to_faer(&h)).unwrap();
        assert!(
            (&block.p - &x).norm() == 0.0,
            "the eigenvector solution is the one kept"
        );
        // a path heard strongly one way and weakly back: H is close to a Jordan block, its
        // eigenvectors nearly parallel, and the eigenvector solve loses all accuracy; the
        // block falls back to Bartels–Stewart
        let mut a = DMatrix::<f64>::zeros(n, n);
        for i in 0..n - 1 {
            a[(i + 1, i)] = 1.0;
            a[(i, i + 1)] = 1e-3;
        }
        let g = Digraph::from_adjacency(a).unwrap();
        let h = g.estimate_block(0);
        let fast = dense::lyapunov_by_eigenvectors(dense::to_faer(&h).as_ref())
            .map(|(x, _)| backward_error(&h, &dense::to_nalgebra(x.as_ref())));
        assert!(
            fast.is_none_or(|r| r > EIGENVECTOR_RESIDUAL_MAX),
            "the eigenvector path was accurate here ({fast:?}): not a test of the fallback"
        );
        let block = lyap_block_dense(&h, &dense::to_faer(&h)).unwrap();
        let (p, _) = solve_lyapunov(&h, &eye).unwrap();
        assert!(block.residual < 1e-14, "residual {}", block.residual);
        assert!((&block.p - &p).norm() <= 1e-12 * p.norm());
    }

    #[test]
    fn large_blocks_agree_with_the_nalgebra_path() {
        // a ring plus chords on DENSE_MIN + 8 players, both strategies: the faer/bisection
        // summary of every block equals the nalgebra one to rounding
        let n = DENSE_MIN + 8;
        let g = ring_with_weighted_chords(n);
        let close = |x: f64, y: f64, what: &str, j: usize| {
            assert!(
                (x - y).abs() <= 1e-10 * x.abs().max(y.abs()).max(1e-300),
                "block {j} {what}: {x} vs {y}"
            );
        };
        for j in [0, n / 2, n - 1] {
            let h = g.estimate_block(j);
            let dense =
                lyap_block_dense(&h, &dense::to_faer(&h)).expect("the large-block path solves it");
            let eye = DMatrix::<f64>::identity(n, n);
            let (p, eig) = solve_lyapunov(&h, &eye).unwrap();
            let min_re = eig.iter().cloned().fold(f64::INFINITY, f64::min);
            let reference = summarise_block(&h, &p, &eye, Some(min_re));
            assert!((&dense.p - &reference.p).norm() <= 1e-12 * reference.p.norm());
            close(dense.lambda_min_q, reference.lambda_min_q, "λ_min(Q)", j);
            // Weyl's bound is below the eigenvalue and within the residual of it
            let q = &reference.p * &h + h.transpose() * &reference.p;
            let misfit = (&q - &eye).norm();
            assert!(dense.lambda_min_q <= reference.lambda_min_q + 1e-15);
            assert!(reference.lambda_min_q - dense.lambda_min_q <= 2.0 * misfit + 1e-15);
            // λ(P) and λ_min(Q) of the diagonal strategy are proved bounds, each within
            // 2δ = 2 cholesky_backward_error(n, ‖M‖_F) of the eigenvalue, on the safe side
            let below = |bound: f64, exact: f64, m: &DMatrix<f64>, what: &str| {
                let two_delta = 2.0 * dense::cholesky_backward_error(n, m.norm());
                let rounding = 1e-13 * exact.abs().max(m.norm());
                assert!(
                    bound <= exact + rounding,
                    "block {j} {what}: {bound} above {exact}"
                );
                assert!(
                    exact - bound <= two_delta + rounding,
                    "block {j} {what}: {bound} vs {exact}"
                );
            };
            below(
                dense.lambda_min_p,
                reference.lambda_min_p,
                &reference.p,
                "λ_min(P)",
            );
            below(
                -dense.lambda_max_p,
                -reference.lambda_max_p,
                &reference.p,
                "λ_max(P)",
            );
            // ‖PH‖ is an upper bound (of the reference's, to its rounding), within 1e-10
            close(dense.norm_ph, reference.norm_ph, "‖PH‖", j);
            assert!(
                dense.norm_ph >= reference.norm_ph * (1.0 - 1e-13),
                "block {j} ‖PH‖"
            );
            close(dense.gershgorin_q, reference.gershgorin_q, "Gershgorin", j);
            assert!(
                dense.residual < 1e-14,
                "block {j} residual {}",
                dense.residual
            );
            let diagonal = diagonal_block(&h, &dense::to_faer(&h), j).unwrap();
            assert!(diagonal.residual == 0.0);
            let pm = diagonal.p.clone();
            let q = &pm * &h + h.transpose() * &pm;
            let reference = summarise_block(&h, &pm, &q, None);
            below(
                diagonal.lambda_min_q,
                reference.lambda_min_q,
                &q,
                "diagonal λ_min(Q)",
            );
            close(
                diagonal.lambda_min_p,
                reference.lambda_min_p,
                "diagonal λ_min(P)",
                j,
            );
            close(
                diagonal.lambda_max_p,
                reference.lambda_max_p,
                "diagonal λ_max(P)",
                j,
            );
            close(diagonal.norm_ph, reference.norm_ph, "diagonal ‖PH‖", j);
            assert!(
                diagonal.norm_ph >= reference.norm_ph * (1.0 - 1e-13),
                "block {j} diagonal ‖PH‖"
            );
        }
    }

    #[test]
    fn one_pass_over_the_blocks_gives_what_each_strategy_gives_alone() {
        // 6 players: the nalgebra path; 40: the faer path of both strategies
        for n in [6, 40] {
            let g = ring_with_weighted_chords(n);
            let both = lemma1_both_with_blocks(&g);
            assert_eq!(
                both.each_ref().map(|b| b.0),
                [PStrategy::Lyap, PStrategy::Diagonal]
            );
            for (strategy, outcome) in both {
                let alone = lemma1_with_blocks(&g, strategy).unwrap();
                let (summary, blocks) = outcome.unwrap();
                assert_eq!(summary, alone.0, "{} at N = {n}", strategy.name());
                assert_eq!(blocks, alone.1, "{} at N = {n}", strategy.name());
                assert_eq!(summary.strategy, strategy);
            }
        }
        // nobody hears players 1 and 3 (0-based 0 and 2): H_0 = H_2 = L is singular, and each
        // strategy names the first such block, 0, on every run
        let mut a = DMatrix::<f64>::zeros(3, 3);
        a[(0, 1)] = 1.0;
        a[(2, 1)] = 1.0;
        let g = Digraph::from_adjacency(a).unwrap();
        for _ in 0..4 {
            let [(_, lyap), (_, diagonal)] = lemma1_both_with_blocks(&g);
            assert_eq!(lyap.unwrap_err(), LyapunovError::Singular { block: 0 });
            assert!(matches!(
                diagonal.unwrap_err(),
                LyapunovError::NoDiagonalCertificate { block: 0, .. }
            ));
        }
    }
}
