//! The flags of `nse-check tune`, checked into [`TuneOptions`].

use crate::audit::explore::tune::{CertificateChoice, TuneOptions};
use crate::config::{fmt_exact, Limits};
use crate::Error;
use std::path::PathBuf;

/// The flags of `tune`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// The certified rate must be at least this [default: any positive rate].
    #[arg(long, allow_hyphen_values = true)]
    pub min_rate: Option<f64>,
    /// What may certify a point: theorem (Theorem 1 corrected and sampled at the check period),
    /// lmi (`certify`, event mode at the check period; needs a build with `--features sdp`) or
    /// auto (both) [default: auto in a build with `--features sdp`, else theorem].
    #[arg(long, value_enum, default_value_t = CertificateChoice::for_this_build())]
    pub certificate: CertificateChoice,
    /// Monte Carlo runs of each point's simulation of Γ(T).
    #[arg(long, default_value_t = 4, value_parser = super::parse_positive_count, allow_negative_numbers = true)]
    pub runs: u64,
    /// Write the game file with the chosen values to FILE (never over an existing file without
    /// --force).
    #[arg(long, value_name = "FILE")]
    pub write: Option<PathBuf>,
    /// With --write: overwrite FILE if it exists.
    #[arg(long, requires = "write")]
    pub force: bool,
}

/// `tune` ready to run: its options and where to write the chosen file.
pub struct TuneRequest {
    pub options: TuneOptions,
    pub write: Option<PathBuf>,
    pub force: bool,
}

impl TuneArgs {
    pub(super) fn request(&self, limits: &Limits) -> Result<TuneRequest, Error> {
        if let Some(r) = self.min_rate {
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::Argument(format!(
                    "--min-rate must be a finite number > 0, got {}",
                    fmt_exact(r)
                )));
            }
        }
        if self.certificate == CertificateChoice::Lmi && !cfg!(feature = "sdp") {
            return Err(crate::certify::sdp_missing().into());
        }
        if let Some(path) = &self.write {
            if path.exists() && !self.force {
                return Err(Error::Argument(format!(
                    "--write {}: the file exists (add --force to overwrite it)",
                    path.display()
                )));
            }
        }
        Ok(TuneRequest {
            options: TuneOptions {
                min_rate: self.min_rate,
                certificate: self.certificate,
                runs: usize::try_from(self.runs)
                    .map_err(|_| Error::Argument(format!("--runs {} is too large", self.runs)))?,
                limits: limits.clone(),
            },
            write: self.write.clone(),
            force: self.force,
        })
    }
}
