//! The legend: its entries and box, the corner that covers no data (growing an automatic y range
//! when every corner is taken), and drawing it.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::draw::{
    DrawResult, Measure, colour, draw_marker, draw_polyline, draw_text_abs, err, line_width, round,
};
use super::space::Prepared;
use crate::model::{Figure, LegendPosition, Series, SeriesKind};

/// One row of the legend: the (possibly shortened) name, and the series whose line and marker
/// it shows (`None` for the "… n more" row).
pub(super) type Entry<'a> = (String, Option<&'a Series>);

/// Legend geometry in pixels.
#[derive(Debug, Clone, Copy)]
pub(super) struct LegendBox {
    pub(super) w: f64,
    pub(super) h: f64,
    pub(super) row_h: f64,
    pub(super) sample_w: f64,
    pub(super) pad: f64,
    pub(super) inset: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    Outside,
}

/// The corners inside the plot, in order of preference.
const CORNERS: [Corner; 4] = [
    Corner::UpperRight,
    Corner::UpperLeft,
    Corner::LowerRight,
    Corner::LowerLeft,
];

/// A figure's legend before it is placed.
pub(super) struct Legend<'a> {
    /// Whether it is drawn at all (not hidden, and some series has a name).
    pub(super) shown: bool,
    pub(super) entries: Vec<Entry<'a>>,
    pub(super) lb: LegendBox,
}

/// The legend's entries, shortened to fit: at most ~85 % of the plot height `plot_h` (then
/// "… n more") and names of at most half the cell width `cell_w` (then cut with "…").
pub(super) fn layout<'a, DB: DrawingBackend>(
    fig: &'a Figure,
    measure: &Measure<'_, DB>,
    style: &TextStyle<'_>,
    k: f64,
    plot_h: f64,
    cell_w: f64,
) -> DrawResult<Legend<'a>> {
    let named: Vec<&Series> = fig.series.iter().filter(|s| !s.name.is_empty()).collect();
    let shown = fig.legend != LegendPosition::Hidden && !named.is_empty();
    let row_h = (measure.height(style, "Tλθ")? * 1.45).round();
    let pad = (10.0 * k).round();
    let sample_w = (40.0 * k).round();
    let max_rows = (((0.85 * plot_h - 1.6 * pad) / row_h).floor() as usize).max(1);
    let mut entries: Vec<Entry<'a>> = Vec::new();
    for (i, s) in named.iter().enumerate() {
        if named.len() > max_rows && i + 1 == max_rows {
            entries.push((format!("… {} more", named.len() - i), None));
            break;
        }
        let mut name = s.name.clone();
        if measure.width(style, &name)? > 0.5 * cell_w {
            let mut chars: Vec<char> = s.name.chars().collect();
            while chars.len() > 1 {
                chars.pop();
                name = format!("{}…", chars.iter().collect::<String>().trim_end());
                if measure.width(style, &name)? <= 0.5 * cell_w {
                    break;
                }
            }
        }
        entries.push((name, Some(*s)));
    }
    let mut max_name = 0.0f64;
    for (name, _) in &entries {
        max_name = max_name.max(measure.width(style, name)?);
    }
    let lb = LegendBox {
        w: pad + sample_w + 10.0 * k + max_name + pad,
        h: pad * 0.8 * 2.0 + row_h * entries.len() as f64,
        row_h,
        sample_w,
        pad,
        inset: (12.0 * k).round(),
    };
    Ok(Legend { shown, entries, lb })
}

/// The corner the figure asks for, if it names one.
fn fixed_corner(position: LegendPosition) -> Option<Corner> {
    match position {
        LegendPosition::UpperLeft => Some(Corner::UpperLeft),
        LegendPosition::UpperRight => Some(Corner::UpperRight),
        LegendPosition::LowerLeft => Some(Corner::LowerLeft),
        LegendPosition::LowerRight => Some(Corner::LowerRight),
        LegendPosition::Outside => Some(Corner::Outside),
        LegendPosition::Auto | LegendPosition::Hidden => None,
    }
}

