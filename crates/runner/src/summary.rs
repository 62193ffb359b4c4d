//! `summary.json`: what ran, with what, how long, and which files it wrote.

use std::path::{Path, PathBuf};

use crate::RunnerError;
use crate::results::write_atomic;
use crate::scenario::Loaded;

/// One study's share of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyWall {
    /// The study's name.
    pub name: String,
    /// Its rows.
    pub rows: usize,
    /// Its wall time (s).
    pub wall_s: f64,
}

/// The run-wide facts of a summary.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// Wall time of the whole run (s).
    pub wall_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Each study's rows and wall time.
    pub studies: &'a [StudyWall],
    /// The files written.
    pub files: &'a [PathBuf],
}

/// Writes `out/summary.json`; returns its path.
pub fn write(out: &Path, loaded: &Loaded, run: &Run<'_>) -> Result<PathBuf, RunnerError> {
    let c = &loaded.context;
    let (p, u, pl) = (&c.pivot, &c.units, c.placement());
    let radii = |r: &[f64]| {
        let d = r.iter().map(|r| 2.0 * r);
        serde_json::json!({
            "count": r.len(),
            "diameter_min_m": d.clone().fold(f64::INFINITY, f64::min),
            "diameter_max_m": d.fold(f64::NEG_INFINITY, f64::max),
        })
    };
    let summary = serde_json::json!({
        "software": {
            "name": "entrain",
            "version": env!("CARGO_PKG_VERSION"),
            "commit": env!("ENTRAIN_COMMIT"),
        },
        "finished_utc": humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        "output_folder": out.display().to_string(),
        "scenario_file": c.file.display().to_string(),
        "scenario": serde_json::to_value(&loaded.scenario).unwrap_or(serde_json::Value::Null),
        "law": {
            "name": c.law.name(),
            "parameters": serde_json::to_value(c.law).unwrap_or(serde_json::Value::Null),
        },
        "bed": {
            "fixed": radii(c.bed.fixed.radii()),
            "mobile": radii(c.bed.mobile.radii()),
            "walls": c.bed.walls.len(),
            "pockets": c.bed.pockets.len(),
            "materials": c.bed.materials,
            "poured": crate::poured::summary(&c.pours),
        },
        "grain": {
            "diameter_m": pl.grain_diameter(),
            "density_kg_m3": c.density,
            "mass_kg": p.mass,
            "pocket_index": pl.pocket_index,
            "supports": pl.pocket.supports,
        },
        "pocket": {
            "theta0_rad": p.theta0,
            "theta0_deg": p.theta0.to_degrees(),
            "pivot_radius_m": p.path_radius,
            "modified_mass_kg": p.modified_mass,
            "static_threshold_f_over_w": p.static_threshold(),
            "weight_n": u.weight,
            "free_fall_time_s": u.t_ff,
            "gravity_m_s2": c.gravity,
        },
        "wall_time_s": run.wall_s,
        "threads": run.threads,
        "studies": run.studies.iter().map(|s| serde_json::json!({"name": s.name, "rows": s.rows, "wall_time_s": s.wall_s})).collect::<Vec<_>>(),
        "files": run.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
    });
    let path = out.join("summary.json");
    write_atomic(
        &path,
        serde_json::to_string_pretty(&summary)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    Ok(path)
}
