//! The interfaces of the loop: [`Controller`], which every controller
//! implements (the classical baselines too), and [`Agent`], which the agents
//! `activeinf!` generates and the run-time-parameter agent implement on top.
//!
//! # Bad and missing samples, faults
//!
//! A controller never lets a non-finite value into its state and never
//! returns a non-finite action. [`Controller::step`] treats a bad output
//! sample (NaN, ±∞, or for an agent any value beyond its divergence bound)
//! as missing, [`Controller::step_missing`] is a sample that did not arrive,
//! and [`Controller::try_step`] refuses a bad sample without touching the
//! state ([`Rejected`]). An agent whose own state stops being finite or
//! leaves its divergence bound ([`DEFAULT_DIVERGENCE_BOUND`]) holds its last
//! finite action and reports a [`Fault`] until [`Controller::reset`].

use crate::scalar::Scalar;

/// Gradient-descent learning rates of eq. 5.4 (`perception`, α_μ) and
/// eq. 5.5 (`action`, α_u).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearningRates<S = f64> {
    /// α_μ.
    pub perception: S,
    /// α_u.
    pub action: S,
}

/// Sizes of an agent's model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dimensions {
    /// Number of states n.
    pub states: usize,
    /// Number of outputs q.
    pub outputs: usize,
    /// Number of inputs l.
    pub inputs: usize,
    /// Embedding order p.
    pub order: usize,
    /// Number of output samples the stencil window holds.
    pub window_len: usize,
}

/// The bound an agent's belief, action and output samples must stay within
/// unless it is given another: far beyond any physical quantity in the
/// units of a model, far below the f64 overflow that products of the
/// window with `1/h^p` reach from samples near `f64::MAX`. `scalar: f32`
/// agents, whose range ends near 3.4e38, use the same bound rounded to f32
/// ([`Scalar::DEFAULT_DIVERGENCE_BOUND`]).
pub const DEFAULT_DIVERGENCE_BOUND: f64 = 1e12;

/// Which component of a sample [`Controller::try_step`] (or an observer's
/// `try_observe`) refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Component {
    /// Component `i` of the output sample `y` (0-based, `i < q`).
    Output(usize),
    /// Component `j` of the input sample `u` that a known-input observer
    /// reads with `y` (0-based, `j < l`).
    Input(usize),
}

impl core::fmt::Display for Component {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Component::Output(i) => write!(f, "output {i}"),
            Component::Input(j) => write!(f, "input {j}"),
        }
    }
}

/// A refused sample: [`Controller::try_step`] found the first bad
/// [`component`](Rejected::component) not finite (or, for an agent, beyond
/// its divergence bound) and left the controller's state as it was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rejected<S = f64> {
    /// The first bad component of the sample.
    pub component: Component,
    /// Its value.
    pub value: S,
}

impl<S> Rejected<S> {
    /// The index of the bad output component, `None` if the bad component
    /// is one of the input.
    pub fn output(&self) -> Option<usize> {
        match self.component {
            Component::Output(i) => Some(i),
            Component::Input(_) => None,
        }
    }

    /// The same refusal, naming component `j` of the input sample `u`
    /// instead of the output: for a check that ran over `u`.
    pub fn in_input(self) -> Self {
        let (Component::Output(j) | Component::Input(j)) = self.component;
        Rejected { component: Component::Input(j), ..self }
    }
}

impl<S: Scalar> core::fmt::Display for Rejected<S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} of the sample is {}, not a finite value within the divergence bound", self.component, self.value)
    }
}

impl<S: Scalar> core::error::Error for Rejected<S> {}

/// What went wrong with an agent's own state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// An entry of the belief or the generalised action is NaN or ±∞.
    NonFinite,
    /// Every entry is finite, but one is beyond the divergence bound: the
    /// loop diverges.
    Diverged,
}

/// The part of a state that a [`Fault`] was found in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// An agent's belief μ̃.
    Belief,
    /// An agent's generalised action ũ.
    Action,
    /// An observer's estimate.
    State,
}

impl Quantity {
    /// Its name in messages and reports: `"belief"`, `"action"` or `"state"`.
    pub const fn name(self) -> &'static str {
        match self {
            Quantity::Belief => "belief",
            Quantity::Action => "action",
            Quantity::State => "state",
        }
    }
}

