//! Theorem 1 exactly as printed: (alpha_b), (beta_b), 0 < σ ≤ (N−1)/(2N‖L‖²), with
//! C1 = l̄√N, C2 = l̄, C3 = √N‖P‖, C4 = 2√(2(N−1))‖P(L⊗I_N+B_0)‖,
//! C5 = N√(2/(N−1))‖P(L⊗I_N+B_0)‖ and, from the proof, (eq: V_1_dot), (eq: V_2_dot), (Lyapunov)
//! and (eq: exp_convergence).
//!
//! These are the constants of the published proof, which `proofs/ERRATA.md` shows to be
//! unsound for large β; nse-check reports them labelled as such.

use super::{
    alpha_max_at, alpha_supremum, finite, lower_condition, upper_condition, Condition,
    TheoremInputs, TheoremReport,
};
use std::collections::BTreeMap;

/// The constants C1…C5 of Theorem 1 and (Lyapunov).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constants {
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
    pub c4: f64,
    pub c5: f64,
}

impl Constants {
    pub fn of(inp: &TheoremInputs) -> Self {
        let n = inp.players as f64;
        Constants {
            c1: inp.lipschitz_max * n.sqrt(),
            c2: inp.lipschitz_max,
            c3: n.sqrt() * inp.norm_p,
            c4: 2.0 * (2.0 * (n - 1.0)).sqrt() * inp.norm_ph,
            c5: n * (2.0 / (n - 1.0)).sqrt() * inp.norm_ph,
        }
    }
}

/// ω1 = 2(2αμ − α²C1²)/(2 + αC1) of (eq: V_1_dot).
pub fn omega1(c: &Constants, mu: f64, alpha: f64) -> f64 {
    2.0 * (2.0 * alpha * mu - alpha * alpha * c.c1 * c.c1) / (2.0 + alpha * c.c1)
}

/// ω2 = βλ − 2αC2C3 − C4 of (eq: V_2_dot).
pub fn omega2(c: &Constants, lambda: f64, alpha: f64, beta: f64) -> f64 {
    beta * lambda - 2.0 * alpha * c.c2 * c.c3 - c.c4
}

/// φ1 = 2αC2.
pub fn phi1(c: &Constants, alpha: f64) -> f64 {
    2.0 * alpha * c.c2
}

/// φ2 = 2C3(2 + αC1).
pub fn phi2(c: &Constants, alpha: f64) -> f64 {
    2.0 * c.c3 * (2.0 + alpha * c.c1)
}

/// Θ* = (ω1 + ω2 − √((ω1 − ω2)² + 4φ1φ2))/2, the smaller root of (ω1 − Θ)(ω2 − Θ) = φ1φ2.
/// Evaluated as 2(ω1ω2 − φ1φ2)/(ω1 + ω2 + √(…)) when ω1 + ω2 > 0 (the same number without the
/// cancellation of the printed form when ω1 ≪ ω2).
pub fn theta_star(omega1: f64, omega2: f64, phi1: f64, phi2: f64) -> f64 {
    let root = ((omega1 - omega2).powi(2) + 4.0 * phi1 * phi2).sqrt();
    if omega1 + omega2 > 0.0 {
        2.0 * (omega1 * omega2 - phi1 * phi2) / (omega1 + omega2 + root)
    } else {
        0.5 * (omega1 + omega2 - root)
    }
}

/// (beta_b): β > (4C2C3 + μC4)/(μλ).
pub fn beta_lower_bound(c: &Constants, mu: f64, lambda: f64) -> f64 {
    (4.0 * c.c2 * c.c3 + mu * c.c4) / (mu * lambda)
}

/// (alpha_b): α < (2μβλ − 8C2C3 − 2μC4)/(8C1C2C3 + 4μC2C3 + βC1²λ − C1²C4).
pub fn alpha_upper_bound(c: &Constants, mu: f64, lambda: f64, beta: f64) -> f64 {
    let numerator = 2.0 * mu * beta * lambda - 8.0 * c.c2 * c.c3 - 2.0 * mu * c.c4;
    let denominator =
        8.0 * c.c1 * c.c2 * c.c3 + 4.0 * mu * c.c2 * c.c3 + beta * c.c1 * c.c1 * lambda
            - c.c1 * c.c1 * c.c4;
    numerator / denominator
}

