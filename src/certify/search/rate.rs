//! The best verified rate γ: [`RateSearch`] and the extension of its certificates along γ
//! (proofs/certify.md §2).

// `!(x > 0.0)` on purpose: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{
    extension_step, interior_points, last_verified_jump, ProbeOutcome, Search, EXTENSION_FRACTION,
};
use crate::certify::problem::clamped_multipliers;
use crate::certify::CertifyError as Error;
use crate::certify::{proved_rate, verify_solution, CertProblem, Evidence};

/// A verified certificate `x` at γ = `ev.gamma` also holds at γ + d as long as every decay
/// block G(γ) − d·2diag(W, 0) ≻ 0 ([`CertProblem::gamma_slope`]). Estimates the largest such d,
/// re-verifies `x` at γ + 0.95 d (kept below η/2 with a trigger) and returns that evidence
/// when it passes, else `ev` unchanged.
pub fn extend_rate(cp: &CertProblem, x: &[f64], ev: Evidence) -> Evidence {
    if !ev.verified {
        return ev;
    }
    let values = clamped_multipliers(cp, x);
    let Some(d) = extension_step(cp, &values, ev.gamma, &|spec| cp.gamma_slope(spec, &values))
    else {
        return ev;
    };
    let mut gamma = ev.gamma + EXTENSION_FRACTION * d;
    if cp.has_delta_term() {
        gamma = gamma.min(cp.eta / 2.0 * (1.0 - 1e-6));
    }
    if !(gamma > ev.gamma) || !gamma.is_finite() {
        return ev;
    }
    let mut extended = verify_solution(cp, x, gamma);
    if !extended.verified {
        return ev;
    }
    extended.solved_at_gamma = ev.solved_at_gamma;
    extended.solver_status = ev.solver_status;
    extended.solver_iterations = ev.solver_iterations;
    extended.solver_seconds = ev.solver_seconds;
    extended.solver_runs = ev.solver_runs;
    extended
}

/// The best verified rate: γ = 0 (with a speculative probe beside it), then k-section of
/// [lo, upper bound] to the resolution of `RateSearch::finished`.
pub struct RateSearch<'a> {
    cp: &'a CertProblem,
    /// The a-priori upper bound of any certificate.
    pub upper_bound: f64,
    /// ub·2^(−steps): the resolution of `RateSearch::finished`.
    tolerance: f64,
    started: bool,
    /// The verified rate (proved_rate of `best`), 0 before any verification.
    pub lo: f64,
    /// Smallest γ above lo that did not verify, or the upper bound.
    pub hi: f64,
    /// Evidence of the best verified γ.
    pub best: Option<Evidence>,
    /// Evidence of the first failure (reported when nothing verifies).
    pub first_failure: Option<Evidence>,
    /// The point of a certificate verified at γ = 0 (the γ = 0 probe's, or a γ > 0 point's
    /// re-checked at γ = 0 when that probe failed), reused by the σ and h searches.
    pub zero_point: Option<Vec<f64>>,
    failures: Vec<f64>,
    /// Points of the certificates verified since the last [`RateSearch::take_verified`].
    verified_points: Vec<Vec<f64>>,
    pub solves: usize,
    pub solver_seconds: f64,
    /// The jump normalisation of the last verified probe, tried first at the next ones.
    pub preferred_jump: Option<f64>,
}

impl<'a> RateSearch<'a> {
    /// The points of the certificates verified since the last call (for [`super::SigmaSearch::offer`]).
    pub fn take_verified(&mut self) -> Vec<Vec<f64>> {
        std::mem::take(&mut self.verified_points)
    }

    /// `steps`: the resolution of `steps` halvings of [0, upper bound].
    pub fn new(cp: &'a CertProblem, steps: usize) -> Self {
        let ub = cp.rate_upper_bound();
        // steps = 0: γ = 0 only
        let tolerance = if ub.is_finite() && ub > 0.0 && steps > 0 {
            ub * 0.5f64.powi(steps.min(1000) as i32)
        } else {
            f64::INFINITY
        };
        Self {
            cp,
            upper_bound: ub,
            tolerance,
            started: false,
            lo: 0.0,
            hi: ub,
            best: None,
            first_failure: None,
            zero_point: None,
            failures: Vec::new(),
            verified_points: Vec::new(),
            solves: 0,
            solver_seconds: 0.0,
            preferred_jump: None,
        }
    }

    /// The verdict at γ = 0 is known and it did not verify: nothing is certifiable.
    fn failed_at_zero(&self) -> bool {
        self.started && self.best.is_none()
    }

