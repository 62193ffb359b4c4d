//! Hostile but fair input, and interrupted work (issue 17): each input that used to hang, abort
//! or write outside the output folder is refused by `check` at once (exit 2, the field named),
//! two runs never share a folder, a resume refuses a changed scenario, and a run stopped by a
//! signal — politely or not — resumes to the uninterrupted result.

use entrain_base::scratch::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_entrain"));
    c.current_dir(root());
    c
}

fn entrain(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("hostile-{name}"))
}

/// Every input of the report is refused by `check` in well under a second (each used to hang
/// for minutes or abort), with exit code 2 and the field it is about.
#[test]
fn absurd_values_are_refused_at_once_with_their_field() {
    let cases: [(&str, &str); 13] = [
        ("studies[0].f_over_w=[1e306]", "studies[0].f_over_w"),
        ("control.max_time_tff=1e12", "studies[0]"),
        ("studies[1].duration_tff=1e308", "studies[1]"),
        ("studies[1].t_norm=1e308", "studies[1]"),
        ("control.settle_s=1e12", "studies"),
        ("control.step=Auto(safety: 1e-300)", "studies[0]"),
        ("control.step=Fixed(1e-3)", "control.step"),
        ("gravity=5e-324", "gravity"),
        ("density=1e-320", "density"),
        ("studies[0].levels=[Lambda(1e-320)]", "studies[0].levels"),
        ("studies[1].sample_tff=1e-7", "studies[1]"),
        ("studies[0].t_norm=[1e308]", "studies[0]"),
        // The stability limit assumes one contact per missing neighbour: 2³² of them took 9 s.
        ("control.coordination=4294967296", "coordination"),
    ];
    for (set, field) in cases {
        let start = Instant::now();
        let out = entrain(&["check", "scenarios/tutorial.ron", "--set", set]);
        let e = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {e}");
        assert!(e.contains(&format!(": {field}:")), "{set}: {e}");
        assert!(!e.contains("panicked"), "{set}: {e}");
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "{set}: {:?}",
            start.elapsed()
        );
    }
    // The theory study's count and the exact model's force.
    let theory = entrain(&[
        "check",
        "scenarios/paper.ron",
        "--set",
        "studies[0].f_over_w=(0.4, 25.0, 4294967296)",
    ]);
    assert_eq!(theory.status.code(), Some(2));
    assert!(text(&theory.stderr).contains("studies[0].f_over_w"));
}

