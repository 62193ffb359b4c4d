//! Hertz law against Johnson's impact solution (Chung & Ooi 2011 tests 1–3) and its potential.

mod common;

use common::{Partner, impact, rel};
use entrain_contact::normal::NormalModel;
use entrain_contact::params::{self, Elastic, hertz_impact_dimensionless};
use entrain_contact::{Body, HertzDamping, HertzNormal, Kinematics, Law, Plane, Tension};
use glam::DVec3;
use proptest::prelude::*;

fn sphere(radius: f64, density: f64, z: f64, vz: f64) -> Body {
    let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    Body::mobile(
        DVec3::new(0.0, 0.0, z),
        DVec3::new(0.0, 0.0, vz),
        DVec3::ZERO,
        radius,
        mass,
    )
    .unwrap()
}

/// Compares δ_max, F_max and t_c of an elastic impact with Johnson's formulas. Tolerances: at
/// 4000 steps per contact velocity Verlet's O(dt²) error is ~1e-7; the peak overlap and force are
/// sampled at steps (relative error ≤ (π/4000)²/2 ≈ 3e-7) and the ends interpolated linearly
/// (O(dt²)). 1e-5 leaves a factor > 10 of margin and still catches a wrong constant.
fn check_elastic(name: &str, law: HertzNormal, a: Body, partner: Partner, e_star: f64) {
    let (r_eff, m_eff, v) = match partner {
        Partner::Sphere(b) => (
            a.radius * b.radius / (a.radius + b.radius),
            1.0 / (a.inv_mass + b.inv_mass),
            (a.velocity - b.velocity).length(),
        ),
        Partner::Plane(_) => (a.radius, 1.0 / a.inv_mass, a.velocity.length()),
    };
    let expected = params::hertz_impact(e_star, r_eff, m_eff, v).unwrap();
    let out = impact(
        &Law::normal_only(law),
        a,
        partner,
        expected.contact_time / 4000.0,
    );
    assert!(
        rel(out.max_overlap, expected.max_overlap) < 1e-5,
        "{name}: δ_max {out:?} {expected:?}"
    );
    assert!(
        rel(out.max_force, expected.max_force) < 1e-5,
        "{name}: F_max {out:?} {expected:?}"
    );
    assert!(
        rel(out.contact_time, expected.contact_time) < 1e-5,
        "{name}: t_c {out:?} {expected:?}"
    );
    assert!(
        rel(out.restitution, 1.0) < 1e-6,
        "{name}: elastic rebound {}",
        out.restitution
    );
}

#[test]
fn chung_ooi_test_1_two_equal_spheres_head_on() {
    let r = 0.010;
    for (name, mat, rho) in [
        ("glass", Elastic::new(4.8e10, 0.20).unwrap(), 2800.0),
        ("limestone", Elastic::new(2.0e10, 0.25).unwrap(), 2500.0),
    ] {
        let law =
            HertzNormal::from_materials(mat, mat, HertzDamping::Restitution(1.0), Tension::Allowed)
                .unwrap();
        let e_star = params::effective_modulus(mat, mat).unwrap();
        let a = sphere(r, rho, r, -10.0);
        let b = sphere(r, rho, -r, 10.0);
        check_elastic(name, law, a, Partner::Sphere(b), e_star);
    }
}

#[test]
fn chung_ooi_test_2_sphere_on_rigid_plane() {
    let r = 0.1;
    for (name, mat, rho) in [
        ("Al alloy", Elastic::new(7.0e10, 0.30).unwrap(), 2699.0),
        ("Mg alloy", Elastic::new(4.0e10, 0.35).unwrap(), 1800.0),
    ] {
        let e_star = params::effective_modulus_rigid(mat).unwrap();
        let law =
            HertzNormal::new(e_star, HertzDamping::Coefficient(0.0), Tension::Allowed).unwrap();
        let a = sphere(r, rho, r, -0.2);
        let plane = Plane::new(DVec3::ZERO, DVec3::Z).unwrap();
        check_elastic(name, law, a, Partner::Plane(plane), e_star);
    }
}

