//! Pocket geometry against the closed forms of physics notes §1.

use std::f64::consts::PI;

use entrain_pivot::glam::{DQuat, DVec3};
use entrain_pivot::{MassModel, Pivot, PivotError, Pivoting, Pocket, Setting, Sphere};

const STEEL: f64 = 7850.0;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn equal_spheres_give_the_tetrahedral_values() {
    let d = 0.008;
    let pivot = Pivot::from_pocket(
        &Pocket::tetrahedral(d, d).unwrap(),
        &Setting::horizontal(0.0, STEEL).unwrap(),
    )
    .unwrap();
    // Closed forms are exact; 1e-12 allows the rounding of the constructed positions.
    assert!(
        rel(pivot.theta0, (2.0 * 2f64.sqrt()).atan()) < 1e-12,
        "θ0 = {}",
        pivot.theta0.to_degrees()
    );
    assert!(rel(pivot.path_radius, 3f64.sqrt() / 2.0 * d) < 1e-12);
    assert!(rel(pivot.contact_axis_distance, 3f64.sqrt() / 4.0 * d) < 1e-12);
    assert!(rel(pivot.modified_mass, 23.0 / 15.0 * pivot.mass) < 1e-12);
    assert!(rel(pivot.static_threshold(), 1.0 / pivot.theta0.tan()) < 1e-12);
    assert!(rel(pivot.static_threshold(), 0.353_553_390_593_273_7) < 1e-12);
    assert!(
        rel(
            pivot.climb(),
            pivot.path_radius * (1.0 - pivot.theta0.sin())
        ) < 1e-12
    );
    assert!(rel(pivot.theta_crest, PI / 2.0) < 1e-14);
    assert!(rel(pivot.theta_landing, PI - pivot.theta0) < 1e-12);
    // The next pocket lies d/√3 downstream: the mirror of the start.
    let start = pivot.axis_point
        + pivot.path_radius
            * (-pivot.theta0.cos() * pivot.downstream + pivot.theta0.sin() * pivot.up);
    let land = pivot.axis_point
        + pivot.path_radius
            * (-pivot.theta_landing.cos() * pivot.downstream
                + pivot.theta_landing.sin() * pivot.up);
    assert!(rel((land - start).length(), d / 3f64.sqrt()) < 1e-12);
    assert!(matches!(pivot.pivoting, Pivoting::Pair(1, 2)));
    assert!(
        rel(pivot.free_fall_time(), 0.040_386) < 1e-4,
        "t_ff = {}",
        pivot.free_fall_time()
    );
}

#[test]
fn general_radii_follow_the_closed_form() {
    for ratio in [0.3, 0.5, 1.0, 1.7, 3.0, 6.0] {
        let d2 = 0.01;
        let d1 = ratio * d2;
        let pocket = Pocket::tetrahedral(d1, d2).unwrap();
        let pivot =
            Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 2650.0).unwrap()).unwrap();
        let tan = (3.0 * (1.0 + ratio).powi(2) - 4.0).sqrt();
        let (r1, r2) = (d1 / 2.0, d2 / 2.0);
        assert!(rel(pivot.theta0.tan(), tan) < 1e-11, "d1/d2 = {ratio}");
        assert!(rel(pivot.path_radius, (r1 * (r1 + 2.0 * r2)).sqrt()) < 1e-12);
        assert!(
            rel(
                pivot.contact_axis_distance,
                pivot.path_radius * r1 / (r1 + r2)
            ) < 1e-12
        );
        let expected = pivot.mass * (1.0 + 0.4 * ((r1 + r2) / pivot.path_radius).powi(2));
        assert!(rel(pivot.modified_mass, expected) < 1e-12);
    }
}

#[test]
fn the_flow_direction_decides_what_the_grain_rolls_over() {
    let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
    // Towards the downstream edge (+x): over supports 1 and 2. Towards support 0 (−x): over it alone.
    let over_edge = Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, STEEL).unwrap()).unwrap();
    let over_vertex =
        Pivot::from_pocket(&pocket, &Setting::horizontal(PI, STEEL).unwrap()).unwrap();
    assert!(
        matches!(over_vertex.pivoting, Pivoting::Single(0)),
        "{:?}",
        over_vertex.pivoting
    );
    // Over one sphere: R = d, tan θ0 = √2 (centre √(2/3) d above the support plane, d/√3 off).
    assert!(rel(over_vertex.theta0.tan(), 2f64.sqrt()) < 1e-11);
    assert!(rel(over_vertex.path_radius, 0.008) < 1e-12);
    assert!(rel(over_vertex.modified_mass, 1.4 * over_vertex.mass) < 1e-12);
    assert!(over_vertex.static_threshold() > over_edge.static_threshold());
    // 20° off the edge normal: still over the edge; the force's drive shrinks by cos 20°.
    let oblique = Pivot::from_pocket(
        &pocket,
        &Setting::horizontal(20f64.to_radians(), STEEL).unwrap(),
    )
    .unwrap();
    assert!(matches!(oblique.pivoting, Pivoting::Pair(1, 2)));
    assert!(
        rel(
            oblique.static_threshold(),
            over_edge.static_threshold() / 20f64.to_radians().cos()
        ) < 1e-12
    );
    // Past 60° the next edge is closer to normal: the pair changes.
    let other = Pivot::from_pocket(
        &pocket,
        &Setting::horizontal(80f64.to_radians(), STEEL).unwrap(),
    )
    .unwrap();
    assert!(
        matches!(other.pivoting, Pivoting::Pair(0, 1)),
        "{:?}",
        other.pivoting
    );
}

