//! `activeinf expand FILE.rs`: shows the code that every `activeinf!`
//! invocation in a source file expands to, or the errors that stop it, in the
//! `FILE:LINE:COL: error: message` form editors understand.

use std::io::Write;
use std::panic::{self, AssertUnwindSafe};
use std::path::PathBuf;

use clap::Args;
use proc_macro2::{Span, TokenStream};
use syn::spanned::Spanned;
use syn::visit::{self, Visit};

use crate::error::{usage, Failure};

/// Options of `activeinf expand`.
#[derive(Debug, Args)]
pub struct ExpandArgs {
    /// The Rust source file whose `activeinf!` invocations to expand.
    #[arg(value_name = "FILE.rs")]
    pub file: PathBuf,
}

/// A position in the file: 1-based line, 1-based column (in characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Location {
    line: usize,
    column: usize,
}

impl Location {
    /// Where `span` starts, or `None` for a span with no place in the file
    /// (`Span::call_site()`, which code generators use for tokens they make
    /// up). Every real token has a width, so an empty span is such a span.
    fn of(span: Span) -> Option<Location> {
        let (start, end) = (span.start(), span.end());
        if start == end {
            return None;
        }
        Some(Location { line: start.line, column: start.column + 1 })
    }
}

/// One `activeinf!` invocation found in the file.
struct Invocation {
    /// Where its path starts.
    at: Location,
    /// The tokens between its delimiters, as the macro receives them.
    tokens: TokenStream,
}

/// Collects the invocations in source order, whatever their position (item,
/// statement, expression, pattern, type, inside functions and modules).
/// Invocations nested in the tokens of another macro are not parsed by syn
/// and so not found; they would not be expanded by this macro either until
/// the outer one has run.
#[derive(Default)]
struct Finder {
    found: Vec<Invocation>,
}

impl<'ast> Visit<'ast> for Finder {
    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        if is_activeinf(&mac.path) {
            let at = Location::of(mac.path.span()).unwrap_or(Location { line: 0, column: 0 });
            self.found.push(Invocation { at, tokens: mac.tokens.clone() });
        }
        visit::visit_macro(self, mac);
    }
}

/// `activeinf!`, `activeinf::activeinf!` or `::activeinf::activeinf!`.
fn is_activeinf(path: &syn::Path) -> bool {
    let names: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
    let plain = path.segments.iter().all(|s| s.arguments.is_none());
    plain
        && match names.as_slice() {
            [one] => one == "activeinf" && path.leading_colon.is_none(),
            [krate, mac] => krate == "activeinf" && mac == "activeinf",
            _ => false,
        }
}

/// Runs `activeinf expand`. Expansions go to `out`, diagnostics to `err`;
/// every invocation is attempted before a failure is returned.
pub fn run(args: &ExpandArgs, out: &mut impl Write, err: &mut impl Write) -> Result<(), Failure> {
    let name = args.file.display().to_string();
    let source = std::fs::read_to_string(&args.file).map_err(|e| usage(format!("cannot read {name}: {e}")))?;
    let file = syn::parse_file(&source).map_err(|e| syntax_error(&name, &source, &e))?;

    let mut finder = Finder::default();
    finder.visit_file(&file);
    if finder.found.is_empty() {
        return Err(Failure::Failed(format!("no activeinf! invocation found in {name}")));
    }

    let mut failed = false;
    let mut first = true;
    for invocation in &finder.found {
        match expand_one(invocation.tokens.clone()) {
            Ok(expansion) => {
                if !first {
                    writeln!(out)?;
                }
                first = false;
                writeln!(out, "// activeinf! at {name}:{}", invocation.at.line)?;
                write!(out, "{}", pretty(&expansion))?;
            }
            Err(errors) => {
                failed = true;
                for (at, message) in errors {
                    let at = at.unwrap_or(invocation.at);
                    // One diagnostic per line: a multi-line message is joined.
                    let message = message.lines().map(str::trim).collect::<Vec<_>>().join(" ");
                    writeln!(err, "{name}:{}:{}: error: {message}", at.line, at.column)?;
                }
            }
        }
    }
    if failed {
        Err(Failure::Reported)
    } else {
        Ok(())
    }
}

/// The expansion, or each error with its location (if it has one). A panic in
/// the generator is caught and reported as an error of this invocation, so
/// one bad invocation does not hide the others.
fn expand_one(tokens: TokenStream) -> Result<TokenStream, Vec<(Option<Location>, String)>> {
    let hook = panic::take_hook();
    panic::set_hook(Box::new(|_| {}));
    let result = panic::catch_unwind(AssertUnwindSafe(|| activeinf_codegen::try_expand(tokens)));
    panic::set_hook(hook);
    match result {
        Ok(Ok(expansion)) => Ok(expansion),
        Ok(Err(error)) => Err(error.into_iter().map(|e| (Location::of(e.span()), e.to_string())).collect()),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown cause".to_string());
            Err(vec![(None, format!("internal error: code generation panicked: {what}"))])
        }
    }
}

/// The expansion formatted as a file by prettyplease, or its raw tokens when
/// it is not a sequence of items (prettyplease formats only files).
fn pretty(expansion: &TokenStream) -> String {
    match syn::parse2::<syn::File>(expansion.clone()) {
        Ok(file) => prettyplease::unparse(&file),
        Err(_) => format!("{expansion}\n"),
    }
}

/// A one-line message for a file that is not Rust, with its line and column.
fn syntax_error(name: &str, source: &str, error: &syn::Error) -> Failure {
    // syn reports "unexpected end of input" with a span outside the file;
    // the end of the file is where the problem shows.
    let at = Location::of(error.span()).unwrap_or_else(|| Location {
        line: source.lines().count().max(1),
        column: source.lines().last().map_or(0, |l| l.chars().count()) + 1,
    });
    let mut message = error.to_string().lines().map(str::trim).collect::<Vec<_>>().join(" ");
    // The lexer's own message does not say what it could not read.
    if message == "cannot parse string into token stream" {
        message = "the file does not split into tokens (an unclosed delimiter or literal?)".to_string();
    }
    usage(format!("{name}:{}:{}: Rust syntax error: {message}", at.line, at.column))
}
