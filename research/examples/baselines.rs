//! Classical baselines against the Active Inference agent on the damped
//! point mass of thesis §5.3–5.4: `A = −1, B = 1, C = 1`, h = 1 ms, coloured
//! process and observation noise with σ = 0.05 and s = 0.1, set point
//! 2 m/s, runs of 5 s from x₀ = 0, the on-line scenario (`gp = 0`).
//!
//! ```text
//! cargo run --release -p activeinf-research --example baselines            # the tables of docs/baselines.md, from the recorded settings
//! cargo run --release -p activeinf-research --example baselines -- --tune  # repeat every search first, then the tables with what it found
//! ```
//!
//! Every controller runs through `simulation::run` (PID and LQG through
//! `simulation::run_controller`, with the same timing) with the same plant and
//! the same noise realisations, so the only difference between rows is the
//! controller. The settings of every tuned row were chosen on the tuning
//! seeds ([`TUNING_SEEDS`]) and are scored on the disjoint table seeds
//! ([`TABLE_SEEDS`]); `--tune` repeats the searches and reports whether
//! they still find the recorded settings.
//!
//! The searches use every core (rayon): independent searches, grid points
//! and seeds run in parallel, and every result is reduced in the serial
//! order, so the choices are those of a run on one thread. Grid points that
//! differ only in their learning rates share one exact derivation
//! ([`Derived`]: the rates enter the loop affinely, [`RateSplit`]).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::Mutex;

use activeinf::runtime::agent::{self, Agent, LearningRates};
use activeinf_exact::agent_model::ObservationPrecision;
use activeinf_exact::spec::PlantIntegration;
use activeinf_exact::stencil::{Embedding, Stencil};
use activeinf_exact::{format_rational, parse_rational, to_f64, Rational};
use activeinf_research::Length;
use activeinf_sim::baselines::{
    run_metrics, EulerModel, Lqg, LqrWeights, Pid, PidGains, RunMetrics, WhiteNoiseModel, Windowed,
};
use activeinf_sim::noise::NoiseSignal;
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};
use activeinf_sim::simulation::{run, run_controller, Trajectory};
use activeinf_sim::stability::{spectral_radius, transition, ActionDelivery, RateSplit, Transition};
use activeinf_sim::thesis::{table_5_1, SETTLING_TIME, SET_POINT};
use num_traits::Zero;
use rayon::prelude::*;

/// h in seconds, for the classical designs.
const H: f64 = 0.001;
/// σ of both noises, for the classical designs.
const SIGMA: f64 = 0.05;
/// (process, observation) noise seeds of the table: 20 pairs.
const TABLE_SEEDS: [(u64, u64); 20] = seed_pairs(1000, 2000);
/// (process, observation) noise seeds every search tunes on: 10 pairs,
/// disjoint from the table's.
const TUNING_SEEDS: [(u64, u64); 10] = seed_pairs(3000, 4000);

const fn seed_pairs<const N: usize>(process: u64, observation: u64) -> [(u64, u64); N] {
    let mut out = [(0, 0); N];
    let mut i = 0;
    while i < N {
        out[i] = (process + i as u64, observation + i as u64);
        i += 1;
    }
    out
}

/// The plant model every controller is designed on: the simulated plant.
const MODEL: EulerModel = EulerModel { a: -1.0, b: 1.0, c: 1.0, h: H };

/// Peak |u| (N) the constrained LQG row may use on any tuning seed: about
/// what the tuned PID uses (7.9), so that row answers whether LQG's lead
/// comes from its start-up kick.
const PEAK_LIMIT: f64 = 8.0;

/// Names of the reference rows.
const PID_ROW: &str = "PID";
const LQG_ROW: &str = "LQG (white-noise Kalman)";
const LQG_LIMITED_ROW: &str = "LQG (white-noise Kalman, peak abs(u) ≤ 8 on the tuning seeds)";

/// Every tuned setting of the table.
#[derive(Debug, Clone, PartialEq)]
struct Tuned {
    pid: PidGains,
    /// LQR weights with the white-noise Kalman filter.
    lqg: LqrWeights,
    /// LQR weights and the factor on the Kalman process variance, both tuned.
    lqg_kalman: (LqrWeights, f64),
    /// LQR weights with the white-noise Kalman filter, peak |u| ≤ [`PEAK_LIMIT`].
    lqg_limited: LqrWeights,
    /// Best Active Inference options per p = 0..=8.
    ai: Vec<Option<AiOptions>>,
}

