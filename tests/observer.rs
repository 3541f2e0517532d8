//! The observers `activeinf!` generates (`role: observer`) on the system of
//! the ACC 2020 DEM observer study: `A = [[-0.25, 1], [-0.5, -0.25]]`,
//! `B = [[1], [0]]`, four outputs, h = 0.1, s = 0.5, σ_w = σ_z = 0.0183
//! (e⁻⁴ ≈ 0.018316), p = 6, d = 2, input prior mean 0.5 and σ_v = 54.6 (e⁴).
//!
//! 1. Differential: each generated observer against a reference written here
//!    in dense nalgebra f64 from the equations, independently of the crate's
//!    exact algebra: binomial backward differences, `S(s²)` from the closed
//!    form of `ρ^(2k)(0)` and a Cholesky inverse, the gradient of F from the
//!    prediction errors (never the folded K, which the reference obtains as
//!    the Jacobian of its own gradient), and for the exponential update
//!    nalgebra's matrix exponential of `[[Jh, hI], [0, 0]]`. A negative
//!    control scales the reference's C by 1 + 1e-6 and must fail.
//! 2. Generated against run-time: each generated observer against the
//!    run-time observer of `activeinf-sim` built from the same model, on the
//!    same data with NaN, ±∞ and dropped samples, through the runtime's
//!    `Observer` trait; both replace a bad sample by the controllers'
//!    linear extrapolation. A C off by 1e-6 in the run-time observer, and
//!    holding the last sample instead, must both be seen.
//! 3. Convergence: on noise-free data of the plant (exact zero-order hold)
//!    the known-input observer's state estimate converges to the true state.

#[macro_use]
#[path = "support/models.rs"]
mod models;

use activeinf::runtime::agent::{Component, Fault, Quantity};
use activeinf::runtime::{HiddenCauseObserver, KnownInputObserver, Observer};
use activeinf_exact::agent_model::NoiseModel;
use activeinf_exact::observer::{InputPrior, ObserverInput, ObserverModel};
use activeinf_exact::spec::{Integrator, ObserverSpec, PlantIntegration};
use activeinf_exact::stencil::{Embedding, Stencil};
use activeinf_exact::{parse_rational, to_f64, Matrix};
use activeinf_sim::noise::ColouredNoise;
use activeinf_sim::observer::{RuntimeObserver, RuntimeObserverByInput};
use activeinf_sim::plant::LtiPlant;
use nalgebra::{DMatrix, DVector};

acc2020! {
    /// Known input, the exact flow (the observer's default integrator), α = 1.
    Known { input: known, }
}

acc2020! {
    /// Unknown input under the prior N(0.5, 54.6²).
    Unknown { input: unknown, input_prior: { mean: [0.5], sigma: [54.6] }, }
}

acc2020! {
    /// Known input with forward Euler, at a rate small enough for Euler to be
    /// stable (h α λ_max(K) ≈ 0.1 · 5e-4 · 2.2e4 ≈ 1.1 < 2).
    KnownEuler { input: known, integrator: euler, learning_rate: { perception: 0.0005 }, }
}

const A: [[f64; 2]; 2] = [[-0.25, 1.0], [-0.5, -0.25]];
const B: [[f64; 1]; 2] = [[1.0], [0.0]];
const C: [[f64; 2]; 4] = [[0.125, 0.1633], [0.125, 0.0676], [0.125, -0.0676], [0.125, -0.1633]];
const H: f64 = 0.1;
const P: usize = 6;
const D: usize = 2;

/// The reference observer's parameters.
#[derive(Clone, Copy)]
struct Params {
    known: bool,
    exponential: bool,
    rate: f64,
    /// Scales the reference's C (1 but in the negative control).
    c_scale: f64,
}

