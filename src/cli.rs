//! The command line: the clap structures, each flag documented once (the game file and `--json`
//! are shared by every command, the simulation flags by `simulate` and `compare`), and the checks
//! of the flags' values, which turn the flags into the validated options of [`crate::audit`]
//! before the game file is read ([`Command::request`]; `bounds`' ε is checked by
//! [`BoundsOptions::new`], the check period and clock segments of `certify`, which depend on the
//! file, by [`crate::audit::certify()`]). Flag enums are all [`clap::ValueEnum`].

use crate::audit::certify::CertifyOptions;
use crate::audit::explore::robust::RobustOptions;
use crate::audit::explore::sweep::SweepOptions;
use crate::audit::simulate::{CompareOptions, SimulateOptions};
use crate::audit::{BoundsOptions, NeOptions};
use crate::certify::{lmi::WStructure, CertifyMode};
use crate::config::overrides::Override;
use crate::config::{fmt_exact, limits, Limits, TriggerKind, Workload};
use crate::equilibrium::ViSolver;
use crate::explore::grid::{Axis, Shard};
use crate::explore::topology::Family;
use crate::lyapunov::PStrategy;
use crate::report::plots::Format;
use crate::sim::{OwnEstimate, SimOptions};
use crate::Error;
use clap::builder::PossibleValue;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

mod explore;
mod out;
mod tune;
pub use explore::ExploreArgs;
use explore::{parse_axis, parse_family, parse_shard};
pub use out::OutArgs;
pub use tune::{TuneArgs, TuneRequest};

/// The largest `--steps` of `certify`: the rate search stops at (upper bound)/2^40, far below
/// any rounding the verification can resolve.
pub const MAX_BISECTION_STEPS: u64 = 40;

#[derive(Parser)]
#[command(
    name = "nse-check",
    version,
    about = "Audit distributed Nash-equilibrium seeking with stochastic event-triggered communication"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Refuse a command whose estimated memory exceeds this size (K, M, G, T: powers of 1024;
    /// default: half the physical memory).
    #[arg(long, global = true, value_name = "SIZE", allow_hyphen_values = true)]
    pub max_memory: Option<String>,
    /// Refuse a simulation of more integration steps than this, over all runs and laws
    /// (default: 1e9).
    #[arg(long, global = true, value_name = "STEPS", value_parser = parse_count, allow_negative_numbers = true)]
    pub max_steps: Option<u64>,
}

/// The arguments every command has.
#[derive(clap::Args)]
pub struct Input {
    /// The game file (simulate and compare need a `[simulation]` table).
    pub file: PathBuf,
    /// Print one JSON object instead of the text report.
    #[arg(long)]
    pub json: bool,
    /// Include wall-clock times (`seconds`, `*_seconds`) in `--json` (without it two runs
    /// print the same bytes).
    #[arg(long)]
    pub timing: bool,
    /// Replace one value of the game file before it is validated, e.g.
    /// `--set algorithm.sigma=0.001` or `--set algorithm.sigma=0.1/d_in` (KEY is a dotted key
    /// path of the file; VALUE is TOML, or a string); repeat it for several values.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set, allow_hyphen_values = true)]
    pub sets: Vec<Override>,
}

/// `--set KEY=VALUE`.
fn parse_set(text: &str) -> Result<Override, String> {
    Override::parse(text)
}

