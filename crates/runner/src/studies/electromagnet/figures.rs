//! The electromagnet study's figures: Fig. 4 (the shots by class and the λ curves) and Fig. 7
//! (phase-space trajectories of tracked shots).

use entrain_pivot::electromagnet::{Class, theta_of_position};
use entrain_pivot::exact::{Options, simulate};
use entrain_pivot::{ClosedForm, Forcing, Pivot, force_levels, reference};
use entrain_plot::{AngleUnit, Curve, Marker, Scale, Series, fig4_threshold, fig7_phase};

use super::{CURVE_POINTS, EXACT_COLOUR, ElectromagnetSpec, Tracked, short, spread};
use crate::RunnerError;
use crate::units::Units;

/// Fig. 4: the shots by class (T in ms, V²) and the λ curves of Eq. 5 (black) and, if asked, of
/// the exact model (reddish purple), both converted to V² = F/c.
pub(super) fn fig4(
    spec: &ElectromagnetSpec,
    pivot: &Pivot,
    responses: &[entrain_pivot::electromagnet::Response],
) -> Result<entrain_plot::Figure, RunnerError> {
    let v2 = |v: f64| v * v;
    let t_max_ms = 1e3 * spec.durations[spec.durations.len() - 1];
    let v2_max = v2(spec.voltages[spec.voltages.len() - 1]);
    let t_min_ms = 1e3 * spec.durations[0];
    let v2_min = v2(spec.voltages[0]);
    let (x_lo, x_hi) = (t_min_ms / 1.15, 1.15 * t_max_ms);
    let (y_lo, y_hi) = (v2_min / 1.15, 1.15 * v2_max);
    let names = [
        (Class::Below, "λ < 0.5"),
        (Class::Near, "0.5 ≤ λ < 1 (prior to movement)"),
        (Class::Moved, "λ ≥ 1 (movement)"),
    ];
    let classes: Vec<Curve> = names
        .iter()
        .map(|&(class, name)| {
            let (x, y) = responses
                .iter()
                .filter(|r| r.class == class)
                .map(|r| (1e3 * r.duration, v2(r.voltage)))
                .unzip();
            Curve::new(name, x, y)
        })
        .collect();
    // Each curve is traced from the top of the V² axis down through forces log-spaced in their
    // excess over the static threshold, and stops at the first point past the T axis (T grows
    // as F falls) or where λ cannot be reached: the curves never come near the threshold, where
    // T → ∞ and the exact quadrature becomes very slow (minutes within 1e-3 of it).
    let threshold = pivot.static_threshold();
    let units = Units::of(pivot);
    let top = units.f_over_w(spec.c * y_hi);
    let levels = if top > threshold {
        force_levels(threshold, top, CURVE_POINTS)
    } else {
        vec![]
    };
    let closed = ClosedForm::new(*pivot);
    let curve = |name: String, duration: &dyn Fn(f64) -> Option<f64>| {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for &fw in levels.iter().rev() {
            let force = units.force(fw);
            let Some(t) = duration(force) else { break };
            x.push(1e3 * t);
            y.push(force / spec.c);
            if 1e3 * t > x_hi {
                break;
            }
        }
        Curve::new(name, x, y)
    };
    let eq5: Vec<Curve> = spec
        .lambda_levels
        .iter()
        .map(|&l| {
            curve(format!("Eq. 5, λ = {}", short(l)), &|f| {
                closed.duration(f, l).ok()
            })
        })
        .collect();
    let mut fig = fig4_threshold(&classes, &eq5);
    // 1,224 shots on a grid merge into bars at the default marker size.
    for s in &mut fig.series {
        if s.kind == entrain_plot::SeriesKind::Points {
            s.marker_scale = 0.45;
        }
    }
    if spec.exact_curves {
        // Solid, one legend entry: each lies just below Eq. 5's curve of the same λ (Eq. 5
        // over-predicts the duration), whose dash tells the λ.
        for (j, &l) in spec.lambda_levels.iter().enumerate() {
            let name = if j == 0 {
                "exact model, same λ (just below each)".to_string()
            } else {
                String::new()
            };
            let c = curve(name, &|f| reference::rectangular_duration(pivot, f, l).ok());
            fig.push(Series::line(c.name, c.x, c.y).with_colour(EXACT_COLOUR));
        }
    }
    fig.title = format!(
        "Electromagnet sweep: {} shots by class, λ curves (c = {:e} N/V²)",
        responses.len(),
        spec.c
    );
    // Log–log: the class boundaries, V² ∝ 1/T for short pulses and the static threshold's
    // asymptote for long ones, crowd one corner of linear axes.
    fig.x.scale = Scale::Log10;
    fig.y.scale = Scale::Log10;
    fig.x = fig.x.with_range(x_lo, x_hi);
    fig.y = fig.y.with_range(y_lo, y_hi);
    Ok(fig.with_size(1200, 800))
}

