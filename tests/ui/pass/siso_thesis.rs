// The SISO agent of thesis table 5.1 (damped point mass, §5.3).
activeinf::activeinf! {
    /// Velocity control of a damped point mass (thesis §5.3, table 5.1).
    pub PointMass {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        accuracy: 1,
        stencil: backward,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

fn main() {
    let mut agent = PointMass::new([2.0]);
    let u: [f64; 1] = agent.step([0.0]);
    let _ = (u, agent.belief(), agent.free_energy(), PointMass::SAMPLE_TIME);
}
