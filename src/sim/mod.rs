//! The simulator of `nse-check simulate` and `compare`: the event-triggered network of the paper,
//! (x_dyn) with (y_dyn_et), under the trigger laws of [`trigger`], Monte Carlo over runs, and the
//! metrics of [`metrics`]: Table 1's broadcast counts and inter-event intervals, Γ(t),
//! ‖x(t) − x*‖ with a convergence verdict, V(t) of (Lyapunov) against Theorem 1's envelope
//! V(0)e^{−k_v t}, and the shortest inter-event time next to Theorem 2.
//!
//! Run k draws from `ChaCha8Rng::seed_from_u64(seed)` on stream k, so every result is the same
//! for any number of threads. Runs are simulated in parallel chunks of a few runs per thread and
//! each chunk is folded, in run order, into the running statistics of [`reduce::Reduction`]:
//! memory holds one chunk of runs (each bounded: statistics and series on at most
//! [`dynamics::MAX_SERIES_POINTS`] points), never all runs, and not the whole horizon either.

pub mod dynamics;
pub mod metrics;
pub mod reduce;
pub mod trigger;

pub use dynamics::{Failure, LyapunovWeights, OwnEstimate, Record, RunOutput, RunSetup};
pub use reduce::Reduction;

use crate::config::{Problem, TriggerKind};
use crate::network::Digraph;
use crate::theorem::Theorems;
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::io::IsTerminal;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum SimError {
    #[error("the game file has no [simulation] table (x0, horizon, step, check_period, …)")]
    NoSimulation,
    #[error("x* has {got} entries but the game has {players} players")]
    EquilibriumShape { got: usize, players: usize },
    #[error("--runs must be ≥ 1")]
    NoRuns,
    #[error("--tolerance must be a number in (0, 1), got {0}")]
    Tolerance(f64),
    /// The grid the simulator chose (a step or check period it shortened) is more work than the
    /// limits allow.
    #[error("{0}")]
    TooManySteps(String),
}

/// How to run and judge a simulation.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Converged needs the worst run's error at the horizon to be at most
    /// `tolerance`·‖x(0) − x*‖ (see [`metrics::verdict()`]).
    pub tolerance: f64,
    /// Override of `simulation.runs`.
    pub runs: Option<usize>,
    /// Keep x(t), y(t) of run 0 (for `--out`), on the decimated grid.
    pub record_trajectory: bool,
    /// Show a progress bar on stderr when stderr is a terminal.
    pub progress: bool,
    /// y_ii by its ODE (the compact form, default) or y_ii = x_i.
    pub own_estimate: OwnEstimate,
    /// Evaluate V of (Lyapunov) at every check and hold the runs to the envelope (default).
    /// Off for a simulation that reads only the communication (the suggestion's short
    /// simulation of `bounds`): V costs N³ a check against N² a step for the dynamics, 60–75 %
    /// of `bounds` at 50 players, and its P_j are N Lyapunov solves.
    pub lyapunov: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-2,
            runs: None,
            record_trajectory: false,
            progress: false,
            own_estimate: OwnEstimate::Ode,
            lyapunov: true,
        }
    }
}

/// The P_j of the `lyap` strategy of Lemma 1: H_jᵀ P_j + P_j H_j = I, one per estimated player j
/// (H_j = L + diag(a_·j), see [`crate::network`]), as `bounds` solves them
/// ([`crate::lyapunov::lemma1_with_blocks`]: the blocks in parallel, faer's kernels from 32
/// players on; it was a sequential nalgebra solve, 10 s at 200 players). `None` when a block
/// cannot be solved.
pub fn lyap_p_blocks(network: &Digraph) -> Option<Vec<DMatrix<f64>>> {
    crate::lyapunov::lemma1_with_blocks(network, crate::lyapunov::PStrategy::Lyap)
        .ok()
        .map(|(_, blocks)| blocks)
}

