//! RON round trips (spec → RON → spec, and bed → RON → bed, bit for bit) and the example beds
//! of `scenarios/beds/`.

mod common;

use common::scenario;
use entrain_bed::{Bed, BedSpec, Downstream, Orientation, load};

const EXAMPLES: [&str; 4] = ["paper.ron", "two_sizes.ron", "random.ron", "stacked.ron"];

/// Bit-identical spheres, materials, pockets and placement.
fn same_bed(a: &Bed, b: &Bed) {
    for (x, y) in [(&a.fixed, &b.fixed), (&a.mobile, &b.mobile)] {
        assert_eq!(x.len(), y.len());
        assert!(
            x.centres()
                .iter()
                .zip(y.centres())
                .all(|(p, q)| p.to_array().map(f64::to_bits) == q.to_array().map(f64::to_bits))
        );
        assert!(
            x.radii()
                .iter()
                .zip(y.radii())
                .all(|(p, q)| p.to_bits() == q.to_bits())
        );
        assert_eq!(x.materials(), y.materials());
    }
    assert_eq!(a.materials, b.materials);
    assert_eq!(a.pieces, b.pieces);
    assert_eq!(a.walls.len(), b.walls.len());
    for (w, v) in a.walls.iter().zip(&b.walls) {
        assert_eq!(w.spec, v.spec);
        assert_eq!(w.material, v.material);
    }
    assert_eq!(a.pockets, b.pockets);
    assert_eq!(a.placement, b.placement);
}

#[test]
fn spec_round_trips_through_ron() {
    for name in EXAMPLES {
        let spec = BedSpec::from_file(scenario(name)).unwrap();
        let text = spec.to_ron().unwrap();
        let back = BedSpec::from_ron(&text, name).unwrap();
        assert_eq!(back, spec, "{name}:\n{text}");
        // And the written text is stable.
        assert_eq!(back.to_ron().unwrap(), text);
    }
}

#[test]
fn bed_round_trips_through_ron_bit_for_bit() {
    for name in EXAMPLES {
        let bed = load(scenario(name)).unwrap();
        let text = bed.to_ron().unwrap();
        let again = BedSpec::from_ron(&text, name).unwrap().build().unwrap();
        same_bed(&bed, &again);
        // A second trip writes the same text.
        assert_eq!(again.to_ron().unwrap(), text, "{name}");
    }
}

#[test]
fn awkward_numbers_survive_the_round_trip() {
    // Shortest round-trip printing: values with long expansions, tiny and huge magnitudes, −0.
    let text = r#"(pieces: [(kind: Spheres(spheres: [
        (centre: (0.1, 0.30000000000000004, -0.0), diameter: 0.008),
        (centre: (1e-300, 123456.789e3, 2.2250738585072014e-308), diameter: 3.3333333333333335e-3),
    ]))])"#;
    let spec = BedSpec::from_ron(text, "inline").unwrap();
    let back = BedSpec::from_ron(&spec.to_ron().unwrap(), "again").unwrap();
    let bits = |s: &BedSpec| match &s.pieces[0].kind {
        entrain_bed::PieceKind::Spheres { spheres, .. } => spheres
            .iter()
            .flat_map(|s| [s.centre.x, s.centre.y, s.centre.z, s.diameter])
            .map(f64::to_bits)
            .collect::<Vec<_>>(),
        _ => unreachable!(),
    };
    assert_eq!(bits(&spec), bits(&back));
}

#[test]
fn the_papers_bed_is_as_described() {
    let bed = load(scenario("paper.ron")).unwrap();
    assert_eq!(bed.fixed.len(), 256);
    assert!(bed.fixed.radii().iter().all(|&r| r == 0.004));
    assert_eq!(bed.pockets.len(), 2 * 15 * 15);
    let p = bed.placement.as_ref().unwrap();
    assert_eq!(p.pocket.orientation, Orientation::MinusY);
    assert!(matches!(p.downstream, Downstream::Edge { .. }));
    assert!(p.chain.len() >= 3);
    // tan θ0 = 2√2; tolerance as in the hex tests (closed form, a few ulps).
    assert!((p.pivot_angle().tan() - 8f64.sqrt()).abs() < 1e-12);
}

#[test]
fn the_two_size_bed_rests_the_grain_on_the_coarse_patch() {
    let bed = load(scenario("two_sizes.ron")).unwrap();
    assert_eq!(bed.materials, ["coarse", "fine", "floor"]);
    let p = bed.placement.as_ref().unwrap();
    assert!(p.pocket.radii.iter().all(|&r| r == 0.006));
    // d1/d2 = 2/3: tan θ0 = √(3 (5/3)² − 4).
    let tan0 = (3.0f64 * (5.0 / 3.0) * (5.0 / 3.0) - 4.0).sqrt();
    assert!((p.pivot_angle().tan() - tan0).abs() < 1e-12);
    // Pockets exist on both patches, and at the seam some rest on both sizes.
    let mixed = bed
        .pockets
        .iter()
        .filter(|q| q.radii.contains(&0.006) && q.radii.contains(&0.004))
        .count();
    let fine = bed.pockets.iter().filter(|q| q.radii == [0.004; 3]).count();
    assert!(fine == 2 * 10 * 19, "fine pockets {fine}");
    assert!(mixed > 0);
}

#[test]
fn the_random_bed_is_perturbed_and_still_holds_the_grain() {
    let bed = load(scenario("random.ron")).unwrap();
    let r = bed.fixed.radii();
    assert!(r.iter().all(|&r| (0.0038..=0.004).contains(&r)));
    assert!(r.windows(2).any(|w| w[0] != w[1]));
    // Anchor Bottom: every sphere stands on the floor z = −4 mm (to rounding of z + r − r).
    for (c, r) in bed.fixed.centres().iter().zip(r) {
        assert!((c.z - r + 0.004).abs() < 1e-15);
    }
    let p = bed.placement.as_ref().unwrap();
    assert!(p.chain.len() >= 3);
    for k in 0..3 {
        let gap = p.pocket.rest.distance(p.pocket.centres[k]);
        assert!(((gap - (0.004 + p.pocket.radii[k])) / gap).abs() < 1e-12);
    }
}

#[test]
fn the_stacked_bed_has_every_wall_shape_and_a_crater() {
    let bed = load(scenario("stacked.ron")).unwrap();
    assert_eq!(bed.walls.len(), 4);
    assert_eq!(bed.mobile.len(), 1);
    // 3 × 196 spheres, less the top-layer ones within 12 mm of the crater's axis.
    assert!(bed.fixed.len() < 3 * 196 && bed.fixed.len() > 3 * 196 - 20);
    assert!(bed.placement.as_ref().unwrap().chain.len() >= 2);
}
