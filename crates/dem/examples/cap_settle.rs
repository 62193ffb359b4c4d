//! How much the friction cap's definition alone moves a many-grain scene: the settling scene of
//! the `dem_settle` benchmark (`scenes::settling_box`, 10⁴ grains by default) run under the three
//! sliding conventions and both normal forces in the cap, its kinetic energy (translational and
//! rotational) sampled along the way against the default's (PFC: the dashpot in full, the
//! spring's normal force). Run: `cargo run --release -p entrain-dem --example cap_settle [-- n ms]`.

use entrain_contact::{CapNormal, Sliding};
use entrain_dem::scenes::{settling_box_with, settling_law};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let ms: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(40.0);
    let samples = 8;
    let conventions = [
        (Sliding::FullDashpot, CapNormal::Spring),
        (Sliding::FullDashpot, CapNormal::Total),
        (Sliding::NoDashpot, CapNormal::Spring),
        (Sliding::NoDashpot, CapNormal::Total),
        (Sliding::CapSum, CapNormal::Spring),
        (Sliding::CapSum, CapNormal::Total),
    ];
    let mut histories = vec![];
    for (sliding, cap_normal) in conventions {
        let mut law = settling_law();
        law.tangential = law
            .tangential
            .with_sliding(sliding)
            .with_cap_normal(cap_normal);
        let mut e = settling_box_with(n, law);
        e.track_friction(true);
        let mut history = vec![];
        for k in 1..=samples {
            e.run_for(1e-3 * ms / samples as f64).expect("stable");
            let (kt, kr, _, _) = e.energy_parts();
            history.push((
                e.time(),
                kt,
                kr,
                e.friction_use().expect("watched").max_ratio,
            ));
            e.reset_friction();
            if k == samples {
                eprintln!(
                    "{sliding:?} + {cap_normal:?}: dt {:.3e} s, {} steps",
                    e.dt(),
                    e.steps()
                );
            }
        }
        histories.push(history);
    }
    println!(
        "| t (ms) | E_k default (mJ) | FullDashpot+Total | NoDashpot+Spring | NoDashpot+Total | CapSum+Spring | CapSum+Total | largest ratio (default) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for k in 0..samples {
        let (t, kt, kr, ratio) = histories[0][k];
        let base = kt + kr;
        let moved: Vec<String> = histories[1..]
            .iter()
            .map(|h| format!("{:+.1} %", 100.0 * ((h[k].1 + h[k].2) / base - 1.0)))
            .collect();
        println!(
            "| {:.1} | {:.4} | {} | {ratio:.1} |",
            1e3 * t,
            1e3 * base,
            moved.join(" | ")
        );
    }
}
