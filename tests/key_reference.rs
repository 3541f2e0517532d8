//! The key reference of the crate documentation (`src/lib.rs`, "Key
//! reference") agrees with the one key table,
//! `activeinf_exact::spec::keys::KEYS`: every key of the table has its row,
//! with the table's value, defaults, readers and doc, and no row names a
//! key the table does not have.

use activeinf_exact::spec::keys::{FrontEnds, Key, Roles, KEYS};

const DOCS: &str = include_str!("../src/lib.rs");
const HEADING: &str = "//! ## Key reference";

/// The row the reference gives `key`.
fn row(key: &Key) -> String {
    let front_ends = match key.front_ends {
        FrontEnds::Both => "macro, config",
        FrontEnds::Macro => "macro",
        FrontEnds::Config => "config",
    };
    let roles = match key.roles {
        Roles::Both => "both",
        Roles::Controller(_) | Roles::Loop(_) => "controller",
        Roles::Observer => "observer",
    };
    let config_default = if key.front_ends == FrontEnds::Macro { "—" } else { key.config_default.unwrap_or("none") };
    let macro_presence = if key.front_ends == FrontEnds::Config { "—".to_string() } else { key.presence.to_string() };
    format!(
        "//! | `{}` | {} | {macro_presence} | {config_default} | {front_ends} | {roles} | {} |",
        key.path, key.value, key.doc
    )
}

/// The rows of the reference's table, in order.
fn documented_rows() -> Vec<&'static str> {
    let start = DOCS.find(HEADING).expect("src/lib.rs has a key reference");
    let section = &DOCS[start + HEADING.len()..];
    let end = section.find("//! ## ").unwrap_or(section.len());
    section[..end].lines().filter(|line| line.starts_with("//! | `")).collect()
}

#[test]
fn the_key_reference_documents_every_key_of_the_table() {
    let expected: Vec<String> = KEYS.iter().map(row).collect();
    let documented = documented_rows();
    if documented != expected {
        eprintln!("the reference's rows, from the table:\n{}", expected.join("\n"));
    }
    for (key, line) in KEYS.iter().zip(&expected) {
        assert!(documented.contains(&line.as_str()), "`{}` is not documented as\n{line}", key.path);
    }
    for line in &documented {
        assert!(expected.iter().any(|e| e == line), "documented but not in the key table (or changed):\n{line}");
    }
    assert_eq!(documented, expected, "the reference lists the keys in the table's order");
}

#[test]
fn a_changed_doc_or_a_missing_key_is_caught() {
    // The comparison is not vacuous: the reference has a row per key, and a
    // row with another doc is not the table's.
    let documented = documented_rows();
    assert_eq!(documented.len(), KEYS.len());
    let mut changed = row(&KEYS[0]);
    changed.push('x');
    assert!(!documented.contains(&changed.as_str()));
}
