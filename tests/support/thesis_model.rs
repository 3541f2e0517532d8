//! The macro input of thesis table 5.1, written once: the root crate's
//! tests include it through `tests/support`, the benchmarks and the examples
//! by its path.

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
