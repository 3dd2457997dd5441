//! The broadcasts of run 0: each player's triggering instants (the paper's Fig. 3), as ticks
//! when they are few and as binned shares of the checks when they are dense (so that no
//! figure grows with the number of broadcasts, e.g. the periodic law of `compare`), and the
//! distribution of each player's inter-event intervals. Players count from 1.

use super::style::{
    colour, fail, finite_range, font, note, note_height, tick_label, LogAxis, GREY, LABEL, TICK,
    TITLE, WIDTH,
};
use super::Figure;
use crate::audit::SimReport;
use crate::sim::RunOutput;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;

/// Above this many broadcasts of one player, the raster is binned.
const MAX_TICKS_PER_PLAYER: usize = 150;
/// At most this many bins in all (players × time bins).
const MAX_CELLS: usize = 6000;
/// Histogram bins of the intervals.
const INTERVAL_BINS: usize = 30;

/// The label of a tick of the player axis: the player's number at an integer 1..=n, nothing
/// elsewhere (so the axis never shows 2.5 players).
pub fn player_label(v: f64, n: usize) -> String {
    let r = v.round();
    if (v - r).abs() < 1e-6 && r >= 1.0 && r <= n as f64 {
        format!("{}", r as usize)
    } else {
        String::new()
    }
}

/// How many key points to ask for on the player axis: every player up to 15.
fn player_key_points(n: usize) -> usize {
    if n <= 15 {
        n + 1
    } else {
        8
    }
}

/// Six labelled ticks of a linear axis.
const LINEAR: (usize, &dyn Fn(&f64) -> String) = (6, &|v: &f64| tick_label(*v));

fn rows_height(n: usize) -> u32 {
    (n as u32 * 30).clamp(150, 560)
}

/// Rows of players against `x`, with the bars of `draw_rows` (x from, x to, player, height
/// share of the row, colour alpha); `grey_from` greys the stretch after it.
#[allow(clippy::too_many_arguments)]
fn player_rows<XR>(
    title: &str,
    x_desc: &str,
    x: XR,
    x_ticks: (usize, &dyn Fn(&f64) -> String),
    n: usize,
    bars: &[(f64, f64, usize, f64, f64)],
    grey_from: Option<(f64, f64)>,
    caption: &str,
) -> Figure
where
    XR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let height = rows_height(n) + TITLE + LABEL + TICK + 40 + note_height(Some(caption));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let area = root.titled(title, font(TITLE)).map_err(fail)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(8)
            .margin_right(16)
            .margin_bottom(note_height(Some(caption)) + 6)
            .x_label_area_size(LABEL + TICK + 14)
            .y_label_area_size(LABEL + TICK * 2 + 10)
            .build_cartesian_2d(x, 0.5..(n as f64 + 0.5))
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("player")
            .x_labels(x_ticks.0)
            .y_labels(player_key_points(n))
            .x_label_formatter(x_ticks.1)
            .y_label_formatter(&|v| player_label(*v, n))
            .label_style(font(TICK))
            .axis_desc_style(font(LABEL))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(0xF0, 0xF0, 0xF0))
            .draw()
            .map_err(fail)?;
        if let Some((from, to)) = grey_from {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(from, 0.5), (to, n as f64 + 0.5)],
                    GREY.mix(0.5).filled(),
                )))
                .map_err(fail)?;
        }
        chart
            .draw_series(bars.iter().map(|&(a, b, i, h, alpha)| {
                let y = i as f64 - 0.42;
                Rectangle::new([(a, y), (b, y + 0.84 * h)], colour(0).mix(alpha).filled())
            }))
            .map_err(fail)?;
        note(&root, caption)?;
        root.present().map_err(fail)?;
    }
    Ok(svg)
}

