//! Running a scenario: the output folder, the thread pool, the studies in order (each handing
//! its work units to the [`Sink`]), the final `results.csv` in study order, the figures and
//! `summary.json`. This module only orchestrates; the studies are in [`crate::studies`].

use std::path::PathBuf;
use std::time::Instant;

use rayon::prelude::*;

use crate::RunnerError;
use crate::figures;
use crate::results::{ResultsFile, Row, csv_text, write_atomic};
use crate::scenario::Loaded;
use crate::shard::{Shard, ShardRecord};
use crate::sink::{Sink, since};
use crate::studies::{EnergyHistory, Output};
use crate::summary::{self, StudyWall};

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder (default: the scenario's, else `out/<name>`).
    pub out: Option<PathBuf>,
    /// Overwrite an existing output folder.
    pub force: bool,
    /// Continue an interrupted run in an existing output folder.
    pub resume: bool,
    /// No progress on stderr.
    pub quiet: bool,
    /// Worker threads (0: all cores; at most [`crate::limits::max_threads`]).
    pub threads: usize,
    /// Run beyond the limits on work (`crate::limits`).
    pub allow_large: bool,
    /// Compute only this shard's units, into `OUT/shards/I/` (`docs/cluster.md`).
    pub shard: Option<Shard>,
    /// The `--set` overrides as written (`PATH=VALUE`), recorded in a shard's `shard.json` so
    /// the merge can load the scenario as the shards did.
    pub overrides: Vec<String>,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Summary {
    /// The output folder.
    pub out: PathBuf,
    /// Files written (results, summary, records, figures).
    pub files: Vec<PathBuf>,
    /// Rows in `results.csv`.
    pub rows: usize,
    /// Wall time (s).
    pub wall_s: f64,
}

/// The output folder of a run: the option (a command-line path, relative to the working
/// directory), else the scenario's `outputs.dir` (a path in the scenario, relative to its
/// folder), else `out/<name>` in the working directory.
pub fn output_dir(loaded: &Loaded, options: &RunOptions) -> PathBuf {
    let base = loaded
        .context
        .file
        .parent()
        .unwrap_or(std::path::Path::new(""));
    options
        .out
        .clone()
        .or_else(|| {
            loaded
                .scenario
                .outputs
                .dir
                .as_ref()
                .map(|d| tidy(&base.join(d)))
        })
        .unwrap_or_else(|| PathBuf::from("out").join(&loaded.scenario.name))
}

/// A shard's record as it starts.
fn shard_record(loaded: &Loaded, options: &RunOptions, shard: Shard) -> ShardRecord {
    let file = &loaded.context.file;
    let now = crate::shard::now_s();
    ShardRecord {
        shard,
        scenario: std::fs::canonicalize(file).unwrap_or_else(|_| file.clone()),
        overrides: options.overrides.clone(),
        hash: crate::outdir::record(loaded)["hash"]
            .as_str()
            .unwrap_or_default()
            .to_string(),
        software: crate::shard::software(),
        complete: false,
        units: 0,
        started_s: now,
        updated_s: now,
    }
}

/// `a/b/../c` as `a/c`, lexically (no file system access): the folder a user reads in messages.
fn tidy(path: &std::path::Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            c => out.push(c),
        }
    }
    if out.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        out
    }
}

