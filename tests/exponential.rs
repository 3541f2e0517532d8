//! The exponential update (`integrator: exponential`) of the generated agent
//! and the run-time agent, and the zero-order-hold plant, on the thesis's
//! model, on a stiff DC motor and on a singular A with the Markov forward
//! model.

use activeinf::runtime::agent::Agent;
use activeinf_exact::spec::{ForwardModelKind, Integrator, PlantIntegration};
use activeinf_exact::{parse_rational, Matrix};
use activeinf_sim::plant::LtiPlant;
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};

activeinf::activeinf! {
    /// Table 5.1 with the exponential update.
    ThesisExponential {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
        integrator: exponential,
    }
}

activeinf::activeinf! {
    /// The DC motor's speed loop of examples/configs/dc_motor_speed.toml.
    DcMotorSpeed {
        plant: {
            A: [[-3.7436e-5/2.6931e-4, 0.047163/2.6931e-4], [-0.047163/8.4e-4, -9.2435/8.4e-4]],
            B: [[0], [1/8.4e-4]],
            C: [[1, 0]],
        },
        embedding_order: 2,
        sample_time: 0.001,
        process_noise: { sigma: [0.1, 0.1], smoothness: 0.01 },
        observation_noise: { sigma: [0.1], smoothness: 0.01 },
        learning_rate: { perception: 30, action: 0.5 },
        integrator: exponential,
    }
}

activeinf::activeinf! {
    /// A double integrator (singular A) with the Markov forward model.
    DoubleIntegrator {
        plant: { A: [[0, 1], [0, 0]], B: [[0], [1]], C: [[1, 0]] },
        embedding_order: 2,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
        forward_model: markov,
        prior_dynamics: [[0, 1], [-4, -4]],
        integrator: exponential,
    }
}

fn q(text: &str) -> activeinf_exact::Rational {
    parse_rational(text).unwrap()
}

/// The generated agent and the run-time agent of the same input run the
/// same exponential update: equal beliefs and actions over a noisy run,
/// through the warm-up orders and at the full order.
#[test]
fn the_generated_and_the_runtime_exponential_agents_agree() {
    let config = AgentConfig { integrator: Integrator::Exponential, ..AgentConfig::table_5_1(3) };
    let mut runtime = RuntimeAgent::new(&config, &[2.0]).unwrap();
    let mut generated = ThesisExponential::new([2.0]);
    for k in 0..2000 {
        let y = 2.0 * (1.0 - (-(k as f64) * 1e-3).exp()) + 0.01 * (k as f64 * 0.7).sin();
        runtime.observe(&[y]);
        runtime.update();
        generated.step([y]);
        for (a, b) in Agent::belief(&runtime).iter().zip(generated.belief()) {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "k = {k}: {a} vs {b}");
        }
        for (a, b) in Agent::generalised_action(&runtime).iter().zip(generated.generalised_action()) {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "k = {k}: {a} vs {b}");
        }
    }
    assert_eq!(ThesisExponential::FLOW_PARTS.len(), 4);
    assert_eq!(ThesisExponential::FLOW_PARTS_EXACT[3][0][0][1], "1", "D̃'s shift from μ to μ'");
}

/// Switching the generated agent's rates re-forms its Ψ as the run-time
/// agent's construction with those rates forms it.
#[test]
fn new_rates_reform_the_generated_flows() {
    let rates = activeinf::runtime::agent::LearningRates { perception: 0.5, action: 0.05 };
    let config = AgentConfig { integrator: Integrator::Exponential, rates, ..AgentConfig::table_5_1(3) };
    let mut runtime = RuntimeAgent::new(&config, &[1.0]).unwrap();
    let mut generated = ThesisExponential::new([1.0]).with_learning_rates(rates);
    for k in 0..300 {
        let y = (k as f64 * 0.01).cos();
        runtime.observe(&[y]);
        runtime.update();
        generated.step([y]);
    }
    for (a, b) in Agent::belief(&runtime).iter().zip(generated.belief()) {
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
    }
    assert_ne!(ThesisExponential::flows(rates), ThesisExponential::flows(ThesisExponential::DEFAULT_LEARNING_RATES));
}

