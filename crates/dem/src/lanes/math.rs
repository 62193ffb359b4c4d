//! Numbers, truth values and vectors with one value per lane: each operation is the scalar
//! operation on every lane, written as a loop over the lanes that the compiler turns into vector
//! instructions (two lanes an SSE2 instruction, four with AVX2). A lane's bits are therefore
//! those of the scalar code written in the same order, which is what lets [`super::Lanes`]
//! give every trial the engine's own result.
//!
//! ```
//! use entrain_dem::lanes::{V, V3};
//! use glam::DVec3;
//!
//! let a = V3::<4>::splat(DVec3::new(1.0, 2.0, 3.0));
//! let b = V3::<4>::splat(DVec3::new(-2.0, 0.5, 1.0));
//! // Lane by lane, the bits of glam's `DVec3` operations.
//! assert_eq!(a.dot(b).0[3], DVec3::new(1.0, 2.0, 3.0).dot(DVec3::new(-2.0, 0.5, 1.0)));
//! assert_eq!(a.cross(b).get(0), DVec3::new(1.0, 2.0, 3.0).cross(DVec3::new(-2.0, 0.5, 1.0)));
//! assert_eq!((V::<4>::splat(2.0) * 3.0).0, [6.0; 4]);
//! ```

use glam::DVec3;

/// `N` numbers, one per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct V<const N: usize>(pub [f64; N]);

/// One truth value per lane, as all bits set or none: the form a vector comparison gives and a
/// bitwise selection takes, so that no conversion stands between them (as `bool`s, converted at
/// every selection, four lanes of the one-grain kernel took 107 ns a grain-step against 81 this
/// way: `examples/floor_kernel.rs`, default build).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct M<const N: usize>(pub [u64; N]);

/// All bits for true, none for false.
#[inline(always)]
pub fn mask(b: bool) -> u64 {
    if b { u64::MAX } else { 0 }
}

impl<const N: usize> V<N> {
    /// `x` on every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        V([x; N])
    }
    /// `f` on every lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        V(std::array::from_fn(|l| f(self.0[l])))
    }
    /// `f` of the two lanes, lane by lane.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        V(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }
    /// The square root on every lane.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    /// The absolute value on every lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }
    /// Lane by lane, `self < o` (false where either is NaN, as the scalar test).
    #[inline(always)]
    pub fn lt(self, o: Self) -> M<N> {
        M(std::array::from_fn(|l| mask(self.0[l] < o.0[l])))
    }
    /// Lane by lane, `self >= o`.
    #[inline(always)]
    pub fn ge(self, o: Self) -> M<N> {
        M(std::array::from_fn(|l| mask(self.0[l] >= o.0[l])))
    }
    /// Lane by lane, `self > o`.
    #[inline(always)]
    pub fn gt(self, o: Self) -> M<N> {
        M(std::array::from_fn(|l| mask(self.0[l] > o.0[l])))
    }
    /// Lane by lane, `self == o`.
    #[inline(always)]
    pub fn eq(self, o: Self) -> M<N> {
        M(std::array::from_fn(|l| mask(self.0[l] == o.0[l])))
    }
    /// Lane by lane, whether the number is finite.
    #[inline(always)]
    pub fn finite(self) -> M<N> {
        M(self.0.map(|x| mask(x.is_finite())))
    }
}

impl<const N: usize> M<N> {
    /// True on every lane, or false on every lane.
    #[inline(always)]
    pub fn splat(b: bool) -> Self {
        M([mask(b); N])
    }
    /// `a` where true, `b` where false.
    #[inline(always)]
    pub fn select(self, a: V<N>, b: V<N>) -> V<N> {
        V(std::array::from_fn(|l| {
            let m = self.0[l];
            f64::from_bits((a.0[l].to_bits() & m) | (b.0[l].to_bits() & !m))
        }))
    }
    /// [`M::select`] of each component.
    #[inline(always)]
    pub fn select3(self, a: V3<N>, b: V3<N>) -> V3<N> {
        V3 {
            x: self.select(a.x, b.x),
            y: self.select(a.y, b.y),
            z: self.select(a.z, b.z),
        }
    }
    /// Not, lane by lane.
    #[inline(always)]
    #[allow(clippy::should_implement_trait)]
    pub fn not(self) -> Self {
        M(self.0.map(|m| !m))
    }
    /// And, lane by lane.
    #[inline(always)]
    pub fn and(self, o: Self) -> Self {
        M(std::array::from_fn(|l| self.0[l] & o.0[l]))
    }
    /// Or, lane by lane.
    #[inline(always)]
    pub fn or(self, o: Self) -> Self {
        M(std::array::from_fn(|l| self.0[l] | o.0[l]))
    }
    /// Lane `l`'s value.
    #[inline(always)]
    pub fn at(self, l: usize) -> bool {
        self.0[l] != 0
    }
    /// Whether any lane is true.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &m| a | m) != 0
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> std::ops::$tr for V<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const N: usize> std::ops::$tr<V<N>> for f64 {
            type Output = V<N>;
            #[inline(always)]
            fn $f(self, o: V<N>) -> V<N> {
                V::splat(self).zip(o, |a, b| a $op b)
            }
        }
        impl<const N: usize> std::ops::$tr<f64> for V<N> {
            type Output = V<N>;
            #[inline(always)]
            fn $f(self, o: f64) -> V<N> {
                self.zip(V::splat(o), |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const N: usize> std::ops::Neg for V<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

/// A vector per lane, its operations in the component order of glam's `DVec3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3<const N: usize> {
    /// x on every lane.
    pub x: V<N>,
    /// y on every lane.
    pub y: V<N>,
    /// z on every lane.
    pub z: V<N>,
}

impl<const N: usize> V3<N> {
    /// `v` on every lane.
    #[inline(always)]
    pub fn splat(v: DVec3) -> Self {
        V3 {
            x: V::splat(v.x),
            y: V::splat(v.y),
            z: V::splat(v.z),
        }
    }
    /// Zero on every lane.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::splat(DVec3::ZERO)
    }
    /// `self + o`.
    #[inline(always)]
    #[allow(clippy::should_implement_trait)]
    pub fn add(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
    /// `self − o`.
    #[inline(always)]
    #[allow(clippy::should_implement_trait)]
    pub fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    /// `s * self` with `s` on the left, as glam's `f64 * DVec3`.
    #[inline(always)]
    pub fn scaled(self, s: V<N>) -> Self {
        V3 {
            x: s * self.x,
            y: s * self.y,
            z: s * self.z,
        }
    }
    /// `self * s` with `s` on the right, as glam's `DVec3 * f64`.
    #[inline(always)]
    pub fn times(self, s: V<N>) -> Self {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    /// The dot product, as glam's: `x x' + y y' + z z'` in that order.
    #[inline(always)]
    pub fn dot(self, o: Self) -> V<N> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// The cross product, as glam's.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }
    /// `x + y + z`, as glam's `element_sum`.
    #[inline(always)]
    pub fn element_sum(self) -> V<N> {
        self.x + self.y + self.z
    }
    /// Lane `l`'s vector.
    #[inline(always)]
    pub fn get(&self, l: usize) -> DVec3 {
        DVec3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }
    /// Sets lane `l`'s vector.
    #[inline(always)]
    pub fn set(&mut self, l: usize, v: DVec3) {
        (self.x.0[l], self.y.0[l], self.z.0[l]) = (v.x, v.y, v.z);
    }
}
