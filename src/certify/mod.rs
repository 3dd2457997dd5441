//! `nse-check certify`: a verified LMI certificate of an exponential rate for linear-quadratic
//! games with box constraints (proofs/certify.md).
//!
//! For a rate γ the SDP of `sdp` looks for a quadratic Lyapunov function (W, or the
//! clock-dependent P(s) of [`sampled`] for the loop with checks every h), slope multipliers
//! λ ≥ 0 for the projection and, for a trigger, S-procedure multipliers τ ≥ 0 for
//! (no_trigger_con), so that every block of [`problem::CertProblem`] is positive definite;
//! [`verify`] then proves every block from the binary64 numbers with a rounding-covering margin.
//! Only a verified certificate counts; the best rate is found by k-section ([`search`]),
//! concurrently with the σ-scale search (event mode) and the check-period search (periodic and
//! event modes). Then ‖z(t)‖ ≤ C e^{−γt} along (c_x_dyn_et)–(c_y_dyn_et), z = (x − x*,
//! y − 1 ⊗ x*), for the loop the mode names.

// `!(x > 0.0)` on purpose throughout: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod block;
pub mod linear;
pub mod lmi;
pub mod problem;
pub mod sampled;
#[cfg(feature = "sdp")]
pub mod sdp;
pub mod search;
pub mod verify;

use crate::config::Problem;
use crate::game::PseudoGradient;
use lmi::{EventData, LqSystem, WStructure};
use nalgebra::{DMatrix, DVector};
pub use problem::{proved_rate, verify_solution, BlockEvidence, BlockRole, CertProblem, LmiKind};
use sampled::SampledLaw;
use serde::Serialize;
use thiserror::Error;

/// Why the certify engine could not run.
#[derive(Debug, Error)]
pub enum CertifyError {
    /// The game is not linear-quadratic (F(x) = M x + b).
    #[error("certify needs a linear-quadratic game (F(x) = M x + b); model {model} with these parameters is not (spectrum_access needs tau = 1)")]
    NotLinearQuadratic { model: &'static str },
    /// This build has no SDP solver.
    #[error("certify needs Clarabel's SDP cones: install libopenblas-dev libgfortran-12-dev and build with `cargo build --release --features sdp`")]
    NoSdp,
    /// The SDP solver failed (it could not be set up, or it panicked).
    #[error("computation failed: {0}")]
    Solver(String),
    /// Two computations that must agree do not (a bug in one of them).
    #[error("computation failed: {0}")]
    Inconsistent(String),
}

/// Clarabel's status of one solve, as reported (`""` for a point that was not solved for).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolverStatus {
    /// No solve (a point checked as it is, e.g. a certificate re-checked at another rate).
    #[default]
    #[serde(rename = "")]
    NotSolved,
    Solved,
    AlmostSolved,
    PrimalInfeasible,
    AlmostPrimalInfeasible,
    DualInfeasible,
    AlmostDualInfeasible,
    MaxIterations,
    MaxTime,
    NumericalError,
    InsufficientProgress,
    /// Stopped by the termination callback at the first (nearly) feasible iterate.
    StoppedAtFeasibleIterate,
    /// Any other status.
    Unsolved,
}

impl SolverStatus {
    /// The JSON spelling.
    pub fn name(self) -> &'static str {
        match self {
            SolverStatus::NotSolved => "",
            SolverStatus::Solved => "solved",
            SolverStatus::AlmostSolved => "almost_solved",
            SolverStatus::PrimalInfeasible => "primal_infeasible",
            SolverStatus::AlmostPrimalInfeasible => "almost_primal_infeasible",
            SolverStatus::DualInfeasible => "dual_infeasible",
            SolverStatus::AlmostDualInfeasible => "almost_dual_infeasible",
            SolverStatus::MaxIterations => "max_iterations",
            SolverStatus::MaxTime => "max_time",
            SolverStatus::NumericalError => "numerical_error",
            SolverStatus::InsufficientProgress => "insufficient_progress",
            SolverStatus::StoppedAtFeasibleIterate => "stopped_at_feasible_iterate",
            SolverStatus::Unsolved => "unsolved",
        }
    }
}

/// `--mode`: which loop the certificate is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CertifyMode {
    /// The idealisation e = 0, h → 0: every player broadcasts at every instant (continuous
    /// broadcasting); not the loop as it is run.
    Continuous,
    /// The periodic law as run: every player broadcasts at every check, checks every
    /// `check_period`, x̂ and ŷ held in between.
    Periodic,
    /// The configured σ_i of (eq: rho) under (ET_law) as run: the trigger checked every
    /// `check_period` on the pre-update state, x̂ and ŷ held in between.
    Event,
}