/// The reference: every matrix in f64 from the equations.
struct Reference {
    params: Params,
    /// D̃ − Ã, C̃, B̃P, Π_w, Π_z, Π_v, 𝒟 and η̃.
    state_error: DMatrix<f64>,
    output: DMatrix<f64>,
    input: DMatrix<f64>,
    pi_w: DMatrix<f64>,
    pi_z: DMatrix<f64>,
    pi_v: DMatrix<f64>,
    shift: DMatrix<f64>,
    eta: DVector<f64>,
    /// Ψ of the exponential update.
    flow: DMatrix<f64>,
    z: DVector<f64>,
    /// Output and input samples so far, newest last.
    ys: Vec<[f64; 4]>,
    us: Vec<f64>,
}

/// `S(s²)[r][c] = (−1)^r ρ^(r+c)(0)`, `ρ^(2k)(0) = (−1)^k (2k−1)!! / (2s²)^k`.
fn temporal_covariance(p: usize, s: f64) -> DMatrix<f64> {
    let rho = |order: usize| {
        if order % 2 == 1 {
            return 0.0;
        }
        let k = order / 2;
        let double_factorial: f64 = (1..2 * k).step_by(2).map(|m| m as f64).product();
        let sign = if k % 2 == 1 { -1.0 } else { 1.0 };
        sign * double_factorial / (2.0 * s * s).powi(k as i32)
    };
    DMatrix::from_fn(p + 1, p + 1, |r, c| if r % 2 == 1 { -rho(r + c) } else { rho(r + c) })
}

fn kron(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    a.kronecker(b)
}

fn shift(p: usize) -> DMatrix<f64> {
    DMatrix::from_fn(p + 1, p + 1, |r, c| if c == r + 1 { 1.0 } else { 0.0 })
}

/// The `k`-th backward difference of the newest samples, `Σ_j (−1)^j C(k, j) x_(t−j) / h^k`.
fn backward_difference(history: &[f64], k: usize) -> f64 {
    let t = history.len() - 1;
    let mut binomial = 1.0;
    let mut sum = 0.0;
    for j in 0..=k {
        if j > 0 {
            binomial = binomial * (k + 1 - j) as f64 / j as f64;
        }
        let sign = if j % 2 == 1 { -1.0 } else { 1.0 };
        sum += sign * binomial * history[t - j];
    }
    sum / H.powi(k as i32)
}

impl Reference {
    fn new(params: Params) -> Self {
        let (n, q, l) = (2, 4, 1);
        let a = DMatrix::from_fn(n, n, |r, c| A[r][c]);
        let b = DMatrix::from_fn(n, l, |r, c| B[r][c]);
        let c = DMatrix::from_fn(q, n, |r, col| C[r][col] * params.c_scale);
        let s = 0.5;
        let precision = |order: usize, sigma: f64, channels: usize| {
            let inverse = temporal_covariance(order, s).cholesky().expect("S is positive definite").inverse();
            kron(&inverse, &(DMatrix::identity(channels, channels) / (sigma * sigma)))
        };
        let pi_w = precision(P, 0.0183, n);
        let pi_z = precision(P, 0.0183, q);
        let pi_v = precision(D, 54.6, l);
        let state_error = kron(&shift(P), &DMatrix::identity(n, n)) - kron(&DMatrix::identity(P + 1, P + 1), &a);
        let output = kron(&DMatrix::identity(P + 1, P + 1), &c);
        let input = kron(&DMatrix::from_fn(P + 1, D + 1, |r, col| if r == col { 1.0 } else { 0.0 }), &b);
        let np = n * (P + 1);
        let size = if params.known { np } else { np + l * (D + 1) };
        let mut shift_z = DMatrix::zeros(size, size);
        shift_z.view_mut((0, 0), (np, np)).copy_from(&kron(&shift(P), &DMatrix::identity(n, n)));
        let mut eta = DVector::zeros(l * (D + 1));
        if !params.known {
            shift_z.view_mut((np, np), (D + 1, D + 1)).copy_from(&shift(D));
            eta[0] = 0.5;
        }
        let z = DVector::zeros(size);
        let mut reference = Reference {
            params,
            state_error,
            output,
            input,
            pi_w,
            pi_z,
            pi_v,
            shift: shift_z,
            eta,
            flow: DMatrix::zeros(0, 0),
            z,
            ys: Vec::new(),
            us: Vec::new(),
        };
        if params.exponential {
            // K as the Jacobian of the gradient (which is affine), column by column.
            let (y0, u0) = (DVector::zeros(q * (P + 1)), DVector::zeros(l * (D + 1)));
            let origin = reference.gradient(&DVector::zeros(size), &y0, &u0);
            let k = DMatrix::from_fn(size, size, |r, col| {
                let mut e = DVector::zeros(size);
                e[col] = 1.0;
                reference.gradient(&e, &y0, &u0)[r] - origin[r]
            });
            let j = &reference.shift - k * params.rate;
            let mut augmented = DMatrix::zeros(2 * size, 2 * size);
            augmented.view_mut((0, 0), (size, size)).copy_from(&(j * H));
            augmented.view_mut((0, size), (size, size)).copy_from(&(DMatrix::identity(size, size) * H));
            reference.flow = augmented.exp().view((0, size), (size, size)).into_owned();
        }
        reference
    }

