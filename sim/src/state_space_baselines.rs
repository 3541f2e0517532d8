//! An LQG baseline for any linear plant `x' = A x + B u + w`,
//! `y = C x + D u + z` with n states, m inputs and q outputs: a
//! steady-state Kalman filter designed for white noise, an LQR with
//! integral action on the output tracking error, and a feedforward to the
//! steady state of the set point. It implements [`Controller`] and only
//! that, so [`run_controller`](crate::simulation::run_controller) drives it
//! with the plant, noise and one-sample delay an Active Inference agent
//! gets. The scalar [`Lqg`](crate::baselines::Lqg) of the thesis's
//! first-order plant is its n = m = q = 1 case; both use the Riccati
//! solvers of [`baselines`](crate::baselines).
//!
//! The design model is the discretisation the simulated plant uses
//! ([`Discretisation`]): today forward Euler, as
//! [`LtiPlant::advance`](crate::plant::LtiPlant::advance) steps it.

use core::fmt;
use std::vec::Vec;

use activeinf_runtime::agent::Controller;
use nalgebra::{DMatrix, DVector};

use crate::baselines::{kalman_gain, lqr_gain, RiccatiError};
use crate::plant::{LtiPlant, PlantError};

/// How the continuous plant becomes the discrete model the controller is
/// designed on. It must be the rule the simulated plant is stepped by, or
/// the filter's model is wrong by the difference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Discretisation {
    /// `x_{k+1} = x_k + h (A x_k + B u_k + w_k)`: `F = I + hA`, `G = hB`,
    /// and the noise, held over the period, enters through `Γ = hI`.
    #[default]
    ForwardEuler,
}

/// `x_{k+1} = F x_k + G u_k + Γ w_k` for an input and a process noise held
/// constant over each sample period.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteModel {
    /// F (n × n).
    pub state: DMatrix<f64>,
    /// G (n × m).
    pub input: DMatrix<f64>,
    /// Γ (n × n), through which the held process noise enters.
    pub noise: DMatrix<f64>,
}

impl Discretisation {
    /// The discrete model of `x' = A x + B u + w` at sample time `h`.
    pub fn discretise(self, a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> DiscreteModel {
        let n = a.nrows();
        match self {
            Discretisation::ForwardEuler => DiscreteModel {
                state: DMatrix::identity(n, n) + a * h,
                input: b * h,
                noise: DMatrix::identity(n, n) * h,
            },
        }
    }
}

/// Why an [`StateSpaceLqg`] could not be designed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DesignError {
    /// The plant's matrices are unusable (the checks of [`LtiPlant::new`]).
    Plant(PlantError),
    /// The sample time is not positive and finite.
    SampleTime(f64),
    /// A vector has the wrong length.
    Length {
        /// `"set point"`, `"process σ"`, `"observation σ"` or `"initial estimate"`.
        what: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// A σ is negative or not finite, or an observation σ is 0 (the filter
    /// needs a positive definite observation covariance).
    Sigma {
        /// `"process σ"` or `"observation σ"`.
        what: &'static str,
        /// Index of the entry (from 0).
        index: usize,
        /// The entry.
        value: f64,
    },
    /// A weight is negative or not finite, or the input weight is 0.
    Weights(TrackingWeights),
    /// A design's closed loop (`F_ζ − G_ζ L` of the regulator, `F (I − K C)`
    /// of the filter) has a pole on or outside the unit circle: the Riccati
    /// iteration settled on a solution that is not the stabilising one
    /// (the pair is not stabilisable or not detectable).
    NotStabilising {
        /// `"Kalman filter"` or `"LQR"`.
        part: &'static str,
        /// The closed loop's spectral radius.
        spectral_radius: f64,
    },
    /// A Riccati equation has no stabilising solution.
    Riccati {
        /// `"Kalman filter"` or `"LQR"`.
        part: &'static str,
        /// Why.
        error: RiccatiError,
    },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::Plant(e) => write!(f, "plant: {e}"),
            DesignError::SampleTime(h) => write!(f, "sample time {h}: must be positive and finite"),
            DesignError::Length { what, expected, found } => {
                write!(f, "{what} has {found} entries, expected {expected}")
            }
            DesignError::Sigma { what, index, value } => {
                write!(f, "{what}[{index}] = {value}: σ must be finite and ≥ 0 (> 0 for the observation noise)")
            }
            DesignError::Weights(w) => {
                write!(f, "LQR weights {w:?}: output and integral weights must be finite and ≥ 0, the input weight > 0")
            }
            DesignError::NotStabilising { part, spectral_radius } => {
                write!(f, "{part}: the design's closed loop has spectral radius {spectral_radius} ≥ 1 ({HINT})")
            }
            DesignError::Riccati { part, error } => write!(f, "{part}: {error} ({HINT})"),
        }
    }
}

