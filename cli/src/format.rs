//! Printing exact matrices: aligned text tables for people, ordered JSON with
//! exact strings for programs.

use std::fmt::Write as _;

use activeinf_exact::{format_rational, Matrix};
use serde_json::Value;

/// Spaces before the first column and between columns.
const GAP: usize = 2;

/// Every entry of `m` as an exact fraction such as `-5/2`.
pub fn exact_cells(m: &Matrix) -> Vec<Vec<String>> {
    m.row_iter().map(|row| row.iter().map(format_rational).collect()).collect()
}

/// `m` as a block of text: one line per row, every column right-aligned to
/// its widest entry.
pub fn render_matrix(m: &Matrix) -> String {
    render_table(None, &exact_cells(m).into_iter().map(|cells| (String::new(), cells)).collect::<Vec<_>>())
}

/// A right-aligned table. `header` is an optional line of column headings
/// (with a label for the row-label column); each row has a label (may be
/// empty) and its cells. Columns take the width of their widest cell or
/// heading, so fractions of any size line up.
pub fn render_table(header: Option<(&str, &[String])>, rows: &[(String, Vec<String>)]) -> String {
    let columns = rows.iter().map(|(_, cells)| cells.len()).chain(header.map(|(_, h)| h.len())).max().unwrap_or(0);
    let mut widths = vec![0usize; columns];
    let mut label_width = header.map_or(0, |(label, _)| width(label));
    let mut measure = |cells: &[String]| {
        for (w, cell) in widths.iter_mut().zip(cells) {
            *w = (*w).max(width(cell));
        }
    };
    if let Some((_, headings)) = header {
        measure(headings);
    }
    for (label, cells) in rows {
        measure(cells);
        label_width = label_width.max(width(label));
    }

    let mut out = String::new();
    let mut line = |label: &str, cells: &[String]| {
        let mut text = String::new();
        // Labels are left-aligned so that `d=0`, `d=10` read as a list.
        let _ = write!(text, "{label:<label_width$}");
        for (cell, &w) in cells.iter().zip(&widths) {
            let pad = GAP + w - width(cell);
            let _ = write!(text, "{:pad$}{cell}", "");
        }
        out.push_str(text.trim_end());
        out.push('\n');
    };
    if let Some((label, headings)) = header {
        line(label, headings);
    }
    for (label, cells) in rows {
        line(label, cells);
    }
    out
}

/// Display width in characters: headings may hold non-ASCII symbols.
fn width(text: &str) -> usize {
    text.chars().count()
}

/// `m` as a JSON array of rows of exact strings.
pub fn json_matrix(m: &Matrix) -> Value {
    Value::Array(
        m.row_iter().map(|row| Value::Array(row.iter().map(|q| Value::String(format_rational(q))).collect())).collect(),
    )
}

/// A one-line JSON object with its keys in the given order (`serde_json`'s
/// own maps sort their keys, and the documented output order is part of the
/// interface).
pub fn json_object(fields: &[(&str, Value)]) -> String {
    let body: Vec<String> =
        fields.iter().map(|(key, value)| format!("{}: {}", Value::String((*key).to_string()), spaced(value))).collect();
    format!("{{{}}}", body.join(", "))
}

/// `value` in the same spacing as [`json_object`]: `[a, b]` rather than `[a,b]`.
fn spaced(value: &Value) -> String {
    match value {
        Value::Array(items) => format!("[{}]", items.iter().map(spaced).collect::<Vec<_>>().join(", ")),
        Value::Object(map) => {
            let body: Vec<String> =
                map.iter().map(|(k, v)| format!("{}: {}", Value::String(k.clone()), spaced(v))).collect();
            format!("{{{}}}", body.join(", "))
        }
        scalar => scalar.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    #[test]
    fn columns_are_right_aligned() {
        let m = Matrix::from_rows(vec![vec![r(0, 1), r(0, 1), r(1, 1)], vec![r(0, 1), r(-5, 2), r(1, 1)]]);
        assert_eq!(render_matrix(&m), "  0     0  1\n  0  -5/2  1\n");
    }

    #[test]
    fn headings_widen_columns() {
        let headings = ["-10".to_string(), "0".to_string()];
        let rows = vec![("d=0".to_string(), vec!["0".to_string(), "1".to_string()])];
        assert_eq!(render_table(Some(("j:", &headings)), &rows), "j:   -10  0\nd=0    0  1\n");
    }

    #[test]
    fn json_keeps_key_order() {
        let text = json_object(&[("z", Value::from(1)), ("a", Value::from(vec!["1/2"]))]);
        assert_eq!(text, r#"{"z": 1, "a": ["1/2"]}"#);
        let parsed: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(parsed["a"][0], "1/2");
    }
}
