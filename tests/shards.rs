//! Sharded runs without Slurm, through the binary as a cluster's tasks run it: shards run one
//! after another and merged give the single run's `results.csv` (every column but `wall_s`, as
//! the merge promises); a shard killed mid-run and resumed gives it too; the merge refuses a set
//! with a shard missing, unfinished or run from a scenario that has changed since, naming the
//! shards and the command that reruns them. `tests/slurm/run.sh` does the same on a real Slurm.

use entrain_base::scratch::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn entrain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_entrain"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = entrain(args);
    assert!(
        out.status.success(),
        "entrain {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn refused(args: &[&str]) -> String {
    let out = entrain(args);
    assert_eq!(out.status.code(), Some(2), "entrain {args:?} should refuse");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("shards-{name}"))
}

/// The tutorial's scenario with a theory study and a record of pulses added: units of three
/// kinds (DEM and analytic threshold points, theory curves, a record's drives, whose scoring is
/// a second stage), and a Run study that is not split into units.
fn scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/tutorial.ron")).unwrap();
    let text = text
        .replace(
            "Path(\"contacts/table1.ron\")",
            &format!(
                "Path(\"{}\")",
                root().join("scenarios/contacts/table1.ron").display()
            ),
        )
        .replace("vtk: true", "vtk: false")
        .replace(
            "    studies: [\n",
            "    studies: [\n        Theory((name: \"curves\", lambdas: [0.27, 1.0], f_over_w: (1.0, 10.0, 6))),\n        Record((name: \"pulses\", record: Pulses((pulses: [(0.01, 2.0, 0.01), (0.3, 4.0, 0.02)], duration_s: 0.6, dt_s: 1e-4)))),\n",
        );
    let path = dir.join("s.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// `results.csv`'s records without the `wall_s` column.
fn rows(path: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let w = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "wall_s")
        .unwrap();
    r.records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != w)
                .map(|(_, c)| c.to_string())
                .collect()
        })
        .collect()
}

fn same_rows(a: &Path, b: &Path) {
    let (x, y) = (rows(a), rows(b));
    assert!(!x.is_empty());
    assert_eq!(x.len(), y.len(), "{} against {} rows", x.len(), y.len());
    for (k, (p, q)) in x.iter().zip(&y).enumerate() {
        assert_eq!(p, q, "row {k} differs");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn shards_merged_are_the_single_run() {
    let d = temp("merge");
    let file = scenario(&d);
    let (single, sharded) = (d.join("single"), d.join("sharded"));
    ok(&["run", s(&file), "--out", s(&single), "--quiet"]);
    for i in 0..3 {
        let shard = format!("{i}/3");
        let out = ok(&[
            "run",
            s(&file),
            "--out",
            s(&sharded),
            "--shard",
            &shard,
            "--quiet",
        ]);
        assert!(out.contains(&format!("shard {i}/3")), "{out}");
    }
    let status = ok(&["status", s(&sharded)]);
    assert!(status.contains("3 shards (3 done"), "{status}");
    let merged = ok(&["merge", s(&sharded), "--quiet"]);
    assert!(merged.starts_with("merged:"), "{merged}");
    same_rows(&single.join("results.csv"), &sharded.join("results.csv"));
    for f in [
        "summary.json",
        "fig9_force_duration.png",
        "records/pulses_events.csv",
    ] {
        assert!(sharded.join(f).exists(), "no {f}");
    }
    // Every unit was computed once, by one shard: the shards' rows add up to the units.
    let units: usize = (0..3)
        .map(|i| rows(&sharded.join(format!("shards/{i}/results.csv"))).len())
        .sum();
    assert!(units > 6 && units < rows(&single.join("results.csv")).len());

    // A scenario changed since the shards ran it is refused.
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(
        &file,
        text.replace("f_over_w: [1.0, 3.0]", "f_over_w: [1.0, 3.5]"),
    )
    .unwrap();
    let e = refused(&["merge", s(&sharded)]);
    assert!(e.contains("changed since the shards ran it"), "{e}");
}

#[test]
fn a_killed_shard_resumed_gives_the_same_file_and_an_incomplete_set_is_refused() {
    let d = temp("killed");
    let file = scenario(&d);
    let (single, sharded) = (d.join("single"), d.join("sharded"));
    ok(&[
        "run",
        s(&file),
        "--out",
        s(&single),
        "--quiet",
        "--threads",
        "1",
    ]);

    // Shard 1 of 2 never started: named, with the command that runs it.
    ok(&[
        "run",
        s(&file),
        "--out",
        s(&sharded),
        "--shard",
        "0/2",
        "--quiet",
    ]);
    let e = refused(&["merge", s(&sharded)]);
    assert!(e.contains("never started [1]"), "{e}");
    assert!(e.contains("--shard 1/2 --resume"), "{e}");

    // Shard 1 killed (SIGKILL: nothing of it runs after) once it has written a row.
    let mut child = Command::new(env!("CARGO_BIN_EXE_entrain"))
        .args([
            "run",
            s(&file),
            "--out",
            s(&sharded),
            "--shard",
            "1/2",
            "--quiet",
            "--threads",
            "1",
        ])
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let log = sharded.join("shards/1/results.csv");
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(120) {
        let n = std::fs::read_to_string(&log)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if n >= 2 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    let record = std::fs::read_to_string(sharded.join("shards/1/shard.json")).unwrap();
    if record.contains("\"complete\": false") {
        let e = refused(&["merge", s(&sharded)]);
        assert!(e.contains("not finished"), "{e}");
        assert!(e.contains("[1]"), "{e}");
    }
    ok(&[
        "run",
        s(&file),
        "--out",
        s(&sharded),
        "--shard",
        "1/2",
        "--resume",
        "--quiet",
    ]);
    ok(&["merge", s(&sharded), "--quiet"]);
    same_rows(&single.join("results.csv"), &sharded.join("results.csv"));
}

#[test]
fn bad_shards_are_refused() {
    let d = temp("bad");
    let file = scenario(&d);
    for bad in ["2/2", "0/0", "a/b", "3"] {
        let out = entrain(&["run", s(&file), "--out", s(&d.join("x")), "--shard", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains("0 ≤ I < N"), "{bad}: {e}");
    }
    let e = refused(&["merge", s(&d.join("nothing"))]);
    assert!(e.contains("no shards here"), "{e}");
}
