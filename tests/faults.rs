//! Bad and missing samples and faults, on generated agents and the run-time
//! agent: no non-finite value gets into an agent's state or out of it, a
//! missing sample is the window's linear extrapolation (exact for a ramp), a
//! refused sample leaves the agent as it was, a
//! diverging loop holds its last finite action until `reset`, and table 5.1
//! keeps tracking with dropped samples and a NaN burst.

#[macro_use]
mod support;

use activeinf::runtime::agent::{Agent, Component, Controller, FaultKind, LearningRates, DEFAULT_DIVERGENCE_BOUND};
use activeinf_sim::faults::{Burst, SampleFaults};
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};
use activeinf_sim::simulation::{run, summarise, RunSettings};
use activeinf_sim::thesis::{table_5_1, SEEDS, SETTLING_TIME, SET_POINT};

table_5_1! {
    /// Table 5.1 (transition form).
    Thesis
}

table_5_1! {
    /// Table 5.1, factored form.
    ThesisFactored update_form: factored,
}

four_state! {
    /// MIMO, q = l = 2.
    Mimo
}

activeinf::activeinf! {
    /// Two outputs, a feedthrough D.
    Feedthrough {
        plant: { A: [[-1, 0.5], [0, -2]], B: [[1], [0.25]], C: [[1, 0], [0, 1]], D: [[0.1], [0]] },
        embedding_order: 2,
        accuracy: 2,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

/// SplitMix64: a small seeded generator, so every sequence is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// The values a broken sensor or link delivers.
const BAD: [f64; 10] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e308,
    -1e308,
    f64::MAX,
    f64::MIN_POSITIVE / 2.0, // subnormal: finite, and a valid sample
    -5e-324,
    1e13,  // beyond the default bound
    -1e11, // within it, but a jolt of 10¹¹ to the window
];

/// Drives `agent` through `steps` samples of a smooth signal mixed with bad
/// values, NaN bursts, dropped and refused samples and the odd reset, and
/// checks after every call that nothing non-finite came out or stayed in.
fn fuzz(agent: &mut dyn Agent, seed: u64, steps: usize) -> (u64, usize) {
    let mut rng = Rng(seed);
    let (q, l) = (agent.outputs(), agent.inputs());
    let (mut y, mut u) = (vec![0.0; q], vec![0.0; l]);
    let mut burst = 0;
    let mut faults = 0;
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        for (i, v) in y.iter_mut().enumerate() {
            *v = 2.0 * (t + i as f64).sin();
        }
        if burst > 0 {
            burst -= 1;
            y.fill(f64::NAN);
        } else if rng.unit() < 0.002 {
            burst = rng.below(80) as usize;
        }
        for v in y.iter_mut() {
            if rng.unit() < 0.05 {
                *v = BAD[rng.below(BAD.len() as u64) as usize];
            }
        }
        match rng.below(20) {
            0 => agent.step_missing(&mut u),
            1 => {
                let before = format!("{:?}", agent.belief());
                if agent.try_step(&y, &mut u).is_err() {
                    assert_eq!(format!("{:?}", agent.belief()), before, "a refused sample changed the belief");
                }
            }
            2 if rng.below(50) == 0 => agent.reset(),
            _ => agent.step(&y, &mut u),
        }
        let state = [agent.belief(), agent.generalised_action(), agent.generalised_output()];
        assert!(
            u.iter().chain(state.into_iter().flatten()).all(|v| v.is_finite()),
            "seed {seed}, sample {k}: a non-finite value with y = {y:?}: u = {u:?}, state = {state:?}"
        );
        if agent.fault().is_some() {
            faults += 1;
        }
    }
    (agent.missing_samples(), faults)
}

#[test]
fn no_bad_sample_lets_a_non_finite_value_into_an_agent_or_out_of_it() {
    for seed in 1..=4 {
        let agents: Vec<(&str, Box<dyn Agent>)> = vec![
            ("generated, transition form", Box::new(Thesis::new([2.0]))),
            ("generated, factored form", Box::new(ThesisFactored::new([2.0]))),
            ("generated MIMO", Box::new(Mimo::new([1.0, 0.0, -1.0, 0.5]))),
            ("generated, feedthrough", Box::new(Feedthrough::new([1.0, 0.0]))),
            ("run-time", Box::new(RuntimeAgent::new(&AgentConfig::table_5_1(3), &[2.0]).unwrap())),
        ];
        for (name, mut agent) in agents {
            let (missing, _) = fuzz(agent.as_mut(), seed, 5000);
            assert!(missing > 0, "{name}: the sequence has bad samples");
        }
    }
}

