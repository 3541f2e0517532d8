//! The linear time-invariant plant (generative process) of eq. 5.1,
//!
//! ```text
//! x' = A x + B u + w,     y = C x + D u + z,
//! ```
//!
//! integrated by forward Euler as in listings B.9 and B.10:
//! `x_{k+1} = x_k + dt·(A x_k + B u_k + w_k)`, with the output of step `k`
//! read from `x_k` before the update. `D` is optional and zero by default,
//! as in the thesis.
//!
//! [`LtiPlant::with_integration`]`(PlantIntegration::Zoh)` advances it by
//! the exact zero-order-hold discretisation instead,
//! `x_{k+1} = e^{A dt} x_k + Γ (B u_k + w_k)` with `Γ = ∫₀^dt e^{Aτ} dτ`:
//! the input and the process-noise sample are both held over the sample,
//! so the noise enters through Γ as `B u` does (forward Euler's `dt·w_k` is
//! its first-order term). Γ comes from the exponential of the augmented
//! matrix `[[A dt, I dt], [0, 0]]` (`activeinf_runtime::exponential`), formed
//! once per time step, and `e^{A dt} = I + ΓA`; stiff plants
//! (`|λ| dt > 2`) that forward Euler cannot step stay exact.
//!
//! Matrices are given as rows (`Vec<Vec<f64>>`) and stored densely, row-major:
//! plants here have a handful of states, where dense loops beat any
//! structure. With `n` states, `m` inputs and `q` outputs the shapes are
//! `A: n×n`, `B: n×m`, `C: q×n`, `D: q×m`, `x0: n`.
//!
//! ```
//! use activeinf_sim::plant::LtiPlant;
//!
//! // A mass–spring–damper: position and velocity, force input, position output.
//! let mut plant = LtiPlant::new(
//!     vec![vec![0.0, 1.0], vec![-2.0, -3.0]],
//!     vec![vec![0.0], vec![1.0]],
//!     vec![vec![1.0, 0.0]],
//!     None,
//!     vec![1.0, 0.0],
//! )?;
//! let dt = 1e-3;
//! for _ in 0..1000 {
//!     let y = plant.output(&[0.5], &[0.0])?;
//!     assert!(y[0].is_finite());
//!     plant.advance(&[0.5], &[0.0, 0.0], dt)?;
//! }
//! assert!(plant.state()[0] < 1.0);
//! # Ok::<(), activeinf_sim::plant::PlantError>(())
//! ```

use core::fmt;
use std::vec::Vec;

use activeinf_exact::spec::{check_plant_shapes, PlantIntegration, SpecError};
use activeinf_runtime::exponential::{flow_integral_into, flow_scratch_len};

/// A dense row-major matrix.
#[derive(Debug, Clone, PartialEq)]
struct Dense {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Dense {
    /// Checks that the rows have equal length and finite entries. A matrix
    /// with no rows takes `cols_if_empty` columns, since it shows none.
    fn from_rows(name: &'static str, rows: Vec<Vec<f64>>, cols_if_empty: usize) -> Result<Self, PlantError> {
        let cols = rows.first().map_or(cols_if_empty, Vec::len);
        let mut data = Vec::with_capacity(rows.len() * cols);
        for (r, row) in rows.iter().enumerate() {
            if row.len() != cols {
                return Err(PlantError::Ragged { matrix: name, row: r, expected: cols, found: row.len() });
            }
            for (c, &value) in row.iter().enumerate() {
                if !value.is_finite() {
                    return Err(PlantError::NonFiniteMatrix { matrix: name, row: r, column: c, value });
                }
            }
            data.extend_from_slice(row);
        }
        Ok(Dense { rows: rows.len(), cols, data })
    }

