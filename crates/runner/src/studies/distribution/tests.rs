//! The Distribution study against references derived apart from it: a perfect layer's single
//! θ0, R and critical pulse against the closed-form geometry of a regular pocket; the θ0
//! distribution of perturbed layers converging with the seeds (two-sample Kolmogorov–Smirnov
//! distances between disjoint seed sets shrinking); the DEM against the exact model on sampled
//! pockets; the sorting axis (σ = 0 collapsing a touching layer to the closed form again, the
//! bed's surface reaching the σ asked for as a truncated normal in ln d predicts, θ0's spread
//! growing with σ); bit-for-bit determinism on 1 and 2 threads; bad values refused at their
//! field with their valid range.

use std::path::Path;

use super::*;
use crate::scenario::{Loaded, load};
use crate::studies::Study;
use entrain_base::scratch::Scratch;

fn dir(name: &str) -> Scratch {
    Scratch::new(&format!("dist-{name}"))
}

const PERFECT: &str = "Inline((pieces: [(kind: HexLayer(nx: 12, ny: 12, diameter: 0.008))]))";
const PERTURBED: &str = r#"Inline((
    pieces: [(
        kind: HexLayer(nx: 12, ny: 12, diameter: 0.008, gap: 0.0004),
        perturb: Some((
            seed: 11,
            diameter: Some(Normal(std: 0.0002, min: 0.0076, max: 0.008)),
            horizontal: Some(Uniform(max: 0.0002)),
        )),
    )],
    walls: [HalfSpace(point: (0.0, 0.0, -0.004), normal: (0.0, 0.0, 1.0))],
))"#;

/// The scenario text: the paper's pocket (Table 1 contact, 8 mm steel) with `study`.
fn text(study: &str) -> String {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    format!(
        r#"(
    name: "dist-test",
    law: Path("{root}/contacts/table1.ron"),
    bed: Path("{root}/beds/paper.ron"),
    control: (step: Auto(safety: 0.8)),
    studies: [{study}],
)"#
    )
}

fn scenario(dir: &Path, study: &str) -> Result<Loaded, RunnerError> {
    let path = dir.join("scenario.ron");
    std::fs::write(&path, text(study)).unwrap();
    load(&path)
}

fn spec_of(l: &Loaded) -> &DistributionSpec {
    match &l.scenario.studies[0] {
        Study::Distribution(s) => s,
        other => panic!("{other:?}"),
    }
}

fn evaluated(l: &Loaded) -> Evaluated {
    let spec = spec_of(l);
    let beds = spec.beds(&l.context).unwrap();
    spec.evaluate(&l.context, &beds).unwrap()
}

/// θ0 of a regular pocket — three touching supports of diameter d2, the grain d1 resting on
/// them, pushed across an edge — from its geometry alone: the grain's centre is above the
/// triangle's centroid at h = √(((d1 + d2)/2)² − d2²/3), the edge at the inradius d2/(2√3).
fn regular_theta0(ratio: f64) -> (f64, f64) {
    let (d2, d1) = (1.0, ratio);
    let h = (((d1 + d2) / 2.0f64).powi(2) - d2 * d2 / 3.0).sqrt();
    let inr = d2 / (2.0 * 3f64.sqrt());
    (h.atan2(inr), (h * h + inr * inr).sqrt() / d1)
}

