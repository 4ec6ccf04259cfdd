//! The embedded font, registered once with plotters.
//!
//! Text uses DejaVu Sans (licence in `assets/DejaVuSans-LICENSE.txt`), compiled into the
//! binary, so rendering needs no system fonts and gives the same pixels everywhere.

use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

use super::PlotError;

/// The font embedded into the binary and registered as [`FONT`].
static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/DejaVuSans.ttf"
));

/// Font family name used for every text element.
pub(super) const FONT: &str = "sans-serif";

/// Registers the embedded font under [`FONT`] (once per process).
pub(super) fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Render(
            "embedded font could not be loaded".into(),
        ))
    }
}
