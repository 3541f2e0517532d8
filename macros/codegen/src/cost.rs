//! The multiply-add cost model of the full-order step, and the form of the
//! perception update it chooses: an analysis of [`Derived`] that the emitter
//! runs once and passes to every generated item.

use activeinf_exact::Matrix;
use num_traits::Zero;

use crate::derive::Derived;
use crate::validate::UpdateForm;
use activeinf_exact::spec::Integrator;

/// How the emitted full-order step evaluates eq. 5.4.
///
/// Both forms compute the same update. The factored one multiplies by the
/// sparse factors in turn, so its chain from μ̃_k to μ̃_{k+1} runs through
/// three products; the transition form folds the learning rate and the Euler
/// step into a run-time matrix `T = I + hD̃ − hα_μK` and that chain is a
/// single product, at the price of a dense T. The input's `update_form`
/// decides; without it the rule is a count: the transition form whenever
/// even a dense T costs no more multiply-adds than the factored step. That
/// keeps large models, whose step time is the arithmetic, factored; for a
/// small model whose count is a little higher in transition form the
/// shorter chain may still be faster, which is what `update_form` is for.
pub enum BeliefUpdate {
    /// The sparse factors (D̃−Ã), Π_w, (D̃−Ã)ᵀ, C̃ᵀ in turn.
    Factored,
    /// One product with the run-time matrix `T = I + hD̃ − hα_μK`.
    Transition {
        /// `K = (D̃−Ã)ᵀΠ_w(D̃−Ã) + C̃ᵀΠ_zC̃`.
        belief_hessian: Matrix,
    },
}

impl BeliefUpdate {
    /// The name used in the macro input and in `UPDATE_FORM`.
    pub fn name(&self) -> &'static str {
        match self {
            BeliefUpdate::Factored => UpdateForm::Factored.name(),
            BeliefUpdate::Transition { .. } => UpdateForm::Transition.name(),
        }
    }
}

/// The chosen update form and what one full-order step costs in it.
pub struct StepCost {
    /// The form of the perception update.
    pub update: BeliefUpdate,
    /// Multiply-adds of one full-order step in that form.
    pub multiply_adds: usize,
}

/// Chooses the update form of `d` (its `update_form`, or the cheaper one) and
/// counts the multiply-adds of its full-order step.
pub fn analyse(d: &Derived) -> StepCost {
    let np = d.full().factors.state_error_operator.rows();
    if d.model.integrator == Integrator::Exponential {
        // The gradients from the factors, then one dense product with Ψ over [μ̃; ũ].
        let size = np + d.full().factors.forward.matrix.cols();
        let euler = factored_multiply_adds(d) - exponential_excess(d);
        return StepCost { multiply_adds: euler + size * size, update: BeliefUpdate::Factored };
    }
    let transition = match d.model.update_form {
        Some(form) => form == UpdateForm::Transition,
        None => transition_multiply_adds(d, np * np) <= factored_multiply_adds(d),
    };
    if transition {
        let belief_hessian = d.full().fold(&d.model.agent).belief_hessian;
        let n = d.model.agent.states();
        let entries = (0..np).flat_map(|r| (0..np).map(move |c| (r, c)));
        let used = entries.filter(|&(r, c)| transition_entry(&belief_hessian, n, r, c)).count();
        StepCost {
            multiply_adds: transition_multiply_adds(d, used),
            update: BeliefUpdate::Transition { belief_hessian },
        }
    } else {
        StepCost { multiply_adds: factored_multiply_adds(d), update: BeliefUpdate::Factored }
    }
}

/// Whether `T = I + hD̃ − hα_μK` can be non-zero at `(r, c)` for some α_μ,
/// with `n` states and `K` the `belief_hessian`.
pub fn transition_entry(belief_hessian: &Matrix, n: usize, r: usize, c: usize) -> bool {
    r == c || c == r + n || !belief_hessian[(r, c)].is_zero()
}

/// Multiply-adds of one factored full-order step: the terms of every
/// constant-matrix product (E; (D̃−Ã) and C̃ forward and transposed; Π_w;
/// Π_z; G̃ᵀ) plus forward Euler (two per belief entry with a higher order,
/// one otherwise, one per action entry). Products by ±1, which the emitted
/// code writes as additions, are counted too.
fn factored_multiply_adds(d: &Derived) -> usize {
    let full = d.full();
    let f = &full.factors;
    let n = d.model.agent.states();
    let np = f.state_error_operator.rows();
    let lp = f.forward.matrix.cols();
    full.difference.nonzeros()
        + 2 * f.state_error_operator.nonzeros()
        + 2 * f.output.nonzeros()
        + f.process_precision.nonzeros()
        + f.observation_precision.nonzeros()
        + f.forward.matrix.nonzeros()
        + 2 * (np - n)
        + n
        + lp
}

/// What forward Euler adds to the factored products and the exponential
/// update does not: two per belief entry with a higher order, one per other
/// entry of μ̃ and ũ (the exponential update forms its rates of change with
/// one multiply-add per entry of [μ̃; ũ] instead).
fn exponential_excess(d: &Derived) -> usize {
    let np = d.full().factors.state_error_operator.rows();
    np - d.model.agent.states()
}

/// Multiply-adds of one transition-form step whose T has
/// `transition_entries` entries: E; Π_z twice (on ỹ and on ε_y); C̃ forward
/// and transposed; G̃ᵀ; T; one per belief entry for the scaled drive and one
/// per action entry.
fn transition_multiply_adds(d: &Derived, transition_entries: usize) -> usize {
    let full = d.full();
    let f = &full.factors;
    let np = f.state_error_operator.rows();
    let lp = f.forward.matrix.cols();
    full.difference.nonzeros()
        + 2 * f.output.nonzeros()
        + 2 * f.observation_precision.nonzeros()
        + f.forward.matrix.nonzeros()
        + transition_entries
        + np
        + lp
}