/// What `--tune` found, recorded so that the tables take seconds, not minutes.
fn recorded() -> Tuned {
    let stencil = |stride| Embedding::Stencil { stencil: Stencil::Backward, accuracy: 1, stride };
    let least_squares = |degree, window| Embedding::LeastSquares { degree, window };
    let (ideal, estimator) = (ObservationPrecision::Ideal, ObservationPrecision::Estimator);
    let ai = [
        (stencil(1), ideal, "19683/327680", "2657205/65536"),
        (stencil(50), estimator, "2/9", "1/5"),
        (stencil(50), ideal, "16/27", "9/40"),
        (least_squares(3, 100), ideal, "8/25", "1/8"),
        (least_squares(4, 100), estimator, "1", "2/15"),
        (least_squares(5, 200), estimator, "9/40", "9/160"),
        (least_squares(6, 400), estimator, "4/225", "1/50"),
        (least_squares(7, 400), estimator, "1/50", "1/50"),
        (least_squares(8, 400), estimator, "1/5", "1/800"),
    ];
    Tuned {
        pid: PidGains { proportional: 4.0, integral: 4.0, derivative: 0.05333333333333334, filter_time: 0.001 },
        lqg: LqrWeights { state: 3333.3333333333335, integral: 3.7037037037037037, input: 1.0 },
        lqg_kalman: (LqrWeights { state: 2080.9835898999136, integral: 1.2831089485726612, input: 1.0 }, 1.125),
        lqg_limited: LqrWeights { state: 14.0625, integral: 0.0016, input: 1.0 },
        ai: ai
            .iter()
            .enumerate()
            .map(|(order, (embedding, precision, perception, action))| {
                Some(AiOptions {
                    order,
                    embedding: *embedding,
                    precision: *precision,
                    perception: q(perception),
                    action: q(action),
                })
            })
            .collect(),
    }
}

fn q(text: &str) -> Rational {
    parse_rational(text).expect("a valid rational")
}

/// The options of an Active Inference agent of table 5.1's model.
#[derive(Debug, Clone, PartialEq)]
struct AiOptions {
    order: usize,
    embedding: Embedding,
    precision: ObservationPrecision,
    perception: Rational,
    action: Rational,
}

impl AiOptions {
    /// Table 5.1: backward differences, o = 1, consecutive samples, α_μ = 0.2, α_u = 0.1.
    fn table_5_1(order: usize) -> Self {
        AiOptions {
            order,
            embedding: Embedding::stencil(Stencil::Backward, 1),
            precision: ObservationPrecision::Ideal,
            perception: q("0.2"),
            action: q("0.1"),
        }
    }

    fn config(&self) -> AgentConfig {
        let mut config = AgentConfig {
            embedding: self.embedding,
            rates: LearningRates { perception: to_f64(&self.perception), action: to_f64(&self.action) },
            ..AgentConfig::table_5_1(self.order)
        };
        config.model.observation_precision = self.precision;
        config
    }

    /// The spectral radius of the noise-free loop once the window is full.
    fn spectral_radius(&self) -> f64 {
        radius(&transition(&self.config(), &self.perception, &self.action).expect("a valid configuration"))
    }

    /// Whether `other` differs from `self` at most in its learning rates.
    fn same_agent_as(&self, other: &AiOptions) -> bool {
        (self.order, self.embedding, self.precision) == (other.order, other.embedding, other.precision)
    }

    fn agent(&self) -> RuntimeAgent {
        RuntimeAgent::new(&self.config(), &[SET_POINT]).expect("a valid configuration")
    }

    fn describe(&self) -> String {
        let embedding = match self.embedding {
            Embedding::Stencil { stencil, accuracy, stride } => {
                format!("{} o={accuracy} stride {stride}", stencil.name())
            }
            Embedding::LeastSquares { degree, window } => format!("least squares degree {degree} window {window}"),
        };
        let embedding = if self.order == 0 { "none (p = 0)".to_string() } else { embedding };
        let rate = |r: &Rational| format!("{} ≈ {:.5}", format_rational(r), to_f64(r));
        let precision = match self.precision {
            ObservationPrecision::Ideal => "",
            ObservationPrecision::Estimator => ", estimator precision",
        };
        format!("{embedding}{precision}, α_μ = {}, α_u = {}", rate(&self.perception), rate(&self.action))
    }
}

fn radius(t: &Transition) -> f64 {
    spectral_radius(t).unwrap_or(f64::INFINITY)
}

/// The exact derivations an agent's options need, shared by every point
/// that differs from it only in its learning rates: the run-time agent's
/// matrices do not depend on the rates, and the loop's transition matrix is
/// affine in them ([`RateSplit`]), so each point's matrix is exact and its
/// spectral radius the one [`AiOptions::spectral_radius`] gives.
struct Derived {
    options: AiOptions,
    split: Option<RateSplit>,
    /// The agent, behind a lock only because its free-energy scratch makes it
    /// `!Sync`; it is cloned, never stepped.
    agent: Mutex<RuntimeAgent>,
}

impl Derived {
    fn new(options: &AiOptions) -> Self {
        let split = RateSplit::new(&options.config(), ActionDelivery::ZeroOrder, PlantIntegration::Euler)
            .expect("a valid configuration");
        Derived { options: options.clone(), split, agent: Mutex::new(options.agent()) }
    }

    /// One derivation per agent among `options`, in parallel.
    fn all(options: &[AiOptions]) -> Vec<Derived> {
        let mut distinct: Vec<&AiOptions> = Vec::new();
        for o in options {
            if !distinct.iter().any(|d| d.same_agent_as(o)) {
                distinct.push(o);
            }
        }
        distinct.par_iter().map(|o| Derived::new(o)).collect()
    }

    fn find<'a>(all: &'a [Derived], options: &AiOptions) -> &'a Derived {
        all.iter().find(|d| d.options.same_agent_as(options)).expect("derived for every option")
    }

    fn spectral_radius(&self, options: &AiOptions) -> f64 {
        match &self.split {
            Some(split) => radius(&split.at(&options.perception, &options.action)),
            None => options.spectral_radius(),
        }
    }

    /// The agent of `options`, as [`AiOptions::agent`] builds it.
    fn agent(&self, options: &AiOptions) -> RuntimeAgent {
        let mut agent = self.agent.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).clone();
        agent.set_learning_rates(options.config().rates);
        agent
    }
}

