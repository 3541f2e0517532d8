//! Closed-loop stability of the on-line scenario (`gp = 0`) once the window
//! has filled: the exact transition matrix of one noise-free sample period
//! and its eigenvalues.
//!
//! The loop state at sample k is `z_k = [x_k, s_k, μ̃_k, ũ_k]`, where `s_k`
//! are the `W − 1` past output samples the stencil still needs (oldest
//! first). One period of listing B.9 without noise is
//!
//! ```text
//! y_k     = C x_k + D u_k            ỹ_k = E [s_k; y_k]
//! x_{k+1} = x_k + h (A x_k + B u_k)  s_{k+1} = [s_k without its oldest; y_k]
//! μ̃_{k+1} = μ̃_k + h (D̃ μ̃_k − α_μ (K μ̃_k − b − H ỹ_k))
//! ũ_{k+1} = ũ_k − h α_u (G_y ỹ_k − G_μ μ̃_k)
//! ```
//!
//! which is affine in `z_k`; its linear part `M` (exact, from the same
//! rationals the agent is built from) decides stability: the loop converges
//! iff every eigenvalue of `M` lies inside the unit circle, apart from the
//! modes of ũ's orders above zero, which nothing reads back (they are exact
//! eigenvalues 1 and are reported separately as marginal). `M` is affine in
//! the learning rates; [`RateSplit`] splits it by them, exactly, so that a
//! sweep over the rates derives the agent three times, not once per point.
//!
//! With the agent's `integrator: exponential` the rows of (μ̃, ũ) are
//! `[I 0] + Ψ F` instead of `[I 0] + h F`, and with the zero-order-hold
//! plant the rows of x are `[I + ΓA … ΓB]` ([`transition_of_loop`]); Ψ and Γ
//! are the f64 matrices the agent and the plant use, taken exactly, and M
//! is then no longer affine in the rates (no split).

use std::vec::Vec;

use nalgebra::{Complex, DMatrix, DVector};
use num_traits::{One, Signed, Zero};

use crate::runtime_agent::AgentConfig;
pub use crate::simulation::ActionDelivery;
use activeinf_exact::agent_model::FlowGenerator;
use activeinf_exact::orders::derive_order;
use activeinf_exact::spec::{Integrator, PlantIntegration};
use activeinf_exact::{to_f64, Matrix, Rational};
use activeinf_runtime::agent::LearningRates;
use activeinf_runtime::exponential::{flow_integral_into, flow_of_parts_into, flow_scratch_len};

/// A block of the loop state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Block {
    /// `"x"`, `"window"`, `"mu"` or `"u"`.
    pub name: &'static str,
    /// First index in the state vector.
    pub start: usize,
    /// Number of entries.
    pub len: usize,
}

/// The loop's exact transition matrix and the layout of its state.
#[derive(Debug, Clone)]
pub struct Transition {
    /// `M`, exact.
    pub matrix: Matrix,
    /// Blocks of the state, in order.
    pub blocks: Vec<Block>,
    /// Indices of state entries that nothing reads (ũ orders above zero):
    /// each is an exact eigenvalue 1.
    pub unread: Vec<usize>,
}

/// One eigenvalue and where its eigenvector lives.
#[derive(Debug, Clone)]
pub struct Mode {
    /// The eigenvalue.
    pub eigenvalue: Complex<f64>,
    /// Its magnitude.
    pub magnitude: f64,
    /// Share of the eigenvector's squared norm per block, in block order.
    pub weights: Vec<(&'static str, f64)>,
}

/// The result of [`analyse`].
#[derive(Debug, Clone)]
pub struct Stability {
    /// Largest eigenvalue magnitude, excluding the unread ũ orders.
    pub spectral_radius: f64,
    /// True if `spectral_radius < 1`.
    pub stable: bool,
    /// Modes with `|λ| ≥ 1`, largest first.
    pub unstable_modes: Vec<Mode>,
    /// Number of exact marginal modes (ũ orders above zero that never reach
    /// the plant).
    pub marginal_unread: usize,
    /// Size of the loop state.
    pub dimension: usize,
}

/// Why the analysis could not run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AnalysisError {
    /// The zero-order-hold plant was asked for an action delivery other
    /// than the held ũ⁽⁰⁾.
    #[error(
        "the zero-order-hold plant holds ũ⁽⁰⁾ over the sample; action delivery `{}` needs the Euler plant",
        .0.name()
    )]
    DeliveryNeedsEuler(ActionDelivery),
    /// A matrix the exact derivation inverts is singular.
    #[error("a matrix of the model is singular: A with the steady-state forward model, or a covariance with a zero σ")]
    Singular,
    /// The bounded QR iteration for the eigenvalues did not converge.
    #[error("the eigenvalue iteration did not converge")]
    NoConvergence,
}

