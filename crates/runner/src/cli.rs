//! The `entrain` command line: `run` and `check` a scenario, `completions` for a shell, the
//! `man` page. Exit codes: 0 done, 1 a run failed, 2 bad input (arguments, scenario, an output
//! folder that exists), 130 interrupted.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

use crate::RunnerError;
use crate::run::{RunOptions, run};
use crate::scenario::{Loaded, Override, load_with};

/// The version line: the package version and the commit it was built from.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("ENTRAIN_COMMIT"),
    ")"
);

/// What `--help` says after the commands.
const AFTER_HELP: &str = "\
Exit codes: 0 done; 1 a run failed (a simulation went unstable, a file could not be written);
2 bad input (arguments, a scenario, law or bed file, an output folder that exists or is held by
another run, a resume against another scenario); 130 interrupted (continue with --resume).

Paths written in a scenario are relative to the scenario's folder; paths given on the command
line are relative to the working directory. See docs/scenarios.md and docs/tutorial.md.";

/// entrain: how a coarse grain is knocked out of its resting pocket by a short, strong push.
///
/// Runs the impulse criterion of Valyrakis, Diplas & Dancey on a scenario: the rolling-pivot
/// theory's force–duration thresholds, the virtual electromagnet experiment, and a
/// discrete-element simulation of one grain on a fixed bed, with their figures.
#[derive(Debug, Parser)]
#[command(name = "entrain", version = VERSION, about, long_about, after_help = AFTER_HELP)]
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
        /// Set a scenario value, PATH=VALUE in RON, e.g. `control.step=Auto(safety: 0.5)` or
        /// `studies[1].tolerance=1e-4` (repeatable; applied in order).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<Override>,
        /// Run even when the estimated work is beyond the limits (docs/scenarios.md, Limits).
        #[arg(long)]
        allow_large: bool,
    },
    /// Check a scenario (law, bed, placement, every study) and print its physics, without
    /// running it.
    Check {
        /// The scenario file (RON).
        file: PathBuf,
        /// Set a scenario value, as for `run`.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<Override>,
        /// Accept work beyond the limits, as for `run`.
        #[arg(long)]
        allow_large: bool,
    },
    /// Print a completion script for a shell (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Write the man pages (entrain.1 and one per command) into a folder.
    Man {
        /// The folder (created if missing).
        #[arg(default_value = ".")]
        dir: PathBuf,
    },
}

/// The exit code for bad input.
const BAD_INPUT: u8 = 2;
/// The exit code of a run stopped by SIGINT or SIGTERM (128 + SIGINT, the shells' convention).
const INTERRUPTED: u8 = 130;

/// Errors a run gives before it starts, about what it was asked: bad input.
fn bad_input(e: &RunnerError) -> bool {
    matches!(
        e,
        RunnerError::OutputExists { .. }
            | RunnerError::Locked { .. }
            | RunnerError::Resume { .. }
            | RunnerError::Scenario { .. }
            | RunnerError::Usage(_)
    )
}

/// SIGINT and SIGTERM stop a run between units of work (the rows done are kept); a second one
/// stops the process at once.
fn on_signals() {
    let _ = ctrlc::set_handler(|| {
        if crate::interrupted() {
            std::process::exit(i32::from(INTERRUPTED));
        }
        crate::interrupt();
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            b"\ninterrupting: finishing the units under way (again to stop at once)\n",
        );
    });
}

/// Runs the command line.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check {
            file,
            set,
            allow_large,
        } => match load_with(&file, &set) {
            Ok(l) => match describe(&l, allow_large) {
                Ok(text) => {
                    say(&text);
                    ExitCode::SUCCESS
                }
                Err(e) => fail(&e, BAD_INPUT),
            },
            Err(e) => fail(&e, BAD_INPUT),
        },
        Command::Run {
            file,
            out,
            threads,
            force,
            resume,
            quiet,
            set,
            allow_large,
        } => {
            on_signals();
            let loaded = match load_with(&file, &set) {
                Ok(l) => l,
                Err(e) => return fail(&e, BAD_INPUT),
            };
            let options = RunOptions {
                out,
                force,
                resume,
                quiet,
                threads,
                allow_large,
            };
            match run(&loaded, &options) {
                Ok(s) => {
                    let mut text = format!(
                        "{}: {} rows in {:.2} s; {} files in {}\n",
                        loaded.scenario.name,
                        s.rows,
                        s.wall_s,
                        s.files.len(),
                        s.out.display()
                    );
                    for f in &s.files {
                        text.push_str(&format!("  {}\n", f.display()));
                    }
                    say(&text);
                    ExitCode::SUCCESS
                }
                Err(e @ RunnerError::Interrupted) => fail(&e, INTERRUPTED),
                Err(e) if bad_input(&e) => fail(&e, BAD_INPUT),
                Err(e) => fail(&e, 1),
            }
        }
        Command::Completions { shell } => {
            clap_complete::generate(
                shell,
                &mut Cli::command(),
                "entrain",
                &mut std::io::stdout(),
            );
            ExitCode::SUCCESS
        }
        Command::Man { dir } => match man_pages(&dir) {
            Ok(files) => {
                for f in files {
                    println!("{}", f.display());
                }
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e, 1),
        },
    }
}

