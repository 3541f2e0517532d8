//! The generalised-filtering state observer (the D-step of DEM for linear
//! systems): the agent's perception (eq. 5.4) estimating the states of a
//! plant from its recorded outputs, with a measured input or with the input
//! as a hidden cause estimated along with the states.
//!
//! The generative model is `x' = A x + B u + w`, `y = C x + z`, with w and z
//! coloured noises ([`NoiseModel`]). In generalised coordinates of order p
//! (`x̃ = [x, x', …, x⁽ᵖ⁾]`, `D̃ = D ⊗ I_n`, `Ã = I ⊗ A`, `C̃ = I ⊗ C`,
//! `B̃ = I_{p+1} ⊗ B`) and with the input's own order d (`ũ` or `ṽ` has
//! `d + 1` orders, padded with zeros or truncated into the `p + 1` orders
//! of x̃ by the selection `P`), the prediction errors are
//!
//! ```text
//! known input:    ε_x = (D̃ − Ã) x̃ − B̃P ũ                 ε_y = ỹ − C̃ x̃
//! unknown input:  ε_x = (D̃ − Ã) x̃ − B̃P ṽ,  ε_v = ṽ − η̃,   ε_y = ỹ − C̃ x̃
//! ```
//!
//! with `η̃ = [η; 0; …; 0]` the prior mean of the input (its derivatives
//! zero), and the free energy is
//! `F = ½ (ε_xᵀ Π_w ε_x + ε_yᵀ Π_z ε_y [+ ε_vᵀ Π_v ε_v])`, `Π_w = S(s_w²)⁻¹ ⊗ Σ_w⁻¹`,
//! `Π_z = S(s_z²)⁻¹ ⊗ Σ_z⁻¹`, `Π_v = S(s_v²)⁻¹ ⊗ Σ_v⁻¹` (the generalised
//! precision is block-diagonal over w, z and v). Over the observer's state
//! `ẑ = x̃` (known input) or `ẑ = [x̃; ṽ]` (unknown input) its gradient is
//! affine, `∂F/∂ẑ = K ẑ − M_y ỹ − M_u ũ − m`, so the generalised gradient
//! descent is the linear system
//!
//! ```text
//! ẑ' = 𝒟 ẑ − α (K ẑ − M_y ỹ − M_u ũ − m)
//! ```
//!
//! with, writing `L` for the operator of ε_x (`ε_x = L ẑ` for an unknown
//! input, `ε_x = L ẑ − B̃P ũ` for a known one) and `C_z` for that of the
//! predicted output (`C̃` on x̃, zero on ṽ):
//!
//! | matrix | known input | unknown input |
//! |---|---|---|
//! | `𝒟` ([`ObserverMatrices::shift`]) | `D̃` | `diag(D̃, D_d ⊗ I_l)` |
//! | `L` ([`ObserverMatrices::state_error_operator`]) | `D̃ − Ã` | `[D̃ − Ã, −B̃P]` |
//! | `K` ([`ObserverMatrices::hessian`]) | `LᵀΠ_wL + C̃ᵀΠ_zC̃` | `LᵀΠ_wL + C_zᵀΠ_zC_z + diag(0, Π_v)` |
//! | `M_y` ([`ObserverMatrices::output_gain`]) | `C̃ᵀΠ_z` | `C_zᵀΠ_z` |
//! | `M_u` ([`ObserverMatrices::input_gain`]) | `(D̃ − Ã)ᵀΠ_w B̃P` | none (no columns) |
//! | `m` ([`ObserverMatrices::prior_offset`]) | 0 | `[0; Π_v η̃]` |
//!
//! Everything is exact; a run-time observer rounds each entry once. With ỹ
//! and ũ held over a sample the update's exact flow is
//! `ẑ ← ẑ + Ψ (J ẑ + c)`, `J = 𝒟 − αK` ([`ObserverMatrices::generator`]),
//! `c = α (M_y ỹ + M_u ũ + m)`, `Ψ = ∫₀ʰ e^{Jτ} dτ`: DEM's local
//! linearisation, which for a linear model is exact.

