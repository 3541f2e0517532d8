//! `activeinf observe CONFIG.toml --data DATA.csv`: the generalised-filtering
//! observer of an observer configuration (`role = "observer"`) run on
//! recorded data, against steady-state Kalman filters.
//!
//! The configuration gives the plant, the noises, the embedding (`stencil =
//! "backward"`: on-line; `"central"`: the off-line smoother), the learning
//! rate (`[learning_rate] perception`), the integrator (exponential unless
//! `integrator = "euler"`) and the input (`input`, `input_order`,
//! `[input_prior]`); [`crate::data`] describes `DATA.csv`.
//!
//! # Outputs
//!
//! * stdout: a short summary, or with `--json` the summary object.
//! * `--out DIR`: `estimates.csv` (`t`, `x_0…`, and `v_0…` for an unknown
//!   input) and `summary.json`, written only after everything has been read
//!   and computed.
//!
//! The summary has `samples`, `missing_samples` (the empty `y_…` fields of
//! the data file, see [`crate::data`]),
//! the observer's settings and, when the file has the true states,
//! `rmse_x` per state (over every sample) and the same for the
//! steady-state Kalman filter of the white-noise assumption with the
//! recorded input: `kalman_rmse_x` (Q and R from the σ given, see
//! `activeinf_sim::kalman`) and `kalman_tuned_rmse_x` (Q scaled by
//! `kalman_tuned_q_scale`, the best of a grid on a record simulated from the
//! configuration with the data's input, or u = 0 when the file has no
//! `u_…` columns, and seed `tuning_seed`). For an unknown input also
//! `rmse_v` (when the file has `u_…`) and the augmented-state filter's
//! `augmented_kalman_rmse_x` and `augmented_kalman_tuned_rmse_x`; when that
//! filter cannot be designed (its Riccati equation fails in f64, e.g. for
//! an input prior σ_v = 1e200) both are `null` and
//! `augmented_kalman_unavailable` says why, the observer's results stand.
//!
//! # Exit status
//!
//! 0 on success, 2 for unusable input (a bad configuration or data file:
//! nothing is written), 1 when the observer's state stops being finite.

use std::io::Write;
use std::path::{Path, PathBuf};

use activeinf_exact::spec::ObserverSpec;
use activeinf_exact::stencil::Embedding;
use activeinf_sim::observer::{compare, simulate_record, slowest_mode, stencil_mode, Record, RuntimeObserver};
use clap::Args;
use serde_json::Value;

use crate::config::Config;
use crate::data::{load_data, number, Data, DataShape};
use crate::error::{usage, Failure};
use crate::simulate::{Json, Staging};

/// Options of `activeinf observe`.
#[derive(Debug, Args)]
pub struct ObserveArgs {
    /// Observer configuration (TOML with role = "observer"; plant, noises, embedding, input keys).
    #[arg(value_name = "CONFIG.toml")]
    pub config: PathBuf,
    /// The recorded data: header t, u_0… (known input), y_0…, optionally x_0… (true states).
    #[arg(long, value_name = "DATA.csv")]
    pub data: PathBuf,
    /// Write estimates.csv and summary.json into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(args: &ObserveArgs, out: &mut dyn Write) -> Result<(), Failure> {
    let config = Config::load(Some(&args.config))?;
    let spec = config.observer_spec()?;
    if let Some(dir) = &args.out {
        if dir.exists() && !dir.is_dir() {
            return Err(usage(format!("--out: {} exists and is not a folder", dir.display())));
        }
    }
    let observer = RuntimeObserver::new(&spec).map_err(|e| usage(format!("{}: {e}", args.config.display())))?;
    let data = load_observer_data(&args.data, &observer)?;
    let count = data.len();
    let estimates = observer
        .run(count, &data.y, data.u.as_deref())
        .map_err(|e| Failure::Failed(format!("{}: {e}", args.data.display())))?;
    let record = Record {
        count,
        sample_time: observer.sample_time(),
        inputs: data.u.clone(),
        outputs: data.y.clone(),
        states: data.x.clone(),
    };
    let comparison = match &data.x {
        Some(_) => {
            let u = data.u.clone().unwrap_or_else(|| vec![0.0; count * observer.inputs()]);
            let tuning = simulate_record(&spec, &u, count, config.tuning_seed.value)
                .map_err(|e| Failure::Failed(format!("the tuning record cannot be simulated: {e}")))?;
            Some(compare(&spec, &record, &tuning).map_err(|e| Failure::Failed(e.to_string()))?)
        }
        None => None,
    };

    let mode = slowest_mode(&spec);
    let duration = observer.sample_time() * count.saturating_sub(1) as f64;
    let summary = summary(&spec, &observer, count, estimates.missing, mode, comparison.as_ref());
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| usage(format!("--out: cannot create {}: {e}", dir.display())))?;
        let mut staging = Staging::new(dir);
        staging.write("estimates.csv", |w| {
            let (n, l) = (observer.states(), observer.inputs());
            let mut header = vec!["t".to_string()];
            header.extend((0..n).map(|i| format!("x_{i}")));
            if !observer.known_input() {
                header.extend((0..l).map(|i| format!("v_{i}")));
            }
            writeln!(w, "{}", header.join(","))?;
            for (k, t) in data.t.iter().enumerate() {
                let mut line = number(*t);
                for v in &estimates.states[k * n..(k + 1) * n] {
                    line.push(',');
                    line.push_str(&number(*v));
                }
                if !observer.known_input() {
                    for v in &estimates.inputs[k * l..(k + 1) * l] {
                        line.push(',');
                        line.push_str(&number(*v));
                    }
                }
                writeln!(w, "{line}")?;
            }
            Ok(())
        })?;
        staging.write("summary.json", |w| writeln!(w, "{}", summary.render(true)))?;
        staging.commit()?;
    }
    if args.json {
        writeln!(out, "{}", summary.render(true))?;
    } else {
        write_human(out, &spec, count, mode, duration, comparison.as_ref())?;
    }
    Ok(())
}

