//! `activeinf finite-differences`: the study of thesis §4.2. Derivatives up to
//! order 6 of `y(t) = sin t + 3 cos(t/10) + t³/100` estimated by backward,
//! forward and central differences, their mean squared errors (tables
//! 4.2–4.4) next to the values the thesis prints, and optionally figures
//! 4.1–4.5 as SVG and PNG.
//!
//! The computation is `activeinf_sim::finite_difference_study`, which documents how it
//! follows listings B.4 and B.5 (each order with its own stencil; the first
//! and last `p + o − 1` samples left out of every mean).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use activeinf_exact::stencil::Stencil;
use activeinf_exact::{parse_rational, to_f64};
use activeinf_sim::finite_difference_study::{mse_table, MseTable, DURATION, STUDY_MAX_ORDER};
use clap::Args;
use serde_json::Value;

use crate::error::{usage, Failure};
use crate::plot::find_font;

/// Options of `activeinf finite-differences`.
#[derive(Debug, Args)]
pub struct FiniteDifferencesArgs {
    /// Print the MSE tables as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write finite_differences.json and figures 4.1–4.5 (fig4_*.svg and
    /// fig4_*.png) into DIR, creating it if missing. The noise of figures
    /// 4.3–4.5 uses seed 2020. PNG text needs a TrueType font (DejaVu Sans or
    /// Liberation Sans in the usual places, or the file named by
    /// ACTIVEINF_FONT); without one only the SVG files are written.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// One of tables 4.2–4.4 with the values the thesis prints.
struct Case {
    table: &'static str,
    h: &'static str,
    accuracy: usize,
    /// Column unit exponents (backward, forward, central), as in the header.
    units: [i32; 3],
    /// `thesis[d − 1]`: backward, forward, central, in the column's unit,
    /// as printed.
    thesis: [[&'static str; 3]; STUDY_MAX_ORDER],
    /// What a reader should know when comparing.
    note: Option<&'static str>,
}

const CASES: [Case; 3] = [
    Case {
        table: "4.2",
        h: "0.01",
        accuracy: 1,
        units: [-3, -3, -8],
        thesis: [
            ["0.0124", "0.0125", "0.0147"],
            ["0.0530", "0.0530", "0.0033"],
            ["0.1082", "0.1083", "0.0324"],
            ["0.2077", "0.2075", "0.0133"],
            ["0.3000", "0.3008", "0.2396"],
            ["0.5596", "0.5444", "8975.8"],
        ],
        note: None,
    },
    Case {
        table: "4.3",
        h: "0.01",
        accuracy: 2,
        units: [-6, -6, -8],
        thesis: [
            ["0.0006", "0.0006", "0.0147"],
            ["0.0040", "0.0041", "0.0000"],
            ["0.0159", "0.0159", "0.0324"],
            ["0.0389", "0.0387", "0.0000"],
            ["0.3138", "0.1618", "0.2396"],
            ["9122.1", "4181.3", "1.8908e6"],
        ],
        note: Some(
            "the thesis's weights came from floating-point linear solves (listing B.3), ours are exact; the \
             largest difference, central d = 6 with 9 samples, is where errors in the weights are amplified most",
        ),
    },
    Case {
        table: "4.4",
        h: "0.001",
        accuracy: 1,
        units: [-4, -4, -8],
        thesis: [
            ["0.0012", "0.0012", "0.0000"],
            ["0.0053", "0.0053", "0.0000"],
            ["0.0107", "0.0107", "0.0000"],
            ["0.3794", "0.1151", "0.2483"],
            ["50.1636", "50.2149", "110670"],
            ["8.95e11", "1.84e12", "2.4864e12"],
        ],
        note: Some(
            "as printed, the thesis's central column and its d = 5 backward/forward values lie below the round-off \
             floor of f64 samples (backward and central d = 6 even share their weights); they agree with ours if \
             the central column is read in units of 1e-4 and the d = 5 values without a unit",
        ),
    },
];

/// Runs the command: tables to `out`, warnings to `err`, files to `--out`.
pub fn run(args: &FiniteDifferencesArgs, out: &mut impl Write, err: &mut impl Write) -> Result<(), Failure> {
    // Check the directory before the work, so a bad path fails fast.
    if let Some(dir) = &args.out {
        prepare_dir(dir)?;
    }
    let tables: Vec<(&Case, MseTable)> = CASES
        .iter()
        .map(|case| {
            let h = parse_rational(case.h).expect("the sampling times are decimals");
            (case, mse_table(&h, case.accuracy, DURATION, STUDY_MAX_ORDER))
        })
        .collect();
    let json = json_text(&tables);
    let mut written = Vec::new();
    if let Some(dir) = &args.out {
        written = write_outputs(dir, &json, err)?;
    }
    if args.json {
        writeln!(out, "{json}")?;
    } else {
        write!(out, "{}", render_text(&tables))?;
        if let Some(dir) = &args.out {
            writeln!(out, "\nwrote {} files to {}: {}", written.len(), dir.display(), written.join(", "))?;
        }
    }
    Ok(())
}

/// Creates `dir` if missing; anything but a directory there is a usage error.
fn prepare_dir(dir: &Path) -> Result<(), Failure> {
    let shown = dir.display();
    match fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(_) => Err(usage(format!("--out {shown}: exists and is not a directory"))),
        Err(_) => {
            fs::create_dir_all(dir).map_err(|e| usage(format!("--out {shown}: cannot create the directory: {e}")))
        }
    }
}

// ---- JSON -----------------------------------------------------------------

/// `{"cases": [...]}` with keys in the documented order.
fn json_text(tables: &[(&Case, MseTable)]) -> String {
    let cases: Vec<String> = tables
        .iter()
        .map(|(case, table)| {
            let mse: Vec<(&str, String)> = Stencil::ALL
                .iter()
                .map(|&s| (s.name(), Value::from(table.mse(s)).to_string().replace(',', ", ")))
                .collect();
            object(&[
                ("table", Value::from(case.table).to_string()),
                ("h", Value::from(to_f64(&table.h)).to_string()),
                ("accuracy", table.accuracy.to_string()),
                ("duration", Value::from(table.duration).to_string()),
                ("samples", table.samples.to_string()),
                ("evaluated", format!("[{}, {}]", table.evaluated.start, table.evaluated.end)),
                ("mse", object(&mse)),
            ])
        })
        .collect();
    object(&[("cases", format!("[{}]", cases.join(", ")))])
}

/// A JSON object from keys and already serialised values, in order.
fn object(fields: &[(&str, String)]) -> String {
    let body: Vec<String> = fields.iter().map(|(k, v)| format!("{}: {v}", Value::from(*k))).collect();
    format!("{{{}}}", body.join(", "))
}

// ---- Text -----------------------------------------------------------------

/// `v` in units of `10^unit`, in the thesis's style: four decimals, one for
/// thousands, a mantissa and exponent beyond.
fn in_unit(v: f64, unit: i32) -> String {
    let x = v / 10f64.powi(unit);
    if !x.is_finite() {
        "-".to_string()
    } else if x.abs() < 1e3 {
        format!("{x:.4}")
    } else if x.abs() < 1e6 {
        format!("{x:.1}")
    } else {
        format!("{x:.4e}")
    }
}

fn render_text(tables: &[(&Case, MseTable)]) -> String {
    let mut text = String::new();
    text.push_str(
        "MSE of finite-difference derivative estimates of y(t) = sin t + 3 cos(t/10) + t³/100 (thesis §4.2).\n\
         Each column is in the unit of its header; \"ours\" is computed here, \"thesis\" is the value the thesis \
         prints.\n",
    );
    for (case, table) in tables {
        text.push('\n');
        text.push_str(&render_table(case, table));
    }
    text.push_str(
        "\n* round-off dominated: the MSE is more than twice the mean square of the leading Taylor term of the \
         truncation error;\n  the rest is the rounding of the samples, amplified by Σ|w_j|/h^d.\n",
    );
    text
}

fn render_table(case: &Case, table: &MseTable) -> String {
    let o = table.accuracy;
    let order = if o == 1 { "O(h)".to_string() } else { format!("O(h^{o})") };
    let skipped = table.evaluated.start;
    let mut out = format!(
        "Table {}: h = {} s, T = {} s, accuracy {order} (o = {o}); mean over {} of {} samples \
         (the first and last {skipped} left out)\n",
        case.table,
        case.h,
        table.duration,
        table.evaluated.len(),
        table.samples,
    );
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut heading = vec![String::new()];
    let mut sub = vec!["d".to_string()];
    for (stencil, unit) in Stencil::ALL.iter().zip(case.units) {
        heading.push(format!("{} ×1e{unit}", stencil.name()));
        heading.push(String::new());
        sub.push("ours".to_string());
        sub.push("thesis".to_string());
    }
    for d in 1..=table.max_order {
        let mut row = vec![d.to_string()];
        for (c, (stencil, unit)) in Stencil::ALL.iter().zip(case.units).enumerate() {
            let entry = table.column(*stencil).entries[d - 1];
            let mark = if entry.roundoff_dominated() { "*" } else { " " };
            row.push(format!("{}{mark}", in_unit(entry.mse, unit)));
            row.push(case.thesis.get(d - 1).map_or("", |r| r[c]).to_string());
        }
        rows.push(row);
    }
    // Column widths; a stencil's heading spans its two columns.
    let columns = sub.len();
    let mut widths: Vec<usize> = (0..columns)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).chain([sub[c].chars().count()]).max().unwrap_or(0))
        .collect();
    for pair in 0..Stencil::ALL.len() {
        let (a, b) = (1 + 2 * pair, 2 + 2 * pair);
        let need = heading[a].chars().count();
        let have = widths[a] + widths[b] + 2;
        if need > have {
            widths[b] += need - have;
        }
    }
    let gap = "    ";
    let line = |cells: &[String], spans: bool| -> String {
        let mut s = format!("{:<w$}", cells[0], w = widths[0]);
        let mut c = 1;
        while c < columns {
            s.push_str(gap);
            if spans {
                let w = widths[c] + widths[c + 1] + 2;
                s.push_str(&format!("{:^w$}", cells[c]));
                c += 2;
            } else {
                s.push_str(&format!("{:>w$}  {:>w2$}", cells[c], cells[c + 1], w = widths[c], w2 = widths[c + 1]));
                c += 2;
            }
        }
        s.trim_end().to_string() + "\n"
    };
    out.push_str(&line(&heading, true));
    out.push_str(&line(&sub, false));
    for row in &rows {
        out.push_str(&line(row, false));
    }
    if let Some(note) = case.note {
        out.push_str(&wrap(&format!("note: {note}"), 110, "      "));
    }
    out
}