/// What a failed design usually means.
const HINT: &str = "the LQR with integral action needs at least as many inputs as outputs, a stabilisable plant and \
                    no plant zero at s = 0; the filter a detectable plant";

impl std::error::Error for DesignError {}

/// Refuses a design whose closed loop `m` is not stable.
fn check_stable(part: &'static str, m: DMatrix<f64>) -> Result<(), DesignError> {
    let spectral_radius = m.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
    if spectral_radius < 1.0 {
        Ok(())
    } else {
        Err(DesignError::NotStabilising { part, spectral_radius })
    }
}

impl From<PlantError> for DesignError {
    fn from(e: PlantError) -> Self {
        DesignError::Plant(e)
    }
}

/// A continuous-time plant `x' = A x + B u + w`, `y = C x + D u + z` and
/// the sample time, checked as [`LtiPlant::new`] checks a simulated plant.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceModel {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    h: f64,
}

/// The steady state of a set point: `[[A, B], [C, D]] [x; u] = [0; r]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// x_ss (n values).
    pub state: Vec<f64>,
    /// u_ss (m values).
    pub input: Vec<f64>,
    /// `‖[[A, B], [C, D]] [x_ss; u_ss] − [0; r]‖`: 0 up to rounding when
    /// the set point can be held at rest; otherwise (x_ss, u_ss) is the
    /// least-squares compromise and the integral action removes what it can.
    pub residual: f64,
}

fn rows_to_matrix(rows: &[Vec<f64>], cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols, |i, j| rows[i][j])
}

impl StateSpaceModel {
    /// The model of a plant given by its rows, as for [`LtiPlant::new`]
    /// (`D = None` is `D = 0`), at sample time `h` seconds.
    ///
    /// # Errors
    ///
    /// [`DesignError::Plant`] for the shape and finiteness errors of
    /// [`LtiPlant::new`], [`DesignError::SampleTime`] for `h ≤ 0`.
    pub fn new(
        a: &[Vec<f64>],
        b: &[Vec<f64>],
        c: &[Vec<f64>],
        d: Option<&[Vec<f64>]>,
        h: f64,
    ) -> Result<Self, DesignError> {
        let n = a.len();
        // The simulated plant's own checks, so that both agree on what a plant is.
        LtiPlant::new(a.to_vec(), b.to_vec(), c.to_vec(), d.map(<[_]>::to_vec), vec![0.0; n])?;
        if !(h.is_finite() && h > 0.0) {
            return Err(DesignError::SampleTime(h));
        }
        let m = b.first().map_or(0, Vec::len);
        let a = rows_to_matrix(a, n);
        let b = rows_to_matrix(b, m);
        let c = rows_to_matrix(c, n);
        let d = d.map_or_else(|| DMatrix::zeros(c.nrows(), m), |d| rows_to_matrix(d, m));
        Ok(StateSpaceModel { a, b, c, d, h })
    }

    /// Number of states n.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs q.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// The sample time h.
    pub fn sample_time(&self) -> f64 {
        self.h
    }

    /// The output `C x` of a state (no input, no noise), e.g. the output
    /// set point of a state set point.
    pub fn output_of(&self, state: &[f64]) -> Vec<f64> {
        (&self.c * DVector::from_column_slice(state)).iter().copied().collect()
    }

