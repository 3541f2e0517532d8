//! [`Spec`] → [`Model`]: exact numbers, known keys, shapes and ranges. Every
//! problem found is reported, each at the token it concerns.

use activeinf_exact::agent_model::{AgentModel, NoiseModel, ObservationPrecision};
use activeinf_exact::stencil::{Embedding, Stencil};
use activeinf_exact::{parse_rational, Matrix, Rational};
use num_traits::{Signed, Zero};
use proc_macro2::Span;
use syn::{Attribute, Ident, Visibility};

use crate::parse::{Field, List, ListItem, Locate, Number, Spec, Value};

/// Largest supported embedding order. Beyond it the entries of S⁻¹ grow like
/// (2p−1)!!/(2s²)^p and the finite-difference gains like 2^p/h^p, so an f64
/// agent has no accuracy left; the exact algebra and expansion time also
/// grow like p³.
pub const MAX_ORDER: usize = 12;
/// Largest accuracy order: windows beyond p + 8 samples only add lag and
/// round-off (thesis §4.2.1).
pub const MAX_ACCURACY: usize = 8;
/// Largest stride between stencil samples.
pub const MAX_STRIDE: usize = 64;
/// Largest generalised dimension n(p+1), q(p+1) or l(p+1). The unrolled
/// full-order update has about (n(p+1))² + 2·n(p+1)·q(p+1) multiply-adds and
/// the exact derivation of all warm-up orders grows like (n(p+1))³; beyond
/// 28 the straight-line code is no faster than vectorised matrix kernels and
/// belongs in the run-time agent.
pub const MAX_GENERALISED: usize = 28;
/// Largest least-squares window: every generalised output reads every
/// window sample, so the unrolled code grows like q(p+1)·window.
pub const MAX_WINDOW: usize = 512;
/// Largest number of states, outputs or inputs: the unrolled update has
/// about (n(p+1))² multiply-adds, which past this size belongs in a
/// run-time agent with matrix kernels rather than in straight-line code.
pub const MAX_DIMENSION: usize = 6;

/// A validated model, ready for exact derivation.
pub struct Model {
    /// Attributes for the generated type.
    pub attrs: Vec<Attribute>,
    /// Visibility of the generated type.
    pub vis: Visibility,
    /// Name of the generated type.
    pub name: Ident,
    /// Plant, embedding order and noise.
    pub agent: AgentModel,
    /// How ỹ is estimated from the output samples.
    pub embedding: Embedding,
    /// Sample time h, exact.
    pub sample_time: Rational,
    /// Default α_μ.
    pub perception_rate: Rational,
    /// Default α_u.
    pub action_rate: Rational,
    /// How the full-order step evaluates perception, if the input says;
    /// otherwise the emitter chooses.
    pub update_form: Option<UpdateForm>,
    /// Where the invocation is, for errors found later.
    pub span: Span,
}

/// The two forms of the full-order perception update (`update_form`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpdateForm {
    /// Multiply by the sparse factors (D̃−Ã), Π_w, (D̃−Ã)ᵀ, C̃ᵀ in turn.
    Factored,
    /// One product with the run-time matrix `I + hD̃ − hα_μK`.
    Transition,
}

impl UpdateForm {
    /// The name used in the macro input and in `UPDATE_FORM`.
    pub fn name(self) -> &'static str {
        match self {
            UpdateForm::Factored => "factored",
            UpdateForm::Transition => "transition",
        }
    }
}

const TOP_KEYS: &[&str] = &[
    "plant",
    "embedding_order",
    "accuracy",
    "stencil",
    "stride",
    "window",
    "degree",
    "sample_time",
    "process_noise",
    "observation_noise",
    "learning_rate",
    "update_form",
];
const PLANT_KEYS: &[&str] = &["A", "B", "C", "D"];
const NOISE_KEYS: &[&str] = &["sigma", "smoothness"];
const OBSERVATION_NOISE_KEYS: &[&str] = &["sigma", "smoothness", "precision"];
const RATE_KEYS: &[&str] = &["perception", "action"];

/// Collects errors so that all of them are reported at once.
#[derive(Default)]
pub struct Errors(Option<syn::Error>);

impl Errors {
    /// Adds an error at `place`.
    pub fn push(&mut self, place: impl Locate, message: impl std::fmt::Display) {
        let error = place.error(message.to_string());
        match &mut self.0 {
            Some(all) => all.combine(error),
            None => self.0 = Some(error),
        }
    }

