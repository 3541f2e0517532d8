//! `Default` and the runtime's observer traits.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::tokens::index;
use super::Cx;

/// `impl Default` and `impl activeinf::runtime::Observer`.
pub(super) fn traits(cx: &Cx) -> TokenStream {
    let (name, private) = (&cx.d.invocation.name, &cx.private);
    let [n_, np_] = [cx.n, cx.np].map(index);
    let known = cx.role.known;
    let (observe, missing, input) = if known {
        (
            quote!(self.observe(#private::sample(y), #private::sample(u));),
            quote!(self.observe_missing(#private::sample(u));),
            quote!(&self.input),
        )
    } else {
        let np = cx.np;
        (
            quote!(self.observe(#private::sample(y));),
            quote!(self.observe_missing();),
            quote!(self.state.get(#np..).unwrap_or(&[])),
        )
    };
    quote! {
        impl ::core::default::Default for #name {
            fn default() -> Self {
                Self::new()
            }
        }

        impl #private::Observer for #name {
            fn outputs(&self) -> usize {
                Self::OUTPUTS
            }
            fn inputs(&self) -> usize {
                Self::INPUTS
            }
            fn known_input(&self) -> bool {
                Self::KNOWN_INPUT
            }
            #[allow(unused_variables)]
            fn observe(&mut self, y: &[f64], u: &[f64]) {
                #observe
            }
            #[allow(unused_variables)]
            fn observe_missing(&mut self, u: &[f64]) {
                #missing
            }
            fn state(&self) -> &[f64] {
                self.state.get(..#n_).unwrap_or(&[])
            }
            fn generalised_state(&self) -> &[f64] {
                self.state.get(..#np_).unwrap_or(&[])
            }
            fn generalised_input(&self) -> &[f64] {
                #input
            }
            fn missing_samples(&self) -> u64 {
                self.monitor.missing_samples()
            }
            fn fault(&self) -> Option<#private::Fault> {
                self.monitor.fault()
            }
            fn reset(&mut self) {
                Self::reset(self);
            }
        }
    }
}
