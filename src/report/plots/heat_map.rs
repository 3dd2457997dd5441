//! Heat maps over two grid axes (`sweep --out`, issue #13): one cell per grid point (the
//! axes linear or log-spaced, labelled with the grid's values), viridis with a colour bar or
//! named categories, cells that were not computed grey and struck through; and the line plot
//! of a one-axis sweep.

use super::style::{
    clip_text, colour, fail, finite_range, font, legend_height, linear_range, note, significant,
    tick_label, titled_with_legend, LogAxis, Mark, GREY, LABEL, NOTE, TICK, TITLE, WIDTH,
};
use super::Figure;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// An axis of a grid: its values (numbers, or 0, 1, … when the values are not numbers), their
/// labels, and whether it is spaced logarithmically.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatAxis {
    pub label: String,
    pub values: Vec<f64>,
    pub labels: Vec<String>,
    pub log: bool,
}

impl HeatAxis {
    /// The axis of a sweep's key and its values (TOML text): numeric when every value is a
    /// number, strictly increasing or decreasing; log when they are positive and evenly
    /// spaced in ratio, not in difference.
    pub fn from_texts(key: &str, texts: &[String]) -> Self {
        let nums: Option<Vec<f64>> = texts.iter().map(|t| t.trim().parse().ok()).collect();
        let monotone =
            |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]) || v.windows(2).all(|w| w[1] < w[0]);
        match nums.filter(|v| monotone(v) && v.iter().all(|x: &f64| x.is_finite())) {
            Some(v) => {
                let even = |d: Vec<f64>| {
                    let (lo, hi) = finite_range(d.iter().copied());
                    hi - lo <= 1e-6 * hi.abs().max(lo.abs())
                };
                let log = v.len() > 2
                    && v.iter().all(|x| *x > 0.0)
                    && even(v.windows(2).map(|w| (w[1] / w[0]).ln()).collect())
                    && !even(v.windows(2).map(|w| w[1] - w[0]).collect());
                HeatAxis {
                    label: key.to_string(),
                    labels: v.iter().map(|x| significant(*x, 3)).collect(),
                    values: v,
                    log,
                }
            }
            None => HeatAxis {
                label: key.to_string(),
                values: (0..texts.len()).map(|k| k as f64).collect(),
                labels: texts.iter().map(|t| clip_text(t, 10)).collect(),
                log: false,
            },
        }
    }

    /// The axis title.
    fn name(&self) -> String {
        if self.log {
            format!("{} (log spacing)", self.label)
        } else {
            self.label.clone()
        }
    }

    /// The label of index `v` (a grid value at an integer, nothing between), at most `most`
    /// labels along the axis.
    fn label_at(&self, v: f64, most: usize) -> String {
        let r = v.round();
        let step = self.labels.len().div_ceil(most.max(1)).max(1);
        if (v - r).abs() > 1e-6 || r < 0.0 || !(r as usize).is_multiple_of(step) {
            return String::new();
        }
        self.labels.get(r as usize).cloned().unwrap_or_default()
    }
}

/// How a heat map colours its cells.
#[derive(Debug, Clone, PartialEq)]
pub enum ColourScale {
    /// Viridis over the values' range, log when `log` (positive values only).
    Sequential { label: String, log: bool },
    /// Cell value k is category k: its name and colour (a palette index).
    Categories(Vec<(String, usize)>),
}

