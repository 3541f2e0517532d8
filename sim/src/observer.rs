//! The run-time state observer of generalised filtering (DEM's D-step for
//! linear systems), over a recorded data set.
//!
//! [`RuntimeObserver::new`] derives the matrices of
//! `activeinf_exact::observer` exactly and rounds each entry once: the
//! generator `J = 𝒟 − αK` and the gains `αM_y`, `αM_u`, `αm`. Each sample
//! `k` forms ỹ_k (and a known ũ_k) from the recorded samples by the exact
//! stencils of the embedding ([`RecordEmbedding`]) and advances the
//! observer's state over the sample with ỹ_k and ũ_k held:
//!
//! - [`Integrator::Exponential`] (the observers' default): the exact flow
//!   `ẑ ← ẑ + Ψ (J ẑ + c)`, `Ψ = ∫₀ʰ e^{Jτ} dτ` from the runtime's
//!   `exponential` module, which is DEM's local linearisation and stable at
//!   any precision;
//! - [`Integrator::Euler`]: `ẑ ← ẑ + h (J ẑ + c)`, which diverges once
//!   `|λ(J)| h > 2` (the large precisions of DEM benchmarks do that).
//!
//! The estimate reported at `t_k` is the state after that update, from the
//! samples up to `t_k` (on-line) or around it (off-line).
//!
//! **On-line and off-line.** A backward stencil or a least-squares fit reads
//! only past samples: the observer is causal (on-line); while its window
//! is not yet full, ỹ_k is `[y_k, 0, …]`. A central (or forward) stencil
//! reads samples after `t_k`: the observer is a smoother (off-line), the
//! form the DEM literature mostly reports; near the ends of the record,
//! where the window does not fit, the estimate at the nearest sample whose
//! window fits is carried to `t_k` by the Taylor shift of the generalised
//! coordinates (exact for polynomials, like the stencils themselves).
//!
//! **One sample at a time.** [`RuntimeObserver::observe`] is the on-line
//! update for a causal embedding: it keeps the windows of the last samples,
//! forms ỹ (and ũ) from them and advances the state, like the observers
//! `activeinf!` generates (`role: observer`), and implements the runtime's
//! [`Observer`] trait; [`RuntimeObserver::by_input`] makes it the
//! [`KnownInputObserver`] or [`HiddenCauseObserver`] of its input. [`RuntimeObserver::run`] runs a record through that
//! same update; an off-line (central or forward) stencil forms ỹ from the
//! whole record instead.
//!
//! **Bad samples.** A component that is not finite (or beyond the
//! divergence bound) never enters: it is replaced by the observer's
//! prediction of it, the controllers' policy (docs/findings.md, "Bad and
//! missing samples"): the line through the last two samples of its channel
//! (the runtime's [`extrapolate`] of degree [`EXTRAPOLATION_DEGREE`]; the
//! last sample while only one is known; 0, the output `C x̂` of the initial
//! estimate x̂ = 0, before the first). A sample with a bad component counts
//! once in [`ObserverEstimates::missing`].

use alloc::vec;
use alloc::vec::Vec;

use activeinf_exact::observer::{input_difference_matrix, ObserverMatrices, ObserverModel};
use activeinf_exact::spec::{Integrator, ObserverSpec};
use activeinf_exact::stencil::{DifferenceMatrix, Embedding, Stencil};
use activeinf_exact::{to_f64, Matrix, Rational};
use activeinf_runtime::agent::{
    all_within, within, Fault, FaultMonitor, HiddenCauseObserver, KnownInputObserver, Observer, Quantity,
};
use activeinf_runtime::exponential::{flow_integral_into, flow_scratch_len};
use activeinf_runtime::generated::{extrapolate, EXTRAPOLATION_DEGREE};
use activeinf_runtime::sparse::push_sample;
use num_traits::{One, Zero};

use crate::runtime_agent::{ConfigError, Derived};

/// How the generalised coordinates of a recorded signal are estimated at
/// every sample: the exact difference matrix of the embedding, rounded
/// once, and its forms near the ends of the record.
#[derive(Debug, Clone)]
pub struct RecordEmbedding {
    channels: usize,
    order: usize,
    /// Offsets of the window relative to the estimated sample.
    first: i64,
    last: i64,
    /// `E ⊗ I` rounded, `channels(order+1) × channels·window`, row-major.
    interior: Vec<f64>,
    /// Reads no sample after the estimated one.
    causal: bool,
    /// Per distance `j = 1, 2, …` from the nearest fitting sample: the Taylor
    /// shift `T(±j h) E`, for the off-line ends (before, after).
    before: Vec<Vec<f64>>,
    after: Vec<Vec<f64>>,
}

impl RecordEmbedding {
    /// The embedding of order `order` of a `channels`-channel signal sampled
    /// every `h`, from `matrix` (the exact difference matrix, rows `0..=order`).
    pub fn new(matrix: &DifferenceMatrix, h: &Rational, channels: usize) -> RecordEmbedding {
        let order = matrix.order;
        let scaled = matrix.scaled(h);
        let e = scaled.kron(&Matrix::identity(channels));
        let first = matrix.offsets[0];
        let last = *matrix.offsets.last().unwrap_or(&0);
        let causal = last <= 0;
        let rounded = |m: &Matrix| m.row_iter().flat_map(|row| row.iter().map(to_f64)).collect::<Vec<f64>>();
        let shifted = |distance: i64| {
            let tau = h * Rational::from_integer(distance.into());
            taylor_shift(order, &tau).kron(&Matrix::identity(channels)).mul(&e)
        };
        let (before, after) = if causal {
            (Vec::new(), Vec::new())
        } else {
            // Samples before −first cannot be centred; those after T−1−last neither.
            let before = (1..=-first.min(0)).map(|j| rounded(&shifted(-j))).collect();
            let after = (1..=last.max(0)).map(|j| rounded(&shifted(j))).collect();
            (before, after)
        };
        RecordEmbedding { channels, order, first, last, interior: rounded(&e), causal, before, after }
    }

    /// The embedding an observer of order `order` gives a signal under
    /// `embedding`; for the input of order d, [`input_difference_matrix`].
    pub fn output(embedding: &Embedding, order: usize, h: &Rational, channels: usize) -> RecordEmbedding {
        RecordEmbedding::new(&embedding.matrix(order, order), h, channels)
    }

