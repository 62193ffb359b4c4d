//! Beds with poured pieces: the DEM pours them (`entrain_dem::pour::resolve`) before the bed
//! crate builds the bed, wherever the runner builds one — the scenario's bed and every seed of a
//! Distribution study. Nothing is cached: a bed is poured each time it is built (a study's
//! `check` and its run each pour it), and the same spec pours to the same grains bit for bit.

use std::path::Path;

use entrain_bed::{Bed, BedError, BedSpec};
use entrain_dem::pour::{PourReport, has_poured, resolve};

/// A built bed and the report of each poured piece (its index and what was measured).
pub type Built = (Bed, Vec<(usize, PourReport)>);

/// Builds `spec`, pouring its `Poured` pieces first; relative paths from `base`.
pub fn build(spec: &BedSpec, base: &Path) -> Result<Built, BedError> {
    if !has_poured(spec) {
        return Ok((spec.build_in(base)?, vec![]));
    }
    let r = resolve(spec, base)?;
    Ok((r.spec.build_in(base)?, r.pours))
}

/// Reads, pours and builds a bed file, errors located in it (as `entrain_bed::load` does).
pub fn load(file: &Path) -> Result<Built, BedError> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| BedError::Io {
        file: name.clone(),
        message: e.to_string(),
    })?;
    let spec = BedSpec::from_ron(&text, &name)?;
    build(&spec, file.parent().unwrap_or(Path::new("."))).map_err(|e| e.located(&name, &text))
}

/// The pours' figures for `summary.json`.
pub fn summary(pours: &[(usize, PourReport)]) -> serde_json::Value {
    serde_json::Value::Array(
        pours
            .iter()
            .map(|(i, r)| {
                serde_json::json!({
                    "piece": i,
                    "grains": r.grains,
                    "mean_diameter_m": r.mean_diameter,
                    "stiffness_n_m": r.stiffness,
                    "dt_s": r.dt,
                    "steps": r.steps,
                    "time_s": r.time_s,
                    "kinetic_per_grain_mgd": r.kinetic,
                    "shrink_max": r.shrink,
                    "shrink_mean": r.shrink_mean,
                    "base_z_m": r.base_z,
                    "surface_z_m": r.surface_z,
                    "region_m": r.region.map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
                    "packing_fraction": r.packing_fraction,
                    "coordination": r.coordination.map(|z| serde_json::json!({
                        "grains": z.grains,
                        "mean": z.mean,
                        "rattlers": z.rattlers,
                        "mean_without_rattlers": z.mean_without_rattlers,
                    })),
                    "wall_s": r.wall_s,
                })
            })
            .collect(),
    )
}
