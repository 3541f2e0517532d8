//! Token helpers shared by the generated items: literals, unrolled linear
//! combinations and their operands.

use activeinf_exact::spec::ScalarType;
use activeinf_exact::{to_f32, to_f64, Matrix, Rational};
use num_traits::{One, Signed, Zero};
use proc_macro2::{Literal, Span, TokenStream};
use quote::{format_ident, quote};

/// `i` as an unsuffixed integer literal.
pub(super) fn index(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// The correctly rounded f64 (or f32) of `q` as a literal (with a leading
/// `-` token for negative values).
pub(super) fn float(q: &Rational, scalar: ScalarType) -> TokenStream {
    let lit = float_literal(&q.abs(), scalar);
    let rounds_to_zero = match scalar {
        ScalarType::F64 => to_f64(q) == 0.0,
        ScalarType::F32 => to_f32(q) == 0.0,
    };
    if q.is_negative() && !rounds_to_zero {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// The correctly rounded float of `q ≥ 0` as a literal that reads back as
/// the same float of its type: rounded once, from the rational, so that an
/// f32 constant is not the rounding of an f64 one.
fn float_literal(q: &Rational, scalar: ScalarType) -> syn::LitFloat {
    // Debug prints the shortest text that reads back as the same float.
    let mut text = match scalar {
        ScalarType::F64 => format!("{:?}", to_f64(q)),
        ScalarType::F32 => format!("{:?}", to_f32(q)),
    };
    if !text.contains(['.', 'e', 'E']) {
        text.push_str(".0");
    }
    syn::LitFloat::new(&text, Span::call_site())
}

/// `Σ c_i · x_i` with zero terms dropped and unit coefficients unmultiplied,
/// summed left to right, each coefficient rounded to `scalar`.
pub(super) fn linear(terms: impl IntoIterator<Item = (Rational, TokenStream)>, scalar: ScalarType) -> TokenStream {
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
            let lit = float_literal(&magnitude, scalar);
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

/// The `len` entries of a window of `q`-channel samples (oldest first) as
/// they are after the push of the newest sample, read from the window
/// `before` the push and the sample `newest` itself: `before[i + q]` for the
/// older samples, `newest[i − (len − q)]` for the newest. Generated code
/// forms its derivatives from these before it stores the sample, so no load
/// waits for a store it has just made: a load that spans two recent stores
/// is not forwarded from them and stalls until they complete (measured: the
/// largest single cost of the thesis step, 22 → 15 ns).
pub(super) fn window_after_push(before: &str, newest: &str, len: usize, q: usize) -> Vec<TokenStream> {
    let (before, newest) = (format_ident!("{}", before), format_ident!("{}", newest));
    let kept = len.saturating_sub(q);
    (0..len)
        .map(|i| match i.checked_sub(kept) {
            None => {
                let at = index(i + q);
                quote!(#before[#at])
            }
            Some(j) => {
                let at = index(j);
                quote!(#newest[#at])
            }
        })
        .collect()
}

/// `let var = Σ terms;`
pub(super) fn let_sum(
    var: &TokenStream,
    terms: impl IntoIterator<Item = (Rational, TokenStream)>,
    scalar: ScalarType,
) -> TokenStream {
    let expr = linear(terms, scalar);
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
