//! Disturbances read from CSV text, as an alternative to generated
//! [coloured noise](crate::noise): measured or externally generated signals
//! replayed sample by sample.
//!
//! # Format
//!
//! * One row per sample (at `0, dt, 2dt, …`), one comma-separated column per
//!   channel; whitespace around a value is ignored.
//! * The first line is a header, and skipped, when not all of its fields are
//!   numbers (`w1, w2`); otherwise it is the first sample.
//! * Values are decimal floating-point numbers as Rust reads them (`1`,
//!   `-0.5`, `2.5e-3`); they must be finite.
//! * Blank lines may end the file but not interrupt the data; `\r\n` line
//!   ends and a leading UTF-8 byte-order mark are accepted.
//! * Rows after the first `samples` are ignored without being parsed, so a
//!   long recording can drive a shorter run.
//!
//! Every error message is a single line that starts with the file name and,
//! where there is one, the line and column: `disturbance.csv:7: expected 2
//! columns, found 3`.
//!
//! ```
//! use activeinf_sim::disturbance::parse_csv;
//!
//! let text = "w1, w2\n0.1, -0.2\n0.3, 0.0\n0.5, 0.25\n";
//! let w = parse_csv(text, "disturbance.csv", 2, 2)?;
//! assert_eq!(w.sample(1), &[0.3, 0.0]);
//!
//! let error = parse_csv("1,2\n3\n", "disturbance.csv", 2, 2).unwrap_err();
//! assert_eq!(error.to_string(), "disturbance.csv:2: expected 2 columns, found 1");
//! # Ok::<(), activeinf_sim::disturbance::CsvError>(())
//! ```

use core::fmt;
use std::io;
use std::path::Path;
use std::string::{String, ToString};
use std::vec::Vec;

use crate::noise::NoiseSignal;

/// Reads `samples` rows of `channels` columns from the CSV file at `path`
/// (format in the [module documentation](crate::disturbance)). Error
/// messages name the file as `path` displays.
///
/// # Errors
///
/// [`CsvError::Io`] when the file cannot be read (missing, unreadable, not
/// UTF-8), and otherwise those of [`parse_csv`].
///
/// ```no_run
/// use activeinf_sim::disturbance::read_csv;
///
/// let w = read_csv("disturbance.csv".as_ref(), 2, 1001)?;
/// assert_eq!((w.channels(), w.len()), (2, 1001));
/// # Ok::<(), activeinf_sim::disturbance::CsvError>(())
/// ```
pub fn read_csv(path: &Path, channels: usize, samples: usize) -> Result<NoiseSignal, CsvError> {
    let source = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => parse_csv(&text, &source, channels, samples),
        Err(error) => Err(CsvError::Io { source_name: source, error }),
    }
}

