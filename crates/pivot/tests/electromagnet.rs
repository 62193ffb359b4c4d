//! The electromagnet experiment (paper §3): the forward sweep and its classes, the trajectory fit
//! of the force, the fit of c, and the Student-t quantiles behind its confidence interval.

use entrain_pivot::electromagnet::{
    Class, Electromagnet, Grid, fit_constant, fit_force, position_at, predicted_positions,
    student_t_cdf, student_t_quantile, sweep,
};
use entrain_pivot::exact::{End, Integrator, Options};
use entrain_pivot::impulse::Normal;
use entrain_pivot::{ClosedForm, Forcing, Pivot, PivotError, Pocket, Setting, reference, simulate};

/// Illustrative magnet constant (the paper gives none): 2.5 V is just above the static threshold.
const C: f64 = 1.2e-3;

/// The paper's pocket: equal 8 mm spheres, steel grain (7850 kg/m³), flow along +x.
fn pivot() -> Pivot {
    let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
    Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 7850.0).unwrap()).unwrap()
}

/// The paper's grid: 51 voltages 2.5–15 V by 0.25 V; 24 durations 3–21 ms by 2, 25–73 ms by 4, 75.
#[test]
fn paper_grid_follows_section_3() {
    let g = Grid::paper();
    assert_eq!(g.voltages.len(), 51);
    assert_eq!((g.voltages[0], g.voltages[50]), (2.5, 15.0));
    // 0.25 V steps are exact in binary: the grid is exact.
    assert!(g.voltages.windows(2).all(|w| w[1] - w[0] == 0.25));
    let ms: Vec<f64> = g.durations.iter().map(|d| (d * 1e3).round()).collect();
    let mut expected: Vec<f64> = (3..=21).step_by(2).map(f64::from).collect();
    expected.extend((25..=73).step_by(4).map(f64::from));
    expected.push(75.0);
    assert_eq!(ms, expected);
    // Durations in seconds to rounding (1e-15 s is ~10 ulps of 75 ms).
    for (d, m) in g.durations.iter().zip(&ms) {
        assert!((d - m * 1e-3).abs() < 1e-15);
    }
    assert!(Grid::new(g.voltages.clone(), g.durations.clone()).is_ok());
}

/// λ and the class never decrease with V at fixed T, nor with T at fixed V, over the paper's grid;
/// all three classes occur. Slack 1e-10 relative: the reference bisects λ to 1e-12.
#[test]
fn classes_are_monotone_in_voltage_and_duration() {
    let p = pivot();
    let g = Grid::paper();
    let r = sweep(&p, &Electromagnet::new(C).unwrap(), &g).unwrap();
    let nt = g.durations.len();
    assert_eq!(r.len(), g.voltages.len() * nt);
    let at = |i: usize, j: usize| &r[i * nt + j];
    for i in 0..g.voltages.len() {
        for j in 0..nt {
            let x = at(i, j);
            assert_eq!((x.voltage, x.duration), (g.voltages[i], g.durations[j]));
            assert!((x.force - C * x.voltage * x.voltage).abs() <= 1e-15 * x.force);
            assert!(x.lambda.is_finite() && x.lambda >= 0.0);
            assert_eq!(x.class, Class::of(x.lambda));
            if j + 1 < nt {
                let y = at(i, j + 1);
                assert!(y.lambda >= x.lambda * (1.0 - 1e-10), "{x:?} {y:?}");
                assert!(y.class >= x.class);
            }
            if i + 1 < g.voltages.len() {
                let y = at(i + 1, j);
                assert!(y.lambda >= x.lambda * (1.0 - 1e-10), "{x:?} {y:?}");
                assert!(y.class >= x.class);
            }
        }
    }
    for class in [Class::Below, Class::Near, Class::Moved] {
        assert!(r.iter().any(|x| x.class == class), "{class:?} missing");
    }
}

