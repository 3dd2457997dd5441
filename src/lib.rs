//! nse-check: audits distributed Nash-equilibrium seeking with a stochastic event-triggered
//! mechanism (Huo, Tsang, Yan, Johansson, Shi) before deployment.
//!
//! Data flows from the command line ([`cli`]: validated options) and a validated
//! [`config::Problem`] through the engines ([`network`], [`lyapunov`], [`game`], [`theorem`],
//! [`equilibrium`], [`sim`], [`sampled`], [`certify`]; each uses only the ones below it) to one
//! pipeline per command ([`audit`], the only module that combines engines), whose report is
//! printed by [`report`] as text or JSON (and, for `--out`, as CSV and SVG files).
//!
//! # As a library
//!
//! Every command is a function of [`audit`] on a validated [`config::Problem`]; the command line
//! adds only the flags, the printing and the exit code. `bounds` on a file, then on the same file
//! with one value replaced exactly as `--set` replaces it:
//!
//! ```
//! use nse_check::audit::{bounds, BoundsOptions};
//! use nse_check::config::overrides::Override;
//! use nse_check::config::{Limits, Problem, Workload};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/cournot.toml");
//! let text = std::fs::read_to_string(path)?;
//! let problem = Problem::from_toml_str(&text)?;
//! let report = bounds(&problem, &BoundsOptions::default())?;
//! // σ_i, β and α = 0.3 all miss the corrected theorem on the shipped file
//! assert_eq!(report.exit_code(), 1);
//! assert!(!report.verdict_reasons.is_empty());
//! let text_report = nse_check::report::render_bounds(&report);
//! assert!(text_report.starts_with("nse-check bounds: FAILS"));
//!
//! // the same file with a smaller step, as `--set algorithm.alpha=0.01` gives it
//! let sets = [Override::parse("algorithm.alpha=0.01")?];
//! let smaller =
//!     Problem::from_toml_str_with_sets(&text, &sets, &Limits::default(), &Workload::Bounds)?;
//! assert_eq!(smaller.algorithm.alpha, 0.01);
//! let again = bounds(&smaller, &BoundsOptions::default())?;
//! println!("{}", again.verdict.name());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![allow(clippy::needless_range_loop)] // numerical code indexes vectors and matrices by the paper's subscripts

pub mod audit;
pub mod certify;
pub mod cli;
pub mod config;
pub mod equilibrium;
pub mod explore;
pub mod game;
pub mod lyapunov;
pub mod network;
pub mod report;
pub mod sampled;
pub mod sim;
#[cfg(feature = "proptest")]
pub mod testing;
pub mod theorem;

use thiserror::Error;

/// Errors a command can end with; all of them exit with code 2.
#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Config(#[from] config::ConfigError),
    #[error(transparent)]
    Lyapunov(#[from] lyapunov::LyapunovError),
    #[error(transparent)]
    Simulation(#[from] sim::SimError),
    #[error(transparent)]
    Certify(#[from] certify::CertifyError),
    #[error("Nash equilibrium: {0}")]
    Equilibrium(#[from] equilibrium::EquilibriumError),
    #[error("{0}")]
    Argument(String),
    #[error("computation failed: {0}")]
    Computation(String),
    /// A request this build or this input cannot serve (e.g. `certify` without the `sdp`
    /// feature, or on a game that is not linear-quadratic).
    #[error("{0}")]
    Unsupported(String),
    #[error("cannot write {path}: {message}")]
    Output { path: String, message: String },
}

impl Error {
    /// The process exit code for this error: 2 (bad input or a failed computation).
    pub fn exit_code(&self) -> i32 {
        2
    }
}
