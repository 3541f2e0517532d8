//! [`AgentSpec`]: an agent and its plant, exactly, and its check.

use super::check::{check_parts, SpecParts};
use super::error::SpecError;
use super::options::{Integrator, ScalarType, UpdateForm};
use super::ranges::{InputLimits, OutputRange};
use crate::agent_model::AgentModel;
use crate::stencil::Embedding;
use crate::Rational;
use alloc::vec::Vec;

/// An agent and its plant, exactly: everything the macro input and a
/// configuration file describe about the agent.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AgentSpec {
    /// Plant A, B, C and optional D, embedding order p, process and
    /// observation noise (σ per channel, smoothness) and the observation
    /// precision the agent assumes.
    pub agent: AgentModel,
    /// How ỹ is estimated from the output samples: stencil, accuracy and
    /// stride, or a least-squares fit.
    pub embedding: Embedding,
    /// Sample time h in seconds.
    pub sample_time: Rational,
    /// Default α_μ.
    pub perception_rate: Rational,
    /// Default α_u.
    pub action_rate: Rational,
    /// How the full-order step evaluates perception, if given.
    pub update_form: Option<UpdateForm>,
    /// How the update is integrated over a sample.
    pub integrator: Integrator,
    /// Bounds on the applied action ũ⁽⁰⁾, if given (`input_limits`).
    pub input_limits: Option<InputLimits>,
    /// The floating-point type the agent computes in (`scalar`).
    pub scalar: ScalarType,
    /// The range of every output, if given (`output_range`): needed with
    /// `scalar: f32` to bound the rounding of ỹ.
    pub output_range: Option<OutputRange>,
}

impl AgentSpec {
    /// Every problem of the specification, in key order; empty if it is
    /// valid.
    pub fn check(&self) -> Vec<SpecError> {
        let mut parts = SpecParts::of_agent(&self.agent, &self.embedding, &self.sample_time);
        parts.perception_rate = Some(&self.perception_rate);
        parts.action_rate = Some(&self.action_rate);
        parts.input_limits = self.input_limits.as_ref();
        parts.scalar = Some((self.scalar, self.integrator));
        parts.output_range = self.output_range.as_ref();
        check_parts(&parts)
    }
}

/// Every problem of the agent's model, embedding and sample time: all of
/// [`AgentSpec::check`] but the learning rates, which the run-time agent
/// holds as floats.
pub fn check_agent(agent: &AgentModel, embedding: &Embedding, sample_time: &Rational) -> Vec<SpecError> {
    check_parts(&SpecParts::of_agent(agent, embedding, sample_time))
}