/// Runs every study of a scenario; see [`RunOptions`].
pub fn run(loaded: &Loaded, options: &RunOptions) -> Result<Summary, RunnerError> {
    let clock = Instant::now();
    let max = crate::limits::max_threads();
    if options.threads > max {
        return Err(RunnerError::Usage(format!(
            "--threads {} is more than {max} (four per core on this machine); 0 uses every core",
            options.threads
        )));
    }
    let estimate = crate::limits::estimate(loaded, options.allow_large)?;
    if let Some(w) = estimate.warning() {
        eprintln!("{w}");
    }
    let base = output_dir(loaded, options);
    let out = match options.shard {
        Some(shard) => shard.dir(&base),
        None => base,
    };
    if out.exists() && !options.force && !options.resume {
        return Err(RunnerError::OutputExists { path: out });
    }
    std::fs::create_dir_all(&out).map_err(|source| RunnerError::Io {
        path: out.clone(),
        source,
    })?;
    let _lock = crate::outdir::lock(&out)?;
    let results_path = out.join("results.csv");
    if options.resume && results_path.exists() {
        crate::outdir::check_resume(&out, loaded)?;
    }
    let record = crate::outdir::write_record(&out, loaded)?;
    let mut shard_record = options
        .shard
        .map(|shard| shard_record(loaded, options, shard));
    if let Some(r) = &shard_record {
        crate::shard::write_record(&out, r)?;
    }
    let sink = Sink::new(
        out.clone(),
        ResultsFile::open(&results_path, options.resume)?,
        options.quiet,
    )
    .with_plots(loaded.scenario.outputs.plots)
    .with_shard(options.shard);
    // A bed with poured pieces is written as it settled (with the placed grain), so that it can
    // be looked at (ParaView) or read back as a `Csv` piece: `bed_poured.csv`,
    // `bed_poured_spheres.vtp` (and `_walls.vtp` with walls).
    if !loaded.context.pours.is_empty() && options.shard.is_none_or(|s| s.index == 0) {
        sink.wrote(loaded.context.bed.export(out.join("bed_poured"))?);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads)
        .build()
        .map_err(|e| loaded.error("threads", e.to_string()))?;
    let mut rows: Vec<Row> = vec![];
    let mut energies: Vec<EnergyHistory> = vec![];
    let mut walls = vec![];
    pool.install(|| -> Result<(), RunnerError> {
        if sink.shard().is_some() {
            for study in &loaded.scenario.studies {
                // A shard does its share of the units and moves on; the merge does the rest.
                if study.spec().in_shards() {
                    match study.spec().run(&loaded.context, &sink) {
                        Ok(_) | Err(RunnerError::OutsideShard { .. }) => {}
                        Err(e) => return Err(e),
                    }
                }
                if let Some(r) = shard_record.as_mut() {
                    r.units = sink.units_done();
                    r.updated_s = crate::shard::now_s();
                    crate::shard::write_record(&out, r)?;
                }
            }
            return Ok(());
        }
        // The studies side by side on the pool, each spreading its units over it: a study of
        // few long units (a Run study is one) no longer leaves a core idle while it runs, and
        // the short studies fill the cores while the last long units of another finish
        // (docs/performance.md measures it). Studies never read each other's results, and each
        // unit's numbers are the same whichever thread runs it, so only the order in which rows
        // reach the log of results.csv changes; the final file keeps study order.
        let done: Vec<Result<(Output, f64), RunnerError>> = loaded
            .scenario
            .studies
            .par_iter()
            .with_max_len(1)
            .map(|study| {
                let t0 = Instant::now();
                let output = study.spec().run(&loaded.context, &sink)?;
                Ok((output, since(t0)))
            })
            .collect();
        // The first study's failure in scenario order, whichever failed first in time.
        for (study, result) in loaded.scenario.studies.iter().zip(done) {
            let (output, wall_s) = result?;
            walls.push(StudyWall {
                name: study.name().to_string(),
                rows: output.rows.len(),
                wall_s,
            });
            rows.extend(output.rows);
            energies.extend(output.energies);
        }
        Ok(())
    })?;
    if let Some(mut r) = shard_record {
        // A shard's results.csv stays the log of its rows; the merge orders them.
        r.complete = true;
        r.units = sink.units_done();
        r.updated_s = crate::shard::now_s();
        crate::shard::write_record(&out, &r)?;
        let mut files = vec![
            results_path.clone(),
            record,
            out.join(crate::shard::SHARD_FILE),
        ];
        files.extend(sink.files());
        return Ok(Summary {
            out,
            files,
            rows: sink.units_done(),
            wall_s: since(clock),
        });
    }
    // The final results file: every row in study order, whatever order the threads finished in.
    write_atomic(&results_path, csv_text(&rows).as_bytes())?;
    let mut files = vec![results_path, record];
    files.extend(sink.files());
    if loaded.scenario.outputs.plots {
        files.extend(figures::write_all(&out, &rows, &energies)?);
    }
    let wall_s = since(clock);
    files.push(summary::write(
        &out,
        loaded,
        &summary::Run {
            wall_s,
            threads: pool.current_num_threads(),
            studies: &walls,
            files: &files,
        },
    )?);
    Ok(Summary {
        out,
        files,
        rows: rows.len(),
        wall_s,
    })
}
