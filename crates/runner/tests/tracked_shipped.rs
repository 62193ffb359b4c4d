//! The shipped Tracked scenario end to end through the runner (`scenarios/tracked.ron`, as
//! `entrain run` runs it, figures on): every example track's fitted pulse against the true
//! pulse written in the track's own first lines by `make_tracks`, the classes against the true
//! λ, c against the true 1.2e-3 N/V², every output file present, and a resumed run recomputing
//! nothing.
//!
//! Tolerance: K = 4 of each fit's stated standard error, as in `tracked_fit.rs` (the stated
//! errors are measured to be right to ~10 % by `entrain-pivot`'s `monte_carlo_of_the_pulse_fit`,
//! so a Gaussian error passes but for a 6e-5 chance, while a wrong axis, unit or model is off by
//! many σ). The true F/W in the files is printed to 6 decimals: its rounding, 5e-7, is far
//! below the smallest σ (2e-3).

mod tracked_common;

use std::collections::HashMap;

use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::load;
use tracked_common::{num, root, table, temp};

const K: f64 = 4.0;

/// The true pulse of a shipped track: F/W, T (s) and λ from its comment lines.
fn truth(file: &str) -> (f64, f64, f64) {
    let text = std::fs::read_to_string(root().join("scenarios").join(file)).unwrap();
    let head: String = text
        .lines()
        .take_while(|l| l.starts_with('#'))
        .collect::<Vec<_>>()
        .join(" ");
    let after = |key: &str| -> f64 {
        let i = head.find(key).unwrap_or_else(|| panic!("{file}: no {key}")) + key.len();
        let s: String = head[i..]
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == 'e' || *c == '-')
            .collect();
        s.parse().unwrap()
    };
    (after("F/W = "), after("T = "), after("lambda = "))
}

/// The paper's classes of λ (the electromagnet study's): below < 0.5 ≤ near < 1 ≤ moved.
fn class(lambda: f64) -> &'static str {
    if lambda < 0.5 {
        "below"
    } else if lambda < 1.0 {
        "near"
    } else {
        "moved"
    }
}

fn results(out: &std::path::Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let headers = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            headers
                .iter()
                .zip(rec.unwrap().iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn the_shipped_scenario_recovers_its_pulses_and_resumes() {
    let dir = temp("shipped");
    let out = dir.join("out");
    let loaded = load(&root().join("scenarios/tracked.ron")).unwrap();
    let mut options = RunOptions {
        out: Some(out.clone()),
        force: true,
        quiet: true,
        ..RunOptions::default()
    };
    let summary = run(&loaded, &options).unwrap();

    for (study, fitted_duration) in [("calibration", false), ("free", true)] {
        for line in table(&out, study) {
            let (fw, t, lambda) = truth(&line["file"]);
            let (f, sf) = (num(&line, "f_over_w"), num(&line, "f_over_w_se"));
            eprintln!(
                "{study}/{}: F/W {f:.5} ± {sf:.1e} (true {fw}, {:+.2} σ), T {:.3} ms (true {:.3}), λ {:.3} (true {lambda}), observed {:.3}",
                line["shot"],
                (f - fw) / sf,
                1e3 * num(&line, "t_s"),
                1e3 * t,
                num(&line, "lambda_model"),
                num(&line, "lambda_observed")
            );
            assert!((f - fw).abs() < K * sf, "{line:?}");
            assert_eq!(line["duration_fitted"], fitted_duration.to_string());
            if fitted_duration {
                let (d, sd) = (num(&line, "t_s"), num(&line, "t_se_s"));
                assert!((d - t).abs() < K * sd, "{line:?}");
            } else {
                assert_eq!(num(&line, "t_s"), t);
            }
            assert_eq!(line["class_model"], class(lambda), "{line:?}");
            // What the frames show: a shot that rocks back shows its whole swing, so its
            // class; one that moves shows the crest crossed only if the frames reach it (the
            // slow 4 V shot is still short of the crest when the 60 ms of frames end).
            match (class(lambda), line["to_landing"].as_str()) {
                ("moved", "true") => assert_eq!(line["class_observed"], "moved"),
                ("moved", _) => assert!(num(&line, "lambda_observed") <= 1.0),
                (c, _) => assert_eq!(line["class_observed"], c, "{line:?}"),
            }
            assert_eq!(line["converged"], "true");
        }
    }

    // c from the seven calibration shots: the true c inside the 95 % interval.
    let rows = results(&out);
    let fit_c: Vec<_> = rows.iter().filter(|r| r["case"] == "fit_c").collect();
    assert_eq!(fit_c.len(), 1, "only the calibration has voltages");
    let get = |k: &str| fit_c[0][k].parse::<f64>().unwrap();
    let (lo, hi) = (get("c_ci95_lo_n_v2"), get("c_ci95_hi_n_v2"));
    eprintln!("c = {:.6e} N/V², 95 % [{lo:.6e}, {hi:.6e}]", get("c_n_v2"));
    assert!(lo < 1.2e-3 && 1.2e-3 < hi);
    assert_eq!(
        rows.iter()
            .filter(|r| r["kind"] == "tracked" && r["case"] == "track")
            .count(),
        10
    );

    // Every output named, and on disk.
    for name in [
        "tracked_calibration.csv",
        "tracked_free.csv",
        "tracked_calibration_fit.svg",
        "tracked_calibration_fit.png",
        "tracked_calibration_c.svg",
        "tracked_calibration_c.png",
        "tracked_calibration_phase.svg",
        "tracked_calibration_phase.png",
        "tracked_free_fit.png",
        "tracked_free_phase.png",
    ] {
        assert!(out.join(name).is_file(), "{name}");
        assert!(summary.files.iter().any(|f| f.ends_with(name)), "{name}");
    }
    assert!(
        !out.join("tracked_free_c.png").exists(),
        "no voltages, no c"
    );

    // A resumed run recomputes nothing: the rows (wall times included) and tables are the same.
    let before = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let tables = std::fs::read_to_string(out.join("tracked_free.csv")).unwrap();
    options.force = false;
    options.resume = true;
    run(&loaded, &options).unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("results.csv")).unwrap(),
        before
    );
    assert_eq!(
        std::fs::read_to_string(out.join("tracked_free.csv")).unwrap(),
        tables
    );
    let _ = std::fs::remove_dir_all(&dir);
}