/// `text` broken at spaces into lines of at most `width` characters (longer
/// words stay whole), continuation lines starting with `indent`.
fn wrap(text: &str, width: usize, indent: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.trim().is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            out.push_str(line.trim_end());
            out.push('\n');
            line = indent.to_string();
        } else if !line.is_empty() && !line.ends_with(' ') {
            line.push(' ');
        }
        line.push_str(word);
    }
    out.push_str(line.trim_end());
    out.push('\n');
    out
}

// ---- Files ----------------------------------------------------------------

/// A file staged under a temporary name in the output directory.
struct Staged {
    temp: PathBuf,
    name: String,
}

/// Writes everything under temporary names in `dir`, then renames them all;
/// on failure removes what it staged, so no half-written file is left under
/// a final name. Returns the final file names.
fn write_outputs(dir: &Path, json: &str, err: &mut impl Write) -> Result<Vec<String>, Failure> {
    let mut staged: Vec<Staged> = Vec::new();
    let result = stage_all(dir, json, err, &mut staged).and_then(|()| {
        for file in &staged {
            let target = dir.join(&file.name);
            fs::rename(&file.temp, &target)
                .map_err(|e| Failure::Failed(format!("cannot write {}: {e}", target.display())))?;
        }
        Ok(())
    });
    match result {
        Ok(()) => Ok(staged.into_iter().map(|f| f.name).collect()),
        Err(e) => {
            for file in &staged {
                let _ = fs::remove_file(&file.temp);
            }
            Err(e)
        }
    }
}

