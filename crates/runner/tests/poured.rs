//! A poured bed through the runner: `scenarios/poured.ron` (its bed poured by the DEM, a
//! Distribution study over two seeds of it) loads, runs, writes the settled bed, and that bed
//! reads back as a `Csv` piece.

use std::path::{Path, PathBuf};

use entrain_bed::BedSpec;
use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::load;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `loaded` into `out` (overwritten, quiet, 2 threads).
fn run_into(loaded: &entrain_runner::scenario::Loaded, out: &Path) {
    run(
        loaded,
        &RunOptions {
            out: Some(out.to_path_buf()),
            force: true,
            quiet: true,
            threads: 2,
            ..RunOptions::default()
        },
    )
    .unwrap();
}

#[test]
fn a_poured_scenario_runs_a_distribution_study_and_writes_its_bed() {
    let mut loaded = load(&root().join("scenarios/poured.ron")).unwrap();
    assert_eq!(
        loaded.context.pours.len(),
        1,
        "the scenario's bed is poured"
    );
    assert_eq!(loaded.context.bed.fixed.len(), 200);
    loaded.scenario.outputs.plots = false;
    let out = std::env::temp_dir().join(format!("entrain-runner-poured-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_into(&loaded, &out);
    // One summary row per force, each over the pockets of both seeds.
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let rows: Vec<&str> = results
        .lines()
        .filter(|l| l.starts_with("poured,distribution,pivot"))
        .collect();
    assert_eq!(rows.len(), 3, "{results}");
    // Both seeds' pockets are there, and the beds differ.
    let pockets = std::fs::read_to_string(out.join("distribution/poured_pockets.csv")).unwrap();
    let seed_of = |l: &&str| l.split(',').next().unwrap_or("").to_owned();
    let seeds: std::collections::BTreeSet<String> =
        pockets.lines().skip(1).map(|l| seed_of(&l)).collect();
    assert_eq!(seeds.len(), 2, "{seeds:?}");
    // The settled bed is written and reads back, sphere for sphere.
    let csv = BedSpec::from_ron(
        r#"(pieces: [(kind: Csv(path: "bed_poured.csv"))])"#,
        "csv.ron",
    )
    .unwrap()
    .build_in(&out)
    .unwrap();
    assert_eq!(csv.fixed.centres(), loaded.context.bed.fixed.centres());
    assert_eq!(csv.fixed.radii(), loaded.context.bed.fixed.radii());
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"poured\""), "{summary}");
    let _ = std::fs::remove_dir_all(&out);
}

/// Sorting a poured bed: the Distribution study re-pours `beds/poured.ron` (200 equal 8 mm
/// grains) with its sizes log-normal about their median at σ = 0.2 (truncated at e^{±0.6}), and
/// at σ = 0 as written. The surface the grain sees (the spheres supporting a pocket, ~70 here)
/// has σ of ln d near 0 for σ = 0 — the freeze's shrink of ≤ 1.2 % of a radius is all the spread
/// there is; the bed as written is equal grains too, so this half only checks that σ = 0 adds
/// no spread — and near 0.2·0.986 (the ±3σ truncation) for σ = 0.2. Tolerance: 0.01 for the first
/// (the shrink's bound); [0.14, 0.26] for the second, ±30 %: ~70 spheres estimate a standard
/// deviation to ±8.5 %, and a pour may sort its surface by size (large grains left on top), which
/// this bound allows but a sorting not applied (0) or applied twice would not pass.
#[test]
fn a_poured_bed_takes_the_sorting_asked_for() {
    let dir = entrain_base::scratch::Scratch::new("runner-pour-sort");
    let root = root().join("scenarios");
    let file = dir.join("sort.ron");
    std::fs::write(
        &file,
        format!(
            r#"(
    name: "pour-sort",
    law: Path("{0}/contacts/table1.ron"),
    bed: Path("{0}/beds/paper.ron"),
    control: (step: Auto(safety: 0.8)),
    outputs: (plots: false),
    studies: [Distribution((
        name: "s",
        bed: Path("{0}/beds/poured.ron"),
        sortings: Some([0.0, 0.2]),
        f_over_w: [2.0],
    ))],
)"#,
            root.display()
        ),
    )
    .unwrap();
    // A sorting whose largest grain, D50·e^{3σ} = 8 mm · e³, does not fit the 64 mm pour box is
    // refused when the scenario is checked, at `sortings`, before any pour of it is made.
    let text = std::fs::read_to_string(&file).unwrap();
    let wide = dir.join("wide.ron");
    std::fs::write(&wide, text.replace("[0.0, 0.2]", "[1.0]")).unwrap();
    match load(&wide) {
        Err(entrain_runner::RunnerError::Scenario { field, message, .. }) => {
            assert_eq!(field, "studies[0].sortings", "{message}");
        }
        other => panic!("{other:?}"),
    }
    let loaded = load(&file).unwrap();
    let out = dir.join("out");
    run_into(&loaded, &out);
    let summary = std::fs::read_to_string(out.join("distribution/s_summary.csv")).unwrap();
    let surface = |sorting: &str| -> f64 {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("{sorting},1e0,surface_sigma_ln_d,")))
            .unwrap_or_else(|| panic!("{summary}"));
        line.split(',').nth(7).unwrap().parse().unwrap()
    };
    let (s0, s2) = (surface("0e0"), surface("2e-1"));
    eprintln!("surface σ: {s0} at 0, {s2} at 0.2");
    assert!(s0 < 0.01, "{s0}");
    assert!((0.14..=0.26).contains(&s2), "{s2}");
    let _ = std::fs::remove_dir_all(&dir);
}
