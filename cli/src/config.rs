//! The configuration of `activeinf simulate`: a TOML file whose keys mirror
//! listing B.8, read into exact numbers, and its checks.
//!
//! # Keys
//!
//! | key | listing B.8 | default (table 5.1) |
//! |---|---|---|
//! | `scenario` | `gp` (0–3) | `0` |
//! | `[plant] A`, `B`, `C`, optional `D` | `A`, `B`, `C` | `[[-1]]`, `[[1]]`, `[[1]]`, none |
//! | `set_point` | `xref` | `[2]` |
//! | `initial_state`, `initial_input` | `x0`, `u0` | zeros |
//! | `[process_noise] sigma`, `smoothness`, `seed` or `file` | `sigma_w`, `s_w`, `seed_w` | `[0.05]`, `0.1`, `4` |
//! | `[observation_noise]` the same | `sigma_z`, `s_z`, `seed_z` | `[0.05]`, `0.1`, `6` |
//! | `stencil` | `diffmethod` | `"backward"` |
//! | `accuracy` | `o` | `1` |
//! | `embedding_order` | `p` | `3` |
//! | `forward_model` | — (`"steady_state"`, eq. 5.7, or `"markov"`) | `"steady_state"` |
//! | `prior_dynamics` | — (`A_prior` of the prior `x' = A_prior (x − x_ref)`, Hurwitz) | the plant's A |
//! | `integrator` | — (`"euler"`, listing B.9, or `"exponential"`: the agent's exact flow with ỹ held) | `"euler"` |
//! | `plant_integration` | — (`"euler"`, listing B.10, or `"zoh"`: exact zero-order hold; scenario 0) | `"euler"` |
//! | `[learning_rate] perception`, `action` | `alpha_mu`, `alpha_u` | `0.2`, `0.1` |
//! | `sample_time`, `duration` | `dt`, `T` | `0.001`, `5` |
//! | `settling_time` | — (RMSE from this time on) | `1` |
//! | `divergence_bound` | — | `1e6` |
//! | `[input_limits] min`, `max` | — (actuator limits, one per input) | none |
//! | `[[set_point_schedule]] time`, `value` | — (set point from `time` s on) | none |
//! | `[faults] drop_rate`, `seed` | — (dropped samples of the measured y) | `0`, `0` |
//! | `[faults] bursts = [{ start = t, length = n }]` | — (n NaN samples from time t) | none |
//! | `[faults] outliers = [{ time = t, value = v }]` | — (the sample at time t reads v) | none |
//! | `role` | — (`"controller"`, or `"observer"` for `activeinf observe`) | `"controller"` |
//! | `input` | — (observer: `"known"`, measured, or `"unknown"`, estimated) | `"known"` |
//! | `input_order` | — (observer: embedding order d of the input) | `0` |
//! | `[input_prior] mean`, `sigma`, `smoothness` | — (unknown input: prior mean, σ_v per input; s_v) | none; s_v = the process noise's |
//! | `tuning_seed` | — (observer: the seed of the record the Kalman filters are tuned on) | `1000` |
//!
//! Every key is optional and falls back to table 5.1, so a file states only
//! what an experiment changes; `initial_state` and `initial_input` default to
//! zeros of the right length. A matrix is a list of rows (`[[-1, 0], [0, -2]]`);
//! a vector is a list (`[2]`); both may be a bare number when they have a
//! single entry, as in listing B.8 (`A = -1`, `set_point = 2`).
//!
//! With `[input_limits]` the plant receives the agent's action clamped into
//! `[min, max]` and the agent projects its action update onto the limits
//! (`activeinf_runtime::generated::clamp_action`). Each `[[set_point_schedule]]`
//! entry changes the set point from the first sample at or after `time`
//! seconds on; the times increase strictly and lie within the run, and the
//! RMSE of each sample is taken against the set point in force then.
//!
//! # Exact numbers
//!
//! The thesis's numbers are decimal (`0.05`, `0.001`) and the agent's
//! matrices are derived from them exactly, so the file's numbers must not
//! pass through `f64` first. The document is parsed with `toml`'s
//! span-carrying tree ([`toml::de::DeTable`]), which keeps each integer and
//! float as its source token; [`parse_rational`] reads that token exactly
//! (`0.05` is 1/20). A number may also be written as a string, for values
//! TOML cannot spell: `"1/3"`. `inf` and `nan` are refused.
//!
//! # Errors
//!
//! Every error is one line naming the file, the line and the key:
//! `config.toml:7: key 'plant.A': …`. Unknown keys are errors that suggest
//! the closest known key, including listing B.8's names (`dt`, `alpha_mu`,
//! …). A value that came from a default or a command-line flag is named as
//! such instead. Noise files (`file = "w.csv"`) are relative to the
//! configuration file's folder.

use std::path::{Path, PathBuf};

use activeinf_exact::agent_model::{AgentModel, NoiseModel, ObservationPrecision};
use activeinf_exact::observer::{InputPrior, ObserverInput, ObserverModel};
use activeinf_exact::spec::{
    self, AgentSpec, ForwardModelKind, InputKind, InputLimits, Integrator, ObserverSpec, PlantIntegration, Role,
    ScalarType, SpecError, StencilName,
};
use activeinf_exact::stencil::{Embedding, Stencil};
use activeinf_exact::{format_rational, parse_rational, to_f64, Matrix, Rational};
use activeinf_sim::faults::{Burst, Outlier, SampleFaults};
use activeinf_sim::noise::{gaussian_kernel, KERNEL_CUTOFF};
use activeinf_sim::plant::LtiPlant;
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};
use activeinf_sim::simulation::{ActionDelivery, RunSettings, Scenario, SetPointChange};
use num_traits::{Signed, ToPrimitive, Zero};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::error::{usage, Failure};

/// Where a setting's value came from, for error messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// Table 5.1's value, shown as text (`[0.05]`).
    Default(&'static str),
    /// The configuration file, at this 1-based line.
    File(usize),
    /// A command-line flag (`--embedding-order`).
    Flag(&'static str),
}

/// A value and where it came from.
#[derive(Debug, Clone)]
pub struct Setting<T> {
    /// The value.
    pub value: T,
    /// Its origin.
    pub origin: Origin,
}

impl<T> Setting<T> {
    fn fallback(value: T, text: &'static str) -> Self {
        Setting { value, origin: Origin::Default(text) }
    }
}

/// Where a noise signal comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NoiseSource {
    /// Coloured noise generated from this seed (thesis eq. 3.1).
    Seed(u64),
    /// Samples read from a CSV file (`activeinf_cli::table`).
    File(PathBuf),
}

/// One noise source: the parameters the agent's precision uses, and where
/// the signal comes from. With a file, `sigma` and `smoothness` still set
/// the agent's generalised precision.
#[derive(Debug, Clone)]
pub struct Noise {
    /// σ per channel.
    pub sigma: Setting<Vec<Rational>>,
    /// Kernel width s.
    pub smoothness: Setting<Rational>,
    /// The kernel width the agent's precision assumes, when it is not the
    /// noise's own (precision as a tuning parameter, thesis §5.6).
    pub agent_smoothness: Option<Setting<Rational>>,
    /// The temporal precision the agent gives ỹ (observation noise only):
    /// the ideal `S(s²)⁻¹` by default, or the estimator's own.
    pub agent_precision: Option<Setting<ObservationPrecision>>,
    /// Seed or file.
    pub source: Setting<NoiseSource>,
}

/// A whole `simulate` configuration, exact, before its checks.
#[derive(Debug, Clone)]
pub struct Config {
    /// The file name as given, if the configuration came from a file.
    pub file: Option<String>,
    /// Listing B.8's `gp`.
    pub scenario: Setting<u8>,
    /// Plant `A`.
    pub a: Setting<Matrix>,
    /// Plant `B`.
    pub b: Setting<Matrix>,
    /// Plant `C`.
    pub c: Setting<Matrix>,
    /// Optional feedthrough `D`.
    pub d: Option<Setting<Matrix>>,
    /// Set point, one value per state.
    pub set_point: Setting<Vec<Rational>>,
    /// Initial state x₀; `None` is zeros.
    pub initial_state: Option<Setting<Vec<Rational>>>,
    /// Initial input u₀; `None` is zeros.
    pub initial_input: Option<Setting<Vec<Rational>>>,
    /// Process noise w.
    pub process_noise: Noise,
    /// Observation noise z.
    pub observation_noise: Noise,
    /// Finite-difference stencil.
    pub stencil: Setting<Stencil>,
    /// True for `stencil = "least_squares"` (then `stencil` stays backward).
    pub least_squares: bool,
    /// Accuracy order o.
    pub accuracy: Setting<usize>,
    /// Periods between stencil samples.
    pub stride: Setting<usize>,
    /// Least-squares window (samples).
    pub window: Option<Setting<usize>>,
    /// Least-squares degree; `None` is the embedding order.
    pub degree: Option<Setting<usize>>,
    /// Embedding order p.
    pub embedding_order: Setting<usize>,
    /// The agent's forward model G̃.
    pub forward_model: Setting<ForwardModelKind>,
    /// The prior's own dynamics matrix; `None` is the plant's A.
    pub prior_dynamics: Option<Setting<Matrix>>,
    /// α_μ.
    pub perception_rate: Setting<Rational>,
    /// α_u.
    pub action_rate: Setting<Rational>,
    /// Sample time h in seconds.
    pub sample_time: Setting<Rational>,
    /// Duration T in seconds.
    pub duration: Setting<Rational>,
    /// RMSE is taken over t ≥ this, in seconds.
    pub settling_time: Setting<Rational>,
    /// A run stops when a state, belief or action exceeds this magnitude.
    pub divergence_bound: Setting<Rational>,
    /// How the plant receives ũ between samples (on-line scenario).
    pub action_delivery: Setting<ActionDelivery>,
    /// Dropped, NaN and outlier samples of the measured output (`[faults]`,
    /// `--drop-rate`; on-line scenario).
    pub faults: Setting<SampleFaults>,
    /// How the agent integrates its update over a sample.
    pub integrator: Setting<Integrator>,
    /// How the simulated plant is advanced over a sample.
    pub plant_integration: Setting<PlantIntegration>,
    /// Lower input limits (`input_limits.min`), one per input, if given.
    pub input_min: Option<Setting<Vec<Rational>>>,
    /// Upper input limits (`input_limits.max`), one per input, if given.
    pub input_max: Option<Setting<Vec<Rational>>>,
    /// The set-point schedule, in the file's order.
    pub set_point_schedule: Vec<ScheduleEntry>,
    /// Controller (closed loop) or observer (`activeinf observe`).
    pub role: Setting<Role>,
    /// An observer's input: measured or estimated.
    pub input: Option<Setting<InputKind>>,
    /// An observer's input order d.
    pub input_order: Option<Setting<usize>>,
    /// The prior mean of an unknown input (`input_prior.mean`).
    pub input_prior_mean: Option<Setting<Vec<Rational>>>,
    /// The prior σ_v of an unknown input (`input_prior.sigma`).
    pub input_prior_sigma: Option<Setting<Vec<Rational>>>,
    /// The prior smoothness s_v of an unknown input (`input_prior.smoothness`).
    pub input_prior_smoothness: Option<Setting<Rational>>,
    /// The seed of the simulated record an observer's Kalman filters are tuned on.
    pub tuning_seed: Setting<u64>,
}

