//! One description of an agent and its plant, [`AgentSpec`], and the one
//! checker of it.
//!
//! The macro, the configuration reader, the command-line flags, the
//! run-time agent and the plant all check their input here, so the same
//! mistake gets the same sentence everywhere. A [`SpecError`] names the key
//! it concerns by its path in the macro input and in configuration files
//! (`process_noise.smoothness`, `plant.B`); each front end maps that path to
//! a place of its own (a span, a file and line, a flag).
//!
//! The one checker, [`check_parts`], takes the parts of a specification a
//! reader could make sense of ([`SpecParts`]), so that a macro input with
//! one bad key still has its other keys checked; [`AgentSpec::check`] gives
//! it every part. Its rules are also called alone where only one part is at
//! hand ([`check_plant_shapes`] for a plant, [`check_order`] for a flag).
//! Matrices are read by [`parse_matrix`] (text) or checked by
//! [`check_rows`] (rows a reader has collected).
//!
//! | module | job |
//! |---|---|
//! | [`options`] | the keyword values (`stencil`, `integrator`, `role`, …), one macro for all |
//! | [`keys`] | the one key table: every key of both front ends, its type, default and doc |
//! | [`error`] | [`KeyPath`], [`SpecError`], [`MatrixError`], [`MatrixTextError`] |
//! | [`ranges`] | per-channel bounds: [`OutputRange`], [`InputLimits`] |
//! | [`check`] | every rule, and the one checker [`check_parts`] |
//! | [`agent`] | [`AgentSpec`] |
//! | [`observer`] | [`ObserverSpec`] and the keys only one role reads |
//! | [`matrix_text`] | [`parse_matrix`] and [`check_rows`] |
//!
//! The leaves ([`options`], [`error`], [`ranges`], [`keys`]) import nothing
//! from the aggregate ([`agent`], [`observer`], [`check`]); the modules of
//! the crate outside `spec` import only the leaves.

pub mod agent;
pub mod check;
pub mod error;
pub mod keys;
pub mod matrix_text;
pub mod observer;
pub mod options;
pub mod ranges;
#[cfg(test)]
mod tests;
mod text;

pub use agent::{check_agent, AgentSpec};
pub use check::*;
pub use error::{KeyPath, MatrixError, MatrixTextError, SpecError};
pub use matrix_text::{check_rows, parse_matrix};
pub use observer::{
    check_observer_input, misplaced_observer_key, missing_input_prior, not_an_observer_key, not_an_observer_key_named,
    ObserverSpec, DEFAULT_INPUT_ORDER,
};
pub use options::{
    stencil_from_name, ForwardModelKind, InputKind, Integrator, PlantIntegration, Role, ScalarType, StencilName,
    UpdateForm, FORWARD_MODEL_NAMES, INPUT_KIND_NAMES, INTEGRATOR_NAMES, PLANT_INTEGRATION_NAMES, ROLE_NAMES,
    SCALAR_NAMES, STENCIL_NAMES, UPDATE_FORM_NAMES,
};
pub use ranges::{InputLimits, OutputRange};
pub use text::closest;
