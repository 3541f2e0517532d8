//! The run-time-parameter agent: the same agent the `activeinf!` macro
//! generates, built at run time from the shared exact algebra, for parameter
//! sweeps and configuration files.
//!
//! Construction derives every matrix exactly (as the macro does at compile
//! time) and rounds each entry once. Stepping uses the sparse table path of
//! [`activeinf_runtime::sparse::OrderTables`] at every order it runs at
//! (`Embedding::live_orders`: a least-squares agent has only orders 0 and p),
//! the same code the generated agents run while their window fills;
//! generated agents differ only in running the full order as unrolled
//! straight-line code. The one exception is ỹ of a long window whose
//! weights are all non-zero (a least-squares fit's): it is summed sample by
//! sample with every row at once, as the generated agents' loop over a long
//! window is, to the same bits as the sparse product.
//!
//! With [`Integrator::Exponential`] each order's update is the exact flow
//! `z ← z + Ψ (J z + c)` of its linear dynamics with ỹ held over the sample
//! ([`OrderTables::update_exponential`]); Ψ is formed in f64 from the
//! rounded parts of [`FlowGenerator`] at construction and whenever the
//! learning rates change, by the runtime's `exponential` module, as the
//! generated agents form theirs.
//!
//! It computes in f64 only: single precision (`scalar: f32`) is the macro's,
//! whose agents the simulator runs through
//! [`Widened`](crate::single_precision::Widened).

use alloc::vec;
use alloc::vec::Vec;

use activeinf_exact::agent_model::{AgentModel, FlowGenerator};
use activeinf_exact::orders::{derive_orders, ExactOrder};
use activeinf_exact::spec::{check_agent, check_input_limits, AgentSpec, InputLimits, Integrator, SpecError};
use activeinf_exact::stencil::Embedding;
use activeinf_exact::{to_f64, Matrix, Rational, SingularMatrix};
use activeinf_runtime::agent::{
    self, all_within, Agent, Controller, Dimensions, Fault, FaultMonitor, LearningRates, Quantity, Rejected,
};
use activeinf_runtime::exponential::{flow_of_parts_into, flow_scratch_len};
use activeinf_runtime::generated::{clamp_action, extrapolate, observe_generalised, EXTRAPOLATION_DEGREE};
use activeinf_runtime::sparse::{active_order, push_sample, table_index, AgentState, OrderTables, SparseMatrix};

/// Everything that defines a run-time agent, in exact numbers.
#[derive(Debug, Clone)]
pub struct AgentConfig {
    /// Plant model, embedding order and noise.
    pub model: AgentModel,
    /// How ỹ is estimated from the output samples.
    pub embedding: Embedding,
    /// Sample time h > 0.
    pub sample_time: Rational,
    /// Learning rates.
    pub rates: LearningRates,
    /// How the update is integrated over a sample.
    pub integrator: Integrator,
    /// Bounds on the applied action ũ⁽⁰⁾, if any: the action update is
    /// projected onto them as in a generated agent with `input_limits`.
    pub input_limits: Option<InputLimits>,
}

impl AgentConfig {
    /// The agent of a specification, its learning rates rounded to the
    /// nearest 64-bit float (the update form is the macro's only).
    pub fn from_spec(spec: &AgentSpec) -> AgentConfig {
        AgentConfig {
            model: spec.agent.clone(),
            embedding: spec.embedding,
            sample_time: spec.sample_time.clone(),
            rates: LearningRates { perception: to_f64(&spec.perception_rate), action: to_f64(&spec.action_rate) },
            integrator: spec.integrator,
            input_limits: spec.input_limits.clone(),
        }
    }

    /// The agent of thesis table 5.1 at embedding order `order`: the damped
    /// point mass A = −1, B = C = 1, σ = 0.05 and s = 0.1 for both noises,
    /// backward differences of accuracy 1, h = 1 ms, α_μ = 0.2, α_u = 0.1.
    pub fn table_5_1(order: usize) -> AgentConfig {
        let q = |text: &str| activeinf_exact::parse_rational(text).expect("a literal number");
        let scalar = |text: &str| Matrix::from_rows(vec![vec![q(text)]]);
        let noise = activeinf_exact::agent_model::NoiseModel { sigma: vec![q("0.05")], smoothness: q("0.1") };
        AgentConfig {
            model: AgentModel {
                a: scalar("-1"),
                b: scalar("1"),
                c: scalar("1"),
                d: None,
                order,
                process: noise.clone(),
                observation: noise,
                observation_precision: activeinf_exact::agent_model::ObservationPrecision::Ideal,
                forward_model: activeinf_exact::spec::ForwardModelKind::SteadyState,
                prior_dynamics: None,
            },
            embedding: Embedding::stencil(activeinf_exact::stencil::Stencil::Backward, 1),
            sample_time: q("0.001"),
            rates: LearningRates { perception: 0.2, action: 0.1 },
            integrator: Integrator::Euler,
            input_limits: None,
        }
    }
}

