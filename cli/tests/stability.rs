//! `activeinf stability` and `activeinf stability-map`, run as a user would:
//! the thesis's verdicts for p = 3 and p = 4, the map's files, the map's
//! agreement with single analyses, and one case per kind of bad input.

mod common;

use std::fs;

use common::{
    activeinf, assert_success, assert_usage_error, configs, file_names, json, png_expected, stderr, success_stdout,
    Scratch,
};

#[test]
fn table_5_1_is_stable() {
    let v = json(&activeinf(&["stability", "--json"]));
    let rho = v["spectral_radius"].as_f64().unwrap();
    assert!(rho < 1.0 && rho > 0.99, "ρ = {rho}");
    assert_eq!(v["stable"], true);
    assert_eq!(v["modes"].as_array().unwrap().len(), 0);
    assert_eq!(v["marginal_unread"], 3);
    assert_eq!(v["dimension"], 12);
    assert_eq!(v["configuration"]["perception_rate"], "1/5");
    // The configuration file with the same values gives the same matrix.
    let file = configs().join("table5_1.toml");
    let w = json(&activeinf(&["stability", "--json", file.to_str().unwrap()]));
    assert_eq!(w["spectral_radius"], v["spectral_radius"]);
}

#[test]
fn order_four_is_unstable_and_its_modes_are_reported() {
    let v = json(&activeinf(&["stability", "--json", "--embedding-order", "4"]));
    assert_eq!(v["stable"], false);
    let rho = v["spectral_radius"].as_f64().unwrap();
    assert!(rho > 1.0, "ρ = {rho}");
    let modes = v["modes"].as_array().unwrap();
    assert!(!modes.is_empty());
    assert_eq!(modes[0]["magnitude"].as_f64().unwrap(), rho);
    for mode in modes {
        let (re, im) = (mode["re"].as_f64().unwrap(), mode["im"].as_f64().unwrap());
        let magnitude = mode["magnitude"].as_f64().unwrap();
        assert!(magnitude >= 1.0);
        assert!((re.hypot(im) - magnitude).abs() < 1e-9 * magnitude);
        let weights = &mode["weights"];
        let total: f64 = ["x", "window", "mu", "u"].iter().map(|k| weights[k].as_f64().unwrap()).sum();
        assert!((total - 1.0).abs() < 1e-9, "{weights}");
    }
    assert_eq!(v["marginal_unread"], 4);

    let text = success_stdout(&activeinf(&["stability", "--embedding-order", "4"]));
    assert!(text.contains("UNSTABLE"), "{text}");
    assert!(text.contains("lives mostly in"), "{text}");
    assert!(text.contains("The 4 exact eigenvalues 1 of ũ's orders 1 to 4"), "{text}");
}

#[test]
fn human_output_names_the_verdict_and_the_excluded_eigenvalues() {
    let text = success_stdout(&activeinf(&["stability"]));
    assert!(text.contains("spectral radius: ρ = 0.99998"), "{text}");
    assert!(text.contains("stable: every mode decays"), "{text}");
    assert!(
        text.contains(
            "The 3 exact eigenvalues 1 of ũ's orders 1 to 3, which never reach the plant, are expected and excluded"
        ),
        "{text}"
    );
}

#[test]
fn flags_change_the_embedding() {
    let stride = json(&activeinf(&["stability", "--json", "--stride", "2"]));
    assert_eq!(stride["configuration"]["embedding"], "backward differences, accuracy o = 1, stride 2");
    // A stride keeps the window's length in samples: (W − 1)·stride past outputs.
    assert_eq!(stride["blocks"]["window"], 6);
    let fit = json(&activeinf(&["stability", "--json", "--least-squares-window", "8"]));
    assert_eq!(fit["configuration"]["embedding"], "least-squares fit of degree 3 over 8 samples");
    assert_eq!(fit["blocks"]["window"], 7);
    let exact = json(&activeinf(&["stability", "--json", "--perception-rate", "1/3", "--action-rate", "0.05"]));
    assert_eq!(exact["configuration"]["perception_rate"], "1/3");
    assert_eq!(exact["configuration"]["action_rate"], "1/20");
}

#[test]
fn bad_input_is_one_line_and_status_2() {
    let gp1 = configs().join("table5_3_gp1.toml");
    let gp1 = gp1.to_str().unwrap();
    assert_usage_error(&["stability", gp1], &["scenario 0"]);
    assert_usage_error(&["stability-map", gp1], &["scenario 0"]);
    assert_usage_error(&["stability", "--perception-rate", "abc"], &["--perception-rate"]);
    assert_usage_error(&["stability", "--embedding-order", "13"], &["--embedding-order"]);
    assert_usage_error(&["stability", "--stride", "2", "--least-squares-window", "8"], &["cannot be used with"]);
    assert_usage_error(&["stability", "no/such/file.toml"], &["cannot read the file"]);
    assert_usage_error(&["stability-map", "--x", "perception-rate"], &["expected PARAM=START:STOP:COUNT[:log]"]);
    assert_usage_error(&["stability-map", "--x", "perception-rate=1:2"], &["got 2 fields"]);
    assert_usage_error(&["stability-map", "--x", "perception-rate=1:2:3:cubic"], &["'log' or 'lin'"]);
    assert_usage_error(&["stability-map", "--x", "perceptoin-rate=1:2:3"], &["did you mean 'perception-rate'"]);
    assert_usage_error(&["stability-map", "--y", "temperature=1:2:3"], &["unknown parameter 'temperature'"]);
    assert_usage_error(&["stability-map", "--x", "action-rate=0.1:1:0"], &["COUNT 0"]);
    assert_usage_error(&["stability-map", "--x", "sigma=0:1:5:log"], &["a log grid needs START and STOP above 0"]);
    assert_usage_error(&["stability-map", "--x", "sigma=-1:1:5:log"], &["a log grid needs START and STOP above 0"]);
    assert_usage_error(&["stability-map", "--x", "perception-rate=-1:1:3"], &["must not be negative"]);
    assert_usage_error(&["stability-map", "--x", "embedding-order=1.5:3:2"], &["whole numbers"]);
    assert_usage_error(&["stability-map", "--x", "sigma=0.01:1:3", "--y", "process-sigma=0.1:1:2"], &["both axes"]);
    assert_usage_error(
        &["stability-map", "--x", "embedding-order=1:3:3", "--embedding-order", "3"],
        &["conflicts with"],
    );
}