/// Builds the exact transition matrix for `config` with learning rates
/// given exactly, the plant holding `ũ⁽⁰⁾` over each period.
pub fn transition(config: &AgentConfig, perception: &Rational, action: &Rational) -> Result<Transition, AnalysisError> {
    transition_with_delivery(config, perception, action, ActionDelivery::ZeroOrder)
}

/// [`transition`] with the generalised action delivered as `delivery` says.
pub fn transition_with_delivery(
    config: &AgentConfig,
    perception: &Rational,
    action: &Rational,
    delivery: ActionDelivery,
) -> Result<Transition, AnalysisError> {
    transition_of_loop(config, perception, action, delivery, PlantIntegration::Euler)
}

/// [`transition_with_delivery`] with the plant advanced as `plant` says.
///
/// With the agent's `Integrator::Exponential` (in `config`) the rows of
/// (μ̃, ũ) are `[I 0] + Ψ F` instead of `[I 0] + h F`, where `h F` are the
/// forward-Euler rows' increments (the rates of change `J z + c` as rows
/// over the loop state) and `Ψ = ∫₀ʰ e^{Jτ} dτ` is the agent's own f64
/// matrix (the runtime's `exponential` module, from the rounded
/// [`FlowGenerator`] at the rates rounded to f64), taken exactly. With
/// [`PlantIntegration::Zoh`] the plant's rows are `[e^{Ah} … ΓB]` with
/// `Γ = ∫₀ʰ e^{Aτ} dτ` from the same routine and `e^{Ah} = I + ΓA`, taken
/// exactly; it holds ũ⁽⁰⁾ only, so it refuses the Taylor delivery. Either
/// makes `M` depend on the rates other than affinely and on those f64
/// roundings: the matrix is exact given them.
pub fn transition_of_loop(
    config: &AgentConfig,
    perception: &Rational,
    action: &Rational,
    delivery: ActionDelivery,
    plant: PlantIntegration,
) -> Result<Transition, AnalysisError> {
    if plant == PlantIntegration::Zoh && delivery != ActionDelivery::ZeroOrder {
        return Err(AnalysisError::DeliveryNeedsEuler(delivery));
    }
    let model = &config.model;
    let (n, q, l, p) = (model.states(), model.outputs(), model.inputs(), model.order);
    let full = derive_order(model, &config.embedding, &config.sample_time, p).map_err(|_| AnalysisError::Singular)?;
    let f = full.fold(model);
    let h = &config.sample_time;
    let w = full.stencil.window_len();
    let (np, lp, past) = (n * (p + 1), l * (p + 1), q * (w - 1));
    let (ix, is, imu, iu) = (0, n, n + past, n + past + np);
    let dim = iu + lp;
    let mut m = Matrix::zeros(dim, dim);

    // y_k = C x_k + D u_k^(0), as rows over the state.
    let mut y_rows = Matrix::zeros(q, dim);
    y_rows.set_block(0, ix, &model.c);
    if let Some(d) = &model.d {
        y_rows.set_block(0, iu, d);
    }
    // ỹ_k = E_past s_k + E_new y_k.
    let e = &full.difference;
    let e_past = e.block(0, 0, e.rows(), past);
    let e_new = e.block(0, past, e.rows(), q);
    let mut ytilde = e_new.mul(&y_rows);
    for r in 0..e.rows() {
        for c in 0..past {
            ytilde[(r, is + c)] += &e_past[(r, c)];
        }
    }

    // x_{k+1} = (I + hA) x_k + h B u_k^(0), or e^{Ah} x_k + Γ B u_k^(0) with Γ = ∫₀ʰ e^{Aτ} dτ
    match plant {
        PlantIntegration::Euler => {
            m.set_block(ix, ix, &Matrix::identity(n).add(&model.a.scale(h)));
            m.set_block(ix, iu, &model.b.scale(h));
        }
        PlantIntegration::Zoh => {
            let gamma = exact_of(&flow_integral_of(&model.a, to_f64(h)), n);
            m.set_block(ix, ix, &Matrix::identity(n).add(&gamma.mul(&model.a)));
            m.set_block(ix, iu, &gamma.mul(&model.b));
        }
    }
    // The higher orders of ũ reach the plant with their period weights.
    for (k, weight) in delivery.period_weights(p, h).iter().enumerate().skip(1) {
        if !weight.is_zero() {
            m.set_block(ix, iu + k * l, &model.b.scale(&(h * weight)));
        }
    }
    // Window shift.
    for c in 0..past.saturating_sub(q) {
        m[(is + c, is + c + q)] = Rational::one();
    }
    if past > 0 {
        m.set_block(is + past - q, 0, &y_rows);
    }
    // μ̃_{k+1} = (I + h D̃ − h α_μ K) μ̃ + h α_μ H ỹ
    let h_mu = h * perception;
    let h_u = h * action;
    let mu_block = Matrix::identity(np).add(&f.factors.shift.scale(h)).sub(&f.belief_hessian.scale(&h_mu));
    m.set_block(imu, imu, &mu_block);
    add_rows(&mut m, imu, &f.output_gain.scale(&h_mu).mul(&ytilde));
    // ũ_{k+1} = ũ − h α_u G_y ỹ + h α_u G_μ μ̃
    for i in 0..lp {
        m[(iu + i, iu + i)] += Rational::one();
    }
    add_rows(&mut m, iu, &f.action_output_gain.scale(&-h_u.clone()).mul(&ytilde));
    let g_mu = f.action_belief_gain.scale(&h_u);
    for r in 0..lp {
        for c in 0..np {
            m[(iu + r, imu + c)] += &g_mu[(r, c)];
        }
    }

    if config.integrator == Integrator::Exponential {
        // [I 0] + Ψ F with h F = (Euler rows) − [I 0].
        let psi = exponential_flow(&f, n, l, p, perception, action, h);
        let mut increments = m.block(imu, 0, np + lp, dim);
        for i in 0..np + lp {
            increments[(i, imu + i)] -= Rational::one();
        }
        let mut rows = psi.mul(&increments.scale(&(Rational::one() / h)));
        for i in 0..np + lp {
            rows[(i, imu + i)] += Rational::one();
        }
        m.set_block(imu, 0, &rows);
    }

    let unread = (iu + l..dim)
        .filter(|&j| (0..dim).all(|i| if i == j { m[(i, j)].is_one() } else { m[(i, j)].is_zero() }))
        .collect();
    let blocks = std::vec![
        Block { name: "x", start: ix, len: n },
        Block { name: "window", start: is, len: past },
        Block { name: "mu", start: imu, len: np },
        Block { name: "u", start: iu, len: lp },
    ];
    Ok(Transition { matrix: m, blocks, unread })
}