/// Along every voltage, the class changes where the exact critical durations for λ = 0.5 and 1
/// fall between grid durations. Both are exact to ~1e-12 and no grid duration lies that close.
#[test]
fn class_boundaries_bracket_the_exact_critical_durations() {
    let p = pivot();
    let g = Grid::paper();
    let r = sweep(&p, &Electromagnet::new(C).unwrap(), &g).unwrap();
    let nt = g.durations.len();
    for (i, &v) in g.voltages.iter().enumerate() {
        let f = C * v * v;
        let row = &r[i * nt..(i + 1) * nt];
        for (lambda, class) in [(0.5, Class::Near), (1.0, Class::Moved)] {
            let t_cr = reference::rectangular_duration(&p, f, lambda).unwrap();
            for x in row {
                assert_eq!(x.class >= class, x.duration >= t_cr, "{x:?}, T_cr = {t_cr}");
            }
        }
    }
}

/// λ of a rectangular pulse by Eq. 5 inverted: [sinh(T/τ) ΣF_θ]² / (2 W ρ_θ (−ΣF_ξ)).
fn closed_form_lambda(cf: &ClosedForm, force: f64, duration: f64) -> f64 {
    let drive = cf.sum_f_theta(force);
    if drive <= 0.0 {
        return 0.0;
    }
    let stiff = cf.minus_sum_f_xi(force);
    let tau = (cf.lever_arm() * cf.pivot.modified_mass / stiff).sqrt();
    ((duration / tau).sinh() * drive).powi(2) / (2.0 * cf.pivot.weight * cf.rho_theta() * stiff)
}

/// The exact classes are ordered like the closed form's: wherever the closed form's λ is below 1,
/// the exact λ is at least as large (Eq. 5 under-predicts the mobility of sub-critical pulses on
/// this grid), so where the classes differ the exact one is higher; and they differ on few
/// points. Measured: 39 of 1224 points (3.2 %), at the class boundaries, most at the lowest
/// voltages where Eq. 5's linearisation is worst (at 2.75 V up to two classes apart: exact
/// λ = 1.18 against 0.46). The bound 5 % leaves margin while a mis-scaled force or duration (ms for
/// s) would fail at most points.
#[test]
fn exact_classes_are_consistent_with_the_closed_form() {
    let p = pivot();
    let g = Grid::paper();
    let r = sweep(&p, &Electromagnet::new(C).unwrap(), &g).unwrap();
    let cf = ClosedForm::new(p);
    // The inversion itself, against ClosedForm::duration (bisection to 1e-13: 1e-9 is loose).
    let t = cf.duration(3.0 * p.weight, 0.7).unwrap();
    assert!((closed_form_lambda(&cf, 3.0 * p.weight, t) - 0.7).abs() < 1e-9);
    let mut differ = 0;
    for x in &r {
        let lc = closed_form_lambda(&cf, x.force, x.duration);
        let cc = Class::of(lc);
        if cc != x.class {
            differ += 1;
            assert!(x.class > cc, "{x:?}: closed form λ = {lc}");
        }
        if lc < 1.0 {
            assert!(x.lambda >= lc, "{x:?}: closed form λ = {lc}");
        }
    }
    eprintln!("classes differ at {differ} of {} points", r.len());
    assert!((differ as f64) < 0.05 * r.len() as f64, "{differ}");
}

/// Forces at or below the static threshold give λ = 0 and class Below, whatever the duration.
#[test]
fn below_the_static_threshold_nothing_moves() {
    let p = pivot();
    let fs = p.static_threshold() * p.weight;
    let v_s = (fs / C).sqrt();
    let g = Grid::new(
        vec![0.0, 2.0, v_s * (1.0 - 1e-12)],
        vec![0.003, 0.075, 10.0],
    )
    .unwrap();
    for x in sweep(&p, &Electromagnet::new(C).unwrap(), &g).unwrap() {
        assert_eq!((x.lambda, x.class), (0.0, Class::Below), "{x:?}");
    }
    // 2.5 V is just above it (the illustrative c's calibration).
    let f = Electromagnet::new(C).unwrap().force(2.5);
    assert!(f > fs && f < 1.05 * fs);
}

