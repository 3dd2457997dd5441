//! Theorem 1 for triggers checked every h (`proofs/sampled.md`, obligations S1–S9).
//!
//! A deployed player evaluates (ET_law) only at the checks t_k = k h. Between checks x̂ and ŷ are
//! held, so the event errors e = (e_x, e_y) = (x̂ − x, ŷ − y) drift, and at a check every player
//! decides on the state *before* anyone broadcasts. The corrected Theorem 1 assumes continuous
//! monitoring and says nothing about this system. This module proves decay for it with a
//! timer-dependent Lyapunov function of the hybrid system (state z = (ε_x, ε_y), e, δ; timer
//! s = t − t_k ∈ [0, h]):
//!
//!   W = φ2‖ε_x‖² + φ1 ε_yᵀPε_y + ψ(s)‖ε_y‖² + π(s)‖e‖² + ρ(s) Σ_i δ_i,
//!   π(s) = a (h − (1 − r_e) s),   ψ(s) = a r_ε s,   ρ(s) = a c_T (1/(η − γ) + s),
//!
//! with φ1, φ2 of the paper's (Lyapunov), a > 0 and θ > 0 free, r_ε = σ‖L‖²(1 + θ),
//! r_e = σ‖L‖²(1 + 1/θ), c_T = (ln κ − ln a_ξ)/min_i c_i (a_ξ is the paper's lower end a of
//! ξ_i). With X = ‖ε_x‖, Y = ‖ε_y‖, E = ‖e‖:
//!
//! - **flow** (S3–S6): Ẇ + γW ≤ (X, Y, E) M(s) (X, Y, E)ᵀ with the 3×3 matrix of
//!   `flow_matrix`, whose entries are affine in s; M(s) ⪯ 0 on [0, h] iff M(0) ⪯ 0 and
//!   M(h) ⪯ 0 (S7);
//! - **jump** (S8): at a check, W⁺ ≤ W⁻, because a player that does not broadcast satisfied
//!   (no_trigger_con) with the pre-update consensus term, so ‖e⁺‖² ≤ r_ε Y² + r_e ‖e⁻‖² +
//!   c_T Σ_i δ_i, which π, ψ and ρ are built to pay for;
//! - **conclusion** (S9): V_h(t) ≤ V_h(0) e^{−γt} for V_h = φ2‖ε_x‖² + φ1 ε_yᵀPε_y + ζ_h Σ_i δ_i,
//!   ζ_h = ρ(0) = a c_T/(η − γ) (everybody broadcasts at t = 0, so W(0) = V_h(0)).
//!
//! The periodic law (every player broadcasts at every check, or every `period`) resets e to 0
//! at each of its broadcasts: the same matrix with r_ε = r_e = c_T = 0.
//!
//! For a given h the search minimises the largest eigenvalue of M(0) and M(h) over a
//! (convex in a: M is affine in a) and θ; k_v(h) is the largest γ that passes (monotone in γ:
//! γ only adds to the diagonal), and h_max the largest h (monotone in h: every entry of the
//! Metzler matrix M is non-decreasing in h). Every reported number is a point that was tested.

use super::published::{omega1, phi1, phi2, Constants};
use super::TheoremInputs;
use nalgebra::Matrix3;
use serde::Serialize;
use std::collections::BTreeMap;

mod search;

use search::{best_rate, h_max};

/// How the players decide at a check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum CheckedLaw {
    /// (ET_law) evaluated at every check (stochastic, or deterministic with ξ_i ≡ 1).
    EventTriggered,
    /// Every player broadcasts at the first check at or after `period` since its last broadcast
    /// (`null`: at every check), so every ⌈period/h⌉·h.
    Periodic { period: Option<f64> },
}

impl CheckedLaw {
    /// The interval between the resets of e: h for the event law (it may reset at any check),
    /// ⌈period/h⌉·h for the periodic law (the slack 1e-9 is the simulator's).
    pub fn interval(&self, check_period: f64) -> f64 {
        match *self {
            CheckedLaw::EventTriggered | CheckedLaw::Periodic { period: None } => check_period,
            CheckedLaw::Periodic { period: Some(p) } => {
                ((p / check_period) * (1.0 - 1e-9)).ceil().max(1.0) * check_period
            }
        }
    }
}

