// A number with a type suffix does not hide the invocation's other errors:
// all are reported together.
activeinf::activeinf! {
    /// Test agent.
    pub Agent {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        accuracy: 0,
        sample_time: 1ms,
        process_noise: { sigma: [0.05u8], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: -0.1 },
        gain: 2,
    }
}

fn main() {}
