//! Where studies put their results: the output folder, `results.csv` (appended and flushed row
//! by row, read back on resume) and the list of files written. [`Sink::units`] runs a study's
//! independent work units in parallel on the run's thread pool, skipping those already on disk.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::RunnerError;
use crate::results::{Id, Measured, ResultsFile, Row};

/// The outputs of one run.
#[derive(Debug)]
pub struct Sink {
    results: Mutex<ResultsFile>,
    out: PathBuf,
    quiet: bool,
    files: Mutex<Vec<PathBuf>>,
}

impl Sink {
    /// Outputs into `out`, with `results.csv` opened (resumed or started).
    pub fn new(out: PathBuf, results: ResultsFile, quiet: bool) -> Self {
        Self {
            results: Mutex::new(results),
            out,
            quiet,
            files: Mutex::new(vec![]),
        }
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
    /// as it is done.
    pub fn units<U: Sync>(
        &self,
        study: &str,
        units: &[U],
        id: impl Fn(&U) -> Id + Sync,
        compute: impl Fn(&U) -> Result<Measured, RunnerError> + Sync,
    ) -> Result<Vec<Row>, RunnerError> {
        let progress = Progress::new(study, units.len(), self.quiet);
        units
            .par_iter()
            .map(|u| {
                let id = id(u);
                let stored = self
                    .results
                    .lock()
                    .expect("not poisoned")
                    .find(&id.study, &id.key)
                    .cloned();
                let row = match stored {
                    Some(s) => s.row(id),
                    None => {
                        let row = Row { id, m: compute(u)? };
                        self.append(&row)?;
                        row
                    }
                };
                progress.tick();
                Ok(row)
            })
            .collect()
    }
}

/// Progress on stderr for studies of more than a few units: done/total and an ETA; silent when
/// stderr is not a terminal or when asked.
struct Progress {
    name: String,
    total: usize,
    done: AtomicUsize,
    start: Instant,
    show: bool,
}

impl Progress {
    fn new(name: &str, total: usize, quiet: bool) -> Self {
        Self {
            name: name.into(),
            total,
            done: AtomicUsize::new(0),
            start: Instant::now(),
            show: !quiet && total > 3 && std::io::stderr().is_terminal(),
        }
    }

    fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if self.show {
            let el = self.start.elapsed().as_secs_f64();
            let eta = el / done as f64 * (self.total - done) as f64;
            eprint!(
                "\r{}: {done}/{} ({:.0} %), {el:.1} s, ETA {eta:.1} s   ",
                self.name,
                self.total,
                100.0 * done as f64 / self.total as f64
            );
            if done == self.total {
                eprintln!();
            }
        }
    }
}

/// Elapsed seconds since `t`.
pub fn since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}
