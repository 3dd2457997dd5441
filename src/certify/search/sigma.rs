//! The largest verified scale s of the configured thresholds σ_i (event mode, γ = 0):
//! [`SigmaSearch`] and the extension of its certificates along s (proofs/certify.md §7).

// `!(x > 0.0)` on purpose: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{
    extension_step, last_verified_jump, ProbeOutcome, ScaleBracket, Search, EXTENSION_FRACTION,
};
use crate::certify::problem::{clamped_multipliers, BlockRole, BlockSpec};
use crate::certify::CertifyError as Error;
use crate::certify::{verify_solution, CertProblem};
use nalgebra::DMatrix;

/// Relative resolution of the σ-scale search: it stops once the bracket (lo verified, hi not)
/// has hi ≤ (1 + `SIGMA_SCALE_RTOL`)·lo, so the reported scale is within 2 % of the boundary
/// the solver sees.
pub const SIGMA_SCALE_RTOL: f64 = 0.02;

/// Expansion stops (and reports lo) above this scale; below [`SIGMA_SCALE_MIN`] nothing is
/// reported.
pub const SIGMA_SCALE_MAX: f64 = 1024.0;
pub const SIGMA_SCALE_MIN: f64 = 1e-4;

/// A verified γ = 0 certificate `x` at scale s also holds at s + t as long as every block
/// G(s) − t·D ≻ 0, D = −∂G/∂s (the τ_i σ_i ‖·‖² term, positive semidefinite; G is affine in
/// s). Estimates the largest such t, re-verifies `x` at s + 0.95 t and returns that scale when
/// it passes, else s.
pub fn extend_sigma(cp_at: &dyn Fn(f64) -> CertProblem, s: f64, x: &[f64]) -> f64 {
    let (cp, cp2) = (cp_at(s), cp_at(2.0 * s));
    let values = clamped_multipliers(&cp, x);
    // D = (G(s) − G(2s))/s (a floating-point guess; the check decides)
    let slope = |spec: &BlockSpec| -> Option<DMatrix<f64>> {
        if spec.role == BlockRole::Lyapunov {
            return None;
        }
        let g1 = cp.block_with_rounding(spec, &values, 0.0).0;
        let g2 = cp2.block_with_rounding(spec, &values, 0.0).0;
        Some((g1 - g2) / s)
    };
    let Some(t) = extension_step(&cp, &values, 0.0, &slope) else {
        return s;
    };
    let candidate = (s + EXTENSION_FRACTION * t).min(1e6 * s);
    if !(candidate > s) || !candidate.is_finite() {
        return s;
    }
    if verify_solution(&cp_at(candidate), x, 0.0).verified {
        candidate
    } else {
        s
    }
}

/// Largest verified scale s of the configured σ_i (event mode, γ = 0). Feasibility is monotone
/// in s, so a bracket found by doubling (from a verified s = 1) or quartering (from a failed
/// s = 1) is k-sectioned geometrically to [`SIGMA_SCALE_RTOL`].
pub struct SigmaSearch<'a> {
    cp_at: &'a (dyn Fn(f64) -> CertProblem + Sync),
    /// Largest verified scale (lo) and smallest failed scale above it (hi).
    bracket: ScaleBracket,
    /// [`CertProblem::solves_at_once`] of the problems (their size does not depend on s).
    at_once: usize,
    pub solves: usize,
    pub solver_seconds: f64,
    /// The jump normalisation of the last verified probe, tried first at the next ones.
    pub preferred_jump: Option<f64>,
}

impl<'a> SigmaSearch<'a> {
    /// `configured`: the verdict at s = 1 with its point (the γ = 0 solve of the rate search).
    pub fn new(cp_at: &'a (dyn Fn(f64) -> CertProblem + Sync), configured: Option<&[f64]>) -> Self {
        let (lo, hi) = match configured {
            Some(x) => (Some(extend_sigma(cp_at, 1.0, x)), None),
            None => (None, Some(1.0)),
        };
        Self {
            cp_at,
            bracket: ScaleBracket {
                lo,
                hi,
                rtol: SIGMA_SCALE_RTOL,
                ceiling: SIGMA_SCALE_MAX,
                floor: SIGMA_SCALE_MIN,
            },
            at_once: cp_at(1.0).solves_at_once(),
            solves: 0,
            solver_seconds: 0.0,
            preferred_jump: None,
        }
    }

    /// The search, trying the jump normalisation `j` first (the rate search's last verified).
    pub fn preferring_jump(mut self, j: Option<f64>) -> Self {
        self.preferred_jump = j;
        self
    }

    /// A certificate of the rate search (s = 1, some γ > 0) also holds at γ = 0, with slack:
    /// re-checked at the scale [`extend_sigma`] estimates, it may raise lo at no solve.
    pub fn offer(&mut self, x: &[f64]) {
        let s = extend_sigma(self.cp_at, 1.0, x);
        let b = &mut self.bracket;
        if s > 1.0 && b.lo.is_some_and(|lo| s > lo) {
            b.lo = Some(s);
            b.hi = b.hi.filter(|&h| h > s);
        }
    }

    /// The result: the largest verified scale, `None` when none ≥ [`SIGMA_SCALE_MIN`] is.
    pub fn result(&self) -> Option<f64> {
        self.bracket.lo
    }
}

impl Search for SigmaSearch<'_> {
    fn next_probes(&self, slots: usize) -> Vec<f64> {
        self.bracket.next_probes(slots)
    }

    fn refining_probes(&self, slots: usize) -> Vec<f64> {
        self.bracket.refining_probes(slots)
    }

    fn solve(&self, s: f64) -> Result<ProbeOutcome, Error> {
        crate::certify::attempt_with_point_preferring(&(self.cp_at)(s), 0.0, self.preferred_jump)
    }

    fn solves_at_once(&self) -> usize {
        self.at_once
    }

    fn record(&mut self, outcomes: Vec<(f64, ProbeOutcome)>) {
        self.preferred_jump = last_verified_jump(&outcomes).or(self.preferred_jump);
        let cp_at = self.cp_at;
        let (solves, seconds) = (&mut self.solves, &mut self.solver_seconds);
        self.bracket.record(solves, seconds, outcomes, |b, s, out| {
            let s = extend_sigma(cp_at, s, &out.x);
            if b.lo.is_none_or(|lo| s > lo) {
                b.lo = Some(s);
            }
        });
        let b = &mut self.bracket;
        if let (Some(lo), None) = (b.lo, b.hi) {
            if lo > SIGMA_SCALE_MAX {
                // expansion capped: report lo
                b.hi = Some(lo);
            }
        }
    }
}