/// A controller of the comparison.
#[derive(Debug, Clone)]
enum Controller {
    Pid(PidGains),
    Lqg(LqrWeights, WhiteNoiseModel),
    Ai(AiOptions),
}

/// The noise realisations of the table and of the tuning, generated once.
struct Noise {
    table: Vec<(NoiseSignal, NoiseSignal)>,
    tuning: Vec<(NoiseSignal, NoiseSignal)>,
}

impl Noise {
    /// Every seed pair in full; two of each in the short mode.
    fn new(length: Length) -> Self {
        let table = table_5_1();
        let pairs =
            |seeds: &[(u64, u64)]| length.subset(seeds, 2).into_iter().map(|pair| table.noise_signals(pair)).collect();
        Noise { table: pairs(&TABLE_SEEDS), tuning: pairs(&TUNING_SEEDS) }
    }
}

fn simulate(agent: &mut dyn Agent, w: &NoiseSignal, z: &NoiseSignal) -> Trajectory {
    let table = table_5_1();
    run(agent, &table.plant, w, z, &table.settings).expect("matching dimensions")
}

fn simulate_controller(controller: &mut dyn agent::Controller, w: &NoiseSignal, z: &NoiseSignal) -> Trajectory {
    let table = table_5_1();
    run_controller(controller, &table.plant, w, z, &table.settings).expect("matching dimensions")
}

/// An LQG controller that records, per sample `k`, its prediction x̂⁻_k
/// (from `y_0 … y_{k−1}`) and its filtered estimate x̂_k.
struct RecordedLqg {
    lqg: Lqg,
    predicted: Vec<f64>,
    filtered: Vec<f64>,
}

impl agent::Controller for RecordedLqg {
    fn outputs(&self) -> usize {
        self.lqg.outputs()
    }
    fn inputs(&self) -> usize {
        self.lqg.inputs()
    }
    fn step(&mut self, y: &[f64], action: &mut [f64]) {
        self.predicted.push(self.lqg.prediction());
        self.lqg.step(y, action);
        self.filtered.push(self.lqg.estimate());
    }
    fn step_missing(&mut self, action: &mut [f64]) {
        self.predicted.push(self.lqg.prediction());
        self.lqg.step_missing(action);
        self.filtered.push(self.lqg.estimate());
    }
    fn missing_samples(&self) -> u64 {
        self.lqg.missing_samples()
    }
    fn reset(&mut self) {
        self.lqg.reset();
    }
}

/// The scores of one run, with the Kalman prediction x̂⁻ as a second
/// estimate for LQG.
#[derive(Debug, Clone, Copy)]
struct Scored {
    metrics: RunMetrics,
    prediction: Option<RunMetrics>,
}

/// A prepared controller: built (and, for the Active Inference agent,
/// derived exactly) once, cloned per run.
#[derive(Clone)]
enum Prepared {
    Pid(Pid),
    Lqg(Lqg),
    // Boxed: the agent is far larger than the other controllers.
    Ai(Box<RuntimeAgent>),
}

impl Controller {
    fn prepare(&self) -> Prepared {
        match self {
            Controller::Pid(g) => Prepared::Pid(Pid::new(*g, SET_POINT, H)),
            Controller::Lqg(w, n) => Prepared::Lqg(Lqg::new(MODEL, *w, *n, SET_POINT).expect("a stabilisable design")),
            Controller::Ai(o) => Prepared::Ai(Box::new(o.agent())),
        }
    }
}

/// A run's scores, or the time (s) at which it diverged.
type Outcome = Result<Scored, f64>;

fn diverged(t: &Trajectory) -> Result<(), f64> {
    t.divergence.as_ref().map_or(Ok(()), |d| Err(d.time))
}

impl Prepared {
    /// The outcome of a run of this controller on every pair of noises, in
    /// parallel, in the order of `pairs`.
    fn score_all(&self, pairs: &[(NoiseSignal, NoiseSignal)]) -> Vec<Outcome> {
        let copies: Vec<Prepared> = pairs.iter().map(|_| self.clone()).collect();
        copies.into_par_iter().zip(pairs.par_iter()).map(|(controller, (w, z))| controller.score(w, z)).collect()
    }

    fn score(self, w: &NoiseSignal, z: &NoiseSignal) -> Outcome {
        match self {
            Prepared::Pid(mut p) => {
                let t = simulate_controller(&mut p, w, z);
                diverged(&t)?;
                Ok(Scored { metrics: run_metrics(&t, SET_POINT, SETTLING_TIME, None), prediction: None })
            }
            Prepared::Lqg(l) => {
                let mut recorded = RecordedLqg { lqg: l, predicted: Vec::new(), filtered: Vec::new() };
                let t = simulate_controller(&mut recorded, w, z);
                diverged(&t)?;
                Ok(Scored {
                    metrics: run_metrics(&t, SET_POINT, SETTLING_TIME, Some(&recorded.filtered)),
                    prediction: Some(run_metrics(&t, SET_POINT, SETTLING_TIME, Some(&recorded.predicted))),
                })
            }
            Prepared::Ai(mut a) => {
                let t = simulate(&mut *a, w, z);
                diverged(&t)?;
                let belief: Vec<f64> = t.belief.column(0).collect();
                Ok(Scored { metrics: run_metrics(&t, SET_POINT, SETTLING_TIME, Some(&belief)), prediction: None })
            }
        }
    }
}