/// The data file, checked against the observer's shape and sample time.
fn load_observer_data(path: &Path, observer: &RuntimeObserver) -> Result<Data, Failure> {
    let shape = DataShape {
        states: observer.states(),
        inputs: observer.inputs(),
        outputs: observer.outputs(),
        inputs_required: observer.known_input().then_some("an observer with a known input reads every input"),
        missing_outputs: true,
    };
    load_data(path, shape, observer.sample_time())
}

fn stencil_name(embedding: &Embedding) -> &'static str {
    match embedding {
        Embedding::Stencil { stencil, .. } => stencil.name(),
        Embedding::LeastSquares { .. } => "least_squares",
    }
}

fn summary(
    spec: &ObserverSpec,
    observer: &RuntimeObserver,
    count: usize,
    missing: usize,
    mode: Option<f64>,
    comparison: Option<&activeinf_sim::observer::Comparison>,
) -> Json {
    let mut entries = vec![
        ("input", Json::of(spec.observer.input.kind().name())),
        ("stencil", Json::of(stencil_name(&spec.embedding))),
        ("mode", Json::of(stencil_mode(&spec.embedding))),
        ("causal", Json::of(observer.is_causal())),
        ("integrator", Json::of(spec.integrator.name())),
        ("embedding_order", Json::of(spec.observer.order)),
        ("input_order", Json::of(spec.observer.input.order())),
        ("samples", Json::of(count)),
        ("missing_samples", Json::of(missing)),
        ("slowest_mode", Json::of(mode)),
    ];
    if let Some(c) = comparison {
        entries.push(("rmse_x", Json::of(c.observer.clone())));
        if let Some(v) = &c.observer_input {
            entries.push(("rmse_v", Json::of(v.clone())));
        }
        entries.push(("kalman_rmse_x", Json::of(c.kalman.clone())));
        entries.push(("kalman_tuned_rmse_x", Json::of(c.kalman_tuned.clone())));
        entries.push(("kalman_tuned_q_scale", Json::of(c.kalman_tuned_scale)));
        if let Some(a) = &c.augmented {
            entries.push(("augmented_kalman_rmse_x", Json::of(a.clone())));
        }
        if let Some(a) = &c.augmented_tuned {
            entries.push(("augmented_kalman_tuned_rmse_x", Json::of(a.clone())));
        }
        if let Some(s) = c.augmented_tuned_scale {
            entries.push(("augmented_kalman_tuned_q_scale", Json::of(s)));
        }
        if let Some(reason) = &c.augmented_unavailable {
            entries.push(("augmented_kalman_rmse_x", Json::of(Value::Null)));
            entries.push(("augmented_kalman_tuned_rmse_x", Json::of(Value::Null)));
            entries.push(("augmented_kalman_unavailable", Json::of(reason.as_str())));
        }
    }
    Json::Object(entries)
}

fn write_human(
    out: &mut dyn Write,
    spec: &ObserverSpec,
    count: usize,
    mode: Option<f64>,
    duration: f64,
    comparison: Option<&activeinf_sim::observer::Comparison>,
) -> std::io::Result<()> {
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(", ");
    writeln!(
        out,
        "observer:      {} input, stencil {} ({}), p = {}, d = {}, {} integration",
        spec.observer.input.kind().name(),
        stencil_name(&spec.embedding),
        stencil_mode(&spec.embedding),
        spec.observer.order,
        spec.observer.input.order(),
        spec.integrator.name()
    )?;
    writeln!(out, "samples:       {count}")?;
    if let Some(mode) = mode {
        let time_constant = -1.0 / mode;
        let note = if mode >= 0.0 {
            " — not stable: the estimate does not converge".to_string()
        } else if time_constant > duration {
            format!(" — longer than the record ({} s): the estimate is still settling; a lower embedding order or a larger smoothness makes it faster", number(duration))
        } else {
            String::new()
        };
        writeln!(out, "slowest mode:  Re λ = {mode:.4e} s⁻¹ (time constant {time_constant:.4e} s){note}")?;
    }
    let Some(c) = comparison else {
        return writeln!(out, "no true states in the data (x_0…): estimates only");
    };
    writeln!(out, "RMSE x:        [{}]", list(&c.observer))?;
    if let Some(v) = &c.observer_input {
        writeln!(out, "RMSE v:        [{}]", list(v))?;
    }
    writeln!(out, "Kalman:        [{}] (σ given, recorded input)", list(&c.kalman))?;
    writeln!(out, "Kalman tuned:  [{}] (Q × {})", list(&c.kalman_tuned), number(c.kalman_tuned_scale))?;
    if let (Some(a), Some(t)) = (&c.augmented, &c.augmented_tuned) {
        writeln!(out, "augmented KF:  [{}], tuned [{}] (input as a random walk)", list(a), list(t))?;
    }
    if let Some(reason) = &c.augmented_unavailable {
        writeln!(out, "augmented KF:  unavailable: {reason}")?;
    }
    Ok(())
}
