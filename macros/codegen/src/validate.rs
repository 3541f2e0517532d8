//! [`Spec`] → [`Model`]: known keys and the types of their values here,
//! then the rules of [`activeinf_exact::spec`], each error at the token of
//! the key it concerns. Every problem found is reported.

use std::ops::Deref;

use activeinf_exact::agent_model::{AgentModel, NoiseModel, ObservationPrecision};
use activeinf_exact::observer::{InputPrior, ObserverInput, ObserverModel};
use activeinf_exact::spec::keys::{self, FrontEnd, Roles};
use activeinf_exact::spec::{
    self, check_parts, AgentSpec, ForwardModelKind, InputKind, InputLimits, Integrator, ObserverSpec, OutputRange,
    Role, ScalarType, SpecError, SpecParts, StencilName,
};
use activeinf_exact::stencil::{Embedding, Stencil};
use activeinf_exact::{parse_rational, Matrix, Rational};
use num_traits::{One, Signed};
use proc_macro2::Span;
use quote::ToTokens;
use syn::parse::Parser;
use syn::{Attribute, Ident, Visibility};

use crate::parse::{Field, List, ListItem, Locate, Number, Spec, Value};

pub use activeinf_exact::spec::{closest, UpdateForm, MAX_ACCURACY, MAX_ORDER, MAX_STRIDE, MAX_WINDOW};

/// Largest generalised dimension n(p+1), q(p+1) or l(p+1). The unrolled
/// full-order update has about (n(p+1))² + 2·n(p+1)·q(p+1) multiply-adds and
/// the exact derivation of all warm-up orders grows like (n(p+1))³; beyond
/// 28 the straight-line code is no faster than vectorised matrix kernels and
/// belongs in the run-time agent.
pub const MAX_GENERALISED: usize = 28;
/// Largest number of states, outputs or inputs: the unrolled update has
/// about (n(p+1))² multiply-adds, which past this size belongs in a
/// run-time agent with matrix kernels rather than in straight-line code.
pub const MAX_DIMENSION: usize = 6;

/// A validated model, ready for exact derivation: the specification of the
/// agent and the Rust item it becomes.
pub struct Model {
    /// Attributes for the generated type.
    pub attrs: Vec<Attribute>,
    /// Visibility of the generated type.
    pub vis: Visibility,
    /// Name of the generated type.
    pub name: Ident,
    /// The agent and its plant, checked.
    pub spec: AgentSpec,
    /// Where the invocation is, for errors found later.
    pub span: Span,
    /// Where `scalar` is (the name when not given), for the rounding check.
    pub scalar_span: Span,
    /// The path of the facade crate (`crate: path`), if given.
    pub runtime_path: Option<syn::Path>,
}

/// A validated observer (`role: observer`), ready for exact derivation:
/// the specification of the observer and the Rust item it becomes.
pub struct ObserverInvocation {
    /// Attributes for the generated type.
    pub attrs: Vec<Attribute>,
    /// Visibility of the generated type.
    pub vis: Visibility,
    /// Name of the generated type.
    pub name: Ident,
    /// The observer and its plant, checked.
    pub spec: ObserverSpec,
    /// Where the invocation is, for errors found later.
    pub span: Span,
    /// The path of the facade crate (`crate: path`), if given.
    pub runtime_path: Option<syn::Path>,
}

/// What an invocation defines: a controller (the default) or an observer.
pub enum Invocation {
    /// `role: controller`.
    Controller(Model),
    /// `role: observer`.
    Observer(ObserverInvocation),
}

impl Deref for Model {
    type Target = AgentSpec;

    fn deref(&self) -> &AgentSpec {
        &self.spec
    }
}

/// The keys the macro reads directly in `table` (`""` at the top level),
/// from the one key table.
fn known(table: &str) -> Vec<&'static str> {
    keys::known(FrontEnd::Macro, table)
}

/// Collects errors so that all of them are reported at once.
#[derive(Default)]
pub struct Errors(Option<syn::Error>);

impl Errors {
    /// Adds an error at `place`.
    pub fn push(&mut self, place: impl Locate, message: impl std::fmt::Display) {
        self.push_error(place.error(message.to_string()));
    }

