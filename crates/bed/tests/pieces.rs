//! Perturbation, regions, materials, mobility, walls and exports.

mod common;

use common::{hex_piece, spec};
use entrain_bed::rng::Rng;
use entrain_bed::{
    Anchor, BedSpec, DiameterDistribution, Jitter, Perturbation, PieceKind, Region, WallSpec,
};
use glam::DVec3;

fn perturbed(dist: DiameterDistribution, seed: u64) -> BedSpec {
    let mut piece = hex_piece(60, 60, 0.008, 0.0);
    if let PieceKind::HexLayer { gap, .. } = &mut piece.kind {
        // Spacing 9.6 mm less twice the largest horizontal move (0.4 mm) = 8.8 mm = largest d.
        *gap = 0.0016;
    }
    piece.perturb = Some(Perturbation {
        seed,
        diameter: Some(dist),
        horizontal: Some(Jitter::Normal {
            std: 0.0002,
            max: 0.0004,
        }),
        vertical: Some(Jitter::Uniform { max: 0.0001 }),
        anchor: Anchor::Centre,
    });
    spec(vec![piece], None)
}

#[test]
fn perturbations_are_seeded_bounded_and_have_their_statistics() {
    let dists = [
        DiameterDistribution::Uniform {
            min: 0.007,
            max: 0.008,
        },
        DiameterDistribution::Normal {
            std: 0.0003,
            min: 0.0072,
            max: 0.0088,
        },
        DiameterDistribution::LogNormal {
            sigma: 0.03,
            min: 0.0072,
            max: 0.0088,
        },
    ];
    for dist in dists {
        let a = perturbed(dist, 11).build().unwrap();
        let b = perturbed(dist, 11).build().unwrap();
        let c = perturbed(dist, 12).build().unwrap();
        assert_eq!(a.fixed, b.fixed, "same seed, same bed");
        assert_ne!(a.fixed, c.fixed, "another seed, another bed");
        let d: Vec<f64> = a.fixed.radii().iter().map(|r| 2.0 * r).collect();
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let (lo, hi, want) = match dist {
            DiameterDistribution::Uniform { min, max } => (min, max, 0.5 * (min + max)),
            DiameterDistribution::Normal { min, max, .. } => (min, max, 0.008),
            // Median 8 mm, σ_ln = 0.03: mean = 8 mm × e^{σ²/2} (truncation at ±3.5σ is negligible).
            DiameterDistribution::LogNormal { min, max, sigma } => {
                (min, max, 0.008 * (0.5 * sigma * sigma).exp())
            }
        };
        assert!(d.iter().all(|x| (lo..=hi).contains(x)));
        // 3600 samples of spread ≤ 0.3 mm: the mean's standard error is ≤ 5 µm; allow 4 of them.
        assert!(
            (mean - want).abs() < 2e-5,
            "{dist:?}: mean {mean} vs {want}"
        );
        // Displacements bounded by their max (centres, with Anchor::Centre, move only by jitter).
        let nominal = perturbed(dist, 11);
        let mut plain = nominal.clone();
        plain.pieces[0].perturb = None;
        let plain = plain.build().unwrap();
        for (p, q) in a.fixed.centres().iter().zip(plain.fixed.centres()) {
            assert!((*p - *q).truncate().length() <= 0.0004 + 1e-15);
            assert!((p.z - q.z).abs() <= 0.0001 + 1e-15);
        }
        // The perturbed layer still holds a grain, in most of its pockets.
        let pockets = a.pockets(0.008).unwrap();
        assert!(pockets.len() > 2 * 59 * 59 * 9 / 10, "{}", pockets.len());
    }
}

#[test]
fn the_generator_is_the_published_algorithm() {
    // The stream is fixed by the seed, and the Box–Muller deviates are standard normal.
    let mut rng = Rng::new(0);
    let first = rng.next_u64();
    let mut again = Rng::new(0);
    assert_eq!(again.next_u64(), first);
    let mut rng = Rng::new(42);
    let n = 200_000;
    let (mut s, mut s2) = (0.0, 0.0);
    for _ in 0..n {
        let z = rng.normal();
        s += z;
        s2 += z * z;
    }
    let mean = s / n as f64;
    let var = s2 / n as f64 - mean * mean;
    // Standard errors: 1/√n = 0.0022 for the mean, √(2/n) = 0.0032 for the variance; 5 of them.
    assert!(mean.abs() < 0.011, "{mean}");
    assert!((var - 1.0).abs() < 0.016, "{var}");
}