/// Why an [`AgentConfig`] (or an observer's specification) cannot make an
/// agent (or an observer).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// The specification breaks a rule of the one checker; shown after its
    /// key, as `key: problem; expected …` (the message is the whole error, so
    /// it is not also a `source`).
    #[error("{key}: {0}", key = .0.key)]
    Spec(SpecError),
    /// The set point has not one value per state.
    #[error("the set point needs {states} values (one per state), got {found}")]
    SetPoint {
        /// The plant's number of states n.
        states: usize,
        /// The number of values given.
        found: usize,
    },
    /// A matrix the exact derivation inverts is singular.
    #[error("the {0} matrices cannot be derived: {1}")]
    Derivation(Derived, SingularMatrix),
    /// The observer's flow matrix Ψ overflows f64.
    #[error("the observer's flow matrix Ψ is not finite: its precisions are beyond f64; rescale the model")]
    FlowNotFinite,
}

impl From<SpecError> for ConfigError {
    fn from(error: SpecError) -> Self {
        ConfigError::Spec(error)
    }
}

/// Whose matrices a [`ConfigError::Derivation`] could not derive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Derived {
    /// The agent's ([`RuntimeAgent`]).
    #[error("agent's")]
    Agent,
    /// The observer's (`RuntimeObserver`).
    #[error("observer's")]
    Observer,
}

/// A sparse matrix that owns its storage.
#[derive(Debug, Clone)]
struct OwnedSparse {
    rows: usize,
    cols: usize,
    row_starts: Vec<u32>,
    columns: Vec<u32>,
    values: Vec<f64>,
}

impl OwnedSparse {
    fn from_exact(m: &Matrix) -> Self {
        let mut row_starts = vec![0u32];
        let (mut columns, mut values) = (Vec::new(), Vec::new());
        for row in m.row_iter() {
            for (j, v) in row.iter().enumerate() {
                if !num_traits::Zero::is_zero(v) {
                    columns.push(j as u32);
                    values.push(to_f64(v));
                }
            }
            row_starts.push(columns.len() as u32);
        }
        OwnedSparse { rows: m.rows(), cols: m.cols(), row_starts, columns, values }
    }

    fn view(&self) -> SparseMatrix<'_> {
        SparseMatrix {
            rows: self.rows,
            cols: self.cols,
            row_starts: &self.row_starts,
            columns: &self.columns,
            values: &self.values,
        }
    }
}

/// A difference table `E ⊗ I_q` whose `E` has no zero entry (a
/// least-squares fit's, unless one of its weights vanishes), stored for
/// ỹ = (E ⊗ I_q) w to run sample by sample with every row at once: per
/// channel, the rows of `E` in blocks of `lanes`, each block column by
/// column (`blocks[i][b][j]` holds rows `b·lanes…` of `E`'s column `j`,
/// zero past the last row).
///
/// The sparse product sums one row after another, each in a chain of
/// additions as long as the window (512 for `stable-p8`), so the adder's
/// latency sets its speed; here a block's rows are independent sums, side
/// by side. Each row still adds its terms in column order, starting from
/// −0 as the sparse product's `row_dot` does, so ỹ is the same bit for bit
/// (for a window of at least as many samples as the table has columns:
/// the sparse product adds `v · 0` for each missing one).
#[derive(Debug, Clone)]
struct DenseDifference {
    /// Channels q: row `d·q + i` of the table reads channel `i`.
    channels: usize,
    /// Rows of `E` (p + 1) and samples in the window (`E`'s columns).
    rows: usize,
    samples: usize,
    lanes: usize,
    blocks: Vec<f64>,
}

impl DenseDifference {
    /// Shorter windows gain little over the sparse product.
    const MIN_WINDOW: usize = 32;

