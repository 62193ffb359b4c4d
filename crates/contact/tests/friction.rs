//! Coulomb-capped tangential springs, history rotation, frame objectivity, and EPSD rolling.

mod common;

use common::rel;
use entrain_contact::{
    Body, CapNormal, ContactLaw, EpsdRolling, HertzDamping, HertzMindlinEpsd, HertzNormal,
    Kinematics, Law, LinearCoulomb, LinearCoulombEpsd, LinearNormal, LinearTangential,
    MindlinTangential, NoFriction, NoRolling, Plane, Sliding, Tension, rotate_history,
};
use glam::{DQuat, DVec3};

const K: f64 = 1e8;
const MU: f64 = 0.5;
const R: f64 = 0.004;
const M: f64 = 2.1e-3;

/// A sphere held at overlap δ on a plane that the test drags tangentially.
fn held(overlap: f64, plane_velocity: DVec3) -> Kinematics {
    let s = Body::mobile(
        DVec3::new(0.0, 0.0, R - overlap),
        DVec3::ZERO,
        DVec3::ZERO,
        R,
        M,
    )
    .unwrap();
    let plane = Plane::new(DVec3::ZERO, DVec3::Z)
        .unwrap()
        .with_velocity(plane_velocity);
    Kinematics::sphere_plane(&s, &plane).unwrap().unwrap()
}

/// Elastic–perfectly-plastic force of a Coulomb spring driven along a path, exactly.
fn coulomb_loop_reference(path: &[f64], k: f64, limit: f64) -> Vec<f64> {
    let mut f = 0.0_f64;
    let mut prev = 0.0;
    path.iter()
        .map(|&s| {
            f = (f + k * (s - prev)).clamp(-limit, limit);
            prev = s;
            f
        })
        .collect()
}

#[test]
fn coulomb_cap_load_unload_loop_and_its_dissipation() {
    let law: LinearCoulomb = Law::new(
        LinearNormal::new(K, 0.0, Tension::Allowed).unwrap(),
        LinearTangential::new(K, MU, 0.0, true).unwrap(),
        NoRolling,
    );
    let overlap = 1e-5;
    let limit = MU * K * overlap; // μ F_n(spring) = 500 N
    let slip = limit / K; // 5 µm of elastic travel before slip
    let (dt, speed) = (1e-6, 1.0); // 1 µm per step
    // Plane goes +3 slip, −6 slip, +6 slip: one virgin branch and one full cycle.
    let steps = |n: usize, dir: f64| std::iter::repeat_n(dir, n);
    let n1 = (3.0 * slip / (speed * dt)).round() as usize;
    let dirs: Vec<f64> = steps(n1, 1.0)
        .chain(steps(2 * n1, -1.0))
        .chain(steps(2 * n1, 1.0))
        .collect();
    let mut state = <LinearCoulomb as ContactLaw>::State::default();
    let (mut s, mut path, mut forces) = (0.0, vec![], vec![]);
    let (mut work, mut dissipated_cycle, mut work_cycle) = (0.0, 0.0, 0.0);
    for (i, dir) in dirs.iter().enumerate() {
        let v = DVec3::new(dir * speed, 0.0, 0.0);
        let kin = held(overlap, v);
        let out = law.evaluate(&kin, &mut state, dt);
        s += dir * speed * dt;
        path.push(s);
        forces.push(out.force.x);
        // Work done on the sphere-plane spring by the moving plane (trapezoid of the force).
        let f_prev = if i == 0 { 0.0 } else { forces[i - 1] };
        let dw = 0.5 * (f_prev + out.force.x) * dir * speed * dt;
        work += dw;
        // From the end of the reversal (s = −3 slip) on: the half cycle −3 → +3 slip.
        if i >= 3 * n1 {
            dissipated_cycle += out.dissipation.friction;
            work_cycle += dw;
        }
        assert!(out.force.y.abs() < 1e-12 && (out.force.z - K * overlap).abs() < 1e-6);
    }
    let reference = coulomb_loop_reference(&path, K, limit);
    for (i, (f, r)) in forces.iter().zip(&reference).enumerate() {
        // Piecewise-linear motion is integrated exactly; only rounding remains.
        assert!((f - r).abs() < 1e-9 * limit, "step {i}: {f} vs {r}");
    }
    // Half cycle −3 slip → +3 slip: dissipation 2 F_y (2D − 2F_y/k) / 2 with D = 3 slip amplitude.
    let d = 3.0 * slip;
    let half_cycle = limit * (2.0 * d - 2.0 * slip);
    assert!(
        rel(dissipated_cycle, half_cycle) < 1e-9,
        "{dissipated_cycle} vs {half_cycle}"
    );
    // Energy balance over the whole path: work in = stored + dissipated.
    let stored =
        law.stored_energy(&held(overlap, DVec3::ZERO), &state) - 0.5 * K * overlap * overlap;
    let total_dissipated = {
        let mut st = <LinearCoulomb as ContactLaw>::State::default();
        dirs.iter()
            .map(|dir| {
                law.evaluate(
                    &held(overlap, DVec3::new(dir * speed, 0.0, 0.0)),
                    &mut st,
                    dt,
                )
                .dissipation
                .friction
            })
            .sum::<f64>()
    };
    assert!(
        rel(work, stored + total_dissipated) < 1e-9,
        "{work} vs {stored} + {total_dissipated}"
    );
    // The half cycle starts and ends at |F| = F_y, same stored energy: all the work is dissipated.
    assert!(
        rel(work_cycle, dissipated_cycle) < 1e-9,
        "{work_cycle} vs {dissipated_cycle}"
    );
}

