//! The Impact-entrainment study (issue 12, part 2) on the paper's bed and law: the impulse the
//! impact delivers against the impactor's momentum budget, the critical-speed search against its
//! tolerance and across levels, the same results on one and two threads, and bad input refused
//! with the field named.

use std::path::{Path, PathBuf};

use entrain_base::scratch::Scratch;
use entrain_contact::ContactLaw;
use entrain_runner::RunnerError;
use entrain_runner::context::Context;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::level::{Engine, Level};
use entrain_runner::results::{ResultsFile, Row};
use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::{Override, load, load_with};
use entrain_runner::sink::Sink;
use entrain_runner::studies::impact_entrain::{
    Aim, Geometry, Hit, ImpactEntrainmentSpec, Impactor, bed_spheres, hit,
};
use entrain_runner::studies::{Study, StudySpec};
use glam::DVec3;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario() -> PathBuf {
    root().join("scenarios/impact_entrainment.ron")
}

fn spec(ctx_study: &Study) -> ImpactEntrainmentSpec {
    match ctx_study {
        Study::ImpactEntrainment(s) => s.clone(),
        _ => panic!("the shipped scenario's study is an ImpactEntrainment"),
    }
}

fn temp(tag: &str) -> Scratch {
    Scratch::new(&format!("impact-{tag}"))
}

/// Impacts of the study's impactor (an equal steel sphere) at `cases` (aim, angle in degrees,
/// speed in m/s), with the study's geometry.
struct Impacts {
    geometry: Geometry,
    bed: Vec<(DVec3, f64)>,
    cases: Vec<(Aim, f64, f64)>,
}

impl Impacts {
    fn new(ctx: &Context, spec: &ImpactEntrainmentSpec, cases: Vec<(Aim, f64, f64)>) -> Self {
        let geometry = spec.geometry(ctx, ctx.placement().grain_centre());
        let bed = bed_spheres(ctx);
        Self {
            geometry,
            bed,
            cases,
        }
    }
}

impl SceneUser for Impacts {
    type Output = Vec<(Aim, f64, f64, Hit, Geometry)>;

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<Self::Output, RunnerError> {
        let geometry = self.geometry;
        let r = geometry.r1;
        let mut out = vec![];
        for (aim, angle, speed) in self.cases {
            let impactor = Impactor {
                radius: r,
                density: 7850.0,
                aim,
                angle: angle.to_radians(),
                step: entrain_dem::TimeStep::Auto { safety: 0.8 },
                coordination: 3,
            };
            let h = hit(
                &scene,
                &geometry,
                &self.bed,
                &impactor,
                &Level::Crest,
                speed,
            )?;
            out.push((aim, angle, speed, h, geometry));
        }
        Ok(out)
    }
}