/// The colour of a value of a sequential scale over (lo, hi) (logs when `log`).
fn viridis(v: f64, lo: f64, hi: f64, log: bool) -> RGBColor {
    let g = |x: f64| {
        if log {
            x.max(f64::MIN_POSITIVE).ln()
        } else {
            x
        }
    };
    let (a, b) = (g(lo), g(hi));
    let u = if b > a {
        ((g(v) - a) / (b - a)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    ViridisRGB::get_color(u)
}

/// A heat map of `cells[row][column]` (rows along `y`, columns along `x`); `None` cells are
/// grey, struck through.
pub fn heat_map_svg(
    title: &str,
    x: &HeatAxis,
    y: &HeatAxis,
    cells: &[Vec<Option<f64>>],
    scale: &ColourScale,
) -> Figure {
    let (nx, ny) = (x.values.len().max(1), y.values.len().max(1));
    let values = || cells.iter().flatten().flatten().copied();
    // the colour range: the values' (whole decades on a log scale), as the colour bar shows
    let (lo, hi) = match scale {
        ColourScale::Sequential { log: true, .. } => {
            let (a, b) = finite_range(values().filter(|v| *v > 0.0));
            if a.is_finite() {
                let axis = LogAxis::fit([a, b].into_iter());
                (axis.lo, axis.hi)
            } else {
                (a, b)
            }
        }
        _ => finite_range(values()),
    };
    let categories = match scale {
        ColourScale::Categories(c) => Some(c),
        ColourScale::Sequential { .. } => None,
    };
    let entries: Vec<(String, Mark)> = categories
        .into_iter()
        .flatten()
        .map(|(name, k)| (name.clone(), Mark::Fill(colour(*k).to_rgba())))
        .collect();
    let top = if entries.is_empty() {
        0
    } else {
        legend_height(entries.len()) + 4
    };
    let missing = cells.iter().flatten().filter(|c| c.is_none()).count();
    let bar = if categories.is_none() && lo.is_finite() {
        112
    } else {
        0
    };
    let height = 400 + top + NOTE + 10;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let y_area = LABEL + TICK * 4 + 6;
        let area = titled_with_legend(&root, title, &entries, y_area + 8)?;
        let (main, side) = area.split_horizontally(WIDTH - bar);
        // as many x labels as fit side by side (about 9 px a character)
        let widest = x
            .labels
            .iter()
            .map(|l| l.chars().count())
            .max()
            .unwrap_or(1) as u32;
        let plot_w = (WIDTH - bar).saturating_sub(y_area + 16);
        let x_most = (plot_w / (widest * 9 + 14)).max(2) as usize;
        let mut chart = ChartBuilder::on(&main)
            .margin(8)
            .margin_bottom(NOTE + 12)
            .x_label_area_size(LABEL + TICK + 14)
            .y_label_area_size(y_area)
            .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))
            .map_err(fail)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x.name())
            .y_desc(y.name())
            .x_labels(nx + 1)
            .y_labels(ny + 1)
            .x_label_formatter(&|v| x.label_at(*v, x_most))
            .y_label_formatter(&|v| y.label_at(*v, 12))
            .label_style(font(TICK))
            .axis_desc_style(font(LABEL))
            .draw()
            .map_err(fail)?;
        let fill = |v: f64| match categories {
            Some(_) => colour(category_colour(scale, v)),
            None => viridis(
                v,
                lo,
                hi,
                matches!(scale, ColourScale::Sequential { log: true, .. }),
            ),
        };
        for (r, row) in cells.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                let (x0, y0, x1, y1) = (
                    c as f64 - 0.5,
                    r as f64 - 0.5,
                    c as f64 + 0.5,
                    r as f64 + 0.5,
                );
                match v {
                    Some(v) if v.is_finite() => {
                        chart
                            .draw_series(std::iter::once(Rectangle::new(
                                [(x0, y0), (x1, y1)],
                                fill(*v).filled(),
                            )))
                            .map_err(fail)?;
                    }
                    _ => {
                        chart
                            .draw_series(std::iter::once(Rectangle::new(
                                [(x0, y0), (x1, y1)],
                                GREY.filled(),
                            )))
                            .map_err(fail)?;
                        chart
                            .draw_series(LineSeries::new(
                                [(x0, y0), (x1, y1)],
                                WHITE.stroke_width(1),
                            ))
                            .map_err(fail)?;
                    }
                }
            }
        }
        if bar > 0 {
            if let ColourScale::Sequential { log, .. } = scale {
                colour_bar(&side, lo, hi, *log)?;
            }
        }
        let mut caption = String::new();
        if missing > 0 {
            caption = format!("grey, struck through: {missing} cells without a value");
        }
        if !caption.is_empty() {
            note(&root, &caption)?;
        }
        root.present().map_err(fail)?;
    }
    Ok(svg)
}