/// Samples of a ramp at h = 1 ms.
fn ramp(k: usize) -> f64 {
    0.5 + 2e-3 * k as f64
}

/// A missing sample is the line through the last two (and agents hold the
/// sample while only one is known), exact for a ramp, so a missing sample
/// steps an agent as the true one does.
#[test]
fn a_missing_sample_of_a_ramp_is_exact() {
    // Generated and run-time agents, compared with a twin that sees every sample.
    let mut generated = Thesis::new([2.0]);
    let mut twin = generated.clone();
    let mut runtime = RuntimeAgent::new(&AgentConfig::table_5_1(3), &[2.0]).unwrap();
    let mut runtime_twin = runtime.clone();
    for k in 0..60 {
        let y = [ramp(k)];
        let missing = k >= 10 && k % 3 == 0;
        if missing {
            // Rounding only: |2y| + |y| ≈ 1.8 times the unit roundoff.
            let predicted = generated.predicted_output()[0];
            assert!((predicted - y[0]).abs() <= 1e-15, "sample {k}: predicted {predicted}, the ramp is {}", y[0]);
        }
        let (u, u_twin) =
            if missing { (generated.step_missing(), twin.step(y)) } else { (generated.step(y), twin.step(y)) };
        let (mut v, mut v_twin) = ([0.0], [0.0]);
        if missing {
            runtime.step_missing(&mut v);
        } else {
            runtime.step(&y, &mut v);
        }
        runtime_twin.step(&y, &mut v_twin);
        // That rounding reaches ỹ⁽³⁾ = Δ³y/h³ multiplied by up to 8/h³ = 8·10⁹:
        // about 1e-6 there, and far less than 1e-7 of the action.
        for (a, b) in [(u[0], u_twin[0]), (v[0], v_twin[0])] {
            assert!((a - b).abs() <= 1e-7 * b.abs().max(1e-3), "sample {k}: {a} against {b}");
        }
    }
    assert_eq!((generated.missing_samples(), runtime.missing_samples()), (16, 16));
    assert_eq!(twin.missing_samples(), 0);
}

#[test]
fn a_sample_before_the_first_is_the_model_prediction() {
    // C μ̃⁽⁰⁾ + D ũ⁽⁰⁾ with C = I, D = [0.1, 0]ᵀ: μ⁽⁰⁾ = (1, −2), u = 3.
    let mut agent = Feedthrough::new([0.0, 0.0]).with_initial_belief([1.0, -2.0]).with_initial_action([3.0]);
    assert_eq!(agent.predicted_output(), [1.0 + 0.1 * 3.0, -2.0]);
    let mut twin = agent.clone();
    assert_eq!(agent.step([f64::NAN, -2.0]), twin.step([1.3, -2.0]));
    assert_eq!((agent.missing_samples(), twin.missing_samples()), (1, 0));
    // The run-time agent the same way.
    let mut runtime = RuntimeAgent::new(&AgentConfig::table_5_1(3), &[2.0]).unwrap();
    runtime.set_initial_belief(&[0.75]);
    let mut runtime_twin = runtime.clone();
    let (mut u, mut u_twin) = ([0.0], [0.0]);
    runtime.step_missing(&mut u);
    runtime_twin.step(&[0.75], &mut u_twin);
    assert_eq!(u, u_twin);
}

#[test]
fn a_refused_sample_leaves_the_agent_as_it_was() {
    let mut agent = Mimo::new([1.0, 0.0, -1.0, 0.5]);
    for k in 0..30 {
        agent.step([k as f64 * 0.01, 0.5]);
    }
    let before = format!("{agent:?}");
    for (y, output) in [([0.0, f64::NAN], 1), ([f64::INFINITY, 0.0], 0), ([0.0, -1e300], 1), ([2e12, 0.0], 0)] {
        let rejected = agent.try_step(y).unwrap_err();
        assert_eq!(rejected.component, Component::Output(output));
        assert!(rejected.value.to_bits() == y[output].to_bits());
        assert!(rejected.to_string().contains(&format!("output {output}")), "{rejected}");
    }
    assert_eq!(format!("{agent:?}"), before);
    let expected = agent.clone().step([0.3, 0.5]);
    assert_eq!(agent.try_step([0.3, 0.5]).unwrap(), expected);
    // The run-time agent through the trait.
    let mut runtime = RuntimeAgent::new(&AgentConfig::table_5_1(3), &[2.0]).unwrap();
    let mut u = [7.0];
    for k in 0..10 {
        runtime.step(&[k as f64 * 0.1], &mut u);
    }
    let before = format!("{runtime:?}");
    let rejected = runtime.try_step(&[f64::NAN], &mut u).unwrap_err();
    assert_eq!((rejected.output(), format!("{runtime:?}")), (Some(0), before));
}

