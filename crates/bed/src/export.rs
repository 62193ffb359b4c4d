//! Looking at a bed: CSV of spheres, VTK XML PolyData (.vtp) of spheres and walls for ParaView,
//! and the bed written back as an explicit RON specification.
//!
//! The .vtp writer is hand-written (ASCII XML, VTK file format version 1.0) rather than taken from
//! `vtkio`: it is ~100 lines, has no dependencies, and vtkio drags old crates into the build. In
//! ParaView, open `*_spheres.vtp`, apply *Glyph* (type Sphere, scale array `diameter`, scale factor
//! 1, no orientation) to see the spheres; `*_walls.vtp` shows as surfaces directly.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::bed::{Bed, Wall, WallShape};
use crate::error::{BedError, Result};
use crate::spec::{BedSpec, PieceKind, PieceSpec, SphereSpec};
use crate::vtk::{data_array, fmt_f, fmt_v};

fn io_err(file: &Path) -> impl Fn(std::io::Error) -> BedError + '_ {
    move |e| BedError::Io {
        file: file.display().to_string(),
        message: e.to_string(),
    }
}

/// Roles of the points in the sphere .vtp file.
const ROLE_FIXED: i32 = 0;
const ROLE_MOBILE: i32 = 1;
const ROLE_GRAIN: i32 = 2;

