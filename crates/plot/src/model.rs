//! The figure description: plain data, no drawing.

use crate::error::{AxisId, DataError};

/// Colour-blind-safe palette (Okabe & Ito 2008), as sRGB triples, ordered for contrast on white.
///
/// Series pick a colour by index (`Series::colour`), wrapping around. Yellow is last because it
/// is faint on white.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (86, 180, 233),  // sky blue
    (230, 159, 0),   // orange
    (0, 0, 0),       // black
    (240, 228, 66),  // yellow
];

/// Default image size in pixels (width, height) of a single figure.
pub const DEFAULT_SIZE: (u32, u32) = (1000, 700);

/// How an axis maps values to positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear mapping.
    #[default]
    Linear,
    /// Base-10 logarithmic mapping; every plotted value must be positive.
    Log10,
}

/// One axis: label, unit, scale and optional explicit range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Quantity name, e.g. `"T"` or `"normalised force F/W"`.
    pub quantity: String,
    /// Unit, e.g. `"ms"`; empty for a dimensionless quantity (then no unit is printed).
    pub unit: String,
    /// Linear or logarithmic.
    pub scale: Scale,
    /// Explicit `(lo, hi)` in data units; `None` fits the data (with a small margin).
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis for `quantity` in `unit` (empty unit: dimensionless).
    pub fn linear(quantity: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            quantity: quantity.into(),
            unit: unit.into(),
            scale: Scale::Linear,
            range: None,
        }
    }

    /// A base-10 logarithmic axis for `quantity` in `unit` (empty unit: dimensionless).
    pub fn log10(quantity: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            quantity: quantity.into(),
            unit: unit.into(),
            scale: Scale::Log10,
            range: None,
        }
    }

    /// The same axis with the explicit range `lo..hi` (data units).
    #[must_use]
    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    /// The label as printed: `"quantity (unit)"`, or just the quantity if the unit is empty.
    pub fn label(&self) -> String {
        if self.unit.is_empty() {
            self.quantity.clone()
        } else {
            format!("{} ({})", self.quantity, self.unit)
        }
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesKind {
    /// A polyline through the points (NaN/inf points break the line).
    #[default]
    Line,
    /// Markers only.
    Points,
    /// A polyline with a marker at every point.
    LinePoints,
    /// A filled bar from zero (or the bottom of the plot) to each point, [`Series::bar_width`]
    /// wide in data units (set the axes' ranges: they are not widened to show the bars' width).
    Bars,
}

/// Marker shape, so that classes stay distinguishable in greyscale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Marker {
    /// Filled circle.
    #[default]
    Circle,
    /// Filled upward triangle.
    Triangle,
    /// Filled square.
    Square,
    /// Diagonal cross (×).
    Cross,
}

impl Marker {
    /// The four shapes in the order builders assign them.
    pub const ALL: [Marker; 4] = [
        Marker::Circle,
        Marker::Triangle,
        Marker::Square,
        Marker::Cross,
    ];

    /// The `i`-th shape, wrapping around.
    pub fn nth(i: usize) -> Self {
        Self::ALL[i % Self::ALL.len()]
    }
}

/// Line pattern, so that curves stay distinguishable in greyscale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    /// Continuous line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Dots.
    Dotted,
    /// Alternating dash and dot.
    DashDot,
}

impl Dash {
    /// The four patterns in the order builders assign them.
    pub const ALL: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::DashDot, Dash::Dotted];

    /// The `i`-th pattern, wrapping around.
    pub fn nth(i: usize) -> Self {
        Self::ALL[i % Self::ALL.len()]
    }
}

/// One data series: name (legend entry), drawing style and the (x, y) values in data units.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; an empty name keeps the series out of the legend.
    pub name: String,
    /// Line, points or both.
    pub kind: SeriesKind,
    /// Index into [`PALETTE`] (wraps around).
    pub colour: usize,
    /// Marker shape for `Points` and `LinePoints`.
    pub marker: Marker,
    /// Line pattern for `Line` and `LinePoints`.
    pub dash: Dash,
    /// Marker size relative to the default (1): smaller markers keep a dense grid of points
    /// apart. The legend draws the marker at its default size.
    pub marker_scale: f64,
    /// Width of each bar of a `Bars` series, in data units of x (linear axis).
    pub bar_width: f64,
    /// Abscissae (data units). Non-finite entries are skipped.
    pub x: Vec<f64>,
    /// Ordinates (data units), same length as `x`. Non-finite entries are skipped.
    pub y: Vec<f64>,
}

