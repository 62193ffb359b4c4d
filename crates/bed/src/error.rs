//! The one error type of the crate: what was wrong, and where (file, line, column, field, sphere).

use std::fmt;

use entrain_base::check;
use thiserror::Error;

/// Which sphere of a bed: fixed or mobile, its index in that array, and the piece it came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SphereId {
    /// Whether the sphere is in the mobile array (else the fixed one).
    pub mobile: bool,
    /// Index in [`crate::Bed::fixed`] or [`crate::Bed::mobile`].
    pub index: usize,
    /// Index of the piece in `BedSpec::pieces` that produced it.
    pub piece: usize,
}

impl fmt::Display for SphereId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kind = if self.mobile { "mobile" } else { "fixed" };
        write!(f, "{kind} sphere {} (pieces[{}])", self.index, self.piece)
    }
}

/// Why a bed specification, a sphere file, a bed or a grain placement was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum BedError {
    /// A file could not be read or written.
    #[error("{file}: cannot read or write: {message}")]
    Io {
        /// The file.
        file: String,
        /// What the operating system reported.
        message: String,
    },
    /// The RON text is not a bed specification (syntax, unknown or missing field, wrong type).
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What ron reported; it names the field for unknown and missing fields.
        message: String,
    },
    /// A semantic error found after parsing a file, at the line and column of the field it names.
    #[error("{file}:{line}:{column}: {source}")]
    At {
        /// The file.
        file: String,
        /// 1-based line of the field's value (or of its closest written parent).
        line: usize,
        /// 1-based column.
        column: usize,
        /// The error, naming the field.
        source: Box<BedError>,
    },
    /// An error in what a field refers to (the file of a `Csv` piece that cannot be read),
    /// under that field, so that it is located at the field's line and column.
    #[error("{field}: {source}")]
    Field {
        /// The field, as a path into the specification (e.g. `pieces[0].kind.Csv.path`).
        field: String,
        /// The error.
        source: Box<BedError>,
    },
    /// A semantic error found after parsing a file: the file, then the error.
    #[error("{file}: {source}")]
    InFile {
        /// The file.
        file: String,
        /// The error, naming the field or sphere.
        source: Box<BedError>,
    },
    /// A number is NaN, infinite or outside its range.
    #[error("{field} = {value:?}: must be {valid}")]
    OutOfRange {
        /// The field, as a path into the specification (e.g. `pieces[0].kind.diameter`).
        field: String,
        /// The value that was given.
        value: f64,
        /// The valid range, in words.
        valid: String,
    },
    /// A vector is not finite, or is zero where it must be a direction.
    #[error("{field} = {value:?}: must be {valid}")]
    BadVector {
        /// The field, as a path into the specification.
        field: String,
        /// The vector, as `[x, y, z]`.
        value: [f64; 3],
        /// What it must be.
        valid: &'static str,
    },
    /// A value is inconsistent with another (an index out of range, an empty list, ...).
    #[error("{field}: {message}")]
    Invalid {
        /// The field, as a path into the specification.
        field: String,
        /// What is wrong and what would be right.
        message: String,
    },
    /// A line of a sphere CSV file is not `x,y,z,diameter` in metres.
    #[error("{file}:{line}: column {column} ({name}): {message}")]
    Csv {
        /// The CSV file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Name of the column (`x`, `y`, `z`, `diameter`).
        name: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Two spheres of the bed overlap.
    #[error(
        "{a} and {b} overlap by {overlap:e} m (centre distance {distance:e} m < sum of radii {radii_sum:e} m); {others} other overlapping pairs"
    )]
    Overlap {
        /// The first sphere.
        a: SphereId,
        /// The second sphere.
        b: SphereId,
        /// Sum of radii minus centre distance (m), > 0.
        overlap: f64,
        /// Centre distance (m).
        distance: f64,
        /// Sum of the radii (m).
        radii_sum: f64,
        /// How many other pairs overlap (by less); this one is the worst.
        others: usize,
    },
    /// A sphere of the bed penetrates a wall.
    #[error("{sphere} penetrates walls[{wall}] by {depth:e} m")]
    WallOverlap {
        /// The sphere.
        sphere: SphereId,
        /// Index of the wall in `BedSpec::walls`.
        wall: usize,
        /// Penetration depth (m), > 0.
        depth: f64,
    },
    /// The placed grain, at rest in its pocket (or in a pocket of the chain downstream that the
    /// study needs), would penetrate a wall.
    #[error(
        "a grain of diameter {grain_diameter:?} m resting in pocket {pocket} ({}) would penetrate walls[{wall}] by {depth:e} m",
        match link { None => "the start pocket".to_owned(), Some(k) => format!("chain[{k}], needed for placement.pockets_downstream") }
    )]
    GrainInWall {
        /// Index of the pocket in `Bed::pockets`.
        pocket: usize,
        /// `None` for the start pocket, `Some(k)` for `Placement::chain[k]`.
        link: Option<usize>,
        /// Index of the wall in `BedSpec::walls`.
        wall: usize,
        /// Penetration depth (m), > 0.
        depth: f64,
        /// The grain diameter (m).
        grain_diameter: f64,
    },
    /// Memory for the bed could not be reserved (the counts were below the caps, but the
    /// machine does not have the memory).
    #[error("{field}: cannot reserve {bytes} bytes for {what}")]
    OutOfMemory {
        /// The field whose value asked for the memory (e.g. `pieces`, `placement.grain_diameter`).
        field: String,
        /// What the memory was for.
        what: &'static str,
        /// How many bytes were asked for.
        bytes: u128,
    },
    /// The bed has no fixed sphere to stand a grain on.
    #[error("the bed has no fixed spheres: every piece is empty, cut away or mobile")]
    Empty,
    /// The grain cannot touch all three supports at once: it falls through the gap between them.
    #[error(
        "a grain of diameter {grain_diameter:?} m falls through the supports {supports:?}: it cannot touch all three at once"
    )]
    FallsThrough {
        /// Indices of the three fixed spheres.
        supports: [usize; 3],
        /// The grain diameter (m).
        grain_diameter: f64,
    },
    /// The grain touches all three supports only with its weight outside their triangle, so it
    /// would roll off and rest on at most two.
    #[error(
        "a grain of diameter {grain_diameter:?} m on the supports {supports:?} does not rest on all three: its weight falls outside their triangle, away from fixed sphere {support}"
    )]
    NotOnAllThree {
        /// Indices of the three fixed spheres.
        supports: [usize; 3],
        /// The support it would not press on.
        support: usize,
        /// The grain diameter (m).
        grain_diameter: f64,
    },
    /// At the resting position the grain would overlap another sphere of the bed.
    #[error(
        "a grain of diameter {grain_diameter:?} m on the supports {supports:?} would overlap {sphere} by {overlap:e} m"
    )]
    Blocked {
        /// Indices of the three fixed spheres.
        supports: [usize; 3],
        /// The sphere in the way.
        sphere: SphereId,
        /// The overlap (m).
        overlap: f64,
        /// The grain diameter (m).
        grain_diameter: f64,
    },
    /// The three supports are collinear (seen from above), so they form no pocket.
    #[error("the supports {supports:?} are collinear seen from above: they form no pocket")]
    Degenerate {
        /// Indices of the three fixed spheres.
        supports: [usize; 3],
    },
    /// No pocket of the bed can hold the grain.
    #[error(
        "no pocket of the bed supports a grain of diameter {grain_diameter:?} m ({candidates} candidate triangles: {falls_through} let it fall through, {not_on_three} do not hold it on all three supports, {blocked} are blocked by another sphere)"
    )]
    NoPocket {
        /// The grain diameter (m).
        grain_diameter: f64,
        /// Number of neighbouring triples examined.
        candidates: usize,
        /// Of which the grain fell through.
        falls_through: usize,
        /// Of which the grain's weight fell outside the triangle.
        not_on_three: usize,
        /// Of which another sphere was in the way.
        blocked: usize,
    },
    /// A pocket chosen by index does not exist, or no pocket matches the choice.
    #[error("{field}: {message}")]
    NoSuchPocket {
        /// The field of the placement that chose it.
        field: String,
        /// What was asked and what exists.
        message: String,
    },
    /// The flow direction is ambiguous for this pocket (two edges or vertices equally near).
    #[error("placement.flow: {message}")]
    AmbiguousFlow {
        /// Which candidates tie, and how to resolve it.
        message: String,
    },
    /// The bed is too small for the displacement a study asks for.
    #[error(
        "bed too small: {requested} pockets downstream asked for (placement.pockets_downstream), but the chain of pockets along the flow from pocket {pocket} has only {available}"
    )]
    BedTooSmall {
        /// The start pocket.
        pocket: usize,
        /// Pockets downstream asked for.
        requested: usize,
        /// Pockets downstream that exist along the flow.
        available: usize,
    },
    /// A count exceeds what the bed can hold (see [`crate::MAX_SPHERES`],
    /// [`crate::MAX_PLACED_SPHERES`]).
    #[error("{field}: {count} {what} exceeds the maximum of {max}")]
    TooMany {
        /// The field that asked for them (e.g. `pieces[0].kind.HexLayer (nx × ny × layers)`).
        field: String,
        /// What is counted.
        what: &'static str,
        /// How many were asked for.
        count: u128,
        /// The maximum.
        max: u128,
    },
}

