//! The one-dimensional searches of `certify` — the best rate γ ([`RateSearch`]), the largest σ
//! scale s ([`SigmaSearch`]) and the largest check period h ([`PeriodSearch`]) — run in rounds
//! of at most [`PROBES_PER_ROUND`] SDP solves, solved concurrently (proofs/certify.md, §2 and
//! §7).
//!
//! Determinism: which probes a round solves depends only on the results of earlier rounds, never
//! on which solve finishes first or on the number of threads (the round size is a constant, not
//! the core count: [`PROBES_PER_ROUND`], or 1 for SDPs large enough that two at once would
//! double a peak of gigabytes, decided from the problem's size alone by
//! [`CertProblem::solves_at_once`]), so the same input gives the same rates on any machine. Each
//! SDP runs on one thread, or on two when it is solved alone (`sdp::settings`: faer's
//! factorisation; OpenBLAS single-threaded).
//!
//! Every verified probe is first extended ([`extend_rate`], [`extend_sigma`]): the same
//! (W, λ, τ) is checked again, a posteriori and rigorously, at the largest γ (or s) it still
//! covers by a floating-point generalised-eigenvalue estimate. That moves the verified end of a
//! bracket further than the margin of [`super::proved_rate`], at the cost of one more
//! verification and no solve.

// `!(x > 0.0)` on purpose: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::problem::BlockSpec;
use super::{CertProblem, Evidence};
use crate::certify::CertifyError as Error;
use nalgebra::DMatrix;
use rayon::prelude::*;

mod period;
mod rate;
mod sigma;

pub use period::{extend_period, PeriodSearch, PERIOD_RTOL, PERIOD_SEARCH_MIN};
pub use rate::{extend_rate, RateSearch};
pub use sigma::{extend_sigma, SigmaSearch, SIGMA_SCALE_MAX, SIGMA_SCALE_MIN, SIGMA_SCALE_RTOL};

/// SDP solves per round. Fixed (not the core count) so that the probes, hence the rates, never
/// depend on the machine; 2 fills the 2 cores this tool is sized for.
pub const PROBES_PER_ROUND: usize = 2;

/// Fraction of the estimated generalised-eigenvalue step used by the extensions, so that the
/// re-check has some room for the rounding of the estimate.
const EXTENSION_FRACTION: f64 = 0.95;

/// A solved and verified probe: the evidence and the solver's point.
pub struct ProbeOutcome {
    pub evidence: Evidence,
    pub x: Vec<f64>,
    /// The jump normalisation of the run reported (`sdp::Posing::jump_scale`; 1 for every LMI
    /// posed one way). A search tries the last one that verified first at its next probes.
    pub jump_scale: f64,
}

/// The jump normalisation of the last verified outcome of a round (in probe order), which the
/// search tries first at its next probes; `None` when none verified.
fn last_verified_jump(outcomes: &[(f64, ProbeOutcome)]) -> Option<f64> {
    outcomes
        .iter()
        .rev()
        .find(|(_, o)| o.evidence.verified)
        .map(|(_, o)| o.jump_scale)
}

/// One of the searches: proposes the probes of the next round and records their outcomes.
pub trait Search: Sync {
    /// At most `slots` points the search needs next (fewer when fewer finish it); none when it
    /// is finished.
    fn next_probes(&self, slots: usize) -> Vec<f64>;
    /// Up to `slots` points inside the current bracket, also past the search's resolution: what
    /// a slot of a round that runs anyway can refine at no cost in time.
    fn refining_probes(&self, slots: usize) -> Vec<f64>;
    /// Solves one probe (called concurrently).
    fn solve(&self, point: f64) -> Result<ProbeOutcome, Error>;
    /// How many of this search's probes are solved at once ([`CertProblem::solves_at_once`]).
    fn solves_at_once(&self) -> usize;
    /// Records the outcomes of a round, in the order of `next_probes`.
    fn record(&mut self, outcomes: Vec<(f64, ProbeOutcome)>);
}