    /// `Ok(value)` if no error was pushed.
    pub fn finish<T>(self, value: T) -> syn::Result<T> {
        match self.0 {
            Some(error) => Err(error),
            None => Ok(value),
        }
    }
}

/// Validates a parsed invocation.
pub fn validate(spec: Spec) -> syn::Result<Model> {
    let mut errors = Errors::default();
    for attr in &spec.attrs {
        if !attr.path().is_ident("doc") {
            errors.push(
                attr,
                "only doc comments are allowed on the agent; the generated type derives Debug and Clone itself",
            );
        }
    }
    let top = Block::new(&spec.fields, TOP_KEYS, "agent", spec.name.span(), &mut errors);

    let plant = top.required("plant", "the plant `{ A: [[..]], B: [[..]], C: [[..]] }`", &mut errors);
    let plant = plant
        .and_then(|v| block_fields(v, &mut errors).map(|f| (f, v.span())))
        .map(|(f, place)| Block::new(f, PLANT_KEYS, "plant", place, &mut errors));
    let matrix = |key: &str, errors: &mut Errors| -> Option<(Matrix, Span)> {
        let block = plant.as_ref()?;
        let value = if key == "D" {
            block.get(key)?
        } else {
            let what = format!("the {key} matrix, e.g. `{key}: [[1]]`");
            block.required(key, &what, errors)?
        };
        exact_matrix(value, key, errors).map(|m| (m, value.span()))
    };
    let a = matrix("A", &mut errors);
    let b = matrix("B", &mut errors);
    let c = matrix("C", &mut errors);
    let d = matrix("D", &mut errors);

    let order = top
        .required("embedding_order", "the embedding order p, e.g. `embedding_order: 3`", &mut errors)
        .and_then(|v| small_integer(v, "embedding_order", 0, MAX_ORDER, ORDER_CAP_REASON, &mut errors));
    let embedding = embedding(&top, order, &mut errors);
    let sample_time = top
        .required("sample_time", "the sample time h in seconds, e.g. `sample_time: 0.001`", &mut errors)
        .and_then(|v| positive_number(v, "sample_time", "the sample time", &mut errors));

    let states = a.as_ref().map(|(m, _)| m.rows());
    let outputs = c.as_ref().map(|(m, _)| m.rows());
    let process = noise(&top, "process_noise", NOISE_KEYS, states, "state", &mut errors).map(|(noise, _)| noise);
    let observation = noise(&top, "observation_noise", OBSERVATION_NOISE_KEYS, outputs, "output", &mut errors);

    let rates = top
        .required("learning_rate", "the default learning rates `{ perception: 0.2, action: 0.1 }`", &mut errors)
        .and_then(|v| block_fields(v, &mut errors).map(|f| (f, v.span())))
        .map(|(f, place)| Block::new(f, RATE_KEYS, "learning_rate", place, &mut errors));
    let rate = |key: &str, errors: &mut Errors| {
        let block = rates.as_ref()?;
        let what = format!("the {key} learning rate, e.g. `{key}: 0.1`");
        let value = block.required(key, &what, errors)?;
        let q = number(value, key, errors)?;
        if q.is_negative() {
            errors.push(
                value,
                format!("the {key} learning rate must not be negative: got {}; use a value ≥ 0", text_of(value)),
            );
            return None;
        }
        Some(q)
    };
    let perception_rate = rate("perception", &mut errors);
    let action_rate = rate("action", &mut errors);
    // None: not given (the emitter chooses); Some(None): invalid (reported).
    let update_form = top.get("update_form").map(|value| match value {
        Value::Ident(ident) if ident == "factored" => Some(UpdateForm::Factored),
        Value::Ident(ident) if ident == "transition" => Some(UpdateForm::Transition),
        other => {
            errors.push(
                other,
                "unknown update_form: expected `factored` (the sparse factors in turn) or `transition` (one product \
                 with the run-time matrix I + hD̃ − hα_μK); leave it out to let the generator choose",
            );
            None
        }
    });

    check_shapes(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), &mut errors);
    if let (Some(p), Some(order_value)) = (order, top.get("embedding_order")) {
        let sizes = [("states", &a, true), ("outputs", &c, true), ("inputs", &b, false)];
        for (what, matrix, rows) in sizes {
            let Some((m, _)) = matrix else { continue };
            let count = if rows { m.rows() } else { m.cols() };
            // Beyond MAX_DIMENSION the size alone is reported already.
            if count <= MAX_DIMENSION && count * (p + 1) > MAX_GENERALISED {
                errors.push(
                    order_value,
                    format!(
                        "embedding order {p} with {count} {what} gives {} generalised {what}, more than the supported \
                         {MAX_GENERALISED}: the unrolled update grows like (n(p+1))² and its exact derivation like \
                         (n(p+1))³; lower the order or use the run-time agent",
                        count * (p + 1)
                    ),
                );
            }
        }
    }
    if let Some((a, span)) = &a {
        if a.rows() == a.cols() && a.inverse().is_err() {
            errors.push(
                *span,
                "A is singular: the generalised forward model (eq. 5.7) is a steady-state relation and needs A⁻¹",
            );
        }
    }

    let model = (|| {
        Some(Model {
            attrs: spec.attrs,
            vis: spec.vis,
            span: spec.name.span(),
            name: spec.name,
            agent: AgentModel {
                a: a?.0,
                b: b?.0,
                c: c?.0,
                d: d.map(|(m, _)| m),
                order: order?,
                process: process?,
                observation: observation.as_ref()?.0.clone(),
                observation_precision: observation?.1?,
            },
            embedding: embedding?,
            sample_time: sample_time?,
            perception_rate: perception_rate?,
            action_rate: action_rate?,
            update_form: match update_form {
                Some(form) => Some(form?),
                None => None,
            },
        })
    })();
    match (errors.0, model) {
        (Some(error), _) => Err(error),
        (None, Some(model)) => Ok(model),
        (None, None) => Err(syn::Error::new(Span::call_site(), "invalid agent definition")),
    }
}

