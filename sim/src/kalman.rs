//! Steady-state Kalman filters over a recorded data set: the white-noise
//! baseline the DEM observers are compared with.
//!
//! The design model is the exact zero-order-hold discretisation of
//! `x' = A x + B u + w`, the rule the simulated plant is stepped by
//! (`PlantIntegration::Zoh`): `x_{k+1} = F x_k + G u_k + Γ w_k` with
//! `Γ = ∫₀ʰ e^{Aτ} dτ`, `F = I + ΓA`, `G = ΓB`. The process-noise sample
//! is held over the sample as the input is, so a continuous σ_w per state
//! maps to the discrete covariance `Q = Γ diag(σ_w²) Γᵀ`, and the output
//! noise to `R = diag(σ_z²)` — the white-noise assumption: the filter takes
//! successive samples of w and z as independent, which coloured noise of
//! smoothness `s ≫ h` is not.
//!
//! The gain is that of the stationary prediction covariance, the solution
//! of the discrete algebraic Riccati equation by doubling
//! ([`crate::baselines::kalman_gain`]). The filter reports `x̂_{k|k}`, the
//! estimate after the measurement update with `y_k`:
//! `x̂_{k|k} = x̂⁻_k + L (y_k − C x̂⁻_k)`, `x̂⁻_{k+1} = F x̂_{k|k} + G u_k`,
//! from `x̂⁻_0 = 0`.
//!
//! For an unknown input the augmented-state filter estimates `[x; u]` with
//! the input a random walk, `u_{k+1} = u_k + ω_k`, `ω ~ N(0, q_u I)`.

use std::vec;
use std::vec::Vec;

use activeinf_runtime::exponential::{flow_integral_into, flow_scratch_len};

use crate::baselines::{kalman_gain, RiccatiError};

/// The zero-order-hold model `x_{k+1} = F x_k + G u_k + Γ w_k`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldModel {
    /// F = e^{Ah}, n × n.
    pub state: Vec<f64>,
    /// G = ΓB, n × l.
    pub input: Vec<f64>,
    /// Γ = ∫₀ʰ e^{Aτ} dτ, n × n.
    pub noise: Vec<f64>,
}

/// The zero-order-hold model of A (`n × n`) and B (`n × l`), row-major.
pub fn hold_model(a: &[f64], b: &[f64], n: usize, l: usize, h: f64) -> HoldModel {
    let mut gamma = vec![0.0; n * n];
    let mut scratch = vec![0.0; flow_scratch_len(n)];
    flow_integral_into(a, n, h, &mut gamma, &mut scratch);
    let state = (0..n * n)
        .map(|i| {
            let (r, c) = (i / n, i % n);
            f64::from(u8::from(r == c)) + (0..n).map(|k| gamma[r * n + k] * a[k * n + c]).sum::<f64>()
        })
        .collect();
    let input = (0..n * l).map(|i| (0..n).map(|k| gamma[(i / l) * n + k] * b[k * l + i % l]).sum()).collect();
    HoldModel { state, input, noise: gamma }
}

/// `Q = Γ diag(σ_w²) Γᵀ` and `R = diag(σ_z²)`: the white-noise covariances
/// of the hold model for per-channel standard deviations.
pub fn white_noise_covariances(model: &HoldModel, sigma_w: &[f64], sigma_z: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = sigma_w.len();
    let g = &model.noise;
    let q = (0..n * n)
        .map(|i| (0..n).map(|k| g[(i / n) * n + k] * sigma_w[k] * sigma_w[k] * g[(i % n) * n + k]).sum())
        .collect();
    let m = sigma_z.len();
    let r = (0..m * m).map(|i| if i / m == i % m { sigma_z[i / m] * sigma_z[i / m] } else { 0.0 }).collect();
    (q, r)
}

