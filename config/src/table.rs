//! A numeric CSV table: a header row of column names, then rows of numbers.
//!
//! The one CSV reader of the command-line tool: recorded data
//! (`estimate-noise DATA.csv`, columns such as `t`, `u_0`, `y_0`, `x_0`) and
//! disturbance files (`--process-noise FILE.csv`) are read here.
//!
//! # Format
//!
//! * The first line names the columns, comma-separated (`t, y_0, y_1`);
//!   names are trimmed, must not be empty and must differ. With
//!   [`Header::Optional`] a first line made only of numbers is data instead,
//!   and the columns are named by their numbers `1`, `2`, ….
//! * Every other line is one row with one decimal number per column, as
//!   Rust reads them (`1`, `-0.5`, `2.5e-3`); whitespace around a value is
//!   ignored, and values must be finite. With [`Options::missing`] an
//!   empty field of the columns it names is a missing sample, read as NaN.
//! * Blank lines may end the file but not interrupt the data; `\r\n` line
//!   ends and a leading UTF-8 byte-order mark are accepted.
//!
//! Every error is one line that starts with the file name and, where there
//! is one, the line: `data.csv:7: expected 3 fields (t, y_0, y_1), found 2`.
//!
//! ```
//! use activeinf_config::table::Table;
//!
//! let table = Table::parse("t, y_0\n0, 0.5\n0.1, 0.25\n", "data.csv")?;
//! assert_eq!(table.names(), ["t", "y_0"]);
//! assert_eq!(table.column("y_0")?, &[0.5, 0.25]);
//! let missing = table.column("u_0").unwrap_err();
//! assert_eq!(missing.to_string(), "data.csv: missing column `u_0` (the file has: t, y_0)");
//! # Ok::<(), activeinf_config::table::TableError>(())
//! ```

use std::fmt;
use std::io;
use std::path::Path;

/// Whether the first line must name the columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Header {
    /// The first line is the header; a first line of numbers is an error.
    Required,
    /// The first line is a header when any of its fields is not a number,
    /// and otherwise the first row (columns then named `1`, `2`, …).
    Optional,
}

/// How to read a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Whether a header is required.
    pub header: Header,
    /// Read at most this many rows; the lines after them are not parsed, so
    /// a long recording can serve a shorter use.
    pub max_rows: Option<usize>,
    /// The name prefix of the columns (e.g. `y_`) in which an empty field
    /// is a missing sample, read as NaN; elsewhere it is an error.
    pub missing: Option<&'static str>,
}

impl Default for Options {
    /// A required header and every row.
    fn default() -> Self {
        Options { header: Header::Required, max_rows: None, missing: None }
    }
}

/// Named columns of finite numbers, all of the same length.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    source: String,
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    /// The file line (from 1) of each row.
    lines: Vec<usize>,
}

impl Table {
    /// Reads the CSV file at `path` with a required header; errors name the
    /// file as `path` displays.
    ///
    /// # Errors
    ///
    /// A [`TableError`] of [`Problem::Io`] when the file cannot be read
    /// (missing, unreadable, not UTF-8), and otherwise those of
    /// [`Table::parse`].
    pub fn read(path: &Path) -> Result<Table, TableError> {
        Table::read_with(path, Options::default())
    }

    /// Reads the CSV file at `path` as `options` say.
    ///
    /// # Errors
    ///
    /// As [`Table::read`].
    pub fn read_with(path: &Path, options: Options) -> Result<Table, TableError> {
        let source = path.display().to_string();
        match std::fs::read_to_string(path) {
            Ok(text) => Table::parse_with(&text, &source, options),
            Err(error) => Err(TableError::new(source, None, Problem::Io(error))),
        }
    }

    /// Parses CSV `text` with a required header, naming it `source` in
    /// errors.
    ///
    /// # Errors
    ///
    /// [`TableError`]: an empty text, a header of numbers, an empty or
    /// repeated column name, a row with the wrong number of fields, a blank
    /// line inside the data, a field that is not a number or not finite.
    pub fn parse(text: &str, source: &str) -> Result<Table, TableError> {
        Table::parse_with(text, source, Options::default())
    }

