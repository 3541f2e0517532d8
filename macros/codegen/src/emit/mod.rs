//! Derivations → tokens: one self-contained type per invocation, emitted item
//! by item, one file per generated item, the same way for both roles.
//!
//! [`controller`] emits an agent ([`Derived`](crate::derive::Derived)),
//! [`observer`] an observer ([`DerivedObserver`](crate::observer::DerivedObserver)).
//! Each has the same files: `structure` (the type and its docs),
//! `constants`, `constructor` (constructors and builders), `step` (what runs
//! once per sample), `update`, `accessors` and `traits` (the runtime traits
//! it implements); the controller adds its full-order, warm-up and exact-flow
//! paths. What both share is here: the `Context` every item emitter reads,
//! the `plan` of the run-time state an update form adds, the `tokens` of
//! literals and unrolled products, and the matrix `constants` with their
//! `_EXACT` twins. [`stub`] is what an invocation with errors still emits.
//!
//! Every float literal is `to_f64` (or, with `scalar: f32`, `to_f32`) of an
//! exact rational, correctly rounded once. Generated code names every
//! runtime item through one path, `Context::private`:
//! `::activeinf::__private`, or `PATH::__private` for a facade found at
//! `PATH` ([`RuntimePath`]).

mod constants;
pub mod controller;
mod monitor;
pub mod observer;
mod plan;
pub mod stub;
mod tokens;

use activeinf_exact::spec::ScalarType;
use proc_macro2::TokenStream;
use quote::quote;

/// Where generated code finds the facade crate `activeinf`: `None` for
/// `::activeinf`, or the path of a renamed or re-exported facade (the
/// invocation's `crate: path` key, as serde's `#[serde(crate = "…")]`).
/// Its runtime items are under `PATH::__private`.
pub type RuntimePath = Option<syn::Path>;

/// The tokens that name the runtime items: `PATH::__private` for the facade
/// at `path`, `::activeinf::__private` without one.
fn private_path(path: Option<&syn::Path>) -> TokenStream {
    match path {
        None => quote!(::activeinf::__private),
        Some(path) => quote!(#path::__private),
    }
}

/// What every item emitter reads: the derivation `d`, the path of the runtime
/// items generated code calls, the scalar type, the sizes, and what is
/// particular to the role (`role`: [`controller::Role`] or
/// [`observer::Role`]).
pub(crate) struct Context<'a, D, R> {
    d: &'a D,
    /// The path of the runtime items (see [`RuntimePath`]).
    private: TokenStream,
    /// States n, outputs q, inputs l, embedding order p, and the input's
    /// embedding order (a controller's generalised action has order p too).
    n: usize,
    q: usize,
    l: usize,
    p: usize,
    input_order: usize,
    /// Generalised sizes n(p+1), q(p+1) and l(d+1), d the input order.
    np: usize,
    qp: usize,
    ld: usize,
    /// The output window's length in samples and its q·w values.
    w: usize,
    qw: usize,
    /// With `integrator: exponential`: the exact-flow update.
    exponential: bool,
    /// The floating-point type, its name as a type, and the generic
    /// arguments the runtime's types take for it (none for f64, so that the
    /// f64 expansion is what it was before the choice existed).
    scalar: ScalarType,
    ty: TokenStream,
    generic: TokenStream,
    window_scalar: TokenStream,
    /// What only one role has.
    role: R,
}

/// The sizes a [`Context`] is built from.
struct Sizes {
    states: usize,
    outputs: usize,
    inputs: usize,
    order: usize,
    input_order: usize,
    window_len: usize,
}

impl<'a, D, R> Context<'a, D, R> {
    fn new(
        d: &'a D,
        runtime: Option<&syn::Path>,
        sizes: Sizes,
        scalar: ScalarType,
        exponential: bool,
        role: R,
    ) -> Self {
        let Sizes { states: n, outputs: q, inputs: l, order: p, input_order, window_len: w } = sizes;
        Context {
            d,
            private: private_path(runtime),
            n,
            q,
            l,
            p,
            input_order,
            np: n * (p + 1),
            qp: q * (p + 1),
            ld: l * (input_order + 1),
            w,
            qw: q * w,
            exponential,
            scalar,
            ty: match scalar {
                ScalarType::F64 => quote!(f64),
                ScalarType::F32 => quote!(f32),
            },
            generic: match scalar {
                ScalarType::F64 => TokenStream::new(),
                ScalarType::F32 => quote!(<f32>),
            },
            window_scalar: match scalar {
                ScalarType::F64 => TokenStream::new(),
                ScalarType::F32 => quote!(, f32),
            },
            role,
        }
    }
}
