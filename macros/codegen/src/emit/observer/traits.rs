//! `Default` and the runtime's observer traits: `Observer`, and by the
//! input `KnownInputObserver` or `HiddenCauseObserver`.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::tokens::index;
use super::Cx;

/// `impl Default`, `impl Observer` and the trait of the observer's input.
pub(super) fn traits(cx: &Cx) -> TokenStream {
    let (name, private, ty, generic) = (&cx.d.invocation.name, &cx.private, &cx.ty, &cx.generic);
    let [n_, np_] = [cx.n, cx.np].map(index);
    let by_input = if cx.role.known { known_input(cx) } else { hidden_cause(cx) };
    quote! {
        impl ::core::default::Default for #name {
            fn default() -> Self {
                Self::new()
            }
        }

        impl #private::Observer #generic for #name {
            fn outputs(&self) -> usize {
                Self::OUTPUTS
            }
            fn inputs(&self) -> usize {
                Self::INPUTS
            }
            fn state(&self) -> &[#ty] {
                self.state.get(..#n_).unwrap_or(&[])
            }
            fn generalised_state(&self) -> &[#ty] {
                self.state.get(..#np_).unwrap_or(&[])
            }
            fn missing_samples(&self) -> u64 {
                self.monitor.missing_samples()
            }
            fn fault(&self) -> Option<#private::Fault #generic> {
                self.monitor.fault()
            }
            fn reset(&mut self) {
                Self::reset(self);
            }
        }

        #by_input
    }
}

/// `impl KnownInputObserver`: `y` and the measured `u` every sample.
fn known_input(cx: &Cx) -> TokenStream {
    let (name, private, ty, generic) = (&cx.d.invocation.name, &cx.private, &cx.ty, &cx.generic);
    quote! {
        impl #private::KnownInputObserver #generic for #name {
            fn observe(&mut self, y: &[#ty], u: &[#ty]) {
                self.observe(#private::sample(y), #private::sample(u));
            }
            fn observe_missing(&mut self, u: &[#ty]) {
                self.observe_missing(#private::sample(u));
            }
            fn generalised_input(&self) -> &[#ty] {
                &self.input
            }
        }
    }
}

/// `impl HiddenCauseObserver`: `y` alone, the input estimated in ẑ after x̃.
fn hidden_cause(cx: &Cx) -> TokenStream {
    let (name, private, ty, generic) = (&cx.d.invocation.name, &cx.private, &cx.ty, &cx.generic);
    let [np_, input_end_] = [cx.np, cx.np + cx.l].map(index);
    quote! {
        impl #private::HiddenCauseObserver #generic for #name {
            fn observe(&mut self, y: &[#ty]) {
                self.observe(#private::sample(y));
            }
            fn observe_missing(&mut self) {
                self.observe_missing();
            }
            fn input(&self) -> &[#ty] {
                self.state.get(#np_..#input_end_).unwrap_or(&[])
            }
            fn generalised_input(&self) -> &[#ty] {
                self.state.get(#np_..).unwrap_or(&[])
            }
        }
    }
}
