//! Classical baselines for the first-order plants of thesis §5.3: a PID
//! controller and an LQG controller (steady-state Kalman filter plus LQR
//! with integral action, designed on the forward-Euler model [`EulerModel`]
//! with the Riccati solver [`dare`]), both implementing [`Controller`] and
//! only that (they have no belief, free energy or learning rates), so that
//! [`simulation::run_controller`](crate::simulation::run_controller) drives
//! them with exactly the plant, noise and one-sample delay
//! [`simulation::run`](crate::simulation::run) gives an Active Inference
//! agent. `docs/simulation.md` explains their timing, discretisation, scope
//! and Riccati solver; `docs/baselines.md` has the comparison.

use core::fmt;
use std::vec;
use std::vec::Vec;

use activeinf_runtime::agent::Controller;

/// The forward-Euler discretisation of a scalar plant `x' = a x + b u + w`,
/// `y = c x + z` at sample time `h`, as [`LtiPlant::advance`] steps it.
///
/// [`LtiPlant::advance`]: crate::plant::LtiPlant::advance
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerModel {
    /// Continuous-time A.
    pub a: f64,
    /// Continuous-time B (non-zero).
    pub b: f64,
    /// Output gain C (non-zero).
    pub c: f64,
    /// Sample time h > 0.
    pub h: f64,
}

impl EulerModel {
    /// The discrete state gain `1 + h a`.
    pub fn state_gain(&self) -> f64 {
        1.0 + self.h * self.a
    }

    /// The discrete input gain `h b`.
    pub fn input_gain(&self) -> f64 {
        self.h * self.b
    }

    /// The input that holds the state at `set_point` without noise:
    /// `a r + b u = 0`, so `u = −a r / b`.
    pub fn steady_input(&self, set_point: f64) -> f64 {
        -self.a * set_point / self.b
    }
}

/// Why a Riccati equation or a gain could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum RiccatiError {
    /// Slices do not match the stated sizes.
    Shape(&'static str),
    /// A matrix that must be inverted is singular (R not positive definite,
    /// or the iteration broke down).
    Singular,
    /// The doubling iteration did not settle: the pair is not stabilisable
    /// or the weights are not detectable.
    NotConverged,
}

impl fmt::Display for RiccatiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RiccatiError::Shape(what) => write!(f, "wrong size: {what}"),
            RiccatiError::Singular => f.write_str("a matrix to invert is singular"),
            RiccatiError::NotConverged => {
                f.write_str("the Riccati iteration did not converge (not stabilisable or not detectable)")
            }
        }
    }
}

impl std::error::Error for RiccatiError {}

/// A small dense row-major matrix; the sizes here are 1–3.
#[derive(Debug, Clone, PartialEq)]
struct Dense {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Dense {
    fn new(rows: usize, cols: usize, data: &[f64]) -> Self {
        Dense { rows, cols, data: data.to_vec() }
    }

    fn identity(n: usize) -> Self {
        let mut m = Dense { rows: n, cols: n, data: vec![0.0; n * n] };
        for i in 0..n {
            m.data[i * n + i] = 1.0;
        }
        m
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }

    fn t(&self) -> Dense {
        let mut out = Dense { rows: self.cols, cols: self.rows, data: vec![0.0; self.data.len()] };
        for i in 0..self.rows {
            for j in 0..self.cols {
                out.data[j * self.rows + i] = self.at(i, j);
            }
        }
        out
    }

    fn mul(&self, rhs: &Dense) -> Dense {
        debug_assert_eq!(self.cols, rhs.rows);
        let mut out = Dense { rows: self.rows, cols: rhs.cols, data: vec![0.0; self.rows * rhs.cols] };
        for i in 0..self.rows {
            for k in 0..self.cols {
                let a = self.at(i, k);
                for j in 0..rhs.cols {
                    out.data[i * rhs.cols + j] += a * rhs.at(k, j);
                }
            }
        }
        out
    }

    fn add(&self, rhs: &Dense) -> Dense {
        Dense { rows: self.rows, cols: self.cols, data: self.data.iter().zip(&rhs.data).map(|(a, b)| a + b).collect() }
    }

    fn sub(&self, rhs: &Dense) -> Dense {
        Dense { rows: self.rows, cols: self.cols, data: self.data.iter().zip(&rhs.data).map(|(a, b)| a - b).collect() }
    }

