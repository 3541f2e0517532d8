//! [`Model`] → [`Derived`]: every matrix the agent uses, exactly, for the full
//! embedding order and for each warm-up order below it.

use activeinf_runtime::exact::folding::FoldedAgent;
use activeinf_runtime::exact::stencil::DifferenceMatrix;
use activeinf_runtime::exact::Matrix;

use crate::validate::Model;

/// The exact matrices of one embedding order.
pub struct OrderDerived {
    /// The embedding order k.
    pub order: usize,
    /// Stencil weights of order k (rows of `h^d y^(d)`).
    pub stencil: DifferenceMatrix,
    /// `E_k ⊗ I_q`, rows divided by `h^d`.
    pub difference: Matrix,
    /// Folded update matrices of order k.
    pub folded: FoldedAgent,
}

/// Everything the emitter needs.
pub struct Derived {
    /// The validated input.
    pub model: Model,
    /// Orders `0..=p`; the last one is the full order.
    pub orders: Vec<OrderDerived>,
}

impl Derived {
    /// The full-order matrices.
    pub fn full(&self) -> &OrderDerived {
        self.orders.last().expect("orders 0..=p are never empty")
    }
}

/// Derives all orders. Validation has already checked that A is invertible
/// and every σ positive, so folding cannot fail; if it did, the error names
/// the order.
pub fn derive(model: Model) -> syn::Result<Derived> {
    let q = model.agent.outputs();
    let mut orders = Vec::with_capacity(model.agent.order + 1);
    for k in 0..=model.agent.order {
        let folded = model.agent.with_order(k).fold().map_err(|e| {
            syn::Error::new(model.span, format!("cannot fold the agent at embedding order {k}: {e}"))
        })?;
        let stencil = DifferenceMatrix::new(model.stencil, k, model.accuracy);
        let difference = stencil.for_channels(&model.sample_time, q);
        orders.push(OrderDerived { order: k, stencil, difference, folded });
    }
    Ok(Derived { model, orders })
}
