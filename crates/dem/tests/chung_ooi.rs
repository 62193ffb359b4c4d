//! Chung & Ooi's single-impact benchmarks, tests 1–8, run through the DEM engine
//! (`entrain_dem::Engine`: its neighbour search, walls, mobile–mobile pairs, fixed spheres,
//! per-contact history and velocity-Verlet integration), not through the contact crate's own
//! two-body integrator.
//!
//! 1–2: elastic head-on impacts (sphere–sphere, sphere–rigid plane) against Hertz's impact
//! solution (Johnson 1985, Contact Mechanics, §11.1): peak overlap, peak force, contact duration.
//! 3: normal restitution of the Hertz–Tsuji dashpot set from e. 4–8: oblique and spinning impacts
//! with Hertz–Mindlin against the rigid-body limits of a Coulomb impact (sliding throughout the
//! contact); in the partly sticking regime, the bound that friction imposes (|J_t| ≤ μ J_n) and
//! trend checks (the friction impulse grows to its cap, stays clearly below it well inside the
//! regime, and the contact point leaves slipping backwards somewhere in it).
//!
//! Sources: Chung Y. C., Ooi J. Y. (2011), Benchmark tests for verifying discrete element
//! modelling codes at particle impact level, Granular Matter 13, 643–656 (set-ups and the Ψ1, Ψ2
//! normalisation); Johnson K. L. (1985), Contact Mechanics, Cambridge University Press (Hertz).
//! Parameters as in `docs/physics.md` §5 of the project notes.
//!
//! Frame used throughout: z is the contact normal (a plane z = 0 with normal +z, or the line of
//! centres along z), x the tangential direction of motion, so a sphere on the floor rolling
//! towards +x has ω_y = +v/R. Every impact starts with a gap of three steps of approach, runs with
//! gravity off, and is measured after the bodies have separated.

use std::f64::consts::PI;

use entrain_contact::params::{
    Elastic, effective_modulus, effective_modulus_rigid, effective_shear_modulus,
    effective_shear_modulus_rigid,
};
use entrain_contact::{
    ContactLaw, HertzDamping, HertzFrictionless, HertzMindlin, HertzNormal, Law, MindlinTangential,
    NoRolling, Plane, Tension,
};
use entrain_dem::{Engine, FixedSpheres, TimeStep, Wall};
use glam::DVec3;

// ---------------------------------------------------------------------------------------------
// Materials (E Pa, ν, ρ kg/m³), per test as in the benchmark's table.

#[derive(Debug, Clone, Copy)]
struct Material {
    name: &'static str,
    youngs: f64,
    poisson: f64,
    density: f64,
}

impl Material {
    fn elastic(&self) -> Elastic {
        Elastic::new(self.youngs, self.poisson).unwrap()
    }

    fn mass(&self, radius: f64) -> f64 {
        self.density * 4.0 / 3.0 * PI * radius.powi(3)
    }

    /// (1 − ν²)/E, the compliance that enters E*.
    fn compliance(&self) -> f64 {
        (1.0 - self.poisson * self.poisson) / self.youngs
    }
}

const GLASS: Material = Material {
    name: "glass",
    youngs: 4.8e10,
    poisson: 0.20,
    density: 2800.0,
};
const LIMESTONE: Material = Material {
    name: "limestone",
    youngs: 2.0e10,
    poisson: 0.25,
    density: 2500.0,
};
/// Test 2's aluminium alloy (ν = 0.30, ρ = 2699); tests 6–8 use [`AL_ALLOY`].
const AL_ALLOY_T2: Material = Material {
    name: "Al alloy",
    youngs: 7.0e10,
    poisson: 0.30,
    density: 2699.0,
};
const MG_ALLOY: Material = Material {
    name: "Mg alloy",
    youngs: 4.0e10,
    poisson: 0.35,
    density: 1800.0,
};
const AL_OXIDE: Material = Material {
    name: "Al oxide",
    youngs: 3.8e11,
    poisson: 0.23,
    density: 4000.0,
};
const CAST_IRON: Material = Material {
    name: "cast iron",
    youngs: 1.0e11,
    poisson: 0.25,
    density: 7000.0,
};
const STEEL: Material = Material {
    name: "steel",
    youngs: 2.08e11,
    poisson: 0.30,
    density: 7850.0,
};
const AL_ALLOY: Material = Material {
    name: "Al alloy",
    youngs: 7.0e10,
    poisson: 0.33,
    density: 2700.0,
};

// ---------------------------------------------------------------------------------------------
// Step size.

/// Steps per elastic Hertz contact time at the test's impact speed. Velocity Verlet's error in an
/// elastic impact is O((π/N)²) ≈ 1e-5 here and peaks sampled at steps miss by about the same; a
/// damped contact adds the first-order lag of the dashpot (it sees the half-step velocity),
/// 1e-5 … 7e-4 here (see the notes of tests 3 and 4). The whole file runs 55 impacts of
/// ~1000–2000 steps each in a few hundredths of a second.
const STEPS_PER_CONTACT: f64 = 1000.0;

// ---------------------------------------------------------------------------------------------
// References.

/// Hertz's elastic impact (Johnson 1985, §11.1) of a pair with effective modulus E*, radius R*,
/// mass m* at relative normal speed v.
#[derive(Debug, Clone, Copy)]
struct HertzReference {
    max_overlap: f64,
    max_force: f64,
    contact_time: f64,
}

fn hertz_reference(e_star: f64, r_star: f64, m_star: f64, v: f64) -> HertzReference {
    let max_overlap = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    HertzReference {
        max_overlap,
        max_force: 4.0 / 3.0 * e_star * r_star.sqrt() * max_overlap.powf(1.5),
        // t_c v / δ_max = 2 ∫₀¹ dx / √(1 − x^{5/2}) = 2.9433 (Johnson rounds it to 2.94).
        contact_time: 2.9433 * max_overlap / v,
    }
}