    /// `∂F/∂z` from the prediction errors ε_x, ε_y, ε_v.
    fn gradient(&self, z: &DVector<f64>, y: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        let np = self.state_error.nrows();
        let x = z.rows(0, np).into_owned();
        let cause = if self.params.known { u.clone() } else { z.rows(np, z.len() - np).into_owned() };
        let eps_x = &self.state_error * &x - &self.input * &cause;
        let eps_y = y - &self.output * &x;
        let weighted_x = &self.pi_w * &eps_x;
        let mut g = DVector::zeros(z.len());
        g.rows_mut(0, np)
            .copy_from(&(self.state_error.transpose() * &weighted_x - self.output.transpose() * (&self.pi_z * eps_y)));
        if !self.params.known {
            let eps_v = cause - &self.eta;
            g.rows_mut(np, z.len() - np).copy_from(&(-(self.input.transpose() * &weighted_x) + &self.pi_v * eps_v));
        }
        g
    }

    fn observe(&mut self, y: [f64; 4], u: f64) -> [f64; 2] {
        self.ys.push(y);
        self.us.push(u);
        // Until a window is full: the newest sample with zero derivatives.
        let generalised_y = DVector::from_fn(4 * (P + 1), |i, _| {
            let (k, channel) = (i / 4, i % 4);
            match (self.ys.len() > P, k) {
                (true, _) => backward_difference(&self.ys.iter().map(|y| y[channel]).collect::<Vec<_>>(), k),
                (false, 0) => y[channel],
                (false, _) => 0.0,
            }
        });
        let generalised_u = DVector::from_fn(D + 1, |k, _| match (self.us.len() > D, k) {
            (true, _) => backward_difference(&self.us, k),
            (false, 0) => u,
            (false, _) => 0.0,
        });
        let rate = &self.shift * &self.z - self.gradient(&self.z, &generalised_y, &generalised_u) * self.params.rate;
        self.z += if self.params.exponential { &self.flow * rate } else { rate * H };
        [self.z[0], self.z[1]]
    }
}