    /// The steady state holding the output at `set_point` (q values) with
    /// the plant at rest, in least squares (minimum norm where it is not
    /// unique), by singular value decomposition.
    ///
    /// # Errors
    ///
    /// [`DesignError::Length`] when `set_point` does not have q entries.
    pub fn steady_state(&self, set_point: &[f64]) -> Result<SteadyState, DesignError> {
        let (n, m, q) = (self.states(), self.inputs(), self.outputs());
        check_length("set point", set_point, q)?;
        let mut system = DMatrix::zeros(n + q, n + m);
        system.view_mut((0, 0), (n, n)).copy_from(&self.a);
        system.view_mut((0, n), (n, m)).copy_from(&self.b);
        system.view_mut((n, 0), (q, n)).copy_from(&self.c);
        system.view_mut((n, n), (q, m)).copy_from(&self.d);
        let mut rhs = DVector::zeros(n + q);
        rhs.rows_mut(n, q).copy_from_slice(set_point);
        let svd = system.clone().svd(true, true);
        // Singular values below this are rounding of a rank-deficient system.
        let tolerance = f64::EPSILON * (n + m).max(n + q) as f64 * svd.singular_values.max().max(f64::MIN_POSITIVE);
        let solution = svd.solve(&rhs, tolerance).expect("both factors were computed");
        let residual = (&system * &solution - &rhs).norm();
        Ok(SteadyState {
            state: solution.rows(0, n).iter().copied().collect(),
            input: solution.rows(n, m).iter().copied().collect(),
            residual,
        })
    }
}

fn check_length(what: &'static str, v: &[f64], expected: usize) -> Result<(), DesignError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(DesignError::Length { what, expected, found: v.len() })
    }
}

fn check_sigma(what: &'static str, sigma: &[f64], expected: usize, zero_allowed: bool) -> Result<(), DesignError> {
    check_length(what, sigma, expected)?;
    match sigma.iter().position(|&s| !(s.is_finite() && (s > 0.0 || (zero_allowed && s == 0.0)))) {
        Some(index) => Err(DesignError::Sigma { what, index, value: sigma[index] }),
        None => Ok(()),
    }
}

/// The white noise the Kalman filter of [`StateSpaceLqg`] assumes: process
/// noise `w` with σ per state (held over each period, entering through
/// the discretisation's Γ), observation noise `z` with σ per output. The
/// smoothness of coloured noise is ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct WhiteNoise {
    /// σ of `w`, one per state (≥ 0).
    pub process_sigma: Vec<f64>,
    /// σ of `z`, one per output (> 0).
    pub observation_sigma: Vec<f64>,
}

/// LQR weights of [`StateSpaceLqg`]: on the output error `C (x − x_ss)`,
/// on the integral ξ of the measured output error, and on the input
/// deviation `u − u_ss`. Only their ratios matter. Weighting the output
/// rather than every state leaves the regulator free in how fast the
/// other states (a velocity) move; for a scalar plant with `C = 1` these
/// are the [`LqrWeights`](crate::baselines::LqrWeights) of the scalar
/// [`Lqg`](crate::baselines::Lqg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingWeights {
    /// Weight on `|C (x − x_ss)|²` (≥ 0).
    pub output: f64,
    /// Weight on `|ξ|²` (≥ 0).
    pub integral: f64,
    /// Weight on `|u − u_ss|²` (> 0).
    pub input: f64,
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

fn from_row_major(rows: usize, cols: usize, data: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, data)
}

