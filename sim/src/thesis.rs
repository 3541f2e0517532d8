//! Thesis table 5.1, the reference run of chapter 5, written once for the
//! tests, benchmarks and examples: the damped point mass A = −1, B = C = 1
//! driven towards 2 m/s for 5 s at h = 1 ms by the agent of
//! [`AgentConfig::table_5_1`], with coloured noise σ = 0.05 m/s, s = 0.1 s
//! on the state and on the output, seeded as figure 5.3.

use std::vec::Vec;

use activeinf_exact::{to_f64, Matrix};

use crate::noise::{ColouredNoise, NoiseError, NoiseSignal};
use crate::plant::LtiPlant;
use crate::runtime_agent::AgentConfig;
use crate::simulation::{RunSettings, Scenario, DEFAULT_DIVERGENCE_BOUND};

/// The embedding order of table 5.1.
pub const ORDER: usize = 3;
/// Samples of a run: 5 s at h = 1 ms, listing B.9's `0:dt:T`.
pub const STEPS: usize = 5001;
/// The desired velocity, 2 m/s.
pub const SET_POINT: f64 = 2.0;
/// Start of the window over which the RMSE of x is taken, 1 s: after the rise.
pub const SETTLING_TIME: f64 = 1.0;
/// The seeds of w and z: Matlab's of figure 5.3. The generator here is not
/// Matlab's, so they give another realisation of the same noise.
pub const SEEDS: (u64, u64) = (4, 6);

/// Everything a simulation of table 5.1 needs: the run-time agent, the plant,
/// the noise and the run settings.
///
/// The plant and the noise are the ones the agent assumes: they are made
/// from [`Setup::agent`]'s exact model, each number rounded once, so the
/// table's numbers are written in one place.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The run-time agent at the table's embedding order.
    pub agent: AgentConfig,
    /// The plant the agent models, at rest (x₀ = 0).
    pub plant: LtiPlant,
    /// The coloured noise of w and of z alike, seeded as w ([`SEEDS`]).
    pub noise: ColouredNoise,
    /// The on-line scenario for [`STEPS`] samples, ũ⁽⁰⁾ held over each period.
    pub settings: RunSettings,
}

/// Table 5.1 (figure 5.4).
pub fn table_5_1() -> Setup {
    let agent = AgentConfig::table_5_1(ORDER);
    let model = &agent.model;
    let rows = |m: &Matrix| -> Vec<Vec<f64>> { m.row_iter().map(|row| row.iter().map(to_f64).collect()).collect() };
    let plant = LtiPlant::new(rows(&model.a), rows(&model.b), rows(&model.c), None, std::vec![0.0; model.states()])
        .expect("the agent's model is a valid plant");
    let noise = ColouredNoise {
        sigma: model.process.sigma.iter().map(to_f64).collect(),
        smoothness: to_f64(&model.process.smoothness),
        seed: SEEDS.0,
    };
    let settings = RunSettings {
        scenario: Scenario::Online,
        steps: STEPS,
        sample_time: agent.sample_time.clone(),
        accuracy: 1,
        divergence_bound: DEFAULT_DIVERGENCE_BOUND,
        action_delivery: Default::default(),
        input_limits: None,
        faults: Default::default(),
    };
    Setup { agent, plant, noise, settings }
}

impl Setup {
    /// The sample time h in seconds.
    pub fn dt(&self) -> f64 {
        to_f64(&self.settings.sample_time)
    }

    /// [`Setup::noise`] with `seed`, `samples` long.
    pub fn noise_signal(&self, seed: u64, samples: usize) -> Result<NoiseSignal, NoiseError> {
        ColouredNoise { seed, ..self.noise.clone() }.generate(self.dt(), samples)
    }

    /// w and z of a run of [`STEPS`] samples from `seeds`.
    pub fn noise_signals(&self, seeds: (u64, u64)) -> (NoiseSignal, NoiseSignal) {
        let signal = |seed| self.noise_signal(seed, STEPS).expect("the table's noise is valid");
        (signal(seeds.0), signal(seeds.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settings are the table's numbers, each rounded once.
    #[test]
    fn the_fixture_is_table_5_1() {
        let t = table_5_1();
        assert_eq!((t.plant.states(), t.plant.inputs(), t.plant.outputs()), (1, 1, 1));
        assert_eq!((t.noise.sigma.as_slice(), t.noise.smoothness), (&[0.05][..], 0.1));
        assert_eq!(t.dt(), 0.001);
        assert_eq!(t.agent.model.order, 3);
        assert_eq!(t.settings.steps, 5001);
        let (w, z) = t.noise_signals(SEEDS);
        let literal = |seed| ColouredNoise { sigma: std::vec![0.05], smoothness: 0.1, seed }.generate(0.001, 5001);
        assert_eq!((w, z), (literal(4).unwrap(), literal(6).unwrap()));
    }
}
