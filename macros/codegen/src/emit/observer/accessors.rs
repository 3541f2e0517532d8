//! The accessors: the estimate, ỹ (and ũ or the input estimate), the
//! counters, the fault, `reset` and the divergence bound.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::monitor::divergence_bound_methods;
use super::super::tokens::index;
use super::Cx;

/// The estimate, ỹ, the counters and the bound.
pub(super) fn accessors(cx: &Cx) -> TokenStream {
    let divergence_bound = divergence_bound_methods(&quote!(f64), "samples and the estimate");
    let [n_, l_, np_, qp_, ld_, size_] = [cx.n, cx.l, cx.np, cx.qp, cx.ld, cx.role.size].map(index);
    let private = &cx.private;
    let input = if cx.role.known {
        quote! {
            /// The generalised input ũ formed from the input window at the last update.
            pub fn generalised_input(&self) -> &[f64; #ld_] {
                &self.input
            }
        }
    } else {
        let np = cx.np;
        quote! {
            /// The input estimate v̂ = ṽ⁽⁰⁾.
            pub fn input(&self) -> [f64; #l_] {
                #private::leading(self.state.get(#np..).unwrap_or(&[]))
            }

            /// The generalised input estimate ṽ (derivative-major: entry `k·l + i` is `v_i^(k)`).
            pub fn generalised_input(&self) -> [f64; #ld_] {
                #private::leading(self.state.get(#np..).unwrap_or(&[]))
            }
        }
    };
    let reset_input = if cx.role.known {
        quote! {
            self.inputs = #private::SampleWindow::EMPTY;
            self.input = [0.0; #ld_];
        }
    } else {
        TokenStream::new()
    };
    quote! {
        /// The state estimate x̂ = x̃⁽⁰⁾.
        pub fn state(&self) -> [f64; #n_] {
            #private::leading(&self.state)
        }

        /// The generalised state estimate x̃ (derivative-major: entry `k·n + i` is `x_i^(k)`).
        pub fn generalised_state(&self) -> [f64; #np_] {
            #private::leading(&self.state)
        }

        /// The whole estimate ẑ: x̃, then for an unknown input ṽ.
        pub fn estimate(&self) -> &[f64; #size_] {
            &self.state
        }

        #input

        /// The generalised output ỹ of the last update.
        pub fn generalised_output(&self) -> &[f64; #qp_] {
            &self.output
        }

        /// Whether both windows are full, so that ỹ (and ũ) have every order.
        pub fn windows_full(&self) -> bool {
            self.filled >= Self::WARM_UP
        }

        /// The fault, if the observer keeps its last estimate that passed the check: what the
        /// check found and at which sample. `None` until then and after [`reset`](Self::reset).
        pub fn fault(&self) -> Option<#private::Fault> {
            self.monitor.fault()
        }

        /// Samples that were missing or had a bad component, since construction or the last
        /// [`reset`](Self::reset).
        pub fn missing_samples(&self) -> u64 {
            self.monitor.missing_samples()
        }

        /// Back to a freshly made observer with the same initial estimate, learning rate and
        /// divergence bound: empty windows, no fault. What depends on the rate alone (the
        /// flow matrix) is kept, so a reset costs no more than a step.
        pub fn reset(&mut self) {
            self.outputs = #private::SampleWindow::EMPTY;
            #reset_input
            self.filled = 0;
            self.state = self.initial;
            self.output = [0.0; #qp_];
            self.monitor.reset();
        }

        #divergence_bound
    }
}
