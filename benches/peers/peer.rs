//! The many-grain scenes of the benchmarks written for LAMMPS, and timed here from the same
//! files, so both codes start from one state: particles, bed, walls, law and step the same
//! (`benches/peers/README.md` says what LAMMPS's `gran/hooke/history` cannot match).
//!
//! ```text
//! peer data settle10k|pile10k|settle100k FILE   # the scene → a LAMMPS data file FILE and FILE.vars
//! peer run FILE STEPS THREADS [default] [account] [outside] # this engine from FILE: ns per mobile particle-step
//! peer grain NxN STEPS                            # one grain in the paper's pocket on an N × N bed
//! ```
//!
//! `settle10k` is `dem_settle`'s scene (10⁴ grains over a 56 × 56 bed, after its 3,000 steps of
//! warm-up: early collisions), `pile10k` the same settled into a dense pile at rest, `settle100k`
//! the scene at 10⁵ grains after 3,000 steps. `run` uses the law LAMMPS has (spring and dashpot
//! capped together at μ|F_n|, `Sliding::CapSum` with `CapNormal::Total`), or with `default` the
//! benchmark's own (PFC's full dashpot); with the energy account off, as LAMMPS keeps none, or
//! with `account` kept whole (as a Run study keeps it). `run` steps inside a pool of THREADS
//! threads, or with `outside` from the main thread with rayon's global pool of THREADS (as a
//! program that embeds the engine, or Python, steps it: `docs/performance.md`, "Forks and
//! joins").

use std::fmt::Write as _;
use std::time::Instant;

use entrain::contact::glam::DVec3;
use entrain::contact::{
    CapNormal, Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Plane, Sliding,
    Tension,
};
use entrain::dem::scenes::{settling_box, settling_law};
use entrain::dem::{EnergyMode, Engine, FixedSpheres, TimeStep, Wall};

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
        // Built by `pile`.
        "pile10k" => (10_000, 0),
        other => panic!("unknown scene {other}"),
    };
    if name == "pile10k" {
        return pile(n);
    }
    let mut e = settling_box(n);
    for _ in 0..warm {
        e.step().expect("stable");
    }
    e
}

