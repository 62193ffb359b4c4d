//! The many-grain scenes of the benchmarks written for LAMMPS, and timed here from the same
//! files, so both codes start from one state: particles, bed, walls, law and step the same
//! (`benches/peers/README.md` says what LAMMPS's `gran/hooke/history` cannot match).
//!
//! ```text
//! peer data settle10k|pile10k|settle100k FILE   # the scene → a LAMMPS data file FILE and FILE.vars
//! peer run FILE STEPS THREADS [default]          # this engine from FILE: ns per mobile particle-step
//! peer grain NxN STEPS                            # one grain in the paper's pocket on an N × N bed
//! ```
//!
//! `settle10k` is `dem_settle`'s scene (10⁴ grains over a 56 × 56 bed, after its 3,000 steps of
//! warm-up: early collisions), `pile10k` the same settled into a dense pile at rest, `settle100k`
//! the scene at 10⁵ grains after 3,000 steps. `run` uses the law LAMMPS has (spring and dashpot
//! capped together at μ|F_n|, `Sliding::CapSum` with `CapNormal::Total`), or with `default` the
//! benchmark's own (PFC's full dashpot).

use std::fmt::Write as _;
use std::time::Instant;

use entrain::contact::glam::DVec3;
use entrain::contact::{
    CapNormal, Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Plane, Sliding,
    Tension,
};
use entrain::dem::scenes::{settling_box, settling_law};
use entrain::dem::{Engine, FixedSpheres, TimeStep, Wall};

/// The grains' density (kg/m³), `scenes::settling_box`'s.
const DENSITY: f64 = 2650.0;

/// The benchmark law with LAMMPS's cap, or as it is.
fn law(default: bool) -> LinearCoulomb {
    let mut l = settling_law();
    if !default {
        l.tangential = l
            .tangential
            .with_sliding(Sliding::CapSum)
            .with_cap_normal(CapNormal::Total);
    }
    l
}

/// A scene of the benchmarks, as it is when timed.
fn scene(name: &str) -> Engine<LinearCoulomb> {
    let (n, warm) = match name {
        "settle10k" => (10_000, 3_000),
        "settle100k" => (100_000, 3_000),
        // Long enough for the 10⁴ grains to land, pile up and come to rest (0.2 s).
        "pile10k" => (10_000, 0),
        other => panic!("unknown scene {other}"),
    };
    let mut e = settling_box(n);
    for _ in 0..warm {
        e.step().expect("stable");
    }
    if name == "pile10k" {
        let quiet = |e: &Engine<LinearCoulomb>| {
            (0..e.len()).all(|i| e.velocity(i).length() < 1e-3 && e.angular_velocity(i).length() < 1.0)
        };
        while !quiet(&e) && e.time() < 1.0 {
            e.run_for(0.01).expect("stable");
            eprintln!("  t = {:.2} s", e.time());
        }
    }
    e
}