#[derive(Subcommand)]
pub enum Command {
    /// Lemma 1 and Theorem 1: P, Q, mu, l_i, the alpha/beta/sigma bounds and a verdict.
    Bounds {
        #[command(flatten)]
        input: Input,
        /// The P that feeds the theorem.
        #[arg(long, value_enum, default_value_t = PStrategy::Lyap)]
        p_strategy: PStrategy,
        /// Accuracy for the guaranteed time to reach ||x(t) - x*|| <= epsilon.
        #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
        epsilon: f64,
    },
    /// A verified LMI certificate of an exponential rate (linear-quadratic games, box
    /// constraints); needs a build with `--features sdp`.
    Certify {
        #[command(flatten)]
        input: Input,
        /// event: the configured sigma_i, trigger checked every check period; periodic: every
        /// player broadcasts at every check; continuous: the idealisation e = 0 (continuous
        /// broadcasting, not the loop as run).
        #[arg(long, value_enum, default_value_t = CertifyMode::Event)]
        mode: CertifyMode,
        /// The check period h of the periodic and event modes [default: simulation.check_period,
        /// or 0.025 without a `[simulation]` table].
        #[arg(long)]
        check_period: Option<f64>,
        /// Skip the search of the largest verified check period h_max.
        #[arg(long)]
        no_period_search: bool,
        /// Clock segments of the Lyapunov matrix P(s) (periodic and event modes) [default: 1 at
        /// small check periods, 2 otherwise and in the h_max search].
        #[arg(long)]
        clock_segments: Option<usize>,
        /// Also tabulate the certified rate over alpha*{1/4,1/2,1,2,4} x beta*{1/4,1/2,1,2,4}.
        #[arg(long)]
        grid: bool,
        /// The Lyapunov matrix W: star (chordal; minutes and gigabytes from N = 12 on), full
        /// (dense, N <= 5), block (every mode: W fixed up to a few numbers per player, cones of
        /// size 2N (continuous), 2N and 3N (periodic) or up to 3N + 2 (event); weaker, scales to
        /// tens of players), auto (block from 12 players on in continuous mode, from 8 in
        /// periodic mode and from 10 in event mode, star otherwise).
        #[arg(long, value_enum, default_value_t = WStructure::Auto)]
        structure: WStructure,
        /// Resolution of the rate search: it stops at (upper bound)/2^steps (at most 40).
        #[arg(long, default_value_t = 8, value_parser = parse_count, allow_negative_numbers = true)]
        steps: u64,
        /// Report the time after which ||z(t)|| <= epsilon for ||z(0)|| = 1.
        #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
        epsilon: f64,
    },
    /// The Nash equilibrium x*, solved as VI(X, F) with Clarabel, with its certificate.
    Ne {
        #[command(flatten)]
        input: Input,
        /// The affine VI solver: auto (Clarabel below 150 players, the dense interior-point
        /// method from there on), clarabel, or dense-ipm.
        #[arg(long, value_enum, default_value_t = ViSolver::Auto)]
        solver: ViSolver,
    },
    /// The event-triggered network: Monte Carlo, Table 1 numbers, envelope check, figures.
    Simulate {
        #[command(flatten)]
        input: Input,
        /// The trigger law (default: simulation.trigger): stochastic, deterministic, static,
        /// dynamic, periodic or continuous.
        #[arg(long, value_parser = parse_law)]
        law: Option<TriggerKind>,
        #[command(flatten)]
        common: SimArgs,
    },
    /// Several trigger laws on the same game, sigma_i, delta_i and seeds (Table 1).
    Compare {
        #[command(flatten)]
        input: Input,
        /// Comma-separated laws to compare.
        #[arg(
            long,
            value_parser = parse_law,
            value_delimiter = ',',
            default_value = "stochastic,deterministic,static,dynamic,periodic,continuous"
        )]
        laws: Vec<TriggerKind>,
        #[command(flatten)]
        common: SimArgs,
    },
    /// Whether the verdict survives lost links and other digraphs: every digraph with k links
    /// of the file's removed, and/or random members of a family, each audited like the file.
    Robust {
        #[command(flatten)]
        input: Input,
        /// Links removed per case (0: only the random family).
        #[arg(long, default_value_t = 1, value_parser = parse_count, allow_negative_numbers = true)]
        failures: u64,
        /// Random digraphs of --family on the file's players.
        #[arg(long, default_value_t = 0, value_parser = parse_count, allow_negative_numbers = true)]
        random: u64,
        /// The random family: er:P (each link with probability P), ring+chords:K (a directed
        /// ring plus K random links) or geometric:R (players in the unit square, links both
        /// ways within distance R).
        #[arg(long, value_parser = parse_family)]
        family: Option<Family>,
        /// The seed of the random family (member m depends on the seed and m only).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        explore: ExploreArgs,
    },
    /// A grid over any keys of the file, one row per point (CSV, or JSON lines with --json).
    Sweep {
        #[command(flatten)]
        input: Input,
        /// An axis KEY=a..b:log:n, KEY=a..b:lin:n or KEY=v1,v2,... (KEY as for --set); repeat
        /// it for a product grid, the first axis slowest.
        #[arg(long = "grid", required = true, value_parser = parse_axis, allow_hyphen_values = true)]
        axes: Vec<Axis>,
        /// Run the I-th of N slices of the points (point k when k mod N = I - 1); `nse-check
        /// merge` joins the slices' outputs into the output of one run.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<Shard>,
        #[command(flatten)]
        explore: ExploreArgs,
        // --out DIR: the rows' CSV and heat maps of the main columns over the first two axes
        #[command(flatten)]
        output: OutArgs,
    },
    /// The certified alpha, beta, sigma_i that talk the least (least mean communication rate
    /// in a short simulation), with a Pareto table of certified rate against communication.
    Tune {
        #[command(flatten)]
        input: Input,
        #[command(flatten)]
        tune: TuneArgs,
    },
    /// Joins the outputs of `sweep --shard I/N` (CSV or JSON lines) into the output of the
    /// whole sweep, byte for byte.
    Merge {
        /// The shards' outputs.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print the JSON Schema (draft 2020-12) of a command's `--json` object.
    Schema {
        /// The command whose `--json` output the schema describes (certify needs a build with
        /// `--features sdp`).
        #[arg(value_enum)]
        command: SchemaOf,
    },
}

