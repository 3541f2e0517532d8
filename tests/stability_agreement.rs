//! The closed-loop stability analysis agrees with simulation: on a grid of
//! configurations, those predicted unstable diverge in a noise-free run and
//! those predicted stable do not.

mod support;

use activeinf::runtime::agent::LearningRates;
use activeinf_exact::{to_f64, Rational};
use activeinf_sim::noise::NoiseSignal;
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};
use activeinf_sim::simulation::{run, ActionDelivery, RunSettings};
use activeinf_sim::stability::{analyse, transition, transition_with_delivery};
use activeinf_sim::thesis::table_5_1;
use support::q;

fn config(p: usize, perception: &Rational, action: &Rational) -> AgentConfig {
    AgentConfig {
        rates: LearningRates { perception: to_f64(perception), action: to_f64(action) },
        ..AgentConfig::table_5_1(p)
    }
}

/// Noise-free run of `steps` samples; returns whether it diverged.
fn diverges(cfg: &AgentConfig, steps: usize, action_delivery: ActionDelivery) -> bool {
    let mut agent = RuntimeAgent::new(cfg, &[2.0]).unwrap();
    let table = table_5_1();
    let zeros = NoiseSignal::from_sample_major(1, vec![0.0; steps]).unwrap();
    let settings = RunSettings { steps, sample_time: cfg.sample_time.clone(), action_delivery, ..table.settings };
    run(&mut agent, &table.plant, &zeros, &zeros, &settings).unwrap().divergence.is_some()
}

#[test]
fn prediction_matches_simulation_on_a_grid() {
    let perception = ["0.02", "0.2", "2", "20"];
    let action = ["0.01", "0.1", "1", "10"];
    let mut rows = Vec::new();
    for p in 0..=6 {
        for a_mu in perception {
            for a_u in action {
                let (a_mu, a_u) = (q(a_mu), q(a_u));
                let cfg = config(p, &a_mu, &a_u);
                let s = analyse(&transition(&cfg, &a_mu, &a_u).unwrap()).unwrap();
                // Modes within 1e-3 of the unit circle grow or decay too slowly
                // to decide in 10 s; they are counted but not asserted.
                let decided = (s.spectral_radius - 1.0).abs() > 1e-3 || s.spectral_radius < 1.0;
                let diverged = diverges(&cfg, 10_001, ActionDelivery::ZeroOrder);
                rows.push((p, to_f64(&a_mu), to_f64(&a_u), s.spectral_radius, s.stable, diverged, decided));
            }
        }
    }
    assert!(rows.len() >= 100);
    let disagreements: Vec<_> = rows.iter().filter(|r| r.6 && r.4 == r.5).collect();
    for r in &rows {
        eprintln!("p={} α_μ={} α_u={} ρ={:.6} stable={} diverged={}", r.0, r.1, r.2, r.3, r.4, r.5);
    }
    assert!(disagreements.is_empty(), "prediction and simulation disagree: {disagreements:?}");
    let stable = rows.iter().filter(|r| r.4).count();
    assert!(stable > 10 && stable < rows.len() - 10, "the grid must contain both kinds: {stable} stable");
}

/// The same agreement with the generalised action delivered to the plant as
/// its Taylor expansion over each period (a smaller grid: most of these
/// loops are marginal, ρ = 1 within f64, and only the decided ones count).
#[test]
fn taylor_delivery_prediction_matches_simulation() {
    let mut rows = Vec::new();
    for p in 0..=5 {
        for (a_mu, a_u) in [("0.2", "0.1"), ("2", "0.1"), ("0.2", "1"), ("20", "10")] {
            let (a_mu, a_u) = (q(a_mu), q(a_u));
            let cfg = config(p, &a_mu, &a_u);
            let s = analyse(&transition_with_delivery(&cfg, &a_mu, &a_u, ActionDelivery::Taylor).unwrap()).unwrap();
            let decided = (s.spectral_radius - 1.0).abs() > 1e-3 || s.spectral_radius < 1.0 - 1e-6;
            let diverged = diverges(&cfg, 10_001, ActionDelivery::Taylor);
            rows.push((p, s.spectral_radius, s.stable, diverged, decided));
        }
    }
    let disagreements: Vec<_> = rows.iter().filter(|r| r.4 && r.2 == r.3).collect();
    assert!(disagreements.is_empty(), "prediction and simulation disagree: {disagreements:?}");
    let decided_stable = rows.iter().filter(|r| r.4 && r.2).count();
    let decided_unstable = rows.iter().filter(|r| r.4 && !r.2).count();
    assert!(decided_stable > 0 && decided_unstable > 0, "{rows:?}");
}
