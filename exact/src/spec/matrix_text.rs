//! Matrices as text, `[[-1, 0.5], [1/3, 2]]`, and the one check of rows
//! that every reader of matrices calls.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use super::error::{MatrixError, MatrixTextError};
use crate::{parse_rational, Matrix, Rational};

/// Checks that rows of these lengths make a matrix: at least one row, none
/// empty, all as long as the first. Every reader of matrices calls this.
pub fn check_rows(lengths: impl IntoIterator<Item = usize>) -> Result<(), MatrixError> {
    let mut first = None;
    for (index, length) in lengths.into_iter().enumerate() {
        let row = index + 1;
        if length == 0 {
            return Err(MatrixError::EmptyRow { row });
        }
        match first {
            None => first = Some(length),
            Some(first) if first != length => return Err(MatrixError::Ragged { row, found: length, first }),
            Some(_) => {}
        }
    }
    first.map(|_| ()).ok_or(MatrixError::Empty)
}

/// A matrix written as rows of exact numbers, `[[-1, 0.5], [1/3, 2]]`.
/// Whitespace may appear anywhere between tokens; a trailing comma after the
/// last entry of a row or the last row is allowed. The rows are checked by
/// [`check_rows`].
pub fn parse_matrix(text: &str) -> Result<Matrix, MatrixTextError> {
    MatrixParser { text, pos: 0 }.parse()
}

/// A cursor over a matrix's text; `pos` is a byte offset into `text`.
struct MatrixParser<'a> {
    text: &'a str,
    pos: usize,
}

impl MatrixParser<'_> {
    fn parse(mut self) -> Result<Matrix, MatrixTextError> {
        let start = self.column();
        self.expect('[', "a matrix starts with `[[`, e.g. [[1, 0], [0, 1]]")?;
        let mut rows: Vec<Vec<Rational>> = Vec::new();
        let mut row_columns = Vec::new();
        loop {
            match self.peek() {
                Some(']') => {
                    self.bump();
                    break;
                }
                Some('[') => {
                    row_columns.push(self.column());
                    rows.push(self.row(rows.len() + 1)?);
                }
                _ => return Err(self.error("expected a row `[...]` or the closing `]`")),
            }
            match self.peek() {
                Some(',') => self.bump(),
                Some(']') => {}
                _ => return Err(self.error("expected `,` or `]` after a row")),
            }
        }
        if self.peek().is_some() {
            return Err(self.error("unexpected text after the matrix"));
        }
        check_rows(rows.iter().map(Vec::len)).map_err(|e| MatrixTextError {
            column: e.row().map_or(start, |row| row_columns[row - 1]),
            message: e.to_string(),
        })?;
        Ok(Matrix::from_rows(rows))
    }

    /// One row; the cursor is at its `[`.
    fn row(&mut self, number: usize) -> Result<Vec<Rational>, MatrixTextError> {
        self.bump();
        let mut entries = Vec::new();
        loop {
            if self.peek() == Some(']') {
                self.bump();
                break;
            }
            let start = self.pos;
            let end = self.text[start..].find([',', ']', '[']).map_or(self.text.len(), |at| start + at);
            let entry = self.text[start..end].trim();
            if entry.is_empty() {
                return Err(self.error("expected a number"));
            }
            let value = parse_rational(entry).map_err(|e| MatrixTextError {
                column: self.column(),
                message: format!("row {number}, entry {}: {e}", entries.len() + 1),
            })?;
            entries.push(value);
            self.pos = end;
            match self.peek() {
                Some(',') => self.bump(),
                Some(']') => {}
                _ => {
                    return Err(self.error("expected `,` or `]` after an entry (matrices have two levels of brackets)"))
                }
            }
        }
        Ok(entries)
    }

    /// The next character that is not whitespace, leaving the cursor on it.
    fn peek(&mut self) -> Option<char> {
        let rest = &self.text[self.pos..];
        let trimmed = rest.trim_start();
        self.pos += rest.len() - trimmed.len();
        trimmed.chars().next()
    }

    /// Steps over the character at the cursor.
    fn bump(&mut self) {
        if let Some(c) = self.text[self.pos..].chars().next() {
            self.pos += c.len_utf8();
        }
    }

    fn expect(&mut self, c: char, hint: &str) -> Result<(), MatrixTextError> {
        if self.peek() == Some(c) {
            self.bump();
            Ok(())
        } else {
            Err(self.error(hint))
        }
    }

    /// The 1-based character column of the cursor.
    fn column(&self) -> usize {
        self.text[..self.pos].chars().count() + 1
    }

    /// An error quoting the text from the cursor on (or saying the text
    /// ended).
    fn error(&self, what: &str) -> MatrixTextError {
        let rest = &self.text[self.pos..];
        let message = if rest.is_empty() {
            format!("{what}, but the text ends there")
        } else {
            let shown: String = rest.chars().take(24).collect();
            let more = if rest.chars().count() > 24 { "…" } else { "" };
            format!("{what}, found `{shown}{more}`")
        };
        MatrixTextError { column: self.column(), message }
    }
}
