//! The `activeinf` binary, run as a user runs it. Expected values are
//! independent of the exact algebra: binomials, textbook stencils, closed
//! forms from the thesis.

mod common;

use common::{activeinf, assert_usage_error, json, stderr, success_stdout, Scratch};
use serde_json::Value;

/// A JSON matrix of exact strings as plain strings.
fn strings(value: &Value) -> Vec<Vec<String>> {
    value
        .as_array()
        .expect("a matrix is an array")
        .iter()
        .map(|row| {
            row.as_array().expect("rows are arrays").iter().map(|x| x.as_str().expect("string").to_string()).collect()
        })
        .collect()
}

fn ints(rows: &[&[i64]]) -> Vec<Vec<String>> {
    rows.iter().map(|row| row.iter().map(i64::to_string).collect()).collect()
}

fn binomial(n: i64, k: i64) -> i64 {
    (0..k).fold(1, |acc, i| acc * (n - i) / (i + 1))
}

#[test]
fn backward_first_order_rows_are_signed_binomials() {
    let v = json(&activeinf(&["coefficients", "--stencil", "backward", "-p", "3", "-o", "1", "--json"]));
    assert_eq!(v["stencil"], "backward");
    assert_eq!(v["order"], 3);
    assert_eq!(v["accuracy"], 1);
    assert_eq!(v["offsets"], serde_json::json!([-3, -2, -1, 0]));
    // Row d weighs y_{k-m} with (-1)^m C(d, m); the oldest samples are zero.
    let expected: Vec<Vec<String>> = (0..=3)
        .map(|d| {
            (0..=3)
                .map(|col| {
                    let m = 3 - col;
                    let sign = if m % 2 == 0 { 1 } else { -1 };
                    let w = if m > d { 0 } else { sign * binomial(d, m) };
                    w.to_string()
                })
                .collect()
        })
        .collect();
    assert_eq!(strings(&v["rows"]), expected);
}

#[test]
fn central_first_order_rows() {
    let v = json(&activeinf(&["coefficients", "--stencil", "central", "-p", "2", "-o", "1", "--json"]));
    assert_eq!(v["offsets"], serde_json::json!([-1, 0, 1]));
    // y_k; (y_{k+1} − y_{k−1})/2; y_{k−1} − 2y_k + y_{k+1}.
    let expected = vec![vec!["0", "1", "0"], vec!["-1/2", "0", "1/2"], vec!["1", "-2", "1"]];
    assert_eq!(strings(&v["rows"]), expected);
}

#[test]
fn equation_4_5_row() {
    let v = json(&activeinf(&["coefficients", "--stencil", "backward", "-p", "3", "-o", "2", "--json"]));
    assert_eq!(v["offsets"], serde_json::json!([-4, -3, -2, -1, 0]));
    // h³y''' ≈ 3/2 y_{k−4} − 7 y_{k−3} + 12 y_{k−2} − 9 y_{k−1} + 5/2 y_k.
    assert_eq!(strings(&v["rows"])[3], vec!["3/2", "-7", "12", "-9", "5/2"]);
}

#[test]
fn coefficients_table_is_aligned() {
    let text = success_stdout(&activeinf(&["coefficients", "--stencil", "backward", "-p", "2", "-o", "1"]));
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].contains("backward") && lines[0].contains("p = 2") && lines[0].contains("o = 1"), "{text}");
    assert!(lines[0].contains("h^d·y^(d)"), "{text}");
    assert_eq!(&lines[1..], ["j:   -2  -1  0", "d=0   0   0  1", "d=1   0  -1  1", "d=2   1  -2  1"]);
}

#[test]
fn precision_first_order() {
    // s = 1/10, σ = 1/20: S = diag(1, 1/(2s²)) = diag(1, 50), so S⁻¹ = diag(1, 1/50)
    // and Π = S⁻¹/σ² = diag(400, 8).
    let v = json(&activeinf(&["precision", "--smoothness", "0.1", "--sigma", "0.05", "-p", "1", "--json"]));
    assert_eq!(strings(&v["temporal_covariance"]), ints(&[&[1, 0], &[0, 50]]));
    assert_eq!(strings(&v["temporal_precision"]), vec![vec!["1", "0"], vec!["0", "1/50"]]);
    assert_eq!(strings(&v["precision"]), ints(&[&[400, 0], &[0, 8]]));
}