const STENCILS: [&str; 4] = ["backward", "central", "forward", "least_squares"];

/// `stencil`, `accuracy`, `stride`, `window` and `degree` → an [`Embedding`].
/// Every key is checked even when the stencil name is wrong, so that all
/// problems are reported together.
fn embedding(top: &Block, order: Option<usize>, errors: &mut Errors) -> Option<Embedding> {
    // None: least squares; Some(None): unknown name (already reported).
    let stencil: Option<Option<Stencil>> = match top.get("stencil") {
        Some(Value::Ident(ident)) if ident == "least_squares" => None,
        Some(Value::Ident(ident)) => {
            match ident.to_string().parse::<Stencil>() {
                Ok(s) if ident != "b" && ident != "c" && ident != "f" => Some(Some(s)),
                _ => {
                    let hint = closest(&ident.to_string(), STENCILS)
                        .map_or(String::new(), |k| format!("; did you mean `{k}`?"));
                    errors.push(
                    ident.span(),
                    format!("unknown stencil `{ident}`: expected `backward`, `central`, `forward` or `least_squares`{hint}"),
                );
                    Some(None)
                }
            }
        }
        Some(other) => {
            errors.push(other, "expected a stencil name: `backward`, `central`, `forward` or `least_squares`");
            Some(None)
        }
        None => Some(Some(Stencil::Backward)),
    };
    let misplaced = |keys: &[&str], why: &str, errors: &mut Errors| {
        for key in keys {
            if let Some(field) = top.fields.iter().find(|f| f.key == key) {
                errors.push(field.key.span(), format!("`{key}` {why}"));
            }
        }
    };
    match stencil {
        None => {
            misplaced(&["accuracy", "stride"], "applies to finite-difference stencils, not to `least_squares`", errors);
            let window = top
                .required("window", "the number of samples the least-squares fit uses, e.g. `window: 50`", errors)
                .and_then(|v| {
                    small_integer(v, "window", 1, MAX_WINDOW, "each output order reads every window sample", errors)
                });
            let p = order?;
            let degree = match top.get("degree") {
                Some(v) => small_integer(
                    v,
                    "degree",
                    p,
                    MAX_ORDER,
                    "the fit's degree must be at least the embedding order",
                    errors,
                ),
                None => Some(p),
            };
            let (window, degree) = (window?, degree?);
            if degree >= window {
                let v = top.get("window").expect("window was given");
                errors
                    .push(v, format!("the window must hold more samples than the fit's degree {degree}: got {window}"));
                return None;
            }
            Some(Embedding::LeastSquares { degree, window })
        }
        Some(stencil) => {
            misplaced(&["window", "degree"], "applies to `stencil: least_squares` only", errors);
            let accuracy = match top.get("accuracy") {
                Some(v) => small_integer(v, "accuracy", 1, MAX_ACCURACY, ACCURACY_REASON, errors),
                None => Some(1),
            };
            let stride = match top.get("stride") {
                Some(v) => small_integer(v, "stride", 1, MAX_STRIDE, STRIDE_REASON, errors),
                None => Some(1),
            };
            Some(Embedding::Stencil { stencil: stencil?, accuracy: accuracy?, stride: stride? })
        }
    }
}

