//! The update: the exact flow's plan and matrix, ỹ (and ũ) from the
//! windows, the rates of change of the estimate, and one sample of the
//! update with its check and fault path.

use activeinf_exact::Rational;
use num_traits::{One, Signed, Zero};
use proc_macro2::TokenStream;
use quote::quote;

use super::super::plan::UpdatePlan;
use super::super::tokens::{elements, index, row_terms, scalars};
use super::{float, let_sum, linear, Cx};

/// With the exact flow: the flow matrix the observer keeps for its learning
/// rate. Forward Euler keeps nothing.
pub(super) fn plan(cx: &Cx) -> UpdatePlan {
    if !cx.exponential {
        return UpdatePlan::default();
    }
    let size_ = index(cx.role.size);
    UpdatePlan {
        fields: quote! {
            /// `Ψ = ∫₀ʰ e^{Jτ} dτ` for the current learning rate.
            flow: [[f64; #size_]; #size_],
        },
        init: quote!(flow: Self::flow_matrix(Self::DEFAULT_LEARNING_RATE),),
        on_rates: quote!(self.flow = Self::flow_matrix(self.rate);),
        on_reference: TokenStream::new(),
    }
}

/// `flow_matrix` (the exact flow only).
pub(super) fn flow_matrix(cx: &Cx) -> TokenStream {
    if !cx.exponential {
        return TokenStream::new();
    }
    let private = &cx.private;
    let [size_, double_] = [cx.role.size, 2 * cx.role.size].map(index);
    quote! {
        /// `Ψ = ∫₀ʰ e^{Jτ} dτ` of `J = 𝒟 − αK` for learning rate `rate`, formed in f64 from
        /// [`Self::FLOW_PARTS`] by scaling and squaring (the runtime's `exponential` module).
        pub fn flow_matrix(rate: f64) -> [[f64; #size_]; #size_] {
            let rates = #private::LearningRates { perception: rate, action: 0.0 };
            #private::flow_of_parts::<#size_, #double_>(&Self::FLOW_PARTS, rates, Self::SAMPLE_TIME)
        }
    }
}

/// `update`, one sample at the full orders with its check, and `hold`.
pub(super) fn update(cx: &Cx) -> TokenStream {
    let private = &cx.private;
    let size_ = index(cx.role.size);
    let update_step = if cx.exponential {
        quote! {
            for (slot, row) in self.state.iter_mut().zip(self.flow.iter()) {
                *slot += row.iter().zip(rate.iter()).map(|(psi, r)| psi * r).sum::<f64>();
            }
        }
    } else {
        quote! {
            for (slot, r) in self.state.iter_mut().zip(rate) {
                *slot += Self::SAMPLE_TIME * r;
            }
        }
    };
    quote! {
        /// One sample of the update at the full orders, then the check of the new
        /// estimate: if an entry is not finite or beyond the divergence bound, the
        /// observer records the [`fault`](Self::fault) and keeps the last estimate that
        /// passed until [`reset`](Self::reset).
        fn update(&mut self) {
            if self.monitor.fault().is_some() {
                return;
            }
            let held = self.state;
            let rate = self.rates_of_change();
            #update_step
            if !#private::all_within(&self.state, self.monitor.bound()) {
                self.hold(held);
            }
            self.monitor.count_sample();
        }

        /// The fault path: records it and restores the estimate that passed.
        #[cold]
        #[inline(never)]
        fn hold(&mut self, held: [f64; #size_]) {
            self.monitor.trip(&[(#private::Quantity::State, &self.state)]);
            self.state = held;
        }
    }
}

/// `differentiate`: ỹ (and a known ũ) from the windows, unrolled.
pub(super) fn differentiate(cx: &Cx) -> TokenStream {
    let one = Rational::one();
    let window = elements("window", cx.qw);
    let outputs = (0..cx.qp).map(|r| linear(row_terms(&cx.d.output_difference, r, &window, &one)));
    let private = &cx.private;
    let [wy_, wu_] = [cx.w, cx.role.input_window].map(index);
    let inputs = match &cx.d.input_difference {
        Some((_, difference)) => {
            let window = elements("window", cx.l * cx.role.input_window);
            let rows = (0..cx.ld).map(|r| linear(row_terms(difference, r, &window, &one)));
            quote! {
                if self.filled >= #wu_ {
                    let window = self.inputs.samples();
                    self.input = [#(#rows),*];
                } else {
                    self.input = #private::leading(u);
                }
            }
        }
        None => TokenStream::new(),
    };
    quote! {
        /// ỹ = OUTPUT_DIFFERENCE · window (and ũ = INPUT_DIFFERENCE · window), unrolled;
        /// while a window fills, the newest sample `y` (`u`) with zero derivatives.
        #[inline]
        #[allow(clippy::possible_missing_comma, unused_variables)]
        fn differentiate(&mut self, y: &[f64], u: &[f64]) {
            if self.filled >= #wy_ {
                let window = self.outputs.samples();
                self.output = [#(#outputs),*];
            } else {
                self.output = #private::leading(y);
            }
            #inputs
        }
    }
}

/// `rates_of_change`: `𝒟ẑ − α (K ẑ − M_y ỹ − M_u ũ − m)`, unrolled.
pub(super) fn rates_of_change(cx: &Cx) -> TokenStream {
    let m = &cx.d.matrices;
    let (one, minus_one) = (Rational::one(), -Rational::one());
    let z = elements("z", cx.role.size);
    let y = elements("y", cx.qp);
    let u = elements("u", cx.ld);
    let gradient = scalars("grad", cx.role.size);
    let gradients = (0..cx.role.size).map(|r| {
        let mut terms: Vec<(Rational, TokenStream)> =
            row_terms(&m.hessian, r, &z, &one).chain(row_terms(&m.output_gain, r, &y, &minus_one)).collect();
        if m.input_gain.cols() > 0 {
            terms.extend(row_terms(&m.input_gain, r, &u, &minus_one));
        }
        let offset = &m.prior_offset[r];
        if offset.is_zero() {
            let_sum(&gradient[r], terms)
        } else {
            let sum = linear(terms);
            let lit = float(&offset.abs());
            let var = &gradient[r];
            if offset.is_positive() {
                quote!(let #var = #sum - #lit;)
            } else {
                quote!(let #var = #sum + #lit;)
            }
        }
    });
    let rates = (0..cx.role.size).map(|r| {
        let drift = linear(row_terms(&m.shift, r, &z, &one));
        let g = &gradient[r];
        quote!(#drift - alpha * #g)
    });
    let input = if m.input_gain.cols() > 0 { quote!(let u = &self.input;) } else { TokenStream::new() };
    let size_ = index(cx.role.size);
    quote! {
        /// The rates of change `𝒟ẑ − α (K ẑ − M_y ỹ − M_u ũ − m)` of the estimate, unrolled:
        /// products by exact zeros are absent and products by ±1 are plain additions.
        #[inline]
        #[allow(clippy::neg_multiply, clippy::double_neg, clippy::possible_missing_comma, unused_variables)]
        fn rates_of_change(&self) -> [f64; #size_] {
            let z = &self.state;
            let y = &self.output;
            #input
            let alpha = self.rate;
            #(#gradients)*
            [#(#rates),*]
        }
    }
}
