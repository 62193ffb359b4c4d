//! Poured beds: grains of a size distribution rained onto a floor or a base layer, settled by
//! this engine until the mean kinetic energy per grain is below a stated level, then frozen, and
//! measured (packing fraction in an interior region, mean coordination number).
//!
//! The piece is data of the bed crate ([`entrain_bed::PourSpec`], RON kind `Poured(..)`); the
//! bed crate cannot run the DEM (this crate depends on it), so [`resolve`] turns every `Poured`
//! piece of a [`BedSpec`] into the `Spheres` piece of its settled grains before the bed is built.
//!
//! **Protocol.** Diameters are drawn first (all grains, in order, from the piece's seed), then
//! the grains are placed on a cubic lattice of spacing 1.1 × the largest diameter drawn, layer
//! by layer from one largest diameter above what is below, each jittered horizontally by up to
//! 0.04 of that diameter and given a random velocity of up to 0.1 √(g d̄) per component (so
//! that monodisperse columns do not stand on each other), and released under gravity between
//! four side walls (planes at the piece's `x` and `y`). The contacts are the engine's linear
//! spring–dashpot with Coulomb friction: k_n = k_s = m̄ g/(softness · d̄), critical damping ratio
//! 0.5 on the normal dashpot (the paper's Table 1; restitution 0.30 with the no-tension cut-off
//! used here, so a contact never pulls), no shear dashpot, μ the piece's `friction` on every
//! contact, no rolling resistance; the step is half the engine's stability limit for 12
//! contacts a grain. A background damping (the settling law's, [`QUENCH_RATE`]) relaxes every
//! velocity and spin throughout, so the grains rain at a terminal speed of √(2 g d̄) — a pour
//! like a slow rain or a settling through a viscous fluid, not a drop from a height. After the
//! top of the cloud has had time to fall freely to the base, the mean kinetic energy per grain
//! is checked every [`CHECK_STEPS`] steps; the pour is frozen when it is below `rest_energy` ×
//! m̄ g d̄. The packing fraction of a poured bed depends on this protocol — the
//! friction, the damping, the height of fall, the rate of deposition — which is why the
//! published values for poured spheres are a range (random loose ≈ 0.55–0.60, Onoda & Liniger
//! 1990, to random close ≈ 0.64, Scott & Kilgour 1969), not a number.
//!
//! **Freezing.** The settled grains overlap their neighbours by ~softness × their diameter
//! times the load they carry; a bed accepts touching spheres only within
//! [`entrain_bed::OVERLAP_TOLERANCE`]. Every poured radius therefore loses half its largest
//! overlap with another grain (the other grain loses at least the other half) and all of its
//! largest overlap with a fixed sphere or a wall: the frozen bed has no overlap, the grains keep
//! their centres, and the grains near the surface, which carry little, keep their size to
//! ~softness. The largest and the mean relative shrink are in the report (at the default
//! softness, ~10⁻³ and ~10⁻⁴ for a pile ten grains deep). Contacts are counted on the settled
//! state, before the shrink; the packing fraction on the frozen bed, after it.
//!
//! **Measures.** In the interior region: [`MARGIN_DIAMETERS`] mean diameters inside the side
//! walls, above the base (the top of what was below) and below the free surface (the median
//! over columns of 2 d̄ × 2 d̄ of the highest grain top). The packing fraction is the volume of
//! the spheres inside that box (each sphere cut by the box, on a 32³ sub-grid of its own cube)
//! over the box's volume. The coordination number counts, for every grain whose centre is in
//! the box, its contacts with overlap > 0 (grains, fixed spheres, walls); the mean is given over
//! all those grains, and again without rattlers — grains with fewer than
//! [`RATTLER_CONTACTS`] contacts, which carry no load but their own.

use std::path::Path;
use std::time::Instant;

use entrain_base::Grid;
use entrain_bed::rng::Rng;
use entrain_bed::{Bed, BedError, BedSpec, PieceKind, PourSpec, SphereSpec, WallShape};
use entrain_contact::{
    Body, Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Plane, Tension,
};
use glam::DVec3;

use crate::{DemError, Engine, FixedSpheres, TimeStep, Wall};

