//! Bed specifications as data: the RON language of beds, read with unknown fields refused.
//!
//! Every length is in metres, every angle in degrees (the field name says `_deg`), every position
//! in the bed frame (z up, gravity along −z). Defaults are stated on each field; a field left at
//! its default is not written back by [`BedSpec::to_ron`], so a round trip keeps files short.

use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::error::{BedError, Result};
use crate::poured::{GrainSizes, PourSpec};

/// A whole bed: pieces of spheres, walls, and optionally where the grain goes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedSpec {
    /// The pieces, built in order; fixed and mobile spheres are numbered in this order.
    pub pieces: Vec<PieceSpec>,
    /// Walls (parry3d shapes) for scenes that need a floor or side walls (default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<WallSpec>,
    /// The grain, its pocket and the flow (default: none; then the bed has no pockets listed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<PlacementSpec>,
}

/// One piece of a bed: a generator of spheres, with its material, mobility, random
/// perturbation and the regions that keep or cut its spheres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PieceSpec {
    /// What generates the spheres.
    pub kind: PieceKind,
    /// Material name (default `"bed"`); the runner maps names to contact parameters.
    #[serde(
        default = "default_material",
        skip_serializing_if = "is_default_material"
    )]
    pub material: String,
    /// Whether the spheres are mobile bodies rather than fixed bed (default false).
    #[serde(default, skip_serializing_if = "is_false")]
    pub mobile: bool,
    /// Random perturbation of diameters and positions (default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturb: Option<Perturbation>,
    /// Keep only spheres whose centre (after perturbation) is inside this region (default: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keep: Option<Region>,
    /// Remove spheres whose centre (after perturbation) is inside this region (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cut: Option<Region>,
}

/// What generates a piece's spheres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PieceKind {
    /// Hexagonal close-packed layers: rows along local x, odd rows shifted by half a spacing.
    HexLayer {
        /// Spheres per row, ≥ 1.
        nx: u32,
        /// Rows per layer, ≥ 1.
        ny: u32,
        /// Sphere diameter d (m), > 0.
        diameter: f64,
        /// Gap between neighbours (m), ≥ 0: the spacing is d + gap (default 0, touching).
        #[serde(default, skip_serializing_if = "is_zero")]
        gap: f64,
        /// Centre of the first sphere of the bottom layer (m) (default (0, 0, 0)).
        #[serde(default, skip_serializing_if = "is_zero_vec")]
        origin: DVec3,
        /// Rotation of the rows about +z through `origin` (degrees, default 0).
        #[serde(default, skip_serializing_if = "is_zero")]
        angle_deg: f64,
        /// Number of layers stacked upwards, ≥ 1 (default 1).
        #[serde(default = "one", skip_serializing_if = "is_one")]
        layers: u32,
        /// How layers are stacked (default `Hcp`).
        #[serde(default, skip_serializing_if = "is_default")]
        stacking: Stacking,
    },
    /// An explicit list of spheres.
    Spheres {
        /// The spheres, in order.
        #[serde(deserialize_with = "fallible_list")]
        spheres: Vec<SphereSpec>,
        /// Rotation about +z of the frame in which pocket orientations on these spheres are
        /// stated (degrees, default 0); [`crate::Bed::to_spec`] writes a layer's `angle_deg` here.
        #[serde(default, skip_serializing_if = "is_zero")]
        frame_deg: f64,
    },
    /// Spheres read from a CSV file of `x,y,z,diameter` in metres (a header line is allowed,
    /// `#` starts a comment, extra columns are ignored). A relative path is relative to the
    /// directory of the RON file (or the current directory for specs not read from a file).
    Csv {
        /// Path of the CSV file.
        path: String,
    },
    /// Grains rained onto what is below (the fixed spheres of the pieces before this one and
    /// the bed's walls) and settled by the DEM (`entrain_dem::pour`), then frozen: the fields
    /// of [`PourSpec`]. The DEM resolves the piece into a `Spheres` piece before the bed is
    /// built (`entrain_dem::pour::resolve`; the runner does it): building a bed that still has a
    /// `Poured` piece is an error.
    Poured {
        /// Seed of the sizes and the release (see [`PourSpec::seed`]).
        seed: u64,
        /// Grains poured, in [1, 20000].
        grains: u32,
        /// Their size distribution.
        diameter: GrainSizes,
        /// Side walls in x during the pour (m).
        x: (f64, f64),
        /// Side walls in y during the pour (m).
        y: (f64, f64),
        /// Friction μ of the pour's contacts, in [0, 10] (default 0.5).
        #[serde(
            default = "default_pour_friction",
            skip_serializing_if = "is_default_pour_friction"
        )]
        friction: f64,
        /// Rest level: mean kinetic energy per grain over m̄ g d̄, in [1e-12, 1e-2] (default 1e-7).
        #[serde(
            default = "default_rest_energy",
            skip_serializing_if = "is_default_rest_energy"
        )]
        rest_energy: f64,
        /// Longest pour (s), in (0, 100] (default 5).
        #[serde(
            default = "default_pour_time",
            skip_serializing_if = "is_default_pour_time"
        )]
        max_time_s: f64,
        /// A grain's overlap under its own weight over its diameter, in [1e-7, 1e-3] (default 1e-4).
        #[serde(
            default = "default_softness",
            skip_serializing_if = "is_default_softness"
        )]
        softness: f64,
    },
}

