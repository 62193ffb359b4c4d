//! The uniform grid of points the bed builder queries for overlaps and pockets: the one of
//! `entrain-base`, shared with the DEM's frozen bed.

pub(crate) use entrain_base::Grid;