    fn norm(&self) -> f64 {
        self.data.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// The average of the matrix and its transpose: the iterates are
    /// symmetric in exact arithmetic, and keeping them so stops rounding
    /// from building up an antisymmetric part.
    fn symmetrised(&self) -> Dense {
        let t = self.t();
        Dense {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().zip(&t.data).map(|(a, b)| 0.5 * (a + b)).collect(),
        }
    }

    /// Gauss–Jordan elimination with partial pivoting.
    fn inverse(&self) -> Result<Dense, RiccatiError> {
        let n = self.rows;
        let mut a = self.clone();
        let mut inv = Dense::identity(n);
        let scale = self.data.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for col in 0..n {
            let pivot = (col..n).max_by(|&i, &j| a.at(i, col).abs().total_cmp(&a.at(j, col).abs())).unwrap_or(col);
            let p = a.at(pivot, col);
            // A pivot below rounding level of the largest entry means the
            // matrix is singular to working precision.
            if !p.is_finite() || p.abs() <= scale * f64::EPSILON * n as f64 {
                return Err(RiccatiError::Singular);
            }
            for j in 0..n {
                a.data.swap(col * n + j, pivot * n + j);
                inv.data.swap(col * n + j, pivot * n + j);
            }
            for j in 0..n {
                a.data[col * n + j] /= p;
                inv.data[col * n + j] /= p;
            }
            for i in 0..n {
                if i != col {
                    let factor = a.at(i, col);
                    if factor != 0.0 {
                        for j in 0..n {
                            a.data[i * n + j] -= factor * a.data[col * n + j];
                            inv.data[i * n + j] -= factor * inv.data[col * n + j];
                        }
                    }
                }
            }
        }
        Ok(inv)
    }
}

fn check(len: usize, rows: usize, cols: usize, what: &'static str) -> Result<(), RiccatiError> {
    if len == rows * cols {
        Ok(())
    } else {
        Err(RiccatiError::Shape(what))
    }
}

/// The stabilising solution P (n × n, row-major) of the discrete algebraic
/// Riccati equation
///
/// ```text
/// P = Q + FᵀPF − FᵀPG (R + GᵀPG)⁻¹ GᵀPF
/// ```
///
/// for `F` (n × n), `G` (n × m), `Q` (n × n, symmetric positive
/// semi-definite) and `R` (m × m, symmetric positive definite), all
/// row-major. This is the LQR equation; the Kalman filter's is the same with
/// `F → Aᵀ`, `G → Cᵀ` (see [`kalman_gain`]).
///
/// Solved by the doubling algorithm (structure-preserving doubling): with
/// `A₀ = F`, `S₀ = G R⁻¹ Gᵀ`, `H₀ = Q` and `W = I + S_k H_k`,
///
/// ```text
/// A_{k+1} = A_k W⁻¹ A_k
/// S_{k+1} = S_k + A_k W⁻¹ S_k A_kᵀ
/// H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k
/// ```
///
/// `H_k` equals the 2^k-th iterate of the fixed-point recursion
/// `P ← Q + FᵀPF − FᵀPG(R + GᵀPG)⁻¹GᵀPF` started at `P = Q`, so it converges
/// to the same fixed point, quadratically once the closed loop contracts.
/// Iteration stops when `H` changes by less than 10⁻¹⁴ of its norm.
///
/// # Errors
///
/// [`RiccatiError::Shape`] for slices of the wrong length,
/// [`RiccatiError::Singular`] if `R` or an intermediate `W` is singular,
/// [`RiccatiError::NotConverged`] if 64 doublings (2⁶⁴ plain iterations)
/// do not settle or the result is not finite. `(F, G)` must be
/// stabilisable and `(F, Q)` detectable: otherwise the iteration may also
/// settle on a solution that is not the stabilising one (e.g. `P = 0` for
/// `Q = 0` and an unstable `F`), which is not detected.
pub fn dare(f: &[f64], g: &[f64], q: &[f64], r: &[f64], n: usize, m: usize) -> Result<Vec<f64>, RiccatiError> {
    check(f.len(), n, n, "F must be n × n")?;
    check(g.len(), n, m, "G must be n × m")?;
    check(q.len(), n, n, "Q must be n × n")?;
    check(r.len(), m, m, "R must be m × m")?;
    let (f, g, q, r) = (Dense::new(n, n, f), Dense::new(n, m, g), Dense::new(n, n, q), Dense::new(m, m, r));
    let mut a = f;
    let mut s = g.mul(&r.inverse()?).mul(&g.t()).symmetrised();
    let mut h = q;
    let identity = Dense::identity(n);
    for _ in 0..64 {
        let w_inv = identity.add(&s.mul(&h)).inverse()?;
        let a_w = a.mul(&w_inv);
        let next_h = h.add(&a.t().mul(&h).mul(&w_inv).mul(&a)).symmetrised();
        let next_s = s.add(&a_w.mul(&s).mul(&a.t())).symmetrised();
        let next_a = a_w.mul(&a);
        let change = next_h.sub(&h).norm();
        let size = next_h.norm();
        if !size.is_finite() {
            return Err(RiccatiError::NotConverged);
        }
        h = next_h;
        s = next_s;
        a = next_a;
        if change <= 1e-14 * size {
            return Ok(h.data);
        }
    }
    Err(RiccatiError::NotConverged)
}

/// The LQR gain `L = (R + GᵀPG)⁻¹ GᵀPF` (m × n, row-major) of the control
/// law `v = −L z` minimising `Σ zᵀQz + vᵀRv` for `z_{k+1} = F z_k + G v_k`,
/// and the Riccati solution P it comes from ([`dare`]).
///
/// # Errors
///
/// Those of [`dare`].
pub fn lqr_gain(
    f: &[f64],
    g: &[f64],
    q: &[f64],
    r: &[f64],
    n: usize,
    m: usize,
) -> Result<(Vec<f64>, Vec<f64>), RiccatiError> {
    let p = dare(f, g, q, r, n, m)?;
    let (fm, gm, rm, pm) = (Dense::new(n, n, f), Dense::new(n, m, g), Dense::new(m, m, r), Dense::new(n, n, &p));
    let gt_p = gm.t().mul(&pm);
    let gain = rm.add(&gt_p.mul(&gm)).inverse()?.mul(&gt_p).mul(&fm);
    Ok((gain.data, p))
}

/// The steady-state Kalman filter for `x_{k+1} = A x_k + … + v_k`,
/// `y_k = C x_k + e_k` with white `v ~ N(0, Q)`, `e ~ N(0, R)`: the
/// measurement-update gain `K = P Cᵀ (C P Cᵀ + R)⁻¹` (n × q, row-major) and
/// the prior (one-step prediction) covariance P, which solves
/// `P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q`, the dual of the LQR
/// equation ([`dare`] with `Aᵀ`, `Cᵀ`).
///
/// # Errors
///
/// Those of [`dare`].
pub fn kalman_gain(
    a: &[f64],
    c: &[f64],
    q: &[f64],
    r: &[f64],
    n: usize,
    outputs: usize,
) -> Result<(Vec<f64>, Vec<f64>), RiccatiError> {
    check(a.len(), n, n, "A must be n × n")?;
    check(c.len(), outputs, n, "C must be q × n")?;
    let (am, cm) = (Dense::new(n, n, a), Dense::new(outputs, n, c));
    let p = dare(&am.t().data, &cm.t().data, q, r, n, outputs)?;
    let (pm, rm) = (Dense::new(n, n, &p), Dense::new(outputs, outputs, r));
    let p_ct = pm.mul(&cm.t());
    let gain = p_ct.mul(&cm.mul(&p_ct).add(&rm).inverse()?);
    Ok((gain.data, p))
}

/// Gains of [`Pid`], in the parallel form
/// `u = Kp e + Ki ∫e dt − Kd d(y_f)/dt`, `e = r − y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain Kp.
    pub proportional: f64,
    /// Integral gain Ki (1/s).
    pub integral: f64,
    /// Derivative gain Kd (s).
    pub derivative: f64,
    /// Time constant T_f ≥ 0 (s) of the first-order low-pass filter on the
    /// measurement the derivative acts on; 0 means no filter.
    pub filter_time: f64,
}

/// A discrete PID controller with the derivative on the filtered
/// measurement, so that a set-point change gives no derivative kick and
/// the derivative does not differentiate raw sample noise.
///
/// Per sample, with `e_k = r − y_k`:
///
/// ```text
/// y_f,k   = y_f,k−1 + h/(T_f + h) · (y_k − y_f,k−1)      (backward-Euler low-pass; y_f,0 = y_0)
/// I_{k+1} = I_k + h e_k
/// u_{k+1} = Kp e_k + Ki I_{k+1} − Kd (y_f,k − y_f,k−1)/h
/// ```
///
/// Without limits there is no saturation. With [`Pid::with_limits`] the
/// action is clamped into `[min, max]` and the integral is conditional
/// (anti-windup): a sample whose error would drive a saturated action
/// further past its limit is not integrated, so that the integral holds
/// what the loop needed when it reached the limit instead of growing while
/// the actuator cannot follow. The controller keeps no state estimate, so a
/// missing (or non-finite) sample cannot be predicted:
/// [`step_missing`](Controller::step_missing) holds the last action and
/// leaves the integral and the filter as they are. It has no divergence
/// check ([`fault`](Controller::fault) is always `None`).
#[derive(Debug, Clone)]
pub struct Pid {
    gains: PidGains,
    set_point: f64,
    h: f64,
    integral: f64,
    filtered: f64,
    derivative: f64,
    started: bool,
    action: f64,
    missing: u64,
    limits: Option<Saturation>,
}

/// An actuator's limits `[min, max]` for a baseline controller, and
/// whether the controller prevents wind-up of its integral.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    /// Lower limit.
    pub min: f64,
    /// Upper limit.
    pub max: f64,
    /// Conditional integration: skip the integration of an error that
    /// pushes a saturated action further out. `false` integrates always,
    /// for comparison (the classic wind-up).
    pub anti_windup: bool,
}

