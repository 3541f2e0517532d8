//! The closed loop that the firmware runs on the emulated Cortex-M4F and
//! `tests/cortex_m4.rs` runs on the host: the f32 thesis agent (table 5.1,
//! its stencil reading samples 10 periods apart) driving table 5.1's plant
//! `x' = −x + u`, the plant stepped by forward Euler in f32 over the 1 ms
//! sample period and read with a small pseudo-random measurement error. Every operation is a
//! single IEEE 754 f32 operation (no fused multiply-add), so the actions
//! must agree bit for bit on both machines.
//!
//! The includer declares `#[macro_use] mod models` (tests/support/models.rs)
//! before this module.

table_5_1! {
    /// Thesis table 5.1 in single precision over samples 10 periods apart.
    pub ThesisF32
    stride: 10,
    scalar: f32,
    output_range: { min: [-0.5], max: [3] },
}

/// Samples the loop runs: 10 s of the 1 ms sample period.
pub const SAMPLES: usize = 10_000;

/// The set point, table 5.1's.
pub const SET_POINT: f32 = 2.0;

/// Runs the loop and hands `emit` the bits of each action.
pub fn run(mut emit: impl FnMut(u32)) {
    let mut agent = ThesisF32::new([SET_POINT]);
    let period = 0.001f32;
    let (mut x, mut seed) = (0.0f32, 1u32);
    for _ in 0..SAMPLES {
        // A linear congruential generator (Numerical Recipes' constants): 24 bits, exact in f32.
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let error = ((seed >> 8) as f32 / 16_777_216.0 - 0.5) * 0.02;
        let u = agent.step([x + error])[0];
        emit(u.to_bits());
        x += period * (u - x);
    }
}