    /// Finished when nothing is certifiable, or when hi − lo ≤ ub·2^(−steps): the resolution
    /// of `steps` halvings of [0, ub].
    fn finished(&self) -> bool {
        self.failed_at_zero() || !(self.hi - self.lo > self.tolerance)
    }
}

impl Search for RateSearch<'_> {
    fn next_probes(&self, slots: usize) -> Vec<f64> {
        if !self.started {
            let mut probes = vec![0.0];
            // beside γ = 0, speculatively, the first probe of a bisection from a loose bound
            if slots > 1 && self.tolerance < self.upper_bound {
                probes.push(self.upper_bound / 4.0);
            }
            return probes;
        }
        if self.finished() {
            return Vec::new();
        }
        // one midpoint finishes a bracket of at most twice the resolution
        let k = if self.hi - self.lo <= 2.0 * self.tolerance {
            1
        } else {
            slots
        };
        interior_points(self.lo, self.hi, k, self.hi > 4.0 * self.lo)
    }

    fn refining_probes(&self, slots: usize) -> Vec<f64> {
        if !self.started || self.failed_at_zero() || !(self.hi > self.lo) {
            return Vec::new();
        }
        interior_points(self.lo, self.hi, slots, self.hi > 4.0 * self.lo)
    }

    fn solve(&self, gamma: f64) -> Result<ProbeOutcome, Error> {
        crate::certify::attempt_with_point_preferring(self.cp, gamma, self.preferred_jump)
    }

    fn solves_at_once(&self) -> usize {
        self.cp.solves_at_once()
    }

    fn record(&mut self, outcomes: Vec<(f64, ProbeOutcome)>) {
        self.preferred_jump = last_verified_jump(&outcomes).or(self.preferred_jump);
        for (gamma, out) in outcomes {
            self.solves += 1;
            self.solver_seconds += out.evidence.solver_seconds;
            if out.evidence.verified {
                if gamma == 0.0 {
                    self.zero_point = Some(out.x.clone());
                } else {
                    // a certificate at γ > 0 is one at γ = 0 (W ⪰ 0 is among its blocks), so
                    // where the γ = 0 probe itself failed (Clarabel is not monotone in γ near
                    // its limits) the configured σ_i and h are still verified: re-checked at
                    // γ = 0, its point serves the σ and h searches
                    if self.zero_point.is_none() && verify_solution(self.cp, &out.x, 0.0).verified {
                        self.zero_point = Some(out.x.clone());
                    }
                    self.verified_points.push(out.x.clone());
                }
                let ev = extend_rate(self.cp, &out.x, out.evidence);
                let rate = proved_rate(self.cp, &ev).max(ev.gamma);
                if self.best.is_none() || rate > self.lo {
                    self.lo = rate;
                    self.best = Some(ev);
                }
            } else {
                self.failures.push(gamma);
                if self.first_failure.is_none() {
                    self.first_failure = Some(out.evidence);
                }
            }
        }
        self.started = true;
        self.hi = self
            .failures
            .iter()
            .cloned()
            .filter(|&f| f > self.lo)
            .fold(self.upper_bound, f64::min);
        if !(self.hi > self.lo) {
            self.hi = self.lo;
        }
    }
}

#[cfg(all(test, feature = "sdp"))]
mod tests {
    use super::*;

    /// When the γ = 0 probe fails and a γ > 0 probe verifies, the configured σ_i and h are
    /// verified all the same: the γ > 0 point, re-checked at γ = 0, becomes the zero point the σ
    /// and h searches start from. A point that does not pass at γ = 0 is never taken, whatever
    /// its probe's flag says.
    #[test]
    fn a_certificate_at_a_positive_rate_stands_in_for_a_failed_zero_probe() {
        let (_, cp) = crate::certify::sampled::fixtures::example_block(0.005);
        let point = crate::certify::attempt_with_point(&cp, 0.02).unwrap();
        assert!(point.evidence.verified, "{:?}", point.evidence.failure);
        let zeros = vec![0.0; point.x.len()];
        let failed = || ProbeOutcome {
            evidence: verify_solution(&cp, &zeros, 0.0),
            x: zeros.clone(),
            jump_scale: 1.0,
        };
        assert!(!failed().evidence.verified);
        let mut rs = RateSearch::new(&cp, 4);
        let x = point.x.clone();
        rs.record(vec![(0.0, failed()), (0.02, point)]);
        assert_eq!(rs.zero_point.as_deref(), Some(x.as_slice()));
        assert!(rs.lo >= 0.02);
        // a "verified" outcome whose point is not a certificate
        let mut bogus = failed();
        bogus.evidence.verified = true;
        let mut rs = RateSearch::new(&cp, 4);
        rs.record(vec![(0.0, failed()), (0.02, bogus)]);
        assert!(rs.zero_point.is_none());
    }
}
