//! The figures of `--out`, in the paper's layout: the communication digraph (Fig. 1), the
//! actions and estimates (Fig. 2), the broadcast instants (Fig. 3) with the inter-event
//! intervals, the communication rate Γ(t) (Fig. 4), the error in semi-log scale (Fig. 5), and
//! V(t) against Theorem 1's envelope V(0)e^{−k_v t} (eq. (exp_conv)); the heat maps of
//! `sweep`. Each is drawn by plotters (SVG backend) in the look of [`style`] and converted to
//! PNG and PDF by [`render()`] with the shipped font.

mod actions;
mod events;
pub mod heat_map;
pub mod render;
mod series;
pub mod style;
pub mod sweep;
mod topology;

pub use actions::actions_svg;
pub use events::{broadcasts_svg, intervals_svg, player_label};
pub use heat_map::{heat_map_svg, sweep_line_svg, ColourScale, HeatAxis};
pub use render::{render, Format};
pub use series::{error_svg, lyapunov_svg, rate_svg};
pub use sweep::sweep_figures;
pub use topology::topology_svg;

/// A figure's SVG text, or why it could not be drawn.
pub type Figure = Result<String, String>;
