//! PNG copies of the report's SVG figures, rasterised by resvg from the
//! very same SVG text (so the two never differ in content), with the text
//! set in DejaVu Sans compiled into the binary: the figures come out the
//! same on every machine, with or without system fonts. The font and its
//! licence are in `report/assets/fonts/`.

use std::sync::{Arc, OnceLock};

use resvg::{tiny_skia, usvg};

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Pixels per SVG user unit: 1.5 times the SVG's size, sharp in a slide
/// (2x doubled the rendering time for little gain).
pub const SCALE: f32 = 1.5;

/// The font database with the embedded font as every generic family.
fn fonts() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        for set in [
            usvg::fontdb::Database::set_sans_serif_family,
            usvg::fontdb::Database::set_serif_family,
            usvg::fontdb::Database::set_monospace_family,
        ] {
            set(&mut db, "DejaVu Sans");
        }
        Arc::new(db)
    })
    .clone()
}

/// Why a figure could not be rasterised.
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    /// The SVG text does not parse.
    #[error("SVG not readable: {0}")]
    Svg(#[from] usvg::Error),
    /// The image is too large (or empty) to allocate.
    #[error("cannot allocate a {width} x {height} image")]
    Allocate {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
    /// The PNG encoder failed.
    #[error("PNG encoding: {0}")]
    Encode(#[from] png::EncodingError),
}

/// The PNG of an SVG document at [`SCALE`], on white (the SVGs have a
/// transparent background; a PNG viewer's default may be black).
pub fn png(svg: &str) -> Result<Vec<u8>, RasterError> {
    let options = usvg::Options {
        fontdb: fonts(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options)?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * SCALE).ceil() as u32,
        (size.height() * SCALE).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w.max(1), h.max(1)).ok_or(RasterError::Allocate {
        width: w,
        height: h,
    })?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(SCALE, SCALE),
        &mut pixmap.as_mut(),
    );
    Ok(encode(&pixmap)?)
}

/// 8-bit RGB PNG of an opaque pixmap with the fast DEFLATE mode (the
/// default mode took as long as the rendering, for files ~20 % smaller).
fn encode(pixmap: &tiny_skia::Pixmap) -> Result<Vec<u8>, png::EncodingError> {
    // Opaque (filled white first): premultiplied RGBA is plain RGB plus 255.
    let rgb: Vec<u8> = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, pixmap.width(), pixmap.height());
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    let mut w = enc.write_header()?;
    w.write_image_data(&rgb)?;
    w.finish()?;
    Ok(out)
}

/// The PNGs of `(name, svg)` figures, in order, rasterised in parallel (a
/// figure of a few thousand dots takes ~0.1 s); each result is the figure's
/// own, so the caller names the one that failed.
pub fn png_all(figures: &[(String, String)]) -> Vec<Result<Vec<u8>, RasterError>> {
    use rayon::prelude::*;
    figures.par_iter().map(|(_, svg)| png(svg)).collect()
}