/// Mean settled RMSE of x over the tuning seeds; infinite if any run
/// diverges or, with a `peak_limit`, if any run's |u| exceeds it.
fn tuning_cost(controller: &Controller, noise: &Noise, peak_limit: Option<f64>) -> f64 {
    prepared_cost(&controller.prepare(), noise, peak_limit)
}

/// [`tuning_cost`] of a prepared controller; the runs go in parallel, the
/// sum in seed order.
fn prepared_cost(prepared: &Prepared, noise: &Noise, peak_limit: Option<f64>) -> f64 {
    let mut sum = 0.0;
    for outcome in prepared.score_all(&noise.tuning) {
        match outcome {
            Ok(s) if s.metrics.peak.full <= peak_limit.unwrap_or(f64::INFINITY) => sum += s.metrics.tracking.settled,
            _ => return f64::INFINITY,
        }
    }
    sum / noise.tuning.len() as f64
}

/// The factors of the coordinate search, coarse to fine.
fn factors() -> Vec<Rational> {
    ["2", "3/2", "5/4", "9/8"].iter().map(|f| q(f)).collect()
}

/// Coordinate search in log space: each non-zero parameter in turn is
/// multiplied and divided by the current factor, and a move that lowers
/// the cost and stays within the parameter's bounds is kept at once. When
/// a sweep over all parameters improves nothing, the next finer factor is
/// used; the search ends after the finest. Parameters that are zero stay
/// zero.
fn refine(
    start: (Vec<Rational>, f64),
    bounds: &[(Rational, Rational)],
    mut cost: impl FnMut(&[Rational]) -> f64,
) -> (Vec<Rational>, f64) {
    let mut memo: HashMap<Vec<Rational>, f64> = HashMap::new();
    let (mut best, mut best_cost) = start;
    memo.insert(best.clone(), best_cost);
    for factor in factors() {
        loop {
            let mut improved = false;
            for i in 0..best.len() {
                if best[i].is_zero() {
                    continue;
                }
                for up in [true, false] {
                    let mut candidate = best.clone();
                    candidate[i] = if up { &candidate[i] * &factor } else { &candidate[i] / &factor };
                    if candidate[i] < bounds[i].0 || candidate[i] > bounds[i].1 {
                        continue;
                    }
                    let c = *memo.entry(candidate.clone()).or_insert_with(|| cost(&candidate));
                    if c < best_cost {
                        best = candidate;
                        best_cost = c;
                        improved = true;
                        break;
                    }
                }
            }
            if !improved {
                break;
            }
        }
    }
    (best, best_cost)
}

/// The first grid point of least cost (and its cost), the costs evaluated
/// in parallel; infinite costs everywhere give an empty point.
fn grid_minimum(grid: Vec<Vec<Rational>>, cost: impl Fn(&[Rational]) -> f64 + Sync) -> (Vec<Rational>, f64) {
    let costs: Vec<f64> = grid.par_iter().map(|p| cost(p)).collect();
    let mut best = (Vec::new(), f64::INFINITY);
    for (p, c) in grid.into_iter().zip(costs) {
        if c < best.1 {
            best = (p, c);
        }
    }
    best
}

fn decimals(values: &[&str]) -> Vec<Rational> {
    values.iter().map(|v| q(v)).collect()
}

fn bounds(pairs: &[(&str, &str)]) -> Vec<(Rational, Rational)> {
    pairs.iter().map(|(lo, hi)| (q(lo), q(hi))).collect()
}

/// PID: a grid over (Kp, Ki, Kd, T_f), then [`refine`] from its best point
/// with T_f kept between one sample and 1 s.
fn tune_pid(noise: &Noise, log: &mut String) -> PidGains {
    let gains = |p: &[Rational]| PidGains {
        proportional: to_f64(&p[0]),
        integral: to_f64(&p[1]),
        derivative: to_f64(&p[2]),
        filter_time: to_f64(&p[3]),
    };
    let cost = |p: &[Rational]| tuning_cost(&Controller::Pid(gains(p)), noise, None);
    let mut grid = Vec::new();
    for kp in decimals(&["0", "0.5", "1", "2", "4", "8", "16", "32"]) {
        for ki in decimals(&["0.5", "1", "2", "4", "8", "16", "32", "64"]) {
            for kd in decimals(&["0", "0.01", "0.03", "0.1"]) {
                for tf in decimals(&["0.005", "0.02", "0.1"]) {
                    if kd.is_zero() && tf != q("0.02") {
                        continue; // T_f does nothing without a derivative term
                    }
                    grid.push(vec![kp.clone(), ki.clone(), kd.clone(), tf]);
                }
            }
        }
    }
    let (evaluated, best) = (grid.len(), grid_minimum(grid, cost));
    let _ = writeln!(log, "PID grid: {evaluated} points, best {:?} cost {:.5}", gains(&best.0), best.1);
    let limits = bounds(&[("0", "1000"), ("0", "1000"), ("0", "10"), ("0.001", "1")]);
    let (p, c) = refine(best, &limits, cost);
    let _ = writeln!(log, "PID refined: {:?} cost {:.5}", gains(&p), c);
    gains(&p)
}