    /// `Σ_c M[r][c] x[c]`, summed in column order.
    fn row_dot(&self, r: usize, x: &[f64]) -> f64 {
        let mut sum = 0.0;
        for (m, v) in self.data[r * self.cols..(r + 1) * self.cols].iter().zip(x) {
            sum += m * v;
        }
        sum
    }
}

/// A continuous-time LTI plant `x' = A x + B u + w`, `y = C x + D u + z`,
/// stepped by forward Euler or, with [`LtiPlant::with_integration`], by its
/// exact zero-order hold.
#[derive(Debug, Clone, PartialEq)]
pub struct LtiPlant {
    a: Dense,
    b: Dense,
    c: Dense,
    d: Option<Dense>,
    state: Vec<f64>,
    derivative: Vec<f64>,
    integration: PlantIntegration,
    /// Zero-order hold: the time step and its `Γ = ∫₀^dt e^{Aτ} dτ`.
    hold: Option<(f64, Dense)>,
}

impl LtiPlant {
    /// A plant from its matrices as rows and its initial state `x0`.
    ///
    /// The number of states `n` is the number of rows of `A`, the number of
    /// inputs `m` the row length of `B` and the number of outputs `q` the
    /// number of rows of `C`; `D = None` means `D = 0`. A plant without
    /// inputs has `n` empty rows in `B`.
    ///
    /// # Errors
    ///
    /// [`PlantError::Ragged`] when a matrix's rows differ in length,
    /// [`PlantError::Spec`] when `A` is empty or a matrix has the wrong
    /// number of rows or columns (the rules of
    /// [`activeinf_exact::spec::check_plant_shapes`]),
    /// [`PlantError::VectorLength`] when `x0` does not have `n` entries, and
    /// [`PlantError::NonFiniteMatrix`] / [`PlantError::NonFiniteState`] for
    /// an infinite or NaN entry.
    pub fn new(
        a: Vec<Vec<f64>>,
        b: Vec<Vec<f64>>,
        c: Vec<Vec<f64>>,
        d: Option<Vec<Vec<f64>>>,
        x0: Vec<f64>,
    ) -> Result<Self, PlantError> {
        let n = a.len();
        let a = Dense::from_rows("A", a, n)?;
        let b = Dense::from_rows("B", b, 0)?;
        let c = Dense::from_rows("C", c, n)?;
        let d = d.map(|d| Dense::from_rows("D", d, b.cols)).transpose()?;
        let shape = |m: &Dense| (m.rows, m.cols);
        if let Some(error) =
            check_plant_shapes(shape(&a), shape(&b), shape(&c), d.as_ref().map(shape)).into_iter().next()
        {
            return Err(PlantError::Spec(error));
        }
        check_length("x0", &x0, n, "state")?;
        check_finite("x0", &x0)?;
        Ok(LtiPlant {
            a,
            b,
            c,
            d,
            state: x0,
            derivative: std::vec![0.0; n],
            integration: PlantIntegration::Euler,
            hold: None,
        })
    }

    /// The same plant advanced by `integration` (forward Euler by default).
    pub fn with_integration(mut self, integration: PlantIntegration) -> Self {
        self.integration = integration;
        self.hold = None;
        self
    }

    /// How [`advance`](Self::advance) integrates.
    pub fn integration(&self) -> PlantIntegration {
        self.integration
    }

    /// Number of states `n`.
    pub fn states(&self) -> usize {
        self.a.rows
    }

    /// Number of inputs `m`.
    pub fn inputs(&self) -> usize {
        self.b.cols
    }

    /// Number of outputs `q`.
    pub fn outputs(&self) -> usize {
        self.c.rows
    }

    /// The current state `x_k`.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// Replaces the state, e.g. to restart a run.
    ///
    /// # Errors
    ///
    /// [`PlantError::VectorLength`] when `x` does not have one entry per
    /// state, [`PlantError::NonFiniteState`] when an entry is not finite.
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), PlantError> {
        check_length("x", x, self.states(), "state")?;
        check_finite("x", x)?;
        self.state.copy_from_slice(x);
        Ok(())
    }

    /// The output `y_k = C x_k + D u_k + z_k` at the current state.
    ///
    /// # Errors
    ///
    /// [`PlantError::VectorLength`] when `u` does not have one entry per
    /// input or `z` one per output (`u` is checked even when `D` is zero).
    pub fn output(&self, u: &[f64], z: &[f64]) -> Result<Vec<f64>, PlantError> {
        let mut y = std::vec![0.0; self.outputs()];
        self.output_into(u, z, &mut y)?;
        Ok(y)
    }

