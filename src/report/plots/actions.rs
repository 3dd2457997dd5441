//! The paper's Fig. 2 for run 0: above, the actions x_j(t) with x*_j dashed and labelled in
//! the player's colour, and the band of the players' estimates y_ij of x_j (min to max over
//! i) instead of N² lines; below, the estimate errors max_i |y_ij(t) − x_j(t)| (log scale).
//! A diverging run does not flatten the figure: values are clipped to the range of x(0),
//! y(0), x* widened by half its span, and the caption says so.

use super::style::{
    colour, draw_curve, fail, finite_range, font, legend_height, note, note_height, tick_label,
    titled_with_legend, LogAxis, Mark, GREY, LABEL, TICK, TITLE, WIDTH,
};
use super::Figure;
use crate::audit::SimReport;
use crate::sim::RunOutput;
use plotters::prelude::*;

/// `k` in subscript digits.
fn subscript(k: usize) -> String {
    k.to_string()
        .chars()
        .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
        .collect()
}

/// The vertical range of the actions panel and whether it clips: the data's range, unless the
/// data leave the range of x*, x(0) and y(0) widened by half its span (a diverging run).
fn action_range(r: &SimReport, x: &[Vec<f64>], y: &[Vec<f64>]) -> ((f64, f64), bool) {
    let start = r
        .x_star
        .iter()
        .chain(x.first().into_iter().flatten())
        .chain(y.first().into_iter().flatten())
        .copied();
    let (lo0, hi0) = finite_range(start);
    let span = (hi0 - lo0).max(1e-9 * hi0.abs().max(1.0));
    let cap = (lo0 - 0.5 * span, hi0 + 0.5 * span);
    let all = || x.iter().flatten().chain(y.iter().flatten()).copied();
    let (lo, hi) = finite_range(all().chain(r.x_star.iter().copied()));
    if lo >= cap.0 && hi <= cap.1 && all().all(f64::is_finite) {
        let pad = 0.04 * (hi - lo).max(1e-9);
        ((lo - pad, hi + pad), false)
    } else {
        (cap, true)
    }
}

