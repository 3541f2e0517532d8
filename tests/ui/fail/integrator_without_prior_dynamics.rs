// A double integrator with the Markov forward model and the thesis's prior:
// the prior cannot see a position set point, so the agent would never move.
// Refused at `A`, with the fix named.
activeinf::activeinf! {
    /// Position of a unit mass.
    pub UnitMass {
        plant: { A: [[0, 1], [0, 0]], B: [[0], [1]], C: [[1, 0]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
        forward_model: markov,
    }
}

fn main() {}