    /// Adds an error made elsewhere.
    pub fn push_error(&mut self, error: syn::Error) {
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

/// Validates a parsed controller invocation; an observer (`role:
/// observer`) is an error here: [`validate_invocation`] takes both.
pub fn validate(spec: Spec) -> syn::Result<Model> {
    match validate_invocation(spec)? {
        Invocation::Controller(model) => Ok(model),
        Invocation::Observer(observer) => Err(syn::Error::new(
            observer.span,
            "this invocation defines an observer (`role: observer`), not a controller",
        )),
    }
}

/// The Rust item an invocation becomes, whatever its role.
struct Item {
    attrs: Vec<Attribute>,
    vis: Visibility,
    name: Ident,
    runtime_path: Option<syn::Path>,
}

/// Validates a parsed invocation of either role.
pub fn validate_invocation(spec: Spec) -> syn::Result<Invocation> {
    let Spec { attrs, vis, name, fields } = spec;
    let mut errors = Errors::default();
    check_attributes(&attrs, &mut errors);
    let top = Block::new(&fields, &known(""), "agent", name.span(), &mut errors);
    let mut places = Places { values: Vec::new(), fallback: name.span() };
    let observer = read_role(&top, &mut errors) == Role::Observer;
    check_role_keys(&top, observer, &mut errors);
    let runtime_path = match top.get("crate") {
        // Re-read from its tokens: syn's paths are not `Clone` without its `clone-impls`.
        Some(Value::Path(path)) => Parser::parse2(syn::Path::parse_mod_style, path.to_token_stream()).ok(),
        Some(other) => {
            errors.push(other, crate::parse::CRATE_EXPECTED);
            None
        }
        None => None,
    };
    let common = read_common(&top, observer, &mut places, &mut errors);
    let span = name.span();
    let item = Item { attrs, vis, name, runtime_path };
    if observer {
        let spec = observer_spec(&top, common, &mut places, &mut errors);
        return match (errors.0, spec) {
            (Some(error), _) => Err(error),
            (None, Some(spec)) => Ok(Invocation::Observer(ObserverInvocation {
                attrs: item.attrs,
                vis: item.vis,
                name: item.name,
                spec,
                span,
                runtime_path: item.runtime_path,
            })),
            (None, None) => Err(syn::Error::new(Span::call_site(), "invalid observer definition")),
        };
    }
    let agent_spec = controller_spec(&top, common, &mut places, &mut errors);
    let scalar_span = top.get("scalar").map_or(span, Value::span);
    match (errors.0, agent_spec) {
        (Some(error), _) => Err(error),
        (None, Some(spec)) => Ok(Invocation::Controller(Model {
            attrs: item.attrs,
            vis: item.vis,
            name: item.name,
            spec,
            span,
            scalar_span,
            runtime_path: item.runtime_path,
        })),
        (None, None) => Err(syn::Error::new(Span::call_site(), "invalid agent definition")),
    }
}

/// Only doc comments may be given on the type.
fn check_attributes(attrs: &[Attribute], errors: &mut Errors) {
    for attr in attrs {
        if !attr.path().is_ident("doc") {
            errors.push(
                attr,
                "only doc comments are allowed on the agent; the generated type derives Debug and Clone itself",
            );
        }
    }
}

/// The role; not given: a controller. An unknown name (reported) is read
/// as the role it was taken for, if any, so that its keys are not reported
/// too.
fn read_role(top: &Block, errors: &mut Errors) -> Role {
    match top.get("role") {
        None => Role::Controller,
        Some(value) => Role::from_name(&text_of(value)).unwrap_or_else(|e| {
            errors.push(value, e);
            spec::closest(&text_of(value), spec::ROLE_NAMES)
                .map_or(Role::Controller, |name| Role::from_name(name).unwrap_or_default())
        }),
    }
}

/// A controller's key that an observer does not read, or the reverse,
/// reported at `place`.
fn misplaced(key: &str, place: Span, observer: bool, errors: &mut Errors) {
    if observer {
        if let Some(e) = spec::not_an_observer_key(key) {
            errors.push(place, e);
        }
    } else if keys::find(key).is_some_and(|k| k.roles == Roles::Observer) {
        errors.push(place, spec::misplaced_observer_key(key, "a controller"));
    }
}

/// The top-level keys of the other role; nested ones are checked where
/// they are read.
fn check_role_keys(top: &Block, observer: bool, errors: &mut Errors) {
    let refused = keys::observer_only(FrontEnd::Macro, "").into_iter();
    let not_for_observer = keys::not_for_observer(FrontEnd::Macro).map(|(key, _)| key);
    for key in refused.chain(not_for_observer.filter(|key| !key.contains('.'))) {
        if let Some(span) = top.key_span(key) {
            misplaced(key, span, observer, errors);
        }
    }
}

/// What both roles read: the plant, the embedding, the sample time and
/// the noises; `None` for a part that is missing or invalid (reported).
struct Common {
    a: Option<Matrix>,
    b: Option<Matrix>,
    c: Option<Matrix>,
    d: Option<Matrix>,
    prior_dynamics: Option<Matrix>,
    order: Option<usize>,
    embedding: Option<(Embedding, bool)>,
    sample_time: Option<Rational>,
    process: Option<NoiseValues>,
    observation: Option<NoiseValues>,
}

fn read_common<'a>(top: &Block<'a>, observer: bool, places: &mut Places<'a>, errors: &mut Errors) -> Common {
    let plant = top.required("plant", "the plant `{ A: [[..]], B: [[..]], C: [[..]] }`", errors);
    let plant = plant
        .and_then(|v| block_fields(v, errors).map(|f| (f, v.span())))
        .map(|(f, place)| Block::new(f, &known("plant"), "plant", place, errors));
    let mut matrix = |key: &str, errors: &mut Errors| -> Option<Matrix> {
        let block = plant.as_ref()?;
        let value = if key == "D" {
            block.get(key)?
        } else {
            let what = format!("the {key} matrix, e.g. `{key}: [[1]]`");
            block.required(key, &what, errors)?
        };
        let path = format!("plant.{key}");
        places.push(&path, value);
        exact_matrix(value, &path, errors)
    };
    let a = matrix("A", errors);
    let b = matrix("B", errors);
    let c = matrix("C", errors);
    let d = match plant.as_ref().and_then(|p| p.key_span("D")) {
        Some(span) if observer => {
            misplaced("plant.D", span, observer, errors);
            None
        }
        _ => matrix("D", errors),
    };
    let prior_dynamics = top.get("prior_dynamics").filter(|_| !observer).and_then(|value| {
        places.push("prior_dynamics", value);
        exact_matrix(value, "prior_dynamics", errors)
    });
    let order = top
        .required("embedding_order", "the embedding order p, e.g. `embedding_order: 3`", errors)
        .and_then(|v| places.read(v, "embedding_order", errors, whole_number));
    let embedding = embedding(top, order, places, errors);
    let sample_time = top
        .required("sample_time", "the sample time h in seconds, e.g. `sample_time: 0.001`", errors)
        .and_then(|v| places.read(v, "sample_time", errors, number));
    let process = noise(top, "process_noise", places, errors);
    let observation = noise(top, "observation_noise", places, errors);
    if observer {
        if let Some(span) = top.get("observation_noise").and_then(precision_key_span) {
            misplaced("observation_noise.precision", span, observer, errors);
        }
    }
    Common { a, b, c, d, prior_dynamics, order, embedding, sample_time, process, observation }
}

/// The value of the keyword key `key`: `default` when not given, `None`
/// when unknown (reported at the value).
fn keyword<'a, T>(
    top: &Block<'a>,
    key: &str,
    default: T,
    from_name: fn(&str) -> Result<T, SpecError>,
    places: &mut Places<'a>,
    errors: &mut Errors,
) -> Option<T> {
    match top.get(key) {
        None => Some(default),
        Some(value) => {
            places.push(key, value);
            from_name(&text_of(value)).map_err(|e| errors.push(value, e)).ok()
        }
    }
}