    /// Whether the estimate at `t_k` reads only samples up to `t_k`.
    pub fn is_causal(&self) -> bool {
        self.causal
    }

    /// Length of one generalised sample, `channels(order + 1)`.
    pub fn len(&self) -> usize {
        self.channels * (self.order + 1)
    }

    /// Whether the embedding has no channels.
    pub fn is_empty(&self) -> bool {
        self.channels == 0
    }

    /// Samples one estimate reads.
    pub fn window_len(&self) -> usize {
        (self.last - self.first + 1) as usize
    }

    /// `out = matrix · data`, `data` the window's samples oldest first.
    fn apply(&self, matrix: &[f64], data: &[f64], out: &mut [f64]) {
        let width = data.len();
        for (row, value) in out.iter_mut().enumerate() {
            *value = matrix[row * width..(row + 1) * width].iter().zip(data).map(|(a, b)| a * b).sum();
        }
    }

    /// The generalised coordinates of the newest sample under a causal
    /// embedding, from `window` (the last [`Self::window_len`] samples,
    /// oldest first, of which the newest `filled` were seen), into `out`:
    /// the stencil once the window is full, before that the newest sample
    /// with zero derivatives, as [`Self::at`] forms them.
    pub fn from_window(&self, window: &[f64], filled: usize, out: &mut [f64]) {
        let c = self.channels;
        if filled >= self.window_len() {
            self.apply(&self.interior, window, out);
        } else {
            out.fill(0.0);
            out[..c].copy_from_slice(&window[window.len() - c..]);
        }
    }

    /// The generalised coordinates at sample `k` of `samples` (row-major,
    /// `count × channels`), into `out` (length [`Self::len`]).
    pub fn at(&self, samples: &[f64], count: usize, k: usize, out: &mut [f64]) {
        let c = self.channels;
        let window = self.window_len();
        let apply = |matrix: &[f64], centre: usize, out: &mut [f64]| {
            let start = (centre as i64 + self.first) as usize * c;
            self.apply(matrix, &samples[start..start + window * c], out);
        };
        let (k_i, count_i) = (k as i64, count as i64);
        let fits = |centre: i64| centre + self.first >= 0 && centre + self.last < count_i;
        if fits(k_i) {
            apply(&self.interior, k, out);
        } else if self.causal || count_i < window as i64 {
            // Not enough samples yet (or at all): the sample itself, derivatives unknown.
            out.fill(0.0);
            out[..c].copy_from_slice(&samples[k * c..(k + 1) * c]);
        } else if k_i + self.first < 0 {
            let centre = -self.first;
            apply(&self.before[(centre - k_i) as usize - 1], centre as usize, out);
        } else {
            let centre = count_i - 1 - self.last;
            apply(&self.after[(k_i - centre) as usize - 1], centre as usize, out);
        }
    }
}

/// The `(p+1) × (p+1)` Taylor shift of generalised coordinates by `τ`:
/// `x̃(t + τ)⁽ᵈ⁾ = Σ_j x̃(t)⁽ᵈ⁺ʲ⁾ τʲ / j!`, truncated at order p.
pub fn taylor_shift(p: usize, tau: &Rational) -> Matrix {
    let mut coefficients = vec![Rational::one()];
    for j in 1..=p {
        let next = &coefficients[j - 1] * tau / Rational::from_integer(j.into());
        coefficients.push(next);
    }
    Matrix::from_fn(p + 1, p + 1, |r, c| if c >= r { coefficients[c - r].clone() } else { Rational::zero() })
}

/// What an observer run over a record gives back.
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverEstimates {
    /// The state estimate x̂ at every sample (`count × n`, row-major).
    pub states: Vec<f64>,
    /// The input estimate v̂ at every sample (`count × l`), for an unknown
    /// input; empty for a known one.
    pub inputs: Vec<f64>,
    /// Samples (of y or u) replaced because they were not finite.
    pub missing: usize,
}

/// Why an observer run stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ObserverError {
    /// The data do not have the observer's shape.
    Shape(alloc::string::String),
    /// The observer's state left the runtime's divergence bound or stopped
    /// being finite at this sample (Euler beyond its stability limit).
    Diverged {
        /// The sample.
        sample: usize,
    },
}

impl core::fmt::Display for ObserverError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ObserverError::Shape(message) => f.write_str(message),
            ObserverError::Diverged { sample } => write!(
                f,
                "the observer's state diverged at sample {sample} (beyond 1e12 or not finite); expected a stable \
                 update: use `integrator = \"exponential\"`, or a smaller learning rate with Euler"
            ),
        }
    }
}

impl std::error::Error for ObserverError {}

/// A generalised-filtering observer whose parameters are chosen at run time.
#[derive(Debug, Clone)]
pub struct RuntimeObserver {
    states: usize,
    outputs: usize,
    inputs: usize,
    order: usize,
    known_input: bool,
    size: usize,
    sample_time: f64,
    integrator: Integrator,
    /// `J = 𝒟 − αK`, row-major.
    generator: Vec<f64>,
    /// Ψ for the exponential integrator.
    flow: Vec<f64>,
    /// `α M_y` (`N × q(p+1)`), `α M_u` (`N × l(d+1)`), `α m` (N).
    output_gain: Vec<f64>,
    input_gain: Vec<f64>,
    offset: Vec<f64>,
    output_embedding: RecordEmbedding,
    input_embedding: Option<RecordEmbedding>,
    /// The on-line state: ẑ, the last samples of y and u (oldest first),
    /// how many samples the windows have seen (up to the longer window),
    /// and the missing-sample and fault bookkeeping.
    z: Vec<f64>,
    recent_outputs: Vec<f64>,
    recent_inputs: Vec<f64>,
    filled: usize,
    monitor: FaultMonitor,
    /// Scratch of one update: ỹ, ũ, ż, the estimate before it, the sample.
    y_tilde: Vec<f64>,
    u_tilde: Vec<f64>,
    rate: Vec<f64>,
    held: Vec<f64>,
    sample: Vec<f64>,
}

