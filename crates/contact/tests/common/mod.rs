//! Helpers shared by the analytic tests.

#![allow(dead_code)]

pub use entrain_contact::impact::{Impact, Partner};

/// The impact integrator with a step budget no test reaches.
pub fn impact<L: entrain_contact::ContactLaw>(
    law: &L,
    a: entrain_contact::Body,
    partner: Partner,
    dt: f64,
) -> Impact {
    entrain_contact::impact::impact(law, a, partner, dt, 100_000_000).expect("impact")
}

/// Relative error.
pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Slope of log(err) against log(dt) by least squares.
pub fn order(dts: &[f64], errs: &[f64]) -> f64 {
    let xs: Vec<f64> = dts.iter().map(|d| d.ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let n = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}