/// The commands with a `--json` object, for `nse-check schema`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemaOf {
    Bounds,
    Ne,
    Simulate,
    Compare,
    Certify,
    Robust,
    Tune,
}

/// The flags of `simulate` and `compare`.
#[derive(clap::Args)]
pub struct SimArgs {
    /// Number of Monte Carlo runs (default: simulation.runs).
    #[arg(long, value_parser = parse_positive_count, allow_negative_numbers = true)]
    pub runs: Option<u64>,
    #[command(flatten)]
    pub output: OutArgs,
    /// Converged needs the worst run's error at the horizon to be at most
    /// tolerance * ||x(0) - x*|| while still decaying.
    #[arg(long, default_value_t = 1e-2, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// Worker threads for the runs (default: all cores, at most 1024); results do not depend
    /// on it.
    #[arg(long, value_parser = parse_positive_count, allow_negative_numbers = true)]
    pub threads: Option<u64>,
    /// Player i's own entry y_ii: `ode` follows the compact form (c_y_dyn_et), `action` sets
    /// y_ii = x_i as the text of (y_dyn) says.
    #[arg(long, value_enum, default_value_t = OwnEstimate::Ode)]
    pub own_estimate: OwnEstimate,
}

impl ValueEnum for TriggerKind {
    fn value_variants<'a>() -> &'a [Self] {
        &TriggerKind::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

impl ValueEnum for ViSolver {
    fn value_variants<'a>() -> &'a [Self] {
        &[ViSolver::Auto, ViSolver::Clarabel, ViSolver::DenseIpm]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(match self {
            ViSolver::Auto => "auto",
            ViSolver::Clarabel => "clarabel",
            ViSolver::DenseIpm => "dense-ipm",
        }))
    }
}

impl ValueEnum for OwnEstimate {
    fn value_variants<'a>() -> &'a [Self] {
        &[OwnEstimate::Ode, OwnEstimate::Action]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(match self {
            OwnEstimate::Ode => "ode",
            OwnEstimate::Action => "action",
        }))
    }
}

/// A law by its [`ValueEnum`] name (spaces around it ignored), refused as an unknown law with
/// the list of the laws.
fn parse_law(text: &str) -> Result<TriggerKind, String> {
    TriggerKind::from_str(text.trim(), false).map_err(|_| {
        let names: Vec<&str> = TriggerKind::ALL.iter().map(|k| k.name()).collect();
        format!(
            "unknown law {:?}: use one of {}",
            text.trim(),
            names.join(", ")
        )
    })
}

/// A whole number from a flag: negative numbers and words are refused in one line.
fn parse_count(text: &str) -> Result<u64, String> {
    let t = text.trim();
    if let Ok(v) = t.parse::<u64>() {
        return Ok(v);
    }
    match t.parse::<f64>() {
        Ok(v) if v < 0.0 => Err(format!("must be a whole number ≥ 0, got {}", fmt_exact(v))),
        Ok(v) if v.fract() == 0.0 && v < 1.8e19 => Ok(v as u64),
        Ok(v) => Err(format!("must be a whole number, got {}", fmt_exact(v))),
        Err(_) => Err(format!("must be a whole number, got {t:?}")),
    }
}