use alloc::vec::Vec;

use num_traits::{One, Zero};

use super::agent_model::{shift, NoiseModel};
use super::covariance::{channel_precision, generalised_precision, temporal_precision};
use super::stencil::{DifferenceMatrix, Embedding};
use super::{Matrix, Rational, SingularMatrix};

/// What the observer knows of the plant's input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ObserverInput {
    /// The input is measured: its generalised coordinates ũ of order
    /// `order` (d) are estimated from the recorded samples by the same
    /// stencils as ỹ, and enter the prior `B̃P ũ`.
    Known {
        /// Embedding order d of ũ.
        order: usize,
    },
    /// The input is a hidden cause ṽ of order `order` (d), estimated along
    /// with x̃ under the prior `ṽ ~ N(η̃, Π_v⁻¹)`.
    Unknown {
        /// Embedding order d of ṽ.
        order: usize,
        /// The prior on the input.
        prior: InputPrior,
    },
}

impl ObserverInput {
    /// The embedding order d of the input.
    pub fn order(&self) -> usize {
        match *self {
            ObserverInput::Known { order } | ObserverInput::Unknown { order, .. } => order,
        }
    }

    /// Whether the input is measured.
    pub fn is_known(&self) -> bool {
        matches!(self, ObserverInput::Known { .. })
    }

    /// Whether the input is measured or estimated, as the `input` key names it.
    pub fn kind(&self) -> crate::spec::options::InputKind {
        match self {
            ObserverInput::Known { .. } => crate::spec::options::InputKind::Known,
            ObserverInput::Unknown { .. } => crate::spec::options::InputKind::Unknown,
        }
    }
}

/// The prior on an unknown input (`input_prior: { mean, sigma, smoothness }`):
/// `ṽ ~ N(η̃, Π_v⁻¹)` with `η̃ = [mean; 0; …; 0]` and
/// `Π_v = S(s_v²)⁻¹ ⊗ diag(sigma)⁻²`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputPrior {
    /// Prior mean η per input.
    pub mean: Vec<Rational>,
    /// Prior standard deviation σ_v per input.
    pub sigma: Vec<Rational>,
    /// Smoothness s_v of the input's temporal precision; `None` takes the
    /// process noise's smoothness (DEM gives every random fluctuation the
    /// same smoothness).
    pub smoothness: Option<Rational>,
}

/// Everything that defines an observer's generalised model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObserverModel {
    /// State matrix, `n × n` (any: an observer needs no `A⁻¹`).
    pub a: Matrix,
    /// Input matrix, `n × l`.
    pub b: Matrix,
    /// Output matrix, `q × n`.
    pub c: Matrix,
    /// Embedding order p of x̃ and ỹ.
    pub order: usize,
    /// Process noise w (one σ per state).
    pub process: NoiseModel,
    /// Observation noise z (one σ per output).
    pub observation: NoiseModel,
    /// Known or unknown input, its order and prior.
    pub input: ObserverInput,
}

