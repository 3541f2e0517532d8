//! No panic is reachable from a generated agent's `step`, `step_missing`,
//! `try_step`, `reset` or `set_learning_rates` (which forms the transition
//! matrix or, with `integrator: exponential`, every order's flow), nor from
//! an observer's `observe`, `observe_missing`, `try_observe` or `reset`: the
//! crate `tests/no-panic` wraps each call in a guard whose drop (run only
//! while unwinding) calls a function that is defined nowhere, and it links
//! only if the optimiser removed every unwinding edge. It is built here in
//! release, with fat LTO, into its own target directory under this
//! workspace's `target/`.
//!
//! Without LTO the optimiser cannot see into another crate's functions, so
//! the guard cannot prove anything there; instead
//! [`no_panic_path_in_a_release_build_without_lto`] builds the `#![no_std]`
//! check crate `tests/no-std` in a release profile with `lto = false` (the
//! default) and reads the symbols that its rlib and the runtime's leave
//! undefined: none may be a panic (`core::panicking::*`, the slice and
//! copy length checks `*_fail`). A generic runtime routine that keeps a
//! bounds check (`copy_within`, `split_at_mut`, `chunks_exact(m)` with an
//! `m` the optimiser cannot prove non-zero) shows up there as a reference to
//! `slice_index_fail` or `panic_fmt`. The same check runs on the
//! Cortex-M4F build where its target and `llvm-nm` are installed.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "support/skip.rs"]
mod skip;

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

/// The symbols of the rlibs a host build without LTO leaves undefined that
/// name a panic: `core::panicking::*` and the length and index checks.
#[test]
fn no_panic_path_in_a_release_build_without_lto() {
    let nm = std::env::var_os("NM").unwrap_or_else(|| "nm".into());
    assert_no_panic_symbols(&no_std_check_rlibs_without_lto(None), &nm);
}

/// The same for the Cortex-M4F (`thumbv7em-none-eabihf`), read with
/// `llvm-nm`; skipped, and says so, where the target or `llvm-nm` is missing.
#[test]
fn no_panic_path_in_a_cortex_m4f_build_without_lto() {
    const TARGET: &str = "thumbv7em-none-eabihf";
    let nm = std::env::var_os("LLVM_NM").unwrap_or_else(|| "llvm-nm".into());
    let missing = if !Command::new(&nm).arg("--version").output().is_ok_and(|o| o.status.success()) {
        Some(format!("{} cannot be run (apt-get install llvm, or set LLVM_NM)", nm.to_string_lossy()))
    } else if !target_installed(TARGET) {
        Some(format!("the target {TARGET} is not installed (rustup target add {TARGET})"))
    } else {
        None
    };
    if let Some(missing) = missing {
        if skip::skip("no_panic_path_in_a_cortex_m4f_build_without_lto", &missing) {
            return;
        }
    }
    assert_no_panic_symbols(&no_std_check_rlibs_without_lto(Some(TARGET)), &nm);
}

/// Whether the standard library for `target` is installed.
fn target_installed(target: &str) -> bool {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let Ok(sysroot) = Command::new(rustc).args(["--print", "sysroot"]).output() else { return false };
    let sysroot = PathBuf::from(String::from_utf8_lossy(&sysroot.stdout).trim());
    sysroot.join("lib/rustlib").join(target).join("lib").is_dir()
}

fn assert_no_panic_symbols(rlibs: &[PathBuf], nm: &std::ffi::OsStr) {
    let names: Vec<_> = rlibs.iter().filter_map(|p| p.file_name()?.to_str()).collect();
    assert!(
        ["libactiveinf_no_std_check", "libactiveinf_runtime"].iter().all(|n| names.iter().any(|f| f.starts_with(n))),
        "the build did not report the check crate's and the runtime's rlibs: {names:?}"
    );
    let panics: Vec<String> = rlibs.iter().flat_map(|rlib| panic_symbols(rlib, nm)).collect();
    assert!(
        panics.is_empty(),
        "a release build without LTO of tests/no-std keeps a panic path, in calls to:\n{}",
        panics.join("\n")
    );
}

/// Builds `tests/no-std` in release with `lto = false` (for `target`, or
/// the host) into its own target directory and returns the rlibs cargo
/// reports for the crates that run on the target (optimised: the build
/// dependencies of the macro are not).
fn no_std_check_rlibs_without_lto(target: Option<&str>) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target_dir = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), Into::into);
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .args(["build", "--release", "--locked", "-p", "activeinf-no-std-check", "--message-format=json"])
        .args(target.map(|t| ["--target", t]).into_iter().flatten())
        .args(["--config", "profile.release.lto=false", "--manifest-path"])
        .arg(root.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(Path::new(&target_dir).join("no-lto"))
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .output()
        .expect("cargo runs");
    assert!(output.status.success(), "tests/no-std did not build:\n{}", String::from_utf8_lossy(&output.stderr));
    let messages = String::from_utf8_lossy(&output.stdout);
    let wanted = ["activeinf-no-std-check", "activeinf-runtime", "activeinf"];
    messages
        .lines()
        .filter(|m| m.contains(r#""reason":"compiler-artifact""#) && m.contains(r#""opt_level":"3""#))
        .filter(|m| wanted.iter().any(|name| m.contains(&format!(r#""name":"{}""#, name.replace('-', "_")))))
        .flat_map(|m| m.split('"').filter(|f| f.ends_with(".rlib")).map(PathBuf::from).collect::<Vec<_>>())
        .collect()
}

/// The undefined symbols of `rlib` (by `nm`) that name a panic.
fn panic_symbols(rlib: &Path, nm: &std::ffi::OsStr) -> Vec<String> {
    let output = Command::new(nm)
        .arg("--undefined-only")
        .arg(rlib)
        .output()
        .unwrap_or_else(|e| panic!("{} cannot be run ({e}); set NM to an nm for the host", nm.to_string_lossy()));
    assert!(output.status.success(), "nm failed on {}: {}", rlib.display(), String::from_utf8_lossy(&output.stderr));
    let symbols = String::from_utf8_lossy(&output.stdout);
    let file = rlib.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    symbols
        .lines()
        .filter_map(|line| line.split_whitespace().last())
        .filter(|symbol| symbol.contains("panic") || symbol.contains("_fail"))
        .map(|symbol| format!("  {file}: {symbol}"))
        .collect()
}
