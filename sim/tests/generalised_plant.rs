//! The generalised plant of eq. 5.8 (scenarios gp = 1, 2, 3 of listing B.8)
//! driven by polynomial noise, whose derivatives are known in closed form.
//!
//! A finite-difference row of derivative `d` and accuracy `o` is exact on
//! polynomials of degree below its number of samples (at least `d + o`), so
//! with `o = 3` every row is exact on the cubics used here: the generalised
//! noise w̃, z̃ must be the cubic's derivatives up to round-off, which is
//! bounded by `ε · Σ|w_j|/h^d · max|samples| · (m + 2)` for a row of `m`
//! weights `w_j` (the samples' own rounding, the weights', and the sum's).
//! The copies of the plant are then checked against a forward-Euler
//! recursion of their own, per order, and ỹ against `C x̃ + z̃`.

use activeinf_exact::stencil::{DifferenceMatrix, Stencil};
use activeinf_exact::to_f64;
use activeinf_sim::noise::NoiseSignal;
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};
use activeinf_sim::simulation::{run, Scenario, Trajectory};
use activeinf_sim::thesis::table_5_1;

/// Embedding order of the agent (table 5.3's).
const P: usize = 5;
/// Accuracy of the noise differentiation: every row exact on cubics.
const ACCURACY: usize = 3;
const STEPS: usize = 300;

/// A cubic `Σ c_i t^i`.
#[derive(Clone, Copy)]
struct Cubic([f64; 4]);

impl Cubic {
    /// The `d`-th derivative at `t`, in closed form.
    fn derivative(self, d: usize, t: f64) -> f64 {
        let falling = |i: usize| ((i + 1 - d)..=i).map(|j| j as f64).product::<f64>();
        (d..4).map(|i| self.0[i] * falling(i) * t.powi((i - d) as i32)).sum()
    }

    /// `samples` samples at `t_k = k·h`, one channel.
    fn signal(self, h: f64, samples: usize) -> NoiseSignal {
        NoiseSignal::from_sample_major(1, (0..samples).map(|k| self.derivative(0, k as f64 * h)).collect()).unwrap()
    }
}

const W: Cubic = Cubic([0.01, -0.2, 0.3, 0.5]);
const Z: Cubic = Cubic([-0.02, 0.1, 0.4, -0.3]);

/// Where the scenario's noise window sits: for gp = 1 window k covers
/// samples `k .. k + len − 1` and estimates at the stencil's centre (the
/// newest sample for backward differences, the middle one for central, the
/// oldest for forward), for gp = 2, 3 the window ends at sample k.
fn estimated_sample(scenario: Scenario, k: usize) -> usize {
    match scenario {
        Scenario::GeneralisedPlant(stencil) => {
            let len = DifferenceMatrix::new(stencil, P, ACCURACY).window_len();
            k + match stencil {
                Stencil::Backward => len - 1,
                Stencil::Central => (len - 1) / 2,
                Stencil::Forward => 0,
            }
        }
        _ => k,
    }
}

/// Orders of w̃, z̃ present at sample k: every order for gp = 1, those whose
/// backward window the first k + 1 samples fill for gp = 2, 3.
fn orders_present(scenario: Scenario, k: usize) -> usize {
    match scenario {
        Scenario::GeneralisedPlant(_) => P,
        _ => (0..=P).filter(|&d| Stencil::Backward.sample_count(d, ACCURACY) <= k + 1).max().unwrap(),
    }
}

/// The round-off bound of the estimate of order `d` (see the module docs).
fn roundoff(scenario: Scenario, d: usize, largest: f64) -> f64 {
    let stencil = match scenario {
        Scenario::GeneralisedPlant(stencil) => stencil,
        _ => Stencil::Backward,
    };
    let h = table_5_1().settings.sample_time;
    let e = DifferenceMatrix::new(stencil, d, ACCURACY).for_channels(&h, 1);
    let row: Vec<f64> = e.row_iter().nth(d).unwrap().iter().map(to_f64).collect();
    let weights: f64 = row.iter().map(|w| w.abs()).sum();
    f64::EPSILON * weights * largest * (row.len() + 2) as f64
}

