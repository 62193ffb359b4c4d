//! The paper's Table 1 contact: its restitution, contact time and time-step limits, in closed form
//! and measured by a virtual drop of the 8 mm steel grain onto a fixed bed sphere.
//!
//! `cargo run --release --example table1 [LAW.ron]` (default `scenarios/contacts/table1.ron`).

use std::f64::consts::PI;
use std::process::ExitCode;

use entrain::contact::glam::DVec3;
use entrain::contact::impact::{Partner, impact};
use entrain::contact::{
    Body, ContactLaw, LawVisitor, LinearNormal, NormalSpec, TangentialSpec, params,
};

/// The paper's grain: d = 8 mm steel; 7850 kg/m³ is assumed (the paper gives no density).
const DIAMETER: f64 = 0.008;
const DENSITY: f64 = 7850.0;
const SPEED: f64 = 0.1; // m/s, a gentle drop; the linear law's e and t_c do not depend on it

struct DropTest {
    mass: f64,
    dt: f64,
}

impl LawVisitor for DropTest {
    type Output = Result<entrain::contact::impact::Impact, entrain::contact::ContactError>;
    fn visit<L: ContactLaw>(self, law: L) -> Self::Output {
        let r = DIAMETER / 2.0;
        let grain = Body::mobile(
            DVec3::new(0.0, 0.0, DIAMETER),
            DVec3::new(0.0, 0.0, -SPEED),
            DVec3::ZERO,
            r,
            self.mass,
        )?;
        let bed = Body::fixed(DVec3::ZERO, r)?;
        impact(&law, grain, Partner::Sphere(bed), self.dt, 10_000_000)
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/contacts/table1.ron").to_owned()
    });
    let spec = entrain::load::law_from_file(&path)?;
    let mass = DENSITY * PI / 6.0 * DIAMETER.powi(3);
    println!("law file     {path}");
    println!("law          {}", spec.name());
    println!(
        "grain        d = {} mm, rho = {DENSITY} kg/m3, m = {mass:.4e} kg",
        DIAMETER * 1e3
    );

    let mut dt = 1e-7;
    if let NormalSpec::Linear {
        stiffness,
        damping,
        tension,
        ..
    } = spec.normal
    {
        let normal = LinearNormal::with_damping(stiffness, damping, tension)?;
        let beta = normal.damping_ratio();
        println!("normal       k_n = {stiffness:e} N/m, beta_n = {beta}, tension {tension:?}");
        println!(
            "closed form  (head-on; contact mass m against the fixed bed, m/2 between two grains)"
        );
        let e = normal.restitution()?;
        let tc_bed = normal.contact_time(mass)?;
        let tc_pair = normal.contact_time(mass / 2.0)?;
        println!("  restitution          e   = {e:.4}");
        println!("  contact time, bed    t_c = {:.3} us", tc_bed * 1e6);
        println!("  contact time, pair   t_c = {:.3} us", tc_pair * 1e6);
        println!(
            "  step limit, undamped 2 sqrt(m/k)             = {:.3} us",
            params::critical_dt_undamped(stiffness, mass)? * 1e6
        );
        println!(
            "  step limit, damped   (2/w)(sqrt(1+b^2) - b)  = {:.3} us  (normal mode, one contact)",
            params::critical_dt_damped(stiffness, mass, beta)? * 1e6
        );
        if let TangentialSpec::Linear {
            stiffness: ks,
            damping_ratio,
            ..
        } = spec.tangential
        {
            println!(
                "  step limit, slip-spin mode, m_t = m/3.5       = {:.3} us  (one contact; see docs/contact.md)",
                params::critical_dt_tangential(ks, mass, damping_ratio)? * 1e6
            );
        }
        println!(
            "  Table 1 ceiling      1e-4 s = 100 us, so the limit, not the ceiling, sets the step"
        );
        dt = tc_bed / 1000.0;
    }
    let drop = spec.build(DropTest { mass, dt })??;
    println!(
        "virtual drop onto a fixed bed sphere at {SPEED} m/s, dt = {:.4} us",
        dt * 1e6
    );
    println!("  restitution          e   = {:.4}", drop.restitution);
    println!(
        "  contact time         t_c = {:.3} us",
        drop.contact_time * 1e6
    );
    println!(
        "  peak overlap               {:.3e} m  (of d = {DIAMETER} m)",
        drop.max_overlap
    );
    println!(
        "  peak normal force          {:.3} N  (grain weight {:.4} N)",
        drop.max_force,
        mass * 9.81
    );
    Ok(())
}
