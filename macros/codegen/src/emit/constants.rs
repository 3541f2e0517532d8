//! Matrix constants as generated items, the same for every role: the
//! correctly rounded matrix with its `_EXACT` twin of strings (or alone, when
//! the exact entries are printed elsewhere), and the exact-flow generator's
//! parts.

use activeinf_exact::agent_model::FlowGenerator;
use activeinf_exact::spec::ScalarType;
use activeinf_exact::{format_rational, Matrix, Rational};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::tokens::{float, index};

/// `pub const NAME: [[f64; C]; R]` alone, for a matrix whose exact entries
/// `doc` says where to get.
pub(super) fn rounded_matrix(scalar: ScalarType, name: &str, doc: &str, m: &Matrix) -> TokenStream {
    let ty = format_ident!("{}", scalar.name());
    let ident = format_ident!("{}", name);
    let (rows, cols) = (index(m.rows()), index(m.cols()));
    let floats = m.row_iter().map(|row| {
        let entries = row.iter().map(|v| float(v, scalar));
        quote!([#(#entries),*])
    });
    quote! {
        #[doc = #doc]
        pub const #ident: [[#ty; #cols]; #rows] = [#(#floats),*];
    }
}

/// The widest exact entry a matrix's doc shows as a table; wider ones
/// (long fractions) would repeat the `_EXACT` strings padded to that width.
const DOC_TABLE_MAX_WIDTH: usize = 24;

/// `pub const NAME: [[f64; C]; R]` and `pub const NAME_EXACT: [[&str; C]; R]`.
pub(super) fn const_matrix(scalar: ScalarType, name: &str, doc: &str, m: &Matrix) -> TokenStream {
    let ty = format_ident!("{}", scalar.name());
    let ident = format_ident!("{}", name);
    let exact_ident = format_ident!("{}_EXACT", name);
    let (rows, cols) = (index(m.rows()), index(m.cols()));
    let floats = m.row_iter().map(|row| {
        let entries = row.iter().map(|v| float(v, scalar));
        quote!([#(#entries),*])
    });
    let strings = m.row_iter().map(|row| {
        let entries = row.iter().map(format_rational);
        quote!([#(#entries),*])
    });
    let mut doc = format!(
        "{doc}\n\nEach entry is the correctly rounded {} of the exact rational in [`Self::{name}_EXACT`].",
        scalar.name()
    );
    if m.cols() <= 12 && m.row_iter().flatten().all(|q| format_rational(q).len() <= DOC_TABLE_MAX_WIDTH) {
        doc.push_str("\n\n```text\n");
        doc.push_str(&aligned(m));
        doc.push_str("```");
    }
    let exact_doc = format!("The exact entries of [`Self::{name}`].");
    quote! {
        #[doc = #doc]
        pub const #ident: [[#ty; #cols]; #rows] = [#(#floats),*];
        #[doc = #exact_doc]
        pub const #exact_ident: [[&'static str; #cols]; #rows] = [#(#strings),*];
    }
}

/// The matrix as right-aligned exact fractions, one row per line.
fn aligned(m: &Matrix) -> String {
    let cells: Vec<Vec<String>> = m.row_iter().map(|r| r.iter().map(format_rational).collect()).collect();
    let width = cells.iter().flatten().map(String::len).max().unwrap_or(1);
    let mut out = String::new();
    for row in cells {
        let line: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        out.push_str(&line.join("  "));
        out.push('\n');
    }
    out
}

/// The parts `[base, perception, action]` of a flow generator as nested
/// array literals of `entry` of each exact value.
pub(super) fn flow_parts(g: &FlowGenerator, entry: &dyn Fn(&Rational) -> TokenStream) -> TokenStream {
    let blocks = [&g.base, &g.perception, &g.action].map(|matrix| {
        let rows = matrix.row_iter().map(|row| {
            let entries = row.iter().map(entry);
            quote!([#(#entries),*])
        });
        quote!([#(#rows),*])
    });
    quote!([#(#blocks),*])
}

/// The exact text of `q` as a string literal.
pub(super) fn exact_string(q: &Rational) -> TokenStream {
    let text = format_rational(q);
    quote!(#text)
}
