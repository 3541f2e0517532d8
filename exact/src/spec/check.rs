//! The rules of a specification, one function per key or group of keys,
//! and the one checker [`check_parts`] that applies every rule whose parts
//! are given.

use alloc::format;
use alloc::vec::Vec;

use num_traits::{Signed, Zero};

use super::error::SpecError;
use super::options::{ForwardModelKind, Integrator, ScalarType, UpdateForm};
use super::ranges::{InputLimits, OutputRange};
use super::text::{count, shown};
use crate::agent_model::{AgentModel, ObservationPrecision};
use crate::stencil::Embedding;
use crate::{to_f64, Matrix, Rational};

/// Largest supported embedding order. Beyond it the entries of S(s²) grow
/// like (2p−1)!!/(2s²)^p (`covariance::autocorrelation_derivative`) and the
/// finite-difference gains like 2^p/h^p, so an f64 agent has no accuracy
/// left; the exact algebra also grows like p³.
pub const MAX_ORDER: usize = 12;
/// Largest accuracy order: windows beyond p + 8 samples only add lag and
/// round-off (thesis §4.2.1).
pub const MAX_ACCURACY: usize = 8;
/// Largest stride between stencil samples.
pub const MAX_STRIDE: usize = 64;
/// Largest least-squares window: every generalised output reads every
/// window sample.
pub const MAX_WINDOW: usize = 512;

/// Why the embedding order is capped, for messages about it.
pub const ORDER_CAP_REASON: &str = "beyond it the entries of S(s²) grow like (2p−1)!!/(2s²)^p and finite-difference \
                                    gains like 2^p/h^p, leaving an f64 agent no accuracy";

/// `update_form` chooses between two forms of the forward-Euler step; the
/// exponential update has one form, so the two keys exclude each other.
pub fn check_update_form(integrator: Integrator, form: Option<UpdateForm>) -> Result<(), SpecError> {
    match (integrator, form) {
        (Integrator::Exponential, Some(form)) => Err(SpecError::new(
            "update_form",
            format!(
                "`update_form: {}` is a form of the forward-Euler step, but `integrator: exponential` is given",
                form.name()
            ),
            "either `integrator: exponential` without `update_form` (its update is the gradients from the sparse \
             factors and one product with the flow matrix Ψ) or `update_form` with `integrator: euler`",
        )),
        _ => Ok(()),
    }
}

/// The output range is one `min` and one `max` per output (`outputs`, the
/// rows of C, when known), each a 64-bit float, with `min < max` per entry.
/// Errors name the entry: `output_range.max[0]`.
pub fn check_output_range(range: &OutputRange, outputs: Option<usize>) -> Vec<SpecError> {
    check_bounds(
        "output_range",
        [&range.min, &range.max],
        outputs,
        ["bound", "output", "outputs", "C", "a row of plant.C"],
    )
}

/// A single-precision agent needs the range of its outputs, and runs the
/// forward-Euler update (the exact flow's run-time part is f64 only).
pub fn check_scalar(scalar: ScalarType, range: Option<&OutputRange>, integrator: Integrator) -> Vec<SpecError> {
    let mut errors = Vec::new();
    if scalar != ScalarType::F32 {
        return errors;
    }
    if range.is_none() {
        errors.push(SpecError::new(
            "scalar",
            "`scalar: f32` needs the range of every output, to bound the f32 rounding of ỹ",
            "`output_range: { min: [..], max: [..] }` with one entry per output (a row of plant.C): the values \
             the outputs can take",
        ));
    }
    if integrator == Integrator::Exponential {
        errors.push(SpecError::new(
            "integrator",
            "`scalar: f32` runs the forward-Euler update only",
            "`integrator: euler` (the default) with `scalar: f32`, or `scalar: f64` for the exact flow",
        ));
    }
    errors
}

/// The input limits are one `min` and one `max` per input (`inputs`, the
/// columns of B, when known), each a 64-bit float, with `min < max` per
/// entry. Errors name the entry: `input_limits.min[1]`.
pub fn check_input_limits(limits: &InputLimits, inputs: Option<usize>) -> Vec<SpecError> {
    check_bounds(
        "input_limits",
        [&limits.min, &limits.max],
        inputs,
        ["limit", "input", "inputs", "B", "a column of plant.B"],
    )
}