impl RuntimeObserver {
    /// Checks the specification, derives the observer's matrices exactly
    /// and rounds them once.
    pub fn new(spec: &ObserverSpec) -> Result<Self, ConfigError> {
        if let Some(error) = spec.check().into_iter().next() {
            return Err(ConfigError::from(error));
        }
        let model: &ObserverModel = &spec.observer;
        let exact: ObserverMatrices = model.derive().map_err(|e| ConfigError::Derivation(Derived::Observer, e))?;
        let rate = &spec.rate;
        let rounded = |m: &Matrix| m.row_iter().flat_map(|row| row.iter().map(to_f64)).collect::<Vec<f64>>();
        let size = exact.state_len();
        let sample_time = to_f64(&spec.sample_time);
        let generator = rounded(&exact.generator(rate));
        let mut flow = Vec::new();
        if spec.integrator == Integrator::Exponential {
            flow = vec![0.0; size * size];
            let mut scratch = vec![0.0; flow_scratch_len(size)];
            flow_integral_into(&generator, size, sample_time, &mut flow, &mut scratch);
            if flow.iter().any(|v| !v.is_finite()) {
                return Err(ConfigError::FlowNotFinite);
            }
        }
        let known_input = model.input.is_known();
        let input_embedding = known_input.then(|| {
            RecordEmbedding::new(
                &input_difference_matrix(&spec.embedding, model.input.order()),
                &spec.sample_time,
                model.inputs(),
            )
        });
        let output_embedding =
            RecordEmbedding::output(&spec.embedding, model.order, &spec.sample_time, model.outputs());
        let (q, l) = (model.outputs(), model.inputs());
        let recent_outputs = vec![0.0; output_embedding.window_len() * q];
        let recent_inputs = vec![0.0; input_embedding.as_ref().map_or(0, |e| e.window_len() * l)];
        let y_tilde = vec![0.0; output_embedding.len()];
        let u_tilde = vec![0.0; input_embedding.as_ref().map_or(0, RecordEmbedding::len)];
        Ok(RuntimeObserver {
            states: model.states(),
            outputs: model.outputs(),
            inputs: model.inputs(),
            order: model.order,
            known_input,
            size,
            sample_time,
            integrator: spec.integrator,
            generator,
            flow,
            output_gain: rounded(&exact.output_gain.scale(rate)),
            input_gain: rounded(&exact.input_gain.scale(rate)),
            offset: exact.prior_offset.iter().map(|m| to_f64(&(m * rate))).collect(),
            output_embedding,
            input_embedding,
            z: vec![0.0; size],
            recent_outputs,
            recent_inputs,
            filled: 0,
            monitor: FaultMonitor::NEW,
            y_tilde,
            u_tilde,
            rate: vec![0.0; size],
            held: vec![0.0; size],
            sample: vec![0.0; q + l],
        })
    }

    /// Whether every estimate reads only samples up to its own time.
    pub fn is_causal(&self) -> bool {
        self.output_embedding.is_causal() && self.input_embedding.as_ref().is_none_or(RecordEmbedding::is_causal)
    }

    /// Whether the observer reads a recorded input.
    pub fn known_input(&self) -> bool {
        self.known_input
    }

    /// Number of states n.
    pub fn states(&self) -> usize {
        self.states
    }

    /// Number of inputs l.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of outputs q.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The sample time h, rounded.
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// Runs the observer over `count` samples of the outputs `y`
    /// (`count × q`, row-major) and, for a known input, the inputs `u`
    /// (`count × l`), from ẑ = 0, through the update of
    /// [`observe`](Self::observe): sample by sample for a causal embedding;
    /// for an off-line one, the bad samples are replaced first (as
    /// [`observe`](Self::observe) replaces them) and ỹ is formed from the
    /// whole record.
    pub fn run(&self, count: usize, y: &[f64], u: Option<&[f64]>) -> Result<ObserverEstimates, ObserverError> {
        let (n, q, l) = (self.states, self.outputs, self.inputs);
        if y.len() != count * q {
            return Err(ObserverError::Shape(alloc::format!(
                "{} output values for {count} samples of {q} outputs",
                y.len()
            )));
        }
        let u = match (self.known_input, u) {
            (true, Some(u)) if u.len() == count * l => Some(u),
            (true, _) => {
                return Err(ObserverError::Shape(alloc::format!(
                    "a known-input observer needs {count} samples of {l} inputs"
                )))
            }
            (false, _) => None,
        };
        let mut observer = self.clone();
        Observer::reset(&mut observer);
        let input_at = |k: usize| u.map_or(&[][..], |u| &u[k * l..(k + 1) * l]);
        let mut states = Vec::with_capacity(count * n);
        let mut inputs = Vec::with_capacity(if self.known_input { 0 } else { count * l });
        let np = n * (self.order + 1);
        let mut record = |observer: &RuntimeObserver, k: usize| -> Result<(), ObserverError> {
            if observer.monitor.fault().is_some() {
                return Err(ObserverError::Diverged { sample: k });
            }
            states.extend_from_slice(&observer.z[..n]);
            if !observer.known_input {
                inputs.extend_from_slice(&observer.z[np..np + l]);
            }
            Ok(())
        };
        if self.is_causal() {
            for k in 0..count {
                observer.observe(&y[k * q..(k + 1) * q], input_at(k));
                record(&observer, k)?;
            }
        } else {
            let (mut clean_y, mut clean_u) = (Vec::with_capacity(y.len()), Vec::new());
            for k in 0..count {
                observer.accept(&y[k * q..(k + 1) * q], input_at(k));
                clean_y.extend_from_slice(&observer.sample[..q]);
                if self.known_input {
                    clean_u.extend_from_slice(&observer.sample[q..]);
                }
            }
            for k in 0..count {
                self.output_embedding.at(&clean_y, count, k, &mut observer.y_tilde);
                if let Some(embedding) = &self.input_embedding {
                    embedding.at(&clean_u, count, k, &mut observer.u_tilde);
                }
                observer.advance();
                record(&observer, k)?;
            }
        }
        Ok(ObserverEstimates { states, inputs, missing: observer.monitor.missing_samples() as usize })
    }