/// Noisy data of the plant: coloured process and observation noise of the
/// ACC 2020 study's σ and smoothness, and the input `u_k = 0.5 + sin(0.3 k h)`.
fn data(samples: usize) -> Vec<([f64; 4], f64)> {
    let rows = |m: &[&[f64]]| m.iter().map(|r| r.to_vec()).collect::<Vec<_>>();
    let mut plant = LtiPlant::new(
        rows(&[&A[0], &A[1]]),
        rows(&[&B[0], &B[1]]),
        rows(&[&C[0], &C[1], &C[2], &C[3]]),
        None,
        vec![0.2, -0.1],
    )
    .unwrap()
    .with_integration(PlantIntegration::Zoh);
    let w = ColouredNoise { sigma: vec![0.0183; 2], smoothness: 0.5, seed: 7 }.generate(H, samples).unwrap();
    let z = ColouredNoise { sigma: vec![0.0183; 4], smoothness: 0.5, seed: 8 }.generate(H, samples).unwrap();
    (0..samples)
        .map(|k| {
            let u = 0.5 + (0.3 * k as f64 * H).sin();
            let mut y = [0.0; 4];
            plant.output_into(&[u], z.sample(k), &mut y).unwrap();
            plant.advance(&[u], w.sample(k), H).unwrap();
            (y, u)
        })
        .collect()
}

/// Largest |a − b| over the run, relative to the largest |b|.
fn relative_difference(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let scale = b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = a.iter().flatten().zip(b.iter().flatten()).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    worst / scale
}

fn run_reference(params: Params, data: &[([f64; 4], f64)]) -> Vec<[f64; 2]> {
    let mut reference = Reference::new(params);
    data.iter().map(|&(y, u)| reference.observe(y, u)).collect()
}

/// An observer as the runtime's traits see it: the trait of its input.
enum ByInput<'a> {
    Known(&'a mut dyn KnownInputObserver),
    HiddenCause(&'a mut dyn HiddenCauseObserver),
}

impl ByInput<'_> {
    /// One sample period: the output sample `y` and, for a known input, `u`.
    fn observe(&mut self, y: &[f64], u: f64) {
        match self {
            ByInput::Known(observer) => observer.observe(y, &[u]),
            ByInput::HiddenCause(observer) => observer.observe(y),
        }
    }

    /// A sample period whose output did not arrive; `u` for a known input.
    fn observe_missing(&mut self, u: f64) {
        match self {
            ByInput::Known(observer) => observer.observe_missing(&[u]),
            ByInput::HiddenCause(observer) => observer.observe_missing(),
        }
    }

    /// The state estimate x̂, through [`Observer`].
    fn state(&self) -> [f64; 2] {
        let x = match self {
            ByInput::Known(observer) => observer.state(),
            ByInput::HiddenCause(observer) => observer.state(),
        };
        [x[0], x[1]]
    }

    /// [`Observer::missing_samples`].
    fn missing_samples(&self) -> u64 {
        match self {
            ByInput::Known(observer) => observer.missing_samples(),
            ByInput::HiddenCause(observer) => observer.missing_samples(),
        }
    }

    /// [`Observer::fault`].
    fn fault(&self) -> Option<Fault> {
        match self {
            ByInput::Known(observer) => observer.fault(),
            ByInput::HiddenCause(observer) => observer.fault(),
        }
    }
}

/// The run-time observer as the trait of its input.
fn by_input(typed: &mut RuntimeObserverByInput) -> ByInput<'_> {
    match typed {
        RuntimeObserverByInput::KnownInput(observer) => ByInput::Known(observer),
        RuntimeObserverByInput::HiddenCause(observer) => ByInput::HiddenCause(observer),
    }
}

/// A generated observer as the runtime's trait sees it.
fn run_generated(mut observer: ByInput, data: &[([f64; 4], f64)]) -> Vec<[f64; 2]> {
    data.iter()
        .map(|&(y, u)| {
            observer.observe(&y, u);
            observer.state()
        })
        .collect()
}

/// How far the two implementations may drift apart, relative to the largest
/// estimate: they round differently (the exponential update's Ψ comes from
/// two different Padé routines applied to generators with entries up to
/// 2e4, the reference's ỹ from binomial sums), and the observer's stable
/// dynamics keep the differences from growing. Measured: 2e-12 (known
/// input), 4e-12 (unknown), 1e-13 (Euler); the negative control moves the
/// estimate by 3e-7 to 1e-6.
const TOLERANCE: f64 = 1e-10;

