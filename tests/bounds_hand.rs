//! Every number of `bounds` on a two-player case computed by hand.
//!
//! Graph: 1 ↔ 2 with unit weights: L = [[1, −1], [−1, 1]], ‖L‖ = 2,
//! H_1 = L + diag(0, 1) = [[1, −1], [−1, 2]], H_2 = L + diag(1, 0) = [[2, −1], [−1, 1]].
//! Both blocks are symmetric, so HᵀP + PH = I is solved by P = H⁻¹/2:
//! eig(H_j) = (3 ± √5)/2, eig(P_j) = 1/(2 eig(H_j)) = (3 ∓ √5)/4, and P_j H_j = I/2.
//! Game: M = [[2, 1], [0, 3]], sym(M) = [[2, ½], [½, 3]], μ = 5/2 − 1/√2, l = (√5, 3).

mod common;

use nse_check::audit::{bounds, BoundsOptions};
use nse_check::config::Problem;
use nse_check::lyapunov::PStrategy;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

/// [`common::files::TWO_PLAYER`] with checks every 2·10⁻⁴ (below its h_max ≈ 2.86·10⁻⁴ for the
/// sampled theorem; the file's 0.01 is far above it, β‖H‖h ≈ 2.6).
fn two_player_fast() -> String {
    common::files::mutate("step = 0.001", "step = 0.0002")
        .replace("check_period = 0.01", "check_period = 0.0002")
}

#[test]
fn every_bounds_number_on_the_two_player_case() {
    let problem = Problem::from_toml_str(common::files::TWO_PLAYER).unwrap();
    let r = bounds(&problem, &BoundsOptions::default()).unwrap();
    let s5 = 5f64.sqrt();
    let s2 = 2f64.sqrt();

    assert!(r.graph.strongly_connected && r.graph.m_matrix);
    assert_eq!(r.graph.in_degree, vec![1.0, 1.0]);
    assert!(close(r.graph.laplacian_norm, 2.0));

    let l = &r.lyapunov;
    assert!(close(l.lambda_min_q, 1.0));
    assert!(close(l.lambda_max_p, (3.0 + s5) / 4.0));
    assert!(close(l.lambda_min_p, (3.0 - s5) / 4.0));
    assert!(close(l.norm_p, (3.0 + s5) / 4.0));
    assert!(close(l.norm_ph, 0.5));
    assert!(l.relative_residual < 1e-15);
    let min_eig_h = l.min_real_eigenvalue_h.unwrap();
    assert!(close(min_eig_h, (3.0 - s5) / 2.0));

    let mu = 2.5 - 1.0 / s2;
    assert!(close(r.game.mu, mu));
    assert!(close(r.game.lipschitz[0], s5));
    assert!(close(r.game.lipschitz[1], 3.0));

    // Theorem 1 with N = 2, l̄ = 3, ‖P‖ = (3 + √5)/4, ‖PH‖ = ½, λ = 1
    let t = &r.published;
    let (c1, c2, c3, c4, c5) = (3.0 * s2, 3.0, s2 * (3.0 + s5) / 4.0, s2, s2);
    assert!(close(t.c1, c1) && close(t.c2, c2) && close(t.c3, c3));
    assert!(close(t.c4, c4) && close(t.c5, c5));
    let beta_min = (4.0 * c2 * c3 + mu * c4) / mu;
    assert!(close(t.beta_min.unwrap(), beta_min));
    let (alpha, beta) = (0.05, 100.0);
    let alpha_max = (2.0 * mu * beta - 8.0 * c2 * c3 - 2.0 * mu * c4)
        / (8.0 * c1 * c2 * c3 + 4.0 * mu * c2 * c3 + beta * c1 * c1 - c1 * c1 * c4);
    assert!(close(t.alpha_max.unwrap(), alpha_max));
    assert!(close(t.alpha_sup.unwrap(), 2.0 * mu / (c1 * c1)));
    assert!(close(t.sigma_max.unwrap(), 1.0 / 16.0));
    let omega1 = 2.0 * (2.0 * alpha * mu - alpha * alpha * c1 * c1) / (2.0 + alpha * c1);
    let omega2 = beta - 2.0 * alpha * c2 * c3 - c4;
    let phi1 = 2.0 * alpha * c2;
    let phi2 = 2.0 * c3 * (2.0 + alpha * c1);
    assert!(close(t.omega1, omega1) && close(t.omega2, omega2));
    assert!(close(t.phi1, phi1) && close(t.phi2, phi2));
    let theta = (omega1 + omega2 - ((omega1 - omega2).powi(2) + 4.0 * phi1 * phi2).sqrt()) / 2.0;
    assert!(close(t.theta.unwrap(), theta));
    // (ω1 − Θ*)(ω2 − Θ*) = φ1φ2
    assert!(((omega1 - theta) * (omega2 - theta) - phi1 * phi2).abs() < 1e-9);
    let k_v = theta.min(theta / ((3.0 + s5) / 4.0)).min(5.0);
    assert!(close(t.k_v.unwrap(), k_v));
    let zeta = 2.0 * phi1 * c5 * (1.075f64.ln() - 0.05f64.ln()) / 10.0;
    assert!(close(t.zeta.unwrap(), zeta));

    assert!(t.admissible);
    // the corrected theorem holds, but checks every 0.01 are too slow for the sampled one
    assert!(!r.sampled.holds);
    assert_eq!(r.verdict.name(), "fails");
    assert_eq!(r.exit_code(), 1);
    let h_max = r.sampled.h_max.unwrap();
    assert!(h_max < 0.01 && h_max > 2e-4, "{h_max}");
    assert!(r
        .verdict_reasons
        .iter()
        .any(|w| w.contains("checks every 0.01 (file)") && w.contains("h_max")));
    let fast = bounds(
        &Problem::from_toml_str(&two_player_fast()).unwrap(),
        &BoundsOptions::default(),
    )
    .unwrap();
    assert!(fast.sampled.holds, "{:?}", fast.sampled.reason);
    assert_eq!(fast.sampled.check_period, 2e-4);
    assert_eq!(fast.sampled.h_max, Some(h_max));
    assert_eq!(fast.verdict.name(), "holds");
    assert_eq!(fast.exit_code(), 0);
    let margin = |name: &str| {
        t.conditions
            .iter()
            .find(|c| c.name == name)
            .unwrap()
            .margin
            .unwrap()
    };
    assert!(close(margin("beta > beta_min"), beta - beta_min));
    assert!(close(margin("alpha < alpha_max"), alpha_max - alpha));
    assert!(close(margin("sigma_1 <= sigma_max"), 1.0 / 16.0 - 0.01));
}