/// Centre positions along downstream and up agree with the pivot's geometry,
/// P(θ) = Q + R(−cos θ ŝ + sin θ û), to rounding (1e-15 m ~ 10 ulps of the 7 mm radius).
#[test]
fn positions_follow_the_rolling_geometry() {
    let p = pivot();
    let centre =
        |th: f64| p.axis_point + p.path_radius * (-th.cos() * p.downstream + th.sin() * p.up);
    for th in [
        p.theta0,
        p.theta0 + 1e-6,
        1.4,
        p.theta_crest,
        p.theta_landing,
    ] {
        let d = centre(th) - centre(p.theta0);
        let (x, z) = position_at(&p, th);
        assert!((x - d.dot(p.downstream)).abs() < 1e-15, "{th}");
        assert!((z - d.dot(p.up)).abs() < 1e-15, "{th}");
    }
}

/// Frames of the paper's camera: 2100 per second for 60 ms, t = 0 at the pulse start.
fn frames() -> Vec<f64> {
    (0..=126).map(|k| f64::from(k) / 2100.0).collect()
}

/// The exact trajectory at the frame times, independently of `fit_force`'s interpolation: one run
/// per frame ending exactly on it, at a tighter tolerance (rtol 1e-12). A pulse of duration
/// min(t, T) agrees with the full pulse up to t.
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

/// Five V² over the paper's Fig. 7 range (13–175 V²).
const WIDE: [f64; 5] = [13.0, 25.0, 50.0, 100.0, 175.0];
/// Five V² at its low end (3.6–5.5 V), where the Moved boundary runs through the longer pulses.
const NARROW: [f64; 5] = [13.0, 16.0, 20.0, 25.0, 30.0];

/// (V², F = c V², T) with T = 1.1 × the exact critical duration, so every trajectory is just
/// above λ = 1 (λ ≈ 1.2).
fn near_critical_pulses(p: &Pivot, v2s: &[f64]) -> Vec<(f64, f64, f64)> {
    v2s.iter()
        .map(|&v2| {
            let f = C * v2;
            (
                v2,
                f,
                1.1 * reference::rectangular_duration(p, f, 1.0).unwrap(),
            )
        })
        .collect()
}

/// Without noise the fit recovers the force to 1e-6 (measured ≤ 5e-10: the truth and the fit use
/// different step sequences and the fit's Hermite interpolation, both good to ~1e-9 in θ).
#[test]
fn zero_noise_fit_recovers_the_force() {
    let p = pivot();
    for (v2, f, pulse) in near_critical_pulses(&p, &WIDE) {
        let samples = truth(&p, f, pulse, &frames());
        let fit = fit_force(&p, &samples, pulse).unwrap();
        let rel = (fit.force / f - 1.0).abs();
        eprintln!(
            "V² = {v2}: |F_fit/F − 1| = {rel:.1e}, rms = {:.1e} m",
            fit.rms
        );
        assert!(rel < 1e-6, "V² = {v2}: {rel:e}");
        assert!(fit.rms < 1e-9 * p.diameter, "{}", fit.rms);
    }
    // The fit's forward model itself against the independent truth, at every frame: 3e-11 m
    // (measured 9e-12 m ≈ 1.3e-9 R: Hermite cubics on steps taken at rtol 1e-10).
    let (_, f, pulse) = near_critical_pulses(&p, &WIDE)[2];
    let times = frames();
    let predicted = predicted_positions(&p, f, pulse, &times).unwrap();
    for (&(t, x, z), &(px, pz)) in truth(&p, f, pulse, &times).iter().zip(&predicted) {
        assert!((x - px).abs() < 3e-11 && (z - pz).abs() < 3e-11, "t = {t}");
    }
}

