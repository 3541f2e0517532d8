//! `activeinf simulate [CONFIG.toml]`: the closed-loop runs of thesis
//! §5.4–5.5 (listing B.8/B.9) with the run-time agent.
//!
//! Without a file it runs table 5.1 (figure 5.4). The configuration format
//! is described in [`crate::config`]; flags override it.
//!
//! # Outputs
//!
//! * stdout: a short summary, or with `--json` the summary object
//!   `{"diverged", "diverged_at_step", "steps", "rmse_x", "mse_mu_x",
//!   "final": {"x", "mu", "u"}, …}` (`mu` and `u` one list per derivative
//!   order; a value that is not finite is `null`).
//! * `--out DIR`: `trajectory.csv`, `summary.json` (the same object) and,
//!   unless `--no-plots`, the figures of §5.4–5.5 as SVG and PNG. Each file
//!   is written under a temporary name and renamed when complete, and
//!   nothing is written before every input has been checked.
//!
//! `trajectory.csv` has one row per simulated sample and the columns `t`,
//! the state, `mu_d_i`, `u_d_i`, `y_d_i`, the two noises and `free_energy`,
//! where `d` is the derivative order and `i` the channel, both from 0. The
//! state and the noise are `x_i`, `w_i`, `z_i` in scenario 0, where the
//! plant is not generalised, and `x_d_i`, `w_d_i`, `z_d_i` in scenarios 1–3,
//! where they are (eq. 5.8).
//!
//! # Exit status
//!
//! 0 when the run stayed bounded, 2 for unusable input (nothing is written),
//! 3 when the run diverged: the line `diverged at step K (t = … s): <quantity>
//! = <value>` goes to stderr and the outputs, up to the divergence, are
//! still written.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use activeinf_exact::Rational;
use activeinf_runtime::agent::{self, Agent, Controller, Dimensions, LearningRates};
use activeinf_sim::noise::{ColouredNoise, NoiseSignal};
use activeinf_sim::simulation::{
    fraction_at_limit, run_scheduled, summarise_scheduled, Retarget, Scenario, Summary, Trajectory,
};
use clap::Args;
use num_traits::ToPrimitive;
use serde_json::{json, Value};

use crate::config::{Config, NoisePlan, NoiseSource, Origin, Plan, Setting};
use crate::error::{usage, Failure};
use crate::parse;
use crate::plot::{find_font, Dash, Figure, LineStyle, Panel, Series as PlotSeries, BLACK_RGB, PALETTE};
use crate::progress::{Count, ProgressBar};
use crate::table::{Header, Options, Table, TableError};

/// Options of `activeinf simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Configuration file (TOML; keys as listing B.8: scenario, `[plant]` A B C D, set_point, `[process_noise]`
    /// sigma smoothness seed|file, …). Without it: table 5.1.
    #[arg(value_name = "CONFIG.toml")]
    pub config: Option<PathBuf>,
    /// The agent's flags (embedding order, learning rates, stride, least squares).
    #[command(flatten)]
    pub agent: crate::stability::AgentFlags,
    /// The actuator's limits (`--input-min`, `--input-max`).
    #[command(flatten)]
    pub limits: crate::stability::LimitFlags,
    /// Process noise w from a CSV file, one column per state (instead of generated noise).
    #[arg(long, value_name = "FILE.csv")]
    pub process_noise: Option<PathBuf>,
    /// Observation noise z from a CSV file, one column per output (instead of generated noise).
    #[arg(long, value_name = "FILE.csv")]
    pub observation_noise: Option<PathBuf>,
    /// Write trajectory.csv, summary.json and the figures (SVG and PNG) into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// With --out, skip the figures.
    #[arg(long)]
    pub no_plots: bool,
    /// With --out, also write DATA.csv (t, u_…, y_…, x_…) of the run, the input `activeinf observe` reads.
    #[arg(long, requires = "out")]
    pub write_data: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// RMSE of x over t ≥ S seconds (overrides `settling_time`; default 1).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub settling_time: Option<String>,
    /// Drop each measured sample with probability R in [0, 1], reproducibly (seed `[faults] seed`, default 0;
    /// overrides `[faults] drop_rate`). The summary then reports the missing samples and the RMSE without faults.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub drop_rate: Option<String>,
}

/// Runs the command; returns the process exit status (module docs).
pub fn command(args: &SimulateArgs, out: &mut dyn Write, err: &mut dyn Write) -> ExitCode {
    let result = simulate(args, out, err).and_then(|status| {
        out.flush()?;
        Ok(status)
    });
    match result {
        Ok(status) => status,
        Err(failure) => {
            if let Some(message) = failure.message() {
                // Nothing more can be done if stderr itself is closed.
                let _ = writeln!(err, "{message}");
            }
            failure.exit_code()
        }
    }
}

/// Exit status of a run that diverged.
const DIVERGED: u8 = 3;

