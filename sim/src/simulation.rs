//! The simulation scenarios of listing B.8/B.9 (`gp` 0–3), run with any
//! [`Agent`]: the macro-generated one or the run-time one; and the on-line
//! scenario run with any [`Controller`] ([`run_controller`]), for the
//! classical baselines.
//!
//! Per sample `k` (listing B.9): the plant emits `y_k = C x_k + z_k` with the
//! action `u_k` it holds; it advances `x_{k+1} = x_k + h (A x_k + B u_k + w_k)`;
//! the agent observes and updates, giving `u_{k+1}`. What is recorded at `k`
//! is `x_k`, `μ̃_k`, `ũ_k`, `ỹ_k`, the noise, and `F(μ̃_k, ỹ_k)`.

use activeinf_exact::spec::PlantIntegration;
use std::vec::Vec;

use crate::faults::{SampleFault, SampleFaults};
use crate::noise::NoiseSignal;
use crate::plant::{LtiPlant, PlantError};
use activeinf_exact::stencil::{DifferenceMatrix, Stencil};
use activeinf_exact::{to_f64, Rational};
use activeinf_runtime::agent::{Agent, Controller};
use activeinf_runtime::sparse::active_order;

/// How the agent gets its generalised output (listing B.8's `gp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    /// `gp = 0`: the plant is not generalised; the agent differentiates its
    /// output samples on-line by backward differences, with the embedding
    /// order growing while its window fills (thesis §5.4).
    Online,
    /// `gp = 1`: a generalised plant (eq. 5.8) driven by generalised noise
    /// from finite differences of a noise signal with enough extra samples
    /// that every order is available from the start (thesis §5.5).
    GeneralisedPlant(Stencil),
    /// `gp = 2`: as `gp = 1` with backward differences but no extra samples:
    /// the higher orders of the noise are zero for the first samples.
    GeneralisedPlantLimited,
    /// `gp = 3`: as `gp = 2`, and the embedding order grows as the noise
    /// derivatives become available, like `gp = 0`.
    GeneralisedPlantGrowing,
}

impl Scenario {
    /// The scenario for listing B.8's integer `gp`; `stencil` matters for `gp = 1` only.
    pub fn from_gp(gp: u8, stencil: Stencil) -> Option<Scenario> {
        match gp {
            0 => Some(Scenario::Online),
            1 => Some(Scenario::GeneralisedPlant(stencil)),
            2 => Some(Scenario::GeneralisedPlantLimited),
            3 => Some(Scenario::GeneralisedPlantGrowing),
            _ => None,
        }
    }

    /// Listing B.8's `gp`.
    pub fn gp(self) -> u8 {
        match self {
            Scenario::Online => 0,
            Scenario::GeneralisedPlant(_) => 1,
            Scenario::GeneralisedPlantLimited => 2,
            Scenario::GeneralisedPlantGrowing => 3,
        }
    }

    /// Noise samples a run of `steps` samples needs: `gp = 1` reads a window
    /// of future samples at the last step.
    pub fn noise_samples(self, steps: usize, order: usize, accuracy: usize) -> usize {
        match self {
            Scenario::GeneralisedPlant(stencil) => {
                steps + DifferenceMatrix::new(stencil, order, accuracy).window_len() - 1
            }
            _ => steps,
        }
    }
}

/// How the plant receives the generalised action between two samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ActionDelivery {
    /// `u = ũ⁽⁰⁾` held for the period, as in the thesis (§5.4): the higher
    /// orders of ũ never reach the plant.
    #[default]
    ZeroOrder,
    /// The Taylor expansion `u(t+τ) = Σ_k ũ⁽ᵏ⁾ τ^k/k!` over the period, so the
    /// forward-Euler plant receives its mean `Σ_k ũ⁽ᵏ⁾ h^k/(k+1)!` (the
    /// thesis's "input incompatibility", §5.4).
    Taylor,
}

