//! What an invocation with errors emits beside its `compile_error!`s: a
//! stub of the type it would have generated, so that the rest of the crate
//! still finds the type, its constructors, its usual methods and constants
//! and its runtime traits, and the only errors reported are the
//! invocation's own.
//!
//! The stub is a struct with the type's name, visibility and doc comments
//! (inhabited, so that code using it is not reported unreachable). Its items have the generated type's names; a method's
//! arguments are generic (any value is accepted: their sizes may be what
//! the error is about), its results have the generated type's shapes, with
//! the plant's sizes when its matrices can be read and 1 otherwise. Bodies
//! never run: the crate does not compile while the invocation has an error.

use proc_macro2::TokenStream;
use quote::quote;
use syn::parse::{ParseStream, Parser};
use syn::{Attribute, Ident, Visibility};

use super::private_path;
use super::tokens::index;
use crate::parse::{self, ListItem, Value};

/// What the stub is built from: what could be read of the invocation.
struct Header {
    attrs: Vec<Attribute>,
    vis: Visibility,
    name: Ident,
}

/// What the stub's items need to know of the model, read where it can be.
struct Shape {
    observer: bool,
    known_input: bool,
    f32: bool,
    /// Rows of A, rows of C and columns of B; 1 where they cannot be read.
    n: usize,
    q: usize,
    l: usize,
}

/// The stub of the type an invocation with errors names, or nothing when
/// not even its name can be read. Its runtime items are under the facade at
/// `runtime` ([`RuntimePath`](super::RuntimePath)).
pub fn stub(input: TokenStream, runtime: Option<&syn::Path>) -> TokenStream {
    let Ok(header) = header.parse2(input.clone()) else {
        return TokenStream::new();
    };
    let shape = shape(input);
    let private = private_path(runtime);
    let Header { attrs, vis, name } = &header;
    let items = if shape.observer { observer_items(&shape, &private) } else { controller_items(&shape, &private) };
    let traits =
        if shape.observer { observer_traits(name, &shape, &private) } else { agent_traits(name, &shape, &private) };
    let docs = attrs.iter().filter(|a| a.path().is_ident("doc"));
    quote! {
        #(#docs)*
        #[derive(Debug, Clone)]
        #[allow(dead_code, missing_docs, unused_variables, clippy::all)]
        #vis struct #name {
            stub: (),
        }

        #[allow(dead_code, missing_docs, unused_variables, clippy::all)]
        impl #name {
            #items
        }

        #traits
    }
}

/// `attribute* visibility Ident`, ignoring what follows.
fn header(input: ParseStream) -> syn::Result<Header> {
    let attrs = input.call(Attribute::parse_outer)?;
    let vis = input.parse()?;
    let name = input.parse()?;
    input.parse::<TokenStream>()?;
    Ok(Header { attrs, vis, name })
}

