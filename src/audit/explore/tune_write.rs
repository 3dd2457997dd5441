//! `tune --write FILE`: the game file with only the chosen values changed, checked before it is
//! written: it must validate to exactly the point that was certified, and for a theorem
//! certificate `bounds` must hold on it.

use super::tune::{Certificate, TuneReport};
use super::{assess, AssessOptions};
use crate::config::overrides::Override;
use crate::config::{Limits, Problem, Workload};
use crate::Error;
use std::io::Write;
use std::path::Path;

/// The table path of a header line `[a.b]` (not `[[a]]`), comments and spaces ignored.
fn header(line: &str) -> Option<Vec<String>> {
    let t = line.split('#').next()?.trim();
    let inner = t.strip_prefix('[')?.strip_suffix(']')?;
    if inner.starts_with('[') {
        return None;
    }
    Some(inner.split('.').map(|p| p.trim().to_string()).collect())
}

/// `line` is `key = <one complete TOML value>` (so replacing it replaces the whole value).
fn is_whole_entry(line: &str, key: &str) -> bool {
    let Some((k, _)) = line.split_once('=') else {
        return false;
    };
    k.trim() == key && line.parse::<toml::Table>().is_ok()
}

/// The file `text` with each of `sets` written in place: the line `key = …` of its table is
/// replaced when it holds the whole value, else the key is added under the table's header, or
/// the table at the end. The comments and the layout of every other line are kept.
pub fn edit_in_place(text: &str, sets: &[Override]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for s in sets {
        let Some((key, table)) = s.path.split_last() else {
            continue;
        };
        let entry = format!("{key} = {}", s.value);
        let mut current: Vec<String> = Vec::new();
        let mut header_at: Option<usize> = None;
        let mut replaced = false;
        for (k, line) in lines.iter_mut().enumerate() {
            if let Some(h) = header(line) {
                current = h;
                if current == table {
                    header_at = Some(k);
                }
                continue;
            }
            if current == table && is_whole_entry(line, key) {
                *line = entry.clone();
                replaced = true;
                break;
            }
        }
        if replaced {
            continue;
        }
        match header_at {
            Some(k) => lines.insert(k + 1, entry),
            None if table.is_empty() => lines.insert(0, entry),
            None => {
                lines.push(String::new());
                lines.push(format!("[{}]", table.join(".")));
                lines.push(entry);
            }
        }
    }
    lines.join("\n") + "\n"
}

/// The file written from the TOML table (comments lost): when the file's layout defeats
/// [`edit_in_place`] (inline tables, dotted keys).
fn rewritten(text: &str, sets: &[Override]) -> Option<String> {
    let mut table: toml::Table = text.parse().ok()?;
    for s in sets {
        let value: toml::Value = format!("v = {}", s.value)
            .parse::<toml::Table>()
            .ok()?
            .remove("v")?;
        let (key, path) = s.path.split_last()?;
        let mut here = &mut table;
        for p in path {
            here = here
                .entry(p.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()?;
        }
        here.insert(key.clone(), value);
    }
    toml::to_string(&table).ok()
}

/// Writes the chosen point of `report` (which must be certified) as a full game file at `path`.
pub fn write(
    text: &str,
    report: &TuneReport,
    path: &Path,
    force: bool,
    limits: &Limits,
) -> Result<(), Error> {
    let fail = |message: String| Error::Output {
        path: path.display().to_string(),
        message,
    };
    if !report.certified {
        return Err(fail("nothing certified to write".into()));
    }
    let want = Problem::from_toml_str_with_sets(text, &report.sets, limits, &Workload::Bounds)?;
    let same = |t: &str| {
        Problem::from_toml_str_with_sets(t, &[], limits, &Workload::Bounds).is_ok_and(|p| p == want)
    };
    let edited = edit_in_place(text, &report.sets);
    let out = if same(&edited) {
        edited
    } else {
        match rewritten(text, &report.sets) {
            Some(t) if same(&t) => format!(
                "# written by nse-check tune (the original's comments could not be kept)\n{t}"
            ),
            _ => {
                return Err(fail(
                    "the tuned values could not be written into this file's layout".into(),
                ))
            }
        }
    };
    if report.certificate == Some(Certificate::Theorem) {
        let a = assess(
            &out,
            &[],
            &AssessOptions {
                simulate: false,
                runs: None,
                limits: limits.clone(),
            },
        );
        if !a.holds() {
            return Err(fail(format!(
                "refused: bounds does not hold on the file to be written ({})",
                a.reason.unwrap_or_default()
            )));
        }
    }
    let mut file = if force {
        std::fs::File::create(path)
    } else {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
    }
    .map_err(|e| fail(e.to_string()))?;
    file.write_all(out.as_bytes())
        .map_err(|e| fail(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_replaced_in_their_table_and_comments_kept() {
        let text =
            "# top\n[algorithm]\nalpha = 0.1 # a\nbeta = 2.0\n[simulation]\nx0 = [1.0,\n 2.0]\n";
        let sets = vec![
            Override::parse("algorithm.alpha=0.5").unwrap(),
            Override::parse("algorithm.sigma=0.1/d_in").unwrap(),
            Override::parse("simulation.check_period=0.01").unwrap(),
            Override::parse("graph.edges=[[1, 2], [2, 1]]").unwrap(),
        ];
        let out = edit_in_place(text, &sets);
        assert_eq!(
            out,
            "# top\n[algorithm]\nsigma = \"0.1/d_in\"\nalpha = 0.5\nbeta = 2.0\n[simulation]\n\
             check_period = 0.01\nx0 = [1.0,\n 2.0]\n\n[graph]\nedges = [[1, 2], [2, 1]]\n"
        );
    }
}