/// One `[[set_point_schedule]]` entry: from `time` seconds on, the set
/// point is `value`.
#[derive(Debug, Clone)]
pub struct ScheduleEntry {
    /// When the set point changes, in seconds.
    pub time: Setting<Rational>,
    /// The new set point, one value per state.
    pub value: Setting<Vec<Rational>>,
}

/// A set point and what holding it takes: the steady-state input u_ss of
/// `0 = A x_ref + B u_ss` (least squares, exactly) and whether it lies
/// within the input limits.
#[derive(Debug, Clone, PartialEq)]
pub struct SetPointCheck {
    /// When the set point comes into force, in seconds (0 for the initial one).
    pub time: f64,
    /// The set point.
    pub set_point: Vec<f64>,
    /// u_ss, rounded; `None` when BᵀB is singular (no unique u_ss).
    pub needed_input: Option<Vec<f64>>,
    /// Whether u_ss solves `0 = A x_ref + B u_ss` exactly (the set point is an
    /// equilibrium of the plant) rather than in least squares only.
    pub equilibrium: bool,
    /// Whether u_ss lies within the input limits (true without limits);
    /// `None` when there is no unique u_ss.
    pub reachable: Option<bool>,
}

/// Numbers are written by the defaults below as literals; they always parse.
fn q(text: &str) -> Rational {
    parse_rational(text).unwrap_or_else(|_| Rational::zero())
}

fn one_by_one(text: &str) -> Matrix {
    Matrix::from_rows(vec![vec![q(text)]])
}

/// Memory the recorded trajectory and the noise may take. The machine
/// classes this tool runs on have tens of GiB; beyond this a run is almost
/// certainly a typo in `duration` or `sample_time`.
pub const MEMORY_LIMIT_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