/// Where the check period comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CheckPeriod {
    /// `[simulation] check_period` of the file.
    File(f64),
    /// Not in the file: the documented default, as it is (what `bounds` audits: a verdict is
    /// never given for a check period the user did not write or read in the README).
    Default(f64),
    /// Not in the file: `default`, shortened to h_max/2 when the sampled theorem needs it (event
    /// law and periodic law at every check), and then to a divisor of `horizon` (what the
    /// simulator runs, saying so).
    Adapted { default: f64, horizon: f64 },
}

/// The check period used when the file gives none: `default`, or h_max/2 when that is shorter,
/// rounded down so that a whole number of checks fills `horizon`.
pub fn default_check_period(default: f64, h_max: Option<f64>, horizon: f64) -> (f64, &'static str) {
    match h_max {
        Some(hm) if hm / 2.0 < default => {
            let checks = (horizon / (hm / 2.0)).ceil().max(1.0);
            (horizon / checks, "default_shortened_to_h_max_over_2")
        }
        _ => (default, "default"),
    }
}

/// What the sampled theorem reads beside [`TheoremInputs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledInputs {
    /// An upper bound of ‖H‖ = ‖L ⊗ I_N + B_0‖ = max_j ‖H_j‖.
    pub norm_h: f64,
    pub law: CheckedLaw,
}

/// A point (γ, a, θ) at which M(0) ⪯ 0 and M(h) ⪯ 0 were checked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SampledCertificate {
    /// The check period h (for the periodic law, its broadcast interval).
    pub h: f64,
    /// The decay rate γ of V_h.
    pub gamma: f64,
    /// The weight a of π(s), ψ(s), ρ(s).
    pub a: f64,
    /// The Young weight θ of the jump bound (1 for the periodic law, where it plays no part).
    pub theta: f64,
    /// ζ_h = ρ(0): the δ weight of V_h = φ2 V1 + φ1 V2 + ζ_h Σ_i δ_i.
    pub zeta: f64,
    /// max(λ_max(M(0)), λ_max(M(h))), negative.
    pub lambda_max: f64,
}

/// The constants the flow matrix is built from.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    n: f64,
    alpha: f64,
    beta: f64,
    lambda: f64,
    lambda_max_p: f64,
    norm_h: f64,
    norm_ph: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    omega1: f64,
    phi1: f64,
    phi2: f64,
    eta: f64,
    /// σ‖L‖² (0 for the periodic law).
    sigma_l2: f64,
    /// c_T = (ln κ − ln a)/min_i c_i (0 for the periodic law).
    c_t: f64,
}

impl Coefficients {
    fn of(inp: &TheoremInputs, s: &SampledInputs) -> Self {
        let k = Constants::of(inp);
        let periodic = matches!(s.law, CheckedLaw::Periodic { .. });
        Coefficients {
            n: inp.players as f64,
            alpha: inp.alpha,
            beta: inp.beta,
            lambda: inp.lambda,
            lambda_max_p: inp.lambda_max_p,
            norm_h: s.norm_h,
            norm_ph: inp.norm_ph,
            c1: k.c1,
            c2: k.c2,
            c3: k.c3,
            omega1: omega1(&k, inp.mu, inp.alpha),
            phi1: phi1(&k, inp.alpha),
            phi2: phi2(&k, inp.alpha),
            eta: inp.eta,
            sigma_l2: if periodic {
                0.0
            } else {
                inp.sigma_max() * inp.laplacian_norm.powi(2)
            },
            c_t: if periodic {
                0.0
            } else {
                (inp.kappa.ln() - inp.a.ln()) / inp.c_min
            },
        }
    }

    /// The largest γ the flow can give: γ < ω1 (the ε_x row) and γ < η (the δ term).
    fn gamma_cap(&self) -> f64 {
        self.omega1.min(self.eta)
    }
}

