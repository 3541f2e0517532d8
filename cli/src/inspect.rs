//! Inspection of the exact matrices the macro derives: finite-difference
//! coefficients (thesis eq. 4.9–4.11), temporal covariance and precision
//! (eq. 3.12–3.14) and the generalised forward model (eq. 5.6–5.7, or the
//! Markov parameters of the generalised motion).

use std::io::Write;

use activeinf_exact::covariance::{channel_precision, temporal_covariance, temporal_precision};
use activeinf_exact::forward::forward_model;
use activeinf_exact::spec::{self, ForwardModelKind};
use activeinf_exact::stencil::{DifferenceMatrix, Stencil};
use activeinf_exact::{format_rational, Matrix};
use clap::{Args, ValueEnum};
use serde_json::Value;

use crate::error::{usage, Failure};
use crate::format::{exact_cells, json_matrix, json_object, render_matrix, render_table};
use crate::parse;

/// The stencil names accepted on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StencilArg {
    /// `y_{k-(p+o-1)} … y_k`: causal, the only one usable on-line.
    #[value(alias = "b")]
    Backward,
    /// Symmetric around `y_k`.
    #[value(alias = "c")]
    Central,
    /// `y_k … y_{k+p+o-1}`.
    #[value(alias = "f")]
    Forward,
}

impl From<StencilArg> for Stencil {
    fn from(s: StencilArg) -> Self {
        match s {
            StencilArg::Backward => Stencil::Backward,
            StencilArg::Central => Stencil::Central,
            StencilArg::Forward => Stencil::Forward,
        }
    }
}

/// The forward-model names accepted on the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum ForwardModelArg {
    /// The thesis's steady-state relation (eq. 5.7): needs an invertible A.
    #[default]
    SteadyState,
    /// The Markov parameters C A^k B of the generalised motion from rest: any A.
    Markov,
}

impl From<ForwardModelArg> for ForwardModelKind {
    fn from(kind: ForwardModelArg) -> Self {
        match kind {
            ForwardModelArg::SteadyState => ForwardModelKind::SteadyState,
            ForwardModelArg::Markov => ForwardModelKind::Markov,
        }
    }
}

