//! Every example of the facade and of this crate is declared `test = true`
//! in its manifest, so that `cargo test` runs its test that it reaches its
//! end: an example added later without one fails here.

use std::collections::BTreeSet;
use std::path::Path;

/// The names of the `[[example]]` sections of `manifest` that say `test = true`.
fn tested_examples(manifest: &str) -> BTreeSet<String> {
    manifest
        .split("[[example]]")
        .skip(1)
        .filter_map(|section| {
            let section = section.split("\n[").next().unwrap_or_default();
            let value = |key: &str| {
                section.lines().find_map(|line| {
                    let (k, v) = line.split_once('=')?;
                    (k.trim() == key).then(|| v.trim().trim_matches('"').to_string())
                })
            };
            (value("test").as_deref() == Some("true")).then(|| value("name")).flatten()
        })
        .collect()
}

/// The stems of the `*.rs` files of `dir` (cargo's examples; a folder such as
/// `thesis/` without a `main.rs` is a shared module, not an example).
fn example_files(dir: &Path) -> BTreeSet<String> {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    entries
        .map(|entry| entry.expect("a directory entry").path())
        .filter(|path| path.extension().is_some_and(|x| x == "rs") || path.join("main.rs").is_file())
        .map(|path| path.file_stem().expect("a file name").to_string_lossy().into_owned())
        .collect()
}

fn check(package: &Path) {
    let manifest = std::fs::read_to_string(package.join("Cargo.toml")).expect("the manifest");
    let files = example_files(&package.join("examples"));
    assert!(!files.is_empty(), "{} has examples", package.display());
    assert_eq!(tested_examples(&manifest), files, "{}: the examples declared `test = true`", package.display());
}

#[test]
fn every_research_example_is_tested() {
    check(Path::new(env!("CARGO_MANIFEST_DIR")));
}

#[test]
fn every_facade_example_is_tested() {
    check(&Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
}

#[test]
fn a_section_without_test_true_is_not_counted() {
    let manifest = "[[example]]\nname = \"a\"\ntest = true\n\n[[example]]\nname = \"b\"\n\n[[bench]]\nname = \"c\"\n";
    assert_eq!(tested_examples(manifest), BTreeSet::from(["a".to_string()]));
}
