//! Pocket geometry of perfect hexagonal layers against the closed form (physics.md §1), sphere
//! and pocket counts, exact tangency, stacking, orientations and the chain downstream.

mod common;

use common::{hex_piece, placement, rel, spec};
use entrain_bed::{Downstream, Flow, Orientation, PieceKind};
use glam::DVec3;

/// Tangency and closed-form checks: the trilateration is closed form with a handful of
/// operations on O(d) numbers, so its rounding error is a few ulps (~1e-16 relative); 1e-12
/// (the bar) leaves four orders of magnitude and would still catch any formula error.
const EXACT: f64 = 1e-12;

#[test]
fn equal_spheres_rest_at_atan_two_root_two() {
    let d = 0.008;
    let bed = spec(
        vec![hex_piece(10, 10, d, 0.0)],
        Some(placement(
            d,
            Some(Orientation::MinusY),
            Flow::PerpendicularToEdge { near_deg: 90.0 },
            3,
        )),
    )
    .build()
    .unwrap();
    let p = bed.placement.as_ref().unwrap();
    assert!(matches!(p.downstream, Downstream::Edge { .. }));
    // tan θ0 = 2√2 (θ0 = 70.53°), R = (√3/2) d for equal spheres.
    assert!(rel(p.pivot_angle().tan(), 8f64.sqrt()) < EXACT);
    assert!(rel(p.pivot_angle().to_degrees(), 70.528_779_365_509_3) < EXACT);
    assert!(rel(p.pivot_radius(), 3f64.sqrt() / 2.0 * d) < EXACT);
    // Flow +y, perpendicular to the downstream pair's axis.
    assert!((p.flow - DVec3::Y).length() < EXACT);
    let (c, _) = p.downstream_pair().unwrap();
    assert!((c[1] - c[0]).dot(p.flow).abs() < EXACT * d);
}

#[test]
fn general_size_ratio_matches_closed_form() {
    let d2 = 0.008;
    for ratio in [0.2, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0] {
        let d1 = ratio * d2;
        let bed = spec(
            vec![hex_piece(12, 12, d2, 0.0)],
            Some(placement(
                d1,
                Some(Orientation::MinusY),
                Flow::PerpendicularToEdge { near_deg: 90.0 },
                1,
            )),
        )
        .build()
        .unwrap();
        let p = bed.placement.as_ref().unwrap();
        // tan θ0 = √(3(1 + d1/d2)² − 4), R = √(r1 (r1 + 2 r2)).
        let tan0 = (3.0 * (1.0 + ratio) * (1.0 + ratio) - 4.0).sqrt();
        assert!(
            rel(p.pivot_angle().tan(), tan0) < EXACT,
            "d1/d2 = {ratio}: tan θ0 = {} vs {tan0}",
            p.pivot_angle().tan()
        );
        let (r1, r2) = (d1 / 2.0, d2 / 2.0);
        assert!(rel(p.pivot_radius(), (r1 * (r1 + 2.0 * r2)).sqrt()) < EXACT);
    }
}

#[test]
fn every_pocket_is_tangent_to_its_three_supports() {
    let d2 = 0.008;
    for (d1, angle) in [(0.008, 0.0), (0.003, 17.0), (0.02, -40.0)] {
        let bed = spec(vec![hex_piece(9, 7, d2, angle)], None)
            .build()
            .unwrap();
        let pockets = bed.pockets(d1).unwrap();
        for q in &pockets {
            for k in 0..3 {
                let gap = q.rest.distance(q.centres[k]);
                let want = 0.5 * d1 + q.radii[k];
                assert!(
                    rel(gap, want) < EXACT,
                    "{q:?}: |P − B| = {gap}, want {want}"
                );
            }
            assert!(q.rest.z > 0.0);
        }
    }
}