#[test]
fn generated_observers_match_the_reference() {
    let data = data(600);
    let (mut known, mut unknown, mut known_euler) = (Known::new(), Unknown::new(), KnownEuler::new());
    let cases: [(&str, ByInput, Params); 3] = [
        ("Known", ByInput::Known(&mut known), Params { known: true, exponential: true, rate: 1.0, c_scale: 1.0 }),
        (
            "Unknown",
            ByInput::HiddenCause(&mut unknown),
            Params { known: false, exponential: true, rate: 1.0, c_scale: 1.0 },
        ),
        (
            "KnownEuler",
            ByInput::Known(&mut known_euler),
            Params { known: true, exponential: false, rate: 0.0005, c_scale: 1.0 },
        ),
    ];
    for (name, observer, params) in cases {
        let generated = run_generated(observer, &data);
        let reference = run_reference(params, &data);
        let difference = relative_difference(&generated, &reference);
        assert!(difference < TOLERANCE, "{name}: the generated observer differs from the reference by {difference:e}");
        // Negative control: C off by 1e-6 relative must be seen.
        let perturbed = run_reference(Params { c_scale: 1.0 + 1e-6, ..params }, &data);
        let seen = relative_difference(&generated, &perturbed);
        assert!(seen > 10.0 * TOLERANCE, "{name}: a 1e-6 change of C moved the estimate by only {seen:e}");
    }
}

#[test]
fn the_unknown_input_estimate_follows_the_input() {
    // The estimate of u lags the true input but follows it: after the first
    // 20 s its mean absolute error is below 0.3 of the input's amplitude 1
    // (measured: 0.063); an estimate that ignored the data would sit at the
    // prior mean 0.5 and be off by 0.64 on average.
    let data = data(600);
    let mut observer = Unknown::new();
    let mut error = 0.0;
    let mut count = 0.0;
    for (k, &(y, u)) in data.iter().enumerate() {
        observer.observe(y);
        if k >= 200 {
            error += (observer.input()[0] - u).abs();
            count += 1.0;
        }
    }
    let mean = error / count;
    assert!(mean < 0.3, "mean |v̂ − u| = {mean}");
}

#[test]
fn the_constants_are_the_rounded_exact_values() {
    for (f, e) in Known::HESSIAN.iter().flatten().zip(Known::HESSIAN_EXACT.iter().flatten()) {
        assert_eq!(*f, to_f64(&parse_rational(e).unwrap()));
    }
    for (f, e) in Unknown::PRIOR_OFFSET.iter().zip(Unknown::PRIOR_OFFSET_EXACT) {
        assert_eq!(*f, to_f64(&parse_rational(e).unwrap()));
    }
    assert_eq!(Known::STATE_LEN, 14);
    assert_eq!(Unknown::STATE_LEN, 17);
    assert_eq!((Known::OUTPUT_WINDOW_LEN, Known::INPUT_WINDOW_LEN, Known::WARM_UP), (7, 3, 7));
    assert_eq!(Known::INTEGRATOR, "exponential");
    assert_eq!(KnownEuler::INTEGRATOR, "euler");
}

