//! From a specification to a bed: pieces, perturbation, regions, walls, validation, placement.

use std::path::Path;

use glam::{DQuat, DVec3};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Cuboid, HalfSpace, TriMesh};

use crate::bed::{Bed, PieceSpan, Spheres, Wall, WallShape};
use crate::error::{self, BedError, Result};
use crate::overlap::{check_overlaps, check_walls};
use crate::rng::Rng;
use crate::spec::{
    Anchor, BedSpec, DiameterDistribution, Jitter, Perturbation, PieceKind, PieceSpec,
    PlacementSpec, SphereSpec, Stacking, WallSpec,
};

/// Largest number of spheres in a bed (fixed and mobile together), checked before anything is
/// allocated: 2 × 10⁸ spheres hold 6.8 GB (34 bytes a sphere) plus 3.2 GB of neighbour grid
/// while checking overlaps — beyond any DEM run this crate feeds, so a larger count is taken for
/// a typo (`nx: 60000, ny: 60000`) rather than an attempt to allocate ~120 GB. It also keeps
/// every index of the neighbour grids (≤ 2n + 64 cells, stored as `u32`) far inside `u32`.
pub const MAX_SPHERES: usize = 200_000_000;

/// Reads, parses, builds and validates a bed file. Relative CSV paths are relative to the
/// file's directory; semantic errors are prefixed with the file name.
pub fn load(path: impl AsRef<Path>) -> Result<Bed> {
    let path = path.as_ref();
    let (text, file) = crate::spec::read_text(path)?;
    from_ron(&text, &file, path.parent().unwrap_or(Path::new(".")))
}

/// Parses and builds a bed from RON text; `file` names the source in messages and relative CSV
/// paths are relative to `base_dir`.
pub fn from_ron(text: &str, file: &str, base_dir: &Path) -> Result<Bed> {
    let spec = BedSpec::from_ron(text, file)?;
    spec.build_in(base_dir).map_err(|e| e.located(file, text))
}

impl BedSpec {
    /// Builds the bed (relative CSV paths from the current directory); see [`BedSpec::build_in`].
    pub fn build(&self) -> Result<Bed> {
        self.build_in(Path::new("."))
    }

    /// Validates every field, builds the spheres and walls, checks that no two spheres overlap
    /// and no sphere penetrates a wall, and — with a placement — finds the pockets for the grain,
    /// places it and follows the chain downstream. Relative CSV paths are relative to `base_dir`.
    pub fn build_in(&self, base_dir: &Path) -> Result<Bed> {
        if let Some(p) = &self.placement {
            p.validate()?;
        }
        // Read CSV pieces first, so counting and validation see their spheres.
        let mut lists: Vec<Option<Vec<SphereSpec>>> = Vec::with_capacity(self.pieces.len());
        for piece in &self.pieces {
            lists.push(match &piece.kind {
                PieceKind::Csv { path } => {
                    let full = base_dir.join(path);
                    Some(crate::csv::read_spheres(&full)?)
                }
                _ => None,
            });
        }
        let mut total: u128 = 0;
        for (i, piece) in self.pieces.iter().enumerate() {
            total += validate_piece(piece, lists[i].as_deref(), i)?;
            if total > MAX_SPHERES as u128 {
                let field = match &piece.kind {
                    PieceKind::HexLayer { .. } => {
                        format!("pieces[{i}].kind.HexLayer (nx × ny × layers)")
                    }
                    PieceKind::Spheres { .. } => format!("pieces[{i}].kind.Spheres.spheres"),
                    PieceKind::Csv { path } => format!("pieces[{i}].kind.Csv ({path})"),
                };
                return Err(BedError::TooMany {
                    field,
                    what: if i == 0 {
                        "spheres"
                    } else {
                        "spheres (with the pieces before it)"
                    },
                    count: total,
                    max: MAX_SPHERES as u128,
                });
            }
        }
        let mut materials: Vec<String> = Vec::new();
        let mut intern = |name: &str| -> Result<u16> {
            if let Some(i) = materials.iter().position(|m| m == name) {
                return Ok(i as u16);
            }
            if materials.len() > u16::MAX as usize {
                return Err(BedError::TooMany {
                    field: format!("material {name:?}"),
                    what: "materials",
                    count: materials.len() as u128 + 1,
                    max: u16::MAX as u128 + 1,
                });
            }
            materials.push(name.to_owned());
            Ok((materials.len() - 1) as u16)
        };
        for (i, piece) in self.pieces.iter().enumerate() {
            material_name(|| format!("pieces[{i}].material"), &piece.material)?;
        }
        let (mut n_fixed, mut n_mobile) = (0usize, 0usize);
        for (i, piece) in self.pieces.iter().enumerate() {
            let n = count(piece, lists[i].as_deref()) as usize;
            if piece.mobile {
                n_mobile += n;
            } else {
                n_fixed += n;
            }
        }
        let mut fixed = Spheres::try_with_capacity(n_fixed)?;
        let mut mobile = Spheres::try_with_capacity(n_mobile)?;
        let mut pieces = Vec::with_capacity(self.pieces.len());
        for (i, piece) in self.pieces.iter().enumerate() {
            let material = intern(&piece.material)?;
            let out = if piece.mobile {
                &mut mobile
            } else {
                &mut fixed
            };
            let start = out.len();
            let frame_deg = generate(piece, lists[i].as_deref(), i, material, out)?;
            pieces.push(PieceSpan {
                mobile: piece.mobile,
                start,
                end: out.len(),
                material,
                frame_deg,
            });
        }
        fixed.shrink_to_fit();
        mobile.shrink_to_fit();
        let mut walls = Vec::with_capacity(self.walls.len());
        for (i, w) in self.walls.iter().enumerate() {
            walls.push(build_wall(w, i, &mut intern)?);
        }
        let mut bed = Bed {
            fixed,
            mobile,
            walls,
            materials,
            pieces,
            pockets: Vec::new(),
            placement: None,
        };
        check_overlaps(&bed)?;
        check_walls(&bed)?;
        if let Some(p) = &self.placement {
            let pockets = bed.pockets_for(p)?;
            let placement = bed.place_in(&pockets, p)?;
            bed.pockets = pockets;
            bed.placement = Some(placement);
        }
        Ok(bed)
    }
}