/// A whole number ≥ 1 from a flag (`--runs`, `--threads`).
pub(crate) fn parse_positive_count(text: &str) -> Result<u64, String> {
    match parse_count(text) {
        Ok(0) => Err("must be a whole number ≥ 1, got 0".into()),
        Ok(v) => Ok(v),
        Err(e) => Err(e.replace("≥ 0", "≥ 1")),
    }
}

/// One command with its validated options, ready for [`crate::audit`].
pub enum Request {
    Bounds(BoundsOptions),
    Certify(CertifyOptions),
    Ne(NeOptions),
    Simulate(SimulateOptions),
    Compare(CompareOptions),
    Robust(RobustOptions),
    Sweep(SweepOptions),
    Tune(TuneRequest),
    Merge(Vec<PathBuf>),
    /// `nse-check schema COMMAND`: no game file.
    Schema(SchemaOf),
}

/// `--out` of `simulate`, `compare` and `sweep`.
pub struct OutRequest {
    pub dir: PathBuf,
    pub force: bool,
    /// `--format` (empty: SVG).
    pub formats: Vec<Format>,
}

impl Cli {
    /// The limits of this run: the machine's defaults, lifted by `--max-memory` / `--max-steps`.
    pub fn limits(&self) -> Result<Limits, Error> {
        let mut limits = Limits::from_system();
        if let Some(text) = &self.max_memory {
            limits.max_memory = limits::parse_size(text)
                .map_err(|e| Error::Argument(format!("--max-memory: {e}")))?;
            limits.memory_source = "--max-memory".into();
        }
        if let Some(steps) = self.max_steps {
            limits.max_steps = steps;
        }
        Ok(limits)
    }
}

impl Command {
    /// The shared arguments (`None` for `merge` and `schema`, which read no game file).
    pub fn input(&self) -> Option<&Input> {
        match self {
            Command::Bounds { input, .. }
            | Command::Certify { input, .. }
            | Command::Ne { input, .. }
            | Command::Simulate { input, .. }
            | Command::Compare { input, .. }
            | Command::Robust { input, .. }
            | Command::Sweep { input, .. }
            | Command::Tune { input, .. } => Some(input),
            Command::Merge { .. } | Command::Schema { .. } => None,
        }
    }

    /// `--out` of `simulate`, `compare` and `sweep`.
    pub fn out(&self) -> Option<OutRequest> {
        match self {
            Command::Simulate { common, .. } | Command::Compare { common, .. } => {
                common.output.request()
            }
            Command::Sweep { output, .. } => output.request(),
            _ => None,
        }
    }

    /// Every flag checked, as the options of the command; `progress` shows a progress bar of
    /// the runs on a terminal.
    pub fn request(&self, limits: &Limits) -> Result<Request, Error> {
        Ok(match self {
            Command::Robust {
                failures,
                random,
                family,
                seed,
                explore,
                ..
            } => {
                let count = |v: u64, flag: &str| {
                    usize::try_from(v)
                        .map_err(|_| Error::Argument(format!("--{flag} {v} is too large")))
                };
                if *failures == 0 && *random == 0 {
                    return Err(Error::Argument(
                        "--failures 0 without --random leaves nothing to audit".into(),
                    ));
                }
                Request::Robust(RobustOptions {
                    failures: count(*failures, "failures")?,
                    random: count(*random, "random")?,
                    family: *family,
                    seed: *seed,
                    assess: explore.options(limits)?,
                })
            }
            Command::Sweep {
                axes,
                shard,
                explore,
                ..
            } => Request::Sweep(SweepOptions {
                axes: axes.clone(),
                shard: shard.unwrap_or(Shard::WHOLE),
                assess: explore.options(limits)?,
            }),
            Command::Tune { tune, .. } => Request::Tune(tune.request(limits)?),
            Command::Merge { files } => Request::Merge(files.clone()),
            Command::Bounds {
                p_strategy,
                epsilon,
                ..
            } => Request::Bounds(BoundsOptions {
                suggest: true,
                ..BoundsOptions::new(*p_strategy, *epsilon)?
            }),
            Command::Certify {
                mode,
                check_period,
                no_period_search,
                clock_segments,
                grid,
                structure,
                steps,
                epsilon,
                ..
            } => {
                if !(*epsilon > 0.0 && *epsilon < 1.0) {
                    return Err(Error::Argument(format!(
                        "--epsilon must lie in (0, 1), got {}",
                        fmt_exact(*epsilon)
                    )));
                }
                if *steps > MAX_BISECTION_STEPS {
                    return Err(Error::Argument(format!(
                        "--steps {steps} is refused: at most {MAX_BISECTION_STEPS} (the rate search stops at (upper bound)/2^steps)"
                    )));
                }
                Request::Certify(CertifyOptions {
                    mode: *mode,
                    grid: *grid,
                    structure: *structure,
                    bisection_steps: *steps as usize,
                    epsilon: *epsilon,
                    sigma_scale: true,
                    check_period: *check_period,
                    period_search: !no_period_search,
                    clock_segments: *clock_segments,
                    simulations: true,
                })
            }
            Command::Ne { solver, .. } => Request::Ne(NeOptions { solver: *solver }),
            Command::Simulate { law, common, .. } => Request::Simulate(SimulateOptions {
                law: *law,
                sim: common.options()?,
                threads: common.threads()?,
            }),
            Command::Compare { laws, common, .. } => {
                for (k, law) in laws.iter().enumerate() {
                    if laws[..k].contains(law) {
                        return Err(Error::Argument(format!(
                            "--laws lists {} twice: give each law once",
                            law.name()
                        )));
                    }
                }
                Request::Compare(CompareOptions {
                    laws: laws.clone(),
                    sim: common.options()?,
                    threads: common.threads()?,
                })
            }
            Command::Schema { command } => Request::Schema(*command),
        })
    }

