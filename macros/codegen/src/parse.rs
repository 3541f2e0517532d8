//! Tokens → [`Spec`]: syntax only. Numbers stay text with their spans; the
//! meaning of keys and values is checked in `validate`.
//!
//! ```text
//! input  := attribute* visibility Ident '{' fields '}'
//! fields := (Ident ':' value),* ','?
//! value  := '{' fields '}' | '[' list ']' | Ident | number
//! list   := (number | '[' number,* ']'),*
//! number := '-'? literal ('/' '-'? literal)?      literal := integer | float
//! ```
//!
//! The value of the key `crate` is a path (`crate: ::activeinf`, or the
//! string `"::activeinf"` as serde writes it). A literal with a type suffix
//! (`1ms`) is kept with its error, which validation reports with the
//! invocation's other errors.

use proc_macro2::{Span, TokenStream};
use quote::ToTokens;
use syn::ext::IdentExt;
use syn::parse::{Parse, ParseStream, Parser};
use syn::punctuated::Punctuated;
use syn::{braced, bracketed, Attribute, Ident, Token, Visibility};

/// A parsed invocation.
pub struct Spec {
    /// Outer attributes (doc comments, derives are not allowed) for the type.
    pub attrs: Vec<Attribute>,
    /// Visibility of the generated type.
    pub vis: Visibility,
    /// Name of the generated type.
    pub name: Ident,
    /// The fields in source order.
    pub fields: Vec<Field>,
}

/// `key: value`.
pub struct Field {
    /// The key.
    pub key: Ident,
    /// The value.
    pub value: Value,
}

/// A field value.
pub enum Value {
    /// `{ key: value, ... }`.
    Block { span: Span, fields: Vec<Field> },
    /// `[...]`: a list of numbers or a matrix (list of rows).
    List(List),
    /// A bare identifier such as `backward`.
    Ident(Ident),
    /// A number.
    Number(Number),
    /// A path: the value of `crate`.
    Path(syn::Path),
}

/// Contents of `[...]`.
pub struct List {
    /// Span of the brackets.
    pub span: Span,
    /// Entries: either all numbers or all rows.
    pub items: Vec<ListItem>,
}

/// One entry of a list.
pub enum ListItem {
    /// A number.
    Number(Number),
    /// A row `[n, n, ...]` of a matrix.
    Row { span: Span, entries: Vec<Number> },
}

/// A number as written: its text (sign, digits, optional `/ denominator`)
/// and its tokens, so that errors underline all of it.
#[derive(Clone)]
pub struct Number {
    /// Normalised text, e.g. `-1/3`, `0.05`, `1e-3`.
    pub text: String,
    /// The tokens, from the sign to the last digit.
    pub tokens: TokenStream,
    /// Why the number cannot be read although it parses (a type suffix),
    /// reported by validation with the other errors.
    pub problem: Option<syn::Error>,
}

/// Something an error can point at.
pub trait Locate {
    /// An error at this place.
    fn error(&self, message: String) -> syn::Error;
}

impl Locate for Span {
    fn error(&self, message: String) -> syn::Error {
        syn::Error::new(*self, message)
    }
}

impl Locate for &Number {
    fn error(&self, message: String) -> syn::Error {
        syn::Error::new_spanned(&self.tokens, message)
    }
}

impl Locate for &Value {
    fn error(&self, message: String) -> syn::Error {
        match self {
            Value::Number(n) => (&n).error(message),
            Value::Path(path) => syn::Error::new_spanned(path, message),
            other => syn::Error::new(other.span(), message),
        }
    }
}

impl Locate for &Attribute {
    fn error(&self, message: String) -> syn::Error {
        syn::Error::new_spanned(self, message)
    }
}

impl Value {
    /// The span to point at for this value.
    pub fn span(&self) -> Span {
        match self {
            Value::Block { span, .. } => *span,
            Value::List(list) => list.span,
            Value::Ident(ident) => ident.span(),
            Value::Path(path) => path.segments.first().map_or_else(Span::call_site, |s| s.ident.span()),
            Value::Number(number) => {
                number.tokens.clone().into_iter().next().map_or_else(Span::call_site, |t| t.span())
            }
        }
    }
}

/// Parses an invocation body.
pub fn parse(input: TokenStream) -> syn::Result<Spec> {
    Parser::parse2(Spec::parse, input)
}

