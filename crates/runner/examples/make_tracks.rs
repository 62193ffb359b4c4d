//! Makes the example tracked trajectories of `scenarios/tracked.ron`: the virtual tracker of the
//! electromagnet study on chosen pulses — the exact rolling model on the paper's pocket (8 mm
//! steel grain on 8 mm spheres, `scenarios/beds/paper.ron`), sampled at the paper's 2100
//! frames/s with seeded Gaussian noise of 1 % of d — written as CSV files the Tracked study
//! reads.
//!
//! ```sh
//! cargo run --release -p entrain-runner --example make_tracks            # into scenarios/data/tracked
//! cargo run --release -p entrain-runner --example make_tracks -- DIR     # elsewhere
//! ```
//!
//! Two sets: `calib_*.csv`, the centre in metres in the bed's axes with times in seconds (the
//! format of the Run study's trajectory files), for pulses F = c V² (c = 1.2e-3 N/V²) of known
//! duration; `free_*.csv`, image coordinates in pixels (u along the flow, v downwards, 2e-5 m a
//! pixel) against frame numbers counted from the camera's trigger, for pulses whose duration the
//! study must fit. Each file's first lines say what made it. The output is the same on every
//! machine (seeded noise, fixed formatting); it prints the pulses with their exact λ.

use std::fmt::Write as _;
use std::path::PathBuf;

use entrain_pivot::electromagnet::{Class, predicted_positions};
use entrain_pivot::impulse::Normal;
use entrain_pivot::reference::{rectangular_duration, rectangular_mobility};
use entrain_pivot::{Pivot, PivotError};

/// The magnet constant of the calibration shots (N/V²), the electromagnet study's default.
const C: f64 = 1.2e-3;
/// The camera (frames/s): the paper's Phantom v4.2 at full resolution.
const FRAME_RATE: f64 = 2100.0;
/// Frames tracked after the trigger: 60 ms at 2100 frames/s.
const FRAMES_AFTER: i32 = 126;
/// Frames tracked before the trigger (the grain at rest).
const FRAMES_BEFORE: i32 = 10;
/// Tracking noise on each coordinate (m): 1 % of the 8 mm grain, as the electromagnet study.
const NOISE: f64 = 8e-5;
/// Pixel size of the image files (m/px): the 8 mm grain is 400 px across.
const SCALE: f64 = 2e-5;
/// The resting centre in the image files (px).
const REST_PX: (f64, f64) = (240.0, 310.0);
/// The first seed; shot k uses SEED + k.
const SEED: u64 = 2008;

/// One example shot.
struct Shot {
    file: &'static str,
    /// F/W, or the voltage (V) of F = c V².
    force: Force,
    /// The duration: a target λ (rounded up to whole ms, as the electromagnet's software sets
    /// them) or a duration (s).
    duration: Duration,
    /// Pixels (frame numbers) or metres (seconds).
    pixels: bool,
}

enum Force {
    Voltage(f64),
    FOverW(f64),
}

enum Duration {
    ForLambda(f64),
    Seconds(f64),
}

const SHOTS: [Shot; 10] = [
    shot(
        "calib_4V.csv",
        Force::Voltage(4.0),
        Duration::ForLambda(1.1),
    ),
    shot(
        "calib_5V.csv",
        Force::Voltage(5.0),
        Duration::ForLambda(1.1),
    ),
    shot(
        "calib_6V.csv",
        Force::Voltage(6.0),
        Duration::ForLambda(1.1),
    ),
    shot(
        "calib_7V.csv",
        Force::Voltage(7.0),
        Duration::ForLambda(1.1),
    ),
    shot(
        "calib_8V.csv",
        Force::Voltage(8.0),
        Duration::ForLambda(1.1),
    ),
    shot(
        "calib_5V_near.csv",
        Force::Voltage(5.0),
        Duration::ForLambda(0.7),
    ),
    shot(
        "calib_6V_below.csv",
        Force::Voltage(6.0),
        Duration::ForLambda(0.3),
    ),
    Shot {
        pixels: true,
        ..shot("free_9ms.csv", Force::FOverW(1.6), Duration::Seconds(0.009))
    },
    Shot {
        pixels: true,
        ..shot(
            "free_15ms.csv",
            Force::FOverW(1.05),
            Duration::Seconds(0.015),
        )
    },
    Shot {
        pixels: true,
        ..shot(
            "free_25ms.csv",
            Force::FOverW(0.8),
            Duration::Seconds(0.025),
        )
    },
];