impl ActionDelivery {
    /// The name used in configuration files: `zero_order` or `taylor`.
    pub fn name(self) -> &'static str {
        match self {
            ActionDelivery::ZeroOrder => "zero_order",
            ActionDelivery::Taylor => "taylor",
        }
    }

    /// Parses [`ActionDelivery::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "zero_order" => Some(ActionDelivery::ZeroOrder),
            "taylor" => Some(ActionDelivery::Taylor),
            _ => None,
        }
    }

    /// The exact weight of `ũ⁽ᵏ⁾`, `k = 0..=order`, in the input a
    /// forward-Euler plant integrates over one period `h`: `[1, 0, …]` held,
    /// `h^k/(k+1)!` (the mean of the Taylor expansion over the period).
    pub fn period_weights(self, order: usize, h: &Rational) -> Vec<Rational> {
        let mut weights = std::vec![Rational::from_integer(1.into())];
        for k in 1..=order {
            weights.push(match self {
                ActionDelivery::ZeroOrder => Rational::from_integer(0.into()),
                ActionDelivery::Taylor => &weights[k - 1] * h / Rational::from_integer(((k + 1) as i64).into()),
            });
        }
        weights
    }
}

/// A run's settings beyond the agent and the plant.
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// The scenario.
    pub scenario: Scenario,
    /// Number of samples N (listing B.9: `T/dt + 1`).
    pub steps: usize,
    /// Sample time h, exact (the generalised noise of `gp = 1..3` uses it).
    pub sample_time: Rational,
    /// Accuracy order of the noise differentiation in `gp = 1..3`.
    pub accuracy: usize,
    /// A run stops when any state, belief or action entry is not finite or
    /// exceeds this magnitude.
    pub divergence_bound: f64,
    /// How the plant receives ũ between samples (on-line scenario only; the
    /// generalised plants of `gp = 1..3` take every order of ũ anyway).
    pub action_delivery: ActionDelivery,
    /// Dropped, NaN and outlier samples of the measured output on its way
    /// to the agent (on-line scenario only); the trajectory records the
    /// true output.
    pub faults: SampleFaults,
    /// The actuator's saturation `[min, max]` per input, if any (on-line
    /// scenario only): the plant receives the controller's input clamped
    /// into it, whether or not the controller knows the limits.
    pub input_limits: Option<[Vec<f64>; 2]>,
}

/// A set point and the sample from which it is in force: an entry of a
/// set-point schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct SetPointChange {
    /// The first sample index `k` (time `k·h`) with this set point.
    pub step: usize,
    /// The set point, one value per state.
    pub set_point: Vec<f64>,
}

/// The set point in force at sample `k`: the last change at or before `k`
/// (`changes` sorted by step), or `initial`.
pub fn set_point_at<'a>(initial: &'a [f64], changes: &'a [SetPointChange], k: usize) -> &'a [f64] {
    changes.iter().take_while(|c| c.step <= k).last().map_or(initial, |c| &c.set_point)
}

/// An agent whose set point can change during a run: what a set-point
/// schedule needs beyond [`Agent`].
pub trait Retarget: Agent {
    /// Changes the reference to `[set_point, 0, …]`.
    fn set_set_point(&mut self, set_point: &[f64]);
}

impl Retarget for crate::runtime_agent::RuntimeAgent {
    fn set_set_point(&mut self, set_point: &[f64]) {
        crate::runtime_agent::RuntimeAgent::set_set_point(self, set_point);
    }
}

/// `u` clamped into the saturation `limits`, if any.
fn saturate(u: &mut [f64], limits: Option<&[Vec<f64>; 2]>) {
    if let Some([min, max]) = limits {
        for ((u, lo), hi) in u.iter_mut().zip(min).zip(max) {
            *u = u.clamp(*lo, *hi);
        }
    }
}

/// Default [`RunSettings::divergence_bound`]: far beyond any physically
/// meaningful value of the thesis's models, far below f64 overflow.
pub const DEFAULT_DIVERGENCE_BOUND: f64 = 1e6;

/// Where and why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// The sample index at which a value left the bound.
    pub step: usize,
    /// Its time `step · h`.
    pub time: f64,
    /// Which quantity: `"state"`, `"belief"` or `"action"`.
    pub quantity: &'static str,
    /// The offending value.
    pub value: f64,
}