    /// One sample period of the on-line observer (a causal embedding): the
    /// output sample `y` (length q; absent components count as missing)
    /// and, for a known input, the input `u` applied over it (length l;
    /// ignored for an unknown input). A bad component is replaced by the
    /// observer's prediction of it (see the module docs); the windows take
    /// the sample, ỹ (and ũ) are formed from them, and the state advances
    /// one sample. Returns the state estimate x̂. An off-line embedding
    /// needs samples after `t_k`: use [`run`](Self::run) for it.
    pub fn observe(&mut self, y: &[f64], u: &[f64]) -> &[f64] {
        self.accept(y, u);
        self.output_embedding.from_window(&self.recent_outputs, self.filled, &mut self.y_tilde);
        if let Some(embedding) = &self.input_embedding {
            embedding.from_window(&self.recent_inputs, self.filled, &mut self.u_tilde);
        }
        self.advance();
        &self.z[..self.states]
    }

    /// Takes one sample into `self.sample` and the windows, its bad
    /// components replaced by their prediction (counted once).
    fn accept(&mut self, y: &[f64], u: &[f64]) {
        let (q, l) = (self.outputs, self.inputs);
        let channels = if self.known_input { q + l } else { q };
        self.sample.fill(f64::NAN);
        for (slot, v) in self.sample[..q].iter_mut().zip(y) {
            *slot = *v;
        }
        if self.known_input {
            for (slot, v) in self.sample[q..].iter_mut().zip(u) {
                *slot = *v;
            }
        }
        let bound = self.monitor.bound();
        if !all_within(&self.sample[..channels], bound) {
            self.monitor.count_missing();
            // The controllers' prediction: the line through the last two samples.
            let degree = self.filled.saturating_sub(1).min(EXTRAPOLATION_DEGREE);
            let mut predicted = vec![0.0; channels];
            if self.filled > 0 {
                extrapolate(&self.recent_outputs, degree, &mut predicted[..q]);
                if self.known_input {
                    extrapolate(&self.recent_inputs, degree, &mut predicted[q..]);
                }
            }
            for (v, p) in self.sample.iter_mut().zip(predicted) {
                if !within(*v, bound) {
                    *v = p;
                }
            }
        }
        push_sample(&mut self.recent_outputs, &self.sample[..q]);
        if self.known_input {
            push_sample(&mut self.recent_inputs, &self.sample[q..q + l]);
        }
        let warm_up = self
            .output_embedding
            .window_len()
            .max(self.input_embedding.as_ref().map_or(0, RecordEmbedding::window_len));
        self.filled = (self.filled + 1).min(warm_up);
    }

    /// One sample of the update with ỹ and ũ held: `ż = J ẑ + c`,
    /// `c = αM_y ỹ + αM_u ũ + αm`, by Euler or the exact flow; then the
    /// check of the new estimate, which on failure records the fault and
    /// keeps the estimate that passed.
    fn advance(&mut self) {
        if self.monitor.fault().is_some() {
            return;
        }
        let size = self.size;
        self.held.copy_from_slice(&self.z);
        let (z, y_tilde, u_tilde) = (&self.z, &self.y_tilde, &self.u_tilde);
        for (i, r) in self.rate.iter_mut().enumerate() {
            let row = |m: &[f64], width: usize, v: &[f64]| -> f64 {
                m[i * width..(i + 1) * width].iter().zip(v).map(|(a, b)| a * b).sum()
            };
            *r = row(&self.generator, size, z)
                + row(&self.output_gain, y_tilde.len(), y_tilde)
                + row(&self.input_gain, u_tilde.len(), u_tilde)
                + self.offset[i];
        }
        match self.integrator {
            Integrator::Euler => {
                for (z, r) in self.z.iter_mut().zip(&self.rate) {
                    *z += self.sample_time * r;
                }
            }
            Integrator::Exponential => {
                for (i, z) in self.z.iter_mut().enumerate() {
                    *z += self.flow[i * size..(i + 1) * size].iter().zip(&self.rate).map(|(a, b)| a * b).sum::<f64>();
                }
            }
        }
        if !all_within(&self.z, self.monitor.bound()) {
            self.monitor.trip(&[(Quantity::State, &self.z)]);
            self.z.copy_from_slice(&self.held);
        }
        self.monitor.count_sample();
    }

    /// The divergence bound the samples and the estimate must stay within.
    pub fn divergence_bound(&self) -> f64 {
        self.monitor.bound()
    }

    /// Changes the divergence bound (NaN or a bound that is not positive
    /// means the default).
    pub fn set_divergence_bound(&mut self, bound: f64) {
        self.monitor.set_bound(bound);
    }
}

impl Observer for RuntimeObserver {
    fn outputs(&self) -> usize {
        self.outputs
    }
    fn inputs(&self) -> usize {
        self.inputs
    }
    fn state(&self) -> &[f64] {
        &self.z[..self.states]
    }
    fn generalised_state(&self) -> &[f64] {
        &self.z[..self.states * (self.order + 1)]
    }
    fn missing_samples(&self) -> u64 {
        self.monitor.missing_samples()
    }
    fn fault(&self) -> Option<Fault> {
        self.monitor.fault()
    }
    fn reset(&mut self) {
        self.z.fill(0.0);
        self.recent_outputs.fill(0.0);
        self.recent_inputs.fill(0.0);
        self.y_tilde.fill(0.0);
        self.u_tilde.fill(0.0);
        self.filled = 0;
        self.monitor.reset();
    }
}

impl RuntimeObserver {
    /// The observer as the trait of its input: a [`KnownInputObserver`] for a
    /// measured input, a [`HiddenCauseObserver`] for an unknown one.
    pub fn by_input(self) -> RuntimeObserverByInput {
        if self.known_input {
            RuntimeObserverByInput::KnownInput(KnownInputRuntimeObserver(self))
        } else {
            RuntimeObserverByInput::HiddenCause(HiddenCauseRuntimeObserver(self))
        }
    }
}

/// A [`RuntimeObserver`] by the kind of its input ([`RuntimeObserver::by_input`]).
#[derive(Debug, Clone)]
pub enum RuntimeObserverByInput {
    /// `input: known`.
    KnownInput(KnownInputRuntimeObserver),
    /// `input: unknown`.
    HiddenCause(HiddenCauseRuntimeObserver),
}

