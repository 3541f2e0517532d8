//! Arbitrary token strings through the whole pipeline never panic: every
//! outcome is either an expansion or a spanned error.

use std::panic::{catch_unwind, AssertUnwindSafe};

const VALID: &str = "
    /// Docs.
    pub PointMass {
        plant: { A: [[-1, 0.5], [0, -2]], B: [[1], [1/4]], C: [[1, 0]], D: [[0]] },
        embedding_order: 3,
        accuracy: 2,
        stencil: central,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }";

const PIECES: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    "[[",
    "]]",
    ",",
    ":",
    "-",
    "/",
    "0",
    "1",
    "-1",
    "0.05",
    "1e-3",
    "1e400",
    "1/0",
    "12",
    "13",
    "0.1f32",
    "\"x\"",
    "'c'",
    "plant",
    "A",
    "B",
    "C",
    "D",
    "sigma",
    "smoothness",
    "embedding_order",
    "accuracy",
    "stencil",
    "backward",
    "sample_time",
    "process_noise",
    "observation_noise",
    "learning_rate",
    "perception",
    "action",
    "pub",
    "Name",
    "#[doc = \"d\"]",
    "#[derive(Copy)]",
    "::",
    "=>",
    "+",
    "*",
    "()",
    "2.5E+2",
    "0",
];

struct Rng(u64);
impl Rng {
    fn next(&mut self, m: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % m as u64) as usize
    }
}

/// Runs the pipeline; returns whether the text was a token stream at all.
fn run(text: &str) -> bool {
    let Ok(tokens) = text.parse::<proc_macro2::TokenStream>() else { return false };
    let outcome = catch_unwind(AssertUnwindSafe(|| activeinf_codegen::try_expand(tokens)));
    assert!(outcome.is_ok(), "panicked on input:\n{text}");
    true
}

/// Closes every bracket left open, in order, so most strings tokenize.
fn balanced(pieces: &[&str]) -> String {
    let mut out = String::new();
    let mut open = Vec::new();
    for piece in pieces {
        for ch in piece.chars() {
            match ch {
                '{' | '[' | '(' => open.push(ch),
                '}' | ']' | ')' => {
                    open.pop();
                }
                _ => {}
            }
        }
        out.push_str(piece);
        out.push(' ');
    }
    for ch in open.iter().rev() {
        out.push(match ch {
            '{' => '}',
            '[' => ']',
            _ => ')',
        });
    }
    out
}

#[test]
fn random_token_strings_never_panic() {
    let mut rng = Rng(0x5eed_1234_abcd_ef01);
    let mut reached = 0;
    for _ in 0..3000 {
        let len = 1 + rng.next(40);
        let text: Vec<&str> = (0..len).map(|_| PIECES[rng.next(PIECES.len())]).collect();
        reached += usize::from(run(&balanced(&text)));
    }
    assert!(reached > 1000, "only {reached} inputs reached the parser");
}

#[test]
fn mutations_of_a_valid_input_never_panic() {
    let tokens: Vec<String> = VALID.split_whitespace().map(str::to_string).collect();
    let mut rng = Rng(0xfeed_beef_0bad_cafe);
    assert!(activeinf_codegen::try_expand(VALID.parse().unwrap()).is_ok(), "the base input is valid");
    for _ in 0..400 {
        let mut mutated = tokens.clone();
        for _ in 0..1 + rng.next(3) {
            let at = rng.next(mutated.len());
            match rng.next(4) {
                0 => {
                    mutated.remove(at);
                }
                1 => mutated.insert(at, PIECES[rng.next(PIECES.len())].to_string()),
                2 => mutated[at] = PIECES[rng.next(PIECES.len())].to_string(),
                _ => {
                    let other = rng.next(mutated.len());
                    mutated.swap(at, other);
                }
            }
        }
        let pieces: Vec<&str> = mutated.iter().map(String::as_str).collect();
        run(&balanced(&pieces));
    }
}