/// LQG: a grid over the LQR weights (input weight 1), then [`refine`]; with
/// `tune_kalman` also over the factor on the Kalman process variance; with
/// a `peak_limit`, only designs whose |u| stays within it on every tuning
/// seed count.
fn tune_lqg(noise: &Noise, tune_kalman: bool, peak_limit: Option<f64>, log: &mut String) -> (LqrWeights, f64) {
    let white = WhiteNoiseModel::from_sigma(SIGMA, SIGMA);
    let design = |p: &[Rational]| {
        let weights = LqrWeights { state: to_f64(&p[0]), integral: to_f64(&p[1]), input: 1.0 };
        let factor = p.get(2).map_or(1.0, to_f64);
        (weights, factor)
    };
    let controller = |p: &[Rational]| {
        let (weights, factor) = design(p);
        Controller::Lqg(weights, WhiteNoiseModel { process_variance: white.process_variance * factor, ..white })
    };
    let cost = |p: &[Rational]| tuning_cost(&controller(p), noise, peak_limit);
    let decades = |from: i32, to: i32| (from..=to).map(|e| q(&format!("1e{e}"))).collect::<Vec<_>>();
    let kalman_factors = if tune_kalman { decades(-4, 8) } else { vec![q("1")] };
    let mut grid = Vec::new();
    for qx in decades(-2, 6) {
        for qi in decades(-2, 8) {
            for f in &kalman_factors {
                let mut p = vec![qx.clone(), qi.clone()];
                if tune_kalman {
                    p.push(f.clone());
                }
                grid.push(p);
            }
        }
    }
    let (evaluated, best) = (grid.len(), grid_minimum(grid, cost));
    let name = match (tune_kalman, peak_limit) {
        (true, _) => "LQG (Kalman Q tuned)".to_string(),
        (false, Some(limit)) => format!("LQG (peak abs(u) ≤ {limit})"),
        (false, None) => "LQG".to_string(),
    };
    let _ = writeln!(log, "{name} grid: {evaluated} points, best {:?} cost {:.5}", design(&best.0), best.1);
    let limits = bounds(&[("1e-4", "1e10"), ("1e-4", "1e10"), ("1e-6", "1e10")]);
    let (p, c) = refine(best, &limits, cost);
    let _ = writeln!(log, "{name} refined: {:?} cost {:.5}", design(&p), c);
    design(&p)
}

/// The embeddings searched at order p.
fn embeddings(p: usize) -> Vec<Embedding> {
    if p == 0 {
        // Order 0 differentiates nothing: every embedding is the same agent.
        return vec![Embedding::stencil(Stencil::Backward, 1)];
    }
    let mut out: Vec<Embedding> = [1, 5, 20, 50]
        .iter()
        .map(|&stride| Embedding::Stencil { stencil: Stencil::Backward, accuracy: 1, stride })
        .collect();
    out.extend([50, 100, 200, 400].iter().map(|&window| Embedding::LeastSquares { degree: p, window }));
    out
}

/// Spectral radius below which a configuration counts as nearly stable
/// when none is asymptotically stable: a mode with `|λ| = 1 + 10⁻⁵` grows
/// by at most `e^{0.05}` (5 %) over a 5 s run of 5000 samples.
const NEARLY_STABLE: f64 = 1.0 + 1e-5;

/// The Active Inference agent at order p: a grid over embeddings and
/// learning rates, pruned by the exact stability analysis, the survivors
/// simulated on the tuning seeds; then [`refine`] on the two rates with
/// the best embedding. The pruning keeps ρ < 1; only if no grid point has
/// ρ < 1 does it keep ρ < [`NEARLY_STABLE`] instead. `None` if nothing
/// passes.
fn tune_ai(p: usize, noise: &Noise, log: &mut String) -> Option<AiOptions> {
    let perception = decimals(&["0.02", "0.2", "1"]);
    let action = decimals(&["0.001", "0.002", "0.005", "0.01", "0.02", "0.05", "0.1", "0.2", "0.5", "1", "2"]);
    // At p = 0 ỹ is the sample itself, so the two precisions coincide.
    let precisions: &[ObservationPrecision] = if p == 0 {
        &[ObservationPrecision::Ideal]
    } else {
        &[ObservationPrecision::Ideal, ObservationPrecision::Estimator]
    };
    search_ai(ai_grid(p, &embeddings(p), precisions, &perception, &action), noise, log)
}

/// Every combination of the options, embedding first, rates last.
fn ai_grid(
    p: usize,
    embeddings: &[Embedding],
    precisions: &[ObservationPrecision],
    perception: &[Rational],
    action: &[Rational],
) -> Vec<AiOptions> {
    let mut grid = Vec::new();
    for &embedding in embeddings {
        for &precision in precisions {
            for a_mu in perception {
                for a_u in action {
                    grid.push(AiOptions {
                        order: p,
                        embedding,
                        precision,
                        perception: a_mu.clone(),
                        action: a_u.clone(),
                    });
                }
            }
        }
    }
    grid
}