/// A perfect layer: every pocket the flow can leave through an edge has one θ0 and one R — the
/// closed form's — for each grain ratio, and one critical pulse; the other orientation's
/// pockets tie between two edges and are counted as `flow_ambiguous`, none dropped silently.
/// Tolerances: θ0 and R/d to 1e-12 (the trilateration rounds at ~1e-15; a 1 µm perturbation
/// of an 8 mm bed moves θ0 by ~1e-4), the critical durations to 1e-8 relative (the exact
/// model's root search closes to 1e-9 on each pocket).
#[test]
fn a_perfect_layer_gives_the_closed_form_theta0() {
    let d = dir("perfect");
    let l = scenario(
        &d,
        &format!(
            "Distribution((name: \"perfect\", bed: {PERFECT}, grain_ratios: [0.5, 1.0, 2.0], f_over_w: [2.0], levels: [Crest]))"
        ),
    )
    .unwrap();
    let spec = spec_of(&l);
    let ev = evaluated(&l);
    for (r, &ratio) in spec.grain_ratios.iter().enumerate() {
        let (theta, r_over_d) = regular_theta0(ratio);
        let rows: Vec<&PocketRow> = ev.rows().filter(|p| p.ratio == r).collect();
        // 2 × 11 × 11 pockets, half of each orientation.
        assert_eq!(rows.len(), 121, "ratio {ratio}");
        let t = files::totals(&ev, (0, r));
        assert_eq!(t.pockets, 242);
        assert_eq!(t.rejected, [121, 0, 0, 0], "ratio {ratio}: {t:?}");
        assert_eq!(t.studied + t.rejected.iter().sum::<usize>(), t.pockets);
        for p in &rows {
            assert!((p.theta0 - theta).abs() < 1e-12, "{} vs {theta}", p.theta0);
            assert!((p.r_over_d - r_over_d).abs() < 1e-12);
            assert_eq!(p.pivot_pair.len(), 2);
        }
        let s = Stats::of(&spec.durations(&ev, (0, r), 0, 0));
        assert_eq!(s.infinite, 0);
        assert!(s.q[4] / s.q[0] - 1.0 < 1e-8, "{s:?}");
        // …and equals the exact model on the regular pocket built by the pivot crate itself.
        let pocket = entrain_pivot::Pocket::tetrahedral(0.008 * ratio, 0.008).unwrap();
        let pivot = entrain_pivot::Pivot::from_pocket(
            &pocket,
            &entrain_pivot::Setting::horizontal(0.0, l.context.density).unwrap(),
        )
        .unwrap();
        assert!((pivot.theta0 - theta).abs() < 1e-12);
        let t_ref = Exact { pivot: &pivot }
            .solve(
                l.context.pulse,
                &Level::Crest,
                Given::Force(2.0 * pivot.weight),
            )
            .unwrap()
            .unwrap()
            / pivot.free_fall_time();
        assert!((s.q[2] / t_ref - 1.0).abs() < 1e-8, "{} vs {t_ref}", s.q[2]);
    }
    // θ0 = atan(2√2) for equal spheres, the paper's value.
    assert!((regular_theta0(1.0).0.tan() - 8f64.sqrt()).abs() < 1e-12);
}

/// A touching layer whose diameters may only shrink (bounds [6.4, 8] mm about the nominal 8 mm,
/// no centre moved) sorted at σ = 0, 0.02 and 0.05: σ = 0 is the perfect layer again — every
/// pocket the closed form's θ0 for the grain studied (to 1e-12, as the perfect layer's test) —
/// and θ0's standard deviation over the pockets grows with σ, from 0.
#[test]
fn sorting_zero_is_the_perfect_layer_and_theta0_spreads_with_sorting() {
    let d = dir("sorting-zero");
    let bed = r#"Inline((pieces: [(
        kind: HexLayer(nx: 12, ny: 12, diameter: 0.008),
        perturb: Some((seed: 3, diameter: Some(Normal(std: 0.0002, min: 0.0064, max: 0.008)))),
    )]))"#;
    let l = scenario(
        &d,
        &format!(
            "Distribution((name: \"s\", bed: {bed}, sortings: Some([0.0, 0.02, 0.05]), f_over_w: [2.0], levels: [Crest]))"
        ),
    )
    .unwrap();
    let spec = spec_of(&l);
    let ev = evaluated(&l);
    // The grain is 1.0 × the mean diameter of the bed as written (seed 0, σ of the writing),
    // whatever the sorting: on the nominal spheres it is a ratio below 1.
    let ratio = ev.mean_diameter / 0.008;
    assert!(ratio < 0.99);
    let (theta, _) = regular_theta0(ratio);
    let mut spread = vec![];
    for s in 0..3 {
        let th: Vec<f64> = ev
            .rows()
            .filter(|p| p.sorting == s)
            .map(|p| p.theta0)
            .collect();
        assert_eq!(th.len(), 121, "sorting {s}");
        if s == 0 {
            let worst = th.iter().map(|t| (t - theta).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-12, "θ0 off the closed form by {worst:e}");
            assert_eq!(files::totals(&ev, (0, 0)).rejected, [121, 0, 0, 0]);
        }
        spread.push(Stats::of(&th).std);
    }
    assert!(spread[0] < 1e-12, "{spread:?}");
    assert!(
        spread[1] > 1e-3 && spread[2] > 1.5 * spread[1],
        "{spread:?}"
    );
    // The summary and pocket files carry the sorting.
    let summary = files::summary(spec, &ev);
    assert!(summary.starts_with("sorting,grain_ratio,"));
    assert!(summary.contains("\n2e-2,1e0,theta0_deg,"), "{summary}");
}

