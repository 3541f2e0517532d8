//! Thesis §5.4.2, table 5.2 and figures 5.5–5.6: the on-line loop of
//! table 5.1 (see `figure_5_4`) with larger noise (σ = 0.3 m/s) or rougher
//! noise (s = 0.05 s), each without and with raised learning rates. The
//! agent's precisions follow the noise, as in the thesis: it knows its noise.
//!
//! ```text
//! cargo run --release -p activeinf-research --example figures_5_5_5_6 [OUTPUT_DIR]   # default out/figures_5_5_5_6
//! ```
//!
//! Table 5.2's columns are shifted in the thesis (the column o is missing
//! from its header, so α_u fell off); the rows are read as in
//! `examples/configs/table5_2_*.toml`, which explain the reading:
//!
//! | row | σ_{w,z} | s_{w,z} | α_μ | α_u | figure |
//! |-----|---------|---------|-----|-----|--------|
//! | increased σ | 0.3 | 0.1 | 0.2 | 0.1 | 5.5a |
//! | … with adjusted rates | 0.3 | 0.1 | 0.5 | 0.5 | 5.5b |
//! | decreased s | 0.05 | 0.05 | 0.2 | 0.1 | 5.6a |
//! | … with adjusted rates | 0.05 | 0.05 | 0.5 | 0.5 | 5.6b |
//!
//! all with Δt = 1 ms, p = 3, o = 1, set point 2 m/s, 5 s, seeds 4 and 6.
//! Table 5.1 is run too, as the reference the thesis compares with.

#[allow(dead_code)] // each example uses part of the shared code
mod thesis;

use std::error::Error;
use std::path::Path;

use activeinf::runtime::agent::Agent;
use activeinf_sim::simulation::Scenario;

use thesis::{Metrics, Noise, Table51};

/// Defines an agent of table 5.1's plant, order and stencil with the given
/// noise and learning rates: the rows of table 5.2 differ only in those.
macro_rules! row_agent {
    // Numbers as single tokens (`tt`): `activeinf!` reads each number from
    // its token text, exactly.
    ($doc:tt, $name:ident, $sigma:tt, $s:tt, $a_mu:tt, $a_u:tt) => {
        activeinf::activeinf! {
            #[doc = $doc]
            pub $name {
                plant: { A: [[-1]], B: [[1]], C: [[1]] },
                embedding_order: 3,
                accuracy: 1,
                stencil: backward,
                sample_time: 0.001,
                process_noise: { sigma: [$sigma], smoothness: $s },
                observation_noise: { sigma: [$sigma], smoothness: $s },
                learning_rate: { perception: $a_mu, action: $a_u },
            }
        }
    };
}

row_agent!("Table 5.2, row 1: increased σ.", LargerNoise, 0.3, 0.1, 0.2, 0.1);
row_agent!("Table 5.2, row 2: increased σ, adjusted learning rates.", LargerNoiseFaster, 0.3, 0.1, 0.5, 0.5);
row_agent!("Table 5.2, row 3: decreased smoothness.", RougherNoise, 0.05, 0.05, 0.2, 0.1);
row_agent!(
    "Table 5.2, row 4: decreased smoothness, adjusted learning rates.",
    RougherNoiseFaster,
    0.05,
    0.05,
    0.5,
    0.5
);

struct Row {
    figure: &'static str,
    stem: &'static str,
    title: &'static str,
    noise: Noise,
    agent: Box<dyn Agent>,
}

fn main() -> Result<(), Box<dyn Error>> {
    reproduce(&thesis::output_dir("out/figures_5_5_5_6")?)
}