/// The impulse the grain receives is what the impactor loses, once gravity's impulse on the
/// impactor over the contact and the bed's (when it touches the bed too) are counted: velocity
/// Verlet's kicks are the trapezoid of the loads, so the budget closes to rounding — a sum of
/// ~30 steps' terms, each rounded at 1e-16 of |J|, so 1e-12 of |Δp| bounds it. Against the
/// linear spring–dashpot's known loss: the normal impulse lies between a free grain's
/// μ (1 + e) v_n (μ the pair's reduced mass, e = exp(−πβ/√(1−β²)) = 0.163 for β = 0.5) and
/// an immovable one's m₁ (1 + e) v_n: the grain resting on its supports is neither.
#[test]
fn delivered_impulse_balances_the_impactor_momentum() {
    let loaded = load(&scenario()).unwrap();
    let ctx = &loaded.context;
    let cases = vec![
        (Aim::Centre, 10.0, 0.2),
        (Aim::Centre, 45.0, 0.4),
        (Aim::Centre, 80.0, 1.0),
        (Aim::Offset(0.4), 30.0, 0.3),
        (Aim::Bed(0.9), 30.0, 0.5),
        (Aim::Bed(0.7), 10.0, 0.5),
        (Aim::Bed(1.2), 20.0, 1.0),
    ];
    let spec = spec(&loaded.scenario.studies[0]);
    let impacts = Impacts::new(ctx, &spec, cases);
    let hits = with_scene(ctx, &ctx.law, &ctx.control, impacts).unwrap();
    let m = ctx.pivot.mass;
    let beta: f64 = 0.5;
    let e = (-std::f64::consts::PI * beta / (1.0 - beta * beta).sqrt()).exp();
    for (aim, angle, speed, h, geometry) in hits {
        let c = h.contact.expect("the impactor touches the grain");
        assert!(c.closed, "{aim:?} {angle}°: the first contact ends");
        assert!(
            c.residual() < 1e-12,
            "{aim:?} {angle}°: budget {:e}",
            c.residual()
        );
        let direction = geometry.direction(angle.to_radians());
        println!(
            "{aim:?} {angle}° {speed} m/s: J = {} N s, bed {} N s, duration {:.3e} s, peak {:.1} N, residual {:.1e}",
            c.impulse,
            c.bed,
            c.duration,
            c.peak,
            c.residual()
        );
        if aim == Aim::Centre {
            // Head-on: no bed contact, so Δp₁ = −J + m₁ g Δt exactly. The normal impulse over
            // a free grain's μ (1 + e) v: the supports make the grain neither free nor fixed,
            // so no closed form holds here (the binary one is tested in entrain-dem's
            // `pair_force`); printed for the record.
            assert_eq!(
                c.bed,
                DVec3::ZERO,
                "{angle}°: no bed contact on a centre hit"
            );
            let j_n = c.impulse.dot(direction);
            println!(
                "  J_n / (μ (1 + e) v) = {:.4}",
                j_n / (0.5 * m * (1.0 + e) * speed)
            );
        }
    }
}

