//! From a specification to a bed: pieces, perturbation, regions, walls, validation, placement.
//!
//! Each step has a module of its own, and they run in this order: `validate` checks the fields,
//! `generate` lays out the spheres, `walls` builds the walls, `overlap` checks the result, and
//! `place` puts the grain in its pocket. This module only sequences them.

use std::path::Path;

use crate::bed::{Bed, PieceSpan, Spheres};
use crate::error::{BedError, Result};
use crate::generate::generate;
use crate::limits::{MAX_DIAMETER_RATIO, unit_hint};
use crate::overlap::{check_overlaps, check_walls};
use crate::spec::{BedSpec, PieceKind, SphereSpec};
use crate::validate::{count, diameter_range, material_name, validate_piece};
use crate::walls::build_wall;

/// Largest number of spheres in a bed (fixed and mobile together), checked before anything is
/// allocated: 2 × 10⁸ spheres hold 6.8 GB (34 bytes a sphere) plus 3.2 GB of neighbour grid
/// while checking overlaps — beyond any DEM run this crate feeds, so a larger count is taken for
/// a typo (`nx: 60000, ny: 60000`) rather than an attempt to allocate ~120 GB. It also keeps
/// every index of the neighbour grids (≤ 2n + 64 cells, stored as `u32`) far inside `u32`.
pub const MAX_SPHERES: usize = 200_000_000;

