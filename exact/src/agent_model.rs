//! The agent's generalised model, the constant factors of its update rules,
//! and their folded products (thesis §5.1, eq. 5.2–5.5, listing B.11).
//!
//! With `ε_μ = (D̃ − Ã) μ̃ − ξ̃` and `ε_y = ỹ − C̃ μ̃`, perception and action are
//!
//! ```text
//! μ̃' = D̃ μ̃ − α_μ [ (D̃−Ã)ᵀ Π_w ε_μ − C̃ᵀ Π_z ε_y ]
//! ũ' = −α_u G̃ᵀ Π_z ε_y
//! ```
//!
//! Agents evaluate this factored form: its factors ([`AgentFactors`]) are
//! sparse, and the two precision-weighted errors are shared by both
//! gradients. The same update folded into products,
//!
//! ```text
//! μ̃' = D̃ μ̃ − α_μ [ K μ̃ − (D̃−Ã)ᵀΠ_w ξ̃ − C̃ᵀΠ_z ỹ ],   K = (D̃−Ã)ᵀΠ_w(D̃−Ã) + C̃ᵀΠ_zC̃
//! ũ' = −α_u [ G̃ᵀΠ_z ỹ − G̃ᵀΠ_zC̃ μ̃ ]
//! ```
//!
//! ([`FoldedAgent`]) is what the closed-loop analysis builds its transition
//! matrix from; the learning rates stay free in both. Generated agents small
//! enough use K for perception too, as the run-time matrix
//! `I + hD̃ − hα_μK` of one forward-Euler step (`UPDATE_FORM = "transition"`). The products are
//! formed through the Kronecker structure (`D̃ = D ⊗ I_n`, `Ã = I ⊗ A`,
//! `C̃ = I ⊗ C`, `Π = S⁻¹ ⊗ Σ⁻¹`); `G̃ᵀΠ_z` is one product in integers
//! over common denominators, which costs less than summing G̃'s Toeplitz
//! blocks in rationals.

use alloc::vec::Vec;

use num_traits::{One, Zero};

use super::covariance::{channel_precision, temporal_precision};
use super::forward::{forward_model, ForwardModel};
use super::{Matrix, Rational, SingularMatrix};
use crate::spec::options::ForwardModelKind;

/// Coloured-noise parameters of one noise source: σ per channel and the
/// smoothness (kernel width) `s` shared by the channels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoiseModel {
    /// Standard deviation per channel.
    pub sigma: Vec<Rational>,
    /// Kernel width `s` of the Gaussian filter.
    pub smoothness: Rational,
}

/// Which temporal precision the agent gives its generalised output ỹ.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ObservationPrecision {
    /// `S(s_z²)⁻¹`, the precision of the true derivatives of the noise
    /// (eq. 3.14), as in the thesis.
    #[default]
    Ideal,
    /// `(E_h R E_hᵀ)⁻¹`, the precision of what the finite-difference
    /// estimator really delivers from the coloured noise in its window
    /// (`exact::estimator`).
    Estimator,
}

impl ObservationPrecision {
    /// The name used in macro input and configuration files.
    pub fn name(self) -> &'static str {
        match self {
            ObservationPrecision::Ideal => "ideal",
            ObservationPrecision::Estimator => "estimator",
        }
    }

    /// Parses [`ObservationPrecision::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "ideal" => Some(ObservationPrecision::Ideal),
            "estimator" => Some(ObservationPrecision::Estimator),
            _ => None,
        }
    }
}

/// Everything that defines the agent's generalised model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AgentModel {
    /// State matrix, `n × n` (invertible for the steady-state forward
    /// model).
    pub a: Matrix,
    /// Input matrix, `n × l`.
    pub b: Matrix,
    /// Output matrix, `q × n`.
    pub c: Matrix,
    /// Optional feedthrough, `q × l`.
    pub d: Option<Matrix>,
    /// Embedding order p.
    pub order: usize,
    /// Process noise w (one σ per state).
    pub process: NoiseModel,
    /// Observation noise z (one σ per output).
    pub observation: NoiseModel,
    /// The temporal precision given to ỹ.
    pub observation_precision: ObservationPrecision,
    /// Which forward model G̃ the action update uses.
    pub forward_model: ForwardModelKind,
    /// The matrix of the agent's prior dynamics `x' = A_prior (x − x_ref)`,
    /// if it is not the plant's A (the thesis's prior). A Hurwitz `A_prior`
    /// draws the belief to the set point along every state, which the
    /// plant's own A cannot do when it has an integrator; `A − BK` for a
    /// stabilising K is the closed loop one wants to see.
    pub prior_dynamics: Option<Matrix>,
}