/// `settling_box(n)`'s grains (the same radii, bed, walls and law) as a dense pile: placed on
/// close-packed layers (spacing 1.035 D, ABC stacking), each grain lowered until it touches the
/// bed or a grain below it (1 µm short), then let settle with every velocity zeroed each 2,000
/// steps (a quench; ringing down from rest would take ~10⁵ steps more), up to 40,000 steps; the
/// fastest grain's speed and the contacts per grain are printed.
fn pile(n: usize) -> Engine<LinearCoulomb> {
    let mut e = settling_box(n);
    let d = 0.008;
    let h = d * 3f64.sqrt() / 2.0;
    // The box `settling_box` builds: the side is that of its bed.
    let side = (e.fixed_spheres().len() as f64).sqrt().round();
    let (lx, ly) = (side * d, side * h);
    let (x0, x1) = (0.55 * d, lx - 0.5 * d - 0.55 * d);
    let (y0, y1) = (0.55 * d, ly - h - 0.55 * d);
    let a = 1.035 * d;
    let row = a * 3f64.sqrt() / 2.0;
    let mut sites = vec![];
    let mut l = 0;
    while sites.len() < n {
        let shift = [(0.0, 0.0), (0.5 * a, row / 3.0), (a, 2.0 * row / 3.0)][l % 3];
        let mut j = 0;
        while y0 + shift.1 + j as f64 * row <= y1 {
            let y = y0 + shift.1 + j as f64 * row;
            let mut x = x0 + (shift.0 + if j % 2 == 1 { 0.5 * a } else { 0.0 }) % a;
            while x <= x1 {
                sites.push((x, y));
                x += a;
            }
            j += 1;
        }
        l += 1;
    }
    // Supports in a coarse xy grid: the bed, then each grain as it is placed (in order, layer
    // by layer, so everything below a grain is placed before it).
    let cell = 1.1 * d;
    let key = |x: f64, y: f64| ((x / cell).floor() as i64, (y / cell).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<(DVec3, f64)>> = Default::default();
    let bed = e.fixed_spheres();
    for (c, r) in bed.centres().iter().zip(bed.radii()) {
        grid.entry(key(c.x, c.y)).or_default().push((*c, *r));
    }
    for (i, (x, y)) in sites.into_iter().take(n).enumerate() {
        let r = e.radius(i);
        let (kx, ky) = key(x, y);
        let mut z = r;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for (c, rc) in grid.get(&(kx + dx, ky + dy)).into_iter().flatten() {
                    let reach = (r + rc).powi(2) - (x - c.x).powi(2) - (y - c.y).powi(2);
                    if reach > 0.0 {
                        z = z.max(c.z + reach.sqrt());
                    }
                }
            }
        }
        let p = DVec3::new(x, y, z + 1e-6);
        grid.entry((kx, ky)).or_default().push((p, r));
        e.set_position(i, p);
        e.set_velocity(i, DVec3::ZERO);
        e.set_angular_velocity(i, DVec3::ZERO);
    }
    e.resolve().expect("valid constants");
    let fastest =
        |e: &Engine<LinearCoulomb>| (0..e.len()).fold(0.0f64, |v, i| v.max(e.velocity(i).length()));
    for round in 0..20 {
        for _ in 0..2000 {
            e.step().expect("stable");
        }
        let bed: usize = (0..e.len()).map(|i| e.contacts_with_history(i)).sum();
        eprintln!(
            "  {} steps: fastest {:.2e} m/s, {:.2} bed and wall contacts and {:.2} candidate \
             pairs per grain",
            2000 * (round + 1),
            fastest(&e),
            bed as f64 / e.len() as f64,
            e.pair_stats().0 as f64 / e.len() as f64
        );
        for i in 0..e.len() {
            e.set_velocity(i, DVec3::ZERO);
            e.set_angular_velocity(i, DVec3::ZERO);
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
    for p in (0..e.len())
        .map(|i| e.position(i))
        .chain(bed.centres().iter().copied())
    {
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
        writeln!(
            text,
            "{} 1 {d:e} {DENSITY:e} {:e} {:e} {:e}",
            i + 1,
            p.x,
            p.y,
            p.z
        )
        .unwrap();
        writeln!(
            vel,
            "{} {:e} {:e} {:e} {:e} {:e} {:e}",
            i + 1,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z
        )
        .unwrap();
    }
    for (k, (c, r)) in bed.centres().iter().zip(bed.radii()).enumerate() {
        let id = e.len() + k + 1;
        writeln!(
            text,
            "{id} 2 {:e} {DENSITY:e} {:e} {:e} {:e}",
            2.0 * r,
            c.x,
            c.y,
            c.z
        )
        .unwrap();
        writeln!(vel, "{id} 0 0 0 0 0 0").unwrap();
    }
    text.push_str(&vel);
    std::fs::write(file, text).expect("the data file is writable");
    // The law: k, and LAMMPS's γ = c/m_eff for the dashpot c = 2β√(m_eff k) of a grain of the
    // mean mass against the frozen bed (m_eff = the grain's mass, as both codes take it).
    let l = settling_law();
    let (k, beta, mu) = (
        l.normal.stiffness(),
        l.normal.damping_ratio(),
        l.tangential.friction(),
    );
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
            section = if t.starts_with("Atoms") {
                "atoms"
            } else {
                "vel"
            };
            continue;
        }
        let f: Vec<f64> = t
            .split_whitespace()
            .filter_map(|s| s.parse().ok())
            .collect();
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

/// CPU time of this process's threads so far (s), from the kernel's per-thread run times
/// (`/proc/self/task/*/schedstat`, nanoseconds): on a shared host a run's wall time counts the
/// other sessions' work too, its CPU time does not (mostly: caches and the core are still shared).
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .sum::<f64>()
        * 1e-9
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("data") => write_data(&scene(&args[1]), &args[2]),
        Some("run") => {
            let steps: usize = args[2].parse().expect("steps");
            let threads: usize = args[3].parse().expect("threads");
            let default = args[4..].iter().any(|a| a == "default");
            // LAMMPS keeps no energy account, so by default neither does this engine here
            // (`account` keeps the whole one, as a Run study does).
            let account = args[4..].iter().any(|a| a == "account");
            let outside = args[4..].iter().any(|a| a == "outside");
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            if outside {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build_global()
                    .expect("rayon's global pool, made before anything used it");
            }
            let mut e = read_data(&args[1], default);
            e.set_energy(if account {
                EnergyMode::Account
            } else {
                EnergyMode::Off
            });
            let stepped = |f: &mut (dyn FnMut() + Send)| {
                if outside { f() } else { pool.install(f) }
            };
            stepped(&mut || {
                // The first step builds the lists: not timed (LAMMPS's setup is not either).
                e.step().expect("stable");
                let builds = e.pair_stats().1;
                let (t, cpu) = (Instant::now(), cpu_seconds());
                for _ in 0..steps {
                    e.step().expect("stable");
                }
                let (s, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
                let per = (steps * e.len()) as f64;
                println!(
                    "entrain: {} mobile grains, {threads} thread(s), {steps} steps in {s:.3} s \
                     ({cpu:.3} s CPU): {:.1} ns per mobile particle-step ({:.1} ns CPU){}{}{}",
                    e.len(),
                    1e9 * s / per,
                    1e9 * cpu / per,
                    if default { " (PFC's full dashpot)" } else { "" },
                    if account {
                        " (energy account kept)"
                    } else {
                        ""
                    },
                    if outside {
                        " (stepped from outside the pool)"
                    } else {
                        ""
                    },
                );
                let bed: usize = (0..e.len()).map(|i| e.contacts_with_history(i)).sum();
                eprintln!(
                    "  {:.2} candidate pairs and {:.2} bed and wall contacts per grain; the pair \
                     list built {} times in the timed steps",
                    e.pair_stats().0 as f64 / e.len() as f64,
                    bed as f64 / e.len() as f64,
                    e.pair_stats().1 - builds,
                );
            });
        }
        Some("twin") => twin(&args[1], args[2].parse().expect("steps")),
        Some("grain") => grain(&args[1], args[2].parse().expect("steps")),
        _ => {
            eprintln!(
                "usage: peer data SCENE FILE | run FILE STEPS THREADS [default] [account] | twin FILE STEPS | grain NxN STEPS"
            );
            std::process::exit(2);
        }
    }
}