#[test]
fn rotating_and_moving_the_whole_pocket_changes_nothing() {
    let pocket = Pocket::tetrahedral(0.006, 0.009).unwrap();
    let base = Pivot::from_pocket(&pocket, &Setting::horizontal(0.3, STEEL).unwrap()).unwrap();
    let q = DQuat::from_rotation_z(1.1);
    let shift = DVec3::new(0.5, -2.0, 0.1);
    let moved = |s: Sphere| Sphere {
        center: q * s.center + shift,
        radius: s.radius,
    };
    let pocket2 = Pocket {
        grain: moved(pocket.grain),
        supports: pocket.supports.map(moved),
    };
    let turned =
        Pivot::from_pocket(&pocket2, &Setting::horizontal(0.3 + 1.1, STEEL).unwrap()).unwrap();
    // Rounding of rotated coordinates: 1e-12.
    assert!(rel(turned.theta0, base.theta0) < 1e-12);
    assert!(rel(turned.path_radius, base.path_radius) < 1e-12);
    assert!(rel(turned.static_threshold(), base.static_threshold()) < 1e-12);
}

#[test]
fn a_downhill_slope_lowers_the_threshold() {
    let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
    let level = Setting::horizontal(0.0, STEEL).unwrap();
    let flat = Pivot::from_pocket(&pocket, &level).unwrap();
    let slope = 5f64.to_radians();
    let down = Pivot::from_pocket(&pocket, &level.with_slope(slope).unwrap()).unwrap();
    // The flow stays parallel to the bed (along x); gravity is tilted by α towards it. Static
    // balance of moments about the edge in the bed frame: F sin θ0 + W sin α sin θ0 = W cos α cos θ0.
    let expected = {
        let (t0, a) = (flat.theta0, slope);
        (a.cos() * t0.cos() - a.sin() * t0.sin()) / t0.sin()
    };
    assert!(down.static_threshold() < flat.static_threshold());
    // Closed-form statics: rounding only.
    assert!(
        rel(down.static_threshold(), expected) < 1e-12,
        "{} vs {expected}",
        down.static_threshold()
    );
    // θ is measured from the gravity horizontal: the grain starts α closer to its crest.
    assert!(rel(down.theta0, flat.theta0 + slope) < 1e-12);
    assert!(rel(down.theta_crest, PI / 2.0) < 1e-14);
    assert!(down.climb() < flat.climb());
}

#[test]
fn sliding_inertia_is_the_bare_mass() {
    let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
    let s = Setting::horizontal(0.0, STEEL)
        .unwrap()
        .with_mass_model(MassModel::Sliding);
    let p = Pivot::from_pocket(&pocket, &s).unwrap();
    assert_eq!(p.modified_mass, p.mass);
}

#[test]
fn bad_pockets_are_refused_with_what_and_where() {
    let good = Pocket::tetrahedral(0.008, 0.008).unwrap();
    let setting = Setting::horizontal(0.0, STEEL).unwrap();
    let mut lifted = good;
    lifted.grain.center.z += 1e-5;
    assert!(
        matches!(Pivot::from_pocket(&lifted, &setting), Err(PivotError::NotTouching { support: 0, gap, .. }) if gap > 0.0)
    );
    let mut negative = good;
    negative.supports[1].radius = -0.004;
    assert!(matches!(
        Pivot::from_pocket(&negative, &setting),
        Err(PivotError::OutOfRange {
            parameter: "radius",
            ..
        })
    ));
    assert!(
        matches!(
            Pocket::tetrahedral(0.001, 0.008),
            Err(PivotError::Degenerate { .. })
        ),
        "a small grain falls through"
    );
    let upward = Setting {
        flow: DVec3::new(0.0, 0.0, -1.0),
        ..setting
    };
    assert!(matches!(
        Pivot::from_pocket(&good, &upward),
        Err(PivotError::CannotDislodge { .. })
    ));
    let nan_flow = Setting {
        flow: DVec3::NAN,
        ..setting
    };
    assert!(matches!(
        Pivot::from_pocket(&good, &nan_flow),
        Err(PivotError::BadVector {
            parameter: "flow",
            ..
        })
    ));
    // Upside down: gravity pulls the grain off its supports.
    let flipped = Setting {
        gravity: DVec3::new(0.0, 0.0, 9.81),
        ..setting
    };
    assert!(matches!(
        Pivot::from_pocket(&good, &flipped),
        Err(PivotError::Unstable { .. })
    ));
    assert!(matches!(
        Setting::horizontal(0.0, -1.0),
        Err(PivotError::OutOfRange {
            parameter: "density",
            ..
        })
    ));
}
