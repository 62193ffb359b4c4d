//! Plot space: data mapped through each axis' scale (log10 on logarithmic axes), the axis
//! ranges fitted to it, and the plotters coordinate that draws those ranges with our own ticks.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;

use crate::model::{Figure, Scale, Series};
use crate::ticks::Ticks;

/// A linear `f64` coordinate in plot space whose ticks (major = labelled, minor = faint grid)
/// are given explicitly.
pub(super) struct TickedRange {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) major: Vec<f64>,
    pub(super) minor: Vec<f64>,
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

/// A series transformed to plot space: polylines (split at non-finite points) and points.
pub(super) struct Prepared<'a> {
    pub(super) src: &'a Series,
    pub(super) lines: Vec<Vec<(f64, f64)>>,
    pub(super) points: Vec<(f64, f64)>,
}

pub(super) fn to_plot(scale: Scale, v: f64) -> Option<f64> {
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

pub(super) fn prepare(fig: &Figure) -> Vec<Prepared<'_>> {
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
pub(super) fn axis_range(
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
pub(super) fn snap_to_ticks(r: (f64, f64), t: &Ticks) -> (f64, f64) {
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

#[cfg(test)]
mod tests {
    use super::*;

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
