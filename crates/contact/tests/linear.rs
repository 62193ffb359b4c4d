//! Linear spring–dashpot against the damped-oscillator solution.

mod common;

use std::f64::consts::PI;

use common::{Partner, impact, rel};
use entrain_contact::{Body, Law, LinearNormal, Tension, params};
use glam::DVec3;

const K: f64 = 1e8;
const M: f64 = 2.1e-3; // 8 mm steel grain, the paper's scene
const R: f64 = 0.004;

fn drop_on_fixed(law: &LinearNormal, dt: f64) -> common::Impact {
    let grain = Body::mobile(
        DVec3::new(0.0, 0.0, 2.0 * R), // touching: first step starts the contact
        DVec3::new(0.0, 0.0, -0.5),
        DVec3::ZERO,
        R,
        M,
    )
    .unwrap();
    let bed = Body::fixed(DVec3::ZERO, R).unwrap();
    impact(&Law::normal_only(*law), grain, Partner::Sphere(bed), dt)
}

#[test]
fn restitution_and_contact_time_converge_to_the_oscillator_solution() {
    // β up to 0.7 (e = 0.046); beyond, the rebound speed is so small that O(dt) errors of the
    // approach swamp it and the "contact time" becomes the time to creep apart.
    for beta in [0.0, 0.1, 0.5, 0.7] {
        let law = LinearNormal::new(K, beta, Tension::Allowed).unwrap();
        let e_exact = (-PI * beta / (1.0 - beta * beta).sqrt()).exp();
        let omega0 = (K / M).sqrt();
        let tc_exact = PI / (omega0 * (1.0 - beta * beta).sqrt());
        assert!(rel(law.restitution().unwrap(), e_exact) < 1e-14);
        assert!(rel(law.contact_time(M).unwrap(), tc_exact) < 1e-14);
        let mut errs = vec![];
        for n in [50.0, 100.0, 200.0, 400.0, 800.0, 1600.0, 3200.0] {
            let dt = tc_exact / n;
            let out = drop_on_fixed(&law, dt);
            let (e_err, t_err) = (
                (out.restitution - e_exact).abs(),
                rel(out.contact_time, tc_exact),
            );
            errs.push((n, e_err, t_err));
            // Error bounds of the scheme, not fitted constants: the dashpot force is finite at
            // separation, so the last step can miss up to one step of its impulse, 2βω0 dt of the
            // momentum (the phase of separation within a step decides how much, so the error is
            // O(dt) but not monotone); the rest is the O((ω0 dt)²) of velocity Verlet.
            let w = omega0 * dt;
            assert!(
                e_err <= 2.0 * beta * w + w * w,
                "β={beta} n={n}: e error {e_err}"
            );
            assert!(
                t_err <= 0.5 * w * (beta + w),
                "β={beta} n={n}: t_c error {t_err}"
            );
        }
        let (_, e_fine, t_fine) = errs[errs.len() - 1];
        // At 3200 steps per contact both are below 2e-4 (β = 0.7 is the worst case).
        assert!(e_fine < 2e-4 && t_fine < 2e-4, "β={beta}: {errs:?}");
    }
}

#[test]
fn tension_cutoff_restitution_is_0_298_at_half_critical() {
    let e = params::linear_restitution(0.5, Tension::CutOff).unwrap();
    // Closed form e = exp(−β φ/√(1−β²)) |cos φ − β/√(1−β²) sin φ|, φ = 2π/3 at β = 0.5.
    let expected = (-0.5 * (2.0 * PI / 3.0) / 0.75_f64.sqrt()).exp();
    assert!(rel(e, expected) < 1e-14);
    assert!((e - 0.298).abs() < 5e-4);
    assert!((params::linear_restitution(0.5, Tension::Allowed).unwrap() - 0.163).abs() < 5e-4);
    let law = LinearNormal::new(K, 0.5, Tension::CutOff).unwrap();
    let tc = law.contact_time(M).unwrap();
    let omega0 = (K / M).sqrt();
    for n in [100.0, 200.0, 400.0, 800.0, 1600.0] {
        let dt = tc / n;
        let out = drop_on_fixed(&law, dt);
        // With the cut-off the force ends at zero, so only the O(dt) lag of the half-step
        // dashpot velocity remains: bounded by one step of dashpot impulse, 2βω0 dt.
        let bound = 2.0 * 0.5 * omega0 * dt;
        assert!(
            (out.restitution - e).abs() < bound,
            "n={n}: {} vs {e}",
            out.restitution
        );
    }
}

#[test]
fn cutoff_damping_ratio_inverts_restitution() {
    for e in [0.14, 0.2, 0.298, 0.5, 0.9, 0.999] {
        let beta = params::linear_damping_ratio(e, Tension::CutOff).unwrap();
        // Bisection to 80 halvings: limited by f64 rounding of e(β).
        assert!(
            rel(
                params::linear_restitution(beta, Tension::CutOff).unwrap(),
                e
            ) < 1e-12
        );
    }
    for e in [1e-6, 0.163, 0.5, 1.0] {
        let beta = params::linear_damping_ratio(e, Tension::Allowed).unwrap();
        assert!(
            rel(
                params::linear_restitution(beta, Tension::Allowed).unwrap(),
                e
            ) < 1e-12
        );
    }
}

