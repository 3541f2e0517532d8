//! `activeinf stability-map [CONFIG.toml] --x PARAM=START:STOP:COUNT[:log]
//! --y …`: the spectral radius of the on-line loop ([`crate::stability`])
//! over a grid of two parameters.
//!
//! # Parameters
//!
//! `perception-rate`, `action-rate` (α_μ, α_u), `embedding-order` (p),
//! `smoothness` (both noises), `process-smoothness`, `observation-smoothness`,
//! `sigma` (every channel of both noises), `process-sigma`,
//! `observation-sigma`, `sample-time` (h), `stride` and
//! `least-squares-window` (switches the embedding to a least-squares fit over
//! that many samples). Everything else comes from the configuration and the
//! agent flags, as for `activeinf stability`.
//!
//! # Grid values are exact
//!
//! A grid has COUNT values from START to STOP, evenly spaced, or evenly
//! spaced in the logarithm with `:log` (then START and STOP must be
//! positive); COUNT 1 is START alone. The spacing is computed in `f64`, and
//! each value is then rounded to 6 significant digits and read as that
//! decimal exactly (`0.0501187` is 501187/10⁷), so every grid point is an
//! exact configuration, and the `x` and `y` of `stability_map.csv` are those
//! decimals: `activeinf stability --perception-rate X --action-rate Y`
//! analyses exactly the same matrix. Orders, strides and windows are whole
//! numbers: their START and STOP must be, and values between are rounded to
//! the nearest whole number.
//!
//! # Output
//!
//! A summary on stdout (or with `--json` an object with the axes, the
//! spectral radii row by row, bottom row first, and the counts), the
//! throughput on stderr, and with `--out DIR`:
//!
//! * `stability_map.csv`: `x,y,spectral_radius,stable`, one row per grid
//!   point, x varying fastest;
//! * `stability_map.svg` and `.png`: log₁₀ ρ over the grid beside the
//!   verdict (the ρ = 1 boundary is where the verdict panel changes colour).
//!
//! Files are written under temporary names and renamed when complete, and
//! nothing is written before every grid point has been checked.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use activeinf_exact::{parse_rational, to_f64, Rational};
use activeinf_sim::stability::{spectral_radius, RateSplit, Transition};
use clap::Args;
use rayon::prelude::*;
use serde_json::Value;

use crate::config::{Config, Origin, Setting};
use crate::error::{usage, Failure};
use crate::plot::{find_font, ColourScale, Figure, HeatMap, Panel};
use crate::progress::{Count, ProgressBar};
use crate::simulate::{number, Staging};
use crate::stability::{exact_agent, exact_transition, ordered, transition_failure, AgentFlags, ExactAgent};
use activeinf_exact::spec::closest;

/// The default x axis: table 5.1's α_μ = 0.2 in the middle of three decades each way.
pub const DEFAULT_X: &str = "perception-rate=0.02:20:25:log";
/// The default y axis: table 5.1's α_u = 0.1 likewise.
pub const DEFAULT_Y: &str = "action-rate=0.01:10:25:log";
/// Most values on one axis: beyond this a map is a typo rather than a plan
/// (a million configurations take hours).
pub const MAX_COUNT: usize = 1000;

/// Options of `activeinf stability-map`.
#[derive(Debug, Args)]
pub struct StabilityMapArgs {
    /// Configuration file, as for `activeinf simulate`; scenario 0 only. Without it: table 5.1.
    #[arg(value_name = "CONFIG.toml")]
    pub config: Option<PathBuf>,
    /// The horizontal axis: a parameter (perception-rate, action-rate, embedding-order, smoothness,
    /// process-smoothness, observation-smoothness, sigma, process-sigma, observation-sigma, sample-time,
    /// stride, least-squares-window) and COUNT values from START to STOP, log-spaced with `:log`.
    #[arg(long = "x", value_name = "PARAM=START:STOP:COUNT[:log]", default_value = DEFAULT_X)]
    pub x: String,
    /// The vertical axis, as --x.
    #[arg(long = "y", value_name = "PARAM=START:STOP:COUNT[:log]", default_value = DEFAULT_Y)]
    pub y: String,
    /// The agent's flags, for everything the axes do not set.
    #[command(flatten)]
    pub agent: AgentFlags,
    /// Write stability_map.csv, stability_map.svg and stability_map.png into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the map as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A parameter an axis can sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// α_μ.
    PerceptionRate,
    /// α_u.
    ActionRate,
    /// p.
    EmbeddingOrder,
    /// The smoothness of both noises.
    Smoothness,
    /// The process noise's smoothness.
    ProcessSmoothness,
    /// The observation noise's smoothness.
    ObservationSmoothness,
    /// σ of every channel of both noises.
    Sigma,
    /// σ of every process-noise channel.
    ProcessSigma,
    /// σ of every observation-noise channel.
    ObservationSigma,
    /// h.
    SampleTime,
    /// Periods between stencil samples.
    Stride,
    /// Samples of a least-squares fit.
    LeastSquaresWindow,
}

