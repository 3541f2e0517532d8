//! Actuator limits on table 5.1's loop: the agent's projection of ũ⁽⁰⁾
//! onto the limits, against a plant that saturates an agent unaware of
//! them (wind-up), and the PID baseline with and without anti-windup.

use activeinf_exact::parse_rational;
use activeinf_exact::spec::InputLimits;
use activeinf_sim::baselines::{EulerModel, Lqg, LqrWeights, Pid, PidGains, Saturation, WhiteNoiseModel};
use activeinf_sim::noise::NoiseSignal;
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};
use activeinf_sim::simulation::{
    fraction_at_limit, run_controller, run_scheduled, summarise_scheduled, RunSettings, SetPointChange, Trajectory,
};
use activeinf_sim::thesis::{table_5_1, SEEDS, SET_POINT};

/// `|u| ≤ bound` in exact numbers.
fn symmetric(bound: &str) -> InputLimits {
    let b = parse_rational(bound).unwrap();
    InputLimits { min: vec![-b.clone()], max: vec![b] }
}

/// Table 5.1's loop for `seconds`, the set point 2 until `switch` (sample
/// index) and `after` from then on. `agent_limits` are what the agent
/// projects onto; `plant_limits` what the actuator saturates at.
fn run(
    seconds: usize,
    agent_limits: Option<&str>,
    plant_limits: Option<&str>,
    switch: Option<(usize, f64)>,
    seeds: (u64, u64),
) -> Trajectory {
    let table = table_5_1();
    let config = AgentConfig { input_limits: agent_limits.map(symmetric), ..table.agent.clone() };
    let mut agent = RuntimeAgent::new(&config, &[SET_POINT]).unwrap();
    let steps = seconds * 1000 + 1;
    let noise = |seed| table.noise_signal(seed, steps).unwrap();
    let settings =
        RunSettings { steps, input_limits: plant_limits.map(|b| symmetric(b).to_f64()), ..table.settings.clone() };
    let schedule: Vec<SetPointChange> =
        switch.map(|(step, value)| SetPointChange { step, set_point: vec![value] }).into_iter().collect();
    run_scheduled(&mut agent, &table.plant, &noise(seeds.0), &noise(seeds.1), &settings, &schedule).unwrap()
}

fn x(t: &Trajectory) -> Vec<f64> {
    t.state.column(0).collect()
}

fn u(t: &Trajectory) -> Vec<f64> {
    t.action.column(0).collect()
}

/// The noise level of x about a set point the loop holds: the unlimited
/// table 5.1 loop, with the same noise, dips up to about 0.1 m/s below its
/// set point once settled (0.098 below 1 over 5–20 s with seeds 4 and 6;
/// `measure_recovery` prints it), twice the process noise's σ_w = 0.05. A
/// dip below the new set point by more than this is the loop's doing, not
/// the noise's.
const NOISE_LEVEL: f64 = 0.1;

const SEED_SETS: [(u64, u64); 3] = [SEEDS, (1, 2), (11, 12)];

#[test]
fn within_wide_limits_the_loop_still_reaches_two_metres_per_second() {
    for seeds in SEED_SETS {
        let t = run(5, Some("2.5"), Some("2.5"), None, seeds);
        assert!(t.divergence.is_none());
        let x_end = *x(&t).last().unwrap();
        assert!((x_end - 2.0).abs() < NOISE_LEVEL, "{seeds:?}: x(5 s) = {x_end}");
        assert!(u(&t).iter().all(|u| u.abs() <= 2.5), "{seeds:?}");
    }
}

/// `(settled, min after)`: whether x is within the noise level of `target`
/// from `by` on, and the least x after sample `from`.
fn recovery(xs: &[f64], target: f64, from: usize, by: usize) -> (bool, f64) {
    let settled = xs[by..].iter().all(|x| (x - target).abs() < NOISE_LEVEL);
    (settled, xs[from..].iter().copied().fold(f64::INFINITY, f64::min))
}