fn simulate(args: &SimulateArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<ExitCode, Failure> {
    let config = load(args)?;
    let plan = config.check()?;
    if let Some(dir) = &args.out {
        if dir.exists() && !dir.is_dir() {
            return Err(usage(format!("--out: {} exists and is not a folder", dir.display())));
        }
    }
    if args.write_data && plan.scenario != Scenario::Online {
        return Err(usage(
            "--write-data: DATA.csv is the record of the on-line scenario 0 (a plain plant, its input, output and \
             state); the generalised plants of scenarios 1–3 have none: expected scenario = 0",
        ));
    }
    let (process, observation) = noise_signals(&plan)?;
    for check in plan.set_points.iter().filter(|c| c.reachable == Some(false)) {
        let _ = writeln!(
            err,
            "warning: the set point {} (from t = {} s) needs the steady-state input u_ss = {}, outside the input \
             limits: the plant will settle at a limit instead",
            list(&check.set_point),
            short(check.time),
            list(check.needed_input.as_deref().unwrap_or(&[]))
        );
    }

    let (n, _, l, _) = plan.dims;
    let mut agent = plan.agent.clone();
    agent.set_initial_belief(&plan.initial_state[..n]);
    agent.set_initial_action(&plan.initial_input[..l]);
    let started = Instant::now();
    let trajectory = {
        let mut progress = Progress::new(&mut agent, plan.settings.steps, err);
        let result = run_scheduled(&mut progress, &plan.plant, &process, &observation, &plan.settings, &plan.schedule);
        progress.finish();
        result.map_err(|e| Failure::Failed(format!("the simulation could not start: {e}")))?
    };
    let elapsed = started.elapsed();
    let summary = summarise_scheduled(&trajectory, &plan.set_point, &plan.schedule, plan.settling_time);
    let faults = fault_report(&plan, &agent, &process, &observation)?;
    let report = summary_json(&plan, &trajectory, &summary, faults.as_ref());

    if let Some(dir) = &args.out {
        fs::create_dir_all(dir).map_err(|e| usage(format!("--out: cannot create {}: {e}", dir.display())))?;
        let mut staging = Staging::new(dir);
        staging.write("trajectory.csv", |w| write_csv(w, &plan, &trajectory))?;
        staging.write("summary.json", |w| writeln!(w, "{}", report.render(true)))?;
        if args.write_data {
            let data = observer_data(&plan, &trajectory, &observation)?;
            let (n, q, l, _) = plan.dims;
            staging.write("DATA.csv", |w| crate::data::write_data(w, &data, (n, l, q)))?;
        }
        if !args.no_plots {
            write_plots(&mut staging, &plan, &trajectory, err)?;
        }
        staging.commit()?;
    }

    if args.json {
        writeln!(out, "{}", report.render(true))?;
    } else {
        write_human(out, &config, &plan, &trajectory, &summary, elapsed)?;
        if let Some(faults) = &faults {
            write_faults(out, faults)?;
        }
    }
    match &trajectory.divergence {
        Some(d) => {
            let _ = writeln!(
                err,
                "diverged at step {} (t = {} s): {} = {}",
                d.step,
                number(time_at(&plan.settings.sample_time, d.step)),
                d.quantity,
                number(d.value)
            );
            Ok(ExitCode::from(DIVERGED))
        }
        None => Ok(ExitCode::SUCCESS),
    }
}

/// The run as an observer's data (`--write-data`): t, the input the plant
/// received (ũ⁽⁰⁾ through the actuator's limits), the measured output
/// `C x + D u + z` (without sample faults) and the true state, of a
/// scenario-0 run.
fn observer_data(plan: &Plan, t: &Trajectory, observation: &NoiseSignal) -> Result<crate::data::Data, Failure> {
    let (n, q, l, _) = plan.dims;
    let rows = t.state.len();
    let mut plant = plan.plant.clone();
    let (mut u, mut y, mut x) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..rows {
        let mut applied = t.action.row(k)[..l].to_vec();
        if let Some([min, max]) = &plan.settings.input_limits {
            for (v, (lo, hi)) in applied.iter_mut().zip(min.iter().zip(max)) {
                *v = v.clamp(*lo, *hi);
            }
        }
        let state = &t.state.row(k)[..n];
        plant.set_state(state).map_err(|e| Failure::Failed(format!("--write-data: {e}")))?;
        let output = plant
            .output(&applied, &observation.sample(k)[..q])
            .map_err(|e| Failure::Failed(format!("--write-data: {e}")))?;
        u.extend_from_slice(&applied);
        y.extend(output);
        x.extend_from_slice(state);
    }
    Ok(crate::data::Data { t: sample_times(&plan.settings.sample_time, rows), u: Some(u), y, x: Some(x) })
}

/// The configuration file (or table 5.1) with the flags applied.
fn load(args: &SimulateArgs) -> Result<Config, Failure> {
    let mut config = Config::load(args.config.as_deref())?;
    args.agent.apply(&mut config)?;
    args.limits.apply(&mut config)?;
    let exact = |flag: &'static str, text: &str| -> Result<Setting<Rational>, Failure> {
        Ok(Setting { value: parse::number(flag, text)?, origin: Origin::Flag(flag) })
    };
    if let Some(text) = &args.settling_time {
        config.settling_time = exact("--settling-time", text)?;
    }
    if let Some(text) = &args.drop_rate {
        let rate = parse::number("--drop-rate", text)?;
        if rate < Rational::from_integer(0.into()) || rate > Rational::from_integer(1.into()) {
            return Err(usage(format!("--drop-rate: a rate is a probability in [0, 1], got {text}")));
        }
        config.faults.value.drop_rate = rate.to_f64().unwrap_or(0.0);
        config.faults.origin = Origin::Flag("--drop-rate");
    }
    if let Some(path) = &args.process_noise {
        config.process_noise.source =
            Setting { value: NoiseSource::File(path.clone()), origin: Origin::Flag("--process-noise") };
    }
    if let Some(path) = &args.observation_noise {
        config.observation_noise.source =
            Setting { value: NoiseSource::File(path.clone()), origin: Origin::Flag("--observation-noise") };
    }
    Ok(config)
}

