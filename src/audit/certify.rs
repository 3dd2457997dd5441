//! `nse-check certify`: the certificate problem of the configured loop, the rate search
//! concurrently with the σ-scale and check-period searches ([`crate::certify`]), the (α, β)
//! grid, and what the certificate is compared with: Theorem 1 as published, x*, the
//! linearisation, an ODE simulation and the simulator of `nse-check simulate`.

// `!(x > 0.0)` on purpose: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::certify::lmi::{LqSystem, WStructure};
use crate::certify::{
    cert_problem, decay_constant, linear, lq_data, proved_rate, rate_result, sampled, sdp_missing,
    search, time_to_epsilon, CertProblem, CertifyError, CertifyMode, Evidence, RateResult,
};
use crate::config::{Problem, TriggerKind};
use crate::report::fmt_num;
use crate::sim::SimOptions;
use crate::Error;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::collections::BTreeMap;

/// The check period `certify` uses when the file has no `[simulation]` table (the default of
/// `simulation.check_period`).
pub const DEFAULT_CHECK_PERIOD: f64 = 0.025;

/// Options of `nse-check certify`.
#[derive(Debug, Clone)]
pub struct CertifyOptions {
    pub mode: CertifyMode,
    /// Also tabulate the certified rate over an (α, β) grid.
    pub grid: bool,
    pub structure: WStructure,
    /// Resolution of the rate search: the bracket ends at most ub·2^(−steps) wide, as after
    /// `steps` halvings of [0, ub] (0: γ = 0 only).
    pub bisection_steps: usize,
    /// Target of the time-to-ε figure: ‖z(t)‖ ≤ ε for ‖z(0)‖ = 1.
    pub epsilon: f64,
    /// Compute the σ-scale (event mode).
    pub sigma_scale: bool,
    /// The check period h of the periodic and event modes; `None`: `simulation.check_period`,
    /// or [`DEFAULT_CHECK_PERIOD`] without a `[simulation]` table.
    pub check_period: Option<f64>,
    /// Search the largest verified check period h_max (periodic and event modes).
    pub period_search: bool,
    /// Clock segments of P(s) (periodic and event modes); `None`: [`sampled::segments_for`]
    /// at the configured h, [`sampled::DEFAULT_SEGMENTS`] in the check-period search.
    pub clock_segments: Option<usize>,
    /// Run the comparison simulations (the continuous ODE and `nse-check simulate` at the file's
    /// law); x*, its residual and the linearised rate are computed either way.
    pub simulations: bool,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        Self {
            mode: CertifyMode::Event,
            grid: false,
            structure: WStructure::Auto,
            bisection_steps: 8,
            epsilon: 1e-3,
            sigma_scale: true,
            check_period: None,
            period_search: true,
            clock_segments: None,
            simulations: true,
        }
    }
}

/// The multipliers of the grid: α·a and β·b for a, b in this list (5 × 5 cells).
pub const GRID_FACTORS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// One grid cell.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct GridCell {
    pub alpha: f64,
    pub beta: f64,
    /// The best verified rate at the configured σ_i (`null`: not certified).
    pub rate: Option<f64>,
    pub verified: bool,
    /// Event mode: the largest verified scale s of the configured σ_i at this α, β (γ = 0, the
    /// same search as `sigma_scale_max`); `null` in the other modes, with `--no-sigma-scale`,
    /// or when no s ≥ 1e-4 is verified.
    pub sigma_scale: Option<f64>,
}

