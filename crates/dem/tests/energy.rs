//! Free fall, and the energy balance (work in = kinetic + potential + stored + dissipated) of a
//! grain dropped 0.1 mm into the paper's pocket: no drift and an error falling as dt² for an
//! elastic frictionless law, with a normal dashpot, and with the full Table 1 law.

use entrain_contact::{
    ContactLaw, Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension,
};
use entrain_dem::{EnergyMode, Engine, ExternalForce, FixedSpheres, TimeStep};
use glam::DVec3;

const G: DVec3 = DVec3::new(0.0, 0.0, -9.81);

/// Three touching 8 mm spheres and a grain 0.1 mm above its resting point over them.
fn pocket<L: ContactLaw>(law: L, dt: f64) -> Engine<L> {
    let d: f64 = 0.008;
    let c = d / 3f64.sqrt();
    let centres = vec![
        DVec3::new(-c, 0.0, 0.0),
        DVec3::new(0.5 * c, 0.5 * d, 0.0),
        DVec3::new(0.5 * c, -0.5 * d, 0.0),
    ];
    let bed = FixedSpheres::new(centres, vec![0.5 * d; 3]);
    let mut e = Engine::new(law, bed, G, TimeStep::Unchecked(dt));
    let rest = (d * d - c * c).sqrt();
    e.add_sphere(DVec3::new(2e-5, -1e-5, rest + 1e-4), 0.5 * d, 7850.0);
    e
}