#[test]
fn precision_with_two_channels_and_fractions() {
    // p = 0: S = [1], so Π = diag(1/σ²) = diag(9, 1/4) for σ = (1/3, 2).
    let v = json(&activeinf(&["precision", "--smoothness", "1/3", "--sigma", "1/3, 2", "-p", "0", "--json"]));
    assert_eq!(strings(&v["precision"]), vec![vec!["9", "0"], vec!["0", "1/4"]]);
    let text = success_stdout(&activeinf(&["precision", "--smoothness", "0.1", "--sigma", "0.05", "-p", "1"]));
    assert!(text.contains("temporal covariance S"), "{text}");
    assert!(text.contains("  1     0\n  0  1/50\n"), "{text}");
    assert!(text.contains("  400  0\n    0  8\n"), "{text}");
}

#[test]
fn forward_model_of_the_damped_point_mass() {
    let v = json(&activeinf(&["forward-model", "--a", "[[-1]]", "--b", "[[1]]", "--c", "[[1]]", "-p", "2", "--json"]));
    assert_eq!(strings(&v["forward_model"]), ints(&[&[1, -1, 1], &[0, 1, -1], &[0, 0, 1]]));
    let text =
        success_stdout(&activeinf(&["forward-model", "--a", "[[-1]]", "--b", "[[1]]", "--c", "[[1]]", "-p", "2"]));
    assert!(text.ends_with("  1  -1   1\n  0   1  -1\n  0   0   1\n"), "{text}");
}

#[test]
fn forward_model_feedthrough_is_on_the_diagonal() {
    // A = −2, B = C = 1: block (d, k) is −A^{−(k−d+1)} = (−1)^{k−d} / 2^{k−d+1}; D = 5 adds to the diagonal.
    let v = json(&activeinf(&[
        "forward-model",
        "--a",
        "[[-2]]",
        "--b",
        "[[1]]",
        "--c",
        "[[1]]",
        "--d",
        "[[5]]",
        "-p",
        "1",
        "--json",
    ]));
    assert_eq!(strings(&v["forward_model"]), vec![vec!["11/2", "-1/4"], vec!["0", "11/2"]]);
}

#[test]
fn markov_forward_model_of_the_double_integrator() {
    // CB = 0, CAB = 1, CA²B = 0: y'' = u and y''' = u', nothing else; no A⁻¹ needed.
    let plant = ["--a", "[[0,1],[0,0]]", "--b", "[[0],[1]]", "--c", "[[1,0]]", "-p", "3"];
    let v = json(&activeinf(&[&["forward-model"], &plant[..], &["--forward-model", "markov", "--json"]].concat()));
    assert_eq!(strings(&v["forward_model"]), ints(&[&[0, 0, 0, 0], &[0, 0, 0, 0], &[1, 0, 0, 0], &[0, 1, 0, 0]]));
    let needles = ["--a: A is singular", "--forward-model markov"];
    assert_usage_error(&[&["forward-model"], &plant[..]].concat(), &needles);
    // D on the diagonal, CA^(k−1−j)B below it (A = −1, B = C = 1: (−1)^(k−1−j)).
    let v = json(&activeinf(&[
        "forward-model",
        "--a",
        "[[-1]]",
        "--b",
        "[[1]]",
        "--c",
        "[[1]]",
        "--d",
        "[[1/2]]",
        "-p",
        "2",
        "--forward-model",
        "markov",
        "--json",
    ]));
    assert_eq!(
        strings(&v["forward_model"]),
        vec![vec!["1/2", "0", "0"], vec!["1", "1/2", "0"], vec!["-1", "1", "1/2"]]
    );
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let coeff = |extra: &[&str]| -> Vec<String> {
        let mut args = vec!["coefficients", "--stencil", "backward"];
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect()
    };
    let fm_p = |a: &str, b: &str, c: &str, d: Option<&str>, p: &str| -> Vec<String> {
        let mut args = vec!["forward-model", "--a", a, "--b", b, "--c", c, "-p", p];
        if let Some(d) = d {
            args.extend_from_slice(&["--d", d]);
        }
        args.into_iter().map(String::from).collect()
    };
    let fm = |a: &str, b: &str, c: &str, d: Option<&str>| fm_p(a, b, c, d, "1");
    let prec = |s: &str, sigma: &str, p: &str| -> Vec<String> {
        ["precision", "--smoothness", s, "--sigma", sigma, "-p", p].into_iter().map(String::from).collect()
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        // clap's own errors
        (vec!["no-such-command".into()], "unrecognized subcommand"),
        (vec![], "a subcommand is required"),
        (coeff(&["-p", "3"]), "--accuracy"),
        (coeff(&["-p", "3", "-o", "1", "--bogus"]), "--bogus"),
        (coeff(&["-p", "x", "-o", "1"]), "'x'"),
        (["coefficients", "--stencil", "sideways", "-p", "1", "-o", "1"].map(String::from).to_vec(), "sideways"),
        // orders
        (coeff(&["-p", "13", "-o", "1"]), "-p: embedding order 13 exceeds the supported maximum 12"),
        (coeff(&["-p", "3", "-o", "0"]), "-o: accuracy order 0 is below 1"),
        (coeff(&["-p", "3", "-o", "9"]), "-o: accuracy order 9 exceeds"),
        (prec("0.1", "0.05", "13"), "S(s²) grow like (2p−1)!!/(2s²)^p"),
        (fm_p("[[-1]]", "[[1]]", "[[1]]", None, "13"), "-p: embedding order 13 exceeds"),
        // numbers
        (prec("abc", "0.05", "1"), "--smoothness: `abc` is not a number"),
        (prec("0", "0.05", "1"), "must be positive"),
        (prec("-0.1", "0.05", "1"), "must be positive"),
        (prec("0.1", "0.05,0", "1"), "--sigma"),
        (prec("0.1", "-1", "1"), "must be positive"),
        (prec("0.1", "0.05,x", "1"), "`x` is not a number"),
        (prec("1/0", "0.05", "1"), "division by zero"),
        // matrices
        (fm("[[-1, 2], [3]]", "[[1]]", "[[1]]", None), "--a: row 2 has 1 entry but row 1 has 2"),
        (fm("[]", "[[1]]", "[[1]]", None), "--a: the matrix has no rows"),
        (fm("[[-1]]", "[[one]]", "[[1]]", None), "--b: row 1, entry 1: `one` is not a number"),
        (fm("[[-1]]", "[[1]]", "[1]", None), "--c: expected a row"),
        (fm("[[-1]]", "[[1]]", "[[1]", None), "--c:"),
        // shapes and singularity
        (fm("[[-1, 0]]", "[[1]]", "[[1]]", None), "--a: A is 1 × 2, not square"),
        (fm("[[-1]]", "[[1], [1]]", "[[1]]", None), "--b: B has 2 rows but A has 1 state"),
        (fm("[[-1]]", "[[1]]", "[[1, 1]]", None), "--c: C has 2 columns but A has 1 state"),
        (fm("[[-1]]", "[[1]]", "[[1]]", Some("[[1, 1]]")), "--d: D is 1 × 2"),
        (fm("[[1, 2], [2, 4]]", "[[1], [0]]", "[[1, 0]]", None), "--a: A is singular: the steady-state forward model"),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_usage_error(&args, &[needle]);
    }
}

