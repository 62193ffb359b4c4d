//! The lowest layer of entrain: the numerics and input checks every other crate needs, written
//! once.
//!
//! - [`grid`]: a uniform grid of points built by counting sort, for neighbour queries in O(1).
//! - [`random`]: seeded random streams (SplitMix64, xoshiro256**) and Box–Muller normal
//!   deviates, reproducible bit for bit on every machine.
//! - [`search`]: bracketing, bisection (arithmetic or geometric), Brent's root finder and
//!   Brent's minimiser.
//! - [`check`]: range checks of input values, each naming the valid range in words.
//! - [`scratch`]: a temporary folder for tests and examples, removed once they pass.
//! - `ron` (feature `ron`): RON parsing with errors at line and column, and the position of a
//!   field path in a RON text, so a value refused after parsing can still be pointed at.
//!
//! It depends on nothing but glam (and ron/serde behind the feature), so the contact-law and
//! rolling-model crates stay embeddable.
//!
//! ```
//! use entrain_base::search::{Bisection, bisect};
//!
//! // √2 as the point where x² crosses 2, to 1e-12 relative.
//! let (lo, hi) = bisect(1.0, 2.0, &Bisection::relative(1e-12), |x| {
//!     Ok::<_, std::convert::Infallible>(x * x < 2.0)
//! })?;
//! assert!((0.5 * (lo + hi) - 2f64.sqrt()).abs() < 1e-11);
//!
//! let positive = entrain_base::check::positive(-1.0).unwrap_err();
//! assert_eq!(positive.valid, "finite and > 0");
//! # Ok::<(), std::convert::Infallible>(())
//! ```

pub mod check;
pub mod grid;
pub mod random;
#[cfg(feature = "ron")]
pub mod ron;
pub mod scratch;
pub mod search;

pub use grid::Grid;
