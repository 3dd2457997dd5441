//! The audits of the space around one configuration: `robust` (other digraphs), `sweep`
//! (a grid of values) and `tune` (the certified parameters that talk the least). Each point is the game file with some values replaced
//! ([`crate::config::overrides`]) and validated again, then audited by the same pipelines as
//! `bounds` and `simulate` ([`assess`]), so a point is judged exactly as a file written by hand.

pub mod robust;
pub mod sweep;
pub mod tune;
mod tune_lmi;
pub mod tune_write;

use crate::audit::bounds::{bounds, BoundsOptions, BoundsVerdict};
use crate::audit::simulate::{prerequisites_from, simulate};
use crate::config::overrides::Override;
use crate::config::{Limits, Problem, Workload};
use crate::sim::metrics::VerdictStatus;
use crate::sim::SimOptions;
use serde::Serialize;

/// What one point of the exploration is worth: the `bounds` verdict (corrected theorem, and the
/// sampled theorem at the file's check period), its certified rate, and a short simulation.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Assessment {
    /// `holds` when `nse-check bounds` would exit 0 on this point; `null` when the point is
    /// not a valid game file (see `reason`).
    pub verdict: Option<BoundsVerdict>,
    /// The corrected Theorem 1 (continuous monitoring) is admissible.
    pub corrected_admissible: Option<bool>,
    /// The largest check period of the sampled theorem at this point.
    pub h_max: Option<f64>,
    /// The certified rate k_v(h) at the file's check period (only where the verdict holds).
    pub certified_rate: Option<f64>,
    /// Γ(T) of the configured law, mean over the runs.
    pub communication_rate: Option<f64>,
    /// The worst run's ‖x(T) − x*‖.
    pub final_error: Option<f64>,
    /// The simulator's verdict of the configured law.
    pub simulation: Option<VerdictStatus>,
    /// Why the verdict fails, or why the point could not be audited (first reason).
    pub reason: Option<String>,
}

impl Assessment {
    /// A point that is not a valid game file, or whose audit stopped with an error.
    pub fn failed(reason: String) -> Self {
        Assessment {
            verdict: None,
            corrected_admissible: None,
            h_max: None,
            certified_rate: None,
            communication_rate: None,
            final_error: None,
            simulation: None,
            reason: Some(reason),
        }
    }

    /// The verdict holds.
    pub fn holds(&self) -> bool {
        self.verdict == Some(BoundsVerdict::Holds)
    }
}

/// How each point is audited.
#[derive(Debug, Clone)]
pub struct AssessOptions {
    /// Simulate the configured law (with `runs` runs) besides the theorem.
    pub simulate: bool,
    pub runs: Option<usize>,
    pub limits: Limits,
}

/// The game file `text` with `sets` applied, validated and audited; an invalid point or a
/// failed computation is an [`Assessment::failed`] with the message, never an error of the
/// whole exploration.
pub fn assess(text: &str, sets: &[Override], options: &AssessOptions) -> Assessment {
    let work = if options.simulate {
        Workload::Simulate {
            laws: None,
            runs: options.runs.map(|r| r as u64),
            threads: 1,
            out: false,
        }
    } else {
        Workload::Bounds
    };
    let problem = match Problem::from_toml_str_with_sets(text, sets, &options.limits, &work) {
        Ok(p) => p,
        Err(e) => return Assessment::failed(e.to_string()),
    };
    assess_problem(&problem, options).unwrap_or_else(|e| Assessment::failed(e.to_string()))
}

fn assess_problem(problem: &Problem, options: &AssessOptions) -> Result<Assessment, crate::Error> {
    // the `lyap` P, the one the simulator's envelope uses ([`crate::audit::theorems`]), so the
    // theorem inputs of `bounds` serve the simulation too
    let lyap = BoundsOptions {
        strategy: crate::lyapunov::PStrategy::Lyap,
        ..BoundsOptions::default()
    };
    let b = bounds(problem, &lyap)?;
    let holds = b.verdict == BoundsVerdict::Holds;
    let mut a = Assessment {
        verdict: Some(b.verdict),
        corrected_admissible: Some(b.corrected.admissible),
        h_max: b.sampled.h_max,
        certified_rate: if holds { b.sampled.k_v } else { None },
        communication_rate: None,
        final_error: None,
        simulation: None,
        reason: b.verdict_reasons.first().cloned(),
    };
    if options.simulate && problem.simulation.is_some() {
        // x* and Theorem 1 as `bounds` just computed them; without x* the simulator's own
        // prerequisites give the error
        let (x_star, theorems) = prerequisites_from(problem, &b)?;
        let sim_options = SimOptions {
            runs: options.runs,
            ..SimOptions::default()
        };
        let (r, _) = simulate(problem, None, &x_star, &theorems, &sim_options)?;
        a.communication_rate = r.communication_rate;
        a.final_error = r.final_error;
        a.simulation = Some(r.verdict.status);
    }
    Ok(a)
}