/// Lower and upper bounds under `key`, one per channel (`channels` of
/// them when known), each a 64-bit float, each lower below its upper.
/// `words` are what a bound is called, what a channel is called (singular
/// and plural), the matrix that has one per channel and where in it.
fn check_bounds(
    key: &str,
    [min, max]: [&[Rational]; 2],
    channels: Option<usize>,
    [noun, one, many, matrix, origin]: [&str; 5],
) -> Vec<SpecError> {
    let mut errors = Vec::new();
    for (side, bound, values) in [("min", "lower", min), ("max", "upper", max)] {
        let side_key = format!("{key}.{side}");
        if let Some(l) = channels.filter(|&l| l != values.len()) {
            errors.push(SpecError::new(
                side_key,
                format!(
                    "{} for {} of {matrix}",
                    count(values.len(), &format!("{bound} {noun}"), &format!("{bound} {noun}s")),
                    count(l, one, many)
                ),
                format!("one {bound} {noun} per {one} ({origin})"),
            ));
            continue;
        }
        errors.extend(values.iter().enumerate().filter_map(|(i, v)| check_f64(&format!("{side_key}[{i}]"), v).err()));
    }
    if !errors.is_empty() {
        return errors;
    }
    for (i, (lo, hi)) in min.iter().zip(max).enumerate() {
        if lo >= hi {
            errors.push(SpecError::new(
                format!("{key}.max[{i}]"),
                format!("the upper {noun} {} of {one} {i} is not above its lower {noun} {}", shown(hi), shown(lo)),
                format!("min < max for every {one}"),
            ));
        }
    }
    errors
}

/// The steady-state input of a set point, exactly: the least-squares
/// solution `u_ss = −(BᵀB)⁻¹ Bᵀ A x_ref` of `0 = A x_ref + B u_ss`, and
/// whether it solves the equation exactly (the set point is an
/// equilibrium). `None` when BᵀB is singular (inputs that act alike, no
/// unique u_ss).
pub fn steady_state_input(a: &Matrix, b: &Matrix, set_point: &[Rational]) -> Option<(Vec<Rational>, bool)> {
    let bt = b.transpose();
    let gram_inverse = bt.mul(b).inverse().ok()?;
    let drift = a.mul_vec(set_point);
    let u: Vec<Rational> = gram_inverse.mul_vec(&bt.mul_vec(&drift)).into_iter().map(|v| -v).collect();
    let residual = b.mul_vec(&u);
    let exact = residual.iter().zip(&drift).all(|(bu, ax)| (bu + ax).is_zero());
    Some((u, exact))
}

/// The parts of an [`AgentSpec`](super::AgentSpec) a reader could make sense of: `None` for
/// a part that is missing, or whose problem the reader has reported
/// already. [`check_parts`] checks every rule whose parts are all there.
#[derive(Debug, Clone, Copy, Default)]
pub struct SpecParts<'a> {
    /// Plant A.
    pub a: Option<&'a Matrix>,
    /// Plant B.
    pub b: Option<&'a Matrix>,
    /// Plant C.
    pub c: Option<&'a Matrix>,
    /// Plant D, if given.
    pub d: Option<&'a Matrix>,
    /// The forward model (a steady-state one needs an invertible A).
    pub forward_model: Option<ForwardModelKind>,
    /// The prior's own dynamics matrix, if given (n × n, Hurwitz).
    pub prior_dynamics: Option<&'a Matrix>,
    /// Whether the agent runs the thesis's prior, `prior_dynamics` not
    /// given (a plant with an integrator needs its own). `false` when
    /// unknown.
    pub thesis_prior: bool,
    /// Embedding order p.
    pub order: Option<usize>,
    /// The embedding (its least-squares degree depends on p).
    pub embedding: Option<&'a Embedding>,
    /// Sample time h.
    pub sample_time: Option<&'a Rational>,
    /// σ per state of the process noise.
    pub process_sigma: Option<&'a [Rational]>,
    /// Smoothness of the process noise.
    pub process_smoothness: Option<&'a Rational>,
    /// σ per output of the observation noise.
    pub observation_sigma: Option<&'a [Rational]>,
    /// Smoothness of the observation noise.
    pub observation_smoothness: Option<&'a Rational>,
    /// α_μ.
    pub perception_rate: Option<&'a Rational>,
    /// α_u.
    pub action_rate: Option<&'a Rational>,
    /// Bounds on the applied action, if given.
    pub input_limits: Option<&'a InputLimits>,
    /// The scalar type, with the integrator it runs (f32 needs an output
    /// range and forward Euler).
    pub scalar: Option<(ScalarType, Integrator)>,
    /// The range of the outputs, if given.
    pub output_range: Option<&'a OutputRange>,
}

