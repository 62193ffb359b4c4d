//! Laying out a piece's spheres: hexagonal layers or listed spheres, each perturbed, checked
//! and kept or cut by the piece's regions, in a fixed order so that a seed gives one bed.

use glam::DVec3;

use crate::bed::Spheres;
use crate::error::{self, BedError, Result};
use crate::limits;
use crate::rng::Rng;
use crate::spec::{
    Anchor, DiameterDistribution, Jitter, Perturbation, PieceKind, PieceSpec, Region, SphereSpec,
    Stacking,
};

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

/// Takes a piece's nominal spheres one by one: perturbs, checks, filters by the regions and
/// appends them to the output.
struct Emitter<'a> {
    perturber: Option<Perturber<'a>>,
    keep: Option<&'a Region>,
    cut: Option<&'a Region>,
    piece: usize,
    /// Spheres emitted so far, kept or not: the index in messages.
    emitted: usize,
    material: u16,
    out: &'a mut Spheres,
}

impl Emitter<'_> {
    fn emit(&mut self, c: DVec3, d: f64) -> Result<()> {
        let (c, d) = match self.perturber.as_mut() {
            Some(p) => p.apply(c, d)?,
            None => (c, d),
        };
        // Inputs inside the box can still lay out beyond it: a layer's spacing times its
        // index, a jitter added to a coordinate near the edge. Refuse them here, before any
        // geometry or grid sees them.
        let (i, k) = (self.piece, self.emitted);
        let sphere = || format!("pieces[{i}].sphere[{k}]");
        limits::coordinate(
            || format!("{} (after layout and perturbation).centre", sphere()),
            c,
        )?;
        error::positive(
            || format!("{} (after layout and perturbation).diameter", sphere()),
            d,
        )?;
        self.emitted += 1;
        if self.keep.is_some_and(|r| !r.contains(c)) || self.cut.is_some_and(|r| r.contains(c)) {
            return Ok(());
        }
        self.out.push(c, 0.5 * d, self.material);
        Ok(())
    }
}

/// Generates a piece's spheres into `out`; returns the piece's frame angle (degrees).
pub(crate) fn generate(
    piece: &PieceSpec,
    list: Option<&[SphereSpec]>,
    i: usize,
    material: u16,
    out: &mut Spheres,
) -> Result<f64> {
    let mut emitter = Emitter {
        perturber: piece.perturb.as_ref().map(|spec| Perturber {
            spec,
            rng: Rng::new(spec.seed),
            piece: i,
        }),
        keep: piece.keep.as_ref(),
        cut: piece.cut.as_ref(),
        piece: i,
        emitted: 0,
        material,
        out,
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
                        emitter.emit(c, d)?;
                    }
                }
            }
            Ok(*angle_deg)
        }
        PieceKind::Spheres { spheres, frame_deg } => {
            for s in spheres {
                emitter.emit(s.centre, s.diameter)?;
            }
            Ok(*frame_deg)
        }
        PieceKind::Csv { .. } => {
            for s in list.unwrap_or(&[]) {
                emitter.emit(s.centre, s.diameter)?;
            }
            Ok(0.0)
        }
        // Refused by validation: a poured piece is resolved into spheres by the DEM first.
        PieceKind::Poured { .. } => Err(BedError::Invalid {
            field: format!("pieces[{i}].kind.Poured"),
            message: "a Poured piece must be resolved by the DEM before the bed is built".into(),
        }),
    }
}
