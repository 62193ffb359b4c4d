//! Polylines in plain coordinates: clipped to a rectangle (plotters only clamps points, which
//! would smear out-of-range segments along the frame) and cut into the dashes of a pattern.

use crate::model::Dash;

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
pub(super) fn clip_polyline(
    pts: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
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

/// Split a pixel-space polyline at its sharp corners (turning by more than 120°) and drop its
/// zero-length segments: a thick path is stroked with mitred joins, whose spike at a corner of
/// interior angle α reaches w / sin(α/2) past it — far out of the plot for a record's
/// up-and-down needles. Pieces meet end to end, so the line looks the same everywhere else.
pub(super) fn split_sharp_corners(pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![];
    let mut cur: Vec<(f64, f64)> = vec![];
    for &p in pts {
        if cur.last() == Some(&p) {
            continue;
        }
        if cur.len() >= 2 {
            let (a, b) = (cur[cur.len() - 2], cur[cur.len() - 1]);
            let (u, v) = ((b.0 - a.0, b.1 - a.1), (p.0 - b.0, p.1 - b.1));
            let dot = u.0 * v.0 + u.1 * v.1;
            let norms = (u.0.hypot(u.1)) * (v.0.hypot(v.1));
            if dot < -0.5 * norms {
                out.push(std::mem::replace(&mut cur, vec![b]));
            }
        }
        cur.push(p);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Split a pixel-space polyline into the "on" pieces of a dash pattern (lengths in px).
pub(super) fn dash_polyline(pts: &[(f64, f64)], pattern: &[f64]) -> Vec<Vec<(f64, f64)>> {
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

pub(super) fn dash_pattern(d: Dash, k: f64) -> Vec<f64> {
    match d {
        Dash::Solid => Vec::new(),
        Dash::Dashed => vec![12.0 * k, 7.0 * k],
        Dash::Dotted => vec![2.5 * k, 5.0 * k],
        Dash::DashDot => vec![12.0 * k, 5.0 * k, 2.5 * k, 5.0 * k],
    }
}

#[cfg(test)]
mod tests {
    /// A needle (up and straight back down) is cut at its tip; gentle bends are kept whole;
    /// repeated points are dropped.
    #[test]
    fn sharp_corners_are_cut_and_gentle_ones_kept() {
        let needle = [(0.0, 0.0), (1.0, 10.0), (1.0, 10.0), (2.0, 0.0), (3.0, 0.5)];
        let pieces = super::split_sharp_corners(&needle);
        assert_eq!(
            pieces,
            vec![
                vec![(0.0, 0.0), (1.0, 10.0)],
                vec![(1.0, 10.0), (2.0, 0.0), (3.0, 0.5)]
            ]
        );
        let bend = [(0.0, 0.0), (1.0, 1.0), (2.0, 1.5), (3.0, 1.0)];
        assert_eq!(super::split_sharp_corners(&bend), vec![bend.to_vec()]);
    }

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
}