/// Parses `samples` rows of `channels` columns from CSV `text`, naming it
/// `source_name` in error messages (format in the
/// [module documentation](crate::disturbance)).
///
/// # Errors
///
/// [`CsvError`]: no channels requested, too few rows, a row with the wrong
/// number of columns, a blank line inside the data, or a value that is not a
/// number or not finite.
pub fn parse_csv(text: &str, source_name: &str, channels: usize, samples: usize) -> Result<NoiseSignal, CsvError> {
    if channels == 0 {
        return Err(CsvError::NoChannels { source_name: source_name.to_string() });
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text.lines().collect();
    // Blank lines after this index are the allowed trailing ones.
    let end = lines.iter().rposition(|l| !l.trim().is_empty()).map_or(0, |i| i + 1);
    let first_data = match lines.first() {
        Some(first) if !first.trim().is_empty() && !first.split(',').all(|f| f.trim().parse::<f64>().is_ok()) => 1,
        _ => 0,
    };

    let capacity = samples.min(end.saturating_sub(first_data)).saturating_mul(channels);
    let mut data = Vec::with_capacity(capacity);
    let mut rows = 0;
    for (index, line) in lines.iter().enumerate().take(end).skip(first_data) {
        if rows == samples {
            break;
        }
        if line.trim().is_empty() {
            return Err(CsvError::BlankLine { source_name: source_name.to_string(), line: index + 1 });
        }
        let found = line.split(',').count();
        if found != channels {
            return Err(CsvError::ColumnCount {
                source_name: source_name.to_string(),
                line: index + 1,
                expected: channels,
                found,
            });
        }
        for (column, field) in line.split(',').enumerate() {
            let field = field.trim();
            match field.parse::<f64>() {
                Ok(value) if value.is_finite() => data.push(value),
                Ok(_) => {
                    return Err(CsvError::NonFinite {
                        source_name: source_name.to_string(),
                        line: index + 1,
                        column: column + 1,
                        text: field.to_string(),
                    })
                }
                Err(_) => {
                    return Err(CsvError::NotANumber {
                        source_name: source_name.to_string(),
                        line: index + 1,
                        column: column + 1,
                        text: field.to_string(),
                    })
                }
            }
        }
        rows += 1;
    }
    if rows < samples {
        return Err(CsvError::TooFewRows { source_name: source_name.to_string(), found: rows, needed: samples });
    }
    Ok(NoiseSignal::from_parts(channels, samples, data))
}

/// Why a disturbance file could not be used. Line and column numbers count
/// from 1, as editors show them.
#[derive(Debug)]
#[non_exhaustive]
pub enum CsvError {
    /// The file could not be read.
    Io {
        /// The file, as given.
        source_name: String,
        /// The underlying error.
        error: io::Error,
    },
    /// Zero channels were requested.
    NoChannels {
        /// The file or text name.
        source_name: String,
    },
    /// The data ended before `needed` rows.
    TooFewRows {
        /// The file or text name.
        source_name: String,
        /// Data rows present (after any header).
        found: usize,
        /// Rows required: one per sample.
        needed: usize,
    },
    /// A row has the wrong number of comma-separated fields.
    ColumnCount {
        /// The file or text name.
        source_name: String,
        /// Line of the row.
        line: usize,
        /// Columns required: one per channel.
        expected: usize,
        /// Columns present.
        found: usize,
    },
    /// A blank line with more data after it.
    BlankLine {
        /// The file or text name.
        source_name: String,
        /// Line of the blank line.
        line: usize,
    },
    /// A field that does not read as a number.
    NotANumber {
        /// The file or text name.
        source_name: String,
        /// Line of the field.
        line: usize,
        /// Column of the field.
        column: usize,
        /// The field, trimmed.
        text: String,
    },
    /// A field that reads as infinity or NaN.
    NonFinite {
        /// The file or text name.
        source_name: String,
        /// Line of the field.
        line: usize,
        /// Column of the field.
        column: usize,
        /// The field, trimmed.
        text: String,
    },
}

impl CsvError {
    /// The file or text name the error refers to.
    pub fn source_name(&self) -> &str {
        match self {
            CsvError::Io { source_name, .. }
            | CsvError::NoChannels { source_name }
            | CsvError::TooFewRows { source_name, .. }
            | CsvError::ColumnCount { source_name, .. }
            | CsvError::BlankLine { source_name, .. }
            | CsvError::NotANumber { source_name, .. }
            | CsvError::NonFinite { source_name, .. } => source_name,
        }
    }
}

/// The field quoted with escapes (so the message stays on one line) and cut
/// to a readable length.
struct Quoted<'a>(&'a str);

