//! The figures' one font, DejaVu Sans, compiled into the binary.
//!
//! plotters draws text through its `ab_glyph` backend, a pure-Rust rasteriser that knows
//! only the fonts registered with it: no fontconfig, no system font directory, so the build
//! needs only cargo and the binary draws the same glyphs on every machine. The font file and
//! its licence (Bitstream Vera terms, which permit redistribution) are in
//! crates/touchfit-cli/assets/.

use anyhow::{anyhow, Result};
use plotters::style::FontStyle;
use std::sync::OnceLock;

/// DejaVu Sans 2.37 (Debian's fonts-dejavu-core), the regular face.
const DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font as the family [`super::FONT`] (once per process; every
/// figure function calls this before drawing). Bold and oblique requests fall back to the
/// regular face.
pub fn register() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(super::FONT, FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!(
            "the embedded font assets/DejaVuSans.ttf ({} bytes) is not a valid TrueType font",
            DEJAVU_SANS.len()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    #[test]
    fn text_renders_with_the_embedded_font() {
        register().unwrap();
        let (w, h) = (240u32, 40u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        let style = (super::super::FONT, 24).into_font().color(&BLACK);
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let (tw, th) = root.estimate_text_size("Fx 12.5 N", &style).unwrap();
            assert!(tw > 60 && th > 10, "text size {tw} x {th}");
            root.draw_text("Fx 12.5 N", &style, (4, 4)).unwrap();
            root.present().unwrap();
        }
        let dark = buf.chunks(3).filter(|p| p[0] < 128).count();
        assert!(
            dark > 200,
            "only {dark} dark pixels: the text was not drawn"
        );
        // A family nobody registered is an error, not silently blank text.
        let mut buf = vec![255u8; (w * h * 3) as usize];
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let other = ("no-such-family", 24).into_font().color(&BLACK);
        assert!(root.draw_text("x", &other, (4, 4)).is_err());
    }
}
