//! Latency of one full-order `step` of a generated agent against the same
//! update written with nalgebra, dense `DMatrix` and stack `SMatrix`, each in
//! three forms of eq. 5.4–5.5 (ỹ = E w first, w the window of the last samples):
//!
//! ```text
//! factored (what the generated code runs, and listing B.11's form):
//!   ε_μ = (D̃−Ã) μ̃ − ξ̃,  ε_y = ỹ − C̃ μ̃
//!   r = (D̃−Ã)ᵀ Π_w ε_μ − C̃ᵀ Π_z ε_y,  g = G̃ᵀ Π_z ε_y
//! folded (fewer, denser products):
//!   r = K μ̃ − b − H ỹ,  g = G_z ỹ − G_zC μ̃
//!   (K = (D̃−Ã)ᵀΠ_w(D̃−Ã) + C̃ᵀΠ_zC̃, b = (D̃−Ã)ᵀΠ_w ξ̃, H = C̃ᵀΠ_z, G_z = G̃ᵀΠ_z, G_zC = G_z C̃)
//! then μ̃ ← μ̃ + h (D̃ μ̃ − α_μ r),  ũ ← ũ − h α_u g
//! transition (the learning rate and Euler folded into T = I + hD̃ − hα_μK,
//! what the generated code runs for models as small as the thesis's):
//!   μ̃ ← T μ̃ + h α_μ (b + H ỹ),  ũ ← ũ − h α_u g
//! ```
//!
//! Every version uses the generated constants (the folded products are
//! formed from them in f64), so all compute the same thing, which is checked
//! before timing. `gemv` versions write into preallocated vectors and stack
//! matrices never allocate, so those comparisons are of the arithmetic, not
//! of the allocator; the operator versions allocate every product, the way
//! `DMatrix` code usually reads. Agents are warmed up past the window fill,
//! so every timed step is a full-order step; the outputs fed to them cycle
//! through a precomputed table.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

#[macro_use]
#[path = "../tests/support/models.rs"]
mod models;

table_5_1! {
    /// Thesis table 5.1: n = q = l = 1, p = 3, o = 1.
    Thesis
}

table_5_1! {
    /// `Thesis` with the perception update in the factored form.
    ThesisFactored update_form: factored,
}

four_state! {
    /// MIMO: n = 4, q = 2, l = 2, p = 5, o = 2 (the `FourState` model of tests/differential.rs).
    Mimo
}

activeinf::activeinf! {
    /// Table 5.1's plant and noise with a least-squares embedding: order 5, degree 6, over
    /// 200 samples (a dense `DIFFERENCE`, formed by a loop rather than unrolled).
    LeastSquares {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 5,
        stencil: least_squares,
        window: 200,
        degree: 6,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
}

table_5_1! {
    /// Table 5.1 over samples 10 periods apart (the stride `ThesisF32` needs).
    ThesisStride10 stride: 10,
}

table_5_1! {
    /// `ThesisStride10` in single precision (`scalar: f32`).
    ThesisF32 stride: 10, scalar: f32, output_range: { min: [-0.5], max: [3] },
}

/// The constants of one generated type as dense matrices, and the folded
/// products formed from them.
#[derive(Clone)]
struct Constants {
    n: usize,
    q: usize,
    l: usize,
    dt: f64,
    dt_alpha_mu: f64,
    dt_alpha_u: f64,
    difference: DMatrix<f64>,
    state_error_operator: DMatrix<f64>,
    output: DMatrix<f64>,
    process_precision: DMatrix<f64>,
    observation_precision: DMatrix<f64>,
    forward_model: DMatrix<f64>,
    /// ξ̃ = (D̃−Ã) μ̃_ref.
    prior: DVector<f64>,
    belief_hessian: DMatrix<f64>,
    output_gain: DMatrix<f64>,
    action_output_gain: DMatrix<f64>,
    action_belief_gain: DMatrix<f64>,
    /// b = (D̃−Ã)ᵀ Π_w ξ̃.
    prior_force: DVector<f64>,
    /// T = I + hD̃ − hα_μ K.
    transition: DMatrix<f64>,
}

fn dmatrix<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |r, c| m[r][c])
}

macro_rules! constants {
    ($t:ident, $set_point:expr) => {{
        let mut reference = DVector::zeros($t::STATES * ($t::EMBEDDING_ORDER + 1));
        reference.rows_mut(0, $t::STATES).copy_from_slice(&$set_point);
        let rates = $t::DEFAULT_LEARNING_RATES;
        let (me, c) = (dmatrix(&$t::STATE_ERROR_OPERATOR), dmatrix(&$t::OUTPUT_MATRIX));
        let (pw, pz, g) =
            (dmatrix(&$t::PROCESS_PRECISION), dmatrix(&$t::OBSERVATION_PRECISION), dmatrix(&$t::FORWARD_MODEL));
        let prior = &me * &reference;
        let belief_hessian = me.transpose() * &pw * &me + c.transpose() * &pz * &c;
        let (n, np) = ($t::STATES, me.nrows());
        let dt_alpha_mu = $t::SAMPLE_TIME * rates.perception;
        let transition = DMatrix::from_fn(np, np, |r, col| {
            let identity = if r == col { 1.0 } else { 0.0 };
            let shift = if col == r + n { $t::SAMPLE_TIME } else { 0.0 };
            identity + shift - dt_alpha_mu * belief_hessian[(r, col)]
        });
        Constants {
            n: $t::STATES,
            q: $t::OUTPUTS,
            l: $t::INPUTS,
            dt: $t::SAMPLE_TIME,
            dt_alpha_mu,
            dt_alpha_u: $t::SAMPLE_TIME * rates.action,
            difference: dmatrix(&$t::DIFFERENCE),
            belief_hessian,
            transition,
            output_gain: c.transpose() * &pz,
            action_output_gain: g.transpose() * &pz,
            action_belief_gain: g.transpose() * &pz * &c,
            prior_force: me.transpose() * &pw * &prior,
            state_error_operator: me,
            output: c,
            process_precision: pw,
            observation_precision: pz,
            forward_model: g,
            prior,
        }
    }};
}

