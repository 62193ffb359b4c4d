//! VTK XML files of points (ParaView, VTK and meshio read them): a cloud of spheres as vertex
//! cells of an UnstructuredGrid (`.vtu`) with named scalar and vector point data, and a `.pvd`
//! collection that plays a sequence of them as an animation. Hand-written, ASCII, VTK file
//! format version 1.0: the format is a few lines of XML, and the crates that write it pull old
//! dependencies into the build.

use std::fmt::Write as _;
use std::io::Write;

use glam::DVec3;

/// Points with data: what one `.vtu` file holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// The points (m).
    pub points: Vec<DVec3>,
    /// Scalar point data: name and one value per point.
    pub scalars: Vec<(String, Vec<f64>)>,
    /// Integer point data: name and one value per point.
    pub integers: Vec<(String, Vec<i32>)>,
    /// Vector point data: name and one vector per point.
    pub vectors: Vec<(String, Vec<DVec3>)>,
}

impl PointCloud {
    /// Writes the cloud as an UnstructuredGrid of vertex cells (VTK cell type 1).
    pub fn write_vtu(&self, mut w: impl Write) -> std::io::Result<()> {
        let n = self.points.len();
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
        )?;
        writeln!(w, "  <UnstructuredGrid>")?;
        writeln!(w, r#"    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#)?;
        let scalars = self
            .scalars
            .first()
            .map(|s| format!(r#" Scalars="{}""#, s.0));
        let vectors = self
            .vectors
            .first()
            .map(|v| format!(r#" Vectors="{}""#, v.0));
        writeln!(
            w,
            "      <PointData{}{}>",
            scalars.unwrap_or_default(),
            vectors.unwrap_or_default()
        )?;
        for (name, v) in &self.scalars {
            data_array(&mut w, "Float64", name, 1, v.iter().map(|x| fmt_f(*x)))?;
        }
        for (name, v) in &self.integers {
            data_array(&mut w, "Int32", name, 1, v.iter().map(|x| x.to_string()))?;
        }
        for (name, v) in &self.vectors {
            data_array(&mut w, "Float64", name, 3, v.iter().map(|x| fmt_v(*x)))?;
        }
        writeln!(w, "      </PointData>")?;
        writeln!(w, "      <Points>")?;
        data_array(
            &mut w,
            "Float64",
            "Points",
            3,
            self.points.iter().map(|p| fmt_v(*p)),
        )?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <Cells>")?;
        data_array(
            &mut w,
            "Int64",
            "connectivity",
            1,
            (0..n).map(|i| i.to_string()),
        )?;
        data_array(
            &mut w,
            "Int64",
            "offsets",
            1,
            (1..=n).map(|i| i.to_string()),
        )?;
        data_array(&mut w, "UInt8", "types", 1, (0..n).map(|_| "1".to_string()))?;
        writeln!(w, "      </Cells>")?;
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </UnstructuredGrid>")?;
        writeln!(w, "</VTKFile>")
    }
}

/// Writes a ParaView collection (`.pvd`): the files (relative to the `.pvd`'s folder) at their
/// times (s), played in order as an animation.
pub fn write_pvd(mut w: impl Write, frames: &[(f64, String)]) -> std::io::Result<()> {
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="Collection" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "  <Collection>")?;
    for (t, file) in frames {
        writeln!(
            w,
            r#"    <DataSet timestep="{t:e}" part="0" file="{file}"/>"#
        )?;
    }
    writeln!(w, "  </Collection>")?;
    writeln!(w, "</VTKFile>")
}

/// A number that reads back exactly (shortest round-trip form, exponent notation).
pub(crate) fn fmt_f(x: f64) -> String {
    format!("{x:e}")
}

/// A vector as three such numbers.
pub(crate) fn fmt_v(v: DVec3) -> String {
    format!("{:e} {:e} {:e}", v.x, v.y, v.z)
}

/// One ASCII `<DataArray>`, values eight to a line.
pub(crate) fn data_array(
    w: &mut impl Write,
    ty: &str,
    name: &str,
    components: usize,
    values: impl Iterator<Item = String>,
) -> std::io::Result<()> {
    let comps = if components > 1 {
        format!(r#" NumberOfComponents="{components}""#)
    } else {
        String::new()
    };
    writeln!(
        w,
        r#"        <DataArray type="{ty}" Name="{name}"{comps} format="ascii">"#
    )?;
    let mut line = String::new();
    for (i, v) in values.enumerate() {
        if i % 8 == 0 {
            if !line.is_empty() {
                writeln!(w, "{line}")?;
                line.clear();
            }
            line.push_str("          ");
        } else {
            line.push(' ');
        }
        let _ = write!(line, "{v}");
    }
    if !line.is_empty() {
        writeln!(w, "{line}")?;
    }
    writeln!(w, "        </DataArray>")
}