const ORDER_CAP_REASON: &str =
    "beyond it S⁻¹ entries grow like (2p−1)!!/(2s²)^p and finite-difference gains like 2^p/h^p, leaving an f64 agent no accuracy";
const STRIDE_REASON: &str = "the window holds every sample in between, (p + o − 1)·stride + 1 in all";
const ACCURACY_REASON: &str = "longer windows only add lag and round-off";

/// The fields of one `{ ... }` level, with duplicate and unknown keys reported.
struct Block<'a> {
    fields: Vec<&'a Field>,
    /// Where "missing key" errors point: the block's braces (or, at the top
    /// level, the agent's name).
    place: Span,
    /// Known keys that an unknown key was taken for: not reported missing again.
    suggested: Vec<&'static str>,
}

impl<'a> Block<'a> {
    fn new(fields: &'a [Field], known: &[&'static str], level: &str, place: Span, errors: &mut Errors) -> Self {
        let mut kept: Vec<&Field> = Vec::new();
        let mut suggested = Vec::new();
        for field in fields {
            let key = field.key.to_string();
            if !known.contains(&key.as_str()) {
                match closest(&key, known.iter().copied()) {
                    Some(k) => {
                        errors.push(field.key.span(), format!("unknown key `{key}` in {level}; did you mean `{k}`?"));
                        suggested.push(k);
                    }
                    None => errors.push(
                        field.key.span(),
                        format!("unknown key `{key}` in {level}; known keys: {}", quoted(known)),
                    ),
                }
            } else if let Some(first) = kept.iter().find(|f| f.key == field.key) {
                errors.push(field.key.span(), format!("duplicate key `{key}`: give each key once"));
                errors.push(first.key.span(), format!("`{key}` is first given here"));
            } else {
                kept.push(field);
            }
        }
        Block { fields: kept, place, suggested }
    }

    fn get(&self, key: &str) -> Option<&'a Value> {
        self.fields.iter().find(|f| f.key == key).map(|f| &f.value)
    }

    fn required(&self, key: &str, what: &str, errors: &mut Errors) -> Option<&'a Value> {
        let value = self.get(key);
        if value.is_none() && !self.suggested.contains(&key) {
            errors.push(self.place, format!("missing key `{key}`: {what}"));
        }
        value
    }
}

fn block_fields<'a>(value: &'a Value, errors: &mut Errors) -> Option<&'a [Field]> {
    match value {
        Value::Block { fields, .. } => Some(fields),
        other => {
            errors.push(other, "expected a block `{ key: value, ... }`");
            None
        }
    }
}

