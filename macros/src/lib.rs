//! The `activeinf!` procedural macro. All the work happens in
//! [`activeinf_codegen`]; this crate only moves tokens across the
//! proc-macro boundary. Use it through the `activeinf` crate.

use proc_macro::TokenStream;

/// Generates an Active Inference agent type; see the `activeinf` crate docs
/// for the input syntax. An invocation with errors expands to them and a
/// stub of its type, so that the type's uses elsewhere report nothing more.
#[proc_macro]
pub fn activeinf(input: TokenStream) -> TokenStream {
    activeinf_codegen::expand(input.into()).into()
}