fn rel(measured: f64, reference: f64) -> f64 {
    (measured - reference).abs() / reference.abs()
}

// ---------------------------------------------------------------------------------------------
// Laws.

fn hertz_elastic(e_star: f64) -> HertzFrictionless {
    Law::normal_only(
        HertzNormal::new(e_star, HertzDamping::Coefficient(0.0), Tension::Allowed).unwrap(),
    )
}

/// Hertz with the Tsuji dashpot set from e (tension allowed, so the dashpot's impulse over a
/// contact is exactly zero and the friction cap μ F_el integrates to μ m (1 + e) v_n), and
/// Mindlin's no-slip spring capped at μ F_el. No tangential dashpot: the sliding limits do not
/// depend on it (a sliding contact carries exactly the cap).
fn hertz_mindlin(e_star: f64, g_star: f64, e: f64, mu: f64) -> HertzMindlin {
    Law::new(
        HertzNormal::new(e_star, HertzDamping::Restitution(e), Tension::Allowed).unwrap(),
        MindlinTangential::new(g_star, mu, 0.0, false).unwrap(),
        NoRolling,
    )
}

// ---------------------------------------------------------------------------------------------
// Scenes. Each returns an engine whose step has been checked against its stability limit.

fn finish<L: ContactLaw>(mut e: Engine<L>, dt: f64) -> Engine<L> {
    let used = e.resolve().expect("step within the stability limit");
    assert_eq!(used, dt);
    e
}

/// One sphere over the rigid plane z = 0, a gap `gap` above it.
fn on_plane<L: ContactLaw>(
    law: L,
    mat: Material,
    radius: f64,
    gap: f64,
    v: DVec3,
    w: DVec3,
    dt: f64,
) -> Engine<L> {
    let mut e = Engine::new(
        law,
        FixedSpheres::new(vec![], vec![]),
        DVec3::ZERO,
        TimeStep::Fixed(dt),
    );
    e.add_wall(Wall::Plane(Plane::new(DVec3::ZERO, DVec3::Z).unwrap()));
    let i = e.add_sphere(DVec3::new(0.0, 0.0, radius + gap), radius, mat.density);
    e.set_velocity(i, v);
    e.set_angular_velocity(i, w);
    finish(e, dt)
}

/// Two equal mobile spheres on the z axis, body 0 above, `gap` apart.
#[allow(clippy::too_many_arguments)]
fn pair<L: ContactLaw>(
    law: L,
    mat: Material,
    radius: f64,
    gap: f64,
    (v0, w0): (DVec3, DVec3),
    (v1, w1): (DVec3, DVec3),
    dt: f64,
) -> Engine<L> {
    let mut e = Engine::new(
        law,
        FixedSpheres::new(vec![], vec![]),
        DVec3::ZERO,
        TimeStep::Fixed(dt),
    );
    let h = radius + 0.5 * gap;
    let a = e.add_sphere(DVec3::new(0.0, 0.0, h), radius, mat.density);
    let b = e.add_sphere(DVec3::new(0.0, 0.0, -h), radius, mat.density);
    e.set_velocity(a, v0);
    e.set_angular_velocity(a, w0);
    e.set_velocity(b, v1);
    e.set_angular_velocity(b, w1);
    finish(e, dt)
}

/// A mobile sphere of radius `r1` over an immobile one of radius `r2` centred at the origin.
#[allow(clippy::too_many_arguments)]
fn on_fixed_sphere<L: ContactLaw>(
    law: L,
    mat: Material,
    r1: f64,
    r2: f64,
    gap: f64,
    v: DVec3,
    w: DVec3,
    dt: f64,
) -> Engine<L> {
    let bed = FixedSpheres::new(vec![DVec3::ZERO], vec![r2]);
    let mut e = Engine::new(law, bed, DVec3::ZERO, TimeStep::Fixed(dt));
    let i = e.add_sphere(DVec3::new(0.0, 0.0, r1 + r2 + gap), r1, mat.density);
    e.set_velocity(i, v);
    e.set_angular_velocity(i, w);
    finish(e, dt)
}

// ---------------------------------------------------------------------------------------------
// Measurement.

/// What stepping through one impact shows.
#[derive(Debug, Clone, Copy)]
struct Track {
    /// Largest overlap at a step (m).
    max_overlap: f64,
    /// Largest |contact force| on body 0 at a step (N).
    max_force: f64,
    /// From first touch to separation, both interpolated linearly in the gap within their step (s).
    contact_time: f64,
}

/// Steps `e` through one impact: until the `gap` (m, negative while overlapping) has gone
/// negative and come back positive. The bodies' velocities afterwards are the rebound ones.
fn impact<L: ContactLaw>(e: &mut Engine<L>, gap: impl Fn(&Engine<L>) -> f64) -> Track {
    let dt = e.dt();
    let mut g_prev = gap(e);
    assert!(g_prev > 0.0, "the bodies must start apart");
    let mut start: Option<f64> = None;
    let (mut max_overlap, mut max_force) = (0.0_f64, 0.0_f64);
    for _ in 0..(50.0 * STEPS_PER_CONTACT) as usize {
        let t0 = e.time();
        e.step().expect("the engine steps through the impact");
        let g = gap(e);
        // Where the gap crosses zero within the step just taken (linear in the gap).
        let crossing = t0 + dt * g_prev / (g_prev - g);
        match start {
            None if g < 0.0 => start = Some(crossing),
            None => {}
            Some(_) if g < 0.0 => {}
            Some(t_start) => {
                return Track {
                    max_overlap,
                    max_force,
                    contact_time: crossing - t_start,
                };
            }
        }
        if g < 0.0 {
            max_overlap = max_overlap.max(-g);
            max_force = max_force.max(e.force(0).length());
        }
        g_prev = g;
    }
    panic!("no separation within {} contact times", 50);
}

