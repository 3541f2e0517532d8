//! Latency of one full-order `step` of a generated agent against the same
//! update written with nalgebra, dense `DMatrix` and stack `SMatrix`, in the
//! folded form of eq. 5.4–5.5:
//!
//! ```text
//! ỹ = E w                      (w: the window of the last samples)
//! r = K μ̃ − b − H ỹ            (K = (D−Ã)ᵀΠ_w(D−Ã) + C̃ᵀΠ_zC̃, b = (D−Ã)ᵀΠ_w ξ̃, H = C̃ᵀΠ_z)
//! g = G_z ỹ − G_zC μ̃           (G_z = G̃ᵀΠ_z, G_zC = G̃ᵀΠ_zC̃)
//! μ̃ ← μ̃ + h (D μ̃ − α_μ r),  ũ ← ũ − h α_u g
//! ```
//!
//! All three use the generated constants, so they compute the same thing
//! (checked before timing). The nalgebra versions allocate nothing per step
//! (`gemv` into preallocated vectors, or stack matrices), so the comparison
//! is of the arithmetic, not of the allocator. Agents are warmed up past the
//! window fill, so every timed step is a full-order step; the outputs fed to
//! them cycle through a precomputed table.

use std::hint::black_box;
use std::time::Duration;

use activeinf::activeinf;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

