//! What runs once per sample: `step` (the full-order path in one piece, the
//! warm-up out of line), `observe` and the window's push, the prediction
//! that replaces a missing or bad sample, and `step_missing`, `try_step`.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::tokens::index;
use super::Cx;

/// `step`, `observe`, `observe_missing`, `predicted_output` and what they
/// call: the check of a sample, its substitute, and the push into the window.
pub(super) fn step(cx: &Cx) -> TokenStream {
    let (private, ty) = (&cx.private, &cx.ty);
    let [q_, l_, p_] = [cx.q, cx.l, cx.p].map(index);
    let predicted_output = predicted_output(cx);
    quote! {
        /// One sample period: [`observe`](Self::observe) `y`, [`update`](Self::update),
        /// and return the action `u = ũ[0..l]` to apply until the next sample.
        pub fn step(&mut self, y: [#ty; #q_]) -> [#ty; #l_] {
            let y = self.checked(y);
            // The full-order path in one piece, so that ỹ reaches the update in registers
            // instead of through `self.output`.
            if self.window.order() == #p_ && self.monitor.fault().is_none() {
                self.push(y);
                self.advance();
            } else {
                self.step_warm_up(y);
            }
            #private::leading(&self.action)
        }

        /// [`step`](Self::step) while the window fills or the agent holds its action.
        #[cold]
        #[inline(never)]
        fn step_warm_up(&mut self, y: [#ty; #q_]) {
            self.push(y);
            self.update();
        }

        /// Pushes the output sample `y` into the window and forms ỹ at the
        /// highest embedding order the samples so far support. A component
        /// that is not finite or beyond the divergence bound is missing: the
        /// window gets the agent's prediction of it ([`predicted_output`](Self::predicted_output)),
        /// and [`missing_samples`](Self::missing_samples) counts the sample.
        pub fn observe(&mut self, y: [#ty; #q_]) {
            let y = self.checked(y);
            self.push(y);
        }

        /// `y`, or, if a component is not finite or beyond the divergence bound, `y` with
        /// that component predicted.
        #[inline(always)]
        fn checked(&mut self, y: [#ty; #q_]) -> [#ty; #q_] {
            if #private::all_within(&y, self.monitor.bound()) { y } else { self.substitute(y) }
        }

        /// [`observe`](Self::observe) of a sample that did not arrive: the window
        /// gets the agent's prediction of it.
        pub fn observe_missing(&mut self) {
            let predicted = self.substitute([#ty::NAN; #q_]);
            self.push(predicted);
        }

        #predicted_output

        /// A bad sample's good components, its bad ones predicted; counted.
        #[cold]
        #[inline(never)]
        fn substitute(&mut self, y: [#ty; #q_]) -> [#ty; #q_] {
            self.monitor.count_missing();
            #private::substitute(y, self.predicted_output(), self.monitor.bound())
        }

        /// Pushes `y` and forms ỹ: at the full order from the samples before the push and
        /// `y` (see `differentiate_full`), below it in the runtime's warm-up.
        #[inline(always)]
        fn push(&mut self, y: [#ty; #q_]) {
            if self.window.order() == #p_ {
                self.output = Self::differentiate_full(self.window.samples(), &y);
                self.window.push(&y);
            } else {
                self.observe_warm_up(y);
            }
        }

        /// ỹ while the window fills; out of line, as the runtime's part is.
        #[cold]
        #[inline(never)]
        fn observe_warm_up(&mut self, y: [#ty; #q_]) {
            if self.window.warm_up(&y, &Self::TABLES, &mut self.output) {
                self.output = Self::differentiate_full(self.window.samples(), &y);
                self.window.push(&y);
            }
        }
    }
}

/// `predicted_output`: the window's extrapolation, or before the first sample
/// the model's prediction.
fn predicted_output(cx: &Cx) -> TokenStream {
    let private = &cx.private;
    let (ty, q_) = (&cx.ty, index(cx.q));
    let (prediction, feedthrough_doc) = if cx.d.model.agent.d.is_some() {
        (
            quote! {
                let y = #private::matrix_vector(&Self::C, &self.belief);
                let feedthrough = #private::matrix_vector(&Self::D, &self.action);
                let mut sum = [0.0; #q_];
                for ((s, c), d) in sum.iter_mut().zip(y).zip(feedthrough) {
                    *s = c + d;
                }
                sum
            },
            " + D ũ⁽⁰⁾",
        )
    } else {
        (quote!(#private::matrix_vector(&Self::C, &self.belief)), "")
    };
    let prediction_doc = format!(
        " The output sample the agent predicts next, which replaces a missing or bad one: the line through \
         the window's last two samples, `2y_(k−1) − y_(k−2)` (the last sample itself while only one is known; \
         `activeinf::runtime::generated::EXTRAPOLATION_DEGREE` says why), or, before the first sample, the \
         model's `C μ̃⁽⁰⁾{feedthrough_doc}`."
    );
    quote! {
        #[doc = #prediction_doc]
        pub fn predicted_output(&self) -> [#ty; #q_] {
            match self.window.extrapolate() {
                Some(next) => next,
                None => { #prediction }
            }
        }
    }
}

/// `step_missing` and `try_step`.
pub(super) fn step_missing(cx: &Cx) -> TokenStream {
    let (private, ty, generic) = (&cx.private, &cx.ty, &cx.generic);
    let [q_, l_] = [cx.q, cx.l].map(index);
    quote! {
        /// [`step`](Self::step) with a sample that did not arrive: the agent runs
        /// on its own prediction of it ([`observe_missing`](Self::observe_missing)).
        pub fn step_missing(&mut self) -> [#ty; #l_] {
            self.observe_missing();
            self.update();
            #private::leading(&self.action)
        }

        /// [`step`](Self::step) if every component of `y` is finite and within the
        /// divergence bound; otherwise the agent is left as it was and the error
        /// names the first bad output.
        pub fn try_step(&mut self, y: [#ty; #q_]) -> Result<[#ty; #l_], #private::Rejected #generic> {
            match #private::first_outside(&y, self.monitor.bound()) {
                Some(rejected) => Err(rejected),
                None => Ok(self.step(y)),
            }
        }
    }
}
