// A MIMO plant with direct feedthrough: two states, two inputs, two outputs, D ≠ 0.
activeinf::activeinf! {
    /// Two coupled first-order states with a feedthrough term.
    pub Coupled {
        plant: {
            A: [[-1, 1/2], [0, -2]],
            B: [[1, 0], [1/4, 1]],
            C: [[1, 0], [0, 1]],
            D: [[0, 1/10], [0, 0]],
        },
        embedding_order: 2,
        accuracy: 2,
        stencil: central,
        sample_time: 1/100,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05, 0.1], smoothness: 0.2 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

fn main() {
    let mut agent = Coupled::new([1.0, 0.0]);
    let u: [f64; 2] = agent.step([0.0, 0.0]);
    let _ = u;
}
