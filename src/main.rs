//! The `nse-check` command line: flags → library call → print.

use clap::{Parser, Subcommand};
use nse_check::audit::{bounds, BoundsOptions};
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
        /// Accuracy for the guaranteed time to reach ||x(t) - x*|| <= epsilon.
        #[arg(long, default_value_t = 1e-3)]
        epsilon: f64,
    },
    /// The Nash equilibrium x*, solved as VI(X, F) with Clarabel, with its certificate.
    Ne {
        /// The game file.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
}

fn run(cli: Cli) -> Result<i32, nse_check::Error> {
    match cli.command {
        Command::Bounds {
            file,
            json,
            p_strategy,
            epsilon,
        } => {
            let options = BoundsOptions::new(p_strategy, epsilon)?;
            let problem = Problem::from_path(&file)?;
            let r = bounds(&problem, &options)?;
            if json {
                println!("{}", report::to_json(&r)?);
            } else {
                print!("{}", report::render_bounds(&r));
            }
            Ok(r.exit_code())
        }
        Command::Ne { file, json } => {
            let problem = Problem::from_path(&file)?;
            let e = nse_check::equilibrium::solve(&problem.game)?;
            if json {
                println!("{}", report::to_json(&e)?);
            } else {
                print!("{}", report::render_ne(&e));
            }
            Ok(if e.certified { 0 } else { 1 })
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
