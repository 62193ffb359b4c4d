//! `Engine::pair_force`: the force one mobile body gives another at the last evaluation. Two
//! free spheres in empty space (no bed, no gravity), one hitting the other head-on with the
//! Table 1 law: the pair force is the whole load of each body, opposite on the two, zero before
//! and after the contact, and its integral is the impulse of a binary linear spring–dashpot
//! impact, μ (1 + e) v with e in closed form.

use entrain_contact::{Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension};
use entrain_dem::{Engine, FixedSpheres, TimeStep};
use glam::DVec3;

const K: f64 = 1e8;
const BETA: f64 = 0.5;

fn table1() -> LinearCoulomb {
    Law::new(
        LinearNormal::new(K, BETA, Tension::Allowed).unwrap(),
        LinearTangential::new(K, 0.5, 0.5, true).unwrap(),
        NoRolling,
    )
}

#[test]
fn pair_force_is_the_binary_impact_force() {
    let (r0, r1, rho, v) = (0.004, 0.002, 7850.0, 0.5);
    let mut e = Engine::new(
        table1(),
        FixedSpheres::new(vec![], vec![]),
        DVec3::ZERO,
        TimeStep::Auto { safety: 0.2 },
    );
    let a = e.add_sphere(DVec3::ZERO, r0, rho);
    let b = e.add_sphere(DVec3::new(-(r0 + r1) - 1e-5, 0.0, 0.0), r1, rho);
    e.set_velocity(b, DVec3::new(v, 0.0, 0.0));
    let dt = e.resolve().unwrap();
    let (m0, m1) = (e.mass(a), e.mass(b));
    let mu = m0 * m1 / (m0 + m1);
    // The trapezoid of the pair force over the steps is exactly velocity Verlet's kick.
    let mut impulse = DVec3::ZERO;
    let mut before = e.pair_force(a, b);
    let (mut touched, mut steps) = (false, 0);
    while steps < 100_000 {
        e.step().unwrap();
        steps += 1;
        let f = e.pair_force(a, b);
        assert_eq!(f, -e.pair_force(b, a), "opposite on the two bodies");
        assert_eq!(f, e.force(a), "the only load on body a");
        assert_eq!(e.pair_force(a, a), DVec3::ZERO);
        impulse += 0.5 * dt * (before + f);
        before = f;
        touched |= f != DVec3::ZERO;
        if touched && f == DVec3::ZERO {
            break;
        }
    }
    assert!(touched && steps < 100_000);
    // Rounding only: the same sums as the kicks, in another order.
    let dp = m0 * e.velocity(a);
    assert!(
        (impulse - dp).length() < 1e-12 * dp.length(),
        "{impulse} vs {dp}"
    );
    // e = exp(−π β/√(1 − β²)) for a dashpot that may pull. The discrete impact differs from it
    // at first order in the step: the dashpot's force c v_n switches on and off with the
    // contact, and each switch is placed to within a step, so the impulse may be off by up to
    // c v dt at each end: relative to μ (1 + e) v, at most 2 β ω dt/(1 + e) per end, with
    // ω = √(k/μ) and c = 2 β √(μ k). The bound is 2 β ω dt (9.8e-2 here: the step is 0.2 of the
    // stability limit); a wrong pair force (a missing dashpot, the wrong body's mass) is off by
    // tens of percent. Measured: −1.9e-2.
    let e_closed = (-std::f64::consts::PI * BETA / (1.0 - BETA * BETA).sqrt()).exp();
    let expected = mu * (1.0 + e_closed) * v;
    let gap = impulse.x / expected - 1.0;
    let bound = 2.0 * BETA * (K / mu).sqrt() * dt;
    assert!(
        gap.abs() < bound,
        "impulse {:e} vs μ(1+e)v {expected:e}: {gap:e} (bound {bound:e})",
        impulse.x
    );
    assert!(impulse.y.abs() + impulse.z.abs() < 1e-12 * impulse.x);
}