impl Parse for Spec {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        let name: Ident = input.parse().map_err(|e| {
            syn::Error::new(e.span(), "expected the name of the agent type, e.g. `pub PointMass { ... }`")
        })?;
        let content;
        braced!(content in input);
        let fields = parse_fields(&content)?;
        if !input.is_empty() {
            return Err(input.error("unexpected tokens after the agent definition: one agent per `activeinf!`"));
        }
        Ok(Spec { attrs, vis, name, fields })
    }
}

fn parse_fields(input: ParseStream) -> syn::Result<Vec<Field>> {
    let fields = Punctuated::<Field, Token![,]>::parse_terminated(input)?;
    Ok(fields.into_iter().collect())
}

impl Parse for Field {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        // Any identifier, keywords too: `crate` is a key, and a keyword
        // given by mistake is an unknown key, not a syntax error.
        let key: Ident =
            Ident::parse_any(input).map_err(|e| syn::Error::new(e.span(), "expected a key such as `sample_time`"))?;
        input.parse::<Token![:]>().map_err(|e| syn::Error::new(e.span(), format!("expected `:` after `{key}`")))?;
        // A path only where one is written; anything else is a value, which
        // validation then reports with the invocation's other errors (a
        // `crate` inside a table is an unknown key there).
        let path_like = input.peek(syn::LitStr) || input.peek(Token![::]) || input.peek(Ident::peek_any);
        let value = if key == "crate" && path_like { parse_path(input).map(Value::Path)? } else { parse_value(input)? };
        Ok(Field { key, value })
    }
}

/// What the value of `crate` must be.
pub const CRATE_EXPECTED: &str =
    "expected the path of the `activeinf` crate, e.g. `crate: ::activeinf` or `crate: my_activeinf`";

/// A path, `::activeinf`, or a string holding one, `"::activeinf"`.
fn parse_path(input: ParseStream) -> syn::Result<syn::Path> {
    let expected = CRATE_EXPECTED;
    if input.peek(syn::LitStr) {
        let lit: syn::LitStr = input.parse()?;
        return lit.parse_with(syn::Path::parse_mod_style).map_err(|_| syn::Error::new(lit.span(), expected));
    }
    input.call(syn::Path::parse_mod_style).map_err(|e| syn::Error::new(e.span(), expected))
}

fn parse_value(input: ParseStream) -> syn::Result<Value> {
    if input.peek(syn::token::Brace) {
        let content;
        let brace = braced!(content in input);
        return Ok(Value::Block { span: brace.span.join(), fields: parse_fields(&content)? });
    }
    if input.peek(syn::token::Bracket) {
        return parse_list(input).map(Value::List);
    }
    if input.peek(Ident) {
        return Ok(Value::Ident(input.parse()?));
    }
    parse_number(input).map(Value::Number)
}

fn parse_list(input: ParseStream) -> syn::Result<List> {
    let content;
    let bracket = bracketed!(content in input);
    let mut items = Vec::new();
    while !content.is_empty() {
        if content.peek(syn::token::Bracket) {
            let row;
            let row_bracket = bracketed!(row in content);
            let entries = Punctuated::<Number, Token![,]>::parse_terminated_with(&row, parse_number)?;
            items.push(ListItem::Row { span: row_bracket.span.join(), entries: entries.into_iter().collect() });
        } else {
            items.push(ListItem::Number(parse_number(&content)?));
        }
        if content.is_empty() {
            break;
        }
        content.parse::<Token![,]>()?;
    }
    Ok(List { span: bracket.span.join(), items })
}

/// `-`? literal (`/` `-`? literal)?
pub fn parse_number(input: ParseStream) -> syn::Result<Number> {
    let mut tokens = TokenStream::new();
    let mut problem = None;
    let mut text = parse_signed_literal(input, &mut tokens, &mut problem)?;
    if input.peek(Token![/]) {
        let slash: Token![/] = input.parse()?;
        slash.to_tokens(&mut tokens);
        text.push('/');
        text.push_str(&parse_signed_literal(input, &mut tokens, &mut problem)?);
    }
    Ok(Number { text, tokens, problem })
}

