//! Impulse events (paper Eq. 1), the impulse criterion against the exact model, and the seeded
//! turbulent-record generator.

use entrain_pivot::exact::{Options, critical_duration};
use entrain_pivot::impulse::{Criterion, TurbulentRecord, compare, impulse_events};
use entrain_pivot::{ClosedForm, Pivot, PivotError, Pocket, Series, Setting, Shape};

/// The paper's pocket: equal 8 mm spheres, steel grain (7850 kg/m³), flow along +x.
fn pivot() -> Pivot {
    let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
    Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 7850.0).unwrap()).unwrap()
}

fn series(times: &[f64], forces: &[f64]) -> Series {
    Series::new(times.to_vec(), forces.to_vec()).unwrap()
}

/// Rounding of sums of a few O(1) terms: 1e-12 is ~1e4 ulps, far below any wrong formula.
const EXACT: f64 = 1e-12;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// A rectangle with steep linear edges and a triangle: durations and impulses from geometry.
#[test]
fn events_of_rectangles_and_triangles_are_exact() {
    let fc = 1.0;
    // Rectangle: 0 → 3 N over [1, 1.001], 3 N to 2, 3 → 0 over [2, 2.001].
    // Triangle: 0 at 4, peak 5 N at 5, 0 at 6.
    let s = series(
        &[0.0, 1.0, 1.001, 2.0, 2.001, 4.0, 5.0, 6.0, 7.0],
        &[0.0, 0.0, 3.0, 3.0, 0.0, 0.0, 5.0, 0.0, 0.0],
    );
    let ev = impulse_events(&s, fc).unwrap();
    assert_eq!(ev.len(), 2);
    // Rectangle: F = 1 at a third of each edge; each edge piece above is (1+3)/2 · (2/3)·1e-3.
    let edge = 1e-3 / 3.0;
    let start = 1.0 + edge;
    let end = 2.0 + 2.0 * edge;
    let impulse = 2.0 * 0.5 * (1.0 + 3.0) * (2.0 * edge) + 3.0 * 0.999;
    assert!(close(ev[0].start, start, EXACT), "{:?}", ev[0]);
    assert!(close(ev[0].duration, end - start, EXACT), "{:?}", ev[0]);
    assert!(close(ev[0].impulse, impulse, EXACT), "{:?}", ev[0]);
    assert_eq!(ev[0].peak, 3.0);
    // Triangle: F > 1 for |t − 5| < 0.8, impulse 2 · (1 + 5)/2 · 0.8 = 4.8.
    assert!(close(ev[1].start, 4.2, EXACT), "{:?}", ev[1]);
    assert!(close(ev[1].duration, 1.6, EXACT), "{:?}", ev[1]);
    assert!(close(ev[1].impulse, 4.8, EXACT), "{:?}", ev[1]);
    assert!(close(ev[1].end(), 5.8, EXACT));
    assert!(close(ev[1].mean_force(), 3.0, EXACT));
    assert_eq!(ev[1].peak, 5.0);
}

/// Crossings are linear interpolations inside a segment; a sample exactly at F_cr is not above.
#[test]
fn crossings_are_interpolated_and_the_level_is_strict() {
    // 0 → 4 → 0 over unit steps, level 1: above on (0.25, 1.75), impulse 2 · (1+4)/2 · 0.75.
    let ev = impulse_events(&series(&[0.0, 1.0, 2.0], &[0.0, 4.0, 0.0]), 1.0).unwrap();
    assert_eq!(ev.len(), 1);
    assert!(close(ev[0].start, 0.25, EXACT));
    assert!(close(ev[0].duration, 1.5, EXACT));
    assert!(close(ev[0].impulse, 3.75, EXACT));
    // Uneven steps: 0.5 → 2.5 over [0, 0.2] crosses 1 at 0.05; 2.5 → 0 over [0.2, 1.2] at 0.8.
    let ev = impulse_events(&series(&[0.0, 0.2, 1.2], &[0.5, 2.5, 0.0]), 1.0).unwrap();
    assert!(close(ev[0].start, 0.05, EXACT), "{:?}", ev[0]);
    assert!(close(ev[0].end(), 0.8, EXACT), "{:?}", ev[0]);
    assert!(close(
        ev[0].impulse,
        0.5 * 3.5 * 0.15 + 0.5 * 3.5 * 0.6,
        EXACT
    ));
    // Touching F_cr at a sample splits the record into two events meeting there.
    let ev = impulse_events(
        &series(&[0.0, 1.0, 2.0, 3.0, 4.0], &[0.0, 3.0, 1.0, 3.0, 0.0]),
        1.0,
    )
    .unwrap();
    assert_eq!(ev.len(), 2);
    assert!(close(ev[0].end(), 2.0, EXACT) && close(ev[1].start, 2.0, EXACT));
    assert!(close(ev[0].impulse, ev[1].impulse, EXACT));
    // Never above: no event; a flat record at the level: none either.
    assert!(
        impulse_events(&series(&[0.0, 1.0], &[0.5, 0.9]), 1.0)
            .unwrap()
            .is_empty()
    );
    assert!(
        impulse_events(&series(&[0.0, 1.0], &[1.0, 1.0]), 1.0)
            .unwrap()
            .is_empty()
    );
}