impl Parameter {
    /// Every parameter, in the order the help lists them.
    pub const ALL: [Parameter; 12] = [
        Parameter::PerceptionRate,
        Parameter::ActionRate,
        Parameter::EmbeddingOrder,
        Parameter::Smoothness,
        Parameter::ProcessSmoothness,
        Parameter::ObservationSmoothness,
        Parameter::Sigma,
        Parameter::ProcessSigma,
        Parameter::ObservationSigma,
        Parameter::SampleTime,
        Parameter::Stride,
        Parameter::LeastSquaresWindow,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::PerceptionRate => "perception-rate",
            Parameter::ActionRate => "action-rate",
            Parameter::EmbeddingOrder => "embedding-order",
            Parameter::Smoothness => "smoothness",
            Parameter::ProcessSmoothness => "process-smoothness",
            Parameter::ObservationSmoothness => "observation-smoothness",
            Parameter::Sigma => "sigma",
            Parameter::ProcessSigma => "process-sigma",
            Parameter::ObservationSigma => "observation-sigma",
            Parameter::SampleTime => "sample-time",
            Parameter::Stride => "stride",
            Parameter::LeastSquaresWindow => "least-squares-window",
        }
    }

    /// The axis caption.
    fn label(self) -> &'static str {
        match self {
            Parameter::PerceptionRate => "perception rate α_μ",
            Parameter::ActionRate => "action rate α_u",
            Parameter::EmbeddingOrder => "embedding order p",
            Parameter::Smoothness => "noise smoothness s",
            Parameter::ProcessSmoothness => "process-noise smoothness s_w",
            Parameter::ObservationSmoothness => "observation-noise smoothness s_z",
            Parameter::Sigma => "noise σ",
            Parameter::ProcessSigma => "process-noise σ_w",
            Parameter::ObservationSigma => "observation-noise σ_z",
            Parameter::SampleTime => "sample time h [s]",
            Parameter::Stride => "stride",
            Parameter::LeastSquaresWindow => "least-squares window",
        }
    }

    /// The configuration keys the parameter sets, to find axes that
    /// overlap each other or a flag.
    fn keys(self) -> &'static [&'static str] {
        match self {
            Parameter::PerceptionRate => &["learning_rate.perception"],
            Parameter::ActionRate => &["learning_rate.action"],
            Parameter::EmbeddingOrder => &["embedding_order"],
            Parameter::Smoothness => &["process_noise.smoothness", "observation_noise.smoothness"],
            Parameter::ProcessSmoothness => &["process_noise.smoothness"],
            Parameter::ObservationSmoothness => &["observation_noise.smoothness"],
            Parameter::Sigma => &["process_noise.sigma", "observation_noise.sigma"],
            Parameter::ProcessSigma => &["process_noise.sigma"],
            Parameter::ObservationSigma => &["observation_noise.sigma"],
            Parameter::SampleTime => &["sample_time"],
            // A stride and a least-squares fit are two ways of choosing the
            // samples; the fit has no stride.
            Parameter::Stride => &["stride", "embedding"],
            Parameter::LeastSquaresWindow => &["window", "embedding"],
        }
    }

    fn whole(self) -> bool {
        matches!(self, Parameter::EmbeddingOrder | Parameter::Stride | Parameter::LeastSquaresWindow)
    }

    /// The learning rates enter the transition matrix affinely; every
    /// other parameter changes the derivation.
    fn is_rate(self) -> bool {
        matches!(self, Parameter::PerceptionRate | Parameter::ActionRate)
    }

    fn parse(name: &str) -> Option<Parameter> {
        Parameter::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// One axis of the map, as given on the command line.
#[derive(Debug, Clone)]
pub struct Axis {
    /// `--x` or `--y`.
    pub flag: &'static str,
    /// The text given, for messages.
    pub spec: String,
    /// What the axis sweeps.
    pub parameter: Parameter,
    /// First value.
    pub start: f64,
    /// Last value.
    pub stop: f64,
    /// Number of values.
    pub count: usize,
    /// Evenly spaced in the logarithm.
    pub log: bool,
}

/// One value of an axis.
#[derive(Debug, Clone)]
pub struct GridValue {
    /// The decimal that is the value, exactly (also the CSV's text).
    pub text: String,
    /// The value.
    pub exact: Rational,
    /// Where the value sits on the figure's axis: the value, or its log₁₀.
    pub coordinate: f64,
}

impl Axis {
    /// Reads `PARAM=START:STOP:COUNT[:log]` given to `flag`.
    pub fn parse(flag: &'static str, spec: &str) -> Result<Axis, Failure> {
        let fail = |message: String| usage(format!("{flag} {spec}: {message}"));
        let Some((name, range)) = spec.split_once('=') else {
            return Err(fail(format!("expected PARAM=START:STOP:COUNT[:log], e.g. {DEFAULT_X}")));
        };
        let name = name.trim();
        let Some(parameter) = Parameter::parse(name) else {
            let names: Vec<&str> = Parameter::ALL.iter().map(|p| p.name()).collect();
            let hint =
                closest(name, names.iter().copied()).map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default();
            return Err(fail(format!("unknown parameter '{name}'{hint}; the parameters are {}", names.join(", "))));
        };
        let fields: Vec<&str> = range.split(':').map(str::trim).collect();
        let log = match fields.as_slice() {
            [_, _, _] => false,
            [_, _, _, "log"] => true,
            [_, _, _, "lin"] => false,
            [_, _, _, other] => return Err(fail(format!("'{other}': the fourth field is 'log' or 'lin'"))),
            _ => {
                return Err(fail(format!(
                    "expected START:STOP:COUNT[:log] after '{name}=', got {} field{}",
                    fields.len(),
                    if fields.len() == 1 { "" } else { "s" }
                )))
            }
        };
        let bound = |what: &str, text: &str| -> Result<f64, Failure> {
            let q = parse_rational(text).map_err(|e| fail(format!("{what}: {e}")))?;
            if parameter.whole() && !q.is_integer() {
                return Err(fail(format!("{what} '{text}': {} takes whole numbers", parameter.name())));
            }
            let v = to_f64(&q);
            if !v.is_finite() {
                return Err(fail(format!("{what} '{text}' is out of the range of a 64-bit float")));
            }
            Ok(v)
        };
        let start = bound("START", fields[0])?;
        let stop = bound("STOP", fields[1])?;
        let count: usize = fields[2]
            .parse()
            .map_err(|_| fail(format!("COUNT '{}' is not a whole number of grid values", fields[2])))?;
        if count == 0 || count > MAX_COUNT {
            return Err(fail(format!("COUNT {count}: an axis has 1 to {MAX_COUNT} values")));
        }
        if log && (start <= 0.0 || stop <= 0.0) {
            return Err(fail(format!("a log grid needs START and STOP above 0, got {} and {}", fields[0], fields[1])));
        }
        Ok(Axis { flag, spec: spec.to_string(), parameter, start, stop, count, log })
    }

    /// The grid's values, exact (module docs).
    pub fn values(&self) -> Vec<GridValue> {
        (0..self.count)
            .map(|i| {
                let v = self.raw(i);
                let text = if self.parameter.whole() { format!("{}", v.round()) } else { six_digits(v) };
                // Both forms are decimals this function wrote; they always parse.
                let exact = parse_rational(&text).unwrap_or_default();
                GridValue { text, exact, coordinate: if self.log { v.log10() } else { v } }
            })
            .collect()
    }

    /// Value `i` before rounding; the ends are START and STOP themselves.
    fn raw(&self, i: usize) -> f64 {
        if i == 0 || self.count == 1 {
            return self.start;
        }
        if i == self.count - 1 {
            return self.stop;
        }
        let f = i as f64 / (self.count - 1) as f64;
        if self.log {
            (self.start.ln() + f * (self.stop.ln() - self.start.ln())).exp()
        } else {
            self.start + f * (self.stop - self.start)
        }
    }

    /// The caption of the figure's axis.
    fn caption(&self) -> String {
        if self.log {
            format!("log₁₀ {}", self.parameter.label())
        } else {
            self.parameter.label().to_string()
        }
    }

    /// Sets the parameter to `value` in `config`; errors about the value are
    /// left to [`Config::agent_config`], which names this axis's flag.
    fn apply(&self, value: &GridValue, config: &mut Config) -> Result<(), Failure> {
        let exact = || Setting { value: value.exact.clone(), origin: Origin::Flag(self.flag) };
        let whole = || -> Result<usize, Failure> {
            value
                .text
                .parse::<usize>()
                .map_err(|_| usage(format!("{} {}: {} is not a whole number ≥ 0", self.flag, self.spec, value.text)))
        };
        let sigma = |old: &Setting<Vec<Rational>>| Setting {
            value: vec![value.exact.clone(); old.value.len()],
            origin: Origin::Flag(self.flag),
        };
        match self.parameter {
            Parameter::PerceptionRate => config.perception_rate = exact(),
            Parameter::ActionRate => config.action_rate = exact(),
            Parameter::EmbeddingOrder => {
                config.embedding_order = Setting { value: whole()?, origin: Origin::Flag(self.flag) }
            }
            Parameter::Smoothness => {
                config.process_noise.smoothness = exact();
                config.observation_noise.smoothness = exact();
            }
            Parameter::ProcessSmoothness => config.process_noise.smoothness = exact(),
            Parameter::ObservationSmoothness => config.observation_noise.smoothness = exact(),
            Parameter::Sigma => {
                config.process_noise.sigma = sigma(&config.process_noise.sigma);
                config.observation_noise.sigma = sigma(&config.observation_noise.sigma);
            }
            Parameter::ProcessSigma => config.process_noise.sigma = sigma(&config.process_noise.sigma),
            Parameter::ObservationSigma => config.observation_noise.sigma = sigma(&config.observation_noise.sigma),
            Parameter::SampleTime => config.sample_time = exact(),
            Parameter::Stride => config.stride = Setting { value: whole()?, origin: Origin::Flag(self.flag) },
            Parameter::LeastSquaresWindow => {
                config.least_squares = true;
                config.window = Some(Setting { value: whole()?, origin: Origin::Flag(self.flag) });
            }
        }
        Ok(())
    }
}

/// `v` rounded to 6 significant digits, as a plain decimal where that is
/// short (`0.0266638`, `20`) and in exponent form otherwise (`2.5e-9`).
pub fn six_digits(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let text = format!("{:.5e}", v.abs());
    let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let sign = if v < 0.0 { "-" } else { "" };
    let plain = if (-7..=9).contains(&exponent) {
        if exponent >= 0 {
            let split = exponent as usize + 1;
            let padded = format!("{digits:0<split$}");
            let (int, frac) = padded.split_at(split);
            format!("{int}.{frac}")
        } else {
            format!("0.{}{digits}", "0".repeat((-exponent - 1) as usize))
        }
    } else {
        let (first, rest) = digits.split_at(1);
        let rest = rest.trim_end_matches('0');
        let dot = if rest.is_empty() { "" } else { "." };
        return format!("{sign}{first}{dot}{rest}e{exponent}");
    };
    let plain = if plain.contains('.') { plain.trim_end_matches('0').trim_end_matches('.') } else { &plain };
    format!("{sign}{plain}")
}

/// One grid point, checked.
struct Point {
    /// Index of the x value.
    i: usize,
    /// Index of the y value.
    j: usize,
    agent: ExactAgent,
}

/// The computed map.
pub struct Map {
    /// The x values.
    pub xs: Vec<GridValue>,
    /// The y values.
    pub ys: Vec<GridValue>,
    /// `radius[j][i]` at `(xs[i], ys[j])`; NaN where the eigenvalue
    /// iteration did not converge.
    pub radius: Vec<Vec<f64>>,
    /// Time spent on the grid: checking, deriving and analysing every
    /// point (not writing the files).
    pub elapsed: Duration,
}

impl Map {
    fn stable_count(&self) -> usize {
        self.radius.iter().flatten().filter(|r| **r < 1.0).count()
    }

    fn unknown_count(&self) -> usize {
        self.radius.iter().flatten().filter(|r| !r.is_finite()).count()
    }

    fn points(&self) -> usize {
        self.xs.len() * self.ys.len()
    }
}

/// Runs `activeinf stability-map`.
pub fn run(args: &StabilityMapArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<(), Failure> {
    let x = Axis::parse("--x", &args.x)?;
    let y = Axis::parse("--y", &args.y)?;
    if let Some(key) = x.parameter.keys().iter().find(|k| y.parameter.keys().contains(k)) {
        let what = if *key == "embedding" { "the embedding (a least-squares fit has no stride)" } else { key };
        return Err(usage(format!("--y {}: both axes set {what}; sweep two different parameters", args.y)));
    }
    for axis in [&x, &y] {
        if let Some((key, flag)) = axis.parameter.keys().iter().find_map(|k| Some((*k, args.agent.given(k)?))) {
            let why = if key == "embedding" { " (a least-squares fit has no stride)" } else { ", which sets the same" };
            return Err(usage(format!("{} {}: conflicts with {flag}{why}; give one of them", axis.flag, axis.spec)));
        }
    }
    let mut config = Config::load(args.config.as_deref())?;
    args.agent.apply(&mut config)?;
    for axis in [&x, &y] {
        if axis.parameter == Parameter::Stride && config.least_squares {
            return Err(usage(format!(
                "{} {}: the configuration uses a least-squares fit, which has no stride",
                axis.flag, axis.spec
            )));
        }
    }
    if let Some(dir) = &args.out {
        if dir.exists() && !dir.is_dir() {
            return Err(usage(format!("--out: {} exists and is not a folder", dir.display())));
        }
    }
    let map = compute(&config, &x, &y, err)?;
    let configurations = map.points();
    let seconds = map.elapsed.as_secs_f64();
    let rate = configurations as f64 / seconds.max(1e-9);

    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| usage(format!("--out: cannot create {}: {e}", dir.display())))?;
        let mut staging = Staging::new(dir);
        staging.write("stability_map.csv", |w| write_csv(w, &map))?;
        let figure = figure(&config, &x, &y, &map);
        let svg = figure.to_svg().map_err(|e| Failure::Failed(format!("cannot draw stability_map.svg: {e}")))?;
        staging.write("stability_map.svg", |w| w.write_all(svg.as_bytes()))?;
        match find_font() {
            Ok(font) => {
                let temporary = staging.reserve("stability_map.png");
                figure
                    .write_png(&temporary, font)
                    .map_err(|e| Failure::Failed(format!("cannot write stability_map.png: {e}")))?;
            }
            Err(reason) => {
                let _ = writeln!(err, "warning: {reason}; writing the figure as SVG only");
            }
        }
        staging.commit()?;
    }

    if args.json {
        writeln!(out, "{}", json(&x, &y, &map, rate))?;
    } else {
        human(out, &config, &x, &y, &map, args.out.as_ref())?;
    }
    let unknown = map.unknown_count();
    if unknown > 0 {
        let _ = writeln!(
            err,
            "warning: the eigenvalue iteration did not converge at {unknown} point{}; their ρ is left blank",
            if unknown == 1 { "" } else { "s" }
        );
    }
    let _ = writeln!(
        err,
        "{configurations} configurations in {seconds:.3} s: {rate:.1} configurations per second ({} threads)",
        rayon::current_num_threads()
    );
    Ok(())
}

