//! The uniform grid of points the bed builder queries for overlaps and pockets: the one of
//! `entrain-base`, shared with the DEM's frozen bed, built fallibly here because its size comes
//! from the input.

use glam::DVec3;

pub(crate) use entrain_base::Grid;

use crate::error::{BedError, Result};

/// [`Grid::try_new`], with memory the machine cannot give reported as an `OutOfMemory` naming
/// the field whose value asked for it.
pub(crate) fn try_grid(
    n: usize,
    point: impl Fn(usize) -> DVec3,
    cell: f64,
    field: impl FnOnce() -> String,
    what: &'static str,
) -> Result<Grid> {
    Grid::try_new(n, point, cell).map_err(|e| BedError::OutOfMemory {
        field: field(),
        what,
        bytes: e.bytes,
    })
}