/// Fig. 7: θ' against θ of `count` tracked shots: the model with the fitted force (lines, to
/// the landing in the next pocket) and the tracked centres (markers: θ from each frame's
/// position, θ' by central differences of consecutive frames, so the tracking noise shows).
pub(super) fn fig7(
    pivot: &Pivot,
    tracked: &[Tracked],
    count: usize,
) -> Result<entrain_plot::Figure, RunnerError> {
    let options = Options {
        record: true,
        ..Options::default()
    };
    let picked = spread(tracked.len(), count.min(tracked.len()));
    let mut curves = Vec::with_capacity(picked.len());
    let mut observed = Vec::with_capacity(picked.len());
    for &i in &picked {
        let s = &tracked[i];
        let outcome = simulate(
            pivot,
            &Forcing::rectangular(s.force_fit, s.duration)?,
            &options,
        )?;
        let (x, y) = outcome
            .trajectory
            .iter()
            .map(|p| (p.theta, p.theta_rate))
            .unzip();
        // Say once what λ > 1 means here.
        let meaning = if s.lambda > 1.0 && curves.is_empty() {
            " > 1: over the crest with energy to spare"
        } else {
            ""
        };
        curves.push(Curve::new(
            format!(
                "T = {} ms, V = {} V, fitted (λ = {:.2}{meaning})",
                short(1e3 * s.duration),
                short(s.voltage),
                s.lambda
            ),
            x,
            y,
        ));
        let theta: Vec<(f64, f64)> = s
            .samples
            .iter()
            .map(|&(t, x, z)| (t, theta_of_position(pivot, x, z)))
            .collect();
        // θ' as the slope of a straight line through 2 × HALF + 1 frames around each (a
        // Savitzky–Golay first derivative): differences of neighbouring frames amplify the
        // tracking noise far beyond the signal.
        const HALF: usize = 5;
        let (ox, oy) = theta
            .windows(2 * HALF + 1)
            .map(|w| (w[HALF].1, slope(w)))
            .unzip();
        observed.push((ox, oy));
    }
    let mut fig = fig7_phase(&curves, AngleUnit::Radian);
    for (k, (x, y)) in observed.into_iter().enumerate() {
        let name = if k == 0 {
            "tracked centres (observed; θ′ fitted over 11 frames)"
        } else {
            ""
        };
        fig.push(
            Series::points(name, x, y)
                .with_colour(k)
                .with_marker(Marker::Cross)
                .with_marker_scale(0.5),
        );
    }
    fig.title =
        "Tracked near-critical shots in phase space: observed (×) and fitted (lines)".into();
    Ok(fig.with_size(1200, 800))
}

/// The least-squares slope of (t, θ) points.
fn slope(w: &[(f64, f64)]) -> f64 {
    let n = w.len() as f64;
    let (mt, mv) = w
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (num, den) = w.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mt) * (p.1 - mv), b + (p.0 - mt) * (p.0 - mt))
    });
    num / den
}
