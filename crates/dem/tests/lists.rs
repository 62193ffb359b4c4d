//! Neighbour lists and what depends on them: the Verlet skin changes how often lists are rebuilt
//! and how many candidates a step checks, never a result (open contacts carry their histories
//! through a rebuild); contact events open and close in turn; orientations, when integrated,
//! follow the spin.

mod common;

use common::{pushed, scene};
use entrain_contact::glam::{DQuat, DVec3};
use entrain_contact::{Law, LinearNormal, Tension};
use entrain_dem::scenes::settling_box;
use entrain_dem::{
    ContactEvent, DemError, Engine, FixedSpheres, Partner, Recorders, RunControl, TimeStep,
};

/// The grain of the paper's scene pushed out of its pocket (F/W = 5 for one free-fall time, far
/// above the threshold) and followed for `steps` steps: positions and spins, bit for bit.
fn rolled_out(skin: Option<f64>, steps: usize) -> (Vec<[u64; 6]>, f64) {
    let s = scene(1e8, 0.5, TimeStep::default());
    let weight = s.engine.mass(0) * s.engine.gravity().length();
    let mut e = pushed(&s, 5.0 * weight, s.pivot.free_fall_time());
    if let Some(skin) = skin {
        e.set_skin(skin).unwrap();
    }
    let start = e.position(0);
    let mut bits = vec![];
    for k in 0..steps {
        e.step().unwrap();
        if k % 50 == 0 {
            let (p, w) = (e.position(0), e.angular_velocity(0));
            bits.push([p.x, p.y, p.z, w.x, w.y, w.z].map(f64::to_bits));
        }
    }
    (bits, (e.position(0) - start).length())
}

#[test]
fn the_skin_never_changes_a_result() {
    let s = scene(1e8, 0.5, TimeStep::default());
    let r = 0.5 * 0.008;
    assert_eq!(s.engine.skin(), 0.1 * r, "the default skin");
    let steps = 40_000;
    let (default, travelled) = rolled_out(None, steps);
    // Rolled through several lists: a rebuild every half skin (0.2 mm by default, 0.02 mm for
    // the thin skin below) travelled.
    assert!(travelled > 3e-3, "the grain moved only {travelled:e} m");
    for skin in [0.01 * r, 0.5 * r, 2.0 * r] {
        let (other, _) = rolled_out(Some(skin), steps);
        assert_eq!(other, default, "skin {skin:e} m changed the trajectory");
    }
}

/// Each partner's events alternate, opened first; returns how many contacts are left open.
fn check_alternation(events: &[ContactEvent]) -> usize {
    let mut open = std::collections::BTreeMap::<(usize, Partner), bool>::new();
    for c in events {
        let key = (c.body, c.partner);
        let was = open.insert(key, c.opened).unwrap_or(false);
        assert_ne!(was, c.opened, "{key:?}: two {} in a row", c.opened);
    }
    open.values().filter(|o| **o).count()
}

#[test]
fn the_skin_of_mobile_pairs_never_changes_a_result_either() {
    // Many grains, walls and mobile–mobile pairs: the pair list is rebuilt with the new reach.
    // A skin of 10⁻⁸ m is thinner than a step's travel, so the list is rebuilt every step and
    // touching pairs can leave it between two steps: their closings must still be recorded.
    let run = |skin: Option<f64>| {
        let mut e = settling_box(300);
        if let Some(skin) = skin {
            e.set_skin(skin).unwrap();
        }
        let out = e.run(&with_events(1500.0 * e.dt())).unwrap();
        let bits: Vec<_> = (0..e.len())
            .map(|i| e.position(i).to_array().map(f64::to_bits))
            .collect();
        check_alternation(&out.records.contacts);
        let mobile_events = out
            .records
            .contacts
            .iter()
            .filter(|c| matches!(c.partner, Partner::Mobile(_)))
            .count();
        (
            bits,
            e.energy().slip.to_bits(),
            e.pair_stats().0,
            out.records.contacts.len(),
            mobile_events,
        )
    };
    let (default, slip, pairs, events, mobile) = run(None);
    assert!(
        pairs > 100,
        "the grains should be crowding by now ({pairs} pairs)"
    );
    assert!(f64::from_bits(slip) > 0.0, "friction should have acted");
    assert!(
        mobile > 10,
        "grains should have touched each other ({mobile} events)"
    );
    for skin in [1e-8, 1e-4, 3e-3] {
        let (other, other_slip, other_pairs, other_events, _) = run(Some(skin));
        eprintln!("skin {skin:e} m: {other_pairs} candidate pairs (default {pairs})");
        assert_eq!(other, default, "skin {skin:e} m changed the positions");
        assert_eq!(other_slip, slip, "skin {skin:e} m changed the slip energy");
        assert_eq!(
            other_events, events,
            "skin {skin:e} m changed the contact events"
        );
    }
}

#[test]
fn a_skin_must_be_positive_and_finite() {
    let mut e = scene(1e8, 0.5, TimeStep::default()).engine;
    for bad in [0.0, -1e-4, f64::NAN, f64::INFINITY] {
        match e.set_skin(bad) {
            Err(DemError::BadInput { field: "skin", .. }) => {}
            other => panic!("skin {bad}: {other:?}"),
        }
    }
}

