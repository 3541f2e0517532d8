//! [`Derived`] → one agent type. The full-order update is straight-line code
//! in which products by exact zeros are absent and products by ±1 are plain
//! additions, with perception in the form the cost analysis chose
//! (`full_order`); the warm-up orders (while the window fills) run from
//! sparse tables, out of line (`warm_up`), or every order runs the exact
//! flow (`exponential`). Every matrix constant has an `_EXACT` twin
//! (`constants`). The struct (`structure`), its constructors
//! (`constructor`), stepping (`step`, `update`), `accessors` and the
//! `Controller` and `Agent` implementations (`traits`) hand what does not
//! depend on the model to the runtime.

mod accessors;
mod constants;
mod constructor;
mod exponential;
mod full_order;
mod step;
mod structure;
mod traits;
mod update;
mod warm_up;

use activeinf_exact::stencil::Embedding;
use proc_macro2::TokenStream;
use quote::quote;

use super::plan::UpdatePlan;
use super::tokens::index;
use super::{Context, Sizes};
use crate::cost::{self, BeliefUpdate, StepCost};
use crate::derive::Derived;

/// What only a controller's items read: its cost analysis, its tables and
/// its output estimator.
pub(crate) struct Role {
    cost: StepCost,
    /// The orders the agent has tables for ([`Derived::orders`]) and the
    /// index of the full order's table, the last.
    tables: usize,
    full_table: usize,
    /// The output estimator's name, accuracy order and description.
    stencil_name: &'static str,
    accuracy: usize,
    description: String,
}

/// The context of a controller's item emitters.
type Cx<'a> = Context<'a, Derived, Role>;

impl<'a> Cx<'a> {
    fn controller(d: &'a Derived, runtime: Option<&syn::Path>) -> Self {
        let agent = &d.model.agent;
        let p = agent.order;
        let (stencil_name, accuracy, description) = match d.model.embedding {
            Embedding::Stencil { stencil, accuracy, stride: 1 } => {
                (stencil.name(), accuracy, format!("{} differences of accuracy {accuracy}", stencil.name()))
            }
            Embedding::Stencil { stencil, accuracy, stride } => (
                stencil.name(),
                accuracy,
                format!("{} differences of accuracy {accuracy} over samples {stride} periods apart", stencil.name()),
            ),
            Embedding::LeastSquares { degree, .. } => {
                ("least_squares", degree + 1 - p, format!("a least-squares (Savitzky–Golay) fit of degree {degree}"))
            }
        };
        let sizes = Sizes {
            states: agent.states(),
            outputs: agent.outputs(),
            inputs: agent.inputs(),
            order: p,
            input_order: p,
            window_len: d.full().stencil.window_len(),
        };
        let role = Role {
            cost: cost::analyse(d),
            tables: d.orders.len(),
            full_table: d.orders.len() - 1,
            stencil_name,
            accuracy,
            description,
        };
        let exponential = d.model.integrator == activeinf_exact::spec::Integrator::Exponential;
        Context::new(d, runtime, sizes, d.model.scalar, exponential, role)
    }

    /// The table-driven update's scratch, sized by the runtime's own rule.
    fn scratch_len(&self) -> TokenStream {
        let private = &self.private;
        let [n_, q_, l_, p_] = [self.n, self.q, self.l, self.p].map(index);
        quote!(#private::OrderTables::scratch_len(#n_, #q_, #l_, #p_))
    }

    /// The run-time state the chosen update form adds.
    fn plan(&self) -> UpdatePlan {
        if self.exponential {
            exponential::plan(self)
        } else if matches!(self.role.cost.update, BeliefUpdate::Transition { .. }) {
            full_order::transition_plan(self)
        } else {
            UpdatePlan::default()
        }
    }
}

/// Emits the agent type; its runtime items are those of the facade at
/// `runtime` ([`RuntimePath`](super::RuntimePath)).
pub fn emit(d: &Derived, runtime: Option<&syn::Path>) -> TokenStream {
    let cx = Cx::controller(d, runtime);
    let name = &d.model.name;
    let plan = cx.plan();
    let structure = structure::structure(&cx, &plan);
    let constants = constants::constants(&cx);
    let constructors = constructor::constructors(&cx, &plan);
    let step = step::step(&cx);
    let update = update::update(&cx);
    let step_missing = step::step_missing(&cx);
    let accessors = accessors::accessors(&cx, &plan);
    let warm_up = if cx.exponential { exponential::items(&cx) } else { warm_up::warm_up(&cx) };
    let full_order = full_order::full_order(&cx);
    let traits = traits::traits(&cx);
    quote! {
        #structure

        #[allow(clippy::excessive_precision, clippy::unreadable_literal, clippy::approx_constant)]
        impl #name {
            #constants
            #constructors
            #step
            #update
            #step_missing
            #accessors
            #warm_up
            #full_order
        }

        #traits
    }
}
