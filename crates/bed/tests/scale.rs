//! A 1,000,000-sphere layer builds (with the overlap check) in well under a second and holds at
//! most 40 bytes a sphere. The criterion bench `bed_build` gives the careful figure.

mod common;

use common::{hex_piece, spec};

#[test]
fn a_million_sphere_layer_is_fast_and_small() {
    let s = spec(vec![hex_piece(1000, 1000, 0.008, 0.0)], None);
    let start = std::time::Instant::now();
    let bed = s.build().unwrap();
    let elapsed = start.elapsed();
    assert_eq!(bed.fixed.len(), 1_000_000);
    let per = bed.heap_bytes() as f64 / 1e6;
    // 24 (centre) + 8 (radius) + 2 (material) bytes, and nothing else that grows with n.
    assert!(per <= 34.01, "{per} bytes/sphere");
    // The bench measures ~0.1 s on 2 shared cores; 1 s is the bar, and leaves margin
    // for a loaded CI machine.
    assert!(elapsed.as_secs_f64() < 1.0, "{elapsed:?}");
    eprintln!("1M-sphere layer: {elapsed:?}, {per} bytes/sphere");
}

/// A placement on a long aligned layer (100 × 3000, angle 0, ~600,000 pockets): every resting
/// centre of a row shares its x with ~2·ny others, which made the old x-sorted `dedupe` scan
/// quadratic (4.3 s in release at review). Binned by position it is linear.
#[test]
fn placement_on_a_long_aligned_layer_is_linear() {
    use common::placement;
    use entrain_bed::{Flow, Orientation};
    let s = spec(
        vec![hex_piece(100, 3000, 0.008, 0.0)],
        Some(placement(
            0.008,
            Some(Orientation::MinusY),
            Flow::PerpendicularToEdge { near_deg: 90.0 },
            3,
        )),
    );
    let start = std::time::Instant::now();
    let bed = s.build().unwrap();
    let elapsed = start.elapsed();
    assert_eq!(bed.pockets.len(), 2 * 99 * 2999);
    eprintln!("100 × 3000 placement: {elapsed:?}");
    // Measured 0.59 s in release and 0.6 s in the test profile (opt-level 2) on 2 shared cores;
    // the quadratic dedupe took 4.5 s. 2.5 s leaves 4× margin for a loaded machine while still
    // failing on the quadratic behaviour.
    assert!(elapsed.as_secs_f64() < 2.5, "{elapsed:?}");
}
