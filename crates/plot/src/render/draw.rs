//! Drawing primitives in absolute pixels: fonts and colours, markers, dashed polylines and text.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::lines::{dash_pattern, dash_polyline, split_sharp_corners};
use crate::font::FONT;
use crate::model::{Dash, Marker, PALETTE};

/// What drawing fails with: the backend's message.
pub(super) type DrawResult<T> = Result<T, String>;

pub(super) fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// Text extents in pixels, as the backend of an area renders them.
pub(super) struct Measure<'a, DB: DrawingBackend>(pub(super) &'a DrawingArea<DB, Shift>);

impl<DB: DrawingBackend> Measure<'_, DB> {
    pub(super) fn width(&self, style: &TextStyle<'_>, text: &str) -> DrawResult<f64> {
        self.0
            .estimate_text_size(text, style)
            .map(|(w, _)| f64::from(w))
            .map_err(err)
    }

    pub(super) fn height(&self, style: &TextStyle<'_>, text: &str) -> DrawResult<f64> {
        self.0
            .estimate_text_size(text, style)
            .map(|(_, h)| f64::from(h))
            .map_err(err)
    }
}

/// Font sizes (plotters units, ≈ 1.16 × the em size in px) for a cell of the given size.
#[derive(Debug, Clone, Copy)]
pub(super) struct Fonts {
    pub(super) title: f64,
    pub(super) desc: f64,
    pub(super) tick: f64,
    pub(super) legend: f64,
    pub(super) note: f64,
    /// Generic length scale for markers, line widths and paddings.
    pub(super) k: f64,
}

impl Fonts {
    pub(super) fn for_size((w, h): (u32, u32)) -> Self {
        let k = (f64::from(w) * f64::from(h) / (1000.0 * 700.0))
            .sqrt()
            .clamp(1.0, 2.5);
        Self {
            title: 24.0 * k,
            desc: 21.0 * k,
            tick: 19.0 * k,
            legend: 18.0 * k,
            note: 17.0 * k,
            k,
        }
    }
}

pub(super) fn text_style(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

pub(super) fn colour(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Pixel mapping of the plotting rectangle (absolute backend coordinates, f64).
#[derive(Debug, Clone, Copy)]
pub(super) struct PixelMap {
    pub(super) xr: (f64, f64),
    pub(super) yr: (f64, f64),
    pub(super) px: (f64, f64),
    pub(super) py: (f64, f64),
}

impl PixelMap {
    pub(super) fn map(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            self.px.0 + (x - self.xr.0) / (self.xr.1 - self.xr.0) * (self.px.1 - self.px.0),
            self.py.0 + (y - self.yr.0) / (self.yr.1 - self.yr.0) * (self.py.1 - self.py.0),
        )
    }
}

pub(super) fn round(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// Draw one marker centred on `c` (absolute pixels).
pub(super) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    marker: Marker,
    c: (i32, i32),
    col: RGBColor,
    k: f64,
) -> DrawResult<()> {
    let r = (5.0 * k).round() as i32;
    match marker {
        Marker::Circle => area.draw(&Circle::new(c, r, col.filled())),
        Marker::Triangle => area.draw(&TriangleMarker::new(
            c,
            (6.5 * k).round() as i32,
            col.filled(),
        )),
        Marker::Square => {
            let h = (4.5 * k).round() as i32;
            area.draw(&Rectangle::new(
                [(c.0 - h, c.1 - h), (c.0 + h, c.1 + h)],
                col.filled(),
            ))
        }
        Marker::Cross => area.draw(&Cross::new(
            c,
            (5.0 * k).round() as i32,
            col.stroke_width((2.0 * k).round().max(1.0) as u32),
        )),
    }
    .map_err(err)
}

pub(super) fn draw_polyline<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: &[(f64, f64)],
    dash: Dash,
    style: ShapeStyle,
    k: f64,
) -> DrawResult<()> {
    for piece in dash_polyline(pts, &dash_pattern(dash, k)) {
        for part in split_sharp_corners(&piece) {
            let ipts: Vec<(i32, i32)> = part.iter().copied().map(round).collect();
            area.draw(&PathElement::new(ipts, style)).map_err(err)?;
        }
    }
    Ok(())
}

/// Draw text at a position given in the area's own coordinates (`DrawingArea::draw_text`
/// always adds the area's offset, even for absolute-coordinate areas).
pub(super) fn draw_text_abs<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
    pos: (i32, i32),
) -> DrawResult<()> {
    let origin = area.map_coordinate(&(0, 0));
    let base = area.get_base_pixel();
    let shift = (base.0 - origin.0, base.1 - origin.1);
    area.draw_text(text, style, (pos.0 - shift.0, pos.1 - shift.1))
        .map_err(err)
}

pub(super) fn line_width(k: f64) -> u32 {
    (2.0 * k).round().max(1.0) as u32
}
