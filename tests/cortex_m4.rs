//! The f32 thesis agent (table 5.1, stride 10) on an emulated Cortex-M4F:
//! the firmware `tests/cortex-m4` runs [`closed_loop::run`] under QEMU's
//! `mps2-an386` machine and prints each action's f32 bits over semihosting;
//! they must equal, bit for bit, those of the same loop run here on the
//! host. Needs `qemu-system-arm` (Debian's `qemu-system-arm`) and the
//! `thumbv7em-none-eabihf` target (`rustup target add
//! thumbv7em-none-eabihf`); without either it prints `SKIPPED` and passes,
//! or fails with `ACTIVEINF_REQUIRE_EMBEDDED=1`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[macro_use]
#[path = "support/models.rs"]
mod models;

#[path = "cortex-m4/src/closed_loop.rs"]
mod closed_loop;

#[path = "support/skip.rs"]
mod skip;

const TARGET: &str = "thumbv7em-none-eabihf";

/// How long QEMU may take to run the firmware (it takes well under a second).
const QEMU_TIME_LIMIT: Duration = Duration::from_secs(120);

#[test]
fn the_f32_agent_acts_on_a_cortex_m4f_as_on_the_host() {
    if let Some(missing) = missing_tool() {
        if skip::skip("the_f32_agent_acts_on_a_cortex_m4f_as_on_the_host", &missing) {
            return;
        }
    }
    let mut host = Vec::new();
    closed_loop::run(|bits| host.push(format!("{bits:08x}")));
    let firmware = build_firmware();
    let printed = run_in_qemu(&firmware);
    let mut lines: Vec<&str> = printed.lines().collect();
    assert_eq!(lines.pop(), Some("done"), "the firmware did not run to its end:\n{printed}");
    assert_eq!(lines.len(), closed_loop::SAMPLES, "one line per sample");
    for (k, (m4, host)) in lines.iter().zip(&host).enumerate() {
        assert_eq!(m4, host, "sample {k}: the Cortex-M4F's action (bits) differs from the host's");
    }
    // In steady state the plant's x = u: the last 2 s of action average to the set point.
    let last: Vec<f32> =
        host.iter().rev().take(2000).map(|h| f32::from_bits(u32::from_str_radix(h, 16).expect("hex"))).collect();
    let mean = last.iter().sum::<f32>() / last.len() as f32;
    assert!((mean - closed_loop::SET_POINT).abs() < 0.1, "the loop settles at the set point (mean action {mean})");
}

/// Why the check cannot run here, if it cannot.
fn missing_tool() -> Option<String> {
    let qemu = Command::new("qemu-system-arm").arg("--version").output();
    if !qemu.is_ok_and(|o| o.status.success()) {
        return Some("qemu-system-arm is not installed (apt-get install qemu-system-arm)".into());
    }
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let sysroot = Command::new(rustc).args(["--print", "sysroot"]).output().ok()?;
    let sysroot = PathBuf::from(String::from_utf8_lossy(&sysroot.stdout).trim());
    if !sysroot.join("lib/rustlib").join(TARGET).join("lib").is_dir() {
        return Some(format!("the target {TARGET} is not installed (rustup target add {TARGET})"));
    }
    None
}

/// Builds `tests/cortex-m4` in release for the Cortex-M4F into its own target directory.
fn build_firmware() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), Into::into);
    let target = Path::new(&target).join("cortex-m4");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .args(["build", "--release", "--locked", "--target", TARGET, "--manifest-path"])
        .arg(root.join("tests/cortex-m4/Cargo.toml"))
        .arg("--target-dir")
        .arg(&target)
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .output()
        .expect("cargo runs");
    assert!(output.status.success(), "tests/cortex-m4 did not build:\n{}", String::from_utf8_lossy(&output.stderr));
    target.join(TARGET).join("release/activeinf-cortex-m4-check")
}

/// What the firmware prints over semihosting under QEMU's Cortex-M4F machine.
fn run_in_qemu(firmware: &Path) -> String {
    let mut child = Command::new("qemu-system-arm")
        .args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none", "-serial", "none"])
        .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
        .arg(firmware)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("qemu-system-arm starts");
    // Read while it runs, so that a full pipe cannot stall it.
    let mut stdout = child.stdout.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut printed = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut printed).map(|_| printed)
    });
    let start = Instant::now();
    while child.try_wait().expect("qemu can be waited for").is_none() {
        if start.elapsed() > QEMU_TIME_LIMIT {
            let _ = child.kill();
            panic!("the firmware did not exit within {QEMU_TIME_LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = child.wait_with_output().expect("qemu's output");
    assert!(
        output.status.success(),
        "the firmware failed ({}): {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    reader.join().expect("the reader does not panic").expect("the firmware prints text")
}
