//! What a scenario may ask for, and the estimate of its work that `check` shows and `run`
//! refuses beyond (documented in `docs/scenarios.md`, "Limits"): an absurd value — a pulse of
//! 1e308 t_ff, a step of 1e-300 of the limit, a thousand million cells — is refused with its
//! estimate before anything runs, instead of running without end or aborting on an allocation.
//! `--allow-large` lifts the limits on work (not the ranges of physical values).

use crate::RunnerError;
use crate::context::Context;

/// Largest force F/W a study may ask for: far beyond any flow (a grain hit by a saltating one
/// sees ~10³ W), and below where the rolling model's step control degenerates.
pub const MAX_F_OVER_W: f64 = 1e6;
/// Range of a mobility level λ (and of a level's theory λ).
pub const LAMBDA_RANGE: (f64, f64) = (1e-6, 1e3);
/// Range of gravity (m/s²): from a small asteroid's to a centrifuge's.
pub const GRAVITY_RANGE: (f64, f64) = (1e-3, 1e3);
/// Range of the grain density (kg/m³): from a foam's to beyond osmium's.
pub const DENSITY_RANGE: (f64, f64) = (1.0, 1e5);
/// Most work units (rows) of one study.
pub const MAX_UNITS: f64 = 1e6;
/// Most steps of one DEM run (the bound: the pulse and the longest wait after it, over the
/// step): about three minutes at 100 ns a step.
pub const MAX_RUN_STEPS: f64 = 2e9;
/// Most DEM steps of a whole scenario, estimated: about six hours at 100 ns a step.
pub const MAX_TOTAL_STEPS: f64 = 2e11;
/// Most files a scenario may write; a warning from [`WARN_FILES`].
pub const MAX_FILES: f64 = 1e5;
/// Files from which `check` and `run` warn.
pub const WARN_FILES: f64 = 2e3;

/// The most worker threads: four per core (at least 8); more only slow a run down.
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (4 * cores).max(8)
}

/// An estimate of a study's work.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Plan {
    /// Work units (rows).
    pub units: f64,
    /// DEM runs, about (a threshold search takes about ten).
    pub dem_runs: f64,
    /// DEM steps, about (each run's bound; most runs stop earlier).
    pub dem_steps: f64,
    /// Steps of the study's longest DEM run, at most.
    pub longest_run: f64,
    /// Files besides `results.csv` and `summary.json`.
    pub files: f64,
}

impl std::ops::Add for Plan {
    type Output = Plan;

    /// The sum of two plans (the longest run: the longer).
    fn add(self, other: Plan) -> Plan {
        Plan {
            units: self.units + other.units,
            dem_runs: self.dem_runs + other.dem_runs,
            dem_steps: self.dem_steps + other.dem_steps,
            longest_run: self.longest_run.max(other.longest_run),
            files: self.files + other.files,
        }
    }
}

impl Plan {
    /// One line for `check`: units, DEM runs and steps with a time at 100 ns a step, files.
    pub fn describe(&self) -> String {
        let plural = |n: f64, one: &str, many: &str| {
            format!("{} {}", count(n), if n == 1.0 { one } else { many })
        };
        let mut t = plural(self.units, "unit", "units");
        if self.dem_runs > 0.0 {
            t.push_str(&format!(
                ", ~{}, ≤ {} steps (~{} at 100 ns a step)",
                plural(self.dem_runs, "DEM run", "DEM runs"),
                count(self.dem_steps),
                duration(self.dem_steps * 1e-7)
            ));
        }
        if self.files > 0.0 {
            t.push_str(&format!(", {}", plural(self.files, "file", "files")));
        }
        t
    }
}

/// A number as a user wrote it, in exponent form when it is very large or small.
pub fn short(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn count(x: f64) -> String {
    if x < 1e4 {
        format!("{x:.0}")
    } else {
        format!("{x:.2e}")
    }
}

fn duration(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.1} s"),
        s if s < 7200.0 => format!("{:.0} min", s / 60.0),
        s if s < 3.6e6 => format!("{:.1} h", s / 3600.0),
        s => format!("{:.1e} h", s / 3600.0),
    }
}

/// Refuses a study's plan beyond the limits (with the estimate), unless `allow_large`.
pub fn check_study(
    ctx: &Context,
    field: &str,
    plan: &Plan,
    allow_large: bool,
) -> Result<(), RunnerError> {
    let refuse = |what: String| {
        Err(ctx.error(
            field,
            format!(
                "{what}; the estimate: {} (pass --allow-large to run it anyway)",
                plan.describe()
            ),
        ))
    };
    if !plan.units.is_finite() || plan.units > MAX_UNITS {
        return refuse(format!("more than {MAX_UNITS:e} units"));
    }
    if allow_large {
        return Ok(());
    }
    if !plan.longest_run.is_finite() || plan.longest_run > MAX_RUN_STEPS {
        return refuse(format!(
            "a DEM run of up to {} steps, more than the {MAX_RUN_STEPS:e} a run may take (a pulse or a wait in t_ff too long for the step, or a step too small)",
            count(plan.longest_run)
        ));
    }
    if !plan.files.is_finite() || plan.files > MAX_FILES {
        return refuse(format!("more than {MAX_FILES:e} files"));
    }
    Ok(())
}

/// Refuses a scenario's total beyond the limits, unless `allow_large`.
pub fn check_total(ctx: &Context, plan: &Plan, allow_large: bool) -> Result<(), RunnerError> {
    if allow_large {
        return Ok(());
    }
    if !plan.dem_steps.is_finite() || plan.dem_steps > MAX_TOTAL_STEPS {
        return Err(ctx.error(
            "studies",
            format!(
                "the studies ask for ~{} DEM steps in all, more than {MAX_TOTAL_STEPS:e}; the estimate: {} (pass --allow-large to run it anyway)",
                count(plan.dem_steps),
                plan.describe()
            ),
        ));
    }
    Ok(())
}

/// The plans of a scenario's studies and their total (with the run's own files: results,
/// summary and up to a dozen figures), each checked against the limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Each study's name and plan, in order.
    pub studies: Vec<(String, Plan)>,
    /// The whole scenario.
    pub total: Plan,
}

impl Estimate {
    /// A warning to print, if the scenario writes many files.
    pub fn warning(&self) -> Option<String> {
        (self.total.files > WARN_FILES).then(|| {
            format!(
                "warning: this scenario writes about {} files (a Run with vtk and a small sample_tff?)",
                count(self.total.files)
            )
        })
    }
}

/// Estimates and checks the work of every study of `loaded` (see [`Estimate`]).
pub fn estimate(
    loaded: &crate::scenario::Loaded,
    allow_large: bool,
) -> Result<Estimate, RunnerError> {
    let ctx = &loaded.context;
    let mut studies = vec![];
    let mut total = Plan {
        files: 14.0,
        ..Plan::default()
    };
    for (i, s) in loaded.scenario.studies.iter().enumerate() {
        let plan = s.spec().plan(ctx);
        check_study(ctx, &format!("studies[{i}]"), &plan, allow_large)?;
        total = total + plan;
        studies.push((s.name().to_string(), plan));
    }
    check_total(ctx, &total, allow_large)?;
    if !allow_large && (!total.files.is_finite() || total.files > MAX_FILES) {
        return Err(ctx.error(
            "studies",
            format!(
                "the studies write ~{} files in all, more than {MAX_FILES:e} (pass --allow-large to run it anyway)",
                count(total.files)
            ),
        ));
    }
    Ok(Estimate { studies, total })
}
