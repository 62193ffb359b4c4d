//! Trials side by side (`entrain_dem::lanes::Lanes`) against the same trials run alone
//! (`Engine::run`) on the paper's pocket: every outcome and every final state must be the same
//! bit for bit, for pulses that fall back, reach λ = 0.27, cross the crest, travel one and three
//! pockets (their candidate lists made afresh on the way), slip, and blow up; under the Table 1
//! law and under the other conventions of the tangential and normal laws the lanes compile
//! separately. The tolerance is zero: a lane is the engine's arithmetic in the engine's order,
//! so any difference at all is a wrong operation or a wrong order.

mod common;

use common::{Scene, pushed, scene_with, table1};
use entrain_contact::{
    CapNormal, Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Sliding, Tension,
};
use entrain_dem::lanes::{Lanes, Trials};
use entrain_dem::{DemError, EnergyMode, Engine, Goal, Outcome, RunControl, Stop, TimeStep};

/// The outcome with the wall-clock time set aside, printed with every bit that matters
/// (`{:?}` tells −0 from +0 and prints every digit of each f64).
fn key(o: &Result<Outcome, DemError>) -> String {
    match o {
        Ok(o) => format!(
            "{:?}",
            Outcome {
                wall_seconds: 0.0,
                ..o.clone()
            }
        ),
        Err(e) => format!("error: {e:?}"),
    }
}

/// The engine's state as bits.
fn state(e: &Engine<LinearCoulomb>) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {} {} {:?}",
        e.position(0),
        e.velocity(0),
        e.angular_velocity(0),
        e.force(0),
        e.time(),
        e.steps(),
        e.energy()
    )
}

/// The stops a threshold search gives a trial for each level (the runner's `stops_for`).
fn stops(s: &Scene, goal: Goal) -> Vec<Stop> {
    let mut stops = vec![Stop::Reached(goal), Stop::OutOfEnergy, Stop::FallingBack];
    if matches!(goal, Goal::Pockets(_)) {
        let (g, d) = (s.pivot.gravity, s.pivot.diameter);
        stops.push(Stop::AtRest {
            speed: 1e-3 * (g * d).sqrt(),
            spin: 1e-3 * (g / d).sqrt(),
            duration: 0.2 * s.pivot.free_fall_time(),
        });
    }
    stops
}

/// The settled scene under `law`, its trials under the growth check alone (as a search's).
fn settled(law: LinearCoulomb) -> Scene {
    let mut s = scene_with(1.0, law, TimeStep::Auto { safety: 0.8 });
    s.engine.set_energy(EnergyMode::Guard);
    s
}

/// A run of 20 free-fall times watched for one pocket of travel (and the stops a search
/// gives that level).
fn travel(s: &Scene) -> RunControl {
    RunControl {
        duration: 20.0 * s.pivot.free_fall_time(),
        stops: stops(s, Goal::Pockets(1)),
        watch: Some(s.watch.clone()),
        ..RunControl::default()
    }
}

/// A trial: (F/W, T/t_ff, goal).
type Trial = (f64, f64, Goal);

/// Runs `trials` alone and `N` at a time; panics on the first difference. Returns the outcomes.
fn compare<const N: usize>(s: &Scene, trials: &[Trial]) -> Vec<Result<Outcome, DemError>> {
    let tf = s.pivot.free_fall_time();
    let engine = |&(fw, t, _): &Trial| pushed(s, fw * s.pivot.weight, t * tf);
    let control = |&(_, t, goal): &Trial| RunControl {
        duration: t * tf + 50.0 * tf,
        stops: stops(s, goal),
        watch: Some(s.watch.clone()),
        ..RunControl::default()
    };
    let engines = trials.iter().map(engine).collect();
    let controls = trials.iter().map(control).collect();
    compare_runs::<N>(engines, controls, &format!("{trials:?}"))
}

