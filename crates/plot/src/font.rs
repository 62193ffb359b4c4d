//! The embedded font: the family name all text is drawn with, and its registration with
//! plotters. Both the renderer (which names the family) and the output (which registers it
//! before drawing) need it, so it sits below both.

use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

use plotters::style::{FontStyle, register_font};

/// Font family of all text: the embedded DejaVu Sans (registered under this exact name), with
/// a generic fallback for SVG viewers that lack it.
pub(crate) const FONT: &str = "DejaVu Sans, sans-serif";

/// DejaVu Sans (Bitstream Vera licence, see `assets/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

static FONT_ONCE: Once = Once::new();
static FONT_OK: AtomicBool = AtomicBool::new(false);

/// Register the embedded font with plotters (once per process), both as the generic
/// `"sans-serif"` family and under the family list the crate draws with, which SVG files name
/// so that viewers use DejaVu Sans when installed (matching the PNG metrics).
pub(crate) fn ensure_font() -> bool {
    FONT_ONCE.call_once(|| {
        let ok = register_font("sans-serif", FontStyle::Normal, DEJAVU_SANS).is_ok()
            && register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok();
        FONT_OK.store(ok, Ordering::SeqCst);
    });
    FONT_OK.load(Ordering::SeqCst)
}
