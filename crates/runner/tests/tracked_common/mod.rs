//! What the Tracked study's tests share: the paper's pocket, an independent exact trajectory,
//! track files written as a user would, and scenarios around them.

#![allow(dead_code)] // each test file uses its own part

use std::path::{Path, PathBuf};

use entrain_base::scratch::Scratch;
use entrain_pivot::electromagnet::position_at;
use entrain_pivot::exact::{End, Integrator, Options};
use entrain_pivot::impulse::Normal;
use entrain_pivot::{Forcing, Pivot, simulate};
use glam::DVec3;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh folder for one test.
pub fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("tracked-{name}"))
}

/// The paper's pocket as the scenarios build it (`scenarios/beds/paper.ron`, 7850 kg/m³,
/// 9.81 m/s²) and the grain's resting centre in the bed's axes.
pub fn paper() -> (Pivot, DVec3) {
    let bed = entrain_bed::load(root().join("scenarios/beds/paper.ron")).unwrap();
    let placement = bed.placement.unwrap();
    (
        placement.pivot(7850.0, 9.81).unwrap(),
        placement.pocket.rest,
    )
}

/// The exact trajectory (x, z from rest) at `times` (s from the pulse start; at rest before
/// it), independently of the fits' forward model: one run per time ending exactly on it (a
/// pulse of duration min(t, T) agrees with the whole pulse up to t), at rtol 1e-12, with no
/// interpolation.
pub fn truth(p: &Pivot, force: f64, pulse: f64, times: &[f64]) -> Vec<(f64, f64)> {
    times
        .iter()
        .map(|&t| {
            if t <= 0.0 {
                return (0.0, 0.0);
            }
            let options = Options {
                integrator: Integrator::Dopri5 {
                    rtol: 1e-12,
                    atol: 1e-14,
                },
                record: true,
                time_limit: Some((t - pulse).max(0.0)),
                ..Options::default()
            };
            let o = simulate(
                p,
                &Forcing::rectangular(force, t.min(pulse)).unwrap(),
                &options,
            )
            .unwrap();
            let theta = match o.end {
                End::Returned => p.theta0,
                End::Landed => p.theta_landing,
                _ => o.trajectory.last().unwrap().theta,
            };
            position_at(p, theta)
        })
        .collect()
}

/// Frame k's time at 2100 frames/s.
pub fn frame_time(k: i32) -> f64 {
    f64::from(k) / 2100.0
}

/// The paper's camera: frames −`before` to 126 (60 ms after the trigger) at 2100 frames/s.
pub fn frames(before: i32) -> Vec<i32> {
    (-before..=126).collect()
}

/// A track in metres in the bed's axes (`t_s,x_m,y_m,z_m`) of the pulse (F, T), with seeded
/// Gaussian noise `sigma` (m) on each coordinate, printed with 10 digits.
pub fn metres_csv(
    p: &Pivot,
    rest: DVec3,
    pulse: (f64, f64),
    frames: &[i32],
    sigma: f64,
    seed: u64,
) -> String {
    let times: Vec<f64> = frames.iter().map(|&k| frame_time(k)).collect();
    let mut noise = Normal::new(seed);
    let mut text = String::from("t_s,x_m,y_m,z_m\n");
    for (&t, (x, z)) in times.iter().zip(truth(p, pulse.0, pulse.1, &times)) {
        let c = rest
            + (x + sigma * noise.sample()) * p.downstream
            + (z + sigma * noise.sample()) * p.up
            + sigma * noise.sample() * p.axis;
        text.push_str(&format!("{t:.9e},{:.9e},{:.9e},{:.9e}\n", c.x, c.y, c.z));
    }
    text
}

/// A track in image pixels against frame numbers (`frame,u,v`; u along the flow, v downwards,
/// `scale` m a pixel, the grain at rest at (300, 200) px), with seeded noise `sigma` (m).
pub fn pixels_csv(
    p: &Pivot,
    pulse: (f64, f64),
    frames: &[i32],
    scale: f64,
    sigma: f64,
    seed: u64,
) -> String {
    let times: Vec<f64> = frames.iter().map(|&k| frame_time(k)).collect();
    let mut noise = Normal::new(seed);
    let mut text = String::from("frame,u,v\n");
    for (&k, (x, z)) in frames.iter().zip(truth(p, pulse.0, pulse.1, &times)) {
        let (x, z) = (x + sigma * noise.sample(), z + sigma * noise.sample());
        text.push_str(&format!(
            "{k},{:.4},{:.4}\n",
            300.0 + x / scale,
            200.0 - z / scale
        ));
    }
    text
}

/// A scenario `s.ron` in `dir` on the paper's bed and law with `studies` (RON text).
pub fn scenario(dir: &Path, studies: &str, plots: bool) -> PathBuf {
    let s = root().join("scenarios");
    let text = format!(
        "(\n    name: \"t\",\n    law: Path(\"{}\"),\n    bed: Path(\"{}\"),\n    studies: [\n{studies}\n    ],\n    outputs: (plots: {plots}),\n)\n",
        s.join("contacts/table1.ron").display(),
        s.join("beds/paper.ron").display(),
    );
    let path = dir.join("s.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// The lines of a study's table `tracked_<name>.csv`, each as (column, value) pairs by name.
pub fn table(out: &Path, study: &str) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(out.join(format!("tracked_{study}.csv"))).unwrap();
    let headers = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            headers
                .iter()
                .zip(rec.iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

/// A number of a table line.
pub fn num(line: &std::collections::HashMap<String, String>, column: &str) -> f64 {
    line[column]
        .parse()
        .unwrap_or_else(|_| panic!("{column}: {:?}", line[column]))
}
