//! Actuator limits and set-point schedules through `activeinf simulate` and
//! `activeinf stability`, run as a user would.

mod common;

use std::fs;
use std::path::Path;

use common::{activeinf, assert_usage_error, configs, json, stderr, Scratch};
use serde_json::Value;

/// The columns `t`, `x_0` and `u_0_0` of a `trajectory.csv`.
fn columns(path: &Path) -> Vec<(f64, f64, f64)> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let (t, x, u) = (at("t"), at("x_0"), at("u_0_0"));
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
            (v[t], v[x], v[u])
        })
        .collect()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap_or_else(|| panic!("not a list: {v}")).iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn limits_hold_in_every_sample_of_trajectory_csv() {
    let scratch = Scratch::new("limits");
    let dir = scratch.path("run");
    let config = configs().join("table5_1_limits.toml");
    let o = activeinf(&["simulate", config.to_str().unwrap(), "--out", dir.to_str().unwrap(), "--no-plots", "--json"]);
    let summary = json(&o);
    let rows = columns(&dir.join("trajectory.csv"));
    assert_eq!(rows.len(), 10001);
    assert!(rows.iter().all(|&(_, _, u)| (-1.5..=1.5).contains(&u)), "a sample of u leaves [-1.5, 1.5]");
    let at_limit = rows.iter().filter(|&&(_, _, u)| u.abs() == 1.5).count() as f64 / rows.len() as f64;
    // serde_json's reader may be one ulp off the printed shortest value.
    let close = |v: &Value| (v.as_f64().unwrap() - at_limit).abs() <= 1e-15;
    assert!(close(&summary["fraction_at_limit"][0]) && close(&summary["fraction_at_any_limit"]), "{summary}");
    assert!(at_limit > 0.4, "the first set point holds u at the limit: {at_limit}");
    // Set point 2 needs u_ss = 2 (0 = −2 + u): not reachable within 1.5, and said so.
    assert_eq!(summary["set_point_reachable"], Value::Bool(false));
    let first = &summary["set_points"][0];
    assert_eq!((floats(&first["needed_input"]), &first["reachable"]), (vec![2.0], &Value::Bool(false)));
    let second = &summary["set_points"][1];
    assert_eq!((second["time"].as_f64(), floats(&second["needed_input"])), (Some(5.0), vec![1.0]));
    let err = stderr(&o);
    assert!(
        err.contains("warning: the set point [2]") && err.contains("u_ss = [2], outside the input limits"),
        "{err}"
    );
    assert!(!err.contains("set point [1]"), "{err}");
}

/// The RMSE of the summary is against the set point in force at each
/// sample: recomputed here from `trajectory.csv` and the schedule.
#[test]
fn the_rmse_follows_the_schedule() {
    let scratch = Scratch::new("rmse");
    let dir = scratch.path("run");
    let config = configs().join("table5_1_limits.toml");
    let o = activeinf(&["simulate", config.to_str().unwrap(), "--out", dir.to_str().unwrap(), "--no-plots", "--json"]);
    let summary = json(&o);
    let errors: Vec<f64> = columns(&dir.join("trajectory.csv"))
        .into_iter()
        .filter(|&(t, _, _)| t >= 1.0)
        .map(|(t, x, _)| x - if t >= 5.0 { 1.0 } else { 2.0 })
        .collect();
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let reported = summary["rmse_x"][0].as_f64().unwrap();
    assert!((reported - rmse).abs() <= 1e-12 * rmse, "reported {reported}, recomputed {rmse}");
    // Against set point 2 throughout it would be far larger: x ≈ 1 after 5 s.
    assert!(rmse < 0.5, "{rmse}");
}

#[test]
fn flags_set_the_limits_and_wide_limits_still_reach_the_set_point() {
    let scratch = Scratch::new("flags");
    let dir = scratch.path("run");
    let o = activeinf(&[
        "simulate",
        "--input-min=-2.5",
        "--input-max",
        "2.5",
        "--out",
        dir.to_str().unwrap(),
        "--no-plots",
        "--json",
    ]);
    let summary = json(&o);
    assert_eq!(summary["input_limits"]["max"], serde_json::json!([2.5]));
    assert_eq!(summary["set_point_reachable"], Value::Bool(true));
    let x_end = summary["final"]["x"][0].as_f64().unwrap();
    assert!((x_end - 2.0).abs() < 0.1, "x(5 s) = {x_end}");
    assert!(columns(&dir.join("trajectory.csv")).iter().all(|&(_, _, u)| u.abs() <= 2.5));
    // Without limits the keys are there, empty.
    let plain = json(&activeinf(&["simulate", "--json"]));
    assert_eq!((&plain["input_limits"], &plain["fraction_at_limit"]), (&Value::Null, &Value::Null));
    assert_eq!(plain["set_point_reachable"], Value::Bool(true));
}