    /// `None` unless `m` is `E ⊗ I_q` with no zero entry in `E` and
    /// `E` has at least [`Self::MIN_WINDOW`] columns.
    fn new(m: &OwnedSparse, q: usize) -> Option<Self> {
        if q == 0 || !m.rows.is_multiple_of(q) || !m.cols.is_multiple_of(q) || m.cols / q < Self::MIN_WINDOW {
            return None;
        }
        let (rows, samples) = (m.rows / q, m.cols / q);
        // Row r reads channel r mod q of every sample and nothing else (the
        // sparse form keeps the non-zero entries only, row by row).
        let starts = |r: usize| (m.row_starts[r] as usize, m.row_starts[r + 1] as usize);
        let kronecker = (0..m.rows).all(|r| {
            let (start, end) = starts(r);
            end - start == samples && (start..end).enumerate().all(|(j, k)| m.columns[k] as usize == j * q + r % q)
        });
        if !kronecker {
            return None;
        }
        // As many sums side by side as there are rows, up to 16 (eight
        // two-lane registers); taller tables take several blocks.
        let lanes = [4, 8, 12, 16].into_iter().find(|&l| l >= rows).unwrap_or(16);
        let channel_len = rows.div_ceil(lanes) * samples * lanes;
        let mut blocks = vec![0.0; q * channel_len];
        for r in 0..m.rows {
            let (channel, d) = (r % q, r / q);
            let (block, lane) = (d / lanes, d % lanes);
            let (start, _) = starts(r);
            for j in 0..samples {
                blocks[channel * channel_len + (block * samples + j) * lanes + lane] = m.values[start + j];
            }
        }
        Some(DenseDifference { channels: q, rows, samples, lanes, blocks })
    }

    /// Samples of `q` channels the table reads.
    fn window_len(&self) -> usize {
        self.samples * self.channels
    }

    /// `out = (E ⊗ I_q) w` for the newest [`window_len`](Self::window_len) values `w`.
    fn mul_into(&self, window: &[f64], out: &mut [f64]) {
        match self.lanes {
            4 => self.sweep::<4>(window, out),
            8 => self.sweep::<8>(window, out),
            12 => self.sweep::<12>(window, out),
            _ => self.sweep::<16>(window, out),
        }
    }

    fn sweep<const LANES: usize>(&self, window: &[f64], out: &mut [f64]) {
        let window = window.get(window.len().saturating_sub(self.window_len())..).unwrap_or(&[]);
        let q = self.channels;
        let channel_len = self.blocks.len() / q;
        for (channel, blocks) in self.blocks.chunks_exact(channel_len).enumerate() {
            for (block_index, block) in blocks.chunks_exact(self.samples * LANES).enumerate() {
                let mut sums = [-0.0; LANES];
                let samples = window.iter().skip(channel).step_by(q);
                for (column, &sample) in block.chunks_exact(LANES).zip(samples) {
                    for (sum, &e) in sums.iter_mut().zip(column) {
                        *sum += e * sample;
                    }
                }
                let first = block_index * LANES;
                for (d, sum) in (first..self.rows).zip(sums) {
                    if let Some(slot) = out.get_mut(d * q + channel) {
                        *slot = sum;
                    }
                }
            }
        }
    }
}

#[derive(Debug, Clone)]
struct OwnedTables {
    order: usize,
    window_len: usize,
    tables: [OwnedSparse; 6],
    /// The difference table again, for the long dense windows of least squares.
    dense_difference: Option<DenseDifference>,
}

impl OwnedTables {
    /// The tables of `order` for an agent of `q` outputs.
    fn from_exact(order: &ExactOrder, q: usize) -> Self {
        let tables = order.tables().map(OwnedSparse::from_exact);
        OwnedTables {
            order: order.order,
            window_len: order.stencil.window_len(),
            dense_difference: DenseDifference::new(&tables[0], q),
            tables,
        }
    }

    /// ỹ of this order from the newest samples of `window` (`q` channels each).
    fn differentiate(&self, window: &[f64], q: usize, out: &mut [f64]) {
        match &self.dense_difference {
            Some(dense) if window.len() >= dense.window_len() => dense.mul_into(window, out),
            _ => self.view().differentiate(window, q, out),
        }
    }

    fn view(&self) -> OrderTables<'_> {
        let t = &self.tables;
        OrderTables {
            order: self.order,
            window_len: self.window_len,
            difference: t[0].view(),
            state_error_operator: t[1].view(),
            output: t[2].view(),
            process_precision: t[3].view(),
            observation_precision: t[4].view(),
            forward_model: t[5].view(),
        }
    }
}

