//! Thesis tables 4.2–4.4: mean squared errors of finite-difference estimates
//! of the derivatives of y(t) = sin t + 3 cos(t/10) + t³/100 (§4.2).
//!
//! Next to each MSE are the two estimates that explain it: the mean square of
//! the leading Taylor term of the error (what exact arithmetic would give) and
//! the square of the round-off estimate ε·Σ|w_j|·max(|y| + |t y'|)/h^d. Where
//! the MSE is far above the first, rounding of the samples dominates.
//!
//! `cargo run --example finite_differences` (the `exact` feature of the
//! runtime, which the study needs, comes with this crate's dev-dependencies).

use activeinf::runtime::exact::parse_rational;
use activeinf::runtime::exact::stencil::Stencil;
use activeinf::runtime::fd_study::mse_table;

fn main() {
    let cases = [("4.2", "0.01", 1), ("4.3", "0.01", 2), ("4.4", "0.001", 1)];
    for (name, h, accuracy) in cases {
        let h_exact = parse_rational(h).expect("a decimal sampling time");
        let table = mse_table(&h_exact, accuracy, 10.0, 6);
        println!(
            "Table {name}: h = {h} s, T = 10 s, o = {accuracy}; mean over samples {}..{} of {}",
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