/// Writes to stdout; a reader that has gone (`entrain run … | head`) is no error of ours.
fn say(text: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}

fn fail(e: &RunnerError, code: u8) -> ExitCode {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "error: {e}");
    ExitCode::from(code)
}

/// Writes `entrain.1` and `entrain-<command>.1` into `dir`.
pub fn man_pages(dir: &Path) -> Result<Vec<PathBuf>, RunnerError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunnerError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let cmd = Cli::command();
    let mut pages = vec![("entrain".to_string(), cmd.clone())];
    for sub in cmd.get_subcommands() {
        pages.push((format!("entrain-{}", sub.get_name()), sub.clone()));
    }
    let mut files = vec![];
    for (name, page) in pages {
        let mut text = vec![];
        clap_mangen::Man::new(page.name(name.clone()))
            .render(&mut text)
            .map_err(io(dir))?;
        let path = dir.join(format!("{name}.1"));
        crate::results::write_atomic(&path, &text)?;
        files.push(path);
    }
    Ok(files)
}

/// What `check` prints: the scenario's physics as a run would use it, and its work.
pub fn describe(l: &Loaded, allow_large: bool) -> Result<String, RunnerError> {
    use std::fmt::Write as _;
    let c = &l.context;
    let (p, u, pl) = (&c.pivot, &c.units, c.placement());
    let estimate = crate::limits::estimate(l, allow_large)?;
    let step = match c.step {
        Some(s) => s,
        None => crate::dem::step_info(c)?,
    };
    let mut t = String::new();
    let _ = writeln!(t, "{}: valid", c.file.display());
    let law = ron::to_string(&c.law).unwrap_or_default();
    let _ = writeln!(t, "  law       {}: {law}", c.law.name());
    let diameters = diameters(c.bed.fixed.radii());
    let _ = writeln!(
        t,
        "  bed       {} fixed spheres ({diameters}), {} mobile, {} walls, {} pockets",
        c.bed.fixed.len(),
        c.bed.mobile.len(),
        c.bed.walls.len(),
        c.bed.pockets.len()
    );
    let _ = writeln!(
        t,
        "  grain     d = {:e} m, {} kg/m³, m = {:.4e} kg, in pocket {} on fixed spheres {:?}",
        pl.grain_diameter(),
        c.density,
        p.mass,
        pl.pocket_index,
        pl.pocket.supports
    );
    let _ = writeln!(
        t,
        "  pocket    θ0 = {:.4}°, R = {:.4e} m, m_mod = {:.4e} kg = {:.4} m, static threshold F/W = {:.4}",
        p.theta0.to_degrees(),
        p.path_radius,
        p.modified_mass,
        p.modified_mass / p.mass,
        p.static_threshold()
    );
    let f = pl.flow.normalize_or_zero();
    let _ = writeln!(
        t,
        "  flow      along ({:.4}, {:.4}, {:.4}): the pushes' direction and a record's streamwise axis",
        f.x, f.y, f.z
    );
    let _ = writeln!(
        t,
        "  scales    W = m g = {:.4e} N, t_ff = √(2d/g) = {:.4} ms, m g d = {:.4e} J",
        u.weight,
        1e3 * u.t_ff,
        u.energy
    );
    let _ = writeln!(
        t,
        "  DEM step  {:.4e} s = {:.3} of the stability limit {:.4e} s ({} mode, {} contacts), {:?}",
        step.dt,
        step.dt / step.limit.dt,
        step.limit.dt,
        step.limit.mode,
        step.limit.contacts,
        c.control.scheme
    );
    let _ = writeln!(
        t,
        "  studies   {}: {}",
        l.scenario.studies.len(),
        estimate.total.describe()
    );
    for (s, (_, plan)) in l.scenario.studies.iter().zip(&estimate.studies) {
        let _ = writeln!(
            t,
            "    {} ({}): {}",
            s.name(),
            s.kind_name(),
            plan.describe()
        );
    }
    if let Some(w) = estimate.warning() {
        let _ = writeln!(t, "{w}");
    }
    Ok(t)
}

/// The distinct diameters of a set of radii, or their range when there are many.
fn diameters(radii: &[f64]) -> String {
    let mut d: Vec<f64> = radii.iter().map(|r| 2.0 * r).collect();
    d.sort_by(f64::total_cmp);
    d.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    match d.as_slice() {
        [] => "none".into(),
        [one] => format!("d = {one:e} m"),
        many if many.len() <= 4 => format!(
            "d = {} m",
            many.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        many => format!("d = {:e} … {:e} m", many[0], many[many.len() - 1]),
    }
}
