//! Performance tracking: records, for the current commit, the instruction counts of the DEM step
//! (callgrind: deterministic on one machine and toolchain) and the criterion medians of the step
//! and settle benchmarks into `benches/history.csv` (one row per commit and benchmark), prints
//! the change against each benchmark's previous row, and redraws the history figure. CI checks
//! the one-grain step's count against the last recorded one with `benches/check_step_count.sh`
//! (the same count, in the shell, so CI need not build this binary's dependencies).
//!
//! ```text
//! cargo run --release -p entrain-benches --bin track -- record [note]   # counts + medians, a row each
//! cargo run --release -p entrain-benches --bin track -- counts [note]   # counts only (no criterion)
//! cargo run --release -p entrain-benches --bin track -- peek            # counts, printed, no row written
//! cargo run --release -p entrain-benches --bin track -- runs [record [note]]  # a run over the bare step
//! cargo run --release -p entrain-benches --bin track -- table           # the history as markdown
//! cargo run --release -p entrain-benches --bin track -- plot            # docs/figures/perf_history.*
//! ```
//!
//! Needs `valgrind` for the counts (Debian: `apt-get install -y valgrind`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use entrain::plot::{Axis, Figure, LegendPosition, Series};

// CI (`benches/check_step_count.sh`) fails when the one-grain step's count grows by more than
// 3 % over the last recorded: more than any change of the code around the step has cost so far
// (+0.25 % for the split into stage modules), less than a real regression of its kernel (a lost
// inlining, an extra square root per contact: +5 % or more).
/// Steps of the one-grain example counted: enough that the per-step count is stable to one
/// instruction (the fixed costs are subtracted with a run of no steps), few enough that CI's
/// two callgrind runs take seconds.
const POCKET_STEPS: u64 = 20_000;
/// Steps of the settling scene counted (10⁴ grains falling, the first steps of `dem_settle`'s
/// scene): a many-grain regression signal in under a minute of callgrind.
const SETTLE_STEPS: u64 = 10;
const SETTLE_GRAINS: u64 = 10_000;

/// The history file, next to this source.
fn history_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("history.csv")
}

/// The repository's root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("benches/ is in the repository")
        .to_path_buf()
}

/// Where the counted examples are built: this repository's, or (`TRACK_ROOT`) another copy's,
/// to count an older commit built elsewhere (give its id as `TRACK_COMMIT=id,date`).
fn examples_root() -> PathBuf {
    std::env::var_os("TRACK_ROOT").map_or_else(root, PathBuf::from)
}

/// One row: a benchmark's figures at a commit.
#[derive(Debug, Clone)]
struct Row {
    commit: String,
    date: String,
    benchmark: String,
    /// Instructions per step (per particle-step for many grains), when counted.
    instructions: Option<f64>,
    /// Criterion's median (ns per iteration), when measured.
    median_ns: Option<f64>,
    note: String,
}

const HEADER: &str = "commit,date,benchmark,instructions_per_step,median_ns,note";

fn read_history() -> Vec<Row> {
    let Ok(text) = std::fs::read_to_string(history_path()) else {
        return vec![];
    };
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.splitn(6, ',').collect();
            let num = |s: &str| s.parse::<f64>().ok();
            Row {
                commit: f[0].into(),
                date: f.get(1).copied().unwrap_or("").into(),
                benchmark: f.get(2).copied().unwrap_or("").into(),
                instructions: f.get(3).and_then(|s| num(s)),
                median_ns: f.get(4).and_then(|s| num(s)),
                note: f.get(5).copied().unwrap_or("").into(),
            }
        })
        .collect()
}

fn append(rows: &[Row]) {
    let path = history_path();
    let mut text = std::fs::read_to_string(&path).unwrap_or_else(|_| format!("{HEADER}\n"));
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.1}"));
    for r in rows {
        text.push_str(&format!(
            "{},{},{},{},{},{}\n",
            r.commit,
            r.date,
            r.benchmark,
            opt(r.instructions),
            opt(r.median_ns),
            r.note.replace(['\n', ','], ";")
        ));
    }
    std::fs::write(&path, text).expect("history.csv is writable");
}