#[test]
fn parameters_from_contact_time_and_restitution_reproduce_them() {
    for tension in [Tension::Allowed, Tension::CutOff] {
        let (tc, e) = (20e-6, 0.3);
        let law = LinearNormal::from_contact_time(tc, e, M, tension).unwrap();
        assert!(rel(law.contact_time(M).unwrap(), tc) < 1e-12);
        assert!(rel(law.restitution().unwrap(), e) < 1e-12);
        let out = drop_on_fixed(&law, tc / 1000.0);
        // The integrator at 1000 steps per contact: O(dt) ≈ 1e-3.
        assert!(
            (out.restitution - e).abs() < 2e-3,
            "{tension:?}: {}",
            out.restitution
        );
        let t_tol = if tension == Tension::Allowed {
            1e-3
        } else {
            2e-3
        };
        assert!(
            rel(out.contact_time, tc) < t_tol,
            "{tension:?}: {}",
            out.contact_time
        );
    }
}

#[test]
fn energy_reported_dissipated_matches_the_kinetic_energy_lost() {
    let law = LinearNormal::new(K, 0.5, Tension::Allowed).unwrap();
    let tc = law.contact_time(M).unwrap();
    let out = drop_on_fixed(&law, tc / 2000.0);
    let lost = 0.5 * M * 0.25 * (1.0 - out.restitution * out.restitution);
    // Dissipation is power × dt at half-step velocities: O(dt) against the exact loss.
    assert!(
        rel(out.dissipated, lost) < 2e-3,
        "{} vs {lost}",
        out.dissipated
    );
}

#[test]
fn damped_step_limit_is_that_of_leapfrog_with_a_lagged_dashpot() {
    // Linear oscillator x'' = −ω² x − 2ζω v with PFC's central difference: the dashpot uses the
    // previous half-step velocity. Just below the limit the amplitude stays bounded, just above
    // it grows.
    let (k, m) = (K, M);
    let omega = (k / m).sqrt();
    for zeta in [0.0, 0.1, 0.5, 1.0, 2.0] {
        let limit = params::critical_dt_damped(k, m, zeta).unwrap();
        assert!(rel(limit, (2.0 / omega) * ((1.0 + zeta * zeta).sqrt() - zeta)) < 1e-14);
        let grows = |dt: f64| {
            let (mut x, mut v) = (1e-6, 0.0);
            for _ in 0..20_000 {
                v += dt * (-omega * omega * x - 2.0 * zeta * omega * v);
                x += dt * v;
                if !x.is_finite() || x.abs() > 1.0 {
                    return true;
                }
            }
            false
        };
        assert!(!grows(0.995 * limit), "ζ={zeta} unstable below the limit");
        assert!(grows(1.005 * limit), "ζ={zeta} stable above the limit");
    }
    assert!(rel(params::critical_dt_undamped(k, m).unwrap(), 2.0 / omega) < 1e-14);
}

#[test]
fn tangential_spin_mode_limit_of_a_sphere_on_a_fixed_body() {
    // Two degrees of freedom: centre x and spin φ of a sphere whose contact point moves by
    // u = x − r φ; a shear spring k and dashpot c = 2β√(m k) on u. Integrated with the same
    // lagged-dashpot leapfrog, the pair is stable just below the limit and not just above.
    let (k, m, r) = (1e8, 2.1e-3, 0.004);
    let inertia = 0.4 * m * r * r;
    for beta in [0.0, 0.2, 0.5, 1.0] {
        let limit = params::critical_dt_tangential(k, m, beta).unwrap();
        let c = 2.0 * beta * (m * k).sqrt();
        let grows = |dt: f64| {
            let (mut x, mut phi, mut v, mut w) = (1e-7, 0.0, 0.0, 0.0);
            for _ in 0..20_000 {
                let f = -k * (x - r * phi) - c * (v - r * w);
                v += dt * f / m;
                w += dt * (-r * f) / inertia;
                x += dt * v;
                phi += dt * w;
                if !x.is_finite() || x.abs() > 1.0 {
                    return true;
                }
            }
            false
        };
        assert!(!grows(0.995 * limit), "β={beta} unstable below the limit");
        assert!(grows(1.005 * limit), "β={beta} stable above the limit");
    }
    // The paper's Table 1 contact: the spin mode limit is well below the normal one.
    let normal = params::critical_dt_damped(1e8, M, 0.5).unwrap();
    let spin = params::critical_dt_tangential(1e8, M, 0.5).unwrap();
    assert!(spin < 0.4 * normal, "{spin} vs {normal}");
}
