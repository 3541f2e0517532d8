//! Running a `scalar: f32` agent of `activeinf!` in the simulator, whose
//! plants, noise and traces are f64: [`Widened`].
//!
//! The agent keeps its own `Controller<f32>` and `Agent<f32>` (on a
//! controller with a single-precision FPU it runs as it is); the simulator
//! and the baselines use the f64 traits, so this adapter rounds each output
//! sample to f32 — what an f32 sensor path delivers — and widens (exactly)
//! what comes back. Widening a value is the only f64 work, and it is
//! outside the agent.

use alloc::vec::Vec;

use activeinf_runtime::agent::{Agent, Controller, Dimensions, Fault, LearningRates, Rejected};

/// An f32 agent seen as an f64 one. The belief, generalised output and
/// action are kept widened after every call that changes them, so the
/// slices the [`Agent`] accessors hand out are f64.
#[derive(Debug, Clone)]
pub struct Widened<A> {
    agent: A,
    belief: Vec<f64>,
    output: Vec<f64>,
    action: Vec<f64>,
    sample: Vec<f32>,
    applied: Vec<f32>,
}

impl<A: Agent<f32>> Widened<A> {
    /// Wraps `agent`.
    pub fn new(agent: A) -> Self {
        let d = agent.dimensions();
        let mut widened = Widened {
            agent,
            belief: Vec::new(),
            output: Vec::new(),
            action: Vec::new(),
            sample: Vec::with_capacity(d.outputs),
            applied: alloc::vec![0.0; d.inputs],
        };
        widened.refresh();
        widened
    }

    /// The f32 agent.
    pub fn inner(&self) -> &A {
        &self.agent
    }

    fn refresh(&mut self) {
        let widen = |to: &mut Vec<f64>, from: &[f32]| {
            to.clear();
            to.extend(from.iter().map(|&v| f64::from(v)));
        };
        widen(&mut self.belief, self.agent.belief());
        widen(&mut self.output, self.agent.generalised_output());
        widen(&mut self.action, self.agent.generalised_action());
    }

    /// `y` rounded to f32 (to nearest, as `as` does).
    fn round(&mut self, y: &[f64]) {
        self.sample.clear();
        self.sample.extend(y.iter().map(|&v| v as f32));
    }

    fn write_action(&self, action: &mut [f64]) {
        for (slot, &u) in action.iter_mut().zip(&self.applied) {
            *slot = f64::from(u);
        }
    }
}

/// A fault of the f32 agent, its value widened.
fn widen_fault(fault: Fault<f32>) -> Fault {
    Fault { kind: fault.kind, sample: fault.sample, quantity: fault.quantity, value: f64::from(fault.value) }
}

impl<A: Agent<f32>> Controller for Widened<A> {
    fn outputs(&self) -> usize {
        self.agent.outputs()
    }
    fn inputs(&self) -> usize {
        self.agent.inputs()
    }
    fn step(&mut self, y: &[f64], action: &mut [f64]) {
        self.round(y);
        self.agent.step(&self.sample, &mut self.applied);
        self.refresh();
        self.write_action(action);
    }
    fn step_missing(&mut self, action: &mut [f64]) {
        self.agent.step_missing(&mut self.applied);
        self.refresh();
        self.write_action(action);
    }
    fn try_step(&mut self, y: &[f64], action: &mut [f64]) -> Result<(), Rejected> {
        self.round(y);
        let result = self.agent.try_step(&self.sample, &mut self.applied);
        self.refresh();
        match result {
            Ok(()) => {
                self.write_action(action);
                Ok(())
            }
            // The f64 value itself, not its f32 rounding: a finite f64 beyond f32's range is infinite in f32.
            Err(rejected) => {
                let value = rejected.output().and_then(|i| y.get(i).copied()).unwrap_or(f64::from(rejected.value));
                Err(Rejected { component: rejected.component, value })
            }
        }
    }
    fn missing_samples(&self) -> u64 {
        self.agent.missing_samples()
    }
    fn fault(&self) -> Option<Fault> {
        self.agent.fault().map(widen_fault)
    }
    fn reset(&mut self) {
        self.agent.reset();
        self.refresh();
    }
}

impl<A: Agent<f32>> Agent for Widened<A> {
    fn dimensions(&self) -> Dimensions {
        self.agent.dimensions()
    }
    fn observe(&mut self, y: &[f64]) {
        self.round(y);
        self.agent.observe(&self.sample);
        self.refresh();
    }
    fn observe_generalised(&mut self, y: &[f64], order: usize) {
        let y: Vec<f32> = y.iter().map(|&v| v as f32).collect();
        self.agent.observe_generalised(&y, order);
        self.refresh();
    }
    fn update(&mut self) {
        self.agent.update();
        self.refresh();
    }
    fn belief(&self) -> &[f64] {
        &self.belief
    }
    fn generalised_output(&self) -> &[f64] {
        &self.output
    }
    fn generalised_action(&self) -> &[f64] {
        &self.action
    }
    fn free_energy(&self) -> f64 {
        f64::from(self.agent.free_energy())
    }
    fn active_order(&self) -> usize {
        self.agent.active_order()
    }
    fn learning_rates(&self) -> LearningRates {
        let rates = self.agent.learning_rates();
        LearningRates { perception: f64::from(rates.perception), action: f64::from(rates.action) }
    }
    fn set_learning_rates(&mut self, rates: LearningRates) {
        self.agent
            .set_learning_rates(LearningRates { perception: rates.perception as f32, action: rates.action as f32 });
    }
    fn observe_missing(&mut self) {
        self.agent.observe_missing();
        self.refresh();
    }
    fn divergence_bound(&self) -> f64 {
        f64::from(self.agent.divergence_bound())
    }
    fn set_divergence_bound(&mut self, bound: f64) {
        self.agent.set_divergence_bound(bound as f32);
    }
}