/// An Active Inference agent whose parameters are chosen at run time.
#[derive(Debug, Clone)]
pub struct RuntimeAgent {
    dimensions: Dimensions,
    sample_time: f64,
    rates: LearningRates,
    /// The tables of the orders the agent runs at, ascending (`derive_orders`).
    orders: Vec<OwnedTables>,
    /// Samples each order `0..=p` reads.
    window_lens: Vec<usize>,
    window: Vec<f64>,
    filled: usize,
    order: usize,
    belief: Vec<f64>,
    output: Vec<f64>,
    action: Vec<f64>,
    reference: Vec<f64>,
    /// `[min, max]` of ũ⁽⁰⁾, rounded from [`AgentConfig::input_limits`].
    input_limits: Option<[Vec<f64>; 2]>,
    /// C (`q × n`, row-major) and D (`q × l`, if any): the prediction of a missing sample.
    output_matrix: Vec<f64>,
    feedthrough: Option<Vec<f64>>,
    monitor: FaultMonitor,
    /// The action of the last update that passed the check (length l).
    held: Vec<f64>,
    /// A sample with its bad components replaced, and the prediction (length q each).
    sample: Vec<f64>,
    prediction: Vec<f64>,
    scratch: Vec<f64>,
    /// Free-energy scratch: `free_energy(&self)` must not allocate per call.
    energy_scratch: core::cell::RefCell<Vec<f64>>,
    /// With `Integrator::Exponential`: per order, the generator's parts and Ψ.
    exponential: Option<alloc::boxed::Box<Exponential>>,
}

/// The exponential update's matrices, per order (`integrator: exponential`).
#[derive(Debug, Clone)]
struct Exponential {
    /// Side of `[μ̃; ũ]` at the full order, `(n + l)(p + 1)`.
    size: usize,
    /// `FlowGenerator`'s base, perception and action parts, rounded, row-major.
    parts: Vec<[Vec<f64>; 3]>,
    /// `Ψ = ∫₀ʰ e^{Jτ} dτ` at the current rates, row-major.
    flows: Vec<Vec<f64>>,
    scratch: Vec<f64>,
}

impl Exponential {
    fn new(model: &AgentModel, exact: &[ExactOrder], rates: LearningRates, h: f64) -> Self {
        let (n, l, p) = (model.states(), model.inputs(), model.order);
        let size = (n + l) * (p + 1);
        let rounded = |m: &Matrix| m.row_iter().flat_map(|row| row.iter().map(to_f64)).collect::<Vec<f64>>();
        let parts = exact
            .iter()
            .map(|order| {
                let g = FlowGenerator::new(&order.fold(model), n, l, p);
                [rounded(&g.base), rounded(&g.perception), rounded(&g.action)]
            })
            .collect();
        let mut exponential = Exponential {
            size,
            parts,
            flows: vec![vec![0.0; size * size]; exact.len()],
            scratch: vec![0.0; size * size + flow_scratch_len(size)],
        };
        exponential.set_rates(rates, h);
        exponential
    }

    /// Forms every order's Ψ for `rates`.
    fn set_rates(&mut self, rates: LearningRates, h: f64) {
        for (parts, flow) in self.parts.iter().zip(&mut self.flows) {
            let [base, perception, action] = parts;
            flow_of_parts_into([base, perception, action], self.size, rates, h, flow, &mut self.scratch);
        }
    }
}

impl RuntimeAgent {
    /// Derives the agent's matrices exactly and rounds them. The reference
    /// is `[set_point, 0, …]`; see [`RuntimeAgent::set_reference`].
    pub fn new(config: &AgentConfig, set_point: &[f64]) -> Result<Self, ConfigError> {
        let model = &config.model;
        let (n, q, l, p) = (model.states(), model.outputs(), model.inputs(), model.order);
        if let Some(error) = check_agent(model, &config.embedding, &config.sample_time).into_iter().next() {
            return Err(ConfigError::from(error));
        }
        if let Some(limits) = &config.input_limits {
            if let Some(error) = check_input_limits(limits, Some(l)).into_iter().next() {
                return Err(ConfigError::from(error));
            }
        }
        if set_point.len() != n {
            return Err(ConfigError::SetPoint { states: n, found: set_point.len() });
        }
        let exact = derive_orders(model, &config.embedding, &config.sample_time)
            .map_err(|e| ConfigError::Derivation(Derived::Agent, e))?;
        let orders: Vec<OwnedTables> = exact.iter().map(|order| OwnedTables::from_exact(order, q)).collect();
        let window_lens: Vec<usize> = (0..=p).map(|k| config.embedding.window_len(k)).collect();
        let w = window_lens[p];
        let np = n * (p + 1);
        let sample_time = to_f64(&config.sample_time);
        let exponential = (config.integrator == Integrator::Exponential)
            .then(|| alloc::boxed::Box::new(Exponential::new(model, &exact, config.rates, sample_time)));
        let mut reference = vec![0.0; np];
        reference[..n].copy_from_slice(set_point);
        Ok(RuntimeAgent {
            dimensions: Dimensions { states: n, outputs: q, inputs: l, order: p, window_len: w },
            sample_time,
            rates: config.rates,
            orders,
            window_lens,
            window: vec![0.0; q * w],
            filled: 0,
            order: 0,
            belief: vec![0.0; np],
            output: vec![0.0; q * (p + 1)],
            action: vec![0.0; l * (p + 1)],
            reference,
            scratch: vec![0.0; OrderTables::exponential_scratch_len(n, q, l, p)],
            input_limits: config.input_limits.as_ref().map(InputLimits::to_f64),
            output_matrix: model.c.row_iter().flatten().map(to_f64).collect(),
            feedthrough: model.d.as_ref().map(|d| d.row_iter().flatten().map(to_f64).collect()),
            monitor: FaultMonitor::NEW,
            held: vec![0.0; l],
            sample: vec![0.0; q],
            prediction: vec![0.0; q],
            energy_scratch: core::cell::RefCell::new(vec![0.0; (n + q) * (p + 1)]),
            exponential,
        })
    }

