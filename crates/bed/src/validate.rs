//! Checks of a specification's fields before anything is built, and the sphere count of a
//! piece they allow.

use crate::error::{self, BedError, Result};
use crate::limits;
use crate::spec::{
    DiameterDistribution, Flow, Jitter, Perturbation, PieceKind, PieceSpec, PlacementSpec,
    PocketChoice, SphereSpec,
};

/// Checks a piece's fields and returns the number of spheres it generates before regions.
pub(crate) fn validate_piece(
    piece: &PieceSpec,
    list: Option<&[SphereSpec]>,
    i: usize,
) -> Result<u128> {
    let f = |name: &str| format!("pieces[{i}].{name}");
    let nominal = match &piece.kind {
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
            let d = limits::length(|| f("kind.HexLayer.diameter"), *diameter)?;
            let g = limits::length_or_zero(|| f("kind.HexLayer.gap"), *gap)?;
            limits::coordinate(|| f("kind.HexLayer.origin"), *origin)?;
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
            Nominal::One(d)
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
                limits::coordinate(|| f(&format!("{kind}[{k}].centre")), s.centre)?;
                limits::length(|| f(&format!("{kind}[{k}].diameter")), s.diameter)?;
            }
            Nominal::List(spheres)
        }
        PieceKind::Poured { .. } => {
            if let Some(spec) = piece.kind.pour() {
                spec.validate(&f("kind.Poured"))?;
            }
            if piece.perturb.is_some() {
                return Err(BedError::Invalid {
                    field: f("perturb"),
                    message: "does not apply to a Poured piece: its sizes are its `diameter` and its randomness its `seed`".into(),
                });
            }
            return Err(BedError::Invalid {
                field: f("kind.Poured"),
                message: "a Poured piece is made by the DEM before the bed is built: resolve it with `entrain_dem::pour::resolve` (the `entrain` runner does this), which replaces it by the settled grains".into(),
            });
        }
    };
    if let Some(p) = &piece.perturb {
        validate_perturbation(p, nominal, i)?;
    }
    if let Some(r) = &piece.keep {
        r.validate(&f("keep"))?;
    }
    if let Some(r) = &piece.cut {
        r.validate(&f("cut"))?;
    }
    Ok(count(piece, list))
}

/// The nominal diameters of a piece, read where they are written (a list is not copied: it may
/// hold millions of spheres).
#[derive(Clone, Copy)]
enum Nominal<'a> {
    /// One diameter for every sphere (a hexagonal layer).
    One(f64),
    /// A list of spheres.
    List(&'a [SphereSpec]),
}

impl Nominal<'_> {
    /// The first nominal diameter outside `[min, max]`, in sphere order.
    fn outside(self, min: f64, max: f64) -> Option<f64> {
        let out = |d: &f64| !(min..=max).contains(d);
        match self {
            Nominal::One(d) => Some(d).filter(out),
            Nominal::List(l) => l.iter().map(|s| s.diameter).find(out),
        }
    }
}

fn validate_perturbation(p: &Perturbation, nominal: Nominal<'_>, i: usize) -> Result<()> {
    let f = |name: &str| format!("pieces[{i}].perturb.{name}");
    if let Some(dist) = &p.diameter {
        let (name, min, max, needs_nominal) = match dist {
            DiameterDistribution::Uniform { min, max } => ("Uniform", *min, *max, false),
            DiameterDistribution::Normal { std, min, max } => {
                limits::length_or_zero(|| f("diameter.Normal.std"), *std)?;
                ("Normal", *min, *max, true)
            }
            DiameterDistribution::LogNormal { sigma, min, max } => {
                error::non_negative(|| f("diameter.LogNormal.sigma"), *sigma)?;
                ("LogNormal", *min, *max, true)
            }
        };
        limits::length(|| f(&format!("diameter.{name}.min")), min)?;
        if !(max.is_finite() && max >= min && max <= limits::MAX_COORDINATE) {
            return Err(BedError::OutOfRange {
                field: f(&format!("diameter.{name}.max")),
                value: max,
                valid: format!("finite, >= min = {min:?} and <= 1e6 m (MAX_COORDINATE)"),
            });
        }
        if needs_nominal {
            if let Some(d) = nominal.outside(min, max) {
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
                limits::length_or_zero(|| f(&format!("{name}.Uniform.max")), *max)?;
            }
            Some(Jitter::Normal { std, max }) => {
                limits::length_or_zero(|| f(&format!("{name}.Normal.std")), *std)?;
                limits::length_or_zero(|| f(&format!("{name}.Normal.max")), *max)?;
            }
            None => {}
        }
    }
    Ok(())
}