impl PieceKind {
    /// The pour of a `Poured` piece, as one value (`None` for the other kinds).
    pub fn pour(&self) -> Option<PourSpec> {
        match self {
            PieceKind::Poured {
                seed,
                grains,
                diameter,
                x,
                y,
                friction,
                rest_energy,
                max_time_s,
                softness,
            } => Some(PourSpec {
                seed: *seed,
                grains: *grains,
                diameter: diameter.clone(),
                x: *x,
                y: *y,
                friction: *friction,
                rest_energy: *rest_energy,
                max_time_s: *max_time_s,
                softness: *softness,
            }),
            _ => None,
        }
    }

    /// The `Poured` piece kind of a pour (the inverse of [`PieceKind::pour`]).
    pub fn poured(p: PourSpec) -> PieceKind {
        PieceKind::Poured {
            seed: p.seed,
            grains: p.grains,
            diameter: p.diameter,
            x: p.x,
            y: p.y,
            friction: p.friction,
            rest_energy: p.rest_energy,
            max_time_s: p.max_time_s,
            softness: p.softness,
        }
    }
}

fn default_pour_friction() -> f64 {
    crate::poured::DEFAULT_POUR_FRICTION
}
fn is_default_pour_friction(x: &f64) -> bool {
    *x == crate::poured::DEFAULT_POUR_FRICTION
}
fn default_rest_energy() -> f64 {
    crate::poured::DEFAULT_REST_ENERGY
}
fn is_default_rest_energy(x: &f64) -> bool {
    *x == crate::poured::DEFAULT_REST_ENERGY
}
fn default_pour_time() -> f64 {
    crate::poured::DEFAULT_POUR_TIME_S
}
fn is_default_pour_time(x: &f64) -> bool {
    *x == crate::poured::DEFAULT_POUR_TIME_S
}
fn default_softness() -> f64 {
    crate::poured::DEFAULT_SOFTNESS
}
fn is_default_softness(x: &f64) -> bool {
    *x == crate::poured::DEFAULT_SOFTNESS
}

/// Stacking of hexagonal layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Stacking {
    /// ABAB… (hexagonal close packing).
    #[default]
    Hcp,
    /// ABCABC… (face-centred cubic).
    Fcc,
}

/// One sphere of an explicit list.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Centre (m).
    pub centre: DVec3,
    /// Diameter (m), > 0.
    pub diameter: f64,
}