#[test]
fn regions_keep_and_cut_by_centre() {
    let d = 0.008;
    let mut piece = hex_piece(20, 20, d, 0.0);
    let disc = Region::Cylinder {
        base: DVec3::new(0.08, 0.07, -1.0),
        axis: DVec3::Z,
        radius: 0.03,
        length: 2.0,
    };
    piece.keep = Some(Region::Difference(
        Box::new(disc.clone()),
        Box::new(Region::Box {
            min: DVec3::new(0.08, -1.0, -1.0),
            max: DVec3::new(1.0, 1.0, 1.0),
        }),
    ));
    let bed = spec(vec![piece.clone()], None).build().unwrap();
    let kept = bed.fixed.centres();
    assert!(!kept.is_empty());
    for c in kept {
        assert!((c.truncate() - glam::DVec2::new(0.08, 0.07)).length() <= 0.03 && c.x < 0.08);
    }
    // keep = A and cut = B is the same as keep = Difference(A, B); Union/Intersection agree.
    piece.keep = Some(Region::Intersection(vec![disc.clone()]));
    piece.cut = Some(Region::Union(vec![Region::Box {
        min: DVec3::new(0.08, -1.0, -1.0),
        max: DVec3::new(1.0, 1.0, 1.0),
    }]));
    let same = spec(vec![piece], None).build().unwrap();
    assert_eq!(same.fixed, bed.fixed);
}

#[test]
fn materials_mobility_and_walls() {
    let mut a = hex_piece(4, 4, 0.008, 0.0);
    a.material = "steel".into();
    let mut b = hex_piece(2, 2, 0.008, 0.0);
    if let PieceKind::HexLayer { origin, .. } = &mut b.kind {
        *origin = DVec3::new(0.0, 0.0, 0.05);
    }
    b.material = "glass".into();
    b.mobile = true;
    let mut s = spec(vec![a, b], None);
    s.walls = vec![
        WallSpec::HalfSpace {
            point: DVec3::new(0.0, 0.0, -0.004),
            normal: DVec3::new(0.0, 0.0, 2.0),
            material: "floor".into(),
        },
        WallSpec::Cuboid {
            centre: DVec3::new(0.02, -0.02, 0.0),
            half_extents: DVec3::new(0.05, 0.005, 0.01),
            axis: DVec3::Z,
            angle_deg: 5.0,
            material: "wall".into(),
        },
    ];
    let bed = s.build().unwrap();
    assert_eq!(bed.materials, ["steel", "glass", "floor", "wall"]);
    assert_eq!((bed.fixed.len(), bed.mobile.len()), (16, 4));
    assert!(bed.fixed.materials().iter().all(|&m| m == 0));
    assert!(bed.mobile.materials().iter().all(|&m| m == 1));
    assert_eq!(bed.walls[0].material, 2);
    // A rotated side wall that cuts into the layer is refused.
    s.walls[1] = WallSpec::Cuboid {
        centre: DVec3::new(0.02, -0.006, 0.0),
        half_extents: DVec3::new(0.05, 0.005, 0.01),
        axis: DVec3::Z,
        angle_deg: 5.0,
        material: "wall".into(),
    };
    assert!(matches!(
        s.build(),
        Err(entrain_bed::BedError::WallOverlap { wall: 1, .. })
    ));
}

#[test]
fn exports_read_back() {
    let bed = entrain_bed::load(common::scenario("stacked.ron")).unwrap();
    let dir = entrain_base::scratch::Scratch::new("bed-export");
    let files = bed.export(dir.join("stacked")).unwrap();
    assert_eq!(files.len(), 3);
    // The CSV reads back as spheres, bit for bit (fixed first, then mobile).
    let back = entrain_bed::csv::read_spheres(&files[0]).unwrap();
    assert_eq!(back.len(), bed.fixed.len() + bed.mobile.len());
    for (s, (c, r)) in back
        .iter()
        .zip(bed.fixed.centres().iter().zip(bed.fixed.radii()))
    {
        assert_eq!(s.centre, *c);
        assert_eq!(s.diameter, 2.0 * r);
    }
    // The .vtp files are well-formed enough to count: one point per sphere and the grain.
    let vtp = std::fs::read_to_string(&files[1]).unwrap();
    let n = bed.fixed.len() + bed.mobile.len() + 1;
    assert!(vtp.contains(&format!(r#"NumberOfPoints="{n}" NumberOfVerts="{n}""#)));
    assert_eq!(
        vtp.matches("<DataArray").count(),
        vtp.matches("</DataArray>").count()
    );
    let walls = std::fs::read_to_string(&files[2]).unwrap();
    // Half-space square + 2 cuboids × 6 faces + 2 mesh triangles.
    assert!(walls.contains(r#"NumberOfPolys="15""#), "{walls}");
    std::fs::remove_dir_all(&dir).ok();
}
