//! `nse-check simulate` and `nse-check compare`: x* and Theorem 1 for the problem, the Monte
//! Carlo runs of the simulator ([`crate::sim`]) for each law, and the report of each law from its
//! reduced runs (Table 1's numbers, the verdict, the envelope, Zeno).

use crate::config::{Problem, TriggerKind};
use crate::sim::metrics::{
    envelope, estimates_grow, finite_or_null, fitted_rate_of_log_mean, sampled_run, split, verdict,
    verdict_tail_missing, Envelope, Grid, PlayerStats, RunFailure, SampledRun, Series, Spread,
    Verdict, VerdictStatus, XiEffect, Zeno,
};
use crate::sim::{monte_carlo, setup, Reduction, RunOutput, RunSetup, SimError, SimOptions};
use crate::theorem::Theorems;
use nalgebra::DVector;
use serde::Serialize;
use std::collections::BTreeMap;

/// The `simulate --json` object.
#[derive(Debug, Clone, Serialize, PartialEq, schemars::JsonSchema)]
pub struct SimReport {
    pub law: TriggerKind,
    /// Runs simulated (1 for a law that draws no random number).
    pub runs: usize,
    pub players: Vec<PlayerStats>,
    /// Γ at the horizon, mean over the runs that reached it: broadcasts after t = 0 over
    /// N × checks (`null` when every run diverged before).
    pub communication_rate: Option<f64>,
    /// ‖x(T) − x*‖, mean over the runs that reached T (`null` when none did).
    pub final_error: Option<f64>,
    /// −slope of the least-squares line through ln ‖x(t) − x*‖ (mean over runs of the log) over
    /// the second half of the time during which the error stays above 10⁻¹⁰ of its scale.
    pub rate: Option<f64>,
    pub converged: bool,
    /// The check period against the sampled theorem (h_max, and a warning when h > h_max).
    pub sampled: SampledRun,
    pub envelope: Envelope,
    pub verdict: Verdict,
    pub zeno: Zeno,
    pub xi: Option<XiEffect>,
    pub grid: Grid,
    pub x_star: Vec<f64>,
    /// Why a number above is `null` when it could not be computed (key: its JSON path).
    pub null_reasons: BTreeMap<&'static str, String>,
    #[serde(skip)]
    pub series: Series,
}

impl SimReport {
    /// 0 when it converged within the envelope, 1 when not.
    pub fn exit_code(&self) -> i32 {
        if self.converged && self.envelope.first_violation.is_none() {
            0
        } else {
            1
        }
    }
}

/// The `compare --json` object.
#[derive(Debug, Clone, Serialize, PartialEq, schemars::JsonSchema)]
pub struct CompareReport {
    /// `simulation.trigger`: the exit code follows this law's report (the others are
    /// reported beside it).
    pub configured_law: TriggerKind,
    pub laws: Vec<SimReport>,
    /// From this time on ξ decided nothing in any run of the stochastic law (null when the
    /// stochastic law is not compared or ξ never mattered).
    pub xi_randomness_ends: Option<f64>,
}

impl CompareReport {
    /// The exit code of the configured law's report; when that law is not compared, the
    /// worst of the laws compared.
    pub fn exit_code(&self) -> i32 {
        match self.configured() {
            Some(r) => r.exit_code(),
            None => self.laws.iter().map(|r| r.exit_code()).max().unwrap_or(0),
        }
    }

    /// The report of the configured law, when it was compared.
    pub fn configured(&self) -> Option<&SimReport> {
        self.laws.iter().find(|r| r.law == self.configured_law)
    }
}

