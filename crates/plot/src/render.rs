//! Drawing a validated figure onto any plotters backend.
//!
//! All geometry is done in "plot space" (data for linear axes, log10(data) for logarithmic
//! ones) on plain `f64` coordinates with hand-picked ticks, so both axis types share one code
//! path. Lines are clipped to the plot rectangle here (plotters only clamps points, which would
//! smear out-of-range segments along the frame).

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::FONT;
use crate::model::{
    Dash, Figure, Layout, LegendPosition, Marker, Orientation, PALETTE, Scale, Series, SeriesKind,
};
use crate::ticks::{self, Ticks};

type DrawResult<T> = Result<T, String>;

/// A linear `f64` coordinate in plot space whose ticks (major = labelled, minor = faint grid)
/// are given explicitly.
struct TickedRange {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for TickedRange {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = f64::from(limit.1 - limit.0);
        if !t.is_finite() {
            return limit.0;
        }
        limit.0 + (len * t).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// Draw every figure of `layout` onto `root` (white background first).
pub(crate) fn draw_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout<'_>,
) -> DrawResult<()> {
    root.fill(&WHITE).map_err(err)?;
    if layout.rows * layout.cols == 1 {
        if let Some(f) = layout.figures.first() {
            draw_figure(root, f)?;
        }
    } else {
        let cells = root.split_evenly((layout.rows, layout.cols));
        for (cell, fig) in cells.iter().zip(layout.figures) {
            draw_figure(cell, fig)?;
        }
    }
    root.present().map_err(err)
}

/// Font sizes (plotters units, ≈ 1.16 × the em size in px) for a cell of the given size.
#[derive(Debug, Clone, Copy)]
struct Fonts {
    title: f64,
    desc: f64,
    tick: f64,
    legend: f64,
    note: f64,
    /// Generic length scale for markers, line widths and paddings.
    k: f64,
}

impl Fonts {
    fn for_size((w, h): (u32, u32)) -> Self {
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

fn text_style(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

fn colour(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}

/// A series transformed to plot space: polylines (split at non-finite points) and points.
struct Prepared<'a> {
    src: &'a Series,
    lines: Vec<Vec<(f64, f64)>>,
    points: Vec<(f64, f64)>,
}

fn to_plot(scale: Scale, v: f64) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    let t = match scale {
        Scale::Linear => v,
        Scale::Log10 => {
            if v <= 0.0 {
                return None;
            }
            v.log10()
        }
    };
    t.is_finite().then_some(t)
}

fn prepare(fig: &Figure) -> Vec<Prepared<'_>> {
    fig.series
        .iter()
        .map(|s| {
            let mut lines = Vec::new();
            let mut current = Vec::new();
            let mut points = Vec::new();
            for (&x, &y) in s.x.iter().zip(&s.y) {
                match (to_plot(fig.x.scale, x), to_plot(fig.y.scale, y)) {
                    (Some(px), Some(py)) => {
                        current.push((px, py));
                        points.push((px, py));
                    }
                    _ => {
                        if !current.is_empty() {
                            lines.push(std::mem::take(&mut current));
                        }
                    }
                }
            }
            if !current.is_empty() {
                lines.push(current);
            }
            Prepared {
                src: s,
                lines,
                points,
            }
        })
        .collect()
}

/// Axis range in plot space: explicit, or fitted to `values` with a relative margin `pad`.
fn axis_range(
    scale: Scale,
    explicit: Option<(f64, f64)>,
    values: impl Iterator<Item = f64>,
    pad: f64,
) -> (f64, f64) {
    if let Some((lo, hi)) = explicit {
        // validated: finite, lo < hi, positive on log axes
        return sane((
            to_plot(scale, lo).unwrap_or(0.0),
            to_plot(scale, hi).unwrap_or(1.0),
        ));
    }
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
        let half = match scale {
            Scale::Log10 => 0.5,
            Scale::Linear if lo == 0.0 => 1.0,
            Scale::Linear => 0.1 * lo.abs(),
        };
        (lo - half, hi + half)
    } else {
        (lo, hi)
    };
    let m = pad * (hi - lo);
    sane((lo - m, hi + m))
}