/// Which form of the update a nalgebra version evaluates.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Form {
    Folded,
    Factored,
    Transition,
}

const FORMS: [Form; 3] = [Form::Folded, Form::Factored, Form::Transition];

/// Heap matrices with preallocated vectors (`gemv`), or with operators.
#[derive(Clone)]
struct Dense {
    form: Form,
    k: Constants,
    window: DVector<f64>,
    mu: DVector<f64>,
    u: DVector<f64>,
    y: DVector<f64>,
    eps_mu: DVector<f64>,
    eps_y: DVector<f64>,
    pi_eps_mu: DVector<f64>,
    pi_eps_y: DVector<f64>,
    r: DVector<f64>,
    g: DVector<f64>,
    next_mu: DVector<f64>,
}

impl Dense {
    fn new(k: &Constants, form: Form) -> Self {
        let (np, qp, lp, qw) =
            (k.state_error_operator.nrows(), k.output.nrows(), k.forward_model.ncols(), k.difference.ncols());
        Dense {
            form,
            k: k.clone(),
            window: DVector::zeros(qw),
            mu: DVector::zeros(np),
            u: DVector::zeros(lp),
            y: DVector::zeros(qp),
            eps_mu: DVector::zeros(np),
            eps_y: DVector::zeros(qp),
            pi_eps_mu: DVector::zeros(np),
            pi_eps_y: DVector::zeros(qp),
            r: DVector::zeros(np),
            g: DVector::zeros(lp),
            next_mu: DVector::zeros(np),
        }
    }

    fn push(&mut self, sample: &[f64]) {
        let q = self.k.q;
        let window = self.window.as_mut_slice();
        window.copy_within(q.., 0);
        let len = window.len();
        window[len - q..].copy_from_slice(sample);
    }

    /// Forward Euler of μ̃ from the gradient in `self.r`.
    fn euler(&mut self) {
        let (n, np) = (self.k.n, self.mu.len());
        for i in 0..np {
            // μ[i + n] is read before it is overwritten (i increases).
            let drift = if i + n < np { self.mu[i + n] } else { 0.0 };
            self.mu[i] += self.k.dt * drift - self.k.dt_alpha_mu * self.r[i];
        }
        self.u.axpy(-self.k.dt_alpha_u, &self.g, 1.0);
    }

    fn step(&mut self, sample: &[f64]) -> f64 {
        self.push(sample);
        let k = &self.k;
        self.y.gemv(1.0, &k.difference, &self.window, 0.0);
        match self.form {
            Form::Folded => {
                self.r.copy_from(&k.prior_force);
                self.r.gemv(1.0, &k.belief_hessian, &self.mu, -1.0);
                self.r.gemv(-1.0, &k.output_gain, &self.y, 1.0);
                self.g.gemv(1.0, &k.action_output_gain, &self.y, 0.0);
                self.g.gemv(-1.0, &k.action_belief_gain, &self.mu, 1.0);
            }
            Form::Factored => {
                self.eps_mu.copy_from(&k.prior);
                self.eps_mu.gemv(1.0, &k.state_error_operator, &self.mu, -1.0);
                self.eps_y.copy_from(&self.y);
                self.eps_y.gemv(-1.0, &k.output, &self.mu, 1.0);
                self.pi_eps_mu.gemv(1.0, &k.process_precision, &self.eps_mu, 0.0);
                self.pi_eps_y.gemv(1.0, &k.observation_precision, &self.eps_y, 0.0);
                self.r.gemv_tr(1.0, &k.state_error_operator, &self.pi_eps_mu, 0.0);
                self.r.gemv_tr(-1.0, &k.output, &self.pi_eps_y, 1.0);
                self.g.gemv_tr(1.0, &k.forward_model, &self.pi_eps_y, 0.0);
            }
            Form::Transition => {
                self.r.copy_from(&k.prior_force);
                self.r.gemv(1.0, &k.output_gain, &self.y, 1.0);
                self.next_mu.gemv(1.0, &k.transition, &self.mu, 0.0);
                self.next_mu.axpy(k.dt_alpha_mu, &self.r, 1.0);
                self.g.gemv(1.0, &k.action_output_gain, &self.y, 0.0);
                self.g.gemv(-1.0, &k.action_belief_gain, &self.mu, 1.0);
                std::mem::swap(&mut self.mu, &mut self.next_mu);
                self.u.axpy(-k.dt_alpha_u, &self.g, 1.0);
                return self.u[0];
            }
        }
        self.euler();
        self.u[0]
    }