/// The process and observation noise, generated or read.
fn noise_signals(plan: &Plan) -> Result<(NoiseSignal, NoiseSignal), Failure> {
    let (n, q, _, _) = plan.dims;
    let make = |noise: &NoisePlan, channels: usize| -> Result<NoiseSignal, Failure> {
        match &noise.source {
            NoiseSource::Seed(seed) => {
                let spec = ColouredNoise { sigma: noise.sigma.clone(), smoothness: noise.smoothness, seed: *seed };
                spec.generate(plan.sample_time, plan.noise_samples)
                    .map_err(|e| usage(format!("{}: cannot generate the noise: {e}", noise.place)))
            }
            NoiseSource::File(path) => read_disturbance(path, channels, plan.noise_samples).map_err(|e| {
                let extra = match plan.scenario {
                    Scenario::GeneralisedPlant(_) => format!(
                        " (scenario 1 differentiates ahead: {} samples for {} steps)",
                        plan.noise_samples, plan.settings.steps
                    ),
                    _ => String::new(),
                };
                usage(format!("{}: {e}{extra}", noise.place))
            }),
        }
    };
    Ok((make(&plan.process, n)?, make(&plan.observation, q)?))
}

/// `samples` rows of `channels` columns of a disturbance file, read by the
/// one CSV reader ([`Table`]): the header is optional (a first line of
/// numbers is the first sample) and rows after the first `samples` are not
/// parsed, so a long recording can drive a shorter run.
fn read_disturbance(path: &Path, channels: usize, samples: usize) -> Result<NoiseSignal, TableError> {
    let table = Table::read_with(path, Options { header: Header::Optional, max_rows: Some(samples), missing: None })?;
    let found = table.names().len();
    if found != channels {
        let s = if channels == 1 { "" } else { "s" };
        return Err(table.error(format!("found {found} columns, need {channels} (one per channel{s})")));
    }
    if table.rows() < samples {
        let s = if table.rows() == 1 { "" } else { "s" };
        return Err(table.error(format!("found {} data row{s}, need {samples} (one per sample)", table.rows())));
    }
    let data = (0..samples).flat_map(|k| table.columns().iter().map(move |c| c[k])).collect();
    NoiseSignal::from_sample_major(channels, data).map_err(|e| table.error(e.to_string()))
}

/// An agent that counts its observations and draws a progress bar on a
/// terminal for runs long enough to wait for. Everything else is passed
/// through, so the run is the same as with the bare agent.
struct Progress<'a> {
    inner: &'a mut dyn Retarget,
    done: usize,
    bar: ProgressBar<'a>,
}

/// Observations between clock readings: cheap next to one agent update.
const CLOCK_EVERY: usize = 1024;

impl<'a> Progress<'a> {
    fn new(inner: &'a mut dyn Retarget, total: usize, err: &'a mut dyn Write) -> Self {
        Progress { inner, done: 0, bar: ProgressBar::new(total, Count::Percent, Instant::now(), err) }
    }

    fn tick(&mut self) {
        self.done += 1;
        if self.done.is_multiple_of(CLOCK_EVERY) {
            self.bar.update(self.done);
        }
    }

    /// Clears the bar, if one was drawn.
    fn finish(&mut self) {
        self.bar.finish();
    }
}

impl Controller for Progress<'_> {
    fn outputs(&self) -> usize {
        self.inner.outputs()
    }
    fn inputs(&self) -> usize {
        self.inner.inputs()
    }
    fn step(&mut self, y: &[f64], action: &mut [f64]) {
        agent::step(self, y, action);
    }
    fn step_missing(&mut self, action: &mut [f64]) {
        agent::step_missing(self, action);
    }
    fn try_step(&mut self, y: &[f64], action: &mut [f64]) -> Result<(), agent::Rejected> {
        agent::try_step(self, y, action)
    }
    fn missing_samples(&self) -> u64 {
        self.inner.missing_samples()
    }
    fn fault(&self) -> Option<agent::Fault> {
        self.inner.fault()
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
}