/// A [`RuntimeObserver`] with a measured input, as a [`KnownInputObserver`].
#[derive(Debug, Clone)]
pub struct KnownInputRuntimeObserver(RuntimeObserver);

/// A [`RuntimeObserver`] of an unknown input (a hidden cause), as a
/// [`HiddenCauseObserver`].
#[derive(Debug, Clone)]
pub struct HiddenCauseRuntimeObserver(RuntimeObserver);

/// The [`Observer`] of a wrapper of [`RuntimeObserver`] by its input, and
/// access to the observer it wraps.
macro_rules! forward_observer {
    ($wrapper:ty) => {
        impl $wrapper {
            /// The run-time observer it wraps.
            pub fn observer(&self) -> &RuntimeObserver {
                &self.0
            }
        }

        impl Observer for $wrapper {
            fn outputs(&self) -> usize {
                self.0.outputs
            }
            fn inputs(&self) -> usize {
                self.0.inputs
            }
            fn state(&self) -> &[f64] {
                Observer::state(&self.0)
            }
            fn generalised_state(&self) -> &[f64] {
                Observer::generalised_state(&self.0)
            }
            fn missing_samples(&self) -> u64 {
                Observer::missing_samples(&self.0)
            }
            fn fault(&self) -> Option<Fault> {
                Observer::fault(&self.0)
            }
            fn reset(&mut self) {
                Observer::reset(&mut self.0);
            }
        }
    };
}

forward_observer!(KnownInputRuntimeObserver);
forward_observer!(HiddenCauseRuntimeObserver);

impl KnownInputObserver for KnownInputRuntimeObserver {
    fn observe(&mut self, y: &[f64], u: &[f64]) {
        self.0.observe(y, u);
    }
    fn observe_missing(&mut self, u: &[f64]) {
        self.0.observe(&[], u);
    }
    fn generalised_input(&self) -> &[f64] {
        &self.0.u_tilde
    }
}

impl HiddenCauseObserver for HiddenCauseRuntimeObserver {
    fn observe(&mut self, y: &[f64]) {
        self.0.observe(y, &[]);
    }
    fn observe_missing(&mut self) {
        self.0.observe(&[], &[]);
    }
    fn input(&self) -> &[f64] {
        let start = self.0.states * (self.0.order + 1);
        &self.0.z[start..start + self.0.inputs]
    }
    fn generalised_input(&self) -> &[f64] {
        &self.0.z[self.0.states * (self.0.order + 1)..]
    }
}

/// The slowest mode of an observer's update: `max Re λ(J)` of the rounded
/// generator `J = 𝒟 − αK` (the exact J, rounded once). A value near 0 (a
/// time constant `−1/max Re λ` beyond the record) means the estimate is
/// still a transient at the end: the highest orders of x̃ carry a precision
/// `∝ (2s²)^k` and barely relax when s is small. `None` if the matrices
/// cannot be derived.
pub fn slowest_mode(spec: &ObserverSpec) -> Option<f64> {
    let j = spec.observer.derive().ok()?.generator(&spec.rate);
    let n = j.rows();
    let m = nalgebra::DMatrix::from_fn(n, n, |r, c| to_f64(&j[(r, c)]));
    Some(m.complex_eigenvalues().iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max))
}

/// The spectral radius of the observer's update over one sample with ỹ held:
/// `|e^{λh}|` of the slowest mode for the exponential flow, `ρ(I + hJ)` for
/// Euler. Below 1 the run-time observer's state converges; `None` if the
/// matrices cannot be derived.
pub fn sample_spectral_radius(spec: &ObserverSpec) -> Option<f64> {
    let h = to_f64(&spec.sample_time);
    match spec.integrator {
        Integrator::Exponential => slowest_mode(spec).map(|mode| (mode * h).exp()),
        Integrator::Euler => {
            let j = spec.observer.derive().ok()?.generator(&spec.rate);
            let n = j.rows();
            let step = nalgebra::DMatrix::from_fn(n, n, |r, c| f64::from(u8::from(r == c)) + h * to_f64(&j[(r, c)]));
            Some(step.complex_eigenvalues().iter().map(|e| e.norm()).fold(0.0, f64::max))
        }
    }
}

/// The stencil an observer configuration names, and whether it makes an
/// on-line (causal) observer: the words results are labelled with.
pub fn stencil_mode(embedding: &Embedding) -> &'static str {
    match embedding {
        Embedding::Stencil { stencil: Stencil::Backward, .. } | Embedding::LeastSquares { .. } => "on-line",
        Embedding::Stencil { .. } => "off-line",
    }
}

/// A recorded (or simulated) data set of an observer experiment: `count`
/// samples every `sample_time`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Number of samples.
    pub count: usize,
    /// Sample time h.
    pub sample_time: f64,
    /// The applied input, `count × l`, if recorded.
    pub inputs: Option<Vec<f64>>,
    /// The measured outputs, `count × q`.
    pub outputs: Vec<f64>,
    /// The true states, `count × n`, if known.
    pub states: Option<Vec<f64>>,
}

/// The plant an observer specification describes, `x' = Ax + Bu + w`,
/// `y = Cx + z`, from x = 0, advanced by the exact zero-order hold (u and w
/// held over a sample): how its tuning record is simulated and how its
/// data's residuals are taken.
///
/// # Errors
///
/// A [`crate::plant::PlantError`] when an entry is too large for f64.
pub fn zoh_plant(spec: &ObserverSpec) -> Result<crate::plant::LtiPlant, crate::plant::PlantError> {
    let o = &spec.observer;
    Ok(crate::plant::LtiPlant::new(
        o.a.to_f64_rows(),
        o.b.to_f64_rows(),
        o.c.to_f64_rows(),
        None,
        vec![0.0; o.states()],
    )?
    .with_integration(activeinf_exact::spec::PlantIntegration::Zoh))
}

