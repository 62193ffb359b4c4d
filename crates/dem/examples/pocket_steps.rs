//! Steps one grain resting in the central pocket of a 100 × 100 hexagonal layer (Table 1 law):
//! a fixed workload for instruction counts of the step, e.g.
//! `valgrind --tool=callgrind target/release/examples/pocket_steps 200000` (add `frictionless`,
//! `quiet` — no energy account — or `guard` — its growth check alone, as a threshold search's
//! trials keep it — after the step count to compare).

use entrain_contact::{
    ContactLaw, Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension,
};
use entrain_dem::{EnergyMode, Engine, FixedSpheres, TimeStep};
use glam::DVec3;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let normal = LinearNormal::new(1e8, 0.5, Tension::Allowed).expect("valid");
    let energy = if args.iter().any(|a| a == "quiet") {
        EnergyMode::Off
    } else if args.iter().any(|a| a == "guard") {
        EnergyMode::Guard
    } else {
        EnergyMode::Account
    };
    if args.iter().any(|a| a == "frictionless") {
        run(Law::normal_only(normal), steps, energy);
    } else {
        let law: LinearCoulomb = Law::new(
            normal,
            LinearTangential::new(1e8, 0.5, 0.5, true).expect("valid"),
            NoRolling,
        );
        run(law, steps, energy);
    }
}

fn run<L: ContactLaw>(law: L, steps: usize, energy: EnergyMode) {
    let (d, n) = (0.008, 100);
    let (c, rest) = entrain_dem::scenes::hex_layer(n, d);
    let count = c.len();
    let mut engine = Engine::new(
        law,
        FixedSpheres::new(c, vec![0.5 * d; count]),
        DVec3::new(0.0, 0.0, -9.81),
        TimeStep::Unchecked(2e-7),
    );
    engine.add_sphere(rest, 0.5 * d, 7850.0);
    engine.run_for(1e-3).expect("stable");
    engine.set_energy(energy);
    let t = std::time::Instant::now();
    for _ in 0..steps {
        engine.step().expect("stable");
    }
    let ns = t.elapsed().as_secs_f64() * 1e9 / steps as f64;
    println!(
        "{steps} steps, {ns:.0} ns/step, {} candidates, {} open contacts with history",
        engine.candidates(0),
        engine.contacts_with_history(0)
    );
}
