//! What the examples reproducing the thesis's chapter 5 share: the table
//! 5.1 agent, runs with the plant and settings of `activeinf_sim::thesis`
//! and the noise of tables 5.1–5.3, the numbers they print and the figures
//! they draw. Not an example itself (cargo builds
//! `examples/*/main.rs` and `examples/*.rs` only).

use std::error::Error;
use std::path::{Path, PathBuf};

use activeinf::runtime::agent::Agent;
use activeinf_plot::{
    find_font, thin, Dash, Figure, Font, FontError, LineStyle, Panel, Series as Curve, BLACK_RGB, PALETTE,
};
use activeinf_sim::noise::ColouredNoise;
use activeinf_sim::simulation::{run, summarise, RunSettings, Scenario, Series, Trajectory};
use activeinf_sim::thesis::table_5_1;
pub use activeinf_sim::thesis::{SEEDS, SETTLING_TIME, SET_POINT, STEPS};

#[macro_use]
#[path = "../../../tests/support/models.rs"]
mod models;

table_5_1! {
    /// Table 5.1: Δt = 1 ms, p = 3, o = 1, σ_{w,z} = 0.05 m/s,
    /// s_{w,z} = 0.1 s, α_μ = 0.2, α_u = 0.1.
    pub Table51
}

/// The window at the start of a run in which the start-up peaks of the
/// generalised output occur (a few stencil windows, far below 1 s).
pub const START_UP: f64 = 0.1;

/// Coloured noise of one channel, for w and for z alike (every table uses
/// the same σ and s for both).
#[derive(Debug, Clone, Copy)]
pub struct Noise {
    /// σ in m/s.
    pub sigma: f64,
    /// Kernel width s in seconds.
    pub smoothness: f64,
}

/// Table 5.1 (and 5.3): σ = 0.05 m/s, s = 0.1 s.
pub fn table_5_1_noise() -> Noise {
    let noise = table_5_1().noise;
    Noise { sigma: noise.sigma[0], smoothness: noise.smoothness }
}

/// Runs `agent` on the damped point mass of §5.3 (A = −1, B = C = 1,
/// x₀ = 0) for 5 s, with noise seeded [`SEEDS`].
pub fn simulate(agent: &mut dyn Agent, scenario: Scenario, noise: Noise) -> Result<Trajectory, Box<dyn Error>> {
    let table = table_5_1();
    let order = agent.dimensions().order;
    // A generalised plant with every order from the start (gp = 1) reads a
    // stencil window of samples beyond the last step.
    let samples = scenario.noise_samples(STEPS, order, table.settings.accuracy);
    let noise = ColouredNoise { sigma: vec![noise.sigma], smoothness: noise.smoothness, ..table.noise.clone() };
    let signal = |seed| ColouredNoise { seed, ..noise.clone() }.generate(table.dt(), samples);
    let (w, z) = (signal(SEEDS.0)?, signal(SEEDS.1)?);
    let settings = RunSettings { scenario, ..table.settings };
    Ok(run(agent, &table.plant, &w, &z, &settings)?)
}

/// Sample times of a trajectory.
pub fn times(t: &Trajectory) -> Vec<f64> {
    (0..t.belief.len()).map(|k| k as f64 * t.dt).collect()
}

/// Largest `|v|` of column `i` over samples in `[from, to)` seconds, as
/// `(v, time)`.
pub fn peak(series: &Series, i: usize, dt: f64, from: f64, to: f64) -> (f64, f64) {
    let (first, last) = ((from / dt).round() as usize, (to / dt).round() as usize);
    series.column(i).enumerate().skip(first).take(last.saturating_sub(first)).fold((0.0, f64::NAN), |best, (k, v)| {
        if v.abs() > best.0.abs() {
            (v, k as f64 * dt)
        } else {
            best
        }
    })
}

