//! The DEM-observer benchmark of Meera & Wisse (ACC 2020) against the
//! Kalman filter: the plant
//!
//! ```text
//! A = [[-0.25, 1], [-0.5, -0.25]],  B = [[1], [0]],
//! C = [[0.125, 0.1633], [0.125, 0.0676], [0.125, -0.0676], [0.125, -0.1633]],
//! ```
//!
//! sampled every h = 0.1 s for T = 32 s with the input
//! `u(t) = exp(−0.25 (t − 12)²)`, coloured process and output noise of
//! smoothness s = 0.5 and σ_w = σ_z = e⁻⁴, observers of order p = 6 with
//! an input of order d = 2 (the unknown input under the prior 0.5, σ_v = e⁴),
//! learning rate 1, exponential (exact-flow) integration.
//!
//! ```text
//! cargo run --release -p activeinf-research --example observer_acc2020            # the tables of docs/findings.md ("Observers")
//! cargo run --release -p activeinf-research --example observer_acc2020 -- --quick  # 5 seeds, for a look
//! cargo run --release -p activeinf-research --example observer_acc2020 -- --write-data DIR  # DIR/DATA.csv of seed 1
//! ```
//!
//! The observers are those of the shipped configurations
//! `examples/configs/observer_acc2020.toml` (known input) and
//! `observer_acc2020_unknown.toml`; the sweeps change their smoothness (of
//! the plant's noise and the observer's alike), order and stencil.
//!
//! Every row is the mean over 20 seeds (1–20; each run's Kalman filters are
//! tuned on seed + 1000) of the state RMSE `√(Σ_i rmse(x_i)²)` over all 321
//! samples, from x̂ = 0 (the plant starts at x = 0, advanced by the exact
//! zero-order hold with w held over each sample:
//! `activeinf_sim::observer::simulate_record`). `activeinf observe` runs the
//! same observers and filters on a DATA.csv (`activeinf_sim::observer::compare`).

use std::path::Path;

use activeinf_config::config::Config;
use activeinf_config::data::{write_data, Data};
use activeinf_exact::observer::ObserverInput;
use activeinf_exact::spec::ObserverSpec;
use activeinf_exact::stencil::{Embedding, Stencil};
use activeinf_exact::Rational;
use activeinf_research::Length;
use activeinf_sim::observer::{compare, simulate_record, slowest_mode, Comparison};

/// One benchmark setting: a change of the shipped configuration.
#[derive(Clone, Copy)]
struct Setting {
    smoothness: f64,
    order: usize,
    stencil: Stencil,
    known: bool,
}

const BASE: Setting = Setting { smoothness: 0.5, order: 6, stencil: Stencil::Central, known: true };

/// The configuration `examples/configs/observer_acc2020[_unknown].toml`.
fn config(known: bool) -> ObserverSpec {
    let name = if known { "observer_acc2020.toml" } else { "observer_acc2020_unknown.toml" };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/configs").join(name);
    let config = Config::load(Some(&path)).unwrap_or_else(|e| panic!("{e}"));
    config.observer_spec().unwrap_or_else(|e| panic!("{e}"))
}

/// The shipped configuration with `setting`'s smoothness (of both noises, in
/// the plant and in the observer), order and stencil.
///
/// A known input keeps its order d only up to p: the orders of ũ above p do
/// not enter the prior `B̃Pũ`, so the configuration check refuses them, and
/// the sweep over p estimates ũ to order min(d, p).
fn spec(setting: Setting) -> ObserverSpec {
    let mut spec = config(setting.known);
    let s = Rational::from_float(setting.smoothness).expect("a finite smoothness");
    spec.observer.process.smoothness = s.clone();
    spec.observer.observation.smoothness = s;
    spec.observer.order = setting.order;
    if let ObserverInput::Known { order } = &mut spec.observer.input {
        *order = (*order).min(setting.order);
    }
    if let Embedding::Stencil { stencil, .. } = &mut spec.embedding {
        *stencil = setting.stencil;
    }
    spec
}

const SAMPLES: usize = 321;

fn input_signal() -> Vec<f64> {
    (0..SAMPLES).map(|k| (-0.25 * (k as f64 * 0.1 - 12.0).powi(2)).exp()).collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Means over the seeds of the norms of each estimator's RMSE.
#[derive(Default, Clone, Copy)]
struct Means {
    observer: f64,
    kalman: f64,
    kalman_tuned: f64,
    augmented: f64,
    augmented_tuned: f64,
    input: f64,
}

fn evaluate(setting: Setting, seeds: u64) -> Means {
    let spec = spec(setting);
    let u = input_signal();
    let mut m = Means::default();
    for seed in 1..=seeds {
        let record = simulate_record(&spec, &u, SAMPLES, seed).expect("the benchmark plant simulates");
        let tuning = simulate_record(&spec, &u, SAMPLES, seed + 1000).expect("the benchmark plant simulates");
        let c: Comparison = compare(&spec, &record, &tuning).expect("the estimators run");
        m.observer += norm(&c.observer);
        m.kalman += norm(&c.kalman);
        m.kalman_tuned += norm(&c.kalman_tuned);
        m.augmented += c.augmented.as_deref().map_or(0.0, norm);
        m.augmented_tuned += c.augmented_tuned.as_deref().map_or(0.0, norm);
        m.input += c.observer_input.as_deref().map_or(0.0, norm);
    }
    let k = seeds as f64;
    Means {
        observer: m.observer / k,
        kalman: m.kalman / k,
        kalman_tuned: m.kalman_tuned / k,
        augmented: m.augmented / k,
        augmented_tuned: m.augmented_tuned / k,
        input: m.input / k,
    }
}

fn mode(stencil: Stencil) -> &'static str {
    if stencil == Stencil::Backward {
        "backward (on-line)"
    } else {
        "central (off-line)"
    }
}