/// Steps between two checks of the kinetic energy: a check costs about a step, and 100 steps
/// are ~1 % of a pour.
pub const CHECK_STEPS: u64 = 100;
/// The margin of the interior region, in mean grain diameters, from the side walls, the base and
/// the free surface: the ordering a flat wall imposes on a random packing decays within 2–3
/// diameters (the density oscillations next to a wall), and the free surface is loose over a
/// diameter or two.
pub const MARGIN_DIAMETERS: f64 = 2.0;
/// A grain with fewer contacts than this is a rattler: with one contact (or none) it carries
/// its own weight at most, no load of its neighbours.
pub const RATTLER_CONTACTS: usize = 2;
/// The grains' density (kg/m³) in the pour. The settled geometry does not depend on it (the
/// stiffness scales with the grain's weight), so it is a constant, not a field.
pub const POUR_DENSITY: f64 = 2650.0;
/// Gravity (m/s²) of the pour; as for the density, the settled geometry does not depend on it.
pub const POUR_GRAVITY: f64 = 9.81;
/// Sub-grid points per axis of a sphere's cube when the interior box cuts it: the volume of a
/// cut sphere is then known to ~1/32 of its boundary shell, and the errors of the ~10² cut
/// spheres of a pour average out to ~10⁻⁴ of the box's solid volume.
const VOLUME_GRID: usize = 32;
/// Damping ratio of the normal dashpot during the pour (Table 1). The shear dashpot is off:
/// acting through the small rotational inertia it cuts the stable step threefold (physics.md
/// §4; measured here at softness 10⁻⁵: 8.2 µs against 26 µs), and Coulomb slip and the
/// background damping dissipate what it would.
const POUR_DAMPING: f64 = 0.5;
/// Contacts per grain the time step is derived for: a grain wedged against a side wall in a
/// dense pile has up to ~12. With the engine's default for piles (6) such a grain's spin mode
/// grew slowly at rest (measured: a wall grain spinning up to 4 rad/s over a second, the pour
/// never at rest), with 12 it does not.
const POUR_COORDINATION: usize = 12;
/// The background damping of the settling law, in units of 1/t_ff (t_ff = √(2 d̄/g)): every
/// [`CHECK_STEPS`] steps, every velocity and spin is multiplied by e^(−rate Δt/t_ff). The grains
/// then rain at a terminal speed g t_ff/rate = √(2 g d̄) (at rate 1: the speed of a free fall
/// through half a diameter), so that the overlap of an impact stays ~1.4 % of a diameter at the
/// default softness (free-falling from ten grains up they reached 9 % of a radius, and a pour of
/// mixed sizes went past the engine's 10 % limit); and a frictional pile of spheres, which keeps
/// a few grains rolling on its surface or spinning in a loose cage for seconds (no contact
/// resists pure rolling, or spinning about a lone contact), comes to rest within a few t_ff.
pub const QUENCH_RATE: f64 = 1.0;