/// The stiff motor (R/L·h ≈ 11) in closed loop with the zero-order-hold
/// plant: the generated agent tracks 100 rad/s without noise, where forward
/// Euler diverges.
#[test]
fn the_exponential_agent_tracks_the_stiff_motor() {
    let rows = |m: [[f64; 2]; 2]| m.iter().map(|r| r.to_vec()).collect::<Vec<_>>();
    let a = [[-3.7436e-5 / 2.6931e-4, 0.047163 / 2.6931e-4], [-0.047163 / 8.4e-4, -9.2435 / 8.4e-4]];
    let plant = |integration| {
        LtiPlant::new(rows(a), vec![vec![0.0], vec![1.0 / 8.4e-4]], vec![vec![1.0, 0.0]], None, vec![0.0, 0.0])
            .unwrap()
            .with_integration(integration)
    };
    let set_point = [100.0, 100.0 * 3.7436e-5 / 0.047163];
    let mut agent = DcMotorSpeed::new(set_point);
    let mut motor = plant(PlantIntegration::Zoh);
    let mut u = [0.0];
    for _ in 0..3000 {
        let y = motor.output(&u, &[0.0]).unwrap();
        let next = agent.step([y[0]]);
        motor.advance(&u, &[0.0, 0.0], DcMotorSpeed::SAMPLE_TIME).unwrap();
        u = next;
    }
    assert!((motor.state()[0] - 100.0).abs() < 1.0, "ω = {}", motor.state()[0]);
    // Forward Euler's factor for the electrical pole is 1 − 11 = −10 per sample.
    let mut euler = plant(PlantIntegration::Euler);
    for _ in 0..20 {
        euler.advance(&[1.0], &[0.0, 0.0], 1e-3).unwrap();
    }
    assert!(euler.state()[1].abs() > 1e10, "i = {}", euler.state()[1]);
}

/// A singular A needs the Markov forward model (and a prior of its own);
/// the exponential update
/// works with it (J is singular in any case: the action's columns are zero).
#[test]
fn the_exponential_update_works_with_the_markov_forward_model() {
    let mut agent = DoubleIntegrator::new([1.0, 0.0]);
    let (mut x, mut v, mut u) = (0.0, 0.0, 0.0);
    let h = DoubleIntegrator::SAMPLE_TIME;
    for _ in 0..100 {
        let next = agent.step([x])[0];
        (x, v) = (x + h * v + h * h / 2.0 * u, v + h * u);
        u = next;
    }
    assert!(agent.belief().iter().chain(agent.generalised_action()).all(|v| v.is_finite()));
    let config =
        AgentConfig { integrator: Integrator::Exponential, sample_time: q("0.01"), ..AgentConfig::table_5_1(2) };
    let mut model = config.model.clone();
    model.a = Matrix::from_rows(vec![vec![q("0"), q("1")], vec![q("0"), q("0")]]);
    model.b = Matrix::from_rows(vec![vec![q("0")], vec![q("1")]]);
    model.c = Matrix::from_rows(vec![vec![q("1"), q("0")]]);
    model.process.sigma = vec![q("0.05"), q("0.05")];
    model.forward_model = ForwardModelKind::Markov;
    model.prior_dynamics = Some(Matrix::from_rows(vec![vec![q("0"), q("1")], vec![q("-4"), q("-4")]]));
    let mut runtime = RuntimeAgent::new(&AgentConfig { model, ..config }, &[1.0, 0.0]).unwrap();
    let mut generated = DoubleIntegrator::new([1.0, 0.0]);
    for k in 0..200 {
        let y = (k as f64 * 0.01).sin();
        runtime.observe(&[y]);
        runtime.update();
        generated.step([y]);
    }
    for (a, b) in Agent::belief(&runtime).iter().zip(generated.belief()) {
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
    }
}