/// What only a controller reads; `None` for a value that is missing or
/// invalid (reported).
struct ControllerKeys {
    perception_rate: Option<Rational>,
    action_rate: Option<Rational>,
    /// None: not given (the emitter chooses); Some(None): invalid (reported).
    update_form: Option<Option<UpdateForm>>,
    forward_model: Option<ForwardModelKind>,
    integrator: Option<Integrator>,
    /// None: invalid (reported); Some(None): not given.
    input_limits: Option<Option<InputLimits>>,
    scalar: Option<ScalarType>,
    /// None: invalid (reported); Some(None): not given.
    output_range: Option<Option<OutputRange>>,
}

fn controller_keys<'a>(top: &Block<'a>, places: &mut Places<'a>, errors: &mut Errors) -> ControllerKeys {
    let rates = top
        .required("learning_rate", "the default learning rates `{ perception: 0.2, action: 0.1 }`", errors)
        .and_then(|v| block_fields(v, errors).map(|f| (f, v.span())))
        .map(|(f, place)| Block::new(f, &known("learning_rate"), "learning_rate", place, errors));
    let mut rate = |key: &str, errors: &mut Errors| {
        let what = format!("the {key} learning rate, e.g. `{key}: 0.1`");
        let value = rates.as_ref()?.required(key, &what, errors)?;
        places.read(value, &format!("learning_rate.{key}"), errors, number)
    };
    let perception_rate = rate("perception", errors);
    let action_rate = rate("action", errors);
    let update_form = top
        .get("update_form")
        .map(|value| UpdateForm::from_name(&text_of(value)).map_err(|e| errors.push(value, e)).ok());
    let forward_model =
        keyword(top, "forward_model", ForwardModelKind::default(), ForwardModelKind::from_name, places, errors);
    let integrator = keyword(top, "integrator", Integrator::default(), Integrator::from_name, places, errors);
    if let (Some(integrator), Some(Some(form)), Some(value)) = (integrator, update_form, top.get("update_form")) {
        if let Err(e) = spec::check_update_form(integrator, Some(form)) {
            errors.push(value, e);
        }
    }
    let input_limits = input_limits(top, places, errors);
    // Errors about `scalar` itself (an f32 agent without a range) point at the key.
    if let Some(span) = top.key_span("scalar") {
        places.push_span("scalar", span);
    }
    let scalar = keyword(top, "scalar", ScalarType::default(), ScalarType::from_name, places, errors);
    let output_range = output_range(top, places, errors);
    ControllerKeys {
        perception_rate,
        action_rate,
        update_form,
        forward_model,
        integrator,
        input_limits,
        scalar,
        output_range,
    }
}

