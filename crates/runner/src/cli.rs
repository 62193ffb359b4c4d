//! The `entrain` command line: `entrain run FILE`, `entrain check FILE`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::run::{RunOptions, run};
use crate::scenario::load;

/// Impulse-driven entrainment of coarse grains: run or check a RON scenario.
#[derive(Debug, Parser)]
#[command(name = "entrain", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run every study of a scenario and write results, records and figures.
    Run {
        /// The scenario file (RON).
        file: PathBuf,
        /// Output folder (default: the scenario's `outputs.dir`, else `out/<name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads for independent runs (0: all cores); results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Overwrite an existing output folder.
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        /// Continue an interrupted run: rows already in results.csv are kept, not recomputed.
        #[arg(long)]
        resume: bool,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// Parse and validate a scenario (law, bed, placement, studies) without running it.
    Check {
        /// The scenario file (RON).
        file: PathBuf,
    },
}

/// Runs the command line; the exit code is 0 on success, 1 on error (message on stderr), 2 on
/// bad arguments.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { file } => match load(&file) {
            Ok(l) => {
                let c = &l.context;
                let placement = c.placement();
                println!(
                    "{}: valid — law {}, {} fixed spheres, grain {} m in pocket {}, {} studies",
                    file.display(),
                    c.law.name(),
                    c.bed.fixed.len(),
                    placement.grain_diameter(),
                    placement.pocket_index,
                    l.scenario.studies.len()
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Run {
            file,
            out,
            threads,
            force,
            resume,
            quiet,
        } => {
            let loaded = match load(&file) {
                Ok(l) => l,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let options = RunOptions {
                out,
                force,
                resume,
                quiet,
                threads,
            };
            match run(&loaded, &options) {
                Ok(s) => {
                    println!(
                        "{}: {} rows in {:.2} s; results, records and figures in {}",
                        loaded.scenario.name,
                        s.rows,
                        s.wall_s,
                        s.out.display()
                    );
                    for f in s.files.iter().filter(|f| {
                        f.extension()
                            .is_some_and(|e| e == "png" || e == "csv" || e == "json")
                            && !f.starts_with(s.out.join("runs"))
                    }) {
                        println!("  {}", f.display());
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}