    /// The work of the command, for the size checks of the game file.
    pub fn workload(&self) -> Result<Workload, Error> {
        Ok(match self {
            // each point is checked again for its own work when it is validated
            Command::Bounds { .. }
            | Command::Robust { .. }
            | Command::Sweep { .. }
            | Command::Tune { .. }
            | Command::Merge { .. } => Workload::Bounds,
            Command::Schema { .. } => Workload::Problem,
            Command::Ne { .. } => Workload::Ne,
            Command::Certify {
                mode,
                structure,
                clock_segments,
                ..
            } => Workload::Certify(crate::certify::workload(*mode, *structure, *clock_segments)),
            Command::Simulate { law, common, .. } => common.workload(law.map(|l| vec![l]))?,
            Command::Compare { laws, common, .. } => common.workload(Some(laws.clone()))?,
        })
    }
}

impl SimArgs {
    /// `--threads`: at least 1, at most [`limits::MAX_THREADS`] (refused above, not capped).
    fn threads(&self) -> Result<Option<usize>, Error> {
        match self.threads {
            None => Ok(None),
            Some(0) => Err(Error::Argument("--threads must be ≥ 1".into())),
            Some(k) if k > limits::MAX_THREADS as u64 => {
                let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
                Err(Error::Argument(format!(
                    "--threads {k} is refused: at most {} (this machine has {cores} cores; results do not depend on the thread count)",
                    limits::MAX_THREADS
                )))
            }
            Some(k) => Ok(Some(k as usize)),
        }
    }

    /// `--runs`: at least 1.
    fn runs(&self) -> Result<Option<usize>, Error> {
        match self.runs {
            Some(0) => Err(Error::Argument("--runs must be ≥ 1, got 0".into())),
            Some(r) => usize::try_from(r)
                .map(Some)
                .map_err(|_| Error::Argument(format!("--runs {r} is too large"))),
            None => Ok(None),
        }
    }

    fn options(&self) -> Result<SimOptions, Error> {
        let t = self.tolerance;
        if !(t > 0.0 && t < 1.0) {
            return Err(Error::Argument(format!(
                "--tolerance must be a number in (0, 1), got {}",
                fmt_exact(t)
            )));
        }
        Ok(SimOptions {
            tolerance: t,
            runs: self.runs()?,
            record_trajectory: self.output.out.is_some(),
            progress: true,
            own_estimate: self.own_estimate,
            lyapunov: true,
        })
    }

    /// The simulation's workload for the size checks.
    fn workload(&self, laws: Option<Vec<TriggerKind>>) -> Result<Workload, Error> {
        Ok(Workload::Simulate {
            laws,
            runs: self.runs()?.map(|r| r as u64),
            threads: self.threads()?.unwrap_or_else(rayon::current_num_threads),
            out: self.output.out.is_some(),
        })
    }
}
