//! The time series of every law on one figure: the average communication rate Γ(t) (the
//! paper's Fig. 4, eq. (Gamma): broadcasts per player per check up to t), the error
//! ‖x(t) − x*‖ in semi-log scale (its Fig. 5), and V(t) of (Lyapunov) against Theorem 1's
//! envelope V(0)e^{−k_v t} (eq. (exp_conv)).

use super::style::{
    draw_curve, fail, finite_range, font, legend_height, linear_range, note, note_height,
    significant, tick_label, titled_with_legend, LogAxis, Mark, HEIGHT, LABEL, TICK, WIDTH,
};
use super::Figure;
use crate::audit::SimReport;
use crate::sim::RunOutput;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;

/// The x-axis label of every time series (the paper gives no unit).
pub const TIME: &str = "t (time units)";

/// One curve: its legend label and points (a non-finite y is a gap).
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// The y axis of a time-series figure.
pub enum YAxis {
    Linear(f64, f64),
    Log(LogAxis),
}

/// A title, with the law's name when there is one law (then there is no legend).
fn titled(title: &str, laws: &[&SimReport]) -> String {
    match laws {
        [one] => format!("{title} ({})", one.law.name()),
        _ => title.to_string(),
    }
}

fn horizon(reports: &[&SimReport]) -> f64 {
    reports
        .iter()
        .filter_map(|r| r.series.times.last().copied())
        .fold(1e-9, f64::max)
}

/// Curves against t on one axis, a legend above the plot when there are several, and an
/// optional caption below.
pub fn time_figure(
    title: &str,
    y_desc: &str,
    t_end: f64,
    y: YAxis,
    curves: &[Curve],
    caption: Option<&str>,
) -> Figure {
    match y {
        YAxis::Linear(lo, hi) => draw(
            title,
            y_desc,
            t_end,
            lo..hi,
            8,
            &|v: &f64| tick_label(*v),
            curves,
            caption,
        ),
        YAxis::Log(a) => {
            let clamp: Vec<Curve> = curves
                .iter()
                .map(|c| Curve {
                    label: c.label.clone(),
                    points: c
                        .points
                        .iter()
                        .map(|&(t, v)| (t, if v > 0.0 { a.clamp(v) } else { f64::NAN }))
                        .collect(),
                })
                .collect();
            let label = move |v: &f64| a.label(*v);
            draw(
                title,
                y_desc,
                t_end,
                (a.lo..a.hi).log_scale(),
                a.key_points(),
                &label,
                &clamp,
                caption,
            )
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn draw<YR>(
    title: &str,
    y_desc: &str,
    t_end: f64,
    y: YR,
    y_labels: usize,
    y_format: &dyn Fn(&f64) -> String,
    curves: &[Curve],
    caption: Option<&str>,
) -> Figure
where
    YR: AsRangedCoord<Value = f64>,
    YR::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let entries: Vec<(String, Mark)> = if curves.len() > 1 {
        curves
            .iter()
            .enumerate()
            .map(|(k, c)| (c.label.clone(), Mark::Curve(k)))
            .collect()
    } else {
        Vec::new()
    };
    let top = if entries.is_empty() {
        0
    } else {
        legend_height(entries.len()) + 4
    };
    let bottom = note_height(caption);
    let height = HEIGHT + top + bottom;
    let y_area = LABEL + TICK * 3 + 12;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let area = titled_with_legend(&root, title, &entries, y_area + 8)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(8)
            .margin_bottom(8 + bottom)
            .x_label_area_size(LABEL + TICK + 14)
            .y_label_area_size(y_area)
            .build_cartesian_2d(0.0..t_end, y)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc(TIME)
            .y_desc(y_desc)
            .x_labels(6)
            .y_labels(y_labels)
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(y_format)
            .label_style(font(TICK))
            .axis_desc_style(font(LABEL))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(0xE8, 0xE8, 0xE8))
            .draw()
            .map_err(fail)?;
        for (k, c) in curves.iter().enumerate() {
            draw_curve(&mut chart, &c.points, k)?;
        }
        if let Some(c) = caption {
            note(&root, c)?;
        }
        root.present().map_err(fail)?;
    }
    Ok(svg)
}