/// The corrected Theorem 1 (`theorem::corrected`, proofs/v2.md O14c) on the same case, σ = 0.01:
/// ν = 1/(‖L‖‖PH‖√(Nσ)) = 1/√0.02, c4 = 4‖L‖‖PH‖√(Nσ) = 4√0.02 = 2√2/5,
/// c5 = νN‖PH‖² = 1/(2√0.02) = 5/(2√2)·… = 2.5√2, σ_max = λ²/(16N‖L‖²‖PH‖²) = 1/32,
/// β_min = 4C2C3/(μ(λ − c4)), α_max = (2μβλ' − 8C2C3)/(8C1C2C3 + 4μC2C3 + βC1²λ'), λ' = 1 − c4.
#[test]
fn corrected_numbers_on_the_two_player_case() {
    let problem = Problem::from_toml_str(common::files::TWO_PLAYER).unwrap();
    let r = bounds(&problem, &BoundsOptions::default()).unwrap();
    let s5 = 5f64.sqrt();
    let s2 = 2f64.sqrt();
    let mu = 2.5 - 1.0 / s2;
    let (c1, c2, c3) = (3.0 * s2, 3.0, s2 * (3.0 + s5) / 4.0);
    let t = &r.corrected;
    assert_eq!(t.variant, "corrected");
    let c4 = 2.0 * s2 / 5.0;
    let c5 = 2.5 * s2;
    assert!(close(t.c1, c1) && close(t.c2, c2) && close(t.c3, c3));
    assert!(close(t.c4, c4), "{}", t.c4);
    assert!(close(t.c5, c5), "{}", t.c5);
    assert!(close(t.sigma_max.unwrap(), 1.0 / 32.0));
    let reduced = 1.0 - c4;
    let beta_min = 4.0 * c2 * c3 / (mu * reduced);
    assert!(close(t.beta_min.unwrap(), beta_min));
    let (alpha, beta) = (0.05, 100.0);
    let alpha_max = (2.0 * mu * beta * reduced - 8.0 * c2 * c3)
        / (8.0 * c1 * c2 * c3 + 4.0 * mu * c2 * c3 + beta * c1 * c1 * reduced);
    assert!(close(t.alpha_max.unwrap(), alpha_max));
    let omega1 = 2.0 * (2.0 * alpha * mu - alpha * alpha * c1 * c1) / (2.0 + alpha * c1);
    let omega2 = beta * reduced - 2.0 * alpha * c2 * c3;
    assert!(close(t.omega1, omega1) && close(t.omega2, omega2));
    let (phi1, phi2) = (2.0 * alpha * c2, 2.0 * c3 * (2.0 + alpha * c1));
    let theta = (omega1 + omega2 - ((omega1 - omega2).powi(2) + 4.0 * phi1 * phi2).sqrt()) / 2.0;
    assert!((t.theta.unwrap() - theta).abs() < 1e-10 * theta);
    let k_v = theta.min(theta / ((3.0 + s5) / 4.0)).min(5.0);
    assert!((t.k_v.unwrap() - k_v).abs() < 1e-10 * k_v);
    assert_eq!(
        nse_check::theorem::corrected::corrected_k_v(&r.parameters),
        t.k_v
    );
    let zeta = 2.0 * phi1 * beta * c5 * (1.075f64.ln() - 0.05f64.ln()) / 10.0;
    assert!(close(t.zeta.unwrap(), zeta));
    assert!(t.admissible && r.published.admissible);
    assert!(!t.notes.is_empty() && r.published.notes.is_empty());
    assert_eq!(r.verdict.name(), "fails"); // the check period, see above
    let fast = bounds(
        &Problem::from_toml_str(&two_player_fast()).unwrap(),
        &BoundsOptions::default(),
    )
    .unwrap();
    assert_eq!(fast.verdict.name(), "holds");
    // the verdict follows the corrected theorem: σ = 0.05 passes the printed σ ≤ 1/16 but not
    // the corrected σ < 1/32
    let text = common::files::TWO_PLAYER.replace("sigma = 0.01", "sigma = 0.05");
    let r = bounds(
        &Problem::from_toml_str(&text).unwrap(),
        &BoundsOptions::default(),
    )
    .unwrap();
    assert!(r.published.admissible);
    assert!(!r.corrected.admissible);
    assert_eq!(r.verdict.name(), "fails");
    assert_eq!(r.exit_code(), 1);
    assert!(r
        .verdict_reasons
        .iter()
        .any(|w| w.starts_with("sigma_i < sigma_max fails for player") && w.contains(" 1")));
}