#[test]
fn rotating_the_history_into_a_new_tangent_plane_keeps_its_length() {
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut uniform = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..1000 {
        let n_old = DVec3::new(uniform(), uniform(), uniform()).normalize();
        let h = DVec3::new(uniform(), uniform(), uniform()).reject_from(n_old) * 1e-5;
        let tilt = DQuat::from_axis_angle(
            DVec3::new(uniform(), uniform(), uniform()).normalize(),
            0.3 * uniform(),
        );
        let n_new = tilt * n_old;
        let twist = 0.1 * uniform();
        let rotated = rotate_history(h, n_new, twist);
        // Exact rescale: only rounding, 1e-14 relative.
        assert!(rel(rotated.length(), h.length()) < 1e-14);
        assert!(
            rotated.dot(n_new).abs() < 1e-14 * h.length(),
            "must lie in the new tangent plane"
        );
    }
}

/// Random kinematics of two touching spheres, as bodies.
fn random_pair(seed: u64) -> (Body, Body) {
    let mut s = seed;
    let mut u = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let n = DVec3::new(u(), u(), u()).normalize();
    let overlap = 1e-6 * (1.5 + u());
    let a = Body::mobile(
        DVec3::new(0.01 * u(), 0.01 * u(), 0.01 * u()),
        DVec3::new(u(), u(), u()) * 0.1,
        DVec3::new(u(), u(), u()) * 10.0,
        R,
        M,
    )
    .unwrap();
    let b = Body::mobile(
        a.position - n * (2.0 * R - overlap),
        DVec3::new(u(), u(), u()) * 0.1,
        DVec3::new(u(), u(), u()) * 10.0,
        R * 1.3,
        M * 2.0,
    )
    .unwrap();
    (a, b)
}

fn transform(b: &Body, q: DQuat, shift: DVec3) -> Body {
    Body {
        position: q * b.position + shift,
        velocity: q * b.velocity,
        angular_velocity: q * b.angular_velocity,
        ..*b
    }
}

fn objectivity_of<L: ContactLaw<State = S>, S, F: Fn(&S, DQuat) -> S>(
    law: &L,
    rotate_state: F,
    seeds: u64,
) where
    S: Copy + Default,
{
    for seed in 0..seeds {
        let (a, b) = random_pair(seed);
        let q = DQuat::from_euler(glam::EulerRot::ZYX, 0.3 + seed as f64, -1.1, 2.0);
        let shift = DVec3::new(3.0, -2.0, 5.0);
        let (ka, kb) = (
            Kinematics::sphere_sphere(&a, &b).unwrap().unwrap(),
            Kinematics::sphere_sphere(&transform(&a, q, shift), &transform(&b, q, shift))
                .unwrap()
                .unwrap(),
        );
        let mut s1 = S::default();
        // Build some history first, then evaluate in both frames.
        for _ in 0..5 {
            law.evaluate(&ka, &mut s1, 1e-6);
        }
        let mut s2 = rotate_state(&s1, q);
        let o1 = law.evaluate(&ka, &mut s1, 1e-6);
        let o2 = law.evaluate(&kb, &mut s2, 1e-6);
        let scale = o1.force.length();
        // Rounding of rotated f64 vectors: 1e-12 of the force scale.
        assert!(
            (q * o1.force - o2.force).length() < 1e-12 * scale,
            "{} force",
            law.name()
        );
        let tscale = scale * R;
        assert!(
            (q * o1.torque1 - o2.torque1).length() < 1e-12 * tscale,
            "{} torque1",
            law.name()
        );
        assert!(
            (q * o1.torque2 - o2.torque2).length() < 1e-12 * tscale,
            "{} torque2",
            law.name()
        );
        assert!(
            rel(
                o1.dissipation.total() + 1e-300,
                o2.dissipation.total() + 1e-300
            ) < 1e-9
        );
        assert!(rel(law.stored_energy(&ka, &s1), law.stored_energy(&kb, &s2)) < 1e-9);
    }
}

