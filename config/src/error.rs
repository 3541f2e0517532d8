//! How a command fails, and the exit status each kind of failure gets.

use std::fmt;
use std::io;
use std::process::ExitCode;

/// Why a command did not succeed.
#[derive(Debug)]
pub enum Failure {
    /// The input cannot be used: a bad number, matrix or option value, an
    /// unreadable file, a file that is not Rust. Exit status 2, like clap's
    /// own usage errors, so scripts can tell "you asked wrongly" from "it
    /// did not work".
    Usage(String),
    /// The input was usable but the command's answer is negative (e.g. no
    /// `activeinf!` invocation in the file). Exit status 1.
    Failed(String),
    /// Like [`Failure::Failed`], but the details have already been written
    /// to stderr (one line per diagnostic). Exit status 1.
    Reported,
    /// Writing the output failed.
    Output(io::Error),
}

impl Failure {
    /// The process exit status for this failure. A closed output pipe (as in
    /// `activeinf … | head`) is not an error of the command: status 0.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            Failure::Usage(_) => ExitCode::from(2),
            Failure::Failed(_) | Failure::Reported => ExitCode::from(1),
            Failure::Output(e) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
            Failure::Output(_) => ExitCode::from(1),
        }
    }

    /// The one line to print on stderr, if any is left to print.
    pub fn message(&self) -> Option<String> {
        match self {
            Failure::Usage(m) | Failure::Failed(m) => Some(format!("error: {m}")),
            Failure::Reported => None,
            Failure::Output(e) if e.kind() == io::ErrorKind::BrokenPipe => None,
            Failure::Output(e) => Some(format!("error: cannot write the output: {e}")),
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.message() {
            Some(m) => f.write_str(&m),
            None => f.write_str("failed"),
        }
    }
}

impl From<io::Error> for Failure {
    fn from(e: io::Error) -> Self {
        Failure::Output(e)
    }
}

/// Shorthand for a usage failure.
pub fn usage(message: impl Into<String>) -> Failure {
    Failure::Usage(message.into())
}