/// The limits on work are lifted by `--allow-large`, not the ranges of physical values.
#[test]
fn allow_large_lifts_the_work_limits_only() {
    let args = [
        "check",
        "scenarios/tutorial.ron",
        "--set",
        "studies[1].sample_tff=1e-6",
    ];
    assert_eq!(entrain(&args).status.code(), Some(2));
    let mut lifted = args.to_vec();
    lifted.push("--allow-large");
    let out = entrain(&lifted);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("warning: this scenario writes about"));
    let out = entrain(&[
        "check",
        "scenarios/tutorial.ron",
        "--set",
        "gravity=1e9",
        "--allow-large",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// Study names become file names: a name that leaves the folder is refused; so are an empty
/// output folder and more threads than make sense.
#[test]
fn names_and_folders_stay_inside() {
    for name in [
        "\"../../../../escaped_run\"",
        "\"/x/abs\"",
        "\"a/b\"",
        "\".hidden\"",
        "\"\"",
    ] {
        let set = format!("studies[1].name={name}");
        let out = entrain(&["check", "scenarios/tutorial.ron", "--set", &set]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        assert!(text(&out.stderr).contains("studies[1].name"), "{name}");
    }
    let out = entrain(&[
        "check",
        "scenarios/tutorial.ron",
        "--set",
        "outputs.dir=Some(\"\")",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("outputs.dir"));
    let out = entrain(&[
        "run",
        "scenarios/tutorial.ron",
        "--threads",
        "100000",
        "--out",
        "/nonexistent",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--threads 100000"));
}

/// A `results.csv` that is a link is replaced, not followed: the file it points to is untouched.
#[test]
fn a_linked_results_file_is_not_followed() {
    let dir = temp("link");
    let elsewhere = dir.join("precious.txt");
    std::fs::write(&elsewhere, "keep me").unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("results.csv")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("results.csv.tmp")).unwrap();
    let s = small(&dir, 1);
    let run = entrain(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    assert_eq!(std::fs::read_to_string(&elsewhere).unwrap(), "keep me");
    assert!(
        !std::fs::symlink_metadata(out.join("results.csv"))
            .unwrap()
            .is_symlink()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scenario of threshold points on the tutorial's bed, `n` forces (each ~0.2–0.5 s of DEM).
fn small(dir: &Path, n: usize) -> PathBuf {
    let forces: Vec<String> = (0..n)
        .map(|i| format!("{:.2}", 1.0 + 0.37 * i as f64))
        .collect();
    let text = std::fs::read_to_string(root().join("scenarios/tutorial.ron"))
        .unwrap()
        .replace(
            "Path(\"contacts/table1.ron\")",
            &format!(
                "Path(\"{}\")",
                root().join("scenarios/contacts/table1.ron").display()
            ),
        )
        .replace(
            "f_over_w: [1.0, 3.0]",
            &format!("f_over_w: [{}]", forces.join(", ")),
        )
        .replace("engines: [Dem, Pivot, ClosedForm]", "engines: [Dem, Pivot]")
        .replace("vtk: true", "vtk: false");
    let path = dir.join("small.ron");
    std::fs::write(&path, text).unwrap();
    path
}

fn start(s: &Path, out: &Path, extra: &[&str]) -> Child {
    bin()
        .args([
            "run",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "1",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The rows of a results file without their wall times, sorted (a resumed file lists the rows
/// done before the interruption first).
fn rows(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let wall = reader
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == "wall_s")
        .unwrap();
    let mut rows: Vec<String> = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            r.iter()
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, c)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    rows.sort();
    rows
}

fn wait_for_rows(out: &Path, n: usize, limit: Duration) {
    let start = Instant::now();
    while start.elapsed() < limit {
        let done = std::fs::read_to_string(out.join("results.csv"))
            .map(|t| t.lines().count().saturating_sub(1))
            .unwrap_or(0);
        if done >= n {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Killed (SIGKILL) after 1, 3 and 5 rows, resumed each time: the rows equal an uninterrupted
/// run's; a second run into a folder a live run holds is refused, and a killed run's lock is
/// taken over; SIGINT stops between units with exit 130 and the rows done kept.
#[test]
fn interrupted_runs_resume_to_the_uninterrupted_result() {
    let dir = temp("resume");
    let s = small(&dir, 8);
    let reference = dir.join("reference");
    let r = start(&s, &reference, &[]).wait_with_output().unwrap();
    assert!(r.status.success(), "{}", text(&r.stderr));
    let expected = rows(&reference);
    assert_eq!(expected.len(), 17);

    let out = dir.join("killed");
    for (k, &after) in [1usize, 3, 5].iter().enumerate() {
        let resume: &[&str] = if k == 0 { &["--force"] } else { &["--resume"] };
        let mut child = start(&s, &out, resume);
        wait_for_rows(&out, after, Duration::from_secs(60));
        if k == 0 {
            // The folder is held: a second run is refused, naming the holder.
            let second = entrain(&[
                "run",
                s.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--resume",
            ]);
            assert_eq!(second.status.code(), Some(2), "{}", text(&second.stderr));
            assert!(text(&second.stderr).contains("being written by another entrain run"));
        }
        child.kill().unwrap();
        child.wait().unwrap();
    }
    // The last kill left its lock: the resume takes it over and finishes.
    assert!(out.join(entrain::runner::outdir::LOCK).exists());
    let done = start(&s, &out, &["--resume"]).wait_with_output().unwrap();
    assert!(done.status.success(), "{}", text(&done.stderr));
    assert_eq!(rows(&out), expected);

    // SIGINT: the units under way finish, the rest wait for --resume.
    let out = dir.join("interrupted");
    let child = start(&s, &out, &["--force"]);
    wait_for_rows(&out, 2, Duration::from_secs(60));
    let pid = child.id().to_string();
    Command::new("kill").args(["-INT", &pid]).status().unwrap();
    let stopped = child.wait_with_output().unwrap();
    assert_eq!(
        stopped.status.code(),
        Some(130),
        "{}",
        text(&stopped.stderr)
    );
    assert!(text(&stopped.stderr).contains("continue with --resume"));
    assert!(!out.join(entrain::runner::outdir::LOCK).exists());
    let done = start(&s, &out, &["--resume"]).wait_with_output().unwrap();
    assert!(done.status.success(), "{}", text(&done.stderr));
    assert_eq!(rows(&out), expected);

    // A scenario edited before the resume is refused, saying what changed.
    let edited = std::fs::read_to_string(&s)
        .unwrap()
        .replace("name: \"crest\",", "name: \"crest\", tolerance: 5e-4,");
    std::fs::write(&s, edited).unwrap();
    let refused = entrain(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    let e = text(&refused.stderr);
    assert!(
        e.contains("the scenario changed") && e.contains("tolerance: 0.001 → 0.0005"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