/// [`tune_ai`] on a given grid (all of one order p).
fn search_ai(grid: Vec<AiOptions>, noise: &Noise, log: &mut String) -> Option<AiOptions> {
    let p = grid.first()?.order;
    let derived = Derived::all(&grid);
    let radii: Vec<f64> = grid.par_iter().map(|o| Derived::find(&derived, o).spectral_radius(o)).collect();
    let grid: Vec<(AiOptions, f64)> = grid.into_iter().zip(radii).collect();
    let strict = grid.iter().filter(|(_, rho)| *rho < 1.0).count();
    let (limit, kind) = if strict > 0 { (1.0, "ρ < 1") } else { (NEARLY_STABLE, "ρ < 1 + 1e-5 (none has ρ < 1)") };
    let least = grid.iter().map(|(_, rho)| *rho).fold(f64::INFINITY, f64::min);
    let ai_cost =
        |o: &AiOptions| prepared_cost(&Prepared::Ai(Box::new(Derived::find(&derived, o).agent(o))), noise, None);
    let kept_points: Vec<&AiOptions> = grid.iter().filter(|(_, rho)| *rho < limit).map(|(o, _)| o).collect();
    let costs: Vec<f64> = kept_points.par_iter().map(|o| ai_cost(o)).collect();
    let mut best: Option<(AiOptions, f64)> = None;
    let (mut kept, mut survived) = (0, 0);
    for (o, c) in kept_points.into_iter().zip(costs) {
        kept += 1;
        if c.is_finite() {
            survived += 1;
        }
        if c < best.as_ref().map_or(f64::INFINITY, |b| b.1) {
            best = Some((o.clone(), c));
        }
    }
    let _ = writeln!(
        log,
        "AI p = {p}: {} grid points, smallest ρ = {least:.7}, {kept} with {kind}, {survived} of them without divergence on the tuning seeds",
        grid.len()
    );
    let (start, start_cost) = best?;
    let _ = writeln!(log, "AI p = {p} grid best: {} cost {:.5}", start.describe(), start_cost);
    let with_rates = |r: &[Rational]| AiOptions { perception: r[0].clone(), action: r[1].clone(), ..start.clone() };
    let start_derived = Derived::find(&derived, &start);
    let cost = |r: &[Rational]| {
        let o = with_rates(r);
        if start_derived.spectral_radius(&o) < limit {
            ai_cost(&o)
        } else {
            f64::INFINITY
        }
    };
    let limits = bounds(&[("1e-6", "1e6"), ("1e-6", "1e6")]);
    let (rates, c) = refine((vec![start.perception.clone(), start.action.clone()], start_cost), &limits, cost);
    let best = with_rates(&rates);
    let _ = writeln!(
        log,
        "AI p = {p} refined: {} cost {:.5} (ρ = {:.7})",
        best.describe(),
        c,
        start_derived.spectral_radius(&best)
    );
    Some(best)
}

/// Mean and sample standard deviation.
fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

fn cell(values: &[f64], digits: usize) -> String {
    let (m, s) = mean_std(values);
    format!("{m:.digits$} ± {s:.digits$}")
}

/// A row of the table: its name, settings and per-seed outcomes (empty if
/// there was nothing to run).
struct Row {
    name: String,
    settings: String,
    outcomes: Vec<Outcome>,
}

impl Row {
    fn scored(&self) -> Vec<&Scored> {
        self.outcomes.iter().filter_map(|o| o.as_ref().ok()).collect()
    }

    /// Settled RMSE of x per seed, `None` where the run diverged.
    fn settled_tracking(&self) -> Vec<Option<f64>> {
        self.outcomes.iter().map(|o| o.as_ref().ok().map(|s| s.metrics.tracking.settled)).collect()
    }

    /// The table's note on divergence, if any run diverged.
    fn divergence_note(&self) -> Option<String> {
        let times: Vec<f64> = self.outcomes.iter().filter_map(|o| o.as_ref().err().copied()).collect();
        if times.is_empty() {
            return None;
        }
        let (first, last) = times.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &t| (a.min(t), b.max(t)));
        Some(format!("diverged ({} of {} seeds, at t = {first:.3}–{last:.3} s)", times.len(), self.outcomes.len()))
    }
}

fn evaluate(name: &str, settings: String, controller: &Controller, noise: &Noise) -> Row {
    let outcomes = controller.prepare().score_all(&noise.table);
    Row { name: name.to_string(), settings, outcomes }
}