/// LQG control with integral action for a [`StateSpaceModel`].
///
/// Designed on the discrete model `(F, G, Γ)` of [`Discretisation`]:
///
/// - the steady-state Kalman filter for `Γ w_k` white with covariance
///   `Γ diag(σ_w²) Γᵀ` and `z_k` with `diag(σ_z²)` ([`kalman_gain`]);
/// - the LQR ([`lqr_gain`]) on the augmented state `ζ = [x − x_ss, ξ]`,
///   with ξ the integral of the output error `y − r`,
///
///   ```text
///   ζ_{k+1} = [[F, 0], [hC, I]] ζ_k + [G; hD] (u_k − u_ss)
///   ```
///
///   and cost `Σ q_y |C (x − x_ss)|² + q_ξ |ξ|² + q_u |u − u_ss|²` from
///   [`TrackingWeights`] (`output`, `integral`, `input`);
/// - the feedforward `(x_ss, u_ss)` of [`StateSpaceModel::steady_state`].
///
/// Per sample, with `u_k` the action the plant holds:
///
/// ```text
/// x̂_k      = x̂⁻_k + K (y_k − C x̂⁻_k − D u_k)        (measurement update)
/// ξ_{k+1}  = ξ_k + h (y_k − r)                      (integral of the measured error)
/// x̂⁻_{k+1} = F x̂_k + G u_k                          (prediction)
/// u_{k+1}  = u_ss − L_x (x̂⁻_{k+1} − x_ss) − L_ξ ξ_{k+1}
/// ```
///
/// the certainty-equivalent law under the one-sample delay, as the scalar
/// [`Lqg`](crate::baselines::Lqg). It starts from x̂⁻₀ = 0 (see
/// [`set_initial_estimate`](Self::set_initial_estimate)), ξ₀ = 0, u₀ = 0.
#[derive(Debug, Clone)]
pub struct StateSpaceLqg {
    model: StateSpaceModel,
    discrete: DiscreteModel,
    set_point: DVector<f64>,
    steady: SteadyState,
    kalman: DMatrix<f64>,
    feedback: DMatrix<f64>,
    prediction: DVector<f64>,
    /// Where [`Controller::reset`] restarts the prediction.
    initial_prediction: DVector<f64>,
    estimate: DVector<f64>,
    integral: DVector<f64>,
    action: DVector<f64>,
    missing: u64,
}

impl StateSpaceLqg {
    /// Designs the filter and the regulator for the output set point
    /// `set_point` (q values).
    ///
    /// # Errors
    ///
    /// [`DesignError::Length`] / [`DesignError::Sigma`] /
    /// [`DesignError::Weights`] for unusable arguments, and
    /// [`DesignError::Riccati`] when a Riccati equation has no stabilising
    /// solution (e.g. more outputs to hold than inputs, or a plant that
    /// cannot be stabilised).
    pub fn new(
        model: StateSpaceModel,
        discretisation: Discretisation,
        weights: TrackingWeights,
        noise: &WhiteNoise,
        set_point: &[f64],
    ) -> Result<Self, DesignError> {
        let (n, m, q, h) = (model.states(), model.inputs(), model.outputs(), model.h);
        check_sigma("process σ", &noise.process_sigma, n, true)?;
        check_sigma("observation σ", &noise.observation_sigma, q, false)?;
        let usable = |w: f64| w.is_finite() && w >= 0.0;
        if !(usable(weights.output) && usable(weights.integral) && usable(weights.input) && weights.input > 0.0) {
            return Err(DesignError::Weights(weights));
        }
        let steady = model.steady_state(set_point)?;
        let discrete = discretisation.discretise(&model.a, &model.b, h);

        let process = &discrete.noise
            * DMatrix::from_diagonal(&DVector::from_iterator(n, noise.process_sigma.iter().map(|s| s * s)))
            * discrete.noise.transpose();
        let observation =
            DMatrix::from_diagonal(&DVector::from_iterator(q, noise.observation_sigma.iter().map(|s| s * s)));
        let (kalman, _) = kalman_gain(
            &row_major(&discrete.state),
            &row_major(&model.c),
            &row_major(&process),
            &row_major(&observation),
            n,
            q,
        )
        .map_err(|error| DesignError::Riccati { part: "Kalman filter", error })?;

        let mut f = DMatrix::zeros(n + q, n + q);
        f.view_mut((0, 0), (n, n)).copy_from(&discrete.state);
        f.view_mut((n, 0), (q, n)).copy_from(&(&model.c * h));
        f.view_mut((n, n), (q, q)).fill_with_identity();
        let mut g = DMatrix::zeros(n + q, m);
        g.view_mut((0, 0), (n, m)).copy_from(&discrete.input);
        g.view_mut((n, 0), (q, m)).copy_from(&(&model.d * h));
        let mut cost = DMatrix::identity(n + q, n + q) * weights.integral;
        cost.view_mut((0, 0), (n, n)).copy_from(&(model.c.transpose() * &model.c * weights.output));
        let input_cost = DMatrix::identity(m, m) * weights.input;
        let (feedback, _) =
            lqr_gain(&row_major(&f), &row_major(&g), &row_major(&cost), &row_major(&input_cost), n + q, m)
                .map_err(|error| DesignError::Riccati { part: "LQR", error })?;
        let (kalman, feedback) = (from_row_major(n, q, &kalman), from_row_major(m, n + q, &feedback));
        check_stable("LQR", &f - &g * &feedback)?;
        check_stable("Kalman filter", &discrete.state * (DMatrix::identity(n, n) - &kalman * &model.c))?;

        Ok(StateSpaceLqg {
            kalman,
            feedback,
            discrete,
            set_point: DVector::from_column_slice(set_point),
            steady,
            prediction: DVector::zeros(n),
            initial_prediction: DVector::zeros(n),
            estimate: DVector::zeros(n),
            integral: DVector::zeros(q),
            action: DVector::zeros(m),
            missing: 0,
            model,
        })
    }

