//! The figures of `--out` (issue #12): every figure in every `--format`, small, decodable, with
//! its text shaped in the shipped font; integer player ticks; no legend for one series; the
//! sweep's heat maps.

mod common;

use common::cli::{nse, write_file};
use nse_check::report::plots::render;
use std::path::Path;

const EX: &str = "examples/spectrum_access.toml";
const MB: u64 = 1 << 20;

/// The figures `simulate --out` writes for the example's law (stochastic), without extension.
const SIMULATE_FIGURES: [&str; 7] = [
    "stochastic_actions",
    "stochastic_broadcasts",
    "stochastic_intervals",
    "stochastic_lyapunov",
    "rate",
    "error",
    "topology",
];

/// The text nodes of a parsed SVG (usvg drops text no font can shape).
fn text_nodes(group: &usvg::Group) -> usize {
    group
        .children()
        .iter()
        .map(|n| match n {
            usvg::Node::Text(_) => 1,
            usvg::Node::Group(g) => text_nodes(g),
            _ => 0,
        })
        .sum()
}

/// The `<text>` elements of an SVG: (x, content).
fn texts(svg: &str) -> Vec<(f64, String)> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let x = t.split("x=\"").nth(1)?.split('"').next()?.parse().ok()?;
            let body = t.split_once('>')?.1.split("</text>").next()?;
            Some((x, body.trim().to_string()))
        })
        .collect()
}

fn check_file(path: &Path) {
    let size = std::fs::metadata(path).unwrap().len();
    assert!(size < MB, "{} is {size} bytes", path.display());
    let bytes = std::fs::read(path).unwrap();
    match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => {
            let tree = render::parse(std::str::from_utf8(&bytes).unwrap()).unwrap();
            assert!(text_nodes(tree.root()) > 0, "{}: no text", path.display());
        }
        Some("png") => {
            let pixmap = resvg::tiny_skia::Pixmap::decode_png(&bytes).unwrap();
            assert!(pixmap.width() >= 900, "{}", path.display());
            assert!(pixmap.height() >= 300, "{}", path.display());
            // the title (the top 50 px) is drawn: text rendered with the shipped font
            let w = pixmap.width() as usize;
            let dark = pixmap.pixels()[..50 * w]
                .iter()
                .filter(|p| {
                    p.alpha() > 0 && (p.red() as u32 + p.green() as u32 + p.blue() as u32) < 200
                })
                .count();
            assert!(
                dark > 200,
                "{}: no title text ({dark} dark pixels)",
                path.display()
            );
        }
        Some("pdf") => assert!(bytes.starts_with(b"%PDF"), "{}", path.display()),
        other => panic!("unexpected file {other:?}"),
    }
}

