//! The constructor `new` (with `Default`, in [`traits`](super::traits)) and
//! the builders and setters of the initial estimate and the learning rate.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::plan::UpdatePlan;
use super::super::tokens::index;
use super::Cx;

/// `new`, `with_initial_state`, `with_learning_rate`, `learning_rate` and
/// `set_learning_rate`.
pub(super) fn constructors(cx: &Cx, plan: &UpdatePlan) -> TokenStream {
    let private = &cx.private;
    let [n_, qp_, ld_, size_] = [cx.n, cx.qp, cx.ld, cx.role.size].map(index);
    let input_init = if cx.role.known {
        quote! {
            inputs: #private::SampleWindow::EMPTY,
            input: [0.0; #ld_],
        }
    } else {
        TokenStream::new()
    };
    let new_doc = if cx.role.known {
        " An observer whose estimate starts at zero (x̃ = 0)."
    } else {
        " An observer whose estimate starts at zero (x̃ = 0, ṽ = 0), as the run-time observer's does."
    };
    let (plan_init, on_rates) = (&plan.init, &plan.on_rates);
    quote! {
        #[doc = #new_doc]
        pub fn new() -> Self {
            let state = [0.0; #size_];
            Self {
                outputs: #private::SampleWindow::EMPTY,
                #input_init
                filled: 0,
                state,
                initial: state,
                output: [0.0; #qp_],
                rate: Self::DEFAULT_LEARNING_RATE,
                monitor: #private::FaultMonitor::NEW,
                #plan_init
            }
        }

        /// Starts the state estimate at `x̂ = state` (higher orders zero).
        pub fn with_initial_state(mut self, state: [f64; #n_]) -> Self {
            for (slot, x) in self.initial.iter_mut().zip(state) {
                *slot = x;
            }
            self.state = self.initial;
            self
        }

        /// Uses learning rate `rate` instead of [`Self::DEFAULT_LEARNING_RATE`].
        pub fn with_learning_rate(mut self, rate: f64) -> Self {
            self.set_learning_rate(rate);
            self
        }

        /// The learning rate α in use.
        pub fn learning_rate(&self) -> f64 {
            self.rate
        }

        /// Changes the learning rate α from the next update on.
        pub fn set_learning_rate(&mut self, rate: f64) {
            self.rate = rate;
            #on_rates
        }
    }
}
