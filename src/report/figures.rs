//! `--out DIR`: CSV trajectories and the figures of [`super::plots`] in the paper's layout
//! (Fig. 1 the digraph, Fig. 2 actions and estimates, Fig. 3 broadcast instants with the
//! inter-event intervals, Fig. 4 Γ(t), Fig. 5 the error, and V(t) against Theorem 1's
//! envelope), each as SVG, PNG and/or PDF (`--format`). The trajectory and the per-run
//! figures are run 0's; runs count from 0, players from 1.
//!
//! Writing is safe against the usual accidents:
//! - one writer at a time: an exclusive lock on `DIR/.nse-check.lock` (fd-lock); a second
//!   `--out DIR` is refused at once;
//! - nothing half-written under a final name: every file is first written in full (and synced)
//!   to a temporary name in `DIR`, then all are renamed into place; a failure (a full disk)
//!   removes the temporary files and replaces nothing;
//! - a manifest, `DIR/nse-check-manifest.json`, lists what the last run wrote (name, bytes,
//!   FNV-1a hash, the command) and what earlier runs wrote that it did not rewrite;
//! - a file that is not in the manifest, or changed since nse-check wrote it, is never
//!   overwritten unless `force` is given.

use super::csv::{events_csv, series_csv, trajectory_csv};
use super::plots::{self, Format};
use crate::audit::SimReport;
use crate::network::Digraph;
use crate::sim::RunOutput;
use crate::Error;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The manifest of what nse-check wrote to an `--out` directory.
pub const MANIFEST: &str = "nse-check-manifest.json";

/// The lock file that keeps a second writer out of an `--out` directory.
pub const LOCK: &str = ".nse-check.lock";

fn out_error(path: &Path, message: impl std::fmt::Display) -> Error {
    Error::Output {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// One file of a manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ManifestFile {
    /// A plain file name in the directory.
    pub name: String,
    pub bytes: u64,
    /// FNV-1a (64 bits) of the contents, in hex.
    pub fnv1a64: String,
    /// The command that wrote it (for files of earlier runs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<Vec<String>>,
}

/// `nse-check-manifest.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub tool: String,
    pub version: String,
    /// The command line of the run that wrote `files`.
    pub command: Vec<String>,
    /// What that run wrote.
    pub files: Vec<ManifestFile>,
    /// What earlier runs wrote that it did not rewrite (still nse-check's, unchanged or not).
    #[serde(default)]
    pub earlier: Vec<ManifestFile>,
}

impl Manifest {
    fn entry(&self, name: &str) -> Option<&ManifestFile> {
        self.files
            .iter()
            .chain(&self.earlier)
            .find(|f| f.name == name)
    }
}

/// FNV-1a, 64 bits: a cheap check that a file is still what nse-check wrote.
pub fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A plain file name (no separator, not `.` or `..`): the only names a manifest may list.
fn plain_name(name: &str) -> bool {
    !name.is_empty() && name != "." && name != ".." && !name.contains(['/', '\\', '\0'])
}

/// What one `--out` run wrote.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Written {
    pub dir: String,
    pub manifest: String,
    /// The paths written, in order.
    pub files: Vec<String>,
}

/// Options of [`OutLock::write`].
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    /// Overwrite files that nse-check did not write (or that changed since).
    pub force: bool,
    /// The command line, for the manifest.
    pub command: Vec<String>,
    /// The figures' formats (`--format`; empty: SVG only).
    pub formats: Vec<Format>,
    /// The game's digraph, drawn as `topology` (the paper's Fig. 1) when given.
    pub network: Option<Digraph>,
}

impl WriteOptions {
    /// The formats, SVG when none is given, each once.
    pub fn formats(&self) -> Vec<Format> {
        let mut f = self.formats.clone();
        if f.is_empty() {
            f.push(Format::Svg);
        }
        f.sort();
        f.dedup();
        f
    }
}

/// An `--out` directory with its lock file open.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    lock: fd_lock::RwLock<File>,
}

/// The exclusive lock on an [`OutDir`], held until dropped.
#[derive(Debug)]
pub struct OutLock<'a> {
    dir: &'a Path,
    _guard: fd_lock::RwLockWriteGuard<'a, File>,
}