    /// Changes the generalised reference μ̃_ref (length `n(p+1)`).
    pub fn set_reference(&mut self, reference: &[f64]) {
        self.reference.copy_from_slice(reference);
    }

    /// Changes the reference to `[set_point, 0, …]` (n values), as a new
    /// generated agent's `set_reference(set_point_reference(set_point))` does.
    pub fn set_set_point(&mut self, set_point: &[f64]) {
        let n = self.dimensions.states;
        self.reference.fill(0.0);
        self.reference[..n].copy_from_slice(&set_point[..n]);
    }

    /// The generalised reference μ̃_ref.
    pub fn reference(&self) -> &[f64] {
        &self.reference
    }

    /// The input limits `[min, max]` in use, rounded, if any.
    pub fn input_limits(&self) -> Option<&[Vec<f64>; 2]> {
        self.input_limits.as_ref()
    }

    /// Sets the zeroth order of the belief (as listing B.9 does with x₀).
    pub fn set_initial_belief(&mut self, state: &[f64]) {
        let n = self.dimensions.states;
        self.belief[..n].copy_from_slice(state);
    }

    /// Sets the zeroth order of the action.
    pub fn set_initial_action(&mut self, action: &[f64]) {
        let l = self.dimensions.inputs;
        self.action[..l].copy_from_slice(action);
    }

    /// The sample time h the agent integrates with.
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// Output `i` as the agent predicts it, `(C μ̃⁽⁰⁾ + D ũ⁽⁰⁾)_i`.
    fn predicted_output(&self, i: usize) -> f64 {
        let Dimensions { states: n, inputs: l, .. } = self.dimensions;
        let dot = |row: &[f64], x: &[f64]| row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        let mut y = dot(&self.output_matrix[i * n..(i + 1) * n], &self.belief);
        if let Some(d) = &self.feedthrough {
            y += dot(&d[i * l..(i + 1) * l], &self.action);
        }
        y
    }

    /// `y` in [`Self::sample`], each bad component (all, for `None`) replaced
    /// by its prediction: the window's extrapolation ([`extrapolate`] of
    /// degree [`EXTRAPOLATION_DEGREE`]) or, before the first sample, the
    /// model's; counted as missing.
    #[cold]
    fn substitute(&mut self, y: Option<&[f64]>) {
        self.monitor.count_missing();
        let bound = self.monitor.bound();
        let mut predicted = core::mem::take(&mut self.prediction);
        if self.filled > 0 {
            extrapolate(&self.window, self.order.min(EXTRAPOLATION_DEGREE), &mut predicted);
        } else {
            for (i, p) in predicted.iter_mut().enumerate() {
                *p = self.predicted_output(i);
            }
        }
        for (i, p) in predicted.iter().enumerate() {
            let value = y.and_then(|y| y.get(i).copied()).filter(|v| agent::within(*v, bound));
            self.sample[i] = value.unwrap_or(*p);
        }
        self.prediction = predicted;
    }

    /// Pushes [`Self::sample`] and forms ỹ.
    fn push(&mut self) {
        let q = self.dimensions.outputs;
        push_sample(&mut self.window, &self.sample[..q]);
        if self.filled < self.dimensions.window_len {
            self.filled += 1;
            self.order = active_order(&self.window_lens, self.filled);
        }
        self.orders[self.table()].differentiate(&self.window, q, &mut self.output);
    }

    /// Index in [`Self::orders`] of the active order's tables.
    fn table(&self) -> usize {
        table_index(self.orders.iter().map(|o| o.order), self.order)
    }

    /// The fault path of [`Agent::update`]: records the fault, clears the
    /// state and restores the held action.
    #[cold]
    fn hold(&mut self) {
        self.monitor.trip(&[(Quantity::Belief, &self.belief), (Quantity::Action, &self.action)]);
        self.clear_state();
        let l = self.dimensions.inputs;
        self.action[..l].copy_from_slice(&self.held);
    }