#[test]
fn counts_of_spheres_and_pockets() {
    let d = 0.008;
    for (nx, ny) in [(2, 2), (3, 2), (5, 4), (16, 16), (7, 13)] {
        for angle in [0.0, 30.0, 90.0, 123.4] {
            let bed = spec(vec![hex_piece(nx, ny, d, angle)], None)
                .build()
                .unwrap();
            assert_eq!(bed.fixed.len(), (nx * ny) as usize);
            let pockets = bed.pockets(d).unwrap();
            // Between two rows: nx − 1 triangles of each orientation.
            let per = ((nx - 1) * (ny - 1)) as usize;
            assert_eq!(pockets.len(), 2 * per, "{nx} x {ny} at {angle}°");
            let plus = pockets
                .iter()
                .filter(|q| q.orientation == Orientation::PlusY)
                .count();
            assert_eq!(
                plus, per,
                "{nx} x {ny} at {angle}°: both orientations, equally"
            );
        }
    }
    // One row holds no pocket.
    let bed = spec(vec![hex_piece(10, 1, d, 0.0)], None).build().unwrap();
    assert!(bed.pockets(d).is_err());
}

#[test]
fn a_grain_too_small_falls_through_every_hole() {
    // It falls through when r1 + r2 ≤ s/√3, i.e. d1/d2 ≤ 2/√3 − 1 = 0.1547.
    let d2 = 0.008;
    let bed = spec(vec![hex_piece(6, 6, d2, 0.0)], None).build().unwrap();
    let limit = 2.0 / 3f64.sqrt() - 1.0;
    assert!(bed.pockets(d2 * limit * 1.001).is_ok());
    match bed.pockets(d2 * limit * 0.999) {
        Err(entrain_bed::BedError::NoPocket {
            falls_through,
            candidates,
            ..
        }) => assert!(falls_through > 0 && falls_through <= candidates),
        other => panic!("expected NoPocket, got {other:?}"),
    }
}

#[test]
fn stacked_layers_touch_and_pockets_are_on_top() {
    let d = 0.008;
    for stacking in [entrain_bed::Stacking::Hcp, entrain_bed::Stacking::Fcc] {
        let mut piece = hex_piece(8, 8, d, 0.0);
        if let PieceKind::HexLayer {
            layers,
            stacking: s,
            ..
        } = &mut piece.kind
        {
            *layers = 3;
            *s = stacking;
        }
        let bed = spec(vec![piece], None).build().unwrap();
        assert_eq!(bed.fixed.len(), 3 * 64);
        let c = bed.fixed.centres();
        // Layer spacing of touching close-packed layers: d √(2/3).
        let dz = d * (2.0f64 / 3.0).sqrt();
        assert!(rel(c[64].z - c[0].z, dz) < EXACT);
        // The second layer's first sphere touches three of the first layer.
        let touching = (0..64)
            .filter(|&j| rel(c[64].distance(c[j]), d) < EXACT)
            .count();
        assert_eq!(touching, 3, "{stacking:?}");
        // HCP: layer 3 above layer 1; FCC: on the third site.
        let dx = (c[128] - c[0]).truncate().length();
        match stacking {
            entrain_bed::Stacking::Hcp => assert!(dx < EXACT * d),
            entrain_bed::Stacking::Fcc => assert!(dx > 0.5 * d),
        }
        // Every pocket rests on top-layer spheres, above the top layer.
        let pockets = bed.pockets(d).unwrap();
        assert!(!pockets.is_empty());
        for q in &pockets {
            assert!(q.supports.iter().all(|&s| s >= 128), "{q:?}");
            assert!(rel(q.rest.z - c[128].z, dz) < EXACT);
        }
    }
}

#[test]
fn chain_downstream_alternates_edge_and_vertex_pockets() {
    // Flow perpendicular to the downstream edge: the next pocket is d/√3 away and faces a sphere
    // head-on; past that sphere's top comes a pocket like the start. Distances in units of
    // d/√3: 1, 3, 4, 6, 7, 9, ...
    let d = 0.008;
    let bed = spec(
        vec![hex_piece(16, 16, d, 0.0)],
        Some(placement(
            d,
            Some(Orientation::MinusY),
            Flow::PerpendicularToEdge { near_deg: 90.0 },
            3,
        )),
    )
    .build()
    .unwrap();
    let p = bed.placement.as_ref().unwrap();
    let unit = d / 3f64.sqrt();
    let want = [1.0, 3.0, 4.0, 6.0, 7.0, 9.0];
    assert!(p.chain.len() >= want.len(), "chain {:?}", p.chain);
    for (link, w) in p.chain.iter().zip(want) {
        assert!(rel(link.distance, w * unit) < EXACT, "{link:?} vs {w}");
        // On the flow line through the start.
        let off = (link.rest - p.pocket.rest)
            .truncate()
            .perp_dot(p.flow.truncate());
        assert!(off.abs() < EXACT * d);
    }
    for (k, link) in p.chain.iter().enumerate() {
        let o = bed.pockets[link.pocket].orientation;
        let expect = if k % 2 == 0 {
            Orientation::PlusY
        } else {
            Orientation::MinusY
        };
        assert_eq!(o, expect);
    }
    // Displaced k pockets: the grain at chain[k − 1].
    assert_eq!(p.nearest_in_chain(p.chain[2].rest).0, 3);
    assert_eq!(p.nearest_in_chain(p.pocket.rest).0, 0);
    // The chain ends at the bed's edge: 16 rows leave at most 2 × 15 pockets along a column.
    assert!(p.chain.len() < 30);
}

