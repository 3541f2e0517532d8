// Table 5.1's agent with its input limited to |u| ≤ 1.5: set point 2 needs
// u = 2, so the action rises to the limit and stays there.
activeinf::activeinf! {
    /// Velocity control of a damped point mass with a saturating actuator.
    pub Limited {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
        input_limits: { min: [-3/2], max: [1.5] },
    }
}

fn main() {
    let mut agent = Limited::new([2.0]);
    let (mut x, mut u) = (0.0, 0.0);
    for _ in 0..2000 {
        let next = agent.step([x])[0];
        x += Limited::SAMPLE_TIME * (-x + u);
        u = next;
        assert!((-1.5..=1.5).contains(&u));
    }
    assert_eq!(u, 1.5);
    assert_eq!(Limited::INPUT_LIMITS, [[-1.5], [1.5]]);
    assert_eq!(Limited::INPUT_LIMITS_EXACT, [["-3/2"], ["3/2"]]);
}
