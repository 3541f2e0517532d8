//! Links only if the optimiser proves that no panic is reachable from the
//! step, missing-sample, refusal and reset paths of generated agents (and
//! the observe paths and reset of generated observers): every
//! call is wrapped in [`no_panic`], whose guard's drop (run only while
//! unwinding) calls a function that exists nowhere. If any path can panic,
//! the unwinding edge keeps the call and the link fails, naming
//! `activeinf_panic_is_reachable_from_a_step`. Built in release with fat
//! LTO by `tests/no_panic.rs`; the same idea as the `no-panic` crate.

use std::hint::black_box;

#[macro_use]
#[path = "../../support/models.rs"]
mod models;

table_5_1! {
    /// Thesis table 5.1 (transition form).
    Thesis
}

table_5_1! {
    /// Table 5.1 with perception in the factored form.
    ThesisFactored update_form: factored,
}

table_5_1! {
    /// Table 5.1 with the exact flow over each sample.
    ThesisExponential integrator: exponential,
}

four_state! {
    /// The MIMO model, factored form.
    Mimo
}

activeinf::activeinf! {
    /// A feedthrough D (the missing-sample prediction adds D ũ⁽⁰⁾) and a
    /// central stencil.
    Feedthrough {
        plant: { A: [[-1, 0.5], [0, -2]], B: [[1], [0.25]], C: [[1, 0], [0, 1]], D: [[0.1], [0]] },
        embedding_order: 2,
        accuracy: 2,
        stencil: central,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

activeinf::activeinf! {
    /// A known-input observer with the exact flow (the observer's default).
    KnownInput {
        role: observer,
        input: known,
        input_order: 1,
        plant: { A: [[-0.25, 1], [-0.5, -0.25]], B: [[1], [0]], C: [[0.125, 0.1633], [0.125, -0.1633]] },
        embedding_order: 3,
        sample_time: 0.1,
        process_noise: { sigma: [0.0183, 0.0183], smoothness: 0.5 },
        observation_noise: { sigma: [0.0183, 0.0183], smoothness: 0.5 },
    }
}

activeinf::activeinf! {
    /// An unknown-input observer with forward Euler.
    UnknownInput {
        role: observer,
        input: unknown,
        input_order: 2,
        input_prior: { mean: [0.5], sigma: [54.6] },
        plant: { A: [[-0.25, 1], [-0.5, -0.25]], B: [[1], [0]], C: [[0.125, 0.1633], [0.125, -0.1633]] },
        embedding_order: 3,
        sample_time: 0.1,
        process_noise: { sigma: [0.0183, 0.0183], smoothness: 0.5 },
        observation_noise: { sigma: [0.0183, 0.0183], smoothness: 0.5 },
        learning_rate: { perception: 0.0005 },
        integrator: euler,
    }
}

table_5_1! {
    /// Table 5.1 in single precision over samples 10 periods apart.
    ThesisF32
    stride: 10,
    scalar: f32,
    output_range: { min: [-0.5], max: [3] },
}

stable_p5! {
    /// The stable p = 5 agent (least squares over 200 samples) in single precision.
    StableP5F32
    scalar: f32,
    output_range: { min: [-0.5], max: [3] },
}

struct Guard;

impl Drop for Guard {
    fn drop(&mut self) {
        extern "C" {
            // Defined nowhere: a reference to it that survives optimisation fails the link.
            fn activeinf_panic_is_reachable_from_a_step() -> !;
        }
        // SAFETY: never runs; if the call could run, the program does not link.
        unsafe { activeinf_panic_is_reachable_from_a_step() }
    }
}

/// Runs `f` under the guard.
#[inline(always)]
fn no_panic<T>(f: impl FnOnce() -> T) -> T {
    let guard = Guard;
    let value = f();
    core::mem::forget(guard);
    value
}

macro_rules! check {
    ($t:ident, $q:expr) => {
        check!($t, $q, f64)
    };
    ($t:ident, $q:expr, $s:ident) => {{
        #[inline(never)]
        fn step(agent: &mut $t, y: [$s; $q]) -> $s {
            no_panic(|| agent.step(y)[0])
        }
        #[inline(never)]
        fn step_missing(agent: &mut $t) -> $s {
            no_panic(|| agent.step_missing()[0])
        }
        #[inline(never)]
        fn try_step(agent: &mut $t, y: [$s; $q]) -> $s {
            no_panic(|| agent.try_step(y).map_or($s::NAN, |u| u[0]))
        }
        #[inline(never)]
        fn reset(agent: &mut $t) {
            no_panic(|| agent.reset())
        }
        // Forms the transition matrix or, with `integrator: exponential`, every order's flow.
        #[inline(never)]
        fn set_learning_rates(agent: &mut $t, rates: activeinf::runtime::agent::LearningRates<$s>) {
            no_panic(|| agent.set_learning_rates(rates))
        }
        let mut agent = $t::new(black_box([1.0; $t::STATES]));
        let agent = black_box(&mut agent);
        let mut sum = 0.0;
        for k in 0..black_box(64) {
            let y = [black_box(k as $s * 0.01); $q];
            sum += step(agent, y) + try_step(agent, y) + step_missing(agent);
        }
        set_learning_rates(agent, black_box($t::DEFAULT_LEARNING_RATES));
        reset(agent);
        sum
    }};
}

/// The observers' `observe`, `observe_missing`, `try_observe` and `reset`.
macro_rules! check_observer {
    ($t:ident, $($u:expr)?) => {{
        #[inline(never)]
        fn observe(observer: &mut $t, y: [f64; 2]) -> f64 {
            no_panic(|| observer.observe(y, $($u)?)[0])
        }
        #[inline(never)]
        fn observe_missing(observer: &mut $t) -> f64 {
            no_panic(|| observer.observe_missing($($u)?)[0])
        }
        #[inline(never)]
        fn try_observe(observer: &mut $t, y: [f64; 2]) -> f64 {
            no_panic(|| observer.try_observe(y, $($u)?).map_or(f64::NAN, |x| x[0]))
        }
        #[inline(never)]
        fn reset(observer: &mut $t) {
            no_panic(|| observer.reset())
        }
        let mut observer = $t::new();
        let observer = black_box(&mut observer);
        let mut sum = 0.0;
        for k in 0..black_box(64) {
            let y = [black_box(k as f64 * 0.01); 2];
            sum += observe(observer, y) + try_observe(observer, y) + observe_missing(observer);
        }
        reset(observer);
        sum
    }};
}

fn main() {
    let sum = check!(Thesis, 1) + check!(ThesisFactored, 1) + check!(ThesisExponential, 1);
    let sum = sum + check!(Mimo, 2) + check!(Feedthrough, 2);
    let sum = sum + check_observer!(KnownInput, black_box([0.5])) + check_observer!(UnknownInput,);
    let single = check!(ThesisF32, 1, f32) + check!(StableP5F32, 1, f32);
    let sum = sum + f64::from(single);
    println!("{sum}");
}
