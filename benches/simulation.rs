//! Simulation throughput: the table 5.1 run (5 s at h = 1 ms, p = 3) with
//! the generated and the run-time agent, coloured-noise generation, and one
//! agent step of each kind, all in the same criterion run.
//!
//! `cargo bench --bench simulation`

use std::hint::black_box;

use activeinf::runtime::agent::Controller;
use activeinf_exact::{parse_rational, Rational};
use activeinf_sim::noise::{ColouredNoise, NoiseSignal};
use activeinf_sim::plant::LtiPlant;
use activeinf_sim::runtime_agent::{AgentConfig, RuntimeAgent};
use activeinf_sim::simulation::{run, RunSettings, Scenario, DEFAULT_DIVERGENCE_BOUND};
use criterion::{criterion_group, criterion_main, Criterion};

activeinf::activeinf! {
    /// Table 5.1.
    Table51 {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

const STEPS: usize = 5001;

fn q(text: &str) -> Rational {
    parse_rational(text).unwrap()
}

fn config() -> AgentConfig {
    AgentConfig::table_5_1(3)
}

fn noise(seed: u64) -> NoiseSignal {
    ColouredNoise { sigma: vec![0.05], smoothness: 0.1, seed }.generate(0.001, STEPS).unwrap()
}

fn benches(c: &mut Criterion) {
    let plant = LtiPlant::new(vec![vec![-1.0]], vec![vec![1.0]], vec![vec![1.0]], None, vec![0.0]).unwrap();
    let (w, z) = (noise(4), noise(6));
    let settings = RunSettings {
        scenario: Scenario::Online,
        steps: STEPS,
        sample_time: q("0.001"),
        accuracy: 1,
        divergence_bound: DEFAULT_DIVERGENCE_BOUND,
        action_delivery: Default::default(),
    };
    let cfg = config();
    let mut group = c.benchmark_group("table_5_1_run");
    group.bench_function("generated_agent", |b| {
        b.iter(|| run(&mut Table51::new([2.0]), black_box(&plant), &w, &z, &settings).unwrap())
    });
    group.bench_function("runtime_agent", |b| {
        b.iter(|| run(&mut RuntimeAgent::new(&cfg, &[2.0]).unwrap(), black_box(&plant), &w, &z, &settings).unwrap())
    });
    group.bench_function("runtime_agent_construction", |b| {
        b.iter(|| RuntimeAgent::new(black_box(&cfg), &[2.0]).unwrap())
    });
    // The bare loop without recording: plant and agent only.
    group.bench_function("generated_agent_bare_loop", |b| {
        b.iter(|| {
            let mut agent = Table51::new([2.0]);
            let (mut x, mut u) = (0.0f64, 0.0f64);
            for k in 0..STEPS {
                let y = x + z.sample(k)[0];
                let next = agent.step([y])[0];
                x += 0.001 * (-x + u + w.sample(k)[0]);
                u = next;
            }
            black_box(x)
        })
    });
    group.finish();

    c.bench_function("coloured_noise_5001x2", |b| {
        let source = ColouredNoise { sigma: vec![0.05, 0.05], smoothness: 0.1, seed: 4 };
        b.iter(|| black_box(&source).generate(0.001, STEPS).unwrap())
    });

    let mut group = c.benchmark_group("agent_step_p3");
    let mut generated = Table51::new([2.0]);
    let mut runtime = RuntimeAgent::new(&cfg, &[2.0]).unwrap();
    for k in 0..10 {
        generated.step([k as f64 * 0.01]);
        runtime.step(&[k as f64 * 0.01], &mut [0.0]);
    }
    group.bench_function("generated", |b| b.iter(|| generated.step(black_box([1.0]))));
    group.bench_function("runtime", |b| {
        let mut u = [0.0];
        b.iter(|| runtime.step(black_box(&[1.0]), &mut u))
    });
    group.finish();
}

criterion_group! {
    name = simulation;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = benches
}
criterion_main!(simulation);