/// A record that starts (and ends) above F_cr gives events clipped at its ends.
#[test]
fn events_open_at_the_record_ends_are_clipped() {
    // 2 N from t = 0.5 to 1, falling to 0 at 2 (crossing 1 N at 1.5); rising from 3 to 4 at 5.
    let s = series(&[0.5, 1.0, 2.0, 3.0, 5.0], &[2.0, 2.0, 0.0, 0.0, 4.0]);
    let ev = impulse_events(&s, 1.0).unwrap();
    assert_eq!(ev.len(), 2);
    assert!(close(ev[0].start, 0.5, EXACT), "{:?}", ev[0]);
    assert!(close(ev[0].duration, 1.0, EXACT));
    assert!(close(
        ev[0].impulse,
        2.0 * 0.5 + 0.5 * (2.0 + 1.0) * 0.5,
        EXACT
    ));
    // Second: crosses 1 N at 3.5, clipped at 5.
    assert!(close(ev[1].start, 3.5, EXACT), "{:?}", ev[1]);
    assert!(close(ev[1].end(), 5.0, EXACT));
    assert!(close(ev[1].impulse, 0.5 * (1.0 + 4.0) * 1.5, EXACT));
    assert_eq!(ev[1].peak, 4.0);
    // Entirely above: one event spanning the record.
    let ev = impulse_events(&series(&[0.0, 1.0, 2.0], &[3.0, 5.0, 3.0]), 1.0).unwrap();
    assert_eq!(ev.len(), 1);
    assert!(close(ev[0].duration, 2.0, EXACT) && close(ev[0].impulse, 8.0, EXACT));
}

/// Bad series and bad levels are refused with the error that says what is wrong.
#[test]
fn bad_series_and_levels_are_errors() {
    assert!(matches!(
        Series::new(vec![0.0, 1.0, 1.0], vec![0.0, 1.0, 2.0]),
        Err(PivotError::BadSeries { index: 2, .. })
    ));
    assert!(matches!(
        Series::new(vec![0.0, 1.0], vec![0.0, f64::NAN]),
        Err(PivotError::BadSeries { index: 1, .. })
    ));
    assert!(matches!(
        Series::new(vec![0.0], vec![0.0]),
        Err(PivotError::BadInput { .. })
    ));
    let s = series(&[0.0, 1.0], &[0.0, 2.0]);
    for bad in [f64::NAN, -1.0, f64::INFINITY] {
        assert!(matches!(
            impulse_events(&s, bad),
            Err(PivotError::OutOfRange { .. })
        ));
    }
    assert!(Criterion::exact(pivot(), 0.0).is_err());
    assert!(Criterion::closed_form(pivot(), f64::NAN).is_err());
    let c = Criterion::exact(pivot(), 1.0).unwrap();
    assert!(c.critical_impulse(0.0).is_err());
    assert!(c.critical_impulse(f64::NAN).is_err());
}