/// Checks every grid point, then derives and analyses them in parallel.
pub fn compute(config: &Config, x: &Axis, y: &Axis, err: &mut dyn Write) -> Result<Map, Failure> {
    let started = Instant::now();
    let (xs, ys) = (x.values(), y.values());
    // Every point is checked before any is derived, so that bad input fails
    // at once rather than after minutes of work.
    let mut points = Vec::with_capacity(xs.len() * ys.len());
    for (j, yv) in ys.iter().enumerate() {
        for (i, xv) in xs.iter().enumerate() {
            let mut c = config.clone();
            x.apply(xv, &mut c)?;
            y.apply(yv, &mut c)?;
            let agent = exact_agent(&c).map_err(|e| name_axis(e, [x, y]))?;
            points.push(Point { i, j, agent });
        }
    }
    let done = AtomicUsize::new(0);
    let total = points.len();
    // Points that differ only in their learning rates share a derivation
    // when there are enough of them to repay the three it takes.
    let per_group = match (x.parameter.is_rate(), y.parameter.is_rate()) {
        (true, true) => xs.len() * ys.len(),
        (true, false) => xs.len(),
        (false, true) => ys.len(),
        (false, false) => 1,
    };
    let radii: Result<Vec<f64>, Failure> = with_progress(&done, total, started, err, || {
        if per_group > 3 {
            shared(config, x, y, &points, &done)
        } else {
            points
                .par_iter()
                .map(|point| {
                    let r = radius(&exact_transition(config, &point.agent)?);
                    done.fetch_add(1, Ordering::Relaxed);
                    Ok(r)
                })
                .collect()
        }
    });
    let elapsed = started.elapsed();
    let mut radius = vec![vec![f64::NAN; xs.len()]; ys.len()];
    for (point, r) in points.iter().zip(radii?) {
        radius[point.j][point.i] = r;
    }
    Ok(Map { xs, ys, radius, elapsed })
}

