//! Reading exact numbers, lists and matrices from option values, and the
//! limits on orders.
//!
//! Every error names the option it came from and quotes the offending text,
//! so a one-line message is enough to fix the command line.

use activeinf_exact::{parse_rational, Matrix, Rational};
use num_traits::Signed;

use crate::error::{usage, Failure};

/// The highest embedding order the tool accepts, the same as the macro's:
/// the entries of S⁻¹ grow like (2p)!/(2s²)^p (S itself has 106-bit entries
/// at p = 12, s = 1/10).
pub const MAX_ORDER: usize = activeinf_codegen::validate::MAX_ORDER;

/// The highest accuracy order the tool accepts, the same as the macro's.
pub const MAX_ACCURACY: usize = activeinf_codegen::validate::MAX_ACCURACY;

/// Checks an embedding order `-p` against [`MAX_ORDER`]. `why` says, for the
/// command at hand, what makes large orders unusable.
pub fn check_order(p: usize, why: &str) -> Result<usize, Failure> {
    if p > MAX_ORDER {
        return Err(usage(format!(
            "-p {p} exceeds the supported embedding order {MAX_ORDER} ({why} and the macro's cap is {MAX_ORDER})"
        )));
    }
    Ok(p)
}

/// The reason for the order cap where S⁻¹ is involved.
pub const PRECISION_GROWTH: &str = "entries of S⁻¹ grow like (2p)!/(2s²)^p";

/// Checks an accuracy order `-o`: at least 1, at most [`MAX_ACCURACY`].
pub fn check_accuracy(o: usize) -> Result<usize, Failure> {
    if o == 0 {
        return Err(usage("-o 0: the accuracy order must be at least 1 (the estimate's error is O(h^o))"));
    }
    if o > MAX_ACCURACY {
        return Err(usage(format!(
            "-o {o} exceeds the supported accuracy order {MAX_ACCURACY} (the macro's cap: longer windows \
             only add lag and round-off)"
        )));
    }
    Ok(o)
}

/// One exact number from option `option`.
pub fn number(option: &str, text: &str) -> Result<Rational, Failure> {
    parse_rational(text).map_err(|e| usage(format!("{option}: {e}")))
}

/// One exact number that must be strictly positive (`what` names it in the
/// error, e.g. "the smoothness").
pub fn positive(option: &str, what: &str, text: &str) -> Result<Rational, Failure> {
    let value = number(option, text)?;
    if !value.is_positive() {
        return Err(usage(format!("{option}: {what} must be positive, got `{}`", text.trim())));
    }
    Ok(value)
}

/// A comma-separated list of strictly positive exact numbers, such as
/// standard deviations `0.05,1/3`.
pub fn positive_list(option: &str, what: &str, text: &str) -> Result<Vec<Rational>, Failure> {
    if text.trim().is_empty() {
        return Err(usage(format!("{option}: expected a comma-separated list of numbers, got nothing")));
    }
    text.split(',').map(|item| positive(option, what, item)).collect()
}

/// A matrix written as rows of exact numbers, `[[-1, 0.5], [1/3, 2]]`.
/// Whitespace may appear anywhere between tokens; a trailing comma after the
/// last entry of a row or the last row is allowed. Empty matrices, empty
/// rows and ragged rows are refused.
pub fn matrix(option: &str, text: &str) -> Result<Matrix, Failure> {
    MatrixParser { option, text, pos: 0 }.parse()
}

/// A cursor over a matrix argument; `pos` is a byte offset into `text`.
struct MatrixParser<'a> {
    option: &'a str,
    text: &'a str,
    pos: usize,
}

