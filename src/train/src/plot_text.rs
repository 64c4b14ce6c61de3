//! The text of every plot: DejaVu Sans, shipped in the binary (`assets/fonts/DejaVuSans.ttf`,
//! licence beside it) and registered with plotters' `ab_glyph` backend so that no system font
//! library is linked or searched, and the titles drawn with it.

use std::sync::OnceLock;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

/// The family name plots ask for; [`register`] maps it to the shipped font.
pub const FAMILY: &str = "sans-serif";

/// Pixel height of a title line.
pub const TITLE_LINE: u32 = 16;

/// DejaVu Sans (Debian's fonts-dejavu-core 2.37), the bytes of the TTF.
static DEJAVU_SANS: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/fonts/DejaVuSans.ttf"
));

/// Registers the shipped font as [`FAMILY`] (once per process; later calls return the first
/// outcome). Call before drawing any text.
pub fn register() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok =
        *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!(
            "the shipped font assets/fonts/DejaVuSans.ttf is not a valid TrueType font"
        ))
    }
}

/// Draws `lines` centred at the top of `area`, one per [`TITLE_LINE`] pixels, the first one
/// larger.
pub fn draw_title<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, lines: &[String]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let centre = area.dim_in_pixel().0 as i32 / 2;
    for (i, line) in lines.iter().enumerate() {
        let size = if i == 0 { 14 } else { 12 };
        let style = (FAMILY, size)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        area.draw_text(line, &style, (centre, 2 + (i as u32 * TITLE_LINE) as i32))?;
    }
    Ok(())
}

/// A tick label: the value with at most two decimals, trailing zeros dropped (`2`, `0.5`,
/// `-1.25`).
pub fn tick(v: &f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_drop_trailing_zeros() {
        let ticks: Vec<String> = [2.0, 0.5, -1.25, 0.30000000000000004, -0.001, 1000.0]
            .iter()
            .map(tick)
            .collect();
        assert_eq!(ticks, ["2", "0.5", "-1.25", "0.3", "0", "1000"]);
    }

    #[test]
    fn the_shipped_font_registers_and_measures_text() -> Result<()> {
        register()?;
        let font: FontDesc = (FAMILY, 20.0).into_font();
        let (w, h) = font.box_size("ADE 0.40 m").map_err(|e| anyhow!("{e:?}"))?;
        // Ten glyphs at 20 px: wider than 50 px and about one line high.
        assert!(w > 50 && (10..=40).contains(&h), "box {w} x {h}");
        Ok(())
    }

    #[test]
    fn a_title_puts_dark_pixels_at_the_top_only() -> Result<()> {
        register()?;
        let (w, h) = (200u32, 60u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            draw_title(&area, &["Title".into()])?;
            area.present()?;
        }
        let dark_rows: Vec<u32> = (0..h)
            .filter(|y| (0..w).any(|x| buf[((y * w + x) * 3) as usize] < 128))
            .collect();
        assert!(!dark_rows.is_empty(), "no text drawn");
        assert!(
            dark_rows.iter().all(|&y| y < TITLE_LINE + 4),
            "{dark_rows:?}"
        );
        Ok(())
    }
}