#[test]
fn diagonal_strategy_on_the_two_player_case() {
    // the program for H_1: max t s.t. p1 − p2 ≥ t, 3 p2 − p1 ≥ t, p ≤ 1  →  p = (1, ½), t = ½.
    // Q_1 = H_1ᵀP + PH_1 = [[2, −3/2], [−3/2, 2]]: λ_min = ½ = Gershgorin bound.
    // P H_1 = [[1, −1], [−½, 1]]: ‖PH_1‖² = λ_max([[5/4, −3/2], [−3/2, 2]]) = (13/4 + √(9/16 + 9))/2.
    let problem = Problem::from_toml_str(common::files::TWO_PLAYER).unwrap();
    let options = BoundsOptions::new(PStrategy::Diagonal, 1e-3).unwrap();
    let r = bounds(&problem, &options).unwrap();
    let l = &r.lyapunov;
    assert_eq!(l.strategy, PStrategy::Diagonal);
    // the program's optimum in closed form (proofs/lemma1.md O3): exact to rounding
    assert!((l.lambda_min_q - 0.5).abs() < 1e-12, "{}", l.lambda_min_q);
    assert!((l.gershgorin_lower_bound_q - 0.5).abs() < 1e-12);
    assert!((l.norm_p - 1.0).abs() < 1e-12);
    assert!((l.lambda_min_p - 0.5).abs() < 1e-12);
    let norm_ph = ((13.0 / 4.0 + (9.0f64 / 16.0 + 9.0).sqrt()) / 2.0).sqrt();
    assert!(
        (l.norm_ph - norm_ph).abs() < 1e-6,
        "{} vs {norm_ph}",
        l.norm_ph
    );
    assert_eq!(l.relative_residual, 0.0);
}