/// Writes the scene as a LAMMPS data file (atom style sphere: mobile grains type 1, the bed
/// type 2) and its run parameters as LAMMPS variables.
fn write_data(e: &Engine<LinearCoulomb>, file: &str) {
    let bed = e.fixed_spheres();
    let n = e.len() + bed.len();
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in (0..e.len()).map(|i| e.position(i)).chain(bed.centres().iter().copied()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    // Room around everything (boundaries are fixed: an atom leaving the box is lost).
    let (lo, hi) = (lo - DVec3::splat(0.02), hi + DVec3::new(0.02, 0.02, 0.1));
    let mut text = format!(
        "entrain scene for LAMMPS\n\n{n} atoms\n2 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\nAtoms # sphere\n\n",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
    );
    let mut vel = String::from("\nVelocities\n\n");
    for i in 0..e.len() {
        let (p, v, w) = (e.position(i), e.velocity(i), e.angular_velocity(i));
        let d = 2.0 * e.radius(i);
        writeln!(text, "{} 1 {d:e} {DENSITY:e} {:e} {:e} {:e}", i + 1, p.x, p.y, p.z).unwrap();
        writeln!(vel, "{} {:e} {:e} {:e} {:e} {:e} {:e}", i + 1, v.x, v.y, v.z, w.x, w.y, w.z)
            .unwrap();
    }
    for (k, (c, r)) in bed.centres().iter().zip(bed.radii()).enumerate() {
        let id = e.len() + k + 1;
        writeln!(text, "{id} 2 {:e} {DENSITY:e} {:e} {:e} {:e}", 2.0 * r, c.x, c.y, c.z).unwrap();
        writeln!(vel, "{id} 0 0 0 0 0 0").unwrap();
    }
    text.push_str(&vel);
    std::fs::write(file, text).expect("the data file is writable");
    // The law: k, and LAMMPS's γ = c/m_eff for the dashpot c = 2β√(m_eff k) of a grain of the
    // mean mass against the frozen bed (m_eff = the grain's mass, as both codes take it).
    let l = settling_law();
    let (k, beta, mu) = (l.normal.stiffness(), l.normal.damping_ratio(), l.tangential.friction());
    let mean_mass = (0..e.len()).map(|i| e.mass(i)).sum::<f64>() / e.len() as f64;
    let gamma = 2.0 * beta * (k / mean_mass).sqrt();
    let walls: Vec<(DVec3, DVec3)> = e
        .walls()
        .iter()
        .filter_map(|w| match w {
            Wall::Plane(p) => Some((p.point, p.normal)),
            _ => None,
        })
        .collect();
    let plane = |axis: usize, sign: f64| {
        walls
            .iter()
            .find(|(_, n)| n[axis] * sign > 0.5)
            .map(|(p, _)| p[axis])
            .expect("four side walls")
    };
    let vars = format!(
        "variable dt equal {:e}\nvariable skin equal {:e}\nvariable kn equal {k:e}\nvariable kt equal {:e}\n\
         variable gamman equal {gamma:e}\nvariable gammat equal {gamma:e}\nvariable mu equal {mu}\n\
         variable xlo equal {:e}\nvariable xhi equal {:e}\nvariable ylo equal {:e}\nvariable yhi equal {:e}\n\
         variable mobile equal {}\n",
        e.dt(),
        e.skin(),
        l.tangential.stiffness(),
        plane(0, 1.0),
        plane(0, -1.0),
        plane(1, 1.0),
        plane(1, -1.0),
        e.len(),
    );
    std::fs::write(format!("{file}.vars"), vars).expect("the variables file is writable");
    eprintln!(
        "{file}: {} grains, {} bed spheres, dt {:.4e} s, skin {:.3e} m",
        e.len(),
        bed.len(),
        e.dt(),
        e.skin()
    );
}

/// This engine from a data file written by [`write_data`], with the law LAMMPS has or the
/// benchmark's, the same walls, step and skin.
fn read_data(file: &str, default: bool) -> Engine<LinearCoulomb> {
    let text = std::fs::read_to_string(file).expect("the data file");
    let vars = std::fs::read_to_string(format!("{file}.vars")).expect("its variables");
    let var = |name: &str| -> f64 {
        vars.lines()
            .find_map(|l| l.strip_prefix(&format!("variable {name} equal ")))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("variable {name}"))
    };
    let mut mobile = vec![];
    let (mut centres, mut radii) = (vec![], vec![]);
    let mut velocities = std::collections::HashMap::new();
    let mut section = "";
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("Atoms") || t.starts_with("Velocities") {
            section = if t.starts_with("Atoms") { "atoms" } else { "vel" };
            continue;
        }
        let f: Vec<f64> = t.split_whitespace().filter_map(|s| s.parse().ok()).collect();
        match section {
            "atoms" if f.len() == 7 => {
                let p = DVec3::new(f[4], f[5], f[6]);
                if f[1] == 1.0 {
                    mobile.push((f[0] as usize, p, 0.5 * f[2]));
                } else {
                    centres.push(p);
                    radii.push(0.5 * f[2]);
                }
            }
            "vel" if f.len() == 7 => {
                velocities.insert(
                    f[0] as usize,
                    (DVec3::new(f[1], f[2], f[3]), DVec3::new(f[4], f[5], f[6])),
                );
            }
            _ => {}
        }
    }
    let mut e = Engine::new(
        law(default),
        FixedSpheres::new(centres, radii),
        DVec3::new(0.0, 0.0, -9.81),
        TimeStep::Unchecked(var("dt")),
    );
    for (p, n) in [
        (DVec3::new(var("xlo"), 0.0, 0.0), DVec3::X),
        (DVec3::new(var("xhi"), 0.0, 0.0), -DVec3::X),
        (DVec3::new(0.0, var("ylo"), 0.0), DVec3::Y),
        (DVec3::new(0.0, var("yhi"), 0.0), -DVec3::Y),
    ] {
        e.add_wall(Wall::Plane(Plane::new(p, n).expect("a plane")));
    }
    for (id, p, r) in mobile {
        let b = e.add_sphere(p, r, DENSITY);
        let (v, w) = velocities[&id];
        e.set_velocity(b, v);
        e.set_angular_velocity(b, w);
    }
    e.set_skin(var("skin")).expect("a skin");
    e
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("data") => write_data(&scene(&args[1]), &args[2]),
        Some("run") => {
            let steps: usize = args[2].parse().expect("steps");
            let threads: usize = args[3].parse().expect("threads");
            let default = args.get(4).is_some_and(|a| a == "default");
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            let mut e = read_data(&args[1], default);
            pool.install(|| {
                // The first step builds the lists: not timed (LAMMPS's setup is not either).
                e.step().expect("stable");
                let t = Instant::now();
                for _ in 0..steps {
                    e.step().expect("stable");
                }
                let s = t.elapsed().as_secs_f64();
                println!(
                    "entrain: {} mobile grains, {threads} thread(s), {steps} steps in {s:.3} s: \
                     {:.1} ns per mobile particle-step{}",
                    e.len(),
                    1e9 * s / (steps * e.len()) as f64,
                    if default { " (PFC's full dashpot)" } else { "" }
                );
            });
        }
        Some("grain") => grain(&args[1], args[2].parse().expect("steps")),
        _ => {
            eprintln!("usage: peer data SCENE FILE | run FILE STEPS THREADS [default] | grain NxN STEPS");
            std::process::exit(2);
        }
    }
}

