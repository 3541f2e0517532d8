//! The generated code's seams: the runtime path it names, and the stub an
//! invocation with errors still emits.

use activeinf_codegen::{expand, try_expand, try_expand_with};
use proc_macro2::TokenStream;

const CONTROLLER: &str = "
    pub T {
        plant: { A: [[-1, 0], [1/2, -2]], B: [[1], [0]], C: [[0, 1]] },
        embedding_order: 2,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }";

const OBSERVER: &str = "
    O {
        role: observer,
        input: unknown,
        input_prior: { mean: [0.5], sigma: [54.6] },
        plant: { A: [[-1, 1], [0, -2]], B: [[1], [0]], C: [[1, 0]] },
        embedding_order: 3,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
    }";

fn tokens(text: &str) -> TokenStream {
    text.parse().expect("the input splits into tokens")
}

/// With a facade path, every runtime item is named through it: the
/// expansion is the default one with `::activeinf` replaced, token for
/// token, and names `::activeinf` nowhere.
#[test]
fn a_facade_path_replaces_every_runtime_path() {
    let facade: syn::Path = syn::parse_str("::vendored::activeinf").unwrap();
    for input in [CONTROLLER, OBSERVER] {
        let default = try_expand(tokens(input)).unwrap().to_string();
        let renamed = try_expand_with(tokens(input), Some(&facade)).unwrap().to_string();
        let default_path = ":: activeinf :: __private";
        let count = default.matches(default_path).count();
        assert!(count > 20, "the expansion names the runtime {count} times");
        assert_eq!(renamed.replace(":: vendored :: activeinf :: __private", default_path), default);
        assert_eq!(renamed.matches(":: vendored :: activeinf :: __private").count(), count);
        assert!(!renamed.replace(":: vendored :: activeinf", "").contains(":: activeinf"));
    }
}

/// The invocation's own `crate: path` (as a path or as serde's string)
/// names the facade as the argument does, in the stub after an error too.
#[test]
fn the_crate_key_names_the_facade() {
    let facade: syn::Path = syn::parse_str("::vendored::activeinf").unwrap();
    for input in [CONTROLLER, OBSERVER] {
        let by_argument = try_expand_with(tokens(input), Some(&facade)).unwrap().to_string();
        for value in ["::vendored::activeinf", "\"::vendored::activeinf\""] {
            let keyed = input.replacen("plant:", &format!("crate: {value}, plant:"), 1);
            assert_eq!(try_expand(tokens(&keyed)).unwrap().to_string(), by_argument, "crate: {value}");
        }
    }
    let broken =
        CONTROLLER.replacen("plant:", "crate: ::vendored::activeinf, plant:", 1).replace("sample_time", "sample_tme");
    let stub = expand(tokens(&broken)).to_string();
    assert!(stub.contains("impl :: vendored :: activeinf :: __private :: Agent for T"), "{stub}");
    assert!(!stub.replace(":: vendored :: activeinf", "").contains(":: activeinf"), "{stub}");
}

/// A `crate` value that is not a path, or a `crate` inside a table, is an
/// error reported with the invocation's others, not one that stops parsing.
#[test]
fn a_misplaced_or_malformed_crate_key_is_one_error_among_the_others() {
    let messages = |text: &str| -> Vec<String> {
        try_expand(tokens(text)).unwrap_err().into_iter().map(|e| e.to_string()).collect()
    };
    let not_a_path = CONTROLLER.replacen("plant:", "crate: 1, plant:", 1).replace("sample_time", "sample_tme");
    let errors = messages(&not_a_path);
    assert!(errors.iter().any(|e| e.starts_with("expected the path of the `activeinf` crate")), "{errors:?}");
    assert!(errors.iter().any(|e| e.contains("sample_tme")), "{errors:?}");
    let nested = CONTROLLER.replacen("plant: {", "plant: { crate: [[1]],", 1).replace("sample_time", "sample_tme");
    let errors = messages(&nested);
    assert!(errors.iter().any(|e| e.contains("crate")), "{errors:?}");
    assert!(errors.iter().any(|e| e.contains("sample_tme")), "{errors:?}");
}

/// An invocation with an error expands to the error and a stub of its type,
/// whose signatures take the plant's sizes where they can be read.
#[test]
fn an_error_is_followed_by_a_stub_of_the_type() {
    let misspelt = CONTROLLER.replace("sample_time", "sample_tme");
    let expansion = expand(tokens(&misspelt)).to_string();
    assert!(expansion.starts_with(":: core :: compile_error !"), "{expansion}");
    assert!(expansion.contains("pub struct T"), "{expansion}");
    assert!(expansion.contains("pub fn step < T > (& mut self , y : T) -> [f64 ; 1]"), "{expansion}");
    assert!(expansion.contains("pub const STATES : usize = 2"), "{expansion}");
    assert!(expansion.contains("impl :: activeinf :: __private :: Agent for T"), "{expansion}");
    let observer = expand(tokens(&OBSERVER.replace("embedding_order", "embedding_ordr"))).to_string();
    assert!(observer.contains("impl :: activeinf :: __private :: HiddenCauseObserver for O"), "{observer}");
    assert!(!observer.contains("KnownInputObserver"), "{observer}");
    // A valid invocation has no stub; one whose name cannot be read has nothing but the error.
    assert!(!expand(tokens(CONTROLLER)).to_string().contains("has errors"));
    let nameless = expand(tokens("{ plant: {} }")).to_string();
    assert!(nameless.starts_with(":: core :: compile_error !") && !nameless.contains("struct"), "{nameless}");
}