/// Two copies of the scene in `file`, each stepped on its own thread of this one process (a
/// pool of one thread each), side by side: ns per particle-step of each. Against `run FILE
/// STEPS 2` it tells what sharing one scene between two threads costs from what the machine
/// costs two threads anyway (a host that slows both cores, or their shared cache and memory).
fn twin(file: &str, steps: usize) {
    let mut scenes = [read_data(file, false), read_data(file, false)];
    let go = |e: &mut entrain::dem::Engine<LinearCoulomb>| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a pool");
        pool.install(|| {
            e.set_energy(EnergyMode::Off);
            e.step().expect("stable");
            let t = Instant::now();
            for _ in 0..steps {
                e.step().expect("stable");
            }
            1e9 * t.elapsed().as_secs_f64() / (steps * e.len()) as f64
        })
    };
    let [a, b] = &mut scenes;
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| go(a));
        let b = s.spawn(|| go(b));
        (a.join().expect("a thread"), b.join().expect("a thread"))
    });
    println!("twin: {a:.1} and {b:.1} ns per mobile particle-step, each on its own thread");
}

/// One grain resting in the pocket of an N × N hexagonal bed (`scenes::hex_layer`, the Table 1
/// law, 7850 kg/m³, the paper scenario's step: 0.8 of the stability limit): LAMMPS's data and
/// variables (`grain_NxN.data`), and this engine's µs per step over `steps` steps.
fn grain(size: &str, steps: usize) {
    let n: usize = size
        .split('x')
        .next()
        .and_then(|s| s.parse().ok())
        .expect("NxN");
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
        centres
            .iter()
            .fold(DVec3::splat(f64::INFINITY), |a, c| a.min(*c))
            - DVec3::splat(0.02),
        centres
            .iter()
            .fold(DVec3::splat(f64::NEG_INFINITY), |a, c| a.max(*c))
            + DVec3::splat(0.05),
    );
    let mut text = format!(
        "entrain one grain for LAMMPS\n\n{} atoms\n2 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\nAtoms # sphere\n\n1 1 {d:e} 7850 {:e} {:e} {:e}\n",
        count + 1,
        lo.x,
        hi.x,
        lo.y,
        hi.y,
        lo.z,
        hi.z,
        rest.x,
        rest.y,
        rest.z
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
    let (t, cpu) = (Instant::now(), cpu_seconds());
    for _ in 0..steps {
        e.step().expect("stable");
    }
    let (s, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
    println!(
        "entrain: one grain on {count} bed spheres, {steps} steps in {s:.3} s ({cpu:.3} s CPU): \
         {:.3} µs per step ({:.3} µs CPU)",
        1e6 * s / steps as f64,
        1e6 * cpu / steps as f64
    );
}