/// The constant factors of eq. 5.2–5.5 at one embedding order: the
/// matrices the agents multiply by.
#[derive(Debug, Clone)]
pub struct AgentFactors {
    /// Embedding order p of these matrices.
    pub order: usize,
    /// Temporal precision `S(s_w²)⁻¹`.
    pub process_temporal_precision: Matrix,
    /// Temporal precision `S(s_z²)⁻¹`.
    pub observation_temporal_precision: Matrix,
    /// Channel precision `Σ_w⁻¹ = diag(σ_w)⁻²`.
    pub process_channel_precision: Matrix,
    /// Channel precision `Σ_z⁻¹ = diag(σ_z)⁻²`.
    pub observation_channel_precision: Matrix,
    /// `Π_w = S(s_w²)⁻¹ ⊗ Σ_w⁻¹`.
    pub process_precision: Matrix,
    /// `Π_z = S(s_z²)⁻¹ ⊗ Σ_z⁻¹`.
    pub observation_precision: Matrix,
    /// `D̃ = D ⊗ I_n`.
    pub shift: Matrix,
    /// `D̃ − Ã`.
    pub state_error_operator: Matrix,
    /// `C̃ = I ⊗ C`.
    pub output: Matrix,
    /// G̃ and its parts.
    pub forward: ForwardModel,
}

/// The factors and their products: the update of eq. 5.4–5.5 as a few
/// constant matrices (the closed-loop analysis uses this form).
#[derive(Debug, Clone)]
pub struct FoldedAgent {
    /// The factors the products are formed from.
    pub factors: AgentFactors,
    /// `K = (D̃−Ã)ᵀΠ_w(D̃−Ã) + C̃ᵀΠ_zC̃`.
    pub belief_hessian: Matrix,
    /// `(D̃−Ã)ᵀΠ_w`: maps the prior ξ̃ into the belief update.
    pub prior_gain: Matrix,
    /// `C̃ᵀΠ_z`: maps ỹ into the belief update.
    pub output_gain: Matrix,
    /// `G̃ᵀΠ_z`: maps ỹ into the action update.
    pub action_output_gain: Matrix,
    /// `G̃ᵀΠ_zC̃`: maps μ̃ into the action update.
    pub action_belief_gain: Matrix,
}

/// The shift (derivative) operator `D` of size `(p+1)`: ones on the first
/// superdiagonal.
pub fn shift(p: usize) -> Matrix {
    Matrix::from_fn(p + 1, p + 1, |r, c| if c == r + 1 { Rational::one() } else { Rational::zero() })
}

impl AgentModel {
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

    /// The matrix of the prior dynamics: [`AgentModel::prior_dynamics`],
    /// or the plant's A.
    pub fn prior_matrix(&self) -> &Matrix {
        self.prior_dynamics.as_ref().unwrap_or(&self.a)
    }

    /// The same model at another embedding order (the warm-up orders of the
    /// on-line scenario use this).
    pub fn with_order(&self, order: usize) -> AgentModel {
        AgentModel { order, ..self.clone() }
    }

    /// The factors of eq. 5.2–5.5 with the ideal derivative precisions
    /// `S(s²)⁻¹` of both noises, whatever [`AgentModel::observation_precision`]
    /// says (the estimator precision needs the embedding:
    /// `exact::orders::derive_order` applies it). Fails only if a σ is zero
    /// or `A` is singular and the forward model is the steady-state one.
    pub fn factors(&self) -> Result<AgentFactors, SingularMatrix> {
        self.factors_with(temporal_precision(self.order, &self.observation.smoothness)?)
    }

    /// The factors with `observation_temporal_precision` (`(p+1) × (p+1)`) in
    /// place of `S(s_z²)⁻¹`.
    pub fn factors_with(&self, observation_temporal_precision: Matrix) -> Result<AgentFactors, SingularMatrix> {
        let p = self.order;
        let identity_p = Matrix::identity(p + 1);
        let sw = temporal_precision(p, &self.process.smoothness)?;
        let sz = observation_temporal_precision;
        let w = channel_precision(&self.process.sigma)?;
        let z = channel_precision(&self.observation.sigma)?;
        let shift_n = shift(p).kron(&Matrix::identity(self.states()));
        Ok(AgentFactors {
            order: p,
            process_precision: sw.kron(&w),
            observation_precision: sz.kron(&z),
            process_temporal_precision: sw,
            observation_temporal_precision: sz,
            process_channel_precision: w,
            observation_channel_precision: z,
            state_error_operator: shift_n.sub(&identity_p.kron(self.prior_matrix())),
            shift: shift_n,
            output: identity_p.kron(&self.c),
            forward: forward_model(self.forward_model, &self.a, &self.b, &self.c, self.d.as_ref(), p)?,
        })
    }

