// `update_form` chooses a form of the forward-Euler step; the exponential update has one form.
activeinf::activeinf! {
    Agent {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
        update_form: transition,
        integrator: exponential,
    }
}

fn main() {}