/// Recorded signals, one row per sample, each row a flat slice.
#[derive(Debug, Clone, Default)]
pub struct Series {
    width: usize,
    data: Vec<f64>,
}

impl Series {
    /// Room for `rows` rows is reserved up front when it can be, so that
    /// recording never copies; a run that cannot reserve grows as it goes.
    fn new(width: usize, rows: usize) -> Self {
        let mut data = Vec::new();
        let _ = rows.checked_mul(width).map(|len| data.try_reserve_exact(len));
        Series { width, data }
    }
    fn push(&mut self, row: &[f64]) {
        self.data.extend_from_slice(&row[..self.width]);
    }
    /// Entries per row.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.width).unwrap_or(0)
    }
    /// True if nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Row `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        &self.data[k * self.width..(k + 1) * self.width]
    }
    /// Column `i` over all rows.
    pub fn column(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        self.data.iter().skip(i).step_by(self.width.max(1)).copied()
    }
}

/// A simulated run.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// The scenario.
    pub scenario: Scenario,
    /// Sample time h.
    pub dt: f64,
    /// States n, outputs q, inputs l, embedding order p.
    pub dims: (usize, usize, usize, usize),
    /// Plant state: `x` (n) for `gp = 0`, the generalised `x̃` (n(p+1)) otherwise.
    pub state: Series,
    /// Belief μ̃ (n(p+1)).
    pub belief: Series,
    /// Generalised action ũ (l(p+1)).
    pub action: Series,
    /// Generalised output ỹ (q(p+1)).
    pub output: Series,
    /// Process noise as applied: `w` (n) or `w̃` (n(p+1)).
    pub process_noise: Series,
    /// Observation noise as applied: `z` (q) or `z̃` (q(p+1)).
    pub observation_noise: Series,
    /// Free energy `F(μ̃_k, ỹ_k)`.
    pub free_energy: Vec<f64>,
    /// Set if the run stopped early.
    pub divergence: Option<Divergence>,
}

/// Why a run could not start.
#[derive(Debug)]
pub enum SimulationError {
    /// Plant and agent disagree on a dimension, or a vector is too short.
    Plant(PlantError),
    /// Noise has the wrong number of channels or too few samples.
    Noise(std::string::String),
    /// The settings do not fit the scenario.
    Settings(std::string::String),
}