/// The start-up peak of order `d` of `series` (t < [`START_UP`]) and the
/// largest value after it: `(|start-up peak|, its time, |largest after|)`.
pub fn start_up_peak(series: &Series, d: usize, dt: f64) -> (f64, f64, f64) {
    let (early, time) = peak(series, d, dt, 0.0, START_UP);
    let (later, _) = peak(series, d, dt, START_UP, f64::INFINITY);
    (early.abs(), time, later.abs())
}

/// Largest `|v|` of `values` and its time.
pub fn peak_of(values: &[f64], dt: f64) -> (f64, f64) {
    values
        .iter()
        .enumerate()
        .fold((0.0, 0.0), |best, (k, &v)| if v.abs() > best.0.abs() { (v, k as f64 * dt) } else { best })
}

/// Median of the samples of `values` in `[from, to)` seconds.
pub fn median(values: &[f64], dt: f64, from: f64, to: f64) -> f64 {
    let (a, b) = ((from / dt).round() as usize, ((to / dt).round() as usize).min(values.len()));
    let mut window: Vec<f64> = values[a.min(b)..b].to_vec();
    window.sort_by(f64::total_cmp);
    window.get(window.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The quantities §5.4–5.5 talk about, for one run.
#[derive(Debug, Clone)]
pub struct Metrics {
    /// RMSE of x against 2 m/s over t ≥ 1 s.
    pub rmse: f64,
    /// x at 5 s.
    pub final_x: f64,
    /// Time from 10 % to 90 % of the set point, if reached.
    pub rise_time: Option<f64>,
    /// When x first reaches 90 % of the set point.
    pub t90: Option<f64>,
    /// Largest x − 2 m/s.
    pub overshoot: f64,
    /// Crossings of the set point by x after it first reached it.
    pub crossings: usize,
    /// Largest |u| and its time.
    pub peak_u: (f64, f64),
    /// The belief's start-up peak: the largest μ − x (zeroth order) in the
    /// first [`START_UP`] seconds, its time, and μ then.
    pub belief_peak: (f64, f64, f64),
    /// RMS of μ − x (zeroth order) over t ≥ 1 s.
    pub rms_mu_x: f64,
    /// Largest free energy and its time.
    pub peak_free_energy: (f64, f64),
    /// Median free energy over the first 0.5 s and over t ≥ 1 s.
    pub free_energy: (f64, f64),
}

/// [`Metrics`] of `t`; for a generalised plant, x is the zeroth order of x̃.
pub fn metrics(t: &Trajectory) -> Metrics {
    let dt = t.dt;
    let x: Vec<f64> = t.state.column(0).collect();
    let mu: Vec<f64> = t.belief.column(0).collect();
    let first_at = |level: f64| x.iter().position(|&v| v >= level).map(|k| k as f64 * dt);
    let (t10, t90) = (first_at(0.1 * SET_POINT), first_at(0.9 * SET_POINT));
    let settled = ((SETTLING_TIME / dt).round() as usize).min(x.len());
    let rms_mu_x = {
        let e: Vec<f64> = mu.iter().zip(&x).skip(settled).map(|(m, x)| (m - x).powi(2)).collect();
        (e.iter().sum::<f64>() / e.len().max(1) as f64).sqrt()
    };
    let reached = x.iter().position(|&v| v >= SET_POINT).unwrap_or(x.len());
    let crossings =
        x[reached.min(x.len())..].windows(2).filter(|w| (w[0] - SET_POINT) * (w[1] - SET_POINT) < 0.0).count();
    Metrics {
        rmse: summarise(t, &[SET_POINT], SETTLING_TIME).rmse_x[0],
        final_x: *x.last().unwrap_or(&f64::NAN),
        rise_time: t10.zip(t90).map(|(a, b)| b - a),
        t90,
        overshoot: x.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v)) - SET_POINT,
        crossings,
        peak_u: peak(&t.action, 0, dt, 0.0, f64::INFINITY),
        belief_peak: {
            let window = ((START_UP / dt).round() as usize).min(x.len());
            let gap = |k: usize| mu[k] - x[k];
            let k = (0..window).max_by(|&a, &b| gap(a).total_cmp(&gap(b))).unwrap_or(0);
            (gap(k), k as f64 * dt, mu[k])
        },
        peak_free_energy: peak_of(&t.free_energy, dt),
        rms_mu_x,
        free_energy: (median(&t.free_energy, dt, 0.0, 0.5), median(&t.free_energy, dt, SETTLING_TIME, 5.0 + dt)),
    }
}

