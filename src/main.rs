//! The `nse-check` command line: parse ([`nse_check::cli`]) → the command's pipeline
//! ([`nse_check::audit`]) → its report ([`nse_check::report`]) → the exit code.

use clap::Parser;
use nse_check::audit;
use nse_check::cli::{Cli, OutRequest, Request};
use nse_check::config::limits::guard::{self, MemoryGuard};
use nse_check::config::{read_game_text, Problem};
use nse_check::report::figures::{self, planned_files, OutDir, WriteOptions};
use nse_check::report::{self, Report, WithOut};
use std::io::Write;
use std::process::ExitCode;

/// Every allocation is counted: a command whose heap passes the memory limit (for example inside
/// a solver, whose memory the estimates cannot count) ends with one line and exit code 2.
#[global_allocator]
static ALLOCATOR: MemoryGuard = MemoryGuard;

/// Why a command ends without its exit code: an error (exit 2, one line on stderr), or standard
/// output was closed by its reader (a broken pipe: end quietly with the command's code).
enum Stop {
    Failed(nse_check::Error),
    Quiet(i32),
}

macro_rules! stop_from {
    ($($t:ty),*) => {$(
        impl From<$t> for Stop {
            fn from(e: $t) -> Self {
                Stop::Failed(e.into())
            }
        }
    )*};
}
stop_from!(nse_check::Error, nse_check::config::ConfigError);

/// All standard output goes through here: a closed pipe ends the command quietly with `code`
/// (as `cat` and `rg` do), any other write error (a full disk) is an error.
fn print(text: &str, code: i32) -> Result<(), Stop> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Stop::Quiet(code)),
        Err(e) => Err(Stop::Failed(nse_check::Error::Output {
            path: "standard output".into(),
            message: e.to_string(),
        })),
    }
}

/// The line the memory guard writes when the heap passes the limit.
fn guard_message(limits: &nse_check::config::limits::Limits) -> String {
    format!(
        "stopped before its report: the memory in use passed {} ({}); the estimates made \
         before the run do not count a solver's own work space; lift the limit with \
         --max-memory SIZE or make the problem smaller",
        nse_check::config::limits::fmt_bytes(limits.max_memory as f64),
        limits.memory_source
    )
}

/// The command line, for the manifest of `--out`.
fn command_line() -> Vec<String> {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect()
}

/// Prints `report` (text or JSON) and returns its exit code.
fn emit<R: Report>(report: &R, json: report::Format) -> Result<i32, Stop> {
    let code = report.exit_code();
    print(&report::emit(report, json)?, code)?;
    Ok(code)
}

fn run(cli: Cli) -> Result<i32, Stop> {
    let limits = cli.limits()?;
    guard::arm(limits.max_memory, &guard_message(&limits));
    let request = cli.command.request(&limits)?;
    if let Request::Schema(of) = request {
        print(&report::schema(of)?, 0)?;
        return Ok(0);
    }
    let work = cli.command.workload()?;
    let Some(input) = cli.command.input() else {
        // `merge` reads no game file (and `schema` returned above)
        return match request {
            Request::Merge(files) => merge(&files),
            _ => Ok(0),
        };
    };
    let text = read_game_text(&input.file, &limits)?;
    let problem = Problem::from_toml_str_with_sets(&text, &input.sets, &limits, &work)?;
    let json = report::Format {
        json: input.json,
        timing: input.timing,
    };
    let out = cli.command.out();
    match request {
        Request::Robust(options) => emit(
            &audit::explore::robust::robust(&text, &input.sets, &problem, &options)?,
            json,
        ),
        Request::Tune(request) => {
            use audit::explore::{tune, tune_write};
            let mut r = tune::tune(&text, &input.sets, &problem, &request.options)?;
            if let (Some(path), true) = (&request.write, r.certified) {
                tune_write::write(&text, &r, path, request.force, &limits)?;
                r.written = Some(path.display().to_string());
            }
            emit(&r, json)
        }
        Request::Sweep(options) => {
            use audit::explore::sweep;
            let mut dir = out.as_ref().map(|o| OutDir::open(&o.dir)).transpose()?;
            let lock = dir.as_mut().map(|d| d.lock()).transpose()?;
            let rows = sweep::sweep(&text, &input.sets, &options)?;
            let csv: String = std::iter::once(sweep::csv_header(&options.axes))
                .chain(rows.iter().map(sweep::csv_row))
                .collect();
            if let (Some(lock), Some(o)) = (&lock, &out) {
                let write = out_options(o, None);
                let files = figures::sweep_files(&o.dir, &csv, &options.axes, &rows, &write)?;
                let written = lock.write_files(files, &write)?;
                say(&format!(
                    "wrote {} files to {} (listed in {})",
                    written.files.len(),
                    written.dir,
                    written.manifest
                ));
            }
            let s = if json.json {
                rows.iter()
                    .map(sweep::json_line)
                    .collect::<Result<String, _>>()?
            } else {
                csv
            };
            print(&s, 0)?;
            Ok(0)
        }
        // read no game file: handled above
        Request::Merge(_) | Request::Schema(_) => Ok(0),
        Request::Bounds(options) => emit(&audit::bounds(&problem, &options)?, json),
        Request::Certify(options) => emit(&audit::certify(&problem, &options)?, json),
        Request::Ne(options) => emit(&audit::ne(&problem, &options)?, json),
        Request::Simulate(options) => {
            let names: Vec<&str> = options.law_of(&problem).iter().map(|k| k.name()).collect();
            with_out(out, &names, &problem, json, || {
                let (r, runs) = audit::run_simulate(&problem, &options)?;
                Ok((r, vec![runs]))
            })
        }
        Request::Compare(options) => {
            let names: Vec<&str> = options.laws.iter().map(|k| k.name()).collect();
            with_out(out, &names, &problem, json, || {
                audit::run_compare(&problem, &options)
            })
        }
    }
}

