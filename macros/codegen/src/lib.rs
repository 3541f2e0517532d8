//! Code generation behind `activeinf!` (work in progress).
use proc_macro2::TokenStream;

/// Expands one `activeinf!` invocation body into the generated agent, or the
/// spanned errors that stopped it.
pub fn try_expand(input: TokenStream) -> syn::Result<TokenStream> {
    Err(syn::Error::new(proc_macro2::Span::call_site(), format!("not implemented yet: {}", input.is_empty())))
}

/// Like [`try_expand`], but errors become `compile_error!` invocations.
pub fn expand(input: TokenStream) -> TokenStream {
    try_expand(input).unwrap_or_else(syn::Error::into_compile_error)
}