fn plane_gap<L: ContactLaw>(e: &Engine<L>) -> f64 {
    e.position(0).z - e.radius(0)
}

fn pair_gap<L: ContactLaw>(e: &Engine<L>) -> f64 {
    (e.position(0) - e.position(1)).length() - e.radius(0) - e.radius(1)
}

/// The gap of body 0 to an immobile sphere of radius `r2` at the origin.
fn fixed_gap<L: ContactLaw>(r2: f64) -> impl Fn(&Engine<L>) -> f64 {
    move |e| e.position(0).length() - e.radius(0) - r2
}

/// Checks δ_max, F_max and t_c of an elastic impact against Hertz, and the rebound speed.
fn check_hertz(label: &str, track: &Track, reference: &HertzReference, restitution: f64) {
    // Integration and sampling errors are ~1e-5 at 1000 steps per contact (see
    // STEPS_PER_CONTACT); 1e-3 leaves a factor ~100 and still catches a 1 % error in E*, R* or
    // m* (δ_max moves by 0.4 % for 1 % in E*, and by 13 % for R instead of R*).
    const HERTZ_TOL: f64 = 1e-3;
    // Velocity Verlet conserves the energy of an elastic impact to O((ω dt)²) ≈ 1e-5 once the
    // bodies are apart; 1e-4 is a factor 10 above that.
    const ELASTIC_REBOUND_TOL: f64 = 1e-4;
    let (d, f, t) = (
        rel(track.max_overlap, reference.max_overlap),
        rel(track.max_force, reference.max_force),
        rel(track.contact_time, reference.contact_time),
    );
    eprintln!(
        "{label}: δ_max {:.6e} m (Hertz {:.6e}, rel {d:.1e}); F_max {:.6e} N (Hertz {:.6e}, rel \
         {f:.1e}); t_c {:.6e} s (Hertz {:.6e}, rel {t:.1e}); rebound/impact speed {restitution:.7}",
        track.max_overlap,
        reference.max_overlap,
        track.max_force,
        reference.max_force,
        track.contact_time,
        reference.contact_time,
    );
    assert!(d < HERTZ_TOL, "{label}: δ_max off by {d:e}");
    assert!(f < HERTZ_TOL, "{label}: F_max off by {f:e}");
    assert!(t < HERTZ_TOL, "{label}: t_c off by {t:e}");
    assert!(
        (restitution - 1.0).abs() < ELASTIC_REBOUND_TOL,
        "{label}: elastic rebound {restitution}"
    );
}

// ---------------------------------------------------------------------------------------------
// Test 1: two equal spheres, head on, elastic.

#[test]
fn test1_equal_spheres_head_on_elastic_match_hertz() {
    let (radius, speed) = (0.01, 10.0);
    for mat in [GLASS, LIMESTONE] {
        // Two deformable spheres of one material: E* = E / (2 (1 − ν²)), R* = R/2, m* = m/2,
        // impact speed v = 2 × 10 m/s.
        let e_star_ref = 1.0 / (2.0 * mat.compliance());
        let e_star = effective_modulus(mat.elastic(), mat.elastic()).unwrap();
        let v = 2.0 * speed;
        let reference = hertz_reference(e_star_ref, 0.5 * radius, 0.5 * mat.mass(radius), v);
        let dt = reference.contact_time / STEPS_PER_CONTACT;
        let mut e = pair(
            hertz_elastic(e_star),
            mat,
            radius,
            3.0 * v * dt,
            (DVec3::new(0.0, 0.0, -speed), DVec3::ZERO),
            (DVec3::new(0.0, 0.0, speed), DVec3::ZERO),
            dt,
        );
        let track = impact(&mut e, pair_gap);
        let restitution = (e.velocity(0).z - e.velocity(1).z) / v;
        check_hertz(
            &format!("test 1, {}", mat.name),
            &track,
            &reference,
            restitution,
        );
        // The impact is symmetric: momentum stays zero.
        assert!((e.velocity(0).z + e.velocity(1).z).abs() < 1e-9 * speed);
    }
}

// ---------------------------------------------------------------------------------------------
// Test 2: sphere on a rigid plane, elastic.

