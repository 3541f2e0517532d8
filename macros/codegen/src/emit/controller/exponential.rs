//! `integrator: exponential`: every order's update is the exact flow of its
//! linear dynamics with ỹ held over the sample, `z ← z + Ψ (J z + c)` over
//! `z = [μ̃; ũ]`. The generator `J = base + α_μ perception + α_u action` of
//! each order is emitted correctly rounded from its exact parts
//! (`FLOW_PARTS`); `Ψ = ∫₀ʰ e^{Jτ} dτ` is formed from them in f64 by the
//! runtime at construction and whenever the rates change (`flows`), and
//! the rates of change `J z + c` come from the order's sparse tables, as the
//! warm-up path's do. Nothing of the forward-Euler path is emitted.

use activeinf_exact::spec::ScalarType;
use activeinf_exact::Rational;
use proc_macro2::TokenStream;
use quote::quote;

use super::super::constants::{exact_string, flow_parts};
use super::super::plan::UpdatePlan;
use super::super::tokens::{float, index};
use super::Cx;

/// Side of `[μ̃; ũ]` at the full order.
fn size(cx: &Cx) -> usize {
    cx.np + cx.ld
}

/// The flow matrices the agent keeps, one per order.
pub(super) fn plan(cx: &Cx) -> UpdatePlan {
    let [size_, orders_] = [size(cx), cx.role.tables].map(index);
    UpdatePlan {
        fields: quote! {
            /// `Ψ = ∫₀ʰ e^{Jτ} dτ` of every order the agent runs at, for the current learning rates.
            flows: [[[f64; #size_]; #size_]; #orders_],
        },
        init: quote!(flows: Self::flows(Self::DEFAULT_LEARNING_RATES),),
        on_rates: quote!(self.flows = Self::flows(rates);),
        on_reference: TokenStream::new(),
    }
}

/// `FLOW_PARTS` and its exact twin.
pub(super) fn constants(cx: &Cx) -> TokenStream {
    let [size_, orders_] = [size(cx), cx.role.tables].map(index);
    let parts = |entry: &dyn Fn(&Rational) -> TokenStream| {
        let orders = cx.d.flow_generators.iter().map(|g| flow_parts(g, entry));
        quote!([#(#orders),*])
    };
    // `scalar: f32` runs forward Euler only (the spec refuses the exact flow), so these are f64.
    let floats = parts(&|q| float(q, ScalarType::F64));
    let strings = parts(&exact_string);
    quote! {
        /// The generator `J = base + α_μ perception + α_u action` of the update of every order the
        /// agent runs at (those of [`Self::TABLE_ORDERS`])
        /// `z' = J z + c` over `z = [μ̃; ũ]` (full-order layout, zeros above the order):
        /// `base` is `D̃`, `perception` is `−K` in μ̃'s rows, `action` is `G̃ᵀΠ_zC̃` in ũ's rows.
        /// Each entry is the correctly rounded f64 of [`Self::FLOW_PARTS_EXACT`].
        pub const FLOW_PARTS: [[[[f64; #size_]; #size_]; 3]; #orders_] = #floats;
        /// The exact entries of [`Self::FLOW_PARTS`].
        pub const FLOW_PARTS_EXACT: [[[[&'static str; #size_]; #size_]; 3]; #orders_] = #strings;
    }
}

/// `flows` and `update_exponential`.
pub(super) fn items(cx: &Cx) -> TokenStream {
    let private = &cx.private;
    let [n_, q_, l_, size_, double_, orders_] = [cx.n, cx.q, cx.l, size(cx), 2 * size(cx), cx.role.tables].map(index);
    let p_ = index(cx.p);
    quote! {
        /// `Ψ = ∫₀ʰ e^{Jτ} dτ` of every order at `rates`, formed in f64 from
        /// [`Self::FLOW_PARTS`] by scaling and squaring (the runtime's `exponential` module).
        pub fn flows(rates: #private::LearningRates) -> [[[f64; #size_]; #size_]; #orders_] {
            let mut flows = [[[0.0; #size_]; #size_]; #orders_];
            for (flow, parts) in flows.iter_mut().zip(Self::FLOW_PARTS.iter()) {
                *flow = #private::flow_of_parts::<#size_, #double_>(parts, rates, Self::SAMPLE_TIME);
            }
            flows
        }

        /// Perception and action at the active order as the exact flow of their linear
        /// dynamics over the sample with ỹ held: `z ← z + Ψ (J z + c)`.
        fn update_exponential(&mut self) {
            let mut scratch = [0.0; #private::OrderTables::exponential_scratch_len(#n_, #q_, #l_, #p_)];
            let order = self.window.table_index(&Self::TABLES);
            let state = #private::AgentState {
                states: #n_,
                inputs: #l_,
                belief: &mut self.belief,
                action: &mut self.action,
                output: &self.output,
                reference: &self.reference,
                scratch: &mut scratch,
            };
            if let (Some(tables), Some(flow)) = (Self::TABLES.get(order), self.flows.get(order)) {
                tables.update_exponential(state, self.rates, flow.as_flattened());
            }
        }
    }
}