/// Fig. 2 of run 0 (needs its trajectory).
pub fn actions_svg(r: &SimReport, run: &RunOutput) -> Figure {
    let Some(traj) = run.trajectory.as_ref() else {
        return Err("run 0 kept no trajectory".into());
    };
    let (xs, ys, times) = (&traj.x, &traj.y, &traj.times);
    let n = r.x_star.len();
    let t_end = times.last().copied().unwrap_or(1.0).max(1e-9);
    let ((lo, hi), clipped) = action_range(r, xs, ys);
    let clip = |v: f64| if v.is_nan() { v } else { v.clamp(lo, hi) };
    let errors: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|j| {
            times
                .iter()
                .zip(xs.iter().zip(ys))
                .map(|(t, (x, y))| {
                    let e = (0..n)
                        .map(|i| (y[i * n + j] - x[j]).abs())
                        .fold(0.0, f64::max);
                    (*t, e)
                })
                .collect()
        })
        .collect();
    let err_axis = LogAxis::fit(errors.iter().flatten().map(|p| p.1));
    let entries = [
        ("actions x_j, colour = player j".to_string(), Mark::Curve(0)),
        (
            "x*_j dashed, labelled on the right".to_string(),
            Mark::Dashed,
        ),
        (
            "estimates y_ij of x_j: min–max band".to_string(),
            Mark::Fill(GREY.mix(0.6)),
        ),
    ];
    let top = legend_height(entries.len()) + 4 + TITLE + 8;
    let upper_h = 310 + top;
    let lower_h = 240;
    let caption = if clipped {
        Some(format!(
            "values outside [{}, {}] clipped (run 0 leaves the range of x(0), y(0), x*)",
            tick_label(lo),
            tick_label(hi)
        ))
    } else if n > 7 {
        Some("colours and dashes cycle over the players".to_string())
    } else {
        None
    };
    let bottom = note_height(caption.as_deref());
    let y_area = LABEL + TICK * 3 + 12;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, upper_h + lower_h + bottom))
            .into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let (upper, rest) = root.split_vertically(upper_h);
        let (lower, _) = rest.split_vertically(lower_h);
        let title = format!("Actions and estimates ({}, run 0)", r.law.name());
        let upper = titled_with_legend(&upper, &title, &entries, y_area + 8)?;
        let mut chart = ChartBuilder::on(&upper)
            .margin(8)
            .margin_right(44)
            .x_label_area_size(TICK + 10)
            .y_label_area_size(y_area)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .y_desc("action x_j")
            .x_labels(6)
            .y_labels(7)
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(font(TICK))
            .axis_desc_style(font(LABEL))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(0xE8, 0xE8, 0xE8))
            .draw()
            .map_err(fail)?;
        // the band of the estimates of x_j: min to max over the players i
        for j in 0..n {
            let band = |pick: fn(f64, f64) -> f64, start: f64| {
                move |(t, y): (&f64, &Vec<f64>)| {
                    (*t, clip((0..n).map(|i| y[i * n + j]).fold(start, pick)))
                }
            };
            let mut pts: Vec<(f64, f64)> = times
                .iter()
                .zip(ys)
                .map(band(f64::min, f64::INFINITY))
                .collect();
            pts.extend(
                times
                    .iter()
                    .zip(ys)
                    .rev()
                    .map(band(f64::max, f64::NEG_INFINITY)),
            );
            // pale enough that the bands of many players do not stack into a blot
            let fill = colour(j).mix((0.6 / n as f64).min(0.14)).filled();
            chart
                .draw_series(std::iter::once(Polygon::new(pts, fill)))
                .map_err(fail)?;
        }
        for j in 0..n {
            let line = [(0.0, r.x_star[j]), (t_end, r.x_star[j])];
            chart
                .draw_series(DashedLineSeries::new(line, 5, 4, BLACK.stroke_width(1)))
                .map_err(fail)?;
        }
        for j in 0..n {
            let pts: Vec<(f64, f64)> = times
                .iter()
                .zip(xs)
                .map(|(t, x)| (*t, clip(x[j])))
                .collect();
            draw_curve(&mut chart, &pts, j)?;
        }
        // x*_j at the right of the plot in player j's colour, spread at least a line apart
        let mut labels: Vec<(i32, usize)> = (0..n)
            .filter(|j| (lo..=hi).contains(&r.x_star[*j]))
            .map(|j| (chart.backend_coord(&(t_end, r.x_star[j])).1, j))
            .collect();
        labels.sort();
        let mut last = i32::MIN;
        let x_px = chart.backend_coord(&(t_end, lo)).0 + 4;
        if n <= 12 {
            for (y, j) in labels {
                let y = y.max(last + TICK as i32 - 2);
                last = y;
                root.draw_text(
                    &format!("x*{}", subscript(j + 1)),
                    &font(TICK).color(&colour(j)),
                    (x_px, y - TICK as i32 / 2),
                )
                .map_err(fail)?;
            }
        }
        let mut chart = ChartBuilder::on(&lower)
            .margin(8)
            .margin_right(44)
            .x_label_area_size(LABEL + TICK + 14)
            .y_label_area_size(y_area)
            .build_cartesian_2d(0.0..t_end, (err_axis.lo..err_axis.hi).log_scale())
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc(super::series::TIME)
            .y_desc("max_i |y_ij − x_j|")
            .x_labels(6)
            .y_labels(err_axis.key_points())
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| err_axis.label(*v))
            .label_style(font(TICK))
            .axis_desc_style(font(LABEL))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(0xE8, 0xE8, 0xE8))
            .draw()
            .map_err(fail)?;
        for (j, e) in errors.iter().enumerate() {
            let pts: Vec<(f64, f64)> = e
                .iter()
                .map(|&(t, v)| (t, if v > 0.0 { err_axis.clamp(v) } else { f64::NAN }))
                .collect();
            draw_curve(&mut chart, &pts, j)?;
        }
        if let Some(c) = &caption {
            note(&root, c)?;
        }
        root.present().map_err(fail)?;
    }
    Ok(svg)
}