impl CertifyMode {
    pub fn name(self) -> &'static str {
        match self {
            CertifyMode::Continuous => "continuous",
            CertifyMode::Periodic => "periodic",
            CertifyMode::Event => "event",
        }
    }

    /// A check period is part of the model (periodic and event modes).
    pub fn is_sampled(self) -> bool {
        self != CertifyMode::Continuous
    }
}

/// Evidence of one verification. The `*_w` fields are about the Lyapunov blocks (W, or P(0)
/// and P(h): the smallest margin, the largest norm bound), the `*_phi` fields about the other
/// blocks (−Φ_γ, or the flow and jump blocks: the smallest decay margin, the largest rounding
/// bound and shift); `blocks` has each block on its own.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Evidence {
    /// The rate γ of the LMI that was checked.
    pub gamma: f64,
    /// The γ the SDP was solved at: below `gamma` when the same point was re-checked at a
    /// larger rate ([`search::extend_rate`]).
    pub solved_at_gamma: f64,
    /// The check period h of the sampled loop (periodic and event modes).
    pub check_period: Option<f64>,
    /// Clarabel's status for this γ (of the last run).
    pub solver_status: SolverStatus,
    /// Iterations and seconds summed over the runs.
    pub solver_iterations: u32,
    pub solver_seconds: f64,
    /// Clarabel runs for this γ: 1, or 2 when a run stopped at its first feasible iterate did
    /// not verify and a converged run followed.
    pub solver_runs: u32,
    pub verified: bool,
    /// min λ_min of the Lyapunov matrices in floating point (report only).
    pub lambda_min_w: f64,
    /// min λ_min of the other blocks (−Φ_γ; flow and jump) in floating point (report only).
    pub lambda_min_neg_phi: f64,
    /// Proved: every Lyapunov matrix ⪰ margin · I (0 means ≻ 0 only).
    pub w_margin_proved: f64,
    /// Proved: every decay block ⪰ margin · I (−Φ_γ, or −Ψ_γ(0) and −Ψ_γ(h)).
    pub phi_margin_proved: f64,
    /// Largest rigorous bound of ‖G_exact − G_computed‖₂ over the blocks (rounding in forming).
    pub phi_forming_error: f64,
    /// Largest Cholesky shift over the non-Lyapunov blocks.
    pub phi_cholesky_shift: f64,
    /// Upper bound of λ_max of every Lyapunov matrix (Frobenius norm, rounded up).
    pub lambda_max_w_bound: f64,
    /// ζ, the weight of Σδ_i(0) in the envelope (event modes; see [`CertProblem::zeta_at`]).
    pub zeta: Option<f64>,
    /// max_i τ_i K_i (event modes).
    pub tau_k_max: Option<f64>,
    /// The relative error, in unit roundoffs, allowed in every data value
    /// ([`lmi::LqSystem::data_units`]; 2 unless an in-degree is not summed exactly).
    pub data_rounding_units: usize,
    /// Every block's verification.
    pub blocks: Vec<BlockEvidence>,
    /// Why it is not verified.
    pub failure: Option<String>,
}

/// Largest certified rate and its evidence.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct RateResult {
    /// The verified rate: ‖z(t)‖ ≤ C e^{−rate·t}; `None` when nothing verified.
    pub rate: Option<f64>,
    /// Upper bound of any certificate: min over the slope-0 and slope-1 loops (continuous:
    /// −spectral abscissa; sampled: −ln ρ(Φ(h))/h of the periodic loop), and η/2 with a trigger.
    pub rate_upper_bound: f64,
    /// SDP solves of the rate search (each one or two Clarabel runs).
    pub sdp_solves: usize,
    /// Clarabel's seconds summed over those solves (two at a time, or one at a time for large
    /// SDPs: [`CertProblem::solves_at_once`]).
    pub solver_seconds: f64,
    /// Evidence of the best verified γ, or of the first failure.
    pub evidence: Option<Evidence>,
}