/// An error about a value an axis set names the flag alone (the origin of
/// a setting is a fixed text); this adds the axis as given.
fn name_axis(failure: Failure, axes: [&Axis; 2]) -> Failure {
    let Failure::Usage(message) = failure else { return failure };
    for axis in axes {
        if let Some(rest) = message.strip_prefix(&format!("{}: ", axis.flag)) {
            return usage(format!("{} {}: {rest}", axis.flag, axis.spec));
        }
    }
    Failure::Usage(message)
}

/// ρ of one transition matrix. A failed eigenvalue iteration leaves a blank
/// cell rather than discarding the rest of the map.
fn radius(t: &Transition) -> f64 {
    spectral_radius(t).unwrap_or(f64::NAN)
}

/// ρ at every point, with one set of derivations per group of points that
/// differ only in their learning rates: each group's transition matrix is
/// split by the rates ([`RateSplit`]), which gives each point's exact
/// matrix. A group the split does not apply to is computed point by point.
fn shared(config: &Config, x: &Axis, y: &Axis, points: &[Point], done: &AtomicUsize) -> Result<Vec<f64>, Failure> {
    let key = |p: &Point| (if x.parameter.is_rate() { 0 } else { p.i }, if y.parameter.is_rate() { 0 } else { p.j });
    let mut keys: Vec<(usize, usize)> = Vec::new();
    let mut group_of = Vec::with_capacity(points.len());
    let mut representatives: Vec<&ExactAgent> = Vec::new();
    for point in points {
        let k = key(point);
        let g = match keys.iter().position(|&existing| existing == k) {
            Some(g) => g,
            None => {
                keys.push(k);
                representatives.push(&point.agent);
                keys.len() - 1
            }
        };
        group_of.push(g);
    }
    let groups: Vec<Option<RateSplit>> = representatives
        .par_iter()
        .map(|agent| {
            RateSplit::new(&agent.agent, config.action_delivery.value, config.plant_integration.value)
                .map_err(|e| transition_failure(config, e))
        })
        .collect::<Result<_, Failure>>()?;
    points
        .par_iter()
        .zip(group_of.par_iter())
        .map(|(point, &g)| {
            let r = match &groups[g] {
                None => radius(&exact_transition(config, &point.agent)?),
                Some(split) => radius(&split.at(&point.agent.perception, &point.agent.action)),
            };
            done.fetch_add(1, Ordering::Relaxed);
            Ok(r)
        })
        .collect()
}

