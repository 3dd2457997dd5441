//! `robust`, `sweep` and `merge` as a user runs them.

mod common;

use common::cli::{nse, write_file};
use serde_json::Value;

const EX: &str = "examples/spectrum_access.toml";

/// The witness of the sampled theorem on a bidirectional ring, with a grid fine enough for
/// checks every 1e-4 to 5e-4 (h_max = 5.5e-4 on the ring, 3.8e-4 without any one link).
fn ring() -> String {
    let w = common::files::SAMPLED_WITNESS;
    for needle in [
        "edges = [[1, 2], [2, 3], [3, 1]]",
        "horizon = 10.0\nruns = 10",
    ] {
        assert!(w.contains(needle), "{needle:?} not in the witness");
    }
    w.replacen(
        "edges = [[1, 2], [2, 3], [3, 1]]",
        "edges = [[1, 2], [2, 3], [3, 1], [2, 1], [3, 2], [1, 3]]",
        1,
    )
    .replacen(
        "horizon = 10.0\nruns = 10",
        "horizon = 1.0\nstep = 0.00005\ncheck_period = 0.00025\nruns = 2",
        1,
    )
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = nse().args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> (i32, Value) {
    let (code, out, err) = run(args);
    (
        code,
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}{err}")),
    )
}

#[test]
fn robust_keeps_a_guarantee_that_holds_without_any_one_link_and_names_critical_links() {
    let f = write_file(&ring());
    let path = f.path().to_str().unwrap();
    let (code, r) = json(&["robust", path, "--json"]);
    assert_eq!(code, 0, "{r}");
    assert_eq!(r["robust"], true);
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 6, "one case per link");
    for c in cases {
        assert_eq!(c["removed"].as_array().unwrap().len(), 1);
        assert_eq!(c["strongly_connected"], true);
        assert_eq!(c["verdict"], "holds");
        assert!(c["certified_rate"].as_f64().unwrap() > 0.0);
        assert!(c["communication_rate"].is_number());
    }
    assert_eq!(r["critical_links"].as_array().unwrap().len(), 0);
    assert_eq!(r["certified_fraction"], 1.0);
    // checks every 5e-4 hold on the ring (h_max 5.5e-4) but not without any link (3.8e-4)
    let (code, r) = json(&[
        "robust",
        path,
        "--json",
        "--set",
        "simulation.check_period=0.0005",
    ]);
    assert_eq!(code, 1);
    assert_eq!(r["file"]["verdict"], "holds");
    assert_eq!(r["robust"], false);
    assert_eq!(r["critical_links"].as_array().unwrap().len(), 6);
    assert!(r["cases"][0]["reason"].as_str().unwrap().contains("h_max"));
}

#[test]
fn robust_on_the_example_lists_every_one_link_removal() {
    let (code, r) = json(&["robust", EX, "--json", "--runs", "2"]);
    // the example's own parameters are not certified, so nothing is robust
    assert_eq!(code, 1);
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 8, "the example has 8 links");
    let connected: Vec<&Value> = cases
        .iter()
        .filter(|c| c["strongly_connected"] == true)
        .collect();
    // the ring 1→2→3→4→5→1 is needed; the chords 2→1, 4→2, 5→3 and 5→1 are not
    assert_eq!(connected.len(), 4);
    for c in &connected {
        assert_eq!(c["verdict"], "fails");
        assert!(c["reason"].is_string());
    }
    for c in cases.iter().filter(|c| c["strongly_connected"] == false) {
        assert!(c["verdict"].is_null());
        assert!(c["reason"]
            .as_str()
            .unwrap()
            .contains("not strongly connected"));
    }
    // the text leads with the answer
    let (_, text, _) = run(&["robust", EX, "--runs", "2"]);
    assert!(text.starts_with("nse-check robust: NOT ROBUST"), "{text}");
}

