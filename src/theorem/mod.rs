//! Theorem 1 (convergence) of the paper: the constants C1…C5, the Lyapunov weights φ1, φ2, ζ,
//! the rates ω1, ω2, Θ*, k_v, and the parameter bounds (alpha_b), (beta_b) and the σ bound,
//! as published ([`published`]) and corrected ([`corrected`], the sound version derived in
//! `proofs/`), each with a verdict for the configured α, β, σ_i.

pub mod corrected;
pub mod published;
pub mod sampled;

use serde::Serialize;
use std::collections::BTreeMap;

/// Everything Theorem 1 reads: the game constants, the Lyapunov pair and the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct TheoremInputs {
    /// N.
    pub players: usize,
    /// μ of Assumption 2.
    pub mu: f64,
    /// l̄ = max_i l_i (Assumption 1).
    pub lipschitz_max: f64,
    /// λ = λ_min(Q).
    pub lambda: f64,
    /// ‖P‖.
    pub norm_p: f64,
    /// λ_M(P).
    pub lambda_max_p: f64,
    /// ‖P (L ⊗ I_N + B_0)‖.
    pub norm_ph: f64,
    /// ‖L‖.
    pub laplacian_norm: f64,
    pub alpha: f64,
    pub beta: f64,
    /// σ_i per player.
    pub sigma: Vec<f64>,
    pub eta: f64,
    pub kappa: f64,
    pub a: f64,
    /// min_i c_i.
    pub c_min: f64,
}

impl TheoremInputs {
    /// The inputs at the algorithm's parameters, from Lemma 1's pair and the game constants.
    pub fn assemble(
        lyapunov: &crate::lyapunov::LyapunovSummary,
        game: &crate::game::GameConstants,
        laplacian_norm: f64,
        parameters: &Parameters,
    ) -> Self {
        TheoremInputs {
            players: parameters.players,
            mu: game.mu,
            lipschitz_max: game.lipschitz_max,
            lambda: lyapunov.lambda_min_q,
            norm_p: lyapunov.norm_p,
            lambda_max_p: lyapunov.lambda_max_p,
            norm_ph: lyapunov.norm_ph,
            laplacian_norm,
            alpha: parameters.alpha,
            beta: parameters.beta,
            sigma: parameters.sigma.to_vec(),
            eta: parameters.eta,
            kappa: parameters.kappa,
            a: parameters.a,
            c_min: parameters.c.iter().cloned().fold(f64::INFINITY, f64::min),
        }
    }

    /// σ = max_i σ_i.
    pub fn sigma_max(&self) -> f64 {
        self.sigma.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The algorithm's parameters Theorem 1 reads (as configured in `[algorithm]`).
#[derive(Debug, Clone, Copy)]
pub struct Parameters<'a> {
    /// N.
    pub players: usize,
    pub alpha: f64,
    pub beta: f64,
    /// σ_i per player.
    pub sigma: &'a [f64],
    pub eta: f64,
    pub kappa: f64,
    pub a: f64,
    /// c_i per player.
    pub c: &'a [f64],
}

/// One hypothesis of the theorem checked at the configured parameters.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Condition {
    /// e.g. `beta > beta_min`, `sigma_3 <= sigma_max`.
    pub name: String,
    pub holds: bool,
    /// Signed distance to the bound, positive when the condition holds (`null` when the bound
    /// does not exist).
    pub margin: Option<f64>,
    /// The configured value.
    pub value: f64,
    /// The bound it is compared with (`null` when it does not exist).
    pub bound: Option<f64>,
}

/// Theorem 1's numbers at the configured parameters; the same shape for every variant of the
/// theorem (published, corrected).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct TheoremReport {
    /// `published` or `corrected`.
    pub variant: &'static str,
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
    pub c4: f64,
    pub c5: f64,
    pub lambda: f64,
    /// Lower bound (beta_b) on β.
    pub beta_min: Option<f64>,
    /// Upper bound (alpha_b) on α at the configured β.
    pub alpha_max: Option<f64>,
    /// sup over β of the α bound (approached as β → ∞, never attained).
    pub alpha_sup: Option<f64>,
    /// Upper bound on σ = max_i σ_i.
    pub sigma_max: Option<f64>,
    pub omega1: f64,
    pub omega2: f64,
    pub phi1: f64,
    pub phi2: f64,
    /// Θ* = (ω1 + ω2 − √((ω1 − ω2)² + 4 φ1 φ2)) / 2 when it is positive.
    pub theta: Option<f64>,
    /// k_v = min{Θ*, Θ*/λ_M(P), η/2} when Θ* > 0.
    pub k_v: Option<f64>,
    /// ζ = 2 φ1 C5 (ln κ − ln a) / (η min_i c_i).
    pub zeta: Option<f64>,
    /// Every condition holds.
    pub admissible: bool,
    pub conditions: Vec<Condition>,
    /// Why a number above is `null`.
    pub null_reasons: BTreeMap<String, String>,
    /// One line per condition or constant that differs from the published theorem (empty, and
    /// omitted from JSON, for the published variant).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// Theorem 1 both ways at the same inputs: the corrected theorem is the one checked (verdicts,