#[test]
fn time_to_accuracy_follows_from_k_v_and_v0() {
    let problem = Problem::from_toml_str(&two_player_fast()).unwrap();
    let r = bounds(
        &problem,
        &BoundsOptions::new(PStrategy::Lyap, 1e-3).unwrap(),
    )
    .unwrap();
    let g = &r.guarantee;
    let t = &r.corrected;
    let v0 = g.v0.unwrap();
    let time = g.time.unwrap();
    // V_h(0) = φ2‖x0 − x*‖² + φ1 ε_y(0)ᵀPε_y(0) + ζ_h N δ0 with the sampled ζ_h
    let zeta = r.sampled.zeta.unwrap();
    assert!(zeta > 0.0);
    // by definition φ2 ε² e^{k_v(h) t} = V_h(0) at t_ε, with the sampled k_v(h)
    let k_v = r.sampled.k_v.unwrap();
    let reached = v0 * (-k_v * time).exp() / t.phi2;
    assert!((reached.sqrt() - 1e-3).abs() < 1e-12, "{reached}");
    // and a smaller ε takes longer; ε = 1e-320 is finite in logarithms
    let r2 = bounds(
        &problem,
        &BoundsOptions::new(PStrategy::Lyap, 1e-6).unwrap(),
    )
    .unwrap();
    assert!(r2.guarantee.time.unwrap() > time);
    let tiny = bounds(
        &problem,
        &BoundsOptions::new(PStrategy::Lyap, 1e-320).unwrap(),
    )
    .unwrap();
    let t_tiny = tiny.guarantee.time.unwrap();
    assert!(t_tiny.is_finite() && t_tiny > r2.guarantee.time.unwrap());
}

#[test]
fn the_papers_example_is_not_covered_by_the_published_theorem() {
    let problem =
        Problem::from_path(std::path::Path::new("examples/spectrum_access.toml")).unwrap();
    let r = bounds(&problem, &BoundsOptions::default()).unwrap();
    assert_eq!(r.verdict.name(), "fails");
    assert_eq!(r.exit_code(), 1);
    let t = &r.published;
    // β = 1.5 is far below β_min, so (alpha_b) admits no α and the reason says so
    assert!(t.beta_min.unwrap() > 100.0);
    assert!(t.alpha_max.is_none());
    assert!(t.null_reasons.contains_key("alpha_max"));
}

#[test]
fn mu_and_lipschitz_are_exact_on_the_example() {
    // τ = 1: F(x) = M x + b with M_ij = q_i (1 + [i = j]); row i of M has norm q_i √(4 + N − 1)
    let problem =
        Problem::from_path(std::path::Path::new("examples/spectrum_access.toml")).unwrap();
    let c = nse_check::game::game_constants(&problem.game);
    assert!(c.exact);
    let q = [1.1, 1.2, 1.3, 1.4, 1.5];
    for (l, qi) in c.lipschitz.iter().zip(q) {
        assert!((l - qi * 8f64.sqrt()).abs() < 1e-13, "{l}");
    }
    // μ = λ_min(sym M), checked without an eigensolver: sym(M) − (μ − δ)I has a Cholesky
    // factor and sym(M) − (μ + δ)I has none
    let n = 5;
    let sym = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            2.0 * q[i]
        } else {
            0.5 * (q[i] + q[j])
        }
    });
    let eye = nalgebra::DMatrix::<f64>::identity(n, n);
    let delta = 1e-10;
    assert!((&sym - &eye * (c.mu - delta)).cholesky().is_some());
    assert!((&sym - &eye * (c.mu + delta)).cholesky().is_none());
}
