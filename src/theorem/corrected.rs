//! Theorem 1 corrected: the sound version of the published theorem, derived step by step in
//! `proofs/` (obligations O14c, O16c, O17c) and motivated in `proofs/ERRATA.md` (E1).
//!
//! The published proof drops the factor β of the cross term 2β ε_yᵀ P H (1⊗e_x − e_y) of
//! (V2_11) when it applies the Young's inequalities (ex), (ey). Keeping it, and choosing the
//! Young weight ν to minimise the ‖ε_y‖² coefficient of (ex) + (ey) + (V2_12) at the configured
//! σ = max_i σ_i, (eq: V_2_dot) becomes
//!
//!   V̇2 ≤ −ω2 ‖ε_y‖² + φ2 ‖ε_x‖‖ε_y‖ + β c5 Σ_i (δ_i/c_i)(ln κ − ln ξ_i),
//!
//! with H = L ⊗ I_N + B_0,
//!   ν  = 1/(‖L‖ ‖PH‖ √(Nσ)),
//!   c4 = 2/ν + 2νNσ‖L‖²‖PH‖² = 4 ‖L‖ ‖PH‖ √(Nσ),
//!   c5 = ν N ‖PH‖² = √N ‖PH‖ / (‖L‖ √σ),
//!   ω2 = β(λ − c4) − 2αC2C3.
//! ω1, φ1, φ2, Θ* and k_v keep their published formulas. ω1ω2 > φ1φ2 (the α² terms still
//! cancel) gives, with λ' = λ − c4 > 0,
//!   β > 4C2C3/(μλ'),   0 < α < (2μβλ' − 8C2C3)/(8C1C2C3 + 4μC2C3 + βC1²λ'),
//! and λ' > 0 is the σ bound σ < λ²/(16N‖L‖²‖PH‖²), which implies the published
//! σ ≤ (N−1)/(2N‖L‖²) used in (V2_12) because λ ≤ 2‖PH‖.

use super::published::{omega1, phi1, phi2, theta_star, Constants};
use super::{
    alpha_max_at, alpha_supremum, finite, lower_condition, upper_condition, Condition,
    TheoremInputs, TheoremReport,
};
use std::collections::BTreeMap;

/// The constants of the corrected (eq: V_2_dot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrectedConstants {
    /// C1 = l̄√N, as published.
    pub c1: f64,
    /// C2 = l̄, as published.
    pub c2: f64,
    /// C3 = √N‖P‖, as published.
    pub c3: f64,
    /// c4 = 4‖L‖‖PH‖√(Nσ): the ‖ε_y‖² coefficient (divided by β) of (ex) + (ey) + (V2_12).
    pub c4: f64,
    /// c5 = νN‖PH‖²: the coefficient (divided by β) of Σ_i (δ_i/c_i)(ln κ − ln ξ_i).
    pub c5: f64,
    /// The Young weight ν = 1/(‖L‖‖PH‖√(Nσ)) of (ex) and (ey).
    pub nu: f64,
}

impl CorrectedConstants {
    /// The constants at σ = max_i σ_i.
    pub fn of(inp: &TheoremInputs) -> Self {
        Self::at_sigma(inp, inp.sigma_max())
    }

    /// The constants at a given σ (the bound (V2_12) uses σ = max_i σ_i).
    pub fn at_sigma(inp: &TheoremInputs, sigma: f64) -> Self {
        let published = Constants::of(inp);
        let n = inp.players as f64;
        let scale = inp.laplacian_norm * inp.norm_ph * (n * sigma).sqrt();
        let nu = 1.0 / scale;
        CorrectedConstants {
            c1: published.c1,
            c2: published.c2,
            c3: published.c3,
            c4: 4.0 * scale,
            c5: nu * n * inp.norm_ph * inp.norm_ph,
            nu,
        }
    }

    fn as_published(&self) -> Constants {
        Constants {
            c1: self.c1,
            c2: self.c2,
            c3: self.c3,
            c4: self.c4,
            c5: self.c5,
        }
    }
}