impl Config {
    /// Table 5.1 (figure 5.4), with the seeds of figure 5.3.
    pub fn table_5_1() -> Config {
        let noise = |seed: u64, seed_text: &'static str| Noise {
            sigma: Setting::fallback(vec![q("0.05")], "[0.05]"),
            smoothness: Setting::fallback(q("0.1"), "0.1"),
            agent_smoothness: None,
            agent_precision: None,
            source: Setting::fallback(NoiseSource::Seed(seed), seed_text),
        };
        Config {
            file: None,
            scenario: Setting::fallback(0, "0"),
            a: Setting::fallback(one_by_one("-1"), "[[-1]]"),
            b: Setting::fallback(one_by_one("1"), "[[1]]"),
            c: Setting::fallback(one_by_one("1"), "[[1]]"),
            d: None,
            set_point: Setting::fallback(vec![q("2")], "[2]"),
            initial_state: None,
            initial_input: None,
            process_noise: noise(4, "seed 4"),
            observation_noise: noise(6, "seed 6"),
            stencil: Setting::fallback(Stencil::Backward, "\"backward\""),
            least_squares: false,
            accuracy: Setting::fallback(1, "1"),
            stride: Setting::fallback(1, "1"),
            window: None,
            degree: None,
            embedding_order: Setting::fallback(3, "3"),
            forward_model: Setting::fallback(ForwardModelKind::SteadyState, "\"steady_state\""),
            prior_dynamics: None,
            perception_rate: Setting::fallback(q("0.2"), "0.2"),
            action_rate: Setting::fallback(q("0.1"), "0.1"),
            sample_time: Setting::fallback(q("0.001"), "0.001"),
            duration: Setting::fallback(q("5"), "5"),
            settling_time: Setting::fallback(q("1"), "1"),
            divergence_bound: Setting::fallback(q("1e6"), "1e6"),
            action_delivery: Setting::fallback(ActionDelivery::ZeroOrder, "\"zero_order\""),
            integrator: Setting::fallback(Integrator::Euler, "\"euler\""),
            plant_integration: Setting::fallback(PlantIntegration::Euler, "\"euler\""),
            input_min: None,
            input_max: None,
            set_point_schedule: Vec::new(),
            faults: Setting::fallback(SampleFaults::default(), "none"),
            role: Setting::fallback(Role::Controller, "\"controller\""),
            input: None,
            input_order: None,
            input_prior_mean: None,
            input_prior_sigma: None,
            input_prior_smoothness: None,
            tuning_seed: Setting::fallback(1000, "1000"),
        }
    }

    /// Reads a configuration file's text; `name` is how errors name the
    /// file and `dir` the folder relative noise file paths start from.
    pub fn from_toml(text: &str, name: &str, dir: &Path) -> Result<Config, Failure> {
        let reader = Reader::new(text, name, dir);
        let mut config = Config::table_5_1();
        config.file = Some(name.to_string());
        reader.read(&mut config)?;
        Ok(config)
    }

    /// The configuration file at `path`, or table 5.1 without one: what every
    /// command that takes an optional `CONFIG.toml` starts from.
    pub fn load(path: Option<&Path>) -> Result<Config, Failure> {
        let Some(path) = path else { return Ok(Config::table_5_1()) };
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| usage(format!("{name}: cannot read the file: {e}")))?;
        Config::from_toml(&text, &name, path.parent().unwrap_or(Path::new("")))
    }

    /// `file:line: key 'key'` or `--flag` or the default's description: the
    /// prefix of an error about the setting `key` from `origin`.
    pub fn place(&self, key: &str, origin: &Origin) -> String {
        match (origin, &self.file) {
            (Origin::File(line), Some(file)) => format!("{file}:{line}: key '{key}'"),
            (Origin::File(line), None) => format!("line {line}: key '{key}'"),
            (Origin::Flag(flag), _) => flag.to_string(),
            (Origin::Default(text), Some(file)) => format!("{file}: key '{key}' (not set; table 5.1's {text})"),
            (Origin::Default(text), None) => format!("key '{key}' (table 5.1's {text})"),
        }
    }

    fn error<T>(&self, key: &str, origin: &Origin, message: impl std::fmt::Display) -> Result<T, Failure> {
        Err(usage(format!("{}: {message}", self.place(key, origin))))
    }

    /// Checks every setting and every relation between them, converts to
    /// the runtime's types, and derives the agent. Nothing is run or
    /// written; an error names the key.
    pub fn check(&self) -> Result<Plan, Failure> {
        self.check_controller()?;
        let (embedding, scenario) = self.check_embedding()?;
        let agent_config = self.checked_agent(embedding)?;
        let p = self.embedding_order.value;
        let o = self.accuracy.value;
        let gp = self.scenario.value;

        let (n, l, q) = self.check_lengths()?;
        let h = to_f64(&self.sample_time.value);
        let duration = self.positive("duration", &self.duration, "the duration")?;
        let settling = self.non_negative("settling_time", &self.settling_time, "the settling time")?;
        let bound = self.positive("divergence_bound", &self.divergence_bound, "the divergence bound")?;
        if self.action_delivery.value != ActionDelivery::ZeroOrder && gp != 0 {
            self.error(
                "action_delivery",
                &self.action_delivery.origin,
                format_args!(
                    "\"{}\" is for the on-line scenario 0; the generalised plant of scenario {gp} takes every \
                     order of ũ anyway",
                    self.action_delivery.value.name()
                ),
            )?;
        }
        self.check_plant_integration()?;

        if !self.faults.value.is_empty() && gp != 0 {
            self.error(
                "faults",
                &self.faults.origin,
                format_args!(
                    "sample faults apply to the measured output of the on-line scenario 0; scenario {gp}'s \
                     generalised plant delivers ỹ directly"
                ),
            )?;
        }

        // Listing B.9's `0:dt:T`, counted exactly: samples at 0, h, …, ≤ T.
        let intervals = (&self.duration.value / &self.sample_time.value).floor().to_integer();
        let steps = intervals.to_usize().and_then(|k| k.checked_add(1));
        let too_long = || {
            usage(format!(
                "{}: {} s at a sample time of {} s is more samples than this tool can hold",
                self.place("duration", &self.duration.origin),
                format_rational(&self.duration.value),
                format_rational(&self.sample_time.value)
            ))
        };
        let steps = steps.ok_or_else(too_long)?;
        let needed = scenario.noise_samples(steps, p, o);

        let process = self.noise_plan("process_noise", &self.process_noise, h)?;
        let observation = self.noise_plan("observation_noise", &self.observation_noise, h)?;

        // What the run stores: the trajectory's rows, the noise (twice for
        // the generalised copy) and the kernels' white noise.
        let state_width = if gp == 0 { n } else { n * (p + 1) };
        let row = state_width + (n + l + q) * (p + 1) + 3 * (n + q) * (p + 1) + 1;
        let kernels = (process.taps + observation.taps) as f64;
        let bytes = 8.0 * (needed as f64 * row as f64 + kernels);
        if bytes > MEMORY_LIMIT_BYTES {
            return Err(usage(format!(
                "{}: {steps} samples ({} s at {} s) would need about {:.1} GiB; the limit is {:.0} GiB",
                self.place("duration", &self.duration.origin),
                format_rational(&self.duration.value),
                format_rational(&self.sample_time.value),
                bytes / 1024f64.powi(3),
                MEMORY_LIMIT_BYTES / 1024f64.powi(3)
            )));
        }

        let set_point = self.finite_vector("set_point", &self.set_point)?;
        let initial_state = match &self.initial_state {
            Some(s) => self.finite_vector("initial_state", s)?,
            None => vec![0.0; n],
        };
        let initial_input = match &self.initial_input {
            Some(s) => self.finite_vector("initial_input", s)?,
            None => vec![0.0; l],
        };
        let rows = |key: &str, m: &Setting<Matrix>| -> Result<Vec<Vec<f64>>, Failure> {
            let rows = m.value.to_f64_rows();
            if rows.iter().flatten().any(|v| !v.is_finite()) {
                return self.error(key, &m.origin, "an entry is too large for a 64-bit float");
            }
            Ok(rows)
        };
        let plant = LtiPlant::new(
            rows("plant.A", &self.a)?,
            rows("plant.B", &self.b)?,
            rows("plant.C", &self.c)?,
            self.d.as_ref().map(|d| rows("plant.D", d)).transpose()?,
            initial_state.clone(),
        )
        .map_err(|e| usage(format!("{}: {e}", self.place("plant.A", &self.a.origin))))?
        .with_integration(self.plant_integration.value);

        if agent_config.input_limits.is_some() && gp != 0 {
            let (key, origin) = self.setting_of("input_limits.min");
            self.error(
                &key,
                origin,
                format_args!("input limits are for the on-line scenario 0; the generalised plant of scenario {gp} takes every order of ũ"),
            )?;
        }
        let schedule = self.check_schedule(n, steps)?;
        let set_points = self.set_point_checks(agent_config.input_limits.as_ref());
        let agent = RuntimeAgent::new(&agent_config, &set_point)
            .map_err(|e| usage(format!("{}: {e}", self.place("plant.A", &self.a.origin))))?;

        Ok(Plan {
            scenario,
            dims: (n, q, l, p),
            agent,
            plant,
            set_point,
            initial_state,
            initial_input,
            settings: RunSettings {
                scenario,
                steps,
                sample_time: self.sample_time.value.clone(),
                accuracy: o,
                divergence_bound: bound,
                action_delivery: self.action_delivery.value,
                input_limits: agent_config.input_limits.as_ref().map(InputLimits::to_f64),
                faults: self.faults.value.clone(),
            },
            schedule,
            set_points,
            noise_samples: needed,
            process,
            observation,
            settling_time: settling,
            duration,
            sample_time: h,
        })
    }

    /// The zero-order-hold plant is for scenario 0 with ũ⁽⁰⁾ held: the
    /// generalised plants of scenarios 1–3 are eq. 5.8's forward-Euler
    /// recursion per order, and the Taylor delivery's input varies over the
    /// sample. The stability analysis calls this too.
    pub fn check_plant_integration(&self) -> Result<(), Failure> {
        let plant = self.plant_integration.value;
        if plant == PlantIntegration::Euler {
            return Ok(());
        }
        let gp = self.scenario.value;
        if gp != 0 {
            self.error(
                "plant_integration",
                &self.plant_integration.origin,
                format_args!(
                    "\"{}\" is for the on-line scenario 0; the generalised plant of scenario {gp} is eq. 5.8's \
                     forward-Euler recursion per order, so use \"euler\" there",
                    plant.name()
                ),
            )?;
        }
        if self.action_delivery.value != ActionDelivery::ZeroOrder {
            self.error(
                "plant_integration",
                &self.plant_integration.origin,
                format_args!(
                    "\"{}\" holds ũ⁽⁰⁾ over the sample, but action_delivery = \"{}\" varies the input within it; \
                     use action_delivery = \"zero_order\" or plant_integration = \"euler\"",
                    plant.name(),
                    self.action_delivery.value.name()
                ),
            )?;
        }
        Ok(())
    }

    /// The schedule's changes, at the first sample at or after each time:
    /// times strictly increasing and within `[0, duration]`, one value per
    /// state. `steps` is the number of samples of the run.
    fn check_schedule(&self, n: usize, steps: usize) -> Result<Vec<SetPointChange>, Failure> {
        let mut changes = Vec::with_capacity(self.set_point_schedule.len());
        let mut previous: Option<&Rational> = None;
        for (i, entry) in self.set_point_schedule.iter().enumerate() {
            let (time, value) = (&entry.time, &entry.value);
            let key = format!("set_point_schedule[{i}].time");
            if time.value.is_negative() || time.value > self.duration.value {
                return self.error(
                    &key,
                    &time.origin,
                    format_args!(
                        "{} s is outside the run; expected a time from 0 to the duration {} s",
                        format_rational(&time.value),
                        format_rational(&self.duration.value)
                    ),
                );
            }
            if let Some(previous) = previous.filter(|p| time.value <= **p) {
                return self.error(
                    &key,
                    &time.origin,
                    format_args!(
                        "{} s does not come after the previous entry's {} s; expected the entries in increasing time",
                        format_rational(&time.value),
                        format_rational(previous)
                    ),
                );
            }
            previous = Some(&time.value);
            let value_key = format!("set_point_schedule[{i}].value");
            if value.value.len() != n {
                return self.error(
                    &value_key,
                    &value.origin,
                    format_args!(
                        "has {}, expected {n} (one per state of plant.A)",
                        count(value.value.len(), "value", "values")
                    ),
                );
            }
            // The first sample k with k·h ≥ time; at most the last sample,
            // since time ≤ duration.
            let step = (&time.value / &self.sample_time.value).ceil().to_integer();
            changes.push(SetPointChange {
                step: step.to_usize().map_or(steps - 1, |k| k.min(steps - 1)),
                set_point: self.finite_vector(&value_key, value)?,
            });
        }
        Ok(changes)
    }

    /// The initial set point and every scheduled one with the steady-state
    /// input each needs, checked exactly against the limits.
    pub fn set_point_checks(&self, limits: Option<&InputLimits>) -> Vec<SetPointCheck> {
        let initial = (Rational::zero(), &self.set_point.value);
        let scheduled = self.set_point_schedule.iter().map(|e| (e.time.value.clone(), &e.value.value));
        std::iter::once(initial)
            .chain(scheduled)
            .map(|(time, set_point)| {
                let steady = spec::steady_state_input(&self.a.value, &self.b.value, set_point);
                SetPointCheck {
                    time: to_f64(&time),
                    set_point: set_point.iter().map(to_f64).collect(),
                    needed_input: steady.as_ref().map(|(u, _)| u.iter().map(to_f64).collect()),
                    equilibrium: steady.as_ref().is_some_and(|(_, exact)| *exact),
                    reachable: steady.map(|(u, _)| limits.is_none_or(|limits| limits.contain(&u))),
                }
            })
            .collect()
    }

    /// The input limits as given: both bounds or neither.
    fn input_limits(&self) -> Result<Option<InputLimits>, Failure> {
        match (&self.input_min, &self.input_max) {
            (None, None) => Ok(None),
            (Some(min), Some(max)) => Ok(Some(InputLimits { min: min.value.clone(), max: max.value.clone() })),
            (Some(given), None) | (None, Some(given)) => {
                let (key, missing) =
                    if self.input_min.is_some() { ("input_limits.min", "max") } else { ("input_limits.max", "min") };
                self.error(
                    key,
                    &given.origin,
                    format_args!("is given without `{missing}`; expected both `min` and `max`, one per input"),
                )
            }
        }
    }

    /// The exact agent this configuration describes, with the checks the
    /// agent itself needs (orders, embedding, scenario, shapes, sample time,
    /// learning rates, σ and smoothness) and none of the run's (duration,
    /// noise sources, memory), so that an analysis of the agent alone does
    /// not fail on settings it never uses. Nothing is derived yet: the exact
    /// derivation happens where the agent or its transition matrix is built.
    ///
    /// The learning rates in [`AgentConfig::rates`] are rounded; the exact
    /// ones are [`Config::exact_rates`].
    pub fn agent_config(&self) -> Result<AgentConfig, Failure> {
        self.check_controller()?;
        let (embedding, _) = self.check_embedding()?;
        self.checked_agent(embedding)
    }

    /// A controller's configuration has no observer keys, and is not an
    /// observer's.
    fn check_controller(&self) -> Result<(), Failure> {
        if self.role.value == Role::Observer {
            return self.error(
                "role",
                &self.role.origin,
                "\"observer\" configurations are run by `activeinf observe CONFIG.toml --data DATA.csv`; this \
                 command runs a controller in closed loop: expected role = \"controller\" (or no role)",
            );
        }
        let prior_given = self.input_prior_mean.is_some()
            || self.input_prior_sigma.is_some()
            || self.input_prior_smoothness.is_some();
        let observer_keys = [
            ("input", self.input.is_some()),
            ("input_order", self.input_order.is_some()),
            ("input_prior", prior_given),
        ];
        if let Some((key, _)) = observer_keys.iter().find(|(_, given)| *given) {
            return Err(self.spec_error(&spec::misplaced_observer_key(key, "a controller")));
        }
        Ok(())
    }

    /// The observer of a configuration with `role = "observer"`, checked by
    /// the one checker of [`activeinf_exact::spec`]. Any stencil (backward:
    /// on-line; central: the off-line smoother) and the least-squares fit
    /// are allowed; the integrator defaults to the exponential (DEM's local
    /// linearisation).
    pub fn observer_spec(&self) -> Result<ObserverSpec, Failure> {
        if self.role.value != Role::Observer {
            return self.error(
                "role",
                &self.role.origin,
                "`activeinf observe` runs an observer: expected role = \"observer\" with `input = \"known\"` or \
                 `\"unknown\"`",
            );
        }
        self.check_observer_keys()?;
        let embedding = self.embedding(0)?;
        let kind = self.input.as_ref().map_or(InputKind::Known, |s| s.value);
        let order = self.input_order.as_ref().map_or(spec::DEFAULT_INPUT_ORDER, |s| s.value);
        let input = match kind {
            InputKind::Known => {
                if self.input_prior_mean.is_some() || self.input_prior_sigma.is_some() {
                    return Err(self.spec_error(&spec::misplaced_observer_key("input_prior", "a known input")));
                }
                ObserverInput::Known { order }
            }
            InputKind::Unknown => {
                let (Some(mean), Some(sigma)) = (&self.input_prior_mean, &self.input_prior_sigma) else {
                    return Err(self.spec_error(&spec::missing_input_prior()));
                };
                ObserverInput::Unknown {
                    order,
                    prior: InputPrior {
                        mean: mean.value.clone(),
                        sigma: sigma.value.clone(),
                        smoothness: self.input_prior_smoothness.as_ref().map(|s| s.value.clone()),
                    },
                }
            }
        };
        let noise_model = |noise: &Noise| NoiseModel {
            sigma: noise.sigma.value.clone(),
            smoothness: noise.agent_smoothness.as_ref().unwrap_or(&noise.smoothness).value.clone(),
        };
        let integrator = match self.integrator.origin {
            Origin::Default(_) => Integrator::Exponential,
            _ => self.integrator.value,
        };
        let observer = ObserverSpec {
            observer: ObserverModel {
                a: self.a.value.clone(),
                b: self.b.value.clone(),
                c: self.c.value.clone(),
                order: self.embedding_order.value,
                process: noise_model(&self.process_noise),
                observation: noise_model(&self.observation_noise),
                input,
            },
            embedding,
            sample_time: self.sample_time.value.clone(),
            rate: self.perception_rate.value.clone(),
            integrator,
        };
        if let Some(error) = observer.check().first() {
            return Err(self.spec_error(error));
        }
        self.noise_parameters("process_noise", &self.process_noise)?;
        self.noise_parameters("observation_noise", &self.observation_noise)?;
        Ok(observer)
    }

    /// The keys of a controller's loop that an observer would silently
    /// ignore are refused: a feedthrough (the observer's model is y = Cx + z),
    /// the prior's own dynamics, the forward model, the estimator precision,
    /// input limits, sample faults, a set-point schedule, a scenario.
    fn check_observer_keys(&self) -> Result<(), Failure> {
        let file = |origin: &Origin| matches!(origin, Origin::File(_));
        let given: [(&str, Option<&Origin>); 21] = [
            ("learning_rate.action", Some(&self.action_rate.origin).filter(|o| file(o))),
            ("plant.D", self.d.as_ref().map(|d| &d.origin)),
            ("prior_dynamics", self.prior_dynamics.as_ref().map(|m| &m.origin)),
            ("forward_model", Some(&self.forward_model.origin).filter(|o| file(o))),
            ("observation_noise.agent_precision", self.observation_noise.agent_precision.as_ref().map(|p| &p.origin)),
            ("input_limits", self.input_min.as_ref().or(self.input_max.as_ref()).map(|s| &s.origin)),
            ("faults", Some(&self.faults.origin).filter(|o| file(o))),
            ("set_point_schedule", self.set_point_schedule.first().map(|e| &e.time.origin)),
            ("scenario", Some(&self.scenario.origin).filter(|o| file(o) && self.scenario.value != 0)),
            ("set_point", Some(&self.set_point.origin).filter(|o| file(o))),
            ("initial_state", self.initial_state.as_ref().map(|s| &s.origin)),
            ("initial_input", self.initial_input.as_ref().map(|s| &s.origin)),
            ("duration", Some(&self.duration.origin).filter(|o| file(o))),
            ("settling_time", Some(&self.settling_time.origin).filter(|o| file(o))),
            ("action_delivery", Some(&self.action_delivery.origin).filter(|o| file(o))),
            ("divergence_bound", Some(&self.divergence_bound.origin).filter(|o| file(o))),
            ("plant_integration", Some(&self.plant_integration.origin).filter(|o| file(o))),
            ("process_noise.seed", self.noise_source_key(&self.process_noise, "seed")),
            ("observation_noise.seed", self.noise_source_key(&self.observation_noise, "seed")),
            ("process_noise.file", self.noise_source_key(&self.process_noise, "file")),
            ("observation_noise.file", self.noise_source_key(&self.observation_noise, "file")),
        ];
        let Some((key, origin)) = given.iter().find_map(|(k, o)| o.map(|o| (*k, o))) else {
            return Ok(());
        };
        // The specification says why an observer reads none of the agent's
        // keys (as the macro reports it); the loop's own keys are this file's.
        let spec_key = if key == "observation_noise.agent_precision" { "observation_noise.precision" } else { key };
        if let Some(error) = spec::not_an_observer_key_named(spec_key, key) {
            return self.error(key, origin, error);
        }
        let why = match key {
            "set_point" | "set_point_schedule" => {
                "an observer has no set point: it estimates the state, it does not steer it"
            }
            "initial_state" | "initial_input" => {
                "the plant's start is in the recorded data; the estimate starts from x̂ = 0"
            }
            "duration" => "the record's length is that of DATA.csv",
            "settling_time" => "`observe` scores every sample of the record",
            "action_delivery" => "an observer does not act",
            "divergence_bound" => "`observe` stops where the estimate leaves the runtime's bound 1e12",
            "plant_integration" => {
                "the data come from their own plant, and the tuning record is simulated by the exact zero-order hold"
            }
            "process_noise.seed" | "observation_noise.seed" | "process_noise.file" | "observation_noise.file" => {
                "the data carry their own noise; the seed of the Kalman filters' tuning record is `tuning_seed`"
            }
            _ => "applies to a controller's loop",
        };
        self.error(
            key,
            origin,
            format_args!(
                "`{key}` does not apply to an observer (role = \"observer\", run on recorded data): {why}; expected \
                 the key left out"
            ),
        )
    }

    /// The origin of a noise table's `seed` (`which = "seed"`) or `file`
    /// when the configuration file sets it.
    fn noise_source_key<'a>(&self, noise: &'a Noise, which: &str) -> Option<&'a Origin> {
        let set =
            matches!((&noise.source.value, which), (NoiseSource::Seed(_), "seed") | (NoiseSource::File(_), "file"));
        Some(&noise.source.origin).filter(|o| set && matches!(o, Origin::File(_)))
    }

    /// The agent's specification with `embedding`, checked by the one
    /// checker of [`activeinf_exact::spec`], and the noises' own settings.
    fn checked_agent(&self, embedding: Embedding) -> Result<AgentConfig, Failure> {
        let mut spec = self.agent_spec(embedding);
        spec.input_limits = self.input_limits()?;
        if let Some(error) = spec.check().first() {
            return Err(self.spec_error(error));
        }
        self.noise_parameters("process_noise", &self.process_noise)?;
        self.noise_parameters("observation_noise", &self.observation_noise)?;
        Ok(AgentConfig::from_spec(&spec))
    }

    /// An error of the checker, at the setting its key names.
    fn spec_error(&self, error: &SpecError) -> Failure {
        let (key, origin) = self.setting_of(error.key.list());
        // A limit is compared with its partner entry by entry, so its errors
        // name the entry (`input_limits.max[1]`).
        let key =
            if key.starts_with("input_limits") || key.starts_with("input_prior") { error.key.to_string() } else { key };
        usage(format!("{}: {error}", self.place(&key, origin)))
    }

    /// The key as this file names it and where its value came from, for a
    /// key path of the specification. The agent's smoothness is
    /// `agent_smoothness` when that is given; a least-squares degree not
    /// given is the embedding order.
    fn setting_of(&self, path: &str) -> (String, &Origin) {
        let noise = |table: &str| if table == "process_noise" { &self.process_noise } else { &self.observation_noise };
        let origin = match path {
            "plant.A" => &self.a.origin,
            "plant.B" => &self.b.origin,
            "plant.C" => &self.c.origin,
            "plant.D" => self.d.as_ref().map_or(&self.a.origin, |d| &d.origin),
            "embedding_order" => &self.embedding_order.origin,
            "forward_model" => &self.forward_model.origin,
            "prior_dynamics" => self.prior_dynamics.as_ref().map_or(&self.a.origin, |m| &m.origin),
            "integrator" => &self.integrator.origin,
            "accuracy" => &self.accuracy.origin,
            "stride" => &self.stride.origin,
            "stencil" => &self.stencil.origin,
            "window" => self.window.as_ref().map_or(&self.stencil.origin, |w| &w.origin),
            "degree" => self.degree.as_ref().map_or(&self.embedding_order.origin, |d| &d.origin),
            "sample_time" => &self.sample_time.origin,
            "learning_rate.perception" => &self.perception_rate.origin,
            "role" => &self.role.origin,
            "input" => self.input.as_ref().map_or(&self.role.origin, |s| &s.origin),
            "input_order" => self.input_order.as_ref().map_or(&self.role.origin, |s| &s.origin),
            "input_prior" | "input_prior.mean" | "input_prior.sigma" | "input_prior.smoothness" => {
                let given = match path {
                    "input_prior.sigma" => self.input_prior_sigma.as_ref().map(|s| &s.origin),
                    "input_prior.smoothness" => self.input_prior_smoothness.as_ref().map(|s| &s.origin),
                    _ => self.input_prior_mean.as_ref().map(|s| &s.origin),
                };
                given
                    .or(self.input_prior_mean.as_ref().map(|s| &s.origin))
                    .or(self.input_prior_sigma.as_ref().map(|s| &s.origin))
                    .or(self.input.as_ref().map(|s| &s.origin))
                    .unwrap_or(&self.role.origin)
            }
            "learning_rate.action" => &self.action_rate.origin,
            "input_limits.min" | "input_limits.max" => {
                let side = if path.ends_with("min") { &self.input_min } else { &self.input_max };
                match side.as_ref().or(self.input_min.as_ref()).or(self.input_max.as_ref()) {
                    Some(setting) => &setting.origin,
                    None => &Origin::Default("its default"),
                }
            }
            _ => match path.split_once('.') {
                Some((table, "sigma")) => &noise(table).sigma.origin,
                Some((table, "smoothness")) => match &noise(table).agent_smoothness {
                    Some(assumed) => return (format!("{table}.agent_smoothness"), &assumed.origin),
                    None => &noise(table).smoothness.origin,
                },
                _ => &Origin::Default("its default"),
            },
        };
        (path.to_string(), origin)
    }

    /// The learning rates α_μ and α_u exactly as given.
    pub fn exact_rates(&self) -> (&Rational, &Rational) {
        (&self.perception_rate.value, &self.action_rate.value)
    }

    /// The agent's specification, not yet checked.
    fn agent_spec(&self, embedding: Embedding) -> AgentSpec {
        let noise_model = |noise: &Noise| NoiseModel {
            sigma: noise.sigma.value.clone(),
            smoothness: noise.agent_smoothness.as_ref().unwrap_or(&noise.smoothness).value.clone(),
        };
        AgentSpec {
            agent: AgentModel {
                a: self.a.value.clone(),
                b: self.b.value.clone(),
                c: self.c.value.clone(),
                d: self.d.as_ref().map(|d| d.value.clone()),
                order: self.embedding_order.value,
                process: noise_model(&self.process_noise),
                observation: noise_model(&self.observation_noise),
                observation_precision: self
                    .observation_noise
                    .agent_precision
                    .as_ref()
                    .map_or_else(ObservationPrecision::default, |setting| setting.value),
                forward_model: self.forward_model.value,
                prior_dynamics: self.prior_dynamics.as_ref().map(|m| m.value.clone()),
            },
            // Outside scenario 1 the stencil is backward (checked in
            // `check_embedding`); in scenario 1 the plant delivers ỹ and the
            // agent's difference tables go unused, so the stencil given is
            // kept for the record.
            embedding,
            sample_time: self.sample_time.value.clone(),
            perception_rate: self.perception_rate.value.clone(),
            action_rate: self.action_rate.value.clone(),
            update_form: None,
            integrator: self.integrator.value,
            input_limits: None,
            // Configurations describe the run-time agent, which is f64 only.
            scalar: ScalarType::F64,
            output_range: None,
        }
    }

    /// The stencil and embedding the scenario allows, and the scenario;
    /// their ranges are the specification checker's.
    fn check_embedding(&self) -> Result<(Embedding, Scenario), Failure> {
        let gp = self.scenario.value;
        let stencil = self.stencil.value;
        if gp != 1 && stencil != Stencil::Backward {
            self.error(
                "stencil",
                &self.stencil.origin,
                format_args!(
                    "\"{stencil}\" needs future samples, which only scenario 1 has (scenario {gp} differentiates \
                     as the samples arrive, with backward differences)"
                ),
            )?;
        }
        let embedding = self.embedding(gp)?;
        let scenario = Scenario::from_gp(gp, stencil).ok_or_else(|| {
            usage(format!(
                "{}: {gp} is not a scenario: 0 (on-line), 1 (generalised plant, extra noise samples), 2 (no \
                 extra samples) or 3 (as 2, growing order)",
                self.place("scenario", &self.scenario.origin)
            ))
        })?;
        Ok((embedding, scenario))
    }

    /// The output embedding: the stencil with its accuracy and stride, or
    /// a least-squares fit (`stencil = "least_squares"`, `window`, `degree`).
    fn embedding(&self, gp: u8) -> Result<Embedding, Failure> {
        let stride = self.stride.value;
        if !self.least_squares {
            for (key, given) in [("window", &self.window), ("degree", &self.degree)] {
                if let Some(setting) = given {
                    self.error(key, &setting.origin, format_args!("applies to stencil = \"least_squares\" only"))?;
                }
            }
            if stride > 1 && gp != 0 {
                self.error("stride", &self.stride.origin, format_args!("a stride applies to scenario 0 only"))?;
            }
            return Ok(Embedding::Stencil { stencil: self.stencil.value, accuracy: self.accuracy.value, stride });
        }
        if gp != 0 {
            self.error("stencil", &self.stencil.origin, format_args!("\"least_squares\" applies to scenario 0 only"))?;
        }
        let Some(window) = &self.window else {
            return Err(usage(format!(
                "{}: stencil = \"least_squares\" needs `window`, the number of samples of the fit",
                self.place("stencil", &self.stencil.origin)
            )));
        };
        let degree = self.degree.as_ref().map_or(self.embedding_order.value, |d| d.value);
        Ok(Embedding::LeastSquares { degree, window: window.value })
    }

    /// n, l and q from A, B and C (checked by the specification), and the
    /// lengths of the run's vectors that depend on them.
    fn check_lengths(&self) -> Result<(usize, usize, usize), Failure> {
        let (n, l, q) = (self.a.value.rows(), self.b.value.cols(), self.c.value.rows());
        let length = |key: &str, s: &Setting<Vec<Rational>>, expected: usize, per: &str| {
            if s.value.len() != expected {
                return self.error(
                    key,
                    &s.origin,
                    format_args!(
                        "has {}, expected {expected} (one per {per})",
                        count(s.value.len(), "value", "values")
                    ),
                );
            }
            Ok(())
        };
        length("set_point", &self.set_point, n, "state of plant.A")?;
        if let Some(s) = &self.initial_state {
            length("initial_state", s, n, "state of plant.A")?;
        }
        if let Some(s) = &self.initial_input {
            length("initial_input", s, l, "input, the columns of plant.B")?;
        }
        Ok((n, l, q))
    }

    fn positive(&self, key: &str, s: &Setting<Rational>, what: &str) -> Result<f64, Failure> {
        if !s.value.is_positive() {
            return self.error(
                key,
                &s.origin,
                format_args!("{what} must be positive, got {}", format_rational(&s.value)),
            );
        }
        self.finite(key, s)
    }

    fn non_negative(&self, key: &str, s: &Setting<Rational>, what: &str) -> Result<f64, Failure> {
        if s.value.is_negative() {
            return self.error(
                key,
                &s.origin,
                format_args!("{what} must not be negative, got {}", format_rational(&s.value)),
            );
        }
        self.finite(key, s)
    }

    fn finite(&self, key: &str, s: &Setting<Rational>) -> Result<f64, Failure> {
        let v = to_f64(&s.value);
        if !v.is_finite() {
            return self.error(key, &s.origin, "the value is too large for a 64-bit float");
        }
        if v == 0.0 && !s.value.is_zero() {
            return self.error(key, &s.origin, "the value is too small for a 64-bit float (it rounds to 0)");
        }
        Ok(v)
    }

    fn finite_vector(&self, key: &str, s: &Setting<Vec<Rational>>) -> Result<Vec<f64>, Failure> {
        let values: Vec<f64> = s.value.iter().map(to_f64).collect();
        if values.iter().any(|v| !v.is_finite()) {
            return self.error(key, &s.origin, "a value is too large for a 64-bit float");
        }
        Ok(values)
    }

    /// σ per channel and the smoothness of the noise in `table`: what the
    /// noise's generation needs, beyond the agent's specification (which
    /// has checked σ, and the smoothness the agent assumes).
    fn noise_parameters(&self, table: &str, noise: &Noise) -> Result<(Vec<f64>, f64), Failure> {
        let smoothness_key = format!("{table}.smoothness");
        spec::check_smoothness(&smoothness_key, &noise.smoothness.value)
            .or_else(|e| self.error(&smoothness_key, &noise.smoothness.origin, e))?;
        if let (Some(setting), false) = (&noise.agent_precision, table == "observation_noise") {
            return self.error(
                &format!("{table}.agent_precision"),
                &setting.origin,
                "only the observation noise has an estimated precision; move the key to [observation_noise]",
            );
        }
        Ok((noise.sigma.value.iter().map(to_f64).collect(), to_f64(&noise.smoothness.value)))
    }

    fn noise_plan(&self, table: &str, noise: &Noise, h: f64) -> Result<NoisePlan, Failure> {
        let (sigma, smoothness) = self.noise_parameters(table, noise)?;
        let smoothness_key = format!("{table}.smoothness");
        let taps = match &noise.source.value {
            NoiseSource::Seed(_) => {
                // The kernel alone must fit: 2·6s/h + 1 taps.
                let reach = KERNEL_CUTOFF * smoothness / h;
                if 16.0 * reach > MEMORY_LIMIT_BYTES {
                    return self.error(
                        &smoothness_key,
                        &noise.smoothness.origin,
                        format_args!(
                            "a smoothness of {smoothness} s at a sample time of {h} s needs a kernel of {:.3e} taps",
                            2.0 * reach + 1.0
                        ),
                    );
                }
                gaussian_kernel(smoothness, h)
                    .map_err(|e| usage(format!("{}: {e}", self.place(&smoothness_key, &noise.smoothness.origin))))?
                    .len()
            }
            NoiseSource::File(_) => 0,
        };
        let source_key = match noise.source.value {
            NoiseSource::Seed(_) => format!("{table}.seed"),
            NoiseSource::File(_) => format!("{table}.file"),
        };
        Ok(NoisePlan {
            sigma,
            smoothness,
            source: noise.source.value.clone(),
            place: self.place(&source_key, &noise.source.origin),
            taps,
        })
    }
}