/// The transition matrix of an agent split by its learning rates:
/// `M(α_μ, α_u) = M₀ + α_μ M_μ + α_u M_u`, exactly.
///
/// One period of the loop is affine in α_μ (the belief update,
/// `h α_μ (H ỹ − K μ̃)`) and in α_u (the action update,
/// `h α_u (G_μ μ̃ − G_y ỹ)`), with no product of the two, so
/// `M(α_μ, α_u) = M(0,0) + α_μ (M(1,0) − M(0,0)) + α_u (M(0,1) − M(0,0))`
/// in rationals: [`RateSplit::at`] gives the matrix
/// [`transition_with_delivery`] would build at those rates, for three
/// derivations in all instead of one per pair of rates.
#[derive(Debug, Clone)]
pub struct RateSplit {
    base: Transition,
    perception: Matrix,
    action: Matrix,
}

impl RateSplit {
    /// The split of `config`'s transition matrix (its own rates are not
    /// used) with the plant advanced as `plant` says, or `None` if the
    /// matrix is not affine in the rates (the exponential update's Ψ is
    /// not) or the unread ũ orders change with the rates (they do not: this
    /// is a guard).
    pub fn new(
        config: &AgentConfig,
        delivery: ActionDelivery,
        plant: PlantIntegration,
    ) -> Result<Option<RateSplit>, AnalysisError> {
        // The exponential update's Ψ is not affine in the rates.
        if config.integrator == Integrator::Exponential {
            return Ok(None);
        }
        let corner = |perception: u8, action: u8| {
            let rate = |r: u8| Rational::from_integer(r.into());
            transition_of_loop(config, &rate(perception), &rate(action), delivery, plant)
        };
        // The three derivations are independent; the two extra ones run on
        // threads of their own.
        let (base, mu, u) = std::thread::scope(|scope| {
            let mu = scope.spawn(|| corner(1, 0));
            let u = scope.spawn(|| corner(0, 1));
            let join = |handle: std::thread::ScopedJoinHandle<'_, _>| {
                handle.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            };
            (corner(0, 0), join(mu), join(u))
        });
        let (base, mu, u) = (base?, mu?, u?);
        if base.unread != mu.unread || base.unread != u.unread {
            return Ok(None);
        }
        let perception = mu.matrix.sub(&base.matrix);
        let action = u.matrix.sub(&base.matrix);
        Ok(Some(RateSplit { base, perception, action }))
    }

    /// The exact transition matrix at the learning rates `(a_mu, a_u)`.
    ///
    /// Each entry is summed as a fraction left unreduced: its value is
    /// exact, and reducing it (a gcd of large integers per entry) would cost
    /// more than the rest of an analysis, which only rounds each entry to
    /// the nearest `f64` (correctly, reduced or not).
    pub fn at(&self, a_mu: &Rational, a_u: &Rational) -> Transition {
        let base = &self.base.matrix;
        let matrix = Matrix::from_fn(base.rows(), base.cols(), |i, j| {
            let entry = &base[(i, j)];
            let (mut numer, mut denom) = (entry.numer().clone(), entry.denom().clone());
            let mut changed = false;
            // α_μ reaches only μ̃'s rows and α_u only ũ's: skip the zeros.
            for (part, rate) in [(&self.perception, a_mu), (&self.action, a_u)] {
                let v = &part[(i, j)];
                if v.is_zero() || rate.is_zero() {
                    continue;
                }
                let (n, d) = (v.numer() * rate.numer(), v.denom() * rate.denom());
                numer = &numer * &d + &n * &denom;
                denom *= d;
                changed = true;
            }
            if changed {
                Rational::new_raw(numer, denom)
            } else {
                entry.clone()
            }
        });
        Transition { matrix, blocks: self.base.blocks.clone(), unread: self.base.unread.clone() }
    }
}

