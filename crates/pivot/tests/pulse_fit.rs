//! The pulse fit of unknown duration and the fits' standard errors (`pulse_fit`), against an
//! independent truth (one tight run per frame) and against the spread of seeded noisy fits.

use entrain_pivot::electromagnet::{fit_force, position_at};
use entrain_pivot::exact::{End, Integrator, Options};
use entrain_pivot::impulse::Normal;
use entrain_pivot::pulse_fit::{fit_errors, fit_pulse, fit_track_force};
use entrain_pivot::{Forcing, Pivot, PivotError, Pocket, Setting, reference, simulate};

/// The paper's pocket: equal 8 mm spheres, steel grain (7850 kg/m³), flow along +x.
fn pivot() -> Pivot {
    let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
    Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 7850.0).unwrap()).unwrap()
}

/// Frames of the paper's camera: 2100 per second for 60 ms, t = 0 at the pulse start.
fn frames() -> Vec<f64> {
    (0..=126).map(|k| f64::from(k) / 2100.0).collect()
}

/// The exact trajectory at the frame times, independently of the fits' forward model: one run
/// per frame ending exactly on it (a pulse of duration min(t, T) agrees with the whole pulse up
/// to t), at rtol 1e-12, with no interpolation.
fn truth(p: &Pivot, force: f64, pulse: f64, times: &[f64]) -> Vec<(f64, f64, f64)> {
    times
        .iter()
        .map(|&t| {
            if t == 0.0 {
                return (0.0, 0.0, 0.0);
            }
            let options = Options {
                integrator: Integrator::Dopri5 {
                    rtol: 1e-12,
                    atol: 1e-14,
                },
                record: true,
                time_limit: Some((t - pulse).max(0.0)),
                ..Options::default()
            };
            let o = simulate(
                p,
                &Forcing::rectangular(force, t.min(pulse)).unwrap(),
                &options,
            )
            .unwrap();
            let theta = match o.end {
                End::Returned => p.theta0,
                End::Landed => p.theta_landing,
                _ => o.trajectory.last().unwrap().theta,
            };
            let (x, z) = position_at(p, theta);
            (t, x, z)
        })
        .collect()
}

/// (F/W, T) of the shots of these tests: near-critical pulses (1.1 × the exact critical
/// duration for λ = 1, so λ ≈ 1.2) of 9, 15 and 25 ms or so, as the paper's Fig. 7 tracks.
fn shots(p: &Pivot) -> Vec<(f64, f64)> {
    [3.0, 1.6, 1.0]
        .iter()
        .map(|&fw| {
            let f = fw * p.weight;
            (f, 1.1 * reference::rectangular_duration(p, f, 1.0).unwrap())
        })
        .collect()
}

/// The duration range searched: 2 ms to the 60 ms tracked.
const RANGE: (f64, f64) = (0.002, 0.06);

/// Without noise both the force and the duration are recovered to 1e-6 (measured ≤ 2e-8: the
/// truth and the fit's forward model agree to ~1e-9 in θ, and the profile's minimum is found
/// to 1e-8 in T), and the residual is the forward model's error, below 1e-9 d.
#[test]
fn zero_noise_recovers_force_and_duration() {
    let p = pivot();
    for (f, t) in shots(&p) {
        let samples = truth(&p, f, t, &frames());
        let fit = fit_pulse(&p, &samples, RANGE, false).unwrap();
        let (ef, et) = (fit.force / f - 1.0, fit.duration / t - 1.0);
        eprintln!(
            "F/W = {:.3}, T = {:.2} ms: F {ef:+.1e}, T {et:+.1e}, rms {:.1e} m",
            f / p.weight,
            1e3 * t,
            fit.rms
        );
        assert!(ef.abs() < 1e-6 && et.abs() < 1e-6, "{ef:e} {et:e}");
        assert!(fit.rms < 1e-9 * p.diameter, "{}", fit.rms);
        assert!(!fit.at_bound);
    }
}

