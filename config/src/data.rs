//! `DATA.csv`, the recorded data an observer runs on (`activeinf observe`)
//! and `activeinf simulate --write-data` writes.
//!
//! One header line, then one line per sample. The columns are `t` (seconds,
//! strictly increasing by the configuration's sample time), `u_0 … u_{l−1}`
//! (the applied input; required for an observer with a known input,
//! optional otherwise, where it is the truth the input estimate is scored
//! against), `y_0 … y_{q−1}` (the measured outputs, required) and
//! optionally `x_0 … x_{n−1}` (the true states, for evaluation), in any
//! order. n, l and q are those of the configuration's plant.
//!
//! The numbers are read by [`crate::table`], the one CSV reader of the tool.
//! Every problem is an error naming the file and line, nothing is written:
//! a missing, unknown or repeated column; a column beyond the model's
//! count; a line with the wrong number of fields; a field that is not a
//! finite number; times that do not increase, are not uniform or whose
//! step is not the configuration's sample time. For an observer
//! ([`DataShape::missing_outputs`]) an empty field in a `y_i` column is a
//! missing sample, read as NaN; `nan` written out is still an error.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{self, Write};

use crate::error::{usage, Failure};
use crate::table::{Options, Table};

/// How many channels of each kind the model has, and which are required.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DataShape {
    /// States n (columns `x_i`, optional).
    pub states: usize,
    /// Inputs l (columns `u_i`).
    pub inputs: usize,
    /// Outputs q (columns `y_i`, required).
    pub outputs: usize,
    /// Why the `u_i` columns are required, if they are (shown when one is
    /// missing); without it they are all given or none.
    pub inputs_required: Option<&'static str>,
    /// Whether an empty field in a `y_i` column is a missing sample (NaN,
    /// for an observer, which holds its estimate over it) rather than an
    /// error.
    pub missing_outputs: bool,
}

/// A data file's contents, row-major per kind.
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// Sample times.
    pub t: Vec<f64>,
    /// Inputs (`len × l`), if the file has them.
    pub u: Option<Vec<f64>>,
    /// Outputs (`len × q`).
    pub y: Vec<f64>,
    /// True states (`len × n`), if the file has them.
    pub x: Option<Vec<f64>>,
}

impl Data {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Reads the data file at `path` (the `--data` flag's) with [`read_data`].
pub fn load_data(path: &std::path::Path, shape: DataShape, sample_time: f64) -> Result<Data, Failure> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| usage(format!("--data: cannot read {name}: {e}")))?;
    read_data(&text, &name, shape, sample_time)
}

