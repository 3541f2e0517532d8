//! Bounds per channel: the range of the outputs and the limits of the
//! action. Data only; their rules are in [`super::check`].

use alloc::vec::Vec;

use crate::{to_f64, Rational};

/// The range each output can take, one `[min, max]` per output
/// (`output_range: { min: [..], max: [..] }`). With `scalar: f32` the
/// rounding error of every order of ỹ is bounded for samples in it
/// ([`crate::rounding`]); with `scalar: f64` it is checked and not used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputRange {
    /// Lower bound per output.
    pub min: Vec<Rational>,
    /// Upper bound per output, each above its `min`.
    pub max: Vec<Rational>,
}

/// Bounds on the action the plant receives, one `[min, max]` per input
/// (`input_limits: { min: [..], max: [..] }`): the applied action is ũ⁽⁰⁾
/// clamped into them, and the action update is projected so that ũ⁽⁰⁾ never
/// leaves them (see `activeinf_runtime::generated::clamp_action`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputLimits {
    /// Lower bound per input.
    pub min: Vec<Rational>,
    /// Upper bound per input, each above its `min`.
    pub max: Vec<Rational>,
}

impl InputLimits {
    /// The bounds correctly rounded to 64-bit floats, `[min, max]`.
    pub fn to_f64(&self) -> [Vec<f64>; 2] {
        [self.min.iter().map(to_f64).collect(), self.max.iter().map(to_f64).collect()]
    }

    /// Whether every entry of `u` lies within the limits, exactly.
    pub fn contain(&self, u: &[Rational]) -> bool {
        u.iter().zip(self.min.iter().zip(&self.max)).all(|(u, (lo, hi))| lo <= u && u <= hi)
    }
}