impl Saturation {
    /// `u` clamped into the limits, and whether the integration whose effect
    /// on `u` is `error_effect` should be skipped.
    fn apply(&self, u: f64, error_effect: f64) -> (f64, bool) {
        // Not `f64::clamp`, which panics on limits out of order.
        let clamped = u.max(self.min).min(self.max);
        let outward = (u > self.max && error_effect > 0.0) || (u < self.min && error_effect < 0.0);
        (clamped, self.anti_windup && outward)
    }
}

impl Pid {
    /// A controller for set point `set_point` at sample time `h`, with zero
    /// integral and initial action 0 (as the Active Inference agent starts).
    pub fn new(gains: PidGains, set_point: f64, h: f64) -> Self {
        Pid {
            gains,
            set_point,
            h,
            integral: 0.0,
            filtered: 0.0,
            derivative: 0.0,
            started: false,
            action: 0.0,
            missing: 0,
            limits: None,
        }
    }

    /// The same controller driving an actuator with these limits.
    pub fn with_limits(mut self, limits: Saturation) -> Self {
        self.limits = Some(limits);
        self
    }

    /// The gains in use.
    pub fn gains(&self) -> PidGains {
        self.gains
    }
}

impl Controller for Pid {
    fn outputs(&self) -> usize {
        1
    }

    fn inputs(&self) -> usize {
        1
    }

