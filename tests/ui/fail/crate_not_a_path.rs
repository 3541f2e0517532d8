// `crate` names the facade crate by its path.
activeinf::activeinf! {
    /// Test agent.
    pub Agent {
        crate: 1,
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

fn main() {}