impl Bed {
    /// Writes the spheres as CSV: header `x,y,z,diameter,material,mobile`, fixed spheres first,
    /// then mobile ones; numbers in metres, printed so they read back exactly.
    pub fn write_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "x,y,z,diameter,material,mobile")?;
        for (mobile, s) in [(false, &self.fixed), (true, &self.mobile)] {
            for ((c, r), m) in s.centres().iter().zip(s.radii()).zip(s.materials()) {
                let name = self.materials.get(*m as usize).map_or("?", String::as_str);
                writeln!(
                    w,
                    "{:?},{:?},{:?},{:?},{},{}",
                    c.x,
                    c.y,
                    c.z,
                    2.0 * r,
                    name,
                    u8::from(mobile)
                )?;
            }
        }
        Ok(())
    }

    /// Writes the spheres (and the placed grain, if any) as VTK XML PolyData: one vertex per
    /// sphere with point data `diameter` (m), `material` (index) and `role` (0 fixed, 1 mobile,
    /// 2 the placed grain).
    pub fn write_vtp_spheres(&self, mut w: impl Write) -> std::io::Result<()> {
        // The points are read from the bed once per data array rather than gathered into a
        // list first, which would cost 40 bytes a sphere.
        let grain = self
            .placement
            .as_ref()
            .map(|p| (p.grain_centre(), p.grain_diameter(), -1, ROLE_GRAIN));
        let points = || {
            [(ROLE_FIXED, &self.fixed), (ROLE_MOBILE, &self.mobile)]
                .into_iter()
                .flat_map(|(role, s)| {
                    s.centres()
                        .iter()
                        .zip(s.radii())
                        .zip(s.materials())
                        .map(move |((c, r), m)| (*c, 2.0 * r, i32::from(*m), role))
                })
                .chain(grain)
        };
        let n = self.sphere_count() + usize::from(grain.is_some());
        vtp_open(&mut w, n, n, 0)?;
        writeln!(w, r#"      <PointData Scalars="diameter">"#)?;
        data_array(
            &mut w,
            "Float64",
            "diameter",
            1,
            points().map(|p| fmt_f(p.1)),
        )?;
        data_array(
            &mut w,
            "Int32",
            "material",
            1,
            points().map(|p| p.2.to_string()),
        )?;
        data_array(
            &mut w,
            "Int32",
            "role",
            1,
            points().map(|p| p.3.to_string()),
        )?;
        writeln!(w, "      </PointData>")?;
        writeln!(w, "      <Points>")?;
        data_array(&mut w, "Float64", "Points", 3, points().map(|p| fmt_v(p.0)))?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <Verts>")?;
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
        writeln!(w, "      </Verts>")?;
        vtp_close(&mut w)
    }

    /// Writes the walls as VTK XML PolyData polygons with cell data `wall` (index) and
    /// `material`. A half-space is drawn as a square of its plane, centred under the spheres,
    /// `2 × extent` wide where extent is the spheres' largest horizontal spread (at least 0.1 m
    /// if there are none).
    pub fn write_vtp_walls(&self, mut w: impl Write) -> std::io::Result<()> {
        let WallPolygons {
            pts,
            polys,
            cell_wall,
            cell_material,
        } = self.wall_polygons();
        vtp_open(&mut w, pts.len(), 0, polys.len())?;
        writeln!(w, r#"      <CellData Scalars="wall">"#)?;
        data_array(
            &mut w,
            "Int32",
            "wall",
            1,
            cell_wall.iter().map(|v| v.to_string()),
        )?;
        data_array(
            &mut w,
            "Int32",
            "material",
            1,
            cell_material.iter().map(|v| v.to_string()),
        )?;
        writeln!(w, "      </CellData>")?;
        writeln!(w, "      <Points>")?;
        data_array(
            &mut w,
            "Float64",
            "Points",
            3,
            pts.iter().map(|p| fmt_v(*p)),
        )?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <Polys>")?;
        data_array(
            &mut w,
            "Int64",
            "connectivity",
            1,
            polys.iter().flatten().map(|v| v.to_string()),
        )?;
        let offsets = polys.iter().scan(0usize, |acc, p| {
            *acc += p.len();
            Some(acc.to_string())
        });
        data_array(&mut w, "Int64", "offsets", 1, offsets)?;
        writeln!(w, "      </Polys>")?;
        vtp_close(&mut w)
    }

    /// The walls as polygons, a half-space as a square of its plane (see
    /// [`Bed::write_vtp_walls`]).
    fn wall_polygons(&self) -> WallPolygons {
        let (lo, hi) = self
            .fixed
            .centres()
            .iter()
            .chain(self.mobile.centres())
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(*c), hi.max(*c))
            });
        let (middle, half) = if lo.x.is_finite() {
            (0.5 * (lo + hi), (hi - lo).max_element().max(0.05))
        } else {
            (DVec3::ZERO, 0.05)
        };
        let mut out = WallPolygons::default();
        for (k, wall) in self.walls.iter().enumerate() {
            let base = out.pts.len();
            for f in wall_faces(wall, middle, half, &mut out.pts) {
                out.polys.push(f.into_iter().map(|v| v + base).collect());
                out.cell_wall.push(k);
                out.cell_material.push(wall.material);
            }
        }
        out
    }

    /// Writes `<stem>.csv`, `<stem>_spheres.vtp` and (if there are walls) `<stem>_walls.vtp`;
    /// returns the paths written.
    pub fn export(&self, stem: impl AsRef<Path>) -> Result<Vec<PathBuf>> {
        let stem = stem.as_ref();
        let with = |suffix: &str| {
            let mut s = stem.as_os_str().to_owned();
            s.push(suffix);
            PathBuf::from(s)
        };
        let mut written = Vec::new();
        let csv = with(".csv");
        let file = std::fs::File::create(&csv).map_err(io_err(&csv))?;
        self.write_csv(std::io::BufWriter::new(file))
            .map_err(io_err(&csv))?;
        written.push(csv);
        let vtp = with("_spheres.vtp");
        let file = std::fs::File::create(&vtp).map_err(io_err(&vtp))?;
        self.write_vtp_spheres(std::io::BufWriter::new(file))
            .map_err(io_err(&vtp))?;
        written.push(vtp);
        if !self.walls.is_empty() {
            let vtp = with("_walls.vtp");
            let file = std::fs::File::create(&vtp).map_err(io_err(&vtp))?;
            self.write_vtp_walls(std::io::BufWriter::new(file))
                .map_err(io_err(&vtp))?;
            written.push(vtp);
        }
        Ok(written)
    }

    /// The bed as an explicit specification: one `Spheres` piece per piece (same material,
    /// mobility and frame, every sphere listed after perturbation and regions), the walls and the
    /// placement as specified. Building it gives the same bed, bit for bit. It holds 32 bytes a
    /// sphere: memory the machine cannot give is an `OutOfMemory` error.
    pub fn to_spec(&self) -> Result<BedSpec> {
        let mut pieces = Vec::with_capacity(self.pieces.len());
        for (k, span) in self.pieces.iter().enumerate() {
            let s = if span.mobile {
                &self.mobile
            } else {
                &self.fixed
            };
            let mut spheres = Vec::new();
            crate::error::reserve_exact(
                &mut spheres,
                span.end - span.start,
                || format!("pieces[{k}]"),
                "the spheres of the bed written as a list (32 bytes each)",
            )?;
            spheres.extend((span.start..span.end).map(|i| SphereSpec {
                centre: s.centres()[i],
                diameter: 2.0 * s.radii()[i],
            }));
            pieces.push(PieceSpec {
                kind: PieceKind::Spheres {
                    spheres,
                    frame_deg: span.frame_deg,
                },
                material: self.materials[span.material as usize].clone(),
                mobile: span.mobile,
                perturb: None,
                keep: None,
                cut: None,
            });
        }
        Ok(BedSpec {
            pieces,
            walls: self.walls.iter().map(|w| w.spec.clone()).collect(),
            placement: self.placement.as_ref().map(|p| p.spec.clone()),
        })
    }

    /// [`Bed::to_spec`] as RON text (~60 bytes a sphere, reserved fallibly as it is written).
    pub fn to_ron(&self) -> Result<String> {
        self.to_spec()?.to_ron()
    }
}

