//! Position control of a unit mass (a double integrator) by an agent that
//! `activeinf!` generates: the plant of `examples/configs/double_integrator.toml`,
//! its noise and its agent, simulated over 10 s with the same plant, noise and
//! one-sample delay as `activeinf simulate`.
//!
//! A is singular, so the agent acts through the Markov forward model
//! (`forward_model: markov`), and its prior is drawn to the set point by
//! dynamics of its own (`prior_dynamics`), critically damped at ω = 2 rad/s:
//! with the thesis's prior `x' = A (x − x_ref)` the position of an
//! integrator feels no pull, and the agent does not move.
//!
//! ```sh
//! cargo run --release --example position
//! ```

use activeinf_sim::noise::ColouredNoise;
use activeinf_sim::plant::LtiPlant;
use activeinf_sim::simulation::{run, ActionDelivery, RunSettings, Scenario, DEFAULT_DIVERGENCE_BOUND};

activeinf::activeinf! {
    /// Position control of a unit mass pushed by a force.
    pub UnitMass {
        plant: { A: [[0, 1], [0, 0]], B: [[0], [1]], C: [[1, 0]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.01, action: 1000 },
        forward_model: markov,
        prior_dynamics: [[0, 1], [-4, -4]],
    }
}

fn main() {
    let h = UnitMass::SAMPLE_TIME;
    let steps = 10_001;
    let noise = |sigma: Vec<f64>, seed| {
        ColouredNoise { sigma, smoothness: 0.1, seed }.generate(h, steps).expect("valid noise parameters")
    };
    let (process, observation) = (noise(vec![0.05, 0.05], 4), noise(vec![0.05], 6));
    let plant = LtiPlant::new(
        vec![vec![0.0, 1.0], vec![0.0, 0.0]],
        vec![vec![0.0], vec![1.0]],
        vec![vec![1.0, 0.0]],
        None,
        vec![0.0, 0.0],
    )
    .expect("a valid plant");
    let settings = RunSettings {
        scenario: Scenario::Online,
        steps,
        sample_time: activeinf_exact::parse_rational("0.001").expect("a number"),
        accuracy: 1,
        divergence_bound: DEFAULT_DIVERGENCE_BOUND,
        action_delivery: ActionDelivery::ZeroOrder,
        input_limits: None,
        faults: Default::default(),
    };
    let mut agent = UnitMass::new([1.0, 0.0]);
    let trajectory = run(&mut agent, &plant, &process, &observation, &settings).expect("matching dimensions");
    for k in (0..trajectory.state.len()).step_by(1000) {
        let (x, mu, u) = (trajectory.state.row(k), trajectory.belief.row(k), trajectory.action.row(k));
        println!(
            "t = {:4.1} s  position = {:7.4}  velocity = {:7.4}  belief = {:7.4}  u = {:8.4}",
            k as f64 * h,
            x[0],
            x[1],
            mu[0],
            u[0]
        );
    }
    let settled: Vec<f64> = trajectory.state.column(0).skip(3000).collect();
    let rmse = (settled.iter().map(|x| (x - 1.0).powi(2)).sum::<f64>() / settled.len() as f64).sqrt();
    println!("RMSE of the position over t ≥ 3 s: {rmse:.4} m (set point 1 m)");
    if let Some(d) = &trajectory.divergence {
        println!("diverged at step {}", d.step);
    }
}

#[cfg(test)]
mod tests {
    /// The example runs to its end.
    #[test]
    fn runs_to_its_end() {
        super::main();
    }
}