/// Keep a range drawable whatever the data: finite ends well inside the f64 range and a span
/// that is neither zero nor lost in rounding.
fn sane((lo, hi): (f64, f64)) -> (f64, f64) {
    const BIG: f64 = 1e300;
    let (lo, hi) = (lo.clamp(-BIG, BIG), hi.clamp(-BIG, BIG));
    let min_span = 1e-300f64.max(1e-12 * lo.abs().max(hi.abs()));
    if hi - lo >= min_span {
        (lo, hi)
    } else {
        let c = 0.5 * (lo + hi);
        (c - min_span, c + min_span)
    }
}

/// Extend a tight range to the neighbouring tick when that is less than 4 % away, so that e.g.
/// a time series starting at t = 0.0005 s gets its axis (and a "0" label) from t = 0.
fn snap_to_ticks(r: (f64, f64), t: &Ticks) -> (f64, f64) {
    let (Some(&first), Some(&last)) = (t.major.first(), t.major.last()) else {
        return r;
    };
    if t.major.len() < 2 {
        return r;
    }
    let step = t.major[1] - first;
    let near = 0.04 * (r.1 - r.0);
    let lo = if first - r.0 > 1e-9 * step && r.0 - (first - step) < near {
        first - step
    } else {
        r.0
    };
    let hi = if r.1 - last > 1e-9 * step && (last + step) - r.1 < near {
        last + step
    } else {
        r.1
    };
    (lo, hi)
}

