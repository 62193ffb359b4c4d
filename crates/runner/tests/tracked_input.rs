//! The Tracked study's bad input: each kind of bad track file is refused by `load` (so by
//! `entrain check` and before `run` writes anything) with the file, the line, the column and
//! what is wrong; and a file that goes bad between `check` and `run` leaves no row, table or
//! figure of the study behind.

mod tracked_common;

use entrain_pivot::electromagnet::{predicted_positions, theta_of_position};
use entrain_runner::RunnerError;
use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::load;
use entrain_runner::studies::tracked::input::MAX_OFF_CIRCLE;
use tracked_common::{paper, scenario, temp};

/// A good track in metres (`t_s,x_m,y_m,z_m`, no noise) of F/W = 1.6 for 9 ms: 61 frames at
/// 2100 frames/s from the pulse start, frame k on line k + 2.
fn good_rows() -> Vec<[String; 4]> {
    let (p, rest) = paper();
    let times: Vec<f64> = (0..=60).map(|k| f64::from(k) / 2100.0).collect();
    predicted_positions(&p, 1.6 * p.weight, 0.009, &times)
        .unwrap()
        .into_iter()
        .zip(&times)
        .map(|((x, z), &t)| {
            let c = rest + x * p.downstream + z * p.up;
            [t, c.x, c.y, c.z].map(|v| format!("{v:.9e}"))
        })
        .collect()
}

fn text(header: &str, rows: &[[String; 4]]) -> String {
    let mut t = format!("{header}\n");
    for r in rows {
        t.push_str(&r.join(","));
        t.push('\n');
    }
    t
}

/// What a bad file must be refused with: line, column, the column's name and a phrase.
struct Expect {
    line: usize,
    column: usize,
    field: &'static str,
    phrase: &'static str,
}