impl core::fmt::Display for SimulationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SimulationError::Plant(e) => write!(f, "{e}"),
            SimulationError::Noise(e) | SimulationError::Settings(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for SimulationError {}

impl From<PlantError> for SimulationError {
    fn from(e: PlantError) -> Self {
        SimulationError::Plant(e)
    }
}

/// Runs a scenario. `plant` holds the initial state x₀ (zeroth order for the
/// generalised scenarios); the agent's initial belief and action are its own.
/// With [`RunSettings::input_limits`] (on-line scenario) the plant receives
/// the agent's input clamped into them; what is recorded is the agent's own
/// ũ, which an agent without the same limits may drive past them.
pub fn run(
    agent: &mut dyn Agent,
    plant: &LtiPlant,
    process: &NoiseSignal,
    observation: &NoiseSignal,
    settings: &RunSettings,
) -> Result<Trajectory, SimulationError> {
    run_with(agent, plant, process, observation, settings, |_, _| {})
}

/// [`run`] with a set-point schedule: at the start of sample `k` (before the
/// agent observes `y_k`) the agent's set point becomes that of each change
/// with `step == k`.
pub fn run_scheduled(
    agent: &mut dyn Retarget,
    plant: &LtiPlant,
    process: &NoiseSignal,
    observation: &NoiseSignal,
    settings: &RunSettings,
    schedule: &[SetPointChange],
) -> Result<Trajectory, SimulationError> {
    let n = agent.dimensions().states;
    if let Some(change) = schedule.iter().find(|c| c.set_point.len() != n) {
        return Err(SimulationError::Settings(std::format!(
            "the set point from sample {} has {} values; the agent has {n} states",
            change.step,
            change.set_point.len()
        )));
    }
    run_with(agent, plant, process, observation, settings, |k, agent| {
        for change in schedule.iter().filter(|c| c.step == k) {
            agent.set_set_point(&change.set_point);
        }
    })
}

/// [`run`], calling `before_sample(k, agent)` at the start of every sample.
fn run_with<A: Agent + ?Sized>(
    agent: &mut A,
    plant: &LtiPlant,
    process: &NoiseSignal,
    observation: &NoiseSignal,
    settings: &RunSettings,
    before_sample: impl FnMut(usize, &mut A),
) -> Result<Trajectory, SimulationError> {
    let dims = agent.dimensions();
    let (n, q, l, p) = (dims.states, dims.outputs, dims.inputs, dims.order);
    if plant.states() != n || plant.outputs() != q || plant.inputs() != l {
        return Err(SimulationError::Noise(std::format!(
            "the plant has {} states, {} outputs and {} inputs but the agent expects {n}, {q} and {l}",
            plant.states(),
            plant.outputs(),
            plant.inputs()
        )));
    }
    if settings.action_delivery != ActionDelivery::ZeroOrder && settings.scenario != Scenario::Online {
        return Err(SimulationError::Settings(std::format!(
            "action delivery `{}` is for the on-line scenario (gp = 0); the generalised plant of gp = {} already \
             takes every order of ũ",
            settings.action_delivery.name(),
            settings.scenario.gp()
        )));
    }
    if plant.integration() != PlantIntegration::Euler && settings.scenario != Scenario::Online {
        return Err(SimulationError::Settings(std::format!(
            "plant integration `{}` is for the on-line scenario (gp = 0); the generalised plant of gp = {} is \
             eq. 5.8's forward-Euler recursion per order",
            plant.integration().name(),
            settings.scenario.gp()
        )));
    }
    if plant.integration() != PlantIntegration::Euler && settings.action_delivery != ActionDelivery::ZeroOrder {
        return Err(SimulationError::Settings(std::format!(
            "plant integration `{}` holds ũ⁽⁰⁾ over the sample; action delivery `{}` needs the Euler plant",
            plant.integration().name(),
            settings.action_delivery.name()
        )));
    }
    check_limits(settings, l)?;
    if !settings.faults.is_empty() && settings.scenario != Scenario::Online {
        return Err(SimulationError::Settings(std::format!(
            "sample faults apply to the measured output of the on-line scenario (gp = 0), not gp = {}",
            settings.scenario.gp()
        )));
    }
    let needed = settings.scenario.noise_samples(settings.steps, p, settings.accuracy);
    check_noise(process, observation, (n, q), needed)?;
    let dt = to_f64(&settings.sample_time);
    match settings.scenario {
        Scenario::Online => Ok(run_online(agent, plant.clone(), process, observation, settings, dt, before_sample)),
        scenario => {
            let w = generalise(process, scenario, p, settings, needed);
            let z = generalise(observation, scenario, p, settings, needed);
            Ok(run_generalised(agent, plant, &w, &z, settings, dt, before_sample))
        }
    }
}

/// Runs a controller in the on-line scenario (`gp = 0`) with the timing of
/// [`run`]: per sample the plant emits `y_k` with the `u_k` it holds, the
/// controller's [`step`](Controller::step) reads `y_k` and gives `u_{k+1}`,
/// and the plant advances with `u_k`. The plant holds `u = 0` until the
/// first step. With [`RunSettings::input_limits`] the plant receives each
/// `u` clamped into them, and that is what is recorded. What is recorded at `k` is `x_k`, `u_k`, `y_k` (as the
/// output) and the noise; a controller has no belief or free energy, so
/// those stay empty. A run stops early once the state, the output or the
/// action leaves the divergence bound.
pub fn run_controller(
    controller: &mut dyn Controller,
    plant: &LtiPlant,
    process: &NoiseSignal,
    observation: &NoiseSignal,
    settings: &RunSettings,
) -> Result<Trajectory, SimulationError> {
    let (n, q, l) = (plant.states(), controller.outputs(), controller.inputs());
    if plant.outputs() != q || plant.inputs() != l {
        return Err(SimulationError::Noise(std::format!(
            "the plant has {} outputs and {} inputs but the controller expects {q} and {l}",
            plant.outputs(),
            plant.inputs()
        )));
    }
    if settings.scenario != Scenario::Online {
        return Err(SimulationError::Settings(std::format!(
            "a controller runs in the on-line scenario (gp = 0) only, not gp = {}",
            settings.scenario.gp()
        )));
    }
    check_limits(settings, l)?;
    check_noise(process, observation, (n, q), settings.steps)?;
    let dt = to_f64(&settings.sample_time);
    let mut plant = plant.clone();
    let mut t = empty_trajectory(settings.scenario, settings.steps, dt, (n, q, l, 0), n, (n, q));
    let (mut y, mut u, mut next) = (std::vec![0.0; q], std::vec![0.0; l], std::vec![0.0; l]);
    saturate(&mut u, settings.input_limits.as_ref());
    let faults = settings.faults.schedule(settings.steps, dt);
    let mut measured = std::vec![0.0; q];
    for (k, &fault) in faults.iter().enumerate() {
        let (w, z) = (process.sample(k), observation.sample(k));
        plant.output_into(&u, z, &mut y).expect("dimensions were checked");
        match measure(fault, &y, &mut measured) {
            Some(y) => controller.step(y, &mut next),
            None => controller.step_missing(&mut next),
        }
        t.state.push(plant.state());
        t.action.push(&u);
        t.output.push(&y);
        t.process_noise.push(w);
        t.observation_noise.push(z);
        if k + 1 == settings.steps {
            break;
        }
        plant.advance(&u, w, dt).expect("dimensions were checked");
        u.copy_from_slice(&next);
        saturate(&mut u, settings.input_limits.as_ref());
        if let Some(div) =
            outside(k + 1, dt, settings.divergence_bound, &[("state", plant.state()), ("output", &y), ("action", &u)])
        {
            t.divergence = Some(div);
            break;
        }
    }
    Ok(t)
}

/// Saturation is for the on-line scenario, with one `[min, max]` per input.
fn check_limits(settings: &RunSettings, inputs: usize) -> Result<(), SimulationError> {
    let Some([min, max]) = &settings.input_limits else { return Ok(()) };
    if settings.scenario != Scenario::Online {
        return Err(SimulationError::Settings(std::format!(
            "input limits are for the on-line scenario (gp = 0); the generalised plant of gp = {} takes every \
             order of ũ",
            settings.scenario.gp()
        )));
    }
    if min.len() != inputs
        || max.len() != inputs
        || min.iter().zip(max).any(|(lo, hi)| matches!(lo.partial_cmp(hi), None | Some(core::cmp::Ordering::Greater)))
    {
        return Err(SimulationError::Settings(std::format!(
            "the input limits need one min ≤ max per input ({inputs}); got {} min and {} max",
            min.len(),
            max.len()
        )));
    }
    Ok(())
}

/// The process noise has one channel per state, the observation noise one
/// per output, and both at least `needed` samples.
fn check_noise(
    process: &NoiseSignal,
    observation: &NoiseSignal,
    (states, outputs): (usize, usize),
    needed: usize,
) -> Result<(), SimulationError> {
    for (signal, channels, name) in [(process, states, "process"), (observation, outputs, "observation")] {
        if signal.channels() != channels || signal.len() < needed {
            return Err(SimulationError::Noise(std::format!(
                "the {name} noise needs {channels} channels and {needed} samples; it has {} and {}",
                signal.channels(),
                signal.len()
            )));
        }
    }
    Ok(())
}

fn empty_trajectory(
    scenario: Scenario,
    rows: usize,
    dt: f64,
    dims: (usize, usize, usize, usize),
    state_width: usize,
    noise_widths: (usize, usize),
) -> Trajectory {
    let (n, q, l, p) = dims;
    Trajectory {
        scenario,
        dt,
        dims,
        state: Series::new(state_width, rows),
        belief: Series::new(n * (p + 1), rows),
        action: Series::new(l * (p + 1), rows),
        output: Series::new(q * (p + 1), rows),
        process_noise: Series::new(noise_widths.0, rows),
        observation_noise: Series::new(noise_widths.1, rows),
        free_energy: Series::new(1, rows).data,
        divergence: None,
    }
}

fn run_online<A: Agent + ?Sized>(
    agent: &mut A,
    mut plant: LtiPlant,
    process: &NoiseSignal,
    observation: &NoiseSignal,
    settings: &RunSettings,
    dt: f64,
    mut before_sample: impl FnMut(usize, &mut A),
) -> Trajectory {
    let d = agent.dimensions();
    let (n, q, l) = (d.states, d.outputs, d.inputs);
    let mut t = empty_trajectory(settings.scenario, settings.steps, dt, (n, q, l, d.order), n, (n, q));
    let mut y = std::vec![0.0; q];
    let weights: Vec<f64> =
        settings.action_delivery.period_weights(d.order, &settings.sample_time).iter().map(to_f64).collect();
    // u(t_k) = ũ⁽⁰⁾ for the output, its period's mean for the plant's step,
    // both through the actuator's saturation.
    let limits = settings.input_limits.as_ref();
    let mut u: Vec<f64> = agent.generalised_action()[..l].to_vec();
    saturate(&mut u, limits);
    let mut u_mean = std::vec![0.0; l];
    let mean = |action: &[f64], out: &mut [f64]| {
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = weights.iter().enumerate().map(|(k, w)| w * action[k * l + i]).sum();
        }
        saturate(out, limits);
    };
    mean(agent.generalised_action(), &mut u_mean);
    let faults = settings.faults.schedule(settings.steps, dt);
    let mut measured = std::vec![0.0; q];
    for (k, &fault) in faults.iter().enumerate() {
        before_sample(k, agent);
        let (w, z) = (process.sample(k), observation.sample(k));
        plant.output_into(&u, z, &mut y).expect("dimensions were checked");
        match measure(fault, &y, &mut measured) {
            Some(y) => agent.observe(y),
            None => agent.observe_missing(),
        }
        t.state.push(plant.state());
        t.belief.push(agent.belief());
        t.action.push(agent.generalised_action());
        t.output.push(agent.generalised_output());
        t.process_noise.push(w);
        t.observation_noise.push(z);
        t.free_energy.push(agent.free_energy());
        if k + 1 == settings.steps {
            break;
        }
        plant.advance(&u_mean, w, dt).expect("dimensions were checked");
        agent.update();
        u.copy_from_slice(&agent.generalised_action()[..l]);
        saturate(&mut u, limits);
        mean(agent.generalised_action(), &mut u_mean);
        if let Some(div) = diverged(k + 1, dt, settings.divergence_bound, plant.state(), agent) {
            t.divergence = Some(div);
            break;
        }
    }
    t
}