/// A checked configuration in the runtime's types, ready to run.
#[derive(Debug)]
pub struct Plan {
    /// The scenario.
    pub scenario: Scenario,
    /// States n, outputs q, inputs l, embedding order p.
    pub dims: (usize, usize, usize, usize),
    /// The agent, derived exactly and rounded; its initial belief and
    /// action are still zero.
    pub agent: RuntimeAgent,
    /// The plant at x₀.
    pub plant: LtiPlant,
    /// The set point (n values).
    pub set_point: Vec<f64>,
    /// x₀ (n values).
    pub initial_state: Vec<f64>,
    /// u₀ (l values).
    pub initial_input: Vec<f64>,
    /// Run settings (with the actuator's saturation, if any).
    pub settings: RunSettings,
    /// The set-point schedule's changes, by sample.
    pub schedule: Vec<SetPointChange>,
    /// The initial set point and every scheduled one, with the input each needs.
    pub set_points: Vec<SetPointCheck>,
    /// Noise samples the scenario needs (more than the steps for `gp = 1`).
    pub noise_samples: usize,
    /// Process noise.
    pub process: NoisePlan,
    /// Observation noise.
    pub observation: NoisePlan,
    /// RMSE from this time on, in seconds.
    pub settling_time: f64,
    /// Duration T in seconds.
    pub duration: f64,
    /// Sample time h in seconds.
    pub sample_time: f64,
}

