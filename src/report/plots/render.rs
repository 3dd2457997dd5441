//! `--format svg,png,pdf`: every figure is written as SVG and converted in pure Rust, PNG by
//! resvg and PDF by svg2pdf (one usvg 0.45 tree for both), with DejaVu Sans shipped in the
//! crate (`assets/fonts/`, Bitstream Vera licence) as the only font: rendering never depends
//! on the system's fonts.

use std::sync::{Arc, OnceLock};

/// DejaVu Sans, the font of every figure.
pub const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
/// Its family name.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// PNG pixels per SVG pixel: a 480 px figure is 960 px wide, about 275 dpi at 3.5 in.
pub const PNG_ZOOM: f32 = 2.0;
/// The PDF's resolution: a figure [`super::style::WIDTH`] px wide is a 3.5 in (single-column)
/// page, so the 16 px tick labels are 8.4 pt.
pub const PDF_DPI: f32 = super::style::WIDTH as f32 / 3.5;

/// A file format of the figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum Format {
    Svg,
    Png,
    Pdf,
}

impl Format {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
            Format::Pdf => "pdf",
        }
    }
}

/// The font database: the shipped font only, as every generic family.
fn fonts() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family(FONT_FAMILY);
        db.set_serif_family(FONT_FAMILY);
        db.set_monospace_family(FONT_FAMILY);
        db.set_cursive_family(FONT_FAMILY);
        db.set_fantasy_family(FONT_FAMILY);
        Arc::new(db)
    })
    .clone()
}

/// The SVG parsed as usvg does for rendering (text shaped with the shipped font).
pub fn parse(svg: &str) -> Result<usvg::Tree, String> {
    let options = usvg::Options {
        font_family: FONT_FAMILY.to_string(),
        fontdb: fonts(),
        ..usvg::Options::default()
    };
    usvg::Tree::from_str(svg, &options).map_err(|e| format!("the SVG does not parse: {e}"))
}

/// The figure in `format`.
pub fn render(svg: &str, format: Format) -> Result<Vec<u8>, String> {
    match format {
        Format::Svg => Ok(svg.as_bytes().to_vec()),
        Format::Png => {
            let tree = parse(svg)?;
            let size = tree
                .size()
                .to_int_size()
                .scale_by(PNG_ZOOM)
                .ok_or("the figure has no size")?;
            let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
                .ok_or("the figure is too large to rasterise")?;
            resvg::render(
                &tree,
                resvg::tiny_skia::Transform::from_scale(PNG_ZOOM, PNG_ZOOM),
                &mut pixmap.as_mut(),
            );
            pixmap.encode_png().map_err(|e| format!("PNG: {e}"))
        }
        Format::Pdf => {
            let tree = parse(svg)?;
            svg2pdf::to_pdf(
                &tree,
                svg2pdf::ConversionOptions::default(),
                svg2pdf::PageOptions { dpi: PDF_DPI },
            )
            .map_err(|e| format!("PDF: {e}"))
        }
    }
}