/// The generalised plant of eq. 5.8: `p + 1` copies of the plant, one per
/// derivative order, each driven by its order of ũ and w̃.
fn run_generalised<A: Agent + ?Sized>(
    agent: &mut A,
    plant: &LtiPlant,
    w: &NoiseSignal,
    z: &NoiseSignal,
    settings: &RunSettings,
    dt: f64,
    mut before_sample: impl FnMut(usize, &mut A),
) -> Trajectory {
    let d = agent.dimensions();
    let (n, q, l, p) = (d.states, d.outputs, d.inputs, d.order);
    let mut t =
        empty_trajectory(settings.scenario, settings.steps, dt, (n, q, l, p), n * (p + 1), (n * (p + 1), q * (p + 1)));
    let mut copies: Vec<LtiPlant> = (0..=p)
        .map(|order| {
            let mut copy = plant.clone();
            if order > 0 {
                copy.set_state(&std::vec![0.0; n]).expect("n states");
            }
            copy
        })
        .collect();
    let growing = settings.scenario == Scenario::GeneralisedPlantGrowing;
    let window_lens: Vec<usize> = (0..=p).map(|k| Stencil::Backward.sample_count(k, settings.accuracy)).collect();
    let mut x = std::vec![0.0; n * (p + 1)];
    let mut y = std::vec![0.0; q * (p + 1)];
    for k in 0..settings.steps {
        before_sample(k, agent);
        let order = if growing { active_order(&window_lens, k + 1) } else { p };
        let (wk, zk) = (w.sample(k), z.sample(k));
        let action = agent.generalised_action().to_vec();
        y.iter_mut().for_each(|v| *v = 0.0);
        for (i, copy) in copies.iter().enumerate().take(order + 1) {
            copy.output_into(&action[i * l..(i + 1) * l], &zk[i * q..(i + 1) * q], &mut y[i * q..(i + 1) * q])
                .expect("dimensions were checked");
            x[i * n..(i + 1) * n].copy_from_slice(copy.state());
        }
        agent.observe_generalised(&y, order);
        t.state.push(&x);
        t.belief.push(agent.belief());
        t.action.push(&action);
        t.output.push(agent.generalised_output());
        t.process_noise.push(wk);
        t.observation_noise.push(zk);
        t.free_energy.push(agent.free_energy());
        if k + 1 == settings.steps {
            break;
        }
        for (i, copy) in copies.iter_mut().enumerate().take(order + 1) {
            copy.advance(&action[i * l..(i + 1) * l], &wk[i * n..(i + 1) * n], dt).expect("dimensions were checked");
        }
        agent.update();
        let worst = copies.iter().flat_map(|c| c.state().iter().copied()).collect::<Vec<f64>>();
        if let Some(div) = diverged(k + 1, dt, settings.divergence_bound, &worst, agent) {
            t.divergence = Some(div);
            break;
        }
    }
    t
}

