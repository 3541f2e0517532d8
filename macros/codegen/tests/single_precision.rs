//! `scalar: f32`: the expansion holds no f64 at all (this is the host's
//! check of what the no_std crate's Cortex-M4F build shows: no `__aeabi_d*`
//! call), and the f64 expansion does not depend on the choice existing.

use activeinf_codegen::try_expand;
use proc_macro2::{TokenStream, TokenTree};

fn input(extra: &str) -> TokenStream {
    format!(
        "T {{
            plant: {{ A: [[-1]], B: [[1]], C: [[1]] }},
            embedding_order: 3,
            sample_time: 0.001,
            process_noise: {{ sigma: [0.05], smoothness: 0.1 }},
            observation_noise: {{ sigma: [0.05], smoothness: 0.1 }},
            learning_rate: {{ perception: 0.2, action: 0.1 }},
            {extra}
        }}"
    )
    .parse()
    .unwrap()
}

/// Every identifier and literal suffix of `tokens`, doc attributes (prose)
/// left out.
fn code_words(tokens: TokenStream, out: &mut Vec<String>) {
    let mut iter = tokens.into_iter().peekable();
    while let Some(tree) = iter.next() {
        match tree {
            TokenTree::Punct(p) if p.as_char() == '#' => {
                if let Some(TokenTree::Group(g)) = iter.peek() {
                    let is_doc = g.stream().into_iter().next().is_some_and(|t| t.to_string() == "doc");
                    let group = g.stream();
                    iter.next();
                    if !is_doc {
                        code_words(group, out);
                    }
                }
            }
            TokenTree::Group(g) => code_words(g.stream(), out),
            TokenTree::Ident(i) => out.push(i.to_string()),
            TokenTree::Literal(l) => out.push(l.to_string()),
            TokenTree::Punct(_) => {}
        }
    }
}

fn words(extra: &str) -> Vec<String> {
    let mut out = Vec::new();
    code_words(try_expand(input(extra)).unwrap(), &mut out);
    out
}

#[test]
fn an_f32_agent_has_no_f64_in_its_code() {
    for extra in [
        "stride: 10, scalar: f32, output_range: { min: [-0.5], max: [3] }",
        "stride: 10, scalar: f32, output_range: { min: [-0.5], max: [3] }, update_form: factored",
        "stride: 10, scalar: f32, output_range: { min: [-0.5], max: [3] }, input_limits: { min: [-5], max: [5] }",
        "stencil: least_squares, window: 200, degree: 3, scalar: f32, output_range: { min: [-0.5], max: [3] }",
    ] {
        let words = words(extra);
        assert!(words.iter().any(|w| w == "f32"), "{extra}: the agent is f32");
        let f64s: Vec<&String> = words.iter().filter(|w| w.contains("f64")).collect();
        assert!(f64s.is_empty(), "{extra}: f64 in the code: {f64s:?}");
    }
    // The check can fail: the f64 agent has them.
    assert!(words("stride: 10").iter().any(|w| w == "f64"));
}

#[test]
fn f64_is_the_default_and_an_output_range_changes_nothing_there() {
    let expand = |extra: &str| try_expand(input(extra)).unwrap().to_string();
    let plain = expand("stride: 10");
    assert_eq!(plain, expand("stride: 10, scalar: f64"));
    assert_eq!(plain, expand("stride: 10, output_range: { min: [-0.5], max: [3] }"));
    assert!(!plain.contains("ROUNDING_BOUNDS") && !plain.contains("diff_"));
}

#[test]
fn an_f32_agent_forms_its_output_by_recursive_differences() {
    let text =
        try_expand(input("stride: 10, scalar: f32, output_range: { min: [-0.5], max: [3] }")).unwrap().to_string();
    let body = &text[text.find("fn differentiate_full").unwrap()..];
    let body = &body[..body.find("fn update_full").unwrap()];
    // The grid is every 10th sample of the 31 in the window after the push; each is read once, by
    // a level-0 difference: the older ones from the window before the push (one sample later in
    // it), the newest from the sample itself.
    assert_eq!(body.matches("before [").count(), 3);
    for sample in [0, 10, 20] {
        assert!(body.contains(&format!("= before [{}]", sample + 1)), "grid sample {sample}");
    }
    assert_eq!(body.matches("= y [0]").count(), 1, "grid sample 30 is the newest");
    // Neighbouring grid samples are differenced, and ỹ reads differences only.
    assert!(body.contains("let diff_1_0_0 = diff_0_0_1 - diff_0_0_0"));
    let rows = &body[body.rfind("; [").unwrap()..];
    assert!(!rows.contains("before") && !rows.contains("y ["), "{rows}");
    assert!(rows.contains("100.0 * diff_1_0_2"), "y' is the newest difference over 10 h: {rows}");
}