/// Runs `engines` with `controls` alone and `N` at a time; panics on the first difference.
fn compare_runs<const N: usize>(
    engines: Vec<Engine<LinearCoulomb>>,
    controls: Vec<RunControl>,
    what: &str,
) -> Vec<Result<Outcome, DemError>> {
    let alone: Vec<_> = engines
        .iter()
        .zip(&controls)
        .map(|(e, c)| {
            let mut e = e.clone();
            let out = e.run(c);
            (e, out)
        })
        .collect();
    // In batches of N, each batch run to its end.
    let mut together = vec![];
    for (batch, controls) in engines.chunks(N).zip(controls.chunks(N)) {
        together.extend(Lanes::<N>::run(batch.to_vec(), controls).unwrap());
    }
    // Streamed: each lane that frees takes the next run, so runs start at other steps than
    // their neighbours' and lanes are reused.
    let mut streamed: Vec<Option<_>> = (0..engines.len()).map(|_| None).collect();
    let mut trials = Trials::<usize, N>::new(engines[0].clone()).unwrap();
    let mut next = 0;
    while next < engines.len() || !trials.is_idle() {
        while next < engines.len() && trials.free() > 0 {
            let admitted = trials.admit(engines[next].clone(), controls[next].clone(), next);
            if let Some(f) = admitted.map_err(|r| r.why).unwrap() {
                streamed[f.tag] = Some((f.engine, f.outcome));
            }
            next += 1;
        }
        for f in trials.advance(usize::MAX) {
            streamed[f.tag] = Some((f.engine, f.outcome));
        }
    }
    let streamed: Vec<_> = streamed.into_iter().map(Option::unwrap).collect();
    for (how, runs) in [("batches", &together), ("a stream", &streamed)] {
        for (k, ((ea, oa), (el, ol))) in alone.iter().zip(runs).enumerate() {
            let what = format!("trial {k} of {what}, {N} lanes, in {how}");
            assert_eq!(key(oa), key(ol), "{what}: outcome");
            if oa.is_ok() {
                assert_eq!(state(ea), state(el), "{what}: final state");
            }
        }
    }
    alone.into_iter().map(|(_, o)| o).collect()
}

/// Pulses of every kind a threshold search tries on the paper's pocket, under Table 1: the
/// same outcomes and states four, three (a lane left empty), two and eight at a time.
#[test]
fn side_by_side_is_alone_to_the_bit_under_table_1() {
    let s = settled(table1(1e8, 0.5));
    let trials: Vec<Trial> = vec![
        (2.0, 0.02, Goal::Lambda(0.27)),
        (2.0, 0.05, Goal::Lambda(0.27)),
        (1.0, 0.2, Goal::Crest),
        (10.0, 0.03, Goal::Pockets(1)),
        (4.0, 0.22, Goal::Pockets(3)),
        (20.0, 0.01, Goal::Pockets(1)),
        (0.6, 1.0, Goal::Lambda(0.27)),
    ];
    let outcomes = compare::<4>(&s, &trials);
    // The set covers what it says: some trial fell short and some reached, one travelled three
    // pockets (its lists made afresh on the way).
    let ok: Vec<_> = outcomes.iter().map(|o| o.as_ref().unwrap()).collect();
    assert!(ok.iter().any(|o| o.lambda_max < 0.27));
    assert!(ok.iter().any(|o| o.reached(Goal::Lambda(0.27))));
    assert!(ok.iter().any(|o| o.pockets >= 3), "{ok:?}");
    compare::<2>(&s, &trials[..3]);
    compare::<8>(&s, &trials);
}

