//! The `--json` output of every command, on the example and on the test files, against stored
//! outputs in `tests/data/golden/`: a refactoring must not change what a script reads.
//!
//! The comparison is exact on everything but numbers: keys, their order, strings, nesting and
//! the spelling of every number. A number may differ from the stored one only in its last bits
//! (relative 1e-12), which the CPU's vector width can change in BLAS and faer; the test says how
//! many numbers did. `certify`'s outputs are SDP solutions, whose numbers move with the CPU's
//! BLAS kernels: they are compared as [`Numbers::Solver`] says. Keys that report wall-clock time
//! (`seconds`, `*_seconds`) must be absent: `--json` prints them only with `--timing`
//! (tests/certify_cli.rs checks that they come back). `NSE_GOLDEN_BLESS=1` rewrites the stored
//! files (and the test then fails once, so that a blessing is never silent).

mod common;

use std::path::PathBuf;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden")
}

/// A piece of JSON text: a number, or anything else (a string with its quotes, punctuation,
/// whitespace, `true`, `null`).
#[derive(Debug, PartialEq)]
enum Token {
    Number(String),
    Other(String),
}

/// Splits JSON text into numbers and the rest; a number that is the value of a wall-clock key
/// becomes `<seconds>`.
fn tokens(text: &str) -> Vec<Token> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut last_key = String::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '"' {
            let start = i;
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            let s: String = chars[start..i.min(chars.len())].iter().collect();
            last_key = s.trim_matches('"').to_string();
            out.push(Token::Other(s));
        } else if c == '-' || c.is_ascii_digit() {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || "+-.eE".contains(chars[i])) {
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            if last_key == "seconds" || last_key.ends_with("_seconds") {
                out.push(Token::Other("<seconds>".into()));
            } else {
                out.push(Token::Number(s));
            }
        } else {
            out.push(Token::Other(c.to_string()));
            i += 1;
        }
    }
    out
}

/// Compares `got` with `stored`; Err with the first difference.
fn compare(got: &str, stored: &str) -> Result<usize, String> {
    let (a, b) = (tokens(got), tokens(stored));
    let mut last_bits = 0;
    let context = |k: usize, t: &[Token]| -> String {
        t[k.saturating_sub(12)..(k + 3).min(t.len())]
            .iter()
            .map(|x| match x {
                Token::Number(s) | Token::Other(s) => s.as_str(),
            })
            .collect()
    };
    for (k, pair) in a.iter().zip(&b).enumerate() {
        match pair {
            (Token::Number(x), Token::Number(y)) if x != y => {
                let (u, v): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
                let scale = u.abs().max(v.abs()).max(1e-300);
                if (u - v).abs() > 1e-12 * scale {
                    return Err(format!(
                        "number {x} where {y} was stored, at …{}",
                        context(k, &a)
                    ));
                }
                last_bits += 1;
            }
            (x, y) if x != y => {
                return Err(format!(
                    "{x:?} where {y:?} was stored, at …{}",
                    context(k, &a)
                ))
            }
            _ => {}
        }
    }
    if a.len() != b.len() {
        return Err(format!("{} tokens where {} were stored", a.len(), b.len()));
    }
    Ok(last_bits)
}

/// How the numbers of an output are compared with the stored ones.
#[derive(Clone, Copy)]
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
enum Numbers {
    /// To the last bits (relative 1e-12).
    Exact,
    /// The output of an SDP solve (`certify`): Clarabel stops at its first iterate feasible
    /// enough to be checked, and which iterate that is depends on the last bits of OpenBLAS's
    /// kernels, which differ between CPUs. Measured between the machine that stored the files
    /// and an AMD EPYC one (2026-12-21), with the same structure, strings, flags and integer
    /// counts (solver runs, iterations, solves): the reported rates, h_max, C and times moved by
    /// at most 1.3e-3 relative, and the evidence of the solver's W (eigenvalue estimates,
    /// margins, rounding bounds, multipliers) by up to 33 % where it is about 1e-10. So: every
    /// number outside `evidence` within relative 1e-2, every integer exact, and in `evidence`
    /// the sign of every number (a proved margin stays positive); `verified` flags are exact as
    /// every other token.
    Solver,
}

