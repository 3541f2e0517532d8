//! The key table's defaults are what the macro does without the key: for
//! every key the macro reads whose default is a number or a keyword, the
//! expansion of a controller (and of an observer, for the keys an observer
//! reads) with the key set to its documented default equals the expansion
//! without it.

use activeinf_codegen::try_expand;
use activeinf_exact::spec::keys::{FrontEnd, Presence, Roles, KEYS};

const CONTROLLER: &str = "
    pub T {
        plant: { A: [[-1, 0], [1/2, -2]], B: [[1], [0]], C: [[0, 1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }";

const OBSERVER: &str = "
    O {
        role: observer,
        input: known,
        plant: { A: [[-1, 1], [0, -2]], B: [[1], [0]], C: [[1, 0]] },
        embedding_order: 3,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 1 },
    }";

/// The default as macro input, if it is a literal: `1`, or `` `backward` ``
/// without its backticks. Prose defaults ("the embedding order") are not.
fn literal(default: &str) -> Option<&str> {
    let word = default.strip_prefix('`').and_then(|d| d.strip_suffix('`')).unwrap_or(default);
    let plain = word.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.');
    (plain && !word.is_empty() && word != "zero").then_some(word)
}

/// `text` with `name: value` added to the table `table` (`""` for the top);
/// none if the table is not in `text` or already has the key.
fn with_key(text: &str, table: &str, name: &str, value: &str) -> Option<String> {
    if text.contains(&format!(" {name}:")) {
        return None;
    }
    if table.is_empty() {
        return Some(text.replacen("plant:", &format!("{name}: {value}, plant:"), 1));
    }
    let opening = format!("{table}: {{ ");
    text.contains(&opening).then(|| text.replacen(&opening, &format!("{opening}{name}: {value}, "), 1))
}

fn expansion(text: &str) -> String {
    try_expand(text.parse().expect("tokens")).unwrap_or_else(|e| panic!("{e}\n{text}")).to_string()
}

#[test]
fn every_literal_default_is_what_the_macro_does_without_the_key() {
    let mut checked = Vec::new();
    for key in KEYS.iter().filter(|k| k.read_by(FrontEnd::Macro)) {
        let Presence::Default(default) = key.presence else { continue };
        let Some(value) = literal(default) else { continue };
        let (table, name) = key.split();
        let bases = match key.roles {
            Roles::Observer => vec![OBSERVER],
            Roles::Both => vec![CONTROLLER, OBSERVER],
            _ => vec![CONTROLLER],
        };
        for base in bases {
            let Some(keyed) = with_key(base, table, name, value) else { continue };
            let same = expansion(&keyed) == expansion(base);
            assert!(same, "`{}: {value}`, the table's default, changes the expansion", key.path);
            checked.push(key.path);
        }
    }
    // The table names these defaults; a test that checked none would pass for any table.
    for path in ["accuracy", "stencil", "stride", "role", "input_order", "scalar"] {
        assert!(checked.contains(&path), "the default of `{path}` was not checked: {checked:?}");
    }
}