activeinf! {
    /// Thesis table 5.1: n = q = l = 1, p = 3, o = 1.
    Thesis {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        accuracy: 1,
        stencil: backward,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

activeinf! {
    /// MIMO: n = 4, q = 2, l = 2, p = 5, o = 2 (the `FourState` model of tests/differential.rs).
    Mimo {
        plant: {
            A: [[-3.0, 0.4, 0.5, 0.5], [-0.4, -1.5, -0.1, 0.1], [-0.1, 0.1, -1.0, 0.2], [-0.3, -0.2, 0.1, -1.5]],
            B: [[0.9, 0.3], [0.8, 0.8], [0.9, -0.8], [-0.2, -0.7]],
            C: [[-0.9, 0.4, -0.2, -0.4], [0.5, 0.5, -1.0, 0.8]],
        },
        embedding_order: 5,
        accuracy: 2,
        stencil: backward,
        sample_time: 0.001,
        process_noise: { sigma: [0.1, 0.1, 0.1, 0.1], smoothness: 0.1 },
        observation_noise: { sigma: [0.05, 0.05], smoothness: 0.02 },
        learning_rate: { perception: 0.05, action: 0.001 },
    }
}

/// The folded matrices of one generated type, as plain rows.
struct Folded {
    n: usize,
    q: usize,
    l: usize,
    h: f64,
    alpha_mu: f64,
    alpha_u: f64,
    difference: Vec<Vec<f64>>,
    belief_gain: Vec<Vec<f64>>,
    output_gain: Vec<Vec<f64>>,
    action_output_gain: Vec<Vec<f64>>,
    action_belief_gain: Vec<Vec<f64>>,
    /// `b = PRIOR_GAIN · MODEL_ERROR · μ̃_ref`.
    prior_force: Vec<f64>,
}

fn rows<const C: usize>(m: &[[f64; C]]) -> Vec<Vec<f64>> {
    m.iter().map(|r| r.to_vec()).collect()
}

fn mat_vec(m: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    m.iter().map(|r| r.iter().zip(x).map(|(a, b)| a * b).sum()).collect()
}

macro_rules! folded {
    ($t:ident, $set_point:expr) => {{
        let mut reference = vec![0.0; $t::STATES * ($t::EMBEDDING_ORDER + 1)];
        reference[..$t::STATES].copy_from_slice(&$set_point);
        let prior = mat_vec(&rows(&$t::MODEL_ERROR), &reference);
        let rates = $t::DEFAULT_LEARNING_RATES;
        Folded {
            n: $t::STATES,
            q: $t::OUTPUTS,
            l: $t::INPUTS,
            h: $t::SAMPLE_TIME,
            alpha_mu: rates.perception,
            alpha_u: rates.action,
            difference: rows(&$t::DIFFERENCE),
            belief_gain: rows(&$t::BELIEF_GAIN),
            output_gain: rows(&$t::OUTPUT_GAIN),
            action_output_gain: rows(&$t::ACTION_OUTPUT_GAIN),
            action_belief_gain: rows(&$t::ACTION_BELIEF_GAIN),
            prior_force: mat_vec(&rows(&$t::PRIOR_GAIN), &prior),
        }
    }};
}

fn dmatrix(m: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(m.len(), m[0].len(), |r, c| m[r][c])
}

/// The folded update with heap matrices and preallocated vectors.
struct Dense {
    n: usize,
    q: usize,
    l: usize,
    dt: f64,
    dt_alpha_mu: f64,
    dt_alpha_u: f64,
    e: DMatrix<f64>,
    k: DMatrix<f64>,
    h: DMatrix<f64>,
    gz: DMatrix<f64>,
    gzc: DMatrix<f64>,
    b: DVector<f64>,
    window: DVector<f64>,
    mu: DVector<f64>,
    u: DVector<f64>,
    y: DVector<f64>,
    r: DVector<f64>,
    g: DVector<f64>,
}

impl Dense {
    fn new(f: &Folded) -> Self {
        let (np, qp, lp, qw) =
            (f.belief_gain.len(), f.output_gain[0].len(), f.action_output_gain.len(), f.difference[0].len());
        Dense {
            n: f.n,
            q: f.q,
            l: f.l,
            dt: f.h,
            dt_alpha_mu: f.h * f.alpha_mu,
            dt_alpha_u: f.h * f.alpha_u,
            e: dmatrix(&f.difference),
            k: dmatrix(&f.belief_gain),
            h: dmatrix(&f.output_gain),
            gz: dmatrix(&f.action_output_gain),
            gzc: dmatrix(&f.action_belief_gain),
            b: DVector::from_vec(f.prior_force.clone()),
            window: DVector::zeros(qw),
            mu: DVector::zeros(np),
            u: DVector::zeros(lp),
            y: DVector::zeros(qp),
            r: DVector::zeros(np),
            g: DVector::zeros(lp),
        }
    }

    fn step(&mut self, sample: &[f64]) -> &[f64] {
        let (n, q) = (self.n, self.q);
        let window = self.window.as_mut_slice();
        window.copy_within(q.., 0);
        let len = window.len();
        window[len - q..].copy_from_slice(sample);
        self.y.gemv(1.0, &self.e, &self.window, 0.0);
        self.r.copy_from(&self.b);
        self.r.gemv(1.0, &self.k, &self.mu, -1.0);
        self.r.gemv(-1.0, &self.h, &self.y, 1.0);
        self.g.gemv(1.0, &self.gz, &self.y, 0.0);
        self.g.gemv(-1.0, &self.gzc, &self.mu, 1.0);
        let np = self.mu.len();
        for i in 0..np {
            // μ[i + n] is read before it is overwritten (i increases).
            let drift = if i + n < np { self.mu[i + n] } else { 0.0 };
            self.mu[i] += self.dt * drift - self.dt_alpha_mu * self.r[i];
        }
        self.u.axpy(-self.dt_alpha_u, &self.g, 1.0);
        &self.u.as_slice()[..self.l]
    }
}

impl Dense {
    /// The same update written with nalgebra operators, the way it reads
    /// in the thesis: every product allocates its result.
    fn step_allocating(&mut self, sample: &[f64]) -> f64 {
        let (n, q) = (self.n, self.q);
        let window = self.window.as_mut_slice();
        window.copy_within(q.., 0);
        let len = window.len();
        window[len - q..].copy_from_slice(sample);
        let y = &self.e * &self.window;
        let r = &self.k * &self.mu - &self.b - &self.h * &y;
        let g = &self.gz * &y - &self.gzc * &self.mu;
        let np = self.mu.len();
        let mut shifted = DVector::zeros(np);
        shifted.rows_mut(0, np - n).copy_from(&self.mu.rows(n, np - n));
        self.mu += self.dt * shifted - self.dt_alpha_mu * r;
        self.u -= self.dt_alpha_u * g;
        self.u[0]
    }
}

/// The folded update with stack matrices of compile-time size.
struct Static<
    const N: usize,
    const Q: usize,
    const L: usize,
    const NP: usize,
    const QP: usize,
    const LP: usize,
    const QW: usize,
> {
    dt: f64,
    dt_alpha_mu: f64,
    dt_alpha_u: f64,
    e: SMatrix<f64, QP, QW>,
    k: SMatrix<f64, NP, NP>,
    h: SMatrix<f64, NP, QP>,
    gz: SMatrix<f64, LP, QP>,
    gzc: SMatrix<f64, LP, NP>,
    b: SVector<f64, NP>,
    window: SVector<f64, QW>,
    mu: SVector<f64, NP>,
    u: SVector<f64, LP>,
}

impl<
        const N: usize,
        const Q: usize,
        const L: usize,
        const NP: usize,
        const QP: usize,
        const LP: usize,
        const QW: usize,
    > Static<N, Q, L, NP, QP, LP, QW>
{
    fn new(f: &Folded) -> Self {
        assert_eq!(
            (f.n, f.q, f.belief_gain.len(), f.output_gain[0].len(), f.action_output_gain.len(), f.difference[0].len()),
            (N, Q, NP, QP, LP, QW)
        );
        Static {
            dt: f.h,
            dt_alpha_mu: f.h * f.alpha_mu,
            dt_alpha_u: f.h * f.alpha_u,
            e: SMatrix::from_fn(|r, c| f.difference[r][c]),
            k: SMatrix::from_fn(|r, c| f.belief_gain[r][c]),
            h: SMatrix::from_fn(|r, c| f.output_gain[r][c]),
            gz: SMatrix::from_fn(|r, c| f.action_output_gain[r][c]),
            gzc: SMatrix::from_fn(|r, c| f.action_belief_gain[r][c]),
            b: SVector::from_fn(|r, _| f.prior_force[r]),
            window: SVector::zeros(),
            mu: SVector::zeros(),
            u: SVector::zeros(),
        }
    }

    fn step(&mut self, sample: &[f64; Q]) -> [f64; L] {
        let window = self.window.as_mut_slice();
        window.copy_within(Q.., 0);
        window[QW - Q..].copy_from_slice(sample);
        let y = self.e * self.window;
        let r = self.k * self.mu - self.b - self.h * y;
        let g = self.gz * y - self.gzc * self.mu;
        let mut shifted = SVector::<f64, NP>::zeros();
        shifted.as_mut_slice()[..NP - N].copy_from_slice(&self.mu.as_slice()[N..]);
        self.mu += self.dt * shifted - self.dt_alpha_mu * r;
        self.u -= self.dt_alpha_u * g;
        let mut out = [0.0; L];
        out.copy_from_slice(&self.u.as_slice()[..L]);
        out
    }
}

/// A bounded, smooth output sequence: a cycle of `LEN` samples per channel.
const LEN: usize = 1024;

fn outputs<const Q: usize>() -> Vec<[f64; Q]> {
    let phase = |k: usize| 2.0 * std::f64::consts::PI * k as f64 / LEN as f64;
    (0..LEN).map(|k| std::array::from_fn(|i| 1.0 + 0.3 * (phase(k) + i as f64).sin())).collect()
}

/// Runs all four on the same outputs and checks that they agree, then
/// returns them warmed up (window full, full order active).
macro_rules! prepared {
    ($t:ident, $set_point:expr, $ys:expr, $n:literal, $q:literal, $l:literal) => {{
        let folded = folded!($t, $set_point);
        let mut agent = $t::new($set_point);
        let mut dense = Dense::new(&folded);
        let mut stat = Static::<
            $n,
            $q,
            $l,
            { $n * ($t::EMBEDDING_ORDER + 1) },
            { $q * ($t::EMBEDDING_ORDER + 1) },
            { $l * ($t::EMBEDDING_ORDER + 1) },
            { $q * $t::WINDOW_LEN },
        >::new(&folded);
        // The dense versions run at full order from the first sample on, so
        // the states are copied over once the windows are full (and the
        // generated agent runs at full order); from then on all four must agree.
        let mut allocating = Dense::new(&folded);
        for y in $ys.iter().take($t::WINDOW_LEN) {
            agent.step(*y);
            dense.step(y);
            allocating.step_allocating(y);
            stat.step(y);
        }
        assert_eq!(agent.active_order(), $t::EMBEDDING_ORDER);
        dense.mu.copy_from_slice(agent.belief());
        dense.u.copy_from_slice(agent.generalised_action());
        allocating.mu.copy_from_slice(agent.belief());
        allocating.u.copy_from_slice(agent.generalised_action());
        stat.mu.copy_from_slice(agent.belief());
        stat.u.copy_from_slice(agent.generalised_action());
        for y in $ys.iter().cycle().skip($t::WINDOW_LEN).take(3 * LEN) {
            let a = agent.step(*y);
            let b = dense.step(y).to_vec();
            let d = allocating.step_allocating(y);
            let c = stat.step(y);
            let scale = |v: f64| v.abs().max(1e-3);
            for i in 0..$l {
                let agree = (a[i] - b[i]).abs() <= 1e-9 * scale(a[i]) && (a[i] - c[i]).abs() <= 1e-9 * scale(a[i]);
                assert!(agree, "implementations disagree: {a:?} {b:?} {c:?}");
            }
            assert!((a[0] - d).abs() <= 1e-9 * scale(a[0]), "operator form disagrees: {a:?} {d}");
        }
        (agent, dense, allocating, stat)
    }};
}

/// Interleaved timing, robust against other load on the machine: rounds of
/// `BLOCK` steps of each implementation in turn; per implementation the
/// fastest round (least disturbed) and the median, in ns per step.
const BLOCK: usize = 20_000;
const ROUNDS: usize = 40;

fn interleaved<const K: usize>(name: &str, mut runs: [(&str, &mut dyn FnMut()); K]) {
    let mut times = [[0.0f64; ROUNDS]; K];
    for round in 0..ROUNDS {
        for ((_, run), series) in runs.iter_mut().zip(times.iter_mut()) {
            let start = std::time::Instant::now();
            for _ in 0..BLOCK {
                run();
            }
            series[round] = start.elapsed().as_secs_f64() * 1e9 / BLOCK as f64;
        }
    }
    let stats = times.map(|mut t| {
        t.sort_by(f64::total_cmp);
        (t[0], t[ROUNDS / 2])
    });
    for (i, (label, _)) in runs.iter().enumerate() {
        eprintln!(
            "{name}: {label:18} fastest round {:7.2} ns/step, median {:7.2} ns/step, fastest ratio to generated {:5.2}",
            stats[i].0,
            stats[i].1,
            stats[i].0 / stats[0].0
        );
    }
}

fn step(c: &mut Criterion) {
    {
        let ys = outputs::<1>();
        let (mut agent, mut dense, mut allocating, mut stat) = prepared!(Thesis, [2.0], ys, 1, 1, 1);
        eprintln!("thesis (n=q=l=1, p=3, o=1): MULTIPLY_ADDS = {}", Thesis::MULTIPLY_ADDS);
        let (mut i, mut j, mut a, mut m) = (0, 0, 0, 0);
        interleaved(
            "thesis",
            [
                ("generated", &mut || {
                    i = (i + 1) % LEN;
                    black_box(agent.step(black_box(ys[i])));
                }),
                ("nalgebra DMatrix", &mut || {
                    j = (j + 1) % LEN;
                    black_box(dense.step(black_box(&ys[j]))[0]);
                }),
                ("DMatrix operators", &mut || {
                    a = (a + 1) % LEN;
                    black_box(allocating.step_allocating(black_box(&ys[a])));
                }),
                ("nalgebra SMatrix", &mut || {
                    m = (m + 1) % LEN;
                    black_box(stat.step(black_box(&ys[m])));
                }),
            ],
        );
        let mut group = c.benchmark_group("step/thesis n=q=l=1 p=3 o=1");
        let label = format!("generated ({} multiply-adds)", Thesis::MULTIPLY_ADDS);
        let mut k = 0;
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(agent.step(black_box(ys[k])))
            })
        });
        group.bench_function(BenchmarkId::from_parameter("nalgebra DMatrix"), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(dense.step(black_box(&ys[k]))[0])
            })
        });
        group.bench_function(BenchmarkId::from_parameter("nalgebra DMatrix operators (allocating)"), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(allocating.step_allocating(black_box(&ys[k])))
            })
        });
        group.bench_function(BenchmarkId::from_parameter("nalgebra SMatrix"), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(stat.step(black_box(&ys[k])))
            })
        });
        group.finish();
        assert!(agent
            .belief()
            .iter()
            .chain(dense.mu.iter())
            .chain(allocating.mu.iter())
            .chain(stat.mu.iter())
            .all(|v| v.is_finite()));
    }
    {
        let ys = outputs::<2>();
        let (mut agent, mut dense, mut allocating, mut stat) = prepared!(Mimo, [0.5, -0.5, 1.0, 0.0], ys, 4, 2, 2);
        eprintln!("MIMO (n=4, q=2, l=2, p=5, o=2): MULTIPLY_ADDS = {}", Mimo::MULTIPLY_ADDS);
        let (mut i, mut j, mut a, mut m) = (0, 0, 0, 0);
        interleaved(
            "mimo",
            [
                ("generated", &mut || {
                    i = (i + 1) % LEN;
                    black_box(agent.step(black_box(ys[i])));
                }),
                ("nalgebra DMatrix", &mut || {
                    j = (j + 1) % LEN;
                    black_box(dense.step(black_box(&ys[j]))[0]);
                }),
                ("DMatrix operators", &mut || {
                    a = (a + 1) % LEN;
                    black_box(allocating.step_allocating(black_box(&ys[a])));
                }),
                ("nalgebra SMatrix", &mut || {
                    m = (m + 1) % LEN;
                    black_box(stat.step(black_box(&ys[m])));
                }),
            ],
        );
        let mut group = c.benchmark_group("step/mimo n=4 q=2 l=2 p=5 o=2");
        let label = format!("generated ({} multiply-adds)", Mimo::MULTIPLY_ADDS);
        let mut k = 0;
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(agent.step(black_box(ys[k])))
            })
        });
        group.bench_function(BenchmarkId::from_parameter("nalgebra DMatrix"), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(dense.step(black_box(&ys[k]))[0])
            })
        });
        group.bench_function(BenchmarkId::from_parameter("nalgebra DMatrix operators (allocating)"), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(allocating.step_allocating(black_box(&ys[k])))
            })
        });
        group.bench_function(BenchmarkId::from_parameter("nalgebra SMatrix"), |b| {
            b.iter(|| {
                k = (k + 1) % LEN;
                black_box(stat.step(black_box(&ys[k])))
            })
        });
        group.finish();
        assert!(agent
            .belief()
            .iter()
            .chain(dense.mu.iter())
            .chain(allocating.mu.iter())
            .chain(stat.mu.iter())
            .all(|v| v.is_finite()));
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = step
}
criterion_main!(benches);