    /// Folds eq. 5.4–5.5 into constant matrices. Fails as
    /// [`AgentModel::factors`] does.
    pub fn fold(&self) -> Result<FoldedAgent, SingularMatrix> {
        Ok(self.fold_factors(self.factors()?))
    }

    /// The products of `factors` (which must be this model's, at its order).
    pub fn fold_factors(&self, factors: AgentFactors) -> FoldedAgent {
        let p = self.order;
        let q = self.outputs();
        let d = shift(p);
        let d_t = d.transpose();
        let sw = &factors.process_temporal_precision;
        let sz = &factors.observation_temporal_precision;
        let w = &factors.process_channel_precision;
        let z = &factors.observation_channel_precision;
        let a = self.prior_matrix();
        let a_t = a.transpose();
        let c_t = self.c.transpose();

        // (D⊗I − I⊗A)ᵀ (S⁻¹⊗W) (D⊗I − I⊗A), expanded by the mixed-product rule.
        let dt_sw = d_t.mul(sw);
        let process_part = dt_sw
            .mul(&d)
            .kron(w)
            .sub(&dt_sw.kron(&w.mul(a)))
            .sub(&sw.mul(&d).kron(&a_t.mul(w)))
            .add(&sw.kron(&a_t.mul(w).mul(a)));
        let ct_z = c_t.mul(z);
        let belief_hessian = process_part.add(&sz.kron(&ct_z.mul(&self.c)));
        let prior_gain = dt_sw.kron(w).sub(&sw.kron(&a_t.mul(w)));
        let output_gain = sz.kron(&ct_z);
        // A dense product, but in integers over each column's common
        // denominator: cheaper than summing the Toeplitz blocks in rationals.
        let action_output_gain = factors.forward.matrix.transpose().mul(&factors.observation_precision);
        let action_belief_gain = block_columns_times(&action_output_gain, q, &self.c, p);

        FoldedAgent { factors, belief_hessian, prior_gain, output_gain, action_output_gain, action_belief_gain }
    }
}

/// The generator `J` of the update's linear dynamics `z' = J z + c` over
/// `z = [μ̃; ũ]`, split by the learning rates: `J = base + α_μ perception +
/// α_u action`, with
///
/// ```text
/// J = [ D̃ − α_μ K   0 ]      c = [ α_μ ((D̃−Ã)ᵀΠ_w ξ̃ + C̃ᵀΠ_z ỹ) ]
///     [ α_u G̃ᵀΠ_zC̃  0 ]          [ −α_u G̃ᵀΠ_z ỹ               ]
/// ```
///
/// The forward-Euler step is `z ← z + h (J z + c)`, the exponential one
/// `z ← z + Ψ (J z + c)` with `Ψ = ∫₀ʰ e^{Jτ} dτ`. Perception and action
/// are integrated jointly: they are coupled through ε_y. The matrices are
/// laid out over the full-order `[μ̃; ũ]` (`(n + l)(p + 1)` square) whatever
/// the order of `folded`, with zeros for the orders above it, so that every
/// warm-up order shares one layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FlowGenerator {
    /// `D̃` in μ̃'s rows and columns.
    pub base: Matrix,
    /// `−K` in μ̃'s rows and columns.
    pub perception: Matrix,
    /// `G̃ᵀΠ_zC̃` in ũ's rows and μ̃'s columns.
    pub action: Matrix,
}

impl FlowGenerator {
    /// The generator of `folded` (one order of a model with `states` states,
    /// `inputs` inputs and full embedding order `full_order`).
    pub fn new(folded: &FoldedAgent, states: usize, inputs: usize, full_order: usize) -> FlowGenerator {
        let np = states * (full_order + 1);
        let size = np + inputs * (full_order + 1);
        let place = |row: usize, block: &Matrix| {
            let mut m = Matrix::zeros(size, size);
            m.set_block(row, 0, block);
            m
        };
        FlowGenerator {
            base: place(0, &folded.factors.shift),
            perception: place(0, &folded.belief_hessian.scale(&-Rational::one())),
            action: place(np, &folded.action_belief_gain),
        }
    }

    /// `J` at the learning rates `(a_mu, a_u)`.
    pub fn at(&self, a_mu: &Rational, a_u: &Rational) -> Matrix {
        self.base.add(&self.perception.scale(a_mu)).add(&self.action.scale(a_u))
    }
}

