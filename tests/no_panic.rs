//! No panic is reachable from a generated agent's `step`, `step_missing`,
//! `try_step`, `reset` or `set_learning_rates` (which forms the transition
//! matrix or, with `integrator: exponential`, every order's flow), nor from
//! an observer's `observe`, `observe_missing`, `try_observe` or `reset`: the
//! crate `tests/no-panic` wraps each call in a guard whose drop (run only
//! while unwinding) calls a function that is defined nowhere, and it links
//! only if the optimiser removed every unwinding edge. It is built here in
//! release, with fat LTO, into its own target directory under this
//! workspace's `target/`.

use std::path::Path;
use std::process::Command;

#[test]
fn no_panic_is_reachable_from_a_step() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), Into::into);
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .args(["build", "--release", "--locked", "--manifest-path"])
        .arg(root.join("tests/no-panic/Cargo.toml"))
        .arg("--target-dir")
        .arg(Path::new(&target).join("no-panic"))
        // The workspace's own flags (e.g. coverage or -C panic=abort) would change what is checked.
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .output()
        .expect("cargo runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "tests/no-panic did not build; if the link failed on `activeinf_panic_is_reachable_from_a_step`, \
         a panic is reachable from a step:\n{stderr}"
    );
}
