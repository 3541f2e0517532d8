fn main() {}

activeinf::activeinf! {
    Agent {
        plant: { A: [[-1, 0, 0], [0, -2, 0], [0, 0, -3]], B: [[1], [1], [1]], C: [[1, 0, 0]] },
        embedding_order: 9,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}