    /// Filters `y_k` and differentiates the filtered measurement, integrates
    /// the error, and writes `u_{k+1}`.
    fn step(&mut self, y: &[f64], action: &mut [f64]) {
        let y = y[0];
        if !y.is_finite() {
            return self.step_missing(action);
        }
        if self.started {
            let previous = self.filtered;
            self.filtered += self.h / (self.gains.filter_time + self.h) * (y - previous);
            self.derivative = (self.filtered - previous) / self.h;
        } else {
            // Starting the filter at the first sample avoids a derivative
            // spike from an assumed earlier value.
            self.filtered = y;
            self.derivative = 0.0;
            self.started = true;
        }
        let g = self.gains;
        let error = self.set_point - y;
        let integral = self.integral + self.h * error;
        let u = g.proportional * error + g.integral * integral - g.derivative * self.derivative;
        let (u, hold) = match self.limits {
            Some(limits) => limits.apply(u, g.integral * error),
            None => (u, false),
        };
        if !hold {
            self.integral = integral;
        }
        self.action = u;
        action[0] = u;
    }

    /// Holds the last action.
    fn step_missing(&mut self, action: &mut [f64]) {
        self.missing += 1;
        action[0] = self.action;
    }

    fn missing_samples(&self) -> u64 {
        self.missing
    }

    fn reset(&mut self) {
        let limits = self.limits;
        *self = Pid::new(self.gains, self.set_point, self.h);
        self.limits = limits;
    }
}

/// LQR weights of [`Lqg`] on the augmented state `[x − r, ξ]`, where ξ is
/// the integral of the measured tracking error, and on the input deviation
/// `u − u_ss`. Only their ratios matter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrWeights {
    /// Weight on `(x − r)²`.
    pub state: f64,
    /// Weight on `ξ²`.
    pub integral: f64,
    /// Weight on `(u − u_ss)²` (> 0).
    pub input: f64,
}

/// The noise model the Kalman filter of [`Lqg`] assumes: white process and
/// observation noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WhiteNoiseModel {
    /// Variance of the process noise `w_k` per sample (it enters the
    /// discrete model as `h w_k`, so the filter's process covariance is
    /// `h² · process_variance`).
    pub process_variance: f64,
    /// Variance of the observation noise `z_k` (> 0).
    pub observation_variance: f64,
}

impl WhiteNoiseModel {
    /// What a user who knows only the noise's standard deviations assumes:
    /// white noise of variance σ² in each channel. The smoothness of the
    /// actual (coloured) noise is ignored.
    pub fn from_sigma(process_sigma: f64, observation_sigma: f64) -> Self {
        WhiteNoiseModel { process_variance: process_sigma.powi(2), observation_variance: observation_sigma.powi(2) }
    }
}

/// Linear-quadratic-Gaussian control with integral action: a steady-state
/// Kalman filter designed for white noise on the [`EulerModel`], and an LQR
/// on the model augmented with the integral of the tracking error.
///
/// Per sample:
///
/// ```text
/// x̂_k      = x̂⁻_k + K (y_k − c x̂⁻_k)                      (measurement update)
/// ξ_{k+1}  = ξ_k + h (y_k − c r)                            (integral of the measured error)
/// x̂⁻_{k+1} = (1 + ha) x̂_k + hb u_k                         (prediction: u_k is known)
/// u_{k+1}  = u_ss − L_x (x̂⁻_{k+1} − r) − L_ξ ξ_{k+1}
/// ```
///
/// with the feedforward `u_ss = −a r / b`. The LQR is designed for the
/// augmented model `z = [x − r, ξ]`,
///
/// ```text
/// z_{k+1} = [[1 + ha, 0], [hc, 1]] z_k + [hb, 0]ᵀ (u_k − u_ss)
/// ```
///
/// and applied to the one-step prediction, which is the certainty-equivalent
/// optimum under the one-sample computation delay. The integral is of `y`,
/// not of the estimate, so that it removes a constant bias whether or not
/// the model is right. The initial estimate is x̂⁻₀ = 0 (the plant's known
/// initial state), ξ₀ = 0 and u₀ = 0.
///
/// [`estimate`](Lqg::estimate) is the filtered estimate x̂_k after the
/// [`step`](Controller::step) with `y_k`. The one-step prediction x̂⁻_k, which like
/// the Active Inference belief uses only `y_0 … y_{k−1}`, is
/// [`prediction`](Lqg::prediction).
///
/// A missing (or non-finite) sample skips the measurement update: the
/// filter runs on its prediction (x̂_k = x̂⁻_k) and the integral on the
/// predicted output `c x̂⁻_k`. It has no divergence check
/// ([`fault`](Controller::fault) is always `None`).
#[derive(Debug, Clone)]
pub struct Lqg {
    model: EulerModel,
    weights: LqrWeights,
    noise: WhiteNoiseModel,
    missing: u64,
    set_point: f64,
    steady_input: f64,
    kalman: f64,
    feedback: [f64; 2],
    prediction: f64,
    integral: f64,
    estimate: f64,
    action: f64,
    limits: Option<Saturation>,
}

