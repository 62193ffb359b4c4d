//! The closed form and the exact rolling model against solutions that cannot agree by accident:
//! Eq. 5 by hand, the quadrature of the energy integral, energy conservation, the linearised
//! solution, the short-pulse limit and the normalisation.

use entrain_pivot::exact::{critical_duration, critical_force, simulate};
use entrain_pivot::{
    ClimbFactor, ClosedForm, Conventions, End, Forcing, Integrator, LeverArm, Options, Pivot,
    PivotError, Pocket, Series, Setting, Shape, reference,
};

fn paper() -> Pivot {
    Pivot::from_pocket(
        &Pocket::tetrahedral(0.008, 0.008).unwrap(),
        &Setting::horizontal(0.0, 7850.0).unwrap(),
    )
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn eq5_by_hand() {
    let p = paper();
    let (w, f, lambda) = (p.weight, 2.0 * p.weight, 1.0);
    let (s, c) = p.theta0.sin_cos();
    let sum_theta = f * s - w * c; // Eq. 2a
    let minus_sum_xi = f * c + w * s; // −Eq. 2b
    let rho = 1.0 - s;
    let t = (p.path_radius * p.modified_mass / minus_sum_xi).sqrt()
        * ((2.0 * w * rho * lambda).sqrt() * minus_sum_xi.sqrt() / sum_theta).asinh();
    let cf = ClosedForm::new(p);
    assert!(rel(cf.duration(f, lambda).unwrap(), t) < 1e-14);
    // The conventions: L instead of R scales the time by √(L/R) = 1/√2; Eq. 4 as printed uses cos θ0.
    let hinge = ClosedForm::with_conventions(
        p,
        Conventions {
            lever_arm: LeverArm::ContactAxis,
            ..Default::default()
        },
    );
    assert!(rel(hinge.duration(f, lambda).unwrap(), t / 2f64.sqrt()) < 1e-13);
    let printed = ClosedForm::with_conventions(
        p,
        Conventions {
            climb: ClimbFactor::PrintedEq4,
            ..Default::default()
        },
    );
    assert!(rel(printed.rho_theta(), c) < 1e-15);
    // Inverse: F(T) to 1e-12 (bisection to 1e-13 in F).
    assert!(rel(cf.force(t, lambda).unwrap(), f) < 1e-12);
    // At or below the static threshold there is no duration: a typed answer, not NaN.
    let below = cf.duration(0.35 * w, 1.0);
    assert!(
        matches!(below, Err(PivotError::BelowStaticThreshold { .. })),
        "{below:?}"
    );
}

#[test]
fn integrators_agree_with_the_quadrature_to_1e9() {
    let p = paper();
    for integrator in [
        Integrator::default(),
        Integrator::Rk4 {
            steps_per_scale: 100.0,
        },
    ] {
        let opts = Options {
            integrator,
            ..Options::default()
        };
        for fw in [0.36, 0.6, 2.0, 10.0, 100.0] {
            for lambda in [0.27, 1.0, 3.7] {
                let f = fw * p.weight;
                let q = reference::rectangular_duration(&p, f, lambda).unwrap();
                let t = critical_duration(&p, Shape::Rectangular, f, lambda, &opts, 1e-11).unwrap();
                // The project's standard for thresholds: 1e-9 relative.
                assert!(
                    rel(t, q) < 1e-9,
                    "{integrator:?} F/W={fw} λ={lambda}: {t} vs {q}"
                );
                if fw == 2.0 {
                    let fc =
                        critical_force(&p, Shape::Rectangular, q, lambda, &opts, 1e-11).unwrap();
                    assert!(rel(fc, f) < 1e-9, "force threshold {fc} vs {f}");
                }
            }
        }
    }
}

#[test]
fn energy_is_conserved_after_the_pulse() {
    let p = paper();
    for (fw, t) in [(1.0, 0.01), (3.0, 0.004), (0.8, 0.03)] {
        let forcing = Forcing::rectangular(fw * p.weight, t).unwrap();
        let out = simulate(
            &p,
            &forcing,
            &Options {
                record: true,
                ..Options::default()
            },
        )
        .unwrap();
        let after: Vec<f64> = out
            .trajectory
            .iter()
            // In flight after the pulse: the seating in the pocket at the end takes the energy.
            .filter(|s| s.t > t && s.theta > p.theta0)
            .map(|s| s.kinetic + s.potential)
            .collect();
        assert!(after.len() > 10);
        let e0 = out.energy_after_forcing;
        let drift = after.iter().map(|e| (e - e0).abs()).fold(0.0, f64::max) / e0;
        // DOPRI5 keeps each step's error below rtol = 1e-10; a few hundred steps of free flight
        // accumulate at most ~1e-8 of the energy, so 1e-7 is a bound a real leak would break.
        assert!(drift < 1e-7, "F/W={fw}: energy drift {drift}");
        // And the energy after the pulse is the work of the force: λ as the quadrature gives it.
        let exact_lambda = reference::rectangular_mobility(&p, fw * p.weight, t).unwrap();
        assert!(
            rel(out.lambda, exact_lambda) < 1e-8,
            "λ {} vs {exact_lambda}",
            out.lambda
        );
    }
}

#[test]
fn small_displacements_follow_the_linearised_solution() {
    let p = paper();
    let cf = ClosedForm::new(p);
    let f = 1.0 * p.weight;
    let forcing = Forcing::rectangular(f, 1.0).unwrap();
    // Small fixed steps, so that many samples fall in the small-displacement range.
    let opts = Options {
        record: true,
        integrator: Integrator::Rk4 {
            steps_per_scale: 2000.0,
        },
        ..Options::default()
    };
    let out = simulate(&p, &forcing, &opts).unwrap();
    let (a, b) = (cf.sum_f_theta(f), cf.minus_sum_f_xi(f));
    let k = (b / (p.modified_mass * p.path_radius)).sqrt();
    let mut checked = 0;
    for s in out.trajectory.iter().filter(|s| s.t > 0.0) {
        let phi = s.theta - p.theta0;
        if phi > 1e-3 {
            break;
        }
        let linear = a / b * ((k * s.t).cosh() - 1.0);
        // The first neglected term is O(φ²): relative error below 2φ.
        assert!(
            rel(phi, linear) < 2.0 * phi.max(1e-6),
            "t={} φ={phi} linear={linear}",
            s.t
        );
        checked += 1;
    }
    assert!(checked > 5, "{checked}");
}

#[test]
fn short_pulses_approach_the_constant_impulse() {
    let p = paper();
    let cf = ClosedForm::new(p);
    for lambda in [0.27, 1.0, 3.7] {
        let limit = cf.short_pulse_impulse(lambda).unwrap();
        let mut last = f64::INFINITY;
        for fw in [1e2, 1e3, 1e4] {
            let f = fw * p.weight;
            let exact = f * reference::rectangular_duration(&p, f, lambda).unwrap();
            let closed = cf.impulse(f, lambda).unwrap();
            let gap = rel(exact, limit).max(rel(closed, limit));
            // The gap shrinks like W/F: below 0.05/(F/W) … it must at least fall with F.
            assert!(gap < last, "λ={lambda} F/W={fw}: {gap}");
            last = gap;
        }
        assert!(
            last < 1e-4,
            "λ={lambda}: at F/W = 1e4 the impulse is within {last} of I∞"
        );
    }
}

#[test]
fn normalised_thresholds_do_not_depend_on_size_density_or_gravity() {
    let base = paper();
    let big = Pivot::from_pocket(
        &Pocket::tetrahedral(0.8, 0.8).unwrap(),
        &Setting {
            gravity: entrain_pivot::glam::DVec3::new(0.0, 0.0, -3.71),
            ..Setting::horizontal(0.0, 2650.0).unwrap()
        },
    )
    .unwrap();
    for fw in [0.4, 2.0, 20.0] {
        for lambda in [0.27, 1.0, 3.7] {
            let t1 = critical_duration(
                &base,
                Shape::Rectangular,
                fw * base.weight,
                lambda,
                &Options::default(),
                1e-11,
            )
            .unwrap();
            let t2 = critical_duration(
                &big,
                Shape::Rectangular,
                fw * big.weight,
                lambda,
                &Options::default(),
                1e-11,
            )
            .unwrap();
            let (n1, n2) = (
                base.normalize(fw * base.weight, t1),
                big.normalize(fw * big.weight, t2),
            );
            // Both solved to 1e-11; the normalisation makes the problem identical.
            assert!(
                rel(n1.duration, n2.duration) < 1e-9,
                "F/W={fw} λ={lambda}: {} vs {}",
                n1.duration,
                n2.duration
            );
        }
    }
}

#[test]
fn other_pulse_shapes_and_tabulated_records() {
    let p = paper();
    let f = 2.0 * p.weight;
    let t = reference::rectangular_duration(&p, f, 1.0).unwrap();
    // A tabulated constant record is the rectangular pulse.
    let table = Forcing::Tabulated(Series::new(vec![0.0, 0.5 * t, t], vec![f, f, f]).unwrap());
    let lam = simulate(&p, &table, &Options::decide_only())
        .unwrap()
        .lambda;
    assert!(rel(lam, 1.0) < 1e-8, "{lam}");
    // A half-sine of the same peak needs longer; at high force its impulse 2FT/π tends to the
    // same constant as the rectangle's.
    let hs = critical_duration(&p, Shape::HalfSine, f, 1.0, &Options::default(), 1e-10).unwrap();
    assert!(hs > t);
    let strong = 200.0 * p.weight;
    let i_rect = strong * reference::rectangular_duration(&p, strong, 1.0).unwrap();
    let i_sine = 2.0 / std::f64::consts::PI
        * strong
        * critical_duration(&p, Shape::HalfSine, strong, 1.0, &Options::default(), 1e-10).unwrap();
    let i_tri = 0.5
        * strong
        * critical_duration(
            &p,
            Shape::Triangular { peak_at: 0.3 },
            strong,
            1.0,
            &Options::default(),
            1e-10,
        )
        .unwrap();
    // Short pulses: only the impulse matters, to O(T/t_motion) ≈ 1 %.
    assert!(
        rel(i_sine, i_rect) < 0.01 && rel(i_tri, i_rect) < 0.01,
        "{i_rect} {i_sine} {i_tri}"
    );
    let bad = Series::new(vec![0.0, 0.2, 0.1], vec![1.0, 1.0, 1.0]);
    assert!(matches!(bad, Err(PivotError::BadSeries { index: 2, .. })));
}

#[test]
fn outcomes_say_what_happened() {
    let p = paper();
    let f = 1.5 * p.weight;
    let t1 = reference::rectangular_duration(&p, f, 1.0).unwrap();
    let opts = Options {
        friction: Some(0.5),
        ..Options::default()
    };
    let sub = simulate(&p, &Forcing::rectangular(f, 0.5 * t1).unwrap(), &opts).unwrap();
    assert_eq!(sub.end, End::Returned);
    assert!(sub.crest_time.is_none() && sub.lambda < 1.0 && sub.lambda > 0.0);
    // λ from the highest point agrees with the energy at the end of the pulse.
    assert!(rel(p.mobility_at(sub.theta_max), sub.lambda) < 1e-12);
    let sup = simulate(&p, &Forcing::rectangular(f, 1.5 * t1).unwrap(), &opts).unwrap();
    assert_eq!(sup.end, End::Landed);
    assert!(sup.crest_time.unwrap() < sup.landing_time.unwrap());
    assert!(sup.lambda > 1.0);
    assert!(
        rel(
            sup.lambda,
            reference::rectangular_mobility(&p, f, 1.5 * t1).unwrap()
        ) < 1e-8
    );
    assert!(
        sup.slip_at.is_none(),
        "F/W = 1.5 rolls without slip at μ = 0.5"
    );
    // A hard push needs more friction than μ = 0.5 at once (above F/W ≈ 4.9, docs/theory.md).
    let hard = simulate(
        &p,
        &Forcing::rectangular(8.0 * p.weight, 1e-3).unwrap(),
        &opts,
    )
    .unwrap();
    assert_eq!(hard.slip_at, Some(0.0), "slips from the first instant");
    // A very hard long push throws the grain off its supports.
    let throw = simulate(
        &p,
        &Forcing::rectangular(50.0 * p.weight, 0.01).unwrap(),
        &opts,
    )
    .unwrap();
    assert!(throw.contact_lost_at.is_some());
}

#[test]
fn friction_demand_at_rest_matches_the_hand_formula() {
    let p = paper();
    let (s, c) = p.theta0.sin_cos();
    for fw in [0.5, 2.0, 4.88, 8.0] {
        let f = fw * p.weight;
        let needed = (p.modified_mass - p.mass) / p.modified_mass * (f * s - p.weight * c);
        let normal = (f * c + p.weight * s) / (3f64.sqrt() / 2.0);
        assert!(rel(p.friction_demand(f, p.theta0, 0.0), needed / normal) < 1e-12);
    }
    // Slip onset for μ = 0.5 in the paper's pocket (docs/theory.md): F/W = 4.88.
    let demand = |fw: f64| p.friction_demand(fw * p.weight, p.theta0, 0.0) - 0.5;
    let (mut lo, mut hi) = (1.0, 20.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if demand(mid) < 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    assert!((lo - 4.88).abs() < 0.01, "onset F/W = {lo}");
}

/// Eq. 5 solved for λ inverts Eq. 5: the mobility of the critical pulse (F, T(F, λ)) is λ, to
/// 1e-12 (a few roundings of asinh/sinh), for λ below, at and above 1; below the static
/// threshold the grain does not move.
#[test]
fn the_closed_form_mobility_inverts_eq5() {
    let p = paper();
    let closed = ClosedForm::new(p);
    for fw in [0.5, 1.0, 3.0, 20.0] {
        for lambda in [0.27, 1.0, 3.7] {
            let f = fw * p.weight;
            let t = closed.duration(f, lambda).unwrap();
            let back = closed.mobility(f, t).unwrap();
            assert!(rel(back, lambda) < 1e-12, "F/W {fw} λ {lambda}: {back}");
        }
    }
    assert_eq!(closed.mobility(0.2 * p.weight, 1.0).unwrap(), 0.0);
    assert!(closed.mobility(-1.0, 1.0).is_err());
}