    /// The same update written with nalgebra operators, the way it reads
    /// in the thesis: every product allocates its result.
    fn step_allocating(&mut self, sample: &[f64]) -> f64 {
        self.push(sample);
        let k = &self.k;
        let y = &k.difference * &self.window;
        let (r, g) = match self.form {
            Form::Folded => (
                &k.belief_hessian * &self.mu - &k.prior_force - &k.output_gain * &y,
                &k.action_output_gain * &y - &k.action_belief_gain * &self.mu,
            ),
            Form::Factored => {
                let pi_eps_mu = &k.process_precision * (&k.state_error_operator * &self.mu - &k.prior);
                let pi_eps_y = &k.observation_precision * (y - &k.output * &self.mu);
                (
                    k.state_error_operator.tr_mul(&pi_eps_mu) - k.output.tr_mul(&pi_eps_y),
                    k.forward_model.tr_mul(&pi_eps_y),
                )
            }
            Form::Transition => {
                let g = &k.action_output_gain * &y - &k.action_belief_gain * &self.mu;
                self.mu = &k.transition * &self.mu + k.dt_alpha_mu * (&k.prior_force + &k.output_gain * &y);
                self.u -= k.dt_alpha_u * g;
                return self.u[0];
            }
        };
        let (n, np) = (k.n, self.mu.len());
        let mut shifted = DVector::zeros(np);
        shifted.rows_mut(0, np - n).copy_from(&self.mu.rows(n, np - n));
        self.mu += k.dt * shifted - k.dt_alpha_mu * r;
        self.u -= k.dt_alpha_u * g;
        self.u[0]
    }
}

/// Stack matrices of compile-time size, operators.
#[derive(Clone)]
struct Static<
    const N: usize,
    const Q: usize,
    const L: usize,
    const NP: usize,
    const QP: usize,
    const LP: usize,
    const QW: usize,
