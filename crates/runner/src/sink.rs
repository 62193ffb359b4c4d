//! Where studies put their results: the output folder, `results.csv` (appended and flushed row
//! by row, read back on resume) and the list of files written. [`Sink::units`] runs a study's
//! independent work units in parallel on the run's thread pool, skipping those already on disk.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::RunnerError;
use crate::results::{Id, Measured, ResultsFile, Row};
use crate::shard::Shard;

/// The outputs of one run.
#[derive(Debug)]
pub struct Sink {
    results: Mutex<ResultsFile>,
    out: PathBuf,
    quiet: bool,
    plots: bool,
    files: Mutex<Vec<PathBuf>>,
    shard: Option<Shard>,
    done: AtomicUsize,
    /// The studies' progress bars, one line each: studies run side by side.
    bars: MultiProgress,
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
            shard: None,
            done: AtomicUsize::new(0),
            bars: MultiProgress::with_draw_target(ProgressDrawTarget::stderr()),
        }
    }

    /// The same sink computing only `shard`'s units (`run --shard`): [`Sink::units`] then does
    /// the shard's share and stops the study with [`RunnerError::OutsideShard`].
    pub fn with_shard(mut self, shard: Option<Shard>) -> Self {
        self.shard = shard;
        self
    }

    /// The shard this sink computes, if any.
    pub fn shard(&self) -> Option<Shard> {
        self.shard
    }

    /// Units computed or found done so far.
    pub fn units_done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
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

    /// The files noted so far, sorted: studies run side by side, so the order they were noted
    /// in changes from run to run.
    pub fn files(&self) -> Vec<PathBuf> {
        let mut files = self.files.lock().expect("not poisoned").clone();
        files.sort();
        files
    }

    /// Runs `compute` for every unit in parallel and returns their rows in the units' order.
    /// A unit whose key is already in `results.csv` (a resumed run) is not computed again: its
    /// stored values are taken with the identity `id` gives it. Each new row is appended as soon
    /// as it is done. `cost` estimates each unit's work in any unit common to the study (DEM
    /// steps, say): the progress bar advances by it, so its ETA holds when units differ a lot,
    /// and a sharded run balances its shards by it.
    ///
    /// In a sharded run only the shard's units are computed, and the study is then stopped
    /// with [`RunnerError::OutsideShard`]: what it would do with every unit's rows is the
    /// merge's to do.
    pub fn units<U: Sync>(
        &self,
        study: &str,
        units: &[U],
        id: impl Fn(&U) -> Id + Sync,
        cost: impl Fn(&U) -> f64 + Sync,
        compute: impl Fn(&U) -> Result<Measured, RunnerError> + Sync,
    ) -> Result<Vec<Row>, RunnerError> {
        let costs: Vec<f64> = units.iter().map(&cost).collect();
        let mine: Vec<bool> = match self.shard {
            None => vec![true; units.len()],
            Some(shard) => {
                let keys: Vec<String> = units.iter().map(|u| id(u).key).collect();
                shard.mine(&costs, &keys)
            }
        };
        let weights: Vec<u64> = costs.iter().map(|&c| weight(c)).collect();
        let total = weights
            .iter()
            .zip(&mine)
            .filter(|(_, m)| **m)
            .map(|(w, _)| w)
            .sum();
        let count = mine.iter().filter(|m| **m).count();
        let progress = self.progress(study, total, count);
        // One unit a task: a thread never takes several units in a row while others wait (the
        // threshold searches in lanes, `crate::lanes`, wait on their trials, so a thread with a
        // run of them would hold the study up).
        let rows: Result<Vec<Row>, RunnerError> = units
            .par_iter()
            .zip(&weights)
            .zip(&mine)
            .with_max_len(1)
            .filter(|(_, m)| **m)
            .map(|((u, &w), _)| {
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
                self.done.fetch_add(1, Ordering::Relaxed);
                progress.inc(w);
                Ok(row)
            })
            .collect();
        progress.finish_and_clear();
        self.bars.remove(&progress);
        match self.shard {
            Some(shard) => rows.and(Err(RunnerError::OutsideShard {
                study: study.to_string(),
                shard,
            })),
            None => rows,
        }
    }

    /// A progress bar on stderr for a study of more than a few units; hidden when quiet or
    /// when stderr is not a terminal.
    fn progress(&self, study: &str, total: u64, units: usize) -> ProgressBar {
        if self.quiet || units <= 3 || !std::io::stderr().is_terminal() {
            return ProgressBar::hidden();
        }
        let bar = self.bars.add(ProgressBar::new(total));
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
