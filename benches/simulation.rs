//! Simulation throughput: the table 5.1 run (5 s at h = 1 ms, p = 3) with
//! the generated and the run-time agent, coloured-noise generation, and one
//! agent step of each kind, all in the same criterion run.
//!
//! `cargo bench --bench simulation`

use std::hint::black_box;

#[macro_use]
#[path = "../tests/support/models.rs"]
mod models;

use activeinf::runtime::agent::Controller;
use activeinf_sim::noise::ColouredNoise;
use activeinf_sim::runtime_agent::RuntimeAgent;
use activeinf_sim::simulation::run;
use activeinf_sim::thesis::{table_5_1, SEEDS, SET_POINT, STEPS};
use criterion::{criterion_group, criterion_main, Criterion};

table_5_1! {
    /// Table 5.1.
    Table51
}

fn benches(c: &mut Criterion) {
    let table = table_5_1();
    let (plant, settings) = (&table.plant, &table.settings);
    let (w, z) = table.noise_signals(SEEDS);
    let cfg = &table.agent;
    let mut group = c.benchmark_group("table_5_1_run");
    group.bench_function("generated_agent", |b| {
        b.iter(|| run(&mut Table51::new([SET_POINT]), black_box(plant), &w, &z, settings).unwrap())
    });
    group.bench_function("runtime_agent", |b| {
        b.iter(|| run(&mut RuntimeAgent::new(cfg, &[SET_POINT]).unwrap(), black_box(plant), &w, &z, settings).unwrap())
    });
    group.bench_function("runtime_agent_construction", |b| {
        b.iter(|| RuntimeAgent::new(black_box(cfg), &[SET_POINT]).unwrap())
    });
    // The bare loop without recording: plant and agent only.
    group.bench_function("generated_agent_bare_loop", |b| {
        b.iter(|| {
            let mut agent = Table51::new([SET_POINT]);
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

    let mut group = c.benchmark_group("coloured_noise_5001x2");
    let source = ColouredNoise { sigma: table.noise.sigma.repeat(2), ..table.noise.clone() };
    group.bench_function("fft", |b| b.iter(|| black_box(&source).generate(table.dt(), STEPS).unwrap()));
    group.bench_function("direct", |b| b.iter(|| black_box(&source).generate_direct(table.dt(), STEPS).unwrap()));
    group.finish();

    let mut group = c.benchmark_group("agent_step_p3");
    let mut generated = Table51::new([SET_POINT]);
    let mut runtime = RuntimeAgent::new(cfg, &[SET_POINT]).unwrap();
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