/// The report of one law from its reduced runs.
fn summarise(
    problem: &Problem,
    setup: &RunSetup,
    kind: TriggerKind,
    runs: &Reduction,
    theorems: &Theorems,
    sampled_run: SampledRun,
    options: &SimOptions,
) -> SimReport {
    let alg = &problem.algorithm;
    let mut null_reasons = BTreeMap::new();
    let d = runs.decimation;
    let len = runs.points_reached();
    let times: Vec<f64> = (0..len)
        .map(|b| d.end_check(b) as f64 * setup.check_period)
        .collect();
    let horizon = setup.checks as f64 * setup.check_period;
    let players = runs
        .players
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let (bc, bc_sd) = m.broadcasts.mean_std().unwrap_or((0.0, 0.0));
            let (mn, mn_sd) = split(m.interval_min.mean_std());
            let (me, me_sd) = split(m.interval_mean.mean_std());
            let (mx, mx_sd) = split(m.interval_max.mean_std());
            PlayerStats {
                player: i + 1,
                broadcasts: bc,
                interval_min: mn,
                interval_mean: me,
                interval_max: mx,
                spread: Spread {
                    broadcasts: bc_sd,
                    interval_min: mn_sd,
                    interval_mean: me_sd,
                    interval_max: mx_sd,
                },
            }
        })
        .collect();
    let mean =
        |sums: &[f64]| -> Vec<f64> { (0..len).map(|b| sums[b] / runs.reached[b] as f64).collect() };
    let gamma_mean = mean(&runs.gamma_sum);
    let error_mean = mean(&runs.error_sum);
    let log_mean = mean(&runs.log_error_sum);
    let error_max = runs.error_max[..len].to_vec();
    let estimate_max = runs.estimate_error_max[..len].to_vec();
    let reached_horizon = len == d.points();
    let communication_rate = if reached_horizon {
        gamma_mean.last().copied()
    } else {
        null_reasons.insert(
            "communication_rate",
            "no run reached the horizon: every run diverged".to_string(),
        );
        None
    };
    if verdict_tail_missing(&times, horizon) {
        null_reasons.insert(
            "verdict.tail_error",
            "no run reached the last quarter of the horizon".to_string(),
        );
    }
    let final_error = if runs.final_runs == 0 {
        null_reasons.insert(
            "final_error",
            "no run reached the horizon: every run diverged".to_string(),
        );
        None
    } else {
        Some(runs.final_error_sum / runs.final_runs as f64)
    };
    let final_error = finite_or_null(
        final_error,
        "final_error",
        || "the mean final error overflows".into(),
        &mut null_reasons,
    );
    let failure = runs.failure.as_ref().map(|(r, f)| RunFailure {
        run: *r,
        time: f.time,
        player: f.player,
        quantity: f.quantity,
        cause: f.cause,
        threshold: setup.divergence_bound,
    });
    let rate = match &failure {
        Some(f) => {
            null_reasons.insert(
                "rate",
                format!(
                    "run {} diverged at t = {}: no decay rate is fitted to a diverging Monte Carlo",
                    f.run, f.time
                ),
            );
            None
        }
        None => {
            let r = fitted_rate_of_log_mean(&times, &log_mean, runs.log_floor);
            if r.is_none() {
                null_reasons.insert(
                    "rate",
                    "too few points above 10⁻¹⁰ of the error's scale to fit a slope".into(),
                );
            }
            r
        }
    };
    let mut verdict = verdict(&times, &error_max, options.tolerance, horizon);
    if estimates_grow(
        &times,
        &estimate_max,
        horizon,
        options.tolerance * setup.divergence_bound / crate::sim::dynamics::DIVERGENCE_FACTOR,
    ) {
        verdict.status = VerdictStatus::EstimatesGrowing;
        verdict.oscillation = None;
    }
    if failure.is_some() {
        verdict.status = VerdictStatus::Diverged;
        verdict.oscillation = None;
        verdict.failure = failure;
    }
    if verdict.tail_decay.is_some_and(|r| !r.is_finite()) {
        verdict.tail_decay = None;
        null_reasons.insert(
            "verdict.tail_decay",
            "the error's max over [T/4, T/2] is too small for the ratio to be represented".into(),
        );
    } else if verdict.tail_decay.is_none() {
        null_reasons.insert(
            "verdict.tail_decay",
            "the worst error over [T/4, T/2] is 0, or no run reached T/4: no ratio".into(),
        );
    }
    let converged = verdict.status == VerdictStatus::Converged;

    // envelope: the sampled theorem at the simulated check period (run_law put its k_v(h) and
    // ζ_h into the setup the runs used)
    let (mut envelope, ratio_max) = envelope(&sampled_run, setup, runs);
    envelope.corrected_k_v = theorems
        .corrected
        .k_v
        .filter(|_| theorems.corrected.admissible);
    envelope.published_k_v = theorems.published.k_v;

    // Zeno
    let shortest = runs.shortest;
    let observed_z0 = finite_or_null(
        Some(runs.observed_z0),
        "zeno.observed_z0",
        || "the largest derivative seen overflows".into(),
        &mut null_reasons,
    );
    let et_law = matches!(kind, TriggerKind::Stochastic | TriggerKind::Deterministic);
    let c_max = alg.c.iter().cloned().fold(0.0_f64, f64::max);
    let a_posteriori_bound = observed_z0.filter(|&z| et_law && z > 0.0).map(|z0| {
        (alg.delta0 * alg.kappa.ln() / (2.0 * c_max)).sqrt() * (-0.5 * alg.eta * horizon).exp() / z0
    });
    let zeno = Zeno {
        shortest_interval: shortest.map(|s| s.0),
        player: shortest.map(|s| s.1),
        at_time: shortest.map(|s| s.2),
        h0: None,
        h0_reason: "h0 = √(ln κ) e^{−ηT/2}/(2√2 Z_0) needs the accumulation time T of a Zeno \
                    sequence and an a-priori bound Z_0 of (deriv_bound) that the proof takes from \
                    Theorem 1 without giving it; it is not a uniform lower bound (it tends to 0 \
                    as T grows), and it drops δ_0 and c_i"
            .into(),
        a_posteriori_bound,
        observed_z0,
    };
    let xi = (kind == TriggerKind::Stochastic).then(|| XiEffect {
        criterion: "(δ_i/c_i) ln κ < ρ_i < (δ_i/c_i) ln(κ/a)",
        decisive_checks: runs.xi_decisive_sum / runs.runs.max(1) as f64,
        last_decisive_time: runs.xi_decisive_last,
        smallest_scaled_rho: runs.smallest_scaled_rho,
        window: [alg.kappa.ln(), (alg.kappa / alg.a).ln()],
    });
    SimReport {
        law: kind,
        runs: runs.runs,
        players,
        communication_rate,
        final_error,
        rate,
        converged,
        sampled: sampled_run,
        envelope,
        verdict,
        zeno,
        xi,
        grid: Grid {
            horizon,
            step: setup.check_period / setup.steps_per_check as f64,
            check_period: setup.check_period,
            checks: setup.checks,
            seed: problem.simulation.as_ref().map_or(0, |s| s.seed),
            own_estimate: setup.own_estimate,
        },
        x_star: setup.x_star.clone(),
        null_reasons,
        series: Series {
            times,
            gamma: gamma_mean,
            error_mean,
            error_max,
            estimate_error_max: estimate_max,
            ratio_max: ratio_max.map(|mut v| {
                v.truncate(len);
                v
            }),
        },
    }
}