> {
    form: Form,
    dt: f64,
    dt_alpha_mu: f64,
    dt_alpha_u: f64,
    e: SMatrix<f64, QP, QW>,
    state_error_operator: SMatrix<f64, NP, NP>,
    output: SMatrix<f64, QP, NP>,
    process_precision: SMatrix<f64, NP, NP>,
    observation_precision: SMatrix<f64, QP, QP>,
    forward_model: SMatrix<f64, QP, LP>,
    prior: SVector<f64, NP>,
    belief_hessian: SMatrix<f64, NP, NP>,
    output_gain: SMatrix<f64, NP, QP>,
    action_output_gain: SMatrix<f64, LP, QP>,
    action_belief_gain: SMatrix<f64, LP, NP>,
    prior_force: SVector<f64, NP>,
    transition: SMatrix<f64, NP, NP>,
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
    fn new(k: &Constants, form: Form) -> Self {
        assert_eq!(
            (
                k.n,
                k.q,
                k.l,
                k.state_error_operator.nrows(),
                k.output.nrows(),
                k.forward_model.ncols(),
                k.difference.ncols()
            ),
            (N, Q, L, NP, QP, LP, QW)
        );
        fn fixed<const R: usize, const C: usize>(m: &DMatrix<f64>) -> SMatrix<f64, R, C> {
            SMatrix::from_fn(|r, c| m[(r, c)])
        }
        Static {
            form,
            dt: k.dt,
            dt_alpha_mu: k.dt_alpha_mu,
            dt_alpha_u: k.dt_alpha_u,
            e: fixed(&k.difference),
            state_error_operator: fixed(&k.state_error_operator),
            output: fixed(&k.output),
            process_precision: fixed(&k.process_precision),
            observation_precision: fixed(&k.observation_precision),
            forward_model: fixed(&k.forward_model),
            prior: SVector::from_fn(|r, _| k.prior[r]),
            belief_hessian: fixed(&k.belief_hessian),
            output_gain: fixed(&k.output_gain),
            action_output_gain: fixed(&k.action_output_gain),
            action_belief_gain: fixed(&k.action_belief_gain),
            prior_force: SVector::from_fn(|r, _| k.prior_force[r]),
            transition: fixed(&k.transition),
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
        let (r, g) = match self.form {
            Form::Folded => (
                self.belief_hessian * self.mu - self.prior_force - self.output_gain * y,
                self.action_output_gain * y - self.action_belief_gain * self.mu,
            ),
            Form::Factored => {
                let pi_eps_mu = self.process_precision * (self.state_error_operator * self.mu - self.prior);
                let pi_eps_y = self.observation_precision * (y - self.output * self.mu);
                (
                    self.state_error_operator.tr_mul(&pi_eps_mu) - self.output.tr_mul(&pi_eps_y),
                    self.forward_model.tr_mul(&pi_eps_y),
                )
            }
            Form::Transition => {
                let g = self.action_output_gain * y - self.action_belief_gain * self.mu;
                self.mu = self.transition * self.mu + self.dt_alpha_mu * (self.prior_force + self.output_gain * y);
                self.u -= self.dt_alpha_u * g;
                return self.applied();
            }
        };
        let mut shifted = SVector::<f64, NP>::zeros();
        shifted.as_mut_slice()[..NP - N].copy_from_slice(&self.mu.as_slice()[N..]);
        self.mu += self.dt * shifted - self.dt_alpha_mu * r;
        self.u -= self.dt_alpha_u * g;
        self.applied()
    }

    /// The action the plant receives: the first l entries of ũ.
    fn applied(&self) -> [f64; L] {
        let mut out = [0.0; L];
        out.copy_from_slice(&self.u.as_slice()[..L]);
        out
    }
}

/// Floors for a step that takes one sample at a time, measured in the same
/// rounds as the implementations and for the target the benchmark is built
/// for (by default x86-64 with SSE2: two f64 lanes, no fused multiply-add).
///
/// The *chain* floor (models with a 4-entry belief) is the part of a step
/// that every later step waits for: the belief product μ̃ ← T μ̃ + v with T
/// dense and summed in pairs, μ̃ in memory between steps, and nothing else.
/// The *peak* is the rate of independent, SIMD-packed multiply-adds
/// (`PEAK_LANES` accumulators in registers, `PEAK_ROUNDS` rounds): a step of
/// m multiply-adds cannot take less than m / rate however well it is
/// vectorised (less for terms with a coefficient ±1, which have no
/// multiplication). With wider registers the peak loop would need more
/// accumulators to stay throughput-bound.
#[derive(Clone)]
struct Chain {
    mu: [f64; 4],
    t: [[f64; 4]; 4],
    v: [f64; 4],
}

impl Chain {
    fn new(k: &Constants) -> Self {
        assert_eq!(k.transition.nrows(), 4, "the chain floor is written for a 4-entry belief");
        Chain {
            mu: [0.0; 4],
            t: std::array::from_fn(|r| std::array::from_fn(|c| k.transition[(r, c)])),
            v: std::array::from_fn(|r| k.dt_alpha_mu * k.output_gain[(r, 0)]),
        }
    }

    fn step(&mut self, y: f64) -> f64 {
        let (m, t) = (self.mu, &self.t);
        for (r, v) in self.v.iter().enumerate() {
            self.mu[r] = ((t[r][0] * m[0] + t[r][1] * m[1]) + (t[r][2] * m[2] + t[r][3] * m[3])) + v * y;
        }
        self.mu[0]
    }
}

/// The closed loop's floor (thesis model): the whole transition-form step
/// with the difference folded into both gains, `μ̃ ← T μ̃ + hα_μ(b + H E w)`
/// and `u ← u − hα_u(G_z E w − G_zC μ̃)` for the applied action only, in
/// scalars, the window w of four samples in an array. The newest sample
/// reaches u through one multiply and one subtraction; what a step with
/// that path and nothing else costs in a closed loop.
#[derive(Clone)]
struct ClosedFloor {
    chain: Chain,
    window: [f64; 4],
    /// hα_μ (b + H E w) without the window: hα_μ b.
    force: [f64; 4],
    /// hα_μ H E (4 × 4) and hα_u G_z E, hα_u G_zC (row 0).
    belief_gain: [[f64; 4]; 4],
    action_window: [f64; 4],
    action_belief: [f64; 4],
    u: f64,
}

impl ClosedFloor {
    fn new(k: &Constants, u: f64) -> Self {
        assert_eq!(k.difference.ncols(), 4, "the closed floor is written for a 4-sample window");
        let he = &k.output_gain * &k.difference;
        let ge = &k.action_output_gain * &k.difference;
        ClosedFloor {
            chain: Chain::new(k),
            window: [0.0; 4],
            force: std::array::from_fn(|r| k.dt_alpha_mu * k.prior_force[r]),
            belief_gain: std::array::from_fn(|r| std::array::from_fn(|c| k.dt_alpha_mu * he[(r, c)])),
            action_window: std::array::from_fn(|c| k.dt_alpha_u * ge[(0, c)]),
            action_belief: std::array::from_fn(|c| k.dt_alpha_u * k.action_belief_gain[(0, c)]),
            u,
        }
    }

    fn step(&mut self, y: f64) -> f64 {
        let w = [self.window[1], self.window[2], self.window[3], y];
        self.window = w;
        let (m, t, g) = (self.chain.mu, &self.chain.t, &self.belief_gain);
        let older = self.action_window[0] * w[0] + self.action_window[1] * w[1] + self.action_window[2] * w[2];
        let belief: f64 = (0..4).map(|c| self.action_belief[c] * m[c]).sum();
        self.u = (self.u - older + belief) - self.action_window[3] * y;
        for r in 0..4 {
            let drive = (g[r][0] * w[0] + g[r][1] * w[1]) + (g[r][2] * w[2] + g[r][3] * w[3]);
            self.chain.mu[r] =
                ((t[r][0] * m[0] + t[r][1] * m[1]) + (t[r][2] * m[2] + t[r][3] * m[3])) + (self.force[r] + drive);
        }
        self.u
    }
}

const PEAK_LANES: usize = 24;
const PEAK_ROUNDS: usize = 16;
/// Multiply-adds of one [`Peak::step`].
const PEAK_MULTIPLY_ADDS: usize = PEAK_LANES * PEAK_ROUNDS;

struct Peak {
    acc: [f64; PEAK_LANES],
}

impl Peak {
    fn step(&mut self, y: f64) -> f64 {
        // |x| < 1 keeps the accumulators bounded; the lanes are independent.
        let x = 0.999 + 1e-6 * y;
        let mut acc = self.acc;
        for _ in 0..PEAK_ROUNDS {
            for a in acc.iter_mut() {
                *a = *a * x + 1e-3;
            }
        }
        self.acc = acc;
        acc[0]
    }
}

/// The plant of a closed loop, `x ← x + h (A x + B u) + d`, `y = C x`
/// (forward Euler at the agent's sample time; `d`, a small disturbance from
/// the output table, keeps the loop from settling to a fixed point). In a
/// closed loop the next sample waits for the last action, so a loop
/// iteration takes the agent's sample → action latency plus the plant's
/// action → sample latency, not the step's throughput.
#[derive(Clone)]
struct Plant<const N: usize, const Q: usize, const L: usize> {
    a: [[f64; N]; N],
    b: [[f64; L]; N],
    c: [[f64; N]; Q],
    h: f64,
    x: [f64; N],
}

impl<const N: usize, const Q: usize, const L: usize> Plant<N, Q, L> {
    fn output(&self) -> [f64; Q] {
        std::array::from_fn(|i| (0..N).map(|j| self.c[i][j] * self.x[j]).sum())
    }

    /// One sample period under the action `u`; the next output.
    fn advance(&mut self, u: &[f64; L], disturbance: f64) -> [f64; Q] {
        let x = self.x;
        for (i, next) in self.x.iter_mut().enumerate() {
            let ax: f64 = (0..N).map(|j| self.a[i][j] * x[j]).sum();
            let bu: f64 = (0..L).map(|j| self.b[i][j] * u[j]).sum();
            *next = x[i] + self.h * (ax + bu) + disturbance;
        }
        self.output()
    }
}

/// A bounded, smooth output sequence: a cycle of `LEN` samples per channel.
const LEN: usize = 1024;

fn outputs<const Q: usize>() -> Vec<[f64; Q]> {
    let phase = |k: usize| 2.0 * std::f64::consts::PI * k as f64 / LEN as f64;
    (0..LEN).map(|k| std::array::from_fn(|i| 1.0 + 0.3 * (phase(k) + i as f64).sin())).collect()
}

/// Interleaved timing, robust against other load on the machine: rounds of
/// `BLOCK` steps of each implementation in turn; per implementation the
/// fastest round (least disturbed) and the median, in ns per step.
const BLOCK: usize = 20_000;
const ROUNDS: usize = 40;

/// One step of an implementation on the next output, run in timed blocks.
/// The block loop is generic over the closure, so each implementation's
/// step is called directly (and can be inlined) inside its block; only the
/// block itself is a dynamic call.
trait Timed {
    /// One step.
    fn once(&mut self);
    /// `BLOCK` steps; nanoseconds per step.
    fn block(&mut self) -> f64;
}

impl<F: FnMut()> Timed for F {
    fn once(&mut self) {
        self()
    }

    fn block(&mut self) -> f64 {
        let start = std::time::Instant::now();
        for _ in 0..BLOCK {
            self();
        }
        start.elapsed().as_secs_f64() * 1e9 / BLOCK as f64
    }
}

/// A generated agent stepped as a local variable: each block steps a clone
/// of the warmed-up agent that nothing else can see, so the compiler may
/// keep its state in registers between steps (inputs and results still go
/// through `black_box`, by value). The other runs keep their state where
/// the closure owns it, in memory, as an agent stored in a struct is.
struct Local<'a, A, F, const Q: usize> {
    agent: A,
    /// The agent's `step`: a function item, so each block calls it directly.
    step: F,
    ys: &'a [[f64; Q]],
}