impl BedError {
    /// The error without the file wrapper: what went wrong, whatever file it was found in.
    pub fn root(&self) -> &BedError {
        match self {
            BedError::InFile { source, .. }
            | BedError::At { source, .. }
            | BedError::Field { source, .. } => source.root(),
            other => other,
        }
    }

    /// The field path into the specification that the error names, if it names one.
    pub fn field(&self) -> Option<&str> {
        match self {
            BedError::OutOfRange { field, .. }
            | BedError::BadVector { field, .. }
            | BedError::Invalid { field, .. }
            | BedError::NoSuchPocket { field, .. }
            | BedError::TooMany { field, .. }
            | BedError::OutOfMemory { field, .. }
            | BedError::Field { field, .. } => Some(field),
            BedError::InFile { source, .. } | BedError::At { source, .. } => source.field(),
            _ => None,
        }
    }

    /// The path into the specification this error points at: the field it names, or, for an
    /// error about spheres, walls or the grain, the piece, wall or placement field that made
    /// them (`pieces[1]` for an overlap with a sphere of that piece, `placement.flow` for an
    /// ambiguous flow). `None` for syntax, CSV and I/O errors, which carry their own position.
    pub fn locus(&self) -> Option<String> {
        if let Some(f) = self.field() {
            // A field may carry words after a space (`pieces[0].kind.HexLayer (nx × ny × layers)`).
            return Some(f.split(' ').next().unwrap_or(f).to_owned());
        }
        let placement = |name: &str| Some(format!("placement.{name}"));
        match self {
            BedError::InFile { source, .. } | BedError::At { source, .. } => source.locus(),
            // The later sphere of the pair: the piece that added the overlap.
            BedError::Overlap { b, .. } => Some(format!("pieces[{}]", b.piece)),
            BedError::WallOverlap { wall, .. } => Some(format!("walls[{wall}]")),
            BedError::Empty => Some("pieces".into()),
            // Named supports that do not hold the grain.
            BedError::FallsThrough { .. }
            | BedError::NotOnAllThree { .. }
            | BedError::Blocked { .. }
            | BedError::Degenerate { .. } => placement("pocket"),
            BedError::GrainInWall { link: None, .. } => placement("pocket"),
            BedError::GrainInWall { link: Some(_), .. } | BedError::BedTooSmall { .. } => {
                placement("pockets_downstream")
            }
            BedError::NoPocket { .. } => placement("grain_diameter"),
            BedError::AmbiguousFlow { .. } => placement("flow"),
            _ => None,
        }
    }

