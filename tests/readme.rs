//! The README's examples are real: every ```toml block is a game file that validates (or, when
//! its first line is `# fragment`, at least TOML), every file of `examples/` that a code block
//! names exists, and the shipped example files validate.

use nse_check::config::Problem;
use std::path::Path;

const README: &str = include_str!("../README.md");

/// A fenced block: the line of its opening fence (1-based), its info string and its text.
struct Fenced {
    line: usize,
    info: String,
    text: String,
}

fn fenced_blocks(markdown: &str) -> Vec<Fenced> {
    let mut blocks = Vec::new();
    let mut open: Option<Fenced> = None;
    for (k, line) in markdown.lines().enumerate() {
        let trimmed = line.trim_start();
        match open.as_mut() {
            None => {
                if let Some(info) = trimmed.strip_prefix("```") {
                    open = Some(Fenced {
                        line: k + 1,
                        info: info.trim().to_string(),
                        text: String::new(),
                    });
                }
            }
            Some(block) => {
                if trimmed.starts_with("```") {
                    blocks.push(open.take().expect("an open block"));
                } else {
                    block.text.push_str(line);
                    block.text.push('\n');
                }
            }
        }
    }
    assert!(open.is_none(), "README.md has an unclosed ``` block");
    blocks
}

/// The lines of every code block: fenced, and indented by four spaces after a blank line
/// (outside fenced blocks and lists' continuation lines, which follow a non-blank line).
fn code_lines(markdown: &str) -> Vec<(usize, String)> {
    let mut lines = Vec::new();
    let mut fenced = false;
    let mut indented = false;
    let mut previous_blank = true;
    for (k, line) in markdown.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            previous_blank = false;
            continue;
        }
        if fenced {
            lines.push((k + 1, line.to_string()));
        } else if line.starts_with("    ") && (indented || previous_blank) {
            indented = true;
            lines.push((k + 1, line.to_string()));
        } else if !line.trim().is_empty() {
            indented = false;
        }
        previous_blank = line.trim().is_empty();
    }
    lines
}

#[test]
fn readme_toml_blocks_validate() {
    let blocks: Vec<Fenced> = fenced_blocks(README)
        .into_iter()
        .filter(|b| b.info == "toml")
        .collect();
    assert!(!blocks.is_empty(), "README.md has no ```toml block");
    let mut whole = 0;
    for block in &blocks {
        let fragment = block.text.lines().next().map(str::trim) == Some("# fragment");
        if fragment {
            if let Err(e) = toml::from_str::<toml::Table>(&block.text) {
                panic!(
                    "README.md line {}: the fragment is not TOML: {e}",
                    block.line
                );
            }
        } else {
            whole += 1;
            if let Err(e) = Problem::from_toml_str(&block.text) {
                panic!(
                    "README.md line {}: the game file does not validate: {e}",
                    block.line
                );
            }
        }
    }
    assert!(whole >= 1, "README.md has no complete game file");
}

#[test]
fn readme_example_files_exist() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut named = 0;
    for (line, text) in code_lines(README) {
        for word in text.split_whitespace() {
            let word = word.trim_matches(|c: char| "`\"'()[],.;:".contains(c));
            if let Some(rest) = word.strip_prefix("examples/") {
                if rest.is_empty() {
                    continue;
                }
                named += 1;
                assert!(
                    root.join(word).is_file(),
                    "README.md line {line}: {word} does not exist (in {text:?})"
                );
            }
        }
    }
    assert!(
        named > 0,
        "no code block of README.md names a file of examples/"
    );
}

#[test]
fn readme_commands_name_existing_examples() {
    // every `nse-check …` or `cargo run … --` command line whose file argument is in examples/
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut commands = 0;
    for (line, text) in code_lines(README) {
        let command = text.trim_start().trim_start_matches("$ ");
        if !(command.starts_with("nse-check ") || command.starts_with("cargo run")) {
            continue;
        }
        let command = command.split('#').next().unwrap_or("");
        for word in command.split_whitespace() {
            if word.starts_with("examples/") {
                commands += 1;
                assert!(
                    root.join(word).is_file(),
                    "README.md line {line}: the command {command:?} names {word}, which does not exist"
                );
            }
        }
    }
    assert!(commands > 0, "no README command runs a file of examples/");
}

/// The inputs of proofs/certify.md's tables (proofs/data, written by its gen_lq.py) stay valid
/// game files, so that the numbers quoted there can be measured again.
#[test]
fn the_proofs_data_files_validate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("proofs/data");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("proofs/data/") {
        let path = entry.expect("a directory entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            let p = Problem::from_path(&path)
                .unwrap_or_else(|e| panic!("{} does not validate: {e}", path.display()));
            assert!(p.players() >= 10, "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 2, "proofs/data holds {n} game files");
}

#[test]
fn shipped_examples_validate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("examples/")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(
        files.iter().any(|p| p.ends_with("cournot.toml")),
        "examples/cournot.toml is missing"
    );
    for path in files {
        if let Err(e) = Problem::from_path(&path) {
            panic!("{} does not validate: {e}", path.display());
        }
    }
}

#[test]
fn cournot_is_a_strongly_monotone_lq_game_on_a_digraph_that_is_not_a_ring() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cournot.toml");
    let p = Problem::from_path(&path).expect("examples/cournot.toml validates");
    assert_eq!(p.players(), 4);
    let nse_check::game::CostModel::LinearQuadratic(lq) = &p.game.cost else {
        panic!("examples/cournot.toml is not linear-quadratic");
    };
    let sym = (&lq.matrix + lq.matrix.transpose()) * 0.5;
    let mu = sym.symmetric_eigenvalues().min();
    assert!(mu > 0.0, "M is not strongly monotone: λ_min(sym M) = {mu}");
    assert!(
        p.network.edge_count() > p.players(),
        "{} edges on {} players: the digraph is a ring",
        p.network.edge_count(),
        p.players()
    );
}
