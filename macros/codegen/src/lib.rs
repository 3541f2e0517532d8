//! Code generation behind the `activeinf!` macro, as a plain library so that
//! it can be unit-tested and used by the `activeinf expand` command.
//!
//! Data flows one way: tokens → [`parse::Spec`] (syntax) → [`validate::Model`]
//! (an [`activeinf_exact::spec::AgentSpec`], checked by its one checker) →
//! [`derive::Derived`] (exact matrices) → [`verify`] (exact proof obligations)
//! → [`cost`] (the update form and its multiply-adds) → [`emit`] (tokens,
//! item by item). An observer (`role: observer`) takes its own path after
//! validation: [`observer`] derives and verifies it, [`emit::observer`]
//! emits it. An invocation with errors emits them and a stub of its type
//! ([`emit::stub`]), so that its later uses add no errors of their own.

pub mod cost;
pub mod derive;
pub mod emit;
pub mod flow_check;
pub mod observer;
pub mod parse;
pub mod validate;
pub mod verify;

use proc_macro2::TokenStream;

/// Expands one `activeinf!` invocation body into the generated agent, or the
/// spanned errors that stopped it.
pub fn try_expand(input: TokenStream) -> syn::Result<TokenStream> {
    try_expand_with(input, None)
}

/// [`try_expand`] with the generated code's runtime items under
/// `runtime_path::__private` instead of `::activeinf::__private` (see
/// [`emit::RuntimePath`]); the argument overrides the invocation's own
/// `crate: path`, and `None` leaves it in force.
pub fn try_expand_with(input: TokenStream, runtime_path: Option<&syn::Path>) -> syn::Result<TokenStream> {
    // The argument overrides the invocation's own `crate: path`.
    match validate::validate_invocation(parse::parse(input)?)? {
        validate::Invocation::Controller(mut model) => {
            let declared = model.runtime_path.take();
            let derived = derive_and_verify(model)?;
            Ok(emit::controller::emit(&derived, runtime_path.or(declared.as_ref())))
        }
        validate::Invocation::Observer(mut invocation) => {
            let declared = invocation.runtime_path.take();
            let derived = observer::derive(invocation)?;
            observer::verify(&derived)?;
            Ok(emit::observer::emit(&derived, runtime_path.or(declared.as_ref())))
        }
    }
}

/// Parses, validates, derives and verifies a controller, without emitting.
pub fn derive_from_tokens(input: TokenStream) -> syn::Result<derive::Derived> {
    derive_and_verify(validate::validate(parse::parse(input)?)?)
}

fn derive_and_verify(model: validate::Model) -> syn::Result<derive::Derived> {
    let derived = derive::derive(model)?;
    verify::verify(&derived)?;
    Ok(derived)
}

/// Like [`try_expand`], but errors become `compile_error!` invocations,
/// followed by a stub of the type ([`emit::stub`]) so that the crate's
/// other uses of it report nothing more.
pub fn expand(input: TokenStream) -> TokenStream {
    try_expand(input.clone()).unwrap_or_else(|error| {
        let mut tokens = error.into_compile_error();
        let declared = declared_runtime_path(&input);
        tokens.extend(emit::stub::stub(input, declared.as_ref()));
        tokens
    })
}

/// The `crate: path` of an invocation that parses, for the stub after an
/// error elsewhere in it.
fn declared_runtime_path(input: &TokenStream) -> Option<syn::Path> {
    let spec = parse::parse(input.clone()).ok()?;
    spec.fields.into_iter().find(|field| field.key == "crate").and_then(|field| match field.value {
        parse::Value::Path(path) => Some(path),
        _ => None,
    })
}