/// `Ψ = ∫₀ʰ e^{Jτ} dτ` of one order (folded as `f`) as the agent forms it in
/// f64, taken exactly.
fn exponential_flow(
    f: &activeinf_exact::agent_model::FoldedAgent,
    n: usize,
    l: usize,
    p: usize,
    perception: &Rational,
    action: &Rational,
    h: &Rational,
) -> Matrix {
    let g = FlowGenerator::new(f, n, l, p);
    let size = (n + l) * (p + 1);
    let rounded = |m: &Matrix| m.row_iter().flat_map(|row| row.iter().map(to_f64)).collect::<Vec<f64>>();
    let (base, mu, u) = (rounded(&g.base), rounded(&g.perception), rounded(&g.action));
    let rates = LearningRates { perception: to_f64(perception), action: to_f64(action) };
    let mut psi = std::vec![0.0; size * size];
    let mut scratch = std::vec![0.0; size * size + flow_scratch_len(size)];
    flow_of_parts_into([&base, &mu, &u], size, rates, to_f64(h), &mut psi, &mut scratch);
    exact_of(&psi, size)
}

/// `∫₀ʰ e^{Aτ} dτ` in f64 for the exact `a`, row-major: the zero-order
/// hold's input matrix factor (and `e^{Ah} = I + ΓA`).
pub fn flow_integral_of(a: &Matrix, h: f64) -> Vec<f64> {
    let n = a.rows();
    let a: Vec<f64> = a.row_iter().flat_map(|row| row.iter().map(to_f64)).collect();
    let mut gamma = std::vec![0.0; n * n];
    let mut scratch = std::vec![0.0; flow_scratch_len(n)];
    flow_integral_into(&a, n, h, &mut gamma, &mut scratch);
    gamma
}

/// A row-major f64 matrix, exactly (a NaN or infinity becomes zero, which
/// [`analyse`] never sees: the routines give NaN only for non-finite input).
fn exact_of(values: &[f64], n: usize) -> Matrix {
    Matrix::from_fn(n, values.len() / n.max(1), |r, c| {
        Rational::from_float(values[r * n + c]).unwrap_or_else(Rational::zero)
    })
}

/// `m[start.., ..] += rows`.
fn add_rows(m: &mut Matrix, start: usize, rows: &Matrix) {
    for r in 0..rows.rows() {
        for c in 0..rows.cols() {
            if !rows[(r, c)].is_zero() {
                m[(start + r, c)] += &rows[(r, c)];
            }
        }
    }
}

