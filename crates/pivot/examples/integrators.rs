//! Which integrator is faster at the project's 1e-9 standard for thresholds? Each setting solves
//! the critical duration of rectangular pulses over F/W = 0.36…100 and λ = 0.27, 1, 3.7, against
//! the quadrature reference; prints the worst relative error and the mean time per solve.
//!
//! `cargo run --release -p entrain-pivot --example integrators`

use std::time::Instant;

use entrain_pivot::{
    Integrator, Options, Pivot, Pocket, Setting, Shape, critical_duration, reference,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let pivot = Pivot::from_pocket(
        &Pocket::tetrahedral(0.008, 0.008)?,
        &Setting::horizontal(0.0, 7850.0)?,
    )?;
    let settings = [
        (
            "RK4, 50 steps per time scale",
            Integrator::Rk4 {
                steps_per_scale: 50.0,
            },
        ),
        (
            "RK4, 100 steps per time scale",
            Integrator::Rk4 {
                steps_per_scale: 100.0,
            },
        ),
        (
            "RK4, 200 steps per time scale",
            Integrator::Rk4 {
                steps_per_scale: 200.0,
            },
        ),
        (
            "DOPRI5, rtol 1e-8",
            Integrator::Dopri5 {
                rtol: 1e-8,
                atol: 1e-10,
            },
        ),
        (
            "DOPRI5, rtol 1e-10 (default)",
            Integrator::Dopri5 {
                rtol: 1e-10,
                atol: 1e-12,
            },
        ),
        (
            "DOPRI5, rtol 1e-12",
            Integrator::Dopri5 {
                rtol: 1e-12,
                atol: 1e-14,
            },
        ),
    ];
    let levels = [0.36, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0];
    let lambdas = [0.27, 1.0, 3.7];
    let mut cases = Vec::new();
    for &fw in &levels {
        for &lambda in &lambdas {
            let force = fw * pivot.weight;
            cases.push((
                force,
                lambda,
                reference::rectangular_duration(&pivot, force, lambda)?,
            ));
        }
    }
    println!("| integrator | worst relative error | mean time per threshold solve |");
    println!("|---|---|---|");
    for (name, integrator) in settings {
        let opts = Options {
            integrator,
            ..Options::default()
        };
        let start = Instant::now();
        let mut worst = 0.0_f64;
        for &(force, lambda, exact) in &cases {
            let t = critical_duration(&pivot, Shape::Rectangular, force, lambda, &opts, 1e-11)?;
            worst = worst.max(((t - exact) / exact).abs());
        }
        let per = start.elapsed() / cases.len() as u32;
        println!("| {name} | {worst:.1e} | {per:.1?} |");
    }
    Ok(())
}