/// Random perturbation of a piece's spheres, drawn from a seeded generator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Seed of the generator. The stream depends on the seed alone (not on the piece): two
    /// pieces with the same seed draw the same numbers, so give pieces different seeds for
    /// independent perturbations.
    pub seed: u64,
    /// New diameters (default: keep the nominal ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<DiameterDistribution>,
    /// Horizontal displacement of the centres (default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizontal: Option<Jitter>,
    /// Vertical displacement of the centres (default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertical: Option<Jitter>,
    /// What stays put when a diameter changes (default `Bottom`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub anchor: Anchor,
}

/// Distribution of perturbed diameters, truncated to `[min, max]` (m). For `Normal` and
/// `LogNormal` the nominal diameter of the sphere is the mean (resp. median) and must lie in
/// `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DiameterDistribution {
    /// Uniform on `[min, max]`.
    Uniform {
        /// Smallest diameter (m), > 0.
        min: f64,
        /// Largest diameter (m), ≥ min.
        max: f64,
    },
    /// Normal with mean the nominal diameter and standard deviation `std` (m), truncated.
    Normal {
        /// Standard deviation (m), ≥ 0.
        std: f64,
        /// Smallest diameter (m), > 0.
        min: f64,
        /// Largest diameter (m), ≥ min.
        max: f64,
    },
    /// Log-normal with median the nominal diameter and `sigma` the standard deviation of ln d.
    LogNormal {
        /// Standard deviation of ln d (dimensionless), ≥ 0.
        sigma: f64,
        /// Smallest diameter (m), > 0.
        min: f64,
        /// Largest diameter (m), ≥ min.
        max: f64,
    },
}

/// A random displacement bounded by `max` (m): in a disc for horizontal, on [−max, max] for
/// vertical.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Jitter {
    /// Uniform over the disc (horizontal) or interval (vertical) of radius `max`.
    Uniform {
        /// Largest displacement (m), ≥ 0.
        max: f64,
    },
    /// Normal with `std` (m) per axis, truncated at `max`.
    Normal {
        /// Standard deviation per axis (m), ≥ 0.
        std: f64,
        /// Largest displacement (m), ≥ 0.
        max: f64,
    },
}

/// What stays put when a sphere's diameter is perturbed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Anchor {
    /// The lowest point: the sphere still stands on the plane it stood on.
    #[default]
    Bottom,
    /// The centre.
    Centre,
}

/// A region of space; a sphere is inside when its centre is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Region {
    /// Axis-aligned box, boundaries included.
    Box {
        /// Lower corner (m).
        min: DVec3,
        /// Upper corner (m), ≥ min in every component.
        max: DVec3,
    },
    /// Finite cylinder, boundaries included.
    Cylinder {
        /// Centre of one end face (m).
        base: DVec3,
        /// Direction of the axis, from `base` (non-zero; normalised here).
        axis: DVec3,
        /// Radius (m), > 0.
        radius: f64,
        /// Length along the axis (m), > 0.
        length: f64,
    },
    /// Inside any of the regions (non-empty list).
    Union(Vec<Region>),
    /// Inside all of the regions (non-empty list).
    Intersection(Vec<Region>),
    /// Inside the first and not inside the second.
    Difference(Box<Region>, Box<Region>),
}