#[test]
fn within_narrow_limits_the_loop_settles_at_the_limit_and_recovers_without_wind_up() {
    let limits = symmetric("1.5").to_f64();
    for seeds in SEED_SETS {
        let t = run(10, Some("1.5"), Some("1.5"), Some((5000, 1.0)), seeds);
        let (xs, us) = (x(&t), u(&t));
        // Set point 2 needs u = 2: the action rises to the limit and stays
        // there (the observation noise in ỹ's higher orders lets it dip off
        // the limit for a few samples, by less than 0.01), and x follows
        // x' = −x + 1.5 towards 1.5 (within noise of 1.5 (1 − e^(−4.5)) ≈ 1.483
        // by t = 5 s).
        let held = &us[500..5000];
        assert!(held.iter().all(|&u| u > 1.49), "{seeds:?}: u leaves the limit before the switch");
        assert!(held.iter().filter(|&&u| u == 1.5).count() * 10 > held.len() * 9, "{seeds:?}");
        assert!((xs[4999] - 1.5 * (1.0 - (-4.5f64).exp())).abs() < NOISE_LEVEL, "{seeds:?}: x(5 s) = {}", xs[4999]);
        assert!(us.iter().all(|u| u.abs() <= 1.5), "{seeds:?}");
        // Set point 1 from t = 5 s: the action leaves the limit at once,
        // x is within the noise level of 1 two seconds later and never dips
        // further below 1 than the noise level on the way.
        assert!(us[5002] < 1.5, "{seeds:?}: u stays at the limit after the switch");
        let (settled, lowest) = recovery(&xs, 1.0, 5000, 7000);
        assert!(settled && lowest > 1.0 - NOISE_LEVEL, "{seeds:?}: settled {settled}, min x {lowest}");
        let (per_input, any) = fraction_at_limit(&t, &limits);
        // At the limit from the end of the rise (about 0.14 s) to the switch
        // at 5 s, less the dips, and not after: a little under 0.49 of the run.
        let before_switch = 5000.0 / t.action.len() as f64;
        assert!(per_input[0] > 0.45 && per_input[0] < before_switch && any == per_input[0], "{per_input:?}");
    }
}

/// The same loop with the agent unaware of the limits (the plant still
/// saturates): its ũ⁽⁰⁾ integrates the error it cannot remove, and after the
/// switch the actuator stays at its limit for seconds, so the recovery test
/// above fails.
#[test]
fn without_the_projection_the_action_winds_up_and_recovery_fails() {
    for seeds in SEED_SETS {
        let t = run(10, None, Some("1.5"), Some((5000, 1.0)), seeds);
        let (xs, us) = (x(&t), u(&t));
        let wound = us[4999];
        assert!(wound > 5.0, "{seeds:?}: ũ⁽⁰⁾ at the switch = {wound}");
        let (settled, _) = recovery(&xs, 1.0, 5000, 7000);
        assert!(!settled, "{seeds:?}: recovered despite wind-up");
        assert!(xs[7000] > 1.0 + 3.0 * NOISE_LEVEL, "{seeds:?}: x(7 s) = {}", xs[7000]);
    }
}