/// A controller's own keys, then the one checker and the macro's size
/// caps, then the specification if every part is valid.
fn controller_spec<'a>(
    top: &Block<'a>,
    common: Common,
    places: &mut Places<'a>,
    errors: &mut Errors,
) -> Option<AgentSpec> {
    let own = controller_keys(top, places, errors);
    let Common { a, b, c, d, prior_dynamics, order, embedding, sample_time, process, observation } = common;
    check_sizes(a.as_ref(), b.as_ref(), c.as_ref(), order, places, errors);
    let parts = SpecParts {
        a: a.as_ref(),
        b: b.as_ref(),
        c: c.as_ref(),
        d: d.as_ref(),
        forward_model: own.forward_model,
        prior_dynamics: prior_dynamics.as_ref(),
        thesis_prior: top.get("prior_dynamics").is_none(),
        order,
        embedding: embedding.as_ref().map(|(embedding, _)| embedding),
        sample_time: sample_time.as_ref(),
        process_sigma: process.as_ref().and_then(|n| n.sigma.as_deref()),
        process_smoothness: process.as_ref().and_then(|n| n.smoothness.as_ref()),
        observation_sigma: observation.as_ref().and_then(|n| n.sigma.as_deref()),
        observation_smoothness: observation.as_ref().and_then(|n| n.smoothness.as_ref()),
        perception_rate: own.perception_rate.as_ref(),
        action_rate: own.action_rate.as_ref(),
        input_limits: own.input_limits.as_ref().and_then(Option::as_ref),
        // An output range given but unreadable is reported already, not missing.
        scalar: own.scalar.zip(own.integrator).filter(|_| own.output_range.is_some()),
        output_range: own.output_range.as_ref().and_then(Option::as_ref),
    };
    for error in check_parts(&parts) {
        places.report(error, errors);
    }
    let observation = observation?;
    Some(AgentSpec {
        agent: AgentModel {
            a: a?,
            b: b?,
            c: c?,
            d,
            order: order?,
            process: process?.model()?,
            observation_precision: observation.precision?,
            observation: observation.model()?,
            forward_model: own.forward_model?,
            prior_dynamics,
        },
        embedding: embedding.filter(|(_, named)| *named)?.0,
        sample_time: sample_time?,
        perception_rate: own.perception_rate?,
        action_rate: own.action_rate?,
        update_form: match own.update_form {
            Some(form) => Some(form?),
            None => None,
        },
        integrator: own.integrator?,
        input_limits: own.input_limits?,
        scalar: own.scalar?,
        output_range: own.output_range?,
    })
}

/// The observer's own keys (`learning_rate.perception`, `integrator`,
/// `input`, `input_order`, `input_prior`), then the one checker and the
/// macro's own rules for an observer.
fn observer_spec<'a>(
    top: &Block<'a>,
    common: Common,
    places: &mut Places<'a>,
    errors: &mut Errors,
) -> Option<ObserverSpec> {
    let Common { a, b, c, order, embedding, sample_time, process, observation, .. } = common;
    let rate = observer_rate(top, places, errors);
    // Not given: the exact flow, DEM's local linearisation.
    let integrator = match top.get("integrator") {
        None => Some(Integrator::Exponential),
        Some(value) => Integrator::from_name(&text_of(value)).map_err(|e| errors.push(value, e)).ok(),
    };
    let (kind, input_order, prior) = observer_input(top, places, errors);
    check_sizes(a.as_ref(), b.as_ref(), c.as_ref(), order, places, errors);
    let checked = SpecParts {
        a: a.as_ref(),
        b: b.as_ref(),
        c: c.as_ref(),
        order,
        embedding: embedding.as_ref().map(|(embedding, _)| embedding),
        sample_time: sample_time.as_ref(),
        process_sigma: process.as_ref().and_then(|n| n.sigma.as_deref()),
        process_smoothness: process.as_ref().and_then(|n| n.smoothness.as_ref()),
        observation_sigma: observation.as_ref().and_then(|n| n.sigma.as_deref()),
        observation_smoothness: observation.as_ref().and_then(|n| n.smoothness.as_ref()),
        perception_rate: rate.as_ref(),
        ..SpecParts::default()
    };
    for error in check_parts(&checked) {
        places.report(error, errors);
    }
    let input = match kind? {
        InputKind::Known => ObserverInput::Known { order: input_order? },
        InputKind::Unknown => ObserverInput::Unknown { order: input_order?, prior: prior? },
    };
    let inputs = b.as_ref().filter(|b| a.as_ref().is_some_and(|a| a.rows() == b.rows())).map(Matrix::cols);
    for error in spec::check_observer_input(&input, inputs, order) {
        places.report(error, errors);
    }
    observer_rules(&input, order, embedding.as_ref(), b.as_ref(), places, errors);
    Some(ObserverSpec {
        observer: ObserverModel {
            a: a?,
            b: b?,
            c: c?,
            order: order?,
            process: process?.model()?,
            observation: observation?.model()?,
            input,
        },
        embedding: embedding.filter(|(_, named)| *named)?.0,
        sample_time: sample_time?,
        rate: rate?,
        integrator: integrator?,
    })
}

