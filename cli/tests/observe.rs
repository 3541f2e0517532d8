//! `activeinf observe`, run as a user would: the benchmark configurations
//! on the benchmark's data, an observer on the data `simulate --write-data`
//! writes, and one case per kind of bad input (exit 2, nothing written).

mod common;

use std::fs;

use activeinf_config::config::Config;
use activeinf_config::data::{write_data, Data};
use activeinf_sim::observer::simulate_record;
use common::{activeinf, assert_usage_error, configs, file_names, json, stderr, Scratch};
use serde_json::Value;

fn norm(v: &Value) -> f64 {
    v.as_array().expect("a list").iter().map(|x| x.as_f64().expect("a number").powi(2)).sum::<f64>().sqrt()
}

/// The benchmark's DATA.csv (seed 7) in `scratch`: the plant of the shipped
/// known-input configuration with the input bump of Meera & Wisse.
fn benchmark_data(scratch: &Scratch) -> String {
    let config = Config::load(Some(&configs().join("observer_acc2020.toml"))).unwrap();
    let spec = config.observer_spec().unwrap();
    let count = 321;
    let u: Vec<f64> = (0..count).map(|k| (-0.25 * (k as f64 * 0.1 - 12.0).powi(2)).exp()).collect();
    let record = simulate_record(&spec, &u, count, 7).unwrap();
    let data = Data {
        t: (0..count).map(|k| k as f64 / 10.0).collect(),
        u: record.inputs,
        y: record.outputs,
        x: record.states,
    };
    let mut text = Vec::new();
    write_data(&mut text, &data, (2, 1, 4)).unwrap();
    scratch.write("DATA.csv", std::str::from_utf8(&text).unwrap())
}