/// One SDP solve at γ and its verification: first a fast run stopped at the first (nearly)
/// feasible iterate ([`sdp::SolveDepth::FirstFeasible`]); unless its point verifies or Clarabel
/// found the problem primal infeasible (a Farkas certificate, tested on the iterate with the same
/// tolerances as in a converged run), a converged run with the solver's full settings follows.
/// So no failure of the fast run is reported unless the converged run would report it too.
/// The sampled block certificates have two choices of solver variables
/// ([`CertProblem::solver_variables`]); a failure on the first without a proof of infeasibility
/// is tried once more, the same two runs on the other.
#[cfg(feature = "sdp")]
pub fn attempt(cp: &CertProblem, gamma: f64) -> Result<Evidence, CertifyError> {
    Ok(attempt_with_point(cp, gamma)?.evidence)
}

/// [`attempt`], also returning the solver's point (that of the run the evidence is about).
#[cfg(feature = "sdp")]
pub fn attempt_with_point(
    cp: &CertProblem,
    gamma: f64,
) -> Result<search::ProbeOutcome, CertifyError> {
    attempt_with_point_preferring(cp, gamma, None)
}

/// [`attempt_with_point`] trying the jump normalisation `preferred` first when it is one of
/// `cp`'s ([`CertProblem::jump_scales`]), then the others in their order: the searches pass the
/// one that verified last, so that a problem that needs J = 1e6 does not pay for the failing
/// normalisations at every probe. Only the cost and which point is found depend on it.
#[cfg(feature = "sdp")]
pub fn attempt_with_point_preferring(
    cp: &CertProblem,
    gamma: f64,
    preferred: Option<f64>,
) -> Result<search::ProbeOutcome, CertifyError> {
    let scales = cp.jump_scales();
    let first = preferred.filter(|p| scales.contains(p));
    let order = first
        .into_iter()
        .chain(scales.iter().copied().filter(|&j| Some(j) != first));
    // each jump normalisation in turn until one verifies (Clarabel's infeasibility is not a
    // proof here, see `problem::JUMP_RESCALE_BELOW`); the evidence of whichever run came last,
    // with every run counted
    let mut earlier: Option<Evidence> = None;
    let mut outcome = None;
    for jump_scale in order {
        let mut attempt = attempt_posed(cp, gamma, jump_scale)?;
        if let Some(e) = &earlier {
            attempt.add_runs(e);
        }
        let verified = attempt.evidence.verified;
        earlier = Some(attempt.evidence.clone());
        outcome = Some(attempt);
        if verified {
            break;
        }
    }
    outcome
        .map(Attempt::into_probe)
        .ok_or_else(|| CertifyError::Inconsistent("no jump normalisation to try".into()))
}

/// [`attempt_with_point`] at one jump normalisation: the solver variables of
/// [`CertProblem::solver_variables`], and for a sampled block certificate that failed without a
/// proof of infeasibility once more on the other ones.
#[cfg(feature = "sdp")]
fn attempt_posed(cp: &CertProblem, gamma: f64, jump_scale: f64) -> Result<Attempt, CertifyError> {
    let posing = |variables| sdp::Posing {
        variables,
        jump_scale,
    };
    let primary = cp.solver_variables();
    let first = attempt_on(cp, gamma, posing(primary))?;
    if first.evidence.verified || first.primal_infeasible || !cp.has_clock_variables() {
        return Ok(first);
    }
    let other = match primary {
        sdp::SolverVariables::Nodes => sdp::SolverVariables::Clock,
        sdp::SolverVariables::Clock => sdp::SolverVariables::Nodes,
    };
    let mut second = attempt_on(cp, gamma, posing(other))?;
    second.add_runs(&first.evidence);
    Ok(second)
}

/// [`attempt_with_point`] posed one way: the early-stopped run, then (unless it verified or
/// proved infeasibility) the converged one.
#[cfg(feature = "sdp")]
fn attempt_on(cp: &CertProblem, gamma: f64, posing: sdp::Posing) -> Result<Attempt, CertifyError> {
    let first = attempt_at_depth(cp, gamma, sdp::SolveDepth::FirstFeasible, posing)?;
    if first.evidence.verified || first.primal_infeasible {
        return Ok(first);
    }
    let mut converged = attempt_at_depth(cp, gamma, sdp::SolveDepth::Converged, posing)?;
    converged.add_runs(&first.evidence);
    Ok(converged)
}

#[cfg(feature = "sdp")]
impl Attempt {
    /// Counts the solver runs of `earlier` into this attempt's evidence.
    fn add_runs(&mut self, earlier: &Evidence) {
        self.evidence.solver_runs += earlier.solver_runs;
        self.evidence.solver_iterations += earlier.solver_iterations;
        self.evidence.solver_seconds += earlier.solver_seconds;
    }
    fn into_probe(self) -> search::ProbeOutcome {
        search::ProbeOutcome {
            evidence: self.evidence,
            x: self.x,
            jump_scale: self.jump_scale,
        }
    }
}