/// A noise source in the runtime's types.
#[derive(Debug, Clone)]
pub struct NoisePlan {
    /// σ per channel.
    pub sigma: Vec<f64>,
    /// Kernel width s.
    pub smoothness: f64,
    /// Seed or file.
    pub source: NoiseSource,
    /// How errors about the source name it (`config.toml:9: key
    /// 'process_noise.file'` or `--process-noise`).
    pub place: String,
    /// Kernel taps, 0 for a file.
    pub taps: usize,
}

/// The keys a table may hold.
const TOP_KEYS: &[&str] = &[
    "scenario",
    "plant",
    "set_point",
    "initial_state",
    "initial_input",
    "process_noise",
    "observation_noise",
    "stencil",
    "accuracy",
    "stride",
    "window",
    "degree",
    "embedding_order",
    "forward_model",
    "prior_dynamics",
    "integrator",
    "plant_integration",
    "learning_rate",
    "sample_time",
    "duration",
    "settling_time",
    "divergence_bound",
    "action_delivery",
    "input_limits",
    "set_point_schedule",
    "faults",
    "role",
    "input",
    "input_order",
    "input_prior",
    "tuning_seed",
];
const INPUT_PRIOR_KEYS: &[&str] = &["mean", "sigma", "smoothness"];
const LIMIT_KEYS: &[&str] = &["min", "max"];
const SCHEDULE_KEYS: &[&str] = &["time", "value"];
const FAULT_KEYS: &[&str] = &["drop_rate", "seed", "bursts", "outliers"];
const BURST_KEYS: &[&str] = &["start", "length"];
const OUTLIER_KEYS: &[&str] = &["time", "value"];
const PLANT_KEYS: &[&str] = &["A", "B", "C", "D"];
const NOISE_KEYS: &[&str] = &["sigma", "smoothness", "agent_smoothness", "agent_precision", "seed", "file"];
const RATE_KEYS: &[&str] = &["perception", "action"];

/// Listing B.8's names and their keys here.
const LISTING_NAMES: &[(&str, &str)] = &[
    ("gp", "scenario"),
    ("xref", "set_point"),
    ("x0", "initial_state"),
    ("u0", "initial_input"),
    ("sigma_w", "process_noise.sigma"),
    ("s_w", "process_noise.smoothness"),
    ("seed_w", "process_noise.seed"),
    ("sigma_z", "observation_noise.sigma"),
    ("s_z", "observation_noise.smoothness"),
    ("seed_z", "observation_noise.seed"),
    ("diffmethod", "stencil"),
    ("o", "accuracy"),
    ("p", "embedding_order"),
    ("alpha_mu", "learning_rate.perception"),
    ("alpha_u", "learning_rate.action"),
    ("dt", "sample_time"),
    ("T", "duration"),
];

/// Every full key path, for suggestions across tables.
fn all_paths() -> Vec<String> {
    let mut paths = Vec::new();
    for top in TOP_KEYS {
        let nested: &[&str] = match *top {
            "plant" => PLANT_KEYS,
            "process_noise" | "observation_noise" => NOISE_KEYS,
            "learning_rate" => RATE_KEYS,
            "input_limits" => LIMIT_KEYS,
            "set_point_schedule" => SCHEDULE_KEYS,
            "faults" => FAULT_KEYS,
            "input_prior" => INPUT_PRIOR_KEYS,
            _ => &[],
        };
        if nested.is_empty() {
            paths.push(top.to_string());
        }
        for key in nested {
            paths.push(format!("{top}.{key}"));
        }
    }
    paths
}

