//! The fault monitor's items that an agent and an observer share.

use proc_macro2::TokenStream;
use quote::quote;

/// `divergence_bound`, `set_divergence_bound` and `with_divergence_bound` of
/// a type whose `monitor` is the runtime's `FaultMonitor` over `ty`, the
/// bound that `guarded` must stay within: an agent's and an observer's alike.
pub(super) fn divergence_bound_methods(ty: &TokenStream, guarded: &str) -> TokenStream {
    let doc = format!(
        " The bound that {guarded} must stay within (`activeinf::runtime::agent::DEFAULT_DIVERGENCE_BOUND`, \
         1e12, unless changed)."
    );
    quote! {
        #[doc = #doc]
        pub fn divergence_bound(&self) -> #ty {
            self.monitor.bound()
        }

        /// Changes the divergence bound (NaN or a bound that is not positive means the default).
        pub fn set_divergence_bound(&mut self, bound: #ty) {
            self.monitor.set_bound(bound);
        }

        /// Uses divergence bound `bound` (see [`set_divergence_bound`](Self::set_divergence_bound)).
        pub fn with_divergence_bound(mut self, bound: #ty) -> Self {
            self.set_divergence_bound(bound);
            self
        }
    }
}
