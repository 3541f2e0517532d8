//! The accessors: the fault, the counters, `reset`, the divergence bound,
//! the belief, ỹ, ũ and the action between samples, the reference, the
//! active order, the free energy and the learning rates.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::monitor::divergence_bound_methods;
use super::super::plan::UpdatePlan;
use super::super::tokens::index;
use super::Cx;

/// The accessors, `reset` and the learning rates.
pub(super) fn accessors(cx: &Cx, plan: &UpdatePlan) -> TokenStream {
    let divergence_bound = divergence_bound_methods(&cx.ty, "output samples, belief and action");
    let (private, ty, generic) = (&cx.private, &cx.ty, &cx.generic);
    let [n_, q_, l_, np_, qp_, ld_] = [cx.n, cx.q, cx.l, cx.np, cx.qp, cx.ld].map(index);
    let full_ = index(cx.role.full_table);
    let scratch_len = cx.scratch_len();
    let on_rates = &plan.on_rates;
    quote! {
        /// The fault, if the agent holds its last finite action: what the check
        /// found and at which sample. `None` until then and after [`reset`](Self::reset).
        pub fn fault(&self) -> Option<#private::Fault #generic> {
            self.monitor.fault()
        }

        /// Samples that were missing or had a bad component, since construction or
        /// the last [`reset`](Self::reset).
        pub fn missing_samples(&self) -> u64 {
            self.monitor.missing_samples()
        }

        /// Back to a freshly made agent with the same reference, learning rates and
        /// divergence bound: empty window, zero belief and action, no fault.
        pub fn reset(&mut self) {
            // The reference, the rates and what is formed from them (the prior, the transition
            // matrix or the flows) are those of the fresh agent already; forming them again
            // would redo the exponentials of every order.
            self.window = #private::SampleWindow::EMPTY;
            self.belief = [0.0; #np_];
            self.output = [0.0; #qp_];
            self.action = [0.0; #ld_];
            self.held = [0.0; #l_];
            self.monitor.reset();
        }

        #divergence_bound

        /// The belief μ̃ (derivative-major: entry `d·n + i` is `μ_i^(d)`).
        pub fn belief(&self) -> &[#ty; #np_] {
            &self.belief
        }

        /// The generalised output ỹ of the last observation.
        pub fn generalised_output(&self) -> &[#ty; #qp_] {
            &self.output
        }

        /// The generalised action ũ; the plant receives its first l entries.
        pub fn generalised_action(&self) -> &[#ty; #ld_] {
            &self.action
        }

        /// The action `τ` seconds after the last update as the Taylor expansion of
        /// the generalised action, `u(t+τ) = Σ_k ũ⁽ᵏ⁾ τ^k/k!`: to deliver ũ's higher
        /// orders to an actuator between samples (thesis §5.4, "input
        /// incompatibility"). `action_at(0.0)` is the `u` that [`step`](Self::step)
        /// returns.
        pub fn action_at(&self, tau: #ty) -> [#ty; #l_] {
            #private::action_at(&self.action, &Self::INVERSE_FACTORIALS, tau)
        }

        /// The generalised reference μ̃_ref.
        pub fn reference(&self) -> &[#ty; #np_] {
            &self.reference
        }

        /// The embedding order in use (it grows while the window fills).
        pub fn active_order(&self) -> usize {
            self.window.order()
        }

        /// Free energy (eq. 5.3) of the current belief and the last ỹ at the active order.
        pub fn free_energy(&self) -> #ty {
            let mut scratch = [0.0; #scratch_len];
            // The index is always in range; the full order's table stands in for one that was not.
            Self::TABLES.get(self.window.table_index(&Self::TABLES)).unwrap_or(&Self::TABLES[#full_])
                .free_energy(&self.belief, &self.output, &self.reference, #n_, #q_, &mut scratch)
        }

        /// The learning rates in use.
        pub fn learning_rates(&self) -> #private::LearningRates #generic {
            self.rates
        }

        /// Changes the learning rates from the next update on.
        pub fn set_learning_rates(&mut self, rates: #private::LearningRates #generic) {
            self.rates = rates;
            #on_rates
        }
    }
}
