//! `role: observer`: [`DerivedObserver`] → one self-contained observer type,
//! in the same files as a controller's.
//!
//! What it shares with the controller's emitter: the `Context`, the sample
//! windows and the extrapolation that replaces a missing or bad sample (the
//! runtime's `generated` module), the fault monitor, the correctly rounded
//! constants with `_EXACT` twins, the unrolled straight-line products in
//! which exact zeros are absent, and with `integrator: exponential` (the
//! observer's default) the flow matrix Ψ formed from `FLOW_PARTS` by the
//! runtime's `exponential` module, kept as an update plan. What differs:
//! there is no action, and no warm-up orders: while a window fills, its
//! generalised signal is the newest sample with zero derivatives
//! (`[y_k, 0, …]`, as the run-time observer of `activeinf-sim` forms it),
//! and the update always runs at the full orders p and d, so only their
//! matrices are derived and emitted. A generated observer computes in f64
//! (`scalar` is a controller's key).

mod accessors;
mod constants;
mod constructor;
mod step;
mod structure;
mod traits;
mod update;

use activeinf_exact::spec::ScalarType;
use activeinf_exact::{Matrix, Rational};
use proc_macro2::TokenStream;
use quote::quote;

use super::{constants as shared, tokens, Context, Sizes};
use crate::observer::DerivedObserver;

/// What only an observer's items read.
pub(crate) struct Role {
    /// `input: known`: the input is measured and embedded (ũ), not estimated.
    known: bool,
    /// Length N of the estimate ẑ.
    size: usize,
    /// The (known) input window's length in samples (0 for an unknown input).
    input_window: usize,
}

/// The context of an observer's item emitters.
type Cx<'a> = Context<'a, DerivedObserver, Role>;

impl<'a> Cx<'a> {
    fn observer(d: &'a DerivedObserver, runtime: Option<&syn::Path>) -> Self {
        let m = &d.matrices;
        let sizes = Sizes {
            states: m.states,
            outputs: m.outputs,
            inputs: m.inputs,
            order: m.order,
            input_order: m.input_order,
            window_len: d.output_stencil.window_len(),
        };
        let role = Role {
            known: d.known_input(),
            size: m.state_len(),
            input_window: d.input_difference.as_ref().map_or(0, |(s, _)| s.window_len()),
        };
        Context::new(d, runtime, sizes, ScalarType::F64, d.flow_generator.is_some(), role)
    }

    /// Samples until both windows are full.
    fn warm_up(&self) -> usize {
        self.w.max(self.role.input_window)
    }
}

/// Emits the observer type; its runtime items are those of the facade at
/// `runtime` ([`RuntimePath`](super::RuntimePath)).
pub fn emit(d: &DerivedObserver, runtime: Option<&syn::Path>) -> TokenStream {
    let cx = Cx::observer(d, runtime);
    let name = &d.invocation.name;
    let plan = update::plan(&cx);
    let structure = structure::structure(&cx, &plan);
    let constants = constants::constants(&cx);
    let constructors = constructor::constructors(&cx, &plan);
    let flow_matrix = update::flow_matrix(&cx);
    let step = step::step(&cx);
    let differentiate = update::differentiate(&cx);
    let rates = update::rates_of_change(&cx);
    let update = update::update(&cx);
    let accessors = accessors::accessors(&cx);
    let traits = traits::traits(&cx);
    quote! {
        #structure

        #[allow(clippy::excessive_precision, clippy::unreadable_literal, clippy::approx_constant)]
        impl #name {
            #constants

            #constructors

            #flow_matrix

            #step

            #differentiate

            #rates

            #update

            #accessors
        }

        #traits
    }
}

/// The correctly rounded f64 of `q` (a generated observer computes in f64).
pub(super) fn float(q: &Rational) -> TokenStream {
    tokens::float(q, ScalarType::F64)
}

/// [`tokens::linear`] in f64.
pub(super) fn linear(terms: impl IntoIterator<Item = (Rational, TokenStream)>) -> TokenStream {
    tokens::linear(terms, ScalarType::F64)
}

/// [`tokens::let_sum`] in f64.
pub(super) fn let_sum(var: &TokenStream, terms: impl IntoIterator<Item = (Rational, TokenStream)>) -> TokenStream {
    tokens::let_sum(var, terms, ScalarType::F64)
}

/// [`shared::const_matrix`] in f64.
pub(super) fn const_matrix(name: &str, doc: &str, m: &Matrix) -> TokenStream {
    shared::const_matrix(ScalarType::F64, name, doc, m)
}