/// What the controller receives of the true output `y`: `y` itself, the
/// replaced sample (written to `measured`), or nothing.
fn measure<'a>(fault: SampleFault, y: &'a [f64], measured: &'a mut [f64]) -> Option<&'a [f64]> {
    match fault {
        SampleFault::None => Some(y),
        SampleFault::Dropped => None,
        SampleFault::Replaced(value) => {
            measured.fill(value);
            Some(measured)
        }
    }
}

/// A state, belief or action beyond `bound`, or a fault of the agent (which
/// cleared its belief and holds its action, so the values no longer show it).
fn diverged<A: Agent + ?Sized>(step: usize, dt: f64, bound: f64, state: &[f64], agent: &A) -> Option<Divergence> {
    if let Some(fault) = agent.fault() {
        return Some(Divergence { step, time: step as f64 * dt, quantity: fault.quantity.name(), value: fault.value });
    }
    outside(step, dt, bound, &[("state", state), ("belief", agent.belief()), ("action", agent.generalised_action())])
}

/// The first value, quantity by quantity, that is not finite or exceeds
/// `bound` in magnitude at sample `step`.
fn outside(step: usize, dt: f64, bound: f64, quantities: &[(&'static str, &[f64])]) -> Option<Divergence> {
    quantities.iter().find_map(|&(quantity, values)| {
        values.iter().find(|v| !v.is_finite() || v.abs() > bound).map(|&value| Divergence {
            step,
            time: step as f64 * dt,
            quantity,
            value,
        })
    })
}

/// Generalised noise for `gp = 1..3` (listing B.9, "GENERALISED NOISE").
fn generalise(
    signal: &NoiseSignal,
    scenario: Scenario,
    p: usize,
    settings: &RunSettings,
    samples: usize,
) -> NoiseSignal {
    let c = signal.channels();
    let h = &settings.sample_time;
    let o = settings.accuracy;
    let steps = settings.steps;
    let mut data = std::vec![0.0; steps * c * (p + 1)];
    let flat = signal.as_slice();
    match scenario {
        Scenario::GeneralisedPlant(stencil) => {
            // Window k covers samples k .. k + W − 1, so every order exists from k = 0.
            let e = rounded(&DifferenceMatrix::new(stencil, p, o), h, c);
            let window = e.1;
            for k in 0..steps.min(samples + 1 - window) {
                apply(&e.0, &flat[k * c..(k + window) * c], &mut data[k * c * (p + 1)..(k + 1) * c * (p + 1)]);
            }
        }
        _ => {
            // Backward differences of the samples so far, at the highest order they support.
            let orders: Vec<(Vec<f64>, usize)> =
                (0..=p).map(|k| rounded(&DifferenceMatrix::new(Stencil::Backward, k, o), h, c)).collect();
            let lens: Vec<usize> = orders.iter().map(|o| o.1).collect();
            for k in 0..steps {
                let order = active_order(&lens, k + 1);
                let (e, window) = &orders[order];
                let start = (k + 1 - window) * c;
                apply(e, &flat[start..(k + 1) * c], &mut data[k * c * (p + 1)..k * c * (p + 1) + c * (order + 1)]);
            }
        }
    }
    NoiseSignal::from_sample_major(c * (p + 1), data).expect("sizes are consistent")
}

/// `E ⊗ I_c` rounded, row-major, and the window length in samples.
fn rounded(e: &DifferenceMatrix, h: &Rational, c: usize) -> (Vec<f64>, usize) {
    let m = e.for_channels(h, c);
    (m.row_iter().flat_map(|r| r.iter().map(to_f64)).collect(), e.window_len())
}

fn apply(e: &[f64], window: &[f64], out: &mut [f64]) {
    let cols = window.len();
    for (r, slot) in out.iter_mut().enumerate() {
        *slot = e[r * cols..(r + 1) * cols].iter().zip(window).map(|(a, b)| a * b).sum();
    }
}

/// Summary statistics of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Samples simulated.
    pub steps: usize,
    /// Per state: RMSE of `x` against the set point over `t ≥ settling time`.
    pub rmse_x: Vec<f64>,
    /// Per state: mean over all samples of `(μ − x)²` (zeroth order).
    /// Listing B.9 prints `(Σ (μ − x))²` instead, the square of the summed
    /// error, which is neither a mean nor of squares.
    pub mse_mu_x: Vec<f64>,
}

/// Summarises `t` against `set_point` (n values), with the RMSE taken over
/// samples at or after `settling_time` seconds.
pub fn summarise(t: &Trajectory, set_point: &[f64], settling_time: f64) -> Summary {
    summarise_scheduled(t, set_point, &[], settling_time)
}

/// [`summarise`] with a set-point schedule: the RMSE of each sample is taken
/// against the set point in force at that sample ([`set_point_at`]).
pub fn summarise_scheduled(
    t: &Trajectory,
    initial: &[f64],
    schedule: &[SetPointChange],
    settling_time: f64,
) -> Summary {
    let n = t.dims.0;
    let steps = t.belief.len();
    let first = ((settling_time / t.dt).round() as usize).min(steps);
    let rmse_x = (0..n)
        .map(|i| {
            let errors: Vec<f64> = t
                .state
                .column(i)
                .enumerate()
                .skip(first)
                .map(|(k, x)| (x - set_point_at(initial, schedule, k)[i]).powi(2))
                .collect();
            if errors.is_empty() {
                f64::NAN
            } else {
                (errors.iter().sum::<f64>() / errors.len() as f64).sqrt()
            }
        })
        .collect();
    let mse_mu_x = (0..n)
        .map(|i| {
            let sum: f64 = t.belief.column(i).zip(t.state.column(i)).map(|(m, x)| (m - x).powi(2)).sum();
            sum / steps.max(1) as f64
        })
        .collect();
    Summary { steps, rmse_x, mse_mu_x }
}

/// Per input, the fraction of recorded samples whose action `u = ũ⁽⁰⁾` is
/// at (or beyond) a limit of `[min, max]`; and the fraction of samples at
/// which any input is.
pub fn fraction_at_limit(t: &Trajectory, [min, max]: &[Vec<f64>; 2]) -> (Vec<f64>, f64) {
    let l = t.dims.2;
    let rows = t.action.len();
    let at = |row: &[f64], i: usize| row[i] <= min[i] || row[i] >= max[i];
    let count = |hit: &dyn Fn(&[f64]) -> bool| (0..rows).filter(|&k| hit(t.action.row(k))).count() as f64;
    let per_input = (0..l).map(|i| count(&|row| at(row, i)) / rows.max(1) as f64).collect();
    let any = count(&|row| (0..l).any(|i| at(row, i))) / rows.max(1) as f64;
    (per_input, any)
}
