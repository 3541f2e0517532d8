// `prior_dynamics` must be Hurwitz: a double integrator's own A is not.
activeinf::activeinf! {
    Agent {
        plant: { A: [[0, 1], [0, 0]], B: [[0], [1]], C: [[1, 0]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.01, action: 1000 },
        forward_model: markov,
        prior_dynamics: [[0, 1], [0, 0]],
    }
}

fn main() {}
