//! [`Derived`] → tokens: one self-contained agent type.
//!
//! Every f64 literal is `to_f64` of an exact rational (correctly rounded),
//! and every matrix constant has an `_EXACT` twin holding the rationals as
//! strings. The full-order update is straight-line code in which products by
//! exact zeros are absent and products by ±1 are plain additions (perception
//! in one of two forms, `BeliefUpdate` says which); the warm-up orders (while the
//! window fills) run from sparse tables, out of line.

use activeinf_exact::{format_rational, to_f64, Matrix, Rational};
use num_traits::{One, Signed, Zero};
use proc_macro2::{Literal, Span, TokenStream};
use quote::{format_ident, quote};

use activeinf_exact::orders::TABLE_NAMES;
use activeinf_exact::stencil::Embedding;

use crate::derive::Derived;
use crate::validate::UpdateForm;

fn index(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// The correctly rounded f64 of `q` as a literal (with a leading `-` token
/// for negative values).
fn float(q: &Rational) -> TokenStream {
    let value = to_f64(q);
    let lit = float_literal(value.abs());
    if value.is_sign_negative() && value != 0.0 {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

fn float_literal(value: f64) -> syn::LitFloat {
    // Debug prints the shortest text that reads back as the same f64.
    let mut text = format!("{value:?}");
    if !text.contains(['.', 'e', 'E']) {
        text.push_str(".0");
    }
    syn::LitFloat::new(&text, Span::call_site())
}

/// `Σ c_i · x_i` with zero terms dropped and unit coefficients unmultiplied.
fn linear(terms: impl IntoIterator<Item = (Rational, TokenStream)>) -> TokenStream {
    let mut out = TokenStream::new();
    let mut count = 0;
    for (coefficient, operand) in terms {
        if coefficient.is_zero() {
            continue;
        }
        let negative = coefficient.is_negative();
        let magnitude = coefficient.abs();
        let term = if magnitude.is_one() {
            operand
        } else {
            let lit = float_literal(to_f64(&magnitude));
            quote!(#lit * #operand)
        };
        out.extend(match (count == 0, negative) {
            (true, false) => term,
            (true, true) => quote!(-#term),
            (false, false) => quote!(+ #term),
            (false, true) => quote!(- #term),
        });
        count += 1;
    }
    if count == 0 {
        out = quote!(0.0);
    }
    out
}

/// The terms `sign · M[r][j] · operands[j]` of row `r`.
fn row_terms<'a>(
    m: &'a Matrix,
    r: usize,
    operands: &'a [TokenStream],
    sign: &'a Rational,
) -> impl Iterator<Item = (Rational, TokenStream)> + 'a {
    m.row(r).iter().zip(operands).map(move |(c, x)| (c * sign, x.clone()))
}

/// The terms `sign · M[j][c] · operands[j]` of column `c` (a row of `Mᵀ`).
fn column_terms<'a>(
    m: &'a Matrix,
    c: usize,
    operands: &'a [TokenStream],
    sign: &'a Rational,
) -> impl Iterator<Item = (Rational, TokenStream)> + 'a {
    m.row_iter().zip(operands).map(move |(row, x)| (&row[c] * sign, x.clone()))
}

/// `var[0]`, `var[1]`, …
fn elements(var: &str, len: usize) -> Vec<TokenStream> {
    let array = format_ident!("{}", var);
    (0..len).map(index).map(|i| quote!(#array[#i])).collect()
}

/// `let var = Σ terms;`
fn let_sum(var: &TokenStream, terms: impl IntoIterator<Item = (Rational, TokenStream)>) -> TokenStream {
    let expr = linear(terms);
    quote!(let #var = #expr;)
}

/// `prefix_0`, `prefix_1`, …
fn scalars(prefix: &str, len: usize) -> Vec<TokenStream> {
    (0..len).map(|i| format_ident!("{}_{}", prefix, i)).map(|v| quote!(#v)).collect()
}

/// `pub const NAME: [[f64; C]; R]` and `pub const NAME_EXACT: [[&str; C]; R]`.
fn const_matrix(name: &str, doc: &str, m: &Matrix) -> TokenStream {
    let ident = format_ident!("{}", name);
    let exact_ident = format_ident!("{}_EXACT", name);
    let (rows, cols) = (index(m.rows()), index(m.cols()));
    let floats = m.row_iter().map(|row| {
        let entries = row.iter().map(float);
        quote!([#(#entries),*])
    });
    let strings = m.row_iter().map(|row| {
        let entries = row.iter().map(format_rational);
        quote!([#(#entries),*])
    });
    let mut doc =
        format!("{doc}\n\nEach entry is the correctly rounded f64 of the exact rational in [`Self::{name}_EXACT`].");
    if m.cols() <= 12 {
        doc.push_str("\n\n```text\n");
        doc.push_str(&aligned(m));
        doc.push_str("```");
    }
    let exact_doc = format!("The exact entries of [`Self::{name}`].");
    quote! {
        #[doc = #doc]
        pub const #ident: [[f64; #cols]; #rows] = [#(#floats),*];
        #[doc = #exact_doc]
        pub const #exact_ident: [[&'static str; #cols]; #rows] = [#(#strings),*];
    }
}

/// The matrix as right-aligned exact fractions, one row per line.
pub fn aligned(m: &Matrix) -> String {
    let cells: Vec<Vec<String>> = m.row_iter().map(|r| r.iter().map(format_rational).collect()).collect();
    let width = cells.iter().flatten().map(String::len).max().unwrap_or(1);
    let mut out = String::new();
    for row in cells {
        let line: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        out.push_str(&line.join("  "));
        out.push('\n');
    }
    out
}

fn sparse(m: &Matrix) -> TokenStream {
    let mut starts = vec![0u32];
    let mut columns = Vec::new();
    let mut values = Vec::new();
    for row in m.row_iter() {
        for (j, v) in row.iter().enumerate() {
            if !v.is_zero() {
                columns.push(j as u32);
                values.push(float(v));
            }
        }
        starts.push(columns.len() as u32);
    }
    let (rows, cols) = (index(m.rows()), index(m.cols()));
    quote! {
        ::activeinf::__private::SparseMatrix {
            rows: #rows, cols: #cols,
            row_starts: &[#(#starts),*],
            columns: &[#(#columns),*],
            values: &[#(#values),*],
        }
    }
}

fn sparse_exact(m: &Matrix) -> TokenStream {
    let values = m.row_iter().flatten().filter(|v| !v.is_zero()).map(format_rational);
    quote!(&[#(#values),*])
}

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
enum BeliefUpdate {
    Factored,
    /// `K = (D̃−Ã)ᵀΠ_w(D̃−Ã) + C̃ᵀΠ_zC̃`.
    Transition {
        belief_hessian: Matrix,
    },
}

impl BeliefUpdate {
    fn choose(d: &Derived) -> BeliefUpdate {
        let np = d.full().factors.model_error.rows();
        let transition = match d.model.update_form {
            Some(form) => form == UpdateForm::Transition,
            None => transition_multiply_adds(d, np * np) <= factored_multiply_adds(d),
        };
        if transition {
            let belief_hessian = d.full().fold(&d.model.agent).belief_hessian;
            BeliefUpdate::Transition { belief_hessian }
        } else {
            BeliefUpdate::Factored
        }
    }

    fn name(&self) -> &'static str {
        match self {
            BeliefUpdate::Factored => UpdateForm::Factored.name(),
            BeliefUpdate::Transition { .. } => UpdateForm::Transition.name(),
        }
    }
}

/// Whether `T = I + hD̃ − hα_μK` can be non-zero at `(r, c)` for some α_μ.
fn transition_entry(belief_hessian: &Matrix, n: usize, r: usize, c: usize) -> bool {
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
    let np = f.model_error.rows();
    let lp = f.forward.matrix.cols();
    full.difference.nonzeros()
        + 2 * f.model_error.nonzeros()
        + 2 * f.output.nonzeros()
        + f.process_precision.nonzeros()
        + f.observation_precision.nonzeros()
        + f.forward.matrix.nonzeros()
        + 2 * (np - n)
        + n
        + lp
}

/// Multiply-adds of one transition-form step whose T has
/// `transition_entries` entries: E; Π_z twice (on ỹ and on ε_y); C̃ forward
/// and transposed; G̃ᵀ; T; one per belief entry for the scaled drive and one
/// per action entry.
fn transition_multiply_adds(d: &Derived, transition_entries: usize) -> usize {
    let full = d.full();
    let f = &full.factors;
    let np = f.model_error.rows();
    let lp = f.forward.matrix.cols();
    full.difference.nonzeros()
        + 2 * f.output.nonzeros()
        + 2 * f.observation_precision.nonzeros()
        + f.forward.matrix.nonzeros()
        + transition_entries
        + np
        + lp
}

/// Multiply-adds of the full-order step the emitter writes for `d`.
fn multiply_adds(d: &Derived, update: &BeliefUpdate) -> usize {
    match update {
        BeliefUpdate::Factored => factored_multiply_adds(d),
        BeliefUpdate::Transition { belief_hessian } => {
            let (n, np) = (d.model.agent.states(), belief_hessian.rows());
            let entries = (0..np).flat_map(|r| (0..np).map(move |c| (r, c)));
            transition_multiply_adds(d, entries.filter(|&(r, c)| transition_entry(belief_hessian, n, r, c)).count())
        }
    }
}

/// `((a + b) + (c + d)) + …`: a sum whose dependency chain is logarithmic
/// in the number of terms.
fn balanced_sum(mut terms: Vec<TokenStream>) -> TokenStream {
    if terms.is_empty() {
        return quote!(0.0);
    }
    while terms.len() > 1 {
        let mut paired = Vec::with_capacity(terms.len().div_ceil(2));
        let mut it = terms.into_iter();
        while let Some(a) = it.next() {
            paired.push(match it.next() {
                Some(b) => quote!((#a + #b)),
                None => a,
            });
        }
        terms = paired;
    }
    terms.pop().expect("one term is left")
}

/// Emits the agent type.
pub fn emit(d: &Derived) -> TokenStream {
    let model = &d.model;
    let agent = &model.agent;
    let (n, q, l, p) = (agent.states(), agent.outputs(), agent.inputs(), agent.order);
    let full = d.full();
    let f = &full.factors;
    let w = full.stencil.window_len();
    let (np, qp, lp, qw) = (n * (p + 1), q * (p + 1), l * (p + 1), q * w);
    let name = &model.name;
    let vis = &model.vis;
    let attrs = &model.attrs;
    let private = quote!(::activeinf::__private);

    let [n_, q_, l_, p_, w_, np_, qp_, lp_, qw_] = [n, q, l, p, w, np, qp, lp, qw].map(index);
    // The table-driven update's scratch, sized by the runtime's own rule.
    let scratch_len = quote!(#private::OrderTables::scratch_len(#n_, #q_, #l_, #p_));
    let orders_ = index(p + 1);
    let (stencil_name, accuracy_value, description) = match model.embedding {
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
    let accuracy = index(accuracy_value);
    let sample_time = float(&model.sample_time);
    let sample_time_exact = format_rational(&model.sample_time);
    let perception = float(&model.perception_rate);
    let action = float(&model.action_rate);
    let window_lens = d.orders.iter().map(|o| index(o.stencil.window_len()));
    let update = BeliefUpdate::choose(d);
    let update_form = update.name();
    let mads_count = multiply_adds(d, &update);
    let multiply_adds_lit = index(mads_count);
    let mut factorial = Rational::one();
    let inverse_factorials: Vec<TokenStream> = (0..=p)
        .map(|k| {
            if k > 0 {
                factorial *= Rational::from_integer((k as i64).into());
            }
            float(&factorial.recip())
        })
        .collect();

    let mut matrices = vec![
        const_matrix("A", "State matrix A of the plant model (`n × n`).", &agent.a),
        const_matrix("B", "Input matrix B (`n × l`).", &agent.b),
        const_matrix("C", "Output matrix C (`q × n`).", &agent.c),
    ];
    if let Some(dm) = &agent.d {
        matrices.push(const_matrix("D", "Feedthrough D (`q × l`); in G̃ it sits on the block diagonal only.", dm));
    }
    matrices.extend([
        const_matrix(
            "DIFFERENCE",
            &format!(
                "Finite-difference matrix `E ⊗ I_q` (eq. 4.11; {description}): ỹ = DIFFERENCE · window, \
                 with the window holding the last `WINDOW_LEN` samples oldest first."
            ),
            &full.difference,
        ),
        const_matrix(
            "PROCESS_PRECISION",
            "Generalised process-noise precision `Π_w = S(s_w²)⁻¹ ⊗ Σ_w⁻¹` (eq. 3.14).",
            &f.process_precision,
        ),
        const_matrix(
            "OBSERVATION_PRECISION",
            "Generalised observation-noise precision `Π_z = S(s_z²)⁻¹ ⊗ Σ_z⁻¹` (eq. 3.14).",
            &f.observation_precision,
        ),
        const_matrix(
            "STATE_ERROR_OPERATOR",
            "`D̃ − Ã`: maps μ̃ to the model prediction error before the prior (eq. 5.2).",
            &f.model_error,
        ),
        const_matrix("OUTPUT_MATRIX", "`C̃ = I ⊗ C` (eq. 5.2).", &f.output),
        const_matrix("FORWARD_MODEL", "Generalised forward model G̃ of eq. 5.7 (`ỹ = G̃ ũ`).", &f.forward.matrix),
    ]);
    if let BeliefUpdate::Transition { belief_hessian } = &update {
        matrices.push(const_matrix(
            "BELIEF_HESSIAN",
            "`K = (D̃−Ã)ᵀΠ_w(D̃−Ã) + C̃ᵀΠ_zC̃`: the Hessian of the free energy in μ̃, from which \
             the perception update's transition matrix `I + hD̃ − hα_μK` is formed at run time.",
            belief_hessian,
        ));
    }

    let field_idents: Vec<_> = TABLE_NAMES.iter().map(|n| format_ident!("{}", n)).collect();
    let tables = d.orders.iter().map(|o| {
        let k = index(o.order);
        let wl = index(o.stencil.window_len());
        let mats = o.tables().map(sparse);
        let fields = &field_idents;
        quote!(#private::OrderTables { order: #k, window_len: #wl, #(#fields: #mats),* })
    });
    let tables_exact = d.orders.iter().map(|o| {
        let mats = o.tables().map(sparse_exact);
        quote!([#(#mats),*])
    });
    let table_names = TABLE_NAMES;
    let table_count = index(TABLE_NAMES.len());

    // Straight-line full-order code: the action in the factored form of
    // `activeinf_exact::agent_model`, perception in the form chosen above.
    let one = Rational::one();
    let minus_one = -Rational::one();
    let window = elements("window", qw);
    let differentiate = (0..qp).map(|r| linear(row_terms(&full.difference, r, &window, &one)));
    let (mu, y, prior) = (elements("mu", np), elements("y", qp), elements("prior", np));
    let (eps_y, pi_eps_y, grad_u) = (scalars("eps_y", qp), scalars("pi_eps_y", qp), scalars("grad_u", lp));
    // The action's half of the step is the same in both forms.
    let output_errors = (0..qp).map(|r| {
        let terms = std::iter::once((one.clone(), y[r].clone())).chain(row_terms(&f.output, r, &mu, &minus_one));
        let_sum(&eps_y[r], terms)
    });
    let weighted_output_errors =
        (0..qp).map(|r| let_sum(&pi_eps_y[r], row_terms(&f.observation_precision, r, &eps_y, &one)));
    let action_gradient = (0..lp).map(|r| let_sum(&grad_u[r], column_terms(&f.forward.matrix, r, &pi_eps_y, &one)));
    let action_euler = (0..lp).map(|r| {
        let grad = &grad_u[r];
        let ri = index(r);
        quote!(self.action[#ri] -= dt_alpha_u * #grad;)
    });
    let action_half = quote! {
        #(#output_errors)*
        #(#weighted_output_errors)*
        #(#action_gradient)*
    };

    let belief_update = match &update {
        BeliefUpdate::Factored => {
            let (eps_mu, pi_eps_mu, grad_mu) =
                (scalars("eps_mu", np), scalars("pi_eps_mu", np), scalars("grad_mu", np));
            let model_errors = (0..np).map(|r| {
                let terms = row_terms(&f.model_error, r, &mu, &one).chain([(minus_one.clone(), prior[r].clone())]);
                let_sum(&eps_mu[r], terms)
            });
            let weighted_model_errors =
                (0..np).map(|r| let_sum(&pi_eps_mu[r], row_terms(&f.process_precision, r, &eps_mu, &one)));
            let perception_gradient = (0..np).map(|r| {
                let terms = column_terms(&f.model_error, r, &pi_eps_mu, &one)
                    .chain(column_terms(&f.output, r, &pi_eps_y, &minus_one));
                let_sum(&grad_mu[r], terms)
            });
            let belief_euler = (0..np).map(|r| {
                let grad = &grad_mu[r];
                let ri = index(r);
                if r + n < np {
                    let next = index(r + n);
                    quote!(self.belief[#ri] = mu[#ri] + dt * mu[#next] - dt_alpha_mu * #grad;)
                } else {
                    quote!(self.belief[#ri] = mu[#ri] - dt_alpha_mu * #grad;)
                }
            });
            quote! {
                let prior = &self.prior;
                #(#model_errors)*
                #action_half
                #(#weighted_model_errors)*
                #(#perception_gradient)*
                #(#belief_euler)*
            }
        }
        BeliefUpdate::Transition { belief_hessian } => {
            let (pi_y, drive) = (scalars("pi_y", qp), scalars("drive", np));
            let force = elements("force", np);
            let weighted_outputs = (0..qp).map(|r| let_sum(&pi_y[r], row_terms(&f.observation_precision, r, &y, &one)));
            let drives = (0..np).map(|r| {
                let terms =
                    std::iter::once((one.clone(), force[r].clone())).chain(column_terms(&f.output, r, &pi_y, &one));
                let_sum(&drive[r], terms)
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
    };
    let update_doc = match &update {
        BeliefUpdate::Factored => {
            "Full-order perception and action, unrolled: the prediction errors \
             `eps_mu = (D̃−Ã)μ̃ − ξ̃` and `eps_y = ỹ − C̃μ̃` (eq. 5.2), their precision-weighted forms \
             `pi_eps_mu = Π_w eps_mu` and `pi_eps_y = Π_z eps_y`, the gradients of eq. 5.4 \
             (`grad_mu = (D̃−Ã)ᵀ pi_eps_mu − C̃ᵀ pi_eps_y`) and eq. 5.5 (`grad_u = G̃ᵀ pi_eps_y`), then \
             forward Euler."
        }
        BeliefUpdate::Transition { .. } => {
            "Full-order perception and action, unrolled. Perception (eq. 5.4 with forward Euler) is \
             `μ̃ ← T μ̃ + hα_μ drive` with the transition matrix `t = I + hD̃ − hα_μ BELIEF_HESSIAN` and \
             `drive = b + C̃ᵀ pi_y`, `pi_y = Π_z ỹ`, `b = (D̃−Ã)ᵀ Π_w ξ̃`: the chain from μ̃ to the next \
             μ̃ is one product. Action (eq. 5.5): `eps_y = ỹ − C̃μ̃`, `pi_eps_y = Π_z eps_y`, \
             `grad_u = G̃ᵀ pi_eps_y`, then forward Euler."
        }
    };

    // Run-time state of the transition form, kept in step with the
    // learning rates and the reference.
    let transition_state = matches!(update, BeliefUpdate::Transition { .. });
    let (transition_fields, transition_init, refresh_transition, refresh_force, transition_items) = if transition_state
    {
        (
            quote! {
                /// `T = I + hD̃ − hα_μ K` for the current perception rate.
                transition: [[f64; #np_]; #np_],
                /// `b = (D̃−Ã)ᵀ Π_w ξ̃` for the current reference.
                prior_force: [f64; #np_],
            },
            quote! {
                transition: Self::transition_matrix(Self::DEFAULT_LEARNING_RATES),
                prior_force: [0.0; #np_],
            },
            quote!(self.transition = Self::transition_matrix(rates);),
            quote! {
                let mut weighted = [0.0; #np_];
                Self::TABLES[#p_].process_precision.mul_into(&self.prior, &mut weighted);
                self.prior_force = [0.0; #np_];
                Self::TABLES[#p_].model_error.transpose_mul_add(&weighted, &mut self.prior_force);
            },
            quote! {
                /// The transition matrix `T = I + hD̃ − hα_μ K` of the perception update
                /// for the perception rate in `rates`, formed in f64 from
                /// [`Self::BELIEF_HESSIAN`] (entries that are zero for every rate stay zero).
                pub fn transition_matrix(rates: #private::LearningRates) -> [[f64; #np_]; #np_] {
                    let dt = Self::SAMPLE_TIME;
                    let dt_alpha_mu = dt * rates.perception;
                    let mut t = [[0.0; #np_]; #np_];
                    for (r, row) in t.iter_mut().enumerate() {
                        for (c, entry) in row.iter_mut().enumerate() {
                            let identity = if r == c { 1.0 } else { 0.0 };
                            let shift = if c == r + #n_ { dt } else { 0.0 };
                            *entry = identity + shift - dt_alpha_mu * Self::BELIEF_HESSIAN[r][c];
                        }
                    }
                    t
                }
            },
        )
    } else {
        Default::default()
    };

    let generated_doc = format!(
        "\n\nGenerated by `activeinf!`: an Active Inference agent in generalised coordinates for the plant \
         `x' = Ax + Bu + w, y = Cx + z` with n = {n} states, q = {q} outputs, l = {l} inputs, embedding order p = {p}, \
         {description} over a window of {w} samples, sample time h = {sample_time_exact} s. \
         All matrices were derived and verified in exact rational arithmetic at compile time; their exact values are the \
         `*_EXACT` constants. A full-order step costs {mads} multiply-adds and allocates nothing.\n\n\
         Use: `let mut agent = {name}::new(set_point);` then, once per sample, `let u = agent.step(y);` \
         applies perception and action (eq. 5.4–5.5) and returns the action for the next sample period.",
        mads = mads_count,
    );

    quote! {
        #(#attrs)*
        #[doc = #generated_doc]
        #[derive(Debug, Clone)]
        #vis struct #name {
            window: [f64; #qw_],
            filled: usize,
            order: usize,
            belief: [f64; #np_],
            output: [f64; #qp_],
            action: [f64; #lp_],
            reference: [f64; #np_],
            prior: [f64; #np_],
            rates: #private::LearningRates,
            #transition_fields
        }

        #[allow(clippy::excessive_precision, clippy::unreadable_literal, clippy::approx_constant)]
        impl #name {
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
            pub const SAMPLE_TIME: f64 = #sample_time;
            /// Sample time h in seconds, exact.
            pub const SAMPLE_TIME_EXACT: &'static str = #sample_time_exact;
            /// Multiply-adds of one full-order step in its [`Self::UPDATE_FORM`]: every term of
            /// every product the straight-line step forms (terms with a coefficient ±1, which are
            /// plain additions, included) plus forward Euler.
            pub const MULTIPLY_ADDS: usize = #multiply_adds_lit;
            /// How the full-order step evaluates perception: `"factored"` (the
            /// sparse factors in turn) or `"transition"` (one product with the
            /// run-time matrix `I + hD̃ − hα_μK`), as the input's `update_form`
            /// says or, without it, whichever costs fewer multiply-adds (ties go
            /// to the transition form, whose dependency chain is shorter).
            pub const UPDATE_FORM: &'static str = #update_form;
            /// `1/k!` for `k = 0..=p` (correctly rounded): the Taylor coefficients of [`Self::action_at`].
            pub const INVERSE_FACTORIALS: [f64; #orders_] = [#(#inverse_factorials),*];
            /// Learning rates given in the macro input.
            pub const DEFAULT_LEARNING_RATES: #private::LearningRates =
                #private::LearningRates { perception: #perception, action: #action };

            #(#matrices)*

            /// Sparse tables of every order `0..=p` (the warm-up path and the free energy).
            const TABLES: [#private::OrderTables<'static>; #orders_] = [#(#tables),*];
            /// Exact values of the non-zero entries of [`Self::TABLES`], row by row, per order.
            pub const TABLES_EXACT: [[&'static [&'static str]; #table_count]; #orders_] = [#(#tables_exact),*];
            /// Names of the tables in [`Self::TABLES_EXACT`], in order.
            pub const TABLE_NAMES: [&'static str; #table_count] = [#(#table_names),*];

            /// An agent steering its belief to `set_point` (higher derivatives zero):
            /// `μ̃_ref = [set_point, 0, …]` and `ξ̃ = (D̃ − Ã) μ̃_ref`.
            pub fn new(set_point: [f64; #n_]) -> Self {
                let mut reference = [0.0; #np_];
                reference[..#n_].copy_from_slice(&set_point);
                Self::with_reference(reference)
            }

            /// An agent steering its belief to the generalised reference `μ̃_ref`.
            pub fn with_reference(reference: [f64; #np_]) -> Self {
                let mut agent = Self {
                    window: [0.0; #qw_],
                    filled: 0,
                    order: 0,
                    belief: [0.0; #np_],
                    output: [0.0; #qp_],
                    action: [0.0; #lp_],
                    reference,
                    prior: [0.0; #np_],
                    rates: Self::DEFAULT_LEARNING_RATES,
                    #transition_init
                };
                agent.set_reference(reference);
                agent
            }

            /// Changes the generalised reference `μ̃_ref` (and so the prior ξ̃).
            pub fn set_reference(&mut self, reference: [f64; #np_]) {
                Self::TABLES[#p_].model_error.mul_into(&reference, &mut self.prior);
                #refresh_force
                self.reference = reference;
            }

            /// Starts the belief at `μ = state` (higher orders zero), as listing B.9 does with x₀.
            pub fn with_initial_belief(mut self, state: [f64; #n_]) -> Self {
                self.belief[..#n_].copy_from_slice(&state);
                self
            }

            /// Starts the action at `u = action` (higher orders zero).
            pub fn with_initial_action(mut self, action: [f64; #l_]) -> Self {
                self.action[..#l_].copy_from_slice(&action);
                self
            }

            /// Uses `rates` instead of [`Self::DEFAULT_LEARNING_RATES`].
            pub fn with_learning_rates(mut self, rates: #private::LearningRates) -> Self {
                self.set_learning_rates(rates);
                self
            }

            /// One sample period: [`observe`](Self::observe) `y`, [`update`](Self::update),
            /// and return the action `u = ũ[0..l]` to apply until the next sample.
            pub fn step(&mut self, y: [f64; #q_]) -> [f64; #l_] {
                self.observe(y);
                self.update();
                let mut u = [0.0; #l_];
                u.copy_from_slice(&self.action[..#l_]);
                u
            }

            /// Pushes the output sample `y` into the window and forms ỹ at the
            /// highest embedding order the samples so far support.
            pub fn observe(&mut self, y: [f64; #q_]) {
                #private::push_sample(&mut self.window, &y);
                // The full order needs the whole window, so once it is
                // reached the window stays full.
                if self.order == #p_ {
                    self.output = self.differentiate_full();
                } else {
                    self.observe_warm_up();
                }
            }

            /// One forward-Euler step of perception (eq. 5.4) and action (eq. 5.5).
            pub fn update(&mut self) {
                if self.order == #p_ {
                    self.update_full();
                } else {
                    self.update_warm_up();
                }
            }

            /// The belief μ̃ (derivative-major: entry `d·n + i` is `μ_i^(d)`).
            pub fn belief(&self) -> &[f64; #np_] {
                &self.belief
            }

            /// The generalised output ỹ of the last observation.
            pub fn generalised_output(&self) -> &[f64; #qp_] {
                &self.output
            }

            /// The generalised action ũ; the plant receives its first l entries.
            pub fn generalised_action(&self) -> &[f64; #lp_] {
                &self.action
            }

            /// The action `τ` seconds after the last update as the Taylor expansion of
            /// the generalised action, `u(t+τ) = Σ_k ũ⁽ᵏ⁾ τ^k/k!`: to deliver ũ's higher
            /// orders to an actuator between samples (thesis §5.4, "input
            /// incompatibility"). `action_at(0.0)` is the `u` that [`step`](Self::step)
            /// returns.
            pub fn action_at(&self, tau: f64) -> [f64; #l_] {
                let mut u = [0.0; #l_];
                for (i, slot) in u.iter_mut().enumerate() {
                    // Horner from the highest order down.
                    *slot = (0..=#p_)
                        .rev()
                        .fold(0.0, |acc, k| acc * tau + Self::INVERSE_FACTORIALS[k] * self.action[k * Self::INPUTS + i]);
                }
                u
            }

            /// The generalised reference μ̃_ref.
            pub fn reference(&self) -> &[f64; #np_] {
                &self.reference
            }

            /// The embedding order in use (it grows while the window fills).
            pub fn active_order(&self) -> usize {
                self.order
            }

            /// Free energy (eq. 5.3) of the current belief and the last ỹ at the active order.
            pub fn free_energy(&self) -> f64 {
                let mut scratch = [0.0; #scratch_len];
                Self::TABLES[self.order].free_energy(&self.belief, &self.output, &self.reference, #n_, #q_, &mut scratch)
            }

            /// The learning rates in use.
            pub fn learning_rates(&self) -> #private::LearningRates {
                self.rates
            }

            /// Changes the learning rates from the next update on.
            pub fn set_learning_rates(&mut self, rates: #private::LearningRates) {
                self.rates = rates;
                #refresh_transition
            }

            #transition_items

            /// Counts the sample while the window fills, raises the order, and forms
            /// ỹ at it (from the order's sparse table below the full order). Out of
            /// line and cold: it runs for the first few samples only, and keeping
            /// its code and stack frame out of [`step`](Self::step) keeps the
            /// full-order path lean.
            #[cold]
            #[inline(never)]
            fn observe_warm_up(&mut self) {
                if self.filled < #w_ {
                    self.filled += 1;
                    self.order = #private::active_order(&Self::WINDOW_LENS, self.filled);
                }
                if self.order == #p_ {
                    self.output = self.differentiate_full();
                } else {
                    Self::TABLES[self.order].differentiate(&self.window, #q_, &mut self.output);
                }
            }

            /// Perception and action at a warm-up order, from its sparse tables
            /// (out of line and cold, as [`Self::observe_warm_up`]).
            #[cold]
            #[inline(never)]
            fn update_warm_up(&mut self) {
                let mut scratch = [0.0; #scratch_len];
                let state = #private::AgentState {
                    states: #n_,
                    inputs: #l_,
                    belief: &mut self.belief,
                    action: &mut self.action,
                    output: &self.output,
                    reference: &self.reference,
                    scratch: &mut scratch,
                };
                Self::TABLES[self.order].update(state, self.rates, Self::SAMPLE_TIME);
            }

            /// ỹ = DIFFERENCE · window, unrolled.
            #[inline]
            fn differentiate_full(&self) -> [f64; #qp_] {
                let window = &self.window;
                [#(#differentiate),*]
            }

            #[doc = #update_doc]
            #[inline]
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

        impl #private::Agent for #name {
            fn dimensions(&self) -> #private::Dimensions {
                #private::Dimensions { states: #n_, outputs: #q_, inputs: #l_, order: #p_, window_len: #w_ }
            }
            fn observe(&mut self, y: &[f64]) {
                let mut sample = [0.0; #q_];
                sample.copy_from_slice(&y[..#q_]);
                #name::observe(self, sample);
            }
            fn observe_generalised(&mut self, y: &[f64], order: usize) {
                self.order = if order < #p_ { order } else { #p_ };
                self.filled = Self::WINDOW_LENS[self.order];
                self.output.copy_from_slice(&y[..#qp_]);
            }
            fn update(&mut self) {
                #name::update(self);
            }
            fn belief(&self) -> &[f64] {
                &self.belief
            }
            fn generalised_output(&self) -> &[f64] {
                &self.output
            }
            fn generalised_action(&self) -> &[f64] {
                &self.action
            }
            fn free_energy(&self) -> f64 {
                #name::free_energy(self)
            }
            fn active_order(&self) -> usize {
                self.order
            }
            fn learning_rates(&self) -> #private::LearningRates {
                self.rates
            }
            fn set_learning_rates(&mut self, rates: #private::LearningRates) {
                #name::set_learning_rates(self, rates);
            }
        }
    }
}