/// An observer's learning rate α; not given: α = 1, DEM's.
fn observer_rate<'a>(top: &Block<'a>, places: &mut Places<'a>, errors: &mut Errors) -> Option<Rational> {
    let Some(value) = top.get("learning_rate") else {
        return Some(Rational::one());
    };
    let fields = block_fields(value, errors)?;
    let block = Block::new(fields, &known("learning_rate"), "learning_rate", value.span(), errors);
    if let Some(e) =
        block.key_span("action").and_then(|span| Some((span, spec::not_an_observer_key("learning_rate.action")?)))
    {
        errors.push(e.0, e.1);
    }
    block
        .required("perception", "the perception learning rate α, e.g. `perception: 1`", errors)
        .and_then(|v| places.read(v, "learning_rate.perception", errors, number))
}

/// An observer's input: its kind, its order and, for an unknown input,
/// its prior; `None` for a part that is missing or invalid (reported).
fn observer_input<'a>(
    top: &Block<'a>,
    places: &mut Places<'a>,
    errors: &mut Errors,
) -> (Option<InputKind>, Option<usize>, Option<InputPrior>) {
    let kind = top
        .required(
            "input",
            "whether the plant's input is measured, `input: known`, or estimated, `input: unknown` with `input_prior`",
            errors,
        )
        .and_then(|value| {
            places.push("input", value);
            InputKind::from_name(&text_of(value)).map_err(|e| errors.push(value, e)).ok()
        });
    let input_order = match top.get("input_order") {
        None => Some(spec::DEFAULT_INPUT_ORDER),
        Some(value) => places.read(value, "input_order", errors, whole_number),
    };
    let prior = match (kind, top.get("input_prior")) {
        (Some(InputKind::Unknown), Some(value)) => input_prior(value, places, errors),
        (Some(InputKind::Unknown), None) => {
            places.report(spec::missing_input_prior(), errors);
            None
        }
        (Some(InputKind::Known), Some(_)) => {
            let span = top.key_span("input_prior").unwrap_or(places.fallback);
            errors.push(span, spec::misplaced_observer_key("input_prior", "an observer with `input: known`"));
            None
        }
        _ => None,
    };
    (kind, input_order, prior)
}

/// The macro's own rules for an observer, beyond the specification's: the
/// generated observer runs on-line, so its output estimator must be causal;
/// and the unrolled update has a size cap (the run-time observer has none).
fn observer_rules(
    input: &ObserverInput,
    order: Option<usize>,
    embedding: Option<&(Embedding, bool)>,
    b: Option<&Matrix>,
    places: &Places,
    errors: &mut Errors,
) {
    if let Some((Embedding::Stencil { stencil: stencil @ (Stencil::Central | Stencil::Forward), .. }, _)) = embedding {
        let delay = if *stencil == Stencil::Central { "half the window" } else { "the whole window" };
        let place = places.find("stencil").unwrap_or(Place::Span(places.fallback));
        errors.push(
            place,
            format!(
                "a generated observer runs on-line, and a `{}` stencil estimates the derivatives of a sample {delay} \
                 in the past, which its dynamics would take for the present; use `stencil: backward` or \
                 `least_squares` (causal), or the run-time observer for off-line smoothing with `central`",
                stencil.name()
            ),
        );
    }
    let (Some(p), d) = (order, input.order()) else { return };
    let place = places.find("input_order").unwrap_or(Place::Span(places.fallback));
    if let (false, Some(b), true) = (input.is_known(), b, p <= MAX_ORDER && d <= MAX_ORDER) {
        let size = b.rows() * (p + 1) + b.cols() * (d + 1);
        if b.rows() * (p + 1) <= MAX_GENERALISED && size > MAX_GENERALISED {
            errors.push(
                place,
                format!(
                    "an observer of {} states at embedding order {p} and {} inputs at input order {d} estimates {size} \
                     generalised values, more than the supported {MAX_GENERALISED}: the unrolled update grows like \
                     their square; lower the orders or use the run-time observer",
                    b.rows(),
                    b.cols()
                ),
            );
        }
    }
}

/// `input_prior: { mean: [..], sigma: [..], smoothness: s? }`: the lists
/// and the smoothness read, their rules the checker's.
fn input_prior<'a>(value: &'a Value, places: &mut Places<'a>, errors: &mut Errors) -> Option<InputPrior> {
    places.push("input_prior", value);
    let fields = block_fields(value, errors)?;
    let block = Block::new(fields, &known("input_prior"), "input_prior", value.span(), errors);
    let mut list = |key: &str, what: &str, errors: &mut Errors| {
        let v = block.required(key, &format!("{what} per input, e.g. `{key}: [0.5]`"), errors)?;
        let messages = (
            format!("write the {what}s as a list with one entry per input, e.g. `{key}: [0.5]`"),
            format!("expected a list of numbers, one {what} per input, e.g. `{key}: [0.5, 0]`"),
        );
        exact_list(v, &format!("input_prior.{key}"), (&messages.0, &messages.1), places, errors)
    };
    let mean = list("mean", "prior mean", errors);
    let sigma = list("sigma", "prior standard deviation", errors);
    let smoothness = block.get("smoothness").and_then(|v| places.read(v, "input_prior.smoothness", errors, number));
    Some(InputPrior { mean: mean?, sigma: sigma?, smoothness })
}