    /// [`output`](Self::output) into a caller's buffer, without allocating.
    ///
    /// # Errors
    ///
    /// As [`output`](Self::output), and [`PlantError::VectorLength`] when `y`
    /// does not have one entry per output.
    pub fn output_into(&self, u: &[f64], z: &[f64], y: &mut [f64]) -> Result<(), PlantError> {
        check_length("u", u, self.inputs(), "input")?;
        check_length("z", z, self.outputs(), "output")?;
        check_length("y", y, self.outputs(), "output")?;
        for (r, (y, z)) in y.iter_mut().zip(z).enumerate() {
            let feedthrough = self.d.as_ref().map_or(0.0, |d| d.row_dot(r, u));
            *y = self.c.row_dot(r, &self.state) + feedthrough + z;
        }
        Ok(())
    }

    /// The state derivative `x' = A x_k + B u_k + w_k` at the current state
    /// (listing B.10's `x_dot`), into `x_dot`.
    ///
    /// # Errors
    ///
    /// [`PlantError::VectorLength`] when `u` does not have one entry per
    /// input, or `w` or `x_dot` one per state.
    pub fn derivative_into(&self, u: &[f64], w: &[f64], x_dot: &mut [f64]) -> Result<(), PlantError> {
        check_length("u", u, self.inputs(), "input")?;
        check_length("w", w, self.states(), "state")?;
        check_length("x_dot", x_dot, self.states(), "state")?;
        for (r, (x_dot, w)) in x_dot.iter_mut().zip(w).enumerate() {
            *x_dot = self.a.row_dot(r, &self.state) + self.b.row_dot(r, u) + w;
        }
        Ok(())
    }

    /// One step: forward Euler, `x_{k+1} = x_k + dt·(A x_k + B u_k + w_k)`,
    /// or with [`PlantIntegration::Zoh`] `x_{k+1} = e^{A dt} x_k + Γ (B u_k + w_k)`.
    ///
    /// # Errors
    ///
    /// [`PlantError::TimeStep`] when `dt` is not positive and finite, and
    /// those of [`derivative_into`](Self::derivative_into); the state is
    /// unchanged on error.
    pub fn advance(&mut self, u: &[f64], w: &[f64], dt: f64) -> Result<(), PlantError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PlantError::TimeStep { dt });
        }
        // The whole derivative is needed before any state entry changes.
        let mut x_dot = core::mem::take(&mut self.derivative);
        let result = self.derivative_into(u, w, &mut x_dot);
        if result.is_ok() {
            match self.integration {
                PlantIntegration::Euler => {
                    for (x, v) in self.state.iter_mut().zip(&x_dot) {
                        *x += v * dt;
                    }
                }
                PlantIntegration::Zoh => self.hold_step(&x_dot, dt),
            }
        }
        self.derivative = x_dot;
        result
    }

    /// `x ← e^{A dt} x + Γ (B u + w) = x + Γ x'`, with `x' = A x + B u + w`
    /// in `x_dot` (since `e^{A dt} = I + ΓA`).
    fn hold_step(&mut self, x_dot: &[f64], dt: f64) {
        let n = self.states();
        if !matches!(&self.hold, Some((step, _)) if *step == dt) {
            let mut gamma = std::vec![0.0; n * n];
            let mut scratch = std::vec![0.0; flow_scratch_len(n)];
            flow_integral_into(&self.a.data, n, dt, &mut gamma, &mut scratch);
            self.hold = Some((dt, Dense { rows: n, cols: n, data: gamma }));
        }
        let Some((_, gamma)) = &self.hold else { return };
        for r in 0..n {
            self.state[r] += gamma.row_dot(r, x_dot);
        }
    }
}

fn check_length(vector: &'static str, v: &[f64], expected: usize, per: &'static str) -> Result<(), PlantError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(PlantError::VectorLength { vector, expected, found: v.len(), per })
    }
}

fn check_finite(vector: &'static str, v: &[f64]) -> Result<(), PlantError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(PlantError::NonFiniteState { vector, index, value: v[index] }),
        None => Ok(()),
    }
}

