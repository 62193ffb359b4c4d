//! A long record in spans, and a lift: the spans of a record against one run over it, and a
//! constant lift against the same pocket under weaker gravity (the rolling equation cannot tell
//! a lift L from a weight W − L; neither can the supports).

use entrain_pivot::{
    Forcing, Options, Pivot, Pocket, Setting, State, TurbulentRecord, simulate, simulate_span,
    simulate_with_lift,
};
use glam::DVec3;

fn pocket(gravity: f64) -> Pivot {
    let mut setting = Setting::horizontal(0.0, 7850.0).unwrap();
    setting.gravity = DVec3::new(0.0, 0.0, -gravity);
    Pivot::from_pocket(&Pocket::tetrahedral(0.008, 0.008).unwrap(), &setting).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// A turbulent record that rocks the grain many times without entraining it.
fn rocking_record(p: &Pivot) -> Forcing {
    let record = TurbulentRecord {
        mean_force: 0.18 * p.weight,
        intensity: 0.30,
        integral_time: 0.2 * p.free_fall_time(),
        dt: 0.01 * p.free_fall_time(),
        duration: 40.0 * p.free_fall_time(),
        seed: 7,
    };
    Forcing::Tabulated(record.generate().unwrap())
}

/// Cut into twelve spans, the record gives the motion of one run over it: the end state and the
/// highest point agree to 1e-7 (the adaptive steps restart at each cut, each step's local error
/// being held to the integrator's 1e-10 relative; the rocking grain seats again and again, and
/// each seating erases what went before, so the error does not grow from span to span).
#[test]
fn spans_give_the_motion_of_one_run() {
    let p = pocket(9.81);
    let forcing = rocking_record(&p);
    let end = forcing.end();
    let options = Options::default();
    let whole = simulate_span(&p, &forcing, None, State::at_rest(&p, 0.0), end, &options).unwrap();
    assert!(whole.crest_time.is_none());
    assert!(
        p.mobility_at(whole.theta_max) > 0.05,
        "the record must rock the grain: λ = {}",
        p.mobility_at(whole.theta_max)
    );
    let mut state = State::at_rest(&p, 0.0);
    let mut theta_max = p.theta0;
    for k in 1..=12 {
        let until = end * k as f64 / 12.0;
        let span = simulate_span(&p, &forcing, None, state, until, &options).unwrap();
        theta_max = theta_max.max(span.theta_max);
        state = span.end;
    }
    assert!(rel(state.t, end) < 1e-12);
    let climb = p.theta_crest - p.theta0;
    assert!(
        ((state.theta - whole.end.theta) / climb).abs() < 1e-7,
        "{state:?} vs {:?}",
        whole.end
    );
    assert!(((theta_max - whole.theta_max) / climb).abs() < 1e-7);
}

/// A span from rest over a pulse that entrains crosses the crest when a whole run does (to the
/// integrator's 1e-10 relative), and ends at the landing.
#[test]
fn a_span_sees_the_crest_of_a_whole_run() {
    let p = pocket(9.81);
    let pulse = Forcing::rectangular(1.5 * p.weight, 0.6 * p.free_fall_time()).unwrap();
    let run = simulate(&p, &pulse, &Options::default()).unwrap();
    let tc = run.crest_time.expect("the pulse entrains");
    let span = simulate_span(
        &p,
        &pulse,
        None,
        State::at_rest(&p, 0.0),
        50.0 * p.free_fall_time(),
        &Options::default(),
    )
    .unwrap();
    assert!(rel(span.crest_time.unwrap(), tc) < 1e-9);
    assert!(rel(span.landing_time.unwrap(), run.landing_time.unwrap()) < 1e-9);
    assert!(span.end.t >= span.landing_time.unwrap());
}

/// A constant lift L is the weight W − L: the same pulse on the pocket under gravity
/// g (1 − L/W) gives the same motion to 1e-9 (both runs take the same steps up to the time
/// scale, which differs with the weight; the integrators hold 1e-10 relative per step).
#[test]
fn a_constant_lift_is_a_lighter_weight() {
    let p = pocket(9.81);
    let share = 0.4;
    let lighter = pocket(9.81 * (1.0 - share));
    let lift = Forcing::rectangular(share * p.weight, 1e3 * p.free_fall_time()).unwrap();
    let force = 0.6 * p.weight;
    let pulse = Forcing::rectangular(force, 0.5 * p.free_fall_time()).unwrap();
    let until = 3.0 * p.free_fall_time();
    let options = Options::default();
    let lifted = simulate_span(
        &p,
        &pulse,
        Some(&lift),
        State::at_rest(&p, 0.0),
        until,
        &options,
    )
    .unwrap();
    let plain = simulate_span(
        &lighter,
        &pulse,
        None,
        State::at_rest(&p, 0.0),
        until,
        &options,
    )
    .unwrap();
    let climb = p.theta_crest - p.theta0;
    assert!(((lifted.theta_max - plain.theta_max) / climb).abs() < 1e-9);
    assert!(((lifted.end.theta - plain.end.theta) / climb).abs() < 1e-9);
    match (lifted.crest_time, plain.crest_time) {
        (Some(a), Some(b)) => assert!(rel(a, b) < 1e-9),
        (None, None) => {}
        other => panic!("{other:?}"),
    }
    // And the lift matters: without it the same pulse lifts the grain less high.
    let unlifted =
        simulate_span(&p, &pulse, None, State::at_rest(&p, 0.0), until, &options).unwrap();
    assert!(unlifted.theta_max < lifted.theta_max);
    // The whole-run form agrees with the span form on the crest.
    let whole = simulate_with_lift(&p, &pulse, Some(&lift), &options).unwrap();
    assert_eq!(whole.crest_time.is_some(), lifted.crest_time.is_some());
}