#[test]
fn random_families_are_reproducible_and_strongly_connected() {
    let f = write_file(&ring());
    let path = f.path().to_str().unwrap();
    let args = [
        "robust",
        path,
        "--json",
        "--failures",
        "0",
        "--random",
        "4",
        "--family",
        "er:0.6",
        "--seed",
        "5",
        "--no-simulate",
    ];
    let (_, a) = json(&args);
    let (_, b) = json(&args);
    assert_eq!(a, b);
    let cases = a["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    assert!(cases
        .iter()
        .all(|c| c["strongly_connected"] == true && c["edges"].is_array()));
    let (code, _, err) = run(&["robust", path, "--failures", "0", "--random", "2"]);
    assert_eq!(code, 2);
    assert!(err.contains("--family"), "{err}");
    let (code, _, err) = run(&["robust", path, "--family", "star:3", "--random", "1"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn sweep_of_sigma_by_beta_on_the_example_and_its_shards_merge_to_the_same_bytes() {
    let grid = [
        "--grid",
        "algorithm.sigma=0.0001..0.8:log:8",
        "--grid",
        "algorithm.beta=1,2,5,10",
        "--runs",
        "2",
    ];
    let whole = |extra: &[&str]| {
        let mut args = vec!["sweep", EX];
        args.extend(grid);
        args.extend(extra);
        let (code, out, err) = run(&args);
        assert_eq!(code, 0, "{err}");
        out
    };
    let csv = whole(&[]);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 33, "a header and 32 points");
    assert!(lines[0].starts_with("point,algorithm.sigma,algorithm.beta,verdict,"));
    assert!(lines[1].starts_with("0,0.0001,1,"), "{}", lines[1]);
    assert!(lines[32].starts_with("31,0.8,10,"), "{}", lines[32]);
    let dir = tempfile::tempdir().unwrap();
    for (format, extra) in [("csv", vec![]), ("jsonl", vec!["--json"])] {
        let single = whole(&extra);
        let mut parts = Vec::new();
        for i in 1..=3 {
            let shard = format!("{i}/3");
            let mut e = extra.clone();
            e.extend(["--shard", shard.as_str()]);
            let p = dir.path().join(format!("{i}.{format}"));
            std::fs::write(&p, whole(&e)).unwrap();
            parts.push(p.to_str().unwrap().to_string());
        }
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|s| s.as_str()));
        let (code, merged, err) = run(&args);
        assert_eq!(code, 0, "{err}");
        assert_eq!(
            merged, single,
            "{format}: the merge of 3 shards is not the single run"
        );
        // a shard given twice overlaps
        let (code, _, err) = run(&["merge", &parts[0], &parts[0]]);
        assert_eq!(code, 2);
        assert!(err.contains("overlap"), "{err}");
    }
    // a bad axis is one line, exit 2
    let (code, _, err) = run(&["sweep", EX, "--grid", "algorithm.sigma=0..1:log:3"]);
    assert_eq!(code, 2);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

/// The example checked every 2e-5 (the theorem's h_max on it is about 3e-5 at best), over a
/// short horizon.
const FAST_CHECKS: [&str; 6] = [
    "--set",
    "simulation.check_period=0.00002",
    "--set",
    "simulation.step=0.00002",
    "--set",
    "simulation.horizon=0.05",
];

#[test]
fn tune_on_the_example_returns_a_certified_configuration_that_bounds_holds_on() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tuned.toml");
    let out_s = out.to_str().unwrap();
    let mut args = vec![
        "tune",
        EX,
        "--certificate",
        "theorem",
        "--json",
        "--runs",
        "2",
        "--write",
        out_s,
    ];
    args.extend(FAST_CHECKS);
    let (code, out_text, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out_text.starts_with("{\n  \"schema_version\": 1,\n"));
    let r: Value = serde_json::from_str(&out_text).unwrap();
    assert_eq!(r["certified"], true);
    assert_eq!(r["certificate"], "theorem");
    let p = &r["parameters"];
    assert!(p["alpha"].as_f64().unwrap() > 0.0);
    assert!(p["beta"].as_f64().unwrap() > 0.0);
    assert_eq!(p["sigma"].as_array().unwrap().len(), 5);
    assert_eq!(p["check_period"], 0.00002);
    assert!(r["rate"].as_f64().unwrap() > 0.0);
    let gamma = r["communication_rate"].as_f64().expect("Γ");
    assert!(gamma.is_finite() && gamma >= 0.0);
    assert!(r["final_error"].is_number());
    let pareto = r["pareto"].as_array().unwrap();
    assert!(!pareto.is_empty());
    for q in pareto {
        assert!(q["rate"].as_f64().unwrap() > 0.0);
        assert!(q["communication_rate"].is_number());
        assert!(q["parameters"]["sigma"].is_array());
    }
    // the least Γ of the table is the chosen one
    let least = pareto
        .iter()
        .map(|q| q["communication_rate"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(least, gamma);
    // the written file parses, `bounds` holds on it at its check period, and only the tuned
    // values (and the --set ones) changed
    let (code, b) = json(&["bounds", out_s, "--json"]);
    assert_eq!(code, 0, "{b}");
    assert_eq!(b["verdict"], "holds");
    assert_eq!(b["sampled"]["check_period"], 0.00002);
    assert_eq!(b["parameters"]["alpha"], p["alpha"]);
    assert_eq!(b["parameters"]["beta"], p["beta"]);
    assert_eq!(b["parameters"]["sigma"], p["sigma"]);
    let original = std::fs::read_to_string(EX).unwrap();
    let written = std::fs::read_to_string(&out).unwrap();
    let changed: Vec<&str> = written
        .lines()
        .filter(|l| !original.lines().any(|o| o == *l))
        .map(|l| l.split('=').next().unwrap().trim())
        .collect();
    assert_eq!(
        changed,
        ["alpha", "beta", "sigma", "horizon", "step", "check_period"],
        "{written}"
    );
    assert!(
        written.contains("# The spectrum access game"),
        "comments kept"
    );
    // an existing file is never overwritten without --force
    let mut again = vec![
        "tune",
        EX,
        "--certificate",
        "theorem",
        "--runs",
        "2",
        "--write",
        out_s,
    ];
    again.extend(FAST_CHECKS);
    let (code, _, err) = run(&again);
    assert_eq!(code, 2);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), written);
    again.push("--force");
    let (code, text, err) = run(&again);
    assert_eq!(code, 0, "{err}");
    assert!(text.starts_with("nse-check tune: CERTIFIED"), "{text}");
    // a floor on the rate is respected
    let floor = r["pareto"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| q["rate"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let floor = format!("{:?}", floor * 0.5);
    let mut args = vec![
        "tune",
        EX,
        "--certificate",
        "theorem",
        "--json",
        "--runs",
        "2",
        "--min-rate",
        &floor,
    ];
    args.extend(FAST_CHECKS);
    let (code, r) = json(&args);
    assert_eq!(code, 0, "{r}");
    assert!(r["rate"].as_f64().unwrap() >= floor.parse::<f64>().unwrap());
}

/// Issue #13's must-show in a build with `certify`: `tune` on the example as shipped (checks
/// every 0.025, where the theorem certifies nothing) returns a configuration the LMI verified at
/// that check period, with its Γ; every Pareto point is such a certificate, and the chosen one
/// talks the least.
#[cfg(feature = "sdp")]
#[test]
fn tune_on_the_example_as_shipped_is_certified_by_the_lmi_at_its_check_period() {
    // --certificate auto is the default of this build
    let dir = tempfile::tempdir().unwrap();
    let written = dir.path().join("tuned.toml");
    let written_s = written.to_str().unwrap();
    let (code, r) = json(&["tune", EX, "--json", "--runs", "1", "--write", written_s]);
    assert_eq!(code, 0, "{r}");
    assert_eq!(r["certified"], true);
    assert_eq!(r["certificate"], "lmi");
    assert_eq!(r["check_period"], 0.025);
    assert_eq!(r["parameters"]["check_period"], 0.025);
    assert!(r["rate"].as_f64().unwrap() > 0.0, "{r}");
    let gamma = r["communication_rate"].as_f64().unwrap();
    assert!(gamma > 0.0 && gamma <= 1.0, "{r}");
    let pareto = r["pareto"].as_array().unwrap();
    assert!(!pareto.is_empty());
    for q in pareto {
        assert_eq!(q["certificate"], "lmi", "{q}");
        assert_eq!(q["parameters"]["check_period"], 0.025, "{q}");
        assert!(q["rate"].as_f64().unwrap() > 0.0, "{q}");
        assert!(q["communication_rate"].as_f64().unwrap() >= gamma, "{q}");
    }
    // the file's own σ_i = 0.8/d_i are not certified at 0.025 (certify: s_max ≈ 0.083)
    let sigma: Vec<f64> = r["parameters"]["sigma"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let file = [0.4, 0.4, 0.4, 0.8, 0.8];
    assert!(sigma.iter().zip(file).all(|(s, f)| *s < f), "{sigma:?}");
    // and tune says so about the file as written, with certify's own numbers
    let fc = &r["file_certify"];
    assert_eq!(fc["verified"], false, "{fc}");
    assert_eq!(fc["check_period"], 0.025, "{fc}");
    let s_max = fc["sigma_scale_max"].as_f64().unwrap();
    assert!(s_max > 0.07 && s_max < 0.1, "{fc}");
    // the file tune wrote is certified by certify itself at its check period, at the σ_i
    // tune reports
    let (code, c) = json(&[
        "certify",
        written_s,
        "--mode",
        "event",
        "--no-period-search",
        "--json",
    ]);
    assert_eq!(code, 0, "{c}");
    assert_eq!(c["verified"], true, "{c}");
    assert_eq!(c["sampled"]["check_period"], 0.025, "{c}");
    let certified: Vec<f64> = c["sigma"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(certified, sigma, "{c}");
    assert!(c["sigma_scale_max"].as_f64().unwrap() >= 1.0, "{c}");
}

#[test]
fn tune_never_certifies_past_the_check_period() {
    // the example as shipped: checks every 0.025 are far above any h_max of the theorem
    let (code, r) = json(&[
        "tune",
        EX,
        "--certificate",
        "theorem",
        "--json",
        "--runs",
        "2",
    ]);
    assert_eq!(code, 1, "{r}");
    assert_eq!(r["certified"], false);
    assert!(r["parameters"].is_null() && r["rate"].is_null());
    assert!(r["pareto"].as_array().unwrap().is_empty());
    assert!(r["reason"].as_str().unwrap().contains("0.025"), "{r}");
    // the witness of issue #10 (β = 50, default checks every 0.025): nothing is certified there
    let f = write_file(common::files::SAMPLED_WITNESS);
    let path = f.path().to_str().unwrap();
    let (code, r) = json(&[
        "tune",
        path,
        "--certificate",
        "theorem",
        "--json",
        "--runs",
        "1",
    ]);
    assert_eq!(code, 1, "{r}");
    assert_eq!(r["check_period_source"], "default");
    // checked every 2.5e-4 it is, and the answer holds in `bounds` at that check period
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("witness.toml");
    let out_s = out.to_str().unwrap();
    let sets = [
        "--set",
        "simulation.check_period=0.00025",
        "--set",
        "simulation.step=0.00005",
        "--set",
        "simulation.horizon=0.2",
    ];
    let mut args = vec![
        "tune",
        path,
        "--certificate",
        "theorem",
        "--json",
        "--runs",
        "1",
        "--write",
        out_s,
    ];
    args.extend(sets);
    let (code, r) = json(&args);
    assert_eq!(code, 0, "{r}");
    assert_eq!(r["parameters"]["check_period"], 0.00025);
    let (code, b) = json(&["bounds", out_s, "--json"]);
    assert_eq!(code, 0, "{b}");
    assert_eq!(b["sampled"]["check_period"], 0.00025);
    assert_eq!(b["sampled"]["check_period_source"], "file");
    assert!(b["sampled"]["holds"] == true);
    assert!(b["sampled"]["h_max"].as_f64().unwrap() >= 0.00025);
    // and at the default check period the written parameters do not hold
    let (code, _) = json(&[
        "bounds",
        out_s,
        "--json",
        "--set",
        "simulation.check_period=0.025",
    ]);
    assert_eq!(code, 1);
}

#[test]
fn tune_refuses_bad_flags_in_one_line() {
    for args in [
        vec!["--min-rate", "-1"],
        vec!["--min-rate", "nan"],
        vec!["--min-rate", "x"],
        vec!["--certificate", "proof"],
        vec!["--runs", "0"],
        vec!["--force"],
    ] {
        let mut all = vec!["tune", EX];
        all.extend(&args);
        let (code, _, err) = run(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    if !cfg!(feature = "sdp") {
        let (code, _, err) = run(&["tune", EX, "--certificate", "lmi"]);
        assert_eq!(code, 2);
        assert!(err.contains("sdp"), "{err}");
    }
    let (code, _, err) = run(&["tune", "no/such/file.toml"]);
    assert_eq!(code, 2, "{err}");
}

/// `examples/cluster/sweep-array.sh` as 3 tasks of a Slurm job array (a fake environment), then
/// its `--merge`, and `sweep-parallel.sh` with 3 shards: both equal the unsharded sweep byte for
/// byte.
#[test]
fn the_cluster_scripts_merge_to_the_unsharded_sweep() {
    let grid = [
        "--grid",
        "algorithm.sigma=0.001..0.5:log:4",
        "--grid",
        "algorithm.beta=1,5",
        "--runs",
        "2",
    ];
    let mut args = vec!["sweep", EX];
    args.extend(grid);
    let (code, single, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let bin = env!("CARGO_BIN_EXE_nse-check");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("array");
    for task in 1..=3 {
        let status = std::process::Command::new("bash")
            .arg("examples/cluster/sweep-array.sh")
            .arg(EX)
            .arg(&out)
            .args(grid)
            .env("NSE_CHECK", bin)
            .env("SLURM_ARRAY_TASK_ID", (task + 9).to_string())
            .env("SLURM_ARRAY_TASK_MIN", "10")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .status()
            .unwrap();
        assert!(status.success(), "task {task}");
        assert!(out.join(format!("shard-{task}-of-3.csv")).exists());
    }
    let status = std::process::Command::new("bash")
        .args(["examples/cluster/sweep-array.sh", "--merge"])
        .arg(&out)
        .env("NSE_CHECK", bin)
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.csv")).unwrap(),
        single
    );
    // a missing shard is refused
    std::fs::remove_file(out.join("shard-2-of-3.csv")).unwrap();
    let merge = std::process::Command::new("bash")
        .args(["examples/cluster/sweep-array.sh", "--merge"])
        .arg(&out)
        .env("NSE_CHECK", bin)
        .output()
        .unwrap();
    assert_eq!(merge.status.code(), Some(2));
    // outside a job array the task mode says so
    let outside = std::process::Command::new("bash")
        .arg("examples/cluster/sweep-array.sh")
        .arg(EX)
        .arg(&out)
        .args(grid)
        .env("NSE_CHECK", bin)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!outside.status.success());
    // GNU parallel (or xargs -P where it is not installed)
    let par = dir.path().join("parallel");
    let status = std::process::Command::new("bash")
        .args(["examples/cluster/sweep-parallel.sh", "3", EX])
        .arg(&par)
        .args(grid)
        .env("NSE_CHECK", bin)
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(
        std::fs::read_to_string(par.join("sweep.csv")).unwrap(),
        single
    );
}
