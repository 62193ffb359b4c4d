//! The Record study against references derived apart from it: an Ornstein–Uhlenbeck record's
//! event rate and mean duration against the sampled process's bivariate-normal law; the exact
//! model (and the DEM) driven by a record of isolated pulses against each pulse alone; the
//! criteria's confusion tables where the answer is known; re-seating; the drag law; the record
//! files' errors with their file, line and column; the critical curve's table against the exact
//! solver; a drive written and read back.

use std::path::Path;

use entrain_pivot::{Forcing, Options, Series, Shape, critical_duration, simulate};

use super::drive::{self, Drive};
use super::input::{self, FlowForce};
use super::score::{self, Critical};
use super::*;
use crate::dem::with_response;
use crate::response::Response;
use crate::scenario::{Loaded, load};
use crate::units::Pulse;
use entrain_base::scratch::Scratch;

fn dir(name: &str) -> Scratch {
    Scratch::new(&format!("record-{name}"))
}

/// The paper's pocket (Table 1 contact, 8 mm steel on 8 mm spheres) with `study` as its only
/// study, written into `dir`.
fn scenario(dir: &Path, study: &str) -> Loaded {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let text = format!(
        r#"(
    name: "record-test",
    density: 7850.0,
    law: Path("{root}/contacts/table1.ron"),
    bed: Path("{root}/beds/paper.ron"),
    control: (step: Auto(safety: 0.8)),
    studies: [{study}],
)"#
    );
    let path = dir.join("scenario.ron");
    std::fs::write(&path, text).unwrap();
    load(&path).unwrap()
}