#[test]
fn help_and_version_succeed() {
    assert!(success_stdout(&activeinf(&["--help"])).contains("coefficients"));
    assert!(success_stdout(&activeinf(&["--version"])).starts_with("activeinf "));
}

#[test]
fn expand_without_invocation_exits_1() {
    let scratch = Scratch::new("no-invocation");
    let path = scratch.write("no_invocation.rs", "fn main() { println!(\"activeinf\"); }\n");
    let out = activeinf(&["expand", &path]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no activeinf! invocation"), "{err}");
}

#[test]
fn expand_of_a_syntax_error_exits_2_naming_file_and_line() {
    let scratch = Scratch::new("syntax-error");
    let name = scratch.write("syntax_error.rs", "fn main() {\n    let x = ;\n}\n");
    assert_usage_error(&["expand", &name], &[&format!("{name}:2:")]);
    let missing = scratch.path("does_not_exist.rs");
    assert_usage_error(&["expand", missing.to_str().expect("UTF-8 path")], &["cannot read"]);
}

#[test]
fn expand_point_mass() {
    let scratch = Scratch::new("point-mass");
    let name = scratch.write(
        "point_mass.rs",
        r#"
fn main() {}

activeinf::activeinf! {
    /// Velocity control of a damped point mass (thesis section 5.3).
    pub PointMass {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        accuracy: 1,
        stencil: backward,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}
"#,
    );
    let text = success_stdout(&activeinf(&["expand", &name]));
    let header = format!("// activeinf! at {name}:4\n");
    assert!(text.starts_with(&header), "{text}");
    // What the compiler is given: the macro's own expansion of the same
    // invocation (the printed text re-read and both laid out alike, so that
    // only layout is left out of the comparison).
    let source = std::fs::read_to_string(&name).unwrap();
    let body = &source[source.find("activeinf! {").unwrap() + "activeinf! {".len()..source.rfind('}').unwrap()];
    let expected = activeinf_codegen::try_expand(body.parse().unwrap()).expect("a valid invocation");
    let printed: syn::File = syn::parse_str(&text[header.len()..]).expect("the expansion is Rust");
    let expected: syn::File = syn::parse2(expected).unwrap();
    let (printed, expected) = (prettyplease::unparse(&printed), prettyplease::unparse(&expected));
    let first_difference = printed.lines().zip(expected.lines()).position(|(a, b)| a != b);
    assert!(printed == expected, "line {first_difference:?} differs:\n{printed}");
    assert!(text.contains("pub struct PointMass"), "{text}");
}