/// A single rectangular pulse as a record: the criterion and the exact model agree just above
/// and just below the critical duration.
///
/// Margin ±1e-3 in T: the exact thresholds are good to 1e-9 and the integrator's λ to ~1e-10
/// (docs/theory.md), so the verdicts cannot flip from numerical error, while a criterion that
/// compared the wrong impulse (e.g. the closed form's, 10–30 % off here) would.
#[test]
fn single_pulse_criterion_agrees_with_the_exact_model() {
    let (p, f, t_cr) = pulse_setup();
    let criterion = Criterion::exact(p, 1.0).unwrap();
    let level = p.static_threshold() * p.weight;
    for (factor, entrains) in [(1.0 + 1e-3, true), (1.0 - 1e-3, false)] {
        let t = t_cr * factor;
        // Series::at is zero outside the record: [0, T] at F is the rectangular pulse.
        let record = series(&[0.0, t], &[f, f]);
        let cmp = compare(&criterion, &record, level, &Options::default()).unwrap();
        assert_eq!(cmp.predictions.len(), 1);
        let pred = cmp.predictions[0];
        assert!(close(pred.event.duration, t, EXACT));
        assert!(close(pred.event.impulse, f * t, EXACT));
        assert_eq!(pred.predicted, entrains, "T/T_cr = {factor}: {pred:?}");
        assert_eq!(
            cmp.reached, entrains,
            "T/T_cr = {factor}: λ = {}",
            cmp.outcome.lambda
        );
        assert_eq!(cmp.crest_time.is_some(), entrains);
        assert!(cmp.agrees());
        if entrains {
            // The grain crosses the crest after the pulse: the event precedes it.
            assert!(cmp.crest_time.unwrap() > t);
            assert_eq!(cmp.crest_event, Some(0));
            assert_eq!(cmp.first_predicted, Some(0));
        } else {
            assert_eq!(cmp.crest_event, None);
            assert_eq!(cmp.first_predicted, None);
        }
        // I_cr(T)/I − 1 = F_cr(T)/F − 1 ≈ (d ln F_cr/d ln T)·(T/T_cr − 1): between 0 (long
        // pulses, F_cr flat) and 1e-3 (the short-pulse limit, F_cr ∝ 1/T), plus O(1e-6).
        let rel = (pred.critical_impulse - f * t).abs() / (f * t);
        eprintln!("T/T_cr = {factor}: |I_cr/I − 1| = {rel:e}");
        assert!(rel > 1e-6 && rel < 1.001e-3, "{rel:e}");
    }
}

/// The closed-form criterion is consistent with the closed form's own critical duration.
///
/// Margin ±1e-6 in T: ClosedForm::force inverts Eq. 5 to 1e-13, so the verdict flips exactly at
/// the closed form's T(F) up to ~1e-13; 1e-6 is still "slightly" and far above that.
#[test]
fn closed_form_criterion_flips_at_the_closed_form_duration() {
    let p = pivot();
    let criterion = Criterion::closed_form(p, 1.0).unwrap();
    let f = 3.0 * p.weight;
    let t_cf = ClosedForm::new(p).duration(f, 1.0).unwrap();
    let level = p.static_threshold() * p.weight;
    for (factor, entrains) in [(1.0 + 1e-6, true), (1.0 - 1e-6, false)] {
        let t = t_cf * factor;
        let ev = impulse_events(&series(&[0.0, t], &[f, f]), level).unwrap();
        let pred = criterion.assess(&ev).unwrap();
        assert_eq!(pred[0].predicted, entrains, "{factor}: {:?}", pred[0]);
    }
}

/// Two pulses close together, the first sub-critical, the second super-critical: the criterion
/// singles out the second, and the exact model crosses the crest after it.
///
/// Pulse 1 is 0.3 T_cr (λ ≈ 0.1); pulse 2, 2 ms later while the grain is still up, is 1.5 T_cr
/// (λ ≈ 2 on its own). Factors of 2–3 from the threshold leave no room for numerical doubt.
#[test]
fn the_crossing_is_attributed_to_the_right_event() {
    let (p, f, t_cr) = pulse_setup();
    let criterion = Criterion::exact(p, 1.0).unwrap();
    let (t1, t2, s2) = (0.3 * t_cr, 1.5 * t_cr, 0.3 * t_cr + 0.002);
    let ramp = 1e-7;
    let record = series(
        &[0.0, t1, t1 + ramp, s2 - ramp, s2, s2 + t2],
        &[f, f, 0.0, 0.0, f, f],
    );
    let level = p.static_threshold() * p.weight;
    let cmp = compare(&criterion, &record, level, &Options::default()).unwrap();
    assert_eq!(cmp.predictions.len(), 2);
    assert!(!cmp.predictions[0].predicted && cmp.predictions[1].predicted);
    assert_eq!(cmp.first_predicted, Some(1));
    assert!(cmp.reached && cmp.agrees(), "λ = {}", cmp.outcome.lambda);
    let tc = cmp.crest_time.unwrap();
    assert!(tc > s2 + t2, "crest at {tc}");
    assert_eq!(cmp.crest_event, Some(1));
}