/// ω2 = β(λ − c4) − 2αC2C3 of the corrected (eq: V_2_dot).
pub fn omega2(c: &CorrectedConstants, lambda: f64, alpha: f64, beta: f64) -> f64 {
    beta * (lambda - c.c4) - 2.0 * alpha * c.c2 * c.c3
}

/// The corrected (beta_b): β > 4C2C3/(μ(λ − c4)), meaningful when λ > c4.
pub fn beta_lower_bound(c: &CorrectedConstants, mu: f64, lambda: f64) -> f64 {
    4.0 * c.c2 * c.c3 / (mu * (lambda - c.c4))
}

/// The corrected (alpha_b): α < (2μβλ' − 8C2C3)/(8C1C2C3 + 4μC2C3 + βC1²λ'), λ' = λ − c4.
pub fn alpha_upper_bound(c: &CorrectedConstants, mu: f64, lambda: f64, beta: f64) -> f64 {
    let reduced = lambda - c.c4;
    let numerator = 2.0 * mu * beta * reduced - 8.0 * c.c2 * c.c3;
    let denominator =
        8.0 * c.c1 * c.c2 * c.c3 + 4.0 * mu * c.c2 * c.c3 + beta * c.c1 * c.c1 * reduced;
    numerator / denominator
}

/// The corrected σ bound: σ < λ²/(16N‖L‖²‖PH‖²), i.e. λ > c4 (strict).
pub fn sigma_upper_bound(players: usize, laplacian_norm: f64, lambda: f64, norm_ph: f64) -> f64 {
    let n = players as f64;
    lambda * lambda / (16.0 * n * laplacian_norm.powi(2) * norm_ph.powi(2))
}

/// ζ = 2φ1βc5(ln κ − ln a)/(η min_i c_i) of the corrected (Lyapunov).
pub fn zeta(c: &CorrectedConstants, phi1: f64, beta: f64, inp: &TheoremInputs) -> f64 {
    2.0 * phi1 * beta * c.c5 * (inp.kappa.ln() - inp.a.ln()) / (inp.eta * inp.c_min)
}

/// k_v = min{Θ*, Θ*/λ_M(P), η/2} of the corrected theorem, when Θ* > 0 and every condition of
/// the corrected theorem holds (`None` otherwise): the rate of V(t) ≤ V(0) e^{−k_v t} that the
/// simulator's envelope check uses.
pub fn corrected_k_v(inp: &TheoremInputs) -> Option<f64> {
    let report = corrected(inp);
    if report.admissible {
        report.k_v
    } else {
        None
    }
}

/// The corrected Theorem 2 inter-event bound: if player i triggers at t_{k+1} after t_k, then
/// by the corrected (upb) (the threshold is δ_i(t)/c_i · ln κ with δ_i(t) = δ_i(0)e^{−ηt}) and
/// (lob) (‖event error‖² ≤ 2Z0²(t − t_k)²),
///
///   t_{k+1} − t_k ≥ √(δ_i(0) ln κ / (2c_i)) · e^{−η t_{k+1}/2} / Z0,
///
/// where Z0 bounds |ẋ_i| and ‖ẏ_i‖ on [t_k, t_{k+1}] (deriv_bound).
pub fn inter_event_lower_bound(
    delta0: f64,
    c_i: f64,
    kappa: f64,
    eta: f64,
    z0: f64,
    t_next: f64,
) -> f64 {
    (delta0 * kappa.ln() / (2.0 * c_i)).sqrt() * (-0.5 * eta * t_next).exp() / z0
}

/// The corrected h0 of Theorem 2's proof: h0 = √(δ_i(0) ln κ / c_i) e^{−ηT/2} / (2√2 Z0), so that
/// 2h0 is [`inter_event_lower_bound`] at t_{k+1} = T.
pub fn zeno_h0(delta0: f64, c_i: f64, kappa: f64, eta: f64, z0: f64, horizon: f64) -> f64 {
    (delta0 * kappa.ln() / c_i).sqrt() * (-0.5 * eta * horizon).exp() / (2.0 * 2f64.sqrt() * z0)
}