/// A steady-state Kalman filter `x_{k+1} = F x_k + G u_k + v_k`,
/// `y_k = C x_k + e_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyStateKalman {
    states: usize,
    inputs: usize,
    outputs: usize,
    state: Vec<f64>,
    input: Vec<f64>,
    output: Vec<f64>,
    gain: Vec<f64>,
    covariance: Vec<f64>,
}

impl SteadyStateKalman {
    /// The filter of `F` (`n × n`), `G` (`n × l`), `C` (`q × n`) with noise
    /// covariances `Q` (`n × n`) and `R` (`q × q`), row-major.
    pub fn new(
        f: &[f64],
        g: &[f64],
        c: &[f64],
        q: &[f64],
        r: &[f64],
        sizes: (usize, usize, usize),
    ) -> Result<Self, RiccatiError> {
        let (n, l, outputs) = sizes;
        if g.len() != n * l {
            return Err(RiccatiError::Shape("G must be n × l"));
        }
        let (gain, covariance) = kalman_gain(f, c, q, r, n, outputs)?;
        Ok(SteadyStateKalman {
            states: n,
            inputs: l,
            outputs,
            state: f.to_vec(),
            input: g.to_vec(),
            output: c.to_vec(),
            gain,
            covariance,
        })
    }

    /// The filter of the hold model of a plant, white-noise covariances
    /// from σ_w and σ_z scaled by `q_scale` and `r_scale`.
    pub fn for_plant(
        model: &HoldModel,
        c: &[f64],
        sigma_w: &[f64],
        sigma_z: &[f64],
        (q_scale, r_scale): (f64, f64),
    ) -> Result<Self, RiccatiError> {
        let (n, outputs) = (sigma_w.len(), sigma_z.len());
        let l = model.input.len() / n.max(1);
        let (mut q, mut r) = white_noise_covariances(model, sigma_w, sigma_z);
        q.iter_mut().for_each(|v| *v *= q_scale);
        r.iter_mut().for_each(|v| *v *= r_scale);
        SteadyStateKalman::new(&model.state, &model.input, c, &q, &r, (n, l, outputs))
    }

    /// The augmented-state filter of `[x; u]` for an unknown input: `F_a =
    /// [[F, G], [0, I]]`, `C_a = [C, 0]`, `Q_a = diag(Q, q_u I)`.
    pub fn augmented(
        model: &HoldModel,
        c: &[f64],
        sigma_w: &[f64],
        sigma_z: &[f64],
        input_walk_variance: f64,
        (q_scale, r_scale): (f64, f64),
    ) -> Result<Self, RiccatiError> {
        let (n, outputs) = (sigma_w.len(), sigma_z.len());
        let l = model.input.len() / n.max(1);
        let size = n + l;
        let (q, mut r) = white_noise_covariances(model, sigma_w, sigma_z);
        r.iter_mut().for_each(|v| *v *= r_scale);
        let mut f = vec![0.0; size * size];
        let mut qa = vec![0.0; size * size];
        for i in 0..n {
            for j in 0..n {
                f[i * size + j] = model.state[i * n + j];
                qa[i * size + j] = q[i * n + j] * q_scale;
            }
            for j in 0..l {
                f[i * size + n + j] = model.input[i * l + j];
            }
        }
        for j in 0..l {
            f[(n + j) * size + n + j] = 1.0;
            qa[(n + j) * size + n + j] = input_walk_variance * q_scale;
        }
        let mut ca = vec![0.0; outputs * size];
        for i in 0..outputs {
            ca[i * size..i * size + n].copy_from_slice(&c[i * n..(i + 1) * n]);
        }
        SteadyStateKalman::new(&f, &[], &ca, &qa, &r, (size, 0, outputs))
    }

    /// Number of states the filter estimates (n, or n + l when augmented).
    pub fn states(&self) -> usize {
        self.states
    }

    /// The measurement-update gain L (`n × q`, row-major).
    pub fn gain(&self) -> &[f64] {
        &self.gain
    }

