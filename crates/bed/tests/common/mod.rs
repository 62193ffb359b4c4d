//! Helpers shared by the bed tests.

#![allow(dead_code)]

use std::path::PathBuf;

use entrain_bed::{BedSpec, Flow, Orientation, PieceKind, PieceSpec, PlacementSpec, PocketChoice};
use glam::DVec3;

/// Relative difference |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// A path under `crates/bed/tests/data/`.
pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A path under the repository's `scenarios/beds/`.
pub fn scenario(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/beds")
        .join(name)
}

/// One fixed hexagonal layer piece with default material and no perturbation.
pub fn hex_piece(nx: u32, ny: u32, d: f64, angle_deg: f64) -> PieceSpec {
    PieceSpec {
        kind: PieceKind::HexLayer {
            nx,
            ny,
            diameter: d,
            gap: 0.0,
            origin: DVec3::ZERO,
            angle_deg,
            layers: 1,
            stacking: Default::default(),
        },
        material: "bed".into(),
        mobile: false,
        perturb: None,
        keep: None,
        cut: None,
    }
}

/// A placement of a grain of diameter `d1` in the central pocket of orientation `o`.
pub fn placement(d1: f64, o: Option<Orientation>, flow: Flow, k: usize) -> PlacementSpec {
    PlacementSpec {
        grain_diameter: d1,
        pocket: PocketChoice::Central,
        orientation: o,
        flow,
        pockets_downstream: k,
    }
}

/// A bed spec of pieces and a placement, no walls.
pub fn spec(pieces: Vec<PieceSpec>, placement: Option<PlacementSpec>) -> BedSpec {
    BedSpec {
        pieces,
        walls: vec![],
        placement,
    }
}
