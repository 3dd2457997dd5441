//! The look shared by every figure, on top of plotters: canvas and font sizes for a
//! single-column figure (3.5 in wide), the Okabe–Ito palette without its yellow, one dash
//! pattern per series so that overlapping curves stay apart in grey print, tick labels, and
//! the ranges of log axes. Axes, ticks, legends and scales are plotters' own.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// The canvas width in SVG pixels; printed 3.5 in wide (single column), 1 px = 0.525 pt.
pub const WIDTH: u32 = 480;
/// The height of a one-panel figure.
pub const HEIGHT: u32 = 360;
/// The figures' font family (the shipped DejaVu Sans when rendered, see [`super::render()`]).
pub const FONT: &str = "sans-serif";
/// Tick labels and legends: 16 px, 8.4 pt at 3.5 in.
pub const TICK: u32 = 16;
/// Axis labels: 17 px, 8.9 pt.
pub const LABEL: u32 = 17;
/// Titles: 18 px, 9.5 pt.
pub const TITLE: u32 = 18;
/// Captions under a figure (clipping, binning): 15 px, 7.9 pt, the smallest text.
pub const NOTE: u32 = 15;

/// Okabe & Ito's colour-blind-safe palette without yellow (invisible on white):
/// blue, vermillion, bluish green, reddish purple, orange, sky blue, black.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0x00, 0x00, 0x00),
];
/// Grey: cells without a value, unrecorded stretches.
pub const GREY: RGBColor = RGBColor(0xBB, 0xBB, 0xBB);

/// The colour of series `k` (cycling).
pub fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// (dash, gap) in pixels of series `k`: solid for the first, then ever shorter dashes, so
/// that curves on top of each other stay distinguishable; `None` is solid.
pub fn dashes(k: usize) -> Option<(u32, u32)> {
    [
        None,
        Some((9, 4)),
        Some((3, 3)),
        Some((14, 4)),
        Some((6, 6)),
    ][k % 5]
}

/// The stroke of series `k`.
pub fn stroke(k: usize) -> ShapeStyle {
    colour(k).stroke_width(2)
}

/// A font of the figures, `px` pixels high in the SVG (plotters writes font-size = its size
/// / 1.24, hence the factor).
pub fn font(px: u32) -> TextStyle<'static> {
    (FONT, px as f64 * 1.24).into_font().into()
}

/// A plotters error (or any other) as the one-line message of a failed figure.
pub fn fail(e: impl std::fmt::Display) -> String {
    format!("drawing failed: {e}")
}

/// A tick label: integers plain, ordinary magnitudes with up to 4 significant digits, others
/// as `2e-5`.
pub fn tick_label(x: f64) -> String {
    significant(x, 4)
}

/// `x` with up to `digits` significant digits (see [`tick_label`]).
pub fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (digits - 1 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.*e}", (digits - 2).max(0) as usize);
        // 2.00e-5 → 2e-5, 2.50e-5 → 2.5e-5
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

/// The smallest and largest finite values (+∞, −∞ when there are none).
pub fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

/// A linear range around the values, padded by 5 % (a unit range around a constant).
pub fn linear_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = finite_range(values);
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        let pad = 0.1 * lo.abs().max(1.0);
        (lo - pad, hi + pad)
    }
}

/// A log axis over the positive values, widened to whole decades so that plotters labels its
/// lower end (it labels powers of ten and the steps between them only above the first power).
#[derive(Debug, Clone, Copy)]
pub struct LogAxis {
    pub lo: f64,
    pub hi: f64,
}

impl LogAxis {
    /// The decades around the positive finite values (1 to 10 when there are none).
    pub fn fit(values: impl Iterator<Item = f64>) -> Self {
        let (lo, hi) = finite_range(values.filter(|v| *v > 0.0));
        if !lo.is_finite() {
            return LogAxis { lo: 1.0, hi: 10.0 };
        }
        let a = lo.log10().floor();
        let mut b = hi.log10().ceil();
        if b <= a {
            b = a + 1.0;
        }
        // a hair beyond the decades, so that plotters' first key point is the lower end
        LogAxis {
            lo: 10f64.powf(a) * (1.0 - 1e-9),
            hi: 10f64.powf(b) * (1.0 + 1e-9),
        }
    }

    /// Whole decades spanned.
    pub fn decades(&self) -> usize {
        (self.hi / self.lo).log10().round().max(1.0) as usize
    }

    /// How many key points to ask plotters for: every 1..9 × 10^k up to three decades (then
    /// [`Self::label`] keeps 1, 2 and 5), the powers of ten above.
    pub fn key_points(&self) -> usize {
        let d = self.decades();
        if d <= 3 {
            10 * d + 1
        } else {
            d + 1
        }
    }

    /// The label of a key point: 1, 2, 3, 5 × 10^k within one decade, 1, 2, 5 × 10^k within
    /// three, else the powers of ten, at most seven of them (the other key points are
    /// unlabelled ticks); 10⁴ and up, and below 10⁻³, as `1e4`.
    pub fn label(&self, v: f64) -> String {
        if v <= 0.0 || !v.is_finite() {
            return String::new();
        }
        let exponent = (v.log10() + 1e-9).floor();
        let mantissa = (v / 10f64.powf(exponent)).round() as i64;
        let d = self.decades();
        let keep = match d {
            1 => matches!(mantissa, 1 | 2 | 3 | 5),
            2 | 3 => matches!(mantissa, 1 | 2 | 5),
            _ => mantissa == 1 && (exponent as i64).rem_euclid(d.div_ceil(7) as i64) == 0,
        };
        if !keep {
            String::new()
        } else if (1e-3..1e4).contains(&v) {
            tick_label(v)
        } else {
            format!("{mantissa}e{}", exponent as i64)
        }
    }

