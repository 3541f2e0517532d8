//! A test that needs a tool this machine may lack skips, and says so; with
//! `ACTIVEINF_REQUIRE_EMBEDDED=1` (a machine that has the tools) it fails
//! instead, so that a lost tool cannot turn the test into one that passes.

use std::io::Write;

/// Whether `test` may skip for want of `missing`: false (after a panic) when
/// `ACTIVEINF_REQUIRE_EMBEDDED` is set, true after a printed `SKIPPED` line.
pub fn skip(test: &str, missing: &str) -> bool {
    let required = std::env::var_os("ACTIVEINF_REQUIRE_EMBEDDED").is_some_and(|v| v == "1");
    assert!(!required, "{test}: ACTIVEINF_REQUIRE_EMBEDDED=1, but {missing}");
    // Written to the terminal directly: the test harness would swallow a print of a passing test.
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {missing}");
    true
}