/// A pour that did not give a bed: what went wrong, and which field of the piece to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PourError {
    /// The pour cannot be done or did not end as asked; `field` is relative to the piece kind
    /// (`max_time_s`, `x`, …) or empty for the piece as a whole.
    #[error("{message}")]
    Field {
        /// The field to change (relative to `Poured`), or "".
        field: &'static str,
        /// What happened and what to do.
        message: String,
    },
    /// The engine refused the scene or went unstable.
    #[error("the DEM: {0}")]
    Dem(#[from] DemError),
    /// The piece's fields are out of range (from [`PourSpec::validate`]).
    #[error(transparent)]
    Bed(#[from] BedError),
}

/// The settled grains and what was measured on them.
#[derive(Debug, Clone, PartialEq)]
pub struct Poured {
    /// The frozen grains in release order (centres and diameters, m), each shrunk (at most by
    /// [`PourReport::shrink`] of its radius) so that none overlaps another sphere or a wall.
    pub spheres: Vec<SphereSpec>,
    /// The pour's figures.
    pub report: PourReport,
}

/// What a pour did and measured.
#[derive(Debug, Clone, PartialEq)]
pub struct PourReport {
    /// Grains poured.
    pub grains: usize,
    /// Their mean diameter d̄ by number (m), as drawn.
    pub mean_diameter: f64,
    /// Contact stiffness k_n = k_s (N/m) = m̄ g/(softness d̄).
    pub stiffness: f64,
    /// Time step (s).
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Mean kinetic energy per grain at the freeze, over m̄ g d̄.
    pub kinetic: f64,
    /// The largest relative shrink of a radius at the freeze (see the module's "Freezing").
    pub shrink: f64,
    /// The mean relative shrink of a radius at the freeze.
    pub shrink_mean: f64,
    /// Height of the base (m): the top of what was below the pour, under its area.
    pub base_z: f64,
    /// Height of the free surface (m): the median over columns of the highest grain top.
    pub surface_z: f64,
    /// The interior region (lower and upper corner, m), or `None` when the pile is too small
    /// for one ([`MARGIN_DIAMETERS`] on every side).
    pub region: Option<(DVec3, DVec3)>,
    /// Packing fraction φ of the frozen grains in the region.
    pub packing_fraction: Option<f64>,
    /// The coordination numbers of the grains with their centre in the region.
    pub coordination: Option<Coordination>,
    /// Wall-clock time of the pour (s).
    pub wall_s: f64,
}

/// Mean contact numbers (overlap > 0) of the grains in a region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coordination {
    /// Grains counted (centre in the region).
    pub grains: usize,
    /// Mean contacts per grain, all grains.
    pub mean: f64,
    /// Grains with fewer than [`RATTLER_CONTACTS`] contacts.
    pub rattlers: usize,
    /// Mean contacts per grain, rattlers left out.
    pub mean_without_rattlers: f64,
}

/// A bed spec with every `Poured` piece replaced by its settled grains, and the reports.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The spec, ready to build.
    pub spec: BedSpec,
    /// The index of each poured piece and its report, in piece order.
    pub pours: Vec<(usize, PourReport)>,
}

/// Replaces every `Poured` piece of `spec` by a `Spheres` piece of its settled grains (same
/// material, mobility and regions), in piece order: a piece is poured onto the fixed spheres of
/// the pieces before it (themselves resolved) and the bed's walls. Relative CSV paths are read
/// from `base_dir`. Errors name the piece's field (`pieces[1].kind.Poured.max_time_s`), to be
/// located in the RON text with [`BedError::located`]. A spec without a poured piece comes back
/// as it was. Nothing is cached: the same spec pours again, to the same grains.
pub fn resolve(spec: &BedSpec, base_dir: &Path) -> Result<Resolved, BedError> {
    let mut out = spec.clone();
    let mut pours = vec![];
    for i in 0..out.pieces.len() {
        let Some(p) = out.pieces[i].kind.pour() else {
            continue;
        };
        let field = format!("pieces[{i}].kind.Poured");
        p.validate(&field)?;
        if out.pieces[i].perturb.is_some() {
            return Err(BedError::Invalid {
                field: format!("pieces[{i}].perturb"),
                message: "does not apply to a Poured piece: its sizes are its `diameter` and its randomness its `seed`".into(),
            });
        }
        let below = BedSpec {
            pieces: out.pieces[..i].to_vec(),
            walls: out.walls.clone(),
            placement: None,
        }
        .build_in(base_dir)?;
        let poured = pour(&p, &below).map_err(|e| match e {
            PourError::Bed(b) => b,
            PourError::Field { field: f, message } => BedError::Invalid {
                field: if f.is_empty() {
                    field.clone()
                } else {
                    format!("{field}.{f}")
                },
                message,
            },
            PourError::Dem(d) => BedError::Invalid {
                field: field.clone(),
                message: format!("the pour's DEM failed: {d}"),
            },
        })?;
        out.pieces[i].kind = PieceKind::Spheres {
            spheres: poured.spheres,
            frame_deg: 0.0,
        };
        pours.push((i, poured.report));
    }
    Ok(Resolved { spec: out, pours })
}

/// Whether a spec has a `Poured` piece (and so needs [`resolve`] before it builds).
pub fn has_poured(spec: &BedSpec) -> bool {
    spec.pieces
        .iter()
        .any(|p| matches!(p.kind, PieceKind::Poured { .. }))
}