/// The paper's Table 1 law: k_n = k_s = 10⁸ N/m, β = 0.5 on both axes, μ = 0.5.
fn table1() -> LinearCoulomb {
    Law::new(
        LinearNormal::new(1e8, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(1e8, 0.5, 0.5, true).unwrap(),
        NoRolling,
    )
}

fn slope(dts: &[f64], errs: &[f64]) -> f64 {
    let n = dts.len() as f64;
    let (xs, ys): (Vec<f64>, Vec<f64>) =
        dts.iter().zip(errs).map(|(d, e)| (d.ln(), e.ln())).unzip();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn free_fall_is_exact() {
    let law = Law::normal_only(LinearNormal::new(1e8, 0.0, Tension::Allowed).unwrap());
    let mut e = Engine::new(
        law,
        FixedSpheres::new(vec![], vec![]),
        G,
        TimeStep::Unchecked(1e-4),
    );
    let b = e.add_sphere(DVec3::new(0.0, 0.0, 1.0), 0.004, 7850.0);
    e.run_for(0.3).unwrap();
    let t = e.time();
    // Velocity Verlet integrates constant acceleration exactly: rounding only.
    assert!((e.position(b).z - (1.0 - 0.5 * 9.81 * t * t)).abs() < 1e-12);
    assert!((e.velocity(b).z + 9.81 * t).abs() < 1e-12);
}

/// Largest |energy balance residual| over a run, relative to the drop energy m g · 0.1 mm.
fn worst_residual<L: ContactLaw>(law: L, dt: f64, duration: f64) -> f64 {
    let mut e = pocket(law, dt);
    let m = e.mass(0);
    let e0 = e.mechanical_energy();
    let mut worst: f64 = 0.0;
    let steps = (duration / dt) as usize;
    for _ in 0..steps {
        e.step().unwrap();
        worst = worst.max(e.energy_balance(e0).abs());
    }
    worst / (m * 9.81 * 1e-4)
}

/// Worst residuals at each step and the slope of their log against log dt.
fn convergence<L: ContactLaw + Copy>(law: L, dts: &[f64], duration: f64) -> (f64, Vec<f64>) {
    let errs: Vec<f64> = dts
        .iter()
        .map(|&dt| worst_residual(law, dt, duration))
        .collect();
    (slope(dts, &errs), errs)
}

#[test]
fn elastic_frictionless_energy_error_has_no_drift_and_falls_as_dt_squared() {
    let law = Law::normal_only(LinearNormal::new(1e8, 0.0, Tension::Allowed).unwrap());
    // 20 ms of bouncing in the pocket (dozens of impacts), at three steps below the 9 µs limit.
    let dts = [1e-6, 5e-7, 2.5e-7];
    let (p, errs) = convergence(law, &dts, 0.02);
    // Velocity Verlet is second order; the slope of the worst residual must be close to 2.
    assert!(p > 1.8, "slope {p}: {errs:?}");
    // No drift: the worst residual over dozens of impacts stays within the shadow-energy
    // amplitude of one impact, ~(ω dt)²/8 of the impact energy (ω = √(k/m) = 2.2e5 rad/s).
    for (dt, e) in dts.iter().zip(&errs) {
        let w = (1e8f64 / 2.1e-3).sqrt() * dt;
        assert!(*e < 0.25 * w * w, "dt = {dt}: {e}");
    }
}

#[test]
fn damped_energy_balance_closes_to_second_order() {
    // Table 1's normal dashpot, no friction: the dashpot's work integrated with velocity
    // Verlet's own trapezoid rule closes the balance to second order.
    let law = Law::normal_only(LinearNormal::new(1e8, 0.5, Tension::Allowed).unwrap());
    let dts = [4e-7, 2e-7, 1e-7];
    let (p, errs) = convergence(law, &dts, 0.01);
    assert!(p > 1.6, "slope {p}: {errs:?}");
    eprintln!("damped balance (worst residual / drop energy) at dt = {dts:?}: {errs:?}");
}

#[test]
fn table1_energy_balance_closes_to_second_order() {
    // The full Table 1 law: normal and shear dashpots (trapezoid work) and Coulomb slip (exact per
    // step) — the balance closes to second order. Measured 3.3e-3, 6.9e-4, 1.6e-4 of the drop
    // energy at dt = 0.4, 0.2, 0.1 µs (slope 2.2).
    let law = table1();
    let dts = [4e-7, 2e-7, 1e-7];
    let (p, errs) = convergence(law, &dts, 0.01);
    assert!(p > 1.8, "slope {p}: {errs:?}");
    // At dt = 1e-7 s the worst residual over the run is below 5e-4 of the drop energy.
    assert!(errs[2] < 5e-4, "{errs:?}");
}

/// Worst |residual| (relative to the drop energy) in each tenth of a run of `steps` steps,
/// sampled every 10 steps.
fn residual_by_tenth<L: ContactLaw>(law: L, dt: f64, steps: usize) -> Vec<f64> {
    let mut e = pocket(law, dt);
    let scale = e.mass(0) * 9.81 * 1e-4;
    let e0 = e.mechanical_energy();
    let mut tenths = vec![0.0f64; 10];
    for k in 0..steps {
        e.step().unwrap();
        if k % 10 == 0 {
            let t = &mut tenths[k * 10 / steps];
            *t = t.max(e.energy_balance(e0).abs() / scale);
        }
    }
    tenths
}

#[test]
fn a_million_steps_of_elastic_bouncing_show_no_drift_and_a_dt_squared_amplitude() {
    // ζ = 0, μ = 0: the grain bounces in the pocket for 0.1 s (hundreds of impacts). At
    // dt = 0.1 µs that is 10⁶ steps.
    let law = Law::normal_only(LinearNormal::new(1e8, 0.0, Tension::Allowed).unwrap());
    let million = residual_by_tenth(law, 1e-7, 1_000_000);
    eprintln!("10⁶ steps, worst residual per tenth of the run: {million:?}");
    // No drift: the last tenth is no worse than the first by more than the spread between
    // impacts (a factor 2 covers the impact-to-impact variation of the shadow-energy error).
    assert!(million[9] < 2.0 * million[0], "{million:?}");
    // The amplitude (median over the tenths of the worst residual in each, so one unlucky
    // impact of the chaotic bouncing does not decide it) falls as dt²: the same 0.1 s at 0.4
    // and 0.2 µs.
    let worst = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        0.5 * (v[4] + v[5])
    };
    let dts = [4e-7, 2e-7, 1e-7];
    let amps = [
        worst(&residual_by_tenth(law, 4e-7, 250_000)),
        worst(&residual_by_tenth(law, 2e-7, 500_000)),
        worst(&million),
    ];
    let p = slope(&dts, &amps);
    eprintln!("amplitude at dt = {dts:?}: {amps:?}, slope {p:.2}");
    // Measured 1.75: the three runs follow different chaotic paths, so their impact mixes
    // differ; the band 1.6–2.4 still tells second order (1.75) from first (symplectic Euler: 1.0).
    assert!(p > 1.6 && p < 2.4, "slope {p}");
}

#[test]
fn symplectic_euler_is_first_order() {
    // The second scheme, for the work–precision comparison: its energy error falls as dt.
    use entrain_dem::Scheme;
    let law = Law::normal_only(LinearNormal::new(1e8, 0.0, Tension::Allowed).unwrap());
    let dts = [4e-7, 2e-7, 1e-7];
    let errs: Vec<f64> = dts
        .iter()
        .map(|&dt| {
            let mut e = pocket(law, dt);
            e.set_scheme(Scheme::SymplecticEuler);
            let scale = e.mass(0) * 9.81 * 1e-4;
            let e0 = e.mechanical_energy();
            let mut worst: f64 = 0.0;
            for _ in 0..(0.01 / dt) as usize {
                e.step().unwrap();
                worst = worst.max(e.energy_balance(e0).abs() / scale);
            }
            worst
        })
        .collect();
    let p = slope(&dts, &errs);
    eprintln!("symplectic Euler: worst residual {errs:?}, slope {p:.2}");
    assert!((p - 1.0).abs() < 0.25, "slope {p}: {errs:?}");
}

#[test]
fn every_energy_mode_gives_the_same_motion_and_the_guard_the_same_external_work() {
    // The grain dropped into the pocket and pushed sideways (0.3 N for 2 ms, past slip) under
    // the Table 1 law: what a threshold trial runs, in each mode. The modes differ only in the
    // bookkeeping, so the motion must agree bit for bit; the guard sums the external work with
    // the account's own arithmetic, so that must agree bit for bit too, while the dissipation
    // it does not sum stays where it was.
    let law = table1();
    let make = |mode| {
        // Landed (the drop takes 4.5 ms) and bounced to rest first.
        let mut e = pocket(law, 2e-7);
        e.run_for(20e-3).unwrap();
        e.set_energy(mode);
        assert_eq!(e.energy_mode(), mode);
        e.add_force(ExternalForce {
            body: 0,
            direction: DVec3::X,
            history: entrain_pivot::Forcing::rectangular(0.3, 2e-3).unwrap(),
            start: e.time(),
        });
        e
    };
    let mut engines = [
        make(EnergyMode::Account),
        make(EnergyMode::Guard),
        make(EnergyMode::Off),
    ];
    let before = engines[1].energy();
    for _ in 0..10 {
        for e in &mut engines {
            e.run_for(4e-4).unwrap();
        }
        let [account, guard, off] = &engines;
        for other in [guard, off] {
            assert_eq!(account.position(0), other.position(0));
            assert_eq!(account.velocity(0), other.velocity(0));
            assert_eq!(account.angular_velocity(0), other.angular_velocity(0));
        }
        let (a, g) = (account.energy(), guard.energy());
        assert_eq!(a.external_work.to_bits(), g.external_work.to_bits());
        assert!(a.viscous > before.viscous, "{a:?} against {before:?}");
        assert_eq!((g.viscous, g.slip), (before.viscous, before.slip));
    }
    let a = engines[0].energy();
    assert!(a.external_work > 1e-5 && a.slip > before.slip, "{a:?}");
}