#[test]
fn bad_limits_name_the_flag_or_the_key() {
    assert_usage_error(
        &["simulate", "--input-min=-1", "--input-max=-2"],
        &["--input-max: the upper limit -2 of input 0 is not above its lower limit -1", "expected min < max"],
    );
    assert_usage_error(&["simulate", "--input-min=-1"], &["--input-min: is given without `max`"]);
    assert_usage_error(&["simulate", "--input-min=x", "--input-max=1"], &["--input-min: ", "`x` is not a number"]);
    let scratch = Scratch::new("bad-limits");
    let config = scratch.write("c.toml", "[input_limits]\nmin = [-1, -2]\nmax = [1]\n");
    assert_usage_error(
        &["simulate", &config],
        &[&format!("{config}:2: key 'input_limits.min': 2 lower limits for 1 input of B")],
    );
    let config = scratch.write("d.toml", "[input_limits]\nmin = [1]\nmax = [1]\n");
    assert_usage_error(&["simulate", &config], &[&format!("{config}:3: key 'input_limits.max[0]'")]);
    let config = scratch.write("e.toml", "[input_limits]\nmim = [1]\n");
    assert_usage_error(
        &["simulate", &config],
        &["key 'input_limits.mim': unknown key", "did you mean 'input_limits.min'?"],
    );
    let config = scratch.write("f.toml", "scenario = 2\nembedding_order = 5\n[input_limits]\nmin = [-1]\nmax = [1]\n");
    assert_usage_error(&["simulate", &config], &["key 'input_limits.min'", "on-line scenario 0"]);
}

#[test]
fn bad_schedules_name_the_entry() {
    let scratch = Scratch::new("bad-schedule");
    let entry = |time: &str, value: &str| format!("[[set_point_schedule]]\ntime = {time}\nvalue = {value}\n");
    let cases = [
        (
            format!("{}{}", entry("3", "[1]"), entry("2", "[1]")),
            "5: key 'set_point_schedule[1].time': 2 s does not come after the previous entry's 3 s",
        ),
        (
            format!("{}{}", entry("3", "[1]"), entry("3", "[1]")),
            "key 'set_point_schedule[1].time': 3 s does not come after",
        ),
        (
            entry("6", "[1]"),
            "2: key 'set_point_schedule[0].time': 6 s is outside the run; expected a time from 0 to the duration 5 s",
        ),
        (entry("-1", "[1]"), "key 'set_point_schedule[0].time': -1 s is outside the run"),
        (
            entry("1", "[1, 2]"),
            "3: key 'set_point_schedule[0].value': has 2 values, expected 1 (one per state of plant.A)",
        ),
        ("[[set_point_schedule]]\ntime = 1\n".to_string(), "key 'set_point_schedule[0]': an entry needs both `time`"),
        (
            "[[set_point_schedule]]\ntime = 1\nvalue = [1]\nvalu = 2\n".to_string(),
            "did you mean 'set_point_schedule.value'?",
        ),
        ("set_point_schedule = 1\n".to_string(), "key 'set_point_schedule': expected entries [[set_point_schedule]]"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let config = scratch.write(&format!("c{i}.toml"), text);
        assert_usage_error(&["simulate", &config], &[needle]);
    }
}

#[test]
fn stability_reports_what_the_limits_allow() {
    let v = json(&activeinf(&["stability", "--json", "--input-min=-1.5", "--input-max=1.5"]));
    let limits = &v["input_limits"];
    assert_eq!(limits["min"], serde_json::json!(["-3/2"]));
    assert_eq!(floats(&limits["needed_input"]), [2.0]);
    assert_eq!(limits["set_point_reachable"], Value::Bool(false));
    // The linear verdict itself does not change.
    let plain = json(&activeinf(&["stability", "--json"]));
    assert_eq!(v["spectral_radius"], plain["spectral_radius"]);
    assert_eq!(plain["input_limits"], Value::Null);
    let text = common::success_stdout(&activeinf(&["stability", "--input-min=-2.5", "--input-max=2.5"]));
    assert!(text.contains("set point:       reachable: needs u_ss = [2.0], within the limits"), "{text}");
}
