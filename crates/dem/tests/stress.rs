//! Stress tests of numerical stability on the paper's scene: the threshold error against the
//! step from 10⁻³ of the stability limit to beyond it (and the blow-up caught before NaN), the
//! force from just above the static threshold to F/W = 100, grain sizes from 10 µm to 1 m.
//! The stiffness sweep (10⁵ → 10¹⁰ N/m) is in `paper_scene.rs`. Figures: docs/stability.md.

mod common;

use common::{DENSITY, Scene, crosses, gap, scaled_scene, scene};
use entrain_dem::{DemError, ExternalForce, Goal, RunControl, Stop, TimeStep};
use entrain_pivot::{Forcing, reference};

fn limit_of(s: &Scene) -> f64 {
    s.engine.stability_limit(3).dt
}

fn with_step(fraction: f64, limit: f64) -> Scene {
    scene(1e8, 0.5, TimeStep::Unchecked(fraction * limit))
}

/// The threshold gap at F/W = 5 for steps of each `fraction` of the stability limit: within the
/// issue's 0.1 % up to 1.2 × the (safe, summed-stiffness) estimate, where the grain stays stable.
fn threshold_error_at(fractions: &[f64]) {
    let limit = limit_of(&scene(1e8, 0.5, TimeStep::default()));
    for &fraction in fractions {
        let s = with_step(fraction, limit);
        let g = gap(&s, 5.0, 1e-5);
        eprintln!(
            "dt = {fraction:>4} × limit ({:.2e} s): gap {g:+.3e}",
            fraction * limit
        );
        assert!(g.abs() < 1e-3, "dt = {fraction} × limit: {g:+e}");
    }
}

// The sweep is cut in three tests that the harness runs side by side: its runs cost as the
// inverse of the step, so 10⁻² of the limit alone costs twice the rest of the sweep, and the
// bracket at 10⁻³ (two runs of 2.4 million steps) about as much as both (77 s as one test in a
// fresh clone's `cargo test`, 39 s as three).
#[test]
fn threshold_error_against_the_step() {
    threshold_error_at(&[0.03, 0.1, 0.3, 0.5, 0.8, 1.0, 1.2]);
}

#[test]
fn threshold_error_at_a_hundredth_of_the_limit() {
    threshold_error_at(&[0.01]);
}

#[test]
fn threshold_at_a_thousandth_of_the_limit() {
    // 10⁻³ of the limit (2.4 million steps a run): bracket the threshold instead of bisecting.
    let limit = limit_of(&scene(1e8, 0.5, TimeStep::default()));
    let s = with_step(1e-3, limit);
    let f = 5.0 * s.pivot.weight;
    let exact = reference::rectangular_duration(&s.pivot, f, 1.0).unwrap();
    let (lo, hi) = (exact * (1.0 - 2e-4), exact * (1.0 + 2e-4));
    assert!(
        !crosses(&s, f, lo) && crosses(&s, f, hi),
        "dt = 1e-3 × limit: outside ±2e-4"
    );
    eprintln!("dt = 0.001 × limit: threshold within ±2e-4 of the exact model");
}

#[test]
fn a_step_past_the_real_limit_is_caught_before_nan() {
    // The estimate is safe by a factor ~1.5 on this pocket (stability.rs measures 1.53): at
    // 2 × the estimate the slip–spin mode grows, and the run stops with an error.
    let limit = limit_of(&scene(1e8, 0.5, TimeStep::default()));
    for fraction in [2.0, 4.0] {
        let mut s = scaled_scene(1.0, 1e8, 0.5, TimeStep::Unchecked(1e-8));
        s.engine
            .set_time_step(TimeStep::Unchecked(fraction * limit), 3)
            .unwrap();
        let f = 2.0 * s.pivot.weight;
        let start = s.engine.time();
        s.engine.add_force(ExternalForce {
            body: 0,
            direction: s.watch.flow,
            history: Forcing::rectangular(f, 5e-3).unwrap(),
            start,
        });
        let control = RunControl {
            duration: 0.05,
            stops: vec![Stop::Reached(Goal::Pockets(1))],
            watch: Some(s.watch.clone()),
            ..RunControl::default()
        };
        match s.engine.run(&control) {
            Err(DemError::Unstable {
                body, time, what, ..
            }) => {
                eprintln!("dt = {fraction} × limit: stopped at t = {time:.3e} s: {what}");
                assert_eq!(body, 0);
            }
            other => panic!("dt = {fraction} × limit: expected a blow-up error, got {other:?}"),
        }
        assert!(s.engine.position(0).is_finite());
    }
}

#[test]
fn force_from_just_above_the_static_threshold_to_a_hundred_weights() {
    let s = scene(1e8, 0.5, TimeStep::default());
    // The grain moves at all once F sin θ0 > W cos θ0 (horizontal push, horizontal bed).
    let p = &s.pivot;
    let static_fw = 1.0 / p.theta0.tan();
    for fw in [1.1 * static_fw, 1.5 * static_fw, 1.0, 10.0, 100.0] {
        let g = gap(&s, fw, 1e-5);
        eprintln!(
            "F/W = {fw:.3} ({:.2} × static): gap {g:+.3e}",
            fw / static_fw
        );
        // Near the static threshold the drive F sin θ − W cos θ is a small difference, and
        // the contacts' compliance (δ ~ m g/k ≈ 2e-10 m) shifts it: allow 0.3 % there.
        let bar = if fw < 2.0 * static_fw { 3e-3 } else { 1e-3 };
        assert!(g.abs() < bar, "F/W = {fw}: {g:+e}");
    }
}

#[test]
fn grain_sizes_from_ten_microns_to_a_metre_give_the_same_normalized_threshold() {
    // Lengths scaled by s, k by s² (the overlap stays the same fraction of the diameter), the
    // step by √s (Auto): the dimensionless problem is the same, so T/t_ff must be too.
    let fw = 2.0;
    let mut norm = vec![];
    for d in [1e-5, 8e-3, 1.0] {
        let s = d / 8e-3;
        let sc = scaled_scene(s, 1e8 * s * s, 0.5, TimeStep::default());
        let f = fw * sc.pivot.weight;
        let exact = reference::rectangular_duration(&sc.pivot, f, 1.0).unwrap();
        let dem = common::dem_critical_duration(&sc, f, exact, 1e-6);
        let t_ff = sc.pivot.free_fall_time();
        eprintln!(
            "d = {d:e} m: T_dem/t_ff = {:.7}, exact {:.7}",
            dem / t_ff,
            exact / t_ff
        );
        norm.push(dem / t_ff);
    }
    let _ = DENSITY;
    for n in &norm {
        // Same to the bisection's resolution (1e-6) plus rounding of the scaled geometry.
        assert!((n / norm[1] - 1.0).abs() < 5e-6, "{norm:?}");
    }
}
