//! Rows to CSV and back, resume of a torn file, the columns.

use std::io::Write;
use std::path::PathBuf;

use super::*;
use crate::level::Level;

fn id(target: Option<Level>, case: Option<Case>) -> Id {
    Id {
        study: "s".into(),
        kind: Kind::Threshold,
        engine: Engine::Dem,
        target,
        case,
        key: "k1".into(),
    }
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("entrain-results-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join("results.csv")
}

fn row() -> Row {
    Row {
        id: id(Some(Level::Lambda(0.27)), None),
        m: Measured {
            outcome: Some(Observed::Moved),
            f_over_w: Some(1.5),
            t_s: Some(2e-3),
            t_norm: Some(0.05),
            i_norm: Some(0.075),
            pockets: Some(1),
            converged: true,
            runs: 12,
            dt_s: Some(4e-7),
            c: Some((1.2e-3, (1.1e-3, 1.3e-3))),
            wall_s: 0.25,
            note: "a, \"quoted\" b".into(),
            ..Measured::default()
        },
    }
}

/// A row written and read back is the same row, its note (commas, quotes) kept; a line cut
/// by an interruption — even inside a multi-byte character — is dropped on resume.
#[test]
fn rows_round_trip_and_a_torn_line_is_dropped_on_resume() {
    let path = temp("torn");
    let row = row();
    for torn in [
        &b"s,threshold,dem,,lambda=1,2.0"[..],
        "s,threshold,dem,shot,V²".as_bytes()[..23].as_ref(),
    ] {
        {
            let mut f = ResultsFile::open(&path, false).unwrap();
            f.append(&row).unwrap();
        }
        std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap()
            .write_all(torn)
            .unwrap();
        let f = ResultsFile::open(&path, true).unwrap();
        assert_eq!(f.done().len(), 1);
        let back = f.find("s", "k1").unwrap().row(row.id.clone());
        assert_eq!(back, row);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 2, "{text}");
    }
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

/// A file of another version's columns is refused on resume, naming the file.
#[test]
fn another_versions_file_is_refused() {
    let path = temp("version");
    std::fs::write(&path, "study,engine,level\ns,dem,crest\n").unwrap();
    let e = ResultsFile::open(&path, true).unwrap_err().to_string();
    assert!(e.contains("results.csv") && e.contains("columns"), "{e}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

/// Target, outcome and case each have their column; "not computed" is an empty cell.
#[test]
fn target_outcome_and_case_have_their_own_columns() {
    let col =
        |r: &Row, name: &str| r.cells()[COLUMNS.iter().position(|c| *c == name).unwrap()].clone();
    let mut r = row();
    r.id.target = Some(Level::Pockets {
        k: 3,
        theory_lambda: 3.7,
    });
    r.m.pockets = None;
    assert_eq!(
        (col(&r, "target"), col(&r, "target_lambda")),
        ("pockets=3".into(), "3.7e0".into())
    );
    assert_eq!(
        (col(&r, "outcome"), col(&r, "pockets")),
        ("moved".into(), String::new())
    );
    r.id.case = Some(Case::Stiffness {
        stiffness: 1e6,
        scheme: Scheme::VelocityVerlet,
    });
    assert_eq!(col(&r, "case"), "stiffness");
    assert_eq!(
        (col(&r, "stiffness_n_m"), col(&r, "scheme")),
        ("1e6".into(), "VelocityVerlet".into())
    );
    r.id.case = Some(Case::Shot { voltage: 7.25 });
    assert_eq!(
        (col(&r, "case"), col(&r, "voltage_v")),
        ("shot".into(), "7.25e0".into())
    );
    assert_eq!(col(&r, "c_ci95_hi_n_v2"), "1.3e-3");
    assert_eq!(r.cells().len(), COLUMNS.len());
}
