// `precision` names the observation precision; only two exist, and only the
// observation noise has one.
activeinf::activeinf! {
    Agent {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1, precision: estimator },
        observation_noise: { sigma: [0.05], smoothness: 0.1, precision: estimated },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

fn main() {}