#[test]
fn both_benchmark_observers_run_and_are_scored_against_the_kalman_filters() {
    let scratch = Scratch::new("benchmark");
    let data = benchmark_data(&scratch);
    for (config, unknown) in [("observer_acc2020.toml", false), ("observer_acc2020_unknown.toml", true)] {
        let out = scratch.path(config);
        let config = configs().join(config).display().to_string();
        let o = activeinf(&["observe", &config, "--data", &data, "--out", out.to_str().unwrap(), "--json"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let s = json(&o);
        assert_eq!(s["samples"], 321);
        assert_eq!(s["mode"], "off-line");
        // The update is stable and settles within the 32 s record (time constant −1/λ).
        let slowest = s["slowest_mode"].as_f64().expect("a mode");
        assert!(slowest < -1.0 / 32.0, "{slowest}");
        assert_eq!(s["input"], if unknown { "unknown" } else { "known" });
        // The static inversion x = C⁺y alone has an error of about σ_z / 0.25 ≈ 0.07 per state;
        // every estimator here uses the dynamics too and must do no worse than twice that.
        for key in ["rmse_x", "kalman_rmse_x", "kalman_tuned_rmse_x"] {
            let e = norm(&s[key]);
            assert!(e.is_finite() && e < 0.2, "{key} = {e}");
        }
        if unknown {
            assert!(norm(&s["rmse_v"]) < 0.3, "{s}");
            assert!(norm(&s["augmented_kalman_rmse_x"]) < 0.3, "{s}");
        } else {
            assert_eq!(s["rmse_v"], Value::Null);
        }
        assert_eq!(file_names(&out), ["estimates.csv", "summary.json"]);
        let estimates = fs::read_to_string(out.join("estimates.csv")).unwrap();
        let header = if unknown { "t,x_0,x_1,v_0" } else { "t,x_0,x_1" };
        assert_eq!(estimates.lines().next(), Some(header));
        assert_eq!(estimates.lines().count(), 322);
        let written: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(written, s);
    }
}

/// How fast the run-time observer of `config` forgets, measured on the
/// observer itself rather than on its generator's eigenvalues: it reads a
/// step in every output for 50 samples and then zeros (and a zero input),
/// so that ỹ is zero and its state relaxes by the update of one sample,
/// towards a fixed point (not quite 0 for an unknown input). The changes
/// `|x̂_k − x̂_(k−1)|` then shrink by the spectral radius per sample. The
/// slowest modes are complex and, for the unknown input, two of nearly the
/// same magnitude beat with a period of about 1 800 samples, so the local
/// rate wanders (0.9882–0.9902 there); the radius is read from the energy
/// of the changes in two blocks of 300 samples, 1 500 samples apart, which
/// gives 3.4·10⁻⁵ (known input) and 1.3·10⁻⁴ (unknown) off the eigenvalue
/// analysis.
fn measured_radius_per_sample(config: &str) -> f64 {
    let config = Config::load(Some(&configs().join(config))).unwrap();
    let spec = config.observer_spec().unwrap();
    let observer = activeinf_sim::observer::RuntimeObserver::new(&spec).unwrap();
    let (count, q, l, n) = (2501, observer.outputs(), observer.inputs(), observer.states());
    let y: Vec<f64> = (0..count * q).map(|i| if i < 50 * q { 1.0 } else { 0.0 }).collect();
    let u = vec![0.0; count * l];
    let estimates = observer.run(count, &y, observer.known_input().then_some(&u[..])).unwrap();
    let x = |k: usize| &estimates.states[k * n..(k + 1) * n];
    let change = |k: usize| x(k).iter().zip(x(k - 1)).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    let energy = |start: usize| (start..start + 300).map(|k| change(k).powi(2)).sum::<f64>();
    // The energy of the changes falls by ρ² per sample, over 1 500 samples.
    (energy(2200) / energy(700)).powf(1.0 / 3000.0)
}

/// `activeinf stability` on an observer configuration: the spectral radius
/// of one sample, within 5·10⁻⁴ (5 % of 1 − ρ) of how fast the run-time
/// observer actually relaxes, stable with the exact
/// flow and unstable with Euler at the benchmark's precisions (where
/// `observe` then stops with exit 1).
#[test]
fn stability_of_the_observers() {
    let scratch = Scratch::new("stability");
    for config in ["observer_acc2020.toml", "observer_acc2020_unknown.toml"] {
        let path = configs().join(config).display().to_string();
        let s = json(&activeinf(&["stability", &path, "--json"]));
        assert_eq!(s["role"], "observer");
        let radius = s["spectral_radius"].as_f64().unwrap();
        let measured = measured_radius_per_sample(config);
        assert!(
            (radius - measured).abs() < 5e-4,
            "{config}: reported ρ = {radius}, the observer relaxes by {measured}"
        );
        assert_eq!(s["stable"], true);
    }
    let text = fs::read_to_string(configs().join("observer_acc2020.toml")).unwrap();
    let euler = scratch.write("euler.toml", &text.replace("integrator = \"exponential\"", "integrator = \"euler\""));
    let s = json(&activeinf(&["stability", &euler, "--json"]));
    assert_eq!(s["stable"], false, "{s}");
    let data = benchmark_data(&scratch);
    let o = activeinf(&["observe", &euler, "--data", &data]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("diverged at sample"), "{}", stderr(&o));
}

/// Table 5.1's closed loop with the zero-order-hold plant, its DATA.csv, and
/// observers of the same plant reading it: the on-line (backward) and
/// off-line (central) observers, known and unknown input. The input is the
/// agent's action, driven by noisy samples every millisecond: its finite
/// differences are noise, so the known input is embedded at order 0.
#[test]
fn observers_run_on_the_data_simulate_writes() {
    let scratch = Scratch::new("simulated");
    let data = simulated_data(&scratch, 2.0);
    let text = fs::read_to_string(&data).unwrap();
    assert_eq!(text.lines().next(), Some("t,u_0,y_0,x_0"));
    assert_eq!(text.lines().count(), 2002);
    for (stencil, input) in [("backward", "known"), ("central", "known"), ("central", "unknown")] {
        let prior = if input == "unknown" { "[input_prior]\nmean = [0]\nsigma = [10]\n" } else { "" };
        let observer = scratch.write(
            &format!("{stencil}-{input}.toml"),
            &format!(
                "role = \"observer\"\ninput = \"{input}\"\ninput_order = 0\nstencil = \"{stencil}\"\n\
                 accuracy = 2\nembedding_order = 2\n[learning_rate]\nperception = 1\n{prior}"
            ),
        );
        let o = activeinf(&["observe", &observer, "--data", &data, "--json"]);
        assert_eq!(o.status.code(), Some(0), "{stencil} {input}: {}", stderr(&o));
        let s = json(&o);
        assert_eq!(s["causal"], stencil == "backward");
        // σ_z = 0.05 on a direct measurement of the state: the estimate is within it.
        let e = norm(&s["rmse_x"]);
        assert!(e.is_finite() && e < 0.05, "{stencil} {input}: {e}");
        assert!(norm(&s["kalman_rmse_x"]) < 0.05);
    }
}

/// The `DATA.csv` that `simulate --write-data` writes for the default
/// controller over `duration` seconds, its plant advanced by the exact
/// zero-order hold (as an observer's model is).
fn simulated_data(scratch: &Scratch, duration: f64) -> String {
    let controller = scratch.write("controller.toml", &format!("plant_integration = \"zoh\"\nduration = {duration}\n"));
    let sim = scratch.path("sim");
    let o = activeinf(&["simulate", &controller, "--out", sim.to_str().unwrap(), "--write-data", "--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    sim.join("DATA.csv").display().to_string()
}

/// An input prior so wide (σ_v = 1e200) that the augmented Kalman filter
/// cannot be designed in f64: the observer's results are kept and written,
/// that baseline is reported unavailable.
#[test]
fn an_undesignable_baseline_filter_is_reported_not_fatal() {
    let scratch = Scratch::new("baseline");
    let data = simulated_data(&scratch, 0.3);
    let observer = scratch.write(
        "wide.toml",
        "role = \"observer\"\ninput = \"unknown\"\nembedding_order = 2\n[input_prior]\nmean = [0]\nsigma = [1e200]\n",
    );
    let out = scratch.path("out");
    let o = activeinf(&["observe", &observer, "--data", &data, "--out", out.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = json(&o);
    assert!(norm(&s["rmse_x"]).is_finite(), "{s}");
    assert!(norm(&s["kalman_rmse_x"]).is_finite(), "{s}");
    assert!(s["augmented_kalman_rmse_x"].is_null() && s["augmented_kalman_tuned_rmse_x"].is_null(), "{s}");
    let reason = s["augmented_kalman_unavailable"].as_str().unwrap_or_default();
    assert!(reason.starts_with("the augmented Kalman filter cannot be designed"), "{s}");
    assert!(out.join("estimates.csv").exists() && out.join("summary.json").exists());
    let o = activeinf(&["observe", &observer, "--data", &data]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("augmented KF:  unavailable: the augmented Kalman filter"));
}

/// An empty `y_…` field is a missing sample: the observer holds its estimate
/// over it and counts it; an empty `u_…` field and a written `nan` are errors.
#[test]
fn an_empty_output_field_is_a_missing_sample() {
    let scratch = Scratch::new("missing");
    let full_data = simulated_data(&scratch, 0.3);
    let text = fs::read_to_string(&full_data).unwrap();
    assert_eq!(text.lines().next(), Some("t,u_0,y_0,x_0"));
    // Blank field `field` of data lines 100 and 200 (file lines 101 and 201).
    let blank = |field: usize, with: &str| -> String {
        let lines = text.lines().enumerate().map(|(i, line)| {
            let mut fields: Vec<&str> = line.split(',').collect();
            if i == 100 || i == 200 {
                fields[field] = with;
            }
            fields.join(",") + "\n"
        });
        lines.collect()
    };
    let observer = scratch.write("observer.toml", "role = \"observer\"\nembedding_order = 2\n");
    let data = scratch.write("gaps.csv", &blank(2, ""));
    let o = activeinf(&["observe", &observer, "--data", &data, "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = json(&o);
    assert_eq!(s["missing_samples"], 2, "{s}");
    // Two of 301 samples missing barely change the errors of the full record.
    let full = json(&activeinf(&["observe", &observer, "--data", &full_data, "--json"]));
    assert_eq!(full["missing_samples"], 0);
    for key in ["rmse_x", "kalman_rmse_x"] {
        let (gaps, all) = (norm(&s[key]), norm(&full[key]));
        assert!(gaps.is_finite() && (gaps - all).abs() < 0.01 * all, "{key}: {gaps} with gaps, {all} without");
    }
    let nan = scratch.write("nan.csv", &blank(2, "nan"));
    assert_usage_error(
        &["observe", &observer, "--data", &nan],
        &[&format!("{nan}:101: column `y_0`: \"nan\" is not finite")],
    );
    let no_u = scratch.write("no-u.csv", &blank(1, ""));
    assert_usage_error(
        &["observe", &observer, "--data", &no_u],
        &[&format!("{no_u}:101: column `u_0`: expected a number")],
    );
    // estimate-noise takes residuals of every sample: an empty field is an error there.
    assert_usage_error(
        &["estimate-noise", "--config", &observer, "--data", &data],
        &[&format!("{data}:101: column `y_0`: expected a number")],
    );
}

/// Every bad input: exit 2, one line naming the file and line (or key), no
/// output folder.
#[test]
fn bad_inputs_are_usage_errors_and_write_nothing() {
    let scratch = Scratch::new("bad");
    let config = scratch.write(
        "observer.toml",
        "role = \"observer\"\nsample_time = 0.1\n[plant]\nA = [[-1]]\nB = [[1]]\nC = [[1], [2]]\n\
         [observation_noise]\nsigma = [0.05, 0.05]\n",
    );
    let good = "t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,2,3\n0.2,1,2,3\n";
    let data_cases = [
        ("missing.csv", "t,u_0,y_0\n0,1,2\n0.1,1,2\n", ":1: missing column 'y_1'"),
        ("no-input.csv", "t,y_0,y_1\n0,2,3\n0.1,2,3\n", ":1: missing column 'u_0'"),
        (
            "extra.csv",
            "t,u_0,y_0,y_1,y_2\n0,1,2,3,4\n",
            ":1: column 'y_2', but the configuration's model has 2 outputs",
        ),
        ("fields.csv", "t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,2\n", ":3: expected 4 fields (t, u_0, y_0, y_1), found 3"),
        ("nan.csv", "t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,nan,3\n", ":3: column `y_0`: \"nan\" is not finite"),
        ("text.csv", "t,u_0,y_0,y_1\n0,1,2,3\n0.1,one,2,3\n", ":3: column `u_0`: expected a number, found \"one\""),
        ("unsorted.csv", "t,u_0,y_0,y_1\n0.1,1,2,3\n0,1,2,3\n", ":3: column 't': 0 does not come after 0.1"),
        ("step.csv", "t,u_0,y_0,y_1\n0,1,2,3\n0.01,1,2,3\n", ":3: column 't': 0.01 s is not 0.1 s"),
        ("uneven.csv", "t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,2,3\n0.3,1,2,3\n", ":4: column 't': 0.3 s is not 0.2"),
    ];
    for (name, text, needle) in data_cases {
        let data = scratch.write(name, text);
        let out = scratch.path(&format!("out-{name}"));
        let expected = format!("{data}{needle}");
        assert_usage_error(
            &["observe", &config, "--data", &data, "--out", out.to_str().unwrap()],
            &[expected.as_str()],
        );
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
    let good = scratch.write("good.csv", good);
    let config_cases = [
        ("controller.toml", "sample_time = 0.1\n", "key 'role'"),
        ("role.toml", "role = \"observr\"\n", ":1: key 'role': unknown role `observr`"),
        ("input.toml", "role = \"observer\"\ninput = \"measured\"\n", ":2: key 'input': unknown input kind"),
        (
            "prior.toml",
            "role = \"observer\"\ninput = \"unknown\"\nsample_time = 0.1\n",
            "key 'input_prior': an observer with `input: unknown` needs a prior",
        ),
        (
            "prior-sigma.toml",
            "role = \"observer\"\ninput = \"unknown\"\nsample_time = 0.1\n[input_prior]\nmean = [0]\nsigma = [0]\n",
            ":6: key 'input_prior.sigma[0]': σ (a standard deviation) must be positive",
        ),
        (
            "known-prior.toml",
            "role = \"observer\"\nsample_time = 0.1\n[input_prior]\nmean = [0]\nsigma = [1]\n",
            "key 'input_prior': `input_prior` does not apply to a known input",
        ),
        ("order.toml", "role = \"observer\"\ninput_order = 13\n", ":2: key 'input_order': input order 13 exceeds"),
        (
            "order-above-p.toml",
            "role = \"observer\"\nembedding_order = 3\ninput_order = 9\n",
            ":3: key 'input_order': input order 9 exceeds the embedding order 3",
        ),
        ("typo.toml", "role = \"observer\"\ninput_ordr = 2\n", "(did you mean 'input_order'?)"),
        (
            "feedthrough.toml",
            "role = \"observer\"\n[plant]\nD = [[1]]\n",
            ":3: key 'plant.D': `plant.D` does not apply to an observer: an observer of a plant with feedthrough",
        ),
        (
            "estimator.toml",
            "role = \"observer\"\n[observation_noise]\nagent_precision = \"estimator\"\n",
            ":3: key 'observation_noise.agent_precision': `observation_noise.agent_precision` does not apply to an observer",
        ),
        ("seed.toml", "role = \"observer\"\n[process_noise]\nseed = 3\n", ":3: key 'process_noise.seed': `process_noise.seed` does not apply to an observer (role = \"observer\", run on recorded data): the data carry their own noise; the seed of the Kalman filters' tuning record is `tuning_seed`"),
        ("zoh.toml", "role = \"observer\"\nplant_integration = \"zoh\"\n", ":2: key 'plant_integration': `plant_integration` does not apply to an observer"),
        ("duration.toml", "role = \"observer\"\nduration = 3\n", ":2: key 'duration': `duration` does not apply to an observer (role = \"observer\", run on recorded data): the record's length is that of DATA.csv"),
        ("set-point.toml", "role = \"observer\"\nset_point = [1]\n", ":2: key 'set_point': `set_point` does not apply to an observer"),
        ("x0.toml", "role = \"observer\"\ninitial_state = [1]\n", ":2: key 'initial_state': `initial_state` does not apply"),
        ("bound.toml", "role = \"observer\"\ndivergence_bound = 10\n", ":2: key 'divergence_bound': `divergence_bound` does not apply"),
    ];
    for (name, text, needle) in config_cases {
        let path = scratch.write(name, text);
        let out = scratch.path(&format!("out-{name}"));
        assert_usage_error(&["observe", &path, "--data", &good, "--out", out.to_str().unwrap()], &[needle]);
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
    // A controller's configuration with an observer key is refused by simulate.
    let stray = scratch.write("stray.toml", "input_order = 2\n");
    assert_usage_error(&["simulate", &stray], &["key 'input_order'", "does not apply to a controller"]);
    let observer = scratch.write("observer-only.toml", "role = \"observer\"\n");
    assert_usage_error(&["simulate", &observer], &["key 'role'", "activeinf observe"]);
    // The sample time of the data must be the configuration's (table 5.1's 1 ms here).
    let default_h = scratch.write("default-h.toml", "role = \"observer\"\n");
    let data = scratch.write("h.csv", "t,u_0,y_0\n0,1,2\n0.1,1,2\n");
    assert_usage_error(&["observe", &default_h, "--data", &data], &["h.csv:3: column 't': 0.1 s is not 0.001 s"]);
    // One data file with a bad time step: observe and both modes of estimate-noise refuse it with one sentence.
    let step = scratch.write("step.csv", "t,u_0,y_0,x_0\n0,1,2,1\n0.001,1,2,1\n0.003,1,2,1\n");
    let sentence = format!(
        "error: {step}:4: column 't': 0.003 s is not 0.002 s, sample 2 at the sample time 0.001 s (step 0.002 s from \
         the previous line); expected uniform samples every sample time\n"
    );
    for args in [
        vec!["observe", &default_h, "--data", &step],
        vec!["estimate-noise", "--config", &default_h, "--data", &step],
        vec!["estimate-noise", &step, "--sample-time", "0.001"],
    ] {
        let o = activeinf(&args);
        assert_eq!((o.status.code(), stderr(&o)), (Some(2), sentence.clone()), "{args:?}");
    }
    // --write-data needs --out.
    let o = activeinf(&["simulate", "--write-data"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