/// Why a plant could not be built or stepped.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlantError {
    /// A shape the specification's checker refuses: `A` empty or not
    /// square, `B`, `C` or `D` not matching it.
    Spec(SpecError),
    /// A matrix row whose length differs from the first row's.
    Ragged {
        /// `"A"`, `"B"`, `"C"` or `"D"`.
        matrix: &'static str,
        /// Index of the row (from 0).
        row: usize,
        /// Length of the first row.
        expected: usize,
        /// Length of this row.
        found: usize,
    },
    /// A vector of the wrong length.
    VectorLength {
        /// `"x0"`, `"x"`, `"u"`, `"w"`, `"z"`, `"y"` or `"x_dot"`.
        vector: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        found: usize,
        /// What each entry stands for.
        per: &'static str,
    },
    /// An infinite or NaN matrix entry.
    NonFiniteMatrix {
        /// `"A"`, `"B"`, `"C"` or `"D"`.
        matrix: &'static str,
        /// Row of the entry (from 0).
        row: usize,
        /// Column of the entry (from 0).
        column: usize,
        /// The entry.
        value: f64,
    },
    /// An infinite or NaN state entry.
    NonFiniteState {
        /// `"x0"` or `"x"`.
        vector: &'static str,
        /// Index of the entry (from 0).
        index: usize,
        /// The entry.
        value: f64,
    },
    /// A time step that is not positive and finite.
    TimeStep {
        /// The value given.
        dt: f64,
    },
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlantError::Spec(error) => write!(f, "{error}"),
            PlantError::Ragged { matrix, row, expected, found } => write!(
                f,
                "{matrix}[{row}] has {} but {matrix}[0] has {expected}: all rows of {matrix} must be equally long",
                Count(*found, "entry", "entries")
            ),
            PlantError::VectorLength { vector, expected, found, per } => {
                write!(f, "{vector} has {}, expected {expected} (one per {per})", Count(*found, "entry", "entries"))
            }
            PlantError::NonFiniteMatrix { matrix, row, column, value } => {
                write!(f, "{matrix}[{row}][{column}] = {value}: matrix entries must be finite")
            }
            PlantError::NonFiniteState { vector, index, value } => {
                write!(f, "{vector}[{index}] = {value}: the state must be finite")
            }
            PlantError::TimeStep { dt } => write!(f, "dt = {dt}: the time step must be positive and finite"),
        }
    }
}

impl std::error::Error for PlantError {}

/// `n` with the noun in the right number.
struct Count(usize, &'static str, &'static str);