/// On noise-free data from rest with the constant input u = 0.5 the plant
/// settles at `x* = −A⁻¹ B u = [0.4, −0.8]` (eigenvalues −0.25 ± 0.71i, so
/// its transient is below e⁻²⁵ of its start after 100 s). A constant state
/// has zero derivatives, which the stencils deliver exactly, so the true
/// generalised state is a fixed point of the update and the estimate's error
/// then decays like `e^{Jt}`, whose slowest eigenvalue is −0.107 (J = 𝒟 − K
/// of this model): e^{−0.107 · 150} ≈ 1e-7 of the start. The bound 1e-4 of
/// |x*| at 150 s leaves a factor of 10³ for J's non-normality; the error at
/// 30 s, while the transient still drives it, must be far larger, so the
/// test also sees that the error shrinks.
#[test]
fn the_known_input_estimate_converges_to_the_true_state() {
    let rows = |m: &[&[f64]]| m.iter().map(|r| r.to_vec()).collect::<Vec<_>>();
    let mut plant = LtiPlant::new(
        rows(&[&A[0], &A[1]]),
        rows(&[&B[0], &B[1]]),
        rows(&[&C[0], &C[1], &C[2], &C[3]]),
        None,
        vec![0.0, 0.0],
    )
    .unwrap()
    .with_integration(PlantIntegration::Zoh);
    let mut observer = Known::new();
    let u = 0.5;
    let mut errors = Vec::new();
    for _ in 0..1500 {
        let mut y = [0.0; 4];
        plant.output_into(&[u], &[0.0; 4], &mut y).unwrap();
        plant.advance(&[u], &[0.0; 2], H).unwrap();
        // The estimate after the update is that of the next sample time.
        let estimate = observer.observe(y, [u]);
        let x = plant.state();
        errors.push((estimate[0] - x[0]).hypot(estimate[1] - x[1]));
    }
    let settled = 0.4f64.hypot(0.8);
    let last = *errors.last().unwrap();
    assert!(last < 1e-4 * settled, "error at 150 s: {last:e}");
    assert!(errors[299] > 100.0 * last, "error at 30 s {:e} vs 150 s {last:e}", errors[299]);
    assert_eq!(observer.missing_samples(), 0);
    assert!(observer.fault().is_none());
}

#[test]
fn missing_and_bad_samples_are_predicted_and_counted() {
    let data = data(100);
    let mut clean = Known::new();
    let mut dropped = Known::new();
    for (k, &(y, u)) in data.iter().enumerate() {
        clean.observe(y, [u]);
        if k == 50 {
            dropped.observe_missing([u]);
        } else if k == 60 {
            dropped.observe([f64::NAN, y[1], y[2], y[3]], [u]);
        } else {
            dropped.observe(y, [u]);
        }
        assert!(dropped.state().iter().all(|v| v.is_finite()));
    }
    assert_eq!(dropped.missing_samples(), 2);
    // A dropped sample replaced by the line through the last two costs little.
    let (a, b) = (clean.state(), dropped.state());
    assert!((a[0] - b[0]).abs() + (a[1] - b[1]).abs() < 0.05, "{a:?} vs {b:?}");
    assert!(dropped.try_observe([f64::INFINITY; 4], [0.0]).is_err());
    assert_eq!(dropped.try_observe(data[0].0, [f64::NAN]).unwrap_err().component, Component::Input(0));
}

#[test]
fn a_diverging_estimate_is_held_until_reset() {
    // Euler at a rate 100 times too large diverges; the observer keeps its
    // last estimate that passed the check and reports the fault.
    let mut observer = KnownEuler::new().with_learning_rate(0.05).with_divergence_bound(1e3);
    for &(y, u) in &data(200) {
        observer.observe(y, [u]);
        assert!(observer.state().iter().all(|v| v.abs() <= 1e3));
    }
    let fault = observer.fault().expect("the estimate diverged");
    assert_eq!(fault.quantity, Quantity::State);
    observer.reset();
    assert!(observer.fault().is_none() && !observer.windows_full());
    assert_eq!(observer.state(), [0.0, 0.0]);
    assert_eq!(observer.divergence_bound(), 1e3);
    assert_eq!(observer.learning_rate(), 0.05);
}