/// The effective time grid: `checks` checks of `check_period` after t = 0 (the last at or
/// just after the horizon), `steps_per_check` equal steps of at most `step` in each.
pub fn grid(horizon: f64, step: f64, check_period: f64) -> (usize, usize) {
    let checks = ((horizon / check_period) - 1e-9).ceil().max(1.0) as usize;
    let steps = ((check_period / step) - 1e-9).ceil().max(1.0) as usize;
    (checks, steps)
}

/// The check period and step to simulate, with where they come from: the file's; or, when the
/// file gives none, the defaults shortened so that the sampled theorem covers the run when it
/// can (h = h_max/2 for the configured `law`, a divisor of the horizon) and the step resolves
/// the fastest consensus mode (step ≤ 0.1/(β‖H‖ + 1)), each said in the report.
pub fn grid_choice(
    problem: &Problem,
    law: TriggerKind,
    theorems: &Theorems,
) -> Result<(f64, f64, (&'static str, &'static str)), SimError> {
    use crate::theorem::sampled::CheckPeriod;
    let sim = problem.simulation.as_ref().ok_or(SimError::NoSimulation)?;
    let (check_period, check_source) = if sim.check_period_given {
        (sim.check_period, "file")
    } else {
        match metrics::checked_law(law, problem.algorithm.period) {
            Some(checked) => {
                let r = theorems.sampled(
                    checked,
                    CheckPeriod::Adapted {
                        default: sim.check_period,
                        horizon: sim.horizon,
                    },
                );
                (r.check_period, r.check_period_source)
            }
            None => (sim.check_period, "default"),
        }
    };
    let (step, step_source) = if sim.step_given {
        (sim.step, "file")
    } else {
        let resolving = 0.1 / (problem.algorithm.beta * theorems.norm_h + 1.0);
        let step = sim.step.min(check_period).min(resolving);
        (
            step,
            if step < sim.step {
                "default_shortened"
            } else {
                "default"
            },
        )
    };
    Ok((check_period, step, (check_source, step_source)))
}

/// Builds the shared [`RunSetup`] of a problem; `law` is the configured law (its sampled
/// theorem chooses the check period when the file gives none, see [`grid_choice`]); V and the
/// envelope only when `with_lyapunov` ([`SimOptions::lyapunov`]).
pub fn setup<'a>(
    problem: &'a Problem,
    x_star: &DVector<f64>,
    theorems: &Theorems,
    own_estimate: OwnEstimate,
    law: TriggerKind,
    with_lyapunov: bool,
) -> Result<RunSetup<'a>, SimError> {
    let theorem = &theorems.corrected;
    let sim = problem.simulation.as_ref().ok_or(SimError::NoSimulation)?;
    let n = problem.players();
    if x_star.len() != n {
        return Err(SimError::EquilibriumShape {
            got: x_star.len(),
            players: n,
        });
    }
    let g = &problem.network;
    let in_neighbours = (0..n)
        .map(|i| g.in_neighbours(i).map(|k| (k, g.weight(i, k))).collect())
        .collect();
    let (check_period, step, grid_sources) = grid_choice(problem, law, theorems)?;
    let (checks, steps_per_check) = grid(sim.horizon, step, check_period);
    // V = φ2 V1 + φ1 V2 + ζ Σ_i δ_i of (Lyapunov); ζ and the envelope's k_v are the sampled
    // theorem's for the law being run (set by `run_law`)
    let lyapunov = with_lyapunov
        .then(|| lyap_p_blocks(g))
        .flatten()
        .map(|p_blocks| LyapunovWeights {
            phi1: theorem.phi1,
            phi2: theorem.phi2,
            zeta: 0.0,
            p_blocks,
        });
    let x0 = sim.x0.clone();
    let y0: Vec<f64> = sim.y0.iter().flatten().cloned().collect();
    let x_star: Vec<f64> = x_star.iter().cloned().collect();
    let divergence_bound = dynamics::divergence_bound(
        &x0,
        &y0,
        &x_star,
        problem.game.lower.as_slice(),
        problem.game.upper.as_slice(),
    );
    Ok(RunSetup {
        own_estimate,
        game: &problem.game,
        alpha: problem.algorithm.alpha,
        beta: problem.algorithm.beta,
        in_neighbours,
        x0,
        y0,
        x_star,
        checks,
        steps_per_check,
        check_period,
        grid_sources,
        lyapunov,
        envelope_k_v: None,
        delta0: problem.algorithm.delta0,
        eta: problem.algorithm.eta,
        divergence_bound,
        decimation: dynamics::Decimation::new(checks),
    })
}