#[cfg(feature = "sdp")]
struct Attempt {
    evidence: Evidence,
    x: Vec<f64>,
    primal_infeasible: bool,
    jump_scale: f64,
}

/// One Clarabel run at γ to the given depth, verified.
#[cfg(feature = "sdp")]
fn attempt_at_depth(
    cp: &CertProblem,
    gamma: f64,
    depth: sdp::SolveDepth,
    posing: sdp::Posing,
) -> Result<Attempt, CertifyError> {
    let out = sdp::solve_with(cp, gamma, depth, posing)?;
    let mut ev = verify_solution(cp, &out.x, gamma);
    let x = out.x;
    ev.solver_status = out.status;
    ev.solver_iterations = out.iterations;
    ev.solver_seconds = out.solve_time;
    ev.solver_runs = 1;
    Ok(Attempt {
        primal_infeasible: out.primal_infeasible,
        evidence: ev,
        x,
        jump_scale: posing.jump_scale,
    })
}

/// Without the `sdp` feature there is no solver.
#[cfg(not(feature = "sdp"))]
pub fn attempt(_cp: &CertProblem, _gamma: f64) -> Result<Evidence, CertifyError> {
    Err(sdp_missing())
}

/// Without the `sdp` feature there is no solver.
#[cfg(not(feature = "sdp"))]
pub fn attempt_with_point_preferring(
    _cp: &CertProblem,
    _gamma: f64,
    _preferred: Option<f64>,
) -> Result<search::ProbeOutcome, CertifyError> {
    Err(sdp_missing())
}

/// Without the `sdp` feature there is no solver.
#[cfg(not(feature = "sdp"))]
pub fn attempt_with_point(
    _cp: &CertProblem,
    _gamma: f64,
) -> Result<search::ProbeOutcome, CertifyError> {
    Err(sdp_missing())
}

/// The error of a build without the `sdp` feature.
pub fn sdp_missing() -> CertifyError {
    CertifyError::NoSdp
}

/// The largest verified rate: γ = 0 first (nothing is certifiable when it fails, by
/// monotonicity in γ) beside a speculative probe at a quarter of the upper bound, then
/// k-section of [verified rate, smallest failed γ] in rounds of [`search::PROBES_PER_ROUND`]
/// concurrent solves until the bracket is at most ub·2^(−steps) wide: the resolution of
/// `steps` halvings of [0, ub], as the plain bisection had.
pub fn best_rate(cp: &CertProblem, steps: usize) -> Result<RateResult, CertifyError> {
    let mut rs = search::RateSearch::new(cp, steps);
    search::run_rounds(&mut [&mut rs], None)?;
    Ok(rate_result(rs))
}

pub fn rate_result(rs: search::RateSearch<'_>) -> RateResult {
    let verified = rs.best.is_some();
    RateResult {
        rate: verified.then_some(rs.lo),
        rate_upper_bound: rs.upper_bound,
        sdp_solves: rs.solves,
        solver_seconds: rs.solver_seconds,
        evidence: if verified { rs.best } else { rs.first_failure },
    }
}

/// C of ‖z(t)‖ ≤ C e^{−γt} for ‖z(0)‖ = 1: √(V(0)/λ_min(W)) with V(0) ≤ ‖W‖ + ζ Σ_i δ_i(0)
/// (the bound [`time_to_epsilon`] inverts).
pub fn decay_constant(cp: &CertProblem, ev: &Evidence, rate: f64, delta_sum0: f64) -> Option<f64> {
    if !(rate > 0.0) || !(ev.w_margin_proved > 0.0) {
        return None;
    }
    let zeta = cp.zeta_at(ev.tau_k_max, rate)?;
    let c = (cp.envelope_gain() * (ev.lambda_max_w_bound + zeta * delta_sum0) / ev.w_margin_proved)
        .sqrt();
    c.is_finite().then_some(c)
}

