//! State and input observers that `activeinf!` generates (`role: observer`)
//! for the system of the ACC 2020 DEM observer study: a damped oscillator
//! with four outputs, sampled at h = 0.1 s, under coloured process and
//! observation noise of σ = 0.0183 (e⁻⁴) and smoothness 0.5, simulated by
//! `activeinf_sim` with a zero-order-hold plant.
//!
//! The known-input observer reads y and u; the unknown-input one reads y
//! only and estimates u as a hidden cause under the wide prior
//! N(0.5, 54.6²) (σ_v = e⁴). Both run p = 6, d = 2 and the exact flow of
//! their update over each sample (the observers' default integrator).
//!
//! ```sh
//! cargo run --release --example observer
//! ```

#[macro_use]
#[path = "../tests/support/models.rs"]
mod models;

use activeinf_exact::spec::PlantIntegration;
use activeinf_sim::noise::ColouredNoise;
use activeinf_sim::plant::LtiPlant;

acc2020! {
    /// The input is measured.
    Known { input: known, }
}

acc2020! {
    /// The input is estimated with the state.
    Unknown { input: unknown, input_prior: { mean: [0.5], sigma: [54.6] }, }
}

fn main() {
    let h = Known::SAMPLE_TIME;
    let samples = 400;
    let noise = |channels, seed| {
        ColouredNoise { sigma: vec![0.0183; channels], smoothness: 0.5, seed }
            .generate(h, samples)
            .expect("valid noise parameters")
    };
    let (process, observation) = (noise(2, 11), noise(4, 12));
    let mut plant = LtiPlant::new(
        vec![vec![-0.25, 1.0], vec![-0.5, -0.25]],
        vec![vec![1.0], vec![0.0]],
        vec![vec![0.125, 0.1633], vec![0.125, 0.0676], vec![0.125, -0.0676], vec![0.125, -0.1633]],
        None,
        vec![0.0, 0.0],
    )
    .expect("a valid plant")
    .with_integration(PlantIntegration::Zoh);
    let (mut known, mut unknown) = (Known::new(), Unknown::new());
    let (mut state_error, mut input_error) = ([0.0; 2], 0.0);
    println!("   t      x1      x̂1(known)  x̂1(unknown)      u       û");
    for k in 0..samples {
        let t = k as f64 * h;
        // A smooth input: a Gaussian bump around t = 10 s on the prior's mean.
        let u = 0.5 + (-((t - 10.0) / 2.0).powi(2)).exp();
        let mut y = [0.0; 4];
        plant.output_into(&[u], observation.sample(k), &mut y).expect("matching dimensions");
        plant.advance(&[u], process.sample(k), h).expect("matching dimensions");
        // Each estimate is that of the next sample time, the plant's state now.
        let x_known = known.observe(y, [u]);
        let x_unknown = unknown.observe(y);
        let x = plant.state();
        if k >= 100 {
            state_error[0] += (x_known[0] - x[0]).powi(2) + (x_known[1] - x[1]).powi(2);
            state_error[1] += (x_unknown[0] - x[0]).powi(2) + (x_unknown[1] - x[1]).powi(2);
            input_error += (unknown.input()[0] - u).powi(2);
        }
        if k % 40 == 0 {
            println!(
                "{t:5.1}  {:7.4}  {:9.4}  {:11.4}  {u:7.4}  {:7.4}",
                x[0],
                x_known[0],
                x_unknown[0],
                unknown.input()[0]
            );
        }
    }
    let count = (samples - 100) as f64;
    println!(
        "RMS state error after 10 s: known input {:.2e}, unknown input {:.2e}; RMS input error {:.2e}",
        (state_error[0] / count).sqrt(),
        (state_error[1] / count).sqrt(),
        (input_error / count).sqrt()
    );
}

#[cfg(test)]
mod tests {
    /// The example runs to its end.
    #[test]
    fn runs_to_its_end() {
        super::main();
    }
}