/// The generator of run `run`: ChaCha8 seeded by `seed`, on stream `run`.
pub fn run_rng(seed: u64, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

/// The floor 10⁻¹⁰ · max(‖x*‖, ‖x(0) − x*‖) of ln ‖x − x*‖ in the fitted rate
/// ([`metrics::fitted_rate`]).
fn log_floor(setup: &RunSetup) -> f64 {
    let x_star_norm = dynamics::norm2(setup.x_star.iter().copied());
    let e0 = dynamics::norm2(setup.x0.iter().zip(&setup.x_star).map(|(a, b)| a - b));
    1e-10 * x_star_norm.max(e0).max(1e-300)
}

/// All runs of one law, reduced in run order, and run 0 as recorded (its broadcast times,
/// bounded, and with `record` its trajectory). A law without randomness is run once.
///
/// Runs go in chunks of four per worker thread; a chunk's runs are simulated in parallel, then
/// folded into the [`Reduction`] in order and dropped, so memory is one chunk of runs.
pub fn monte_carlo(
    problem: &Problem,
    setup: &RunSetup,
    kind: TriggerKind,
    runs: usize,
    seed: u64,
    progress: bool,
    record: bool,
) -> (Reduction, RunOutput) {
    let n = problem.players();
    let runs = kind.runs_needed(runs as u64) as usize;
    let bar = if progress && std::io::stderr().is_terminal() {
        let pb = indicatif::ProgressBar::new(runs as u64);
        pb.set_message(kind.name());
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let one = |r: usize| {
        let mut law = trigger::law_for(kind, &problem.algorithm, n);
        let mut rng = run_rng(seed, r as u64);
        let keep = Record {
            events: r == 0,
            trajectory: record && r == 0,
        };
        let out = dynamics::run(setup, law.as_mut(), &mut rng, keep);
        bar.inc(1);
        out
    };
    let mut reduction = Reduction::new(setup.decimation, n, log_floor(setup));
    let mut first = None;
    let chunk = 4 * rayon::current_num_threads().max(1);
    let mut start = 0;
    while start < runs {
        let end = runs.min(start + chunk);
        let outputs: Vec<RunOutput> = (start..end).into_par_iter().map(one).collect();
        for (r, o) in (start..end).zip(outputs) {
            reduction.push(r, &o);
            if r == 0 {
                first = Some(o);
            }
        }
        start = end;
    }
    bar.finish_and_clear();
    // runs ≥ 1, so run 0 was simulated
    let first = first.unwrap_or_else(|| one(0));
    (reduction, first)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The simulator's P_j solve H_jᵀ P_j + P_j H_j = I on both sides of the dense-kernel size
    /// (5 and 40 players: nalgebra's Bartels–Stewart, then faer's products).
    #[test]
    fn the_p_blocks_solve_lemma_1s_lyapunov_equation() {
        for n in [5usize, 40] {
            let mut a = DMatrix::zeros(n, n);
            for i in 0..n {
                a[((i + 1) % n, i)] = 1.0;
                a[((i + 3) % n, i)] = 0.5 + (i % 3) as f64 * 0.25;
            }
            let g = Digraph::from_adjacency(a).unwrap();
            let blocks = lyap_p_blocks(&g).unwrap();
            assert_eq!(blocks.len(), n);
            for (j, p) in blocks.iter().enumerate() {
                let h = g.estimate_block(j);
                let misfit = h.transpose() * p + p * &h - DMatrix::<f64>::identity(n, n);
                assert!(
                    misfit.norm() <= 1e-12 * p.norm(),
                    "n = {n}, block {j}: {}",
                    misfit.norm()
                );
            }
        }
    }
}