/// Reads `text`, the contents of the data file `name`, for a model of
/// `shape` sampled every `sample_time` seconds. The numbers are read by
/// [`Table`], the one CSV reader; the columns' meaning is checked here.
pub fn read_data(text: &str, name: &str, shape: DataShape, sample_time: f64) -> Result<Data, Failure> {
    let options = Options { missing: shape.missing_outputs.then_some("y_"), ..Options::default() };
    let table = Table::parse_with(text, name, options).map_err(|e| usage(e.to_string()))?;
    let fail = |line: usize, message: String| Err(usage(format!("{name}:{line}: {message}")));
    let mut seen: HashMap<(char, usize), usize> = HashMap::new();
    for (field, column) in table.names().iter().enumerate() {
        let parsed = if column == "t" {
            Some(('t', 0))
        } else {
            column.split_once('_').and_then(|(kind, index)| {
                let kind = match kind {
                    "u" => 'u',
                    "y" => 'y',
                    "x" => 'x',
                    _ => return None,
                };
                let valid = !index.is_empty() && index.bytes().all(|b| b.is_ascii_digit());
                valid.then(|| index.parse().ok().map(|i| (kind, i))).flatten()
            })
        };
        let Some((kind, index)) = parsed else {
            return fail(
                1,
                format!(
                    "column {} is '{column}', not a known column; expected t, u_0…, y_0… and optionally x_0…",
                    field + 1
                ),
            );
        };
        let (limit, what) = match kind {
            'u' => (shape.inputs, "inputs (the columns of plant.B)"),
            'y' => (shape.outputs, "outputs (the rows of plant.C)"),
            'x' => (shape.states, "states (the rows of plant.A)"),
            _ => (1, ""),
        };
        if kind != 't' && index >= limit {
            let range = if limit == 0 { "none".to_string() } else { format!("{kind}_0…{kind}_{}", limit - 1) };
            return fail(
                1,
                format!("column '{column}', but the configuration's model has {limit} {what}: expected {range}"),
            );
        }
        seen.insert((kind, index), field);
    }
    let has = |kind: char, count: usize| (0..count).filter(|i| seen.contains_key(&(kind, *i))).count();
    let missing = |kind: char, count: usize| (0..count).find(|i| !seen.contains_key(&(kind, *i)));
    if !seen.contains_key(&('t', 0)) {
        return fail(1, "missing column 't' (the sample times in seconds)".into());
    }
    if let Some(i) = missing('y', shape.outputs) {
        return fail(1, format!("missing column 'y_{i}': the configuration's model has {} outputs", shape.outputs));
    }
    let inputs_given = has('u', shape.inputs);
    if (shape.inputs_required.is_some() || inputs_given > 0) && inputs_given < shape.inputs {
        let i = missing('u', shape.inputs).unwrap_or(0);
        let why = shape.inputs_required.unwrap_or("give every input or none");
        return fail(1, format!("missing column 'u_{i}': {why} ({} in the model)", shape.inputs));
    }
    let states_given = has('x', shape.states);
    if states_given > 0 && states_given < shape.states {
        let i = missing('x', shape.states).unwrap_or(0);
        return fail(
            1,
            format!("missing column 'x_{i}': the true states are all given (x_0…x_{}) or none", shape.states - 1),
        );
    }
    let rows = table.rows();
    if rows < 2 {
        let line = table.line_of_row(rows.saturating_sub(1)).unwrap_or(1);
        return fail(line, format!("{rows} data lines; expected at least 2 samples"));
    }
    let columns = table.columns();
    let channels = |kind: char, count: usize| -> Vec<f64> {
        (0..rows).flat_map(|k| (0..count).map(move |i| (k, i))).map(|(k, i)| columns[seen[&(kind, i)]][k]).collect()
    };
    let t = columns[seen[&('t', 0)]].clone();
    check_times(&table, &t, sample_time)?;
    Ok(Data {
        t,
        u: (inputs_given > 0).then(|| channels('u', shape.inputs)),
        y: channels('y', shape.outputs),
        x: (states_given > 0).then(|| channels('x', shape.states)),
    })
}

/// Checks the times `t` of `table` (its `t` column): increasing, sample k
/// at t₀ + k·h for the sample time h, up to the rounding of times written
/// as short decimals. The one check of a `t` column, whatever the command.
pub fn check_times(table: &Table, t: &[f64], sample_time: f64) -> Result<(), Failure> {
    let fail = |k: usize, message: String| Err(usage(table.row_error(k, message).to_string()));
    for k in 1..t.len() {
        let (time, previous) = (t[k], t[k - 1]);
        if time <= previous {
            return fail(
                k,
                format!(
                    "column 't': {} does not come after {}; expected increasing times",
                    number(time),
                    number(previous)
                ),
            );
        }
        // Times are k·h rounded to the shortest decimal: allow the rounding, not a different step.
        let expected = t[0] + k as f64 * sample_time;
        if (time - expected).abs() > 1e-6 * sample_time {
            return fail(
                k,
                format!(
                    "column 't': {} s is not {} s, sample {k} at the sample time {} s (step {} s from the previous \
                     line); expected uniform samples every sample time",
                    number(time),
                    number(expected),
                    number(sample_time),
                    number(time - previous)
                ),
            );
        }
    }
    Ok(())
}

