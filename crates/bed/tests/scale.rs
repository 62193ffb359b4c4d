//! A 1,000,000-sphere layer builds (with the overlap check) and holds at most 40 bytes a sphere;
//! a long aligned layer gives every pocket once. Speed is measured by the criterion bench
//! `bed_build` and documented in docs/performance.md, not asserted here (a timed test on a
//! shared machine is noise, not a check).

mod common;

use common::{hex_piece, spec};

#[test]
fn a_million_sphere_layer_is_small() {
    let s = spec(vec![hex_piece(1000, 1000, 0.008, 0.0)], None);
    let bed = s.build().unwrap();
    assert_eq!(bed.fixed.len(), 1_000_000);
    let per = bed.heap_bytes() as f64 / 1e6;
    // 24 (centre) + 8 (radius) + 2 (material) bytes, and nothing else that grows with n.
    assert!(per <= 34.01, "{per} bytes/sphere");
}

/// A placement on a long aligned layer (100 × 3000, angle 0, ~600,000 pockets): every resting
/// centre of a row shares its x with ~2·ny others, which made the old x-sorted `dedupe` scan
/// quadratic (4.3 s in release at review; 0.59 s binned by position, docs/performance.md).
#[test]
fn placement_on_a_long_aligned_layer_lists_every_pocket_once() {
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
    let bed = s.build().unwrap();
    assert_eq!(bed.pockets.len(), 2 * 99 * 2999);
}