/// Table 5.1's plant under the PID baseline, |u| ≤ 2.2 (set point 2 needs
/// u = 2): the largest x over the run.
fn pid_peak(anti_windup: bool) -> f64 {
    let table = table_5_1();
    let gains = PidGains { proportional: 2.0, integral: 4.0, derivative: 0.05, filter_time: 0.01 };
    let mut pid = Pid::new(gains, 2.0, 0.001).with_limits(Saturation { min: -2.2, max: 2.2, anti_windup });
    let zeros = NoiseSignal::from_sample_major(1, vec![0.0; 5001]).unwrap();
    let settings = RunSettings { input_limits: Some([vec![-2.2], vec![2.2]]), ..table.settings.clone() };
    let t = run_controller(&mut pid, &table.plant, &zeros, &zeros, &settings).unwrap();
    assert!(t.action.column(0).all(|u| u.abs() <= 2.2));
    t.state.column(0).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_pid_baseline_saturates_with_conditional_integration() {
    let (with, without) = (pid_peak(true), pid_peak(false));
    // Without anti-windup the integral stored while u was held at the limit
    // during the rise drives x past 2 (further than the unlimited PID's own
    // overshoot to about 2.17); conditional integration keeps the peak
    // within a few hundredths of the set point.
    assert!(with < 2.05, "with anti-windup: peak {with}");
    assert!(without > with + 0.1, "without anti-windup: peak {without}, with: {with}");
}

/// The LQG baseline under the same saturation, |u| ≤ 2.2: its one-step
/// prediction uses the clamped input the plant receives, and with
/// conditional integration its integral does not wind up during the rise.
#[test]
fn the_lqg_baseline_saturates_with_conditional_integration() {
    let peak = |anti_windup: bool| {
        let table = table_5_1();
        let model = EulerModel { a: -1.0, b: 1.0, c: 1.0, h: 0.001 };
        let weights = LqrWeights { state: 10.0, integral: 100.0, input: 1.0 };
        let noise = WhiteNoiseModel::from_sigma(0.05, 0.05);
        let mut lqg =
            Lqg::new(model, weights, noise, 2.0).unwrap().with_limits(Saturation { min: -2.2, max: 2.2, anti_windup });
        let zeros = NoiseSignal::from_sample_major(1, vec![0.0; 5001]).unwrap();
        let settings = RunSettings { input_limits: Some([vec![-2.2], vec![2.2]]), ..table.settings.clone() };
        let t = run_controller(&mut lqg, &table.plant, &zeros, &zeros, &settings).unwrap();
        assert!(t.action.column(0).all(|u| u.abs() <= 2.2));
        let xs: Vec<f64> = t.state.column(0).collect();
        (xs.iter().copied().fold(f64::NEG_INFINITY, f64::max), xs[5000])
    };
    let ((with, end_with), (without, _)) = (peak(true), peak(false));
    assert!((end_with - 2.0).abs() < 0.01, "x(5 s) = {end_with}");
    assert!(with < without, "with anti-windup: peak {with}; without: {without}");
}

/// The numbers of docs/findings.md ("Actuator limits"): 20 s runs, set
/// point 2 then 1 from 5 s, |u| ≤ 1.5, seeds 4 and 6, for the projection,
/// the agent unaware of the limits (wind-up) and no limits at all.
/// `cargo test --release -p activeinf-sim --test input_limits -- --ignored --nocapture`
#[test]
#[ignore = "prints measurements"]
fn measure_recovery() {
    let limits = symmetric("1.5").to_f64();
    for (name, agent, plant) in
        [("projection", Some("1.5"), Some("1.5")), ("wind-up", None, Some("1.5")), ("no limits", None, None)]
    {
        let t = run(20, agent, plant, Some((5000, 1.0)), SEEDS);
        let (xs, us) = (x(&t), u(&t));
        let schedule = [SetPointChange { step: 5000, set_point: vec![1.0] }];
        let rmse = summarise_scheduled(&t, &[2.0], &schedule, 1.0).rmse_x[0];
        let settled = (5000..xs.len()).find(|&k| xs[k..].iter().all(|x| (x - 1.0).abs() < NOISE_LEVEL));
        let lowest = xs[5000..].iter().copied().fold(f64::INFINITY, f64::min);
        let off_limit = (5000..us.len()).find(|&k| us[k].abs() < 1.5);
        let seconds = |k: Option<usize>| k.map_or("never".into(), |k| format!("{:.3} s", (k - 5000) as f64 / 1000.0));
        println!(
            "{name}: RMSE {rmse:.4}, at a limit {:.4}, x(5 s) {:.4}, u(5 s) {:.3}; after the switch: u below the \
             limit in {}, |x − 1| < {NOISE_LEVEL} for good in {}, lowest x {lowest:.4}",
            fraction_at_limit(&t, &limits).1,
            xs[4999],
            us[4999],
            seconds(off_limit),
            seconds(settled),
        );
    }
}