impl fmt::Display for Count {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let noun = if self.0 == 1 { self.1 } else { self.2 };
        write!(f, "{} {noun}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;
    use std::vec;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    #[test]
    fn scalar_plant_follows_its_euler_recursion() {
        let (a, b, c, d, dt) = (-2.0, 0.5, 3.0, 0.25, 0.01);
        let mut plant =
            LtiPlant::new(vec![vec![a]], vec![vec![b]], vec![vec![c]], Some(vec![vec![d]]), vec![1.5]).unwrap();
        let mut x = 1.5;
        for k in 0..500 {
            let u = (k as f64 * 0.1).sin();
            let w = 0.01 * (k as f64 * 0.37).cos();
            let z = 0.002 * k as f64;
            let y = plant.output(&[u], &[z]).unwrap();
            assert!(close(y[0], c * x + d * u + z), "k = {k}");
            plant.advance(&[u], &[w], dt).unwrap();
            x = (1.0 + a * dt) * x + dt * (b * u + w);
            assert!(close(plant.state()[0], x), "k = {k}: {} vs {x}", plant.state()[0]);
        }
    }

    /// The zero-order hold steps a stiff scalar plant (a·dt = −11, where
    /// Euler's factor is −10) exactly: x_k = x* + e^{a k dt}(x₀ − x*).
    #[test]
    fn the_zero_order_hold_is_exact_for_a_stiff_scalar_plant() {
        let (a, b, u, x0, dt) = (-1.1e4, 2.0, 0.75, -1.0, 1e-3);
        let mut plant = LtiPlant::new(vec![vec![a]], vec![vec![b]], vec![vec![1.0]], None, vec![x0])
            .unwrap()
            .with_integration(PlantIntegration::Zoh);
        let fixed = -b * u / a;
        for k in 1..=5 {
            plant.advance(&[u], &[0.0], dt).unwrap();
            let expected = fixed + (a * dt * k as f64).exp() * (x0 - fixed);
            assert!((plant.state()[0] - expected).abs() < 1e-15, "k = {k}: {} vs {expected}", plant.state()[0]);
        }
    }

    /// A harmonic oscillator x'' = −ω²x under the hold: a rotation by ωh per
    /// step, and a held force f adds Γ B f with its closed form.
    #[test]
    fn the_zero_order_hold_of_an_oscillator_is_its_rotation() {
        let (omega, dt, f) = (3.0f64, 0.1, 0.5);
        let mut plant = LtiPlant::new(
            vec![vec![0.0, 1.0], vec![-omega * omega, 0.0]],
            vec![vec![0.0], vec![1.0]],
            vec![vec![1.0, 0.0]],
            None,
            vec![1.0, 0.0],
        )
        .unwrap()
        .with_integration(PlantIntegration::Zoh);
        plant.advance(&[f], &[0.0, 0.0], dt).unwrap();
        let (c, s) = ((omega * dt).cos(), (omega * dt).sin());
        // Free response [c, −ω s], forced response from rest [f(1 − c)/ω², f s/ω].
        let expected = [c + f * (1.0 - c) / (omega * omega), -omega * s + f * s / omega];
        for (x, e) in plant.state().iter().zip(expected) {
            assert!((x - e).abs() < 1e-14, "{:?} vs {expected:?}", plant.state());
        }
    }

    #[test]
    fn scalar_plant_matches_closed_form_for_constant_input() {
        // x_k = x* + (1 + a·dt)^k (x_0 − x*) with x* = −b·u/a.
        let (a, b, u, x0, dt) = (-4.0, 2.0, 0.75, -1.0, 0.05);
        let mut plant = LtiPlant::new(vec![vec![a]], vec![vec![b]], vec![vec![1.0]], None, vec![x0]).unwrap();
        let fixed = -b * u / a;
        for k in 1..=60 {
            plant.advance(&[u], &[0.0], dt).unwrap();
            let expected = fixed + (1.0 + a * dt).powi(k) * (x0 - fixed);
            assert!(close(plant.state()[0], expected), "k = {k}");
        }
    }

    #[test]
    fn two_state_plant_by_hand() {
        let mut plant = LtiPlant::new(
            vec![vec![0.0, 1.0], vec![-2.0, -3.0]],
            vec![vec![0.0], vec![1.0]],
            vec![vec![1.0, 0.0], vec![0.0, 2.0]],
            Some(vec![vec![0.5], vec![0.0]]),
            vec![1.0, 0.0],
        )
        .unwrap();
        assert_eq!((plant.states(), plant.inputs(), plant.outputs()), (2, 1, 2));
        let (u, w, z, dt) = ([2.0], [0.1, -0.2], [0.05, -0.05], 0.1);

        // y0 = [1 + 0.5·2 + 0.05, 2·0 − 0.05]
        let y = plant.output(&u, &z).unwrap();
        assert!(close(y[0], 2.05) && close(y[1], -0.05), "{y:?}");
        // x' = [0 + 0.1, −2 + 2 − 0.2] = [0.1, −0.2]; x1 = [1.01, −0.02]
        let mut x_dot = [0.0; 2];
        plant.derivative_into(&u, &w, &mut x_dot).unwrap();
        assert!(close(x_dot[0], 0.1) && close(x_dot[1], -0.2), "{x_dot:?}");
        plant.advance(&u, &w, dt).unwrap();
        assert!(close(plant.state()[0], 1.01) && close(plant.state()[1], -0.02), "{:?}", plant.state());

        // x' = [−0.02 + 0.1, −2.02 + 0.06 + 2 − 0.2] = [0.08, −0.16]; x2 = [1.018, −0.036]
        plant.advance(&u, &w, dt).unwrap();
        assert!(close(plant.state()[0], 1.018) && close(plant.state()[1], -0.036), "{:?}", plant.state());
        // y2 = [1.018 + 1 + 0.05, −0.072 − 0.05]
        let mut y = [0.0; 2];
        plant.output_into(&u, &z, &mut y).unwrap();
        assert!(close(y[0], 2.068) && close(y[1], -0.122), "{y:?}");
    }

    #[test]
    fn missing_d_means_no_feedthrough_and_no_inputs_is_allowed() {
        let plant = LtiPlant::new(vec![vec![-1.0]], vec![vec![2.0]], vec![vec![1.0]], None, vec![3.0]).unwrap();
        assert_eq!(plant.output(&[100.0], &[0.0]).unwrap(), vec![3.0]);
        let mut free = LtiPlant::new(vec![vec![-1.0]], vec![vec![]], vec![vec![1.0]], None, vec![1.0]).unwrap();
        assert_eq!(free.inputs(), 0);
        free.advance(&[], &[0.0], 0.5).unwrap();
        assert_eq!(free.state(), &[0.5]);
    }

    #[test]
    fn shapes_are_checked_with_clear_messages() {
        let a = || vec![vec![0.0, 1.0], vec![-2.0, -3.0]];
        let b = || vec![vec![0.0], vec![1.0]];
        let c = || vec![vec![1.0, 0.0]];
        let x0 = || vec![0.0, 0.0];
        let cases: Vec<(Result<LtiPlant, PlantError>, &str)> = vec![
            (LtiPlant::new(vec![], b(), c(), None, x0()), "A has no rows"),
            (
                LtiPlant::new(vec![vec![1.0, 2.0, 3.0], vec![1.0, 2.0, 3.0]], b(), c(), None, x0()),
                "A is 2 × 3, not square; expected n × n",
            ),
            (LtiPlant::new(vec![vec![0.0, 1.0], vec![2.0]], b(), c(), None, x0()), "A[1] has 1 entry but A[0] has 2"),
            (
                LtiPlant::new(a(), vec![vec![1.0]], c(), None, x0()),
                "B has 1 row but A has 2 states; expected 2 rows, one per state",
            ),
            (
                LtiPlant::new(a(), b(), vec![vec![1.0, 0.0, 0.0]], None, x0()),
                "C has 3 columns but A has 2 states; expected 2 columns, one per state",
            ),
            (
                LtiPlant::new(a(), b(), c(), Some(vec![vec![0.0], vec![0.0]]), x0()),
                "D is 2 × 1; expected q × l = 1 × 1",
            ),
            (LtiPlant::new(a(), b(), c(), Some(vec![vec![0.0, 0.0]]), x0()), "D is 1 × 2; expected q × l = 1 × 1"),
            (LtiPlant::new(a(), b(), c(), None, vec![0.0]), "x0 has 1 entry, expected 2 (one per state)"),
            (
                LtiPlant::new(a(), vec![vec![0.0], vec![f64::NAN]], c(), None, x0()),
                "B[1][0] = NaN: matrix entries must be finite",
            ),
            (LtiPlant::new(a(), b(), c(), None, vec![0.0, f64::INFINITY]), "x0[1] = inf: the state must be finite"),
        ];
        for (result, text) in cases {
            let error = result.unwrap_err();
            assert!(error.to_string().starts_with(text), "{error}");
        }
        let error = LtiPlant::new(a(), b(), vec![vec![1.0, 0.0, 0.0]], None, x0()).unwrap_err();
        assert!(matches!(error, PlantError::Spec(e) if e.key.as_str() == "plant.C"));
    }

    #[test]
    fn run_time_inputs_are_checked_and_leave_the_state_alone() {
        let mut plant = LtiPlant::new(vec![vec![-1.0]], vec![vec![1.0]], vec![vec![1.0]], None, vec![1.0]).unwrap();
        let errors = [
            plant.clone().advance(&[1.0, 2.0], &[0.0], 0.1).unwrap_err(),
            plant.clone().advance(&[1.0], &[], 0.1).unwrap_err(),
            plant.output(&[1.0], &[0.0, 0.0]).unwrap_err(),
            plant.output_into(&[1.0], &[0.0], &mut []).unwrap_err(),
            plant.set_state(&[f64::NAN]).unwrap_err(),
        ];
        let texts = [
            "u has 2 entries, expected 1 (one per input)",
            "w has 0 entries, expected 1 (one per state)",
            "z has 2 entries, expected 1 (one per output)",
            "y has 0 entries, expected 1 (one per output)",
            "x[0] = NaN: the state must be finite",
        ];
        for (error, text) in errors.iter().zip(texts) {
            assert_eq!(error.to_string(), text);
        }
        for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(matches!(plant.advance(&[1.0], &[0.0], dt), Err(PlantError::TimeStep { .. })), "dt = {dt}");
        }
        assert_eq!(
            PlantError::TimeStep { dt: -0.1 }.to_string(),
            "dt = -0.1: the time step must be positive and finite"
        );
        assert!(plant.advance(&[1.0, 2.0], &[0.0], 0.1).is_err());
        assert_eq!(plant.state(), &[1.0]);
        plant.set_state(&[2.0]).unwrap();
        assert_eq!(plant.state(), &[2.0]);
        let error: &dyn std::error::Error = &PlantError::TimeStep { dt: 0.0 };
        assert!(!error.to_string().is_empty());
    }
}
