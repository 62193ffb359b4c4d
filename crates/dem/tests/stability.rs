//! The time-step limit from all six degrees of freedom, the refusal of a step above it, and the
//! blow-up detection: a step above the limit ends in an error that names the body, never NaN.

use entrain_contact::params::{critical_dt_damped, critical_dt_tangential};
use entrain_contact::{
    Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Plane, Tension,
};
use entrain_dem::{DemError, EnergyMode, Engine, FixedSpheres, TimeStep, Wall};
use glam::DVec3;

const G: DVec3 = DVec3::new(0.0, 0.0, -9.81);
const K: f64 = 1e8;
const R: f64 = 0.004;
const RHO: f64 = 7850.0;

fn table1(mu: f64) -> LinearCoulomb {
    Law::new(
        LinearNormal::new(K, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(K, mu, 0.5, true).unwrap(),
        NoRolling,
    )
}

/// A sphere resting on a plane with a sideways nudge: one contact, the normal and the
/// slip–spin modes decoupled, so the estimate is the exact limit of each mode.
fn on_plane(mu: f64, dt: f64) -> Engine<LinearCoulomb> {
    on_plane_with(mu, TimeStep::Unchecked(dt))
}

/// [`on_plane`] with any step policy.
fn on_plane_with(mu: f64, step: TimeStep) -> Engine<LinearCoulomb> {
    let mut e = Engine::new(table1(mu), FixedSpheres::new(vec![], vec![]), G, step);
    let m = RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let b = e.add_sphere(DVec3::new(0.0, 0.0, R - m * 9.81 / K), R, RHO);
    e.add_wall(Wall::Plane(Plane::new(DVec3::ZERO, DVec3::Z).unwrap()));
    e.set_velocity(b, DVec3::new(1e-3, 0.0, -1e-3));
    e
}

#[test]
fn a_policy_given_to_the_engine_is_resolved_once_the_scene_is_built() {
    // Set by hand once the scene is built, or left to the first step: the same step, bit for bit.
    let auto = TimeStep::Auto { safety: 0.5 };
    let mut by_hand = on_plane_with(10.0, TimeStep::Unchecked(1.0));
    let expected = by_hand.set_time_step(auto, 1).unwrap();
    let limit = by_hand.stability_limit(1).dt;
    let mut lazy = on_plane_with(10.0, auto);
    assert!(lazy.dt().is_nan(), "resolved before it was needed");
    lazy.step().unwrap();
    assert_eq!(lazy.dt().to_bits(), expected.to_bits());
    assert_eq!(lazy.resolve().unwrap().to_bits(), expected.to_bits());
    // It stays once resolved, whatever is added.
    lazy.add_sphere(DVec3::new(0.0, 0.0, 1.0), 0.1 * R, RHO);
    lazy.step().unwrap();
    assert_eq!(lazy.dt().to_bits(), expected.to_bits());
    // A fixed step above the limit is refused where the policy is resolved, and keeps being.
    let mut refused = on_plane_with(10.0, TimeStep::Fixed(1.2 * limit));
    for _ in 0..2 {
        assert!(matches!(
            refused.step(),
            Err(DemError::StepAboveLimit { .. })
        ));
    }
    assert!(matches!(
        refused.run_for(1e-3),
        Err(DemError::StepAboveLimit { .. })
    ));
    assert_eq!(refused.steps(), 0);
    // The coordination the policy assumes.
    let mut three = on_plane_with(10.0, auto).with_coordination(3);
    assert_eq!(three.coordination(), 3);
    assert_eq!(three.resolve().unwrap(), 0.5 * three.stability_limit(3).dt);
    assert!(three.dt() < expected);
}

#[test]
fn one_contact_limit_is_the_smaller_of_the_two_mode_limits() {
    let e = on_plane(10.0, 1e-7);
    let m = e.mass(0);
    let limit = e.stability_limit(1);
    let normal = critical_dt_damped(K, m, 0.5).unwrap();
    let spin = critical_dt_tangential(K, m, 0.5).unwrap();
    eprintln!(
        "limit {:.4e} s ({}); normal {normal:.4e}, slip-spin {spin:.4e}",
        limit.dt, limit.mode
    );
    // The same closed forms evaluated two ways: rounding only.
    assert!((limit.dt / normal.min(spin) - 1.0).abs() < 1e-12);
    assert_eq!(limit.mode, "tangential (slip-spin)");
}

/// Runs `steps` steps; Ok(max speed) or the error.
fn run(e: &mut Engine<LinearCoulomb>, steps: usize) -> Result<f64, DemError> {
    let mut vmax: f64 = 0.0;
    for _ in 0..steps {
        e.step()?;
        vmax = vmax.max(e.velocity(0).length());
    }
    Ok(vmax)
}

#[test]
fn below_the_limit_is_stable_above_it_blows_up_with_an_error_not_nan() {
    // μ so large that Coulomb slip never caps the slip–spin mode: the linear stability alone.
    let mu = 1e12;
    let limit = on_plane(mu, 1e-7).stability_limit(1).dt;
    // 0.98 of the limit: bounded (the nudge of 1.4 mm/s only decays).
    let mut e = on_plane(mu, 0.98 * limit);
    let vmax = run(&mut e, 200_000).expect("stable below the limit");
    assert!(vmax < 2e-3, "vmax {vmax}");
    // 1.02 of the limit: the slip–spin mode grows geometrically; the engine stops it.
    let mut e = on_plane(mu, 1.02 * limit);
    match run(&mut e, 200_000) {
        Err(DemError::Unstable {
            body, time, what, ..
        }) => {
            eprintln!("1.02 × limit: stopped at t = {time:.3e} s: {what}");
            assert_eq!(body, 0);
            assert!(e.position(0).is_finite() || what == "non-finite state");
        }
        other => panic!("expected a blow-up error, got {other:?}"),
    }
}

#[test]
fn the_growth_check_alone_stops_the_same_blow_up_a_few_checks_later() {
    // 1.02 × the limit in the slip–spin mode: no overlap grows, so only the energy check can
    // stop the run before the state overflows. The guard (external work only, no dissipation)
    // must stop it too, no earlier than the whole account (it counts less energy as created)
    // and within a few checks of it: the mode grows geometrically, so the dissipation the
    // guard leaves out delays it by a fixed number of e-foldings, not by a fraction of the run.
    let mu = 1e12;
    let limit = on_plane(mu, 1e-7).stability_limit(1).dt;
    let stopped_at = |mode| {
        let mut e = on_plane(mu, 1.02 * limit);
        e.set_energy(mode);
        match run(&mut e, 400_000) {
            Err(DemError::Unstable { what, .. }) => {
                assert!(what.contains("energy growing"), "{mode:?}: {what}");
                e.steps()
            }
            other => panic!("{mode:?}: expected the growth check to stop it, got {other:?}"),
        }
    };
    let (account, guard) = (
        stopped_at(EnergyMode::Account),
        stopped_at(EnergyMode::Guard),
    );
    eprintln!("stopped after {account} steps (account), {guard} (guard)");
    assert!(
        guard >= account,
        "the guard stopped first: {guard} < {account}"
    );
    // Measured: both stop at their second check (256 steps). The bound allows 20 more checks
    // (2,560 steps) for the guard, so that a change in the check's rule that loosens it much
    // fails here while one extra check of delay does not.
    assert!(guard - account <= 20 * 128, "{account} against {guard}");
}

#[test]
fn a_set_step_above_the_limit_is_refused_with_the_limit_in_the_message() {
    let mut e = on_plane(10.0, 1e-7);
    let limit = e.stability_limit(1).dt;
    let err = e
        .set_time_step(TimeStep::Fixed(1.2 * limit), 1)
        .unwrap_err();
    let text = err.to_string();
    eprintln!("{text}");
    assert!(matches!(err, DemError::StepAboveLimit { .. }));
    assert!(text.contains(&format!("{limit:e}")), "{text}");
    // Below it is accepted; Unchecked takes anything positive; Auto takes the fraction.
    assert_eq!(
        e.set_time_step(TimeStep::Fixed(0.9 * limit), 1).unwrap(),
        0.9 * limit
    );
    assert_eq!(
        e.set_time_step(TimeStep::Unchecked(3.0 * limit), 1)
            .unwrap(),
        3.0 * limit
    );
    let auto = e.set_time_step(TimeStep::Auto { safety: 0.5 }, 1).unwrap();
    assert!((auto / limit - 0.5).abs() < 1e-12);
    assert!(e.set_time_step(TimeStep::Auto { safety: 1.5 }, 1).is_err());
    assert!(e.set_time_step(TimeStep::Fixed(f64::NAN), 1).is_err());
}

/// The paper's pocket: three contacts. The summed-stiffness estimate is a lower bound of the
/// true limit (Gershgorin on the coupled modes); measure where the grain really blows up and
/// show the estimate is safe and within a factor of 2 of it.
#[test]
fn pocket_limit_is_safe_and_not_far_below_the_measured_one() {
    let d: f64 = 0.008;
    let c = d / 3f64.sqrt();
    let centres = vec![
        DVec3::new(-c, 0.0, 0.0),
        DVec3::new(0.5 * c, 0.5 * d, 0.0),
        DVec3::new(0.5 * c, -0.5 * d, 0.0),
    ];
    let make = |dt: f64| {
        let bed = FixedSpheres::new(centres.clone(), vec![0.5 * d; 3]);
        // μ so large that Coulomb slip never caps a mode: the linear stability alone.
        let mut e = Engine::new(table1(1e12), bed, G, TimeStep::Unchecked(dt));
        let rest = (d * d - c * c).sqrt();
        e.add_sphere(DVec3::new(0.0, 0.0, rest - 2e-10), 0.5 * d, RHO);
        e.set_velocity(0, DVec3::new(1e-4, 5e-5, 0.0));
        e.set_angular_velocity(0, DVec3::new(0.0, 0.3, 0.1));
        e
    };
    let e = make(1e-8);
    // Touching all three at rest: the limit counts three contacts.
    let limit = e.stability_limit(3);
    assert_eq!(limit.contacts, 3);
    let stable = |f: f64| run(&mut make(f * limit.dt), 100_000).is_ok();
    assert!(stable(0.98), "unstable below the estimate");
    // Bisect the measured limit between 1 and 4 times the estimate.
    let (mut lo, mut hi) = (1.0, 4.0);
    assert!(!stable(hi));
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) { lo = mid } else { hi = mid }
    }
    eprintln!(
        "pocket: estimate {:.4e} s ({}), measured limit {:.3}× it; 2√(m/k) = {:.4e} s",
        limit.dt,
        limit.mode,
        lo,
        2.0 * (e.mass(0) / K).sqrt()
    );
    assert!(lo < 2.0, "estimate {lo}× below the measured limit");
}