impl MatrixParser<'_> {
    fn parse(mut self) -> Result<Matrix, Failure> {
        self.expect('[', "a matrix starts with `[[`, e.g. [[1, 0], [0, 1]]")?;
        let mut rows: Vec<Vec<Rational>> = Vec::new();
        loop {
            match self.peek() {
                Some(']') => {
                    self.bump();
                    break;
                }
                Some('[') => rows.push(self.row(rows.len() + 1)?),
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
        let Some(first) = rows.first() else {
            return Err(usage(format!("{}: the matrix `{}` is empty", self.option, self.text.trim())));
        };
        let cols = first.len();
        if let Some((index, row)) = rows.iter().enumerate().find(|(_, row)| row.len() != cols) {
            return Err(usage(format!(
                "{}: ragged rows in `{}`: row 1 has {cols} entries but row {} has {}",
                self.option,
                self.text.trim(),
                index + 1,
                row.len()
            )));
        }
        Ok(Matrix::from_rows(rows))
    }

    /// One row; the cursor is at its `[`.
    fn row(&mut self, number: usize) -> Result<Vec<Rational>, Failure> {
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
            let value = parse_rational(entry)
                .map_err(|e| usage(format!("{}: row {number}, entry {}: {e}", self.option, entries.len() + 1)))?;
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
        if entries.is_empty() {
            return Err(usage(format!("{}: row {number} of `{}` is empty", self.option, self.text.trim())));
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

    fn expect(&mut self, c: char, hint: &str) -> Result<(), Failure> {
        if self.peek() == Some(c) {
            self.bump();
            Ok(())
        } else {
            Err(self.error(hint))
        }
    }

    /// An error quoting the text from the cursor on (or saying the text
    /// ended), with its 1-based character column.
    fn error(&self, what: &str) -> Failure {
        let rest = &self.text[self.pos..];
        let column = self.text[..self.pos].chars().count() + 1;
        if rest.is_empty() {
            usage(format!("{}: {what}, but `{}` ends there", self.option, self.text))
        } else {
            let shown: String = rest.chars().take(24).collect();
            let more = if rest.chars().count() > 24 { "…" } else { "" };
            usage(format!("{}: {what}, found `{shown}{more}` at column {column} of `{}`", self.option, self.text))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    fn message(f: Failure) -> String {
        match f {
            Failure::Usage(m) => m,
            other => panic!("expected a usage error, got {other:?}"),
        }
    }

    #[test]
    fn reads_exact_matrices() {
        let m = matrix("--a", " [ [-1, 0.5] ,[1/3,2 ], ] ").unwrap();
        assert_eq!(m, Matrix::from_rows(vec![vec![r(-1, 1), r(1, 2)], vec![r(1, 3), r(2, 1)]]));
        assert_eq!(matrix("--a", "[[1e-3]]").unwrap(), Matrix::from_rows(vec![vec![r(1, 1000)]]));
    }

    #[test]
    fn refuses_bad_matrices_with_the_option_and_the_text() {
        for (text, needle) in [
            ("", "ends there"),
            ("1", "found `1`"),
            ("[]", "empty"),
            ("[[]]", "row 1"),
            ("[[1, 2], [3]]", "ragged"),
            ("[[1, x]]", "`x` is not a number"),
            ("[[1,,2]]", "expected a number"),
            ("[[1]] junk", "found `junk`"),
            ("[[1], [2]", "ends there"),
            ("[1, 2]", "expected a row"),
            ("[[[1]]]", "expected a number"),
            ("[[1 2]]", "`1 2` is not a number"),
        ] {
            let m = message(matrix("--b", text).unwrap_err());
            assert!(m.starts_with("--b: "), "{text}: {m}");
            assert!(m.contains(needle), "{text}: {m}");
            assert!(!m.contains('\n'), "{text}: {m}");
        }
    }

    #[test]
    fn lists_and_limits() {
        assert_eq!(positive_list("--sigma", "σ", "0.05, 1/3").unwrap(), vec![r(1, 20), r(1, 3)]);
        assert!(message(positive_list("--sigma", "σ", "0.05,0").unwrap_err()).contains("must be positive"));
        assert!(message(positive_list("--sigma", "σ", "0.05,").unwrap_err()).contains("not a number"));
        assert!(message(check_order(13, PRECISION_GROWTH).unwrap_err()).contains("-p 13 exceeds"));
        assert_eq!(check_order(12, PRECISION_GROWTH).unwrap(), 12);
        assert!(check_accuracy(0).is_err() && check_accuracy(9).is_err());
        assert_eq!(check_accuracy(8).unwrap(), 8);
    }
}