/// One cell of the grid away from the configured point: the rate search at its (α, β) and the
/// configured σ_i (at most 7 halvings), with the σ-scale search beside it when `sigma` (event
/// mode), run as `certify` runs them at that α, β without the check-period search; `at(s)` is
/// the cell's certificate problem at σ scale s.
fn grid_cell(
    at: &(dyn Fn(f64) -> CertProblem + Sync),
    alpha: f64,
    beta: f64,
    options: &CertifyOptions,
    sigma: bool,
) -> Result<GridCell, CertifyError> {
    let cp = at(1.0);
    let mut rs = search::RateSearch::new(&cp, options.bisection_steps.min(7));
    search::run_rounds(&mut [&mut rs], Some(1))?;
    let mut ss = (sigma && options.sigma_scale)
        .then(|| search::SigmaSearch::new(at, rs.zero_point.as_deref()));
    run_searches(
        &mut rs,
        ss.as_mut(),
        None,
        &indicatif::ProgressBar::hidden(),
    )?;
    let rate = rate_result(rs).rate;
    Ok(GridCell {
        alpha,
        beta,
        verified: rate.is_some(),
        rate,
        sigma_scale: ss.and_then(|s| s.result()),
    })
}

/// A spinner with the elapsed time on stderr when it is a terminal (hidden in a pipe, a file or
/// a test): at network scale `certify` is minutes of SDP solves (19 min at 50 players, block
/// structure, continuous mode), and the searches say where they are after every round.
fn progress_spinner() -> indicatif::ProgressBar {
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return indicatif::ProgressBar::hidden();
    }
    // cleared however certify ends (an error's one line must stand alone)
    let pb = indicatif::ProgressBar::new_spinner().with_finish(indicatif::ProgressFinish::AndClear);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{spinner} [{elapsed}] {msg}") {
        pb.set_style(style);
    }
    pb.enable_steady_tick(std::time::Duration::from_millis(250));
    pb
}

/// One line on where the searches stand: SDP solves so far, the verified rate and the bracket
/// the rate search is closing, the σ scale and check period verified so far.
fn search_status(
    rs: &search::RateSearch<'_>,
    sigma: Option<&search::SigmaSearch<'_>>,
    period: Option<&search::PeriodSearch<'_>>,
) -> String {
    let solves = rs.solves + sigma.map_or(0, |s| s.solves) + period.map_or(0, |p| p.solves);
    let mut line = format!(
        "certify: {solves} SDP solve{} ({}); rate ",
        if solves == 1 { "" } else { "s" },
        crate::certify::at_once_words(search::Search::solves_at_once(rs))
    );
    line += &if rs.best.is_some() {
        format!("{} verified, not above {}", fmt_num(rs.lo), fmt_num(rs.hi))
    } else if rs.solves == 0 {
        "γ = 0 first".to_string()
    } else {
        format!(
            "none verified yet (upper bound {})",
            fmt_num(rs.upper_bound)
        )
    };
    if let Some(s) = sigma {
        line += &match s.result() {
            Some(v) => format!("; σ scale {} verified", fmt_num(v)),
            None => "; σ scale searching".to_string(),
        };
    }
    if let Some(p) = period {
        line += &match p.result() {
            Some(v) => format!("; check period {} verified", fmt_num(v)),
            None => "; check period searching".to_string(),
        };
    }
    line
}

/// The rate search with the σ-scale and check-period searches beside it (those given), until
/// every one is finished: each round shares its solves ([`search::run_rounds`]), and after each
/// round the σ and h searches re-check the rate search's new certificates at γ = 0 (no solve).
fn run_searches(
    rs: &mut search::RateSearch<'_>,
    mut sigma: Option<&mut search::SigmaSearch<'_>>,
    mut period: Option<&mut search::PeriodSearch<'_>>,
    bar: &indicatif::ProgressBar,
) -> Result<(), CertifyError> {
    loop {
        bar.set_message(search_status(rs, sigma.as_deref(), period.as_deref()));
        let more = {
            let mut list: Vec<&mut dyn search::Search> = vec![&mut *rs];
            if let Some(ss) = sigma.as_deref_mut() {
                list.push(ss);
            }
            if let Some(ps) = period.as_deref_mut() {
                list.push(ps);
            }
            search::run_rounds(&mut list, Some(1))?
        };
        for x in rs.take_verified() {
            if let Some(ss) = sigma.as_deref_mut() {
                ss.offer(&x);
            }
            if let Some(ps) = period.as_deref_mut() {
                ps.offer(&x);
            }
        }
        if !more {
            return Ok(());
        }
    }
}