#[test]
fn forces_are_objective_under_rotation_and_translation_of_the_frame() {
    let linear: LinearCoulombEpsd = Law::new(
        LinearNormal::new(K, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(K, MU, 0.5, true).unwrap(),
        EpsdRolling::new(0.1, 2.25, 0.3).unwrap(),
    );
    objectivity_of(&linear, |s, q| ((), q * s.1, q * s.2), 50);
    let hertz: HertzMindlinEpsd = Law::new(
        HertzNormal::new(1e9, HertzDamping::Restitution(0.5), Tension::CutOff).unwrap(),
        MindlinTangential::new(4e8, 0.3, 0.2, false).unwrap(),
        EpsdRolling::new(0.05, 2.25, 0.0).unwrap(),
    );
    objectivity_of(&hertz, |s, q| ((), q * s.1, q * s.2), 50);
    let frictionless = Law::normal_only(LinearNormal::new(K, 0.5, Tension::Allowed).unwrap());
    objectivity_of(&frictionless, |_, _| ((), (), ()), 50);
}

#[test]
fn history_turns_with_a_rigidly_rotating_pair() {
    // Two spheres in contact spinning and orbiting together as one rigid body: no relative
    // motion at the contact, so the stored shear force must turn with the pair and keep its size.
    let law: LinearCoulomb = Law::new(
        LinearNormal::new(K, 0.0, Tension::Allowed).unwrap(),
        LinearTangential::new(K, MU, 0.0, true).unwrap(),
        NoRolling,
    );
    let overlap = 1e-5;
    for axis in [DVec3::X, DVec3::Z, DVec3::new(1.0, 0.0, 1.0).normalize()] {
        let omega = 2.0; // rad/s
        let n0 = DVec3::X;
        let h0 = DVec3::new(0.0, 1e-6, 0.0); // stored shear displacement, below the slip limit
        let mut state = ((), h0, ());
        let steps = 20_000;
        let angle = std::f64::consts::FRAC_PI_2;
        let dt = angle / omega / steps as f64;
        for i in 1..=steps {
            let q = DQuat::from_axis_angle(axis, omega * dt * i as f64);
            let n = q * n0;
            let w = omega * axis;
            let a = Body::mobile(
                0.5 * (2.0 * R - overlap) * n,
                w.cross(0.5 * (2.0 * R - overlap) * n),
                w,
                R,
                M,
            )
            .unwrap();
            let b = Body::mobile(
                -0.5 * (2.0 * R - overlap) * n,
                w.cross(-0.5 * (2.0 * R - overlap) * n),
                w,
                R,
                M,
            )
            .unwrap();
            let kin = Kinematics::sphere_sphere(&a, &b).unwrap().unwrap();
            assert!(
                kin.tangential_velocity.length() < 1e-12,
                "rigid motion has no slip"
            );
            law.evaluate(&kin, &mut state, dt);
        }
        let expected = DQuat::from_axis_angle(axis, angle) * h0;
        // Rounding leaves ~1e-17 m/s of "slip" in the rigid velocities; over 20 000 steps it adds
        // up to ~1e-12 of the stored length, far below 1e-9.
        assert!(
            rel(state.1.length(), h0.length()) < 1e-9,
            "axis {axis}: length kept: {} vs {}",
            state.1.length(),
            h0.length()
        );
        // First-order update per step, exact rescale: the direction error is O(ω dt) ≈ 1e-4 rad.
        assert!(
            (state.1 - expected).length() < 2e-4 * h0.length(),
            "axis {axis}: {:?} vs {expected:?}",
            state.1
        );
    }
}

#[test]
fn mindlin_stiffness_and_cap() {
    let g = 3e9;
    let t = MindlinTangential::new(g, 0.3, 0.0, true).unwrap();
    let law = Law::new(
        HertzNormal::new(1e10, HertzDamping::Coefficient(0.0), Tension::Allowed).unwrap(),
        t,
        NoRolling,
    );
    let overlap = 1e-6;
    let kin = held(overlap, DVec3::new(1e-3, 0.0, 0.0));
    let kt = 8.0 * g * (R * kin.overlap).sqrt();
    assert!(rel(t.stiffness(&kin), kt) < 1e-14);
    let mut state = Default::default();
    let dt = 1e-6;
    let out = law.evaluate(&kin, &mut state, dt);
    // One small step stays elastic: F = k_t v dt, dragged along +x.
    assert!(rel(out.force.x, kt * 1e-3 * dt) < 1e-12 && !out.sliding);
    let fast = held(overlap, DVec3::new(1e3, 0.0, 0.0));
    let out = law.evaluate(&fast, &mut state, dt);
    assert!(out.sliding && rel(out.force.x, 0.3 * out.normal.elastic) < 1e-12);
}

#[test]
fn epsd_rolling_moment_is_capped_and_opposes_relative_rolling() {
    let mu_r = 0.1;
    let law = Law::new(
        LinearNormal::new(K, 0.0, Tension::Allowed).unwrap(),
        NoFriction,
        EpsdRolling::new(mu_r, 2.25, 0.0).unwrap(),
    );
    let overlap = 1e-5;
    let plane = Plane::new(DVec3::ZERO, DVec3::Z).unwrap();
    let mut state = Default::default();
    let k_r = 2.25 * K * (mu_r * R).powi(2);
    let limit = mu_r * R * K * overlap;
    let dt = 1e-6;
    let omega_y = 1.0; // rolls about y
    let mut angle = 0.0;
    for _ in 0..400 {
        let s = Body::mobile(
            DVec3::new(0.0, 0.0, R - overlap),
            DVec3::ZERO,
            DVec3::new(0.0, omega_y, 0.0),
            R,
            M,
        )
        .unwrap();
        let kin = Kinematics::sphere_plane(&s, &plane).unwrap().unwrap();
        let out = law.evaluate(&kin, &mut state, dt);
        angle += omega_y * dt;
        let expected = -(k_r * angle).min(limit);
        assert!(
            (out.torque1.y - expected).abs() < 1e-9 * limit,
            "{} vs {expected}",
            out.torque1.y
        );
        assert!(out.torque1.x.abs() < 1e-15 && out.force.x == 0.0);
        assert_eq!(out.rolling_at_limit, k_r * angle > limit);
    }
    // Spin about the normal (twist) is not resisted by rolling resistance.
    let s = Body::mobile(
        DVec3::new(0.0, 0.0, R - overlap),
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 5.0),
        R,
        M,
    )
    .unwrap();
    let kin = Kinematics::sphere_plane(&s, &plane).unwrap().unwrap();
    let out = law.evaluate(&kin, &mut Default::default(), dt);
    assert_eq!(out.torque1, DVec3::ZERO);
}