/// The σ bound: σ ≤ (N − 1)/(2N‖L‖²).
pub fn sigma_upper_bound(players: usize, laplacian_norm: f64) -> f64 {
    let n = players as f64;
    (n - 1.0) / (2.0 * n * laplacian_norm * laplacian_norm)
}

/// Theorem 1 as published, evaluated at the configured parameters.
pub fn published(inp: &TheoremInputs) -> TheoremReport {
    let c = Constants::of(inp);
    let (mu, lambda, alpha, beta) = (inp.mu, inp.lambda, inp.alpha, inp.beta);
    let mut reasons = BTreeMap::new();
    let usable = mu > 0.0 && lambda > 0.0;
    if mu <= 0.0 {
        reasons.insert(
            "beta_min".into(),
            format!(
                "Assumption 2 fails (μ = {} ≤ 0): (beta_b) divides by μ",
                crate::config::fmt_num(mu)
            ),
        );
    } else if lambda <= 0.0 {
        reasons.insert(
            "beta_min".into(),
            format!(
                "λ_min(Q) = {} ≤ 0: Lemma 1's Q is not positive definite",
                crate::config::fmt_num(lambda)
            ),
        );
    }
    let beta_min = if usable {
        finite(beta_lower_bound(&c, mu, lambda))
    } else {
        None
    };
    let alpha_max = alpha_max_at(beta, beta_min, "(alpha_b)", &mut reasons, || {
        alpha_upper_bound(&c, mu, lambda, beta)
    });
    let alpha_sup = alpha_supremum(mu, c.c1, &mut reasons);
    let sigma_max = finite(sigma_upper_bound(inp.players, inp.laplacian_norm));
    let o1 = omega1(&c, mu, alpha);
    let o2 = omega2(&c, lambda, alpha, beta);
    let p1 = phi1(&c, alpha);
    let p2 = phi2(&c, alpha);
    let theta_value = theta_star(o1, o2, p1, p2);
    let theta = if theta_value > 0.0 {
        finite(theta_value)
    } else {
        reasons.insert(
            "theta".into(),
            format!(
                "Θ* = {} ≤ 0 at the configured α, β: no decay is certified",
                crate::config::fmt_num(theta_value)
            ),
        );
        None
    };
    let k_v = theta.map(|t| t.min(t / inp.lambda_max_p).min(inp.eta / 2.0));
    if theta.is_none() {
        reasons.insert("k_v".into(), "Θ* ≤ 0".into());
    }
    let zeta = finite(2.0 * p1 * c.c5 * (inp.kappa.ln() - inp.a.ln()) / (inp.eta * inp.c_min));

    let mut conditions: Vec<Condition> = vec![
        lower_condition("mu > 0".into(), mu, Some(0.0)),
        lower_condition("beta > beta_min".into(), beta, beta_min),
        upper_condition("alpha < alpha_max".into(), alpha, alpha_max, true),
    ];
    for (i, &s) in inp.sigma.iter().enumerate() {
        conditions.push(upper_condition(
            format!("sigma_{} <= sigma_max", i + 1),
            s,
            sigma_max,
            false,
        ));
    }
    let admissible = conditions.iter().all(|k| k.holds);
    TheoremReport {
        variant: "published",
        c1: c.c1,
        c2: c.c2,
        c3: c.c3,
        c4: c.c4,
        c5: c.c5,
        lambda,
        beta_min,
        alpha_max,
        alpha_sup,
        sigma_max,
        omega1: o1,
        omega2: o2,
        phi1: p1,
        phi2: p2,
        theta,
        k_v,
        zeta,
        admissible,
        conditions,
        null_reasons: reasons,
        notes: Vec::new(),
    }
}
