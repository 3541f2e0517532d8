//! The declared `rust-version` (the workspace's, which every crate of it
//! inherits) is the highest that a package of the lock file declares: a
//! dependency that needs a newer Rust would make it false, and a higher
//! one than any dependency needs is not the minimum. How it was found and
//! checked with that toolchain: docs/design.md, "Minimum Rust".

use std::process::Command;

/// `"1.89"` or `"1.85.0"` as (major, minor, patch).
fn version(text: &str) -> (u32, u32, u32) {
    let mut parts = text.split('.').map(|p| p.parse::<u32>().unwrap_or_else(|_| panic!("a version: {text}")));
    let mut next = || parts.next().unwrap_or(0);
    (next(), next(), next())
}

#[test]
fn no_dependency_needs_a_newer_rust_than_the_workspace_declares() {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked", "--manifest-path"])
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"))
        .output()
        .expect("cargo runs");
    assert!(output.status.success(), "cargo metadata failed: {}", String::from_utf8_lossy(&output.stderr));
    let metadata = String::from_utf8_lossy(&output.stdout);
    let packages = declared_rust_versions(&metadata);
    // Read here, not at compile time: the facade's own, which is the workspace's.
    let facade = concat!("#activeinf@", env!("CARGO_PKG_VERSION"));
    let declared = packages.iter().find(|(id, _)| id.ends_with(facade)).map(|&(_, rust)| rust);
    let declared = declared.expect("the facade declares a rust-version");
    assert!(packages.iter().any(|&(id, _)| id.contains("#nalgebra@")), "the scan finds the packages: {packages:?}");
    // The workspace's own crates are not dependencies.
    let dependencies: Vec<_> = packages.iter().filter(|(id, _)| !id.starts_with("path+")).collect();
    let newer: Vec<_> = dependencies.iter().filter(|(_, rust)| version(rust) > version(declared)).collect();
    assert!(newer.is_empty(), "rust-version {declared} is declared, but these packages need more: {newer:?}");
    let highest = dependencies.iter().map(|(_, rust)| version(rust)).max();
    assert_eq!(highest, Some(version(declared)), "the declared version is the highest any package needs, no higher");
}

/// The (id, rust_version) of each package of `cargo metadata` that declares
/// one. In a package's object `"id"` comes before `"rust_version"`, and no
/// object nested in it (its dependencies, targets) has either key.
fn declared_rust_versions(metadata: &str) -> Vec<(&str, &str)> {
    const ID: &str = r#""id":""#;
    const RUST: &str = r#""rust_version":""#;
    let packages = metadata.split(r#""resolve":"#).next().unwrap_or(metadata);
    let mut found = Vec::new();
    let mut rest = packages;
    while let Some(start) = rest.find(ID) {
        rest = &rest[start + ID.len()..];
        let id = rest.split('"').next().unwrap_or_default();
        let until_next = rest.find(ID).unwrap_or(rest.len());
        if let Some(at) = rest[..until_next].find(RUST) {
            let rust = rest[at + RUST.len()..].split('"').next().unwrap_or_default();
            found.push((id, rust));
        }
    }
    found
}