/// The study's own impact code (`hit`: the approach, the step-by-step contact window, the
/// impactor's budget) on a grain floating alone — no bed, no gravity — so that the binary
/// linear spring–dashpot impact has its closed form: the impulse along the line of centres is
/// J = μ (1 + e) v_n, μ = m₀ m₁/(m₀ + m₁) the pair's reduced mass (the dashpot's contact mass,
/// c = 2 β √(μ k)), e = exp(−πβ/√(1−β²)) = 0.163 for Table 1's β = 0.5 with the dashpot free
/// to pull. Equal and unequal impactors, head-on and off-centre (an offset path: the normal
/// component is the closed form's — the line of centres turns by ~v t_c/(r₀ + r₁) ≈ 1e-3 rad
/// during the contact, a 1e-6 effect — and friction acts across it).
///
/// Tolerances. The budget Δp₁ = −J closes to rounding (no gravity, no bed: the kicks are the
/// trapezoid of the pair force, the sums taken in another order), 1e-12. Against the closed
/// form: the dashpot's force jumps by c v_n where the contact opens and by about c e v_n where
/// it closes, and the step places each jump within one step, so the discrete impulse may
/// differ by up to c (1 + e) v_n dt; over μ (1 + e) v_n that is 2 β ω dt, ω = √(k/μ). The test
/// runs at a fine step (safety 0.1) so the bound is a few per cent and still meaningful.
#[test]
fn delivered_impulse_on_a_free_grain_is_the_binary_impact() {
    use entrain_contact::{LawVisitor, LinearDamping, NormalSpec, Tension};
    use entrain_dem::{FixedSpheres, TimeStep};

    let loaded = load(&scenario()).unwrap();
    let ctx = &loaded.context;
    let NormalSpec::Linear {
        stiffness: k,
        damping: LinearDamping::CriticalRatio(beta),
        tension: Tension::Allowed,
        ..
    } = ctx.law.normal
    else {
        panic!("the shipped scenario uses Table 1's linear law with a pulling dashpot")
    };
    let e = (-std::f64::consts::PI * beta / (1.0 - beta * beta).sqrt()).exp();

    struct Free<'a> {
        ctx: &'a Context,
        spec: ImpactEntrainmentSpec,
        // (impactor radius, density, aim, angle in degrees, speed m/s)
        cases: Vec<(f64, f64, Aim, f64, f64)>,
    }
    impl LawVisitor for Free<'_> {
        type Output = Vec<(Hit, f64, f64, f64, DVec3, DVec3)>;
        fn visit<L: ContactLaw>(self, law: L) -> Self::Output {
            let ctx = self.ctx;
            let mut scene = entrain_runner::dem::build(law.clone(), ctx, &ctx.control).unwrap();
            let grain = ctx.placement().grain_centre();
            let r0 = 0.5 * ctx.placement().grain_diameter();
            let mut alone = entrain_dem::Engine::new(
                law,
                FixedSpheres::new(vec![], vec![]),
                DVec3::ZERO,
                TimeStep::Auto { safety: 0.1 },
            );
            alone.add_sphere(grain, r0, ctx.density);
            alone.resolve().unwrap();
            scene.engine = alone;
            // Followed briefly after the contact: the grain flies off and nothing decides.
            scene.max_time = 0.05;
            let mut out = vec![];
            for (r1, rho1, aim, angle, speed) in self.cases {
                let geometry = Geometry {
                    r1,
                    gravity: 0.0,
                    ..self.spec.geometry(ctx, grain)
                };
                let impactor = Impactor {
                    radius: r1,
                    density: rho1,
                    aim,
                    angle: angle.to_radians(),
                    step: TimeStep::Auto { safety: 0.1 },
                    coordination: 1,
                };
                let h = hit(&scene, &geometry, &[], &impactor, &Level::Crest, speed).unwrap();
                let m0 = scene.engine.mass(0);
                let m1 = rho1 * 4.0 / 3.0 * std::f64::consts::PI * r1 * r1 * r1;
                // The line of centres at the touch: from the impactor's aim point to the grain.
                let path = geometry.approach(aim, impactor.angle, speed);
                let n = (grain - path.touch).normalize();
                out.push((h, m0, m1, speed, n, path.velocity));
            }
            out
        }
    }
    let spec = spec(&loaded.scenario.studies[0]);
    let r = 0.5 * ctx.placement().grain_diameter();
    let cases = vec![
        (r, 7850.0, Aim::Centre, 30.0, 0.5),
        (0.5 * r, 2650.0, Aim::Centre, 60.0, 2.0),
        (2.0 * r, 7850.0, Aim::Centre, 10.0, 0.2),
        (r, 7850.0, Aim::Offset(0.3), 20.0, 1.0),
    ];
    let hits = ctx
        .law
        .build(Free {
            ctx,
            spec,
            cases: cases.clone(),
        })
        .unwrap();
    for ((h, m0, m1, _speed, n, velocity), case) in hits.into_iter().zip(cases) {
        let c = h.contact.expect("the impactor touches the grain");
        assert!(c.closed, "{case:?}: the contact ends");
        assert_eq!(c.bed, DVec3::ZERO, "{case:?}: no bed");
        assert!(
            (c.impactor_dp + c.impulse).length() <= 1e-12 * c.impulse.length(),
            "{case:?}: Δp₁ {} vs −J {}",
            c.impactor_dp,
            -c.impulse
        );
        let mu = m0 * m1 / (m0 + m1);
        let v_n = velocity.dot(n);
        let expected = mu * (1.0 + e) * v_n;
        let j_n = c.impulse.dot(n);
        let omega = (k / mu).sqrt();
        let bound = 2.0 * beta * omega * h.dt;
        let gap = j_n / expected - 1.0;
        println!(
            "{case:?}: J_n {j_n:e} N s vs μ(1+e)v_n {expected:e}: {gap:+.2e} (bound {bound:.2e}); \
             duration {:.3e} s vs closed form {:.3e} s",
            c.duration,
            std::f64::consts::PI / (omega * (1.0 - beta * beta).sqrt())
        );
        assert!(gap.abs() <= bound, "{case:?}: {gap:e} over {bound:e}");
    }
}

