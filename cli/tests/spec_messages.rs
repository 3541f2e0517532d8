//! The same mistake gets the same sentence from the macro and from a
//! configuration file: one mistake of each class the specification checker
//! knows, made through `activeinf!` input (the codegen's entry point) and
//! through a TOML file (`activeinf stability FILE`), and the sentences after
//! their location prefixes compared.

mod common;

use common::{activeinf, stderr, Scratch};

/// Table 5.1 as macro input.
const MACRO_INPUT: &str = "Agent {
    plant: { A: [[-1]], B: [[1]], C: [[1]] },
    embedding_order: 3,
    sample_time: 0.001,
    process_noise: { sigma: [0.05], smoothness: 0.1 },
    observation_noise: { sigma: [0.05], smoothness: 0.1 },
    learning_rate: { perception: 0.2, action: 0.1 },
}";

/// One mistake: the macro input with `from` replaced by `to`, and the same
/// mistake as a configuration file (table 5.1 elsewhere).
struct Mistake {
    class: &'static str,
    from: &'static str,
    to: &'static str,
    toml: &'static str,
}

const MISTAKES: &[Mistake] = &[
    Mistake { class: "wrong matrix shape", from: "B: [[1]]", to: "B: [[1], [1]]", toml: "[plant]\nB = [[1], [1]]\n" },
    Mistake {
        class: "ragged matrix",
        from: "A: [[-1]]",
        to: "A: [[-1, 0], [1]]",
        toml: "[plant]\nA = [[-1, 0], [1]]\n",
    },
    Mistake { class: "matrix not rows", from: "A: [[-1]]", to: "A: [-1]", toml: "[plant]\nA = [-1]\n" },
    Mistake { class: "singular A", from: "A: [[-1]]", to: "A: [[0]]", toml: "[plant]\nA = [[0]]\n" },
    Mistake {
        class: "prior dynamics not stable",
        from: "embedding_order: 3",
        to: "embedding_order: 3, prior_dynamics: [[1]]",
        toml: "prior_dynamics = [[1]]\n",
    },
    Mistake {
        class: "prior dynamics of the wrong shape",
        from: "embedding_order: 3",
        to: "embedding_order: 3, prior_dynamics: [[-1, 0], [0, -1]]",
        toml: "prior_dynamics = [[-1, 0], [0, -1]]\n",
    },
    Mistake {
        class: "non-positive sigma",
        from: "process_noise: { sigma: [0.05]",
        to: "process_noise: { sigma: [-0.05]",
        toml: "[process_noise]\nsigma = [-0.05]\n",
    },
    Mistake {
        class: "sigma length mismatch",
        from: "observation_noise: { sigma: [0.05]",
        to: "observation_noise: { sigma: [0.05, 0.1]",
        toml: "[observation_noise]\nsigma = [0.05, 0.1]\n",
    },
    Mistake {
        class: "non-positive smoothness",
        from: "process_noise: { sigma: [0.05], smoothness: 0.1 }",
        to: "process_noise: { sigma: [0.05], smoothness: 0 }",
        toml: "[process_noise]\nsmoothness = 0\n",
    },
    Mistake {
        class: "order above the cap",
        from: "embedding_order: 3",
        to: "embedding_order: 13",
        toml: "embedding_order = 13\n",
    },
    Mistake {
        class: "unknown stencil",
        from: "embedding_order: 3",
        to: "embedding_order: 3, stencil: sideways",
        toml: "stencil = \"sideways\"\n",
    },
    Mistake {
        class: "bad accuracy",
        from: "embedding_order: 3",
        to: "embedding_order: 3, accuracy: 0",
        toml: "accuracy = 0\n",
    },
    Mistake {
        class: "accuracy above the cap",
        from: "embedding_order: 3",
        to: "embedding_order: 3, accuracy: 9",
        toml: "accuracy = 9\n",
    },
    Mistake {
        class: "bad stride",
        from: "embedding_order: 3",
        to: "embedding_order: 3, stride: 65",
        toml: "stride = 65\n",
    },
    Mistake {
        class: "least-squares degree below the order",
        from: "embedding_order: 3",
        to: "embedding_order: 3, stencil: least_squares, window: 10, degree: 2",
        toml: "stencil = \"least_squares\"\nwindow = 10\ndegree = 2\n",
    },
    Mistake {
        class: "least-squares window too short",
        from: "embedding_order: 3",
        to: "embedding_order: 3, stencil: least_squares, window: 3",
        toml: "stencil = \"least_squares\"\nwindow = 3\n",
    },
    Mistake {
        class: "non-positive sample time",
        from: "sample_time: 0.001",
        to: "sample_time: -0.001",
        toml: "sample_time = -0.001\n",
    },
    Mistake {
        class: "negative learning rate",
        from: "action: 0.1",
        to: "action: -0.1",
        toml: "[learning_rate]\naction = -0.1\n",
    },
    Mistake {
        class: "unknown observation precision",
        from: "observation_noise: { sigma: [0.05], smoothness: 0.1 }",
        to: "observation_noise: { sigma: [0.05], smoothness: 0.1, precision: exact }",
        toml: "[observation_noise]\nagent_precision = \"exact\"\n",
    },
    Mistake {
        class: "input limits not one per input",
        from: "embedding_order: 3",
        to: "embedding_order: 3, input_limits: { min: [-1, -2], max: [1] }",
        toml: "[input_limits]\nmin = [-1, -2]\nmax = [1]\n",
    },
    Mistake {
        class: "input limit not above its lower limit",
        from: "embedding_order: 3",
        to: "embedding_order: 3, input_limits: { min: [1/2], max: [0.5] }",
        toml: "[input_limits]\nmin = [\"1/2\"]\nmax = [0.5]\n",
    },
];

/// The macro's error messages for `input`, one per error.
fn macro_sentences(input: &str) -> Vec<String> {
    let tokens: proc_macro2::TokenStream = input.parse().expect("the input is Rust tokens");
    match activeinf_codegen::try_expand(tokens) {
        Ok(_) => Vec::new(),
        Err(errors) => errors.into_iter().map(|e| e.to_string()).collect(),
    }
}

/// The sentence of a configuration error, after `file:line: key 'key': `.
fn config_sentence(scratch: &Scratch, toml: &str) -> String {
    let file = scratch.write("c.toml", toml);
    let output = activeinf(&["stability", &file, "--json"]);
    let line = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{toml}: {line}");
    let (_, sentence) = line.trim_end().split_once("': ").unwrap_or_else(|| panic!("{toml}: no key in {line}"));
    sentence.to_string()
}

#[test]
fn the_same_mistake_gets_the_same_sentence_from_the_macro_and_a_config() {
    assert_eq!(macro_sentences(MACRO_INPUT), Vec::<String>::new(), "table 5.1 is valid");
    let scratch = Scratch::new("spec-messages");
    for mistake in MISTAKES {
        assert!(MACRO_INPUT.contains(mistake.from), "{}", mistake.class);
        let from_macro = macro_sentences(&MACRO_INPUT.replacen(mistake.from, mistake.to, 1));
        let from_config = config_sentence(&scratch, mistake.toml);
        assert_eq!(
            from_macro,
            std::slice::from_ref(&from_config),
            "{}: the macro and the config disagree",
            mistake.class
        );
        assert!(from_config.contains("; expected "), "{}: says what would be right: {from_config}", mistake.class);
    }
}
