//! The constants of an observer: sizes, sample time, rate, window lengths
//! and every matrix the update multiplies by, each with its exact twin.

use activeinf_exact::format_rational;
use proc_macro2::TokenStream;
use quote::quote;

use super::super::constants::{exact_string, flow_parts};
use super::super::tokens::index;
use super::{const_matrix, float, Cx};

/// Sizes, sample time, rate, window lengths and every matrix the update
/// multiplies by, each with its exact twin.
pub(super) fn constants(cx: &Cx) -> TokenStream {
    let spec = &cx.d.invocation.spec;
    let [n_, q_, l_, p_, d_, size_, wy_, wu_, warm_] =
        [cx.n, cx.q, cx.l, cx.p, cx.input_order, cx.role.size, cx.w, cx.role.input_window, cx.warm_up()].map(index);
    let sample_time = float(&spec.sample_time);
    let sample_time_exact = format_rational(&spec.sample_time);
    let rate = float(&spec.rate);
    let known = cx.role.known;
    let integrator = spec.integrator.name();
    let multiply_adds = index(multiply_adds(cx));
    let matrices = matrices(cx);
    quote! {
        /// Number of states n.
        pub const STATES: usize = #n_;
        /// Number of outputs q.
        pub const OUTPUTS: usize = #q_;
        /// Number of inputs l.
        pub const INPUTS: usize = #l_;
        /// Embedding order p of x̃ and ỹ.
        pub const EMBEDDING_ORDER: usize = #p_;
        /// Embedding order d of the input (ũ measured, or ṽ estimated).
        pub const INPUT_ORDER: usize = #d_;
        /// Whether the input is measured (`input: known`) or estimated (`input: unknown`).
        pub const KNOWN_INPUT: bool = #known;
        /// Length N of the estimate ẑ: `n(p+1)`, plus `l(d+1)` for an unknown input.
        pub const STATE_LEN: usize = #size_;
        /// Output samples the output difference matrix reads.
        pub const OUTPUT_WINDOW_LEN: usize = #wy_;
        /// Input samples the input difference matrix reads (0 for an unknown input).
        pub const INPUT_WINDOW_LEN: usize = #wu_;
        /// Samples until both windows are full; before, ỹ (and ũ) hold the newest sample only.
        pub const WARM_UP: usize = #warm_;
        /// Sample time h in seconds (correctly rounded).
        pub const SAMPLE_TIME: f64 = #sample_time;
        /// Sample time h in seconds, exact.
        pub const SAMPLE_TIME_EXACT: &'static str = #sample_time_exact;
        /// The learning rate α given in the macro input (`learning_rate.perception`, 1 if not given).
        pub const DEFAULT_LEARNING_RATE: f64 = #rate;
        /// How the update is integrated over a sample: `"exponential"` or `"euler"`.
        pub const INTEGRATOR: &'static str = #integrator;
        /// Multiply-adds of one step's unrolled gradient, differences and integration.
        pub const MULTIPLY_ADDS: usize = #multiply_adds;
        #(#matrices)*
    }
}