const fn shot(file: &'static str, force: Force, duration: Duration) -> Shot {
    Shot {
        file,
        force,
        duration,
        pixels: false,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| root.join("scenarios/data/tracked"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let bed = entrain_bed::load(root.join("scenarios/beds/paper.ron"))?;
    let placement = bed.placement.ok_or("the paper's bed has a placement")?;
    let pivot = placement.pivot(7850.0, 9.81)?;
    let rest = placement.pocket.rest;
    println!("file,voltage_v,f_over_w,t_s,lambda,class");
    for (k, s) in SHOTS.iter().enumerate() {
        let (voltage, force) = match s.force {
            Force::Voltage(v) => (Some(v), C * v * v),
            Force::FOverW(f) => (None, f * pivot.weight),
        };
        let duration = match s.duration {
            Duration::Seconds(t) => t,
            Duration::ForLambda(l) => (1e3 * rectangular_duration(&pivot, force, l)?).ceil() * 1e-3,
        };
        let lambda = rectangular_mobility(&pivot, force, duration)?;
        let text = track(&pivot, rest, s, k as u64, force, duration, lambda)?;
        std::fs::write(out.join(s.file), text)?;
        println!(
            "{},{},{:.6},{},{:.4},{:?}",
            s.file,
            voltage.map(|v| v.to_string()).unwrap_or_default(),
            force / pivot.weight,
            duration,
            lambda,
            Class::of(lambda)
        );
    }
    Ok(())
}

/// The CSV text of one shot.
fn track(
    pivot: &Pivot,
    rest: glam::DVec3,
    s: &Shot,
    k: u64,
    force: f64,
    duration: f64,
    lambda: f64,
) -> Result<String, PivotError> {
    let after: Vec<f64> = (0..=FRAMES_AFTER)
        .map(|i| f64::from(i) / FRAME_RATE)
        .collect();
    let moved = predicted_positions(pivot, force, duration, &after)?;
    let mut noise = Normal::new(SEED + k);
    let mut text = format!(
        "# entrain example track, made by `cargo run --release -p entrain-runner --example make_tracks`:\n\
         # the exact rolling model on the paper's pocket (scenarios/beds/paper.ron, 7850 kg/m3) under a\n\
         # rectangular pulse F/W = {:.6}, T = {duration} s from t = 0 (lambda = {lambda:.4}), {FRAME_RATE} frames/s,\n\
         # Gaussian noise {NOISE} m on each coordinate (seed {}).\n",
        force / pivot.weight,
        SEED + k
    );
    text.push_str(if s.pixels {
        "frame,u,v\n"
    } else {
        "t_s,x_m,y_m,z_m\n"
    });
    for i in -FRAMES_BEFORE..=FRAMES_AFTER {
        let (x, z) = if i < 0 { (0.0, 0.0) } else { moved[i as usize] };
        let (x, z) = (x + NOISE * noise.sample(), z + NOISE * noise.sample());
        if s.pixels {
            let (u, v) = (REST_PX.0 + x / SCALE, REST_PX.1 - z / SCALE);
            let _ = writeln!(text, "{i},{u:.3},{v:.3}");
        } else {
            let p =
                rest + x * pivot.downstream + z * pivot.up + NOISE * noise.sample() * pivot.axis;
            let t = f64::from(i) / FRAME_RATE;
            let _ = writeln!(text, "{t:.9e},{:.9e},{:.9e},{:.9e}", p.x, p.y, p.z);
        }
    }
    Ok(text)
}