impl<'a> SpecParts<'a> {
    /// Everything but the learning rates.
    pub fn of_agent(agent: &'a AgentModel, embedding: &'a Embedding, sample_time: &'a Rational) -> Self {
        SpecParts {
            a: Some(&agent.a),
            b: Some(&agent.b),
            c: Some(&agent.c),
            d: agent.d.as_ref(),
            forward_model: Some(agent.forward_model),
            prior_dynamics: agent.prior_dynamics.as_ref(),
            thesis_prior: agent.prior_dynamics.is_none(),
            order: Some(agent.order),
            embedding: Some(embedding),
            sample_time: Some(sample_time),
            process_sigma: Some(&agent.process.sigma),
            process_smoothness: Some(&agent.process.smoothness),
            observation_sigma: Some(&agent.observation.sigma),
            observation_smoothness: Some(&agent.observation.smoothness),
            perception_rate: None,
            action_rate: None,
            input_limits: None,
            scalar: None,
            output_range: None,
        }
    }
}

/// The one checker: every rule of a specification whose parts are given,
/// in key order.
pub fn check_parts(parts: &SpecParts) -> Vec<SpecError> {
    let shape = |m: &Matrix| (m.rows(), m.cols());
    let mut errors = Vec::new();
    if let (Some(a), Some(b), Some(c)) = (parts.a, parts.b, parts.c) {
        errors.extend(check_plant_shapes(shape(a), shape(b), shape(c), parts.d.map(shape)));
    } else if let Some(a) = parts.a.filter(|a| a.rows() != a.cols()) {
        // Without B or C only A's own shape can be checked.
        errors.extend(check_plant_shapes(shape(a), (a.rows(), 0), (0, a.rows()), None));
    }
    if let (Some(a), Some(kind)) = (parts.a.filter(|a| a.rows() == a.cols()), parts.forward_model) {
        errors.extend(check_forward_model(a, kind).err());
        if parts.thesis_prior {
            errors.extend(check_thesis_prior(a, kind).err());
        }
    }
    if let Some(prior) = parts.prior_dynamics {
        let states = parts.a.filter(|a| a.rows() == a.cols()).map(Matrix::rows);
        errors.extend(check_prior_dynamics(prior, states).err());
    }
    if let Some(p) = parts.order {
        errors.extend(check_order(p).err());
        if let Some(embedding) = parts.embedding {
            errors.extend(check_embedding(embedding, p));
        }
    }
    if let Some(h) = parts.sample_time {
        errors.extend(check_sample_time(h).err());
    }
    let noises = [
        ("process_noise", parts.process_sigma, parts.process_smoothness, parts.a.map(Matrix::rows)),
        ("observation_noise", parts.observation_sigma, parts.observation_smoothness, parts.c.map(Matrix::rows)),
    ];
    for (table, sigma, smoothness, channels) in noises {
        if let Some(sigma) = sigma {
            errors.extend(check_sigma(table, sigma, channels).err());
        }
        if let Some(s) = smoothness {
            errors.extend(check_smoothness(&format!("{table}.smoothness"), s).err());
        }
    }
    for (which, rate) in [("perception", parts.perception_rate), ("action", parts.action_rate)] {
        if let Some(rate) = rate {
            errors.extend(check_rate(which, rate).err());
        }
    }
    if let Some(limits) = parts.input_limits {
        errors.extend(check_input_limits(limits, parts.b.map(Matrix::cols)));
    }
    if let Some(range) = parts.output_range {
        errors.extend(check_output_range(range, parts.c.map(Matrix::rows)));
    }
    if let Some((scalar, integrator)) = parts.scalar {
        errors.extend(check_scalar(scalar, parts.output_range, integrator));
    }
    errors
}

