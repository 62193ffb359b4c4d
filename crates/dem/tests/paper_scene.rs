//! The paper's scene (equal 8 mm spheres, Table 1 law, 7850 kg/m³): the DEM critical duration for
//! crossing the saddle against the exact rolling model of `entrain-pivot` on the same pocket.

use entrain_bed::load;
use entrain_contact::{Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension};
use entrain_dem::{Engine, ExternalForce, FixedSpheres};
use entrain_pivot::{Forcing, Pivot, reference};
use glam::DVec3;

const DENSITY: f64 = 7850.0;

struct Scene {
    engine: Engine<LinearCoulomb>,
    pivot: Pivot,
    flow: DVec3,
}

fn scene(k: f64, dt: f64) -> Scene {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/beds/paper.ron"
    );
    let bed = load(path).unwrap();
    let placement = bed.placement.clone().unwrap();
    let pivot = placement.pivot(DENSITY).unwrap();
    let law: LinearCoulomb = Law::new(
        LinearNormal::new(k, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(k, 0.5, 0.5, true).unwrap(),
        NoRolling,
    );
    let fixed = FixedSpheres::new(bed.fixed.centres().to_vec(), bed.fixed.radii().to_vec());
    let mut engine = Engine::new(law, fixed, DVec3::new(0.0, 0.0, -9.81), dt);
    engine.add_sphere(
        placement.pocket.rest,
        0.5 * placement.grain_diameter(),
        DENSITY,
    );
    // Settle under gravity: the contacts compress by m g/k ≈ 1e-10 m and the oscillation dies out.
    engine.run_for(0.002).unwrap();
    Scene {
        engine,
        pivot,
        flow: placement.flow,
    }
}

/// Does a rectangular pulse (F, T) carry the grain over the saddle? Decided as soon as it is
/// known: the centre passes above the pivot axis (yes) or, after the pulse, starts to fall (no).
fn crosses(s: &Scene, force: f64, duration: f64) -> bool {
    let mut e = s.engine.clone();
    let start = e.time();
    e.add_force(ExternalForce {
        body: 0,
        direction: s.flow,
        history: Forcing::rectangular(force, duration).unwrap(),
        start,
    });
    let axis = s.pivot.axis_point;
    let downstream = s.pivot.downstream;
    let verdict = e
        .run_until(1.0, |e| {
            let p = e.position(0);
            if (p - axis).dot(downstream) >= 0.0 {
                return Some(true);
            }
            if e.time() > start + duration && e.velocity(0).z <= 0.0 {
                return Some(false);
            }
            None
        })
        .unwrap();
    verdict.expect("decided within 1 s")
}

/// Bisection on T between 0.9 and 1.1 times the exact value, to 1e-5 relative.
fn dem_critical_duration(s: &Scene, force: f64, exact: f64) -> f64 {
    let (mut lo, mut hi) = (0.9 * exact, 1.1 * exact);
    assert!(!crosses(s, force, lo) && crosses(s, force, hi), "bracket");
    while hi / lo - 1.0 > 1e-5 {
        let mid = 0.5 * (lo + hi);
        if crosses(s, force, mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn dem_critical_duration_matches_the_rolling_model() {
    let s = scene(1e8, 2e-7);
    for fw in [0.5, 1.0, 2.0, 5.0] {
        let f = fw * s.pivot.weight;
        let exact = reference::rectangular_duration(&s.pivot, f, 1.0).unwrap();
        let dem = dem_critical_duration(&s, f, exact);
        let gap = (dem - exact) / exact;
        eprintln!("F/W = {fw}: exact {exact:.6e} s, DEM {dem:.6e} s, gap {gap:+.3e}");
        // The bar: 0.1 %.
        assert!(gap.abs() < 1e-3, "F/W = {fw}: gap {gap:+e}");
    }
}
