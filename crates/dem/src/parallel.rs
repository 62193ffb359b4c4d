//! The one rule for running a per-body (or per-pair) loop on rayon or on the calling thread.
//!
//! Every item is worked on by the same arithmetic either way, and anything summed over items is
//! summed afterwards in item order, so results do not depend on the thread count.

use rayon::prelude::*;

/// Below this many items a loop runs on the calling thread: a few bodies cost less than a fork.
pub(crate) const PARALLEL_MIN: usize = 512;

/// Whether a loop over `n` items goes to rayon.
#[inline]
pub(crate) fn parallel(n: usize) -> bool {
    n >= PARALLEL_MIN && rayon::current_num_threads() > 1
}

/// Slices walked in step, one item of each per index: a slice, or a tuple of them whose item is
/// the tuple of their items.
pub(crate) trait Lanes {
    /// One index's items.
    type Item: Send;
    /// The items on rayon.
    fn par(self) -> impl IndexedParallelIterator<Item = Self::Item>;
    /// The items on the calling thread: the plain zip, so a one-body step pays nothing for the
    /// parallel path.
    fn seq(self) -> impl Iterator<Item = Self::Item>;
}

/// A slice, or a vector, as a lane: `$iter` on rayon and `$seq` on the calling thread.
macro_rules! slice_lanes {
    ($($ty:ty, $bound:ident, $item:ty, $iter:ident, $seq:ident);+ $(;)?) => {$(
        impl<'a, T: $bound> Lanes for $ty {
            type Item = $item;
            fn par(self) -> impl IndexedParallelIterator<Item = Self::Item> {
                self.$iter()
            }
            fn seq(self) -> impl Iterator<Item = Self::Item> {
                self.$seq()
            }
        }
    )+};
}

slice_lanes!(
    &'a mut [T], Send, &'a mut T, par_iter_mut, iter_mut;
    &'a mut Vec<T>, Send, &'a mut T, par_iter_mut, iter_mut;
    &'a [T], Sync, &'a T, par_iter, iter;
    &'a Vec<T>, Sync, &'a T, par_iter, iter;
);

/// Tuples of lanes, zipped left to right and flattened by `$nested`, the zip's item pattern.
macro_rules! tuple_lanes {
    ($($t:ident $x:ident),+ ; $nested:pat) => {
        impl<$($t: Lanes),+> Lanes for ($($t,)+) {
            type Item = ($($t::Item,)+);
            fn par(self) -> impl IndexedParallelIterator<Item = Self::Item> {
                let ($($x,)+) = self;
                tuple_lanes!(@zip par $($x),+).map(|$nested| ($($x,)+))
            }
            fn seq(self) -> impl Iterator<Item = Self::Item> {
                let ($($x,)+) = self;
                tuple_lanes!(@zip seq $($x),+).map(|$nested| ($($x,)+))
            }
        }
    };
    (@zip $how:ident $first:ident $(, $rest:ident)*) => {
        $first.$how()$(.zip($rest.$how()))*
    };
}

tuple_lanes!(A a, B b; (a, b));
tuple_lanes!(A a, B b, C c; ((a, b), c));
tuple_lanes!(A a, B b, C c, D d; (((a, b), c), d));
tuple_lanes!(A a, B b, C c, D d, E e; ((((a, b), c), d), e));
tuple_lanes!(A a, B b, C c, D d, E e, F f; (((((a, b), c), d), e), f));

/// Calls `f(i, items)` for every index of `lanes` (`n` of them), on rayon in pieces of at least
/// `min_len` when `n` reaches [`PARALLEL_MIN`] and there is more than one thread.
#[inline(always)]
pub(crate) fn for_each<Z: Lanes>(
    n: usize,
    min_len: usize,
    lanes: Z,
    f: impl Fn(usize, Z::Item) + Sync + Send,
) {
    if parallel(n) {
        lanes
            .par()
            .enumerate()
            .with_min_len(min_len)
            .for_each(|(i, t)| f(i, t));
    } else {
        for (i, t) in lanes.seq().enumerate() {
            f(i, t);
        }
    }
}

/// [`for_each`] for a fallible `f`: the error of the lowest index, whatever the split (on the
/// calling thread the loop stops there; on rayon every item is worked on).
#[inline(always)]
pub(crate) fn try_for_each<Z: Lanes, E: Send>(
    n: usize,
    min_len: usize,
    lanes: Z,
    f: impl Fn(usize, Z::Item) -> Result<(), E> + Sync + Send,
) -> Result<(), E> {
    if parallel(n) {
        // An ordered reduction: the left operand always holds the lower indices.
        let first = lanes
            .par()
            .enumerate()
            .with_min_len(min_len)
            .map(|(i, t)| f(i, t).err())
            .reduce_with(Option::or);
        match first {
            Some(Some(e)) => Err(e),
            _ => Ok(()),
        }
    } else {
        for (i, t) in lanes.seq().enumerate() {
            f(i, t)?;
        }
        Ok(())
    }
}