/// Rows and columns of a matrix.
pub type Shape = (usize, usize);

/// The shapes of A (n × n), B (n × l), C (q × n) and D (q × l). When A is
/// not square, B and C are not compared with it.
pub fn check_plant_shapes(a: Shape, b: Shape, c: Shape, d: Option<Shape>) -> Vec<SpecError> {
    let mut errors = Vec::new();
    let states = |n: usize| format!("{n} {}", if n == 1 { "state" } else { "states" });
    if a.0 == 0 {
        errors.push(SpecError::new("plant.A", "A has no rows", "n × n with at least one state"));
    } else if a.0 != a.1 {
        errors.push(SpecError::new(
            "plant.A",
            format!("A is {} × {}, not square", a.0, a.1),
            "n × n, one row and one column per state",
        ));
    } else {
        let n = a.0;
        if b.0 != n {
            errors.push(SpecError::new(
                "plant.B",
                format!("B has {} but A has {}", count(b.0, "row", "rows"), states(n)),
                format!("{}, one per state", count(n, "row", "rows")),
            ));
        }
        if c.1 != n {
            errors.push(SpecError::new(
                "plant.C",
                format!("C has {} but A has {}", count(c.1, "column", "columns"), states(n)),
                format!("{}, one per state", count(n, "column", "columns")),
            ));
        }
    }
    if let Some(d) = d {
        let (q, l) = (c.0, b.1);
        if d != (q, l) {
            errors.push(SpecError::new(
                "plant.D",
                format!("D is {} × {}", d.0, d.1),
                format!("q × l = {q} × {l}, one row per output of C and one column per input of B"),
            ));
        }
    }
    errors
}

/// A forward model of this kind exists for `a`: the steady-state one needs
/// `A⁻¹`, the Markov one any A.
pub fn check_forward_model(a: &Matrix, kind: ForwardModelKind) -> Result<(), SpecError> {
    match kind {
        ForwardModelKind::SteadyState if a.inverse().is_err() => Err(SpecError::new(
            "plant.A",
            "A is singular: the steady-state forward model (eq. 5.7) needs A⁻¹",
            "an invertible A, or `forward_model: markov` (`forward_model = \"markov\"` in a configuration file, \
             `--forward-model markov` on the command line): the Markov forward model needs no A⁻¹",
        )),
        _ => Ok(()),
    }
}

/// The thesis's prior `ξ̃ = (D̃ − Ã) μ̃_ref`, the belief `x' = A (x − x_ref)`,
/// does not see a set point in the null space of A: for a plant with an
/// integrator (a singular A, which only the Markov forward model admits)
/// the agent never moves towards a position set point, so such a plant
/// needs `prior_dynamics`.
pub fn check_thesis_prior(a: &Matrix, kind: ForwardModelKind) -> Result<(), SpecError> {
    if kind != ForwardModelKind::Markov || a.inverse().is_ok() {
        return Ok(());
    }
    Err(SpecError::new(
        "plant.A",
        "A is singular (the plant has an integrator) and no `prior_dynamics` is given: the thesis's prior \
         x' = A (x − x_ref) is the same for every set point in the null space of A, so the agent never moves \
         towards a position set point",
        "`prior_dynamics: [[..]]` (`prior_dynamics = [[..]]` in a configuration file), the prior's own dynamics \
         x' = A_prior (x − x_ref) with A_prior n × n and Hurwitz, e.g. A − BK for a stabilising K ([[0, 1], \
         [−ω², −2ω]] for a double integrator); see examples/position.rs and docs/findings.md, \"Position control\"",
    ))
}

