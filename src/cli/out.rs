//! `--out DIR` and what it writes: the flags of `simulate`, `compare` and `sweep`.

use super::OutRequest;
use crate::report::plots::Format;
use std::path::PathBuf;

/// `--out`, `--force` and `--format` of `simulate`, `compare` and `sweep`.
#[derive(clap::Args)]
pub struct OutArgs {
    /// Write CSV files and figures to this directory (with a manifest of what was written;
    /// files nse-check did not write are never overwritten without --force).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// With --out: overwrite files in the directory that nse-check did not write.
    #[arg(long, requires = "out")]
    pub force: bool,
    /// With --out: the figures' formats, comma-separated: svg, png, pdf [default: svg].
    #[arg(long, value_enum, value_delimiter = ',', requires = "out")]
    pub format: Vec<Format>,
}

impl OutArgs {
    pub(super) fn request(&self) -> Option<OutRequest> {
        self.out.clone().map(|dir| OutRequest {
            dir,
            force: self.force,
            formats: self.format.clone(),
        })
    }
}