/// Synthetic experiment of §3.2: trajectories of F = c V² tracked at 2100 frames/s for 60 ms with
/// seeded Gaussian noise of 1 % of d on x and z; each force is fitted, then c.
///
/// Tolerance from the ignored `monte_carlo_of_the_constant_fit` (100 seeds, this design): the
/// per-force error is 0.19 % rms (80 µm noise on 127 frames of a 2.5 mm travel), c's 0.09 % rms
/// and 0.22 % at worst; |c_fit − c|/c < 0.5 % is ~5.5 rms. The 95 % interval covered the true c
/// for 97 of the 100 seeds (nominal 95); this seed's interval must cover it.
///
/// The voltages span 13–30 V², not the paper's 13–175: the fitted forces' errors are about
/// proportional to F, and over a wide V² range the ordinary through-origin interval, which
/// assumes equal errors, under-covers (73 of 100 seeds for 13–175 V²).
#[test]
fn noisy_trajectories_recover_the_magnet_constant() {
    let p = pivot();
    let sigma = 0.01 * p.diameter;
    let mut noise = Normal::new(2008);
    let mut pairs = Vec::new();
    for (v2, f, pulse) in near_critical_pulses(&p, &NARROW) {
        let samples: Vec<(f64, f64, f64)> = truth(&p, f, pulse, &frames())
            .into_iter()
            .map(|(t, x, z)| (t, x + sigma * noise.sample(), z + sigma * noise.sample()))
            .collect();
        let fit = fit_force(&p, &samples, pulse).unwrap();
        // The residual is the noise: rms distance ≈ σ√2 (to ~10 % with 254 coordinates).
        assert!(
            (fit.rms / (sigma * 2f64.sqrt()) - 1.0).abs() < 0.1,
            "{}",
            fit.rms
        );
        eprintln!("V² = {v2}: F_fit/F − 1 = {:+.2e}", fit.force / f - 1.0);
        pairs.push((v2, fit.force));
    }
    let fit = fit_constant(&pairs).unwrap();
    let rel = (fit.c / C - 1.0).abs();
    eprintln!(
        "c = {:.6e} (true {C:e}): |Δc|/c = {rel:.1e}, se/c = {:.1e}, CI95 = ({:.6e}, {:.6e})",
        fit.c,
        fit.standard_error / fit.c,
        fit.ci95.0,
        fit.ci95.1
    );
    assert_eq!(fit.n, 5);
    assert!(fit.ci95.0 < C && C < fit.ci95.1, "{fit:?}");
    assert!(rel < 0.005, "{rel:e}");
}

/// Least squares through the origin on a hand example: c = Σxy/Σx² = 28.5/14,
/// se = √(Σr²/(n−1)/Σx²) = 0.0387956446114… (computed separately), t_{0.975,2} = 0.95/√0.04875
/// (the ν = 2 quantile in closed form). Tolerance 1e-12: a few roundings of O(1) sums.
#[test]
fn constant_fit_matches_a_hand_computation() {
    let fit = fit_constant(&[(1.0, 2.1), (2.0, 3.9), (3.0, 6.2)]).unwrap();
    let t = 0.95 / 0.04875f64.sqrt();
    assert!((fit.c - 28.5 / 14.0).abs() < 1e-12);
    assert!((fit.standard_error - 0.038_795_644_611_429_38).abs() < 1e-12);
    assert!((fit.ci95.0 - (fit.c - t * fit.standard_error)).abs() < 1e-12);
    assert!((fit.ci95.1 - (fit.c + t * fit.standard_error)).abs() < 1e-12);
    assert_eq!(fit.n, 3);
    // An exact line: c exactly, zero width.
    let exact = fit_constant(&[(13.0, 13.0 * C), (50.0, 50.0 * C), (175.0, 175.0 * C)]).unwrap();
    assert!((exact.c / C - 1.0).abs() < 1e-15 && exact.standard_error < 1e-15 * C);
}

/// Student-t quantiles against tables (4 decimals: tolerance 1e-4, the tables' rounding is 5e-5)
/// and the closed forms for ν = 1 (Cauchy: tan(π(p − ½))) and ν = 2 ((2p − 1)/√(2p(1 − p))) to
/// 1e-10 relative (bisection to 1e-12, CDF by continued fraction to ~1e-15).
#[test]
fn student_t_quantiles_match_tables_and_closed_forms() {
    for (p, dof, table) in [
        (0.975, 1.0, 12.7062),
        (0.975, 2.0, 4.3027),
        (0.975, 5.0, 2.5706),
        (0.975, 10.0, 2.2281),
        (0.975, 30.0, 2.0423),
        (0.975, 100.0, 1.9840),
        (0.995, 1.0, 63.6567),
        (0.995, 5.0, 4.0321),
        (0.995, 30.0, 2.7500),
        (0.95, 4.0, 2.1318),
    ] {
        let q = student_t_quantile(p, dof).unwrap();
        assert!(
            (q - table).abs() < 1e-4,
            "t({p}, {dof}) = {q}, table {table}"
        );
    }
    for p in [0.6, 0.9, 0.975, 0.999] {
        let cauchy = (std::f64::consts::PI * (p - 0.5)).tan();
        let q1 = student_t_quantile(p, 1.0).unwrap();
        assert!((q1 / cauchy - 1.0).abs() < 1e-10, "{p}: {q1} vs {cauchy}");
        let two = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
        let q2 = student_t_quantile(p, 2.0).unwrap();
        assert!((q2 / two - 1.0).abs() < 1e-10, "{p}: {q2} vs {two}");
        // Symmetry.
        assert!(
            (student_t_quantile(1.0 - p, 3.0).unwrap() + student_t_quantile(p, 3.0).unwrap()).abs()
                < 1e-10
        );
    }
    // The CDF against ν = 2's closed form 1/2 + t/(2√(2 + t²)) to 1e-13.
    for t in [-3.0_f64, -0.5, 0.0, 0.7, 4.0, 40.0] {
        let exact = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
        assert!(
            (student_t_cdf(t, 2.0).unwrap() - exact).abs() < 1e-13,
            "{t}"
        );
    }
}