/// M(s) of the flow condition (S7) at timer value `s` ∈ [0, h], for rate γ and weights a, θ.
///
/// Entries (X = ‖ε_x‖, Y = ‖ε_y‖, E = ‖e‖; each off-diagonal entry is half the coefficient of
/// the bilinear term):
///   XX = −φ2(ω1 − γ)
///   YY = −φ1(βλ − 2αC2C3 − γλ_M(P)) + a r_ε + ψ(s)(2β‖H‖ + 2√N αC2 + γ)
///   EE = −a(1 − r_e) + π(s)(2β‖H‖√(N+1) + γ)
///   XY = φ1φ2 + ψ(s)√N(2 + αC1)
///   YE = φ1β‖PH‖√(N+1) + ψ(s)β‖H‖√(N+1) + π(s)(αC2 + β‖H‖)
///   XE = π(s)(2 + αC1)
fn flow_matrix(c: &Coefficients, h: f64, s: f64, gamma: f64, a: f64, theta: f64) -> Matrix3<f64> {
    let r_eps = c.sigma_l2 * (1.0 + theta);
    let r_e = c.sigma_l2 * (1.0 + 1.0 / theta);
    let pi = a * (h - (1.0 - r_e) * s);
    let psi = a * r_eps * s;
    let sqrt_n = c.n.sqrt();
    let s1 = (c.n + 1.0).sqrt();
    let xx = -c.phi2 * (c.omega1 - gamma);
    let yy = -c.phi1 * (c.beta * c.lambda - 2.0 * c.alpha * c.c2 * c.c3 - gamma * c.lambda_max_p)
        + a * r_eps
        + psi * (2.0 * c.beta * c.norm_h + 2.0 * sqrt_n * c.alpha * c.c2 + gamma);
    let ee = -a * (1.0 - r_e) + pi * (2.0 * c.beta * c.norm_h * s1 + gamma);
    let xy = c.phi1 * c.phi2 + psi * sqrt_n * (2.0 + c.alpha * c.c1);
    let ye = c.phi1 * c.beta * c.norm_ph * s1
        + psi * c.beta * c.norm_h * s1
        + pi * (c.alpha * c.c2 + c.beta * c.norm_h);
    let xe = pi * (2.0 + c.alpha * c.c1);
    Matrix3::new(xx, xy, xe, xy, yy, ye, xe, ye, ee)
}