/// The role, input, scalar and plant sizes as far as the invocation's
/// syntax gives them.
fn shape(input: TokenStream) -> Shape {
    let mut shape = Shape { observer: false, known_input: true, f32: false, n: 1, q: 1, l: 1 };
    let Ok(spec) = parse::parse(input) else {
        return shape;
    };
    for field in &spec.fields {
        match (field.key.to_string().as_str(), &field.value) {
            ("role", Value::Ident(role)) => shape.observer = role == "observer",
            ("input", Value::Ident(input)) => shape.known_input = input != "unknown",
            ("scalar", Value::Ident(scalar)) => shape.f32 = scalar == "f32",
            ("plant", Value::Block { fields, .. }) => {
                for matrix in fields {
                    let size = match &matrix.value {
                        Value::List(list) => matrix_size(&list.items),
                        _ => None,
                    };
                    match (matrix.key.to_string().as_str(), size) {
                        ("A", Some((rows, _))) => shape.n = rows,
                        ("B", Some((_, cols))) => shape.l = cols,
                        ("C", Some((rows, _))) => shape.q = rows,
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }
    shape
}

/// Rows and columns of a matrix written as a non-empty list of rows.
fn matrix_size(items: &[ListItem]) -> Option<(usize, usize)> {
    match items.first()? {
        ListItem::Row { entries, .. } if !entries.is_empty() => Some((items.len(), entries.len())),
        _ => None,
    }
}

/// The body of every stub function: the crate does not compile, so it never
/// runs.
fn never() -> TokenStream {
    quote!(::core::unreachable!("the invocation of `activeinf!` has errors"))
}

/// The scalar type and the runtime types' generic arguments for it.
fn scalar(shape: &Shape) -> (TokenStream, TokenStream) {
    if shape.f32 {
        (quote!(f32), quote!(<f32>))
    } else {
        (quote!(f64), TokenStream::new())
    }
}

/// An agent's constants, constructors, builders, stepping and accessors.
fn controller_items(shape: &Shape, private: &TokenStream) -> TokenStream {
    let (ty, generic) = scalar(shape);
    let [n_, q_, l_] = [shape.n, shape.q, shape.l].map(index);
    let never = never();
    quote! {
        pub const STATES: usize = #n_;
        pub const OUTPUTS: usize = #q_;
        pub const INPUTS: usize = #l_;
        pub const EMBEDDING_ORDER: usize = 0;
        pub const ACCURACY: usize = 0;
        pub const STENCIL: &'static str = "";
        pub const WINDOW_LEN: usize = 0;
        pub const SAMPLE_TIME: #ty = 0.0;
        pub const SAMPLE_TIME_EXACT: &'static str = "";
        pub const MULTIPLY_ADDS: usize = 0;
        pub const UPDATE_FORM: &'static str = "";
        pub const DEFAULT_LEARNING_RATES: #private::LearningRates #generic =
            #private::LearningRates { perception: 0.0, action: 0.0 };
        pub fn new<T>(set_point: T) -> Self { #never }
        pub fn from_reference<T>(reference: T) -> Self { #never }
        pub fn set_reference<T>(&mut self, reference: T) { #never }
        pub fn with_initial_belief<T>(self, state: T) -> Self { #never }
        pub fn with_initial_action<T>(self, action: T) -> Self { #never }
        pub fn with_learning_rates(self, rates: #private::LearningRates #generic) -> Self { #never }
        pub fn with_divergence_bound(self, bound: #ty) -> Self { #never }
        pub fn step<T>(&mut self, y: T) -> [#ty; #l_] { #never }
        pub fn step_missing(&mut self) -> [#ty; #l_] { #never }
        pub fn try_step<T>(&mut self, y: T) -> Result<[#ty; #l_], #private::Rejected #generic> { #never }
        pub fn observe<T>(&mut self, y: T) { #never }
        pub fn observe_missing(&mut self) { #never }
        pub fn update(&mut self) { #never }
        pub fn predicted_output(&self) -> [#ty; #q_] { #never }
        pub fn fault(&self) -> Option<#private::Fault #generic> { #never }
        pub fn missing_samples(&self) -> u64 { #never }
        pub fn reset(&mut self) { #never }
        pub fn divergence_bound(&self) -> #ty { #never }
        pub fn set_divergence_bound(&mut self, bound: #ty) { #never }
        pub fn belief(&self) -> &[#ty] { #never }
        pub fn generalised_output(&self) -> &[#ty] { #never }
        pub fn generalised_action(&self) -> &[#ty] { #never }
        pub fn action_at(&self, tau: #ty) -> [#ty; #l_] { #never }
        pub fn reference(&self) -> &[#ty] { #never }
        pub fn active_order(&self) -> usize { #never }
        pub fn free_energy(&self) -> #ty { #never }
        pub fn learning_rates(&self) -> #private::LearningRates #generic { #never }
        pub fn set_learning_rates(&mut self, rates: #private::LearningRates #generic) { #never }
    }
}

/// `Controller` and `Agent`.
fn agent_traits(name: &Ident, shape: &Shape, private: &TokenStream) -> TokenStream {
    let (ty, generic) = scalar(shape);
    let never = never();
    quote! {
        #[allow(missing_docs, unused_variables, clippy::all)]
        impl #private::Controller #generic for #name {
            fn outputs(&self) -> usize { #never }
            fn inputs(&self) -> usize { #never }
            fn step(&mut self, y: &[#ty], action: &mut [#ty]) { #never }
            fn step_missing(&mut self, action: &mut [#ty]) { #never }
            fn try_step(&mut self, y: &[#ty], action: &mut [#ty]) -> Result<(), #private::Rejected #generic> {
                #never
            }
            fn missing_samples(&self) -> u64 { #never }
            fn fault(&self) -> Option<#private::Fault #generic> { #never }
            fn reset(&mut self) { #never }
        }

        #[allow(missing_docs, unused_variables, clippy::all)]
        impl #private::Agent #generic for #name {
            fn dimensions(&self) -> #private::Dimensions { #never }
            fn observe(&mut self, y: &[#ty]) { #never }
            fn observe_generalised(&mut self, y: &[#ty], order: usize) { #never }
            fn observe_missing(&mut self) { #never }
            fn divergence_bound(&self) -> #ty { #never }
            fn set_divergence_bound(&mut self, bound: #ty) { #never }
            fn update(&mut self) { #never }
            fn belief(&self) -> &[#ty] { #never }
            fn generalised_output(&self) -> &[#ty] { #never }
            fn generalised_action(&self) -> &[#ty] { #never }
            fn free_energy(&self) -> #ty { #never }
            fn active_order(&self) -> usize { #never }
            fn learning_rates(&self) -> #private::LearningRates #generic { #never }
            fn set_learning_rates(&mut self, rates: #private::LearningRates #generic) { #never }
        }
    }
}

/// An observer's constants, constructor, builders, stepping and accessors.
fn observer_items(shape: &Shape, private: &TokenStream) -> TokenStream {
    let [n_, q_, l_] = [shape.n, shape.q, shape.l].map(index);
    let known = shape.known_input;
    let never = never();
    let by_input = if known {
        quote! {
            pub fn observe<T, U>(&mut self, y: T, u: U) -> [f64; #n_] { #never }
            pub fn observe_missing<U>(&mut self, u: U) -> [f64; #n_] { #never }
            pub fn try_observe<T, U>(&mut self, y: T, u: U) -> Result<[f64; #n_], #private::Rejected> {
                #never
            }
            pub fn predicted_input(&self) -> [f64; #l_] { #never }
            pub fn generalised_input(&self) -> &[f64] { #never }
        }
    } else {
        quote! {
            pub fn observe<T>(&mut self, y: T) -> [f64; #n_] { #never }
            pub fn observe_missing(&mut self) -> [f64; #n_] { #never }
            pub fn try_observe<T>(&mut self, y: T) -> Result<[f64; #n_], #private::Rejected> { #never }
            pub fn input(&self) -> [f64; #l_] { #never }
            pub fn generalised_input(&self) -> &[f64] { #never }
        }
    };
    quote! {
        pub const STATES: usize = #n_;
        pub const OUTPUTS: usize = #q_;
        pub const INPUTS: usize = #l_;
        pub const EMBEDDING_ORDER: usize = 0;
        pub const INPUT_ORDER: usize = 0;
        pub const KNOWN_INPUT: bool = #known;
        pub const STATE_LEN: usize = 0;
        pub const OUTPUT_WINDOW_LEN: usize = 0;
        pub const INPUT_WINDOW_LEN: usize = 0;
        pub const WARM_UP: usize = 0;
        pub const SAMPLE_TIME: f64 = 0.0;
        pub const SAMPLE_TIME_EXACT: &'static str = "";
        pub const DEFAULT_LEARNING_RATE: f64 = 0.0;
        pub const INTEGRATOR: &'static str = "";
        pub const MULTIPLY_ADDS: usize = 0;
        pub fn new() -> Self { #never }
        pub fn with_initial_state<T>(self, state: T) -> Self { #never }
        pub fn with_learning_rate(self, rate: f64) -> Self { #never }
        pub fn with_divergence_bound(self, bound: f64) -> Self { #never }
        pub fn learning_rate(&self) -> f64 { #never }
        pub fn set_learning_rate(&mut self, rate: f64) { #never }
        #by_input
        pub fn predicted_output(&self) -> [f64; #q_] { #never }
        pub fn state(&self) -> [f64; #n_] { #never }
        pub fn generalised_state(&self) -> &[f64] { #never }
        pub fn estimate(&self) -> &[f64] { #never }
        pub fn generalised_output(&self) -> &[f64] { #never }
        pub fn windows_full(&self) -> bool { #never }
        pub fn fault(&self) -> Option<#private::Fault> { #never }
        pub fn missing_samples(&self) -> u64 { #never }
        pub fn reset(&mut self) { #never }
        pub fn divergence_bound(&self) -> f64 { #never }
        pub fn set_divergence_bound(&mut self, bound: f64) { #never }
    }
}

/// `Default`, `Observer` and the trait of the observer's input.
fn observer_traits(name: &Ident, shape: &Shape, private: &TokenStream) -> TokenStream {
    let never = never();
    let by_input = if shape.known_input {
        quote! {
            #[allow(missing_docs, unused_variables, clippy::all)]
            impl #private::KnownInputObserver for #name {
                fn observe(&mut self, y: &[f64], u: &[f64]) { #never }
                fn observe_missing(&mut self, u: &[f64]) { #never }
                fn generalised_input(&self) -> &[f64] { #never }
            }
        }
    } else {
        quote! {
            #[allow(missing_docs, unused_variables, clippy::all)]
            impl #private::HiddenCauseObserver for #name {
                fn observe(&mut self, y: &[f64]) { #never }
                fn observe_missing(&mut self) { #never }
                fn input(&self) -> &[f64] { #never }
                fn generalised_input(&self) -> &[f64] { #never }
            }
        }
    };
    quote! {
        impl ::core::default::Default for #name {
            fn default() -> Self { #never }
        }

        #[allow(missing_docs, unused_variables, clippy::all)]
        impl #private::Observer for #name {
            fn outputs(&self) -> usize { #never }
            fn inputs(&self) -> usize { #never }
            fn state(&self) -> &[f64] { #never }
            fn generalised_state(&self) -> &[f64] { #never }
            fn missing_samples(&self) -> u64 { #never }
            fn fault(&self) -> Option<#private::Fault> { #never }
            fn reset(&mut self) { #never }
        }

        #by_input
    }
}