/// Runs rounds until every search is finished, or `max_rounds`. In a round the active searches
/// share [`PROBES_PER_ROUND`] slots (earlier searches get the remainder), or one slot when a
/// search's SDPs are solved one at a time ([`Search::solves_at_once`]); all probes of the round
/// are solved concurrently, and their outcomes recorded in a fixed order.
/// Returns whether any probe was solved.
pub fn run_rounds(
    searches: &mut [&mut dyn Search],
    max_rounds: Option<usize>,
) -> Result<bool, Error> {
    let mut round = 0;
    let mut solved = false;
    while max_rounds.is_none_or(|m| round < m) {
        round += 1;
        // slots: split evenly among the searches that still want probes
        let wanting: Vec<usize> = (0..searches.len())
            .filter(|&i| !searches[i].next_probes(PROBES_PER_ROUND).is_empty())
            .collect();
        if wanting.is_empty() {
            break;
        }
        let slots = wanting
            .iter()
            .map(|&i| searches[i].solves_at_once())
            .fold(PROBES_PER_ROUND, usize::min)
            .max(1);
        solved = true;
        // fair shares first; a search that needs fewer (one probe finishes it) leaves its
        // slots to the others, in order: first to what they need, then to refine any bracket
        let mut plan: Vec<(usize, Vec<f64>)> = Vec::new();
        for (k, &i) in wanting.iter().enumerate() {
            let share = slots / wanting.len() + usize::from(k < slots % wanting.len());
            // every wanting search gets a probe, except that a round of one solve (large SDPs)
            // serves the searches in order
            let share = if slots == 1 && k > 0 { 0 } else { share.max(1) };
            plan.push((i, searches[i].next_probes(share)));
        }
        let mut spare = slots.saturating_sub(plan.iter().map(|p| p.1.len()).sum());
        for refine in [false, true] {
            for i in 0..searches.len() {
                if spare == 0 {
                    break;
                }
                let k = plan.iter().position(|p| p.0 == i).unwrap_or_else(|| {
                    plan.push((i, Vec::new()));
                    plan.len() - 1
                });
                let have = plan[k].1.len();
                let more = if refine {
                    searches[i].refining_probes(have + spare)
                } else {
                    searches[i].next_probes(have + spare)
                };
                if more.len() > have {
                    spare -= more.len() - have;
                    plan[k].1 = more;
                }
            }
        }
        plan.sort_by_key(|p| p.0);
        let jobs: Vec<(usize, f64)> = plan
            .into_iter()
            .flat_map(|(i, probes)| probes.into_iter().map(move |p| (i, p)))
            .collect();
        let shared: Vec<&dyn Search> = searches.iter().map(|s| &**s as &dyn Search).collect();
        let results: Vec<Result<ProbeOutcome, Error>> =
            jobs.par_iter().map(|&(i, p)| shared[i].solve(p)).collect();
        let mut per_search: Vec<Vec<(f64, ProbeOutcome)>> =
            (0..searches.len()).map(|_| Vec::new()).collect();
        for (&(i, p), r) in jobs.iter().zip(results) {
            per_search[i].push((p, r?));
        }
        for (i, outcomes) in per_search.into_iter().enumerate() {
            if !outcomes.is_empty() {
                searches[i].record(outcomes);
            }
        }
    }
    Ok(solved)
}

/// `k` points strictly inside (lo, hi): evenly spaced, or evenly in log scale when hi > 4 lo
/// (a bracket from a loose upper bound: the boundary is usually much nearer lo).
fn interior_points(lo: f64, hi: f64, k: usize, geometric: bool) -> Vec<f64> {
    (1..=k)
        .map(|i| {
            let t = i as f64 / (k + 1) as f64;
            if geometric && lo > 0.0 {
                lo * (hi / lo).powf(t)
            } else {
                lo + (hi - lo) * t
            }
        })
        .collect()
}

/// Floating-point estimate of the largest t with A − tΔ ≻ 0, given A ≻ 0 (∞ when Δ ⪯ 0):
/// 1/λ_max of the pencil (Δ, A). Only a guess for where to re-check; never part of a proof.
/// From [`crate::certify::verify::LAMBDA_MIN_BY_LANCZOS_FROM`] on by Lanczos
/// ([`crate::lyapunov::dense::pencil_top_eigenvalue`]: at 50 players, dimension 2600, the
/// dense route's two triangular solves and eigenvalues cost tens of seconds a block).
fn gevp_step(a: &DMatrix<f64>, delta: &DMatrix<f64>) -> Option<f64> {
    let lmax = if a.nrows() >= crate::certify::verify::LAMBDA_MIN_BY_LANCZOS_FROM {
        use crate::lyapunov::dense::{pencil_top_eigenvalue, to_faer};
        pencil_top_eigenvalue(to_faer(a).as_ref(), to_faer(delta).as_ref())?
    } else {
        dense_pencil_top_eigenvalue(a, delta)?
    };
    if !lmax.is_finite() {
        return None;
    }
    Some(if lmax > 0.0 {
        1.0 / lmax
    } else {
        f64::INFINITY
    })
}