/// The temporary name of `name`: hidden, unique to this process, and with
/// the same extension, which the PNG encoder goes by.
fn temp_path(dir: &Path, name: &str) -> PathBuf {
    let (stem, ext) = name.rsplit_once('.').unwrap_or((name, ""));
    dir.join(format!(".{stem}.partial-{}.{ext}", std::process::id()))
}

fn stage_all(dir: &Path, json: &str, err: &mut impl Write, staged: &mut Vec<Staged>) -> Result<(), Failure> {
    let write_error =
        |path: &Path, e: &dyn std::fmt::Display| Failure::Failed(format!("cannot write {}: {e}", path.display()));
    let stage_text = |name: String, text: &str, staged: &mut Vec<Staged>| -> Result<(), Failure> {
        let temp = temp_path(dir, &name);
        staged.push(Staged { temp: temp.clone(), name });
        fs::write(&temp, text).map_err(|e| write_error(&temp, &e))
    };
    stage_text("finite_differences.json".to_string(), &format!("{json}\n"), staged)?;

    let font = match find_font() {
        Ok(font) => Some(font),
        Err(reason) => {
            writeln!(err, "warning: {reason}; writing the figures as SVG only")?;
            None
        }
    };
    let figures = activeinf_cli::thesis_figures::finite_difference_figures()
        .map_err(|e| Failure::Failed(format!("cannot generate the noise of the figures: {e}")))?;
    for (stem, figure) in figures {
        let svg = figure.to_svg().map_err(|e| Failure::Failed(format!("cannot draw {stem}: {e}")))?;
        stage_text(format!("{stem}.svg"), &svg, staged)?;
        if let Some(font) = font {
            let name = format!("{stem}.png");
            let temp = temp_path(dir, &name);
            staged.push(Staged { temp: temp.clone(), name });
            figure.write_png(&temp, font).map_err(|e| write_error(&temp, &e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_follow_the_thesis_style() {
        assert_eq!(in_unit(1.243e-5, -3), "0.0124");
        assert_eq!(in_unit(8.9758e-5, -8), "8975.8");
        assert_eq!(in_unit(1.8908e-2, -8), "1.8908e6");
    }

    #[test]
    fn thesis_values_parse_in_their_units() {
        for case in &CASES {
            for row in &case.thesis {
                for value in row {
                    assert!(value.parse::<f64>().is_ok(), "{value}");
                }
            }
        }
    }

    #[test]
    fn json_keeps_the_documented_order() {
        let h = parse_rational("0.01").unwrap();
        let tables = vec![(&CASES[0], mse_table(&h, 1, 1.0, STUDY_MAX_ORDER))];
        let text = json_text(&tables);
        let b = text.find("\"backward\"").unwrap();
        let f = text.find("\"forward\"").unwrap();
        let c = text.find("\"central\"").unwrap();
        assert!(b < f && f < c, "{text}");
        let value: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(value["cases"][0]["h"], 0.01);
        assert_eq!(value["cases"][0]["mse"]["central"].as_array().unwrap().len(), STUDY_MAX_ORDER);
    }

    /// Half a unit in the last digit of `printed`, a value printed in units
    /// of `10^unit`: how far from it the value it was rounded from can lie.
    fn half_unit_of(printed: &str, unit: i32) -> f64 {
        let (mantissa, exponent) = printed.split_once('e').unwrap_or((printed, "0"));
        let decimals = mantissa.split_once('.').map_or(0, |(_, fraction)| fraction.len());
        let exponent: i32 = exponent.parse().expect("an integer exponent");
        0.5 * 10f64.powi(exponent - decimals as i32 + unit)
    }

    #[test]
    fn half_units_follow_the_printed_digits() {
        for (printed, unit, half) in [("0.0124", 0, 0.5e-4), ("8.95e11", -4, 0.5e5), ("110670", -8, 0.5e-8)] {
            assert!((half_unit_of(printed, unit) / half - 1.0).abs() < 1e-15, "{printed}");
        }
    }

    /// Tables 4.2–4.4 cell by cell against the values the thesis prints
    /// (`CASES`, transcribed from the thesis and checked against its text).
    ///
    /// An MSE is the truncation error's mean square plus what rounding the
    /// samples adds, at most `2√truncation·r + r²` with `r` the worst-case
    /// round-off of [`MseEntry::roundoff`]. Where that is below half a unit of
    /// the last printed digit, the cell is truncation alone, the same on any
    /// machine, and ours must round to the printed value: within half a
    /// printed unit plus that round-off (24 of the 54 cells). Elsewhere the
    /// value depends on how the samples were rounded, and both the printed
    /// value and ours must lie within the round-off allowance of the leading
    /// Taylor term `t` (the printed one also within half a printed unit),
    /// widened by 1 % of `t` for the higher Taylor terms (where round-off is
    /// negligible they move the MSE by at most 0.1 % of `t`). That checks the
    /// Taylor term and keeps the two within twice the allowance of each other.
    #[test]
    fn tables_agree_with_the_thesis_cell_by_cell() {
        let mut truncation_cells = 0;
        for case in &CASES {
            let table = mse_table(&parse_rational(case.h).unwrap(), case.accuracy, DURATION, STUDY_MAX_ORDER);
            for (c, (stencil, unit)) in Stencil::ALL.iter().zip(case.units).enumerate() {
                for (d, entry) in table.column(*stencil).entries.iter().enumerate() {
                    let text = case.thesis[d][c];
                    let printed = text.parse::<f64>().unwrap() * 10f64.powi(unit);
                    let half = half_unit_of(text, unit);
                    let t = entry.truncation;
                    let rounding = 2.0 * t.sqrt() * entry.roundoff + entry.roundoff.powi(2);
                    let cell = format!(
                        "table {} {} d = {}: ours {:e}, printed {text}",
                        case.table,
                        stencil.name(),
                        d + 1,
                        entry.mse
                    );
                    if rounding < half {
                        truncation_cells += 1;
                        assert!((entry.mse - printed).abs() <= half + rounding, "{cell}");
                    } else {
                        let allowance = rounding + 0.01 * t;
                        assert!((printed - t).abs() <= allowance + half, "{cell}, Taylor term {t:e}");
                        assert!((entry.mse - t).abs() <= allowance, "{cell}, Taylor term {t:e}");
                    }
                }
            }
        }
        assert_eq!(truncation_cells, 24, "cells free of round-off at the printed precision");
    }

    #[test]
    fn notes_wrap_at_spaces() {
        assert_eq!(wrap("note: a bb ccc", 8, "  "), "note: a\n  bb ccc\n");
        assert_eq!(wrap("short", 80, "  "), "short\n");
    }
}