/// Pours `spec` onto `below` (its fixed spheres and walls; its mobile spheres are ignored) and
/// freezes it; see the module documentation for the protocol and the measures. Deterministic:
/// the same spec and bed give the same grains bit for bit, on any thread count.
pub fn pour(spec: &PourSpec, below: &Bed) -> Result<Poured, PourError> {
    let clock = Instant::now();
    spec.validate("Poured")?;
    let g = POUR_GRAVITY;
    let (x0, x1) = spec.x;
    let (y0, y1) = spec.y;
    let n = spec.grains as usize;
    let mut rng = Rng::new(spec.seed);
    let diameters: Vec<f64> = (0..n).map(|_| spec.diameter.sample(&mut rng)).collect();
    let d_mean = diameters.iter().sum::<f64>() / n as f64;
    let d_max = diameters.iter().fold(0.0f64, |a, &b| a.max(b));
    let base_z = base_height(below, spec.x, spec.y).ok_or_else(|| PourError::Field {
        field: "",
        message: format!(
            "nothing to land on under x {:?}, y {:?}: put a floor (a HalfSpace wall with an upward normal) or a fixed piece before the Poured piece",
            spec.x, spec.y
        ),
    })?;

    // The release lattice.
    let s = 1.1 * d_max;
    let margin = 0.55 * d_max;
    let nx = (((x1 - x0 - 2.0 * margin) / s).floor() as usize).saturating_add(1);
    let ny = (((y1 - y0 - 2.0 * margin) / s).floor() as usize).saturating_add(1);
    let per_layer = nx * ny;
    let layers = n.div_ceil(per_layer);
    let z_first = base_z + 0.6 * d_max;
    let z_last = z_first + (layers - 1) as f64 * s;
    if z_last > entrain_bed::MAX_COORDINATE {
        return Err(PourError::Field {
            field: "grains",
            message: format!(
                "{n} grains in {nx} × {ny} columns make a cloud {layers} grains high, beyond ±1e6 m: widen x and y"
            ),
        });
    }

    let m_mean = POUR_DENSITY * std::f64::consts::PI / 6.0 * d_mean.powi(3);
    let k = m_mean * g / (spec.softness * d_mean);
    let law: LinearCoulomb = Law::new(
        LinearNormal::new(k, POUR_DAMPING, Tension::CutOff).map_err(DemError::from)?,
        LinearTangential::new(k, spec.friction, 0.0, true).map_err(DemError::from)?,
        NoRolling,
    );
    let fixed = FixedSpheres::from_bed(below);
    let mut e = Engine::new(
        law,
        fixed,
        DVec3::new(0.0, 0.0, -g),
        TimeStep::Auto { safety: 0.5 },
    )
    .with_coordination(POUR_COORDINATION);
    let bed_walls = Wall::from_bed(below);
    for w in &bed_walls {
        e.add_wall(w.clone());
    }
    for (p, normal) in [
        (DVec3::new(x0, 0.0, 0.0), DVec3::X),
        (DVec3::new(x1, 0.0, 0.0), -DVec3::X),
        (DVec3::new(0.0, y0, 0.0), DVec3::Y),
        (DVec3::new(0.0, y1, 0.0), -DVec3::Y),
    ] {
        e.add_wall(Wall::Plane(Plane::new(p, normal).map_err(DemError::from)?));
    }
    let v_scale = 0.1 * (g * d_mean).sqrt();
    for (k_grain, &d) in diameters.iter().enumerate() {
        let (i, j, l) = (k_grain % nx, (k_grain / nx) % ny, k_grain / per_layer);
        let jitter = 0.04 * d_max;
        let p = DVec3::new(
            x0 + margin + i as f64 * s + jitter * (2.0 * rng.uniform() - 1.0),
            y0 + margin + j as f64 * s + jitter * (2.0 * rng.uniform() - 1.0),
            z_first + l as f64 * s,
        );
        let b = e.add_sphere(p, 0.5 * d, POUR_DENSITY);
        let v = DVec3::new(
            2.0 * rng.uniform() - 1.0,
            2.0 * rng.uniform() - 1.0,
            2.0 * rng.uniform() - 1.0,
        ) * v_scale;
        e.set_velocity(b, v);
    }
    let dt = e.resolve()?;

    // Settle: the top of the cloud needs √(2h/g) to reach the base; the energy is checked after.
    let fall = (2.0 * (z_last - base_z + d_max) / g).sqrt();
    let unit = m_mean * g * d_mean;
    let kinetic = |e: &Engine<LinearCoulomb>| {
        let mut sum = 0.0;
        for i in 0..e.len() {
            let m = e.mass(i);
            let r = e.radius(i);
            sum += 0.5 * m * e.velocity(i).length_squared()
                + 0.2 * m * r * r * e.angular_velocity(i).length_squared();
        }
        sum / e.len() as f64 / unit
    };
    let t_ff = (2.0 * d_mean / g).sqrt();
    let lowest = base_z - 10.0 * d_max;
    let ke = loop {
        for _ in 0..CHECK_STEPS {
            e.step()?;
        }
        // The settling law's background damping: velocities and spins relax at the rate
        // QUENCH_RATE/t_ff.
        let keep = (-QUENCH_RATE * (CHECK_STEPS as f64 * dt) / t_ff).exp();
        for i in 0..e.len() {
            let (v, w) = (e.velocity(i), e.angular_velocity(i));
            e.set_velocity(i, v * keep);
            e.set_angular_velocity(i, w * keep);
        }
        let settling = e.time() >= fall;
        let ke = kinetic(&e);
        if settling && ke <= spec.rest_energy {
            break ke;
        }
        if let Some(i) = (0..e.len()).find(|&i| e.position(i).z < lowest) {
            return Err(PourError::Field {
                field: "",
                message: format!(
                    "grain {i} fell through what is below (to z = {:e} m, the base is at {base_z:e} m): the fixed spheres under x {:?}, y {:?} leave gaps; add a floor (a HalfSpace wall)",
                    e.position(i).z,
                    spec.x,
                    spec.y
                ),
            });
        }
        if e.time() >= spec.max_time_s {
            let why = if settling {
                format!(
                    "the mean kinetic energy per grain is {ke:.3e} m̄ g d̄, above rest_energy = {:e}",
                    spec.rest_energy
                )
            } else {
                format!("the top of the cloud needs ~{fall:.3} s to land")
            };
            return Err(PourError::Field {
                field: "max_time_s",
                message: format!(
                    "not at rest after {} s ({} steps): {why}; raise max_time_s (or rest_energy)",
                    spec.max_time_s,
                    e.steps(),
                ),
            });
        }
    };

    // Freeze: contacts on the settled state, then the shrink.
    let centres: Vec<DVec3> = (0..n).map(|i| e.position(i)).collect();
    let radii: Vec<f64> = (0..n).map(|i| e.radius(i)).collect();
    let contacts = count_contacts(&centres, &radii, below, &bed_walls)?;
    let spheres: Vec<SphereSpec> = centres
        .iter()
        .zip(&radii)
        .zip(&contacts.shrink)
        .map(|((&c, &r), &s)| SphereSpec {
            centre: c,
            diameter: 2.0 * (r - s),
        })
        .collect();
    let relative = contacts.shrink.iter().zip(&radii).map(|(s, r)| s / r);
    let shrink = relative.clone().fold(0.0f64, f64::max);
    let shrink_mean = relative.sum::<f64>() / n as f64;

    // Measure.
    let surface_z = surface(&spheres, spec.x, spec.y, d_mean);
    let m = MARGIN_DIAMETERS * d_mean;
    let lo = DVec3::new(x0 + m, y0 + m, base_z + m);
    let hi = DVec3::new(x1 - m, y1 - m, surface_z - m);
    let region = (hi.cmpgt(lo).all()).then_some((lo, hi));
    let packing_fraction = region.map(|(lo, hi)| packing(&spheres, lo, hi));
    let coordination = region.map(|(lo, hi)| {
        let inside: Vec<usize> = (0..n)
            .filter(|&i| centres[i].cmpge(lo).all() && centres[i].cmple(hi).all())
            .map(|i| contacts.per_grain[i])
            .collect();
        let total: usize = inside.iter().sum();
        let rattlers = inside.iter().filter(|&&c| c < RATTLER_CONTACTS).count();
        let held: usize = inside.iter().filter(|&&c| c >= RATTLER_CONTACTS).sum();
        let mean = |sum: usize, count: usize| {
            if count == 0 {
                0.0
            } else {
                sum as f64 / count as f64
            }
        };
        Coordination {
            grains: inside.len(),
            mean: mean(total, inside.len()),
            rattlers,
            mean_without_rattlers: mean(held, inside.len() - rattlers),
        }
    });
    Ok(Poured {
        spheres,
        report: PourReport {
            grains: n,
            mean_diameter: d_mean,
            stiffness: k,
            dt,
            steps: e.steps(),
            time_s: e.time(),
            kinetic: ke,
            shrink,
            shrink_mean,
            base_z,
            surface_z,
            region,
            packing_fraction,
            coordination,
            wall_s: clock.elapsed().as_secs_f64(),
        },
    })
}