fn print_tables(rows: &[Row], seeds: usize) {
    for (title, settled) in [("t ≥ 1 s", true), ("whole run, 0–5 s", false)] {
        println!("\n### {title} (mean ± std over {seeds} seeds)\n");
        println!("| controller | RMSE x − r | RMSE estimate − x | RMS u | total variation of u | peak abs(u) |");
        println!("|---|---|---|---|---|---|");
        for row in rows {
            let ok = row.scored();
            if row.outcomes.is_empty() {
                println!("| {} | no stable configuration found | | | | |", row.name);
                continue;
            }
            let note = row.divergence_note();
            if ok.is_empty() {
                println!("| {} | {} | | | | |", row.name, note.expect("all diverged"));
                continue;
            }
            let pick = |w: &Windowed| if settled { w.settled } else { w.full };
            let column = |f: &dyn Fn(&Scored) -> f64| ok.iter().map(|s| f(s)).collect::<Vec<f64>>();
            let tracking = cell(&column(&|s| pick(&s.metrics.tracking)), 4);
            let estimate = match ok[0].metrics.estimate {
                None => "— (no estimate)".to_string(),
                Some(_) => cell(&column(&|s| pick(&s.metrics.estimate.expect("an estimate"))), 4),
            };
            let effort = cell(&column(&|s| pick(&s.metrics.effort)), 3);
            let variation = cell(&column(&|s| pick(&s.metrics.variation)), 2);
            let peak = cell(&column(&|s| pick(&s.metrics.peak)), 2);
            let note = note.map_or(String::new(), |n| format!(" ({n}; the rest:)"));
            println!("| {}{note} | {tracking} | {estimate} | {effort} | {variation} | {peak} |", row.name);
        }
    }

    println!("\n### Paired on the same seeds: settled RMSE x of the row minus that of the reference\n");
    println!("Each cell: mean ± std of the per-seed difference, and on how many seeds the row is better.\n");
    println!("| controller | − PID | − LQG (white-noise Kalman) | − LQG (peak ≤ {PEAK_LIMIT}) |");
    println!("|---|---|---|---|");
    let reference = |name: &str| rows.iter().find(|r| r.name == name).expect("a reference row").settled_tracking();
    let references = [reference(PID_ROW), reference(LQG_ROW), reference(LQG_LIMITED_ROW)];
    for row in rows {
        let mine = row.settled_tracking();
        if mine.is_empty() || mine.iter().any(Option::is_none) {
            continue;
        }
        let paired = |other: &[Option<f64>]| {
            let d: Vec<f64> = mine.iter().zip(other).map(|(a, b)| a.expect("scored") - b.expect("scored")).collect();
            let better = d.iter().filter(|v| **v < 0.0).count();
            format!("{} ({better} of {} better)", cell(&d, 4), d.len())
        };
        let cells: Vec<String> = references.iter().map(|r| paired(r)).collect();
        println!("| {} | {} |", row.name, cells.join(" | "));
    }

    println!("\n### Kalman estimate: filtered x̂_k (uses y_k) vs predicted x̂⁻_k (uses y up to k − 1, as μ does)\n");
    println!("| controller | RMSE x̂ − x, t ≥ 1 s | RMSE x̂⁻ − x, t ≥ 1 s | RMSE x̂ − x, 0–5 s | RMSE x̂⁻ − x, 0–5 s |");
    println!("|---|---|---|---|---|");
    for row in rows {
        let ok = row.scored();
        if ok.is_empty() || ok[0].prediction.is_none() {
            continue;
        }
        let column = |f: &dyn Fn(&Scored) -> f64| cell(&ok.iter().map(|s| f(s)).collect::<Vec<f64>>(), 4);
        let est = |s: &RunMetrics| s.estimate.expect("an estimate");
        println!(
            "| {} | {} | {} | {} | {} |",
            row.name,
            column(&|s| est(&s.metrics).settled),
            column(&|s| est(&s.prediction.expect("LQG")).settled),
            column(&|s| est(&s.metrics).full),
            column(&|s| est(&s.prediction.expect("LQG")).full),
        );
    }

    println!("\n### Settings\n");
    for row in rows {
        println!("- {}: {}", row.name, row.settings);
    }
}

/// Runs one search with a log of its own.
fn logged<T>(search: impl FnOnce(&mut String) -> T) -> (T, String) {
    let mut log = String::new();
    let found = search(&mut log);
    (found, log)
}

/// Repeats every search on the tuning seeds, all at once, and prints their
/// logs in a fixed order.
fn tune(noise: &Noise) -> Tuned {
    let (((pid, lqg), (lqg_kalman, lqg_limited)), ai) = rayon::join(
        || {
            rayon::join(
                || {
                    rayon::join(
                        || logged(|log| tune_pid(noise, log)),
                        || logged(|log| tune_lqg(noise, false, None, log).0),
                    )
                },
                || {
                    rayon::join(
                        || logged(|log| tune_lqg(noise, true, None, log)),
                        || logged(|log| tune_lqg(noise, false, Some(PEAK_LIMIT), log).0),
                    )
                },
            )
        },
        || (0..=8).into_par_iter().map(|p| logged(|log| tune_ai(p, noise, log))).collect::<Vec<_>>(),
    );
    for log in [&pid.1, &lqg.1, &lqg_kalman.1, &lqg_limited.1].into_iter().chain(ai.iter().map(|(_, log)| log)) {
        print!("{log}");
    }
    Tuned {
        pid: pid.0,
        lqg: lqg.0,
        lqg_kalman: lqg_kalman.0,
        lqg_limited: lqg_limited.0,
        ai: ai.into_iter().map(|(best, _)| best).collect(),
    }
}

fn lqg_settings(weights: LqrWeights, noise_model: WhiteNoiseModel, kalman: &str) -> String {
    let probe = Lqg::new(MODEL, weights, noise_model, SET_POINT).expect("a stabilisable design");
    format!(
        "{weights:?}, {kalman} (K = {:.4e}, [L_x, L_ξ] = [{:.4}, {:.4}])",
        probe.kalman_gain(),
        probe.feedback_gain()[0],
        probe.feedback_gain()[1]
    )
}

fn main() {
    reproduce(Length::from_env(), std::env::args().any(|a| a == "--tune"));
}

