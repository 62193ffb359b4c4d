//! The calm region of a run (`Engine::run`): while the watched grain stays where none of its
//! tests can change what the run has noted, the tests are skipped. These runs on the paper's
//! pocket compare `run` with `run_testing_every_step`, which makes every test at every step:
//! the outcomes must be the same bit for bit (a shortcut that changed a single λ_max, time or
//! sample would show here), and the shortcut must actually be taken where the grain settles.

mod common;

use common::{Scene, pushed, scene};
use entrain_contact::LinearCoulomb;
use entrain_dem::{
    Engine, ExternalForce, Goal, Outcome, Recorders, RunControl, Stop, StopReason, TimeStep,
};
use entrain_pivot::{Forcing, reference};

/// Everything at rest as a Run study asks it (speed and spin below 1e-3 of √(g d) and √(g/d)
/// for 0.2 t_ff).
fn at_rest(s: &Scene) -> Stop {
    let (g, d) = (s.pivot.gravity, s.pivot.diameter);
    Stop::AtRest {
        speed: 1e-3 * (g * d).sqrt(),
        spin: 1e-3 * (g / d).sqrt(),
        duration: 0.2 * s.pivot.free_fall_time(),
    }
}

/// The outcome with the wall-clock time and the calm count set aside, printed with every bit
/// that matters (`{:?}` tells −0 from +0 and prints every digit of each f64).
fn key(o: &Outcome) -> String {
    let o = Outcome {
        wall_seconds: 0.0,
        calm_steps: 0,
        ..o.clone()
    };
    format!("{o:?}")
}

/// Both runs of a pulse (F/W, T/t_ff) under these stops and recorders; returns the outcome of
/// `run` after checking that the exhaustive run gives the same.
fn both(s: &Scene, fw: f64, t: f64, stops: Vec<Stop>, record: Recorders, tff: f64) -> Outcome {
    let tf = s.pivot.free_fall_time();
    let engine = pushed(s, fw * s.pivot.weight, t * tf);
    compare(
        s,
        &engine,
        stops,
        record,
        tff,
        &format!("F/W {fw}, T {t} t_ff"),
    )
}

/// The settled scene pushed twice along the flow: (F/W, T/t_ff) now and (F/W, T/t_ff) after
/// `delay` t_ff. The second push finds the grain where the first left it, inside a calm region
/// made while it settled, and must take it past what the first reached.
fn pushed_twice(
    s: &Scene,
    first: (f64, f64),
    second: (f64, f64),
    delay: f64,
) -> Engine<LinearCoulomb> {
    let tf = s.pivot.free_fall_time();
    let mut e = pushed(s, first.0 * s.pivot.weight, first.1 * tf);
    e.add_force(ExternalForce {
        body: 0,
        direction: s.watch.flow,
        history: Forcing::rectangular(second.0 * s.pivot.weight, second.1 * tf).unwrap(),
        start: e.time() + delay * tf,
    });
    e
}

/// `run` and `run_testing_every_step` of copies of `engine`; returns the outcome of `run` after
/// checking that the exhaustive run gives the same.
fn compare(
    s: &Scene,
    engine: &Engine<LinearCoulomb>,
    stops: Vec<Stop>,
    record: Recorders,
    tff: f64,
    what: &str,
) -> Outcome {
    let control = RunControl {
        duration: tff * s.pivot.free_fall_time(),
        stops,
        watch: Some(s.watch.clone()),
        record,
    };
    let fast = engine.clone().run(&control).unwrap();
    let exact = engine.clone().run_testing_every_step(&control).unwrap();
    assert_eq!(exact.calm_steps, 0);
    assert_eq!(key(&fast), key(&exact), "{what}, stops {:?}", control.stops);
    eprintln!(
        "{what}: {:?} after {} steps, {} calm; λ_max {:.4}, {} pockets, crest at {:?}",
        fast.reason, fast.steps, fast.calm_steps, fast.lambda_max, fast.pockets, fast.crest_time
    );
    fast
}

/// All recorders on, as a Run study has them.
fn recorded(s: &Scene) -> Recorders {
    let every = 0.01 * s.pivot.free_fall_time();
    Recorders {
        trajectory: Some(every),
        bodies: vec![0],
        energies: Some(every),
        contacts: true,
    }
}

#[test]
fn a_run_study_settling_back_is_the_same_with_and_without_the_calm_region() {
    let s = scene(1e8, 0.5, TimeStep::default());
    // Fig. 11a's pulse (F/W = 2 for 0.05 t_ff): the grain rocks and settles back.
    let out = both(&s, 2.0, 0.05, vec![at_rest(&s)], recorded(&s), 40.0);
    assert_eq!(out.reason, StopReason::AtRest);
    assert!(out.lambda_max > 0.0 && out.pockets == 0);
    // The shortcut is what the run mostly takes once the grain is back (measured: 95 % of
    // its steps); below half would mean the region is far smaller than the margins allow.
    assert!(
        out.calm_steps * 2 > out.steps,
        "{} calm of {}",
        out.calm_steps,
        out.steps
    );
}

