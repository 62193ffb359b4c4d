//! What a fork and join costs on this machine, the measure behind the DEM's choice of where its
//! parallel loops fork from (`parallel::from_outside`): `rayon::join` of two equal halves of
//! work, made from a worker of a two-thread pool and from a thread outside any pool, against
//! the halves one after the other.
//!
//! `cargo run --release -p entrain-dem --example fork_cost -- 20000` (joins per case; the
//! halves are 0, ~6 µs and ~60 µs of square roots). Last, how long a parked thread takes to run
//! again once unparked, and the time one core takes to see a cache line the other has just
//! written (half a round trip of a counter passed back and forth between two spinning threads):
//! what any data shared by the two threads of one scene pays.

use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// µs for a parked thread to run again once another unparks it, after it has slept `gap`:
/// long enough that its vCPU may have gone idle. The median of `rounds`.
fn wake_up(rounds: usize, gap: std::time::Duration) -> f64 {
    let (go, ran) = (AtomicU64::new(0), AtomicU64::new(0));
    let mut times = Vec::with_capacity(rounds);
    std::thread::scope(|s| {
        let sleeper = s.spawn(|| {
            for k in 1..=rounds as u64 {
                while go.load(Ordering::Acquire) < k {
                    std::thread::park();
                }
                ran.store(k, Ordering::Release);
            }
        });
        for k in 1..=rounds as u64 {
            std::thread::sleep(gap);
            let t = Instant::now();
            go.store(k, Ordering::Release);
            sleeper.thread().unpark();
            while ran.load(Ordering::Acquire) < k {
                std::hint::spin_loop();
            }
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
    });
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// ns for a write by one thread to be seen by another: a counter passed `rounds` times back and
/// forth between two threads that spin on it, per hand-over.
fn handover(rounds: u64) -> f64 {
    let counter = AtomicU64::new(0);
    let pass = |parity: u64| {
        for k in 0..rounds {
            let mine = 2 * k + parity;
            while counter.load(Ordering::Acquire) != mine {
                std::hint::spin_loop();
            }
            counter.store(mine + 1, Ordering::Release);
        }
    };
    let t = Instant::now();
    std::thread::scope(|s| {
        s.spawn(|| pass(1));
        pass(0);
    });
    t.elapsed().as_secs_f64() * 1e9 / (2 * rounds) as f64
}

/// `n` square roots: work no core can skip.
fn work(n: usize) -> f64 {
    (0..n).map(|i| black_box(i as f64).sqrt()).sum()
}

/// ns per call of `f`, over `calls` calls.
fn per_call(calls: usize, mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..calls {
        f();
    }
    t.elapsed().as_secs_f64() * 1e9 / calls as f64
}

fn main() {
    let calls: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool of two threads");
    // The global pool (used from outside) with two threads as well.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build_global();
    println!("halves (sqrt calls) | in sequence | join on a worker | join from outside (ns)");
    for half in [0, 2_000, 20_000] {
        let calls = if half > 2_000 { calls / 10 } else { calls };
        let serial = per_call(calls, || {
            black_box(work(half) + work(half));
        });
        let inside = pool.install(|| {
            per_call(calls, || {
                let (a, b) = rayon::join(|| work(half), || work(half));
                black_box(a + b);
            })
        });
        let outside = per_call(calls, || {
            let (a, b) = rayon::join(|| work(half), || work(half));
            black_box(a + b);
        });
        println!("{half:>6} | {serial:>10.0} | {inside:>10.0} | {outside:>10.0}");
    }
    println!(
        "a parked thread woken after 1 ms asleep: {:.1} µs (median of 200)",
        wake_up(200, std::time::Duration::from_millis(1))
    );
    println!(
        "a cache line handed from one core to the other: {:.0} ns",
        handover(calls as u64 * 10)
    );
}
