//! The floating-point types an agent computes in: [`Scalar`], implemented
//! for `f64` (the default everywhere) and `f32` (`scalar: f32` in the macro,
//! for controllers with a single-precision FPU only, where every f64
//! operation is a software call).
//!
//! Sealed: the runtime's routines are written once, generic over it, and an
//! f32 agent's step then does no f64 arithmetic at all.

use core::fmt::{Debug, Display};
use core::iter::Sum;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// `f32` or `f64`: the arithmetic and the few constants the runtime needs.
pub trait Scalar:
    sealed::Sealed
    + Copy
    + Debug
    + Display
    + Default
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Sum
    + Send
    + Sync
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 1/2.
    const HALF: Self;
    /// Not a number: an output component that is absent.
    const NAN: Self;
    /// The largest finite value.
    const MAX: Self;
    /// [`DEFAULT_DIVERGENCE_BOUND`](crate::agent::DEFAULT_DIVERGENCE_BOUND), 1e12, in this
    /// type (in f32 the nearest value, 999999995904).
    const DEFAULT_DIVERGENCE_BOUND: Self;
    /// The type's name, `"f32"` or `"f64"`.
    const NAME: &'static str;
    /// `|self|`.
    fn abs(self) -> Self;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;
    /// A small count (a binomial coefficient, an index) in this type; exact
    /// below 2²⁴.
    fn from_count(count: u32) -> Self;
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const NAN: Self = f64::NAN;
    const MAX: Self = f64::MAX;
    const DEFAULT_DIVERGENCE_BOUND: Self = 1e12;
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn abs(self) -> Self {
        // The sign bit cleared, as `f64::abs` does: that method is in `core` only
        // from Rust 1.85, and before it the call would resolve to this very method.
        f64::from_bits(self.to_bits() & !(1 << 63))
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn from_count(count: u32) -> Self {
        f64::from(count)
    }
}

impl Scalar for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const NAN: Self = f32::NAN;
    const MAX: Self = f32::MAX;
    const DEFAULT_DIVERGENCE_BOUND: Self = 1e12;
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn abs(self) -> Self {
        // As for f64.
        f32::from_bits(self.to_bits() & !(1 << 31))
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn from_count(count: u32) -> Self {
        count as f32
    }
}

#[cfg(test)]
mod tests {
    use super::Scalar;

    #[test]
    fn the_default_bound_is_1e12_in_both_types() {
        assert_eq!(<f64 as Scalar>::DEFAULT_DIVERGENCE_BOUND, crate::agent::DEFAULT_DIVERGENCE_BOUND);
        // 1e12 = 2^12 · 5^12 needs 28 significand bits; the f32 is within half an ulp (2^15).
        let single = f64::from(<f32 as Scalar>::DEFAULT_DIVERGENCE_BOUND);
        assert!((single - 1e12).abs() <= 32768.0, "{single}");
        assert_eq!(<f32 as Scalar>::from_count(16_777_215), 16_777_215.0);
    }

    #[test]
    fn abs_clears_the_sign_as_the_inherent_method_does() {
        extern crate std;
        let values = [0.0, -0.0, 1.5, -1.5, 5e-324, -f64::MAX, f64::NEG_INFINITY, f64::NAN, -f64::NAN];
        for v in values {
            assert_eq!(Scalar::abs(v).to_bits(), std::primitive::f64::abs(v).to_bits(), "{v}");
            let single = v as f32;
            assert_eq!(Scalar::abs(single).to_bits(), std::primitive::f32::abs(single).to_bits(), "{single}");
        }
    }
}