    /// A fresh agent's window, belief, output and action.
    fn clear_state(&mut self) {
        for v in [&mut self.window, &mut self.belief, &mut self.output, &mut self.action] {
            v.fill(0.0);
        }
        self.filled = 0;
        self.order = 0;
    }
}

impl Controller for RuntimeAgent {
    fn outputs(&self) -> usize {
        self.dimensions.outputs
    }

    fn inputs(&self) -> usize {
        self.dimensions.inputs
    }

    fn step(&mut self, y: &[f64], action: &mut [f64]) {
        agent::step(self, y, action);
    }

    fn step_missing(&mut self, action: &mut [f64]) {
        agent::step_missing(self, action);
    }

    fn try_step(&mut self, y: &[f64], action: &mut [f64]) -> Result<(), Rejected> {
        agent::try_step(self, y, action)
    }

    fn missing_samples(&self) -> u64 {
        self.monitor.missing_samples()
    }

    fn fault(&self) -> Option<Fault> {
        self.monitor.fault()
    }

    /// A fresh agent with the same reference, learning rates and divergence
    /// bound (the initial belief and action are zero).
    fn reset(&mut self) {
        self.clear_state();
        self.held.fill(0.0);
        self.monitor.reset();
    }
}

impl Agent for RuntimeAgent {
    fn dimensions(&self) -> Dimensions {
        self.dimensions
    }

    fn observe(&mut self, y: &[f64]) {
        // A component `y` does not have counts as missing.
        let q = self.dimensions.outputs;
        match y.get(..q) {
            Some(y) if all_within(y, self.monitor.bound()) => self.sample.copy_from_slice(y),
            _ => self.substitute(Some(y)),
        }
        self.push();
    }

    fn observe_missing(&mut self) {
        self.substitute(None);
        self.push();
    }

    fn observe_generalised(&mut self, y: &[f64], order: usize) {
        self.order = self.orders[table_index(self.orders.iter().map(|o| o.order), order)].order;
        self.filled = self.window_lens[self.order];
        if observe_generalised(&mut self.output, y, self.monitor.bound()) {
            self.monitor.count_missing();
        }
    }

    fn divergence_bound(&self) -> f64 {
        self.monitor.bound()
    }

    fn set_divergence_bound(&mut self, bound: f64) {
        self.monitor.set_bound(bound);
    }

    /// One step of perception and action, then the check of the new belief
    /// and action (see [`Agent`]'s fault rules); while the agent holds its
    /// action after a fault, nothing.
    fn update(&mut self) {
        if self.monitor.fault().is_some() {
            return;
        }
        let l = self.dimensions.inputs;
        self.held.copy_from_slice(&self.action[..l]);
        let table = self.table();
        let state = AgentState {
            states: self.dimensions.states,
            inputs: self.dimensions.inputs,
            belief: &mut self.belief,
            action: &mut self.action,
            output: &self.output,
            reference: &self.reference,
            scratch: &mut self.scratch,
        };
        let tables = self.orders[table].view();
        match &self.exponential {
            None => tables.update(state, self.rates, self.sample_time),
            Some(exponential) => tables.update_exponential(state, self.rates, &exponential.flows[table]),
        }
        if let Some([min, max]) = &self.input_limits {
            clamp_action(&mut self.action, self.dimensions.inputs, min, max);
        }
        let bound = self.monitor.bound();
        if !(all_within(&self.belief, bound) & all_within(&self.action, bound)) {
            self.hold();
        }
        self.monitor.count_sample();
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
        let d = self.dimensions;
        let mut scratch = self.energy_scratch.borrow_mut();
        self.orders[self.table()].view().free_energy(
            &self.belief,
            &self.output,
            &self.reference,
            d.states,
            d.outputs,
            &mut scratch,
        )
    }

    fn active_order(&self) -> usize {
        self.order
    }

    fn learning_rates(&self) -> LearningRates {
        self.rates
    }