#[test]
fn chung_ooi_test_3_rebound_restitution_equals_the_input() {
    // Al oxide sphere on a cast-iron plane, 3.9 m/s.
    let al_oxide = Elastic::new(3.8e11, 0.23).unwrap();
    let cast_iron = Elastic::new(1.0e11, 0.25).unwrap();
    let e_star = params::effective_modulus(al_oxide, cast_iron).unwrap();
    let r = 0.0025;
    for tension in [Tension::Allowed, Tension::CutOff] {
        for e in [0.2, 0.4, 0.6, 0.8, 1.0] {
            let law = HertzNormal::new(e_star, HertzDamping::Restitution(e), tension).unwrap();
            let a = sphere(r, 4000.0, r, -3.9);
            let m = 1.0 / a.inv_mass;
            let tc = params::hertz_impact(e_star, r, m, 3.9)
                .unwrap()
                .contact_time;
            let plane = Plane::new(DVec3::ZERO, DVec3::Z).unwrap();
            let out = impact(
                &Law::normal_only(law),
                a,
                Partner::Plane(plane),
                tc / 4000.0,
            );
            // The dashpot vanishes at δ = 0 (∝ δ^{1/4}), so no step-phase error: the half-step
            // velocity lag leaves O(dt) ≈ 1e-4 at 4000 steps per contact.
            assert!(
                (out.restitution - e).abs() < 5e-4,
                "{tension:?} e={e}: {}",
                out.restitution
            );
            assert!(
                (law.restitution() - e).abs() < 1e-6,
                "{tension:?} e={e}: law says {}",
                law.restitution()
            );
        }
    }
}

#[test]
fn tsuji_coefficient_from_restitution_is_exact_for_the_full_dashpot() {
    for e in [0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99] {
        let alpha = params::hertz_damping_coefficient(e, Tension::Allowed).unwrap();
        let solved = hertz_impact_dimensionless(alpha, Tension::Allowed);
        // The dimensionless impact is solved to ~1e-10 (graded RK4), so 1e-9 tests the claim
        // that α = √5 β(e) is exact rather than approximate.
        assert!(
            (solved.restitution - e).abs() < 1e-9,
            "e={e}: solved {}",
            solved.restitution
        );
        let cut = params::hertz_damping_coefficient(e.max(0.05), Tension::CutOff).unwrap();
        let solved = hertz_impact_dimensionless(cut, Tension::CutOff);
        // Inverted by bisection on the same solver: limited by its resolution.
        assert!(
            (solved.restitution - e).abs() < 1e-9,
            "cut-off e={e}: {}",
            solved.restitution
        );
    }
    // Undamped: X_max = (5/4)^{2/5}, t_c = 2.9433 X_max.
    let elastic = hertz_impact_dimensionless(0.0, Tension::Allowed);
    let x_max = 1.25_f64.powf(0.4);
    // The peak is sampled at steps of ~5e-3: (5e-3)² x''/2 ≈ 1e-5 relative.
    assert!(rel(elastic.max_overlap, x_max) < 2e-5);
    assert!(
        rel(
            elastic.contact_time,
            params::HERTZ_CONTACT_TIME_FACTOR * x_max
        ) < 1e-9
    );
    assert!(rel(elastic.restitution, 1.0) < 1e-10);
}

fn kin_at(r_eff: f64, overlap: f64) -> Kinematics {
    // A sphere on a plane has R* = its radius.
    let s = Body::mobile(
        DVec3::new(0.0, 0.0, r_eff - overlap),
        DVec3::ZERO,
        DVec3::ZERO,
        r_eff,
        1.0,
    )
    .unwrap();
    Kinematics::sphere_plane(&s, &Plane::new(DVec3::ZERO, DVec3::Z).unwrap())
        .unwrap()
        .unwrap()
}

proptest! {
    /// F = −dU/dδ for the elastic part (central difference; h = 1e-4 δ gives a truncation error of
    /// ~h²/δ² ≈ 1e-8 relative, and the positions carry ~1e-16 / 1e-4 of rounding: 1e-6 is safe
    /// and still fails for a wrong exponent or prefactor).
    #[test]
    fn hertz_force_is_minus_the_gradient_of_its_energy(
        e_star in 1e6f64..1e12, r in 1e-5f64..1.0, frac in 1e-6f64..1e-2,
    ) {
        let law = HertzNormal::new(e_star, HertzDamping::Coefficient(0.0), Tension::Allowed).unwrap();
        let d = frac * r;
        let h = 1e-4 * d;
        let u = |dd: f64| law.stored_energy(&kin_at(r, dd), &());
        let k = kin_at(r, d);
        let f = law.force(&k, &mut (), 0.0).elastic;
        let fd = (u(k.overlap + h) - u(k.overlap - h)) / (2.0 * h);
        prop_assert!(rel(fd, f) < 1e-6, "fd {} vs F {}", fd, f);
        // And the reported stiffness is dF/dδ.
        let kd = (law.force(&kin_at(r, d + h), &mut (), 0.0).elastic
            - law.force(&kin_at(r, d - h), &mut (), 0.0).elastic) / (2.0 * h);
        prop_assert!(rel(kd, law.force(&k, &mut (), 0.0).stiffness) < 1e-5);
    }
}