/// Every matrix the update multiplies by, each with its exact twin.
fn matrices(cx: &Cx) -> Vec<TokenStream> {
    let model = &cx.d.invocation.spec.observer;
    let m = &cx.d.matrices;
    let [ld, size_] = [cx.ld, cx.role.size].map(index);
    let mut matrices = vec![
        const_matrix("A", "State matrix A of the plant model (`n × n`).", &model.a),
        const_matrix("B", "Input matrix B (`n × l`).", &model.b),
        const_matrix("C", "Output matrix C (`q × n`).", &model.c),
        const_matrix(
            "OUTPUT_DIFFERENCE",
            "Finite-difference matrix `E_p ⊗ I_q`: ỹ = OUTPUT_DIFFERENCE · window, with the window holding the last \
             `OUTPUT_WINDOW_LEN` output samples oldest first.",
            &cx.d.output_difference,
        ),
        const_matrix(
            "HESSIAN",
            "`K`, the Hessian of the free energy in ẑ (`activeinf_exact::observer`): `LᵀΠ_wL + C_zᵀΠ_zC_z` \
             (+ `diag(0, Π_v)` for an unknown input).",
            &m.hessian,
        ),
        const_matrix("OUTPUT_GAIN", "`M_y = C_zᵀΠ_z`: maps ỹ into the gradient.", &m.output_gain),
    ];
    if let Some((_, difference)) = &cx.d.input_difference {
        matrices.push(const_matrix(
            "INPUT_DIFFERENCE",
            "Finite-difference matrix `E_d ⊗ I_l` of the measured input: ũ = INPUT_DIFFERENCE · window, with the \
             window holding the last `INPUT_WINDOW_LEN` input samples oldest first.",
            difference,
        ));
        matrices.push(const_matrix(
            "INPUT_GAIN",
            "`M_u = (D̃ − Ã)ᵀΠ_w B̃P`: maps the measured ũ into the gradient.",
            &m.input_gain,
        ));
    }
    if let (Some(pi_v), Some(eta)) = (&m.input_precision, &m.input_prior_mean) {
        matrices.push(const_matrix(
            "INPUT_PRECISION",
            "Generalised precision of the input prior, `Π_v = S(s_v²)⁻¹ ⊗ Σ_v⁻¹`.",
            pi_v,
        ));
        let eta_floats = eta.iter().map(float);
        let eta_exact = eta.iter().map(format_rational);
        let offset_floats = m.prior_offset.iter().map(float);
        let offset_exact = m.prior_offset.iter().map(format_rational);
        matrices.push(quote! {
            /// The input prior's generalised mean `η̃ = [η, 0, …]` (correctly rounded from
            /// [`Self::INPUT_PRIOR_MEAN_EXACT`]).
            pub const INPUT_PRIOR_MEAN: [f64; #ld] = [#(#eta_floats),*];
            /// The exact entries of [`Self::INPUT_PRIOR_MEAN`].
            pub const INPUT_PRIOR_MEAN_EXACT: [&'static str; #ld] = [#(#eta_exact),*];
            /// `m = [0; Π_v η̃]`, the prior's constant pull in the gradient (correctly rounded
            /// from [`Self::PRIOR_OFFSET_EXACT`]).
            pub const PRIOR_OFFSET: [f64; #size_] = [#(#offset_floats),*];
            /// The exact entries of [`Self::PRIOR_OFFSET`].
            pub const PRIOR_OFFSET_EXACT: [&'static str; #size_] = [#(#offset_exact),*];
        });
    }
    if let Some(g) = &cx.d.flow_generator {
        let floats = flow_parts(g, &float);
        let strings = flow_parts(g, &exact_string);
        matrices.push(quote! {
            /// The generator `J = base + α perception` of the update `ẑ' = J ẑ + c`: `base` is
            /// the shift 𝒟, `perception` is `−K`, the third part (an agent's action) is zero.
            /// Each entry is the correctly rounded f64 of [`Self::FLOW_PARTS_EXACT`].
            pub const FLOW_PARTS: [[[f64; #size_]; #size_]; 3] = #floats;
            /// The exact entries of [`Self::FLOW_PARTS`].
            pub const FLOW_PARTS_EXACT: [[[&'static str; #size_]; #size_]; 3] = #strings;
        });
    }
    matrices
}

/// Terms of the unrolled products plus the integration.
fn multiply_adds(cx: &Cx) -> usize {
    let m = &cx.d.matrices;
    let input = cx.d.input_difference.as_ref().map_or(0, |(_, e)| e.nonzeros());
    let integration = if cx.d.flow_generator.is_some() { cx.role.size * cx.role.size } else { cx.role.size };
    cx.d.output_difference.nonzeros()
        + input
        + m.hessian.nonzeros()
        + m.output_gain.nonzeros()
        + m.input_gain.nonzeros()
        + m.shift.nonzeros()
        + integration
}