/// `nse-check merge`: the shards' outputs joined in point order.
fn merge(files: &[std::path::PathBuf]) -> Result<i32, Stop> {
    let outputs = files
        .iter()
        .map(|f| {
            std::fs::read_to_string(f).map_err(|e| nse_check::Error::Output {
                path: f.display().to_string(),
                message: e.to_string(),
            })
        })
        .collect::<Result<Vec<String>, _>>()?;
    let merged = audit::explore::sweep::merge(&outputs).map_err(nse_check::Error::Argument)?;
    print(&merged, 0)?;
    Ok(0)
}

/// Runs a simulation command with `--out`: the directory is locked and checked (the files of
/// the laws `names`) before the runs, written after them, and listed beside the report.
fn with_out<R: Report + HasLaws>(
    out: Option<OutRequest>,
    names: &[&str],
    problem: &Problem,
    json: report::Format,
    run: impl FnOnce() -> Result<(R, Vec<Vec<nse_check::sim::RunOutput>>), nse_check::Error>,
) -> Result<i32, Stop> {
    let mut dir = out.as_ref().map(|o| OutDir::open(&o.dir)).transpose()?;
    let lock = dir.as_mut().map(|d| d.lock()).transpose()?;
    let force = out.as_ref().is_some_and(|o| o.force);
    if let (Some(lock), Some(o)) = (&lock, &out) {
        if !names.is_empty() {
            lock.check(&planned_files(names, &o.formats), force)?;
        }
    }
    let (r, runs) = run()?;
    match (&lock, &out) {
        (Some(lock), Some(o)) => {
            let pairs: Vec<_> = r
                .laws()
                .into_iter()
                .zip(&runs)
                .map(|(l, o)| (l, o.as_slice()))
                .collect();
            let written = lock.write(&pairs, &out_options(o, Some(problem)))?;
            emit(
                &WithOut {
                    report: &r,
                    out: &written,
                },
                json,
            )
        }
        _ => emit(&r, json),
    }
}

/// The options of an `--out` write: `--force`, `--format`, the command line, the digraph.
fn out_options(o: &OutRequest, problem: Option<&Problem>) -> WriteOptions {
    WriteOptions {
        force: o.force,
        command: command_line(),
        formats: o.formats.clone(),
        network: problem.map(|p| p.network.clone()),
    }
}

/// The report of each law of a simulation command.
trait HasLaws {
    fn laws(&self) -> Vec<&audit::SimReport>;
}

impl HasLaws for audit::SimReport {
    fn laws(&self) -> Vec<&audit::SimReport> {
        vec![self]
    }
}

impl HasLaws for audit::CompareReport {
    fn laws(&self) -> Vec<&audit::SimReport> {
        self.laws.iter().collect()
    }
}

/// One line on stderr; a closed or full stderr is ignored (there is nowhere else to say it).
fn say(message: &str) {
    let line = message.split_whitespace().collect::<Vec<_>>().join(" ");
    let _ = writeln!(std::io::stderr().lock(), "nse-check: {line}");
}

/// clap's error in one line: its first line, its tips, and where to look.
fn clap_one_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines
        .next()
        .unwrap_or("bad arguments")
        .trim_start_matches("error: ")
        .to_string();
    let tips: Vec<&str> = lines.filter(|l| l.starts_with("tip:")).collect();
    let mut out = first;
    for tip in tips {
        out.push_str("; ");
        out.push_str(tip);
    }
    out.push_str(" (see --help)");
    out
}

/// The message of the last panic, kept by the hook for the one-line report.
static PANIC_MESSAGE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

fn main() -> ExitCode {
    // a panic is a bug, but it still ends with one line and exit 2, never a backtrace
    std::panic::set_hook(Box::new(|info| {
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        if let Ok(mut slot) = PANIC_MESSAGE.lock() {
            slot.get_or_insert(format!("{what}{at}"));
        }
    }));
    let code = std::panic::catch_unwind(|| {
        let cli = match Cli::try_parse() {
            Ok(cli) => cli,
            Err(e) if !e.use_stderr() => {
                // --help, --version: to stdout
                return match print(&e.render().to_string(), 0) {
                    Ok(()) | Err(Stop::Quiet(_)) => 0,
                    Err(Stop::Failed(e)) => {
                        say(&e.to_string());
                        2
                    }
                };
            }
            Err(e) => {
                let message = match e.kind() {
                    clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
                    | clap::error::ErrorKind::MissingSubcommand => {
                        "give a command: bounds, ne, simulate, compare, certify or schema (see --help)"
                            .to_string()
                    }
                    _ => clap_one_line(&e),
                };
                say(&message);
                return 2;
            }
        };
        match run(cli) {
            Ok(code) | Err(Stop::Quiet(code)) => code,
            Err(Stop::Failed(e)) => {
                say(&e.to_string());
                e.exit_code()
            }
        }
    });
    let code = code.unwrap_or_else(|_| {
        let what = PANIC_MESSAGE
            .lock()
            .ok()
            .and_then(|m| m.clone())
            .unwrap_or_else(|| "unknown".into());
        say(&format!(
            "internal error (a bug, please report it with the game file): {what}"
        ));
        2
    });
    ExitCode::from(code as u8)
}