impl Agent for Progress<'_> {
    fn dimensions(&self) -> Dimensions {
        self.inner.dimensions()
    }
    fn observe(&mut self, y: &[f64]) {
        self.tick();
        self.inner.observe(y);
    }
    fn observe_generalised(&mut self, y: &[f64], order: usize) {
        self.tick();
        self.inner.observe_generalised(y, order);
    }
    fn update(&mut self) {
        self.inner.update();
    }
    fn belief(&self) -> &[f64] {
        self.inner.belief()
    }
    fn generalised_output(&self) -> &[f64] {
        self.inner.generalised_output()
    }
    fn generalised_action(&self) -> &[f64] {
        self.inner.generalised_action()
    }
    fn free_energy(&self) -> f64 {
        self.inner.free_energy()
    }
    fn active_order(&self) -> usize {
        self.inner.active_order()
    }
    fn learning_rates(&self) -> LearningRates {
        self.inner.learning_rates()
    }
    fn set_learning_rates(&mut self, rates: LearningRates) {
        self.inner.set_learning_rates(rates);
    }
    fn observe_missing(&mut self) {
        self.tick();
        self.inner.observe_missing();
    }
    fn divergence_bound(&self) -> f64 {
        self.inner.divergence_bound()
    }
    fn set_divergence_bound(&mut self, bound: f64) {
        self.inner.set_divergence_bound(bound);
    }
}

impl Retarget for Progress<'_> {
    fn set_set_point(&mut self, set_point: &[f64]) {
        self.inner.set_set_point(set_point);
    }
}

/// Output files written under temporary names in their folder and renamed
/// into place together by [`Staging::commit`], so that an interrupted or
/// failed run leaves no half-written file; dropping an uncommitted staging
/// removes its temporary files.
pub struct Staging {
    dir: PathBuf,
    staged: Vec<(PathBuf, PathBuf)>,
}

impl Staging {
    /// Stages files for `dir`.
    pub fn new(dir: &Path) -> Self {
        Staging { dir: dir.to_path_buf(), staged: Vec::new() }
    }

    /// The temporary path for the final file `name`, registered for the
    /// commit; the caller writes it completely.
    pub fn reserve(&mut self, name: &str) -> PathBuf {
        let target = self.dir.join(name);
        let temporary = temporary_path(&target);
        self.staged.push((temporary.clone(), target));
        temporary
    }

    /// Writes the file `name` through `write`.
    pub fn write(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut BufWriter<fs::File>) -> io::Result<()>,
    ) -> Result<(), Failure> {
        let temporary = self.reserve(name);
        let result = (|| {
            let mut w = BufWriter::new(fs::File::create(&temporary)?);
            write(&mut w)?;
            w.into_inner().map_err(|e| e.into_error())?.sync_all()
        })();
        result.map_err(|e| Failure::Failed(format!("cannot write {}: {e}", self.dir.join(name).display())))
    }

    /// Renames every staged file into place.
    pub fn commit(mut self) -> Result<(), Failure> {
        for (temporary, target) in std::mem::take(&mut self.staged) {
            fs::rename(&temporary, &target).map_err(|e| {
                let _ = fs::remove_file(&temporary);
                Failure::Failed(format!("cannot write {}: {e}", target.display()))
            })?;
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        for (temporary, _) in &self.staged {
            let _ = fs::remove_file(temporary);
        }
    }
}

/// `.NAME.tmp-PID.EXT` beside `path`: hidden, unique to this process, and
/// with the final extension, which image encoders go by.
pub fn temporary_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!(".{stem}.tmp-{}.{}", std::process::id(), ext.to_string_lossy()),
        None => format!(".{stem}.tmp-{}", std::process::id()),
    };
    path.with_file_name(name)
}

pub use crate::data::number;

/// `t_k = k·h` correctly rounded: one IEEE division of exact integers when
/// they fit in 53 bits, the exact rational otherwise. Repeated `k as f64 *
/// h` would print e.g. `0.30000000000000004` for `3 · 0.1`.
pub fn sample_times(h: &Rational, count: usize) -> Vec<f64> {
    const EXACT: u64 = 1 << 53;
    let fits = |v: Option<u64>| v.filter(|&v| v < EXACT);
    match (fits(h.numer().to_u64()), fits(h.denom().to_u64())) {
        (Some(num), Some(den)) if (count as u64).checked_mul(num).is_some_and(|m| m < EXACT) => {
            (0..count as u64).map(|k| (k * num) as f64 / den as f64).collect()
        }
        _ => (0..count).map(|k| time_at(h, k)).collect(),
    }
}

/// `k·h`, correctly rounded.
fn time_at(h: &Rational, k: usize) -> f64 {
    activeinf_exact::to_f64(&(h * Rational::from_integer(k.into())))
}