/// Where `precision` is given in a noise block.
fn precision_key_span(value: &Value) -> Option<Span> {
    match value {
        Value::Block { fields, .. } => fields.iter().find(|f| f.key == "precision").map(|f| f.key.span()),
        _ => None,
    }
}

/// The values read for each key path, so that an error of the checker
/// points at the value it is about.
struct Places<'a> {
    values: Vec<(String, Place<'a>)>,
    /// Where errors about keys that were not given point: the agent's name.
    fallback: Span,
}

/// What a key path names: a key's value, or one entry of a list
/// (`process_noise.sigma[1]`).
#[derive(Clone, Copy)]
enum Place<'a> {
    Value(&'a Value),
    Entry(&'a Number),
    Span(Span),
}

impl Locate for Place<'_> {
    fn error(&self, message: String) -> syn::Error {
        match self {
            Place::Value(value) => value.error(message),
            Place::Entry(number) => number.error(message),
            Place::Span(span) => span.error(message),
        }
    }
}

impl<'a> Places<'a> {
    fn push(&mut self, path: &str, value: &'a Value) {
        self.values.push((path.to_string(), Place::Value(value)));
    }

    fn push_span(&mut self, path: &str, span: Span) {
        self.values.push((path.to_string(), Place::Span(span)));
    }

    fn push_entry(&mut self, path: String, number: &'a Number) {
        self.values.push((path, Place::Entry(number)));
    }

    /// Records `value` under `path` and reads it with `read`.
    fn read<T>(
        &mut self,
        value: &'a Value,
        path: &str,
        errors: &mut Errors,
        read: fn(&Value, &str, &mut Errors) -> Option<T>,
    ) -> Option<T> {
        self.push(path, value);
        read(value, path, errors)
    }

    fn find(&self, path: &str) -> Option<Place<'a>> {
        self.values.iter().find(|(p, _)| p == path).map(|(_, v)| *v)
    }

    /// Pushes `error` at the value of its key (or at the list entry it
    /// names, when that was recorded). A least-squares degree that is not
    /// given is the embedding order, so an error about it points there.
    fn report(&self, error: SpecError, errors: &mut Errors) {
        let key = error.key.as_str();
        let value = self
            .find(key)
            .or_else(|| self.find(error.key.list()))
            .or_else(|| (key == "degree").then(|| self.find("embedding_order")).flatten());
        match value {
            Some(value) => errors.push(value, error),
            None => errors.push(self.fallback, error),
        }
    }
}

/// `stencil`, `accuracy`, `stride`, `window` and `degree` → an [`Embedding`],
/// and whether its stencil name is known. Every key is read even when the
/// name is wrong (the embedding is then read as a backward stencil's, for
/// the checker), so that all problems are reported together; their ranges
/// are the checker's.
fn embedding<'a>(
    top: &Block<'a>,
    order: Option<usize>,
    places: &mut Places<'a>,
    errors: &mut Errors,
) -> Option<(Embedding, bool)> {
    // None: an unknown name (reported); its keys are read as a stencil's.
    let stencil: Option<StencilName> = match top.get("stencil") {
        Some(value @ Value::Ident(ident)) => {
            places.push("stencil", value);
            spec::stencil_from_name(&ident.to_string()).map_err(|e| errors.push(ident.span(), e)).ok()
        }
        Some(other) => {
            errors.push(other, "expected a stencil name: `backward`, `central`, `forward` or `least_squares`");
            None
        }
        None => Some(StencilName::Differences(Stencil::Backward)),
    };
    let misplaced = |keys: &[&str], why: &str, errors: &mut Errors| {
        for key in keys {
            if let Some(field) = top.fields.iter().find(|f| f.key == key) {
                errors.push(field.key.span(), format!("`{key}` {why}"));
            }
        }
    };
    let mut optional = |key: &str, default: Option<usize>, errors: &mut Errors| match top.get(key) {
        Some(value) => places.read(value, key, errors, whole_number),
        None => default,
    };
    if stencil == Some(StencilName::LeastSquares) {
        misplaced(&["accuracy", "stride"], "applies to finite-difference stencils, not to `least_squares`", errors);
        if top.get("window").is_none() {
            top.required("window", "the number of samples the least-squares fit uses, e.g. `window: 50`", errors);
        }
        let window = optional("window", None, errors);
        let degree = optional("degree", order, errors);
        return Some((Embedding::LeastSquares { degree: degree?, window: window? }, true));
    }
    misplaced(&["window", "degree"], "applies to `stencil: least_squares` only", errors);
    let accuracy = optional("accuracy", Some(1), errors);
    let stride = optional("stride", Some(1), errors);
    let (stencil, named) = match stencil {
        Some(StencilName::Differences(stencil)) => (stencil, true),
        _ => (Stencil::Backward, false),
    };
    Some((Embedding::Stencil { stencil, accuracy: accuracy?, stride: stride? }, named))
}