/// The `compare` report.
fn compare_report(configured_law: TriggerKind, laws: Vec<SimReport>) -> CompareReport {
    let xi_randomness_ends = laws
        .iter()
        .find(|r| r.law == TriggerKind::Stochastic)
        .and_then(|r| r.xi.as_ref())
        .and_then(|x| x.last_decisive_time);
    CompareReport {
        configured_law,
        laws,
        xi_randomness_ends,
    }
}

/// Refuses the runs of `laws` on the grid of `setup` when they exceed the file's step limit
/// (checked once more here: the grid may be finer than the file's when it gives no step or
/// check period). A law without randomness is run once, as in [`monte_carlo`].
fn check_work(
    problem: &Problem,
    setup: &RunSetup,
    laws: &[TriggerKind],
    runs: usize,
    what: &str,
) -> Result<(), SimError> {
    let sim = problem.simulation.as_ref().ok_or(SimError::NoSimulation)?;
    let law_runs: f64 = laws
        .iter()
        .map(|&k| k.runs_needed(runs as u64) as f64)
        .sum();
    let steps = law_runs * setup.checks as f64 * setup.steps_per_check as f64;
    let detail = format!(
        "{} runs × {} checks of {} × {} steps of {} per check, the grid {}",
        crate::config::limits::fmt_count(law_runs),
        crate::config::limits::fmt_count(setup.checks as f64),
        crate::config::fmt_exact(setup.check_period),
        crate::config::limits::fmt_count(setup.steps_per_check as f64),
        crate::config::fmt_exact(setup.check_period / setup.steps_per_check as f64),
        match setup.grid_sources {
            ("file", "file") => "of the file",
            ("file", _) => "with the step the simulator chose, as the file gives none",
            (_, "file") => "with the check period the simulator chose, as the file gives none",
            _ => "the simulator chose, as the file gives neither step nor check_period",
        }
    );
    crate::config::limits::check_steps(what, steps, &detail, sim.max_steps)
        .map_err(SimError::TooManySteps)
}