impl Lqg {
    /// Designs the filter and the regulator.
    ///
    /// # Errors
    ///
    /// Those of [`dare`]: e.g. a zero input weight or observation variance.
    pub fn new(
        model: EulerModel,
        weights: LqrWeights,
        noise: WhiteNoiseModel,
        set_point: f64,
    ) -> Result<Self, RiccatiError> {
        let (a, g, h, c) = (model.state_gain(), model.input_gain(), model.h, model.c);
        let (kalman, _) =
            kalman_gain(&[a], &[c], &[h * h * noise.process_variance], &[noise.observation_variance], 1, 1)?;
        let f = [a, 0.0, h * c, 1.0];
        let (gain, _) = lqr_gain(&f, &[g, 0.0], &[weights.state, 0.0, 0.0, weights.integral], &[weights.input], 2, 1)?;
        Ok(Lqg {
            model,
            weights,
            noise,
            missing: 0,
            set_point,
            steady_input: model.steady_input(set_point),
            kalman: kalman[0],
            feedback: [gain[0], gain[1]],
            prediction: 0.0,
            integral: 0.0,
            estimate: 0.0,
            action: 0.0,
            limits: None,
        })
    }

    /// The same controller driving an actuator with these limits: the
    /// action is clamped, the prediction uses the clamped action the plant
    /// receives, and with `anti_windup` the integral ξ is not advanced by an
    /// error that pushes a saturated action further out (as in [`Pid`]).
    pub fn with_limits(mut self, limits: Saturation) -> Self {
        self.limits = Some(limits);
        self
    }

    /// The Kalman measurement-update gain K.
    pub fn kalman_gain(&self) -> f64 {
        self.kalman
    }

    /// The LQR gains `[L_x, L_ξ]`.
    pub fn feedback_gain(&self) -> [f64; 2] {
        self.feedback
    }

    /// The one-step prediction x̂⁻_k (before the measurement update with
    /// `y_k`).
    pub fn prediction(&self) -> f64 {
        self.prediction
    }

    /// The filtered estimate x̂_k after the measurement update with `y_k`.
    pub fn estimate(&self) -> f64 {
        self.estimate
    }
}

impl Controller for Lqg {
    fn outputs(&self) -> usize {
        1
    }

    fn inputs(&self) -> usize {
        1
    }

    /// The measurement update with `y_k`, the integral, the prediction
    /// x̂⁻_{k+1} and `u_{k+1}`.
    fn step(&mut self, y: &[f64], action: &mut [f64]) {
        let y = y[0];
        if !y.is_finite() {
            return self.step_missing(action);
        }
        self.advance(Some(y), action);
    }

    /// The prediction in place of the measurement update.
    fn step_missing(&mut self, action: &mut [f64]) {
        self.missing += 1;
        self.advance(None, action);
    }

    fn missing_samples(&self) -> u64 {
        self.missing
    }

    fn reset(&mut self) {
        // The design succeeded once with these very inputs.
        if let Ok(fresh) = Lqg::new(self.model, self.weights, self.noise, self.set_point) {
            let limits = self.limits;
            *self = fresh;
            self.limits = limits;
        }
    }
}

impl Lqg {
    /// One sample with the measurement `y`, or without one.
    fn advance(&mut self, y: Option<f64>, action: &mut [f64]) {
        let m = &self.model;
        let r = self.set_point;
        let y = match y {
            Some(y) => {
                self.estimate = self.prediction + self.kalman * (y - m.c * self.prediction);
                y
            }
            None => {
                self.estimate = self.prediction;
                m.c * self.prediction
            }
        };
        let step = m.h * (y - m.c * r);
        let integral = self.integral + step;
        self.prediction = m.state_gain() * self.estimate + m.input_gain() * self.action;
        let u = self.steady_input - self.feedback[0] * (self.prediction - r) - self.feedback[1] * integral;
        let (u, hold) = match self.limits {
            Some(limits) => limits.apply(u, -self.feedback[1] * step),
            None => (u, false),
        };
        if !hold {
            self.integral = integral;
        }
        self.action = u;
        action[0] = self.action;
    }
}

/// A metric over the samples at or after the settling time, and over the
/// whole run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Windowed {
    /// Over `t ≥ settling time`.
    pub settled: f64,
    /// Over every sample.
    pub full: f64,
}

/// Scores of one run (first state, first input).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunMetrics {
    /// RMSE of `x` against the set point.
    pub tracking: Windowed,
    /// RMSE of the estimate against `x`, if one was given.
    pub estimate: Option<Windowed>,
    /// RMS of the applied action `u`.
    pub effort: Windowed,
    /// Total variation `Σ |u_k − u_{k−1}|` of the applied action, a measure
    /// of chattering (summed over the window, not per second).
    pub variation: Windowed,
    /// Largest `|u|`: what an actuator would have to deliver.
    pub peak: Windowed,
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = values.fold((0.0, 0usize), |(s, c), v| (s + v * v, c + 1));
    if count == 0 {
        f64::NAN
    } else {
        (sum / count as f64).sqrt()
    }
}

