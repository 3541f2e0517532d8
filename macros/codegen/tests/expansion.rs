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

/// Every constant `NAME` of the expansion with an exact twin `NAME_EXACT`,
/// and the sparse tables of the warm-up orders (`TABLES` against
/// `TABLES_EXACT`): their float literals, leaf by leaf, are the correctly
/// rounded values of the twin's rationals in the constant's type (f64, or
/// f32 for a `scalar: f32` agent). Correct rounding is checked from its definition, in rationals:
/// no neighbouring float of the literal lies nearer the exact value.
#[test]
fn every_float_literal_rounds_its_exact_twin() {
    let f32_extra =
        "scalar: f32, stride: 20, output_range: { min: [-1], max: [2] }, input_limits: { min: [-1/3], max: [2] }";
    for extra in ["", "input_limits: { min: [-1/3], max: [2] }", f32_extra] {
        let file: syn::File = syn::parse2(try_expand(input(extra)).unwrap()).unwrap();
        let mut constants = Vec::new();
        for item in &file.items {
            if let syn::Item::Impl(block) = item {
                constants.extend(block.items.iter().filter_map(|i| match i {
                    syn::ImplItem::Const(c) => Some(c),
                    _ => None,
                }));
            }
        }
        let by_name = |name: &str| constants.iter().find(|c| c.ident == name);
        let mut twins = 0;
        let mut leaves = 0;
        for exact in constants.iter().filter(|c| c.ident.to_string().ends_with("_EXACT")) {
            let name = exact.ident.to_string().trim_end_matches("_EXACT").to_string();
            let Some(float) = by_name(&name) else { continue };
            let single = quote::ToTokens::to_token_stream(&float.ty).to_string().contains("f32");
            let (mut floats, mut strings) = (Vec::new(), Vec::new());
            string_leaves(&exact.expr, &mut strings);
            if name == "TABLES" {
                let syn::Expr::Array(orders) = &float.expr else { panic!("TABLES is an array") };
                let syn::Expr::Array(warm_up) = &exact.expr else { panic!("TABLES_EXACT is an array") };
                orders.elems.iter().take(warm_up.elems.len()).for_each(|order| table_values(order, &mut floats));
            } else {
                float_leaves(&float.expr, &mut floats);
            }
            assert_eq!(floats.len(), strings.len(), "{extra:?}: {name} and its twin differ in shape");
            for (literal, text) in floats.iter().zip(&strings) {
                let exact = activeinf_exact::parse_rational(text).unwrap();
                assert!(rounds_correctly(literal, &exact, single), "{extra:?}: {name}: {literal} for {text}");
            }
            twins += 1;
            leaves += floats.len();
        }
        // SAMPLE_TIME, the model's matrices and precisions, the tables, and (f32) ROUNDING_BOUNDS.
        assert!(twins >= 8 && leaves >= 100, "{extra:?}: only {twins} constants with {leaves} entries checked");
        if !extra.is_empty() {
            assert!(by_name("INPUT_LIMITS").is_some() && by_name("INPUT_LIMITS_EXACT").is_some());
        }
    }
}

/// The numeric literals of a (nested) array expression, each with its sign,
/// as text.
fn float_leaves(expr: &syn::Expr, out: &mut Vec<String>) {
    match expr {
        syn::Expr::Array(array) => array.elems.iter().for_each(|e| float_leaves(e, out)),
        syn::Expr::Unary(syn::ExprUnary { op: syn::UnOp::Neg(_), expr, .. }) => {
            let mut inner = Vec::new();
            float_leaves(expr, &mut inner);
            out.extend(inner.into_iter().map(|t| format!("-{t}")));
        }
        syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Float(f), .. }) => out.push(f.base10_digits().to_string()),
        syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Int(i), .. }) => out.push(i.base10_digits().to_string()),
        other => panic!("not a numeric array: {}", quote::ToTokens::to_token_stream(other)),
    }
}

/// The float literals of the `values` of every sparse matrix of a table.
fn table_values(expr: &syn::Expr, out: &mut Vec<String>) {
    let syn::Expr::Struct(table) = expr else { panic!("not a struct: {}", quote::ToTokens::to_token_stream(expr)) };
    for field in &table.fields {
        match (&field.member, &field.expr) {
            (syn::Member::Named(name), syn::Expr::Reference(values)) if name == "values" => {
                float_leaves(&values.expr, out)
            }
            (_, syn::Expr::Struct(_)) => table_values(&field.expr, out),
            _ => {}
        }
    }
}

/// The string literals of a (nested) array expression, slices included.
fn string_leaves(expr: &syn::Expr, out: &mut Vec<String>) {
    match expr {
        syn::Expr::Array(array) => array.elems.iter().for_each(|e| string_leaves(e, out)),
        syn::Expr::Reference(slice) => string_leaves(&slice.expr, out),
        syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Str(s), .. }) => out.push(s.value()),
        other => panic!("not a string array: {}", quote::ToTokens::to_token_stream(other)),
    }
}

/// Whether the literal `text`, read as an f64 (or f32), is the float nearest
/// to `exact`: no neighbour of it lies nearer.
fn rounds_correctly(text: &str, exact: &activeinf_exact::Rational, single: bool) -> bool {
    use num_traits::Signed;
    let as_rational = |x: f64| activeinf_exact::Rational::from_float(x).unwrap();
    let (value, neighbours) = if single {
        let x: f32 = text.parse().unwrap();
        let n = [f32::from_bits(x.to_bits().wrapping_add(1)), f32::from_bits(x.to_bits().wrapping_sub(1))];
        (f64::from(x), n.map(f64::from))
    } else {
        let x: f64 = text.parse().unwrap();
        (x, [f64::from_bits(x.to_bits().wrapping_add(1)), f64::from_bits(x.to_bits().wrapping_sub(1))])
    };
    let distance = |x: f64| (as_rational(x) - exact).abs();
    let own = distance(value);
    neighbours.iter().filter(|n| n.is_finite()).all(|&n| distance(n) >= own)
}