/// The smallest and largest diameters a piece can generate (nominal, or the range of its
/// diameter perturbation), each with the field that sets it; `None` for an empty list. Called
/// after [`validate_piece`], so every number is valid.
pub(crate) fn diameter_range(
    piece: &PieceSpec,
    list: Option<&[SphereSpec]>,
    i: usize,
) -> Option<[(f64, String); 2]> {
    if let Some(dist) = piece.perturb.as_ref().and_then(|p| p.diameter.as_ref()) {
        let (name, min, max) = match *dist {
            DiameterDistribution::Uniform { min, max } => ("Uniform", min, max),
            DiameterDistribution::Normal { min, max, .. } => ("Normal", min, max),
            DiameterDistribution::LogNormal { min, max, .. } => ("LogNormal", min, max),
        };
        let f = |end: &str| format!("pieces[{i}].perturb.diameter.{name}.{end}");
        return Some([(min, f("min")), (max, f("max"))]);
    }
    let (spheres, kind): (&[SphereSpec], &str) = match (&piece.kind, list) {
        (PieceKind::HexLayer { diameter, .. }, _) => {
            let f = format!("pieces[{i}].kind.HexLayer.diameter");
            return Some([(*diameter, f.clone()), (*diameter, f)]);
        }
        (PieceKind::Spheres { spheres, .. }, _) => (spheres, "Spheres.spheres"),
        (PieceKind::Csv { .. }, Some(l)) => (l, "Csv"),
        (PieceKind::Csv { .. }, None) => (&[], "Csv"),
        (PieceKind::Poured { diameter, .. }, _) => {
            let (lo, hi) = diameter.range();
            let f = format!("pieces[{i}].kind.Poured.diameter");
            return Some([(lo, f.clone()), (hi, f)]);
        }
    };
    let by =
        |a: &(usize, &SphereSpec), b: &(usize, &SphereSpec)| a.1.diameter.total_cmp(&b.1.diameter);
    let lo = spheres.iter().enumerate().min_by(by)?;
    let hi = spheres.iter().enumerate().max_by(by)?;
    let f = |k: usize| match &piece.kind {
        PieceKind::Csv { path } => format!("pieces[{i}].kind.Csv.path ({path}, sphere {k})"),
        _ => format!("pieces[{i}].kind.{kind}[{k}].diameter"),
    };
    Some([(lo.1.diameter, f(lo.0)), (hi.1.diameter, f(hi.0))])
}

/// Spheres a piece generates before regions.
pub(crate) fn count(piece: &PieceSpec, list: Option<&[SphereSpec]>) -> u128 {
    match &piece.kind {
        PieceKind::HexLayer { nx, ny, layers, .. } => {
            u128::from(*nx) * u128::from(*ny) * u128::from(*layers)
        }
        PieceKind::Spheres { spheres, .. } => spheres.len() as u128,
        PieceKind::Csv { .. } => list.map_or(0, |l| l.len() as u128),
        PieceKind::Poured { grains, .. } => u128::from(*grains),
    }
}

/// A material name must be non-empty and hold no comma, quote or line break, so that it is one
/// field of the CSV export (`Bed::write_csv`) as written, unquoted.
pub(crate) fn material_name(field: impl FnOnce() -> String, name: &str) -> Result<()> {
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
        // The ratio to the bed's spheres is checked when the bed is known (`Bed::pockets`).
        limits::length(|| "placement.grain_diameter".into(), self.grain_diameter)?;
        match self.flow {
            Flow::Angle { deg } => {
                error::finite(|| "placement.flow.Angle.deg".into(), deg)?;
            }
            Flow::PerpendicularToEdge { near_deg } => {
                error::finite(
                    || "placement.flow.PerpendicularToEdge.near_deg".into(),
                    near_deg,
                )?;
            }
            Flow::TowardsVertex { near_deg } => {
                error::finite(|| "placement.flow.TowardsVertex.near_deg".into(), near_deg)?;
            }
        }
        if let PocketChoice::Nearest(p) = self.pocket {
            limits::coordinate(|| "placement.pocket.Nearest".into(), p)?;
        }
        Ok(())
    }
}