impl Series {
    /// A solid line series in colour 0.
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            kind: SeriesKind::Line,
            colour: 0,
            marker: Marker::Circle,
            dash: Dash::Solid,
            marker_scale: 1.0,
            bar_width: 0.8,
            x,
            y,
        }
    }

    /// A bar series (colour 0), bars `width` wide in data units of x.
    pub fn bars(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>, width: f64) -> Self {
        Self {
            kind: SeriesKind::Bars,
            bar_width: width,
            ..Self::line(name, x, y)
        }
    }

    /// A marker-only series (circles, colour 0).
    pub fn points(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            kind: SeriesKind::Points,
            ..Self::line(name, x, y)
        }
    }

    /// A line with markers (circles, colour 0).
    pub fn line_points(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            kind: SeriesKind::LinePoints,
            ..Self::line(name, x, y)
        }
    }

    /// The same series with palette colour `index`.
    #[must_use]
    pub fn with_colour(mut self, index: usize) -> Self {
        self.colour = index;
        self
    }

    /// The same series with marker `marker`.
    #[must_use]
    pub fn with_marker(mut self, marker: Marker) -> Self {
        self.marker = marker;
        self
    }

    /// The same series with line pattern `dash`.
    #[must_use]
    pub fn with_dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }

    /// The same series with markers `scale` times the default size (finite and > 0; others
    /// keep the default).
    #[must_use]
    pub fn with_marker_scale(mut self, scale: f64) -> Self {
        if scale.is_finite() && scale > 0.0 {
            self.marker_scale = scale;
        }
        self
    }
}

/// Orientation of a reference line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// A vertical line at a given x.
    Vertical,
    /// A horizontal line at a given y.
    Horizontal,
}

/// A dotted grey reference line across the whole plot (e.g. θ = π/2 in Fig. 7), with a label.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    /// Vertical (at x = value) or horizontal (at y = value).
    pub orientation: Orientation,
    /// Position in data units.
    pub value: f64,
    /// Text written next to the line (may be empty).
    pub label: String,
}

/// Where the legend box goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The inside corner covering the least data; with an automatic y range the range is
    /// extended so that the legend covers no data at all.
    #[default]
    Auto,
    /// Inside, top left.
    UpperLeft,
    /// Inside, top right.
    UpperRight,
    /// Inside, bottom left.
    LowerLeft,
    /// Inside, bottom right.
    LowerRight,
    /// To the right of the plot, outside the axes (the plot gets narrower).
    Outside,
    /// No legend.
    Hidden,
}

/// A single 2-D figure: title, two axes, series, reference lines, legend placement and pixel size.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title printed above the plot (may be empty).
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Data series, drawn in order (later on top).
    pub series: Vec<Series>,
    /// Reference lines, drawn below the series.
    pub ref_lines: Vec<RefLine>,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Image size in pixels (width, height); in a [`Panels`] layout this is the cell size.
    pub size: (u32, u32),
}

impl Figure {
    /// An empty figure of [`DEFAULT_SIZE`] with automatic legend placement.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            ref_lines: Vec::new(),
            legend: LegendPosition::Auto,
            size: DEFAULT_SIZE,
        }
    }

    /// Add a series (builder style).
    #[must_use]
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Add a series in place.
    pub fn push(&mut self, series: Series) -> &mut Self {
        self.series.push(series);
        self
    }

    /// Add a reference line (builder style).
    #[must_use]
    pub fn with_ref_line(
        mut self,
        orientation: Orientation,
        value: f64,
        label: impl Into<String>,
    ) -> Self {
        self.ref_lines.push(RefLine {
            orientation,
            value,
            label: label.into(),
        });
        self
    }

    /// Set the legend placement (builder style).
    #[must_use]
    pub fn with_legend(mut self, legend: LegendPosition) -> Self {
        self.legend = legend;
        self
    }

    /// Set the image size in pixels (builder style).
    #[must_use]
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// Check that the figure can be drawn: equal x/y lengths, positive values on log axes,
    /// sensible explicit ranges and size. NaN/inf values are allowed (they are skipped).
    pub fn validate(&self) -> Result<(), DataError> {
        check_size(self.size)?;
        for (axis, id) in [(&self.x, AxisId::X), (&self.y, AxisId::Y)] {
            if let Some((lo, hi)) = axis.range {
                let bad = |reason| DataError::InvalidRange {
                    axis: id,
                    lo,
                    hi,
                    reason,
                };
                if !lo.is_finite() || !hi.is_finite() {
                    return Err(bad("ends must be finite"));
                }
                if lo >= hi {
                    return Err(bad("lower end must be below upper end"));
                }
                if axis.scale == Scale::Log10 && lo <= 0.0 {
                    return Err(bad("a logarithmic axis needs a positive range"));
                }
            }
        }
        for s in &self.series {
            if s.x.len() != s.y.len() {
                return Err(DataError::LengthMismatch {
                    series: s.name.clone(),
                    x_len: s.x.len(),
                    y_len: s.y.len(),
                });
            }
            for (axis, id, values) in [(&self.x, AxisId::X, &s.x), (&self.y, AxisId::Y, &s.y)] {
                if axis.scale == Scale::Log10 {
                    if let Some(&value) = values.iter().find(|v| v.is_finite() && **v <= 0.0) {
                        return Err(DataError::NonPositiveOnLogAxis {
                            series: s.name.clone(),
                            axis: id,
                            value,
                        });
                    }
                }
            }
        }
        for r in &self.ref_lines {
            let (axis, id) = match r.orientation {
                Orientation::Vertical => (&self.x, AxisId::X),
                Orientation::Horizontal => (&self.y, AxisId::Y),
            };
            if axis.scale == Scale::Log10 && r.value.is_finite() && r.value <= 0.0 {
                return Err(DataError::NonPositiveOnLogAxis {
                    series: format!("reference line {}", r.label),
                    axis: id,
                    value: r.value,
                });
            }
        }
        Ok(())
    }
}