/// A duration range that excludes the true duration gives its nearer end, flagged; a range
/// where no force fits, and bad ranges, are errors.
#[test]
fn a_range_without_the_duration_is_flagged() {
    let p = pivot();
    let (f, t) = shots(&p)[1];
    let samples = truth(&p, f, t, &frames());
    let fit = fit_pulse(&p, &samples, (0.3 * t, 0.6 * t), false).unwrap();
    assert!(fit.at_bound, "{fit:?}");
    assert!((fit.duration / (0.6 * t) - 1.0).abs() < 1e-4, "{fit:?}");
    assert!(fit_pulse(&p, &samples, (0.01, 0.01), false).is_err());
    assert!(fit_pulse(&p, &samples, (0.0, 0.01), false).is_err());
    assert!(fit_pulse(&p, &samples, (f64::NAN, 0.01), false).is_err());
    // Pulses of a microsecond would need far more than 1000 W to move the grain this far.
    match fit_pulse(&p, &samples, (1e-7, 2e-7), false) {
        Err(PivotError::NoBracket { .. }) => {}
        other => panic!("{other:?}"),
    }
}

/// Noisy tracks of one shot, seeds `seeds`, σ on each of x and z.
fn noisy(truth: &[(f64, f64, f64)], sigma: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let mut noise = Normal::new(seed);
    truth
        .iter()
        .map(|&(t, x, z)| (t, x + sigma * noise.sample(), z + sigma * noise.sample()))
        .collect()
}

/// The standard errors describe the spread of the fits: over 40 seeds of the known-duration fit
/// (σ = 1 % of d on 127 frames), the rms of (F_fit − F)/σ_F lies in [0.75, 1.3] (for 40 unit
/// normals the rms has a standard deviation of ≈ 1/√80 = 0.11: the band is ≈ ±2.5 of it), and
/// the residual estimates σ to 10 % (254 coordinates: ≈ 4.5 % standard deviation).
#[test]
fn force_errors_match_the_spread_of_noisy_fits() {
    let p = pivot();
    let sigma = 0.01 * p.diameter;
    let (f, t) = shots(&p)[1];
    let clean = truth(&p, f, t, &frames());
    let mut z2 = 0.0;
    let seeds = 40;
    for seed in 0..seeds {
        let samples = noisy(&clean, sigma, seed);
        let fit = fit_force(&p, &samples, t).unwrap();
        let e = fit_errors(&p, &samples, fit.force, t, false, false).unwrap();
        assert!((e.residual / sigma - 1.0).abs() < 0.1, "{}", e.residual);
        assert!(e.duration.is_none() && e.correlation.is_none());
        z2 += ((fit.force - f) / e.force).powi(2);
    }
    let rms = (z2 / seeds as f64).sqrt();
    eprintln!("rms of (F_fit − F)/σ_F over {seeds} seeds: {rms:.3}");
    assert!((0.75..1.3).contains(&rms), "{rms}");
}

/// Without an offset and with no sample before the pulse, the track fit is the electromagnet's
/// `fit_force` (the same scan and minimiser; the sums of squares add in another order, so the
/// forces agree to the minimiser's 1e-10, not bit for bit).
#[test]
fn the_track_force_fit_is_fit_force_without_offset() {
    let p = pivot();
    let sigma = 0.01 * p.diameter;
    let (f, t) = shots(&p)[2];
    let samples = noisy(&truth(&p, f, t, &frames()), sigma, 7);
    let a = fit_force(&p, &samples, t).unwrap();
    let b = fit_track_force(&p, &samples, t, false).unwrap();
    assert!((a.force / b.force - 1.0).abs() < 1e-9, "{a:?} {b:?}");
    assert!((a.rms / b.rms - 1.0).abs() < 1e-9);
    assert_eq!(b.offset, (0.0, 0.0));
}