    /// Starts the filter from the prediction x̂⁻₀ = `state` (n values), e.g.
    /// the plant's known initial state.
    ///
    /// # Errors
    ///
    /// [`DesignError::Length`] when `state` does not have n entries.
    pub fn set_initial_estimate(&mut self, state: &[f64]) -> Result<(), DesignError> {
        check_length("initial estimate", state, self.model.states())?;
        self.prediction = DVector::from_column_slice(state);
        self.initial_prediction = self.prediction.clone();
        Ok(())
    }

    /// The Kalman measurement-update gain K (n × q).
    pub fn kalman_gain(&self) -> &DMatrix<f64> {
        &self.kalman
    }

    /// The LQR gain `[L_x, L_ξ]` (m × (n + q)).
    pub fn feedback_gain(&self) -> &DMatrix<f64> {
        &self.feedback
    }

    /// The discrete model the controller is designed on.
    pub fn discrete_model(&self) -> &DiscreteModel {
        &self.discrete
    }

    /// The feedforward (x_ss, u_ss).
    pub fn steady_state(&self) -> &SteadyState {
        &self.steady
    }

    /// The filtered estimate x̂_k after the [`step`](Controller::step) with `y_k`.
    pub fn estimate(&self) -> &[f64] {
        self.estimate.as_slice()
    }
}

impl Controller for StateSpaceLqg {
    fn outputs(&self) -> usize {
        self.model.outputs()
    }

    fn inputs(&self) -> usize {
        self.model.inputs()
    }

    fn step(&mut self, y: &[f64], action: &mut [f64]) {
        if y.iter().any(|v| !v.is_finite()) {
            return self.step_missing(action);
        }
        self.advance(Some(DVector::from_column_slice(y)), action);
    }

    /// The prediction in place of the measurement update, and the
    /// predicted output in the integral.
    fn step_missing(&mut self, action: &mut [f64]) {
        self.missing += 1;
        self.advance(None, action);
    }

    fn missing_samples(&self) -> u64 {
        self.missing
    }

    /// Back to the state after construction (and the initial estimate, if
    /// one was set).
    fn reset(&mut self) {
        self.prediction = self.initial_prediction.clone();
        self.estimate.fill(0.0);
        self.integral.fill(0.0);
        self.action.fill(0.0);
        self.missing = 0;
    }
}

