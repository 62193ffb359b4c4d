//! The one rule for running a per-body (or per-pair) loop on rayon or on the calling thread.
//!
//! Every item is worked on by the same arithmetic either way, and anything summed over items is
//! summed afterwards in item order, so results do not depend on the thread count.
//!
//! The work goes to rayon in contiguous pieces, each run by the same plain loop that runs on
//! the calling thread. Items handed to rayon one by one (a zip of parallel iterators, one closure
//! call per item) cost 1.7× the instructions of the plain loop on the settling scene, so that
//! two threads were slower than one (`benches/peers/peer.rs` on `settle10k` under callgrind, the
//! parallel path forced onto one thread by a temporary change: 869 against 506 instructions a
//! particle-step; in pieces, 485 against 480).

/// Below this many items a loop runs on the calling thread: a few bodies cost less than a fork.
pub(crate) const PARALLEL_MIN: usize = 512;

/// Whether a loop over `n` items goes to rayon.
#[inline]
pub(crate) fn parallel(n: usize) -> bool {
    n >= PARALLEL_MIN && rayon::current_num_threads() > 1
}

/// Whether a loop over `n` items would go to rayon from a thread outside its pool (a program's
/// main thread, Python's). From there every `rayon::join` hands its work to the pool and sleeps
/// until it is done, and is woken: ~12 µs each on this project's 2-core virtual machine,
/// against ~2 µs for a join made on a worker (`docs/performance.md`, "Forks and joins"). A
/// step or a run of many grains called from outside is therefore handed to the pool whole,
/// once (`rayon::scope`), so that its loops fork from a worker.
#[inline]
pub(crate) fn from_outside(n: usize) -> bool {
    parallel(n) && rayon::current_thread_index().is_none()
}

/// Slices walked in step, one item of each per index, that split at an index into the items
/// before it and those from it: a slice, or a tuple of such.
pub(crate) trait Split: Sized + Send {
    /// The lanes of the items before `at`, and of those from it.
    fn split(self, at: usize) -> (Self, Self);
}

impl<T: Send> Split for &mut [T] {
    #[inline]
    fn split(self, at: usize) -> (Self, Self) {
        self.split_at_mut(at)
    }
}

impl<T: Sync> Split for &[T] {
    #[inline]
    fn split(self, at: usize) -> (Self, Self) {
        self.split_at(at)
    }
}

/// Tuples of lanes split member by member.
macro_rules! tuple_split {
    ($($t:ident $x:ident $y:ident),+) => {
        impl<$($t: Split),+> Split for ($($t,)+) {
            #[inline]
            fn split(self, at: usize) -> (Self, Self) {
                let ($($x,)+) = self;
                $(let $x = $x.split(at);)+
                (($($x.0,)+), ($($x.1,)+))
            }
        }
    };
}

tuple_split!(A a a2, B b b2);
tuple_split!(A a a2, B b b2, C c c2);
tuple_split!(A a a2, B b b2, C c c2, D d d2);
tuple_split!(A a a2, B b b2, C c c2, D d d2, E e e2);

/// Items per piece on rayon: 16 pieces per thread, so that a thread that is done early takes
/// over pieces of the other (the bodies differ in cost: those near the bed have more contacts),
/// and at least `min_len`, so that a piece pays for its task. 16 against 4: the dense pile's
/// two-thread step 78.5 against 82.0 ns a particle-step at best over four rounds, interleaved.
fn piece_len(n: usize, min_len: usize) -> usize {
    n.div_ceil(16 * rayon::current_num_threads()).max(min_len)
}

/// Calls `f(start, piece)` on contiguous pieces of `lanes` (`n` items; `start` is the index of
/// a piece's first item): on rayon when [`parallel`] says so, else once with every item.
#[inline(always)]
pub(crate) fn for_pieces<Z: Split>(
    n: usize,
    min_len: usize,
    lanes: Z,
    f: impl Fn(usize, Z) + Sync,
) {
    if !parallel(n) {
        return f(0, lanes);
    }
    halves(0, n, piece_len(n, min_len), lanes, &f);
}

fn halves<Z: Split>(start: usize, n: usize, len: usize, lanes: Z, f: &(impl Fn(usize, Z) + Sync)) {
    if n <= len {
        return f(start, lanes);
    }
    let mid = n / 2;
    let (a, b) = lanes.split(mid);
    rayon::join(
        || halves(start, mid, len, a, f),
        || halves(start + mid, n - mid, len, b, f),
    );
}

/// [`for_pieces`] for a fallible `f` that stops a piece at its first failure: the error of the
/// lowest piece that failed, which is that of the lowest item (the pieces are contiguous and in
/// order), as the loop on the calling thread reports it.
#[inline(always)]
pub(crate) fn try_for_pieces<Z: Split, E: Send>(
    n: usize,
    min_len: usize,
    lanes: Z,
    f: impl Fn(usize, Z) -> Result<(), E> + Sync,
) -> Result<(), E> {
    if !parallel(n) {
        return f(0, lanes);
    }
    try_halves(0, n, piece_len(n, min_len), lanes, &f)
}

fn try_halves<Z: Split, E: Send>(
    start: usize,
    n: usize,
    len: usize,
    lanes: Z,
    f: &(impl Fn(usize, Z) -> Result<(), E> + Sync),
) -> Result<(), E> {
    if n <= len {
        return f(start, lanes);
    }
    let mid = n / 2;
    let (a, b) = lanes.split(mid);
    let (low, high) = rayon::join(
        || try_halves(start, mid, len, a, f),
        || try_halves(start + mid, n - mid, len, b, f),
    );
    low.and(high)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pieces cover every item once, in order, with the right starts, on any pool; the
    /// error reported is the lowest failing item's.
    #[test]
    fn pieces_cover_every_item_and_report_the_lowest_failure() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            pool.install(|| {
                for n in [0, 1, 511, 512, 513, 5_000] {
                    let mut a: Vec<usize> = vec![usize::MAX; n];
                    let b: Vec<usize> = (0..n).map(|i| 3 * i).collect();
                    for_pieces(n, 7, (&mut a[..], &b[..]), |start, (a, b)| {
                        for (k, (x, y)) in a.iter_mut().zip(b).enumerate() {
                            assert_eq!(*y, 3 * (start + k));
                            *x = start + k;
                        }
                    });
                    assert!(a.iter().enumerate().all(|(i, &x)| x == i));
                    let failed = try_for_pieces(n, 7, &mut a[..], |start, a| {
                        for (k, _) in a.iter_mut().enumerate() {
                            let i = start + k;
                            if i % 1_000 == 999 || i == n - 1 {
                                return Err(i);
                            }
                        }
                        Ok(())
                    });
                    let lowest = (0..n).find(|i| i % 1_000 == 999 || *i == n - 1);
                    assert_eq!(failed.err(), lowest, "n = {n}, {threads} threads");
                }
            });
        }
    }
}
