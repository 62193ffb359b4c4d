//! The Tracked study's unit tests: the fields' validation (each bad value refused naming its
//! field), the defaults as documented, and the small numerical helpers against exact answers.

use super::fit::{impulse_se, smoothed};
use super::*;
use entrain_pivot::pulse_fit::FitErrors;

fn good() -> TrackedSpec {
    ron::from_str(
        "(name: \"t\", shots: [(file: \"a.csv\", voltage: Some(5.0), duration: Some(0.01)), (file: \"b.csv\", voltage: Some(6.0))])",
    )
    .unwrap()
}

#[test]
fn defaults_are_the_documented_ones() {
    let s = good();
    assert_eq!(s.positions, Positions::default());
    assert_eq!(
        s.positions,
        Positions::Metres {
            x: "x_m".into(),
            y: "y_m".into(),
            z: "z_m".into()
        }
    );
    assert_eq!(
        s.clock,
        Clock::Time {
            column: "t_s".into()
        }
    );
    assert_eq!(s.origin, Origin::Rest);
    assert_eq!((s.gap_factor, s.figure_shots), (1.5, 4));
    assert_eq!((s.window, s.duration_range), (None, None));
    assert_eq!(s.shots[1].start, 0.0);
    assert_eq!(shot_name(&s.shots[0]), "a");
    assert!(validate(&s).is_ok());
}

#[test]
fn each_bad_field_is_refused_by_name() {
    type Edit = fn(&mut TrackedSpec);
    let cases: [(&str, Edit); 17] = [
        ("shots", |s| s.shots.clear()),
        ("shots[0].file", |s| s.shots[0].file = " ".into()),
        ("shots[0].name", |s| s.shots[0].name = Some("a b".into())),
        ("shots[1]", |s| s.shots[1].name = Some("a".into())),
        ("shots[0].voltage", |s| s.shots[0].voltage = Some(-1.0)),
        ("shots[0].voltage", |s| s.shots[0].voltage = Some(f64::NAN)),
        ("shots[1].voltage", |s| s.shots[0].voltage = None),
        ("shots[0].duration", |s| s.shots[0].duration = Some(0.0)),
        ("shots[0].duration", |s| s.shots[0].duration = Some(11.0)),
        ("shots[0].start", |s| s.shots[0].start = f64::INFINITY),
        ("gap_factor", |s| s.gap_factor = 1.0),
        ("window", |s| s.window = Some(0.0)),
        ("duration_range", |s| s.duration_range = Some((0.02, 0.01))),
        ("figure_shots", |s| s.figure_shots = 9),
        ("origin", |s| {
            s.positions = Positions::Pixels {
                u: "u".into(),
                v: "v".into(),
                scale: 2e-5,
                u_axis: ImageAxis::Downstream,
                v_axis: ImageAxis::Down,
            }
        }),
        ("positions.Pixels.v_axis", |s| {
            s.origin = Origin::FirstFrame;
            s.positions = Positions::Pixels {
                u: "u".into(),
                v: "v".into(),
                scale: 2e-5,
                u_axis: ImageAxis::Downstream,
                v_axis: ImageAxis::Upstream,
            }
        }),
        ("clock.Frames.rate", |s| {
            s.clock = Clock::Frames {
                column: "frame".into(),
                rate: 10.0,
            }
        }),
    ];
    for (field, edit) in cases {
        let mut s = good();
        edit(&mut s);
        let e = validate(&s).expect_err(field);
        assert!(e.starts_with(&format!("{field}: ")), "{field}: {e}");
    }
    let mut s = good();
    s.origin = Origin::FirstFrame;
    s.positions = Positions::Pixels {
        u: "u".into(),
        v: "v".into(),
        scale: 1e-2,
        u_axis: ImageAxis::Downstream,
        v_axis: ImageAxis::Down,
    };
    assert!(
        validate(&s)
            .unwrap_err()
            .starts_with("positions.Pixels.scale: ")
    );
}

#[test]
fn unknown_fields_are_refused() {
    let e = ron::from_str::<TrackedSpec>("(name: \"t\", shots: [], colour: 3)");
    assert!(e.is_err());
}

/// The local quadratic reproduces a quadratic exactly (to rounding), at the ends too, and an
/// odd-length window centred on the peak of noise-free data gives the peak.
#[test]
fn the_smoothing_is_exact_on_a_quadratic() {
    let points: Vec<(f64, f64)> = (0..30)
        .map(|k| {
            let t = f64::from(k) * 1e-3;
            (t, 0.3 + 2.0 * t - 40.0 * t * t)
        })
        .collect();
    for (s, p) in smoothed(&points).iter().zip(&points) {
        assert!((s - p.1).abs() < 1e-12, "{s} {}", p.1);
    }
    // Fewer points than the window: returned as they are.
    let few = &points[..5];
    assert_eq!(smoothed(few), few.iter().map(|p| p.1).collect::<Vec<_>>());
}

/// var(F T) = T² σ_F² + F² σ_T² + 2 F T ρ σ_F σ_T: with ρ = −1 and T σ_F = F σ_T it vanishes,
/// with ρ = 0 it is the sum in quadrature, and with T given it is T σ_F.
#[test]
fn the_impulse_error_propagates_the_correlation() {
    let e = |duration: Option<f64>, correlation: Option<f64>| FitErrors {
        force: 0.1,
        duration,
        correlation,
        residual: 0.0,
    };
    let (f, t) = (2.0, 0.01);
    assert!((impulse_se(f, t, &e(None, None)) - 1e-3).abs() < 1e-15);
    let st = t * 0.1 / f;
    assert!(impulse_se(f, t, &e(Some(st), Some(-1.0))) < 1e-12);
    let q = impulse_se(f, t, &e(Some(st), Some(0.0)));
    assert!((q - 1e-3 * 2f64.sqrt()).abs() < 1e-15, "{q}");
}

#[test]
fn image_axes_are_unit_vectors_of_the_rolling_plane() {
    for a in [
        ImageAxis::Downstream,
        ImageAxis::Upstream,
        ImageAxis::Up,
        ImageAxis::Down,
    ] {
        let (x, z) = a.components();
        assert_eq!(x * x + z * z, 1.0);
        assert_eq!(a.horizontal(), z == 0.0);
    }
}
