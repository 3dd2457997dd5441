//! The communication digraph (the paper's Fig. 1): the players 1..N on a circle, an arrow
//! j → i when player i hears player j (a_ij > 0).

use super::style::{colour, fail, font, note, TICK, TITLE, WIDTH};
use super::Figure;
use crate::network::Digraph;
use plotters::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

/// Above this many links only the first are drawn (the figure stays small).
const MAX_LINKS: usize = 3000;

/// Fig. 1 of the game file's digraph.
pub fn topology_svg(g: &Digraph) -> Figure {
    let n = g.players().max(1);
    let height = 460u32;
    let px = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let (width, head) = if n > 30 { (1, 4.0) } else { (2, 9.0) };
    let link = RGBColor(0x44, 0x44, 0x44);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let root = root
            .titled(
                &format!(
                    "Communication digraph ({n} players, {} links)",
                    g.edge_count()
                ),
                font(TITLE),
            )
            .map_err(fail)?;
        // the circle in the area below the title, above the caption
        let (w, h) = root.dim_in_pixel();
        let bottom = 30.0;
        let (cx, cy) = (w as f64 / 2.0, (h as f64 - bottom) / 2.0);
        let radius = ((h as f64 - bottom) / 2.0 - 24.0).min(w as f64 / 2.0 - 30.0);
        let node = (radius * PI / n as f64 * 0.6).clamp(3.0, 16.0);
        let at = |i: usize| {
            let a = -FRAC_PI_2 + 2.0 * PI * i as f64 / n as f64;
            (cx + radius * a.cos(), cy + radius * a.sin())
        };
        let mut drawn = 0usize;
        'all: for i in 0..n.min(g.players()) {
            for j in g.in_neighbours(i) {
                if drawn == MAX_LINKS {
                    break 'all;
                }
                drawn += 1;
                let (a, b) = (at(j), at(i));
                let (dx, dyy) = (b.0 - a.0, b.1 - a.1);
                let len = (dx * dx + dyy * dyy).sqrt().max(1e-9);
                let (ux, uy) = (dx / len, dyy / len);
                // a pair of opposite links is drawn as two parallel arrows
                let off = if g.weight(j, i) > 0.0 {
                    0.3 * node
                } else {
                    0.0
                };
                let (ox, oy) = (-uy * off, ux * off);
                let start = (a.0 + ux * node + ox, a.1 + uy * node + oy);
                let end = (b.0 - ux * (node + 1.0) + ox, b.1 - uy * (node + 1.0) + oy);
                let back = (end.0 - ux * head, end.1 - uy * head);
                root.draw(&PathElement::new(
                    vec![px(start), px(back)],
                    link.stroke_width(width),
                ))
                .map_err(fail)?;
                let wing = head * 0.45;
                root.draw(&Polygon::new(
                    vec![
                        px(end),
                        px((back.0 - uy * wing, back.1 + ux * wing)),
                        px((back.0 + uy * wing, back.1 - ux * wing)),
                    ],
                    link.filled(),
                ))
                .map_err(fail)?;
            }
        }
        for i in 0..n {
            let c = px(at(i));
            root.draw(&Circle::new(c, node as i32, WHITE.filled()))
                .map_err(fail)?;
            root.draw(&Circle::new(c, node as i32, colour(0).stroke_width(2)))
                .map_err(fail)?;
            if n <= 40 {
                let label = (i + 1).to_string();
                let style = font(TICK).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ));
                root.draw(&Text::new(label, c, style)).map_err(fail)?;
            }
        }
        let total = g.edge_count();
        if drawn < total {
            note(&root, &format!("the first {drawn} of {total} links drawn"))?;
        } else {
            note(&root, "arrow j → i: player i hears player j (a_ij > 0)")?;
        }
        root.present().map_err(fail)?;
    }
    Ok(svg)
}