/// The standard deviation of a normal of standard deviation 1 truncated to [a, b].
fn truncated_std(a: f64, b: f64) -> f64 {
    let phi = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    // Φ(b) − Φ(a) by the midpoint rule on 20,000 cells: error ~1e-9, far below what is tested.
    let n = 20_000;
    let h = (b - a) / n as f64;
    let z: f64 = (0..n).map(|i| phi(a + (i as f64 + 0.5) * h)).sum::<f64>() * h;
    let m = (phi(a) - phi(b)) / z;
    (1.0 + (a * phi(a) - b * phi(b)) / z - m * m).sqrt()
}

/// The surface of a sorted bed has the sorting asked for: a 20 × 20 layer with room (8 mm
/// spheres 12 mm apart, bounds [4, 12] mm), σ = 0.05, 0.1 and 0.2 over 6 seeds; the standard
/// deviation of ln d over the spheres supporting a pocket is the truncated normal's,
/// σ·s(ln(4/8)/σ, ln(12/8)/σ) — σ itself for the two smaller, 0.94 σ for 0.2, whose bound at
/// +2σ cuts. Tolerance 5 %: one bed's ~400 surface spheres estimate a standard deviation to
/// ~1/√(2·400) = 3.5 %, the mean of 6 beds to 1.4 %, so 5 % is 3.5 of those; a sorting not
/// applied (σ = 0.1 as written for every σ) misses by 50–100 %. Grain ratio 2 (a 16 mm grain)
/// so that every sphere supports some pocket and the surface is the whole layer, not a
/// selection of it.
#[test]
fn a_sorted_bed_surface_has_the_sorting_asked_for() {
    let d = dir("sorting-surface");
    let bed = r#"Inline((pieces: [(
        kind: HexLayer(nx: 20, ny: 20, diameter: 0.008, gap: 0.004),
        perturb: Some((seed: 5, diameter: Some(LogNormal(sigma: 0.1, min: 0.004, max: 0.012)))),
    )]))"#;
    let l = scenario(
        &d,
        &format!(
            "Distribution((name: \"s\", bed: {bed}, seeds: 6, sortings: Some([0.05, 0.1, 0.2]), grain_ratios: [2.0], f_over_w: [2.0], levels: [Crest]))"
        ),
    )
    .unwrap();
    let ev = evaluated(&l);
    for (s, sigma) in [0.05f64, 0.1, 0.2].into_iter().enumerate() {
        let beds: Vec<&BedResult> = ev
            .units
            .iter()
            .zip(&ev.results)
            .filter(|(u, _)| u.1 == s)
            .map(|(_, r)| r)
            .collect();
        assert_eq!(beds.len(), 6);
        for b in &beds {
            // Every sphere of the layer supports a pocket: the surface is not a selection.
            assert!(b.surface_spheres >= 390, "{}", b.surface_spheres);
            // Of the 2 × 19 × 19 = 722 triangles of neighbours, some host no grain at σ 0.2
            // (a large neighbour blocks it); most do.
            assert!(b.pockets > 600, "{:?}", b.census);
        }
        let mean = beds.iter().map(|b| b.surface_sigma_ln_d).sum::<f64>() / 6.0;
        let expect = sigma * truncated_std((0.5f64).ln() / sigma, (1.5f64).ln() / sigma);
        assert!(
            (mean / expect - 1.0).abs() < 0.05,
            "σ {sigma}: surface {mean} against {expect}"
        );
    }
    assert!((truncated_std(-40.0, 40.0) - 1.0).abs() < 1e-9);
}

