//! The electromagnet study's unit tests: classes, calibration, validation, figures.

use super::*;

/// The paper's pocket as the rest of the project builds it: `scenarios/beds/paper.ron`,
/// steel grain (7850 kg/m³).
fn paper_pivot() -> Pivot {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/beds/paper.ron"
    );
    let bed = entrain_bed::load(path).unwrap();
    bed.placement.unwrap().pivot(7850.0, 9.81).unwrap()
}

/// A fresh output folder for one test.
fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("entrain-em-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    dir
}

fn class_rank(row: &Row) -> u8 {
    match row.m.outcome {
        Some(Observed::Below) => 0,
        Some(Observed::Near) => 1,
        Some(Observed::Moved) => 2,
        other => panic!("not a class: {other:?}"),
    }
}

fn is_shot(r: &Row) -> bool {
    matches!(r.id.case, Some(Case::Shot { .. }))
}

/// (1) At every fixed T a larger V² never gives a lower class (nor a lower λ, to the
/// reference's bisection tolerance 1e-12 with slack), and all three classes occur.
#[test]
fn classes_are_monotone_in_v2_at_fixed_duration() {
    let spec = ElectromagnetSpec::default();
    let dir = out_dir("monotone");
    let report = run("em", &spec, &paper_pivot(), &dir).unwrap();
    let shots: Vec<&Row> = report.rows.iter().filter(|r| is_shot(r)).collect();
    assert_eq!(shots.len(), spec.voltages.len() * spec.durations.len());
    for &t in &spec.durations {
        let mut at_t: Vec<&Row> = shots
            .iter()
            .copied()
            .filter(|r| r.m.t_s == Some(t))
            .collect();
        assert_eq!(at_t.len(), spec.voltages.len());
        at_t.sort_by(|a, b| a.m.f_over_w.unwrap().total_cmp(&b.m.f_over_w.unwrap()));
        for w in at_t.windows(2) {
            assert!(
                class_rank(w[1]) >= class_rank(w[0]),
                "{:?} {:?}",
                w[0],
                w[1]
            );
            let lambda = |r: &Row| r.m.lambda_reached.unwrap();
            assert!(lambda(w[1]) >= lambda(w[0]) * (1.0 - 1e-10));
        }
    }
    for class in [Observed::Below, Observed::Near, Observed::Moved] {
        assert!(
            shots.iter().any(|r| r.m.outcome == Some(class)),
            "{class:?} missing"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// (2) With the default design (5 near-critical shots over 7.6–86 V², 2100 frames/s for
/// 60 ms, σ = 80 µm = 1 % of d on x and z), the fitted c lies within 0.5 % of the true c
/// and its 95 % interval covers it. Why 0.5 %: the ignored `timing_and_monte_carlo` (100
/// seeds of this design) measured 0.20 % rms per fitted force, 0.087 % rms for c (the mean
/// of five ratios, ≈ 0.20 %/√5) and 0.23 % at worst, with the interval covering the true c
/// in 98 of 100 seeds; 0.5 % is ≈ 6 rms, so it fails for a biased fit, a wrong unit or a
/// broken tracker, never by chance. This seed: −0.043 %.
#[test]
fn noisy_tracking_recovers_the_magnet_constant() {
    let spec = ElectromagnetSpec::default();
    let dir = out_dir("calibration");
    let report = run("em", &spec, &paper_pivot(), &dir).unwrap();
    let rel = report.c_fitted / spec.c - 1.0;
    for r in report.rows.iter().filter(|r| !is_shot(r)) {
        eprintln!(
            "{}: error {:+.2e} ({})",
            r.id.key,
            r.m.error.unwrap(),
            r.m.note
        );
    }
    assert!(rel.abs() < 5e-3, "{rel:e}");
    let (lo, hi) = report.c_interval;
    assert!(lo < spec.c && spec.c < hi, "{lo:e} {hi:e}");
    let fit_c = report.rows.last().unwrap();
    assert_eq!(
        (fit_c.id.case, fit_c.id.key.as_str()),
        (Some(Case::FitC), "fit_c")
    );
    assert_eq!(fit_c.m.error, Some(rel));
    std::fs::remove_dir_all(&dir).ok();
}

/// (3) Without noise every fitted force equals c V² to 1e-6 (the fit stops at 1e-10 relative
/// and the tracker samples the fit's own forward model), and c then too.
#[test]
fn zero_noise_fit_is_exact() {
    let spec = ElectromagnetSpec {
        tracking_noise: 0.0,
        ..ElectromagnetSpec::default()
    };
    let dir = out_dir("zero-noise");
    let report = run("em", &spec, &paper_pivot(), &dir).unwrap();
    let fits: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| matches!(r.id.case, Some(Case::FitForce { .. })))
        .collect();
    assert_eq!(fits.len(), spec.tracked);
    for r in fits {
        let e = r.m.error.unwrap();
        assert!(e.abs() < 1e-6, "{}: {e:e}", r.id.key);
    }
    assert!((report.c_fitted / spec.c - 1.0).abs() < 1e-6);
    std::fs::remove_dir_all(&dir).ok();
}

/// (4) Each bad field is refused with a message naming it; the defaults pass; unknown
/// fields are refused by the RON reader and missing ones take their defaults.
#[test]
fn validate_names_the_bad_field() {
    let ok = ElectromagnetSpec::default();
    assert_eq!(validate(&ok), Ok(()));
    type Edit = fn(&mut ElectromagnetSpec);
    let cases: [(&str, Edit); 22] = [
        ("c", |s| s.c = 0.0),
        ("c", |s| s.c = f64::NAN),
        ("voltages", |s| s.voltages = vec![]),
        ("voltages", |s| s.voltages = vec![3.0, 2.0]),
        ("voltages", |s| s.voltages = vec![-1.0, 2.0]),
        ("durations", |s| s.durations = vec![0.01, 0.01]),
        ("durations", |s| s.durations = vec![0.0]),
        ("durations", |s| s.durations = vec![11.0]),
        ("lambda_levels", |s| s.lambda_levels = vec![]),
        ("lambda_levels", |s| s.lambda_levels = vec![0.5, -1.0]),
        ("lambda_levels", |s| s.lambda_levels = vec![1.0; 9]),
        ("tracked", |s| s.tracked = 1),
        ("tracked", |s| s.tracked = 52),
        ("near_critical_max", |s| s.near_critical_max = 0.9),
        ("frame_rate", |s| s.frame_rate = 10.0),
        ("track_window", |s| s.track_window = 0.0),
        ("track_window", |s| s.track_window = 5e-4),
        ("tracking_noise", |s| s.tracking_noise = -1e-5),
        ("tracking_noise", |s| s.tracking_noise = f64::INFINITY),
        ("phase_curves", |s| s.phase_curves = 0),
        ("phase_curves", |s| s.phase_curves = 6),
        ("durations", |s| {
            s.durations = (1..=2000).map(|i| i as f64 * 1e-3).collect()
        }),
    ];
    for (field, edit) in cases {
        let mut spec = ok.clone();
        edit(&mut spec);
        let message = validate(&spec).expect_err(field);
        assert!(
            message.starts_with(&format!("{field}: ")),
            "{field}: {message}"
        );
        assert!(message.contains("must"), "{message}");
    }
    // run refuses it too, as a scenario error naming the field.
    let bad = ElectromagnetSpec {
        tracked: 1,
        ..ok.clone()
    };
    match run("em", &bad, &paper_pivot(), &out_dir("refused")) {
        Err(RunnerError::Scenario { field, .. }) => assert_eq!(field, "tracked"),
        other => panic!("{other:?}"),
    }
    // RON: missing fields default, unknown ones are refused.
    let spec: ElectromagnetSpec = ron::from_str("(c: 2e-3, tracked: 4)").unwrap();
    assert_eq!((spec.c, spec.tracked, spec.voltages.len()), (2e-3, 4, 51));
    assert!(ron::from_str::<ElectromagnetSpec>("(voltage: [5.0])").is_err());
    let back: ElectromagnetSpec = ron::from_str(&ron::to_string(&ok).unwrap()).unwrap();
    assert_eq!(back, ok);
}

/// (5) `run` writes both figures (SVG and PNG) and returns one row per shot plus one per
/// tracked shot plus `fit_c`, with unique keys and the documented columns.
#[test]
fn run_writes_figures_and_all_rows() {
    let spec = ElectromagnetSpec::default();
    let pivot = paper_pivot();
    let dir = out_dir("figures");
    let start = Instant::now();
    let report = run("em", &spec, &pivot, &dir).unwrap();
    eprintln!("run: {:.3} s", start.elapsed().as_secs_f64());
    let grid = spec.voltages.len() * spec.durations.len();
    assert_eq!(report.rows.len(), grid + spec.tracked + 1);
    let mut keys: Vec<&str> = report.rows.iter().map(|r| r.id.key.as_str()).collect();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), report.rows.len());
    for stem in ["fig4_electromagnet", "fig7_phase"] {
        for ext in ["svg", "png"] {
            let path = dir.join(format!("{stem}.{ext}"));
            assert!(report.figures.contains(&path), "{path:?}");
            assert!(std::fs::metadata(&path).unwrap().len() > 1000, "{path:?}");
        }
    }
    let shot = &report.rows[0];
    assert_eq!(
        (shot.id.study.as_str(), shot.id.engine),
        ("em", Engine::Pivot)
    );
    let m = &shot.m;
    assert_eq!((m.pockets, m.converged, m.runs), (None, true, 1));
    assert!(m.dt_s.is_none() && m.error.is_none() && m.note.is_empty());
    let f = spec.c * spec.voltages[0].powi(2);
    let fw = m.f_over_w.unwrap();
    assert!((fw - f / pivot.weight).abs() < 1e-12 * fw);
    assert_eq!(m.t_norm, Some(spec.durations[0] / pivot.free_fall_time()));
    assert_eq!(m.i_norm, Some(fw * m.t_norm.unwrap()));
    assert_eq!(
        report
            .rows
            .iter()
            .filter(|r| matches!(r.id.case, Some(Case::FitForce { .. })))
            .count(),
        spec.tracked
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Timing and the Monte Carlo behind test (2)'s tolerance, by hand:
/// `cargo test --release -p entrain-runner electromagnet -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing_and_monte_carlo() {
    let pivot = paper_pivot();
    let spec = ElectromagnetSpec::default();
    let dir = out_dir("timing");
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        run("em", &spec, &pivot, &dir).unwrap();
        best = best.min(start.elapsed().as_secs_f64());
    }
    eprintln!("run on the paper grid: best of 3 {best:.3} s; figures in {dir:?}");
    let (mut sum2, mut worst, mut covered, mut force2, mut forces) = (0.0, 0.0f64, 0, 0.0, 0);
    let n = 100;
    for seed in 0..n {
        let s = ElectromagnetSpec {
            seed,
            ..spec.clone()
        };
        let r = run("em", &s, &pivot, &dir).unwrap();
        let rel = r.c_fitted / s.c - 1.0;
        sum2 += rel * rel;
        worst = worst.max(rel.abs());
        covered += usize::from(r.c_interval.0 < s.c && s.c < r.c_interval.1);
        for row in r
            .rows
            .iter()
            .filter(|r| matches!(r.id.case, Some(Case::FitForce { .. })))
        {
            let e = row.m.error.unwrap();
            force2 += e * e;
            forces += 1;
        }
    }
    eprintln!(
        "{n} seeds: c rms {:.2e}, worst {worst:.2e}, covered {covered}/{n}; force rms {:.2e}",
        (sum2 / n as f64).sqrt(),
        (force2 / forces as f64).sqrt()
    );
}