impl<A: Clone, F: Fn(&mut A, [f64; Q]) -> [f64; L], const Q: usize, const L: usize> Timed for Local<'_, A, F, Q> {
    fn once(&mut self) {
        black_box((self.step)(&mut self.agent, black_box(self.ys[0])));
    }

    fn block(&mut self) -> f64 {
        let mut agent = self.agent.clone();
        let start = std::time::Instant::now();
        for i in 0..BLOCK {
            black_box((self.step)(&mut agent, black_box(self.ys[i % LEN])));
        }
        start.elapsed().as_secs_f64() * 1e9 / BLOCK as f64
    }
}

/// One timed implementation: its label and its steps.
type Run<'a> = (String, Box<dyn Timed + 'a>);

/// Times `runs` interleaved and prints them; returns each one's fastest round.
fn interleaved(name: &str, runs: &mut [Run<'_>]) -> Vec<f64> {
    let mut times = vec![[0.0f64; ROUNDS]; runs.len()];
    for round in 0..ROUNDS {
        for ((_, run), series) in runs.iter_mut().zip(times.iter_mut()) {
            series[round] = run.block();
        }
    }
    let stats: Vec<(f64, f64)> = times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            (t[0], t[ROUNDS / 2])
        })
        .collect();
    for ((label, _), (fastest, median)) in runs.iter().zip(&stats) {
        eprintln!(
            "{name}: {label:30} fastest round {fastest:7.2} ns/step, median {median:7.2} ns/step, \
             fastest ratio to generated {:5.2}",
            fastest / stats[0].0
        );
    }
    stats.into_iter().map(|(fastest, _)| fastest).collect()
}