/// A noise block; the second value is its `precision` (`None` when it is
/// given but invalid, the error reported), `ideal` when absent.
fn noise(
    top: &Block,
    key: &str,
    keys: &'static [&'static str],
    channels: Option<usize>,
    channel_name: &str,
    errors: &mut Errors,
) -> Option<(NoiseModel, Option<ObservationPrecision>)> {
    let what = "its parameters `{ sigma: [0.05], smoothness: 0.1 }`";
    let value = top.required(key, what, errors)?;
    let fields = block_fields(value, errors)?;
    let block = Block::new(fields, keys, key, value.span(), errors);
    let precision = match block.get("precision") {
        None => Some(ObservationPrecision::Ideal),
        Some(Value::Ident(ident)) if ObservationPrecision::from_name(&ident.to_string()).is_some() => {
            ObservationPrecision::from_name(&ident.to_string())
        }
        Some(other) => {
            errors.push(
                other,
                format!(
                    "unknown {key}.precision: expected `ideal` (S(s²)⁻¹, the precision of the true derivatives) or \
                     `estimator` (the precision of what the finite differences deliver from the noise)"
                ),
            );
            None
        }
    };
    let sigma_value = block.required("sigma", "one standard deviation per channel, e.g. `sigma: [0.05]`", errors);
    let smoothness_value = block.required("smoothness", "the kernel width s, e.g. `smoothness: 0.1`", errors);
    let smoothness = smoothness_value.and_then(|v| positive_number(v, "smoothness", "the smoothness s", errors));
    let sigma = sigma_value.and_then(|v| {
        let list = match v {
            Value::List(list) if list.items.iter().all(|i| matches!(i, ListItem::Number(_))) => list,
            Value::Number(_) => {
                errors.push(v, "write σ as a list with one entry per channel, e.g. `sigma: [0.05]`");
                return None;
            }
            other => {
                errors.push(other, "expected a list of standard deviations, e.g. `sigma: [0.05, 0.1]`");
                return None;
            }
        };
        let mut values = Vec::new();
        for item in &list.items {
            if let ListItem::Number(n) = item {
                let q = exact(n, errors)?;
                if !q.is_positive() {
                    errors.push(n, format!("σ must be positive (it is a standard deviation): got {}", n.text));
                    return None;
                }
                values.push(q);
            }
        }
        if let Some(expected) = channels {
            if values.len() != expected {
                let plural = if expected == 1 { "" } else { "s" };
                errors.push(
                    list.span,
                    format!(
                        "{key}.sigma needs one σ per {channel_name}: expected {expected} value{plural}, found {}",
                        values.len()
                    ),
                );
                return None;
            }
        }
        Some(values)
    });
    Some((NoiseModel { sigma: sigma?, smoothness: smoothness? }, precision))
}

fn check_shapes(
    a: Option<&(Matrix, Span)>,
    b: Option<&(Matrix, Span)>,
    c: Option<&(Matrix, Span)>,
    d: Option<&(Matrix, Span)>,
    errors: &mut Errors,
) {
    let mut n = None;
    if let Some((a, span)) = a {
        if a.rows() != a.cols() {
            errors.push(*span, format!("A must be square (n × n): it is {} × {}", a.rows(), a.cols()));
        } else {
            n = Some(a.rows());
        }
        if a.rows() > MAX_DIMENSION {
            errors.push(*span, dimension_cap("states", a.rows()));
        }
    }
    if let (Some(n), Some((b, span))) = (n, b) {
        if b.rows() != n {
            errors.push(*span, format!("B must have n = {n} rows (one per state of A): it has {}", b.rows()));
        }
    }
    if let Some((b, span)) = b {
        if b.cols() > MAX_DIMENSION {
            errors.push(*span, dimension_cap("inputs", b.cols()));
        }
    }
    if let Some((c, span)) = c {
        if let Some(n) = n {
            if c.cols() != n {
                errors.push(*span, format!("C must have n = {n} columns (one per state of A): it has {}", c.cols()));
            }
        }
        if c.rows() > MAX_DIMENSION {
            errors.push(*span, dimension_cap("outputs", c.rows()));
        }
    }
    if let (Some((d, span)), Some((b, _)), Some((c, _))) = (d, b, c) {
        if d.rows() != c.rows() || d.cols() != b.cols() {
            errors.push(
                *span,
                format!(
                    "D must be q × l = {} × {} (outputs of C × inputs of B): it is {} × {}",
                    c.rows(),
                    b.cols(),
                    d.rows(),
                    d.cols()
                ),
            );
        }
    }
}

fn dimension_cap(what: &str, found: usize) -> String {
    format!(
        "{found} {what} exceed the supported maximum {MAX_DIMENSION}: the unrolled update grows like (n(p+1))² multiply-adds; \
         use the run-time agent for larger models"
    )
}