/// The constant matrices of an observer's update (see the module docs for
/// what each is); `N` is [`ObserverMatrices::state_len`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObserverMatrices {
    /// Embedding order p.
    pub order: usize,
    /// Embedding order d of the input.
    pub input_order: usize,
    /// Whether the input is measured (then ẑ = x̃) or estimated (ẑ = [x̃; ṽ]).
    pub known_input: bool,
    /// Number of states n.
    pub states: usize,
    /// Number of outputs q.
    pub outputs: usize,
    /// Number of inputs l.
    pub inputs: usize,
    /// `Π_w = S(s_w²)⁻¹ ⊗ Σ_w⁻¹`, `n(p+1)` square.
    pub process_precision: Matrix,
    /// `Π_z = S(s_z²)⁻¹ ⊗ Σ_z⁻¹`, `q(p+1)` square.
    pub observation_precision: Matrix,
    /// `Π_v = S(s_v²)⁻¹ ⊗ Σ_v⁻¹`, `l(d+1)` square, for an unknown input.
    pub input_precision: Option<Matrix>,
    /// The prior mean `η̃` of ṽ (`l(d+1)`), for an unknown input.
    pub input_prior_mean: Option<Vec<Rational>>,
    /// `𝒟`, `N × N`.
    pub shift: Matrix,
    /// `L`, `n(p+1) × N`: `ε_x = L ẑ` (unknown input) or `L ẑ − B̃P ũ`.
    pub state_error_operator: Matrix,
    /// `B̃P`, `n(p+1) × l(d+1)`: how the input's orders enter ε_x.
    pub input_operator: Matrix,
    /// `C_z`, `q(p+1) × N`: the predicted output `C_z ẑ`.
    pub output: Matrix,
    /// `K`, `N × N`, symmetric.
    pub hessian: Matrix,
    /// `M_y`, `N × q(p+1)`.
    pub output_gain: Matrix,
    /// `M_u`, `N × l(d+1)` for a known input, `N × 0` for an unknown one.
    pub input_gain: Matrix,
    /// `m`, length N.
    pub prior_offset: Vec<Rational>,
}

impl ObserverModel {
    /// Number of states n.
    pub fn states(&self) -> usize {
        self.a.rows()
    }
    /// Number of outputs q.
    pub fn outputs(&self) -> usize {
        self.c.rows()
    }
    /// Number of inputs l.
    pub fn inputs(&self) -> usize {
        self.b.cols()
    }

    /// The length N of the observer's state ẑ: `n(p+1)`, plus `l(d+1)` for
    /// an unknown input.
    pub fn state_len(&self) -> usize {
        let states = self.states() * (self.order + 1);
        match self.input {
            ObserverInput::Known { .. } => states,
            ObserverInput::Unknown { order, .. } => states + self.inputs() * (order + 1),
        }
    }

    /// The observer's matrices, exactly. Fails only if a σ or a smoothness
    /// is zero (check the model with `spec::check_observer_input` first).
    pub fn derive(&self) -> Result<ObserverMatrices, SingularMatrix> {
        self.derive_with(temporal_precision(self.order, &self.observation.smoothness)?)
    }

