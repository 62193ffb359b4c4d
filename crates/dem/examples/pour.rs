//! Pours a bed and prints what was measured: the packing fraction in the interior region and
//! the mean coordination number (docs/bed.md, "Poured beds"; docs/results.md). Equal 8 mm
//! grains onto a floor between walls 12 diameters apart by default:
//! `cargo run --release -p entrain-dem --example pour -- [grains] [seed] [friction] [stem]`
//! (`stem` writes `<stem>.csv` and `<stem>_spheres.vtp` of the frozen bed). On the calling
//! thread unless `RAYON_NUM_THREADS` says otherwise.

use entrain_bed::{BedSpec, GrainSizes, PieceKind, PieceSpec, PourSpec, WallSpec};
use glam::DVec3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let grains: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1500);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let friction: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let d = 0.008;
    let side = 12.0 * d;
    let pour = PourSpec {
        seed,
        grains,
        diameter: GrainSizes::Equal { diameter: d },
        x: (0.0, side),
        y: (0.0, side),
        friction,
        rest_energy: entrain_bed::poured::DEFAULT_REST_ENERGY,
        max_time_s: entrain_bed::poured::DEFAULT_POUR_TIME_S,
        softness: entrain_bed::poured::DEFAULT_SOFTNESS,
    };
    let spec = BedSpec {
        pieces: vec![PieceSpec {
            kind: PieceKind::poured(pour),
            material: "bed".into(),
            mobile: false,
            perturb: None,
            keep: None,
            cut: None,
        }],
        walls: vec![WallSpec::HalfSpace {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            material: "wall".into(),
        }],
        placement: None,
    };
    let resolved = entrain_dem::pour::resolve(&spec, std::path::Path::new("."))?;
    let r = &resolved.pours[0].1;
    println!(
        "{} grains, seed {seed}, μ {friction}: {} steps of {:.3e} s ({:.3} s simulated) in {:.2} s; kinetic energy per grain {:.2e} m g d; radii shrunk by {:.2e} at most, {:.2e} on average",
        r.grains, r.steps, r.dt, r.time_s, r.wall_s, r.kinetic, r.shrink, r.shrink_mean
    );
    if let (Some((lo, hi)), Some(phi), Some(z)) = (r.region, r.packing_fraction, r.coordination) {
        println!(
            "interior region x {:.4}..{:.4}, y {:.4}..{:.4}, z {:.4}..{:.4} m (base {:.4}, surface {:.4})",
            lo.x, hi.x, lo.y, hi.y, lo.z, hi.z, r.base_z, r.surface_z
        );
        println!(
            "packing fraction {phi:.4}; coordination (overlap > 0) {:.3} over {} grains, {:.3} without {} rattlers (< {} contacts)",
            z.mean,
            z.grains,
            z.mean_without_rattlers,
            z.rattlers,
            entrain_dem::pour::RATTLER_CONTACTS
        );
    } else {
        println!("the pile is too small for an interior region");
    }
    if let Some(stem) = args.get(4) {
        let bed = resolved.spec.build()?;
        for p in bed.export(stem)? {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}
