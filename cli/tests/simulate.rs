//! `activeinf simulate`, run as a user would: the thesis's scenarios, the
//! files it writes, and one case per kind of bad input.

mod common;

use std::fs;
use std::path::Path;

use common::{
    activeinf, assert_usage_error, configs, file_names, json, json_ignoring_status, png_expected, stderr,
    success_stdout, Scratch,
};
use serde_json::Value;

fn final_x(summary: &Value) -> f64 {
    summary["final"]["x"][0].as_f64().expect("final x")
}

#[test]
fn default_run_is_table_5_1_and_tracks_the_set_point() {
    let o = activeinf(&["simulate", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Not a terminal: no progress bar, and nothing else to say.
    assert_eq!(stderr(&o), "");
    let s = json(&o);
    assert_eq!(s["diverged"], Value::Bool(false));
    assert_eq!(s["diverged_at_step"], Value::Null);
    assert_eq!(s["steps"], 5001);
    assert_eq!(s["scenario"], 0);
    assert_eq!(s["embedding_order"], 3);
    assert!((final_x(&s) - 2.0).abs() < 0.2, "{s}");
    assert_eq!(s["final"]["mu"].as_array().unwrap().len(), 4, "one list per order 0..=3");
    assert_eq!(s["final"]["u"][0].as_array().unwrap().len(), 1, "l = 1 value per order");
    assert!(s["rmse_x"][0].as_f64().unwrap() < 0.5);
    assert!(s["mse_mu_x"][0].as_f64().unwrap().is_finite());
}

#[test]
fn human_summary_names_the_run() {
    let text = success_stdout(&activeinf(&["simulate"]));
    for needle in ["scenario:", "p = 3", "steps:         5001", "RMSE x:", "MSE μ − x:", "final x:", "run time:"] {
        assert!(text.contains(needle), "{needle} missing from:\n{text}");
    }
}

#[test]
fn embedding_order_four_diverges_on_line() {
    let o = activeinf(&["simulate", "--embedding-order", "4", "--json"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.starts_with("diverged at step "), "{err}");
    assert!(err.contains(" s): "), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    let s = json_ignoring_status(&o);
    assert_eq!(s["diverged"], Value::Bool(true));
    let step = s["diverged_at_step"].as_u64().expect("a step");
    assert!(err.starts_with(&format!("diverged at step {step} ")), "{err}");
    assert!(s["steps"].as_u64().unwrap() < 5001);
}

#[test]
fn every_example_config_runs() {
    let expected = [
        ("table5_1.toml", 0, 3, 0, 5001, 2.0),
        ("table5_2_sigma.toml", 0, 3, 0, 5001, 2.0),
        ("table5_2_sigma_rates.toml", 0, 3, 0, 5001, 2.0),
        ("table5_2_smoothness.toml", 0, 3, 0, 5001, 2.0),
        ("table5_2_smoothness_rates.toml", 0, 3, 0, 5001, 2.0),
        ("table5_3_gp1.toml", 1, 5, 0, 5001, 2.0),
        ("table5_3_gp2.toml", 2, 5, 0, 5001, 2.0),
        ("table5_3_gp3.toml", 3, 5, 0, 5001, 2.0),
        ("online_p4.toml", 0, 4, 3, 5001, 2.0),
        ("stable-p5.toml", 0, 5, 0, 5001, 2.0),
        ("stable-p6.toml", 0, 6, 0, 5001, 2.0),
        ("stable-p8.toml", 0, 8, 0, 5001, 2.0),
        ("estimator-precision.toml", 0, 3, 0, 5001, 2.0),
        ("double_integrator.toml", 0, 3, 0, 10001, 1.0),
        ("dc_motor_position.toml", 0, 3, 0, 10001, 1.0),
        ("dc_motor_position_full.toml", 0, 3, 0, 10001, 1.0),
        ("dc_motor_speed.toml", 0, 2, 0, 5001, 100.0),
        // Runs 10 s and lowers its set point to 1 at 5 s.
        ("table5_1_limits.toml", 0, 3, 0, 10001, 1.0),
    ];
    // Observer configurations (`role = "observer"`) are run by tests/observe.rs.
    let found: Vec<String> =
        file_names(&configs()).into_iter().filter(|n| n.ends_with(".toml") && !n.starts_with("observer_")).collect();
    let mut names: Vec<String> = expected.iter().map(|e| e.0.to_string()).collect();
    names.sort();
    assert_eq!(found, names, "every example is listed here");
    for (name, gp, p, status, steps, target) in expected {
        let path = configs().join(name);
        let o = activeinf(&["simulate", path.to_str().unwrap(), "--no-plots", "--json"]);
        assert_eq!(o.status.code(), Some(status), "{name}: {}", stderr(&o));
        let s = json_ignoring_status(&o);
        assert_eq!(s["scenario"], gp, "{name}");
        assert_eq!(s["embedding_order"], p, "{name}");
        if status == 0 {
            assert_eq!(s["diverged"], Value::Bool(false), "{name}");
            assert_eq!(s["steps"], steps, "{name}");
            assert_tracks(name, &s, target);
        }
    }
}

/// A settled run tracks its final set point `target`: its RMSE over the
/// settled time is below half the set point (a loop that stays where it
/// starts has an RMSE of about the set point), and the last sample lies
/// within three RMSEs of the set point (over the shipped configurations the
/// last sample's error is at most 1.7 RMSEs), so a run that drifts off at
/// its end fails on the scale of its own tracking error.
fn assert_tracks(name: &str, summary: &Value, target: f64) {
    let rmse = summary["rmse_x"][0].as_f64().expect("an RMSE of x₀");
    assert!(rmse < 0.5 * target.abs(), "{name}: RMSE {rmse} for set point {target}");
    let error = (final_x(summary) - target).abs();
    assert!(error < 3.0 * rmse, "{name}: the last x is {error} from {target}, RMSE {rmse}");
}

#[test]
fn the_defaults_file_is_the_default_run() {
    let path = configs().join("table5_1.toml");
    let from_file = activeinf(&["simulate", path.to_str().unwrap(), "--json"]);
    let default = activeinf(&["simulate", "--json"]);
    assert_eq!(json(&from_file)["final"], json(&default)["final"]);
}

fn csv_header(path: &Path) -> (Vec<String>, usize) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    (header, lines.count())
}

#[test]
fn out_writes_the_documented_csv_and_the_summary() {
    let scratch = Scratch::new("out");
    let dir = scratch.path("run");
    let o = activeinf(&["simulate", "--out", dir.to_str().unwrap(), "--no-plots", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (header, rows) = csv_header(&dir.join("trajectory.csv"));
    let expected =
        "t,x_0,mu_0_0,mu_1_0,mu_2_0,mu_3_0,u_0_0,u_1_0,u_2_0,u_3_0,y_0_0,y_1_0,y_2_0,y_3_0,w_0,z_0,free_energy";
    assert_eq!(header.join(","), expected);
    assert_eq!(rows, 5001, "one row per sample");
    let text = fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
    assert_eq!(last[0], "5", "t is k·h, correctly rounded");
    assert_eq!(last.len(), header.len());
    assert!(text.lines().nth(2).unwrap().starts_with("0.001,"));
    let summary: Value = serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, json(&o), "summary.json is what --json prints");
    assert_eq!(file_names(&dir), ["summary.json", "trajectory.csv"], "no plots, no temporary files");
}

#[test]
fn generalised_scenarios_have_generalised_state_and_noise_columns() {
    let scratch = Scratch::new("gp3");
    let dir = scratch.path("run");
    let config = configs().join("table5_3_gp3.toml");
    let o = activeinf(&["simulate", config.to_str().unwrap(), "--out", dir.to_str().unwrap(), "--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (header, rows) = csv_header(&dir.join("trajectory.csv"));
    assert_eq!(rows, 5001);
    let mut expected = vec!["t".to_string()];
    for name in ["x", "mu", "u", "y", "w", "z"] {
        expected.extend((0..=5).map(|d| format!("{name}_{d}_0")));
    }
    expected.push("free_energy".into());
    assert_eq!(header, expected);
}

#[test]
fn out_draws_the_figures() {
    let scratch = Scratch::new("plots");
    let dir = scratch.path("run");
    let o = activeinf(&["simulate", "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let png = png_expected("out_draws_the_figures", &stderr(&o));
    for stem in ["simulation", "generalised_output", "noise"] {
        let svg = fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{stem}.svg");
        if png {
            let bytes = fs::read(dir.join(format!("{stem}.png"))).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{stem}.png");
        }
    }
    let leftovers: Vec<String> = file_names(&dir).into_iter().filter(|n| n.starts_with('.')).collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_diverged_run_still_writes_its_outputs() {
    let scratch = Scratch::new("diverged");
    let dir = scratch.path("run");
    let config = configs().join("online_p4.toml");
    let o = activeinf(&["simulate", config.to_str().unwrap(), "--out", dir.to_str().unwrap(), "--no-plots"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let summary: Value = serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["diverged"], Value::Bool(true));
    let (_, rows) = csv_header(&dir.join("trajectory.csv"));
    assert_eq!(rows as u64, summary["steps"].as_u64().unwrap());
}

#[test]
fn flags_override_the_configuration() {
    let o =
        activeinf(&["simulate", "--json", "--perception-rate", "1/5", "--action-rate", "0.1", "--settling-time", "5"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let with_flags = json(&o);
    let default = json(&activeinf(&["simulate", "--json"]));
    assert_eq!(with_flags["final"], default["final"], "1/5 is exactly 0.2");
    assert_eq!(with_flags["settling_time"], 5.0);
    let last_sample_only = (final_x(&default) - 2.0).abs();
    assert!((with_flags["rmse_x"][0].as_f64().unwrap() - last_sample_only).abs() < 1e-12);
    let o = activeinf(&["simulate", "--json", "--action-rate", "0"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(final_x(&json(&o)).abs() < 0.5, "no action, no tracking");
}

#[test]
fn numbers_are_read_exactly() {
    let scratch = Scratch::new("exact");
    // 0.3 / 0.1 is 2.9999999999999996 in floats; exactly it is 3: 4 samples.
    let config = scratch.write("c.toml", "sample_time = 0.1\nduration = 0.3\nsettling_time = 0\n");
    let o = activeinf(&["simulate", &config, "--json", "--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(json(&o)["steps"], 4);
    let config = scratch.write("d.toml", "sample_time = \"1/3\"\nduration = 1\nsettling_time = 0\n");
    let o = activeinf(&["simulate", &config, "--json"]);
    assert_eq!(json(&o)["steps"], 4);
}

#[test]
fn noise_can_come_from_csv_files() {
    let scratch = Scratch::new("csv");
    let zeros = "w\n".to_string() + &"0\n".repeat(5001);
    let w = scratch.write("w.csv", &zeros);
    let z = scratch.write("z.csv", &zeros);
    let o = activeinf(&["simulate", "--json", "--process-noise", &w, "--observation-noise", &z]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let quiet = json(&o);
    assert_ne!(quiet["final"], json(&activeinf(&["simulate", "--json"]))["final"]);
    // The same through the configuration file, relative to its folder.
    let config = scratch.write("c.toml", "[process_noise]\nfile = \"w.csv\"\n[observation_noise]\nfile = \"z.csv\"\n");
    let o = activeinf(&["simulate", &config, "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(json(&o)["final"], quiet["final"]);
}

/// Runs a bad input with `--out` and checks that it is a usage error and
/// that no output folder or file appeared.
fn refuses(scratch: &Scratch, args: &[&str], needles: &[&str]) {
    let out = scratch.path("never");
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap(), "--json"]);
    assert_usage_error(&all, needles);
    assert!(!out.exists(), "{args:?}: {} was created", out.display());
}

#[test]
fn malformed_toml_names_the_file_and_line() {
    let scratch = Scratch::new("malformed");
    let config = scratch.write("c.toml", "# comment\nscenario = 0\nduration = = 5\n");
    refuses(&scratch, &[&config], &[&format!("{config}:3: invalid TOML")]);
}

#[test]
fn unknown_keys_are_named_with_a_suggestion() {
    let scratch = Scratch::new("unknown");
    let config = scratch.write("c.toml", "scenario = 0\n\n[plant]\nA = [[-1]]\nc = [[1]]\n");
    refuses(&scratch, &[&config], &[&format!("{config}:5: key 'plant.c': unknown key"), "did you mean 'plant.C'?"]);
    let config = scratch.write("d.toml", "embeding_order = 3\n");
    refuses(&scratch, &[&config], &[&format!("{config}:1: key 'embeding_order'"), "did you mean 'embedding_order'?"]);
    let config = scratch.write("e.toml", "alpha_mu = 0.2\n");
    refuses(&scratch, &[&config], &["did you mean 'learning_rate.perception'?"]);
}

#[test]
fn wrong_matrix_shapes_are_refused() {
    let scratch = Scratch::new("shape");
    let config = scratch.write("c.toml", "[plant]\nA = [[-1, 0]]\n");
    refuses(&scratch, &[&config], &[&format!("{config}:2: key 'plant.A'"), "square"]);
    let config = scratch.write("d.toml", "[plant]\nA = [[-1, 0], [0, -1]]\nB = [[1], [1]]\nC = [[1]]\n");
    refuses(&scratch, &[&config], &[&format!("{config}:4: key 'plant.C'"), "expected 2"]);
    let config = scratch.write("e.toml", "[plant]\nA = [[-1, 0],\n     [0]]\n");
    refuses(&scratch, &[&config], &[&format!("{config}:3: key 'plant.A'"), "row 2 has 1 entry but row 1 has 2"]);
    let config = scratch.write("f.toml", "[plant]\nA = [[0]]\n");
    refuses(&scratch, &[&config], &["key 'plant.A'", "singular"]);
}

#[test]
fn non_positive_times_and_noise_parameters_are_refused() {
    let scratch = Scratch::new("positive");
    for (text, key, line) in [
        ("sample_time = 0\n", "sample_time", 1),
        ("sample_time = -0.001\n", "sample_time", 1),
        ("\nduration = 0\n", "duration", 2),
        ("[process_noise]\nsigma = [0]\n", "process_noise.sigma", 2),
        ("[observation_noise]\nsmoothness = -0.1\n", "observation_noise.smoothness", 2),
    ] {
        let config = scratch.write("c.toml", text);
        refuses(&scratch, &[&config], &[&format!("{config}:{line}: key '{key}'"), "must be positive"]);
    }
}

#[test]
fn missing_files_are_refused() {
    let scratch = Scratch::new("missing");
    let missing = scratch.path("nothing.toml");
    refuses(&scratch, &[missing.to_str().unwrap()], &[&format!("{}: cannot read the file", missing.display())]);
    let csv = scratch.path("nothing.csv");
    refuses(
        &scratch,
        &["--process-noise", csv.to_str().unwrap()],
        &["--process-noise: ", &format!("{}: cannot read the file", csv.display())],
    );
    let config = scratch.write("c.toml", "[observation_noise]\nfile = \"gone.csv\"\n");
    refuses(&scratch, &[&config], &[&format!("{config}:2: key 'observation_noise.file'"), "gone.csv: cannot read"]);
}

#[test]
fn bad_csv_names_the_file_and_line() {
    let scratch = Scratch::new("badcsv");
    let w = scratch.write("w.csv", "w\n0.1\n0.2\nabc\n");
    refuses(&scratch, &["--process-noise", &w], &[&format!("{w}:4: column `w`: expected a number, found \"abc\"")]);
    let w = scratch.write("short.csv", "0.1\n0.2\n");
    refuses(&scratch, &["--process-noise", &w], &["found 2 data rows, need 5001"]);
    let w = scratch.write("wide.csv", "a,b\n0.1,0.2\n");
    refuses(&scratch, &["--process-noise", &w], &[&format!("{w}: found 2 columns, need 1 (one per channel)")]);
    let w = scratch.write("nan.csv", "0.1\nNaN\n");
    refuses(&scratch, &["--process-noise", &w], &[&format!("{w}:2: column `1`: \"NaN\" is not finite")]);
}

#[test]
fn other_bad_values_are_refused() {
    let scratch = Scratch::new("values");
    for (text, needles) in [
        ("scenario = 4\n", &["key 'scenario'", "not a scenario"][..]),
        ("stencil = \"central\"\n", &["key 'stencil'", "scenario 1"]),
        ("stencil = \"sideways\"\n", &["key 'stencil'", "unknown stencil `sideways`; expected `backward`"]),
        ("embedding_order = 13\n", &["key 'embedding_order'", "exceeds"]),
        ("accuracy = 0\n", &["key 'accuracy'"]),
        ("set_point = [2, 3]\n", &["key 'set_point'", "expected 1"]),
        ("sample_time = \"fast\"\n", &["key 'sample_time'", "not a number"]),
        ("sample_time = inf\n", &["key 'sample_time'", "not a finite number"]),
        ("[process_noise]\nseed = 4\nfile = \"w.csv\"\n", &["key 'process_noise.file'", "not both"]),
        ("duration = 1e9\n", &["key 'duration'", "GiB"]),
        ("plant = 3\n", &["key 'plant'", "expected a table"]),
    ] {
        let config = scratch.write("c.toml", text);
        refuses(&scratch, &[&config], needles);
    }
    refuses(&scratch, &["--perception-rate", "-1"], &["--perception-rate", "must not be negative"]);
    refuses(&scratch, &["--settling-time", "x"], &["--settling-time", "not a number"]);
}

#[test]
fn the_markov_forward_model_is_simulated_from_the_configuration() {
    let scratch = Scratch::new("markov");
    // On table 5.1's plant the loop with the Markov G̃ is unstable (see the stability
    // analysis): the run stops as diverged, with its summary.
    let markov = scratch.write("markov.toml", "forward_model = \"markov\"\n");
    let o = activeinf(&["simulate", "--json", &markov]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let summary = json_ignoring_status(&o);
    assert_eq!(summary["diverged"], Value::Bool(true));
    assert_eq!(summary["embedding_order"], 3);
    // A double integrator runs with it and a prior of its own; with the
    // thesis's prior it is refused at A, with the fix named.
    let plant = "forward_model = \"markov\"\nset_point = [1, 0]\n[plant]\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\n\
                 C = [[1, 0]]\n[process_noise]\nsigma = [0.05, 0.05]\n";
    // (the rates of examples/configs/double_integrator.toml: table 5.1's diverge).
    let rates = "[learning_rate]\nperception = 0.01\naction = 1000\n";
    let integrator = scratch.write("integrator.toml", &format!("prior_dynamics = [[0, 1], [-4, -4]]\n{plant}{rates}"));
    let o = activeinf(&["simulate", "--json", &integrator]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(json(&o)["dimensions"]["states"], 2);
    let thesis_prior = scratch.write("thesis_prior.toml", plant);
    let needles =
        ["thesis_prior.toml:4: key 'plant.A': A is singular", "`prior_dynamics = [[..]]`", "examples/position.rs"];
    assert_usage_error(&["simulate", "--json", &thesis_prior], &needles);
}

#[test]
fn sample_faults_are_counted_and_compared_with_the_clean_run() {
    let clean = json(&activeinf(&["simulate", "--json"]));
    assert_eq!((&clean["missing_samples"], &clean["rmse_x_without_faults"]), (&Value::Null, &Value::Null));
    let o = activeinf(&["simulate", "--json", "--drop-rate", "0.1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let dropped = json(&o);
    let missing = dropped["missing_samples"].as_u64().expect("a count");
    // Binomial(5001, 0.1): 500 ± 21.
    assert!((400..600).contains(&missing), "{missing} samples missing");
    assert_eq!(dropped["rmse_x_without_faults"], clean["rmse_x"], "the clean run is the default run");
    assert_eq!(dropped["agent_fault"], Value::Null);
    assert_eq!(json(&activeinf(&["simulate", "--json", "--drop-rate", "0.1"])), dropped, "the drops are seeded");

    let scratch = Scratch::new("faults");
    let config = scratch.write(
        "c.toml",
        "[faults]\nseed = 5\nbursts = [{ start = 2, length = 50 }, { start = 4, length = 3 }]\n\
         outliers = [{ time = 3, value = 1e300 }]\n",
    );
    let s = json(&activeinf(&["simulate", "--json", &config]));
    assert_eq!(s["missing_samples"], 54, "53 NaN samples and an outlier beyond the agent's bound");
    let text = success_stdout(&activeinf(&["simulate", &config]));
    for needle in ["missing:       54 sample(s)", "RMSE x clean:"] {
        assert!(text.contains(needle), "{needle} missing from:\n{text}");
    }
}

#[test]
fn bad_fault_settings_are_refused() {
    let scratch = Scratch::new("bad_faults");
    refuses(&scratch, &["--drop-rate", "1.5"], &["--drop-rate: a rate is a probability in [0, 1], got 1.5"]);
    refuses(&scratch, &["--drop-rate", "x"], &["--drop-rate"]);
    let cases = [
        ("[faults]\ndrop_rate = -0.1\n", "2: key 'faults.drop_rate': a rate is a probability in [0, 1], got -1/10"),
        ("[faults]\ndrop = 0.1\n", "2: key 'faults.drop': unknown key"),
        ("[faults]\nbursts = [{ start = 2 }]\n", "2: key 'faults.bursts[0]': a burst needs `start`"),
        (
            "[faults]\nbursts = [{ start = -1, length = 2 }]\n",
            "key 'faults.bursts[0].start': a time must not be negative",
        ),
        ("[faults]\nbursts = [{ start = 1, lenght = 2 }]\n", "key 'faults.bursts[0].lenght': unknown key"),
        ("[faults]\nbursts = 3\n", "key 'faults.bursts': expected a list of tables"),
        (
            "[faults]\noutliers = [{ time = 1 }]\n",
            "key 'faults.outliers[0]': an outlier needs `time` (seconds) and `value`",
        ),
        (
            "scenario = 2\n[faults]\ndrop_rate = 0.5\n",
            "key 'faults': sample faults apply to the measured output of the on-line scenario 0",
        ),
    ];
    for (i, (text, needle)) in cases.into_iter().enumerate() {
        let config = scratch.write(&format!("c{i}.toml"), text);
        refuses(&scratch, &[&config], &[&format!("{config}:"), needle]);
    }
}