/// Several figures drawn as panels of one image, row by row (e.g. Fig. 11's four panels).
#[derive(Debug, Clone, PartialEq)]
pub struct Panels {
    /// Number of panel rows.
    pub rows: usize,
    /// Number of panel columns.
    pub cols: usize,
    /// The panels, filled row by row; at most `rows * cols`. Each panel's `size` is its cell
    /// size; the image is `cols × max width` by `rows × max height`.
    pub figures: Vec<Figure>,
}

impl Panels {
    /// Check the layout and every panel (see [`Figure::validate`]).
    pub fn validate(&self) -> Result<(), DataError> {
        validate_layout(self.rows, self.cols, &self.figures)
    }

    /// Size of one cell: the largest panel width and height.
    pub fn cell_size(&self) -> (u32, u32) {
        cell_size(&self.figures)
    }
}

/// The figures to draw in one image: one figure (1×1) or a grid of panels.
pub(crate) struct Layout<'a> {
    pub rows: usize,
    pub cols: usize,
    pub figures: &'a [Figure],
}

impl Layout<'_> {
    pub fn validate(&self) -> Result<(), DataError> {
        validate_layout(self.rows, self.cols, self.figures)
    }

    /// Pixel size of the whole image.
    pub fn size(&self) -> (u32, u32) {
        let (w, h) = cell_size(self.figures);
        (w * self.cols as u32, h * self.rows as u32)
    }
}

pub(crate) fn cell_size(figures: &[Figure]) -> (u32, u32) {
    let w = figures
        .iter()
        .map(|f| f.size.0)
        .max()
        .unwrap_or(DEFAULT_SIZE.0);
    let h = figures
        .iter()
        .map(|f| f.size.1)
        .max()
        .unwrap_or(DEFAULT_SIZE.1);
    (w, h)
}

pub(crate) fn validate_layout(
    rows: usize,
    cols: usize,
    figures: &[Figure],
) -> Result<(), DataError> {
    let cells = rows.checked_mul(cols).unwrap_or(0);
    if cells == 0 || figures.len() > cells {
        return Err(DataError::BadLayout {
            rows,
            cols,
            figures: figures.len(),
        });
    }
    let (w, h) = cell_size(figures);
    let total = |n: usize, px: u32| {
        u32::try_from(n)
            .ok()
            .and_then(|n| n.checked_mul(px))
            .unwrap_or(u32::MAX)
    };
    check_size((total(cols, w), total(rows, h)))?;
    figures.iter().try_for_each(Figure::validate)
}

fn check_size((width, height): (u32, u32)) -> Result<(), DataError> {
    let pixels = u64::from(width) * u64::from(height);
    if !(300..=10_000).contains(&width) || !(220..=10_000).contains(&height) || pixels > 40_000_000
    {
        return Err(DataError::BadSize { width, height });
    }
    Ok(())
}

/// The two files written by `write`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The SVG file (`stem.svg`).
    pub svg: std::path::PathBuf,
    /// The PNG file (`stem.png`).
    pub png: std::path::PathBuf,
}