/// The run-time observer of `activeinf-sim` for the same model as the
/// generated ones above (the macro's default embedding: backward
/// differences of accuracy 1), with C scaled by `c_scale` (1 but in the
/// negative control).
fn run_time_observer(known: bool, integrator: Integrator, rate: &str, c_scale: &str) -> RuntimeObserver {
    let q = |text: &str| parse_rational(text).unwrap();
    let matrix = |rows: &[&[&str]]| Matrix::from_rows(rows.iter().map(|r| r.iter().map(|v| q(v)).collect()).collect());
    let c = matrix(&[&["0.125", "0.1633"], &["0.125", "0.0676"], &["0.125", "-0.0676"], &["0.125", "-0.1633"]]);
    let noise = |channels: usize| NoiseModel { sigma: vec![q("0.0183"); channels], smoothness: q("0.5") };
    let input = if known {
        ObserverInput::Known { order: D }
    } else {
        ObserverInput::Unknown {
            order: D,
            prior: InputPrior { mean: vec![q("0.5")], sigma: vec![q("54.6")], smoothness: None },
        }
    };
    let spec = ObserverSpec {
        observer: ObserverModel {
            a: matrix(&[&["-0.25", "1"], &["-0.5", "-0.25"]]),
            b: matrix(&[&["1"], &["0"]]),
            c: c.scale(&q(c_scale)),
            order: P,
            process: noise(2),
            observation: noise(4),
            input,
        },
        embedding: Embedding::stencil(Stencil::Backward, 1),
        sample_time: q("0.1"),
        rate: q(rate),
        integrator,
    };
    RuntimeObserver::new(&spec).expect("the ACC 2020 observer is valid")
}

/// What one sample of the differential test gives an observer.
#[derive(Clone, Copy)]
enum Sample {
    Good([f64; 4], f64),
    /// The output did not arrive.
    Dropped(f64),
}

/// The noisy data with bad and missing samples: NaN in one output channel
/// (samples 40, 41 and 300), ±∞ in the input (sample 120, read by a
/// known-input observer only), and dropped samples (3, 200–202, 450).
fn bad_data(samples: usize) -> Vec<Sample> {
    data(samples)
        .into_iter()
        .enumerate()
        .map(|(k, (mut y, mut u))| match k {
            3 | 200..=202 | 450 => Sample::Dropped(u),
            40 | 41 | 300 => {
                y[k % 4] = f64::NAN;
                Sample::Good(y, u)
            }
            120 => {
                u = f64::INFINITY;
                Sample::Good(y, u)
            }
            _ => Sample::Good(y, u),
        })
        .collect()
}

/// Runs an observer through the runtime's trait of its input; its state estimates.
fn run_through_trait(observer: &mut ByInput, data: &[Sample]) -> Vec<[f64; 2]> {
    data.iter()
        .map(|sample| {
            match *sample {
                Sample::Good(y, u) => observer.observe(&y, u),
                Sample::Dropped(u) => observer.observe_missing(u),
            }
            observer.state()
        })
        .collect()
}

/// The generated and the run-time observer agree sample by sample, bad and
/// missing samples included. Both start from the same exact matrices but
/// round them differently: the generated update evaluates
/// `𝒟ẑ − α(Kẑ − M_y ỹ − M_u ũ − m)` in unrolled sums that skip exact zeros,
/// the run-time one `Jẑ + αM_y ỹ + …` with `J = 𝒟 − αK` rounded once, and
/// each forms its own Ψ from its own rounded generator; entries of K reach
/// 2e4, so the rounding differences are ~1e-16 · 2e4 per step, and the
/// observer's stable dynamics keep them from growing. The tolerance,
/// relative to the largest estimate, is [`TOLERANCE`]; a C off by 1e-6
/// relative in the run-time observer must exceed it tenfold. Measured:
/// 2.4e-15 (known input), 1.1e-13 (unknown), 6.3e-16 (Euler); the negative
/// control 1.0e-6 to 1.2e-6.
/// A generated observer and the settings of its run-time twin: name,
/// observer, known input, integrator, learning rate.
type Case<'a> = (&'static str, ByInput<'a>, bool, Integrator, &'static str);