/// Prepares the generated agent and the nine nalgebra versions on the same
/// outputs, checks that they agree, then times them interleaved and with
/// criterion.
macro_rules! compare {
    ($c:expr, $t:ident $(/ $other:ident)?, $label:literal, $set_point:expr, $n:literal, $q:literal, $l:literal $(, $chain:ident)?) => {{
        let ys = outputs::<$q>();
        let constants = constants!($t, $set_point);
        type Stack = Static<
            $n,
            $q,
            $l,
            { $n * ($t::EMBEDDING_ORDER + 1) },
            { $q * ($t::EMBEDDING_ORDER + 1) },
            { $l * ($t::EMBEDDING_ORDER + 1) },
            { $q * $t::WINDOW_LEN },
        >;
        // On the heap, where an agent held by a long-lived owner usually is. In this stack
        // frame the MIMO step measured 1.45× slower in the same build (227 against 157 ns),
        // an effect of where the frame put it: on the heap, at any 8-byte offset of a
        // 4 KiB page, it ran 150–157 ns.
        let mut agent = Box::new($t::new($set_point));
        $(let mut other = Box::new($other::new($set_point));)?
        let mut dense = FORMS.map(|f| Dense::new(&constants, f));
        let mut allocating = FORMS.map(|f| Dense::new(&constants, f));
        let mut stack = FORMS.map(|f| Stack::new(&constants, f));
        // The nalgebra versions run at full order from the first sample on,
        // so their states are copied over once the windows are full (and the
        // generated agent runs at full order); from then on all must agree.
        for y in ys.iter().take($t::WINDOW_LEN) {
            agent.step(*y);
            $($other::step(&mut other, *y);)?
            dense.iter_mut().chain(allocating.iter_mut()).for_each(|d| {
                d.push(y);
            });
            stack.iter_mut().for_each(|s| {
                s.step(y);
            });
        }
        assert_eq!(agent.active_order(), $t::EMBEDDING_ORDER);
        for d in dense.iter_mut().chain(allocating.iter_mut()) {
            d.mu.copy_from_slice(agent.belief());
            d.u.copy_from_slice(agent.generalised_action());
        }
        for s in stack.iter_mut() {
            s.mu.copy_from_slice(agent.belief());
            s.u.copy_from_slice(agent.generalised_action());
        }
        let scale = |v: f64| v.abs().max(1e-3);
        for y in ys.iter().cycle().skip($t::WINDOW_LEN).take(3 * LEN) {
            let a = agent.step(*y)[0];
            $(
                let b = $other::step(&mut other, *y)[0];
                assert!((a - b).abs() <= 1e-9 * scale(a), "the two forms disagree: {a} vs {b}");
            )?
            let others = dense.iter_mut().map(|d| d.step(y)).chain(allocating.iter_mut().map(|d| d.step_allocating(y)));
            let others: Vec<f64> = others.chain(stack.iter_mut().map(|s| s.step(y)[0])).collect();
            for b in &others {
                assert!((a - b).abs() <= 1e-9 * scale(a), "implementations disagree: {a} vs {others:?}");
            }
            let beliefs = dense.iter().chain(allocating.iter()).map(|d| d.mu.as_slice()).chain(stack.iter().map(|s| s.mu.as_slice()));
            for belief in beliefs {
                for (g, b) in agent.belief().iter().zip(belief) {
                    assert!((g - b).abs() <= 1e-9 * scale(*g), "beliefs disagree: {:?} vs {belief:?}", agent.belief());
                }
            }
        }
        eprintln!("{}: MULTIPLY_ADDS = {}", $label, $t::MULTIPLY_ADDS);
        let (closed_stack, closed_dense) = (stack.clone(), dense.clone());
        let [dense_folded, dense_factored, dense_transition] = &mut dense;
        let [allocating_folded, allocating_factored, allocating_transition] = &mut allocating;
        let [stack_folded, stack_factored, stack_transition] = &mut stack;
        let mut runs: Vec<Run> = Vec::new();
        macro_rules! run {
            ($name:expr, $call:expr) => {{
                let mut i = 0;
                let ys = &ys;
                runs.push((
                    $name.to_string(),
                    Box::new(move || {
                        i = (i + 1) % LEN;
                        black_box($call(black_box(&ys[i])));
                    }),
                ));
            }};
        }
        let local_agent = (*agent).clone();
        let closed_agent = (*agent).clone();
        $(let closed_other: $other = (*other).clone();)?
        $(let local_other: $other = (*other).clone();)?
        run!(format!("generated ({})", $t::UPDATE_FORM), |y: &[f64; $q]| agent.step(*y));
        $(run!(format!("generated ({})", $other::UPDATE_FORM), |y: &[f64; $q]| $other::step(&mut other, *y));)?
        runs.push((
            format!("generated ({}), local", $t::UPDATE_FORM),
            Box::new(Local { agent: local_agent, step: $t::step, ys: &ys }),
        ));
        $(runs.push((
            format!("generated ({}), local", $other::UPDATE_FORM),
            Box::new(Local { agent: local_other, step: $other::step, ys: &ys }),
        ));)?
        run!("DMatrix gemv, folded", |y: &[f64; $q]| dense_folded.step(y));
        run!("DMatrix gemv, factored", |y: &[f64; $q]| dense_factored.step(y));
        run!("DMatrix gemv, transition", |y: &[f64; $q]| dense_transition.step(y));
        run!("DMatrix operators, folded", |y: &[f64; $q]| allocating_folded.step_allocating(y));
        run!("DMatrix operators, factored", |y: &[f64; $q]| allocating_factored.step_allocating(y));
        run!("DMatrix operators, transition", |y: &[f64; $q]| allocating_transition.step_allocating(y));
        run!("SMatrix, folded", |y: &[f64; $q]| stack_folded.step(y));
        run!("SMatrix, factored", |y: &[f64; $q]| stack_factored.step(y));
        run!("SMatrix, transition", |y: &[f64; $q]| stack_transition.step(y));
        $(
            let mut $chain = Chain::new(&constants);
            run!("floor: chain (T μ̃ + v only)", |y: &[f64; $q]| $chain.step(y[0]));
        )?
        let mut peak = Peak { acc: [1.0; PEAK_LANES] };
        run!("floor: peak (384 multiply-adds)", |y: &[f64; $q]| peak.step(y[0]));
        let fastest = interleaved($label, &mut runs);
        let rate = PEAK_MULTIPLY_ADDS as f64 / fastest[fastest.len() - 1];
        eprintln!(
            "{}: peak {rate:.2} multiply-adds/ns: {} multiply-adds take at least {:.2} ns",
            $label,
            $t::MULTIPLY_ADDS,
            $t::MULTIPLY_ADDS as f64 / rate,
        );
        let mut group = $c.benchmark_group(concat!("step/", $label));
        for (name, run) in runs.iter_mut().filter(|(name, _)| !name.starts_with("floor") && !name.ends_with("local")) {
            group.bench_function(BenchmarkId::from_parameter(&*name), |b| b.iter(|| run.once()));
        }
        group.finish();
        drop(runs);

        // The closed loop: each implementation drives its own copy of the
        // plant, started where the agent's belief puts it.
        let plant = Plant::<$n, $q, $l> { a: $t::A, b: $t::B, c: $t::C, h: $t::SAMPLE_TIME, x: std::array::from_fn(|i| closed_agent.belief()[i]) };
        let disturbances: Vec<f64> = ys.iter().map(|y| 1e-4 * (y[0] - 1.0)).collect();
        let mut closed: Vec<Run> = Vec::new();
        macro_rules! closed {
            ($name:expr, $controller:expr, $act:expr) => {{
                let (mut controller, mut plant, mut i) = ($controller, plant.clone(), 0);
                let mut y = plant.output();
                let disturbances = &disturbances;
                // Every loop must stay bounded: a diverging one would time the fault path.
                for k in 0..BLOCK {
                    let u: [f64; $l] = $act(&mut controller, y);
                    y = plant.advance(&u, disturbances[k % LEN]);
                }
                assert!(y.iter().all(|v| v.abs() < 1e3), "{}: the closed loop diverged: {y:?}", $name);
                closed.push((
                    $name.to_string(),
                    Box::new(move || {
                        i = (i + 1) % LEN;
                        let u: [f64; $l] = $act(&mut controller, black_box(y));
                        y = plant.advance(&u, disturbances[i]);
                    }),
                ));
            }};
        }
        closed!(format!("generated ({})", $t::UPDATE_FORM), closed_agent.clone(), |a: &mut $t, y| a.step(y));
        $(closed!(format!("generated ({})", $other::UPDATE_FORM), closed_other, |a: &mut $other, y| a.step(y));)?
        let [closed_dense_folded, _, closed_dense_transition] = closed_dense;
        let [closed_stack_folded, _, closed_stack_transition] = closed_stack;
        let dense_act = |d: &mut Dense, y: [f64; $q]| {
            d.step(&y);
            std::array::from_fn(|i| d.u[i])
        };
        closed!("DMatrix gemv, folded", closed_dense_folded, dense_act);
        closed!("DMatrix gemv, transition", closed_dense_transition, dense_act);
        closed!("SMatrix, folded", closed_stack_folded, |s: &mut Stack, y| s.step(&y));
        closed!("SMatrix, transition", closed_stack_transition, |s: &mut Stack, y| s.step(&y));
        $(
            // Only for the model with the chain floor (a 4-entry belief).
            #[allow(unused_variables)]
            let $chain = ();
            let mut floor = ClosedFloor::new(&constants, closed_agent.generalised_action()[0]);
            floor.chain.mu.copy_from_slice(&closed_agent.belief()[..4]);
            // The agent's last samples: the agreement loop above ended on ys[0..WINDOW_LEN].
            floor.window = std::array::from_fn(|j| ys[j][0]);
            // The folded floor computes the generated agent's u (to rounding).
            let (mut check_agent, mut check_floor) = (closed_agent.clone(), floor.clone());
            for y in ys.iter().cycle().skip($t::WINDOW_LEN).take(LEN) {
                let (a, b) = (check_agent.step(*y)[0], check_floor.step(y[0]));
                assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-3), "the closed floor disagrees: {a} vs {b}");
            }
            closed!("floor: folded action (u ← c − k y)", floor, |f: &mut ClosedFloor, y: [f64; $q]| [f.step(y[0]); $l]);
        )?
        closed!("plant alone (u = 0)", (), |_: &mut (), _| [0.0; $l]);
        interleaved(concat!($label, ", closed loop"), &mut closed);
    }};
}

