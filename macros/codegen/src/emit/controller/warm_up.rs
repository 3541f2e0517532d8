//! The warm-up update: perception and action at an order below the full one
//! (while the window fills), from that order's sparse tables. The window's
//! own warm-up (counting samples, raising the order, forming ỹ) is the
//! runtime's `SampleWindow`.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::tokens::index;
use super::Cx;

/// `update_warm_up`, out of line and cold.
pub(super) fn warm_up(cx: &Cx) -> TokenStream {
    let private = &cx.private;
    let [n_, l_] = [cx.n, cx.l].map(index);
    let scratch_len = cx.scratch_len();
    quote! {
        /// Perception and action at a warm-up order, from its sparse tables.
        /// Out of line and cold: it runs for the first few samples only, and
        /// keeping its code and stack frame out of [`step`](Self::step) keeps
        /// the full-order path lean.
        #[cold]
        #[inline(never)]
        fn update_warm_up(&mut self) {
            let mut scratch = [0.0; #scratch_len];
            let state = #private::AgentState {
                states: #n_,
                inputs: #l_,
                belief: &mut self.belief,
                action: &mut self.action,
                output: &self.output,
                reference: &self.reference,
                scratch: &mut scratch,
            };
            if let Some(tables) = Self::TABLES.get(self.window.table_index(&Self::TABLES)) {
                tables.update(state, self.rates, Self::SAMPLE_TIME);
            }
        }
    }
}