/// The two-sample Kolmogorov–Smirnov distance between two samples.
fn ks(a: &[f64], b: &[f64]) -> f64 {
    let (mut a, mut b) = (a.to_vec(), b.to_vec());
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// θ0's distribution over perturbed layers converges with the number of seeds: the KS distance
/// between the pockets of seeds [0, n) and of the disjoint seeds [n, 2n) falls as n grows (2, 8,
/// 32 beds of 242 pockets), and at 32 beds is below 0.05 — the 95 % critical distance for
/// independent samples of 32 × 121 studied pockets each is 1.36 √(2/3872) = 0.031; neighbouring
/// pockets share spheres, so the effective sample is smaller and the bound is set at 0.05. A
/// bug making the seeds give one bed makes every distance 0 and fails the first assertion.
#[test]
fn theta0_converges_with_the_seeds() {
    let d = dir("converge");
    let l = scenario(
        &d,
        &format!(
            "Distribution((name: \"conv\", bed: {PERTURBED}, seeds: 64, f_over_w: [2.0], levels: [Crest]))"
        ),
    )
    .unwrap();
    let ev = evaluated(&l);
    let theta = |from: u32, to: u32| -> Vec<f64> {
        ev.rows()
            .filter(|p| (from..to).contains(&p.seed))
            .map(|p| p.theta0)
            .collect()
    };
    let dist: Vec<f64> = [2, 8, 32]
        .iter()
        .map(|&n| ks(&theta(0, n), &theta(n, 2 * n)))
        .collect();
    assert!(dist[0] > 0.0, "the seeds give different beds: {dist:?}");
    assert!(dist[2] < dist[1] && dist[1] < dist[0], "{dist:?}");
    assert!(dist[2] < 0.05, "{dist:?}");
    // The spread is real: θ0 varies by more than a degree over the pockets.
    let s = Stats::of(&theta(0, 64));
    assert!(s.q[4] - s.q[0] > 1f64.to_radians(), "{s:?}");
}

/// The DEM on a seeded subsample of perturbed pockets agrees with the exact model on each,
/// within what it meets on the paper's pocket (`tests/scenarios.rs`: the search's tolerance
/// 1e-3 plus the engine's own gap, ≤ 1.5e-4 there, bound 1.2e-3); every search converged, and
/// the runs per point are reported.
#[test]
fn the_dem_agrees_with_the_exact_model_on_sampled_pockets() {
    let d = dir("dem");
    let l = scenario(
        &d,
        &format!(
            "Distribution((name: \"dem\", bed: {PERTURBED}, seeds: 3, f_over_w: [2.0], levels: [Lambda(0.27), Crest], dem: Some((pockets: 3, seed: 5))))"
        ),
    )
    .unwrap();
    let out = d.join("out");
    let options = crate::run::RunOptions {
        out: Some(out.clone()),
        force: true,
        quiet: true,
        threads: 2,
        ..crate::run::RunOptions::default()
    };
    let summary = crate::run::run(&l, &options).unwrap();
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let col = |c: &str| {
        crate::results::COLUMNS
            .iter()
            .position(|x| *x == c)
            .unwrap()
    };
    let dem: Vec<csv::StringRecord> = reader
        .records()
        .map(|r| r.unwrap())
        .filter(|r| &r[col("engine")] == "dem")
        .collect();
    assert_eq!(dem.len(), 6);
    for r in &dem {
        let gap: f64 = r[col("error")].parse().unwrap();
        assert!(gap.abs() < 1.2e-3, "{}: {gap:+e}", &r[col("key")]);
        assert_eq!(&r[col("converged")], "true");
        let runs: u64 = r[col("runs")].parse().unwrap();
        assert!((2..=20).contains(&runs), "{runs}");
    }
    for f in ["pockets", "rejected", "summary"] {
        assert!(
            out.join(format!("distribution/dem_{f}.csv")).exists(),
            "{f}"
        );
    }
    assert!(out.join("dem_dem_vs_exact.png").exists());
    assert!(
        summary
            .files
            .iter()
            .any(|f| f.ends_with("dem_band_fig9.png"))
    );
}

/// The same study on 1 and on 2 threads: the pocket, rejection and summary files are the same
/// bytes (every number is written in its shortest round-trip form, so equal text is equal
/// bits).
#[test]
fn one_and_two_threads_give_the_same_bits() {
    let d = dir("threads");
    let l = scenario(
        &d,
        &format!(
            "Distribution((name: \"thr\", bed: {PERTURBED}, seeds: 6, sortings: Some([0.0, 0.02]), grain_ratios: [0.8, 1.3], flows: [PerpendicularToEdge(near_deg: 90.0), Angle(deg: 30.0)], f_over_w: [0.9, 3.0], levels: [Lambda(0.27), Crest]))"
        ),
    )
    .unwrap();
    let spec = spec_of(&l);
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let ev = pool.install(|| evaluated(&l));
        (
            files::pockets(spec, &ev),
            files::rejected(spec, &ev),
            files::summary(spec, &ev),
        )
    };
    let (one, two) = (on(1), on(2));
    assert!(one.0.lines().count() > 1000);
    assert!(one == two, "the files differ between 1 and 2 threads");
}