impl OutDir {
    /// Creates `dir` if needed and opens its lock file.
    pub fn open(dir: &Path) -> Result<Self, Error> {
        if dir.exists() && !dir.is_dir() {
            return Err(out_error(dir, "exists and is not a directory"));
        }
        std::fs::create_dir_all(dir).map_err(|e| out_error(dir, e))?;
        let path = dir.join(LOCK);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| out_error(&path, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            lock: fd_lock::RwLock::new(file),
        })
    }

    /// Takes the exclusive lock, or fails at once when another nse-check holds it.
    pub fn lock(&mut self) -> Result<OutLock<'_>, Error> {
        let OutDir { dir, lock } = self;
        match lock.try_write() {
            Ok(guard) => Ok(OutLock {
                dir: dir.as_path(),
                _guard: guard,
            }),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => Err(out_error(
                dir,
                format!(
                    "another nse-check is writing to this directory (it holds {}); wait for it or use another --out",
                    dir.join(LOCK).display()
                ),
            )),
            Err(e) => Err(out_error(&dir.join(LOCK), e)),
        }
    }
}

impl OutLock<'_> {
    /// The directory's manifest: `Ok(None)` when there is none, an error when a file of that
    /// name is not one nse-check wrote (and `force` is not given).
    fn manifest(&self, force: bool) -> Result<Option<Manifest>, Error> {
        let path = self.dir.join(MANIFEST);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) if force => {
                let _ = e;
                return Ok(None);
            }
            Err(e) => return Err(out_error(&path, e)),
        };
        match serde_json::from_str::<Manifest>(&text) {
            Ok(m)
                if m.tool == "nse-check"
                    && m.files.iter().chain(&m.earlier).all(|f| plain_name(&f.name)) =>
            {
                Ok(Some(m))
            }
            _ if force => Ok(None),
            _ => Err(out_error(
                &path,
                "exists but is not a manifest nse-check wrote: use --force to replace it, or another --out",
            )),
        }
    }

    /// Refuses when one of `names` exists in the directory and nse-check did not write it
    /// (it is not in the manifest, or it changed since), unless `force`.
    pub fn check(&self, names: &[String], force: bool) -> Result<(), Error> {
        let manifest = self.manifest(force)?;
        for name in names.iter().map(String::as_str).chain([MANIFEST]) {
            let path = self.dir.join(name);
            let meta = match std::fs::symlink_metadata(&path) {
                Ok(m) => m,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(out_error(&path, e)),
            };
            if !meta.is_file() {
                return Err(out_error(
                    &path,
                    "exists and is not a regular file; nse-check will not replace it",
                ));
            }
            if name == MANIFEST || force {
                continue;
            }
            let ours = manifest.as_ref().and_then(|m| m.entry(name));
            let Some(entry) = ours else {
                return Err(out_error(
                    &path,
                    format!(
                        "exists and nse-check did not write it (it is not in {MANIFEST}): use --force to overwrite it, or another --out"
                    ),
                ));
            };
            let bytes = std::fs::read(&path).map_err(|e| out_error(&path, e))?;
            if bytes.len() as u64 != entry.bytes || fnv1a64(&bytes) != entry.fnv1a64 {
                return Err(out_error(
                    &path,
                    format!(
                        "changed since nse-check wrote it (see {MANIFEST}): use --force to overwrite it, or another --out"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Writes every file for the laws given (one report and its runs per law), each in full
    /// under a temporary name first, then renamed into place, then the manifest.
    pub fn write(
        &self,
        laws: &[(&SimReport, &[RunOutput])],
        options: &WriteOptions,
    ) -> Result<Written, Error> {
        let files = render_all(self.dir, laws, options)?;
        self.write_files(files, options)
    }

    /// Writes `files` (name, contents), each in full under a temporary name first, then
    /// renamed into place, then the manifest.
    pub fn write_files(
        &self,
        files: Vec<(String, Vec<u8>)>,
        options: &WriteOptions,
    ) -> Result<Written, Error> {
        let names: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
        self.check(&names, options.force)?;
        let previous = self.manifest(options.force)?;
        let stamp = format!("{}-{}", std::process::id(), unique());
        let mut staged: Vec<(PathBuf, PathBuf)> = Vec::new();
        let cleanup = |staged: &[(PathBuf, PathBuf)]| {
            for (tmp, _) in staged {
                let _ = std::fs::remove_file(tmp);
            }
        };
        for (name, bytes) in &files {
            let target = self.dir.join(name);
            let tmp = self.dir.join(format!(".{name}.tmp-{stamp}"));
            staged.push((tmp.clone(), target.clone()));
            if let Err(e) = write_synced(&tmp, bytes) {
                cleanup(&staged);
                return Err(out_error(
                    &target,
                    format!("{e} (nothing in {} was replaced)", self.dir.display()),
                ));
            }
        }
        // the manifest: this run's files, and what earlier runs wrote that this one did not
        let entry = |name: &str, bytes: &[u8]| ManifestFile {
            name: name.to_string(),
            bytes: bytes.len() as u64,
            fnv1a64: fnv1a64(bytes),
            command: None,
        };
        let mut earlier: Vec<ManifestFile> = Vec::new();
        if let Some(p) = &previous {
            for f in p.files.iter().map(|f| ManifestFile {
                command: f.command.clone().or_else(|| Some(p.command.clone())),
                ..f.clone()
            }) {
                earlier.push(f);
            }
            earlier.extend(p.earlier.iter().cloned());
        }
        earlier.retain(|f| !names.contains(&f.name) && self.dir.join(&f.name).is_file());
        let manifest = Manifest {
            tool: "nse-check".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            command: options.command.clone(),
            files: files.iter().map(|(n, b)| entry(n, b)).collect(),
            earlier,
        };
        let manifest_path = self.dir.join(MANIFEST);
        let manifest_tmp = self.dir.join(format!(".{MANIFEST}.tmp-{stamp}"));
        let text = serde_json::to_string_pretty(&manifest)
            .map_err(|e| out_error(&manifest_path, e))?
            + "\n";
        if let Err(e) = write_synced(&manifest_tmp, text.as_bytes()) {
            cleanup(&staged);
            let _ = std::fs::remove_file(&manifest_tmp);
            return Err(out_error(
                &manifest_path,
                format!("{e} (nothing in {} was replaced)", self.dir.display()),
            ));
        }
        for (k, (tmp, target)) in staged.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, target) {
                cleanup(&staged[k..]);
                let _ = std::fs::remove_file(&manifest_tmp);
                return Err(out_error(target, e));
            }
        }
        std::fs::rename(&manifest_tmp, &manifest_path).map_err(|e| out_error(&manifest_path, e))?;
        Ok(Written {
            dir: self.dir.display().to_string(),
            manifest: manifest_path.display().to_string(),
            files: staged
                .iter()
                .map(|(_, t)| t.display().to_string())
                .collect(),
        })
    }
}

/// A number that differs between calls in one process (temporary names).
fn unique() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// Writes `bytes` to a new file at `path` and syncs it to the disk, so that a full disk shows
/// up here and not later.
fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    let result = f.write_all(bytes).and_then(|_| f.sync_all());
    if result.is_err() {
        drop(f);
        let _ = std::fs::remove_file(path);
    }
    result
}

/// The figures of each law (run 0), without their extension.
const LAW_FIGURES: [&str; 4] = ["actions", "broadcasts", "intervals", "lyapunov"];
/// The figures of all laws together, and the digraph's.
const SHARED_FIGURES: [&str; 3] = ["rate", "error", "topology"];

/// The names [`OutLock::write`] writes for these laws in these formats (SVG when none is
/// given; the trajectory and the actions figure of run 0 included).
pub fn planned_files(laws: &[&str], formats: &[Format]) -> Vec<String> {
    let options = WriteOptions {
        formats: formats.to_vec(),
        ..WriteOptions::default()
    };
    let formats = options.formats();
    let figure = |stem: String, names: &mut Vec<String>| {
        for f in &formats {
            names.push(format!("{stem}.{}", f.extension()));
        }
    };
    let mut names = Vec::new();
    for law in laws {
        for suffix in ["series.csv", "events.csv", "trajectory.csv"] {
            names.push(format!("{law}_{suffix}"));
        }
        for fig in LAW_FIGURES {
            figure(format!("{law}_{fig}"), &mut names);
        }
    }
    for fig in SHARED_FIGURES {
        figure(fig.to_string(), &mut names);
    }
    names
}

/// Writes every file for the laws given (one report and its runs per law) to `dir`: locks it,
/// refuses to overwrite files nse-check did not write, and writes atomically (see the module).
pub fn write_all(dir: &Path, laws: &[(&SimReport, &[RunOutput])]) -> Result<Vec<String>, Error> {
    write_all_with(dir, laws, &WriteOptions::default()).map(|w| w.files)
}

/// [`write_all`] with options (`--force`, the command line for the manifest).
pub fn write_all_with(
    dir: &Path,
    laws: &[(&SimReport, &[RunOutput])],
    options: &WriteOptions,
) -> Result<Written, Error> {
    let mut out = OutDir::open(dir)?;
    let lock = out.lock()?;
    lock.write(laws, options)
}

/// A figure in every format asked for: (name, contents) per format.
pub fn figure_files(
    dir: &Path,
    stem: &str,
    svg: &str,
    formats: &[Format],
) -> Result<Vec<(String, Vec<u8>)>, Error> {
    formats
        .iter()
        .map(|f| {
            let name = format!("{stem}.{}", f.extension());
            plots::render(svg, *f)
                .map(|bytes| (name.clone(), bytes))
                .map_err(|e| out_error(&dir.join(&name), e))
        })
        .collect()
}

/// Every file's name and contents, in memory (nothing is written yet).
fn render_all(
    dir: &Path,
    laws: &[(&SimReport, &[RunOutput])],
    options: &WriteOptions,
) -> Result<Vec<(String, Vec<u8>)>, Error> {
    let formats = options.formats();
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let figure = |files: &mut Vec<(String, Vec<u8>)>, stem: String, svg: plots::Figure| {
        let svg = svg.map_err(|e| out_error(&dir.join(format!("{stem}.svg")), e))?;
        figure_files(dir, &stem, &svg, &formats).map(|f| files.extend(f))
    };
    for (report, runs) in laws {
        let law = report.law.name();
        files.push((format!("{law}_series.csv"), series_csv(report).into_bytes()));
        files.push((format!("{law}_events.csv"), events_csv(runs).into_bytes()));
        if let Some(run0) = runs.first() {
            if run0.trajectory.is_some() {
                files.push((
                    format!("{law}_trajectory.csv"),
                    trajectory_csv(run0).into_bytes(),
                ));
                figure(
                    &mut files,
                    format!("{law}_actions"),
                    plots::actions_svg(report, run0),
                )?;
            }
            figure(
                &mut files,
                format!("{law}_broadcasts"),
                plots::broadcasts_svg(report, run0),
            )?;
            figure(
                &mut files,
                format!("{law}_intervals"),
                plots::intervals_svg(report, run0),
            )?;
            figure(
                &mut files,
                format!("{law}_lyapunov"),
                plots::lyapunov_svg(report, run0),
            )?;
        }
    }
    let reports: Vec<&SimReport> = laws.iter().map(|(r, _)| *r).collect();
    figure(&mut files, "rate".into(), plots::rate_svg(&reports))?;
    figure(&mut files, "error".into(), plots::error_svg(&reports))?;
    if let Some(g) = &options.network {
        figure(&mut files, "topology".into(), plots::topology_svg(g))?;
    }
    Ok(files)
}

/// The files of `sweep --out`: the rows as CSV (`sweep.csv`, the columns of the command's
/// CSV output) and the heat maps of [`plots::sweep_figures`] in every format asked for.
pub fn sweep_files(
    dir: &Path,
    csv: &str,
    axes: &[crate::explore::grid::Axis],
    rows: &[crate::audit::explore::sweep::SweepRow],
    options: &WriteOptions,
) -> Result<Vec<(String, Vec<u8>)>, Error> {
    let mut files = vec![("sweep.csv".to_string(), csv.as_bytes().to_vec())];
    for (stem, svg) in plots::sweep_figures(axes, rows) {
        let svg = svg.map_err(|e| out_error(&dir.join(format!("{stem}.svg")), e))?;
        files.extend(figure_files(dir, &stem, &svg, &options.formats())?);
    }
    Ok(files)
}
