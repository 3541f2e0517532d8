//! `scalar: f32` agents: they track table 5.1's set point in the simulator
//! with the stride the rounding bound demands, act within a hair of their
//! f64 twins, and form ỹ within their compile-time rounding bounds.

#[macro_use]
#[path = "support/models.rs"]
mod models;

use activeinf::runtime::agent::{Agent, Controller};
use activeinf_exact::{parse_rational, Rational};
use activeinf_sim::simulation::{run, summarise, Trajectory};
use activeinf_sim::single_precision::Widened;
use activeinf_sim::thesis::{table_5_1, SETTLING_TIME, SET_POINT};
use num_traits::Signed;

table_5_1! {
    /// Table 5.1 over samples 10 periods apart, f64.
    pub Stride10
    stride: 10,
}

table_5_1! {
    /// Table 5.1 over samples 10 periods apart, f32.
    pub Stride10F32
    stride: 10,
    scalar: f32,
    output_range: { min: [-0.5], max: [3] },
}

fn simulate(agent: &mut dyn Agent, seeds: (u64, u64)) -> Trajectory {
    let table = table_5_1();
    let (w, z) = table.noise_signals(seeds);
    run(agent, &table.plant, &w, &z, &table.settings).expect("consistent dimensions")
}

/// Over the 20 seed pairs (100 + i, 200 + i) of examples/single_precision.rs
/// the f64 agent with stride 10 has an RMSE of 0.273 ± 0.013; the thesis's
/// own agent 0.318 ± 0.013. On each of those 20 pairs the f32 agent must
/// track as well: within 0.35 (the f64 mean plus six of its standard
/// deviations). Its action must follow the f64 agent's to within 2.5e-5 and
/// its RMSE the f64 agent's to within 1e-5: measured over the 20 pairs, the
/// largest action difference is 8.2e-6 and the largest RMSE difference
/// 2.5e-6, so both bounds leave a margin of 3 to 4 (about 4 s in a debug
/// build).
#[test]
fn the_f32_agent_tracks_the_set_point_like_its_f64_twin() {
    for i in 0..20 {
        let seeds = (100 + i, 200 + i);
        let double = simulate(&mut Stride10::new([2.0]), seeds);
        let single = simulate(&mut Widened::new(Stride10F32::new([2.0])), seeds);
        assert!(single.divergence.is_none() && double.divergence.is_none());
        let rmse = |t: &Trajectory| summarise(t, &[SET_POINT], SETTLING_TIME).rmse_x[0];
        assert!(rmse(&single) < 0.35, "seed {i}: RMSE {}", rmse(&single));
        let d_rmse = (rmse(&single) - rmse(&double)).abs();
        assert!(d_rmse < 1e-5, "seed {i}: RMSE {} vs {}", rmse(&single), rmse(&double));
        let du = (0..single.action.len()).map(|k| (single.action.row(k)[0] - double.action.row(k)[0]).abs());
        let du = du.fold(0.0, f64::max);
        assert!(du < 2.5e-5, "seed {i}: the f32 action is {du:e} from the f64 one");
    }
}

/// The f32 ỹ of random samples within the output range is within
/// `ROUNDING_BOUNDS` of the exact `DIFFERENCE_EXACT · window` of the real
/// (here: f64, exactly read) samples it rounded.
#[test]
fn the_generalised_output_is_within_its_rounding_bounds() {
    let exact = |s: &str| parse_rational(s).unwrap();
    let difference: Vec<Vec<Rational>> =
        Stride10F32::DIFFERENCE_EXACT.iter().map(|row| row.iter().map(|s| exact(s)).collect()).collect();
    let bounds: Vec<Rational> = Stride10F32::ROUNDING_BOUNDS_EXACT.iter().map(|s| exact(s)).collect();
    let mut state = 0x853c_49e6_748f_ea9bu64;
    let mut agent = Stride10F32::new([2.0]);
    let mut window: Vec<f64> = Vec::new();
    for k in 0..2000 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        // A slow sine with noise, within [-0.5, 3].
        let y = 1.25 + 1.5 * (k as f64 * 0.003).sin() + 0.2 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        agent.observe([y as f32]);
        window.push(y);
        if window.len() > Stride10F32::WINDOW_LEN {
            window.remove(0);
        }
        if agent.active_order() < Stride10F32::EMBEDDING_ORDER {
            continue;
        }
        for (d, (row, bound)) in difference.iter().zip(&bounds).enumerate() {
            let truth: Rational = row.iter().zip(&window).map(|(c, &y)| c * Rational::from_float(y).unwrap()).sum();
            let computed = Rational::from_float(f64::from(agent.generalised_output()[d])).unwrap();
            assert!((computed - truth).abs() <= *bound, "sample {k}, order {d}");
        }
    }
}

#[test]
fn the_widened_agent_is_the_f32_agent() {
    let mut agent = Widened::new(Stride10F32::new([2.0]));
    let mut alone = Stride10F32::new([2.0]);
    let mut action = [0.0];
    for k in 0..100 {
        let y = 0.01 * k as f64;
        agent.step(&[y], &mut action);
        assert_eq!(action[0], f64::from(alone.step([y as f32])[0]));
    }
    assert_eq!(agent.belief().len(), 4);
    assert_eq!(agent.belief()[0], f64::from(alone.belief()[0]));
    assert!(agent.try_step(&[f64::NAN], &mut action).is_err());
    assert_eq!(agent.inner().missing_samples(), 0, "a refused sample leaves the agent alone");
}