/// Time after which ‖z(t)‖ ≤ ε for ‖z(0)‖ = 1, from the verified bounds
/// λ_min ≥ w_margin, λ_max ≤ ‖·‖_F of the Lyapunov matrices and V(0) ≤ λ_max + ζ Σ δ_i(0)
/// (ζ at the reported rate, [`CertProblem::zeta_at`]).
pub fn time_to_epsilon(
    cp: &CertProblem,
    ev: &Evidence,
    rate: f64,
    eps: f64,
    delta_sum0: f64,
) -> Option<f64> {
    if !(rate > 0.0) || !(ev.w_margin_proved > 0.0) {
        return None;
    }
    let zeta = cp.zeta_at(ev.tau_k_max, rate)?;
    let v0 = cp.envelope_gain() * (ev.lambda_max_w_bound + zeta * delta_sum0);
    // ln(1/ε) as −ln ε: 1/ε overflows for ε below 1/f64::MAX (ε = 1e-320 is valid input)
    let t = (-eps.ln() + 0.5 * (v0 / ev.w_margin_proved).ln()) / rate;
    Some(t.max(0.0))
}

/// The LQ data of a problem, or exit 2 for other games.
pub fn lq_data(problem: &Problem) -> Result<(DMatrix<f64>, DVector<f64>), CertifyError> {
    problem
        .game
        .cost
        .affine()
        .ok_or_else(|| CertifyError::NotLinearQuadratic {
            model: problem.game.cost.name(),
        })
}

/// K_i = (ln κ − ln a)/c_i: the largest δ slack (δ_i/c_i)(ln κ − ln ξ_i) of (no_trigger_con)
/// per unit δ_i, since ξ_i > a.
pub fn k_delta(problem: &Problem) -> Vec<f64> {
    let alg = &problem.algorithm;
    alg.c
        .iter()
        .map(|c| (alg.kappa.ln() - alg.a.ln()) / c)
        .collect()
}

/// The certificate problem of `mode` at (α, β), σ_i · `sigma_scale` and check period `h`, with
/// P(s) linear on `segments` clock segments.
#[allow(clippy::too_many_arguments)] // the configuration's axes, each varied by some search
pub fn cert_problem(
    problem: &Problem,
    m: &DMatrix<f64>,
    alpha: f64,
    beta: f64,
    mode: CertifyMode,
    sigma_scale: f64,
    structure: WStructure,
    h: f64,
    segments: usize,
) -> CertProblem {
    let alg = &problem.algorithm;
    let sys = LqSystem::new(m.clone(), &problem.network, alpha, beta);
    let sigma = || -> Vec<f64> { alg.sigma.iter().map(|s| s * sigma_scale).collect() };
    match mode {
        CertifyMode::Continuous => {
            CertProblem::new(sys, structure, None, alg.eta, k_delta(problem))
        }
        CertifyMode::Periodic if structure == WStructure::Block => {
            CertProblem::sampled_block(sys, h, segments, alg.eta, k_delta(problem))
        }
        CertifyMode::Periodic => CertProblem::sampled_with_segments(
            sys,
            structure,
            h,
            SampledLaw::Periodic,
            alg.eta,
            k_delta(problem),
            segments,
        ),
        CertifyMode::Event if structure == WStructure::Block => {
            CertProblem::sampled_block_event(sys, h, segments, sigma(), alg.eta, k_delta(problem))
        }
        CertifyMode::Event => CertProblem::sampled_with_segments(
            sys,
            structure,
            h,
            SampledLaw::Event(EventData { sigma: sigma() }),
            alg.eta,
            k_delta(problem),
            segments,
        ),
    }
}

pub use search::{PERIOD_RTOL, SIGMA_SCALE_RTOL};

/// How the solves ran, for reports: "two at a time", or "one at a time, two threads each" for
/// large SDPs ([`CertProblem::solves_at_once`]).
pub fn at_once_words(solves_at_once: usize) -> &'static str {
    if solves_at_once >= 2 {
        "two at a time"
    } else {
        "one at a time, two threads each"
    }
}

/// `certify`'s options as the size estimate sees them.
pub fn workload(
    mode: CertifyMode,
    structure: WStructure,
    clock_segments: Option<usize>,
) -> crate::config::limits::CertifyWork {
    use crate::config::limits::{self, CertifyLoop, CertifyStructure};
    limits::CertifyWork {
        mode: match mode {
            CertifyMode::Continuous => CertifyLoop::Continuous,
            CertifyMode::Periodic => CertifyLoop::Periodic,
            CertifyMode::Event => CertifyLoop::Event,
        },
        structure: match structure {
            WStructure::Star => CertifyStructure::Star,
            WStructure::Full => CertifyStructure::Full,
            WStructure::Block => CertifyStructure::Block,
            WStructure::Auto => CertifyStructure::Auto {
                block_from: WStructure::block_from(mode),
            },
        },
        clock_segments: clock_segments.unwrap_or(1),
    }
}
