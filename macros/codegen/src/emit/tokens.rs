//! Token helpers shared by the generated items: literals, unrolled linear
//! combinations and their operands.

use activeinf_exact::{to_f64, Matrix, Rational};
use num_traits::{One, Signed, Zero};
use proc_macro2::{Literal, Span, TokenStream};
use quote::{format_ident, quote};

/// `i` as an unsuffixed integer literal.
pub(super) fn index(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// The correctly rounded f64 of `q` as a literal (with a leading `-` token
/// for negative values).
pub(super) fn float(q: &Rational) -> TokenStream {
    let value = to_f64(q);
    let lit = float_literal(value.abs());
    if value.is_sign_negative() && value != 0.0 {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// `value` as a float literal that reads back as the same f64.
fn float_literal(value: f64) -> syn::LitFloat {
    // Debug prints the shortest text that reads back as the same f64.
    let mut text = format!("{value:?}");
    if !text.contains(['.', 'e', 'E']) {
        text.push_str(".0");
    }
    syn::LitFloat::new(&text, Span::call_site())
}

/// `Σ c_i · x_i` with zero terms dropped and unit coefficients unmultiplied.
pub(super) fn linear(terms: impl IntoIterator<Item = (Rational, TokenStream)>) -> TokenStream {
    let mut out = TokenStream::new();
    let mut count = 0;
    for (coefficient, operand) in terms {
        if coefficient.is_zero() {
            continue;
        }
        let negative = coefficient.is_negative();
        let magnitude = coefficient.abs();
        let term = if magnitude.is_one() {
            operand
        } else {
            let lit = float_literal(to_f64(&magnitude));
            quote!(#lit * #operand)
        };
        out.extend(match (count == 0, negative) {
            (true, false) => term,
            (true, true) => quote!(-#term),
            (false, false) => quote!(+ #term),
            (false, true) => quote!(- #term),
        });
        count += 1;
    }
    if count == 0 {
        out = quote!(0.0);
    }
    out
}

/// The terms `sign · M[r][j] · operands[j]` of row `r`.
pub(super) fn row_terms<'a>(
    m: &'a Matrix,
    r: usize,
    operands: &'a [TokenStream],
    sign: &'a Rational,
) -> impl Iterator<Item = (Rational, TokenStream)> + 'a {
    m.row(r).iter().zip(operands).map(move |(c, x)| (c * sign, x.clone()))
}

/// The terms `sign · M[j][c] · operands[j]` of column `c` (a row of `Mᵀ`).
pub(super) fn column_terms<'a>(
    m: &'a Matrix,
    c: usize,
    operands: &'a [TokenStream],
    sign: &'a Rational,
) -> impl Iterator<Item = (Rational, TokenStream)> + 'a {
    m.row_iter().zip(operands).map(move |(row, x)| (&row[c] * sign, x.clone()))
}

/// `var[0]`, `var[1]`, …
pub(super) fn elements(var: &str, len: usize) -> Vec<TokenStream> {
    let array = format_ident!("{}", var);
    (0..len).map(index).map(|i| quote!(#array[#i])).collect()
}

/// `let var = Σ terms;`
pub(super) fn let_sum(var: &TokenStream, terms: impl IntoIterator<Item = (Rational, TokenStream)>) -> TokenStream {
    let expr = linear(terms);
    quote!(let #var = #expr;)
}

/// `prefix_0`, `prefix_1`, …
pub(super) fn scalars(prefix: &str, len: usize) -> Vec<TokenStream> {
    (0..len).map(|i| format_ident!("{}_{}", prefix, i)).map(|v| quote!(#v)).collect()
}

/// `((a + b) + (c + d)) + …`: a sum whose dependency chain is logarithmic
/// in the number of terms.
pub(super) fn balanced_sum(mut terms: Vec<TokenStream>) -> TokenStream {
    if terms.is_empty() {
        return quote!(0.0);
    }
    while terms.len() > 1 {
        let mut paired = Vec::with_capacity(terms.len().div_ceil(2));
        let mut it = terms.into_iter();
        while let Some(a) = it.next() {
            paired.push(match it.next() {
                Some(b) => quote!((#a + #b)),
                None => a,
            });
        }
        terms = paired;
    }
    terms.pop().expect("one term is left")
}