/// The largest eigenvalue of a symmetric 3×3 matrix, by the trigonometric solution of its
/// characteristic cubic (O. K. Smith, "Eigenvalues of a symmetric 3 × 3 matrix", CACM 4(4),
/// 1961): exact up to rounding of order 1e-15‖M‖, far inside the 1e-9‖M‖_F margin used below.
fn symmetric3_max_eigenvalue(m: &Matrix3<f64>) -> f64 {
    let p1 = m[(0, 1)].powi(2) + m[(0, 2)].powi(2) + m[(1, 2)].powi(2);
    let q = m.trace() / 3.0;
    let p2 = (m[(0, 0)] - q).powi(2) + (m[(1, 1)] - q).powi(2) + (m[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p == 0.0 {
        return q;
    }
    let b = (m - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    q + 2.0 * p * (r.acos() / 3.0).cos()
}

/// The timer-dependent weights of W at timer value `timer` for a certificate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// π(s) = a(h − (1 − r_e)s) on ‖e‖².
    pub pi: f64,
    /// π'(s) = −a(1 − r_e).
    pub pi_dot: f64,
    /// ψ(s) = a r_ε s on ‖ε_y‖².
    pub psi: f64,
    /// ψ'(s) = a r_ε.
    pub psi_dot: f64,
    /// ρ(s) = a c_T (1/(η − γ) + s) on Σ_i δ_i.
    pub rho: f64,
    /// ρ'(s) = a c_T.
    pub rho_dot: f64,
    /// r_ε = σ‖L‖²(1 + θ), r_e = σ‖L‖²(1 + 1/θ) of the jump bound, and c_T.
    pub r_eps: f64,
    pub r_e: f64,
    pub c_t: f64,
}

/// The weights of W (see the module doc) for `cert` at timer value `timer` ∈ [0, h].
pub fn weights_at(
    inp: &TheoremInputs,
    s: &SampledInputs,
    cert: &SampledCertificate,
    timer: f64,
) -> Weights {
    let c = Coefficients::of(inp, s);
    let r_eps = c.sigma_l2 * (1.0 + cert.theta);
    let r_e = c.sigma_l2 * (1.0 + 1.0 / cert.theta);
    let a = cert.a;
    Weights {
        pi: a * (cert.h - (1.0 - r_e) * timer),
        pi_dot: -a * (1.0 - r_e),
        psi: a * r_eps * timer,
        psi_dot: a * r_eps,
        rho: a * c.c_t * (1.0 / (c.eta - cert.gamma) + timer),
        rho_dot: a * c.c_t,
        r_eps,
        r_e,
        c_t: c.c_t,
    }
}

/// M(s) of the flow condition (S7) for `cert` at timer value `timer` (see `flow_matrix`).
pub fn flow_matrix_for(
    inp: &TheoremInputs,
    s: &SampledInputs,
    cert: &SampledCertificate,
    timer: f64,
) -> Matrix3<f64> {
    let c = Coefficients::of(inp, s);
    flow_matrix(&c, cert.h, timer, cert.gamma, cert.a, cert.theta)
}

/// The certificate with the largest rate at period `h` (`None` when no γ > 0 passes).
pub fn certificate(inp: &TheoremInputs, s: &SampledInputs, h: f64) -> Option<SampledCertificate> {
    let c = Coefficients::of(inp, s);
    if inapplicable(&c, inp, s).is_some() {
        return None;
    }
    best_rate(&c, h)
}

/// The sampled theorem's answer at one check period.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SampledReport {
    /// The check period the verdict is for.
    pub check_period: f64,
    /// `file` when `[simulation] check_period` gives it, `default` (the simulator's), or
    /// `default_shortened_to_h_max_over_2`.
    pub check_period_source: &'static str,
    /// The interval between resets the theorem was evaluated at: the check period, or the
    /// periodic law's ⌈period/h⌉·h.
    pub interval: f64,
    pub law: CheckedLaw,
    /// The largest check period (broadcast interval for the periodic law) that the sampled
    /// theorem certifies at the configured α, β, σ_i (relative resolution 1e-3; the reported
    /// value itself passed).
    pub h_max: Option<f64>,
    /// k_v(h): the rate of V_h(t) ≤ V_h(0)e^{−k_v t} at the check period.
    pub k_v: Option<f64>,
    /// ζ_h, the δ weight of V_h at that rate.
    pub zeta: Option<f64>,
    /// The certificate at the check period, as tested.
    pub certificate: Option<SampledCertificate>,
    /// The sampled theorem certifies the configured parameters at the check period.
    pub holds: bool,
    /// Why it does not hold (`null` when it holds).
    pub reason: Option<String>,
    /// The exact limit of the linearised periodic loop (`null` with `null_reasons.h_linearised`).
    pub h_linearised: Option<f64>,
    /// Why a number above is `null`.
    pub null_reasons: BTreeMap<String, String>,
}

/// Why the sampled theorem cannot apply at all (then every number is `null`).
fn inapplicable(c: &Coefficients, inp: &TheoremInputs, s: &SampledInputs) -> Option<String> {
    let finite = [
        inp.mu,
        inp.lipschitz_max,
        inp.lambda,
        inp.norm_p,
        inp.lambda_max_p,
        inp.norm_ph,
        inp.laplacian_norm,
        inp.alpha,
        inp.beta,
        inp.eta,
        s.norm_h,
        c.c_t,
        c.sigma_l2,
    ]
    .iter()
    .all(|v| v.is_finite());
    if !finite {
        return Some("a constant of the theorem is not finite".into());
    }
    if inp.mu <= 0.0 {
        return Some(format!(
            "Assumption 2 fails (μ = {} ≤ 0): no decay can be certified",
            crate::config::fmt_num(inp.mu)
        ));
    }
    if c.omega1 <= 0.0 {
        return Some(format!(
            "ω1 = {} ≤ 0: α = {} ≥ 2μ/C1² = {}, and (V_111) needs 2αμ − α²C1² > 0 \
             (ERRATA E2)",
            crate::config::fmt_num(c.omega1),
            crate::config::fmt_num(inp.alpha),
            crate::config::fmt_num(2.0 * inp.mu / (c.c1 * c.c1))
        ));
    }
    if inp.lambda <= 0.0 {
        return Some("λ_min(Q) ≤ 0: Lemma 1's pair is not positive definite".into());
    }
    None
}

/// The sampled theorem at the check period (for the periodic law, at its broadcast interval).
pub fn sampled(inp: &TheoremInputs, s: &SampledInputs, check: CheckPeriod) -> SampledReport {
    let c = Coefficients::of(inp, s);
    let applicable = inapplicable(&c, inp, s);
    let h_max = if applicable.is_none() {
        h_max(&c)
    } else {
        None
    };
    let (check_period, check_period_source) = match check {
        CheckPeriod::File(h) => (h, "file"),
        CheckPeriod::Default(h) => (h, "default"),
        CheckPeriod::Adapted { default, horizon } => match s.law {
            CheckedLaw::Periodic { period: Some(_) } => (default, "default"),
            _ => default_check_period(default, h_max, horizon),
        },
    };
    let h = s.law.interval(check_period);
    let mut null_reasons = BTreeMap::new();
    null_reasons.insert(
        "h_linearised".to_string(),
        "needs a linear-quadratic game with an interior x* (not computed here)".to_string(),
    );
    let mut report = SampledReport {
        check_period,
        check_period_source,
        interval: h,
        law: s.law,
        h_max: None,
        k_v: None,
        zeta: None,
        certificate: None,
        holds: false,
        reason: None,
        h_linearised: None,
        null_reasons,
    };
    if let Some(why) = applicable {
        for key in ["h_max", "k_v", "zeta"] {
            report.null_reasons.insert(key.into(), why.clone());
        }
        report.reason = Some(why);
        return report;
    }
    report.h_max = h_max;
    if report.h_max.is_none() {
        report.null_reasons.insert(
            "h_max".into(),
            "no check period passes, however short: at the configured α, β, σ_i the sampled \
             theorem certifies nothing (σ_i too large for the jump bound, or β too small)"
                .into(),
        );
    }
    match best_rate(&c, h) {
        Some(cert) => {
            report.k_v = Some(cert.gamma);
            report.zeta = Some(cert.zeta);
            report.certificate = Some(cert);
            report.holds = true;
        }
        None => {
            let why = match report.h_max {
                Some(hm) => format!(
                    "the check period {} is above h_max = {}: the sampled theorem does not \
                     cover checks this slow",
                    crate::config::fmt_num(h),
                    crate::config::fmt_num(hm)
                ),
                None => "the sampled theorem certifies no check period at these parameters".into(),
            };
            report.null_reasons.insert("k_v".into(), why.clone());
            report.null_reasons.insert("zeta".into(), why.clone());
            report.reason = Some(why);
        }
    }
    report
}

/// V_h of the sampled theorem: φ2 V1 + φ1 V2 + ζ_h Σ_i δ_i.
pub fn sampled_lyapunov_value(
    phi1: f64,
    phi2: f64,
    zeta: f64,
    v1: f64,
    v2: f64,
    delta_sum: f64,
) -> f64 {
    phi2 * v1 + phi1 * v2 + zeta * delta_sum
}

#[cfg(test)]
mod tests {
    use super::search::certificate_at;
    use super::*;

    /// The 2-player hand case of `corrected::tests` (P = I).
    use crate::theorem::corrected::tests::two_player as inputs;

    fn event(norm_h: f64) -> SampledInputs {
        SampledInputs {
            norm_h,
            law: CheckedLaw::EventTriggered,
        }
    }

    #[test]
    fn closed_form_eigenvalue_agrees_with_the_eigensolver() {
        let ms = [
            Matrix3::new(-3.0, 1.0, 0.5, 1.0, -2.0, 0.25, 0.5, 0.25, -1.0),
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            Matrix3::new(-1e-6, 3.0, 2.0, 3.0, -1e4, 7.0, 2.0, 7.0, 5.0),
        ];
        for m in ms {
            let top = m.symmetric_eigenvalues().max();
            let closed = symmetric3_max_eigenvalue(&m);
            assert!(
                (top - closed).abs() <= 1e-12 * m.norm(),
                "{top} vs {closed}"
            );
        }
    }

    #[test]
    fn flow_matrix_entries_by_hand() {
        // P = I, N = 2: C1 = √2, C2 = 1, C3 = √2; α = 0.1: φ1 = 0.2, φ2 = 2√2(2 + 0.1√2)
        let inp = inputs(0.001, 0.1, 10.0);
        let s = event(2.7);
        let c = Coefficients::of(&inp, &s);
        let (h, gamma, a, theta) = (0.01, 0.02, 3.0, 2.0);
        let m = flow_matrix(&c, h, h, gamma, a, theta);
        let sl2 = 0.001 * 4.0;
        let (r_eps, r_e) = (sl2 * 3.0, sl2 * 1.5);
        let pi = a * (h - (1.0 - r_e) * h);
        let psi = a * r_eps * h;
        let phi2 = 2.0 * 2f64.sqrt() * (2.0 + 0.1 * 2f64.sqrt());
        let omega1 = 2.0 * (2.0 * 0.1 * 0.5 - 0.01 * 2.0) / (2.0 + 0.1 * 2f64.sqrt());
        assert!((m[(0, 0)] + phi2 * (omega1 - gamma)).abs() < 1e-12);
        let lam = 3.0 - 5f64.sqrt();
        let yy = -0.2 * (10.0 * lam - 2.0 * 0.1 * 2f64.sqrt() - gamma)
            + a * r_eps
            + psi * (2.0 * 10.0 * 2.7 + 2.0 * 2f64.sqrt() * 0.1 + gamma);
        assert!((m[(1, 1)] - yy).abs() < 1e-12, "{} vs {yy}", m[(1, 1)]);
        let ee = -a * (1.0 - r_e) + pi * (2.0 * 10.0 * 2.7 * 3f64.sqrt() + gamma);
        assert!((m[(2, 2)] - ee).abs() < 1e-12);
        let ph = (3.0 + 5f64.sqrt()) / 2.0;
        let ye = 0.2 * 10.0 * ph * 3f64.sqrt()
            + psi * 10.0 * 2.7 * 3f64.sqrt()
            + pi * (0.1 + 10.0 * 2.7);
        assert!((m[(1, 2)] - ye).abs() < 1e-12 && m[(2, 1)] == m[(1, 2)]);
        assert!(
            (m[(0, 1)] - (0.2 * phi2 + psi * 2f64.sqrt() * (2.0 + 0.1 * 2f64.sqrt()))).abs()
                < 1e-12
        );
        assert!((m[(0, 2)] - pi * (2.0 + 0.1 * 2f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn h_max_exists_is_tested_and_k_v_shrinks_with_h() {
        let inp = inputs(1e-5, 0.01, 50.0);
        let s = event(2.7);
        let at_small = sampled(&inp, &s, CheckPeriod::File(1e-5));
        assert!(at_small.holds, "{:?}", at_small.reason);
        let hm = at_small.h_max.expect("h_max");
        assert!(hm > 1e-5);
        // the reported h_max passes, 1 % above it does not (monotone in h)
        let c = Coefficients::of(&inp, &s);
        assert!(certificate_at(&c, hm, c.gamma_cap() * 1e-9).is_some());
        assert!(certificate_at(&c, hm * 1.01, c.gamma_cap() * 1e-9).is_none());
        let slow = sampled(&inp, &s, CheckPeriod::File(hm * 1.01));
        assert!(!slow.holds && slow.k_v.is_none() && slow.reason.is_some());
        let mid = sampled(&inp, &s, CheckPeriod::File(hm / 2.0));
        assert!(mid.k_v.unwrap() < at_small.k_v.unwrap());
        assert!(at_small.k_v.unwrap() <= c.gamma_cap());
    }

    #[test]
    fn periodic_law_allows_longer_periods_than_the_event_law() {
        let inp = inputs(1e-4, 0.01, 50.0);
        let ev = sampled(&inp, &event(2.7), CheckPeriod::File(1e-4));
        let per = sampled(
            &inp,
            &SampledInputs {
                norm_h: 2.7,
                law: CheckedLaw::Periodic { period: None },
            },
            CheckPeriod::File(1e-4),
        );
        let (he, hp) = (ev.h_max.unwrap(), per.h_max.unwrap());
        assert!(hp >= he, "periodic {hp} < event {he}");
        assert_eq!(per.zeta, Some(0.0));
    }

    #[test]
    fn alpha_beyond_the_omega1_bound_is_inapplicable() {
        let inp = inputs(1e-5, 1.0, 50.0); // 2μ/C1² = 0.5 < α
        let r = sampled(&inp, &event(2.7), CheckPeriod::File(1e-4));
        assert!(!r.holds && r.h_max.is_none());
        assert!(r.reason.unwrap().contains("ω1"));
    }
}
