//! [`Model`] → [`Derived`]: every matrix the agent uses, exactly, for the full
//! embedding order and for each warm-up order below it.

use activeinf_exact::agent_model::FlowGenerator;
use activeinf_exact::orders::{derive_orders, ExactOrder};
use activeinf_exact::spec::Integrator;

use crate::validate::Model;

/// Everything the emitter needs.
pub struct Derived {
    /// The validated input.
    pub model: Model,
    /// Orders `0..=p`; the last one is the full order.
    pub orders: Vec<ExactOrder>,
    /// With `integrator: exponential`, the generator J of each order's
    /// update, split by the rates; empty otherwise.
    pub flow_generators: Vec<FlowGenerator>,
}

impl Derived {
    /// The full-order matrices.
    pub fn full(&self) -> &ExactOrder {
        self.orders.last().expect("orders 0..=p are never empty")
    }
}

/// Derives all orders. Validation has already checked that A is invertible
/// and every σ positive, so this cannot fail in practice; if it did, the
/// error says why.
pub fn derive(model: Model) -> syn::Result<Derived> {
    let orders = derive_orders(&model.agent, &model.embedding, &model.sample_time)
        .map_err(|e| syn::Error::new(model.span, format!("cannot fold the agent: {e}")))?;
    let agent = &model.agent;
    let flow_generators = match model.integrator {
        Integrator::Euler => Vec::new(),
        Integrator::Exponential => orders
            .iter()
            .map(|order| FlowGenerator::new(&order.fold(agent), agent.states(), agent.inputs(), agent.order))
            .collect(),
    };
    Ok(Derived { model, orders, flow_generators })
}