/// Prints table 5.2 and writes the figures into `dir`.
fn reproduce(dir: &Path) -> Result<(), Box<dyn Error>> {
    let set_point = [thesis::SET_POINT];
    let larger = Noise { sigma: 0.3, smoothness: 0.1 };
    let rougher = Noise { sigma: 0.05, smoothness: 0.05 };
    let rows = vec![
        Row {
            figure: "Table 5.1 (figure 5.4a, the reference)",
            stem: "",
            title: "",
            noise: thesis::table_5_1_noise(),
            agent: Box::new(Table51::new(set_point)),
        },
        Row {
            figure: "Figure 5.5a: σ = 0.3 m/s, s = 0.1 s, α_μ = 0.2, α_u = 0.1",
            stem: "figure_5_5a_larger_sigma",
            title: "Figure 5.5a: increased noise, σ = 0.3 m/s",
            noise: larger,
            agent: Box::new(LargerNoise::new(set_point)),
        },
        Row {
            figure: "Figure 5.5b: σ = 0.3 m/s, s = 0.1 s, α_μ = 0.5, α_u = 0.5",
            stem: "figure_5_5b_larger_sigma_rates",
            title: "Figure 5.5b: σ = 0.3 m/s, learning rates raised to 0.5",
            noise: larger,
            agent: Box::new(LargerNoiseFaster::new(set_point)),
        },
        Row {
            figure: "Figure 5.6a: σ = 0.05 m/s, s = 0.05 s, α_μ = 0.2, α_u = 0.1",
            stem: "figure_5_6a_smaller_s",
            title: "Figure 5.6a: decreased noise smoothness, s = 0.05 s",
            noise: rougher,
            agent: Box::new(RougherNoise::new(set_point)),
        },
        Row {
            figure: "Figure 5.6b: σ = 0.05 m/s, s = 0.05 s, α_μ = 0.5, α_u = 0.5",
            stem: "figure_5_6b_smaller_s_rates",
            title: "Figure 5.6b: s = 0.05 s, learning rates raised to 0.5",
            noise: rougher,
            agent: Box::new(RougherNoiseFaster::new(set_point)),
        },
    ];

    println!("Table 5.2, on-line (gp = 0), p = 3, o = 1, h = 1 ms; noise seeds 4 and 6 from this crate's generator");
    println!("(not Matlab's: the realisation differs from the thesis's, its statistics do not)");
    let mut table: Vec<(&str, Metrics)> = Vec::new();
    for mut row in rows {
        let t = thesis::simulate(row.agent.as_mut(), Scenario::Online, row.noise)?;
        println!("{}", row.figure);
        if let Some(d) = &t.divergence {
            println!("  diverged at step {} (t = {:.3} s): {} = {:e}", d.step, d.time, d.quantity, d.value);
        }
        let m = thesis::metrics(&t);
        thesis::print_metrics(&m);
        if !row.stem.is_empty() {
            thesis::write(dir, row.stem, &thesis::tracking_figure(row.title, &t, true, true))?;
        }
        table.push((row.stem, m));
    }

    println!("Summary (t90: x reaches 1.8 m/s; RMSE and μ − x over t ≥ 1 s; F: start-up peak, median over t ≥ 1 s):");
    println!(
        "  {:<32} {:>8} {:>8} {:>8} {:>8} {:>10} {:>10}",
        "run", "RMSE", "t90 [s]", "max |u|", "μ−x RMS", "F peak", "F median"
    );
    for (stem, m) in &table {
        let name = if stem.is_empty() { "table 5.1" } else { stem };
        println!(
            "  {:<32} {:>8.4} {:>8} {:>8.3} {:>8.4} {:>10.3e} {:>10.3e}",
            name,
            m.rmse,
            m.t90.map_or("—".to_string(), |v| format!("{v:.3}")),
            m.peak_u.0.abs(),
            m.rms_mu_x,
            m.peak_free_energy.0,
            m.free_energy.1
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    /// The example runs to its end and writes every figure.
    #[test]
    fn runs_to_its_end() {
        let dir = activeinf_research::scratch_dir("figures_5_5_5_6");
        std::fs::create_dir_all(&dir).expect("a scratch folder");
        super::reproduce(&dir).expect("the example runs");
        for stem in [
            "figure_5_5a_larger_sigma",
            "figure_5_5b_larger_sigma_rates",
            "figure_5_6a_smaller_s",
            "figure_5_6b_smaller_s_rates",
        ] {
            assert!(dir.join(format!("{stem}.svg")).is_file(), "{stem}.svg is written");
        }
        std::fs::remove_dir_all(&dir).expect("the scratch folder is removed");
    }
}