/// Options of `activeinf coefficients`.
#[derive(Debug, Args)]
pub struct CoefficientsArgs {
    /// Which samples around y_k the estimates use.
    #[arg(long, value_enum)]
    pub stencil: StencilArg,
    /// Embedding order: rows are the derivatives 0..=p.
    #[arg(short = 'p', long = "order", value_name = "P")]
    pub order: usize,
    /// Accuracy order: the error of each estimate is O(h^o).
    #[arg(short = 'o', long = "accuracy", value_name = "O")]
    pub accuracy: usize,
    /// Print JSON with exact strings instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Options of `activeinf precision`.
#[derive(Debug, Args)]
pub struct PrecisionArgs {
    /// Smoothness s of the noise (kernel width, s > 0), read exactly: `0.1` is 1/10.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub smoothness: String,
    /// Standard deviations σ of the noise channels, comma-separated (σ > 0).
    #[arg(long, value_name = "σ1,σ2,...", allow_hyphen_values = true)]
    pub sigma: String,
    /// Embedding order: S is (p+1)×(p+1).
    #[arg(short = 'p', long = "order", value_name = "P")]
    pub order: usize,
    /// Print JSON with exact strings instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Options of `activeinf forward-model`.
#[derive(Debug, Args)]
pub struct ForwardModelArgs {
    /// State matrix A (n×n; invertible for the steady-state model), e.g. '[[-1, 0], [1/3, -2]]'.
    #[arg(long = "a", alias = "A", value_name = "MATRIX", allow_hyphen_values = true)]
    pub a: String,
    /// Input matrix B (n×l).
    #[arg(long = "b", alias = "B", value_name = "MATRIX", allow_hyphen_values = true)]
    pub b: String,
    /// Output matrix C (q×n).
    #[arg(long = "c", alias = "C", value_name = "MATRIX", allow_hyphen_values = true)]
    pub c: String,
    /// Feedthrough matrix D (q×l); absent means zero.
    #[arg(long = "d", alias = "D", value_name = "MATRIX", allow_hyphen_values = true)]
    pub d: Option<String>,
    /// Embedding order: G̃ is q(p+1)×l(p+1).
    #[arg(short = 'p', long = "order", value_name = "P")]
    pub order: usize,
    /// Which forward model: the steady-state G̃ of eq. 5.7 or the Markov parameters.
    #[arg(long, value_enum, default_value_t = ForwardModelArg::SteadyState, value_name = "KIND")]
    pub forward_model: ForwardModelArg,
    /// Print JSON with exact strings instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `activeinf coefficients`: the weights of `DifferenceMatrix::new(stencil, p, o)`.
pub fn coefficients(args: &CoefficientsArgs, out: &mut impl Write) -> Result<(), Failure> {
    let p = parse::check_order(args.order)?;
    let o = parse::check_accuracy(args.accuracy)?;
    let stencil = Stencil::from(args.stencil);
    let e = DifferenceMatrix::new(stencil, p, o);
    if args.json {
        let text = json_object(&[
            ("stencil", Value::from(stencil.name())),
            ("order", Value::from(p)),
            ("accuracy", Value::from(o)),
            ("offsets", Value::from(e.offsets.clone())),
            ("rows", json_matrix(&e.weights)),
        ]);
        writeln!(out, "{text}")?;
        return Ok(());
    }
    writeln!(
        out,
        "{stencil} differences, embedding order p = {p}, accuracy o = {o}: \
         row d holds the weights w_j of h^d·y^(d)(t_k) ≈ Σ_j w_j·y_(k+j)"
    )?;
    let headings: Vec<String> = e.offsets.iter().map(i64::to_string).collect();
    let rows: Vec<(String, Vec<String>)> =
        exact_cells(&e.weights).into_iter().enumerate().map(|(d, cells)| (format!("d={d}"), cells)).collect();
    write!(out, "{}", render_table(Some(("j:", &headings)), &rows))?;
    Ok(())
}

/// `activeinf precision`: S, S⁻¹ and S⁻¹ ⊗ diag(σ²)⁻¹.
pub fn precision(args: &PrecisionArgs, out: &mut impl Write) -> Result<(), Failure> {
    let p = parse::check_order(args.order)?;
    let s = parse::smoothness("--smoothness", &args.smoothness)?;
    let sigma = parse::sigma_list("--sigma", &args.sigma)?;
    let covariance = temporal_covariance(p, &s);
    // S is positive definite for s > 0 and every σ is non-zero, so neither
    // step can fail; the errors are mapped rather than unwrapped all the same.
    let precision = temporal_precision(p, &s).map_err(|e| Failure::Failed(format!("S is not invertible: {e}")))?;
    let channels =
        channel_precision(&sigma).map_err(|e| Failure::Failed(format!("diag(σ²) is not invertible: {e}")))?;
    let generalised = precision.kron(&channels);
    if args.json {
        let text = json_object(&[
            ("temporal_covariance", json_matrix(&covariance)),
            ("temporal_precision", json_matrix(&precision)),
            ("precision", json_matrix(&generalised)),
        ]);
        writeln!(out, "{text}")?;
        return Ok(());
    }
    let s_text = format_rational(&s);
    let sigma_text: Vec<String> = sigma.iter().map(format_rational).collect();
    writeln!(out, "temporal covariance S (p = {p}, s = {s_text}; rows and columns are derivative orders 0..={p}):")?;
    write!(out, "{}", render_matrix(&covariance))?;
    writeln!(out)?;
    writeln!(out, "temporal precision S⁻¹:")?;
    write!(out, "{}", render_matrix(&precision))?;
    writeln!(out)?;
    writeln!(
        out,
        "generalised precision S⁻¹ ⊗ diag(σ²)⁻¹ (σ = {}; index d·q + i is derivative d of channel i, q = {}):",
        sigma_text.join(", "),
        sigma.len()
    )?;
    write!(out, "{}", render_matrix(&generalised))?;
    Ok(())
}

/// `activeinf forward-model`: G̃ of eq. 5.6–5.7 or of the Markov parameters.
pub fn forward(args: &ForwardModelArgs, out: &mut impl Write) -> Result<(), Failure> {
    let p = parse::check_order(args.order)?;
    let a = parse::matrix("--a", &args.a)?;
    let b = parse::matrix("--b", &args.b)?;
    let c = parse::matrix("--c", &args.c)?;
    let d = args.d.as_deref().map(|text| parse::matrix("--d", text)).transpose()?;
    check_shapes(&a, &b, &c, d.as_ref())?;
    let kind = ForwardModelKind::from(args.forward_model);
    spec::check_forward_model(&a, kind).map_err(|e| parse::flag_error("--a", &e))?;
    let model = forward_model(kind, &a, &b, &c, d.as_ref(), p).map_err(|e| usage(format!("--a: {e}")))?;
    if args.json {
        writeln!(out, "{}", json_object(&[("forward_model", json_matrix(&model.matrix))]))?;
        return Ok(());
    }
    writeln!(
        out,
        "generalised forward model G̃ (ỹ = G̃ũ, p = {p}, n = {}, l = {}, q = {}): block (d, k) maps u^(k) to y^(d)",
        a.rows(),
        b.cols(),
        c.rows()
    )?;
    write!(out, "{}", render_matrix(&model.matrix))?;
    Ok(())
}

/// A square n×n, B n×l, C q×n, D q×l. The exact algebra asserts these, so
/// they are checked here, where the user can be told which matrix is wrong:
/// an error about `plant.B` is reported at `--b`.
fn check_shapes(a: &Matrix, b: &Matrix, c: &Matrix, d: Option<&Matrix>) -> Result<(), Failure> {
    let shape = |m: &Matrix| (m.rows(), m.cols());
    match spec::check_plant_shapes(shape(a), shape(b), shape(c), d.map(shape)).first() {
        Some(error) => {
            let flag = format!("--{}", error.key.as_str().trim_start_matches("plant.").to_lowercase());
            Err(parse::flag_error(&flag, error))
        }
        None => Ok(()),
    }
}
