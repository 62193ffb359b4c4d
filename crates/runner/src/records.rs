//! Trajectory, energy and contact-event files of a single run, and VTK particle files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use entrain_contact::ContactLaw;
use entrain_dem::{Outcome, Partner};

use crate::RunnerError;
use crate::context::Context;
use crate::dem::DemScene;
use crate::results::write_atomic;

fn create_dir(dir: &Path) -> Result<(), RunnerError> {
    std::fs::create_dir_all(dir).map_err(|source| RunnerError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Writes `runs/<name>_trajectory.csv`, `_energy.csv`, `_contacts.csv` and, with `vtk`, the
/// VTK files of `vtk/` (see [`frames`]); returns the files written.
pub fn write<L: ContactLaw>(
    out: &Path,
    name: &str,
    outcome: &Outcome,
    scene: &DemScene<L>,
    vtk: bool,
    ctx: &Context,
) -> Result<Vec<PathBuf>, RunnerError> {
    let energy_scale = ctx.units.energy;
    let dir = out.join("runs");
    create_dir(&dir)?;
    let mut written = vec![];
    for (suffix, text) in [
        ("trajectory", trajectory(outcome, scene)),
        ("energy", energies(outcome, energy_scale)),
        ("contacts", contacts(outcome)),
    ] {
        let path = dir.join(format!("{name}_{suffix}.csv"));
        write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    if vtk {
        written.extend(frames(
            &out.join("vtk"),
            name,
            outcome,
            &ctx.bed,
            ctx.density,
        )?);
    }
    Ok(written)
}

/// The watched grain's samples, with its pivot angle, λ and displacement along the flow.
fn trajectory<L: ContactLaw>(outcome: &Outcome, scene: &DemScene<L>) -> String {
    let w = &scene.watch;
    let mut t = String::from(
        "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,theta_rad,lambda,displacement_m\n",
    );
    let mass = scene.engine.mass(w.body);
    let gravity = scene.engine.gravity();
    for s in &outcome.records.trajectory {
        let (p, v, o) = (s.position, s.velocity, s.angular_velocity);
        let _ = writeln!(
            t,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            s.time,
            p.x,
            p.y,
            p.z,
            v.x,
            v.y,
            v.z,
            o.x,
            o.y,
            o.z,
            w.theta(p),
            w.lambda(p, mass, gravity),
            (p - w.rest).dot(w.flow)
        );
    }
    t
}

/// The energy account's samples, with the two normalised energies of Fig. 11.
fn energies(outcome: &Outcome, energy_scale: f64) -> String {
    let mut e = String::from(
        "t_s,kinetic_translational_J,kinetic_rotational_J,potential_J,stored_J,viscous_J,friction_J,external_work_J,residual_J,potential_norm,kinetic_norm\n",
    );
    let samples = &outcome.records.energies;
    let u0 = samples.first().map_or(0.0, |s| s.potential);
    for s in samples {
        let _ = writeln!(
            e,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            s.time,
            s.kinetic_translational,
            s.kinetic_rotational,
            s.potential,
            s.stored,
            s.viscous,
            s.friction,
            s.external_work,
            s.residual,
            (s.potential - u0) / energy_scale,
            (s.kinetic_translational + s.kinetic_rotational) / energy_scale
        );
    }
    e
}

/// Contacts opened and closed.
fn contacts(outcome: &Outcome) -> String {
    let mut c = String::from("t_s,body,partner_kind,partner,opened\n");
    for ev in &outcome.records.contacts {
        let (kind, idx) = match ev.partner {
            Partner::Fixed(j) => ("fixed", j),
            Partner::Mobile(j) => ("mobile", j),
            Partner::Wall(j) => ("wall", j),
        };
        let _ = writeln!(c, "{:e},{},{kind},{idx},{}", ev.time, ev.body, ev.opened);
    }
    c
}

/// The run for ParaView (and VTK, meshio): `vtk/<name>_bed.vtu`, the fixed spheres once
/// (point data `diameter` m, `material` index into the bed's materials, `role` 0 fixed);
/// `vtk/<name>_NNNN.vtu`, the grain at each trajectory sample (`diameter`, `density` kg/m³,
/// `material` −1 — the grain's material is its density —, `role` 2, `velocity` m/s,
/// `angular_velocity` rad/s, `contact_force` N); and `vtk/<name>.pvd`, the frames with their
/// times (s from the start of the pulse), which ParaView plays as an animation. Show the spheres
/// with the Glyph filter (Sphere, scale by `diameter`, factor 1).
fn frames(
    dir: &Path,
    name: &str,
    outcome: &Outcome,
    bed: &entrain_bed::Bed,
    density: f64,
) -> Result<Vec<PathBuf>, RunnerError> {
    use entrain_bed::vtk::{PointCloud, write_pvd};
    create_dir(dir)?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunnerError::Io { path, source }
    };
    let write = |path: &Path, cloud: &PointCloud| -> Result<(), RunnerError> {
        let mut buf = vec![];
        cloud.write_vtu(&mut buf).map_err(io(path))?;
        write_atomic(path, &buf)
    };
    let mut written = vec![];
    let fixed = &bed.fixed;
    let path = dir.join(format!("{name}_bed.vtu"));
    write(
        &path,
        &PointCloud {
            points: fixed.centres().to_vec(),
            scalars: vec![(
                "diameter".into(),
                fixed.radii().iter().map(|r| 2.0 * r).collect(),
            )],
            integers: vec![
                (
                    "material".into(),
                    fixed.materials().iter().map(|&m| i32::from(m)).collect(),
                ),
                ("role".into(), vec![0; fixed.len()]),
            ],
            vectors: vec![],
        },
    )?;
    written.push(path);
    let diameter = bed
        .placement
        .as_ref()
        .map_or(f64::NAN, |p| p.grain_diameter());
    let mut collection = vec![];
    for (k, s) in outcome.records.trajectory.iter().enumerate() {
        let file = format!("{name}_{k:04}.vtu");
        let path = dir.join(&file);
        write(
            &path,
            &PointCloud {
                points: vec![s.position],
                scalars: vec![
                    ("diameter".into(), vec![diameter]),
                    ("density".into(), vec![density]),
                ],
                integers: vec![("material".into(), vec![-1]), ("role".into(), vec![2])],
                vectors: vec![
                    ("velocity".into(), vec![s.velocity]),
                    ("angular_velocity".into(), vec![s.angular_velocity]),
                    ("contact_force".into(), vec![s.contact_force]),
                ],
            },
        )?;
        collection.push((s.time, file));
        written.push(path);
    }
    let path = dir.join(format!("{name}.pvd"));
    let mut buf = vec![];
    write_pvd(&mut buf, &collection).map_err(io(&path))?;
    write_atomic(&path, &buf)?;
    written.push(path);
    Ok(written)
}