fn spec_of(l: &Loaded) -> &RecordSpec {
    match &l.scenario.studies[0] {
        crate::studies::Study::Record(s) => s,
        other => panic!("{other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// The Ornstein–Uhlenbeck record's events against the law of the sampled process.

/// The standard normal upper tail Q(x) = ½ erfc(x/√2), by the continued fraction / series of
/// W. J. Cody's rational approximations replaced here by a direct composite Simpson rule on the
/// density (|error| < 1e-12 on [-12, 12]): slow, but independent of anything the code uses.
fn upper_tail(x: f64) -> f64 {
    let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let (lo, hi) = (x, x.max(0.0) + 12.0);
    if hi <= lo {
        return 0.0;
    }
    let n = 4000;
    let h = (hi - lo) / n as f64;
    let mut s = phi(lo) + phi(hi);
    for i in 1..n {
        s += phi(lo + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// Composite Simpson of `f` on [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// The sampled velocity fluctuation is the AR(1) sequence X_{k+1} = ρ X_k + σ ξ_k (ρ = e^{−dt/τ},
/// σ = √(1 − ρ²)), stationary N(0, 1); the force F = s u|u|, u = 1 + i X, is above F_c exactly
/// when X > a = (√(F_c/s) − 1)/i. So, per step:
/// - an event starts with probability P_up = P(X_k ≤ a < X_{k+1}) = ∫_{−∞}^{a} φ(x) Q((a − ρx)/σ) dx;
/// - the record is above F_c, in the linear interpolation of F the events use, for the expected
///   fraction P(both above) + 2 E[(F_1 − F_c)/(F_1 − F_0); X_0 ≤ a < X_1] (the sequence is
///   time-reversible, so down-crossings weigh as up-crossings); P(both above) = Q(a) − P_up.
///
/// Hence the event rate P_up/dt and the mean duration (expected time above)/(expected count).
fn ou_reference(rho: f64, a: f64, s: f64, i: f64, fc: f64, dt: f64) -> (f64, f64) {
    let sigma = (1.0 - rho * rho).sqrt();
    let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let p_up = simpson(
        |x| phi(x) * upper_tail((a - rho * x) / sigma),
        a - 12.0,
        a,
        4000,
    );
    let force = |x: f64| {
        let u = 1.0 + i * x;
        s * u * u.abs()
    };
    // E[fraction; up-crossing]: x0 on (a − 12, a], x1 = ρ x0 + σ d with d > (a − ρ x0)/σ.
    let inner = |x0: f64| {
        let d0 = (a - rho * x0) / sigma;
        let f0 = force(x0);
        simpson(
            |d| {
                let f1 = force(rho * x0 + sigma * d);
                phi(d) * ((f1 - fc) / (f1 - f0)).clamp(0.0, 1.0)
            },
            d0,
            d0 + 12.0,
            1200,
        )
    };
    let e_frac = simpson(|x0| phi(x0) * inner(x0), a - 12.0, a, 2400);
    let above = upper_tail(a) - p_up + 2.0 * e_frac;
    (p_up / dt, above * dt / p_up)
}

/// The Synthetic record's events above the static threshold occur at the rate and last the
/// mean time of the process's law, to four batch standard errors (40 batches of 10 s; the
/// batch means are independent to e^{−10 s/τ}) plus 5e-4 for the reference's quadrature.
#[test]
fn ou_events_have_the_rate_and_duration_of_their_law() {
    let d = dir("ou");
    let (mean, intensity, tau, dt, length): (f64, f64, f64, f64, f64) =
        (0.2, 0.5, 0.01, 5e-4, 400.0);
    let l = scenario(
        &d,
        &format!(
            "Record((name: \"ou\", engines: [Pivot], record: Synthetic((mean_f_over_w: {mean}, intensity: {intensity}, integral_time_s: {tau}, duration_s: {length}, dt_s: {dt}, seed: 11))))"
        ),
    );
    let ctx = &l.context;
    let spec = spec_of(&l);
    let loads = input::load(ctx, &spec.record, &spec.flow).unwrap();
    let frame = Frame::of(ctx, spec);
    let level = score::Level::new(&frame, &loads, ctx.pivot.static_threshold()).unwrap();
    let w = ctx.units.weight;
    let fc = ctx.pivot.static_threshold() * w;
    let s = mean * w / (1.0 + intensity * intensity);
    let a = ((fc / s).sqrt() - 1.0) / intensity;
    let (rate, duration) = ou_reference((-dt / tau).exp(), a, s, intensity, fc, dt);
    let batches = 40;
    let span = length / batches as f64;
    let mut counts = vec![0.0; batches];
    let mut above = vec![0.0; batches];
    for e in &level.events {
        let b = ((e.start / span) as usize).min(batches - 1);
        counts[b] += 1.0;
        above[b] += e.duration;
    }
    let stats = |x: &[f64]| {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        let v = x.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64;
        (m, (v / x.len() as f64).sqrt())
    };
    let (c, c_err) = stats(&counts);
    let measured_rate = c / span;
    let rel_err = c_err / c;
    assert!(
        (measured_rate / rate - 1.0).abs() < 4.0 * rel_err + 5e-4,
        "rate {measured_rate} /s vs {rate} /s (batch error {rel_err:.2e})"
    );
    let ratios: Vec<f64> = above.iter().zip(&counts).map(|(t, n)| t / n).collect();
    let (mean_duration, d_err) = stats(&ratios);
    assert!(
        (mean_duration / duration - 1.0).abs() < 4.0 * d_err / mean_duration + 5e-4,
        "mean duration {mean_duration} s vs {duration} s (batch error {d_err:.2e})"
    );
    // And it is a real test: thousands of events, short ones among them.
    assert!(level.events.len() > 5000, "{}", level.events.len());
}

// ---------------------------------------------------------------------------------------------
// Isolated pulses: the record against each pulse alone.

/// Four rectangular pulses 10 t_ff apart: at F/W = 1 and 2, each 0.8 and 1.25 times the exact
/// model's critical duration for the crest.
fn isolated_pulses(ctx: &Context) -> (Vec<(f64, f64, f64)>, f64) {
    let p = ctx.pivot;
    let tff = ctx.units.t_ff;
    let mut pulses = vec![];
    let mut start = 2.0 * tff;
    for f in [1.0, 2.0] {
        let tc = critical_duration(
            &p,
            Shape::Rectangular,
            f * p.weight,
            1.0,
            &Options::default(),
            1e-9,
        )
        .unwrap();
        for k in [0.8, 1.25] {
            pulses.push((start, f, k * tc));
            start += 10.0 * tff;
        }
    }
    (pulses, start)
}

fn pulses_study(ctx: &Context, extra: &str) -> String {
    let (pulses, end) = isolated_pulses(ctx);
    let list: Vec<String> = pulses
        .iter()
        .map(|(s, f, t)| format!("({s}, {f}, {t})"))
        .collect();
    format!(
        "Record((name: \"pulses\", record: Pulses((pulses: [{}], duration_s: {end}, dt_s: 1e-5)){extra}))",
        list.join(", ")
    )
}

fn drive_of(l: &Loaded, engine: Engine) -> (Loads, Vec<score::Level>, Drive) {
    let (ctx, spec) = (&l.context, spec_of(l));
    let loads = input::load(ctx, &spec.record, &spec.flow).unwrap();
    let frame = Frame::of(ctx, spec);
    let levels: Vec<score::Level> = spec
        .levels(ctx)
        .iter()
        .map(|&f| score::Level::new(&frame, &loads, f).unwrap())
        .collect();
    let windows = drive::windows(&levels[0].events);
    let plan = drive::Plan {
        loads: &loads,
        windows: &windows,
        end: loads.end() + ctx.units.duration(spec.after_tff),
        reseat: spec.reseat,
    };
    let d = drive::run(ctx, engine, &plan).unwrap();
    (loads, levels, d)
}

/// Driven by the whole record, the exact model does in each window what it does under that
/// pulse alone from rest: the same pulses entrain, at the same times (1e-9 relative: the same
/// integrator, restarted), and the others reach the same λ (1e-6: the seating between pulses
/// is exact in this model, so nothing is carried over).
#[test]
fn the_exact_model_on_a_record_of_isolated_pulses_is_each_pulse_alone() {
    let d = dir("isolated");
    let probe = scenario(
        &d,
        "Record((name: \"x\", record: Pulses((pulses: [], duration_s: 1, dt_s: 1e-3))))",
    );
    let l = scenario(&d, &pulses_study(&probe.context, ""));
    let ctx = &l.context;
    let (loads, levels, drive) = drive_of(&l, Engine::Pivot);
    let base = &levels[0];
    assert_eq!(base.events.len(), 4);
    let mut entrained = vec![];
    for (k, e) in base.events.iter().enumerate() {
        // The record cut around the event, zero elsewhere: the pulse alone.
        let (a, b) = (e.start - 1e-3, e.end() + 1e-3);
        let keep: Vec<usize> = (0..loads.times.len())
            .filter(|&i| loads.times[i] >= a && loads.times[i] <= b)
            .collect();
        let series = Series::new(
            keep.iter().map(|&i| loads.times[i]).collect(),
            keep.iter().map(|&i| loads.along[i]).collect(),
        )
        .unwrap();
        let alone = simulate(&ctx.pivot, &Forcing::Tabulated(series), &Options::default()).unwrap();
        let window = &drive.windows[k + 1];
        assert_eq!(window.event, Some(k));
        match (alone.crest_time, window.crest) {
            (Some(a), Some(b)) => {
                assert!((a / b - 1.0).abs() < 1e-9, "event {k}: crest {a} vs {b}");
                entrained.push(k);
            }
            (None, None) => {
                let lambda = ctx.pivot.mobility_at(alone.theta_max);
                let got = window.lambda.unwrap();
                assert!(
                    (got / lambda - 1.0).abs() < 1e-6,
                    "event {k}: λ {got} vs {lambda}"
                );
            }
            other => panic!("event {k}: alone vs in the record: {other:?}"),
        }
        // Every window opens with the grain at rest (the exact seating is inelastic).
        assert!(window.energy_start.unwrap().abs() < 1e-12);
    }
    // The pulses longer than the critical duration entrain, the shorter do not.
    assert_eq!(entrained, vec![1, 3]);
    assert_eq!(drive.entrainments.len(), 2);
}

/// The DEM driven by the record does what the DEM does under each pulse alone (the threshold
/// searches' trial, a different path through the code): the same pulses entrain. The pulses
/// are 20–25 % from the exact model's threshold, far beyond the DEM's 1e-3 agreement with it.
#[test]
fn the_dem_on_a_record_of_isolated_pulses_is_each_pulse_alone() {
    let d = dir("isolated-dem");
    let probe = scenario(
        &d,
        "Record((name: \"x\", record: Pulses((pulses: [], duration_s: 1, dt_s: 1e-3))))",
    );
    let l = scenario(&d, &pulses_study(&probe.context, ""));
    let ctx = &l.context;
    let (_, levels, drive) = drive_of(&l, Engine::Dem);
    let (pulses, _) = isolated_pulses(ctx);
    let alone: Vec<(bool, f64)> = with_response(ctx, &ctx.law, &ctx.control, |r: &dyn Response| {
        pulses
            .iter()
            .map(|&(_, f, t)| {
                let a = r.respond(
                    &Pulse {
                        shape: Shape::Rectangular,
                        force: f * ctx.units.weight,
                        duration: t,
                    },
                    None,
                )?;
                Ok((a.crossed, a.lambda))
            })
            .collect()
    })
    .unwrap();
    assert_eq!(levels[0].events.len(), 4);
    for (k, (crossed, lambda)) in alone.iter().enumerate() {
        let w = &drive.windows[k + 1];
        assert_eq!(
            w.crest.is_some(),
            *crossed,
            "pulse {k}: {w:?} vs alone λ {lambda}"
        );
        if !crossed {
            // The windows' λ against the pulse alone: 1e-2 (the DEM grain rocks on its
            // contacts after seating, which the record carries into the next window).
            assert!(
                (w.lambda.unwrap() - lambda).abs() < 1e-2,
                "{w:?} vs {lambda}"
            );
        }
    }
    assert_eq!(drive.entrainments.len(), 2);
    assert!(drive.dt.is_some() && drive.steps > 0);
}

/// Without re-seating the first entrainment ends the drive: the later events meet no grain and
/// are not judged; with it, each entraining pulse entrains.
#[test]
fn reseating_makes_one_record_give_many_entrainments() {
    let d = dir("reseat");
    let probe = scenario(
        &d,
        "Record((name: \"x\", record: Pulses((pulses: [], duration_s: 1, dt_s: 1e-3))))",
    );
    let once = scenario(&d, &pulses_study(&probe.context, ", reseat: false"));
    let (_, levels, drive) = drive_of(&once, Engine::Pivot);
    assert_eq!(drive.entrainments.len(), 1);
    assert!(drive.windows[3].lambda.is_none() && drive.windows[4].lambda.is_none());
    let critical = Critical::new(&Frame::of(&once.context, spec_of(&once)), &levels).unwrap();
    let drives = vec![(Engine::Pivot, drive)];
    let loads = input::load(&once.context, &spec_of(&once).record, &spec_of(&once).flow).unwrap();
    let scored = score::verdicts(&loads, &levels[0], &levels[0], &critical, &drives).unwrap();
    assert_eq!(
        scored.events.iter().map(|v| v.met[0]).collect::<Vec<_>>(),
        vec![true, true, false, false]
    );
    let many = scenario(&d, &pulses_study(&probe.context, ", reseat: true"));
    let (_, _, drive) = drive_of(&many, Engine::Pivot);
    assert_eq!(drive.entrainments.len(), 2);
    // Re-seated when the force lets a grain at rest stay: at the end of its pulse, or at the
    // crest crossing when that comes after it (the grain coasting over).
    let e = drive.entrainments[0];
    let pulse_end = levels[0].events[1].end();
    let due = e.time.max(pulse_end);
    assert!((e.reseated.unwrap() - due).abs() < 2e-5, "{e:?} vs {due}");
}

/// On isolated rectangular pulses from rest the exact criterion is the exact model's own
/// answer: only hits and correct rejections against it; the peak force raises a false alarm
/// for every pulse that does not entrain.
#[test]
fn the_exact_criterion_is_exact_on_isolated_rectangular_pulses() {
    let d = dir("confusion");
    let probe = scenario(
        &d,
        "Record((name: \"x\", record: Pulses((pulses: [], duration_s: 1, dt_s: 1e-3))))",
    );
    let l = scenario(&d, &pulses_study(&probe.context, ", engines: [Pivot]"));
    let (loads, levels, drive) = drive_of(&l, Engine::Pivot);
    let critical = Critical::new(&Frame::of(&l.context, spec_of(&l)), &levels).unwrap();
    let drives = vec![(Engine::Pivot, drive)];
    let scored = score::verdicts(&loads, &levels[0], &levels[0], &critical, &drives).unwrap();
    let c = score::confusion(&scored, Engine::Pivot, Predictor::CriterionExact, &drives);
    assert_eq!(
        (
            c.events,
            c.hits,
            c.misses,
            c.false_alarms,
            c.correct_rejections
        ),
        (4, 2, 0, 0, 2)
    );
    let c = score::confusion(&scored, Engine::Pivot, Predictor::PeakForce, &drives);
    assert_eq!((c.hits, c.false_alarms), (2, 2));
}

// ---------------------------------------------------------------------------------------------
// The critical curve's table.

/// Interpolated, the exact critical force is within a quarter of the refinement band of the
/// exact solver's at durations between the nodes: so every event the table decides is decided
/// as the exact solver would.
#[test]
fn the_critical_table_is_within_a_quarter_of_its_refinement_band() {
    let d = dir("table");
    let probe = scenario(
        &d,
        "Record((name: \"x\", record: Pulses((pulses: [], duration_s: 1, dt_s: 1e-3))))",
    );
    let ctx = &probe.context;
    let tff = ctx.units.t_ff;
    let level = score::Level {
        f_over_w: ctx.pivot.static_threshold(),
        events: [1e-3, 30.0]
            .iter()
            .map(|&t| entrain_pivot::ImpulseEvent {
                start: 0.0,
                duration: t * tff,
                peak: 1.0,
                impulse: 1.0,
            })
            .collect(),
    };
    let critical = Critical::new(&Frame::of(ctx, spec_of(&probe)), &[level]).unwrap();
    let criterion = entrain_pivot::Criterion::exact(ctx.pivot, 1.0).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..57 {
        // Off the nodes: an irrational step through the range.
        let t = tff * 1e-3 * (30.0f64 / 1e-3).powf((k as f64 * 0.618_034) % 1.0);
        let table = critical.exact_force_table(t).unwrap();
        let exact = criterion.critical_force(t).unwrap();
        worst = worst.max((table / exact - 1.0).abs());
    }
    assert!(worst < 0.005, "largest table error {worst:e}");
}

// ---------------------------------------------------------------------------------------------
// Flow force, inputs and files.

/// The drag law by hand: a steady 10 m/s wind along x on the 8 mm grain, C_D 0.44, ρ 1.2: F =
/// ½ ρ C_D (π d²/4) u²; lift ½ ρ C_L A u² up; buoyancy ρ_f V g.
#[test]
fn the_flow_force_is_the_drag_law() {
    let d = dir("flow");
    let probe = scenario(
        &d,
        "Record((name: \"x\", record: Pulses((pulses: [], duration_s: 1, dt_s: 1e-3))))",
    );
    let ctx = &probe.context;
    let dia = ctx.placement().grain_diameter();
    let area = std::f64::consts::PI * dia * dia / 4.0;
    let along = ctx.placement().flow.normalize();
    let u = 10.0 * along;
    let f = input::flow_force(ctx, &FlowForce::default(), u, along);
    let by_hand = 0.5 * 1.2 * 0.44 * area * 100.0;
    assert!(
        (f.dot(along) / by_hand - 1.0).abs() < 1e-14,
        "{f:?} along {along:?}: {by_hand}"
    );
    let water = FlowForce {
        fluid_density: 1000.0,
        lift: 0.2,
        exposure: 0.5,
        buoyancy: true,
        ..FlowForce::default()
    };
    let f = input::flow_force(ctx, &water, u, along);
    let q = 0.5 * 1000.0 * 0.5 * area * 100.0;
    let volume = std::f64::consts::PI * dia.powi(3) / 6.0;
    assert!((f.z - (0.2 * q + 1000.0 * volume * ctx.gravity)).abs() < 1e-12 * f.z);
    assert!((f.dot(along) - 0.44 * q).abs() < 1e-12 * q);
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// Each bad record is refused with its file, line and column, and the valid range.
#[test]
fn bad_records_are_refused_with_file_line_and_column() {
    let d = dir("bad");
    let good: String = (0..50)
        .map(|k| format!("{},{}\n", k as f64 * 1e-3, 0.1))
        .collect();
    let cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "unsorted.csv",
            format!("t_s,f\n0,0.1\n0.002,0.1\n0.001,0.1\n{}", ""),
            "4: t_s",
            "sorted",
        ),
        (
            "nan.csv",
            "t_s,f\n0,0.1\n0.001,NaN\n0.002,0.1\n".into(),
            "3: f",
            "not finite",
        ),
        (
            "inf.csv",
            "t_s,f\n0,0.1\n0.001,inf\n0.002,0.1\n".into(),
            "3: f",
            "not finite",
        ),
        (
            "text.csv",
            "t_s,f\n0,0.1\n0.001,abc\n0.002,0.1\n".into(),
            "3: f",
            "not a number",
        ),
        (
            "missing.csv",
            format!("t_s,g\n{good}"),
            "1: f",
            "no column `f`",
        ),
        (
            "few.csv",
            "t_s,f\n0,0.1\n0.001,0.2\n".into(),
            "t_s",
            "at least 3",
        ),
        (
            "gap.csv",
            format!("t_s,f\n{good}1.0,0.1\n"),
            "52: t_s",
            "a gap",
        ),
        (
            "units.csv",
            "t_s,f\n0,0.1\n0.001,2e7\n0.002,0.1\n".into(),
            "3: f",
            "beyond 1e6",
        ),
        (
            "coarse.csv",
            "t_s,f\n0,0\n0.01,0.9\n0.02,0\n0.03,0.9\n0.04,0\n0.05,0.9\n0.06,0\n".into(),
            "t_s",
            "too coarse",
        ),
    ];
    for (file, text, location, what) in cases {
        let name = write(&d, file, &text);
        let path = d.join("scenario.ron");
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
        std::fs::write(
            &path,
            format!(
                r#"(name: "bad", density: 7850.0, law: Path("{root}/contacts/table1.ron"), bed: Path("{root}/beds/paper.ron"),
    studies: [Record((name: "r", engines: [Pivot], record: Csv((file: "{name}", values: FOverW("f")))))])"#
            ),
        )
        .unwrap();
        let e = match load(&path) {
            Ok(l) => spec_of(&l).check(&l.context).unwrap_err(),
            Err(e) => e,
        }
        .to_string();
        assert!(
            e.contains(file) && e.contains(location) && e.contains(what),
            "{file}: {e}"
        );
    }
}

/// A flow record's buoyancy makes the criteria's weight the submerged one, and a fluid as dense
/// as the grain is refused.
#[test]
fn buoyancy_takes_the_submerged_weight() {
    let d = dir("buoyant");
    let csv: String = std::iter::once("t_s,u,v,w\n".to_string())
        .chain((0..100).map(|k| format!("{},{},0,0\n", k as f64 * 1e-3, 0.5)))
        .collect();
    write(&d, "flow.csv", &csv);
    let study = |rho: f64| {
        format!(
            "Record((name: \"w\", engines: [Pivot], record: Csv((file: \"flow.csv\", values: Velocity(\"u\", \"v\", \"w\"))), flow: (fluid_density: {rho}, buoyancy: true)))"
        )
    };
    let l = scenario(&d, &study(1000.0));
    let frame = Frame::of(&l.context, spec_of(&l));
    let k = 1.0 - 1000.0 / 7850.0;
    assert!((frame.units.weight / l.context.units.weight - k).abs() < 1e-14);
    assert!((frame.pivot.static_threshold() - l.context.pivot.static_threshold()).abs() < 1e-14);
    let path = l.context.file.clone();
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("fluid_density: 1000", "fluid_density: 7850");
    std::fs::write(&path, text).unwrap();
    let e = load(&path).unwrap_err().to_string();
    assert!(
        e.contains("flow.fluid_density") && e.contains("float"),
        "{e}"
    );
}

/// A drive written and read back is the same drive (its windows and entrainments): what a
/// resumed run scores with.
#[test]
fn a_drive_is_read_back_as_written() {
    let d = dir("resume");
    let probe = scenario(
        &d,
        "Record((name: \"x\", record: Pulses((pulses: [], duration_s: 1, dt_s: 1e-3))))",
    );
    let l = scenario(&d, &pulses_study(&probe.context, ""));
    let (_, levels, drive) = drive_of(&l, Engine::Pivot);
    let windows = drive::windows(&levels[0].events);
    drive::write(&d, "p", Engine::Pivot, &drive).unwrap();
    let back = drive::read(&d, "p", Engine::Pivot, &windows).unwrap();
    assert_eq!(back.entrainments, drive.entrainments);
    assert_eq!(back.windows, drive.windows);
    // A record that changed since is refused.
    let e = drive::read(&d, "p", Engine::Pivot, &windows[..2])
        .unwrap_err()
        .to_string();
    assert!(e.contains("--force"), "{e}");
}
