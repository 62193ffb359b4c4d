//! Many mobile spheres settling on a bed inside walls: bit-identical results run twice and on
//! one thread against two (the parallel path splits bodies and pairs across threads, then sums
//! in a fixed order).

use entrain_dem::EnergyMode;
use entrain_dem::scenes::settling_box;

/// Positions and velocities as bits, the slip energy, and the candidate pairs and list builds
/// after `steps`. The builds must agree too: on rayon the drift makes the list's staleness test
/// (`Integrator::kick_drift`), on one thread the list does, and a list built late would miss
/// pairs (built early it would only cost time).
type Outcome = (Vec<[u64; 6]>, f64, (usize, u64));

fn run(threads: usize, n: usize, steps: usize) -> Outcome {
    run_with(threads, n, steps, EnergyMode::Account, false)
}

fn run_with(threads: usize, n: usize, steps: usize, mode: EnergyMode, friction: bool) -> Outcome {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut e = settling_box(n);
        e.set_energy(mode);
        e.track_friction(friction);
        for _ in 0..steps {
            e.step().unwrap();
        }
        let bits = (0..e.len())
            .map(|i| {
                let (p, v) = (e.position(i).to_array(), e.velocity(i).to_array());
                [p[0], p[1], p[2], v[0], v[1], v[2]].map(f64::to_bits)
            })
            .collect();
        (bits, e.energy().slip, e.pair_stats())
    })
}

#[test]
fn one_and_two_threads_give_bit_identical_results() {
    // 1,000 bodies: above the 512 at which a step goes parallel.
    let (n, steps) = (1000, 1500);
    let (a, slip_a, list) = run(1, n, steps);
    let (b, slip_b, list_b) = run(2, n, steps);
    let (c, slip_c, _) = run(2, n, steps);
    // Three threads split the pairs' additions into three shares (`AddPlan`).
    let (d, slip_d, list_d) = run(3, n, steps);
    let (pairs, builds) = list;
    eprintln!(
        "{n} bodies, {pairs} candidate pairs after {steps} steps and {builds} list builds; \
         slip energy {slip_a:e} J"
    );
    assert!(pairs > n / 2, "the spheres should be crowding by now");
    assert!(
        builds > 2,
        "the list should have been rebuilt as the spheres fell"
    );
    assert_eq!(list, list_b, "pairs and list builds, 1 vs 2 threads");
    assert_eq!(list, list_d, "pairs and list builds, 1 vs 3 threads");
    assert!(slip_a > 0.0, "friction should have acted");
    assert_eq!(a, b, "1 vs 2 threads");
    assert_eq!(b, c, "two runs on 2 threads");
    assert_eq!(slip_a.to_bits(), slip_b.to_bits());
    assert_eq!(slip_b.to_bits(), slip_c.to_bits());
    assert_eq!(a, d, "1 vs 3 threads");
    assert_eq!(slip_a.to_bits(), slip_d.to_bits());
}

/// The same without the energy account and with the friction ratio watched: the other copies
/// of the contact loops (each pair of switches compiles its own), on both paths.
#[test]
fn one_and_two_threads_agree_without_the_account_and_with_the_friction_watched() {
    let (n, steps) = (1000, 1500);
    for (mode, friction) in [(EnergyMode::Off, true), (EnergyMode::Guard, false)] {
        let (a, _, list_a) = run_with(1, n, steps, mode, friction);
        let (b, _, list_b) = run_with(2, n, steps, mode, friction);
        assert_eq!(
            a, b,
            "1 vs 2 threads, {mode:?}, friction watched: {friction}"
        );
        assert_eq!(list_a, list_b, "pairs and list builds, {mode:?}");
        // The account changes no motion (its sums are read, never fed back).
        let (c, _, _) = run(1, n, steps);
        assert_eq!(a, c, "{mode:?} against the whole account");
    }
}

/// Stepped and run from a thread outside any pool (as a program's main thread or Python's is),
/// where a step and a run are handed to rayon's global pool whole: the same bits as on one
/// thread. The global pool is given two threads here (unless another test of this binary made
/// it first, with the machine's cores), so the hand-over is what runs.
#[test]
fn a_scene_stepped_from_outside_the_pool_gives_the_same_bits() {
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build_global();
    let (n, steps) = (1000, 600);
    let (a, slip_a, list_a) = run(1, n, steps);
    let outside = std::thread::spawn(move || {
        assert!(rayon::current_thread_index().is_none());
        let mut e = settling_box(n);
        for _ in 0..steps / 2 {
            e.step().unwrap();
        }
        // The second half as a run of the same number of steps.
        let dt = e.dt();
        let control = entrain_dem::RunControl {
            duration: (steps / 2) as f64 * dt * (1.0 - 1e-9),
            stops: vec![],
            watch: None,
            record: Default::default(),
        };
        e.run(&control).unwrap();
        let bits: Vec<[u64; 6]> = (0..e.len())
            .map(|i| {
                let (p, v) = (e.position(i).to_array(), e.velocity(i).to_array());
                [p[0], p[1], p[2], v[0], v[1], v[2]].map(f64::to_bits)
            })
            .collect();
        (bits, e.energy().slip, e.pair_stats(), e.steps())
    });
    let (b, slip_b, list_b, taken) = outside.join().unwrap();
    assert_eq!(
        taken, steps as u64,
        "the run should take the second half's steps"
    );
    assert_eq!(list_a, list_b, "pairs and list builds");
    assert_eq!(
        a, b,
        "one thread against the hand-over from outside the pool"
    );
    assert_eq!(slip_a.to_bits(), slip_b.to_bits());
}