/// The top of what is below the area (m): the highest fixed sphere top whose sphere reaches
/// into the area, the height of every upward half-space at the area's corners, and the top of
/// every box or mesh whose bounding box holds the area's centre; `None` when there is nothing.
fn base_height(below: &Bed, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Option<f64> {
    let mut top: Option<f64> = None;
    let mut raise = |z: f64| top = Some(top.map_or(z, |t: f64| t.max(z)));
    let f = &below.fixed;
    for (c, r) in f.centres().iter().zip(f.radii()) {
        if c.x + r > x0 && c.x - r < x1 && c.y + r > y0 && c.y - r < y1 {
            raise(c.z + r);
        }
    }
    let centre = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    for w in &below.walls {
        match &w.shape {
            WallShape::HalfSpace(h) => {
                let n = w.pose.rotation * h.normal;
                let p = w.pose.translation;
                // A floor faces up; a steep or downward plane is a side or a roof.
                if n.z > 1e-6 {
                    for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
                        raise(p.z - (n.x * (x - p.x) + n.y * (y - p.y)) / n.z);
                    }
                }
            }
            _ => {
                let aabb = w.shape.as_shape().compute_aabb(&w.pose);
                if (aabb.mins.x..=aabb.maxs.x).contains(&centre.0)
                    && (aabb.mins.y..=aabb.maxs.y).contains(&centre.1)
                {
                    raise(aabb.maxs.z);
                }
            }
        }
    }
    top
}