    /// [`ObserverModel::derive`] with `observation_temporal_precision`
    /// (`(p+1) × (p+1)`) in place of `S(s_z²)⁻¹`: e.g. the precision of what
    /// the finite-difference embedding really delivers from the noise
    /// (`estimator::estimator_precision`).
    pub fn derive_with(&self, observation_temporal_precision: Matrix) -> Result<ObserverMatrices, SingularMatrix> {
        let (n, q, l, p) = (self.states(), self.outputs(), self.inputs(), self.order);
        let d = self.input.order();
        let np = n * (p + 1);
        let ld = l * (d + 1);
        let big_n = self.state_len();
        let process_precision = generalised_precision(p, &self.process.smoothness, &self.process.sigma)?;
        let observation_precision = observation_temporal_precision.kron(&channel_precision(&self.observation.sigma)?);
        let shift_x = shift(p).kron(&Matrix::identity(n));
        let state_part = shift_x.sub(&Matrix::identity(p + 1).kron(&self.a));
        let output_x = Matrix::identity(p + 1).kron(&self.c);
        // B̃P: block (k, k) is B for every order k both x̃ and the input have.
        let mut input_operator = Matrix::zeros(np, ld);
        for k in 0..=p.min(d) {
            input_operator.set_block(k * n, k * l, &self.b);
        }

        let mut state_error_operator = Matrix::zeros(np, big_n);
        state_error_operator.set_block(0, 0, &state_part);
        let mut output = Matrix::zeros(q * (p + 1), big_n);
        output.set_block(0, 0, &output_x);
        let mut shift_z = Matrix::zeros(big_n, big_n);
        shift_z.set_block(0, 0, &shift_x);
        let mut prior_offset = alloc::vec![Rational::zero(); big_n];
        let mut input_precision = None;
        let mut input_prior_mean = None;
        if let ObserverInput::Unknown { prior, .. } = &self.input {
            state_error_operator.set_block(0, np, &input_operator.scale(&-Rational::one()));
            shift_z.set_block(np, np, &shift(d).kron(&Matrix::identity(l)));
            let smoothness = prior.smoothness.as_ref().unwrap_or(&self.process.smoothness);
            let pi_v = generalised_precision(d, smoothness, &prior.sigma)?;
            let mut eta = alloc::vec![Rational::zero(); ld];
            eta[..l].clone_from_slice(&prior.mean);
            for (slot, value) in prior_offset[np..].iter_mut().zip(pi_v.mul_vec(&eta)) {
                *slot = value;
            }
            input_precision = Some(pi_v);
            input_prior_mean = Some(eta);
        }

        let lt_pw = state_error_operator.transpose().mul(&process_precision);
        let output_gain = output.transpose().mul(&observation_precision);
        let mut hessian = lt_pw.mul(&state_error_operator).add(&output_gain.mul(&output));
        if let Some(pi_v) = &input_precision {
            let mut v_part = Matrix::zeros(big_n, big_n);
            v_part.set_block(np, np, pi_v);
            hessian = hessian.add(&v_part);
        }
        let input_gain = if self.input.is_known() { lt_pw.mul(&input_operator) } else { Matrix::zeros(big_n, 0) };

        Ok(ObserverMatrices {
            order: p,
            input_order: d,
            known_input: self.input.is_known(),
            states: n,
            outputs: q,
            inputs: l,
            process_precision,
            observation_precision,
            input_precision,
            input_prior_mean,
            shift: shift_z,
            state_error_operator,
            input_operator,
            output,
            hessian,
            output_gain,
            input_gain,
            prior_offset,
        })
    }
}

/// The difference matrix of a known input of order `d` under the output's
/// `embedding`: the same stencil at order d, or a least-squares fit of
/// degree at least d over at least `degree + 1` samples. Every front end
/// forms ũ with it, so that the generated and the run-time observers agree.
pub fn input_difference_matrix(embedding: &Embedding, d: usize) -> DifferenceMatrix {
    match *embedding {
        Embedding::Stencil { stencil, accuracy, stride } => DifferenceMatrix::strided(stencil, d, accuracy, stride),
        Embedding::LeastSquares { degree, window } => {
            let degree = degree.max(d);
            DifferenceMatrix::least_squares(d, degree, window.max(degree + 1))
        }
    }
}

impl ObserverMatrices {
    /// The length N of ẑ.
    pub fn state_len(&self) -> usize {
        self.shift.rows()
    }

    /// The length `q(p+1)` of ỹ.
    pub fn output_len(&self) -> usize {
        self.outputs * (self.order + 1)
    }

    /// The length `l(d+1)` of ũ (the measured input; 0 for an unknown input).
    pub fn known_input_len(&self) -> usize {
        self.input_gain.cols()
    }

    /// `J = 𝒟 − αK`, the generator of the update's linear dynamics.
    pub fn generator(&self, rate: &Rational) -> Matrix {
        self.shift.sub(&self.hessian.scale(rate))
    }

    /// `K ẑ − M_y ỹ − M_u ũ − m`, the gradient of the free energy at ẑ
    /// (`input` is ũ for a known input and empty otherwise).
    pub fn gradient(&self, state: &[Rational], output: &[Rational], input: &[Rational]) -> Vec<Rational> {
        let ky = self.hessian.mul_vec(state);
        let my = self.output_gain.mul_vec(output);
        let mu = self.input_gain.mul_vec(input);
        (0..self.state_len())
            .map(|i| {
                let mut g = &ky[i] - &my[i] - &self.prior_offset[i];
                if let Some(v) = mu.get(i) {
                    g -= v;
                }
                g
            })
            .collect()
    }

