//! Trajectory, energy and contact-event files of a single run, and VTK particle files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use entrain_contact::ContactLaw;
use entrain_dem::{Outcome, Partner};

use crate::RunnerError;
use crate::dem::DemScene;
use crate::results::write_atomic;

fn create_dir(dir: &Path) -> Result<(), RunnerError> {
    std::fs::create_dir_all(dir).map_err(|source| RunnerError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Writes `runs/<name>_trajectory.csv`, `_energy.csv`, `_contacts.csv` and, with `vtk`,
/// `vtk/<name>_NNNN.vtp` (the bed and the grain at each sample); returns the files written.
pub fn write<L: ContactLaw>(
    out: &Path,
    name: &str,
    outcome: &Outcome,
    scene: &DemScene<L>,
    energy_scale: f64,
    vtk: bool,
    bed: &entrain_bed::Bed,
) -> Result<Vec<PathBuf>, RunnerError> {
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
        written.extend(frames(&out.join("vtk"), name, outcome, bed)?);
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

/// One `.vtp` file per trajectory sample: the bed with the grain where it was.
fn frames(
    dir: &Path,
    name: &str,
    outcome: &Outcome,
    bed: &entrain_bed::Bed,
) -> Result<Vec<PathBuf>, RunnerError> {
    create_dir(dir)?;
    let mut written = vec![];
    let mut frame = bed.clone();
    for (k, s) in outcome.records.trajectory.iter().enumerate() {
        if let Some(p) = frame.placement.as_mut() {
            p.pocket.rest = s.position;
        }
        let mut buf = vec![];
        let path = dir.join(format!("{name}_{k:04}.vtp"));
        frame
            .write_vtp_spheres(&mut buf)
            .map_err(|source| RunnerError::Io {
                path: path.clone(),
                source,
            })?;
        write_atomic(&path, &buf)?;
        written.push(path);
    }
    Ok(written)
}