/// Checks a piece's fields and returns the number of spheres it generates before regions.
fn validate_piece(piece: &PieceSpec, list: Option<&[SphereSpec]>, i: usize) -> Result<u128> {
    let f = |name: &str| format!("pieces[{i}].{name}");
    let mut nominal: Vec<f64> = Vec::new();
    match &piece.kind {
        PieceKind::HexLayer {
            nx,
            ny,
            diameter,
            gap,
            origin,
            angle_deg,
            layers,
            stacking: _,
        } => {
            for (name, v) in [("nx", nx), ("ny", ny), ("layers", layers)] {
                if *v == 0 {
                    return Err(BedError::OutOfRange {
                        field: f(&format!("kind.HexLayer.{name}")),
                        value: 0.0,
                        valid: "an integer >= 1".into(),
                    });
                }
            }
            let d = error::positive(|| f("kind.HexLayer.diameter"), *diameter)?;
            let g = error::non_negative(|| f("kind.HexLayer.gap"), *gap)?;
            error::finite_vec(|| f("kind.HexLayer.origin"), *origin)?;
            error::finite(|| f("kind.HexLayer.angle_deg"), *angle_deg)?;
            let s = d + g;
            if *layers > 1 && 3.0 * d * d - s * s <= 0.0 {
                return Err(BedError::OutOfRange {
                    field: f("kind.HexLayer.gap"),
                    value: g,
                    valid: format!(
                        "< (√3 − 1) × diameter = {:e} m when layers > 1 (else a sphere of the next layer falls through)",
                        (3f64.sqrt() - 1.0) * d
                    ),
                });
            }
            nominal.push(d);
        }
        PieceKind::Spheres { .. } | PieceKind::Csv { .. } => {
            let spheres: &[SphereSpec] = match (&piece.kind, list) {
                (PieceKind::Spheres { spheres, .. }, _) => spheres,
                (_, Some(l)) => l,
                _ => &[],
            };
            let kind = match &piece.kind {
                PieceKind::Spheres { frame_deg, .. } => {
                    error::finite(|| f("kind.Spheres.frame_deg"), *frame_deg)?;
                    "kind.Spheres.spheres"
                }
                _ => "kind.Csv",
            };
            for (k, s) in spheres.iter().enumerate() {
                error::finite_vec(|| f(&format!("{kind}[{k}].centre")), s.centre)?;
                error::positive(|| f(&format!("{kind}[{k}].diameter")), s.diameter)?;
            }
            nominal.extend(spheres.iter().map(|s| s.diameter));
        }
    }
    if let Some(p) = &piece.perturb {
        validate_perturbation(p, &nominal, i)?;
    }
    if let Some(r) = &piece.keep {
        r.validate(&f("keep"))?;
    }
    if let Some(r) = &piece.cut {
        r.validate(&f("cut"))?;
    }
    Ok(count(piece, list))
}