    /// Parses CSV `text` as `options` say, naming it `source` in errors.
    ///
    /// # Errors
    ///
    /// As [`Table::parse`]; with [`Header::Optional`] a first line of
    /// numbers is data, not an error.
    pub fn parse_with(text: &str, source: &str, options: Options) -> Result<Table, TableError> {
        let error = |line: Option<usize>, problem: Problem| TableError::new(source.to_string(), line, problem);
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let lines: Vec<&str> = text.lines().collect();
        // Blank lines from this index on are the allowed trailing ones.
        let end = lines.iter().rposition(|l| !l.trim().is_empty()).map_or(0, |i| i + 1);
        if end == 0 {
            return Err(error(None, Problem::Empty));
        }
        let first = lines[0];
        if first.trim().is_empty() {
            return Err(error(Some(1), Problem::BlankHeader));
        }
        let all_numbers = first.split(',').all(|f| f.trim().parse::<f64>().is_ok());
        let (names, first_row) = match (options.header, all_numbers) {
            (Header::Required, true) => return Err(error(Some(1), Problem::NumericHeader(first.trim().to_string()))),
            (Header::Optional, true) => ((1..=first.split(',').count()).map(|i| i.to_string()).collect(), 0),
            (_, false) => (header_names(first).map_err(|p| error(Some(1), p))?, 1),
        };
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        let mut row_lines = Vec::new();
        for (index, line) in lines.iter().enumerate().take(end).skip(first_row) {
            if options.max_rows.is_some_and(|max| row_lines.len() >= max) {
                break;
            }
            let number = index + 1;
            if line.trim().is_empty() {
                return Err(error(Some(number), Problem::BlankLine));
            }
            let found = line.split(',').count();
            if found != names.len() {
                return Err(error(Some(number), Problem::FieldCount { names: names.clone(), found }));
            }
            for ((field, name), column) in line.split(',').zip(&names).zip(&mut columns) {
                let field = field.trim();
                if field.is_empty() && options.missing.is_some_and(|prefix| name.starts_with(prefix)) {
                    column.push(f64::NAN);
                    continue;
                }
                match field.parse::<f64>() {
                    Ok(value) if value.is_finite() => column.push(value),
                    Ok(_) => {
                        return Err(error(Some(number), Problem::NonFinite { name: name.clone(), text: field.into() }))
                    }
                    Err(_) => {
                        return Err(error(Some(number), Problem::NotANumber { name: name.clone(), text: field.into() }))
                    }
                }
            }
            row_lines.push(number);
        }
        Ok(Table { source: source.to_string(), names, columns, lines: row_lines })
    }

    /// The file name errors use.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The columns, in file order, each with one value per row.
    pub fn columns(&self) -> &[Vec<f64>] {
        &self.columns
    }

    /// The number of data rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }

    /// The file line (counted from 1) of data row `row`, for messages about
    /// a value, or `None` past the last row.
    pub fn line_of_row(&self, row: usize) -> Option<usize> {
        self.lines.get(row).copied()
    }

    /// The position of column `name`, if there is one.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The values of column `name`.
    ///
    /// # Errors
    ///
    /// A [`TableError`] "missing column `name` (the file has: …)".
    pub fn column(&self, name: &str) -> Result<&[f64], TableError> {
        match self.index(name) {
            Some(i) => Ok(&self.columns[i]),
            None => Err(TableError::new(
                self.source.clone(),
                None,
                Problem::MissingColumn { name: name.to_string(), names: self.names.clone() },
            )),
        }
    }

    /// An error about data row `row` (its file line, when it exists), for
    /// callers that check the values: "data.csv:12: t is not increasing".
    pub fn row_error(&self, row: usize, message: impl Into<String>) -> TableError {
        TableError::new(self.source.clone(), self.line_of_row(row), Problem::Other(message.into()))
    }