impl fmt::Display for Quoted<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const LIMIT: usize = 40;
        match self.0.char_indices().nth(LIMIT) {
            Some((cut, _)) => write!(f, "{:?}…", &self.0[..cut]),
            None => write!(f, "{:?}", self.0),
        }
    }
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        std::format!("{n} {word}")
    } else {
        std::format!("{n} {word}s")
    }
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CsvError::Io { source_name, error } => write!(f, "{source_name}: cannot read the file: {error}"),
            CsvError::NoChannels { source_name } => {
                write!(f, "{source_name}: no channels requested: a disturbance needs at least one column")
            }
            CsvError::TooFewRows { source_name, found, needed } => {
                write!(f, "{source_name}: found {}, need {needed} (one per sample)", plural(*found, "data row"))
            }
            CsvError::ColumnCount { source_name, line, expected, found } => {
                write!(f, "{source_name}:{line}: expected {}, found {found}", plural(*expected, "column"))
            }
            CsvError::BlankLine { source_name, line } => {
                write!(f, "{source_name}:{line}: blank line inside the data: blank lines are only allowed at the end")
            }
            CsvError::NotANumber { source_name, line, column, text } => {
                write!(f, "{source_name}:{line}:{column}: expected a number, found {}", Quoted(text))
            }
            CsvError::NonFinite { source_name, line, column, text } => write!(
                f,
                "{source_name}:{line}:{column}: {} is not finite: disturbances must be finite numbers",
                Quoted(text)
            ),
        }
    }
}

impl std::error::Error for CsvError {}

#[cfg(test)]
mod tests {
    use super::*;

    const NAME: &str = "disturbance.csv";

    fn parse(text: &str, channels: usize, samples: usize) -> Result<NoiseSignal, CsvError> {
        parse_csv(text, NAME, channels, samples)
    }

    fn message(text: &str, channels: usize, samples: usize) -> String {
        let error = parse(text, channels, samples).unwrap_err();
        let message = error.to_string();
        assert!(message.starts_with(NAME) && !message.contains('\n'), "{message}");
        message
    }