fn validate_perturbation(p: &Perturbation, nominal: &[f64], i: usize) -> Result<()> {
    let f = |name: &str| format!("pieces[{i}].perturb.{name}");
    if let Some(dist) = &p.diameter {
        let (name, min, max, needs_nominal) = match dist {
            DiameterDistribution::Uniform { min, max } => ("Uniform", *min, *max, false),
            DiameterDistribution::Normal { std, min, max } => {
                error::non_negative(|| f("diameter.Normal.std"), *std)?;
                ("Normal", *min, *max, true)
            }
            DiameterDistribution::LogNormal { sigma, min, max } => {
                error::non_negative(|| f("diameter.LogNormal.sigma"), *sigma)?;
                ("LogNormal", *min, *max, true)
            }
        };
        error::positive(|| f(&format!("diameter.{name}.min")), min)?;
        if !(max.is_finite() && max >= min) {
            return Err(BedError::OutOfRange {
                field: f(&format!("diameter.{name}.max")),
                value: max,
                valid: format!("finite and >= min = {min:?}"),
            });
        }
        if needs_nominal {
            if let Some(d) = nominal.iter().find(|d| !(min..=max).contains(*d)) {
                return Err(BedError::Invalid {
                    field: f(&format!("diameter.{name}")),
                    message: format!(
                        "the nominal diameter {d:?} m (the {}) must lie in [min, max] = [{min:?}, {max:?}] m",
                        if name == "Normal" { "mean" } else { "median" }
                    ),
                });
            }
        }
    }
    for (name, j) in [("horizontal", &p.horizontal), ("vertical", &p.vertical)] {
        match j {
            Some(Jitter::Uniform { max }) => {
                error::non_negative(|| f(&format!("{name}.Uniform.max")), *max)?;
            }
            Some(Jitter::Normal { std, max }) => {
                error::non_negative(|| f(&format!("{name}.Normal.std")), *std)?;
                error::non_negative(|| f(&format!("{name}.Normal.max")), *max)?;
            }
            None => {}
        }
    }
    Ok(())
}

/// Spheres a piece generates before regions.
fn count(piece: &PieceSpec, list: Option<&[SphereSpec]>) -> u128 {
    match &piece.kind {
        PieceKind::HexLayer { nx, ny, layers, .. } => {
            u128::from(*nx) * u128::from(*ny) * u128::from(*layers)
        }
        PieceKind::Spheres { spheres, .. } => spheres.len() as u128,
        PieceKind::Csv { .. } => list.map_or(0, |l| l.len() as u128),
    }
}

/// The perturbation of one piece, with its generator.
struct Perturber<'a> {
    spec: &'a Perturbation,
    rng: Rng,
    piece: usize,
}

impl Perturber<'_> {
    /// Perturbs one sphere (nominal centre and diameter); draws diameter, then horizontal, then
    /// vertical displacement, so the stream is fixed by the seed and the sphere order.
    fn apply(&mut self, mut c: DVec3, d: f64) -> Result<(DVec3, f64)> {
        let fail = |what: &str| BedError::Invalid {
            field: format!("pieces[{}].perturb.{what}", self.piece),
            message: "truncated distribution: no sample inside the bounds in 10,000 draws".into(),
        };
        let mut dn = d;
        if let Some(dist) = &self.spec.diameter {
            dn = match *dist {
                DiameterDistribution::Uniform { min, max } => {
                    min + (max - min) * self.rng.uniform()
                }
                DiameterDistribution::Normal { std, min, max } => self
                    .rng
                    .truncated_normal(d, std, min, max)
                    .ok_or_else(|| fail("diameter"))?,
                DiameterDistribution::LogNormal { sigma, min, max } => self
                    .rng
                    .truncated_normal(d.ln(), sigma, min.ln(), max.ln())
                    .ok_or_else(|| fail("diameter"))?
                    .exp()
                    .clamp(min, max),
            };
            if self.spec.anchor == Anchor::Bottom {
                c.z += 0.5 * (dn - d);
            }
        }
        match self.spec.horizontal {
            Some(Jitter::Uniform { max }) => {
                let (dx, dy) = self.rng.in_disc(max);
                c.x += dx;
                c.y += dy;
            }
            Some(Jitter::Normal { std, max }) => {
                let (dx, dy) = self
                    .rng
                    .normal_in_disc(std, max)
                    .ok_or_else(|| fail("horizontal"))?;
                c.x += dx;
                c.y += dy;
            }
            None => {}
        }
        match self.spec.vertical {
            Some(Jitter::Uniform { max }) => c.z += max * (2.0 * self.rng.uniform() - 1.0),
            Some(Jitter::Normal { std, max }) => {
                c.z += self
                    .rng
                    .truncated_normal(0.0, std, -max, max)
                    .ok_or_else(|| fail("vertical"))?;
            }
            None => {}
        }
        Ok((c, dn))
    }
}