/// The check period: what was verified at the configured one, the largest verified one and the
/// exact limit of the linearised periodic law (periodic and event modes).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct SampledReport {
    /// The law at the checks: `periodic` or `event` (the mode).
    pub law: CertifyMode,
    /// h of the certificate (`simulation.check_period`, or `--check-period`).
    pub check_period: f64,
    /// A certificate (γ = 0 or better) verified at h = check_period.
    pub verified_at_check_period: bool,
    /// The largest h the search verified (to 5 %), `null` (see `null_reasons`) when none.
    /// A certificate at exactly h = h_max was verified; the search assumes the verified periods
    /// form an interval, which is not proved (a smaller h is not claimed).
    pub h_max: Option<f64>,
    /// The verification of the certificate at h_max (every block; `null` when h_max is the
    /// configured h itself, verified by the rate search: see `rate_result.evidence`).
    pub h_max_evidence: Option<Evidence>,
    /// The rate that certificate proves at h_max (γ plus its margin, [`proved_rate`]).
    pub h_max_rate: Option<f64>,
    /// Clock segments of P(s) in the check-period search.
    pub h_search_clock_segments: usize,
    /// The exact limit of the periodic law linearised at an interior x* (first h with
    /// ρ(Φ(h)) = 1): every verified h_max must stay below it.
    pub h_linearised: Option<f64>,
    /// min over the slope-0 and slope-1 periodic loops of the first h where ρ(Φ_k(h)) ≥ 1
    /// (floating point): the top of the h_max search.
    pub h_search_upper_bound: Option<f64>,
    /// SDP solves of the check-period search and Clarabel's seconds summed over them.
    pub h_search_solves: usize,
    pub h_search_solver_seconds: f64,
    /// Why a number is `null`.
    pub null_reasons: BTreeMap<&'static str, String>,
}

/// What the certificate is compared with.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Comparison {
    /// The NE used (LQ projected-gradient solve), with its natural residual.
    pub x_star: Option<Vec<f64>>,
    pub x_star_residual: Option<f64>,
    /// −(spectral abscissa) of the continuous-mode closed loop linearised at the NE.
    pub linearised_rate: Option<f64>,
    /// Decay rate of ‖z‖ fitted on a simulation of the continuous-mode algorithm from the
    /// file's x0, y0 over a horizon long enough for the asymptotic rate (own RK4).
    pub simulated_continuous_rate: Option<f64>,
    /// `nse-check simulate`'s fitted rate of ‖x − x*‖ over the file's horizon, law
    /// `continuous` (every player broadcasts at every check; 1 run).
    pub simulator_rate_continuous_law: Option<f64>,
    /// The same with the file's trigger law (mean of the log over the file's `runs`).
    pub simulator_rate_configured_law: Option<f64>,
    /// The file's trigger law.
    pub simulator_configured_law: Option<TriggerKind>,
    /// Theorem 1 as published covers the configured parameters.
    pub theorem1_admissible: Option<bool>,
    /// The corrected Theorem 1's rate for ‖z‖ on the loop this certificate covers: k_v/2 (V is a
    /// positive definite quadratic form in (ε_x, ε_y) plus δ terms, decaying at k_v) with
    /// continuous monitoring in continuous mode; k_v(h)/2 of the sampled theorem
    /// (proofs/sampled.md) at the certificate's check period and law in periodic and event mode.
    /// `null` with `theorem1_corrected_reason` when the theorem does not hold there.
    pub theorem1_corrected_rate: Option<f64>,
    pub theorem1_corrected_reason: Option<String>,
    pub notes: Vec<String>,
}

