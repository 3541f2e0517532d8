//! The constructors (`new` from a set point, `from_reference` from a
//! generalised reference), `set_reference`, and the builders that change a
//! fresh agent (`with_initial_belief`, `with_initial_action`,
//! `with_learning_rates`).

use proc_macro2::TokenStream;
use quote::quote;

use super::super::plan::UpdatePlan;
use super::super::tokens::index;
use super::Cx;

/// `new`, `from_reference`, `set_reference` and the builders.
pub(super) fn constructors(cx: &Cx, plan: &UpdatePlan) -> TokenStream {
    let (private, ty, generic) = (&cx.private, &cx.ty, &cx.generic);
    let [n_, l_, np_, qp_, ld_] = [cx.n, cx.l, cx.np, cx.qp, cx.ld].map(index);
    let full_ = index(cx.role.full_table);
    let (init, on_reference) = (&plan.init, &plan.on_reference);
    quote! {
        /// An agent steering its belief to `set_point` (higher derivatives zero):
        /// `μ̃_ref = [set_point, 0, …]` and `ξ̃ = (D̃ − Ã) μ̃_ref`.
        pub fn new(set_point: [#ty; #n_]) -> Self {
            Self::from_reference(#private::set_point_reference(set_point))
        }

        /// An agent steering its belief to the generalised reference `μ̃_ref`.
        pub fn from_reference(reference: [#ty; #np_]) -> Self {
            let mut agent = Self {
                window: #private::SampleWindow::EMPTY,
                belief: [0.0; #np_],
                output: [0.0; #qp_],
                action: [0.0; #ld_],
                reference,
                prior: [0.0; #np_],
                rates: Self::DEFAULT_LEARNING_RATES,
                monitor: #private::FaultMonitor::NEW,
                held: [0.0; #l_],
                #init
            };
            agent.set_reference(reference);
            agent
        }

        /// Changes the generalised reference `μ̃_ref` (and so the prior ξ̃).
        pub fn set_reference(&mut self, reference: [#ty; #np_]) {
            Self::TABLES[#full_].state_error_operator.mul_into(&reference, &mut self.prior);
            #on_reference
            self.reference = reference;
        }

        /// Starts the belief at `μ = state` (higher orders zero), as listing B.9 does with x₀.
        pub fn with_initial_belief(mut self, state: [#ty; #n_]) -> Self {
            for (slot, x) in self.belief.iter_mut().zip(state) {
                *slot = x;
            }
            self
        }

        /// Starts the action at `u = action` (higher orders zero).
        pub fn with_initial_action(mut self, action: [#ty; #l_]) -> Self {
            for (slot, u) in self.action.iter_mut().zip(action) {
                *slot = u;
            }
            self
        }

        /// Uses `rates` instead of [`Self::DEFAULT_LEARNING_RATES`].
        pub fn with_learning_rates(mut self, rates: #private::LearningRates #generic) -> Self {
            self.set_learning_rates(rates);
            self
        }
    }
}