/// envelopes), the published one is reported beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Theorems {
    pub corrected: TheoremReport,
    pub published: TheoremReport,
    /// The inputs both were evaluated at, for the sampled theorem of [`sampled`].
    pub inputs: TheoremInputs,
    /// An upper bound of ‖H‖ ([`crate::network::Digraph::estimate_matrix_norm`]).
    pub norm_h: f64,
}

impl Theorems {
    pub fn at(inputs: &TheoremInputs, norm_h: f64) -> Self {
        Theorems {
            corrected: corrected::corrected(inputs),
            published: published::published(inputs),
            inputs: inputs.clone(),
            norm_h,
        }
    }

    /// The sampled theorem ([`sampled::sampled`]) for `law` with checks every `check_period`.
    pub fn sampled(
        &self,
        law: sampled::CheckedLaw,
        check: sampled::CheckPeriod,
    ) -> sampled::SampledReport {
        sampled::sampled(
            &self.inputs,
            &sampled::SampledInputs {
                norm_h: self.norm_h,
                law,
            },
            check,
        )
    }
}

/// The α bound at the configured β, which exists only when β > β_min (else the reason).
pub(crate) fn alpha_max_at(
    beta: f64,
    beta_min: Option<f64>,
    label: &str,
    reasons: &mut BTreeMap<String, String>,
    bound: impl FnOnce() -> f64,
) -> Option<f64> {
    match beta_min {
        Some(bm) if beta > bm => finite(bound()),
        Some(bm) => {
            reasons.insert(
                "alpha_max".into(),
                format!(
                    "β = {} ≤ β_min = {}: {label} admits no α > 0",
                    crate::config::fmt_num(beta),
                    crate::config::fmt_num(bm)
                ),
            );
            None
        }
        None => {
            reasons.insert("alpha_max".into(), "β_min does not exist".into());
            None
        }
    }
}

/// sup over β of the α bound, 2μ/C1² (ω1 > 0 needs α < 2μ/C1²; both variants share ω1).
pub(crate) fn alpha_supremum(
    mu: f64,
    c1: f64,
    reasons: &mut BTreeMap<String, String>,
) -> Option<f64> {
    if mu > 0.0 && c1 > 0.0 {
        finite(2.0 * mu / (c1 * c1))
    } else {
        reasons.insert(
            "alpha_sup".into(),
            "needs μ > 0 and l̄ > 0 (the bound is 2μ/C1²)".into(),
        );
        None
    }
}

/// `Some(v)` when v is finite.
pub(crate) fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// A condition `value < bound` (strict) or `value <= bound`.
pub(crate) fn upper_condition(
    name: String,
    value: f64,
    bound: Option<f64>,
    strict: bool,
) -> Condition {
    let holds = match bound {
        Some(b) if strict => value < b,
        Some(b) => value <= b,
        None => false,
    };
    Condition {
        name,
        holds,
        margin: bound.map(|b| b - value),
        value,
        bound,
    }
}

/// A condition `value > bound`.
pub(crate) fn lower_condition(name: String, value: f64, bound: Option<f64>) -> Condition {
    Condition {
        holds: bound.is_some_and(|b| value > b),
        margin: bound.map(|b| value - b),
        name,
        value,
        bound,
    }
}

/// V = φ2 V1 + φ1 V2 + ζ Σ_i δ_i of (Lyapunov).
pub fn lyapunov_value(report: &TheoremReport, v1: f64, v2: f64, delta_sum: f64) -> Option<f64> {
    report
        .zeta
        .map(|zeta| report.phi2 * v1 + report.phi1 * v2 + zeta * delta_sum)
}

/// The time after which (eq: exp_convergence) guarantees ‖x(t) − x*‖ ≤ ε: from
/// φ2‖ε_x‖² ≤ V(t) ≤ V(0) e^{−k_v t}, t_ε = max(0, ln(V(0)/(φ2 ε²)) / k_v), computed in
/// logarithms (ε = 1e-320 has a finite ln); `None` when it is not finite.
pub fn time_to_accuracy(k_v: f64, phi2: f64, v0: f64, epsilon: f64) -> Option<f64> {
    let t = ((v0.ln() - phi2.ln() - 2.0 * epsilon.ln()) / k_v).max(0.0);
    t.is_finite().then_some(t)
}
