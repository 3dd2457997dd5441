//! The text reports lead with the answer: the verdict in the first line, then what to change;
//! the suggestion is honest (applied to the file, `bounds` holds on it); compare's exit code
//! follows the configured law; one number format.

mod common;

use common::cli::{nse, write_file};

fn example() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/cournot.toml")
}

fn run(args: &[&str], file: &std::path::Path) -> (i32, String) {
    let out = nse()
        .arg(args[0])
        .arg(file)
        .args(&args[1..])
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).expect("UTF-8"),
    )
}

#[test]
fn bounds_leads_with_the_verdict_and_its_suggestion_holds() {
    let (code, text) = run(&["bounds"], &example());
    assert_eq!(code, 1);
    let first = text.lines().next().unwrap();
    assert!(first.starts_with("nse-check bounds: FAILS"), "{first}");
    // the σ_i failures are one line listing the players
    let sigma: Vec<&str> = text
        .lines()
        .take_while(|l| !l.starts_with("Evidence"))
        .filter(|l| l.contains("sigma_i < sigma_max fails"))
        .collect();
    assert_eq!(sigma.len(), 1, "{text}");
    assert!(sigma[0].contains("players 1, 2, 3, 4"), "{}", sigma[0]);
    // no α sup where no β works (the corrected theorem at σ = 0.1/d_in has no β_min)
    let corrected = text.split("Theorem 1 corrected").nth(1).unwrap();
    let corrected = corrected.split("Theorem 1 for checks").next().unwrap();
    assert!(!corrected.contains("alpha sup over beta"), "{corrected}");

    let (_, json) = run(&["bounds", "--json"], &example());
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let s = &v["suggestion"];
    let snippet = s["toml"].as_str().expect("a suggestion");
    // the order: σ before β before α
    let keys: Vec<&str> = s["changes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["key"].as_str().unwrap())
        .collect();
    assert_eq!(
        &keys[..3],
        ["algorithm.sigma", "algorithm.beta", "algorithm.alpha"]
    );
    assert!(text.contains(snippet), "the text prints the JSON's snippet");
    assert!(text.contains("short simulation"), "{text}");
    let g = s["communication"]["rate"].as_f64().unwrap();
    assert!(g > 0.0 && g <= 1.0);

    // pasted into the file (its keys replaced), bounds holds
    let patch: toml::Table = snippet.parse().expect("the snippet is TOML");
    let mut file: toml::Table = std::fs::read_to_string(example()).unwrap().parse().unwrap();
    for (section, keys) in &patch {
        let table = file
            .get_mut(section)
            .and_then(|t| t.as_table_mut())
            .expect("the file has the section");
        for (k, value) in keys.as_table().unwrap() {
            table.insert(k.clone(), value.clone());
        }
    }
    let patched = write_file(&toml::to_string(&file).unwrap());
    let (code, text) = run(&["bounds"], patched.path());
    assert_eq!(code, 0, "{text}");
    assert!(text.starts_with("nse-check bounds: HOLDS"), "{text}");
    // a passing file is told its own communication cost
    assert!(
        text.contains("Communication of the file's configuration: Gamma(T) = "),
        "{text}"
    );

    // and so does the --set form
    let mut args = vec!["bounds".to_string()];
    for a in s["set"].as_array().unwrap() {
        args.push("--set".into());
        args.push(a.as_str().unwrap().into());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, _) = run(&args, &example());
    assert_eq!(code, 0);
}

#[test]
fn compare_exit_code_follows_the_configured_law() {
    // periodic grows its estimates on the example (every 0.1 is too slow), stochastic converges
    let laws = ["compare", "--laws", "stochastic,periodic", "--runs", "2"];
    let (code, text) = run(&laws, &example());
    assert_eq!(code, 0, "{text}");
    assert!(
        text.lines()
            .next()
            .unwrap()
            .contains("CONVERGED for the configured law stochastic"),
        "{text}"
    );
    let table: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("Table 1"))
        .collect();
    assert!(
        table[1].contains("Γ(T)")
            && table[1].contains("final error")
            && table[1].contains("verdict")
    );
    assert!(
        table[3].starts_with("  periodic") && !table[3].contains("converged"),
        "{}",
        table[3]
    );
    let mut args = laws.to_vec();
    args.extend(["--set", "simulation.trigger=\"periodic\""]);
    let (code, text) = run(&args, &example());
    assert_eq!(code, 1, "{text}");
    // the envelope's explanation is printed once, the other laws point to it
    let (_, all) = run(&["compare", "--runs", "2"], &example());
    let reason = "are not covered by Theorem 1 for checks every h";
    assert_eq!(
        all.lines()
            .filter(|l| l.contains("envelope") && l.contains(reason))
            .count(),
        1,
        "{all}"
    );
}

#[test]
fn json_is_byte_identical_without_timing() {
    let a = run(&["bounds", "--json"], &example()).1;
    let b = run(&["bounds", "--json"], &example()).1;
    assert_eq!(a, b);
    assert!(!a.contains("seconds\""), "no wall-clock key by default");
}

#[test]
fn simulate_names_its_errors_and_leads_with_the_verdict() {
    let (code, text) = run(&["simulate", "--runs", "2"], &example());
    assert_eq!(code, 0);
    assert!(text.starts_with("nse-check simulate: CONVERGED"), "{text}");
    let v = text.lines().find(|l| l.contains("verdict:")).unwrap();
    assert!(
        v.contains("final error") && v.contains("last-quarter max"),
        "{v}"
    );
}