/// The caps on the size of the unrolled code: the macro's own, beyond the
/// specification's rules (the run-time agent has none of them).
fn check_sizes(
    a: Option<&Matrix>,
    b: Option<&Matrix>,
    c: Option<&Matrix>,
    order: Option<usize>,
    places: &Places,
    errors: &mut Errors,
) {
    let sizes = [
        ("states", "plant.A", a.map(Matrix::rows)),
        ("inputs", "plant.B", b.map(Matrix::cols)),
        ("outputs", "plant.C", c.map(Matrix::rows)),
    ];
    for (what, key, count) in sizes {
        let (Some(count), Some(value)) = (count, places.find(key)) else { continue };
        if count > MAX_DIMENSION {
            errors.push(
                value,
                format!(
                    "{count} {what} exceed the supported maximum {MAX_DIMENSION}: the unrolled update grows like \
                     (n(p+1))² multiply-adds; use the run-time agent for larger models"
                ),
            );
            continue;
        }
        // Orders beyond the cap are the checker's to report.
        let Some(p) = order.filter(|&p| p <= MAX_ORDER) else { continue };
        if count * (p + 1) > MAX_GENERALISED {
            let order_value = places.find("embedding_order").expect("the order was read");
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

    /// The span of `key` where it is given.
    fn key_span(&self, key: &str) -> Option<Span> {
        self.fields.iter().find(|f| f.key == key).map(|f| f.key.span())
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

/// What a noise block holds; `None` for a value that is missing or
/// invalid (reported).
struct NoiseValues {
    sigma: Option<Vec<Rational>>,
    smoothness: Option<Rational>,
    /// `ideal` when not given.
    precision: Option<ObservationPrecision>,
}

impl NoiseValues {
    fn model(self) -> Option<NoiseModel> {
        Some(NoiseModel { sigma: self.sigma?, smoothness: self.smoothness? })
    }
}

/// A noise block under `key`, its values recorded in `places`.
fn noise<'a>(top: &Block<'a>, key: &str, places: &mut Places<'a>, errors: &mut Errors) -> Option<NoiseValues> {
    let what = "its parameters `{ sigma: [0.05], smoothness: 0.1 }`";
    let value = top.required(key, what, errors)?;
    let fields = block_fields(value, errors)?;
    let block = Block::new(fields, &known(key), key, value.span(), errors);
    let precision = match block.get("precision") {
        None => Some(ObservationPrecision::Ideal),
        Some(value) => spec::precision_from_name(&format!("{key}.precision"), &text_of(value))
            .map_err(|e| errors.push(value, e))
            .ok(),
    };
    let sigma_key = format!("{key}.sigma");
    let sigma =
        block.required("sigma", "one standard deviation per channel, e.g. `sigma: [0.05]`", errors).and_then(|v| {
            let messages = (
                "write σ as a list with one entry per channel, e.g. `sigma: [0.05]`",
                "expected a list of standard deviations, e.g. `sigma: [0.05, 0.1]`",
            );
            exact_list(v, &sigma_key, messages, places, errors)
        });
    let smoothness = block
        .required("smoothness", "the kernel width s, e.g. `smoothness: 0.1`", errors)
        .and_then(|v| places.read(v, &format!("{key}.smoothness"), errors, number));
    Some(NoiseValues { sigma, smoothness, precision })
}

/// A list of exact numbers under `key`, the list and each entry
/// (`key[i]`) recorded in `places`; `messages` say what to write instead of
/// a bare number and of anything else.
fn exact_list<'a>(
    value: &'a Value,
    key: &str,
    messages: (&str, &str),
    places: &mut Places<'a>,
    errors: &mut Errors,
) -> Option<Vec<Rational>> {
    places.push(key, value);
    match value {
        Value::List(list) if list.items.iter().all(|i| matches!(i, ListItem::Number(_))) => {
            let numbers = list.items.iter().filter_map(|item| match item {
                ListItem::Number(n) => Some(n),
                ListItem::Row { .. } => None,
            });
            let mut values = Vec::new();
            for (i, n) in numbers.enumerate() {
                places.push_entry(format!("{key}[{i}]"), n);
                values.push(exact(n, key, errors));
            }
            values.into_iter().collect::<Option<Vec<_>>>()
        }
        Value::Number(_) => {
            errors.push(value, messages.0);
            None
        }
        other => {
            errors.push(other, messages.1);
            None
        }
    }
}

/// `input_limits: { min: [..], max: [..] }`, if given: both lists read,
/// their rules the checker's.
fn input_limits<'a>(top: &Block<'a>, places: &mut Places<'a>, errors: &mut Errors) -> Option<Option<InputLimits>> {
    let Some([min, max]) = bounds(top, "input_limits", ["limit", "input", "-2.5", "2.5"], places, errors) else {
        return if top.get("input_limits").is_some() { None } else { Some(None) };
    };
    Some(Some(InputLimits { min, max }))
}

/// `output_range: { min: [..], max: [..] }`, if given, as [`input_limits`].
fn output_range<'a>(top: &Block<'a>, places: &mut Places<'a>, errors: &mut Errors) -> Option<Option<OutputRange>> {
    let Some(bounds) = bounds(top, "output_range", ["bound", "output", "-0.5", "3"], places, errors) else {
        return if top.get("output_range").is_some() { None } else { Some(None) };
    };
    let [min, max] = bounds;
    Some(Some(OutputRange { min, max }))
}