/// "Ink" samples in normalised plot coordinates (0..1, y up): every marker, and points along
/// every line dense enough that no stretch of it slips between them.
fn ink(prepared: &[Prepared<'_>], xr: (f64, f64), yr: (f64, f64)) -> Vec<(f64, f64)> {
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
    ink
}

fn upper(c: Corner) -> bool {
    matches!(c, Corner::UpperRight | Corner::UpperLeft)
}

/// The ink against a legend box of `fw` × `fh` (fractions of the plot).
struct Crowding {
    ink: Vec<(f64, f64)>,
    fw: f64,
    fh: f64,
}

impl Crowding {
    /// Whether `p` is in the vertical band of corner `c`.
    fn in_band(&self, c: Corner, p: &(f64, f64)) -> bool {
        match c {
            Corner::UpperRight | Corner::LowerRight => p.0 >= 1.0 - self.fw,
            _ => p.0 <= self.fw,
        }
    }

    /// Ink samples the box would cover in corner `c`.
    fn count(&self, c: Corner) -> usize {
        self.ink
            .iter()
            .filter(|p| {
                self.in_band(c, p)
                    && if upper(c) {
                        p.1 >= 1.0 - self.fh
                    } else {
                        p.1 <= self.fh
                    }
            })
            .count()
    }

    /// Shrink factor s (new span = old span / s) that clears corner `c`.
    fn shrink(&self, c: Corner) -> f64 {
        let band = self.ink.iter().filter(|p| self.in_band(c, p));
        if upper(c) {
            let top = band.map(|p| p.1).fold(0.0f64, f64::max);
            ((1.0 - self.fh) / top).min(1.0)
        } else {
            let bottom = band.map(|p| p.1).fold(1.0f64, f64::min);
            ((1.0 - self.fh) / (1.0 - bottom)).min(1.0)
        }
    }

    /// Grows the automatic y range `yr` away from the corner that needs the least of it, when
    /// the data keep at least 62 % of the height; else the legend goes outside.
    fn make_room(&self, yr: &mut (f64, f64)) -> Corner {
        let (best, s) = CORNERS.iter().map(|&c| (c, self.shrink(c))).fold(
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
        Corner::Outside
    }

    /// The least covered corner, or outside if every corner is crowded.
    fn least_covered(&self) -> Corner {
        let (best, n) = CORNERS.iter().map(|&c| (c, self.count(c))).fold(
            (Corner::UpperRight, usize::MAX),
            |acc, x| {
                if x.1 < acc.1 { x } else { acc }
            },
        );
        if n * 50 > self.ink.len().max(1) {
            Corner::Outside
        } else {
            best
        }
    }
}

/// Pick the legend corner; may extend the (automatic) y range so the legend covers no data.
pub(super) fn place_legend(
    fig: &Figure,
    prepared: &[Prepared<'_>],
    xr: (f64, f64),
    yr: &mut (f64, f64),
    lb: LegendBox,
    plot_px: (f64, f64),
) -> Corner {
    if let Some(c) = fixed_corner(fig.legend) {
        return c;
    }
    let ink = ink(prepared, xr, *yr);
    // Box fractions, with slack for marker size and line width.
    let slack = 8.0;
    let fw = (lb.w + lb.inset + slack) / plot_px.0;
    let fh = (lb.h + lb.inset + slack) / plot_px.1;
    if fw >= 0.9 || fh >= 0.9 {
        return Corner::Outside;
    }
    let crowding = Crowding { ink, fw, fh };
    if let Some(&c) = CORNERS.iter().find(|&&c| crowding.count(c) == 0) {
        return c;
    }
    if fig.y.range.is_none() {
        return crowding.make_room(yr);
    }
    // Explicit y range: nothing may be rescaled.
    crowding.least_covered()
}

/// Top-left corner (absolute pixels) of the legend box in `corner` of the plotting rectangle
/// `rx` × `ry`.
pub(super) fn origin(
    corner: Corner,
    lb: LegendBox,
    rx: &Range<i32>,
    ry: &Range<i32>,
) -> (f64, f64) {
    match corner {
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
    }
}

pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry<'_>],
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
            if s.kind == SeriesKind::Bars {
                let h = 5.0 * k;
                area.draw(&Rectangle::new(
                    [round((sx0, cy - h)), round((sx1, cy + h))],
                    col.filled(),
                ))
                .map_err(err)?;
            } else if s.kind != SeriesKind::Points {
                draw_polyline(
                    area,
                    &[(sx0, cy), (sx1, cy)],
                    s.dash,
                    col.stroke_width(line_width(k)),
                    k,
                )?;
            }
            if !matches!(s.kind, SeriesKind::Line | SeriesKind::Bars) {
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
    use crate::render::space::prepare;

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
}