    /// The stationary prediction covariance P (`n × n`, row-major).
    pub fn covariance(&self) -> &[f64] {
        &self.covariance
    }

    /// The estimates `x̂_{k|k}` of `count` samples of `y` (`count × q`) with
    /// the inputs `u` (`count × l`; ignored when the filter has none), row-major.
    /// A missing output (NaN) updates nothing: that channel's prediction stands.
    pub fn run(&self, count: usize, y: &[f64], u: &[f64]) -> Vec<f64> {
        let (n, l, q) = (self.states, self.inputs, self.outputs);
        let mut prediction = vec![0.0; n];
        let mut estimate = vec![0.0; n];
        let mut out = Vec::with_capacity(count * n);
        let dot = |row: &[f64], v: &[f64]| row.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        for k in 0..count {
            let yk = &y[k * q..(k + 1) * q];
            // A missing output (NaN) gives no innovation: the prediction stands for that channel.
            let innovation: Vec<f64> = (0..q)
                .map(|i| if yk[i].is_nan() { 0.0 } else { yk[i] - dot(&self.output[i * n..(i + 1) * n], &prediction) })
                .collect();
            for ((e, p), gain) in estimate.iter_mut().zip(&prediction).zip(self.gain.chunks(q.max(1))) {
                *e = p + dot(gain, &innovation);
            }
            out.extend_from_slice(&estimate);
            let uk = if l > 0 { &u[k * l..(k + 1) * l] } else { &[][..] };
            for (i, p) in prediction.iter_mut().enumerate() {
                *p = dot(&self.state[i * n..(i + 1) * n], &estimate)
                    + if l > 0 { dot(&self.input[i * l..(i + 1) * l], uk) } else { 0.0 };
            }
        }
        out
    }
}

/// The root mean square of `estimate − truth` per channel (both
/// `count × channels`, row-major), over the samples from `skip` on.
pub fn rmse(estimate: &[f64], truth: &[f64], channels: usize, skip: usize) -> Vec<f64> {
    let mut sums = vec![0.0; channels];
    let mut count = 0usize;
    for (e, t) in estimate.chunks(channels).zip(truth.chunks(channels)).skip(skip) {
        for ((s, a), b) in sums.iter_mut().zip(e).zip(t) {
            *s += (a - b) * (a - b);
        }
        count += 1;
    }
    sums.iter().map(|s| (s / count.max(1) as f64).sqrt()).collect()
}

/// The grid of covariance scales the tuned filters search: `10^(k/4)` for
/// k = −16 … 16. The steady-state gain depends on Q and R only through
/// their ratio, so one factor on Q (R as given) spans every gain the two
/// factors can.
pub fn tuning_grid() -> Vec<f64> {
    (-16..=16).map(|k| 10f64.powf(f64::from(k) / 4.0)).collect()
}

