//! The largest verified check period h (periodic and event modes, γ = 0): [`PeriodSearch`]
//! and the extension of its certificates along 1/h (proofs/certify.md §8).

// `!(x > 0.0)` on purpose: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{
    extension_step, last_verified_jump, ProbeOutcome, ScaleBracket, Search, EXTENSION_FRACTION,
};
use crate::certify::problem::clamped_multipliers;
use crate::certify::CertifyError as Error;
use crate::certify::{verify_solution, CertProblem, Evidence};

/// Relative resolution of the check-period search: it stops once the bracket (lo verified, hi
/// not, or the top of the search) has hi ≤ (1 + `PERIOD_RTOL`)·lo.
pub const PERIOD_RTOL: f64 = 0.05;

/// The downward search (when the configured h fails) stops below `PERIOD_SEARCH_MIN`·h: three
/// probes (h/2, h/8, h/32). In event mode a failure at the configured h is usually the
/// thresholds σ_i, which a shorter period does not cure (the jump condition does not depend on
/// h), so the search does not go further.
pub const PERIOD_SEARCH_MIN: f64 = 1.0 / 64.0;

/// A verified γ = 0 certificate `x` at check period h also holds at h' > h as long as both flow
/// blocks stay positive definite: they are affine in t = 1/h, G(t − Δ) = G(t) − Δ(P0 − Ph) ⊕ 0
/// ([`CertProblem::period_slope`]); the other blocks do not depend on h. Estimates the largest
/// Δ, re-verifies `x` at t − 0.95 Δ (h' at most `cap`) and returns h' with that evidence when
/// it passes, else (h, None).
pub fn extend_period(
    cp_at: &dyn Fn(f64) -> CertProblem,
    h: f64,
    x: &[f64],
    cap: Option<f64>,
) -> (f64, Option<Evidence>) {
    let cp = cp_at(h);
    if x.len() != cp.num_vars() {
        // a point of another clock parametrisation (the rate search's): nothing to extend
        return (h, None);
    }
    let values = clamped_multipliers(&cp, x);
    let Some(delta) = extension_step(&cp, &values, 0.0, &|spec| cp.period_slope(spec, &values))
    else {
        return (h, None);
    };
    let t = 1.0 / h - EXTENSION_FRACTION * delta;
    let mut candidate = if t > 0.0 { 1.0 / t } else { f64::INFINITY };
    candidate = candidate.min(1e3 * h);
    if let Some(c) = cap {
        candidate = candidate.min(c);
    }
    if !(candidate > h) || !candidate.is_finite() {
        return (h, None);
    }
    let ev = verify_solution(&cp_at(candidate), x, 0.0);
    if ev.verified {
        (candidate, Some(ev))
    } else {
        (h, None)
    }
}

/// The largest verified check period h (γ = 0, configured σ_i), k-sectioned geometrically to
/// [`PERIOD_RTOL`] between the configured h (verified) and the first h at which a slope-0 or
/// slope-1 periodic loop is unstable (no certificate can hold there), or downward by quartering
/// from a configured h that fails. Verified probes are extended along 1/h ([`extend_period`]).
///
/// The search assumes that the verified periods form an interval; that is not proved (the
/// stability of a sampled loop need not be monotone in h), so the result is "a certificate at
/// h_max verified, one within 5 % above it not", never a claim about every smaller h.
pub struct PeriodSearch<'a> {
    cp_at: &'a (dyn Fn(f64) -> CertProblem + Sync),
    /// The configured h.
    start: f64,
    /// Largest verified h (lo) and smallest failed h above it, or the top of the search (hi).
    bracket: ScaleBracket,
    /// The top of the search: min over slope-0/1 periodic loops of the first unstable h.
    pub upper_bound: Option<f64>,
    /// The verification at lo (`None` when lo is the configured h, verified by the rate search).
    pub best: Option<Evidence>,
    /// [`CertProblem::solves_at_once`] of the problems (at the configured h; the size depends on
    /// h only through the clock segments, which the search fixes).
    at_once: usize,
    pub solves: usize,
    pub solver_seconds: f64,
    /// The jump normalisation of the last verified probe, tried first at the next ones.
    pub preferred_jump: Option<f64>,
}