/// Γ(t), the mean over runs, one curve per law (Fig. 4); the y axis fits the data.
pub fn rate_svg(reports: &[&SimReport]) -> Figure {
    let curves: Vec<Curve> = reports
        .iter()
        .map(|r| Curve {
            label: r.law.name().to_string(),
            points: r
                .series
                .times
                .iter()
                .zip(&r.series.gamma)
                .skip(1)
                .map(|(t, g)| (*t, *g))
                .collect(),
        })
        .collect();
    let (lo, hi) = linear_range(curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)));
    let lo = if lo < 0.25 * hi { 0.0 } else { lo.max(0.0) };
    time_figure(
        &titled("Average communication rate Γ(t)", reports),
        "Γ(t), broadcasts per check",
        horizon(reports),
        YAxis::Linear(lo, hi),
        &curves,
        None,
    )
}

/// ‖x(t) − x*‖, the mean over runs, one curve per law, log scale (Fig. 5).
pub fn error_svg(reports: &[&SimReport]) -> Figure {
    let curves: Vec<Curve> = reports
        .iter()
        .map(|r| Curve {
            label: r.law.name().to_string(),
            points: r
                .series
                .times
                .iter()
                .zip(&r.series.error_mean)
                .map(|(t, e)| (*t, *e))
                .collect(),
        })
        .collect();
    let axis = LogAxis::fit(curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)));
    time_figure(
        &titled("Distance to the NE, mean over runs", reports),
        "‖x(t) − x*‖",
        horizon(reports),
        YAxis::Log(axis),
        &curves,
        None,
    )
}

/// V(t) of (Lyapunov) in run 0 against V(0)e^{−k_v t}: k_v of Theorem 1 for checks every h
/// (the envelope checked) and the corrected Theorem 1's k_v (continuous monitoring, for
/// comparison), log scale. Envelopes below 10⁻⁶ of V's smallest value are cut.
pub fn lyapunov_svg(r: &SimReport, run: &RunOutput) -> Figure {
    let title = format!("V(t) and Theorem 1's envelope ({}, run 0)", r.law.name());
    let times = &run.times;
    let t_end = times.last().copied().unwrap_or(1.0).max(1e-9);
    let Some(v) = run.lyapunov.as_ref().filter(|v| !v.is_empty()) else {
        return time_figure(
            &title,
            "V(t)",
            t_end,
            YAxis::Log(LogAxis { lo: 1.0, hi: 10.0 }),
            &[],
            Some("V(t) is not available for this game (no Lyapunov matrix P)"),
        );
    };
    let v0 = v[0];
    let mut curves = vec![Curve {
        label: "V(t), run 0".into(),
        points: times.iter().zip(v).map(|(t, v)| (*t, *v)).collect(),
    }];
    let (vlo, vhi) = finite_range(v.iter().copied().filter(|x| *x > 0.0));
    let envelope = |k: f64| -> Vec<(f64, f64)> {
        (0..=200)
            .map(|i| {
                let t = t_end * i as f64 / 200.0;
                let e = v0 * (-k * t).exp();
                (t, if e >= vlo * 1e-6 { e } else { f64::NAN })
            })
            .collect()
    };
    if let Some(k) = r.envelope.k_v {
        curves.push(Curve {
            label: format!("V(0)e^(−k_v t), sampled, k_v = {}", significant(k, 3)),
            points: envelope(k),
        });
    }
    if let Some(k) = r.envelope.corrected_k_v {
        curves.push(Curve {
            label: format!("corrected (continuous), k_v = {}", significant(k, 3)),
            points: envelope(k),
        });
    }
    let axis = LogAxis::fit(
        curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.1))
            .filter(|x| *x <= vhi.max(v0) * 10.0),
    );
    let caption = match (r.envelope.k_v, &r.envelope.reason) {
        (Some(_), _) => match run.envelope.as_ref().and_then(|e| e.first_violation) {
            Some(t) => format!("run 0 leaves the sampled envelope at t = {}", tick_label(t)),
            None => "run 0 stays within the sampled envelope".to_string(),
        },
        (None, Some(why)) => format!("no envelope: {why}"),
        (None, None) => "no envelope checked".to_string(),
    };
    time_figure(
        &title,
        "V(t)",
        t_end,
        YAxis::Log(axis),
        &curves,
        Some(&caption),
    )
}
