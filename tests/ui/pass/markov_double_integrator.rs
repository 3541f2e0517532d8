// A double integrator (a unit mass, force input, position measured): A is
// singular, so only the Markov forward model exists, and the thesis's prior
// cannot see a position set point: the prior has dynamics of its own.
activeinf::activeinf! {
    /// Position of a unit mass.
    pub UnitMass {
        plant: { A: [[0, 1], [0, 0]], B: [[0], [1]], C: [[1, 0]] },
        embedding_order: 3,
        accuracy: 1,
        stencil: backward,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
        forward_model: markov,
        prior_dynamics: [[0, 1], [-4, -4]],
    }
}

fn main() {
    // CB = 0, CAB = 1, CA²B = 0: y'' = u and y''' = u'.
    let expected = [[0.0; 4], [0.0; 4], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
    assert_eq!(UnitMass::FORWARD_MODEL, expected);
    let mut agent = UnitMass::new([1.0, 0.0]);
    let u: [f64; 1] = agent.step([0.0]);
    assert!(u[0].is_finite());
}