#[test]
fn off_axes_cost_no_state() {
    use std::mem::size_of;
    type S<L> = <L as ContactLaw>::State;
    assert_eq!(size_of::<S<entrain_contact::LinearFrictionless>>(), 0);
    assert_eq!(size_of::<S<entrain_contact::HertzFrictionless>>(), 0);
    assert_eq!(size_of::<S<LinearCoulomb>>(), 24);
    assert_eq!(size_of::<S<entrain_contact::HertzMindlin>>(), 24);
    assert_eq!(size_of::<S<LinearCoulombEpsd>>(), 48);
    const { assert!(!entrain_contact::LinearFrictionless::HAS_HISTORY && LinearCoulomb::HAS_HISTORY) };
}

/// The three conventions of what the Coulomb limit caps, and the two normal forces it scales
/// with, in steady sliding where each has a closed form: a sphere held at δ on a plane dragged
/// at v_t and approaching at v_n (the normal dashpot pushes, so the whole normal force
/// k δ + c_n v_n exceeds the spring's). After the stick phase the tangential force is
/// − (N μ + c_t v_t) v̂ with the dashpot in full, − N μ v̂ with it off or inside the cap, with
/// N = k δ (`Spring`) or k δ + c_n v_n (`Total`); and the work of that force over each step is
/// what the step reports as dissipated by the slider and the dashpot.
#[test]
fn sliding_conventions_cap_what_they_say_and_account_for_the_work() {
    let (beta, overlap, dt) = (0.5, 1e-5, 1e-7);
    let (vt, vn) = (0.3, 0.02);
    let normal = LinearNormal::new(K, beta, Tension::Allowed).unwrap();
    let c = normal.damping_coefficient(M); // the same β and k: c_n = c_t
    // Held at δ while the plane moves: the overlap stays δ, its rate is the plane's v_n.
    let kin = held(overlap, DVec3::new(-vt, 0.0, vn));
    // The sphere moves at +v_t relative to the plane (the plane moves at −v_t).
    let spring_n = K * overlap;
    let total_n = spring_n + c * vn;
    for (sliding, cap_normal, n_cap, dashpot) in [
        (Sliding::FullDashpot, CapNormal::Spring, spring_n, true),
        (Sliding::FullDashpot, CapNormal::Total, total_n, true),
        (Sliding::NoDashpot, CapNormal::Spring, spring_n, false),
        (Sliding::NoDashpot, CapNormal::Total, total_n, false),
        (Sliding::CapSum, CapNormal::Spring, spring_n, false),
        (Sliding::CapSum, CapNormal::Total, total_n, false),
    ] {
        let law: LinearCoulomb = Law::new(
            normal,
            LinearTangential::new(K, MU, beta, true)
                .unwrap()
                .with_sliding(sliding)
                .with_cap_normal(cap_normal),
            NoRolling,
        );
        let mut state = <LinearCoulomb as ContactLaw>::State::default();
        // Stick for at most μ N/(k v_t) = 17 µs (170 steps), then slide: 400 steps are past it.
        let mut out = law.evaluate(&kin, &mut state, dt);
        for _ in 0..400 {
            out = law.evaluate(&kin, &mut state, dt);
        }
        assert!(out.sliding, "{sliding:?} {cap_normal:?}");
        let expected = MU * n_cap + if dashpot { c * vt } else { 0.0 };
        let t = out.tangential;
        // Rounding only: the closed form is exact in steady sliding.
        assert!(
            rel(-t.x, expected) < 1e-12 && t.y.abs() < 1e-12 * expected,
            "{sliding:?} {cap_normal:?}: {t:?} vs {expected}"
        );
        assert!((out.force - out.tangential).x.abs() < 1e-12 * expected);
        // The friction ratio against the whole normal force: above 1 only with the dashpot in
        // full here (approaching, the spring's normal force is below the whole one; separating,
        // a limit on the spring's would read above 1 as well).
        let ratio = t.length() / (MU * out.normal.magnitude);
        assert!(
            (ratio > 1.0 + 1e-9) == dashpot,
            "{sliding:?} {cap_normal:?}: ratio {ratio}"
        );
        // Work of the tangential force over the step = slider + dashpot, to rounding (steady
        // sliding: the spring's energy does not change).
        let work = t.length() * vt * dt;
        let dissipated = out.dissipation.friction + out.dissipation.tangential_damping;
        assert!(
            rel(dissipated, work) < 1e-9,
            "{sliding:?} {cap_normal:?}: {dissipated} vs {work}"
        );
        if sliding == Sliding::CapSum {
            // The spring keeps what the dashpot leaves of the capped force: −k u = F_t + c v_t.
            let spring = -K * state.1;
            assert!(
                (spring - (t + c * DVec3::new(vt, 0.0, 0.0))).length() < 1e-9 * expected,
                "{spring:?}"
            );
        }
    }
}