/// The known key `word` most likely means in table `table` ("" at the top).
fn suggest(table: &str, word: &str, known: &[&str]) -> Option<String> {
    let full = |k: &str| if table.is_empty() { k.to_string() } else { format!("{table}.{k}") };
    if let Some((_, key)) = LISTING_NAMES.iter().find(|(name, _)| *name == word) {
        return Some(key.to_string());
    }
    if let Some(k) = closest(word, known.iter().copied()) {
        return Some(full(k));
    }
    // A key of another table: `sigma` at the top means a noise's sigma.
    let paths = all_paths();
    let matches: Vec<&String> =
        paths.iter().filter(|p| p.rsplit('.').next().is_some_and(|last| last.eq_ignore_ascii_case(word))).collect();
    match matches.as_slice() {
        [] => None,
        [one] => Some(one.to_string()),
        many => Some(many.iter().map(|s| s.as_str()).collect::<Vec<_>>().join("' or '")),
    }
}

pub(crate) use activeinf_exact::spec::closest;

type Entry<'d, 'i> = (&'d Spanned<std::borrow::Cow<'i, str>>, &'d Spanned<DeValue<'i>>);

/// Reads a parsed document into a [`Config`], one key at a time.
struct Reader<'t> {
    text: &'t str,
    name: &'t str,
    dir: &'t Path,
    line_starts: Vec<usize>,
}

impl<'t> Reader<'t> {
    fn new(text: &'t str, name: &'t str, dir: &'t Path) -> Self {
        let line_starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Reader { text, name, dir, line_starts }
    }

    /// 1-based line of a byte offset.
    fn line(&self, offset: usize) -> usize {
        self.line_starts.partition_point(|&start| start <= offset)
    }

    fn fail<T>(&self, line: usize, key: &str, message: impl std::fmt::Display) -> Result<T, Failure> {
        Err(usage(format!("{}:{line}: key '{key}': {message}", self.name)))
    }

    /// A string value read by `from_name` (a stencil, forward model or
    /// integrator name); its error is the key's.
    fn named<T>(
        &self,
        line: usize,
        key: &str,
        value: &Spanned<DeValue<'_>>,
        from_name: impl FnOnce(&str) -> Result<T, SpecError>,
    ) -> Result<T, Failure> {
        let Some(text) = value.get_ref().as_str() else {
            return self.fail(line, key, format_args!("expected a string, found {}", kind(value)));
        };
        from_name(text).or_else(|e| self.fail(line, key, e))
    }

    fn read(&self, config: &mut Config) -> Result<(), Failure> {
        let document = DeTable::parse(self.text).map_err(|e| {
            let line = e.span().map_or(1, |s| self.line(s.start));
            let message: Vec<&str> = e.message().lines().map(str::trim).filter(|l| !l.is_empty()).collect();
            usage(format!("{}:{line}: invalid TOML: {}", self.name, message.join("; ")))
        })?;
        for (key, value) in self.entries(document.get_ref()) {
            let name = key.get_ref().as_ref();
            let line = self.line(value.span().start);
            let at = Origin::File(line);
            match name {
                "scenario" => {
                    let gp = self.integer(name, value)?;
                    let gp = u8::try_from(gp).ok().filter(|gp| *gp <= 3).map_or_else(
                        || {
                            self.fail(
                                line,
                                name,
                                format_args!(
                                    "{gp} is not a scenario: 0 (on-line), 1 (generalised plant, extra noise samples), \
                                     2 (no extra samples) or 3 (as 2, growing order)"
                                ),
                            )
                        },
                        Ok,
                    )?;
                    config.scenario = Setting { value: gp, origin: at };
                }
                "plant" => {
                    for (key, value) in self.table("plant", key, value, PLANT_KEYS)? {
                        let sub = key.get_ref().as_ref();
                        let path = format!("plant.{sub}");
                        let matrix = Setting {
                            value: self.matrix(&path, value)?,
                            origin: Origin::File(self.line(value.span().start)),
                        };
                        match sub {
                            "A" => config.a = matrix,
                            "B" => config.b = matrix,
                            "C" => config.c = matrix,
                            _ => config.d = Some(matrix),
                        }
                    }
                }
                "set_point" => config.set_point = Setting { value: self.vector(name, value)?, origin: at },
                "initial_state" => {
                    config.initial_state = Some(Setting { value: self.vector(name, value)?, origin: at })
                }
                "initial_input" => {
                    config.initial_input = Some(Setting { value: self.vector(name, value)?, origin: at })
                }
                "process_noise" => self.noise(name, key, value, &mut config.process_noise)?,
                "observation_noise" => self.noise(name, key, value, &mut config.observation_noise)?,
                "stencil" => {
                    let stencil = match self.named(line, name, value, spec::stencil_from_name)? {
                        StencilName::LeastSquares => {
                            config.least_squares = true;
                            Stencil::Backward
                        }
                        StencilName::Differences(stencil) => stencil,
                    };
                    config.stencil = Setting { value: stencil, origin: at };
                }
                "stride" => config.stride = Setting { value: self.count(name, value)?, origin: at },
                "window" => config.window = Some(Setting { value: self.count(name, value)?, origin: at }),
                "degree" => config.degree = Some(Setting { value: self.count(name, value)?, origin: at }),
                "accuracy" => config.accuracy = Setting { value: self.count(name, value)?, origin: at },
                "embedding_order" => config.embedding_order = Setting { value: self.count(name, value)?, origin: at },
                "forward_model" => {
                    let kind = self.named(line, name, value, ForwardModelKind::from_name)?;
                    config.forward_model = Setting { value: kind, origin: at };
                }
                "prior_dynamics" => {
                    config.prior_dynamics = Some(Setting { value: self.matrix(name, value)?, origin: at })
                }
                "integrator" => {
                    let integrator = self.named(line, name, value, Integrator::from_name)?;
                    config.integrator = Setting { value: integrator, origin: at };
                }
                "plant_integration" => {
                    let plant = self.named(line, name, value, PlantIntegration::from_name)?;
                    config.plant_integration = Setting { value: plant, origin: at };
                }
                "learning_rate" => {
                    for (key, value) in self.table("learning_rate", key, value, RATE_KEYS)? {
                        let sub = key.get_ref().as_ref();
                        let path = format!("learning_rate.{sub}");
                        let rate = Setting {
                            value: self.number(&path, value)?,
                            origin: Origin::File(self.line(value.span().start)),
                        };
                        match sub {
                            "perception" => config.perception_rate = rate,
                            _ => config.action_rate = rate,
                        }
                    }
                }
                "sample_time" => config.sample_time = Setting { value: self.number(name, value)?, origin: at },
                "duration" => config.duration = Setting { value: self.number(name, value)?, origin: at },
                "settling_time" => config.settling_time = Setting { value: self.number(name, value)?, origin: at },
                "divergence_bound" => {
                    config.divergence_bound = Setting { value: self.number(name, value)?, origin: at }
                }
                "action_delivery" => {
                    let Some(delivery) = value.get_ref().as_str().and_then(ActionDelivery::from_name) else {
                        return self.fail(
                            line,
                            name,
                            "expected \"zero_order\" (ũ⁽⁰⁾ held over the period, as in the thesis) or \"taylor\" \
                             (the Taylor expansion of ũ over the period)",
                        );
                    };
                    config.action_delivery = Setting { value: delivery, origin: at };
                }
                "input_limits" => {
                    for (key, value) in self.table("input_limits", key, value, LIMIT_KEYS)? {
                        let sub = key.get_ref().as_ref();
                        let path = format!("input_limits.{sub}");
                        let bounds = Some(Setting {
                            value: self.vector(&path, value)?,
                            origin: Origin::File(self.line(value.span().start)),
                        });
                        match sub {
                            "min" => config.input_min = bounds,
                            _ => config.input_max = bounds,
                        }
                    }
                }
                "set_point_schedule" => config.set_point_schedule = self.schedule(key, value)?,
                "faults" => {
                    config.faults = Setting { value: self.faults(key, value)?, origin: at };
                }
                "role" => config.role = Setting { value: self.named(line, name, value, Role::from_name)?, origin: at },
                "input" => {
                    config.input =
                        Some(Setting { value: self.named(line, name, value, InputKind::from_name)?, origin: at })
                }
                "input_order" => config.input_order = Some(Setting { value: self.count(name, value)?, origin: at }),
                "tuning_seed" => config.tuning_seed = Setting { value: self.integer(name, value)?, origin: at },
                "input_prior" => {
                    for (key, value) in self.table("input_prior", key, value, INPUT_PRIOR_KEYS)? {
                        let sub = key.get_ref().as_ref();
                        let path = format!("input_prior.{sub}");
                        let at = Origin::File(self.line(value.span().start));
                        match sub {
                            "mean" => {
                                config.input_prior_mean =
                                    Some(Setting { value: self.vector(&path, value)?, origin: at })
                            }
                            "sigma" => {
                                config.input_prior_sigma =
                                    Some(Setting { value: self.vector(&path, value)?, origin: at })
                            }
                            _ => {
                                config.input_prior_smoothness =
                                    Some(Setting { value: self.number(&path, value)?, origin: at })
                            }
                        }
                    }
                }
                _ => return Err(self.unknown("", key, TOP_KEYS)),
            }
        }
        Ok(())
    }

    /// The `[faults]` table: `drop_rate` in [0, 1], `seed`, `bursts = [{ start
    /// = t, length = n }, …]` and `outliers = [{ time = t, value = v }, …]`.
    fn faults(
        &self,
        key: &Spanned<std::borrow::Cow<'_, str>>,
        value: &Spanned<DeValue<'_>>,
    ) -> Result<SampleFaults, Failure> {
        let mut faults = SampleFaults::default();
        for (key, value) in self.table("faults", key, value, FAULT_KEYS)? {
            let sub = key.get_ref().as_ref();
            let path = format!("faults.{sub}");
            let line = self.line(value.span().start);
            match sub {
                "drop_rate" => {
                    let rate = self.number(&path, value)?;
                    if rate.is_negative() || rate > Rational::from_integer(1.into()) {
                        return self.fail(
                            line,
                            &path,
                            format_args!("a rate is a probability in [0, 1], got {}", format_rational(&rate)),
                        );
                    }
                    faults.drop_rate = to_f64(&rate);
                }
                "seed" => faults.seed = self.integer(&path, value)?,
                "bursts" => {
                    for (i, item) in self.list_of_tables(&path, value, BURST_KEYS)?.into_iter().enumerate() {
                        let at = format!("{path}[{i}]");
                        let start = self.time_in(line, &at, &item, "start")?;
                        let length = match item.iter().find(|(k, _)| k.get_ref().as_ref() == "length") {
                            Some((_, v)) => self.count(&format!("{at}.length"), v)?,
                            None => {
                                return self.fail(line, &at, "a burst needs `start` (seconds) and `length` (samples)")
                            }
                        };
                        faults.bursts.push(Burst { start, length });
                    }
                }
                _ => {
                    for (i, item) in self.list_of_tables(&path, value, OUTLIER_KEYS)?.into_iter().enumerate() {
                        let at = format!("{path}[{i}]");
                        let time = self.time_in(line, &at, &item, "time")?;
                        let value = match item.iter().find(|(k, _)| k.get_ref().as_ref() == "value") {
                            Some((_, v)) => to_f64(&self.number(&format!("{at}.value"), v)?),
                            None => return self.fail(line, &at, "an outlier needs `time` (seconds) and `value`"),
                        };
                        faults.outliers.push(Outlier { time, value });
                    }
                }
            }
        }
        Ok(faults)
    }

