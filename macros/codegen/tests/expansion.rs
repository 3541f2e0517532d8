//! Properties of the expansion that the types cannot express.

use activeinf_codegen::{derive_from_tokens, try_expand};

fn input(extra: &str) -> proc_macro2::TokenStream {
    format!(
        "T {{
            plant: {{ A: [[-1, 0], [1/2, -2]], B: [[1], [0]], C: [[0, 1]] }},
            embedding_order: 4,
            sample_time: 0.001,
            process_noise: {{ sigma: [0.05, 0.05], smoothness: 0.1 }},
            observation_noise: {{ sigma: [0.05], smoothness: 0.1 }},
            learning_rate: {{ perception: 0.2, action: 0.1 }},
            {extra}
        }}"
    )
    .parse()
    .unwrap()
}

#[test]
fn stride_spreads_the_window() {
    let plain = derive_from_tokens(input("")).unwrap();
    assert_eq!(plain.full().stencil.window_len(), 5);
    let strided = derive_from_tokens(input("stride: 10, accuracy: 2")).unwrap();
    // (p + o − 1) · stride + 1 samples: every sample in between is kept.
    assert_eq!(strided.full().stencil.window_len(), 51);
    assert_eq!(strided.full().difference.cols(), 51);
}

/// Input limits add the projection and its constants, and nothing else:
/// without them no trace of either is emitted.
#[test]
fn input_limits_emit_the_projection_only_when_given() {
    let text = |extra: &str| try_expand(input(extra)).unwrap().to_string();
    let plain = text("");
    assert!(!plain.contains("clamp_action") && !plain.contains("INPUT_LIMITS"));
    let limited = text("input_limits: { min: [-1/3], max: [2] }");
    assert_eq!(limited.matches("clamp_action").count(), 1, "one call, in update()");
    assert!(limited.contains("INPUT_LIMITS_EXACT"));
    assert!(limited.contains(r#"[["-1/3"] , ["2"]]"#) || limited.contains(r#"[["-1/3"], ["2"]]"#), "{limited}");
}

/// Every token, groups flattened, as text.
fn flat(tokens: proc_macro2::TokenStream, out: &mut Vec<String>) {
    for tree in tokens {
        match tree {
            proc_macro2::TokenTree::Group(g) => flat(g.stream(), out),
            other => out.push(other.to_string()),
        }
    }
}

#[test]
fn products_by_exact_zeros_are_not_emitted() {
    let code = try_expand(input("")).unwrap();
    let mut tokens = Vec::new();
    flat(code, &mut tokens);
    let start = tokens.iter().position(|t| t == "update_full").unwrap();
    let body = &tokens[start..];
    let is = |t: &str, v: f64| t.parse::<f64>().is_ok_and(|x| x == v);
    for pair in body.windows(2) {
        for v in [0.0, 1.0] {
            assert!(!(is(&pair[0], v) && pair[1] == "*"), "a product by {v} was emitted");
            assert!(!(pair[0] == "*" && is(&pair[1], v)), "a product by {v} was emitted");
        }
    }
    assert!(body.len() > 100, "the unrolled update is where it is expected");
}

#[test]
fn every_float_literal_rounds_its_exact_twin() {
    let derived = derive_from_tokens(input("")).unwrap();
    let code = try_expand(input("")).unwrap().to_string();
    // The sample time appears as the correctly rounded literal of 1/1000.
    assert!(code.contains("SAMPLE_TIME : f64 = 0.001"), "{}", &code[..200]);
    assert_eq!(derived.model.sample_time, activeinf_exact::parse_rational("1/1000").unwrap());
}
