//! Pins of the restructuring onto `entrain-base`: one value from each search the crate now takes
//! from the shared crate (bracket growth, Brent's root and minimum, every bisection, the golden
//! section, the seeded normal stream), compared bit for bit with what the crate's own loops gave
//! before they were replaced. A change in `entrain_base::search` or `entrain_base::random` that
//! moves any evaluated point shows up here first. These are not tests of the physics, which is
//! checked against independent references in the other test files.

use entrain_pivot::electromagnet::{fit_force, predicted_positions, student_t_quantile};
use entrain_pivot::exact::{Options, critical_duration, critical_force, simulate};
use entrain_pivot::impulse::Normal;
use entrain_pivot::{ClosedForm, Forcing, Pivot, Pocket, Setting, Shape, reference};

/// The paper's pocket: equal 8 mm spheres, steel grain (7850 kg/m³), flow along +x.
fn pivot() -> Pivot {
    let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
    Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 7850.0).unwrap()).unwrap()
}

/// Every pinned value, computed afresh, with its name.
fn values() -> Vec<(&'static str, f64)> {
    let p = pivot();
    let w = p.weight;
    let threshold = p.static_threshold() * w;
    let mut v = Vec::new();
    // Bracket growth and Brent's root, through the exact model.
    let opts = Options::default();
    let t_crit = critical_duration(&p, Shape::Rectangular, 2.0 * w, 1.0, &opts, 1e-9).unwrap();
    v.push(("critical_duration", t_crit));
    let t_half = critical_duration(&p, Shape::HalfSine, 3.0 * w, 0.5, &opts, 1e-9).unwrap();
    v.push(("critical_duration half-sine", t_half));
    let f_crit = critical_force(&p, Shape::Rectangular, 0.01, 1.0, &opts, 1e-9).unwrap();
    v.push(("critical_force", f_crit));
    // Still rising when the force stops: the turning point by bisection on the potential.
    let rising = Forcing::rectangular(2.0 * w, 0.5 * t_crit).unwrap();
    let out = simulate(&p, &rising, &Options::decide_only()).unwrap();
    let turn = p.potential(out.theta_max) / out.energy_after_forcing - 1.0;
    assert!(out.crest_time.is_none() && out.lambda < 1.0 && turn.abs() < 1e-12);
    v.push(("simulate turning point theta_max", out.theta_max));
    v.push(("simulate turning point lambda", out.lambda));
    // Over the crest and into the next pocket: the Hermite crossings.
    let over = Forcing::rectangular(2.0 * w, 1.5 * t_crit).unwrap();
    let out = simulate(&p, &over, &Options::default()).unwrap();
    assert_eq!(out.end, entrain_pivot::End::Landed);
    v.push(("simulate crest_time", out.crest_time.unwrap()));
    v.push(("simulate landing_time", out.landing_time.unwrap()));
    // Turned back while the force still acts: the golden section on the Hermite cubic.
    let weak = Forcing::pulse(Shape::HalfSine, 1.2 * threshold, 0.1).unwrap();
    let out = simulate(&p, &weak, &Options::default()).unwrap();
    assert!(out.crest_time.is_none() && out.lambda == p.mobility_at(out.theta_max));
    v.push(("simulate turned theta_max", out.theta_max));
    // The closed form inverted, the exact mobility, the Student-t quantile.
    v.push((
        "ClosedForm::force",
        ClosedForm::new(p).force(0.01, 1.0).unwrap(),
    ));
    v.push((
        "rectangular_mobility",
        reference::rectangular_mobility(&p, 2.0 * w, 0.004).unwrap(),
    ));
    v.push((
        "student_t_quantile",
        student_t_quantile(0.975, 4.0).unwrap(),
    ));
    v.push((
        "student_t_quantile low",
        student_t_quantile(0.1, 2.5).unwrap(),
    ));
    // The seeded stream, then Brent's minimum on noisy tracked positions.
    let mut noise = Normal::new(2008);
    for name in ["Normal 1", "Normal 2", "Normal 3", "Normal 4", "Normal 5"] {
        v.push((name, noise.sample()));
    }
    let force = 1.1 * threshold;
    let pulse = 1.1 * reference::rectangular_duration(&p, force, 1.0).unwrap();
    let times: Vec<f64> = (1..=60).map(|i| i as f64 / 1000.0).collect();
    let sigma = 0.01 * p.diameter;
    let samples: Vec<(f64, f64, f64)> = predicted_positions(&p, force, pulse, &times)
        .unwrap()
        .into_iter()
        .zip(&times)
        .map(|((x, z), &t)| (t, x + sigma * noise.sample(), z + sigma * noise.sample()))
        .collect();
    let fit = fit_force(&p, &samples, pulse).unwrap();
    v.push(("fit_force force", fit.force));
    v.push(("fit_force rms", fit.rms));
    v
}

/// The values the crate's own loops gave, as `f64::to_bits`.
const PINNED: &[(&str, u64)] = &[
    ("critical_duration", 0x3f7a8212ab089dbb), // 6.471703455225459e-3
    ("critical_duration half-sine", 0x3f73b5cf2aae4ead), // 4.812058682449977e-3
    ("critical_force", 0x3f9cbf5b119615f1),    // 2.807371420705879e-2
    ("simulate turning point theta_max", 0x3ff46c68d7141418), // 1.276467170858501e0
    ("simulate turning point lambda", 0x3fcfc114edd5baf4), // 2.4807988751441423e-1
    ("simulate crest_time", 0x3fa01bc4bd31f1e2), // 3.1461856932739854e-2
    ("simulate landing_time", 0x3fad9a28d445c534), // 5.7816768562484105e-2
    ("simulate turned theta_max", 0x3ff4d3ebcb0e3ae2), // 1.30173854178036e0
    ("ClosedForm::force", 0x3f9fe1e5fdbf8757), // 3.1135171520765805e-2
    ("rectangular_mobility", 0x3fd84b6b06290e94), // 3.796031532440136e-1
    ("student_t_quantile", 0x40063628d9efb800), // 2.776445105198036e0
    ("student_t_quantile low", 0xbffbaf1b99119800), // -1.7302509288069814e0
    ("Normal 1", 0x3fe23e1ebec56d3e),          // 5.70083019828793e-1
    ("Normal 2", 0xbff958dd9c855be9),          // -1.5841957201098416e0
    ("Normal 3", 0xbfda654bb384c547),          // -4.1243259936444016e-1
    ("Normal 4", 0x3fdae1e458353e4f),          // 4.2003735174237006e-1
    ("Normal 5", 0xbfb7a048970ce82f),          // -9.228948295358984e-2
    ("fit_force force", 0x3f80863430a8e8e0),   // 8.068473563174583e-3
    ("fit_force rms", 0x3f1be572273dd0e2),     // 1.0641583668108718e-4
];

#[test]
fn searches_give_the_values_of_the_loops_they_replaced() {
    let values = values();
    let table: Vec<String> = values
        .iter()
        .map(|(name, x)| format!("    ({name:?}, {:#018x}), // {x:e}", x.to_bits()))
        .collect();
    assert_eq!(values.len(), PINNED.len(), "\n{}", table.join("\n"));
    for ((name, x), (pinned_name, bits)) in values.iter().zip(PINNED) {
        assert_eq!(name, pinned_name);
        assert_eq!(
            x.to_bits(),
            *bits,
            "{name}: {x:e} against {:e}",
            f64::from_bits(*bits)
        );
    }
}
