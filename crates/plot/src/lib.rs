//! Publication plots for the entrain studies: plain data in, SVG + PNG files out.
//!
//! This crate knows nothing about the physics crates. It takes [`Figure`]s (title, two axes with
//! units, linear or log10 scales, line/marker series, reference lines) or multi-panel [`Panels`]
//! and writes each as `stem.svg` and `stem.png`, atomically (drawn to `*.tmp`, then renamed).
//! The font (DejaVu Sans) is embedded and registered with plotters on first use, so rendering
//! never depends on system fonts. Colours come from a colour-blind-safe palette ([`PALETTE`]),
//! and marker shapes and dash patterns keep series apart in greyscale.
//!
//! Bad data never panics: NaN/inf points are skipped (they break lines), empty series are
//! allowed, and invalid input (e.g. a non-positive value on a log axis) is reported as a
//! [`PlotError`] naming the file and the series before anything is written.
//!
//! [`paper`] has builders for the figures of the paper (Figs. 4, 7, 9, 10, 11 and a
//! work–precision diagram).
//!
//! # Example
//!
//! ```
//! use entrain_plot::{Axis, Figure, Marker, Series};
//!
//! let t: Vec<f64> = (1..=20).map(f64::from).collect();
//! let v2: Vec<f64> = t.iter().map(|t| 400.0 / t).collect();
//! let fig = Figure::new("Threshold", Axis::linear("T", "ms"), Axis::log10("V²", "V²"))
//!     .with_series(Series::line("λ = 1", t.clone(), v2.clone()))
//!     .with_series(
//!         Series::points("observed", t, v2.iter().map(|v| v * 1.1).collect())
//!             .with_colour(1)
//!             .with_marker(Marker::Triangle),
//!     );
//! let stem = std::env::temp_dir().join("entrain-plot-doc-example");
//! let written = fig.write(&stem)?;
//! assert!(written.svg.exists() && written.png.exists());
//! # std::fs::remove_file(&written.svg).ok();
//! # std::fs::remove_file(&written.png).ok();
//! # Ok::<(), entrain_plot::PlotError>(())
//! ```

mod error;
mod font;
mod model;
mod output;
pub mod paper;
mod png;
mod render;
mod ticks;

pub use error::{AxisId, DataError, PlotError};
pub use model::{
    Axis, DEFAULT_SIZE, Dash, Figure, LegendPosition, Marker, Orientation, PALETTE, Panels,
    RefLine, Scale, Series, SeriesKind, Written,
};
pub use paper::{
    AngleUnit, Curve, EnergyPanel, fig4_threshold, fig7_phase, fig9_force_duration, fig10_impulse,
    fig11_energy, work_precision,
};
pub use png::PNG_SIGNATURE;
