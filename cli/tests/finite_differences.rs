//! `activeinf finite-differences`, run as a user runs it.

mod common;

use common::{
    activeinf, assert_success, assert_usage_error, file_names, json, png_expected, stderr, success_stdout, Scratch,
};
use serde_json::Value;

fn check_cases(value: &Value) {
    let cases = value["cases"].as_array().expect("`cases` is an array");
    assert_eq!(cases.len(), 3);
    // Tables 4.2, 4.3, 4.4 in that order.
    let params: Vec<(f64, u64)> =
        cases.iter().map(|c| (c["h"].as_f64().unwrap(), c["accuracy"].as_u64().unwrap())).collect();
    assert_eq!(params, [(0.01, 1), (0.01, 2), (0.001, 1)]);
    for case in cases {
        for stencil in ["backward", "forward", "central"] {
            let mse = case["mse"][stencil].as_array().unwrap_or_else(|| panic!("no {stencil} in {case}"));
            assert_eq!(mse.len(), 6, "{stencil}: {mse:?}");
            for x in mse {
                let x = x.as_f64().expect("a number");
                assert!(x.is_finite() && x > 0.0, "{stencil}: {x}");
            }
        }
    }
    // Independent of the code: the first backward difference has error
    // −(h/2)·y'' + O(h²), and mean(y''²) over 0..10 s is about 0.5, so the MSE
    // is near (h/2)²·0.5, which the thesis prints as 0.0124·10⁻³.
    let first = cases[0]["mse"]["backward"][0].as_f64().unwrap();
    assert!((first / 0.0124e-3 - 1.0).abs() < 0.05, "{first}");
}

#[test]
fn json_has_three_cases_of_six_positive_numbers() {
    check_cases(&json(&activeinf(&["finite-differences", "--json"])));
}

/// Half a unit in the last digit of `shown`, a number shown in units of
/// `10^unit` (as `0.0124`, `14705.3` or `1.6828e12`).
fn half_unit_of(shown: &str, unit: i32) -> f64 {
    let (mantissa, exponent) = shown.split_once('e').unwrap_or((shown, "0"));
    let decimals = mantissa.split_once('.').map_or(0, |(_, fraction)| fraction.len());
    0.5 * 10f64.powi(exponent.parse::<i32>().unwrap() - decimals as i32 + unit)
}

/// The text's tables and the JSON output are two renderings of the same
/// computation: every "ours" cell of the text, read in its column's unit,
/// rounds the JSON value of the same table, stencil and order.
#[test]
fn text_shows_our_values_next_to_the_thesis() {
    let text = success_stdout(&activeinf(&["finite-differences"]));
    for needle in ["Table 4.2", "Table 4.3", "Table 4.4", "backward ×1e-3", "central ×1e-8", "thesis"] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    let value = json(&activeinf(&["finite-differences", "--json"]));
    let lines: Vec<&str> = text.lines().collect();
    let starts: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].starts_with("Table 4.")).collect();
    assert_eq!(starts.len(), 3, "{text}");
    let mut cells = 0;
    for (case, &start) in starts.iter().enumerate() {
        let units: Vec<i32> = lines[start + 1]
            .split("×1e")
            .skip(1)
            .map(|s| s.split_whitespace().next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(units.len(), 3, "{}", lines[start + 1]);
        for d in 1..=6 {
            let row: Vec<&str> = lines[start + 2 + d].split_whitespace().collect();
            assert_eq!(row.first(), Some(&d.to_string().as_str()), "{}", lines[start + 2 + d]);
            for (c, stencil) in ["backward", "forward", "central"].iter().enumerate() {
                let shown = row[1 + 2 * c].trim_end_matches('*');
                let ours = value["cases"][case]["mse"][stencil][d - 1].as_f64().unwrap();
                let read = shown.parse::<f64>().unwrap() * 10f64.powi(units[c]);
                let half = half_unit_of(shown, units[c]);
                assert!(
                    (read - ours).abs() <= half * (1.0 + 1e-9),
                    "table {case}, {stencil} d = {d}: {shown} vs {ours:e}"
                );
                cells += 1;
            }
        }
    }
    assert_eq!(cells, 54);
}

#[test]
fn out_writes_every_file_and_no_temporary_one() {
    let scratch = Scratch::new("out");
    // Two levels that do not exist yet.
    let dir = scratch.path("fd-out").join("nested");
    let out = activeinf(&["finite-differences", "--json", "--out", dir.to_str().unwrap()]);
    assert_success(&out);
    let err = stderr(&out);
    let stems = [
        "fig4_1_h1e-2_o1",
        "fig4_2_h1e-2_o2",
        "fig4_3a_sigma1e-3_s0.5_full",
        "fig4_3b_sigma1e-3_s0.5_scaled",
        "fig4_4a_sigma1e-3_s0.3",
        "fig4_4b_sigma1e-3_s0.1",
        "fig4_5a_sigma2e-3_s0.5",
        "fig4_5b_sigma5e-3_s0.5",
    ];
    let png = png_expected("out_writes_every_file_and_no_temporary_one", &err);
    let mut expected = vec!["finite_differences.json".to_string()];
    for stem in stems {
        expected.push(format!("{stem}.svg"));
        if png {
            expected.push(format!("{stem}.png"));
        }
    }
    expected.sort();
    assert_eq!(file_names(&dir), expected);

    let saved: Value = serde_json::from_slice(&std::fs::read(dir.join("finite_differences.json")).unwrap()).unwrap();
    let printed = json(&out);
    assert_eq!(saved, printed);
    check_cases(&saved);
    for stem in stems {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{stem}.svg is incomplete");
        assert!(svg.contains("backward") && svg.contains("central"), "{stem}.svg has no legend");
        if png {
            let bytes = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
            assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000, "{stem}.png");
            // The last chunk of a complete PNG file is IEND and its CRC.
            assert_eq!(&bytes[bytes.len() - 8..bytes.len() - 4], b"IEND", "{stem}.png is truncated");
        }
    }
}

#[test]
fn out_pointing_at_a_file_is_a_usage_error() {
    let scratch = Scratch::new("file");
    let file = scratch.write("not-a-dir", "x");
    assert_usage_error(&["finite-differences", "--out", &file], &["not a directory"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    assert_eq!(file_names(scratch.dir()), ["not-a-dir"]);
}