fn seconds(v: Option<f64>) -> String {
    v.map_or("not reached".to_string(), |v| format!("{v:.3} s"))
}

/// The metrics as indented lines.
pub fn print_metrics(m: &Metrics) {
    println!("  RMSE of x against 2 m/s, t ≥ 1 s:  {:.4} m/s", m.rmse);
    println!("  final x (t = 5 s):                 {:.4} m/s", m.final_x);
    println!("  x reaches 1.8 m/s at:              {}  (10→90 % rise time {})", seconds(m.t90), seconds(m.rise_time));
    println!(
        "  overshoot max x − 2:               {:+.4} m/s, {} set-point crossings after reaching it",
        m.overshoot, m.crossings
    );
    println!("  peak |u|:                          {:.4} N at t = {:.3} s", m.peak_u.0.abs(), m.peak_u.1);
    println!(
        "  start-up peak of the belief:       μ − x = {:+.4} m/s at t = {:.3} s (μ = {:.4} m/s)",
        m.belief_peak.0, m.belief_peak.1, m.belief_peak.2
    );
    println!("  RMS of μ − x, t ≥ 1 s:             {:.4} m/s", m.rms_mu_x);
    println!("  peak free energy:                  {:.3e} at t = {:.3} s", m.peak_free_energy.0, m.peak_free_energy.1);
    println!("  median F, first 0.5 s / t ≥ 1 s:   {:.3e} / {:.3e}", m.free_energy.0, m.free_energy.1);
}

/// `d` in superscript digits, for axis labels such as `y⁽³⁾`.
pub fn superscript(d: usize) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    d.to_string().chars().map(|c| DIGITS[c.to_digit(10).unwrap_or(0) as usize]).collect()
}

/// Unit of the d-th derivative of a velocity.
pub fn velocity_unit(d: usize) -> String {
    if d == 0 {
        "m/s".to_string()
    } else {
        format!("m/s{}", superscript(d + 1))
    }
}

/// Points per curve: twice the width of a plot, so thinning loses nothing
/// visible.
const MAX_POINTS: usize = 1400;

/// Column `i` of `series` against `times`, thinned for drawing.
pub fn curve(label: impl Into<String>, style: LineStyle, times: &[f64], series: &Series, i: usize) -> Curve {
    let points: Vec<(f64, f64)> = times.iter().copied().zip(series.column(i)).collect();
    Curve::new(label, style, thin(&points, MAX_POINTS))
}

/// Colours of x, μ, y and u, as in the thesis's Matlab figures: x, μ and y
/// in the first three colours of the palette, u in the first again.
pub const X: LineStyle = LineStyle { colour: PALETTE[0], dash: Dash::Solid, width: 2 };
/// Belief μ.
pub const MU: LineStyle = LineStyle { colour: PALETTE[1], dash: Dash::Solid, width: 2 };
/// Output y.
pub const Y: LineStyle = LineStyle { colour: PALETTE[2], dash: Dash::Solid, width: 1 };
/// Set point.
pub const REFERENCE: LineStyle = LineStyle { colour: BLACK_RGB, dash: Dash::Dashed, width: 2 };