fn step(c: &mut Criterion) {
    compare!(c, Thesis / ThesisFactored, "thesis n=q=l=1 p=3 o=1", [2.0], 1, 1, 1, chain);
    compare!(c, Mimo, "mimo n=4 q=2 l=2 p=5 o=2", [0.5, -0.5, 1.0, 0.0], 4, 2, 2);
}

/// One full-order step of table 5.1 (stride 10) in f64 and in f32
/// (`scalar: f32`), on the same outputs; on this host both are hardware
/// floating point, so this measures the f32 code, not a soft-float saving.
fn single_precision(c: &mut Criterion) {
    const LEN: usize = 1024;
    let ys: Vec<f64> =
        (0..LEN).map(|k| 2.0 - 2.0 * (-(k as f64) * 1e-3).exp() + 0.01 * (k as f64 * 0.7).sin()).collect();
    let mut double = ThesisStride10::new([2.0]);
    let mut single = ThesisF32::new([2.0]);
    for &y in ys.iter().take(ThesisStride10::WINDOW_LEN) {
        double.step([y]);
        single.step([y as f32]);
    }
    assert_eq!(single.active_order(), ThesisF32::EMBEDDING_ORDER);
    let ys_f32: Vec<f32> = ys.iter().map(|&y| y as f32).collect();
    let mut group = c.benchmark_group("step/single precision, thesis p=3 stride 10");
    let mut i = 0;
    group.bench_function("f64", |b| {
        b.iter(|| {
            i = (i + 1) % LEN;
            black_box(double.step([black_box(ys[i])]))
        })
    });
    let mut i = 0;
    group.bench_function("f32", |b| {
        b.iter(|| {
            i = (i + 1) % LEN;
            black_box(single.step([black_box(ys_f32[i])]))
        })
    });
    group.finish();
}

