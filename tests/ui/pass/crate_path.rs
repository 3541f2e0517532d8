// The facade crate under another name: `crate: path` says where generated
// code finds it (here both spellings of the path, as a path and as serde's
// string).
use activeinf as facade;

facade::activeinf! {
    /// Test agent.
    pub Renamed {
        crate: facade,
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

facade::activeinf! {
    /// Test agent.
    pub Quoted {
        crate: "::activeinf",
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

fn main() {
    let mut agent = Renamed::new([2.0]);
    let mut quoted = Quoted::new([2.0]);
    assert_eq!(agent.step([0.0]), quoted.step([0.0]));
}
