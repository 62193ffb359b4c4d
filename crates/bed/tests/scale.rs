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
