//! The full-order path: ỹ from the window and one step of perception and
//! action, unrolled into straight-line code in which products by exact zeros
//! are absent and products by ±1 are plain additions. The action's half is
//! the same in both update forms; perception is factored or runs one product
//! with the transition matrix, whose run-time state ([`transition_plan`]) this
//! module also emits.

use std::collections::BTreeSet;

use activeinf_exact::rounding::RecursiveDifferences;
use activeinf_exact::{Matrix, Rational};
use num_traits::{One, Signed, Zero};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::super::plan::UpdatePlan;
use super::super::tokens::{
    balanced_sum, column_terms, elements, index, let_sum, linear, row_terms, scalars, window_after_push,
};
use super::Cx;
use crate::cost::{transition_entry, BeliefUpdate};

/// The transition form's run-time state: the transition matrix for the
/// current perception rate and the prior's force for the current reference.
pub(super) fn transition_plan(cx: &Cx) -> UpdatePlan {
    let [np_, full_] = [cx.np, cx.role.full_table].map(index);
    let ty = &cx.ty;
    UpdatePlan {
        fields: quote! {
            /// `T = I + hD̃ − hα_μ K` for the current perception rate.
            transition: [[#ty; #np_]; #np_],
            /// `b = (D̃−Ã)ᵀ Π_w ξ̃` for the current reference.
            prior_force: [#ty; #np_],
        },
        init: quote! {
            transition: Self::transition_matrix(Self::DEFAULT_LEARNING_RATES),
            prior_force: [0.0; #np_],
        },
        on_rates: quote!(self.transition = Self::transition_matrix(rates);),
        on_reference: quote! {
            let mut weighted = [0.0; #np_];
            Self::TABLES[#full_].process_precision.mul_into(&self.prior, &mut weighted);
            self.prior_force = [0.0; #np_];
            Self::TABLES[#full_].state_error_operator.transpose_mul_add(&weighted, &mut self.prior_force);
        },
    }
}

/// `transition_matrix` (transition form only), `differentiate_full` and
/// `update_full`.
pub(super) fn full_order(cx: &Cx) -> TokenStream {
    let (private, ty, generic) = (&cx.private, &cx.ty, &cx.generic);
    let [n_, np_] = [cx.n, cx.np].map(index);
    let formed_in = format!(" for the perception rate in `rates`, formed in {} from", cx.scalar.name());
    let transition_matrix = match cx.role.cost.update {
        BeliefUpdate::Transition { .. } => quote! {
            /// The transition matrix `T = I + hD̃ − hα_μ K` of the perception update
            #[doc = #formed_in]
            /// [`Self::BELIEF_HESSIAN`] (entries that are zero for every rate stay zero).
            pub fn transition_matrix(rates: #private::LearningRates #generic) -> [[#ty; #np_]; #np_] {
                #private::transition_matrix(&Self::BELIEF_HESSIAN, #n_, Self::SAMPLE_TIME, rates.perception)
            }
        },
        BeliefUpdate::Factored => TokenStream::new(),
    };
    let differentiate = match &cx.d.single_precision {
        None => differentiate(cx),
        Some(single) => recursive_differences(cx, &single.form),
    };
    let update_full = if cx.exponential { TokenStream::new() } else { update_full(cx) };
    quote! {
        #transition_matrix

        #differentiate

        #update_full
    }
}

/// `differentiate_full`: ỹ = DIFFERENCE · window, unrolled for a short or
/// sparse window; for a long dense one (a least-squares fit) the same sum as
/// a loop over [`DIFFERENCE`](super::constants), which would otherwise be
/// emitted twice, once as the constant and once as literals in the code.
/// Either reads the window as it is after the push of the newest sample `y`
/// from the samples `before` it and `y` itself (`tokens::window_after_push`):
/// the full-order path forms ỹ before it stores `y`.
fn differentiate(cx: &Cx) -> TokenStream {
    let (private, ty) = (&cx.private, &cx.ty);
    let [q_, qw_, qp_] = [cx.q, cx.qw, cx.qp].map(index);
    let difference = &cx.d.full().difference;
    let nonzeros = difference.row_iter().flatten().filter(|v| !v.is_zero()).count();
    // E ⊗ I_q has at most qp·w non-zero entries of its qp·qw.
    let dense = 4 * nonzeros >= 3 * cx.qp * cx.w;
    if dense && nonzeros > DENSE_DIFFERENCE_TERMS {
        return quote! {
            /// ỹ = DIFFERENCE · window after the push of `y`, a loop over the constant's rows.
            #[inline]
            fn differentiate_full(before: &[#ty; #qw_], y: &[#ty; #q_]) -> [#ty; #qp_] {
                #private::differentiate_dense(&Self::DIFFERENCE, before, y)
            }
        };
    }
    let one = Rational::one();
    let window = window_after_push("before", "y", cx.qw, cx.q);
    let rows = (0..cx.qp).map(|r| linear(row_terms(difference, r, &window, &one), cx.scalar));
    quote! {
        /// ỹ = DIFFERENCE · window after the push of `y`, unrolled.
        #[inline]
        // The rows hold negated terms `(-(w * d))`, which this lint mistakes for a lost comma.
        #[allow(clippy::possible_missing_comma)]
        fn differentiate_full(before: &[#ty; #qw_], y: &[#ty; #q_]) -> [#ty; #qp_] {
            [#(#rows),*]
        }
    }
}

/// `differentiate_full` of a `scalar: f32` agent: ỹ = DIFFERENCE · window
/// in recursive form (`activeinf_exact::rounding`). The grid samples of each
/// output, then their differences level by level (each only where a row
/// needs it), then each row as its weighted sum of one level's differences
/// (the level whose rounding is least), summed pairwise: the evaluation
/// order whose rounding the compile-time bound is for.
fn recursive_differences(cx: &Cx, form: &RecursiveDifferences) -> TokenStream {
    let (ty, q) = (&cx.ty, cx.q);
    let [q_, qw_, qp_] = [cx.q, cx.qw, cx.qp].map(index);
    let window = window_after_push("before", "y", cx.qw, cx.q);
    let name = |level: usize, output: usize, j: usize| format_ident!("diff_{}_{}_{}", level, output, j);
    let top = form.rows.iter().map(|row| row.level).max().unwrap_or(0);
    // needed[level] holds the (output, index) pairs some row or a level above reads.
    let mut needed: Vec<BTreeSet<(usize, usize)>> = vec![BTreeSet::new(); top + 1];
    for row in &form.rows {
        for (j, w) in row.weights.iter().enumerate() {
            if !w.is_zero() {
                needed[row.level].insert((row.output, j));
            }
        }
    }
    for level in (1..=top).rev() {
        let above: Vec<(usize, usize)> = needed[level].iter().copied().collect();
        for (output, j) in above {
            needed[level - 1].insert((output, j));
            needed[level - 1].insert((output, j + 1));
        }
    }
    let mut lets = Vec::new();
    for (level, entries) in needed.iter().enumerate() {
        for &(output, j) in entries {
            let var = name(level, output, j);
            lets.push(if level == 0 {
                let at = &window[form.grid_sample(j) * q + output];
                quote!(let #var = #at;)
            } else {
                let (newer, older) = (name(level - 1, output, j + 1), name(level - 1, output, j));
                quote!(let #var = #newer - #older;)
            });
        }
    }
    let rows = form.rows.iter().map(|row| {
        let terms = row.weights.iter().enumerate().filter(|(_, w)| !w.is_zero()).map(|(j, w)| {
            let var = name(row.level, row.output, j);
            let term = linear([(w.abs(), quote!(#var))], cx.scalar);
            if w.is_negative() {
                quote!((-(#term)))
            } else {
                term
            }
        });
        balanced_sum(terms.collect())
    });
    quote! {
        /// ỹ = DIFFERENCE · window by recursive differences (thesis eq. 4.12): the
        /// differences of neighbouring grid samples, of those, …, and each order as
        /// a weighted sum of its own level's differences, which rounds least in f32.
        #[inline]
        // The pairwise sums hold negated terms `(-(w * d))`, which this lint mistakes for a lost comma.
        #[allow(clippy::possible_missing_comma)]
        fn differentiate_full(before: &[#ty; #qw_], y: &[#ty; #q_]) -> [#ty; #qp_] {
            #(#lets)*
            [#(#rows),*]
        }
    }
}

/// Above this many terms a dense difference is a loop, not unrolled. Plain
/// stencils are not dense (row d reads d + o of the window's samples); a
/// least-squares fit is, and over a long window its terms dominate the
/// expansion.
const DENSE_DIFFERENCE_TERMS: usize = 512;

/// Names of the full-order step's operands and intermediate values.
struct Operands {
    mu: Vec<TokenStream>,
    y: Vec<TokenStream>,
    eps_y: Vec<TokenStream>,
    pi_eps_y: Vec<TokenStream>,
    grad_u: Vec<TokenStream>,
}

/// `update_full`: perception in the chosen form, then the action.
fn update_full(cx: &Cx) -> TokenStream {
    let ops = Operands {
        mu: elements("mu", cx.np),
        y: elements("y", cx.qp),
        eps_y: scalars("eps_y", cx.qp),
        pi_eps_y: scalars("pi_eps_y", cx.qp),
        grad_u: scalars("grad_u", cx.ld),
    };
    let action_half = action_half(cx, &ops);
    let action_euler = (0..cx.ld).map(|r| {
        let (grad, ri) = (&ops.grad_u[r], index(r));
        quote!(self.action[#ri] -= dt_alpha_u * #grad;)
    });
    let (belief_update, update_doc) = match &cx.role.cost.update {
        BeliefUpdate::Factored => (
            factored_perception(cx, &ops, action_half),
            "Full-order perception and action, unrolled: the prediction errors \
             `eps_mu = (D̃−Ã)μ̃ − ξ̃` and `eps_y = ỹ − C̃μ̃` (eq. 5.2), their precision-weighted forms \
             `pi_eps_mu = Π_w eps_mu` and `pi_eps_y = Π_z eps_y`, the gradients of eq. 5.4 \
             (`grad_mu = (D̃−Ã)ᵀ pi_eps_mu − C̃ᵀ pi_eps_y`) and eq. 5.5 (`grad_u = G̃ᵀ pi_eps_y`), then \
             forward Euler.",
        ),
        BeliefUpdate::Transition { belief_hessian } => (
            transition_perception(cx, &ops, action_half, belief_hessian),
            "Full-order perception and action, unrolled. Perception (eq. 5.4 with forward Euler) is \
             `μ̃ ← T μ̃ + hα_μ drive` with the transition matrix `t = I + hD̃ − hα_μ BELIEF_HESSIAN` and \
             `drive = b + C̃ᵀ pi_y`, `pi_y = Π_z ỹ`, `b = (D̃−Ã)ᵀ Π_w ξ̃`: the chain from μ̃ to the next \
             μ̃ is one product. Action (eq. 5.5): `eps_y = ỹ − C̃μ̃`, `pi_eps_y = Π_z eps_y`, \
             `grad_u = G̃ᵀ pi_eps_y`, then forward Euler.",
        ),
    };
    quote! {
        #[doc = #update_doc]
        // Inlined into `step`, whose ỹ it then reads from registers, and into `update`.
        #[inline(always)]
        #[allow(clippy::neg_multiply, clippy::double_neg, unused_variables)]
        fn update_full(&mut self) {
            let mu = self.belief;
            let y = self.output;
            let dt = Self::SAMPLE_TIME;
            let dt_alpha_mu = dt * self.rates.perception;
            let dt_alpha_u = dt * self.rates.action;
            #belief_update
            #(#action_euler)*
        }
    }
}

/// The action's half of the step, the same in both forms: `eps_y = ỹ − C̃μ̃`,
/// `pi_eps_y = Π_z eps_y`, `grad_u = G̃ᵀ pi_eps_y`.
fn action_half(cx: &Cx, ops: &Operands) -> TokenStream {
    let f = &cx.d.full().factors;
    let (one, minus_one) = (Rational::one(), -Rational::one());
    let output_errors = (0..cx.qp).map(|r| {
        let terms =
            std::iter::once((one.clone(), ops.y[r].clone())).chain(row_terms(&f.output, r, &ops.mu, &minus_one));
        let_sum(&ops.eps_y[r], terms, cx.scalar)
    });
    let weighted_output_errors = (0..cx.qp)
        .map(|r| let_sum(&ops.pi_eps_y[r], row_terms(&f.observation_precision, r, &ops.eps_y, &one), cx.scalar));
    let action_gradient =
        (0..cx.ld).map(|r| let_sum(&ops.grad_u[r], column_terms(&f.forward.matrix, r, &ops.pi_eps_y, &one), cx.scalar));
    quote! {
        #(#output_errors)*
        #(#weighted_output_errors)*
        #(#action_gradient)*
    }
}

/// Perception through the sparse factors in turn, with the action's half
/// between the state errors and their weighting.
fn factored_perception(cx: &Cx, ops: &Operands, action_half: TokenStream) -> TokenStream {
    let f = &cx.d.full().factors;
    let (n, np) = (cx.n, cx.np);
    let (one, minus_one) = (Rational::one(), -Rational::one());
    let prior = elements("prior", np);
    let (eps_mu, pi_eps_mu, grad_mu) = (scalars("eps_mu", np), scalars("pi_eps_mu", np), scalars("grad_mu", np));
    let state_errors = (0..np).map(|r| {
        let terms = row_terms(&f.state_error_operator, r, &ops.mu, &one).chain([(minus_one.clone(), prior[r].clone())]);
        let_sum(&eps_mu[r], terms, cx.scalar)
    });
    let weighted_state_errors =
        (0..np).map(|r| let_sum(&pi_eps_mu[r], row_terms(&f.process_precision, r, &eps_mu, &one), cx.scalar));
    let perception_gradient = (0..np).map(|r| {
        let terms = column_terms(&f.state_error_operator, r, &pi_eps_mu, &one).chain(column_terms(
            &f.output,
            r,
            &ops.pi_eps_y,
            &minus_one,
        ));
        let_sum(&grad_mu[r], terms, cx.scalar)
    });
    let belief_euler = (0..np).map(|r| {
        let (grad, ri) = (&grad_mu[r], index(r));
        if r + n < np {
            let next = index(r + n);
            quote!(self.belief[#ri] = mu[#ri] + dt * mu[#next] - dt_alpha_mu * #grad;)
        } else {
            quote!(self.belief[#ri] = mu[#ri] - dt_alpha_mu * #grad;)
        }
    });
    quote! {
        let prior = &self.prior;
        #(#state_errors)*
        #action_half
        #(#weighted_state_errors)*
        #(#perception_gradient)*
        #(#belief_euler)*
    }
}

/// Perception as `μ̃ ← T μ̃ + hα_μ drive`, each row of `T μ̃` a balanced sum
/// over the entries of T that can be non-zero.
fn transition_perception(cx: &Cx, ops: &Operands, action_half: TokenStream, belief_hessian: &Matrix) -> TokenStream {
    let f = &cx.d.full().factors;
    let (n, np) = (cx.n, cx.np);
    let one = Rational::one();
    let (pi_y, drive) = (scalars("pi_y", cx.qp), scalars("drive", np));
    let force = elements("force", np);
    let weighted_outputs =
        (0..cx.qp).map(|r| let_sum(&pi_y[r], row_terms(&f.observation_precision, r, &ops.y, &one), cx.scalar));
    let drives = (0..np).map(|r| {
        let terms = std::iter::once((one.clone(), force[r].clone())).chain(column_terms(&f.output, r, &pi_y, &one));
        let_sum(&drive[r], terms, cx.scalar)
    });
    let transitions = (0..np).map(|r| {
        let products = (0..np).filter(|&c| transition_entry(belief_hessian, n, r, c)).map(|c| {
            let (ri, ci) = (index(r), index(c));
            quote!(t[#ri][#ci] * mu[#ci])
        });
        let sum = balanced_sum(products.collect());
        let (ri, drive) = (index(r), &drive[r]);
        quote!(self.belief[#ri] = #sum + dt_alpha_mu * #drive;)
    });
    quote! {
        let force = &self.prior_force;
        let t = &self.transition;
        #(#weighted_outputs)*
        #(#drives)*
        #action_half
        #(#transitions)*
    }
}