/// Contacts of the settled grains and the shrink that removes every overlap.
struct Contacts {
    /// Contacts (overlap > 0) of each grain: grains, fixed spheres, the bed's walls.
    per_grain: Vec<usize>,
    /// How much each grain's radius must lose (m, ≥ 0) so that it overlaps nothing: half its
    /// largest overlap with another grain (which loses the other half, or more), its whole
    /// largest overlap with a fixed sphere or a wall.
    shrink: Vec<f64>,
}

fn count_contacts(
    centres: &[DVec3],
    radii: &[f64],
    below: &Bed,
    walls: &[Wall],
) -> Result<Contacts, PourError> {
    let n = centres.len();
    let r_max = radii.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut per_grain = vec![0usize; n];
    let mut shrink = vec![0.0f64; n];
    let grid = Grid::from_points(centres, 2.0 * r_max);
    for i in 0..n {
        grid.query(centres[i], radii[i] + r_max, |j| {
            if j > i {
                let gap = (centres[i] - centres[j]).length() - (radii[i] + radii[j]);
                if gap < 0.0 {
                    per_grain[i] += 1;
                    per_grain[j] += 1;
                    shrink[i] = shrink[i].max(-0.5 * gap);
                    shrink[j] = shrink[j].max(-0.5 * gap);
                }
            }
        });
    }
    let f = &below.fixed;
    if !f.is_empty() {
        let rf = f.radii().iter().fold(0.0f64, |a, &b| a.max(b));
        let fixed = Grid::from_points(f.centres(), 2.0 * rf);
        for i in 0..n {
            fixed.query(centres[i], radii[i] + rf, |j| {
                let gap = (centres[i] - f.centres()[j]).length() - (radii[i] + f.radii()[j]);
                if gap < 0.0 {
                    per_grain[i] += 1;
                    shrink[i] = shrink[i].max(-gap);
                }
            });
        }
    }
    for i in 0..n {
        // Unit mass: only the geometry of the contact is used.
        let body = Body::mobile(centres[i], DVec3::ZERO, DVec3::ZERO, radii[i], 1.0)
            .map_err(DemError::from)?;
        for w in walls {
            if let Some(k) = w.contact(&body).map_err(DemError::from)? {
                if k.overlap > 0.0 {
                    per_grain[i] += 1;
                    shrink[i] = shrink[i].max(k.overlap);
                }
            }
        }
    }
    Ok(Contacts { per_grain, shrink })
}