/// Theorem 1 corrected, evaluated at the configured parameters.
pub fn corrected(inp: &TheoremInputs) -> TheoremReport {
    let c = CorrectedConstants::of(inp);
    let (mu, lambda, alpha, beta) = (inp.mu, inp.lambda, inp.alpha, inp.beta);
    let mut reasons = BTreeMap::new();
    let sigma_max = finite(sigma_upper_bound(
        inp.players,
        inp.laplacian_norm,
        lambda,
        inp.norm_ph,
    ))
    .filter(|&s| s > 0.0);
    if sigma_max.is_none() {
        reasons.insert(
            "sigma_max".into(),
            "needs λ > 0, ‖L‖ > 0 and ‖PH‖ > 0 (the bound is λ²/(16N‖L‖²‖PH‖²))".into(),
        );
    }
    let reduced = lambda - c.c4;
    let beta_min = if mu <= 0.0 {
        reasons.insert(
            "beta_min".into(),
            format!(
                "Assumption 2 fails (μ = {} ≤ 0): the β bound divides by μ",
                crate::config::fmt_num(mu)
            ),
        );
        None
    } else if reduced.is_nan() || reduced <= 0.0 {
        reasons.insert(
            "beta_min".into(),
            format!(
                "λ = {} ≤ c4 = 4‖L‖‖PH‖√(Nσ) = {}: ω2 = β(λ − c4) − 2αC2C3 < 0 for \
                 every β (σ too large)",
                crate::config::fmt_num(lambda),
                crate::config::fmt_num(c.c4)
            ),
        );
        None
    } else {
        finite(beta_lower_bound(&c, mu, lambda))
    };
    let alpha_max = alpha_max_at(beta, beta_min, "the α bound", &mut reasons, || {
        alpha_upper_bound(&c, mu, lambda, beta)
    });
    let alpha_sup = alpha_supremum(mu, c.c1, &mut reasons);
    let pc = c.as_published();
    let o1 = omega1(&pc, mu, alpha);
    let o2 = omega2(&c, lambda, alpha, beta);
    let p1 = phi1(&pc, alpha);
    let p2 = phi2(&pc, alpha);
    let theta_value = theta_star(o1, o2, p1, p2);
    let theta = if theta_value > 0.0 {
        finite(theta_value)
    } else {
        reasons.insert(
            "theta".into(),
            format!(
                "Θ* = {} ≤ 0 at the configured α, β, σ: no decay is certified",
                crate::config::fmt_num(theta_value)
            ),
        );
        None
    };
    let k_v = theta.map(|t| t.min(t / inp.lambda_max_p).min(inp.eta / 2.0));
    if theta.is_none() {
        reasons.insert("k_v".into(), "Θ* ≤ 0".into());
    }
    let zeta = finite(zeta(&c, p1, beta, inp));
    if zeta.is_none() {
        reasons.insert(
            "zeta".into(),
            "c5 = νN‖PH‖² is not finite (‖L‖‖PH‖√(Nσ) = 0)".into(),
        );
    }

    let mut conditions: Vec<Condition> = vec![lower_condition("mu > 0".into(), mu, Some(0.0))];
    for (i, &s) in inp.sigma.iter().enumerate() {
        conditions.push(upper_condition(
            format!("sigma_{} < sigma_max", i + 1),
            s,
            sigma_max,
            true,
        ));
    }
    conditions.push(lower_condition("beta > beta_min".into(), beta, beta_min));
    conditions.push(upper_condition(
        "alpha < alpha_max".into(),
        alpha,
        alpha_max,
        true,
    ));
    let admissible = conditions.iter().all(|k| k.holds);
    let notes = vec![
        "omega2 = β(λ − c4) − 2αC2C3: (V2_11)'s cross term keeps its factor β (printed: \
         βλ − 2αC2C3 − C4); proofs/ERRATA.md E1"
            .to_string(),
        format!(
            "c4 = 4‖L‖‖PH‖√(Nσ) from (ex)+(ey)+(V2_12) with ν = 1/(‖L‖‖PH‖√(Nσ)) = {} \
             (printed C4 = 2√(2(N−1))‖PH‖ ≥ λ would leave β(λ − C4) < 0)",
            crate::config::fmt_num(c.nu)
        ),
        "c5 = νN‖PH‖² (printed N√(2/(N−1))‖PH‖, the same formula at the printed ν); it enters \
         V̇2 multiplied by β"
            .to_string(),
        "sigma_i < λ²/(16N‖L‖²‖PH‖²), i.e. λ > c4 (printed σ ≤ (N−1)/(2N‖L‖²), which this \
         implies since λ ≤ 2‖PH‖)"
            .to_string(),
        "beta > 4C2C3/(μ(λ − c4)) (printed (beta_b): (4C2C3 + μC4)/(μλ))".to_string(),
        "alpha < (2μβ(λ−c4) − 8C2C3)/(8C1C2C3 + 4μC2C3 + βC1²(λ−c4)) (printed (alpha_b) with \
         βλ − C4 in place of β(λ − c4))"
            .to_string(),
        "zeta = 2φ1βc5(ln κ − ln a)/(η min_i c_i) (printed without β)".to_string(),
    ];
    TheoremReport {
        variant: "corrected",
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
        notes,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A 2-player instance whose corrected constants are computed by hand.
    ///
    /// Digraph: 1 ↔ 2 with weight 1, so L = [[1, −1], [−1, 1]], ‖L‖ = 2. Block j of H is
    /// L + diag(a_·j): H_1 = [[1, −1], [−1, 2]], H_2 = [[2, −1], [−1, 1]]. Take P = I (not the
    /// Lyapunov solution, but any P ≻ 0 with Q = HᵀP + PH ≻ 0 is admissible in Lemma 1):
    /// Q_j = 2H_j with eigenvalues 3 ± √5, so λ = 3 − √5; ‖P‖ = 1; ‖PH‖ = ‖H_j‖ = (3 + √5)/2.
    /// Game: l̄ = 1, μ = 1/2.
    pub(crate) fn two_player(sigma: f64, alpha: f64, beta: f64) -> TheoremInputs {
        let s5 = 5f64.sqrt();
        TheoremInputs {
            players: 2,
            mu: 0.5,
            lipschitz_max: 1.0,
            lambda: 3.0 - s5,
            norm_p: 1.0,
            lambda_max_p: 1.0,
            norm_ph: (3.0 + s5) / 2.0,
            laplacian_norm: 2.0,
            alpha,
            beta,
            sigma: vec![sigma, sigma],
            eta: 1.0,
            kappa: 2.0,
            a: 0.5,
            c_min: 1.0,
        }
    }

    #[test]
    fn two_player_constants_by_hand() {
        let s5 = 5f64.sqrt();
        let (lam, ph) = (3.0 - s5, (3.0 + s5) / 2.0);
        // σ_max = λ²/(16·N·‖L‖²·‖PH‖²) = (λ/‖PH‖)²/128 and
        // λ/‖PH‖ = 2(3−√5)/(3+√5) = (3−√5)²/2 = 7 − 3√5, so σ_max = (7 − 3√5)²/128.
        let sigma_max = (7.0 - 3.0 * s5).powi(2) / 128.0;
        assert!(
            (sigma_upper_bound(2, 2.0, lam, ph) - sigma_max).abs() < 1e-15,
            "{}",
            sigma_upper_bound(2, 2.0, lam, ph)
        );
        // at σ = σ_max/4: √(Nσ) = √(2σ_max)/2, c4 = 4·2·‖PH‖·√(2σ_max)/2 = λ/2 exactly
        let sigma = sigma_max / 4.0;
        let inp = two_player(sigma, 0.01, 100.0);
        let c = CorrectedConstants::of(&inp);
        assert!((c.c4 - lam / 2.0).abs() < 1e-14, "c4 = {}", c.c4);
        assert!((c.c1 - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(c.c2, 1.0);
        assert!((c.c3 - 2f64.sqrt()).abs() < 1e-15);
        // ν = 1/(‖L‖‖PH‖√(Nσ)) = 4/c4 = 8/λ; c5 = νN‖PH‖² = 16‖PH‖²/λ
        assert!((c.nu - 8.0 / lam).abs() < 1e-12 * c.nu);
        assert!((c.c5 - 16.0 * ph * ph / lam).abs() < 1e-12 * c.c5);
        // β_min = 4C2C3/(μ(λ − c4)) = 4√2/(½·λ/2) = 16√2/λ
        let bmin = beta_lower_bound(&c, 0.5, lam);
        assert!((bmin - 16.0 * 2f64.sqrt() / lam).abs() < 1e-12 * bmin);
        // α_max at β = 100: (2μβλ' − 8C2C3)/(8C1C2C3 + 4μC2C3 + βC1²λ') with λ' = λ/2,
        // C1C2C3 = 2, C2C3 = √2, C1² = 2: (50λ − 8√2)/(16 + 2√2 + 100λ)
        let amax = alpha_upper_bound(&c, 0.5, lam, 100.0);
        let by_hand = (50.0 * lam - 8.0 * 2f64.sqrt()) / (16.0 + 2.0 * 2f64.sqrt() + 100.0 * lam);
        assert!((amax - by_hand).abs() < 1e-14, "{amax} vs {by_hand}");
        // ω2 = β λ/2 − 2α√2 at α = 0.01, β = 100
        let o2 = omega2(&c, lam, 0.01, 100.0);
        assert!((o2 - (50.0 * lam - 0.02 * 2f64.sqrt())).abs() < 1e-12);
        let r = corrected(&inp);
        assert_eq!(r.variant, "corrected");
        assert!(r.admissible, "{:?}", r.conditions);
        assert!(r.theta.is_some_and(|t| t > 0.0));
        assert_eq!(r.k_v, corrected_k_v(&inp));
        // ζ = 2φ1βc5(ln κ − ln a)/(η c_min) = 2·0.02·100·c5·ln 4
        let z = 2.0 * 0.02 * 100.0 * c.c5 * 4f64.ln();
        assert!((r.zeta.unwrap() - z).abs() < 1e-12 * z);
    }

    #[test]
    fn sigma_above_the_corrected_bound_is_not_admissible() {
        let s5 = 5f64.sqrt();
        let sigma_max = (7.0 - 3.0 * s5).powi(2) / 128.0;
        let r = corrected(&two_player(sigma_max * 1.01, 0.01, 1e6));
        assert!(!r.admissible);
        assert!(r.beta_min.is_none());
        assert!(r.null_reasons.contains_key("beta_min"));
        assert_eq!(
            corrected_k_v(&two_player(sigma_max * 1.01, 0.01, 1e6)),
            None
        );
    }

    #[test]
    fn zeno_bound_is_twice_h0_at_the_horizon() {
        let b = inter_event_lower_bound(2.0, 0.5, 1.5, 0.3, 4.0, 7.0);
        let h0 = zeno_h0(2.0, 0.5, 1.5, 0.3, 4.0, 7.0);
        assert!((b - 2.0 * h0).abs() < 1e-15 * b);
        // by hand: √(2·ln 1.5/(2·0.5)) e^{−1.05}/4
        let by_hand = (2.0 * 1.5f64.ln()).sqrt() * (-1.05f64).exp() / 4.0;
        assert!((b - by_hand).abs() < 1e-15);
    }
}
