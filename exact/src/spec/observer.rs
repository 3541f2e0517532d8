//! [`ObserverSpec`]: an observer and the data it reads, exactly; the rules
//! of its input and of the keys only one role reads.

use alloc::format;
use alloc::vec::Vec;

use super::check::{check_f64, check_parts, check_smoothness, positive_sigma, SpecParts, MAX_ORDER, ORDER_CAP_REASON};
use super::error::SpecError;
use super::keys;
use super::options::Integrator;
use super::text::count;
use crate::observer::{ObserverInput, ObserverModel};
use crate::stencil::Embedding;
use crate::Rational;

/// The embedding order d of an observer's input when `input_order` is not
/// given: the input as it is, without derivatives. Its finite differences
/// amplify whatever noise the recorded input carries (an action recorded
/// from a feedback loop carries the loop's noise), so higher orders are a
/// choice for a smooth input, such as the ACC 2020 benchmark's (d = 2).
pub const DEFAULT_INPUT_ORDER: usize = 0;

/// An observer and the data it reads, exactly: everything the macro input
/// (`role: observer`) and an observer configuration describe.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObserverSpec {
    /// Plant A, B, C, embedding order p, the noises and the input.
    pub observer: ObserverModel,
    /// How ỹ (and a known ũ) are estimated from the samples; `central` is
    /// the off-line smoother, `backward` the on-line (causal) observer.
    pub embedding: Embedding,
    /// Sample time h in seconds.
    pub sample_time: Rational,
    /// The learning rate α of the gradient descent.
    pub rate: Rational,
    /// How the update is integrated over a sample (the exponential, DEM's
    /// local linearisation, is the observers' default).
    pub integrator: Integrator,
}

impl ObserverSpec {
    /// Every problem of the specification, in key order; empty if it is
    /// valid.
    pub fn check(&self) -> Vec<SpecError> {
        let o = &self.observer;
        let parts = SpecParts {
            a: Some(&o.a),
            b: Some(&o.b),
            c: Some(&o.c),
            order: Some(o.order),
            embedding: Some(&self.embedding),
            sample_time: Some(&self.sample_time),
            process_sigma: Some(&o.process.sigma),
            process_smoothness: Some(&o.process.smoothness),
            observation_sigma: Some(&o.observation.sigma),
            observation_smoothness: Some(&o.observation.smoothness),
            perception_rate: Some(&self.rate),
            ..SpecParts::default()
        };
        let mut errors = check_parts(&parts);
        let inputs = (o.b.rows() == o.a.rows()).then(|| o.b.cols());
        errors.extend(check_observer_input(&o.input, inputs, Some(o.order)));
        errors
    }
}

/// The input of an observer: its order d (`input_order`) at most
/// [`MAX_ORDER`], for a known input at most the embedding order p
/// (`order`, when known: the orders of ũ above p do not enter the prior
/// B̃Pũ), and for an unknown input a prior with one mean and one positive σ
/// per input (`inputs`, the columns of B, when known) and a positive
/// smoothness if given. Errors name the entry: `input_prior.sigma[0]`.
pub fn check_observer_input(input: &ObserverInput, inputs: Option<usize>, order: Option<usize>) -> Vec<SpecError> {
    let mut errors = Vec::new();
    let d = input.order();
    if d > MAX_ORDER {
        errors.push(SpecError::new(
            "input_order",
            format!("input order {d} exceeds the supported maximum {MAX_ORDER}: {ORDER_CAP_REASON}"),
            format!("an order from 0 to {MAX_ORDER}"),
        ));
    } else if let Some(p) = order.filter(|&p| input.is_known() && d > p) {
        errors.push(SpecError::new(
            "input_order",
            format!(
                "input order {d} exceeds the embedding order {p}: the orders of ũ above p do not enter the prior \
                 B̃Pũ, they would only lengthen the input window"
            ),
            format!("an input order from 0 to {p}"),
        ));
    }
    let ObserverInput::Unknown { prior, .. } = input else {
        return errors;
    };
    for (side, values) in [("mean", &prior.mean), ("sigma", &prior.sigma)] {
        let key = format!("input_prior.{side}");
        if let Some(l) = inputs.filter(|&l| l != values.len()) {
            errors.push(SpecError::new(
                key,
                format!("{} for {} of B", count(values.len(), "value", "values"), count(l, "input", "inputs")),
                format!("one prior {} per input (a column of plant.B)", if side == "mean" { "mean" } else { "σ" }),
            ));
            continue;
        }
        for (i, value) in values.iter().enumerate() {
            let entry = format!("{key}[{i}]");
            if side == "sigma" {
                errors.extend(positive_sigma(&entry, value).err());
            }
            errors.extend(check_f64(&entry, value).err());
        }
    }
    if let Some(s) = &prior.smoothness {
        errors.extend(check_smoothness("input_prior.smoothness", s).err());
    }
    errors
}

/// The error for a key that only an observer with an unknown input reads
/// (`input_prior`), or only an observer reads (`input`, `input_order`),
/// given where it does not apply; `context` says what was given instead.
pub fn misplaced_observer_key(key: &str, context: &str) -> SpecError {
    let expected = match key {
        "input_prior" => "`input_prior` only with `role: observer` and `input: unknown`",
        _ => "this key only with `role: observer`",
    };
    SpecError::new(key, format!("`{key}` does not apply to {context}"), expected)
}

/// The error for a controller's key given to an observer (`role:
/// observer`), or `None` if an observer reads `key`.
pub fn not_an_observer_key(key: &str) -> Option<SpecError> {
    not_an_observer_key_named(key, key)
}

/// [`not_an_observer_key`] for a front end that spells the key `name`
/// (a configuration's `observation_noise.agent_precision` is the
/// specification's `observation_noise.precision`).
pub fn not_an_observer_key_named(key: &str, name: &str) -> Option<SpecError> {
    let why = keys::find(key)?.not_for_observer().filter(|why| !why.is_empty())?;
    Some(SpecError::new(
        name,
        format!("`{name}` does not apply to an observer: {why}"),
        "the key removed (only a controller reads it)",
    ))
}

/// The error for an unknown-input observer without `input_prior`.
pub fn missing_input_prior() -> SpecError {
    SpecError::new(
        "input_prior",
        "an observer with `input: unknown` needs a prior on its input",
        "`input_prior: { mean: [..], sigma: [..] }`, one prior mean and one σ per input (a wide σ, e.g. e⁴ ≈ \
         54.6, lets the data decide)",
    )
}