    /// An error about the file as a whole: "data.csv: 3 rows, need at least 16".
    pub fn error(&self, message: impl Into<String>) -> TableError {
        TableError::new(self.source.clone(), None, Problem::Other(message.into()))
    }
}

/// The trimmed names of a header line, checked to be present and distinct.
fn header_names(line: &str) -> Result<Vec<String>, Problem> {
    let names: Vec<String> = line.split(',').map(|n| n.trim().to_string()).collect();
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(Problem::EmptyName { column: i + 1 });
        }
        if let Some(first) = names[..i].iter().position(|n| n == name) {
            return Err(Problem::DuplicateName { name: name.clone(), first: first + 1, again: i + 1 });
        }
    }
    Ok(names)
}

/// Why a table could not be read, with the file and line it concerns.
#[derive(Debug)]
pub struct TableError {
    source: String,
    line: Option<usize>,
    problem: Problem,
}

/// What is wrong, without the place.
#[derive(Debug)]
#[non_exhaustive]
pub enum Problem {
    /// The file could not be read.
    Io(io::Error),
    /// The file has no non-blank line.
    Empty,
    /// The first line is blank where the header belongs.
    BlankHeader,
    /// The first line is numbers where column names belong (the line).
    NumericHeader(String),
    /// A header field is empty (column counted from 1).
    EmptyName {
        /// Position of the column, from 1.
        column: usize,
    },
    /// Two columns have the same name.
    DuplicateName {
        /// The name.
        name: String,
        /// Position of its first column, from 1.
        first: usize,
        /// Position of the repeat, from 1.
        again: usize,
    },
    /// A row has a number of fields other than the header's.
    FieldCount {
        /// The header's names.
        names: Vec<String>,
        /// Fields in the row.
        found: usize,
    },
    /// A blank line with data after it.
    BlankLine,
    /// A field that does not read as a number.
    NotANumber {
        /// Its column.
        name: String,
        /// The field, trimmed.
        text: String,
    },
    /// A field that reads as infinity or NaN.
    NonFinite {
        /// Its column.
        name: String,
        /// The field, trimmed.
        text: String,
    },
    /// A column the caller needs is not in the file.
    MissingColumn {
        /// The column asked for.
        name: String,
        /// The columns the file has.
        names: Vec<String>,
    },
    /// A problem found by the caller in the values.
    Other(String),
}

impl TableError {
    fn new(source: String, line: Option<usize>, problem: Problem) -> Self {
        TableError { source, line, problem }
    }

    /// The file the error concerns.
    pub fn source_name(&self) -> &str {
        &self.source
    }

    /// The line (from 1) the error concerns, if it is about one line.
    pub fn line(&self) -> Option<usize> {
        self.line
    }

    /// What is wrong.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }
}

/// A field quoted with escapes (so the message stays on one line) and cut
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

