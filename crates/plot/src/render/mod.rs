//! Drawing a validated figure onto any plotters backend.
//!
//! All geometry is done in "plot space" (data for linear axes, log10(data) for logarithmic
//! ones) on plain `f64` coordinates with hand-picked ticks, so both axis types share one code
//! path. Lines are clipped to the plot rectangle here (plotters only clamps points, which would
//! smear out-of-range segments along the frame).
//!
//! Bottom up: `lines` clips and dashes polylines, `space` maps data to plot space and fits the
//! ranges, `draw` has the pixel primitives, `legend` lays out and places the legend; this module
//! lays out one figure and draws it.

mod draw;
mod legend;
mod lines;
mod space;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::model::{Dash, Figure, Layout, Orientation, Scale, SeriesKind};
use crate::ticks::{self, Ticks};
use draw::{
    DrawResult, Fonts, Measure, PixelMap, colour, draw_marker, draw_polyline, draw_text_abs, err,
    line_width, round, text_style,
};
use legend::{Corner, Legend, place_legend};
use lines::clip_polyline;
use space::{Prepared, TickedRange, axis_range, prepare, snap_to_ticks, to_plot};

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

/// The text styles of a figure's ticks, axis descriptions and legend.
struct Styles {
    tick: TextStyle<'static>,
    desc: TextStyle<'static>,
    legend: TextStyle<'static>,
}

/// Where everything of one figure goes: plot-space ranges and their ticks, margins and label
/// areas (pixels), and the legend with its corner (`None`: no legend).
struct Frame<'a> {
    xr: (f64, f64),
    yr: (f64, f64),
    xt: Ticks,
    yt: Ticks,
    tick_len: f64,
    margin_top: f64,
    margin_bottom: f64,
    margin_left: f64,
    margin_right: f64,
    x_area: f64,
    y_area: f64,
    legend: Legend<'a>,
    corner: Option<Corner>,
}