/// The study's rows on the paper's bed for λ = 0.27 and the crest at two angles.
fn study_rows(threads: usize, dir: &Path) -> Vec<Row> {
    let loaded = load_with(
        &scenario(),
        &[
            Override {
                path: "studies[0].angles_deg".into(),
                value: "[20.0, 45.0]".into(),
            },
            Override {
                path: "studies[0].levels".into(),
                value: "[Lambda(0.27), Crest]".into(),
            },
        ],
    )
    .unwrap();
    let ctx = &loaded.context;
    let spec = spec(&loaded.scenario.studies[0]);
    spec.check(ctx).unwrap();
    let sink = Sink::new(
        dir.to_path_buf(),
        ResultsFile::open(&dir.join("results.csv"), false).unwrap(),
        true,
    )
    .with_plots(false);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| spec.run(ctx, &sink)).unwrap().rows
}

/// Each search converges, and the speed it finds separates reaching from falling back: the
/// row says it converged, an impact 5 % faster than v_c reaches the level and one 5 % slower
/// does not; and the crest needs a faster impact than λ = 0.27 at every angle (monotone in the
/// level). Why 5 % and not the search's tolerance: the DEM's answer is not monotone in the
/// speed right at v_c. A scan of the crest at 41 speeds 0.5 % apart (docs/records.md) found, at
/// 20°, the λ reached jittering by ~1 % between neighbouring speeds (a miss at +0.2 % of v_c,
/// λ = 0.9992), and at 45° an isolated crossing at −2.5 % with misses from −2 % to −1 %, each
/// miss a run in which the impactor touched the grain a second time. 5 % is twice the widest
/// such band.
#[test]
fn critical_speed_converges_and_is_monotone_in_the_level() {
    let dir = temp("search");
    let rows = study_rows(2, &dir);
    let loaded = load(&scenario()).unwrap();
    let ctx = &loaded.context;
    let spec = spec(&loaded.scenario.studies[0]);
    let speed = |target: &str, angle: &str| {
        rows.iter()
            .find(|r| {
                r.id.engine == Engine::Dem
                    && r.id.key.contains(target)
                    && r.id.key.ends_with(&format!("angle={angle}"))
            })
            .and_then(|r| {
                assert!(r.m.converged, "{}", r.id.key);
                r.m.impact_speed
            })
            .expect("a critical speed")
    };
    let mut cases = vec![];
    for angle in ["20", "45"] {
        let (low, crest) = (speed("lambda=0.27", angle), speed("crest", angle));
        assert!(
            crest > low * 1.2,
            "{angle}°: crest {crest} vs λ = 0.27 {low}"
        );
        let a: f64 = angle.parse().unwrap();
        cases.push((Aim::Centre, a, crest * 1.05));
        cases.push((Aim::Centre, a, crest * 0.95));
    }
    let impacts = Impacts::new(ctx, &spec, cases);
    let hits = with_scene(ctx, &ctx.law, &ctx.control, impacts).unwrap();
    for pair in hits.chunks(2) {
        assert!(
            pair[0].3.reached,
            "{}° 5 % above v_c: over the crest",
            pair[0].1
        );
        assert!(
            !pair[1].3.reached,
            "{}° 5 % below v_c: falls back",
            pair[1].1
        );
    }
    // The exact model's row at each point: the rectangular pulse of the impact's contact time.
    for r in rows.iter().filter(|r| r.id.engine == Engine::Pivot) {
        assert!(r.m.converged && r.m.t_s.is_some() && r.m.i_norm.is_some());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// End to end: the shipped scenario through the runner (as `entrain run` does), cut to two
/// angles and two levels so that it runs in seconds, on one thread and on two: the same
/// `results.csv` but for the wall times, every DEM row with its angle and critical speed in
/// their columns and the exact model's row beside it, and the two figures written.
#[test]
fn end_to_end_run_of_the_shipped_scenario() {
    let set = |path: &str, value: &str| Override {
        path: format!("studies[0].{path}"),
        value: value.into(),
    };
    let loaded = load_with(
        &scenario(),
        &[
            set("angles_deg", "[20.0, 45.0]"),
            set("levels", "[Lambda(0.27), Crest]"),
        ],
    )
    .unwrap();
    let mut files = vec![];
    for threads in [1, 2] {
        let dir = temp(&format!("threads{threads}"));
        let options = RunOptions {
            out: Some(dir.to_path_buf()),
            force: true,
            quiet: true,
            threads,
            ..RunOptions::default()
        };
        run(&loaded, &options).unwrap();
        for figure in ["impact_speed_impact", "impact_impulse_impact"] {
            for ext in ["svg", "png"] {
                let f = dir.join(format!("{figure}.{ext}"));
                assert!(f.metadata().unwrap().len() > 0, "{}", f.display());
            }
        }
        let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
        let (wall, engine, angle, speed) = (
            col("wall_s"),
            col("engine"),
            col("angle_deg"),
            col("impact_speed_m_s"),
        );
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let rows: Vec<Vec<String>> = reader
            .records()
            .map(|r| r.unwrap().iter().map(|c| c.to_string()).collect())
            .collect();
        assert_eq!(rows.len(), 8, "2 levels × 2 angles × (DEM, exact model)");
        for r in &rows {
            let a: f64 = r[angle].parse().unwrap();
            assert!(a == 20.0 || a == 45.0, "{r:?}");
            if r[engine] == "dem" {
                let v: f64 = r[speed].parse().unwrap();
                assert!(v > 0.0 && v < 20.0, "{r:?}");
            } else {
                assert_eq!(r[engine], "pivot");
                assert!(r[speed].is_empty());
            }
        }
        files.push(
            rows.into_iter()
                .map(|mut r| {
                    r.remove(wall);
                    r
                })
                .collect::<Vec<_>>(),
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert_eq!(files[0], files[1]);
}

/// Each bad value is refused when the scenario is loaded, naming its field and the valid range.
#[test]
fn bad_input_is_refused_naming_the_field() {
    // (field set, value, field named, part of the message)
    let cases = [
        ("angles_deg", "[0.5]", "angles_deg", "[1, 90]"),
        ("angles_deg", "[]", "angles_deg", "at least one"),
        (
            "angles_deg",
            "[2.0]",
            "angles_deg",
            "the impactor would start inside the bed",
        ),
        (
            "angles_deg",
            "[5.0]",
            "angles_deg",
            "would hit the bed before the grain",
        ),
        ("impactor_diameter", "1.0", "impactor_diameter", "[0.1, 10]"),
        ("impactor_density", "0.0", "impactor_density", "[1, 1e5]"),
        ("aim", "Offset(1.0)", "aim", "(−1, 1)"),
        ("aim", "Bed(0.0)", "aim", "(0, 10]"),
        (
            "aim",
            "Bed(0.3)",
            "angles_deg",
            "meets the grain before the bed",
        ),
        ("tolerance", "0.5", "tolerance", "[1e-7, 0.1]"),
        ("max_speed", "0.0", "max_speed", "(0, 1000]"),
        ("levels", "[Lambda(2.0)]", "levels", "[1e-6, 1]"),
        ("levels", "[]", "levels", "at least one"),
    ];
    for (field, value, named, range) in cases {
        let set = Override {
            path: format!("studies[0].{field}"),
            value: value.into(),
        };
        let message = match load_with(&scenario(), &[set]) {
            Ok(_) => panic!("{field} = {value} accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            message.contains(&format!("studies[0].{named}")) && message.contains(range),
            "{field} = {value}: {message}"
        );
    }
}

/// The context is the paper's: the test's geometry stands on it.
#[test]
fn the_scenario_is_the_papers_bed_and_law() {
    let loaded = load(&scenario()).unwrap();
    let ctx: &Context = &loaded.context;
    assert!((ctx.placement().grain_diameter() - 0.008).abs() < 1e-15);
    assert!((ctx.density - 7850.0).abs() < 1e-12);
}