/// λ_max(L⁻¹ Δ L⁻ᵀ), A = L Lᵀ, from all its eigenvalues (nalgebra).
fn dense_pencil_top_eigenvalue(a: &DMatrix<f64>, delta: &DMatrix<f64>) -> Option<f64> {
    let chol = a.clone().cholesky()?;
    // M = L⁻¹ Δ L⁻ᵀ
    let linv_delta = chol.l().solve_lower_triangular(delta)?;
    let m = chol
        .l()
        .solve_lower_triangular(&linv_delta.transpose())?
        .transpose();
    let m = (&m + m.transpose()) * 0.5;
    Some(m.symmetric_eigenvalues().max())
}

/// The smallest step t over the blocks with a slope D_b, for which every G_b − t D_b ≻ 0 (a
/// floating-point estimate, [`gevp_step`]); ∞ when no block has a slope, `None` when an
/// estimate fails. `slope` gives D_b for a block of `cp` at the clamped values.
fn extension_step(
    cp: &CertProblem,
    values: &[f64],
    gamma: f64,
    slope: &dyn Fn(&BlockSpec) -> Option<DMatrix<f64>>,
) -> Option<f64> {
    let mut step = f64::INFINITY;
    for spec in cp.blocks() {
        if let Some(d) = slope(&spec) {
            let g = cp.block_with_rounding(&spec, values, gamma).0;
            step = step.min(gevp_step(&g, &d)?);
        }
    }
    Some(step)
}

/// The bracket of a search over a positive scale whose verified values are taken to form an
/// interval from below (the σ scale, the check period): `lo` the largest verified value, `hi`
/// the smallest failed one above it (or the top of the search). Without hi it expands by
/// doubling from lo, without lo it contracts by quartering from hi, and with both it is
/// k-sectioned geometrically until hi ≤ (1 + rtol)·lo.
#[derive(Debug, Clone, Copy)]
struct ScaleBracket {
    lo: Option<f64>,
    hi: Option<f64>,
    /// The relative resolution.
    rtol: f64,
    /// Expansion probes only while lo ≤ `ceiling`, and none above 2·`ceiling`.
    ceiling: f64,
    /// No contraction probe below `floor`.
    floor: f64,
}

impl ScaleBracket {
    /// [`Search::next_probes`] of the bracket.
    fn next_probes(&self, slots: usize) -> Vec<f64> {
        match (self.lo, self.hi) {
            (Some(lo), None) => (1..=slots)
                .map(|i| lo * 2f64.powi(i as i32))
                .filter(|&s| lo <= self.ceiling && s <= 2.0 * self.ceiling)
                .collect(),
            (None, Some(hi)) => (0..slots)
                .map(|i| hi * 0.5 * 0.25f64.powi(i as i32))
                .filter(|&s| s >= self.floor)
                .collect(),
            (Some(lo), Some(hi)) if hi > (1.0 + self.rtol) * lo => {
                // one geometric midpoint finishes a ratio of at most (1 + rtol)²
                let k = if hi <= (1.0 + self.rtol).powi(2) * lo {
                    1
                } else {
                    slots
                };
                interior_points(lo, hi, k, true)
            }
            _ => Vec::new(),
        }
    }

    /// [`Search::refining_probes`] of the bracket.
    fn refining_probes(&self, slots: usize) -> Vec<f64> {
        match (self.lo, self.hi) {
            (Some(lo), Some(hi)) if hi > lo => interior_points(lo, hi, slots, true),
            _ => self.next_probes(slots),
        }
    }

    /// Records a round: counts the solves and Clarabel's seconds, hands every verified probe
    /// to `verified` (which extends it and may raise lo), then sets hi to the smallest of the
    /// failed probes and the old hi that lies above lo.
    fn record(
        &mut self,
        solves: &mut usize,
        solver_seconds: &mut f64,
        outcomes: Vec<(f64, ProbeOutcome)>,
        mut verified: impl FnMut(&mut Self, f64, ProbeOutcome),
    ) {
        let mut failures = Vec::new();
        for (point, out) in outcomes {
            *solves += 1;
            *solver_seconds += out.evidence.solver_seconds;
            if out.evidence.verified {
                verified(self, point, out);
            } else {
                failures.push(point);
            }
        }
        if let Some(h) = self.hi {
            failures.push(h);
        }
        self.hi = failures
            .into_iter()
            .filter(|&f| self.lo.is_none_or(|lo| f > lo))
            .reduce(f64::min);
    }
}