/// Liang–Barsky clipping of segment `a`–`b` to the rectangle.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Clip a polyline to the rectangle; the result may be split into several pieces.
fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1;
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    if pts.len() == 1 && inside(pts[0]) {
        return vec![pts.to_vec()];
    }
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], xr, yr) {
            Some((a, b)) => {
                let continues = cur.last().is_some_and(|&l| l == a) && a == w[0];
                if !continues {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
                if b != w[1] {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Split a pixel-space polyline into the "on" pieces of a dash pattern (lengths in px).
fn dash_polyline(pts: &[(f64, f64)], pattern: &[f64]) -> Vec<Vec<(f64, f64)>> {
    if pattern.is_empty() || pts.len() < 2 {
        return vec![pts.to_vec()];
    }
    let mut out = Vec::new();
    let mut idx = 0; // current pattern element (even = on, odd = off)
    let mut left = pattern[0];
    let mut cur: Vec<(f64, f64)> = vec![pts[0]];
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut pos = 0.0;
        while len - pos > left {
            pos += left;
            let t = pos / len;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if idx % 2 == 0 {
                cur.push(p);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![p];
            }
            idx = (idx + 1) % pattern.len();
            left = pattern[idx];
        }
        left -= len - pos;
        if idx % 2 == 0 {
            cur.push(b);
        }
    }
    if idx % 2 == 0 && cur.len() > 1 {
        out.push(cur);
    }
    out
}

fn dash_pattern(d: Dash, k: f64) -> Vec<f64> {
    match d {
        Dash::Solid => Vec::new(),
        Dash::Dashed => vec![12.0 * k, 7.0 * k],
        Dash::Dotted => vec![2.5 * k, 5.0 * k],
        Dash::DashDot => vec![12.0 * k, 5.0 * k, 2.5 * k, 5.0 * k],
    }
}

/// Pixel mapping of the plotting rectangle (absolute backend coordinates, f64).
#[derive(Debug, Clone, Copy)]
struct PixelMap {
    xr: (f64, f64),
    yr: (f64, f64),
    px: (f64, f64),
    py: (f64, f64),
}

impl PixelMap {
    fn map(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            self.px.0 + (x - self.xr.0) / (self.xr.1 - self.xr.0) * (self.px.1 - self.px.0),
            self.py.0 + (y - self.yr.0) / (self.yr.1 - self.yr.0) * (self.py.1 - self.py.0),
        )
    }
}

fn round(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// Draw one marker centred on `c` (absolute pixels).
fn draw_marker<DB: DrawingBackend>(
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

fn draw_polyline<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: &[(f64, f64)],
    dash: Dash,
    style: ShapeStyle,
    k: f64,
) -> DrawResult<()> {
    for piece in dash_polyline(pts, &dash_pattern(dash, k)) {
        let ipts: Vec<(i32, i32)> = piece.iter().copied().map(round).collect();
        area.draw(&PathElement::new(ipts, style)).map_err(err)?;
    }
    Ok(())
}

/// Draw text at a position given in the area's own coordinates (`DrawingArea::draw_text`
/// always adds the area's offset, even for absolute-coordinate areas).
fn draw_text_abs<DB: DrawingBackend>(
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

fn line_width(k: f64) -> u32 {
    (2.0 * k).round().max(1.0) as u32
}

/// Legend geometry in pixels.
#[derive(Debug, Clone, Copy)]
struct LegendBox {
    w: f64,
    h: f64,
    row_h: f64,
    sample_w: f64,
    pad: f64,
    inset: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    Outside,
}

/// Pick the legend corner; may extend the (automatic) y range so the legend covers no data.
fn place_legend(
    fig: &Figure,
    prepared: &[Prepared<'_>],
    xr: (f64, f64),
    yr: &mut (f64, f64),
    lb: LegendBox,
    plot_px: (f64, f64),
) -> Corner {
    let fixed = match fig.legend {
        LegendPosition::UpperLeft => Some(Corner::UpperLeft),
        LegendPosition::UpperRight => Some(Corner::UpperRight),
        LegendPosition::LowerLeft => Some(Corner::LowerLeft),
        LegendPosition::LowerRight => Some(Corner::LowerRight),
        LegendPosition::Outside => Some(Corner::Outside),
        LegendPosition::Auto | LegendPosition::Hidden => None,
    };
    if let Some(c) = fixed {
        return c;
    }
    // "Ink" samples in normalised plot coordinates (0..1, y up).
    let norm = |p: (f64, f64)| ((p.0 - xr.0) / (xr.1 - xr.0), (p.1 - yr.0) / (yr.1 - yr.0));
    let mut ink: Vec<(f64, f64)> = Vec::new();
    for p in prepared {
        if p.src.kind != SeriesKind::Line {
            ink.extend(p.points.iter().map(|&q| norm(q)));
        }
        if p.src.kind != SeriesKind::Points {
            for line in &p.lines {
                for w in line.windows(2) {
                    let (a, b) = (norm(w[0]), norm(w[1]));
                    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                    let n = ((len / 0.004).ceil() as usize).clamp(1, 2000);
                    ink.extend((0..n).map(|i| {
                        let t = i as f64 / n as f64;
                        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                    }));
                }
                if let Some(&l) = line.last() {
                    ink.push(norm(l));
                }
            }
        }
    }
    ink.retain(|p| p.0 >= -1e-9 && p.0 <= 1.0 + 1e-9 && p.1 >= -1e-9 && p.1 <= 1.0 + 1e-9);
    // Box fractions, with slack for marker size and line width.
    let slack = 8.0;
    let fw = (lb.w + lb.inset + slack) / plot_px.0;
    let fh = (lb.h + lb.inset + slack) / plot_px.1;
    if fw >= 0.9 || fh >= 0.9 {
        return Corner::Outside;
    }
    let corners = [
        Corner::UpperRight,
        Corner::UpperLeft,
        Corner::LowerRight,
        Corner::LowerLeft,
    ];
    let in_band = |c: Corner, p: &(f64, f64)| match c {
        Corner::UpperRight | Corner::LowerRight => p.0 >= 1.0 - fw,
        _ => p.0 <= fw,
    };
    let upper = |c: Corner| matches!(c, Corner::UpperRight | Corner::UpperLeft);
    let count = |c: Corner| {
        ink.iter()
            .filter(|p| in_band(c, p) && if upper(c) { p.1 >= 1.0 - fh } else { p.1 <= fh })
            .count()
    };
    if let Some(&c) = corners.iter().find(|&&c| count(c) == 0) {
        return c;
    }
    if fig.y.range.is_none() {
        // Shrink factor s (new span = old span / s) that clears each corner.
        let shrink = |c: Corner| -> f64 {
            let band = ink.iter().filter(|p| in_band(c, p));
            if upper(c) {
                let top = band.map(|p| p.1).fold(0.0f64, f64::max);
                ((1.0 - fh) / top).min(1.0)
            } else {
                let bottom = band.map(|p| p.1).fold(1.0f64, f64::min);
                ((1.0 - fh) / (1.0 - bottom)).min(1.0)
            }
        };
        let (best, s) = corners.iter().map(|&c| (c, shrink(c))).fold(
            (Corner::UpperRight, f64::NEG_INFINITY),
            |acc, x| {
                if x.1 > acc.1 + 1e-9 { x } else { acc }
            },
        );
        if s >= 0.62 {
            let span = (yr.1 - yr.0) / s;
            if upper(best) {
                yr.1 = yr.0 + span;
            } else {
                yr.0 = yr.1 - span;
            }
            return best;
        }
        return Corner::Outside;
    }
    // Explicit y range: the least covered corner, or outside if every corner is crowded.
    let (best, n) =
        corners
            .iter()
            .map(|&c| (c, count(c)))
            .fold((Corner::UpperRight, usize::MAX), |acc, x| {
                if x.1 < acc.1 { x } else { acc }
            });
    if n * 50 > ink.len().max(1) {
        Corner::Outside
    } else {
        best
    }
}

/// Draw one figure into `area` (which already has a white background).
fn draw_figure<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult<()> {
    let (aw, ah) = area.dim_in_pixel();
    let f = Fonts::for_size((aw, ah));
    let k = f.k;
    let tick_style = text_style(f.tick);
    let desc_style = text_style(f.desc);
    let legend_style = text_style(f.legend);

    let area = if fig.title.is_empty() {
        area.clone()
    } else {
        let style = text_style(f.title).pos(Pos::new(HPos::Center, VPos::Top));
        let (_, th) = area.estimate_text_size(&fig.title, &style).map_err(err)?;
        let pad = (10.0 * k).round() as i32;
        let (top, rest) = area.split_vertically(th as i32 + 2 * pad);
        top.draw_text(&fig.title, &style, (aw as i32 / 2, pad))
            .map_err(err)?;
        rest
    };
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah) = (f64::from(aw), f64::from(ah));
    let text_h = |s: &TextStyle, t: &str| {
        area.estimate_text_size(t, s)
            .map(|(_, h)| f64::from(h))
            .map_err(err)
    };
    let text_w = |s: &TextStyle, t: &str| {
        area.estimate_text_size(t, s)
            .map(|(w, _)| f64::from(w))
            .map_err(err)
    };

    let prepared = prepare(fig);
    let has_markers = fig.series.iter().any(|s| s.kind != SeriesKind::Line);

    // Plot-space ranges.
    let xs = prepared
        .iter()
        .flat_map(|p| p.points.iter().map(|q| q.0))
        .chain(
            fig.ref_lines
                .iter()
                .filter(|r| r.orientation == Orientation::Vertical)
                .filter_map(|r| to_plot(fig.x.scale, r.value)),
        );
    // Pure line plots (time series) fit tightly in x; markers and reference lines get a margin.
    let pad_x = if has_markers || !fig.ref_lines.is_empty() {
        0.04
    } else {
        0.0
    };
    let mut xr = axis_range(fig.x.scale, fig.x.range, xs, pad_x);
    let ys = prepared
        .iter()
        .flat_map(|p| p.points.iter().map(|q| q.1))
        .chain(
            fig.ref_lines
                .iter()
                .filter(|r| r.orientation == Orientation::Horizontal)
                .filter_map(|r| to_plot(fig.y.scale, r.value)),
        );
    let mut yr = axis_range(fig.y.scale, fig.y.range, ys, 0.05);

    // Vertical layout (pixels).
    let tick_len = (6.0 * k).round();
    let margin_top = (14.0 * k).round();
    let margin_bottom = (6.0 * k).round();
    let margin_left = (6.0 * k).round();
    let tick_h = text_h(&tick_style, "0123456789")?;
    let desc_h = text_h(&desc_style, "Tθ(")?;
    let x_area = 2.0 * tick_len + tick_h + 14.0 * k + desc_h + 4.0 * k;
    let plot_h = ah - margin_top - margin_bottom - x_area;

    // Legend entries, shortened to fit: at most ~85 % of the plot height (then "… n more") and
    // names of at most half the cell width (then cut with "…").
    let named: Vec<&Series> = fig.series.iter().filter(|s| !s.name.is_empty()).collect();
    let show_legend = fig.legend != LegendPosition::Hidden && !named.is_empty();
    let row_h = (text_h(&legend_style, "Tλθ")? * 1.45).round();
    let pad = (10.0 * k).round();
    let sample_w = (40.0 * k).round();
    let max_rows = (((0.85 * plot_h - 1.6 * pad) / row_h).floor() as usize).max(1);
    let mut entries: Vec<(String, Option<&Series>)> = Vec::new();
    for (i, s) in named.iter().enumerate() {
        if named.len() > max_rows && i + 1 == max_rows {
            entries.push((format!("… {} more", named.len() - i), None));
            break;
        }
        let mut name = s.name.clone();
        if text_w(&legend_style, &name)? > 0.5 * aw {
            let mut chars: Vec<char> = s.name.chars().collect();
            while chars.len() > 1 {
                chars.pop();
                name = format!("{}…", chars.iter().collect::<String>().trim_end());
                if text_w(&legend_style, &name)? <= 0.5 * aw {
                    break;
                }
            }
        }
        entries.push((name, Some(*s)));
    }
    let mut max_name = 0.0f64;
    for (name, _) in &entries {
        max_name = max_name.max(text_w(&legend_style, name)?);
    }
    let lb = LegendBox {
        w: pad + sample_w + 10.0 * k + max_name + pad,
        h: pad * 0.8 * 2.0 + row_h * entries.len() as f64,
        row_h,
        sample_w,
        pad,
        inset: (12.0 * k).round(),
    };

    let y_ticks_for = |yr: (f64, f64)| {
        let target = ((plot_h / (100.0 * k)).round() as usize).clamp(3, 9);
        match fig.y.scale {
            Scale::Linear => ticks::linear(yr.0, yr.1, target),
            Scale::Log10 => ticks::log10(yr.0, yr.1, target),
        }
    };
    let y_area_for = |t: &Ticks| -> DrawResult<f64> {
        let mut w = 0.0f64;
        for l in &t.labels {
            w = w.max(text_w(&tick_style, l)?);
        }
        Ok((6.0 * k + desc_h + 14.0 * k + w + 2.0 * tick_len).round())
    };
    let guess_y_area = y_area_for(&y_ticks_for(yr))?;
    let guess_plot_w = aw - margin_left - guess_y_area - 30.0 * k;
    let x_ticks_for = |xr: (f64, f64), w: f64| {
        let target = ((w / (120.0 * k)).round() as usize).clamp(3, 10);
        match fig.x.scale {
            Scale::Linear => ticks::linear(xr.0, xr.1, target),
            Scale::Log10 => ticks::log10(xr.0, xr.1, target),
        }
    };
    if pad_x == 0.0 && fig.x.range.is_none() && fig.x.scale == Scale::Linear {
        xr = snap_to_ticks(xr, &x_ticks_for(xr, guess_plot_w));
    }
    let corner = if show_legend {
        Some(place_legend(
            fig,
            &prepared,
            xr,
            &mut yr,
            lb,
            (guess_plot_w, plot_h),
        ))
    } else {
        None
    };
    // An outside legend must leave a usable plot; otherwise it goes inside after all.
    let corner = match corner {
        Some(Corner::Outside) if guess_plot_w - (lb.w + 2.0 * lb.inset) < 0.45 * aw => {
            Some(Corner::UpperRight)
        }
        c => c,
    };
    let yt = y_ticks_for(yr);
    let y_area = y_area_for(&yt)?;
    let outside_w = if corner == Some(Corner::Outside) {
        lb.w + 2.0 * lb.inset
    } else {
        0.0
    };

    let mut margin_right = (30.0 * k).round() + outside_w;
    let mut xt = x_ticks_for(xr, aw - margin_left - y_area - margin_right);
    // The last x label must fit inside the image: widen the right margin if needed.
    if let (Some(&last), Some(label)) = (xt.major.last(), xt.labels.last()) {
        let plot_w = aw - margin_left - y_area - margin_right;
        let from_right = (xr.1 - last) / (xr.1 - xr.0) * plot_w;
        let need = text_w(&tick_style, label)? / 2.0 + 6.0 * k - from_right;
        if need > margin_right - outside_w {
            margin_right = need.ceil() + outside_w;
            xt = x_ticks_for(xr, aw - margin_left - y_area - margin_right);
        }
    }

    let plot_w = aw - margin_left - y_area - margin_right;
    if plot_w < 40.0 || plot_h < 40.0 {
        return Err(format!(
            "a {aw}×{ah} px cell leaves no room for the plot after titles, labels and legend"
        ));
    }
    let x_spec = TickedRange {
        lo: xr.0,
        hi: xr.1,
        major: xt.major.clone(),
        minor: xt.minor.clone(),
    };
    let y_spec = TickedRange {
        lo: yr.0,
        hi: yr.1,
        major: yt.major.clone(),
        minor: yt.minor.clone(),
    };
    let mut chart = ChartBuilder::on(&area)
        .margin_top(margin_top as i32)
        .margin_bottom(margin_bottom as i32)
        .margin_left(margin_left as i32)
        .margin_right(margin_right as i32)
        .x_label_area_size(x_area as i32)
        .y_label_area_size(y_area as i32)
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(err)?;

    let x_fmt = |v: &f64| xt.label_at(*v);
    let y_fmt = |v: &f64| yt.label_at(*v);
    chart
        .configure_mesh()
        .x_desc(fig.x.label())
        .y_desc(fig.y.label())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(tick_style.clone())
        .axis_desc_style(desc_style.clone())
        .bold_line_style(RGBColor(222, 222, 222).stroke_width(1))
        .light_line_style(RGBColor(242, 242, 242).stroke_width(1))
        .axis_style(BLACK.stroke_width(1))
        .set_all_tick_mark_size(tick_len as i32)
        .draw()
        .map_err(err)?;

    // Absolute-pixel drawing area restricted to the plotting rectangle.
    let plot = chart.plotting_area();
    let screen = plot.use_screen_coord();
    let (p0, p1) = (
        plot.map_coordinate(&(xr.0, yr.0)),
        plot.map_coordinate(&(xr.1, yr.1)),
    );
    let pm = PixelMap {
        xr,
        yr,
        px: (f64::from(p0.0), f64::from(p1.0)),
        py: (f64::from(p0.1), f64::from(p1.1)),
    };
    let (rx, ry) = plot.get_pixel_range();

    // Reference lines (below the data).
    let grey = RGBColor(90, 90, 90);
    let note_style = text_style(f.note).color(&grey);
    for r in &fig.ref_lines {
        let (scale, range) = match r.orientation {
            Orientation::Vertical => (fig.x.scale, xr),
            Orientation::Horizontal => (fig.y.scale, yr),
        };
        let Some(v) = to_plot(scale, r.value) else {
            continue;
        };
        if v < range.0 || v > range.1 {
            continue;
        }
        let (a, b) = match r.orientation {
            Orientation::Vertical => ((v, yr.0), (v, yr.1)),
            Orientation::Horizontal => ((xr.0, v), (xr.1, v)),
        };
        let (pa, pb) = (pm.map(a), pm.map(b));
        draw_polyline(
            &screen,
            &[pa, pb],
            Dash::Dotted,
            grey.stroke_width(line_width(k)),
            k,
        )?;
        if !r.label.is_empty() {
            let (pos, anchor) = match r.orientation {
                Orientation::Vertical => {
                    // Right of the line, unless that would leave the plot.
                    let w = f64::from(
                        screen
                            .estimate_text_size(&r.label, &note_style)
                            .map_err(err)?
                            .0,
                    );
                    if pb.0 + 6.0 * k + w < f64::from(rx.end) {
                        (
                            (pb.0 + 6.0 * k, pb.1 + 6.0 * k),
                            Pos::new(HPos::Left, VPos::Top),
                        )
                    } else {
                        (
                            (pb.0 - 6.0 * k, pb.1 + 6.0 * k),
                            Pos::new(HPos::Right, VPos::Top),
                        )
                    }
                }
                Orientation::Horizontal => (
                    (pb.0 - 8.0 * k, pb.1 - 4.0 * k),
                    Pos::new(HPos::Right, VPos::Bottom),
                ),
            };
            draw_text_abs(&screen, &r.label, &note_style.pos(anchor), round(pos))?;
        }
    }

    // Series.
    for p in &prepared {
        let col = colour(p.src.colour);
        if p.src.kind != SeriesKind::Points {
            for line in &p.lines {
                for piece in clip_polyline(line, xr, yr) {
                    let px: Vec<(f64, f64)> = piece.iter().map(|&q| pm.map(q)).collect();
                    draw_polyline(&screen, &px, p.src.dash, col.stroke_width(line_width(k)), k)?;
                }
            }
        }
        if p.src.kind != SeriesKind::Line {
            let eps_x = 1e-9 * (xr.1 - xr.0);
            let eps_y = 1e-9 * (yr.1 - yr.0);
            for &q in &p.points {
                if q.0 >= xr.0 - eps_x
                    && q.0 <= xr.1 + eps_x
                    && q.1 >= yr.0 - eps_y
                    && q.1 <= yr.1 + eps_y
                {
                    draw_marker(&screen, p.src.marker, round(pm.map(q)), col, k)?;
                }
            }
        }
    }

    // Frame on all four sides (plotters draws only the left and bottom axis lines).
    screen
        .draw(&Rectangle::new(
            [(rx.start, ry.start), (rx.end - 1, ry.end - 1)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;

    // Legend.
    if let Some(corner) = corner {
        let (x0, y0) = match corner {
            Corner::UpperLeft => (
                f64::from(rx.start) + lb.inset,
                f64::from(ry.start) + lb.inset,
            ),
            Corner::UpperRight => (
                f64::from(rx.end) - lb.inset - lb.w,
                f64::from(ry.start) + lb.inset,
            ),
            Corner::LowerLeft => (
                f64::from(rx.start) + lb.inset,
                f64::from(ry.end) - lb.inset - lb.h,
            ),
            Corner::LowerRight => (
                f64::from(rx.end) - lb.inset - lb.w,
                f64::from(ry.end) - lb.inset - lb.h,
            ),
            Corner::Outside => (f64::from(rx.end) + lb.inset, f64::from(ry.start)),
        };
        if corner == Corner::Outside {
            // Outside the plotting rectangle: draw on the cell, whose coordinates are relative.
            let base = area.get_base_pixel();
            let origin = (x0 - f64::from(base.0), y0 - f64::from(base.1));
            draw_legend(&area, &entries, origin, lb, &legend_style, k)?;
        } else {
            draw_legend(&screen, &entries, (x0, y0), lb, &legend_style, k)?;
        }
    }
    Ok(())
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Option<&Series>)],
    (x0, y0): (f64, f64),
    lb: LegendBox,
    style: &TextStyle<'_>,
    k: f64,
) -> DrawResult<()> {
    let corner_a = round((x0, y0));
    let corner_b = round((x0 + lb.w, y0 + lb.h));
    area.draw(&Rectangle::new(
        [corner_a, corner_b],
        WHITE.mix(0.92).filled(),
    ))
    .map_err(err)?;
    area.draw(&Rectangle::new(
        [corner_a, corner_b],
        RGBColor(150, 150, 150).stroke_width(1),
    ))
    .map_err(err)?;
    let label_style = style.pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (name, series)) in entries.iter().enumerate() {
        let cy = y0 + lb.pad * 0.8 + lb.row_h * (i as f64 + 0.5);
        let sx0 = x0 + lb.pad;
        let sx1 = sx0 + lb.sample_w;
        if let Some(s) = series {
            let col = colour(s.colour);
            if s.kind != SeriesKind::Points {
                draw_polyline(
                    area,
                    &[(sx0, cy), (sx1, cy)],
                    s.dash,
                    col.stroke_width(line_width(k)),
                    k,
                )?;
            }
            if s.kind != SeriesKind::Line {
                draw_marker(area, s.marker, round(((sx0 + sx1) / 2.0, cy)), col, k)?;
            }
        }
        draw_text_abs(area, name, &label_style, round((sx1 + 10.0 * k, cy)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_splits_and_trims() {
        let pieces = clip_polyline(
            &[(-1.0, 0.5), (0.5, 0.5), (2.0, 0.5)],
            (0.0, 1.0),
            (0.0, 1.0),
        );
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
        let pieces = clip_polyline(
            &[(0.5, 0.5), (0.5, 2.0), (0.6, 0.5)],
            (0.0, 1.0),
            (0.0, 1.0),
        );
        assert_eq!(pieces.len(), 2);
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
    }

    #[test]
    fn dashes_cover_the_pattern() {
        let d = dash_polyline(&[(0.0, 0.0), (100.0, 0.0)], &[10.0, 5.0]);
        assert_eq!(d.len(), 7);
        assert_eq!(d[0], vec![(0.0, 0.0), (10.0, 0.0)]);
        assert_eq!(d[1], vec![(15.0, 0.0), (25.0, 0.0)]);
    }

    fn legend_corner(fig: &Figure) -> (Corner, (f64, f64)) {
        let prepared = prepare(fig);
        let xr = (0.0, 1.0);
        let mut yr = (0.0, 1.0);
        let lb = LegendBox {
            w: 200.0,
            h: 100.0,
            row_h: 25.0,
            sample_w: 40.0,
            pad: 10.0,
            inset: 12.0,
        };
        let c = place_legend(fig, &prepared, xr, &mut yr, lb, (800.0, 550.0));
        (c, yr)
    }

    #[test]
    fn legend_avoids_data() {
        let x: Vec<f64> = (0..=100).map(|i| f64::from(i) / 100.0).collect();
        let base = Figure::new(
            "",
            crate::Axis::linear("x", ""),
            crate::Axis::linear("y", ""),
        );
        // Rising diagonal: upper right is taken, upper left is free.
        let fig = base
            .clone()
            .with_series(Series::line("up", x.clone(), x.clone()));
        assert_eq!(legend_corner(&fig), (Corner::UpperLeft, (0.0, 1.0)));
        // Falling diagonal: upper right is free.
        let down: Vec<f64> = x.iter().map(|v| 1.0 - v).collect();
        let fig = base
            .clone()
            .with_series(Series::line("down", x.clone(), down));
        assert_eq!(legend_corner(&fig).0, Corner::UpperRight);
        // A line along the top: a lower corner is free, nothing is rescaled.
        let fig = base
            .clone()
            .with_series(Series::line("top", x.clone(), vec![1.0; x.len()]));
        assert_eq!(legend_corner(&fig), (Corner::LowerRight, (0.0, 1.0)));
        // Lines along top and bottom: every corner is covered, so the y range grows upwards
        // until the legend fits above the data.
        let fig = fig.with_series(Series::line("bottom", x.clone(), vec![0.0; x.len()]));
        let (c, yr) = legend_corner(&fig);
        assert_eq!(c, Corner::UpperRight);
        assert!(yr.0 == 0.0 && yr.1 > 1.2, "{yr:?}");
        // With an explicit y range nothing is rescaled.
        let mut fixed = fig.clone();
        fixed.y.range = Some((0.0, 1.0));
        let (_, yr) = legend_corner(&fixed);
        assert_eq!(yr, (0.0, 1.0));
    }

    #[test]
    fn auto_range_pads_and_handles_degenerate_data() {
        assert_eq!(
            axis_range(Scale::Linear, None, [0.0, 10.0].into_iter(), 0.1),
            (-1.0, 11.0)
        );
        assert_eq!(
            axis_range(Scale::Linear, None, std::iter::empty(), 0.1),
            (0.0, 1.0)
        );
        let (lo, hi) = axis_range(Scale::Linear, None, [3.0].into_iter(), 0.0);
        assert!(lo < 3.0 && hi > 3.0);
        assert_eq!(
            axis_range(Scale::Log10, Some((1.0, 100.0)), std::iter::empty(), 0.1),
            (0.0, 2.0)
        );
    }
}
