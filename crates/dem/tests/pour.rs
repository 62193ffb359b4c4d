//! Poured beds (`entrain_dem::pour`): the packing fraction and the coordination number of a
//! poured monodisperse pile against published values, determinism on one and two threads, the
//! round trip through CSV as a `Csv` piece, and refusals that name the field.
//!
//! The published values and the tolerances:
//! - Packing fraction φ of poured monodisperse spheres: between random loose packing, ≈ 0.55–0.60
//!   depending on friction and deposition (Onoda & Liniger 1990, Phys. Rev. Lett. 64, 2727), and
//!   random close packing, ≈ 0.64 (Scott & Kilgour 1969, J. Phys. D 2, 863).
//! - Mean contact number of a settled frictional pile: between the isostatic limits 4 (infinite
//!   friction) and 6 (frictionless) (Silbert et al. 2002, Phys. Rev. E 65, 031304; Aste et al.
//!   2005).

use std::path::Path;
use std::sync::OnceLock;

use entrain_bed::{BedError, BedSpec, GrainSizes, PieceKind, PieceSpec, PourSpec, WallSpec};
use entrain_dem::pour::{Resolved, resolve};
use glam::DVec3;

/// Lowest packing fraction accepted: the loose end of Onoda & Liniger's random loose packing
/// (0.555 in the limit of vanishing gravity; 0.55 leaves the ~±0.005 noise of an interior region
/// holding ~200 grains).
const RANDOM_LOOSE_LOW: f64 = 0.55;
/// Highest packing fraction accepted: random close packing, 0.637 ± 0.005 (Scott & Kilgour's
/// 0.6366, with the same noise allowance); a poured frictional pile above it would be partly
/// crystallised, which the interior region is meant to exclude.
const RANDOM_CLOSE_HIGH: f64 = 0.645;
/// The isostatic contact number of a packing with infinite friction (d + 1 in 3-D).
const ISOSTATIC_FRICTIONAL: f64 = 4.0;
/// The isostatic contact number of a frictionless packing (2d in 3-D).
const ISOSTATIC_FRICTIONLESS: f64 = 6.0;

const D: f64 = 0.008;

/// A bed of one poured piece on a floor: `grains` equal 8 mm grains (or `sizes`) between side
/// walls `side` diameters apart.
fn spec(seed: u64, grains: u32, side: f64, sizes: GrainSizes) -> BedSpec {
    BedSpec {
        pieces: vec![PieceSpec {
            kind: PieceKind::poured(PourSpec {
                seed,
                grains,
                diameter: sizes,
                x: (0.0, side * D),
                y: (0.0, side * D),
                friction: 0.5,
                rest_energy: entrain_bed::poured::DEFAULT_REST_ENERGY,
                max_time_s: entrain_bed::poured::DEFAULT_POUR_TIME_S,
                softness: entrain_bed::poured::DEFAULT_SOFTNESS,
            }),
            material: "bed".into(),
            mobile: false,
            perturb: None,
            keep: None,
            cut: None,
        }],
        walls: vec![WallSpec::HalfSpace {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            material: "floor".into(),
        }],
        placement: None,
    }
}

fn equal() -> GrainSizes {
    GrainSizes::Equal { diameter: D }
}

fn on_threads(threads: usize, spec: &BedSpec) -> Resolved {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| resolve(spec, Path::new(".")).unwrap())
}

/// 1,000 equal grains between walls 12 diameters apart (a pile ~7 grains deep), on 2 threads:
/// above the 512 bodies at which the engine's step goes parallel. Poured once for the tests
/// that measure it.
fn mono() -> &'static Resolved {
    static MONO: OnceLock<Resolved> = OnceLock::new();
    MONO.get_or_init(|| on_threads(2, &spec(1, 1000, 12.0, equal())))
}

fn spheres(r: &Resolved) -> Vec<[u64; 4]> {
    match &r.spec.pieces[0].kind {
        PieceKind::Spheres { spheres, .. } => spheres
            .iter()
            .map(|s| {
                let c = s.centre.to_array().map(f64::to_bits);
                [c[0], c[1], c[2], s.diameter.to_bits()]
            })
            .collect(),
        other => panic!("not resolved: {other:?}"),
    }
}

#[test]
fn a_poured_monodisperse_pile_packs_between_random_loose_and_random_close() {
    let r = &mono().pours[0].1;
    let phi = r.packing_fraction.expect("the pile has an interior region");
    let (lo, hi) = r.region.unwrap();
    eprintln!(
        "φ = {phi:.4} in x {:.4}..{:.4}, y {:.4}..{:.4}, z {:.4}..{:.4} m; {} steps, {:.3} s simulated, {:.2} s wall; shrink max {:.2e} mean {:.2e}",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z, r.steps, r.time_s, r.wall_s, r.shrink, r.shrink_mean
    );
    assert!(
        (RANDOM_LOOSE_LOW..=RANDOM_CLOSE_HIGH).contains(&phi),
        "φ = {phi}"
    );
    assert!(r.kinetic <= entrain_bed::poured::DEFAULT_REST_ENERGY);
}

#[test]
fn a_poured_monodisperse_pile_has_a_coordination_between_the_isostatic_limits() {
    let z = mono().pours[0].1.coordination.expect("an interior region");
    eprintln!(
        "Z = {:.3} over {} grains; {:.3} without {} rattlers",
        z.mean, z.grains, z.mean_without_rattlers, z.rattlers
    );
    assert!(z.grains >= 100, "{} grains in the region", z.grains);
    for mean in [z.mean, z.mean_without_rattlers] {
        assert!(
            (ISOSTATIC_FRICTIONAL..=ISOSTATIC_FRICTIONLESS).contains(&mean),
            "Z = {mean}"
        );
    }
}

