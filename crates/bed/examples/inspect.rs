//! Loads a bed file, prints what was built, and optionally exports CSV and VTK.
//!
//! `cargo run -p entrain-bed --example inspect -- scenarios/beds/paper.ron [out/stem]`

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: inspect BED.ron [EXPORT_STEM]");
        std::process::exit(2);
    };
    let bed = match entrain_bed::load(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    println!(
        "{path}: {} fixed, {} mobile spheres, {} walls, materials {:?}, {} pockets",
        bed.fixed.len(),
        bed.mobile.len(),
        bed.walls.len(),
        bed.materials,
        bed.pockets.len()
    );
    if let Some(p) = &bed.placement {
        println!(
            "grain {} m in pocket {} on {:?} ({:?}), rest {:?}",
            p.grain_diameter(),
            p.pocket_index,
            p.pocket.supports,
            p.pocket.orientation,
            p.pocket.rest
        );
        println!(
            "flow {:?}, downstream {:?}, θ0 = {:.4}°, R = {:.6e} m",
            p.flow,
            p.downstream,
            p.pivot_angle().to_degrees(),
            p.pivot_radius()
        );
        for (k, link) in p.chain.iter().take(6).enumerate() {
            println!(
                "  chain[{k}]: pocket {} at {:.6e} m downstream",
                link.pocket, link.distance
            );
        }
        println!("  ({} pockets in the chain)", p.chain.len());
    }
    if let Some(stem) = args.next() {
        match bed.export(&stem) {
            Ok(files) => println!("wrote {files:?}"),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
    }
}