/// Up to eight names, comma-separated, then how many more.
fn name_list(names: &[String]) -> String {
    const SHOWN: usize = 8;
    let mut list = names.iter().take(SHOWN).map(String::as_str).collect::<Vec<_>>().join(", ");
    if names.len() > SHOWN {
        list.push_str(&format!(", … ({} columns)", names.len()));
    }
    list
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.source)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        f.write_str(": ")?;
        match &self.problem {
            Problem::Io(error) => write!(f, "cannot read the file: {error}"),
            Problem::Empty => f.write_str("the file is empty: expected a header of column names, then rows of numbers"),
            Problem::BlankHeader => f.write_str("blank first line: expected a header of column names such as `t, y_0`"),
            Problem::NumericHeader(line) => {
                write!(
                    f,
                    "missing header: the first line {} is numbers; expected column names such as `t, y_0`",
                    Quoted(line)
                )
            }
            Problem::EmptyName { column } => write!(f, "column {column} of the header has no name"),
            Problem::DuplicateName { name, first, again } => {
                write!(f, "duplicate column name `{name}` (columns {first} and {again}); names must differ")
            }
            Problem::FieldCount { names, found } => {
                let s = if names.len() == 1 { "" } else { "s" };
                write!(f, "expected {} field{s} ({}), found {found}", names.len(), name_list(names))
            }
            Problem::BlankLine => f.write_str("blank line inside the data: blank lines are only allowed at the end"),
            Problem::NotANumber { name, text } => {
                write!(f, "column `{name}`: expected a number, found {}", Quoted(text))
            }
            Problem::NonFinite { name, text } => {
                write!(f, "column `{name}`: {} is not finite: values must be finite numbers", Quoted(text))
            }
            Problem::MissingColumn { name, names } => {
                write!(f, "missing column `{name}` (the file has: {})", name_list(names))
            }
            Problem::Other(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for TableError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.problem {
            Problem::Io(error) => Some(error),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAME: &str = "data.csv";

    fn message(text: &str) -> String {
        message_with(text, Options::default())
    }

    fn message_with(text: &str, options: Options) -> String {
        let error = Table::parse_with(text, NAME, options).unwrap_err();
        let message = error.to_string();
        assert!(message.starts_with(NAME) && !message.contains('\n'), "{message}");
        message
    }

    #[test]
    fn reads_named_columns() {
        let table = Table::parse("t, y_0 ,u_0\n0, 1, -2.5\n 0.1,3e-1 ,4\n", NAME).unwrap();
        assert_eq!(table.names(), ["t", "y_0", "u_0"]);
        assert_eq!(table.rows(), 2);
        assert_eq!(table.column("t").unwrap(), &[0.0, 0.1]);
        assert_eq!(table.column("y_0").unwrap(), &[1.0, 0.3]);
        assert_eq!(table.columns()[2], vec![-2.5, 4.0]);
        assert_eq!((table.index("u_0"), table.index("x_0")), (Some(2), None));
        assert_eq!((table.line_of_row(1), table.line_of_row(2)), (Some(3), None));
        assert_eq!(table.source(), NAME);
    }

    #[test]
    fn byte_order_mark_crlf_and_trailing_blank_lines() {
        let table = Table::parse("\u{feff}w\r\n0.5\r\n0.25\r\n\n  \n", NAME).unwrap();
        assert_eq!(table.names(), ["w"]);
        assert_eq!(table.column("w").unwrap(), &[0.5, 0.25]);
        // A header alone is a table of no rows.
        assert_eq!(Table::parse("a,b\n", NAME).unwrap().rows(), 0);
    }

    #[test]
    fn empty_file_and_missing_header() {
        assert_eq!(message(""), "data.csv: the file is empty: expected a header of column names, then rows of numbers");
        assert!(message("\n \n").contains("the file is empty"));
        assert_eq!(
            message("1, 2\n3, 4\n"),
            "data.csv:1: missing header: the first line \"1, 2\" is numbers; expected column names such as `t, y_0`"
        );
        assert!(message("\n1\n").starts_with("data.csv:1: blank first line"));
    }

    #[test]
    fn bad_names() {
        assert_eq!(
            message("t,y,t\n1,2,3\n"),
            "data.csv:1: duplicate column name `t` (columns 1 and 3); names must differ"
        );
        assert_eq!(message("t,,y\n1,2,3\n"), "data.csv:1: column 2 of the header has no name");
        assert!(message("t,y,\n").contains("column 3 of the header has no name"));
    }

    #[test]
    fn wrong_number_of_fields_names_the_line_and_the_columns() {
        assert_eq!(message("t,y_0\n0,1\n1,2,3\n"), "data.csv:3: expected 2 fields (t, y_0), found 3");
        assert_eq!(message("w\n1\n2,3\n"), "data.csv:3: expected 1 field (w), found 2");
        let wide: Vec<String> = (0..10).map(|i| format!("c{i}")).collect();
        let text = format!("{}\n1\n", wide.join(","));
        assert_eq!(
            message(&text),
            "data.csv:2: expected 10 fields (c0, c1, c2, c3, c4, c5, c6, c7, … (10 columns)), found 1"
        );
    }

    #[test]
    fn bad_values_name_the_line_and_the_column() {
        assert_eq!(message("t,y_0\n0,1\n0.1,x4\n"), "data.csv:3: column `y_0`: expected a number, found \"x4\"");
        assert_eq!(message("t,y_0\n0,\n"), "data.csv:2: column `y_0`: expected a number, found \"\"");
        assert_eq!(
            message("t,y_0\ninf,1\n"),
            "data.csv:2: column `t`: \"inf\" is not finite: values must be finite numbers"
        );
        assert!(message("t\nNaN\n").contains("column `t`: \"NaN\" is not finite"));
        assert!(message("t\n1e999\n").contains("is not finite"));
        let long = message(&format!("t\n{}\n", "y".repeat(100)));
        assert!(long.ends_with('…') && long.len() < 120, "{long}");
        assert_eq!(
            message("t\n1\n\n2\n"),
            "data.csv:3: blank line inside the data: blank lines are only allowed at the end"
        );
    }

    #[test]
    fn missing_column_lists_the_present_ones() {
        let table = Table::parse("t,y_0\n0,1\n", NAME).unwrap();
        let error = table.column("x_0").unwrap_err();
        assert_eq!(error.to_string(), "data.csv: missing column `x_0` (the file has: t, y_0)");
        assert!(matches!(error.problem(), Problem::MissingColumn { name, .. } if name == "x_0"));
        assert_eq!(error.line(), None);
    }

    #[test]
    fn callers_report_value_errors_at_the_row_line() {
        let table = Table::parse("t\n0\n0.2\n0.1\n", NAME).unwrap();
        assert_eq!(table.row_error(2, "t is not increasing").to_string(), "data.csv:4: t is not increasing");
        assert_eq!(table.error("too short").to_string(), "data.csv: too short");
    }

    #[test]
    fn optional_header_and_row_limit() {
        let options = Options { header: Header::Optional, max_rows: Some(2), missing: None };
        let numbered = Table::parse_with("1,2\n3,4\nnot, even, data\n", NAME, options).unwrap();
        assert_eq!(numbered.names(), ["1", "2"]);
        assert_eq!(numbered.columns(), [vec![1.0, 3.0], vec![2.0, 4.0]]);
        let named = Table::parse_with("w1, w2\n1,2\n", NAME, options).unwrap();
        assert_eq!((named.names(), named.rows()), (&["w1".to_string(), "w2".to_string()][..], 1));
        // Only the first line can be a header.
        assert_eq!(message_with("w\n1\nw\n", options), "data.csv:3: column `w`: expected a number, found \"w\"");
    }

    #[test]
    fn empty_fields_are_missing_only_where_asked() {
        let options = Options { missing: Some("y_"), ..Options::default() };
        let table = Table::parse_with("t,y_0\n0,\n1,2\n", NAME, options).unwrap();
        let y = table.column("y_0").unwrap();
        assert!(y[0].is_nan() && y[1] == 2.0);
        assert_eq!(message_with("t,y_0\n,1\n", options), "data.csv:2: column `t`: expected a number, found \"\"");
        assert_eq!(
            message_with("t,y_0\n0,nan\n", options),
            "data.csv:2: column `y_0`: \"nan\" is not finite: values must be finite numbers"
        );
        assert!(Table::parse("t,y_0\n0,\n", NAME).is_err());
    }

    #[test]
    fn files_are_read_and_missing_ones_named() {
        let dir = std::env::temp_dir();
        let missing = dir.join("activeinf-no-such-table.csv");
        let error = Table::read(&missing).unwrap_err();
        assert!(matches!(error.problem(), Problem::Io(e) if e.kind() == io::ErrorKind::NotFound));
        assert!(error.to_string().starts_with(&format!("{}: cannot read the file", missing.display())));
        let path = dir.join(format!("activeinf-table-{}.csv", std::process::id()));
        std::fs::write(&path, "t,y\n0,1\n").unwrap();
        let table = Table::read(&path);
        std::fs::remove_file(&path).unwrap();
        assert_eq!(table.unwrap().column("y").unwrap(), &[1.0]);
    }
}
