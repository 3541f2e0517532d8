// After an error in the invocation the type still exists, as a stub with the
// generated type's items and traits: its uses below add no errors of their
// own, and only the misspelt stencil is reported.
use activeinf::runtime::{Agent, Controller};

activeinf::activeinf! {
    /// Test agent.
    pub Thesis {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        accuracy: 1,
        stencil: backwards,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

/// A loop that holds the agent as a field.
#[derive(Debug, Clone)]
struct Loop {
    agent: Thesis,
    time: f64,
}

trait Named {
    fn name(&self) -> &'static str;
}

impl Named for Thesis {
    fn name(&self) -> &'static str {
        "thesis"
    }
}

fn drive<C: Controller>(controller: &mut C, y: &[f64], action: &mut [f64]) {
    controller.step(y, action);
}

fn free_energy(agent: &dyn Agent) -> f64 {
    agent.free_energy()
}

fn main() {
    let mut agent = Thesis::new([2.0]).with_learning_rates(Thesis::DEFAULT_LEARNING_RATES);
    let u = agent.step([0.5]);
    let next = u[0] * Thesis::SAMPLE_TIME;
    let mut action = [0.0; Thesis::INPUTS];
    drive(&mut agent, &[next], &mut action);
    agent.set_reference([1.0, 0.0, 0.0, 0.0]);
    let energy = free_energy(&agent);
    let looped = Loop { agent, time: energy };
    println!("{} {:?} {} {:?}", looped.agent.name(), looped.agent.belief(), looped.time, looped.agent.fault());
}