fn exact_matrix(value: &Value, name: &str, errors: &mut Errors) -> Option<Matrix> {
    let list: &List = match value {
        Value::List(list) => list,
        other => {
            errors.push(other, format!("expected {name} as a matrix of rows, e.g. `{name}: [[-1, 0], [0, -2]]`"));
            return None;
        }
    };
    if list.items.is_empty() {
        errors.push(list.span, format!("{name} is empty: give at least one row, e.g. `[[1]]`"));
        return None;
    }
    let mut rows: Vec<Vec<Rational>> = Vec::new();
    let mut width = None;
    let mut ok = true;
    for (index, item) in list.items.iter().enumerate() {
        let (span, entries) = match item {
            ListItem::Row { span, entries } => (*span, entries),
            ListItem::Number(n) => {
                errors.push(n, format!("{name} must be a list of rows: write `[[{}]]`, not `[{}]`", n.text, n.text));
                return None;
            }
        };
        if entries.is_empty() {
            errors.push(span, format!("row {} of {name} is empty", index + 1));
            ok = false;
            continue;
        }
        match width {
            None => width = Some(entries.len()),
            Some(w) if w != entries.len() => {
                let found = entries.len();
                let noun = if found == 1 { "entry" } else { "entries" };
                errors.push(
                    span,
                    format!(
                        "row {} of {name} has {found} {noun} but row 1 has {w}: rows must have equal length",
                        index + 1
                    ),
                );
                ok = false;
                continue;
            }
            _ => {}
        }
        let row: Option<Vec<Rational>> = entries.iter().map(|n| exact(n, errors)).collect();
        match row {
            Some(row) => rows.push(row),
            None => ok = false,
        }
    }
    ok.then(|| Matrix::from_rows(rows))
}

fn exact(n: &Number, errors: &mut Errors) -> Option<Rational> {
    match parse_rational(&n.text) {
        Ok(q) if !activeinf_exact::to_f64(&q).is_finite() => {
            errors.push(n, format!("{} is beyond the range of f64 (about ±1.8e308)", n.text));
            None
        }
        Ok(q) if !q.is_zero() && activeinf_exact::to_f64(&q) == 0.0 => {
            errors.push(n, format!("{} is too small for f64 (it would round to zero); rescale the model", n.text));
            None
        }
        Ok(q) => Some(q),
        Err(e) => {
            errors.push(n, e);
            None
        }
    }
}

fn number(value: &Value, key: &str, errors: &mut Errors) -> Option<Rational> {
    match value {
        Value::Number(n) => exact(n, errors),
        other => {
            errors.push(other, format!("expected a number for `{key}`, e.g. `{key}: 0.1`"));
            None
        }
    }
}

fn positive_number(value: &Value, key: &str, what: &str, errors: &mut Errors) -> Option<Rational> {
    let q = number(value, key, errors)?;
    if q.is_positive() {
        Some(q)
    } else {
        errors.push(value, format!("{what} must be positive: got {}", text_of(value)));
        None
    }
}

fn small_integer(value: &Value, key: &str, min: usize, max: usize, reason: &str, errors: &mut Errors) -> Option<usize> {
    let q = number(value, key, errors)?;
    if !q.is_integer() || q.is_negative() {
        errors.push(value, format!("`{key}` must be a whole number from {min} to {max}: got {}", text_of(value)));
        return None;
    }
    let v: Option<usize> = q.to_integer().try_into().ok();
    match v {
        Some(v) if v < min => {
            let why = match key {
                "accuracy" => " (the error of the finite differences is O(h^o))",
                "degree" => " (the embedding order: the fitted polynomial must have a derivative of every order)",
                _ => "",
            };
            errors.push(value, format!("`{key}` must be at least {min}{why}: got {v}"));
            None
        }
        Some(v) if v <= max => Some(v),
        _ => {
            errors.push(value, format!("`{key}` {} exceeds the supported maximum {max}: {reason}", text_of(value)));
            None
        }
    }
}

fn text_of(value: &Value) -> String {
    match value {
        Value::Number(n) => n.text.clone(),
        Value::Ident(i) => i.to_string(),
        _ => "a non-number".into(),
    }
}

fn quoted(keys: &[&str]) -> String {
    keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
}

/// The known word closest to `word` (case-insensitive edit distance), if it
/// is close: at most a third of its length away. Also used for the command
/// line's configuration keys and options.
pub fn closest<'a>(word: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = word.to_lowercase();
    let best = known.into_iter().map(|k| (edit_distance(&lower, &k.to_lowercase()), k)).min();
    match best {
        Some((distance, k)) if distance <= 1.max(k.len() / 3) => Some(k),
        _ => None,
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitute = previous[j] + usize::from(ca != *cb);
            current.push(substitute.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_are_close_words_only() {
        assert_eq!(closest("embeding_order", TOP_KEYS.iter().copied()), Some("embedding_order"));
        assert_eq!(closest("sigmas", NOISE_KEYS.iter().copied()), Some("sigma"));
        assert_eq!(closest("zzz", TOP_KEYS.iter().copied()), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