#[test]
fn generated_and_run_time_observers_agree() {
    let data = bad_data(600);
    let (mut known, mut unknown, mut known_euler) = (Known::new(), Unknown::new(), KnownEuler::new());
    let cases: [Case; 3] = [
        ("Known", ByInput::Known(&mut known), true, Integrator::Exponential, "1"),
        ("Unknown", ByInput::HiddenCause(&mut unknown), false, Integrator::Exponential, "1"),
        ("KnownEuler", ByInput::Known(&mut known_euler), true, Integrator::Euler, "0.0005"),
    ];
    for (name, mut generated, known, integrator, rate) in cases {
        let run_time = run_time_observer(known, integrator, rate, "1");
        let mut typed = run_time.clone().by_input();
        let a = run_through_trait(&mut generated, &data);
        let mut through_trait = by_input(&mut typed);
        let b = run_through_trait(&mut through_trait, &data);
        let difference = relative_difference(&a, &b);
        println!("{name}: generated vs run-time observer, relative difference {difference:e}");
        assert!(
            difference < TOLERANCE,
            "{name}: the run-time observer differs from the generated one by {difference:e}"
        );
        let expected_missing = if known { 9 } else { 8 };
        assert_eq!(generated.missing_samples(), expected_missing, "{name}");
        assert_eq!(through_trait.missing_samples(), expected_missing, "{name}");
        assert!(generated.fault().is_none() && through_trait.fault().is_none(), "{name}");
        // The record runner is the same update: a dropped sample is a row of NaN.
        let (count, mut y, mut u) = (data.len(), Vec::new(), Vec::new());
        for sample in &data {
            let (row, input) = match *sample {
                Sample::Good(row, input) => (row, input),
                Sample::Dropped(input) => ([f64::NAN; 4], input),
            };
            y.extend_from_slice(&row);
            u.push(input);
        }
        let estimates = run_time.run(count, &y, known.then_some(&u[..])).expect("the record runs");
        let from_record: Vec<[f64; 2]> = estimates.states.chunks(2).map(|x| [x[0], x[1]]).collect();
        assert_eq!(from_record, b, "{name}: the record runner and the per-sample update differ");
        assert_eq!(estimates.missing as u64, expected_missing, "{name}");
        // Negative control.
        let mut perturbed = run_time_observer(known, integrator, rate, "1.000001").by_input();
        let seen = relative_difference(&a, &run_through_trait(&mut by_input(&mut perturbed), &data));
        println!("{name}: with C off by 1e-6, {seen:e}");
        assert!(seen > 10.0 * TOLERANCE, "{name}: a 1e-6 change of C moved the estimate by only {seen:e}");
    }
}

/// Holding the last sample instead of the line through the last two (the
/// run-time observer's former policy) moves the estimate far beyond the
/// tolerance on the same data (measured: 0.81 of the largest estimate,
/// the held samples kink the sixth backward difference, divided by h⁶): the
/// differential test above sees which policy each observer uses.
#[test]
fn the_missing_sample_policy_is_seen() {
    let data = bad_data(600);
    let mut generated = Known::new();
    let a = run_through_trait(&mut ByInput::Known(&mut generated), &data);
    let mut held = Vec::new();
    let mut observer = run_time_observer(true, Integrator::Exponential, "1", "1");
    let mut last = ([0.0; 4], 0.0);
    for sample in &data {
        let (mut y, mut u) = match *sample {
            Sample::Good(y, u) => (y, u),
            Sample::Dropped(u) => ([f64::NAN; 4], u),
        };
        for (v, held) in y.iter_mut().zip(&mut last.0) {
            if v.is_finite() {
                *held = *v;
            } else {
                *v = *held;
            }
        }
        if u.is_finite() {
            last.1 = u;
        } else {
            u = last.1;
        }
        observer.observe(&y, &[u]);
        held.push([observer.state()[0], observer.state()[1]]);
    }
    let seen = relative_difference(&a, &held);
    println!("holding the last sample instead: {seen:e}");
    assert!(seen > 10.0 * TOLERANCE, "holding moved the estimate by only {seen:e}");
}