impl StateSpaceLqg {
    /// One sample with the measurement `y`, or without one.
    fn advance(&mut self, y: Option<DVector<f64>>, action: &mut [f64]) {
        let n = self.model.states();
        let predicted = &self.model.c * &self.prediction + &self.model.d * &self.action;
        let y = match y {
            Some(y) => {
                self.estimate = &self.prediction + &self.kalman * (&y - &predicted);
                y
            }
            None => {
                self.estimate = self.prediction.clone();
                predicted
            }
        };
        self.integral += (&y - &self.set_point) * self.model.h;
        self.prediction = &self.discrete.state * &self.estimate + &self.discrete.input * &self.action;
        let deviation = &self.prediction - DVector::from_column_slice(&self.steady.state);
        let feedback =
            self.feedback.columns(0, n) * deviation + self.feedback.columns(n, self.model.outputs()) * &self.integral;
        self.action = DVector::from_column_slice(&self.steady.input) - feedback;
        action.copy_from_slice(self.action.as_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::{EulerModel, Lqg, LqrWeights, WhiteNoiseModel};
    use crate::noise::{ColouredNoise, NoiseSignal};
    use crate::simulation::{run_controller, RunSettings, Scenario, Trajectory};
    use activeinf_exact::parse_rational;
    use nalgebra::Complex;

    const H: f64 = 1e-3;
    const WEIGHTS: TrackingWeights = TrackingWeights { output: 100.0, integral: 10.0, input: 1.0 };

    /// A matrix as rows.
    type Rows = Vec<Vec<f64>>;
    /// A plant's A, B and C.
    type Plant = (Rows, Rows, Rows);

    fn white(n: usize, q: usize) -> WhiteNoise {
        WhiteNoise { process_sigma: vec![0.05; n], observation_sigma: vec![0.05; q] }
    }

    fn double_integrator() -> Plant {
        (vec![vec![0.0, 1.0], vec![0.0, 0.0]], vec![vec![0.0], vec![1.0]], vec![vec![1.0, 0.0]])
    }

    fn dc_motor() -> Plant {
        (vec![vec![0.0, 1.0], vec![0.0, -1.0325]], vec![vec![0.0], vec![18.946]], vec![vec![1.0, 0.0]])
    }

    /// Two inputs, two outputs, a feedthrough: a coupled stable plant.
    fn two_by_two() -> (Plant, Rows) {
        (
            (
                vec![vec![-1.0, 0.5, 0.0], vec![0.0, -2.0, 1.0], vec![0.3, 0.0, -0.5]],
                vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![0.5, 0.5]],
                vec![vec![1.0, 0.0, 0.0], vec![0.0, 0.0, 1.0]],
            ),
            vec![vec![0.1, 0.0], vec![0.0, 0.2]],
        )
    }

    fn design((a, b, c): Plant, d: Option<Rows>, set_point: &[f64]) -> StateSpaceLqg {
        let model = StateSpaceModel::new(&a, &b, &c, d.as_deref(), H).unwrap();
        let noise = white(model.states(), model.outputs());
        StateSpaceLqg::new(model, Discretisation::ForwardEuler, WEIGHTS, &noise, set_point).unwrap()
    }

    fn simulate(
        controller: &mut dyn Controller,
        (a, b, c): Plant,
        d: Option<Rows>,
        seconds: f64,
        noise_seed: Option<u64>,
    ) -> Trajectory {
        let (n, q) = (a.len(), c.len());
        let steps = (seconds / H).round() as usize + 1;
        let plant = LtiPlant::new(a, b, c, d, vec![0.0; n]).unwrap();
        let make = |channels: usize, offset: u64| match noise_seed {
            Some(seed) => ColouredNoise { sigma: vec![0.05; channels], smoothness: 0.1, seed: seed + offset }
                .generate(H, steps)
                .unwrap(),
            None => NoiseSignal::from_sample_major(channels, vec![0.0; channels * steps]).unwrap(),
        };
        let settings = RunSettings {
            scenario: Scenario::Online,
            steps,
            sample_time: parse_rational("0.001").unwrap(),
            accuracy: 1,
            divergence_bound: 1e6,
            action_delivery: Default::default(),
            input_limits: None,
            faults: Default::default(),
        };
        run_controller(controller, &plant, &make(n, 0), &make(q, 1), &settings).unwrap()
    }

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn the_scalar_case_is_the_scalar_lqg() {
        let (a, b, c, r) = (-1.0, 1.0, 1.0, 2.0);
        let weights = TrackingWeights { output: 3333.3, integral: 3.7, input: 1.0 };
        let scalar_weights = LqrWeights { state: weights.output, integral: weights.integral, input: weights.input };
        let mut scalar =
            Lqg::new(EulerModel { a, b, c, h: H }, scalar_weights, WhiteNoiseModel::from_sigma(0.05, 0.05), r).unwrap();
        let model = StateSpaceModel::new(&[vec![a]], &[vec![b]], &[vec![c]], None, H).unwrap();
        let output_set_point = model.output_of(&[r]);
        let mut general =
            StateSpaceLqg::new(model, Discretisation::ForwardEuler, weights, &white(1, 1), &output_set_point).unwrap();
        assert!(relative(general.kalman_gain()[0], scalar.kalman_gain()) < 1e-12);
        for (l, expected) in general.feedback_gain().iter().zip(scalar.feedback_gain()) {
            assert!(relative(*l, expected) < 1e-12, "{l} vs {expected}");
        }
        let steady = general.steady_state();
        assert!((steady.state[0] - r).abs() < 1e-12 && (steady.input[0] - r).abs() < 1e-12);
        // The same noisy run, action for action.
        let plant = (vec![vec![a]], vec![vec![b]], vec![vec![c]]);
        let one = simulate(&mut scalar, plant.clone(), None, 2.0, Some(7));
        let other = simulate(&mut general, plant, None, 2.0, Some(7));
        for (u, v) in one.action.column(0).zip(other.action.column(0)) {
            assert!((u - v).abs() <= 1e-9 * u.abs().max(1.0), "{u} vs {v}");
        }
    }

    #[test]
    fn the_steady_state_solves_the_equilibrium_equations() {
        let (a, b, c) = double_integrator();
        let model = StateSpaceModel::new(&a, &b, &c, None, H).unwrap();
        let s = model.steady_state(&[1.5]).unwrap();
        // An integrator holds any position at rest with no input.
        assert!((s.state[0] - 1.5).abs() < 1e-12 && s.state[1].abs() < 1e-12 && s.input[0].abs() < 1e-12);
        assert!(s.residual < 1e-12);
        // x' = −x + u, y = 2x: x = r/2 and u = x.
        let model = StateSpaceModel::new(&[vec![-1.0]], &[vec![1.0]], &[vec![2.0]], None, H).unwrap();
        let s = model.steady_state(&[3.0]).unwrap();
        assert!((s.state[0] - 1.5).abs() < 1e-12 && (s.input[0] - 1.5).abs() < 1e-12);
        // Two outputs of one state and one input cannot both be held: the
        // least-squares answer leaves a residual.
        let model = StateSpaceModel::new(&[vec![-1.0]], &[vec![1.0]], &[vec![1.0], vec![1.0]], None, H).unwrap();
        assert!(model.steady_state(&[1.0, -1.0]).unwrap().residual > 0.1);
    }

    /// The joint closed loop `[x, x̂⁻, ξ, u] ↦ next` of one period with no
    /// noise, column by column (the map is affine: subtract the origin's image).
    fn joint_map(controller: &StateSpaceLqg, plant: &Plant) -> DMatrix<f64> {
        let (n, m, q) = (controller.model.states(), controller.model.inputs(), controller.model.outputs());
        let size = 2 * n + q + m;
        let image = |s: &DVector<f64>| -> DVector<f64> {
            let mut c = controller.clone();
            let x = s.rows(0, n).into_owned();
            c.prediction = s.rows(n, n).into_owned();
            c.integral = s.rows(2 * n, q).into_owned();
            c.action = s.rows(2 * n + q, m).into_owned();
            let u = c.action.clone();
            let mut plant =
                LtiPlant::new(plant.0.clone(), plant.1.clone(), plant.2.clone(), None, x.as_slice().to_vec()).unwrap();
            let y = plant.output(u.as_slice(), &vec![0.0; q]).unwrap();
            let mut next = vec![0.0; m];
            c.step(&y, &mut next);
            plant.advance(u.as_slice(), &vec![0.0; n], H).unwrap();
            let mut out = DVector::zeros(size);
            out.rows_mut(0, n).copy_from_slice(plant.state());
            out.rows_mut(n, n).copy_from(&c.prediction);
            out.rows_mut(2 * n, q).copy_from(&c.integral);
            out.rows_mut(2 * n + q, m).copy_from_slice(&next);
            out
        };
        let origin = image(&DVector::zeros(size));
        DMatrix::from_fn(size, size, |i, j| {
            let mut e = DVector::zeros(size);
            e[j] = 1.0;
            image(&e)[i] - origin[i]
        })
    }

    fn eigenvalues(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
        m.clone().complex_eigenvalues().iter().copied().collect()
    }

    #[test]
    fn the_closed_loop_poles_are_the_regulator_and_filter_poles_inside_the_unit_circle() {
        for plant in [double_integrator(), dc_motor()] {
            let controller = design(plant.clone(), None, &[1.0]);
            let (n, q) = (2, 1);
            let joint = eigenvalues(&joint_map(&controller, &plant));
            // Separation: the regulator's poles eig(F_ζ − G_ζ L), the
            // prediction error's eig(F (I − K C)), and one pole at 0 for the
            // stored action, which the next step overwrites.
            let d = controller.discrete_model();
            let mut f = DMatrix::zeros(n + q, n + q);
            f.view_mut((0, 0), (n, n)).copy_from(&d.state);
            f.view_mut((n, 0), (q, n)).copy_from(&(&controller.model.c * H));
            f[(n, n)] = 1.0;
            let mut g = DMatrix::zeros(n + q, 1);
            g.view_mut((0, 0), (n, 1)).copy_from(&d.input);
            let mut expected = eigenvalues(&(f - g * controller.feedback_gain()));
            let identity = DMatrix::<f64>::identity(n, n);
            expected.extend(eigenvalues(&(&d.state * (identity - controller.kalman_gain() * &controller.model.c))));
            expected.push(Complex::new(0.0, 0.0));
            assert_eq!(joint.len(), expected.len());
            for z in &expected {
                let nearest = joint.iter().map(|w| (w - z).norm()).fold(f64::INFINITY, f64::min);
                assert!(nearest < 1e-6, "{z} not among {joint:?}");
            }
            let radius = joint.iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(radius < 1.0, "spectral radius {radius}");
        }
    }

    #[test]
    fn without_noise_the_output_reaches_the_set_point() {
        for plant in [double_integrator(), dc_motor()] {
            let mut controller = design(plant.clone(), None, &[1.0]);
            let t = simulate(&mut controller, plant, None, 40.0, None);
            assert!(t.divergence.is_none());
            let last = t.state.row(t.state.len() - 1);
            assert!((last[0] - 1.0).abs() < 1e-6 && last[1].abs() < 1e-6, "{last:?}");
            let u = t.action.row(t.action.len() - 1)[0];
            assert!(u.abs() < 1e-6, "an integrator is held at rest by u = 0, not {u}");
        }
        // Two inputs, two outputs and a feedthrough: both outputs at their set points.
        let (plant, d) = two_by_two();
        let mut controller = design(plant.clone(), Some(d.clone()), &[1.0, -0.5]);
        let t = simulate(&mut controller, plant, Some(d), 40.0, None);
        let y = t.output.row(t.output.len() - 1);
        assert!((y[0] - 1.0).abs() < 1e-5 && (y[1] + 0.5).abs() < 1e-5, "{y:?}");
    }

    #[test]
    fn bad_arguments_are_errors() {
        let (a, b, c) = double_integrator();
        let model = StateSpaceModel::new(&a, &b, &c, None, H).unwrap();
        let lqg = |weights, noise: &WhiteNoise, r: &[f64]| {
            StateSpaceLqg::new(model.clone(), Discretisation::ForwardEuler, weights, noise, r).err()
        };
        assert!(matches!(lqg(WEIGHTS, &white(2, 1), &[1.0, 0.0]), Some(DesignError::Length { .. })));
        assert!(matches!(lqg(WEIGHTS, &white(1, 1), &[1.0]), Some(DesignError::Length { .. })));
        let silent = WhiteNoise { process_sigma: vec![0.05; 2], observation_sigma: vec![0.0] };
        assert!(matches!(lqg(WEIGHTS, &silent, &[1.0]), Some(DesignError::Sigma { index: 0, .. })));
        let free = TrackingWeights { input: 0.0, ..WEIGHTS };
        assert!(matches!(lqg(free, &white(2, 1), &[1.0]), Some(DesignError::Weights(_))));
        assert!(matches!(StateSpaceModel::new(&a, &b, &c, None, 0.0), Err(DesignError::SampleTime(_))));
        let ragged = [vec![0.0, 1.0], vec![0.0]];
        assert!(matches!(StateSpaceModel::new(&ragged, &b, &c, None, H), Err(DesignError::Plant(_))));
        // Two outputs to hold with one input: no stabilising integral action.
        let model = StateSpaceModel::new(&[vec![-1.0]], &[vec![1.0]], &[vec![1.0], vec![2.0]], None, H).unwrap();
        let error =
            StateSpaceLqg::new(model, Discretisation::ForwardEuler, WEIGHTS, &white(1, 2), &[1.0, 2.0]).unwrap_err();
        assert!(
            matches!(error, DesignError::Riccati { part: "LQR", .. } | DesignError::NotStabilising { part: "LQR", .. }),
            "{error}"
        );
    }
}
