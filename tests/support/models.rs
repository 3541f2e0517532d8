//! The macro inputs of the models that tests, benchmarks and examples share,
//! each written once: the root crate's tests include this file through
//! `tests/support`, the benchmarks and the examples by its path.

// Each includer uses a subset of the models.
#![allow(unused_macros)]

/// `table_5_1! { /// docs  pub Name }` generates the agent of thesis table
/// 5.1 as `Name`: the damped point mass A = −1, B = C = 1, embedding order
/// p = 3, accuracy o = 1, backward differences, h = 1 ms, σ = 0.05 and
/// s = 0.1 for both noises, α_μ = 0.2, α_u = 0.1. `Name embedding_order: P,`
/// sets another order; keys after the name (such as `update_form:
/// factored,`) follow the table's own.
macro_rules! table_5_1 {
    ($(#[$attr:meta])* $vis:vis $name:ident embedding_order: $order:tt, $($extra:tt)*) => {
        activeinf::activeinf! {
            $(#[$attr])*
            $vis $name {
                plant: { A: [[-1]], B: [[1]], C: [[1]] },
                embedding_order: $order,
                accuracy: 1,
                stencil: backward,
                sample_time: 0.001,
                process_noise: { sigma: [0.05], smoothness: 0.1 },
                observation_noise: { sigma: [0.05], smoothness: 0.1 },
                learning_rate: { perception: 0.2, action: 0.1 },
                $($extra)*
            }
        }
    };
    ($(#[$attr:meta])* $vis:vis $name:ident $($extra:tt)*) => {
        table_5_1! { $(#[$attr])* $vis $name embedding_order: 3, $($extra)* }
    };
}

/// `stable_p5! { /// docs  pub Name }` generates the stable embedding-order-5
/// agent of `examples/configs/stable-p5.toml` (the best settings of
/// docs/baselines.md's search) as `Name`: table 5.1's plant and noise with a
/// least-squares fit of degree 5 over 200 samples, the precision of its own
/// output, α_μ = 9/40 and α_u = 9/160; keys after the name (such as
/// `scalar: f32,`) follow the model's own.
macro_rules! stable_p5 {
    ($(#[$attr:meta])* $vis:vis $name:ident $($extra:tt)*) => {
        activeinf::activeinf! {
            $(#[$attr])*
            $vis $name {
                plant: { A: [[-1]], B: [[1]], C: [[1]] },
                embedding_order: 5,
                stencil: least_squares,
                window: 200,
                degree: 5,
                sample_time: 0.001,
                process_noise: { sigma: [0.05], smoothness: 0.1 },
                observation_noise: { sigma: [0.05], smoothness: 0.1, precision: estimator },
                learning_rate: { perception: 9/40, action: 9/160 },
                $($extra)*
            }
        }
    };
}

/// `four_state! { /// docs  Name }` generates the MIMO model n = 4, q = 2,
/// l = 2, p = 5, o = 2 at h = 1 ms as `Name`; keys after the name follow the
/// model's own.
macro_rules! four_state {
    ($(#[$attr:meta])* $name:ident $($extra:tt)*) => {
        activeinf::activeinf! {
            $(#[$attr])*
            $name {
                plant: {
                    A: [[-3.0, 0.4, 0.5, 0.5], [-0.4, -1.5, -0.1, 0.1], [-0.1, 0.1, -1.0, 0.2], [-0.3, -0.2, 0.1, -1.5]],
                    B: [[0.9, 0.3], [0.8, 0.8], [0.9, -0.8], [-0.2, -0.7]],
                    C: [[-0.9, 0.4, -0.2, -0.4], [0.5, 0.5, -1.0, 0.8]],
                },
                embedding_order: 5,
                accuracy: 2,
                stencil: backward,
                sample_time: 0.001,
                process_noise: { sigma: [0.1, 0.1, 0.1, 0.1], smoothness: 0.1 },
                observation_noise: { sigma: [0.05, 0.05], smoothness: 0.02 },
                learning_rate: { perception: 0.05, action: 0.001 },
                $($extra)*
            }
        }
    };
}

/// `acc2020! { /// docs  Name { extra keys } }` generates the observer of Meera and
/// Wisse's ACC 2020 benchmark (`role: observer`): a damped oscillator seen
/// through four outputs, p = 6, input order 2, h = 0.1 s, σ = 0.0183 and
/// s = 0.5 for both noises; the keys given (`input: known`, …) come first.
macro_rules! acc2020 {
    ($(#[$attr:meta])* $name:ident { $($extra:tt)* }) => {
        activeinf::activeinf! {
            $(#[$attr])*
            pub $name {
                role: observer,
                $($extra)*
                plant: {
                    A: [[-0.25, 1], [-0.5, -0.25]],
                    B: [[1], [0]],
                    C: [[0.125, 0.1633], [0.125, 0.0676], [0.125, -0.0676], [0.125, -0.1633]],
                },
                embedding_order: 6,
                input_order: 2,
                sample_time: 0.1,
                process_noise: { sigma: [0.0183, 0.0183], smoothness: 0.5 },
                observation_noise: { sigma: [0.0183, 0.0183, 0.0183, 0.0183], smoothness: 0.5 },
            }
        }
    };
}