/// Generates a piece's spheres into `out`; returns the piece's frame angle (degrees).
fn generate(
    piece: &PieceSpec,
    list: Option<&[SphereSpec]>,
    i: usize,
    material: u16,
    out: &mut Spheres,
) -> Result<f64> {
    let mut perturber = piece.perturb.as_ref().map(|spec| Perturber {
        spec,
        rng: Rng::new(spec.seed),
        piece: i,
    });
    let keep = piece.keep.as_ref();
    let cut = piece.cut.as_ref();
    let filtered = keep.is_some() || cut.is_some();
    let mut k = 0usize;
    let mut emit = |c: DVec3, d: f64| -> Result<()> {
        let (c, d) = match perturber.as_mut() {
            Some(p) => p.apply(c, d)?,
            None => (c, d),
        };
        // Finite inputs can still overflow: a layer's spacing times its index, a jitter added
        // to a huge coordinate. Refuse them here, before any geometry sees an infinity.
        let sphere = || format!("pieces[{i}].sphere[{k}]");
        error::finite_vec(
            || format!("{} (after layout and perturbation).centre", sphere()),
            c,
        )?;
        error::positive(
            || format!("{} (after layout and perturbation).diameter", sphere()),
            d,
        )?;
        k += 1;
        if filtered && (keep.is_some_and(|r| !r.contains(c)) || cut.is_some_and(|r| r.contains(c)))
        {
            return Ok(());
        }
        out.push(c, 0.5 * d, material);
        Ok(())
    };
    match &piece.kind {
        PieceKind::HexLayer {
            nx,
            ny,
            diameter,
            gap,
            origin,
            angle_deg,
            layers,
            stacking,
        } => {
            let d = *diameter;
            let s = d + gap;
            let h = s * 3f64.sqrt() / 2.0;
            // Layer spacing of touching close-packed layers: a sphere over a triangular hole is
            // at horizontal distance s/√3 from the three below it.
            let dz = if *layers > 1 {
                (d * d - s * s / 3.0).sqrt()
            } else {
                0.0
            };
            let angle = angle_deg.to_radians();
            let (sin, cos) = angle.sin_cos();
            for k in 0..*layers {
                // Offsets of the B and C sites: centroids of the up and down triangles.
                let site = match stacking {
                    Stacking::Hcp => k % 2,
                    Stacking::Fcc => k % 3,
                };
                let (ox, oy) = match site {
                    0 => (0.0, 0.0),
                    1 => (0.5 * s, h / 3.0),
                    _ => (0.0, 2.0 * h / 3.0),
                };
                let z = origin.z + f64::from(k) * dz;
                for j in 0..*ny {
                    let y = f64::from(j) * h + oy;
                    let x0 = if j % 2 == 1 { 0.5 * s } else { 0.0 } + ox;
                    for col in 0..*nx {
                        let x = x0 + f64::from(col) * s;
                        let c = DVec3::new(
                            origin.x + cos * x - sin * y,
                            origin.y + sin * x + cos * y,
                            z,
                        );
                        emit(c, d)?;
                    }
                }
            }
            Ok(*angle_deg)
        }
        PieceKind::Spheres { spheres, frame_deg } => {
            for s in spheres {
                emit(s.centre, s.diameter)?;
            }
            Ok(*frame_deg)
        }
        PieceKind::Csv { .. } => {
            for s in list.unwrap_or(&[]) {
                emit(s.centre, s.diameter)?;
            }
            Ok(0.0)
        }
    }
}

