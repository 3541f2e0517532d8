//! `update`: one sample of perception and action at the active order, the
//! projection onto the input limits, and the check of the new state, whose
//! failure takes the fault path (`hold`).

use proc_macro2::TokenStream;
use quote::quote;

use super::super::tokens::index;
use super::Cx;

/// `update`: the step at the active order, then, with input limits, the
/// projection of the action onto them (the runtime's `clamp_action`).
pub(super) fn update(cx: &Cx) -> TokenStream {
    let private = &cx.private;
    let [l_, p_, np_, qp_, ld_] = [cx.l, cx.p, cx.np, cx.qp, cx.ld].map(index);
    let (doc, step) = if cx.exponential {
        (
            "One sample of perception (eq. 5.4) and action (eq. 5.5) as the exact flow of their linear dynamics \
             with ỹ held over the sample (`integrator: exponential`)",
            quote! { self.update_exponential(); },
        )
    } else {
        (
            "One forward-Euler step of perception (eq. 5.4) and action (eq. 5.5)",
            quote! {
                if self.window.order() == #p_ {
                    self.update_full();
                } else {
                    self.update_warm_up();
                }
            },
        )
    };
    let (limits_doc, clamp) = match &cx.d.model.input_limits {
        None => ("", quote!()),
        Some(_) => (
            ", then the action projected onto [`Self::INPUT_LIMITS`] (an input whose ũ⁽⁰⁾ left them is put back on \
             the limit and its higher orders zeroed)",
            quote! {
                let [min, max] = &Self::INPUT_LIMITS;
                #private::clamp_action(&mut self.action, #l_, min, max);
            },
        ),
    };
    let doc = format!(
        " {doc}{limits_doc}, then the check of the new belief and action: if an entry is not finite or beyond the \
         divergence bound, the agent records the [`fault`](Self::fault), starts afresh and holds the last action \
         that passed the check; while it holds, `update` does nothing."
    );
    quote! {
        #[doc = #doc]
        pub fn update(&mut self) {
            if self.monitor.fault().is_none() {
                self.advance();
            }
        }

        /// [`update`](Self::update) of an agent that does not hold its action.
        #[inline(always)]
        fn advance(&mut self) {
            self.held = #private::leading(&self.action);
            #step
            #clamp
            let bound = self.monitor.bound();
            if !(#private::all_within(&self.belief, bound) & #private::all_within(&self.action, bound)) {
                self.hold();
            }
            self.monitor.count_sample();
        }

        /// The fault path: records it, clears the state (so nothing
        /// non-finite stays in it) and restores the held action.
        #[cold]
        #[inline(never)]
        fn hold(&mut self) {
            self.monitor.trip(&[(#private::Quantity::Belief, &self.belief), (#private::Quantity::Action, &self.action)]);
            self.window = #private::SampleWindow::EMPTY;
            self.belief = [0.0; #np_];
            self.output = [0.0; #qp_];
            self.action = [0.0; #ld_];
            for (u, held) in self.action.iter_mut().zip(self.held) {
                *u = held;
            }
        }
    }
}