/// While the contact sticks, every convention is the same spring and dashpot; the cap on the
/// sum starts sliding earlier, as soon as spring and dashpot together reach the limit.
#[test]
fn conventions_agree_while_sticking_and_the_capped_sum_slides_first() {
    let (beta, overlap, dt, vt) = (0.5, 1e-5, 1e-7, 0.3);
    let normal = LinearNormal::new(K, beta, Tension::Allowed).unwrap();
    let kin = held(overlap, DVec3::new(-vt, 0.0, 0.0));
    let law = |s: Sliding| -> LinearCoulomb {
        Law::new(
            normal,
            LinearTangential::new(K, MU, beta, true)
                .unwrap()
                .with_sliding(s),
            NoRolling,
        )
    };
    let mut states = [<LinearCoulomb as ContactLaw>::State::default(); 3];
    let laws = [
        law(Sliding::FullDashpot),
        law(Sliding::NoDashpot),
        law(Sliding::CapSum),
    ];
    let mut first_slip = [None; 3];
    for step in 0..400 {
        let outs: Vec<_> = laws
            .iter()
            .zip(states.iter_mut())
            .map(|(l, s)| l.evaluate(&kin, s, dt))
            .collect();
        for (k, o) in outs.iter().enumerate() {
            if o.sliding && first_slip[k].is_none() {
                first_slip[k] = Some(step);
            }
        }
        if outs.iter().all(|o| !o.sliding) {
            assert_eq!(outs[0].force, outs[1].force);
            assert_eq!(outs[0].force, outs[2].force);
        }
    }
    let [full, off, sum] = first_slip.map(|s| s.expect("slides within 400 steps"));
    // The spring alone reaches μ k δ after μ δ/v_t = 16.7 µs (step 166 of 0.1 µs); with the
    // dashpot in the cap, c_t v_t = 0.82 μ k δ of it is there from the start (step 30).
    assert_eq!(full, off);
    assert!(sum < full, "{sum} vs {full}");
}