    /// The entries of each inline table of the list `value`, each a known key.
    fn list_of_tables<'d, 'i>(
        &self,
        key: &str,
        value: &'d Spanned<DeValue<'i>>,
        known: &[&str],
    ) -> Result<Vec<Vec<Entry<'d, 'i>>>, Failure> {
        let line = self.line(value.span().start);
        let expected = || format!("expected a list of tables such as [{{ {} }}]", known.join(" = …, "));
        let Some(items) = value.get_ref().as_array() else {
            return self.fail(line, key, format_args!("{}, found {}", expected(), kind(value)));
        };
        let mut tables = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let Some(table) = item.get_ref().as_table() else {
                return self.fail(
                    self.line(item.span().start),
                    key,
                    format_args!("{}, found {}", expected(), kind(item)),
                );
            };
            let entries = self.entries(table);
            if let Some((k, _)) = entries.iter().find(|(k, _)| !known.contains(&k.get_ref().as_ref())) {
                return self.fail(
                    self.line(k.span().start),
                    &format!("{key}[{i}].{}", k.get_ref()),
                    format_args!("unknown key; the keys are {}", known.join(", ")),
                );
            }
            tables.push(entries);
        }
        Ok(tables)
    }

    /// The non-negative time under `name` in an inline table at `at`.
    fn time_in(&self, line: usize, at: &str, entries: &[Entry<'_, '_>], name: &str) -> Result<f64, Failure> {
        let Some((_, value)) = entries.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
            return self.fail(line, at, format_args!("`{name}` (seconds) is missing"));
        };
        let path = format!("{at}.{name}");
        let t = self.number(&path, value)?;
        if t.is_negative() {
            return self.fail(
                self.line(value.span().start),
                &path,
                format_args!("a time must not be negative, got {}", format_rational(&t)),
            );
        }
        Ok(to_f64(&t))
    }

    /// A table's entries in the order they appear in the file, so that the
    /// first error reported is the first in the file.
    fn entries<'d, 'i>(&self, table: &'d DeTable<'i>) -> Vec<Entry<'d, 'i>> {
        let mut entries: Vec<Entry<'d, 'i>> = table.iter().collect();
        entries.sort_by_key(|(key, _)| key.span().start);
        entries
    }

    fn unknown(&self, table: &str, key: &Spanned<std::borrow::Cow<'_, str>>, known: &[&str]) -> Failure {
        let word = key.get_ref().as_ref();
        let path = if table.is_empty() { word.to_string() } else { format!("{table}.{word}") };
        let hint = match suggest(table, word, known) {
            Some(s) => format!(" (did you mean '{s}'?)"),
            None => String::new(),
        };
        let place = if table.is_empty() { "at the top level".to_string() } else { format!("in [{table}]") };
        usage(format!(
            "{}:{}: key '{path}': unknown key{hint}; the keys {place} are {}",
            self.name,
            self.line(key.span().start),
            known.join(", ")
        ))
    }

    /// The entries of the table under `name`, each a known key.
    fn table<'d, 'i>(
        &self,
        name: &str,
        key: &Spanned<std::borrow::Cow<'i, str>>,
        value: &'d Spanned<DeValue<'i>>,
        known: &[&str],
    ) -> Result<Vec<Entry<'d, 'i>>, Failure> {
        let Some(table) = value.get_ref().as_table() else {
            return self.fail(
                self.line(key.span().start),
                name,
                format_args!("expected a table ([{name}] with keys {}), found {}", known.join(", "), kind(value)),
            );
        };
        let entries = self.entries(table);
        if let Some((key, _)) = entries.iter().find(|(k, _)| !known.contains(&k.get_ref().as_ref())) {
            return Err(self.unknown(name, key, known));
        }
        Ok(entries)
    }

    /// `[[set_point_schedule]]`: an array of tables, each with `time` and `value`.
    fn schedule(
        &self,
        key: &Spanned<std::borrow::Cow<'_, str>>,
        value: &Spanned<DeValue<'_>>,
    ) -> Result<Vec<ScheduleEntry>, Failure> {
        let name = "set_point_schedule";
        let Some(items) = value.get_ref().as_array() else {
            return self.fail(
                self.line(key.span().start),
                name,
                format_args!("expected entries [[set_point_schedule]] with `time` and `value`, found {}", kind(value)),
            );
        };
        let mut entries = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let mut time = None;
            let mut set_point = None;
            for (sub, value) in self.table(name, key, item, SCHEDULE_KEYS)? {
                let at = Origin::File(self.line(value.span().start));
                let path = format!("{name}[{i}].{}", sub.get_ref());
                match sub.get_ref().as_ref() {
                    "time" => time = Some(Setting { value: self.number(&path, value)?, origin: at }),
                    _ => set_point = Some(Setting { value: self.vector(&path, value)?, origin: at }),
                }
            }
            let line = self.line(item.span().start);
            let (Some(time), Some(value)) = (time, set_point) else {
                return self.fail(
                    line,
                    &format!("{name}[{i}]"),
                    "an entry needs both `time` (seconds) and `value` (the set point, one value per state)",
                );
            };
            entries.push(ScheduleEntry { time, value });
        }
        Ok(entries)
    }

    fn noise(
        &self,
        name: &str,
        key: &Spanned<std::borrow::Cow<'_, str>>,
        value: &Spanned<DeValue<'_>>,
        noise: &mut Noise,
    ) -> Result<(), Failure> {
        let entries = self.table(name, key, value, NOISE_KEYS)?;
        let mut seed_line = None;
        let mut file_line = None;
        for (key, value) in entries {
            let sub = key.get_ref().as_ref();
            let path = format!("{name}.{sub}");
            let line = self.line(value.span().start);
            let at = Origin::File(line);
            match sub {
                "sigma" => noise.sigma = Setting { value: self.vector(&path, value)?, origin: at },
                "smoothness" => noise.smoothness = Setting { value: self.number(&path, value)?, origin: at },
                "agent_smoothness" => {
                    noise.agent_smoothness = Some(Setting { value: self.number(&path, value)?, origin: at })
                }
                "agent_precision" => {
                    let Some(name) = value.get_ref().as_str() else {
                        return self.fail(line, &path, format_args!("expected a string, found {}", kind(value)));
                    };
                    let precision = spec::precision_from_name(&path, name).or_else(|e| self.fail(line, &path, e))?;
                    noise.agent_precision = Some(Setting { value: precision, origin: at });
                }
                "seed" => {
                    let seed = self.integer(&path, value)?;
                    noise.source = Setting { value: NoiseSource::Seed(seed), origin: at };
                    seed_line = Some(line);
                }
                _ => {
                    let Some(text) = value.get_ref().as_str() else {
                        return self.fail(
                            line,
                            &path,
                            format_args!("expected a file name (a string), found {}", kind(value)),
                        );
                    };
                    if text.is_empty() {
                        return self.fail(line, &path, "the file name is empty");
                    }
                    noise.source = Setting { value: NoiseSource::File(self.dir.join(text)), origin: at };
                    file_line = Some(line);
                }
            }
        }
        if let (Some(_), Some(line)) = (seed_line, file_line) {
            return self.fail(
                line,
                &format!("{name}.file"),
                format_args!("give either 'seed' (generated noise) or 'file' (recorded noise), not both"),
            );
        }
        Ok(())
    }

    /// A non-negative integer.
    fn integer(&self, key: &str, value: &Spanned<DeValue<'_>>) -> Result<u64, Failure> {
        let line = self.line(value.span().start);
        match value.get_ref() {
            DeValue::Integer(i) => u64::from_str_radix(i.as_str(), i.radix())
                .or_else(|_| self.fail(line, key, format_args!("{i} is not a non-negative 64-bit integer"))),
            other => self.fail(line, key, format_args!("expected a non-negative integer, found {}", other.type_str())),
        }
    }

    /// A non-negative integer that indexes memory (orders).
    fn count(&self, key: &str, value: &Spanned<DeValue<'_>>) -> Result<usize, Failure> {
        let v = self.integer(key, value)?;
        usize::try_from(v).or_else(|_| self.fail(self.line(value.span().start), key, format_args!("{v} is too large")))
    }

    /// An exact number from an integer, a float token or a string.
    fn number(&self, key: &str, value: &Spanned<DeValue<'_>>) -> Result<Rational, Failure> {
        self.number_in(key, value, "")
    }

    /// [`Reader::number`], with `context` (such as `row 2, entry 1: `)
    /// before the message of an error.
    fn number_in(&self, key: &str, value: &Spanned<DeValue<'_>>, context: &str) -> Result<Rational, Failure> {
        let line = self.line(value.span().start);
        let fail = |message: String| self.fail(line, key, format_args!("{context}{message}"));
        let text = match value.get_ref() {
            DeValue::Integer(i) if i.radix() != 10 => {
                return match i128::from_str_radix(i.as_str(), i.radix()) {
                    Ok(v) => Ok(Rational::from_integer(v.into())),
                    Err(_) => fail(format!("{i} is out of range")),
                }
            }
            DeValue::Integer(i) => i.as_str(),
            DeValue::Float(f) => f.as_str(),
            DeValue::String(s) => s.as_ref(),
            _ => return fail(format!("expected a number (e.g. 0.05 or \"1/3\"), found {}", kind(value))),
        };
        if text.contains("inf") || text.contains("nan") {
            return fail(format!("{text} is not a finite number"));
        }
        parse_rational(text).or_else(|e| fail(e.to_string()))
    }

    /// A list of exact numbers, or one bare number.
    fn vector(&self, key: &str, value: &Spanned<DeValue<'_>>) -> Result<Vec<Rational>, Failure> {
        match value.get_ref().as_array() {
            Some(items) => {
                if items.is_empty() {
                    return self.fail(self.line(value.span().start), key, "the list is empty");
                }
                items.iter().map(|item| self.number(key, item)).collect()
            }
            None => Ok(vec![self.number(key, value)?]),
        }
    }

    /// Rows of exact numbers, or one bare number for a 1×1 matrix; the
    /// rows are checked by [`spec::check_rows`].
    fn matrix(&self, key: &str, value: &Spanned<DeValue<'_>>) -> Result<Matrix, Failure> {
        let Some(rows) = value.get_ref().as_array() else {
            return Ok(Matrix::from_rows(vec![vec![self.number(key, value)?]]));
        };
        let mut lists = Vec::with_capacity(rows.len());
        for (r, row) in rows.iter().enumerate() {
            let Some(entries) = row.get_ref().as_array() else {
                let line = self.line(row.span().start);
                if matches!(row.get_ref(), DeValue::Integer(_) | DeValue::Float(_)) {
                    return self.fail(line, key, spec::MatrixError::NotARow { row: r + 1 });
                }
                return self.fail(
                    line,
                    key,
                    format_args!(
                        "row {} is {}, not a list: a matrix is a list of rows, e.g. [[-1, 0], [0, -2]]",
                        r + 1,
                        kind(row)
                    ),
                );
            };
            lists.push(entries);
        }
        if let Err(e) = spec::check_rows(lists.iter().map(|entries| entries.len())) {
            let line = e.row().map_or(value.span().start, |row| rows[row - 1].span().start);
            return self.fail(self.line(line), key, e);
        }
        let mut out = Vec::with_capacity(rows.len());
        for (r, entries) in lists.iter().enumerate() {
            let values = entries
                .iter()
                .enumerate()
                .map(|(c, v)| self.number_in(key, v, &format!("row {}, entry {}: ", r + 1, c + 1)))
                .collect::<Result<Vec<Rational>, Failure>>()?;
            out.push(values);
        }
        Ok(Matrix::from_rows(out))
    }
}