    /// The free energy `½ (ε_xᵀΠ_wε_x + ε_yᵀΠ_zε_y + ε_vᵀΠ_vε_v)` at ẑ,
    /// from the prediction errors themselves (not from K).
    pub fn free_energy(&self, state: &[Rational], output: &[Rational], input: &[Rational]) -> Rational {
        let quad =
            |m: &Matrix, v: &[Rational]| m.mul_vec(v).iter().zip(v).fold(Rational::zero(), |acc, (a, b)| acc + a * b);
        let mut eps_x = self.state_error_operator.mul_vec(state);
        if self.known_input {
            for (e, bu) in eps_x.iter_mut().zip(self.input_operator.mul_vec(input)) {
                *e -= bu;
            }
        }
        let eps_y: Vec<Rational> = output.iter().zip(self.output.mul_vec(state)).map(|(y, c)| y - c).collect();
        let mut total = quad(&self.process_precision, &eps_x) + quad(&self.observation_precision, &eps_y);
        if let (Some(pi_v), Some(eta)) = (&self.input_precision, &self.input_prior_mean) {
            let np = self.states * (self.order + 1);
            let eps_v: Vec<Rational> = state[np..].iter().zip(eta).map(|(v, m)| v - m).collect();
            total += quad(pi_v, &eps_v);
        }
        total / Rational::from_integer(2.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    fn noise(sigma: &[(i64, i64)], s: (i64, i64)) -> NoiseModel {
        NoiseModel { sigma: sigma.iter().map(|&(a, b)| r(a, b)).collect(), smoothness: r(s.0, s.1) }
    }

    fn model(input: ObserverInput, p: usize) -> ObserverModel {
        let m = |rows: &[&[i64]]| {
            Matrix::from_rows(rows.iter().map(|row| row.iter().map(|&v| r(v, 4)).collect()).collect())
        };
        ObserverModel {
            a: m(&[&[-1, 4], &[-2, -1]]),
            b: m(&[&[4], &[0]]),
            c: m(&[&[1, 2], &[1, -1], &[3, 0]]),
            order: p,
            process: noise(&[(1, 10), (1, 5)], (1, 2)),
            observation: noise(&[(1, 20), (1, 10), (1, 8)], (1, 3)),
            input,
        }
    }

    fn vector(len: usize, seed: i64) -> Vec<Rational> {
        (0..len as i64).map(|i| r((i * 7 + seed) % 11 - 5, 1 + (i + seed) % 3)).collect()
    }

    /// F is quadratic, so the central difference `(F(ẑ+e_i) − F(ẑ−e_i))/2`
    /// is its gradient exactly: K, M_y, M_u and m against F evaluated from
    /// the prediction errors.
    #[test]
    fn gradient_is_that_of_the_free_energy() {
        let prior = InputPrior { mean: alloc::vec![r(1, 2)], sigma: alloc::vec![r(3, 1)], smoothness: None };
        for (input, p) in [
            (ObserverInput::Known { order: 2 }, 3),
            (ObserverInput::Known { order: 4 }, 2),
            (ObserverInput::Known { order: 0 }, 0),
            (ObserverInput::Unknown { order: 2, prior: prior.clone() }, 3),
            (ObserverInput::Unknown { order: 3, prior: InputPrior { smoothness: Some(r(1, 4)), ..prior.clone() } }, 1),
        ] {
            let model = model(input, p);
            let m = model.derive().unwrap();
            let n = m.state_len();
            assert_eq!(m.hessian, m.hessian.transpose());
            let z = vector(n, 3);
            let y = vector(m.output_len(), 5);
            let u = vector(m.known_input_len(), 2);
            let gradient = m.gradient(&z, &y, &u);
            for i in 0..n {
                let mut plus = z.clone();
                let mut minus = z.clone();
                plus[i] += r(1, 1);
                minus[i] -= r(1, 1);
                let difference = (m.free_energy(&plus, &y, &u) - m.free_energy(&minus, &y, &u)) / r(2, 1);
                assert_eq!(gradient[i], difference, "{:?} entry {i}", model.input);
            }
        }
    }

    /// One state, one output, p = 0, known input: ε_x = −a x − b u,
    /// ε_y = y − c x, so K = a²/σ_w² + c²/σ_z², M_y = c/σ_z², M_u = −a b/σ_w²
    /// (the a priori estimate of x from u alone is −b u / a).
    #[test]
    fn scalar_known_input_in_closed_form() {
        let one = |v: Rational| Matrix::from_rows(alloc::vec![alloc::vec![v]]);
        let (a, b, c, sw, sz) = (r(-2, 1), r(3, 1), r(5, 1), r(1, 2), r(1, 3));
        let model = ObserverModel {
            a: one(a.clone()),
            b: one(b.clone()),
            c: one(c.clone()),
            order: 0,
            process: NoiseModel { sigma: alloc::vec![sw.clone()], smoothness: r(1, 1) },
            observation: NoiseModel { sigma: alloc::vec![sz.clone()], smoothness: r(1, 1) },
            input: ObserverInput::Known { order: 0 },
        };
        let m = model.derive().unwrap();
        let (pw, pz) = ((&sw * &sw).recip(), (&sz * &sz).recip());
        assert_eq!(m.hessian[(0, 0)], &a * &a * &pw + &c * &c * &pz);
        assert_eq!(m.output_gain[(0, 0)], &c * &pz);
        assert_eq!(m.input_gain[(0, 0)], -&a * &b * &pw);
        assert_eq!(m.prior_offset, alloc::vec![r(0, 1)]);
        assert!(m.shift.is_zero());
    }

    /// The unknown-input observer's blocks: 𝒟 shifts both x̃ and ṽ, the
    /// prior's offset is Π_v η̃, and at the prior's mean only the process
    /// error remains.
    #[test]
    fn unknown_input_layout() {
        let prior = InputPrior { mean: alloc::vec![r(1, 2)], sigma: alloc::vec![r(3, 1)], smoothness: None };
        let model = model(ObserverInput::Unknown { order: 2, prior }, 3);
        let m = model.derive().unwrap();
        let (np, n) = (2 * 4, m.state_len());
        assert_eq!(n, np + 3);
        assert_eq!(m.input_gain.cols(), 0);
        // 𝒟 is block-diagonal: D ⊗ I_2 on x̃ and D_2 ⊗ I_1 on ṽ.
        assert_eq!(m.shift.block(np, np, 3, 3), shift(2));
        assert!(m.shift.block(0, np, np, 3).is_zero() && m.shift.block(np, 0, 3, np).is_zero());
        // m = [0; Π_v η̃]: with S(s²)⁻¹ of order 2, η̃ = [η, 0, 0] excites rows 0 and 2 of ṽ.
        let pi_v = m.input_precision.as_ref().unwrap();
        assert_eq!(m.prior_offset[np], &pi_v[(0, 0)] * r(1, 2));
        assert_eq!(m.prior_offset[np + 1], r(0, 1));
        assert_eq!(m.prior_offset[np + 2], &pi_v[(2, 0)] * r(1, 2));
        assert!(m.prior_offset[..np].iter().all(Zero::is_zero));
        // At ẑ = [0; η̃] with ỹ = 0 the output and input-prior errors vanish,
        // so the gradient is the process term Lᵀ Π_w L ẑ alone.
        let mut z = alloc::vec![r(0, 1); n];
        z[np] = r(1, 2);
        let process_term =
            m.state_error_operator.transpose().mul(&m.process_precision).mul(&m.state_error_operator).mul_vec(&z);
        assert_eq!(m.gradient(&z, &alloc::vec![r(0, 1); m.output_len()], &[]), process_term);
    }
}