    fn set_learning_rates(&mut self, rates: LearningRates) {
        self.rates = rates;
        if let Some(exponential) = &mut self.exponential {
            exponential.set_rates(rates, self.sample_time);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use activeinf_exact::orders::derive_order;
    use nalgebra::DMatrix;
    use num_traits::{One, Pow, Zero};

    fn exponential(p: usize) -> AgentConfig {
        AgentConfig { integrator: Integrator::Exponential, ..AgentConfig::table_5_1(p) }
    }

    /// A refused configuration carries the checker's `SpecError`, shown
    /// after its key as before; a short set point says both lengths.
    #[test]
    fn errors_carry_their_cause() {
        let mut config = AgentConfig::table_5_1(3);
        config.model.process.smoothness = Rational::zero();
        let spec = match RuntimeAgent::new(&config, &[2.0]) {
            Err(ConfigError::Spec(spec)) => spec,
            Err(other) => panic!("not a spec error: {other}"),
            Ok(_) => panic!("a zero smoothness is refused"),
        };
        assert_eq!(spec.key.to_string(), "process_noise.smoothness");
        let shown = ConfigError::Spec(spec.clone()).to_string();
        assert_eq!(shown, format!("process_noise.smoothness: {}; expected {}", spec.problem, spec.expected));
        let short = RuntimeAgent::new(&AgentConfig::table_5_1(3), &[2.0, 0.0]).err();
        assert_eq!(short, Some(ConfigError::SetPoint { states: 1, found: 2 }));
        assert_eq!(short.unwrap().to_string(), "the set point needs 1 values (one per state), got 2");
    }

    /// `[μ̃; ũ]`.
    fn state(agent: &RuntimeAgent) -> DMatrix<f64> {
        let z: Vec<f64> = agent.belief.iter().chain(&agent.action).copied().collect();
        DMatrix::from_column_slice(z.len(), 1, &z)
    }

    /// The rates of change `J z + c` the forward-Euler step multiplies by h.
    fn euler_rates(agent: &RuntimeAgent) -> DMatrix<f64> {
        let mut euler = agent.clone();
        euler.exponential = None;
        let before = state(&euler);
        euler.update();
        (state(&euler) - before) / euler.sample_time
    }

    /// One exponential update is `z + Ψ (J z + c)` with Ψ from nalgebra's
    /// exponential of the augmented matrix, J from the exact generator, and
    /// J z + c from the forward-Euler step; J itself is checked against the
    /// Euler step's rates at two states (their difference is J times the
    /// difference of the states).
    #[test]
    fn the_exponential_update_is_the_flow_of_the_euler_rates() {
        let config = exponential(3);
        assert_update_is_the_flow(&config, warmed_up(&config), ("0.2", "0.1"));
    }

    /// Changing the rates re-forms Ψ: after switching an agent built with
    /// the table's rates (0.2, 0.1) to (0.5, 0.3), its update is the flow of
    /// the generator at the new rates, formed independently by nalgebra.
    #[test]
    fn new_rates_reform_the_flow() {
        let config = exponential(3);
        let mut agent = warmed_up(&config);
        agent.set_learning_rates(LearningRates { perception: 0.5, action: 0.3 });
        assert_update_is_the_flow(&config, agent, ("0.5", "0.3"));
    }

    /// An agent of `config` after 30 samples of a sine, with one more
    /// observation read in and not yet acted on.
    fn warmed_up(config: &AgentConfig) -> RuntimeAgent {
        let mut agent = RuntimeAgent::new(config, &[2.0]).unwrap();
        for k in 0..30 {
            agent.observe(&[(k as f64 * 0.05).sin()]);
            agent.update();
        }
        agent.observe(&[0.3]);
        agent
    }

    /// Checks that `agent`'s next update is the exact flow over one sample of
    /// the generator of `config` at `rates` (perception, action), as decimals.
    fn assert_update_is_the_flow(config: &AgentConfig, mut agent: RuntimeAgent, rates: (&str, &str)) {
        let p = config.model.order;
        assert_eq!(agent.active_order(), p);
        let exact = derive_order(&config.model, &config.embedding, &config.sample_time, p).unwrap();
        let q = |t: &str| activeinf_exact::parse_rational(t).unwrap();
        let j_exact = FlowGenerator::new(&exact.fold(&config.model), 1, 1, p).at(&q(rates.0), &q(rates.1));
        let size = j_exact.rows();
        let j = DMatrix::from_fn(size, size, |r, c| to_f64(&j_exact[(r, c)]));

        let mut moved = agent.clone();
        for (i, delta) in [(0, 0.5), (2, -0.1), (3, 0.02)] {
            moved.belief[i] += delta;
        }
        moved.action[0] -= 0.25;
        let predicted = &j * (state(&moved) - state(&agent));
        let measured = euler_rates(&moved) - euler_rates(&agent);
        assert!((&predicted - &measured).amax() <= 1e-6 * predicted.amax(), "{predicted} vs {measured}");

        let h = agent.sample_time;
        let mut augmented = DMatrix::zeros(2 * size, 2 * size);
        augmented.view_mut((0, 0), (size, size)).copy_from(&(&j * h));
        augmented.view_mut((0, size), (size, size)).fill_diagonal(h);
        let psi = augmented.exp().view((0, size), (size, size)).into_owned();
        let expected = state(&agent) + &psi * euler_rates(&agent);
        agent.update();
        let got = state(&agent);
        assert!((&got - &expected).amax() <= 1e-9 * expected.amax(), "{got} vs {expected}");
    }

    /// A least-squares agent of one output and of two keeps its full
    /// order's difference dense; a stencil agent does not.
    #[test]
    fn least_squares_agents_take_the_dense_difference() {
        let least_squares = |config: AgentConfig| AgentConfig {
            embedding: Embedding::LeastSquares { degree: 4, window: 60 },
            ..config
        };
        let one = RuntimeAgent::new(&least_squares(AgentConfig::table_5_1(3)), &[1.0]).unwrap();
        let mut two_outputs = AgentConfig::table_5_1(3);
        two_outputs.model.c = Matrix::from_rows(vec![vec![Rational::one()], vec![Rational::new(3.into(), 10.into())]]);
        two_outputs.model.observation.sigma = vec![Rational::new(1.into(), 20.into()); 2];
        let two = RuntimeAgent::new(&least_squares(two_outputs), &[1.0]).unwrap();
        let stencil = RuntimeAgent::new(&AgentConfig::table_5_1(3), &[1.0]).unwrap();
        let dense = |agent: &RuntimeAgent| agent.orders.last().is_some_and(|o| o.dense_difference.is_some());
        assert!(dense(&one) && dense(&two) && !dense(&stencil));
        assert_eq!(two.orders.last().and_then(|o| o.dense_difference.as_ref()).map(|d| d.channels), Some(2));
    }

    /// The dense difference gives the sparse product's ỹ bit for bit, for
    /// tables of one block of each width and of several blocks, of one to
    /// three channels (`E ⊗ I_q`), on windows longer than the table (the
    /// newest samples count) and with zeros of both signs and values of every
    /// magnitude in them.
    #[test]
    fn the_dense_difference_is_the_sparse_product() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (rows, q) in
            [(1, 1), (3, 1), (4, 1), (5, 1), (9, 1), (12, 1), (16, 1), (17, 1), (33, 1), (3, 2), (9, 2), (17, 3)]
        {
            let samples = 40 + rows;
            let e = Matrix::from_fn(rows, samples, |_, _| {
                let (numerator, denominator) = ((next() % 2001) as i64 - 1000, (next() % 999) as i64 + 1);
                let value = if numerator == 0 { 1 } else { numerator };
                Rational::new(value.into(), denominator.into())
                    * Rational::from_integer(10.into()).pow((next() % 9) as i32 - 4)
            });
            let sparse = OwnedSparse::from_exact(&e.kron(&Matrix::identity(q)));
            let dense = DenseDifference::new(&sparse, q).expect("no zero entry");
            for round in 0..20 {
                // The first rounds hold zeros only: the sign of a zero sum counts too.
                let zeros_only = round < 2;
                let window: Vec<f64> = (0..(samples + 7) * q)
                    .map(|_| match next() % if zeros_only { 2 } else { 8 } {
                        0 => 0.0,
                        1 => -0.0,
                        _ => (next() as i64 as f64) * 2f64.powi((next() % 80) as i32 - 100),
                    })
                    .collect();
                let (mut a, mut b) = (vec![1.0; rows * q], vec![2.0; rows * q]);
                dense.mul_into(&window, &mut a);
                sparse.view().mul_into(&window[7 * q..], &mut b);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{rows} rows, {q} channels");
            }
        }
        // Every term −0: the sparse sum is −0, and so must the dense one be.
        let mut m = Matrix::from_fn(3, 40, |_, _| Rational::one());
        let mut y = [1.0; 3];
        let dense = |m: &Matrix, q| DenseDifference::new(&OwnedSparse::from_exact(m), q);
        dense(&m, 1).expect("no zero entry").mul_into(&[-0.0; 40], &mut y);
        assert!(y.iter().all(|v| *v == 0.0 && v.is_sign_negative()), "{y:?}");
        // A zero entry, a table that is not E ⊗ I_q, or a short window keeps the sparse product.
        let two_channels = m.kron(&Matrix::identity(2));
        assert!(dense(&two_channels, 2).is_some());
        assert!(dense(&two_channels, 1).is_none());
        assert!(dense(&m, 3).is_none());
        m[(1, 7)] = Rational::zero();
        assert!(dense(&m, 1).is_none());
        assert!(dense(&m.kron(&Matrix::identity(2)), 2).is_none());
        assert!(dense(&Matrix::from_fn(3, 31, |_, _| Rational::one()), 1).is_none());
    }
}