/// The CSV header (module docs).
pub fn csv_header(scenario: Scenario, dims: (usize, usize, usize, usize)) -> Vec<String> {
    let (n, q, l, p) = dims;
    let generalised = scenario != Scenario::Online;
    let per_order = |name: &str, channels: usize| -> Vec<String> {
        (0..=p).flat_map(|d| (0..channels).map(move |i| format!("{name}_{d}_{i}"))).collect()
    };
    let plain = |name: &str, channels: usize| -> Vec<String> { (0..channels).map(|i| format!("{name}_{i}")).collect() };
    let mut header = vec!["t".to_string()];
    header.extend(if generalised { per_order("x", n) } else { plain("x", n) });
    header.extend(per_order("mu", n));
    header.extend(per_order("u", l));
    header.extend(per_order("y", q));
    header.extend(if generalised { per_order("w", n) } else { plain("w", n) });
    header.extend(if generalised { per_order("z", q) } else { plain("z", q) });
    header.push("free_energy".into());
    header
}

fn write_csv(w: &mut dyn Write, plan: &Plan, t: &Trajectory) -> io::Result<()> {
    writeln!(w, "{}", csv_header(plan.scenario, plan.dims).join(","))?;
    let rows = t.belief.len();
    let times = sample_times(&plan.settings.sample_time, rows);
    let mut line = String::new();
    for (k, time) in times.iter().enumerate() {
        line.clear();
        line.push_str(&number(*time));
        for series in [&t.state, &t.belief, &t.action, &t.output, &t.process_noise, &t.observation_noise] {
            for v in series.row(k) {
                line.push(',');
                line.push_str(&number(*v));
            }
        }
        line.push(',');
        line.push_str(&number(t.free_energy[k]));
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// The scenario in words.
fn describe(scenario: Scenario) -> String {
    match scenario {
        Scenario::Online => "0 (on-line: plain plant, backward differences of its output)".into(),
        Scenario::GeneralisedPlant(s) => format!("1 (generalised plant, {s} differences of noise with extra samples)"),
        Scenario::GeneralisedPlantLimited => "2 (generalised plant, backward differences, no extra samples)".into(),
        Scenario::GeneralisedPlantGrowing => "3 (generalised plant, embedding order growing with the noise)".into(),
    }
}

/// One row split per derivative order: `[[order 0…], [order 1…], …]`.
fn per_order(row: &[f64], channels: usize) -> Vec<Vec<f64>> {
    row.chunks(channels.max(1)).map(<[f64]>::to_vec).collect()
}

/// The last recorded values: x (n, the zeroth order for a generalised
/// plant), μ̃ and ũ per order.
fn final_values(plan: &Plan, t: &Trajectory) -> (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (n, _, l, _) = plan.dims;
    match t.belief.len().checked_sub(1) {
        Some(last) => {
            (t.state.row(last)[..n].to_vec(), per_order(t.belief.row(last), n), per_order(t.action.row(last), l))
        }
        None => (Vec::new(), Vec::new(), Vec::new()),
    }
}

/// A JSON value whose objects keep their keys in the order written, so that
/// the summary reads in the documented order (`serde_json`'s own objects
/// sort their keys).
pub(crate) enum Json {
    Value(Value),
    Object(Vec<(&'static str, Json)>),
}

impl Json {
    pub(crate) fn of(v: impl Into<Value>) -> Json {
        Json::Value(v.into())
    }

    /// Top-level keys one per line, nested values on the same line.
    pub(crate) fn render(&self, indent: bool) -> String {
        match self {
            Json::Value(v) => v.to_string(),
            Json::Object(entries) => {
                let items: Vec<String> =
                    entries.iter().map(|(k, v)| format!("{}: {}", Value::from(*k), v.render(false))).collect();
                if indent {
                    format!("{{\n  {}\n}}", items.join(",\n  "))
                } else {
                    format!("{{{}}}", items.join(", "))
                }
            }
        }
    }
}

/// What the sample faults of a run did: the samples the agent missed, its
/// fault (if it held its action), and the RMSE of the same run without faults.
struct FaultReport {
    missing_samples: u64,
    fault: Option<agent::Fault>,
    rmse_x_without_faults: Vec<f64>,
}

/// The report of a run with sample faults (`None` without): the agent after
/// the run, and the same run repeated without the faults.
fn fault_report(
    plan: &Plan,
    agent: &dyn Agent,
    process: &NoiseSignal,
    observation: &NoiseSignal,
) -> Result<Option<FaultReport>, Failure> {
    if plan.settings.faults.is_empty() {
        return Ok(None);
    }
    let (n, _, l, _) = plan.dims;
    let mut clean = plan.agent.clone();
    clean.set_initial_belief(&plan.initial_state[..n]);
    clean.set_initial_action(&plan.initial_input[..l]);
    let settings = activeinf_sim::simulation::RunSettings { faults: Default::default(), ..plan.settings.clone() };
    let trajectory = run_scheduled(&mut clean, &plan.plant, process, observation, &settings, &plan.schedule)
        .map_err(|e| Failure::Failed(format!("the run without faults could not start: {e}")))?;
    let summary = summarise_scheduled(&trajectory, &plan.set_point, &plan.schedule, plan.settling_time);
    Ok(Some(FaultReport {
        missing_samples: agent.missing_samples(),
        fault: agent.fault(),
        rmse_x_without_faults: summary.rmse_x,
    }))
}

fn write_faults(out: &mut dyn Write, faults: &FaultReport) -> io::Result<()> {
    writeln!(out, "missing:       {} sample(s) replaced by the agent's prediction", faults.missing_samples)?;
    writeln!(out, "RMSE x clean:  {} (the same run without faults)", list(&faults.rmse_x_without_faults))?;
    if let Some(fault) = faults.fault {
        writeln!(out, "agent fault:   {fault}")?;
    }
    Ok(())
}

fn summary_json(plan: &Plan, t: &Trajectory, summary: &Summary, faults: Option<&FaultReport>) -> Json {
    let (x, mu, u) = final_values(plan, t);
    let (n, q, l, p) = plan.dims;
    let divergence = match &t.divergence {
        Some(d) => Json::Object(vec![
            ("step", Json::of(d.step)),
            ("time", Json::of(time_at(&plan.settings.sample_time, d.step))),
            ("quantity", Json::of(d.quantity)),
            ("value", Json::of(d.value)),
        ]),
        None => Json::Value(Value::Null),
    };
    let limits = plan.settings.input_limits.as_ref();
    let at_limit = limits.map(|limits| fraction_at_limit(t, limits));
    // Reachable unless some set point needs an input outside the limits;
    // null when one has no unique steady-state input.
    let reachable = plan.set_points.iter().try_fold(true, |all, c| c.reachable.map(|r| all && r));
    let set_points: Vec<Value> = plan
        .set_points
        .iter()
        .map(|c| {
            json!({"time": c.time, "value": c.set_point, "needed_input": c.needed_input,
                   "equilibrium": c.equilibrium, "reachable": c.reachable})
        })
        .collect();
    Json::Object(vec![
        ("diverged", Json::of(t.divergence.is_some())),
        ("diverged_at_step", Json::of(t.divergence.as_ref().map(|d| d.step))),
        ("steps", Json::of(summary.steps)),
        ("rmse_x", Json::of(summary.rmse_x.clone())),
        ("mse_mu_x", Json::of(summary.mse_mu_x.clone())),
        ("final", Json::Object(vec![("x", Json::of(x)), ("mu", Json::of(json!(mu))), ("u", Json::of(json!(u)))])),
        ("divergence", divergence),
        ("scenario", Json::of(plan.scenario.gp())),
        ("embedding_order", Json::of(p)),
        ("dimensions", Json::Object(vec![("states", Json::of(n)), ("outputs", Json::of(q)), ("inputs", Json::of(l))])),
        ("sample_time", Json::of(plan.sample_time)),
        ("duration", Json::of(plan.duration)),
        ("settling_time", Json::of(plan.settling_time)),
        (
            "input_limits",
            limits.map_or(Json::Value(Value::Null), |[min, max]| {
                Json::Object(vec![("min", Json::of(min.clone())), ("max", Json::of(max.clone()))])
            }),
        ),
        ("fraction_at_limit", Json::of(at_limit.as_ref().map(|(per_input, _)| per_input.clone()))),
        ("fraction_at_any_limit", Json::of(at_limit.map(|(_, any)| any))),
        ("set_point_reachable", Json::of(reachable)),
        ("set_points", Json::of(set_points)),
        ("missing_samples", Json::of(faults.map(|f| f.missing_samples))),
        ("rmse_x_without_faults", Json::of(faults.map(|f| f.rmse_x_without_faults.clone()))),
        (
            "agent_fault",
            match faults.and_then(|f| f.fault) {
                Some(fault) => Json::Object(vec![
                    ("kind", Json::of(format!("{:?}", fault.kind).to_lowercase())),
                    ("sample", Json::of(fault.sample)),
                    ("quantity", Json::of(fault.quantity.name())),
                    ("value", Json::of(fault.value)),
                ]),
                None => Json::Value(Value::Null),
            },
        ),
    ])
}

fn list(values: &[f64]) -> String {
    let shown: Vec<String> = values.iter().map(|v| short(*v)).collect();
    format!("[{}]", shown.join(", "))
}

/// About five significant digits, for people; `n/a` for a value that does
/// not exist (the RMSE when no sample lies after the settling time).
fn short(v: f64) -> String {
    if v.is_nan() {
        return "n/a".into();
    }
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&v.abs()) {
        let s = format!("{v:.5}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    } else {
        format!("{v:.4e}")
    }
}

fn write_human(
    out: &mut dyn Write,
    config: &Config,
    plan: &Plan,
    t: &Trajectory,
    summary: &Summary,
    elapsed: Duration,
) -> io::Result<()> {
    let (n, q, l, p) = plan.dims;
    let source = config.file.as_deref().unwrap_or("table 5.1 (no configuration file)");
    writeln!(out, "configuration: {source}")?;
    writeln!(out, "scenario:      {}", describe(plan.scenario))?;
    writeln!(
        out,
        "model:         {n} state(s), {q} output(s), {l} input(s); p = {p}, o = {}, h = {} s, T = {} s",
        plan.settings.accuracy,
        short(plan.sample_time),
        short(plan.duration)
    )?;
    writeln!(out, "steps:         {} of {}", summary.steps, plan.settings.steps)?;
    writeln!(
        out,
        "RMSE x:        {} (t ≥ {} s, against the set point)",
        list(&summary.rmse_x),
        short(plan.settling_time)
    )?;
    writeln!(out, "MSE μ − x:     {}", list(&summary.mse_mu_x))?;
    if let Some(limits) = &plan.settings.input_limits {
        let (per_input, any) = fraction_at_limit(t, limits);
        writeln!(out, "at a limit:    {} of the samples per input, {} for any", list(&per_input), short(any))?;
    }
    let (x, mu, u) = final_values(plan, t);
    writeln!(out, "final x:       {}", list(&x))?;
    let orders = |values: &[Vec<f64>]| values.iter().map(|v| list(v)).collect::<Vec<_>>().join(" ");
    writeln!(out, "final μ̃:       {}", orders(&mu))?;
    writeln!(out, "final ũ:       {}", orders(&u))?;
    writeln!(out, "run time:      {:.1} ms", elapsed.as_secs_f64() * 1e3)?;
    Ok(())
}

/// Points per curve beyond which a curve is thinned for drawing: more than
/// a figure's width in pixels, so nothing visible is lost.
const MAX_POINTS: usize = 4000;

/// The points `(t_k, v_k)`, thinned to at most about [`MAX_POINTS`] with
/// [`crate::plot::thin`], which keeps each run's smallest and largest value so that
/// peaks (such as the start-up peaks of §5.4) survive.
fn curve(times: &[f64], values: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = times.iter().copied().zip(values).collect();
    crate::plot::thin(&points, MAX_POINTS)
}

/// `name` for one channel, `name[i]` for several.
fn channel_label(name: &str, i: usize, channels: usize) -> String {
    if channels == 1 {
        name.to_string()
    } else {
        format!("{name}[{i}]")
    }
}

/// Channels are told apart by dash, quantities by colour.
fn style(colour: usize, channel: usize) -> LineStyle {
    const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::DashDot];
    LineStyle::dashed(PALETTE[colour % PALETTE.len()], DASHES[channel % DASHES.len()])
}

/// One curve per channel of columns `offset..offset + channels` of `series`.
fn channels(
    times: &[f64],
    series: &activeinf_sim::simulation::Series,
    offset: usize,
    channels: usize,
    name: &str,
    colour: usize,
) -> Vec<PlotSeries> {
    (0..channels)
        .map(|i| {
            let points = curve(times, series.column(offset + i));
            PlotSeries::new(channel_label(name, i, channels), style(colour, i), points)
        })
        .collect()
}

/// The figures of §5.4–5.5: states, belief, output and set point with the
/// input and the free energy (figure 5.4a, 5.8); the generalised output per
/// order (5.4b, 5.7b); the noise (5.3; per order for a generalised plant,
/// 5.7a). SVG always; PNG when a font for its text is found, else a warning.
fn write_plots(staging: &mut Staging, plan: &Plan, t: &Trajectory, err: &mut dyn Write) -> Result<(), Failure> {
    let (n, q, l, p) = plan.dims;
    let times = sample_times(&plan.settings.sample_time, t.belief.len());
    let end = times.last().copied().unwrap_or(0.0).max(plan.sample_time);
    let time = "time [s]";
    let generalised = plan.scenario != Scenario::Online;

    let mut tracking = Vec::new();
    for (i, &target) in plan.set_point.iter().enumerate() {
        let label = channel_label("set point", i, n);
        tracking.push(PlotSeries::new(
            label,
            LineStyle::dashed(BLACK_RGB, Dash::Dashed),
            vec![(0.0, target), (end, target)],
        ));
    }
    tracking.extend(channels(&times, &t.state, 0, n, "x", 0));
    tracking.extend(channels(&times, &t.belief, 0, n, "μ", 1));
    tracking.extend(channels(&times, &t.output, 0, q, "y", 2));
    let legend = |panel: &[PlotSeries]| -> Vec<(String, LineStyle)> {
        panel.iter().map(|s| (s.label.clone(), s.style)).collect()
    };
    let tracking_legend = legend(&tracking);
    let free_energy = curve(&times, t.free_energy.iter().copied());
    let simulation = Figure::new(
        format!("Active Inference control loop, scenario {}, p = {p}", plan.scenario.gp()),
        1,
        vec![
            Panel::lines("State x, belief μ and output y", tracking).y_label("x, μ, y").x_range(0.0, end),
            Panel::lines("Input", channels(&times, &t.action, 0, l, "u", 3)).y_label("u").x_range(0.0, end),
            Panel::lines("Free energy", vec![PlotSeries::new("F", style(4, 0), free_energy)])
                .y_label("F")
                .x_label(time)
                .x_range(0.0, end)
                .log_y(),
        ],
    )
    // Under the title rather than inside the panel, where it would hide the
    // set point.
    .with_legend(tracking_legend);

    let order_panels = |series: &activeinf_sim::simulation::Series, width: usize, name: &str, colour: usize| {
        (0..=p)
            .map(|d| {
                let label = format!("{name}^({d})");
                let panel =
                    Panel::lines(format!("Order {d}"), channels(&times, series, d * width, width, &label, colour))
                        .y_label(label)
                        .x_range(0.0, end);
                if d == p {
                    panel.x_label(time)
                } else {
                    panel
                }
            })
            .collect::<Vec<Panel>>()
    };
    let output = Figure::new("Generalised output y, per derivative order", 1, order_panels(&t.output, q, "y", 2));

    let noise = if generalised {
        let panels = (0..=p)
            .map(|d| {
                let mut curves = channels(&times, &t.process_noise, d * n, n, &format!("w^({d})"), 0);
                curves.extend(channels(&times, &t.observation_noise, d * q, q, &format!("z^({d})"), 1));
                let panel =
                    Panel::lines(format!("Order {d}"), curves).y_label(format!("noise^({d})")).x_range(0.0, end);
                if d == p {
                    panel.x_label(time)
                } else {
                    panel
                }
            })
            .collect();
        let mut entries = Vec::new();
        for (name, width, colour) in [("w", n, 0), ("z", q, 1)] {
            entries.extend((0..width).map(|i| (channel_label(name, i, width), style(colour, i))));
        }
        Figure::new("Generalised noise w and z, per derivative order", 1, panels).with_legend(entries)
    } else {
        let mut curves = channels(&times, &t.process_noise, 0, n, "w", 0);
        curves.extend(channels(&times, &t.observation_noise, 0, q, "z", 1));
        // One panel of zero-mean signals: a legend in its corner hides little.
        Figure::new(
            "Coloured noise w and z",
            1,
            vec![Panel::lines("Noise", curves).y_label("noise").x_label(time).x_range(0.0, end).with_legend()],
        )
    };

    let font = match find_font() {
        Ok(font) => Some(font),
        Err(reason) => {
            let _ = writeln!(err, "warning: {reason}; writing the figures as SVG only");
            None
        }
    };
    for (stem, figure) in [("simulation", simulation), ("generalised_output", output), ("noise", noise)] {
        let svg = figure.to_svg().map_err(|e| Failure::Failed(format!("cannot draw {stem}.svg: {e}")))?;
        staging.write(&format!("{stem}.svg"), |w| w.write_all(svg.as_bytes()))?;
        if let Some(font) = font {
            let temporary = staging.reserve(&format!("{stem}.png"));
            figure.write_png(&temporary, font).map_err(|e| Failure::Failed(format!("cannot write {stem}.png: {e}")))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_correctly_rounded() {
        let h = activeinf_exact::parse_rational("0.1").unwrap();
        assert_eq!(sample_times(&h, 4), vec![0.0, 0.1, 0.2, 0.3]);
        let h = activeinf_exact::parse_rational("1/3").unwrap();
        assert_eq!(sample_times(&h, 4)[3], 1.0);
    }

    #[test]
    fn numbers_round_trip() {
        for v in [0.0, 1.5, -2.25e-9, 1e300, 0.1 + 0.2, f64::MIN_POSITIVE] {
            assert_eq!(number(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(number(1e-7), "1e-7");
        assert_eq!(short(1.999_996), "2");
        assert_eq!(short(-0.000_001), "-1.0000e-6");
    }

    #[test]
    fn header_names_orders_and_channels() {
        let h = csv_header(Scenario::Online, (1, 1, 1, 1));
        assert_eq!(
            h,
            ["t", "x_0", "mu_0_0", "mu_1_0", "u_0_0", "u_1_0", "y_0_0", "y_1_0", "w_0", "z_0", "free_energy"]
        );
        let h = csv_header(Scenario::GeneralisedPlantLimited, (2, 1, 1, 1));
        assert_eq!(&h[1..5], ["x_0_0", "x_0_1", "x_1_0", "x_1_1"]);
    }

    #[test]
    fn thinning_keeps_peaks() {
        let times: Vec<f64> = (0..100_000).map(|k| k as f64).collect();
        let values = (0..100_000).map(|k| if k == 12_345 { 1e6 } else { 0.0 });
        let c = curve(&times, values);
        assert!(c.len() <= MAX_POINTS + 2);
        assert!(c.contains(&(12_345.0, 1e6)));
        assert!(c.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn temporary_names_keep_the_extension() {
        let t = temporary_path(Path::new("out/simulation.png"));
        assert!(t.to_string_lossy().starts_with("out/.simulation.tmp-"));
        assert_eq!(t.extension().unwrap(), "png");
    }
}