/// `M (I_{p+1} ⊗ C)` for `M` with `p+1` block columns of width `q`.
fn block_columns_times(m: &Matrix, q: usize, c: &Matrix, p: usize) -> Matrix {
    let n = c.cols();
    let mut out = Matrix::zeros(m.rows(), n * (p + 1));
    for b in 0..=p {
        let block = m.block(0, b * q, m.rows(), q).mul(c);
        out.set_block(0, b * n, &block);
    }
    out
}

impl AgentFactors {
    /// The prior `ξ̃ = (D̃ − Ã) μ̃_ref` that steers the belief to `μ̃_ref`.
    pub fn prior(&self, reference: &[Rational]) -> Vec<Rational> {
        self.state_error_operator.mul_vec(reference)
    }

    /// Free energy of eq. 5.3: `½ (ε_μᵀ Π_w ε_μ + ε_yᵀ Π_z ε_y)`.
    pub fn free_energy(&self, belief: &[Rational], output: &[Rational], prior: &[Rational]) -> Rational {
        let eps_mu: Vec<Rational> =
            self.state_error_operator.mul_vec(belief).iter().zip(prior).map(|(a, b)| a - b).collect();
        let eps_y: Vec<Rational> = output.iter().zip(self.output.mul_vec(belief)).map(|(a, b)| a - b).collect();
        let quad =
            |m: &Matrix, v: &[Rational]| m.mul_vec(v).iter().zip(v).fold(Rational::zero(), |acc, (a, b)| acc + a * b);
        (quad(&self.process_precision, &eps_mu) + quad(&self.observation_precision, &eps_y))
            / Rational::from_integer(2.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    fn random_model(seed: &mut u64, n: usize, q: usize, l: usize, p: usize, feedthrough: bool) -> AgentModel {
        let mut next = || {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            r((*seed % 11) as i64 - 5, 1 + (*seed >> 20) as i64 % 4)
        };
        let mut a = Matrix::from_fn(n, n, |_, _| next());
        for i in 0..n {
            a[(i, i)] -= r(7, 1); // diagonally dominant, so invertible
        }
        AgentModel {
            a,
            b: Matrix::from_fn(n, l, |_, _| next()),
            c: Matrix::from_fn(q, n, |_, _| next()),
            d: feedthrough.then(|| Matrix::from_fn(q, l, |_, _| next())),
            order: p,
            process: NoiseModel { sigma: (0..n).map(|i| r(1 + i as i64, 20)).collect(), smoothness: r(1, 10) },
            observation: NoiseModel { sigma: (0..q).map(|i| r(2 + i as i64, 30)).collect(), smoothness: r(1, 5) },
            observation_precision: ObservationPrecision::Ideal,
            forward_model: ForwardModelKind::SteadyState,
            prior_dynamics: None,
        }
    }

    /// The structured products equal the naive dense products, for both
    /// forward models (the Markov one with a singular A), with the plant's
    /// A as the prior's dynamics and with a prior of its own.
    #[test]
    fn folding_equals_dense_products() {
        let mut seed = 0x1234_5678_9abc_def1;
        let cases =
            [(1, 1, 1, 3, false), (2, 1, 1, 2, true), (3, 2, 2, 3, false), (2, 3, 1, 4, true), (4, 2, 3, 1, false)];
        let variants = [
            (ForwardModelKind::SteadyState, false),
            (ForwardModelKind::Markov, false),
            (ForwardModelKind::Markov, true),
        ];
        for ((n, q, l, p, ft), (kind, own_prior)) in
            cases.into_iter().flat_map(|case| variants.map(|variant| (case, variant)))
        {
            let mut m = random_model(&mut seed, n, q, l, p, ft);
            if own_prior {
                m.prior_dynamics = Some(random_model(&mut seed, n, 1, 1, 0, false).a);
            }
            if kind == ForwardModelKind::Markov {
                m.forward_model = kind;
                for j in 0..n {
                    m.a[(n - 1, j)] = if n == 1 { r(0, 1) } else { m.a[(0, j)].clone() };
                }
                assert!(m.a.inverse().is_err());
            }
            let f = m.fold().unwrap();
            let dense_a = Matrix::identity(p + 1).kron(m.prior_dynamics.as_ref().unwrap_or(&m.a));
            let state_error_operator = shift(p).kron(&Matrix::identity(n)).sub(&dense_a);
            let c_tilde = Matrix::identity(p + 1).kron(&m.c);
            let pw = f.factors.process_precision.clone();
            let pz = f.factors.observation_precision.clone();
            let g = &f.factors.forward.matrix;
            let expect_k = state_error_operator
                .transpose()
                .mul(&pw)
                .mul(&state_error_operator)
                .add(&c_tilde.transpose().mul(&pz).mul(&c_tilde));
            assert_eq!(f.belief_hessian, expect_k);
            assert_eq!(f.prior_gain, state_error_operator.transpose().mul(&pw));
            assert_eq!(f.output_gain, c_tilde.transpose().mul(&pz));
            assert_eq!(f.action_output_gain, g.transpose().mul(&pz));
            assert_eq!(f.action_belief_gain, g.transpose().mul(&pz).mul(&c_tilde));
            assert_eq!(f.factors.state_error_operator, state_error_operator);
        }
    }

    #[test]
    fn prior_of_the_thesis_example() {
        // Point mass, p = 3, μ_ref = [2, 0, 0, 0]: ξ = (D − Ã) μ_ref = [2, 0, 0, 0] (section 5.4.1).
        let one = |x: i64| Matrix::from_rows(alloc::vec![alloc::vec![r(x, 1)]]);
        let noise = NoiseModel { sigma: alloc::vec![r(1, 20)], smoothness: r(1, 10) };
        let m = AgentModel {
            a: one(-1),
            b: one(1),
            c: one(1),
            d: None,
            order: 3,
            process: noise.clone(),
            observation: noise,
            observation_precision: ObservationPrecision::Ideal,
            forward_model: ForwardModelKind::SteadyState,
            prior_dynamics: None,
        };
        let f = m.factors().unwrap();
        let reference = [r(2, 1), r(0, 1), r(0, 1), r(0, 1)];
        assert_eq!(f.prior(&reference), alloc::vec![r(2, 1), r(0, 1), r(0, 1), r(0, 1)]);
        // At μ = μ_ref and ỹ = C̃ μ_ref both errors vanish.
        assert_eq!(f.free_energy(&reference, &reference, &f.prior(&reference)), r(0, 1));
        // With μ = 0, ỹ = 0: F = ½ ξᵀ Π_w ξ = ½ · 2² · S⁻¹[0][0] / σ².
        let zero = [r(0, 1), r(0, 1), r(0, 1), r(0, 1)];
        assert_eq!(
            f.free_energy(&zero, &zero, &f.prior(&reference)),
            r(800, 1) * &f.process_temporal_precision[(0, 0)]
        );
    }

    #[test]
    fn a_prior_of_its_own_draws_a_double_integrator_to_its_set_point() {
        // x' = A_prior (x − x_ref) with A_prior = [[0, 1], [−4, −4]]: at rest
        // at x_ref = [1, 0] the prior error vanishes, at rest at 0 the
        // belief's velocity error is −A_prior x_ref = [0, 4] (a pull towards
        // position 1), where the plant's own A = [[0, 1], [0, 0]] exerts none.
        let m = |rows: &[[i64; 2]; 2]| {
            Matrix::from_rows(rows.iter().map(|row| row.iter().map(|&v| r(v, 1)).collect()).collect())
        };
        let noise = NoiseModel { sigma: alloc::vec![r(1, 20), r(1, 20)], smoothness: r(1, 10) };
        let mut model = AgentModel {
            a: m(&[[0, 1], [0, 0]]),
            b: Matrix::from_rows(alloc::vec![alloc::vec![r(0, 1)], alloc::vec![r(1, 1)]]),
            c: Matrix::from_rows(alloc::vec![alloc::vec![r(1, 1), r(0, 1)]]),
            d: None,
            order: 2,
            process: noise.clone(),
            observation: NoiseModel { sigma: alloc::vec![r(1, 20)], smoothness: r(1, 10) },
            observation_precision: ObservationPrecision::Ideal,
            forward_model: ForwardModelKind::Markov,
            prior_dynamics: None,
        };
        let reference: Vec<Rational> = [1, 0, 0, 0, 0, 0].iter().map(|&v| r(v, 1)).collect();
        let zero = alloc::vec![r(0, 1); 6];
        let thesis = model.factors().unwrap();
        assert_eq!(thesis.prior(&reference), zero, "the plant's A: no pull on position");
        model.prior_dynamics = Some(m(&[[0, 1], [-4, -4]]));
        let own = model.factors().unwrap();
        let xi = own.prior(&reference);
        assert_eq!(xi, [0, 4, 0, 0, 0, 0].iter().map(|&v| r(v, 1)).collect::<Vec<_>>());
        assert_eq!(own.free_energy(&reference, &reference[..3], &xi), r(0, 1));
        // The forward model is the plant's either way.
        assert_eq!(own.forward.matrix, thesis.forward.matrix);
    }
}
