//! The `certify` command line: exit codes and JSON keys.

mod common;

#[cfg(feature = "sdp")]
use common::cli::{nse, write_file};

/// The example's game file.
fn example() -> String {
    std::fs::read_to_string("examples/spectrum_access.toml").expect("the example")
}

#[test]
fn non_lq_game_exits_2_with_a_clear_message() {
    let text = example().replace("tau = 1.0", "tau = 1.5");
    common::cli::assert_cli_rejected(
        "certify",
        &text,
        &["--mode", "continuous"],
        "linear-quadratic",
    );
}

#[cfg(not(feature = "sdp"))]
#[test]
fn without_the_sdp_feature_certify_exits_2_and_says_how_to_build() {
    common::cli::assert_cli_rejected("certify", &example(), &[], "--features sdp");
}

#[cfg(feature = "sdp")]
#[test]
fn json_report_has_the_documented_keys_and_exit_0_when_verified() {
    let out = nse()
        .args([
            "certify",
            "examples/spectrum_access.toml",
            "--mode",
            "continuous",
            "--steps",
            "4",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "mode",
        "verified",
        "rate",
        "sigma_scale_max",
        "grid",
        "time_to_epsilon",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["mode"], "continuous");
    assert_eq!(v["verified"], true);
    assert!(v["rate"].as_f64().unwrap() > 0.0);
    assert!(v["rate_result"]["evidence"]["solver_status"].is_string());
}

#[cfg(feature = "sdp")]
#[test]
fn an_uncertifiable_case_exits_1_and_says_not_verified() {
    // the example with a large alpha: the slope-1 loop is unstable
    let f = write_file(&example().replace("alpha = 0.14", "alpha = 5.0"));
    let out = nse()
        .args([
            "certify",
            f.path().to_str().unwrap(),
            "--mode",
            "continuous",
            "--steps",
            "2",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("NOT VERIFIED"), "{text}");
}

#[cfg(feature = "sdp")]
#[test]
fn periodic_json_has_the_sampled_keys_and_continuous_says_what_it_assumes() {
    let out = nse()
        .args([
            "certify",
            "examples/spectrum_access.toml",
            "--mode",
            "periodic",
            "--steps",
            "2",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["mode"], "periodic");
    let s = &v["sampled"];
    assert_eq!(s["check_period"], 0.025);
    assert_eq!(s["verified_at_check_period"], true);
    assert!(s["h_max"].as_f64().unwrap() > 0.025);
    // the example's x* is interior: the exact linearised limit bounds the verified h_max
    let h_lin = s["h_linearised"].as_f64().unwrap();
    assert!((h_lin - 0.3953).abs() < 1e-3, "{h_lin}");
    assert!(s["h_max"].as_f64().unwrap() <= h_lin);
    assert!(v["covers"]
        .as_str()
        .unwrap()
        .contains("checks every h = 0.025"));
    // the text report of the continuous idealisation says what it assumes
    let out = nse()
        .args([
            "certify",
            "examples/spectrum_access.toml",
            "--mode",
            "continuous",
            "--steps",
            "2",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("VERIFIED"))
        .unwrap();
    assert!(line.contains("assumes continuous broadcasting"), "{line}");
    assert!(line.contains("y_ii driven by consensus"), "{line}");
}

/// ε = 1e-320 is a valid accuracy: the time to reach it is finite (ln(1/ε) ≈ 737, computed as
/// −ln ε because 1/ε overflows), and longer than for ε = 1e-3.
#[cfg(feature = "sdp")]
#[test]
fn a_subnormal_epsilon_gives_a_finite_time() {
    let time = |eps: &str| {
        let out = nse()
            .args([
                "certify",
                "examples/spectrum_access.toml",
                "--mode",
                "continuous",
            ])
            .args(["--no-period-search", "--json", "--epsilon", eps])
            .output()
            .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["time_to_epsilon"].as_f64()
    };
    let (tiny, usual) = (time("1e-320"), time("1e-3"));
    let (tiny, usual) = (tiny.expect("a finite time at 1e-320"), usual.unwrap());
    assert!(tiny.is_finite() && tiny > usual, "{tiny} vs {usual}");
}

/// `certify --json` twice: the same bytes (no wall-clock key); `--timing` brings them back.
#[cfg(feature = "sdp")]
#[test]
fn json_is_byte_identical_and_timing_brings_the_seconds_back() {
    let run = |extra: &[&str]| {
        let out = nse()
            .args([
                "certify",
                "examples/spectrum_access.toml",
                "--mode",
                "continuous",
                "--steps",
                "4",
                "--json",
            ])
            .args(extra)
            .output()
            .unwrap();
        String::from_utf8(out.stdout).unwrap()
    };
    let (a, b) = (run(&[]), run(&[]));
    assert_eq!(a, b);
    assert!(!a.contains("seconds\""), "{a}");
    let t: serde_json::Value = serde_json::from_str(&run(&["--timing"])).unwrap();
    assert!(t["seconds"].as_f64().is_some());
    assert!(t["rate_result"]["solver_seconds"].as_f64().is_some());
}

/// The text report leads with the verdict, the rate and C, and never writes "proved" for a
/// margin that was not proved.
#[cfg(feature = "sdp")]
#[test]
fn text_leads_with_the_rate_and_c() {
    let out = nse()
        .args([
            "certify",
            "examples/spectrum_access.toml",
            "--mode",
            "continuous",
            "--steps",
            "4",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let first = text.lines().next().unwrap();
    assert!(first.starts_with("nse-check certify: VERIFIED"), "{first}");
    assert!(first.contains("C = "), "{first}");
    for line in text.lines().filter(|l| l.contains("proved -Phi >=")) {
        assert!(
            !line.contains("~ -"),
            "proved beside a negative eigenvalue: {line}"
        );
    }
}