acc2020! {
    /// The ACC 2020 benchmark's observer with the input known (exact flow).
    ObserverKnown { input: known, }
}

acc2020! {
    /// The same with the input unknown, under the prior N(0.5, 54.6²).
    ObserverUnknown { input: unknown, input_prior: { mean: [0.5], sigma: [54.6] }, }
}

/// One sample of the generated observers (`role: observer`) of the ACC 2020
/// benchmark, once their windows are full.
fn observers(c: &mut Criterion) {
    const LEN: usize = 1024;
    let ys: Vec<[f64; 4]> =
        (0..LEN).map(|k| std::array::from_fn(|i| 0.1 * (k as f64 * 0.05 + i as f64).sin())).collect();
    let us: Vec<[f64; 1]> = (0..LEN).map(|k| [0.5 * (k as f64 * 0.02).cos()]).collect();
    let (mut known, mut unknown) = (ObserverKnown::new(), ObserverUnknown::new());
    for k in 0..64 {
        known.observe(ys[k], us[k]);
        unknown.observe(ys[k]);
    }
    let mut group = c.benchmark_group("observe/ACC 2020 p=6, 4 outputs");
    let mut i = 0;
    group.bench_function("known input", |b| {
        b.iter(|| {
            i = (i + 1) % LEN;
            black_box(known.observe(black_box(ys[i]), black_box(us[i])))
        })
    });
    let mut i = 0;
    group.bench_function("unknown input", |b| {
        b.iter(|| {
            i = (i + 1) % LEN;
            black_box(unknown.observe(black_box(ys[i])))
        })
    });
    group.finish();
}

/// One full-order step of a least-squares agent (window 200), whose ỹ is a
/// loop over its dense `DIFFERENCE` (`runtime::generated::differentiate_dense`),
/// and the run-time agent's form of the same product, a 6 × 200 sparse table
/// (`SparseMatrix::mul_into`).
fn least_squares(c: &mut Criterion) {
    const LEN: usize = 1024;
    let ys: Vec<f64> = (0..LEN).map(|k| 1.0 + 0.3 * (k as f64 * 0.006).sin()).collect();
    let mut agent = LeastSquares::new([1.0]);
    for &y in ys.iter().take(LeastSquares::WINDOW_LEN) {
        agent.step([y]);
    }
    assert_eq!(agent.active_order(), LeastSquares::EMBEDDING_ORDER);
    let mut group = c.benchmark_group("step/least squares p=5 degree 6 window 200");
    let mut i = 0;
    group.bench_function("generated step", |b| {
        b.iter(|| {
            i = (i + 1) % LEN;
            black_box(agent.step([black_box(ys[i])]))
        })
    });
    let difference = &LeastSquares::DIFFERENCE;
    let (mut row_starts, mut columns, mut values) = (vec![0u32], Vec::new(), Vec::new());
    for row in difference {
        for (c, &v) in row.iter().enumerate().filter(|(_, v)| **v != 0.0) {
            columns.push(c as u32);
            values.push(v);
        }
        row_starts.push(columns.len() as u32);
    }
    let table = activeinf::runtime::sparse::SparseMatrix {
        rows: difference.len(),
        cols: LeastSquares::WINDOW_LEN,
        row_starts: &row_starts,
        columns: &columns,
        values: &values,
    };
    let window: Vec<f64> = ys[..LeastSquares::WINDOW_LEN].to_vec();
    let mut out = [0.0; 6];
    group.bench_function("run-time table product", |b| {
        b.iter(|| {
            table.mul_into(black_box(&window), &mut out);
            black_box(out)
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = step, single_precision, least_squares, observers
}
criterion_main!(benches);