    /// Wraps a semantic error with its file and, when its [`BedError::locus`] is written in
    /// `text` (or a parent of it is), the line and column there. Public so that errors found
    /// while resolving a spec outside this crate (a poured piece, by the DEM) are located like
    /// the crate's own.
    pub fn located(self, file: &str, text: &str) -> BedError {
        match self.in_file(file) {
            BedError::InFile { file, source } => {
                let at = source
                    .locus()
                    .and_then(|f| crate::locate::FieldMap::locate_in(text, &f));
                match at {
                    Some((line, column)) => BedError::At {
                        file,
                        line,
                        column,
                        source,
                    },
                    None => BedError::InFile { file, source },
                }
            }
            other => other,
        }
    }

    /// Wraps a semantic error with the name of the file it was found in.
    pub(crate) fn in_file(self, file: &str) -> BedError {
        match self {
            e @ (BedError::Syntax { .. }
            | BedError::Io { .. }
            | BedError::Csv { .. }
            | BedError::InFile { .. }
            | BedError::At { .. }) => e,
            other => BedError::InFile {
                file: file.to_owned(),
                source: Box::new(other),
            },
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = BedError> = std::result::Result<T, E>;

/// Makes room for `additional` more elements in `v`, or says which field asked for more memory
/// than the machine gives: every buffer whose size comes from the input grows through here (or
/// is reserved from a count checked first), so a bed too big for the machine is an error and
/// not an abort.
pub(crate) fn reserve<T>(
    v: &mut Vec<T>,
    additional: usize,
    field: impl FnOnce() -> String,
    what: &'static str,
) -> Result<()> {
    // A growing vector asks for twice its capacity (or what is needed, if more).
    let asked = (2 * v.capacity() as u128).max(v.len() as u128 + additional as u128);
    v.try_reserve(additional)
        .map_err(|_| out_of_memory(field(), what, asked, size_of::<T>()))
}

/// [`reserve`] for exactly `additional` more elements (a buffer whose final size is known).
pub(crate) fn reserve_exact<T>(
    v: &mut Vec<T>,
    additional: usize,
    field: impl FnOnce() -> String,
    what: &'static str,
) -> Result<()> {
    v.try_reserve_exact(additional).map_err(|_| {
        out_of_memory(
            field(),
            what,
            v.len() as u128 + additional as u128,
            size_of::<T>(),
        )
    })
}

/// Appends `x` to `v`, growing it through [`reserve`] (amortised doubling, as `push` does).
pub(crate) fn push<T>(
    v: &mut Vec<T>,
    x: T,
    field: impl FnOnce() -> String,
    what: &'static str,
) -> Result<()> {
    if v.len() == v.capacity() {
        reserve(v, 1, field, what)?;
    }
    v.push(x);
    Ok(())
}

/// The error for `count` elements of `size` bytes.
pub(crate) fn out_of_memory(
    field: String,
    what: &'static str,
    count: u128,
    size: usize,
) -> BedError {
    BedError::OutOfMemory {
        field,
        what,
        bytes: count * size as u128,
    }
}

fn out_of_range(field: String, e: check::OutOfRange) -> BedError {
    BedError::OutOfRange {
        field,
        value: e.value,
        valid: e.valid.into(),
    }
}

fn bad_vector(field: String, e: check::BadVector) -> BedError {
    BedError::BadVector {
        field,
        value: e.value,
        valid: e.valid,
    }
}

/// `value` must be finite and > 0.
pub(crate) fn positive(field: impl FnOnce() -> String, value: f64) -> Result<f64> {
    check::positive(value).map_err(|e| out_of_range(field(), e))
}

/// `value` must be finite and >= 0.
pub(crate) fn non_negative(field: impl FnOnce() -> String, value: f64) -> Result<f64> {
    check::non_negative(value).map_err(|e| out_of_range(field(), e))
}

/// `value` must be finite.
pub(crate) fn finite(field: impl FnOnce() -> String, value: f64) -> Result<f64> {
    check::finite(value).map_err(|e| out_of_range(field(), e))
}

/// A vector must be finite and non-zero; returns it normalised.
pub(crate) fn direction(field: impl FnOnce() -> String, v: glam::DVec3) -> Result<glam::DVec3> {
    check::direction(v).map_err(|e| bad_vector(field(), e))
}