#[test]
fn simulate_writes_every_figure_in_every_format_under_a_megabyte() {
    let dir = tempfile::tempdir().unwrap();
    let out = nse()
        .args(["simulate", EX, "--runs", "2", "--out"])
        .arg(dir.path())
        .args(["--format", "svg,png,pdf"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{err}");
    for stem in SIMULATE_FIGURES {
        for ext in ["svg", "png", "pdf"] {
            check_file(&dir.path().join(format!("{stem}.{ext}")));
        }
    }
    // the broadcast raster's player axis: the labels left of the plot are exactly 1..=5
    let svg = std::fs::read_to_string(dir.path().join("stochastic_broadcasts.svg")).unwrap();
    let mut players: Vec<String> = texts(&svg)
        .into_iter()
        .filter(|(x, t)| *x < 60.0 && t.parse::<f64>().is_ok())
        .map(|(_, t)| t)
        .collect();
    players.sort();
    assert_eq!(players, ["1", "2", "3", "4", "5"], "{svg:.0}");
    // one law: no legend (its name is in the title), so no legend box
    let rate = std::fs::read_to_string(dir.path().join("rate.svg")).unwrap();
    assert!(rate.contains("(stochastic)"));
    assert!(!texts(&rate).iter().any(|(_, t)| t == "stochastic"));
}

#[test]
fn compare_with_the_periodic_law_stays_under_a_megabyte_per_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = nse()
        .args([
            "compare",
            EX,
            "--laws",
            "stochastic,periodic",
            "--runs",
            "1",
            "--out",
        ])
        .arg(dir.path())
        .args(["--format", "svg,png"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{err}");
    let mut figures = 0;
    for entry in std::fs::read_dir(dir.path()).unwrap() {
        let path = entry.unwrap().path();
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size < MB, "{} is {size} bytes", path.display());
        if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("svg" | "png")
        ) {
            check_file(&path);
            figures += 1;
        }
    }
    assert_eq!(figures, 2 * (2 * 4 + 3));
    // two laws: a legend naming both
    let rate = std::fs::read_to_string(dir.path().join("rate.svg")).unwrap();
    let t = texts(&rate);
    assert!(t.iter().any(|(_, s)| s == "periodic") && t.iter().any(|(_, s)| s == "stochastic"));
}

#[test]
fn a_bad_format_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let f = write_file(&std::fs::read_to_string(EX).unwrap());
    let out = nse()
        .arg("simulate")
        .arg(f.path())
        .arg("--out")
        .arg(dir.path())
        .args(["--format", "svg,gif"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("gif"), "{err}");
}

#[test]
fn sweep_out_writes_heat_maps() {
    let dir = tempfile::tempdir().unwrap();
    let out = nse()
        .args([
            "sweep",
            EX,
            "--grid",
            "algorithm.sigma=0.01..0.8:log:3",
            "--grid",
            "algorithm.beta=1,5",
            "--runs",
            "1",
            "--set",
            "simulation.horizon=5",
            "--out",
        ])
        .arg(dir.path())
        .args(["--format", "svg,png"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    for stem in [
        "sweep_verdict",
        "sweep_communication_rate",
        "sweep_final_error",
    ] {
        for ext in ["svg", "png"] {
            check_file(&dir.path().join(format!("{stem}.{ext}")));
        }
    }
    let svg = std::fs::read_to_string(dir.path().join("sweep_communication_rate.svg")).unwrap();
    assert!(svg.contains("algorithm.sigma (log spacing)"), "{svg:.0}");
    // one axis: a line plot per column
    let one = tempfile::tempdir().unwrap();
    let out = nse()
        .args(["sweep", EX, "--grid", "algorithm.beta=1,5", "--runs", "1"])
        .args(["--set", "simulation.horizon=5", "--out"])
        .arg(one.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    check_file(&one.path().join("sweep_final_error.svg"));
}

#[test]
fn log_axes_label_more_than_the_powers_of_ten_within_a_few_decades() {
    use nse_check::report::plots::style::LogAxis;
    let labelled = |a: LogAxis| {
        (0..=400)
            .map(|k| a.lo * (a.hi / a.lo).powf(k as f64 / 400.0))
            .flat_map(|v| [1.0, 2.0, 5.0].map(|m| m * 10f64.powf(v.log10().floor())))
            .filter(|v| *v >= a.lo && *v <= a.hi)
            .map(|v| a.label(v))
            .filter(|l| !l.is_empty())
            .collect::<std::collections::BTreeSet<_>>()
    };
    // 0.3 to 2: within one decade every 1..9 step is labelled, the ends included
    let a = LogAxis::fit([0.3, 2.0].into_iter());
    assert!(a.lo <= 0.1 && a.hi >= 10.0, "{a:?}");
    assert!(labelled(a).len() >= 3, "{:?}", labelled(a));
    // 10⁻¹² to 10: at most seven powers labelled
    let b = LogAxis::fit([1e-12, 10.0].into_iter());
    let l = labelled(b);
    assert!((3..=7).contains(&l.len()), "{l:?}");
}