    #[test]
    fn reads_rows_as_samples() {
        let w = parse(" 1, -2.5\n3e-1 ,4\n\t5,6 \n", 2, 3).unwrap();
        assert_eq!((w.channels(), w.len()), (2, 3));
        assert_eq!(w.as_slice(), &[1.0, -2.5, 0.3, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn header_is_detected_by_its_fields() {
        let with_header = parse("w1,w2\n1,2\n3,4\n", 2, 2).unwrap();
        assert_eq!(with_header.as_slice(), &[1.0, 2.0, 3.0, 4.0]);
        // A first line of numbers is data, not a header.
        let without = parse("1,2\n3,4\n", 2, 2).unwrap();
        assert_eq!(without.as_slice(), &[1.0, 2.0, 3.0, 4.0]);
        // One non-number is enough, and a header's width is not checked.
        let partial = parse("label, 2\n1,2\n", 2, 1).unwrap();
        assert_eq!(partial.as_slice(), &[1.0, 2.0]);
        let wide = parse("a,b,c\n1,2\n", 2, 1).unwrap();
        assert_eq!(wide.as_slice(), &[1.0, 2.0]);
        // Only the first line can be a header: a later one is an error.
        assert_eq!(message("w1,w2\n1,2\nw1,w2\n", 2, 2), "disturbance.csv:3:1: expected a number, found \"w1\"");
    }

    #[test]
    fn header_with_byte_order_mark_and_crlf() {
        let w = parse("\u{feff}w\r\n0.5\r\n0.25\r\n", 1, 2).unwrap();
        assert_eq!(w.as_slice(), &[0.5, 0.25]);
    }

    #[test]
    fn trailing_blank_lines_are_allowed() {
        let w = parse("1\n2\n\n  \n\n", 1, 2).unwrap();
        assert_eq!(w.as_slice(), &[1.0, 2.0]);
    }

    #[test]
    fn extra_rows_are_ignored_unparsed() {
        let w = parse("1,2\n3,4\nnot, even, data\n", 2, 2).unwrap();
        assert_eq!(w.as_slice(), &[1.0, 2.0, 3.0, 4.0]);
        assert!(parse("1,2\n3,4\n", 2, 0).unwrap().is_empty());
    }

    #[test]
    fn too_few_rows_says_how_many() {
        assert_eq!(message("w1,w2\n1,2\n3,4\n\n", 2, 5), "disturbance.csv: found 2 data rows, need 5 (one per sample)");
        assert!(message("", 1, 1).contains("found 0 data rows"));
        assert!(message("w\n", 1, 1).contains("found 0 data rows"));
        assert!(message("1\n", 1, 2).contains("found 1 data row,"));
        let error = parse("1\n", 1, 2).unwrap_err();
        assert!(matches!(error, CsvError::TooFewRows { found: 1, needed: 2, .. }));
    }

    #[test]
    fn wrong_column_count_names_the_line() {
        assert_eq!(
            message("a,b\n1,2\n1,2\n1,2\n1,2\n1,2\n1,2,3\n", 2, 7),
            "disturbance.csv:7: expected 2 columns, found 3"
        );
        assert_eq!(message("1\n2,3\n", 1, 2), "disturbance.csv:2: expected 1 column, found 2");
        // A trailing comma is an empty last column.
        assert_eq!(message("1,2\n1,2,\n", 2, 2), "disturbance.csv:2: expected 2 columns, found 3");
        let error = parse("1\n2,3\n", 1, 2).unwrap_err();
        assert!(matches!(error, CsvError::ColumnCount { line: 2, expected: 1, found: 2, .. }));
    }

    #[test]
    fn non_number_names_line_column_and_text() {
        assert_eq!(message("1,2\n3,x4\n", 2, 2), "disturbance.csv:2:2: expected a number, found \"x4\"");
        assert_eq!(message("1,2,3\n1,,2\n", 3, 2), "disturbance.csv:2:2: expected a number, found \"\"");
        let long = std::format!("1,{}\n", "y".repeat(100));
        let text = message(&std::format!("1,2\n{long}"), 2, 2);
        assert!(text.ends_with("…") && text.len() < 120, "{text}");
        let error = parse("1,2\n3,x4\n", 2, 2).unwrap_err();
        assert!(matches!(&error, CsvError::NotANumber { line: 2, column: 2, text, .. } if text == "x4"));
    }

    #[test]
    fn non_finite_values_are_rejected() {
        assert_eq!(
            message("1\ninf\n", 1, 2),
            "disturbance.csv:2:1: \"inf\" is not finite: disturbances must be finite numbers"
        );
        assert!(matches!(parse("NaN\n", 1, 1), Err(CsvError::NonFinite { line: 1, column: 1, .. })));
        assert!(matches!(parse("1e999\n", 1, 1), Err(CsvError::NonFinite { .. })));
    }

    #[test]
    fn blank_line_inside_the_data_is_an_error() {
        assert_eq!(
            message("1\n\n2\n", 1, 2),
            "disturbance.csv:2: blank line inside the data: blank lines are only allowed at the end"
        );
        assert!(matches!(parse("\n1\n", 1, 1), Err(CsvError::BlankLine { line: 1, .. })));
    }

    #[test]
    fn zero_channels_is_an_error() {
        assert!(message("1\n", 0, 1).contains("no channels requested"));
    }

    #[test]
    fn missing_file_names_the_file() {
        let path = std::env::temp_dir().join("activeinf-no-such-disturbance.csv");
        let error = read_csv(&path, 1, 1).unwrap_err();
        assert!(matches!(&error, CsvError::Io { error, .. } if error.kind() == io::ErrorKind::NotFound));
        let text = error.to_string();
        assert!(text.starts_with(&path.display().to_string()) && text.contains("cannot read the file"), "{text}");
        assert_eq!(error.source_name(), path.display().to_string());
    }

    #[test]
    fn reads_a_file() {
        let path = std::env::temp_dir().join(std::format!("activeinf-disturbance-{}.csv", std::process::id()));
        std::fs::write(&path, "w1,w2\n1,2\n3,4\n").unwrap();
        let result = read_csv(&path, 2, 2);
        let short = read_csv(&path, 2, 3);
        std::fs::remove_file(&path).unwrap();
        assert_eq!(result.unwrap().as_slice(), &[1.0, 2.0, 3.0, 4.0]);
        assert!(short.unwrap_err().to_string().starts_with(&std::format!("{}: found 2", path.display())));
    }
}
