//! Position control: the Active Inference agent of a configuration against
//! a tuned PID and an LQG, on the position-control plants of
//! `examples/configs/` (the double integrator, the DC motor, and the DC
//! motor with its current if `dc_motor_position_full.toml` is there).
//!
//! ```text
//! cargo run --release -p activeinf-research --example position_control
//! ```
//!
//! Everything comes from the configuration, read by the reader
//! `activeinf simulate` uses: the plant, the agent (the very
//! [`RuntimeAgent`] the CLI runs), the set point, σ and smoothness of both
//! noises, the sample time, the duration and the settling time. Only the
//! noise seeds differ: the table is over [`TABLE_SEEDS`] (process seeds
//! 1000–1019 paired with observation seeds 2000–2019), not the config's
//! single pair. Every controller runs on the same plant, noise and
//! one-sample delay (`simulation::run` for the agent,
//! `simulation::run_controller` for the others). Rows:
//!
//! - the agent with the config's learning rates, untouched;
//! - a PID (derivative on the filtered measurement) whose gains are the
//!   best of a grid ([`pid_grid`]) on one tuning seed pair
//!   [`TUNING_SEED`], not among the table's, by the RMSE of the position
//!   over t ≥ the config's settling time, diverged runs excluded;
//! - an LQG (Kalman filter for white noise of the config's σ, LQR with
//!   integral action) with its weights tuned the same way ([`lqg_grid`]);
//! - the same with the RMS of u on the tuning seed at most the agent's
//!   there (the unconstrained search buys its RMSE with large inputs);
//! - the same LQG with unit weights, untuned: only the σ's are given.
//!
//! The metrics are those of `activeinf_sim::step_response` on the
//! noise-free output `C x` (the position), and the RMS of `u`.

use std::path::Path;
use std::thread;

use activeinf::runtime::agent::Controller;
use activeinf_config::config::{Config, NoisePlan};
use activeinf_exact::{to_f64, Matrix};
use activeinf_research::Length;
use activeinf_sim::baselines::{Pid, PidGains};
use activeinf_sim::noise::{ColouredNoise, NoiseSignal};
use activeinf_sim::plant::LtiPlant;
use activeinf_sim::runtime_agent::RuntimeAgent;
use activeinf_sim::simulation::{run, run_controller, RunSettings, Trajectory};
use activeinf_sim::state_space_baselines::{
    Discretisation, StateSpaceLqg, StateSpaceModel, TrackingWeights, WhiteNoise,
};
use activeinf_sim::step_response::{step_metrics, BAND};

/// The configurations, in `examples/configs/`; a missing one is skipped.
const CONFIGS: [&str; 3] = ["double_integrator.toml", "dc_motor_position.toml", "dc_motor_position_full.toml"];

/// (process, observation) noise seeds of the table: 20 pairs.
const TABLE_SEEDS: [(u64, u64); 20] = seed_pairs(1000, 2000);

/// The one (process, observation) seed pair every grid search tunes on.
const TUNING_SEED: (u64, u64) = (3000, 4000);

const fn seed_pairs<const N: usize>(process: u64, observation: u64) -> [(u64, u64); N] {
    let mut out = [(0, 0); N];
    let mut i = 0;
    while i < N {
        out[i] = (process + i as u64, observation + i as u64);
        i += 1;
    }
    out
}

/// One plant and what every controller needs of it, from the config's
/// plan. The agent is kept apart: it is not `Sync`, the rest is shared by
/// the threads of the grid searches.
struct Case {
    name: String,
    plant: LtiPlant,
    settings: RunSettings,
    process: NoisePlan,
    observation: NoisePlan,
    noise_samples: usize,
    sample_time: f64,
    settling_time: f64,
    initial_state: Vec<f64>,
    model: StateSpaceModel,
    /// The output set point `C x_ref`.
    target: Vec<f64>,
    /// The output at x₀.
    initial: Vec<f64>,
}

/// A seed pair's process and observation noise.
type Noise = (NoiseSignal, NoiseSignal);

fn rows(m: &Matrix) -> Vec<Vec<f64>> {
    m.row_iter().map(|row| row.iter().map(to_f64).collect()).collect()
}