/// Runs a command in the repository's root, failing loudly.
fn run(cmd: &mut Command) -> String {
    if cmd.get_current_dir().is_none() {
        cmd.current_dir(root());
    }
    let out = cmd.output().expect("command runs");
    if !out.status.success() {
        panic!(
            "{cmd:?} failed:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr)
}

/// The commit and its date; a worktree with changes to tracked files is marked `-dirty`.
fn commit() -> (String, String) {
    if let Ok(given) = std::env::var("TRACK_COMMIT")
        && let Some((hash, date)) = given.split_once(',')
    {
        return (hash.into(), date.into());
    }
    let hash = run(Command::new("git").args(["rev-parse", "--short", "HEAD"]));
    let date = run(Command::new("git").args(["log", "-1", "--format=%cs"]));
    let dirty = !run(Command::new("git").args(["status", "--porcelain", "--untracked-files=no"]))
        .trim()
        .is_empty();
    let mut hash = hash.trim().to_string();
    if dirty {
        hash.push_str("-dirty");
    }
    (hash, date.trim().into())
}

/// Instructions callgrind collects for an example with these arguments.
fn collected(example: &str, args: &[String]) -> f64 {
    let bin = examples_root()
        .join("target/release/examples")
        .join(example);
    let out = run(Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(&bin)
        .args(args)
        .env("RAYON_NUM_THREADS", "1"));
    out.lines()
        .find_map(|l| l.split("Collected :").nth(1))
        .and_then(|s| s.trim().parse().ok())
        .expect("callgrind reports what it collected")
}

/// Instructions per unit of work: (count with `n` steps − count with none) / (n × per).
fn per_step(example: &str, steps: u64, extra: &[&str], per: f64) -> f64 {
    let args = |n: u64| {
        std::iter::once(n.to_string())
            .chain(extra.iter().map(|s| s.to_string()))
            .collect::<Vec<_>>()
    };
    (collected(example, &args(steps)) - collected(example, &args(0))) / (steps as f64 * per)
}

/// The examples the counts run, built once.
fn build_examples() {
    run(Command::new("cargo").current_dir(examples_root()).args([
        "build",
        "--release",
        "-p",
        "entrain-dem",
        "--example",
        "pocket_steps",
        "--example",
        "settle_steps",
        "--example",
        "lane_steps",
    ]));
}

/// The counted benchmarks: (name, instructions per step).
fn counts(settle: bool) -> Vec<(String, f64)> {
    build_examples();
    let mut out = vec![
        (
            "dem_step_one_grain/10000_fixed".to_string(),
            per_step("pocket_steps", POCKET_STEPS, &[], 1.0),
        ),
        (
            "dem_step_one_grain/10000_fixed_no_energy".to_string(),
            per_step("pocket_steps", POCKET_STEPS, &["quiet"], 1.0),
        ),
    ];
    // A pushed grain (`lane_steps`, the scene of `dem_step_lanes`) alone and in lanes, per
    // grain-step: the lanes are the path a threshold search's trials take.
    for (mode, lanes) in [("alone", 1.0), ("lanes4", 4.0), ("lanes8", 8.0)] {
        let name = match mode {
            "alone" => "dem_step_lanes/10000_fixed_alone".to_string(),
            _ => format!("dem_step_lanes/10000_fixed_{lanes}_lanes"),
        };
        out.push((name, per_step("lane_steps", POCKET_STEPS, &[mode], lanes)));
    }
    if settle {
        let n = SETTLE_GRAINS.to_string();
        out.push((
            "dem_settle_10k/1_threads_10_steps".to_string(),
            per_step(
                "settle_steps",
                SETTLE_STEPS,
                &[n.as_str()],
                SETTLE_GRAINS as f64,
            ),
        ));
    }
    out
}

/// Criterion's median (ns) of every benchmark of `bench` it wrote estimates for, per element
/// where the benchmark gives a throughput in elements (the lanes' grain-steps).
fn medians(bench: &str, groups: &[&str]) -> BTreeMap<String, f64> {
    run(Command::new("cargo").args([
        "bench",
        "-p",
        "entrain-benches",
        "--bench",
        bench,
        "--",
        "--warm-up-time",
        "1",
        "--measurement-time",
        "3",
    ]));
    let mut out = BTreeMap::new();
    for group in groups {
        out.extend(group_medians(group));
    }
    out
}

/// [`medians`] of one group, from criterion's files.
fn group_medians(group: &str) -> BTreeMap<String, f64> {
    let dir = root().join("target/criterion").join(group);
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
        let estimates = entry.path().join("new/estimates.json");
        let Ok(text) = std::fs::read_to_string(&estimates) else {
            continue;
        };
        let json: serde_json::Value = serde_json::from_str(&text).expect("criterion's JSON");
        let per = std::fs::read_to_string(entry.path().join("new/benchmark.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|b| b["throughput"]["Elements"].as_f64())
            .unwrap_or(1.0);
        if let Some(m) = json["median"]["point_estimate"].as_f64().map(|m| m / per) {
            let name = entry.file_name().to_string_lossy().into_owned();
            out.insert(format!("{group}/{name}"), m);
        }
    }
    out
}

/// The previous row of each benchmark, for the changes.
fn previous(history: &[Row], benchmark: &str, counted: bool) -> Option<Row> {
    history
        .iter()
        .rev()
        .find(|r| {
            r.benchmark == benchmark
                && if counted {
                    r.instructions.is_some()
                } else {
                    r.median_ns.is_some()
                }
        })
        .cloned()
}

fn change(now: f64, before: Option<f64>) -> String {
    before.map_or("(first)".into(), |b| {
        format!("{:+.2} %", 100.0 * (now / b - 1.0))
    })
}

/// The counts (and with `with_medians` the criterion medians), each printed with its change
/// against the benchmark's last row; with `keep`, appended to the history as a row each and the
/// figure redrawn (`peek` looks without writing).
fn record(with_medians: bool, keep: bool, note: String) {
    let history = read_history();
    let (commit, date) = commit();
    let mut rows: BTreeMap<String, Row> = BTreeMap::new();
    let row = |name: &str| Row {
        commit: commit.clone(),
        date: date.clone(),
        benchmark: name.into(),
        instructions: None,
        median_ns: None,
        note: note.clone(),
    };
    for (name, n) in counts(true) {
        let before = previous(&history, &name, true).and_then(|r| r.instructions);
        println!(
            "{name}: {n:.1} instructions per step ({})",
            change(n, before)
        );
        rows.entry(name.clone())
            .or_insert_with(|| row(&name))
            .instructions = Some(n);
    }
    if with_medians {
        let mut all = medians("dem_step", &["dem_step_one_grain", "dem_step_lanes"]);
        all.extend(medians("dem_settle", &["dem_settle_10k"]));
        // The counted benchmarks' medians, and the settling scene's on two threads; the step
        // at other bed sizes is in `docs/performance.md`, not in the history.
        let counted: Vec<String> = rows.keys().cloned().collect();
        let kept = |name: &str| {
            counted.iter().any(|c| c == name) || name == "dem_settle_10k/2_threads_10_steps"
        };
        for (name, m) in all.into_iter().filter(|(n, _)| kept(n)) {
            let before = previous(&history, &name, false).and_then(|r| r.median_ns);
            println!("{name}: median {m:.1} ns ({})", change(m, before));
            rows.entry(name.clone())
                .or_insert_with(|| row(&name))
                .median_ns = Some(m);
        }
    }
    if keep {
        append(&rows.into_values().collect::<Vec<_>>());
        plot();
    }
}

/// The history as a markdown table: a row per commit, a column per benchmark.
fn table() {
    let history = read_history();
    let mut commits: Vec<(String, String, String)> = vec![];
    let mut cells: BTreeMap<(String, String), String> = BTreeMap::new();
    let mut names: Vec<String> = vec![];
    for r in &history {
        if !commits.iter().any(|c| c.0 == r.commit) {
            commits.push((r.commit.clone(), r.date.clone(), r.note.clone()));
        }
        if !names.contains(&r.benchmark) {
            names.push(r.benchmark.clone());
        }
        let cell = match (r.instructions, r.median_ns) {
            (Some(i), Some(m)) => format!("{i:.0} / {m:.1}"),
            (Some(i), None) => format!("{i:.0} / –"),
            (None, Some(m)) => format!("– / {m:.1}"),
            (None, None) => "–".into(),
        };
        cells.insert((r.commit.clone(), r.benchmark.clone()), cell);
    }
    println!("| commit | date | {} | note |", names.join(" | "));
    println!("|---|---|{}---|", "---|".repeat(names.len()));
    for (c, d, note) in &commits {
        let row: Vec<String> = names
            .iter()
            .map(|n| {
                cells
                    .get(&(c.clone(), n.clone()))
                    .cloned()
                    .unwrap_or("–".into())
            })
            .collect();
        println!("| {c} | {d} | {} | {note} |", row.join(" | "));
    }
}

/// The history figure: instructions per step of each counted benchmark, by commit, in order.
fn plot() {
    let history = read_history();
    let mut commits: Vec<String> = vec![];
    for r in &history {
        if !commits.contains(&r.commit) {
            commits.push(r.commit.clone());
        }
    }
    let mut series: BTreeMap<String, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for r in &history {
        if let Some(i) = r.instructions {
            let k = commits.iter().position(|c| *c == r.commit).unwrap_or(0) as f64;
            let s = series.entry(r.benchmark.clone()).or_default();
            s.0.push(k + 1.0);
            s.1.push(i);
        }
    }
    if series.is_empty() {
        return;
    }
    let mut fig = Figure::new(
        "DEM step: instructions per step by commit (callgrind)",
        Axis::linear("commit (in the order recorded)", ""),
        Axis::linear("instructions per step", ""),
    )
    .with_legend(LegendPosition::Outside);
    for (k, (name, (x, y))) in series.into_iter().enumerate() {
        fig.push(Series::line_points(name, x, y).with_colour(k));
    }
    let stem = root().join("docs/figures/perf_history");
    match fig.write(&stem) {
        Ok(_) => println!("wrote {}.svg and .png", stem.display()),
        Err(e) => eprintln!("no figure: {e}"),
    }
}

/// Instructions per step of the paper's pocket under Fig. 11a's pulse (`run_steps`, an example
/// of `entrain-runner`): the bare steps, the Run study's run and a threshold search's run (λ =
/// 0.27), each less the fixed costs (`run_steps none`) over its steps; the bare steps are counted
/// over as many steps as each run took, so every ratio compares the same stretch of trajectory.
/// Returns (benchmark, instructions per step) as `dem_run` names them.
fn run_counts() -> Vec<(String, f64)> {
    run(Command::new("cargo").current_dir(examples_root()).args([
        "build",
        "--release",
        "-p",
        "entrain-runner",
        "--example",
        "run_steps",
    ]));
    let bin = examples_root().join("target/release/examples/run_steps");
    // The steps each run takes, from a run outside callgrind (the same deterministic run).
    let steps = |mode: &str| -> u64 {
        let out = run(Command::new(&bin).arg(mode));
        out.split_whitespace()
            .next()
            .and_then(|s| s.parse().ok())
            .expect("run_steps prints its steps first")
    };
    let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let none = collected("run_steps", &args(&["none"]));
    let per = |mode: &[&str], n: u64| (collected("run_steps", &args(mode)) - none) / n as f64;
    let (n_run, n_threshold) = (steps("run"), steps("threshold"));
    let (nr, nt) = (n_run.to_string(), n_threshold.to_string());
    let bare_run = per(&["bare", &nr], n_run);
    let bare_threshold = per(&["bare", &nt], n_threshold);
    let study = per(&["run"], n_run);
    let threshold = per(&["threshold"], n_threshold);
    println!("paper pocket, F/W = 2 for 0.05 t_ff; instructions per step (callgrind):");
    println!("  (a) bare steps over the run's {n_run} steps: {bare_run:.1}");
    println!(
        "  (b) the Run study's run (fig11a_subcritical): {study:.1}, {:.3} of (a)",
        study / bare_run
    );
    println!("  (a') bare steps over the threshold run's {n_threshold} steps: {bare_threshold:.1}");
    println!(
        "  (c) the threshold run (λ = 0.27): {threshold:.1}, {:.3} of (a')",
        threshold / bare_threshold
    );
    vec![
        ("dem_run_paper/steps_alone".to_string(), bare_run),
        ("dem_run_paper/run_study".to_string(), study),
        (
            "dem_run_paper/steps_alone_threshold".to_string(),
            bare_threshold,
        ),
        ("dem_run_paper/threshold_run".to_string(), threshold),
    ]
}

/// [`run_counts`], printed, and with `keep` appended to the history as a row each.
fn runs(keep: bool, note: String) {
    let history = read_history();
    let (commit, date) = commit();
    let mut rows = vec![];
    for (name, n) in run_counts() {
        let before = previous(&history, &name, true).and_then(|r| r.instructions);
        println!("{name}: {n:.1} ({})", change(n, before));
        rows.push(Row {
            commit: commit.clone(),
            date: date.clone(),
            benchmark: name,
            instructions: Some(n),
            median_ns: None,
            note: note.clone(),
        });
    }
    if keep {
        append(&rows);
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let note = args.get(1).cloned().unwrap_or_default();
    match args.first().map(String::as_str) {
        Some("record") => record(true, true, note),
        Some("counts") => record(false, true, note),
        Some("peek") => record(false, false, note),
        Some("runs") => runs(
            args.get(1).is_some_and(|a| a == "record"),
            args.get(2).cloned().unwrap_or_default(),
        ),
        Some("table") => table(),
        Some("plot") => plot(),
        _ => {
            eprintln!("usage: track record|counts|peek|table|plot [note] | runs [record [note]]");
            std::process::exit(2);
        }
    }
}