/// Scores a run of [`simulation::run`](crate::simulation::run) or
/// [`simulation::run_controller`](crate::simulation::run_controller) on its
/// recorded state (first entry), the applied action (first entry of each
/// action row, i.e. `u_k`) and, if given, an estimate series aligned with
/// the state rows (e.g. the first belief entry). `settling_time` is in
/// seconds. A run that diverged is scored over the samples it has; callers
/// should report divergence instead.
pub fn run_metrics(
    t: &crate::simulation::Trajectory,
    set_point: f64,
    settling_time: f64,
    estimate: Option<&[f64]>,
) -> RunMetrics {
    let x: Vec<f64> = t.state.column(0).collect();
    let u: Vec<f64> = t.action.column(0).collect();
    let first = ((settling_time / t.dt).round() as usize).min(x.len());
    let windowed = |f: &dyn Fn(usize) -> f64| Windowed { settled: f(first), full: f(0) };
    let tracking = windowed(&|from| rms(x[from..].iter().map(|v| v - set_point)));
    let estimate = estimate.map(|e| windowed(&|from| rms(e[from..x.len()].iter().zip(&x[from..]).map(|(m, v)| m - v))));
    let effort = windowed(&|from| rms(u[from..].iter().copied()));
    let variation = windowed(&|from| u[from.min(u.len())..].windows(2).map(|w| (w[1] - w[0]).abs()).sum());
    let peak = windowed(&|from| u[from.min(u.len())..].iter().fold(0.0, |m: f64, v| m.max(v.abs())));
    RunMetrics { tracking, estimate, effort, variation, peak }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::NoiseSignal;
    use crate::plant::LtiPlant;
    use crate::simulation::{run_controller, RunSettings, Scenario, SimulationError, Trajectory};
    use activeinf_exact::parse_rational;
    use std::boxed::Box;

    const H: f64 = 1e-3;
    const MODEL: EulerModel = EulerModel { a: -1.0, b: 1.0, c: 1.0, h: H };

    /// The positive root of the scalar DARE
    /// `P = q + f²P − f²g²P²/(r + g²P)`, i.e. of
    /// `g²P² + (r(1 − f²) − q g²) P − q r = 0`.
    fn scalar_dare(f: f64, g: f64, q: f64, r: f64) -> f64 {
        let b = r * (1.0 - f * f) - q * g * g;
        // The form without cancellation when b > 0 (here b ≈ 2·10⁻³ r).
        let disc = (b * b + 4.0 * g * g * q * r).sqrt();
        if b > 0.0 {
            2.0 * q * r / (b + disc)
        } else {
            (disc - b) / (2.0 * g * g)
        }
    }

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }

    #[test]
    fn kalman_riccati_matches_the_scalar_closed_form() {
        // The filter of table 5.1's noise under the white-noise assumption,
        // and a few others across the range of gains.
        let a = MODEL.state_gain();
        for (q, r) in [(H * H * 0.0025, 0.0025), (1e-4, 0.0025), (1.0, 0.01), (1e-12, 1.0)] {
            let (k, p) = kalman_gain(&[a], &[1.0], &[q], &[r], 1, 1).unwrap();
            let expected = scalar_dare(a, 1.0, q, r);
            assert!(relative(p[0], expected) < 1e-10, "q = {q}, r = {r}: P = {} vs {expected}", p[0]);
            assert!(relative(k[0], expected / (expected + r)) < 1e-10);
            // P is a fixed point of the plain recursion too.
            let step = a * a * p[0] - (a * p[0]).powi(2) / (p[0] + r) + q;
            assert!(relative(step, p[0]) < 1e-10);
        }
    }

    #[test]
    fn lqr_gain_matches_the_scalar_closed_form() {
        let (f, g) = (MODEL.state_gain(), MODEL.input_gain());
        for (q, r) in [(1.0, 1.0), (100.0, 1e-3), (1e-3, 1.0), (1e6, 1.0)] {
            let (l, p) = lqr_gain(&[f], &[g], &[q], &[r], 1, 1).unwrap();
            let expected = scalar_dare(f, g, q, r);
            assert!(relative(p[0], expected) < 1e-10, "q = {q}, r = {r}: P = {} vs {expected}", p[0]);
            assert!(relative(l[0], f * g * expected / (r + g * g * expected)) < 1e-10);
        }
    }

    #[test]
    fn augmented_lqr_satisfies_its_riccati_equation_and_stabilises() {
        let f = [MODEL.state_gain(), 0.0, H, 1.0];
        let g = [MODEL.input_gain(), 0.0];
        let q = [10.0, 0.0, 0.0, 100.0];
        let (l, p) = lqr_gain(&f, &g, &q, &[1.0], 2, 1).unwrap();
        let (fm, gm, pm) = (Dense::new(2, 2, &f), Dense::new(2, 1, &g), Dense::new(2, 2, &p));
        let gt_p = gm.t().mul(&pm);
        let inner = 1.0 + gt_p.mul(&gm).data[0];
        let correction = fm.t().mul(&gt_p.t()).mul(&gt_p.mul(&fm));
        let rhs: Vec<f64> = Dense::new(2, 2, &q)
            .add(&fm.t().mul(&pm).mul(&fm))
            .data
            .iter()
            .zip(&correction.data)
            .map(|(a, c)| a - c / inner)
            .collect();
        for (lhs, rhs) in p.iter().zip(&rhs) {
            assert!((lhs - rhs).abs() <= 1e-9 * pm.norm(), "{p:?} vs {rhs:?}");
        }
        // Closed loop F − G L: both eigenvalues inside the unit circle
        // (trace and determinant of a real 2 × 2 matrix, Jury's test).
        let cl = fm.sub(&gm.mul(&Dense::new(1, 2, &l)));
        let (tr, det) = (cl.at(0, 0) + cl.at(1, 1), cl.at(0, 0) * cl.at(1, 1) - cl.at(0, 1) * cl.at(1, 0));
        assert!(det.abs() < 1.0 && tr.abs() < 1.0 + det, "trace {tr}, determinant {det}");
    }

    #[test]
    fn singular_input_weight_is_an_error() {
        assert_eq!(lqr_gain(&[1.0], &[1.0], &[1.0], &[0.0], 1, 1), Err(RiccatiError::Singular));
        assert!(matches!(dare(&[1.0], &[1.0], &[1.0], &[1.0, 0.0], 1, 1), Err(RiccatiError::Shape(_))));
    }

    fn noise_free_in(
        scenario: Scenario,
        controller: &mut dyn Controller,
        seconds: f64,
    ) -> Result<Trajectory, SimulationError> {
        let steps = (seconds / H).round() as usize + 1;
        let plant = LtiPlant::new(vec![vec![-1.0]], vec![vec![1.0]], vec![vec![1.0]], None, vec![0.0]).unwrap();
        let zeros = NoiseSignal::from_sample_major(1, vec![0.0; steps]).unwrap();
        let settings = RunSettings {
            scenario,
            steps,
            sample_time: parse_rational("0.001").unwrap(),
            accuracy: 1,
            divergence_bound: 1e6,
            action_delivery: Default::default(),
            input_limits: None,
            faults: Default::default(),
        };
        run_controller(controller, &plant, &zeros, &zeros, &settings)
    }

    fn noise_free(controller: &mut dyn Controller, seconds: f64) -> Trajectory {
        noise_free_in(Scenario::Online, controller, seconds).unwrap()
    }

    #[test]
    fn a_controller_runs_on_line_and_records_no_belief() {
        let t = noise_free(&mut pid(), 0.01);
        assert_eq!((t.state.len(), t.action.len(), t.output.len()), (11, 11, 11));
        assert_eq!((t.belief.len(), t.free_energy.len()), (0, 0));
        assert_eq!(t.action.row(0), [0.0], "the plant holds u = 0 until the first step");
        let generalised = noise_free_in(Scenario::GeneralisedPlantLimited, &mut pid(), 0.01);
        assert!(matches!(generalised, Err(SimulationError::Settings(_))));
    }

    fn pid() -> Pid {
        Pid::new(PidGains { proportional: 2.0, integral: 4.0, derivative: 0.05, filter_time: 0.01 }, 2.0, H)
    }

    fn lqg() -> Lqg {
        Lqg::new(
            MODEL,
            LqrWeights { state: 10.0, integral: 100.0, input: 1.0 },
            WhiteNoiseModel::from_sigma(0.05, 0.05),
            2.0,
        )
        .unwrap()
    }

    /// Largest `|x − r|` and `|u − u_ss|` over the samples at or after `from` seconds.
    fn deviation(t: &Trajectory, from: f64) -> f64 {
        let first = (from / H).round() as usize;
        (first..t.state.len())
            .map(|k| (t.state.row(k)[0] - 2.0).abs().max((t.action.row(k)[0] - 2.0).abs()))
            .fold(0.0, f64::max)
    }

    #[test]
    fn pid_reaches_the_set_point_without_steady_state_error() {
        let t = noise_free(&mut pid(), 30.0);
        assert!(t.divergence.is_none());
        let x_end = t.state.row(t.state.len() - 1)[0];
        assert!((x_end - 2.0).abs() < 1e-9, "x(30 s) = {x_end}");
        // Zero error also means the integral alone holds u = u_ss = 2.
        let u_end = t.action.row(t.action.len() - 1)[0];
        assert!((u_end - 2.0).abs() < 1e-9, "u(30 s) = {u_end}");
    }

    /// One noise-free sample period of the on-line loop (as
    /// `simulation::run_controller` steps it) from the plant state `x` and
    /// the action `u` the plant holds: the controller reads `y = c x`, the
    /// plant advances with `u`. Returns `x_{k+1}` and `u_{k+1}`.
    fn period(x: f64, u: f64, controller: &mut dyn Controller) -> (f64, f64) {
        let mut next = [0.0];
        controller.step(&[MODEL.c * x], &mut next);
        (MODEL.state_gain() * x + MODEL.input_gain() * u, next[0])
    }

    /// [`period`] on the joint state `[x, I, y_f, u]`.
    fn pid_period(gains: PidGains, state: &[f64]) -> Vec<f64> {
        let mut c = Pid::new(gains, 2.0, H);
        (c.integral, c.filtered, c.started) = (state[1], state[2], true);
        let (x, u) = period(state[0], state[3], &mut c);
        vec![x, c.integral, c.filtered, u]
    }

    /// [`period`] on the joint state `[x, x̂⁻, ξ, u]`.
    fn lqg_period(weights: LqrWeights, state: &[f64]) -> Vec<f64> {
        let mut c = Lqg::new(MODEL, weights, WhiteNoiseModel::from_sigma(0.05, 0.05), 2.0).unwrap();
        (c.prediction, c.integral, c.action) = (state[1], state[2], state[3]);
        let (x, u) = period(state[0], state[3], &mut c);
        vec![x, c.prediction, c.integral, u]
    }

    /// The linear part M of an affine map on R⁴: column i is `f(e_i) − f(0)`.
    fn linear_part(f: impl Fn(&[f64]) -> Vec<f64>) -> Dense {
        let origin = f(&[0.0; 4]);
        let mut m = Dense { rows: 4, cols: 4, data: vec![0.0; 16] };
        for i in 0..4 {
            let mut e = [0.0; 4];
            e[i] = 1.0;
            for (r, (a, b)) in f(&e).iter().zip(&origin).enumerate() {
                m.data[r * 4 + i] = a - b;
            }
        }
        m
    }

    /// Whether the spectral radius of `m` is below 1, decided by repeated
    /// squaring: `ρ(M)^N ≤ ‖M^N‖`, so `‖M^N‖ < 1/2` for some `N = 2^k`
    /// proves it; growth past 10¹⁰⁰ or 2⁶⁰ periods without decay refutes it
    /// (for the purposes of these tests).
    fn contracts(m: &Dense) -> bool {
        let mut power = m.clone();
        for _ in 0..60 {
            let norm = power.norm();
            if norm < 0.5 {
                return true;
            }
            if !norm.is_finite() || norm > 1e100 {
                return false;
            }
            power = power.mul(&power);
        }
        false
    }

    #[test]
    fn every_closed_loop_is_stable_without_noise() {
        // The settings of these tests, and the tuned ones of docs/baselines.md.
        let tuned_pid =
            PidGains { proportional: 4.0, integral: 4.0, derivative: 0.05333333333333334, filter_time: 0.001 };
        let tuned_lqg = LqrWeights { state: 3333.3333333333335, integral: 3.7037037037037037, input: 1.0 };
        let limited_lqg = LqrWeights { state: 14.0625, integral: 0.0016, input: 1.0 };
        for gains in [pid().gains(), tuned_pid] {
            assert!(contracts(&linear_part(|s| pid_period(gains, s))), "{gains:?}");
        }
        for weights in [LqrWeights { state: 10.0, integral: 100.0, input: 1.0 }, tuned_lqg, limited_lqg] {
            assert!(contracts(&linear_part(|s| lqg_period(weights, s))), "{weights:?}");
        }
        // The test can fail: positive feedback is refuted.
        let wrong = PidGains { proportional: -5.0, ..tuned_pid };
        assert!(!contracts(&linear_part(|s| pid_period(wrong, s))));
        // And the simulated loops settle as the spectra say: the deviation
        // from (x, u) = (r, u_ss) shrinks by orders of magnitude, not merely
        // stays bounded.
        let controllers: [(&str, Box<dyn Controller>); 2] = [("PID", Box::new(pid())), ("LQG", Box::new(lqg()))];
        for (name, mut controller) in controllers {
            let t = noise_free(controller.as_mut(), 40.0);
            assert!(t.divergence.is_none(), "{name}");
            let (early, late) = (deviation(&t, 10.0), deviation(&t, 30.0));
            assert!(late < 1e-9 && late < 1e-3 * early.max(1e-300) + 1e-12, "{name}: {early:e} then {late:e}");
        }
    }

    #[test]
    fn lqg_estimate_converges_to_the_state_without_noise() {
        let mut controller = lqg();
        let t = noise_free(&mut controller, 30.0);
        let k = t.state.len() - 1;
        assert!((controller.estimate() - t.state.row(k)[0]).abs() < 1e-9);
        assert!((controller.prediction() - t.state.row(k)[0]).abs() < 1e-6);
    }

    #[test]
    fn metrics_of_a_known_series() {
        let mut controller = pid();
        let t = noise_free(&mut controller, 2.0);
        let x: Vec<f64> = t.state.column(0).collect();
        let shifted: Vec<f64> = x.iter().map(|v| v + 0.5).collect();
        let m = run_metrics(&t, 2.0, 1.0, Some(&shifted));
        let e = m.estimate.unwrap();
        assert!((e.settled - 0.5).abs() < 1e-12 && (e.full - 0.5).abs() < 1e-12);
        assert!(m.tracking.full > m.tracking.settled);
        let u: Vec<f64> = t.action.column(0).collect();
        let tv: f64 = u.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
        assert!((m.variation.full - tv).abs() < 1e-12);
        let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert_eq!(m.peak.full, peak);
        assert!(m.peak.settled <= peak);
    }

    #[test]
    fn a_missing_sample_holds_the_pid_action_and_predicts_for_the_lqg() {
        let mut u = [0.0];
        let mut c = pid();
        for y in [0.1, 0.2, 0.3] {
            c.step(&[y], &mut u);
        }
        let last = u;
        let before = std::format!("{c:?}");
        c.step(&[f64::NAN], &mut u);
        c.step_missing(&mut u);
        assert_eq!(u, last, "PID holds its action");
        assert_eq!(c.missing_samples(), 2);
        c.reset();
        assert_eq!(std::format!("{c:?}"), std::format!("{:?}", pid()), "reset gives a fresh controller");
        assert_ne!(std::format!("{c:?}"), before);

        // LQG without a measurement: x̂ = x̂⁻, and the integral runs on c x̂⁻.
        let mut c = lqg();
        for y in [0.1, 0.2, 0.3] {
            c.step(&[y], &mut u);
        }
        let prediction = c.prediction();
        let mut twin = c.clone();
        c.step(&[f64::INFINITY], &mut u);
        let mut v = [0.0];
        twin.step(&[MODEL.c * prediction], &mut v);
        assert_eq!((c.estimate(), u), (prediction, v), "a missing sample is the measurement the filter predicts");
        assert_eq!((c.missing_samples(), twin.missing_samples()), (1, 0));
        c.reset();
        assert_eq!(std::format!("{c:?}"), std::format!("{:?}", lqg()));
        assert!(c.fault().is_none() && c.try_step(&[f64::NAN], &mut u).is_err());
    }
}