/// Frames before the pulse (t < 0, at rest) and positions measured from a point 0.3 mm off the
/// resting centre: with `offset` the pulse and the offset are recovered without noise (force
/// and duration to 1e-6 as without the offset; the offset to 1e-9 m, the forward model's
/// accuracy times the ~1e2 frames), and the residual is again the model's error alone.
#[test]
fn an_offset_origin_is_fitted_with_the_pulse() {
    let p = pivot();
    let (f, t) = shots(&p)[1];
    let shift = (3e-4, -2e-4);
    let mut times: Vec<f64> = (-10..0).map(|k| f64::from(k) / 2100.0).collect();
    times.extend(frames());
    let after = truth(&p, f, t, &frames());
    let samples: Vec<(f64, f64, f64)> = times
        .iter()
        .map(|&tt| {
            let (x, z) = after
                .iter()
                .find(|s| s.0 == tt)
                .map_or((0.0, 0.0), |s| (s.1, s.2));
            (tt, x + shift.0, z + shift.1)
        })
        .collect();
    let fit = fit_pulse(&p, &samples, RANGE, true).unwrap();
    let (ef, et) = (fit.force / f - 1.0, fit.duration / t - 1.0);
    assert!(ef.abs() < 1e-6 && et.abs() < 1e-6, "{ef:e} {et:e}");
    assert!((fit.offset.0 - shift.0).abs() < 1e-9 && (fit.offset.1 - shift.1).abs() < 1e-9);
    assert!(fit.rms < 1e-9 * p.diameter, "{}", fit.rms);
    // Without the offset the same track fits far worse: the shift is the residual.
    let plain = fit_pulse(&p, &samples, RANGE, false).unwrap();
    assert!(plain.rms > 1e-5, "{}", plain.rms);
    let known = fit_track_force(&p, &samples, t, true).unwrap();
    assert!((known.force / f - 1.0).abs() < 1e-6);
    assert!(fit_track_force(&p, &samples[..5], t, true).is_err());
}

/// The measurement behind the stated errors of the two-parameter fit: 100 seeds of each shot,
/// σ = 1 % of d; with the positions from rest (no offset) and from the mean of ten noisy
/// frames before the pulse (the offset fitted, those frames fitted too): the rms relative
/// errors of F and T, the mean stated errors and the rms of the standardised errors (≈ 1 when
/// the stated errors are right). Ignored (~2 min); run with
/// `cargo test --release -p entrain-pivot --test pulse_fit -- --ignored --nocapture`.
#[test]
#[ignore = "measurement, ~2 min"]
fn monte_carlo_of_the_pulse_fit() {
    let p = pivot();
    let sigma = 0.01 * p.diameter;
    for offset in [false, true] {
        for (f, t) in shots(&p) {
            let clean = truth(&p, f, t, &frames());
            let mut sums = [0.0; 6];
            let n = 100;
            let start = std::time::Instant::now();
            for seed in 0..n {
                let samples = if offset {
                    before_and_after(&clean, sigma, seed)
                } else {
                    noisy(&clean, sigma, seed)
                };
                let fit = fit_pulse(&p, &samples, RANGE, offset).unwrap();
                let e = fit_errors(&p, &samples, fit.force, fit.duration, true, offset).unwrap();
                let et = e.duration.unwrap();
                for (s, v) in sums.iter_mut().zip([
                    (fit.force / f - 1.0).powi(2),
                    (fit.duration / t - 1.0).powi(2),
                    ((fit.force - f) / e.force).powi(2),
                    ((fit.duration - t) / et).powi(2),
                    e.force / f,
                    et / t,
                ]) {
                    *s += v;
                }
            }
            let m: Vec<f64> = sums.iter().map(|s| s / n as f64).collect();
            eprintln!(
                "offset {offset}, F/W = {:.2}, T = {:.2} ms: F rms {:.2e} (stated {:.2e}, z rms {:.2}); T rms {:.2e} (stated {:.2e}, z rms {:.2}); {:.0} ms a fit",
                f / p.weight,
                1e3 * t,
                m[0].sqrt(),
                m[4],
                m[2].sqrt(),
                m[1].sqrt(),
                m[5],
                m[3].sqrt(),
                1e3 * start.elapsed().as_secs_f64() / n as f64
            );
        }
    }
}

/// Ten noisy frames at rest before the pulse, then the noisy track, all measured from the mean
/// of the ten (as a track's `FirstFrame` origin is).
fn before_and_after(clean: &[(f64, f64, f64)], sigma: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let mut noise = Normal::new(seed);
    let mut all: Vec<(f64, f64, f64)> = (-10..0)
        .map(|k| (f64::from(k) / 2100.0, 0.0, 0.0))
        .chain(clean.iter().copied())
        .map(|(t, x, z)| (t, x + sigma * noise.sample(), z + sigma * noise.sample()))
        .collect();
    let (mx, mz) = all[..10]
        .iter()
        .fold((0.0, 0.0), |a, s| (a.0 + s.1 / 10.0, a.1 + s.2 / 10.0));
    for s in &mut all {
        s.1 -= mx;
        s.2 -= mz;
    }
    all
}