/// The free surface (m): over columns 2 d̄ wide covering the area, the median of the highest
/// sphere top of each column that holds a sphere centre.
fn surface(spheres: &[SphereSpec], (x0, x1): (f64, f64), (y0, y1): (f64, f64), d: f64) -> f64 {
    let w = 2.0 * d;
    let cx = (((x1 - x0) / w).ceil() as usize).max(1);
    let cy = (((y1 - y0) / w).ceil() as usize).max(1);
    let mut top = vec![f64::NEG_INFINITY; cx * cy];
    for s in spheres {
        let i = (((s.centre.x - x0) / w).floor().max(0.0) as usize).min(cx - 1);
        let j = (((s.centre.y - y0) / w).floor().max(0.0) as usize).min(cy - 1);
        let t = &mut top[j * cx + i];
        *t = t.max(s.centre.z + 0.5 * s.diameter);
    }
    let mut tops: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    tops.sort_by(f64::total_cmp);
    tops[tops.len() / 2]
}

/// The packing fraction in the box [lo, hi]: the spheres' volume inside it over its volume.
pub fn packing(spheres: &[SphereSpec], lo: DVec3, hi: DVec3) -> f64 {
    let solid: f64 = spheres
        .iter()
        .map(|s| sphere_in_box(s.centre, 0.5 * s.diameter, lo, hi))
        .sum();
    let size = hi - lo;
    solid / (size.x * size.y * size.z)
}

/// The volume of a sphere inside an axis-aligned box: exact when the sphere is wholly in or out,
/// else the sphere's volume times the fraction of its points (a [`VOLUME_GRID`]³ sub-grid of its
/// cube) inside the box.
fn sphere_in_box(c: DVec3, r: f64, lo: DVec3, hi: DVec3) -> f64 {
    let volume = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    if (c - r).cmpge(lo).all() && (c + r).cmple(hi).all() {
        return volume;
    }
    if (c + r).cmplt(lo).any() || (c - r).cmpgt(hi).any() {
        return 0.0;
    }
    let h = 2.0 * r / VOLUME_GRID as f64;
    let (mut in_sphere, mut in_both) = (0u64, 0u64);
    for k in 0..VOLUME_GRID {
        let z = -r + (k as f64 + 0.5) * h;
        for j in 0..VOLUME_GRID {
            let y = -r + (j as f64 + 0.5) * h;
            for i in 0..VOLUME_GRID {
                let x = -r + (i as f64 + 0.5) * h;
                if x * x + y * y + z * z <= r * r {
                    in_sphere += 1;
                    let p = c + DVec3::new(x, y, z);
                    if p.cmpge(lo).all() && p.cmple(hi).all() {
                        in_both += 1;
                    }
                }
            }
        }
    }
    volume * in_both as f64 / in_sphere as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere cut in half by a face of the box counts half its volume (to the sub-grid's
    /// resolution: the grid is symmetric about the centre, so exactly half).
    #[test]
    fn a_halved_sphere_counts_half() {
        let r = 0.004;
        let v = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let half = sphere_in_box(DVec3::ZERO, r, DVec3::new(0.0, -1.0, -1.0), DVec3::ONE);
        assert!((half / v - 0.5).abs() < 1e-12, "{}", half / v);
        let quarter = sphere_in_box(DVec3::ZERO, r, DVec3::new(0.0, 0.0, -1.0), DVec3::ONE);
        assert!((quarter / v - 0.25).abs() < 1e-12, "{}", quarter / v);
        assert_eq!(
            sphere_in_box(DVec3::ZERO, r, DVec3::splat(-1.0), DVec3::ONE),
            v
        );
        assert_eq!(
            sphere_in_box(DVec3::ZERO, r, DVec3::ONE, DVec3::splat(2.0)),
            0.0
        );
    }
}