/// The same two pulses 0.3 s apart, after the grain has fallen back and settled: the second
/// should still entrain (λ ≈ 2). Regression: `exact::simulate` once held θ at θ0 on the return but
/// kept θ' (≈ −5 rad/s), so the second pulse first had to cancel the stale return speed and
/// reached only λ ≈ 0.83.
#[test]
fn a_settled_grain_entrains_on_a_later_pulse() {
    let (p, f, t_cr) = pulse_setup();
    let criterion = Criterion::exact(p, 1.0).unwrap();
    let (t1, t2, s2) = (0.5 * t_cr, 1.5 * t_cr, 0.3);
    let ramp = 1e-7;
    let record = series(
        &[0.0, t1, t1 + ramp, s2 - ramp, s2, s2 + t2],
        &[f, f, 0.0, 0.0, f, f],
    );
    let level = p.static_threshold() * p.weight;
    let cmp = compare(&criterion, &record, level, &Options::default()).unwrap();
    assert!(cmp.reached && cmp.agrees(), "λ = {}", cmp.outcome.lambda);
    assert_eq!(cmp.crest_event, Some(1));
}

/// The pocket, a force of 2 W and its exact critical duration for λ = 1 (to 1e-10).
fn pulse_setup() -> (Pivot, f64, f64) {
    let p = pivot();
    let f = 2.0 * p.weight;
    let t_cr = critical_duration(
        &p,
        Shape::Rectangular,
        f,
        1.0,
        &Options::decide_only(),
        1e-10,
    )
    .unwrap();
    (p, f, t_cr)
}

fn record(seed: u64) -> TurbulentRecord {
    TurbulentRecord {
        mean_force: 0.01,
        intensity: 0.3,
        integral_time: 0.01,
        dt: 0.001,
        duration: 200.0,
        seed,
    }
}

/// The generator's statistics: X has mean 0, variance 1 and autocorrelation e^{−k dt/τ}; the force
/// has the requested mean. Each within 4 standard errors of an AR(1) sequence of N samples with
/// ρ = e^{−dt/τ} (Priestley 1981 §5.3):
/// - mean: SE² = (1/N)(1 + ρ)/(1 − ρ);
/// - variance: SE² = (2/N)(1 + ρ²)/(1 − ρ²);
/// - lag-k autocorrelation (Bartlett): SE² = (1/N)[(1 + ρ²)(1 − ρ^{2k})/(1 − ρ²) − 2k ρ^{2k}];
/// - force mean: SE² = Var(F)/N · (1 + ρ)/(1 − ρ), Var(F) = (m/(1+I²))² (4I² + 2I⁴) while u > 0
///   (the force's own correlation is below ρ, so this bound is conservative).
///
/// 4 SE: a false failure has probability ~6e-5 per check, while a wrong decay (e.g. e^{−dt/2τ})
/// or an unscaled force misses by hundreds of SE.
#[test]
fn generator_statistics_match_the_ornstein_uhlenbeck_process() {
    let rec = record(2024);
    let x = rec.fluctuation().unwrap();
    let n = x.len() as f64;
    assert_eq!(x.len(), 200_001);
    let rho = (-rec.dt / rec.integral_time).exp();
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let se_mean = ((1.0 + rho) / (1.0 - rho) / n).sqrt();
    let se_var = (2.0 / n * (1.0 + rho * rho) / (1.0 - rho * rho)).sqrt();
    assert!(mean.abs() < 4.0 * se_mean, "mean {mean} (SE {se_mean})");
    assert!((var - 1.0).abs() < 4.0 * se_var, "var {var} (SE {se_var})");
    for k in [1usize, 5, 10, 30] {
        let r = x[..x.len() - k]
            .iter()
            .zip(&x[k..])
            .map(|(a, b)| (a - mean) * (b - mean))
            .sum::<f64>()
            / n
            / var;
        let rk = rho.powi(k as i32);
        let kf = k as f64;
        let se = (((1.0 + rho * rho) * (1.0 - rk * rk) / (1.0 - rho * rho) - 2.0 * kf * rk * rk)
            / n)
            .sqrt();
        assert!((r - rk).abs() < 4.0 * se, "lag {k}: {r} vs {rk} (SE {se})");
    }
    let s = rec.generate().unwrap();
    let i2 = rec.intensity * rec.intensity;
    let f_mean = s.forces().iter().sum::<f64>() / n;
    let var_f = (rec.mean_force / (1.0 + i2)).powi(2) * (4.0 * i2 + 2.0 * i2 * i2);
    let se_f = (var_f / n * (1.0 + rho) / (1.0 - rho)).sqrt();
    assert!(
        (f_mean - rec.mean_force).abs() < 4.0 * se_f,
        "force mean {f_mean} (SE {se_f})"
    );
    // The force is the drag law of the fluctuation, sample by sample (rounding only: 1e-15).
    for (k, (&f, &xk)) in s.forces().iter().zip(&x).enumerate().step_by(997) {
        let u = 1.0 + rec.intensity * xk;
        let expected = rec.mean_force * u * u.abs() / (1.0 + i2);
        assert!(
            (f - expected).abs() <= 1e-15 * expected.abs().max(1e-300),
            "{k}"
        );
        assert!(close(s.times()[k], k as f64 * rec.dt, EXACT));
    }
}

