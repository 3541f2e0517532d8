//! The interfaces of the loop: [`Controller`], which every controller
//! implements (the classical baselines too), and [`Agent`], which the agents
//! `activeinf!` generates and the run-time-parameter agent implement on top.

/// Gradient-descent learning rates of eq. 5.4 (`perception`, α_μ) and
/// eq. 5.5 (`action`, α_u).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearningRates {
    /// α_μ.
    pub perception: f64,
    /// α_u.
    pub action: f64,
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

/// A discrete-time controller driven one sample at a time: what every
/// controller has, an Active Inference [`Agent`] or a classical one.
pub trait Controller {
    /// Number of outputs q it reads per sample.
    fn outputs(&self) -> usize;
    /// Number of inputs l it drives.
    fn inputs(&self) -> usize;
    /// One sample period: reads the output sample `y` (length q) and writes
    /// the action `u` (length l) to apply until the next sample.
    fn step(&mut self, y: &[f64], action: &mut [f64]);
}

/// An Active Inference agent in generalised coordinates, driven one sample
/// at a time (the on-line scenario of thesis §5.4, listing B.9 with `gp = 0`).
///
/// One sample period is [`observe`](Agent::observe) (push `y_k` into the
/// window and form the generalised output ỹ) followed by
/// [`update`](Agent::update) (one forward-Euler step of eq. 5.4 and 5.5, or
/// with `integrator: exponential` their exact flow over the sample);
/// its [`Controller::step`] is the two together ([`step`]). Between the
/// two, [`free_energy`](Agent::free_energy) is the thesis's
/// `F(μ̃_k, ỹ_k)`. While the window fills, the agent runs at the highest
/// embedding order the samples so far support; higher orders of μ̃ and ũ keep
/// their values until then.
///
/// Slices are laid out derivative-major: entry `d·n + i` of the belief is
/// `μ_i^(d)`.
pub trait Agent: Controller {
    /// Sizes of the model.
    fn dimensions(&self) -> Dimensions;
    /// Pushes the output sample `y` (length q) and forms ỹ.
    fn observe(&mut self, y: &[f64]);
    /// Takes ỹ directly (length `q(p+1)`, entries above `order` zero) and
    /// runs the next [`update`](Agent::update) at embedding order `order`
    /// (clamped to p): the generalised-plant scenarios of thesis §5.5, where
    /// the plant itself delivers generalised output. Bypasses the window.
    fn observe_generalised(&mut self, y: &[f64], order: usize);
    /// One step of perception and action with the ỹ of the last
    /// [`observe`](Agent::observe): forward Euler, or the exact flow with ỹ
    /// held (`integrator: exponential`).
    fn update(&mut self);
    /// The belief μ̃, length `n(p+1)`.
    fn belief(&self) -> &[f64];
    /// The generalised output ỹ of the last observation, length `q(p+1)`.
    fn generalised_output(&self) -> &[f64];
    /// The generalised action ũ, length `l(p+1)`; its first `l` entries are
    /// what the plant receives.
    fn generalised_action(&self) -> &[f64];
    /// Free energy (eq. 5.3) of the current belief and the last ỹ, at the
    /// active embedding order.
    fn free_energy(&self) -> f64;
    /// The embedding order in use: it grows while the window fills.
    fn active_order(&self) -> usize;
    /// The learning rates in use.
    fn learning_rates(&self) -> LearningRates;
    /// Changes the learning rates from the next update on.
    fn set_learning_rates(&mut self, rates: LearningRates);
}

/// The [`Controller::step`] of an agent: [`observe`](Agent::observe) then
/// [`update`](Agent::update), and write the action `u = ũ[0..l]` to apply
/// until the next sample.
pub fn step<A: Agent + ?Sized>(agent: &mut A, y: &[f64], action: &mut [f64]) {
    agent.observe(y);
    agent.update();
    let l = agent.dimensions().inputs;
    action[..l].copy_from_slice(&agent.generalised_action()[..l]);
}
