//! The structured (block) Lyapunov solve against a dense solve of the Kronecker system built
//! from the paper's H = L ⊗ I_N + B_0 in its own ordering y = [y_1; …; y_N].

mod common;

use good_lp::{constraint, variable, Expression, ProblemVariables, Solution, SolverModel};
use nalgebra::DMatrix;
use nse_check::lyapunov::{lemma1, lemma1_with_blocks, PStrategy};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn block_solution_equals_the_dense_kronecker_solve(n in 2usize..=5, seed in any::<u64>(), density in 0.0f64..0.7) {
        let g = common::generators::strongly_connected_digraph(n, density, seed);
        let dense = common::proofs::kronecker_lyapunov(&common::proofs::dense_h(&g), &DMatrix::identity(g.players().pow(2), g.players().pow(2)));
        let (summary, blocks) = lemma1_with_blocks(&g, PStrategy::Lyap).unwrap();
        // block j holds the entries (i, j) and (k, j) of P: P[(iN + j), (kN + j)] = P_j[i, k],
        // and P vanishes between different estimated players
        for a in 0..n * n {
            for b in 0..n * n {
                let (i, j) = (a / n, a % n);
                let (k, l) = (b / n, b % n);
                let structured = if j == l { blocks[j][(i, k)] } else { 0.0 };
                prop_assert!((dense[(a, b)] - structured).abs() <= 1e-10 * (1.0 + dense.norm()),
                    "P[{a},{b}]: dense {} vs blocks {structured}", dense[(a, b)]);
            }
        }
        let eig = dense.clone().symmetric_eigenvalues();
        let lmin = eig.iter().cloned().fold(f64::INFINITY, f64::min);
        let lmax = eig.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(lmin > 0.0);
        prop_assert!((summary.lambda_min_p - lmin).abs() <= 1e-9 * lmax);
        prop_assert!((summary.lambda_max_p - lmax).abs() <= 1e-9 * lmax);
        prop_assert!(summary.relative_residual <= 1e-10);
        // ‖PH‖ of the full matrices equals the block maximum
        let ph = &dense * common::proofs::dense_h(&g);
        let norm_ph = nse_check::network::spectral_norm(&ph);
        prop_assert!((summary.norm_ph - norm_ph).abs() <= 1e-9 * norm_ph);
    }
}

#[test]
fn diagonal_strategy_gives_a_diagonally_dominant_q() {
    for seed in 0..20 {
        let g = common::generators::strongly_connected_digraph(6, 0.3, seed);
        let s = lemma1(&g, PStrategy::Diagonal).unwrap();
        assert!(s.gershgorin_lower_bound_q > 0.0, "seed {seed}");
        // Gershgorin is a lower bound of the computed eigenvalue
        assert!(
            s.lambda_min_q >= s.gershgorin_lower_bound_q - 1e-12,
            "seed {seed}"
        );
        assert!(s.positive_definite);
    }
}

/// The diagonal strategy's linear program, solved by good_lp (Clarabel): max t subject to
/// p_i (H 1)_i + (Hᵀ p)_i ≥ t, 0 ≤ p_i ≤ 1. Returns the optimal t.
fn diagonal_lp(h: &DMatrix<f64>) -> f64 {
    let n = h.nrows();
    let mut vars = ProblemVariables::new();
    let p: Vec<_> = (0..n)
        .map(|_| vars.add(variable().min(0.0).max(1.0)))
        .collect();
    let t = vars.add(variable());
    let mut model = vars.maximise(t).using(good_lp::clarabel);
    for i in 0..n {
        let mut margin = Expression::from(0.0);
        margin += h.row(i).sum() * p[i];
        for k in 0..n {
            if h[(k, i)] != 0.0 {
                margin += h[(k, i)] * p[k];
            }
        }
        model = model.with(constraint!(margin - t >= 0.0));
    }
    model.solve().expect("the LP solves").value(t)
}

/// The Gershgorin margin min_i (Q_ii − Σ_{k≠i} |Q_ik|) of Q = PH + HᵀP.
fn margin(h: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    let q = p * h + h.transpose() * p;
    (0..q.nrows())
        .map(|i| {
            q[(i, i)]
                - (0..q.ncols())
                    .filter(|&k| k != i)
                    .map(|k| q[(i, k)].abs())
                    .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// proofs/lemma1.md O3: the closed form p = K⁻¹1 / max(K⁻¹1), K = Hᵀ + diag(H1), is the
    /// optimum of the linear program: its margin equals the LP's optimum (to the LP's
    /// tolerance), is never below it, and P is diagonal with entries in (0, 1], max 1.
    #[test]
    fn the_diagonal_closed_form_is_the_optimum_of_the_linear_program(n in prop_oneof![2usize..=8, Just(40usize)], seed in any::<u64>(), density in 0.0f64..0.7) {
        let g = common::generators::strongly_connected_digraph(n, density, seed);
        let (summary, blocks) = lemma1_with_blocks(&g, PStrategy::Diagonal).unwrap();
        let mut smallest = f64::INFINITY;
        for (j, p) in blocks.iter().enumerate() {
            let h = g.estimate_block(j);
            let t_lp = diagonal_lp(&h);
            let t = margin(&h, p);
            prop_assert!(t >= t_lp - 1e-7 * (1.0 + t_lp.abs()), "block {j}: closed form {t} below the LP's {t_lp}");
            prop_assert!((t - t_lp).abs() <= 1e-6 * (1.0 + t_lp.abs()), "block {j}: closed form {t} vs LP {t_lp}");
            let d: Vec<f64> = (0..n).map(|i| p[(i, i)]).collect();
            prop_assert!(d.iter().all(|&v| v > 0.0 && v <= 1.0));
            prop_assert!(d.iter().cloned().fold(0.0, f64::max) == 1.0);
            prop_assert!((0..n).all(|i| (0..n).all(|k| i == k || p[(i, k)] == 0.0)));
            smallest = smallest.min(t);
        }
        prop_assert!((summary.gershgorin_lower_bound_q - smallest).abs() <= 1e-12 * smallest.abs().max(1e-300));
    }
}
