//! The implementations of the runtime's `Controller` and `Agent` traits:
//! slices in and out, forwarded to the inherent methods.

use proc_macro2::TokenStream;
use quote::quote;

use super::tokens::index;
use super::Context;

/// `impl Controller for Name` and `impl Agent for Name`.
pub(super) fn agent_impl(cx: &Context) -> TokenStream {
    let private = &cx.private;
    let name = &cx.d.model.name;
    let [n_, q_, l_, p_, w_, qp_] = [cx.n, cx.q, cx.l, cx.p, cx.w, cx.qp].map(index);
    quote! {
        impl #private::Controller for #name {
            fn outputs(&self) -> usize {
                #q_
            }
            fn inputs(&self) -> usize {
                #l_
            }
            fn step(&mut self, y: &[f64], action: &mut [f64]) {
                #private::step(self, y, action);
            }
        }

        impl #private::Agent for #name {
            fn dimensions(&self) -> #private::Dimensions {
                #private::Dimensions { states: #n_, outputs: #q_, inputs: #l_, order: #p_, window_len: #w_ }
            }
            fn observe(&mut self, y: &[f64]) {
                #name::observe(self, #private::leading(y));
            }
            fn observe_generalised(&mut self, y: &[f64], order: usize) {
                self.window.set_order(order, &Self::TABLES);
                self.output.copy_from_slice(&y[..#qp_]);
            }
            fn update(&mut self) {
                #name::update(self);
            }
            fn belief(&self) -> &[f64] {
                &self.belief
            }
            fn generalised_output(&self) -> &[f64] {
                &self.output
            }
            fn generalised_action(&self) -> &[f64] {
                &self.action
            }
            fn free_energy(&self) -> f64 {
                #name::free_energy(self)
            }
            fn active_order(&self) -> usize {
                self.window.order()
            }
            fn learning_rates(&self) -> #private::LearningRates {
                self.rates
            }
            fn set_learning_rates(&mut self, rates: #private::LearningRates) {
                #name::set_learning_rates(self, rates);
            }
        }
    }
}