#[test]
fn a_diverging_loop_holds_its_last_finite_action_until_reset() {
    // A bound of 3 on a belief driven towards y = 10: the state leaves it
    // while every value stays finite.
    let mut agent = Thesis::new([2.0]).with_divergence_bound(3.0);
    let mut last = [0.0];
    let mut k = 0;
    while agent.fault().is_none() {
        let u = agent.step([2.9]);
        if agent.fault().is_none() {
            last = u;
        } else {
            assert_eq!(u, last, "the held action is the last one that passed the check");
        }
        k += 1;
        assert!(k < 100_000, "the belief should leave the bound of 3 (y = 2.9 and the set point 2 pull it there)");
    }
    let fault = agent.fault().unwrap();
    assert_eq!((fault.kind, fault.sample), (FaultKind::Diverged, k - 1));
    for y in [0.0, 1.0, f64::NAN] {
        assert_eq!(agent.step([y]), last);
        assert_eq!(agent.step_missing(), last);
    }
    assert!(agent.belief().iter().all(|v| v.is_finite()));
    agent.reset();
    let fresh = Thesis::new([2.0]).with_divergence_bound(3.0);
    assert_eq!(format!("{agent:?}"), format!("{fresh:?}"), "reset restores a fresh agent with the same bound");

    // Rates so large and a belief so far out that one step overflows: a
    // non-finite state.
    let rates = LearningRates { perception: f64::MAX, action: f64::MAX };
    let mut runtime = RuntimeAgent::new(&AgentConfig { rates, ..AgentConfig::table_5_1(3) }, &[2.0]).unwrap();
    runtime.set_initial_belief(&[1e200]);
    for mut agent in [
        Box::new(Thesis::new([2.0]).with_learning_rates(rates).with_initial_belief([1e200])) as Box<dyn Agent>,
        Box::new(runtime),
    ] {
        let mut u = [0.0];
        for y in [0.5, 0.6, 0.7] {
            agent.step(&[y], &mut u);
            assert!(u[0].is_finite());
        }
        let fault = agent.fault().expect("the state overflowed");
        assert_eq!(fault.kind, FaultKind::NonFinite);
        assert!(fault.to_string().contains(&format!("sample {}", fault.sample)), "{fault}");
        assert!(agent.belief().iter().chain(agent.generalised_action()).all(|v| v.is_finite()));
        agent.reset();
        assert_eq!((agent.fault(), agent.missing_samples()), (None, 0));
        assert_eq!(agent.divergence_bound(), DEFAULT_DIVERGENCE_BOUND);
    }
}

#[test]
fn generated_and_run_time_agents_agree_on_bad_samples() {
    let mut generated = Thesis::new([2.0]);
    let mut runtime = RuntimeAgent::new(&AgentConfig::table_5_1(3), &[2.0]).unwrap();
    let mut rng = Rng(99);
    let (mut u, mut v) = ([0.0], [0.0]);
    for k in 0..3000 {
        let mut y = [1.0 + (k as f64 * 2e-3).sin()];
        if rng.unit() < 0.1 {
            y[0] = BAD[rng.below(6) as usize];
        }
        if rng.unit() < 0.1 {
            Controller::step_missing(&mut generated, &mut u);
            runtime.step_missing(&mut v);
        } else {
            Controller::step(&mut generated, &y, &mut u);
            runtime.step(&y, &mut v);
        }
        assert!((u[0] - v[0]).abs() <= 1e-9 * v[0].abs().max(1.0), "sample {k}: {} against {}", u[0], v[0]);
    }
    assert_eq!(generated.missing_samples(), runtime.missing_samples());
}