#[test]
fn test2_sphere_on_rigid_plane_elastic_matches_hertz() {
    let (radius, speed) = (0.1, 0.2);
    for mat in [AL_ALLOY_T2, MG_ALLOY] {
        // Rigid plane: E* = E / (1 − ν²), R* = R, m* = m.
        let e_star_ref = 1.0 / mat.compliance();
        let e_star = effective_modulus_rigid(mat.elastic()).unwrap();
        let reference = hertz_reference(e_star_ref, radius, mat.mass(radius), speed);
        let dt = reference.contact_time / STEPS_PER_CONTACT;
        let mut e = on_plane(
            hertz_elastic(e_star),
            mat,
            radius,
            3.0 * speed * dt,
            DVec3::new(0.0, 0.0, -speed),
            DVec3::ZERO,
            dt,
        );
        let track = impact(&mut e, plane_gap);
        check_hertz(
            &format!("test 2, {}", mat.name),
            &track,
            &reference,
            e.velocity(0).z / speed,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Test 3: normal impact on a plane with a set restitution.

#[test]
fn test3_normal_restitution_equals_the_input() {
    // The contact crate converts e to Tsuji's α exactly (to 1e-9 in its own integration). Through
    // the engine the dashpot sees the half-step velocity, an O(dt/t_c) lag: measured −1.8e-4 at
    // e = 0.2 and 1000 steps per contact (−9.4e-5 at 2000), less at larger e, 2e-9 at e = 1.
    // 1e-3 allows for that lag with a factor 5 and still fails a 0.5 % error in e.
    const RESTITUTION_TOL: f64 = 1e-3;
    let (radius, speed) = (2.5e-3, 3.9);
    for mat in [AL_OXIDE, CAST_IRON] {
        let e_star = effective_modulus_rigid(mat.elastic()).unwrap();
        let t_c = hertz_reference(e_star, radius, mat.mass(radius), speed).contact_time;
        let dt = t_c / STEPS_PER_CONTACT;
        for target in [0.2, 0.4, 0.6, 0.8, 1.0] {
            let law = Law::normal_only(
                HertzNormal::new(e_star, HertzDamping::Restitution(target), Tension::Allowed)
                    .unwrap(),
            );
            let mut e = on_plane(
                law,
                mat,
                radius,
                3.0 * speed * dt,
                DVec3::new(0.0, 0.0, -speed),
                DVec3::ZERO,
                dt,
            );
            let track = impact(&mut e, plane_gap);
            let measured = e.velocity(0).z / speed;
            eprintln!(
                "test 3, {}: input e {target:.1}, rebound v_out/v_in {measured:.6} (diff \
                 {:+.1e}), contact {:.3e} s",
                mat.name,
                measured - target,
                track.contact_time
            );
            assert!(
                (measured - target).abs() < RESTITUTION_TOL,
                "test 3, {}: e {target} gave {measured}",
                mat.name
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Rigid-body limits of a Coulomb impact (used by tests 4–8).
//
// A solid sphere (I = (2/5) m R²) meets a partner that is immobile at the contact point (a plane,
// a fixed sphere, or the mid-plane of a symmetric pair). The normal impulse is J_n = m (1 + e) v_n.
// With the tension allowed the Tsuji dashpot's impulse ∫ c(δ) δ' dt = α √(m K) ∫ δ^{1/4} dδ is
// zero over a contact that starts and ends at δ = 0, so the elastic force alone carries J_n and
// the friction cap μ F_el integrates to μ J_n. While the contact point slides the tangential
// impulse is J_t = μ J_n against the slip; it changes the centre's tangential velocity by
// J_t/m = μ (1 + e) v_n and the spin by J_t R / I = (5/2) μ (1 + e) v_n / R, so the slip speed
// u = v_t − ω_y R (frame of this file) falls by (7/2) μ (1 + e) v_n. Hence the sliding regime
//     |u_in| ≥ (7/2) μ (1 + e) v_n,
// in which these changes are the outcome; below it the slip stops (a rigid sphere then leaves
// rolling). In either regime |J_t| ≤ μ J_n, since |F_t| ≤ μ F_el at every step: the sliding
// values bound the tangential changes, which is the first check of the sticking regime.
//
// Two errors of the engine's model shift the sliding values, both small and both measured:
// - the contact point sits mid-overlap, so the friction's lever arm is R − δ/2, not R: the spin
//   change falls short by about 0.4 δ_max / R;
// - the normal dashpot sees the half-step velocity, which leaves its impulse O(dt/t_c) off zero,
//   so the elastic impulse (and the cap's) is short by ~7e-4 at e = 0.5 and 1000 steps per
//   contact (halving with dt: 3.3e-4 at 2000 steps), and ~1e-5 at e = 0.98.

/// The change of tangential velocity (m/s) and of spin × R (m/s) of a fully sliding impact.
fn sliding_changes(mu: f64, e: f64, v_n: f64) -> (f64, f64) {
    (mu * (1.0 + e) * v_n, 2.5 * mu * (1.0 + e) * v_n)
}

/// Smallest slip speed at incidence for which the contact slides throughout (m/s).
fn sliding_threshold(mu: f64, e: f64, v_n: f64) -> f64 {
    3.5 * mu * (1.0 + e) * v_n
}

/// One run of a sweep, for the trend checks.
#[derive(Debug, Clone, Copy)]
struct TrendPoint {
    /// Incident slip speed over the sliding threshold.
    drive: f64,
    /// Friction impulse over its cap μ J_n, from the change of the centre's tangential velocity
    /// (no lever arm in it).
    impulse: f64,
    /// Rebound slip of the contact point over the incident slip.
    slip_ratio: f64,
}

/// Trend checks of a sweep ordered by incident slip, beyond the friction bound:
/// - the friction impulse grows with the incident slip up to its cap (it is the cap once the
///   contact slides throughout, and below it a contact that sticks for part of the impact
///   carries less than the cap from then on);
/// - well inside the sticking regime (incident slip ≤ half the threshold) the impulse stays
///   clearly below the cap: a rigid sticking sphere would take the fraction `drive` of it, a
///   contact that never sticks all of it;
/// - somewhere in the sticking regime the contact point leaves slipping backwards: a rigid
///   sphere that sticks leaves rolling (slip 0) and a sliding one keeps slipping forwards, so a
///   reversed slip comes only from the tangential compliance of the Mindlin spring (the elastic
///   rebound of the stuck contact), the hallmark of the sticking regime of an elastic sphere.
fn check_trend(label: &str, points: &[TrendPoint]) {
    // The sliding runs agree to ~1e-3 (dashpot lag); a decrease larger than that is a real one.
    const MONOTONE_TOL: f64 = 2e-3;
    // Measured fractions at drive ≤ 0.5 are ≤ 0.63 (rigid sticking: ≤ 0.5); 0.9 fails a law that
    // does not stick (fraction 1) and leaves room for the elastic rebound.
    const STUCK_FRACTION_MAX: f64 = 0.9;
    // The smallest measured slip ratios are −0.30 (test 4) and −0.32 (tests 5–8); −0.1 is clear
    // of zero and of the rounding of a slip that merely stops.
    const REVERSAL_MAX: f64 = -0.1;
    for w in points.windows(2) {
        assert!(
            w[1].impulse > w[0].impulse - MONOTONE_TOL,
            "{label}: friction impulse falls from {:.4} to {:.4} of its cap between drives {:.3} \
             and {:.3}",
            w[0].impulse,
            w[1].impulse,
            w[0].drive,
            w[1].drive
        );
    }
    for p in points.iter().filter(|p| p.drive <= 0.5) {
        assert!(
            p.impulse < STUCK_FRACTION_MAX,
            "{label}: at drive {:.3} the friction impulse is {:.4} of its cap: it never stuck",
            p.drive,
            p.impulse
        );
    }
    let reversal = points
        .iter()
        .filter(|p| p.drive < 1.0)
        .map(|p| p.slip_ratio)
        .fold(f64::INFINITY, f64::min);
    assert!(
        reversal < REVERSAL_MAX,
        "{label}: no contact-point reversal in the sticking regime (smallest slip ratio {reversal})"
    );
}

// ---------------------------------------------------------------------------------------------
// Test 4: oblique impact on a plane, 5°–85°.

#[test]
fn test4_oblique_impact_on_a_plane_follows_the_sliding_limit() {
    // Angle convention: θ_i is measured from the normal, v_n = v cos θ_i, v_t = v sin θ_i, so
    // tan θ_i = v_t / v_n, and with the changes above (u_in = v_t, no spin at incidence):
    //   e_t = v_t'/v_t = 1 − μ (1 + e) cot θ_i,  ω' = (5/2) μ (1 + e) v cos θ_i / R,
    //   gross sliding for tan θ_i ≥ (7/2) μ (1 + e) = 0.638 (θ_i ≥ 32.5°).
    // These are the formulas of the benchmark, so its θ_i is measured from the normal too. The
    // rebound angle (from the normal) follows as tan θ_r = v_t' / (e v_n).
    let mat = AL_OXIDE;
    let (radius, speed, e, mu) = (2.5e-3, 3.9, 0.98, 0.092);
    // e_t in sliding: no lever arm enters v_t', and the dashpot lag is ~1e-5 at e = 0.98; with
    // μ (1 + e) cot θ ≤ 0.26 the error is < 1e-5 (measured); 5e-4 leaves room and still sees a
    // 0.3 % error in the friction impulse at 35°.
    const E_T_TOL: f64 = 5e-4;
    // Spin in sliding: lever arm R − δ/2 with δ_max/R ≤ 3e-3, so ≲ 1.2e-3 short (measured
    // 1.15e-3 at 35°, less at grazing incidence); 3e-3.
    const SPIN_TOL: f64 = 3e-3;
    // Rebound angle (rad): follows e_t and e_n, both within 1e-4 (measured); 1e-3 rad.
    const ANGLE_TOL: f64 = 1e-3;
    // Friction bound in the sticking regime: up to the same lever-arm and lag errors, 3e-3.
    const BOUND_TOL: f64 = 3e-3;
    let e_star = effective_modulus_rigid(mat.elastic()).unwrap();
    let g_star = effective_shear_modulus_rigid(mat.elastic()).unwrap();
    let law = hertz_mindlin(e_star, g_star, e, mu);
    let t_c = hertz_reference(e_star, radius, mat.mass(radius), speed).contact_time;
    let dt = t_c / STEPS_PER_CONTACT;
    let mut points = vec![];
    for degrees in [5.0_f64, 15.0, 25.0, 35.0, 45.0, 60.0, 75.0, 85.0] {
        let theta = degrees.to_radians();
        let (v_t, v_n) = (speed * theta.sin(), speed * theta.cos());
        let mut eng = on_plane(
            law,
            mat,
            radius,
            3.0 * v_n * dt,
            DVec3::new(v_t, 0.0, -v_n),
            DVec3::ZERO,
            dt,
        );
        impact(&mut eng, plane_gap);
        let (v, w) = (eng.velocity(0), eng.angular_velocity(0));
        let (e_t, e_n, spin, rebound) = (v.x / v_t, v.z / v_n, w.y, v.x.atan2(v.z));
        let (dv, dwr) = sliding_changes(mu, e, v_n);
        let e_t_slide = 1.0 - dv / v_t;
        let spin_slide = dwr / radius;
        let rebound_slide = (v_t - dv).atan2(e * v_n);
        let point = TrendPoint {
            drive: v_t / sliding_threshold(mu, e, v_n),
            impulse: (v_t - v.x) / dv,
            slip_ratio: (v.x - w.y * radius) / v_t,
        };
        let sliding = point.drive >= 1.0;
        eprintln!(
            "test 4, θ_i {degrees:4.1}° ({}): e_t {e_t:.5} (sliding limit {e_t_slide:.5}), ω' \
             {spin:.2} rad/s (sliding limit {spin_slide:.2}), θ_r {:.3}° (sliding limit {:.3}°), \
             e_n {e_n:.5}, friction impulse/cap {:.4}, slip out/in {:.4}",
            if sliding { "sliding" } else { "sticking" },
            rebound.to_degrees(),
            rebound_slide.to_degrees(),
            point.impulse,
            point.slip_ratio,
        );
        if sliding {
            assert!(
                (e_t - e_t_slide).abs() < E_T_TOL,
                "θ {degrees}: e_t {e_t} vs {e_t_slide}"
            );
            assert!(
                rel(spin, spin_slide) < SPIN_TOL,
                "θ {degrees}: ω {spin} vs {spin_slide}"
            );
            assert!(
                (rebound - rebound_slide).abs() < ANGLE_TOL,
                "θ {degrees}: θ_r {rebound}"
            );
        } else {
            // Friction cannot do more than in sliding: e_t above, spin below the sliding values.
            assert!(
                e_t > e_t_slide - BOUND_TOL,
                "θ {degrees}: e_t {e_t} below {e_t_slide}"
            );
            assert!(
                spin < spin_slide * (1.0 + BOUND_TOL),
                "θ {degrees}: ω {spin}"
            );
        }
        points.push(point);
    }
    check_trend("test 4", &points);
}

// ---------------------------------------------------------------------------------------------
// Test 5: fixed v_n, tangential velocity 0.1–21 m/s (Ψ1, Ψ2).

#[test]
fn test5_normalised_recoil_angle_follows_the_sliding_line() {
    // Chung & Ooi's normalised angles: Ψ1 = v_t / (μ v_n) of the incident contact point, and
    // Ψ2 = v_ct' / (μ v_n') of the rebounding contact point, v_ct' = v_t' − ω' R, v_n' = e v_n.
    // With the changes above (u_in = v_t): v_ct' = v_t − (7/2) μ (1 + e) v_n, so in the sliding
    // regime Ψ1 ≥ (7/2)(1 + e) = 7:  Ψ2 = (Ψ1 − (7/2)(1 + e)) / e, and the spin in units of
    // μ v_n / R is −(5/2)(1 + e) = −5 in Chung & Ooi's 2-D frame (x along the surface, y up, spin
    // about z = x × y, which is −y of this file's frame: Ω = −ω_y R / (μ v_n)).
    let mat = STEEL;
    let (radius, v_n, e, mu) = (10e-6, 5.0, 1.0, 0.3);
    // Ψ2 in sliding: v_t' is exact (e = 1: no dashpot), ω' R is short by the lever arm, ≈ 0.4
    // δ_max/R = 2.6e-3 (δ_max/R = 6.5e-3) of the 5 units the spin contributes: 0.013 (measured);
    // 0.03 still sees a 0.5 % error in the friction impulse.
    const PSI2_TOL: f64 = 0.03;
    // The spin itself: the same lever-arm shortfall, 2.6e-3 relative (measured); 5e-3.
    const SPIN_TOL: f64 = 5e-3;
    // Friction bound in the sticking regime, in units of Ψ (same lever-arm error): 0.03.
    const BOUND_TOL: f64 = 0.03;
    let e_star = effective_modulus_rigid(mat.elastic()).unwrap();
    let g_star = effective_shear_modulus_rigid(mat.elastic()).unwrap();
    let law = hertz_mindlin(e_star, g_star, e, mu);
    let t_c = hertz_reference(e_star, radius, mat.mass(radius), v_n).contact_time;
    let dt = t_c / STEPS_PER_CONTACT;
    let boundary = 3.5 * (1.0 + e);
    let mut points = vec![];
    for v_t in [0.1, 2.0, 4.0, 7.0, 10.0, 14.0, 17.5, 21.0] {
        let mut eng = on_plane(
            law,
            mat,
            radius,
            3.0 * v_n * dt,
            DVec3::new(v_t, 0.0, -v_n),
            DVec3::ZERO,
            dt,
        );
        impact(&mut eng, plane_gap);
        let (v, w) = (eng.velocity(0), eng.angular_velocity(0));
        let psi1 = v_t / (mu * v_n);
        let psi2 = (v.x - w.y * radius) / (mu * v.z);
        let omega = -w.y * radius / (mu * v_n);
        let psi2_slide = (psi1 - boundary) / e;
        let omega_slide = -2.5 * (1.0 + e);
        let point = TrendPoint {
            drive: psi1 / boundary,
            impulse: (v_t - v.x) / sliding_changes(mu, e, v_n).0,
            slip_ratio: (v.x - w.y * radius) / v_t,
        };
        let sliding = psi1 >= boundary;
        eprintln!(
            "test 5, v_t {v_t:5.1} m/s: Ψ1 {psi1:6.3} ({}), Ψ2 {psi2:7.3} (sliding line \
             {psi2_slide:7.3}), spin ω'R/(μ v_n) {omega:6.3} (sliding {omega_slide}), e_n {:.5}, \
             friction impulse/cap {:.4}",
            if sliding { "sliding" } else { "sticking" },
            v.z / v_n,
            point.impulse,
        );
        if sliding {
            assert!(
                (psi2 - psi2_slide).abs() < PSI2_TOL,
                "Ψ1 {psi1}: Ψ2 {psi2} vs {psi2_slide}"
            );
            assert!(rel(omega, omega_slide) < SPIN_TOL, "Ψ1 {psi1}: Ω {omega}");
        } else {
            assert!(
                psi2 > psi2_slide - BOUND_TOL,
                "Ψ1 {psi1}: Ψ2 {psi2} below the sliding line"
            );
            assert!(
                omega > omega_slide - BOUND_TOL,
                "Ψ1 {psi1}: Ω {omega} beyond the sliding spin"
            );
        }
        points.push(point);
    }
    check_trend("test 5", &points);
}

// ---------------------------------------------------------------------------------------------
// Tests 6–8: normal impact with spin ω0 (about +y), on a plane, on a twin, on a large fixed sphere.

/// What one spinning impact gives for the body that is followed.
#[derive(Debug, Clone, Copy)]
struct SpinRebound {
    omega0: f64,
    /// Tangential velocity after (m/s), towards +x for ω0 > 0 (the contact point slips towards
    /// −x, so friction pushes the centre towards +x).
    v_t: f64,
    /// Normal rebound velocity (m/s).
    v_n: f64,
    /// Spin after (rad/s).
    omega: f64,
}

/// Initial spins of tests 6–8 (rad/s), across the sliding threshold of 4.2 rad/s.
const SPINS: [f64; 8] = [0.175, 1.0, 2.0, 3.5, 5.0, 8.0, 14.0, 21.0];
/// Restitution and friction of tests 6–8.
const SPIN_E: f64 = 0.5;
const SPIN_MU: f64 = 0.4;

/// Checks a sweep of spinning impacts (approach speed `v_n` of the followed body) against the
/// sliding limits. From the note above with u_in = −ω0 R: the contact slides throughout for
/// ω0 ≥ (7/2) μ (1 + e) v_n / R (4.2 rad/s here), and then
///   v_t' = μ (1 + e) v_n,  ω0 − ω' = (5/2) μ (1 + e) v_n / R,  so
///   ω'/ω0 = 1 − (5/2) μ (1 + e) v_n / (ω0 R),
///   rebound angle from the normal θ_r = atan(v_t' / (e v_n)) = atan(μ (1 + e) / e) = 50.19°.
/// Below it the slip stops: a rigid sphere would leave rolling with v_t' = (2/7) ω0 R and
/// ω' = (2/7) ω0; friction bounds v_t' ≤ μ (1 + e) v_n and ω'/ω0 ≥ the sliding value.
fn check_spin_sweep(label: &str, runs: &[SpinRebound], radius: f64, v_n: f64) {
    let (e, mu) = (SPIN_E, SPIN_MU);
    // v_t' in sliding (relative): the dashpot lag leaves the cap's impulse ~7e-4 short at 1000
    // steps per contact (measured 6.7e-4); 2e-3.
    const VT_TOL: f64 = 2e-3;
    // ω0 − ω' in sliding (relative): the same 7e-4 plus the lever arm 0.4 δ_max/R ≈ 2e-4
    // (δ_max/R = 5e-4); 3e-3.
    const SPIN_CHANGE_TOL: f64 = 3e-3;
    // Rebound angle (rad): v_t' and e_n within 7e-4 and 1.2e-4 relative give ≤ 4e-4 rad; 1e-3.
    const ANGLE_TOL: f64 = 1e-3;
    // Friction bound in the sticking regime (relative): the same errors as above, 3e-3.
    const BOUND_TOL: f64 = 3e-3;
    let (dv, dwr) = sliding_changes(mu, e, v_n);
    let threshold = sliding_threshold(mu, e, v_n) / radius;
    let angle_slide = (dv / (e * v_n)).atan();
    let mut points = vec![];
    for r in runs {
        let ratio = r.omega / r.omega0;
        let ratio_slide = 1.0 - dwr / (r.omega0 * radius);
        let spin_change = (r.omega0 - r.omega) * radius;
        let angle = r.v_t.atan2(r.v_n);
        let point = TrendPoint {
            drive: r.omega0 / threshold,
            impulse: r.v_t / dv,
            slip_ratio: (r.v_t - r.omega * radius) / (-r.omega0 * radius),
        };
        let sliding = point.drive >= 1.0;
        eprintln!(
            "{label}, ω0 {:6.3} rad/s ({}): v_t' {:.5} m/s (sliding {dv:.5}; rolling {:.5}), \
             ω'/ω0 {ratio:.5} (sliding {ratio_slide:.5}; rolling {:.5}), θ_r {:.3}° (sliding \
             {:.3}°), e_n {:.5}, slip out/in {:.4}",
            r.omega0,
            if sliding { "sliding" } else { "sticking" },
            r.v_t,
            2.0 / 7.0 * r.omega0 * radius,
            2.0 / 7.0,
            angle.to_degrees(),
            angle_slide.to_degrees(),
            r.v_n / v_n,
            point.slip_ratio,
        );
        if sliding {
            assert!(
                rel(r.v_t, dv) < VT_TOL,
                "{label}, ω0 {}: v_t' {}",
                r.omega0,
                r.v_t
            );
            assert!(
                rel(spin_change, dwr) < SPIN_CHANGE_TOL,
                "{label}, ω0 {}: ω'/ω0 {ratio} vs {ratio_slide}",
                r.omega0
            );
            assert!(
                (angle - angle_slide).abs() < ANGLE_TOL,
                "{label}, ω0 {}: θ_r {angle}",
                r.omega0
            );
        } else {
            assert!(
                r.v_t < dv * (1.0 + BOUND_TOL),
                "{label}, ω0 {}: v_t' {} beyond the friction bound",
                r.omega0,
                r.v_t
            );
            assert!(
                spin_change < dwr * (1.0 + BOUND_TOL),
                "{label}, ω0 {}: ω'/ω0 {ratio} beyond the friction bound",
                r.omega0
            );
        }
        points.push(point);
    }
    check_trend(label, &points);
}

#[test]
fn test6_spinning_sphere_on_a_plane() {
    let mat = AL_ALLOY;
    let (radius, v_n) = (0.1, 0.2);
    let e_star = effective_modulus_rigid(mat.elastic()).unwrap();
    let g_star = effective_shear_modulus_rigid(mat.elastic()).unwrap();
    let law = hertz_mindlin(e_star, g_star, SPIN_E, SPIN_MU);
    let t_c = hertz_reference(e_star, radius, mat.mass(radius), v_n).contact_time;
    let dt = t_c / STEPS_PER_CONTACT;
    let runs: Vec<SpinRebound> = SPINS
        .iter()
        .map(|&omega0| {
            let mut eng = on_plane(
                law,
                mat,
                radius,
                3.0 * v_n * dt,
                DVec3::new(0.0, 0.0, -v_n),
                DVec3::new(0.0, omega0, 0.0),
                dt,
            );
            impact(&mut eng, plane_gap);
            let (v, w) = (eng.velocity(0), eng.angular_velocity(0));
            SpinRebound {
                omega0,
                v_t: v.x,
                v_n: v.z,
                omega: w.y,
            }
        })
        .collect();
    check_spin_sweep("test 6", &runs, radius, v_n);
}

#[test]
fn test7_two_equal_spinning_spheres() {
    // Body 0 above moving down at 0.2 m/s, body 1 below moving up at 0.2 m/s, both with the same
    // angular velocity ω0 ŷ. Their contact points then move at ∓ω0 R along x, so the surfaces rub
    // at 2 ω0 R. (In the benchmark's 2-D frame both spin the same way; each spin is ±ω0 relative
    // to its own outward normal. Opposite angular velocities would roll the surfaces on each
    // other without slip: that case is checked below, and nothing may happen in it.) The pair is
    // symmetric under a half turn about y, so the contact plane is a mirror and each sphere sees
    // what a sphere on a plane sees at v_n = 0.2 m/s: J_n = m* (1 + e) 0.4 = m (1 + e) 0.2, the
    // relative slip 2 ω0 R falls by 2 × (7/2) μ (1 + e) v_n, and test 6's limits apply to each body.
    let mat = AL_ALLOY;
    let (radius, v_n) = (0.1, 0.2);
    // E* and G* of two deformable spheres of one material; R* = R/2, m* = m/2, relative speed 2 v_n.
    let e_star = effective_modulus(mat.elastic(), mat.elastic()).unwrap();
    let g_star = effective_shear_modulus(mat.elastic(), mat.elastic()).unwrap();
    let law = hertz_mindlin(e_star, g_star, SPIN_E, SPIN_MU);
    let t_c = hertz_reference(e_star, 0.5 * radius, 0.5 * mat.mass(radius), 2.0 * v_n).contact_time;
    let dt = t_c / STEPS_PER_CONTACT;
    let run = |w0: DVec3, w1: DVec3| {
        let mut eng = pair(
            law,
            mat,
            radius,
            3.0 * 2.0 * v_n * dt,
            (DVec3::new(0.0, 0.0, -v_n), w0),
            (DVec3::new(0.0, 0.0, v_n), w1),
            dt,
        );
        impact(&mut eng, pair_gap);
        eng
    };
    // The pair's outcome must keep the half-turn symmetry (the engine treats the two bodies of a
    // mobile pair alike): rounding only.
    const SYMMETRY_TOL: f64 = 1e-9;
    let mut runs = vec![];
    for &omega0 in &SPINS {
        let w = DVec3::new(0.0, omega0, 0.0);
        let eng = run(w, w);
        let (v0, v1) = (eng.velocity(0), eng.velocity(1));
        let (w0, w1) = (eng.angular_velocity(0), eng.angular_velocity(1));
        let scale = v_n + omega0 * radius;
        assert!(
            (v0.x + v1.x).abs() < SYMMETRY_TOL * scale
                && (v0.z + v1.z).abs() < SYMMETRY_TOL * scale
                && (w0.y - w1.y).abs() * radius < SYMMETRY_TOL * scale,
            "test 7, ω0 {omega0}: outcome not symmetric: {v0} {v1} {w0} {w1}"
        );
        runs.push(SpinRebound {
            omega0,
            v_t: v0.x,
            v_n: v0.z,
            omega: w0.y,
        });
    }
    check_spin_sweep("test 7", &runs, radius, v_n);
    // Counter-rotating spheres: the contact points move together, so no friction acts at all.
    let omega0 = 10.0;
    let eng = run(DVec3::new(0.0, omega0, 0.0), DVec3::new(0.0, -omega0, 0.0));
    let (v0, w0, w1) = (
        eng.velocity(0),
        eng.angular_velocity(0),
        eng.angular_velocity(1),
    );
    eprintln!(
        "test 7, counter-rotating at ω0 = {omega0} rad/s: v_t' {:.2e} m/s, ω' {:.9} / {:.9}",
        v0.x, w0.y, w1.y
    );
    // No tangential slip at any step, so no tangential force: rounding only.
    const NO_SLIP_TOL: f64 = 1e-9;
    assert!(
        v0.x.abs() < NO_SLIP_TOL * omega0 * radius,
        "test 7: counter-rotating v_t' {}",
        v0.x
    );
    assert!(
        (w0.y - omega0).abs() < NO_SLIP_TOL * omega0
            && (w1.y + omega0).abs() < NO_SLIP_TOL * omega0
    );
}

#[test]
fn test8_small_spinning_sphere_on_a_large_immobile_one() {
    // A sphere of radius R1 = 0.1 m falls with spin ω0 on an immobile sphere of the same alloy
    // with R2 = 5 R1. The partner is immobile, so its contact point is at rest and test 6's
    // rigid-body limits hold unchanged (R1 is the lever arm; the partner's curvature enters only
    // R* = R1 R2 / (R1 + R2) = 5 R1/6, i.e. the contact time). During the ~1 ms contact the
    // sphere moves ≲ 0.12 mm along the surface, turning the normal by ≲ 2e-4 rad: negligible.
    let mat = AL_ALLOY;
    let (r1, v_n) = (0.1, 0.2);
    let r2 = 5.0 * r1;
    // Two deformable spheres of one material (one of them held): E* = E/(2 (1 − ν²)), m* = m1.
    let e_star = effective_modulus(mat.elastic(), mat.elastic()).unwrap();
    let g_star = effective_shear_modulus(mat.elastic(), mat.elastic()).unwrap();
    let law = hertz_mindlin(e_star, g_star, SPIN_E, SPIN_MU);
    let t_c = hertz_reference(e_star, r1 * r2 / (r1 + r2), mat.mass(r1), v_n).contact_time;
    let dt = t_c / STEPS_PER_CONTACT;
    let runs: Vec<SpinRebound> = SPINS
        .iter()
        .map(|&omega0| {
            let mut eng = on_fixed_sphere(
                law,
                mat,
                r1,
                r2,
                3.0 * v_n * dt,
                DVec3::new(0.0, 0.0, -v_n),
                DVec3::new(0.0, omega0, 0.0),
                dt,
            );
            impact(&mut eng, fixed_gap(r2));
            let (v, w) = (eng.velocity(0), eng.angular_velocity(0));
            SpinRebound {
                omega0,
                v_t: v.x,
                v_n: v.z,
                omega: w.y,
            }
        })
        .collect();
    check_spin_sweep("test 8", &runs, r1, v_n);
}
