//! What runs once per sample: `observe` (the check of a sample, the push
//! into the windows, ỹ and the update), `observe_missing`, `try_observe`,
//! and the predictions that replace a missing or bad sample.

use proc_macro2::TokenStream;
use quote::quote;

use super::super::tokens::index;
use super::Cx;

/// `observe`, `observe_missing`, `try_observe` and the predictions.
pub(super) fn step(cx: &Cx) -> TokenStream {
    let (private, known) = (&cx.private, cx.role.known);
    let [n_, q_, l_, warm_] = [cx.n, cx.q, cx.l, cx.warm_up()].map(index);
    let (args, arg_names, push_input) = if known {
        (quote!(y: [f64; #q_], u: [f64; #l_]), quote!(y, u), quote!(self.inputs.push(&u);))
    } else {
        (quote!(y: [f64; #q_]), quote!(y), TokenStream::new())
    };
    let u_arg = if known { quote!(&u) } else { quote!(&[]) };
    let (missing_args, missing_call) = if known {
        (quote!(u: [f64; #l_]), quote!(self.observe([f64::NAN; #q_], u)))
    } else {
        (TokenStream::new(), quote!(self.observe([f64::NAN; #q_])))
    };
    let (check, try_check) = checks(cx);
    let [observe_doc, missing_doc, try_doc] = docs(known);
    let predictions = predictions(cx);
    quote! {
        #[doc = #observe_doc]
        pub fn observe(&mut self, #args) -> [f64; #n_] {
            #check
            self.outputs.push(&y);
            #push_input
            if self.filled < #warm_ {
                self.filled += 1;
            }
            self.differentiate(&y, #u_arg);
            self.update();
            self.state()
        }

        #[doc = #missing_doc]
        pub fn observe_missing(&mut self, #missing_args) -> [f64; #n_] {
            #missing_call
        }

        #[doc = #try_doc]
        pub fn try_observe(&mut self, #args) -> Result<[f64; #n_], #private::Rejected> {
            #try_check
            Ok(self.observe(#arg_names))
        }

        #predictions
    }
}

/// The check of a sample in `observe` (a bad component is predicted) and in
/// `try_observe` (a bad component is refused).
fn checks(cx: &Cx) -> (TokenStream, TokenStream) {
    let private = &cx.private;
    if cx.role.known {
        let check = quote! {
            let bound = self.monitor.bound();
            let (y, u) = if #private::all_within(&y, bound) & #private::all_within(&u, bound) {
                (y, u)
            } else {
                self.substitute(y, u)
            };
        };
        let try_check = quote! {
            let bound = self.monitor.bound();
            if let Some(rejected) = #private::first_outside(&y, bound) {
                return Err(rejected);
            }
            if let Some(rejected) = #private::first_outside(&u, bound) {
                return Err(rejected.in_input());
            }
        };
        (check, try_check)
    } else {
        let check = quote! {
            let y = if #private::all_within(&y, self.monitor.bound()) { y } else { self.substitute(y) };
        };
        let try_check = quote! {
            if let Some(rejected) = #private::first_outside(&y, self.monitor.bound()) {
                return Err(rejected);
            }
        };
        (check, try_check)
    }
}

/// The docs of `observe`, `observe_missing` and `try_observe`.
fn docs(known: bool) -> [String; 3] {
    let (arg_doc, missing_doc, try_doc) = if known {
        (
            " and the input sample `u` applied over the same period",
            "; `u` is the input applied over the period (a bad component of it is predicted too)",
            " (a bad component of `u` is named as `Component::Input(i)`)",
        )
    } else {
        ("", "", "")
    };
    let observe_doc = format!(
        " One sample period: pushes the output sample `y`{arg_doc} into the windows and, once both are full, forms \
         ỹ{and_u} and runs one sample of the update. Returns the state estimate x̂ = ẑ[0..n], which the update has \
         carried over the sample: the estimate at the next sample time. A component that is not finite or beyond \
         the divergence bound is missing: the window gets the observer's prediction of it, and \
         [`missing_samples`](Self::missing_samples) counts the sample.",
        and_u = if known { " and ũ" } else { "" },
    );
    let missing_doc = format!(
        " [`observe`](Self::observe) of an output sample that did not arrive: the window gets the observer's \
         prediction of it{missing_doc}."
    );
    let try_doc = format!(
        " [`observe`](Self::observe) if every component of the sample is finite and within the divergence bound; \
         otherwise the observer is left as it was and the error names the first bad component{try_doc}."
    );
    [observe_doc, missing_doc, try_doc]
}

/// `predicted_output`, with a known input `predicted_input`, and
/// `substitute`, which puts them in place of a bad sample's bad components.
fn predictions(cx: &Cx) -> TokenStream {
    let (private, known) = (&cx.private, cx.role.known);
    let [q_, l_] = [cx.q, cx.l].map(index);
    let predicted_input = if known {
        quote! {
            /// The input sample the observer predicts next, which replaces a missing or bad one:
            /// the line through the window's last two samples (the last sample while only one is
            /// known; zero before the first).
            pub fn predicted_input(&self) -> [f64; #l_] {
                let mut next = [0.0; #l_];
                if self.filled > 0 {
                    let degree = (self.filled - 1).min(#private::EXTRAPOLATION_DEGREE);
                    #private::extrapolate(self.inputs.samples(), degree, &mut next);
                }
                next
            }
        }
    } else {
        TokenStream::new()
    };
    let substitute = if known {
        quote! {
                /// A bad sample's good components, its bad ones predicted; counted once.
                #[cold]
                #[inline(never)]
                fn substitute(&mut self, y: [f64; #q_], u: [f64; #l_]) -> ([f64; #q_], [f64; #l_]) {
                    self.monitor.count_missing();
                    let bound = self.monitor.bound();
                    (
                        #private::substitute(y, self.predicted_output(), bound),
                        #private::substitute(u, self.predicted_input(), bound),
                    )
                }
        }
    } else {
        quote! {
                /// A bad sample's good components, its bad ones predicted; counted.
                #[cold]
                #[inline(never)]
                fn substitute(&mut self, y: [f64; #q_]) -> [f64; #q_] {
                    self.monitor.count_missing();
                    #private::substitute(y, self.predicted_output(), self.monitor.bound())
                }
        }
    };
    quote! {
        /// The output sample the observer predicts next, which replaces a missing or bad one:
        /// the line through the window's last two samples, `2y_(k−1) − y_(k−2)` (the last sample
        /// itself while only one is known), or, before the first sample, `C x̂`.
        pub fn predicted_output(&self) -> [f64; #q_] {
            if self.filled == 0 {
                return #private::matrix_vector(&Self::C, &self.state);
            }
            let mut next = [0.0; #q_];
            let degree = (self.filled - 1).min(#private::EXTRAPOLATION_DEGREE);
            #private::extrapolate(self.outputs.samples(), degree, &mut next);
            next
        }

        #predicted_input

        #substitute
    }
}