/// Bad inputs are errors, never panics or NaN.
#[test]
fn bad_inputs_are_errors() {
    let p = pivot();
    let ok = [(0.0, 0.0, 0.0), (0.001, 1e-5, 0.0), (0.002, 4e-5, 1e-6)];
    // Too few samples, unsorted or repeated times, non-finite values, negative time.
    assert!(matches!(
        fit_force(&p, &ok[..2], 0.01),
        Err(PivotError::BadInput { .. })
    ));
    let mut unsorted = ok;
    unsorted.swap(1, 2);
    assert!(matches!(
        fit_force(&p, &unsorted, 0.01),
        Err(PivotError::BadSeries { index: 2, .. })
    ));
    let mut repeated = ok;
    repeated[2].0 = repeated[1].0;
    assert!(fit_force(&p, &repeated, 0.01).is_err());
    for k in 0..3 {
        let mut nan = ok;
        match k {
            0 => nan[1].0 = f64::NAN,
            1 => nan[1].1 = f64::INFINITY,
            _ => nan[1].2 = f64::NAN,
        }
        assert!(matches!(
            fit_force(&p, &nan, 0.01),
            Err(PivotError::BadSeries { index: 1, .. })
        ));
    }
    let mut early = ok;
    early[0].0 = -1e-3;
    assert!(fit_force(&p, &early, 0.01).is_err());
    assert!(fit_force(&p, &ok, 0.0).is_err());
    assert!(fit_force(&p, &ok, f64::NAN).is_err());
    assert!(predicted_positions(&p, 0.02, 0.01, &[0.0, f64::NAN]).is_err());
    // The constant fit.
    assert!(fit_constant(&[(1.0, 1.0)]).is_err());
    assert!(fit_constant(&[]).is_err());
    assert!(fit_constant(&[(0.0, 1.0), (0.0, 2.0)]).is_err());
    assert!(fit_constant(&[(1.0, f64::NAN), (2.0, 2.0)]).is_err());
    assert!(fit_constant(&[(1e200, 1.0), (1e200, 2.0)]).is_err());
    // The magnet, the grid, the sweep.
    for c in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(Electromagnet::new(c).is_err());
    }
    assert!(Grid::new(vec![], vec![0.01]).is_err());
    assert!(Grid::new(vec![5.0], vec![]).is_err());
    assert!(Grid::new(vec![f64::NAN], vec![0.01]).is_err());
    assert!(Grid::new(vec![5.0], vec![0.0]).is_err());
    let bad = Grid {
        voltages: vec![5.0],
        durations: vec![-0.01],
    };
    assert!(sweep(&p, &Electromagnet::new(C).unwrap(), &bad).is_err());
    assert!(sweep(&p, &Electromagnet { c: f64::NAN }, &Grid::paper()).is_err());
    // The t distribution.
    for (q, dof) in [
        (0.0, 3.0),
        (1.0, 3.0),
        (f64::NAN, 3.0),
        (0.9, 0.0),
        (0.9, f64::NAN),
    ] {
        assert!(student_t_quantile(q, dof).is_err(), "{q} {dof}");
    }
    assert!(student_t_cdf(f64::NAN, 3.0).is_err());
}