/// The checks of the options that do not need the problem.
fn check_options(options: &SimOptions) -> Result<(), SimError> {
    if options.runs == Some(0) {
        return Err(SimError::NoRuns);
    }
    if !(options.tolerance > 0.0 && options.tolerance < 1.0) {
        return Err(SimError::Tolerance(options.tolerance));
    }
    Ok(())
}

/// `nse-check simulate`: the law of `simulation.trigger` (or `law`), with x* and the theorem
/// that supplies k_v, φ1, φ2, ζ given by the caller. Returns the report and run 0 as recorded
/// (one element: the runs themselves are reduced as they finish, not kept).
pub fn simulate(
    problem: &Problem,
    law: Option<TriggerKind>,
    x_star: &DVector<f64>,
    theorems: &Theorems,
    options: &SimOptions,
) -> Result<(SimReport, Vec<RunOutput>), SimError> {
    check_options(options)?;
    let sim = problem.simulation.as_ref().ok_or(SimError::NoSimulation)?;
    let kind = law.unwrap_or(sim.trigger);
    let setup = setup(
        problem,
        x_star,
        theorems,
        options.own_estimate,
        kind,
        options.lyapunov,
    )?;
    let runs = options.runs.unwrap_or(sim.runs);
    check_work(problem, &setup, &[kind], runs, "simulate")?;
    Ok(run_law(
        problem, &setup, kind, runs, sim.seed, theorems, options,
    ))
}

/// The Monte Carlo runs of one law, their report and run 0.
fn run_law(
    problem: &Problem,
    setup: &RunSetup,
    kind: TriggerKind,
    runs: usize,
    seed: u64,
    theorems: &Theorems,
    options: &SimOptions,
) -> (SimReport, Vec<RunOutput>) {
    // the envelope of this law: the sampled theorem's k_v(h) and ζ_h at the run's check period
    let (sampled_run, sampled) = sampled_run(problem, setup, kind, theorems);
    let mut setup = setup.clone();
    setup.envelope_k_v = sampled.as_ref().and_then(|r| r.k_v);
    if let (Some(w), Some(zeta)) = (
        setup.lyapunov.as_mut(),
        sampled.as_ref().and_then(|r| r.zeta),
    ) {
        w.zeta = zeta;
    }
    let setup = &setup;
    let (reduction, first) = monte_carlo(
        problem,
        setup,
        kind,
        runs,
        seed,
        options.progress,
        options.record_trajectory,
    );
    let report = summarise(
        problem,
        setup,
        kind,
        &reduction,
        theorems,
        sampled_run,
        options,
    );
    (report, vec![first])
}

/// `nse-check compare`: every law in `laws` on the same game, σ_i, δ_i, initial state and seeds
/// (with run 0 of each law, as [`simulate()`]).
pub fn compare(
    problem: &Problem,
    laws: &[TriggerKind],
    x_star: &DVector<f64>,
    theorems: &Theorems,
    options: &SimOptions,
) -> Result<(CompareReport, Vec<Vec<RunOutput>>), SimError> {
    check_options(options)?;
    let sim = problem.simulation.as_ref().ok_or(SimError::NoSimulation)?;
    let setup = setup(
        problem,
        x_star,
        theorems,
        options.own_estimate,
        sim.trigger,
        options.lyapunov,
    )?;
    let runs = options.runs.unwrap_or(sim.runs);
    check_work(problem, &setup, laws, runs, "compare")?;
    let mut reports = Vec::new();
    let mut all = Vec::new();
    for &kind in laws {
        let (report, outputs) = run_law(problem, &setup, kind, runs, sim.seed, theorems, options);
        reports.push(report);
        all.push(outputs);
    }
    Ok((compare_report(sim.trigger, reports), all))
}