/// Runs `work` on another thread while this one draws a progress bar on
/// stderr ([`ProgressBar`]); `done` counts finished points.
fn with_progress<T: Send>(
    done: &AtomicUsize,
    total: usize,
    started: Instant,
    err: &mut dyn Write,
    work: impl FnOnce() -> T + Send,
) -> T {
    let mut bar = ProgressBar::new(total, Count::OfTotal, started, err);
    if !bar.can_show() {
        return work();
    }
    std::thread::scope(|scope| {
        let main = std::thread::current();
        let worker = scope.spawn(move || {
            let result = work();
            main.unpark();
            result
        });
        while !worker.is_finished() {
            std::thread::park_timeout(Duration::from_millis(100));
            if !worker.is_finished() {
                bar.update(done.load(Ordering::Relaxed));
            }
        }
        bar.finish();
        // The worker only returns what `work` returns; a panic there is a
        // bug, and carrying it on is the honest report.
        worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

fn write_csv(w: &mut dyn Write, map: &Map) -> io::Result<()> {
    writeln!(w, "x,y,spectral_radius,stable")?;
    for (j, yv) in map.ys.iter().enumerate() {
        for (i, xv) in map.xs.iter().enumerate() {
            let r = map.radius[j][i];
            if r.is_finite() {
                writeln!(w, "{},{},{},{}", xv.text, yv.text, number(r), r < 1.0)?;
            } else {
                writeln!(w, "{},{},,", xv.text, yv.text)?;
            }
        }
    }
    Ok(())
}

/// Cell edges around evenly spaced centres.
fn edges(values: &[GridValue]) -> (f64, f64) {
    let (first, last) = (values[0].coordinate, values[values.len() - 1].coordinate);
    if values.len() < 2 || first == last {
        return (first - 0.5, first + 0.5);
    }
    let half = (last - first) / (values.len() - 1) as f64 / 2.0;
    (first - half, last + half)
}

fn figure(config: &Config, x: &Axis, y: &Axis, map: &Map) -> Figure {
    let log_radius: Vec<Vec<f64>> = map.radius.iter().map(|row| row.iter().map(|r| r.log10()).collect()).collect();
    let verdict: Vec<Vec<f64>> = map
        .radius
        .iter()
        .map(|row| row.iter().map(|r| if r.is_finite() { f64::from(u8::from(*r >= 1.0)) } else { f64::NAN }).collect())
        .collect();
    let heat = |values: Vec<Vec<f64>>, label: &str, scale: ColourScale| HeatMap {
        x: edges(&map.xs),
        y: edges(&map.ys),
        values,
        colour_label: label.to_string(),
        scale,
    };
    let source = config.file.as_deref().unwrap_or("table 5.1");
    let (diverging, sequential) = (ColourScale::Diverging { centre: 0.0 }, ColourScale::Sequential);
    let mut figure = Figure::new(
        format!("Stability of the on-line loop ({source}): spectral radius ρ"),
        2,
        vec![
            Panel::heat_map("log₁₀ ρ (blue: stable, red: unstable)", heat(log_radius, "log₁₀ ρ", diverging))
                .x_label(x.caption())
                .y_label(y.caption()),
            Panel::heat_map("ρ ≥ 1 (unstable) is 1, ρ < 1 (stable) is 0", heat(verdict, "unstable", sequential))
                .x_label(x.caption())
                .y_label(y.caption()),
        ],
    );
    // Square-ish cells read better than the line plots' wide panels.
    figure.panel_size = (600, 520);
    figure
}

fn human(out: &mut dyn Write, config: &Config, x: &Axis, y: &Axis, map: &Map, dir: Option<&PathBuf>) -> io::Result<()> {
    let source = config.file.as_deref().unwrap_or("table 5.1 (no configuration file)");
    writeln!(out, "configuration: {source}; on-line loop (scenario 0), window filled")?;
    for (name, axis, values) in [("x", x, &map.xs), ("y", y, &map.ys)] {
        writeln!(
            out,
            "{name}: {:<22} {} value{} from {} to {}{}",
            axis.parameter.name(),
            values.len(),
            if values.len() == 1 { "" } else { "s" },
            values[0].text,
            values[values.len() - 1].text,
            if axis.log { ", log-spaced" } else { "" }
        )?;
    }
    let finite: Vec<f64> = map.radius.iter().flatten().copied().filter(|r| r.is_finite()).collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    writeln!(
        out,
        "stable at {} of {} points; ρ from {} to {}",
        map.stable_count(),
        map.points(),
        if finite.is_empty() { "n/a".into() } else { format!("{lo:.6}") },
        if finite.is_empty() { "n/a".into() } else { format!("{hi:.6}") }
    )?;
    // A character per point shows the boundary in the terminal; wide maps
    // are left to the figure.
    if map.xs.len() <= 100 {
        writeln!(out, "'.' stable, '#' unstable, '?' unknown; y grows upwards:")?;
        let top = &map.ys[map.ys.len() - 1].text;
        let bottom = &map.ys[0].text;
        let width = top.len().max(bottom.len());
        for j in (0..map.ys.len()).rev() {
            let mut row = String::new();
            for r in &map.radius[j] {
                row.push(if !r.is_finite() {
                    '?'
                } else if *r < 1.0 {
                    '.'
                } else {
                    '#'
                });
            }
            let label = if j == map.ys.len() - 1 {
                top.as_str()
            } else if j == 0 {
                bottom.as_str()
            } else {
                ""
            };
            writeln!(out, "  {label:>width$} |{row}")?;
        }
        let mut axis = String::new();
        let _ = write!(axis, "  {:>width$}  {}", "", map.xs[0].text);
        let last = &map.xs[map.xs.len() - 1].text;
        let pad = (map.xs.len() + width + 3).saturating_sub(axis.chars().count() + last.len());
        let _ = write!(axis, "{}{last}", " ".repeat(pad.max(1)));
        writeln!(out, "{axis}")?;
    }
    if let Some(dir) = dir {
        writeln!(
            out,
            "wrote {}",
            ["stability_map.csv", "stability_map.svg", "stability_map.png"]
                .iter()
                .map(|f| dir.join(f).display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    Ok(())
}

fn json(x: &Axis, y: &Axis, map: &Map, rate: f64) -> String {
    let value = |v: f64| serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number).to_string();
    let axis = |a: &Axis, values: &[GridValue]| {
        let exact: Vec<String> = values.iter().map(|v| Value::from(v.text.as_str()).to_string()).collect();
        ordered(&[
            ("parameter", Value::from(a.parameter.name()).to_string()),
            ("log", a.log.to_string()),
            ("values", format!("[{}]", exact.join(", "))),
        ])
    };
    let rows: Vec<String> = map
        .radius
        .iter()
        .map(|row| format!("[{}]", row.iter().map(|r| value(*r)).collect::<Vec<_>>().join(", ")))
        .collect();
    let fields = [
        ("x", axis(x, &map.xs)),
        ("y", axis(y, &map.ys)),
        ("spectral_radius", format!("[{}]", rows.join(", "))),
        ("points", map.points().to_string()),
        ("stable_points", map.stable_count().to_string()),
        ("seconds", value(map.elapsed.as_secs_f64())),
        ("configurations_per_second", value(rate)),
    ];
    let lines: Vec<String> = fields.iter().map(|(k, v)| format!("{}: {v}", Value::from(*k))).collect();
    format!("{{\n  {}\n}}", lines.join(",\n  "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_significant_digits() {
        assert_eq!(six_digits(0.02), "0.02");
        assert_eq!(six_digits(20.000000000000004), "20");
        assert_eq!(six_digits(0.026663767), "0.0266638");
        assert_eq!(six_digits(1234567.0), "1234570");
        assert_eq!(six_digits(-2.5e-9), "-2.5e-9");
        assert_eq!(six_digits(3e12), "3e12");
        assert_eq!(six_digits(0.1), "0.1");
        for v in [0.02, 0.0631, 1.0 / 3.0, 12.5, 7.77e-8] {
            let q = parse_rational(&six_digits(v)).unwrap();
            assert!((to_f64(&q) / v - 1.0).abs() < 1e-5, "{v}");
        }
    }

    #[test]
    fn log_grids_hit_their_ends() {
        let a = Axis::parse("--x", "perception-rate=0.02:20:4:log").unwrap();
        let texts: Vec<String> = a.values().into_iter().map(|v| v.text).collect();
        assert_eq!(texts, ["0.02", "0.2", "2", "20"]);
        let a = Axis::parse("--y", "embedding-order=0:6:4").unwrap();
        let texts: Vec<String> = a.values().into_iter().map(|v| v.text).collect();
        assert_eq!(texts, ["0", "2", "4", "6"]);
    }

    #[test]
    fn bad_specs_are_one_line() {
        for (spec, expected) in [
            ("perception-rate", "expected PARAM=START:STOP:COUNT"),
            ("perceptoin-rate=1:2:3", "did you mean 'perception-rate'"),
            ("action-rate=1:2:0", "COUNT 0"),
            ("action-rate=0:2:3:log", "a log grid needs START and STOP above 0"),
            ("action-rate=1:2", "got 2 fields"),
            ("embedding-order=1.5:3:2", "takes whole numbers"),
            ("sigma=a:1:2", "START"),
        ] {
            let e = Axis::parse("--x", spec).unwrap_err().to_string();
            assert!(e.contains(expected), "{spec}: {e}");
            assert!(e.starts_with(&format!("error: --x {spec}: ")), "{e}");
            assert!(!e.contains('\n'));
        }
    }

    /// The map's points are the exact configurations `stability` analyses.
    #[test]
    fn grid_points_are_exact_configurations() {
        // Five rates per order share their derivations; three do not.
        for (spec, index) in [("perception-rate=0.02:20:5:log", 2), ("perception-rate=0.2:1.064912:3", 1)] {
            let x = Axis::parse("--x", spec).unwrap();
            let y = Axis::parse("--y", "embedding-order=2:4:2").unwrap();
            let config = Config::table_5_1();
            let map = compute(&config, &x, &y, &mut Vec::new()).unwrap();
            let mut single = config.clone();
            single.perception_rate.value = parse_rational("0.632456").unwrap();
            single.embedding_order.value = 4;
            let agent = exact_agent(&single).unwrap();
            let s = activeinf_sim::stability::analyse(&exact_transition(&single, &agent).unwrap()).unwrap();
            assert_eq!(map.xs[index].text, "0.632456", "{spec}");
            assert_eq!(map.radius[1][index], s.spectral_radius, "{spec}");
        }
    }
}