/// The other conventions, each its own compiled step: no dashpot while sliding with the cap on
/// the total normal force and the tension cut off. Those trials must differ from Table 1's
/// (else the selections the conventions make were never taken: the slider must have slipped,
/// the normal force gone negative) and still match their own engines alone.
#[test]
fn side_by_side_is_alone_to_the_bit_under_the_other_conventions() {
    let law = Law::new(
        LinearNormal::new(1e8, 0.5, Tension::CutOff).unwrap(),
        LinearTangential::new(1e8, 0.5, 0.5, false)
            .unwrap()
            .with_sliding(Sliding::NoDashpot)
            .with_cap_normal(CapNormal::Total),
        NoRolling,
    );
    let trials: Vec<Trial> = vec![
        (20.0, 0.01, Goal::Pockets(1)),
        (10.0, 0.03, Goal::Pockets(1)),
        (2.0, 0.05, Goal::Lambda(0.27)),
    ];
    let other = compare::<4>(&settled(law), &trials);
    let table = compare::<4>(&settled(table1(1e8, 0.5)), &trials);
    assert!(
        other.iter().zip(&table).any(|(a, b)| key(a) != key(b)),
        "the conventions changed nothing: no slip, no tension"
    );
    // The dashpot off while sliding alone, tension allowed and the cap on the spring: differs
    // from Table 1 only where a contact slips.
    let law = Law::new(
        LinearNormal::new(1e8, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(1e8, 0.5, 0.5, false).unwrap(),
        NoRolling,
    );
    let slid = compare::<4>(&settled(law), &trials);
    assert!(
        slid.iter().zip(&table).any(|(a, b)| key(a) != key(b)),
        "no trial slipped"
    );
}

/// A trial that blows up (a push down into the bed so strong the overlap passes 10 % of a
/// radius) ends with the engine's own error, and its neighbours in the lanes are untouched.
#[test]
fn an_unstable_trial_fails_alone_with_the_engines_error() {
    let s = settled(table1(1e8, 0.5));
    let tf = s.pivot.free_fall_time();
    let mut down = s.engine.clone();
    let start = down.time();
    down.add_force(entrain_dem::ExternalForce {
        body: 0,
        direction: -glam::DVec3::Z,
        history: entrain_pivot::Forcing::rectangular(1e7 * s.pivot.weight, 0.01 * tf).unwrap(),
        start,
    });
    let control = |goal| RunControl {
        duration: 50.0 * tf,
        stops: stops(&s, goal),
        watch: Some(s.watch.clone()),
        ..RunControl::default()
    };
    let engines = vec![
        pushed(&s, 2.0 * s.pivot.weight, 0.05 * tf),
        down,
        pushed(&s, 10.0 * s.pivot.weight, 0.03 * tf),
    ];
    let controls = vec![
        control(Goal::Lambda(0.27)),
        control(Goal::Pockets(1)),
        control(Goal::Pockets(1)),
    ];
    let outcomes = compare_runs::<4>(engines, controls, "a push into the bed");
    assert!(outcomes[0].is_ok() && outcomes[2].is_ok());
    let e = outcomes[1].as_ref().unwrap_err().to_string();
    assert!(e.contains("went unstable"), "{e}");
}

/// The paths a search's rectangular pulses from rest seldom or never take, beside them: a
/// grain spun about the vertical (at 2,000 rad/s its contacts' histories turn more per step
/// than the small-angle form covers, so the rescaled turn is taken), half-sine and triangular
/// pulses and two forces at once (their engines' own quadrature, the lanes' own beside them),
/// and a rectangular pulse starting after its run does (its interval crossing the start).
#[test]
fn spin_and_other_forcings_side_by_side_are_alone_to_the_bit() {
    use entrain_dem::ExternalForce;
    use entrain_pivot::{Forcing, Shape};
    use glam::DVec3;
    let s = settled(table1(1e8, 0.5));
    let (tf, w) = (s.pivot.free_fall_time(), s.pivot.weight);
    let with = |forces: &[(DVec3, Forcing, f64)]| {
        let mut e = s.engine.clone();
        let start = e.time();
        for (direction, history, later) in forces {
            e.add_force(ExternalForce {
                body: 0,
                direction: *direction,
                history: history.clone(),
                start: start + later * tf,
            });
        }
        e
    };
    let rect = |f: f64, t: f64| Forcing::rectangular(f * w, t * tf).unwrap();
    let shaped = |shape, f: f64, t: f64| Forcing::pulse(shape, f * w, t * tf).unwrap();
    let x = s.watch.flow;
    let mut spun = pushed(&s, 2.0 * w, 0.05 * tf);
    spun.set_angular_velocity(0, DVec3::new(0.0, 0.0, 2e3));
    let engines = vec![
        pushed(&s, 2.0 * w, 0.05 * tf),
        spun,
        with(&[(x, shaped(Shape::HalfSine, 4.0, 0.1), 0.0)]),
        with(&[(x, rect(10.0, 0.03), 0.013)]),
        with(&[(x, rect(3.0, 0.05), 0.0), (DVec3::Y, rect(1.0, 0.02), 0.0)]),
        with(&[(
            x,
            shaped(Shape::Triangular { peak_at: 0.3 }, 6.0, 0.05),
            0.0,
        )]),
    ];
    let controls = vec![travel(&s); engines.len()];
    let outcomes = compare_runs::<4>(engines.clone(), controls.clone(), "other forcings");
    assert!(outcomes.iter().all(Result::is_ok), "{outcomes:?}");
    compare_runs::<8>(engines, controls.clone(), "other forcings");
    // Under Table 1 a contact turned that fast slides at once, and the slider's rescale hides
    // the turn's length. A shear spring of 1 N/m keeps the spun grain's contacts stuck for
    // hundreds of steps while the rescaled turn is taken, so its result is seen.
    let soft = Law::new(
        LinearNormal::new(1e8, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(1.0, 0.5, 0.5, false).unwrap(),
        NoRolling,
    );
    let s = settled(soft);
    let engines: Vec<_> = [0.0, 500.0, 2e3]
        .iter()
        .map(|&spin| {
            let mut e = pushed(&s, 2.0 * w, 0.05 * tf);
            e.set_angular_velocity(0, DVec3::new(0.0, 0.0, spin));
            e
        })
        .collect();
    compare_runs::<4>(engines, controls[..3].to_vec(), "a soft shear spring");
}

/// Trials of different scenes in the same lanes (each lane its own bed, grain, mass, step and
/// skin, as the pockets of a sampled bed are): the paper's pocket at half, full and twice its
/// size (the step chosen for each from its own stability limit), streamed four at a time.
#[test]
fn trials_of_different_scenes_share_the_lanes_to_the_bit() {
    let scenes: Vec<Scene> = [0.5, 1.0, 2.0]
        .iter()
        .map(|&size| {
            let mut s = scene_with(size, table1(1e8, 0.5), TimeStep::Auto { safety: 0.8 });
            s.engine.set_energy(EnergyMode::Guard);
            s
        })
        .collect();
    let (mut engines, mut controls) = (vec![], vec![]);
    for (fw, t, goal) in [
        (2.0, 0.05, Goal::Lambda(0.27)),
        (10.0, 0.03, Goal::Pockets(1)),
    ] {
        for s in &scenes {
            let tf = s.pivot.free_fall_time();
            engines.push(pushed(s, fw * s.pivot.weight, t * tf));
            controls.push(RunControl {
                duration: t * tf + 50.0 * tf,
                stops: stops(s, goal),
                watch: Some(s.watch.clone()),
                ..RunControl::default()
            });
        }
    }
    let dts: Vec<_> = engines.iter().map(|e| e.dt()).collect();
    assert!(
        dts[0] != dts[1] && dts[1] != dts[2],
        "the scenes' steps differ: {dts:?}"
    );
    let outcomes = compare_runs::<4>(engines, controls, "three scenes");
    assert!(outcomes.iter().all(Result::is_ok), "{outcomes:?}");
}

/// Plane walls: a floor under the bed that no trial reaches, and a wall across the flow 0.7 of
/// a diameter downstream (the grain touches it at 0.2 d of travel, short of the next pocket's
/// 0.29 d) that the harder pushes hit and bounce off (their steps on it are their
/// engines' own), beside trials of the same scene without walls, in the same lanes.
#[test]
fn trials_with_walls_share_the_lanes_to_the_bit() {
    use entrain_contact::Plane;
    use entrain_dem::Wall;
    let s = settled(table1(1e8, 0.5));
    let (tf, w, d) = (s.pivot.free_fall_time(), s.pivot.weight, s.pivot.diameter);
    let rest = s.engine.position(0);
    let flow = s.watch.flow;
    let floor = Wall::Plane(Plane {
        point: rest - 2.0 * d * glam::DVec3::Z,
        normal: glam::DVec3::Z,
        velocity: glam::DVec3::ZERO,
    });
    let across = Wall::Plane(Plane {
        point: rest + 0.7 * d * flow,
        normal: -flow,
        velocity: glam::DVec3::ZERO,
    });
    // Close enough that a long gentle push leans the grain on it, on and off.
    let close = Wall::Plane(Plane {
        point: rest + 0.52 * d * flow,
        normal: -flow,
        velocity: glam::DVec3::ZERO,
    });
    let with_walls = |fw: f64, t: f64, walls: &[Wall]| {
        let mut e = pushed(&s, fw * w, t * tf);
        for wall in walls {
            e.add_wall(wall.clone());
        }
        e
    };
    let both = [floor.clone(), across.clone()];
    let engines = vec![
        with_walls(10.0, 0.03, &both),
        with_walls(2.0, 0.05, std::slice::from_ref(&floor)),
        with_walls(10.0, 0.03, &[]),
        with_walls(20.0, 0.01, &both),
        with_walls(4.0, 0.22, std::slice::from_ref(&across)),
        with_walls(2.0, 0.05, &both),
        with_walls(1.5, 1.0, std::slice::from_ref(&close)),
        with_walls(3.0, 0.5, &[floor.clone(), close.clone()]),
    ];
    let controls = vec![travel(&s); engines.len()];
    let outcomes = compare_runs::<4>(engines.clone(), controls.clone(), "walls");
    let ok: Vec<_> = outcomes.iter().map(|o| o.as_ref().unwrap()).collect();
    // The wall across stops the hard pushes short of the next pocket that the same push
    // without walls reaches.
    assert!(ok[2].pockets >= 1, "{:?}", ok[2]);
    assert!(ok[0].pockets == 0 && ok[3].pockets == 0, "{ok:?}");
    compare_runs::<2>(engines, controls, "walls");
}

/// What the lanes do not step is refused with the reason, never run wrong.
#[test]
fn what_the_lanes_do_not_step_is_refused() {
    let s = settled(table1(1e8, 0.5));
    let e = |f: &dyn Fn(&mut Engine<LinearCoulomb>)| {
        let mut e = pushed(&s, s.pivot.weight, 0.01);
        f(&mut e);
        Lanes::<4>::new(vec![e]).unwrap_err().to_string()
    };
    assert!(e(&|e| e.set_energy(EnergyMode::Account)).contains("energy account"));
    assert!(e(&|e| e.track_friction(true)).contains("friction"));
    let five = vec![s.engine.clone(); 5];
    assert!(
        Lanes::<4>::new(five)
            .unwrap_err()
            .to_string()
            .contains("5 trials for 4 lanes")
    );
    let recording = RunControl {
        duration: 1e-3,
        record: entrain_dem::Recorders {
            trajectory: Some(1e-4),
            ..Default::default()
        },
        ..RunControl::default()
    };
    let refused = Lanes::<4>::run(vec![s.engine.clone()], &[recording]);
    assert!(refused.unwrap_err().to_string().contains("recorder"));
}