/// Draw one figure into `area` (which already has a white background).
fn draw_figure<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult<()> {
    let f = Fonts::for_size(area.dim_in_pixel());
    let k = f.k;
    let styles = Styles {
        tick: text_style(f.tick),
        desc: text_style(f.desc),
        legend: text_style(f.legend),
    };
    let area = draw_title(area, fig, &f)?;
    let prepared = prepare(fig);
    let frame = fit(&area, fig, &prepared, &styles, k)?;
    let (xr, yr) = (frame.xr, frame.yr);
    let chart = build_chart(&area, fig, &frame, &styles)?;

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

    draw_ref_lines(&screen, fig, &pm, rx.end, &f)?;
    draw_series(&screen, &prepared, &pm, k)?;

    // Frame on all four sides (plotters draws only the left and bottom axis lines).
    screen
        .draw(&Rectangle::new(
            [(rx.start, ry.start), (rx.end - 1, ry.end - 1)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;

    if let Some(corner) = frame.corner {
        let Legend { entries, lb, .. } = &frame.legend;
        let (x0, y0) = legend::origin(corner, *lb, &rx, &ry);
        if corner == Corner::Outside {
            // Outside the plotting rectangle: draw on the cell, whose coordinates are relative.
            let base = area.get_base_pixel();
            let origin = (x0 - f64::from(base.0), y0 - f64::from(base.1));
            legend::draw_legend(&area, entries, origin, *lb, &styles.legend, k)?;
        } else {
            legend::draw_legend(&screen, entries, (x0, y0), *lb, &styles.legend, k)?;
        }
    }
    Ok(())
}

/// Draws the title, if any, across the top of `area`; returns the area below it.
fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    f: &Fonts,
) -> DrawResult<DrawingArea<DB, Shift>> {
    if fig.title.is_empty() {
        return Ok(area.clone());
    }
    let (aw, _) = area.dim_in_pixel();
    let style = text_style(f.title).pos(Pos::new(HPos::Center, VPos::Top));
    let (_, th) = area.estimate_text_size(&fig.title, &style).map_err(err)?;
    let pad = (10.0 * f.k).round() as i32;
    let (top, rest) = area.split_vertically(th as i32 + 2 * pad);
    top.draw_text(&fig.title, &style, (aw as i32 / 2, pad))
        .map_err(err)?;
    Ok(rest)
}

/// Plot-space ranges fitted to the data and the reference lines, with the relative x margin
/// they were given.
fn data_ranges(fig: &Figure, prepared: &[Prepared<'_>]) -> ((f64, f64), (f64, f64), f64) {
    let has_markers = fig.series.iter().any(|s| s.kind != SeriesKind::Line);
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
    let xr = axis_range(fig.x.scale, fig.x.range, xs, pad_x);
    let ys = prepared
        .iter()
        .flat_map(|p| p.points.iter().map(|q| q.1))
        .chain(
            fig.ref_lines
                .iter()
                .filter(|r| r.orientation == Orientation::Horizontal)
                .filter_map(|r| to_plot(fig.y.scale, r.value)),
        );
    let yr = axis_range(fig.y.scale, fig.y.range, ys, 0.05);
    (xr, yr, pad_x)
}

/// How many ticks a plot of a given size gets, and how wide its y labels make their area.
struct TickPlan<'a> {
    fig: &'a Figure,
    k: f64,
    plot_h: f64,
    tick_len: f64,
    desc_h: f64,
}

impl TickPlan<'_> {
    fn y_ticks(&self, yr: (f64, f64)) -> Ticks {
        let target = ((self.plot_h / (100.0 * self.k)).round() as usize).clamp(3, 9);
        match self.fig.y.scale {
            Scale::Linear => ticks::linear(yr.0, yr.1, target),
            Scale::Log10 => ticks::log10(yr.0, yr.1, target),
        }
    }

    fn x_ticks(&self, xr: (f64, f64), w: f64) -> Ticks {
        let target = ((w / (120.0 * self.k)).round() as usize).clamp(3, 10);
        match self.fig.x.scale {
            Scale::Linear => ticks::linear(xr.0, xr.1, target),
            Scale::Log10 => ticks::log10(xr.0, xr.1, target),
        }
    }

    /// The right margin and the x ticks for a plot `left` px wide before that margin: room for
    /// an outside legend (`outside_w`), widened until the last x label fits inside the image.
    fn right_margin<DB: DrawingBackend>(
        &self,
        xr: (f64, f64),
        left: f64,
        outside_w: f64,
        measure: &Measure<'_, DB>,
        style: &TextStyle<'_>,
    ) -> DrawResult<(f64, Ticks)> {
        let k = self.k;
        let mut margin_right = (30.0 * k).round() + outside_w;
        let mut xt = self.x_ticks(xr, left - margin_right);
        if let (Some(&last), Some(label)) = (xt.major.last(), xt.labels.last()) {
            let plot_w = left - margin_right;
            let from_right = (xr.1 - last) / (xr.1 - xr.0) * plot_w;
            let need = measure.width(style, label)? / 2.0 + 6.0 * k - from_right;
            if need > margin_right - outside_w {
                margin_right = need.ceil() + outside_w;
                xt = self.x_ticks(xr, left - margin_right);
            }
        }
        Ok((margin_right, xt))
    }

    fn y_area<DB: DrawingBackend>(
        &self,
        t: &Ticks,
        measure: &Measure<'_, DB>,
        style: &TextStyle<'_>,
    ) -> DrawResult<f64> {
        let mut w = 0.0f64;
        for l in &t.labels {
            w = w.max(measure.width(style, l)?);
        }
        Ok((6.0 * self.k + self.desc_h + 14.0 * self.k + w + 2.0 * self.tick_len).round())
    }
}

/// Lays out one figure in `area`: fits the ranges to the data, picks the ticks, sizes the label
/// areas and margins, and places the legend (which may grow an automatic y range).
fn fit<'a, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &'a Figure,
    prepared: &[Prepared<'_>],
    styles: &Styles,
    k: f64,
) -> DrawResult<Frame<'a>> {
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah) = (f64::from(aw), f64::from(ah));
    let measure = Measure(area);
    let (mut xr, mut yr, pad_x) = data_ranges(fig, prepared);

    // Vertical layout (pixels).
    let tick_len = (6.0 * k).round();
    let margin_top = (14.0 * k).round();
    let margin_bottom = (6.0 * k).round();
    let margin_left = (6.0 * k).round();
    let tick_h = measure.height(&styles.tick, "0123456789")?;
    let desc_h = measure.height(&styles.desc, "Tθ(")?;
    let x_area = 2.0 * tick_len + tick_h + 14.0 * k + desc_h + 4.0 * k;
    let plot_h = ah - margin_top - margin_bottom - x_area;

    let legend = legend::layout(fig, &measure, &styles.legend, k, plot_h, aw)?;
    let lb = legend.lb;
    let plan = TickPlan {
        fig,
        k,
        plot_h,
        tick_len,
        desc_h,
    };
    let guess_y_area = plan.y_area(&plan.y_ticks(yr), &measure, &styles.tick)?;
    let guess_plot_w = aw - margin_left - guess_y_area - 30.0 * k;
    if pad_x == 0.0 && fig.x.range.is_none() && fig.x.scale == Scale::Linear {
        xr = snap_to_ticks(xr, &plan.x_ticks(xr, guess_plot_w));
    }
    let corner = if legend.shown {
        Some(place_legend(
            fig,
            prepared,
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
    let yt = plan.y_ticks(yr);
    let y_area = plan.y_area(&yt, &measure, &styles.tick)?;
    let outside_w = if corner == Some(Corner::Outside) {
        lb.w + 2.0 * lb.inset
    } else {
        0.0
    };

    let left = aw - margin_left - y_area;
    let (margin_right, xt) = plan.right_margin(xr, left, outside_w, &measure, &styles.tick)?;

    let plot_w = left - margin_right;
    if plot_w < 40.0 || plot_h < 40.0 {
        return Err(format!(
            "a {aw}×{ah} px cell leaves no room for the plot after titles, labels and legend"
        ));
    }
    Ok(Frame {
        xr,
        yr,
        xt,
        yt,
        tick_len,
        margin_top,
        margin_bottom,
        margin_left,
        margin_right,
        x_area,
        y_area,
        legend,
        corner,
    })
}

/// The chart on `area` with the frame's margins and ticks; its grid, axes and labels drawn.
fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    fig: &Figure,
    frame: &Frame<'_>,
    styles: &Styles,
) -> DrawResult<ChartContext<'a, DB, Cartesian2d<TickedRange, TickedRange>>> {
    let x_spec = TickedRange {
        lo: frame.xr.0,
        hi: frame.xr.1,
        major: frame.xt.major.clone(),
        minor: frame.xt.minor.clone(),
    };
    let y_spec = TickedRange {
        lo: frame.yr.0,
        hi: frame.yr.1,
        major: frame.yt.major.clone(),
        minor: frame.yt.minor.clone(),
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(frame.margin_top as i32)
        .margin_bottom(frame.margin_bottom as i32)
        .margin_left(frame.margin_left as i32)
        .margin_right(frame.margin_right as i32)
        .x_label_area_size(frame.x_area as i32)
        .y_label_area_size(frame.y_area as i32)
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(err)?;

    let x_fmt = |v: &f64| frame.xt.label_at(*v);
    let y_fmt = |v: &f64| frame.yt.label_at(*v);
    chart
        .configure_mesh()
        .x_desc(fig.x.label())
        .y_desc(fig.y.label())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(styles.tick.clone())
        .axis_desc_style(styles.desc.clone())
        .bold_line_style(RGBColor(222, 222, 222).stroke_width(1))
        .light_line_style(RGBColor(242, 242, 242).stroke_width(1))
        .axis_style(BLACK.stroke_width(1))
        .set_all_tick_mark_size(frame.tick_len as i32)
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// Reference lines (dotted, grey, below the data), each with its label; `right` is the right
/// edge of the plotting rectangle, which a label must not cross.
fn draw_ref_lines<DB: DrawingBackend>(
    screen: &DrawingArea<DB, Shift>,
    fig: &Figure,
    pm: &PixelMap,
    right: i32,
    f: &Fonts,
) -> DrawResult<()> {
    let (xr, yr, k) = (pm.xr, pm.yr, f.k);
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
            screen,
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
                    if pb.0 + 6.0 * k + w < f64::from(right) {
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
            draw_text_abs(screen, &r.label, &note_style.pos(anchor), round(pos))?;
        }
    }
    Ok(())
}

/// A bar series: a filled rectangle from zero (or the plot's bottom) to each point, clipped.
fn draw_bars<DB: DrawingBackend>(
    screen: &DrawingArea<DB, Shift>,
    p: &Prepared<'_>,
    pm: &PixelMap,
    col: RGBColor,
) -> DrawResult<()> {
    let (xr, yr) = (pm.xr, pm.yr);
    let half = 0.5 * p.src.bar_width;
    let base = 0.0f64.clamp(yr.0, yr.1);
    for &(x, y) in &p.points {
        let (x0, x1) = ((x - half).max(xr.0), (x + half).min(xr.1));
        let top = y.clamp(yr.0, yr.1);
        if x1 <= x0 || top == base {
            continue;
        }
        let (a, b) = (round(pm.map((x0, base))), round(pm.map((x1, top))));
        screen
            .draw(&Rectangle::new([a, b], col.filled()))
            .map_err(err)?;
    }
    Ok(())
}

/// The series' lines (clipped to the plot) and markers (those inside it).
fn draw_series<DB: DrawingBackend>(
    screen: &DrawingArea<DB, Shift>,
    prepared: &[Prepared<'_>],
    pm: &PixelMap,
    k: f64,
) -> DrawResult<()> {
    let (xr, yr) = (pm.xr, pm.yr);
    for p in prepared {
        let col = colour(p.src.colour);
        if p.src.kind == SeriesKind::Bars {
            draw_bars(screen, p, pm, col)?;
            continue;
        }
        if p.src.kind != SeriesKind::Points {
            for line in &p.lines {
                for piece in clip_polyline(line, xr, yr) {
                    let px: Vec<(f64, f64)> = piece.iter().map(|&q| pm.map(q)).collect();
                    draw_polyline(screen, &px, p.src.dash, col.stroke_width(line_width(k)), k)?;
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
                    draw_marker(
                        screen,
                        p.src.marker,
                        round(pm.map(q)),
                        col,
                        k * p.src.marker_scale,
                    )?;
                }
            }
        }
    }
    Ok(())
}
