//! The command line: exit codes, one-line errors for every kind of bad input, JSON keys.

mod common;

use common::cli::{nse, write_file};
use common::files::mutate;

/// Runs `bounds` on `text` and returns (exit code, stderr).
fn bounds_on(text: &str) -> (i32, String) {
    let f = write_file(text);
    let out = nse().arg("bounds").arg(f.path()).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Bad input: exit 2, exactly one line on stderr naming `needle`, no panic.
fn assert_rejected(text: &str, needle: &str) {
    common::cli::assert_cli_rejected("bounds", text, &[], needle);
}

#[test]
fn unknown_key() {
    assert_rejected(&mutate("alpha = 0.05", "alpha = 0.05\nalhpa = 1"), "alhpa");
}

#[test]
fn unknown_key_has_its_line() {
    let text = mutate("alpha = 0.05", "alpha = 0.05\nalhpa = 1");
    let line = text.lines().position(|l| l.starts_with("alhpa")).unwrap() + 1;
    assert_rejected(&text, &format!("line {line}"));
}

#[test]
fn wrong_vector_length() {
    assert_rejected(
        &mutate("upper = [4.0, 4.0]", "upper = [4.0, 4.0, 4.0]"),
        "game.upper",
    );
}

#[test]
fn y0_not_square() {
    assert_rejected(
        &mutate("y0 = [[1.0, 0.5], [0.0, 2.0]]", "y0 = [[1.0, 0.5], [0.0]]"),
        "simulation.y0",
    );
}

#[test]
fn y0_wrong_size() {
    assert_rejected(
        &mutate(
            "y0 = [[1.0, 0.5], [0.0, 2.0]]",
            "y0 = [[1.0, 0.5], [0.0, 2.0], [1.0, 1.0]]",
        ),
        "simulation.y0",
    );
}

#[test]
fn lower_above_upper() {
    assert_rejected(
        &mutate("lower = [0.0, 0.0]", "lower = [0.0, 5.0]"),
        "game.lower",
    );
}

#[test]
fn x0_outside_the_action_set() {
    assert_rejected(
        &mutate("x0 = [1.0, 2.0]", "x0 = [1.0, 9.0]"),
        "simulation.x0",
    );
}

#[test]
fn nan_number() {
    assert_rejected(&mutate("beta = 100.0", "beta = nan"), "algorithm.beta");
}

#[test]
fn infinite_number() {
    assert_rejected(
        &mutate("offset = [-3.0, -4.0]", "offset = [-3.0, inf]"),
        "game.cost.offset",
    );
}

#[test]
fn alpha_not_positive() {
    assert_rejected(&mutate("alpha = 0.05", "alpha = 0.0"), "algorithm.alpha");
}

#[test]
fn beta_not_positive() {
    assert_rejected(&mutate("beta = 100.0", "beta = -1.0"), "algorithm.beta");
}

#[test]
fn eta_not_positive() {
    assert_rejected(&mutate("eta = 10.0", "eta = 0"), "algorithm.eta");
}

#[test]
fn c_not_positive() {
    assert_rejected(&mutate("c = 1.0", "c = [1.0, -2.0]"), "algorithm.c");
}

#[test]
fn kappa_not_above_one() {
    assert_rejected(&mutate("kappa = 1.075", "kappa = 1.0"), "algorithm.kappa");
}

#[test]
fn a_outside_the_unit_interval() {
    assert_rejected(&mutate("\na = 0.05", "\na = 1.0"), "algorithm.a");
}

#[test]
fn sigma_not_positive() {
    assert_rejected(&mutate("sigma = 0.01", "sigma = -0.1"), "algorithm.sigma");
}

#[test]
fn sigma_rule_malformed() {
    assert_rejected(
        &mutate("sigma = 0.01", "sigma = \"0.8/d_out\""),
        "algorithm.sigma",
    );
}

#[test]
fn self_loop() {
    assert_rejected(
        &mutate(
            "edges = [[1, 2], [2, 1]]",
            "edges = [[1, 2], [2, 1], [2, 2]]",
        ),
        "self-loop",
    );
}

#[test]
fn player_index_out_of_range() {
    assert_rejected(
        &mutate("edges = [[1, 2], [2, 1]]", "edges = [[1, 2], [2, 3]]"),
        "out of range",
    );
}

#[test]
fn not_strongly_connected_names_the_components() {
    let text = r#"
[game]
lower = 0.0
upper = 1.0
[game.cost]
model = "linear_quadratic"
matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
offset = [0.0, 0.0, 0.0]
[graph]
edges = [[1, 2], [2, 1], [2, 3]]
[algorithm]
alpha = 0.1
beta = 1.0
sigma = 0.1
eta = 1.0
kappa = 1.1
c = 1.0
a = 0.5
"#;
    assert_rejected(text, "{1, 2}, {3}");
}

#[test]
fn one_player() {
    let text = mutate("[game]", "[game]\nplayers = 1");
    assert_rejected(&text, "N > 1");
}

#[test]
fn not_toml() {
    assert_rejected("this is = = not toml [", "not valid TOML");
}

#[test]
fn missing_file() {
    let out = nse()
        .args(["bounds", "/nonexistent/game.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));
}

#[test]
fn bad_epsilon_flag() {
    let f = write_file(common::files::TWO_PLAYER);
    let out = nse()
        .arg("bounds")
        .arg(f.path())
        .args(["--epsilon", "-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn exit_code_zero_when_every_condition_holds() {
    // with checks every 2·10⁻⁴ (below the sampled theorem's h_max ≈ 2.86·10⁻⁴)
    let fast = mutate("step = 0.001", "step = 0.0002")
        .replace("check_period = 0.01", "check_period = 0.0002");
    let (code, err) = bounds_on(&fast);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn exit_code_one_when_checks_are_slower_than_h_max() {
    // the corrected theorem holds for TWO_PLAYER, but checks every 0.01 are too slow
    let (code, _) = bounds_on(common::files::TWO_PLAYER);
    assert_eq!(code, 1);
}

#[test]
fn exit_code_one_on_the_papers_example() {
    let out = nse()
        .args(["bounds", "examples/spectrum_access.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Theorem 1 as published"));
    assert!(text.contains("FAILS"));
}

#[test]
fn bounds_json_has_the_documented_keys() {
    let out = nse()
        .args(["bounds", "examples/spectrum_access.toml", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["players"], 5);
    for key in ["strongly_connected", "in_degree", "laplacian_norm"] {
        assert!(!v["graph"][key].is_null(), "graph.{key}");
    }
    for key in [
        "lambda_min_q",
        "lambda_min_p",
        "lambda_max_p",
        "norm_p",
        "norm_ph",
        "relative_residual",
    ] {
        assert!(v["lyapunov"][key].is_number(), "lyapunov.{key}");
    }
    assert!(v["game"]["mu"].is_number());
    assert_eq!(v["game"]["lipschitz"].as_array().unwrap().len(), 5);
    let p = &v["published"];
    for key in [
        "beta_min",
        "alpha_max",
        "sigma_max",
        "theta",
        "k_v",
        "admissible",
        "conditions",
    ] {
        assert!(p.get(key).is_some(), "published.{key}");
    }
    // a number that does not exist is null, with its reason
    assert!(p["alpha_max"].is_null());
    assert!(p["null_reasons"]["alpha_max"].is_string());
    let c = &p["conditions"][0];
    assert!(c["name"].is_string() && c["holds"].is_boolean() && c["margin"].is_number());
    assert!(v["equilibrium"]["x"].is_array());
    // the corrected theorem, same shape, with a note per differing condition
    let c = &v["corrected"];
    assert_eq!(c["variant"], "corrected");
    assert_eq!(p["variant"], "published");
    for key in [
        "beta_min",
        "alpha_max",
        "sigma_max",
        "theta",
        "k_v",
        "admissible",
        "conditions",
    ] {
        assert!(c.get(key).is_some(), "corrected.{key}");
    }
    assert!(!c["notes"].as_array().unwrap().is_empty());
    assert!(p.get("notes").is_none());
}

#[test]
fn ne_json_has_the_documented_keys() {
    let out = nse()
        .args(["ne", "examples/spectrum_access.toml", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "x",
        "residual",
        "error_bound",
        "status",
        "iterations",
        "active",
        "solver",
        "method",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert_eq!(v["status"], "Solved");
    assert_eq!(v["solver"], "clarabel");
}

#[test]
fn ne_solver_flag_selects_the_dense_interior_point_method() {
    let out = nse()
        .args([
            "ne",
            "examples/spectrum_access.toml",
            "--json",
            "--solver",
            "dense-ipm",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["solver"], "dense_ipm");
    assert_eq!(v["method"], "dense_ipm");
    let x: Vec<f64> = serde_json::from_value(v["x"].clone()).unwrap();
    for (x, want) in x.iter().zip([2.000, 3.987, 6.011, 8.018, 9.990]) {
        assert!((x - want).abs() < 5e-4, "{x} vs the paper's {want}");
    }
    assert!(v["residual"].as_f64().unwrap() <= 1e-9);
}

#[test]
fn ne_rejects_an_unknown_solver() {
    let text = std::fs::read_to_string("examples/spectrum_access.toml").unwrap();
    common::cli::assert_cli_rejected("ne", &text, &["--solver", "simplex"], "--solver");
}

// ---------------------------------------------------------------------------------------------
// Hardening: output failures, sizes before allocation, no silent adjustments, messages, --out.

use std::path::Path;
use std::process::{Command, Stdio};

const EX: &str = "examples/spectrum_access.toml";

fn binary() -> std::path::PathBuf {
    assert_cmd::cargo::cargo_bin("nse-check")
}

/// (exit code, stdout, stderr) of `nse-check args`.
fn run_args(args: &[&str]) -> (i32, String, String) {
    let out = nse().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Exit 2 with exactly one line on stderr that contains every needle, and no panic.
fn assert_one_line_error(args: &[&str], needles: &[&str]) -> String {
    let (code, _, err) = run_args(args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for needle in needles {
        assert!(err.contains(needle), "{err:?} does not mention {needle:?}");
    }
    err
}

/// The example with `from` replaced by `to` (which must occur), in a temporary file.
fn example_with(from: &str, to: &str) -> tempfile::NamedTempFile {
    let text = std::fs::read_to_string(EX).unwrap();
    assert!(text.contains(from), "{from:?} not in the example");
    write_file(&text.replacen(from, to, 1))
}

/// SCALAR(N): `players = N`, scalar bounds and spectrum-access parameters, a directed ring.
fn scalar_file(n: usize) -> String {
    let edges: Vec<String> = (1..=n).map(|i| format!("[{i}, {}]", i % n + 1)).collect();
    format!(
        r#"[game]
players = {n}
lower = 0.0
upper = 16.0
[game.cost]
model = "spectrum_access"
m = 5.7
q = 1.1
r = 20.0
snr_db = 12.0
ber_target = 1e-4
tau = 1.0
[graph]
edges = [{}]
[algorithm]
alpha = 0.14
beta = 1.5
sigma = "0.8/d_in"
eta = 10.0
kappa = 1.075
c = 1.0
a = 0.05
[simulation]
x0 = 1.0
"#,
        edges.join(", ")
    )
}

/// Item 1: a full standard output is one line and exit 2 for every command, never a panic.
#[test]
fn full_stdout_is_an_error_of_one_line_for_every_command() {
    let two = write_file(common::files::TWO_PLAYER);
    let two = two.path().to_str().unwrap();
    for args in [
        vec!["bounds", EX],
        vec!["bounds", EX, "--json"],
        vec!["ne", EX],
        vec!["simulate", two, "--runs", "1"],
        vec!["compare", two, "--laws", "static", "--json"],
        vec!["--help"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(binary())
            .args(&args)
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains("standard output") && !err.contains("panicked"),
            "{err}"
        );
    }
}

/// Item 1: a reader that goes away (`| true`) ends the command quietly with its own code.
#[test]
fn broken_pipe_ends_quietly_with_the_commands_code() {
    for (args, code) in [
        (vec!["bounds", EX], 1),
        (vec!["bounds", EX, "--json"], 1),
        (vec!["ne", EX], 0),
    ] {
        let mut child = Command::new(binary())
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone before anything is printed
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
    // and through a shell pipeline, as a user types it
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("{} bounds {EX} | true", binary().display()))
        .output()
        .unwrap();
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Item 2: SCALAR(100000) is refused from its sizes alone (no 80 GB matrix), with the estimate.
#[test]
fn a_hundred_thousand_players_are_refused_before_allocation() {
    let f = write_file(&scalar_file(100_000));
    let path = f.path().to_str().unwrap();
    let started = std::time::Instant::now();
    for command in ["bounds", "ne", "simulate"] {
        assert_one_line_error(&[command, path], &["needs about", "--max-memory"]);
    }
    assert!(
        started.elapsed().as_secs() < 20,
        "took {:?}",
        started.elapsed()
    );
    // the estimate is in the message and --max-memory lifts only the limit, not the estimate
    let err = assert_one_line_error(&["bounds", path, "--max-memory", "100G"], &["100.0 GiB"]);
    assert!(err.contains("--max-memory"), "{err}");
}

/// Item 2: --max-memory lowers or lifts the limit; a bad size is one line.
#[test]
fn max_memory_flag_sets_the_limit() {
    let f = write_file(&scalar_file(30));
    let path = f.path().to_str().unwrap();
    assert_one_line_error(
        &["bounds", path, "--max-memory", "100K"],
        &["above the memory limit 100.0 KiB (--max-memory)"],
    );
    let (code, _, err) = run_args(&["bounds", path, "--max-memory", "1G"]);
    assert!(code == 0 || code == 1, "{err}");
    assert_one_line_error(
        &["bounds", path, "--max-memory", "lots"],
        &["--max-memory", "not a size"],
    );
    assert_one_line_error(&["bounds", path, "--max-memory", "-1G"], &["--max-memory"]);
}

/// Item 2: `certify`'s estimate counts Clarabel's KKT systems from below, so the star LMI of the
/// event mode at 30 players (more than 40 GiB by that bound) is refused before it starts. (The
/// default `auto` takes the block certificate there, whose estimate fits: proofs/certify.md §11.)
#[test]
fn certify_at_thirty_players_in_event_mode_is_refused_from_its_sizes() {
    let f = write_file(&scalar_file(30));
    let path = f.path().to_str().unwrap();
    let started = std::time::Instant::now();
    assert_one_line_error(
        &[
            "certify",
            path,
            "--structure",
            "star",
            "--max-memory",
            "12G",
        ],
        &["needs about", "Clarabel's KKT system", "--max-memory"],
    );
    assert!(started.elapsed().as_secs() < 10, "{:?}", started.elapsed());
}

/// Item 2: what no estimate counts (a solver's own work space) is counted as it is allocated:
/// a run that passes the limit ends with one line and exit code 2, not with the kernel's kill.
#[cfg(feature = "sdp")]
#[test]
fn a_solver_that_passes_the_memory_limit_is_stopped_with_one_line() {
    // the example's estimate is 15 MiB; its run peaks at 146 MB (it passes with 150M) and
    // passes 60 MiB in its first tenth of a second
    assert_one_line_error(
        &["certify", EX, "--no-period-search", "--max-memory", "60M"],
        &[
            "stopped before its report: the memory in use passed 60.0 MiB (--max-memory)",
            "--max-memory SIZE",
        ],
    );
}

/// Item 2: step = 1e-9 is refused with its number of steps, --max-steps lifts the limit.
#[test]
fn tiny_steps_are_refused_with_the_number_of_steps() {
    let f = example_with("step = 0.0025", "step = 1e-9");
    let path = f.path().to_str().unwrap();
    assert_one_line_error(
        &["simulate", path],
        &[
            "3500000000000 integration steps",
            "100 runs × 1400 checks × 25000000 steps per check",
            "--max-steps",
        ],
    );
    assert_one_line_error(&["compare", path, "--runs", "1"], &["integration steps"]);
    // the limit is a flag: the example's 1.4 million steps are refused under --max-steps 1000
    assert_one_line_error(
        &["simulate", EX, "--max-steps", "1000"],
        &["1400000 integration steps"],
    );
    let two = write_file(common::files::TWO_PLAYER);
    let (code, _, err) = run_args(&[
        "simulate",
        two.path().to_str().unwrap(),
        "--max-steps",
        "20000",
    ]);
    assert!(code == 0 || code == 1, "{err}");
}

/// A file without `step` gets a step that resolves β‖H‖; at β = 10¹⁵ that grid is 10¹⁷ steps,
/// refused in one line after the simulator chose it (the fuzzer's case that ran for hours).
#[test]
fn a_step_the_simulator_shortens_is_checked_against_the_limit() {
    let text =
        common::files::mutate("beta = 100.0", "beta = 1e15").replacen("step = 0.001\n", "", 1);
    for command in ["simulate", "compare"] {
        common::cli::assert_cli_rejected(
            command,
            &text,
            &[],
            "with the step the simulator chose, as the file gives none",
        );
    }
    // the same file with its own step passes the size checks and runs
    let two = write_file(&common::files::mutate("beta = 100.0", "beta = 1e3"));
    let (code, _, err) = run_args(&["simulate", two.path().to_str().unwrap()]);
    assert!(code == 0 || code == 1, "{err}");
}

/// Item 2: --threads 100000 is refused (not capped), saying the limit.
#[test]
fn too_many_threads_are_refused() {
    let two = write_file(common::files::TWO_PLAYER);
    let path = two.path().to_str().unwrap();
    for command in ["simulate", "compare"] {
        assert_one_line_error(
            &[command, path, "--threads", "100000"],
            &["--threads 100000 is refused", "at most 1024"],
        );
    }
}

/// Item 3: a check period that does not divide the horizon is refused with what would run.
#[test]
fn a_horizon_that_is_not_whole_checks_is_refused() {
    let f = example_with("check_period = 0.025", "check_period = 0.026");
    let err = assert_one_line_error(
        &["simulate", f.path().to_str().unwrap()],
        &[
            "simulation.check_period",
            "not a whole number of check periods",
            "35.022",
            "34.996",
        ],
    );
    assert!(err.contains("line "), "{err}");
    // bounds reads the same table and refuses it too
    assert_one_line_error(&["bounds", f.path().to_str().unwrap()], &["35.022"]);
}

/// Item 3: a step that does not divide the check period is refused with the step that would run.
#[test]
fn a_step_that_is_not_a_whole_part_of_the_check_is_refused() {
    let f = example_with("step = 0.0025", "step = 0.003");
    assert_one_line_error(
        &["simulate", f.path().to_str().unwrap()],
        &["simulation.step", "9 steps per check", "0.003125"],
    );
}

/// Item 3: the periodic law only broadcasts at checks: a period that is not a multiple of the
/// check period is refused with the period that would run; the default is a multiple.
#[test]
fn a_period_that_is_not_whole_checks_is_refused() {
    let f = example_with(
        "delta0 = 1.0",
        "delta0 = 1.0\n[algorithm.periodic]\nperiod = 0.03",
    );
    assert_one_line_error(
        &["simulate", f.path().to_str().unwrap()],
        &["algorithm.periodic.period", "every 0.05 (2 checks)"],
    );
    let f = example_with(
        "delta0 = 1.0",
        "delta0 = 1.0\n[algorithm.periodic]\nperiod = 0.05",
    );
    let (code, _, err) = run_args(&["simulate", f.path().to_str().unwrap(), "--law", "periodic"]);
    assert!(code == 0 || code == 1, "{err}");
    // default period with check_period 0.03: the first multiple at or above 0.1 (0.12), no error
    let text = common::files::TWO_PLAYER
        .replace("check_period = 0.01", "check_period = 0.03")
        .replace("horizon = 5.0", "horizon = 6.0")
        .replace("step = 0.001", "step = 0.003");
    let f = write_file(&text);
    let (code, out, err) = run_args(&[
        "simulate",
        f.path().to_str().unwrap(),
        "--law",
        "periodic",
        "--json",
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mean = v["players"][0]["interval_mean"].as_f64().unwrap();
    assert!((mean - 0.12).abs() < 1e-9, "mean interval {mean}");
}

/// Item 4: very large and very small numbers are printed short in messages.
#[test]
fn extreme_numbers_in_messages_are_short() {
    let f = example_with("lower = 0.0", "lower = -1e300");
    let err = assert_one_line_error(&["bounds", f.path().to_str().unwrap()], &["-1e300"]);
    assert!(err.len() < 200, "{err}");
    let err = assert_one_line_error(
        &["bounds", EX, "--epsilon", "-1e-320"],
        &["--epsilon", "-1e-320"],
    );
    assert!(err.len() < 120, "{err}");
    let f = example_with("upper = 16.0", "upper = 1e-320");
    let err = assert_one_line_error(&["bounds", f.path().to_str().unwrap()], &["1e-320"]);
    assert!(err.len() < 200, "{err}");
}

/// Item 4: negative flag values are values (validated in one line), not unknown arguments.
#[test]
fn negative_flag_values_are_validated_in_one_line() {
    let two = write_file(common::files::TWO_PLAYER);
    let path = two.path().to_str().unwrap();
    assert_one_line_error(&["bounds", EX, "--epsilon", "-1"], &["--epsilon", "got -1"]);
    assert_one_line_error(
        &["simulate", path, "--runs", "-1"],
        &["--runs", "≥ 1", "-1"],
    );
    assert_one_line_error(
        &["simulate", path, "--tolerance", "-1"],
        &["--tolerance", "got -1"],
    );
    assert_one_line_error(&["compare", path, "--threads", "-2"], &["--threads", "-2"]);
    assert_one_line_error(&["certify", EX, "--steps", "-1"], &["--steps", "-1"]);
    // over its limit --steps is refused, not clamped
    assert_one_line_error(
        &["certify", EX, "--steps", "41"],
        &["--steps 41 is refused", "at most 40"],
    );
    assert_one_line_error(
        &["certify", EX, "--epsilon", "-1"],
        &["--epsilon", "got -1"],
    );
    assert_one_line_error(
        &["simulate", path, "--max-steps", "-5"],
        &["--max-steps", "-5"],
    );
    // and clap's other errors are one line too
    assert_one_line_error(&["bounds", EX, "--jsn"], &["--jsn", "--json"]);
    assert_one_line_error(&[], &["give a command"]);
}

/// Item 4: a value of the wrong shape says what is expected, in words.
#[test]
fn wrong_shapes_say_what_is_expected() {
    let f = write_file("game = 5\n");
    assert_one_line_error(
        &["bounds", f.path().to_str().unwrap()],
        &["game", "expected a table [game]"],
    );
    assert_rejected(
        &mutate("alpha = 0.05", "alpha = \"fast\""),
        "expected a number",
    );
}

/// Item 4: a number the file writes with more digits than a double holds says so.
#[test]
fn rounding_to_double_precision_is_explained() {
    let f = example_with("kappa = 1.075", "kappa = 1.0000000000000001");
    assert_one_line_error(
        &["bounds", f.path().to_str().unwrap()],
        &[
            "algorithm.kappa",
            "must be > 1, got 1",
            "1.0000000000000001 is 1 in double precision",
        ],
    );
    let f = example_with("alpha = 0.14", "alpha = 1e-400");
    assert_one_line_error(
        &["bounds", f.path().to_str().unwrap()],
        &["algorithm.alpha", "is 0 in double precision"],
    );
}

/// Item 4: a list of the wrong length is blamed, not the list after it.
#[test]
fn the_list_of_the_wrong_length_is_blamed() {
    let f = example_with(
        "m = [5.7, 10.7, 10.3, 9.7, 15.0]",
        "m = [5.7, 10.7, 10.3, 9.7]",
    );
    let err = assert_one_line_error(
        &["bounds", f.path().to_str().unwrap()],
        &["game.cost.m: has 4 entries"],
    );
    assert!(err.contains("line 14"), "{err}");
}

/// Item 4: the seed takes the whole u64 range, as an integer or a string.
#[test]
fn the_seed_takes_every_u64() {
    for seed in ["18446744073709551615", "\"18446744073709551615\"", "0"] {
        let text = mutate("seed = 7", &format!("seed = {seed}"));
        let f = write_file(&text);
        let (code, _, err) = run_args(&["simulate", f.path().to_str().unwrap(), "--runs", "1"]);
        assert!(code == 0 || code == 1, "seed = {seed}: {err}");
    }
    assert_rejected(&mutate("seed = 7", "seed = -1"), "simulation.seed");
    assert_rejected(&mutate("seed = 7", "seed = \"many\""), "simulation.seed");
    assert_rejected(&mutate("seed = 7", "seed = 1.5"), "simulation.seed");
}

/// Item 4: a law given twice to --laws is refused (it would print the same section twice).
#[test]
fn a_law_listed_twice_is_refused() {
    let two = write_file(common::files::TWO_PLAYER);
    assert_one_line_error(
        &[
            "compare",
            two.path().to_str().unwrap(),
            "--laws",
            "static,static",
        ],
        &["--laws lists static twice"],
    );
}

fn simulate_out(dir: &Path, extra: &[&str]) -> (i32, String, String) {
    let two = write_file(common::files::TWO_PLAYER);
    let mut args = vec![
        "simulate",
        two.path().to_str().unwrap(),
        "--runs",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run_args(&args)
}

/// Item 5: --out writes a manifest of what it wrote and lists the files in the report.
#[test]
fn out_writes_a_manifest_and_lists_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = simulate_out(dir.path(), &[]);
    assert!(code == 0 || code == 1, "{err}");
    assert!(out.contains("wrote 10 files to"), "{out}");
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("nse-check-manifest.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(manifest["tool"], "nse-check");
    assert!(manifest["command"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a == "simulate"));
    let files = manifest["files"].as_array().unwrap();
    // 3 CSV files, 4 figures of the law (actions, broadcasts, intervals, V(t)), rate, error, topology
    assert_eq!(files.len(), 10);
    for f in files {
        let name = f["name"].as_str().unwrap();
        let bytes = std::fs::metadata(dir.path().join(name)).unwrap().len();
        assert_eq!(f["bytes"].as_u64(), Some(bytes), "{name}");
        assert!(out.contains(name), "{name} not listed");
    }
    // no temporary file is left behind
    for entry in std::fs::read_dir(dir.path()).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(!name.contains(".tmp-"), "{name}");
    }
    // a second run rewrites its own files; --json carries the list under "out"
    let (code, out, err) = simulate_out(dir.path(), &["--json"]);
    assert!(code == 0 || code == 1, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["out"]["files"].as_array().unwrap().len(), 10);
    assert!(v["law"].is_string());
}

/// Item 5: a file nse-check did not write, or that changed since, is not overwritten without
/// --force.
#[test]
fn out_never_overwrites_what_it_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rate.svg"), "my own figure").unwrap();
    assert_one_line_error(
        &[
            "simulate",
            write_file(common::files::TWO_PLAYER)
                .path()
                .to_str()
                .unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
        ],
        &["rate.svg", "nse-check did not write it", "--force"],
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("rate.svg")).unwrap(),
        "my own figure"
    );
    assert!(
        !dir.path().join("stochastic_series.csv").exists(),
        "nothing is written when refused"
    );
    let (code, _, err) = simulate_out(dir.path(), &["--force"]);
    assert!(code == 0 || code == 1, "{err}");
    assert!(std::fs::read_to_string(dir.path().join("rate.svg"))
        .unwrap()
        .contains("<svg"));
    // a file of the manifest that was edited since is the user's now
    std::fs::write(dir.path().join("stochastic_series.csv"), "edited").unwrap();
    let two = write_file(common::files::TWO_PLAYER);
    assert_one_line_error(
        &[
            "simulate",
            two.path().to_str().unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
        ],
        &["stochastic_series.csv", "changed since nse-check wrote it"],
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("stochastic_series.csv")).unwrap(),
        "edited"
    );
    // files of other laws stay, and stay nse-check's (listed as earlier)
    std::fs::remove_file(dir.path().join("stochastic_series.csv")).unwrap();
    let (code, _, err) = run_args(&[
        "compare",
        two.path().to_str().unwrap(),
        "--laws",
        "static",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let manifest = std::fs::read_to_string(dir.path().join("nse-check-manifest.json")).unwrap();
    let manifest: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    let earlier: Vec<&str> = manifest["earlier"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert!(earlier.contains(&"stochastic_events.csv"), "{earlier:?}");
}

/// Item 5: a second writer of the same directory is refused at once (the first holds the lock).
#[test]
fn out_is_locked_against_a_second_writer() {
    let dir = tempfile::tempdir().unwrap();
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.path().join(".nse-check.lock"))
        .unwrap();
    let mut lock = fd_lock::RwLock::new(lock);
    let _held = lock.try_write().unwrap();
    assert_one_line_error(
        &[
            "simulate",
            write_file(common::files::TWO_PLAYER)
                .path()
                .to_str()
                .unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
        ],
        &["another nse-check is writing to this directory"],
    );
    assert!(!dir.path().join("nse-check-manifest.json").exists());
}

/// Item 5: a write that fails half-way (here a file-size limit, like a full disk) replaces
/// nothing and leaves no truncated file under a final name.
#[test]
fn out_failing_half_way_replaces_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = simulate_out(dir.path(), &[]);
    assert!(code == 0 || code == 1, "{err}");
    let before: Vec<(String, Vec<u8>)> = {
        let mut v: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                (
                    e.file_name().into_string().unwrap(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    };
    let two = write_file(&common::files::TWO_PLAYER.replace("seed = 7", "seed = 8"));
    // SIGXFSZ ignored: a write past the limit fails with EFBIG, as a full disk fails with ENOSPC
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 40; exec {} simulate {} --runs 2 --out {}",
            binary().display(),
            two.path().display(),
            dir.path().display()
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("nothing in") && err.contains("was replaced"),
        "{err}"
    );
    let mut after: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().into_string().unwrap(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    after.sort();
    assert_eq!(
        before.iter().map(|f| &f.0).collect::<Vec<_>>(),
        after.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "no temporary file is left"
    );
    assert!(before == after, "a file was replaced");
}

#[test]
fn ne_never_prints_a_non_solution_as_x_star() {
    // τ = 100: F ≈ 1e192 at the box midpoint; a tolerance relative to ‖F‖ once accepted the
    // midpoint [8, …, 8] (natural residual 17.9) as x*
    let text = std::fs::read_to_string("examples/spectrum_access.toml")
        .unwrap()
        .replace("tau = 1.0", "tau = 100.0");
    let f = write_file(&text);
    let out = nse().arg("ne").arg(f.path()).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// `--set KEY=VALUE` on every command gives the JSON of the file with that value edited; a bad
/// key path or value is exit 2 in one line naming the `--set`.
#[test]
fn set_changes_exactly_that_value_on_every_command() {
    let edited = example_with("sigma = \"0.8/d_in\"", "sigma = 0.001");
    let edited = edited.path().to_str().unwrap();
    for command in [
        vec!["bounds"],
        vec!["ne"],
        vec!["simulate", "--runs", "2"],
        vec!["compare", "--runs", "2", "--laws", "stochastic,periodic"],
    ] {
        let mut with_set = command.clone();
        with_set.extend([EX, "--json", "--set", "algorithm.sigma=0.001"]);
        let mut on_edited = command.clone();
        on_edited.extend([edited, "--json"]);
        let (a_code, a, a_err) = run_args(&with_set);
        let (b_code, b, _) = run_args(&on_edited);
        assert_eq!(a_code, b_code, "{command:?}: {a_err}");
        assert_eq!(a, b, "{command:?}: --set differs from the edited file");
        let (_, plain, _) = run_args(&[&command[..], &[EX, "--json"]].concat());
        if command[0] != "ne" {
            assert_ne!(a, plain, "{command:?}: --set changed nothing");
        }
    }
    assert_one_line_error(
        &["bounds", EX, "--set", "algorithm.alpah=0.02"],
        &["--set algorithm.alpah=0.02", "unknown field"],
    );
    assert_one_line_error(
        &["simulate", EX, "--set", "algorithm.beta=-1"],
        &["--set algorithm.beta=-1", "algorithm.beta"],
    );
    assert_one_line_error(&["ne", EX, "--set", "alpha"], &["--set", "KEY=VALUE"]);
}

/// A weight of 1e300 made Lemma 1's equation singular with no key: the message names the
/// weight, the player pair and what to do, for every command that solves Lemma 1.
#[test]
fn a_weight_beyond_double_precision_is_named() {
    let f = example_with(
        "edges = [[1, 2], [2, 3], [3, 4], [4, 5], [5, 1], [2, 1], [4, 2], [5, 3]]",
        "edges = [[1, 2], [2, 3], [3, 4], [4, 5], [5, 1], [2, 1], [4, 2], [5, 3]]\nweights = [1e300, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
    );
    let path = f.path().to_str().unwrap();
    for command in ["bounds", "simulate"] {
        assert_one_line_error(
            &[command, path],
            &[
                "graph: the weight a_21",
                "player 2 hears player 1",
                "rescale the weights",
            ],
        );
    }
}