/// Bad values are refused when the scenario is loaded, at their field (line and column), with
/// the valid range.
#[test]
fn bad_values_are_located_with_their_range() {
    let d = dir("bad");
    let cases = [
        (
            format!("Distribution((name: \"b\", bed: {PERTURBED}, seeds: 0, f_over_w: [2.0]))"),
            "studies[0].seeds",
            "[1, 10000]",
        ),
        (
            format!(
                "Distribution((name: \"b\", bed: {PERTURBED}, grain_ratios: [0.1], f_over_w: [2.0]))"
            ),
            "studies[0].grain_ratios",
            "[0.2, 5]",
        ),
        (
            format!("Distribution((name: \"b\", bed: {PERTURBED}, f_over_w: [-1.0]))"),
            "studies[0].f_over_w",
            "(0, 1e6]",
        ),
        (
            format!("Distribution((name: \"b\", bed: {PERFECT}, seeds: 4, f_over_w: [2.0]))"),
            "studies[0].seeds",
            "perturb",
        ),
        (
            format!(
                "Distribution((name: \"b\", bed: {PERTURBED}, f_over_w: [2.0], dem: Some((pockets: 2, tolerance: 1.0))))"
            ),
            "studies[0].dem.tolerance",
            "[1e-7, 0.1]",
        ),
        (
            format!(
                "Distribution((name: \"b\", bed: {PERTURBED}, f_over_w: [2.0], levels: [Lambda(3.0)], dem: Some((pockets: 2))))"
            ),
            "studies[0].levels",
            "Lambda(λ ≤ 1) or Crest",
        ),
        (
            format!(
                "Distribution((name: \"b\", bed: {PERTURBED}, f_over_w: [2.0], region: Some(Box(min: (1.0, 1.0, 1.0), max: (2.0, 2.0, 2.0)))))"
            ),
            "studies[0].region",
            "no pocket",
        ),
        (
            format!(
                "Distribution((name: \"b\", bed: {PERTURBED}, sortings: Some([1.5]), f_over_w: [2.0]))"
            ),
            "studies[0].sortings",
            "[0, 1]",
        ),
        (
            format!(
                "Distribution((name: \"b\", bed: {PERTURBED}, sortings: Some([0.1, 0.1]), f_over_w: [2.0]))"
            ),
            "studies[0].sortings",
            "once",
        ),
        (
            // A written Uniform that leaves out the nominal 8 mm: the log-normal about it cannot.
            "Distribution((name: \"b\", bed: Inline((pieces: [(kind: HexLayer(nx: 6, ny: 6, diameter: 0.008), perturb: Some((seed: 1, diameter: Some(Uniform(min: 0.006, max: 0.007)))))])), sortings: Some([0.1]), f_over_w: [2.0]))".to_string(),
            "studies[0].sortings",
            "must lie in [min, max]",
        ),
        (
            format!(
                "Distribution((name: \"b\", bed: {PERFECT}, sortings: Some([0.1]), f_over_w: [2.0]))"
            ),
            "studies[0].sortings",
            "no piece of the bed has random diameters",
        ),
        (
            "Distribution((name: \"b\", bed: Path(\"missing.ron\"), f_over_w: [2.0]))".to_string(),
            "studies[0].bed",
            "missing.ron",
        ),
    ];
    for (study, field, range) in cases {
        let e = scenario(&d, &study).unwrap_err();
        match &e {
            RunnerError::Scenario {
                field: f,
                location,
                message,
                ..
            } => {
                assert_eq!(f, field, "{e}");
                assert!(location.is_some(), "{e}: not located");
                assert!(message.contains(range), "{e}: no range {range:?}");
            }
            other => panic!("{field}: {other}"),
        }
    }
}

/// The quantiles are the type-7 ones, and +∞ ranks above every finite value.
#[test]
fn quantiles_rank_infinity_last() {
    let s = Stats::of(&[4.0, 1.0, 3.0, 2.0, f64::INFINITY]);
    assert_eq!(s.n, 5);
    assert_eq!(s.infinite, 1);
    assert_eq!(s.q[2], 3.0);
    assert!((s.q[0] - 1.4).abs() < 1e-15);
    assert!(s.q[4].is_infinite());
    assert_eq!(s.mean, 2.5);
}

