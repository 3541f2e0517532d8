//! Active Inference with generalised coordinates of motion for linear
//! control loops, generated at compile time from exact rational algebra.
//!
//! The [`activeinf!`] macro takes a linear plant `x' = Ax + Bu + w`,
//! `y = Cx (+ Du) + z`, an embedding order p, a finite-difference stencil and
//! accuracy order o, a sample time and the coloured-noise parameters, and
//! emits one allocation-free, `no_std` agent type. At expansion time it
//!
//! 1. reads every number exactly from its token (`0.05` is 1/20, `1/3` is one third);
//! 2. derives, in exact rationals, the finite-difference matrix E (thesis
//!    eq. 4.9–4.11), the temporal precision S⁻¹ and generalised precisions
//!    Π = S⁻¹ ⊗ Σ⁻¹ (eq. 3.11–3.14), the generalised forward model G̃
//!    (eq. 5.7), the shift D̃, Ã and C̃ that the perception and action updates
//!    (eq. 5.4–5.5) are built from, for the full order and every warm-up
//!    order below it;
//! 3. proves its results exactly — every stencil row satisfies its moment
//!    conditions, `S·S⁻¹ = I`, G̃ satisfies the steady-state relations of
//!    eq. 5.6 — and refuses to emit anything otherwise;
//! 4. emits each matrix as correctly rounded f64 constants next to the exact
//!    rationals (`*_EXACT`), and the full-order update as straight-line code
//!    without products by exact zeros: the prediction errors ε_μ, ε_y, their
//!    precision-weighted forms Π_w ε_μ, Π_z ε_y (shared by both gradients),
//!    then the gradients through (D̃−Ã)ᵀ, C̃ᵀ and G̃ᵀ.
//!
//! # Input
//!
//! ```
//! activeinf::activeinf! {
//!     /// Velocity control of a damped point mass (thesis §5.3, table 5.1).
//!     pub PointMass {
//!         plant: { A: [[-1]], B: [[1]], C: [[1]] },   // optional D: [[..]]
//!         embedding_order: 3,                          // p, 0..=12
//!         accuracy: 1,                                 // o, 1..=8 (default 1)
//!         stencil: backward,                           // backward | central | forward (default backward)
//!         stride: 1,                                   // samples between stencil points (default 1)
//!         sample_time: 0.001,                          // h in seconds, > 0
//!         process_noise: { sigma: [0.05], smoothness: 0.1 },      // σ per state, s > 0
//!         observation_noise: { sigma: [0.05], smoothness: 0.1 },  // σ per output, s > 0;
//!                                                      // optional `precision: ideal | estimator`
//!         learning_rate: { perception: 0.2, action: 0.1 },        // defaults of α_μ, α_u
//!         // optional `update_form: factored | transition` (default: fewer multiply-adds)
//!     }
//! }
//!
//! let mut agent = PointMass::new([2.0]); // set point 2 m/s
//! let (mut x, mut u) = (0.0, 0.0);
//! for _ in 0..5000 {
//!     let next = agent.step([x])[0]; // observe y = x, act
//!     x += PointMass::SAMPLE_TIME * (-x + u);
//!     u = next;
//! }
//! assert!((x - 2.0).abs() < 0.05);
//! assert_eq!(PointMass::OBSERVATION_PRECISION.len(), 4);
//! assert_eq!(PointMass::DIFFERENCE_EXACT[1], ["0", "0", "-1000", "1000"]);
//! ```
//!
//! Matrices are rows of numbers; a number is an optional `-`, an integer or
//! decimal literal (with optional exponent), optionally `/` another one.
//! Keys may come in any order; unknown, duplicate and missing keys are errors
//! with a span and, where a known key is close, a suggestion.
//!
//! Caps: `embedding_order ≤ 12` (beyond it S⁻¹ grows like (2p−1)!!/(2s²)^p and
//! the difference gains like 2^p/h^p, so an f64 agent has no accuracy left),
//! `accuracy ≤ 8`, at most 6 states, outputs and inputs, and at most 28
//! generalised states n(p+1), outputs q(p+1) and inputs l(p+1) (the unrolled
//! update grows like (n(p+1))² multiply-adds and its exact derivation like
//! (n(p+1))³; larger models belong in the run-time agent).
//!
//! # The generated type
//!
//! For the invocation above, `PointMass` has
//! - dimension constants `STATES`, `OUTPUTS`, `INPUTS`, `EMBEDDING_ORDER`,
//!   `ACCURACY`, `STENCIL`, `WINDOW_LEN`, `SAMPLE_TIME` (and `_EXACT`);
//! - matrix constants `A`, `B`, `C`, (`D`), `DIFFERENCE`, `PROCESS_PRECISION`,
//!   `OBSERVATION_PRECISION`, `STATE_ERROR_OPERATOR`, `OUTPUT_MATRIX`, `FORWARD_MODEL`,
//!   each `[[f64; C]; R]` with a `NAME_EXACT` twin of `&str` rationals: the
//!   factors of eq. 5.2–5.5 that the update multiplies by;
//! - `UPDATE_FORM` and `MULTIPLY_ADDS`: how the full-order step evaluates
//!   perception and what it costs. `"factored"` multiplies by the sparse
//!   factors in turn; `"transition"` (models small enough that even a dense
//!   matrix costs no more) runs one product with `T = I + hD̃ − hα_μK`, which
//!   it re-forms from the constant `BELIEF_HESSIAN` (K, with its `_EXACT` twin)
//!   whenever the learning rates change (`transition_matrix(rates)`);
//! - `new(set_point)`, `with_reference(μ̃_ref)`, `with_initial_belief`,
//!   `with_initial_action`, `with_learning_rates`;
//! - `step(y) -> u`, or `observe(y)` then `update()`, as in the on-line
//!   scenario of listing B.9 (`gp = 0`), including the embedding order that
//!   grows while the window fills;
//! - accessors `belief()`, `generalised_output()`, `generalised_action()`,
//!   `free_energy()`, `active_order()`, `learning_rates()`,
//!   `set_learning_rates()`, and `action_at(τ)`, the Taylor expansion
//!   Σ ũ⁽ᵏ⁾ τ^k/k! of the action τ seconds after the update (for actuators
//!   that take commands between samples);
//! - implementations of [`runtime::Controller`] and [`runtime::Agent`].
//!
//! Vectors are derivative-major: entry `d·n + i` of the belief is `μ_i^(d)`.
//!
//! Stencils other than `backward` read samples after the one they estimate
//! at; in an on-line loop they estimate the derivatives of a sample that is
//! `WINDOW_LEN / 2` (central) or `WINDOW_LEN − 1` (forward) periods old.
//!
//! Inspect an expansion with `cargo expand` or `activeinf expand FILE.rs`.
#![no_std]
#![warn(missing_docs)]

pub use activeinf_macros::activeinf;
pub use activeinf_runtime as runtime;

/// Paths the generated code uses; not a public API.
#[doc(hidden)]
pub mod __private {
    pub use activeinf_runtime::agent::{step, Agent, Controller, Dimensions, LearningRates};
    pub use activeinf_runtime::generated::{action_at, leading, set_point_reference, transition_matrix, SampleWindow};
    pub use activeinf_runtime::sparse::{AgentState, OrderTables, SparseMatrix};
}