impl<'a> PeriodSearch<'a> {
    /// The search, trying the jump normalisation `j` first (the rate search's last verified).
    pub fn preferring_jump(mut self, j: Option<f64>) -> Self {
        self.preferred_jump = j;
        self
    }

    /// `configured`: the verdict at h = `start` with its point (the γ = 0 solve of the rate
    /// search, possibly with another clock parametrisation: then its point is not extended);
    /// `upper_bound`: see [`crate::certify::sampled::period_upper_bound`].
    pub fn new(
        cp_at: &'a (dyn Fn(f64) -> CertProblem + Sync),
        start: f64,
        configured: Option<&[f64]>,
        upper_bound: Option<f64>,
    ) -> Self {
        let upper_bound = upper_bound.filter(|&u| u > 0.0);
        let (lo, hi, best) = match configured {
            Some(x) => {
                let (lo, best) = extend_period(cp_at, start, x, upper_bound);
                (Some(lo), upper_bound.filter(|&u| u > lo), best)
            }
            None => (None, Some(start), None),
        };
        let mut search = Self {
            cp_at,
            start,
            bracket: ScaleBracket {
                lo,
                hi,
                rtol: PERIOD_RTOL,
                ceiling: f64::INFINITY,
                floor: PERIOD_SEARCH_MIN * start,
            },
            upper_bound,
            best,
            at_once: cp_at(start).solves_at_once(),
            solves: 0,
            solver_seconds: 0.0,
            preferred_jump: None,
        };
        search.close_if_capped();
        search
    }

    /// A verified lo at the top of the search: nothing above to look for.
    fn close_if_capped(&mut self) {
        let b = &mut self.bracket;
        if let (Some(lo), None, Some(ub)) = (b.lo, b.hi, self.upper_bound) {
            if lo >= ub {
                b.hi = Some(lo);
            }
        }
        if let (Some(lo), None) = (b.lo, b.hi) {
            if lo > 1e3 * self.start {
                b.hi = Some(lo);
            }
        }
    }

    /// A certificate of the rate search (configured h, some γ > 0) also holds at γ = 0:
    /// extended along 1/h, it may raise lo at no solve.
    pub fn offer(&mut self, x: &[f64]) {
        let (h, ev) = extend_period(self.cp_at, self.start, x, self.upper_bound);
        let b = &mut self.bracket;
        if b.lo.is_some_and(|lo| h > lo) {
            b.lo = Some(h);
            self.best = ev;
            b.hi = b.hi.filter(|&f| f > h);
            self.close_if_capped();
        }
    }

    /// The largest verified check period, `None` when none was.
    pub fn result(&self) -> Option<f64> {
        self.bracket.lo
    }
}

impl Search for PeriodSearch<'_> {
    fn next_probes(&self, slots: usize) -> Vec<f64> {
        self.bracket.next_probes(slots)
    }

    fn refining_probes(&self, slots: usize) -> Vec<f64> {
        self.bracket.refining_probes(slots)
    }

    fn solve(&self, h: f64) -> Result<ProbeOutcome, Error> {
        crate::certify::attempt_with_point_preferring(&(self.cp_at)(h), 0.0, self.preferred_jump)
    }

    fn solves_at_once(&self) -> usize {
        self.at_once
    }

    fn record(&mut self, outcomes: Vec<(f64, ProbeOutcome)>) {
        self.preferred_jump = last_verified_jump(&outcomes).or(self.preferred_jump);
        let (cp_at, cap) = (self.cp_at, self.upper_bound);
        let best = &mut self.best;
        let (solves, seconds) = (&mut self.solves, &mut self.solver_seconds);
        self.bracket.record(solves, seconds, outcomes, |b, h, out| {
            let (h, extended) = extend_period(cp_at, h, &out.x, cap);
            if b.lo.is_none_or(|lo| h > lo) {
                b.lo = Some(h);
                *best = Some(extended.unwrap_or(out.evidence));
            }
        });
        self.close_if_capped();
    }
}
