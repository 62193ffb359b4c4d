//! The split contact geometry (`Touch`, `Probe`, `Kinematics::sphere_fixed`) against the general
//! sphere–sphere path, and the small-turn branch of the history rotation against the exact one.

use entrain_contact::{Body, ContactError, Kinematics, PairMasses, Probe, Touch, rotate_history};
use glam::{DQuat, DVec3};

const R: f64 = 0.004;
const M: f64 = 2.1e-3;

/// A reproducible uniform number in [−1, 1).
fn uniform(seed: &mut u64) -> f64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

fn random_vec(seed: &mut u64) -> DVec3 {
    DVec3::new(uniform(seed), uniform(seed), uniform(seed))
}

#[test]
fn a_fixed_partner_gives_the_same_kinematics_on_both_paths() {
    // `sphere_fixed` drops the partner's zero velocity terms; every field must still equal the
    // general path's to the last bit (IEEE `==`, which also takes −0 for +0): any difference in
    // the formulas would show in some field of some of these pairs.
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    for _ in 0..2000 {
        let n = random_vec(&mut seed).normalize();
        let r2 = R * (1.0 + 0.5 * uniform(&mut seed));
        let overlap = 1e-6 * (1.5 + uniform(&mut seed));
        let a = Body::mobile(
            0.01 * random_vec(&mut seed),
            random_vec(&mut seed) * 0.3,
            random_vec(&mut seed) * 30.0,
            R,
            M,
        )
        .unwrap();
        let centre = a.position - n * (R + r2 - overlap);
        let general = Kinematics::sphere_sphere(&a, &Body::fixed(centre, r2).unwrap())
            .unwrap()
            .unwrap();
        let fixed = Kinematics::sphere_fixed(&a, centre, r2).unwrap().unwrap();
        assert_eq!(general, fixed);
        // The masses an engine works a body's coefficients out from, once for all its bed
        // contacts, are this contact's to the last bit.
        assert_eq!(
            PairMasses::against_fixed(a.inv_mass),
            PairMasses::of(&fixed)
        );
    }
}

#[test]
fn probe_decides_touching_without_the_root_and_refuses_coincident_centres() {
    let c = DVec3::new(0.1, -0.2, 0.3);
    // Apart, just touching (excluded, as in `sphere_sphere`), overlapping.
    let apart = Probe::spheres(c + DVec3::X * 0.0095, R, c, 0.005);
    assert!(!apart.touching());
    let grazing = Probe::spheres(c + DVec3::X * (R + 0.005), R, c, 0.005);
    assert!(!grazing.touching());
    let touching = Probe::spheres(c + DVec3::X * 0.0089, R, c, 0.005);
    assert!(touching.touching());
    assert!((touching.touch.overlap - 1e-4).abs() < 1e-15);
    assert_eq!(touching.touch.normal, DVec3::X);
    // Broken positions give no contact rather than a NaN one.
    let broken = Probe::spheres(DVec3::new(f64::NAN, 0.0, 0.0), R, c, 0.005);
    assert!(!broken.touching() && !broken.coincident());
    assert_eq!(
        Touch::spheres(DVec3::splat(f64::NAN), R, c, R).unwrap(),
        None
    );
    // Coincident centres have no normal: an error on the checked paths.
    assert!(Probe::spheres(c, R, c, R).coincident());
    assert_eq!(
        Touch::spheres(c, R, c, R).unwrap_err(),
        ContactError::CoincidentCentres
    );
    let a = Body::mobile(c, DVec3::ZERO, DVec3::ZERO, R, M).unwrap();
    assert_eq!(
        Kinematics::sphere_fixed(&a, c, R).unwrap_err(),
        ContactError::CoincidentCentres
    );
    assert_eq!(
        Kinematics::sphere_fixed(&Body::fixed(c, R).unwrap(), c + DVec3::X * 0.007, R).unwrap_err(),
        ContactError::BothFixed
    );
}

/// The rotation written out the long way: projection, first-order turn, then the square root
/// that restores the length.
fn rotate_exactly(h: DVec3, n: DVec3, twist: f64) -> DVec3 {
    let projected = h - h.dot(n) * n;
    let turned = projected + twist * n.cross(projected);
    turned * (h.length() / turned.length())
}

#[test]
fn the_small_turn_series_matches_the_square_root_to_rounding() {
    // Turns per step from 10⁻⁸ to 3·10⁻⁴ rad, on both sides of the 10⁻⁴ rad where the rotation
    // switches from the series to the square root. The two agree to rounding: 10⁻¹⁵ relative is
    // about five units in the last place, for two computations that round differently (the
    // series' own error is below 4·10⁻¹⁷). A wrong coefficient would miss by ~u/4 (up to 10⁻⁹),
    // and a series kept up to 10⁻⁶ rad instead of switching would miss by 3u²/8 ≥ 4·10⁻¹⁵.
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut worst: f64 = 0.0;
    for k in 0..4000 {
        let tilt_angle = 10f64.powf(-8.0 + 4.5 * (k as f64 / 4000.0));
        let n_old = random_vec(&mut seed).normalize();
        let h = random_vec(&mut seed).reject_from(n_old) * 1e-6;
        let axis = random_vec(&mut seed).normalize();
        let n_new = DQuat::from_axis_angle(axis, tilt_angle) * n_old;
        let twist = tilt_angle * uniform(&mut seed);
        let series = rotate_history(h, n_new, twist);
        let exact = rotate_exactly(h, n_new, twist);
        let error = (series - exact).length() / h.length();
        worst = worst.max(error);
        assert!(
            error < 1e-15,
            "turn {tilt_angle:e} rad: relative difference {error:e}"
        );
        assert!((series.length() / h.length() - 1.0).abs() < 1e-15);
    }
    assert!(worst > 0.0, "the comparison must see rounding, not nothing");
}
