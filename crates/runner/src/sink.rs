//! Where studies put their results: the output folder, `results.csv` (appended and flushed row
//! by row, read back on resume) and the list of files written. [`Sink::units`] runs a study's
//! independent work units in parallel on the run's thread pool, skipping those already on disk.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::RunnerError;
use crate::results::{Id, Measured, ResultsFile, Row};

/// The outputs of one run.
#[derive(Debug)]
pub struct Sink {
    results: Mutex<ResultsFile>,
    out: PathBuf,
    quiet: bool,
    plots: bool,
    files: Mutex<Vec<PathBuf>>,
}

impl Sink {
    /// Outputs into `out`, with `results.csv` opened (resumed or started).
    pub fn new(out: PathBuf, results: ResultsFile, quiet: bool) -> Self {
        Self {
            results: Mutex::new(results),
            out,
            quiet,
            plots: true,
            files: Mutex::new(vec![]),
        }
    }

    /// The same sink, writing figures or not (`outputs.plots`).
    pub fn with_plots(mut self, plots: bool) -> Self {
        self.plots = plots;
        self
    }

    /// Whether studies write their figures.
    pub fn plots(&self) -> bool {
        self.plots
    }

    /// The output folder.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// Appends a row to `results.csv` (flushed).
    pub fn append(&self, row: &Row) -> Result<(), RunnerError> {
        self.results.lock().expect("not poisoned").append(row)
    }

    /// Notes files written besides `results.csv`.
    pub fn wrote(&self, files: impl IntoIterator<Item = PathBuf>) {
        self.files.lock().expect("not poisoned").extend(files);
    }

    /// The files noted so far.
    pub fn files(&self) -> Vec<PathBuf> {
        self.files.lock().expect("not poisoned").clone()
    }

    /// Runs `compute` for every unit in parallel and returns their rows in the units' order.
    /// A unit whose key is already in `results.csv` (a resumed run) is not computed again: its
    /// stored values are taken with the identity `id` gives it. Each new row is appended as soon
    /// as it is done. `cost` estimates each unit's work in any unit common to the study (DEM
    /// steps, say): the progress bar advances by it, so its ETA holds when units differ a lot.
    pub fn units<U: Sync>(
        &self,
        study: &str,
        units: &[U],
        id: impl Fn(&U) -> Id + Sync,
        cost: impl Fn(&U) -> f64 + Sync,
        compute: impl Fn(&U) -> Result<Measured, RunnerError> + Sync,
    ) -> Result<Vec<Row>, RunnerError> {
        let weights: Vec<u64> = units.iter().map(|u| weight(cost(u))).collect();
        let progress = self.progress(study, weights.iter().sum(), units.len());
        let rows = units
            .par_iter()
            .zip(&weights)
            .map(|(u, &w)| {
                let id = id(u);
                let stored = self
                    .results
                    .lock()
                    .expect("not poisoned")
                    .find(&id.study, &id.key)
                    .cloned();
                let row = match stored {
                    Some(s) => s.row(id),
                    None if crate::interrupted() => return Err(RunnerError::Interrupted),
                    None => {
                        let row = Row { id, m: compute(u)? };
                        self.append(&row)?;
                        row
                    }
                };
                progress.inc(w);
                Ok(row)
            })
            .collect();
        progress.finish_and_clear();
        rows
    }

    /// A progress bar on stderr for a study of more than a few units; hidden when quiet or
    /// when stderr is not a terminal.
    fn progress(&self, study: &str, total: u64, units: usize) -> ProgressBar {
        if self.quiet || units <= 3 || !std::io::stderr().is_terminal() {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "{prefix}: [{bar:30}] {percent:>3} % of the work, {elapsed} elapsed, ETA {eta}",
        )
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_prefix(format!("{study} ({units} units)"));
        bar
    }
}

/// A unit's cost as a progress increment: at least 1, so every unit moves the bar.
fn weight(cost: f64) -> u64 {
    if cost.is_finite() && cost > 1.0 {
        cost.min(1e15) as u64
    } else {
        1
    }
}

/// Elapsed seconds since `t`.
pub fn since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}