/// Theorem 1, corrected and published, at the problem's parameters, with the inputs built the
/// way `nse-check bounds` builds them (the `lyap` P). The envelope is checked against the
/// corrected k_v; the published one is reported beside it.
pub fn theorems(problem: &Problem) -> Result<Theorems, crate::Error> {
    use crate::game::game_constants;
    use crate::lyapunov::{lemma1, PStrategy};
    let lyapunov =
        lemma1(&problem.network, PStrategy::Lyap).map_err(|e| super::lemma1_failed(problem, e))?;
    let game = game_constants(&problem.game);
    let inputs = super::theorem_inputs(problem, &lyapunov, &game);
    Ok(Theorems::at(
        &inputs,
        problem.network.estimate_matrix_norm(),
    ))
}

/// [`prerequisites`] from a `bounds` report of the same problem when it has them: its x* and,
/// when it used the `lyap` P (the simulator's, [`theorems`]), its Theorem 1 inputs, so Lemma 1
/// and the equilibrium are not solved again; otherwise [`prerequisites`].
pub fn prerequisites_from(
    problem: &Problem,
    report: &super::BoundsReport,
) -> Result<(DVector<f64>, Theorems), crate::Error> {
    match &report.equilibrium {
        Some(e) if report.lyapunov.strategy == crate::lyapunov::PStrategy::Lyap => Ok((
            DVector::from_vec(e.x.clone()),
            Theorems::at(&report.parameters, problem.network.estimate_matrix_norm()),
        )),
        _ => prerequisites(problem),
    }
}

/// What the simulator needs besides the problem: x* from [`crate::equilibrium::solve`] and the
/// Theorem 1 both ways ([`theorems`]).
pub fn prerequisites(problem: &Problem) -> Result<(DVector<f64>, Theorems), crate::Error> {
    if problem.simulation.is_none() {
        return Err(SimError::NoSimulation.into());
    }
    let e = crate::equilibrium::solve(&problem.game)?;
    Ok((DVector::from_vec(e.x), theorems(problem)?))
}

/// Options of `nse-check simulate`.
#[derive(Debug, Clone, Default)]
pub struct SimulateOptions {
    /// The law to run (default: `simulation.trigger`).
    pub law: Option<TriggerKind>,
    pub sim: SimOptions,
    /// Worker threads (default: the global pool).
    pub threads: Option<usize>,
}

/// Options of `nse-check compare`.
#[derive(Debug, Clone, Default)]
pub struct CompareOptions {
    pub laws: Vec<TriggerKind>,
    pub sim: SimOptions,
    /// Worker threads (default: the global pool).
    pub threads: Option<usize>,
}

impl SimulateOptions {
    /// The law that will run on `problem`.
    pub fn law_of(&self, problem: &Problem) -> Option<TriggerKind> {
        self.law.or(problem.simulation.as_ref().map(|s| s.trigger))
    }
}

/// Runs `f` on a pool of `threads` workers (the global pool when `None`).
fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, crate::Error> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(crate::Error::Argument("--threads must be ≥ 1".into())),
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| crate::Error::Computation(e.to_string())),
    }
}

/// The whole `nse-check simulate`: x*, Theorem 1 and the runs; the report and run 0.
pub fn run_simulate(
    problem: &Problem,
    options: &SimulateOptions,
) -> Result<(SimReport, Vec<RunOutput>), crate::Error> {
    let (x_star, theorems) = prerequisites(problem)?;
    Ok(with_threads(options.threads, || {
        simulate(problem, options.law, &x_star, &theorems, &options.sim)
    })??)
}

/// The whole `nse-check compare`: x*, Theorem 1 and the runs of every law; the report and
/// run 0 of each law.
pub fn run_compare(
    problem: &Problem,
    options: &CompareOptions,
) -> Result<(CompareReport, Vec<Vec<RunOutput>>), crate::Error> {
    let (x_star, theorems) = prerequisites(problem)?;
    Ok(with_threads(options.threads, || {
        compare(problem, &options.laws, &x_star, &theorems, &options.sim)
    })??)
}