/// For table 5.1 with `faults`: the RMSE of x against the set point over
/// t ≥ 1 s, the mean of x over the last second, and the samples the agent
/// missed.
fn table_5_1_run(faults: SampleFaults, seeds: (u64, u64)) -> (f64, f64, u64) {
    let table = table_5_1();
    let (w, z) = table.noise_signals(seeds);
    let mut agent = RuntimeAgent::new(&table.agent, &[SET_POINT]).unwrap();
    let settings = RunSettings { faults, ..table.settings.clone() };
    let t = run(&mut agent, &table.plant, &w, &z, &settings).unwrap();
    assert!(t.divergence.is_none(), "the run diverged: {:?}", t.divergence);
    let last_second: Vec<f64> = t.state.column(0).skip(4001).collect();
    let mean = last_second.iter().sum::<f64>() / last_second.len() as f64;
    (summarise(&t, &[SET_POINT], SETTLING_TIME).rmse_x[0], mean, agent.missing_samples())
}

/// A sample the window extrapolates differs from the true one by
/// O(h² y″), a kink of y″/h in ỹ⁽³⁾ that the precision of the high orders
/// weighs down (and ỹ⁽³⁾ of the noise is 10³–10⁴ anyway), so after the window has
/// filled the loop runs as without faults. A sample dropped while it fills
/// (the second, say, where only one is known and is held) changes the early
/// estimates of ỹ⁽²⁾ and ỹ⁽³⁾, which are 10²–10⁴ even without faults, and so
/// the slow rise: the RMSE over t ≥ 1 s can then differ from the clean run's
/// by about 20 % either way (seeds 11/12: 0.261 against 0.312). The bounds
/// say the loop still tracks: an RMSE at most 1.25 times the clean one (a
/// loop that does not move stays at RMSE 2), and a mean of x over the last
/// second within 0.05 of the set point, as the clean run's is. The model's
/// own prediction C μ̃⁽⁰⁾, biased toward the set point, made this loop
/// diverge at sample 20 with 10 % of samples dropped.
#[test]
fn table_5_1_keeps_tracking_with_dropped_samples_and_a_nan_burst() {
    for seeds in [SEEDS, (1, 2), (11, 12)] {
        let (clean, clean_mean, none) = table_5_1_run(SampleFaults::default(), seeds);
        let dropped = SampleFaults { drop_rate: 0.1, seed: seeds.0, ..SampleFaults::default() };
        let (with_drops, drops_mean, missing) = table_5_1_run(dropped, seeds);
        let burst = SampleFaults { bursts: vec![Burst { start: 2.0, length: 50 }], ..SampleFaults::default() };
        let (with_burst, burst_mean, burst_missing) = table_5_1_run(burst, seeds);
        println!(
            "seeds {seeds:?}: RMSE clean {clean:.6}, 10 % dropped {with_drops:.6} ({missing} missing), \
             50-sample NaN burst at 2 s {with_burst:.6}; mean x over the last second {clean_mean:.4}, \
             {drops_mean:.4}, {burst_mean:.4}"
        );
        assert_eq!(none, 0);
        assert!((400..600).contains(&missing), "about 10 % of 5001 samples dropped, got {missing}");
        assert_eq!(burst_missing, 50);
        for (rmse, mean) in [(clean, clean_mean), (with_drops, drops_mean), (with_burst, burst_mean)] {
            assert!(rmse <= 1.25 * clean, "RMSE {rmse} against {clean} without faults");
            assert!((mean - SET_POINT).abs() <= 0.05, "mean x over the last second {mean}");
        }
        // A burst after the window has filled changes the run by the extrapolation's error only.
        assert!((with_burst - clean).abs() <= 1e-3 * clean, "RMSE {with_burst} against {clean}");
    }
}

/// With 30 % of samples dropped the loop still tracks (the measurements of
/// docs/findings.md); the bound is the test above's.
#[test]
fn table_5_1_tracks_with_30_percent_of_samples_dropped() {
    for seed in 1..=3 {
        let (clean, _, _) = table_5_1_run(SampleFaults::default(), SEEDS);
        let dropped = SampleFaults { drop_rate: 0.3, seed, ..SampleFaults::default() };
        let (rmse, mean, missing) = table_5_1_run(dropped, SEEDS);
        println!("drop seed {seed}: RMSE {rmse:.6} against {clean:.6} ({missing} missing), mean x {mean:.4}");
        assert!(rmse <= 1.25 * clean && (mean - SET_POINT).abs() <= 0.05, "RMSE {rmse}, mean x {mean}");
    }
}