/// `D⁻¹ M D` with `D` a diagonal of powers of two that makes each row and
/// column of similar size (Parlett and Reinsch's balancing, as LAPACK's
/// `gebal` without permutations). Scaling by powers of two is exact, so the
/// eigenvalues are exactly those of `M`.
fn balanced(m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut b = m.clone();
    let n = b.nrows();
    loop {
        let mut converged = true;
        for i in 0..n {
            let column: f64 = (0..n).filter(|&j| j != i).map(|j| b[(j, i)].abs()).sum();
            let row: f64 = (0..n).filter(|&j| j != i).map(|j| b[(i, j)].abs()).sum();
            if column == 0.0 || row == 0.0 {
                continue;
            }
            // After the loops c = column·f², so (c + row)/f is the new
            // column plus row norm when column i is scaled by f and row i by 1/f.
            let (mut f, mut c) = (1.0, column);
            while c < row / 2.0 {
                f *= 2.0;
                c *= 4.0;
            }
            while c > row * 2.0 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + row) / f < 0.95 * (column + row) {
                converged = false;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
        if converged {
            return b;
        }
    }
}

/// Eigenvalues of the transition matrix (f64), with the unread ũ orders
/// taken out exactly first.
pub fn analyse(t: &Transition) -> Result<Stability, AnalysisError> {
    let (keep, reduced, eigenvalues) = eigenvalues(t)?;
    let spectral_radius = largest_magnitude(&eigenvalues);
    let mut unstable: Vec<Mode> = eigenvalues
        .iter()
        .filter(|z| z.norm() >= 1.0)
        .map(|&z| Mode { eigenvalue: z, magnitude: z.norm(), weights: block_weights(&reduced, z, &keep, &t.blocks) })
        .collect();
    unstable.sort_by(|a, b| b.magnitude.total_cmp(&a.magnitude));
    Ok(Stability {
        spectral_radius,
        stable: spectral_radius < 1.0,
        unstable_modes: unstable,
        marginal_unread: t.unread.len(),
        dimension: t.matrix.rows(),
    })
}

/// The spectral radius of the transition matrix: [`analyse`]'s, without
/// locating the unstable modes (an inverse iteration per unstable
/// eigenvalue, which costs more than the eigenvalues themselves), for
/// searches that only compare radii.
///
/// # Errors
///
/// As [`analyse`].
pub fn spectral_radius(t: &Transition) -> Result<f64, AnalysisError> {
    eigenvalues(t).map(|(_, _, eigenvalues)| largest_magnitude(&eigenvalues))
}

fn largest_magnitude(eigenvalues: &[Complex<f64>]) -> f64 {
    eigenvalues.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// The kept state indices, the rounded matrix on them and its eigenvalues.
type Eigenvalues = (Vec<usize>, DMatrix<f64>, Vec<Complex<f64>>);

/// The eigenvalues of `M` with the unread ũ orders taken out exactly.
fn eigenvalues(t: &Transition) -> Result<Eigenvalues, AnalysisError> {
    let keep: Vec<usize> = (0..t.matrix.rows()).filter(|i| !t.unread.contains(i)).collect();
    let k = keep.len();
    let reduced = DMatrix::from_fn(k, k, |i, j| to_f64(&t.matrix[(keep[i], keep[j])]));
    // The QR iteration without a bound can cycle on some matrices; bound it
    // and report failure instead of hanging. Balancing first keeps it from
    // stalling on the loop's mix of 1/h^d gains and small couplings.
    let schur = nalgebra::linalg::Schur::try_new(balanced(&reduced), f64::EPSILON, 100_000 + 1000 * k)
        .ok_or(AnalysisError::NoConvergence)?;
    let eigenvalues = schur.complex_eigenvalues().iter().copied().collect();
    Ok((keep, reduced, eigenvalues))
}

/// Where the eigenvector of `lambda` lives, by inverse iteration on the
/// complex matrix `M − λ'I` with `λ'` a hair away from `λ`.
fn block_weights(m: &DMatrix<f64>, lambda: Complex<f64>, keep: &[usize], blocks: &[Block]) -> Vec<(&'static str, f64)> {
    let k = m.nrows();
    let shift = lambda + Complex::new(1e-9 * lambda.norm().max(1.0), 1e-9);
    let a = DMatrix::from_fn(k, k, |i, j| {
        Complex::new(m[(i, j)], 0.0) - if i == j { shift } else { Complex::new(0.0, 0.0) }
    });
    let lu = a.lu();
    let mut v = DVector::from_element(k, Complex::new(1.0, 0.0));
    for _ in 0..3 {
        match lu.solve(&v) {
            Some(next) => {
                let norm = next.norm();
                if !norm.is_finite() || norm == 0.0 {
                    break;
                }
                v = next / Complex::new(norm, 0.0);
            }
            None => break,
        }
    }
    let total: f64 = v.iter().map(|z| z.norm_sqr()).sum();
    blocks
        .iter()
        .map(|b| {
            let share: f64 = keep
                .iter()
                .enumerate()
                .filter(|(_, &s)| s >= b.start && s < b.start + b.len)
                .map(|(i, _)| v[i].norm_sqr())
                .sum();
            (b.name, if total > 0.0 { share / total } else { 0.0 })
        })
        .collect()
}

/// The characteristic polynomial `det(sI − M)` of a square matrix, exactly,
/// by the Faddeev–LeVerrier recursion: coefficients `c_0 … c_n` (`c_n = 1`).
pub fn characteristic_polynomial(m: &Matrix) -> Vec<Rational> {
    let n = m.rows();
    let mut c = std::vec![Rational::zero(); n + 1];
    c[n] = Rational::one();
    let mut adjugate_term = Matrix::zeros(n, n);
    for k in 1..=n {
        adjugate_term = m.mul(&adjugate_term).add(&Matrix::identity(n).scale(&c[n - k + 1]));
        let product = m.mul(&adjugate_term);
        let trace = (0..n).fold(Rational::zero(), |acc, i| acc + &product[(i, i)]);
        c[n - k] = -trace / Rational::from_integer((k as i64).into());
    }
    c
}

/// Roots with positive real part of the polynomial `Σ c_i s^i`, counted
/// exactly by the Routh–Hurwitz criterion (sign changes in the first
/// column of the Routh array); `None` when a first-column entry is zero
/// (roots on or symmetric about the imaginary axis: undecided here).
pub fn right_half_plane_roots(c: &[Rational]) -> Option<usize> {
    let n = c.len().checked_sub(1)?;
    let descending: Vec<Rational> = c.iter().rev().cloned().collect();
    let width = n / 2 + 2;
    let row = |start: usize| -> Vec<Rational> {
        let mut r: Vec<Rational> = descending.iter().skip(start).step_by(2).cloned().collect();
        r.resize(width, Rational::zero());
        r
    };
    let mut rows = std::vec![row(0), row(1)];
    for i in 2..=n {
        let (a, b) = (&rows[i - 2], &rows[i - 1]);
        if b[0].is_zero() {
            return None;
        }
        let mut next: Vec<Rational> = (0..width - 1).map(|j| (&b[0] * &a[j + 1] - &a[0] * &b[j + 1]) / &b[0]).collect();
        next.push(Rational::zero());
        rows.push(next);
    }
    let first: Vec<&Rational> = rows.iter().take(n + 1).map(|r| &r[0]).collect();
    if first.iter().any(|x| x.is_zero()) {
        return None;
    }
    Some(first.windows(2).filter(|w| w[0].is_positive() != w[1].is_positive()).count())
}

/// The perception update of eq. 5.4 alone, `μ̃' = (D̃ − α_μ K) μ̃ + …`, as a
/// continuous-time filter: the exact number of its unstable modes (roots of
/// `det(sI − (D̃ − α_μ K))` with positive real part), or `None` if
/// undecided. When this is not zero no output embedding, stride or action
/// rate can make the loop converge: the belief's own dynamics diverge.
pub fn perception_unstable_modes(config: &AgentConfig, perception: &Rational) -> Result<Option<usize>, AnalysisError> {
    let model = &config.model;
    let full = derive_order(model, &config.embedding, &config.sample_time, model.order)
        .map_err(|_| AnalysisError::Singular)?;
    let folded = full.fold(model);
    let flow = folded.factors.shift.sub(&folded.belief_hessian.scale(perception));
    Ok(right_half_plane_roots(&characteristic_polynomial(&flow)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::q;

    use activeinf_exact::agent_model::ObservationPrecision;
    use activeinf_exact::stencil::{Embedding, Stencil};

    fn table_5_1(p: usize) -> AgentConfig {
        AgentConfig::table_5_1(p)
    }

    #[test]
    fn thesis_orders_three_and_four() {
        let s3 = analyse(&transition(&table_5_1(3), &q("0.2"), &q("0.1")).unwrap()).unwrap();
        assert!(s3.stable, "p = 3 should be stable: ρ = {}", s3.spectral_radius);
        assert_eq!(s3.marginal_unread, 3);
        let s4 = analyse(&transition(&table_5_1(4), &q("0.2"), &q("0.1")).unwrap()).unwrap();
        assert!(!s4.stable, "p = 4 diverges in the thesis: ρ = {}", s4.spectral_radius);
    }

    #[test]
    fn spectral_radius_is_analyse_without_the_modes() {
        // Stable (p = 3) and unstable (p = 4, 6: several modes to locate).
        for (p, a_u) in [(3, "0.1"), (4, "0.1"), (6, "1")] {
            let t = transition(&table_5_1(p), &q("0.2"), &q(a_u)).unwrap();
            let full = analyse(&t).unwrap();
            assert_eq!(spectral_radius(&t).unwrap().to_bits(), full.spectral_radius.to_bits(), "p = {p}");
            assert_eq!(full.unstable_modes.is_empty(), p == 3);
        }
    }

    /// Routh–Hurwitz against polynomials with known roots.
    #[test]
    fn routh_hurwitz_counts_right_half_plane_roots() {
        let poly = |roots: &[i64]| {
            // Π (s − r) with integer roots, coefficients ascending.
            let mut c = std::vec![Rational::one()];
            for &r in roots {
                let mut next = std::vec![Rational::zero(); c.len() + 1];
                for (i, ci) in c.iter().enumerate() {
                    next[i + 1] += ci;
                    next[i] -= ci * Rational::from_integer(r.into());
                }
                c = next;
            }
            c
        };
        assert_eq!(right_half_plane_roots(&poly(&[-1, -2, -3])), Some(0));
        assert_eq!(right_half_plane_roots(&poly(&[-1, 2, -3])), Some(1));
        assert_eq!(right_half_plane_roots(&poly(&[4, 2, -3, -5])), Some(2));
        // s² + 1: roots on the imaginary axis, undecided.
        assert_eq!(right_half_plane_roots(&[q("1"), q("0"), q("1")]), None);
        // Characteristic polynomial of [[0, 1], [−2, −3]] is s² + 3s + 2.
        let m = Matrix::from_rows(std::vec![std::vec![q("0"), q("1")], std::vec![q("-2"), q("-3")]]);
        assert_eq!(characteristic_polynomial(&m), std::vec![q("2"), q("3"), q("1")]);
    }

    /// The generalised filter of eq. 5.4 for table 5.1 is stable up to p = 6
    /// and has exactly two unstable modes from p = 7 on.
    #[test]
    fn perception_alone_is_unstable_from_order_seven() {
        for p in 0..=6 {
            assert_eq!(perception_unstable_modes(&table_5_1(p), &q("0.2")).unwrap(), Some(0), "p = {p}");
        }
        for p in [7, 8] {
            assert_eq!(perception_unstable_modes(&table_5_1(p), &q("0.2")).unwrap(), Some(2), "p = {p}");
        }
    }

    /// The precision of what the stencil really delivers (exact::estimator)
    /// removes the loop's unstable pair at p = 4 with stride 40, where the
    /// ideal S⁻¹ leaves ρ = 1.0025. (That it leaves the perception filter's
    /// two unstable modes at p = 8 is the ignored experiment in
    /// `exact::estimator`; its exact Routh array is too slow for a unit test.)
    #[test]
    fn estimator_precision_stabilises_strided_order_four() {
        let strided = |p: usize, precision: ObservationPrecision| {
            let mut config = table_5_1(p);
            config.embedding = Embedding::Stencil { stencil: Stencil::Backward, accuracy: 1, stride: 40 };
            config.model.observation_precision = precision;
            config
        };
        let (a_mu, a_u) = (q("0.2"), q("0.1"));
        let radius = |config: &AgentConfig| analyse(&transition(config, &a_mu, &a_u).unwrap()).unwrap().spectral_radius;
        let ideal = radius(&strided(4, ObservationPrecision::Ideal));
        let estimator = radius(&strided(4, ObservationPrecision::Estimator));
        assert!(ideal > 1.002, "ideal precision: ρ = {ideal}");
        assert!(estimator < 1.0, "estimator precision: ρ = {estimator}");
    }

    /// The perception filter's unstable pair at p = 8 belongs to table 5.1's
    /// precisions, not to the order: an agent that assumes smoother
    /// observation noise (s_z = 0.5), smoother process noise (s_w = 2) or a
    /// weaker process model (σ_w = 5) has none. (Each of those fails
    /// elsewhere in the on-line loop; see docs/reproduction.md.)
    #[test]
    fn perception_instability_at_order_eight_depends_on_the_precisions() {
        let with = |s_w: &str, s_z: &str, sigma_w: &str| {
            let mut config = table_5_1(8);
            config.model.process.smoothness = q(s_w);
            config.model.observation.smoothness = q(s_z);
            config.model.process.sigma = std::vec![q(sigma_w)];
            perception_unstable_modes(&config, &q("0.2")).unwrap()
        };
        assert_eq!(with("0.1", "0.1", "0.05"), Some(2));
        assert_eq!(with("0.1", "0.5", "0.05"), Some(0));
        assert_eq!(with("2", "0.1", "0.05"), Some(0));
        assert_eq!(with("0.1", "0.1", "5"), Some(0));
    }

    /// Balancing is an exact similarity (powers of two) that evens out row
    /// and column norms: a triangular matrix with a known spectrum, badly
    /// scaled by D = diag(1, 2³⁰, 2⁻³⁰), keeps its eigenvalues exactly and
    /// loses the scaling.
    #[test]
    fn balancing_keeps_the_spectrum_and_evens_the_norms() {
        let t = DMatrix::from_row_slice(3, 3, &[0.5, 1.0, 2.0, 0.0, 0.9, 3.0, 0.0, 0.0, 1.2]);
        let d = DVector::from_vec(std::vec![1.0, 2f64.powi(30), 2f64.powi(-30)]);
        let scaled = DMatrix::from_fn(3, 3, |i, j| t[(i, j)] * d[j] / d[i]);
        let b = balanced(&scaled);
        let mut diagonal: Vec<f64> = (0..3).map(|i| b[(i, i)]).collect();
        diagonal.sort_by(f64::total_cmp);
        assert_eq!(diagonal, [0.5, 0.9, 1.2], "a diagonal similarity keeps the diagonal of a triangular matrix");
        assert!((0..3).all(|i| (0..i).all(|j| b[(i, j)] == 0.0)), "and its zeros");
        let largest = |m: &DMatrix<f64>| m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(largest(&scaled) > 1e9 && largest(&b) < 1e3, "{} → {}", largest(&scaled), largest(&b));
        let nonzero = |m: &DMatrix<f64>| m.iter().filter(|v| **v != 0.0).fold(f64::INFINITY, |a, v| a.min(v.abs()));
        assert!(nonzero(&b) > 1e6 * nonzero(&scaled), "{} → {}", nonzero(&scaled), nonzero(&b));
    }

    /// Delivering ũ's higher orders to the plant (thesis §5.4, "input
    /// incompatibility") turns their marginal modes into loop modes: the
    /// spectral radius of table 5.1 moves from 0.99924 (p = 2) and 0.99998
    /// (p = 3) to 1 within f64 accuracy, and p = 4 stays as unstable.
    #[test]
    fn taylor_delivered_action_does_not_stabilise() {
        let (a_mu, a_u) = (q("0.2"), q("0.1"));
        for p in [2, 3] {
            let held = analyse(&transition(&table_5_1(p), &a_mu, &a_u).unwrap()).unwrap();
            let taylor =
                analyse(&transition_with_delivery(&table_5_1(p), &a_mu, &a_u, ActionDelivery::Taylor).unwrap())
                    .unwrap();
            assert!(held.stable && held.marginal_unread == p, "p = {p}: {}", held.spectral_radius);
            assert_eq!(taylor.marginal_unread, 0, "p = {p}: every order now reaches the plant");
            assert!(taylor.spectral_radius > held.spectral_radius, "p = {p}: {}", taylor.spectral_radius);
        }
        let taylor =
            analyse(&transition_with_delivery(&table_5_1(4), &a_mu, &a_u, ActionDelivery::Taylor).unwrap()).unwrap();
        assert!(taylor.spectral_radius > 40.0, "{}", taylor.spectral_radius);
    }

    /// Splitting by the learning rates gives each pair's exact matrix, for
    /// either delivery of ũ.
    #[test]
    fn the_split_by_rates_is_exact() {
        for p in [0, 3] {
            for delivery in [ActionDelivery::ZeroOrder, ActionDelivery::Taylor] {
                let config = table_5_1(p);
                let split = RateSplit::new(&config, delivery, PlantIntegration::Euler)
                    .unwrap()
                    .expect("the unread orders do not depend on the rates");
                for (a_mu, a_u) in [("0.0266638", "7/3"), ("0", "0.1"), ("20", "0")] {
                    let (a_mu, a_u) = (q(a_mu), q(a_u));
                    let direct = transition_with_delivery(&config, &a_mu, &a_u, delivery).unwrap();
                    let at = split.at(&a_mu, &a_u);
                    assert!(at.matrix == direct.matrix, "p = {p}, {delivery:?}, α = ({a_mu}, {a_u})");
                    assert_eq!(at.unread, direct.unread);
                }
            }
        }
    }

    /// The exponential agent and the zero-order-hold plant of table 5.1
    /// (h = 1 ms, every |λ|h small) turn the forward-Euler loop's slowest
    /// mode 1 + λh into the exact flow's e^{λh}, and the hold's plant entry
    /// is e^{−h}. Here λh ≈ −1.6·10⁻⁵, so e^{λh} − (1 + λh) = (λh)²/2 ≈
    /// 1.26·10⁻¹⁰; what is left besides is the O(h²) coupling of the hold
    /// and the agent within a sample, measured at 3.5·10⁻¹³. The bound 10⁻¹¹
    /// leaves a margin of about 30 over that and lies a factor 12 below the
    /// Euler–exponential difference, so a loop that kept Euler's radius fails.
    #[test]
    fn the_exponential_update_and_the_hold_keep_table_5_1s_spectrum() {
        let (a_mu, a_u) = (q("0.2"), q("0.1"));
        let euler_loop = analyse(&transition(&table_5_1(3), &a_mu, &a_u).unwrap()).unwrap();
        let euler = euler_loop.spectral_radius;
        let mut config = table_5_1(3);
        config.integrator = Integrator::Exponential;
        let t = transition_of_loop(&config, &a_mu, &a_u, ActionDelivery::ZeroOrder, PlantIntegration::Zoh).unwrap();
        let exponential = analyse(&t).unwrap();
        assert!(euler_loop.stable && exponential.stable, "ρ_Euler = {euler}, ρ_exp = {}", exponential.spectral_radius);
        let flow_of_euler_mode = (euler - 1.0).exp();
        assert!(
            (exponential.spectral_radius - flow_of_euler_mode).abs() < 1e-11,
            "ρ_exp = {} vs e^(ρ_Euler − 1) = {flow_of_euler_mode}",
            exponential.spectral_radius
        );
        assert_eq!(exponential.marginal_unread, 3, "ũ's higher orders still reach nothing");
        assert!((to_f64(&t.matrix[(0, 0)]) - (-0.001f64).exp()).abs() < 1e-16);
        assert!(
            RateSplit::new(&config, ActionDelivery::ZeroOrder, PlantIntegration::Zoh).unwrap().is_none(),
            "Ψ is not affine in the rates"
        );
        let taylor = transition_of_loop(&config, &a_mu, &a_u, ActionDelivery::Taylor, PlantIntegration::Zoh);
        assert!(taylor.unwrap_err().to_string().contains("needs the Euler plant"));
    }

    /// With learning rates zero the agent is inert: the plant's own pole
    /// 1 + hA, the window's shift (zeros) and unit eigenvalues of μ̃ + hD̃μ̃.
    #[test]
    fn inert_agent_has_the_open_loop_spectrum() {
        let t = transition(&table_5_1(2), &q("0"), &q("0")).unwrap();
        let s = analyse(&t).unwrap();
        assert!((s.spectral_radius - 1.0).abs() < 1e-9, "{}", s.spectral_radius);
        assert_eq!(t.matrix[(0, 0)], q("999/1000"));
    }
}
