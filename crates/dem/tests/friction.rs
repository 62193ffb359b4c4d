//! The friction watch (`Engine::track_friction`): the largest |F_t| / (μ |F_n|) of a run and the
//! time above 1, on the paper's pocket pushed hard enough to slip (F/W = 10, friction demand
//! 0.64 > μ = 0.5), under the three sliding conventions; watching changes nothing in the motion.

mod common;

use common::{DENSITY, Scene, pushed, scene_with, table1};
use entrain_contact::{CapNormal, LinearCoulomb, Sliding};
use entrain_dem::{ABOVE_ONE_SLACK, Engine, FixedSpheres, RunControl, TimeStep};
use glam::DVec3;

/// The Table 1 law with another sliding convention and cap normal force.
fn law(sliding: Sliding, cap_normal: CapNormal) -> LinearCoulomb {
    let mut l = table1(1e8, 0.5);
    l.tangential = l
        .tangential
        .with_sliding(sliding)
        .with_cap_normal(cap_normal);
    l
}

/// The first 2 ms of the push at F/W = 10 for 0.6 ms (about the crest's critical pulse), with
/// the friction watched or not.
fn push(s: &Scene, watch: bool) -> (Engine<LinearCoulomb>, entrain_dem::Outcome) {
    let f = 10.0 * s.pivot.weight;
    let mut e = pushed(s, f, 6e-4);
    e.track_friction(watch);
    let control = RunControl {
        duration: 2e-3,
        watch: Some(s.watch.clone()),
        ..RunControl::default()
    };
    let out = e.run(&control).unwrap();
    (e, out)
}

#[test]
fn the_friction_ratio_shows_each_convention_and_costs_the_motion_nothing() {
    let step = TimeStep::Fixed(4e-7);
    for (sliding, cap_normal) in [
        (Sliding::FullDashpot, CapNormal::Spring),
        (Sliding::NoDashpot, CapNormal::Total),
        (Sliding::CapSum, CapNormal::Total),
    ] {
        let s = scene_with(1.0, law(sliding, cap_normal), step);
        let (watched, out) = push(&s, true);
        let (plain, unwatched) = push(&s, false);
        // The watch reads the forces; it never changes them.
        assert_eq!(watched.position(0), plain.position(0));
        assert_eq!(watched.angular_velocity(0), plain.angular_velocity(0));
        assert_eq!(unwatched.friction, None);
        let used = out.friction.expect("watched");
        eprintln!(
            "{sliding:?} + {cap_normal:?}: largest |F_t|/(μ|F_n|) {:.3}, {:.1} µs above 1",
            used.max_ratio,
            1e6 * used.time_above
        );
        match sliding {
            // The dashpot in full while sliding pushes the force far past the limit.
            Sliding::FullDashpot => assert!(used.max_ratio > 2.0 && used.time_above > 0.0),
            // Dashpot off while sliding, limit on the whole normal force: at the limit while
            // sliding, but the dashpot still adds to a sticking spring near the limit.
            Sliding::NoDashpot => assert!(used.max_ratio > 1.0),
            // Spring and dashpot capped together at μ|F_n|: Coulomb holds at every step.
            Sliding::CapSum => {
                assert!(used.max_ratio <= 1.0 + ABOVE_ONE_SLACK, "{used:?}");
                assert_eq!(used.time_above, 0.0);
            }
        }
    }
}

/// A frictionless law and a resting grain: nothing to read.
#[test]
fn a_frictionless_law_reads_zero() {
    let law = entrain_contact::Law::normal_only(
        entrain_contact::LinearNormal::new(1e8, 0.5, entrain_contact::Tension::Allowed).unwrap(),
    );
    let mut e = Engine::new(
        law,
        FixedSpheres::new(vec![DVec3::ZERO], vec![0.004]),
        DVec3::new(0.0, 0.0, -9.81),
        TimeStep::Auto { safety: 0.5 },
    );
    e.add_sphere(DVec3::new(0.0, 0.0, 0.00799), 0.004, DENSITY);
    e.track_friction(true);
    e.run_for(1e-3).unwrap();
    let used = e.friction_use().unwrap();
    assert_eq!((used.max_ratio, used.time_above), (0.0, 0.0));
}

/// A scene of one body takes its own path through a step (no loop over bodies, no pair search);
/// its arithmetic is the general path's: the same grain pushed in a pocket, alone or with a
/// second grain resting far away (so no pair ever forms), follows the same trajectory to the
/// last bit, with the energy account and the friction watch on.
#[test]
fn a_lone_body_steps_as_the_general_path_does() {
    let d = 0.008;
    let (centres, rest) = entrain_dem::scenes::hex_layer(20, d);
    let far = centres[21] + DVec3::new(0.5 * d, 0.3 * d, 0.8 * d);
    let count = centres.len();
    let make = |second: bool| {
        let mut e = Engine::new(
            table1(1e8, 0.5),
            FixedSpheres::new(centres.clone(), vec![0.5 * d; count]),
            DVec3::new(0.0, 0.0, -9.81),
            TimeStep::Fixed(3e-7),
        );
        e.add_sphere(rest, 0.5 * d, DENSITY);
        if second {
            e.add_sphere(far, 0.5 * d, DENSITY);
        }
        e.track_friction(true);
        e.add_force(entrain_dem::ExternalForce {
            body: 0,
            direction: DVec3::X,
            history: entrain_pivot::Forcing::rectangular(0.3, 2e-3).unwrap(),
            start: 0.0,
        });
        e
    };
    let (mut alone, mut pair) = (make(false), make(true));
    for _ in 0..20 {
        alone.run_for(2e-4).unwrap();
        pair.run_for(2e-4).unwrap();
        assert_eq!(alone.position(0), pair.position(0));
        assert_eq!(alone.velocity(0), pair.velocity(0));
        assert_eq!(alone.angular_velocity(0), pair.angular_velocity(0));
        assert_eq!(alone.force(0), pair.force(0));
    }
    assert_eq!(
        pair.pair_stats().0,
        0,
        "the second grain stays out of reach"
    );
    assert!(
        (alone.position(0) - rest).length() > 1e-4,
        "the grain moved"
    );
}