/// The scale of [`tuning_grid`] that minimises `cost` (its first minimum;
/// scales whose cost is not finite are skipped), or `None` if none is.
pub fn tune(mut cost: impl FnMut(f64) -> Option<f64>) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    for scale in tuning_grid() {
        if let Some(c) = cost(scale).filter(|c| c.is_finite()) {
            if best.is_none_or(|(_, b)| c < b) {
                best = Some((scale, c));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar closed form: with F = a, C = c, P solves
    /// `c² P² + (r − a² r − q c²) P − q r = 0` (the positive root), and the
    /// gain is `P c / (c² P + r)`.
    #[test]
    fn scalar_gain_in_closed_form() {
        let (a, c, q, r) = (0.9, 2.0, 0.3, 0.5);
        let filter = SteadyStateKalman::new(&[a], &[0.0], &[c], &[q], &[r], (1, 1, 1)).unwrap();
        let (qa, qb, qc) = (c * c, r - a * a * r - q * c * c, -q * r);
        let p = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        assert!((filter.covariance()[0] - p).abs() < 1e-12 * p);
        assert!((filter.gain()[0] - p * c / (c * c * p + r)).abs() < 1e-12);
    }

    /// The augmented benchmark filter's covariance satisfies the Riccati
    /// equation: residual `F P Fᵀ − F P Cᵀ (C P Cᵀ + R)⁻¹ C P Fᵀ + Q − P`
    /// with the gain's `(C P Cᵀ + R)⁻¹ C P = Lᵀ`, i.e. `F (P − L C P) Fᵀ + Q − P`.
    #[test]
    fn riccati_residual_vanishes() {
        let a = [-0.25, 1.0, -0.5, -0.25];
        let model = hold_model(&a, &[1.0, 0.0], 2, 1, 0.1);
        let c = [0.125, 0.1633, 0.125, 0.0676, 0.125, -0.0676, 0.125, -0.1633];
        let (sw, sz) = ([0.05, 0.05], [0.02; 4]);
        let filter = SteadyStateKalman::augmented(&model, &c, &sw, &sz, 1e-3, (1.0, 1.0)).unwrap();
        let n = 3;
        let (q2, _) = white_noise_covariances(&model, &sw, &sz);
        let mut qa = [0.0; 9];
        for i in 0..2 {
            for j in 0..2 {
                qa[i * 3 + j] = q2[i * 2 + j];
            }
        }
        qa[8] = 1e-3;
        let mut f = vec![0.0; 9];
        f[..2].copy_from_slice(&model.state[..2]);
        f[3..5].copy_from_slice(&model.state[2..4]);
        f[2] = model.input[0];
        f[5] = model.input[1];
        f[8] = 1.0;
        let ca: Vec<f64> = (0..4).flat_map(|i| [c[2 * i], c[2 * i + 1], 0.0]).collect();
        let p = filter.covariance();
        let l = filter.gain();
        let mul = |x: &[f64], y: &[f64], r: usize, k: usize, cols: usize| -> Vec<f64> {
            (0..r * cols).map(|i| (0..k).map(|j| x[(i / cols) * k + j] * y[j * cols + i % cols]).sum()).collect()
        };
        let lcp = mul(&mul(l, &ca, n, 4, n), p, n, n, n);
        let posterior: Vec<f64> = p.iter().zip(&lcp).map(|(a, b)| a - b).collect();
        let ft: Vec<f64> = (0..9).map(|i| f[(i % 3) * 3 + i / 3]).collect();
        let next = mul(&mul(&f, &posterior, n, n, n), &ft, n, n, n);
        let worst = (0..9).map(|i| (next[i] + qa[i] - p[i]).abs()).fold(0.0, f64::max);
        let size = p.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-10 * size, "residual {worst} of {size}");
    }

    /// The hold model of a scalar plant is `F = e^{ah}`, `Γ = (e^{ah} − 1)/a`.
    #[test]
    fn hold_model_of_a_scalar_plant() {
        let (a, b, h) = (-2.0f64, 3.0, 0.1);
        let m = hold_model(&[a], &[b], 1, 1, h);
        let gamma = ((a * h).exp() - 1.0) / a;
        assert!((m.state[0] - (a * h).exp()).abs() < 1e-15);
        assert!((m.noise[0] - gamma).abs() < 1e-15);
        assert!((m.input[0] - gamma * b).abs() < 1e-15);
    }

    #[test]
    fn tuning_finds_the_minimum_of_a_bowl() {
        let (scale, cost) = tune(|s: f64| Some((s.log10() - 0.5).powi(2))).unwrap();
        assert!((scale - 10f64.powf(0.5)).abs() < 1e-12 && cost < 1e-20);
        assert_eq!(tune(|_| None), None);
        assert_eq!(rmse(&[1.0, 2.0, 3.0, 6.0], &[0.0, 0.0, 0.0, 0.0], 2, 0), vec![5f64.sqrt(), 20f64.sqrt()]);
    }
}
