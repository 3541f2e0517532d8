#![doc = include_str!("../README.md")]
//!
//! # Reference
//!
//! At expansion time the macro reads every number exactly, derives in exact
//! rationals the finite-difference matrix E (eq. 4.9–4.11), the temporal
//! precision S⁻¹ and generalised precisions Π = S⁻¹ ⊗ Σ⁻¹ (eq. 3.11–3.14),
//! the generalised forward model G̃ (eq. 5.7) and the shift D̃, Ã and C̃ that
//! the perception and action updates (eq. 5.4–5.5) are built from, for the
//! full order and every warm-up order it runs at; proves its results exactly;
//! and emits them as correctly rounded f64 (or, with `scalar: f32`, f32)
//! constants. `docs/design.md` in the
//! repository describes each stage.
//!
//! ## Input
//!
//! Matrices are rows of numbers; a number is an optional `-`, an integer or
//! decimal literal (with optional exponent), optionally `/` another one, and
//! is read exactly (`0.05` is 1/20, `1/3` is one third, `-1` is minus one).
//! Keys may come in any order; `accuracy`, `stencil`, `stride`,
//! `update_form`, `forward_model`, `prior_dynamics`, `integrator`,
//! `input_limits`, `scalar`, `output_range`, `precision`, `D`, `role` and
//! `crate` are optional (`output_range` is required with `scalar: f32`,
//! `prior_dynamics` with a singular A). The [key reference](#key-reference)
//! lists every key.
//!
//! - `integrator: exponential` replaces the thesis's forward-Euler update
//!   (default `euler`, which diverges once `|λ|h > 2` for an eigenvalue λ of
//!   the update's dynamics, as for a stiff plant) by the exact flow of the
//!   same linear dynamics over one sample. With `z = [μ̃; ũ]` the update is
//!   `z' = J z + c`, `J = [[D̃ − α_μK, 0], [α_u G̃ᵀΠ_zC̃, 0]]`; Euler steps
//!   `z ← z + h(Jz + c)`, the exponential update `z ← z + Ψ(Jz + c)` with
//!   `Ψ = ∫₀ʰ e^{Jτ} dτ = hφ₁(Jh)`, which is exact for a constant c.
//!   Perception and action are integrated jointly (they are coupled through
//!   ε_y), at every order including the warm-up ones. ỹ enters c and is held
//!   constant over the sample: the agent sees its output through a
//!   sample-and-hold, as the forward-Euler update does. J is affine in the
//!   learning rates, so its three parts are emitted correctly rounded
//!   (`FLOW_PARTS`, with `FLOW_PARTS_EXACT`) and Ψ is formed from them in
//!   f64 at construction and whenever the rates change (`flows(rates)`), as
//!   the top-right block of the exponential of `[[Jh, hI], [0, 0]]` (no
//!   J⁻¹; J is singular in its action columns) by scaling and squaring with
//!   the [13/13] Padé approximant (`activeinf::runtime::exponential`). At
//!   expansion time the f64 Ψ of every order at the default rates is
//!   compared with the exact rational generator's Taylor series (scaled,
//!   truncated below 2⁻¹⁸⁴, squared in 192-bit fixed point); the invocation
//!   is refused if an entry differs by more than 10⁻⁶ of the largest. The
//!   step then costs one dense `(n + l)(p + 1)`-square product more than the
//!   factored gradients, and `update_form` does not apply (giving both is
//!   an error).
//! - `forward_model: markov` replaces the thesis's steady-state G̃ (eq. 5.7,
//!   default `steady_state`, which needs A⁻¹) by the Markov parameters of
//!   the noise-free generalised motion from rest: block `(k, j)` of G̃ is
//!   `C A^(k−1−j) B` for `j < k`, `D` (or 0) for `j = k` and 0 above, so A
//!   may be singular (integrators). It is verified exactly before emission
//!   against that motion driven by each unit generalised input.
//! - `prior_dynamics: [[..]]` gives the agent's prior dynamics of their
//!   own, `x' = A_prior (x − x_ref)`, in place of the plant's A (the
//!   thesis's prior, `ξ̃ = (D̃ − Ã) μ̃_ref`): `STATE_ERROR_OPERATOR` becomes
//!   `D̃ − I ⊗ A_prior`, while G̃ stays the plant's. `A_prior` must be n × n
//!   and Hurwitz (decided exactly, by the Routh test of its characteristic
//!   polynomial). A plant with an integrator needs it: its own A has no
//!   restoring term, so the thesis's prior exerts no pull on the integrated
//!   state and the agent never moves towards a position set point; a
//!   singular A with `forward_model: markov` and no `prior_dynamics` is
//!   therefore refused, at `A`, by the macro and by the configuration
//!   check (`docs/findings.md`, "Position control"). A
//!   natural choice is the closed loop one wants, `A − BK` for a
//!   stabilising K: for a double integrator `[[0, 1], [−ω², −2ω]]`
//!   (critically damped at ω). `examples/position.rs` controls a unit
//!   mass's position this way.
//! - `input_limits: { min: [..], max: [..] }` (one exact number per input,
//!   `min < max`) bounds the action: after every update ũ⁽⁰⁾ is clamped
//!   into `[min, max]`, so `step` returns and `generalised_action()[..l]`
//!   holds the input the actuator can apply, and an input that was clamped
//!   has its higher orders ũ⁽ᵏ⁾, k ≥ 1, set to zero. ũ⁽⁰⁾ integrates the
//!   output error, so without the projection it would keep growing while the
//!   actuator is saturated (wind-up) and hold the plant at the limit long
//!   after the error changes sign; clamped, it leaves the limit as soon as
//!   the gradient points inward. The zeroed higher orders are the
//!   derivatives of an input held constant, they stop integrating an error
//!   the saturated input cannot remove, and they keep `action_at(τ)` on the
//!   limit too. The limits are `INPUT_LIMITS` (`[min, max]`, with
//!   `INPUT_LIMITS_EXACT`); without the key nothing is clamped and nothing
//!   is emitted for it. A set point that needs a steady-state input outside
//!   the limits is not reached: the plant settles where the limit holds it
//!   (`activeinf simulate` warns about it).
//! - `stride: k` makes the stencil read every k-th sample, so the estimate of
//!   `y^(d)` amplifies sample errors by `1/(k h)^d` instead of `1/h^d`; the
//!   window then holds `(p + o − 1)·k + 1` samples.
//! - `precision: estimator` in `observation_noise` gives ỹ the precision of
//!   what the stencil really delivers from noise of that smoothness, the
//!   inverse of `E_h R E_hᵀ` with `R[i][j] = exp(−((i−j)h)²/(4s²))`, instead
//!   of the ideal `S(s²)⁻¹` (default `ideal`).
//! - `crate: path` (as serde's `#[serde(crate = "…")]`; also written as a
//!   string, `crate: "::activeinf"`) is the path by which generated code
//!   names this crate (its `__private` module), default `::activeinf`: give
//!   it when the crate is a renamed dependency or re-exported by another.
//! - Stencils other than `backward` read samples after the one they estimate
//!   at; in an on-line loop they estimate the derivatives of a sample that is
//!   `WINDOW_LEN / 2` (central) or `WINDOW_LEN − 1` (forward) periods old.
//!
//! ## Single precision
//!
//! `scalar: f32` (default `f64`) makes an agent for controllers whose FPU is
//! single precision only (Cortex-M4F and the like, where every f64
//! operation is a software call): every constant is the correctly rounded
//! f32 of its exact rational, rounded once from the rational
//! (`activeinf_exact::to_f32`; the `_EXACT` twins are unchanged), and the
//! state, the API (`step(y: [f32; Q]) -> [f32; L]`, …) and every operation
//! of a step are f32 — the step calls no f64 code at all. It needs
//! `output_range: { min: [..], max: [..] }`, one exact number per output
//! (`min < max`), the values the outputs can take; with `f64` the key is
//! checked and not used, so that switching the scalar is one line.
//!
//! The finite-difference gains `1/h^d` amplify rounding: a sample rounded to
//! f32 is off by up to `2⁻²⁴·|y|`, and with the rounding of the differences
//! the error of y⁽³⁾ of table 5.1 at h = 1 ms is bounded only by 4.6e3 for
//! outputs in [−0.5, 3], 67 times the standard deviation (68.5) its
//! precision assigns to y⁽³⁾. An f32 agent therefore forms ỹ by recursive differences
//! (eq. 4.12): the samples of the stencil's grid, their differences, the
//! differences of those, and each order as a pairwise sum of weighted
//! differences of the level whose rounding is least
//! (`activeinf_exact::rounding`). At expansion time the macro bounds the
//! absolute f32 error of every entry of ỹ for samples within `output_range`
//! (exact rationals; the rounding of the samples, of every difference, of
//! each weight, product and sum) and refuses the invocation, at `scalar`,
//! when a bound exceeds 10 % of the standard deviation that the observation
//! precision assigns to that entry (the square root of the diagonal of
//! `Π_z⁻¹`), saying by how much and what would help (a larger `stride`,
//! `stencil: least_squares`, a longer `sample_time`, a narrower range).
//! The bounds are `ROUNDING_BOUNDS` (with `ROUNDING_BOUNDS_EXACT`). Table
//! 5.1 needs `stride: 9` or more for outputs in `[-0.5, 3]`; the stable p = 5
//! least-squares agent is accepted as it is. Warm-up orders (the first few
//! samples) run from the f32 sparse tables without the bound.
//!
//! An f32 agent implements `Controller<f32>` and `Agent<f32>` (the traits
//! are generic over the [`runtime::Scalar`], f64 by default);
//! `activeinf_sim::single_precision::Widened` runs it in the f64 simulator.
//! `integrator: exponential` is f64 only. The run-time agent of
//! `activeinf-sim` and the CLI's `simulate` stay f64.
//!
//! ```
//! activeinf::activeinf! {
//!     Single {
//!         plant: { A: [[-1]], B: [[1]], C: [[1]] },
//!         embedding_order: 3,
//!         stride: 10,
//!         sample_time: 0.001,
//!         process_noise: { sigma: [0.05], smoothness: 0.1 },
//!         observation_noise: { sigma: [0.05], smoothness: 0.1 },
//!         learning_rate: { perception: 0.2, action: 0.1 },
//!         scalar: f32,
//!         output_range: { min: [-0.5], max: [3] },
//!     }
//! }
//! let mut agent = Single::new([2.0f32]);
//! let (mut x, mut u) = (0.0f32, 0.0f32);
//! for _ in 0..5000 {
//!     let next = agent.step([x])[0];
//!     x += Single::SAMPLE_TIME * (-x + u);
//!     u = next;
//! }
//! assert!((x - 2.0).abs() < 0.05);
//! // The bound on y‴'s rounding, within 10 % of its standard deviation 68.5.
//! assert!(Single::ROUNDING_BOUNDS[3] < 6.85);
//! assert_eq!(Single::DIFFERENCE_EXACT[1][30], "100");
//! ```
//!
//! Caps: `embedding_order ≤ 12` (beyond it S⁻¹ grows like (2p−1)!!/(2s²)^p and
//! the difference gains like 2^p/h^p, so an f64 agent has no accuracy left),
//! `accuracy ≤ 8`, at most 6 states, outputs and inputs, and at most 28
//! generalised states n(p+1), outputs q(p+1) and inputs l(p+1) (the unrolled
//! update grows like (n(p+1))² multiply-adds and its exact derivation like
//! (n(p+1))³; larger models belong in the run-time agent).
//!
//! ## Errors
//!
//! Bad input is a compile error at the offending token that says what is
//! wrong and what would be right: ragged or mis-shaped matrices, a singular A
//! with the steady-state forward model (it needs A⁻¹; `forward_model: markov`
//! does not), a singular A with the thesis's prior (it needs
//! `prior_dynamics`), prior dynamics that are not n × n or not Hurwitz, `accuracy: 0`,
//! orders or sizes beyond the caps, unknown stencils, forward models,
//! integrators or roles, `update_form` with `integrator: exponential`, an
//! exponential update whose f64 flow matrix disagrees with the exact series,
//! non-positive sample time, σ or smoothness, the wrong number of σ, of input
//! limits or of output bounds, an upper input limit or output bound not above
//! its lower one (at `max[i]`), an unknown `scalar`, `scalar: f32` without
//! `output_range` (at `scalar`) or with `integrator: exponential`, an f32 rounding of ỹ
//! beyond 10 % of its standard deviation (at `scalar`), a controller's key
//! given to an observer or an observer's key to a controller, non-numbers,
//! numbers with a type suffix (`1ms`), a `crate` that is not a path,
//! and duplicate, missing or misspelt keys
//! (with the closest known key suggested). All errors of an invocation are
//! reported together, a suffix's among them. A failed exact verification is a compile error too,
//! and then nothing is emitted.
//!
//! ## Key reference
//!
//! Every key of the macro input and of a configuration file (`activeinf
//! simulate CONFIG.toml`), from the one key table
//! (`activeinf_exact::spec::keys`, which both front ends read; a test checks
//! this list against it). "macro" is the macro's default ("required": the
//! invocation must give it), "config" a configuration file's (every key is
//! optional there and falls back to table 5.1); "roles" says whether a
//! controller, an observer (`role: observer`) or both read the key.
//!
//! | key | value | macro | config | read by | roles | meaning |
//! |---|---|---|---|---|---|---|
//! | `scenario` | whole number | — | `0` | config | controller | the thesis's scenario: 0 on-line, 1 generalised plant with extra noise samples, 2 without, 3 as 2 with growing order |
//! | `plant` | table | required | table 5.1's | macro, config | both | the plant x' = Ax + Bu + w, y = Cx + Du + z |
//! | `plant.A` | matrix | required | `[[-1]]` | macro, config | both | the state matrix, n × n |
//! | `plant.B` | matrix | required | `[[1]]` | macro, config | both | the input matrix, n × l |
//! | `plant.C` | matrix | required | `[[1]]` | macro, config | both | the output matrix, q × n |
//! | `plant.D` | matrix | optional | none | macro, config | controller | the feedthrough, q × l |
//! | `set_point` | list of numbers | — | `[2]` | config | controller | the set point x_ref, one value per state |
//! | `initial_state` | list of numbers | — | zeros | config | controller | the plant's state at t = 0 |
//! | `initial_input` | list of numbers | — | zeros | config | controller | the agent's action ũ⁽⁰⁾ at t = 0 |
//! | `embedding_order` | whole number | required | `3` | macro, config | both | the embedding order p, at most 12 |
//! | `accuracy` | whole number | 1 | `1` | macro, config | both | the accuracy order o of the finite-difference stencil, 1 to 8 |
//! | `stencil` | `backward` or `central` or `forward` or `least_squares` | `backward` | `"backward"` | macro, config | both | how ỹ is estimated: a finite-difference stencil or a least-squares fit |
//! | `stride` | whole number | 1 | `1` | macro, config | both | the stencil reads every k-th sample, 1 to 64 |
//! | `window` | whole number | optional | none | macro, config | both | the samples of a least-squares fit (required with `least_squares`) |
//! | `degree` | whole number | the embedding order | the embedding order | macro, config | both | the degree of a least-squares fit |
//! | `sample_time` | number | required | `0.001` | macro, config | both | the sample time h in seconds |
//! | `duration` | number | — | `5` | config | controller | the simulated time in seconds |
//! | `settling_time` | number | — | `1` | config | controller | the time after which errors are scored |
//! | `divergence_bound` | number | — | `1e6` | config | controller | a run stops as diverged when a state leaves this bound |
//! | `action_delivery` | `zero_order` or `taylor` | — | `"zero_order"` | config | controller | how the action reaches the plant over a period |
//! | `process_noise` | table | required | table 5.1's | macro, config | both | the process noise w |
//! | `process_noise.sigma` | list of numbers | required | `[0.05]` | macro, config | both | σ per state |
//! | `process_noise.smoothness` | number | required | `0.1` | macro, config | both | the kernel width s in seconds |
//! | `process_noise.agent_smoothness` | number | — | `smoothness` | config | both | the smoothness the agent assumes, if not the plant's |
//! | `process_noise.agent_precision` | `ideal` or `estimator` | — | none | config | both | refused with the fix: only the observation noise has an estimated precision |
//! | `process_noise.seed` | whole number | — | `4` | config | controller | the seed of the simulated noise |
//! | `process_noise.file` | file name | — | none | config | controller | a file of recorded noise samples, in place of a seed |
//! | `observation_noise` | table | required | table 5.1's | macro, config | both | the observation noise z |
//! | `observation_noise.sigma` | list of numbers | required | `[0.05]` | macro, config | both | σ per output |
//! | `observation_noise.smoothness` | number | required | `0.1` | macro, config | both | the kernel width s in seconds |
//! | `observation_noise.precision` | `ideal` or `estimator` | `ideal` | — | macro | controller | the temporal precision the agent gives ỹ |
//! | `observation_noise.agent_smoothness` | number | — | `smoothness` | config | both | the smoothness the agent assumes, if not the plant's |
//! | `observation_noise.agent_precision` | `ideal` or `estimator` | — | `"ideal"` | config | controller | the temporal precision the agent gives ỹ |
//! | `observation_noise.seed` | whole number | — | `6` | config | controller | the seed of the simulated noise |
//! | `observation_noise.file` | file name | — | none | config | controller | a file of recorded noise samples, in place of a seed |
//! | `learning_rate` | table | required | table 5.1's | macro, config | both | the default learning rates (a macro observer's default α = 1) |
//! | `learning_rate.perception` | number | required | `0.2` | macro, config | both | α_μ, the perception learning rate |
//! | `learning_rate.action` | number | required | `0.1` | macro, config | controller | α_u, the action learning rate |
//! | `update_form` | `factored` or `transition` | the generator's choice | — | macro | controller | how the full-order perception update is evaluated |
//! | `forward_model` | `steady_state` or `markov` | `steady_state` | `"steady_state"` | macro, config | controller | the forward model G̃ of ỹ = G̃ũ |
//! | `prior_dynamics` | matrix | optional | the plant's A | macro, config | controller | the prior's own dynamics x' = A_prior (x − x_ref), n × n and Hurwitz; needed by a plant with an integrator |
//! | `integrator` | `euler` or `exponential` | `euler`; `exponential` for an observer | `"euler"`; `"exponential"` for an observer | macro, config | both | how the update is integrated over a sample |
//! | `plant_integration` | `euler` or `zoh` | — | `"euler"` | config | controller | how the simulated plant is advanced over a sample |
//! | `input_limits` | table | optional | none | macro, config | controller | bounds on the applied action ũ⁽⁰⁾ |
//! | `input_limits.min` | list of numbers | required | none | macro, config | controller | the lower limit per input |
//! | `input_limits.max` | list of numbers | required | none | macro, config | controller | the upper limit per input, above its `min` |
//! | `set_point_schedule` | list of tables | — | none | config | controller | set points that take effect at given times |
//! | `set_point_schedule.time` | number | — | none | config | controller | when the set point takes effect, in seconds |
//! | `set_point_schedule.value` | list of numbers | — | none | config | controller | the set point, one value per state |
//! | `faults` | table | — | none | config | controller | faults of the output samples the agent receives |
//! | `faults.drop_rate` | number | — | `0` | config | controller | the probability that a sample is lost |
//! | `faults.seed` | whole number | — | `0` | config | controller | the seed of the drops |
//! | `faults.bursts` | list of tables | — | none | config | controller | runs of lost samples |
//! | `faults.bursts.start` | number | — | none | config | controller | when a burst starts, in seconds |
//! | `faults.bursts.length` | whole number | — | none | config | controller | how many samples a burst loses |
//! | `faults.outliers` | list of tables | — | none | config | controller | samples replaced by a value |
//! | `faults.outliers.time` | number | — | none | config | controller | when, in seconds |
//! | `faults.outliers.value` | number | — | none | config | controller | the value the sample is replaced by |
//! | `role` | `controller` or `observer` | `controller` | `"controller"` | macro, config | both | what the description defines |
//! | `input` | `known` or `unknown` | required | `"known"` | macro, config | observer | whether an observer's input is measured or estimated |
//! | `input_order` | whole number | 0 | `0` | macro, config | observer | the embedding order d of an observer's input |
//! | `input_prior` | table | optional | none | macro, config | observer | the prior on an unknown input (required with `input: unknown`) |
//! | `input_prior.mean` | list of numbers | required | none | macro, config | observer | the prior mean per input |
//! | `input_prior.sigma` | list of numbers | required | none | macro, config | observer | the prior σ per input |
//! | `input_prior.smoothness` | number | the process noise's | the process noise's | macro, config | observer | the prior's kernel width s |
//! | `tuning_seed` | whole number | — | `1000` | config | observer | the seed of the record the Kalman filters are tuned on |
//! | `scalar` | `f64` or `f32` | `f64` | — | macro | controller | the floating-point type the generated agent computes in |
//! | `output_range` | table | optional | — | macro | controller | the range of every output (required with `scalar: f32`) |
//! | `output_range.min` | list of numbers | required | — | macro | controller | the lower bound per output |
//! | `output_range.max` | list of numbers | required | — | macro | controller | the upper bound per output, above its `min` |
//! | `crate` | path | `::activeinf` | — | macro | both | the path of the facade crate that generated code names, for a renamed dependency |
//!
//! ## The generated type
//!
//! For the invocation above, `PointMass` has
//! - dimension constants `STATES`, `OUTPUTS`, `INPUTS`, `EMBEDDING_ORDER`,
//!   `ACCURACY`, `STENCIL`, `WINDOW_LEN`, `SAMPLE_TIME` (and `_EXACT`);
//! - matrix constants `A`, `B`, `C`, (`D`), `DIFFERENCE`, `PROCESS_PRECISION`,
//!   `OBSERVATION_PRECISION`, `STATE_ERROR_OPERATOR` (D̃ − Ã), `OUTPUT_MATRIX`,
//!   `FORWARD_MODEL`, each `[[f64; C]; R]` with a `NAME_EXACT` twin of `&str`
//!   rationals: the factors of eq. 5.2–5.5 that the update multiplies by;
//!   with `input_limits`, also `INPUT_LIMITS` (`2 × l`: min, max). A
//!   least-squares fit's `DIFFERENCE` has no twin: its exact entries are the
//!   fit's p + 1 integer polynomials over one denominator each, evaluated at
//!   every offset of the window (for a 512-sample fit of degree 8, 4 608 long
//!   fractions, more than the rest of the expansion); every entry is still
//!   the correctly rounded f64 of the exact one, and `activeinf derive
//!   CONFIG.toml --json` prints them all (every exact matrix of the agent,
//!   under these names) for the configuration of the same agent. A matrix's
//!   doc shows it as a table of exact fractions when it has at most 12
//!   columns and no entry longer than 24 characters;
//! - `WINDOW_LENS` (the samples each order `0..=p` reads) and `TABLE_ORDERS`,
//!   the orders the agent runs at while its window fills: it runs at the
//!   highest order whose window is full, so an order that reads as many
//!   samples as the next one never runs and is neither derived nor emitted.
//!   A least-squares fit reads the whole window at every order `1..=p`, so
//!   `TABLE_ORDERS` is `[0, p]`: the agent runs at order 0 until the window
//!   is full, then at p (`Agent::observe_generalised` at an order without
//!   tables runs at the next lower one). `TABLES_EXACT` holds the exact
//!   non-zero entries of the warm-up orders' tables (all of `TABLE_ORDERS`
//!   but p; names in `TABLE_NAMES`); the full order's are the `_EXACT`
//!   twins above. In an f64 agent a dense ỹ of more than 512 terms (a long
//!   least-squares window) is formed by a loop over `DIFFERENCE`, shorter
//!   ones unrolled; an f32 agent always unrolls ỹ, in the recursive form
//!   its rounding bound is proven for (a long f32 least-squares window
//!   expands slowly: seconds for 400 samples);
//! - `UPDATE_FORM` and `MULTIPLY_ADDS`: how the full-order step evaluates
//!   perception and what it costs. `"factored"` multiplies by the sparse
//!   factors in turn; `"transition"` (models small enough that even a dense
//!   matrix costs no more) runs one product with `T = I + hD̃ − hα_μK`, which
//!   it re-forms from the constant `BELIEF_HESSIAN` (K, with its `_EXACT`
//!   twin) whenever the learning rates change (`transition_matrix(rates)`);
//!   with `integrator: exponential`, `FLOW_PARTS` (and `_EXACT`) and
//!   `flows(rates)` instead (see above);
//! - the constructors `new(set_point)` and `from_reference(μ̃_ref)`, and the
//!   builders `with_initial_belief`, `with_initial_action`,
//!   `with_learning_rates` and `with_divergence_bound`;
//! - `step(y) -> u`, or `observe(y)` then `update()`, as in the on-line
//!   scenario of listing B.9 (`gp = 0`), including the embedding order that
//!   grows while the window fills (with `input_limits`, `update()` ends with
//!   the projection onto them); `set_reference(μ̃_ref)` changes the
//!   reference between samples (a set-point schedule);
//! - accessors `belief()`, `generalised_output()`, `generalised_action()`,
//!   `free_energy()`, `active_order()`, `learning_rates()`,
//!   `set_learning_rates()`, and `action_at(τ)`, the Taylor expansion
//!   Σ ũ⁽ᵏ⁾ τ^k/k! of the action τ seconds after the update (for actuators
//!   that take commands between samples);
//! - bad and missing samples and faults (below): `step_missing()`,
//!   `try_step(y)`, `missing_samples()`, `predicted_output()`, `fault()`,
//!   `reset()`, `divergence_bound()`, `set_divergence_bound()` and
//!   `with_divergence_bound()`;
//! - implementations of [`runtime::Controller`] and [`runtime::Agent`]
//!   (`Controller<f32>` and `Agent<f32>` with `scalar: f32`, whose matrix
//!   constants are `[[f32; C]; R]` and which has `ROUNDING_BOUNDS`).
//!
//! ## Bad and missing samples, faults
//!
//! No non-finite value gets into a generated agent's state and no
//! non-finite action comes out of it:
//!
//! - `step(y)` treats each component of `y` that is NaN, ±∞ or beyond the
//!   agent's divergence bound (default
//!   [`runtime::agent::DEFAULT_DIVERGENCE_BOUND`], 10¹²) as missing: the
//!   window gets `predicted_output()` instead, the line through its last two
//!   samples (the last sample while only one is known, the model's
//!   `C μ̃⁽⁰⁾ + D ũ⁽⁰⁾` before any), perception and action run as usual, and
//!   `missing_samples()` counts the sample;
//! - `step_missing()` is the step of a sample that did not arrive (a dropped
//!   packet), with the same meaning;
//! - `try_step(y)` returns `Err(`[`runtime::agent::Rejected`]`)`, naming the
//!   first bad output, and leaves the agent as it was;
//! - after every update the belief and the action are checked against the
//!   bound: if an entry is not finite or beyond it (a diverging loop), the
//!   agent records a [`runtime::agent::Fault`] (kind, sample, failing entry), clears its
//!   state and holds its last finite action, which every step returns until
//!   `reset()` makes it a fresh agent with the same reference, rates and
//!   bound.
//!
//! The clean path costs one comparison per output sample on entry and one
//! per entry of μ̃ and ũ on exit; the fault paths are out of line and cold.
//! No panic is reachable from `step`, `step_missing`, `try_step`, `reset` or
//! `set_learning_rates` (`tests/no_panic.rs` builds a crate that links only
//! if so), and a release build without LTO of a `no_std` crate that uses
//! the macro refers to no panic symbol at all (checked by the same test).
//!
//! ```
//! activeinf::activeinf! {
//!     Loop {
//!         plant: { A: [[-1]], B: [[1]], C: [[1]] },
//!         embedding_order: 2,
//!         sample_time: 0.001,
//!         process_noise: { sigma: [0.05], smoothness: 0.1 },
//!         observation_noise: { sigma: [0.05], smoothness: 0.1 },
//!         learning_rate: { perception: 0.2, action: 0.1 },
//!     }
//! }
//! use activeinf::runtime::agent::{Component, FaultKind, Quantity};
//!
//! let mut agent = Loop::new([2.0]);
//! for k in 0..10 {
//!     agent.step([0.01 * k as f64]);
//! }
//! // A glitch and a dropped packet run on the agent's own prediction.
//! assert!(agent.step([f64::NAN])[0].is_finite());
//! agent.step_missing();
//! assert_eq!(agent.missing_samples(), 2);
//! // A refused sample leaves the agent untouched.
//! let rejected = agent.try_step([f64::INFINITY]).unwrap_err();
//! assert_eq!(rejected.component, Component::Output(0));
//!
//! // A loop that leaves its bound holds its last finite action until reset.
//! let mut agent = Loop::new([2.0]).with_divergence_bound(1.0);
//! let mut last = [0.0];
//! while agent.fault().is_none() {
//!     let u = agent.step([5.0]);
//!     if agent.fault().is_none() {
//!         last = u;
//!     }
//! }
//! assert_eq!(agent.fault().unwrap().kind, FaultKind::Diverged);
//! assert!(matches!(agent.fault().unwrap().quantity, Quantity::Belief | Quantity::Action));
//! assert_eq!(agent.step([0.0]), last);
//! agent.reset();
//! assert!(agent.fault().is_none());
//! ```
//!
//! ## Observers: `role: observer`
//!
//! With `role: observer` (the default is `role: controller`) the macro
//! generates a state observer instead of a controller: perception without action, the D-step of DEM for linear
//! systems (`activeinf_exact::observer` has its equations). Its estimate
//! ẑ = x̃ (or `[x̃; ṽ]`) follows `ẑ' = 𝒟ẑ − α (K ẑ − M_y ỹ − M_u ũ − m)`,
//! the gradient flow of its free energy.
//!
//! - `input: known`: u is measured; `observe(y, u)` reads both, and ũ is
//!   formed from the recorded inputs by the same exact stencils at its own
//!   order `input_order` (d, default 0, at most p: ũ's orders above p would
//!   not enter the prior `B̃P ũ`).
//! - `input: unknown` with `input_prior: { mean: [..], sigma: [..] }`
//!   (optional `smoothness`, default the process noise's): u is a hidden
//!   cause ṽ of order d estimated with x̃ under the prior `N(η̃, Π_v⁻¹)`;
//!   `observe(y)` reads the output only, `input()` and `generalised_input()`
//!   give the estimate. The generalised precision is block-diagonal over
//!   (w, z, v).
//! - `learning_rate: { perception: α }` (default 1) and `integrator`
//!   (default `exponential`, the exact flow over a sample, which the stiff
//!   generators of observers with small σ need; `euler` only for
//!   `h α λ_max(K) < 2`).
//! - The stencil must be causal (`backward`, the default, or
//!   `least_squares`): a generated observer runs on-line, and a `central`
//!   stencil would estimate the derivatives of a sample half a window old
//!   (a fixed delay of `WINDOW_LEN / 2`), which the observer's dynamics
//!   would take for the present. Off-line smoothing with central stencils
//!   is the run-time observer's (`activeinf-sim`).
//! - A controller's keys that an observer does not read are errors at the
//!   key that say why: `learning_rate.action`, `input_limits`,
//!   `forward_model`, `prior_dynamics`, `update_form`, `scalar`,
//!   `output_range` (a generated observer computes in f64), `plant.D` and
//!   `observation_noise.precision`; `input`, `input_order` and `input_prior`
//!   are errors in a controller.
//!
//! The estimate starts at zero and is updated once per sample at the full
//! orders; while a sample window fills (the first `WARM_UP` samples), ỹ (or
//! ũ) is the newest sample with zero derivatives, `[y_k, 0, …]`, as the
//! run-time observer of `activeinf-sim` forms it. `observe` returns the
//! state estimate x̂, which the update has carried over the sample (the
//! estimate at the next sample time). Verification checks the stencils' moment conditions,
//! `Π · (S ⊗ Σ) = I` for w, z and v, every entry of K and the gradient
//! against the free energy evaluated from the prediction errors, and the
//! f64 flow matrix against the exact series. The type has the constants
//! `STATES`, `OUTPUTS`, `INPUTS`, `EMBEDDING_ORDER`, `INPUT_ORDER`,
//! `KNOWN_INPUT`, `STATE_LEN`, `OUTPUT_WINDOW_LEN`, `INPUT_WINDOW_LEN`,
//! `WARM_UP`, `SAMPLE_TIME`, `DEFAULT_LEARNING_RATE`, `INTEGRATOR`,
//! `MULTIPLY_ADDS`, and the matrices `A`, `B`, `C`, `OUTPUT_DIFFERENCE`,
//! `HESSIAN` (K), `OUTPUT_GAIN` (M_y), `INPUT_DIFFERENCE` and `INPUT_GAIN`
//! (M_u, known input) or `INPUT_PRECISION`, `INPUT_PRIOR_MEAN` and
//! `PRIOR_OFFSET` (m, unknown input), `FLOW_PARTS` (exponential), each with
//! its `_EXACT` twin; `new()`, `with_initial_state`, `with_learning_rate`,
//! `observe`, `observe_missing`, `try_observe`, `predicted_output`,
//! `state()`, `generalised_state()`, `estimate()`, `generalised_output()`,
//! `windows_full()`, the fault and bound methods of an agent, and
//! implementations of [`runtime::Observer`] and, by its input, of
//! [`runtime::KnownInputObserver`] (`observe(y, u)`, `input: known`) or
//! [`runtime::HiddenCauseObserver`] (`observe(y)` and `input()`, `input:
//! unknown`). Bad samples are predicted and
//! counted as an agent's are; an estimate that leaves the divergence bound
//! is replaced by the last one that passed, and updates stop until
//! `reset()`. No panic is reachable from `observe`, `observe_missing`,
//! `try_observe` or `reset`, and nothing allocates.
//!
//! ```
//! activeinf::activeinf! {
//!     /// A position sensor on a damped mass driven by a measured force.
//!     Tracker {
//!         role: observer,
//!         input: known,
//!         input_order: 1,
//!         plant: { A: [[0, 1], [-1, -0.5]], B: [[0], [1]], C: [[1, 0]] },
//!         embedding_order: 3,
//!         sample_time: 0.01,
//!         process_noise: { sigma: [0.01, 0.01], smoothness: 0.1 },
//!         observation_noise: { sigma: [0.01], smoothness: 0.1 },
//!     }
//! }
//!
//! // From rest under a constant force u = 1 the mass settles at x = [1, 0].
//! let mut observer = Tracker::new();
//! let (mut x, u) = ([0.0, 0.0], 1.0);
//! for _ in 0..2000 {
//!     let estimate = observer.observe([x[0]], [u]);
//!     // The plant by forward Euler; the estimate is that of the next sample.
//!     x = [x[0] + 0.01 * x[1], x[1] + 0.01 * (-x[0] - 0.5 * x[1] + u)];
//!     assert!(estimate.iter().all(|v| v.is_finite()));
//! }
//! let estimate = observer.state();
//! assert!((x[0] - 1.0).abs() < 0.02, "the mass has settled");
//! assert!((estimate[0] - x[0]).abs() < 0.01 && (estimate[1] - x[1]).abs() < 0.01);
//! ```
//!
//! Vectors are derivative-major: entry `d·n + i` of the belief is `μ_i^(d)`.
#![no_std]
#![warn(missing_docs)]

pub use activeinf_macros::activeinf;
pub use activeinf_runtime as runtime;

/// Paths the generated code uses; not a public API.
#[doc(hidden)]
pub mod __private {
    pub use activeinf_runtime::agent::{
        all_within, first_outside, step, step_missing, try_step, Agent, Controller, Dimensions, Fault, FaultMonitor,
        HiddenCauseObserver, KnownInputObserver, LearningRates, Observer, Quantity, Rejected,
    };
    pub use activeinf_runtime::exponential::flow_of_parts;
    pub use activeinf_runtime::generated::{
        action_at, clamp_action, differentiate_dense, extrapolate, leading, matrix_vector, observe_generalised, sample,
        set_point_reference, substitute, transition_matrix, SampleWindow, EXTRAPOLATION_DEGREE,
    };
    pub use activeinf_runtime::sparse::{AgentState, OrderTables, SparseMatrix};
}
