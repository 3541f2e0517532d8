//! The errors of a specification: the key they concern ([`KeyPath`]),
//! [`SpecError`], and why rows or text are not a matrix.

use alloc::string::{String, ToString};
use core::fmt;

use super::text::count;

/// The dotted path of a key, as written in the macro input and in
/// configuration files: `embedding_order`, `plant.A`, `process_noise.sigma`;
/// `process_noise.sigma[1]` names one entry of a list.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct KeyPath(String);

impl KeyPath {
    /// The path as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The path of the key itself, without a list entry's `[i]`: for front
    /// ends that locate keys, not entries.
    pub fn list(&self) -> &str {
        match self.0.strip_suffix(']').and_then(|s| s.rsplit_once('[')) {
            Some((key, index)) if !index.is_empty() && index.bytes().all(|b| b.is_ascii_digit()) => key,
            _ => &self.0,
        }
    }
}

impl From<&str> for KeyPath {
    fn from(path: &str) -> Self {
        KeyPath(path.to_string())
    }
}

impl From<String> for KeyPath {
    fn from(path: String) -> Self {
        KeyPath(path)
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// One problem of a specification: the key, what is wrong and what would
/// be right. Its `Display` is the one sentence every front end shows after
/// its own location prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError {
    /// The key the problem concerns.
    pub key: KeyPath,
    /// What is wrong, e.g. "the smoothness s must be positive, got 0".
    pub problem: String,
    /// What would be right, e.g. "a kernel width in seconds > 0".
    pub expected: String,
}

impl SpecError {
    /// An error about `key`.
    pub fn new(key: impl Into<KeyPath>, problem: impl Into<String>, expected: impl Into<String>) -> Self {
        SpecError { key: key.into(), problem: problem.into(), expected: expected.into() }
    }

    /// The same error about another key, for front ends whose key for a
    /// value differs (a configuration file's `agent_smoothness`).
    pub fn at(self, key: impl Into<KeyPath>) -> Self {
        SpecError { key: key.into(), ..self }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}; expected {}", self.problem, self.expected)
    }
}

impl std::error::Error for SpecError {}

/// Why rows of these lengths are not a matrix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MatrixError {
    /// No rows at all.
    Empty,
    /// An entry where a row was expected (`[1, 2]` for `[[1, 2]]`); rows
    /// count from 1.
    NotARow {
        /// The entry's position.
        row: usize,
    },
    /// A row without entries.
    EmptyRow {
        /// The row, from 1.
        row: usize,
    },
    /// A row whose length differs from the first row's.
    Ragged {
        /// The row, from 1.
        row: usize,
        /// Its length.
        found: usize,
        /// The first row's length.
        first: usize,
    },
}

impl MatrixError {
    /// The row the error is about, from 1, if it is about one.
    pub fn row(&self) -> Option<usize> {
        match *self {
            MatrixError::Empty => None,
            MatrixError::NotARow { row } | MatrixError::EmptyRow { row } | MatrixError::Ragged { row, .. } => Some(row),
        }
    }
}

impl fmt::Display for MatrixError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            MatrixError::Empty => {
                f.write_str("the matrix has no rows; expected a list of rows, e.g. [[-1, 0], [0, -2]]")
            }
            MatrixError::NotARow { row } => {
                write!(f, "entry {row} is a number, not a row; expected a list of rows, e.g. [[-1, 0], [0, -2]]")
            }
            MatrixError::EmptyRow { row } => write!(f, "row {row} is empty; expected at least one entry per row"),
            MatrixError::Ragged { row, found, first } => write!(
                f,
                "row {row} has {} but row 1 has {first}; expected rows of equal length",
                count(found, "entry", "entries")
            ),
        }
    }
}

impl std::error::Error for MatrixError {}

/// Why a matrix written as text cannot be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MatrixTextError {
    /// 1-based character column where the problem is.
    pub column: usize,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for MatrixTextError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (column {})", self.message, self.column)
    }
}

impl std::error::Error for MatrixTextError {}