/// A wall: a parry3d shape the spheres may touch but not penetrate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WallSpec {
    /// The solid half-space below a plane; `normal` points out of the solid, into the scene.
    HalfSpace {
        /// A point of the plane (m).
        point: DVec3,
        /// Outward normal (non-zero; normalised here).
        normal: DVec3,
        /// Material name (default `"wall"`).
        #[serde(
            default = "default_wall_material",
            skip_serializing_if = "is_default_wall"
        )]
        material: String,
    },
    /// A box, rotated by `angle_deg` about `axis` through its centre.
    Cuboid {
        /// Centre (m).
        centre: DVec3,
        /// Half extents along the box's own axes (m), each > 0.
        half_extents: DVec3,
        /// Rotation axis (default +z; non-zero).
        #[serde(default = "z_axis", skip_serializing_if = "is_z_axis")]
        axis: DVec3,
        /// Rotation angle (degrees, default 0).
        #[serde(default, skip_serializing_if = "is_zero")]
        angle_deg: f64,
        /// Material name (default `"wall"`).
        #[serde(
            default = "default_wall_material",
            skip_serializing_if = "is_default_wall"
        )]
        material: String,
    },
    /// A triangle mesh in the bed frame.
    TriMesh {
        /// Vertices (m).
        #[serde(deserialize_with = "fallible_list")]
        vertices: Vec<DVec3>,
        /// Triangles as vertex indices (non-empty; each index < number of vertices).
        #[serde(deserialize_with = "fallible_list")]
        triangles: Vec<[u32; 3]>,
        /// Material name (default `"wall"`).
        #[serde(
            default = "default_wall_material",
            skip_serializing_if = "is_default_wall"
        )]
        material: String,
    },
}

/// Where the grain goes: its diameter, which pocket, which way the flow pushes, and how many
/// pockets downstream the study needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementSpec {
    /// Grain diameter d1 (m), > 0.
    pub grain_diameter: f64,
    /// Which pocket (default `Central`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub pocket: PocketChoice,
    /// Only pockets of this orientation are candidates for `Central` and `Nearest` (default: any).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<Orientation>,
    /// Flow direction (default `PerpendicularToEdge(near_deg: 90.0)`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub flow: Flow,
    /// Pockets the chain downstream must have, ≥ 0 (default 0): a study of "displaced k
    /// pockets" asks for k, and a bed with a shorter chain is refused.
    #[serde(default, skip_serializing_if = "is_zero_usize")]
    pub pockets_downstream: usize,
}

/// Which way a pocket's triangle points, in the frame of the piece of its first support (a
/// hexagonal layer's rows run along that frame's x).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Orientation {
    /// One corner towards +y, the opposite edge towards −y.
    PlusY,
    /// One corner towards −y, the opposite edge towards +y.
    MinusY,
}

/// How the pocket is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum PocketChoice {
    /// The pocket whose resting point is nearest (horizontally) to the centre of the box around
    /// all resting points.
    #[default]
    Central,
    /// The pocket with this index in the bed's pocket list.
    Index(usize),
    /// The pocket whose resting point is nearest (horizontally) to this point (m).
    Nearest(DVec3),
    /// The pocket on these three fixed spheres (indices into `Bed::fixed`, any order).
    Supports([usize; 3]),
}

/// The flow direction: always horizontal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Flow {
    /// At this angle from +x, counter-clockwise seen from above (degrees).
    Angle {
        /// Angle (degrees).
        deg: f64,
    },
    /// Perpendicular to one edge of the pocket, out through it: the edge whose outward normal
    /// is nearest to the direction `near_deg` (degrees from +x).
    PerpendicularToEdge {
        /// Rough direction that picks the edge (degrees).
        near_deg: f64,
    },
    /// From the resting point towards one support: the one whose direction is nearest to
    /// `near_deg` (degrees from +x).
    TowardsVertex {
        /// Rough direction that picks the support (degrees).
        near_deg: f64,
    },
}

impl Default for Flow {
    fn default() -> Self {
        Flow::PerpendicularToEdge { near_deg: 90.0 }
    }
}

/// Reads a list that may be long (spheres, mesh vertices and triangles) growing it by
/// `try_reserve`, so that a file listing more than the machine can hold is a syntax error at
/// that element rather than an abort (serde's own `Vec` grows by `push`).
fn fallible_list<'de, D, T>(d: D) -> std::result::Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct List<T>(std::marker::PhantomData<T>);
    impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for List<T> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            // serde's wording for a `Vec`, so messages are as before.
            f.write_str("a sequence")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(
            self,
            mut seq: A,
        ) -> std::result::Result<Vec<T>, A::Error> {
            let mut v: Vec<T> = Vec::new();
            while let Some(x) = seq.next_element()? {
                if v.len() == v.capacity() && v.try_reserve(1).is_err() {
                    return Err(serde::de::Error::custom(format!(
                        "cannot reserve {} bytes for a list of more than {} elements: the machine does not have the memory",
                        (2 * v.capacity() as u128) * size_of::<T>() as u128,
                        v.len()
                    )));
                }
                v.push(x);
            }
            Ok(v)
        }
    }
    d.deserialize_seq(List(std::marker::PhantomData))
}