/// The known-input benchmark scored against three steady-state Kalman
/// filters that differ only in Q (R = σ_z² I): the hold model's
/// `Γ Σ_w Γᵀ` (this project's), `Σ_w` per sample (the noise without Γ), and
/// the covariances of the published MATLAB code of the benchmark
/// (`kalman_discrete.m` of github.com/ajitham123/DEM_observer: covariance
/// propagated with `e^{A}` instead of `e^{Ah}` and `Q = Σ_w + e^{A} B Bᵀ e^{Aᵀ}`),
/// the state still predicted by `e^{Ah}`.
fn kalman_covariances(seeds: u64) -> [f64; 4] {
    use activeinf_runtime::exponential::{exp_into, exp_scratch_len};
    use activeinf_sim::baselines::kalman_gain;
    use activeinf_sim::kalman::{hold_model, rmse, SteadyStateKalman};
    let spec = config(true);
    let (a, b) = ([-0.25, 1.0, -0.5, -0.25], [1.0, 0.0]);
    let c = [0.125, 0.1633, 0.125, 0.0676, 0.125, -0.0676, 0.125, -0.1633];
    let sigma = (-4f64).exp();
    let hold = hold_model(&a, &b, 2, 1, 0.1);
    let r: Vec<f64> = (0..16).map(|i| if i / 4 == i % 4 { sigma * sigma } else { 0.0 }).collect();
    let mut ea = a.to_vec();
    exp_into(&mut ea, 2, &mut vec![0.0; exp_scratch_len(2)]);
    let eab = [ea[0] * b[0] + ea[1] * b[1], ea[2] * b[0] + ea[3] * b[1]];
    let s2 = sigma * sigma;
    let published_q = [s2 + eab[0] * eab[0], eab[0] * eab[1], eab[1] * eab[0], s2 + eab[1] * eab[1]];
    let (published_gain, _) = kalman_gain(&ea, &c, &published_q, &r, 2, 4).expect("a stabilisable pair");
    let held = SteadyStateKalman::for_plant(&hold, &c, &[sigma; 2], &[sigma; 4], (1.0, 1.0)).expect("a filter");
    let per_sample =
        SteadyStateKalman::new(&hold.state, &hold.input, &c, &[s2, 0.0, 0.0, s2], &r, (2, 1, 4)).expect("a filter");
    let observer = activeinf_sim::observer::RuntimeObserver::new(&spec).expect("the observer");
    let u = input_signal();
    let mut sums = [0.0; 4];
    for seed in 1..=seeds {
        let record = simulate_record(&spec, &u, SAMPLES, seed).expect("the benchmark plant simulates");
        let x = record.states.as_ref().expect("states");
        let y = &record.outputs;
        // The published gain with the prediction of the hold model.
        let mut prediction = [0.0f64; 2];
        let mut published = Vec::with_capacity(2 * SAMPLES);
        for k in 0..SAMPLES {
            let innovation: Vec<f64> =
                (0..4).map(|i| y[4 * k + i] - c[2 * i] * prediction[0] - c[2 * i + 1] * prediction[1]).collect();
            let gain_row = |r: usize| (0..4).map(|i| published_gain[4 * r + i] * innovation[i]).sum::<f64>();
            let estimate = [prediction[0] + gain_row(0), prediction[1] + gain_row(1)];
            published.extend_from_slice(&estimate);
            prediction = [
                hold.state[0] * estimate[0] + hold.state[1] * estimate[1] + hold.input[0] * u[k],
                hold.state[2] * estimate[0] + hold.state[3] * estimate[1] + hold.input[1] * u[k],
            ];
        }
        let estimates = [
            observer.run(SAMPLES, y, Some(&u)).expect("the observer runs").states,
            held.run(SAMPLES, y, &u),
            per_sample.run(SAMPLES, y, &u),
            published,
        ];
        for (sum, e) in sums.iter_mut().zip(&estimates) {
            *sum += norm(&rmse(e, x, 2, 0)) / seeds as f64;
        }
    }
    sums
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(at) = args.iter().position(|a| a == "--write-data") {
        write_data_file(Path::new(args.get(at + 1).map(String::as_str).unwrap_or(".")));
        return;
    }
    let quick = args.iter().any(|a| a == "--quick");
    let seeds = if Length::from_env().is_short() {
        1
    } else if quick {
        5
    } else {
        20
    };
    print_tables(seeds);
}