fn simulate(scenario: Scenario) -> Trajectory {
    let mut setup = table_5_1();
    setup.settings.scenario = scenario;
    setup.settings.steps = STEPS;
    setup.settings.accuracy = ACCURACY;
    let h = setup.dt();
    let samples = scenario.noise_samples(STEPS, P, ACCURACY);
    let mut agent = RuntimeAgent::new(&AgentConfig::table_5_1(P), &[2.0]).unwrap();
    let t = run(&mut agent, &setup.plant, &W.signal(h, samples), &Z.signal(h, samples), &setup.settings).unwrap();
    assert!(t.divergence.is_none(), "{scenario:?}: {:?}", t.divergence);
    assert_eq!(t.state.len(), STEPS);
    t
}

/// w̃ and z̃ as recorded are the cubics' derivatives at the estimated sample
/// (zero above the orders present), within round-off.
fn check_noise(scenario: Scenario, t: &Trajectory) {
    let h = t.dt;
    for (cubic, series, name) in [(W, &t.process_noise, "w"), (Z, &t.observation_noise, "z")] {
        let samples = scenario.noise_samples(STEPS, P, ACCURACY);
        let largest = (0..samples).map(|k| cubic.derivative(0, k as f64 * h).abs()).fold(0.0, f64::max);
        for k in 0..STEPS {
            let time = estimated_sample(scenario, k) as f64 * h;
            let present = orders_present(scenario, k);
            for (d, &value) in series.row(k).iter().enumerate() {
                let (truth, bound) = if d <= present {
                    (
                        cubic.derivative(d, time),
                        roundoff(scenario, d, largest) + 1e-15 * cubic.derivative(d, time).abs(),
                    )
                } else {
                    (0.0, 0.0)
                };
                assert!(
                    (value - truth).abs() <= bound,
                    "{scenario:?}: {name}⁽{d}⁾ at sample {k} is {value:e}, the cubic's {truth:e} (bound {bound:e})"
                );
            }
        }
    }
}

/// Each copy of the plant (x' = −x + u + w, y = x + z, per order) against
/// forward Euler driven by the recorded ũ and w̃ (which [`check_noise`]
/// holds to the closed form); a copy whose order is absent (gp = 3) stays at
/// rest. ỹ is `x̃ + z̃` at the orders the agent is given.
fn check_copies(scenario: Scenario, t: &Trajectory) {
    let h = t.dt;
    let growing = scenario == Scenario::GeneralisedPlantGrowing;
    let mut x = [0.0f64; P + 1];
    for k in 0..STEPS {
        let given = if growing { orders_present(scenario, k) } else { P };
        let (w, z, action) = (t.process_noise.row(k), t.observation_noise.row(k), t.action.row(k));
        for d in 0..=P {
            let state = t.state.row(k)[d];
            let scale = 1.0 + x[d].abs();
            assert!(
                (state - x[d]).abs() <= 1e-14 * scale,
                "{scenario:?}: x⁽{d}⁾ at sample {k}: {state:e} vs {:e}",
                x[d]
            );
            if d <= given {
                let y = t.output.row(k)[d];
                let expected = x[d] + z[d];
                assert!(
                    (y - expected).abs() <= 1e-14 * (scale + z[d].abs()),
                    "{scenario:?}: ỹ⁽{d}⁾ at sample {k}: {y:e}"
                );
            }
        }
        for d in 0..=given {
            x[d] += h * (-x[d] + action[d] + w[d]);
        }
    }
}

#[test]
fn polynomial_noise_is_differentiated_exactly_in_every_scenario() {
    for scenario in [
        Scenario::GeneralisedPlant(Stencil::Backward),
        Scenario::GeneralisedPlant(Stencil::Central),
        Scenario::GeneralisedPlant(Stencil::Forward),
        Scenario::GeneralisedPlantLimited,
        Scenario::GeneralisedPlantGrowing,
    ] {
        let t = simulate(scenario);
        check_noise(scenario, &t);
        check_copies(scenario, &t);
    }
}

/// The closed form itself: derivatives of `t³` and of a constant.
#[test]
fn the_cubics_derivatives() {
    let cube = Cubic([0.0, 0.0, 0.0, 1.0]);
    let at = |d| cube.derivative(d, 2.0);
    assert_eq!([at(0), at(1), at(2), at(3), at(4)], [8.0, 12.0, 12.0, 6.0, 0.0]);
    assert_eq!(Cubic([3.0, 0.0, 0.0, 0.0]).derivative(1, 5.0), 0.0);
}
