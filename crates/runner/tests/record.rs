//! The Record study end to end on its shipped scenario (shortened): every file it promises, the
//! confusion tables adding up, the exact model and the DEM agreeing on the entrainments of the
//! example flow record, and a resumed run taking the drives from disk.

use std::path::{Path, PathBuf};

use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::{Override, load_with};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn rows(out: &Path) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    r.records().map(|r| r.unwrap()).collect()
}

fn col(name: &str) -> usize {
    entrain_runner::results::COLUMNS
        .iter()
        .position(|c| *c == name)
        .unwrap()
}

#[test]
fn the_record_scenario_runs_and_resumes() {
    let out = std::env::temp_dir().join(format!("entrain-record-e2e-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // The synthetic record shortened to 1 s: the whole scenario in seconds.
    let overrides: Vec<Override> = ["studies[1].record.duration_s=1.0"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let loaded = load_with(&root().join("scenarios/record.ron"), &overrides).unwrap();
    let options = RunOptions {
        out: Some(out.clone()),
        force: true,
        quiet: true,
        ..RunOptions::default()
    };
    let summary = run(&loaded, &options).unwrap();
    for study in ["gusts", "turbulent"] {
        for suffix in [
            "events.csv",
            "entrainments.csv",
            "drive_pivot.csv",
            "drive_dem.csv",
        ] {
            let f = out.join("records").join(format!("{study}_{suffix}"));
            assert!(f.exists(), "{}", f.display());
            assert!(summary.files.contains(&f), "{} not listed", f.display());
        }
        for fig in ["record", "events", "confusion", "levels"] {
            assert!(
                out.join(format!("{study}_{fig}.png")).exists(),
                "{study}_{fig}"
            );
        }
    }
    assert!(out.join("records/turbulent_record.csv").exists());
    let all = rows(&out);
    // Every confusion table adds up: hits + misses + false alarms + correct rejections is the
    // events judged plus the entrainments outside every event (misses of every predictor).
    let n = |r: &csv::StringRecord, c: &str| r[col(c)].parse::<usize>().ok();
    let mut tables = 0;
    for r in &all {
        let Some(events) = n(r, "events") else {
            continue;
        };
        tables += 1;
        let sum = n(r, "hits").unwrap()
            + n(r, "misses").unwrap()
            + n(r, "false_alarms").unwrap()
            + n(r, "correct_rejections").unwrap();
        let outside: usize = r[col("note")]
            .split_whitespace()
            .next()
            .and_then(|w| w.parse().ok())
            .unwrap_or(0);
        assert_eq!(sum, events + outside, "{r:?}");
    }
    assert!(tables >= 2 * 7, "{tables} confusion rows");
    // The example flow record: the exact model and the DEM entrain the same number of times,
    // and the exact model driven by the record predicts the DEM without a false alarm.
    let drive = |engine: &str| {
        all.iter()
            .find(|r| &r[0] == "gusts" && &r[col("case")] == "drive" && &r[col("engine")] == engine)
            .and_then(|r| n(r, "entrainments"))
            .unwrap()
    };
    assert_eq!(drive("pivot"), drive("dem"));
    assert!(drive("dem") >= 3, "{}", drive("dem"));
    let driven = all
        .iter()
        .find(|r| {
            &r[0] == "gusts"
                && &r[col("case")] == "pivot_driven"
                && r[col("f_over_w")].parse::<f64>().unwrap() < 0.36
        })
        .unwrap();
    assert_eq!(n(driven, "false_alarms"), Some(0));
    assert_eq!(n(driven, "misses"), Some(0));
    // Resumed: the drives are read back (their rows and files unchanged), nothing is redone.
    let before = std::fs::read_to_string(out.join("records/gusts_events.csv")).unwrap();
    let resume = RunOptions {
        resume: true,
        force: false,
        ..options
    };
    run(&loaded, &resume).unwrap();
    let again = rows(&out);
    let wall = |rs: &[csv::StringRecord]| -> Vec<String> {
        rs.iter()
            .filter(|r| &r[col("case")] == "drive")
            .map(|r| r[col("wall_s")].to_string())
            .collect()
    };
    assert_eq!(wall(&all), wall(&again));
    assert_eq!(
        before,
        std::fs::read_to_string(out.join("records/gusts_events.csv")).unwrap()
    );
    std::fs::remove_dir_all(&out).ok();
}