impl core::fmt::Display for Quantity {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// A fault of an agent: its state failed the check after the update of
/// sample `sample` (counted from 0 since construction or the last
/// [`Controller::reset`]). The agent holds its last finite action from then on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault<S = f64> {
    /// What the check found.
    pub kind: FaultKind,
    /// The sample whose update failed.
    pub sample: u64,
    /// Where the first failing entry was.
    pub quantity: Quantity,
    /// Its value.
    pub value: S,
}

impl<S: Scalar> core::fmt::Display for Fault<S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let what = match self.kind {
            FaultKind::NonFinite => "the state stopped being finite",
            FaultKind::Diverged => "the state left the divergence bound",
        };
        // A controller holds its action; an observer, whose state is all it has, its estimate.
        let held = if self.quantity == Quantity::State { "estimate" } else { "action" };
        write!(
            f,
            "{what} at sample {} ({} = {}); the last finite {held} is held until reset",
            self.sample, self.quantity, self.value
        )
    }
}

impl<S: Scalar> core::error::Error for Fault<S> {}

/// The first entry of `values` that is not finite or exceeds `bound` in
/// magnitude, as the [`Component::Output`] of that index.
#[doc(hidden)]
pub fn first_outside<S: Scalar>(values: &[S], bound: S) -> Option<Rejected<S>> {
    let (i, &value) = values.iter().enumerate().find(|(_, v)| !within(**v, bound))?;
    Some(Rejected { component: Component::Output(i), value })
}

/// `|value| ≤ bound`: false for NaN and, for a finite bound, for ±∞.
#[inline(always)]
#[doc(hidden)]
pub fn within<S: Scalar>(value: S, bound: S) -> bool {
    value.abs() <= bound
}

/// Whether every entry of `values` is within `bound`, tested without
/// branches (one comparison per entry, combined with `&`).
#[inline(always)]
#[doc(hidden)]
pub fn all_within<S: Scalar>(values: &[S], bound: S) -> bool {
    values.iter().fold(true, |ok, &v| ok & within(v, bound))
}

/// The bookkeeping an agent keeps for bad samples and faults: how many
/// samples it has updated with and how many were missing, its divergence
/// bound and its fault, if any.
#[derive(Debug, Clone, Copy, PartialEq)]
#[doc(hidden)]
pub struct FaultMonitor<S = f64> {
    samples: u64,
    missing: u64,
    bound: S,
    fault: Option<Fault<S>>,
}

impl<S: Scalar> FaultMonitor<S> {
    /// A monitor with divergence bound [`DEFAULT_DIVERGENCE_BOUND`].
    pub const NEW: Self = FaultMonitor { samples: 0, missing: 0, bound: S::DEFAULT_DIVERGENCE_BOUND, fault: None };

    /// The divergence bound.
    #[inline(always)]
    pub fn bound(&self) -> S {
        self.bound
    }

    /// Changes the divergence bound. A bound that is NaN or not positive
    /// would fault every sample, so it is replaced by the default.
    pub fn set_bound(&mut self, bound: S) {
        self.bound = if bound > S::ZERO { bound } else { S::DEFAULT_DIVERGENCE_BOUND };
    }

    /// The fault, if the agent holds its action.
    #[inline(always)]
    pub fn fault(&self) -> Option<Fault<S>> {
        self.fault
    }

    /// Samples that were missing or bad and replaced by the agent's prediction.
    pub fn missing_samples(&self) -> u64 {
        self.missing
    }

    /// Counts a missing sample.
    #[inline]
    pub fn count_missing(&mut self) {
        self.missing = self.missing.wrapping_add(1);
    }

    /// Counts an update.
    #[inline(always)]
    pub fn count_sample(&mut self) {
        self.samples = self.samples.wrapping_add(1);
    }

    /// Records the fault of a state (named parts `values`, e.g. the belief
    /// and the action) that failed the check at the current sample.
    #[cold]
    pub fn trip(&mut self, values: &[(Quantity, &[S])]) {
        let bound = self.bound;
        let first = values
            .iter()
            .find_map(|&(quantity, part)| part.iter().find(|v| !within(**v, bound)).map(|&value| (quantity, value)));
        let finite = values.iter().all(|(_, part)| part.iter().all(|v| v.is_finite()));
        let kind = if finite { FaultKind::Diverged } else { FaultKind::NonFinite };
        let (quantity, value) = first.unwrap_or((Quantity::Belief, S::NAN));
        self.fault = Some(Fault { kind, sample: self.samples, quantity, value });
    }