/// Writes `csv` as `shot.csv` beside a scenario whose Tracked study has `options` (RON fields)
/// and checks that loading it fails as `want` says.
fn refused(case: &str, csv: &[u8], options: &str, want: Expect) {
    let dir = temp(case);
    std::fs::write(dir.join("shot.csv"), csv).unwrap();
    let path = scenario(
        &dir,
        &format!(
            "Tracked((name: \"t\", shots: [(file: \"shot.csv\", duration: Some(0.009))], {options}))"
        ),
        false,
    );
    let Err(err) = load(&path) else {
        panic!("{case}: accepted");
    };
    let shown = err.to_string();
    match err {
        RunnerError::Scenario {
            file,
            location,
            field,
            message,
        } => {
            assert!(file.ends_with("shot.csv"), "{case}: {shown}");
            assert_eq!(location, Some((want.line, want.column)), "{case}: {shown}");
            assert_eq!(field, want.field, "{case}: {shown}");
            assert!(message.contains(want.phrase), "{case}: {shown}");
            // What the user reads: the file, line and column, the column's name, the problem.
            let at = format!("shot.csv:{}:{}: {}: ", want.line, want.column, want.field);
            assert!(shown.contains(&at), "{case}: {shown}");
        }
        other => panic!("{case}: {other:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

const HEADER: &str = "t_s,x_m,y_m,z_m";

fn expect(line: usize, column: usize, field: &'static str, phrase: &'static str) -> Expect {
    Expect {
        line,
        column,
        field,
        phrase,
    }
}

#[test]
fn values_that_are_not_finite_numbers_are_refused_where_they_are() {
    let rows = good_rows();
    let with = |row: usize, col: usize, value: &str| {
        let mut r = rows.clone();
        r[row][col] = value.to_string();
        text(HEADER, &r)
    };
    let cases = [
        ("nan", with(5, 1, "NaN"), expect(7, 2, "x_m", "not finite")),
        ("inf", with(6, 3, "inf"), expect(8, 4, "z_m", "not finite")),
        ("empty", with(7, 2, ""), expect(9, 3, "y_m", "empty")),
        (
            "typo",
            with(8, 1, "0.06o1"),
            expect(10, 2, "x_m", "not a number"),
        ),
    ];
    for (case, csv, want) in cases {
        refused(case, csv.as_bytes(), "", want);
    }
}

#[test]
fn times_not_sorted_or_with_gaps_are_refused() {
    let rows = good_rows();
    // Frame 11 stamped with frame 9's time: not after frame 10.
    let mut unsorted = rows.clone();
    unsorted[11][0] = rows[9][0].clone();
    refused(
        "unsorted",
        text(HEADER, &unsorted).as_bytes(),
        "",
        expect(13, 1, "t_s", "not sorted in time"),
    );
    // Frames 20 to 22 missing: frame 23 comes on line 22, four median steps after frame 19.
    let mut gap = rows.clone();
    gap.drain(20..23);
    refused(
        "gap",
        text(HEADER, &gap).as_bytes(),
        "",
        expect(22, 1, "t_s", "a gap"),
    );
    // The same file passes with a gap factor that allows four steps.
    let dir = temp("gap-allowed");
    std::fs::write(dir.join("shot.csv"), text(HEADER, &gap)).unwrap();
    let path = scenario(
        &dir,
        "Tracked((name: \"t\", shots: [(file: \"shot.csv\", duration: Some(0.009))], gap_factor: 4.5))",
        false,
    );
    load(&path).unwrap();
    // With frame numbers every missing frame is a gap; numbers must be whole.
    let frames = |skip: Option<usize>, bad: Option<usize>| {
        let mut t = String::from("frame,x_m,y_m,z_m\n");
        for (k, r) in rows.iter().enumerate() {
            if Some(k) == skip {
                continue;
            }
            let frame = if Some(k) == bad {
                format!("{k}.5")
            } else {
                k.to_string()
            };
            t.push_str(&format!("{frame},{},{},{}\n", r[1], r[2], r[3]));
        }
        t
    };
    let clock = "clock: Frames(rate: 2100.0)";
    refused(
        "missing-frame",
        frames(Some(30), None).as_bytes(),
        clock,
        expect(32, 1, "frame", "frames 30 to 30 are missing"),
    );
    refused(
        "half-frame",
        frames(None, Some(12)).as_bytes(),
        clock,
        expect(14, 1, "frame", "must be integers"),
    );
}

#[test]
fn missing_columns_and_broken_lines_are_refused() {
    let rows = good_rows();
    refused(
        "no-column",
        text("t_s,x_m,y,z_m", &rows).as_bytes(),
        "",
        expect(1, 4, "y_m", "no column named `y_m`"),
    );
    // Named in the study, the same file reads.
    let dir = temp("named");
    std::fs::write(dir.join("shot.csv"), text("t_s,x_m,y,z_m", &rows)).unwrap();
    let path = scenario(
        &dir,
        "Tracked((name: \"t\", shots: [(file: \"shot.csv\", duration: Some(0.009))], positions: Metres(y: \"y\")))",
        false,
    );
    load(&path).unwrap();
    let mut short = text(HEADER, &rows);
    short = short.replacen(&format!(",{}\n", rows[9][3]), "\n", 1);
    refused(
        "short-line",
        short.as_bytes(),
        "",
        expect(11, 1, "line", "this line has 3 fields, the header 4"),
    );
    let mut bytes = text(HEADER, &rows).into_bytes();
    let at = bytes.iter().position(|&b| b == b'\n').unwrap() + 3;
    bytes[at] = 0xff;
    refused("not-utf8", &bytes, "", expect(2, 1, "line", "not UTF-8"));
    // Comment lines count as lines: an error after them names the line a reader sees.
    let mut commented = format!("# a camera's export\n# with two comment lines\n{HEADER}\n");
    let mut r = rows.clone();
    r[3][1] = "x".into();
    commented.push_str(&text(HEADER, &r)[HEADER.len() + 1..]);
    refused(
        "commented",
        commented.as_bytes(),
        "",
        expect(7, 2, "x_m", "not a number"),
    );
}

#[test]
fn units_that_do_not_fit_are_refused() {
    let rows = good_rows();
    let scaled = |col: usize, factor: f64| {
        let mut r = rows.clone();
        for row in &mut r {
            let v: f64 = row[col].parse().unwrap();
            row[col] = format!("{:.9e}", v * factor);
        }
        r
    };
    // Millimetres for metres: the centre 60 mm… read as 60 m from the pocket's rest.
    let mut mm = rows.clone();
    for c in 1..4 {
        for (row, s) in mm.iter_mut().zip(scaled(c, 1e3)) {
            row[c] = s[c].clone();
        }
    }
    refused(
        "mm",
        text(HEADER, &mm).as_bytes(),
        "",
        expect(2, 2, "x_m", "the units do not fit"),
    );
    // Milliseconds for seconds: frames 0.48 "s" apart cannot resolve the rolling.
    refused(
        "ms",
        text(HEADER, &scaled(0, 1e3)).as_bytes(),
        "",
        expect(3, 1, "t_s", "is the time in ms"),
    );
    // Positions in a frame 5 mm off the bed's (origin `Rest`): off the rolling circle.
    let mut off = rows.clone();
    for row in &mut off {
        let v: f64 = row[3].parse().unwrap();
        row[3] = format!("{:.9e}", v + 5e-3);
    }
    refused(
        "origin",
        text(HEADER, &off).as_bytes(),
        "",
        expect(2, 2, "x_m", "from the rolling axis"),
    );
    // A pixel scale 50 times too large: the start of the roll is stretched along the tangent
    // at rest, off the rolling circle. Which frame is first refused follows from the geometry
    // (the axis at (R cos θ0, −R sin θ0) from rest): the first more than MAX_OFF_CIRCLE R off,
    // and it comes before the stretched track reaches the landing angle.
    let (p, _) = paper();
    let times: Vec<f64> = (0..=60).map(|k| f64::from(k) / 2100.0).collect();
    let moved = predicted_positions(&p, 1.6 * p.weight, 0.009, &times).unwrap();
    let mut px = String::from("frame,u,v\n");
    for (k, (x, z)) in moved.iter().enumerate() {
        px.push_str(&format!(
            "{k},{:.3},{:.3}\n",
            300.0 + x / 2e-5,
            200.0 - z / 2e-5
        ));
    }
    let k = 1e-3 / 2e-5;
    let (s0, c0) = p.theta0.sin_cos();
    let first = moved
        .iter()
        .position(|&(x, z)| {
            let r = (k * x - p.path_radius * c0).hypot(k * z + p.path_radius * s0);
            (r / p.path_radius - 1.0).abs() > MAX_OFF_CIRCLE
        })
        .unwrap();
    assert!(
        moved[..first]
            .iter()
            .all(|&(x, z)| theta_of_position(&p, k * x, k * z) < p.theta_landing)
    );
    refused(
        "scale",
        px.as_bytes(),
        "positions: Pixels(scale: 1e-3, u_axis: Downstream, v_axis: Down), clock: Frames(rate: 2100.0), origin: FirstFrame",
        expect(first + 2, 2, "u", "from the rolling axis"),
    );
    // The same file at its true scale reads.
    let dir = temp("true-scale");
    std::fs::write(dir.join("shot.csv"), &px).unwrap();
    load(&scenario(
        &dir,
        "Tracked((name: \"t\", shots: [(file: \"shot.csv\", duration: Some(0.009))], positions: Pixels(scale: 2e-5, u_axis: Downstream, v_axis: Down), clock: Frames(rate: 2100.0), origin: FirstFrame))",
        false,
    ))
    .unwrap();
}

#[test]
fn too_few_samples_are_refused() {
    let rows = good_rows();
    refused(
        "four",
        text(HEADER, &rows[..4]).as_bytes(),
        "",
        expect(5, 1, "t_s", "too few samples: 4"),
    );
    // A window of 2 ms leaves five frames: enough for the force, not for force and duration.
    let dir = temp("window");
    std::fs::write(dir.join("shot.csv"), text(HEADER, &rows)).unwrap();
    let study = |duration: &str| {
        format!(
            "Tracked((name: \"t\", shots: [(file: \"shot.csv\"{duration})], window: Some(0.002)))"
        )
    };
    load(&scenario(&dir, &study(", duration: Some(0.009)"), false)).unwrap();
    let e = load(&scenario(&dir, &study(""), false))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("shot.csv:62:1: t_s: too few samples: 5") && e.contains("needs at least 10"),
        "{e}"
    );
}

#[test]
fn a_missing_file_is_refused_at_its_line_in_the_scenario() {
    let dir = temp("missing");
    let path = scenario(
        &dir,
        "Tracked((\n    name: \"t\",\n    shots: [(file: \"nowhere.csv\")],\n))",
        false,
    );
    let e = load(&path).unwrap_err().to_string();
    assert!(
        e.contains("s.ron:8:20: studies[0].shots[0].file") && e.contains("cannot read"),
        "{e}"
    );
}

/// A file that goes bad after `check` passed: `run` reads every file before it fits any, so
/// the study leaves no row in `results.csv`, no table and no figure.
#[test]
fn a_file_gone_bad_before_the_run_leaves_nothing_half_written() {
    let dir = temp("half");
    let rows = good_rows();
    std::fs::write(dir.join("good.csv"), text(HEADER, &rows)).unwrap();
    std::fs::write(dir.join("shot.csv"), text(HEADER, &rows)).unwrap();
    let path = scenario(
        &dir,
        "Tracked((name: \"t\", shots: [(file: \"good.csv\", duration: Some(0.009)), (file: \"shot.csv\", duration: Some(0.009))]))",
        true,
    );
    let loaded = load(&path).unwrap();
    let mut bad = rows.clone();
    bad[40][1] = "NaN".into();
    std::fs::write(dir.join("shot.csv"), text(HEADER, &bad)).unwrap();
    let out = dir.join("out");
    let options = RunOptions {
        out: Some(out.clone()),
        force: true,
        quiet: true,
        ..RunOptions::default()
    };
    let e = run(&loaded, &options).unwrap_err().to_string();
    assert!(e.contains("shot.csv:42:2: x_m:"), "{e}");
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(results.lines().count(), 1, "{results}");
    for f in std::fs::read_dir(&out).unwrap() {
        let name = f.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with("tracked_"), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