#[test]
fn orientation_follows_a_steady_spin_when_tracked() {
    // A free sphere (no gravity, nothing to touch) spinning at ω about a tilted axis turns by
    // |ω| t. The step's first-order quaternion update turns by 2 atan(|ω| dt / 2) per step, short
    // by (|ω| dt)³/12: over 10⁴ steps of 10⁻⁴ rad that is 8·10⁻¹⁰ rad, so 10⁻⁸ rad is the bound.
    let law = Law::normal_only(LinearNormal::new(1e8, 0.0, Tension::Allowed).unwrap());
    let bed = FixedSpheres::new(vec![DVec3::new(1.0, 0.0, 0.0)], vec![0.004]);
    let mut e = Engine::new(law, bed, DVec3::ZERO, TimeStep::Unchecked(1e-5));
    e.add_sphere(DVec3::ZERO, 0.004, 2650.0);
    let omega = DVec3::new(1.0, 2.0, -2.0) / 3.0 * 10.0;
    e.set_angular_velocity(0, omega);
    assert_eq!(e.orientation(0), None, "not integrated unless asked");
    e.track_orientation(true);
    for _ in 0..10_000 {
        e.step().unwrap();
    }
    let q = e.orientation(0).unwrap();
    let expected = DQuat::from_scaled_axis(omega * e.time());
    let (axis, angle) = q.to_axis_angle();
    let (axis0, angle0) = expected.to_axis_angle();
    assert!((angle - angle0).abs() < 1e-8, "angle {angle} vs {angle0}");
    assert!((axis - axis0).length() < 1e-12, "axis {axis} vs {axis0}");
    assert!((q.length() - 1.0).abs() < 1e-15);
    // Off again: the orientation is no longer reported (nor integrated); on once more, it
    // counts from there.
    e.track_orientation(false);
    assert_eq!(e.orientation(0), None);
    e.step().unwrap();
    e.track_orientation(true);
    assert_eq!(e.orientation(0), Some(DQuat::IDENTITY));
}

/// Runs with contact events recorded.
fn with_events(duration: f64) -> RunControl {
    RunControl {
        duration,
        record: Recorders {
            contacts: true,
            ..Recorders::default()
        },
        ..RunControl::default()
    }
}

#[test]
fn a_resting_grain_opens_its_three_contacts_once() {
    // The settled grain touches its three pocket spheres: three openings at the first step,
    // then nothing for 2 ms (4,000 steps) of rest.
    let mut e = scene(1e8, 0.5, TimeStep::default()).engine;
    let out = e.run(&with_events(2e-3)).unwrap();
    let events = &out.records.contacts;
    assert_eq!(events.len(), 3, "{events:?}");
    assert!(events.iter().all(|c| c.opened && c.body == 0));
    let mut partners: Vec<_> = events.iter().map(|c| c.partner).collect();
    partners.dedup();
    assert_eq!(partners.len(), 3);
    assert!(partners.iter().all(|p| matches!(p, Partner::Fixed(_))));
}

#[test]
fn contact_events_alternate_and_end_where_the_contacts_are() {
    // A grain rolling over the bed opens and closes many contacts:
    // for each partner the events must alternate, opened first, and those left open at the end
    // must be exactly the contacts open then. Repeated or lost events break one or the other.
    let s = scene(1e8, 0.5, TimeStep::default());
    let weight = s.engine.mass(0) * s.engine.gravity().length();
    // The paper's three-pocket push (F/W 4 for 0.22 t_ff, Fig. 11d), followed for 6 t_ff.
    let mut e = pushed(&s, 4.0 * weight, 0.22 * s.pivot.free_fall_time());
    let out = e.run(&with_events(6.0 * s.pivot.free_fall_time())).unwrap();
    eprintln!("{} events", out.records.contacts.len());
    let events = &out.records.contacts;
    assert!(
        events
            .iter()
            .all(|c| matches!(c.partner, Partner::Fixed(_))),
        "only the bed here"
    );
    let still_open = check_alternation(events);
    let closes = events.iter().filter(|c| !c.opened).count();
    assert!(
        closes >= 6,
        "the grain should have left several contacts ({closes})"
    );
    assert_eq!(still_open, e.contacts_with_history(0));
    assert!(events.windows(2).all(|w| w[0].time <= w[1].time));
}

#[test]
fn a_larger_sphere_added_later_widens_the_skin_and_redoes_the_lists() {
    // A 1 mm grain 0.15 mm from a 1 mm bed sphere is no candidate with the 0.1 mm skin. Adding a
    // 20 mm sphere far away widens the default skin to 2 mm; the grain then moves into contact
    // by less than the new half skin. Lists made with the old reach must be redone, or the
    // contact is missed and the grain feels nothing.
    let law = Law::normal_only(LinearNormal::new(1e6, 0.0, Tension::Allowed).unwrap());
    let bed = FixedSpheres::new(vec![DVec3::ZERO], vec![1e-3]);
    let mut e = Engine::new(law, bed, DVec3::ZERO, TimeStep::Unchecked(1e-7));
    e.add_sphere(DVec3::new(2.15e-3, 0.0, 0.0), 1e-3, 2650.0);
    e.step().unwrap();
    assert_eq!(e.candidates(0), 0);
    e.add_sphere(DVec3::new(1.0, 0.0, 0.0), 20e-3, 2650.0);
    assert_eq!(e.skin(), 2e-3);
    e.set_position(0, DVec3::new(1.99e-3, 0.0, 0.0));
    e.step().unwrap();
    assert!(
        e.velocity(0).x > 0.0,
        "the overlap must push the grain away"
    );
    // A skin set by hand stays as set.
    e.set_skin(1e-4).unwrap();
    e.add_sphere(DVec3::new(-1.0, 0.0, 0.0), 30e-3, 2650.0);
    assert_eq!(e.skin(), 1e-4);
}