/// The tables from the recorded settings, or with `search` from what the
/// searches find; the short mode scores two seed pairs and the agents up to
/// p = 2.
fn reproduce(length: Length, search: bool) {
    let noise = Noise::new(length);
    let settings = if search {
        let found = tune(&noise);
        if found == recorded() {
            println!("\nThe searches reproduce the recorded settings.");
        } else {
            println!("\nThe searches do NOT reproduce the recorded settings; update `recorded()` from the log above.");
        }
        found
    } else {
        recorded()
    };

    let white = WhiteNoiseModel::from_sigma(SIGMA, SIGMA);
    let white_text = "Kalman for white noise of variance σ² = 0.0025";
    let mut rows = Vec::new();
    let pid = settings.pid;
    rows.push(evaluate(PID_ROW, format!("{pid:?}, no saturation"), &Controller::Pid(pid), &noise));
    let lqg = settings.lqg;
    rows.push(evaluate(LQG_ROW, lqg_settings(lqg, white, white_text), &Controller::Lqg(lqg, white), &noise));
    let (weights, factor) = settings.lqg_kalman;
    let tuned_noise = WhiteNoiseModel { process_variance: white.process_variance * factor, ..white };
    rows.push(evaluate(
        "LQG (Kalman Q tuned)",
        lqg_settings(weights, tuned_noise, &format!("Kalman process variance {factor} σ²")),
        &Controller::Lqg(weights, tuned_noise),
        &noise,
    ));
    let limited = settings.lqg_limited;
    rows.push(evaluate(
        LQG_LIMITED_ROW,
        lqg_settings(limited, white, white_text),
        &Controller::Lqg(limited, white),
        &noise,
    ));
    // The short mode's agents stop at p = 2: the exact analysis of the higher
    // orders' long windows takes minutes without optimisation.
    let max_order = if length.is_short() { 2 } else { 8 };
    for p in 0..=max_order {
        let o = AiOptions::table_5_1(p);
        let text = format!("{} (table 5.1), ρ = {:.7}", o.describe(), o.spectral_radius());
        rows.push(evaluate(&format!("AI p = {p}, table 5.1"), text, &Controller::Ai(o), &noise));
    }
    for (p, best) in settings.ai.iter().enumerate().take(max_order + 1) {
        match best {
            Some(o) => {
                let rho = o.spectral_radius();
                let (name, stability) = if rho < 1.0 {
                    (format!("AI p = {p}, best"), "asymptotically stable".to_string())
                } else {
                    (
                        format!("AI p = {p}, least unstable"),
                        format!(
                            "NOT asymptotically stable: |λ| − 1 = {:.2e}, e-folding {:.0} s",
                            rho - 1.0,
                            H / rho.ln()
                        ),
                    )
                };
                let text = format!("{}, ρ = {rho:.7}, {stability}", o.describe());
                rows.push(evaluate(&name, text, &Controller::Ai(o.clone()), &noise));
            }
            None => rows.push(Row {
                name: format!("AI p = {p}, best"),
                settings: "no searched configuration is stable".into(),
                outcomes: Vec::new(),
            }),
        }
    }
    print_tables(&rows, noise.table.len());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_noise() -> Noise {
        let table = table_5_1();
        Noise { table: Vec::new(), tuning: TUNING_SEEDS[..3].iter().map(|&pair| table.noise_signals(pair)).collect() }
    }

    fn small_grid() -> Vec<AiOptions> {
        let strided = Embedding::Stencil { stencil: Stencil::Backward, accuracy: 1, stride: 5 };
        ai_grid(
            1,
            &[Embedding::stencil(Stencil::Backward, 1), strided],
            &[ObservationPrecision::Ideal, ObservationPrecision::Estimator],
            &decimals(&["0.2", "1"]),
            &decimals(&["0.01", "0.1"]),
        )
    }

    /// The cost as the search computed it before it shared derivations and
    /// ran in parallel: a fresh derivation, runs and sum in seed order.
    fn serial_cost(o: &AiOptions, noise: &Noise) -> f64 {
        let mut sum = 0.0;
        for (w, z) in &noise.tuning {
            match Prepared::Ai(Box::new(o.agent())).score(w, z) {
                Ok(s) => sum += s.metrics.tracking.settled,
                Err(_) => return f64::INFINITY,
            }
        }
        sum / noise.tuning.len() as f64
    }

    #[test]
    fn shared_derivations_and_parallel_runs_change_nothing() {
        let (noise, grid) = (small_noise(), small_grid());
        let derived = Derived::all(&grid);
        assert_eq!(derived.len(), 4, "one derivation per embedding and precision");
        for o in &grid {
            let shared = Derived::find(&derived, o);
            assert_eq!(shared.spectral_radius(o).to_bits(), o.spectral_radius().to_bits(), "{}", o.describe());
            let parallel = prepared_cost(&Prepared::Ai(Box::new(shared.agent(o))), &noise, None);
            assert_eq!(parallel.to_bits(), serial_cost(o, &noise).to_bits(), "{}", o.describe());
        }
    }

    #[test]
    fn a_search_finds_the_same_on_one_thread_and_on_several() {
        let noise = small_noise();
        let search = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
            pool.install(|| logged(|log| search_ai(small_grid(), &noise, log)))
        };
        let (one, several) = (search(1), search(4));
        assert!(one.1.contains("AI p = 1: 16 grid points"), "{}", one.1);
        assert_eq!(one, several);
    }

    /// The example prints its tables to their end (short: two table seeds).
    #[test]
    fn runs_to_its_end() {
        reproduce(Length::Short, false);
    }
}