/// The prior's dynamics matrix: square, one row per state of A (`states`,
/// when A is known), and Hurwitz, so that `x' = A_prior (x − x_ref)` draws
/// the belief to the set point along every state.
pub fn check_prior_dynamics(prior: &Matrix, states: Option<usize>) -> Result<(), SpecError> {
    let key = "prior_dynamics";
    let expected = |n: usize| {
        format!(
            "{n} × {n}, with eigenvalues that all have negative real parts: e.g. A − BK for a K that stabilises the \
             plant ([[0, 1], [−ω², −2ω]] for a double integrator)"
        )
    };
    let n = states.unwrap_or(prior.rows());
    if prior.rows() != n || prior.cols() != n {
        return Err(SpecError::new(
            key,
            format!(
                "the prior's dynamics matrix is {} × {} but A has {}",
                prior.rows(),
                prior.cols(),
                count(n, "state", "states")
            ),
            expected(n),
        ));
    }
    if !crate::hurwitz::is_hurwitz(prior) {
        return Err(SpecError::new(
            key,
            "the prior's dynamics are not stable: an eigenvalue has a non-negative real part, so the belief is not \
             drawn to the set point along every state",
            expected(n),
        ));
    }
    Ok(())
}

/// The embedding order p, at most [`MAX_ORDER`].
pub fn check_order(p: usize) -> Result<(), SpecError> {
    if p > MAX_ORDER {
        return Err(SpecError::new(
            "embedding_order",
            format!("embedding order {p} exceeds the supported maximum {MAX_ORDER}: {ORDER_CAP_REASON}"),
            format!("an order from 0 to {MAX_ORDER}"),
        ));
    }
    Ok(())
}

/// The embedding of an agent of order `p`: accuracy and stride of a
/// stencil, or degree and window of a least-squares fit.
pub fn check_embedding(embedding: &Embedding, p: usize) -> Vec<SpecError> {
    let mut errors = Vec::new();
    match *embedding {
        Embedding::Stencil { accuracy, stride, .. } => {
            errors.extend(check_accuracy(accuracy).err());
            errors.extend(check_stride(stride).err());
        }
        Embedding::LeastSquares { degree, window } => {
            let degree_range = format!("a whole number from the embedding order {p} to {MAX_ORDER}");
            if degree < p {
                errors.push(SpecError::new(
                    "degree",
                    format!(
                        "degree {degree} is below the embedding order {p}: the fitted polynomial must have a \
                         derivative of every order"
                    ),
                    degree_range,
                ));
            } else if degree > MAX_ORDER {
                errors.push(SpecError::new(
                    "degree",
                    format!("degree {degree} exceeds the supported maximum {MAX_ORDER}: {ORDER_CAP_REASON}"),
                    degree_range,
                ));
            }
            let window_range = format!("a whole number from {} to {MAX_WINDOW}", degree + 1);
            if window <= degree {
                errors.push(SpecError::new(
                    "window",
                    format!("a window of {window} samples does not hold more samples than the fit's degree {degree}"),
                    window_range,
                ));
            } else if window > MAX_WINDOW {
                errors.push(SpecError::new(
                    "window",
                    format!(
                        "window {window} exceeds the supported maximum {MAX_WINDOW}: each output order reads every \
                         window sample"
                    ),
                    window_range,
                ));
            }
        }
    }
    errors
}

/// The accuracy order o of a stencil, from 1 to [`MAX_ACCURACY`].
pub fn check_accuracy(o: usize) -> Result<(), SpecError> {
    let range = format!("a whole number from 1 to {MAX_ACCURACY}");
    if o == 0 {
        return Err(SpecError::new(
            "accuracy",
            "accuracy order 0 is below 1: the error of the finite differences is O(h^o)",
            range,
        ));
    }
    if o > MAX_ACCURACY {
        return Err(SpecError::new(
            "accuracy",
            format!(
                "accuracy order {o} exceeds the supported maximum {MAX_ACCURACY}: longer windows only add lag and \
                 round-off"
            ),
            range,
        ));
    }
    Ok(())
}

/// The stride between stencil samples, from 1 to [`MAX_STRIDE`].
pub fn check_stride(stride: usize) -> Result<(), SpecError> {
    let range = format!("a whole number from 1 to {MAX_STRIDE}");
    if stride == 0 {
        return Err(SpecError::new("stride", "stride 0 is below 1: samples are whole periods apart", range));
    }
    if stride > MAX_STRIDE {
        return Err(SpecError::new(
            "stride",
            format!(
                "stride {stride} exceeds the supported maximum {MAX_STRIDE}: the window holds every sample in \
                 between, (p + o − 1)·stride + 1 in all"
            ),
            range,
        ));
    }
    Ok(())
}

