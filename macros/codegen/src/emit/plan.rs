//! The update plan: the run-time state an update form adds to the generated
//! type, and how it is kept in step with the learning rates and the
//! reference. Its producers are the forms themselves: the controller's
//! transition form ([`controller::full_order`](super::controller)) and the
//! exact flow of either role; the factored form and an observer's forward
//! Euler add nothing ([`UpdatePlan::default`]).

use proc_macro2::TokenStream;

/// What an update form adds to the type, as tokens spliced into the items
/// that declare, construct and change it.
#[derive(Default)]
pub(super) struct UpdatePlan {
    /// Field declarations.
    pub fields: TokenStream,
    /// Field initialisers for the default learning rates.
    pub init: TokenStream,
    /// Statements run after the learning rates change (`self.rates` or
    /// `self.rate` holds the new ones).
    pub on_rates: TokenStream,
    /// Statements run after `self.prior` is formed for a new reference (a
    /// controller's only).
    pub on_reference: TokenStream,
}