    /// A fresh agent's monitor with the same bound.
    pub fn reset(&mut self) {
        *self = FaultMonitor { bound: self.bound, ..Self::NEW };
    }
}

/// A discrete-time controller driven one sample at a time: what every
/// controller has, an Active Inference [`Agent`] or a classical one.
///
/// A bad sample (one with a non-finite component) given to
/// [`step`](Controller::step) is treated as missing, as by
/// [`step_missing`](Controller::step_missing): no non-finite value gets into
/// the state and no non-finite action comes out.
///
/// `S` is the [`Scalar`] it computes in: `f64` (the default) for every
/// controller but the agents `activeinf!` generates with `scalar: f32`,
/// which implement `Controller<f32>` and `Agent<f32>`; the simulator runs
/// those through `activeinf_sim::single_precision::Widened`.
pub trait Controller<S: Scalar = f64> {
    /// Number of outputs q it reads per sample.
    fn outputs(&self) -> usize;
    /// Number of inputs l it drives.
    fn inputs(&self) -> usize;
    /// One sample period: reads the output sample `y` (length q) and writes
    /// the action `u` (length l) to apply until the next sample.
    fn step(&mut self, y: &[S], action: &mut [S]);
    /// One sample period without an output sample (it did not arrive): the
    /// controller runs on its own prediction of it.
    fn step_missing(&mut self, action: &mut [S]);
    /// [`step`](Controller::step) if every component of `y` is good;
    /// otherwise the state is left untouched, `action` is not written and
    /// the error says which output was bad.
    fn try_step(&mut self, y: &[S], action: &mut [S]) -> Result<(), Rejected<S>> {
        match first_outside(y, S::MAX) {
            Some(rejected) => Err(rejected),
            None => {
                self.step(y, action);
                Ok(())
            }
        }
    }
    /// Samples [`step`](Controller::step) found bad and
    /// [`step_missing`](Controller::step_missing) calls, since construction
    /// or the last [`reset`](Controller::reset).
    fn missing_samples(&self) -> u64;
    /// The fault, if the controller holds its action; `None` for a
    /// controller without a divergence check.
    fn fault(&self) -> Option<Fault<S>> {
        None
    }
    /// Back to the state of a freshly made controller with the same
    /// settings (reference, rates, gains, divergence bound); clears a fault.
    fn reset(&mut self);
}

