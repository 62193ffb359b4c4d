//! The experiment runner: RON scenarios (materials, law, bed, forcing, run control, studies,
//! outputs), the studies on the DEM and the exact rolling model, parallel runs with resumable
//! outputs, the paper's figures, and the `entrain` command line.
//!
//! The layers, lowest first: [`level`] and [`units`] (the shared vocabulary and the
//! normalisation), [`context`] (a scenario's resolved physics), [`results`] (typed rows and
//! `results.csv`), [`response`], [`dem`] and [`search`] (three models answering "given this
//! pulse, what happened?" and the one threshold search over them), [`sink`] (parallel work
//! units with resume), [`studies`] (one module per study), [`scenario`] (reading and checking a
//! scenario), [`figures`] and [`summary`] (outputs across studies), [`run`] (orchestration) and
//! [`cli`]. `docs/architecture.md` walks through them.
//!
//! ```no_run
//! use entrain_runner::{run::{RunOptions, run}, scenario::load};
//!
//! let loaded = load(std::path::Path::new("scenarios/paper.ron"))?;   // validated, nothing run
//! let options = RunOptions { force: true, quiet: true, ..RunOptions::default() };
//! let summary = run(&loaded, &options)?;
//! println!("{} rows in {}", summary.rows, summary.out.display());
//! # Ok::<(), entrain_runner::RunnerError>(())
//! ```

pub mod cli;
pub mod context;
pub mod dem;
pub mod figures;
pub mod lanes;
pub mod level;
pub mod limits;
pub mod outdir;
pub mod poured;
pub mod records;
pub mod response;
pub mod results;
pub mod run;
pub mod scenario;
pub mod search;
pub mod shard;
pub mod sink;
pub mod slurm;
pub mod studies;
pub mod summary;
pub mod units;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Asks every run of this process to stop at the next unit of work (the command line calls it
/// on SIGINT and SIGTERM): units under way finish and are written, the others are left for
/// `--resume`, and the run returns [`RunnerError::Interrupted`].
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Whether [`interrupt`] was called.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Withdraws an [`interrupt`], so that the next run starts: for a host that outlives an
/// interrupted run (the Python package after a Ctrl-C), where the command line simply exits.
pub fn clear_interrupt() {
    INTERRUPTED.store(false, Ordering::SeqCst);
}

/// Why a scenario could not be read or run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunnerError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The scenario is not valid: file, line:column when known, field, and what is wrong.
    #[error("{file}{}: {field}: {message}", location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
    Scenario {
        /// The scenario file.
        file: String,
        /// Line and column.
        location: Option<(usize, usize)>,
        /// The field path.
        field: String,
        /// What is wrong, with the valid range.
        message: String,
    },
    /// A record file (CSV) that cannot be used: the file, its line and column, what is wrong.
    #[error("{}:{line}: {column}: {message}", file.display())]
    Record {
        /// The file.
        file: PathBuf,
        /// 1-based line (the header is line 1; 0 when the file cannot be read).
        line: usize,
        /// The column.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A run cannot be resumed from what is in its output folder.
    #[error("{}: cannot resume: {message}", path.display())]
    Resume {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Another run holds the output folder's lock.
    #[error(
        "{} is being written by another entrain run (process {pid}); wait for it, or if that run is gone remove {}",
        path.display(),
        path.join(crate::outdir::LOCK).display()
    )]
    Locked {
        /// The folder.
        path: PathBuf,
        /// The process holding it.
        pid: u32,
    },
    /// The run was interrupted (SIGINT, SIGTERM); the rows done are in `results.csv`.
    #[error("interrupted; the rows done are in results.csv: continue with --resume")]
    Interrupted,
    /// A sharded run's study stopped after its shard's units (`run --shard`): not a failure;
    /// the run goes on to the next study, and the merge does the rest.
    #[error("study {study}: shard {shard}'s units are done; the rest is the merge's")]
    OutsideShard {
        /// The study.
        study: String,
        /// The shard.
        shard: crate::shard::Shard,
    },
    /// The output folder exists and `--force`/`--resume` was not given.
    #[error("{} exists; pass --force to overwrite or --resume to continue", path.display())]
    OutputExists {
        /// The folder.
        path: PathBuf,
    },
    /// The bed could not be built.
    #[error(transparent)]
    Bed(#[from] entrain_bed::BedError),
    /// The analytic model refused an input.
    #[error(transparent)]
    Pivot(#[from] entrain_pivot::PivotError),
    /// A simulation failed (unstable, or a step refused).
    #[error(transparent)]
    Dem(#[from] entrain_dem::DemError),
    /// A contact law could not be built.
    #[error(transparent)]
    Contact(#[from] entrain_contact::ContactError),
    /// A plot could not be written.
    #[error(transparent)]
    Plot(#[from] entrain_plot::PlotError),
    /// A command-line option out of its range.
    #[error("{0}")]
    Usage(String),
    /// A model was asked for something it does not answer.
    #[error("{0}")]
    Unsupported(String),
}
