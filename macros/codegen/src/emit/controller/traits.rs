//! The implementations of the runtime's `Controller` and `Agent` traits:
//! slices in and out, forwarded to the inherent methods.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::tokens::index;
use super::Cx;

/// `impl Controller for Name` and `impl Agent for Name`.
pub(super) fn traits(cx: &Cx) -> TokenStream {
    let (private, ty, generic) = (&cx.private, &cx.ty, &cx.generic);
    let name = &cx.d.model.name;
    let [n_, q_, l_, p_, w_] = [cx.n, cx.q, cx.l, cx.p, cx.w].map(index);
    quote! {
        impl #private::Controller #generic for #name {
            fn outputs(&self) -> usize {
                #q_
            }
            fn inputs(&self) -> usize {
                #l_
            }
            fn step(&mut self, y: &[#ty], action: &mut [#ty]) {
                // The inherent step, whose full-order path keeps ỹ in registers.
                let u = #name::step(self, #private::sample(y));
                for (slot, u) in action.iter_mut().zip(u) {
                    *slot = u;
                }
            }
            fn step_missing(&mut self, action: &mut [#ty]) {
                #private::step_missing(self, action);
            }
            fn try_step(&mut self, y: &[#ty], action: &mut [#ty]) -> Result<(), #private::Rejected #generic> {
                #private::try_step(self, y, action)
            }
            fn missing_samples(&self) -> u64 {
                self.monitor.missing_samples()
            }
            fn fault(&self) -> Option<#private::Fault #generic> {
                self.monitor.fault()
            }
            fn reset(&mut self) {
                #name::reset(self);
            }
        }

        impl #private::Agent #generic for #name {
            fn dimensions(&self) -> #private::Dimensions {
                #private::Dimensions { states: #n_, outputs: #q_, inputs: #l_, order: #p_, window_len: #w_ }
            }
            fn observe(&mut self, y: &[#ty]) {
                #name::observe(self, #private::sample(y));
            }
            fn observe_generalised(&mut self, y: &[#ty], order: usize) {
                self.window.set_order(order, &Self::TABLES);
                if #private::observe_generalised(&mut self.output, y, self.monitor.bound()) {
                    self.monitor.count_missing();
                }
            }
            fn observe_missing(&mut self) {
                #name::observe_missing(self);
            }
            fn divergence_bound(&self) -> #ty {
                self.monitor.bound()
            }
            fn set_divergence_bound(&mut self, bound: #ty) {
                self.monitor.set_bound(bound);
            }
            fn update(&mut self) {
                #name::update(self);
            }
            fn belief(&self) -> &[#ty] {
                &self.belief
            }
            fn generalised_output(&self) -> &[#ty] {
                &self.output
            }
            fn generalised_action(&self) -> &[#ty] {
                &self.action
            }
            fn free_energy(&self) -> #ty {
                #name::free_energy(self)
            }
            fn active_order(&self) -> usize {
                self.window.order()
            }
            fn learning_rates(&self) -> #private::LearningRates #generic {
                self.rates
            }
            fn set_learning_rates(&mut self, rates: #private::LearningRates #generic) {
                #name::set_learning_rates(self, rates);
            }
        }
    }
}