/// Walls as VTK polygons: the points, each face as indices into them, and each face's wall
/// index and material.
#[derive(Default)]
struct WallPolygons {
    pts: Vec<DVec3>,
    polys: Vec<Vec<usize>>,
    cell_wall: Vec<usize>,
    cell_material: Vec<u16>,
}

/// Appends a wall's corners to `pts` and returns its faces, as indices counted from the first
/// corner appended. A half-space is a square of side `2 × half` centred below `middle`.
fn wall_faces(wall: &Wall, middle: DVec3, half: f64, pts: &mut Vec<DVec3>) -> Vec<Vec<usize>> {
    let mut faces: Vec<Vec<usize>> = Vec::new();
    match &wall.shape {
        WallShape::HalfSpace(h) => {
            let n = wall.pose.rotation * h.normal;
            let o = wall.pose.translation;
            let centre = middle - (middle - o).dot(n) * n;
            let (a, b) = n.any_orthonormal_pair();
            for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                pts.push(centre + half * (s * a + t * b));
            }
            faces.push(vec![0, 1, 2, 3]);
        }
        WallShape::Cuboid(c) => {
            let he = c.half_extents;
            for i in 0..8 {
                let s = DVec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                );
                pts.push(wall.pose.translation + wall.pose.rotation * (s * he));
            }
            for f in [
                [0, 2, 3, 1],
                [4, 5, 7, 6],
                [0, 1, 5, 4],
                [2, 6, 7, 3],
                [0, 4, 6, 2],
                [1, 3, 7, 5],
            ] {
                faces.push(f.to_vec());
            }
        }
        WallShape::TriMesh(m) => {
            pts.extend(m.vertices().iter().copied());
            faces.extend(m.indices().iter().map(|t| t.map(|v| v as usize).to_vec()));
        }
    }
    faces
}

/// The XML head of a VTK PolyData file with one piece of the given counts.
fn vtp_open(w: &mut impl Write, points: usize, verts: usize, polys: usize) -> std::io::Result<()> {
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "  <PolyData>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{points}" NumberOfVerts="{verts}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="{polys}">"#
    )
}

/// The XML tail matching [`vtp_open`].
fn vtp_close(w: &mut impl Write) -> std::io::Result<()> {
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </PolyData>")?;
    writeln!(w, "</VTKFile>")
}
