//! The constants of an agent: sizes, sample time, learning rates, update
//! form and cost; every matrix the update multiplies by, each with its
//! `_EXACT` twin; and the sparse tables of every order.

use activeinf_exact::orders::TABLE_NAMES;
use activeinf_exact::spec::{ForwardModelKind, ScalarType};
use activeinf_exact::stencil::Embedding;
use activeinf_exact::{format_rational, Matrix, Rational};
use num_traits::{One, Zero};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::super::constants::{const_matrix, rounded_matrix};
use super::super::tokens::{float, index};
use super::Cx;
use crate::cost::BeliefUpdate;

/// Every constant of the generated type, in the order its docs list them.
pub(super) fn constants(cx: &Cx) -> TokenStream {
    let scalars = scalar_constants(cx);
    let matrices = matrix_constants(cx);
    let tables = table_constants(cx);
    let flows = if cx.exponential { super::exponential::constants(cx) } else { TokenStream::new() };
    quote! {
        #scalars
        #matrices
        #tables
        #flows
    }
}

/// What `FORWARD_MODEL` is, by the kind the input names.
fn forward_model_doc(kind: ForwardModelKind) -> &'static str {
    match kind {
        ForwardModelKind::SteadyState => "Generalised forward model G̃ of eq. 5.7 (`ỹ = G̃ ũ`).",
        ForwardModelKind::Markov => {
            "Generalised forward model G̃ of the Markov parameters (`ỹ = G̃ ũ`, `forward_model: markov`): block \
             (k, j) is `C A^(k−1−j) B` below the diagonal and D on it."
        }
    }
}

