//! The paper's scene, shared by the DEM tests: the bed of `scenarios/beds/paper.ron` (optionally
//! scaled), the Table 1 law, one grain, and threshold searches against the exact rolling model.
#![allow(dead_code)]

pub mod rigid;

use entrain_bed::load;
use entrain_contact::{Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension};
use entrain_dem::{Engine, ExternalForce, FixedSpheres, Goal, RunControl, Stop, TimeStep, Watch};
use entrain_pivot::{Forcing, Pivot, reference};

pub const DENSITY: f64 = 7850.0;

/// The settled grain, its pivot and what to watch.
pub struct Scene {
    pub engine: Engine<LinearCoulomb>,
    pub pivot: Pivot,
    pub watch: Watch,
}

/// The scene at stiffness k (N/m), friction μ and step policy.
pub fn scene(k: f64, mu: f64, step: TimeStep) -> Scene {
    scaled_scene(1.0, k, mu, step)
}

/// The Table 1 law at stiffness k (N/m) and friction μ.
pub fn table1(k: f64, mu: f64) -> LinearCoulomb {
    Law::new(
        LinearNormal::new(k, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(k, mu, 0.5, true).unwrap(),
        NoRolling,
    )
}

/// The scene with every length scaled by `s` (k as given).
pub fn scaled_scene(s: f64, k: f64, mu: f64, step: TimeStep) -> Scene {
    scene_with(s, table1(k, mu), step)
}

/// The scene with every length scaled by `s`, and this law.
pub fn scene_with(s: f64, law: LinearCoulomb, step: TimeStep) -> Scene {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/beds/paper.ron"
    );
    let bed = load(path).unwrap();
    let mut placement = bed.placement.clone().unwrap();
    // Scale every length: the fixed spheres, the pocket, the grain, the chain.
    let centres: Vec<_> = bed.fixed.centres().iter().map(|c| *c * s).collect();
    let radii: Vec<_> = bed.fixed.radii().iter().map(|r| r * s).collect();
    placement.pocket.rest *= s;
    placement.pocket.centres = placement.pocket.centres.map(|c| c * s);
    placement.pocket.radii = placement.pocket.radii.map(|r| r * s);
    placement.spec.grain_diameter *= s;
    for link in &mut placement.chain {
        link.distance *= s;
        link.rest *= s;
    }
    let pivot = placement.pivot(DENSITY, 9.81).unwrap();
    let mut engine = Engine::new(
        law,
        FixedSpheres::new(centres, radii),
        glam::DVec3::new(0.0, 0.0, -pivot.gravity),
        step,
    )
    // The grain touches its three supports: count them in the step limit, resolved (by the
    // settling run) once the grain is in.
    .with_coordination(3);
    engine.add_sphere(
        placement.pocket.rest,
        0.5 * placement.grain_diameter(),
        DENSITY,
    );
    // Settle under gravity: the contacts compress by m g/k and the oscillation dies out.
    engine.run_for(0.002 * s.sqrt()).unwrap();
    let chain = placement.chain.iter().map(|l| l.distance).collect();
    let watch = Watch::from_pivot(0, &pivot, engine.position(0), placement.flow, chain);
    Scene {
        engine,
        pivot,
        watch,
    }
}

/// A copy of the settled scene with a rectangular pulse (F in N, T in s) along the flow, starting
/// now.
pub fn pushed(s: &Scene, force: f64, duration: f64) -> Engine<LinearCoulomb> {
    let mut e = s.engine.clone();
    let start = e.time();
    e.add_force(ExternalForce {
        body: 0,
        direction: s.watch.flow,
        history: Forcing::rectangular(force, duration).unwrap(),
        start,
    });
    e
}

/// Does a rectangular pulse (F, T) carry the grain over the crest? The run stops as soon as it
/// is decided: over the crest (yes) or, after the pulse, too little energy left or falling back (no).
pub fn crosses(s: &Scene, force: f64, duration: f64) -> bool {
    let mut e = pushed(s, force, duration);
    let control = RunControl {
        duration: 50.0 * s.pivot.free_fall_time(),
        stops: vec![
            Stop::Reached(Goal::Crest),
            Stop::OutOfEnergy,
            Stop::FallingBack,
        ],
        watch: Some(s.watch.clone()),
        ..RunControl::default()
    };
    let out = e.run(&control).unwrap();
    assert_ne!(
        out.reason,
        entrain_dem::StopReason::TimeLimit,
        "undecided in 50 t_ff"
    );
    out.reached(Goal::Crest)
}

/// Bisection on T from a bracket around `guess`, to `tol` relative.
pub fn dem_critical_duration(s: &Scene, force: f64, guess: f64, tol: f64) -> f64 {
    // The gaps are ≤ 1e-3: start ±5e-4 around the guess and widen geometrically if needed.
    let mut offset = 5e-4;
    let mut lo = guess * (1.0 - offset);
    while crosses(s, force, lo) {
        offset *= 2.0;
        lo = guess * (1.0 - offset);
    }
    let mut offset = 5e-4;
    let mut hi = guess * (1.0 + offset);
    while !crosses(s, force, hi) {
        offset *= 2.0;
        hi = guess * (1.0 + offset);
    }
    while hi / lo - 1.0 > tol {
        let mid = 0.5 * (lo + hi);
        if crosses(s, force, mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    0.5 * (lo + hi)
}

pub fn gap(s: &Scene, f_over_w: f64, tol: f64) -> f64 {
    let f = f_over_w * s.pivot.weight;
    let exact = reference::rectangular_duration(&s.pivot, f, 1.0).unwrap();
    let dem = dem_critical_duration(s, f, exact, tol);
    (dem - exact) / exact
}
