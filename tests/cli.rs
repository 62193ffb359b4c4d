//! The `entrain` command line as a user meets it: help and version, `check`'s physics, exit codes
//! (0 done, 1 a run failed, 2 bad input) with located messages, `--set`, the list of files a run
//! writes, `summary.json`, completions and man pages.

use entrain_base::scratch::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn entrain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_entrain"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the binary runs")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("cli-{name}"))
}

/// A copy of the tutorial scenario in `dir` with `edit` applied to its text.
fn scenario(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/tutorial.ron")).unwrap();
    let text = text.replace(
        "Path(\"contacts/table1.ron\")",
        &format!(
            "Path(\"{}\")",
            root().join("scenarios/contacts/table1.ron").display()
        ),
    );
    let path = dir.join("s.ron");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

#[test]
fn help_and_version_describe_the_tool() {
    let help = text(&entrain(&["--help"]).stdout);
    assert!(help.contains("knocked out of its resting pocket"), "{help}");
    assert!(help.contains("Exit codes"), "{help}");
    let version = text(&entrain(&["--version"]).stdout);
    assert!(
        version.starts_with("entrain 0.") && version.contains("(commit "),
        "{version}"
    );
}

/// A bed with a poured piece: `check` pours it (the DEM, in seconds) and describes the settled
/// bed and the grain's pocket on it.
#[test]
fn check_pours_a_poured_bed() {
    let out = entrain(&["check", "scenarios/poured.ron"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    for part in [
        "valid",
        "200 fixed spheres",
        "θ0 = ",
        "poured (Distribution)",
    ] {
        assert!(t.contains(part), "{part} in {t}");
    }
}

#[test]
fn check_prints_the_physics() {
    let out = entrain(&["check", "scenarios/paper.ron"]);
    assert!(out.status.success());
    let t = text(&out.stdout);
    for part in [
        "θ0 = 70.5288°",
        "R = 6.9282e-3 m",
        "m_mod = ",
        "static threshold F/W = 0.3536",
        "t_ff = √(2d/g) = 40.3855 ms",
        "DEM step",
        "of the stability limit",
    ] {
        assert!(t.contains(part), "{part} in {t}");
    }
}

#[test]
fn bad_input_exits_2_with_the_place() {
    let dir = temp("bad");
    let bad = scenario(&dir, |t| {
        t.replace("f_over_w: [1.0, 3.0]", "f_over_w: [0.3, 3.0]")
    });
    let out = entrain(&["check", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = text(&out.stderr);
    assert!(
        e.contains("s.ron:17:23: studies[0].f_over_w") && e.contains("static threshold"),
        "{e}"
    );
    // A law file that is not there: the resolved path and the scenario's line that names it.
    let missing = scenario(&dir, |t| {
        t.replace(
            &root()
                .join("scenarios/contacts/table1.ron")
                .display()
                .to_string(),
            "nowhere/law.ron",
        )
    });
    let out = entrain(&["check", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = text(&out.stderr);
    let resolved = dir.join("nowhere/law.ron").display().to_string();
    assert!(
        e.contains("s.ron:7:15: law") && e.contains(&resolved),
        "{e}"
    );
    // An unknown argument.
    assert_eq!(entrain(&["run", "--frobnicate"]).status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn set_changes_a_value_and_refuses_what_it_cannot() {
    let out = entrain(&["check", "scenarios/tutorial.ron", "--set", "density=7850.0"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("7850 kg/m³"));
    let out = entrain(&[
        "check",
        "scenarios/tutorial.ron",
        "--set",
        "control.step=Auto(safety: 0.25)",
    ]);
    assert!(text(&out.stdout).contains("= 0.250 of the stability limit"));
    let out = entrain(&["check", "scenarios/tutorial.ron", "--set", "density"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("PATH=VALUE"));
    let out = entrain(&[
        "check",
        "scenarios/tutorial.ron",
        "--set",
        "studies[0].tolerance=5.0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("studies[0].tolerance"));
}

#[test]
fn a_run_lists_every_file_and_summarises_itself() {
    let dir = temp("run");
    let s = scenario(&dir, |t| t.replace("vtk: true", "vtk: false"));
    let out_dir = dir.join("out");
    let out = run_quiet(&s, &out_dir, &[]);
    let listed: Vec<PathBuf> = text(&out.stdout)
        .lines()
        .skip(1)
        .map(|l| PathBuf::from(l.trim()))
        .collect();
    let mut on_disk = vec![];
    for entry in walk(&out_dir) {
        on_disk.push(entry);
    }
    listed.iter().for_each(|f| assert!(f.exists(), "{f:?}"));
    let mut a = listed.clone();
    a.sort();
    on_disk.sort();
    assert_eq!(a, on_disk);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["output_folder"], out_dir.display().to_string());
    assert!(summary["software"]["commit"].is_string());
    assert!(summary["finished_utc"].as_str().unwrap().ends_with('Z'));
    assert!((summary["pocket"]["theta0_deg"].as_f64().unwrap() - 66.2958).abs() < 1e-3);
    assert_eq!(summary["bed"]["fixed"]["count"], 144);
    assert_eq!(summary["law"]["name"], "linear+linear+none");
    // Run again without --force: the folder exists, bad input.
    let again = entrain(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
    assert!(text(&again.stderr).contains("--force"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `entrain run SCENARIO --out OUT --quiet` with `extra` arguments, which must succeed.
fn run_quiet(scenario: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let done = entrain(&args);
    assert!(done.status.success(), "{}", text(&done.stderr));
    done
}

/// `results.csv` of a run as its records, `wall_s` left out (the one column that is a clock).
fn rows_without_wall(path: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let wall = r.headers().unwrap().iter().position(|h| h == "wall_s");
    r.records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != wall)
                .map(|(_, v)| v.to_string())
                .collect()
        })
        .collect()
}

#[test]
fn studies_run_side_by_side_give_the_rows_of_one_thread_in_study_order() {
    // Three studies that run side by side on two threads (a Run study first, so that it is
    // still running when the threshold study's rows come in) against the same on one thread:
    // every row the same but its wall time, and the rows in the scenario's study order.
    let dir = temp("side");
    let s = scenario(&dir, |t| {
        t.replace("vtk: true", "vtk: false").replace(
            "    studies: [\n",
            "    studies: [\n        Run((name: \"first_push\", f_over_w: 2.0, t_norm: 0.2, duration_tff: 10.0, until_rest: true)),\n",
        )
    });
    let run = |threads: &str| {
        let out_dir = dir.join(format!("out{threads}"));
        run_quiet(&s, &out_dir, &["--threads", threads]);
        rows_without_wall(&out_dir.join("results.csv"))
    };
    let (one, two) = (run("1"), run("2"));
    assert_eq!(one, two);
    let studies: Vec<&str> = two.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(
        studies,
        [
            "first_push",
            "crest",
            "crest",
            "crest",
            "crest",
            "crest",
            "crest",
            "push"
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The rows (wall time left out) of scenario `s` run into a folder of `dir` with
/// `ENTRAIN_LANES=lanes` on `threads` threads.
fn with_lanes(s: &Path, dir: &Path, lanes: &str, threads: &str) -> Vec<Vec<String>> {
    let out_dir = dir.join(format!("out_{lanes}_{threads}"));
    let done = Command::new(env!("CARGO_BIN_EXE_entrain"))
        .args([
            "run",
            s.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .args(["--quiet", "--threads", threads])
        .env("ENTRAIN_LANES", lanes)
        .current_dir(root())
        .output()
        .expect("the binary runs");
    assert!(done.status.success(), "{}", text(&done.stderr));
    rows_without_wall(&out_dir.join("results.csv"))
}

#[test]
fn threshold_searches_in_lanes_give_the_rows_of_searches_trial_by_trial() {
    // The DEM's threshold searches side by side in vector lanes (the default) against the same
    // searches one trial at a time (`ENTRAIN_LANES=off`), on one and two threads: every row the
    // same but its wall time. Levels that stop a trial at the crest, at λ, and after a pocket
    // of travel (its candidate lists made afresh on the way).
    let dir = temp("lanes");
    let s = scenario(&dir, |t| {
        t.replace("vtk: true", "vtk: false")
            .replace(
                "levels: [Crest],",
                "levels: [Crest, Lambda(0.27), Pockets(k: 1, theory_lambda: 1.0)],",
            )
            .replace("f_over_w: [1.0, 3.0],", "f_over_w: [1.0, 1.5, 3.0, 10.0],")
    });
    let run = |lanes: &str, threads: &str| with_lanes(&s, &dir, lanes, threads);
    let alone = run("off", "2");
    assert_eq!(alone.len(), 37, "{alone:?}");
    assert_eq!(run("on", "2"), alone);
    assert_eq!(run("on", "1"), alone);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn distribution_searches_in_lanes_give_the_rows_of_searches_trial_by_trial() {
    // A sampled bed's DEM thresholds: every pocket's searches share one pool's lanes, each
    // trial in its own pocket's scene (its own bed, grain and step), the bed with a floor the
    // lanes leave to the engines. The rows are those of the same searches one trial at a time.
    let dir = temp("lanes_distribution");
    let source = std::fs::read_to_string(root().join("scenarios/distribution_dem100.ron")).unwrap();
    let scenarios = root().join("scenarios");
    let source = source
        .replace("Path(\"", &format!("Path(\"{}/", scenarios.display()))
        .replace("pockets: 100", "pockets: 12")
        .replace("seeds: 5", "seeds: 2");
    let s = dir.join("s.ron");
    std::fs::write(&s, source).unwrap();
    let run = |lanes: &str, threads: &str| with_lanes(&s, &dir, lanes, threads);
    let alone = run("off", "2");
    let dem = alone
        .iter()
        .filter(|r| r.iter().any(|c| c == "dem"))
        .count();
    assert_eq!(dem, 24, "12 pockets, 2 levels: {alone:?}");
    assert_eq!(run("on", "2"), alone);
    assert_eq!(run("on", "1"), alone);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut files = vec![];
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files.extend(walk(&p));
        } else {
            files.push(p);
        }
    }
    files
}

#[test]
fn completions_and_man_pages_come_from_the_definition() {
    let out = entrain(&["completions", "bash"]);
    assert!(out.status.success());
    assert!(text(&out.stdout).contains("_entrain"));
    let dir = temp("man");
    let out = entrain(&["man", dir.to_str().unwrap()]);
    assert!(out.status.success());
    let page = std::fs::read_to_string(dir.join("entrain-run.1")).unwrap();
    assert!(page.contains(r"\-\-set"), "{page:.300}");
    assert!(dir.join("entrain.1").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