/// The `min` and `max` lists of the block under `key`, if given and
/// readable; `words` name a bound and a channel and give an example of each.
fn bounds<'a>(
    top: &Block<'a>,
    key: &str,
    [noun, channel, low, high]: [&str; 4],
    places: &mut Places<'a>,
    errors: &mut Errors,
) -> Option<[Vec<Rational>; 2]> {
    let value = top.get(key)?;
    let fields = block_fields(value, errors)?;
    let block = Block::new(fields, &known(key), key, value.span(), errors);
    let mut side = |side: &str, errors: &mut Errors| {
        let (bound, example) = if side == "min" { ("lower", low) } else { ("upper", high) };
        let what = format!("one {bound} {noun} per {channel}, e.g. `{side}: [{example}]`");
        let v = block.required(side, &what, errors)?;
        let messages = (
            format!("write the {noun}s as a list with one entry per {channel}, e.g. `{side}: [{example}]`"),
            format!("expected a list of numbers, one per {channel}, e.g. `{side}: [{example}, {example}]`"),
        );
        exact_list(v, &format!("{key}.{side}"), (&messages.0, &messages.1), places, errors)
    };
    let min = side("min", errors);
    let max = side("max", errors);
    Some([min?, max?])
}

/// The matrix under key `path` (`plant.A`): rows of exact numbers, checked
/// by [`spec::check_rows`].
fn exact_matrix(value: &Value, path: &str, errors: &mut Errors) -> Option<Matrix> {
    let name = path.trim_start_matches("plant.");
    let list: &List = match value {
        Value::List(list) => list,
        other => {
            errors.push(other, format!("expected {name} as a matrix of rows, e.g. `{name}: [[-1, 0], [0, -2]]`"));
            return None;
        }
    };
    let mut rows: Vec<(Span, &[Number])> = Vec::new();
    for (index, item) in list.items.iter().enumerate() {
        match item {
            ListItem::Row { span, entries } => rows.push((*span, entries)),
            ListItem::Number(n) => {
                errors.push(n, spec::MatrixError::NotARow { row: index + 1 });
                return None;
            }
        }
    }
    if let Err(e) = spec::check_rows(rows.iter().map(|(_, entries)| entries.len())) {
        let place = e.row().map_or(list.span, |row| rows[row - 1].0);
        errors.push(place, e);
        return None;
    }
    let exact_rows: Option<Vec<Vec<Rational>>> =
        rows.iter().map(|(_, entries)| entries.iter().map(|n| exact(n, path, errors)).collect()).collect();
    exact_rows.map(Matrix::from_rows)
}

/// A number under key `path`, exactly, that a 64-bit float can hold.
fn exact(n: &Number, path: &str, errors: &mut Errors) -> Option<Rational> {
    if let Some(problem) = &n.problem {
        errors.push_error(problem.clone());
        return None;
    }
    let q = parse_rational(&n.text).map_err(|e| errors.push(n, e)).ok()?;
    spec::check_f64(path, &q).map_err(|e| errors.push(n, e)).ok()?;
    Some(q)
}

fn number(value: &Value, path: &str, errors: &mut Errors) -> Option<Rational> {
    match value {
        Value::Number(n) => exact(n, path, errors),
        other => {
            let key = path.rsplit('.').next().unwrap_or(path);
            errors.push(other, format!("expected a number for `{key}`, e.g. `{key}: 0.1`"));
            None
        }
    }
}

/// A whole number ≥ 0; its range is the checker's.
fn whole_number(value: &Value, key: &str, errors: &mut Errors) -> Option<usize> {
    let q = number(value, key, errors)?;
    if !q.is_integer() || q.is_negative() {
        errors.push(value, format!("`{key}` must be a whole number ≥ 0: got {}", text_of(value)));
        return None;
    }
    let whole: Option<usize> = q.to_integer().try_into().ok();
    if whole.is_none() {
        errors.push(value, format!("`{key}` {} is too large", text_of(value)));
    }
    whole
}

fn text_of(value: &Value) -> String {
    match value {
        Value::Number(n) => n.text.clone(),
        Value::Ident(i) => i.to_string(),
        Value::Path(path) => path.to_token_stream().to_string(),
        _ => "a non-number".into(),
    }
}

fn quoted(keys: &[&str]) -> String {
    keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_are_close_words_only() {
        assert_eq!(closest("embeding_order", known("")), Some("embedding_order"));
        assert_eq!(closest("sigmas", known("process_noise")), Some("sigma"));
        assert_eq!(closest("zzz", known("")), None);
    }
}