#[test]
fn one_number_format_in_bounds() {
    let (_, text) = run(&["bounds"], &example());
    // six significant digits, no fixed six decimals beside scientific, no 0.00e0
    assert!(text.contains("Laplacian ||L|| = 3.66777 "), "{text}");
    assert!(text.contains("Lipschitz l_i = [2.64575, "), "{text}");
    assert!(!text.contains("0.00e0"), "{text}");
    assert!(!text.contains("2.000000"), "{text}");
    assert!(!text.contains("e0 "), "{text}");
}

#[test]
fn ne_leads_with_the_verdict_and_names_the_lipschitz_constant() {
    let (code, text) = run(&["ne"], &example());
    assert_eq!(code, 0);
    let first = text.lines().next().unwrap();
    assert!(
        first.starts_with("nse-check ne: CERTIFIED: x* = [4.8, 3.8, 2.8, 1.8]"),
        "{first}"
    );
    assert!(text.contains("Lipschitz L_F = 5"), "{text}");
    assert!(!text.contains("L = "), "{text}");
}

/// When ξ decides no broadcast (the spectrum example: every check is decided by the
/// deterministic part of the trigger), the report says so in plain words near the top; when ξ
/// does decide (cournot), it does not.
#[test]
fn simulate_says_in_plain_words_when_xi_never_decides() {
    let spectrum =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/spectrum_access.toml");
    let plain = "ξ never decided a broadcast in any run";
    let (_, text) = run(&["simulate", "--runs", "2"], &spectrum);
    let at = text
        .lines()
        .position(|l| l.contains(plain))
        .unwrap_or_else(|| panic!("no plain-words line:\n{text}"));
    assert!(at < 6, "line {at} is not near the top:\n{text}");
    let (_, text) = run(&["simulate", "--runs", "2", "--json"], &spectrum);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["xi"]["decisive_checks"], 0.0);
    let (_, text) = run(&["simulate", "--runs", "2", "--json"], &example());
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["xi"]["decisive_checks"].as_f64().unwrap() > 0.0, "{v}");
    let (_, text) = run(&["simulate", "--runs", "2"], &example());
    assert!(!text.contains(plain), "{text}");
}

/// A σ_i condition that fails for many players is one short line: "all 12 players", not twelve
/// numbers (the JSON keeps one condition per player).
#[test]
fn a_sigma_failure_for_every_player_is_one_short_line() {
    let n = 12;
    let row = |i: usize| {
        let v: Vec<String> = (0..n)
            .map(|j| if i == j { "2.0".into() } else { "0.0".into() })
            .collect();
        format!("[{}]", v.join(", "))
    };
    let matrix: Vec<String> = (0..n).map(row).collect();
    let edges: Vec<String> = (1..=n).map(|i| format!("[{i}, {}]", i % n + 1)).collect();
    let text = format!(
        "[game]\nlower = -1.0\nupper = 1.0\n[game.cost]\nmodel = \"linear_quadratic\"\n\
         matrix = [{}]\noffset = {:?}\n[graph]\nedges = [{}]\n[algorithm]\nalpha = 0.01\n\
         beta = 10.0\nsigma = 0.5\neta = 1.0\nkappa = 1.1\nc = 1.0\na = 0.5\n",
        matrix.join(", "),
        vec![0.5; n],
        edges.join(", ")
    );
    let f = write_file(&text);
    let (code, out) = run(&["bounds"], f.path());
    assert_eq!(code, 1, "{out}");
    let line = out
        .lines()
        .find(|l| l.contains("sigma_i < sigma_max fails"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("for all 12 players"), "{line}");
    assert!(!line.contains("11, 12"), "{line}");
}

/// A file without a [simulation] table is audited at the default check period; when that is
/// above h_max, no `--set` can change it ([simulation] needs x0), so there is no suggestion and
/// the reason says what to add, with a check period and step that make `bounds` hold.
#[test]
fn bounds_without_a_simulation_table_names_the_check_period_to_add() {
    let text = "[game]\nlower = -5.0\nupper = 5.0\n[game.cost]\nmodel = \"linear_quadratic\"\n\
        matrix = [[2.0, 0.5, 0.0, 0.1], [0.5, 2.0, 0.5, 0.0], [0.0, 0.5, 2.0, 0.3], [0.2, 0.0, 0.4, 1.5]]\n\
        offset = [1.0, -1.0, 0.5, 0.2]\n[graph]\nedges = [[1, 2], [2, 3], [3, 4], [4, 1], [1, 3]]\n\
        [algorithm]\nalpha = 0.01\nbeta = 2000.0\nsigma = \"1e-5/d_in\"\neta = 1.0\nkappa = 1.1\nc = 1.0\na = 0.1\n";
    let f = write_file(text);
    let (code, out) = run(&["bounds", "--json"], f.path());
    assert_eq!(code, 1, "{out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["suggestion"].is_null());
    let reason = v["suggestion_reason"].as_str().unwrap();
    assert!(
        reason.starts_with("the file has no [simulation] table, so checks every 0.025"),
        "{reason}"
    );
    let (_, report) = run(&["bounds"], f.path());
    assert!(report.contains(reason), "{report}");
    // the check period and step it names, in a [simulation] table with x0: bounds holds
    let value = |key: &str| {
        let rest = reason.split(&format!("{key} = ")).nth(1).unwrap();
        rest.split([' ', ')']).next().unwrap().to_string()
    };
    let (h, step) = (value("check_period"), value("step"));
    let fixed = write_file(&format!(
        "{text}[simulation]\nx0 = [1.0, 2.0, -1.0, 0.5]\ncheck_period = {h}\nstep = {step}\n"
    ));
    let (code, out) = run(&["bounds"], fixed.path());
    assert_eq!(code, 0, "{out}");
    assert!(out.starts_with("nse-check bounds: HOLDS"), "{out}");
}
