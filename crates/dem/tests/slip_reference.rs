//! The DEM against an independent rigid-body reference with Coulomb friction enforced exactly
//! (`common/rigid.rs`): a sphere rolling over two fixed spheres, sticking or slipping. With a law
//! that respects Coulomb's limit (spring and dashpot capped together at μ times the whole normal
//! force), the DEM's critical durations for the crest match the reference's from below the onset
//! of slip (F/W ≈ 4.9 here) to F/W = 20.

mod common;

use common::rigid::Rigid;
use common::{scene_with, table1};
use entrain_contact::{CapNormal, Sliding};
use entrain_dem::TimeStep;
use entrain_pivot::reference;

/// Without slip (μ very large) the reference is the exact rolling model: a check of the
/// reference itself (its integration and its switches) against `entrain-pivot`'s quadrature.
#[test]
fn the_rigid_reference_rolls_as_the_exact_model_when_nothing_slips() {
    let s = common::scene(1e8, 0.5, TimeStep::default());
    let p = &s.pivot;
    let rigid = Rigid::new(p, s.watch.flow, 1e6);
    for fw in [0.5, 2.0, 10.0, 20.0] {
        let f = fw * p.weight;
        let exact = reference::rectangular_duration(p, f, 1.0).unwrap();
        let t = rigid.critical_duration(f, 0.9 * exact, 1.1 * exact, 1e-10);
        let gap = t / exact - 1.0;
        eprintln!("F/W = {fw}: reference {t:.9e} s, rolling model {exact:.9e} s ({gap:+.1e})");
        // RK4 at 1/2000 of √(R/g) and events located to 2⁻⁶⁰ of a step: 1e-7 is generous.
        assert!(gap.abs() < 1e-7, "F/W = {fw}: {gap:+e}");
        assert_eq!(rigid.push(f, t * 1.001).slipping, 0.0);
    }
}

#[test]
fn dem_with_a_coulomb_law_matches_the_rigid_reference_with_slip() {
    let mut law = table1(1e8, 0.5);
    law.tangential = law
        .tangential
        .with_sliding(Sliding::CapSum)
        .with_cap_normal(CapNormal::Total);
    let s = scene_with(1.0, law, TimeStep::default());
    let p = &s.pivot;
    let rigid = Rigid::new(p, s.watch.flow, 0.5);
    let onset = (1..400)
        .map(|k| 0.05 * f64::from(k))
        .find(|fw| p.friction_demand(fw * p.weight, p.theta0, 0.0) > 0.5)
        .unwrap();
    eprintln!("slip starts at the push from F/W = {onset:.2}");
    for fw in [2.0, 4.0, 6.0, 10.0, 20.0] {
        let f = fw * p.weight;
        let rolling = reference::rectangular_duration(p, f, 1.0).unwrap();
        let t_ref = rigid.critical_duration(f, 0.8 * rolling, 1.3 * rolling, 1e-9);
        let push = rigid.push(f, t_ref * 1.0001);
        let t_dem = common::dem_critical_duration(&s, f, t_ref, 1e-5);
        let gap = t_dem / t_ref - 1.0;
        eprintln!(
            "F/W = {fw}: reference {t_ref:.6e} s (slips {:.2} µs, {:+.2e} from rolling), DEM \
             {t_dem:.6e} s: {gap:+.2e}",
            1e6 * push.slipping,
            t_ref / rolling - 1.0
        );
        // The supports stay loaded (else the reference would not apply).
        assert!(push.least_support > 0.0, "F/W = {fw}");
        assert_eq!(push.slipping > 0.0, fw > onset, "F/W = {fw}");
        // The bar: 1e-3 (bisection of the DEM to 1e-5).
        assert!(gap.abs() < 1e-3, "F/W = {fw}: {gap:+e}");
    }
}
