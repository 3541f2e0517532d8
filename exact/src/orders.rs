//! The exact matrices of every embedding order `0..=p` an on-line agent
//! passes through while its sample window fills, and the six tables each
//! order runs from. Shared by the macro (which emits them) and the run-time
//! agent (which rounds them at construction).

use alloc::vec::Vec;

use super::agent_model::{AgentFactors, AgentModel, FoldedAgent, ObservationPrecision};
use super::estimator::estimator_precision;
use super::stencil::{DifferenceMatrix, Embedding};
use super::{Matrix, Rational, SingularMatrix};

/// The exact matrices of one embedding order.
#[derive(Debug, Clone)]
pub struct ExactOrder {
    /// The embedding order k.
    pub order: usize,
    /// Stencil weights of order k (rows of `h^d y^(d)`).
    pub stencil: DifferenceMatrix,
    /// `E_k ⊗ I_q`, rows divided by `h^d`.
    pub difference: Matrix,
    /// The factors of the update at order k.
    pub factors: AgentFactors,
}

/// Names of the tables of [`ExactOrder::tables`], in order; they are the
/// field names of `sparse::OrderTables`.
pub const TABLE_NAMES: [&str; 6] =
    ["difference", "state_error_operator", "output", "process_precision", "observation_precision", "forward_model"];

impl ExactOrder {
    /// The six matrices an order runs from, in [`TABLE_NAMES`] order.
    pub fn tables(&self) -> [&Matrix; 6] {
        let f = &self.factors;
        [
            &self.difference,
            &f.state_error_operator,
            &f.output,
            &f.process_precision,
            &f.observation_precision,
            &f.forward.matrix,
        ]
    }

    /// The folded products of this order's factors; `model` is the model
    /// the order was derived from.
    pub fn fold(&self, model: &AgentModel) -> FoldedAgent {
        model.with_order(self.order).fold_factors(self.factors.clone())
    }
}

/// Orders `0..=model.order` for the output `embedding` at sample time `h`,
/// with the observation precision `model.observation_precision` asks for.
/// Fails only if A is singular (with the steady-state forward model) or a σ is zero. `h` and the smoothnesses
/// must be positive.
pub fn derive_orders(
    model: &AgentModel,
    embedding: &Embedding,
    h: &Rational,
) -> Result<Vec<ExactOrder>, SingularMatrix> {
    (0..=model.order).map(|k| derive_order(model, embedding, h, k)).collect()
}

/// The one order `k ≤ model.order` of [`derive_orders`].
pub fn derive_order(
    model: &AgentModel,
    embedding: &Embedding,
    h: &Rational,
    k: usize,
) -> Result<ExactOrder, SingularMatrix> {
    let stencil = embedding.matrix(k, model.order);
    let model_k = model.with_order(k);
    let factors = match model.observation_precision {
        ObservationPrecision::Ideal => model_k.factors()?,
        ObservationPrecision::Estimator => {
            model_k.factors_with(estimator_precision(&stencil, h, &model.observation.smoothness)?)?
        }
    };
    let difference = stencil.for_channels(h, model.outputs());
    Ok(ExactOrder { order: k, stencil, difference, factors })
}