/// The measurement behind the c-fit tolerances: 100 seeds of the synthetic experiment for the
/// narrow and the paper's wide V² range; coverage of the 95 % interval and the error of c.
/// Ignored (~2 s); run with `--ignored --nocapture`. Asserts only what the docs above rely on
/// loosely: coverage ≥ 90 % and worst error < 0.5 % for the narrow design.
#[test]
#[ignore = "measurement, ~2 s"]
fn monte_carlo_of_the_constant_fit() {
    let p = pivot();
    let sigma = 0.01 * p.diameter;
    for (name, set) in [("narrow", NARROW), ("wide", WIDE)] {
        let pulses = near_critical_pulses(&p, &set);
        let truths: Vec<_> = pulses
            .iter()
            .map(|&(_, f, t)| truth(&p, f, t, &frames()))
            .collect();
        let (mut cover, mut errs, mut force_errs) = (0, Vec::new(), Vec::new());
        for seed in 0..100u64 {
            let mut noise = Normal::new(seed);
            let mut pairs = Vec::new();
            for (k, &(v2, f, pulse)) in pulses.iter().enumerate() {
                let s: Vec<_> = truths[k]
                    .iter()
                    .map(|&(t, x, z)| (t, x + sigma * noise.sample(), z + sigma * noise.sample()))
                    .collect();
                let fit = fit_force(&p, &s, pulse).unwrap();
                force_errs.push(fit.force / f - 1.0);
                pairs.push((v2, fit.force));
            }
            let fit = fit_constant(&pairs).unwrap();
            if fit.ci95.0 < C && C < fit.ci95.1 {
                cover += 1;
            }
            errs.push((fit.c / C - 1.0).abs());
        }
        let rms = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt();
        let worst = errs.iter().fold(0.0_f64, |m, &e| m.max(e));
        eprintln!(
            "{name}: coverage {cover}/100, force error {:.2e} rms, c error {:.2e} rms, {worst:.2e} worst",
            rms(&force_errs),
            rms(&errs)
        );
        if name == "narrow" {
            assert!(cover >= 90 && worst < 0.005);
        }
    }
}

/// The relative-error fit is the mean of F/V² with the t interval of that mean: by hand.
#[test]
fn relative_constant_fit_by_hand() {
    use entrain_pivot::electromagnet::fit_constant_relative;
    let pairs = [(10.0, 0.0121), (40.0, 0.0476), (160.0, 0.1936)];
    let ratios = [0.00121, 0.00119, 0.00121];
    let mean = ratios.iter().sum::<f64>() / 3.0;
    let sd = (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    let fit = fit_constant_relative(&pairs).unwrap();
    // Closed-form arithmetic on five numbers: rounding only.
    assert!((fit.c - mean).abs() < 1e-15);
    assert!((fit.standard_error - sd / 3f64.sqrt()).abs() < 1e-15);
    // t_{0.975, 2} = 4.302653 (tables).
    assert!((fit.ci95.1 - fit.c - 4.302_653 * fit.standard_error).abs() < 1e-6 * fit.c);
    assert!(fit_constant_relative(&[(0.0, 1.0), (1.0, 1.0)]).is_err());
}

/// The tracked angle inverts the position on the rolling circle to rounding (1e-12 rad), from
/// rest to the landing, and a point off the circle takes the angle of its nearest circle point.
#[test]
fn the_tracked_angle_inverts_the_position() {
    use entrain_pivot::electromagnet::{position_at, theta_of_position};
    let pivot = pivot();
    for k in 0..=20 {
        let theta = pivot.theta0 + (pivot.theta_landing - pivot.theta0) * k as f64 / 20.0;
        let (x, z) = position_at(&pivot, theta);
        assert!(
            (theta_of_position(&pivot, x, z) - theta).abs() < 1e-12,
            "{k}"
        );
        // Radially off the circle by 1 % of R: the same angle.
        let (s, c) = theta.sin_cos();
        let out = 0.01 * pivot.path_radius;
        let back = theta_of_position(&pivot, x - out * c, z + out * s);
        assert!((back - theta).abs() < 1e-12, "{k}: {back} vs {theta}");
    }
}
