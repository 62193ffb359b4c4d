//! The Tracked study's fits through `run`, against known pulses: synthetic tracks of the exact
//! model computed independently of the fit's forward model (one tight run per frame, no
//! interpolation) with seeded tracking noise, written as a user's files.
//!
//! The stated error of each fit is its standard error from the fit's Jacobian (the table's
//! `f_se_n`, `t_se_s`). That it is the right size is measured, not assumed: `entrain-pivot`'s
//! ignored `monte_carlo_of_the_pulse_fit` (100 seeds of near-critical shots, σ = 1 % of d, with
//! and without the fitted offset) gives the rms of the standardised errors (F_fit − F)/σ_F and
//! (T_fit − T)/σ_T, and `known_durations_state_errors_of_the_right_size` below measures it
//! for the one-parameter fit. Each test asserts |error| < K = 4 σ: for a Gaussian error a false
//! failure has probability 6e-5, while a biased fit — a wrong axis, unit, origin or model — is
//! off by many σ.

mod tracked_common;

use std::path::Path;

use entrain_pivot::reference::rectangular_duration;
use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::load;
use tracked_common::{frames, metres_csv, num, paper, pixels_csv, scenario, table, temp};

/// How many standard errors a fit may be off (see the module's documentation).
const K: f64 = 4.0;
/// Tracking noise: 1 % of the 8 mm grain, on each coordinate (the electromagnet study's).
const SIGMA: f64 = 8e-5;

fn options(out: &Path) -> RunOptions {
    RunOptions {
        out: Some(out.to_path_buf()),
        force: true,
        quiet: true,
        ..RunOptions::default()
    }
}

/// Three near-critical pulses (F/W, T): 1.1 × the exact critical duration for λ = 1 (λ ≈ 1.2)
/// of F/W = 3, 1.6 and 1.0 (T ≈ 4.6, 9.1 and 15.9 ms, the range of the paper's Fig. 7).
fn pulses() -> Vec<(f64, f64)> {
    let (p, _) = paper();
    [3.0, 1.6, 1.0]
        .iter()
        .map(|&fw| {
            (
                fw,
                1.1 * rectangular_duration(&p, fw * p.weight, 1.0).unwrap(),
            )
        })
        .collect()
}

/// Runs a study over `files` (written into a fresh folder) and returns its table.
fn fitted(
    name: &str,
    files: &[(String, String)],
    shots: &str,
    fields: &str,
) -> Vec<std::collections::HashMap<String, String>> {
    let dir = temp(name);
    for (file, text) in files {
        std::fs::write(dir.join(file), text).unwrap();
    }
    let path = scenario(
        &dir,
        &format!("Tracked((name: \"t\", shots: [{shots}], {fields}))"),
        false,
    );
    let out = dir.join("out");
    run(&load(&path).unwrap(), &options(&out)).unwrap();
    let t = table(&out, "t");
    let _ = std::fs::remove_dir_all(&dir);
    t
}

/// Known durations, positions in metres from the pocket's rest: each force within 4 of its
/// standard errors, and those below 1 % (so the test means something: measured 0.2–0.4 %).
#[test]
fn known_durations_recover_the_force_within_its_stated_error() {
    let (p, rest) = paper();
    let mut files = vec![];
    let mut shots = String::new();
    for (k, &(fw, t)) in pulses().iter().enumerate() {
        let name = format!("s{k}.csv");
        let text = metres_csv(
            &p,
            rest,
            (fw * p.weight, t),
            &frames(5),
            SIGMA,
            10 + k as u64,
        );
        files.push((name.clone(), text));
        shots.push_str(&format!("(file: \"{name}\", duration: Some({t})),"));
    }
    let lines = fitted("known", &files, &shots, "");
    for (line, &(fw, _)) in lines.iter().zip(&pulses()) {
        let (f, se) = (num(line, "f_over_w"), num(line, "f_over_w_se"));
        eprintln!(
            "F/W {fw}: fitted {f:.5} ± {se:.1e} ({:+.2} σ)",
            (f - fw) / se
        );
        assert!((f - fw).abs() < K * se, "{line:?}");
        assert!(se < 0.01 * fw, "{se}");
        // The residual is the noise: √2 σ on the 2-D distance, to 10 % (≈ 270 coordinates).
        assert!((num(line, "rms_m") / (SIGMA * 2f64.sqrt()) - 1.0).abs() < 0.1);
        assert_eq!(line["class_model"], "moved");
        assert!(line["t_se_s"].is_empty() && line["duration_fitted"] == "false");
    }
}