fn default_material() -> String {
    "bed".to_owned()
}
fn default_wall_material() -> String {
    "wall".to_owned()
}
fn is_default_material(s: &str) -> bool {
    s == "bed"
}
fn is_default_wall(s: &str) -> bool {
    s == "wall"
}
fn is_false(b: &bool) -> bool {
    !*b
}
fn one() -> u32 {
    1
}
fn is_one(n: &u32) -> bool {
    *n == 1
}
fn is_zero_usize(n: &usize) -> bool {
    *n == 0
}
// Bit comparisons: −0.0 is written out, so a round trip keeps the sign bit.
fn is_zero(x: &f64) -> bool {
    x.to_bits() == 0
}
fn is_zero_vec(v: &DVec3) -> bool {
    v.to_array().iter().all(|x| x.to_bits() == 0)
}
fn z_axis() -> DVec3 {
    DVec3::Z
}
fn is_z_axis(v: &DVec3) -> bool {
    v.to_array().map(f64::to_bits) == DVec3::Z.to_array().map(f64::to_bits)
}
fn is_default<T: Default + PartialEq>(t: &T) -> bool {
    *t == T::default()
}

impl BedSpec {
    /// Parses a bed specification from RON text; `file` names the source in messages.
    /// Syntax, unknown or missing fields and wrong types are reported with line and column.
    /// Geometry is checked by [`BedSpec::build`].
    pub fn from_ron(text: &str, file: &str) -> Result<BedSpec> {
        entrain_base::ron::parse(text).map_err(|e| BedError::Syntax {
            file: file.to_owned(),
            line: e.line,
            column: e.column,
            message: e.message,
        })
    }

    /// Reads a bed specification file (see [`BedSpec::from_ron`]).
    pub fn from_file(path: impl AsRef<Path>) -> Result<BedSpec> {
        let (text, file) = read_text(path.as_ref())?;
        BedSpec::from_ron(&text, &file)
    }

    /// Writes the specification as pretty RON; [`BedSpec::from_ron`] reads it back equal,
    /// bit for bit in every number. The text grows fallibly: memory the machine cannot give is
    /// an `OutOfMemory` error (a written bed of 10⁸ spheres is ~6 GB of text).
    pub fn to_ron(&self) -> Result<String> {
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(6)
            .struct_names(false);
        let mut out = FallibleString::default();
        match ron::ser::to_writer_pretty(&mut out, self, config) {
            Ok(()) => Ok(out.text),
            Err(_) if out.failed => Err(crate::error::out_of_memory(
                "(bed specification)".into(),
                "the specification written as RON text",
                2 * out.text.capacity() as u128,
                1,
            )),
            Err(e) => Err(BedError::Invalid {
                field: "(bed specification)".into(),
                message: format!("cannot be written as RON: {e}"),
            }),
        }
    }
}

/// A `String` that grows by `try_reserve`: a failed reservation ends the writing with
/// `fmt::Error` (and `failed` set) instead of aborting.
#[derive(Default)]
struct FallibleString {
    text: String,
    failed: bool,
}

impl std::fmt::Write for FallibleString {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        if self.text.try_reserve(s.len()).is_err() {
            self.failed = true;
            return Err(std::fmt::Error);
        }
        self.text.push_str(s);
        Ok(())
    }
}

/// The text of a file and its name for messages.
pub(crate) fn read_text(path: &Path) -> Result<(String, String)> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| BedError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    Ok((text, file))
}