/// `n` and the noun in the right number ("1 row", "2 rows").
fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// "a string", "a table", … for messages.
fn kind(value: &Spanned<DeValue<'_>>) -> String {
    let t = value.get_ref().type_str();
    let article = if t.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
    format!("{article} {t}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Config, String> {
        Config::from_toml(text, "c.toml", Path::new(".")).map_err(|e| e.to_string())
    }

    #[test]
    fn numbers_are_exact() {
        let c = read("sample_time = 0.001\nduration = \"1/3\"\n[process_noise]\nsigma = [5e-2]\n").unwrap();
        assert_eq!(c.sample_time.value, Rational::new(1.into(), 1000.into()));
        assert_eq!(c.duration.value, Rational::new(1.into(), 3.into()));
        assert_eq!(c.process_noise.sigma.value, vec![Rational::new(1.into(), 20.into())]);
        assert_eq!(c.sample_time.origin, Origin::File(1));
    }

    #[test]
    fn unknown_keys_suggest() {
        let e = read("[plant]\nA = [[-1]]\nb = [[1]]\n").unwrap_err();
        assert!(e.contains("c.toml:3: key 'plant.b': unknown key (did you mean 'plant.B'?)"), "{e}");
        let e = read("embeding_order = 3\n").unwrap_err();
        assert!(e.contains("did you mean 'embedding_order'"), "{e}");
        let e = read("dt = 0.01\n").unwrap_err();
        assert!(e.contains("did you mean 'sample_time'"), "{e}");
        let e = read("sigma = [1]\n").unwrap_err();
        assert!(e.contains("'process_noise.sigma' or 'observation_noise.sigma'"), "{e}");
        assert_eq!(suggest("", "zzzz", TOP_KEYS), None);
    }

    #[test]
    fn errors_name_the_line_and_key() {
        let e = read("\n\n[plant]\nA = [[-1, 2], [1]]\n").unwrap_err();
        assert!(e.starts_with("error: c.toml:4: key 'plant.A': row 2 has 1 entry but row 1 has 2;"), "{e}");
        let e = read("sample_time = -0.001\n").unwrap();
        let e = e.check().unwrap_err().to_string();
        assert!(e.contains("c.toml:1: key 'sample_time': the sample time must be positive"), "{e}");
        let e = read("x = [\n").unwrap_err();
        assert!(e.starts_with("error: c.toml:"), "{e}");
        assert!(!e.contains('\n'));
    }

    #[test]
    fn action_delivery_is_checked() {
        let c = read("action_delivery = \"taylor\"\n").unwrap();
        assert_eq!(c.check().unwrap().settings.action_delivery, ActionDelivery::Taylor);
        assert_eq!(read("").unwrap().check().unwrap().settings.action_delivery, ActionDelivery::ZeroOrder);
        let e = read("action_delivery = \"held\"\n").unwrap_err();
        assert!(e.contains("c.toml:1: key 'action_delivery': expected \"zero_order\""), "{e}");
        let c = read("scenario = 2\nembedding_order = 5\naction_delivery = \"taylor\"\n").unwrap();
        let e = c.check().unwrap_err().to_string();
        assert!(e.contains("c.toml:3: key 'action_delivery': \"taylor\" is for the on-line scenario 0"), "{e}");
    }

    #[test]
    fn agent_precision_is_checked() {
        let c = read("[observation_noise]\nagent_precision = \"estimator\"\n").unwrap();
        assert_eq!(c.agent_config().unwrap().model.observation_precision, ObservationPrecision::Estimator);
        assert_eq!(read("").unwrap().agent_config().unwrap().model.observation_precision, ObservationPrecision::Ideal);
        let e = read("[observation_noise]\nagent_precision = \"exact\"\n").unwrap_err();
        assert!(e.contains("c.toml:2: key 'observation_noise.agent_precision': unknown observation precision"), "{e}");
        let e = read("[process_noise]\nagent_precision = \"estimator\"\n").unwrap().agent_config().unwrap_err();
        let e = e.to_string();
        assert!(e.contains("c.toml:2: key 'process_noise.agent_precision': only the observation noise"), "{e}");
    }

    #[test]
    fn integrators_are_read_and_checked() {
        let c = read("integrator = \"exponential\"\nplant_integration = \"zoh\"\n").unwrap();
        assert_eq!(c.agent_config().unwrap().integrator, Integrator::Exponential);
        assert_eq!(c.check().unwrap().plant.integration(), PlantIntegration::Zoh);
        let defaults = read("").unwrap();
        assert_eq!(defaults.agent_config().unwrap().integrator, Integrator::Euler);
        assert_eq!(defaults.check().unwrap().plant.integration(), PlantIntegration::Euler);
        let e = read("integrator = \"exponentail\"\n").unwrap_err();
        assert!(e.contains("c.toml:1: key 'integrator': unknown integrator `exponentail`"), "{e}");
        assert!(e.contains("did you mean `exponential`?"), "{e}");
        let e = read("plant_integration = \"exact\"\n").unwrap_err();
        assert!(e.contains("c.toml:1: key 'plant_integration': unknown plant integration `exact`"), "{e}");
        let checked = |text: &str| read(text).unwrap().check().map(|_| ()).unwrap_err().to_string();
        let e = checked("scenario = 2\nembedding_order = 5\nplant_integration = \"zoh\"\n");
        assert!(e.contains("c.toml:3: key 'plant_integration': \"zoh\" is for the on-line scenario 0"), "{e}");
        let e = checked("action_delivery = \"taylor\"\nplant_integration = \"zoh\"\n");
        assert!(
            e.contains("c.toml:2: key 'plant_integration'") && e.contains("action_delivery = \"zero_order\""),
            "{e}"
        );
        let e = read("integrator = 1\n").unwrap_err();
        assert!(e.contains("c.toml:1: key 'integrator': expected a string"), "{e}");
    }

    #[test]
    fn forward_model_is_read_and_checked() {
        let singular =
            "[plant]\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\nC = [[1, 0]]\n[process_noise]\nsigma = [0.05, 0.05]\n";
        let c = read(&format!("forward_model = \"markov\"\nset_point = [1, 0]\n{singular}")).unwrap();
        assert_eq!(c.agent_config().unwrap().model.forward_model, ForwardModelKind::Markov);
        assert_eq!(read("").unwrap().agent_config().unwrap().model.forward_model, ForwardModelKind::SteadyState);
        let e = read(&format!("set_point = [1, 0]\n{singular}")).unwrap().agent_config().unwrap_err().to_string();
        assert!(
            e.contains("c.toml:3: key 'plant.A': A is singular") && e.contains("forward_model = \"markov\""),
            "{e}"
        );
        let e = read("forward_model = \"markow\"\n").unwrap_err();
        assert!(e.contains("c.toml:1: key 'forward_model': unknown forward model `markow`"), "{e}");
        assert!(e.contains("did you mean `markov`?"), "{e}");
        let e = read("forward_model = 1\n").unwrap_err();
        assert!(e.contains("expected a string"), "{e}");
    }

    #[test]
    fn prior_dynamics_are_read_and_checked() {
        let plant =
            "[plant]\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\nC = [[1, 0]]\n[process_noise]\nsigma = [0.05, 0.05]\n";
        let head = "forward_model = \"markov\"\nset_point = [1, 0]\n";
        let c = read(&format!("{head}prior_dynamics = [[0, 1], [-4, -4]]\n{plant}")).unwrap();
        let prior = c.agent_config().unwrap().model.prior_dynamics.expect("given");
        assert_eq!(prior[(1, 0)], q("-4"));
        assert_eq!(read("").unwrap().agent_config().unwrap().model.prior_dynamics, None);
        let e = read(&format!("{head}prior_dynamics = [[0, 1], [0, -1]]\n{plant}"))
            .unwrap()
            .agent_config()
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.toml:3: key 'prior_dynamics': the prior's dynamics are not stable"), "{e}");
        let e = read("prior_dynamics = 2\n").unwrap().agent_config().unwrap_err().to_string();
        assert!(e.contains("c.toml:1: key 'prior_dynamics'"), "{e}");
    }

    #[test]
    fn the_agent_alone_needs_only_its_own_settings() {
        let c = read("duration = -1\n[learning_rate]\nperception = \"1/3\"\n").unwrap();
        assert!(c.check().is_err());
        let agent = c.agent_config().unwrap();
        assert_eq!(agent.model.order, 3);
        assert_eq!(c.exact_rates().0, &Rational::new(1.into(), 3.into()));
        let e = read("[process_noise]\nsigma = [0]\n").unwrap().agent_config().unwrap_err().to_string();
        assert!(e.contains("c.toml:2: key 'process_noise.sigma': σ (a standard deviation) must be positive"), "{e}");
        let e = read("embedding_order = 13\n").unwrap().agent_config().unwrap_err().to_string();
        assert!(e.contains("key 'embedding_order'"), "{e}");
    }

    #[test]
    fn defaults_check_and_shapes_are_named() {
        let plan = Config::table_5_1().check().unwrap();
        assert_eq!(plan.settings.steps, 5001);
        let plant = "[plant]\nA = [[-1, 0], [0, -1]]\nB = [[1], [1]]\nC = [[1, 0]]\n";
        let e = read(plant).unwrap().check().unwrap_err().to_string();
        assert!(
            e.contains("key 'process_noise.sigma' (not set; table 5.1's [0.05]): 1 value of σ for 2 states of A"),
            "{e}"
        );
        let c = read(&format!("{plant}[process_noise]\nsigma = [0.05, 0.05]\n")).unwrap();
        let e = c.check().unwrap_err().to_string();
        assert!(e.contains("key 'set_point' (not set; table 5.1's [2]): has 1 value, expected 2"), "{e}");
    }
}
