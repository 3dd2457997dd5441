//! The figures of `sweep --out` (issue #13): over the first two grid axes, heat maps of the
//! verdict (Theorem 1 for checks every h, with the simulator's verdict), of the communication
//! rate Γ(T) and of the final error ‖x(T) − x*‖; a line plot per column for one axis. With
//! more axes, each cell shows the first point of the grid with those two values (the others
//! at their first values).

use super::heat_map::{heat_map_svg, sweep_line_svg, ColourScale, HeatAxis};
use super::Figure;
use crate::audit::bounds::BoundsVerdict;
use crate::audit::explore::sweep::SweepRow;
use crate::explore::grid::Axis;
use crate::sim::metrics::VerdictStatus;

/// The verdict of a point as a category: 0 holds, 1 fails but the simulation converged,
/// 2 fails (not converged or not simulated).
fn verdict_category(row: &SweepRow) -> Option<f64> {
    let a = &row.assessment;
    match a.verdict? {
        BoundsVerdict::Holds => Some(0.0),
        BoundsVerdict::Fails if a.simulation == Some(VerdictStatus::Converged) => Some(1.0),
        BoundsVerdict::Fails => Some(2.0),
    }
}

/// The value of axis `k` at a row.
fn value_of(row: &SweepRow, k: usize) -> Option<&str> {
    row.values.0.get(k).map(|(_, v)| v.as_str())
}

/// (file stem, SVG) of each figure of a sweep over `axes` with these rows.
pub fn sweep_figures(axes: &[Axis], rows: &[SweepRow]) -> Vec<(String, Figure)> {
    let Some(first) = axes.first() else {
        return Vec::new();
    };
    let x = HeatAxis::from_texts(&first.key, &first.values);
    // the row of each cell: the axes' values in order, the later axes at their first value
    let at_first = |row: &SweepRow, from: usize| {
        (from..axes.len()).all(|k| value_of(row, k) == axes[k].values.first().map(String::as_str))
    };
    type Column = (
        &'static str,
        &'static str,
        bool,
        fn(&SweepRow) -> Option<f64>,
    );
    let columns: [Column; 3] = [
        ("verdict", "verdict", false, verdict_category),
        (
            "communication_rate",
            "communication rate Γ(T)",
            false,
            |r| r.assessment.communication_rate,
        ),
        (
            "final_error",
            "final error ‖x(T) − x*‖ (worst run)",
            true,
            |r| r.assessment.final_error,
        ),
    ];
    let categories = ColourScale::Categories(vec![
        ("Theorem 1 holds".into(), 2),
        ("fails, simulation converged".into(), 4),
        ("fails".into(), 1),
    ]);
    let mut out = Vec::new();
    if axes.len() == 1 {
        for (stem, label, log, get) in columns {
            let values: Vec<Option<f64>> = first
                .values
                .iter()
                .map(|v| {
                    rows.iter()
                        .find(|r| value_of(r, 0) == Some(v.as_str()))
                        .and_then(get)
                })
                .collect();
            let title = format!("Sweep: {label}");
            let y_label = if stem == "verdict" {
                "0 holds, 1 fails (converged), 2 fails"
            } else {
                label
            };
            out.push((
                format!("sweep_{stem}"),
                sweep_line_svg(&title, &x, &values, y_label, log),
            ));
        }
        return out;
    }
    let second = &axes[1];
    let y = HeatAxis::from_texts(&second.key, &second.values);
    for (stem, label, log, get) in columns {
        let cells: Vec<Vec<Option<f64>>> = second
            .values
            .iter()
            .map(|vy| {
                first
                    .values
                    .iter()
                    .map(|vx| {
                        rows.iter()
                            .find(|r| {
                                value_of(r, 0) == Some(vx.as_str())
                                    && value_of(r, 1) == Some(vy.as_str())
                                    && at_first(r, 2)
                            })
                            .and_then(get)
                    })
                    .collect()
            })
            .collect();
        let scale = if stem == "verdict" {
            categories.clone()
        } else {
            ColourScale::Sequential {
                label: label.to_string(),
                log,
            }
        };
        out.push((
            format!("sweep_{stem}"),
            heat_map_svg(&format!("Sweep: {label}"), &x, &y, &cells, &scale),
        ));
    }
    out
}
