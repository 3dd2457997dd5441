//! The flags shared by `robust` and `sweep`, and the parsers of their values (families,
//! grid axes, shards).

use crate::audit::explore::AssessOptions;
use crate::config::Limits;
use crate::explore::grid::{Axis, Shard};
use crate::explore::topology::Family;
use crate::Error;

/// The flags of `robust` and `sweep`.
#[derive(clap::Args)]
pub struct ExploreArgs {
    /// Audit each point by the theorem only (no simulation).
    #[arg(long)]
    pub no_simulate: bool,
    /// Monte Carlo runs of each point's simulation (default: simulation.runs).
    #[arg(long, value_parser = super::parse_positive_count, allow_negative_numbers = true)]
    pub runs: Option<u64>,
}

impl ExploreArgs {
    pub(super) fn options(&self, limits: &Limits) -> Result<AssessOptions, Error> {
        Ok(AssessOptions {
            simulate: !self.no_simulate,
            runs: self
                .runs
                .map(|r| {
                    usize::try_from(r)
                        .map_err(|_| Error::Argument(format!("--runs {r} is too large")))
                })
                .transpose()?,
            limits: limits.clone(),
        })
    }
}

pub(super) fn parse_family(text: &str) -> Result<Family, String> {
    Family::parse(text).map_err(|e| e.to_string())
}

pub(super) fn parse_axis(text: &str) -> Result<Axis, String> {
    Axis::parse(text).map_err(|e| e.to_string())
}

pub(super) fn parse_shard(text: &str) -> Result<Shard, String> {
    Shard::parse(text).map_err(|e| e.to_string())
}