/// Unknown durations, image pixels against frame numbers, positions from the first frames (the
/// offset fitted): force and duration each within 4 of their standard errors.
#[test]
fn unknown_durations_recover_force_and_duration_within_their_stated_errors() {
    let (p, _) = paper();
    let mut files = vec![];
    let mut shots = String::new();
    for (k, &(fw, t)) in pulses().iter().enumerate() {
        let name = format!("s{k}.csv");
        let text = pixels_csv(
            &p,
            (fw * p.weight, t),
            &frames(10),
            2e-5,
            SIGMA,
            20 + k as u64,
        );
        files.push((name.clone(), text));
        shots.push_str(&format!("(file: \"{name}\"),"));
    }
    let lines = fitted(
        "unknown",
        &files,
        &shots,
        "positions: Pixels(scale: 2e-5, u_axis: Downstream, v_axis: Down), clock: Frames(rate: 2100.0), origin: FirstFrame",
    );
    for (line, &(fw, t)) in lines.iter().zip(&pulses()) {
        let (f, sf) = (num(line, "f_over_w"), num(line, "f_over_w_se"));
        let (d, sd) = (num(line, "t_s"), num(line, "t_se_s"));
        eprintln!(
            "F/W {fw}, T {:.2} ms: fitted {f:.4} ± {sf:.1e} ({:+.2} σ), {:.3} ± {:.3} ms ({:+.2} σ)",
            1e3 * t,
            (f - fw) / sf,
            1e3 * d,
            1e3 * sd,
            (d - t) / sd
        );
        assert!((f - fw).abs() < K * sf, "{line:?}");
        assert!((d - t).abs() < K * sd, "{line:?}");
        assert_eq!(line["duration_fitted"], "true");
        assert_eq!(line["converged"], "true");
        // F and T trade against each other: the impulse is the better determined.
        assert!(num(line, "correlation_f_t") < -0.5, "{line:?}");
        assert!(num(line, "impulse_se_n_s") / num(line, "impulse_n_s") < sf / f);
    }
}

/// c of F = c V² from five shots of F = c V² (c = 1.2e-3 N/V², 4–8 V, near-critical durations
/// in whole ms): the true c inside the fit's 95 % interval and within 4 standard errors.
#[test]
fn the_magnet_constant_is_recovered() {
    let (p, rest) = paper();
    let c = 1.2e-3;
    let mut files = vec![];
    let mut shots = String::new();
    for (k, v) in [4.0_f64, 5.0, 6.0, 7.0, 8.0].into_iter().enumerate() {
        let f = c * v * v;
        let t = (1e3 * 1.1 * rectangular_duration(&p, f, 1.0).unwrap()).ceil() * 1e-3;
        let name = format!("v{k}.csv");
        files.push((
            name.clone(),
            metres_csv(&p, rest, (f, t), &frames(0), SIGMA, 30 + k as u64),
        ));
        shots.push_str(&format!(
            "(file: \"{name}\", voltage: Some({v}), duration: Some({t})),"
        ));
    }
    let dir = temp("c");
    for (file, text) in &files {
        std::fs::write(dir.join(file), text).unwrap();
    }
    let path = scenario(
        &dir,
        &format!("Tracked((name: \"t\", shots: [{shots}]))"),
        false,
    );
    let out = dir.join("out");
    run(&load(&path).unwrap(), &options(&out)).unwrap();
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let headers = r.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let fit_c = r
        .records()
        .map(Result::unwrap)
        .find(|rec| &rec[col("case")] == "fit_c")
        .unwrap();
    let get = |name: &str| fit_c[col(name)].parse::<f64>().unwrap();
    let (fitted, lo, hi) = (get("c_n_v2"), get("c_ci95_lo_n_v2"), get("c_ci95_hi_n_v2"));
    eprintln!("c = {fitted:.6e}, 95 % [{lo:.6e}, {hi:.6e}]");
    assert!(lo < c && c < hi);
    // The interval is t_{0.975,4} = 2.776 standard errors wide on each side.
    let se = (hi - lo) / (2.0 * 2.776);
    assert!((fitted - c).abs() < K * se);
    assert!(se < 2e-3 * c, "{se}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The one-parameter fit's stated error measured: 30 seeds of each of the three pulses (σ = 1 %
/// of d, known durations, the samples from the pulse start to the landing as the study takes
/// them), through the functions the study calls. The rms of the standardised errors
/// (F_fit − F)/σ_F must be 1 within ±25 %: over n = 90 fits its sampling spread is
/// 1/√(2n) = 7.5 %, so the bound is 3.3 of it, while stated errors of the wrong size (a
/// residual per coordinate mistaken for the 2-D one is off by √2) fail it.
#[test]
fn known_durations_state_errors_of_the_right_size() {
    use entrain_pivot::electromagnet::theta_of_position;
    use entrain_pivot::impulse::Normal;
    use entrain_pivot::pulse_fit::{fit_errors, fit_track_force};
    use tracked_common::{frame_time, truth};

    let (p, _) = paper();
    let times: Vec<f64> = frames(0).into_iter().map(frame_time).collect();
    let (mut sum, mut n) = (0.0, 0);
    for (k, &(fw, t)) in pulses().iter().enumerate() {
        let f = fw * p.weight;
        let clean = truth(&p, f, t, &times);
        let end = clean
            .iter()
            .position(|&(x, z)| theta_of_position(&p, x, z) >= p.theta_landing)
            .map_or(clean.len(), |i| i + 1);
        for seed in 0..30 {
            let mut noise = Normal::new(1000 * k as u64 + seed);
            let samples: Vec<(f64, f64, f64)> = times[..end]
                .iter()
                .zip(&clean)
                .map(|(&tt, &(x, z))| (tt, x + SIGMA * noise.sample(), z + SIGMA * noise.sample()))
                .collect();
            let fit = fit_track_force(&p, &samples, t, false).unwrap();
            let e = fit_errors(&p, &samples, fit.force, t, false, false).unwrap();
            sum += ((fit.force - f) / e.force).powi(2);
            n += 1;
        }
    }
    let rms = (sum / f64::from(n)).sqrt();
    eprintln!("rms of (F_fit − F)/σ_F over {n} fits: {rms:.3}");
    assert!((rms - 1.0).abs() < 0.25, "{rms}");
}