/// The fields of a CSV data line.
fn fields(line: &str) -> Vec<&str> {
    line.split(',').collect()
}

#[test]
fn a_small_map_writes_its_files_and_agrees_with_single_runs() {
    let dir = Scratch::new("map");
    let out = dir.path("out");
    let o = activeinf(&[
        "stability-map",
        "--x",
        "perception-rate=0.02:20:4:log",
        "--y",
        "action-rate=0.01:10:4:log",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&o);
    assert!(stderr(&o).contains("configurations per second"), "{}", stderr(&o));
    let csv = fs::read_to_string(out.join("stability_map.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "x,y,spectral_radius,stable");
    assert_eq!(lines.len(), 17, "{csv}");
    let svg = fs::read_to_string(out.join("stability_map.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("<rect"), "not an SVG with cells");
    if png_expected("a_small_map_writes_its_files_and_agrees_with_single_runs", &stderr(&o)) {
        let png = fs::read(out.join("stability_map.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
    // No temporary file is left behind.
    let names = file_names(&out);
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");

    // Table 5.1's rates are a grid point: (0.2, 0.1) is stable, (20, 10) is not.
    let row = |x: &str, y: &str| -> Vec<String> {
        let line = lines[1..].iter().find(|l| l.starts_with(&format!("{x},{y},"))).unwrap_or_else(|| panic!("{x},{y}"));
        fields(line).into_iter().map(str::to_string).collect()
    };
    for (x, y, stable) in [("0.2", "0.1", "true"), ("20", "10", "false")] {
        let r = row(x, y);
        assert_eq!(r[3], stable, "{r:?}");
        let single = json(&activeinf(&["stability", "--json", "--perception-rate", x, "--action-rate", y]));
        let map_rho: f64 = r[2].parse().unwrap();
        let single_rho = single["spectral_radius"].as_f64().unwrap();
        assert!((map_rho - single_rho).abs() <= 1e-12 * single_rho, "({x}, {y}): map {map_rho}, single {single_rho}");
        assert_eq!(single["stable"].as_bool().unwrap().to_string(), stable);
    }
}

#[test]
fn map_points_off_the_thesis_values_are_exact_decimals() {
    // 0.0632456 and 0.0316228 are grid values of six significant digits; a
    // single run given those decimals analyses the same exact matrix.
    let o = activeinf(&[
        "stability-map",
        "--json",
        "--x",
        "perception-rate=0.02:0.2:3:log",
        "--y",
        "embedding-order=2:3:2",
    ]);
    let v = json(&o);
    assert_eq!(v["x"]["values"][1], "0.0632456");
    assert_eq!(v["y"]["values"][1], "3");
    assert_eq!(v["points"], 6);
    let map_rho = v["spectral_radius"][1][1].as_f64().unwrap();
    let single = json(&activeinf(&["stability", "--json", "--perception-rate", "0.0632456", "--embedding-order", "3"]));
    assert_eq!(single["spectral_radius"].as_f64().unwrap(), map_rho);
}

#[test]
fn the_markov_forward_model_is_analysed_from_the_configuration() {
    let scratch = Scratch::new("markov");
    let markov = scratch.write("markov.toml", "forward_model = \"markov\"\n");
    let v = json(&activeinf(&["stability", "--json", &markov]));
    let default = json(&activeinf(&["stability", "--json"]));
    assert_eq!(v["dimension"], default["dimension"]);
    assert_ne!(v["spectral_radius"], default["spectral_radius"], "another G̃, another loop");
    // Table 5.1's plant has no feedthrough: y⁽⁰⁾ does not depend on ũ, and the loop is unstable.
    assert_eq!(v["stable"], false);
    assert!(v["spectral_radius"].as_f64().unwrap() > 1.0);
    // A singular A is analysed with it and refused without it.
    let plant = "set_point = [1, 0]\n[plant]\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\nC = [[1, 0]]\n\
                 [process_noise]\nsigma = [0.05, 0.05]\n";
    let integrator = scratch
        .write("integrator.toml", &format!("forward_model = \"markov\"\nprior_dynamics = [[0, 1], [-4, -4]]\n{plant}"));
    assert_eq!(json(&activeinf(&["stability", "--json", &integrator]))["dimension"], 2 + 3 + 8 + 4);
    let refused = scratch.write("refused.toml", plant);
    assert_usage_error(&["stability", &refused], &["refused.toml:3: key 'plant.A': A is singular", "\"markov\""]);
}