/// `dir/DATA.csv`: the record of seed 1 with its true states.
fn write_data_file(dir: &Path) {
    let spec = config(true);
    let record = simulate_record(&spec, &input_signal(), SAMPLES, 1).expect("the benchmark plant simulates");
    let data = Data {
        t: (0..SAMPLES).map(|k| k as f64 / 10.0).collect(),
        u: record.inputs,
        y: record.outputs,
        x: record.states,
    };
    std::fs::create_dir_all(dir).expect("the folder can be created");
    let mut file = std::io::BufWriter::new(std::fs::File::create(dir.join("DATA.csv")).expect("DATA.csv"));
    write_data(&mut file, &data, (2, 1, 4)).expect("DATA.csv is written");
    println!("wrote {} (seed 1)", dir.join("DATA.csv").display());
}

/// The benchmark's tables, each row a mean over `seeds` seeds.
fn print_tables(seeds: u64) {
    println!("Meera & Wisse (ACC 2020) benchmark, {seeds} seeds, state RMSE ‖rmse(x)‖ (mean over seeds)\n");
    println!("| observer | stencil | DEM | KF (σ given) | KF (tuned) | DEM / KF | DEM / KF tuned |");
    println!("|---|---|---|---|---|---|---|");
    for known in [true, false] {
        for stencil in [Stencil::Central, Stencil::Backward] {
            let m = evaluate(Setting { known, stencil, ..BASE }, seeds);
            let (kf, tuned, label) = if known {
                (m.kalman, m.kalman_tuned, "known input")
            } else {
                (m.augmented, m.augmented_tuned, "unknown input (KF: augmented)")
            };
            println!(
                "| {label} | {} | {:.5} | {:.5} | {:.5} | {:.3} | {:.3} |",
                mode(stencil),
                m.observer,
                kf,
                tuned,
                m.observer / kf,
                m.observer / tuned
            );
            if !known {
                println!(
                    "|   (input estimate RMSE {:.4}; KF with the input known: {:.5}, tuned {:.5}) | | | | | | |",
                    m.input, m.kalman, m.kalman_tuned
                );
            }
        }
    }
    println!("\nSweep over the smoothness s (p = 6, central; KF tuned = Q scale chosen on a separate seed)\n");
    println!(
        "| s | DEM known | KF | KF tuned | ratio (tuned) | DEM unknown | aug. KF | aug. KF tuned | ratio (tuned) | \
         max Re λ(J), known |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for s in [0.01, 0.05, 0.1, 0.25, 0.5, 1.0] {
        let k = evaluate(Setting { smoothness: s, ..BASE }, seeds);
        let u = evaluate(Setting { smoothness: s, known: false, ..BASE }, seeds);
        println!(
            "| {s} | {:.5} | {:.5} | {:.5} | {:.3} | {:.5} | {:.5} | {:.5} | {:.3} | {:.2e} |",
            k.observer,
            k.kalman,
            k.kalman_tuned,
            k.observer / k.kalman_tuned,
            u.observer,
            u.augmented,
            u.augmented_tuned,
            u.observer / u.augmented_tuned,
            slowest_mode(&spec(Setting { smoothness: s, ..BASE })).unwrap_or(f64::NAN)
        );
    }
    println!("\nSweep over the embedding order p (s = 0.5, central)\n");
    println!("| p | DEM known | DEM / KF tuned | DEM unknown | DEM / aug. KF tuned | max Re λ(J), known |");
    println!("|---|---|---|---|---|---|");
    for p in 1..=6 {
        let k = evaluate(Setting { order: p, ..BASE }, seeds);
        let u = evaluate(Setting { order: p, known: false, ..BASE }, seeds);
        println!(
            "| {p} | {:.5} | {:.3} | {:.5} | {:.3} | {:.2e} |",
            k.observer,
            k.observer / k.kalman_tuned,
            u.observer,
            u.observer / u.augmented_tuned,
            slowest_mode(&spec(Setting { order: p, ..BASE })).unwrap_or(f64::NAN)
        );
    }
    let [dem, held, per_sample, published] = kalman_covariances(seeds);
    println!("\nThe known-input observer against Kalman filters that differ only in Q (s = 0.5, p = 6, central)\n");
    println!("| DEM | KF, Q = ΓΣ_wΓᵀ (hold model) | KF, Q = Σ_w per sample | KF, published covariances |");
    println!("|---|---|---|---|");
    println!("| {dem:.5} | {held:.5} | {per_sample:.5} | {published:.5} |");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example prints every table to its end (short: one seed).
    #[test]
    fn runs_to_its_end() {
        print_tables(1);
    }

    /// `--write-data` writes the header and one line per sample.
    #[test]
    fn writes_the_data_of_seed_1() {
        let dir = activeinf_research::scratch_dir("observer_acc2020");
        write_data_file(&dir);
        let text = std::fs::read_to_string(dir.join("DATA.csv")).expect("DATA.csv is written");
        assert_eq!(text.lines().count(), 1 + SAMPLES);
        std::fs::remove_dir_all(&dir).expect("the scratch folder is removed");
    }
}
