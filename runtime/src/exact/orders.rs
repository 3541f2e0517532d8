//! The exact matrices of every embedding order `0..=p` an on-line agent
//! passes through while its sample window fills, and the ten tables each
//! order runs from. Shared by the macro (which emits them) and the run-time
//! agent (which rounds them at construction).

use alloc::vec::Vec;

use super::folding::{AgentModel, FoldedAgent};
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
    /// Folded update matrices of order k.
    pub folded: FoldedAgent,
}

/// Names of the tables of [`ExactOrder::tables`], in order; they are the
/// field names of `sparse::OrderTables`.
pub const TABLE_NAMES: [&str; 10] = [
    "difference",
    "belief_gain",
    "prior_gain",
    "output_gain",
    "action_output_gain",
    "action_belief_gain",
    "model_error",
    "output",
    "process_precision",
    "observation_precision",
];

impl ExactOrder {
    /// The ten matrices an order runs from, in [`TABLE_NAMES`] order.
    pub fn tables(&self) -> [&Matrix; 10] {
        let f = &self.folded;
        [
            &self.difference,
            &f.belief_gain,
            &f.prior_gain,
            &f.output_gain,
            &f.action_output_gain,
            &f.action_belief_gain,
            &f.model_error,
            &f.output,
            &f.process_precision,
            &f.observation_precision,
        ]
    }
}

/// Orders `0..=model.order` for the output `embedding` at sample time `h`.
/// Fails only if A is singular or a σ is zero.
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
    let folded = model.with_order(k).fold()?;
    let stencil = embedding.matrix(k, model.order);
    let difference = stencil.for_channels(h, model.outputs());
    Ok(ExactOrder { order: k, stencil, difference, folded })
}