#[test]
fn goals_pockets_and_leaving_are_decided_the_same() {
    let s = scene(1e8, 0.5, TimeStep::default());
    let tf = s.pivot.free_fall_time();
    let critical = reference::rectangular_duration(&s.pivot, 2.0 * s.pivot.weight, 1.0).unwrap();
    let t_crit = critical / tf;
    let d = s.pivot.diameter;
    for (t, stops) in [
        // Below λ = 0.27, at it, to the crest, one and three pockets, leaving by a radius.
        (
            0.5 * t_crit,
            vec![Stop::Reached(Goal::Lambda(0.27)), at_rest(&s)],
        ),
        (1.5 * t_crit, vec![Stop::Reached(Goal::Lambda(0.27))]),
        (1.2 * t_crit, vec![Stop::Reached(Goal::Crest), at_rest(&s)]),
        (
            1.5 * t_crit,
            vec![Stop::Reached(Goal::Pockets(1)), at_rest(&s)],
        ),
        (
            3.0 * t_crit,
            vec![Stop::Reached(Goal::Pockets(3)), at_rest(&s)],
        ),
        (
            0.9 * t_crit,
            vec![Stop::Reached(Goal::LeftPocket(0.05 * d)), at_rest(&s)],
        ),
        (1.3 * t_crit, vec![Stop::Reached(Goal::LeftPocket(0.5 * d))]),
        // Never leaving by half a diameter: the distance bounds the calm region all along.
        (
            0.5 * t_crit,
            vec![Stop::Reached(Goal::LeftPocket(0.5 * d)), at_rest(&s)],
        ),
        // No stop: the time limit, the grain rocking and settling on.
        (0.7 * t_crit, vec![]),
    ] {
        both(&s, 2.0, t, stops, Recorders::default(), 20.0);
    }
}

#[test]
fn runs_that_read_the_energy_or_the_angle_make_every_test() {
    let s = scene(1e8, 0.5, TimeStep::default());
    for stops in [
        vec![Stop::Reached(Goal::Crest), Stop::OutOfEnergy],
        vec![Stop::Reached(Goal::Crest), Stop::FallingBack, at_rest(&s)],
    ] {
        let out = both(&s, 2.0, 0.05, stops, Recorders::default(), 20.0);
        assert_eq!(out.calm_steps, 0, "{:?}", out.reason);
    }
}

/// Pulses of many strengths and lengths around the threshold, with the stops a Run study and a
/// pocket count use, on the paper's pocket and on a grain with little friction (it slips, so
/// its centre wanders in ways the rolling one does not).
#[test]
fn pulses_around_the_threshold_are_the_same() {
    for mu in [0.5, 0.05] {
        let s = scene(1e8, mu, TimeStep::default());
        let tf = s.pivot.free_fall_time();
        for fw in [1.2, 3.0, 8.0] {
            let f = fw * s.pivot.weight;
            let t_crit = reference::rectangular_duration(&s.pivot, f, 1.0).unwrap() / tf;
            for scale in [0.3, 0.97, 1.03, 2.0] {
                let stops = vec![Stop::Reached(Goal::Pockets(2)), at_rest(&s)];
                both(&s, fw, scale * t_crit, stops, recorded(&s), 15.0);
            }
        }
    }
}

/// A second push after the grain has settled from the first: it starts inside the calm region
/// and climbs past the first's λ_max, the first's largest displacement and (the last two) the
/// crest. A region even a few times too large would miss the new peak or the crest's time.
#[test]
fn a_second_push_from_inside_the_calm_region_is_followed_exactly() {
    let s = scene(1e8, 0.5, TimeStep::default());
    let tf = s.pivot.free_fall_time();
    let critical = reference::rectangular_duration(&s.pivot, 2.0 * s.pivot.weight, 1.0).unwrap();
    let t_crit = critical / tf;
    let d = s.pivot.diameter;
    for (second, stops) in [
        (0.55, vec![at_rest(&s)]),
        (
            0.8,
            vec![Stop::Reached(Goal::LeftPocket(0.2 * d)), at_rest(&s)],
        ),
        (1.1, vec![Stop::Reached(Goal::Pockets(1)), at_rest(&s)]),
        (1.5, vec![Stop::Reached(Goal::Pockets(3)), at_rest(&s)]),
    ] {
        let e = pushed_twice(&s, (2.0, 0.5 * t_crit), (2.0, second * t_crit), 3.0);
        let what = format!("second push {second} T_crit");
        let out = compare(&s, &e, stops, recorded(&s), 20.0, &what);
        assert!(out.calm_steps > 0, "{what}: never calm");
    }
}