    /// The value clamped into the axis (a non-positive value becomes its lower end).
    pub fn clamp(&self, v: f64) -> f64 {
        if v.is_nan() || v <= self.lo {
            self.lo
        } else {
            v.min(self.hi)
        }
    }
}

/// What a legend entry shows.
#[derive(Debug, Clone, Copy)]
pub enum Mark {
    /// Series `k`'s line (colour and dashes).
    Curve(usize),
    /// A thin black dashed line (x*).
    Dashed,
    /// A filled box.
    Fill(RGBAColor),
}

/// The height of a legend of `entries` lines (plotters' series labels in [`TICK`] size).
pub fn legend_height(entries: usize) -> u32 {
    (entries as f64 * TICK as f64 * 1.24 * 1.25).ceil() as u32 + 14
}

/// The area for a chart below a title and, when `entries` is not empty, a legend strip of
/// plotters' series labels: the legend sits outside the data, never on them. `left` indents
/// the legend to the plot's left edge.
pub fn titled_with_legend<'b>(
    root: &DrawingArea<SVGBackend<'b>, Shift>,
    title: &str,
    entries: &[(String, Mark)],
    left: u32,
) -> Result<DrawingArea<SVGBackend<'b>, Shift>, String> {
    let area = root.titled(title, font(TITLE)).map_err(fail)?;
    if entries.is_empty() {
        return Ok(area);
    }
    let (strip, rest) = area.split_vertically(legend_height(entries.len()) + 4);
    let mut chart = ChartBuilder::on(&strip)
        .margin_left(left)
        .margin_top(2)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(fail)?;
    for (label, mark) in entries {
        let mark = *mark;
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(fail)?
            .label(label.as_str())
            .legend(move |(x, y)| {
                let line = vec![(x, y), (x + 26, y)];
                match mark {
                    Mark::Curve(k) => match dashes(k) {
                        None => PathElement::new(line, stroke(k)).into_dyn(),
                        Some((d, g)) => DashedPathElement::new(line, d, g, stroke(k)).into_dyn(),
                    },
                    Mark::Dashed => DashedPathElement::new(line, 5, 4, BLACK).into_dyn(),
                    Mark::Fill(c) => {
                        Rectangle::new([(x, y - 6), (x + 26, y + 6)], c.filled()).into_dyn()
                    }
                }
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(font(TICK))
        .margin(4)
        .legend_area_size(30)
        .border_style(GREY)
        .background_style(WHITE)
        .draw()
        .map_err(fail)?;
    Ok(rest)
}

/// A polyline in series `k`'s colour and dashes, in chart coordinates; points with a
/// non-finite y split it.
pub fn draw_curve<Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, Cartesian2d<RangedCoordf64, Y>>,
    points: &[(f64, f64)],
    k: usize,
) -> Result<(), String>
where
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    let style = stroke(k);
    for piece in points.split(|p| !p.1.is_finite()) {
        if piece.is_empty() {
            continue;
        }
        match dashes(k) {
            None => chart
                .draw_series(LineSeries::new(piece.iter().copied(), style))
                .map_err(fail)?,
            Some((d, g)) => chart
                .draw_series(DashedLineSeries::new(piece.iter().copied(), d, g, style))
                .map_err(fail)?,
        };
    }
    Ok(())
}

/// A caption's lines: words wrapped at [`NOTE_CHARS`] characters, at most [`NOTE_LINES`] lines
/// (the last one ends with an ellipsis when the text is longer; the report has it whole).
pub fn note_lines(text: &str) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= NOTE_CHARS => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    if lines.len() > NOTE_LINES {
        lines.truncate(NOTE_LINES);
        let last = &mut lines[NOTE_LINES - 1];
        *last = clip_text(&format!("{last} …"), NOTE_CHARS);
    }
    lines
}

/// Characters of a caption line across the narrowest canvas (DejaVu Sans at the caption size
/// averages about 17 px a character on 960 px; 60 overflowed the right edge).
pub const NOTE_CHARS: usize = 52;
/// Lines of a caption at most.
pub const NOTE_LINES: usize = 4;

/// The height a caption takes at the bottom of the canvas (0 without one).
pub fn note_height(text: Option<&str>) -> u32 {
    text.map_or(0, |t| note_lines(t).len() as u32 * (NOTE + 4) + 8)
}

/// A caption at the bottom left of the canvas, wrapped (see [`note_height`]).
pub fn note(root: &DrawingArea<SVGBackend<'_>, Shift>, text: &str) -> Result<(), String> {
    let (_, h) = root.dim_in_pixel();
    let lines = note_lines(text);
    let n = lines.len() as i32;
    for (k, line) in lines.iter().enumerate() {
        let y = h as i32 - (n - k as i32) * (NOTE as i32 + 4) - 4;
        root.draw_text(line, &font(NOTE).color(&BLACK), (8, y))
            .map_err(fail)?;
    }
    Ok(())
}

/// `s` cut to `n` characters (with an ellipsis).
pub fn clip_text(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}