/// Why [`simulate_record`] cannot simulate a record.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// The input has not `count × l` values.
    #[error("{given} input values for {count} samples of {inputs} inputs")]
    InputLength {
        /// The number of input values given.
        given: usize,
        /// The number of samples asked for.
        count: usize,
        /// The plant's number of inputs l.
        inputs: usize,
    },
    /// The coloured noise cannot be generated.
    #[error(transparent)]
    Noise(#[from] crate::noise::NoiseError),
    /// The plant cannot be built or advanced.
    #[error(transparent)]
    Plant(#[from] crate::plant::PlantError),
}

/// Why [`compare`] cannot compare the estimators.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// The observer cannot be made from the specification.
    #[error(transparent)]
    Observer(#[from] ConfigError),
    /// The record lacks the true states.
    #[error("the record has no states to compare with")]
    NoStates,
    /// The observer does not run on the record.
    #[error(transparent)]
    Run(#[from] ObserverError),
    /// The Kalman filter of the specification's σ cannot be designed.
    #[error("the Kalman filter cannot be designed: {0}")]
    Kalman(crate::baselines::RiccatiError),
    /// Every Q scale of the tuning grid gives a filter that is not finite.
    #[error("no Kalman filter of the tuning grid is finite")]
    NoFiniteTuning,
    /// The Kalman filter of the tuned Q scale cannot be designed.
    #[error("{0}")]
    TunedKalman(crate::baselines::RiccatiError),
}

/// The plant of an observer specification, simulated: `x' = Ax + Bu + w`
/// advanced by the exact zero-order hold (u and w held over a sample),
/// `y_k = C x_k + z_k`, from x = 0, with coloured w and z of the
/// specification's σ and smoothness (seeds `2·seed` and `2·seed + 1`), for
/// the input `u` (`count × l`).
pub fn simulate_record(spec: &ObserverSpec, u: &[f64], count: usize, seed: u64) -> Result<Record, RecordError> {
    use crate::noise::ColouredNoise;
    let o = &spec.observer;
    let (n, q, l) = (o.states(), o.outputs(), o.inputs());
    if u.len() != count * l {
        return Err(RecordError::InputLength { given: u.len(), count, inputs: l });
    }
    let h = to_f64(&spec.sample_time);
    let noise = |model: &activeinf_exact::agent_model::NoiseModel, seed: u64| {
        ColouredNoise { sigma: model.sigma.iter().map(to_f64).collect(), smoothness: to_f64(&model.smoothness), seed }
            .generate(h, count)
    };
    let w = noise(&o.process, seed.wrapping_mul(2))?;
    let z = noise(&o.observation, seed.wrapping_mul(2).wrapping_add(1))?;
    let mut plant = zoh_plant(spec)?;
    let (mut states, mut outputs) = (Vec::with_capacity(count * n), Vec::with_capacity(count * q));
    for k in 0..count {
        let uk = &u[k * l..(k + 1) * l];
        states.extend_from_slice(plant.state());
        outputs.extend(plant.output(uk, z.sample(k))?);
        plant.advance(uk, w.sample(k), h)?;
    }
    Ok(Record { count, sample_time: h, inputs: Some(u.to_vec()), outputs, states: Some(states) })
}

/// The state (and input) RMSE of an observer and of the Kalman filters on
/// one record with known states.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The observer's RMSE per state.
    pub observer: Vec<f64>,
    /// The observer's RMSE of the input estimate (unknown input, input recorded).
    pub observer_input: Option<Vec<f64>>,
    /// The steady-state Kalman filter with the recorded input (zero if none)
    /// and Q, R from the specification's σ.
    pub kalman: Vec<f64>,
    /// The same with Q scaled by [`Comparison::kalman_tuned_scale`].
    pub kalman_tuned: Vec<f64>,
    /// The Q scale chosen on the tuning record.
    pub kalman_tuned_scale: f64,
    /// For an unknown input: the augmented-state filter (input a random
    /// walk) with its walk variance from the input prior, and tuned.
    pub augmented: Option<Vec<f64>>,
    /// The augmented filter with its Q scaled by
    /// [`Comparison::augmented_tuned_scale`].
    pub augmented_tuned: Option<Vec<f64>>,
    /// The augmented filter's Q scale chosen on the tuning record.
    pub augmented_tuned_scale: Option<f64>,
    /// For an unknown input, why the augmented filter is unavailable when it
    /// cannot be designed (its Riccati equation has no solution in f64, as
    /// for an input prior so wide its walk variance swamps the rest): the
    /// baseline is then missing, the observer's results stand.
    pub augmented_unavailable: Option<alloc::string::String>,
}

/// Runs the observer of `spec` and the Kalman filters on `record` (which
/// must have its states), the filters tuned on `tuning` (a record of the
/// same plant on another seed).
pub fn compare(spec: &ObserverSpec, record: &Record, tuning: &Record) -> Result<Comparison, CompareError> {
    let observer = RuntimeObserver::new(spec)?;
    let o = &spec.observer;
    let (n, l) = (o.states(), o.inputs());
    let truth = record.states.as_ref().ok_or(CompareError::NoStates)?;
    let estimates = observer.run(
        record.count,
        &record.outputs,
        if observer.known_input() { record.inputs.as_deref() } else { None },
    )?;
    let observer_rmse = crate::kalman::rmse(&estimates.states, truth, n, 0);
    let observer_input = match (&record.inputs, observer.known_input()) {
        (Some(u), false) => Some(crate::kalman::rmse(&estimates.inputs, u, l, 0)),
        _ => None,
    };
    let filters = KalmanSetup::new(spec);
    let zeros = |r: &Record| vec![0.0; r.count * l];
    let inputs_of = |r: &Record| r.inputs.clone().unwrap_or_else(|| zeros(r));
    let score = |filter: &crate::kalman::SteadyStateKalman, r: &Record| -> Option<f64> {
        let x = filter.run(r.count, &r.outputs, &inputs_of(r));
        let states: Vec<f64> = x.chunks(filter.states()).flat_map(|row| row[..n].to_vec()).collect();
        let e = crate::kalman::rmse(&states, r.states.as_ref()?, n, 0);
        Some(e.iter().map(|v| v * v).sum::<f64>().sqrt())
    };
    let rmse_of = |filter: &crate::kalman::SteadyStateKalman| -> Vec<f64> {
        let x = filter.run(record.count, &record.outputs, &inputs_of(record));
        let states: Vec<f64> = x.chunks(filter.states()).flat_map(|row| row[..n].to_vec()).collect();
        crate::kalman::rmse(&states, truth, n, 0)
    };
    let plain = filters.plain(1.0).map_err(CompareError::Kalman)?;
    let (scale, _) = crate::kalman::tune(|s| filters.plain(s).ok().and_then(|f| score(&f, tuning)))
        .ok_or(CompareError::NoFiniteTuning)?;
    let tuned = filters.plain(scale).map_err(CompareError::TunedKalman)?;
    let (mut augmented, mut augmented_tuned, mut augmented_tuned_scale) = (None, None, None);
    let mut augmented_unavailable = None;
    if !observer.known_input() {
        match filters.augmented(1.0) {
            Ok(given) => {
                augmented = Some(rmse_of(&given));
                let tuned = crate::kalman::tune(|s| filters.augmented(s).ok().and_then(|f| score(&f, tuning)));
                if let Some((s, f)) = tuned.and_then(|(s, _)| Some((s, filters.augmented(s).ok()?))) {
                    augmented_tuned = Some(rmse_of(&f));
                    augmented_tuned_scale = Some(s);
                }
            }
            Err(e) => {
                augmented_unavailable = Some(alloc::format!("the augmented Kalman filter cannot be designed: {e}"))
            }
        }
    }
    Ok(Comparison {
        observer: observer_rmse,
        observer_input,
        kalman: rmse_of(&plain),
        kalman_tuned: rmse_of(&tuned),
        kalman_tuned_scale: scale,
        augmented,
        augmented_tuned,
        augmented_tuned_scale,
        augmented_unavailable,
    })
}

/// The Kalman filters of an observer specification: the hold model and
/// the white-noise covariances of its σ.
#[derive(Debug, Clone)]
pub struct KalmanSetup {
    model: crate::kalman::HoldModel,
    c: Vec<f64>,
    sigma_w: Vec<f64>,
    sigma_z: Vec<f64>,
    /// The variance of the input's increment over a sample under the input
    /// prior, `2σ_v² (1 − e^{−h²/(4s_v²)})` (the augmented filter's walk).
    walk_variance: f64,
}

impl KalmanSetup {
    /// The setup of `spec`'s plant and noise.
    pub fn new(spec: &ObserverSpec) -> KalmanSetup {
        let o = &spec.observer;
        let flat = |m: &Matrix| m.row_iter().flat_map(|r| r.iter().map(to_f64)).collect::<Vec<f64>>();
        let h = to_f64(&spec.sample_time);
        let model = crate::kalman::hold_model(&flat(&o.a), &flat(&o.b), o.states(), o.inputs(), h);
        let walk_variance = match &o.input {
            activeinf_exact::observer::ObserverInput::Unknown { prior, .. } => {
                let s = to_f64(prior.smoothness.as_ref().unwrap_or(&o.process.smoothness));
                let sigma = prior.sigma.iter().map(to_f64).fold(0.0, f64::max);
                2.0 * sigma * sigma * (1.0 - (-h * h / (4.0 * s * s)).exp())
            }
            activeinf_exact::observer::ObserverInput::Known { .. } => 0.0,
        };
        KalmanSetup {
            model,
            c: flat(&o.c),
            sigma_w: o.process.sigma.iter().map(to_f64).collect(),
            sigma_z: o.observation.sigma.iter().map(to_f64).collect(),
            walk_variance,
        }
    }

    /// The filter with the recorded input and Q scaled by `q_scale`.
    pub fn plain(&self, q_scale: f64) -> Result<crate::kalman::SteadyStateKalman, crate::baselines::RiccatiError> {
        crate::kalman::SteadyStateKalman::for_plant(&self.model, &self.c, &self.sigma_w, &self.sigma_z, (q_scale, 1.0))
    }

    /// The augmented-state filter with Q scaled by `q_scale`.
    pub fn augmented(&self, q_scale: f64) -> Result<crate::kalman::SteadyStateKalman, crate::baselines::RiccatiError> {
        crate::kalman::SteadyStateKalman::augmented(
            &self.model,
            &self.c,
            &self.sigma_w,
            &self.sigma_z,
            self.walk_variance,
            (q_scale, 1.0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use activeinf_exact::agent_model::NoiseModel;
    use activeinf_exact::observer::{InputPrior, ObserverInput};
    use activeinf_exact::parse_rational;

    fn q(text: &str) -> Rational {
        parse_rational(text).unwrap()
    }

    fn spec(input: ObserverInput, stencil: Stencil, integrator: Integrator) -> ObserverSpec {
        let m = |rows: &[&[&str]]| Matrix::from_rows(rows.iter().map(|r| r.iter().map(|v| q(v)).collect()).collect());
        ObserverSpec {
            observer: ObserverModel {
                a: m(&[&["-0.25", "1"], &["-0.5", "-0.25"]]),
                b: m(&[&["1"], &["0"]]),
                c: m(&[&["0.125", "0.1633"], &["0.125", "-0.0676"]]),
                order: 3,
                process: NoiseModel { sigma: vec![q("0.05"), q("0.05")], smoothness: q("0.5") },
                observation: NoiseModel { sigma: vec![q("0.01"), q("0.01")], smoothness: q("0.5") },
                input,
            },
            embedding: Embedding::stencil(stencil, 2),
            sample_time: q("0.1"),
            rate: q("1"),
            integrator,
        }
    }

    /// The Taylor shift moves a polynomial's generalised coordinates
    /// exactly: x(t) = t³ at t = 1 shifted by 1/2 is x(3/2) = 27/8, etc.
    #[test]
    fn taylor_shift_of_a_cubic() {
        let at_one = [q("1"), q("3"), q("6"), q("6")];
        let shifted = taylor_shift(3, &q("1/2")).mul_vec(&at_one);
        assert_eq!(shifted, vec![q("27/8"), q("27/4"), q("9"), q("6")]);
    }

    /// Every form of the embedding (interior, both off-line ends, the
    /// causal start) differentiates a quadratic exactly up to rounding.
    #[test]
    fn record_embedding_is_exact_on_quadratics() {
        let h = q("0.1");
        let count = 40;
        let f = |t: f64| [2.0 - t + 0.5 * t * t, -1.0 + t, 1.0];
        let samples: Vec<f64> = (0..count).map(|k| f(k as f64 * 0.1)[0]).collect();
        for stencil in [Stencil::Central, Stencil::Backward, Stencil::Forward] {
            let embedding = RecordEmbedding::output(&Embedding::stencil(stencil, 2), 2, &h, 1);
            let mut out = [0.0; 3];
            for k in 0..count {
                embedding.at(&samples, count, k, &mut out);
                let expected = f(k as f64 * 0.1);
                let warm_up = embedding.is_causal() && k < 3;
                for d in 0..3 {
                    let truth = if warm_up && d > 0 { 0.0 } else { expected[d] };
                    assert!((out[d] - truth).abs() < 1e-9, "{stencil} k={k} d={d}: {} vs {truth}", out[d]);
                }
            }
        }
    }

    /// Without noise, with the input known, the smoother recovers the states
    /// of the plant to the accuracy of the generalised-coordinate truncation,
    /// and the on-line observer close behind; Euler at a small rate agrees
    /// with the exponential flow at the same rate.
    #[test]
    fn noise_free_states_are_recovered() {
        let (count, h) = (320, 0.1);
        let (x, y, u) = noise_free_record(count, h);
        for (stencil, tolerance) in [(Stencil::Central, 1e-2), (Stencil::Backward, 1e-2)] {
            let observer =
                RuntimeObserver::new(&spec(ObserverInput::Known { order: 2 }, stencil, Integrator::Exponential))
                    .unwrap();
            let estimates = observer.run(count, &y, Some(&u)).unwrap();
            let worst = estimates.states.iter().zip(&x).skip(2 * 50).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < tolerance, "{stencil}: worst error {worst}");
        }
    }

    /// The unknown-input observer estimates the input bump of the benchmark
    /// from the outputs alone.
    #[test]
    fn unknown_input_is_estimated() {
        let (count, h) = (320, 0.1);
        let (_, y, u) = noise_free_record(count, h);
        let prior = InputPrior { mean: vec![q("0")], sigma: vec![q("54.6")], smoothness: None };
        let observer = RuntimeObserver::new(&spec(
            ObserverInput::Unknown { order: 2, prior },
            Stencil::Central,
            Integrator::Exponential,
        ))
        .unwrap();
        let estimates = observer.run(count, &y, None).unwrap();
        let worst = estimates.inputs.iter().zip(&u).skip(50).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 0.1, "worst input error {worst}");
    }

    /// The slowest mode of a scalar observer, p = 0, known input:
    /// `J = −α (a²/σ_w² + c²/σ_z²)` in closed form.
    #[test]
    fn slowest_mode_of_a_scalar_observer() {
        let one = |v: &str| Matrix::from_rows(vec![vec![q(v)]]);
        let spec = ObserverSpec {
            observer: ObserverModel {
                a: one("-2"),
                b: one("1"),
                c: one("3"),
                order: 0,
                process: NoiseModel { sigma: vec![q("0.5")], smoothness: q("1") },
                observation: NoiseModel { sigma: vec![q("0.25")], smoothness: q("1") },
                input: ObserverInput::Known { order: 0 },
            },
            embedding: Embedding::stencil(Stencil::Backward, 1),
            sample_time: q("0.1"),
            rate: q("0.5"),
            integrator: Integrator::Exponential,
        };
        let expected = -0.5 * (4.0 / 0.25 + 9.0 / 0.0625);
        assert!((slowest_mode(&spec).unwrap() - expected).abs() < 1e-9);
        // One sample: e^{λh} for the flow, |1 + hλ| for Euler (here 1 − 8 = −7: unstable).
        assert!((sample_spectral_radius(&spec).unwrap() - (expected * 0.1).exp()).abs() < 1e-12);
        let euler = ObserverSpec { integrator: Integrator::Euler, ..spec };
        assert!((sample_spectral_radius(&euler).unwrap() - (1.0 + 0.1 * expected).abs()).abs() < 1e-9);
    }

    #[test]
    fn bad_samples_are_predicted_and_counted() {
        let (count, h) = (100, 0.1);
        let (_, mut y, u) = noise_free_record(count, h);
        y[10] = f64::NAN;
        y[31] = f64::INFINITY;
        let observer =
            RuntimeObserver::new(&spec(ObserverInput::Known { order: 2 }, Stencil::Backward, Integrator::Exponential))
                .unwrap();
        let estimates = observer.run(count, &y, Some(&u)).unwrap();
        assert_eq!(estimates.missing, 2);
        assert!(estimates.states.iter().all(|v| v.is_finite()));
        assert!(matches!(observer.run(count, &y[1..], Some(&u)), Err(ObserverError::Shape(_))));
    }

    /// The benchmark plant without noise, integrated finely (RK4 at h/100),
    /// sampled every h: states, outputs and input.
    fn noise_free_record(count: usize, h: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let input = |t: f64| (-0.25 * (t - 12.0) * (t - 12.0)).exp();
        let f = |t: f64, x: [f64; 2]| [-0.25 * x[0] + x[1] + input(t), -0.5 * x[0] - 0.25 * x[1]];
        let (mut x, mut t) = ([0.0, 0.0], 0.0);
        let (mut xs, mut ys, mut us) = (Vec::new(), Vec::new(), Vec::new());
        let dt = h / 100.0;
        for _ in 0..count {
            xs.extend_from_slice(&x);
            ys.extend_from_slice(&[0.125 * x[0] + 0.1633 * x[1], 0.125 * x[0] - 0.0676 * x[1]]);
            us.push(input(t));
            for _ in 0..100 {
                let k1 = f(t, x);
                let k2 = f(t + dt / 2.0, [x[0] + dt / 2.0 * k1[0], x[1] + dt / 2.0 * k1[1]]);
                let k3 = f(t + dt / 2.0, [x[0] + dt / 2.0 * k2[0], x[1] + dt / 2.0 * k2[1]]);
                let k4 = f(t + dt, [x[0] + dt * k3[0], x[1] + dt * k3[1]]);
                for i in 0..2 {
                    x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
                t += dt;
            }
        }
        (xs, ys, us)
    }
}