/// A float as CSV and messages show it: the shortest text that reads back
/// to the same value, in exponent form when very large or small.
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Writes `data` in the format [`read_data`] reads: `t`, `u_i`, `y_i`, `x_i`.
pub fn write_data(w: &mut dyn Write, data: &Data, (n, l, q): (usize, usize, usize)) -> io::Result<()> {
    let mut header = vec!["t".to_string()];
    if data.u.is_some() {
        header.extend((0..l).map(|i| format!("u_{i}")));
    }
    header.extend((0..q).map(|i| format!("y_{i}")));
    if data.x.is_some() {
        header.extend((0..n).map(|i| format!("x_{i}")));
    }
    writeln!(w, "{}", header.join(","))?;
    let mut line = String::new();
    for (k, t) in data.t.iter().enumerate() {
        line.clear();
        let _ = write!(line, "{}", number(*t));
        let parts: [(Option<&Vec<f64>>, usize); 3] = [(data.u.as_ref(), l), (Some(&data.y), q), (data.x.as_ref(), n)];
        for (values, width) in parts {
            if let Some(values) = values {
                for v in &values[k * width..(k + 1) * width] {
                    let _ = write!(line, ",{}", number(*v));
                }
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHAPE: DataShape = DataShape {
        states: 2,
        inputs: 1,
        outputs: 2,
        inputs_required: Some("an observer with a known input reads every input"),
        missing_outputs: true,
    };

    fn read(text: &str) -> Result<Data, String> {
        read_data(text, "d.csv", SHAPE, 0.1).map_err(|e| e.to_string())
    }

    #[test]
    fn columns_in_any_order_round_trip() {
        let data = read("y_1,t,u_0,y_0,x_1,x_0\n1,0,5,2,4,3\n1.5,0.1,5,2,4,3\n").unwrap();
        assert_eq!(data.t, vec![0.0, 0.1]);
        assert_eq!(data.y, vec![2.0, 1.0, 2.0, 1.5]);
        assert_eq!(data.x.as_deref(), Some(&[3.0, 4.0, 3.0, 4.0][..]));
        let mut out = Vec::new();
        write_data(&mut out, &data, (2, 1, 2)).unwrap();
        assert_eq!(read(std::str::from_utf8(&out).unwrap()).unwrap(), data);
    }

    #[test]
    fn every_bad_input_names_its_line() {
        let cases = [
            ("t,u_0,y_0\n0,1,2\n", "d.csv:1: missing column 'y_1'"),
            ("t,y_0,y_1\n0,1,2\n", "d.csv:1: missing column 'u_0'"),
            ("t,u_0,y_0,y_1,y_2\n", "d.csv:1: column 'y_2', but the configuration's model has 2 outputs"),
            ("t,u_0,y_0,y_1,x_0\n", "d.csv:1: missing column 'x_1'"),
            ("t,u_0,y_0,y_1,w_0\n", "d.csv:1: column 5 is 'w_0', not a known column"),
            ("t,u_0,y_0,y_0,y_1\n", "d.csv:1: duplicate column name `y_0` (columns 3 and 4)"),
            ("t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,2\n", "d.csv:3: expected 4 fields (t, u_0, y_0, y_1), found 3"),
            ("t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,NaN,3\n", "d.csv:3: column `y_0`: \"NaN\" is not finite"),
            ("t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,inf,3\n", "d.csv:3: column `y_0`: \"inf\" is not finite"),
            ("t,u_0,y_0,y_1\n0.1,1,2,3\n0,1,2,3\n", "d.csv:3: column 't': 0 does not come after 0.1"),
            ("t,u_0,y_0,y_1\n0,1,2,3\n0.2,1,2,3\n", "d.csv:3: column 't': 0.2 s is not 0.1 s"),
            ("t,u_0,y_0,y_1\n0,1,2,3\n0.1,1,2,3\n0.3,1,2,3\n", "d.csv:4: column 't': 0.3 s is not 0.2"),
            ("t,u_0,y_0,y_1\n0,1,2,3\n", "d.csv:2: 1 data lines; expected at least 2"),
            ("", "d.csv: the file is empty"),
        ];
        for (text, expected) in cases {
            let error = read(text).unwrap_err();
            assert!(error.contains(expected), "{text:?}: {error}");
        }
    }
}
