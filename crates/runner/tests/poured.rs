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
    run(
        &loaded,
        &RunOptions {
            out: Some(out.clone()),
            force: true,
            quiet: true,
            threads: 2,
            ..RunOptions::default()
        },
    )
    .unwrap();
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