/// The case and the agent of a configuration.
fn load(path: &Path) -> Result<(Case, RuntimeAgent), String> {
    let config = Config::load(Some(path)).map_err(|e| format!("{}: {e}", path.display()))?;
    let plan = config.check().map_err(|e| format!("{}: {e}", path.display()))?;
    let d = config.d.as_ref().map(|d| rows(&d.value));
    let model = StateSpaceModel::new(
        &rows(&config.a.value),
        &rows(&config.b.value),
        &rows(&config.c.value),
        d.as_deref(),
        plan.sample_time,
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    let target = model.output_of(&plan.set_point);
    let initial = model.output_of(&plan.initial_state);
    let name = path.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    // The agent as `activeinf simulate` starts it.
    let (n, _, l, _) = plan.dims;
    let mut agent = plan.agent;
    agent.set_initial_belief(&plan.initial_state[..n]);
    agent.set_initial_action(&plan.initial_input[..l]);
    let case = Case {
        name,
        plant: plan.plant,
        settings: plan.settings,
        process: plan.process,
        observation: plan.observation,
        noise_samples: plan.noise_samples,
        sample_time: plan.sample_time,
        settling_time: plan.settling_time,
        initial_state: plan.initial_state,
        model,
        target,
        initial,
    };
    Ok((case, agent))
}

impl Case {
    /// The config's noise (σ, smoothness) with other seeds.
    fn noise(&self, (process, observation): (u64, u64)) -> Noise {
        let make = |plan: &NoisePlan, seed| {
            ColouredNoise { sigma: plan.sigma.clone(), smoothness: plan.smoothness, seed }
                .generate(self.sample_time, self.noise_samples)
                .expect("the config's noise settings were checked")
        };
        (make(&self.process, process), make(&self.observation, observation))
    }

    /// No noise at all: the deterministic step response.
    fn silence(&self) -> Noise {
        let zeros = |channels: usize| {
            NoiseSignal::from_sample_major(channels, vec![0.0; channels * self.noise_samples]).expect("whole samples")
        };
        (zeros(self.model.states()), zeros(self.model.outputs()))
    }

    /// The config's agent on one noise realisation.
    fn run_agent(&self, agent: &RuntimeAgent, (w, z): &Noise) -> Trajectory {
        run(&mut agent.clone(), &self.plant, w, z, &self.settings).expect("the config was checked")
    }

    fn run(&self, controller: &mut dyn Controller, (w, z): &Noise) -> Trajectory {
        run_controller(controller, &self.plant, w, z, &self.settings).expect("the sizes match the plant")
    }

    fn pid(&self, gains: PidGains) -> Pid {
        Pid::new(gains, self.target[0], self.sample_time)
    }

    fn lqg(&self, weights: TrackingWeights) -> Option<StateSpaceLqg> {
        let noise =
            WhiteNoise { process_sigma: self.process.sigma.clone(), observation_sigma: self.observation.sigma.clone() };
        let mut lqg =
            StateSpaceLqg::new(self.model.clone(), Discretisation::ForwardEuler, weights, &noise, &self.target).ok()?;
        lqg.set_initial_estimate(&self.initial_state).ok()?;
        Some(lqg)
    }

    /// The noise-free first output `C x_k` of a run.
    fn position(&self, t: &Trajectory) -> Vec<f64> {
        (0..t.state.len()).map(|k| self.model.output_of(t.state.row(k))[0]).collect()
    }

    /// RMSE of the first output over t ≥ the config's settling time, the
    /// tuning criterion; `None` for a run that diverged.
    fn criterion(&self, t: &Trajectory) -> Option<f64> {
        if t.divergence.is_some() {
            return None;
        }
        let first = (self.settling_time / t.dt).round() as usize;
        let tail = &self.position(t)[first.min(t.state.len())..];
        let rmse = (tail.iter().map(|y| (y - self.target[0]).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
        rmse.is_finite().then_some(rmse)
    }

    fn score(&self, t: &Trajectory) -> Score {
        if t.divergence.is_some() {
            return Score::default();
        }
        let m = step_metrics(&self.position(t), t.dt, self.initial[0], self.target[0]);
        let inputs = t.action.width();
        let effort = (t.action.column(0).count() > 0).then(|| {
            let sum: f64 = (0..inputs).map(|i| t.action.column(i).map(|u| u * u).sum::<f64>()).sum();
            (sum / (t.action.len() * inputs) as f64).sqrt()
        });
        Score {
            converged: true,
            rise: m.and_then(|m| m.rise_time),
            overshoot: m.map(|m| m.overshoot),
            settling: m.and_then(|m| m.settling_time),
            rmse_settled: m.and_then(|m| m.rmse_after_settling),
            rmse_window: self.criterion(t),
            effort,
            final_error: self.position(t).last().map(|y| (y - self.target[0]).abs()),
        }
    }
}

/// The metrics of one run; `None` where undefined (diverged, never
/// reached 90 %, not settled).
#[derive(Debug, Clone, Copy, Default)]
struct Score {
    converged: bool,
    rise: Option<f64>,
    overshoot: Option<f64>,
    settling: Option<f64>,
    rmse_settled: Option<f64>,
    rmse_window: Option<f64>,
    effort: Option<f64>,
    /// `|C x − r|` at the last sample.
    final_error: Option<f64>,
}

/// Log-spaced values `base · 2^k`, k = 0..count.
fn doubling(base: f64, count: i32) -> impl Iterator<Item = f64> {
    (0..count).map(move |k| base * 2f64.powi(k))
}

/// Kp ∈ 2⁻²…2⁸, Ki ∈ {0} ∪ 2⁻⁴…2⁴, Kd ∈ 2⁻³…2⁵, T_f ∈ {2, 10, 50} ms.
fn pid_grid() -> Vec<PidGains> {
    let mut grid = Vec::new();
    for proportional in doubling(0.25, 11) {
        for integral in std::iter::once(0.0).chain(doubling(1.0 / 16.0, 9)) {
            for derivative in doubling(0.125, 9) {
                for filter_time in [0.002, 0.01, 0.05] {
                    grid.push(PidGains { proportional, integral, derivative, filter_time });
                }
            }
        }
    }
    grid
}

/// Input weight 1; output and integral weights 10^(k/2), k = −4…16.
fn lqg_grid() -> Vec<TrackingWeights> {
    let decades = || (-4..=16).map(|k| 10f64.powf(f64::from(k) / 2.0));
    decades()
        .flat_map(|output| decades().map(move |integral| TrackingWeights { output, integral, input: 1.0 }))
        .collect()
}

/// `f` over `items` on every core, in order.
fn parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = thread::available_parallelism().map_or(1, usize::from).min(items.len().max(1));
    let chunk = items.len().div_ceil(threads).max(1);
    thread::scope(|s| {
        let handles: Vec<_> =
            items.chunks(chunk).map(|part| s.spawn(|| part.iter().map(&f).collect::<Vec<_>>())).collect();
        handles.into_iter().flat_map(|h| h.join().expect("a worker panicked")).collect()
    })
}

/// The setting of `grid` with the smallest criterion on the tuning seed.
fn best<T: Copy + Sync>(grid: &[T], criterion: impl Fn(&T) -> Option<f64> + Sync) -> Option<(T, f64)> {
    let scores = parallel(grid, |g| criterion(g));
    grid.iter().zip(scores).filter_map(|(g, s)| Some((*g, s?))).min_by(|a, b| a.1.total_cmp(&b.1))
}

fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

/// `mean ± sd` over the runs where the metric is defined, and how many
/// those are when not all.
fn cell(scores: &[Score], metric: impl Fn(&Score) -> Option<f64>, scale: f64, digits: usize) -> String {
    let values: Vec<f64> = scores.iter().filter_map(&metric).map(|v| v * scale).collect();
    if values.is_empty() {
        return "—".into();
    }
    let (mean, sd) = mean_sd(&values);
    let count =
        if values.len() < scores.len() { format!(" ({}/{})", values.len(), scores.len()) } else { String::new() };
    format!("{mean:.digits$} ± {sd:.digits$}{count}")
}

fn table(case: &Case, rows: &[(String, Vec<Score>)]) {
    println!(
        "\n### {} (mean ± sd over {} seed pairs; position metrics on C x, band ±{} %)\n",
        case.name,
        rows.first().map_or(0, |(_, scores)| scores.len()),
        BAND * 100.0
    );
    println!(
        "| controller | rise time 10–90 % (s) | overshoot (%) | settling time ±5 % (s) | RMSE after settling | RMSE t ≥ {} s \
         | RMS u |",
        case.settling_time
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, scores) in rows {
        let diverged = scores.iter().filter(|s| !s.converged).count();
        let note = if diverged > 0 { format!(" ({diverged} diverged)") } else { String::new() };
        println!(
            "| {name}{note} | {} | {} | {} | {} | {} | {} |",
            cell(scores, |s| s.rise, 1.0, 3),
            cell(scores, |s| s.overshoot, 100.0, 1),
            cell(scores, |s| s.settling, 1.0, 2),
            cell(scores, |s| s.rmse_settled, 1.0, 4),
            cell(scores, |s| s.rmse_window, 1.0, 4),
            cell(scores, |s| s.effort, 1.0, 3),
        );
    }
}

/// The deterministic step response of each controller: one run, no noise.
fn noise_free_table(rows: &[(String, Score)]) {
    println!("\nWithout noise (one run each):\n");
    println!("| controller | rise time 10–90 % (s) | overshoot (%) | settling time ±5 % (s) | RMS u | abs(C x − r) at the end |");
    println!("|---|---|---|---|---|---|");
    let show =
        |v: Option<f64>, scale: f64, digits: usize| v.map_or("—".into(), |v| format!("{:.digits$}", v * scale));
    for (name, s) in rows {
        if !s.converged {
            println!("| {name} | diverged | | | | |");
            continue;
        }
        println!(
            "| {name} | {} | {} | {} | {} | {} |",
            show(s.rise, 1.0, 3),
            show(s.overshoot, 100.0, 1),
            show(s.settling, 1.0, 3),
            show(s.effort, 1.0, 3),
            s.final_error.map_or("—".into(), |e| format!("{e:.1e}"))
        );
    }
}

fn main() {
    reproduce(Length::from_env());
}

/// The tables of every configuration; the short mode searches eight
/// settings of each grid and scores two seed pairs.
fn reproduce(length: Length) {
    let (pid_grid, lqg_grid) = (length.subset(&pid_grid(), 8), length.subset(&lqg_grid(), 8));
    let table_seeds = length.subset(&TABLE_SEEDS, 2);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/configs");
    for file in CONFIGS {
        let path = dir.join(file);
        if !path.exists() {
            println!("\n({file} is not there; skipped)");
            continue;
        }
        let (case, agent) = match load(&path) {
            Ok(loaded) => loaded,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2);
            }
        };
        let tuning = case.noise(TUNING_SEED);
        let pid = best(&pid_grid, |g| case.criterion(&case.run(&mut case.pid(*g), &tuning)));
        let lqg = best(&lqg_grid, |w| case.criterion(&case.run(&mut case.lqg(*w)?, &tuning)));
        // The agent's effort on the tuning seed, as a budget for an LQG.
        let budget = case.score(&case.run_agent(&agent, &tuning)).effort.unwrap_or(f64::INFINITY);
        let lqg_budget = best(&lqg_grid, |w| {
            let t = case.run(&mut case.lqg(*w)?, &tuning);
            case.score(&t).effort.filter(|&rms| rms <= budget)?;
            case.criterion(&t)
        });
        let unit = TrackingWeights { output: 1.0, integral: 1.0, input: 1.0 };

        let noises = parallel(&table_seeds, |s| case.noise(*s));
        let over_seeds = |make: &(dyn Fn() -> Box<dyn Controller> + Sync)| {
            parallel(&noises, |noise| case.score(&case.run(make().as_mut(), noise)))
        };
        let silence = case.silence();
        let agent_name = "Active Inference (the config's agent)".to_string();
        let mut rows = vec![(
            agent_name.clone(),
            noises.iter().map(|noise| case.score(&case.run_agent(&agent, noise))).collect::<Vec<_>>(),
        )];
        let mut quiet = vec![(agent_name, case.score(&case.run_agent(&agent, &silence)))];
        let mut add = |name: &str, make: &(dyn Fn() -> Box<dyn Controller> + Sync)| {
            rows.push((name.to_string(), over_seeds(make)));
            quiet.push((name.to_string(), case.score(&case.run(make().as_mut(), &silence))));
        };
        if let Some((gains, _)) = pid {
            add("PID (tuned)", &|| Box::new(case.pid(gains)));
        }
        let lqgs = [
            ("LQG (tuned weights)", lqg.map(|(w, _)| w)),
            ("LQG (tuned, RMS u ≤ the agent's)", lqg_budget.map(|(w, _)| w)),
            ("LQG (unit weights, σ's given)", Some(unit)),
        ];
        for (name, weights) in lqgs {
            if let Some(weights) = weights.filter(|w| case.lqg(*w).is_some()) {
                add(name, &|| Box::new(case.lqg(weights).expect("designed above")));
            }
        }
        table(&case, &rows);
        noise_free_table(&quiet);
        println!();
        match pid {
            Some((g, c)) => println!(
                "- PID: Kp = {}, Ki = {}, Kd = {}, T_f = {} s (tuning RMSE {c:.4}, of {} settings)",
                g.proportional,
                g.integral,
                g.derivative,
                g.filter_time,
                pid_grid.len()
            ),
            None => println!("- PID: every setting of the grid diverged on the tuning seed"),
        }
        match lqg {
            Some((w, c)) => println!(
                "- LQG: q_y = {:.4e}, q_ξ = {:.4e}, q_u = 1 (tuning RMSE {c:.4}, of {} settings)",
                w.output,
                w.integral,
                lqg_grid.len()
            ),
            None => println!("- LQG: no weights of the grid gave a stable run on the tuning seed"),
        }
        match lqg_budget {
            Some((w, c)) => println!(
                "- LQG within the agent's RMS u = {budget:.3} on the tuning seed: q_y = {:.4e}, q_ξ = {:.4e}, q_u = 1 \
                 (tuning RMSE {c:.4})",
                w.output, w.integral
            ),
            None => println!("- LQG: no weights of the grid stay within the agent's RMS u = {budget:.3}"),
        }
    }
}

#[cfg(test)]
mod tests {
    /// The example prints the tables of every configuration to their end
    /// (short mode).
    #[test]
    fn runs_to_its_end() {
        super::reproduce(activeinf_research::Length::Short);
    }
}