/// The palette index of category value `v`.
fn category_colour(scale: &ColourScale, v: f64) -> usize {
    match scale {
        ColourScale::Categories(c) => c
            .get(v.round().max(0.0) as usize)
            .map(|(_, k)| *k)
            .unwrap_or(6),
        ColourScale::Sequential { .. } => 0,
    }
}

/// The colour bar of a sequential scale: 64 steps over (lo, hi), its axis labelled (the
/// quantity is the figure's title).
fn colour_bar(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    lo: f64,
    hi: f64,
    log: bool,
) -> Result<(), String> {
    let top = 8;
    let steps = 64;
    let builder = |a| bar_builder(a, top);
    if log && lo > 0.0 {
        // (lo, hi) are whole decades already (see heat_map_svg)
        let axis = LogAxis { lo, hi };
        let (a, b) = (axis.lo.ln(), axis.hi.ln());
        let mut chart = builder(area)
            .build_cartesian_2d(0.0..1.0, (axis.lo..axis.hi).log_scale())
            .map_err(fail)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(axis.key_points())
            .y_label_formatter(&|v| axis.label(*v))
            .label_style(font(TICK))
            .draw()
            .map_err(fail)?;
        chart
            .draw_series((0..steps).map(|k| {
                let v0 = (a + (b - a) * k as f64 / steps as f64).exp();
                let v1 = (a + (b - a) * (k + 1) as f64 / steps as f64).exp();
                Rectangle::new([(0.0, v0), (1.0, v1)], viridis(v0, lo, hi, true).filled())
            }))
            .map_err(fail)?;
    } else {
        let (a, b) = if hi > lo {
            (lo, hi)
        } else {
            linear_range([lo].into_iter())
        };
        let mut chart = builder(area)
            .build_cartesian_2d(0.0..1.0, a..b)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(6)
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(font(TICK))
            .draw()
            .map_err(fail)?;
        chart
            .draw_series((0..steps).map(|k| {
                let v0 = a + (b - a) * k as f64 / steps as f64;
                let v1 = a + (b - a) * (k + 1) as f64 / steps as f64;
                Rectangle::new([(0.0, v0), (1.0, v1)], viridis(v0, a, b, false).filled())
            }))
            .map_err(fail)?;
    }
    Ok(())
}

/// The chart builder of a colour bar: its axis on the right.
fn bar_builder<'a, 'c>(
    area: &'a DrawingArea<SVGBackend<'c>, plotters::coord::Shift>,
    top: u32,
) -> ChartBuilder<'a, 'static, SVGBackend<'c>> {
    let mut b = ChartBuilder::on(area);
    b.margin(8)
        .margin_top(top)
        .margin_bottom(NOTE + 12 + LABEL + TICK + 14)
        .margin_left(4)
        .y_label_area_size(0)
        .right_y_label_area_size(TICK * 4 + 4);
    b
}