#[test]
fn flow_towards_a_vertex_meets_one_support_head_on() {
    let d = 0.008;
    let bed = spec(
        vec![hex_piece(10, 10, d, 0.0)],
        Some(placement(
            d,
            Some(Orientation::PlusY),
            Flow::TowardsVertex { near_deg: 90.0 },
            1,
        )),
    )
    .build()
    .unwrap();
    let p = bed.placement.as_ref().unwrap();
    let Downstream::Vertex { support } = p.downstream else {
        panic!("expected a vertex, got {:?}", p.downstream)
    };
    let apex = p.pocket.centres[support];
    assert!(((apex - p.pocket.rest).truncate().normalize() - p.flow.truncate()).length() < EXACT);
    // θ0 about a single sphere: tan = height / horizontal distance = √(2/3) d / (d/√3) = √2.
    assert!(rel(p.pivot_angle().tan(), 2f64.sqrt()) < EXACT);
    // The same pocket pushed by angle straight at the corner also meets the vertex.
    let mut s2 = spec(vec![hex_piece(10, 10, d, 0.0)], None);
    s2.placement = Some(entrain_bed::PlacementSpec {
        pocket: entrain_bed::PocketChoice::Index(p.pocket_index),
        flow: Flow::Angle { deg: 90.0 },
        ..p.spec.clone()
    });
    let p2 = s2.build().unwrap().placement.unwrap();
    assert_eq!(p2.downstream, p.downstream);
}

#[test]
fn rotating_the_layer_rotates_everything() {
    let d = 0.008;
    let angle = 37.0f64;
    let bed = spec(
        vec![hex_piece(12, 12, d, angle)],
        Some(placement(
            d,
            Some(Orientation::MinusY),
            Flow::PerpendicularToEdge {
                near_deg: 90.0 + angle,
            },
            3,
        )),
    )
    .build()
    .unwrap();
    let p = bed.placement.as_ref().unwrap();
    let (s, c) = (90.0 + angle).to_radians().sin_cos();
    assert!((p.flow - DVec3::new(c, s, 0.0)).length() < EXACT);
    assert!(rel(p.pivot_angle().tan(), 8f64.sqrt()) < EXACT);
    assert!(rel(p.chain[0].distance, d / 3f64.sqrt()) < EXACT);
}

#[test]
fn pocket_choices_by_index_point_and_supports_agree() {
    let d = 0.008;
    let base = spec(vec![hex_piece(8, 8, d, 0.0)], None).build().unwrap();
    let pockets = base.pockets(d).unwrap();
    let q = pockets[17];
    for choice in [
        entrain_bed::PocketChoice::Index(17),
        entrain_bed::PocketChoice::Nearest(q.rest + DVec3::new(1e-4, -1e-4, 5.0)),
        entrain_bed::PocketChoice::Supports([q.supports[2], q.supports[0], q.supports[1]]),
    ] {
        let p = base
            .place(&entrain_bed::PlacementSpec {
                grain_diameter: d,
                pocket: choice,
                orientation: None,
                flow: Flow::Angle { deg: 10.0 },
                pockets_downstream: 0,
            })
            .unwrap();
        assert_eq!(p.pocket_index, 17, "{choice:?}");
    }
    // rest_position agrees with the enumeration.
    let r = base.rest_position(q.supports, d).unwrap();
    assert_eq!(r, q.rest);
}