/// The report of `nse-check certify`.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct CertifyReport {
    pub mode: CertifyMode,
    /// The loop the certificate is about, in words: the mode, the check period, the compact form.
    pub covers: String,
    pub verified: bool,
    /// Best verified rate γ (‖z(t)‖ ≤ C e^{−γt}), `null` when none.
    pub rate: Option<f64>,
    /// C of ‖z(t)‖ ≤ C e^{−γt} for ‖z(0)‖ = 1: √((‖W‖ + ζ Σ δ_i(0))/λ_min(W)) with the proved
    /// bounds of W (`null` when no rate is verified).
    pub constant: Option<f64>,
    /// Time after which ‖z(t)‖ ≤ ε for ‖z(0)‖ = 1, implied by the certificate.
    pub time_to_epsilon: Option<f64>,
    pub epsilon: f64,
    /// Largest s with σ_i·s certified at the configured α, β (event mode), `null` otherwise.
    pub sigma_scale_max: Option<f64>,
    /// The configured σ_i (s = 1) is certified (event mode).
    pub sigma_configured_certified: Option<bool>,
    /// SDP solves of the σ-scale search and Clarabel's seconds summed over them (event mode;
    /// the verdict at s = 1 is the rate search's γ = 0 solve and not counted here).
    pub sigma_scale_solves: Option<usize>,
    pub sigma_scale_solver_seconds: Option<f64>,
    /// The check period (periodic and event modes), `null` in continuous mode.
    pub sampled: Option<SampledReport>,
    /// Clock segments of P(s) of the rate search (periodic and event modes).
    pub clock_segments: Option<usize>,
    pub grid: Option<Vec<GridCell>>,
    pub players: usize,
    pub alpha: f64,
    pub beta: f64,
    pub sigma: Vec<f64>,
    pub eta: f64,
    pub structure: WStructure,
    /// dim of the Lyapunov function's argument (z = N + N², ξ = (z, e), or for the periodic block
    /// certificate ζ = (ε_x, e_x, u), 2N + N²), the largest LMI
    /// block, the number of SDP variables.
    pub state_dim: usize,
    pub lmi_dim: usize,
    pub variables: usize,
    pub rate_result: RateResult,
    pub comparison: Comparison,
    pub seconds: f64,
}

impl CertifyReport {
    /// 0 verified, 1 not.
    pub fn exit_code(&self) -> i32 {
        if self.verified {
            0
        } else {
            1
        }
    }
}

/// What a certificate of `mode` at check period `h` covers, in words.
pub fn covers(mode: CertifyMode, h: f64) -> String {
    let form = "compact form (c_x_dyn_et)-(c_y_dyn_et): y_ii driven by consensus like every y_ij";
    match mode {
        CertifyMode::Continuous => format!(
            "continuous idealisation (e = 0, h -> 0): assumes continuous broadcasting, not the loop as run with checks every h; {form}"
        ),
        CertifyMode::Periodic => format!(
            "periodic law as run: every player broadcasts at every check, checks every h = {h}, x_hat and y_hat held in between; {form}"
        ),
        CertifyMode::Event => format!(
            "event law (ET_law) with the configured sigma_i as run: trigger checked every h = {h} on the pre-update state (all decisions, then all broadcasts), x_hat and y_hat held in between; {form}"
        ),
    }
}

/// h_linearised of the report: the exact limit of the periodic law linearised at an interior
/// x* (the first h with ρ(Φ(h)) = 1, Φ(h) = e^{Ah} + ∫₀ʰ e^{As} ds B), from the lifted-map
/// engine [`crate::sampled::h_linearised`], with the reason when there is none.
pub fn linearised_limit(
    problem: &Problem,
    x_star: Option<&DVector<f64>>,
) -> (Option<f64>, Option<String>) {
    let Some(x_star) = x_star else {
        return (None, Some("x* could not be computed".to_string()));
    };
    let limit = crate::sampled::h_linearised(
        &problem.game,
        &problem.network,
        problem.algorithm.alpha,
        problem.algorithm.beta,
        x_star.as_slice(),
    );
    (limit.h_linearised, limit.reason)
}