/// What a sorting does to a spec: a perturbed layer keeps its bounds and gets `LogNormal(σ)`; a
/// poured sieve gets a log-normal of its median by number (2.578 mm on this curve, the bed
/// crate's test works it out by hand) truncated at
/// e^{±3σ}; σ = 0 drops the perturbed diameter and pours equal grains; a piece without random
/// diameters is left alone.
#[test]
fn a_sorting_rewrites_the_random_pieces_only() {
    use entrain_bed::{DiameterDistribution as D, GrainSizes, PieceKind};
    let spec = BedSpec::from_ron(
        r#"(pieces: [
            (kind: HexLayer(nx: 4, ny: 4, diameter: 0.008)),
            (kind: HexLayer(nx: 4, ny: 4, diameter: 0.008, gap: 0.002),
             perturb: Some((seed: 1, diameter: Some(Uniform(min: 0.006, max: 0.010))))),
            (kind: Poured(seed: 2, grains: 10, x: (0.0, 0.04), y: (0.0, 0.04),
             diameter: Sieve(curve: [(0.002, 0.0), (0.004, 0.3), (0.008, 0.8), (0.016, 1.0)]))),
        ])"#,
        "t.ron",
    )
    .unwrap();
    let s = sample::sorted(&spec, 0.2).unwrap();
    assert_eq!(s.pieces[0], spec.pieces[0]);
    assert_eq!(
        s.pieces[1].perturb.as_ref().unwrap().diameter,
        Some(D::LogNormal {
            sigma: 0.2,
            min: 0.006,
            max: 0.010
        })
    );
    // The sieve's median by number, 2.578 mm (worked out by hand in the bed crate's test).
    let d50 = match &spec.pieces[2].kind {
        PieceKind::Poured { diameter, .. } => diameter.median(),
        other => panic!("{other:?}"),
    };
    assert!((d50 / 0.0025782 - 1.0).abs() < 2e-4, "{d50}");
    match &s.pieces[2].kind {
        PieceKind::Poured {
            diameter:
                GrainSizes::LogNormal {
                    median,
                    sigma,
                    min,
                    max,
                },
            ..
        } => {
            assert!((median / d50 - 1.0).abs() < 1e-12);
            assert_eq!(*sigma, 0.2);
            assert!((min / (d50 * (-0.6f64).exp()) - 1.0).abs() < 1e-12);
            assert!((max / (d50 * 0.6f64.exp()) - 1.0).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    let z = sample::sorted(&spec, 0.0).unwrap();
    assert_eq!(z.pieces[1].perturb.as_ref().unwrap().diameter, None);
    assert!(matches!(
        z.pieces[2].kind,
        PieceKind::Poured { diameter: GrainSizes::Equal { diameter }, .. } if (diameter / d50 - 1.0).abs() < 1e-12
    ));
    let plain = BedSpec::from_ron(
        r#"(pieces: [(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008))])"#,
        "p.ron",
    )
    .unwrap();
    assert!(
        sample::sorted(&plain, 0.1)
            .unwrap_err()
            .contains("no piece")
    );
}

/// Normal and log-normal perturbations become the log-normal of the sorting with their bounds;
/// the rows' keys carry the sorting only when the study has sortings, so a study written before
/// sortings keeps its keys (and a resumed run its rows).
#[test]
fn sortings_rewrite_every_perturbation_and_leave_old_keys_alone() {
    use entrain_bed::DiameterDistribution as D;
    for written in [
        "Normal(std: 0.0002, min: 0.0076, max: 0.0081)",
        "LogNormal(sigma: 0.01, min: 0.0076, max: 0.0081)",
    ] {
        let spec = BedSpec::from_ron(
            &format!(
                "(pieces: [(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008, gap: 0.0002), perturb: Some((seed: 1, diameter: Some({written}))))])"
            ),
            "t.ron",
        )
        .unwrap();
        let s = sample::sorted(&spec, 0.05).unwrap();
        assert_eq!(
            s.pieces[0].perturb.as_ref().unwrap().diameter,
            Some(D::LogNormal {
                sigma: 0.05,
                min: 0.0076,
                max: 0.0081
            }),
            "{written}"
        );
    }
    let d = dir("keys");
    let without = scenario(
        &d,
        &format!("Distribution((name: \"k\", bed: {PERTURBED}, f_over_w: [2.0]))"),
    )
    .unwrap();
    let with = scenario(
        &d,
        &format!(
            "Distribution((name: \"k\", bed: {PERTURBED}, sortings: Some([0.0, 0.1]), f_over_w: [2.0]))"
        ),
    )
    .unwrap();
    assert_eq!(
        spec_of(&without).summary_id((0, 0, 0, 0)).key,
        "summary:ratio=1:crest:2"
    );
    assert_eq!(
        spec_of(&with).summary_id((1, 0, 0, 0)).key,
        "summary:sorting=0.1:ratio=1:crest:2"
    );
}