/// A figure like 5.4a (and 5.5, 5.6): x, μ, y and the set point; the input
/// u; the free energy on a log axis. `output = false` leaves y out (5.8),
/// `free_energy = false` the last panel.
pub fn tracking_figure(title: impl Into<String>, t: &Trajectory, output: bool, free_energy: bool) -> Figure {
    let times = times(t);
    let end = times.last().copied().unwrap_or(0.0);
    let mut velocity = vec![Curve::new("set point 2 m/s", REFERENCE, vec![(0.0, SET_POINT), (end, SET_POINT)])];
    velocity.push(curve("x", X, &times, &t.state, 0));
    velocity.push(curve("μ", MU, &times, &t.belief, 0));
    if output {
        // Under the other curves' colours, thin: it is the noisiest.
        velocity.insert(1, curve("y", Y, &times, &t.output, 0));
    }
    let legend = velocity.iter().map(|c| (c.label.clone(), c.style)).collect();
    let mut panels = vec![
        Panel::lines(if output { "State, belief and output" } else { "State and belief" }, velocity)
            .y_label("velocity [m/s]")
            .x_range(0.0, end),
        Panel::lines("Input", vec![curve("u", X, &times, &t.action, 0)]).y_label("input force u [N]").x_range(0.0, end),
    ];
    if free_energy {
        let points: Vec<(f64, f64)> = times.iter().copied().zip(t.free_energy.iter().copied()).collect();
        let style = LineStyle { colour: PALETTE[0], dash: Dash::Solid, width: 2 };
        panels.push(
            Panel::lines("Free energy", vec![Curve::new("F", style, thin(&points, MAX_POINTS))])
                .y_label("free energy F")
                .x_range(0.0, end)
                .log_y(),
        );
    }
    if let Some(last) = panels.pop() {
        panels.push(last.x_label("time [s]"));
    }
    let mut figure = Figure::new(title, 1, panels).with_legend(legend);
    figure.panel_size = (760, 280);
    figure
}

/// One panel per derivative order d = 0..=p, each with column `d` of every
/// `(series, name, style)` (one channel per series), like figures 5.4b and
/// 5.7. `unit(d)` names the unit on the y axis.
pub fn orders_figure(
    title: impl Into<String>,
    t: &Trajectory,
    series: &[(&Series, &str, LineStyle)],
    unit: &dyn Fn(usize) -> String,
) -> Figure {
    let times = times(t);
    let end = times.last().copied().unwrap_or(0.0);
    let p = t.dims.3;
    let panels = (0..=p)
        .map(|d| {
            let curves: Vec<Curve> = series
                .iter()
                .map(|(s, name, style)| curve(format!("{name}⁽{}⁾", superscript(d)), *style, &times, s, d))
                .collect();
            let names: Vec<String> = curves.iter().map(|c| c.label.clone()).collect();
            let panel = Panel::lines(format!("Order {d}"), curves)
                .y_label(format!("{} [{}]", names.join(", "), unit(d)))
                .x_range(0.0, end);
            if d == p {
                panel.x_label("time [s]")
            } else {
                panel
            }
        })
        .collect();
    let legend = series.iter().map(|(_, name, style)| (name.to_string(), *style)).collect();
    let mut figure = Figure::new(title, 1, panels);
    if series.len() > 1 {
        figure = figure.with_legend(legend);
    }
    figure.panel_size = (760, 200);
    figure
}

/// The output folder: the first argument, else `default`; created if need be.
pub fn output_dir(default: &str) -> Result<PathBuf, Box<dyn Error>> {
    let dir = std::env::args_os().nth(1).map_or_else(|| PathBuf::from(default), PathBuf::from);
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// Writes `stem.svg` and, when a font for its text is found, `stem.png`;
/// says which.
pub fn write(dir: &Path, stem: &str, figure: &Figure) -> Result<(), Box<dyn Error>> {
    let svg = dir.join(format!("{stem}.svg"));
    std::fs::write(&svg, figure.to_svg()?)?;
    let font: Result<&Font, FontError> = find_font();
    match font {
        Ok(font) => {
            let png = dir.join(format!("{stem}.png"));
            figure.write_png(&png, font)?;
            println!("  wrote {} and {}", svg.display(), png.display());
        }
        Err(reason) => println!("  wrote {} ({reason}; no PNG)", svg.display()),
    }
    Ok(())
}