/// The same seed gives the same record bit for bit; another seed a different one.
#[test]
fn generator_is_deterministic_for_a_seed() {
    let short = |seed| TurbulentRecord {
        duration: 1.0,
        ..record(seed)
    };
    let a = short(7).generate().unwrap();
    let b = short(7).generate().unwrap();
    let c = short(8).generate().unwrap();
    assert_eq!(a, b);
    assert_ne!(a.forces(), c.forces());
    assert_eq!(a.times().len(), 1001);
    // Zero intensity: a constant record at the mean.
    let flat = TurbulentRecord {
        intensity: 0.0,
        ..short(1)
    }
    .generate()
    .unwrap();
    assert!(flat.forces().iter().all(|&f| f == 0.01));
}

/// Bad generator parameters are errors, not panics or empty records.
#[test]
fn generator_rejects_bad_parameters() {
    let ok = record(1);
    let bad = [
        TurbulentRecord { dt: 0.0, ..ok },
        TurbulentRecord { dt: f64::NAN, ..ok },
        TurbulentRecord {
            duration: 0.5 * ok.dt,
            ..ok
        },
        TurbulentRecord {
            integral_time: -1.0,
            ..ok
        },
        TurbulentRecord {
            intensity: -0.1,
            ..ok
        },
        TurbulentRecord {
            mean_force: f64::INFINITY,
            ..ok
        },
        TurbulentRecord {
            duration: 1e9,
            dt: 1e-3,
            ..ok
        },
    ];
    for b in bad {
        assert!(b.generate().is_err(), "{b:?}");
    }
}

/// On a turbulent record the comparison runs end to end: events are disjoint and ordered, their
/// impulses exceed F_cr · T_i, and when the exact grain crosses the crest the attributed event
/// starts before the crossing.
#[test]
fn turbulent_record_comparison_is_consistent() {
    let p = pivot();
    let rec = TurbulentRecord {
        mean_force: 0.3 * p.weight,
        intensity: 0.4,
        integral_time: 0.005,
        dt: 2e-4,
        duration: 2.0,
        seed: 11,
    };
    let s = rec.generate().unwrap();
    let level = p.static_threshold() * p.weight;
    let criterion = Criterion::exact(p, 1.0).unwrap();
    let cmp = compare(&criterion, &s, level, &Options::default()).unwrap();
    assert!(!cmp.predictions.is_empty());
    eprintln!(
        "turbulent: {} events, first predicted {:?}, exact λ = {:.3}, crest {:?} in event {:?}",
        cmp.predictions.len(),
        cmp.first_predicted,
        cmp.outcome.lambda,
        cmp.crest_time,
        cmp.crest_event
    );
    for w in cmp.predictions.windows(2) {
        assert!(w[0].event.end() <= w[1].event.start);
    }
    for pr in &cmp.predictions {
        assert!(pr.event.impulse > level * pr.event.duration);
        assert!(pr.event.peak > level);
        assert!(pr.critical_impulse.is_finite() && pr.critical_impulse > 0.0);
    }
    if let (Some(tc), Some(i)) = (cmp.crest_time, cmp.crest_event) {
        assert!(cmp.predictions[i].event.start <= tc);
    }
    assert_eq!(cmp.crest_time.is_some(), cmp.crest_event.is_some());
}
