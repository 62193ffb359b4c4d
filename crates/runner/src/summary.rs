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
    let summary = serde_json::json!({
        "software": format!("entrain {}", env!("CARGO_PKG_VERSION")),
        "scenario_file": loaded.context.file.display().to_string(),
        "scenario": serde_json::to_value(&loaded.scenario).unwrap_or(serde_json::Value::Null),
        "law": loaded.context.law.name(),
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