/// Compares `got` with `stored` as JSON values under [`Numbers::Solver`]; Err with the first
/// difference.
fn compare_solver(got: &str, stored: &str) -> Result<usize, String> {
    use serde_json::Value;
    fn walk(a: &Value, b: &Value, path: &str, evidence: bool, n: &mut usize) -> Result<(), String> {
        let differ = || format!("{a} where {b} was stored, at {path}");
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                if !x.keys().eq(y.keys()) {
                    return Err(format!("keys differ at {path}"));
                }
                for (k, v) in x {
                    let ev = evidence || k.contains("evidence");
                    walk(v, &y[k], &format!("{path}.{k}"), ev, n)?;
                }
                Ok(())
            }
            (Value::Array(x), Value::Array(y)) => {
                if x.len() != y.len() {
                    return Err(format!(
                        "{} items where {} were stored, at {path}",
                        x.len(),
                        y.len()
                    ));
                }
                for (k, (u, v)) in x.iter().zip(y).enumerate() {
                    walk(u, v, &format!("{path}[{k}]"), evidence, n)?;
                }
                Ok(())
            }
            (Value::Number(x), Value::Number(y)) if x != y => {
                if x.is_f64() != y.is_f64() || !x.is_f64() {
                    return Err(differ());
                }
                let (u, v) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                let ok = if evidence {
                    u.signum() == v.signum()
                } else {
                    (u - v).abs() <= 1e-2 * u.abs().max(v.abs())
                };
                *n += 1;
                if ok {
                    Ok(())
                } else {
                    Err(differ())
                }
            }
            // the evidence's messages quote its numbers: the words must agree
            (Value::String(x), Value::String(y)) if evidence && mask(x) == mask(y) => Ok(()),
            _ if a == b => Ok(()),
            _ => Err(differ()),
        }
    }
    /// `s` with every number in it (a run of digits, '.', 'e', '+', '-' holding a digit) as '#'.
    fn mask(s: &str) -> String {
        let numeric = |c: char| c.is_ascii_digit() || matches!(c, '.' | 'e' | '+' | '-');
        let mut out = String::new();
        let mut run = String::new();
        for c in s.chars().chain(std::iter::once(' ')) {
            if numeric(c) {
                run.push(c);
                continue;
            }
            if run.chars().any(|c| c.is_ascii_digit()) {
                out.push('#');
            } else {
                out.push_str(&run);
            }
            run.clear();
            out.push(c);
        }
        out.pop();
        out
    }
    let (a, b): (Value, Value) = (
        serde_json::from_str(got).map_err(|e| format!("output is not JSON: {e}"))?,
        serde_json::from_str(stored).map_err(|e| format!("stored file is not JSON: {e}"))?,
    );
    let mut n = 0;
    walk(&a, &b, "", false, &mut n)?;
    Ok(n)
}

/// Runs `nse-check <args> --json` (with `file` as the game file) and checks stdout and the exit
/// code against `tests/data/golden/<name>.json` and `.code`.
fn check(name: &str, command: &str, file: &std::path::Path, extra: &[&str]) -> Result<(), String> {
    check_numbers(name, command, file, extra, Numbers::Exact)
}

/// [`check`] with the numbers compared as `numbers` says.
fn check_numbers(
    name: &str,
    command: &str,
    file: &std::path::Path,
    extra: &[&str],
    numbers: Numbers,
) -> Result<(), String> {
    let out = common::cli::nse()
        .arg(command)
        .arg(file)
        .args(extra)
        .arg("--json")
        .output()
        .expect("runs");
    let got = String::from_utf8(out.stdout).expect("UTF-8");
    let code = out.status.code().unwrap_or(-1).to_string();
    if let Some(line) = got
        .lines()
        .find(|l| l.contains("seconds\": ") && l.trim_start().starts_with('"'))
    {
        return Err(format!(
            "{name}: a wall-clock key without --timing: {}",
            line.trim()
        ));
    }
    let json_path = golden_dir().join(format!("{name}.json"));
    let code_path = golden_dir().join(format!("{name}.code"));
    if std::env::var_os("NSE_GOLDEN_BLESS").is_some() {
        std::fs::create_dir_all(golden_dir()).unwrap();
        std::fs::write(&json_path, &got).unwrap();
        std::fs::write(&code_path, format!("{code}\n")).unwrap();
        return Err(format!("{name}: blessed (NSE_GOLDEN_BLESS is set)"));
    }
    let stored = std::fs::read_to_string(&json_path)
        .map_err(|e| format!("{name}: no stored output {}: {e}", json_path.display()))?;
    let stored_code =
        std::fs::read_to_string(&code_path).map_err(|e| format!("{name}: no stored code: {e}"))?;
    if stored_code.trim() != code {
        return Err(format!(
            "{name}: exit code {code}, stored {}",
            stored_code.trim()
        ));
    }
    let compared = match numbers {
        Numbers::Exact => compare(&got, &stored),
        Numbers::Solver => compare_solver(&got, &stored),
    };
    match compared {
        Ok(0) => Ok(()),
        Ok(n) => {
            eprintln!("{name}: {n} numbers differ from the stored ones (within the tolerance)");
            Ok(())
        }
        Err(e) => Err(format!("{name}: {e}")),
    }
}

