//! Thesis tables 4.2–4.4: mean squared errors of finite-difference estimates
//! of the derivatives of y(t) = sin t + 3 cos(t/10) + t³/100 (§4.2).
//!
//! Next to each MSE are the two estimates that explain it: the mean square of
//! the leading Taylor term of the error (what exact arithmetic would give) and
//! the square of the round-off estimate ε·Σ|w_j|·max(|y| + |t y'|)/h^d. Where
//! the MSE is far above the first, rounding of the samples dominates.
//!
//! It also writes figures 4.1–4.5 (SVG, and PNG when a TrueType font is
//! found) to the folder given as its argument, `out/finite_differences` by
//! default.
//!
//! `cargo run --release -p activeinf-research --example finite_differences [DIR]`

use activeinf_exact::parse_rational;
use activeinf_exact::stencil::Stencil;
use activeinf_sim::finite_difference_study::{mse_table, DURATION, STUDY_MAX_ORDER};

fn main() {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "out/finite_differences".into());
    print_tables();
    write_figures(std::path::Path::new(&dir));
}

/// Tables 4.2–4.4 with the two estimates beside each MSE.
fn print_tables() {
    let cases = [("4.2", "0.01", 1), ("4.3", "0.01", 2), ("4.4", "0.001", 1)];
    for (name, h, accuracy) in cases {
        let h_exact = parse_rational(h).expect("a decimal sampling time");
        let table = mse_table(&h_exact, accuracy, DURATION, STUDY_MAX_ORDER);
        println!(
            "Table {name}: h = {h} s, T = {DURATION} s, o = {accuracy}; mean over samples {}..{} of {}",
            table.evaluated.start, table.evaluated.end, table.samples
        );
        println!("  d  stencil         MSE   Taylor²  round-off²");
        for d in 1..=table.max_order {
            for stencil in Stencil::ALL {
                let e = table.column(stencil).entries[d - 1];
                let mark = if e.roundoff_dominated() { '*' } else { ' ' };
                println!(
                    "  {d}  {:<9} {:9.3e}{mark} {:8.2e}  {:8.2e}",
                    stencil.name(),
                    e.mse,
                    e.truncation,
                    e.roundoff * e.roundoff
                );
            }
        }
        println!("  * round-off dominated\n");
    }
}

fn write_figures(dir: &std::path::Path) {
    std::fs::create_dir_all(dir).expect("the output folder can be created");
    let font = activeinf_plot::find_font().ok();
    for (stem, figure) in activeinf_cli::thesis_figures::finite_difference_figures().expect("valid noise parameters") {
        std::fs::write(dir.join(format!("{stem}.svg")), figure.to_svg().expect("the figure draws")).expect("writable");
        if let Some(font) = font {
            figure.write_png(&dir.join(format!("{stem}.png")), font).expect("the figure draws");
        }
    }
    println!("figures 4.1–4.5 written to {}", dir.display());
}

#[cfg(test)]
mod tests {
    /// The example runs to its end and writes figures 4.1–4.5.
    #[test]
    fn runs_to_its_end() {
        let dir = activeinf_research::scratch_dir("finite_differences");
        super::print_tables();
        super::write_figures(&dir);
        let entries = std::fs::read_dir(&dir).expect("the figures' folder");
        let svgs = entries.filter(|e| e.as_ref().is_ok_and(|e| e.path().extension().is_some_and(|x| x == "svg")));
        let figures = svgs.count();
        assert!(figures >= 5, "{figures} SVG files for figures 4.1–4.5");
        std::fs::remove_dir_all(&dir).expect("the scratch folder is removed");
    }
}
