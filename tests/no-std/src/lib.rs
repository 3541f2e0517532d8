//! A `#![no_std]` library without an allocator that uses `activeinf!`: it
//! builds only if the generated code and the runtime items it names need
//! neither `std` nor `alloc`.
#![no_std]

#[macro_use]
#[path = "../../support/models.rs"]
mod models;

activeinf::activeinf! {
    /// A two-state, two-output plant at embedding order 2.
    pub Embedded {
        plant: { A: [[-1, 0.5], [0, -2]], B: [[1], [0.25]], C: [[1, 0], [0, 1]] },
        embedding_order: 2,
        accuracy: 2,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

activeinf::activeinf! {
    /// The same plant with its input limited to |u| ≤ 2.
    pub Saturated {
        plant: { A: [[-1, 0.5], [0, -2]], B: [[1], [0.25]], C: [[1, 0], [0, 1]] },
        embedding_order: 2,
        accuracy: 2,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
        input_limits: { min: [-2], max: [2] },
    }
}

/// The limited agent's last action over `samples`.
pub fn control_saturated(samples: &[[f64; 2]]) -> f64 {
    let mut agent = Saturated::new([1.0, 0.0]);
    let mut last = 0.0;
    for &y in samples {
        last = agent.step(y)[0];
    }
    last
}

/// Runs a few steps so the generated code is monomorphised and linked.
pub fn control(samples: &[[f64; 2]]) -> f64 {
    let mut agent = Embedded::new([1.0, 0.0]);
    let mut last = 0.0;
    for &y in samples {
        last = agent.step(y)[0];
    }
    last
}

activeinf::activeinf! {
    /// A state observer of the same plant with a measured input.
    pub EmbeddedObserver {
        role: observer,
        input: known,
        input_order: 1,
        plant: { A: [[-1, 0.5], [0, -2]], B: [[1], [0.25]], C: [[1, 0], [0, 1]] },
        embedding_order: 2,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
    }
}

/// The observer's state estimate after `samples` of output and input.
pub fn estimate(samples: &[([f64; 2], f64)]) -> [f64; 2] {
    let mut observer = EmbeddedObserver::new();
    for &(y, u) in samples {
        observer.observe(y, [u]);
    }
    observer.state()
}

table_5_1! {
    /// Thesis table 5.1 in single precision, over samples 10 periods apart
    /// (the stride its f32 rounding bound demands): for controllers with a
    /// single-precision FPU only, such as a Cortex-M4F.
    pub ThesisF32
    stride: 10,
    scalar: f32,
    output_range: { min: [-0.5], max: [3] },
}

table_5_1! {
    /// Its f64 twin.
    pub ThesisF64
    stride: 10,
}

/// One step of the f32 thesis agent, out of line: the function whose code
/// (and what it calls) the Cortex-M4F check of docs/benchmarks.md reads.
#[inline(never)]
pub fn step_f32(agent: &mut ThesisF32, y: f32) -> f32 {
    agent.step([y])[0]
}

/// One step of the f64 twin, out of line, for comparison.
#[inline(never)]
pub fn step_f64(agent: &mut ThesisF64, y: f64) -> f64 {
    agent.step([y])[0]
}

/// The f32 agent's last action over `samples`.
pub fn control_f32(samples: &[f32]) -> f32 {
    let mut agent = ThesisF32::new([2.0]);
    let mut last = 0.0;
    for &y in samples {
        last = step_f32(&mut agent, y);
    }
    last
}

/// The f64 twin's last action over `samples`.
pub fn control_f64(samples: &[f64]) -> f64 {
    let mut agent = ThesisF64::new([2.0]);
    let mut last = 0.0;
    for &y in samples {
        last = step_f64(&mut agent, y);
    }
    last
}