/// The sample time h: positive and a 64-bit float.
pub fn check_sample_time(h: &Rational) -> Result<(), SpecError> {
    check_positive("sample_time", "the sample time", h, "a period in seconds > 0")?;
    check_f64("sample_time", h)
}

/// The standard deviations of the noise under key `table`: each positive,
/// one per channel.
pub fn check_sigma(table: &str, sigma: &[Rational], channels: Option<usize>) -> Result<(), SpecError> {
    let key = format!("{table}.sigma");
    if let Some(expected) = channels {
        if sigma.len() != expected {
            let channel = if table == "process_noise" { "state" } else { "output" };
            let of = if table == "process_noise" { "A" } else { "C" };
            return Err(SpecError::new(
                key,
                format!(
                    "{} of σ for {} of {of}",
                    count(sigma.len(), "value", "values"),
                    count(expected, channel, &format!("{channel}s"))
                ),
                format!("one σ per {channel}"),
            ));
        }
    }
    for (i, value) in sigma.iter().enumerate() {
        let entry = format!("{key}[{i}]");
        positive_sigma(&entry, value)?;
        check_f64(&entry, value)?;
    }
    Ok(())
}

/// One standard deviation σ under `key` is positive.
pub fn positive_sigma(key: &str, sigma: &Rational) -> Result<(), SpecError> {
    check_positive(key, "σ (a standard deviation)", sigma, "a value > 0 per channel")
}

/// A noise's smoothness (kernel width) under `key`: positive and a 64-bit
/// float.
pub fn check_smoothness(key: &str, smoothness: &Rational) -> Result<(), SpecError> {
    positive_smoothness(key, smoothness)?;
    check_f64(key, smoothness)
}

/// A noise's smoothness (kernel width) under `key` is positive.
pub fn positive_smoothness(key: &str, smoothness: &Rational) -> Result<(), SpecError> {
    check_positive(key, "the smoothness s", smoothness, "a kernel width in seconds > 0")
}

/// The learning rate `which` (`perception` or `action`): not negative and
/// a 64-bit float.
pub fn check_rate(which: &str, rate: &Rational) -> Result<(), SpecError> {
    let key = format!("learning_rate.{which}");
    if rate.is_negative() {
        return Err(SpecError::new(
            key,
            format!("the {which} learning rate must not be negative, got {}", shown(rate)),
            "a value ≥ 0",
        ));
    }
    check_f64(&key, rate)
}

/// `value` > 0; `what` names it in the sentence.
pub fn check_positive(key: &str, what: &str, value: &Rational, expected: &str) -> Result<(), SpecError> {
    if !value.is_positive() {
        return Err(SpecError::new(key, format!("{what} must be positive, got {}", shown(value)), expected));
    }
    Ok(())
}

/// `value` rounds to a finite 64-bit float, and not to 0 unless it is 0.
pub fn check_f64(key: &str, value: &Rational) -> Result<(), SpecError> {
    let rounded = to_f64(value);
    if !rounded.is_finite() {
        return Err(SpecError::new(
            key,
            format!("{} is too large for a 64-bit float", shown(value)),
            "a magnitude below about 1.8e308",
        ));
    }
    if rounded == 0.0 && !value.is_zero() {
        return Err(SpecError::new(
            key,
            format!("{} is too small for a 64-bit float (it rounds to 0)", shown(value)),
            "a magnitude above about 4.9e-324; rescale the model",
        ));
    }
    Ok(())
}

/// The temporal precision the agent gives ỹ, named in the key `key`
/// (`observation_noise.precision` in the macro input).
pub fn precision_from_name(key: &str, name: &str) -> Result<ObservationPrecision, SpecError> {
    ObservationPrecision::from_name(name).ok_or_else(|| {
        SpecError::new(
            key,
            format!("unknown observation precision `{name}`"),
            "`ideal` (S(s²)⁻¹, the precision of the true derivatives) or `estimator` (the precision of what the \
             finite differences deliver from the noise)",
        )
    })
}