/// The line plot of a one-axis sweep: the column against the axis' values (log when the grid
/// is log-spaced), markers at the points, gaps where a point has no value.
pub fn sweep_line_svg(
    title: &str,
    x: &HeatAxis,
    values: &[Option<f64>],
    y_label: &str,
    log: bool,
) -> Figure {
    let points: Vec<(f64, f64)> = x
        .values
        .iter()
        .zip(values)
        .map(|(x, v)| {
            (
                *x,
                v.filter(|v| v.is_finite() && (!log || *v > 0.0))
                    .unwrap_or(f64::NAN),
            )
        })
        .collect();
    let missing = points.iter().filter(|p| p.1.is_nan()).count();
    let caption = (missing > 0).then(|| format!("{missing} points without a value (gaps)"));
    let ys = || points.iter().map(|p| p.1);
    let numeric = x
        .values
        .iter()
        .zip(&x.labels)
        .all(|(v, l)| tick_label(*v) == *l);
    let (xa, xb) = finite_range(x.values.iter().copied());
    let x_log = x.log && xa > 0.0;
    let lin_x = |a: f64, b: f64| {
        if b > a {
            (a - 0.04 * (b - a), b + 0.04 * (b - a))
        } else {
            (a - 1.0, a + 1.0)
        }
    };
    let x_fmt = |v: &f64| {
        if numeric {
            tick_label(*v)
        } else {
            x.label_at(*v, 6)
        }
    };
    let xlog_axis = LogAxis::fit([xa, xb].into_iter());
    let xlog_fmt = move |v: &f64| xlog_axis.label(*v);
    let xlin = lin_x(xa, xb);
    let x_ticks: (usize, &dyn Fn(&f64) -> String) = if x_log {
        (xlog_axis.key_points(), &xlog_fmt)
    } else {
        (if numeric { 6 } else { x.values.len() + 1 }, &x_fmt)
    };
    let name = x.name();
    let c = caption.as_deref();
    match (x_log, log) {
        (false, false) => {
            let (a, b) = linear_range(ys());
            line(
                title,
                &name,
                y_label,
                xlin.0..xlin.1,
                x_ticks,
                a..b,
                (8, &|v: &f64| tick_label(*v)),
                &points,
                c,
            )
        }
        (false, true) => {
            let ya = LogAxis::fit(ys());
            let f = move |v: &f64| ya.label(*v);
            let p = clamp_y(&points, ya);
            line(
                title,
                &name,
                y_label,
                xlin.0..xlin.1,
                x_ticks,
                (ya.lo..ya.hi).log_scale(),
                (ya.key_points(), &f),
                &p,
                c,
            )
        }
        (true, false) => {
            let (a, b) = linear_range(ys());
            let xr = (xlog_axis.lo..xlog_axis.hi).log_scale();
            line(
                title,
                &name,
                y_label,
                xr,
                x_ticks,
                a..b,
                (8, &|v: &f64| tick_label(*v)),
                &points,
                c,
            )
        }
        (true, true) => {
            let ya = LogAxis::fit(ys());
            let f = move |v: &f64| ya.label(*v);
            let p = clamp_y(&points, ya);
            let xr = (xlog_axis.lo..xlog_axis.hi).log_scale();
            line(
                title,
                &name,
                y_label,
                xr,
                x_ticks,
                (ya.lo..ya.hi).log_scale(),
                (ya.key_points(), &f),
                &p,
                c,
            )
        }
    }
}

fn clamp_y(points: &[(f64, f64)], a: LogAxis) -> Vec<(f64, f64)> {
    points
        .iter()
        .map(|&(x, y)| (x, if y.is_nan() { y } else { a.clamp(y) }))
        .collect()
}

type Ticks<'a> = (usize, &'a dyn Fn(&f64) -> String);

#[allow(clippy::too_many_arguments)]
fn line<XR, YR>(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    x: XR,
    x_ticks: Ticks<'_>,
    y: YR,
    y_ticks: Ticks<'_>,
    points: &[(f64, f64)],
    caption: Option<&str>,
) -> Figure
where
    XR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    YR: AsRangedCoord<Value = f64>,
    YR::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let height = 360 + NOTE + 10;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, font(TITLE))
            .margin(8)
            .margin_right(16)
            .margin_bottom(NOTE + 12)
            .x_label_area_size(LABEL + TICK + 14)
            .y_label_area_size(LABEL + TICK * 3 + 12)
            .build_cartesian_2d(x, y)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_labels(x_ticks.0)
            .y_labels(y_ticks.0)
            .x_label_formatter(x_ticks.1)
            .y_label_formatter(y_ticks.1)
            .label_style(font(TICK))
            .axis_desc_style(font(LABEL))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(0xE8, 0xE8, 0xE8))
            .draw()
            .map_err(fail)?;
        for piece in points.split(|p| !p.1.is_finite()) {
            chart
                .draw_series(LineSeries::new(
                    piece.iter().copied(),
                    colour(0).stroke_width(2),
                ))
                .map_err(fail)?;
        }
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.1.is_finite())
                    .map(|p| Circle::new(*p, 4, colour(0).filled())),
            )
            .map_err(fail)?;
        if let Some(c) = caption {
            note(&root, c)?;
        }
        root.present().map_err(fail)?;
    }
    Ok(svg)
}
