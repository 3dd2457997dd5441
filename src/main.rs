//! The `nse-check` command line: flags → library call → print.

use clap::{Parser, Subcommand};
use nse_check::audit::{bounds, BoundsOptions};
use nse_check::certify::{certify, lmi::WStructure, CertifyMode, CertifyOptions};
use nse_check::config::Problem;
use nse_check::lyapunov::PStrategy;
use nse_check::report;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "nse-check",
    version,
    about = "Audit distributed Nash-equilibrium seeking with stochastic event-triggered communication"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Lemma 1 and Theorem 1: P, Q, mu, l_i, the alpha/beta/sigma bounds and a verdict.
    Bounds {
        /// The game file.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// The P that feeds the theorem.
        #[arg(long, value_enum, default_value_t = PStrategy::Lyap)]
        p_strategy: PStrategy,
    },
    /// A verified LMI certificate of an exponential rate (linear-quadratic games, box
    /// constraints); needs a build with `--features sdp`.
    Certify {
        /// The game file.
        file: PathBuf,
        /// continuous: e = 0 (broadcast at every instant); event: the configured sigma_i.
        #[arg(long, value_enum, default_value_t = CertifyMode::Event)]
        mode: CertifyMode,
        /// Also tabulate the certified rate over alpha*{1/4,1/2,1,2,4} x beta*{1/4,1/2,1,2,4}.
        #[arg(long)]
        grid: bool,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Free entries of the Lyapunov matrix W (star: chordal, scales; full: dense, N <= 5).
        #[arg(long, value_enum, default_value_t = WStructure::Star)]
        structure: WStructure,
        /// Bisection steps on the rate.
        #[arg(long, default_value_t = 10)]
        steps: usize,
        /// Report the time after which ||z(t)|| <= epsilon for ||z(0)|| = 1.
        #[arg(long, default_value_t = 1e-3)]
        epsilon: f64,
    },
}

fn run(cli: Cli) -> Result<i32, nse_check::Error> {
    match cli.command {
        Command::Bounds {
            file,
            json,
            p_strategy,
        } => {
            let problem = Problem::from_path(&file)?;
            let r = bounds(
                &problem,
                &BoundsOptions {
                    strategy: p_strategy,
                },
            )?;
            if json {
                println!("{}", report::to_json(&r)?);
            } else {
                print!("{}", report::render_bounds(&r));
            }
            Ok(r.exit_code())
        }
        Command::Certify {
            file,
            mode,
            grid,
            json,
            structure,
            steps,
            epsilon,
        } => {
            if !(epsilon > 0.0 && epsilon < 1.0) {
                return Err(nse_check::Error::Unsupported(format!(
                    "--epsilon must lie in (0, 1), got {epsilon}"
                )));
            }
            let problem = Problem::from_path(&file)?;
            let r = certify(
                &problem,
                &CertifyOptions {
                    mode,
                    grid,
                    structure,
                    bisection_steps: steps.min(40),
                    epsilon,
                    sigma_scale: true,
                },
            )?;
            if json {
                println!("{}", report::to_json(&r)?);
            } else {
                print!("{}", report::render_certify(&r));
            }
            Ok(r.exit_code())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => ExitCode::from(code as u8),
        Err(e) => {
            eprintln!("nse-check: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
