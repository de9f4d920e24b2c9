//! Pictures people would rather look at than read: isometric views of the world
//! ([`world`]: PNG, animated GIF) and plots of GP runs ([`plot`]: PNG and SVG).
//!
//! Text uses the DejaVu Sans Mono font bundled in `assets/` (its licence is
//! beside it), so pictures look the same on every machine.

pub mod plot;
pub mod world;

use plotters::style::{FontStyle, IntoFont, TextStyle};
use std::sync::Once;

/// Why a picture could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("drawing failed: {0}")]
    Draw(String),
    #[error("nothing to draw")]
    Empty,
}

impl RenderError {
    fn draw<E: std::fmt::Debug>(e: E) -> RenderError {
        RenderError::Draw(format!("{e:?}"))
    }
}

static FONT: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");
static REGISTER: Once = Once::new();

/// The bundled font at `size` pixels.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    REGISTER.call_once(|| {
        // Registration fails only for a malformed font; text would then be missing.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
    ("sans-serif", size as f64).into_font().into()
}