/// Fig. 3: each player's broadcast instants in run 0.
pub fn broadcasts_svg(r: &SimReport, run: &RunOutput) -> Figure {
    let n = run.events.len().max(1);
    let t_end = run.times.last().copied().unwrap_or(1.0).max(1e-9);
    let dense = run.events.iter().any(|e| e.len() > MAX_TICKS_PER_PLAYER);
    let mut bars = Vec::new();
    let mut caption;
    if dense {
        let bins = (MAX_CELLS / n).clamp(20, 100);
        let width = t_end / bins as f64;
        let checks = (width / r.grid.check_period).max(1.0);
        // shares of the checks in fifths, rounded up (so that a law broadcasting every few
        // checks is one even shade, not stripes), equal neighbours merged into one rectangle
        let shade = |c: usize| {
            if c == 0 {
                0.0
            } else {
                ((c as f64 / checks).min(1.0) * 5.0 - 1e-9).ceil().max(1.0) / 5.0
            }
        };
        for (k, ev) in run.events.iter().enumerate() {
            let mut counts = vec![0usize; bins];
            for &t in ev {
                counts[((t / width) as usize).min(bins - 1)] += 1;
            }
            let mut b = 0;
            while b < bins {
                let s = shade(counts[b]);
                let mut e = b + 1;
                while e < bins && shade(counts[e]) == s {
                    e += 1;
                }
                if s > 0.0 {
                    bars.push((b as f64 * width, e as f64 * width, k + 1, 1.0, s));
                }
                b = e;
            }
        }
        caption = format!(
            "shade: share of the checks with a broadcast, per bin of {} time units, in fifths (darkest: every check)",
            tick_label(width)
        );
    } else {
        let w = t_end * 0.0015;
        for (k, ev) in run.events.iter().enumerate() {
            bars.extend(
                ev.iter()
                    .map(|&t| (t - w / 2.0, t + w / 2.0, k + 1, 1.0, 1.0)),
            );
        }
        caption = "one tick per broadcast after t = 0 (all broadcast at t = 0)".into();
    }
    let recorded_to = if run.events_complete {
        t_end
    } else {
        finite_range(run.events.iter().flatten().copied())
            .1
            .max(0.0)
    };
    let grey = (recorded_to < t_end).then_some((recorded_to, t_end));
    if grey.is_some() {
        caption = format!("{caption}; grey: not recorded");
    }
    player_rows(
        &format!("Broadcast instants ({}, run 0)", r.law.name()),
        super::series::TIME,
        0.0..t_end,
        LINEAR,
        n,
        &bars,
        grey,
        &caption,
    )
}

/// The intervals between player i's consecutive broadcasts in run 0 (the first from t = 0).
fn intervals(run: &RunOutput) -> Vec<Vec<f64>> {
    run.events
        .iter()
        .map(|ev| {
            let mut last = 0.0;
            ev.iter()
                .map(|&t| {
                    let d = t - last;
                    last = t;
                    d
                })
                .filter(|d| *d > 0.0)
                .collect()
        })
        .collect()
}

/// The distribution of each player's inter-event intervals in run 0: a histogram per row,
/// bar heights relative to the row's fullest bin (log x axis when the intervals span more
/// than a decade).
pub fn intervals_svg(r: &SimReport, run: &RunOutput) -> Figure {
    let title = format!("Inter-event intervals ({}, run 0)", r.law.name());
    let iv = intervals(run);
    let n = iv.len().max(1);
    let (lo, hi) = finite_range(iv.iter().flatten().copied());
    let mut caption = format!(
        "bars: counts / the row's fullest bin; check period h = {}",
        tick_label(r.grid.check_period)
    );
    if !run.events_complete {
        caption.push_str(" (recorded only)");
    }
    if !hi.is_finite() {
        return player_rows(
            &title,
            "interval between broadcasts (time units)",
            0.0..1.0,
            LINEAR,
            n,
            &[],
            None,
            "no broadcast after t = 0 in run 0",
        );
    }
    let log = hi / lo > 10.0;
    let edges: Vec<f64> = if log {
        let (a, b) = (lo / 1.1, hi * 1.1);
        (0..=INTERVAL_BINS)
            .map(|k| a * (b / a).powf(k as f64 / INTERVAL_BINS as f64))
            .collect()
    } else {
        let pad = ((hi - lo) * 0.1).max(0.05 * hi);
        let (a, b) = ((lo - pad).max(0.0), hi + pad);
        (0..=INTERVAL_BINS)
            .map(|k| a + (b - a) * k as f64 / INTERVAL_BINS as f64)
            .collect()
    };
    let mut bars = Vec::new();
    for (k, d) in iv.iter().enumerate() {
        let mut counts = vec![0usize; INTERVAL_BINS];
        for &v in d {
            let b = edges.partition_point(|e| *e <= v).clamp(1, INTERVAL_BINS) - 1;
            counts[b] += 1;
        }
        let most = counts.iter().copied().max().unwrap_or(0).max(1) as f64;
        for (b, &c) in counts.iter().enumerate() {
            if c > 0 {
                let gap = (edges[b + 1] - edges[b]) * 0.08;
                bars.push((edges[b], edges[b + 1] - gap, k + 1, c as f64 / most, 1.0));
            }
        }
    }
    let (a, b) = (edges[0], edges[INTERVAL_BINS]);
    let x_desc = "interval between broadcasts (time units)";
    if log {
        // whole decades, so that plotters labels the axis from its lower end
        let axis = LogAxis::fit([a, b].into_iter());
        let label = move |v: &f64| axis.label(*v);
        let ticks = (axis.key_points(), &label as &dyn Fn(&f64) -> String);
        let x = (axis.lo..axis.hi).log_scale();
        player_rows(&title, x_desc, x, ticks, n, &bars, None, &caption)
    } else {
        player_rows(&title, x_desc, a..b, LINEAR, n, &bars, None, &caption)
    }
}