/// Runs `nse-check certify`.
pub fn certify(problem: &Problem, options: &CertifyOptions) -> Result<CertifyReport, Error> {
    let started = std::time::Instant::now();
    let (m, b) = lq_data(problem)?;
    if !cfg!(feature = "sdp") {
        return Err(sdp_missing().into());
    }
    let n = problem.players();
    let alg = &problem.algorithm;
    let h = options
        .check_period
        .or(problem.simulation.as_ref().map(|s| s.check_period))
        .unwrap_or(DEFAULT_CHECK_PERIOD);
    if !(h > 0.0 && h.is_finite()) {
        return Err(Error::Argument(format!(
            "--check-period must be a positive number, got {h}"
        )));
    }
    let mode = options.mode;
    let structure = options.structure.resolve(problem.network.players(), mode);
    if options.clock_segments == Some(0) {
        return Err(Error::Argument(
            "--clock-segments must be at least 1".into(),
        ));
    }
    // the top of the check-period search, which also decides the clock segments at h (for
    // the configured α, β and for each grid cell's)
    let upper_at = |alpha: f64, beta: f64| {
        mode.is_sampled()
            .then(|| {
                let sys = LqSystem::new(m.clone(), &problem.network, alpha, beta);
                sampled::period_upper_bound(&sys, h / 1024.0, h * 4096.0)
            })
            .flatten()
    };
    let segments_at = |upper: Option<f64>| {
        options
            .clock_segments
            .unwrap_or_else(|| sampled::segments_for(h, upper))
    };
    let h_upper = upper_at(alg.alpha, alg.beta);
    let segments = segments_at(h_upper);
    let search_segments = options.clock_segments.unwrap_or(sampled::DEFAULT_SEGMENTS);
    let cp = cert_problem(
        problem, &m, alg.alpha, alg.beta, mode, 1.0, structure, h, segments,
    );
    if structure == WStructure::Full && n > 5 {
        return Err(Error::Unsupported(format!(
            "--structure full builds a dense LMI of size {}; use star for N = {n} > 5",
            cp.lmi_dim()
        )));
    }
    // the rate search's first round: γ = 0 at the configured σ_i and h, the verdict the σ and
    // h searches start from
    let mut rs = search::RateSearch::new(&cp, options.bisection_steps);
    let bar = progress_spinner();
    bar.set_message(search_status(&rs, None, None));
    search::run_rounds(&mut [&mut rs], Some(1))?;
    let sigma_at = |s: f64| {
        cert_problem(
            problem, &m, alg.alpha, alg.beta, mode, s, structure, h, segments,
        )
    };
    let period_at = |p: f64| {
        cert_problem(
            problem,
            &m,
            alg.alpha,
            alg.beta,
            mode,
            1.0,
            structure,
            p,
            search_segments,
        )
    };
    let mut sigma_search = (mode == CertifyMode::Event && options.sigma_scale).then(|| {
        search::SigmaSearch::new(&sigma_at, rs.zero_point.as_deref())
            .preferring_jump(rs.preferred_jump)
    });
    let searching_h = mode.is_sampled() && options.period_search;
    let mut period_search = searching_h.then(|| {
        search::PeriodSearch::new(&period_at, h, rs.zero_point.as_deref(), h_upper)
            .preferring_jump(rs.preferred_jump)
    });
    run_searches(&mut rs, sigma_search.as_mut(), period_search.as_mut(), &bar)?;
    let configured = rs.zero_point.is_some();
    let rate_result = rate_result(rs);
    let delta_sum0 = alg.delta0 * n as f64;
    let time_to_epsilon = match (&rate_result.rate, &rate_result.evidence) {
        (Some(r), Some(ev)) => time_to_epsilon(&cp, ev, *r, options.epsilon, delta_sum0),
        _ => None,
    };
    let constant = match (&rate_result.rate, &rate_result.evidence) {
        (Some(r), Some(ev)) => decay_constant(&cp, ev, *r, delta_sum0),
        _ => None,
    };
    let (sigma_scale_max, sigma_configured_certified, sigma_scale_solves, sigma_scale_seconds) =
        match &sigma_search {
            Some(ss) => (
                ss.result(),
                Some(configured),
                Some(ss.solves),
                Some(ss.solver_seconds),
            ),
            None => (None, None, None, None),
        };
    let grid = if options.grid {
        let mut cells = Vec::new();
        for fa in GRID_FACTORS {
            for fb in GRID_FACTORS {
                let (alpha, beta) = (alg.alpha * fa, alg.beta * fb);
                // the configured point is the headline's certificate (the same numbers)
                cells.push(if fa == 1.0 && fb == 1.0 {
                    GridCell {
                        alpha,
                        beta,
                        rate: rate_result.rate,
                        verified: rate_result.rate.is_some(),
                        sigma_scale: sigma_scale_max,
                    }
                } else {
                    bar.set_message(format!(
                        "certify: grid cell α = {}, β = {}",
                        fmt_num(alpha),
                        fmt_num(beta)
                    ));
                    // the cell's problem exactly as `certify` builds it at that α, β
                    let cell_segments = segments_at(upper_at(alpha, beta));
                    let at = |s: f64| {
                        cert_problem(
                            problem,
                            &m,
                            alpha,
                            beta,
                            mode,
                            s,
                            structure,
                            h,
                            cell_segments,
                        )
                    };
                    grid_cell(&at, alpha, beta, options, mode == CertifyMode::Event)?
                });
            }
        }
        Some(cells)
    } else {
        None
    };
    bar.set_message("certify: comparison (linearisation, simulations)");
    let comparison = compare(problem, &cp, &m, &b, options.simulations);
    bar.finish_and_clear();
    let sampled = if mode.is_sampled() {
        let x_star = comparison
            .x_star
            .as_ref()
            .map(|x| DVector::from_vec(x.clone()));
        let (h_linearised, lin_reason) = linearised_limit(problem, x_star.as_ref());
        let mut null_reasons = BTreeMap::new();
        let h_max = period_search.as_ref().and_then(|p| p.result());
        if h_max.is_none() {
            null_reasons.insert(
                "h_max",
                if !options.period_search {
                    "not searched (--no-period-search)".to_string()
                } else if h_upper == Some(0.0) {
                    format!(
                        "a periodic loop with slope 0 or 1 is unstable already at h = {}",
                        fmt_num(h / 1024.0)
                    )
                } else {
                    format!(
                        "no check period down to {} verified",
                        fmt_num(h * search::PERIOD_SEARCH_MIN)
                    )
                },
            );
        }
        if let Some(r) = lin_reason.filter(|_| h_linearised.is_none()) {
            null_reasons.insert("h_linearised", r);
        }
        if h_upper.is_none() && searching_h {
            null_reasons.insert(
                "h_search_upper_bound",
                format!(
                    "the slope-0 and slope-1 periodic loops are stable up to h = {} (floating point)",
                    fmt_num(h * 4096.0)
                ),
            );
        }
        if let (Some(hm), Some(hl)) = (h_max, h_linearised) {
            if hm > hl {
                return Err(CertifyError::Inconsistent(format!(
                    "the verified h_max = {hm} exceeds the exact linearised limit h_linearised = {hl}: one of the two computations is wrong; no certificate is reported"
                ))
                .into());
            }
        }
        Some(SampledReport {
            law: mode,
            check_period: h,
            verified_at_check_period: configured,
            h_max,
            h_max_rate: period_search
                .as_ref()
                .and_then(|p| p.best.as_ref())
                .map(|ev| proved_rate(&period_at(ev.check_period.unwrap_or(h)), ev)),
            h_max_evidence: period_search.as_ref().and_then(|p| p.best.clone()),
            h_search_clock_segments: search_segments,
            h_linearised,
            h_search_upper_bound: h_upper.filter(|&u| u > 0.0),
            h_search_solves: period_search.as_ref().map_or(0, |p| p.solves),
            h_search_solver_seconds: period_search.as_ref().map_or(0.0, |p| p.solver_seconds),
            null_reasons,
        })
    } else {
        None
    };
    Ok(CertifyReport {
        mode,
        covers: covers(mode, h),
        verified: rate_result.rate.is_some(),
        rate: rate_result.rate,
        constant,
        time_to_epsilon,
        epsilon: options.epsilon,
        sigma_scale_max,
        sigma_configured_certified,
        sigma_scale_solves,
        sigma_scale_solver_seconds: sigma_scale_seconds,
        sampled,
        clock_segments: mode.is_sampled().then_some(segments),
        grid,
        players: n,
        alpha: alg.alpha,
        beta: alg.beta,
        sigma: alg.sigma.clone(),
        eta: alg.eta,
        structure,
        state_dim: cp.state_dim(),
        lmi_dim: cp.lmi_dim(),
        variables: cp.num_vars(),
        rate_result,
        comparison,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// What the certificate is compared with: Theorem 1 as published at the `lyap` P (its
/// admissibility only), x* (solved once), the linearisation, an ODE simulation and the simulator.
fn compare(
    problem: &Problem,
    cp: &CertProblem,
    m: &DMatrix<f64>,
    b: &DVector<f64>,
    simulations: bool,
) -> Comparison {
    let mut notes = Vec::new();
    let theorems = super::theorems(problem).ok();
    let theorem1_admissible = theorems.as_ref().map(|t| t.published.admissible);
    let (theorem1_corrected_rate, theorem1_corrected_reason) =
        match corrected_rate(cp, theorems.as_ref()) {
            Ok(r) => (Some(r), None),
            Err(why) => (None, Some(why)),
        };
    // x* from the project's VI solver (`nse-check ne`), else the LQ projected iteration
    let solved = crate::equilibrium::solve(&problem.game)
        .ok()
        .map(|e| (DVector::from_vec(e.x), e.residual))
        .or_else(|| linear::lq_equilibrium(&problem.game, m, b));
    let Some((x_star, residual)) = solved else {
        notes.push("no NE computed (M + Mᵀ is not positive definite): no comparison".into());
        return Comparison {
            x_star: None,
            x_star_residual: None,
            linearised_rate: None,
            simulated_continuous_rate: None,
            simulator_rate_continuous_law: None,
            simulator_rate_configured_law: None,
            simulator_configured_law: None,
            theorem1_admissible,
            theorem1_corrected_rate,
            theorem1_corrected_reason,
            notes,
        };
    };
    let slopes =
        linear::linearisation_slopes(&problem.game, m, b, &x_star, problem.algorithm.alpha);
    let linearised_rate = linear::linear_rate(&cp.sys, &slopes);
    // long enough for the asymptotic rate: the file's horizon, or 25 time constants of the
    // linearisation (at most 5000 time units)
    let horizon = problem.simulation.as_ref().map(|s| {
        let by_rate = linearised_rate
            .filter(|r| *r > 0.0)
            .map(|r| 25.0 / r)
            .unwrap_or(0.0);
        s.horizon.max(by_rate).min(5000.0)
    });
    let simulation = problem.simulation.as_ref().filter(|_| simulations);
    if !simulations {
        notes.push("comparison simulations not run".into());
    }
    let simulated_continuous_rate = simulation.and_then(|s| {
        let horizon = horizon.unwrap_or(s.horizon);
        let step = s.step.max(horizon / 200_000.0);
        let traj = linear::simulate_continuous(
            &problem.game,
            &cp.sys,
            b,
            &x_star,
            &s.x0,
            &s.y0,
            horizon,
            step,
        );
        let rate = linear::observed_rate(&traj, 1e-9 * traj[0].1.max(1e-300));
        if rate.is_none() {
            notes.push(if traj.iter().any(|(_, e)| !e.is_finite()) {
                format!(
                    "simulated (continuous): no rate, the own RK4 run left the finite range \
                     (step {} is too long for the loop's fastest mode)",
                    crate::report::fmt_num(step)
                )
            } else {
                "simulated (continuous): no rate, fewer than 20 samples above the rounding floor"
                    .to_string()
            });
        }
        rate
    });
    if let Some(h) = horizon.filter(|_| simulations) {
        notes.push(format!(
            "simulated (continuous): the ODE (x_dyn), (y_dyn) from the file's x0, y0 over [0, {}] (own RK4), decay of ||z|| fitted on the second half",
            crate::report::fmt_num(h)
        ));
    }
    let (mut sim_cont, mut sim_conf, mut sim_law) = (None, None, None);
    if let Some(s) = simulation {
        if let Some(theorem) = &theorems {
            let run = |law: TriggerKind, runs: usize| {
                let opts = SimOptions {
                    runs: Some(runs),
                    ..Default::default()
                };
                super::simulate::simulate(problem, Some(law), &x_star, theorem, &opts)
                    .ok()
                    .and_then(|(r, _)| r.rate)
            };
            sim_cont = run(TriggerKind::Continuous, 1);
            sim_conf = run(s.trigger, s.runs);
            sim_law = Some(s.trigger);
            notes.push(format!(
                "simulator (nse-check simulate): decay of ||x - x*|| fitted over the file's horizon [0, {}], which on slow cases still contains the saturated transient",
                crate::report::fmt_num(s.horizon)
            ));
        }
    }
    Comparison {
        x_star: Some(x_star.iter().cloned().collect()),
        x_star_residual: Some(residual),
        linearised_rate,
        simulated_continuous_rate,
        simulator_rate_continuous_law: sim_cont,
        simulator_rate_configured_law: sim_conf,
        simulator_configured_law: sim_law,
        theorem1_admissible,
        theorem1_corrected_rate,
        theorem1_corrected_reason,
        notes,
    }
}

/// The corrected Theorem 1's rate for ‖z‖ on the loop `cp` covers (see
/// [`Comparison::theorem1_corrected_rate`]), or why there is none.
fn corrected_rate(
    cp: &CertProblem,
    theorems: Option<&crate::theorem::Theorems>,
) -> Result<f64, String> {
    use crate::theorem::sampled::{self, CheckPeriod, CheckedLaw, SampledInputs};
    let t = theorems.ok_or("Lemma 1 was not solved, so no theorem inputs")?;
    let Some(h) = cp.check_period() else {
        return t.corrected.k_v.filter(|_| t.corrected.admissible).map(|k| 0.5 * k).ok_or_else(
            || "the corrected theorem does not hold at these parameters (nse-check bounds says which condition fails)".into(),
        );
    };
    let law = if cp.has_delta_term() {
        CheckedLaw::EventTriggered
    } else {
        CheckedLaw::Periodic { period: None }
    };
    let inputs = SampledInputs {
        norm_h: t.norm_h,
        law,
    };
    let s = sampled::sampled(&t.inputs, &inputs, CheckPeriod::File(h));
    match s.k_v.filter(|_| s.holds) {
        Some(k) => Ok(0.5 * k),
        None => Err(format!(
            "the corrected theorem with checks every {} does not hold: {}",
            crate::report::fmt_num(h),
            s.reason.as_deref().unwrap_or("no rate")
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The progress line says where the rate search stands: γ = 0 before any solve, and after
    /// the first round (with a solver) the verified rate and the bracket it closes.
    #[test]
    fn the_progress_line_follows_the_rate_search() {
        let problem = Problem::from_path(std::path::Path::new("examples/spectrum_access.toml"))
            .expect("example");
        let (m, _) = lq_data(&problem).expect("LQ");
        let alg = &problem.algorithm;
        let cp = cert_problem(
            &problem,
            &m,
            alg.alpha,
            alg.beta,
            CertifyMode::Continuous,
            1.0,
            WStructure::Star,
            DEFAULT_CHECK_PERIOD,
            1,
        );
        let mut rs = search::RateSearch::new(&cp, 4);
        let line = search_status(&rs, None, None);
        assert!(
            line.contains("0 SDP solves") && line.contains("γ = 0 first"),
            "{line}"
        );
        if cfg!(feature = "sdp") {
            search::run_rounds(&mut [&mut rs], Some(1)).expect("solve");
            let line = search_status(&rs, None, None);
            assert!(
                rs.best.is_some(),
                "the example is certified in continuous mode"
            );
            let expected = format!(
                "certify: 2 SDP solves (two at a time); rate {} verified, not above {}",
                fmt_num(rs.lo),
                fmt_num(rs.hi)
            );
            assert_eq!(line, expected);
        }
    }
}
