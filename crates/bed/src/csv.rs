//! Sphere CSV files: `x,y,z,diameter` in metres, one sphere a line.
//!
//! Numbers are finite and within ±10⁶ m ([`crate::MAX_COORDINATE`]), diameters > 0. Blank lines
//! and lines starting with `#` are skipped; the first other line may be a header
//! (it is one when its first field is `x`, any case) and must then start with `x,y,z,diameter`;
//! columns after the fourth are ignored, so a file written by [`crate::Bed::write_csv`] reads
//! back.

use std::path::Path;

use glam::DVec3;

use crate::error::{BedError, Result};
use crate::spec::SphereSpec;

const COLUMNS: [&str; 4] = ["x", "y", "z", "diameter"];

/// Reads a sphere CSV file.
pub fn read_spheres(path: &Path) -> Result<Vec<SphereSpec>> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| BedError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    parse_spheres(&text, &file)
}

/// Parses sphere CSV text; `file` names the source in messages. Memory for the spheres that
/// cannot be had is an `OutOfMemory` naming `file:line`.
pub fn parse_spheres(text: &str, file: &str) -> Result<Vec<SphereSpec>> {
    let mut out = Vec::new();
    let mut first = true;
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        // The first four fields only, without collecting the line: a hostile line of a billion
        // commas costs nothing.
        let mut split = trimmed.split(',').map(str::trim);
        let fields: [Option<&str>; 4] = std::array::from_fn(|_| split.next());
        let err = |column: usize, message: String| BedError::Csv {
            file: file.to_owned(),
            line: line_no,
            column: column + 1,
            name: COLUMNS[column.min(3)],
            message,
        };
        if first {
            first = false;
            // A header is recognised by its first field alone, so a typo in the first number
            // (`0.0o1`) is reported as that bad number, not as a bad header.
            if fields[0].is_some_and(|f| f.eq_ignore_ascii_case(COLUMNS[0])) {
                for (c, want) in COLUMNS.iter().enumerate() {
                    match fields[c] {
                        Some(got) if got.eq_ignore_ascii_case(want) => {}
                        got => {
                            return Err(err(
                                c,
                                format!(
                                    "header must start with x,y,z,diameter; found {:?}",
                                    got.unwrap_or("")
                                ),
                            ));
                        }
                    }
                }
                continue;
            }
        }
        let mut v = [0.0; 4];
        for (c, slot) in v.iter_mut().enumerate() {
            let field = fields[c].ok_or_else(|| {
                err(
                    c,
                    format!("missing: a line needs {} numbers", COLUMNS.len()),
                )
            })?;
            let x: f64 = field
                .parse()
                .map_err(|_| err(c, format!("{field:?} is not a number")))?;
            if !x.is_finite() {
                return Err(err(c, format!("{field} is not finite")));
            }
            if c == 3 && x <= 0.0 {
                return Err(err(c, format!("{field}: a diameter must be > 0 (m)")));
            }
            // The bed's box (`MAX_COORDINATE`), checked here where the line is known.
            if x.abs() > crate::limits::MAX_COORDINATE {
                return Err(err(
                    c,
                    format!(
                        "{field}: must be within ±1e6 m (MAX_COORDINATE; lengths are in metres)"
                    ),
                ));
            }
            *slot = x;
        }
        crate::error::push(
            &mut out,
            SphereSpec {
                centre: DVec3::new(v[0], v[1], v[2]),
                diameter: v[3],
            },
            || format!("{file}:{line_no}"),
            "the spheres of a CSV file (32 bytes each)",
        )?;
    }
    Ok(out)
}
