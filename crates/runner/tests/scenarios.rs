//! The runner end to end on small scenarios: shipped scenarios validate; bad input is an error
//! that names the file, line:column and field; an existing output is not overwritten; a resumed
//! run keeps what was done; results do not depend on the thread count; the DEM thresholds agree
//! with the exact model.

use std::path::{Path, PathBuf};

use entrain_base::scratch::Scratch;
use entrain_runner::RunnerError;
use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::{Loaded, load};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("runner-{name}"))
}

/// A small scenario on the paper's bed and law; `studies` is RON text.
fn scenario(dir: &Path, studies: &str) -> PathBuf {
    scenario_with(dir, "", studies)
}

/// The same with more scenario fields (RON text ending in a comma), e.g. `pulse: HalfSine,`.
fn scenario_with(dir: &Path, fields: &str, studies: &str) -> PathBuf {
    let s = root().join("scenarios");
    let text = format!(
        "(\n    name: \"small\",\n    law: Path(\"{}\"),\n    bed: Path(\"{}\"),\n    {fields}\n    studies: [\n{studies}\n    ],\n    outputs: (plots: false),\n)\n",
        s.join("contacts/table1.ron").display(),
        s.join("beds/paper.ron").display(),
    );
    let path = dir.join("small.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// Loads and runs a scenario into `dir/out` on `threads` threads; its loaded form and rows.
fn run_in(dir: &Path, scenario: &Path, threads: usize) -> (Loaded, Vec<Row>) {
    let loaded = load(scenario).unwrap();
    let out = dir.join("out");
    run(&loaded, &options(&out, threads)).unwrap();
    let rows = read_rows(&out);
    (loaded, rows)
}

fn options(out: &Path, threads: usize) -> RunOptions {
    RunOptions {
        out: Some(out.to_path_buf()),
        force: true,
        quiet: true,
        threads,
        ..RunOptions::default()
    }
}

#[test]
fn every_shipped_scenario_validates() {
    let mut n = 0;
    for entry in std::fs::read_dir(root().join("scenarios")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "ron") {
            load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n >= 3, "only {n} scenarios");
}

#[test]
fn errors_name_the_file_the_position_and_the_field() {
    let dir = temp("errors");
    // Unknown field: ron reports it with its position.
    let p = scenario(
        &dir,
        "        Theory((name: \"t\", lambdas: [1.0], f_over_w: (0.5, 2.0, 3), colour: 1)),",
    );
    let e = load(&p).unwrap_err().to_string();
    assert!(e.contains("small.ron:") && e.contains("colour"), "{e}");
    // A value out of range: the field, its line and column, and the valid range.
    let p = scenario(
        &dir,
        "        Threshold((name: \"t\", engines: [Pivot], levels: [Crest], f_over_w: [2.0],\n            tolerance: 5.0)),",
    );
    let e = load(&p).unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(
            e,
            RunnerError::Scenario {
                location: Some(_),
                ..
            }
        ),
        "{text}"
    );
    assert!(
        text.contains("tolerance") && text.contains("[1e-7, 0.1]"),
        "{text}"
    );
    // Below the static threshold of the pocket.
    let p = scenario(
        &dir,
        "        Threshold((name: \"t\", engines: [Pivot], levels: [Crest], f_over_w: [0.2])),",
    );
    let e = load(&p).unwrap_err().to_string();
    assert!(e.contains("static threshold"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn small_threshold(dir: &Path) -> PathBuf {
    scenario(
        dir,
        "        Threshold((name: \"thr\", engines: [Dem, Pivot], levels: [Lambda(0.27), Crest],\n            f_over_w: [1.0, 3.0], tolerance: 1e-3)),",
    )
}

/// A row of `results.csv` as a user reads it: the columns by name, numbers parsed (empty is
/// "not computed").
#[derive(Debug, Clone)]
struct Row {
    line: String,
    cols: Vec<String>,
}

impl Row {
    fn col(&self, name: &str) -> &str {
        let i = entrain_runner::results::COLUMNS
            .iter()
            .position(|c| *c == name)
            .unwrap();
        &self.cols[i]
    }
    fn num(&self, name: &str) -> f64 {
        let s = self.col(name);
        if s.is_empty() {
            f64::NAN
        } else {
            s.parse().unwrap()
        }
    }
    fn engine(&self) -> &str {
        self.col("engine")
    }
    fn target(&self) -> &str {
        self.col("target")
    }
    fn outcome(&self) -> &str {
        self.col("outcome")
    }
}

/// The rows' cells without their wall times.
fn strip_wall(rows: &[Row]) -> Vec<Vec<String>> {
    let wall = entrain_runner::results::COLUMNS
        .iter()
        .position(|c| *c == "wall_s")
        .unwrap();
    rows.iter()
        .map(|r| {
            let mut c = r.cols.clone();
            c[wall] = String::new();
            c
        })
        .collect()
}

fn read_rows(out: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_string)
        .collect();
    assert_eq!(header, entrain_runner::results::COLUMNS);
    reader
        .records()
        .zip(text.lines().skip(1))
        .map(|(r, line)| Row {
            line: line.to_string(),
            cols: r.unwrap().iter().map(str::to_string).collect(),
        })
        .collect()
}

#[test]
fn results_do_not_depend_on_the_thread_count_and_match_the_exact_model() {
    let dir = temp("threads");
    let loaded = load(&small_threshold(&dir)).unwrap();
    let (a, b) = (dir.join("one"), dir.join("two"));
    run(&loaded, &options(&a, 1)).unwrap();
    run(&loaded, &options(&b, 2)).unwrap();
    let (ra, rb) = (read_rows(&a), read_rows(&b));
    assert_eq!(ra.len(), 8);
    assert_eq!(strip_wall(&ra), strip_wall(&rb));
    // The DEM against the exact model, point by point: within the bisection's 1e-3 plus the
    // engine's own gap (≤ 1.5e-4 on this scene, docs/dem.md).
    for d in ra.iter().filter(|r| r.engine() == "dem") {
        let p = ra
            .iter()
            .find(|r| {
                r.engine() == "pivot"
                    && r.target() == d.target()
                    && r.num("f_over_w") == d.num("f_over_w")
            })
            .unwrap();
        let gap = d.num("t_s") / p.num("t_s") - 1.0;
        assert!(
            gap.abs() < 1.2e-3,
            "{} F/W {}: {gap:+e}",
            d.target(),
            d.num("f_over_w")
        );
        // A closed bracket takes two trials at least; the interpolating search, started at the
        // exact model's answer, often needs no more than three.
        assert!(d.col("converged") == "true" && d.num("runs") >= 2.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_existing_output_is_kept_and_a_resumed_run_recomputes_nothing() {
    let dir = temp("resume");
    let loaded = load(&small_threshold(&dir)).unwrap();
    let out = dir.join("out");
    run(&loaded, &options(&out, 2)).unwrap();
    let first = read_rows(&out);
    // Without --force or --resume the folder is refused.
    let mut o = options(&out, 2);
    o.force = false;
    let e = run(&loaded, &o).unwrap_err();
    assert!(matches!(e, RunnerError::OutputExists { .. }), "{e}");
    // Simulate an interruption: drop the last two rows and tear the line before them.
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut cut = lines[..lines.len() - 2].join("\n");
    cut.push_str("\nthr,threshold,dem,,crest,1e0,,3e0");
    std::fs::write(out.join("results.csv"), cut).unwrap();
    o.resume = true;
    let s = run(&loaded, &o).unwrap();
    let second = read_rows(&out);
    // The rows kept are identical (their wall times too: they were not recomputed), the
    // missing ones were done again, and the result is the same.
    assert_eq!(second.len(), first.len());
    for (x, y) in first.iter().zip(&second).take(first.len() - 3) {
        assert_eq!(x.line, y.line);
    }
    assert_eq!(strip_wall(&first), strip_wall(&second));
    assert!(s.files.iter().any(|f| f.ends_with("summary.json")));
    let no_tmp = std::fs::read_dir(&out)
        .unwrap()
        .all(|e| !e.unwrap().path().to_string_lossy().ends_with(".tmp"));
    assert!(no_tmp);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_smallest_force_for_a_duration_matches_the_exact_model() {
    let dir = temp("force");
    let p = scenario(
        &dir,
        "        Threshold((name: \"f\", engines: [Dem, Pivot, ClosedForm], levels: [Crest],\n            t_norm: [0.05, 0.2], tolerance: 1e-3)),",
    );
    let (_, rows) = run_in(&dir, &p, 2);
    assert_eq!(rows.len(), 6);
    for d in rows.iter().filter(|r| r.engine() == "dem") {
        let p = rows
            .iter()
            .find(|r| r.engine() == "pivot" && r.num("t_norm") == d.num("t_norm"))
            .unwrap();
        // The bisection's 1e-3 on F plus the engine's own gap.
        let gap = d.num("f_over_w") / p.num("f_over_w") - 1.0;
        assert!(gap.abs() < 1.2e-3, "T_norm {}: {gap:+e}", d.num("t_norm"));
        // Eq. 5 asks for more force than the exact model (it over-predicts durations).
        let c = rows
            .iter()
            .find(|r| r.engine() == "closed_form" && r.num("t_norm") == d.num("t_norm"))
            .unwrap();
        assert!(c.num("f_over_w") > p.num("f_over_w"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_writes_its_records_and_vtk_frames() {
    let dir = temp("records");
    let p = scenario(
        &dir,
        "        Run((name: \"push\", f_over_w: 2.0, t_norm: 0.1, duration_tff: 0.5, sample_tff: 0.05, vtk: true)),",
    );
    let loaded = load(&p).unwrap();
    let out = dir.join("out");
    run(&loaded, &options(&out, 1)).unwrap();
    let traj = std::fs::read_to_string(out.join("runs/push_trajectory.csv")).unwrap();
    let energy = std::fs::read_to_string(out.join("runs/push_energy.csv")).unwrap();
    // Samples every 0.05 t_ff over the pulse and 0.5 t_ff after it (0.6 t_ff): the start and
    // twelve more.
    assert_eq!(traj.lines().count(), 1 + 13, "{traj}");
    assert_eq!(energy.lines().count(), 1 + 13);
    assert!(traj.starts_with("t_s,x_m"));
    let mut files: Vec<_> = std::fs::read_dir(out.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let frames: Vec<_> = files
        .iter()
        .filter(|f| f.to_string_lossy().contains("push_0"))
        .collect();
    assert_eq!(frames.len(), 13);
    assert_eq!(files.len(), 13 + 2, "{files:?}");
    let first = std::fs::read_to_string(frames[0]).unwrap();
    assert!(
        first.contains("<VTKFile") && first.contains("UnstructuredGrid"),
        "{first:.200}"
    );
    for array in [
        "velocity",
        "angular_velocity",
        "contact_force",
        "density",
        "diameter",
    ] {
        assert!(first.contains(&format!("Name=\"{array}\"")), "{array}");
    }
    // The collection lists every frame with its time, in order.
    let pvd = std::fs::read_to_string(out.join("vtk/push.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet ").count(), 13);
    assert!(
        pvd.contains(r#"timestep="0e0" part="0" file="push_0000.vtu""#),
        "{pvd}"
    );
    let bed = std::fs::read_to_string(out.join("vtk/push_bed.vtu")).unwrap();
    assert!(bed.contains(r#"NumberOfPoints="256""#));
    // The energy residual stays small against the work done (the balance closes).
    let last = energy.lines().last().unwrap();
    let cols: Vec<f64> = last.split(',').map(|x| x.parse().unwrap()).collect();
    let (work, residual) = (cols[7], cols[8]);
    assert!(
        work > 0.0 && residual.abs() < 1e-2 * work,
        "work {work} residual {residual}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_chung_ooi_scenario_meets_its_references() {
    let dir = temp("chung");
    let loaded = load(&root().join("scenarios/chung_ooi.ron")).unwrap();
    let out = dir.join("out");
    run(&loaded, &options(&out, 2)).unwrap();
    let rows = read_rows(&out);
    let tests: std::collections::BTreeSet<char> = rows
        .iter()
        .filter_map(|r| r.col("study").chars().next())
        .collect();
    assert_eq!(tests.len(), 8, "{tests:?}");
    let mut checked = 0;
    for r in rows.iter().filter(|r| r.num("error").is_finite()) {
        // Hertz peak overlap (tests 1–2) to 1e-5 at 1000 steps a contact; the restitution and
        // the sliding limits to 2e-3 (the dashpot sees the half-step velocity, first order in
        // dt; the lever arm is R − δ/2, not R): crates/dem/tests/chung_ooi.rs has the detail.
        let study = r.col("study");
        let bar = if study.starts_with('1') || study.starts_with('2') {
            1e-5
        } else {
            2e-3
        };
        assert!(
            r.num("error") < bar,
            "{study} {}: {:e}",
            r.col("key"),
            r.num("error")
        );
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} rows have a reference");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regression (issue 11): a sweep cell whose grain crossed the crest was reported `rocked` when
/// the DEM's λ at the crest landed a hair under 1 (F/W 1, T_norm 0.5 and F/W 2, T_norm 0.2 on
/// the paper's scene gave λ = 0.9999997 with one pocket passed). A grain over the crest has
/// moved: every DEM cell that passed a pocket or reached λ ≥ 1 must read `moved`, and every
/// other `rocked`.
#[test]
fn a_sweep_cell_over_the_crest_is_moved_whatever_its_lambda() {
    let dir = temp("sweep-crest");
    let p = scenario(
        &dir,
        "        Sweep((name: \"grid\", engine: Dem, f_over_w: [1.0, 2.0], t_norm: [0.2, 0.5])),",
    );
    let (_, rows) = run_in(&dir, &p, 2);
    assert_eq!(rows.len(), 4);
    let mut below_one = 0;
    for r in &rows {
        let (lambda, pockets) = (r.num("lambda_reached"), r.num("pockets"));
        let moved = pockets >= 1.0 || lambda >= 1.0;
        assert_eq!(
            r.outcome(),
            if moved { "moved" } else { "rocked" },
            "{}",
            r.line
        );
        below_one += usize::from(pockets >= 1.0 && lambda < 1.0);
    }
    // The two cells of the report are among them: over the crest with λ a hair under 1.
    assert!(below_one >= 2, "{rows:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regression (issue 11): `i_norm` was F/W · T/t_ff for every pulse shape. It is the impulse
/// ∫F dt / (W t_ff): here checked against the pulse's force history integrated by the
/// midpoint rule over 20,000 intervals (error ~1e-9 relative for a half sine, far below the
/// 1e-6 asked), for a half-sine pulse, whose impulse is 2/π of F·T.
#[test]
fn the_normalised_impulse_is_the_integral_of_the_pulse() {
    let dir = temp("impulse");
    let p = scenario_with(
        &dir,
        "pulse: HalfSine,",
        "        Threshold((name: \"t\", engines: [Pivot], levels: [Crest], f_over_w: [2.0, 5.0])),",
    );
    let (loaded, rows) = run_in(&dir, &p, 1);
    assert_eq!(rows.len(), 2);
    let pivot = loaded.context.pivot;
    for r in &rows {
        let (force, duration) = (r.num("f_over_w") * pivot.weight, r.num("t_s"));
        let forcing =
            entrain_pivot::Forcing::pulse(entrain_pivot::Shape::HalfSine, force, duration).unwrap();
        let n = 20_000;
        let h = duration / n as f64;
        let impulse: f64 = (0..n).map(|k| forcing.at((k as f64 + 0.5) * h) * h).sum();
        let expected = impulse / (pivot.weight * pivot.free_fall_time());
        let i_norm = r.num("i_norm");
        assert!(
            (i_norm / expected - 1.0).abs() < 1e-6,
            "{i_norm} vs {expected}"
        );
        // Not the peak times the duration.
        assert!(
            (i_norm / (r.num("f_over_w") * r.num("t_norm")) - 2.0 / std::f64::consts::PI).abs()
                < 1e-12
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regression (issue 11): the closed form with a non-rectangular pulse passed `check` and then
/// wrote empty rows with no message. `check` refuses it, naming the study and the pulse; the
/// Theory study, which draws the closed form where it can, draws only the exact model then.
#[test]
fn the_closed_form_with_another_pulse_is_refused_by_check() {
    let dir = temp("closed-form");
    let p = scenario_with(
        &dir,
        "pulse: HalfSine,",
        "        Threshold((name: \"mine\", engines: [Pivot, ClosedForm], levels: [Crest], f_over_w: [2.0])),",
    );
    let e = load(&p).unwrap_err().to_string();
    assert!(
        e.contains("\"mine\"") && e.contains("HalfSine") && e.contains("rectangular"),
        "{e}"
    );
    assert!(e.contains("small.ron:") && e.contains("engines"), "{e}");
    let p = scenario_with(
        &dir,
        "pulse: Triangular(peak_at: 0.3),",
        "        Theory((name: \"curves\", lambdas: [1.0], f_over_w: (0.5, 5.0, 3))),",
    );
    let (_, rows) = run_in(&dir, &p, 1);
    assert_eq!(rows.len(), 3);
    assert!(
        rows.iter()
            .all(|r| r.engine() == "pivot" && r.num("t_s").is_finite())
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