/// An Active Inference agent in generalised coordinates, driven one sample
/// at a time (the on-line scenario of thesis §5.4, listing B.9 with `gp = 0`).
///
/// One sample period is [`observe`](Agent::observe) (push `y_k` into the
/// window and form the generalised output ỹ) followed by
/// [`update`](Agent::update) (one forward-Euler step of eq. 5.4 and 5.5, or
/// with `integrator: exponential` their exact flow over the sample);
/// its [`Controller::step`] is the two together. Between the
/// two, [`free_energy`](Agent::free_energy) is the thesis's
/// `F(μ̃_k, ỹ_k)`. While the window fills, the agent runs at the highest
/// embedding order the samples so far support; higher orders of μ̃ and ũ keep
/// their values until then.
///
/// Slices are laid out derivative-major: entry `d·n + i` of the belief is
/// `μ_i^(d)`.
pub trait Agent<S: Scalar = f64>: Controller<S> {
    /// Sizes of the model.
    fn dimensions(&self) -> Dimensions;
    /// Pushes the output sample `y` (length q) and forms ỹ. A component
    /// that is not finite, beyond the divergence bound or absent (`y`
    /// shorter than q) is replaced by the agent's prediction, and the sample
    /// counts as missing.
    fn observe(&mut self, y: &[S]);
    /// Takes ỹ directly (length `q(p+1)`, entries above `order` zero) and
    /// runs the next [`update`](Agent::update) at embedding order `order`
    /// (clamped to p): the generalised-plant scenarios of thesis §5.5, where
    /// the plant itself delivers generalised output. Bypasses the window.
    /// An agent holds tables only for the orders its window passes through
    /// (`TABLE_ORDERS` of a generated agent), and an `order` without one runs
    /// at the next lower order that has one, reading ỹ only up to it. For a
    /// least-squares fit those orders are 0 and p, so every `order` below p
    /// runs at 0.
    fn observe_generalised(&mut self, y: &[S], order: usize);
    /// One step of perception and action with the ỹ of the last
    /// [`observe`](Agent::observe): forward Euler, or the exact flow with ỹ
    /// held (`integrator: exponential`).
    fn update(&mut self);
    /// The belief μ̃, length `n(p+1)`.
    fn belief(&self) -> &[S];
    /// The generalised output ỹ of the last observation, length `q(p+1)`.
    fn generalised_output(&self) -> &[S];
    /// The generalised action ũ, length `l(p+1)`; its first `l` entries are
    /// what the plant receives.
    fn generalised_action(&self) -> &[S];
    /// Free energy (eq. 5.3) of the current belief and the last ỹ, at the
    /// active embedding order.
    fn free_energy(&self) -> S;
    /// The embedding order in use: it grows while the window fills.
    fn active_order(&self) -> usize;
    /// The learning rates in use.
    fn learning_rates(&self) -> LearningRates<S>;
    /// Changes the learning rates from the next update on.
    fn set_learning_rates(&mut self, rates: LearningRates<S>);
    /// Pushes the agent's own prediction of the output sample, `C μ̃⁽⁰⁾`
    /// (plus `D ũ⁽⁰⁾` with a feedthrough), and forms ỹ: the
    /// [`observe`](Agent::observe) of a sample that did not arrive.
    fn observe_missing(&mut self);
    /// The bound that output samples, belief and action must stay within
    /// ([`DEFAULT_DIVERGENCE_BOUND`] unless changed).
    fn divergence_bound(&self) -> S;
    /// Changes the divergence bound (a bound that is NaN or not positive
    /// means the default).
    fn set_divergence_bound(&mut self, bound: S);
}

/// A state observer driven one sample at a time: perception without
/// action (the D-step of DEM for linear systems). `activeinf!` generates one
/// with `role: observer`; the run-time observer of `activeinf-sim`
/// implements it too.
///
/// This trait holds what every observer has: its sizes, its estimate, the
/// missing-sample count, the fault and the reset. How it is driven depends
/// on its input, and so is a trait of its own: a [`KnownInputObserver`]
/// reads the measured input `u` with every output sample (`input: known`),
/// a [`HiddenCauseObserver`] estimates the input as a hidden cause ṽ with
/// the state (`input: unknown`) and reads the outputs alone.
///
/// A bad sample (NaN, ±∞ or beyond the observer's divergence bound) is
/// treated as missing, as by `observe_missing`: no non-finite value gets
/// into the estimate. An observer whose estimate fails its check keeps the
/// last estimate that passed and reports a [`Fault`] until
/// [`reset`](Observer::reset).
///
/// Slices are laid out derivative-major: entry `k·n + i` of the generalised
/// state is `x_i^(k)`.
pub trait Observer<S: Scalar = f64> {
    /// Number of outputs q it reads per sample.
    fn outputs(&self) -> usize;
    /// Number of inputs l of the plant.
    fn inputs(&self) -> usize;
    /// The state estimate x̂, length n.
    fn state(&self) -> &[S];
    /// The generalised state estimate x̃, length `n(p+1)`.
    fn generalised_state(&self) -> &[S];
    /// Samples that were missing or bad, since construction or the last
    /// [`reset`](Observer::reset).
    fn missing_samples(&self) -> u64;
    /// The fault, if the observer keeps its last estimate that passed.
    fn fault(&self) -> Option<Fault<S>>;
    /// Back to a freshly made observer with the same settings.
    fn reset(&mut self);
}

/// An [`Observer`] of a plant whose input is measured (`input: known`): every
/// sample period brings the output sample and the input applied over it,
/// embedded to order d by the same stencils as the output.
pub trait KnownInputObserver<S: Scalar = f64>: Observer<S> {
    /// One sample period: the output sample `y` (length q; absent
    /// components count as missing) and the input `u` (length l) applied
    /// over it.
    fn observe(&mut self, y: &[S], u: &[S]);
    /// One sample period whose output sample did not arrive; `u` is the
    /// input applied over it.
    fn observe_missing(&mut self, u: &[S]);
    /// The generalised input ũ formed from the measured samples, length
    /// `l(d+1)`.
    fn generalised_input(&self) -> &[S];
}