/// Sizes, estimator, sample time, cost, update form, Taylor coefficients and
/// default learning rates.
fn scalar_constants(cx: &Cx) -> TokenStream {
    let model = &cx.d.model;
    let (private, ty, generic) = (&cx.private, &cx.ty, &cx.generic);
    let [n_, q_, l_, p_, w_, orders_] = [cx.n, cx.q, cx.l, cx.p, cx.w, cx.p + 1].map(index);
    let accuracy = index(cx.role.accuracy);
    let stencil_name = cx.role.stencil_name;
    let window_lens = (0..=cx.p).map(|k| index(cx.d.model.embedding.window_len(k)));
    let sample_time = float(&model.sample_time, cx.scalar);
    let sample_time_exact = format_rational(&model.sample_time);
    let multiply_adds = index(cx.role.cost.multiply_adds);
    let update_form = cx.role.cost.update.name();
    let mut factorial = Rational::one();
    let inverse_factorials: Vec<TokenStream> = (0..=cx.p)
        .map(|k| {
            if k > 0 {
                factorial *= Rational::from_integer((k as i64).into());
            }
            float(&factorial.recip(), cx.scalar)
        })
        .collect();
    let (perception, action) = (float(&model.perception_rate, cx.scalar), float(&model.action_rate, cx.scalar));
    let rounding = match &cx.d.single_precision {
        None => TokenStream::new(),
        Some(single) => {
            let qp_ = index(cx.qp);
            let exact = single.bounds.iter().map(|b| format_rational(&b.error));
            let rounded = single.bounds.iter().map(|b| float(&b.error, cx.scalar));
            let percent = single.bounds.iter().map(|b| format!("{:.2}", b.percent())).collect::<Vec<_>>().join(", ");
            let doc = format!(
                "The largest f32 rounding error of each entry of ỹ (derivative-major, as \
                 [`Self::generalised_output`]) for output samples within `output_range`, ỹ formed by recursive \
                 differences (the exact values are [`Self::ROUNDING_BOUNDS_EXACT`]). In percent of the standard \
                 deviation the observation precision assigns to each entry: {percent} (the macro refuses above {}).",
                activeinf_exact::rounding::REFUSAL_PERCENT
            );
            quote! {
                #[doc = #doc]
                pub const ROUNDING_BOUNDS: [f32; #qp_] = [#(#rounded),*];
                /// The exact values of [`Self::ROUNDING_BOUNDS`].
                pub const ROUNDING_BOUNDS_EXACT: [&'static str; #qp_] = [#(#exact),*];
            }
        }
    };
    quote! {
        #rounding
        /// Number of states n.
        pub const STATES: usize = #n_;
        /// Number of outputs q.
        pub const OUTPUTS: usize = #q_;
        /// Number of inputs l.
        pub const INPUTS: usize = #l_;
        /// Embedding order p: the belief holds derivatives `0..=p`.
        pub const EMBEDDING_ORDER: usize = #p_;
        /// Accuracy order o of the output estimate (error `O(h^o)` on the highest order).
        pub const ACCURACY: usize = #accuracy;
        /// The output estimator: `backward`, `central`, `forward` or `least_squares`.
        pub const STENCIL: &'static str = #stencil_name;
        /// Output samples the full-order difference matrix reads.
        pub const WINDOW_LEN: usize = #w_;
        /// Samples needed before embedding order k can be estimated (index k).
        pub const WINDOW_LENS: [usize; #orders_] = [#(#window_lens),*];
        /// Sample time h in seconds (correctly rounded).
        pub const SAMPLE_TIME: #ty = #sample_time;
        /// Sample time h in seconds, exact.
        pub const SAMPLE_TIME_EXACT: &'static str = #sample_time_exact;
        /// Multiply-adds of one full-order step in its [`Self::UPDATE_FORM`]: every term of
        /// every product the straight-line step forms (terms with a coefficient ±1, which are
        /// plain additions, included) plus forward Euler.
        pub const MULTIPLY_ADDS: usize = #multiply_adds;
        /// How the full-order step evaluates perception: `"factored"` (the
        /// sparse factors in turn) or `"transition"` (one product with the
        /// run-time matrix `I + hD̃ − hα_μK`), as the input's `update_form`
        /// says or, without it, whichever costs fewer multiply-adds (ties go
        /// to the transition form, whose dependency chain is shorter).
        pub const UPDATE_FORM: &'static str = #update_form;
        /// `1/k!` for `k = 0..=p` (correctly rounded): the Taylor coefficients of [`Self::action_at`].
        pub const INVERSE_FACTORIALS: [#ty; #orders_] = [#(#inverse_factorials),*];
        /// Learning rates given in the macro input.
        pub const DEFAULT_LEARNING_RATES: #private::LearningRates #generic =
            #private::LearningRates { perception: #perception, action: #action };
    }
}

/// The plant's matrices, the full-order factors of eq. 5.2–5.5 and, in the
/// transition form, the Hessian K.
fn matrix_constants(cx: &Cx) -> TokenStream {
    let agent = &cx.d.model.agent;
    let full = cx.d.full();
    let f = &full.factors;
    let description = &cx.role.description;
    let mut matrices = vec![
        const_matrix(cx.scalar, "A", "State matrix A of the plant model (`n × n`).", &agent.a),
        const_matrix(cx.scalar, "B", "Input matrix B (`n × l`).", &agent.b),
        const_matrix(cx.scalar, "C", "Output matrix C (`q × n`).", &agent.c),
    ];
    if let Some(dm) = &agent.d {
        matrices.push(const_matrix(
            cx.scalar,
            "D",
            "Feedthrough D (`q × l`); in G̃ it sits on the block diagonal only.",
            dm,
        ));
    }
    let difference_doc = format!(
        "Finite-difference matrix `E ⊗ I_q` (eq. 4.11; {description}): ỹ = DIFFERENCE · window, \
         with the window holding the last `WINDOW_LEN` samples oldest first."
    );
    matrices.push(if least_squares(cx) {
        // The fit's weights are p + 1 integer polynomials over one denominator each, evaluated at
        // every offset: their exact strings would be most of the expansion.
        rounded_matrix(
            cx.scalar,
            "DIFFERENCE",
            &format!(
                "{difference_doc}\n\nEach entry is the correctly rounded {} of an exact rational (row d: the \
                 fit's integer polynomial at the sample's offset over one denominator, divided by `h^d`). \
                 Those are not emitted; `activeinf derive CONFIG.toml --json` prints them (`matrices.DIFFERENCE`) \
                 for the configuration of the same agent.",
                cx.scalar.name()
            ),
            &full.difference,
        )
    } else {
        const_matrix(cx.scalar, "DIFFERENCE", &difference_doc, &full.difference)
    });
    matrices.extend([
        const_matrix(
            cx.scalar,
            "PROCESS_PRECISION",
            "Generalised process-noise precision `Π_w = S(s_w²)⁻¹ ⊗ Σ_w⁻¹` (eq. 3.14).",
            &f.process_precision,
        ),
        const_matrix(
            cx.scalar,
            "OBSERVATION_PRECISION",
            "Generalised observation-noise precision `Π_z = S(s_z²)⁻¹ ⊗ Σ_z⁻¹` (eq. 3.14).",
            &f.observation_precision,
        ),
        const_matrix(
            cx.scalar,
            "STATE_ERROR_OPERATOR",
            if cx.d.model.spec.agent.prior_dynamics.is_some() {
                "`D̃ − Ã` with `Ã = I ⊗ A_prior`, the prior's own dynamics (`prior_dynamics`): maps μ̃ to the model \
                 prediction error before the prior (eq. 5.2)."
            } else {
                "`D̃ − Ã`: maps μ̃ to the model prediction error before the prior (eq. 5.2)."
            },
            &f.state_error_operator,
        ),
        const_matrix(cx.scalar, "OUTPUT_MATRIX", "`C̃ = I ⊗ C` (eq. 5.2).", &f.output),
        const_matrix(cx.scalar, "FORWARD_MODEL", forward_model_doc(f.forward.kind), &f.forward.matrix),
    ]);
    if let Some(limits) = &cx.d.model.input_limits {
        matrices.push(const_matrix(
            cx.scalar,
            "INPUT_LIMITS",
            "Input limits `[min, max]` (`2 × l`): the action ũ⁽⁰⁾ is kept within row 0 and row 1 after every \
             update, and an input held at a limit has its higher orders ũ⁽ᵏ⁾ zeroed (no wind-up).",
            &Matrix::from_rows(vec![limits.min.clone(), limits.max.clone()]),
        ));
    }
    if let BeliefUpdate::Transition { belief_hessian } = &cx.role.cost.update {
        matrices.push(const_matrix(
            cx.scalar,
            "BELIEF_HESSIAN",
            "`K = (D̃−Ã)ᵀΠ_w(D̃−Ã) + C̃ᵀΠ_zC̃`: the Hessian of the free energy in μ̃, from which \
             the perception update's transition matrix `I + hD̃ − hα_μK` is formed at run time.",
            belief_hessian,
        ));
    }
    quote!(#(#matrices)*)
}

/// Whether ỹ comes from a least-squares fit.
fn least_squares(cx: &Cx) -> bool {
    matches!(cx.d.model.embedding, Embedding::LeastSquares { .. })
}

/// The sparse tables of every order (the warm-up path and the free energy),
/// their exact entries and their names.
fn table_constants(cx: &Cx) -> TokenStream {
    let (private, window_scalar) = (&cx.private, &cx.window_scalar);
    let orders_ = index(cx.role.tables);
    let table_orders = cx.d.orders.iter().map(|o| index(o.order));
    let field_idents: Vec<_> = TABLE_NAMES.iter().map(|n| format_ident!("{}", n)).collect();
    let tables = cx.d.orders.iter().enumerate().map(|(i, o)| {
        let k = index(o.order);
        let wl = index(o.stencil.window_len());
        let mut mats = o.tables().map(|m| sparse(private, m, cx.scalar));
        if i == cx.role.full_table {
            // The full order forms ỹ with `differentiate_full`; its sparse difference is never read.
            mats[0] = sparse(private, &Matrix::zeros(0, 0), cx.scalar);
        }
        let fields = &field_idents;
        quote!(#private::OrderTables { order: #k, window_len: #wl, #(#fields: #mats),* })
    });
    // The full order's exact entries are those of the `_EXACT` constants.
    let warm_up_ = index(cx.role.full_table);
    let tables_exact = cx.d.orders[..cx.role.full_table].iter().map(|o| {
        let mats = o.tables().map(sparse_exact);
        quote!([#(#mats),*])
    });
    let tables_exact_doc = if least_squares(cx) {
        quote! {
            /// Exact values of the non-zero entries of the warm-up orders' tables (every order of
            /// [`Self::TABLE_ORDERS`] but the last), row by row, per order. The full order's are
            /// the `_EXACT` constants ([`Self::PROCESS_PRECISION_EXACT`], …; `DIFFERENCE` has none).
        }
    } else {
        quote! {
            /// Exact values of the non-zero entries of the warm-up orders' tables (every order of
            /// [`Self::TABLE_ORDERS`] but the last), row by row, per order. The full order's are
            /// the `_EXACT` constants ([`Self::DIFFERENCE_EXACT`], …).
        }
    };
    let table_names = TABLE_NAMES;
    let table_count = index(TABLE_NAMES.len());
    quote! {
        /// The embedding orders the agent runs at, ascending: p, and every order below it whose
        /// window is shorter than the next order's (a least-squares fit: 0 and p only).
        pub const TABLE_ORDERS: [usize; #orders_] = [#(#table_orders),*];
        /// Sparse tables of the orders of [`Self::TABLE_ORDERS`] (the warm-up path and the free
        /// energy); the full order's has no difference matrix (`differentiate_full` forms its ỹ).
        const TABLES: [#private::OrderTables<'static #window_scalar>; #orders_] = [#(#tables),*];
        #tables_exact_doc
        pub const TABLES_EXACT: [[&'static [&'static str]; #table_count]; #warm_up_] = [#(#tables_exact),*];
        /// Names of the tables in [`Self::TABLES_EXACT`], in order.
        pub const TABLE_NAMES: [&'static str; #table_count] = [#(#table_names),*];
    }
}

/// `m` as a runtime `SparseMatrix` of its entries that are not exactly zero.
fn sparse(private: &TokenStream, m: &Matrix, scalar: ScalarType) -> TokenStream {
    let mut starts = vec![0u32];
    let mut columns = Vec::new();
    let mut values = Vec::new();
    for row in m.row_iter() {
        for (j, v) in row.iter().enumerate() {
            if !v.is_zero() {
                columns.push(j as u32);
                values.push(float(v, scalar));
            }
        }
        starts.push(columns.len() as u32);
    }
    let (rows, cols) = (index(m.rows()), index(m.cols()));
    quote! {
        #private::SparseMatrix {
            rows: #rows, cols: #cols,
            row_starts: &[#(#starts),*],
            columns: &[#(#columns),*],
            values: &[#(#values),*],
        }
    }
}

/// The exact values of the entries [`sparse`] keeps, row by row.
fn sparse_exact(m: &Matrix) -> TokenStream {
    let values = m.row_iter().flatten().filter(|v| !v.is_zero()).map(format_rational);
    quote!(&[#(#values),*])
}
