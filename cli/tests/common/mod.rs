//! Helpers shared by the integration tests of the `activeinf` binary.

// Each test binary includes this module and uses a subset of it.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

/// Runs the binary with `args`, as a user runs it.
pub fn activeinf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_activeinf")).args(args).output().expect("the binary runs")
}

/// The run's stdout, lossily decoded: for messages and for runs that fail.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The run's stderr, lossily decoded.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts that the run exited with status 0, showing its stderr otherwise.
pub fn assert_success(o: &Output) {
    assert!(o.status.success(), "status {:?}: {}", o.status, stderr(o));
}

/// The stdout of a run that must succeed, which must be UTF-8.
pub fn success_stdout(o: &Output) -> String {
    assert_success(o);
    String::from_utf8(o.stdout.clone()).unwrap_or_else(|e| panic!("stdout is not UTF-8 ({e}): {}", stdout(o)))
}

/// The stdout of a run that must succeed, parsed as JSON.
pub fn json(o: &Output) -> Value {
    assert_success(o);
    json_ignoring_status(o)
}

/// The stdout parsed as JSON whatever the exit status, for runs that print
/// JSON and then fail (a diverged simulation exits with status 3); the
/// caller checks the status.
pub fn json_ignoring_status(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("not JSON ({e}): {}", stdout(o)))
}

/// Runs `args` and asserts a usage error: exit status 2, nothing on stdout,
/// and one line on stderr that begins `error: ` and contains every needle.
pub fn assert_usage_error(args: &[&str], needles: &[&str]) {
    let o = activeinf(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for needle in needles {
        assert!(err.contains(needle), "{args:?}: expected `{needle}` in {err}");
    }
    assert!(o.stdout.is_empty(), "{args:?} printed to stdout: {}", stdout(&o));
}

/// The example configuration files.
pub fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/configs")
}

/// The names of the entries of `dir`, sorted.
pub fn file_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {} ({e})", dir.display()))
        .map(|entry| entry.expect("a directory entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A fresh, empty folder for one test under the test target's scratch
/// directory, removed again on drop. `name` must be unique within a test
/// binary; the binary's name and the process id keep those of different
/// binaries and runs apart.
pub struct Scratch(PathBuf);

impl Scratch {
    pub fn new(name: &str) -> Scratch {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
            "{}-{name}-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        ));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {} ({e})", dir.display()));
        Scratch(dir)
    }

    /// The folder itself.
    pub fn dir(&self) -> &Path {
        &self.0
    }

    /// A path inside the folder; nothing is created.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// Writes a file into the folder and returns its path as text.
    pub fn write(&self, name: &str, text: &str) -> String {
        let path = self.path(name);
        fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {} ({e})", path.display()));
        path.display().to_string()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

/// Whether a command that draws figures, and printed `err` on stderr, must
/// have written its PNG files. PNG text needs a TrueType font: when this
/// process finds one (as the command would, with the same environment), the
/// command must not have fallen back to SVG, and the answer is yes. When
/// none is found, the command must have said that it writes SVG only; the
/// PNG checks of `test` are then skipped, and the skip is written straight
/// to stderr (past the test harness's capture) with its reason.
pub fn png_expected(test: &str, err: &str) -> bool {
    use std::io::Write;
    let fallback = err.lines().find(|line| {
        line.starts_with("warning: ")
            && (line.ends_with("; writing the figure as SVG only")
                || line.ends_with("; writing the figures as SVG only"))
    });
    match activeinf_plot::find_font() {
        Ok(_) => {
            assert!(fallback.is_none(), "{test}: a font is found here, yet the command wrote SVG only:\n{err}");
            true
        }
        Err(reason) => {
            let fallback = fallback
                .unwrap_or_else(|| panic!("{test}: no font here ({reason}), yet no SVG-only warning in:\n{err}"));
            let _ = writeln!(std::io::stderr(), "skipped: the PNG checks of {test}: {fallback}");
            false
        }
    }
}