/// An [`Observer`] of a plant whose input is not measured (`input:
/// unknown`): the input is a hidden cause ṽ, estimated with the state under
/// its prior, and every sample period brings the output sample alone.
pub trait HiddenCauseObserver<S: Scalar = f64>: Observer<S> {
    /// One sample period: the output sample `y` (length q; absent
    /// components count as missing).
    fn observe(&mut self, y: &[S]);
    /// One sample period whose output sample did not arrive.
    fn observe_missing(&mut self);
    /// The input estimate v̂ = ṽ⁽⁰⁾, length l.
    fn input(&self) -> &[S];
    /// The generalised input estimate ṽ, length `l(d+1)`.
    fn generalised_input(&self) -> &[S];
}

/// The [`Controller::step`] of an agent: [`observe`](Agent::observe) then
/// [`update`](Agent::update), and write the action `u = ũ[0..l]` to apply
/// until the next sample.
#[doc(hidden)]
pub fn step<S: Scalar, A: Agent<S> + ?Sized>(agent: &mut A, y: &[S], action: &mut [S]) {
    agent.observe(y);
    agent.update();
    write_action(agent, action);
}

/// The [`Controller::step_missing`] of an agent:
/// [`observe_missing`](Agent::observe_missing) then [`update`](Agent::update),
/// and write the action.
#[doc(hidden)]
pub fn step_missing<S: Scalar, A: Agent<S> + ?Sized>(agent: &mut A, action: &mut [S]) {
    agent.observe_missing();
    agent.update();
    write_action(agent, action);
}

/// The [`Controller::try_step`] of an agent: refuses a sample with a
/// component beyond the agent's divergence bound (or not finite).
#[doc(hidden)]
pub fn try_step<S: Scalar, A: Agent<S> + ?Sized>(agent: &mut A, y: &[S], action: &mut [S]) -> Result<(), Rejected<S>> {
    match first_outside(y, agent.divergence_bound()) {
        Some(rejected) => Err(rejected),
        None => {
            step(agent, y, action);
            Ok(())
        }
    }
}

fn write_action<S: Scalar, A: Agent<S> + ?Sized>(agent: &A, action: &mut [S]) {
    for (slot, u) in action.iter_mut().zip(agent.generalised_action()).take(agent.dimensions().inputs) {
        *slot = *u;
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    fn describe(error: &dyn core::error::Error) -> std::string::String {
        assert!(error.source().is_none(), "a refusal or a fault has no cause below it");
        error.to_string()
    }

    #[test]
    fn a_fault_names_its_quantity_in_words() {
        let mut monitor = FaultMonitor::<f64>::NEW;
        monitor.count_sample();
        monitor.trip(&[(Quantity::Belief, &[0.5, 1.0]), (Quantity::Action, &[2e12])]);
        let fault = monitor.fault().unwrap();
        assert_eq!(
            (fault.kind, fault.sample, fault.quantity, fault.value),
            (FaultKind::Diverged, 1, Quantity::Action, 2e12)
        );
        assert_eq!(
            describe(&fault),
            "the state left the divergence bound at sample 1 (action = 2000000000000); \
             the last finite action is held until reset"
        );
        monitor.trip(&[(Quantity::State, &[f64::NAN])]);
        let fault = monitor.fault().unwrap();
        assert_eq!((fault.kind, fault.quantity.name()), (FaultKind::NonFinite, "state"));
        assert!(
            describe(&fault).ends_with("(state = NaN); the last finite estimate is held until reset"),
            "{}",
            describe(&fault)
        );
        assert_eq!(Quantity::Belief.to_string(), "belief");
    }

    #[test]
    fn a_refusal_says_which_component_of_which_sample() {
        let rejected = first_outside(&[0.0, f64::INFINITY], 1.0).unwrap();
        assert_eq!((rejected.component, rejected.output()), (Component::Output(1), Some(1)));
        assert_eq!(
            describe(&rejected),
            "output 1 of the sample is inf, not a finite value within the divergence bound"
        );
        let input = first_outside(&[3.0f32], 1.0).unwrap().in_input();
        assert_eq!((input.component, input.output()), (Component::Input(0), None));
        assert_eq!(describe(&input), "input 0 of the sample is 3, not a finite value within the divergence bound");
    }
}