/// Largest number of spheres in a bed whose specification places a grain (fixed and mobile
/// together). Listing the pockets costs far more than the spheres: measured on a hexagonal layer,
/// the build with a placement peaks at ~400 bytes a sphere (two 152-byte pockets a sphere, the
/// neighbour lists and grids) and takes ~3.3 s a million spheres on the project's machine, so
/// [`MAX_SPHERES`] would need ~80 GB and a quarter of an hour. 10⁷ spheres peak at ~4 GB and
/// take ~40 s: a bed that large is refused by counting, before anything is allocated.
pub const MAX_PLACED_SPHERES: usize = 10_000_000;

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
        let lists = self.read_csv_pieces(base_dir)?;
        self.validate_pieces(&lists)?;
        let mut materials = Materials::default();
        let (fixed, mobile, pieces) = self.generate_pieces(&lists, &mut materials)?;
        let mut walls = Vec::with_capacity(self.walls.len());
        for (i, w) in self.walls.iter().enumerate() {
            walls.push(build_wall(w, i, &mut |name: &str, field: &str| {
                materials.intern(name, field)
            })?);
        }
        let mut bed = Bed {
            fixed,
            mobile,
            walls,
            materials: materials.names,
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

    /// The spheres of each CSV piece, read from `base_dir`; `None` for the other pieces.
    fn read_csv_pieces(&self, base_dir: &Path) -> Result<Vec<Option<Vec<SphereSpec>>>> {
        let mut lists: Vec<Option<Vec<SphereSpec>>> = Vec::with_capacity(self.pieces.len());
        for (i, piece) in self.pieces.iter().enumerate() {
            lists.push(match &piece.kind {
                PieceKind::Csv { path } => {
                    let full = base_dir.join(path);
                    // Out of memory and a file that cannot be read are named by the piece's
                    // `path`, so they point into the RON; a bad line points into the CSV.
                    Some(crate::csv::read_spheres(&full).map_err(|e| match e {
                        BedError::OutOfMemory { field, what, bytes } => BedError::OutOfMemory {
                            field: format!("pieces[{i}].kind.Csv.path ({field})"),
                            what,
                            bytes,
                        },
                        e @ BedError::Io { .. } => BedError::Field {
                            field: format!("pieces[{i}].kind.Csv.path"),
                            source: Box::new(e),
                        },
                        other => other,
                    })?)
                }
                _ => None,
            });
        }
        Ok(lists)
    }

    /// Checks every piece, the total number of spheres against [`MAX_SPHERES`] (or
    /// [`MAX_PLACED_SPHERES`] with a placement; before anything is allocated) and every piece's
    /// material name.
    fn validate_pieces(&self, lists: &[Option<Vec<SphereSpec>>]) -> Result<()> {
        let placed = self.placement.is_some();
        let max = if placed {
            MAX_PLACED_SPHERES
        } else {
            MAX_SPHERES
        };
        let mut total: u128 = 0;
        for (i, piece) in self.pieces.iter().enumerate() {
            total += validate_piece(piece, lists[i].as_deref(), i)?;
            if total > max as u128 {
                let field = match &piece.kind {
                    PieceKind::HexLayer { .. } => {
                        format!("pieces[{i}].kind.HexLayer (nx × ny × layers)")
                    }
                    PieceKind::Spheres { .. } => format!("pieces[{i}].kind.Spheres.spheres"),
                    PieceKind::Csv { path } => format!("pieces[{i}].kind.Csv ({path})"),
                    PieceKind::Poured { .. } => format!("pieces[{i}].kind.Poured.grains"),
                };
                return Err(BedError::TooMany {
                    field,
                    what: match (i, placed) {
                        (0, false) => "spheres",
                        (_, false) => "spheres (with the pieces before it)",
                        (0, true) => {
                            "spheres in a bed with a placement (the pocket search needs ~400 bytes a sphere)"
                        }
                        (_, true) => {
                            "spheres with the pieces before it, in a bed with a placement (the pocket search needs ~400 bytes a sphere)"
                        }
                    },
                    count: total,
                    max: max as u128,
                });
            }
        }
        for (i, piece) in self.pieces.iter().enumerate() {
            material_name(|| format!("pieces[{i}].material"), &piece.material)?;
        }
        self.check_diameter_ratio(lists)
    }

    /// The largest diameter any piece can generate must be at most [`MAX_DIAMETER_RATIO`] × the
    /// smallest: the overlap check's and pocket search's grids are sized for the largest sphere,
    /// so far smaller spheres crowd their cells (`limits.rs` has the measured cost).
    fn check_diameter_ratio(&self, lists: &[Option<Vec<SphereSpec>>]) -> Result<()> {
        let mut smallest: Option<(f64, String)> = None;
        let mut largest: Option<(f64, String)> = None;
        for (i, piece) in self.pieces.iter().enumerate() {
            if let Some([lo, hi]) = diameter_range(piece, lists[i].as_deref(), i) {
                if smallest.as_ref().is_none_or(|s| lo.0 < s.0) {
                    smallest = Some(lo);
                }
                if largest.as_ref().is_none_or(|l| hi.0 > l.0) {
                    largest = Some(hi);
                }
            }
        }
        let (Some((min, min_field)), Some((max, field))) = (smallest, largest) else {
            return Ok(());
        };
        let bound = MAX_DIAMETER_RATIO * min;
        if max <= bound {
            return Ok(());
        }
        Err(BedError::OutOfRange {
            field,
            value: max,
            valid: format!(
                "<= {MAX_DIAMETER_RATIO} × the smallest sphere diameter of the bed ({min:?} m at {min_field}) = {bound:?} m (MAX_DIAMETER_RATIO: the neighbour grids are sized for the largest sphere, so far smaller ones crowd their cells){}",
                unit_hint(max, (min, bound))
            ),
        })
    }

    /// Lays out every piece into the fixed or the mobile spheres, interning materials in piece
    /// order; returns the fixed and mobile spheres and where each piece went.
    fn generate_pieces(
        &self,
        lists: &[Option<Vec<SphereSpec>>],
        materials: &mut Materials,
    ) -> Result<(Spheres, Spheres, Vec<PieceSpan>)> {
        let (mut n_fixed, mut n_mobile) = (0usize, 0usize);
        for (i, piece) in self.pieces.iter().enumerate() {
            let n = count(piece, lists[i].as_deref()) as usize;
            if piece.mobile {
                n_mobile += n;
            } else {
                n_fixed += n;
            }
        }
        let mut fixed =
            Spheres::try_with_capacity(n_fixed, "pieces", "the fixed spheres (34 bytes each)")?;
        let mut mobile =
            Spheres::try_with_capacity(n_mobile, "pieces", "the mobile spheres (34 bytes each)")?;
        let mut pieces = Vec::with_capacity(self.pieces.len());
        for (i, piece) in self.pieces.iter().enumerate() {
            let material = materials.intern(&piece.material, &format!("pieces[{i}].material"))?;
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
        Ok((fixed, mobile, pieces))
    }
}

/// Material names in order of first use; a material index points into this list.
#[derive(Default)]
struct Materials {
    names: Vec<String>,
}

impl Materials {
    /// The index of `name`, added if new; an error past `u16::MAX + 1` names, naming `field`
    /// (where the name is written).
    fn intern(&mut self, name: &str, field: &str) -> Result<u16> {
        let materials = &mut self.names;
        if let Some(i) = materials.iter().position(|m| m == name) {
            return Ok(i as u16);
        }
        if materials.len() > u16::MAX as usize {
            return Err(BedError::TooMany {
                field: format!("{field} ({name:?})"),
                what: "materials",
                count: materials.len() as u128 + 1,
                max: u16::MAX as u128 + 1,
            });
        }
        materials.push(name.to_owned());
        Ok((materials.len() - 1) as u16)
    }
}