/// One literal with its sign; a type suffix is recorded in `problem` (the
/// first one found), not returned, so that parsing goes on.
fn parse_signed_literal(
    input: ParseStream,
    tokens: &mut TokenStream,
    problem: &mut Option<syn::Error>,
) -> syn::Result<String> {
    let mut text = String::new();
    if input.peek(Token![-]) {
        let minus: Token![-] = input.parse()?;
        minus.to_tokens(tokens);
        text.push('-');
    }
    if input.peek(syn::LitInt) {
        let lit: syn::LitInt = input.parse()?;
        *problem = problem.take().or_else(|| suffix_error(lit.suffix(), lit.span()));
        text.push_str(lit.base10_digits());
        lit.to_tokens(tokens);
    } else if input.peek(syn::LitFloat) {
        let lit: syn::LitFloat = input.parse()?;
        *problem = problem.take().or_else(|| suffix_error(lit.suffix(), lit.span()));
        text.push_str(lit.base10_digits());
        lit.to_tokens(tokens);
    } else if input.peek(syn::LitStr) {
        let lit: syn::LitStr = input.parse()?;
        return Err(syn::Error::new(
            lit.span(),
            format!("expected a number, found the string {lit:?}: remove the quotes", lit = lit.value()),
        ));
    } else if input.peek(Ident) {
        let ident: Ident = input.parse()?;
        return Err(syn::Error::new(
            ident.span(),
            format!("expected a number such as `0.05`, `-1` or `1/3`, found `{ident}`"),
        ));
    } else {
        return Err(syn::Error::new(input.span(), "expected a number such as `0.05`, `-1` or `1/3`"));
    }
    Ok(text)
}

/// The error for a literal's type suffix, if it has one.
fn suffix_error(suffix: &str, span: Span) -> Option<syn::Error> {
    (!suffix.is_empty()).then(|| {
        syn::Error::new(span, format!("remove the `{suffix}` suffix: numbers are read exactly, not as `{suffix}`"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    #[test]
    fn parses_the_documented_example() {
        let spec = parse(quote! {
            /// Docs.
            pub PointMass {
                plant: { A: [[-1]], B: [[1]], C: [[1]] },
                embedding_order: 3,
                stencil: backward,
                sample_time: 1/1000,
                process_noise: { sigma: [0.05], smoothness: 0.1 },
            }
        })
        .unwrap();
        assert_eq!(spec.name, "PointMass");
        assert_eq!(spec.fields.len(), 5);
        match &spec.fields[3].value {
            Value::Number(n) => assert_eq!(n.text, "1/1000"),
            _ => panic!("sample_time is a number"),
        }
        match &spec.fields[0].value {
            Value::Block { fields, .. } => match &fields[0].value {
                Value::List(List { items, .. }) => match &items[0] {
                    ListItem::Row { entries, .. } => assert_eq!(entries[0].text, "-1"),
                    _ => panic!("A is a matrix"),
                },
                _ => panic!("A is a list"),
            },
            _ => panic!("plant is a block"),
        }
    }

    #[test]
    fn reports_non_numbers_and_suffixes() {
        let err = parse(quote! { X { sample_time: fast } });
        assert!(err.is_ok(), "bare identifiers are values; validate rejects them");
        let err = parse(quote! { X { sample_time: "0.1" } }).err().unwrap();
        assert!(err.to_string().contains("expected a number"), "{err}");
        let spec = parse(quote! { X { sample_time: 0.1f32 } }).unwrap();
        match &spec.fields[0].value {
            Value::Number(n) => assert!(n.problem.as_ref().unwrap().to_string().contains("suffix")),
            _ => panic!("sample_time is a number"),
        }
        let spec = parse(quote! { X { crate: ::renamed::facade, } }).unwrap();
        assert!(matches!(&spec.fields[0].value, Value::Path(p) if p.segments.len() == 2 && p.leading_colon.is_some()));
        let spec = parse(quote! { X { crate: "my_activeinf" } }).unwrap();
        assert!(matches!(&spec.fields[0].value, Value::Path(p) if p.is_ident("my_activeinf")));
        // Not a path: a value, which validation reports among the other errors.
        let spec = parse(quote! { X { crate: 1 } }).unwrap();
        assert!(matches!(&spec.fields[0].value, Value::Number(_)));
        let err = parse(quote! { X { crate: ::, } }).err().unwrap();
        assert!(err.to_string().contains("expected the path of the `activeinf` crate"), "{err}");
    }
}