#[test]
fn the_same_seed_pours_the_same_bed_bit_for_bit_on_one_and_two_threads() {
    let one = on_threads(1, &spec(1, 1000, 12.0, equal()));
    assert_eq!(spheres(&one), spheres(mono()), "1 vs 2 threads");
    let (a, b) = (&one.pours[0].1, &mono().pours[0].1);
    assert_eq!(a.steps, b.steps);
    assert_eq!(
        a.packing_fraction.map(f64::to_bits),
        b.packing_fraction.map(f64::to_bits)
    );
    assert_eq!(a.coordination, b.coordination);
}

#[test]
fn another_seed_pours_another_bed() {
    let s1 = spec(1, 60, 6.0, equal());
    let (a, b) = (on_threads(1, &s1), on_threads(1, &s1));
    assert_eq!(spheres(&a), spheres(&b), "the same seed twice");
    let c = on_threads(1, &spec(2, 60, 6.0, equal()));
    assert_ne!(spheres(&a), spheres(&c), "seeds 1 and 2");
    // Too small a pile for an interior region: said, not made up.
    assert_eq!(a.pours[0].1.packing_fraction, None);
}

#[test]
fn a_poured_bed_reads_back_as_a_csv_piece() {
    let bed = mono().spec.build().unwrap();
    let dir = entrain_base::scratch::Scratch::new("pour");
    let written = bed.export(dir.join("poured")).unwrap();
    assert!(written.iter().any(|p| p.ends_with("poured_spheres.vtp")));
    let csv = BedSpec::from_ron(
        r#"(pieces: [(kind: Csv(path: "poured.csv"))], walls: [HalfSpace(point: (0, 0, 0), normal: (0, 0, 1))])"#,
        "csv.ron",
    )
    .unwrap()
    .build_in(&dir)
    .unwrap();
    assert_eq!(csv.fixed.len(), 1000);
    let bits = |s: &entrain_bed::Spheres| -> Vec<[u64; 4]> {
        s.centres()
            .iter()
            .zip(s.radii())
            .map(|(c, r)| {
                let c = c.to_array().map(f64::to_bits);
                [c[0], c[1], c[2], r.to_bits()]
            })
            .collect()
    };
    assert_eq!(bits(&csv.fixed), bits(&bed.fixed));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sieve_curve_pours_into_a_bed_that_builds() {
    // Gravel-like grading, 4–12 mm by mass: half passes 8 mm.
    let sizes = GrainSizes::Sieve {
        curve: vec![(0.004, 0.0), (0.008, 0.5), (0.012, 1.0)],
    };
    let r = on_threads(2, &spec(3, 150, 8.0, sizes));
    let bed = r.spec.build().expect("no overlaps after the freeze");
    let d: Vec<f64> = bed.fixed.radii().iter().map(|r| 2.0 * r).collect();
    assert!(d.iter().all(|&d| (0.0039..=0.012).contains(&d)), "{d:?}");
    assert!(d.iter().any(|&d| d < 0.006) && d.iter().any(|&d| d > 0.010));
}

fn error_of(spec: &BedSpec) -> String {
    match resolve(spec, Path::new(".")) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    }
}

fn with(edit: impl FnOnce(&mut PourSpec)) -> BedSpec {
    let mut s = spec(1, 40, 6.0, equal());
    let mut p = s.pieces[0].kind.pour().unwrap();
    edit(&mut p);
    s.pieces[0].kind = PieceKind::poured(p);
    s
}

#[test]
fn bad_pours_are_refused_naming_the_field_and_the_range() {
    let cases: Vec<(BedSpec, &str, &str)> = vec![
        (
            with(|p| p.grains = 0),
            "pieces[0].kind.Poured.grains",
            "[1, 20000]",
        ),
        (
            with(|p| p.friction = -1.0),
            "pieces[0].kind.Poured.friction",
            "[0, 10]",
        ),
        (
            with(|p| p.x = (0.0, 0.005)),
            "pieces[0].kind.Poured.x.1",
            "1.1 × the largest diameter",
        ),
        (
            with(|p| p.rest_energy = f64::NAN),
            "pieces[0].kind.Poured.rest_energy",
            "[1e-12, 1e-2]",
        ),
        (
            with(|p| {
                p.diameter = GrainSizes::Sieve {
                    curve: vec![(0.004, 0.0), (0.008, 0.9)],
                }
            }),
            "pieces[0].kind.Poured.diameter.Sieve.curve[1].1",
            "everything passes the coarsest sieve",
        ),
        (
            with(|p| {
                p.diameter = GrainSizes::LogNormal {
                    median: 0.02,
                    sigma: 0.3,
                    min: 0.004,
                    max: 0.012,
                }
            }),
            "pieces[0].kind.Poured.diameter.LogNormal.median",
            "in [min, max]",
        ),
        (
            with(|p| p.max_time_s = 0.01),
            "pieces[0].kind.Poured.max_time_s",
            "not at rest after 0.01 s",
        ),
    ];
    for (spec, field, valid) in cases {
        let e = error_of(&spec);
        assert!(e.contains(field) && e.contains(valid), "{e}");
    }
    let mut floating = spec(1, 40, 6.0, equal());
    floating.walls.clear();
    let e = error_of(&floating);
    assert!(e.contains("nothing to land on"), "{e}");
    // The bed crate alone cannot pour: it says what to do.
    let e = spec(1, 40, 6.0, equal()).build().unwrap_err();
    assert!(
        matches!(&e, BedError::Invalid { field, .. } if field == "pieces[0].kind.Poured"),
        "{e}"
    );
    assert!(e.to_string().contains("entrain_dem::pour::resolve"), "{e}");
}