fn build_wall(
    w: &WallSpec,
    i: usize,
    intern: &mut impl FnMut(&str) -> Result<u16>,
) -> Result<Wall> {
    let f = |name: &str| format!("walls[{i}].{name}");
    let (shape, pose, material) = match w {
        WallSpec::HalfSpace {
            point,
            normal,
            material,
        } => {
            let p = error::finite_vec(|| f("HalfSpace.point"), *point)?;
            let n = error::direction(|| f("HalfSpace.normal"), *normal)?;
            (
                WallShape::HalfSpace(HalfSpace::new(n)),
                Pose::from_translation(p),
                material,
            )
        }
        WallSpec::Cuboid {
            centre,
            half_extents,
            axis,
            angle_deg,
            material,
        } => {
            let c = error::finite_vec(|| f("Cuboid.centre"), *centre)?;
            let he = error::finite_vec(|| f("Cuboid.half_extents"), *half_extents)?;
            if !he.cmpgt(DVec3::ZERO).all() {
                return Err(BedError::BadVector {
                    field: f("Cuboid.half_extents"),
                    value: he.to_array(),
                    valid: "> 0 in every component",
                });
            }
            let a = error::direction(|| f("Cuboid.axis"), *axis)?;
            let angle = error::finite(|| f("Cuboid.angle_deg"), *angle_deg)?.to_radians();
            (
                WallShape::Cuboid(Cuboid::new(he)),
                Pose::from_parts(c, DQuat::from_axis_angle(a, angle)),
                material,
            )
        }
        WallSpec::TriMesh {
            vertices,
            triangles,
            material,
        } => {
            for (k, v) in vertices.iter().enumerate() {
                error::finite_vec(|| f(&format!("TriMesh.vertices[{k}]")), *v)?;
            }
            if triangles.is_empty() {
                return Err(BedError::Invalid {
                    field: f("TriMesh.triangles"),
                    message: "needs at least one triangle".into(),
                });
            }
            for (k, t) in triangles.iter().enumerate() {
                if let Some(bad) = t.iter().find(|&&v| v as usize >= vertices.len()) {
                    return Err(BedError::Invalid {
                        field: f(&format!("TriMesh.triangles[{k}]")),
                        message: format!(
                            "vertex index {bad} out of range: there are {} vertices",
                            vertices.len()
                        ),
                    });
                }
                let [a, b, c] = t.map(|v| vertices[v as usize]);
                if (b - a).cross(c - a).length_squared() == 0.0 {
                    return Err(BedError::Invalid {
                        field: f(&format!("TriMesh.triangles[{k}]")),
                        message: "degenerate triangle (zero area)".into(),
                    });
                }
            }
            let mesh = TriMesh::new(vertices.clone(), triangles.clone()).map_err(|e| {
                BedError::Invalid {
                    field: f("TriMesh"),
                    message: format!("{e:?}"),
                }
            })?;
            (WallShape::TriMesh(Box::new(mesh)), Pose::IDENTITY, material)
        }
    };
    let kind = match w {
        WallSpec::HalfSpace { .. } => "HalfSpace",
        WallSpec::Cuboid { .. } => "Cuboid",
        WallSpec::TriMesh { .. } => "TriMesh",
    };
    material_name(|| f(&format!("{kind}.material")), material)?;
    Ok(Wall {
        shape,
        pose,
        material: intern(material)?,
        spec: w.clone(),
    })
}

/// A material name must be non-empty and hold no comma, quote or line break, so that it is one
/// field of the CSV export (`Bed::write_csv`) as written, unquoted.
fn material_name(field: impl FnOnce() -> String, name: &str) -> Result<()> {
    if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
        return Err(BedError::Invalid {
            field: field(),
            message: format!(
                "material name {name:?}: must be non-empty, without comma, double quote or line break"
            ),
        });
    }
    Ok(())
}

impl PlacementSpec {
    /// Checks the grain diameter and flow angles.
    pub fn validate(&self) -> Result<()> {
        error::positive(|| "placement.grain_diameter".into(), self.grain_diameter)?;
        match self.flow {
            crate::spec::Flow::Angle { deg } => {
                error::finite(|| "placement.flow.Angle.deg".into(), deg)?;
            }
            crate::spec::Flow::PerpendicularToEdge { near_deg } => {
                error::finite(
                    || "placement.flow.PerpendicularToEdge.near_deg".into(),
                    near_deg,
                )?;
            }
            crate::spec::Flow::TowardsVertex { near_deg } => {
                error::finite(|| "placement.flow.TowardsVertex.near_deg".into(), near_deg)?;
            }
        }
        if let crate::spec::PocketChoice::Nearest(p) = self.pocket {
            error::finite_vec(|| "placement.pocket.Nearest".into(), p)?;
        }
        Ok(())
    }
}