/// One grain resting in the pocket of an N × N hexagonal bed (`scenes::hex_layer`, the Table 1
/// law, 7850 kg/m³, the paper scenario's step: 0.8 of the stability limit): LAMMPS's data and
/// variables (`grain_NxN.data`), and this engine's µs per step over `steps` steps.
fn grain(size: &str, steps: usize) {
    let n: usize = size.split('x').next().and_then(|s| s.parse().ok()).expect("NxN");
    let d = 0.008;
    let (centres, rest) = entrain::dem::scenes::hex_layer(n, d);
    let count = centres.len();
    let table1: LinearCoulomb = Law::new(
        LinearNormal::new(1e8, 0.5, Tension::Allowed).expect("valid"),
        LinearTangential::new(1e8, 0.5, 0.5, true).expect("valid"),
        NoRolling,
    );
    let mut e = Engine::new(
        table1,
        FixedSpheres::new(centres.clone(), vec![0.5 * d; count]),
        DVec3::new(0.0, 0.0, -9.81),
        TimeStep::Auto { safety: 0.8 },
    )
    .with_coordination(3);
    e.add_sphere(rest, 0.5 * d, 7850.0);
    e.resolve().expect("a step");
    // The data file: the grain at rest and the bed (types 1 and 2).
    let file = format!("grain_{size}.data");
    let (lo, hi) = (
        centres.iter().fold(DVec3::splat(f64::INFINITY), |a, c| a.min(*c)) - DVec3::splat(0.02),
        centres.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, c| a.max(*c)) + DVec3::splat(0.05),
    );
    let mut text = format!(
        "entrain one grain for LAMMPS\n\n{} atoms\n2 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\nAtoms # sphere\n\n1 1 {d:e} 7850 {:e} {:e} {:e}\n",
        count + 1,
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z, rest.x, rest.y, rest.z
    );
    for (k, c) in centres.iter().enumerate() {
        writeln!(text, "{} 2 {d:e} 7850 {:e} {:e} {:e}", k + 2, c.x, c.y, c.z).unwrap();
    }
    std::fs::write(&file, text).expect("writable");
    let mass = e.mass(0);
    let gamma = 2.0 * 0.5 * (1e8 / mass).sqrt();
    std::fs::write(
        format!("{file}.vars"),
        format!(
            "variable dt equal {:e}\nvariable skin equal {:e}\nvariable kn equal 1e8\nvariable kt equal 1e8\n\
             variable gamman equal {gamma:e}\nvariable gammat equal {gamma:e}\nvariable mu equal 0.5\nvariable mobile equal 1\n",
            e.dt(),
            e.skin()
        ),
    )
    .expect("writable");
    e.step().expect("stable");
    let t = Instant::now();
    for _ in 0..steps {
        e.step().expect("stable");
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "entrain: one grain on {count} bed spheres, {steps} steps in {s:.3} s: {:.3} µs per step",
        1e6 * s / steps as f64
    );
}