fn files() -> (tempfile::TempDir, PathBuf, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let two = dir.path().join("two_player.toml");
    std::fs::write(&two, common::files::TWO_PLAYER).unwrap();
    let ex = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/spectrum_access.toml");
    let osc = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/oscillation.toml");
    (dir, ex, two, osc)
}

fn all_of(results: Vec<Result<(), String>>) {
    let failures: Vec<String> = results.into_iter().filter_map(Result::err).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn json_of_bounds_ne_simulate_and_compare_is_as_stored() {
    let (_dir, ex, two, osc) = files();
    all_of(vec![
        check("bounds_example", "bounds", &ex, &[]),
        check("bounds_two_player", "bounds", &two, &[]),
        check("bounds_oscillation", "bounds", &osc, &[]),
        check(
            "bounds_example_diagonal",
            "bounds",
            &ex,
            &["--p-strategy", "diagonal"],
        ),
        check("ne_example", "ne", &ex, &[]),
        check("ne_two_player", "ne", &two, &[]),
        check("simulate_example", "simulate", &ex, &["--runs", "3"]),
        check(
            "simulate_example_periodic",
            "simulate",
            &ex,
            &["--runs", "2", "--law", "periodic"],
        ),
        check("simulate_two_player", "simulate", &two, &[]),
        check("compare_example", "compare", &ex, &["--runs", "2"]),
        check("compare_two_player", "compare", &two, &[]),
    ]);
}

#[cfg(feature = "sdp")]
#[test]
fn json_of_certify_is_as_stored() {
    let (_dir, ex, two, _) = files();
    all_of(vec![
        check_numbers(
            "certify_example",
            "certify",
            &ex,
            &["--mode", "continuous"],
            Numbers::Solver,
        ),
        check_numbers("certify_two_player", "certify", &two, &[], Numbers::Solver),
        check_numbers(
            "certify_two_player_periodic",
            "certify",
            &two,
            &["--mode", "periodic"],
            Numbers::Solver,
        ),
    ]);
}

#[test]
fn the_comparison_sees_a_changed_key_a_changed_number_and_tolerates_last_bits() {
    let stored = "{\n  \"a\": 1.0,\n  \"seconds\": 0.25,\n  \"b\": \"x\"\n}";
    assert_eq!(compare(stored, stored), Ok(0));
    // wall-clock time is not compared
    assert_eq!(compare(&stored.replace("0.25", "9.5"), stored), Ok(0));
    // the last bits of a number are tolerated and counted
    assert_eq!(
        compare(&stored.replace("1.0", "1.0000000000000002"), stored),
        Ok(1)
    );
    assert!(compare(&stored.replace("1.0", "1.001"), stored).is_err());
    assert!(compare(&stored.replace("\"b\"", "\"c\""), stored).is_err());
    assert!(compare(&stored.replace("\"x\"", "\"y\""), stored).is_err());
    assert!(compare(&stored.replace("1.0", "null"), stored).is_err());
    assert!(compare(&stored.replace("}", ", \"c\": 1}"), stored).is_err());
}

/// The solver comparison still sees what a script reads: a rate off by 2 %, a margin that
/// changes sign, a different iteration count or other words in a message all fail it; a rate off
/// by 0.5 % and a margin off by a third (same sign) do not.
#[test]
fn the_solver_comparison_rejects_what_matters() {
    let stored = r#"{"rate": 0.04, "iterations": 12, "rate_result": {"evidence": {"margin": 1e-10, "failure": "c = 3.9e-21 at pivot 9"}}}"#;
    let with = |rate: &str, iterations: &str, margin: &str, failure: &str| {
        format!(
            r#"{{"rate": {rate}, "iterations": {iterations}, "rate_result": {{"evidence": {{"margin": {margin}, "failure": "{failure}"}}}}}}"#
        )
    };
    let ok = with("0.0402", "12", "1.33e-10", "c = 4.1e-21 at pivot 9");
    assert!(compare_solver(&ok, stored).is_ok());
    for bad in [
        with("0.0408", "12", "1e-10", "c = 3.9e-21 at pivot 9"),
        with("0.04", "13", "1e-10", "c = 3.9e-21 at pivot 9"),
        with("0.04", "12", "-1e-10", "c = 3.9e-21 at pivot 9"),
        with("0.04", "12", "1e-10", "c = 3.9e-21 at row 9"),
    ] {
        assert!(compare_solver(&bad, stored).is_err(), "{bad}");
    }
}
